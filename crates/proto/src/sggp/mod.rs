//! The seed growing graph partition (SGGP, La & Sheng 2012, Section 4.1), made robust to
//! lost, late and duplicated messages and to crashed sensors. docs/protocol.md is the spec.
//!
//! - [`border`]: who may be a seed (fewer than six neighbours of its group).
//! - [`election`]: the seed election with extinction and the count tree.
//! - [`tally`]: the counts as sets of `(id, growth key)`.
//! - [`growth`]: whom the seed admits (the counting number) and whom a father passes it on to.
//! - [`plan`] and [`quota`]: what each split and merge moves.
//! - [`machine`]: the sensor's state machine over all of them.

pub mod border;
pub mod election;
pub mod growth;
pub mod machine;
pub mod messages;
pub mod plan;
pub mod quota;
pub mod session;
pub mod tally;

pub use machine::{Sggp, SggpInput};
pub use messages::{Count, Grow, Grown, ProtocolMessage};
pub use session::{Candidate, Digest, Phase, SessionId};

use crate::{AgentId, TargetId};
use flock_core::Vec2;
use serde::{Deserialize, Serialize};

/// A neighbour as the protocol sees it: from its newest beacon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peer {
    /// Its id.
    pub id: AgentId,
    /// Its position (predicted to the own observation time, like the control law's).
    pub q: Vec2,
    /// Its group.
    pub group: TargetId,
    /// Its digest of a session, if it is in one.
    pub digest: Option<Digest>,
    /// Whether it is within the sensor's active range (a neighbour in the paper's sense); the
    /// others are heard but only keep the tree's edges and carry counts.
    pub near: bool,
}

/// How the protocol is tuned (scenario table `[partition]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SggpConfig {
    /// The network's nominal size `n` (known to every sensor, as in the paper).
    pub network_size: usize,
    /// An attempt its best candidate has not won after this many rounds is given up for a new
    /// one (by the best; the other sensors half an attempt later).
    pub attempt_rounds: u64,
    /// An unacknowledged message is sent again after this many rounds.
    pub retry_rounds: u64,
    /// A sensor keeps telling that a session is done for this many rounds (and again while
    /// a neighbour is behind).
    pub linger_rounds: u64,
    /// A neighbour not heard for more than this many rounds no longer takes part.
    pub presence_rounds: u64,
}

impl SggpConfig {
    /// The project's defaults (docs/scenario.md) for a network of `n` sensors.
    pub fn for_network(n: usize) -> Self {
        Self { network_size: n, attempt_rounds: 600, retry_rounds: 4, linger_rounds: 50, presence_rounds: 12 }
    }
}

/// What a sensor reports of the protocol to the world with its control (the runtime's
/// invariant checker and the summary read it; the sensors never do).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SggpStatus {
    /// The session it is in (or just finished as seed this round).
    pub session: Option<SessionId>,
    /// Its attempt.
    pub attempt: u16,
    /// Its phase.
    pub phase: Phase,
    /// Whether it is the seed that won this attempt.
    pub seed: bool,
}

impl Default for SggpStatus {
    fn default() -> Self {
        Self { session: None, attempt: 0, phase: Phase::Done, seed: false }
    }
}
