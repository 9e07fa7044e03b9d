//! The iceoryx2 layer of the multi-process runtime: an explicit configuration per run (never a
//! file found in the current folder), service names under the run's prefix so that runs and
//! parallel tests never cross-talk, and ports that carry [`flock_proto::Envelope`]s encoded by
//! [`flock_proto::codec`].
//!
//! The world and sensor process binaries that use this layer are not built yet.

pub mod cleanup;
pub mod config;
pub mod envelope_port;
pub mod names;

pub use cleanup::remove_run_files;
pub use config::{run_config, RunId, RunIdError};
pub use envelope_port::{EnvelopePublisher, EnvelopeSubscriber, PortError, PortLimits};
pub use names::ServiceNames;
