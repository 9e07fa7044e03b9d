//! Obstacles hold sensors off in whole runs: a wall between the network and its target (the
//! narrow gap with both laws is checked by the study's end-to-end test).

use flock_sim::{RunObserver, TickView};
use flock_testkit::shipped;

struct Nothing;

impl RunObserver for Nothing {
    fn on_tick(&mut self, _: &TickView<'_>) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_wall_between_network_and_target_is_never_crossed() {
    for controller in ["regular", "adaptive"] {
        let scenario = shipped(
            "narrow-gap.toml",
            &[
                &format!("controller={controller}"),
                "duration=2.0",
                r#"targets=[{ id = 0, path = { kind = "line", start = [160.0, 50.0], velocity = [0.0, 0.0] } }]"#,
                r#"obstacles=[{ kind = "wall", point = [130.0, 0.0], normal = [-1.0, 0.0] }]"#,
            ],
        );
        let summary = flock_sim::run(&scenario, &mut Nothing, &mut |_| {}).expect("run");
        let clearance = summary.min_obstacle_clearance.expect("there is an obstacle");
        assert!(clearance > 0.0, "{controller}: a sensor crossed the wall (clearance {clearance})");
        // The target pulls them to the wall: they end close to it, not far away.
        assert!(clearance < 5.0, "{controller}: the network never approached the wall ({clearance})");
        assert!(summary.final_tracking_error.expect("target present") < 60.0, "{controller}: {summary:?}");
    }
}
