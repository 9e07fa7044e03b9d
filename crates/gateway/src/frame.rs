//! What the gateways of a run send each other over zenoh, one frame per put, encoded by
//! [`flock_proto::codec::encode_frame`]. Messages of the sensors and the world travel inside as
//! the very bytes iceoryx2 carried on their host, so they arrive bit for bit.

use crate::plan::HostIndex;
use flock_ipc::ControlSample;
use serde::{Deserialize, Serialize};

/// One message relayed: the sensor it is from (an envelope) or for (an observation), and its
/// bytes on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Relayed {
    /// The sender of an envelope, the receiver of an observation.
    pub sensor: u32,
    /// The message as its port carried it.
    pub bytes: Vec<u8>,
}

/// A frame between two gateways.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Frame {
    /// A host's sensors have all greeted its gateway: the world's host may greet the world for
    /// them.
    Ready {
        /// The host.
        from: HostIndex,
    },
    /// World's host → a host, when round `round` begins: the observations of that host's
    /// sensors, the envelopes the world's host's sensors sent in round `round − 1` that the
    /// host's sensors may hear, and the sensors the world no longer observes (declared dead).
    Observe {
        /// The round.
        round: u64,
        /// The observations, by receiver.
        observations: Vec<Relayed>,
        /// The envelopes of round `round − 1`, by sender, each sender's in sending order.
        envelopes: Vec<Relayed>,
        /// The host's sensors whose observation service the world dropped.
        unobserved: Vec<u32>,
        /// Hosts the world's host has lost.
        lost: Vec<HostIndex>,
    },
    /// A host → another, during round `round`: controls of its sensors (to the world's host
    /// only), the envelopes those sensors sent in the round that the other host's sensors may
    /// hear, and its sensors whose processes are gone. `complete` marks the host's last frame
    /// of the round: every live sensor of it has answered.
    Answer {
        /// The sending host.
        from: HostIndex,
        /// The round.
        round: u64,
        /// The controls, as the sensors sent them.
        controls: Vec<ControlSample>,
        /// The envelopes, by sender, each sender's in sending order.
        envelopes: Vec<Relayed>,
        /// Sensors of the host whose processes ended.
        gone: Vec<u32>,
        /// Whether this is the host's last frame of the round.
        complete: bool,
    },
    /// World's host → every host: the world has ended the run.
    End,
    /// A host → the world's host, at its end: what it sent across its border.
    Report {
        /// The host.
        from: HostIndex,
        /// Its crossings.
        crossings: crate::crossings::Crossings,
    },
}

impl crate::OverZenoh for Frame {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::OverZenoh;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn frames_round_trip(round: u64, sensor: u32, bytes in proptest::collection::vec(any::<u8>(), 0..300), complete: bool) {
            let control = ControlSample::hello(flock_proto::AgentId(sensor));
            for frame in [
                Frame::Observe { round, observations: vec![Relayed { sensor, bytes: bytes.clone() }], envelopes: vec![], unobserved: vec![sensor], lost: vec![2] },
                Frame::Answer { from: 1, round, controls: vec![control], envelopes: vec![Relayed { sensor, bytes: bytes.clone() }], gone: vec![], complete },
                Frame::Ready { from: 3 },
                Frame::End,
            ] {
                prop_assert_eq!(Frame::decode(&frame.encode()).expect("decodes"), frame);
            }
        }

        #[test]
        fn any_bytes_decode_or_fail_without_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            let _ = Frame::decode(&bytes);
        }
    }
}
