//! Envelopes: every message between sensors, addressed or broadcast.

use crate::beacon::Beacon;
use crate::sggp::ProtocolMessage;
use crate::traffic::MessageKind;
use crate::AgentId;
use serde::{Deserialize, Serialize};

/// Who should receive an envelope. Only sensors within radio range ever can.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Destination {
    /// Every radio neighbour.
    Broadcast,
    /// One sensor.
    To(AgentId),
}

/// The content of a message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Body {
    /// The sender's state of the round.
    Beacon(Beacon),
    /// An SGGP message (docs/protocol.md).
    Protocol(ProtocolMessage),
}

/// A message as the runtimes carry it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// Sender.
    pub from: AgentId,
    /// Receiver(s).
    pub to: Destination,
    /// Content.
    pub body: Body,
}

impl Envelope {
    /// The traffic category of this message.
    pub fn kind(&self) -> MessageKind {
        match &self.body {
            Body::Beacon(_) => MessageKind::Beacon,
            Body::Protocol(ProtocolMessage::Count(_)) => MessageKind::Count,
            Body::Protocol(ProtocolMessage::Grow(_)) => MessageKind::Grow,
            Body::Protocol(ProtocolMessage::Grown(_)) => MessageKind::Grown,
        }
    }

    /// The sender's round (world tick) in which it sent this envelope.
    pub fn sent_round(&self) -> u64 {
        match &self.body {
            Body::Beacon(beacon) => beacon.round,
            Body::Protocol(message) => message.sent_round(),
        }
    }

    /// Whether `receiver` is meant to get this envelope.
    pub fn is_for(&self, receiver: AgentId) -> bool {
        match self.to {
            Destination::Broadcast => self.from != receiver,
            Destination::To(id) => id == receiver,
        }
    }
}
