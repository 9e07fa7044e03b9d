//! The faults of one receiver's inbox, applied where a real radio applies them: in the
//! receiving sensor process. It draws exactly what [`super::FaultLayer`] draws for this
//! receiver and keeps its delayed copies itself, so a process that dies loses them (the
//! in-process layer forgets them too: [`super::FaultLayer::forget`]).

use super::{Fate, FaultCounts, Schedule};
use flock_proto::{AgentId, Envelope};

/// One receiver's faults and the copies it holds back.
#[derive(Debug, Clone)]
pub struct InboxFaults {
    schedule: Schedule,
    receiver: AgentId,
    /// Delayed copies: slot `r % span` holds those due in round `r`, with that round.
    delayed: Vec<(u64, Vec<Envelope>)>,
    counts: FaultCounts,
}

impl InboxFaults {
    /// The faults of `receiver`'s inbox under `schedule`.
    pub fn new(schedule: Schedule, receiver: AgentId) -> Self {
        let span = schedule.span() as usize;
        Self { schedule, receiver, delayed: vec![(0, Vec::new()); span], counts: FaultCounts::default() }
    }

    /// Turns `offered`, what the radio offers the receiver in `round` (in the order the
    /// in-process bus offers it: by the receiver's radio list, then each sender's order), into
    /// what it gets: the delayed copies due now, then what is not lost, cut or held back, each
    /// duplicate twice, reordered if the schedule says so.
    pub fn pass(&mut self, round: u64, offered: &mut Vec<Envelope>) {
        if self.schedule.clear(round) {
            return;
        }
        let span = self.schedule.span();
        let slot = (round % span) as usize;
        let mut inbox = match self.delayed[slot].0 == round {
            true => std::mem::take(&mut self.delayed[slot].1),
            false => Vec::new(),
        };
        for (nth, envelope) in offered.drain(..).enumerate() {
            let fate = self.schedule.fate(round, envelope.from, self.receiver, nth, &mut self.counts);
            let Fate::Delivered { delays, copies } = fate else { continue };
            for &delay in &delays[..copies] {
                if delay == 0 {
                    inbox.push(envelope.clone());
                } else {
                    let due = &mut self.delayed[((round + delay) % span) as usize];
                    if due.0 != round + delay {
                        *due = (round + delay, Vec::new());
                    }
                    due.1.push(envelope.clone());
                }
            }
        }
        self.schedule.reorder(round, self.receiver, &mut inbox);
        *offered = inbox;
    }

    /// Whether a delayed copy it holds could still move the protocol: a protocol message or a
    /// beacon with an SGGP digest (delayed plain beacons keep coming while loss and delay
    /// last). After [`InboxFaults::pass`] of a round, every copy held is due later.
    pub fn holds_protocol(&self) -> bool {
        self.delayed.iter().flat_map(|(_, copies)| copies).any(|e| match &e.body {
            flock_proto::Body::Beacon(b) => b.sggp.is_some(),
            flock_proto::Body::Protocol(_) => true,
        })
    }

    /// The schedule whose draws it applies.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// What the faults did to this inbox so far (messages only).
    pub fn counts(&self) -> FaultCounts {
        self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::faults::FaultLayer;
    use crate::scenario::{FaultsSpec, PartitionSpec};
    use flock_proto::{Beacon, Body, Destination};
    use proptest::prelude::*;

    fn beacon(from: u32, round: u64) -> Envelope {
        let b = Beacon::resting(AgentId(from), round);
        Envelope { from: AgentId(from), to: Destination::Broadcast, body: Body::Beacon(b) }
    }

    proptest! {
        /// Over rounds of generated offers, each receiver's own [`InboxFaults`] gets exactly
        /// what the in-process layer gives it, in the same order, and the counts add up.
        #[test]
        fn one_inbox_gets_what_the_layer_gives_it(
            loss in 0.0..0.6f64,
            duplicate in 0.0..0.6f64,
            max_delay_rounds in 0u64..4,
            reorder: bool,
            from_round in 0u64..4,
            seed: u64,
            offers in proptest::collection::vec(proptest::collection::vec((0u32..12, 0u32..3), 0..30), 1..10),
        ) {
            let spec = FaultsSpec {
                seed: Some(seed),
                loss,
                duplicate,
                max_delay_rounds,
                reorder,
                from_round,
                partitions: vec![PartitionSpec { start_round: 3, end_round: 6, side: vec![AgentId(0), AgentId(1)] }],
                ..FaultsSpec::default()
            };
            let mut layer = FaultLayer::new(&spec, 9).expect("faults");
            let receivers = [AgentId(0), AgentId(5), AgentId(7)];
            let schedule = layer.schedule().clone();
            let mut inboxes: Vec<InboxFaults> = receivers.iter().map(|&r| InboxFaults::new(schedule.clone(), r)).collect();
            for (round, offer) in offers.iter().enumerate() {
                let round = round as u64;
                // Each sender's envelopes together, in the bus's order: (sender, how many).
                let offered: Vec<Envelope> = offer.iter().flat_map(|&(from, k)| (0..k).map(move |_| beacon(from, round))).collect();
                let taken = layer.take_round(round, &offered);
                for (r, own) in receivers.iter().zip(inboxes.iter_mut()) {
                    let mut from_layer = Vec::new();
                    let places = offered.iter().enumerate().map(|(i, e)| (i as u32, e));
                    layer.pass(round, *r, places, &taken, &mut from_layer);
                    let mut mine = offered.clone();
                    own.pass(round, &mut mine);
                    let from_layer: Vec<Envelope> = from_layer.into_iter().cloned().collect();
                    prop_assert_eq!(&mine, &from_layer, "round {}, receiver {}", round, r);
                }
                layer.end_round(round, taken);
            }
            let mut sum = FaultCounts::default();
            inboxes.iter().for_each(|i| sum.add_messages(&i.counts()));
            prop_assert_eq!(sum, layer.counts());
        }
    }
}
