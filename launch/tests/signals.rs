//! Stop and continue (SIGSTOP, Ctrl-Z's SIGTSTP, SIGCONT) of one sensor, of the world and of a
//! whole run, under every wait strategy: the run goes on and writes exactly what `flock sim`
//! writes. A sensor stopped for longer than the world waits is declared dead, and exits by
//! itself when it is continued.

#[allow(dead_code)]
mod support;

use flock_testkit::{RunGuard, TempDir};
use nix::sys::signal::Signal;
use std::path::Path;
use std::time::Duration;
use support::{
    agent_pid, assert_nothing_left, assert_same_outputs, flock_run_args, flock_sim, launch, signal, signal_group,
    world_pid, Launched, WATCHDOG,
};

/// Longer than the world's deadline of one second, shorter than its five deadlines.
const HOLD: Duration = Duration::from_millis(1300);

const SETS: [&str; 2] = ["sensors.count=20", "duration=10"];

/// Stops `pid` (or, with `group`, the process group `pid`) with `stop` for [`HOLD`] while the
/// run is going, then continues it.
fn hold(launched: &mut Launched, pid: u32, stop: Signal, group: bool) {
    let send = |s| if group { signal_group(pid, s) } else { signal(pid, s) };
    assert!(launched.child.try_wait().expect("try_wait").is_none(), "the run is still going when it is stopped");
    send(stop);
    std::thread::sleep(HOLD);
    send(Signal::SIGCONT);
    std::thread::sleep(Duration::from_millis(200));
}

fn stop_and_continue_everything(wait: &str) {
    let tmp = TempDir::new(&format!("sig-{wait}"));
    let guard = RunGuard::new(&format!("sig-{wait}"));
    let sim = flock_sim(&tmp, "scenarios/free-space.toml", &SETS, wait);
    let (dir, run) = flock_run_args(&tmp, &guard, "scenarios/free-space.toml", &SETS, wait);
    let mut launched = launch(&run, tmp.path("run.err"));
    let world_log = Path::new(&dir).join("logs/world.log");
    launched.wait_for_text(&world_log, "run starts");
    std::thread::sleep(Duration::from_millis(200));
    hold(&mut launched, agent_pid(guard.run(), 3), Signal::SIGSTOP, false);
    hold(&mut launched, world_pid(guard.run()), Signal::SIGSTOP, false);
    let group = launched.child.id();
    hold(&mut launched, group, Signal::SIGTSTP, true);
    let (status, err) = launched.wait(WATCHDOG);
    assert!(status.success(), "flock run --wait {wait} survives stop and continue: {err}");
    assert_same_outputs(&sim, &dir);
    let log = std::fs::read_to_string(&world_log).expect("world log");
    let waited = log.lines().any(|l| l.contains("missed its deadline") && l.contains("sensor=3"));
    assert!(waited, "the world waited for the stopped sensor past a deadline (it was stopped mid-run): {log}");
    assert_nothing_left(&guard);
}

#[test]
fn stop_and_continue_with_event_waits_keeps_the_result_of_flock_sim() {
    stop_and_continue_everything("event");
}

#[test]
fn stop_and_continue_with_polling_keeps_the_result_of_flock_sim() {
    stop_and_continue_everything("poll");
}

#[test]
fn stop_and_continue_with_spin_then_block_keeps_the_result_of_flock_sim() {
    stop_and_continue_everything("spin-then-block");
}

#[test]
fn a_sensor_stopped_past_its_deadlines_is_declared_dead_and_exits_when_continued() {
    let tmp = TempDir::new("sig-dead");
    let guard = RunGuard::new("sig-dead");
    let (dir, mut run) = flock_run_args(&tmp, &guard, "scenarios/free-space.toml", &SETS, "event");
    run.extend(["--deadline-ms".to_string(), "200".to_string()]);
    let mut launched = launch(&run, tmp.path("run.err"));
    launched.wait_for_text(&Path::new(&dir).join("logs/world.log"), "run starts");
    std::thread::sleep(Duration::from_millis(200));
    let victim = agent_pid(guard.run(), 3);
    signal(victim, Signal::SIGSTOP);
    // Five deadlines of 200 ms and a margin: the world declares the sensor dead meanwhile.
    launched.wait_for_text(&Path::new(&dir).join("logs/world.log"), "sensor declared dead");
    assert!(launched.child.try_wait().expect("try_wait").is_none(), "the run goes on without the sensor");
    signal(victim, Signal::SIGCONT);
    let agent_log = Path::new(&dir).join("logs/agent-3.log");
    launched.wait_for_text(&agent_log, "the world stopped observing this sensor");
    let (status, err) = launched.wait(WATCHDOG);
    assert_eq!(status.code(), Some(3), "the run completed with a death: {err}");
    assert_eq!(err.matches("sensor 3").count(), 1, "the death is reported once: {err}");
    assert!(err.contains("sensor 3 (declared dead at tick"), "{err}");
    let summary: serde_json::Value = serde_json::from_slice(&support::read(&dir, "summary.json")).expect("summary");
    assert_eq!(summary["deaths"][0]["sensor"], 3);
    assert_eq!(summary["deaths"][0]["reason"], "missed 5 deadlines in a row");
    assert_eq!(summary["steps"], 5000, "the run went to its end");
    assert_nothing_left(&guard);
}
