//! Golden byte vectors of every wire message: the exact bytes `codec::encode` writes for one
//! fixed value of each (a beacon with and without an SGGP digest, a lingering one with a
//! pocket and the groups' progress, `Count`, `Grow`, `Grown`, an observation with and without the neighbours' motion), as written by the wire format version these vectors were taken with. A change
//! of any message's shape or meaning changes them: bump `WIRE_VERSION` and take them again.
//! Each vector also decodes back to its value.

use flock_core::Vec2;
use flock_proto::sggp::pocket::Pocket;
use flock_proto::sggp::progress::Progress;
use flock_proto::sggp::tally::{Key, Member, Side, Tally};
use flock_proto::sggp::{Candidate, Count, Digest, Grow, Grown, Phase, ProtocolMessage, SessionId};
use flock_proto::{
    codec, AgentId, Beacon, Body, Destination, Envelope, Observation, SensedNeighbour, SensedTarget, TargetId,
};

mod golden;
use golden::*;

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `envelope` encodes to `golden` and decodes back to itself.
fn check(name: &str, envelope: &Envelope, golden: &str) {
    let mut bytes = Vec::new();
    codec::encode(envelope, &mut bytes);
    assert_eq!(hex(&bytes), golden, "{name}: the bytes on the wire changed");
    assert_eq!(codec::encoded_len(envelope), bytes.len(), "{name}: encoded_len");
    assert_eq!(codec::decode::<Envelope>(&bytes).as_ref(), Ok(envelope), "{name}: round trip");
}

const SESSION: SessionId = SessionId {
    epoch: 630,
    step: 0,
    part: 0,
    donor: TargetId(1),
    receiver: TargetId(2),
    before: flock_proto::sggp::TargetSet(1 << 1),
};

fn beacon() -> Beacon {
    Beacon {
        id: AgentId(7),
        round: 631,
        t: 1.262,
        q: [50.5, -3.25],
        p: [35.0, 0.125],
        d_alpha: 6.5,
        r_alpha: 7.75,
        r: 9.0,
        group: TargetId(1),
        sggp: None,
        progress: None,
    }
}

#[test]
fn beacons_with_and_without_a_digest() {
    let plain = Envelope { from: AgentId(7), to: Destination::Broadcast, body: Body::Beacon(beacon()) };
    check("beacon", &plain, BEACON);
    let digest = Digest {
        session: SESSION,
        attempt: 1,
        phase: Phase::Growing,
        ran_out: false,
        best: Some(Candidate { distance: 12.5, id: AgentId(7) }),
        generation: 4,
        father: Some(AgentId(9)),
        seq: 3,
        anchor: Some(Candidate { distance: 90.25, id: AgentId(104) }),
        anchor_hops: 11,
        heard: 1 << 9,
        pocket: None,
        owed: 7,
    };
    let with = Envelope { body: Body::Beacon(Beacon { sggp: Some(digest), ..beacon() }), ..plain.clone() };
    check("beacon with digest", &with, BEACON_WITH_DIGEST);
    let near = [Pocket::around(AgentId(9), true, false, [])];
    let pocket = Pocket::around(AgentId(7), false, false, near);
    let lingering = Digest::done(SESSION, 1, Some(pocket));
    let mut progress = Progress::default();
    progress.record(TargetId(1), (630, 0, 0));
    progress.record(TargetId(4), (612, 1, 2));
    let beacon = Beacon { sggp: Some(lingering), progress: Some(progress), ..beacon() };
    let with = Envelope { body: Body::Beacon(beacon), ..plain };
    check("lingering beacon with a pocket and progress", &with, BEACON_WITH_POCKET);
}

#[test]
fn the_protocol_messages() {
    let tally = Tally {
        members: vec![
            Member { id: AgentId(7), key: Key::new(-3, Side::Lower, 4), seq: 2, father: None },
            Member { id: AgentId(9), key: Key::new(-2, Side::Both, 5), seq: 1, father: Some(AgentId(7)) },
        ],
        relays: vec![AgentId(12)],
        passers: vec![AgentId(15)],
        held: vec![AgentId(9)],
        earlier_win: true,
        came_by: vec![((630, 1), TargetId(4))],
    };
    let count =
        Count { session: SESSION, attempt: 1, round: 640, seed: AgentId(7), anchor: AgentId(104), seq: 2, tally };
    let body = Body::Protocol(ProtocolMessage::Count(count));
    check("count", &Envelope { from: AgentId(7), to: Destination::To(AgentId(9)), body }, COUNT);
    let ids = |v: &[u32]| v.iter().copied().map(AgentId).collect::<Vec<_>>();
    let grow = Grow {
        session: SESSION,
        attempt: 1,
        round: 650,
        seed: AgentId(7),
        admitted: ids(&[3, 7, 9]),
        sons: ids(&[3, 9]),
    };
    let body = Body::Protocol(ProtocolMessage::Grow(grow));
    check("grow", &Envelope { from: AgentId(9), to: Destination::Broadcast, body }, GROW);
    let body = Body::Protocol(ProtocolMessage::Grown(Grown { session: SESSION, attempt: 1, round: 655 }));
    check("grown", &Envelope { from: AgentId(3), to: Destination::To(AgentId(9)), body }, GROWN);
}

#[test]
fn an_observation() {
    let obs = Observation {
        id: AgentId(7),
        tick: 631,
        t: 1.262,
        q: Vec2::new(50.5, -3.25),
        p: Vec2::new(35.0, 0.125),
        targets: vec![SensedTarget { id: TargetId(2), q: Vec2::new(85.0, 55.0), p: Vec2::new(35.0, -35.0) }],
        obstacles: vec![],
        radio: vec![AgentId(3), AgentId(9), AgentId(12)],
        sensed: vec![],
        assignment: None,
    };
    let sensed = |x: f64| SensedNeighbour { q: Vec2::new(x, 1.5), p: Vec2::new(-0.5, 2.0) };
    let ideal = Observation { sensed: vec![sensed(44.0), sensed(52.25), sensed(57.0)], ..obs.clone() };
    for (name, obs, golden) in [("observation", obs, OBSERVATION), ("ideal observation", ideal, OBSERVATION_IDEAL)] {
        let mut bytes = Vec::new();
        codec::encode(&obs, &mut bytes);
        assert_eq!(hex(&bytes), golden, "{name}: the bytes on the wire changed");
        assert_eq!(codec::decode::<Observation>(&bytes), Ok(obs));
    }
}
