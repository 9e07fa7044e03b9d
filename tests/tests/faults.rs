//! The fault layer of the in-process runtime: a schedule replays exactly from its seed, another
//! seed gives other faults, crashes, restarts and partitions appear in the events, and certain
//! loss silences every link.

use flock_model::scenario::{from_toml_str, Scenario};
use flock_proto::AgentId;
use flock_sim::{Event, EventKind, InProcessRuntime, RunObserver, TickView};
use flock_testkit::workspace;

const FAULTS: &str = r#"
[faults]
loss = 0.2
duplicate = 0.1
max_delay_rounds = 2
reorder = true

[[faults.partitions]]
start_round = 40
end_round = 80
side = [0, 2, 4, 6, 8, 10, 12, 14, 16, 18]

[[faults.crashes]]
sensor = 7
round = 30
restart_round = 90
"#;

fn scenario(extra: &str, overrides: &[&str]) -> Scenario {
    let path = workspace().join("scenarios/free-space.toml");
    let text = std::fs::read_to_string(&path).expect("scenario") + extra;
    let mut all: Vec<String> = vec!["sensors.count=20".into(), "duration=0.3".into()];
    all.extend(overrides.iter().map(|s| s.to_string()));
    from_toml_str(&text, &path, &all).expect("valid scenario")
}

/// Every position of every tick and every event.
#[derive(Default)]
struct Trace {
    positions: Vec<(f64, f64)>,
    events: Vec<Event>,
}

impl RunObserver for Trace {
    fn on_tick(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        self.positions.extend(view.world.positions().iter().map(|q| (q.x, q.y)));
        self.events.extend(view.events.iter().cloned());
        Ok(())
    }
}

fn trace(s: &Scenario) -> (Trace, flock_sim::RunSummary) {
    let mut t = Trace::default();
    let summary = flock_sim::run(s, &mut t, &mut |_| {}).expect("run");
    (t, summary)
}

#[test]
fn a_fault_schedule_replays_exactly_from_its_seed() {
    let s = scenario(FAULTS, &[]);
    let (a, sa) = trace(&s);
    let (b, sb) = trace(&s);
    assert!(a
        .positions
        .iter()
        .zip(&b.positions)
        .all(|(x, y)| x.0.to_bits() == y.0.to_bits() && x.1.to_bits() == y.1.to_bits()));
    assert_eq!(a.events, b.events);
    assert_eq!(sa.faults, sb.faults);
    let (c, _) = trace(&scenario(FAULTS, &["faults.seed=99"]));
    assert_ne!(a.positions, c.positions, "another fault seed draws other faults");
    let (clean, _) = trace(&scenario("", &[]));
    assert_ne!(a.positions, clean.positions, "the faults change the run");
}

#[test]
fn crashes_restarts_and_partitions_are_events_and_counted() {
    let (t, summary) = trace(&scenario(FAULTS, &[]));
    let at = |want: &dyn Fn(&EventKind) -> bool| t.events.iter().find(|e| want(&e.kind)).map(|e| e.tick);
    assert_eq!(at(&|k| matches!(k, EventKind::SensorDied { sensor: AgentId(7), .. })), Some(30));
    assert_eq!(at(&|k| matches!(k, EventKind::SensorRestarted { sensor: AgentId(7) })), Some(90));
    assert_eq!(at(&|k| matches!(k, EventKind::PartitionStarted { partition: 0, .. })), Some(40));
    assert_eq!(at(&|k| matches!(k, EventKind::PartitionEnded { partition: 0 })), Some(80));
    let f = summary.faults.expect("fault counts");
    assert_eq!((f.crashes, f.restarts), (1, 1));
    assert!(f.lost > 0 && f.duplicated > 0 && f.delayed > 0 && f.partitioned > 0, "{f:?}");
    assert_eq!(summary.deaths.len(), 1);
    // Sensor 7 took no step while crashed: its body coasts under the brake only.
    let n = 20;
    let speed = |tick: usize| {
        let (a, b) = (t.positions[tick * n + 7], t.positions[(tick + 1) * n + 7]);
        (b.0 - a.0).hypot(b.1 - a.1)
    };
    assert!(speed(85) < speed(31), "the crashed sensor's body slows down");
}

#[test]
fn certain_loss_silences_every_link() {
    let s = scenario("\n[faults]\nloss = 1.0\n", &[]);
    let initial = flock_model::initial::initial_states(&s).expect("states");
    let mut runtime = InProcessRuntime::new(s.world_config(), s.sensor_config(), &initial)
        .with_faults(flock_sim::FaultLayer::new(&s.faults, s.seed));
    for _ in 0..10 {
        runtime.sense_and_decide();
        runtime.integrate();
    }
    assert!(runtime.agents().iter().all(|a| a.active_neighbours() == 0), "nobody heard anybody");
}
