//! Scenario files (TOML): everything a run needs, with documented defaults
//! (docs/scenario.md). Load with [`load`]; every error names the file, the field and the value.

mod collect;
mod error;
mod faults;
mod load;
mod overrides;
mod resolve;
mod validate;

pub use error::{ScenarioError, ValidationError};
pub use faults::{CrashSpec, FaultsSpec, PartitionSpec, ProcessFaultKind, ProcessFaultSpec};
pub use load::{from_toml_str, load, load_in_process, read_text, MAX_SCENARIO_BYTES};
pub use overrides::apply_override;
pub use validate::{validate, MAX_COORDINATE, MAX_MAGNITUDE, MAX_NAME_CHARS, MAX_SENSORS};

use crate::integrator::Integrator;
use crate::target::{ScriptedTarget, TargetVelocity};
use flock_core::control::Navigation;
use flock_core::params::FlockingParams;
use flock_proto::{AcrossGroups, AdaptiveOptions, ControllerKind, PartitionMethod, Sensing};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A value as a scenario file spells it (`"adaptive"`, `"spin-then-block"`, `"rs"`): its
/// serde name, not its Rust name. Values that are not a plain string print as TOML.
pub fn spelled(value: &impl Serialize) -> String {
    match toml::Value::try_from(value) {
        Ok(toml::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(_) => String::from("?"),
    }
}

/// A whole run description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used for the run directory.
    pub name: String,
    /// Seed of every random choice of the run (initial states, later faults).
    #[serde(default)]
    pub seed: u64,
    /// Tick length (s).
    #[serde(default = "defaults::dt")]
    pub dt: f64,
    /// Simulated duration (s); the run has `round(duration/dt)` ticks after tick 0.
    pub duration: f64,
    /// Control law.
    #[serde(default = "defaults::controller")]
    pub controller: ControllerKind,
    /// Integration scheme.
    #[serde(default)]
    pub integrator: Integrator,
    /// Navigation feedback.
    #[serde(default)]
    pub navigation: Navigation,
    /// How sensors learn the target velocity.
    #[serde(default)]
    pub target_velocity: TargetVelocity,
    /// A neighbour's beacon not refreshed for more than this many rounds is forgotten.
    #[serde(default = "defaults::beacon_timeout_rounds")]
    pub beacon_timeout_rounds: u64,
    /// Sensors predict neighbours' positions to their own observation time (dead reckoning
    /// over the one-round delay of a beacon); `false` uses beacon positions as sent.
    #[serde(default = "defaults::extrapolate_beacons")]
    pub extrapolate_beacons: bool,
    /// How sensors learn their neighbours' motion: from beacons, or exactly as the paper's
    /// equations assume (the world's observation carries it).
    #[serde(default)]
    pub sensing: Sensing,
    /// The sensors and their initial states.
    pub sensors: SensorsSpec,
    /// Flocking parameters.
    pub flocking: FlockingParams,
    /// Gains.
    pub gains: GainsSpec,
    /// Options of the adaptive law.
    #[serde(default)]
    pub adaptive: AdaptiveOptions,
    /// Radio model.
    #[serde(default)]
    pub radio: RadioSpec,
    /// Targets.
    pub targets: Vec<ScriptedTarget>,
    /// Obstacles.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// Thresholds of the metrics.
    #[serde(default)]
    pub metrics: MetricsSpec,
    /// What the run records.
    #[serde(default)]
    pub output: OutputSpec,
    /// How groups split and merge when targets appear and disappear.
    #[serde(default)]
    pub partition: PartitionMethod,
    /// Tuning of the SGGP protocol.
    #[serde(default)]
    pub sggp: SggpSpec,
    /// How the α term treats neighbours of another group (`full`, as (34); `repulsive`).
    #[serde(default)]
    pub across_groups: AcrossGroups,
    /// Faults the in-process runtime injects (none by default).
    #[serde(default, skip_serializing_if = "is_default_faults")]
    pub faults: FaultsSpec,
}

fn is_default_faults(f: &FaultsSpec) -> bool {
    *f == FaultsSpec::default()
}

/// The sensors: how many and where they start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsSpec {
    /// Number of sensors `n`.
    pub count: usize,
    /// Uniform random initial positions in this box (unless `initial_state` is given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_box: Option<BoxSpec>,
    /// Largest initial speed; directions and speeds uniform at random. Default 0 (at rest).
    #[serde(default)]
    pub max_initial_speed: f64,
    /// CSV file with columns `id,qx,qy,px,py` (relative paths: to the scenario file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_state: Option<PathBuf>,
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Lower corner.
    pub min: [f64; 2],
    /// Upper corner.
    pub max: [f64; 2],
}

/// Gains as written in a scenario: each `c2` defaults to `2√c1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsSpec {
    /// `c₁^α`.
    pub c1_alpha: f64,
    /// `c₂^α` (default `2√c₁^α`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c2_alpha: Option<f64>,
    /// `c₁^β`.
    pub c1_beta: f64,
    /// `c₂^β` (default `2√c₁^β`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c2_beta: Option<f64>,
    /// `c₁^mt`.
    pub c1_mt: f64,
    /// `c₂^mt` (default `2√c₁^mt`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c2_mt: Option<f64>,
    /// `c₁^α'` of a weakly connected sensor (27); default `c₁^α`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c1_alpha_weak: Option<f64>,
    /// `c₁^mt'` of a weakly connected sensor (28); default `c₁^mt`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c1_mt_weak: Option<f64>,
    /// Fewer neighbours than this make a sensor weakly connected (the paper: 3).
    #[serde(default = "defaults::weak_neighbours")]
    pub weak_neighbours: usize,
}

/// The physical radio: who can hear whom.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadioSpec {
    /// Physical radio range; must be at least the active range `r`. Default `1.25·r`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<f64>,
    /// A sensor keeps listening to a sender this many rounds after it left radio range (a
    /// newly heard sender counts from the round after listening starts).
    #[serde(default = "defaults::port_linger_rounds")]
    pub port_linger_rounds: u64,
}

impl Default for RadioSpec {
    fn default() -> Self {
        Self { range: None, port_linger_rounds: defaults::port_linger_rounds() }
    }
}

/// An obstacle as written in a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ObstacleSpec {
    /// A circle.
    Circle {
        /// Centre.
        centre: [f64; 2],
        /// Radius.
        radius: f64,
    },
    /// A half-plane wall; `normal` points to the free side (normalised on load).
    Wall {
        /// A point on the wall.
        point: [f64; 2],
        /// Normal towards free space.
        normal: [f64; 2],
    },
}

/// Tuning of the SGGP protocol (docs/protocol.md explains each).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SggpSpec {
    /// An attempt not finished after this many rounds is given up for a new one.
    pub attempt_rounds: u64,
    /// An unacknowledged protocol message is sent again after this many rounds.
    pub retry_rounds: u64,
    /// A sensor keeps saying that a session is done for this many rounds.
    pub linger_rounds: u64,
    /// A neighbour not heard for more than this many rounds no longer takes part.
    pub presence_rounds: u64,
    /// A seed whose count misses some of the donor waits this many rounds of no change in it.
    pub settle_rounds: u64,
}

impl Default for SggpSpec {
    fn default() -> Self {
        let c = flock_proto::SggpConfig::for_network(0);
        Self {
            attempt_rounds: c.attempt_rounds,
            retry_rounds: c.retry_rounds,
            linger_rounds: c.linger_rounds,
            presence_rounds: c.presence_rounds,
            settle_rounds: c.settle_rounds,
        }
    }
}

/// Thresholds of the metrics (the paper gives none).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSpec {
    /// Θ_T: a group tracks its target when its centre is within this distance.
    #[serde(default = "defaults::tracking_threshold")]
    pub tracking_threshold: f64,
    /// Θ_F: a group is in formation when the variance of its edge lengths is below this.
    #[serde(default = "defaults::formation_variance_threshold")]
    pub formation_variance_threshold: f64,
}

impl Default for MetricsSpec {
    fn default() -> Self {
        Self {
            tracking_threshold: defaults::tracking_threshold(),
            formation_variance_threshold: defaults::formation_variance_threshold(),
        }
    }
}

/// What the run records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write every K-th tick to `trajectory.csv` and `metrics.csv` (metrics are computed every
    /// tick regardless, for the summary).
    #[serde(default = "defaults::record_every")]
    pub record_every: u64,
    /// Times (s) of the network snapshots in the snapshot figure; default: five evenly spaced.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub snapshots: Vec<f64>,
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self { record_every: defaults::record_every(), snapshots: Vec::new() }
    }
}

/// Default values of optional fields (docs/scenario.md lists them).
pub mod defaults {
    use flock_proto::ControllerKind;

    /// `dt = 0.002` s, the paper's step.
    pub fn dt() -> f64 {
        0.002
    }
    /// The adaptive law.
    pub fn controller() -> ControllerKind {
        ControllerKind::Adaptive
    }
    /// Three rounds.
    pub fn beacon_timeout_rounds() -> u64 {
        3
    }
    /// 250 rounds (0.5 s at the default dt).
    pub fn port_linger_rounds() -> u64 {
        250
    }
    /// Predict neighbour positions.
    pub fn extrapolate_beacons() -> bool {
        true
    }
    /// The paper's 3 neighbours.
    pub fn weak_neighbours() -> usize {
        3
    }
    /// Θ_T = 5 length units.
    pub fn tracking_threshold() -> f64 {
        5.0
    }
    /// Θ_F = 1 (length units²).
    pub fn formation_variance_threshold() -> f64 {
        1.0
    }
    /// Every tick.
    pub fn record_every() -> u64 {
        1
    }
}

impl Scenario {
    /// Number of ticks after tick 0: `round(duration/dt)`.
    pub fn steps(&self) -> u64 {
        (self.duration / self.dt).round() as u64
    }

    /// The physical radio range (default `1.25·r`).
    pub fn radio_range(&self) -> f64 {
        self.radio.range.unwrap_or(1.25 * self.flocking.r())
    }
}
