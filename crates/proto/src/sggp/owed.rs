//! What earlier changes still owe a group: a group gives at a change only once the sessions of
//! the changes before it that bring sensors to the group are over, so that it gives from the
//! size those changes leave it, as the plans assume ([`crate::sggp::plan`]).
//!
//! A group receives in any number of sessions while it gives in one, and receiving asks nothing
//! of its sensors: without this wait a group that is still to receive (its own split still
//! running, or a merge's part for it not begun) gave its nominal surplus from fewer sensors,
//! and the part that came later stayed with it (183 sensors: 46/46/47/44 against 46/46/46/45).
//! The sensors that see such a session are those next to its donor; the donor's seed learns of
//! it by a hop count in the digests of the session ([`owed_hops`]).

use crate::sggp::change::Change;
use crate::sggp::progress::{key_of, Progress, SessionKey};
use crate::sggp::quota::{merge_parts, split_share};
use crate::sggp::tally::Arrival;
use crate::sggp::{Digest, Peer, Phase, SessionId};
use crate::{SensedTarget, TargetId};

/// A [`Digest::owed`] of a sensor that knows of no session owing its group anything within
/// [`MAX_OWED_HOPS`].
pub const NOT_OWED: u8 = u8::MAX;

/// How far the news that a group is owed travels: a sensor farther than this from every
/// sensor that sees an owing session takes the group as owed nothing. It bounds how long the
/// news outlives its source (a hop count only rises by one a round once its source is gone),
/// and is above the hop diameter of the groups this protocol is run on.
pub const MAX_OWED_HOPS: u8 = 48;

/// Whether neighbour `peer` shows a session of a change before `id`'s that still brings
/// sensors to group `group` (`id`'s donor), by the changes `history` this sensor observed, in
/// a network of `n` sensors tracking `present`:
/// - a split towards `group` whose donor sensor `peer` is and has not finished (the split
///   that made the group, still giving);
/// - the merge of a vanished target whose group `peer` is in, if one of its parts or its
///   remainder goes to `group`, `peer` has not gone past that part, and the group's
///   `progress` does not show the session that brings it over ([`bringing_session`]): a
///   sensor may sit in a vanished group long after its merge, not knowing of the vanishing
///   (it restarted after it; 15 sensors: one back from a crash stayed in group 0 for good, and
///   group 2's split, waiting for it, never ended).
pub fn brings(
    id: &SessionId,
    group: TargetId,
    peer: &Peer,
    history: &[Change],
    present: &[SensedTarget],
    progress: &Progress,
    n: usize,
) -> bool {
    if peer.group == group {
        return false;
    }
    let earlier = |s: &SessionId| s.change_key() < id.change_key();
    if let Some(d) = peer.digest {
        let s = d.session;
        if !s.is_merge() && s.receiver == group && s.donor == peer.group && earlier(&s) && d.phase != Phase::Done {
            return true;
        }
    }
    if present.is_empty() || present.iter().any(|t| t.id == peer.group) {
        return false;
    }
    let vanishing = history.iter().rev().find(|c| c.target == peer.group && !c.appears() && c.key() < id.change_key());
    let Some(change) = vanishing else { return false };
    let parts = merge_parts(n, &change.before.ids(), change.target);
    let Some(k) = parts.iter().position(|&(receiver, _)| receiver == group) else { return false };
    let over = bringing_session(&(change.key(), change.target), group, history, n);
    if over.is_some_and(|key| progress.reached(change.target, key)) {
        return false;
    }
    let of_merge = |d: &Digest| d.session.donor == change.target && d.session.change_key() == change.key();
    match peer.digest.filter(|d| of_merge(d)) {
        // Parts run in order; the last entry of `parts` is the remainder, which every sensor
        // still in the vanished group joins after the last grown part.
        Some(d) => {
            let j = d.session.part as usize;
            k > j || (k == j && d.phase != Phase::Done)
        }
        // It has not begun the merge yet.
        None => true,
    }
}

/// The sessions of earlier changes that bring sensors to group `group` by the changes
/// `history` a sensor observed, as [`Arrival`]s (the change, the group the sensors come from):
/// since `since` (the change its group last gave at, or the one the sensor came into the group
/// at, as far as it knows) and before `id`'s change, the splits towards `group` when its
/// target appeared (one per donor that gives) and the merges of other groups with a part, or
/// their remainder, for it. A seed hears that its group is owed only from a neighbour that
/// sees an owing session ([`brings`]), and the owing group need not neighbour its own (116
/// sensors: a split began holding no more than it keeps while a merge's part was still to
/// come, ended with nothing, and the part stayed: 39/29/19/29 against 29 each). These the
/// seed knows by itself, and its count tells it which have come
/// ([`crate::sggp::tally::Tally::came_by`]).
pub fn awaited(
    group: TargetId,
    id: &SessionId,
    history: &[Change],
    since: Option<(u64, u16)>,
    n: usize,
) -> Vec<Arrival> {
    let mut owed = Vec::new();
    for c in history.iter().filter(|c| c.key() < id.change_key() && since.is_none_or(|s| c.key() >= s)) {
        let before = c.before.ids();
        if c.appears() && c.target == group {
            let donors = before.iter().filter(|&&d| split_share(n, &before, group, d).is_some());
            owed.extend(donors.map(|&d| (c.key(), d)));
        } else if !c.appears() && c.target != group && since.is_none_or(|s| c.key() > s) {
            let parts = merge_parts(n, &before, c.target);
            if parts.iter().any(|&(r, size)| r == group && size > 0) {
                owed.push((c.key(), c.target));
            }
        }
    }
    owed
}

/// The session whose end means that `arrival` has brought group `group` what it owes it, as
/// the [`SessionKey`] that the owing group's progress reaches then
/// ([`crate::sggp::progress`]): the split itself; the merge's part for `group`, or its last
/// grown part when `group` takes the remainder, or the merge's one step when the dissolving
/// group joins `group` at once. `None` if `history` does not hold the change.
pub fn bringing_session(arrival: &Arrival, group: TargetId, history: &[Change], n: usize) -> Option<SessionKey> {
    let &((epoch, step), from) = arrival;
    let change = history.iter().find(|c| c.key() == (epoch, step))?;
    let part = if change.appears() {
        0
    } else {
        let parts = merge_parts(n, &change.before.ids(), change.target);
        let k = parts.iter().position(|&(r, _)| r == group)?;
        k.min(parts.len().saturating_sub(2))
    };
    let part = u16::try_from(part).unwrap_or(u16::MAX);
    let id = SessionId { epoch, step, part, donor: from, receiver: group, before: change.before };
    Some(key_of(&id))
}

/// The hops from this sensor to the nearest one of its donor, electing in `id`, that sees an
/// owing session: 0 if `sees` (it sees one itself), else one more than the least that its
/// neighbours of the session tell (`mates`), [`NOT_OWED`] beyond [`MAX_OWED_HOPS`].
pub fn owed_hops<'d>(sees: bool, id: &SessionId, mates: impl Iterator<Item = &'d Digest>) -> u8 {
    if sees {
        return 0;
    }
    let nearest = mates.filter(|d| d.session == *id && d.phase == Phase::Electing).map(|d| d.owed).min();
    match nearest {
        Some(h) if h < MAX_OWED_HOPS => h + 1,
        _ => NOT_OWED,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sggp::change::{changes, TargetSet};
    use crate::AgentId;
    use flock_core::Vec2;

    fn set(ids: &[u32]) -> TargetSet {
        TargetSet::of(ids.iter().copied().map(TargetId))
    }

    fn session(epoch: u64, part: u16, donor: u32, receiver: u32, before: &[u32]) -> SessionId {
        SessionId { epoch, step: 0, part, donor: TargetId(donor), receiver: TargetId(receiver), before: set(before) }
    }

    /// A peer of `group` (its digest lives as long as the test process: a few bytes).
    fn peer(group: u32, digest: Option<Digest>) -> Peer<'static> {
        Peer {
            id: AgentId(5),
            q: Vec2::zeros(),
            group: TargetId(group),
            digest: digest.map(|d| &*Box::leak(Box::new(d))),
            progress: None,
            near: true,
            touching: true,
        }
    }

    fn target(id: u32) -> SensedTarget {
        SensedTarget { id: TargetId(id), q: Vec2::zeros(), p: Vec2::zeros() }
    }

    fn home() -> [SensedTarget; 1] {
        [target(0)]
    }

    fn electing(session: SessionId, owed: u8) -> Digest {
        Digest { owed, phase: Phase::Electing, ..Digest::done(session, 0, None) }
    }

    #[test]
    fn a_split_towards_the_group_that_still_runs_is_owing() {
        // Group 2 appeared at 10 (donors 0 and 1), group 3 at 20: group 2 gives at 20.
        let id = session(20, 0, 2, 3, &[0, 1, 2]);
        let split = session(10, 0, 1, 2, &[0, 1]);
        let g = TargetId(2);
        assert!(brings(&id, g, &peer(1, Some(electing(split, NOT_OWED))), &[], &home(), &Progress::default(), 90));
        assert!(!brings(&id, g, &peer(1, Some(Digest::done(split, 0, None))), &[], &home(), &Progress::default(), 90));
        let later = session(30, 0, 1, 2, &[0, 1]);
        assert!(
            !brings(&id, g, &peer(1, Some(electing(later, NOT_OWED))), &[], &home(), &Progress::default(), 90),
            "a later change"
        );
        assert!(
            !brings(&id, g, &peer(2, Some(electing(split, NOT_OWED))), &[], &home(), &Progress::default(), 90),
            "its own group"
        );
    }

    #[test]
    fn a_merge_owes_a_group_until_its_part_is_done() {
        // 90 sensors, targets 0, 1, 2, 3 (23, 23, 22, 22); 3 vanishes at 10: parts to 0 (7),
        // 1 (7), the rest (8) to 2. Group 1 gives at 20.
        let history = changes(10, set(&[0, 1, 2, 3]), set(&[0, 1, 2]));
        let present = [target(0), target(1), target(2)];
        let id = session(20, 0, 1, 4, &[0, 1, 2]);
        let g = TargetId(1);
        let part = |j: u16, receiver: u32| session(10, j, 3, receiver, &[0, 1, 2, 3]);
        let owes = |d: Option<Digest>| brings(&id, g, &peer(3, d), &history, &present, &Progress::default(), 90);
        assert!(owes(None), "not begun");
        assert!(owes(Some(electing(part(0, 0), NOT_OWED))), "an earlier part");
        assert!(owes(Some(electing(part(1, 1), NOT_OWED))), "its part");
        assert!(!owes(Some(Digest::done(part(1, 1), 0, None))), "its part done");
        assert!(brings(
            &id,
            TargetId(2),
            &peer(3, Some(Digest::done(part(1, 1), 0, None))),
            &history,
            &present,
            &Progress::default(),
            90
        ));
        let past = brings(
            &id,
            TargetId(0),
            &peer(3, Some(electing(part(1, 1), NOT_OWED))),
            &history,
            &present,
            &Progress::default(),
            90,
        );
        assert!(!past, "group 0's part is over");
        // A sensor still in group 3 that never began the merge (it restarted after the
        // vanishing): once group 3's progress shows its part for group 1 finished, it owes
        // group 1 nothing more.
        let mut progress = Progress::default();
        let idle = |group: u32, progress: &Progress| {
            brings(&id, TargetId(group), &peer(3, None), &history, &present, progress, 90)
        };
        progress.record(TargetId(3), (10, 0, 0));
        assert!(idle(1, &progress) && idle(2, &progress), "only group 0's part finished");
        progress.record(TargetId(3), (10, 0, 1));
        assert!(!idle(1, &progress), "group 1's part finished");
        assert!(!idle(2, &progress), "the last grown part finished: the remainder went with it");
    }

    #[test]
    fn a_seed_knows_by_itself_what_earlier_changes_owe_its_group() {
        // 90 sensors, targets 0, 1, 2, 3; 3 vanishes at 10 (parts to 0 and 1, the rest to
        // 2), then target 4 appears at 20 (every group gives) and group 1 gives at 30.
        let mut history = changes(10, set(&[0, 1, 2, 3]), set(&[0, 1, 2]));
        history.extend(changes(20, set(&[0, 1, 2]), set(&[0, 1, 2, 4])));
        history.extend(changes(30, set(&[0, 1, 2, 4]), set(&[0, 1, 2, 4, 5])));
        let merge = ((10, 0), TargetId(3));
        let id = session(20, 0, 1, 4, &[0, 1, 2]);
        assert_eq!(awaited(TargetId(1), &id, &history, None, 90), vec![merge]);
        assert_eq!(awaited(TargetId(2), &session(20, 0, 2, 4, &[0, 1, 2]), &history, None, 90), vec![merge]);
        // Not a merge at the change it gave at or came into the group at, nor one after the
        // session's.
        assert!(awaited(TargetId(1), &id, &history, Some((10, 0)), 90).is_empty());
        assert!(awaited(TargetId(1), &session(5, 0, 1, 4, &[0, 1, 2]), &history, None, 90).is_empty());
        // Nor its own group's merge, nor a merge with no part for the group.
        assert!(awaited(TargetId(3), &session(20, 0, 3, 4, &[0, 1, 2, 3]), &history, None, 90).is_empty());
        let none_left = changes(10, set(&[1, 3]), set(&[1]));
        assert!(awaited(TargetId(2), &session(20, 0, 2, 4, &[1, 2]), &none_left, None, 90).is_empty());
        // Group 4, which came in at 20, gives at 30: every donor's split towards it.
        let splits = (0..3).map(|d| ((20, 0), TargetId(d))).collect::<Vec<_>>();
        let at_30 = session(30, 0, 4, 5, &[0, 1, 2, 4]);
        assert_eq!(awaited(TargetId(4), &at_30, &history, Some((20, 0)), 90), splits);
    }

    #[test]
    fn what_owes_a_group_is_over_with_the_session_that_brings_it() {
        // 90 sensors, targets 0, 1, 2, 3; 3 vanishes at 10 (parts to 0 and 1, the rest to 2),
        // then 4 appears at 20 (every group gives a split towards it).
        let mut history = changes(10, set(&[0, 1, 2, 3]), set(&[0, 1, 2]));
        history.extend(changes(20, set(&[0, 1, 2]), set(&[0, 1, 2, 4])));
        let merge = ((10, 0), TargetId(3));
        let over = |group: u32, arrival| bringing_session(&arrival, TargetId(group), &history, 90);
        assert_eq!(over(0, merge), Some((10, 0, 0)), "group 0's part");
        assert_eq!(over(1, merge), Some((10, 0, 1)), "group 1's part");
        assert_eq!(over(2, merge), Some((10, 0, 1)), "the remainder: after the last grown part");
        assert_eq!(over(4, ((20, 0), TargetId(1))), Some((20, 0, 0)), "a split");
        assert_eq!(over(0, ((30, 0), TargetId(1))), None, "a change it did not observe");
        // One group left: the dissolving group joins it at once, in the merge's one step.
        let alone = changes(10, set(&[0, 3]), set(&[0]));
        assert_eq!(bringing_session(&((10, 0), TargetId(3)), TargetId(0), &alone, 90), Some((10, 0, 0)));
    }

    #[test]
    fn the_news_travels_by_hops_and_dies_out() {
        let id = session(20, 0, 2, 3, &[0, 1, 2]);
        assert_eq!(owed_hops(true, &id, std::iter::empty()), 0);
        let mates = [electing(id, 4), electing(id, 2), Digest::done(id, 0, None)];
        assert_eq!(owed_hops(false, &id, mates.iter()), 3);
        let far = [electing(id, MAX_OWED_HOPS)];
        assert_eq!(owed_hops(false, &id, far.iter()), NOT_OWED);
        let other = [electing(session(30, 0, 2, 4, &[0, 1, 2, 3]), 0)];
        assert_eq!(owed_hops(false, &id, other.iter()), NOT_OWED, "another session's news");
    }
}
