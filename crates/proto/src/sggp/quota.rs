//! How many sensors each group should have: the shares of `n` among the targets, and from them
//! what a split or a merge moves. Pure functions of `n` and the sets of targets, so every
//! sensor (and the runtime's checker) computes the same numbers without asking anyone.

use crate::TargetId;

/// The size each target's group should have when `targets` (sorted, distinct) are tracked by
/// `n` sensors: `⌊n/M⌋` each, one more for the first `n mod M` targets.
pub fn shares(n: usize, targets: &[TargetId]) -> Vec<(TargetId, usize)> {
    let m = targets.len();
    if m == 0 {
        return Vec::new();
    }
    targets.iter().enumerate().map(|(i, &t)| (t, n / m + usize::from(i < n % m))).collect()
}

/// The share of `target` among `targets` (0 if absent).
pub fn share_of(n: usize, targets: &[TargetId], target: TargetId) -> usize {
    shares(n, targets).into_iter().find(|&(t, _)| t == target).map_or(0, |(_, s)| s)
}

/// A split of group `donor` towards a new target: the donor's size before and the size it
/// keeps. `None` if it gives nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SplitShare {
    /// The donor's nominal size before the split (a session with nothing to give ends on a
    /// majority of it).
    pub before: usize,
    /// The donor's nominal size after the split.
    pub keep: usize,
}

/// What group `donor` gives when target `new` joins the targets `before` (sorted).
pub fn split_share(n: usize, before: &[TargetId], new: TargetId, donor: TargetId) -> Option<SplitShare> {
    let had = share_of(n, before, donor);
    let mut after = before.to_vec();
    after.push(new);
    after.sort_unstable();
    after.dedup();
    let keep = share_of(n, &after, donor);
    (had > keep && before.contains(&donor)).then_some(SplitShare { before: had, keep })
}

/// How the group of a vanished target divides: one part per remaining target whose share
/// grows, in increasing target id, each the size that brings that group to its new share (the
/// last one takes whatever is left). With more targets than sensors no share may grow: then
/// the last remaining target takes it all. Empty when no target remains.
pub fn merge_parts(n: usize, before: &[TargetId], vanished: TargetId) -> Vec<(TargetId, usize)> {
    let after: Vec<TargetId> = before.iter().copied().filter(|&t| t != vanished).collect();
    let mut parts: Vec<(TargetId, usize)> = shares(n, &after)
        .into_iter()
        .map(|(t, s)| (t, s.saturating_sub(share_of(n, before, t))))
        .filter(|&(_, grows)| grows > 0)
        .collect();
    if parts.is_empty() {
        parts.extend(after.last().map(|&t| (t, 0)));
    }
    parts
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Targets `0..m`.
    fn targets(m: usize) -> Vec<TargetId> {
        (0..m as u32).map(TargetId).collect()
    }

    #[test]
    fn a_merge_with_more_targets_than_sensors_names_only_groups_that_grow() {
        let t = |ids: &[u32]| ids.iter().copied().map(TargetId).collect::<Vec<_>>();
        // 5 sensors, 4 targets (2, 1, 1, 1): target 1 goes; 2 and 3 grow to 2, 4 keeps 1.
        assert_eq!(merge_parts(5, &t(&[1, 2, 3, 4]), TargetId(1)), vec![(TargetId(2), 1), (TargetId(3), 1)]);
        // 2 sensors, 4 targets (1, 1, 0, 0): target 3 (none) goes; nobody grows.
        assert_eq!(merge_parts(2, &t(&[1, 2, 3, 4]), TargetId(3)), vec![(TargetId(4), 0)]);
        assert_eq!(merge_parts(2, &t(&[3]), TargetId(3)), vec![]);
    }

    #[test]
    fn the_papers_cases() {
        let t = |ids: &[u32]| ids.iter().copied().map(TargetId).collect::<Vec<_>>();
        assert_eq!(split_share(120, &t(&[1]), TargetId(2), TargetId(1)), Some(SplitShare { before: 120, keep: 60 }));
        assert_eq!(split_share(120, &t(&[1, 2]), TargetId(3), TargetId(2)), Some(SplitShare { before: 60, keep: 40 }));
        assert_eq!(merge_parts(120, &t(&[1, 2]), TargetId(2)), vec![(TargetId(1), 60)]);
        assert_eq!(merge_parts(120, &t(&[1, 2, 3]), TargetId(2)), vec![(TargetId(1), 20), (TargetId(3), 20)]);
    }

    proptest! {
        #[test]
        fn shares_sum_to_n_and_differ_by_at_most_one(n in 1usize..5000, m in 1usize..12) {
            let s = shares(n, &targets(m));
            prop_assert_eq!(s.iter().map(|x| x.1).sum::<usize>(), n);
            let (lo, hi) = (s.iter().map(|x| x.1).min().unwrap_or(0), s.iter().map(|x| x.1).max().unwrap_or(0));
            prop_assert!(hi - lo <= 1);
        }

        #[test]
        fn a_split_gives_the_new_group_its_share(n in 12usize..5000, m in 1usize..6) {
            let before = targets(m);
            let new = TargetId(m as u32);
            let given: usize = before.iter().filter_map(|&g| split_share(n, &before, new, g)).map(|s| s.before - s.keep).sum();
            let mut after = before.clone();
            after.push(new);
            prop_assert_eq!(given, share_of(n, &after, new));
        }

        #[test]
        fn a_merge_hands_out_the_whole_group(n in 12usize..5000, m in 2usize..7, v in 0usize..7) {
            let before = targets(m);
            let vanished = TargetId((v % m) as u32);
            let parts = merge_parts(n, &before, vanished);
            prop_assert_eq!(parts.iter().map(|p| p.1).sum::<usize>(), share_of(n, &before, vanished));
        }
    }
}
