//! How far the groups have come through their sessions, as gossip: every beacon tells, for up
//! to [`PROGRESS_LIMIT`] groups, the newest session of the group as donor that one of its
//! sensors has finished, and every sensor keeps the newest it hears of each group.
//!
//! A seed that waits for what earlier changes owe its group ([`crate::sggp::owed::awaited`])
//! knows by itself which sessions those are, but not whether they are over: a session that
//! brings nothing (its donor short, crashed sensors) was waited for until the election's last
//! attempt, and in a small network whose groups all run short such waits chained, each
//! running out before the session it waited on came (44 sensors, three crashed before the
//! first split: 15/26 against 22/22). The owing group need not neighbour the waiting one, so
//! the news travels through every sensor's beacon, whatever group or session it is in.

use crate::sggp::SessionId;
use crate::TargetId;
use serde::{Deserialize, Serialize};

/// Most groups a beacon tells the progress of; when more are known, the oldest news is
/// dropped (a seed that misses it waits for the sessions it owes as long as it would
/// without the news: until the election's last attempt).
pub const PROGRESS_LIMIT: usize = 6;

/// The place of a session among a group's sessions: its change (tick, step) and its part.
/// Ticks beyond `u32::MAX` saturate (a run that long has its sessions' news saturate too).
pub type SessionKey = (u32, u8, u8);

/// The key of `id`, saturating.
pub fn key_of(id: &SessionId) -> SessionKey {
    let narrow = |v: u16| u8::try_from(v).unwrap_or(u8::MAX);
    (u32::try_from(id.epoch).unwrap_or(u32::MAX), narrow(id.step), narrow(id.part))
}

/// One group's news: the newest session of it as donor that one of its sensors finished.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct News {
    /// The group (target id; at most 63, [`crate::sggp::change::MAX_TARGET_ID`]).
    pub group: u8,
    /// The session's place.
    pub key: SessionKey,
}

/// What a sensor knows of how far the groups have come, sorted by group.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Progress {
    entries: [Option<News>; PROGRESS_LIMIT],
}

impl Progress {
    /// Whether it knows nothing.
    pub fn is_empty(&self) -> bool {
        self.entries.iter().all(Option::is_none)
    }

    /// The newest finished session of `group` as donor that it knows of.
    pub fn of(&self, group: TargetId) -> Option<SessionKey> {
        self.entries.iter().flatten().find(|f| u32::from(f.group) == group.0).map(|f| f.key)
    }

    /// Whether it knows that `group` has finished its session at `key` (or a later one).
    pub fn reached(&self, group: TargetId, key: SessionKey) -> bool {
        self.of(group).is_some_and(|news| news >= key)
    }

    /// Takes in that a sensor of `group` finished the session at `key`; whether that was news
    /// (newer than what it knew of the group). A group id above 63 names no group.
    pub fn record(&mut self, group: TargetId, key: SessionKey) -> bool {
        if group.0 > crate::sggp::change::MAX_TARGET_ID {
            return false;
        }
        let g = group.0 as u8;
        let mut known: Vec<News> = self.entries.iter().flatten().copied().collect();
        match known.iter_mut().find(|f| f.group == g) {
            Some(f) if f.key >= key => return false,
            Some(f) => f.key = key,
            None => known.push(News { group: g, key }),
        }
        if known.len() > PROGRESS_LIMIT {
            // The oldest news goes (ties: the larger group id).
            let oldest = (0..known.len()).min_by_key(|&i| (known[i].key, std::cmp::Reverse(known[i].group)));
            if let Some(i) = oldest {
                let dropped = known.remove(i);
                if dropped.group == g {
                    return false;
                }
            }
        }
        known.sort_by_key(|f| f.group);
        self.entries = [None; PROGRESS_LIMIT];
        for (slot, f) in self.entries.iter_mut().zip(known) {
            *slot = Some(f);
        }
        true
    }

    /// The groups whose news `other` brings, with it (what [`Progress::record`] would take).
    pub fn news_in<'a>(&'a self, other: &'a Progress) -> impl Iterator<Item = (TargetId, SessionKey)> + 'a {
        other
            .entries
            .iter()
            .flatten()
            .filter(|f| self.of(TargetId(u32::from(f.group))).is_none_or(|k| k < f.key))
            .map(|f| (TargetId(u32::from(f.group)), f.key))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn merged(mut a: Progress, b: &Progress) -> Progress {
        let news: Vec<_> = a.news_in(b).collect();
        for (g, k) in news {
            a.record(g, k);
        }
        a
    }

    #[test]
    fn the_newest_news_of_a_group_is_kept() {
        let mut p = Progress::default();
        assert!(p.is_empty());
        assert!(p.record(TargetId(3), (20, 0, 1)));
        assert!(!p.record(TargetId(3), (20, 0, 0)), "older");
        assert!(!p.record(TargetId(3), (20, 0, 1)), "the same");
        assert!(p.record(TargetId(3), (21, 0, 0)));
        assert_eq!(p.of(TargetId(3)), Some((21, 0, 0)));
        assert_eq!(p.of(TargetId(4)), None);
        assert!(!p.record(TargetId(64), (1, 0, 0)), "no such group");
    }

    #[test]
    fn beyond_the_limit_the_oldest_news_goes() {
        let mut p = Progress::default();
        for g in 0..PROGRESS_LIMIT as u32 {
            p.record(TargetId(g), (10 + g, 0, 0));
        }
        assert!(p.record(TargetId(40), (99, 0, 0)));
        assert_eq!(p.of(TargetId(0)), None, "the oldest went");
        assert_eq!(p.of(TargetId(40)), Some((99, 0, 0)));
        assert!(!p.record(TargetId(41), (1, 0, 0)), "older than all it holds: not kept");
        assert_eq!(p.of(TargetId(41)), None);
    }

    #[test]
    fn keys_saturate() {
        let id = SessionId {
            epoch: u64::MAX,
            step: 300,
            part: 2,
            donor: TargetId(1),
            receiver: TargetId(2),
            before: crate::sggp::TargetSet(0b110),
        };
        assert_eq!(key_of(&id), (u32::MAX, u8::MAX, 2));
    }

    fn news() -> impl Strategy<Value = Vec<(u32, u32, u8, u8)>> {
        prop::collection::vec((0u32..10, 0u32..50, 0u8..3, 0u8..3), 0..12)
    }

    fn of_news(n: &[(u32, u32, u8, u8)]) -> Progress {
        let mut p = Progress::default();
        for &(g, e, s, part) in n {
            p.record(TargetId(g), (e, s, part));
        }
        p
    }

    proptest! {
        /// Gossip converges: merging is idempotent, and whatever it keeps of a group is the
        /// newest of what either side knew, never newer than what anyone recorded.
        #[test]
        fn merging_keeps_the_newest_of_either(a in news(), b in news()) {
            let (pa, pb) = (of_news(&a), of_news(&b));
            let m = merged(pa, &pb);
            prop_assert_eq!(merged(m, &pb), m);
            prop_assert_eq!(merged(m, &m), m);
            for g in 0..10 {
                let g = TargetId(g);
                if let Some(k) = m.of(g) {
                    prop_assert!(pa.of(g) == Some(k) || pb.of(g) == Some(k));
                    prop_assert!(pa.of(g).is_none_or(|ka| ka <= k));
                }
            }
            let kept = m.entries.iter().flatten().count();
            let known = (0..10).filter(|&g| pa.of(TargetId(g)).is_some() || pb.of(TargetId(g)).is_some()).count();
            prop_assert_eq!(kept, known.min(PROGRESS_LIMIT));
        }
    }
}
