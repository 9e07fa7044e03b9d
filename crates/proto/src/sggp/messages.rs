//! The addressed SGGP messages. Everything else a sensor says about a session travels in the
//! digest of its beacon ([`crate::sggp::Digest`]).

use crate::sggp::tally::Tally;
use crate::sggp::SessionId;
use crate::AgentId;
use serde::{Deserialize, Serialize};

/// Most sons one growth message names (a father with more admits only these; a later attempt
/// admits the rest).
pub const MAX_SONS: usize = 16;

/// Most protocol messages a sensor sends in one round (a count, a growth message and a growth
/// report), besides its beacon.
pub const MAX_PER_ROUND: usize = 3;

/// An SGGP message, addressed to one neighbour or broadcast to them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ProtocolMessage {
    /// Son to father in the count tree: how many donor sensors the son's subtree holds, by
    /// growth key ([`crate::sggp::tally`]). The running count (the paper's CN) is the sum of
    /// these up the tree.
    Count(Count),
    /// Father to sons: the seed has won; each named son joins the new group if it is among
    /// the admitted (CN: the seed's exact count decides them), and passes the growth on; its
    /// direct brothers (DB) are the other sons named.
    Grow(Grow),
    /// Son to father: the growth below the son has finished.
    Grown(Grown),
}

impl ProtocolMessage {
    /// The session the message belongs to.
    pub fn session(&self) -> SessionId {
        match self {
            ProtocolMessage::Count(m) => m.session,
            ProtocolMessage::Grow(m) => m.session,
            ProtocolMessage::Grown(m) => m.session,
        }
    }

    /// The attempt the message belongs to.
    pub fn attempt(&self) -> u16 {
        match self {
            ProtocolMessage::Count(m) => m.attempt,
            ProtocolMessage::Grow(m) => m.attempt,
            ProtocolMessage::Grown(m) => m.attempt,
        }
    }

    /// The sender's round in which it sent the message.
    pub fn sent_round(&self) -> u64 {
        match self {
            ProtocolMessage::Count(m) => m.round,
            ProtocolMessage::Grow(m) => m.round,
            ProtocolMessage::Grown(m) => m.round,
        }
    }
}

/// See [`ProtocolMessage::Count`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Count {
    /// Session.
    pub session: SessionId,
    /// Attempt.
    pub attempt: u16,
    /// Sender's round.
    pub round: u64,
    /// The candidate this count is for (a count for a beaten candidate is ignored).
    pub seed: AgentId,
    /// The anchor its keys were measured from (a count for another anchor is ignored).
    pub anchor: AgentId,
    /// The count's sequence number ([`crate::sggp::Digest::seq`]).
    pub seq: u16,
    /// Donor sensors of the subtree by growth key.
    pub tally: Tally,
}

/// See [`ProtocolMessage::Grow`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grow {
    /// Session.
    pub session: SessionId,
    /// Attempt.
    pub attempt: u16,
    /// Sender's round.
    pub round: u64,
    /// The seed that won.
    pub seed: AgentId,
    /// The donor sensors admitted to the new group, by id (the seed's choice of the smallest
    /// growth keys; passed on unchanged). A donor sensor that hears its id in any `Grow` of
    /// its attempt joins, named as a son or not.
    pub admitted: Vec<AgentId>,
    /// The sons that pass the growth on or join (DB: each son's direct brothers are the others).
    pub sons: Vec<AgentId>,
}

/// See [`ProtocolMessage::Grown`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grown {
    /// Session.
    pub session: SessionId,
    /// Attempt.
    pub attempt: u16,
    /// Sender's round.
    pub round: u64,
}
