//! The world: bodies, targets, obstacles, and what each sensor may sense.

use crate::initial::InitialState;
use crate::integrator::Integrator;
use crate::radio::Radio;
use crate::target::{ScriptedTarget, TargetVelocity};
use flock_core::obstacle::Obstacle;
use flock_core::Vec2;
use flock_proto::{AgentId, Control, Observation, PartitionMethod, SensedNeighbour, SensedTarget, Sensing, TargetId};
use serde::{Deserialize, Serialize};

/// Everything the world needs to know of the scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldConfig {
    /// Tick length (s).
    pub dt: f64,
    /// Integration scheme.
    pub integrator: Integrator,
    /// Obstacles.
    pub obstacles: Vec<Obstacle<2>>,
    /// Scripted targets.
    pub targets: Vec<ScriptedTarget>,
    /// How sensors learn target velocities.
    pub target_velocity: TargetVelocity,
    /// Physical radio range.
    pub radio_range: f64,
    /// Obstacle detection range `r'`.
    pub detection_range: f64,
    /// How groups split and merge; under [`PartitionMethod::Rs`] the world assigns groups.
    pub partition: PartitionMethod,
    /// Seed of the random-selection baseline's choices.
    pub seed: u64,
    /// Whether observations carry the motion of the sensors in radio range.
    #[serde(default)]
    pub sensing: Sensing,
}

/// The braking gain of a dead sensor's body (1/s): it gets `u = −BRAKE_GAIN · p`, so its speed
/// halves about every 0.14 s and it comes to rest where it died.
pub const BRAKE_GAIN: f64 = 5.0;

/// The ground truth of a run and the observations it hands out.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct World {
    config: WorldConfig,
    tick: u64,
    q: Vec<Vec2>,
    p: Vec<Vec2>,
    radio: Radio,
    /// Live sensors only, in spatial order: `observations[k]` belongs to sensor
    /// `observations[k].id`.
    observations: Vec<Observation>,
    applied: Vec<bool>,
    live: Vec<bool>,
    any_dead: bool,
    targets: Vec<SensedTarget>,
    /// Each sensor's group as its last control reported it.
    groups: Vec<TargetId>,
    /// The baseline's assignments of this tick, by sensor id.
    assigned: Vec<(AgentId, TargetId)>,
}

impl World {
    /// A world at tick 0 with sensors `0..n` in the given states.
    pub fn new(config: WorldConfig, initial: &[InitialState]) -> Self {
        let mut world = Self {
            tick: 0,
            q: initial.iter().map(|s| s.q).collect(),
            p: initial.iter().map(|s| s.p).collect(),
            radio: Radio::default(),
            observations: (0..initial.len())
                .map(|i| Observation { id: AgentId::of_index(i), ..Observation::default() })
                .collect(),
            applied: vec![false; initial.len()],
            live: vec![true; initial.len()],
            any_dead: false,
            targets: Vec::new(),
            groups: vec![TargetId(0); initial.len()],
            assigned: Vec::new(),
            config,
        };
        world.observe();
        world
    }

    /// Current tick `k`.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Current time `k·dt`.
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.config.dt
    }

    /// The configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Positions, by sensor id.
    pub fn positions(&self) -> &[Vec2] {
        &self.q
    }

    /// Velocities, by sensor id.
    pub fn velocities(&self) -> &[Vec2] {
        &self.p
    }

    /// Whether each sensor is alive, by id.
    pub fn live(&self) -> &[bool] {
        &self.live
    }

    /// Whether sensor `id` is alive (it gets observations and is in radio lists).
    pub fn is_live(&self, id: AgentId) -> bool {
        self.live.get(id.index()).copied().unwrap_or(false)
    }

    /// Declares sensor `id` dead from now on: it gets no more observations, leaves every radio
    /// list (from the current tick's observations on) and its body brakes to rest. Returns
    /// whether it was alive.
    pub fn mark_dead(&mut self, id: AgentId) -> bool {
        let was_live = self.is_live(id);
        if was_live {
            self.live[id.index()] = false;
            self.any_dead = true;
            self.observe();
        }
        was_live
    }

    /// Brings sensor `id` back to life (a restart of the fault schedule): it gets observations
    /// and is in radio lists again, from the current tick's observations on. Returns whether it
    /// was dead.
    pub fn revive(&mut self, id: AgentId) -> bool {
        let was_dead = id.index() < self.live.len() && !self.is_live(id);
        if was_dead {
            self.live[id.index()] = true;
            self.observe();
        }
        was_dead
    }

    /// The observation of every live sensor for the current tick, in spatial order (sensors
    /// near each other come together, which keeps a runtime's memory accesses local); each
    /// names its sensor in `id`.
    pub fn observations(&self) -> &[Observation] {
        &self.observations
    }

    /// The targets present at the current tick, by increasing id (computed once per tick).
    pub fn active_targets(&self) -> &[SensedTarget] {
        &self.targets
    }

    /// Recomputes the targets present at the current time into `self.targets`.
    fn update_targets(&mut self) {
        let (t, dt, mode) = (self.time(), self.config.dt, self.config.target_velocity);
        crate::target::targets_present(&self.config.targets, t, dt, mode, &mut self.targets);
    }

    /// Applies each live sensor's control for one tick, advances time, and prepares the next
    /// observations. A live sensor without a control this tick gets `u = 0`; a dead one brakes
    /// ([`BRAKE_GAIN`]) whatever it sent.
    pub fn step(&mut self, controls: &[(AgentId, Control)]) {
        let dt = self.config.dt;
        self.applied.fill(false);
        for &(id, control) in controls {
            let i = id.index();
            if i < self.groups.len() {
                self.groups[i] = control.group;
            }
            if i < self.q.len() && self.live[i] && !self.applied[i] {
                self.applied[i] = true;
                self.config.integrator.advance(&mut self.q[i], &mut self.p[i], &control.u, dt);
            }
        }
        for i in 0..self.q.len() {
            if !self.applied[i] {
                let u = if self.live[i] { Vec2::zeros() } else { -BRAKE_GAIN * self.p[i] };
                self.config.integrator.advance(&mut self.q[i], &mut self.p[i], &u, dt);
            }
        }
        self.tick += 1;
        self.observe();
    }

    fn observe(&mut self) {
        let (tick, t) = (self.tick, self.time());
        let before: Vec<TargetId> = self.targets.iter().map(|x| x.id).collect();
        self.update_targets();
        self.assigned.clear();
        if self.config.partition == PartitionMethod::Rs && tick > 0 {
            let after: Vec<TargetId> = self.targets.iter().map(|x| x.id).collect();
            if after != before {
                let n = self.q.len();
                self.assigned = crate::random_selection::assignments(
                    self.config.seed,
                    tick,
                    n,
                    &before,
                    &after,
                    &self.groups,
                    &self.live,
                );
            }
        }
        let range = self.config.radio_range;
        self.radio.update(&self.q, range);
        let live = &self.live;
        let mut used = 0;
        for id in self.radio.spatial_order().filter(|&id| live[id.index()]) {
            if used == self.observations.len() {
                self.observations.push(Observation::default());
            }
            let obs = &mut self.observations[used];
            used += 1;
            let i = id.index();
            obs.id = id;
            self.radio.neighbours_of(&self.q[i], i, range, &mut obs.radio);
            if self.any_dead {
                obs.radio.retain(|&j| live[j.index()]);
            }
            obs.sensed.clear();
            if self.config.sensing == Sensing::Ideal {
                let (q, p) = (&self.q, &self.p);
                obs.sensed.extend(obs.radio.iter().map(|j| SensedNeighbour { q: q[j.index()], p: p[j.index()] }));
            }
            obs.tick = tick;
            obs.t = t;
            obs.q = self.q[i];
            obs.p = self.p[i];
            obs.targets.clear();
            obs.targets.extend_from_slice(&self.targets);
            obs.assignment = self.assigned.binary_search_by_key(&id, |a| a.0).ok().map(|k| self.assigned[k].1);
            obs.obstacles.clear();
            let q = self.q[i];
            let r = self.config.detection_range;
            obs.obstacles.extend(self.config.obstacles.iter().filter(|o| o.clearance(&q) <= r));
        }
        self.observations.truncate(used);
    }
}
