//! The beacon: the state a sensor broadcasts to its radio neighbours every round.

use crate::{AgentId, TargetId};
use serde::{Deserialize, Serialize};

/// A sensor's broadcast state of one round. Fixed size and plain data, so the multi-process
/// runtime can send it zero-copy. Neighbours use it for the α term and the consensus (25).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Beacon {
    /// Sender.
    pub id: AgentId,
    /// The sender's round (the world tick of its observation) when it sent this beacon.
    pub round: u64,
    /// The time of the sender's observation that this beacon reports (s).
    pub t: f64,
    /// Sender's position.
    pub q: [f64; 2],
    /// Sender's velocity.
    pub p: [f64; 2],
    /// Sender's consensus value of `d_i^α` (σ-units).
    pub d_alpha: f64,
    /// Sender's consensus value of `r_i^α` (σ-units).
    pub r_alpha: f64,
    /// Sender's consensus value of `r_i` (Euclidean).
    pub r: f64,
    /// The target the sender's group tracks.
    pub group: TargetId,
}
