//! What a newcomer and a script rely on: every mistake of a file in one pass, exit status 2 on
//! every refusal of bad input, an output folder in use refused (and `--force` to reuse one),
//! `--json` printing nothing but the summary, `flock plot` drawing a run's very figures again,
//! `flock compare`.

use flock_testkit::{workspace, RunGuard, TempDir};
use std::path::Path;
use std::process::{Command, Output};

fn flock(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flock")).args(args).current_dir(workspace()).output().expect("flock runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn validate_reports_every_mistake_of_a_file_in_one_pass() {
    let tmp = TempDir::new("validate-all");
    let text = std::fs::read_to_string(workspace().join("scenarios/narrow-gap.toml")).expect("scenario");
    let bad = text
        .replace("controller = \"adaptive\"", "controller = \"adaptve\"\ncolour = \"blue\"")
        .replace("h_alpha = 0.2", "h_alpha = \"low\"")
        .replace("c1_beta = 1500.0\n", "");
    assert_ne!(bad, text, "the mistakes were made");
    let file = tmp.path("four.toml");
    std::fs::write(&file, bad).expect("write");
    let o = flock(&["validate", &file.display().to_string(), "--set", "flocking.d=-7", "--set", "flocking.dd=1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    let lines: Vec<&str> = e.lines().collect();
    for expected in [
        "four.toml: controller = \"adaptve\": unknown variant",
        "four.toml: colour = \"blue\": unknown field",
        "four.toml: flocking.h_alpha = \"low\": invalid type",
        "four.toml: gains.c1_beta: is required and missing",
        "--set flocking.d=-7 (on ",
        "--set flocking.dd=1 (on ",
    ] {
        assert!(
            lines.iter().any(|l| l.starts_with("error: ") && l.contains(expected)),
            "no line with `{expected}`:\n{e}"
        );
    }
    assert_eq!(lines.len(), 6, "one line per mistake:\n{e}");
}

#[test]
fn every_refusal_of_bad_input_exits_with_2() {
    let tmp = TempDir::new("refusals");
    let guard = RunGuard::new("refuse");
    let gap = "scenarios/narrow-gap.toml";
    let used = tmp.path("used");
    std::fs::create_dir_all(&used).expect("dir");
    std::fs::write(used.join("notes.txt"), "mine").expect("file");
    let garbage = tmp.path("garbage.bin");
    std::fs::write(&garbage, "not a snapshot").expect("file");
    let process_fault = tmp.path("pf.toml");
    let text = std::fs::read_to_string(workspace().join(gap)).expect("scenario");
    std::fs::write(&process_fault, format!("{text}\n[[faults.processes]]\nsensor = 1\nkind = \"flood\"\n"))
        .expect("file");
    let crash0 = tmp.path("crash0.toml");
    std::fs::write(&crash0, format!("{text}\n[[faults.crashes]]\nsensor = 1\nround = 0\n")).expect("file");
    let (used, garbage) = (used.display().to_string(), garbage.display().to_string());
    let (process_fault, crash0) = (process_fault.display().to_string(), crash0.display().to_string());
    let out = tmp.arg("out");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["validate", "no-such.toml"], "no-such.toml: cannot read"),
        (vec!["sim", gap, "--set", "dt=fast", "--out", &out], "dt = \"fast\""),
        (vec!["sim", &process_fault, "--out", &out], "faults.processes[0].kind = flood"),
        (vec!["sim", gap, "--save-at", "99", "--out", &out], "--save-at 99"),
        (vec!["sim", gap, "--resume", &garbage, "--out", &out], "garbage.bin"),
        (vec!["sim", gap, "--out", &used], "exists and is not empty"),
        (vec!["sim", gap, "--out", &used, "--force"], "not emptied, since it is not flock's output"),
        (vec!["run", &crash0, "--run-id", guard.run(), "--out", &out], "faults.crashes"),
        (vec!["run", gap, "--save-at", "1", "--run-id", guard.run(), "--out", &out], "in-process runs only"),
        (vec!["run", gap, "--max-listeners", "0", "--run-id", guard.run(), "--out", &out], "--max-listeners 0"),
        (vec!["run", gap, "--run-id", "Not An Id", "--out", &out], "--run-id"),
        (vec!["study", "traffic", "--scenario", gap, "--out", &out], "a split and a merge"),
        (vec!["study", "table1", "--scenario", gap, "--runs", "1", "--out", &out], "nothing splits"),
        (vec!["study", "faults", "--scenario", gap, "--schedules", "1", "--out", &out], "nothing splits"),
        (vec!["study", "speed", "--baseline", "/no/such/build", "--out", &out], "--baseline /no/such/build"),
        (vec!["plot", &used], "scenario.toml: cannot read"),
        (vec!["compare", &used, &used], "not a finished run directory"),
        (vec!["sim", gap, "--no-such-flag"], "--no-such-flag"),
    ];
    for (args, says) in &cases {
        let o = flock(args);
        assert_eq!(o.status.code(), Some(2), "flock {}: {}", args.join(" "), stderr(&o));
        assert!(stderr(&o).contains(says), "flock {}: `{}` does not say `{says}`", args.join(" "), stderr(&o));
        assert!(!Path::new(&out).exists(), "flock {} made its output folder", args.join(" "));
    }
    assert_eq!(
        std::fs::read_to_string(tmp.path("used/notes.txt")).ok().as_deref(),
        Some("mine"),
        "a refusal touched a folder"
    );
}

#[test]
fn an_output_folder_in_use_is_refused_and_force_empties_it() {
    let tmp = TempDir::new("force");
    let out = tmp.arg("run");
    let sim = |extra: &[&str]| {
        let mut args = vec!["sim", "scenarios/free-space.toml", "--set", "duration=0.1", "--quiet", "--out", &out];
        args.extend(extra);
        flock(&args)
    };
    assert!(sim(&[]).status.success());
    std::fs::write(tmp.path("run/stale.png"), "from an earlier run").expect("file");
    let again = sim(&[]);
    assert_eq!(again.status.code(), Some(2), "{}", stderr(&again));
    assert!(tmp.path("run/stale.png").exists(), "a refused run removed a file");
    let forced = sim(&["--force"]);
    assert!(forced.status.success(), "{}", stderr(&forced));
    assert!(!tmp.path("run/stale.png").exists(), "--force left an earlier file");
    assert!(tmp.path("run/summary.json").is_file() && tmp.path("run/.flock-output").is_file());
}

#[test]
fn json_prints_only_the_summary_on_stdout() {
    let tmp = TempDir::new("json");
    let out = tmp.arg("run");
    let o = flock(&["sim", "scenarios/free-space.toml", "--set", "duration=0.1", "--json", "--out", &out]);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("stdout is one JSON document");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path("run/summary.json")).expect("summary")).expect("JSON");
    assert_eq!(printed, written);
    assert_eq!(printed["controller"], "adaptive", "enum values as the file spells them");

    let guard = RunGuard::new("json");
    let out = tmp.arg("processes");
    let args = [
        "run",
        "scenarios/free-space.toml",
        "--set",
        "duration=0.05",
        "--json",
        "--run-id",
        guard.run(),
        "--out",
        &out,
    ];
    let o = flock(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed: serde_json::Value =
        serde_json::from_str(&stdout(&o)).expect("flock run's stdout is one JSON document");
    assert_eq!(printed["runtime"], "multi-process");
    assert!(!stderr(&o).contains('\u{1b}'), "colour escapes on a stderr that is no terminal: {}", stderr(&o));
    assert!(!tmp.path("processes/progress.bin").exists(), "the progress file is left behind");
    let log = std::fs::read_to_string(tmp.path("processes/logs/world.log")).expect("the world's log");
    let noise: Vec<&str> = log.lines().filter(|l| !l.contains(" INFO ")).collect();
    assert!(noise.is_empty(), "warnings in the world's log of a run without faults: {noise:?}");
}

#[test]
fn the_human_summary_says_where_everything_is() {
    let tmp = TempDir::new("human");
    let out = tmp.arg("run");
    let o = flock(&["sim", "scenarios/case1-split.toml", "--set", "duration=3", "--out", &out]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for part in [
        "case1-split: 120 sensors, 1500 ticks of 0.002 s",
        "ticks/s",
        "connected at",
        "group of target 2: 60 sensors",
        "run directory: ",
    ] {
        assert!(text.contains(part), "`{part}` not in\n{text}");
    }
    assert!(!text.contains("Some(") && !text.contains("None"), "Option wrappers in\n{text}");
}

#[test]
fn plot_draws_the_figures_of_a_run_again_from_its_files() {
    let tmp = TempDir::new("plot");
    let run = tmp.arg("run");
    let o = flock(&[
        "sim",
        "scenarios/case1-split.toml",
        "--set",
        "duration=3",
        "--set",
        "partition=rs",
        "--quiet",
        "--out",
        &run,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let again = tmp.arg("again");
    let o = flock(&["plot", &run, "--out", &again]);
    assert!(o.status.success(), "{}", stderr(&o));
    for file in [
        "snapshots.png",
        "snapshots.svg",
        "timeseries.png",
        "timeseries.svg",
        "groups.png",
        "groups.svg",
        "replay.html",
    ] {
        let (a, b) =
            (std::fs::read(tmp.path(&format!("run/{file}"))), std::fs::read(tmp.path(&format!("again/{file}"))));
        assert!(a.is_ok() && a.ok() == b.ok(), "{file} drawn again differs from the run's");
    }
    let svg = std::fs::read_to_string(tmp.path("run/snapshots.svg")).expect("svg");
    assert!(svg.contains("--set partition=rs"), "the title names the override");

    let other = tmp.arg("other");
    let o = flock(&["plot", &run, "--snapshots", "0.5,2.9", "--out", &other]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(tmp.path("other/snapshots.svg")).expect("svg");
    assert!(svg.contains("t = 0.50 s") && svg.contains("t = 2.90 s"), "the snapshots asked for");
    let o = flock(&["plot", &run, "--snapshots", "7", "--out", &tmp.arg("late")]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn compare_tells_identical_runs_from_different_ones() {
    let tmp = TempDir::new("compare");
    let sim = |name: &str, seed: &str| {
        let out = tmp.arg(name);
        let o = flock(&[
            "sim",
            "scenarios/free-space.toml",
            "--set",
            "duration=0.2",
            "--seed",
            seed,
            "--quiet",
            "--out",
            &out,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        out
    };
    let (a, b, c) = (sim("a", "1"), sim("b", "1"), sim("c", "2"));
    let o = flock(&["compare", &a, &b, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let same: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(same["identical"], true);
    let o = flock(&["compare", &a, &c]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("trajectory.csv: differ from line 2") && text.contains("the runs differ"), "{text}");
    assert!(text.lines().any(|l| l.starts_with("seed") && l.contains('≠')), "{text}");
}

#[test]
fn completions_and_the_manual_come_from_the_command_line_definitions() {
    let o = flock(&["completions", "bash"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("flock") && stdout(&o).contains("--snapshots"), "bash completion names the options");
    let tmp = TempDir::new("man");
    let o = flock(&["man", "--out", &tmp.arg("man")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = std::fs::read_to_string(tmp.path("man/flock-sim.1")).expect("a page per command");
    assert!(page.contains(".TH") && page.contains("\\-\\-force"), "{page}");
}
