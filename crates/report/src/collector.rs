//! `SeriesCollector`: keeps a run's time series and final positions in memory, for figures
//! and for studies that compare or average runs without writing them out.

use crate::figures::SeriesPoint;
use flock_core::Vec2;
use flock_sim::summary::worst_tracking_error;
use flock_sim::{RunObserver, TickView};
use serde::{Deserialize, Serialize};

/// Samples every `every`-th tick, and the state of the run's last tick.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SeriesCollector {
    every: u64,
    last_tick: u64,
    points: Vec<SeriesPoint>,
    final_positions: Vec<Vec2>,
    final_target_velocity: Option<Vec2>,
}

impl SeriesCollector {
    /// A collector that keeps at most about `max_points` samples of a run of `steps` ticks.
    pub fn new(steps: u64, max_points: u64) -> Self {
        Self {
            every: (steps / max_points.max(1)).max(1),
            last_tick: steps,
            points: Vec::new(),
            final_positions: Vec::new(),
            final_target_velocity: None,
        }
    }

    /// Whether tick `tick` is sampled.
    pub fn samples(&self, tick: u64) -> bool {
        tick.is_multiple_of(self.every)
    }

    /// The samples, by time.
    pub fn points(&self) -> &[SeriesPoint] {
        &self.points
    }

    /// Takes the samples out.
    pub fn into_points(self) -> Vec<SeriesPoint> {
        self.points
    }

    /// Positions at the last tick.
    pub fn final_positions(&self) -> &[Vec2] {
        &self.final_positions
    }

    /// Velocity of the first target present at the last tick.
    pub fn final_target_velocity(&self) -> Option<Vec2> {
        self.final_target_velocity
    }
}

impl RunObserver for SeriesCollector {
    fn on_tick(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        if self.samples(view.tick) {
            let m = view.metrics;
            self.points.push(SeriesPoint {
                t: view.t,
                connectivity: m.connectivity,
                velocity_mismatch: m.velocity_mismatch,
                tracking_error: worst_tracking_error(m).unwrap_or(f64::NAN),
                mean_neighbour_distance: m.mean_neighbour_distance.unwrap_or(f64::NAN),
            });
        }
        if view.tick == self.last_tick {
            self.final_positions = view.world.positions().to_vec();
            self.final_target_velocity = view.world.active_targets().first().map(|x| x.p);
        }
        Ok(())
    }
}
