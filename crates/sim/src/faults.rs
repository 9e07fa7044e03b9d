//! The fault layer of the in-process runtime: between the bus and each receiver it loses,
//! duplicates, delays and reorders messages and cuts partitions, as the scenario's `[faults]`
//! table says. Every draw is a hash of the fault seed, the round, the link and the message's
//! place, so a schedule replays exactly from its seed whatever order the sensors are stepped in.

use flock_model::scenario::FaultsSpec;
use flock_proto::{AgentId, Envelope};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What the fault layer did over a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FaultCounts {
    /// Messages lost on their link.
    pub lost: u64,
    /// Extra copies delivered.
    pub duplicated: u64,
    /// Copies delivered one round or more late.
    pub delayed: u64,
    /// Messages dropped because a partition separated sender and receiver.
    pub partitioned: u64,
    /// Sensors crashed.
    pub crashes: u64,
    /// Sensors restarted.
    pub restarts: u64,
}

/// The faults of one run and the messages they hold back.
#[derive(Debug, Clone)]
pub struct FaultLayer {
    spec: FaultsSpec,
    seed: u64,
    /// Delayed copies by (round of delivery, receiver).
    delayed: BTreeMap<(u64, AgentId), Vec<Envelope>>,
    counts: FaultCounts,
}

/// A uniform draw in [0, 1) from a hash of `key` (SplitMix64's finaliser).
fn uniform(key: u64) -> f64 {
    let mut z = key.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// What a draw decides.
#[derive(Debug, Clone, Copy)]
enum Draw {
    Loss,
    Duplicate,
    Delay(u64),
    Order,
}

impl FaultLayer {
    /// The layer of `spec`, drawing from `spec.seed` or else `scenario_seed`; `None` without
    /// any fault.
    pub fn new(spec: &FaultsSpec, scenario_seed: u64) -> Option<Self> {
        spec.any().then(|| Self {
            spec: spec.clone(),
            seed: spec.seed.unwrap_or(scenario_seed),
            delayed: BTreeMap::new(),
            counts: FaultCounts::default(),
        })
    }

    fn draw(&self, round: u64, from: AgentId, to: AgentId, nth: usize, what: Draw) -> f64 {
        let salt = match what {
            Draw::Loss => 1,
            Draw::Duplicate => 2,
            Draw::Delay(copy) => 3 + copy,
            Draw::Order => 11,
        };
        let mut key = self.seed;
        for part in [round, from.0 as u64, to.0 as u64, nth as u64, salt] {
            key = (key ^ part).wrapping_mul(0x1000_0000_01B3).rotate_left(29);
        }
        uniform(key)
    }

    /// Whether a partition separates `a` and `b` in `round`.
    pub fn partitioned(&self, round: u64, a: AgentId, b: AgentId) -> bool {
        self.spec
            .partitions
            .iter()
            .any(|p| (p.start_round..p.end_round).contains(&round) && p.side.contains(&a) != p.side.contains(&b))
    }

    /// Appends to `inbox` what `receiver` gets in `round` of `offered` (what the bus would
    /// deliver), after loss, partitions, duplication and delay, plus the delayed copies due
    /// now; then reorders the inbox if configured.
    pub fn pass(&mut self, round: u64, receiver: AgentId, offered: &[Envelope], inbox: &mut Vec<Envelope>) {
        let start = inbox.len();
        if let Some(due) = self.delayed.remove(&(round, receiver)) {
            inbox.extend(due);
        }
        for (nth, envelope) in offered.iter().enumerate() {
            let from = envelope.from;
            if self.partitioned(round, from, receiver) {
                self.counts.partitioned += 1;
                continue;
            }
            if self.draw(round, from, receiver, nth, Draw::Loss) < self.spec.loss {
                self.counts.lost += 1;
                continue;
            }
            let copies =
                if self.draw(round, from, receiver, nth, Draw::Duplicate) < self.spec.duplicate { 2 } else { 1 };
            self.counts.duplicated += copies - 1;
            for copy in 0..copies {
                let span = self.spec.max_delay_rounds + 1;
                let delay = (self.draw(round, from, receiver, nth, Draw::Delay(copy)) * span as f64) as u64;
                if delay == 0 {
                    inbox.push(envelope.clone());
                } else {
                    self.counts.delayed += 1;
                    self.delayed.entry((round + delay.min(span - 1), receiver)).or_default().push(envelope.clone());
                }
            }
        }
        if self.spec.reorder {
            let mine = &mut inbox[start..];
            for i in (1..mine.len()).rev() {
                let j = (self.draw(round, receiver, receiver, i, Draw::Order) * (i + 1) as f64) as usize;
                mine.swap(i, j.min(i));
            }
        }
    }

    /// Drops delayed copies due before `round` that nobody took (their receiver was dead).
    pub fn forget_before(&mut self, round: u64) {
        self.delayed = self.delayed.split_off(&(round, AgentId(0)));
    }

    /// The partitions of the schedule.
    pub fn partitions(&self) -> &[flock_model::scenario::PartitionSpec] {
        &self.spec.partitions
    }

    /// The sensors that crash in `round`.
    pub fn crashes_at(&self, round: u64) -> impl Iterator<Item = AgentId> + '_ {
        self.spec.crashes.iter().filter(move |c| c.round == round).map(|c| c.sensor)
    }

    /// The sensors that restart in `round`.
    pub fn restarts_at(&self, round: u64) -> impl Iterator<Item = AgentId> + '_ {
        self.spec.crashes.iter().filter(move |c| c.restart_round == Some(round)).map(|c| c.sensor)
    }

    /// Notes a crash and a restart in the counts.
    pub fn count_crash(&mut self, restart: bool) {
        if restart {
            self.counts.restarts += 1;
        } else {
            self.counts.crashes += 1;
        }
    }

    /// What the layer did so far.
    pub fn counts(&self) -> FaultCounts {
        self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_model::scenario::PartitionSpec;
    use flock_proto::{Beacon, Body, Destination};

    fn beacon(from: AgentId, round: u64) -> Envelope {
        let b = Beacon::resting(from, round);
        Envelope { from, to: Destination::Broadcast, body: Body::Beacon(b) }
    }

    fn layer(spec: FaultsSpec) -> FaultLayer {
        FaultLayer::new(&spec, 5).expect("a fault is configured")
    }

    #[test]
    fn certain_loss_and_certain_duplication() {
        let offered: Vec<Envelope> = (0..10).map(|i| beacon(AgentId(i), 3)).collect();
        let mut inbox = Vec::new();
        layer(FaultsSpec { loss: 1.0, ..FaultsSpec::default() }).pass(4, AgentId(99), &offered, &mut inbox);
        assert!(inbox.is_empty());
        let mut twice = layer(FaultsSpec { duplicate: 1.0, ..FaultsSpec::default() });
        twice.pass(4, AgentId(99), &offered, &mut inbox);
        assert_eq!(inbox.len(), 20);
        assert_eq!(twice.counts().duplicated, 10);
    }

    #[test]
    fn delayed_copies_arrive_later_and_once() {
        let offered: Vec<Envelope> = (0..200).map(|i| beacon(AgentId(i), 3)).collect();
        let mut faults = layer(FaultsSpec { max_delay_rounds: 3, ..FaultsSpec::default() });
        let mut total = 0;
        for round in 4..10 {
            let mut inbox = Vec::new();
            faults.pass(round, AgentId(7), if round == 4 { &offered } else { &[] }, &mut inbox);
            assert!(round < 8 || inbox.is_empty(), "nothing is late by more than 3 rounds");
            total += inbox.len();
        }
        assert_eq!(total, 200, "every copy arrives exactly once");
        assert!(faults.counts().delayed > 100, "about three quarters are late: {:?}", faults.counts());
    }

    #[test]
    fn partitions_cut_only_across_and_only_in_their_rounds() {
        let spec = FaultsSpec {
            partitions: vec![PartitionSpec { start_round: 10, end_round: 20, side: vec![AgentId(1), AgentId(2)] }],
            ..FaultsSpec::default()
        };
        let f = layer(spec);
        assert!(f.partitioned(10, AgentId(1), AgentId(5)) && f.partitioned(19, AgentId(5), AgentId(2)));
        assert!(!f.partitioned(9, AgentId(1), AgentId(5)) && !f.partitioned(20, AgentId(1), AgentId(5)));
        assert!(!f.partitioned(15, AgentId(1), AgentId(2)) && !f.partitioned(15, AgentId(4), AgentId(5)));
    }

    #[test]
    fn the_same_seed_gives_the_same_faults_in_any_order_of_receivers() {
        let spec =
            FaultsSpec { loss: 0.3, duplicate: 0.2, max_delay_rounds: 2, reorder: true, ..FaultsSpec::default() };
        let offered: Vec<Envelope> = (0..30).map(|i| beacon(AgentId(i), 1)).collect();
        let run = |order: &[AgentId]| {
            let mut f = layer(spec.clone());
            let mut got = BTreeMap::new();
            for round in 2..6 {
                for &r in order {
                    let mut inbox = Vec::new();
                    f.pass(round, r, &offered, &mut inbox);
                    got.insert((round, r), inbox.iter().map(|e| (e.from, e.sent_round())).collect::<Vec<_>>());
                }
            }
            got
        };
        assert_eq!(run(&[AgentId(40), AgentId(41), AgentId(42)]), run(&[AgentId(42), AgentId(40), AgentId(41)]));
        let mut other = FaultLayer::new(&FaultsSpec { seed: Some(6), ..spec.clone() }, 5).expect("faults");
        let (mut a, mut b) = (Vec::new(), Vec::new());
        layer(spec.clone()).pass(2, AgentId(40), &offered, &mut a);
        other.pass(2, AgentId(40), &offered, &mut b);
        let senders = |inbox: &[Envelope]| inbox.iter().map(|e| e.from).collect::<Vec<_>>();
        assert_ne!(senders(&a), senders(&b), "another fault seed draws other faults");
    }
}
