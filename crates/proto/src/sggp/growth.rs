//! Growth: where the seed cuts the order of keys so that the new group has exactly the size
//! asked, and which sensors of the last key it admits (the paper's counting number CN: the seed
//! knows every counted sensor, so it names them; the running count is exact).

use crate::sggp::tally::{Key, Tally};
use crate::AgentId;

/// The key `cut` and the sensors of that key that are admitted (the smallest ids; any choice
/// within one key keeps both groups connected), so that the sensors of smaller keys plus those
/// make `k`, for the seed's `tally`. `None` if `k` is 0 or more than all.
pub fn cut_for(tally: &Tally, k: usize) -> Option<(Key, Vec<AgentId>)> {
    let mut below = 0usize;
    for (key, count) in tally.cells() {
        if k > 0 && below + count >= k {
            let mut at: Vec<AgentId> = tally.members.iter().filter(|m| m.1 == key).map(|m| m.0).collect();
            at.truncate(k - below);
            return Some((key, at));
        }
        below += count;
    }
    None
}

/// The sons a father names in its growth message: those whose subtree holds a sensor of a key
/// below `cut` or one of `admitted` (sorted) of key `cut`.
pub fn sons_to_grow<'a>(
    cut: Key,
    admitted: &[AgentId],
    sons: impl Iterator<Item = (AgentId, &'a Tally)>,
) -> Vec<AgentId> {
    sons.filter(|(_, tally)| tally.admits_any(cut, admitted)).map(|(id, _)| id).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sggp::tally::Side;

    fn key(p: i16) -> Key {
        Key { potential: p, side: Side::Both }
    }

    fn tally(members: &[(AgentId, i16)]) -> Tally {
        let mut members: Vec<(AgentId, Key)> = members.iter().map(|&(id, p)| (id, key(p))).collect();
        members.sort();
        Tally { members, relays: Vec::new() }
    }

    #[test]
    fn the_cut_admits_whole_keys_then_the_first_of_one() {
        let t = tally(&[(1, -9), (2, -7), (3, -7), (4, -5), (5, -5), (6, -5)]);
        assert_eq!(cut_for(&t, 5), Some((key(-5), vec![4, 5])));
        assert_eq!(cut_for(&t, 3), Some((key(-7), vec![2, 3])));
        assert_eq!(cut_for(&t, 40), None);
        assert_eq!(cut_for(&t, 0), None);
    }

    #[test]
    fn only_sons_with_someone_to_admit_are_named() {
        let (a, b) = (tally(&[(4, -4), (8, -2)]), tally(&[(9, -2)]));
        let sons = [(4, &a), (9, &b)];
        assert_eq!(sons_to_grow(key(-2), &[8], sons.iter().copied()), vec![4]);
        assert_eq!(sons_to_grow(key(-2), &[8, 9], sons.iter().copied()), vec![4, 9]);
    }
}
