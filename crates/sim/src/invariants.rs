//! The invariant checker: every round, the runtime checks the SGGP safety properties of
//! docs/protocol.md ("Faults") on ground truth and on what the sensors report, and records each
//! violation (`events.jsonl`, `summary.json` `invariant_violations`). It reads; it never steers.
//!
//! - `two-seeds`: two sensors acted as seed in one attempt of a session, or two live sensors
//!   at once in one session.
//! - `group-overfull`: under SGGP, a group that receives sensors in a session holds more than
//!   the largest share its open sessions' changes give it (or its share now): no sensor is ever
//!   counted into two groups, so this is how a double admission would show. A sensor that went
//!   over to the group outside a session, alone or from a pocket of the group it left (its
//!   component there held at most `POCKET_LIMIT` sensors and less than half of that group's
//!   share), was not admitted and is not counted.
//! - `donor-disconnected`: when a split's growth ends (the last round in which one of its
//!   sensors changed group), the sensors it left in the donor are apart although they
//!   are together with those it gave (the split cut the donor, not a crash: counted over the
//!   donor's sensors when the split began, connected then, and up all along; a merge
//!   dissolves its donor on purpose). Judged again whenever one of those sensors changes
//!   group until [`InvariantChecker::judged_after`] rounds after the session ended (a sensor or
//!   a small pocket the growth left apart goes over to the receiver it reaches when it stops
//!   lingering), and reported then unless the donor was whole on the graph of some round
//!   since the session ended: a cut that flocking mended before the session's sensors stopped
//!   lingering is none (no protocol that knows positions from beacons a few rounds old can
//!   tell a link at 9.1 from one at 8.99 for a range of 9: docs/protocol.md, "Known
//!   limits"). An edge wherever
//!   either of two sensors is within the other's active range, as in the metrics.
//! - `receiver-disconnected`: when a session's growth ends (judged and reported as the donor
//!   is, and not if flocking made them whole again before its sensors stopped lingering), the
//!   sensors it gave (of the donor's when it began, up all along) lie in more components of
//!   the receiver's live sensors than of the donor's and the receiver's together: the new part
//!   of the receiver starts in pieces that only the donor links (a crash that cuts the network
//!   is no fault of the session). How the groups move apart after the growth is the control
//!   law's, reported as `connectivity-lost`.
//! - `no-group`: at the end of a run, a live sensor is in no tracked target's group.
//! - `session-overdue`: a live sensor has been in one session (electing or growing) for more
//!   than [`SggpConfig::session_rounds`], counted from the later of its start and the deadline
//!   of the changes before the session's (below): a session waits for what those still bring
//!   its donor (docs/protocol.md, "Waiting for what is owed").
//! - `vanished-group`: a live sensor is still in the group of a target that vanished, after
//!   the change's deadline (below).
//! - `sizes-unsettled`: after the last change's deadline, a group of a present target holds a
//!   number of live sensors off its share by more than the sensors that ever went down and
//!   those that ever went over from a pocket, as above (each puts one sensor across the
//!   shares to keep both groups connected, which no protocol can do without on every graph:
//!   docs/protocol.md, "Faults"); judged only when the groups began at their shares: nothing
//!   rebalances a network that starts off them.
//!
//! **Deadlines.** The checker takes each round's change of targets apart into elementary
//! changes as the sensors do. The changes are served one after another: change `c` is over
//! by `deadline(c) = max(epoch(c), deadline(c − 1)) + change_rounds(parts)`
//! ([`SggpConfig::change_rounds`]; `parts` is 1 for a split and the number of remaining
//! targets for a merge). Sessions of different groups may run side by side, so this bound
//! is generous, never tight.

use flock_core::components::UnionFind;
use flock_core::Vec2;
use flock_proto::sggp::change::{changes, TargetSet};
use flock_proto::sggp::pocket::{may_go_over, POCKET_LIMIT};
use flock_proto::sggp::quota::{share_of, shares};
use flock_proto::sggp::{Phase, SessionId, SggpConfig};
use flock_proto::{AgentId, Control, TargetId};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// One violated invariant.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Violation {
    /// The tick.
    pub tick: u64,
    /// Which invariant.
    pub rule: Rule,
    /// What was seen.
    pub detail: String,
}

/// The invariants the checker keeps (in the order of their names, as tables list them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rule {
    /// A split cut its donor apart.
    DonorDisconnected,
    /// A group got more sensors than its share.
    GroupOverfull,
    /// A live sensor tracks no present target.
    NoGroup,
    /// A session gave sensors that only the donor links.
    ReceiverDisconnected,
    /// A sensor stayed in one session beyond the session bound.
    SessionOverdue,
    /// Group sizes off the shares after the last change's deadline.
    SizesUnsettled,
    /// Two seeds acted in one attempt.
    TwoSeeds,
    /// A sensor still in a vanished target's group after the change's deadline.
    VanishedGroup,
}

impl Rule {
    /// The rule's name, as in `summary.json` and the studies' tables.
    pub fn name(self) -> &'static str {
        match self {
            Rule::DonorDisconnected => "donor-disconnected",
            Rule::GroupOverfull => "group-overfull",
            Rule::NoGroup => "no-group",
            Rule::ReceiverDisconnected => "receiver-disconnected",
            Rule::SessionOverdue => "session-overdue",
            Rule::SizesUnsettled => "sizes-unsettled",
            Rule::TwoSeeds => "two-seeds",
            Rule::VanishedGroup => "vanished-group",
        }
    }
}

impl std::fmt::Display for Rule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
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

/// Whether sensors `i` and `j` are neighbours: either within the other's active range, as in
/// the metrics.
fn adjacent(q: &[Vec2], controls: &[Control], i: usize, j: usize) -> bool {
    let range = controls[i].active_range.max(controls[j].active_range);
    (q[i] - q[j]).norm_squared() <= range * range
}

/// Components among `members` ([`adjacent`]), and how many distinct components hold a member
/// for which `counted` holds.
fn linked(q: &[Vec2], controls: &[Control], members: &[usize], counted: impl Fn(usize) -> bool) -> (usize, usize) {
    let mut sets = UnionFind::new(members.len());
    for (a, &i) in members.iter().enumerate() {
        for (b, &j) in members.iter().enumerate().skip(a + 1) {
            if adjacent(q, controls, i, j) {
                sets.union(a, b);
            }
        }
    }
    let roots: BTreeSet<usize> = (0..members.len()).filter(|&a| counted(members[a])).map(|a| sets.find(a)).collect();
    (sets.components(), roots.len())
}

/// Whether sensor `i`, which left group `left`, went over from a pocket of it (docs/protocol.md,
/// "A sensor left alone" and pockets): its component among `left`'s live sensors ([`adjacent`])
/// is small enough ([`may_go_over`], `keep` being the share of `left`), itself included
/// (alone: itself only). Not admitted. The search stops past [`POCKET_LIMIT`] sensors.
fn went_over_from_a_pocket(
    q: &[Vec2],
    controls: &[Control],
    live: &[bool],
    (i, left): (usize, TargetId),
    keep: usize,
) -> bool {
    let of_left = |j: usize| j != i && live.get(j).copied().unwrap_or(false) && controls[j].group == left;
    let neighbours = |k: usize| (0..controls.len()).filter(move |&j| of_left(j) && adjacent(q, controls, k, j));
    may_go_over(pocket_size(i, neighbours), keep)
}

/// The size of sensor `i`'s component on a graph, itself included, where `neighbours(k)` are
/// `k`'s neighbours in it; the search stops past [`POCKET_LIMIT`] sensors (such a component
/// is no pocket).
pub(crate) fn pocket_size<I: IntoIterator<Item = usize>>(i: usize, neighbours: impl Fn(usize) -> I) -> usize {
    let mut pocket = vec![i];
    let mut next = 0;
    while next < pocket.len() && pocket.len() <= POCKET_LIMIT {
        let k = pocket[next];
        next += 1;
        for j in neighbours(k) {
            if !pocket.contains(&j) {
                pocket.push(j);
            }
        }
    }
    pocket.len()
}

/// How many live sensors each group holds.
fn live_sizes(controls: &[Control], live: &[bool]) -> BTreeMap<TargetId, usize> {
    let mut size = BTreeMap::new();
    for (c, _) in controls.iter().zip(live).filter(|&(_, &up)| up) {
        *size.entry(c.group).or_default() += 1;
    }
    size
}

/// What the checker follows of one session while it runs: the donor's live sensors when it began
/// (the sensors that take part), whether they were connected then, and those of them that
/// went down at some point since (a crashed and restarted sensor is a new sensor, somewhere
/// behind, that took no part).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct SessionWatch {
    connected_at_start: bool,
    members: Vec<usize>,
    went_down: BTreeSet<usize>,
    /// How many of the members were in the receiver in the last round that moved one.
    given: usize,
    /// The groups as the growth left them: whether the donor was cut and the sensors given
    /// were apart, in the last round a member changed group (`None`: none yet).
    at_growth_end: Option<(bool, bool)>,
    /// The graph of that round.
    graph: Option<Graph>,
    /// Whether the donor, and the sensors given in the receiver, were whole on the graph of
    /// some round since the session ended: a cut that flocking mended while the session's
    /// sensors lingered.
    mended: Mended,
}

/// Which of a session's groups flocking made whole again since the session ended
/// ([`SessionWatch::mended`]).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct Mended {
    donor: bool,
    receiver: bool,
}

/// Every sensor's position, control and liveness in one round.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Graph {
    q: Vec<Vec2>,
    controls: Vec<Control>,
    live: Vec<bool>,
}

impl SessionWatch {
    fn new(q: &[Vec2], controls: &[Control], live: &[bool], donor: TargetId) -> Self {
        let members: Vec<usize> = (0..controls.len()).filter(|&i| live[i] && controls[i].group == donor).collect();
        let connected_at_start = linked(q, controls, &members, |_| true).0 <= 1;
        Self {
            connected_at_start,
            members,
            went_down: BTreeSet::new(),
            given: 0,
            at_growth_end: None,
            graph: None,
            mended: Mended::default(),
        }
    }

    /// Follows the growth of `session` in one round while it runs: when a member joins the
    /// receiver (or goes back to the donor), the groups are judged as they are now, and the
    /// graph kept (the growth ends with the last round that moves one; how the groups move
    /// apart after it is the control law's, reported as connectivity).
    fn follow(&mut self, q: &[Vec2], controls: &[Control], live: &[bool], session: SessionId) {
        let given = self.given_in(controls, session);
        if given != self.given && self.connected_at_start {
            self.at_growth_end = Some(self.judged(q, controls, live, session));
            self.graph = Some(Graph { q: q.to_vec(), controls: controls.to_vec(), live: live.to_vec() });
        }
        self.given = given;
    }

    /// Follows `session` after it ended, while its sensors linger: a member the growth left
    /// alone that goes over to the other group ([`flock_proto::sggp::Sggp`]'s rejoin) has the
    /// groups judged again on the graph as the growth left it, with every sensor in its group
    /// of now, so that motion since neither mends nor cuts them. An admitted member that
    /// joins the receiver late (it heard its admission late, or touched the receiver only
    /// after the growth's end) joins where it touches the receiver: the given sensors are
    /// apart only if they are so on that graph and on the graph of `q` and `live` of now,
    /// or were already before it came.
    fn follow_ended(&mut self, (q, live): (&[Vec2], &[bool]), controls: &[Control], session: SessionId) {
        let given = self.given_in(controls, session);
        if given == self.given {
            return;
        }
        self.given = given;
        let Some(graph) = &self.graph else { return };
        let now: Vec<Control> =
            graph.controls.iter().zip(controls).map(|(then, now)| Control { group: now.group, ..*then }).collect();
        let was_apart = self.at_growth_end.is_some_and(|(_, apart)| apart);
        let (cut, apart_then) = self.judged(&graph.q, &now, &graph.live, session);
        let apart = was_apart || (apart_then && self.gave_apart(q, controls, live, session));
        self.at_growth_end = Some((cut, apart));
    }

    /// How many of the members are in the receiver of `session`.
    fn given_in(&self, controls: &[Control], session: SessionId) -> usize {
        self.members.iter().filter(|&&i| controls[i].group == session.receiver).count()
    }

    /// Whether the donor is cut (never for a merge, which dissolves it) and whether the
    /// sensors given are apart, on this graph.
    fn judged(&self, q: &[Vec2], controls: &[Control], live: &[bool], session: SessionId) -> (bool, bool) {
        let cut = !session.is_merge() && self.cut(q, controls, live, session);
        (cut, self.gave_apart(q, controls, live, session))
    }

    /// Whether the split cut its donor: the sensors that took part, are up all along and stay
    /// in the donor lie in more components of the donor's live sensors than of the donor's
    /// and the receiver's together. A restarted sensor need not be connected, but it links
    /// those it lies between like any live donor sensor.
    fn cut(&self, q: &[Vec2], controls: &[Control], live: &[bool], session: SessionId) -> bool {
        self.apart_in(q, controls, live, session, session.donor)
    }

    /// Whether the session gave sensors that only the donor links: those of its members that
    /// are up all along and now in the receiver lie in more components of the receiver's live
    /// sensors than of the donor's and the receiver's together.
    fn gave_apart(&self, q: &[Vec2], controls: &[Control], live: &[bool], session: SessionId) -> bool {
        self.apart_in(q, controls, live, session, session.receiver)
    }

    /// Whether the members that are up all along and now in `group` (the session's donor or
    /// receiver) lie in more components of `group`'s live sensors than of the donor's and
    /// the receiver's together.
    fn apart_in(&self, q: &[Vec2], controls: &[Control], live: &[bool], session: SessionId, group: TargetId) -> bool {
        let ours = |i: usize| {
            controls[i].group == group && self.members.binary_search(&i).is_ok() && !self.went_down.contains(&i)
        };
        let live_in = |groups: &[TargetId]| -> Vec<usize> {
            (0..controls.len())
                .filter(|&i| live.get(i).copied().unwrap_or(false) && groups.contains(&controls[i].group))
                .collect()
        };
        let (_, alone) = linked(q, controls, &live_in(&[group]), ours);
        let (_, together) = linked(q, controls, &live_in(&[session.donor, session.receiver]), ours);
        alone > together
    }
}

/// The deadlines of the elementary changes seen so far (module doc, "Deadlines").
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Deadlines {
    /// The targets of the last round seen (`None` before the first).
    targets: Option<TargetSet>,
    /// The vanished targets, with the epoch and the deadline of their change.
    vanished: Vec<(TargetId, u64, u64)>,
    /// Every change's place (tick, step) and deadline, in order.
    over: Vec<((u64, u16), u64)>,
}

impl Deadlines {
    /// Takes in the targets of round `tick`.
    fn observe(&mut self, config: &SggpConfig, tick: u64, targets: TargetSet) {
        let before = *self.targets.get_or_insert(targets);
        for change in changes(tick, before, targets) {
            let deadline = config.change_deadline(self.last(), &change);
            self.over.push((change.key(), deadline));
            if !change.appears() {
                self.vanished.push((change.target, tick, deadline));
            }
        }
        self.targets = Some(targets);
    }

    /// The deadline of the last change (0: none yet).
    fn last(&self) -> u64 {
        self.over.last().map_or(0, |&(_, deadline)| deadline)
    }

    /// The deadline of the changes before the one at `key` (0: none).
    fn before(&self, key: (u64, u16)) -> u64 {
        let i = self.over.partition_point(|&(k, _)| k < key);
        i.checked_sub(1).map_or(0, |i| self.over[i].1)
    }
}

/// The checker's memory between rounds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InvariantChecker {
    config: SggpConfig,
    seeds: BTreeMap<(SessionId, u16), BTreeSet<AgentId>>,
    watches: BTreeMap<SessionId, SessionWatch>,
    /// Sessions that ended, with the tick they ended in: judged [`InvariantChecker::judged_after`]
    /// rounds later, when the sensors their growth left alone have gone over to a group they
    /// reach.
    ending: BTreeMap<SessionId, u64>,
    reported: BTreeSet<(SessionId, Rule)>,
    overfull_reported: BTreeSet<(u64, TargetId)>,
    /// Every sensor's group in the last round seen.
    groups: Vec<TargetId>,
    /// The sensors that went over to their group outside a session, alone or from a small
    /// pocket of the group they left ([`went_over_from_a_pocket`]). Not admitted, so not
    /// counted against a receiver's share.
    alone: BTreeSet<usize>,
    /// Every sensor that ever went over so: each put one sensor across the shares.
    went_over: BTreeSet<usize>,
    deadlines: Deadlines,
    /// Whether the groups were at their shares in the first round (else sizes are not judged).
    began_at_shares: Option<bool>,
    /// Every sensor that was ever down (crashed, restarted or not).
    ever_down: BTreeSet<usize>,
    /// Each sensor's session (electing or growing) and the round it was first seen in it.
    in_session: Vec<Option<(SessionId, u64)>>,
    /// Vanishings (by epoch and target) and deadlines (by tick) already reported.
    late_reported: BTreeSet<(Rule, u64, TargetId)>,
    violations: Vec<Violation>,
}

impl InvariantChecker {
    /// A checker for sensors tuned by `config` (its bounds).
    pub fn new(config: SggpConfig) -> Self {
        Self {
            config,
            seeds: BTreeMap::new(),
            watches: BTreeMap::new(),
            ending: BTreeMap::new(),
            reported: BTreeSet::new(),
            overfull_reported: BTreeSet::new(),
            groups: Vec::new(),
            alone: BTreeSet::new(),
            went_over: BTreeSet::new(),
            deadlines: Deadlines::default(),
            began_at_shares: None,
            ever_down: BTreeSet::new(),
            in_session: Vec::new(),
            late_reported: BTreeSet::new(),
            violations: Vec::new(),
        }
    }

    /// Checks round `tick` of `round`; returns the new violations.
    pub fn check(&mut self, tick: u64, round: &RoundFacts<'_>) -> Vec<Violation> {
        let RoundFacts { sggp, targets, controls, live, .. } = *round;
        let mut new = self.check_sessions(tick, round);
        let is_live = |i: usize| live.get(i).copied().unwrap_or(false);
        self.ever_down.extend((0..controls.len()).filter(|&i| !is_live(i)));
        if sggp {
            self.deadlines.observe(&self.config, tick, TargetSet::of(targets.iter().copied()));
            new.extend(self.check_bounds(tick, round));
        }
        new
    }

    /// The rules of the sessions: seeds, overfull receivers, cut donors and receivers.
    fn check_sessions(&mut self, tick: u64, round: &RoundFacts<'_>) -> Vec<Violation> {
        let RoundFacts { sggp, n, targets, controls, live, positions, open, ended } = *round;
        let mut new = Vec::new();
        let is_live = |i: usize| live.get(i).copied().unwrap_or(false);
        let mut acting: BTreeMap<SessionId, Vec<AgentId>> = BTreeMap::new();
        for (i, c) in controls.iter().enumerate() {
            let (Some(session), true) = (c.sggp.session, c.sggp.seed) else { continue };
            let seeds = self.seeds.entry((session, c.sggp.attempt)).or_default();
            seeds.insert(AgentId::of_index(i));
            let (several, seeds) = (seeds.len() > 1, format!("{seeds:?}"));
            if several && self.reported.insert((session, Rule::TwoSeeds)) {
                new.push(self.violation(
                    tick,
                    Rule::TwoSeeds,
                    format!("{session:?} attempt {}: seeds {seeds}", c.sggp.attempt),
                ));
            }
            if is_live(i) {
                acting.entry(session).or_default().push(AgentId::of_index(i));
            }
        }
        for (session, ids) in acting {
            if ids.len() > 1 && self.reported.insert((session, Rule::TwoSeeds)) {
                new.push(self.violation(tick, Rule::TwoSeeds, format!("{session:?}: live seeds {ids:?} at once")));
            }
        }
        if sggp {
            self.note_moves(positions, controls, live, (n, targets));
            let mut size = live_sizes(controls, live);
            for &i in self.alone.iter().filter(|&&i| is_live(i)) {
                size.entry(controls[i].group).and_modify(|s| *s -= 1);
            }
            // A receiver may hold the share its open sessions' changes give it (the changes
            // after them come one session at a time), never more than the largest of them.
            let mut bound: BTreeMap<TargetId, usize> = BTreeMap::new();
            for s in open {
                let planned = share_of(n, &s.after().ids(), s.receiver).max(share_of(n, targets, s.receiver));
                let b = bound.entry(s.receiver).or_default();
                *b = (*b).max(planned);
            }
            for (target, share) in bound {
                let have = size.get(&target).copied().unwrap_or(0);
                // Reported once per group and number of targets (a share changes with it).
                if have > share && self.overfull_reported.insert((targets.len() as u64, target)) {
                    new.push(self.violation(
                        tick,
                        Rule::GroupOverfull,
                        format!("group {target}: {have} sensors, share {share}"),
                    ));
                }
            }
        }
        for &session in open {
            let watch = self
                .watches
                .entry(session)
                .or_insert_with(|| SessionWatch::new(positions, controls, live, session.donor));
            let down: Vec<usize> = watch.members.iter().copied().filter(|&i| !is_live(i)).collect();
            watch.went_down.extend(down);
            watch.follow(positions, controls, live, session);
        }
        // A split whose receiver's target vanished meanwhile gives its sensors back by the
        // merge rules: its donor is judged by those, not here.
        for &session in ended.iter().filter(|s| targets.contains(&s.receiver)) {
            self.ending.entry(session).or_insert(tick);
        }
        let judged_after = self.judged_after();
        let ending: Vec<(SessionId, u64)> = self.ending.iter().map(|(&s, &t)| (s, t)).collect();
        for (session, ended_at) in ending {
            if let Some(watch) = self.watches.get_mut(&session) {
                // Its last round may add the last member; a sensor left alone moves later.
                match tick == ended_at {
                    true => watch.follow(positions, controls, live, session),
                    false => watch.follow_ended((positions, live), controls, session),
                }
                // Judged on the graph of every round from the end on, this one included.
                let (cut, apart) = watch.at_growth_end.unwrap_or((false, false));
                watch.mended.donor |= cut && !watch.cut(positions, controls, live, session);
                watch.mended.receiver |= apart && !watch.gave_apart(positions, controls, live, session);
            }
            if !targets.contains(&session.receiver) {
                self.ending.remove(&session);
            } else if tick >= ended_at + judged_after {
                new.extend(self.judge(tick, session));
            }
        }
        new
    }

    /// Rounds after a session ended (no live sensor in it any more) by which every one of its
    /// sensors has stopped lingering: `linger_rounds` after it ended the session, again after
    /// a neighbour that seemed behind, and a neighbour's digest may be up to `presence_rounds`
    /// old (its newer beacons lost): under loss a sensor left alone went over up to five
    /// rounds after `linger_rounds` (schedules 1323 and 6631 of the fault study).
    pub fn judged_after(&self) -> u64 {
        self.config.linger_rounds + self.config.presence_rounds
    }

    /// Reports how `session`'s growth left its groups ([`SessionWatch::at_growth_end`]) and
    /// stops following it. A donor the growth left cut, or given sensors it left apart, are not
    /// reported if they were whole on the graph of some round since the session ended
    /// ([`SessionWatch::mended`]): no protocol that knows positions from beacons a few rounds
    /// old can tell a cut that flocking mended from a link just within the range
    /// (docs/protocol.md, "Known limits").
    fn judge(&mut self, tick: u64, session: SessionId) -> Vec<Violation> {
        self.ending.remove(&session);
        let Some(watch) = self.watches.get(&session) else { return Vec::new() };
        let (cut, apart) = watch.at_growth_end.unwrap_or((false, false));
        let mended = watch.mended;
        let mut new = Vec::new();
        if cut && !mended.donor {
            new.push(self.violation(
                tick,
                Rule::DonorDisconnected,
                format!("{session:?}: group {} fell apart", session.donor),
            ));
        }
        if apart && !mended.receiver {
            new.push(self.violation(
                tick,
                Rule::ReceiverDisconnected,
                format!("{session:?}: the sensors given to group {} are apart", session.receiver),
            ));
        }
        new
    }

    /// Judges every session that ended and is still waiting for its sensors to linger, at
    /// `tick` (`None`: at the tick each ended).
    fn judge_ending(&mut self, tick: Option<u64>) -> Vec<Violation> {
        let ending: Vec<(SessionId, u64)> = self.ending.iter().map(|(&s, &t)| (s, t)).collect();
        ending.into_iter().flat_map(|(s, ended_at)| self.judge(tick.unwrap_or(ended_at), s)).collect()
    }

    /// Notes the sensors that changed group since the last round: one that went over from a
    /// pocket joins [`InvariantChecker::alone`], any other leaves it.
    fn note_moves(&mut self, q: &[Vec2], controls: &[Control], live: &[bool], (n, targets): (usize, &[TargetId])) {
        if self.groups.len() != controls.len() {
            self.groups = controls.iter().map(|c| c.group).collect();
        }
        for i in 0..controls.len() {
            let before = self.groups[i];
            if before == controls[i].group {
                continue;
            }
            self.groups[i] = controls[i].group;
            match controls[i].sggp.session.is_none()
                && went_over_from_a_pocket(q, controls, live, (i, before), share_of(n, targets, before))
            {
                true => {
                    self.went_over.insert(i);
                    self.alone.insert(i)
                }
                false => self.alone.remove(&i),
            };
        }
    }

    /// The rules of the bounds: sessions overdue, vanished groups and unsettled sizes after
    /// their deadlines.
    fn check_bounds(&mut self, tick: u64, round: &RoundFacts<'_>) -> Vec<Violation> {
        let RoundFacts { n, targets, controls, live, .. } = *round;
        let is_live = |i: usize| live.get(i).copied().unwrap_or(false);
        let mut new = Vec::new();
        self.in_session.resize(controls.len(), None);
        let bound = self.config.session_rounds();
        for (i, c) in controls.iter().enumerate() {
            let now = match (is_live(i), c.sggp.session) {
                (true, Some(s)) if c.sggp.phase != Phase::Done => Some(s),
                _ => None,
            };
            let since = match (self.in_session[i], now) {
                (Some((s, since)), Some(now)) if s == now => since,
                (_, Some(_)) => tick,
                (_, None) => {
                    self.in_session[i] = None;
                    continue;
                }
            };
            let session = now.expect("in a session");
            self.in_session[i] = Some((session, since));
            // Its bound runs from the later of its start and the earlier changes' deadline: a
            // session waits for what they still bring its donor.
            let from = since.max(self.deadlines.before(session.change_key()));
            if tick.saturating_sub(from) > bound && self.reported.insert((session, Rule::SessionOverdue)) {
                new.push(self.violation(
                    tick,
                    Rule::SessionOverdue,
                    format!("{session:?}: sensor {i} in it since tick {since}, bound {bound} rounds from tick {from}"),
                ));
            }
        }
        let size = live_sizes(controls, live);
        let vanished: Vec<(TargetId, u64)> = self
            .deadlines
            .vanished
            .iter()
            .filter(|&&(t, _, deadline)| tick > deadline && !targets.contains(&t))
            .map(|&(t, epoch, _)| (t, epoch))
            .collect();
        for (t, epoch) in vanished {
            let left = size.get(&t).copied().unwrap_or(0);
            if left > 0 && self.late_reported.insert((Rule::VanishedGroup, epoch, t)) {
                new.push(self.violation(
                    tick,
                    Rule::VanishedGroup,
                    format!("group {t}: {left} live sensors, its target vanished at tick {epoch}"),
                ));
            }
        }
        let at_shares = |down: usize| {
            shares(n, targets).iter().all(|&(t, s)| size.get(&t).copied().unwrap_or(0).abs_diff(s) <= down)
        };
        let began = *self.began_at_shares.get_or_insert_with(|| at_shares(0));
        let last = self.deadlines.last();
        let off = self.ever_down.len() + self.went_over.len();
        let unsettled = began && tick > last && !targets.is_empty() && !at_shares(off);
        if unsettled && self.late_reported.insert((Rule::SizesUnsettled, last, TargetId(0))) {
            let sizes: Vec<(TargetId, usize, usize)> =
                shares(n, targets).into_iter().map(|(t, s)| (t, size.get(&t).copied().unwrap_or(0), s)).collect();
            new.push(self.violation(
                tick,
                Rule::SizesUnsettled,
                format!(
                    "(group, size, share) {sizes:?}, {} sensors ever down, {} went over, deadline tick {last}",
                    self.ever_down.len(),
                    self.went_over.len()
                ),
            ));
        }
        new
    }

    /// What checking every tick of `from..=to` would report when nothing changes in them
    /// any more (the protocol settled before `from`, and `round` stays as it is): the rules of
    /// the bounds at the ticks they would fire, without running those ticks.
    pub fn check_settled(&mut self, from: u64, to: u64, round: &RoundFacts<'_>) -> Vec<Violation> {
        let deadlines = self.deadlines.vanished.iter().map(|&(_, _, d)| d).chain([self.deadlines.last()]);
        let ticks: BTreeSet<u64> = deadlines.map(|d| (d + 1).max(from)).filter(|&t| t <= to).collect();
        ticks.into_iter().flat_map(|tick| self.check_bounds(tick, round)).collect()
    }

    /// The end of the run: every live sensor must be in a tracked target's group.
    pub fn check_end(
        &mut self,
        tick: u64,
        targets: &[TargetId],
        controls: &[Control],
        live: &[bool],
    ) -> Vec<Violation> {
        let mut new = self.judge_ending(Some(tick));
        if targets.is_empty() {
            return new;
        }
        let lost: Vec<AgentId> = (0..controls.len())
            .filter(|&i| live.get(i).copied().unwrap_or(false) && !targets.contains(&controls[i].group))
            .map(AgentId::of_index)
            .collect();
        if !lost.is_empty() {
            new.push(self.violation(tick, Rule::NoGroup, format!("sensors {lost:?} track no present target")));
        }
        new
    }

    fn violation(&mut self, tick: u64, rule: Rule, detail: String) -> Violation {
        let v = Violation { tick, rule, detail };
        self.violations.push(v.clone());
        v
    }

    /// Every violation of the run (the sessions still waiting to be judged judged now, at the
    /// tick they ended).
    pub fn into_violations(mut self) -> Vec<Violation> {
        self.judge_ending(None);
        self.violations
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_proto::sggp::SggpStatus;

    const SPLIT: SessionId = SessionId {
        epoch: 10,
        step: 0,
        part: 0,
        donor: TargetId(1),
        receiver: TargetId(2),
        before: flock_proto::sggp::TargetSet(1 << 1),
    };

    /// A sensor of the five in group 1, active range 6.
    fn line_member() -> Control {
        Control {
            u: Vec2::zeros(),
            desired_distance: 5.0,
            active_range: 6.0,
            group: TargetId(1),
            sggp: SggpStatus::default(),
        }
    }

    /// One round of the split of five sensors at `q` for `checker`, the split still open.
    fn split_round(
        checker: &mut InvariantChecker,
        q: &[Vec2],
        controls: &[Control],
        live: &[bool],
        ended: &[SessionId],
        tick: u64,
    ) {
        round_of(checker, (q, controls, live), &[SPLIT], ended, tick);
    }

    /// One round of five sensors at `q` for `checker`, with the sessions `open` and `ended`.
    fn round_of(
        checker: &mut InvariantChecker,
        (q, controls, live): (&[Vec2], &[Control], &[bool]),
        open: &[SessionId],
        ended: &[SessionId],
        tick: u64,
    ) {
        let facts = RoundFacts {
            sggp: true,
            n: 5,
            targets: &[TargetId(1), TargetId(2)],
            controls,
            live,
            positions: q,
            open,
            ended,
        };
        checker.check(tick, &facts);
    }

    /// The rules the checker reports over a split of a line of five sensors 5 apart (active
    /// range 6: neighbours only), all of group 1, through three rounds: the split begins with
    /// everyone live, in the second round the sensors `down` are not, in the third the split
    /// ends with `given` in group 2 and the sensors `dead` not live.
    fn split(given: &[usize], down: &[usize], dead: &[usize]) -> Vec<Rule> {
        let line: Vec<Vec2> = (0..5).map(|i| Vec2::new(5.0 * i as f64, 0.0)).collect();
        split_at(&line, given, down, dead)
    }

    /// [`split`] with the five sensors at `q`.
    fn split_at(q: &[Vec2], given: &[usize], down: &[usize], dead: &[usize]) -> Vec<Rule> {
        let mut controls = vec![line_member(); 5];
        let mut checker = InvariantChecker::new(SggpConfig::for_network(5));
        let live = |off: &[usize]| -> Vec<bool> { (0..5).map(|i| !off.contains(&i)).collect() };
        let round = |controls: &[Control], live: &[bool], ended: &[SessionId], checker: &mut InvariantChecker, tick| {
            split_round(checker, q, controls, live, ended, tick)
        };
        round(&controls, &live(&[]), &[], &mut checker, 10);
        round(&controls, &live(down), &[], &mut checker, 11);
        for &i in given {
            controls[i].group = TargetId(2);
        }
        round(&controls, &live(dead), &[SPLIT], &mut checker, 12);
        checker.into_violations().into_iter().map(|v| v.rule).collect()
    }

    #[test]
    fn a_split_that_gives_sensors_only_the_donor_links_starts_the_receiver_apart() {
        assert_eq!(split(&[3, 4], &[], &[]), Vec::<Rule>::new());
        // 2 and 4 are linked only through the donor's 3.
        assert_eq!(split(&[2, 4], &[], &[]), vec![Rule::DonorDisconnected, Rule::ReceiverDisconnected]);
        assert_eq!(split(&[0, 4], &[], &[]), vec![Rule::ReceiverDisconnected]);
        // A crash that cuts the line is no fault of the split.
        assert!(split(&[0, 4], &[2], &[2]).is_empty());
    }

    /// The groups are judged as the growth leaves them (the last round a sensor joined), not
    /// as motion moves them afterwards: on the line, 3 and 4 are given; in the round after,
    /// before the session ends, sensor `after.0` moves to `after.1`.
    fn judged_at_growth_end(given: &[usize], after: (usize, Vec2)) -> Vec<Rule> {
        let mut q: Vec<Vec2> = (0..5).map(|i| Vec2::new(5.0 * i as f64, 0.0)).collect();
        let mut controls = vec![line_member(); 5];
        let mut checker = InvariantChecker::new(SggpConfig::for_network(5));
        let live = vec![true; 5];
        let mut round = |q: &[Vec2], controls: &[Control], ended: &[SessionId], tick| {
            split_round(&mut checker, q, controls, &live, ended, tick)
        };
        round(&q, &controls, &[], 10);
        for &i in given {
            controls[i].group = TargetId(2);
        }
        round(&q, &controls, &[], 11);
        q[after.0] = after.1;
        round(&q, &controls, &[SPLIT], 12);
        checker.into_violations().into_iter().map(|v| v.rule).collect()
    }

    /// On the line, 3 and 4 are given and the session ends; while its sensors linger, sensor 0
    /// moves to `to` and joins the receiver late (it heard its admission late), then the
    /// lingering ends.
    fn late_join(to: Vec2) -> Vec<Rule> {
        let mut q: Vec<Vec2> = (0..5).map(|i| Vec2::new(5.0 * i as f64, 0.0)).collect();
        let mut controls = vec![line_member(); 5];
        let mut checker = InvariantChecker::new(SggpConfig::for_network(5));
        let live = vec![true; 5];
        split_round(&mut checker, &q, &controls, &live, &[], 10);
        controls[3].group = TargetId(2);
        controls[4].group = TargetId(2);
        split_round(&mut checker, &q, &controls, &live, &[SPLIT], 11);
        q[0] = to;
        controls[0].group = TargetId(2);
        let judged = InvariantChecker::new(SggpConfig::for_network(5)).judged_after();
        // The session is over: no sensor is in it any more.
        for tick in 12..=12 + judged {
            round_of(&mut checker, (&q, &controls, &live), &[], &[], tick);
        }
        checker.into_violations().into_iter().map(|v| v.rule).collect()
    }

    #[test]
    fn a_late_join_is_judged_where_the_sensor_joins() {
        // 0 joins beside 4: the receiver stays in one piece.
        assert!(late_join(Vec2::new(25.0, 0.0)).is_empty());
        // 0 joins where it was, linked to 3 and 4 only through the donor.
        assert_eq!(late_join(Vec2::new(0.0, 0.0)), vec![Rule::ReceiverDisconnected]);
    }

    #[test]
    fn connectivity_is_judged_when_the_growth_ends_not_after_the_groups_moved() {
        // 4 lags behind 3 after the growth: the control law's doing, not the split's.
        assert!(judged_at_growth_end(&[3, 4], (4, Vec2::new(40.0, 0.0))).is_empty());
        // 0 and 4 given apart; 0 moving beside the donor's 1 afterwards does not change that.
        assert_eq!(judged_at_growth_end(&[0, 4], (0, Vec2::new(0.0, 3.0))), vec![Rule::ReceiverDisconnected]);
    }

    /// The line's split gives 2 and 3 and ends in tick 12, leaving 4 alone in the donor; then
    /// `rejoin`: in that tick (if any) sensor 4 goes over to the receiver, by then at
    /// `moved_to`. The rules reported by tick 100.
    fn left_alone(rejoin: Option<u64>, moved_to: Vec2) -> Vec<(u64, Rule)> {
        left_alone_on(rejoin, &|_| moved_to)
    }

    /// [`left_alone`] with sensor 4 at `path(tick)` after tick 12.
    fn left_alone_on(rejoin: Option<u64>, path: &dyn Fn(u64) -> Vec2) -> Vec<(u64, Rule)> {
        let mut q: Vec<Vec2> = (0..5).map(|i| Vec2::new(5.0 * i as f64, 0.0)).collect();
        let mut controls = vec![line_member(); 5];
        let mut checker = InvariantChecker::new(SggpConfig::for_network(5));
        let live = vec![true; 5];
        for tick in 10..100 {
            if tick == 11 {
                controls[2].group = TargetId(2);
                controls[3].group = TargetId(2);
            }
            if tick > 12 {
                q[4] = path(tick);
            }
            if Some(tick) == rejoin {
                controls[4].group = TargetId(2);
            }
            let facts = RoundFacts {
                sggp: true,
                n: 5,
                targets: &[TargetId(1), TargetId(2)],
                controls: &controls,
                live: &live,
                positions: &q,
                open: if tick <= 11 { &[SPLIT] } else { &[] },
                ended: if tick == 12 { &[SPLIT] } else { &[] },
            };
            checker.check_sessions(tick, &facts);
        }
        checker.into_violations().into_iter().map(|v| (v.tick, v.rule)).collect()
    }

    #[test]
    fn a_sensor_left_alone_that_rejoins_while_its_session_lingers_mends_the_cut() {
        let there = Vec2::new(20.0, 0.0);
        // Reported `linger_rounds` (50) and `presence_rounds` (12) after the session ended.
        assert_eq!(left_alone(None, there), vec![(74, Rule::DonorDisconnected)]);
        assert!(left_alone(Some(40), there).is_empty());
        // A few rounds after `linger_rounds`: a neighbour's stale digest kept it lingering.
        assert!(left_alone(Some(66), there).is_empty());
        // Judged on the graph the growth left: 4 flew off meanwhile, yet its move mends the cut.
        assert!(left_alone(Some(40), Vec2::new(90.0, 0.0)).is_empty());
        // Too late: the cut was reported.
        assert_eq!(left_alone(Some(80), there), vec![(74, Rule::DonorDisconnected)]);
    }

    #[test]
    fn a_cut_that_flocking_mends_before_the_session_stops_lingering_is_not_reported() {
        // 4 drifts back within the range of 1 (at x = 5) while the session lingers.
        assert!(left_alone(None, Vec2::new(8.0, 3.0)).is_empty());
        // Within the range of the given 3 only: still cut off from the donor.
        assert_eq!(left_alone(None, Vec2::new(15.0, 4.0)), vec![(74, Rule::DonorDisconnected)]);
        // Back within the range of 1 from tick 50 to 65, then off again: mended while the
        // session lingered, whatever the round it is judged in.
        let (back, off) = (Vec2::new(8.0, 3.0), Vec2::new(15.0, 4.0));
        assert!(left_alone_on(None, &|t| if (50..65).contains(&t) { back } else { off }).is_empty());
    }

    /// On the line, 0 and 4 are given apart (linked only through the donor) and the session
    /// ends in tick 12; sensor 0 is at `path(tick)` from then on. The rules reported by tick 100.
    fn given_apart_on(path: &dyn Fn(u64) -> Vec2) -> Vec<(u64, Rule)> {
        let mut q: Vec<Vec2> = (0..5).map(|i| Vec2::new(5.0 * i as f64, 0.0)).collect();
        let mut controls = vec![line_member(); 5];
        let mut checker = InvariantChecker::new(SggpConfig::for_network(5));
        let live = vec![true; 5];
        split_round(&mut checker, &q, &controls, &live, &[], 10);
        controls[0].group = TargetId(2);
        controls[4].group = TargetId(2);
        split_round(&mut checker, &q, &controls, &live, &[], 11);
        for tick in 12..100 {
            q[0] = path(tick);
            let ended: &[SessionId] = if tick == 12 { &[SPLIT] } else { &[] };
            round_of(&mut checker, (&q, &controls, &live), &[], ended, tick);
        }
        checker.into_violations().into_iter().map(|v| (v.tick, v.rule)).collect()
    }

    #[test]
    fn given_sensors_that_flocking_brings_together_while_the_session_lingers_are_not_apart() {
        // Off: beside the donor's 1 only.
        let (beside, off) = (Vec2::new(25.0, 0.0), Vec2::new(0.0, 3.0));
        // 0 stays off: reported `linger_rounds` (50) and `presence_rounds` (12) after the end.
        assert_eq!(given_apart_on(&|_| off), vec![(74, Rule::ReceiverDisconnected)]);
        // 0 drifts beside 4 for a few rounds while the session lingers, then off again.
        assert!(given_apart_on(&|t| if (40..45).contains(&t) { beside } else { off }).is_empty());
        // Beside 4 only after the judgement: too late.
        assert_eq!(given_apart_on(&|t| if t >= 80 { beside } else { off }), vec![(74, Rule::ReceiverDisconnected)]);
    }

    /// The line's split admits 3 and 4 (the share of group 2 of five sensors: two), then
    /// sensor 2 goes over to group 2 as well, outside a session, at `x` (its neighbour 1 of
    /// group 1 within the active range 6 when `x` ≤ 11). The rules reported.
    fn goes_over(x: f64) -> Vec<Rule> {
        let mut q: Vec<Vec2> = (0..5).map(|i| Vec2::new(5.0 * i as f64, 0.0)).collect();
        let mut controls = vec![line_member(); 5];
        let mut checker = InvariantChecker::new(SggpConfig::for_network(5));
        let live = [true; 5];
        for tick in 10..14 {
            if tick == 11 {
                // Admitted in the session.
                for i in [3, 4] {
                    controls[i].group = TargetId(2);
                    controls[i].sggp =
                        SggpStatus { session: Some(SPLIT), phase: Phase::Growing, ..SggpStatus::default() };
                }
            }
            if tick == 12 {
                q[2] = Vec2::new(x, 0.0);
                controls[2].group = TargetId(2);
            }
            split_round(&mut checker, &q, &controls, &live, &[], tick);
        }
        checker.into_violations().into_iter().map(|v| v.rule).collect()
    }

    #[test]
    fn a_sensor_that_went_over_alone_is_not_counted_against_the_share() {
        assert_eq!(goes_over(10.0), vec![Rule::GroupOverfull]);
        assert!(goes_over(11.5).is_empty());
    }

    /// Ten sensors 5 apart, shares 5 and 5: the split admits 5–9 (x = 50–70); group 1 keeps
    /// 0–4, of which those of `pocket` lie apart at x = 45, 40, … (the rest from 0). Then the
    /// pocket's sensors go over to group 2 outside a session, one a round, while the split is
    /// still open elsewhere. The rules reported.
    fn pocket_goes_over(pocket: &[usize]) -> Vec<Rule> {
        let x = |i: usize| if i < 5 { 5.0 * i as f64 } else { 5.0 * i as f64 + 25.0 };
        let mut q: Vec<Vec2> = (0..10).map(|i| Vec2::new(x(i), 0.0)).collect();
        for (k, &i) in pocket.iter().enumerate() {
            q[i] = Vec2::new(45.0 - 5.0 * k as f64, 0.0);
        }
        let mut controls = vec![line_member(); 10];
        let mut checker = InvariantChecker::new(SggpConfig::for_network(10));
        let live = [true; 10];
        for tick in 10..(12 + pocket.len() as u64) {
            if tick == 11 {
                for c in &mut controls[5..] {
                    c.group = TargetId(2);
                    c.sggp = SggpStatus { session: Some(SPLIT), phase: Phase::Growing, ..SggpStatus::default() };
                }
            }
            if let Some(&i) = tick.checked_sub(12).and_then(|k| pocket.get(k as usize)) {
                controls[i].group = TargetId(2);
            }
            let facts = RoundFacts {
                sggp: true,
                n: 10,
                targets: &[TargetId(1), TargetId(2)],
                controls: &controls,
                live: &live,
                positions: &q,
                open: &[SPLIT],
                ended: &[],
            };
            checker.check_sessions(tick, &facts);
        }
        checker.into_violations().into_iter().map(|v| v.rule).collect()
    }

    #[test]
    fn a_pocket_that_goes_over_is_not_counted_against_the_share_unless_it_is_large() {
        // Two of the five group 1 keeps: less than half of it, not admitted.
        assert!(pocket_goes_over(&[4, 3]).is_empty());
        // Three: as many as could be the part of the donor that holds it.
        assert_eq!(pocket_goes_over(&[4, 3, 2]), vec![Rule::GroupOverfull]);
    }

    #[test]
    fn a_split_that_gives_the_donors_bridge_cuts_it() {
        assert_eq!(split(&[2], &[], &[]), vec![Rule::DonorDisconnected]);
        assert!(split(&[4], &[], &[]).is_empty());
        assert!(split(&[3, 4], &[], &[]).is_empty());
    }

    #[test]
    fn a_crashed_bridge_is_no_fault_of_the_split() {
        assert!(split(&[], &[2], &[2]).is_empty());
        assert!(split(&[4], &[2], &[2]).is_empty());
    }

    #[test]
    fn a_restarted_sensor_took_no_part_in_the_split() {
        // Sensor 4 restarts: it is behind the given sensor 3, but it is a new sensor.
        assert!(split(&[3], &[4], &[]).is_empty());
        // Up all along, it would be cut off by the split.
        assert_eq!(split(&[3], &[], &[]), vec![Rule::DonorDisconnected]);
    }

    #[test]
    fn a_restarted_sensor_links_the_donor_like_any_live_donor_sensor() {
        // 0 hangs off 1; 1, 2, 3, 4 form a ring. Sensor 4 goes; 3 then reaches 1 through 2.
        let q = [(0.0, 0.0), (5.0, 0.0), (10.0, 0.0), (10.0, 5.0), (5.0, 5.0)].map(|(x, y)| Vec2::new(x, y));
        assert!(split_at(&q, &[4], &[], &[]).is_empty());
        // 2 restarted: it still links 3 to 1.
        assert!(split_at(&q, &[4], &[2], &[]).is_empty());
        // 2 crashed for good: 3 hangs on the given 4 alone, so giving 4 took its last link.
        assert_eq!(split_at(&q, &[4], &[2], &[2]), vec![Rule::DonorDisconnected]);
        // Giving 1 cuts 0 off.
        assert_eq!(split_at(&q, &[1], &[], &[]), vec![Rule::DonorDisconnected]);
    }

    /// Bounds of the rule tests: a sensor in one session at most 40 rounds, a change over 45
    /// rounds after the end of the one before.
    fn quick() -> SggpConfig {
        SggpConfig { attempt_rounds: 10, linger_rounds: 5, ..SggpConfig::for_network(5) }
    }

    /// One round of the five sensors of the line: the targets, each sensor's group and
    /// whether it lives, and which sensors elect in `SPLIT`.
    struct Frame {
        targets: Vec<u32>,
        groups: [u32; 5],
        live: [bool; 5],
        electing: Vec<usize>,
    }

    /// The rules reported, with their ticks, over ticks `0..ticks` of `frame(tick)`.
    fn bounds(ticks: u64, frame: impl Fn(u64) -> Frame) -> Vec<(u64, Rule)> {
        let line: Vec<Vec2> = (0..5).map(|i| Vec2::new(5.0 * i as f64, 0.0)).collect();
        let mut checker = InvariantChecker::new(quick());
        for tick in 0..ticks {
            let f = frame(tick);
            let targets: Vec<TargetId> = f.targets.iter().map(|&t| TargetId(t)).collect();
            let controls: Vec<Control> = (0..5)
                .map(|i| Control {
                    u: Vec2::zeros(),
                    desired_distance: 5.0,
                    active_range: 6.0,
                    group: TargetId(f.groups[i]),
                    sggp: match f.electing.contains(&i) {
                        true => SggpStatus { session: Some(SPLIT), phase: Phase::Electing, ..SggpStatus::default() },
                        false => SggpStatus::default(),
                    },
                })
                .collect();
            let facts = RoundFacts {
                sggp: true,
                n: 5,
                targets: &targets,
                controls: &controls,
                live: &f.live,
                positions: &line,
                open: &[],
                ended: &[],
            };
            checker.check(tick, &facts);
        }
        checker.into_violations().into_iter().map(|v| (v.tick, v.rule)).collect()
    }

    fn frame(targets: &[u32], groups: [u32; 5]) -> Frame {
        Frame { targets: targets.to_vec(), groups, live: [true; 5], electing: Vec::new() }
    }

    #[test]
    fn a_sensor_in_one_session_beyond_the_bound_is_overdue() {
        let electing = |from: u64, until: u64| {
            move |tick: u64| Frame {
                electing: if (from..until).contains(&tick) { vec![2] } else { Vec::new() },
                ..frame(&[1], [1; 5])
            }
        };
        // Bound 45: in the session for rounds 5..=50 is 45 rounds after the first.
        assert!(bounds(60, electing(5, 51)).is_empty());
        assert_eq!(bounds(60, electing(5, 52)), vec![(51, Rule::SessionOverdue)]);
        // Out of the session in between: the count starts again.
        let twice = |tick: u64| Frame {
            electing: if (5..30).contains(&tick) || (31..60).contains(&tick) { vec![2] } else { Vec::new() },
            ..frame(&[1], [1; 5])
        };
        assert!(bounds(60, twice).is_empty());
        // A sensor that is down is in no session.
        let down = |tick: u64| Frame {
            live: if tick == 30 { [true, true, false, true, true] } else { [true; 5] },
            ..electing(5, 60)(tick)
        };
        assert!(bounds(60, down).is_empty());
    }

    #[test]
    fn a_session_waiting_for_an_earlier_change_is_bound_from_its_deadline() {
        // Target 2 appears at tick 3 (its change over by 3 + 50 = 53); the sensor elects in a
        // session of tick 10's change from tick 5: its bound runs from 53, to tick 98.
        let electing = |until: u64| {
            move |tick: u64| Frame {
                electing: if (5..until).contains(&tick) { vec![2] } else { Vec::new() },
                ..frame(if tick < 3 { &[1] } else { &[1, 2] }, [1; 5])
            }
        };
        let overdue = |until: u64| {
            bounds(120, electing(until))
                .into_iter()
                .filter(|&(_, rule)| rule == Rule::SessionOverdue)
                .collect::<Vec<_>>()
        };
        assert!(overdue(99).is_empty());
        assert_eq!(overdue(100), vec![(99, Rule::SessionOverdue)]);
    }

    #[test]
    fn sensors_left_in_a_vanished_group_after_the_deadline_break_the_rule() {
        // Target 2 vanishes at tick 10: the merge is over by 10 + 50 = 60.
        let merge = |moved_at: u64| {
            move |tick: u64| match tick {
                0..10 => frame(&[1, 2], [1, 1, 1, 2, 2]),
                _ if tick < moved_at => frame(&[1], [1, 1, 1, 2, 2]),
                _ => frame(&[1], [1; 5]),
            }
        };
        assert!(bounds(80, merge(61)).is_empty());
        assert_eq!(bounds(80, merge(62)), vec![(61, Rule::VanishedGroup), (61, Rule::SizesUnsettled)]);
        // A dead sensor of the vanished group is not left in it.
        let dead = |tick: u64| Frame {
            live: if tick >= 20 { [true, true, true, false, false] } else { [true; 5] },
            ..merge(80)(tick)
        };
        assert!(bounds(80, dead).is_empty());
    }

    #[test]
    fn sizes_off_the_shares_after_the_last_deadline_are_unsettled() {
        // Target 2 appears at tick 10 (share 2 of 5), target 3 at 11 (shares 2, 2, 1):
        // over by 11 + 50 = 61 at the latest, one change after the other: 10 + 50 + 50 = 110.
        let splits = |groups: [u32; 5], at: u64| {
            move |tick: u64| match tick {
                0..10 => frame(&[1], [1; 5]),
                10 => frame(&[1, 2], [1; 5]),
                _ if tick < at => frame(&[1, 2, 3], [1; 5]),
                _ => frame(&[1, 2, 3], groups),
            }
        };
        assert!(bounds(120, splits([1, 1, 2, 2, 3], 111)).is_empty());
        assert_eq!(bounds(120, splits([1, 1, 2, 2, 3], 112)), vec![(111, Rule::SizesUnsettled)]);
        assert_eq!(bounds(120, splits([1, 1, 1, 2, 3], 50)), vec![(111, Rule::SizesUnsettled)]);
        // Off by one with one sensor down at some point: within the crashed.
        let crashed = |tick: u64| Frame {
            live: if tick == 60 { [true, true, true, true, false] } else { [true; 5] },
            ..splits([1, 1, 1, 2, 3], 50)(tick)
        };
        assert!(bounds(120, crashed).is_empty());
        // Groups that start off the shares are not judged: nothing rebalances them.
        assert!(bounds(120, |_| frame(&[1, 2], [1, 1, 1, 1, 2])).is_empty());
    }

    /// A sensor that goes over outside a session from a pocket of its group (here alone: its
    /// neighbours on the line are of the other group) puts one sensor across the shares, which
    /// the rule allows; one that leaves its group's main part does not.
    #[test]
    fn a_sensor_that_went_over_alone_counts_like_one_down() {
        // Shares 3 and 2; at the shares from tick 30, then sensor `mover` changes group at 70.
        let moved = |groups: [u32; 5]| {
            move |tick: u64| match tick {
                0..10 => frame(&[1], [1; 5]),
                10..30 => frame(&[1, 2], [1; 5]),
                30..70 => frame(&[1, 2], [1, 2, 1, 1, 2]),
                _ => frame(&[1, 2], groups),
            }
        };
        // Sensor 0 of group 1, between the line's end and sensor 1 of group 2: alone.
        assert!(bounds(120, moved([2, 2, 1, 1, 2])).is_empty());
        // Sensor 3 of group 1 beside sensor 2 of group 1: the main part, not a pocket.
        assert_eq!(bounds(120, moved([1, 2, 1, 2, 2])), vec![(70, Rule::SizesUnsettled)]);
    }
}
