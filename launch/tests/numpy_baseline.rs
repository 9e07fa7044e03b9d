//! `flock sim` under `sensing = "ideal"` agrees with the NumPy implementation of the paper's
//! equations (`baselines/numpy/flock.py`) to 1e-9 on every position and velocity after 200
//! steps of 20 sensors, and on the control at t = 0, on generated scenarios (obstacles, target,
//! initial states, options) with both control laws and both integrators.
//!
//! Needs python3 with NumPy; without them the tests say so on stderr and pass, unless
//! `FLOCK_REQUIRE_NUMPY=1` (set by CI), which makes a missing NumPy a failure.

#[allow(dead_code)]
mod support;

use flock_core::draws::Draws;
use flock_testkit::{workspace, TempDir};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::process::Command;
use support::{flock_sim, read};

const SENSORS: usize = 20;
const STEPS: u64 = 200;
const DT: f64 = 0.002;

/// Whether python3 with NumPy is here; says so on stderr when not (and fails under
/// `FLOCK_REQUIRE_NUMPY=1`).
fn numpy_present() -> bool {
    let found = Command::new("python3").args(["-c", "import numpy"]).output().is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var_os("FLOCK_REQUIRE_NUMPY").is_none(),
            "FLOCK_REQUIRE_NUMPY is set but python3 has no NumPy"
        );
        eprintln!("SKIPPED: python3 with NumPy not found; the NumPy agreement test did not run");
    }
    found
}

/// A generated case: 20 sensors in a 30 × 30 box with random velocities, a target crossing
/// towards a disc in their way, a wall below, and options drawn from the seed.
fn write_case(tmp: &TempDir, seed: u64, controller: &str, integrator: &str) -> String {
    let mut draws = Draws(seed);
    let mut uniform = |lo: f64, hi: f64| lo + (hi - lo) * draws.unit();
    let mut initial = String::from("id,qx,qy,px,py\n");
    for id in 0..SENSORS {
        let (qx, qy, px, py) = (uniform(0.0, 30.0), uniform(0.0, 30.0), uniform(-4.0, 4.0), uniform(-4.0, 4.0));
        writeln!(initial, "{id},{qx:?},{qy:?},{px:?},{py:?}").expect("a String takes it");
    }
    let (disc_x, disc_y, radius) = (uniform(34.0, 42.0), uniform(5.0, 25.0), uniform(4.0, 9.0));
    let (vx, vy) = (uniform(20.0, 60.0), uniform(-5.0, 5.0));
    let wall_y = uniform(-4.0, -1.0);
    let options = [
        "",
        "navigation = \"sigma1\"\n",
        "target_velocity = \"finite-difference\"\n",
        "[adaptive]\ngradient_bump = \"literal\"\nc_a = 1.5\n",
        "[adaptive]\nconsensus = false\n",
    ];
    let option = options[(seed as usize) % options.len()];
    let (top, adaptive) = option.split_at(option.find('[').unwrap_or(option.len()));
    let name = format!("case-{seed}-{controller}-{integrator}");
    std::fs::write(tmp.path(&format!("{name}.csv")), initial).expect("initial states");
    let scenario = format!(
        r#"name = "{name}"
seed = {seed}
dt = {DT}
duration = {duration}
controller = "{controller}"
integrator = "{integrator}"
sensing = "ideal"
{top}
[sensors]
count = {SENSORS}
initial_state = "{name}.csv"

[flocking]
d = 7.0
k = 1.2
r_prime = 5.0

[gains]
c1_alpha = 60.0
c1_beta = 1500.0
c1_mt = 4.0
c1_alpha_weak = 30.0
c1_mt_weak = 8.0

{adaptive}
[[targets]]
id = 0
path = {{ kind = "line", start = [50.0, 15.0], velocity = [{vx:?}, {vy:?}] }}

[[obstacles]]
kind = "circle"
centre = [{disc_x:?}, {disc_y:?}]
radius = {radius:?}

[[obstacles]]
kind = "wall"
point = [0.0, {wall_y:?}]
normal = [0.0, 1.0]
"#,
        duration = STEPS as f64 * DT,
    );
    let path = tmp.arg(&format!("{name}.toml"));
    std::fs::write(&path, scenario).expect("scenario");
    path
}

/// Rows of a CSV with a header, each as column → value.
fn rows(text: &str) -> Vec<BTreeMap<String, String>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    lines.map(|l| header.iter().map(|h| h.to_string()).zip(l.split(',').map(str::to_string)).collect()).collect()
}

fn number(row: &BTreeMap<String, String>, column: &str) -> f64 {
    row[column].parse().unwrap_or_else(|e| panic!("{column} = {:?}: {e}", row[column]))
}

/// The largest difference between the NumPy baseline and `flock sim`'s run in `dir`: over
/// positions and velocities at tick 200, and over the controls at t = 0 (`(p(1) − p(0))/dt`
/// of the trajectory; both schemes apply `p += u·dt` once per tick).
fn largest_differences(scenario: &str, dir: &str, tmp: &TempDir, tag: &str) -> (f64, f64) {
    let out = tmp.arg(&format!("numpy-{tag}.csv"));
    let script = workspace().join("baselines/numpy/flock.py");
    let output = Command::new("python3")
        .arg(&script)
        .args([scenario, "--steps", &STEPS.to_string(), "--out", &out])
        .output()
        .expect("python3 runs");
    assert!(output.status.success(), "flock.py: {}", String::from_utf8_lossy(&output.stderr));
    let baseline = rows(&std::fs::read_to_string(&out).expect("baseline output"));
    let trajectory = rows(&String::from_utf8(read(dir, "trajectory.csv")).expect("utf-8"));
    let at = |tick: u64| -> BTreeMap<String, &BTreeMap<String, String>> {
        trajectory.iter().filter(|r| r["tick"] == tick.to_string()).map(|r| (r["id"].clone(), r)).collect()
    };
    let (start, next, end) = (at(0), at(1), at(STEPS));
    assert_eq!((start.len(), end.len(), baseline.len()), (SENSORS, SENSORS, SENSORS), "every sensor in both");
    let (mut states, mut controls) = (0.0f64, 0.0f64);
    for b in &baseline {
        let id = &b["id"];
        for column in ["qx", "qy", "px", "py"] {
            states = states.max((number(end[id], column) - number(b, column)).abs());
        }
        for (p, u) in [("px", "ux0"), ("py", "uy0")] {
            let rust = (number(next[id], p) - number(start[id], p)) / DT;
            controls = controls.max((rust - number(b, u)).abs());
        }
    }
    (states, controls)
}

#[test]
fn flock_sim_under_ideal_sensing_agrees_with_the_numpy_baseline() {
    if !numpy_present() {
        return;
    }
    let tmp = TempDir::new("numpy");
    let (mut seen_shrink, mut largest) = (false, 0.0f64);
    for seed in 1..=5u64 {
        for controller in ["adaptive", "regular"] {
            for integrator in ["explicit-euler", "semi-implicit-euler"] {
                let tag = format!("{seed}-{controller}-{integrator}");
                let scenario = write_case(&tmp, seed, controller, integrator);
                let dir = flock_sim(&tmp, &scenario, &["output.record_every=1"], &tag);
                let (states, controls) = largest_differences(&scenario, &dir, &tmp, &tag);
                assert!(states <= 1e-9, "{tag}: positions or velocities differ by {states:e} after {STEPS} steps");
                assert!(controls <= 1e-9, "{tag}: the control at t = 0 differs by {controls:e}");
                largest = largest.max(states).max(controls);
                let trajectory = String::from_utf8(read(&dir, "trajectory.csv")).expect("utf-8");
                seen_shrink |= rows(&trajectory).iter().any(|r| number(r, "d_i") < 6.9);
            }
        }
    }
    assert!(seen_shrink, "the cases exercise the adaptive shrinking (22)-(25)");
    eprintln!("largest difference over every case: {largest:e}");
}

#[test]
fn the_comparison_tells_beacon_sensing_from_the_papers_model() {
    if !numpy_present() {
        return;
    }
    let tmp = TempDir::new("numpy-beacon");
    let scenario = write_case(&tmp, 1, "adaptive", "explicit-euler");
    // The same case as sensors with one round of delay learn it: far beyond 1e-9 apart.
    let dir = flock_sim(&tmp, &scenario, &["output.record_every=1", "sensing=beacon"], "beacon");
    let (states, _) = largest_differences(&scenario, &dir, &tmp, "beacon");
    assert!(states > 1e-6, "beacon sensing differs from the paper's model by only {states:e}");
}
