//! What a sensor learns of its neighbours' motion: from their beacons, as a radio network
//! does, or exactly, as the paper's equations assume.

use flock_core::Vec2;
use serde::{Deserialize, Serialize};

/// How a sensor learns its neighbours' positions and velocities. The consensus values
/// (`d_j^α`, `r_j^α`, `r_j`), groups and SGGP state come from beacons either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sensing {
    /// From the neighbours' beacons of the round before (predicted over the delay when
    /// `extrapolate_beacons`): what a real radio network can know.
    #[default]
    Beacon,
    /// The current position and velocity of every sensor in radio range, carried by the
    /// world's observation ([`crate::Observation::sensed`]): the paper's model, in which
    /// `q_j` and `p_j` of (20) and (32) are those of the same instant.
    Ideal,
}

/// A sensor in radio range as the world reports it under [`Sensing::Ideal`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SensedNeighbour {
    /// Position `q_j` now.
    pub q: Vec2,
    /// Velocity `p_j` now.
    pub p: Vec2,
}
