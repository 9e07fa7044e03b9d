//! The instants the snapshot figure shows by default: the start, the end, the quarters
//! between, and the key moments a reader looks for (each target closest to the obstacles,
//! which is when the network is in the gap; a little after each target event, when the split
//! or merge has taken shape), at most [`MOST_SNAPSHOTS`].

use flock_model::scenario::Scenario;

/// Most instants in the figure (its close-ups share the lower half).
pub const MOST_SNAPSHOTS: usize = 6;

/// How long after a target event its snapshot is taken (s): SGGP moves a group within about a
/// second, and the groups have drawn apart by then.
const AFTER_EVENT_S: f64 = 1.0;

/// The ticks of the snapshot figure: `output.snapshots` if given, else the key moments.
pub fn snapshot_ticks(scenario: &Scenario) -> Vec<u64> {
    let steps = scenario.steps();
    let tick = |t: f64| ((t / scenario.dt).round().max(0.0) as u64).min(steps);
    if !scenario.output.snapshots.is_empty() {
        return scenario.output.snapshots.iter().map(|&t| tick(t)).collect();
    }
    let duration = steps as f64 * scenario.dt;
    let mut key: Vec<u64> = closest_to_obstacles(scenario, duration).into_iter().map(tick).collect();
    key.extend(scenario.target_events().iter().map(|&(k, _)| tick(k as f64 * scenario.dt + AFTER_EVENT_S)));
    key.sort_unstable();
    key.dedup();
    key.truncate(MOST_SNAPSHOTS - 2);
    // The start, the end and the quarters between, unless a key moment is close to one:
    // instants closer than a twentieth of the run show the same picture twice.
    let close = (steps / 20).max(1);
    let even = (0..5).map(|k| steps * k / 4);
    let mut ticks: Vec<u64> = even
        .enumerate()
        .filter(|&(k, t)| k == 0 || k == 4 || key.iter().all(|&m| m.abs_diff(t) >= close))
        .map(|(_, t)| t)
        .collect();
    ticks.extend(key.iter().filter(|&&m| m != 0 && m != steps));
    ticks.sort_unstable();
    ticks.dedup();
    while ticks.len() > MOST_SNAPSHOTS {
        // Drop a quarter point first (the first one left that is not a key moment or an end).
        match ticks.iter().position(|t| *t != 0 && *t != steps && !key.contains(t)) {
            Some(k) => ticks.remove(k),
            None => ticks.remove(ticks.len() - 2),
        };
    }
    ticks
}

/// For each target, the time it is closest to an obstacle's surface while present (sampled
/// every tenth of a second), if there are obstacles.
fn closest_to_obstacles(scenario: &Scenario, duration: f64) -> Vec<f64> {
    let obstacles = scenario.obstacles();
    if obstacles.is_empty() {
        return Vec::new();
    }
    let samples = (duration / 0.1).ceil().max(1.0) as usize;
    scenario
        .targets
        .iter()
        .filter_map(|target| {
            (0..=samples)
                .map(|k| (k as f64 * duration / samples as f64).min(duration))
                .filter(|&t| target.is_active(t))
                .map(|t| {
                    let q = target.path.position(t);
                    let clearance = obstacles.iter().map(|o| o.clearance(&q)).fold(f64::INFINITY, f64::min);
                    (t, clearance)
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(t, _)| t)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(extra: &str) -> Scenario {
        let text = format!(
            "name = \"t\"\nduration = 4.0\n[sensors]\ncount = 5\nrandom_box = {{ min = [0.0, 0.0], max = [10.0, 10.0] }}\n\
             [flocking]\nd = 7.0\nk = 1.2\nr_prime = 5.0\n[gains]\nc1_alpha = 30.0\nc1_beta = 1500.0\nc1_mt = 3.0\n\
             [[targets]]\nid = 0\npath = {{ kind = \"line\", start = [0.0, 0.0], velocity = [100.0, 0.0] }}\n{extra}"
        );
        flock_model::scenario::from_toml_str(&text, std::path::Path::new("t.toml"), &[]).expect("valid")
    }

    #[test]
    fn the_quarters_without_key_moments() {
        assert_eq!(snapshot_ticks(&scenario("")), vec![0, 500, 1000, 1500, 2000]);
    }

    #[test]
    fn the_gap_and_a_split_are_shown() {
        let obstacle = "[[obstacles]]\nkind = \"circle\"\ncentre = [250.0, 30.0]\nradius = 20.0\n";
        let second = "[[targets]]\nid = 1\nappear = 1.0\npath = { kind = \"line\", start = [0.0, 50.0], velocity = [100.0, 0.0] }\n";
        let ticks = snapshot_ticks(&scenario(&format!("{obstacle}{second}")));
        assert!(ticks.contains(&1250), "the target is closest to the obstacle at 2.5 s: {ticks:?}");
        assert!(ticks.contains(&1000), "a second after target 1 appears: {ticks:?}");
        assert_eq!((ticks[0], ticks[ticks.len() - 1]), (0, 2000));
        assert!(ticks.len() <= MOST_SNAPSHOTS && ticks.windows(2).all(|w| w[0] < w[1]), "{ticks:?}");
    }

    #[test]
    fn given_times_are_kept() {
        let mut s = scenario("");
        s.output.snapshots = vec![0.5, 3.0];
        assert_eq!(snapshot_ticks(&s), vec![250, 1500]);
    }
}
