//! Every kind of bad scenario input gives its own clear error naming the field and the value.

use flock_model::scenario::{from_toml_str, ScenarioError};
use std::path::Path;

const VALID: &str = r#"
name = "t"
duration = 0.1
[sensors]
count = 5
random_box = { min = [0.0, 0.0], max = [10.0, 10.0] }
[flocking]
d = 7.0
k = 1.2
r_prime = 5.0
[gains]
c1_alpha = 30.0
c1_beta = 1500.0
c1_mt = 3.0
[[targets]]
id = 0
path = { kind = "line", start = [0.0, 0.0], velocity = [1.0, 0.0] }
[[obstacles]]
kind = "circle"
centre = [50.0, 0.0]
radius = 5.0
"#;

fn load(text: &str, overrides: &[&str]) -> Result<flock_model::scenario::Scenario, ScenarioError> {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    from_toml_str(text, Path::new("bad.toml"), &overrides)
}

/// The message of the error for `overrides` applied to the valid scenario.
fn error_for(overrides: &[&str]) -> String {
    match load(VALID, overrides) {
        Ok(_) => panic!("{overrides:?} was accepted"),
        Err(e) => e.to_string(),
    }
}

fn assert_names(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "`{message}` does not mention `{part}`");
    }
    for line in message.lines() {
        assert!(line.starts_with("bad.toml") || line.contains("(on bad.toml)"), "`{line}` does not name the file");
    }
}

#[test]
fn the_valid_scenario_loads() {
    let s = load(VALID, &[]).expect("valid");
    assert_eq!(s.sensors.count, 5);
    assert_eq!(s.steps(), 50);
    assert_eq!(s.radio_range(), 1.25 * 8.4);
}

#[test]
fn each_rule_has_its_own_message() {
    let cases: &[(&[&str], &[&str])] = &[
        (&["flocking.h_alpha=1.5"], &["flocking.h_alpha = 1.5", "(0, 1)"]),
        (&["flocking.h_beta=0"], &["flocking.h_beta = 0", "(0, 1)"]),
        (&["flocking.a=6.0"], &["flocking.a = 6", "must not exceed b"]),
        (&["flocking.d=-1"], &["flocking.d = -1", "> 0"]),
        (&["flocking.d=0"], &["flocking.d = 0", "> 0"]),
        (&["flocking.k=1"], &["flocking.k = 1", "must exceed 1"]),
        (&["dt=0"], &["dt = 0", "> 0"]),
        (&["dt=nan"], &["dt = NaN", "finite"]),
        (&["duration=-2"], &["duration = -2"]),
        (&["sensors.count=0"], &["sensors.count = 0", "[1, 1000000]"]),
        (&["sensors.count=1000000000"], &["sensors.count = 1000000000", "[1, 1000000]"]),
        (&["sensors.random_box.max=[1e308, 10.0]"], &["sensors.random_box.max[0] = 1e308", "within ±1e6"]),
        (&["sensors.max_initial_speed=1e308"], &["sensors.max_initial_speed = 1e308", "at most 1e6"]),
        (&["name=\"../../../tmp/x\""], &["name = \"../../../tmp/x\"", "A-Z a-z 0-9 . _ -"]),
        (&["gains.c1_alpha=inf"], &["gains.c1_alpha = inf", "finite"]),
        (&["gains.c2_mt=-1"], &["gains.c2_mt = -1", "≥ 0"]),
        (&["radio.range=5"], &["radio.range = 5", "at least the active range"]),
        (&["obstacles.0.radius=0"], &["obstacles[0].radius = 0"]),
        (&["targets.0.appear=2", "targets.0.disappear=1"], &["targets[0].disappear = 1", "after appear"]),
        (&["sensors.random_box.max=[10.0, -1.0]"], &["sensors.random_box.max[1] = -1", "exceed min"]),
        (&["metrics.tracking_threshold=0"], &["metrics.tracking_threshold = 0"]),
        (&["output.record_every=0"], &["output.record_every = 0"]),
        (&["output.snapshots=[9.0]"], &["output.snapshots[0] = 9", "duration"]),
        (&["faults.loss=1.5"], &["faults.loss = 1.5", "probability"]),
        (&["faults.duplicate=-0.1"], &["faults.duplicate = -0.1", "probability"]),
        (&["faults.crashes=[{ sensor = 999, round = 5 }]"], &["faults.crashes[0].sensor = 999", "no such sensor"]),
        (&["faults.crashes=[{ sensor = 1, round = 5, restart_round = 5 }]"], &["faults.crashes[0].restart_round = 5"]),
        (
            &["faults.partitions=[{ start_round = 9, end_round = 3, side = [0] }]"],
            &["faults.partitions[0].end_round = 3", "exceed start_round"],
        ),
    ];
    for (overrides, parts) in cases {
        assert_names(&error_for(overrides), parts);
    }
}

/// Every rule of `[[faults.processes]]`: the fields each kind needs, in range, and none of the
/// fields of other kinds.
#[test]
fn each_process_fault_rule_has_its_own_message() {
    let p = |entry: &str| format!("faults.processes=[{{ {entry} }}]");
    let cases: &[(String, &[&str])] = &[
        (p("sensor = 9, kind = \"slow\", extra_ms = 5"), &["faults.processes[0].sensor = 9", "no such sensor"]),
        (p("sensor = 1, kind = \"forge\""), &["faults.processes[0].claims", "needs the id"]),
        (p("sensor = 1, kind = \"forge\", claims = 1"), &["faults.processes[0].claims = 1", "another sensor"]),
        (p("sensor = 1, kind = \"forge\", claims = 7"), &["faults.processes[0].claims = 7", "no such sensor"]),
        (p("sensor = 1, kind = \"slow\""), &["faults.processes[0].extra_ms", "needs the extra time"]),
        (p("sensor = 1, kind = \"slow\", extra_ms = 0"), &["faults.processes[0].extra_ms = 0", "[1, 60000]"]),
        (p("sensor = 1, kind = \"flood\", per_round = 0"), &["faults.processes[0].per_round = 0", "[1, 10000]"]),
        (p("sensor = 1, kind = \"hang\", round = 9, resume_round = 9"), &["resume_round = 9", "exceed round"]),
        (p("sensor = 1, kind = \"hang\", round = 9, end_round = 20"), &["end_round = 20", "not a field of `hang`"]),
        (p("sensor = 1, kind = \"garbage\", extra_ms = 3"), &["extra_ms = 3", "not a field of `garbage`"]),
        (p("sensor = 1, kind = \"flood\", claims = 2"), &["claims = 2", "not a field of `flood`"]),
        (p("sensor = 1, kind = \"slow\", extra_ms = 2, resume_round = 4"), &["resume_round = 4", "of `slow`"]),
        (p("sensor = 1, kind = \"garbage\", round = 5, end_round = 5"), &["end_round = 5", "exceed round"]),
        (p("sensor = 1, kind = \"ignore-sigterm\", round = 5"), &["round = 5", "from the start"]),
        (
            "faults.processes=[{ sensor = 1, kind = \"flood\" }, { sensor = 1, kind = \"flood\" }]".to_string(),
            &["faults.processes[1].kind = flood", "earlier `flood` entry"],
        ),
        (
            "faults.processes=[{ sensor = 2, kind = \"hang\", round = 3 }]".to_string(),
            &["faults.processes[0].sensor = 2"],
        ),
    ];
    for (k, (entry, parts)) in cases.iter().enumerate() {
        // The last case is valid alone; with a crash of the same sensor it is not.
        let crash = "faults.crashes=[{ sensor = 2, round = 5 }]";
        let overrides: Vec<&str> = if k + 1 == cases.len() { vec![entry, crash] } else { vec![entry] };
        assert_names(&error_for(&overrides), parts);
    }
    assert_names(&error_for(&[&p("sensor = 1, kind = \"stall\"")]), &["unknown variant `stall`", "hang"]);
    assert_names(&error_for(&[&p("sensor = 1, kind = \"hang\", after = 3")]), &["unknown field `after`"]);
    let fine = [
        p("sensor = 1, kind = \"hang\", round = 9, resume_round = 30"),
        p("sensor = 1, kind = \"ignore-sigterm\""),
        p("sensor = 1, kind = \"garbage\", round = 3, end_round = 9, per_round = 4"),
        p("sensor = 1, kind = \"forge\", claims = 2, per_round = 2"),
        p("sensor = 1, kind = \"flood\", per_round = 10000"),
        p("sensor = 1, kind = \"slow\", extra_ms = 60000"),
    ];
    for entry in &fine {
        assert!(load(VALID, &[entry]).is_ok(), "{entry} is valid");
    }
}

/// The in-process runtime refuses process faults, naming each; `flock run`'s loading takes them.
#[test]
fn the_in_process_runtime_refuses_process_faults() {
    let dir = std::env::temp_dir().join(format!("flock-pf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("pf.toml");
    let faults = "\n[[faults.processes]]\nsensor = 1\nkind = \"flood\"\n[[faults.processes]]\nsensor = 2\nkind = \"ignore-sigterm\"\n";
    std::fs::write(&path, format!("{VALID}{faults}")).expect("write");
    let refused = flock_model::scenario::load_in_process(&path, &[]).expect_err("refused").to_string();
    for part in
        ["pf.toml", "faults.processes[0].kind = flood", "faults.processes[1].kind = ignore-sigterm", "flock run"]
    {
        assert!(refused.contains(part), "`{refused}` does not mention `{part}`");
    }
    let taken = flock_model::scenario::load(&path, &[]).expect("flock run loads it");
    assert_eq!(taken.faults.processes.len(), 2);
    assert!(!taken.faults.any(), "process faults are no message faults");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_fields_and_wrong_types_are_named() {
    assert_names(&error_for(&["flocking.dd=7"]), &["unknown field `dd`"]);
    assert_names(&error_for(&["controller=fancy"]), &["controller", "fancy"]);
    assert_names(&error_for(&["sensors.count=\"many\""]), &["count"]);
    let typo = VALID.replace("c1_alpha = 30.0", "c1_alhpa = 30.0");
    assert_names(&load(&typo, &[]).expect_err("typo").to_string(), &["c1_alhpa"]);
}

#[test]
fn malformed_overrides_are_reported_as_such() {
    let message = error_for(&["no-equals-sign"]);
    assert_names(&message, &["--set no-equals-sign", "key=value"]);
    let message = error_for(&["targets.7.appear=1"]);
    assert_names(&message, &["targets.7.appear", "out of range"]);
}

#[test]
fn every_broken_rule_is_listed_at_once() {
    match load(VALID, &["flocking.h_alpha=2", "dt=-1"]) {
        Err(ScenarioError::Invalid { errors, .. }) => {
            let fields: Vec<&str> = errors.iter().map(|e| e.field.as_str()).collect();
            assert!(fields.contains(&"flocking.h_alpha") && fields.contains(&"dt"), "{fields:?}");
        }
        other => panic!("expected Invalid, got {other:?}"),
    }
}

#[test]
fn initial_state_csv_errors_name_file_line_and_column() {
    let dir = std::env::temp_dir().join(format!("flock-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write csv");
        p
    };
    let scenario = |csv: &Path| {
        let text = VALID.replace(
            "random_box = { min = [0.0, 0.0], max = [10.0, 10.0] }",
            &format!("initial_state = {:?}", csv.display().to_string()),
        );
        let s = load(&text, &[]).expect("scenario valid");
        flock_model::initial::initial_states(&s)
    };
    let good = write("good.csv", "id,qx,qy,px,py\n0,0,0,0,0\n1,1,0,0,0\n2,2,0,0,0\n3,3,0,0,0\n4,4,0,0,0\n");
    assert_eq!(scenario(&good).expect("good csv").len(), 5);
    let cases = [
        ("header.csv", "id,x,y\n", "header must be"),
        ("number.csv", "id,qx,qy,px,py\n0,zero,0,0,0\n", "line 2: qx = `zero`"),
        ("twice.csv", "id,qx,qy,px,py\n0,0,0,0,0\n0,1,0,0,0\n", "line 3: id = 0: appears twice"),
        ("range.csv", "id,qx,qy,px,py\n9,0,0,0,0\n", "id = 9"),
        ("missing.csv", "id,qx,qy,px,py\n0,0,0,0,0\n", "missing"),
        ("nan.csv", "id,qx,qy,px,py\n0,NaN,0,0,0\n", "must be finite"),
    ];
    for (name, text, expect) in cases {
        let path = write(name, text);
        let message = scenario(&path).expect_err(name).to_string();
        assert!(message.contains(name) && message.contains(expect), "{name}: `{message}`");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Mistakes on distinct fields of [`VALID`], each with what its error line must say: a typo'd
/// field, a wrong type, an unknown value of an enum, a missing required field, a broken rule.
const MISTAKES: [(&str, &str, &str); 10] = [
    ("colour = 3\n", "", "colour = 3: unknown field `colour`"),
    ("controller = \"adaptve\"\n", "", "controller = \"adaptve\": unknown variant `adaptve`"),
    ("dt = \"fast\"\n", "", "dt = \"fast\": invalid type: string \"fast\", expected f64"),
    ("", "d = 7.0", "flocking.d: is required and missing"),
    ("", "count = 5", "sensors.count: is required and missing"),
    ("", "k = 1.2", "flocking.k: is required and missing"),
    ("", "duration = 0.1", "duration: is required and missing"),
    ("", "c1_alpha = 30.0", "gains.c1_alpha: is required and missing"),
    ("", "radius = 5.0", "obstacles[0]"),
    ("beacon_timeout_rounds = -3\n", "", "beacon_timeout_rounds = -3"),
];

/// [`VALID`] with the mistakes whose bit is set in `chosen`: lines put at the top, lines taken out.
fn with_mistakes(chosen: u32) -> String {
    let mut text = VALID.to_string();
    let mut top = String::new();
    for (k, (added, removed, _)) in MISTAKES.iter().enumerate() {
        if chosen & (1 << k) != 0 {
            top.push_str(added);
            if !removed.is_empty() {
                text = text.replacen(&format!("{removed}\n"), "", 1);
            }
        }
    }
    format!("{top}{text}")
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// Whatever mistakes a file makes, one load reports every one of them, one per line.
    #[test]
    fn every_mistake_of_a_file_is_reported_in_one_pass(chosen in 1u32..(1 << MISTAKES.len())) {
        let message = match load(&with_mistakes(chosen), &[]) {
            Ok(_) => panic!("mistakes {chosen:#b} were accepted"),
            Err(e) => e.to_string(),
        };
        for (k, (_, _, says)) in MISTAKES.iter().enumerate() {
            if chosen & (1 << k) != 0 {
                proptest::prop_assert!(
                    message.lines().any(|line| line.starts_with("bad.toml: ") && line.contains(says)),
                    "mistake {k} (`{says}`) not reported in\n{message}"
                );
            }
        }
        proptest::prop_assert_eq!(message.lines().count(), chosen.count_ones() as usize, "{}", message);
    }
}

#[test]
fn set_errors_are_named_as_such_beside_the_files() {
    let text = with_mistakes(0b11);
    let overrides = ["flocking.dd=3", "dt=-1", "no-equals-sign", "targets.0.appear=[1]"];
    let message = match load(&text, &overrides) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    let expected = [
        "bad.toml: colour = 3: unknown field",
        "bad.toml: controller = \"adaptve\": unknown variant",
        "--set flocking.dd=3 (on bad.toml): flocking.dd = 3: unknown field `dd`",
        "--set dt=-1 (on bad.toml): dt = -1: must be",
        "--set no-equals-sign (on bad.toml): expected key=value",
        "--set targets.0.appear=[1] (on bad.toml): targets[0].appear = [1]: invalid type",
    ];
    for part in expected {
        assert!(message.lines().any(|line| line.starts_with(part)), "no line starts with `{part}` in\n{message}");
    }
    assert_eq!(message.lines().count(), expected.len(), "{message}");
}
