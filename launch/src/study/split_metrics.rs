//! The metrics of Table 1 (Section 5.2.1) for one run: from the split on, for each group (its
//! final members), `D_tt` the distance its sensors travel until its centre first comes within
//! Θ_T of its target, `t_T` that time, and `t_F` the time until the variance of its edge
//! lengths falls below Θ_F for good (0 if it never rose above). Recorded tick by tick, computed
//! at the end, because a group's final members are known only then.

use flock_core::{TargetId, Vec2};
use flock_sim::{RunObserver, TickView};

/// Positions, active ranges and target positions of every tick from `from` on.
#[derive(Debug, Default)]
pub struct SplitRecorder {
    from: u64,
    dt: f64,
    ticks: Vec<Tick>,
    final_groups: Vec<TargetId>,
}

#[derive(Debug)]
struct Tick {
    q: Vec<Vec2>,
    range: Vec<f64>,
    targets: Vec<(TargetId, Vec2)>,
}

/// Table 1's figures for one group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupFigures {
    /// The target (group) id.
    pub target: TargetId,
    /// Its final size.
    pub size: usize,
    /// `D_tt` (length units).
    pub travelled: f64,
    /// `t_T` (s); `None` if the centre never came within Θ_T.
    pub tracking_time: Option<f64>,
    /// `t_F` (s); `None` if the variance never fell below Θ_F for good.
    pub formation_time: Option<f64>,
}

impl SplitRecorder {
    /// Records from tick `from` (the split event) on, at tick length `dt`.
    pub fn new(from: u64, dt: f64) -> Self {
        Self { from, dt, ..Self::default() }
    }

    /// The figures of `group` with thresholds Θ_T and Θ_F.
    pub fn figures(&self, group: TargetId, theta_t: f64, theta_f: f64) -> GroupFigures {
        let members: Vec<usize> = (0..self.final_groups.len()).filter(|&i| self.final_groups[i] == group).collect();
        let centre =
            |tick: &Tick| members.iter().fold(Vec2::zeros(), |a, &i| a + tick.q[i]) / members.len().max(1) as f64;
        let tracked = self.ticks.iter().position(|tick| {
            let target = tick.targets.iter().find(|t| t.0 == group);
            target.is_some_and(|t| (centre(tick) - t.1).norm() <= theta_t)
        });
        let until = tracked.unwrap_or(self.ticks.len().saturating_sub(1));
        let travelled = self.ticks[..=until.min(self.ticks.len().saturating_sub(1))]
            .windows(2)
            .map(|w| members.iter().map(|&i| (w[1].q[i] - w[0].q[i]).norm()).sum::<f64>())
            .sum();
        let above = self.ticks.iter().rposition(|tick| edge_length_variance(tick, &members) > theta_f);
        let formation_time = match above {
            None => Some(0.0),
            Some(k) if k + 1 < self.ticks.len() => Some((k + 1) as f64 * self.dt),
            Some(_) => None,
        };
        GroupFigures {
            target: group,
            size: members.len(),
            travelled,
            tracking_time: tracked.map(|k| k as f64 * self.dt),
            formation_time,
        }
    }
}

/// Variance of the lengths of the edges among `members` (an edge wherever either of two is
/// within the other's active range, as in the metrics); 0 without edges.
fn edge_length_variance(tick: &Tick, members: &[usize]) -> f64 {
    let (mut n, mut sum, mut squares) = (0usize, 0.0, 0.0);
    for (a, &i) in members.iter().enumerate() {
        for &j in &members[a + 1..] {
            let range = tick.range[i].max(tick.range[j]);
            let length = (tick.q[i] - tick.q[j]).norm();
            if length <= range {
                n += 1;
                sum += length;
                squares += length * length;
            }
        }
    }
    if n == 0 {
        return 0.0;
    }
    let mean = sum / n as f64;
    (squares / n as f64 - mean * mean).max(0.0)
}

impl RunObserver for SplitRecorder {
    fn on_tick(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        self.final_groups.clear();
        self.final_groups.extend(view.controls.iter().map(|c| c.group));
        if view.tick >= self.from {
            self.ticks.push(Tick {
                q: view.world.positions().to_vec(),
                range: view.controls.iter().map(|c| c.active_range).collect(),
                targets: view.world.active_targets().iter().map(|t| (t.id, t.q)).collect(),
            });
        }
        Ok(())
    }
}
