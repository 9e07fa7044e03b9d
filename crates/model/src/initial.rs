//! Initial states of the sensors: uniform at random in a box, or read from a CSV file.

use crate::scenario::{Scenario, ScenarioError};
use flock_core::Vec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// A sensor's position and velocity at tick 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialState {
    /// Position.
    pub q: Vec2,
    /// Velocity.
    pub p: Vec2,
}

/// The initial states of `scenario`, by sensor id. Random states depend only on the seed.
///
/// Random positions are numbered along rows of square cells of width r (bottom to top, left to
/// right within a row): the placement is as uniform as before, but sensors with nearby ids are
/// near each other, so the per-id arrays of the runtimes stay local in memory (docs/results.md
/// measures the effect on large runs).
pub fn initial_states(scenario: &Scenario) -> Result<Vec<InitialState>, ScenarioError> {
    let sensors = &scenario.sensors;
    if let Some(path) = &sensors.initial_state {
        return read_csv(path, sensors.count);
    }
    let Some(b) = sensors.random_box else {
        return Err(ScenarioError::InitialState {
            path: "<scenario>".into(),
            line: 0,
            message: "no initial states".into(),
        });
    };
    let mut rng = ChaCha8Rng::seed_from_u64(scenario.seed);
    let mut states: Vec<InitialState> = (0..sensors.count)
        .map(|_| {
            let q = Vec2::new(rng.gen_range(b.min[0]..b.max[0]), rng.gen_range(b.min[1]..b.max[1]));
            let speed = rng.gen_range(0.0..=sensors.max_initial_speed);
            let angle = rng.gen_range(0.0..std::f64::consts::TAU);
            let p = if speed > 0.0 { Vec2::new(angle.cos(), angle.sin()) * speed } else { Vec2::zeros() };
            InitialState { q, p }
        })
        .collect();
    let cell = scenario.flocking.r();
    let row_and_column =
        |s: &InitialState| (((s.q.y - b.min[1]) / cell).floor() as i64, ((s.q.x - b.min[0]) / cell).floor() as i64);
    states.sort_by_key(row_and_column);
    Ok(states)
}

/// Reads `id,qx,qy,px,py` rows; ids must be exactly `0..count`, each once.
pub fn read_csv(path: &Path, count: usize) -> Result<Vec<InitialState>, ScenarioError> {
    let fail = |line: usize, message: String| ScenarioError::InitialState { path: path.to_path_buf(), line, message };
    // About 120 bytes a row at most for any sensor count allowed.
    let limit = 256 * (count as u64 + 1) + 4096;
    let text = crate::scenario::read_text(path, limit).map_err(|e| fail(0, format!("cannot read: {e}")))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let header: Vec<&str> = lines.next().map(|(_, l)| l.split(',').map(str::trim).collect()).unwrap_or_default();
    const COLUMNS: [&str; 5] = ["id", "qx", "qy", "px", "py"];
    if header != COLUMNS {
        return Err(fail(1, format!("header must be `{}`, found `{}`", COLUMNS.join(","), header.join(","))));
    }
    let mut states: Vec<Option<InitialState>> = vec![None; count];
    for (index, line) in lines {
        let n = index + 1;
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != COLUMNS.len() {
            return Err(fail(n, format!("expected {} columns, found {}", COLUMNS.len(), cells.len())));
        }
        let id: usize = cells[0].parse().map_err(|_| fail(n, format!("id = `{}`: not a sensor id", cells[0])))?;
        let mut values = [0.0; 4];
        for (k, cell) in cells[1..].iter().enumerate() {
            let x: f64 = cell.parse().map_err(|_| fail(n, format!("{} = `{cell}`: not a number", COLUMNS[k + 1])))?;
            if !x.is_finite() {
                return Err(fail(n, format!("{} = {cell}: must be finite", COLUMNS[k + 1])));
            }
            values[k] = x;
        }
        let slot = states
            .get_mut(id)
            .ok_or_else(|| fail(n, format!("id = {id}: ids must be 0..{count} (sensors.count = {count})")))?;
        if slot.is_some() {
            return Err(fail(n, format!("id = {id}: appears twice")));
        }
        *slot = Some(InitialState { q: Vec2::new(values[0], values[1]), p: Vec2::new(values[2], values[3]) });
    }
    states
        .into_iter()
        .enumerate()
        .map(|(id, s)| s.ok_or_else(|| fail(0, format!("id = {id}: missing (sensors.count = {count})"))))
        .collect()
}
