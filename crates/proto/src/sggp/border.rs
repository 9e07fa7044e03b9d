//! Border sensors (the candidates for seed): a sensor with fewer than six neighbours of its
//! own group is on the border of its α-lattice, where six is the interior's count.

use crate::sggp::{Candidate, Peer};
use crate::{AgentId, SensedTarget, TargetId};
use flock_core::Vec2;

/// The neighbours an interior sensor of an α-lattice has.
pub const INTERIOR_NEIGHBOURS: usize = 6;

/// Whether a sensor of group `group` with these `peers` is a border sensor.
pub fn is_border(peers: &[Peer], group: TargetId) -> bool {
    peers.iter().filter(|p| p.near && p.group == group).count() < INTERIOR_NEIGHBOURS
}

/// Sensor `me` at `q` as a candidate for a session towards `receiver`: its distance to that
/// target, if it senses it.
pub fn candidacy(me: AgentId, q: Vec2, targets: &[SensedTarget], receiver: TargetId) -> Option<Candidate> {
    targets.iter().find(|t| t.id == receiver).map(|t| Candidate { distance: (t.q - q).norm(), id: me })
}
