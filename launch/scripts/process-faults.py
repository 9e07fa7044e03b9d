#!/usr/bin/env python3
"""What each process fault does to a `flock run` of Case 1 (docs/reliability.md, "Process faults").

Runs Case 1 (120 sensor processes, until its protocol has settled after the split) once clean
and once per process fault of one sensor around the split (tick 630), and prints for each:
how the run ended, the wall time, when the world found a silent faulty sensor dead (into its
round), what the faulty sensor's neighbours and the world rejected of it, the most
messages one sensor held for later rounds, the largest peak RSS of a sensor, the split's rounds
to completion and the final group sizes. `ignore-sigterm` is measured on an interrupted run:
how long after the launcher's SIGTERM the faulty process ended.

    launch/scripts/process-faults.py [--bin target/release] [--sensor 40] [--out DIR]

Pass another build's folder as --bin to measure it side by side.
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
SCENARIO = os.path.join(ROOT, "scenarios", "case1-split.toml")


def faults(sensor):
    """Each process fault measured, as `[[faults.processes]]` TOML."""
    entry = lambda body: f'[[faults.processes]]\nsensor = {sensor}\n{body}\n'
    return {
        "clean": "",
        "hang": entry('kind = "hang"\nround = 640'),
        "hang-resumed": entry('kind = "hang"\nround = 640\nresume_round = 700'),
        "garbage": entry('kind = "garbage"\nround = 600\nend_round = 900\nper_round = 4'),
        "forge": entry(f'kind = "forge"\nclaims = {(sensor + 1) % 120}\nround = 600\nper_round = 3'),
        "flood": entry('kind = "flood"\nround = 600\nper_round = 1000'),
        "slow": entry('kind = "slow"\nround = 600\nend_round = 700\nextra_ms = 50'),
        "ignore-sigterm": entry('kind = "ignore-sigterm"'),
    }


def run(flock, out, name, toml, interrupt_after=None):
    """Runs `flock run` of Case 1 plus `toml`; returns (exit status, wall seconds, directory)."""
    scenario = os.path.join(out, f"{name}.toml")
    with open(SCENARIO) as f, open(scenario, "w") as g:
        g.write(f.read() + "\n" + toml)
    directory = os.path.join(out, name)
    command = [flock, "run", scenario, "--quiet", "--out", directory, "--run-id", f"pf-{os.getpid()}-{name}",
               "--set", "duration=3"]
    if interrupt_after is None:
        command.append("--stop-when-settled")
    started = time.time()
    with open(os.path.join(out, f"{name}.err"), "w") as err:
        launcher = subprocess.Popen(command, cwd=ROOT, stderr=err)
        if interrupt_after is not None:
            trajectory = os.path.join(directory, "trajectory.csv")
            while not (os.path.exists(trajectory) and os.path.getsize(trajectory) > interrupt_after):
                if launcher.poll() is not None:
                    break
                time.sleep(0.05)
            launcher.send_signal(signal.SIGINT)
        status = launcher.wait()
    return status, time.time() - started, directory


def figures(name, sensor, status, wall, directory):
    """One row of the table."""
    try:
        with open(os.path.join(directory, "summary.json")) as f:
            s = json.load(f)
    except OSError:
        return f"{name:15} exit {status}: no summary.json"
    mp = s["multi_process"]
    rejected = mp["rejected"]["by_sender"].get(str(sensor), {})
    kinds = ", ".join(f"{k} {v}" for k, v in rejected.items() if v) or "none"
    controls = mp.get("controls_rejected", {}).get(str(sensor), {})
    controls = ", ".join(f"{k} {v}" for k, v in controls.items() if v) or "none"
    detected = mp.get("detection_ms", {}).get(str(sensor))
    detected = f"{detected:.0f} ms" if detected is not None else "-"
    split = s["splits"][0] if s["splits"] else {}
    sizes = "/".join(f'{g["size"]}({g["alive"]})' for g in s["groups"])
    ignored = "; ".join(mp.get("ignored_sigterm", [])) or "-"
    return (f"{name:15} exit {status:3} {wall:6.1f} s  detected {detected:>8}  rejected: {kinds}  "
            f"controls rejected: {controls}  held ≤ {mp['rejected']['held_most']}  "
            f"peak RSS {mp['agents']['peak_rss_kb_max']} kB  split done after {split.get('rounds_to_done')} rounds  "
            f"groups {sizes}  violations {len(s['invariant_violations'])}  SIGTERM ignored: {ignored}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", default=os.path.join(ROOT, "target", "release"))
    parser.add_argument("--sensor", type=int, default=40)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    out = os.path.abspath(args.out or tempfile.mkdtemp(prefix="process-faults-"))
    os.makedirs(out, exist_ok=True)
    flock = os.path.join(os.path.abspath(args.bin), "flock")
    if not os.path.isfile(flock):
        sys.exit(f"{flock} not found: build with `cargo build --release`")
    print(f"Case 1, 120 sensor processes, faulty sensor {args.sensor}; run directories in {out}")
    for name, toml in faults(args.sensor).items():
        # The interrupted run is stopped after about 700 ticks of trajectory (120 lines a tick).
        interrupt = 700 * 120 * 60 if name == "ignore-sigterm" else None
        status, wall, directory = run(flock, out, name, toml, interrupt)
        print(figures(name, args.sensor, status, wall, directory), flush=True)


if __name__ == "__main__":
    main()
