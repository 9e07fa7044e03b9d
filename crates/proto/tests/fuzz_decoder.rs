//! A mutation fuzzer for the wire decoder (`codec::decode` of envelopes and observations).
//! It starts from the golden vector of every message kind and mutates them (bit flips, random
//! and boundary bytes, huge length fields, insertions, deletions, duplicated ranges,
//! truncation, splices of two messages), and checks for each input that decoding
//!
//! - never panics (and so never aborts on a huge allocation), and
//! - accepts only canonical bytes: whatever decodes encodes back to exactly the same bytes.
//!
//! In `cargo test` it runs for a moment; a long run is
//! `FLOCK_FUZZ_SECONDS=600 cargo test --release -p flock-proto --test fuzz_decoder -- --nocapture`
//! (`FLOCK_FUZZ_SEED` picks another stream of mutations). A failure prints the input in hex.

mod golden;

use flock_core::draws::Draws;
use flock_proto::{codec, Envelope, Observation};
use std::time::{Duration, Instant};

/// A draw in `0..n` (0 if `n` is 0).
fn pick(draws: &mut Draws, n: usize) -> usize {
    draws.below(n as u64) as usize
}

/// Values that make decoders trip: zero, all ones, high bits, and lengths near the limits.
const BOUNDARY: [u64; 8] = [0, 1, 0x7f, 0xff, 0xffff_ffff, u64::MAX, 1 << 31, 1 << 62];

/// `input` changed by one to four mutations, some of them splicing in `other`.
fn mutate(draws: &mut Draws, input: &[u8], other: &[u8]) -> Vec<u8> {
    let mut bytes = input.to_vec();
    for _ in 0..1 + pick(draws, 4) {
        let at = pick(draws, bytes.len().max(1));
        match pick(draws, 9) {
            0 if !bytes.is_empty() => bytes[at] ^= 1 << pick(draws, 8),
            1 if !bytes.is_empty() => bytes[at] = draws.next_u64() as u8,
            2 => {
                // A boundary value over 1, 4 or 8 bytes (lengths, counts, tags).
                let value = BOUNDARY[pick(draws, BOUNDARY.len())].to_le_bytes();
                let width = [1, 4, 8][pick(draws, 3)];
                for (k, b) in value.iter().take(width).enumerate() {
                    if let Some(slot) = bytes.get_mut(at + k) {
                        *slot = *b;
                    }
                }
            }
            3 => {
                let extra: Vec<u8> = (0..1 + pick(draws, 16)).map(|_| draws.next_u64() as u8).collect();
                bytes.splice(at..at, extra);
            }
            4 if !bytes.is_empty() => {
                let end = (at + 1 + pick(draws, 16)).min(bytes.len());
                bytes.drain(at..end);
            }
            5 if !bytes.is_empty() => {
                let end = (at + 1 + pick(draws, 32)).min(bytes.len());
                let copy = bytes[at..end].to_vec();
                bytes.splice(at..at, copy);
            }
            6 => bytes.truncate(at),
            7 if !other.is_empty() => {
                // The head of this message, the tail of another.
                let from = pick(draws, other.len());
                bytes.truncate(at);
                bytes.extend_from_slice(&other[from..]);
            }
            _ => {
                // Keep the version byte valid more often, so mutations reach the body.
                if let Some(first) = bytes.first_mut() {
                    *first = codec::WIRE_VERSION;
                }
            }
        }
    }
    bytes
}

/// A count with `came_by` written as a present empty list.
const FOUND_NON_CANONICAL: &str = "0e0700000001000000090000000100000000000000760200000000000000000000010000000200000002000000000000000100800200000000000007004d00680000000200020000000000000007000000fdff01fbff02000009000000feff02faff0100010700000001000000000000000c00000001000000000000000f00000001000000000000000900000001010000000000000000";

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Decodes `bytes` as a `T`; what decodes must encode back to the same bytes.
fn check<T: codec::WireMessage + std::fmt::Debug>(bytes: &[u8], kind: &str) -> bool {
    let decoded = std::panic::catch_unwind(|| codec::decode::<T>(bytes))
        .unwrap_or_else(|_| panic!("decoding {kind} panicked on {}", hex(bytes)));
    match decoded {
        Ok(message) => {
            let mut again = Vec::new();
            codec::encode(&message, &mut again);
            assert!(again == bytes, "{kind} decoded from {} encodes to {}: {message:?}", hex(bytes), hex(&again));
            true
        }
        Err(_) => false,
    }
}

#[test]
fn the_decoder_survives_mutated_messages() {
    let seconds: f64 = std::env::var("FLOCK_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(2.0);
    let seed: u64 = std::env::var("FLOCK_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    let corpus: Vec<Vec<u8>> = golden::ALL.iter().map(|(_, text)| golden::bytes(text)).collect();
    // Every seed decodes (as its kind) and is canonical.
    for (bytes, (name, _)) in corpus.iter().zip(golden::ALL) {
        let decodes = match name {
            "observation" | "ideal observation" => check::<Observation>(bytes, name),
            _ => check::<Envelope>(bytes, name),
        };
        assert!(decodes, "the golden {name} decodes");
    }
    // Found by this fuzzer: a `Count` whose `came_by` is present but empty (written as none)
    // decoded, and encoded back one byte shorter.
    let found = golden::bytes(FOUND_NON_CANONICAL);
    assert!(!check::<Envelope>(&found, "the found count"), "a present empty list is malformed");
    let mut draws = Draws(seed);
    let until = Instant::now() + Duration::from_secs_f64(seconds);
    let (mut inputs, mut accepted) = (0u64, 0u64);
    // Mutants that decode join the pool, so later mutations start from them too.
    let mut pool = corpus.clone();
    while Instant::now() < until {
        for _ in 0..256 {
            let input = &pool[pick(&mut draws, pool.len())];
            let other = &pool[pick(&mut draws, pool.len())];
            let bytes = mutate(&mut draws, input, other);
            let envelope = check::<Envelope>(&bytes, "an envelope");
            let observation = check::<Observation>(&bytes, "an observation");
            inputs += 1;
            if envelope || observation {
                accepted += 1;
                if pool.len() < 4096 {
                    pool.push(bytes);
                }
            }
        }
    }
    println!(
        "fuzz_decoder: {inputs} inputs in {seconds} s ({:.0}/s, seed {seed}), {accepted} decoded, {} kept as seeds",
        inputs as f64 / seconds,
        pool.len()
    );
    assert!(inputs > 1000, "the fuzzer ran ({inputs} inputs)");
}
