//! Properties of the sans-IO sensor: its output depends on what it received, not on the order
//! in which it arrived, and it hears nothing it could not receive.

use flock_core::control::Navigation;
use flock_core::obstacle::{Circle, Obstacle};
use flock_core::params::{FlockingParams, GainPair, Gains};
use flock_core::Vec2;
use flock_proto::{
    AdaptiveOptions, Beacon, Body, ControllerKind, Destination, Envelope, Observation, SensedTarget, SensorAgent,
    SensorConfig,
};
use flock_proto::{AgentId, TargetId};
use proptest::prelude::*;
use std::sync::Arc;

fn config(controller: ControllerKind) -> Arc<SensorConfig> {
    let params =
        FlockingParams { d: 7.0, k: 1.2, epsilon: 0.1, a: 5.0, b: 5.0, h_alpha: 0.2, h_beta: 0.9, r_prime: 5.0 };
    Arc::new(SensorConfig {
        params,
        gains: Gains {
            alpha: GainPair::critically_damped(60.0),
            beta: GainPair::critically_damped(1500.0),
            target: GainPair::critically_damped(4.0),
            alpha_weak: GainPair::critically_damped(30.0),
            target_weak: GainPair::critically_damped(8.0),
            weak_neighbours: 3,
        },
        controller,
        navigation: Navigation::Linear,
        adaptive: AdaptiveOptions::default(),
        beacon_timeout_rounds: 3,
        port_linger_rounds: 50,
        extrapolate_beacons: true,
        group: TargetId(0),
        partition: flock_proto::PartitionMethod::Sggp,
        across_groups: flock_proto::AcrossGroups::Full,
        sggp: flock_proto::SggpConfig::for_network(1),
    })
}

fn beacon_envelope(id: u32, q: Vec2, p: Vec2, d_alpha: f64) -> Envelope {
    let b = Beacon {
        id: AgentId(id),
        round: 1,
        t: 0.0,
        q: q.into(),
        p: p.into(),
        d_alpha,
        r_alpha: d_alpha * 1.3,
        r: 8.0,
        group: TargetId(0),
        sggp: None,
        progress: None,
    };
    Envelope { from: AgentId(id), to: Destination::Broadcast, body: Body::Beacon(b) }
}

fn observation(obstacle: bool) -> Observation {
    Observation {
        id: AgentId(0),
        tick: 1,
        t: 0.002,
        q: Vec2::new(0.0, 0.0),
        p: Vec2::new(1.0, 0.5),
        targets: vec![SensedTarget { id: TargetId(0), q: Vec2::new(30.0, 5.0), p: Vec2::new(10.0, 0.0) }],
        obstacles: if obstacle {
            vec![Obstacle::Circle(Circle { centre: Vec2::new(0.0, 10.0), radius: 7.0 })]
        } else {
            Vec::new()
        },
        radio: Vec::new(),
        sensed: Vec::new(),
        assignment: None,
    }
}

proptest! {
    #[test]
    fn output_does_not_depend_on_inbox_order(
        neighbours in proptest::collection::vec((-9.0f64..9.0, -9.0f64..9.0, -3.0f64..3.0, 5.0f64..14.0), 1..12),
        rotate in 0usize..12,
        adaptive in proptest::bool::ANY,
        obstacle in proptest::bool::ANY,
    ) {
        let controller = if adaptive { ControllerKind::Adaptive } else { ControllerKind::Regular };
        let inbox: Vec<Envelope> = neighbours
            .iter()
            .enumerate()
            .map(|(i, &(x, y, v, d))| beacon_envelope(i as u32 + 1, Vec2::new(x, y), Vec2::new(v, -v), d))
            .collect();
        let mut shuffled = inbox.clone();
        shuffled.reverse();
        let k = rotate % shuffled.len();
        shuffled.rotate_left(k);
        let obs = observation(obstacle);
        let (mut a, mut b) = (SensorAgent::new(AgentId(0), config(controller)), SensorAgent::new(AgentId(0), config(controller)));
        let (mut out_a, mut out_b) = (Vec::new(), Vec::new());
        let (ua, ub) = (a.step(&obs, &inbox, &mut out_a), b.step(&obs, &shuffled, &mut out_b));
        prop_assert_eq!(ua.u.x.to_bits(), ub.u.x.to_bits());
        prop_assert_eq!(ua.u.y.to_bits(), ub.u.y.to_bits());
        prop_assert_eq!(out_a, out_b);
    }
}

#[test]
fn addressed_mail_for_others_and_forged_beacons_are_ignored() {
    let obs = observation(false);
    let mut alone = SensorAgent::new(AgentId(0), config(ControllerKind::Regular));
    let mut out = Vec::new();
    let u_alone = alone.step(&obs, &[], &mut out);
    let mut other = SensorAgent::new(AgentId(0), config(ControllerKind::Regular));
    let for_someone_else =
        Envelope { to: Destination::To(AgentId(5)), ..beacon_envelope(3, Vec2::new(3.0, 0.0), Vec2::zeros(), 14.0) };
    let mut forged = beacon_envelope(4, Vec2::new(-3.0, 0.0), Vec2::zeros(), 14.0);
    forged.from = AgentId(9);
    let mut own_echo = beacon_envelope(0, Vec2::new(1.0, 1.0), Vec2::zeros(), 14.0);
    own_echo.from = AgentId(0);
    out.clear();
    let u = other.step(&obs, &[for_someone_else, forged, own_echo], &mut out);
    assert_eq!(u, u_alone);
    assert_eq!(other.active_neighbours(), 0);
}

#[test]
fn shrinks_near_an_obstacle_and_shares_it_in_its_beacon() {
    let mut agent = SensorAgent::new(AgentId(0), config(ControllerKind::Adaptive));
    let nominal = agent.spacing();
    let mut out = Vec::new();
    agent.step(&observation(true), &[], &mut out);
    let shrunk = agent.spacing();
    assert!(shrunk.d_alpha < nominal.d_alpha && shrunk.r < nominal.r);
    match out.as_slice() {
        [Envelope { body: Body::Beacon(b), to: Destination::Broadcast, .. }] => {
            assert_eq!((b.d_alpha, b.r), (shrunk.d_alpha, shrunk.r));
        }
        other => panic!("expected one broadcast beacon, got {other:?}"),
    }
    // The regular law never changes its spacing.
    let mut regular = SensorAgent::new(AgentId(0), config(ControllerKind::Regular));
    regular.step(&observation(true), &[], &mut out);
    assert_eq!(regular.spacing(), nominal);
}

#[test]
fn under_ideal_sensing_the_alpha_term_uses_the_observed_motion_before_any_beacon() {
    use flock_core::control::{alpha_term, navigation_term, AlphaShape};
    use flock_proto::SensedNeighbour;
    let cfg = config(ControllerKind::Regular);
    let mut obs = observation(false);
    let neighbours = [(Vec2::new(5.0, 0.0), Vec2::new(1.0, 0.0)), (Vec2::new(0.0, 6.5), Vec2::new(-2.0, 0.0))];
    let beyond_range = (Vec2::new(9.0, 0.0), Vec2::zeros());
    obs.radio = vec![AgentId(1), AgentId(2), AgentId(3)];
    obs.sensed = [neighbours[0], neighbours[1], beyond_range].map(|(q, p)| SensedNeighbour { q, p }).to_vec();
    let u = SensorAgent::new(AgentId(0), cfg.clone()).step(&obs, &[], &mut Vec::new()).u;

    let shape = AlphaShape::nominal(&cfg.params);
    let alpha = alpha_term(&obs.q, &obs.p, neighbours.into_iter(), &shape, cfg.gains.alpha);
    let target = &obs.targets[0];
    let navigation = navigation_term(&obs.q, &obs.p, &target.q, &target.p, cfg.gains.target, Navigation::Linear);
    assert_eq!(u, alpha + navigation, "(20) over the sensed neighbours within r = 8.4, before any beacon");

    obs.sensed.clear();
    let blind = SensorAgent::new(AgentId(0), cfg).step(&obs, &[], &mut Vec::new()).u;
    assert_eq!(blind, navigation, "under beacon sensing nothing is known of the neighbours yet");
}
