//! The message bus of the in-process runtime: what sensors publish in round k is delivered in
//! round k + 1 to the sensors within radio range of the sender (as the world saw it in round
//! k + 1), and only to them.

use flock_proto::{AgentId, Envelope};
use serde::{Deserialize, Serialize};

/// Where one sender's envelopes lie in a round's buffer: `start..start + len` (compact, as
/// the table is indexed by sender id and read at random).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
struct Span {
    start: u32,
    len: u32,
}

impl Span {
    fn range(self) -> std::ops::Range<usize> {
        self.start as usize..(self.start + self.len) as usize
    }
}

/// What the bus delivers this round: the envelopes of the previous one, by sender.
#[derive(Debug, Clone, Copy)]
pub struct Delivering<'b> {
    envelopes: &'b [Envelope],
    from: &'b [Span],
}

impl<'b> Delivering<'b> {
    /// What `receiver` gets this round from the senders in `radio` (the ids within radio
    /// range): their envelopes of the previous round meant for it, in the order of `radio`,
    /// each with its place in [`Delivering::all`].
    pub fn offered(self, receiver: AgentId, radio: &'b [AgentId]) -> impl Iterator<Item = (u32, &'b Envelope)> + 'b {
        radio.iter().flat_map(move |&sender| {
            let span = self.from[sender.index()];
            let envelopes = self.envelopes[span.range()].iter();
            (span.start..).zip(envelopes).filter(move |(_, e)| e.is_for(receiver))
        })
    }

    /// Every envelope delivered this round, grouped by sender.
    pub fn all(self) -> &'b [Envelope] {
        self.envelopes
    }
}

/// Where the envelopes published this round go.
#[derive(Debug)]
pub struct Publishing<'b> {
    envelopes: &'b mut Vec<Envelope>,
    from: &'b mut [Span],
}

impl Publishing<'_> {
    /// Publishes `sender`'s outbox of this round (each sender once per round), moving its
    /// envelopes into the bus.
    pub fn publish(&mut self, sender: AgentId, outbox: impl Iterator<Item = Envelope>) {
        let start = self.envelopes.len();
        self.envelopes.extend(outbox);
        let len = (self.envelopes.len() - start) as u32;
        self.from[sender.index()] = Span { start: start as u32, len };
    }
}

/// Double-buffered envelopes, grouped by sender.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct MessageBus {
    /// Envelopes published in the previous round, grouped by sender.
    delivering: Vec<Envelope>,
    delivering_from: Vec<Span>,
    /// Envelopes being published this round.
    publishing: Vec<Envelope>,
    publishing_from: Vec<Span>,
}

impl MessageBus {
    /// A bus for sensors `0..n`.
    pub fn new(n: usize) -> Self {
        Self {
            delivering: Vec::new(),
            delivering_from: vec![Span::default(); n],
            publishing: Vec::new(),
            publishing_from: vec![Span::default(); n],
        }
    }

    /// The round's two halves at once: what is delivered (read while the round runs) and
    /// where this round's envelopes go.
    pub fn halves(&mut self) -> (Delivering<'_>, Publishing<'_>) {
        (
            Delivering { envelopes: &self.delivering, from: &self.delivering_from },
            Publishing { envelopes: &mut self.publishing, from: &mut self.publishing_from },
        )
    }

    /// Ends the round: this round's envelopes become the next round's deliveries.
    pub fn end_round(&mut self) {
        std::mem::swap(&mut self.delivering, &mut self.publishing);
        std::mem::swap(&mut self.delivering_from, &mut self.publishing_from);
        self.publishing.clear();
        self.publishing_from.fill(Span::default());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_proto::{Beacon, Body, Destination};

    fn beacon_from(id: AgentId) -> Envelope {
        let b = Beacon::resting(id, 1);
        Envelope { from: id, to: Destination::Broadcast, body: Body::Beacon(b) }
    }

    /// The senders of what `receiver` gets from those in `radio` this round.
    fn heard(bus: &mut MessageBus, receiver: u32, radio: &[AgentId]) -> Vec<AgentId> {
        bus.halves().0.offered(AgentId(receiver), radio).map(|(_, e)| e.from).collect()
    }

    #[test]
    fn delivers_next_round_only_from_radio_neighbours() {
        let mut bus = MessageBus::new(3);
        let (_, mut publishing) = bus.halves();
        publishing.publish(AgentId(0), [beacon_from(AgentId(0))].into_iter());
        publishing.publish(
            AgentId(2),
            [beacon_from(AgentId(2)), Envelope { to: Destination::To(AgentId(0)), ..beacon_from(AgentId(2)) }]
                .into_iter(),
        );
        let both = [AgentId(0), AgentId(2)];
        assert!(heard(&mut bus, 1, &both).is_empty(), "nothing is delivered in the round it is sent");
        bus.end_round();
        assert_eq!(heard(&mut bus, 1, &both), vec![AgentId(0), AgentId(2)]);
        let only_2 = heard(&mut bus, 1, &[AgentId(2)]);
        assert_eq!(only_2.len(), 1, "only radio neighbours are heard; addressed mail only by its addressee");
        assert_eq!(heard(&mut bus, 0, &[AgentId(2)]).len(), 2);
        bus.end_round();
        assert!(heard(&mut bus, 1, &both).is_empty(), "a message is delivered once");
    }
}
