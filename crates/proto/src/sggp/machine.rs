//! [`Sggp`]: one sensor's side of the seed growing graph partition, driven only by its
//! observation (its position and the targets), what its neighbours' beacons say (their group
//! and digest), the addressed messages it received, and its own round counter. This file holds
//! its state and its whole public surface; the stages of a session are in `electing.rs`,
//! `growing.rs` and `lingering.rs`.

use crate::envelope::{Body, Destination, Envelope};
use crate::sggp::border::{candidacy, is_border, links_its_neighbours};
use crate::sggp::change::{changes, Change, TargetSet};
use crate::sggp::digest::{heard_bit, Digest, Phase, SessionId};
use crate::sggp::election::Election;
use crate::sggp::messages::{Grow, ProtocolMessage};
use crate::sggp::owed::NOT_OWED;
use crate::sggp::plan::{plan, remainder, start, Start};
use crate::sggp::pocket::Pocket;
use crate::sggp::progress::{key_of, Progress, SessionKey};
use crate::sggp::session::{Session, Stage};
use crate::sggp::tally::Arrival;
use crate::sggp::timers::{Timer, Timers};
use crate::sggp::{Peer, SggpConfig, SggpStatus};
use crate::{AgentId, SensedTarget, TargetId};
use flock_core::Vec2;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};

/// What the sensor knows this round, as the protocol needs it.
#[derive(Debug, Clone, Copy)]
pub struct SggpInput<'a> {
    /// The sensor's round (world tick).
    pub round: u64,
    /// Its position.
    pub q: Vec2,
    /// Its active range `r_i` (two of its neighbours this close hear each other).
    pub range: f64,
    /// The targets it senses, by id.
    pub targets: &'a [SensedTarget],
    /// The neighbours it hears (in radio range, heard lately), by id; [`Peer::near`] marks
    /// those within its active range, its neighbours in the paper's sense.
    pub peers: &'a [Peer<'a>],
}

/// One sensor's SGGP state.
///
/// A round, in order (what [`Sggp::step`] does):
/// 1. [`Sggp::handle_observation`]: a target event starts a session; a restarted sensor
///    adopts a group; a newer session a neighbour is in is joined.
/// 2. [`Sggp::handle_message`] for every protocol message received.
/// 3. [`Sggp::handle_round`]: the session acts on its neighbours' digests and on its timers
///    (electing, growing, or, once done, telling so: lingering).
/// 4. [`Sggp::poll_transmit`] until `None`: the messages to send; [`Sggp::digest`]: what the
///    beacon tells; [`Sggp::group`] and [`Sggp::status`]: what the control reports.
///
/// [`Sggp::poll_timeout`] says in which round the next timer runs out.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sggp {
    pub(super) me: AgentId,
    pub(super) config: SggpConfig,
    pub(super) group: TargetId,
    /// Target ids of the last observation (`None` before the first).
    targets: Option<Vec<TargetId>>,
    /// Every target it has sensed, where it was last sensed (a session towards a target that
    /// vanished meanwhile still elects by the distance to it).
    seen: Vec<SensedTarget>,
    /// The elementary target changes it observed, in order.
    pub(super) history: Vec<Change>,
    /// The newest change (tick, step) it has dealt with in its group: the changes after it
    /// are still to come, one session at a time.
    handled: Option<(u64, u16)>,
    /// The change at which the sensor came into its group (admitted in a session, the
    /// remainder of a merge, or the switch of a group that dissolved into one other); `None`:
    /// in it from the start, or since a restart. It passes the waves and counts of its group's
    /// sessions of earlier changes on ([`Sggp::pass_on`]).
    /// With the group it came from: its counts tell by which session it came
    /// ([`crate::sggp::tally::Tally::came_by`]).
    pub(super) came_in: Option<Arrival>,
    /// After a restart, the first change it can know of (the round after the one it began
    /// in): its group's changes before it are unknown to it, and its own wait for them
    /// ([`Sggp::group_behind`]).
    knows_from: Option<(u64, u16)>,
    /// Its group as of the end of a round and the round it came into it: a sensor that came
    /// into the group of a vanished target after the vanishing may find that merge already
    /// run ([`Sggp::came_late`]).
    joined: (TargetId, u64),
    /// Whether the sensor began after the run's first round (a restart): it takes the group
    /// of its nearest neighbour once it hears one (the donor instead, if that group is
    /// receiving in a session).
    adopt_group: bool,
    pub(super) session: Option<Box<Session>>,
    /// The newest session this sensor saw done.
    pub(super) finished: Option<Finished>,
    /// The session and attempt this sensor won as seed in the current round, if any.
    pub(super) won: Option<(SessionId, u16)>,
    pub(super) timers: Timers,
    /// How far it knows the groups have come through their sessions, told in its beacon
    /// ([`crate::sggp::progress`]).
    pub(super) progress: Progress,
    /// The round it learnt each group's newest news of [`Sggp::progress`]: a seed waits for
    /// its count to take in what that session brought (`Sggp::brought`).
    pub(super) progress_learnt: BTreeMap<TargetId, u64>,
    /// Messages to send, in order.
    transmits: VecDeque<Envelope>,
}

/// The newest session a sensor saw done.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Finished {
    /// The session.
    pub id: SessionId,
    /// Its attempt that ended.
    pub attempt: u16,
    /// The admission of the won attempt, if this sensor grew in it: while it lingers it tells
    /// admitted neighbours still in the donor, which join even after their session ended.
    pub admission: Option<Grow>,
    /// Whether its election ran out ([`Digest::ran_out`]).
    pub ran_out: bool,
    /// In a merge, the next part, begun once the sensor has handed over ([`Sggp::handed_over`]).
    pub next: Option<SessionId>,
    /// The seed and the anchor of the session as this sensor knew them: each stays in the
    /// group it starts, whatever its neighbours ([`Sggp::rejoin`]).
    pub ends: [Option<AgentId>; 2],
    /// Whether the session left the sensor alone: no near neighbour of its group, some of the
    /// other ([`Sggp::rejoin`]).
    pub alone_at_end: bool,
    /// A sensor of a split's receiver: whether, by the pockets its near donor neighbours last
    /// told while it lingered, one of them is in the donor's main part (its pocket is not one
    /// that goes over), so that going back it would not swap with a donor sensor left alone
    /// ([`Sggp::rejoin`]).
    pub beside_donor: bool,
    /// What the donor keeps ([`crate::sggp::plan::SessionPlan::keep`]): a pocket of less than
    /// half of it may go over ([`Sggp::rejoin`]).
    pub keep: usize,
    /// While it lingers as a donor sensor of the split, the donor sensors it reaches, as of
    /// its last round.
    pub pocket: Option<Pocket>,
    /// Whether its pocket has been cut off from the donor in every round it lingered so far in
    /// which the pocket was whole (a pocket the growth left, not one that motion made since):
    /// it then goes over to the receiver when it stops lingering ([`Sggp::rejoin`]); `None`
    /// before the first such round. A pocket is whole once every near donor neighbour of the
    /// session tells its own: the growth's sensors end the session a few rounds apart, and
    /// judged before, a sensor that ended first saw itself alone, touching nothing, and stayed
    /// when the three others of its pocket went over (120 sensors under 8 % loss, fault
    /// schedule 7377841098408994).
    pub in_pocket: Option<bool>,
    /// Whether it left the session's receiver at a later change (its target vanished and the
    /// group dissolved into another, perhaps back into the donor): the session's admission no
    /// longer concerns it ([`Sggp::hear_late`]).
    pub left: bool,
}

impl Sggp {
    /// A sensor of group `group` that has heard nothing yet.
    pub fn new(me: AgentId, group: TargetId, config: SggpConfig) -> Self {
        Self {
            me,
            config,
            group,
            targets: None,
            seen: Vec::new(),
            history: Vec::new(),
            handled: None,
            came_in: None,
            knows_from: None,
            joined: (group, 0),
            adopt_group: false,
            session: None,
            finished: None,
            won: None,
            timers: Timers::default(),
            progress: Progress::default(),
            progress_learnt: BTreeMap::new(),
            transmits: VecDeque::new(),
        }
    }

    /// The group (target) this sensor belongs to.
    pub fn group(&self) -> TargetId {
        self.group
    }

    /// The target this sensor heads for (the control law's navigation term): its group's,
    /// except that a donor sensor admitted into a receiver it does not touch yet heads for
    /// the receiver's target. Admitted sensors join only once they touch the receiver, and
    /// the receiver heads for its own target as soon as its first sensors join: tracking
    /// the donor's target, the others would wait for a receiver that has flown off.
    pub fn heading(&self) -> TargetId {
        let admits_me = |grow: &Grow| grow.admitted.binary_search(&self.me).is_ok();
        let admitted_in = match (&self.session, &self.finished) {
            (Some(s), _) => s.growth().filter(|g| !s.joined && admits_me(&g.message)).map(|_| s.id),
            (None, Some(f)) => f.admission.as_ref().filter(|g| !f.left && admits_me(g)).map(|_| f.id),
            (None, None) => None,
        };
        match admitted_in {
            Some(id) if self.group == id.donor => id.receiver,
            _ => self.group,
        }
    }

    /// Moves the sensor to `group` (the partition baseline's assignment, from outside).
    pub fn assign(&mut self, group: TargetId) {
        self.group = group;
        self.came_in = None;
        self.drop_session();
    }

    /// Comes into `group` from its own at the change `change`: admitted by a session, as a
    /// merge's remainder, or as its group dissolves into one other.
    pub(super) fn came_into(&mut self, group: TargetId, change: (u64, u16)) {
        self.came_in = Some((change, self.group));
        self.group = group;
    }

    /// The change at which it came into its group ([`Sggp::came_in`]), if it did.
    pub(super) fn came_in_at(&self) -> Option<(u64, u16)> {
        self.came_in.map(|(change, _)| change)
    }

    /// What the runtime's checker reads of this sensor.
    pub fn status(&self) -> SggpStatus {
        match (&self.session, self.won) {
            (Some(s), _) => {
                SggpStatus { session: Some(s.id), attempt: s.attempt, phase: s.stage.phase(), seed: s.is_seed() }
            }
            (None, Some((id, attempt))) => SggpStatus { session: Some(id), attempt, phase: Phase::Done, seed: true },
            (None, None) => SggpStatus::default(),
        }
    }

    /// How far it knows the groups have come through their sessions, for its beacon; `None`
    /// while it knows nothing.
    pub fn progress(&self) -> Option<Progress> {
        (!self.progress.is_empty()).then_some(self.progress)
    }

    /// Takes in that a sensor of `group` finished its session at `key` (itself, or the news of
    /// a neighbour's beacon) in `round`.
    pub(super) fn learn_progress(&mut self, group: TargetId, key: SessionKey, round: u64) {
        if self.progress.record(group, key) {
            self.progress_learnt.insert(group, round);
        }
        self.progress_learnt.retain(|g, _| self.progress.of(*g).is_some());
    }

    /// The digest this sensor's beacon carries this round: its session's, or, while it
    /// lingers, that its last session is done.
    pub fn digest(&self) -> Option<Digest> {
        let Some(s) = &self.session else {
            let finished = self.finished.as_ref().filter(|_| self.timers.is_armed(Timer::Linger))?;
            return Some(Digest {
                ran_out: finished.ran_out,
                ..Digest::done(finished.id, finished.attempt, finished.pocket)
            });
        };
        let e = &s.election;
        Some(Digest {
            session: s.id,
            attempt: s.attempt,
            phase: s.stage.phase(),
            ran_out: matches!(s.stage, Stage::Done { ran_out: true, .. }),
            best: e.best(),
            generation: e.generation(),
            // Growing, the father is the one that named it (none: it only overheard).
            father: match s.growth() {
                Some(g) => g.father(),
                None => e.father(),
            },
            seq: e.seq_held(),
            anchor: e.anchor(),
            anchor_hops: e.anchor_hops(),
            heard: match &s.stage {
                Stage::Electing => e.heard(),
                Stage::Growing(g) => g.grown.iter().fold(0, |m, &id| m | heard_bit(id)),
                Stage::Done { .. } => 0,
            },
            pocket: None,
            owed: match s.stage {
                Stage::Electing => s.owed,
                _ => NOT_OWED,
            },
        })
    }

    /// One round: [`Sggp::handle_observation`], [`Sggp::handle_message`] for each of
    /// `messages` (addressed to this sensor, with their senders), [`Sggp::handle_round`], and
    /// what to send appended to `outbox`.
    pub fn step<'m>(
        &mut self,
        input: &SggpInput<'_>,
        messages: impl Iterator<Item = (AgentId, &'m ProtocolMessage)>,
        outbox: &mut Vec<Envelope>,
    ) {
        self.handle_observation(input);
        for (from, message) in messages {
            self.handle_message(input.round, from, message);
        }
        self.handle_round(input);
        outbox.extend(self.transmits.drain(..));
    }

    /// The round begins: notice target events, adopt a group after a restart, join a newer
    /// session a neighbour is in (or keep saying that a finished one is done while a
    /// neighbour still works on it).
    pub fn handle_observation(&mut self, input: &SggpInput<'_>) {
        self.won = None;
        for peer in input.peers {
            // Most rounds a neighbour knows what this sensor knows: nothing to merge.
            let Some(theirs) = peer.progress.filter(|p| **p != self.progress) else { continue };
            let news: Vec<(TargetId, SessionKey)> = self.progress.news_in(theirs).collect();
            for (group, key) in news {
                self.learn_progress(group, key, input.round);
            }
        }
        for t in input.targets {
            match self.seen.iter_mut().find(|s| s.id == t.id) {
                Some(s) => *s = *t,
                None => self.seen.push(*t),
            }
        }
        let ids = || input.targets.iter().map(|t| t.id);
        // Most rounds the targets are those of the round before.
        let unchanged = self.targets.as_deref().is_some_and(|before| before.iter().copied().eq(ids()));
        if !unchanged {
            match self.targets.replace(ids().collect()) {
                None if input.round > 0 => {
                    self.adopt_group = true;
                    self.knows_from = Some((input.round + 1, 0));
                }
                None => {}
                Some(before) => {
                    let (before, after) = (TargetSet::of(before), TargetSet::of(ids()));
                    self.history.extend(changes(input.round, before, after));
                }
            }
        }
        if self.adopt_group {
            self.adopt(input);
        }
        if self.session.is_some() || !self.handed_over(input.round) {
            self.keep_telling(input);
            return;
        }
        self.follow_digests(input);
        if self.session.is_none() {
            // A merge's next part is its donor's: not for a sensor that joined the part's
            // receiver after the part ended (admitted late), which would end the next part for
            // the donor's sensors with its `Done` (184 sensors: the part gave nothing).
            match self.finished.as_mut().and_then(|f| f.next.take()) {
                Some(next) if next.donor == self.group => self.start(next, input),
                // A session of its group of a change from before it came in goes first: the
                // group deals with its changes in order, the newcomers too.
                _ => {
                    self.pass_on(input);
                    if self.session.is_none() && !self.group_behind(input) {
                        self.start_next(input);
                    }
                }
            }
        }
        self.keep_telling(input);
    }

    /// Whether a sensor that finished a session has told so long enough to go on with the
    /// next: `presence_rounds` of saying `Done` with no neighbour behind (each one behind
    /// starts the count again). A neighbour that missed the end would otherwise only hear of
    /// the next session, and could not tell a neighbour that finished this one from one that
    /// never took part in it.
    fn handed_over(&self, round: u64) -> bool {
        self.finished.is_none()
            || self.timers.since(Timer::Linger, round).is_none_or(|rounds| rounds >= self.config.presence_rounds)
    }

    /// A protocol message `from` a neighbour, heard in `round`.
    pub fn handle_message(&mut self, round: u64, from: AgentId, message: &ProtocolMessage) {
        match self.session.take() {
            Some(mut session) => {
                self.hear(&mut session, round, from, message);
                self.session = Some(session);
            }
            None => self.hear_late(message),
        }
    }

    /// The rest of the round: the session acts on the neighbours' digests and on its timers;
    /// a session that ends is finished (a merge goes on with its next part).
    pub fn handle_round(&mut self, input: &SggpInput<'_>) {
        if let Some(mut session) = self.session.take() {
            self.session_round(&mut session, input);
            if let Stage::Done { admission, ran_out } = &mut session.stage {
                let (admission, ran_out) = (admission.take(), *ran_out);
                let ends = [session.election.best(), session.election.anchor()].map(|c| c.map(|c| c.id));
                self.finish(&session, admission, ran_out, ends, input);
            } else {
                self.session = Some(session);
            }
        } else {
            self.handle_timeout(None, input);
            self.join_late(input);
            self.linger(input);
        }
        if self.joined.0 != self.group {
            self.joined = (self.group, input.round);
        }
    }

    /// The next message to send, in the order they were made.
    pub fn poll_transmit(&mut self) -> Option<Envelope> {
        self.transmits.pop_front()
    }

    /// Whether the sensor has nothing left to do until the targets change: in no session,
    /// telling nothing ([`Sggp::poll_timeout`] is `None`), after a restart in the group it
    /// adopted, and in the group of a tracked target if any is (32 sensors: two sensors back
    /// after their group's target vanished came into a group whose own vanishing they never
    /// knew, and counted as settled there the round before they would have taken a group).
    pub fn settled(&self) -> bool {
        self.poll_timeout().is_none() && !self.adopt_group && !self.change_pending() && !self.orphan()
    }

    /// Whether it is in the group of a target that is gone while others are tracked (it takes a
    /// group again in its next round: [`Sggp::start_next`]).
    fn orphan(&self) -> bool {
        self.targets.as_ref().is_some_and(|ids| !ids.is_empty() && !ids.contains(&self.group))
    }

    /// Whether a change it observed and has not dealt with yet asks something of its group
    /// (it deals with it in its next round: [`Sggp::start_next`]).
    fn change_pending(&self) -> bool {
        self.changes_asking().next().is_some()
    }

    /// The changes it observed and has not dealt with yet that ask something of its group
    /// (not [`Start::Stay`]), in order.
    fn changes_asking(&self) -> impl Iterator<Item = &Change> {
        let n = self.config.network_size;
        self.history[self.first_unhandled()..].iter().filter(move |c| start(c, n, self.group) != Start::Stay)
    }

    /// Where the changes it has not dealt with begin in its history.
    fn first_unhandled(&self) -> usize {
        self.handled.map_or(0, |key| self.history.partition_point(|c| c.key() <= key))
    }

    /// The round at which the next timer that changes the sensor's stage runs out: its
    /// attempt's deadline (electing), its growth's end (growing), or the end of its lingering;
    /// `None` when it is in no session and tells nothing (see [`Sggp::settled`]). Messages are sent again on
    /// their own timers, while their receivers have not acknowledged them.
    pub fn poll_timeout(&self) -> Option<u64> {
        match &self.session {
            Some(s) => match s.stage {
                Stage::Electing => self.deadline(s),
                Stage::Growing(_) => self.timers.armed(Timer::Growth).map(|at| at + self.config.attempt_rounds),
                Stage::Done { .. } => None,
            },
            None => self.timers.armed(Timer::Linger).map(|at| at + self.config.linger_rounds),
        }
    }

    /// Fires the timers that are due in this round: the attempt's deadline (the next attempt
    /// begins, unless a neighbour grows in this one: won, whatever the deadline says), the end
    /// of a growth (the session ends; whatever the growth moved stays moved), and, outside a
    /// session, the end of lingering.
    pub(super) fn handle_timeout(&mut self, session: Option<&mut Session>, input: &SggpInput<'_>) {
        let round = input.round;
        let Some(session) = session else {
            let lingered = self.timers.since(Timer::Linger, round);
            if lingered.is_some_and(|rounds| rounds >= self.config.linger_rounds) {
                self.timers.disarm(Timer::Linger);
                self.rejoin(input);
            }
            return;
        };
        match session.stage {
            Stage::Growing(_) => {
                if self.timers.since(Timer::Growth, round).is_some_and(|rounds| rounds >= self.config.attempt_rounds) {
                    session.end();
                }
            }
            Stage::Electing => {
                let won_heard = growing_in(session.id, session.attempt, input.peers.iter());
                let began = self.timers.since(Timer::Attempt, round);
                if began.is_some_and(|rounds| rounds >= self.election_rounds(session)) && !won_heard {
                    // No attempt won in time: the session ends with what it moved, for this
                    // sensor only.
                    session.run_out();
                } else if self.deadline(session).is_some_and(|deadline| round >= deadline) && !won_heard {
                    self.begin_attempt(session, session.attempt + 1, input);
                }
            }
            Stage::Done { .. } => {}
        }
    }

    /// The round at which this sensor gives up its attempt for the next one: the best
    /// candidate at the attempt's end, every other sensor half an attempt later
    /// ([`Sggp::grace`]).
    fn deadline(&self, session: &Session) -> Option<u64> {
        let started = self.timers.armed(Timer::Attempt)?;
        Some(started + (session.attempt as u64 + 1) * self.config.attempt_rounds + self.grace(session))
    }

    /// The rounds after it began `session` at which a sensor that has learnt of no win ends
    /// the session: the election's, and for every sensor but the best candidate the half
    /// attempt more that its attempts end later ([`Sggp::deadline`]). Without it the last
    /// attempt of the sensors that follow a best candidate who began the session later (it
    /// came into the group while the session ran) was cut to half an attempt: they go on to
    /// it half an attempt late and ended the session at the election's rounds (127 sensors,
    /// 25 % loss: a merge's part whose seed could win only in the last attempt ran out
    /// 300 rounds into it, and gave nothing).
    fn election_rounds(&self, session: &Session) -> u64 {
        self.config.election_rounds() + self.grace(session)
    }

    /// The half attempt that a sensor other than the best candidate it knows waits more
    /// before it gives an attempt up: the best is the one that would win, so an attempt does
    /// not end in one part of the donor just after its seed won in another, and the others
    /// still give up when the best is out of their reach (a partition).
    fn grace(&self, session: &Session) -> u64 {
        let best = session.election.best().is_some_and(|b| b.id == self.me);
        if best {
            0
        } else {
            self.config.attempt_rounds / 2
        }
    }

    /// In no session: the next change of its group's that asks something of it, in order.
    /// A group that a change dissolves into one other joins that one at once and goes on with
    /// the changes after it; one that gives begins its session (the later changes wait until
    /// that session, and a merge's later parts, are over: one session at a time, so every
    /// session begins from the sizes the changes before it left).
    fn start_next(&mut self, input: &SggpInput<'_>) {
        let n = self.config.network_size;
        for i in self.first_unhandled()..self.history.len() {
            let change = self.history[i];
            self.handled = Some(change.key());
            let step = match start(&change, n, self.group) {
                // Its group's merge, which it came too late for: it goes where the merge's
                // last sensors go.
                Start::Grow(first) if first.is_merge() && self.came_late(&change, first, input) => {
                    remainder(&change, n).map_or(Start::Stay, Start::Join)
                }
                step => step,
            };
            match step {
                Start::Stay => {}
                Start::Join(group) => {
                    // Its group dissolves into one other at once: that merge is over.
                    if !change.appears() && change.target == self.group {
                        let merge = SessionId {
                            epoch: change.epoch,
                            step: change.step,
                            part: 0,
                            donor: self.group,
                            receiver: group,
                            before: change.before,
                        };
                        self.learn_progress(self.group, key_of(&merge), input.round);
                    }
                    // It leaves the group it grew: no admitted neighbour is to join that now.
                    if let Some(finished) = &mut self.finished {
                        finished.admission = None;
                        finished.left = true;
                    }
                    self.came_into(group, change.key());
                    self.adopt_group = false;
                }
                Start::Grow(id) => {
                    self.start(id, input);
                    return;
                }
            }
        }
        // Nothing left to deal with, yet in the group of a target that is gone while others
        // are tracked: it missed that target's vanishing (it restarted after it, and then
        // joined the group in a session that was still running). It takes a group as after a
        // restart.
        // (A merge's next part, if any, was begun instead of this: `handle_observation`.)
        if self.orphan() {
            self.adopt_group = true;
            self.adopt(input);
        }
    }

    /// Whether it came into its group by a merge (a part, or the remainder, of another
    /// group's dissolving) after the group's own target vanished (`change`, whose merge begins
    /// with `first`), and the group's progress ([`crate::sggp::progress`]) shows that merge
    /// run: its last grown part finished. The part came after it (a group may wait for a part
    /// only so long). Such late sensors hold far less than the merge's plan, so none of its
    /// parts could be won (a seed needs a majority of the nominal donor): each part ran out its
    /// election, then they joined the merge's last group, and meanwhile the groups they owed
    /// parts waited for them (127 sensors: four sensors that a part brought into the group of a
    /// target gone 1 800 rounds before ran its merge alone for 5 400 rounds, and the group they
    /// owed a part waited on them). So it does not take part and joins the merge's last group
    /// at once, where it would have ended: the grown parts come first and the last group takes
    /// whatever is left, so the sizes come out as if it had taken part whenever the group's
    /// own sensors held those parts. Judged by its neighbours instead (none of the group in a
    /// session, or none left), a sensor took itself for late beside a group whose merge had
    /// not begun, its one other sensor out of reach, and that one ran the merge out alone
    /// (6 sensors, twice: 2/4 against 3/3, 1/2/3 against 2/2/2). A sensor that came by a split
    /// (a target gone before its split ran) is where the merge's plan expects it.
    fn came_late(&self, change: &Change, first: SessionId, input: &SggpInput<'_>) -> bool {
        let since = self.joined_group_at(input.round);
        let by_merge = self.came_in_at().is_some_and(|key| self.history.iter().any(|c| c.key() == key && !c.appears()));
        let last = last_part(first, self.config.network_size);
        let run = self.progress.reached(self.group, key_of(&last));
        by_merge && since > change.epoch && run
    }

    /// The round it came into its present group (`round` if that was this round).
    fn joined_group_at(&self, round: u64) -> u64 {
        if self.joined.0 == self.group {
            self.joined.1
        } else {
            round
        }
    }

    /// After a restart: the group of the nearest neighbour heard, never one that is receiving
    /// in a session (only the seed admits into it): then the session's donor, where it takes
    /// part like any other. Only a group whose target it senses (unless it senses none): a
    /// restarted sensor knows no change from before its restart, so it would stay for ever in
    /// a group whose target vanished as it came back (its neighbours' beacons of the round
    /// before still named it); it waits a round for them to move on.
    fn adopt(&mut self, input: &SggpInput<'_>) {
        let tracked = |group: TargetId| input.targets.is_empty() || input.targets.iter().any(|t| t.id == group);
        let group_of = |p: &Peer| match p.digest {
            Some(d) if d.session.receiver == p.group => d.session.donor,
            _ => p.group,
        };
        let nearest = input.peers.iter().filter(|p| tracked(group_of(p))).min_by(|a, b| {
            (a.q - input.q).norm_squared().total_cmp(&(b.q - input.q).norm_squared()).then(a.id.cmp(&b.id))
        });
        if let Some(nearest) = nearest {
            self.group = group_of(nearest);
            self.came_in = None;
            self.adopt_group = false;
        }
    }

    /// Begins session `id` if its id names a session of its change (a corrupt one has no plan).
    pub(super) fn start(&mut self, id: SessionId, input: &SggpInput<'_>) {
        if self.enter(id, false, input) {
            self.handled = self.handled.max(Some(id.change_key()));
        }
    }

    /// Enters session `id` at its first attempt (`passing`: only to pass it on, [`Sggp::pass_on`]);
    /// whether it did (a corrupt id has no plan).
    fn enter(&mut self, id: SessionId, passing: bool, input: &SggpInput<'_>) -> bool {
        let Some(plan) = plan(&id, self.config.network_size) else { return false };
        // A restarted sensor that takes part in a session of its group has a group: it adopts
        // no other later (one that waited for a group whose target it senses, its neighbours'
        // still to merge, took part in their sessions, then took a neighbour's other group
        // in the middle of its own session: 152 sensors).
        self.adopt_group &= passing;
        let election = Election::new(None, false);
        let mut session = Session {
            id,
            plan,
            joined: false,
            won_before: false,
            attempt: 0,
            election: if passing { election.passing() } else { election },
            stage: Stage::Electing,
            owed: NOT_OWED,
        };
        self.timers.arm(Timer::Attempt, input.round);
        self.begin_attempt(&mut session, 0, input);
        self.session = Some(Box::new(session));
        true
    }

    /// Begins `attempt` of `session`: a fresh election, this sensor a candidate if it is a
    /// border sensor of the donor that senses the receiver's target and does not link its
    /// neighbours (two of them within range of each other hang together without it). After
    /// an attempt in which the sensor knew no candidate at all, the last condition goes: it
    /// is local, so a donor whose every sensor seems to link its neighbours (a ring around a
    /// hole, each sensor's two neighbours out of range of each other) would have no candidate
    /// in any attempt, and taking one sensor from a ring does not cut it. A sensor that knows
    /// of a win and stands alone among sensors that joined is none
    /// ([`Sggp::alone_among_joined`]).
    pub(super) fn begin_attempt(&mut self, session: &mut Session, attempt: u16, input: &SggpInput<'_>) {
        // The attempt's best candidate never goes back to none: with none now, it knew none.
        let may_link = attempt > 0 && session.election.best().is_none();
        session.attempt = attempt;
        session.stage = Stage::Electing;
        self.timers.disarm_all(&Timer::OF_ATTEMPT);
        let donor = self.group == session.id.donor && !session.joined && !session.passing();
        let border = is_border(input.peers, self.group)
            && (may_link || !links_its_neighbours(input.peers, self.group, input.range));
        let alone = session.won_before && self.alone_among_joined(session, input);
        let candidate =
            (donor && border && !alone).then(|| candidacy(self.me, input.q, &self.seen, session.id.receiver)).flatten();
        let election = Election::new(candidate, session.won_before).came_in(self.came_in);
        session.election = if session.passing() { election.passing() } else { election };
    }

    /// Whether this donor sensor of a split stands alone among sensors that joined the
    /// receiver in this session: no neighbour of its group, and one of the receiver electing
    /// or growing in the session. Its counts could reach the donor only through sensors that
    /// have left it and head for the receiver's target, so it is no candidate once it knows of
    /// a win, and a best candidate so placed begins the next attempt (fault schedule
    /// search-9670: sensor 62, best of attempt 2, counted no one for 1 200 rounds).
    pub(super) fn alone_among_joined(&self, session: &Session, input: &SggpInput<'_>) -> bool {
        let id = session.id;
        let joined =
            |p: &Peer| p.group == id.receiver && p.digest.is_some_and(|d| d.session == id && d.phase != Phase::Done);
        !id.is_merge()
            && self.group == id.donor
            && !input.peers.iter().any(|p| p.group == self.group)
            && input.peers.iter().any(joined)
    }

    /// In no session: passes on the election of a session of its group that a neighbour of
    /// the group is in, of a change from before the sensor came into the group, before it
    /// deals with its own next change (the group's sessions run in the order of their
    /// changes: a newcomer that went on with a later one alone made a sensor of the earlier
    /// one that it was the only neighbour of take itself for left behind, 45 sensors). The session's sensors count without it ("Who takes part"),
    /// but it may be what links them: a group built by several sessions lies in pieces that
    /// only the sensors that came later join (132 sensors: the 26 of a split's change in pieces
    /// of 7, 13 and 6 that 11 newcomers linked; none counted more than the 22 it keeps).
    fn pass_on(&mut self, input: &SggpInput<'_>) {
        if self.timers.is_armed(Timer::Linger) {
            return;
        }
        let passable =
            self.sessions_before_it_came_in(input).filter(|d| d.phase == Phase::Electing).map(|d| d.session).max();
        if let Some(id) = passable {
            self.enter(id, true, input);
        }
    }

    /// Whether a neighbour of its group is still in (or lingering on) a session of a change
    /// from before this sensor came into the group, or, after a restart, of one it cannot know
    /// of: its own changes wait, as the group may have earlier ones still to deal with (one
    /// that lingers on the session it came in by has the group's later changes still to come).
    /// A restarted sensor that went on with its first known change while its group still had
    /// an earlier one began a later merge alone, and its mates that came in after that earlier
    /// change took themselves for left behind beside it and ended the group's split (85
    /// sensors: 29/21/35 against 29/28/28).
    ///
    /// A newcomer also knows by itself which sessions its group gives in at the changes before
    /// it came in, and waits until the group's progress ([`crate::sggp::progress`]) shows the
    /// last of them over, for at most a session's rounds after it came in (a group whose other
    /// sensors are gone tells nothing): newcomers that no sensor of the group neighboured began
    /// the group's merge alone while the group still had two splits to give in, and the group,
    /// coming to the merge 1 500 rounds later, found it in its last attempt and ran it out (34
    /// sensors, three crashed: 11/20 against 17/17).
    fn group_behind(&self, input: &SggpInput<'_>) -> bool {
        let Some(from) = self.came_in_at().max(self.knows_from) else { return false };
        if mates_digests(input.peers, self.group).any(|d| d.session.change_key() < from) {
            return true;
        }
        let Some(came_in) = self.came_in_at() else { return false };
        let since = self.joined_group_at(input.round);
        if input.round.saturating_sub(since) >= self.config.session_rounds() {
            return false;
        }
        let n = self.config.network_size;
        let last = self
            .history
            .iter()
            .filter(|c| c.key() < came_in)
            .filter_map(|c| match start(c, n, self.group) {
                Start::Grow(first) => Some(last_part(first, n)),
                _ => None,
            })
            .max();
        last.is_some_and(|s| !self.progress.reached(self.group, key_of(&s)))
    }

    /// The digests its neighbours of its group tell of the group's sessions of changes from
    /// before this sensor came into it (none if it was in the group from the start or since a
    /// restart).
    fn sessions_before_it_came_in<'i>(&self, input: &'i SggpInput<'_>) -> impl Iterator<Item = &'i Digest> + 'i {
        let (group, came_in) = (self.group, self.came_in_at());
        mates_digests(input.peers, group)
            .filter(move |d| d.session.donor == group && came_in.is_some_and(|c| d.session.change_key() < c))
    }

    /// Joins the receiver of `session`, admitted: the changes after the session's are still to
    /// come for the new group (one it dealt with in its old group may ask something of this
    /// one: a target that vanished while its split ran dissolves the group it grew).
    pub(super) fn join(&mut self, session: SessionId) {
        self.came_into(session.receiver, session.change_key());
        self.handled = Some(session.change_key());
    }

    /// Leaves the session without finishing it (the group was assigned from outside).
    fn drop_session(&mut self) {
        self.session = None;
        self.timers.disarm_all(&Timer::OF_SESSION);
    }

    /// In no session: joins a newer session of its group a neighbour is in (also after a
    /// restart: it knows no changes from before), unless a change it knows of and has not
    /// dealt with comes before that session's and asks something of its group: the
    /// neighbour missed that change (it restarted after it), and following it the group
    /// would skip it.
    fn follow_digests(&mut self, input: &SggpInput<'_>) {
        let current = self.finished.as_ref().map(|f| f.id);
        let skips = |s: &SessionId| self.changes_asking().any(|c| c.key() < s.change_key());
        let newest = input
            .peers
            .iter()
            .filter_map(|p| p.digest)
            .filter(|d| d.session.donor == self.group && current.is_none_or(|c| d.session.is_newer_than(&c)))
            .map(|d| d.session)
            // One of a change from before it came into the group it only passes on.
            .filter(|s| self.came_in_at().is_none_or(|c| s.change_key() >= c))
            .filter(|s| !skips(s))
            .max();
        if let Some(id) = newest {
            self.start(id, input);
        }
    }

    /// Keeps saying that a finished session is done while a neighbour still works on it.
    fn keep_telling(&mut self, input: &SggpInput<'_>) {
        if let Some(finished) = &self.finished {
            // A neighbour still in this session, or in an earlier one of the same donor (it
            // joined the group late): telling it that this one is done brings it forward.
            let behind = input.peers.iter().any(|p| {
                p.digest.is_some_and(|d| {
                    (d.session == finished.id && d.phase != Phase::Done)
                        || (p.group == finished.id.donor && finished.id.is_newer_than(&d.session))
                })
            });
            if behind && self.session.is_none() {
                self.timers.arm(Timer::Linger, input.round);
            }
        }
    }

    /// Queues `message` to `to`.
    pub(super) fn send(&mut self, to: Destination, message: ProtocolMessage) {
        self.transmits.push_back(Envelope { from: self.me, to, body: Body::Protocol(message) });
    }
}

/// Whether one of `peers` is growing in `attempt` of `session`: the seed of that attempt won.
pub(super) fn growing_in<'p, 'b: 'p>(
    session: SessionId,
    attempt: u16,
    mut peers: impl Iterator<Item = &'p Peer<'b>>,
) -> bool {
    peers.any(|p| p.digest.is_some_and(|d| d.session == session && d.attempt == attempt && d.phase == Phase::Growing))
}

/// The last grown part of the sessions that begin with `first` (a merge's parts follow one
/// another; a split is its one session).
fn last_part(first: SessionId, n: usize) -> SessionId {
    let mut last = first;
    while let Some(next) = plan(&last, n).and_then(|p| p.next) {
        last = next;
    }
    last
}

/// The digests that the neighbours in `group` among `peers` tell (a sensor's *mates*).
pub(super) fn mates_digests<'a>(peers: &'a [Peer<'a>], group: TargetId) -> impl Iterator<Item = &'a Digest> + 'a {
    peers.iter().filter(move |p| p.group == group).filter_map(|p| p.digest)
}
