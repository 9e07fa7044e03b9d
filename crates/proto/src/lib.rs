//! The sensor as a sans-IO state machine.
//!
//! [`SensorAgent::step`] takes the sensor's [`Observation`] of this round and the
//! [`Envelope`]s it received (its radio neighbours' beacons of the previous round), and returns
//! its [`Control`] while appending its own outgoing envelopes to an outbox. It never touches a
//! socket, a clock or a thread, so the in-process and the multi-process runtime run exactly the
//! same logic. The SGGP machine ([`sggp`]) lives here too, fed by the same inbox.
//!
//! Two sensors, one round each: sensor 1 hears sensor 0's beacon of the round before and is
//! pulled towards it and towards its target.
//!
//! ```
//! use std::sync::Arc;
//! use flock_core::control::Navigation;
//! use flock_core::params::{FlockingParams, GainPair, Gains};
//! use flock_core::Vec2;
//! use flock_proto::*;
//!
//! let params = FlockingParams { d: 7.0, k: 1.2, epsilon: 0.1, a: 5.0, b: 5.0, h_alpha: 0.2, h_beta: 0.9, r_prime: 5.0 };
//! let pair = GainPair::critically_damped;
//! let config = Arc::new(SensorConfig {
//!     params,
//!     gains: Gains { alpha: pair(60.0), beta: pair(1500.0), target: pair(4.0), alpha_weak: pair(30.0), target_weak: pair(8.0), weak_neighbours: 3 },
//!     controller: ControllerKind::Adaptive,
//!     navigation: Navigation::Linear,
//!     adaptive: AdaptiveOptions::default(),
//!     beacon_timeout_rounds: 3,
//!     port_linger_rounds: 50,
//!     extrapolate_beacons: true,
//!     group: TargetId(0),
//!     partition: PartitionMethod::Sggp,
//!     across_groups: AcrossGroups::Full,
//!     sggp: SggpConfig::for_network(2),
//! });
//! let target = SensedTarget { id: TargetId(0), q: Vec2::new(100.0, 0.0), p: Vec2::zeros() };
//! let observe = |id: u32, tick: u64, x: f64| Observation {
//!     id: AgentId(id),
//!     tick,
//!     q: Vec2::new(x, 0.0),
//!     targets: vec![target],
//!     radio: vec![AgentId(1 - id)],
//!     ..Observation::default()
//! };
//! let (mut a, mut b) = (SensorAgent::new(AgentId(0), config.clone()), SensorAgent::new(AgentId(1), config));
//! let mut outbox = Vec::new();
//! a.step(&observe(0, 0, 0.0), &[], &mut outbox); // round 0: sensor 0's beacon goes out
//! assert!(matches!(&outbox[..], [Envelope { body: Body::Beacon(_), .. }]));
//! b.step(&observe(1, 0, 8.0), &[], &mut Vec::new()); // sensor 1 starts listening to 0
//! let mut heard = Vec::new();
//! a.step(&observe(0, 1, 0.0), &[], &mut heard); // round 1: a beacon sent after 1 listens
//! let control = b.step(&observe(1, 2, 8.0), &heard, &mut Vec::new());
//! assert_eq!(b.active_neighbours(), 1, "sensor 1 heard sensor 0");
//! assert!(control.u.x > 0.0, "towards the target");
//! assert_eq!(control.group, TargetId(0));
//! ```

pub mod admission;
pub mod agent;
pub mod beacon;
pub mod codec;
pub mod config;
pub mod consensus;
pub mod envelope;
pub mod listening;
pub mod neighbours;
pub mod observation;
pub mod sensing;
pub mod sggp;
pub mod traffic;

pub use agent::SensorAgent;
pub use beacon::Beacon;
pub use config::{AcrossGroups, AdaptiveOptions, ControllerKind, GradientBump, PartitionMethod, SensorConfig};
pub use envelope::{Body, Destination, Envelope};
pub use listening::ListeningSet;
pub use observation::{Control, Observation, SensedTarget};
pub use sensing::{SensedNeighbour, Sensing};
pub use sggp::{ProtocolMessage, SggpConfig, SggpStatus};
pub use traffic::{MessageKind, TrafficCounters, TrafficTally};

pub use flock_core::{AgentId, TargetId};
