//! Growth: which donor sensors the seed admits so that the new group has exactly the size
//! asked (the paper's counting number CN: the seed knows every counted sensor, so it names
//! them; the running count is exact), and which sons a father passes the growth on to.

use crate::sggp::plan::SessionPlan;
use crate::sggp::tally::Tally;
use crate::AgentId;

/// How many donor sensors a seed that won with `tally` gives in a session of `plan`. The
/// first win of a session gives the whole share (`base − keep`; all but the seed's count if it
/// counted fewer), whatever the count missed: late counts, or a part cut off by crashes, stay
/// in the donor. After an earlier win ([`Tally::earlier_win`]) sensors may have moved already,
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
        // A donor that keeps someone keeps at least one it counted.
        (plan.base - plan.keep).min(tally.total().saturating_sub(usize::from(plan.keep > 0)))
    }
}

/// The `k` donor sensors of `tally` that the seed admits, sorted by id: the seed itself first
/// (the paper's seed starts the new group), then those of the smallest growth keys, ties to
/// the smaller id (any choice within one key keeps both groups connected). `None` if `k` is 0
/// or more than all.
pub fn admitted(tally: &Tally, seed: AgentId, k: usize) -> Option<Vec<AgentId>> {
    if k == 0 || k > tally.total() {
        return None;
    }
    let mut order: Vec<_> = tally.members.iter().map(|m| (m.id != seed, m.key, m.id)).collect();
    order.sort_unstable();
    let mut chosen: Vec<AgentId> = order[..k].iter().map(|&(_, _, id)| id).collect();
    chosen.sort_unstable();
    Some(chosen)
}

/// The sons a father names in its growth message: those whose subtree holds one of the
/// `admitted` (sorted).
pub fn sons_to_grow<'a>(admitted: &[AgentId], sons: impl Iterator<Item = (AgentId, &'a Tally)>) -> Vec<AgentId> {
    sons.filter(|(_, tally)| tally.admits_any(admitted)).map(|(id, _)| id).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sggp::tally::{Key, Member, Side};

    fn key(p: i16) -> Key {
        Key::new(p, Side::Both, 0)
    }

    fn ids(ids: &[u32]) -> Vec<AgentId> {
        ids.iter().copied().map(AgentId).collect()
    }

    fn tally(members: &[(u32, i16)]) -> Tally {
        let mut members: Vec<Member> =
            members.iter().map(|&(id, p)| Member { id: AgentId(id), key: key(p), seq: 1 }).collect();
        members.sort_by_key(|m| m.id);
        Tally { members, relays: Vec::new(), held: Vec::new(), earlier_win: false }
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

    #[test]
    fn only_sons_with_someone_to_admit_are_named() {
        let (a, b) = (tally(&[(4, -4), (8, -2)]), tally(&[(9, -2)]));
        let sons = [(AgentId(4), &a), (AgentId(9), &b)];
        assert_eq!(sons_to_grow(&ids(&[8]), sons.iter().copied()), ids(&[4]));
        assert_eq!(sons_to_grow(&ids(&[8, 9]), sons.iter().copied()), ids(&[4, 9]));
        assert_eq!(sons_to_grow(&ids(&[3]), sons.iter().copied()), Vec::<AgentId>::new());
    }
}
