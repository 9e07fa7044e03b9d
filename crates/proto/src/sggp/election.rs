//! Seed election with extinction, and the count tree it builds. Every sensor of the session's
//! domain keeps the best candidate it has heard of (the border sensor nearest the new target,
//! ties to the smaller id) and the anchor (the border sensor farthest from it, ties to the
//! smaller id). Both waves spread one hop per round; the best candidate's wave builds the
//! count tree (each sensor's father: of its neighbours one generation nearer the seed, the one
//! of the smallest id, which has the paper's priority), the anchor's gives every sensor its
//! hops from the anchor. Counts flow back up the tree; a candidate wins only when every sensor
//! of the domain has agreed on it and counted, and it counts more live donor sensors than the
//! donor keeps. A beaten candidate's wave dies out, because the sensors next to a better one
//! never agree with it.

use crate::sggp::digest::{heard_bit, Candidate, Digest, Phase, SessionId};
use crate::sggp::tally::{Arrival, Key, Member, Tally};
use crate::sggp::timers::{Timer, Timers};
use crate::sggp::Peer;
use crate::AgentId;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A generation (or hops from the anchor) not yet known.
pub const UNKNOWN_GENERATION: u16 = u16::MAX;

/// One sensor's election state in one attempt.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Election {
    /// Its own candidacy (a border sensor of the donor), fixed for the attempt.
    candidate: Option<Candidate>,
    /// The best candidate heard of.
    best: Option<Candidate>,
    /// The anchor heard of (the farthest candidate).
    anchor: Option<Candidate>,
    /// Its generation in the best candidate's tree (hops from it).
    generation: u16,
    /// Its hops from the anchor.
    anchor_hops: u16,
    /// Its father in that tree.
    father: Option<AgentId>,
    /// Whether its count is sent (its place in the tree is then fixed).
    locked: bool,
    /// Counts received, by sender, for the current best and anchor. All of them go into this
    /// sensor's own count, also those of former sons (they vanished, or count through another
    /// father now): counts only grow, and a sensor counted twice counts once.
    counts: BTreeMap<AgentId, Tally>,
    /// The sequence number of each count held, by sender.
    seqs: BTreeMap<AgentId, u16>,
    /// The newest count sequence number each sender's digest announced.
    announced: BTreeMap<AgentId, u16>,
    /// The sequence number of this sensor's own last count (0: none yet in this attempt): see
    /// [`Digest::seq`].
    seq: u16,
    /// Its sons when it counted, by id.
    sons: Vec<AgentId>,
    /// Its own count (the tally of its subtree), once locked.
    tally: Tally,
    /// Its growth key (`None`: a relay), measured when it last counted.
    key: Option<Key>,
    /// A count it holds changed (or it learnt of an earlier win) since it last counted: its
    /// next count must hold it, so a counted sensor counts again.
    recount: bool,
    /// Whether it knows that an earlier attempt of the session was won, from the start of the
    /// attempt or learnt since (its counts say so: [`Tally::earlier_win`]).
    earlier_win: bool,
    /// The sensors of its last tally (members, then held ones), and the round they last
    /// changed: a candidate waits for a count that misses some of the donor to settle.
    counted_since: (Vec<AgentId>, u64),
    /// The attempt's links, by id (`None` before its first round): its near neighbours, but
    /// a link lost in the attempt comes back only once the neighbour touches the sensor
    /// ([`Peer::touching`]), so that a link hovering about the active range does not change
    /// the hops, and the keys, every time it crosses it ([`Election::links_now`]).
    links: Option<Vec<AgentId>>,
    /// Whether this sensor only passes the waves and counts on: it came into the donor after
    /// the session's change ([`Tally::passers`]).
    passing: bool,
    /// The change at which it came into the donor by a session, if it did: its counts tell
    /// so ([`Tally::came_by`]).
    came_in: Option<Arrival>,
}

/// What a candidate needs to end the election (see [`Election::step`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Thresholds<'a> {
    /// Earlier changes still bring sensors to the donor: the candidate neither wins nor ends
    /// the session ([`crate::sggp::owed`]).
    pub owed: bool,
    /// The earlier merges that owe the donor a part by the candidate's history
    /// ([`crate::sggp::owed::awaited`]): while its count shows no sensor that came by one of
    /// them, the candidate does not end the session with nothing to give, nor win while
    /// `early`.
    pub awaited: &'a [Arrival],
    /// Whether the election may still wait for what is owed to win: not in its last attempt
    /// (what never comes is not waited for).
    pub early: bool,
    /// What the donor keeps: the candidate wins with more live donor sensors counted.
    pub keep: usize,
    /// Whether the donor dissolves (a merge's part): the candidate wins with a majority of
    /// `base` counted too, however little that leaves for the later parts.
    pub dissolves: bool,
    /// The live donor sensors counted that let it end the session with nothing to give (a
    /// majority of the donor's nominal size); after an earlier win, `keep` of them and relays
    /// (`may_end`).
    pub to_end: usize,
    /// The donor's nominal size: a count of fewer (held sensors aside) misses some of it.
    pub base: usize,
    /// This round.
    pub round: u64,
    /// A candidate whose count misses some of the donor wins only once the sensors it counts
    /// have not changed for this many rounds (see [`Election::step`]).
    pub settle_rounds: u64,
}

/// What the election asks of the sensor this round.
#[derive(Debug, Clone, PartialEq)]
pub enum ElectionStep {
    /// Nothing to send.
    Wait,
    /// Send this tally to the father.
    Count(AgentId, Tally),
    /// This sensor is the candidate and has won with this count.
    Won(Tally),
    /// This sensor is the candidate and the donor holds no more than it keeps: the session
    /// ends, nothing moves.
    Nothing,
}

/// The digests of `session`'s `attempt` among the near ones of `peers` (a sensor's
/// neighbours in the paper's sense), by sender.
pub fn near_digests<'p>(peers: &[&'p Peer], session: SessionId, attempt: u16) -> Vec<(AgentId, &'p Digest)> {
    peers.iter().filter(|p| p.near).filter_map(|p| attempt_digest(p, session, attempt)).collect()
}

/// `peer`'s digest of `session`'s `attempt`, with its id, if it tells one.
fn attempt_digest<'b>(peer: &Peer<'b>, session: SessionId, attempt: u16) -> Option<(AgentId, &'b Digest)> {
    peer.digest.filter(|d| d.session == session && d.attempt == attempt).map(|d| (peer.id, d))
}

/// Whether `id` is among the attempt's `links` (sorted by id).
fn linked(links: &[AgentId], id: AgentId) -> bool {
    links.binary_search(&id).is_ok()
}

/// The generation and the hops from the anchor of each of `near` (for [`Key::measure`]).
pub fn hops_of<'a>(near: &'a [(AgentId, &'a Digest)]) -> impl Iterator<Item = (u16, u16)> + Clone + 'a {
    near.iter().map(|(_, d)| (d.generation, d.anchor_hops))
}

/// Whether a seed whose count `tally` holds no more than `keep` may end the session with
/// nothing to give: it counted `to_end` live donor sensors (a majority of the donor's nominal
/// size), or, once its count knows of an earlier win (sensors moved, so the donor may hold
/// less than a majority), the keep itself in live donor sensors and relays. Not a small pocket
/// cut off from the rest, nor a count that missed so much of the donor while the tree changed
/// that it holds less than the keep.
fn may_end(tally: &Tally, keep: usize, to_end: usize) -> bool {
    tally.live() >= to_end || (tally.earlier_win && tally.live() + tally.relays.len() >= keep)
}

/// Whether `a` is farther than `b` (the anchor's order: larger distance, then smaller id).
fn farther(a: &Candidate, b: &Candidate) -> bool {
    a.distance > b.distance || (a.distance == b.distance && a.id < b.id)
}

fn farthest(a: Option<Candidate>, b: Option<Candidate>) -> Option<Candidate> {
    match (a, b) {
        (Some(x), Some(y)) => Some(if farther(&y, &x) { y } else { x }),
        (x, None) => x,
        (None, y) => y,
    }
}

/// What the neighbours say of one attempt in one round.
struct View<'p> {
    /// The attempt.
    session: SessionId,
    attempt: u16,
    /// Every neighbour heard (its id is present).
    peers: &'p [&'p Peer<'p>],
    /// The attempt's links ([`Election::links`]): the near neighbours.
    links: &'p [AgentId],
    /// Their digests of the attempt, by sender.
    digests: &'p [(AgentId, &'p Digest)],
    /// Those of the near ones (the neighbours in the paper's sense, linked in the attempt).
    near: &'p [(AgentId, &'p Digest)],
}

impl<'p> View<'p> {
    /// The view of `peers`, its digests kept in `buffer` (emptied first).
    fn of(
        peers: &'p [&'p Peer<'p>],
        (session, attempt): (SessionId, u16),
        links: &'p [AgentId],
        buffer: &'p mut Vec<(AgentId, &'p Digest)>,
    ) -> Self {
        buffer.clear();
        buffer.extend(peers.iter().filter_map(|p| attempt_digest(p, session, attempt)));
        let all = buffer.len();
        buffer.extend(peers.iter().filter(|p| linked(links, p.id)).filter_map(|p| attempt_digest(p, session, attempt)));
        let (digests, near) = buffer.split_at(all);
        View { session, attempt, peers, links, digests, near }
    }

    /// Whether `peer` is a near neighbour in the attempt.
    fn is_near(&self, peer: &Peer) -> bool {
        linked(self.links, peer.id)
    }

    /// The digest of the attempt that `peer` tells, if any.
    fn digest_of<'q>(&self, peer: &'q Peer) -> Option<&'q Digest> {
        peer.digest.filter(|d| d.session == self.session && d.attempt == self.attempt)
    }

    /// Whether `id` is heard at all (in radio range): tree edges hold while it is.
    fn present(&self, id: &AgentId) -> bool {
        self.peers.iter().any(|p| p.id == *id)
    }

    /// The digest of `id` of the attempt.
    fn digest(&self, id: AgentId) -> Option<&Digest> {
        self.digests.iter().find(|(p, _)| *p == id).map(|&(_, d)| d)
    }
}

/// The hops a sensor would take this round: its father and generation in the best
/// candidate's tree, its hops from the anchor.
struct Hops {
    father: Option<AgentId>,
    generation: u16,
    anchor_hops: u16,
}

impl Election {
    /// A fresh attempt with the sensor's own candidacy, knowing or not that an earlier attempt
    /// of the session was won.
    pub fn new(candidate: Option<Candidate>, earlier_win: bool) -> Self {
        Self {
            candidate,
            best: candidate,
            anchor: candidate,
            generation: UNKNOWN_GENERATION,
            anchor_hops: UNKNOWN_GENERATION,
            father: None,
            locked: false,
            counts: BTreeMap::new(),
            seqs: BTreeMap::new(),
            announced: BTreeMap::new(),
            seq: 0,
            sons: Vec::new(),
            tally: Tally::default(),
            key: None,
            recount: false,
            earlier_win,
            counted_since: (Vec::new(), 0),
            links: None,
            passing: false,
            came_in: None,
        }
    }

    /// The same election for a sensor that came into the donor at change `came_in` (by a
    /// session, or `None`).
    pub fn came_in(self, came_in: Option<Arrival>) -> Self {
        Self { came_in, ..self }
    }

    /// The same election for a sensor that only passes waves and counts on: its tallies name
    /// it a passer.
    pub fn passing(self) -> Self {
        Self { passing: true, ..self }
    }

    /// Whether this sensor only passes waves and counts on ([`Election::passing`]).
    pub fn is_passing(&self) -> bool {
        self.passing
    }

    /// One round of the election for sensor `me` among the domain `peers` (their digests; the
    /// near ones are its neighbours, the others only keep tree edges and carry counts) of
    /// the attempt `(session, attempt)`. `counting_me`: whether `me` is a donor sensor (counted) or a
    /// relay; `thresholds.keep`: what the donor keeps. The candidate wins when more than `keep`
    /// live donor sensors are counted: the plans keep at least half of the donor less one
    /// (`2·(keep + 1) > base`), so two disjoint parts of it can never both win. A merge's part
    /// wins with a majority of `base` too (`thresholds.dissolves`): a donor that holds less
    /// than its nominal size (crashed sensors, an earlier gift that fell short) then gives its
    /// parts what it can, leaving each next part a majority ([`crate::sggp::growth::gift`]),
    /// instead of every part but the last ending with nothing (33 sensors, five targets at
    /// once and three crashed: the first part's receiver, which the crashes had already cut
    /// short, ended 6 against 11). Two disjoint majorities cannot both win either. If the donor
    /// holds no more than it keeps, there is nothing to give and the session ends without a
    /// seed, once at least `thresholds.to_end` live donor sensors are counted (a majority of
    /// the donor's nominal size, so that a pocket cut off from the rest does not end the
    /// session for everyone; once a sensor of the count knew of an earlier win, when the donor
    /// may hold less than that, `keep` of them and the relays: `may_end`). A new best
    /// candidate or anchor restarts the count, and disarms [`Timer::Count`].
    pub fn step(
        &mut self,
        me: AgentId,
        (session, attempt): (SessionId, u16),
        peers: &[&Peer],
        counting_me: bool,
        thresholds: Thresholds<'_>,
        timers: &mut Timers,
    ) -> ElectionStep {
        let links = self.links_now(peers);
        let mut buffer = Vec::with_capacity(2 * peers.len());
        let view = View::of(peers, (session, attempt), &links, &mut buffer);
        let step = self.step_in(me, &view, counting_me, thresholds, timers);
        self.links = Some(links);
        step
    }

    /// The attempt's links this round, from those of the last ([`Election::links`]): the near
    /// neighbours that were linked, or touch the sensor now; in the attempt's first round,
    /// every near one.
    fn links_now(&mut self, peers: &[&Peer]) -> Vec<AgentId> {
        let before = self.links.take();
        let kept = |p: &&&Peer| p.near && (p.touching || before.as_ref().is_none_or(|l| linked(l, p.id)));
        let mut links: Vec<AgentId> = peers.iter().filter(kept).map(|p| p.id).collect();
        links.sort_unstable();
        links
    }

    /// [`Election::step`] on the round's view of the neighbours.
    fn step_in(
        &mut self,
        me: AgentId,
        view: &View<'_>,
        counting_me: bool,
        thresholds: Thresholds<'_>,
        timers: &mut Timers,
    ) -> ElectionStep {
        if self.follow_waves(view) {
            timers.disarm(Timer::Count);
        }
        let (Some(best), Some(anchor)) = (self.best, self.anchor) else { return ElectionStep::Wait };
        self.note_announced(view, best, anchor);
        if self.locked && best.id != me && self.tree_changed(me, view, best) {
            self.locked = false;
            self.recount = false;
        }
        let hops = self.hops(me, view, best, anchor);
        // The growth key at these hops, among the neighbours' levels as their digests say now.
        let key = counting_me.then(|| Key::measure(hops.generation, hops.anchor_hops, hops_of(view.near)));
        if self.locked && best.id != me && self.key_moved(key, &hops) {
            self.locked = false;
        }
        if !self.locked {
            self.father = hops.father;
            self.generation = hops.generation;
            self.anchor_hops = hops.anchor_hops;
        }
        if self.locked || self.generation == UNKNOWN_GENERATION || self.anchor_hops == UNKNOWN_GENERATION {
            return ElectionStep::Wait;
        }
        let Some(sons) = self.sons_ready(me, view, best, anchor) else { return ElectionStep::Wait };
        let since_change = thresholds.round.saturating_sub(view.session.epoch);
        self.conclude(me, best, key, (sons, since_change), &|id| view.present(id), thresholds)
    }

    /// Takes the best candidate and the anchor the digests tell of. The two waves are
    /// independent: a new best restarts the tree, a new anchor the hops from it; either
    /// restarts the count. Whether it restarted.
    fn follow_waves(&mut self, view: &View<'_>) -> bool {
        let best = view.digests.iter().fold(self.best, |a, (_, d)| Candidate::best(a, d.best));
        let anchor = view.digests.iter().fold(self.anchor, |a, (_, d)| farthest(a, d.anchor));
        if best == self.best && anchor == self.anchor {
            return false;
        }
        self.locked = false;
        self.counts.clear();
        self.seqs.clear();
        self.announced.clear();
        self.sons.clear();
        if best != self.best {
            self.generation = UNKNOWN_GENERATION;
            self.father = None;
        }
        if anchor != self.anchor {
            self.anchor_hops = UNKNOWN_GENERATION;
        }
        self.best = best;
        self.anchor = anchor;
        true
    }

    /// Notes the newest count each neighbour's digest announces for these waves.
    fn note_announced(&mut self, view: &View<'_>, best: Candidate, anchor: Candidate) {
        for (id, d) in view.digests {
            if d.best == Some(best) && d.anchor == Some(anchor) && d.seq > 0 {
                let seen = self.announced.entry(*id).or_insert(0);
                *seen = (*seen).max(d.seq);
            }
        }
    }

    /// Whether this sensor holds the count `d` says its sender `id` holds to.
    fn holds(&self, id: AgentId, d: &Digest) -> bool {
        d.seq != 0 && self.seqs.get(&id) == Some(&d.seq)
    }

    /// Whether the count sent no longer holds, so a counted sensor counts again: the father is
    /// gone (crashed, or out of radio range), a son is gone, counts through another father now
    /// or counts again (its digest no longer shows the count held), a new son names this
    /// sensor, or a count it holds changed; so a recount climbs to the seed before it wins
    /// whenever the digests outrun the counts. Tree edges hold while the other end is heard at
    /// all (in radio range), not only within the active range, so the tree does not flicker
    /// with the range.
    fn tree_changed(&self, me: AgentId, view: &View<'_>, best: Candidate) -> bool {
        let still_son = |id: &AgentId| {
            view.present(id) && view.digest(*id).is_none_or(|d| d.father == Some(me) && self.holds(*id, d))
        };
        let new_son =
            view.digests.iter().any(|(id, d)| d.father == Some(me) && d.best == Some(best) && !self.sons.contains(id));
        self.father.is_some_and(|f| !view.present(&f)) || !self.sons.iter().all(still_son) || new_son || self.recount
    }

    /// The father, generation and hops from the anchor that the near neighbours' digests give
    /// now: the father is the near neighbour of the smallest generation, ties to the smaller id
    /// (the paper's priority).
    fn hops(&self, me: AgentId, view: &View<'_>, best: Candidate, anchor: Candidate) -> Hops {
        let nearest = view
            .near
            .iter()
            .filter(|(_, d)| d.best == Some(best) && d.generation != UNKNOWN_GENERATION)
            .min_by_key(|(id, d)| (d.generation, *id));
        let generation =
            if best.id == me { 0 } else { nearest.map_or(UNKNOWN_GENERATION, |(_, d)| d.generation.saturating_add(1)) };
        let anchor_hops = if anchor.id == me {
            0
        } else {
            view.near
                .iter()
                .filter(|(_, d)| d.anchor == Some(anchor))
                .map(|(_, d)| d.anchor_hops)
                .filter(|&g| g != UNKNOWN_GENERATION)
                .min()
                .map_or(UNKNOWN_GENERATION, |g| g.saturating_add(1))
        };
        let father = if best.id == me { None } else { nearest.map(|(id, _)| *id) };
        Hops { father, generation, anchor_hops }
    }

    /// Whether a counted sensor's growth key changed (its hops, or the levels of its
    /// neighbours: a neighbour crashed, moved away or counted again): it counts again with the
    /// new one, so the keys the seed holds are those of the graph as it is; the newest
    /// measurement of a sensor wins in every union of counts ([`Tally::of`]). Its father stays
    /// while it is present.
    fn key_moved(&self, key: Option<Key>, hops: &Hops) -> bool {
        match (self.key, key) {
            (Some(counted), Some(now)) => counted != now,
            _ => hops.generation != self.generation || hops.anchor_hops != self.anchor_hops,
        }
    }

    /// The sons whose counts this sensor holds, if it may count now: every near neighbour
    /// agrees on both waves, and each son's count held holds every sensor that names the son
    /// its father. A sensor that just chose a son makes it count again, and that count must not
    /// be overtaken by this one (the son's digest shows its recount a round after this sensor
    /// saw why). A far neighbour (one that hears this sensor within its own range) may count
    /// through it too.
    fn sons_ready(&self, me: AgentId, view: &View<'_>, best: Candidate, anchor: Candidate) -> Option<Vec<AgentId>> {
        let mut sons = Vec::new();
        for peer in view.peers {
            let digest = view.digest_of(peer);
            if !view.is_near(peer) {
                if let Some(d) = digest.filter(|d| d.father == Some(me) && d.best == Some(best)) {
                    if !self.holds(peer.id, d) || d.anchor != Some(anchor) {
                        return None;
                    }
                    sons.push(peer.id);
                }
                continue;
            }
            let d = digest?;
            if d.best != Some(best) || d.anchor != Some(anchor) || d.anchor_hops == UNKNOWN_GENERATION {
                return None;
            }
            if d.father == Some(me) {
                if !self.holds(peer.id, d) {
                    return None;
                }
                sons.push(peer.id);
            } else if d.seq == 0 && d.generation > self.generation {
                return None;
            }
        }
        let behind = view.digests.iter().any(|(id, d)| {
            d.best == Some(best)
                && d.anchor == Some(anchor)
                && d.father.is_some_and(|c| sons.contains(&c) && !self.counts.get(&c).is_some_and(|t| t.contains(*id)))
        });
        (!behind).then_some(sons)
    }

    /// Counts, if the thresholds let it: the candidate itself waits until it may win or end
    /// the session. `key` is the one at the hops just taken, measured for the count about to be
    /// sent, `since_change` rounds after the session's change ([`Election::next_seq`]). Held
    /// sensors (known only through vanished senders) may be gone: they size the gift but never
    /// make the majority; the candidate waits for them to count again.
    fn conclude(
        &mut self,
        me: AgentId,
        best: Candidate,
        key: Option<Key>,
        (sons, since_change): (Vec<AgentId>, u64),
        present: &dyn Fn(&AgentId) -> bool,
        Thresholds { owed, awaited, early, keep, dissolves, to_end, base, round, settle_rounds }: Thresholds<'_>,
    ) -> ElectionStep {
        let seq = self.next_seq(since_change);
        let tally = self.tally_of(me, key.map(|k| (k, seq)), present);
        let gives = |counted: usize| counted > keep || (dissolves && counted > base / 2);
        let nothing_to_give = !gives(tally.total());
        let awaiting = awaited.iter().any(|c| tally.came_by.binary_search(c).is_err());
        if best.id == me
            && ((!nothing_to_give && (!gives(tally.live()) || !self.settled(&tally, base, round, settle_rounds)))
                || (nothing_to_give && (!may_end(&tally, keep, to_end) || awaiting))
                || (awaiting && early)
                || owed)
        {
            return ElectionStep::Wait;
        }
        self.locked = true;
        self.recount = false;
        self.seq = seq;
        self.key = key;
        self.sons = sons;
        self.tally = tally.clone();
        match self.father {
            Some(father) if best.id != me => ElectionStep::Count(father, tally),
            _ if nothing_to_give => ElectionStep::Nothing,
            _ => ElectionStep::Won(tally),
        }
    }

    /// Whether the candidate's count `tally` may win as it is in `round`: it holds the whole
    /// donor (`base` sensors, none held), or the sensors it counts have not changed for
    /// `settle_rounds`. A sensor that lost its father to a crash counts again through another,
    /// after the hops around it have settled, and climbs to the candidate some rounds later:
    /// a seed that won without it kept it with keys that no longer hold, and it was often left
    /// behind among admitted sensors (a pocket cut from the donor).
    fn settled(&mut self, tally: &Tally, base: usize, round: u64, settle_rounds: u64) -> bool {
        let counted = || tally.members.iter().map(|m| m.id).chain(tally.held.iter().copied());
        if !self.counted_since.0.iter().copied().eq(counted()) {
            self.counted_since = (counted().collect(), round);
        }
        let complete = tally.held.is_empty() && tally.total() + tally.relays.len() >= base;
        complete || round >= self.counted_since.1.saturating_add(settle_rounds)
    }

    /// The count of sensor `me` with key `key` (and the sequence number of the count that
    /// measured it) over every count it holds (those of senders no longer `present` as held:
    /// [`Tally::held`]).
    fn tally_of(&self, me: AgentId, key: Option<(Key, u16)>, present: &dyn Fn(&AgentId) -> bool) -> Tally {
        let own = key.map(|(key, seq)| Member { id: me, key, seq, father: self.father });
        let counts = self.counts.iter().map(|(id, count)| (count, present(id)));
        let mut tally = match (own, self.passing) {
            (None, true) => Tally::passing(me, counts),
            (own, _) => Tally::of(me, own, counts),
        }
        .came_in(self.came_in);
        tally.earlier_win |= self.earlier_win;
        tally
    }

    /// After the win, a count that changed since this sensor counted (a sensor lost its
    /// father to a crash and counted again through this one, or the count was still on its
    /// way): this sensor counts again, with `sons`, `since_change` rounds after the session's
    /// change ([`Election::next_seq`]), so the count goes on up to the seed.
    /// `relay`: it joined the receiver in an earlier attempt. Its own key is the one of its
    /// last count; a donor sensor that had not counted again yet measures it now, among its
    /// `near` neighbours. `present`: whether a sender is still heard. Called when
    /// [`Election::recount_due`]; the new count is [`Election::tally`].
    pub fn count_late(
        &mut self,
        me: AgentId,
        (sons, since_change): (Vec<AgentId>, u64),
        relay: bool,
        near: &[(AgentId, &Digest)],
        present: &dyn Fn(&AgentId) -> bool,
    ) {
        self.recount = false;
        let seq = self.next_seq(since_change);
        let known = self.generation != UNKNOWN_GENERATION && self.anchor_hops != UNKNOWN_GENERATION;
        // The key of its last count keeps that count's number; one measured now, this one's.
        let own = match self.key {
            Some(key) => Some((key, self.seq)),
            None if !relay && known => Some((Key::measure(self.generation, self.anchor_hops, hops_of(near)), seq)),
            None => None,
        };
        self.key = own.map(|(key, _)| key);
        self.tally = self.tally_of(me, own, present);
        self.sons = sons;
        self.seq = seq;
        self.locked = true;
    }

    /// The sequence number of a count made `since_change` rounds after the session's change:
    /// above the last one, and at least `since_change + 1`, so that the counts of a sensor
    /// that crashed and restarted are newer than those its fathers hold from its earlier life
    /// ([`Digest::seq`]).
    fn next_seq(&self, since_change: u64) -> u16 {
        let from_round = u16::try_from(since_change.saturating_add(1)).unwrap_or(u16::MAX);
        self.seq.saturating_add(1).max(from_round)
    }

    /// Whether a count changed since this sensor last counted (see [`Election::count_late`]).
    pub fn recount_due(&self) -> bool {
        self.recount
    }

    /// Takes count `seq` from `from` for candidate `seed` and anchor `anchor` (ignored unless
    /// they are the ones this sensor holds, or older than the one it has).
    pub fn hear_count(&mut self, from: AgentId, seed: AgentId, anchor: AgentId, seq: u16, tally: &Tally) {
        let ours = self.best.is_some_and(|b| b.id == seed) && self.anchor.is_some_and(|f| f.id == anchor);
        if !ours || self.seqs.get(&from).is_some_and(|&n| n >= seq) {
            return;
        }
        self.seqs.insert(from, seq);
        let changed = self.counts.insert(from, tally.clone()).is_none_or(|old| old != *tally);
        // Counted already, or not yet counted again: either way its next count must hold it
        // (a sensor that unlocked and then learnt of the win forwards it late).
        if changed {
            self.recount = true;
        }
    }

    /// Learns that an earlier attempt of the session was won (sensors moved): the count must
    /// say so, so a counted sensor counts again.
    pub fn learn_earlier_win(&mut self) {
        self.earlier_win = true;
        self.recount = true;
    }

    /// The mask of senders whose newest count (as their digests announce it) this sensor holds.
    pub fn heard(&self) -> u64 {
        self.seqs
            .iter()
            .filter(|(id, n)| self.announced.get(id).is_none_or(|a| a <= n))
            .fold(0, |mask, (&id, _)| mask | heard_bit(id))
    }

    /// Whether the count this sensor sent is still waited for by its father (`father`: its
    /// digest): `None` if not (no digest, or the father no longer elects the same candidate),
    /// else whether the father's digest lacks it ([`Timers::resend_due`] sends it again).
    pub fn count_unacknowledged(&self, me: AgentId, father: Option<&Digest>) -> Option<bool> {
        let father = father.filter(|f| f.phase == Phase::Electing && f.best == self.best)?;
        Some(father.heard & heard_bit(me) == 0)
    }

    /// Its own candidacy.
    pub fn candidate(&self) -> Option<Candidate> {
        self.candidate
    }

    /// The best candidate heard of.
    pub fn best(&self) -> Option<Candidate> {
        self.best
    }

    /// The anchor heard of.
    pub fn anchor(&self) -> Option<Candidate> {
        self.anchor
    }

    /// Its generation in the best candidate's tree.
    pub fn generation(&self) -> u16 {
        self.generation
    }

    /// Its hops from the anchor.
    pub fn anchor_hops(&self) -> u16 {
        self.anchor_hops
    }

    /// Its father in the count tree.
    pub fn father(&self) -> Option<AgentId> {
        self.father
    }

    /// The sequence number of its last count.
    pub fn seq(&self) -> u16 {
        self.seq
    }

    /// The sequence number of the count it holds to (its place in the tree is fixed), 0 while
    /// it is not counted: what its digest announces.
    pub fn seq_held(&self) -> u16 {
        if self.locked {
            self.seq
        } else {
            0
        }
    }

    /// Its own count (its subtree's), as last sent.
    pub fn tally(&self) -> &Tally {
        &self.tally
    }

    /// Whether it knows that an earlier attempt of the session was won.
    pub fn earlier_win(&self) -> bool {
        self.earlier_win
    }

    /// The senders of the counts it holds, by id.
    pub fn counted(&self) -> impl Iterator<Item = AgentId> + '_ {
        self.counts.keys().copied()
    }

    /// Every sender whose count it holds in this attempt, with that count: its sons when it
    /// counted and its former sons (one that chose another father since). Its own count is
    /// the union of them all, so the seed may admit sensors of a former son's subtree, and
    /// the growth has to pass through that son to reach them.
    pub fn counts(&self) -> impl Iterator<Item = (AgentId, &Tally)> {
        self.counts.iter().map(|(c, t)| (*c, t))
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::sggp::digest::Phase;
    use crate::sggp::owed::NOT_OWED;
    use crate::TargetId;
    use flock_core::Vec2;

    const SESSION: SessionId = SessionId {
        epoch: 1,
        step: 0,
        part: 0,
        donor: TargetId(0),
        receiver: TargetId(1),
        before: crate::sggp::TargetSet(1 << 0),
    };
    const SEED: Candidate = Candidate { distance: 10.0, id: AgentId(5) };
    const ANCHOR: Candidate = Candidate { distance: 90.0, id: AgentId(104) };

    /// A peer in the attempt (its digest lives as long as the test process: a few bytes).
    fn peer(id: AgentId, father: AgentId, generation: u16, seq: u16, near: bool) -> Peer<'static> {
        let digest = Digest {
            session: SESSION,
            attempt: 0,
            phase: Phase::Electing,
            ran_out: false,
            best: Some(SEED),
            generation,
            father: Some(father),
            seq,
            anchor: Some(ANCHOR),
            anchor_hops: 8,
            heard: 0,
            pocket: None,
            owed: NOT_OWED,
        };
        Peer {
            id,
            q: Vec2::zeros(),
            group: TargetId(0),
            digest: Some(Box::leak(Box::new(digest))),
            progress: None,
            near,
            touching: near,
        }
    }

    /// The thresholds of a split of 120 sensors keeping 60, in `round`, nothing owed.
    fn split_of_120(round: u64) -> Thresholds<'static> {
        Thresholds {
            owed: false,
            awaited: &[],
            early: true,
            keep: 60,
            dissolves: false,
            to_end: 61,
            base: 120,
            round,
            settle_rounds: 0,
        }
    }

    fn count_of(ids: &[AgentId], seq: u16) -> Tally {
        let key =
            |seq| Some(Member { id: ids[0], key: Key::new(0, crate::sggp::tally::Side::Both, 3), seq, father: None });
        let leaves: Vec<Tally> = ids[1..].iter().map(|&id| Tally::of(id, key(1), std::iter::empty())).collect();
        Tally::of(ids[0], key(seq), leaves.iter().map(|t| (t, true)))
    }

    /// Sensor 7 (father 6, son 8) sees 16 choose 8 as its father in the round in which 8's
    /// digest still shows 8's old count: it waits for the count of 8 that holds 16, instead of
    /// passing on a count that the recount of 8 would only follow a round behind (all the way
    /// to the seed, which would win without 16's subtree).
    #[test]
    fn a_count_waits_for_the_sensors_that_just_named_a_son_their_father() {
        let thresholds = split_of_120(0);
        let mut e = Election::new(None, false);
        let father = peer(AgentId(6), AgentId(5), 1, 0, true);
        let step = |e: &mut Election, peers: &[Peer]| {
            let refs: Vec<&Peer> = peers.iter().collect();
            e.step(AgentId(7), (SESSION, 0), &refs, true, thresholds, &mut Timers::default())
        };
        assert_eq!(
            step(&mut e, &[father, peer(AgentId(8), AgentId(7), 3, 1, true)]),
            ElectionStep::Wait,
            "8's count not held yet"
        );
        e.hear_count(AgentId(8), AgentId(5), AgentId(104), 1, &count_of(&[AgentId(8)], 1));
        let named = [father, peer(AgentId(8), AgentId(7), 3, 1, true), peer(AgentId(16), AgentId(8), 4, 0, false)];
        assert_eq!(step(&mut e, &named), ElectionStep::Wait, "16 names 8, and 8's count lacks it");
        e.hear_count(AgentId(8), AgentId(5), AgentId(104), 2, &count_of(&[AgentId(8), AgentId(16)], 2));
        let recounted = [father, peer(AgentId(8), AgentId(7), 3, 2, true), peer(AgentId(16), AgentId(8), 4, 1, false)];
        match step(&mut e, &recounted) {
            ElectionStep::Count(AgentId(6), tally) => {
                assert!(tally.contains(AgentId(16)) && tally.contains(AgentId(8)) && tally.contains(AgentId(7)))
            }
            other => panic!("expected a count to 6, got {other:?}"),
        }
    }

    /// Sensor 8 counts through 7, crashes, restarts and counts again with nothing of its
    /// earlier life (a hop deeper now): 7 takes the new count, whose number is above the one 7
    /// holds from before the crash, and passes 8's new key on. When each life numbered its
    /// counts from 1, 7 ignored the new ones (no newer than the one it held) and, once the
    /// earlier life had counted twice, waited for ever (schedule 1684 of the fault study:
    /// sensor 43 restarted at round 773, and the seed was never ready again).
    #[test]
    fn a_restarted_sensor_counts_anew_and_its_father_takes_it() {
        let thresholds = split_of_120;
        // A count of 8, in a life that began at `round`, through 7 at `generation`.
        let life = |round: u64, generation: u16| {
            let mut son = Election::new(None, false);
            let peers = [peer(AgentId(7), AgentId(6), generation, 0, true)];
            let refs: Vec<&Peer> = peers.iter().collect();
            let mut step =
                |round| son.step(AgentId(8), (SESSION, 0), &refs, true, thresholds(round), &mut Timers::default());
            match step(round) {
                ElectionStep::Count(AgentId(7), tally) => (son.seq(), tally),
                other => panic!("expected a count to 7, got {other:?}"),
            }
        };
        let key_of_8 = |tally: &Tally| tally.members.iter().find(|m| m.id == AgentId(8)).map(|m| m.key);
        let father = peer(AgentId(6), AgentId(5), 1, 0, true);
        let mut e = Election::new(None, false);
        let step = |e: &mut Election, round: u64, son_seq: u16| {
            let peers = [father, peer(AgentId(8), AgentId(7), 3, son_seq, true)];
            let refs: Vec<&Peer> = peers.iter().collect();
            e.step(AgentId(7), (SESSION, 0), &refs, true, thresholds(round), &mut Timers::default())
        };
        assert_eq!(step(&mut e, 39, 0), ElectionStep::Wait, "the waves come first");
        let (before, first_life) = life(40, 2);
        e.hear_count(AgentId(8), AgentId(5), AgentId(104), before, &first_life);
        assert!(matches!(step(&mut e, 41, before), ElectionStep::Count(AgentId(6), _)));
        let (after, second_life) = life(90, 3);
        assert_ne!(key_of_8(&first_life), key_of_8(&second_life));
        assert!(after > before, "count {after} of the new life after {before}");
        e.hear_count(AgentId(8), AgentId(5), AgentId(104), after, &second_life);
        match step(&mut e, 92, after) {
            ElectionStep::Count(AgentId(6), tally) => assert_eq!(key_of_8(&tally), key_of_8(&second_life)),
            other => panic!("expected 7 to count on, got {other:?}"),
        }
    }

    /// A candidate whose count holds the whole donor wins at once; one whose count misses a
    /// sensor waits until the sensors it counts have not changed for `settle_rounds`, and a
    /// sensor that comes into its count starts the wait again.
    #[test]
    fn a_count_that_misses_some_of_the_donor_wins_only_once_it_has_settled() {
        let thresholds = |round| Thresholds {
            owed: false,
            awaited: &[],
            early: true,
            keep: 2,
            dissolves: false,
            to_end: 3,
            base: 5,
            round,
            settle_rounds: 10,
        };
        // The seed 5 and its son 6, whose digest holds to its count `seq`.
        let step = |e: &mut Election, round: u64, seq: u16| {
            let son = [peer(AgentId(6), AgentId(5), 1, seq, true)];
            let refs: Vec<&Peer> = son.iter().collect();
            e.step(AgentId(5), (SESSION, 0), &refs, true, thresholds(round), &mut Timers::default())
        };
        let count = |e: &mut Election, seq: u16, ids: &[u32]| {
            let ids: Vec<AgentId> = ids.iter().copied().map(AgentId).collect();
            e.hear_count(AgentId(6), AgentId(5), AgentId(104), seq, &count_of(&ids, seq));
        };
        let mut whole = Election::new(Some(SEED), false);
        assert_eq!(step(&mut whole, 99, 1), ElectionStep::Wait, "the anchor's wave comes first");
        count(&mut whole, 1, &[6, 7, 8, 9]);
        assert!(matches!(step(&mut whole, 100, 1), ElectionStep::Won(t) if t.total() == 5), "the whole donor");

        let mut missing = Election::new(Some(SEED), false);
        step(&mut missing, 99, 1);
        count(&mut missing, 1, &[6, 7, 8]);
        assert_eq!(step(&mut missing, 100, 1), ElectionStep::Wait, "one of five missing");
        assert_eq!(step(&mut missing, 105, 1), ElectionStep::Wait);
        count(&mut missing, 2, &[6, 7, 10]);
        assert_eq!(step(&mut missing, 109, 2), ElectionStep::Wait, "sensor 10 came into the count at 109");
        assert_eq!(step(&mut missing, 118, 2), ElectionStep::Wait);
        assert!(matches!(step(&mut missing, 119, 2), ElectionStep::Won(t) if t.total() == 4), "settled since 109");
    }

    /// A candidate that knows of an earlier merge owing the donor a part waits while its count
    /// shows no sensor that came by that merge: early in the election it neither wins nor
    /// ends; later it may win but still not end with nothing to give.
    #[test]
    fn a_candidate_waits_for_a_part_an_earlier_merge_owes_the_donor() {
        let part = ((10u64, 0u16), crate::TargetId(3));
        let merge = [part];
        let thresholds = |early: bool, keep: usize| Thresholds {
            owed: false,
            awaited: &merge,
            early,
            keep,
            dissolves: false,
            to_end: 3,
            base: 5,
            round: 100,
            settle_rounds: 0,
        };
        let run = |early: bool, keep: usize, came_by: &[Arrival]| {
            let mut e = Election::new(Some(SEED), false);
            let son = [peer(AgentId(6), AgentId(5), 1, 1, true)];
            let refs: Vec<&Peer> = son.iter().collect();
            e.step(AgentId(5), (SESSION, 0), &refs, true, thresholds(early, keep), &mut Timers::default());
            let mut count = count_of(&[AgentId(6), AgentId(7), AgentId(8), AgentId(9)], 1);
            count.came_by = came_by.to_vec();
            e.hear_count(AgentId(6), AgentId(5), AgentId(104), 1, &count);
            e.step(AgentId(5), (SESSION, 0), &refs, true, thresholds(early, keep), &mut Timers::default())
        };
        assert_eq!(run(true, 2, &[]), ElectionStep::Wait, "early, the part not come");
        assert!(matches!(run(true, 2, &[part]), ElectionStep::Won(_)), "the part came");
        assert!(matches!(run(false, 2, &[]), ElectionStep::Won(_)), "late: it wins with what it has");
        assert_eq!(run(false, 5, &[]), ElectionStep::Wait, "nothing to give: it does not end");
        assert_eq!(run(false, 5, &[part]), ElectionStep::Nothing);
    }

    /// A seed with nothing to give ends the session only with a majority of the donor counted,
    /// or, after an earlier win, the keep itself in live donor sensors and relays: not with a
    /// count that missed most of the donor (18 of the 111 left after a first growth moved 5).
    #[test]
    fn nothing_to_give_ends_the_session_only_with_enough_of_the_donor_counted() {
        use crate::sggp::tally::Side;
        let count = |live: u32, relays: u32, earlier_win: bool| {
            let members = (0..live)
                .map(|id| Member { id: AgentId(id), key: Key::new(0, Side::Both, 1), seq: 1, father: None })
                .collect();
            Tally {
                members,
                relays: (500..500 + relays).map(AgentId).collect(),
                passers: Vec::new(),
                held: Vec::new(),
                earlier_win,
                came_by: Vec::new(),
            }
        };
        assert!(may_end(&count(61, 0, false), 60, 61));
        assert!(!may_end(&count(60, 0, false), 60, 61), "no majority of the donor");
        assert!(!may_end(&count(18, 5, true), 60, 61), "a part of the donor after an earlier win");
        assert!(may_end(&count(58, 2, true), 60, 61), "the keep, with the relays, after an earlier win");
        assert!(!may_end(&count(58, 2, false), 60, 61), "relays count only after an earlier win");
    }
}
