//! What every gateway of a run over several hosts knows alike: the hosts, the world's
//! endpoint, and which host runs each sensor.

use flock_proto::AgentId;
use serde::{Deserialize, Serialize};

/// A host's index in the plan; 0 is the world's host.
pub type HostIndex = u16;

/// The world's host.
pub const WORLD_HOST: HostIndex = 0;

/// A host's name: 1–16 characters of `a-z`, `0-9` and `-`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct HostName(String);

impl HostName {
    /// Checks `name`.
    pub fn new(name: &str) -> Result<Self, String> {
        let valid = (1..=16).contains(&name.len())
            && name.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-');
        if valid {
            Ok(Self(name.to_string()))
        } else {
            Err("a host name is 1 to 16 characters of a-z, 0-9 and -".to_string())
        }
    }

    /// The name as text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl TryFrom<String> for HostName {
    type Error = String;
    fn try_from(name: String) -> Result<Self, String> {
        Self::new(&name)
    }
}

impl From<HostName> for String {
    fn from(name: HostName) -> String {
        name.0
    }
}

impl std::fmt::Display for HostName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The layout of one run over several hosts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The run's id: its zenoh keys are under `flock/<run>/`.
    pub run: String,
    /// The hosts, the world's first.
    pub hosts: Vec<HostName>,
    /// The host of each sensor, by id.
    pub assignment: Vec<HostIndex>,
    /// Where the world's host listens.
    pub endpoint: String,
    /// How long the world's host waits for the others to connect (s).
    pub connect_timeout_s: f64,
}

impl Plan {
    /// The host that runs sensor `id`.
    pub fn host_of(&self, id: AgentId) -> HostIndex {
        self.assignment[id.index()]
    }

    /// The sensors host `host` runs, by id.
    pub fn sensors_of(&self, host: HostIndex) -> impl Iterator<Item = AgentId> + '_ {
        (self.assignment.iter().enumerate()).filter(move |(_, &h)| h == host).map(|(i, _)| AgentId::of_index(i))
    }

    /// The host called `name`.
    pub fn host_named(&self, name: &str) -> Option<HostIndex> {
        self.hosts.iter().position(|h| h.as_str() == name).map(|k| k as HostIndex)
    }

    /// The name of host `host`.
    pub fn name(&self, host: HostIndex) -> &HostName {
        &self.hosts[host as usize]
    }

    /// The hosts other than the world's.
    pub fn sensor_hosts(&self) -> impl Iterator<Item = HostIndex> {
        1..self.hosts.len() as HostIndex
    }

    /// The iceoryx2 run id on host `host`: the run's own on the world's host, `<run>-h<k>` on
    /// the k-th other, so that hosts simulated on one machine share no file.
    pub fn local_run(&self, host: HostIndex) -> String {
        match host {
            WORLD_HOST => self.run.clone(),
            k => format!("{}-h{k}", self.run),
        }
    }
}

/// The longest run id a run over several hosts takes (room for `-h<k>`).
pub const MAX_RUN_ID: usize = 27;
