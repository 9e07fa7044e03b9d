//! One multi-process round's messages over iceoryx2 shared memory, sent and received in one
//! process (the transport's own cost, without scheduling another process): an observation, a
//! beacon, a control sample, and a wake-up on an event service. The services belong to a run
//! of their own, removed at the end.
//!
//! `cargo bench -p flock-ipc --bench round_trip`

use flock_core::Vec2;
use flock_ipc::{
    beacon_limits, control_block, observation_limits, run_node, ControlPublisher, ControlSample, ControlSubscriber,
    EventLimits, InboxFaultSample, MessagePublisher, MessageSubscriber, PortLimits, RunId, ServiceNames, WakeListener,
    WakeNotifier,
};
use flock_proto::codec::WireMessage;
use flock_proto::{AgentId, Beacon, Body, Control, Destination, Envelope, Observation, TargetId, TrafficTally};
use flock_testkit::RunGuard;
use std::sync::OnceLock;

/// The run of every benchmark.
static RUN: OnceLock<RunId> = OnceLock::new();

fn main() {
    // The guard removes the run's files when the benchmarks are done.
    let guard = RunGuard::new("bench");
    RUN.get_or_init(|| guard.id.clone());
    divan::main();
    drop(guard);
}

fn run() -> &'static RunId {
    RUN.get().expect("set in main")
}

fn names() -> ServiceNames {
    ServiceNames::new(run().clone())
}

/// `message` sent on `service` and received, as one benchmark.
fn send_and_receive<T: WireMessage>(
    bencher: divan::Bencher,
    node: &str,
    service: &str,
    limits: &PortLimits,
    message: &T,
) {
    let node = run_node(node, run()).expect("node");
    let mut subscriber = MessageSubscriber::<T>::create(&node, service, limits).expect("subscriber");
    let mut publisher = MessagePublisher::<T>::create(&node, service, limits).expect("publisher");
    bencher.bench_local(|| {
        publisher.send(message).expect("send");
        divan::black_box(subscriber.receive().expect("receive").is_some())
    });
}

/// A beacon sent and received.
#[divan::bench]
fn beacon(bencher: divan::Bencher) {
    let envelope =
        Envelope { from: AgentId(1), to: Destination::Broadcast, body: Body::Beacon(Beacon::resting(AgentId(1), 7)) };
    send_and_receive(bencher, "bench-beacon", &names().beacon(AgentId(1)), &beacon_limits(32, 120), &envelope);
}

/// An observation with 8 sensors in radio range and one target, sent and received.
#[divan::bench]
fn observation(bencher: divan::Bencher) {
    let obs = Observation {
        id: AgentId(2),
        tick: 7,
        q: Vec2::new(1.0, 2.0),
        targets: vec![flock_proto::SensedTarget { id: TargetId(0), q: Vec2::new(9.0, 9.0), p: Vec2::zeros() }],
        radio: (3..11).map(AgentId).collect(),
        ..Observation::default()
    };
    let limits = observation_limits(120, 2, 0, flock_proto::Sensing::Beacon);
    send_and_receive(bencher, "bench-observation", &names().observation(AgentId(2)), &limits, &obs);
}

/// A control sample (fixed size, zero-copy) sent and received.
#[divan::bench]
fn control(bencher: divan::Bencher) {
    let node = run_node("bench-control", run()).expect("node");
    let name = names().control(AgentId(3));
    let mut subscriber = ControlSubscriber::create(&node, &name, control_block(AgentId(3))).expect("subscriber");
    let publisher = ControlPublisher::create(&node, &name).expect("publisher");
    let sample = ControlSample::new(
        7,
        AgentId(3),
        &Control::default(),
        &TrafficTally::default(),
        InboxFaultSample::default(),
        false,
    );
    bencher.bench_local(|| {
        publisher.send(sample).expect("send");
        divan::black_box(subscriber.receive().expect("receive").is_some())
    });
}

/// A wake-up notified and received on an event service (what `--wait event` adds per
/// message).
#[divan::bench]
fn wake_up(bencher: divan::Bencher) {
    let node = run_node("bench-wake", run()).expect("node");
    let name = names().done_event();
    let listener = WakeListener::create(&node, &name, &EventLimits::done(8)).expect("listener");
    let notifier = WakeNotifier::create(&node, &name, &EventLimits::done(8)).expect("notifier");
    bencher.bench_local(|| {
        notifier.notify(5).expect("notify");
        let mut woken = 0;
        listener.wait(std::time::Duration::from_millis(10), |_| woken += 1).expect("wait");
        divan::black_box(woken)
    });
}
