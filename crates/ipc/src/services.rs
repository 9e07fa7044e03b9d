//! Every service of a run, made by its launcher before any other process of the run opens
//! anything of iceoryx2 (they are started first, and wait for the launcher's go:
//! [`crate::wait_for_the_services`]).
//!
//! Made with iceoryx2's `create` (which fails if the service exists), with exactly the limits
//! the world and the sensors open them with: a process that made one of the run's services
//! first, with room for a second publisher say, makes the run refuse to start instead of being
//! let in. Each service has one publisher slot, taken by its owner before round 0 and kept to
//! the end, so no other process can publish on it while the owner lives; one that takes the
//! slot first makes the owner fail before round 0 with the outsider's pid. The launcher also
//! looks, every second, for processes outside the run attached to any of its services
//! ([`RunServices::outsiders`]).

use crate::config::{root_path, RunId};
use crate::message_port::{outsiders, Making, PortError};
use crate::names::ServiceNames;
use crate::wake::EventLimits;
use crate::{beacon_limits, control_port, message_port, observation_limits, run_node, wake};
use flock_proto::AgentId;
use iceoryx2::prelude::*;

/// The node name of the launcher, which holds the run's services.
pub const LAUNCHER_NODE_NAME: &str = "launcher";

/// What the services of a run depend on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunShape {
    /// Sensors.
    pub sensors: usize,
    /// Targets of the scenario.
    pub targets: usize,
    /// Obstacles of the scenario.
    pub obstacles: usize,
    /// What observations carry of the neighbours (their size bound depends on it).
    pub sensing: flock_proto::Sensing,
    /// Subscriber limit of every beacon service.
    pub max_listeners: usize,
    /// Whether the wait strategy uses the event services.
    pub events: bool,
}

/// A process outside the run attached to one of its services.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Outsider {
    /// Its pid.
    pub pid: u32,
    /// The kind of port it holds (`publisher`, `subscriber`, `notifier`, `listener`).
    pub kind: &'static str,
    /// The service.
    pub service: String,
}

impl std::fmt::Display for Outsider {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "process {} holds a {} on `{}`", self.pid, self.kind, self.service)
    }
}

/// The services of a run, held open for as long as the run lasts.
pub struct RunServices {
    /// Kept alive for as long as the services (they belong to it).
    _node: Node<ipc::Service>,
    messages: Vec<(String, message_port::Factory)>,
    controls: Vec<(String, control_port::Factory)>,
    events: Vec<(String, wake::Factory)>,
}

impl RunServices {
    /// Makes every service of run `run`; fails if any exists already.
    pub fn create(run: &RunId, shape: &RunShape) -> Result<Self, PortError> {
        let node = run_node(LAUNCHER_NODE_NAME, run)?;
        close_to_others(run)
            .map_err(|e| PortError::Node { name: LAUNCHER_NODE_NAME.to_string(), source: Box::new(e) })?;
        let names = ServiceNames::new(run.clone());
        let n = shape.sensors;
        let observation = observation_limits(n, shape.targets, shape.obstacles, shape.sensing);
        let beacon = beacon_limits(shape.max_listeners, n);
        let (mut messages, mut controls, mut events) = (Vec::new(), Vec::new(), Vec::new());
        for id in AgentId::all(n) {
            for (name, limits) in [(names.observation(id), &observation), (names.beacon(id), &beacon)] {
                let service = message_port::open(&node, &name, limits, Making::Create)?;
                messages.push((name, service));
            }
        }
        for block in 0..control_port::control_blocks(n) {
            let name = names.control_block(block);
            controls.push((name.clone(), control_port::open(&node, &name, Making::Create)?));
        }
        if shape.events {
            for (name, limits) in
                [(names.tick_event(), EventLimits::tick(n)), (names.done_event(), EventLimits::done(n))]
            {
                let service = wake::open(&node, &name, &limits, Making::Create)?;
                events.push((name, service));
            }
        }
        Ok(Self { _node: node, messages, controls, events })
    }

    /// The services made.
    pub fn count(&self) -> usize {
        self.messages.len() + self.controls.len() + self.events.len()
    }

    /// Every process attached to a service of the run that is neither this process (the
    /// launcher) nor one of its children, by pid. Each pid is looked up in `/proc` once
    /// (every sensor is attached to dozens of services).
    pub fn outsiders(&self) -> Vec<Outsider> {
        let mut ports: Vec<(Vec<u32>, &'static str, &str)> = Vec::new();
        for (name, service) in &self.messages {
            ports.push((message_port::attached(service, "publisher"), "publisher", name));
            ports.push((message_port::attached(service, "subscriber"), "subscriber", name));
        }
        for (name, service) in &self.controls {
            ports.push((message_port::attached(service, "publisher"), "publisher", name));
            ports.push((message_port::attached(service, "subscriber"), "subscriber", name));
        }
        for (name, service) in &self.events {
            ports.push((wake::attached(service, "notifier"), "notifier", name));
            ports.push((wake::attached(service, "listener"), "listener", name));
        }
        let attached: Vec<(u32, &'static str, &str)> = (ports.into_iter())
            .flat_map(|(pids, kind, service)| pids.into_iter().map(move |pid| (pid, kind, service)))
            .collect();
        let mut pids: Vec<u32> = attached.iter().map(|&(pid, _, _)| pid).collect();
        pids.sort_unstable();
        pids.dedup();
        let foreign = outsiders(pids, std::process::id());
        let mut found: Vec<Outsider> = (attached.into_iter())
            .filter(|(pid, _, _)| foreign.binary_search(pid).is_ok())
            .map(|(pid, kind, service)| Outsider { pid, kind, service: service.to_string() })
            .collect();
        found.sort();
        found.dedup();
        found
    }
}

/// Takes every permission of group and others off the run's files in `/dev/shm`: iceoryx2
/// makes its node-counter segment (`…global_mgmt`) writable by every user, and any user could
/// then keep the run's processes from making their nodes. Called right after the run's first
/// node is made, before any other process of the run opens anything of iceoryx2.
fn close_to_others(run: &RunId) -> std::io::Result<()> {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let prefix = format!("flock_{}_", run.as_str());
    let uid = crate::config::current_uid();
    for dir in [std::path::PathBuf::from("/dev/shm"), std::path::PathBuf::from(root_path())] {
        for entry in std::fs::read_dir(&dir)?.flatten() {
            if !entry.file_name().to_string_lossy().starts_with(&prefix) {
                continue;
            }
            let meta = entry.metadata()?;
            if meta.is_file() && meta.uid() == uid && meta.mode() & 0o077 != 0 {
                let mode = meta.mode() & 0o700;
                std::fs::set_permissions(entry.path(), std::fs::Permissions::from_mode(mode))?;
            }
        }
    }
    Ok(())
}
