//! What a sensor is configured with before the run: parameters, gains and named choices of
//! the control law (docs/model.md lists each decision).

use crate::sggp::SggpConfig;
use crate::TargetId;
use flock_core::control::Navigation;
use flock_core::params::{FlockingParams, Gains};
use serde::{Deserialize, Serialize};

/// Which control law a sensor runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Regular flocking with a moving target, (20).
    Regular,
    /// Adaptive flocking, (21)–(32).
    Adaptive,
}

/// Range of the bump inside the adaptive φ'_α of (31).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GradientBump {
    /// `ρ_h(z/r_i^α)`: the force vanishes at the shrunk active range (project default).
    #[default]
    Shrunk,
    /// `ρ_h(z/r_α)` exactly as printed in (31).
    Literal,
}

/// Options of the adaptive law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdaptiveOptions {
    /// `c_a` of (22); 1 makes the shrink continuous at the switch.
    pub c_a: f64,
    /// Which range the bump of (31) uses.
    pub gradient_bump: GradientBump,
    /// Run the local-average consensus (25); off, each sensor keeps its own (22)–(24) values.
    pub consensus: bool,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        Self { c_a: 1.0, gradient_bump: GradientBump::Shrunk, consensus: true }
    }
}

/// How the network divides when targets appear and disappear.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PartitionMethod {
    /// The seed growing graph partition, run by the sensors (project default).
    #[default]
    Sggp,
    /// Random selection, the paper's baseline: the world assigns a seeded random choice of
    /// sensors to the new group (no protocol; for comparison only).
    Rs,
}

/// How a sensor's α term treats neighbours of another group.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum AcrossGroups {
    /// As every other neighbour: (34) sums the α term over all neighbours (project default).
    #[default]
    Full,
    /// Repulsion only (no attraction, no velocity matching): groups keep apart without
    /// holding on to each other.
    Repulsive,
}

/// Everything a sensor is told before the run starts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorConfig {
    /// Flocking parameters.
    pub params: FlockingParams,
    /// Gains of the control law.
    pub gains: Gains,
    /// Control law.
    pub controller: ControllerKind,
    /// Navigation feedback.
    pub navigation: Navigation,
    /// Options of the adaptive law.
    pub adaptive: AdaptiveOptions,
    /// A neighbour's beacon not refreshed for more than this many rounds is forgotten.
    pub beacon_timeout_rounds: u64,
    /// A sensor keeps listening to a sender this many rounds after it left radio range
    /// ([`crate::listening::ListeningSet`]).
    pub port_linger_rounds: u64,
    /// Predict each neighbour's position to the time of the own observation,
    /// `q_j + p_j (t_i − t_j)`, instead of using the beacon's position as it was when sent
    /// (one round old in lock-step). Without it every neighbour appears `|p|·dt` behind, which
    /// biases the α term against the direction of travel.
    pub extrapolate_beacons: bool,
    /// The target this sensor's group tracks at the start.
    pub group: TargetId,
    /// How groups split and merge.
    pub partition: PartitionMethod,
    /// How the α term treats neighbours of another group.
    pub across_groups: AcrossGroups,
    /// The SGGP protocol's tuning (with the network's nominal size).
    pub sggp: SggpConfig,
}
