//! How the world's host asks a waiting `flock host` to take part in a run: a zenoh query on
//! the host's key ([`crate::session::waiting_host`]) carrying an [`Offer`], answered by an
//! [`OfferReply`].

use crate::plan::{HostIndex, Plan};
use serde::{Deserialize, Serialize};

/// Everything a host needs to start its part of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Offer {
    /// The run's layout.
    pub plan: Plan,
    /// The host asked.
    pub host: HostIndex,
    /// The scenario file's name and text, as the world's host read it.
    pub scenario_name: String,
    /// Its text.
    pub scenario_text: String,
    /// The overrides (`--set`), as given to `flock run`.
    pub overrides: Vec<String>,
    /// The wait strategy's name.
    pub wait: String,
    /// The pace's name.
    pub pace: String,
    /// The subscriber limit of the beacon services.
    pub max_listeners: usize,
}

/// A host's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum OfferReply {
    /// The host starts its part.
    Accepted,
    /// It cannot, and says why.
    Refused(String),
}

impl crate::OverZenoh for Offer {}
impl crate::OverZenoh for OfferReply {}
