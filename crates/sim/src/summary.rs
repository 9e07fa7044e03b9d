//! `summary.json`: the figures of a whole run, accumulated tick by tick.

use flock_core::metrics::NetworkMetrics;
use flock_proto::{AgentId, MessageKind, TargetId, TrafficTally};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The summary of one run. "After formation" means from the first tick at which the whole
/// network is connected (the `formed` event) to the end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// What ran (written as top-level keys).
    #[serde(flatten)]
    pub run: RunIdentity,
    /// Time of formation (s); `null` if the network never became connected.
    pub formation_time: Option<f64>,
    /// Smallest C(t) after formation; `null` if never formed.
    pub min_connectivity_after_formation: Option<f64>,
    /// C(t) of the living sensors at the last tick.
    pub final_connectivity: f64,
    /// Components of the living sensors at the last tick.
    pub final_components: usize,
    /// Largest over groups of the tracking error at the last tick.
    pub final_tracking_error: Option<f64>,
    /// Largest tracking error after formation.
    pub max_tracking_error_after_formation: Option<f64>,
    /// Smallest distance between two sensors (dead ones included) over the run.
    pub min_pair_distance: Option<f64>,
    /// Smallest signed clearance to an obstacle surface over the run (negative: a sensor was
    /// inside an obstacle); `null` without obstacles.
    pub min_obstacle_clearance: Option<f64>,
    /// Mean edge length at the last tick.
    pub final_mean_neighbour_distance: Option<f64>,
    /// Sensors beyond the far edge of every circular obstacle, along the first target's
    /// direction of travel, at the end (all of them: the network passed); `null` without
    /// circular obstacles.
    #[serde(default)]
    pub sensors_past_obstacles: Option<usize>,
    /// Every group at the last tick, by target id.
    pub groups: Vec<GroupSummary>,
    /// Messages the runtime carried: observations, envelopes between sensors, controls.
    pub messages_total: u64,
    /// Messages carried, by kind.
    pub messages_by_kind: BTreeMap<String, u64>,
    /// Bytes of those messages on the wire (`flock_proto::codec`; controls are fixed-size).
    pub bytes_total: u64,
    /// Bytes carried, by kind.
    pub bytes_by_kind: BTreeMap<String, u64>,
    /// Wall-clock time of the whole run loop, metrics and recording included (s).
    pub wall_seconds: f64,
    /// Wall-clock time spent in the runtime's rounds alone (every sensor's step, message
    /// delivery, the world's integration and observations), without metrics and recording (s).
    pub stepping_seconds: f64,
    /// `sensors × (steps + 1) / stepping_seconds`: sensor rounds per second of the runtime.
    pub agent_steps_per_second: f64,
    /// `(steps + 1) / wall_seconds`: ticks per second of the whole run loop (real time at the
    /// default dt = 0.002 s is 500).
    pub ticks_per_second: f64,
    /// Every split (per donor group of a target's appearance): seed, rounds, messages.
    pub splits: Vec<crate::sessions::SessionSummary>,
    /// Every merge (per part of a target's disappearance).
    pub merges: Vec<crate::sessions::SessionSummary>,
    /// Violated SGGP invariants (empty: none).
    pub invariant_violations: Vec<crate::invariants::Violation>,
    /// Sensors the runtime declared dead, in order.
    pub deaths: Vec<DeathRecord>,
    /// What the fault layer did (absent without faults).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faults: Option<flock_model::faults::FaultCounts>,
    /// How the multi-process runtime ran (absent in process).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multi_process: Option<MultiProcessReport>,
    /// Whether the run went to its last tick. A run stopped early by a signal is not
    /// completed: its files end at the same complete tick, and `incomplete` says why.
    #[serde(default = "completed_by_default")]
    pub completed: bool,
    /// Why the run did not complete (absent when it did).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub incomplete: Option<String>,
    /// The last tick run, when the run stopped early because its protocol had settled (the
    /// fault study's forks; absent otherwise): the figures of motion stop there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settled_at: Option<u64>,
    /// Peak resident memory of the process that ran the rounds (`flock sim`; the world
    /// process under `flock run`), kB.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_rss_kb: Option<u64>,
}

fn completed_by_default() -> bool {
    true
}

/// What only a multi-process run has: its options and its waiting.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MultiProcessReport {
    /// Wait strategy (`event`, `poll`, `spin-then-block`).
    pub wait: String,
    /// `lockstep` or `realtime`.
    pub pace: String,
    /// Subscriber limit of every beacon service.
    pub max_listeners: usize,
    /// From the creation of the world's ports to the greeting of the last sensor (s).
    pub startup_seconds: f64,
    /// From the launcher's start (every process spawned, every port opened) to the greeting of
    /// the last sensor, when the launcher said when it started (s).
    pub launch_to_first_round_seconds: Option<f64>,
    /// Controls that missed their tick's deadline, over all sensors.
    pub deadline_misses_total: u64,
    /// Deadline misses per sensor (only sensors that missed one).
    pub deadline_misses: BTreeMap<String, u64>,
    /// Control samples the world rejected, per sensor port (only sensors with a rejection).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub controls_rejected: BTreeMap<String, ControlRejects>,
    /// Control samples from ports that greeted as no sensor (or as a sensor another port
    /// greeted as first): sensors share a control service per block, and the world knows
    /// each port by its greeting.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub controls_from_unknown_ports: u64,
    /// The sensors slowest to answer (by their longest answer, at most five): from the
    /// publication of an observation to the arrival of its control.
    #[serde(default)]
    pub slowest_answers: Vec<AnswerTimes>,
    /// The median over sensors of their mean answer time (ms).
    #[serde(default)]
    pub answer_ms_median: f64,
    /// For each sensor the world declared dead (not a scheduled crash): how long into its round
    /// the world took to declare it (ms).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub detection_ms: BTreeMap<String, f64>,
    /// Processes the world stopped and continued (`hang` process faults).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hangs: Vec<HangRecord>,
    /// What the launcher measured of the whole run, once every process ended (absent until
    /// `flock run` adds it).
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub launch: Option<LaunchReport>,
}

/// Control samples the world rejected from one sensor's port.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ControlRejects {
    /// Samples naming another sensor.
    pub other_sender: u64,
    /// Samples whose numbers are no control (NaN, infinite, huge, unknown phase).
    pub nonsense: u64,
    /// Further controls of a tick already answered, or of a tick past (lock-step).
    pub excess: u64,
    /// Controls of a tick the world has not reached.
    pub from_the_future: u64,
}

impl ControlRejects {
    /// Every rejection.
    pub fn total(&self) -> u64 {
        self.other_sender + self.nonsense + self.excess + self.from_the_future
    }
}

/// How long one sensor took to answer its observations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnswerTimes {
    /// The sensor.
    pub sensor: AgentId,
    /// Mean time from observation to control (ms).
    pub mean_ms: f64,
    /// Longest (ms).
    pub max_ms: f64,
    /// The tick of the longest.
    pub max_at_tick: u64,
}

/// A sensor process the world stopped (SIGSTOP) and maybe continued (SIGCONT).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct HangRecord {
    /// The sensor.
    pub sensor: AgentId,
    /// The round it was stopped in.
    pub stopped_at: u64,
    /// The round it was continued in, if it was.
    pub continued_at: Option<u64>,
}

/// What `flock run` adds to [`MultiProcessReport`] once every process has ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaunchReport {
    /// From the launcher's start to the end of the last process (s).
    pub launch_wall_seconds: f64,
    /// CPU time (user + system) of every process of the run (s).
    pub cpu_seconds_all_processes: f64,
    /// `cpu_seconds_all_processes / launch_wall_seconds`.
    pub cpu_cores_busy: f64,
    /// Processes that did not exit after the run and were killed.
    pub processes_killed_at_end: usize,
    /// The sensor processes' own figures.
    pub agents: AgentFigures,
    /// What the sensors rejected from each other's ports.
    pub rejected: RejectReport,
    /// Sensors whose processes misbehaved, each with what gave it away (empty: none).
    pub suspects: Vec<Suspect>,
    /// What each misbehaving sensor process said it did of its process faults.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub misbehaved: BTreeMap<String, flock_model::faults::Misbehaved>,
    /// Sensor processes that did not end on the launcher's SIGTERM, and how they ended.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ignored_sigterm: Vec<String>,
    /// Sensor processes the world had declared dead that were still there when it ended (a
    /// hung process never continued), killed by the launcher.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub declared_dead_killed: Vec<AgentId>,
    /// Processes outside the run that were seen attached to its services (`process P holds a
    /// KIND on SERVICE`); a run with any exits with status 1.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub outsiders: Vec<String>,
    /// A run over several hosts (`flock run --hosts`): the hosts and what crossed between them
    /// (absent on one host).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hosts: Option<HostsReport>,
}

/// The hosts of a run over several hosts, and what crossed their borders.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct HostsReport {
    /// Each host, the world's first, with how many sensors it ran.
    pub hosts: Vec<HostRecord>,
    /// Hosts lost during the run (their gateway gone), with the round it was noticed in.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub lost: BTreeMap<String, u64>,
    /// Hosts that sent no account of their crossings at the end (lost ones among them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unreported: Vec<String>,
    /// Messages that crossed from one host to another, by host pair and kind (each counted
    /// once per receiving host, at its own bytes, as `traffic.csv` counts them).
    pub crossings: Vec<CrossingRecord>,
    /// Every crossing message.
    pub crossing_messages: u64,
    /// Their bytes.
    pub crossing_bytes: u64,
    /// The zenoh frames that carried them, by host pair (bytes with the frames' own).
    pub frames: Vec<CrossingRecord>,
}

/// One host of a run over several hosts.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct HostRecord {
    /// Its name.
    pub name: String,
    /// Sensors it ran.
    pub sensors: usize,
}

/// Messages of one kind (or frames, `kind` = "frame") from one host to another.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CrossingRecord {
    /// The sending host.
    pub from: String,
    /// The receiving host.
    pub to: String,
    /// The kind of message.
    pub kind: String,
    /// Messages.
    pub messages: u64,
    /// Bytes.
    pub bytes: u64,
}

/// The sensor processes' figures, from what each wrote at its end.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AgentFigures {
    /// Sensor processes that wrote their figures.
    pub reported: usize,
    /// Largest peak resident memory (kB).
    pub peak_rss_kb_max: u64,
    /// Mean peak resident memory (kB).
    pub peak_rss_kb_mean: f64,
    /// Beacon subscriptions opened, over all sensors.
    pub ports_opened: u64,
    /// Time spent opening them, over all sensors (ms).
    pub ms_opening_ports: f64,
}

/// What the sensors rejected from each other's beacon ports
/// ([`flock_proto::admission::Admission`]), from the figures each wrote at its end.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RejectReport {
    /// Every rejection, by reason.
    pub total: flock_proto::admission::Rejected,
    /// By the sender whose port carried it (only senders with a rejection).
    pub by_sender: BTreeMap<String, flock_proto::admission::Rejected>,
    /// Rejections by the receiving sensor (only receivers with a rejection).
    pub by_receiver: BTreeMap<String, u64>,
    /// By sender: the receivers that put it in quarantine (it broke the rules three rounds in
    /// a row; they ignored its port from then on, as if the link were lost).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub quarantined_by: BTreeMap<String, Vec<AgentId>>,
    /// The most admitted messages one sensor held at once for later rounds.
    pub held_most: usize,
}

/// A sensor whose process misbehaved, and how the run saw it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Suspect {
    /// The sensor.
    pub sensor: AgentId,
    /// What gave it away, one line each.
    pub why: Vec<String>,
}

/// A group of sensors (those tracking one target) at the end of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupSummary {
    /// The target the group tracks.
    pub target: TargetId,
    /// Its sensors, dead ones included (a dead sensor stays in the group it last reported).
    pub size: usize,
    /// Its living sensors.
    pub alive: usize,
    /// Whether the neighbour graph of its living sensors is connected.
    pub connected: bool,
    /// Variance of the lengths of the group's edges (the formation measure).
    pub formation_variance: f64,
    /// Distance of the centre of its living sensors from its target; `null` while the target is
    /// absent or none of its sensors lives.
    pub tracking_error: Option<f64>,
}

/// A sensor declared dead.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct DeathRecord {
    /// The sensor.
    pub sensor: AgentId,
    /// The tick at which it was declared dead.
    pub tick: u64,
    /// Why.
    pub reason: String,
}

/// Accumulates the per-tick figures of a [`RunSummary`].
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct SummaryBuilder {
    formation_time: Option<f64>,
    min_connectivity_after: Option<f64>,
    max_tracking_after: Option<f64>,
    min_pair: Option<f64>,
    min_clearance: Option<f64>,
    last: Option<NetworkMetrics>,
}

fn min_opt(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

fn max_opt(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.max(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

/// The largest tracking error over the groups that have a target.
pub fn worst_tracking_error(m: &NetworkMetrics) -> Option<f64> {
    m.groups.iter().filter_map(|g| g.tracking_error).fold(None, |acc, e| max_opt(acc, Some(e)))
}

impl SummaryBuilder {
    /// Takes the metrics of the tick at time `t`.
    pub fn observe(&mut self, t: f64, m: &NetworkMetrics) {
        if self.formation_time.is_none() && m.connectivity >= 1.0 {
            self.formation_time = Some(t);
        }
        if self.formation_time.is_some() {
            self.min_connectivity_after = min_opt(self.min_connectivity_after, Some(m.connectivity));
            self.max_tracking_after = max_opt(self.max_tracking_after, worst_tracking_error(m));
        }
        self.min_pair = min_opt(self.min_pair, m.min_pair_distance);
        self.min_clearance = min_opt(self.min_clearance, m.min_obstacle_clearance);
        self.last = Some(m.clone());
    }

    /// The summary; `identity` carries the fields that do not come from metrics.
    pub fn finish(self, identity: RunIdentity, traffic: &TrafficTally, timing: Timing) -> RunSummary {
        let per_kind = |count: &dyn Fn(MessageKind) -> u64| -> BTreeMap<String, u64> {
            MessageKind::ALL.iter().map(|&k| (k.name().to_string(), count(k))).collect()
        };
        let messages_by_kind = per_kind(&|k| traffic.messages(k));
        let bytes_by_kind = per_kind(&|k| traffic.bytes(k));
        let last = self.last.unwrap_or_default();
        let ticks = (identity.steps + 1) as f64;
        let rounds = identity.sensors as f64 * ticks;
        RunSummary {
            run: identity,
            formation_time: self.formation_time,
            min_connectivity_after_formation: self.min_connectivity_after,
            final_connectivity: last.connectivity,
            final_components: last.components,
            final_tracking_error: worst_tracking_error(&last),
            max_tracking_error_after_formation: self.max_tracking_after,
            min_pair_distance: self.min_pair,
            min_obstacle_clearance: self.min_clearance,
            final_mean_neighbour_distance: last.mean_neighbour_distance,
            sensors_past_obstacles: None,
            groups: last
                .groups
                .iter()
                .map(|g| GroupSummary {
                    target: g.target,
                    size: g.size,
                    alive: g.alive,
                    connected: g.connectivity >= 1.0,
                    formation_variance: g.edge_length_variance,
                    tracking_error: g.tracking_error,
                })
                .collect(),
            messages_total: messages_by_kind.values().sum(),
            messages_by_kind,
            bytes_total: bytes_by_kind.values().sum(),
            bytes_by_kind,
            wall_seconds: timing.wall_seconds,
            stepping_seconds: timing.stepping_seconds,
            agent_steps_per_second: if timing.stepping_seconds > 0.0 { rounds / timing.stepping_seconds } else { 0.0 },
            ticks_per_second: if timing.wall_seconds > 0.0 { ticks / timing.wall_seconds } else { 0.0 },
            splits: Vec::new(),
            merges: Vec::new(),
            invariant_violations: Vec::new(),
            deaths: Vec::new(),
            faults: None,
            multi_process: None,
            settled_at: None,
            peak_rss_kb: None,
            completed: true,
            incomplete: None,
        }
    }
}

/// Wall-clock figures of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// The whole run loop.
    pub wall_seconds: f64,
    /// The runtime's rounds alone.
    pub stepping_seconds: f64,
}

/// The fields of a summary that describe the run rather than measure it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunIdentity {
    /// Scenario name.
    pub scenario: String,
    /// Number of sensors.
    pub sensors: usize,
    /// Ticks after tick 0.
    pub steps: u64,
    /// Tick length.
    pub dt: f64,
    /// Seed.
    pub seed: u64,
    /// Control law.
    pub controller: String,
    /// Runtime.
    pub runtime: String,
}

/// Whether a count is zero (a field left out of the summary then).
fn is_zero(n: &u64) -> bool {
    *n == 0
}
