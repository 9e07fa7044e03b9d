//! From a validated scenario to the configurations of the sensors and the world.

use super::{ObstacleSpec, Scenario};
use crate::world::WorldConfig;
use flock_core::obstacle::{Circle, Obstacle, Wall};
use flock_core::params::{GainPair, Gains};
use flock_core::Vec2;
use flock_proto::{SensorConfig, SggpConfig, TargetId};

impl Scenario {
    /// The gains with every default filled in (`c₂ = 2√c₁`, weak gains = normal gains).
    pub fn gains(&self) -> Gains {
        let g = &self.gains;
        let pair = |c1: f64, c2: Option<f64>| GainPair { c1, c2: c2.unwrap_or(2.0 * c1.sqrt()) };
        let alpha = pair(g.c1_alpha, g.c2_alpha);
        let target = pair(g.c1_mt, g.c2_mt);
        Gains {
            alpha,
            beta: pair(g.c1_beta, g.c2_beta),
            target,
            alpha_weak: g.c1_alpha_weak.map_or(alpha, GainPair::critically_damped),
            target_weak: g.c1_mt_weak.map_or(target, GainPair::critically_damped),
            weak_neighbours: g.weak_neighbours,
        }
    }

    /// The target every sensor's group tracks at the start: the one that appears first (ties:
    /// the lower id).
    pub fn initial_group(&self) -> TargetId {
        self.targets
            .iter()
            .min_by(|a, b| a.appear.total_cmp(&b.appear).then(a.id.cmp(&b.id)))
            .map_or(TargetId(0), |t| t.id)
    }

    /// What each sensor is configured with.
    pub fn sensor_config(&self) -> SensorConfig {
        SensorConfig {
            params: self.flocking,
            gains: self.gains(),
            controller: self.controller,
            navigation: self.navigation,
            adaptive: self.adaptive,
            beacon_timeout_rounds: self.beacon_timeout_rounds,
            extrapolate_beacons: self.extrapolate_beacons,
            port_linger_rounds: self.radio.port_linger_rounds,
            group: self.initial_group(),
            partition: self.partition,
            across_groups: self.across_groups,
            sggp: SggpConfig {
                network_size: self.sensors.count,
                attempt_rounds: self.sggp.attempt_rounds,
                retry_rounds: self.sggp.retry_rounds,
                linger_rounds: self.sggp.linger_rounds,
                presence_rounds: self.sggp.presence_rounds,
                settle_rounds: self.sggp.settle_rounds,
            },
        }
    }

    /// The ticks at which targets appear (after the start) or disappear, in order, with the
    /// index of the target in `targets`.
    pub fn target_events(&self) -> Vec<(u64, usize)> {
        let tick = |t: f64| (t / self.dt - 1e-9).ceil().max(0.0) as u64;
        let mut events: Vec<(u64, usize)> = Vec::new();
        for (i, t) in self.targets.iter().enumerate() {
            if t.appear > 0.0 {
                events.push((tick(t.appear), i));
            }
            if let Some(end) = t.disappear {
                events.push((tick(end), i));
            }
        }
        events.sort_unstable();
        events
    }

    /// The obstacles as the math crate models them.
    pub fn obstacles(&self) -> Vec<Obstacle<2>> {
        self.obstacles
            .iter()
            .map(|o| match *o {
                ObstacleSpec::Circle { centre, radius } => {
                    Obstacle::Circle(Circle { centre: Vec2::from(centre), radius })
                }
                ObstacleSpec::Wall { point, normal } => {
                    Obstacle::Wall(Wall { point: Vec2::from(point), normal: Vec2::from(normal).normalize() })
                }
            })
            .collect()
    }

    /// What the world is configured with.
    pub fn world_config(&self) -> WorldConfig {
        WorldConfig {
            dt: self.dt,
            integrator: self.integrator,
            obstacles: self.obstacles(),
            targets: self.targets.clone(),
            target_velocity: self.target_velocity,
            radio_range: self.radio_range(),
            detection_range: self.flocking.r_prime,
            partition: self.partition,
            seed: self.seed,
            sensing: self.sensing,
        }
    }
}
