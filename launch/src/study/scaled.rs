//! A scenario scaled to n sensors at the same density, for the scaling studies.
//!
//! With `s = √(n/n₀)` (n₀ the scenario's own count):
//! - the box `random_box` grows by `s` about its lower corner, and so does every target's
//!   starting point, so the targets keep their place relative to the sensors;
//! - the sensors start on a square grid over that box at the scenario's density, each moved
//!   by up to 4 % of a cell from its node (seeded). A uniform random placement leaves sensors
//!   isolated at large n, and an SGGP election then waits for its timeouts;
//! - the time from the first target event to each later one (and to the end) grows by `√s`.
//!   The rounds an SGGP session needs grow with the hop diameter, which grows with `s`, but
//!   far more slowly than `s` rounds (measured: docs/performance.md).

use anyhow::Context;
use flock_core::draws::Draws;
use flock_model::scenario::{BoxSpec, Scenario};
use flock_model::target::TargetPath;
use std::fmt::Write as _;
use std::path::Path;

/// `base` with `n` sensors, its initial states written to `states` (a CSV the scenario names).
pub fn scaled(base: &Scenario, n: usize, states: &Path) -> anyhow::Result<Scenario> {
    let Some(area) = base.sensors.random_box else {
        let why = "the scaling studies need sensors.random_box (its area sets the density), not initial_state";
        return Err(crate::commands::BadInput(format!("{}: sensors: {why}", base.name)).into());
    };
    let n0 = base.sensors.count.max(1);
    let s = (n as f64 / n0 as f64).sqrt();
    let grown = BoxSpec {
        min: area.min,
        max: [area.min[0] + (area.max[0] - area.min[0]) * s, area.min[1] + (area.max[1] - area.min[1]) * s],
    };
    std::fs::write(states, grid_states(&grown, n, base.seed))
        .with_context(|| format!("writing {}", states.display()))?;
    let mut scenario = base.clone();
    scenario.sensors.count = n;
    scenario.sensors.random_box = None;
    scenario.sensors.initial_state = Some(std::path::absolute(states).unwrap_or_else(|_| states.to_path_buf()));
    let about = |p: [f64; 2]| [area.min[0] + (p[0] - area.min[0]) * s, area.min[1] + (p[1] - area.min[1]) * s];
    let first = base.target_events().first().map_or(0.0, |&(tick, _)| tick as f64 * base.dt);
    let later = |t: f64| if t > first { first + (t - first) * s.sqrt() } else { t };
    for target in &mut scenario.targets {
        match &mut target.path {
            TargetPath::Line { start, .. } | TargetPath::Sine { start, .. } => *start = about(*start),
            TargetPath::Waypoints { points } => {
                for row in points {
                    [row[1], row[2]] = about([row[1], row[2]]);
                }
            }
        }
        target.appear = later(target.appear);
        target.disappear = target.disappear.map(later);
    }
    scenario.duration = later(base.duration);
    scenario.name = format!("{}-n{n}", base.name);
    Ok(scenario)
}

/// `id,qx,qy,px,py` rows of `n` sensors at rest on a square grid over `area`, row by row,
/// each moved by up to 4 % of a cell (drawn from `seed`).
fn grid_states(area: &BoxSpec, n: usize, seed: u64) -> String {
    let (w, h) = (area.max[0] - area.min[0], area.max[1] - area.min[1]);
    let cell = (w * h / n.max(1) as f64).sqrt();
    let columns = ((w / cell).round() as usize).max(1);
    let mut draws = Draws(seed);
    let mut jitter = || (draws.unit() - 0.5) * 0.08 * cell;
    let mut text = String::from("id,qx,qy,px,py\n");
    for id in 0..n {
        let (row, column) = (id / columns, id % columns);
        let x = area.min[0] + (column as f64 + 0.5) * cell + jitter();
        let y = area.min[1] + (row as f64 + 0.5) * cell + jitter();
        let _ = writeln!(text, "{id},{x:?},{y:?},0,0");
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_testkit::{shipped, TempDir};

    #[test]
    fn the_scaled_scenario_keeps_the_density_and_the_targets_place() {
        let tmp = TempDir::new("scaled");
        let base = shipped("traffic.toml", &[]);
        let area = base.sensors.random_box.expect("a box");
        for n in [base.sensors.count, 4 * base.sensors.count, 500] {
            let states = tmp.path(&format!("states-{n}.csv"));
            let s = scaled(&base, n, &states).expect("scales");
            let q = flock_model::initial::initial_states(&s).expect("the states load");
            assert_eq!(q.len(), n);
            let factor = (n as f64 / base.sensors.count as f64).sqrt();
            let side = (area.max[0] - area.min[0]) * factor;
            let inside = q.iter().filter(|x| (0.0..=side).contains(&x.q.x) && (0.0..=side * 1.02).contains(&x.q.y));
            assert_eq!(inside.count(), n, "every sensor in the grown box");
            let base_start = match base.targets[1].path {
                TargetPath::Line { start, .. } => start,
                _ => unreachable!("the traffic scenario's targets move on lines"),
            };
            let TargetPath::Line { start, .. } = s.targets[1].path else { unreachable!() };
            assert!((start[1] - base_start[1] * factor).abs() < 1e-9, "the target keeps its place");
            let gap = s.targets[1].disappear.expect("vanishes") - s.targets[1].appear;
            let base_gap = base.targets[1].disappear.expect("vanishes") - base.targets[1].appear;
            assert!((gap - base_gap * factor.sqrt()).abs() < 1e-9, "{gap} vs {base_gap}");
            assert!(flock_model::scenario::validate(&s).is_empty(), "{:?}", flock_model::scenario::validate(&s));
        }
    }
}
