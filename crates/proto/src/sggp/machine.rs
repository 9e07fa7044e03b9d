//! [`Sggp`]: one sensor's side of the seed growing graph partition, driven only by its
//! observation (its position and the targets), what its neighbours' beacons say (their group
//! and digest), the addressed messages it received, and its own round counter.

use crate::envelope::{Body, Destination, Envelope};
use crate::sggp::border::{candidacy, is_border};
use crate::sggp::election::{hops_of, near_digests, Election, ElectionStep, Thresholds, UNKNOWN_GENERATION};
use crate::sggp::growth::{admitted, gift, sons_to_grow};
use crate::sggp::messages::{Count, Grow, Grown, ProtocolMessage, MAX_SONS};
use crate::sggp::plan::{merge_start, plan, MergeStart, SessionPlan};
use crate::sggp::session::{heard_bit, Candidate, Digest, Phase, SessionId};
use crate::sggp::tally::{Key, Tally};
use crate::sggp::{Peer, SggpConfig, SggpStatus};
use crate::{AgentId, SensedTarget, TargetId};
use flock_core::Vec2;
use std::collections::BTreeSet;

/// What the sensor knows this round, as the protocol needs it.
#[derive(Debug, Clone, Copy)]
pub struct SggpInput<'a> {
    /// The sensor's round (world tick).
    pub round: u64,
    /// Its position.
    pub q: Vec2,
    /// The targets it senses, by id.
    pub targets: &'a [SensedTarget],
    /// The neighbours it hears (in radio range, heard lately), by id; [`Peer::near`] marks
    /// those within its active range, its neighbours in the paper's sense.
    pub peers: &'a [Peer],
}

/// One sensor's SGGP state.
#[derive(Debug, Clone)]
pub struct Sggp {
    me: AgentId,
    config: SggpConfig,
    group: TargetId,
    /// Target ids of the last observation (`None` before the first).
    targets: Option<Vec<TargetId>>,
    /// Whether the sensor began after the run's first round (a restart): it takes the group
    /// of its nearest neighbour once it hears one (the donor instead, if that group is
    /// receiving in a session).
    adopt_group: bool,
    session: Option<Session>,
    /// The newest session this sensor saw done, and until when it keeps saying so.
    finished: Option<(SessionId, u16)>,
    linger_until: u64,
    /// The admission of the finished session's won attempt, if this sensor grew in it, and the
    /// round it last told it (0: not yet): while it lingers it tells admitted neighbours still
    /// in the donor, which join even after their session ended.
    admission: Option<(Grow, u64)>,
    /// The session and attempt this sensor won as seed in the current round, if any.
    won: Option<(SessionId, u16)>,
}

#[derive(Debug, Clone)]
struct Session {
    id: SessionId,
    plan: SessionPlan,
    started: u64,
    /// Whether this sensor joined the receiver in this session (it then relays later attempts).
    joined: bool,
    attempt: u16,
    phase: Phase,
    election: Election,
    growth: Option<Growth>,
    seed: bool,
    /// How many donor sensors the seed gave when it won.
    given: usize,
    /// Whether this sensor learnt that an attempt of this session was won.
    won_before: bool,
}

/// A sensor's part in the growth of one attempt, from the first `Grow` it heard (or its win).
#[derive(Debug, Clone)]
struct Growth {
    /// The father that named it (`None`: the seed, or a sensor that only overheard a `Grow`;
    /// it then only passes the admission on).
    father: Option<AgentId>,
    /// Its own `Grow` (the seed's admission, its sons).
    message: Grow,
    /// Round it last sent its `Grow` (0: not yet).
    sent: u64,
    /// Round it learnt of the growth.
    since: u64,
    /// Sons that reported `Grown`.
    grown: BTreeSet<AgentId>,
    /// Round it last reported `Grown` to its father.
    reported: Option<u64>,
}

impl Growth {
    /// The growth a sensor learnt of in round `since`, with `message` to pass on (not sent
    /// yet) and its `father` in it.
    fn new(father: Option<AgentId>, message: Grow, since: u64) -> Self {
        Growth { father, message, sent: 0, since, grown: BTreeSet::new(), reported: None }
    }
}

impl Sggp {
    /// A sensor of group `group` that has heard nothing yet.
    pub fn new(me: AgentId, group: TargetId, config: SggpConfig) -> Self {
        Self {
            me,
            config,
            group,
            targets: None,
            adopt_group: false,
            session: None,
            finished: None,
            linger_until: 0,
            admission: None,
            won: None,
        }
    }

    /// The group (target) this sensor belongs to.
    pub fn group(&self) -> TargetId {
        self.group
    }

    /// Moves the sensor to `group` (the partition baseline's assignment, from outside).
    pub fn assign(&mut self, group: TargetId) {
        self.group = group;
        self.session = None;
    }

    /// What the runtime's checker reads of this sensor.
    pub fn status(&self) -> SggpStatus {
        match (&self.session, self.won) {
            (Some(s), _) => SggpStatus { session: Some(s.id), attempt: s.attempt, phase: s.phase, seed: s.seed },
            (None, Some((id, attempt))) => SggpStatus { session: Some(id), attempt, phase: Phase::Done, seed: true },
            (None, None) => SggpStatus::default(),
        }
    }

    /// The digest this sensor's beacon carries this round.
    pub fn digest(&self) -> Option<Digest> {
        match &self.session {
            Some(s) => Some(Digest {
                session: s.id,
                attempt: s.attempt,
                phase: s.phase,
                best: s.election.best,
                generation: s.election.generation,
                // Growing, the father is the one that named it (none: it only overheard).
                parent: match &s.growth {
                    Some(g) => g.father,
                    None => s.election.parent,
                },
                counted: if s.election.locked { s.election.number } else { 0 },
                far: s.election.far,
                far_generation: s.election.far_generation,
                heard: match s.phase {
                    Phase::Electing => s.election.heard(),
                    _ => s.growth.as_ref().map_or(0, |g| g.grown.iter().fold(0, |m, &id| m | heard_bit(id))),
                },
            }),
            None => self.finished.filter(|_| self.linger_until > 0).map(|(session, attempt)| Digest {
                session,
                attempt,
                phase: Phase::Done,
                best: None,
                generation: 0,
                parent: None,
                counted: 0,
                far: None,
                far_generation: 0,
                heard: 0,
            }),
        }
    }

    /// One round: notice target events, follow the neighbours' digests, act on `messages`
    /// (addressed to this sensor, with their senders) and append what to send to `outbox`.
    pub fn step<'m>(
        &mut self,
        input: &SggpInput<'_>,
        messages: impl Iterator<Item = (AgentId, &'m ProtocolMessage)>,
        outbox: &mut Vec<Envelope>,
    ) {
        self.won = None;
        let ids: Vec<TargetId> = input.targets.iter().map(|t| t.id).collect();
        match self.targets.replace(ids.clone()) {
            None => self.adopt_group = input.round > 0,
            Some(before) if before != ids => self.on_targets_changed(&before, &ids, input),
            Some(_) => {}
        }
        if self.adopt_group {
            if let Some(nearest) = input.peers.iter().min_by(|a, b| {
                (a.q - input.q).norm_squared().total_cmp(&(b.q - input.q).norm_squared()).then(a.id.cmp(&b.id))
            }) {
                // Never into a group that is receiving in a session: only the seed admits
                // into it. Then the session's donor, where it takes part like any other.
                self.group = match nearest.digest {
                    Some(d) if d.session.receiver == nearest.group => d.session.donor,
                    _ => nearest.group,
                };
                self.adopt_group = false;
            }
        }
        self.follow_digests(input, &ids);
        if self.linger_until > 0 && input.round >= self.linger_until {
            self.linger_until = 0;
        }
        let Some(mut session) = self.session.take() else {
            self.admit_late(input, messages, outbox);
            return;
        };
        for (from, message) in messages {
            self.hear(&mut session, input.round, from, message);
        }
        self.advance(&mut session, input, outbox);
        if session.phase == Phase::Done {
            self.finish(session, input);
        } else {
            self.session = Some(session);
        }
    }

    /// A target appeared or vanished between two observations: the epoch of this round.
    fn on_targets_changed(&mut self, before: &[TargetId], after: &[TargetId], input: &SggpInput<'_>) {
        let epoch = input.round;
        let appeared = after.iter().find(|t| !before.contains(t));
        let vanished = before.iter().find(|t| !after.contains(t));
        if let Some(&new) = appeared {
            let id = SessionId { epoch, part: 0, donor: self.group, receiver: new };
            self.start(id, input);
        } else if let Some(&gone) = vanished {
            if gone != self.group {
                return;
            }
            match merge_start(epoch, self.config.network_size, after, gone) {
                MergeStart::Stay => {}
                MergeStart::Join(group) => {
                    self.group = group;
                    self.session = None;
                }
                MergeStart::Grow(id) => self.start(id, input),
            }
        }
    }

    /// Begins session `id` if it fits the targets now tracked and this sensor takes part.
    fn start(&mut self, id: SessionId, input: &SggpInput<'_>) {
        let targets: Vec<TargetId> = input.targets.iter().map(|t| t.id).collect();
        let Some(plan) = plan(&id, self.config.network_size, &targets) else { return };
        let mut session = Session {
            id,
            plan,
            started: input.round,
            joined: false,
            attempt: 0,
            phase: Phase::Electing,
            election: Election::new(None, false),
            growth: None,
            seed: false,
            given: 0,
            won_before: false,
        };
        self.begin_attempt(&mut session, 0, input);
        self.session = Some(session);
    }

    fn begin_attempt(&self, session: &mut Session, attempt: u16, input: &SggpInput<'_>) {
        session.attempt = attempt;
        session.phase = Phase::Electing;
        session.growth = None;
        session.seed = false;
        let donor = self.group == session.id.donor && !session.joined;
        let candidate = (donor && is_border(input.peers, self.group))
            .then(|| candidacy(self.me, input.q, input.targets, session.id.receiver))
            .flatten();
        session.election = Election::new(candidate, session.won_before);
    }

    /// Joins a newer session a neighbour is in (also after a restart), or keeps saying that a
    /// finished session is done while a neighbour still works on it.
    fn follow_digests(&mut self, input: &SggpInput<'_>, targets: &[TargetId]) {
        let current = self.session.as_ref().map(|s| s.id).or(self.finished.map(|f| f.0));
        let newest = input
            .peers
            .iter()
            .filter_map(|p| p.digest)
            .filter(|d| d.session.donor == self.group && current.is_none_or(|c| d.session.is_newer_than(&c)))
            .map(|d| d.session)
            .max();
        if let Some(id) = newest {
            if plan(&id, self.config.network_size, targets).is_some() {
                self.start(id, input);
            }
        }
        if let Some((finished, _)) = self.finished {
            let behind =
                input.peers.iter().filter_map(|p| p.digest).any(|d| d.session == finished && d.phase != Phase::Done);
            if behind && self.session.is_none() {
                self.linger_until = input.round + self.config.linger_rounds;
            }
        }
    }

    /// Joins the receiver if this sensor is a donor sensor of the session and `admitted`.
    fn admit(&mut self, session: &mut Session, admitted: bool) {
        let donor = self.group == session.id.donor && !session.joined;
        if donor && admitted {
            self.group = session.id.receiver;
            session.joined = true;
        }
    }

    fn hear(&mut self, session: &mut Session, round: u64, from: AgentId, message: &ProtocolMessage) {
        if message.session() != session.id || message.attempt() != session.attempt {
            return;
        }
        match message {
            ProtocolMessage::Count(count) => {
                if session.phase != Phase::Done {
                    session.election.hear_count(from, count.seed, count.anchor, count.number, &count.tally);
                }
            }
            ProtocolMessage::Grow(grow) => {
                self.admit(session, grow.admitted.binary_search(&self.me).is_ok());
                // Any `Grow` of the attempt tells of the seed's win (only one seed wins an
                // attempt); being named in it makes the sender this sensor's father in the
                // growth, which then passes it on to its own sons and reports back.
                let named = grow.sons.contains(&self.me).then_some(from);
                match session.growth.as_mut() {
                    None if session.phase == Phase::Electing => {
                        session.phase = Phase::Growing;
                        session.won_before = true;
                        session.growth = Some(Growth::new(named, grow.clone(), round));
                    }
                    Some(g)
                        if g.message.admitted.is_empty()
                            || (g.father.is_none() && named.is_some() && !session.seed) =>
                    {
                        // Told of the win by a digest only, or named after it overheard: the
                        // admission and the father come with this message.
                        g.father = named;
                        g.message = grow.clone();
                        g.sent = 0;
                    }
                    Some(g) if g.father.is_some() && g.father == named && g.reported.is_some() => {
                        // The father asks again: it has not seen this sensor grow; report anew.
                        g.reported = Some(0);
                    }
                    _ => {}
                }
            }
            ProtocolMessage::Grown(_) => {
                if let Some(g) = session.growth.as_mut() {
                    g.grown.insert(from);
                }
            }
        }
    }

    fn advance(&mut self, session: &mut Session, input: &SggpInput<'_>, outbox: &mut Vec<Envelope>) {
        let round = input.round;
        let id = session.id;
        let of_session = |d: &Digest| d.session == id;
        if input.peers.iter().filter_map(|p| p.digest).any(|d| of_session(&d) && d.phase == Phase::Done) {
            session.phase = Phase::Done;
            return;
        }
        let newest_attempt = input.peers.iter().filter_map(|p| p.digest).filter(of_session).map(|d| d.attempt).max();
        let deadline = self.deadline(session);
        // Won, whatever the deadline says.
        let won_heard = growing_in(id, session.attempt, input.peers.iter());
        if let Some(a) = newest_attempt.filter(|&a| a > session.attempt) {
            self.begin_attempt(session, a, input);
        } else if let Some(growth) = &session.growth {
            // The attempt was won: it ends when the seed says so, or `attempt_rounds` after
            // this sensor learnt of the win (the seed crashed, or a son it waits for is cut
            // off); whatever the growth moved stays moved.
            if round >= growth.since + self.config.attempt_rounds {
                session.phase = Phase::Done;
                return;
            }
        } else if round >= deadline && !won_heard {
            self.begin_attempt(session, session.attempt + 1, input);
        }
        let domain: Vec<&Peer> = input
            .peers
            .iter()
            .filter(|p| p.group == id.donor || (p.group == id.receiver && p.digest.is_some_and(|d| of_session(&d))))
            .collect();
        // A neighbour in the growth of this attempt: the seed has won. Learning it from the
        // digests (free, one hop a round), the whole donor knows the attempt is won and does
        // not start another; the admission itself comes in a `Grow`.
        if session.phase == Phase::Electing && growing_in(id, session.attempt, domain.iter().copied()) {
            let seed = session.election.best.map_or(self.me, |b| b.id);
            let told =
                Grow { session: id, attempt: session.attempt, round, seed, admitted: Vec::new(), sons: Vec::new() };
            session.phase = Phase::Growing;
            session.won_before = true;
            session.growth = Some(Growth::new(None, told, round));
        }
        // A sensor that joined the receiver in this session (a relay: its digest is of the
        // session), or one growing in an earlier attempt: an earlier attempt was won, and
        // sensors moved. The count must say so (the next seed then gives only what it counts
        // above the keep), so a counted sensor counts again.
        // Looked for only while electing without knowing it yet.
        let learns_earlier_win = || {
            input.peers.iter().any(|p| {
                p.digest.is_some_and(|d| {
                    d.session == id
                        && (p.group == id.receiver || (d.attempt < session.attempt && d.phase == Phase::Growing))
                })
            })
        };
        if session.phase == Phase::Electing && !session.election.earlier_win && learns_earlier_win() {
            session.won_before = true;
            session.election.earlier_win = true;
            session.election.recount = true;
        }
        // The best candidate or the anchor is gone while electing: a neighbour of it no longer
        // hears it (crashed, or out of radio range), or it is this sensor, restarted since (the
        // candidacy the others hold is its former one). Its wave would never end, only loop
        // (hops counted to infinity through the cycles of the graph, each a new key and a
        // recount) until the attempt timed out: another attempt begins now, without it.
        if session.phase == Phase::Electing && self.source_is_gone(session, input) {
            let next = session.attempt + 1;
            self.begin_attempt(session, next, input);
        }
        let member = self.group == id.donor;
        if session.phase == Phase::Electing && (member || session.joined) {
            let thresholds = Thresholds { keep: session.plan.keep, to_end: session.plan.base / 2 + 1 };
            match session.election.step(self.me, id, session.attempt, &domain, member, thresholds) {
                ElectionStep::Wait => {}
                ElectionStep::Nothing => {
                    session.phase = Phase::Done;
                    return;
                }
                ElectionStep::Count(father, tally) => {
                    session.election.count_sent = Some(round);
                    send(outbox, self.me, Destination::To(father), self.count(session, round, tally));
                }
                ElectionStep::Won(tally) => self.win(session, &tally, input, &domain, outbox),
            }
            let father = session.election.parent.and_then(|f| domain.iter().find(|p| p.id == f)).and_then(|p| p.digest);
            if session.phase == Phase::Electing
                && session.election.count_again(
                    self.me,
                    round,
                    father.as_ref().filter(|d| of_session(d)),
                    self.config.retry_rounds,
                )
            {
                session.election.count_sent = Some(round);
                if let Some(f) = session.election.parent {
                    let count = self.count(session, round, session.election.tally.clone());
                    send(outbox, self.me, Destination::To(f), count);
                }
            }
        }
        if session.phase == Phase::Growing {
            self.recount_late(session, input, &domain, outbox);
            self.grow(session, input, &domain, outbox);
        }
    }

    /// The round at which this sensor gives up its attempt for the next one. The sensor that
    /// holds itself the best candidate gives up at the attempt's end: it is the one that would
    /// win, so an attempt does not end in one part of the donor just after its seed won in
    /// another. Every other gives up half an attempt later, for when the best is out of its
    /// reach (a partition).
    fn deadline(&self, session: &Session) -> u64 {
        let rounds = self.config.attempt_rounds;
        let end = session.started + (session.attempt as u64 + 1) * rounds;
        let best = session.election.best.is_some_and(|b| b.id == self.me);
        end + if best { 0 } else { rounds / 2 }
    }

    /// Whether the source of one of the election's waves that this sensor holds is gone (the
    /// best candidate, whose wave builds the tree, or the anchor, whose wave gives the hops
    /// from it): a neighbour of it (one hop from it) no longer hears it, or it is this
    /// sensor's former self (it restarted since).
    fn source_is_gone(&self, session: &Session, input: &SggpInput<'_>) -> bool {
        let election = &session.election;
        let gone = |source: Option<Candidate>, hops: u16| {
            source.is_some_and(|c| {
                if c.id == self.me {
                    election.candidate != Some(c)
                } else {
                    hops == 1 && !input.peers.iter().any(|p| p.id == c.id)
                }
            })
        };
        gone(election.best, election.generation) || gone(election.far, election.far_generation)
    }

    /// A count that arrives after the growth began (a sensor lost its father to a crash and
    /// counted again through this one, or the count was still on its way when this sensor
    /// learnt of the win) goes on up to the seed, which then knows of donor sensors it did not
    /// count ([`Sggp::grow`] begins another attempt if it would have given more with them).
    fn recount_late(&self, session: &mut Session, input: &SggpInput<'_>, domain: &[&Peer], outbox: &mut Vec<Envelope>) {
        let election = &mut session.election;
        if !election.recount {
            return;
        }
        election.recount = false;
        let me = self.me;
        // Its sons: the senders of its counts whose digests name it, or name no father because
        // they learnt of the win without being named in a `Grow` (their count father is then
        // this sensor, as their count says).
        let names_me = |d: Digest| d.parent == Some(me) || (d.parent.is_none() && d.phase == Phase::Growing);
        let children: Vec<AgentId> = election
            .counts
            .keys()
            .copied()
            .filter(|c| domain.iter().any(|p| p.id == *c && p.digest.is_some_and(names_me)))
            .collect();
        // Its own key is the one of its last count, measured for that count's number; a donor
        // sensor that had not counted again yet when it learnt of the win measures it now.
        // A relay joined in an earlier attempt: it is not on this attempt's list.
        let relay =
            session.joined && session.growth.as_ref().is_none_or(|g| g.message.admitted.binary_search(&me).is_err());
        let known = election.generation != UNKNOWN_GENERATION && election.far_generation != UNKNOWN_GENERATION;
        if election.key.is_none() && !relay && known {
            let near = near_digests(domain, session.id, session.attempt);
            election.key = Some(Key::measure(election.generation, election.far_generation, hops_of(&near)));
        }
        let own = election.key.map(|k| (k, election.number.max(1)));
        election.tally = election.tally_of(me, own, &|id| input.peers.iter().any(|p| p.id == *id));
        election.children = children;
        election.number += 1;
        election.locked = true;
        election.count_sent = Some(input.round);
        if let (Some(father), false) = (election.parent, session.seed) {
            let count = self.count(session, input.round, session.election.tally.clone());
            send(outbox, self.me, Destination::To(father), count);
        }
    }

    /// This sensor's count message of `tally` in `round`.
    fn count(&self, session: &Session, round: u64, tally: Tally) -> ProtocolMessage {
        let (seed, anchor) = (self.best_id(session), self.anchor_id(session));
        let number = session.election.number;
        ProtocolMessage::Count(Count {
            session: session.id,
            attempt: session.attempt,
            round,
            seed,
            anchor,
            number,
            tally,
        })
    }

    fn best_id(&self, session: &Session) -> AgentId {
        session.election.best.map_or(self.me, |b| b.id)
    }

    fn anchor_id(&self, session: &Session) -> AgentId {
        session.election.far.map_or(self.me, |f| f.id)
    }

    /// The seed won with `tally`: it gives away what it counted above the plan's keep.
    fn win(
        &mut self,
        session: &mut Session,
        tally: &Tally,
        input: &SggpInput<'_>,
        domain: &[&Peer],
        outbox: &mut Vec<Envelope>,
    ) {
        let give = gift(&session.plan, tally);
        session.seed = true;
        session.given = give;
        self.won = Some((session.id, session.attempt));
        let Some(admitted) = admitted(tally, give) else {
            session.phase = Phase::Done;
            return;
        };
        let grow = Grow {
            session: session.id,
            attempt: session.attempt,
            round: input.round,
            seed: self.me,
            admitted,
            sons: vec![self.me],
        };
        session.phase = Phase::Growing;
        session.won_before = true;
        session.growth = Some(Growth::new(None, grow, input.round));
        self.grow(session, input, domain, outbox);
    }

    /// Growing: join if admitted, pass the growth on to the sons, report when all have grown;
    /// and tell admitted neighbours that are still waiting (their father is gone, or they
    /// count through a sensor the growth does not pass) by broadcasting the admission again.
    fn grow(&mut self, session: &mut Session, input: &SggpInput<'_>, domain: &[&Peer], outbox: &mut Vec<Envelope>) {
        let round = input.round;
        let (id, attempt, retry, me) = (session.id, session.attempt, self.config.retry_rounds, self.me);
        let Some(growth) = session.growth.as_mut() else { return };
        let passes_on = growth.father.is_some() || session.seed;
        let counts = &session.election.counts;
        let sons = session.election.children.iter().filter_map(|c| counts.get(c).map(|t| (*c, t)));
        let mut sons = if passes_on { sons_to_grow(&growth.message.admitted, sons) } else { Vec::new() };
        sons.truncate(MAX_SONS);
        let waiting_admitted = domain.iter().any(|p| {
            admitted_in_donor(p, &growth.message) && p.digest.is_some_and(|d| d.session == id && d.attempt <= attempt)
        });
        let since_sent = round.saturating_sub(growth.sent);
        let mut broadcast = false;
        if growth.sent == 0 {
            growth.message = Grow { round, sons, ..growth.message.clone() };
            broadcast = !growth.message.sons.is_empty();
            growth.sent = round.max(1);
        } else if sons.iter().any(|s| !growth.message.sons.contains(s)) {
            // A late count brought a son with someone to admit (its subtree lost its father
            // and counts through this sensor now): the growth goes there too.
            growth.message.sons = sons;
            broadcast = true;
        } else if since_sent >= retry {
            let sons = &growth.message.sons;
            let son_waiting = sons.iter().any(|s| {
                !growth.grown.contains(s)
                    && domain.iter().find(|p| p.id == *s).and_then(|p| p.digest).is_none_or(|d| {
                        d.session != id || d.attempt != attempt || d.phase == Phase::Electing || d.parent != Some(me)
                    })
            });
            let unreported = sons.iter().any(|s| !growth.grown.contains(s)) && since_sent >= 16 * retry;
            broadcast = son_waiting || unreported;
        }
        if !broadcast && waiting_admitted && round.saturating_sub(growth.since) >= retry && since_sent >= retry {
            broadcast = true;
        }
        if broadcast {
            growth.message.round = round;
            growth.sent = round;
            send(outbox, self.me, Destination::Broadcast, ProtocolMessage::Grow(growth.message.clone()));
        }
        let admitted = growth.message.admitted.binary_search(&me).is_ok();
        self.admit(session, admitted);
        let Some(growth) = session.growth.as_mut() else { return };
        if !passes_on {
            return;
        }
        // A named son that vanished (crashed, or out of radio range), or that grows under
        // another father that named it too, is not waited for.
        let elsewhere = |s: &AgentId| match input.peers.iter().find(|p| p.id == *s) {
            None => true,
            Some(p) => p.digest.is_some_and(|d| {
                d.session == id
                    && d.attempt == attempt
                    && d.phase != Phase::Electing
                    && d.parent.is_some_and(|f| f != me)
            }),
        };
        if !growth.message.sons.iter().all(|s| growth.grown.contains(s) || elsewhere(s)) {
            return;
        }
        let Some(father) = growth.father else {
            // The seed: done, unless late counts show donor sensors it did not know of when it
            // won, and it would have given more with them; then another attempt gives them.
            if gift(&session.plan, &session.election.tally) > session.given {
                let next = session.attempt + 1;
                self.begin_attempt(session, next, input);
            } else {
                session.phase = Phase::Done;
            }
            return;
        };
        let father_digest = domain.iter().find(|p| p.id == father).and_then(|p| p.digest);
        let acknowledged =
            father_digest.is_some_and(|d| d.session == id && d.attempt == attempt && d.heard & heard_bit(self.me) != 0);
        let again = match growth.reported {
            None => true,
            Some(sent) => {
                let since = round.saturating_sub(sent);
                (!acknowledged && since >= retry) || since >= 16 * retry
            }
        };
        if again && !(acknowledged && growth.reported.is_some()) {
            growth.reported = Some(round);
            send(
                outbox,
                self.me,
                Destination::To(father),
                ProtocolMessage::Grown(Grown { session: id, attempt, round }),
            );
        }
    }

    /// After its session ended: a donor sensor still in the donor joins if a `Grow` of the
    /// session's won attempt admits it (its father crashed during the growth, and the seed's
    /// `Done` outran the admission to its subtree); a sensor that grew in it tells admitted
    /// neighbours still in the donor, every `retry_rounds` while it lingers.
    fn admit_late<'m>(
        &mut self,
        input: &SggpInput<'_>,
        messages: impl Iterator<Item = (AgentId, &'m ProtocolMessage)>,
        outbox: &mut Vec<Envelope>,
    ) {
        let Some((session, attempt)) = self.finished else { return };
        for (_, message) in messages {
            let ProtocolMessage::Grow(grow) = message else { continue };
            let ours = grow.session == session && grow.attempt == attempt;
            if ours && self.group == session.donor && grow.admitted.binary_search(&self.me).is_ok() {
                self.group = session.receiver;
                self.admission = Some((grow.clone(), 0));
            }
        }
        if self.linger_until == 0 {
            self.admission = None;
            return;
        }
        let Some((grow, told)) = self.admission.as_mut() else { return };
        let waiting = input.peers.iter().any(|p| admitted_in_donor(p, grow));
        if waiting && (*told == 0 || input.round.saturating_sub(*told) >= self.config.retry_rounds) {
            *told = input.round;
            let message = Grow { round: input.round, sons: Vec::new(), ..grow.clone() };
            send(outbox, self.me, Destination::Broadcast, ProtocolMessage::Grow(message));
        }
    }

    /// The session is done: merges go on with their next part or the remainder's switch.
    fn finish(&mut self, session: Session, input: &SggpInput<'_>) {
        self.finished = Some((session.id, session.attempt));
        self.linger_until = input.round + self.config.linger_rounds;
        self.admission = session.growth.filter(|g| !g.message.admitted.is_empty()).map(|g| (g.message, 0));
        if self.group != session.id.donor {
            return;
        }
        if let Some(next) = session.plan.next {
            self.start(next, input);
        } else if let Some(remainder) = session.plan.remainder {
            self.group = remainder;
        }
    }
}

/// Whether `peer` is on `grow`'s admission list and still in the donor (not told yet).
fn admitted_in_donor(peer: &Peer, grow: &Grow) -> bool {
    peer.group == grow.session.donor && grow.admitted.binary_search(&peer.id).is_ok()
}

/// Whether one of `peers` is growing in `attempt` of `session`: the seed of that attempt won.
fn growing_in<'p>(session: SessionId, attempt: u16, mut peers: impl Iterator<Item = &'p Peer>) -> bool {
    peers.any(|p| p.digest.is_some_and(|d| d.session == session && d.attempt == attempt && d.phase == Phase::Growing))
}

fn send(outbox: &mut Vec<Envelope>, from: AgentId, to: Destination, message: ProtocolMessage) {
    outbox.push(Envelope { from, to, body: Body::Protocol(message) });
}
