//! The fault layer of the in-process runtime: between the bus and each receiver it loses,
//! duplicates, delays and reorders messages and cuts partitions, as the scenario's `[faults]`
//! table says. Every draw is a hash of the fault seed, the round, the link and the message's
//! place, so a schedule replays exactly from its seed whatever order the sensors are stepped in.

use flock_model::scenario::FaultsSpec;
use flock_proto::{AgentId, Body, Envelope};
use serde::{Deserialize, Serialize};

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
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FaultLayer {
    spec: FaultsSpec,
    seed: u64,
    /// Delayed copies: slot `r % (max_delay_rounds + 1)` holds those due in round `r`, as
    /// places in the envelopes offered in the round they were held back (`offered`).
    delayed: Vec<Due>,
    /// What the bus offered in each of the last `max_delay_rounds + 1` rounds (slot
    /// `r % (max_delay_rounds + 1)`, round `r`'s), kept while a delayed copy may point into it:
    /// one copy of a round's envelopes, however many receivers hold them back.
    offered: Vec<Offered>,
    counts: FaultCounts,
}

/// The envelopes the bus offered in one round, in its order.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Offered {
    round: u64,
    envelopes: Vec<Envelope>,
}

/// A delayed copy: the envelope at `index` of those offered in round `sent`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct Late {
    sent: u64,
    index: u32,
}

/// One round of the layer, taken out of it while the round runs ([`FaultLayer::take_round`]):
/// the copies due now, and the envelopes offered in the rounds they come from. Inboxes point
/// into it while the layer holds back the copies of this round.
#[derive(Debug, Default)]
pub struct Round {
    due: Due,
    offered: Vec<Offered>,
}

impl Round {
    /// The copies due for `receiver` in `round`.
    fn due_for(&self, round: u64, receiver: AgentId) -> impl Iterator<Item = &Envelope> {
        let span = self.offered.len().max(1) as u64;
        self.due.for_receiver(round, receiver).iter().map(move |late| {
            let kept = &self.offered[(late.sent % span) as usize];
            debug_assert_eq!(kept.round, late.sent, "a delay is below the ring's span");
            &kept.envelopes[late.index as usize]
        })
    }
}

/// A uniform draw in [0, 1) from a hash of `key` (SplitMix64's finaliser).
fn uniform(key: u64) -> f64 {
    let mut z = key.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// The delayed copies due in one round, by receiver index (a slot of the ring is reused,
/// its buffers kept, once its round is over).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Due {
    round: u64,
    by_receiver: Vec<Vec<Late>>,
}

impl Due {
    /// The copies due for `receiver` in `round`.
    fn for_receiver(&self, round: u64, receiver: AgentId) -> &[Late] {
        match self.round == round {
            true => self.by_receiver.get(receiver.index()).map_or(&[], Vec::as_slice),
            false => &[],
        }
    }

    /// Keeps the copy `late` for `receiver` in `round` (forgetting what was due in an older
    /// round).
    fn keep(&mut self, round: u64, receiver: AgentId, late: Late) {
        if self.round != round {
            self.by_receiver.iter_mut().for_each(Vec::clear);
            self.round = round;
        }
        let i = receiver.index();
        if self.by_receiver.len() <= i {
            self.by_receiver.resize_with(i + 1, Vec::new);
        }
        self.by_receiver[i].push(late);
    }
}

/// What a draw decides.
#[derive(Debug, Clone, Copy)]
enum Draw {
    Loss,
    Duplicate,
    Delay(u64),
    Order,
}

/// One step of the keys' hash (FNV-like, rotated).
fn mix(key: u64, part: u64) -> u64 {
    (key ^ part).wrapping_mul(0x1000_0000_01B3).rotate_left(29)
}

/// The draw `what` of the message of `key` ([`FaultLayer::key`]).
fn draw(key: u64, what: Draw) -> f64 {
    let salt = match what {
        Draw::Loss => 1,
        Draw::Duplicate => 2,
        Draw::Delay(copy) => 3 + copy,
        Draw::Order => 11,
    };
    uniform(mix(key, salt))
}

impl FaultLayer {
    /// The layer of `spec`, drawing from `spec.seed` or else `scenario_seed`; `None` without
    /// any fault.
    pub fn new(spec: &FaultsSpec, scenario_seed: u64) -> Option<Self> {
        spec.any().then(|| Self {
            spec: spec.clone(),
            seed: spec.seed.unwrap_or(scenario_seed),
            delayed: vec![Due::default(); spec.max_delay_rounds as usize + 1],
            offered: vec![Offered::default(); spec.max_delay_rounds as usize + 1],
            counts: FaultCounts::default(),
        })
    }

    /// The key of every draw about the `nth` message from `from` to `to` in `round`.
    fn key(&self, round: u64, from: AgentId, to: AgentId, nth: usize) -> u64 {
        [round, from.0 as u64, to.0 as u64, nth as u64].into_iter().fold(self.seed, mix)
    }

    /// Whether a partition separates `a` and `b` in `round`.
    pub fn partitioned(&self, round: u64, a: AgentId, b: AgentId) -> bool {
        self.spec
            .partitions
            .iter()
            .any(|p| (p.start_round..p.end_round).contains(&round) && p.side.contains(&a) != p.side.contains(&b))
    }

    /// Round `round` of the layer, in which the bus offers `offered` (all of it, in its
    /// order: [`FaultLayer::pass`] is given places in it), taken out of the layer until
    /// [`FaultLayer::end_round`] gives it back: the copies due now, and what the bus offered
    /// in the rounds they come from. Inboxes point into it.
    pub fn take_round(&mut self, round: u64, offered: &[Envelope]) -> Round {
        let span = self.spec.max_delay_rounds + 1;
        let mut kept = std::mem::take(&mut self.offered);
        if span > 1 && round >= self.spec.from_round {
            let slot = &mut kept[(round % span) as usize];
            slot.round = round;
            slot.envelopes.clear();
            slot.envelopes.extend_from_slice(offered);
        }
        Round { due: std::mem::take(&mut self.delayed[(round % span) as usize]), offered: kept }
    }

    /// Gives back what [`FaultLayer::take_round`] took for `round`, its copies due emptied:
    /// they were delivered, and those for a receiver that is down are dropped.
    pub fn end_round(&mut self, round: u64, mut taken: Round) {
        taken.due.by_receiver.iter_mut().for_each(Vec::clear);
        let span = self.spec.max_delay_rounds + 1;
        self.delayed[(round % span) as usize] = taken.due;
        self.offered = taken.offered;
    }

    /// Appends to `inbox` what `receiver` gets in `round` of `offered` (what the bus would
    /// deliver, each with its place in all the bus offers this round), after loss, partitions,
    /// duplication and delay, plus the delayed copies due now (`taken`, from
    /// [`FaultLayer::take_round`]); then reorders the inbox if configured. Nothing is copied:
    /// a copy delayed to a later round is a place in what the bus offered.
    pub fn pass<'e>(
        &mut self,
        round: u64,
        receiver: AgentId,
        offered: impl IntoIterator<Item = (u32, &'e Envelope)>,
        taken: &'e Round,
        inbox: &mut Vec<&'e Envelope>,
    ) {
        let start = inbox.len();
        if round < self.spec.from_round && self.spec.partitions.is_empty() {
            inbox.extend(offered.into_iter().map(|(_, e)| e));
            return;
        }
        let faulty = round >= self.spec.from_round;
        let span = self.spec.max_delay_rounds + 1;
        inbox.extend(taken.due_for(round, receiver));
        for (nth, (index, envelope)) in offered.into_iter().enumerate() {
            let from = envelope.from;
            if self.partitioned(round, from, receiver) {
                self.counts.partitioned += 1;
                continue;
            }
            if !faulty {
                inbox.push(envelope);
                continue;
            }
            let key = self.key(round, from, receiver, nth);
            if draw(key, Draw::Loss) < self.spec.loss {
                self.counts.lost += 1;
                continue;
            }
            // A rate of 0 needs no draw (each draw is its own hash: skipping one changes no other).
            let duplicated = self.spec.duplicate > 0.0 && draw(key, Draw::Duplicate) < self.spec.duplicate;
            let copies = if duplicated { 2 } else { 1 };
            self.counts.duplicated += copies - 1;
            for copy in 0..copies {
                let delay = match span {
                    1 => 0,
                    _ => ((draw(key, Draw::Delay(copy)) * span as f64) as u64).min(span - 1),
                };
                if delay == 0 {
                    inbox.push(envelope);
                } else {
                    // Never into `due`'s slot: a delay is below the ring's span.
                    self.counts.delayed += 1;
                    let late = Late { sent: round, index };
                    self.delayed[((round + delay) % span) as usize].keep(round + delay, receiver, late);
                }
            }
        }
        if self.spec.reorder && faulty {
            let mine = &mut inbox[start..];
            for i in (1..mine.len()).rev() {
                let j = (draw(self.key(round, receiver, receiver, i), Draw::Order) * (i + 1) as f64) as usize;
                mine.swap(i, j.min(i));
            }
        }
    }

    /// Whether the schedule holds nothing more that could move the protocol from round
    /// `round` on: no crash, restart or partition boundary to come, and no delayed protocol
    /// message or digest (delayed plain beacons keep coming while loss and delay last).
    pub fn settled_from(&self, round: u64) -> bool {
        let spec = &self.spec;
        spec.crashes.iter().all(|c| c.round < round && c.restart_round.is_none_or(|r| r < round))
            && spec.partitions.iter().all(|p| p.end_round < round)
            && self.delayed.iter().filter(|d| d.round >= round).flat_map(|d| d.by_receiver.iter().flatten()).all(
                |late| {
                    let span = self.offered.len() as u64;
                    match &self.offered[(late.sent % span) as usize].envelopes[late.index as usize].body {
                        Body::Beacon(b) => b.sggp.is_none(),
                        Body::Protocol(_) => false,
                    }
                },
            )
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
    use flock_proto::{Beacon, Destination};
    use std::collections::BTreeMap;

    fn beacon(from: AgentId, round: u64) -> Envelope {
        let b = Beacon::resting(from, round);
        Envelope { from, to: Destination::Broadcast, body: Body::Beacon(b) }
    }

    fn layer(spec: FaultsSpec) -> FaultLayer {
        FaultLayer::new(&spec, 5).expect("a fault is configured")
    }

    /// What each of `receivers` gets in `round` of `offered`, as the runtime passes it: the
    /// round taken out, and given back after.
    fn pass_round(
        faults: &mut FaultLayer,
        round: u64,
        receivers: &[AgentId],
        offered: &[Envelope],
    ) -> Vec<Vec<Envelope>> {
        let taken = faults.take_round(round, offered);
        let mut got = Vec::new();
        for &receiver in receivers {
            let mut inbox = Vec::new();
            faults.pass(round, receiver, offered.iter().enumerate().map(|(i, e)| (i as u32, e)), &taken, &mut inbox);
            got.push(inbox.into_iter().cloned().collect());
        }
        faults.end_round(round, taken);
        got
    }

    /// What `receiver` alone gets in `round` of `offered`.
    fn pass(faults: &mut FaultLayer, round: u64, receiver: AgentId, offered: &[Envelope]) -> Vec<Envelope> {
        pass_round(faults, round, &[receiver], offered).remove(0)
    }

    #[test]
    fn certain_loss_and_certain_duplication() {
        let offered: Vec<Envelope> = (0..10).map(|i| beacon(AgentId(i), 3)).collect();
        let inbox = pass(&mut layer(FaultsSpec { loss: 1.0, ..FaultsSpec::default() }), 4, AgentId(99), &offered);
        assert!(inbox.is_empty());
        let mut twice = layer(FaultsSpec { duplicate: 1.0, ..FaultsSpec::default() });
        let inbox = pass(&mut twice, 4, AgentId(99), &offered);
        assert_eq!(inbox.len(), 20);
        assert_eq!(twice.counts().duplicated, 10);
    }

    #[test]
    fn message_faults_begin_at_their_round() {
        let offered: Vec<Envelope> = (0..4).map(|i| beacon(AgentId(i), 3)).collect();
        let mut faults = layer(FaultsSpec { loss: 1.0, reorder: true, from_round: 5, ..FaultsSpec::default() });
        assert_eq!(pass(&mut faults, 4, AgentId(99), &offered), offered);
        assert!(pass(&mut faults, 5, AgentId(99), &offered).is_empty());
    }

    #[test]
    fn delayed_copies_arrive_later_and_once() {
        let mut faults = layer(FaultsSpec { max_delay_rounds: 3, ..FaultsSpec::default() });
        let (mut sent, mut got) = (Vec::new(), Vec::new());
        for round in 4..12 {
            // Rounds 4–7 each offer envelopes of their own, so copies held back in several
            // rounds are due together and point into different rounds' envelopes.
            let offered: Vec<Envelope> = match round {
                4..=7 => (0..50).map(|i| beacon(AgentId(i), round - 1)).collect(),
                _ => Vec::new(),
            };
            let inbox = pass(&mut faults, round, AgentId(77), &offered);
            for e in &inbox {
                let late = round - (e.sent_round() + 1);
                assert!(late <= 3, "round {round}: a copy offered in round {} is {late} rounds late", round - late);
            }
            sent.extend(offered.iter().map(|e| (e.from, e.sent_round())));
            got.extend(inbox.iter().map(|e| (e.from, e.sent_round())));
        }
        sent.sort_unstable();
        got.sort_unstable();
        assert_eq!(got, sent, "every copy arrives exactly once, as it was offered");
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
                for (&r, inbox) in order.iter().zip(pass_round(&mut f, round, order, &offered)) {
                    got.insert((round, r), inbox.iter().map(|e| (e.from, e.sent_round())).collect::<Vec<_>>());
                }
            }
            got
        };
        assert_eq!(run(&[AgentId(40), AgentId(41), AgentId(42)]), run(&[AgentId(42), AgentId(40), AgentId(41)]));
        let mut other = FaultLayer::new(&FaultsSpec { seed: Some(6), ..spec.clone() }, 5).expect("faults");
        let a = pass(&mut layer(spec.clone()), 2, AgentId(40), &offered);
        let b = pass(&mut other, 2, AgentId(40), &offered);
        let senders = |inbox: &[Envelope]| inbox.iter().map(|e| e.from).collect::<Vec<_>>();
        assert_ne!(senders(&a), senders(&b), "another fault seed draws other faults");
    }
}
