//! SGGP on fixed graphs, without physics: random connected α-lattice-like networks of 20 to 300
//! sensors, a new target at a random place, perfect or faulty links. The protocol must give
//! the new group exactly its share, keep both groups connected, never put a sensor in two
//! groups and act on one seed per attempt.

use flock_core::Vec2;
use flock_proto::sggp::border::INTERIOR_NEIGHBOURS;
use flock_proto::sggp::quota::split_share;
use flock_proto::sggp::{Peer, Sggp, SggpInput};
use flock_proto::{AgentId, Body, Destination, Envelope, SensedTarget, SggpConfig, TargetId};
use proptest::prelude::*;
use std::collections::{BTreeSet, VecDeque};

const SPACING: f64 = 7.5;
const RANGE: f64 = 9.0;

/// A random compact blob of `n` points of a triangular lattice (grown cell by cell from the
/// origin), jittered, with an edge between points closer than the range.
struct Network {
    q: Vec<Vec2>,
    edges: Vec<Vec<usize>>,
}

impl Network {
    /// The `n` points of a triangular lattice nearest the centre of a random ellipse (aspect
    /// up to 2, any orientation), jittered: the compact convex blob a formed flock is.
    fn grow(n: usize, seed: u64) -> Self {
        let mut rng = Lcg(seed.wrapping_mul(2654435761).wrapping_add(1));
        let aspect = 1.0 + rng.unit();
        let turn = rng.unit() * std::f64::consts::PI;
        let (c, s) = (turn.cos(), turn.sin());
        let span = (n as f64).sqrt() as i32 * 2 + 4;
        let mut cells: Vec<(f64, Vec2)> = Vec::new();
        for a in -span..=span {
            for b in -span..=span {
                let p = Vec2::new((a as f64 + 0.5 * b as f64) * SPACING, b as f64 * SPACING * 3f64.sqrt() / 2.0);
                let (u, v) = (c * p.x + s * p.y, -s * p.x + c * p.y);
                cells.push(((u / aspect).powi(2) + v * v, p));
            }
        }
        cells.sort_by(|x, y| x.0.total_cmp(&y.0));
        let q: Vec<Vec2> =
            cells.iter().take(n).map(|&(_, p)| p + Vec2::new(rng.jitter(0.4), rng.jitter(0.4))).collect();
        let edges = (0..n).map(|i| (0..n).filter(|&j| j != i && (q[i] - q[j]).norm() <= RANGE).collect()).collect();
        Self { q, edges }
    }

    fn connected(&self, members: &[usize]) -> bool {
        self.components(members).len() <= 1
    }

    fn components(&self, members: &[usize]) -> Vec<Vec<usize>> {
        let set: BTreeSet<usize> = members.iter().copied().collect();
        let mut seen = BTreeSet::new();
        let mut out = Vec::new();
        for &s in members {
            if !seen.insert(s) {
                continue;
            }
            let mut comp = vec![s];
            let mut queue = VecDeque::from([s]);
            while let Some(i) = queue.pop_front() {
                for &j in &self.edges[i] {
                    if set.contains(&j) && seen.insert(j) {
                        comp.push(j);
                        queue.push_back(j);
                    }
                }
            }
            out.push(comp);
        }
        out
    }

    fn hop_diameter(&self) -> usize {
        let n = self.q.len();
        (0..n)
            .map(|s| {
                let mut dist = vec![usize::MAX; n];
                dist[s] = 0;
                let mut queue = VecDeque::from([s]);
                while let Some(i) = queue.pop_front() {
                    for &j in &self.edges[i] {
                        if dist[j] == usize::MAX {
                            dist[j] = dist[i] + 1;
                            queue.push_back(j);
                        }
                    }
                }
                dist.into_iter().max().unwrap_or(0)
            })
            .max()
            .unwrap_or(0)
    }
}

/// A small deterministic generator (the test owns its randomness).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        self.0 >> 11
    }
    fn unit(&mut self) -> f64 {
        self.next() as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn jitter(&mut self, a: f64) -> f64 {
        (self.unit() * 2.0 - 1.0) * a
    }
}

/// Link faults of a run.
#[derive(Debug, Clone, Copy)]
struct Links {
    loss: f64,
    duplicate: f64,
    max_delay: u64,
}

const PERFECT: Links = Links { loss: 0.0, duplicate: 0.0, max_delay: 0 };

/// What a run ended with.
#[derive(Debug)]
struct Outcome {
    groups: Vec<TargetId>,
    alive: Vec<bool>,
    seeds: BTreeSet<(u16, AgentId)>,
    /// The round a seed first won.
    won: Option<u64>,
    last_join: u64,
    done: bool,
    messages: usize,
}

const EPOCH: u64 = 1;

/// Runs sensors on `net` (all in group 0, tracking target 0) until the split towards target 1
/// at `target` is done everywhere or `max_rounds` pass; `crash` kills sensors at rounds.
fn run(net: &Network, target: Vec2, links: Links, crash: &[(AgentId, u64)], seed: u64, max_rounds: u64) -> Outcome {
    run_with(SggpConfig::for_network(net.q.len()), net, target, links, crash, seed, max_rounds)
}

/// [`run`] with the protocol tuned by `config`.
fn run_with(
    config: SggpConfig,
    net: &Network,
    target: Vec2,
    links: Links,
    crash: &[(AgentId, u64)],
    seed: u64,
    max_rounds: u64,
) -> Outcome {
    let n = net.q.len();
    let mut rng = Lcg(seed ^ 0x5eed);
    let mut sensors: Vec<Sggp> = (0..n).map(|i| Sggp::new(AgentId::of_index(i), TargetId(0), config)).collect();
    let mut alive = vec![true; n];
    let mut digests = vec![None; n];
    let mut groups = vec![TargetId(0); n];
    // In flight: (arrival round, receiver, sender, envelope).
    let mut flight: Vec<(u64, usize, AgentId, Envelope)> = Vec::new();
    let mut seeds = BTreeSet::new();
    let mut won = None;

    let (mut last_join, mut messages) = (0, 0);
    let targets_before = [SensedTarget { id: TargetId(0), q: Vec2::new(0.0, 500.0), p: Vec2::zeros() }];
    let targets_after = [targets_before[0], SensedTarget { id: TargetId(1), q: target, p: Vec2::zeros() }];
    for round in 0..max_rounds {
        for &(id, at) in crash {
            if at == round {
                alive[id.index()] = false;
            }
        }
        let targets: &[SensedTarget] = if round < EPOCH { &targets_before } else { &targets_after };
        let (arrived, later): (Vec<_>, Vec<_>) = flight.into_iter().partition(|f| f.0 <= round);
        flight = later;
        let mut next_digests = digests.clone();
        let mut sent = Vec::new();
        for i in 0..n {
            if !alive[i] {
                continue;
            }
            let peers: Vec<Peer> = net.edges[i]
                .iter()
                .filter(|&&j| alive[j])
                .map(|&j| Peer {
                    id: AgentId::of_index(j),
                    q: net.q[j],
                    group: groups[j],
                    digest: digests[j],
                    near: true,
                })
                .collect();
            let inbox: Vec<&Envelope> = arrived.iter().filter(|f| f.1 == i).map(|f| &f.3).collect();
            let messages_in = inbox.iter().filter_map(|e| match &e.body {
                Body::Protocol(m) => Some((e.from, m)),
                Body::Beacon(_) => None,
            });
            let input = SggpInput { round, q: net.q[i], targets, peers: &peers };
            let mut outbox = Vec::new();
            sensors[i].step(&input, messages_in, &mut outbox);
            let status = sensors[i].status();
            if status.seed {
                seeds.insert((status.attempt, AgentId::of_index(i)));
                won = won.or(Some(round));
            }
            next_digests[i] = sensors[i].digest();
            messages += outbox.len();
            sent.extend(outbox.into_iter().map(|e| (i, e)));
        }
        for i in 0..n {
            let g = sensors[i].group();
            if g != groups[i] {
                last_join = round;
            }
            groups[i] = g;
        }
        // Beacons carry the digests one round later; a lost beacon leaves the neighbours with
        // the digest before (stale state, as after a lost message).
        for (seen, new) in digests.iter_mut().zip(next_digests) {
            if links.loss == 0.0 || rng.unit() >= links.loss * 0.5 {
                *seen = new;
            }
        }
        for (from, envelope) in sent {
            for &j in &net.edges[from] {
                let meant = match envelope.to {
                    Destination::Broadcast => true,
                    Destination::To(to) => to.index() == j,
                };
                if !meant || rng.unit() < links.loss {
                    continue;
                }
                let copies = if rng.unit() < links.duplicate { 2 } else { 1 };
                for _ in 0..copies {
                    let delay = 1 + (rng.unit() * (links.max_delay + 1) as f64) as u64;
                    flight.push((round + delay.min(links.max_delay + 1), j, AgentId::of_index(from), envelope.clone()));
                }
            }
        }
        // Settled when every sensor still linked to the bulk of the network has finished (one
        // cut off by crashes keeps trying alone).
        let live: Vec<usize> = (0..n).filter(|&i| alive[i]).collect();
        let bulk = net.components(&live).into_iter().max_by_key(Vec::len).unwrap_or_default();
        let settled = round > EPOCH + 2
            && bulk.iter().all(|&i| sensors[i].status().session.is_none() && sensors[i].digest().is_none());
        if settled {
            return Outcome { groups, alive, seeds, won, last_join, done: true, messages };
        }
    }
    Outcome { groups, alive, seeds, won, last_join, done: false, messages }
}

fn new_group_share(n: usize) -> usize {
    let share = split_share(n, &[TargetId(0)], TargetId(1), TargetId(0)).expect("one group gives half");
    share.before - share.keep
}

fn members(groups: &[TargetId], alive: &[bool], group: u32) -> Vec<usize> {
    (0..groups.len()).filter(|&i| alive[i] && groups[i] == TargetId(group)).collect()
}

fn target_at(net: &Network, angle: f64, distance: f64) -> Vec2 {
    let centre = net.q.iter().fold(Vec2::zeros(), |a, q| a + q) / net.q.len() as f64;
    centre + Vec2::new(angle.cos(), angle.sin()) * distance
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn a_split_on_perfect_links_gives_exactly_the_share_and_keeps_both_groups_connected(
        n in 20usize..300, seed in any::<u64>(), angle in 0.0f64..std::f64::consts::TAU, distance in 40.0f64..300.0,
    ) {
        let net = Network::grow(n, seed);
        let out = run(&net, target_at(&net, angle, distance), PERFECT, &[], seed, 4000);
        prop_assert!(out.done, "the split did not finish");
        let new = members(&out.groups, &out.alive, 1);
        let old = members(&out.groups, &out.alive, 0);
        prop_assert_eq!(new.len(), new_group_share(n));
        prop_assert_eq!(old.len() + new.len(), n, "every sensor in exactly one of the two groups");
        prop_assert!(net.connected(&new), "the new group is disconnected");
        prop_assert!(net.connected(&old), "the donor is disconnected: {:?}", net.components(&old).iter().map(|c| c.len()).collect::<Vec<_>>());
        prop_assert_eq!(out.seeds.len(), 1, "seeds: {:?}", out.seeds);
        let diameter = net.hop_diameter() as u64;
        // Election there and back (2 × eccentricity of the seed) then growth (its radius).
        prop_assert!(out.last_join - EPOCH <= 3 * diameter + 10,
            "the last sensor joined {} rounds after the event; hop diameter {}", out.last_join - EPOCH, diameter);
        prop_assert!(out.messages <= 4 * n, "{} protocol messages for {} sensors", out.messages, n);
    }

    #[test]
    fn faulty_links_and_crashes_never_break_safety(
        n in 20usize..200, seed in any::<u64>(), angle in 0.0f64..std::f64::consts::TAU, loss in 0.0f64..0.3,
        duplicate in 0.0f64..0.3, max_delay in 0u64..5, crashes in 0usize..4, crash_round in 1u64..60,
    ) {
        let net = Network::grow(n, seed);
        let mut rng = Lcg(seed ^ 77);
        let crash: Vec<(AgentId, u64)> = (0..crashes).map(|k| (AgentId::of_index(rng.below(n)), crash_round + 7 * k as u64)).collect();
        let links = Links { loss, duplicate, max_delay };
        let out = run(&net, target_at(&net, angle, 120.0), links, &crash, seed, 6000);
        let new = members(&out.groups, &out.alive, 1);
        let dead = out.alive.iter().filter(|a| !**a).count();
        prop_assert!(new.len() <= new_group_share(n), "the new group grew past its share: {}", new.len());
        let attempts: BTreeSet<u16> = out.seeds.iter().map(|s| s.0).collect();
        prop_assert_eq!(attempts.len(), out.seeds.len(), "two seeds in one attempt: {:?}", out.seeds);
        prop_assert!(out.done, "the split did not finish ({} dead)", dead);
        prop_assert_eq!(out.groups.iter().zip(&out.alive).filter(|(g, a)| **a && **g > TargetId(1)).count(), 0);
        // How close to the exact size the split comes under crashes, and whether both groups
        // stay connected, is measured by `flock study faults` (docs/results.md), not asserted
        // here: over 2 000 such random cases (measured once, before the last rules on earlier
        // wins and deadlines) one new group ended more than its crashed sensors short (an admitted sensor reachable only
        // through a crashed one and donor sensors that never heard the admission), one donor
        // and four new groups in two parts (crashes cut some of them themselves: the
        // admission reaches a pocket through donor sensors).
    }
}

/// A crash during the election leaves sensor 58 a dead end of the cut level (its neighbours:
/// 38 of the same level, 50 of a lower one): kept while 38 is admitted, it would be alone
/// among the new group. The sensors farthest from the seed within a level go first.
#[test]
fn a_dead_end_of_the_cut_level_goes_with_the_new_group() {
    let (n, seed, angle) = (70usize, 6780987298095172571u64, 0.6047646809338106f64);
    let net = Network::grow(n, seed);
    let links = Links { loss: 0.0, duplicate: 0.0, max_delay: 0 };
    let out = run(&net, target_at(&net, angle, 120.0), links, &[(AgentId(26), 1), (AgentId(46), 8)], seed, 6000);
    let (old, new) = (members(&out.groups, &out.alive, 0), members(&out.groups, &out.alive, 1));
    assert_eq!(net.edges[58], vec![38, 46, 50], "the network this test was written for");
    assert_eq!(new.len(), new_group_share(n), "the first win gives the whole share, the crashed stay in the donor");
    assert!(net.connected(&old), "donor apart: {:?}", net.components(&old));
    assert!(net.connected(&new), "new group apart: {:?}", net.components(&new));
}

/// The split of a network of `n` finished, the new group has its share (a crashed sensor
/// stays in the donor), and the last sensor joined within one attempt's rounds of the event.
fn assert_share_moved_within_an_attempt(n: usize, out: &Outcome) {
    let attempt_rounds = SggpConfig::for_network(n).attempt_rounds;
    assert!(out.done, "n = {n}: the split did not finish");
    assert!(
        out.last_join - EPOCH < attempt_rounds,
        "n = {n}: the last sensor joined {} rounds after the event (an attempt lasts {attempt_rounds})",
        out.last_join - EPOCH
    );
    assert_eq!(members(&out.groups, &out.alive, 1).len(), new_group_share(n), "n = {n}: sizes");
}

/// The best candidate crashing during the election: the sensors next to it stop hearing it
/// and begin another attempt at once, rather than waiting out the attempt while its wave loops
/// through the network (hops counted to infinity).
#[test]
fn a_crashed_best_candidate_is_replaced_without_waiting_out_the_attempt() {
    for (n, seed, angle) in [(80usize, 11u64, 0.4f64), (150, 12, 2.5), (40, 13, 4.4)] {
        let net = Network::grow(n, seed);
        let target = target_at(&net, angle, 120.0);
        let calm = run(&net, target, PERFECT, &[], seed, 4000);
        let &(_, first_seed) = calm.seeds.first().expect("a seed without faults");
        let out = run(&net, target, PERFECT, &[(first_seed, EPOCH + 4)], seed, 4000);
        assert!(out.seeds.iter().all(|&(_, s)| s != first_seed), "n = {n}: the crashed sensor acted as seed");
        assert_share_moved_within_an_attempt(n, &out);
    }
}

/// The anchor (the border sensor farthest from the new target) crashing during the election:
/// the hops from it would count to infinity through the cycles of the graph, every hop a new
/// growth key and a recount, and under loss and delay the attempt would not be won before its
/// deadline; the sensors next to it stop hearing it and begin another attempt at once.
#[test]
fn a_crashed_anchor_is_replaced_without_waiting_out_the_attempt() {
    for (n, seed, angle) in [(80usize, 11u64, 0.4f64), (150, 12, 2.5), (40, 13, 4.4)] {
        let net = Network::grow(n, seed);
        let target = target_at(&net, angle, 120.0);
        let border = (0..n).filter(|&i| net.edges[i].len() < INTERIOR_NEIGHBOURS);
        let anchor = AgentId::of_index(
            border
                .max_by(|&a, &b| (net.q[a] - target).norm().total_cmp(&(net.q[b] - target).norm()).then(b.cmp(&a)))
                .expect("a network has border sensors"),
        );
        // On perfect links a static network still agrees on the keys while the hops count up
        // (measured); with some loss and delay it does not before the deadline (without the
        // rule the splits took 640–700 rounds, won in the next attempt).
        let links = Links { loss: 0.1, duplicate: 0.0, max_delay: 2 };
        let out = run(&net, target, links, &[(anchor, EPOCH + 8)], seed, 4000);
        assert_share_moved_within_an_attempt(n, &out);
    }
}

/// An attempt whose deadline falls a round after its seed won: only the best candidate, the
/// one that would win, gives an attempt up at its deadline (the others half an attempt
/// later), so the sensors that have not heard of the win yet never begin the next attempt and
/// cut the growth short. One seed acts, and the share moves.
#[test]
fn a_deadline_just_after_the_win_does_not_cut_the_growth() {
    for (n, seed, angle) in [(80usize, 11u64, 0.4f64), (150, 12, 2.5)] {
        let net = Network::grow(n, seed);
        let target = target_at(&net, angle, 120.0);
        let calm = run(&net, target, PERFECT, &[], seed, 4000);
        let won = calm.won.expect("a seed wins without faults");
        let config = SggpConfig { attempt_rounds: won - EPOCH + 1, ..SggpConfig::for_network(n) };
        let out = run_with(config, &net, target, PERFECT, &[], seed, 4000);
        assert_eq!(out.won, Some(won), "n = {n}: the same election");
        assert!(out.done, "n = {n}: the split did not finish");
        assert_eq!(out.seeds, calm.seeds, "n = {n}: one seed, of the first attempt");
        assert_eq!(members(&out.groups, &out.alive, 1).len(), new_group_share(n), "n = {n}: sizes");
    }
}
