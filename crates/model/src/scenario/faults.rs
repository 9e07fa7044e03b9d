//! The `[faults]` table of a scenario: message faults and crashes, which both runtimes inject
//! between senders and receivers, drawn from their own seed so that a fault schedule replays
//! exactly; and process faults (`[[faults.processes]]`), the misbehaviour of a real sensor
//! process, which only `flock run` has.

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
    /// Sensor processes that misbehave (multi-process runs only).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub processes: Vec<ProcessFaultSpec>,
}

/// How a sensor process misbehaves ([`ProcessFaultSpec::kind`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProcessFaultKind {
    /// The world stops the process (SIGSTOP) at `round`, and continues it (SIGCONT) at
    /// `resume_round` if given.
    Hang,
    /// The process ignores SIGTERM.
    IgnoreSigterm,
    /// Each round the process sends `per_round` samples of random bytes on its beacon port
    /// (one of them as large as the port allows), tries one larger than the port allows, and
    /// sends a control sample of random bits before its control.
    Garbage,
    /// Each round the process sends `per_round` well-formed copies of its beacon and protocol
    /// messages claiming to come from sensor `claims`, and tries to publish on that sensor's
    /// own beacon service.
    Forge,
    /// Each round the process sends `per_round` extra copies of its beacon and of its control.
    Flood,
    /// The process's step takes `extra_ms` more milliseconds.
    Slow,
}

impl ProcessFaultKind {
    /// The name in a scenario file.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hang => "hang",
            Self::IgnoreSigterm => "ignore-sigterm",
            Self::Garbage => "garbage",
            Self::Forge => "forge",
            Self::Flood => "flood",
            Self::Slow => "slow",
        }
    }
}

/// One misbehaving sensor process: `sensor` misbehaves as `kind` from `round` (inclusive) to
/// `end_round` (exclusive; default: to the end). The other fields belong to some kinds only.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessFaultSpec {
    /// The sensor.
    pub sensor: AgentId,
    /// What it does.
    pub kind: ProcessFaultKind,
    /// First round of the misbehaviour (`hang`: the round the process is stopped in).
    #[serde(default)]
    pub round: u64,
    /// First round after it (not for `hang` and `ignore-sigterm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_round: Option<u64>,
    /// `hang`: the round the process is continued in (default: never).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resume_round: Option<u64>,
    /// `garbage`, `forge`, `flood`: bad messages a round.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub per_round: Option<u32>,
    /// `forge`: the sensor whose id the forged messages claim.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub claims: Option<AgentId>,
    /// `slow`: the extra time of each step (ms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extra_ms: Option<u64>,
}

impl ProcessFaultSpec {
    /// Whether the misbehaviour acts in `round`.
    pub fn acts_in(&self, round: u64) -> bool {
        round >= self.round && self.end_round.is_none_or(|end| round < end)
    }

    /// Bad messages a round (`garbage`, `forge`, `flood`); 1 if not given.
    pub fn per_round(&self) -> u32 {
        self.per_round.unwrap_or(1)
    }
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
    /// Whether any message fault or crash is configured (process faults are not: they are the
    /// processes' own, [`FaultsSpec::processes`]).
    pub fn any(&self) -> bool {
        self.loss > 0.0
            || self.duplicate > 0.0
            || self.max_delay_rounds > 0
            || self.reorder
            || !self.partitions.is_empty()
            || !self.crashes.is_empty()
    }

    /// The process faults of sensor `id`.
    pub fn of_process(&self, id: AgentId) -> impl Iterator<Item = &ProcessFaultSpec> + '_ {
        self.processes.iter().filter(move |p| p.sensor == id)
    }
}
