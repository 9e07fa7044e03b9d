//! Growth: which donor sensors the seed admits so that the new group has exactly the size
//! asked (the paper's counting number CN: the seed knows every counted sensor, so it names
//! them; the running count is exact), and which sons a father passes the growth on to.

use crate::sggp::tally::Tally;
use crate::AgentId;

/// The `k` donor sensors of `tally` of the smallest growth keys, ties to the smaller id (any
/// choice within one key keeps both groups connected), sorted by id. `None` if `k` is 0 or
/// more than all.
pub fn admitted(tally: &Tally, k: usize) -> Option<Vec<AgentId>> {
    if k == 0 || k > tally.total() {
        return None;
    }
    let mut order: Vec<_> = tally.members.iter().map(|m| (m.key, m.id)).collect();
    order.sort_unstable();
    let mut chosen: Vec<AgentId> = order[..k].iter().map(|&(_, id)| id).collect();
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

    fn tally(members: &[(AgentId, i16)]) -> Tally {
        let mut members: Vec<Member> = members.iter().map(|&(id, p)| Member { id, key: key(p), measured: 1 }).collect();
        members.sort_by_key(|m| m.id);
        Tally { members, relays: Vec::new(), held: Vec::new() }
    }

    #[test]
    fn the_smallest_keys_are_admitted_then_the_smallest_ids_of_the_last_key() {
        let t = tally(&[(1, -9), (6, -7), (3, -7), (4, -5), (5, -5), (2, -5)]);
        assert_eq!(admitted(&t, 5), Some(vec![1, 2, 3, 4, 6]));
        assert_eq!(admitted(&t, 3), Some(vec![1, 3, 6]));
        assert_eq!(admitted(&t, 2), Some(vec![1, 3]));
        assert_eq!(admitted(&t, 7), None);
        assert_eq!(admitted(&t, 0), None);
    }

    #[test]
    fn only_sons_with_someone_to_admit_are_named() {
        let (a, b) = (tally(&[(4, -4), (8, -2)]), tally(&[(9, -2)]));
        let sons = [(4, &a), (9, &b)];
        assert_eq!(sons_to_grow(&[8], sons.iter().copied()), vec![4]);
        assert_eq!(sons_to_grow(&[8, 9], sons.iter().copied()), vec![4, 9]);
        assert_eq!(sons_to_grow(&[3], sons.iter().copied()), Vec::<AgentId>::new());
    }
}
