//! A deterministic harness for the SGGP protocol alone, as quinn-proto tests its connections:
//! sensors on a fixed graph, no physics, lock-step rounds as in the runtimes. Every beacon (with
//! its digest) and every protocol message passes through the real fault layer
//! ([`crate::faults::FaultLayer`]), so loss, duplication, delay, reordering and partitions
//! are the runtimes' own; crashes and restarts are verbs. One seed replays a run exactly.
//!
//! ```
//! use flock_sim::harness::{Graph, Harness};
//! use flock_proto::TargetId;
//!
//! let graph = Graph::lattice(40, 7);
//! let target = graph.point_at(0.5, 120.0);
//! let mut harness = Harness::new(graph, 7);
//! harness.target_appears(TargetId(1), target, 1);
//! let outcome = harness.run_until_settled(4000);
//! assert!(outcome.settled);
//! assert_eq!(outcome.members(TargetId(1)).len(), 20);
//! ```

use crate::invariants::pocket_size;
use flock_core::Vec2;
use flock_model::faults::{FaultLayer, Round};
use flock_model::scenario::{CrashSpec, FaultsSpec, PartitionSpec};
use flock_proto::sggp::pocket::may_go_over;
use flock_proto::sggp::quota::share_of;
use flock_proto::sggp::{Peer, Phase, Sggp, SggpInput};
use flock_proto::{AgentId, Beacon, Body, Destination, Envelope, SensedTarget, SggpConfig, TargetId};
use std::collections::{BTreeMap, BTreeSet, VecDeque};

/// Spacing of the lattice the graphs are cut from (the α-lattice of Case 1).
pub const SPACING: f64 = 7.5;

/// Two sensors closer than this are neighbours.
pub const RANGE: f64 = 9.0;

/// A fixed network: positions and, for each sensor, its neighbours (sorted).
#[derive(Debug, Clone)]
pub struct Graph {
    /// Positions, by sensor.
    pub q: Vec<Vec2>,
    /// Neighbours, by sensor.
    pub edges: Vec<Vec<usize>>,
}

impl Graph {
    /// The `n` points of a triangular lattice nearest the centre of a random ellipse (aspect
    /// up to 2, any orientation), jittered: the compact blob a formed flock is.
    pub fn lattice(n: usize, seed: u64) -> Self {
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

    /// Whether `members` form one connected piece (or none).
    pub fn connected(&self, members: &[usize]) -> bool {
        self.components(members).len() <= 1
    }

    /// The connected pieces of `members`.
    pub fn components(&self, members: &[usize]) -> Vec<Vec<usize>> {
        let set: BTreeSet<usize> = members.iter().copied().collect();
        let mut seen = BTreeSet::new();
        let mut out = Vec::new();
        for &s in members {
            if !seen.insert(s) {
                continue;
            }
            let mut piece = vec![s];
            let mut queue = VecDeque::from([s]);
            while let Some(i) = queue.pop_front() {
                for &j in &self.edges[i] {
                    if set.contains(&j) && seen.insert(j) {
                        piece.push(j);
                        queue.push_back(j);
                    }
                }
            }
            out.push(piece);
        }
        out
    }

    /// The largest number of hops between two sensors.
    pub fn hop_diameter(&self) -> usize {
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
                dist.into_iter().filter(|&d| d != usize::MAX).max().unwrap_or(0)
            })
            .max()
            .unwrap_or(0)
    }

    /// The point `distance` from the network's centre in direction `angle`.
    pub fn point_at(&self, angle: f64, distance: f64) -> Vec2 {
        let centre = self.q.iter().fold(Vec2::zeros(), |a, q| a + q) / self.q.len().max(1) as f64;
        centre + Vec2::new(angle.cos(), angle.sin()) * distance
    }
}

/// A small deterministic generator for the graphs (a test owns its randomness).
#[derive(Debug, Clone)]
pub struct Lcg(pub u64);

impl Lcg {
    /// The next 53 random bits.
    pub fn bits(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        self.0 >> 11
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.bits() as f64 / (1u64 << 53) as f64
    }
    /// Uniform in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.bits() % n.max(1) as u64) as usize
    }
    /// Uniform in `[-a, a)`.
    pub fn jitter(&mut self, a: f64) -> f64 {
        (self.unit() * 2.0 - 1.0) * a
    }
}

/// A target of the run: where it stands, and the rounds it is present (`appears..vanishes`).
#[derive(Debug, Clone, Copy)]
struct Presence {
    target: SensedTarget,
    appears: u64,
    vanishes: u64,
}

/// What a run ended with.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Every sensor's group at the end.
    pub groups: Vec<TargetId>,
    /// Whether each sensor was up at the end.
    pub alive: Vec<bool>,
    /// Every `(attempt, sensor)` that acted as seed.
    pub seeds: BTreeSet<(u16, AgentId)>,
    /// The round a seed first won.
    pub won: Option<u64>,
    /// The first round after that win in which no live sensor was growing: the first growth
    /// was over.
    pub first_growth_over: Option<u64>,
    /// The last round a sensor changed group.
    pub last_join: u64,
    /// The sensors that changed group while in no session: a donor sensor its split left
    /// alone, with no neighbour of its group, going over to the receiver (docs/protocol.md,
    /// step 6 of a round), one admitted that joined late, or one that restarted taking its
    /// nearest neighbour's group.
    pub moved_outside_sessions: BTreeSet<AgentId>,
    /// Of those, the ones that went over from a pocket of the group they left (alone: a pocket
    /// of one), as the invariant checker tells them: their component among the live sensors
    /// of that group, themselves included, could go over ([`may_go_over`], the group's share
    /// of the targets present as the keep). Each puts one sensor across the shares.
    pub went_over: BTreeSet<AgentId>,
    /// Whether the network settled (every sensor up and linked to the bulk of the network is
    /// in no session and tells nothing) before the rounds ran out.
    pub settled: bool,
    /// Protocol messages sent.
    pub messages: usize,
    /// The round the run stopped.
    pub rounds: u64,
}

impl Outcome {
    /// The live sensors of `group`, by index.
    pub fn members(&self, group: TargetId) -> Vec<usize> {
        (0..self.groups.len()).filter(|&i| self.alive[i] && self.groups[i] == group).collect()
    }
}

/// Sensors of one graph running SGGP, every one in group 0 tracking target 0 at the start.
pub struct Harness {
    graph: Graph,
    config: SggpConfig,
    /// The link faults, crashes and partitions (its seed draws them).
    faults: FaultsSpec,
    targets: Vec<Presence>,
    sensors: Vec<Sggp>,
    alive: Vec<bool>,
    /// What each sensor last heard from each neighbour: its beacon.
    heard: Vec<BTreeMap<AgentId, Beacon>>,
    /// Envelopes sent in the last round.
    sent: Vec<Envelope>,
    layer: Option<FaultLayer>,
    /// Every this many rounds a group in pieces gathers a little ([`Harness::gather`]).
    gather_every: Option<u64>,
    round: u64,
    outcome: Outcome,
}

impl Harness {
    /// The sensors of `graph` with the protocol's defaults, fault draws seeded by `seed`.
    pub fn new(graph: Graph, seed: u64) -> Self {
        let config = SggpConfig::for_network(graph.q.len());
        Self::with_config(graph, config, seed)
    }

    /// [`Harness::new`] with the protocol tuned by `config`.
    pub fn with_config(graph: Graph, config: SggpConfig, seed: u64) -> Self {
        let n = graph.q.len();
        let home = SensedTarget { id: TargetId(0), q: Vec2::new(0.0, 500.0), p: Vec2::zeros() };
        Self {
            sensors: AgentId::all(n).map(|id| Sggp::new(id, TargetId(0), config)).collect(),
            alive: vec![true; n],
            heard: vec![BTreeMap::new(); n],
            sent: Vec::new(),
            targets: vec![Presence { target: home, appears: 0, vanishes: u64::MAX }],
            faults: FaultsSpec { seed: Some(seed), ..FaultsSpec::default() },
            layer: None,
            gather_every: None,
            round: 0,
            outcome: Outcome {
                groups: vec![TargetId(0); n],
                alive: vec![true; n],
                seeds: BTreeSet::new(),
                won: None,
                first_growth_over: None,
                last_join: 0,
                moved_outside_sessions: BTreeSet::new(),
                went_over: BTreeSet::new(),
                settled: false,
                messages: 0,
                rounds: 0,
            },
            graph,
            config,
        }
    }

    /// The graph.
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// Target `id` at `q` is present from round `at` on.
    pub fn target_appears(&mut self, id: TargetId, q: Vec2, at: u64) -> &mut Self {
        self.targets.push(Presence {
            target: SensedTarget { id, q, p: Vec2::zeros() },
            appears: at,
            vanishes: u64::MAX,
        });
        self
    }

    /// Target `id` is gone from round `at` on.
    pub fn target_vanishes(&mut self, id: TargetId, at: u64) -> &mut Self {
        for t in self.targets.iter_mut().filter(|t| t.target.id == id) {
            t.vanishes = at;
        }
        self
    }

    /// Every link loses a message with probability `loss`, delivers it twice with `duplicate`,
    /// late by up to `max_delay` rounds, and every inbox is shuffled if `reorder`.
    pub fn links(&mut self, loss: f64, duplicate: f64, max_delay: u64, reorder: bool) -> &mut Self {
        self.faults.loss = loss;
        self.faults.duplicate = duplicate;
        self.faults.max_delay_rounds = max_delay;
        self.faults.reorder = reorder;
        self
    }

    /// Sensor `sensor` crashes at round `at`, and starts again with a fresh state at `restart`.
    pub fn crash(&mut self, sensor: AgentId, at: u64, restart: Option<u64>) -> &mut Self {
        self.faults.crashes.push(CrashSpec { sensor, round: at, restart_round: restart });
        self
    }

    /// No message passes between `side` and the rest from round `from` to `until` (exclusive).
    pub fn partition(&mut self, side: Vec<AgentId>, from: u64, until: u64) -> &mut Self {
        self.faults.partitions.push(PartitionSpec { start_round: from, end_round: until, side });
        self
    }

    /// The groups gather as the flocking law makes them do (a fixed graph has no motion):
    /// every `every` rounds, each group whose live sensors lie in pieces gets one new link,
    /// between the nearest two sensors of its largest piece and another, as if they had flown
    /// together. Without it, a group that successive sessions built from the pieces of
    /// several donors stays apart for ever, which no flock does. Likewise a sensor that heads
    /// for another group's target ([`Sggp::heading`]: admitted, and not touching the
    /// receiver yet) gets a link to the nearest sensor of that group, as if it had flown
    /// there: without it, one admitted whose only link to the receiver crashed waited for ever.
    pub fn gather(&mut self, every: u64) -> &mut Self {
        self.gather_every = Some(every.max(1));
        self
    }

    /// One step of [`Harness::gather`].
    fn gather_groups(&mut self) {
        let mut groups: BTreeMap<TargetId, Vec<usize>> = BTreeMap::new();
        for (i, s) in self.sensors.iter().enumerate().filter(|&(i, _)| self.alive[i]) {
            groups.entry(s.group()).or_default().push(i);
        }
        for members in groups.values() {
            let mut pieces = self.graph.components(members);
            if pieces.len() < 2 {
                continue;
            }
            pieces.sort_by_key(|p| std::cmp::Reverse(p.len()));
            let q = &self.graph.q;
            let nearest = pieces[1..]
                .iter()
                .flatten()
                .flat_map(|&j| pieces[0].iter().map(move |&i| (i, j)))
                .min_by(|a, b| (q[a.0] - q[a.1]).norm_squared().total_cmp(&(q[b.0] - q[b.1]).norm_squared()));
            if let Some((i, j)) = nearest {
                self.link(i, j);
            }
        }
        let q = &self.graph.q;
        let mut flown = Vec::new();
        for (i, s) in self.sensors.iter().enumerate().filter(|&(i, _)| self.alive[i]) {
            let heading = s.heading();
            let Some(members) = groups.get(&heading).filter(|_| heading != s.group()) else { continue };
            if members.iter().any(|j| self.graph.edges[i].binary_search(j).is_ok()) {
                continue;
            }
            let nearest =
                members.iter().min_by(|&&a, &&b| (q[i] - q[a]).norm_squared().total_cmp(&(q[i] - q[b]).norm_squared()));
            flown.extend(nearest.map(|&j| (i, j)));
        }
        for (i, j) in flown {
            self.link(i, j);
        }
    }

    /// A new link between sensors `i` and `j`.
    fn link(&mut self, i: usize, j: usize) {
        self.graph.edges[i].push(j);
        self.graph.edges[i].sort_unstable();
        self.graph.edges[j].push(i);
        self.graph.edges[j].sort_unstable();
    }

    /// The targets present in round `round`, by id.
    fn targets_at(&self, round: u64) -> Vec<SensedTarget> {
        let mut present: Vec<SensedTarget> =
            self.targets.iter().filter(|t| (t.appears..t.vanishes).contains(&round)).map(|t| t.target).collect();
        present.sort_by_key(|t| t.id);
        present
    }

    /// The last round at which a target appears or vanishes.
    fn last_event(&self) -> u64 {
        self.targets.iter().flat_map(|t| [t.appears, t.vanishes]).filter(|&r| r != u64::MAX).max().unwrap_or(0)
    }

    /// One lock-step round: crashes and restarts of the round, every live sensor hears what
    /// the fault layer lets through of the last round's envelopes and steps, then the new
    /// envelopes are sent.
    pub fn step(&mut self) {
        let round = self.round;
        if round == 0 {
            // `faults.seed` is always set: the scenario seed argument is never used.
            self.layer = FaultLayer::new(&self.faults, 0);
        }
        self.crash_and_restart(round);
        let targets = self.targets_at(round);
        let offered = std::mem::take(&mut self.sent);
        let taken = self.layer.as_mut().map(|layer| layer.take_round(round, &offered)).unwrap_or_default();
        let mut sent = Vec::new();
        let mut outside_moves = Vec::new();
        for i in 0..self.sensors.len() {
            if !self.alive[i] {
                continue;
            }
            let inbox = self.deliver(round, i, &offered, &taken);
            let (before, outside) = (sent.len(), self.sensors[i].status().session.is_none());
            self.step_sensor(round, i, &targets, &inbox, &mut sent);
            self.outcome.messages += sent.len() - before - 1;
            if outside && self.sensors[i].group() != self.outcome.groups[i] {
                self.outcome.moved_outside_sessions.insert(AgentId::of_index(i));
                outside_moves.push(i);
            }
        }
        if let Some(layer) = &mut self.layer {
            layer.end_round(round, taken);
        }
        let present: Vec<TargetId> = targets.iter().map(|t| t.id).collect();
        for i in outside_moves {
            let left = self.outcome.groups[i];
            let keep = share_of(self.sensors.len(), &present, left);
            if may_go_over(self.pocket_of(i, left), keep) {
                self.outcome.went_over.insert(AgentId::of_index(i));
            }
        }
        for i in 0..self.sensors.len() {
            let group = self.sensors[i].group();
            if group != self.outcome.groups[i] {
                self.outcome.last_join = round;
            }
            self.outcome.groups[i] = group;
        }
        if self.outcome.won.is_some_and(|w| w < round) && self.outcome.first_growth_over.is_none() {
            let growing =
                (0..self.sensors.len()).any(|i| self.alive[i] && self.sensors[i].status().phase == Phase::Growing);
            if !growing {
                self.outcome.first_growth_over = Some(round);
            }
        }
        self.sent = sent;
        if self.gather_every.is_some_and(|every| round % every == every - 1) {
            self.gather_groups();
        }
        self.round += 1;
    }

    /// The size of sensor `i`'s component among the live sensors now in group `left` on the
    /// graph, `i` included ([`pocket_size`]).
    fn pocket_of(&self, i: usize, left: TargetId) -> usize {
        let of_left = |j: usize| j != i && self.alive[j] && self.sensors[j].group() == left;
        pocket_size(i, |k| self.graph.edges[k].iter().copied().filter(move |&j| of_left(j)))
    }

    fn crash_and_restart(&mut self, round: u64) {
        let Some(layer) = &mut self.layer else { return };
        let crashed: Vec<AgentId> = layer.schedule().crashes_at(round).collect();
        let restarted: Vec<AgentId> = layer.schedule().restarts_at(round).collect();
        for id in crashed {
            layer.forget(id);
            self.alive[id.index()] = false;
            self.heard[id.index()].clear();
        }
        for id in restarted {
            self.alive[id.index()] = true;
            self.sensors[id.index()] = Sggp::new(id, TargetId(0), self.config);
        }
    }

    /// What sensor `i` receives in `round` of `offered`: its radio neighbours' envelopes meant
    /// for it, through the fault layer.
    fn deliver(&mut self, round: u64, i: usize, offered: &[Envelope], taken: &Round) -> Vec<Envelope> {
        let me = AgentId::of_index(i);
        let edges = &self.graph.edges[i];
        let meant = (0..).zip(offered).filter(|(_, e)| edges.binary_search(&e.from.index()).is_ok() && e.is_for(me));
        match &mut self.layer {
            Some(layer) => {
                let mut inbox = Vec::new();
                layer.pass(round, me, meant, taken, &mut inbox);
                inbox.into_iter().cloned().collect()
            }
            None => meant.map(|(_, e)| e.clone()).collect(),
        }
    }

    fn step_sensor(
        &mut self,
        round: u64,
        i: usize,
        targets: &[SensedTarget],
        inbox: &[Envelope],
        sent: &mut Vec<Envelope>,
    ) {
        let me = AgentId::of_index(i);
        for e in inbox {
            if let Body::Beacon(b) = &e.body {
                let newer = self.heard[i].get(&b.id).is_none_or(|old| old.round < b.round);
                if newer {
                    self.heard[i].insert(b.id, *b);
                }
            }
        }
        let presence = self.config.presence_rounds;
        self.heard[i].retain(|_, b| round.saturating_sub(b.round) <= presence);
        // A crashed sensor leaves every radio list at once, as the world's radio model says.
        // Every link of the graph is a neighbour, and sure (its positions are not measured).
        let alive = &self.alive;
        let peers: Vec<Peer> = self.heard[i]
            .values()
            .filter(|b| alive[b.id.index()])
            .map(|b| Peer {
                id: b.id,
                q: Vec2::new(b.q[0], b.q[1]),
                group: b.group,
                digest: b.sggp.as_ref(),
                progress: b.progress.as_ref(),
                near: true,
                touching: true,
            })
            .collect();
        let messages = inbox.iter().filter_map(|e| match &e.body {
            Body::Protocol(m) => Some((e.from, m)),
            Body::Beacon(_) => None,
        });
        let input = SggpInput { round, q: self.graph.q[i], range: RANGE, targets, peers: &peers };
        let sensor = &mut self.sensors[i];
        sensor.step(&input, messages, sent);
        let status = sensor.status();
        if status.seed {
            self.outcome.seeds.insert((status.attempt, me));
            self.outcome.won = self.outcome.won.or(Some(round));
        }
        let q = self.graph.q[i];
        let beacon = Beacon {
            q: [q.x, q.y],
            group: sensor.group(),
            sggp: sensor.digest(),
            progress: sensor.progress(),
            ..Beacon::resting(me, round)
        };
        sent.push(Envelope { from: me, to: Destination::Broadcast, body: Body::Beacon(beacon) });
    }

    /// Whether every live sensor linked to the bulk of the network (the largest connected piece
    /// of the live ones; one cut off by crashes keeps trying alone) is in no session and tells
    /// nothing, some rounds after the last target event.
    pub fn settled(&self) -> bool {
        let live: Vec<usize> = (0..self.sensors.len()).filter(|&i| self.alive[i]).collect();
        let bulk = self.graph.components(&live).into_iter().max_by_key(Vec::len).unwrap_or_default();
        self.round > self.last_event() + 3 && bulk.iter().all(|&i| self.sensors[i].settled())
    }

    /// Steps until [`Harness::settled`] or `max_rounds` have run.
    pub fn run_until_settled(&mut self, max_rounds: u64) -> Outcome {
        while self.round < max_rounds && !self.settled() {
            self.step();
        }
        self.outcome.settled = self.settled();
        self.outcome.alive = self.alive.clone();
        self.outcome.rounds = self.round;
        self.outcome.clone()
    }
}
