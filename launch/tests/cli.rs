//! End-to-end tests of the `flock` binary: validation errors and exit codes, the run
//! directory of `flock sim`, determinism, and the paper's narrow-gap study.

use flock_testkit::{workspace, TempDir};
use std::path::Path;
use std::process::{Command, Output};

fn flock(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flock")).args(args).current_dir(workspace()).output().expect("flock runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn validate_accepts_the_shipped_scenario() {
    let o = flock(&["validate", "scenarios/narrow-gap.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("valid: 50 sensors, 1750 ticks"));
}

#[test]
fn bad_input_exits_with_2_and_names_file_field_and_value() {
    let tmp = TempDir::new("cli-bad");
    let bad = tmp.path("bad.toml");
    let text = std::fs::read_to_string(workspace().join("scenarios/narrow-gap.toml")).expect("scenario");
    std::fs::write(&bad, text.replace("h_alpha = 0.2", "h_alpha = 1.2")).expect("write");
    let o = flock(&["validate", &bad.display().to_string()]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("bad.toml") && e.contains("flocking.h_alpha = 1.2") && e.contains("(0, 1)"), "{e}");

    let o = flock(&["validate", &tmp.arg("missing.toml")]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("missing.toml: cannot read: "), "{e}");
    assert_eq!(e.matches("os error").count(), 1, "the I/O error is printed once: {e}");

    // A run with bad input leaves no run directory behind.
    let out = tmp.path("run");
    let o = flock(&["sim", "scenarios/narrow-gap.toml", "--set", "flocking.a=9", "--out", &out.display().to_string()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("flocking.a = 9"), "{}", stderr(&o));
    assert!(!out.exists(), "a run directory was created for bad input");

    // Count numbers are rounds since a change in 16 bits: an attempt has a bound.
    let o = flock(&[
        "sim",
        "scenarios/case1-split.toml",
        "--set",
        "sggp.attempt_rounds=20000",
        "--out",
        &out.display().to_string(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("sggp.attempt_rounds = 20000") && stderr(&o).contains("[10, 10000]"), "{}", stderr(&o));
    assert!(!out.exists(), "a run directory was created for bad input");
}

/// Process faults: `flock validate` takes them, `flock sim` and the in-process studies refuse
/// them with exit status 2 naming each entry, before writing anything.
#[test]
fn process_faults_are_validated_and_refused_in_process() {
    let tmp = TempDir::new("cli-pf");
    let path = tmp.path("pf.toml");
    let text = std::fs::read_to_string(workspace().join("scenarios/free-space.toml")).expect("scenario");
    let faults = "\n[[faults.processes]]\nsensor = 3\nkind = \"hang\"\nround = 10\n\
                  [[faults.processes]]\nsensor = 4\nkind = \"forge\"\nclaims = 5\n";
    std::fs::write(&path, format!("{text}{faults}")).expect("write");
    let scenario = path.display().to_string();
    let o = flock(&["validate", &scenario]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = tmp.path("run");
    let refusals = [
        vec!["sim", &scenario, "--out", out.to_str().expect("utf-8")],
        vec!["study", "table1", "--scenario", &scenario, "--runs", "1", "--out", out.to_str().expect("utf-8")],
    ];
    for args in refusals {
        let o = flock(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        for part in ["pf.toml", "faults.processes[0].kind = hang", "faults.processes[1].kind = forge", "flock run"] {
            assert!(e.contains(part), "{args:?}: `{e}` does not mention `{part}`");
        }
        assert!(!out.exists(), "{args:?} wrote a directory for refused input");
    }
    let bad = std::fs::read_to_string(&path).expect("read").replace("claims = 5", "claims = 4");
    std::fs::write(&path, bad).expect("write");
    let o = flock(&["validate", &scenario]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("faults.processes[1].claims = 4: must be another sensor than the forger"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn sim_writes_a_complete_run_directory() {
    let tmp = TempDir::new("cli-sim");
    let out = tmp.path("run");
    let o = flock(&["sim", "scenarios/narrow-gap.toml", "--set", "duration=0.2", "--out", &out.display().to_string()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for file in [
        "scenario.toml",
        "trajectory.csv",
        "metrics.csv",
        "events.jsonl",
        "summary.json",
        "snapshots.png",
        "snapshots.svg",
        "timeseries.png",
        "timeseries.svg",
        "replay.html",
    ] {
        let meta = std::fs::metadata(out.join(file)).unwrap_or_else(|_| panic!("{file} missing"));
        assert!(meta.len() > 0, "{file} is empty");
    }
    let replay = std::fs::read_to_string(out.join("replay.html")).expect("replay");
    assert!(replay.contains("\"frames\":[{\"t\":0,") && !replay.contains("__REPLAY_DATA__"));
    let png = std::fs::read(out.join("snapshots.png")).expect("png");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).expect("json");
    assert_eq!(summary["sensors"], 50);
    assert_eq!(summary["steps"], 100);
    assert_eq!(summary["runtime"], "in-process");
    assert_eq!(summary["controller"], "adaptive");
    for key in [
        "dt",
        "seed",
        "min_connectivity_after_formation",
        "final_tracking_error",
        "max_tracking_error_after_formation",
        "min_pair_distance",
        "min_obstacle_clearance",
        "final_mean_neighbour_distance",
        "wall_seconds",
        "agent_steps_per_second",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert!(summary["agent_steps_per_second"].as_f64().expect("number") > 0.0);
    let rows = std::fs::read_to_string(out.join("trajectory.csv")).expect("trajectory").lines().count();
    assert_eq!(rows, 1 + 50 * 101, "header plus one row per sensor and tick");
    // The resolved scenario reproduces the run.
    let again = tmp.path("again");
    let o = flock(&["sim", &out.join("scenario.toml").display().to_string(), "--out", &again.display().to_string()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |d: &Path| std::fs::read(d.join("trajectory.csv")).expect("trajectory");
    assert!(read(&out) == read(&again), "rerunning the resolved scenario.toml changed the trajectory");
}

#[test]
fn record_every_thins_the_files() {
    let tmp = TempDir::new("cli-every");
    let out = tmp.path("run");
    let o = flock(&[
        "sim",
        "scenarios/narrow-gap.toml",
        "--set",
        "duration=0.2",
        "--record-every",
        "10",
        "--seed",
        "3",
        "--quiet",
        "--out",
        &out.display().to_string(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty(), "--quiet printed to stdout");
    let metrics = std::fs::read_to_string(out.join("metrics.csv")).expect("metrics");
    assert_eq!(metrics.lines().count(), 1 + 11);
    let resolved = std::fs::read_to_string(out.join("scenario.toml")).expect("scenario");
    assert!(resolved.contains("seed = 3") && resolved.contains("record_every = 10"));
}

#[test]
fn narrow_gap_study_reproduces_section_5_1() {
    let tmp = TempDir::new("cli-study");
    let out = tmp.path("study");
    let o = flock(&["study", "narrow-gap", "--trials", "10", "--quiet", "--out", &out.display().to_string()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for file in ["narrow-gap.csv", "narrow-gap.md", "narrow-gap-averages.png", "narrow-gap-averages.svg"] {
        assert!(out.join(file).exists(), "{file} missing");
    }
    let csv = std::fs::read_to_string(out.join("narrow-gap.csv")).expect("csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 20);
    let controller = col("controller");
    let of = |law: &'static str| rows.iter().filter(move |r| r[controller] == law);
    let yes = |r: &Vec<&str>, name: &str| r[col(name)] == "true";
    for r in of("adaptive") {
        assert!(yes(r, "kept_connectivity"), "adaptive lost connectivity in trial {}", r[0]);
        assert!(yes(r, "passed_gap"), "adaptive did not pass in trial {}", r[0]);
        assert!(yes(r, "regrown"), "adaptive did not regrow in trial {}", r[0]);
        assert!(!yes(r, "entered_obstacle"), "adaptive entered an obstacle in trial {}", r[0]);
    }
    let failed = of("regular").filter(|r| !yes(r, "kept_connectivity") || !yes(r, "passed_gap")).count();
    assert!(failed >= 8, "the regular law failed only {failed} of 10 trials");
    assert!(of("regular").all(|r| !yes(r, "entered_obstacle")), "the regular law entered an obstacle");

    // One thread gives the same results as several (only the timing columns may differ).
    let serial = tmp.path("serial");
    let o = flock(&[
        "study",
        "narrow-gap",
        "--trials",
        "10",
        "--jobs",
        "1",
        "--quiet",
        "--out",
        &serial.display().to_string(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let timing = [col("wall_seconds"), col("stepping_seconds"), col("agent_steps_per_second")];
    let without_timing = |text: &str| -> Vec<Vec<String>> {
        text.lines()
            .map(|l| {
                l.split(',').enumerate().filter(|(i, _)| !timing.contains(i)).map(|(_, c)| c.to_string()).collect()
            })
            .collect()
    };
    let serial_csv = std::fs::read_to_string(serial.join("narrow-gap.csv")).expect("csv");
    assert_eq!(without_timing(&csv), without_timing(&serial_csv));
    assert_eq!(
        std::fs::read(out.join("trial-0-adaptive/trajectory.csv")).expect("trajectory"),
        std::fs::read(serial.join("trial-0-adaptive/trajectory.csv")).expect("trajectory")
    );
}

#[test]
fn a_fault_schedule_replays_from_its_seed_alone() {
    let tmp = TempDir::new("cli-faults");
    let (study, one) = (tmp.arg("study"), tmp.arg("one"));
    let short = ["--set", "duration=1.5", "--quiet"];
    let o = flock(&[&["study", "faults", "--schedules", "2", "--seed", "3", "--out", &study][..], &short[..]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(tmp.path("study/faults.csv")).expect("faults.csv");
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 3, "{csv}");
    assert!(rows[0].starts_with("schedule,fault_seed,") && rows[0].contains(",violated_rules,"), "{}", rows[0]);
    let md = std::fs::read_to_string(tmp.path("study/faults.md")).expect("faults.md");
    assert!(md.contains("splits completed"), "{md}");
    // The worst case by protocol messages names the fault seed of that row (the first of
    // equals), to replay it.
    let most =
        rows[1..].iter().rev().map(|r| r.split(',').collect::<Vec<_>>()).max_by_key(|f| f[18].parse::<u64>().ok());
    let most = most.expect("two rows");
    assert!(md.contains(&format!("| protocol messages | {} | {} | {} |", most[0], most[1], most[18])), "{md}");
    // The second schedule again, from its fault seed alone: the same row (but its index).
    let second: Vec<&str> = rows[2].split(',').collect();
    let o = flock(&[&["study", "faults", "--only", second[1], "--out", &one][..], &short[..]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let again: Vec<&str> = out.lines().nth(1).expect("a row").split(',').collect();
    assert_eq!(again[0], second[1]);
    assert_eq!(again[1..], second[1..], "{out}");
}

/// The files of run directory `dir` by name, but the snapshot.
fn files_of(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut files = std::collections::BTreeMap::new();
    for entry in std::fs::read_dir(dir).expect("run directory") {
        let path = entry.expect("entry").path();
        let name = path.file_name().expect("a name").to_string_lossy().into_owned();
        if path.is_file() && name != "snapshot.bin" {
            files.insert(name, std::fs::read(&path).expect("a file"));
        }
    }
    files
}

/// `summary.json` without the figures of the machine's speed.
fn summary_without_timing(bytes: &[u8]) -> serde_json::Value {
    let mut summary: serde_json::Value = serde_json::from_slice(bytes).expect("summary.json");
    for key in ["wall_seconds", "stepping_seconds", "agent_steps_per_second", "ticks_per_second", "peak_rss_kb"] {
        summary.as_object_mut().expect("an object").remove(key).expect("a timing figure");
    }
    summary
}

#[test]
fn a_resumed_run_is_byte_identical_to_the_uninterrupted_one() {
    // Case 1 under message faults and crashes (one restarted), saved while the split grows (the
    // seed acts at 1.632 s):
    // delayed copies, sessions, timers, the checker and the figures' data are all in flight.
    let tmp = TempDir::new("cli-resume");
    let text = std::fs::read_to_string(workspace().join("scenarios/case1-split.toml")).expect("scenario");
    let faulty = tmp.path("faulty.toml");
    let faults = "\n[faults]\nseed = 7\nloss = 0.2\nduplicate = 0.1\nmax_delay_rounds = 3\nreorder = true\n\
                  [[faults.crashes]]\nsensor = 3\nround = 640\nrestart_round = 660\n\
                  [[faults.crashes]]\nsensor = 17\nround = 650\n";
    std::fs::write(&faulty, text + faults).expect("write");
    let (whole, resumed) = (tmp.arg("whole"), tmp.arg("resumed"));
    let common = ["--set", "duration=1.75", "--quiet"];
    let o =
        flock(&[&["sim", &faulty.display().to_string(), "--save-at", "1.66", "--out", &whole][..], &common].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let (scenario, snapshot) = (tmp.path("whole/scenario.toml"), tmp.path("whole/snapshot.bin"));
    let (scenario, snapshot) = (scenario.display().to_string(), snapshot.display().to_string());
    let o = flock(&["sim", &scenario, "--resume", &snapshot, "--out", &resumed, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (mut a, mut b) = (files_of(&tmp.path("whole")), files_of(&tmp.path("resumed")));
    let (sa, sb) = (a.remove("summary.json").expect("summary"), b.remove("summary.json").expect("summary"));
    assert_eq!(summary_without_timing(&sa), summary_without_timing(&sb));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(bytes == &b[name], "{name} differs after resuming");
    }
    assert!(a.contains_key("trajectory.csv") && a.contains_key("replay.html"), "{:?}", a.keys());
    let events = String::from_utf8_lossy(&a["events.jsonl"]).into_owned();
    assert!(events.contains("sensor-restarted") && events.contains("seed-acted"), "{events}");

    // Another scenario, or no snapshot at all: bad input, named.
    let o = flock(&["sim", "scenarios/case1-split.toml", "--resume", &snapshot, "--out", &tmp.arg("x"), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("snapshot.bin") && stderr(&o).contains("another scenario"), "{}", stderr(&o));
    let o = flock(&["sim", &scenario, "--resume", &scenario, "--out", &tmp.arg("y"), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("scenario.toml: not a flocknet snapshot"), "{}", stderr(&o));
    let o = flock(&["sim", &scenario, "--save-at", "9", "--out", &tmp.arg("z"), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--save-at 9"), "{}", stderr(&o));
}

#[test]
fn dead_sensors_count_in_their_group_size_and_nowhere_else() {
    // Case 1 with 12 sensors crashing after the split, at generated rounds: the groups' other
    // figures are those of the living, so they stay near those of the run without crashes.
    let tmp = TempDir::new("cli-dead");
    let text = std::fs::read_to_string(workspace().join("scenarios/case1-split.toml")).expect("scenario");
    let clean = tmp.arg("clean");
    let o = flock(&["sim", "scenarios/case1-split.toml", "--out", &clean, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let clean = summary_without_timing(&std::fs::read(Path::new(&clean).join("summary.json")).expect("summary"));
    for seed in 1..=3u64 {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut next = |below: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state % below
        };
        let mut crashed: Vec<u64> = Vec::new();
        while crashed.len() < 12 {
            let sensor = next(120);
            if !crashed.contains(&sensor) {
                crashed.push(sensor);
            }
        }
        let mut faults = format!("\n[faults]\nseed = {seed}\n");
        for &sensor in &crashed {
            faults += &format!("[[faults.crashes]]\nsensor = {sensor}\nround = {}\n", 2000 + next(1500));
        }
        let file = tmp.path(&format!("crashes-{seed}.toml"));
        std::fs::write(&file, text.clone() + &faults).expect("write");
        let out = tmp.arg(&format!("crashes-{seed}"));
        let o = flock(&["sim", &file.display().to_string(), "--out", &out, "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let summary = summary_without_timing(&std::fs::read(Path::new(&out).join("summary.json")).expect("summary"));
        assert_eq!(summary["deaths"].as_array().map(Vec::len), Some(12), "seed {seed}");

        // Each dead sensor stays in the group it last reported (trajectory.csv's last tick).
        let trajectory = std::fs::read_to_string(Path::new(&out).join("trajectory.csv")).expect("trajectory");
        let last_tick = trajectory.lines().last().and_then(|l| l.split(',').next()).expect("a row").to_string();
        let group_of = |id: u64| -> u64 {
            let row = trajectory
                .lines()
                .find(|l| l.starts_with(&format!("{last_tick},")) && l.split(',').nth(2) == Some(&id.to_string()));
            row.and_then(|r| r.split(',').nth(9)).and_then(|g| g.parse().ok()).expect("the sensor's group")
        };
        let groups = summary["groups"].as_array().expect("groups");
        assert_eq!(groups.len(), 2, "seed {seed}: {groups:?}");
        let (mut sizes, mut alive) = (0, 0);
        for (g, c) in groups.iter().zip(clean["groups"].as_array().expect("groups")) {
            let target = g["target"].as_u64().expect("target");
            let dead = crashed.iter().filter(|&&s| group_of(s) == target).count() as u64;
            let (size, living) = (g["size"].as_u64().expect("size"), g["alive"].as_u64().expect("alive"));
            assert_eq!(size - living, dead, "seed {seed}, group {target}: {g}");
            assert_eq!(g["connected"], true, "seed {seed}: the living of group {target} stay connected: {g}");
            let (e, e_clean) =
                (g["tracking_error"].as_f64().expect("error"), c["tracking_error"].as_f64().expect("error"));
            assert!(
                e < e_clean + 2.0,
                "seed {seed}, group {target}: tracking error {e} of the living ({e_clean} without crashes)"
            );
            (sizes, alive) = (sizes + size, alive + living);
        }
        assert_eq!((sizes, alive), (120, 108), "seed {seed}");
    }
}
