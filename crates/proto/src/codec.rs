//! The wire format of envelopes: one encode and one decode function, the only places that
//! name the codec. A message is a version byte followed by the envelope in bincode 2 with
//! fixed-width little-endian integers (so a beacon always has the same size). Decoding rejects
//! another version, malformed input and trailing bytes, and never panics.
//!
//! bincode is unmaintained: 2.0.1 is its last release that builds (docs/architecture.md).

use crate::envelope::Envelope;

/// Version of the wire format; bumped on any change of the envelope's shape.
pub const WIRE_VERSION: u8 = 1;

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_little_endian().with_fixed_int_encoding()
}

/// Why bytes could not be decoded into an envelope.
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
    /// The bytes do not form an envelope.
    #[error("malformed message: {0}")]
    Malformed(String),
    /// An envelope was decoded but bytes were left over.
    #[error("{0} trailing bytes after the envelope")]
    TrailingBytes(usize),
}

/// Appends the wire form of `envelope` to `out`.
pub fn encode(envelope: &Envelope, out: &mut Vec<u8>) {
    out.push(WIRE_VERSION);
    // Writing into a Vec cannot fail, and every envelope is serializable.
    let _ = bincode::serde::encode_into_std_write(envelope, out, config());
}

/// The number of bytes [`encode`] appends for `envelope`, without encoding it.
pub fn encoded_len(envelope: &Envelope) -> usize {
    let mut size = bincode::enc::write::SizeWriter::default();
    let _ = bincode::serde::encode_into_writer(envelope, &mut size, config());
    1 + size.bytes_written
}

/// The envelope in `bytes`, which must hold exactly one message.
pub fn decode(bytes: &[u8]) -> Result<Envelope, DecodeError> {
    let (&version, body) = bytes.split_first().ok_or(DecodeError::Empty)?;
    if version != WIRE_VERSION {
        return Err(DecodeError::Version { found: version });
    }
    let (envelope, used): (Envelope, usize) =
        bincode::serde::decode_from_slice(body, config()).map_err(|e| DecodeError::Malformed(e.to_string()))?;
    match body.len() - used {
        0 => Ok(envelope),
        left => Err(DecodeError::TrailingBytes(left)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::beacon::Beacon;
    use crate::envelope::{Body, Destination};
    use proptest::prelude::*;

    fn envelope() -> impl Strategy<Value = Envelope> {
        (any::<u32>(), any::<u64>(), any::<[f64; 7]>(), any::<u32>(), proptest::option::of(any::<u32>())).prop_map(
            |(id, round, x, group, to)| Envelope {
                from: id,
                to: to.map_or(Destination::Broadcast, Destination::To),
                body: Body::Beacon(Beacon {
                    id,
                    round,
                    t: x[0],
                    q: [x[1], x[2]],
                    p: [x[3], x[4]],
                    d_alpha: x[5],
                    r_alpha: x[6],
                    r: -x[5],
                    group,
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
            let back = decode(&bytes).expect("decodes");
            prop_assert!(same_bits(&back, &e), "{:?} != {:?}", back, e);
        }

        #[test]
        fn rejects_trailing_and_truncated_bytes(e in envelope(), extra in 1usize..8, cut in 1usize..40) {
            let mut bytes = Vec::new();
            encode(&e, &mut bytes);
            let mut longer = bytes.clone();
            longer.extend(std::iter::repeat_n(0u8, extra));
            prop_assert_eq!(decode(&longer), Err(DecodeError::TrailingBytes(extra)));
            let short = &bytes[..bytes.len().saturating_sub(cut).max(1)];
            prop_assert!(matches!(decode(short), Err(DecodeError::Malformed(_))));
        }

        #[test]
        fn never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            let _ = decode(&bytes);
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
        assert_eq!(decode(&bytes), Err(DecodeError::Version { found: WIRE_VERSION + 1 }));
        assert_eq!(decode(&[]), Err(DecodeError::Empty));
    }

    fn envelope_with(id: u32, x: f64) -> Envelope {
        let b = Beacon { id, round: id as u64, t: x, q: [x; 2], p: [x; 2], d_alpha: x, r_alpha: x, r: x, group: id };
        Envelope { from: id, to: Destination::Broadcast, body: Body::Beacon(b) }
    }
}
