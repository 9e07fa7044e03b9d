//! The beacon: the state a sensor broadcasts to its radio neighbours every round.

use crate::sggp::progress::Progress;
use crate::sggp::Digest;
use crate::{AgentId, TargetId};
use serde::{Deserialize, Serialize};

/// A sensor's broadcast state of one round, plain data of bounded size. Neighbours use it for
/// the α term and the consensus (25), and read the SGGP digest from it.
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
    /// The sender's state in an SGGP session, while it is in one.
    pub sggp: Option<Digest>,
    /// How far the sender knows the groups have come through their SGGP sessions, once it
    /// knows anything ([`crate::sggp::progress`]).
    pub progress: Option<Progress>,
}

impl Beacon {
    /// The sender's consensus values `(d_j^α, r_j^α, r_j)`.
    pub fn spacing(&self) -> flock_core::control::AdaptiveSpacing {
        flock_core::control::AdaptiveSpacing { d_alpha: self.d_alpha, r_alpha: self.r_alpha, r: self.r }
    }

    /// The beacon of sensor `id` in `round` at rest at the origin, with unit spacings, group 0
    /// and no session: a plain value for tests and examples.
    pub fn resting(id: AgentId, round: u64) -> Self {
        Self {
            id,
            round,
            t: 0.0,
            q: [0.0; 2],
            p: [0.0; 2],
            d_alpha: 1.0,
            r_alpha: 1.0,
            r: 1.0,
            group: TargetId(0),
            sggp: None,
            progress: None,
        }
    }
}
