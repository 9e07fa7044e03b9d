//! The sensor's table of what it heard from its radio neighbours: newest beacon per sender,
//! kept sorted by id so every sum over neighbours runs in id order.

use crate::beacon::Beacon;
use crate::AgentId;

/// One neighbour's newest beacon and the round in which it arrived.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heard {
    /// The newest beacon of this sender.
    pub beacon: Beacon,
    /// Receiver's round in which it arrived.
    pub heard_in: u64,
}

/// Newest beacon per neighbour, by increasing id.
#[derive(Debug, Clone, Default)]
pub struct NeighbourTable {
    entries: Vec<Heard>,
}

impl NeighbourTable {
    /// Records `beacon`, received in round `round`. An older beacon of the same sender than the
    /// one held (a late or duplicated message) is ignored.
    pub fn hear(&mut self, beacon: Beacon, round: u64) {
        match self
            .entries
            .binary_search_by_key(&beacon.id, |h| h.beacon.id)
        {
            Ok(at) => {
                let held = &mut self.entries[at];
                if beacon.round >= held.beacon.round {
                    *held = Heard {
                        beacon,
                        heard_in: round,
                    };
                }
            }
            Err(at) => self.entries.insert(
                at,
                Heard {
                    beacon,
                    heard_in: round,
                },
            ),
        }
    }

    /// Forgets every neighbour not heard for more than `timeout` rounds before `round`.
    pub fn expire(&mut self, round: u64, timeout: u64) {
        self.entries
            .retain(|h| round.saturating_sub(h.heard_in) <= timeout);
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
        self.entries
            .binary_search_by_key(&id, |h| h.beacon.id)
            .ok()
            .map(|at| &self.entries[at])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn beacon(id: AgentId, round: u64) -> Beacon {
        Beacon {
            id,
            round,
            t: 0.0,
            q: [id as f64, 0.0],
            p: [0.0; 2],
            d_alpha: 1.0,
            r_alpha: 1.0,
            r: 1.0,
            group: 0,
        }
    }

    proptest! {
        #[test]
        fn sorted_unique_newest_whatever_the_arrival_order(msgs in proptest::collection::vec((0u32..20, 0u64..50), 0..100)) {
            let mut t = NeighbourTable::default();
            for &(id, round) in &msgs { t.hear(beacon(id, round), 100); }
            let ids: Vec<_> = t.iter().map(|h| h.beacon.id).collect();
            let mut expect: Vec<_> = msgs.iter().map(|m| m.0).collect();
            expect.sort_unstable();
            expect.dedup();
            prop_assert_eq!(&ids, &expect);
            for h in t.iter() {
                let newest = msgs.iter().filter(|m| m.0 == h.beacon.id).map(|m| m.1).max();
                prop_assert_eq!(Some(h.beacon.round), newest);
            }
        }
    }

    #[test]
    fn stale_neighbours_age_out() {
        let mut t = NeighbourTable::default();
        t.hear(beacon(1, 0), 0);
        t.hear(beacon(2, 3), 3);
        t.expire(4, 2);
        assert!(t.get(1).is_none());
        assert!(t.get(2).is_some());
    }
}
