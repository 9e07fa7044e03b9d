//! The wire format of variable-size messages (envelopes between sensors, observations from the
//! world): one encode and one decode function, the only places that name the codec. A message
//! is a version byte followed by the value in bincode 2 with fixed-width little-endian integers
//! (so a beacon always has the same size). Decoding rejects another version, malformed input
//! and trailing bytes, and never panics. Fixed-size messages (controls) travel as plain
//! `#[repr(C)]` values instead ([`CONTROL_WIRE_BYTES`]).
//!
//! Snapshots of whole runs ([`encode_snapshot`], [`decode_snapshot`]) are CBOR (ciborium)
//! instead: the state holds serde shapes bincode cannot read back (internally tagged enums,
//! skipped defaults, maps keyed by structs).
//!
//! bincode is unmaintained: 2.0.1 is its last release that builds (docs/architecture.md).

use crate::envelope::Envelope;
use crate::observation::Observation;
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Version of the wire format; bumped on any change of a message's shape or meaning.
pub const WIRE_VERSION: u8 = 14;

/// Size of a control on the wire: the fixed-size sample the multi-process runtime sends (tick,
/// id, group, u, desired distance, active range, the SGGP status, the round's traffic); the
/// in-process runtime counts the same.
pub const CONTROL_WIRE_BYTES: usize = 80 + 8 * crate::traffic::MessageKind::ALL.len();

/// The types that travel through [`encode`] and [`decode`].
pub trait WireMessage: Serialize + DeserializeOwned + sealed::Sealed {}

impl WireMessage for Envelope {}
impl WireMessage for Observation {}

mod sealed {
    pub trait Sealed {}
    impl Sealed for crate::envelope::Envelope {}
    impl Sealed for crate::observation::Observation {}
}

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_little_endian().with_fixed_int_encoding()
}

/// Why bytes could not be decoded into a message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// No bytes at all.
    #[error("empty message")]
    Empty,
    /// The message was written by another version of the wire format.
    #[error("wire version {found}, expected {WIRE_VERSION}")]
    Version {
        /// The version byte found.
        found: u8,
    },
    /// The frame was written by another version of the gateways' frames.
    #[error("frame version {found}, expected {FRAME_VERSION}")]
    FrameVersion {
        /// The version byte found.
        found: u8,
    },
    /// The bytes do not form a message of the expected type.
    #[error("malformed message: {0}")]
    Malformed(String),
    /// A message was decoded but bytes were left over.
    #[error("{0} trailing bytes after the message")]
    TrailingBytes(usize),
}

/// Appends the wire form of `message` to `out`.
pub fn encode<T: WireMessage>(message: &T, out: &mut Vec<u8>) {
    out.push(WIRE_VERSION);
    // Writing into a Vec cannot fail, and every wire message is serializable.
    let _ = bincode::serde::encode_into_std_write(message, out, config());
}

/// The number of bytes [`encode`] appends for `message`, without encoding it.
pub fn encoded_len<T: WireMessage>(message: &T) -> usize {
    let mut size = bincode::enc::write::SizeWriter::default();
    let _ = bincode::serde::encode_into_writer(message, &mut size, config());
    1 + size.bytes_written
}

/// The message in `bytes`, which must hold exactly one.
pub fn decode<T: WireMessage>(bytes: &[u8]) -> Result<T, DecodeError> {
    let (&version, body) = bytes.split_first().ok_or(DecodeError::Empty)?;
    if version != WIRE_VERSION {
        return Err(DecodeError::Version { found: version });
    }
    decode_whole(body)
}

/// The value in `body`, which must hold exactly one.
fn decode_whole<T: DeserializeOwned>(body: &[u8]) -> Result<T, DecodeError> {
    let (value, used): (T, usize) =
        bincode::serde::decode_from_slice(body, config()).map_err(|e| DecodeError::Malformed(e.to_string()))?;
    match body.len() - used {
        0 => Ok(value),
        left => Err(DecodeError::TrailingBytes(left)),
    }
}

/// Version of the frames host gateways exchange ([`encode_frame`]).
pub const FRAME_VERSION: u8 = 1;

/// Appends the wire form of `frame`, a message between the host gateways of a run over
/// several hosts (their types live with the gateway), to `out`: [`FRAME_VERSION`], then the
/// frame in the same bincode configuration as the wire messages.
pub fn encode_frame<T: Serialize>(frame: &T, out: &mut Vec<u8>) {
    out.push(FRAME_VERSION);
    let _ = bincode::serde::encode_into_std_write(frame, out, config());
}

/// The frame in `bytes`, which must hold exactly one, of [`FRAME_VERSION`].
pub fn decode_frame<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, DecodeError> {
    let (&version, body) = bytes.split_first().ok_or(DecodeError::Empty)?;
    if version != FRAME_VERSION {
        return Err(DecodeError::FrameVersion { found: version });
    }
    decode_whole(body)
}

/// First bytes of a snapshot file, then [`SNAPSHOT_VERSION`].
const SNAPSHOT_MAGIC: &[u8; 8] = b"FLOCKRUN";

/// Version of the snapshot format; bumped on any change of the shape of a run's state.
pub const SNAPSHOT_VERSION: u8 = 24;

/// Why a snapshot could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SnapshotError {
    /// The bytes do not begin like a snapshot.
    #[error("not a flocknet snapshot")]
    NotASnapshot,
    /// Another version of the format wrote it.
    #[error("snapshot version {found}, expected {SNAPSHOT_VERSION} (saved by another version of flocknet)")]
    Version {
        /// The version byte found.
        found: u8,
    },
    /// The bytes do not form the expected state.
    #[error("malformed snapshot: {0}")]
    Malformed(String),
}

/// The snapshot form of `state`: the magic, the version, then the state in CBOR (exact for
/// every `f64`, NaN included).
pub fn encode_snapshot<T: Serialize>(state: &T) -> Vec<u8> {
    let mut out = SNAPSHOT_MAGIC.to_vec();
    out.push(SNAPSHOT_VERSION);
    // Writing into a Vec cannot fail; a state that cannot be serialized is a bug.
    ciborium::into_writer(state, &mut out).expect("a run's state serializes");
    out
}

/// The state in `bytes` ([`encode_snapshot`]).
pub fn decode_snapshot<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, SnapshotError> {
    let body = bytes.strip_prefix(&SNAPSHOT_MAGIC[..]).ok_or(SnapshotError::NotASnapshot)?;
    let (&version, body) = body.split_first().ok_or(SnapshotError::NotASnapshot)?;
    if version != SNAPSHOT_VERSION {
        return Err(SnapshotError::Version { found: version });
    }
    ciborium::from_reader(body).map_err(|e| SnapshotError::Malformed(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::beacon::Beacon;
    use crate::envelope::{Body, Destination};
    use crate::sggp::owed::NOT_OWED;
    use crate::{AgentId, TargetId};
    use proptest::prelude::*;

    fn envelope() -> impl Strategy<Value = Envelope> {
        (any::<u32>(), any::<u64>(), any::<[f64; 7]>(), any::<u32>(), proptest::option::of(any::<u32>())).prop_map(
            |(id, round, x, group, to)| Envelope {
                from: AgentId(id),
                to: to.map_or(Destination::Broadcast, |to| Destination::To(AgentId(to))),
                body: Body::Beacon(Beacon {
                    id: AgentId(id),
                    round,
                    t: x[0],
                    q: [x[1], x[2]],
                    p: [x[3], x[4]],
                    d_alpha: x[5],
                    r_alpha: x[6],
                    r: -x[5],
                    group: TargetId(group),
                    sggp: None,
                    progress: None,
                }),
            },
        )
    }

    fn same_bits(a: &Envelope, b: &Envelope) -> bool {
        let mut x = Vec::new();
        let mut y = Vec::new();
        encode(a, &mut x);
        encode(b, &mut y);
        x == y
    }

    proptest! {
        #[test]
        fn round_trips_exactly_with_the_announced_length(e in envelope()) {
            let mut bytes = Vec::new();
            encode(&e, &mut bytes);
            prop_assert_eq!(bytes.len(), encoded_len(&e));
            let back: Envelope = decode(&bytes).expect("decodes");
            prop_assert!(same_bits(&back, &e), "{:?} != {:?}", back, e);
        }

        #[test]
        fn rejects_trailing_and_truncated_bytes(e in envelope(), extra in 1usize..8, cut in 1usize..40) {
            let mut bytes = Vec::new();
            encode(&e, &mut bytes);
            let mut longer = bytes.clone();
            longer.extend(std::iter::repeat_n(0u8, extra));
            prop_assert_eq!(decode::<Envelope>(&longer), Err(DecodeError::TrailingBytes(extra)));
            let short = &bytes[..bytes.len().saturating_sub(cut).max(1)];
            prop_assert!(matches!(decode::<Envelope>(short), Err(DecodeError::Malformed(_))));
        }

        #[test]
        fn never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            let _ = decode::<Envelope>(&bytes);
            let _ = decode::<Observation>(&bytes);
        }
    }

    fn observation() -> impl Strategy<Value = Observation> {
        use crate::observation::SensedTarget;
        use crate::sensing::SensedNeighbour;
        use flock_core::obstacle::{Circle, Obstacle, Wall};
        use flock_core::Vec2;
        let target = (any::<u32>(), any::<[f64; 4]>()).prop_map(|(id, x)| SensedTarget {
            id: TargetId(id),
            q: Vec2::new(x[0], x[1]),
            p: Vec2::new(x[2], x[3]),
        });
        let obstacle = (any::<bool>(), any::<[f64; 4]>()).prop_map(|(round, x)| {
            if round {
                Obstacle::Circle(Circle { centre: Vec2::new(x[0], x[1]), radius: x[2] })
            } else {
                Obstacle::Wall(Wall { point: Vec2::new(x[0], x[1]), normal: Vec2::new(x[2], x[3]) })
            }
        });
        (
            any::<(u32, u64, [f64; 5])>(),
            proptest::collection::vec(target, 0..4),
            proptest::collection::vec(obstacle, 0..4),
            proptest::collection::vec(any::<u32>(), 0..20),
            any::<bool>(),
        )
            .prop_map(|((id, tick, x), targets, obstacles, radio, ideal)| Observation {
                id: AgentId(id),
                tick,
                t: x[0],
                q: Vec2::new(x[1], x[2]),
                p: Vec2::new(x[3], x[4]),
                targets,
                obstacles,
                sensed: match ideal {
                    true => radio
                        .iter()
                        .map(|&j| SensedNeighbour { q: Vec2::new(x[0], f64::from(j)), p: Vec2::new(x[1], x[2]) })
                        .collect(),
                    false => Vec::new(),
                },
                radio: radio.into_iter().map(AgentId).collect(),
                assignment: None,
            })
    }

    proptest! {
        #[test]
        fn observations_round_trip_exactly(o in observation()) {
            let mut bytes = Vec::new();
            encode(&o, &mut bytes);
            prop_assert_eq!(bytes.len(), encoded_len(&o));
            let back: Observation = decode(&bytes).expect("decodes");
            let mut again = Vec::new();
            encode(&back, &mut again);
            prop_assert_eq!(again, bytes);
        }
    }

    #[test]
    fn beacons_have_one_size_and_versions_are_checked() {
        let a = envelope_with(1, 0.0);
        let b = envelope_with(u32::MAX, -1e300);
        assert_eq!(encoded_len(&a), encoded_len(&b));
        let mut bytes = Vec::new();
        encode(&a, &mut bytes);
        bytes[0] = WIRE_VERSION + 1;
        assert_eq!(decode::<Envelope>(&bytes), Err(DecodeError::Version { found: WIRE_VERSION + 1 }));
        assert_eq!(decode::<Envelope>(&[]), Err(DecodeError::Empty));
    }

    #[test]
    fn a_digest_adds_82_bytes_to_a_beacon_and_round_trips() {
        use crate::sggp::{Candidate, Digest, Phase, SessionId};
        let plain = envelope_with(3, 1.5);
        let Body::Beacon(mut beacon) = plain.body.clone() else { unreachable!("a beacon") };
        let best = Some(Candidate { distance: 12.5, id: AgentId(7) });
        beacon.sggp = Some(Digest {
            session: SessionId {
                epoch: 630,
                step: 0,
                part: 0,
                donor: TargetId(1),
                receiver: TargetId(2),
                before: crate::sggp::TargetSet(1 << 1),
            },
            attempt: 1,
            phase: Phase::Growing,
            ran_out: false,
            best,
            generation: 4,
            father: Some(AgentId(9)),
            seq: 3,
            anchor: best,
            anchor_hops: 11,
            heard: 1 << 9,
            pocket: None,
            owed: NOT_OWED,
        });
        let with = Envelope { body: Body::Beacon(beacon), ..plain.clone() };
        assert_eq!(encoded_len(&with), encoded_len(&plain) + 82);
        let mut bytes = Vec::new();
        encode(&with, &mut bytes);
        assert_eq!(decode::<Envelope>(&bytes), Ok(with));
    }

    fn envelope_with(id: u32, x: f64) -> Envelope {
        let b = Beacon {
            id: AgentId(id),
            round: id as u64,
            t: x,
            q: [x; 2],
            p: [x; 2],
            d_alpha: x,
            r_alpha: x,
            r: x,
            group: TargetId(id),
            sggp: None,
            progress: None,
        };
        Envelope { from: AgentId(id), to: Destination::Broadcast, body: Body::Beacon(b) }
    }
}
