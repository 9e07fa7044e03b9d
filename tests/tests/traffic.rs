//! Traffic accounting: what the sensors say they sent equals what the runtime counted per
//! sensor and round, and the bytes are the wire sizes of the codec.

use flock_model::initial::initial_states;
use flock_proto::AgentId;
use flock_proto::{codec, Beacon, Body, Destination, Envelope, MessageKind, TrafficTally};
use flock_sim::{InProcessRuntime, Rounds};
use flock_testkit::shipped;

#[test]
fn sensors_and_bus_agree_on_messages_and_bytes() {
    let scenario = shipped("free-space.toml", &["sensors.count=40"]);
    let initial = initial_states(&scenario).expect("states");
    let mut runtime = InProcessRuntime::new(scenario.world_config(), scenario.sensor_config(), &initial);
    let rounds = 25;
    let mut carried = TrafficTally::default();
    for _ in 0..rounds {
        InProcessRuntime::sense_and_decide(&mut runtime);
        let observations: Vec<usize> = (0..40).map(|id| observation_bytes(&runtime, id)).collect();
        for (id, tally) in runtime.round_traffic().iter().enumerate() {
            assert_eq!(tally.messages(MessageKind::Observation), 1);
            assert_eq!(tally.bytes(MessageKind::Observation), observations[id] as u64);
            assert_eq!(tally.messages(MessageKind::Control), 1);
            assert_eq!(tally.bytes(MessageKind::Control), codec::CONTROL_WIRE_BYTES as u64);
            carried.add(tally);
        }
        InProcessRuntime::integrate(&mut runtime);
    }
    let sent: u64 = runtime.agents().iter().map(|a| a.traffic().sent(MessageKind::Beacon)).sum();
    assert_eq!(sent, 40 * rounds, "one beacon per sensor and round");
    assert_eq!(carried.messages(MessageKind::Beacon), sent);
    let beacon = Envelope {
        from: AgentId(0),
        to: Destination::Broadcast,
        body: Body::Beacon(Beacon { d_alpha: 0.0, r_alpha: 0.0, r: 0.0, ..Beacon::resting(AgentId(0), 0) }),
    };
    assert_eq!(carried.bytes(MessageKind::Beacon), sent * codec::encoded_len(&beacon) as u64);
}

fn observation_bytes(runtime: &InProcessRuntime, id: u32) -> usize {
    let obs = runtime.world().observations().iter().find(|o| o.id == AgentId(id)).expect("every sensor is observed");
    codec::encoded_len(obs)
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
    assert_eq!(summary.messages_total, 3 * 10 * 6, "an observation, a beacon and a control per sensor and round");
    for kind in ["observation", "beacon", "control"] {
        assert_eq!(summary.messages_by_kind.get(kind), Some(&60), "{kind}");
    }
    assert_eq!(summary.bytes_by_kind["control"], 60 * codec::CONTROL_WIRE_BYTES as u64);
    assert_eq!(summary.bytes_total, summary.bytes_by_kind.values().sum::<u64>());
    assert_eq!(summary.bytes_by_kind["beacon"] % 60, 0);
    assert_eq!(summary.groups.len(), 1, "one target, one group");
    assert_eq!((summary.groups[0].target.0, summary.groups[0].size), (0, 10));
}
