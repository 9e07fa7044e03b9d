//! A sensor's state in the session it is in: the attempt, and the stage of the attempt as an
//! enum that carries what only that stage has (the growth), so a growth without a win, or a
//! seed that is still electing, cannot be written down.

use crate::sggp::digest::{Phase, SessionId};
use crate::sggp::election::Election;
use crate::sggp::messages::Grow;
use crate::sggp::plan::SessionPlan;
use crate::AgentId;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// A sensor's part in one session.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Session {
    /// The session.
    pub id: SessionId,
    /// What it moves.
    pub plan: SessionPlan,
    /// Whether this sensor joined the receiver in this session (it then relays later attempts).
    pub joined: bool,
    /// Whether this sensor learnt that an attempt of this session was won.
    pub won_before: bool,
    /// The attempt (0 first).
    pub attempt: u16,
    /// The attempt's election (the count tree stays in use while growing).
    pub election: Election,
    /// Where the attempt is.
    pub stage: Stage,
    /// Electing as a donor sensor: what its digest tells of what earlier changes still owe
    /// the donor ([`crate::sggp::owed::owed_hops`]).
    pub owed: u8,
}

/// Where a sensor is in an attempt.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) enum Stage {
    /// Electing the seed.
    Electing,
    /// The attempt was won: the sensor's part in the growth.
    Growing(Growth),
    /// The session ended in this round; the sensor finishes it at the round's end, keeping
    /// the admission of the growth it was in, if any.
    Done {
        /// The `Grow` it passed on, if it was growing.
        admission: Option<Grow>,
        /// Whether it ran its election out, learning of no win.
        ran_out: bool,
    },
}

impl Stage {
    /// The phase its digest tells.
    pub fn phase(&self) -> Phase {
        match self {
            Stage::Electing => Phase::Electing,
            Stage::Growing(_) => Phase::Growing,
            Stage::Done { .. } => Phase::Done,
        }
    }
}

/// How a sensor learnt of the growth of a won attempt, and so what it does in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub(super) enum Place {
    /// It won: it gave `given` donor sensors, passes the growth on and ends the session.
    Seed {
        /// How many donor sensors it gave when it won.
        given: usize,
    },
    /// A `Grow` named it a son of `father`: it passes the growth on and reports back.
    Son {
        /// The sensor that named it.
        father: AgentId,
    },
    /// It overheard a `Grow` from `from` that did not name it: it only passes the admission
    /// on, and becomes a son of `from` once an admitted sensor takes it for father.
    Overheard {
        /// The sender of the `Grow` it overheard.
        from: AgentId,
    },
    /// A neighbour's digest told it of the win; the admission is still to come.
    Told,
}

/// A sensor's part in the growth of one attempt.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Growth {
    /// How it learnt of the growth.
    pub place: Place,
    /// Its own `Grow` (the seed's admission, its sons).
    pub message: Grow,
    /// Sons that reported `Grown`.
    pub grown: BTreeSet<AgentId>,
}

impl Growth {
    /// The growth a sensor learnt of in `place`, with `message` to pass on (not sent yet).
    pub fn new(place: Place, message: Grow) -> Self {
        Growth { place, message, grown: BTreeSet::new() }
    }

    /// The father that named it.
    pub fn father(&self) -> Option<AgentId> {
        match self.place {
            Place::Son { father } => Some(father),
            _ => None,
        }
    }

    /// Whether it passes the growth on (the seed, or a named son) rather than only the
    /// admission.
    pub fn passes_on(&self) -> bool {
        matches!(self.place, Place::Seed { .. } | Place::Son { .. })
    }
}

impl Session {
    /// Ends the session in this round.
    pub fn end(&mut self) {
        let admission = match std::mem::replace(&mut self.stage, Stage::Electing) {
            Stage::Growing(g) => Some(g.message),
            Stage::Done { admission, .. } => admission,
            Stage::Electing => None,
        };
        self.stage = Stage::Done { admission, ran_out: false };
    }

    /// Ends the session in this round: its election ran out, and it learnt of no win (so it
    /// holds no admission).
    pub fn run_out(&mut self) {
        self.stage = Stage::Done { admission: None, ran_out: true };
    }

    /// Whether it has no part in the session and only passes its waves and counts on: it came
    /// into the donor after the session's change ([`crate::sggp::tally::Tally::passers`]).
    pub fn passing(&self) -> bool {
        self.election.is_passing()
    }

    /// Whether this sensor is the seed of the attempt.
    pub fn is_seed(&self) -> bool {
        matches!(&self.stage, Stage::Growing(g) if matches!(g.place, Place::Seed { .. }))
    }

    /// Its growth, while growing.
    pub fn growth(&self) -> Option<&Growth> {
        match &self.stage {
            Stage::Growing(g) => Some(g),
            _ => None,
        }
    }
}
