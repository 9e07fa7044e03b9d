//! The scenario's `[faults]` under `flock run`: message faults drawn in each receiving sensor
//! process, partitions, crashes that kill the sensor's process and a restart that starts a
//! fresh one, with exactly the run `flock sim` computes.

#[allow(dead_code)]
mod support;

use flock_testkit::{workspace, RunGuard, TempDir};
use std::path::Path;
use support::{assert_nothing_left, assert_same_outputs, flock_sim, read, run_both};

/// Case 1 for 3 s: the split begins at 1.26 s (tick 630).
const SETS: [&str; 1] = ["duration=3"];

/// The events of run directory `dir`.
fn events(dir: &str) -> Vec<serde_json::Value> {
    let text = String::from_utf8(read(dir, "events.jsonl")).expect("utf-8");
    text.lines().map(|l| serde_json::from_str(l).expect("an event")).collect()
}

/// Case 1 with message faults, a partition, two crashes around the split (one restarted) and,
/// when given, a crash of sensor `seed` at `round`.
fn faulty_case_1(tmp: &TempDir, name: &str, seed: Option<(u64, u64)>) -> String {
    let text = std::fs::read_to_string(workspace().join("scenarios/case1-split.toml")).expect("scenario");
    let side: Vec<String> = (0..20).map(|i| i.to_string()).collect();
    let mut faults = format!(
        "\n[faults]\nseed = 7\nloss = 0.2\nduplicate = 0.1\nmax_delay_rounds = 3\nreorder = true\n\
         [[faults.partitions]]\nstart_round = 700\nend_round = 760\nside = [{}]\n\
         [[faults.crashes]]\nsensor = 3\nround = 640\nrestart_round = 660\n\
         [[faults.crashes]]\nsensor = 17\nround = 650\n",
        side.join(", ")
    );
    if let Some((sensor, round)) = seed {
        faults += &format!("[[faults.crashes]]\nsensor = {sensor}\nround = {round}\n");
    }
    let path = tmp.path(name);
    std::fs::write(&path, text + &faults).expect("write");
    path.display().to_string()
}

#[test]
fn message_faults_a_partition_crashes_and_a_restart_give_the_run_of_flock_sim() {
    let tmp = TempDir::new("faults-mp");
    let guard = RunGuard::new("faults");
    // Which sensor seeds the split under this schedule, and when: then crash it during its
    // growth.
    let probe = faulty_case_1(&tmp, "probe.toml", None);
    let probe = flock_sim(&tmp, &probe, &SETS, "probe");
    let acted = events(&probe).into_iter().find(|e| e["event"] == "seed-acted").expect("a seed acts");
    let (seed, acted_at) = (acted["seed"].as_u64().expect("seed"), acted["tick"].as_u64().expect("tick"));
    assert!(seed != 3 && seed != 17, "the seed is none of the other crashed sensors");
    let scenario = faulty_case_1(&tmp, "case1-faults.toml", Some((seed, acted_at + 10)));

    let (sim, run) = run_both(&tmp, &guard, &scenario, &SETS, "event");
    assert_same_outputs(&sim, &run);
    assert_nothing_left(&guard);

    let events = events(&run);
    let happened = |kind: &str, sensor: u64| events.iter().any(|e| e["event"] == kind && e["sensor"] == sensor);
    for sensor in [3, 17, seed] {
        assert!(happened("sensor-died", sensor), "sensor {sensor} crashed: {events:?}");
    }
    assert!(happened("sensor-restarted", 3), "sensor 3 restarted");
    assert!(events.iter().any(|e| e["event"] == "partition-started"), "the partition began");
    let summary: serde_json::Value = serde_json::from_slice(&read(&run, "summary.json")).expect("summary");
    let faults = &summary["faults"];
    for count in ["lost", "duplicated", "delayed", "partitioned"] {
        assert!(faults[count].as_u64().is_some_and(|k| k > 0), "{count} counted: {faults}");
    }
    assert_eq!((faults["crashes"].as_u64(), faults["restarts"].as_u64()), (Some(3), Some(1)), "{faults}");
    assert_eq!(summary["deaths"].as_array().map(Vec::len), Some(3));
    // The fresh process of sensor 3 ran to the end and wrote its own figures; the crashed one
    // wrote its own before it died.
    let ending = |name: &str| -> serde_json::Value {
        let stats: serde_json::Value = serde_json::from_slice(&read(&run, &format!("logs/{name}"))).expect("figures");
        stats["ending"].clone()
    };
    assert_eq!(ending("agent-3.restart-1.json"), "finished", "the restarted process finished");
    assert_eq!(ending("agent-3.json"), "crashing");
}

#[test]
fn a_crash_in_round_0_is_refused_under_flock_run() {
    let tmp = TempDir::new("faults-zero");
    let text = std::fs::read_to_string(workspace().join("scenarios/free-space.toml")).expect("scenario");
    let path = tmp.path("zero.toml");
    std::fs::write(&path, text + "\n[faults]\n[[faults.crashes]]\nsensor = 2\nround = 0\n").expect("write");
    let out = tmp.arg("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_flock"))
        .args(["run", &path.display().to_string(), "--quiet", "--out", &out])
        .current_dir(workspace())
        .output()
        .expect("flock runs");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("zero.toml") && err.contains("sensor 2 crashes in round 0"), "{err}");
    assert!(!Path::new(&out).exists(), "nothing is written");
}

#[test]
fn sggp_on_real_processes_survives_a_tenth_of_them_killed_around_the_split() {
    // 12 of Case 1's 120 sensor processes killed (SIGKILL, by the fault schedule) at rounds
    // drawn from a fixed seed within 80 rounds of the split, the fault-free seed among them
    // during its election: the run completes, the split ends, the sizes are off the shares by
    // no more than the dead, no invariant is violated, and the run is that of `flock sim`.
    let tmp = TempDir::new("faults-kills");
    let guard = RunGuard::new("kills");
    let clean = flock_sim(&tmp, "scenarios/case1-split.toml", &["duration=4"], "clean");
    let acted = events(&clean).into_iter().find(|e| e["event"] == "seed-acted").expect("a seed acts");
    let (seed, acted_at) = (acted["seed"].as_u64().expect("seed"), acted["tick"].as_u64().expect("tick"));
    let split = 630;
    assert!(acted_at > split, "the seed acts after the split event");
    let mut state = 0x5EED_u64;
    let mut next = |below: u64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state % below
    };
    let mut crashes = vec![(seed, split + next(acted_at - split))];
    while crashes.len() < 12 {
        let sensor = next(120);
        if crashes.iter().all(|&(s, _)| s != sensor) {
            crashes.push((sensor, split + next(80)));
        }
    }
    let text = std::fs::read_to_string(workspace().join("scenarios/case1-split.toml")).expect("scenario");
    let mut faults = String::from("\n[faults]\n");
    for (sensor, round) in &crashes {
        faults += &format!("[[faults.crashes]]\nsensor = {sensor}\nround = {round}\n");
    }
    let path = tmp.path("kills.toml");
    std::fs::write(&path, text + &faults).expect("write");
    let (sim, run) = run_both(&tmp, &guard, &path.display().to_string(), &["duration=4"], "event");
    assert_same_outputs(&sim, &run);
    assert_nothing_left(&guard);

    let summary: serde_json::Value = serde_json::from_slice(&read(&run, "summary.json")).expect("summary");
    assert_eq!(summary["invariant_violations"], serde_json::json!([]), "no invariant is violated");
    let split = &summary["splits"][0];
    assert!(split["rounds_to_done"].as_u64().is_some(), "the split ended: {split}");
    assert_eq!(summary["deaths"].as_array().map(Vec::len), Some(12));
    let groups = summary["groups"].as_array().expect("groups");
    let off: u64 = groups.iter().map(|g| g["size"].as_u64().expect("size").abs_diff(60)).sum::<u64>() / 2;
    assert!(off <= 12, "the sizes are off the shares by {off}, more than the 12 dead: {groups:?}");
    let alive: u64 = groups.iter().map(|g| g["alive"].as_u64().expect("alive")).sum();
    assert_eq!(alive, 108);
}

#[test]
fn the_fault_study_on_processes_gives_the_rows_of_the_in_process_study() {
    // The first schedule of the study (5 sensors crashed, 2 of them restarted, duplicates,
    // loss, delays of up to 5 rounds), as a real `flock run` ended once settled: the same row,
    // byte for byte, as the in-process fork's.
    let tmp = TempDir::new("faults-study");
    let study = |runtime: &str| {
        let out = tmp.arg(runtime);
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_flock"))
            .args([
                "study",
                "faults",
                "--schedules",
                "1",
                "--seed",
                "1",
                "--quiet",
                "--runtime",
                runtime,
                "--out",
                &out,
            ])
            .current_dir(workspace())
            .output()
            .expect("flock runs");
        assert!(o.status.success(), "{runtime}: {}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let (in_process, on_processes) = (study("in-process"), study("multi-process"));
    let rows = |dir: &str| String::from_utf8(read(dir, "faults.csv")).expect("utf-8");
    assert_eq!(rows(&in_process).lines().count(), 2, "a header and a row");
    assert_eq!(rows(&on_processes), rows(&in_process), "the rows of both runtimes");
    assert!(!Path::new(&on_processes).join("processes").exists(), "no schedule broke anything: nothing kept");
}
