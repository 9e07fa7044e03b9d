//! The two kinds of id, as distinct types so that a sensor's id is never taken for a target's.
//! Both are plain `u32`s on the wire and in files (`#[serde(transparent)]`).

use serde::{Deserialize, Serialize};
use std::fmt;

/// Identifies a sensor; ids are dense, `0..n`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct AgentId(pub u32);

/// Identifies a target; a group of sensors is named by the target it tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct TargetId(pub u32);

impl AgentId {
    /// The sensor `i` of `0..n`.
    pub fn of_index(i: usize) -> Self {
        AgentId(i as u32)
    }

    /// Its place in `0..n` (ids are dense).
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// The sensors `0..n`.
    pub fn all(n: usize) -> impl DoubleEndedIterator<Item = AgentId> + ExactSizeIterator {
        (0..n as u32).map(AgentId)
    }
}

impl fmt::Display for AgentId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl fmt::Display for TargetId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl std::str::FromStr for AgentId {
    type Err = std::num::ParseIntError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        s.parse().map(AgentId)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_plain_integers_on_the_wire_and_in_text() {
        assert_eq!(serde_json::to_string(&AgentId(7)).ok().as_deref(), Some("7"));
        assert_eq!(serde_json::from_str::<TargetId>("3").ok(), Some(TargetId(3)));
        assert_eq!(AgentId(12).to_string(), "12");
        assert_eq!("41".parse::<AgentId>(), Ok(AgentId(41)));
        assert_eq!(AgentId::all(3).collect::<Vec<_>>(), vec![AgentId(0), AgentId(1), AgentId(2)]);
        assert_eq!(AgentId::of_index(5).index(), 5);
    }
}
