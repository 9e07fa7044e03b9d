//! The count a subtree of the count tree reports to its father, by growth key.
//!
//! Every donor sensor has two hop distances: its generation `d_s` (hops from the seed) and its
//! anchor hops `d_f` (from the anchor, the border sensor farthest from the new target). The
//! new group is the `k` donor sensors of
//! the smallest potential `d_s − d_f`. Along a shortest path to the seed the potential never
//! grows, and along one to the anchor it never shrinks, so whole levels of it keep both the
//! new group (it holds the seed) and what the donor keeps (it holds the anchor) connected,
//! whatever the shape of the network (a plain hop count from the seed would cut off pockets of
//! the donor at the network's border). Within the last, partly admitted level the order goes by
//! [`Side`]: first the dead ends of the level (no neighbour of another level: they hang on
//! same-level neighbours only), then the sensors that have a neighbour of a lower level but
//! none of a higher one (only the new group can hold them), last those with a higher neighbour
//! but no lower one; within a side, those farthest from the seed first (see
//! [`Key::remoteness`]).

use crate::{AgentId, TargetId};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// Which levels a sensor's neighbours reach, in admission order within a level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Side {
    /// Neither: a dead end of its level, admitted first (kept while its same-level
    /// neighbours go, it would be left alone among admitted ones).
    Neither = 0,
    /// A neighbour of a lower level, none of a higher one.
    Lower = 1,
    /// Neighbours of both.
    Both = 2,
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

/// The growth order of a donor sensor: smaller first. On the wire: five bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(into = "(i16, u8, u16)", try_from = "(i16, u8, u16)")]
pub struct Key {
    /// Its level, `d_s − d_f`.
    pub potential: i16,
    /// Its side within the level.
    pub side: Side,
    /// `u16::MAX − d_s`: within a level and side, the sensors farthest from the seed go first.
    /// Such a sensor is most often a dead end of the level (all its paths to either side run
    /// back through the level), and kept while a neighbour of the same level goes, it would
    /// be left alone among admitted ones.
    pub remoteness: u16,
}

impl Key {
    /// The key of a sensor at level `potential` and `side`, its generation `generation`.
    pub fn new(potential: i16, side: Side, generation: u16) -> Self {
        Key { potential, side, remoteness: u16::MAX - generation }
    }
}

impl Key {
    /// The key of a sensor of generation `generation`, `anchor_hops` from the anchor, whose
    /// neighbours lie at `neighbours` (their generations and anchor hops): its level, its side
    /// among their levels, its generation.
    pub fn measure(generation: u16, anchor_hops: u16, neighbours: impl Iterator<Item = (u16, u16)> + Clone) -> Self {
        let level = potential(generation, anchor_hops);
        let levels = || neighbours.clone().map(|(s, a)| potential(s, a));
        Key::new(level, Side::of(levels().any(|l| l < level), levels().any(|l| l > level)), generation)
    }
}

impl From<Key> for (i16, u8, u16) {
    fn from(key: Key) -> Self {
        (key.potential, key.side as u8, key.remoteness)
    }
}

impl TryFrom<(i16, u8, u16)> for Key {
    type Error = String;

    fn try_from((potential, side, remoteness): (i16, u8, u16)) -> Result<Self, String> {
        let side = match side {
            0 => Side::Neither,
            1 => Side::Lower,
            2 => Side::Both,
            3 => Side::Higher,
            other => return Err(format!("no side {other}")),
        };
        Ok(Key { potential, side, remoteness })
    }
}

/// The level of a sensor of generation `generation`, `anchor_hops` from the anchor.
pub fn potential(generation: u16, anchor_hops: u16) -> i16 {
    (generation as i32 - anchor_hops as i32).clamp(i16::MIN as i32, i16::MAX as i32) as i16
}

/// One donor sensor of a count: its growth key and its father, as it measured them for its
/// count of sequence number `seq`. A sensor counted along two paths (the tree changed under
/// late messages or crashes) may reach a father with two keys; the newer measurement wins in
/// every union, so a key measured before the hops changed never outlives the sensor's newer
/// count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Member {
    /// The sensor.
    pub id: AgentId,
    /// Its growth key.
    pub key: Key,
    /// The sequence number of its own count that measured the key ([`crate::sggp::Digest::seq`]).
    pub seq: u16,
    /// Its father in the count tree, a neighbour one generation nearer the seed (`None`: the
    /// seed). The seed admits a sensor only after its father ([`crate::sggp::growth::admitted`]),
    /// so the new group hangs together.
    pub father: Option<AgentId>,
}

/// The donor sensors of a subtree, each with its key, and its relays: sets of ids, so that a
/// sensor counted through two fathers (the tree changed under late messages) counts once.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Tally {
    /// Every donor sensor, by id.
    pub members: Vec<Member>,
    /// Relays, by id: sensors that joined the receiver in an earlier attempt of the session
    /// and pass counts on. They are not given again.
    pub relays: Vec<AgentId>,
    /// Passers, by id: sensors of the donor that came into it after the session's change, so
    /// have no part in it, and pass its waves and counts on (the donor's sensors of the change
    /// may be linked only through them). Neither counted nor given.
    pub passers: Vec<AgentId>,
    /// The ids of `members` and `relays` known only from counts of senders that vanished
    /// (crashed, or out of radio range), by id. They still count for the sizes (the rest of
    /// such a subtree is most likely still there, counting again through other fathers,
    /// perhaps too late for the seed), but not for the majority a seed needs: a part cut
    /// off by a partition must not win with the sensors on the other side.
    pub held: Vec<AgentId>,
    /// Whether a sensor of the subtree knew, when it counted, that an earlier attempt of the
    /// session was won (then sensors may have moved already, and the seed gives only what it
    /// counted above the donor's keep).
    pub earlier_win: bool,
    /// The sessions by which sensors of the subtree came into the donor, sorted: the seed
    /// learns from them that what an earlier change owed the donor has come
    /// ([`crate::sggp::owed::awaited`]). On the wire one byte while empty.
    #[serde(with = "empty_as_none")]
    pub came_by: Vec<Arrival>,
}

/// How a sensor came into its group: the change (tick, step) and the group it came from.
pub type Arrival = ((u64, u16), TargetId);

/// A list that is most often empty, on the wire as an option: one byte while empty (the codec
/// writes a list's length in eight).
mod empty_as_none {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer, T: Serialize>(list: &[T], serializer: S) -> Result<S::Ok, S::Error> {
        (!list.is_empty()).then_some(list).serialize(serializer)
    }

    /// The list; a present but empty one is malformed (it is written as none), so every list
    /// has exactly one encoding (found by the decoder's fuzzer).
    pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>>(deserializer: D) -> Result<Vec<T>, D::Error> {
        match Option::<Vec<T>>::deserialize(deserializer)? {
            Some(list) if list.is_empty() => Err(serde::de::Error::custom("an empty list is written as none")),
            list => Ok(list.unwrap_or_default()),
        }
    }
}

/// What a sensor's own entry in its tally is.
#[derive(Debug, Clone, Copy)]
enum Own {
    Member(Member),
    Relay,
    Passer,
}

impl Tally {
    /// The tally of sensor `me` with its own entry `own` (`None`: a relay) over the counts it
    /// holds: `(count, whether its sender is still present)`.
    pub fn of<'a>(me: AgentId, own: Option<Member>, counts: impl Iterator<Item = (&'a Tally, bool)>) -> Self {
        match own {
            Some(own) => Self::with(me, Own::Member(own), counts),
            None => Self::with(me, Own::Relay, counts),
        }
    }

    /// The tally of passer `me` ([`Tally::passers`]) over the counts it holds.
    pub fn passing<'a>(me: AgentId, counts: impl Iterator<Item = (&'a Tally, bool)>) -> Self {
        Self::with(me, Own::Passer, counts)
    }

    /// The same tally, its own sensor having come into the donor by `came_in` (if it came in
    /// by a session: [`Tally::came_by`]).
    pub fn came_in(mut self, came_in: Option<Arrival>) -> Self {
        if let Some(key) = came_in {
            if let Err(at) = self.came_by.binary_search(&key) {
                self.came_by.insert(at, key);
            }
        }
        self
    }

    fn with<'a>(me: AgentId, own: Own, counts: impl Iterator<Item = (&'a Tally, bool)>) -> Self {
        let mut members: BTreeMap<AgentId, Member> = BTreeMap::new();
        let mut relays: BTreeSet<AgentId> = BTreeSet::new();
        let mut passers: BTreeSet<AgentId> = BTreeSet::new();
        // An id is held if every count that names it is held (its sender vanished).
        let mut vouched: BTreeSet<AgentId> = BTreeSet::from([me]);
        match own {
            Own::Member(own) => {
                members.insert(me, Member { id: me, ..own });
            }
            Own::Relay => {
                relays.insert(me);
            }
            Own::Passer => {
                passers.insert(me);
            }
        }
        // The newest measurement of each sensor; among equal ones, that of a present sender. A
        // sensor's own entry is the one it measured itself.
        let mut counts: Vec<(&Tally, bool)> = counts.collect();
        counts.sort_by_key(|&(_, present)| !present);
        let earlier_win = counts.iter().any(|(count, _)| count.earlier_win);
        let came_by: BTreeSet<Arrival> = counts.iter().flat_map(|(count, _)| count.came_by.iter().copied()).collect();
        for (count, present) in counts {
            for member in &count.members {
                let held = members.entry(member.id).or_insert(*member);
                if member.seq > held.seq && member.id != me {
                    *held = *member;
                }
            }
            relays.extend(count.relays.iter().copied());
            passers.extend(count.passers.iter().copied());
            if present {
                let ids = count.members.iter().map(|m| m.id).chain(count.relays.iter().copied());
                vouched.extend(ids.filter(|id| count.held.binary_search(id).is_err()));
            }
        }
        relays.retain(|id| !members.contains_key(id));
        passers.retain(|id| !members.contains_key(id) && !relays.contains(id));
        let held = members.keys().chain(relays.iter()).copied().filter(|id| !vouched.contains(id)).collect();
        let mut held: Vec<AgentId> = held;
        held.sort_unstable();
        Tally {
            members: members.into_values().collect(),
            relays: relays.into_iter().collect(),
            passers: passers.into_iter().collect(),
            held,
            earlier_win,
            came_by: came_by.into_iter().collect(),
        }
    }

    /// Donor sensors not held: those a seed may count on being there.
    pub fn live(&self) -> usize {
        self.members.iter().filter(|m| self.held.binary_search(&m.id).is_err()).count()
    }

    /// Donor sensors in all (held ones too): what the sizes count.
    pub fn total(&self) -> usize {
        self.members.len()
    }

    /// Whether `id` is in it (a donor sensor, a relay or a passer).
    pub fn contains(&self, id: AgentId) -> bool {
        self.members.binary_search_by_key(&id, |m| m.id).is_ok()
            || self.relays.binary_search(&id).is_ok()
            || self.passers.binary_search(&id).is_ok()
    }

    /// Whether one of its donor sensors is among `admitted` (sorted).
    pub fn admits_any(&self, admitted: &[AgentId]) -> bool {
        self.members.iter().any(|m| admitted.binary_search(&m.id).is_ok())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tallies_are_sets_so_a_sensor_counted_twice_counts_once() {
        let key = |p: i16, side: Side| Key::new(p, side, 3);
        let a = Tally::of(AgentId(4), own(key(-3, Side::Both), 1), std::iter::empty());
        let b = Tally::of(AgentId(5), own(key(-3, Side::Both), 1), std::iter::empty());
        let relay = Tally::of(AgentId(6), None, std::iter::empty());
        let passer = Tally::passing(AgentId(9), [(&b, true)].into_iter());
        let counts = [(&a, true), (&b, true), (&relay, true), (&a, true), (&passer, true)];
        let father = Tally::of(AgentId(1), own(key(-5, Side::Higher), 1), counts.into_iter());
        assert_eq!(father.total(), 3, "a passer is not counted");
        assert_eq!((father.relays.clone(), father.passers.clone()), (vec![AgentId(6)], vec![AgentId(9)]));
        assert!(father.contains(AgentId(9)) && father.contains(AgentId(6)));
        assert_eq!(father.live(), 3);
        assert!(father.held.is_empty());
        assert_eq!(father.members.iter().map(|m| m.id).collect::<Vec<_>>(), vec![AgentId(1), AgentId(4), AgentId(5)]);
        assert!(father.admits_any(&[AgentId(2), AgentId(5)]));
        assert!(!father.admits_any(&[AgentId(2), AgentId(6)]));
        assert!(key(-3, Side::Lower) < key(-3, Side::Higher) && key(-4, Side::Higher) < key(-3, Side::Lower));
        assert!(Key::new(-3, Side::Lower, 9) < Key::new(-3, Side::Lower, 8), "farther from the seed first");
        assert!(Key::new(-3, Side::Lower, 2) < Key::new(-3, Side::Both, 9));
        assert_eq!(potential(2, 7), -5);
        assert_eq!(Side::of(true, false), Side::Lower);
    }

    /// A sensor's own entry at `key`, measured for its count `seq` (its father does not
    /// matter here).
    fn own(key: Key, seq: u16) -> Option<Member> {
        Some(Member { id: AgentId(0), key, seq, father: None })
    }

    /// The count of sensor `id` at `key` over `counts` (each with whether its sender is present).
    fn count(id: u32, (key, seq): (Key, u16), counts: &[(&Tally, bool)]) -> Tally {
        Tally::of(AgentId(id), own(key, seq), counts.iter().copied())
    }

    #[test]
    fn a_vanished_senders_count_still_sizes_but_does_not_make_the_majority() {
        let key = (Key::new(0, Side::Both, 3), 1);
        let eight = count(8, key, &[]);
        let son = count(4, key, &[(&eight, true)]);
        let other = count(5, key, &[(&eight, true)]);
        // Son 4 vanished: 4 and 8 are held, 8 is vouched for again by son 5.
        let father = Tally::of(AgentId(1), own(key.0, key.1), [(&son, false)].into_iter());
        assert_eq!((father.total(), father.live(), father.held.clone()), (3, 1, vec![AgentId(4), AgentId(8)]));
        let both = Tally::of(AgentId(1), own(key.0, key.1), [(&son, false), (&other, true)].into_iter());
        assert_eq!((both.total(), both.live(), both.held.clone()), (4, 3, vec![AgentId(4)]));
        // Held stays held one level up, even through a present sender.
        let grandfather = Tally::of(AgentId(0), own(key.0, key.1), [(&father, true)].into_iter());
        assert_eq!((grandfather.total(), grandfather.live(), grandfather.held), (4, 2, vec![AgentId(4), AgentId(8)]));
    }

    #[test]
    fn the_changes_a_subtree_came_into_the_donor_by_go_up_the_tree() {
        let key = (Key::new(0, Side::Both, 3), 1);
        let (early, late) = (((7, 0), TargetId(3)), ((10, 1), TargetId(2)));
        let newcomer = count(4, key, &[]).came_in(Some(late));
        let other = count(5, key, &[]).came_in(Some(early));
        let father = count(1, key, &[(&newcomer, false), (&other, true)]).came_in(Some(late));
        assert_eq!(father.came_by, vec![early, late], "sorted, once each, held counts too");
        assert!(count(1, key, &[]).came_in(None).came_by.is_empty());
    }

    #[test]
    fn one_sensor_that_knew_of_an_earlier_win_marks_the_whole_count() {
        let key = (Key::new(0, Side::Both, 3), 1);
        let mut knew = Tally::of(AgentId(4), own(key.0, key.1), std::iter::empty());
        knew.earlier_win = true;
        let unaware = Tally::of(AgentId(5), own(key.0, key.1), std::iter::empty());
        let father = Tally::of(AgentId(1), own(key.0, key.1), [(&unaware, true), (&knew, false)].into_iter());
        assert!(father.earlier_win, "a held count marks it too");
        assert!(!Tally::of(AgentId(1), own(key.0, key.1), [(&unaware, true)].into_iter()).earlier_win);
    }

    #[test]
    fn the_newest_measurement_of_a_sensor_wins_whatever_path_brought_it() {
        let (old, new) = ((Key::new(9, Side::Lower, 19), 3), (Key::new(-5, Side::Both, 5), 4));
        // Sensor 7 counted through 8 with an old key, then through 6 with its new one.
        let via_8 = count(8, old, &[(&count(7, old, &[]), true)]);
        let via_6 = count(6, old, &[(&count(7, new, &[]), true)]);
        for counts in [[(&via_8, true), (&via_6, true)], [(&via_6, true), (&via_8, false)]] {
            let seed = Tally::of(AgentId(5), own(old.0, old.1), counts.into_iter());
            let seven = seed.members.iter().find(|m| m.id == AgentId(7)).copied();
            assert_eq!(seven.map(|m| (m.key, m.seq)), Some(new));
        }
    }
}
