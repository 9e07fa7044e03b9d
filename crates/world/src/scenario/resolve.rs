//! From a validated scenario to the configurations of the sensors and the world.

use super::{ObstacleSpec, Scenario};
use crate::world::WorldConfig;
use flock_core::obstacle::{Circle, Obstacle, Wall};
use flock_core::params::{GainPair, Gains};
use flock_core::Vec2;
use flock_proto::SensorConfig;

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
    pub fn initial_group(&self) -> u32 {
        self.targets.iter().min_by(|a, b| a.appear.total_cmp(&b.appear).then(a.id.cmp(&b.id))).map_or(0, |t| t.id)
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
        }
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
        }
    }
}
