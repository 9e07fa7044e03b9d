//! Border sensors (the candidates for seed): a sensor with fewer than six neighbours of its
//! own group is on the border of its α-lattice, where six is the interior's count. A border
//! sensor whose neighbours of its group do not hang together without it (by their positions,
//! within its active range of each other) is no candidate: it may be the only link between
//! two parts of its group, and the seed is the first sensor the new group takes.

use crate::sggp::{Candidate, Peer};
use crate::{AgentId, SensedTarget, TargetId};
use flock_core::Vec2;

/// The neighbours an interior sensor of an α-lattice has.
pub const INTERIOR_NEIGHBOURS: usize = 6;

/// Whether a sensor of group `group` with these `peers` is a border sensor.
pub fn is_border(peers: &[Peer], group: TargetId) -> bool {
    peers.iter().filter(|p| p.near && p.group == group).count() < INTERIOR_NEIGHBOURS
}

/// Whether the neighbours of group `group` among `peers` (within the active range `range`)
/// fall apart without this sensor: more than one component, an edge between two of them
/// within `range` of each other. If they do not, taking the sensor away cannot disconnect its
/// group.
pub fn links_its_neighbours(peers: &[Peer], group: TargetId, range: f64) -> bool {
    let near: Vec<Vec2> = peers.iter().filter(|p| p.near && p.group == group).map(|p| p.q).collect();
    if near.len() < 2 {
        return false;
    }
    let mut reached = vec![false; near.len()];
    let mut stack = vec![0];
    reached[0] = true;
    while let Some(a) = stack.pop() {
        for b in 0..near.len() {
            if !reached[b] && (near[a] - near[b]).norm_squared() <= range * range {
                reached[b] = true;
                stack.push(b);
            }
        }
    }
    reached.iter().any(|r| !r)
}

/// Sensor `me` at `q` as a candidate for a session towards `receiver`: its distance to that
/// target, if it senses it.
pub fn candidacy(me: AgentId, q: Vec2, targets: &[SensedTarget], receiver: TargetId) -> Option<Candidate> {
    targets.iter().find(|t| t.id == receiver).map(|t| Candidate { distance: (t.q - q).norm(), id: me })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn peer(id: u32, x: f64, y: f64) -> Peer<'static> {
        Peer {
            id: AgentId(id),
            q: Vec2::new(x, y),
            group: TargetId(0),
            digest: None,
            progress: None,
            near: true,
            touching: true,
        }
    }

    #[test]
    fn the_middle_of_a_path_links_its_neighbours_and_a_corner_does_not() {
        // The middle of 0–1–2, 5 apart, range 6: its neighbours are 10 apart.
        assert!(links_its_neighbours(&[peer(0, -5.0, 0.0), peer(2, 5.0, 0.0)], TargetId(0), 6.0));
        // A corner of a triangular lattice: its two neighbours are 5 apart.
        assert!(!links_its_neighbours(&[peer(0, 5.0, 0.0), peer(2, 2.5, 4.33)], TargetId(0), 6.0));
        // A leaf, and a sensor whose far neighbour is of another group.
        assert!(!links_its_neighbours(&[peer(0, 5.0, 0.0)], TargetId(0), 6.0));
        let other = Peer { group: TargetId(1), ..peer(2, -5.0, 0.0) };
        assert!(!links_its_neighbours(&[peer(0, 5.0, 0.0), other], TargetId(0), 6.0));
    }
}
