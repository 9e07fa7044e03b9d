//! The world: scripted targets appear in observations only while present, with the chosen
//! velocity; controls move bodies by the chosen integrator; a missing control means u = 0.

use flock_core::Vec2;
use flock_model::initial::InitialState;
use flock_model::target::TargetVelocity;
use flock_model::{Integrator, World};
use flock_proto::Control;
use flock_proto::{AgentId, TargetId};
use flock_testkit::shipped;

fn two_targets() -> flock_model::scenario::Scenario {
    shipped(
        "narrow-gap.toml",
        &[
            r#"targets=[{ id = 0, disappear = 0.01, path = { kind = "line", start = [0.0, 0.0], velocity = [10.0, 0.0] } }, { id = 3, appear = 0.004, path = { kind = "sine", start = [0.0, 0.0], velocity = [0.0, 0.0], amplitude = [1.0, 0.0], frequency = 100.0 } }]"#,
        ],
    )
}

#[test]
fn targets_are_sensed_only_while_present() {
    let scenario = two_targets();
    let initial = [InitialState { q: Vec2::zeros(), p: Vec2::zeros() }];
    let mut world = World::new(scenario.world_config(), &initial);
    let mut seen = Vec::new();
    for _ in 0..8 {
        seen.push(world.observations()[0].targets.iter().map(|t| t.id.0).collect::<Vec<_>>());
        world.step(&[]);
    }
    // dt = 0.002: target 3 appears at tick 2, target 0 is gone from tick 5 (t = 0.01).
    assert_eq!(seen[0], vec![0]);
    assert_eq!(seen[2], vec![0, 3]);
    assert_eq!(seen[4], vec![0, 3]);
    assert_eq!(seen[5], vec![3]);
    assert_eq!(seen[7], vec![3]);
}

#[test]
fn target_velocity_is_analytic_or_a_finite_difference() {
    let mut config = two_targets().world_config();
    let initial = [InitialState { q: Vec2::zeros(), p: Vec2::zeros() }];
    let velocity_of_3 = |config: &flock_model::WorldConfig| {
        let mut world = World::new(config.clone(), &initial);
        for _ in 0..3 {
            world.step(&[]);
        }
        world.observations()[0].targets.iter().find(|t| t.id == TargetId(3)).map(|t| t.p).expect("target 3 present")
    };
    let t = 0.006;
    let analytic = velocity_of_3(&config);
    assert!((analytic.x - 100.0 * (100.0f64 * t).cos()).abs() < 1e-9);
    config.target_velocity = TargetVelocity::FiniteDifference;
    let fd = velocity_of_3(&config);
    let expect = ((100.0f64 * t).sin() - (100.0f64 * (t - 0.002)).sin()) / 0.002;
    assert!((fd.x - expect).abs() < 1e-9);
    assert!((fd.x - analytic.x).abs() > 1e-3, "the two choices must differ on a curved path");
}

#[test]
fn controls_move_bodies_and_a_missing_control_means_no_acceleration() {
    let mut config = shipped("narrow-gap.toml", &[]).world_config();
    let initial = [
        InitialState { q: Vec2::zeros(), p: Vec2::new(1.0, 0.0) },
        InitialState { q: Vec2::new(50.0, 0.0), p: Vec2::zeros() },
    ];
    for (integrator, expect_q) in
        [(Integrator::SemiImplicitEuler, 0.002 * (1.0 + 0.002 * 2.0)), (Integrator::ExplicitEuler, 0.002)]
    {
        config.integrator = integrator;
        let mut world = World::new(config.clone(), &initial);
        world.step(&[(AgentId(0), Control { u: Vec2::new(2.0, 0.0), ..Control::default() })]);
        assert!((world.positions()[0].x - expect_q).abs() < 1e-15, "{integrator:?}");
        assert!((world.velocities()[0].x - (1.0 + 0.002 * 2.0)).abs() < 1e-15);
        assert_eq!(world.positions()[1], Vec2::new(50.0, 0.0), "no control: the body keeps its (zero) velocity");
        assert_eq!(world.tick(), 1);
        assert!((world.time() - 0.002).abs() < 1e-15);
    }
}
