//! Extreme values in scenario files and options, generated: `flock validate`, `flock sim` and
//! `flock run` refuse them with exit status 2 and a message naming the field, or run correctly
//! (every position finite, the summary complete); never a panic, an abort or a hang.

#[allow(dead_code)]
mod support;

use flock_testkit::{RunGuard, TempDir};
use proptest::prelude::*;
use support::{args, launch, read, WATCHDOG};

/// Numeric fields of `scenarios/free-space.toml` and the rest of a scenario.
const FIELDS: [&str; 22] = [
    "sensors.count",
    "sensors.max_initial_speed",
    "sensors.random_box.min",
    "sensors.random_box.max",
    "dt",
    "duration",
    "seed",
    "beacon_timeout_rounds",
    "flocking.d",
    "flocking.k",
    "flocking.epsilon",
    "flocking.a",
    "flocking.b",
    "flocking.h_alpha",
    "flocking.r_prime",
    "gains.c1_alpha",
    "gains.c1_beta",
    "gains.c2_mt",
    "adaptive.c_a",
    "radio.range",
    "output.record_every",
    "metrics.tracking_threshold",
];

/// Values at and beyond every bound: huge, tiny, negative, not numbers, too large integers.
const VALUES: [&str; 18] = [
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "0",
    "-1",
    "1e-308",
    "1e6",
    "-1e6",
    "1e7",
    "4294967296",
    "18446744073709551615",
    "1",
    "0.5",
    "[1e308, 1e308]",
    "[-1e6, 1e6]",
    "\"x\"",
];

/// The exit status, and stderr, of `flock args…` (panics past the watchdog: a hang).
fn flock(tmp: &TempDir, all: &[String], tag: &str) -> (Option<i32>, String) {
    let (status, err) = launch(all, tmp.path(&format!("{tag}.err"))).wait(WATCHDOG);
    assert!(!err.contains("panicked") && status.code() != Some(101), "a panic: {err}");
    assert!(status.code().is_some(), "killed by a signal (an abort?): {err}");
    (status.code(), err)
}

/// Asserts that the run in `dir` is correct as far as can be told from outside: complete, and
/// every position and velocity finite.
fn assert_correct_run(dir: &str) {
    let summary: serde_json::Value = serde_json::from_slice(&read(dir, "summary.json")).expect("summary");
    assert_eq!(summary["completed"], true);
    let text = String::from_utf8(read(dir, "trajectory.csv")).expect("utf-8");
    for line in text.lines().skip(1) {
        for cell in line.split(',').skip(3).take(4) {
            let x: f64 = cell.parse().unwrap_or(f64::NAN);
            assert!(x.is_finite(), "a state that is not a finite number: {line}");
        }
    }
}

/// `verb SCENARIO --set …`: a small, short free-space run with `field = value` on top.
fn command(verb: &str, dir: &str, field: &str, value: &str) -> Vec<String> {
    let mut all = args(&[verb, "scenarios/free-space.toml"]);
    if verb != "validate" {
        all.extend(args(&["--quiet", "--out", dir]));
    }
    all.extend(args(&["--set", "sensors.count=8", "--set", "duration=0.1"]));
    all.extend(args(&["--set", &format!("{field}={value}")]));
    all
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn extreme_values_are_refused_or_run_correctly(field in 0..FIELDS.len(), value in 0..VALUES.len()) {
        let (field, value) = (FIELDS[field], VALUES[value]);
        let tmp = TempDir::new("extreme");
        let (code, err) = flock(&tmp, &command("validate", "", field, value), "validate");
        prop_assert!(code == Some(0) || code == Some(2), "{field}={value}: validate exits {code:?}: {err}");
        if code == Some(2) {
            prop_assert!(err.contains(field.split('.').next_back().unwrap_or(field)) || err.contains("--set"),
                "{field}={value}: the message names the field: {err}");
        }
        // A long duration is valid and runs long (1e6 s is 5·10⁸ ticks): not a hang to wait for.
        let long = field == "duration" && value.parse::<f64>().is_ok_and(|d| d > 1.0);
        prop_assume!(!(long && code == Some(0)));
        let dir = tmp.arg("sim");
        let (sim, err) = flock(&tmp, &command("sim", &dir, field, value), "sim");
        prop_assert_eq!(sim, code, "{}={}: sim and validate agree: {}", field, value, err);
        if sim == Some(0) {
            assert_correct_run(&dir);
        }
    }
}

#[test]
fn flock_run_refuses_extreme_values_and_options_or_runs_correctly() {
    let tmp = TempDir::new("extreme-run");
    let cases: [(&str, &str, &[&str]); 6] = [
        ("sensors.max_initial_speed", "1e308", &[]),
        ("sensors.random_box.max", "[1e308, 1e308]", &[]),
        ("flocking.d", "1e6", &[]),
        ("sensors.max_initial_speed", "1e6", &[]),
        ("duration", "0.1", &["--max-listeners", "0"]),
        ("duration", "0.1", &["--max-listeners", "18446744073709551615"]),
    ];
    for (k, (field, value, extra)) in cases.into_iter().enumerate() {
        let guard = RunGuard::new(&format!("extreme-{k}"));
        let dir = tmp.arg(&format!("run-{k}"));
        let mut all = command("run", &dir, field, value);
        all.extend(args(&["--run-id", guard.run()]));
        all.extend(args(extra));
        let (code, err) = flock(&tmp, &all, &format!("run-{k}"));
        assert!(code == Some(0) || code == Some(2), "{field}={value} {extra:?}: exit {code:?}: {err}");
        if code == Some(0) {
            assert_correct_run(&dir);
        } else {
            assert!(!std::path::Path::new(&dir).exists(), "a refused run makes no run directory");
        }
        support::assert_nothing_left(&guard);
    }
}
