//! Seed election with extinction, and the count tree it builds. Every sensor of the session's
//! domain keeps the best candidate it has heard of (the border sensor nearest the new target,
//! ties to the smaller id) and the anchor (the border sensor farthest from it, ties to the
//! smaller id). Both waves spread one hop per round; the seed's wave builds a tree (each
//! sensor's father: its neighbour of the lowest id among those one generation nearer the
//! seed), the anchor's gives every sensor its hops from the anchor. Counts flow back up the
//! tree; a candidate wins only when every sensor of the domain has agreed on it and counted,
//! and it counts more live donor sensors than the donor keeps. A beaten candidate's wave dies
//! out, because the sensors next to a better one never agree with it.

use crate::sggp::session::{heard_bit, Candidate, Digest, Phase, SessionId};
use crate::sggp::tally::{Key, Tally};
use crate::sggp::Peer;
use crate::AgentId;
use std::collections::BTreeMap;

/// A generation not yet known.
pub const UNKNOWN_GENERATION: u16 = u16::MAX;

/// One sensor's election state in one attempt.
#[derive(Debug, Clone)]
pub struct Election {
    /// Its own candidacy (a border sensor of the donor), fixed for the attempt.
    pub candidate: Option<Candidate>,
    /// The best candidate heard of.
    pub best: Option<Candidate>,
    /// The anchor heard of (the farthest candidate).
    pub far: Option<Candidate>,
    /// Its generation in the best candidate's tree.
    pub generation: u16,
    /// Its hops from the anchor.
    pub far_generation: u16,
    /// Its father in that tree.
    pub parent: Option<AgentId>,
    /// Whether its count is sent (its place in the tree is then fixed).
    pub locked: bool,
    /// Counts received, by sender, for the current best and anchor. All of them go into this
    /// sensor's own count, also those of former sons (they vanished, or count through another
    /// father now): counts only grow, and a sensor counted twice counts once.
    pub counts: BTreeMap<AgentId, Tally>,
    /// The number of each count held, by sender.
    pub numbers: BTreeMap<AgentId, u16>,
    /// The newest count number each sender's digest announced.
    pub announced: BTreeMap<AgentId, u16>,
    /// The number of this sensor's own last count (0: none yet in this attempt).
    pub number: u16,
    /// Its children when it counted, by id.
    pub children: Vec<AgentId>,
    /// Its own count (the tally of its subtree), once locked.
    pub tally: Tally,
    /// Its growth key (`None`: a relay), measured when it last counted.
    pub key: Option<Key>,
    /// Round in which it last sent its count.
    pub count_sent: Option<u64>,
    /// A count it holds changed (or it learnt of an earlier win) since it last counted: its
    /// next count must hold it, so a counted sensor counts again.
    pub recount: bool,
    /// Whether it knows that an earlier attempt of the session was won, from the start of the
    /// attempt or learnt since (its counts say so: [`Tally::earlier_win`]).
    pub earlier_win: bool,
}

/// What a candidate needs to end the election (see [`Election::step`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Thresholds {
    /// What the donor keeps: the candidate wins with more live donor sensors counted.
    pub keep: usize,
    /// The live donor sensors counted that let it end the session with nothing to give (a
    /// majority of the donor's nominal size); after an earlier win, `keep` of them and relays
    /// (`may_end`).
    pub to_end: usize,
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
pub fn near_digests(peers: &[&Peer], session: SessionId, attempt: u16) -> Vec<(AgentId, Digest)> {
    peers
        .iter()
        .filter(|p| p.near)
        .filter_map(|p| p.digest.filter(|d| d.session == session && d.attempt == attempt).map(|d| (p.id, d)))
        .collect()
}

/// The hops from the seed and from the anchor of each of `near` (for [`Key::measure`]).
pub fn hops_of(near: &[(AgentId, Digest)]) -> impl Iterator<Item = (u16, u16)> + Clone + '_ {
    near.iter().map(|(_, d)| (d.generation, d.far_generation))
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

impl Election {
    /// A fresh attempt with the sensor's own candidacy, knowing or not that an earlier attempt
    /// of the session was won.
    pub fn new(candidate: Option<Candidate>, earlier_win: bool) -> Self {
        Self {
            candidate,
            best: candidate,
            far: candidate,
            generation: UNKNOWN_GENERATION,
            far_generation: UNKNOWN_GENERATION,
            parent: None,
            locked: false,
            counts: BTreeMap::new(),
            numbers: BTreeMap::new(),
            announced: BTreeMap::new(),
            number: 0,
            children: Vec::new(),
            tally: Tally::default(),
            key: None,
            count_sent: None,
            recount: false,
            earlier_win,
        }
    }

    /// One round of the election for sensor `me` among the domain `peers` (their digests; the
    /// near ones are its neighbours, the others only keep tree edges and carry counts),
    /// `counting_me`: whether `me` is a donor sensor (counted) or a relay, `thresholds.keep`:
    /// what the donor keeps. The candidate wins when more than `keep` live donor sensors are counted:
    /// the plans keep at least half of the donor less one (`2·(keep + 1) > base`), so two
    /// disjoint parts of it can never both win. If the donor holds no more than it keeps,
    /// there is nothing to give and the session ends without a seed, once at least `thresholds.to_end`
    /// live donor sensors are counted (a majority of the donor's nominal size, so that a
    /// pocket cut off from the rest does not end the session for everyone; once a sensor of
    /// the count knew of an earlier win, when the donor may hold less than that, `keep` of
    /// them and the relays: `may_end`).
    pub fn step(
        &mut self,
        me: AgentId,
        session: SessionId,
        attempt: u16,
        peers: &[&Peer],
        counting_me: bool,
        thresholds: Thresholds,
    ) -> ElectionStep {
        let Thresholds { keep, to_end } = thresholds;
        let digest_of = |p: &&Peer| p.digest.filter(|d| d.session == session && d.attempt == attempt);
        let digests: Vec<(AgentId, Digest)> = peers.iter().filter_map(|p| digest_of(p).map(|d| (p.id, d))).collect();
        let near = near_digests(peers, session, attempt);
        let best = digests.iter().fold(self.best, |a, (_, d)| Candidate::best(a, d.best));
        let far = digests.iter().fold(self.far, |a, (_, d)| farthest(a, d.far));
        // The two waves are independent: a new best restarts the tree, a new anchor the hops
        // from it; either restarts the count.
        if best != self.best || far != self.far {
            self.locked = false;
            self.counts.clear();
            self.numbers.clear();
            self.announced.clear();
            self.children.clear();
            self.count_sent = None;
            if best != self.best {
                self.generation = UNKNOWN_GENERATION;
                self.parent = None;
            }
            if far != self.far {
                self.far_generation = UNKNOWN_GENERATION;
            }
            self.best = best;
            self.far = far;
        }
        let (Some(best), Some(far)) = (self.best, self.far) else { return ElectionStep::Wait };
        for (id, d) in &digests {
            if d.best == Some(best) && d.far == Some(far) && d.counted > 0 {
                let seen = self.announced.entry(*id).or_insert(0);
                *seen = (*seen).max(d.counted);
            }
        }
        // Whether this sensor holds the count `d` says its sender holds to.
        let holds = |id: &AgentId, d: &Digest| d.counted != 0 && self.numbers.get(id) == Some(&d.counted);
        // Count again when the count sent no longer holds: the father is gone (crashed, or out
        // of radio range), a son is gone, counts through another father now or counts again
        // (its digest no longer shows the count held), or a new son names this sensor; so a
        // recount climbs to the seed before it wins whenever the digests outrun the counts.
        // Not once this sensor has won. Tree edges hold while the other end is heard at all
        // (in radio range), not only within the active range, so the tree does not flicker
        // with the range.
        let present = |id: &AgentId| peers.iter().any(|p| p.id == *id);
        let still_son = |id: &AgentId| {
            present(id)
                && digests.iter().find(|(p, _)| p == id).is_none_or(|(p, d)| d.parent == Some(me) && holds(p, d))
        };
        let new_son =
            digests.iter().any(|(id, d)| d.parent == Some(me) && d.best == Some(best) && !self.children.contains(id));
        let stale = self.parent.is_some_and(|f| !present(&f))
            || !self.children.iter().all(still_son)
            || new_son
            || self.recount;
        if self.locked && stale && best.id != me {
            self.locked = false;
            self.recount = false;
        }
        // Hops from the seed and from the anchor, as the neighbours' digests say now. A counted
        // sensor whose growth key changed (its hops, or the levels of its neighbours: a
        // neighbour crashed, moved away or counted again) counts again with the new one, so
        // the keys the seed holds are those of the graph as it is; the newest measurement of
        // a sensor wins in every union of counts ([`Tally::of`]). Its father stays while it is
        // present.
        let nearest = near
            .iter()
            .filter(|(_, d)| d.best == Some(best) && d.generation != UNKNOWN_GENERATION)
            .min_by_key(|(id, d)| (d.generation, *id));
        let generation =
            if best.id == me { 0 } else { nearest.map_or(UNKNOWN_GENERATION, |(_, d)| d.generation.saturating_add(1)) };
        let far_generation = if far.id == me {
            0
        } else {
            near.iter()
                .filter(|(_, d)| d.far == Some(far))
                .map(|(_, d)| d.far_generation)
                .filter(|&g| g != UNKNOWN_GENERATION)
                .min()
                .map_or(UNKNOWN_GENERATION, |g| g.saturating_add(1))
        };
        // The growth key at these hops, among the neighbours' levels as their digests say now.
        let key = counting_me.then(|| Key::measure(generation, far_generation, hops_of(&near)));
        let moved = match (self.key, key) {
            (Some(counted), Some(now)) => counted != now,
            _ => generation != self.generation || far_generation != self.far_generation,
        };
        if self.locked && best.id != me && moved {
            self.locked = false;
        }
        if !self.locked {
            self.parent = if best.id == me { None } else { nearest.map(|(id, _)| *id) };
            self.generation = generation;
            self.far_generation = far_generation;
        }
        if self.locked || self.generation == UNKNOWN_GENERATION || self.far_generation == UNKNOWN_GENERATION {
            return ElectionStep::Wait;
        }
        let mut children = Vec::new();
        for peer in peers {
            if !peer.near {
                // A sensor that hears this one within its own range may count through it.
                if let Some(d) = digest_of(peer).filter(|d| d.parent == Some(me) && d.best == Some(best)) {
                    if !holds(&peer.id, &d) || d.far != Some(far) {
                        return ElectionStep::Wait;
                    }
                    children.push(peer.id);
                }
                continue;
            }
            let Some(d) = digest_of(peer) else { return ElectionStep::Wait };
            if d.best != Some(best) || d.far != Some(far) || d.far_generation == UNKNOWN_GENERATION {
                return ElectionStep::Wait;
            }
            if d.parent == Some(me) {
                if !holds(&peer.id, &d) {
                    return ElectionStep::Wait;
                }
                children.push(peer.id);
            } else if d.counted == 0 && d.generation > self.generation {
                return ElectionStep::Wait;
            }
        }
        // A son's count held must hold every sensor that names the son its father: one that
        // just chose it makes the son count again, and that count must not be overtaken by
        // this one (the son's digest shows its recount a round after this sensor saw why).
        let behind = digests.iter().any(|(id, d)| {
            d.best == Some(best)
                && d.far == Some(far)
                && d.parent
                    .is_some_and(|c| children.contains(&c) && !self.counts.get(&c).is_some_and(|t| t.contains(*id)))
        });
        if behind {
            return ElectionStep::Wait;
        }
        // Not locked here, so `key` is the one at the hops just taken; it is measured for the
        // count about to be sent (number + 1).
        let tally = self.tally_of(me, key.map(|k| (k, self.number + 1)), &present);
        // Held sensors (known only through vanished senders) may be gone: they size the gift
        // but never make the majority; the candidate waits for them to count again.
        let nothing_to_give = tally.total() <= keep;
        if best.id == me
            && ((!nothing_to_give && tally.live() <= keep) || (nothing_to_give && !may_end(&tally, keep, to_end)))
        {
            return ElectionStep::Wait;
        }
        self.locked = true;
        self.recount = false;
        self.number += 1;
        self.key = key;
        self.children = children;
        self.tally = tally.clone();
        match self.parent {
            Some(father) if best.id != me => ElectionStep::Count(father, tally),
            _ if nothing_to_give => ElectionStep::Nothing,
            _ => ElectionStep::Won(tally),
        }
    }

    /// The count of sensor `me` with key `key` (and the number of the count that measured it)
    /// over every count it holds (those of senders no longer `present` as held:
    /// [`Tally::held`]).
    pub fn tally_of(&self, me: AgentId, key: Option<(Key, u16)>, present: &dyn Fn(&AgentId) -> bool) -> Tally {
        let mut tally = Tally::of(me, key, self.counts.iter().map(|(id, count)| (count, present(id))));
        tally.earlier_win |= self.earlier_win;
        tally
    }

    /// Takes count number `number` from `from` for candidate `seed` and anchor `anchor`
    /// (ignored unless they are the ones this sensor holds, or older than the one it has).
    pub fn hear_count(&mut self, from: AgentId, seed: AgentId, anchor: AgentId, number: u16, tally: &Tally) {
        let ours = self.best.is_some_and(|b| b.id == seed) && self.far.is_some_and(|f| f.id == anchor);
        if !ours || self.numbers.get(&from).is_some_and(|&n| n >= number) {
            return;
        }
        self.numbers.insert(from, number);
        let changed = self.counts.insert(from, tally.clone()).is_none_or(|old| old != *tally);
        // Counted already, or not yet counted again: either way its next count must hold it
        // (a sensor that unlocked and then learnt of the win forwards it late).
        if changed {
            self.recount = true;
        }
    }

    /// The mask of senders whose newest count (as their digests announce it) this sensor holds.
    pub fn heard(&self) -> u64 {
        self.numbers
            .iter()
            .filter(|(id, n)| self.announced.get(id).is_none_or(|a| a <= n))
            .fold(0, |mask, (&id, _)| mask | heard_bit(id))
    }

    /// Whether the count sent to the father should go again this round: the father's digest
    /// (`father`) shows it still electing the same candidate without this sensor's count
    /// after `retry` rounds, or `16·retry` rounds passed anyway (a mask bit shared by two ids).
    pub fn count_again(&self, me: AgentId, round: u64, father: Option<&Digest>, retry: u64) -> bool {
        let (Some(sent), Some(father)) = (self.count_sent, father) else { return false };
        if father.phase != Phase::Electing || father.best != self.best {
            return false;
        }
        let since = round.saturating_sub(sent);
        (father.heard & heard_bit(me) == 0 && since >= retry) || since >= 16 * retry
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sggp::session::Phase;
    use flock_core::Vec2;

    const SESSION: SessionId = SessionId { epoch: 1, part: 0, donor: 0, receiver: 1 };
    const SEED: Candidate = Candidate { distance: 10.0, id: 5 };
    const ANCHOR: Candidate = Candidate { distance: 90.0, id: 104 };

    fn peer(id: AgentId, parent: AgentId, generation: u16, counted: u16, near: bool) -> Peer {
        let digest = Digest {
            session: SESSION,
            attempt: 0,
            phase: Phase::Electing,
            best: Some(SEED),
            generation,
            parent: Some(parent),
            counted,
            far: Some(ANCHOR),
            far_generation: 8,
            heard: 0,
        };
        Peer { id, q: Vec2::zeros(), group: 0, digest: Some(digest), near }
    }

    fn count_of(ids: &[AgentId], number: u16) -> Tally {
        let key = |n| Some((Key::new(0, crate::sggp::tally::Side::Both, 3), n));
        let leaves: Vec<Tally> = ids[1..].iter().map(|&id| Tally::of(id, key(1), std::iter::empty())).collect();
        Tally::of(ids[0], key(number), leaves.iter().map(|t| (t, true)))
    }

    /// Sensor 7 (father 6, son 8) sees 16 choose 8 as its father in the round in which 8's
    /// digest still shows 8's old count: it waits for the count of 8 that holds 16, instead of
    /// passing on a count that the recount of 8 would only follow a round behind (all the way
    /// to the seed, which would win without 16's subtree).
    #[test]
    fn a_count_waits_for_the_sensors_that_just_named_a_son_their_father() {
        let thresholds = Thresholds { keep: 60, to_end: 61 };
        let mut e = Election::new(None, false);
        let father = peer(6, 5, 1, 0, true);
        let step = |e: &mut Election, peers: &[Peer]| {
            let refs: Vec<&Peer> = peers.iter().collect();
            e.step(7, SESSION, 0, &refs, true, thresholds)
        };
        assert_eq!(step(&mut e, &[father, peer(8, 7, 3, 1, true)]), ElectionStep::Wait, "8's count not held yet");
        e.hear_count(8, 5, 104, 1, &count_of(&[8], 1));
        let named = [father, peer(8, 7, 3, 1, true), peer(16, 8, 4, 0, false)];
        assert_eq!(step(&mut e, &named), ElectionStep::Wait, "16 names 8, and 8's count lacks it");
        e.hear_count(8, 5, 104, 2, &count_of(&[8, 16], 2));
        let recounted = [father, peer(8, 7, 3, 2, true), peer(16, 8, 4, 1, false)];
        match step(&mut e, &recounted) {
            ElectionStep::Count(6, tally) => assert!(tally.contains(16) && tally.contains(8) && tally.contains(7)),
            other => panic!("expected a count to 6, got {other:?}"),
        }
    }

    /// A seed with nothing to give ends the session only with a majority of the donor counted,
    /// or, after an earlier win, the keep itself in live donor sensors and relays: not with a
    /// count that missed most of the donor (18 of the 111 left after a first growth moved 5).
    #[test]
    fn nothing_to_give_ends_the_session_only_with_enough_of_the_donor_counted() {
        use crate::sggp::tally::{Member, Side};
        let count = |live: AgentId, relays: AgentId, earlier_win: bool| {
            let members = (0..live).map(|id| Member { id, key: Key::new(0, Side::Both, 1), measured: 1 }).collect();
            Tally { members, relays: (500..500 + relays).collect(), held: Vec::new(), earlier_win }
        };
        assert!(may_end(&count(61, 0, false), 60, 61));
        assert!(!may_end(&count(60, 0, false), 60, 61), "no majority of the donor");
        assert!(!may_end(&count(18, 5, true), 60, 61), "a part of the donor after an earlier win");
        assert!(may_end(&count(58, 2, true), 60, 61), "the keep, with the relays, after an earlier win");
        assert!(!may_end(&count(58, 2, false), 60, 61), "relays count only after an earlier win");
    }
}
