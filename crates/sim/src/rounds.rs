//! [`Rounds`]: a runtime as the run loop drives it, one lock-step round at a time. The
//! in-process runtime and the world process of the multi-process runtime both implement it, so
//! metrics, events, outputs and the summary come from one loop ([`crate::run::run_rounds`]).

use flock_model::World;
use flock_proto::{AgentId, Control, TrafficTally};
use serde::{Deserialize, Serialize};

/// A runtime failure that ends the run.
#[derive(Debug, thiserror::Error)]
pub enum RoundError {
    /// The transport between the processes failed (for instance a lost shared-memory
    /// service); its error is the source.
    #[error("the transport failed")]
    Transport(#[source] Box<dyn std::error::Error + Send + Sync + 'static>),
    /// The launcher of the run is gone: nobody would collect its outputs.
    #[error("the launcher is gone")]
    LauncherGone,
    /// A stop was requested ([`crate::interrupt`]) while the round waited: the round is not
    /// completed, and the run ends after the previous one.
    #[error("interrupted")]
    Interrupted,
}

/// A sensor the runtime declared dead in the last round, and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Death {
    /// The sensor.
    pub sensor: AgentId,
    /// Why, in a few words (e.g. "process gone", "missed 25 deadlines").
    pub reason: String,
}

/// Something the runtime did to its sensors, for `events.jsonl`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum RuntimeEvent {
    /// A sensor was declared dead.
    Died(Death),
    /// A crashed sensor started again with a fresh state.
    Restarted(AgentId),
    /// Partition `index` of the fault schedule began (`side`: its sensors).
    PartitionStarted {
        /// Its index in the scenario.
        index: usize,
        /// The sensors on one side.
        side: Vec<AgentId>,
    },
    /// Partition `index` ended.
    PartitionEnded {
        /// Its index in the scenario.
        index: usize,
    },
}

/// Why a sensor that crashed by the fault schedule died (`sensor-died` in `events.jsonl`).
pub const CRASHED: &str = "crashed (fault schedule)";

/// The events of the partitions of `schedule` that begin or end in round `tick`, in the order
/// of the scenario (both runtimes report them so).
pub fn partition_events(schedule: &flock_model::faults::Schedule, tick: u64, out: &mut Vec<RuntimeEvent>) {
    for (index, p) in schedule.partitions().iter().enumerate() {
        if p.start_round == tick {
            out.push(RuntimeEvent::PartitionStarted { index, side: p.side.clone() });
        }
        if p.end_round == tick {
            out.push(RuntimeEvent::PartitionEnded { index });
        }
    }
}

/// One lock-step round at a time: the world's observations go out, every live sensor decides,
/// then the world integrates.
pub trait Rounds {
    /// Steps 1–2 of a round: every live sensor receives its observation and what it heard,
    /// and decides. Afterwards [`Rounds::controls`] and [`Rounds::round_traffic`] describe the
    /// round.
    fn sense_and_decide(&mut self) -> Result<(), RoundError>;

    /// Step 3: the world integrates the controls and moves to the next tick.
    fn integrate(&mut self) -> Result<(), RoundError>;

    /// The world.
    fn world(&self) -> &World;

    /// Every sensor's newest control, by id (a dead sensor keeps its last one; the world
    /// brakes its body whatever it says).
    fn controls(&self) -> &[Control];

    /// What each sensor's round carried, by id: its observation, the envelopes it sent and its
    /// control (zero for a dead sensor).
    fn round_traffic(&self) -> &[TrafficTally];

    /// Appends what happened to sensors since the last call to `out`.
    fn take_events(&mut self, out: &mut Vec<RuntimeEvent>);

    /// Whether the protocol can do nothing more unless a target appears or vanishes (the
    /// caller rules that out): every live sensor is settled and the fault schedule holds
    /// nothing more that could move it. From here on no sensor changes group.
    fn protocol_settled(&self) -> bool;

    /// What the fault layer did, if the runtime has one.
    fn fault_counts(&self) -> Option<flock_model::faults::FaultCounts> {
        None
    }
}
