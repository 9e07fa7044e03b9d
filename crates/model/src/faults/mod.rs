//! The faults of a scenario's `[faults]` table as the radio applies them, the same in both
//! runtimes: what happens to each message on its link (lost, cut by a partition, duplicated,
//! delayed, reordered) and which sensors crash and restart in which round.
//!
//! Every draw is a hash of the fault seed, the round, the link and the message's place among
//! what its receiver is offered that round, so a schedule replays exactly from its seed
//! whatever order the sensors are stepped in, and a receiving sensor process draws exactly
//! what the in-process runtime draws for it. [`FaultLayer`] applies the draws for every
//! receiver of the in-process runtime at once (delayed copies are places in what the bus
//! offered); [`InboxFaults`] applies them for one receiver (a sensor process, which keeps its
//! delayed copies itself, and loses them when it dies).

mod inbox;
mod layer;
mod misbehaved;

pub use inbox::InboxFaults;
pub use layer::{FaultLayer, Round};
pub use misbehaved::Misbehaved;

use crate::scenario::FaultsSpec;
use flock_proto::AgentId;
use serde::{Deserialize, Serialize};

/// What the faults did over a run (or, in a sensor process, to its own inbox).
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

impl FaultCounts {
    /// Adds the message counts of `other` (a receiver's) to these.
    pub fn add_messages(&mut self, other: &FaultCounts) {
        self.lost += other.lost;
        self.duplicated += other.duplicated;
        self.delayed += other.delayed;
        self.partitioned += other.partitioned;
    }
}

/// What becomes of one message on its link in one round.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fate {
    /// A partition separates sender and receiver: dropped.
    Partitioned,
    /// Lost on the link.
    Lost,
    /// Delivered: one copy, or two if duplicated.
    Delivered {
        /// How many rounds late each copy is (0: now); only the first `copies` count.
        delays: [u64; 2],
        /// 1, or 2 if duplicated.
        copies: usize,
    },
}

/// The schedule of one run and its draws, without state: what [`FaultLayer`] and
/// [`InboxFaults`] share.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Schedule {
    spec: FaultsSpec,
    seed: u64,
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

/// One step of the keys' hash (FNV-like, rotated).
fn mix(key: u64, part: u64) -> u64 {
    (key ^ part).wrapping_mul(0x1000_0000_01B3).rotate_left(29)
}

/// The draw `what` of the message of `key` ([`Schedule::key`]).
fn draw(key: u64, what: Draw) -> f64 {
    let salt = match what {
        Draw::Loss => 1,
        Draw::Duplicate => 2,
        Draw::Delay(copy) => 3 + copy,
        Draw::Order => 11,
    };
    uniform(mix(key, salt))
}

impl Schedule {
    /// The schedule of `spec`, drawing from `spec.seed` or else `scenario_seed`; `None`
    /// without any fault.
    pub fn new(spec: &FaultsSpec, scenario_seed: u64) -> Option<Self> {
        spec.any().then(|| Self { spec: spec.clone(), seed: spec.seed.unwrap_or(scenario_seed) })
    }

    /// The `[faults]` table.
    pub fn spec(&self) -> &FaultsSpec {
        &self.spec
    }

    /// Rounds a copy can be late, plus one: the span of a ring of delayed copies.
    pub fn span(&self) -> u64 {
        self.spec.max_delay_rounds + 1
    }

    /// The key of every draw about the `nth` message from `from` to `to` in `round`.
    fn key(&self, round: u64, from: AgentId, to: AgentId, nth: usize) -> u64 {
        [round, from.0 as u64, to.0 as u64, nth as u64].into_iter().fold(self.seed, mix)
    }

    /// Whether message faults (loss, duplicates, delay, reordering) act in `round`.
    pub fn faulty(&self, round: u64) -> bool {
        round >= self.spec.from_round
    }

    /// Whether nothing can happen to a message in `round`: no message fault yet, and no
    /// partition at all.
    pub fn clear(&self, round: u64) -> bool {
        !self.faulty(round) && self.spec.partitions.is_empty()
    }

    /// Whether a partition separates `a` and `b` in `round`.
    pub fn partitioned(&self, round: u64, a: AgentId, b: AgentId) -> bool {
        self.spec
            .partitions
            .iter()
            .any(|p| (p.start_round..p.end_round).contains(&round) && p.side.contains(&a) != p.side.contains(&b))
    }

    /// What becomes of the `nth` message offered to `to` in `round`, sent by `from`; counts
    /// it in `counts` (a delayed copy when it is held back).
    pub fn fate(&self, round: u64, from: AgentId, to: AgentId, nth: usize, counts: &mut FaultCounts) -> Fate {
        if self.partitioned(round, from, to) {
            counts.partitioned += 1;
            return Fate::Partitioned;
        }
        if !self.faulty(round) {
            return Fate::Delivered { delays: [0, 0], copies: 1 };
        }
        let key = self.key(round, from, to, nth);
        if draw(key, Draw::Loss) < self.spec.loss {
            counts.lost += 1;
            return Fate::Lost;
        }
        // A rate of 0 needs no draw (each draw is its own hash: skipping one changes no other).
        let duplicated = self.spec.duplicate > 0.0 && draw(key, Draw::Duplicate) < self.spec.duplicate;
        let copies = if duplicated { 2 } else { 1 };
        counts.duplicated += copies as u64 - 1;
        let span = self.span();
        let mut delays = [0, 0];
        for (copy, delay) in delays.iter_mut().enumerate().take(copies) {
            if span > 1 {
                *delay = ((draw(key, Draw::Delay(copy as u64)) * span as f64) as u64).min(span - 1);
            }
            if *delay > 0 {
                counts.delayed += 1;
            }
        }
        Fate::Delivered { delays, copies }
    }

    /// Reorders `inbox`, what `receiver` got in `round`, if the schedule says so.
    pub fn reorder<T>(&self, round: u64, receiver: AgentId, inbox: &mut [T]) {
        if !(self.spec.reorder && self.faulty(round)) {
            return;
        }
        for i in (1..inbox.len()).rev() {
            let j = (draw(self.key(round, receiver, receiver, i), Draw::Order) * (i + 1) as f64) as usize;
            inbox.swap(i, j.min(i));
        }
    }

    /// The partitions of the schedule.
    pub fn partitions(&self) -> &[crate::scenario::PartitionSpec] {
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

    /// Whether the schedule holds no crash, restart or partition boundary from round `round`
    /// on.
    pub fn nothing_scheduled_from(&self, round: u64) -> bool {
        let spec = &self.spec;
        spec.crashes.iter().all(|c| c.round < round && c.restart_round.is_none_or(|r| r < round))
            && spec.partitions.iter().all(|p| p.end_round < round)
    }
}
