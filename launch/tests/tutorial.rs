//! docs/tutorial.md stays true: the errors it quotes for a blank file are what `flock validate`
//! prints, and the scenario it ends with validates, splits and merges.

use flock_testkit::{workspace, TempDir};
use std::process::Command;

fn flock(args: &[&str], dir: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_flock")).args(args).current_dir(dir).output().expect("flock runs")
}

#[test]
fn the_errors_quoted_for_a_blank_file_are_those_flock_prints() {
    let doc = std::fs::read_to_string(workspace().join("docs/tutorial.md")).expect("the tutorial");
    let quoted: Vec<&str> = doc
        .lines()
        .skip_while(|l| !l.starts_with("$ flock validate my-split.toml"))
        .skip(1)
        .take_while(|l| !l.starts_with("```"))
        .collect();
    assert!(quoted.len() >= 4, "the tutorial quotes the errors of step 1");
    let tmp = TempDir::new("tutorial");
    std::fs::write(tmp.path("my-split.toml"), "name = \"my-split\"\nduration = 3.0\n").expect("write");
    let o = flock(&["validate", "my-split.toml"], &tmp.0);
    assert_eq!(o.status.code(), Some(2));
    let printed = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(printed.lines().collect::<Vec<_>>(), quoted);
}

#[test]
fn the_tutorials_scenario_splits_merges_and_ends_connected() {
    let tmp = TempDir::new("tutorial-run");
    let file = workspace().join("docs/tutorial/my-split.toml").display().to_string();
    let out = tmp.arg("run");
    let o = flock(&["sim", &file, "--json", "--out", &out], &workspace());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).expect("the summary");
    let done = |kind: &str| s[kind].as_array().map(|v| v.iter().filter(|x| !x["rounds_to_done"].is_null()).count());
    assert_eq!((done("splits"), done("merges")), (Some(1), Some(1)), "{s}");
    assert_eq!(s["groups"][0]["connected"], true, "{s}");
    assert_eq!(s["invariant_violations"].as_array().map(Vec::len), Some(0));
    assert!(s["min_obstacle_clearance"].as_f64().is_some_and(|c| c > 0.0), "a sensor entered an obstacle");
}
