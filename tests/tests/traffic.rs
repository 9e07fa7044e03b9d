//! Traffic accounting: what the sensors say they sent equals what the bus carried, and the
//! bytes are the wire sizes of the codec.

mod common;

use common::shipped;
use flock_proto::{codec, Beacon, Body, Destination, Envelope, MessageKind};
use flock_sim::InProcessRuntime;
use flock_world::initial::initial_states;

#[test]
fn sensors_and_bus_agree_on_messages_and_bytes() {
    let scenario = shipped("free-space.toml", &["sensors.count=40"]);
    let initial = initial_states(&scenario).expect("states");
    let mut runtime = InProcessRuntime::new(scenario.world_config(), scenario.sensor_config(), &initial);
    let rounds = 25;
    for _ in 0..rounds {
        runtime.sense_and_decide();
        runtime.integrate();
    }
    let sent: u64 = runtime.agents().iter().map(|a| a.traffic().sent(MessageKind::Beacon)).sum();
    let carried = runtime.traffic();
    assert_eq!(sent, 40 * rounds, "one beacon per sensor and round");
    assert_eq!(carried.messages(MessageKind::Beacon), sent);
    let beacon = Envelope {
        from: 0,
        to: Destination::Broadcast,
        body: Body::Beacon(Beacon {
            id: 0,
            round: 0,
            t: 0.0,
            q: [0.0; 2],
            p: [0.0; 2],
            d_alpha: 0.0,
            r_alpha: 0.0,
            r: 0.0,
            group: 0,
        }),
    };
    assert_eq!(carried.bytes(MessageKind::Beacon), sent * codec::encoded_len(&beacon) as u64);
}

#[test]
fn the_summary_reports_the_totals() {
    let scenario = shipped("free-space.toml", &["sensors.count=10", "duration=0.01"]);
    struct Nothing;
    impl flock_sim::RunObserver for Nothing {
        fn on_tick(&mut self, _: &flock_sim::TickView<'_>) -> std::io::Result<()> {
            Ok(())
        }
    }
    let summary = flock_sim::run(&scenario, &mut Nothing, &mut |_| {}).expect("run");
    assert_eq!(summary.messages_total, 10 * 6);
    assert_eq!(summary.messages_by_kind.get("beacon"), Some(&60));
    assert_eq!(summary.bytes_total, summary.bytes_by_kind["beacon"]);
    assert_eq!(summary.bytes_total % 60, 0);
    assert!(summary.bytes_total > 0);
}
