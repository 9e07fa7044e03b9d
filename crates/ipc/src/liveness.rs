//! Who is still alive: the nodes of a run as iceoryx2 sees them, and a process by its id.

use crate::config::{run_config, RunId};
use crate::message_port::PortError;
use iceoryx2::node::{DeadNodeView, NodeDetails, NodeView};
use iceoryx2::prelude::*;

/// The node name of sensor `id`'s process.
pub fn agent_node_name(id: flock_proto::AgentId) -> String {
    format!("agent-{id}")
}

/// The node name of the world process.
pub const WORLD_NODE_NAME: &str = "world";

/// A node of a run: its name if readable, its process's id if iceoryx2 can tell, and, if its
/// process is dead, the view to remove its stale resources with.
type Listed = (Option<String>, Option<u32>, Option<DeadNodeView<ipc::Service>>);

/// Every node of run `run` iceoryx2 lists.
fn nodes(run: &RunId) -> Result<Vec<Listed>, PortError> {
    let config = run_config(run);
    let mut nodes = Vec::new();
    Node::<ipc::Service>::list(&config, |state| {
        let name = |details: &Option<NodeDetails>| details.as_ref().map(|d| d.name().as_str().to_string());
        match state {
            NodeState::Alive(view) => {
                nodes.push((name(view.details()), crate::message_port::node_pid(view.id()), None))
            }
            NodeState::Dead(view) => nodes.push((name(view.details()), None, Some(view))),
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    })
    .map_err(|e| PortError::ListNodes { run: run.as_str().to_string(), source: Box::new(e) })?;
    Ok(nodes)
}

/// The names of the nodes of run `run` whose processes are alive.
pub fn alive_node_names(run: &RunId) -> Result<Vec<String>, PortError> {
    Ok(nodes(run)?.into_iter().filter(|(_, _, dead)| dead.is_none()).filter_map(|(name, _, _)| name).collect())
}

/// Removes the stale resources of run `run`'s nodes whose processes are dead (so killed
/// sensors' shared memory is reclaimed during the run); returns how many were removed. What a
/// dead process sent and nobody received yet is lost with its resources: read it first.
pub fn reclaim_dead_nodes(run: &RunId) -> Result<usize, PortError> {
    let dead = nodes(run)?.into_iter().filter_map(|(_, _, dead)| dead);
    Ok(dead.map(|view| usize::from(view.try_remove_stale_resources().is_ok())).sum())
}

/// Waits until run `run` lists no node named `name` any more, removing its stale resources
/// (its ports on the run's services) if its process is dead, at most `timeout`; whether it is
/// gone. Another process cleaning up at the same time may hold the removal back for a moment.
pub fn reclaim_node(run: &RunId, name: &str, timeout: std::time::Duration) -> Result<bool, PortError> {
    let until = std::time::Instant::now() + timeout;
    loop {
        let listed: Vec<_> = nodes(run)?.into_iter().filter(|(n, _, _)| n.as_deref() == Some(name)).collect();
        if listed.is_empty() {
            return Ok(true);
        }
        for view in listed.into_iter().filter_map(|(_, _, dead)| dead) {
            let _ = view.try_remove_stale_resources();
        }
        if std::time::Instant::now() >= until {
            return Ok(false);
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

/// The process of run `run`'s live node `name`, if there is one: a process of this run only (a
/// child of `launcher`), so that nothing outside the run is ever signalled by its id.
pub fn node_process(run: &RunId, name: &str, launcher: u32) -> Result<Option<u32>, PortError> {
    let found = nodes(run)?.into_iter().find_map(|(n, pid, dead)| match (n, pid, dead) {
        (Some(n), Some(pid), None) if n == name => Some(pid),
        _ => None,
    });
    Ok(found.filter(|&pid| parent_of(pid) == Some(launcher) && process_alive(pid)))
}

/// Whether process `pid` is stopped (by SIGSTOP or a debugger), from `/proc`.
pub fn process_stopped(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => stat.rsplit_once(')').is_some_and(|(_, rest)| rest.trim_start().starts_with(['T', 't'])),
        Err(_) => false,
    }
}

/// Whether process `pid` is alive (exists and is not a zombie), from `/proc`.
pub fn process_alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the command name, which is in parentheses and may contain spaces.
        Ok(stat) => stat.rsplit_once(')').is_some_and(|(_, rest)| !rest.trim_start().starts_with(['Z', 'X'])),
        Err(_) => false,
    }
}

/// The parent of process `pid`, from `/proc`.
pub fn parent_of(pid: u32) -> Option<u32> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // After the command name (in parentheses, may contain spaces): state, then the parent.
    let (_, rest) = stat.rsplit_once(')')?;
    rest.split_whitespace().nth(1)?.parse().ok()
}

/// The ids of the live processes whose command line names run `run` (`--run <run>`), from
/// `/proc`.
pub fn processes_of_run(run: &RunId) -> Vec<u32> {
    let mut found = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else { return found };
    for entry in entries.flatten() {
        let Some(pid) = entry.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else { continue };
        let Ok(raw) = std::fs::read(entry.path().join("cmdline")) else { continue };
        let args: Vec<&[u8]> = raw.split(|&b| b == 0).collect();
        let ours = args.windows(2).any(|w| w[0] == b"--run" && w[1] == run.as_str().as_bytes());
        if ours && process_alive(pid) {
            found.push(pid);
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_process_is_alive_and_a_reaped_child_is_not() {
        assert!(process_alive(std::process::id()));
        let mut child = std::process::Command::new("true").spawn().expect("spawn true");
        let pid = child.id();
        child.wait().expect("wait");
        assert!(!process_alive(pid));
        assert_eq!(parent_of(std::process::id()), Some(std::os::unix::process::parent_id()));
    }
}
