//! Runs stopped before their end: by Ctrl-C (SIGINT) in process and over processes, and by
//! SIGKILL. Every output file ends at the same complete tick, the directory says it is
//! incomplete and why, and what was written is exactly the beginning of the uninterrupted run.

#[allow(dead_code)]
mod support;

use flock_testkit::{RunGuard, TempDir};
use nix::sys::signal::Signal;
use std::path::Path;
use support::{assert_nothing_left, flock_run_args, flock_sim, launch, read, signal, Launched, WATCHDOG};

const CSV: [&str; 3] = ["trajectory.csv", "metrics.csv", "traffic.csv"];

/// The tick of the last line of CSV file `name` of `dir`, checking that the file ends with a
/// whole line.
fn last_tick(dir: &str, name: &str) -> u64 {
    let text = String::from_utf8(read(dir, name)).expect("utf-8");
    assert!(text.ends_with('\n'), "{name} ends with a whole line");
    let last = text.lines().last().expect("a line");
    last.split(',').next().and_then(|t| t.parse().ok()).unwrap_or_else(|| panic!("{name}: no tick in {last:?}"))
}

/// Asserts that every output file of `cut` is the uninterrupted run `whole` up to one complete
/// tick, the same in every file; returns that tick.
fn assert_cut_at_one_tick(cut: &str, whole: &str, sensors: usize) -> u64 {
    let tick = last_tick(cut, CSV[0]);
    for name in CSV {
        assert_eq!(last_tick(cut, name), tick, "{name} ends at the tick of trajectory.csv");
        let (a, b) = (read(cut, name), read(whole, name));
        assert!(a.len() < b.len() && b.starts_with(&a), "{name} is the beginning of the uninterrupted run's");
    }
    let rows = String::from_utf8(read(cut, CSV[0])).expect("utf-8");
    let at_last = rows.lines().filter(|l| l.starts_with(&format!("{tick},"))).count();
    assert_eq!(at_last, sensors, "the last tick of trajectory.csv has every sensor");
    let events = read(cut, "events.jsonl");
    assert!(read(whole, "events.jsonl").starts_with(&events), "events.jsonl is the beginning of the whole run's");
    tick
}

/// Asserts that `dir` says it is incomplete because of `signal`, in `INCOMPLETE` and in
/// `summary.json`, at tick `tick`.
fn assert_marked_incomplete(dir: &str, signal: &str, tick: u64) {
    let marker = String::from_utf8(read(dir, "INCOMPLETE")).expect("utf-8");
    assert!(marker.contains(&format!("stopped by {signal} after tick {tick}")), "{marker}");
    let summary: serde_json::Value = serde_json::from_slice(&read(dir, "summary.json")).expect("summary");
    assert_eq!(summary["completed"], false);
    assert_eq!(summary["incomplete"].as_str(), Some(marker.trim()));
}

/// Waits until `dir`'s trajectory holds at least `ticks` ticks (its files are written out at
/// least every 200 ms), then sends `signal` to `pid`.
fn stop_after(launched: &mut Launched, dir: &str, ticks: u64, pid: u32, how: Signal) {
    let path = Path::new(dir).join("trajectory.csv");
    launched.wait_for_text(&path, &format!("\n{ticks},"));
    signal(pid, how);
}

/// Starts `flock sim` of free space with the overrides `sets` into `tmp`'s folder `cut`.
fn start_sim(tmp: &TempDir, sets: &[&str]) -> (String, Launched) {
    let cut = tmp.arg("cut");
    let mut run = support::args(&["sim", "scenarios/free-space.toml", "--quiet", "--out", &cut]);
    for s in sets {
        run.extend(support::args(&["--set", s]));
    }
    let launched = launch(&run, tmp.path("cut.err"));
    (cut, launched)
}

#[test]
fn ctrl_c_in_process_ends_every_file_at_one_complete_tick_and_marks_the_run_incomplete() {
    let tmp = TempDir::new("int-sim");
    let sets = ["sensors.count=60", "duration=40"];
    let whole = flock_sim(&tmp, "scenarios/free-space.toml", &sets, "whole");
    let (cut, mut launched) = start_sim(&tmp, &sets);
    let pid = launched.child.id();
    stop_after(&mut launched, &cut, 500, pid, Signal::SIGINT);
    let (status, err) = launched.wait(WATCHDOG);
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(err.contains("is incomplete"), "{err}");
    let tick = assert_cut_at_one_tick(&cut, &whole, 60);
    assert_marked_incomplete(&cut, "SIGINT", tick);
    assert!(!Path::new(&whole).join("INCOMPLETE").exists(), "a completed run has no marker");
}

#[test]
fn ctrl_c_of_flock_run_ends_every_file_at_one_complete_tick_and_leaves_nothing() {
    let tmp = TempDir::new("int-run");
    let guard = RunGuard::new("int-run");
    let sets = ["sensors.count=20", "duration=30"];
    let whole = flock_sim(&tmp, "scenarios/free-space.toml", &sets, "whole");
    let (dir, run) = flock_run_args(&tmp, &guard, "scenarios/free-space.toml", &sets, "event");
    let mut launched = launch(&run, tmp.path("run.err"));
    let pid = launched.child.id();
    stop_after(&mut launched, &dir, 300, pid, Signal::SIGINT);
    let (status, err) = launched.wait(WATCHDOG);
    assert_eq!(status.code(), Some(130), "{err}");
    let tick = assert_cut_at_one_tick(&dir, &whole, 20);
    // The launcher passes Ctrl-C on to its world as SIGTERM.
    assert_marked_incomplete(&dir, "SIGTERM", tick);
    let summary: serde_json::Value = serde_json::from_slice(&read(&dir, "summary.json")).expect("summary");
    assert!(summary["multi_process"]["launch_wall_seconds"].is_f64(), "the launcher wrote its figures: {summary}");
    assert!(!Path::new(&dir).join("logs/world-summary.json").exists(), "the hand-over file is removed");
    assert_nothing_left(&guard);
}

#[test]
fn a_killed_run_leaves_its_marker_and_only_whole_lines() {
    let tmp = TempDir::new("int-kill");
    let sets = ["sensors.count=60", "duration=40"];
    let (cut, mut launched) = start_sim(&tmp, &sets);
    let pid = launched.child.id();
    stop_after(&mut launched, &cut, 500, pid, Signal::SIGKILL);
    let _ = launched.wait(WATCHDOG);
    let marker = String::from_utf8(read(&cut, "INCOMPLETE")).expect("utf-8");
    assert!(marker.contains("has not finished"), "{marker}");
    assert!(!Path::new(&cut).join("summary.json").exists(), "no summary passed off as a result");
    for name in CSV {
        let tick = last_tick(&cut, name);
        assert!(tick >= 500, "{name} holds what was written out before the kill (to tick {tick})");
    }
}
