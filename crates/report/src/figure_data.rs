//! What a run's figures and replay are drawn from, kept tick by tick: by the recorder while the
//! run goes on, and by `flock plot` from a finished run's files ([`crate::read_back`]). Both
//! feed the same plain values, so both draw the same figures.

use crate::collector::SeriesCollector;
use crate::figures::{
    draw_groups_figure, draw_series_figure, draw_snapshot_figure, Frame, GroupPoint, GroupSeries, LabelledSeries,
    SceneData, SeriesPoint,
};
use crate::replay::{frame_interval, write_replay, ReplayFrame, ReplayGroup};
use flock_core::Vec2;
use flock_model::scenario::Scenario;
use flock_proto::TargetId;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// At most this many samples per time series kept for the figures.
const MAX_SERIES_POINTS: u64 = 4000;

/// A group at one tick, as the figures show it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupAtTick {
    /// The target it tracks.
    pub target: TargetId,
    /// Its sensors (dead ones included).
    pub size: usize,
    /// Its living sensors.
    pub alive: usize,
    /// C(t) of its living sensors.
    pub connectivity: f64,
    /// Its tracking error (`None` while its target is absent).
    pub tracking_error: Option<f64>,
}

/// Everything the figures keep of one tick (the sensors' states only for [`FigureData::wants_frame`] ticks).
pub struct TickFigures<'a> {
    /// The tick.
    pub tick: u64,
    /// Its time (s).
    pub t: f64,
    /// The whole network's time-series sample.
    pub point: SeriesPoint,
    /// Every group, by target id.
    pub groups: &'a [GroupAtTick],
    /// The targets present, by id, and the first one's velocity.
    pub targets: &'a [(TargetId, Vec2)],
    /// Velocity of the first target present.
    pub target_velocity: Option<Vec2>,
}

/// The figures' data of a run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FigureData {
    title: String,
    snapshot_ticks: Vec<u64>,
    group_ids: Vec<TargetId>,
    /// Every group's samples for the groups figure, by target id.
    groups: Vec<GroupSeries>,
    series: SeriesCollector,
    replay_every: u64,
    last_tick: u64,
    replay: Vec<ReplayFrame>,
    scene: SceneData,
}

impl FigureData {
    /// For a run of `scenario` made with `overrides` (which title the figures).
    pub fn new(scenario: &Scenario, overrides: &[String]) -> Self {
        let steps = scenario.steps();
        let mut group_ids: Vec<TargetId> = scenario.targets.iter().map(|t| t.id).collect();
        group_ids.sort_unstable();
        Self {
            title: crate::title::figure_title(scenario, overrides),
            snapshot_ticks: crate::snapshot_times::snapshot_ticks(scenario),
            series: SeriesCollector::new(steps, MAX_SERIES_POINTS),
            replay_every: frame_interval(steps, scenario.sensors.count),
            last_tick: steps,
            replay: Vec::new(),
            scene: SceneData { obstacles: scenario.obstacles(), ..SceneData::default() },
            group_ids,
            groups: Vec::new(),
        }
    }

    /// The groups (target ids) that have columns in `metrics.csv`.
    pub fn group_ids(&self) -> &[TargetId] {
        &self.group_ids
    }

    /// Whether the sensors' states of `tick` are kept (a snapshot or a frame of the replay).
    pub fn wants_frame(&self, tick: u64) -> bool {
        self.snapshot_ticks.contains(&tick) || tick.is_multiple_of(self.replay_every) || tick == self.last_tick
    }

    /// The ticks whose states are kept, in order (for reading a run back).
    pub fn frame_ticks(&self) -> Vec<u64> {
        (0..=self.last_tick).filter(|&k| self.wants_frame(k)).collect()
    }

    /// Keeps what the figures need of a tick; `frame` (the sensors then) for
    /// [`FigureData::wants_frame`] ticks.
    pub fn keep(&mut self, at: &TickFigures<'_>, frame: Option<Frame>) {
        let sampled = self.series.samples(at.tick);
        if sampled {
            for g in at.groups.iter().filter(|g| g.size > 0) {
                let point = GroupPoint {
                    t: at.t,
                    alive: g.alive as f64,
                    tracking_error: g.tracking_error.unwrap_or(f64::NAN),
                    connectivity: g.connectivity,
                };
                match self.groups.iter_mut().find(|s| s.target == g.target) {
                    Some(series) => series.points.push(point),
                    None => self.groups.push(GroupSeries { target: g.target, points: vec![point] }),
                }
            }
        }
        self.series.keep(at.tick, at.point);
        for &(id, q) in at.targets {
            match self.scene.target_paths.iter_mut().find(|(t, _)| *t == id) {
                Some((_, path)) => {
                    if sampled {
                        path.push(q)
                    }
                }
                None => self.scene.target_paths.push((id, vec![q])),
            }
        }
        let Some(frame) = frame else { return };
        if at.tick == self.last_tick {
            self.series.keep_final(frame.q.clone(), at.target_velocity);
        }
        let replayed = at.tick.is_multiple_of(self.replay_every) || at.tick == self.last_tick;
        if replayed {
            let groups = (at.groups.iter().filter(|g| g.size > 0))
                .map(|g| ReplayGroup { target: g.target, alive: g.alive, connectivity: g.connectivity })
                .collect();
            let connectivity = at.point.connectivity;
            self.replay.push(ReplayFrame { frame: frame.clone(), connectivity, groups });
        }
        if self.snapshot_ticks.contains(&at.tick) {
            self.scene.frames.push(frame);
        }
    }

    /// The sampled time series and final state.
    pub fn series(&self) -> &SeriesCollector {
        &self.series
    }

    /// Draws `snapshots.{png,svg}`, `timeseries.{png,svg}`, `groups.{png,svg}` (with more than
    /// one target) and `replay.html` into `dir`.
    pub fn draw(mut self, dir: &Path) -> std::io::Result<()> {
        draw_snapshot_figure(dir, "snapshots", &self.title, &self.scene)?;
        write_replay(dir, &self.title, &self.scene, &self.replay)?;
        if self.group_ids.len() > 1 {
            self.groups.sort_by_key(|g| g.target);
            draw_groups_figure(dir, "groups", &self.title, &self.groups)?;
        }
        let series = [LabelledSeries { label: String::new(), points: self.series.into_points() }];
        draw_series_figure(dir, "timeseries", &self.title, &series)
    }
}
