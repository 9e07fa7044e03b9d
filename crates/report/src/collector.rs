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

    /// Keeps `point`, the sample of tick `tick`, if that tick is sampled.
    pub fn keep(&mut self, tick: u64, point: SeriesPoint) {
        if self.samples(tick) {
            self.points.push(point);
        }
    }

    /// Keeps the state of the last tick: the positions and the first target's velocity.
    pub fn keep_final(&mut self, positions: Vec<Vec2>, target_velocity: Option<Vec2>) {
        self.final_positions = positions;
        self.final_target_velocity = target_velocity;
    }

    /// Whether `tick` is the run's last.
    pub fn is_last(&self, tick: u64) -> bool {
        tick == self.last_tick
    }
}

/// The whole network's time-series sample of a tick.
pub fn series_point(view: &TickView<'_>) -> SeriesPoint {
    let m = view.metrics;
    SeriesPoint {
        t: view.t,
        connectivity: m.connectivity,
        velocity_mismatch: m.velocity_mismatch,
        tracking_error: worst_tracking_error(m).unwrap_or(f64::NAN),
        mean_neighbour_distance: m.mean_neighbour_distance.unwrap_or(f64::NAN),
    }
}

impl RunObserver for SeriesCollector {
    fn on_tick(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        if self.samples(view.tick) {
            self.keep(view.tick, series_point(view));
        }
        if self.is_last(view.tick) {
            self.keep_final(view.world.positions().to_vec(), view.world.active_targets().first().map(|x| x.p));
        }
        Ok(())
    }
}
