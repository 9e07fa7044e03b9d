//! The fault layer of the in-process runtime: between the bus and every receiver it applies
//! the [`Schedule`]'s draws. A delayed copy is a place in what the bus offered in its round,
//! kept once however many receivers hold it back.

use super::{Fate, FaultCounts, Schedule};
use crate::scenario::FaultsSpec;
use flock_proto::{AgentId, Body, Envelope};
use serde::{Deserialize, Serialize};

/// The faults of one run and the messages they hold back.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FaultLayer {
    schedule: Schedule,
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

impl FaultLayer {
    /// The layer of `spec`, drawing from `spec.seed` or else `scenario_seed`; `None` without
    /// any fault.
    pub fn new(spec: &FaultsSpec, scenario_seed: u64) -> Option<Self> {
        let schedule = Schedule::new(spec, scenario_seed)?;
        let span = schedule.span() as usize;
        Some(Self {
            schedule,
            delayed: vec![Due::default(); span],
            offered: vec![Offered::default(); span],
            counts: FaultCounts::default(),
        })
    }

    /// The schedule whose draws the layer applies.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// Round `round` of the layer, in which the bus offers `offered` (all of it, in its
    /// order: [`FaultLayer::pass`] is given places in it), taken out of the layer until
    /// [`FaultLayer::end_round`] gives it back: the copies due now, and what the bus offered
    /// in the rounds they come from. Inboxes point into it.
    pub fn take_round(&mut self, round: u64, offered: &[Envelope]) -> Round {
        let span = self.schedule.span();
        let mut kept = std::mem::take(&mut self.offered);
        if span > 1 && self.schedule.faulty(round) {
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
        let span = self.schedule.span();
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
        let schedule = &self.schedule;
        if schedule.clear(round) {
            inbox.extend(offered.into_iter().map(|(_, e)| e));
            return;
        }
        inbox.extend(taken.due_for(round, receiver));
        for (nth, (index, envelope)) in offered.into_iter().enumerate() {
            let Fate::Delivered { delays, copies } =
                schedule.fate(round, envelope.from, receiver, nth, &mut self.counts)
            else {
                continue;
            };
            for &delay in &delays[..copies] {
                if delay == 0 {
                    inbox.push(envelope);
                } else {
                    // Never into `due`'s slot: a delay is below the ring's span.
                    let late = Late { sent: round, index };
                    let span = schedule.span();
                    self.delayed[((round + delay) % span) as usize].keep(round + delay, receiver, late);
                }
            }
        }
        schedule.reorder(round, receiver, &mut inbox[start..]);
    }

    /// Forgets the delayed copies held for `receiver`, which crashed: a real receiver keeps
    /// them in its own memory and loses them with it.
    pub fn forget(&mut self, receiver: AgentId) {
        for due in &mut self.delayed {
            if let Some(copies) = due.by_receiver.get_mut(receiver.index()) {
                copies.clear();
            }
        }
    }

    /// Whether the schedule holds nothing more that could move the protocol from round
    /// `round` on: no crash, restart or partition boundary to come, and no delayed protocol
    /// message or digest (delayed plain beacons keep coming while loss and delay last).
    pub fn settled_from(&self, round: u64) -> bool {
        self.schedule.nothing_scheduled_from(round)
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
    use crate::scenario::PartitionSpec;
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
        let f = f.schedule();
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
