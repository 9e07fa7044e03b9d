//! The world's radio lists against a brute-force O(n²) check, and what a sensor may sense.

use flock_core::Vec2;
use flock_model::initial::InitialState;
use flock_model::World;
use flock_proto::AgentId;
use flock_testkit::shipped;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn radio_lists_match_brute_force(
        coords in proptest::collection::vec((-150.0f64..150.0, -150.0f64..150.0), 1..200),
        range in 2.0f64..40.0,
    ) {
        let mut config = shipped("narrow-gap.toml", &[]).world_config();
        config.radio_range = range;
        let initial: Vec<InitialState> = coords.iter().map(|&(x, y)| InitialState { q: Vec2::new(x, y), p: Vec2::zeros() }).collect();
        let world = World::new(config, &initial);
        let mut seen = vec![false; initial.len()];
        for obs in world.observations() {
            let i = obs.id.index();
            prop_assert!(!seen[i], "sensor {} observed twice", i);
            seen[i] = true;
            let expect: Vec<AgentId> = (0..initial.len())
                .filter(|&j| j != i && (initial[j].q - initial[i].q).norm() <= range)
                .map(AgentId::of_index)
                .collect();
            prop_assert_eq!(&obs.radio, &expect);
            prop_assert_eq!(obs.q, initial[i].q);
        }
        prop_assert!(seen.iter().all(|&s| s));
    }
}

#[test]
fn sensors_sense_only_obstacles_within_detection_range() {
    let scenario = shipped("narrow-gap.toml", &[]);
    let obstacles = scenario.obstacles();
    let r_prime = scenario.flocking.r_prime;
    // Sensors on a line passing the top obstacle at several distances from its surface.
    let initial: Vec<InitialState> =
        (0..40).map(|k| InitialState { q: Vec2::new(340.0, 12.0 - 0.5 * k as f64 + 10.0), p: Vec2::zeros() }).collect();
    let world = World::new(scenario.world_config(), &initial);
    for obs in world.observations() {
        let expect = obstacles.iter().filter(|o| o.clearance(&obs.q) <= r_prime).count();
        assert_eq!(obs.obstacles.len(), expect, "sensor at {:?}", obs.q);
    }
    assert!(world.observations().iter().any(|o| !o.obstacles.is_empty()));
    assert!(world.observations().iter().any(|o| o.obstacles.is_empty()));
}
