//! One explicit iceoryx2 configuration per run.

use crate::message_port::PortError;
use iceoryx2::prelude::*;

/// The name of a run, used in every file and service name of the run: 1–32 characters of
/// `[a-z0-9-]`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct RunId(String);

/// Why a run id was rejected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("run id `{0}`: use 1 to 32 characters of a-z, 0-9 and -")]
pub struct RunIdError(pub String);

impl RunId {
    /// Checks `id`.
    pub fn new(id: &str) -> Result<Self, RunIdError> {
        let valid = !id.is_empty()
            && id.len() <= 32
            && id.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-');
        if valid {
            Ok(Self(id.to_string()))
        } else {
            Err(RunIdError(id.to_string()))
        }
    }

    /// The id as text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// iceoryx2's folder of node and service entries for the runs of this user (in memory):
/// `/dev/shm/flock-iceoryx2-<uid>/`, mode 0700 ([`prepare_root`]), so that no other user can
/// read or change a run's entries. [`ROOT_VARIABLE`] names another folder: the "hosts" of a
/// run over several hosts simulated on one machine each use their own, so that nothing of
/// iceoryx2 is shared between them.
pub fn root_path() -> String {
    match std::env::var(ROOT_VARIABLE) {
        Ok(dir) if dir.starts_with('/') => format!("{}/", dir.trim_end_matches('/')),
        _ => format!("/dev/shm/flock-iceoryx2-{}/", current_uid()),
    }
}

/// The environment variable that names another iceoryx2 folder than the user's default (an
/// absolute path; any other value is ignored). Every process of a host inherits it.
pub const ROOT_VARIABLE: &str = "FLOCK_IPC_ROOT";

/// The user this process runs as (the owner of `/proc/self`).
pub(crate) fn current_uid() -> u32 {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata("/proc/self").map_or(0, |m| m.uid())
}

/// Why this user's iceoryx2 folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum RootError {
    /// It could not be created or inspected.
    #[error("{path}: {source}")]
    Io {
        /// The folder.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Another user owns it, or others may enter it.
    #[error("{path} is owned by uid {owner} with mode {mode:o}; it must be this user's (uid {uid}) with mode 700: remove it")]
    Foreign {
        /// The folder.
        path: String,
        /// Its owner.
        owner: u32,
        /// Its permission bits.
        mode: u32,
        /// This user.
        uid: u32,
    },
}

/// Creates this user's iceoryx2 folder ([`root_path`]) with mode 0700 if it is missing, and
/// checks that it is this user's and closed to everyone else (a folder that another user
/// created in its place would let that user change the run's entries).
pub fn prepare_root() -> Result<(), RootError> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt};
    let path = root_path();
    let io = |source| RootError::Io { path: path.clone(), source };
    match std::fs::DirBuilder::new().mode(0o700).create(&path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(io(e)),
    }
    let meta = std::fs::symlink_metadata(&path).map_err(io)?;
    let uid = current_uid();
    let mode = meta.mode() & 0o7777;
    if !meta.is_dir() || meta.uid() != uid || mode & 0o077 != 0 {
        return Err(RootError::Foreign { path, owner: meta.uid(), mode, uid });
    }
    Ok(())
}

/// The configuration every process of run `run` uses.
///
/// - Files and shared memory carry the prefix `flock_<run>_`, so two runs never see each
///   other's services.
/// - No dead-node scan at node creation, destruction or service open: with the defaults the
///   start-up of n processes grows with n² (21–41 s for 500 processes, measured); the launcher
///   cleans up once.
/// - A subscriber keeps 4 expired connections instead of 128 (about 39 KB instead of 480 KB of
///   private memory per subscriber).
/// - iceoryx2's own folder (node and service entries, written at every node creation and
///   service open) is this user's [`root_path`] in shared memory, not `/tmp/iceoryx2/` on disk: on ext4
///   each port a sensor opened cost a file creation and an fsync (a profile of 120 sensors
///   showed 15 % of all CPU time there).
pub fn run_config(run: &RunId) -> Config {
    let mut config = Config::default();
    let prefix = format!("flock_{}_", run.as_str());
    // The id's characters are valid in a file name and its length is bounded, so this holds.
    if let Ok(prefix) = FileName::new(prefix.as_bytes()) {
        config.global.prefix = prefix;
    }
    if let Ok(root) = Path::new(root_path().as_bytes()) {
        config.global.set_root_path(&root);
    }
    config.global.node.cleanup_dead_nodes_on_creation = false;
    config.global.node.cleanup_dead_nodes_on_destruction = false;
    config.global.service.cleanup_dead_nodes_on_open = false;
    config.defaults.publish_subscribe.subscriber_expired_connection_buffer = 1;
    config
}

/// The node of one process of run `run`, named `name`, with the run's configuration and
/// signal handling left to the operating system (SIGTERM and SIGINT end the process at once;
/// the launcher cleans up). This user's iceoryx2 folder is prepared first ([`prepare_root`]).
pub fn run_node(name: &str, run: &RunId) -> Result<Node<ipc::Service>, PortError> {
    let error = |source: crate::message_port::Iceoryx2Error| PortError::Node { name: name.to_string(), source };
    prepare_root().map_err(|e| error(Box::new(e)))?;
    NodeBuilder::new()
        .name(&NodeName::new(name).map_err(|e| error(Box::new(e)))?)
        .config(&run_config(run))
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| error(Box::new(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_ids_are_checked() {
        assert!(RunId::new("run-7").is_ok());
        for bad in ["", "Run", "a/b", "a b", "x".repeat(33).as_str()] {
            assert_eq!(RunId::new(bad), Err(RunIdError(bad.to_string())));
        }
    }

    #[test]
    fn the_config_is_per_run_and_scans_for_nothing() {
        let config = run_config(&RunId::new("abc").expect("valid"));
        assert_eq!(config.global.prefix.as_bytes(), b"flock_abc_");
        assert!(!config.global.node.cleanup_dead_nodes_on_creation);
        assert!(!config.global.service.cleanup_dead_nodes_on_open);
        assert_eq!(config.defaults.publish_subscribe.subscriber_expired_connection_buffer, 1);
        assert_eq!(config.global.root_path().to_string(), root_path());
    }
}
