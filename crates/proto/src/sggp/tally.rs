//! The count a subtree of the count tree reports to its father, by growth key.
//!
//! Every donor sensor has two hop distances: `d_s` from the seed and `d_f` from the anchor
//! (the border sensor farthest from the new target). The new group is the `k` donor sensors of
//! the smallest potential `d_s − d_f`. Along a shortest path to the seed the potential never
//! grows, and along one to the anchor it never shrinks, so whole levels of it keep both the
//! new group (it holds the seed) and what the donor keeps (it holds the anchor) connected,
//! whatever the shape of the network (a plain hop count from the seed would cut off pockets of
//! the donor at the network's border). Within the last, partly admitted level the order goes by
//! [`Side`]: first the sensors that have a neighbour of a lower level but none of a higher one
//! (only the new group can hold them), last those with a higher neighbour but no lower one.

use crate::AgentId;
use serde::{Deserialize, Serialize};

/// Which levels a sensor's neighbours reach, in admission order within a level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Side {
    /// A neighbour of a lower level, none of a higher one.
    Lower = 0,
    /// Neighbours of both.
    Both = 1,
    /// Neither.
    Neither = 2,
    /// A neighbour of a higher level, none of a lower one.
    Higher = 3,
}

impl Side {
    /// The side of a sensor with (or without) neighbours of a lower and a higher level.
    pub fn of(lower: bool, higher: bool) -> Self {
        match (lower, higher) {
            (true, false) => Side::Lower,
            (true, true) => Side::Both,
            (false, false) => Side::Neither,
            (false, true) => Side::Higher,
        }
    }
}

/// The growth order of a donor sensor: smaller first. On the wire: three bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(into = "(i16, u8)", try_from = "(i16, u8)")]
pub struct Key {
    /// Its level, `d_s − d_f`.
    pub potential: i16,
    /// Its side within the level.
    pub side: Side,
}

impl From<Key> for (i16, u8) {
    fn from(key: Key) -> Self {
        (key.potential, key.side as u8)
    }
}

impl TryFrom<(i16, u8)> for Key {
    type Error = String;

    fn try_from((potential, side): (i16, u8)) -> Result<Self, String> {
        let side = match side {
            0 => Side::Lower,
            1 => Side::Both,
            2 => Side::Neither,
            3 => Side::Higher,
            other => return Err(format!("no side {other}")),
        };
        Ok(Key { potential, side })
    }
}

/// The level of a sensor `seed_hops` from the seed and `anchor_hops` from the anchor.
pub fn potential(seed_hops: u16, anchor_hops: u16) -> i16 {
    (seed_hops as i32 - anchor_hops as i32).clamp(i16::MIN as i32, i16::MAX as i32) as i16
}

/// The donor sensors of a subtree, each with its key, and its relays: sets of ids, so that a
/// sensor counted through two fathers (the tree changed under late messages) counts once.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Tally {
    /// `(id, key)` of every donor sensor, by id.
    pub members: Vec<(AgentId, Key)>,
    /// Relays, by id: sensors that joined the receiver in an earlier attempt of the session.
    /// They are not given again, but they count towards the seed's quorum (the donor and its
    /// given sensors together are never more than its nominal size).
    pub relays: Vec<AgentId>,
}

impl Tally {
    /// The tally of sensor `me` with key `own` (`None`: a relay) over its children's.
    pub fn of<'a>(me: AgentId, own: Option<Key>, children: impl Iterator<Item = &'a Tally>) -> Self {
        let mut members: std::collections::BTreeMap<AgentId, Key> = std::collections::BTreeMap::new();
        let mut relays: std::collections::BTreeSet<AgentId> = std::collections::BTreeSet::new();
        match own {
            Some(key) => {
                members.insert(me, key);
            }
            None => {
                relays.insert(me);
            }
        }
        for child in children {
            for &(id, key) in &child.members {
                members.entry(id).or_insert(key);
            }
            relays.extend(child.relays.iter().copied());
        }
        relays.retain(|id| !members.contains_key(id));
        Tally { members: members.into_iter().collect(), relays: relays.into_iter().collect() }
    }

    /// Donor sensors and relays: what the quorum counts.
    pub fn reached(&self) -> usize {
        self.members.len() + self.relays.len()
    }

    /// Donor sensors in all.
    pub fn total(&self) -> usize {
        self.members.len()
    }

    /// `(key, count)` by increasing key.
    pub fn cells(&self) -> Vec<(Key, usize)> {
        let mut counts: std::collections::BTreeMap<Key, usize> = std::collections::BTreeMap::new();
        for &(_, key) in &self.members {
            *counts.entry(key).or_insert(0) += 1;
        }
        counts.into_iter().collect()
    }

    /// Whether a donor sensor's key is smaller than `key`, or `key` and among `admitted`.
    pub fn admits_any(&self, key: Key, admitted: &[AgentId]) -> bool {
        self.members.iter().any(|&(id, k)| k < key || (k == key && admitted.binary_search(&id).is_ok()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tallies_are_sets_so_a_sensor_counted_twice_counts_once() {
        let key = |p: i16, side: Side| Key { potential: p, side };
        let a = Tally::of(4, Some(key(-3, Side::Both)), std::iter::empty());
        let b = Tally::of(5, Some(key(-3, Side::Both)), std::iter::empty());
        let relay = Tally::of(6, None, std::iter::empty());
        let father = Tally::of(1, Some(key(-5, Side::Higher)), [a.clone(), b, relay, a].iter());
        assert_eq!(father.total(), 3);
        assert_eq!(father.reached(), 4);
        assert_eq!(father.cells(), vec![(key(-5, Side::Higher), 1), (key(-3, Side::Both), 2)]);
        assert!(father.admits_any(key(-3, Side::Both), &[]));
        assert!(!Tally::of(7, Some(key(2, Side::Lower)), std::iter::empty()).admits_any(key(2, Side::Lower), &[]));
        assert!(Tally::of(7, Some(key(2, Side::Lower)), std::iter::empty()).admits_any(key(2, Side::Lower), &[7]));
        assert!(key(-3, Side::Lower) < key(-3, Side::Higher) && key(-4, Side::Higher) < key(-3, Side::Lower));
        assert_eq!(potential(2, 7), -5);
        assert_eq!(Side::of(true, false), Side::Lower);
    }
}
