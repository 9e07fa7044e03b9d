//! What a session asks of its donor, derived from its id (which carries the targets tracked
//! before its change) and the network's nominal size, so any sensor that learns of a session
//! (also one that restarted after the change) knows the same numbers; and what a group does
//! at an elementary change.

use crate::sggp::change::Change;
use crate::sggp::quota::{merge_parts, split_share};
use crate::sggp::SessionId;
use crate::TargetId;
use serde::{Deserialize, Serialize};

/// The numbers of one session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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

impl SessionPlan {
    /// Whether the donor dissolves (a merge's part): its target is gone, every one of its
    /// sensors leaves it in this part, a later one or for the remainder, so none need stay.
    pub fn dissolves(&self) -> bool {
        self.next.is_some() || self.remainder.is_some()
    }
}

/// The plan of `session` in a network of `n` sensors; `None` if the id names no session of
/// its change (a forged or corrupt id).
pub fn plan(session: &SessionId, n: usize) -> Option<SessionPlan> {
    let before = session.before.ids();
    if !session.before.contains(session.donor) || session.donor == session.receiver {
        return None;
    }
    if !session.is_merge() {
        // A split: the receiver's target appears.
        if session.part != 0 {
            return None;
        }
        let share = split_share(n, &before, session.receiver, session.donor)?;
        return Some(SessionPlan { base: share.before, keep: share.keep, next: None, remainder: None });
    }
    // A merge: the donor's target vanishes.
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

/// What the sensors of one group do at an elementary change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// Nothing: the group neither gives nor dissolves (it may receive, which asks nothing of
    /// its sensors), or its target vanished and none is left to join.
    Stay,
    /// Everyone joins this group at once: its target vanished and one group is left, or no
    /// target was tracked and this one appears.
    Join(TargetId),
    /// It gives: session `0` begins (a split's, or a merge's first grown part).
    Grow(SessionId),
}

/// What group `group` does at `change` in a network of `n` sensors.
pub fn start(change: &Change, n: usize, group: TargetId) -> Start {
    let before = change.before.ids();
    let session = |receiver| SessionId {
        epoch: change.epoch,
        step: change.step,
        part: 0,
        donor: group,
        receiver,
        before: change.before,
    };
    if change.appears() {
        if before.is_empty() {
            // No target was tracked: every group joins the one that appears.
            return Start::Join(change.target);
        }
        return match split_share(n, &before, change.target, group) {
            Some(_) => Start::Grow(session(change.target)),
            None => Start::Stay,
        };
    }
    if group != change.target {
        return Start::Stay;
    }
    match merge_parts(n, &before, group)[..] {
        [] => Start::Stay,
        [(only, _)] => Start::Join(only),
        [(first, _), ..] => Start::Grow(session(first)),
    }
}

/// The group that the sensors still in the vanished target's group at the end of its merge
/// (`change`) join: the last remaining group that grows; `None` if no group remains or
/// `change` is an appearance.
pub fn remainder(change: &Change, n: usize) -> Option<TargetId> {
    if change.appears() {
        return None;
    }
    merge_parts(n, &change.before.ids(), change.target).last().map(|&(group, _)| group)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sggp::change::TargetSet;

    fn set(ids: &[u32]) -> TargetSet {
        TargetSet::of(ids.iter().copied().map(TargetId))
    }

    fn change(before: &[u32], target: u32) -> Change {
        Change { epoch: 9, step: 0, before: set(before), target: TargetId(target) }
    }

    #[test]
    fn a_split_of_one_group_into_halves() {
        let Start::Grow(s) = start(&change(&[1], 2), 120, TargetId(1)) else { panic!() };
        assert_eq!((s.donor, s.receiver, s.part), (TargetId(1), TargetId(2), 0));
        assert_eq!(plan(&s, 120), Some(SessionPlan { base: 120, keep: 60, next: None, remainder: None }));
        assert_eq!(plan(&SessionId { part: 1, ..s }, 120), None);
        assert_eq!(plan(&SessionId { before: set(&[2]), ..s }, 120), None);
    }

    #[test]
    fn a_merge_into_two_groups_grows_one_part_and_the_rest_joins_the_other() {
        let Start::Grow(s) = start(&change(&[1, 2, 3], 2), 120, TargetId(2)) else { panic!() };
        assert_eq!((s.donor, s.receiver, s.part), (TargetId(2), TargetId(1), 0));
        assert_eq!(plan(&s, 120), Some(SessionPlan { base: 40, keep: 20, next: None, remainder: Some(TargetId(3)) }));
        assert_eq!(start(&change(&[1, 2], 2), 120, TargetId(2)), Start::Join(TargetId(1)));
        assert_eq!(start(&change(&[1, 2], 2), 120, TargetId(1)), Start::Stay);
        assert_eq!(start(&change(&[2], 2), 120, TargetId(2)), Start::Stay);
        // After the last target vanished, the next one to appear takes everyone.
        assert_eq!(start(&change(&[], 5), 120, TargetId(2)), Start::Join(TargetId(5)));
    }

    #[test]
    fn a_merge_into_three_groups_has_two_grown_parts() {
        let Start::Grow(s) = start(&change(&[1, 2, 3, 4], 3), 120, TargetId(3)) else { panic!() };
        let first = plan(&s, 120).expect("the first part fits");
        assert_eq!((first.base, first.keep, first.remainder), (30, 20, None));
        let second = first.next.expect("a second part");
        assert_eq!(second.receiver, TargetId(2));
        let p2 = plan(&second, 120).expect("the second part fits");
        assert_eq!((p2.base, p2.keep, p2.remainder, p2.next), (20, 10, Some(TargetId(4)), None));
    }

    /// The election's safety rests on this: a donor part wins only with more than `keep` live
    /// sensors, so two disjoint parts could both win only if `base ≥ 2·(keep + 1)`.
    #[test]
    fn every_plan_keeps_at_least_half_of_the_donor_less_one() {
        let mut checked = 0;
        for n in 2..=300usize {
            for m in 1..=5u32 {
                let tracked: Vec<u32> = (1..=m).collect();
                // A split: target m + 1 appears; every group gives.
                for donor in 1..=m {
                    if let Start::Grow(s) = start(&change(&tracked, m + 1), n, TargetId(donor)) {
                        let p = plan(&s, n).expect("a split's session has a plan");
                        assert!(2 * (p.keep + 1) > p.base, "split n {n} m {m} donor {donor}: {p:?}");
                        checked += 1;
                    }
                }
                // A merge: target `gone` vanishes from m + 1; every grown part.
                let all: Vec<u32> = (1..=m + 1).collect();
                for gone in 1..=m + 1 {
                    let Start::Grow(mut s) = start(&change(&all, gone), n, TargetId(gone)) else { continue };
                    while let Some(p) = plan(&s, n) {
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
