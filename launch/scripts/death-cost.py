#!/usr/bin/env python3
"""What a death costs the other sensors of a `flock run` (docs/results.md, "Failures").

Starts a free-space run of 50 sensor processes (10 s of simulated time), kills K of them
(sensors 3, 6, 9, ...) with SIGKILL one by one 0.4 s apart, and prints, from each kill to the
world's `sensor declared dead` line in logs/world.log, how long the death held the run up.

    launch/scripts/death-cost.py [--bin target/release] [--kills 12] [--out DIR]

Pass another build's folder as --bin to measure it side by side. Only processes of the run
this script started are killed (found by their run id).
"""
import argparse
import datetime
import os
import re
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def sensor_pid(run, sensor):
    """The pid of sensor `sensor`'s process of run `run`, or None."""
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/cmdline") as f:
                argv = f.read().split("\0")
        except OSError:
            continue
        if argv[0].endswith("flock-agent") and run in argv and "--id" in argv:
            if argv[argv.index("--id") + 1] == str(sensor):
                return int(entry)
    return None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", default=os.path.join(ROOT, "target", "release"))
    parser.add_argument("--kills", type=int, default=12)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="death-cost-")
    run = f"death-cost-{os.getpid()}"
    flock = os.path.join(os.path.abspath(args.bin), "flock")
    command = [flock, "run", "scenarios/free-space.toml", "--quiet", "--out", os.path.join(out, "run"),
               "--run-id", run, "--set", "sensors.count=50", "--set", "duration=10"]
    started = time.time()
    with open(os.path.join(out, "stderr.txt"), "w") as err:
        launcher = subprocess.Popen(command, cwd=ROOT, stderr=err)
    log = os.path.join(out, "run", "logs", "world.log")
    while not (os.path.exists(log) and "run starts" in open(log).read()):
        if launcher.poll() is not None:
            sys.exit(f"flock run ended before the run started; see {out}/stderr.txt")
        time.sleep(0.02)
    killed = {}
    for k in range(1, args.kills + 1):
        time.sleep(0.4)
        pid = sensor_pid(run, 3 * k)
        if pid is not None:
            os.kill(pid, signal.SIGKILL)
            killed[3 * k] = time.time()
    launcher.wait()
    wall = time.time() - started
    colour = re.compile(r"\x1b\[[0-9;]*m")
    held_up = []
    for line in open(log):
        line = colour.sub("", line)
        found = re.search(r"sensor declared dead sensor=(\d+)", line)
        if found and int(found.group(1)) in killed:
            stamp = datetime.datetime.fromisoformat(line.split()[0].replace("Z", "+00:00")).timestamp()
            held_up.append(stamp - killed[int(found.group(1))])
    held_up.sort()
    print(f"{args.bin}: exit status {launcher.returncode}, wall {wall:.2f} s, {len(killed)} killed, "
          f"{len(held_up)} declared dead", end="")
    if held_up:
        print(f"; held up per death: median {1000 * held_up[len(held_up) // 2]:.0f} ms, "
              f"max {1000 * held_up[-1]:.0f} ms", end="")
    print(f" (run directory {out}/run)")


if __name__ == "__main__":
    main()
