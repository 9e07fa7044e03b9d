//! The host gateway of a run over several hosts (`flock-gateway`, one per host). Sensors keep
//! talking iceoryx2 on their own host; what crosses a host's border goes over one zenoh session
//! per gateway: observations from the world's host to the sensors of the others, their controls
//! back, and the beacons and SGGP envelopes of a sensor to each other host that may hear it
//! ([`border`]). The lock-step holds across hosts: a round begins on a host only once the
//! world's host's observations and every other host's end-of-round marker of the round before
//! are in ([`sensor_side`]), and the world integrates a round only with every control, which the
//! world's host's gateway hands it after the envelopes that came with it ([`world_side`]). No
//! sensor process and no world process knows about hosts.
//!
//! The binary starts either side: on the world's host `flock run --hosts` starts it with the
//! plan; it connects the waiting hosts, offers them the run, and relays. On another host `flock
//! host` starts it once it has accepted an offer.

pub mod border;
pub mod crossings;
pub mod frame;
pub mod hosts;
pub mod link;
pub mod offer;
pub mod plan;
pub mod sensor_side;
pub mod session;
pub mod start;
pub mod watched;
pub mod world_side;

pub use crossings::{Count, Crossings};
pub use hosts::{HostsError, HostsFile};
pub use offer::{Offer, OfferReply};
pub use plan::{HostIndex, HostName, Plan, MAX_RUN_ID, WORLD_HOST};
pub use session::{Secret, SecretError};
pub use start::{main, GatewayArgs, Side};
pub use world_side::WorldSideReport;

use serde::de::DeserializeOwned;
use serde::Serialize;

/// The types that travel between gateways (and to a waiting host), each encoded as a frame of
/// [`flock_proto::codec::encode_frame`].
pub trait OverZenoh: Serialize + DeserializeOwned {
    /// The value's bytes.
    fn encode(&self) -> Vec<u8> {
        let mut out = Vec::new();
        flock_proto::codec::encode_frame(self, &mut out);
        out
    }

    /// The value in `bytes`.
    fn decode(bytes: &[u8]) -> Result<Self, flock_proto::codec::DecodeError> {
        flock_proto::codec::decode_frame(bytes)
    }
}

/// Why a gateway stopped.
#[derive(Debug, thiserror::Error)]
pub enum GatewayError {
    /// An iceoryx2 port.
    #[error(transparent)]
    Port(#[from] flock_ipc::PortError),
    /// The zenoh session.
    #[error(transparent)]
    Link(link::LinkError),
    /// Opening the zenoh session failed.
    #[error("opening the zenoh session with {endpoint}: {source}")]
    Open {
        /// The endpoint.
        endpoint: String,
        /// zenoh's reason.
        #[source]
        source: zenoh::Error,
    },
    /// The run id.
    #[error(transparent)]
    RunId(#[from] flock_ipc::RunIdError),
    /// The scenario.
    #[error(transparent)]
    Scenario(#[from] flock_model::scenario::ScenarioError),
    /// The secret.
    #[error(transparent)]
    Secret(#[from] SecretError),
    /// A file of the gateway's.
    #[error("{path}: {source}")]
    File {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The plan file does not parse.
    #[error("{path}: {message}")]
    Plan {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        message: String,
    },
    /// Hosts did not connect in time.
    #[error("{} never connected to {endpoint} within {waited:?}: is `flock host --connect {endpoint} --name NAME` running there, with the run's secret?", hosts_named(hosts))]
    NeverConnected {
        /// The hosts.
        hosts: Vec<String>,
        /// The world's endpoint.
        endpoint: String,
        /// How long the run waited.
        waited: std::time::Duration,
    },
    /// A host refused the run.
    #[error("host {host} refused the run: {why}")]
    Refused {
        /// The host.
        host: String,
        /// Its reason.
        why: String,
    },
    /// Hosts connected but their sensors did not all greet in time.
    #[error("{} did not get ready (every sensor greeting) within {waited:?}", hosts_named(hosts))]
    NotReady {
        /// The hosts.
        hosts: Vec<String>,
        /// How long the run waited.
        waited: std::time::Duration,
    },
    /// A host's gateway left (before the rounds began, or the world's during the run).
    #[error("host {0} left the run")]
    HostLeft(String),
    /// Sensors of this host did not greet in time.
    #[error("sensors {silent:?} of this host did not greet within {waited:?}")]
    Greetings {
        /// Some of them.
        silent: Vec<u32>,
        /// How long the gateway waited.
        waited: std::time::Duration,
    },
    /// This host's launcher ended during the run.
    #[error("this host's launcher (flock host) is gone")]
    LauncherGone,
    /// The world process ended before the rounds began.
    #[error("the world process ended before the run began")]
    WorldGone,
    /// Another gateway broke the protocol between gateways.
    #[error("protocol between gateways: {0}")]
    Protocol(&'static str),
}

fn hosts_named(hosts: &[String]) -> String {
    match hosts {
        [one] => format!("host {one}"),
        many => format!("hosts {}", many.join(", ")),
    }
}
