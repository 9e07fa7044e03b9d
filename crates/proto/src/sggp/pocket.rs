//! Pockets: the donor sensors a lingering donor sensor reaches through near donor neighbours,
//! while there are at most [`POCKET_LIMIT`] of them. A split's growth can leave a few donor
//! sensors among admitted ones, cut off from the rest of the donor (their links to it were
//! admitted while they were not: crashes or motion made the count's keys wrong). Such a pocket
//! tracks its target with nobody; knowing that it is a pocket, closed and small and without
//! the anchor, lets it go over to the receiver it touches ([`crate::sggp::Sggp`]'s rejoin).
//!
//! Each lingering sensor tells, in its digest, the [`ROOM`] donor sensors nearest to it in hops
//! (ties to the smaller id) within [`POCKET_LIMIT`] hops, built each round from its near donor
//! neighbours' pockets. That is exact once the graph has held still for `POCKET_LIMIT` rounds:
//! a sensor among the `ROOM` nearest of this one is among the `ROOM` nearest of the neighbour
//! on its shortest path (else that neighbour has `ROOM` nearer ones, all as near to this
//! sensor), and an entry that only cycles (its sensor left the donor) gains a hop each round
//! until it is dropped. A component of more than `POCKET_LIMIT` sensors has at least `ROOM`
//! within `POCKET_LIMIT` hops of each of its sensors, so a pocket with room to spare holds its
//! whole component.

use crate::AgentId;
use serde::{Deserialize, Serialize};

/// The largest pocket that knows it is one.
pub const POCKET_LIMIT: usize = 12;

/// How many sensors a pocket tells: one more than [`POCKET_LIMIT`], to say there are more.
pub const ROOM: usize = POCKET_LIMIT + 1;

/// Whether a pocket of `sensors` may go over to the receiver, the donor keeping `keep`: at most
/// [`POCKET_LIMIT`], and less than half of `keep` (so it is not the donor's main part). The
/// sensors' rule and the invariant checker's both.
pub fn may_go_over(sensors: usize, keep: usize) -> bool {
    sensors <= POCKET_LIMIT && 2 * sensors < keep
}

/// The donor sensors nearest to a lingering donor sensor, itself first, by hops then id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Pocket {
    ids: [AgentId; ROOM],
    hops: [u8; ROOM],
    /// Bit `k`: sensor `ids[k]` has a near neighbour in the receiver.
    touching: u16,
    len: u8,
    /// Whether it reaches a donor sensor outside the session's lingering (one that came into
    /// the donor later, or one already in a later session): it is then linked to more of the
    /// donor than it tells, whatever its size, and never cut off.
    open: bool,
}

impl Pocket {
    /// The pocket of `me` (touching the receiver or not; `open`: with a near donor neighbour
    /// outside the session's lingering) from the pockets its near donor neighbours tell.
    pub fn around(me: AgentId, touching: bool, open: bool, neighbours: impl IntoIterator<Item = Pocket>) -> Pocket {
        let mut pocket =
            Pocket { ids: [AgentId(0); ROOM], hops: [0; ROOM], touching: u16::from(touching), len: 1, open };
        pocket.ids[0] = me;
        for heard in neighbours {
            pocket.open |= heard.open;
            for k in 0..heard.len() {
                let hops = heard.hops[k].saturating_add(1);
                if usize::from(hops) <= POCKET_LIMIT {
                    pocket.take(heard.ids[k], hops, heard.touching & (1 << k) != 0);
                }
            }
        }
        pocket
    }

    /// Takes in sensor `id` at `hops` (keeping its fewest hops and the `ROOM` nearest).
    fn take(&mut self, id: AgentId, hops: u8, touching: bool) {
        let len = self.len();
        if let Some(k) = self.ids[..len].iter().position(|&x| x == id) {
            if self.hops[k] <= hops {
                self.touching |= u16::from(touching) << k;
                return;
            }
            self.remove(k);
        }
        let len = self.len();
        let at = (0..len).find(|&k| (hops, id) < (self.hops[k], self.ids[k])).unwrap_or(len);
        if at == ROOM {
            return;
        }
        let end = len.min(ROOM - 1);
        for k in (at..end).rev() {
            self.ids[k + 1] = self.ids[k];
            self.hops[k + 1] = self.hops[k];
        }
        let below = self.touching & ((1 << at) - 1);
        let above = (self.touching >> at) << (at + 1);
        self.touching = (below | above | (u16::from(touching) << at)) & ((1u32 << ROOM) - 1) as u16;
        self.ids[at] = id;
        self.hops[at] = hops;
        self.len = (end + 1) as u8;
    }

    /// Removes entry `k`.
    fn remove(&mut self, k: usize) {
        let len = self.len();
        for j in k..len - 1 {
            self.ids[j] = self.ids[j + 1];
            self.hops[j] = self.hops[j + 1];
        }
        let below = self.touching & ((1 << k) - 1);
        let above = (self.touching >> (k + 1)) << k;
        self.touching = below | above;
        self.len -= 1;
    }

    /// How many sensors it tells (`ROOM`: more than [`POCKET_LIMIT`] lie within its hops).
    pub(crate) fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// Whether it is its sensor's whole component of the donor: at most [`POCKET_LIMIT`], and
    /// not [`Pocket::open`].
    pub fn is_closed(&self) -> bool {
        self.len() <= POCKET_LIMIT && !self.open
    }

    /// Its sensors.
    pub fn ids(&self) -> &[AgentId] {
        &self.ids[..self.len()]
    }

    /// Whether one of its sensors has a near neighbour in the receiver.
    pub fn touches(&self) -> bool {
        self.touching != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::{BTreeMap, VecDeque};

    /// Rounds of [`Pocket::around`] on a fixed graph (`edges` over sensors `0..n`), from
    /// `start` (stale pockets, as a growth leaves them).
    fn rounds(
        n: usize,
        edges: &[(usize, usize)],
        touching: &[bool],
        mut pockets: Vec<Pocket>,
        count: usize,
    ) -> Vec<Pocket> {
        let mut adjacent = vec![Vec::new(); n];
        for &(a, b) in edges {
            adjacent[a].push(b);
            adjacent[b].push(a);
        }
        for _ in 0..count {
            pockets = (0..n)
                .map(|i| Pocket::around(AgentId(i as u32), touching[i], false, adjacent[i].iter().map(|&j| pockets[j])))
                .collect();
        }
        pockets
    }

    /// The `ROOM` nearest sensors of `from` by (hops, id) within `POCKET_LIMIT` hops.
    fn nearest(edges: &[(usize, usize)], from: usize) -> Vec<AgentId> {
        let mut hops = BTreeMap::from([(from, 0usize)]);
        let mut queue = VecDeque::from([from]);
        while let Some(i) = queue.pop_front() {
            for &(a, b) in edges {
                for (x, y) in [(a, b), (b, a)] {
                    if x == i && !hops.contains_key(&y) {
                        hops.insert(y, hops[&i] + 1);
                        queue.push_back(y);
                    }
                }
            }
        }
        let mut by: Vec<(usize, usize)> =
            hops.into_iter().filter(|&(_, h)| h <= POCKET_LIMIT).map(|(i, h)| (h, i)).collect();
        by.sort_unstable();
        by.into_iter().take(ROOM).map(|(_, i)| AgentId(i as u32)).collect()
    }

    fn graph() -> impl Strategy<Value = (usize, Vec<(usize, usize)>)> {
        (2usize..28).prop_flat_map(|n| {
            (Just(n), proptest::collection::vec((0..n, 0..n), 0..50))
                .prop_map(|(n, e)| (n, e.into_iter().filter(|(a, b)| a != b).collect()))
        })
    }

    proptest! {
        /// From any stale start, `POCKET_LIMIT + 2` rounds give every sensor its `ROOM`
        /// nearest sensors; a sensor whose component holds at most `POCKET_LIMIT` sensors
        /// knows it, with its touching ones; a larger component never looks closed.
        #[test]
        fn pockets_settle_to_the_nearest_sensors(
            (n, edges) in graph(),
            touch in proptest::collection::vec(any::<bool>(), 28),
            stale in proptest::collection::vec(100u32..140, 0..ROOM),
        ) {
            let touching = &touch[..n];
            // Every sensor starts with a pocket of sensors that are no longer there.
            let gone = stale.iter().map(|&id| Pocket::around(AgentId(id), true, false, []));
            let start = Pocket::around(AgentId(99), false, false, [Pocket::around(AgentId(98), true, false, gone)]);
            let pockets = rounds(n, &edges, touching, vec![start; n], POCKET_LIMIT + 2);
            for (i, pocket) in pockets.iter().enumerate() {
                let want = nearest(&edges, i);
                let mut got = pocket.ids().to_vec();
                let mut sorted = want.clone();
                got.sort_unstable();
                sorted.sort_unstable();
                prop_assert_eq!(&got, &sorted, "sensor {}", i);
                if pocket.is_closed() {
                    // Closed: `want` is the whole component (its diameter is below the hops).
                    prop_assert!(want.len() <= POCKET_LIMIT);
                    prop_assert_eq!(pocket.touches(), want.iter().any(|j| touching[j.index()]));
                }
            }
        }
    }

    /// A sensor with a donor neighbour outside the session's lingering tells an open pocket,
    /// and so does every sensor that hears one: however small, it is never closed.
    #[test]
    fn an_open_pocket_is_never_closed_and_opens_its_neighbours() {
        let open = Pocket::around(AgentId(1), true, true, []);
        assert!(!open.is_closed(), "one sensor beside an outside donor neighbour");
        let beside = Pocket::around(AgentId(2), false, false, [open]);
        assert!(!beside.is_closed() && beside.ids() == [AgentId(2), AgentId(1)]);
        assert!(Pocket::around(AgentId(2), false, false, [Pocket::around(AgentId(1), true, false, [])]).is_closed());
    }

    /// Three sensors in a row, the middle one touching: each knows all three, closed; a row of
    /// `POCKET_LIMIT` is closed too, and one of `ROOM` is a component no sensor takes for closed.
    #[test]
    fn a_small_component_is_closed_and_a_large_one_is_not() {
        let touching: Vec<bool> = (0..ROOM).map(|i| i == 1).collect();
        let pockets =
            rounds(3, &[(0, 1), (1, 2)], &touching[..3], vec![Pocket::around(AgentId(0), false, false, []); 3], 3);
        for p in &pockets {
            assert!(p.is_closed() && p.touches());
            assert_eq!(p.ids().len(), 3);
        }
        let row: Vec<(usize, usize)> = (0..ROOM - 1).map(|i| (i, i + 1)).collect();
        let start = vec![Pocket::around(AgentId(0), false, false, []); ROOM];
        let pockets = rounds(POCKET_LIMIT, &row[..POCKET_LIMIT - 1], &touching[..POCKET_LIMIT], start.clone(), ROOM);
        assert!(pockets.iter().all(|p| p.is_closed() && p.ids().len() == POCKET_LIMIT), "{pockets:?}");
        let pockets = rounds(ROOM, &row, &touching, start, ROOM + 1);
        assert!(pockets.iter().all(|p| !p.is_closed()), "{pockets:?}");
    }
}
