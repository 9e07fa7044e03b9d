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

/// How many donor sensors of a subtree have each key, by increasing key.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Tally {
    /// `(key, count)` by increasing key, counts positive.
    pub cells: Vec<(Key, u16)>,
    /// Relays of the subtree: sensors that joined the receiver in an earlier attempt of the
    /// session. They are not given again, but they count towards the seed's quorum (the donor
    /// and its given sensors together are never more than its nominal size).
    pub relays: u16,
}

impl Tally {
    /// The tally of a sensor with key `own` (`None`: a relay, not counted) over its children's.
    pub fn of<'a>(own: Option<Key>, children: impl Iterator<Item = &'a Tally>) -> Self {
        let mut all: std::collections::BTreeMap<Key, u16> = std::collections::BTreeMap::new();
        let mut relays = u16::from(own.is_none());
        if let Some(key) = own {
            all.insert(key, 1);
        }
        for child in children {
            relays = relays.saturating_add(child.relays);
            for &(key, count) in &child.cells {
                let slot = all.entry(key).or_insert(0);
                *slot = slot.saturating_add(count);
            }
        }
        Tally { cells: all.into_iter().collect(), relays }
    }

    /// Donor sensors and relays: what the quorum counts.
    pub fn reached(&self) -> usize {
        self.total() + self.relays as usize
    }

    /// Donor sensors in all.
    pub fn total(&self) -> usize {
        self.cells.iter().map(|c| c.1 as usize).sum()
    }

    /// Donor sensors of key `key`.
    pub fn count_at(&self, key: Key) -> usize {
        self.cells.binary_search_by_key(&key, |c| c.0).map_or(0, |i| self.cells[i].1 as usize)
    }

    /// Whether a donor sensor's key is smaller than `key`.
    pub fn any_below(&self, key: Key) -> bool {
        self.cells.first().is_some_and(|c| c.0 < key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tallies_merge_by_key() {
        let key = |p: i16, side: Side| Key { potential: p, side };
        let a = Tally::of(Some(key(-3, Side::Both)), std::iter::empty());
        let b = Tally::of(Some(key(-3, Side::Both)), std::iter::empty());
        let relay = Tally::of(None, std::iter::empty());
        let father = Tally::of(Some(key(-5, Side::Higher)), [a, b, relay].iter());
        assert_eq!(father.cells, vec![(key(-5, Side::Higher), 1), (key(-3, Side::Both), 2)]);
        assert_eq!(father.total(), 3);
        assert_eq!(father.reached(), 4);
        assert_eq!(father.count_at(key(-3, Side::Both)), 2);
        assert!(father.any_below(key(-3, Side::Both)) && !father.any_below(key(-5, Side::Higher)));
        assert!(key(-3, Side::Lower) < key(-3, Side::Higher) && key(-4, Side::Higher) < key(-3, Side::Lower));
        assert_eq!(potential(2, 7), -5);
        assert_eq!(Side::of(true, false), Side::Lower);
    }
}
