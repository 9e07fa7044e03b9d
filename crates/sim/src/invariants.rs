//! The invariant checker: every round, the runtime checks the SGGP safety properties of
//! DESIGN.md ("Faults") on ground truth and on what the sensors report, and records each
//! violation (`events.jsonl`, `summary.json` `invariant_violations`). It reads; it never steers.
//!
//! - `two-seeds`: two sensors acted as seed in one attempt of a session, or two live sensors
//!   at once in one session.
//! - `group-overfull`: under SGGP, a group that receives sensors in a session holds more than
//!   its share of `n` (no sensor is ever counted into two groups, so this is how a double
//!   admission would show).
//! - `donor-disconnected`: when a split ends, the donor group's live sensors, connected when
//!   it began, are apart (a merge dissolves its donor on purpose; while the growth runs, the
//!   sensors about to leave may be cut off for a round or two) (checked whenever a sensor changes group; an edge wherever
//!   either of two sensors is within the other's active range, as in the metrics).
//! - `no-group`: at the end of a run, a live sensor is in no tracked target's group.

use flock_core::components::UnionFind;
use flock_core::Vec2;
use flock_proto::sggp::quota::shares;
use flock_proto::sggp::SessionId;
use flock_proto::{Control, TargetId};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

/// One violated invariant.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Violation {
    /// The tick.
    pub tick: u64,
    /// Which invariant (`two-seeds`, `group-overfull`, `donor-disconnected`, `no-group`).
    pub rule: &'static str,
    /// What was seen.
    pub detail: String,
}

/// What the checker reads of one round.
#[derive(Debug, Clone, Copy)]
pub struct RoundFacts<'a> {
    /// Whether the sensors run SGGP (the baseline's groups are the world's choice).
    pub sggp: bool,
    /// The network's nominal size.
    pub n: usize,
    /// The tracked targets, by id.
    pub targets: &'a [TargetId],
    /// Every sensor's control, by id.
    pub controls: &'a [Control],
    /// Whether each sensor lives.
    pub live: &'a [bool],
    /// Every sensor's position.
    pub positions: &'a [Vec2],
    /// The sessions running.
    pub open: &'a [SessionId],
    /// The sessions that ended in this round.
    pub ended: &'a [SessionId],
}

/// Components of the live members of `group` (edge: either within the other's active range).
fn components(q: &[Vec2], controls: &[Control], live: &[bool], group: TargetId) -> usize {
    linked(q, controls, live, &[group]).0
}

/// Whether the donor of `session` is apart only because of the sensors it gave: its live
/// sensors form more components alone than they do together with the receiver's. (A donor that
/// crashes cut in two is apart either way: that is no violation of the split.)
fn cut_by_the_split(q: &[Vec2], controls: &[Control], live: &[bool], session: SessionId) -> bool {
    let (alone, _) = linked(q, controls, live, &[session.donor]);
    let (_, donor_roots) = linked(q, controls, live, &[session.donor, session.receiver]);
    alone > donor_roots
}

/// Components of the live members of `groups` (edge: either within the other's active range),
/// and how many distinct components hold a member of the first group.
fn linked(q: &[Vec2], controls: &[Control], live: &[bool], groups: &[TargetId]) -> (usize, usize) {
    let members: Vec<usize> = (0..controls.len()).filter(|&i| live[i] && groups.contains(&controls[i].group)).collect();
    let mut sets = UnionFind::new(members.len());
    for (a, &i) in members.iter().enumerate() {
        for (b, &j) in members.iter().enumerate().skip(a + 1) {
            let range = controls[i].active_range.max(controls[j].active_range);
            if (q[i] - q[j]).norm_squared() <= range * range {
                sets.union(a, b);
            }
        }
    }
    let first: BTreeSet<usize> =
        (0..members.len()).filter(|&a| controls[members[a]].group == groups[0]).map(|a| sets.find(a)).collect();
    (sets.components(), first.len())
}

/// The checker's memory between rounds.
#[derive(Debug, Default)]
pub struct InvariantChecker {
    seeds: BTreeMap<(SessionId, u16), BTreeSet<u32>>,
    donor_connected_at_start: BTreeMap<SessionId, bool>,
    reported: BTreeSet<(SessionId, &'static str)>,
    overfull_reported: BTreeSet<(u64, TargetId)>,
    violations: Vec<Violation>,
}

impl InvariantChecker {
    /// Checks round `tick` of `round`; returns the new violations.
    pub fn check(&mut self, tick: u64, round: &RoundFacts<'_>) -> Vec<Violation> {
        let RoundFacts { sggp, n, targets, controls, live, positions, open, ended } = *round;
        let mut new = Vec::new();
        let is_live = |i: usize| live.get(i).copied().unwrap_or(false);
        let mut acting: BTreeMap<SessionId, Vec<u32>> = BTreeMap::new();
        for (i, c) in controls.iter().enumerate() {
            let (Some(session), true) = (c.sggp.session, c.sggp.seed) else { continue };
            let seeds = self.seeds.entry((session, c.sggp.attempt)).or_default();
            seeds.insert(i as u32);
            let (several, seeds) = (seeds.len() > 1, format!("{seeds:?}"));
            if several && self.reported.insert((session, "two-seeds")) {
                new.push(self.violation(
                    tick,
                    "two-seeds",
                    format!("{session:?} attempt {}: seeds {seeds}", c.sggp.attempt),
                ));
            }
            if is_live(i) {
                acting.entry(session).or_default().push(i as u32);
            }
        }
        for (session, ids) in acting {
            if ids.len() > 1 && self.reported.insert((session, "two-seeds")) {
                new.push(self.violation(tick, "two-seeds", format!("{session:?}: live seeds {ids:?} at once")));
            }
        }
        if sggp {
            let mut size: BTreeMap<TargetId, usize> = BTreeMap::new();
            for (i, c) in controls.iter().enumerate() {
                if is_live(i) {
                    *size.entry(c.group).or_default() += 1;
                }
            }
            let receivers: BTreeSet<TargetId> = open.iter().map(|s| s.receiver).collect();
            for (target, share) in shares(n, targets).into_iter().filter(|(t, _)| receivers.contains(t)) {
                let have = size.get(&target).copied().unwrap_or(0);
                // Reported once per group and number of targets (a share changes with it).
                if have > share && self.overfull_reported.insert((targets.len() as u64, target)) {
                    new.push(self.violation(
                        tick,
                        "group-overfull",
                        format!("group {target}: {have} sensors, share {share}"),
                    ));
                }
            }
        }
        for &session in open.iter().filter(|s| targets.contains(&s.donor)) {
            self.donor_connected_at_start
                .entry(session)
                .or_insert_with(|| components(positions, controls, live, session.donor) <= 1);
        }
        for &session in ended.iter().filter(|s| targets.contains(&s.donor)) {
            let at_start = self.donor_connected_at_start.get(&session).copied().unwrap_or(false);
            if at_start && cut_by_the_split(positions, controls, live, session) {
                new.push(self.violation(
                    tick,
                    "donor-disconnected",
                    format!("{session:?}: group {} fell apart", session.donor),
                ));
            }
        }
        new
    }

    /// The end of the run: every live sensor must be in a tracked target's group.
    pub fn check_end(
        &mut self,
        tick: u64,
        targets: &[TargetId],
        controls: &[Control],
        live: &[bool],
    ) -> Vec<Violation> {
        if targets.is_empty() {
            return Vec::new();
        }
        let lost: Vec<u32> = (0..controls.len())
            .filter(|&i| live.get(i).copied().unwrap_or(false) && !targets.contains(&controls[i].group))
            .map(|i| i as u32)
            .collect();
        if lost.is_empty() {
            return Vec::new();
        }
        vec![self.violation(tick, "no-group", format!("sensors {lost:?} track no present target"))]
    }

    fn violation(&mut self, tick: u64, rule: &'static str, detail: String) -> Violation {
        let v = Violation { tick, rule, detail };
        self.violations.push(v.clone());
        v
    }

    /// Every violation of the run.
    pub fn into_violations(self) -> Vec<Violation> {
        self.violations
    }
}
