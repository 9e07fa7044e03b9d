//! Growth: where the seed cuts the order of keys so that the new group has exactly the size
//! asked, and how each father shares the sensors of the last key among its sons (the paper's
//! counting number CN, here the quota each father hands down).

use crate::sggp::tally::{Key, Tally};
use crate::AgentId;

/// The key `threshold` and how many sensors of it are admitted, so that the sensors of smaller
/// keys plus that many make `k`, for the seed's `tally`. `None` if `k` is 0 or more than all.
pub fn cut_for(tally: &Tally, k: usize) -> Option<(Key, u16)> {
    let mut below = 0usize;
    for &(key, count) in &tally.cells {
        if k > 0 && below + count as usize >= k {
            return Some((key, (k - below) as u16));
        }
        below += count as usize;
    }
    None
}

/// A son of a father in the count tree, as the father knows it from the son's count.
#[derive(Debug, Clone, PartialEq)]
pub struct SonTree<'a> {
    /// The son.
    pub id: AgentId,
    /// Its distance to the receiver's target (sons nearer the target are served first).
    pub distance: f64,
    /// Its subtree's count.
    pub tally: &'a Tally,
}

/// The growth message of a father whose subtree admits `quota` sensors of key `threshold`
/// besides every sensor of a smaller key (its own share already taken): every son whose
/// subtree admits someone, with the son's quota. Sons are served nearest the target first,
/// then by id.
pub fn share_among_sons(threshold: Key, mut quota: usize, sons: &mut [SonTree<'_>]) -> Vec<(AgentId, u16)> {
    sons.sort_by(|a, b| a.distance.total_cmp(&b.distance).then(a.id.cmp(&b.id)));
    let mut out = Vec::new();
    for son in sons.iter() {
        let take = son.tally.count_at(threshold).min(quota);
        quota -= take;
        if take > 0 || son.tally.any_below(threshold) {
            out.push((son.id, take as u16));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::sggp::tally::Side;

    fn key(p: i16) -> Key {
        Key { potential: p, side: Side::Both }
    }

    fn tally(cells: &[(i16, u16)]) -> Tally {
        Tally { cells: cells.iter().map(|&(p, c)| (key(p), c)).collect(), relays: 0 }
    }

    #[test]
    fn the_cut_admits_whole_keys_then_part_of_one() {
        let t = tally(&[(-9, 1), (-7, 3), (-5, 6), (-5 + 1, 9)]);
        assert_eq!(cut_for(&t, 6), Some((key(-5), 2)));
        assert_eq!(cut_for(&t, 4), Some((key(-7), 3)));
        assert_eq!(cut_for(&t, 40), None);
        assert_eq!(cut_for(&t, 0), None);
    }

    #[test]
    fn the_last_key_goes_to_the_sons_nearest_the_target() {
        let (a, b) = (tally(&[(-4, 1), (-2, 2)]), tally(&[(-4, 1), (-2, 2)]));
        let mut sons = vec![SonTree { id: 4, distance: 10.0, tally: &a }, SonTree { id: 9, distance: 5.0, tally: &b }];
        assert_eq!(share_among_sons(key(-2), 3, &mut sons), vec![(9, 2), (4, 1)]);
        assert_eq!(share_among_sons(key(-4), 1, &mut sons), vec![(9, 1)]);
    }
}
