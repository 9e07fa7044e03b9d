//! What the world tells one sensor each round, and what the sensor answers.

use crate::sensing::SensedNeighbour;
use crate::sggp::SggpStatus;
use crate::{AgentId, TargetId};
use flock_core::obstacle::Obstacle;
use flock_core::Vec2;
use serde::{Deserialize, Serialize};

/// A target as the sensor senses it (the paper assumes a sensing range large enough).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensedTarget {
    /// Which target.
    pub id: TargetId,
    /// Position `q_mt`.
    pub q: Vec2,
    /// Velocity `p_mt`.
    pub p: Vec2,
}

/// Everything sensor `id` may know in round `tick`: its own localisation, the targets it
/// senses, the obstacles within its detection range `r'`, and the ids of the sensors within
/// physical radio range (whose beacons it may receive). Nothing about other sensors' states,
/// except their motion under [`crate::Sensing::Ideal`] ([`Observation::sensed`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Observation {
    /// The observing sensor.
    pub id: AgentId,
    /// World tick `k`.
    pub tick: u64,
    /// Simulated time `k·dt`.
    pub t: f64,
    /// Own position `q_i`.
    pub q: Vec2,
    /// Own velocity `p_i`.
    pub p: Vec2,
    /// Targets sensed this round, by increasing id.
    pub targets: Vec<SensedTarget>,
    /// Obstacles whose surface lies within `r'`.
    pub obstacles: Vec<Obstacle<2>>,
    /// Sensors within physical radio range, by increasing id.
    pub radio: Vec<AgentId>,
    /// Under [`crate::Sensing::Ideal`]: the current position and velocity of each sensor of
    /// `radio`, in the same order. Empty under [`crate::Sensing::Beacon`].
    pub sensed: Vec<SensedNeighbour>,
    /// Under the random-selection baseline only: the group the world assigns this sensor to
    /// in this round (`None` under SGGP, where the sensors decide themselves).
    pub assignment: Option<TargetId>,
}

/// What a sensor sends the world each round: the acceleration `u_i` it commands for the
/// coming tick, and what the world records of it (it cannot see a sensor's inner state).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Control {
    /// `u_i` of (4).
    pub u: Vec2,
    /// The Euclidean spacing `σ⁻¹(d_i^α)` the sensor wants to its neighbours.
    pub desired_distance: f64,
    /// Its active range `r_i` (the neighbour graph of the metrics uses it).
    pub active_range: f64,
    /// The target its group tracks.
    pub group: TargetId,
    /// Its SGGP state (for the runtime's checker and the summary).
    pub sggp: SggpStatus,
}
