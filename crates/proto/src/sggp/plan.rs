//! What a session asks of its donor, derived from its id, the network's nominal size and the
//! targets now tracked, so any sensor that learns of a session (also one that restarted after
//! the event) knows the same numbers.

use crate::sggp::quota::{merge_parts, split_share};
use crate::sggp::SessionId;
use crate::TargetId;

/// The numbers of one session.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SessionPlan {
    /// The donor's nominal size when the session begins; a seed acts only on a count of more
    /// than half of it (two disjoint parts of the donor can never both win).
    pub base: usize,
    /// The donor's nominal size after the session: the seed gives away whatever it counted
    /// above this.
    pub keep: usize,
    /// In a merge, the next part (its receiver and session) once this one is done; `None`
    /// after a split and after the last grown part.
    pub next: Option<SessionId>,
    /// In a merge, the group that the donor's remaining sensors join when the last grown
    /// part is done.
    pub remainder: Option<TargetId>,
}

/// The plan of `session` when `targets` (sorted) are tracked by `n` sensors; `None` if the
/// session does not fit them (a stale id).
pub fn plan(session: &SessionId, n: usize, targets: &[TargetId]) -> Option<SessionPlan> {
    if targets.contains(&session.donor) {
        if session.part != 0 || !targets.contains(&session.receiver) {
            return None;
        }
        let before: Vec<TargetId> = targets.iter().copied().filter(|&t| t != session.receiver).collect();
        let share = split_share(n, &before, session.receiver, session.donor)?;
        return Some(SessionPlan { base: share.before, keep: share.keep, next: None, remainder: None });
    }
    let mut before = targets.to_vec();
    before.push(session.donor);
    before.sort_unstable();
    let parts = merge_parts(n, &before, session.donor);
    let grown = parts.len().checked_sub(1)?;
    let j = session.part as usize;
    if j >= grown || parts[j].0 != session.receiver {
        return None;
    }
    let sizes = |from: usize| parts[from..].iter().map(|p| p.1).sum::<usize>();
    let next = (j + 1 < grown).then(|| SessionId { part: session.part + 1, receiver: parts[j + 1].0, ..*session });
    let remainder = (j + 1 == grown).then(|| parts[grown].0);
    Some(SessionPlan { base: sizes(j), keep: sizes(j + 1), next, remainder })
}

/// What the sensors of group `group` do when target `vanished` is gone and `targets` remain
/// (sorted) with `n` sensors in all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MergeStart {
    /// No target is left: the group keeps its name and has nothing to track.
    Stay,
    /// One group is left: everyone joins it at once.
    Join(TargetId),
    /// Several are left: the first grown part begins.
    Grow(SessionId),
}

/// How a merge begins for the group of `vanished` (epoch `epoch`).
pub fn merge_start(epoch: u64, n: usize, targets: &[TargetId], vanished: TargetId) -> MergeStart {
    match targets {
        [] => MergeStart::Stay,
        [only] => MergeStart::Join(*only),
        _ => {
            let mut before = targets.to_vec();
            before.push(vanished);
            before.sort_unstable();
            let parts = merge_parts(n, &before, vanished);
            MergeStart::Grow(SessionId { epoch, part: 0, donor: vanished, receiver: parts[0].0 })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(ids: &[u32]) -> Vec<TargetId> {
        ids.iter().copied().map(TargetId).collect()
    }

    #[test]
    fn a_split_of_one_group_into_halves() {
        let s = SessionId { epoch: 630, part: 0, donor: TargetId(1), receiver: TargetId(2) };
        assert_eq!(plan(&s, 120, &t(&[1, 2])), Some(SessionPlan { base: 120, keep: 60, next: None, remainder: None }));
        assert_eq!(plan(&s, 120, &t(&[1])), None);
    }

    #[test]
    fn a_merge_into_two_groups_grows_one_part_and_the_rest_joins_the_other() {
        let start = merge_start(4200, 120, &t(&[1, 3]), TargetId(2));
        let MergeStart::Grow(s) = start else { panic!("{start:?}") };
        assert_eq!(s, SessionId { epoch: 4200, part: 0, donor: TargetId(2), receiver: TargetId(1) });
        assert_eq!(
            plan(&s, 120, &t(&[1, 3])),
            Some(SessionPlan { base: 40, keep: 20, next: None, remainder: Some(TargetId(3)) })
        );
        assert_eq!(merge_start(4200, 120, &t(&[1]), TargetId(2)), MergeStart::Join(TargetId(1)));
    }

    #[test]
    fn a_merge_into_three_groups_has_two_grown_parts() {
        let MergeStart::Grow(s) = merge_start(9, 120, &t(&[1, 2, 4]), TargetId(3)) else { panic!() };
        let first = plan(&s, 120, &t(&[1, 2, 4])).expect("the first part fits");
        assert_eq!((first.base, first.keep, first.remainder), (30, 20, None));
        let second = first.next.expect("a second part");
        assert_eq!(second.receiver, TargetId(2));
        let p2 = plan(&second, 120, &t(&[1, 2, 4])).expect("the second part fits");
        assert_eq!((p2.base, p2.keep, p2.remainder, p2.next), (20, 10, Some(TargetId(4)), None));
    }

    /// The election's safety rests on this: a donor part wins only with more than `keep` live
    /// sensors, so two disjoint parts could both win only if `base ≥ 2·(keep + 1)`.
    #[test]
    fn every_plan_keeps_at_least_half_of_the_donor_less_one() {
        let mut checked = 0;
        for n in 2..=300usize {
            for m in 1..=5u32 {
                let tracked: Vec<TargetId> = (1..=m).map(TargetId).collect();
                // A split: target m + 1 appears; every group gives.
                let mut after = tracked.clone();
                after.push(TargetId(m + 1));
                for donor in 1..=m {
                    let s = SessionId { epoch: 1, part: 0, donor: TargetId(donor), receiver: TargetId(m + 1) };
                    if let Some(p) = plan(&s, n, &after) {
                        assert!(2 * (p.keep + 1) > p.base, "split n {n} m {m} donor {donor}: {p:?}");
                        checked += 1;
                    }
                }
                // A merge: target `gone` vanishes from m + 1; every grown part.
                for gone in 1..=m + 1 {
                    let left: Vec<TargetId> = (1..=m + 1).filter(|&t| t != gone).map(TargetId).collect();
                    let MergeStart::Grow(mut s) = merge_start(1, n, &left, TargetId(gone)) else { continue };
                    while let Some(p) = plan(&s, n, &left) {
                        assert!(2 * (p.keep + 1) > p.base, "merge n {n} gone {gone} part {}: {p:?}", s.part);
                        checked += 1;
                        let Some(next) = p.next else { break };
                        s = next;
                    }
                }
            }
        }
        assert!(checked > 3000, "{checked} plans checked");
    }
}
