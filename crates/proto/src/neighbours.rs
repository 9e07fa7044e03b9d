//! The sensor's table of what it heard from its radio neighbours: newest beacon per sender,
//! kept sorted by id so every sum over neighbours runs in id order.

use crate::beacon::Beacon;
use crate::AgentId;
use serde::{Deserialize, Serialize};

/// One neighbour's newest beacon and the round in which it arrived.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Heard {
    /// The newest beacon of this sender.
    pub beacon: Beacon,
    /// Receiver's round in which it arrived.
    pub heard_in: u64,
}

/// Newest beacon per neighbour, by increasing id.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct NeighbourTable {
    entries: Vec<Heard>,
}

impl NeighbourTable {
    /// Records `beacon`, received in round `round`. An older beacon of the same sender than the
    /// one held (a late or duplicated message) is ignored.
    pub fn hear(&mut self, beacon: Beacon, round: u64) {
        self.hear_all(std::iter::once(&beacon), round);
    }

    /// Records every beacon of `beacons`, received in round `round`, as [`NeighbourTable::hear`]
    /// would one by one. Beacons by increasing sender id (the usual order of an inbox) are
    /// merged in one forward pass over the table, which reads memory in order; any other order
    /// falls back to a binary search per beacon.
    pub fn hear_all<'b>(&mut self, beacons: impl Iterator<Item = &'b Beacon>, round: u64) {
        let mut cursor = 0;
        for beacon in beacons {
            let in_order = cursor == 0 || self.entries[cursor - 1].beacon.id < beacon.id;
            let at = if in_order {
                let mut at = cursor;
                while at < self.entries.len() && self.entries[at].beacon.id < beacon.id {
                    at += 1;
                }
                at
            } else {
                self.entries.partition_point(|h| h.beacon.id < beacon.id)
            };
            match self.entries.get_mut(at) {
                Some(held) if held.beacon.id == beacon.id => {
                    if beacon.round >= held.beacon.round {
                        *held = Heard { beacon: *beacon, heard_in: round };
                    }
                }
                _ => self.entries.insert(at, Heard { beacon: *beacon, heard_in: round }),
            }
            cursor = at + 1;
        }
    }

    /// Forgets every neighbour not heard for more than `timeout` rounds before `round`.
    pub fn expire(&mut self, round: u64, timeout: u64) {
        self.entries.retain(|h| round.saturating_sub(h.heard_in) <= timeout);
    }

    /// All neighbours, by increasing id.
    pub fn iter(&self) -> impl Iterator<Item = &Heard> {
        self.entries.iter()
    }

    /// Number of neighbours held.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether nothing is held.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The held beacon of `id`, if any.
    pub fn get(&self, id: AgentId) -> Option<&Heard> {
        self.entries.binary_search_by_key(&id, |h| h.beacon.id).ok().map(|at| &self.entries[at])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn beacon(id: AgentId, round: u64) -> Beacon {
        Beacon { q: [id.0 as f64, 0.0], ..Beacon::resting(id, round) }
    }

    proptest! {
        #[test]
        fn sorted_unique_newest_whatever_the_arrival_order(
            msgs in proptest::collection::vec((0u32..20, 0u64..50), 0..100),
            batch in proptest::collection::vec((0u32..20, 0u64..50), 0..30),
            sort_batch in proptest::bool::ANY,
        ) {
            let mut t = NeighbourTable::default();
            for &(id, round) in &msgs { t.hear(beacon(AgentId(id), round), 100); }
            let mut batch = batch;
            if sort_batch { batch.sort_unstable(); }
            let mut one_by_one = t.clone();
            for &(id, round) in &batch { one_by_one.hear(beacon(AgentId(id), round), 101); }
            let beacons: Vec<Beacon> = batch.iter().map(|&(id, round)| beacon(AgentId(id), round)).collect();
            t.hear_all(beacons.iter(), 101);
            prop_assert_eq!(&t.entries, &one_by_one.entries);
            let msgs: Vec<_> = msgs.iter().chain(batch.iter()).copied().collect();
            let ids: Vec<_> = t.iter().map(|h| h.beacon.id).collect();
            let mut expect: Vec<_> = msgs.iter().map(|m| AgentId(m.0)).collect();
            expect.sort_unstable();
            expect.dedup();
            prop_assert_eq!(&ids, &expect);
            for h in t.iter() {
                let newest = msgs.iter().filter(|m| AgentId(m.0) == h.beacon.id).map(|m| m.1).max();
                prop_assert_eq!(Some(h.beacon.round), newest);
            }
        }
    }

    #[test]
    fn stale_neighbours_age_out() {
        let mut t = NeighbourTable::default();
        t.hear(beacon(AgentId(1), 0), 0);
        t.hear(beacon(AgentId(2), 3), 3);
        t.expire(4, 2);
        assert!(t.get(AgentId(1)).is_none());
        assert!(t.get(AgentId(2)).is_some());
    }
}
