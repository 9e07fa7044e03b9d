//! End-to-end tests of `flock run` with the real binaries: one process per sensor and a world
//! process over iceoryx2. Each run has its own run id (service prefix) and directory, a
//! watchdog, and a guard that kills every process of the run and removes its files, also when
//! the test fails.

#[allow(dead_code)]
mod support;

use flock_testkit::{files_of, processes_of, workspace, RunGuard, TempDir};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::time::{Duration, Instant};
use support::{
    agent_pid, args, assert_nothing_left, assert_same_outputs, free_space_run, launch, read, run_both, sigkill,
    world_pid, WATCHDOG,
};

#[test]
fn the_narrow_gap_runs_byte_identical_to_flock_sim() {
    let tmp = TempDir::new("mp-gap");
    let guard = RunGuard::new("gap");
    let (sim, run) = run_both(&tmp, &guard, "scenarios/narrow-gap.toml", &[], "event");
    assert_same_outputs(&sim, &run);
    assert_nothing_left(&guard);
    let logs = Path::new(&run).join("logs");
    assert!(logs.join("world.log").is_file() && logs.join("agent-49.log").is_file(), "a log per process");
}

#[test]
fn the_papers_ideal_sensing_runs_byte_identical_to_flock_sim() {
    // Observations carry the neighbours' motion; past t = 1.4 s the sensors feel the discs.
    let tmp = TempDir::new("mp-ideal");
    let guard = RunGuard::new("ideal");
    let sets = ["sensing=ideal", "duration=2.0"];
    let (sim, run) = run_both(&tmp, &guard, "scenarios/narrow-gap.toml", &sets, "event");
    assert_same_outputs(&sim, &run);
    let trajectory = String::from_utf8(read(&run, "trajectory.csv")).expect("utf-8");
    let shrunk = trajectory
        .lines()
        .skip(1)
        .any(|l| l.split(',').nth(7).is_some_and(|d| d.parse::<f64>().is_ok_and(|d| d < 6.5)));
    assert!(shrunk, "the run reached the obstacles (some d_i shrank)");
    assert_nothing_left(&guard);
}

#[test]
fn case_1_splits_byte_identical_to_flock_sim_over_shared_memory() {
    let tmp = TempDir::new("mp-case1");
    let guard = RunGuard::new("case1");
    let (sim, run) = run_both(&tmp, &guard, "scenarios/case1-split.toml", &["duration=1.6"], "event");
    assert_same_outputs(&sim, &run);
    let summary: serde_json::Value = serde_json::from_slice(&read(&run, "summary.json")).expect("summary");
    let split = &summary["splits"][0];
    assert_eq!((split["moved"].as_u64(), split["attempts"].as_u64()), (Some(60), Some(1)), "{split}");
    assert!(split["protocol_messages"].as_u64().is_some_and(|m| m > 0), "protocol messages over iceoryx2");
    assert_eq!(summary["invariant_violations"], serde_json::json!([]));
    assert_nothing_left(&guard);
}

#[test]
fn free_space_runs_byte_identical_with_every_wait_strategy() {
    let tmp = TempDir::new("mp-free");
    for wait in ["event", "poll", "spin-then-block"] {
        let guard = RunGuard::new(&format!("free-{wait}"));
        let sets = ["sensors.count=30", "duration=0.4"];
        let (sim, run) = run_both(&tmp, &guard, "scenarios/free-space.toml", &sets, wait);
        assert_same_outputs(&sim, &run);
        let summary: serde_json::Value = serde_json::from_slice(&read(&run, "summary.json")).expect("summary");
        assert_eq!(summary["multi_process"]["wait"], wait);
        assert_nothing_left(&guard);
    }
}

/// `(tick, id) → (x, y)` from a trajectory.
fn positions(dir: &str) -> BTreeMap<(u64, u32), (f64, f64)> {
    let text = String::from_utf8(read(dir, "trajectory.csv")).expect("utf-8");
    text.lines()
        .skip(1)
        .map(|line| {
            let c: Vec<&str> = line.split(',').collect();
            let num = |k: usize| c[k].parse::<f64>().expect("number");
            ((c[0].parse().expect("tick"), c[2].parse().expect("id")), (num(3), num(4)))
        })
        .collect()
}

/// Every `(tick, change, sender)` line of sensor `id`'s own record of its beacon ports.
fn port_record(run: &str, id: u32) -> Vec<(u64, String, u32)> {
    let path = Path::new(run).join("logs").join(format!("agent-{id}.ports.csv"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .map(|line| {
            let c: Vec<&str> = line.split(',').collect();
            (c[0].parse().expect("tick"), c[1].to_string(), c[2].parse().expect("sender"))
        })
        .collect()
}

#[test]
fn sensors_open_beacon_ports_only_of_sensors_within_radio_range() {
    let tmp = TempDir::new("mp-ports");
    let guard = RunGuard::new("ports");
    let sets = ["sensors.count=40", "duration=1.0"];
    let (_, run) = run_both(&tmp, &guard, "scenarios/free-space.toml", &sets, "event");
    let scenario = flock_model::scenario::load(&Path::new(&run).join("scenario.toml"), &[]).expect("scenario");
    let range = scenario.radio_range();
    let q = positions(&run);
    let (mut opened, mut most_open) = (0, 0);
    for id in 0..40u32 {
        let mut open = BTreeSet::new();
        for (tick, change, sender) in port_record(&run, id) {
            assert_ne!(sender, id, "a sensor never subscribes to itself");
            if change == "open" {
                let (a, b) = (q[&(tick, id)], q[&(tick, sender)]);
                let d = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
                assert!(d <= range + 1e-9, "sensor {id} opened {sender} at tick {tick} at distance {d} > {range}");
                assert!(open.insert(sender), "sensor {id} opened {sender} twice");
                opened += 1;
            } else {
                assert_eq!(change, "close");
                assert!(open.remove(&sender), "sensor {id} closed {sender}, which was not open");
            }
            most_open = most_open.max(open.len());
        }
    }
    assert!(opened >= 40, "every sensor heard someone ({opened} ports opened)");
    assert!(most_open < 39, "no sensor listened to everyone at once (at most {most_open} open)");
}

#[test]
fn a_killed_sensor_is_declared_dead_brakes_and_the_run_completes() {
    let tmp = TempDir::new("mp-kill");
    let guard = RunGuard::new("kill");
    let dir = tmp.arg("run");
    // A deadline far longer than the run: the world finds the dead process without waiting
    // for it (it looks for the gone among the sensors still silent a tenth into the deadline,
    // at most 100 ms into the round).
    let deadline = Duration::from_secs(30);
    let deadline_ms = deadline.as_millis().to_string();
    let run = free_space_run(&dir, guard.run(), 20, 8.0, &["--deadline-ms", &deadline_ms]);
    let mut launched = launch(&run, tmp.path("run.err"));
    let world_log = Path::new(&dir).join("logs/world.log");
    launched.wait_for_text(&world_log, "run starts");
    std::thread::sleep(Duration::from_millis(300));
    let victim = 7;
    let killed = Instant::now();
    sigkill(agent_pid(guard.run(), victim));
    launched.wait_for_text(&world_log, "sensor declared dead");
    let held_up = killed.elapsed();
    assert!(held_up < deadline, "the death held the run up for {held_up:?}, a whole deadline");
    let (status, err) = launched.wait(WATCHDOG);
    assert_eq!(status.code(), Some(3), "completed with a death: {err}");
    assert!(err.contains("sensor 7 died (killed by signal 9)"), "the launcher reports the death: {err}");
    assert_nothing_left(&guard);

    let events = String::from_utf8(read(&dir, "events.jsonl")).expect("utf-8");
    let death: serde_json::Value = events
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).expect("json"))
        .find(|e| e["event"] == "sensor-died")
        .expect("a sensor-died event");
    assert_eq!(death["sensor"], victim);
    assert_eq!(death["reason"], "process gone", "noticed at the first deadline after the kill");
    let died_at = death["tick"].as_u64().expect("tick");
    let log = std::fs::read_to_string(&world_log).expect("world log");
    let missed = log.lines().any(|l| l.contains("missed its deadline") && l.contains(&format!("sensor={victim}")));
    assert!(!missed, "the victim missed no deadline before its death was seen: {log}");

    let summary: serde_json::Value = serde_json::from_slice(&read(&dir, "summary.json")).expect("summary");
    assert_eq!(summary["deaths"][0]["sensor"], victim);
    assert_eq!(summary["steps"], 4000, "the run went to its end");
    let group = &summary["groups"][0];
    assert_eq!((group["size"].as_u64(), group["alive"].as_u64()), (Some(20), Some(19)), "{group}");
    let metrics = String::from_utf8(read(&dir, "metrics.csv")).expect("utf-8");
    let alive_col = metrics.lines().next().and_then(|h| h.split(',').position(|c| c == "alive")).expect("alive");
    for row in metrics.lines().skip(1) {
        let cells: Vec<&str> = row.split(',').collect();
        let tick: u64 = cells[0].parse().expect("tick");
        let alive = if tick < died_at { "20" } else { "19" };
        assert_eq!(cells[alive_col], alive, "living sensors at tick {tick} (death at {died_at})");
    }

    let text = String::from_utf8(read(&dir, "trajectory.csv")).expect("utf-8");
    let speed = |tick: u64| {
        let row = text.lines().find(|l| l.starts_with(&format!("{tick},")) && l.split(',').nth(2) == Some("7"));
        let c: Vec<f64> = row.expect("row").split(',').skip(5).take(2).map(|x| x.parse().expect("number")).collect();
        c[0].hypot(c[1])
    };
    let (at_death, at_end) = (speed(died_at), speed(4000));
    assert!(at_end < 0.01 * at_death.max(1.0), "the body brakes: speed {at_death} at death, {at_end} at the end");

    let linger = 250;
    for id in (0..20u32).filter(|&i| i != victim) {
        let mut open = false;
        for (tick, change, _) in port_record(&dir, id).into_iter().filter(|r| r.2 == victim) {
            assert!(change == "close" || tick <= died_at, "sensor {id} opened the dead sensor at tick {tick}");
            open = change == "open";
            if change == "close" && tick > died_at {
                assert!(tick <= died_at + linger + 2, "sensor {id} closed the dead sensor late, at tick {tick}");
            }
        }
        assert!(!open, "sensor {id} still listened to the dead sensor at the end");
    }
}

/// Open file descriptors of process `pid`.
fn descriptors(pid: u32) -> usize {
    std::fs::read_dir(format!("/proc/{pid}/fd")).expect("/proc/<pid>/fd").count()
}

/// The file descriptors bound how many sensors one world serves (a process may hold 20 000 here):
/// the world holds 9 per sensor and 3 per control block, and a sensor holds none of the
/// launcher's (which has about 5 per sensor), whatever n.
#[test]
fn the_world_holds_nine_descriptors_per_sensor_and_a_sensor_inherits_none() {
    let tmp = TempDir::new("mp-fds");
    let guard = RunGuard::new("fds");
    let dir = tmp.arg("run");
    let n = 64;
    let run = free_space_run(&dir, guard.run(), n, 30.0, &[]);
    let mut launched = launch(&run, tmp.path("run.err"));
    launched.wait_for_text(&Path::new(&dir).join("trajectory.csv"), "\n20,");
    let (world, sensor) = (descriptors(world_pid(guard.run())), descriptors(agent_pid(guard.run(), 0)));
    nix::sys::signal::kill(nix::unistd::Pid::from_raw(launched.child.id() as i32), nix::sys::signal::Signal::SIGINT)
        .expect("SIGINT");
    let (status, err) = launched.wait(WATCHDOG);
    assert_eq!(status.code(), Some(130), "{err}");
    let n = n as usize;
    let blocks = flock_ipc::control_blocks(n);
    // Besides the ports: its logs, outputs, node files, the standard streams.
    let besides = 48;
    eprintln!("descriptors: world {world}, sensor 0 {sensor}, {n} sensors");
    assert!(world <= 9 * n + 3 * blocks + besides, "the world holds {world} descriptors for {n} sensors");
    assert!(world >= 7 * n, "the world holds {world} descriptors: fewer than its ports need?");
    assert!(sensor < 3 * n, "sensor 0 holds {sensor} descriptors: inherited ones?");
    assert_nothing_left(&guard);
}

#[test]
fn killing_the_world_makes_every_sensor_exit_within_a_second() {
    let tmp = TempDir::new("mp-world");
    let guard = RunGuard::new("world");
    let dir = tmp.arg("run");
    let run = free_space_run(&dir, guard.run(), 20, 8.0, &[]);
    let mut launched = launch(&run, tmp.path("run.err"));
    launched.wait_for_text(&Path::new(&dir).join("logs/world.log"), "run starts");
    std::thread::sleep(Duration::from_millis(200));
    sigkill(world_pid(guard.run()));
    let (status, err) = launched.wait(WATCHDOG);
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("the world died (killed by signal 9)"), "{err}");
    assert!(err.contains("every sensor exited by itself"), "no sensor had to be killed: {err}");
    assert!(!Path::new(&dir).join("summary.json").exists(), "no summary for an incomplete run");
    assert_nothing_left(&guard);
}

#[test]
fn sigterm_to_the_launcher_stops_every_process_and_removes_the_run_files() {
    let tmp = TempDir::new("mp-term");
    let guard = RunGuard::new("term");
    let dir = tmp.arg("run");
    let run = free_space_run(&dir, guard.run(), 20, 30.0, &[]);
    let mut launched = launch(&run, tmp.path("run.err"));
    launched.wait_for_text(&Path::new(&dir).join("logs/world.log"), "run starts");
    let launcher = launched.child.id() as i32;
    nix::sys::signal::kill(nix::unistd::Pid::from_raw(launcher), nix::sys::signal::Signal::SIGTERM).expect("kill");
    let (status, err) = launched.wait(WATCHDOG);
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted") && err.contains("incomplete"), "{err}");
    let summary: serde_json::Value = serde_json::from_slice(&read(&dir, "summary.json")).expect("summary");
    assert_eq!(summary["completed"], false, "an interrupted run says so: {summary}");
    assert!(Path::new(&dir).join("INCOMPLETE").is_file(), "and marks its directory");
    assert_nothing_left(&guard);
}

#[test]
fn realtime_pace_runs_on_the_wall_clock_and_counts_deadline_misses() {
    let tmp = TempDir::new("mp-realtime");
    let guard = RunGuard::new("realtime");
    let dir = tmp.arg("run");
    let run = free_space_run(&dir, guard.run(), 10, 0.5, &["--pace", "realtime"]);
    let (status, err) = launch(&run, tmp.path("run.err")).wait(WATCHDOG);
    assert!(status.success(), "{err}");
    let summary: serde_json::Value = serde_json::from_slice(&read(&dir, "summary.json")).expect("summary");
    assert_eq!(summary["multi_process"]["pace"], "realtime");
    let misses = summary["multi_process"]["deadline_misses_total"].as_u64().expect("a count");
    let by_sensor: u64 = summary["multi_process"]["deadline_misses"]
        .as_object()
        .expect("per sensor")
        .values()
        .map(|v| v.as_u64().expect("count"))
        .sum();
    assert_eq!(misses, by_sensor, "the total is the sum over sensors");
    let wall = summary["wall_seconds"].as_f64().expect("wall");
    assert!(wall >= 0.5, "251 ticks of 2 ms take at least 0.5 s of wall clock, took {wall}");
    let rows = String::from_utf8(read(&dir, "trajectory.csv")).expect("utf-8").lines().count();
    assert_eq!(rows, 1 + 10 * 251, "every tick recorded");
    assert_nothing_left(&guard);
}

#[test]
fn bad_options_fail_before_anything_starts() {
    let tmp = TempDir::new("mp-bad");
    let guard = RunGuard::new("bad");
    let dir = tmp.arg("run");
    let (status, err) =
        launch(&args(&["run", "scenarios/free-space.toml", "--out", &dir, "--wait", "busy"]), tmp.path("a.err"))
            .wait(WATCHDOG);
    assert_eq!(status.code(), Some(2));
    assert!(err.contains("busy") && err.contains("spin-then-block"), "{err}");
    let (status, err) = launch(
        &args(&["run", "scenarios/free-space.toml", "--out", &dir, "--run-id", guard.run(), "--set", "dt=-1"]),
        tmp.path("b.err"),
    )
    .wait(WATCHDOG);
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("dt = -1"), "{err}");
    assert!(!Path::new(&dir).exists(), "no run directory for bad input");
    let (status, err) =
        launch(&args(&["run", "scenarios/free-space.toml", "--out", &dir, "--run-id", "Bad/Id"]), tmp.path("c.err"))
            .wait(WATCHDOG);
    assert_ne!(status.code(), Some(0));
    assert!(err.contains("Bad/Id"), "{err}");
    assert_nothing_left(&guard);
}

#[test]
fn when_the_launcher_is_killed_its_processes_exit_and_flock_clean_removes_the_files() {
    let tmp = TempDir::new("mp-orphans");
    let guard = RunGuard::new("orphans");
    let dir = tmp.arg("run");
    // Long enough that the run cannot end by itself within the 5 s allowed below.
    let run = free_space_run(&dir, guard.run(), 10, 300.0, &[]);
    let mut launched = launch(&run, tmp.path("run.err"));
    launched.wait_for_text(&Path::new(&dir).join("logs/world.log"), "run starts");
    sigkill(launched.child.id());
    let _ = launched.wait(WATCHDOG);
    let until = std::time::Instant::now() + Duration::from_secs(5);
    while !processes_of(guard.run()).is_empty() {
        assert!(
            std::time::Instant::now() < until,
            "processes outlived their launcher: {:?}",
            processes_of(guard.run())
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(!files_of(guard.run()).is_empty(), "a killed launcher cannot clean up");
    let (status, out) = launch(&args(&["clean"]), tmp.path("clean.err")).wait(WATCHDOG);
    assert!(status.success(), "{out}");
    assert_nothing_left(&guard);
}

#[test]
fn a_sensor_that_dies_before_the_run_starts_stops_the_run_at_once() {
    let tmp = TempDir::new("mp-early");
    let guard = RunGuard::new("early");
    let bin = tmp.path("bin");
    std::fs::create_dir_all(&bin).expect("bin dir");
    let real = Path::new(env!("CARGO_BIN_EXE_flock-world"));
    std::os::unix::fs::symlink(real, bin.join("flock-world")).expect("link the world");
    let agent = bin.join("flock-agent");
    // Sensor 2 dies at once; the others are real and are stopped by the launcher.
    let real_agent = env!("CARGO_BIN_EXE_flock-agent");
    let script = format!(
        "#!/bin/sh\ncase \" $* \" in *' --id 2 '*) echo 'no sensor here' >&2; exit 7;; esac\nexec {real_agent} \"$@\"\n"
    );
    std::fs::write(&agent, script).expect("fake agent");
    std::fs::set_permissions(&agent, std::os::unix::fs::PermissionsExt::from_mode(0o755)).expect("chmod");
    let dir = tmp.arg("run");
    let run = free_space_run(&dir, guard.run(), 5, 1.0, &[]);
    let file = std::fs::File::create(tmp.path("run.err")).expect("stderr file");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_flock"))
        .args(&run)
        .current_dir(workspace())
        .env("FLOCK_BIN_DIR", &bin)
        .stdout(std::process::Stdio::null())
        .stderr(file)
        .spawn()
        .expect("flock starts");
    let until = std::time::Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            break status;
        }
        if std::time::Instant::now() > until {
            let _ = child.kill();
            panic!("flock run still waits for sensors that died before the start");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let err = std::fs::read_to_string(tmp.path("run.err")).expect("stderr");
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("sensor 2 died (exit status 7)") && err.contains("no sensor here"), "{err}");
    assert!(err.contains("died before the run started"), "{err}");
    assert_eq!(err.matches("no sensor here").count(), 1, "the failure is reported once: {err}");
    assert_eq!(err.matches(" died (").count(), 1, "the sensors the launcher stopped did not die: {err}");
    assert_nothing_left(&guard);
}
