//! A session's round: what the neighbours' digests and the timers say, then the election of
//! the attempt's seed; a won attempt's growth is in `growing.rs`.

use crate::envelope::Destination;
use crate::sggp::election::{ElectionStep, Thresholds, UNKNOWN_GENERATION};
use crate::sggp::machine::{growing_in, mates_digests, SggpInput};
use crate::sggp::messages::{Count, Grow, ProtocolMessage};
use crate::sggp::owed::{awaited, bringing_session, brings, owed_hops, NOT_OWED};
use crate::sggp::plan::plan;
use crate::sggp::progress::key_of;
use crate::sggp::session::{Growth, Place, Session, Stage};
use crate::sggp::tally::{Arrival, Tally};
use crate::sggp::timers::Timer;
use crate::sggp::{Candidate, Digest, Peer, Phase, Sggp};

impl Sggp {
    /// One round of `session`, in order: a neighbour done with it, or with a later session of
    /// the group, ends it; a newer attempt a neighbour
    /// is in is joined, or else the timers fire; a win heard of, an earlier win learnt, or a
    /// gone source of the election's waves moves the attempt on; then the election, and the
    /// growth once won.
    pub(super) fn session_round(&mut self, session: &mut Session, input: &SggpInput<'_>) {
        let id = session.id;
        let of_session = |d: &Digest| d.session == id;
        // Done, or a later session of the sensor's group done: this one is long over (a
        // group's sessions run one after the other), and the sensor missed its end. Not a
        // neighbour whose election ran out: that end is its own. It may have begun the session
        // long before this sensor, or missed a win this one is about to hear of (138 sensors:
        // 23 that began a merge 1 100 to 1 800 rounds before the sensors its owed parts
        // brought ran it out 24 rounds after one of those won, and their `Done` ended it for
        // 27 before the news of the win reached them: 65/72 against 69/69).
        let group = self.group;
        let over = |p: &Peer| {
            p.digest.is_some_and(|d| {
                d.phase == Phase::Done
                    && ((of_session(d) && !d.ran_out)
                        || (p.group == group && d.session.donor == group && d.session.is_newer_than(&id)))
            })
        };
        // Left behind: none of its group's neighbours is in this session or an earlier one
        // of the group, and some are in a later one (it came into the group after the group
        // was done with this one, and no neighbour told it so). Not while a neighbour is
        // still in an earlier session: the one in a later session may have skipped this one
        // (it restarted after this session's change and never knew of it). An earlier session
        // that the neighbour came into the group by (it says that one is done, and lingers)
        // counts too: this one is still to come for it. A merge's last grown part brings the
        // donor's remaining sensors into the group of its remainder, not its receiver. And only
        // once the group's progress shows this session finished somewhere: neighbours in a
        // later session next to none in this one may all have followed a restarted sensor that
        // never knew of it (127 sensors: one back from a crash began target 1's split while
        // the group had target 2's still to run, its neighbours took themselves for left
        // behind, and the group skipped target 2's split: 106/21/0 against 43/42/42).
        let mates = || mates_digests(input.peers, group);
        let of_group = |d: &Digest| d.session.donor == group;
        let n = self.config.network_size;
        let into_group = |d: &Digest| {
            d.session.receiver == group
                || (d.session.is_merge() && plan(&d.session, n).is_some_and(|p| p.remainder == Some(group)))
        };
        let left_behind = group == id.donor
            && !mates().any(|d| of_session(d) || (id.is_newer_than(&d.session) && (of_group(d) || into_group(d))))
            && mates().any(|d| of_group(d) && d.session.is_newer_than(&id))
            && self.progress.reached(group, key_of(&id));
        // A later part of this merge under way next to it: this part is over (a part begins
        // only once the one before it is done), and the sensor missed its end (it came into
        // the group while the merge ran, and began from the merge's first part).
        let passed = id.is_merge()
            && mates().any(|d| {
                d.session.donor == group && d.session.change_key() == id.change_key() && d.session.part > id.part
            });
        if input.peers.iter().any(over) || left_behind || passed {
            session.end();
            return;
        }
        let newest_attempt =
            input.peers.iter().filter_map(|p| p.digest).filter(|d| of_session(d)).map(|d| d.attempt).max();
        if let Some(a) = newest_attempt.filter(|&a| a > session.attempt) {
            self.begin_attempt(session, a, input);
        } else {
            self.handle_timeout(Some(session), input);
            if matches!(session.stage, Stage::Done { .. }) {
                return;
            }
        }
        // The donor sensors that take part: in this session, or in an earlier one they will
        // finish first. One in a later session, or, once every sensor that takes part has
        // told so (`presence_rounds` into the session), in none, has none of this session to
        // come: it joined the donor after this session's change, with that change behind it.
        let early = self.timers.since(Timer::Attempt, input.round).is_none_or(|r| r < self.config.presence_rounds);
        let takes_part = |d: Option<&Digest>| d.map_or(early, |d| of_session(d) || id.is_newer_than(&d.session));
        let domain: Vec<&Peer> = input
            .peers
            .iter()
            .filter(|p| {
                (p.group == id.donor && takes_part(p.digest))
                    || (p.group == id.receiver && p.digest.is_some_and(of_session))
            })
            .collect();
        self.learn_win(session, &domain, input.round);
        self.learn_earlier_win(session, input);
        // The best candidate or the anchor is gone while electing: its wave would never end,
        // only loop (hops counted to infinity through the cycles of the graph, each a new key
        // and a recount) until the attempt timed out: another attempt begins now, without it.
        // So too when this sensor is the best and stands alone among sensors that joined: its
        // count would never gather the donor.
        let best_alone =
            || session.election.best().is_some_and(|b| b.id == self.me) && self.alone_among_joined(session, input);
        if matches!(session.stage, Stage::Electing) && (self.source_is_gone(session, input) || best_alone()) {
            self.begin_attempt(session, session.attempt + 1, input);
        }
        let member = self.group == id.donor && !session.passing();
        if matches!(session.stage, Stage::Electing) && (member || session.passing()) {
            let n = self.config.network_size;
            let sees =
                input.peers.iter().any(|p| brings(&id, group, p, &self.history, input.targets, &self.progress, n));
            let mates = input.peers.iter().filter(|p| p.group == group).filter_map(|p| p.digest);
            session.owed = owed_hops(sees, &id, mates);
            // While it hears of such a session, the election's clock stands still, up to the
            // round by which the changes before this one are over: its attempts are for
            // winning, and a donor still receiving cannot win what the plan asks of it (124
            // sensors: a merge's first sensors began it with 4 of its 41, the sessions that
            // brought the rest ran 2 000 rounds, and the election ran out for the first ones
            // before it could win; they joined the merge's last group, 42/81 against 62/62).
            let earlier = self.history.iter().filter(|c| c.key() < id.change_key());
            if session.owed != NOT_OWED && input.round < self.config.deadline_of(earlier) {
                self.timers.postpone(Timer::Attempt, 1);
            }
        }
        if matches!(session.stage, Stage::Electing) && (member || session.joined || session.passing()) {
            self.elect(session, input, &domain, member);
        }
        if matches!(session.stage, Stage::Growing(_)) {
            self.recount_late(session, input, &domain);
            self.grow(session, input, &domain);
        }
    }

    /// A neighbour in the growth of this attempt: the seed has won. Learning it from the
    /// digests (free, one hop a round), the whole donor knows the attempt is won and does not
    /// start another; the admission itself comes in a `Grow`.
    fn learn_win(&mut self, session: &mut Session, domain: &[&Peer], round: u64) {
        if !matches!(session.stage, Stage::Electing) || !growing_in(session.id, session.attempt, domain.iter().copied())
        {
            return;
        }
        let seed = session.election.best().map_or(self.me, |b| b.id);
        let told =
            Grow { session: session.id, attempt: session.attempt, round, seed, admitted: Vec::new(), sons: Vec::new() };
        self.start_growth(session, Place::Told, told, round);
    }

    /// A sensor that joined the receiver in this session (a relay: its digest is of the
    /// session), or one growing in an earlier attempt: an earlier attempt was won, and sensors
    /// moved. The count must say so (the next seed then gives only what it counts above the
    /// keep), so a counted sensor counts again. Looked for only while electing without
    /// knowing it yet.
    fn learn_earlier_win(&self, session: &mut Session, input: &SggpInput<'_>) {
        if !matches!(session.stage, Stage::Electing) || session.election.earlier_win() {
            return;
        }
        let (id, attempt) = (session.id, session.attempt);
        let learns = input.peers.iter().any(|p| {
            p.digest.is_some_and(|d| {
                d.session == id && (p.group == id.receiver || (d.attempt < attempt && d.phase == Phase::Growing))
            })
        });
        if learns {
            session.won_before = true;
            session.election.learn_earlier_win();
        }
    }

    /// Whether the source of one of the election's waves that this sensor holds is gone (the
    /// best candidate, whose wave builds the tree, or the anchor, whose wave gives the hops
    /// from it): a neighbour of it (one hop from it) no longer hears it (crashed, or out of
    /// radio range), or it is this sensor's former self (it restarted since: the candidacy the
    /// others hold is its former one), or its hops have counted up to the network's size (no
    /// path among `n` sensors is that long: the wave only loops, its source gone with every
    /// sensor one hop from it; 120 sensors, fault schedule 1474658280239633: the best and its
    /// three neighbours crashed one after another, the hops climbed past 500 and the session
    /// ran out its election with nothing moved).
    fn source_is_gone(&self, session: &Session, input: &SggpInput<'_>) -> bool {
        let election = &session.election;
        let n = self.config.network_size;
        let gone = |source: Option<Candidate>, hops: u16| {
            source.is_some_and(|c| {
                if c.id == self.me {
                    election.candidate() != Some(c)
                } else {
                    let looping = hops != UNKNOWN_GENERATION && usize::from(hops) >= n;
                    looping || (hops == 1 && !input.peers.iter().any(|p| p.id == c.id))
                }
            })
        };
        gone(election.best(), election.generation()) || gone(election.anchor(), election.anchor_hops())
    }

    /// Whether `arrival`, owed to this sensor's group by an earlier change, is over: the
    /// owing group's progress ([`crate::sggp::progress`]) has reached the session that brings
    /// it, and that news is `settle_rounds` old, so that the count has taken in what came by
    /// it (116 sensors: a seed that ended its split with nothing as soon as it heard of the
    /// merge's part, before the part's sensors were counted, kept them).
    fn brought(&self, arrival: &Arrival, round: u64) -> bool {
        let group = arrival.1;
        let Some(needed) = bringing_session(arrival, self.group, &self.history, self.config.network_size) else {
            return false;
        };
        let Some(&learnt) = self.progress_learnt.get(&group) else { return false };
        self.progress.reached(group, needed) && round.saturating_sub(learnt) >= self.config.settle_rounds
    }

    /// The election's round for a donor sensor (`member`) or a relay: count, win or end with
    /// nothing to give; then send the count again if the father's digest does not show it.
    fn elect(&mut self, session: &mut Session, input: &SggpInput<'_>, domain: &[&Peer], member: bool) {
        let (id, round) = (session.id, input.round);
        // A donor that holds no more than it keeps may still be receiving in an earlier
        // change's session: it ends with nothing to give only after an attempt's rounds, and
        // never while it hears of what is still owed to it, in any attempt (131 sensors: a
        // group ended its split with nothing in the election's last attempt as a merge's
        // remainder was on its way, and kept the 22 it should have given).
        let began = self.timers.since(Timer::Attempt, round);
        let waited = began.is_some_and(|r| r >= self.config.attempt_rounds);
        let to_end = if waited && session.owed == NOT_OWED { session.plan.base / 2 + 1 } else { usize::MAX };
        // Nor does it act while earlier changes still bring sensors to the donor (a merge's
        // parts run one after the other, and may take longer than an attempt); not in the
        // election's last attempt: what never comes is not waited for.
        let last_attempt = self.config.election_rounds() - self.config.attempt_rounds;
        let early = began.is_some_and(|r| r < last_attempt);
        let owed = session.owed != NOT_OWED && early;
        // What the candidate knows by itself that earlier changes owe the donor (only the
        // best candidate acts on it).
        let awaited = if session.election.best().is_some_and(|b| b.id == self.me) {
            let group = self.group;
            let gave = self.finished.as_ref().filter(|f| f.id.donor == group).map(|f| f.id.change_key());
            let mut owing = awaited(group, &id, &self.history, self.came_in_at().max(gave), self.config.network_size);
            owing.retain(|arrival| !self.brought(arrival, round));
            owing
        } else {
            Vec::new()
        };
        let thresholds = Thresholds {
            owed,
            awaited: &awaited,
            early,
            keep: session.plan.keep,
            dissolves: session.plan.dissolves(),
            to_end,
            base: session.plan.base,
            round,
            settle_rounds: self.config.settle_rounds,
        };
        let step = session.election.step(self.me, (id, session.attempt), domain, member, thresholds, &mut self.timers);
        match step {
            ElectionStep::Wait => {}
            ElectionStep::Nothing => {
                session.end();
                return;
            }
            ElectionStep::Count(father, tally) => {
                self.timers.arm(Timer::Count, round);
                self.send(Destination::To(father), self.count(session, round, tally));
            }
            ElectionStep::Won(tally) => self.win(session, &tally, input, domain),
        }
        if !matches!(session.stage, Stage::Electing) {
            return;
        }
        let father = session.election.father();
        let digest = father.and_then(|f| domain.iter().find(|p| p.id == f)).and_then(|p| p.digest);
        let waiting = session.election.count_unacknowledged(self.me, digest.filter(|d| d.session == id));
        let retry = self.config.retry_rounds;
        if waiting.is_some_and(|waiting| self.timers.resend_due(Timer::Count, round, retry, waiting, true)) {
            self.timers.arm(Timer::Count, round);
            if let Some(f) = father {
                let count = self.count(session, round, session.election.tally().clone());
                self.send(Destination::To(f), count);
            }
        }
    }

    /// This sensor's count message of `tally` in `round`.
    pub(super) fn count(&self, session: &Session, round: u64, tally: Tally) -> ProtocolMessage {
        let election = &session.election;
        ProtocolMessage::Count(Count {
            session: session.id,
            attempt: session.attempt,
            round,
            seed: election.best().map_or(self.me, |b| b.id),
            anchor: election.anchor().map_or(self.me, |a| a.id),
            seq: election.seq(),
            tally,
        })
    }

    /// The growth of the attempt reaches this sensor in `place`, with `message` to pass on.
    pub(super) fn start_growth(&mut self, session: &mut Session, place: Place, message: Grow, round: u64) {
        session.stage = Stage::Growing(Growth::new(place, message));
        session.won_before = true;
        self.timers.arm(Timer::Growth, round);
        self.timers.disarm(Timer::Grow);
        self.timers.disarm(Timer::Grown);
    }
}
