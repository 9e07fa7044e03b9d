//! The iceoryx2 layer of the multi-process runtime: an explicit configuration per run (never a
//! file found in the current folder), service names under the run's prefix so that runs and
//! parallel tests never cross-talk, and ports that carry [`flock_proto::Envelope`]s encoded by
//! [`flock_proto::codec`] or, where the shape is fixed, `#[repr(C)]` samples; wake-ups over event
//! services, named wait strategies, and liveness checks. The world process (`world/`) and the
//! sensor process (`agents/`) are built on it.

pub mod cleanup;
pub mod config;
pub mod control_port;
pub mod limits;
pub mod liveness;
pub mod message_port;
pub mod names;
pub mod pace;
pub mod process;
pub mod progress;
pub mod run_lock;
pub mod services;
pub mod wait;
pub mod wake;

pub use cleanup::{remove_empty_node_folders, remove_run_files, runs_with_files};
pub use config::{prepare_root, root_path, run_config, run_node, RootError, RunId, RunIdError, ROOT_VARIABLE};
pub use control_port::{
    control_block, control_blocks, BadControl, ControlPublisher, ControlSample, ControlSender, ControlSubscriber,
    InboxFaultSample, CONTROL_BLOCK, CONTROL_BUFFER, HELLO_TICK, MAX_CONTROL,
};
pub use limits::{beacon_limits, envelope_bytes, listener_limit, observation_limits, MIN_ENVELOPE_BYTES};
pub use liveness::{
    agent_node_name, alive_node_names, node_process, process_alive, process_stopped, processes_of_run,
    reclaim_dead_nodes, reclaim_node, WORLD_NODE_NAME,
};
pub use message_port::{
    EnvelopePublisher, EnvelopeSubscriber, MessagePublisher, MessageSubscriber, ObservationPublisher,
    ObservationSubscriber, PortError, PortLimits,
};
pub use names::ServiceNames;
pub use pace::Pace;
pub use process::{
    begin, close_inherited_files, error_chain, init_logging, peak_rss_kb, wait_for_the_services, RunArgs,
};
pub use progress::{RunProgress, PROGRESS_EVERY, PROGRESS_FILE};
pub use run_lock::{remove_stale_locks, RunLock, RunLockError};
pub use services::{Outsider, RunServices, RunShape, LAUNCHER_NODE_NAME};
pub use wait::{Step, WaitStrategy};
pub use wake::{EventLimits, WakeListener, WakeNotifier, SHORTEST_BLOCK};
