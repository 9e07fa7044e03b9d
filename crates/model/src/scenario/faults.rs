//! The `[faults]` table of a scenario: what the in-process runtime's fault layer injects between
//! senders and receivers, drawn from its own seed so that a fault schedule replays exactly.

use flock_proto::AgentId;
use serde::{Deserialize, Serialize};

/// Faults of a run (all off by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct FaultsSpec {
    /// Seed of every fault draw; default: the scenario's seed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Probability that a message on a link is lost.
    pub loss: f64,
    /// Probability that a delivered message arrives twice.
    pub duplicate: f64,
    /// Each copy arrives 0 to this many rounds later than usual (uniformly).
    pub max_delay_rounds: u64,
    /// Each inbox arrives in a random order.
    pub reorder: bool,
    /// Loss, duplicates, delay and reordering begin at this round (before it every message
    /// arrives as sent); partitions and crashes have their own rounds.
    #[serde(skip_serializing_if = "is_zero")]
    pub from_round: u64,
    /// Rounds during which no message crosses between a set of sensors and the rest.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub partitions: Vec<PartitionSpec>,
    /// Sensors that stop at a round (and may start again, with a fresh state).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub crashes: Vec<CrashSpec>,
}

/// A partition: from `start_round` (inclusive) to `end_round` (exclusive) no message passes
/// between the sensors of `side` and the others.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartitionSpec {
    /// First round of the partition.
    pub start_round: u64,
    /// First round after it.
    pub end_round: u64,
    /// The sensors on one side.
    pub side: Vec<AgentId>,
}

/// A sensor that crashes at `round` (it takes no step from then on) and, if `restart_round` is
/// given, starts again there with a fresh state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrashSpec {
    /// The sensor.
    pub sensor: AgentId,
    /// The round of the crash.
    pub round: u64,
    /// The round of the restart, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restart_round: Option<u64>,
}

fn is_zero(x: &u64) -> bool {
    *x == 0
}

impl FaultsSpec {
    /// Whether any fault is configured.
    pub fn any(&self) -> bool {
        self.loss > 0.0
            || self.duplicate > 0.0
            || self.max_delay_rounds > 0
            || self.reorder
            || !self.partitions.is_empty()
            || !self.crashes.is_empty()
    }
}
