//! The in-process runtime: the world and every sensor in one process, driven in lock-step
//! rounds as docs/architecture.md describes (a message sent in round k is acted on in round
//! k + 1), deterministic for a scenario and seed. Used by tests, studies with very many
//! sensors, and fault campaigns: the [`flock_model::faults::FaultLayer`] sits between the
//! [`bus::MessageBus`] and the receivers. The run loop ([`run::run_rounds`]) also follows the
//! SGGP sessions ([`sessions`]) and checks their invariants ([`invariants`]) for both runtimes.

pub mod agent_store;
pub mod bus;
pub mod events;
pub mod harness;
pub mod interrupt;
pub mod invariants;
pub mod rounds;
pub mod run;
pub mod runtime;
pub mod sessions;
pub mod snapshot;
pub mod summary;

pub use agent_store::AgentStore;
pub use events::{Event, EventKind};
pub use flock_model::faults::{FaultCounts, FaultLayer};
pub use invariants::{InvariantChecker, Rule, Violation};
pub use rounds::{partition_events, Death, RoundError, Rounds, RuntimeEvent, CRASHED};
pub use run::{
    run, run_rounds, run_rounds_until_settled, tick_metrics, Discard, RunError, RunObserver, RunState, TickView,
};
pub use runtime::{threads_worth_it, InProcessRuntime, MIN_SENSORS_PER_THREAD};
pub use sessions::{SessionKind, SessionSummary, SessionTracker};
pub use snapshot::Snapshot;
pub use summary::{
    AgentFigures, AnswerTimes, ControlRejects, CrossingRecord, DeathRecord, GroupSummary, HangRecord, HostRecord,
    HostsReport, LaunchReport, MultiProcessReport, RejectReport, RunSummary, SummaryBuilder, Suspect,
};
