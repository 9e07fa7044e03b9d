//! Target events as the protocol sees them: a change of the observed targets between two rounds
//! is taken apart into elementary changes, one target each (vanishings first, then
//! appearances, each in increasing id), numbered by the tick and their step within it. Each
//! elementary change is a pure split (one target appears) or a pure merge (one vanishes), so
//! every session it opens keeps more than half of its donor (the majority the election needs).

use crate::TargetId;
use serde::{Deserialize, Serialize};

/// The largest target id the protocol can name (a [`TargetSet`] is one 64-bit mask).
pub const MAX_TARGET_ID: u32 = 63;

/// A set of target ids `0..=63`, as one bit mask (it travels in every session id).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct TargetSet(pub u64);

impl TargetSet {
    /// The set of `ids` (ids above [`MAX_TARGET_ID`] are left out; scenarios refuse them).
    pub fn of(ids: impl IntoIterator<Item = TargetId>) -> Self {
        ids.into_iter().fold(TargetSet(0), |s, t| s.with(t))
    }

    /// Whether `t` is in the set.
    pub fn contains(self, t: TargetId) -> bool {
        t.0 <= MAX_TARGET_ID && self.0 & (1 << t.0) != 0
    }

    /// The set with `t`.
    pub fn with(self, t: TargetId) -> Self {
        if t.0 > MAX_TARGET_ID {
            return self;
        }
        TargetSet(self.0 | 1 << t.0)
    }

    /// The set without `t`.
    pub fn without(self, t: TargetId) -> Self {
        if t.0 > MAX_TARGET_ID {
            return self;
        }
        TargetSet(self.0 & !(1 << t.0))
    }

    /// The ids, increasing.
    pub fn ids(self) -> Vec<TargetId> {
        (0..=MAX_TARGET_ID).map(TargetId).filter(|&t| self.contains(t)).collect()
    }
}

/// One elementary change: target `target` appears in, or vanishes from, the targets `before`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Change {
    /// The tick at which it was observed.
    pub epoch: u64,
    /// Its place among the changes of that tick (0 first).
    pub step: u16,
    /// The targets tracked before it.
    pub before: TargetSet,
    /// The target that appears (not in `before`) or vanishes (in `before`).
    pub target: TargetId,
}

impl Change {
    /// Whether `target` appears.
    pub fn appears(&self) -> bool {
        !self.before.contains(self.target)
    }

    /// The targets tracked after it.
    pub fn after(&self) -> TargetSet {
        if self.appears() {
            self.before.with(self.target)
        } else {
            self.before.without(self.target)
        }
    }

    /// Its place in time: tick, then step.
    pub fn key(&self) -> (u64, u16) {
        (self.epoch, self.step)
    }

    /// How many sessions it opens one after the other: one for a split, one per remaining
    /// target for a merge (its grown parts, then the remainder's hand-over).
    pub fn parts(&self) -> usize {
        if self.appears() {
            1
        } else {
            self.after().ids().len()
        }
    }
}

/// The elementary changes that take the targets `before` to `after` at tick `epoch`:
/// vanishings first, then appearances, each in increasing id.
pub fn changes(epoch: u64, before: TargetSet, after: TargetSet) -> Vec<Change> {
    let vanished = before.ids().into_iter().filter(|&t| !after.contains(t));
    let appeared = after.ids().into_iter().filter(|&t| !before.contains(t));
    let mut now = before;
    let mut out = Vec::new();
    for (step, target) in vanished.chain(appeared).enumerate() {
        out.push(Change { epoch, step: step as u16, before: now, target });
        now = out[step].after();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_tick_that_swaps_targets_is_a_merge_then_a_split() {
        let (a, b) = (TargetSet::of([TargetId(1), TargetId(2)]), TargetSet::of([TargetId(1), TargetId(3)]));
        let c = changes(7, a, b);
        assert_eq!(c.len(), 2);
        assert_eq!((c[0].target, c[0].appears(), c[0].step), (TargetId(2), false, 0));
        assert_eq!(
            (c[1].target, c[1].appears(), c[1].step, c[1].before),
            (TargetId(3), true, 1, TargetSet::of([TargetId(1)]))
        );
    }

    proptest! {
        #[test]
        fn the_changes_of_a_tick_lead_from_before_to_after(a in any::<u64>(), b in any::<u64>()) {
            let c = changes(3, TargetSet(a), TargetSet(b));
            let end = c.iter().fold(TargetSet(a), |now, ch| { assert_eq!(ch.before, now); ch.after() });
            prop_assert_eq!(end, TargetSet(b));
            prop_assert_eq!(c.len() as u32, (a ^ b).count_ones());
        }
    }
}
