//! Growth: which donor sensors the seed admits so that the new group has exactly the size
//! asked (the paper's counting number CN: the seed knows every counted sensor, so it names
//! them; the running count is exact), and which sons a father passes the growth on to.

use crate::sggp::plan::SessionPlan;
use crate::sggp::tally::{Member, Tally};
use crate::AgentId;
use std::collections::BTreeSet;

/// How many donor sensors a seed that won with `tally` gives in a session of `plan`. The
/// first win of a session gives the whole share (`base − keep`), whatever the count missed:
/// late counts, or a part cut off by crashes, stay in the donor, and so does the shortfall of
/// a donor that holds less than its base (the sensors still to come to it will make it up).
/// A split's donor keeps at least one sensor it counted, so that its target stays tracked; a
/// merge's donor dissolves and may give every one (kept back, the last would leave for the
/// merge's last group and the part's receiver would stay one short); but a part before the
/// merge's last grown one leaves the donor, as counted, more than half of the next part's
/// base, so that the next part can still be won (a merge of a donor holding less than its
/// nominal size gave its first parts their whole due, and every later part ran out: 44
/// sensors, 15/26 against 22/22). After an earlier win ([`Tally::earlier_win`]) sensors may have moved already,
/// so it gives only what it counted above the keep: the donor holds at most `base` less those
/// moved, so the receiver never exceeds its share however many moved before; and never more
/// than the share less the relays it counted.
pub fn gift(plan: &SessionPlan, tally: &Tally) -> usize {
    if tally.earlier_win {
        // Never more than the session's share less the relays counted (sensors it moved
        // before): the donor may hold more than `base` while it still receives in an earlier
        // change's session, and those belong to what it keeps.
        let left = (plan.base - plan.keep).saturating_sub(tally.relays.len());
        tally.total().saturating_sub(plan.keep).min(left)
    } else {
        let stays = usize::from(plan.keep > 0 && !plan.dissolves());
        let share = (plan.base - plan.keep).min(tally.total().saturating_sub(stays));
        match plan.next {
            // A merge's part before the last grown one leaves the donor, as counted, more than
            // half of the next part's base, so that the next can still be won.
            Some(_) => share.min(tally.live().saturating_sub(plan.keep / 2 + 1)),
            None => share,
        }
    }
}

/// The `k` donor sensors of `tally` that the seed admits, sorted by id: the seed itself first
/// (the paper's seed starts the new group), then, in the order of the growth keys (ties to the
/// smaller id), each sensor together with its fathers up to one admitted already or a relay,
/// if they all fit ([`links_of`]). The count tree's fathers are neighbours, so the new group
/// hangs together on the graph as counted: within the last level the key order alone would
/// admit a dead end of the level without the neighbours that link it to the seed. A sensor
/// that nothing links (its fathers reach a held sensor, perhaps crashed, or one never
/// counted) is taken in key order only when no other can be, and a held sensor itself only
/// after every other. `None` if `k` is 0 or more than all.
pub fn admitted(tally: &Tally, seed: AgentId, k: usize) -> Option<Vec<AgentId>> {
    if k == 0 || k > tally.total() {
        return None;
    }
    let held = |m: &&Member| tally.held.binary_search(&m.id).is_ok();
    let mut order: Vec<&Member> = tally.members.iter().collect();
    order.sort_unstable_by_key(|m| (m.id != seed, m.key, m.id));
    let mut chosen: BTreeSet<AgentId> = BTreeSet::new();
    if order[0].id == seed {
        chosen.insert(seed);
    }
    while chosen.len() < k {
        let next = order
            .iter()
            .filter(|m| !chosen.contains(&m.id) && !held(m))
            .find_map(|m| links_of(tally, m, &chosen).filter(|links| chosen.len() + links.len() <= k));
        let Some(links) = next else { break };
        chosen.extend(links);
    }
    // Held sensors (perhaps crashed) last: one admitted and gone leaves the receiver short,
    // while the donor keeps its count (28 sensors: two crashed before the first split were
    // admitted, and the receiver's shortfall cut its later gifts short).
    let (live, gone): (Vec<&Member>, Vec<&Member>) = order.iter().partition(|m| !held(m));
    for m in live.into_iter().chain(gone) {
        if chosen.len() == k {
            break;
        }
        chosen.insert(m.id);
    }
    Some(chosen.into_iter().collect())
}

/// `member` and its fathers in `tally` up to one of `chosen` or a relay: the sensors that
/// link it to the new group. `None` if they do not lead there: a father held (known only
/// through a sender that vanished, so perhaps gone) or not counted, or the fathers loop.
fn links_of(tally: &Tally, member: &Member, chosen: &BTreeSet<AgentId>) -> Option<Vec<AgentId>> {
    let held = |id: &AgentId| tally.held.binary_search(id).is_ok();
    let mut links = vec![member.id];
    let mut at = member;
    loop {
        let father = at.father?;
        if held(&father) {
            return None;
        }
        if chosen.contains(&father) || tally.relays.binary_search(&father).is_ok() {
            return Some(links);
        }
        if links.contains(&father) {
            return None;
        }
        at = tally.members.binary_search_by_key(&father, |m| m.id).ok().map(|i| &tally.members[i])?;
        links.push(father);
    }
}

/// The sons a father names in its growth message: those whose subtree holds one of the
/// `admitted` (sorted).
pub fn sons_to_grow<'a>(admitted: &[AgentId], sons: impl Iterator<Item = (AgentId, &'a Tally)>) -> Vec<AgentId> {
    sons.filter(|(_, tally)| tally.admits_any(admitted)).map(|(id, _)| id).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sggp::tally::{Key, Side};

    fn key(p: i16) -> Key {
        Key::new(p, Side::Both, 0)
    }

    fn ids(ids: &[u32]) -> Vec<AgentId> {
        ids.iter().copied().map(AgentId).collect()
    }

    fn tally(members: &[(u32, i16)]) -> Tally {
        let mut members: Vec<Member> =
            members.iter().map(|&(id, p)| Member { id: AgentId(id), key: key(p), seq: 1, father: None }).collect();
        members.sort_by_key(|m| m.id);
        Tally {
            members,
            relays: Vec::new(),
            passers: Vec::new(),
            held: Vec::new(),
            earlier_win: false,
            came_by: Vec::new(),
        }
    }

    #[test]
    fn the_smallest_keys_are_admitted_then_the_smallest_ids_of_the_last_key() {
        let t = tally(&[(1, -9), (6, -7), (3, -7), (4, -5), (5, -5), (2, -5)]);
        let seed = AgentId(1);
        assert_eq!(admitted(&t, seed, 5), Some(ids(&[1, 2, 3, 4, 6])));
        assert_eq!(admitted(&t, seed, 3), Some(ids(&[1, 3, 6])));
        assert_eq!(admitted(&t, seed, 2), Some(ids(&[1, 3])));
        assert_eq!(admitted(&t, seed, 7), None);
        assert_eq!(admitted(&t, seed, 0), None);
        // The seed starts the new group whatever its key.
        assert_eq!(admitted(&t, AgentId(5), 2), Some(ids(&[1, 5])));
    }

    /// The path 1 – 2 – 3 – 4 from seed 1, and 5 hanging on 3: 4 and 5 are of smaller keys
    /// than 2 and 3 (dead ends of the last level), yet each comes only with the fathers that
    /// link it to the seed.
    #[test]
    fn a_sensor_is_admitted_only_with_its_fathers_up_to_the_seed_or_a_relay() {
        let mut t = tally(&[(1, -9), (2, -5), (3, -5), (4, -6), (5, -7)]);
        for (son, father) in [(2, 1), (3, 2), (4, 3), (5, 3)] {
            t.members[son - 1].father = Some(AgentId(father as u32));
        }
        let seed = AgentId(1);
        assert_eq!(admitted(&t, seed, 2), Some(ids(&[1, 2])), "5 and 4 need 3 and 2");
        assert_eq!(admitted(&t, seed, 3), Some(ids(&[1, 2, 3])));
        assert_eq!(admitted(&t, seed, 4), Some(ids(&[1, 2, 3, 5])), "5 before 4, with its fathers");
        // Sensor 2 is a relay of an earlier attempt (in the receiver already): 5 and 3 hang on it.
        let mut later = t.clone();
        later.members.remove(1);
        later.relays = ids(&[2]);
        assert_eq!(admitted(&later, seed, 3), Some(ids(&[1, 3, 5])));
        // With 3's father unknown (never counted), nothing leads 3, 4 or 5 there: key order
        // fills in.
        let mut cut = t.clone();
        cut.members[2].father = Some(AgentId(99));
        assert_eq!(admitted(&cut, seed, 2), Some(ids(&[1, 2])));
        assert_eq!(admitted(&cut, seed, 3), Some(ids(&[1, 2, 5])), "filled in key order");
        // 3 held (perhaps crashed): it is no one's link, and comes after every live sensor.
        let mut held = t.clone();
        held.held = ids(&[3]);
        assert_eq!(admitted(&held, seed, 3), Some(ids(&[1, 2, 5])), "5 in key order, not through 3");
        assert_eq!(admitted(&held, seed, 4), Some(ids(&[1, 2, 4, 5])), "the live ones before the held one");
        assert_eq!(admitted(&held, seed, 5), Some(ids(&[1, 2, 3, 4, 5])));
    }

    #[test]
    fn a_first_win_gives_the_whole_share_and_a_later_one_only_what_it_counted_above_the_keep() {
        let plan = SessionPlan { base: 120, keep: 60, next: None, remainder: None };
        let counted = |k: usize, earlier_win: bool| {
            let mut t = tally(&(0..k as u32).map(|id| (id, 0)).collect::<Vec<_>>());
            t.earlier_win = earlier_win;
            t
        };
        // 93 counted (the rest late, or cut off by crashes): the whole share still.
        assert_eq!(gift(&plan, &counted(93, false)), 60);
        assert_eq!(gift(&plan, &counted(120, false)), 60);
        // A donor of 3 that keeps 1 and counted only 2: one goes, never the whole count.
        let small = SessionPlan { base: 3, keep: 1, next: None, remainder: None };
        assert_eq!(gift(&small, &counted(2, false)), 1);
        // A merge's part of 3 that keeps 1 for the next part: its donor dissolves, so both of
        // the 2 counted go (the next part's receiver is the one left short).
        let part = SessionPlan { remainder: Some(crate::TargetId(2)), ..small };
        assert_eq!(gift(&part, &counted(2, false)), 2);
        // After an earlier win: what it counted above the keep, so that the receiver never
        // exceeds its share (30 moved before, 80 left and counted: 20 more, 50 in all).
        assert_eq!(gift(&plan, &counted(80, true)), 20);
        assert_eq!(gift(&plan, &counted(55, true)), 0);
        // A donor that grew past its base while the session ran (it received in an earlier
        // change's session) gives no more than the share less the relays it counted.
        let mut grown = counted(110, true);
        grown.relays = (200..240).map(AgentId).collect();
        assert_eq!(gift(&plan, &grown), 20);
    }

    /// A merge's part before the last grown one leaves the donor, as counted, a majority of
    /// the next part's base: 44 sensors, a donor of nominal 7 holding 4 (parts 1, 1, 2, 2 and
    /// 1 for the remainder). Given its whole due at every part, the second part's base of 6
    /// would find 3 left, and no majority.
    #[test]
    fn a_merge_part_leaves_the_next_one_a_majority() {
        let next = |receiver: u32| {
            Some(crate::sggp::SessionId {
                epoch: 48,
                step: 0,
                part: 1,
                donor: crate::TargetId(2),
                receiver: crate::TargetId(receiver),
                before: crate::sggp::TargetSet(0b11_1111),
            })
        };
        let counted = |k: u32| tally(&(0..k).map(|id| (id, 0)).collect::<Vec<_>>());
        let first = SessionPlan { base: 7, keep: 6, next: next(1), remainder: None };
        assert_eq!(gift(&first, &counted(4)), 0, "6 / 2 + 1 = 4 must stay");
        assert_eq!(gift(&first, &counted(7)), 1, "the whole donor: the whole due");
        let second = SessionPlan { base: 6, keep: 5, next: next(3), remainder: None };
        assert_eq!(gift(&second, &counted(4)), 1);
        // The last grown part leaves only the remainder, which is no election: all may go.
        let last = SessionPlan { base: 3, keep: 1, next: None, remainder: Some(crate::TargetId(5)) };
        assert_eq!(gift(&last, &counted(2)), 2);
        // Held sensors (perhaps gone) size the gift but are no part of the majority left.
        let mut held = counted(7);
        held.held = vec![AgentId(5), AgentId(6)];
        assert_eq!(gift(&first, &held), 1);
        held.held = vec![AgentId(3), AgentId(4), AgentId(5), AgentId(6)];
        assert_eq!(gift(&first, &held), 0);
    }

    #[test]
    fn only_sons_with_someone_to_admit_are_named() {
        let (a, b) = (tally(&[(4, -4), (8, -2)]), tally(&[(9, -2)]));
        let sons = [(AgentId(4), &a), (AgentId(9), &b)];
        assert_eq!(sons_to_grow(&ids(&[8]), sons.iter().copied()), ids(&[4]));
        assert_eq!(sons_to_grow(&ids(&[8, 9]), sons.iter().copied()), ids(&[4, 9]));
        assert_eq!(sons_to_grow(&ids(&[3]), sons.iter().copied()), Vec::<AgentId>::new());
    }
}
