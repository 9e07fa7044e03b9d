//! The sensor's hot paths: one step of a sensor hearing k neighbours, and the encoding and
//! decoding of each kind of message on the wire (the golden vectors of
//! `tests/golden/mod.rs`). Divan prints the time per call; the step's throughput counts
//! neighbours heard.
//!
//! `cargo bench -p flock-sim --bench hot_paths`

#[path = "../../proto/tests/golden/mod.rs"]
mod golden;

use flock_core::Vec2;
use flock_proto::*;
use std::path::Path;
use std::sync::Arc;

fn main() {
    divan::main();
}

/// The sensor configuration of `scenarios/case1-split.toml` (d = 7.5, adaptive law, SGGP).
fn config() -> Arc<SensorConfig> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/case1-split.toml");
    let scenario = flock_model::scenario::load(&path, &[]).expect("the shipped Case 1 loads");
    Arc::new(scenario.sensor_config())
}

/// Sensor 0 at the origin with `k` neighbours on a ring at the spacing d, in round `tick`.
fn observation(k: u32, tick: u64) -> Observation {
    Observation {
        id: AgentId(0),
        tick,
        t: tick as f64 * 0.002,
        q: Vec2::zeros(),
        targets: vec![SensedTarget { id: TargetId(0), q: Vec2::new(100.0, 0.0), p: Vec2::new(10.0, 0.0) }],
        radio: (1..=k).map(AgentId).collect(),
        ..Observation::default()
    }
}

/// The beacons of the `k` neighbours of [`observation`], sent in round `round`.
fn beacons(k: u32, round: u64) -> Vec<Envelope> {
    (1..=k)
        .map(|i| {
            let angle = std::f64::consts::TAU * i as f64 / k as f64;
            let mut b = Beacon::resting(AgentId(i), round);
            b.q = [7.5 * angle.cos(), 7.5 * angle.sin()];
            b.p = [1.0, 0.5];
            Envelope { from: AgentId(i), to: Destination::Broadcast, body: Body::Beacon(b) }
        })
        .collect()
}

/// One step of a sensor that hears `k` neighbours' beacons (after two rounds of listening).
#[divan::bench(args = [0, 4, 8, 16, 32])]
fn sensor_step(bencher: divan::Bencher, k: u32) {
    let mut agent = SensorAgent::new(AgentId(0), config());
    let mut outbox = Vec::new();
    agent.step(&observation(k, 0), &[], &mut outbox);
    agent.step(&observation(k, 1), &beacons(k, 0), &mut outbox);
    let (obs, inbox) = (observation(k, 2), beacons(k, 1));
    bencher.counter(divan::counter::ItemsCount::new(k.max(1) as usize)).bench_local(|| {
        outbox.clear();
        divan::black_box(agent.step(&obs, &inbox, &mut outbox))
    });
}

/// The golden vector named `name`, decoded.
fn message(name: &str) -> (Vec<u8>, Option<Envelope>, Option<Observation>) {
    let (_, text) = golden::ALL.iter().find(|(n, _)| *n == name).expect("a golden vector");
    let bytes = golden::bytes(text);
    let envelope = codec::decode::<Envelope>(&bytes).ok();
    let observation = codec::decode::<Observation>(&bytes).ok();
    (bytes, envelope, observation)
}

const KINDS: [&str; 7] =
    ["beacon", "beacon with digest", "beacon with pocket", "count", "grow", "grown", "observation"];

/// Encoding one message of each kind (into a buffer kept across calls, as the ports do).
#[divan::bench(args = KINDS)]
fn encode(bencher: divan::Bencher, kind: &str) {
    let (bytes, envelope, observation) = message(kind);
    let mut out = Vec::with_capacity(2048);
    bencher.counter(divan::counter::BytesCount::new(bytes.len())).bench_local(|| {
        out.clear();
        match (&envelope, &observation) {
            (Some(e), _) => codec::encode(e, &mut out),
            (None, Some(o)) => codec::encode(o, &mut out),
            (None, None) => unreachable!("every golden vector decodes"),
        }
        divan::black_box(out.len())
    });
}

/// Decoding one message of each kind.
#[divan::bench(args = KINDS)]
fn decode(bencher: divan::Bencher, kind: &str) {
    let (bytes, envelope, _) = message(kind);
    bencher.counter(divan::counter::BytesCount::new(bytes.len())).bench_local(|| {
        if envelope.is_some() {
            divan::black_box(codec::decode::<Envelope>(&bytes).is_ok())
        } else {
            divan::black_box(codec::decode::<Observation>(&bytes).is_ok())
        }
    });
}
