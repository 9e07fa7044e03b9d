//! What identifies an SGGP session and what every sensor tells its neighbours about it in each
//! beacon (the digest).

use crate::sggp::change::TargetSet;
use crate::sggp::owed::NOT_OWED;
use crate::sggp::pocket::Pocket;
use crate::{AgentId, TargetId};
use serde::{Deserialize, Serialize};

/// One SGGP session: the sensors of group `donor` give some of their members to group
/// `receiver`. An elementary target change (the tick it was observed at, its step within the
/// tick, the targets tracked before it: [`crate::sggp::change`]) opens one session per donor
/// group (a split) or a sequence of parts (a merge). Ordered by epoch, step, then part: a
/// larger id is newer. Everything a session asks follows from its id and `n`
/// ([`crate::sggp::plan::plan`]), so a sensor that only hears of it knows it too.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct SessionId {
    /// The tick at which the target change was observed.
    pub epoch: u64,
    /// Its step among that tick's changes.
    pub step: u16,
    /// Index of the part within a merge (0 for a split).
    pub part: u16,
    /// The group that gives sensors away.
    pub donor: TargetId,
    /// The group they join.
    pub receiver: TargetId,
    /// The targets tracked before the change.
    pub before: TargetSet,
}

impl SessionId {
    /// Whether this session comes after `other`: a later change, or a later part of the same
    /// merge.
    pub fn is_newer_than(&self, other: &SessionId) -> bool {
        (self.epoch, self.step, self.part) > (other.epoch, other.step, other.part)
    }

    /// Whether it is a part of a merge (the donor's target vanished; the receiver was tracked
    /// before) rather than a split (the receiver's target appeared).
    pub fn is_merge(&self) -> bool {
        self.before.contains(self.receiver)
    }

    /// The targets tracked after its change.
    pub fn after(&self) -> TargetSet {
        if self.is_merge() {
            self.before.without(self.donor)
        } else {
            self.before.with(self.receiver)
        }
    }

    /// The place in time of its change: tick, then step.
    pub fn change_key(&self) -> (u64, u16) {
        (self.epoch, self.step)
    }
}

/// Where a sensor is in a session's attempt. Ordered: a later phase never goes back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Phase {
    /// Electing the seed: exchanging the best candidate, building the count tree.
    Electing,
    /// The seed has won; this sensor knows its part of the growth.
    Growing,
    /// The seed heard that the growth finished; nothing more happens in this session.
    Done,
}

/// A candidate for seed: a border sensor and its distance to the receiver's target. Smaller
/// distance wins, ties go to the smaller id.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Distance from the candidate to the receiver's target when its attempt began.
    pub distance: f64,
    /// The candidate.
    pub id: AgentId,
}

impl Candidate {
    /// Whether `self` beats `other`.
    pub fn beats(&self, other: &Candidate) -> bool {
        (self.distance, self.id) < (other.distance, other.id)
    }

    /// The better of two optional candidates.
    pub fn best(a: Option<Candidate>, b: Option<Candidate>) -> Option<Candidate> {
        match (a, b) {
            (Some(x), Some(y)) => Some(if y.beats(&x) { y } else { x }),
            (x, None) => x,
            (None, y) => y,
        }
    }
}

/// The bit of `id` in a [`Digest::heard`] mask.
pub fn heard_bit(id: AgentId) -> u64 {
    1u64 << (id.0 % 64)
}

/// A sensor's state in one session, sent in every beacon while the session lasts. Neighbours
/// read the best candidate, the count tree and the phase from it; it also acknowledges the
/// addressed messages (`heard`), so a lost message is sent again.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Digest {
    /// The session.
    pub session: SessionId,
    /// The attempt (0 first; a new attempt begins when one times out).
    pub attempt: u16,
    /// Phase of this sensor in the attempt.
    pub phase: Phase,
    /// `Done` because its election ran out, learning of no win: the end is its own and ends
    /// no neighbour's session (they may have begun later, or hear of a win it missed).
    pub ran_out: bool,
    /// The best candidate this sensor knows.
    pub best: Option<Candidate>,
    /// Its generation: hops from the best candidate along the count tree.
    pub generation: u16,
    /// The neighbour it counts through (its father in the tree), or, growing, the one that
    /// named it; `None` for the seed itself.
    pub father: Option<AgentId>,
    /// The sequence number of the count it sent its father and holds to (its place in the
    /// tree is then fixed); 0 while it is not counted (it counts again). A father waits until
    /// it holds that count. A count's number is above the sensor's last one and at least the
    /// rounds since the session's change plus one (saturating at `u16::MAX`): a sensor that
    /// crashed and restarted begins again with nothing, and its new counts must still be newer
    /// than those its fathers hold from its earlier life (a father ignores a count no newer
    /// than the one it holds).
    pub seq: u16,
    /// The anchor it knows (the candidate farthest from the target).
    pub anchor: Option<Candidate>,
    /// Its hops from the anchor.
    pub anchor_hops: u16,
    /// Bits ([`heard_bit`]) of the sensors whose count (while electing) or growth report
    /// (while growing) it holds.
    pub heard: u64,
    /// Lingering as a donor sensor of a split: the donor sensors it reaches ([`Pocket`]).
    pub pocket: Option<Pocket>,
    /// Electing as a donor sensor: its hops to the nearest donor sensor that sees a session of
    /// an earlier change still bringing sensors to the donor group, [`NOT_OWED`] if none
    /// ([`crate::sggp::owed`]): the seed waits for them.
    pub owed: u8,
}

impl Digest {
    /// What a sensor tells while it lingers after `attempt` of `session` ended: done, and
    /// (a donor sensor of a split) the donor sensors it reaches.
    pub fn done(session: SessionId, attempt: u16, pocket: Option<Pocket>) -> Self {
        Digest {
            session,
            attempt,
            phase: Phase::Done,
            ran_out: false,
            best: None,
            generation: 0,
            father: None,
            seq: 0,
            anchor: None,
            anchor_hops: 0,
            heard: 0,
            pocket,
            owed: NOT_OWED,
        }
    }
}
