//! The growth of a won attempt: the seed's admission travels down the count tree in `Grow`
//! messages (each names the sons that pass it on: direct brothers of each other), every
//! admitted donor sensor joins the new group, and `Grown` reports climb back to the seed.

use crate::envelope::Destination;
use crate::sggp::election::near_digests;
use crate::sggp::growth::{admitted, gift, sons_to_grow};
use crate::sggp::machine::SggpInput;
use crate::sggp::messages::{Grow, Grown, ProtocolMessage, MAX_SONS};
use crate::sggp::session::{Growth, Place, Session, Stage};
use crate::sggp::tally::Tally;
use crate::sggp::timers::Timer;
use crate::sggp::{heard_bit, Digest, Peer, Phase, SessionId, Sggp};
use crate::{AgentId, TargetId};

impl Sggp {
    /// A protocol message of this sensor's session (others are ignored).
    pub(super) fn hear(&mut self, session: &mut Session, round: u64, from: AgentId, message: &ProtocolMessage) {
        if message.session() != session.id || message.attempt() != session.attempt {
            return;
        }
        match message {
            ProtocolMessage::Count(count) => {
                session.election.hear_count(from, count.seed, count.anchor, count.seq, &count.tally);
            }
            ProtocolMessage::Grow(grow) => self.hear_grow(session, round, from, grow),
            ProtocolMessage::Grown(_) => {
                if let Stage::Growing(g) = &mut session.stage {
                    g.grown.insert(from);
                }
            }
        }
    }

    /// Any `Grow` of the attempt tells of the seed's win (only one seed wins an attempt);
    /// being named in it makes the sender this sensor's father in the growth, which then
    /// passes it on to its own sons and reports back. An admitted donor sensor joins in the
    /// round's growth step ([`Sggp::grow`]).
    fn hear_grow(&mut self, session: &mut Session, round: u64, from: AgentId, grow: &Grow) {
        // A donor sensor the `Grow` admits takes its sender as father in the growth even when
        // not named (its count went another way: a former son, or its father counted again
        // after the win): the sender then waits for its report, so the seed ends the session
        // only once every admitted sensor it reaches has joined.
        let admitted = grow.admitted.binary_search(&self.me).is_ok();
        let adopted = self.group == session.id.donor && admitted;
        let named = (adopted || grow.sons.contains(&self.me)).then_some(from);
        let place = named.map_or(Place::Overheard { from }, |father| Place::Son { father });
        // Its place was taken in this round and not acted on yet (its growth step arms the
        // `Grow` timer): the growth reached it now, or it was named now after it overheard.
        let unacted = !self.timers.is_armed(Timer::Grow);
        match &mut session.stage {
            Stage::Electing => self.start_growth(session, place, grow.clone(), round),
            Stage::Growing(g)
                if g.message.admitted.is_empty()
                    || (matches!(g.place, Place::Overheard { .. } | Place::Told) && named.is_some())
                    || (unacted && named.is_some_and(|f| g.father().is_some_and(|mine| f < mine))) =>
            {
                // Told of the win by a digest only, or named after it overheard: the admission
                // and the father come with this message. Of the fathers heard in the round it
                // takes its place, the smallest id: the inbox's order differs between the
                // runtimes (a neighbour a round ahead is heard first over shared memory).
                g.place = place;
                g.message = grow.clone();
                self.timers.disarm(Timer::Grow);
            }
            Stage::Growing(g)
                if g.father() == Some(from) && (named.is_some() || admitted) && self.timers.is_armed(Timer::Grown) =>
            {
                // The father asks again: it has not seen this sensor grow; report anew unless
                // its digest acknowledges the report ([`Sggp::report`]). An admitted sensor that
                // took the sender for its father unnamed is asked so too (it waits for its
                // report as for a named son's).
                self.timers.backdate(Timer::Grown, round, self.config.retry_rounds);
            }
            _ => {}
        }
    }

    /// Joins the receiver if this sensor is a donor sensor of the session, `admitted`, and
    /// touches the receiver: it is the seed, or a neighbour in the receiver is
    /// [`Peer::touching`]. An admitted sensor that motion took beyond the active range of the
    /// receiver's sensors (its father in the count tree, heard, but stretched past the range)
    /// waits until it touches one again, so the receiver grows connected. Whether it is in
    /// place: joined now or before, or not to join.
    fn admit(&mut self, session: &mut Session, admitted: bool, input: &SggpInput<'_>) -> bool {
        let donor = self.group == session.id.donor && !session.joined;
        if donor && admitted && (session.is_seed() || touches(input, session.id.receiver)) {
            self.join(session.id);
            session.joined = true;
        }
        !(donor && admitted) || session.joined
    }

    /// The seed won with `tally`: it gives away what it counted above the plan's keep
    /// ([`gift`]), the donor sensors of the smallest growth keys.
    pub(super) fn win(&mut self, session: &mut Session, tally: &Tally, input: &SggpInput<'_>, domain: &[&Peer]) {
        let give = gift(&session.plan, tally);
        self.won = Some((session.id, session.attempt));
        let Some(admitted) = admitted(tally, self.me, give) else {
            session.end();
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
        self.start_growth(session, Place::Seed { given: give }, grow, input.round);
        self.grow(session, input, domain);
    }

    /// A count that arrives after the growth began (a sensor lost its father to a crash and
    /// counted again through this one, or the count was still on its way when this sensor
    /// learnt of the win) goes on up to the seed, which then knows of donor sensors it did not
    /// count ([`Sggp::grow`] begins another attempt if it would have given more with them).
    pub(super) fn recount_late(&mut self, session: &mut Session, input: &SggpInput<'_>, domain: &[&Peer]) {
        if !session.election.recount_due() {
            return;
        }
        let me = self.me;
        // Its sons: the senders of its counts whose digests name it, or name no father because
        // they learnt of the win without being named in a `Grow` (their count father is then
        // this sensor, as their count says).
        let names_me = |d: &Digest| d.father == Some(me) || (d.father.is_none() && d.phase == Phase::Growing);
        let sons: Vec<AgentId> = session
            .election
            .counted()
            .filter(|c| domain.iter().any(|p| p.id == *c && p.digest.is_some_and(names_me)))
            .collect();
        // A relay joined in an earlier attempt: it is not on this attempt's list.
        let relay = session.passing()
            || (session.joined && session.growth().is_none_or(|g| g.message.admitted.binary_search(&me).is_err()));
        let near = near_digests(domain, session.id, session.attempt);
        let present = |id: &AgentId| input.peers.iter().any(|p| p.id == *id);
        let since_change = input.round.saturating_sub(session.id.epoch);
        session.election.count_late(me, (sons, since_change), relay, &near, &present);
        self.timers.arm(Timer::Count, input.round);
        if let (Some(father), false) = (session.election.father(), session.is_seed()) {
            let count = self.count(session, input.round, session.election.tally().clone());
            self.send(Destination::To(father), count);
        }
    }

    /// Growing: pass the growth on to the sons (and tell admitted neighbours that are still
    /// waiting), join if admitted, and once every son has grown, report to the father (the
    /// seed: end the session, or begin another attempt for what late counts showed).
    pub(super) fn grow(&mut self, session: &mut Session, input: &SggpInput<'_>, domain: &[&Peer]) {
        let Stage::Growing(growth) = &session.stage else { return };
        let passes_on = growth.passes_on();
        let mut sons =
            if passes_on { sons_to_grow(&growth.message.admitted, session.election.counts()) } else { Vec::new() };
        sons.truncate(MAX_SONS);
        if let Some(message) = self.grow_message(session, sons, input.round, domain) {
            self.send(Destination::Broadcast, ProtocolMessage::Grow(message));
            // A sensor that only overheard the growth and passes the admission on to a waiting
            // admitted neighbour may be taken for father by it: it becomes a son of the sensor
            // it overheard, so that the neighbour's report climbs on to the seed. Otherwise
            // the report stopped with it, and the neighbour's former father, which took the
            // neighbour for handled elsewhere, ended the growth early (181 sensors: six of
            // fifteen joined; 61 sensors: two of ten).
            if let Stage::Growing(growth) = &mut session.stage {
                if let Place::Overheard { from } = growth.place {
                    growth.place = Place::Son { father: from };
                }
            }
        }
        let Stage::Growing(growth) = &session.stage else { return };
        let admitted = growth.message.admitted.binary_search(&self.me).is_ok();
        let in_place = self.admit(session, admitted, input);
        let Stage::Growing(growth) = &session.stage else { return };
        // An admitted sensor not joined yet reports nothing: the growth is not over for it.
        if !in_place || !passes_on || !self.sons_grown(session.id, session.attempt, growth, input) {
            return;
        }
        match growth.place {
            Place::Seed { given } => {
                // Done, unless late counts show donor sensors it did not know of when it won,
                // and it would have given more with them; then another attempt gives them.
                if gift(&session.plan, session.election.tally()) > given {
                    self.begin_attempt(session, session.attempt + 1, input);
                } else {
                    session.end();
                }
            }
            Place::Son { father } => self.report(session, father, input.round, domain),
            Place::Overheard { .. } | Place::Told => {}
        }
    }

    /// The `Grow` to broadcast this round, if any: the first (to `sons`), again with a new son
    /// (a late count brought one with someone to admit: its subtree lost its father and counts
    /// through this sensor now), again when a son waits for it, or to admitted neighbours that
    /// are still waiting (their father is gone, or they count through a sensor the growth does
    /// not pass).
    fn grow_message(
        &mut self,
        session: &mut Session,
        sons: Vec<AgentId>,
        round: u64,
        domain: &[&Peer],
    ) -> Option<Grow> {
        let (id, attempt, retry, me) = (session.id, session.attempt, self.config.retry_rounds, self.me);
        let Stage::Growing(growth) = &mut session.stage else { return None };
        let waiting_admitted = domain.iter().any(|p| admitted_waiting(p, &growth.message, attempt));
        let since_sent = self.timers.since(Timer::Grow, round).unwrap_or(round);
        let mut broadcast = if !self.timers.is_armed(Timer::Grow) {
            growth.message = Grow { round, sons, ..growth.message.clone() };
            self.timers.arm(Timer::Grow, round);
            !growth.message.sons.is_empty()
        } else if sons.iter().any(|s| !growth.message.sons.contains(s)) {
            growth.message.sons = sons;
            true
        } else {
            let son_waiting = growth.message.sons.iter().any(|s| {
                !growth.grown.contains(s)
                    && domain.iter().find(|p| p.id == *s).and_then(|p| p.digest).is_none_or(|d| {
                        d.session != id || d.attempt != attempt || d.phase == Phase::Electing || d.father != Some(me)
                    })
            });
            let unreported = growth.message.sons.iter().any(|s| !growth.grown.contains(s));
            self.timers.resend_due(Timer::Grow, round, retry, son_waiting, unreported)
        };
        let held = self.timers.since(Timer::Growth, round).is_some_and(|rounds| rounds >= retry);
        if !broadcast && waiting_admitted && held && since_sent >= retry {
            broadcast = true;
        }
        if !broadcast {
            return None;
        }
        growth.message.round = round;
        self.timers.arm(Timer::Grow, round);
        Some(growth.message.clone())
    }

    /// Whether every son named in `growth` has reported `Grown`, or is not waited for: it
    /// vanished (crashed, or out of radio range), or grows under another father that named
    /// it too; whether every neighbour growing under this sensor unnamed (admitted, it took
    /// this sensor's `Grow` for its father's) has reported too; and whether no admitted
    /// neighbour is still in the donor, telling of the attempt (it has yet to hear the
    /// admission, which this sensor sends again: [`Sggp::grow_message`]).
    fn sons_grown(&self, id: SessionId, attempt: u16, growth: &Growth, input: &SggpInput<'_>) -> bool {
        let me = self.me;
        let waiting =
            |p: &Peer| unreported_adopter(p, growth, attempt, me) || admitted_waiting(p, &growth.message, attempt);
        if input.peers.iter().any(waiting) {
            return false;
        }
        // Another father reports the son's subtree on if it is the seed or a son itself (one
        // heard growing with no father only overheard the growth: until it becomes a son, its
        // adopted sons' reports go nowhere).
        let of_attempt = |d: &Digest| d.session == id && d.attempt == attempt;
        let reports = |f: AgentId| match input.peers.iter().find(|p| p.id == f) {
            None => true,
            Some(p) => p.digest.is_some_and(|d| {
                of_attempt(d) && d.phase == Phase::Growing && (d.father.is_some() || d.best.is_some_and(|b| b.id == f))
            }),
        };
        let elsewhere = |s: &AgentId| match input.peers.iter().find(|p| p.id == *s) {
            None => true,
            Some(p) => p.digest.is_some_and(|d| {
                of_attempt(d) && d.phase != Phase::Electing && d.father.is_some_and(|f| f != me && reports(f))
            }),
        };
        growth.message.sons.iter().all(|s| growth.grown.contains(s) || elsewhere(s))
    }

    /// Reports `Grown` to `father` (again while its digest does not acknowledge it).
    fn report(&mut self, session: &Session, father: AgentId, round: u64, domain: &[&Peer]) {
        let (id, attempt) = (session.id, session.attempt);
        let father_digest = domain.iter().find(|p| p.id == father).and_then(|p| p.digest);
        let of_attempt = |d: &Digest| d.session == id && d.attempt == attempt;
        let acknowledged = father_digest.is_some_and(|d| of_attempt(d) && d.heard & heard_bit(self.me) != 0);
        // The acknowledgement is a bit per id modulo 64, which another son's report may have
        // set: while the father still grows, the report goes again every `STALE_RETRIES`
        // retries anyway.
        let father_growing = father_digest.is_some_and(|d| of_attempt(d) && d.phase == Phase::Growing);
        let first = !self.timers.is_armed(Timer::Grown);
        if first || self.timers.resend_due(Timer::Grown, round, self.config.retry_rounds, !acknowledged, father_growing)
        {
            self.timers.arm(Timer::Grown, round);
            self.send(Destination::To(father), ProtocolMessage::Grown(Grown { session: id, attempt, round }));
        }
    }
}

/// Whether the sensor of `input` touches `group`: a neighbour in it is [`Peer::touching`].
pub(super) fn touches(input: &SggpInput<'_>, group: TargetId) -> bool {
    input.peers.iter().any(|p| p.touching && p.group == group)
}

/// Whether `peer` is on `grow`'s admission list and still in the donor (not told yet).
pub(super) fn admitted_in_donor(peer: &Peer, grow: &Grow) -> bool {
    peer.group == grow.session.donor && grow.admitted.binary_search(&peer.id).is_ok()
}

/// Whether `peer` grows under `me` in `growth`'s attempt (it names `me` for its father) and has
/// not reported to it.
fn unreported_adopter(peer: &Peer, growth: &Growth, attempt: u16, me: AgentId) -> bool {
    !growth.grown.contains(&peer.id)
        && peer.digest.is_some_and(|d| {
            d.session == growth.message.session
                && d.attempt == attempt
                && d.phase == Phase::Growing
                && d.father == Some(me)
        })
}

/// Whether `peer` is admitted by `grow` and still in the donor, telling of the session in
/// `attempt` or an earlier one: it has yet to hear its admission, or to touch the receiver.
fn admitted_waiting(peer: &Peer, grow: &Grow, attempt: u16) -> bool {
    admitted_in_donor(peer, grow) && peer.digest.is_some_and(|d| d.session == grow.session && d.attempt <= attempt)
}
