//! The seed growing graph partition (SGGP, La & Sheng 2012, Section 4.1), made robust to
//! lost, late and duplicated messages and to crashed sensors. docs/protocol.md is the spec.
//!
//! # Glossary
//! The paper's words where the paper has the concept; one name for each concept it lacks.
//!
//! | word | meaning | in the code |
//! | --- | --- | --- |
//! | session | one donor group giving sensors to one receiver group after a target event (a split, or a part of a merge) | [`SessionId`] |
//! | epoch | the round at which the target event was observed | [`SessionId::epoch`] |
//! | attempt | one election and growth of a session; a new one begins when one times out or its source is gone | [`Digest::attempt`] |
//! | border sensor | a sensor with fewer than six neighbours of its group: a candidate | [`border`] |
//! | candidate, best candidate | a border sensor and its distance to the new target; the nearest wins | [`Candidate`] |
//! | seed (the paper's SS) | the best candidate once it won the attempt | [`SggpStatus::seed`] |
//! | anchor | the border sensor farthest from the new target: what the donor keeps grows from it | [`Digest::anchor`] |
//! | generation | hops from the best candidate along the count tree | [`Digest::generation`] |
//! | anchor hops | hops from the anchor | [`Digest::anchor_hops`] |
//! | father, sons | a sensor counts through its father; its sons count through it | [`Digest::father`] |
//! | priority (P) | of several neighbours one generation nearer the seed, the one of the smallest id is the father: it counts the shared son | [`election`] |
//! | count, counting number (CN) | what a subtree reports to its father: its donor sensors with their growth keys, as a set, so the seed's count is exact | [`Count`], [`tally::Tally`] |
//! | count sequence number | which of a sensor's counts of the attempt a message or digest is (from 1) | [`Count::seq`], [`Digest::seq`] |
//! | growth key | the order in which the seed admits donor sensors: level (generation − anchor hops), side, remoteness | [`tally::Key`] |
//! | admission | the donor sensors the seed admits, by id | [`Grow::admitted`] |
//! | direct brothers (DB) | the sons named in one `Grow`: each son's direct brothers are the others | [`Grow::sons`] |
//! | relay | a sensor that joined the receiver in an earlier attempt and passes counts on | [`tally::Tally::relays`] |
//! | passer | a donor sensor that came into the group after the session's change: in the session, not counted, it passes waves and counts on | [`tally::Tally::passers`] |
//! | owed | an earlier change's session still bringing sensors to the donor: its seed waits | [`owed`], [`Digest::owed`] |
//! | digest | what a sensor tells of its session in every beacon | [`Digest`] |
//! | lingering | telling for a while after a session that it is done | [`timers::Timer::Linger`] |
//! | pocket | a few donor sensors a split's growth cut off from the rest of the donor | [`pocket::Pocket`] |
//!
//! # Files
//! - [`machine`]: [`Sggp`], the sensor's state machine and its whole public surface (what a
//!   round does, in order: [`Sggp`]'s doc). Its stages: `electing.rs` (a session's round and
//!   the election), `growing.rs` (the growth of a won attempt), `lingering.rs` (after a
//!   session); its state within a session: `session.rs`; its waits: [`timers`].
//! - [`border`]: who may be a seed. [`election`]: the election with extinction and the count
//!   tree. [`tally`]: the counts as sets of `(id, growth key)`. [`growth`]: whom the seed
//!   admits and whom a father passes the growth on to. [`plan`] and [`quota`]: what each split
//!   and merge moves; [`owed`]: what earlier changes still owe a group, which its seed waits
//!   for; [`progress`]: the gossip that tells it when they are over. [`pocket`]: what a lingering donor sensor reaches. [`digest`] and
//!   [`messages`]: what travels.

pub mod border;
pub mod change;
pub mod digest;
mod electing;
pub mod election;
mod growing;
pub mod growth;
mod lingering;
pub mod machine;
pub mod messages;
pub mod owed;
pub mod plan;
pub mod pocket;
pub mod progress;
pub mod quota;
mod session;
pub mod tally;
pub mod timers;

pub use change::{Change, TargetSet};
pub use digest::{heard_bit, Candidate, Digest, Phase, SessionId};
pub use machine::{Sggp, SggpInput};
pub use messages::{Count, Grow, Grown, ProtocolMessage};

use crate::{AgentId, TargetId};
use flock_core::Vec2;
use serde::{Deserialize, Serialize};

/// A neighbour as the protocol sees it: from its newest beacon, whose digest and progress it
/// borrows (a sensor hears about thirty neighbours a round; copying them cost a tenth of its
/// step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peer<'b> {
    /// Its id.
    pub id: AgentId,
    /// Its position (predicted to the own observation time, like the control law's).
    pub q: Vec2,
    /// Its group.
    pub group: TargetId,
    /// Its digest of a session, if it is in one.
    pub digest: Option<&'b Digest>,
    /// How far it knows the groups have come through their sessions ([`progress`]), if it
    /// knows anything.
    pub progress: Option<&'b progress::Progress>,
    /// Whether it is within the sensor's active range (a neighbour in the paper's sense); the
    /// others are heard but only keep the tree's edges and carry counts.
    pub near: bool,
    /// Whether the link to it is sure enough to join a group by: near, and within the active
    /// range less [`JOIN_MARGIN`], since positions come from beacons a few rounds old.
    pub touching: bool,
}

/// A sensor joins a group only by a neighbour that lies this fraction within its active range
/// ([`Peer::touching`]), so that it truly is in range of the group it joins.
pub const JOIN_MARGIN: f64 = 0.02;

/// How many attempts' worth of rounds a session's election may take before it ends.
pub const ELECTION_ATTEMPTS: u64 = 3;

/// The largest `attempt_rounds`: a session's rounds then stay far below the 65 535 that
/// count numbers reach ([`Digest::seq`]: rounds since the change, saturating).
pub const MAX_ATTEMPT_ROUNDS: u64 = 10_000;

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
    /// A candidate whose count misses some of the donor (held sensors, or fewer than the
    /// donor's nominal size) wins only once the sensors it counts have not changed for this
    /// many rounds: a part of the donor a crash cut from its fathers is still counting again.
    pub settle_rounds: u64,
}

impl SggpConfig {
    /// The project's defaults (docs/scenario.md) for a network of `n` sensors.
    pub fn for_network(n: usize) -> Self {
        Self {
            network_size: n,
            attempt_rounds: 600,
            retry_rounds: 4,
            linger_rounds: 50,
            presence_rounds: 12,
            settle_rounds: 80,
        }
    }

    /// A best candidate that has not won this many rounds after it began a session ends it
    /// (three attempts' worth), and every other sensor that has not learnt of a win half an
    /// attempt later: whatever moved stays moved.
    pub fn election_rounds(&self) -> u64 {
        ELECTION_ATTEMPTS * self.attempt_rounds
    }

    /// A sensor is in one session for at most this many rounds: the election (with the half
    /// attempt more of a sensor that is not the best candidate), then a growth of at most
    /// `attempt_rounds`.
    pub fn session_rounds(&self) -> u64 {
        self.election_rounds() + self.attempt_rounds / 2 + self.attempt_rounds
    }

    /// The rounds a network may take over one elementary change whose sessions are `parts`
    /// (1 for a split, one per remaining group for a merge), once the changes before it are
    /// over: each part a session, then a hand-over while its sensors linger.
    pub fn change_rounds(&self, parts: usize) -> u64 {
        parts.max(1) as u64 * (self.session_rounds() + self.linger_rounds)
    }

    /// The round by which `change` is over, the changes before it over by round `before` (0:
    /// none): its sessions wait for those, so its bound runs from the later of its epoch and
    /// theirs, for [`SggpConfig::change_rounds`].
    pub fn change_deadline(&self, before: u64, change: &Change) -> u64 {
        change.epoch.max(before) + self.change_rounds(change.parts())
    }

    /// The round by which all of `changes` (in order) are over ([`SggpConfig::change_deadline`]).
    pub fn deadline_of<'c>(&self, changes: impl IntoIterator<Item = &'c Change>) -> u64 {
        changes.into_iter().fold(0, |before, c| self.change_deadline(before, c))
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
