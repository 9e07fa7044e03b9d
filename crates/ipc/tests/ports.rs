//! Envelope ports over real iceoryx2 shared memory (inter-process services, used from one
//! process): round trip, isolation between runs, malformed samples, mismatched limits.

use flock_ipc::{
    remove_run_files, run_config, EnvelopePublisher, EnvelopeSubscriber, PortError, PortLimits, RunId, ServiceNames,
};
use flock_proto::{AgentId, TargetId};
use flock_proto::{Beacon, Body, Destination, Envelope};
use flock_testkit::RunGuard;
use iceoryx2::prelude::*;

const LIMITS: PortLimits =
    PortLimits { max_publishers: 2, max_subscribers: 4, max_nodes: 4, buffer: 8, max_message_bytes: 1024 };

/// A run no other test or test process uses; its files are removed when it is dropped, also
/// when the test fails. Declare it before the nodes so that they are dropped first.
fn unique_run(tag: &str) -> RunGuard {
    RunGuard::new(tag)
}

fn node(run: &RunGuard) -> Node<ipc::Service> {
    NodeBuilder::new().config(&run_config(&run.id)).create::<ipc::Service>().expect("node")
}

fn beacon(id: u32, x: f64) -> Envelope {
    let b = Beacon {
        id: AgentId(id),
        round: 5,
        t: 0.01,
        q: [x, -x],
        p: [1.5, 2.5],
        d_alpha: 14.0,
        r_alpha: 18.0,
        r: 8.4,
        group: TargetId(0),
        sggp: None,
        progress: None,
    };
    Envelope { from: AgentId(id), to: Destination::Broadcast, body: Body::Beacon(b) }
}

/// An SGGP count of a subtree of 30 sensors, addressed: the largest kind of protocol message.
fn count(id: u32) -> Envelope {
    use flock_proto::sggp::tally::{Key, Member, Side, Tally};
    use flock_proto::sggp::{Count, SessionId};
    let key = |id: u32| Key::new(id as i16 - 20, Side::Both, id as u16);
    let members = (0..30)
        .map(|id| Member { id: AgentId(id * 3), key: key(id), seq: id as u16, father: Some(AgentId(id * 3 + 1)) })
        .collect();
    let session = SessionId {
        epoch: 630,
        step: 0,
        part: 0,
        donor: TargetId(1),
        receiver: TargetId(2),
        before: flock_proto::sggp::TargetSet(1 << 1),
    };
    let tally = Tally {
        members,
        relays: vec![AgentId(7), AgentId(8)],
        passers: vec![AgentId(9)],
        held: vec![AgentId(6), AgentId(7)],
        earlier_win: true,
        came_by: Vec::new(),
    };
    let count = Count { session, attempt: 0, round: 700, seed: AgentId(17), anchor: AgentId(99), seq: 2, tally };
    Envelope {
        from: AgentId(id),
        to: Destination::To(AgentId(4)),
        body: Body::Protocol(flock_proto::ProtocolMessage::Count(count)),
    }
}

#[test]
fn envelopes_round_trip_exactly() {
    let run = unique_run("rt");
    let node = node(&run);
    let name = ServiceNames::new(run.id.clone()).beacon(AgentId(3));
    let mut subscriber = EnvelopeSubscriber::create(&node, &name, &LIMITS).expect("subscriber");
    let mut publisher = EnvelopePublisher::create(&node, &name, &LIMITS).expect("publisher");
    let sent = [beacon(3, 0.1 + 0.2), beacon(3, -1e-300), count(3)];
    for e in &sent {
        assert_eq!(publisher.send(e).expect("send"), flock_proto::codec::encoded_len(e));
    }
    let mut got = Vec::new();
    assert_eq!(subscriber.receive_all(&mut got).expect("receive"), 3);
    assert_eq!(got, sent);
    got.clear();
    assert_eq!(subscriber.receive_all(&mut got).expect("receive"), 0, "each sample is received once");
}

#[test]
fn two_runs_never_cross_talk() {
    let (run_a, run_b) = (unique_run("a"), unique_run("b"));
    let (node_a, node_b) = (node(&run_a), node(&run_b));
    // The same service name in both runs: only the per-run prefix separates them.
    let name = "flock/shared/beacon/1";
    let mut in_a = EnvelopeSubscriber::create(&node_a, name, &LIMITS).expect("subscriber a");
    let mut in_b = EnvelopeSubscriber::create(&node_b, name, &LIMITS).expect("subscriber b");
    let mut publisher = EnvelopePublisher::create(&node_a, name, &LIMITS).expect("publisher a");
    publisher.send(&beacon(1, 4.0)).expect("send");
    let (mut got_a, mut got_b) = (Vec::new(), Vec::new());
    in_a.receive_all(&mut got_a).expect("receive a");
    in_b.receive_all(&mut got_b).expect("receive b");
    assert_eq!(got_a.len(), 1);
    assert!(got_b.is_empty(), "run b received run a's message");
}

#[test]
fn malformed_samples_are_counted_and_dropped() {
    let run = unique_run("bad");
    let node = node(&run);
    let name = ServiceNames::new(run.id.clone()).beacon(AgentId(0));
    let mut subscriber = EnvelopeSubscriber::create(&node, &name, &LIMITS).expect("subscriber");
    let service = node
        .service_builder(&ServiceName::new(&name).expect("name"))
        .publish_subscribe::<[u8]>()
        .max_publishers(LIMITS.max_publishers)
        .max_subscribers(LIMITS.max_subscribers)
        .max_nodes(LIMITS.max_nodes)
        .subscriber_max_buffer_size(LIMITS.buffer)
        .history_size(0)
        .open_or_create()
        .expect("service");
    let raw = service.publisher_builder().initial_max_slice_len(16).create().expect("raw publisher");
    raw.loan_slice_uninit(3).expect("loan").write_from_slice(&[9, 9, 9]).send().expect("send");
    let mut good = EnvelopePublisher::create(&node, &name, &LIMITS).expect("publisher");
    good.send(&beacon(0, 1.0)).expect("send");
    let mut got = Vec::new();
    assert_eq!(subscriber.receive_all(&mut got).expect("receive"), 1);
    assert_eq!(subscriber.decode_errors(), 1);
}

#[test]
fn other_limits_than_the_creators_are_refused() {
    let run = unique_run("lim");
    let node = node(&run);
    let name = ServiceNames::new(run.id.clone()).control(AgentId(2));
    let _creator = EnvelopeSubscriber::create(&node, &name, &LIMITS).expect("creator");
    let other = PortLimits { max_subscribers: LIMITS.max_subscribers + 10, ..LIMITS };
    match EnvelopePublisher::create(&node, &name, &other) {
        Err(PortError::Service { name: failed, .. }) => assert_eq!(failed, name),
        other => panic!("expected a service error, got {other:?}"),
    }
}

#[test]
fn a_finished_run_leaves_no_files_after_clean_up() {
    let run = RunId::new(&format!("tclean-{}", std::process::id())).expect("valid");
    {
        let node = NodeBuilder::new().config(&run_config(&run)).create::<ipc::Service>().expect("node");
        let name = ServiceNames::new(run.clone()).beacon(AgentId(1));
        let mut publisher = EnvelopePublisher::create(&node, &name, &LIMITS).expect("publisher");
        publisher.send(&beacon(1, 0.0)).expect("send");
    }
    let prefix = format!("flock_{}_", run.as_str());
    let left = || {
        std::fs::read_dir("/dev/shm")
            .expect("shm")
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
            .count()
    };
    assert!(left() > 0, "iceoryx2 is expected to keep its management segment after a clean exit");
    assert!(remove_run_files(&run).expect("clean up") > 0);
    assert_eq!(left(), 0);
}

#[test]
fn the_files_of_a_node_that_never_cleaned_up_are_removed_with_its_folder() {
    let run = RunGuard::new("crash");
    let node = NodeBuilder::new().config(&run_config(&run.id)).create::<ipc::Service>().expect("node");
    let folder =
        std::path::PathBuf::from(flock_ipc::config::root_path()).join("nodes").join(node.id().value().to_string());
    let mut publisher =
        EnvelopePublisher::create(&node, &ServiceNames::new(run.id.clone()).beacon(AgentId(1)), &LIMITS)
            .expect("publisher");
    publisher.send(&beacon(1, 0.0)).expect("send");
    // As after SIGKILL: nothing of the node or its port is dropped, so nothing is cleaned up.
    std::mem::forget(publisher);
    std::mem::forget(node);
    assert!(folder.is_dir(), "iceoryx2 keeps a folder per node: {}", folder.display());
    assert!(remove_run_files(&run.id).expect("clean up") > 0);
    assert!(!folder.exists(), "the node's folder is removed with its files");
}

/// What a publisher sent and nobody read yet is lost when the publisher is dropped (iceoryx2
/// 0.10): which is why a sensor keeps its ports after its last control until the world has
/// ended the run. (A killed process drops nothing: its samples stay until its resources are
/// removed, which the world does only after reading.)
#[test]
fn samples_not_read_before_their_publisher_is_dropped_are_lost() {
    let run = unique_run("drop");
    let subscriber_node = node(&run);
    let name = ServiceNames::new(run.id.clone()).beacon(AgentId(4));
    let mut subscriber = EnvelopeSubscriber::create(&subscriber_node, &name, &LIMITS).expect("subscriber");
    {
        let publisher_node = node(&run);
        let mut publisher = EnvelopePublisher::create(&publisher_node, &name, &LIMITS).expect("publisher");
        publisher.send(&beacon(4, 2.0)).expect("send");
    }
    let mut got = Vec::new();
    assert_eq!(subscriber.receive_all(&mut got).expect("receive"), 0, "the sample went with its publisher");
}

/// A faulty process's raw bytes: any size up to the port's limit reaches the subscriber, which
/// counts and drops what does not decode; iceoryx2 refuses anything larger at the sender.
#[test]
fn raw_garbage_is_counted_and_oversized_samples_never_leave_their_sender() {
    let run = unique_run("raw");
    let node = node(&run);
    let name = ServiceNames::new(run.id.clone()).beacon(AgentId(5));
    let mut subscriber = EnvelopeSubscriber::create(&node, &name, &LIMITS).expect("subscriber");
    let mut publisher = EnvelopePublisher::create(&node, &name, &LIMITS).expect("publisher");
    let max = LIMITS.max_message_bytes;
    assert_eq!(publisher.send_bytes(&vec![0xEE; max]).expect("as large as the port takes"), max);
    publisher.send_bytes(&[1, 2, 3]).expect("a short sample");
    assert!(publisher.send_bytes(&vec![0; max + 1]).is_err(), "one byte too many is refused");
    assert!(publisher.send_bytes(&vec![0; 4 * max]).is_err());
    publisher.send(&beacon(5, 1.0)).expect("an honest message after them");
    let mut got = Vec::new();
    assert_eq!(subscriber.receive_all(&mut got).expect("receive"), 1);
    assert_eq!(subscriber.decode_errors(), 2);
    assert_eq!(subscriber.take_decode_errors(), 2);
    assert_eq!(subscriber.take_decode_errors(), 0, "each counted once");
}
