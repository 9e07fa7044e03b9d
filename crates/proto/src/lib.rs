//! The sensor as a sans-IO state machine.
//!
//! [`SensorAgent::step`] takes the sensor's [`Observation`] of this round and the
//! [`Envelope`]s it received (its radio neighbours' beacons of the previous round), and returns
//! its [`Control`] while appending its own outgoing envelopes to an outbox. It never touches a
//! socket, a clock or a thread, so the in-process and the multi-process runtime run exactly the
//! same logic. The SGGP machine ([`sggp`]) lives here too, fed by the same inbox.

pub mod agent;
pub mod beacon;
pub mod codec;
pub mod config;
pub mod consensus;
pub mod envelope;
pub mod listening;
pub mod neighbours;
pub mod observation;
pub mod sggp;
pub mod traffic;

pub use agent::SensorAgent;
pub use beacon::Beacon;
pub use config::{AcrossGroups, AdaptiveOptions, ControllerKind, GradientBump, PartitionMethod, SensorConfig};
pub use envelope::{Body, Destination, Envelope};
pub use listening::ListeningSet;
pub use observation::{Control, Observation, SensedTarget};
pub use sggp::{ProtocolMessage, SggpConfig, SggpStatus};
pub use traffic::{MessageKind, TrafficCounters, TrafficTally};

pub use flock_core::{AgentId, TargetId};
