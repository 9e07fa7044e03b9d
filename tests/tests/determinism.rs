//! The same scenario and seed give byte-identical outputs, and the trajectory file holds the
//! exact doubles of the run.

use flock_report::{create_run_directory, RunRecorder};
use flock_sim::{RunObserver, TickView};
use flock_testkit::{shipped, TempDir};
use std::path::Path;

fn record(scenario: &flock_model::scenario::Scenario, dir: &Path) -> flock_sim::RunSummary {
    let dir = create_run_directory(Some(dir), scenario, &[], false).expect("run dir");
    let mut recorder = RunRecorder::create(&dir, scenario, &[]).expect("recorder");
    let summary = flock_sim::run(scenario, &mut recorder, &mut |_| {}).expect("run");
    recorder.finish(&summary).expect("outputs");
    summary
}

#[test]
fn same_seed_gives_byte_identical_files() {
    let scenario = shipped("narrow-gap.toml", &["duration=2.0", "seed=7"]);
    let (a, b) = (TempDir::new("det-a"), TempDir::new("det-b"));
    record(&scenario, &a.0);
    record(&scenario, &b.0);
    for file in ["trajectory.csv", "metrics.csv", "events.jsonl", "scenario.toml"] {
        let (x, y) = (std::fs::read(a.0.join(file)).expect(file), std::fs::read(b.0.join(file)).expect(file));
        assert!(!x.is_empty(), "{file} is empty");
        assert!(x == y, "{file} differs between two runs of the same seed");
    }
}

#[test]
fn another_seed_gives_another_trajectory() {
    let (a, b) = (TempDir::new("seed-a"), TempDir::new("seed-b"));
    record(&shipped("narrow-gap.toml", &["duration=0.1", "seed=1"]), &a.0);
    record(&shipped("narrow-gap.toml", &["duration=0.1", "seed=2"]), &b.0);
    let read = |d: &TempDir| std::fs::read(d.0.join("trajectory.csv")).expect("trajectory");
    assert_ne!(read(&a), read(&b));
}

/// Keeps the exact final positions of a run.
struct Final(Vec<flock_core::Vec2>, u64);

impl RunObserver for Final {
    fn on_tick(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        self.0 = view.world.positions().to_vec();
        self.1 = view.tick;
        Ok(())
    }
}

#[test]
fn trajectory_floats_read_back_as_the_same_doubles() {
    let scenario = shipped("narrow-gap.toml", &["duration=0.3"]);
    let dir = TempDir::new("floats");
    record(&scenario, &dir.0);
    let mut last = Final(Vec::new(), 0);
    flock_sim::run(&scenario, &mut last, &mut |_| {}).expect("run");
    let text = std::fs::read_to_string(dir.0.join("trajectory.csv")).expect("trajectory");
    let mut seen = 0;
    for line in text.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        if cells[0].parse::<u64>().expect("tick") != last.1 {
            continue;
        }
        let id: usize = cells[2].parse().expect("id");
        let (qx, qy): (f64, f64) = (cells[3].parse().expect("qx"), cells[4].parse().expect("qy"));
        assert_eq!(qx.to_bits(), last.0[id].x.to_bits());
        assert_eq!(qy.to_bits(), last.0[id].y.to_bits());
        seen += 1;
    }
    assert_eq!(seen, scenario.sensors.count);
}

/// The protocol does not depend on the order in which a round's envelopes arrive: over shared
/// memory a neighbour already a round ahead is read first, so the two runtimes hand a sensor
/// the same envelopes in different orders. Shuffling every inbox (the fault layer's `reorder`,
/// nothing else) leaves the paper's cases and three targets byte-identical. It found a
/// sensor that, told of a win by a digest and then named by two fathers in one round, took
/// the first heard.
#[test]
fn the_order_of_an_inbox_changes_nothing() {
    let cases = [
        ("case1-split.toml", "duration=1.45"),
        ("case2-merge.toml", "duration=8.9"),
        ("three-targets.toml", "duration=7.6"),
    ];
    for (name, duration) in cases {
        let plain = TempDir::new("order-plain");
        record(&shipped(name, &[duration]), &plain.0);
        for seed in ["faults.seed=1", "faults.seed=2", "faults.seed=3"] {
            let shuffled = TempDir::new("order-shuffled");
            record(&shipped(name, &[duration, "faults.reorder=true", seed]), &shuffled.0);
            for file in ["trajectory.csv", "events.jsonl", "traffic.csv"] {
                let read = |d: &TempDir| std::fs::read(d.0.join(file)).expect(file);
                assert!(read(&plain) == read(&shuffled), "{name} with {seed}: {file} differs from the unshuffled run");
            }
        }
    }
}

/// Keeps a digest of everything a run produced, tick by tick: positions, velocities,
/// controls and traffic of every sensor.
#[derive(Default)]
struct Digest(Vec<u64>);

impl RunObserver for Digest {
    fn on_tick(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        for (q, p) in view.world.positions().iter().zip(view.world.velocities()) {
            [q.x, q.y, p.x, p.y].map(f64::to_bits).hash(&mut h);
        }
        for c in view.controls {
            [c.u.x, c.u.y, c.desired_distance, c.active_range].map(f64::to_bits).hash(&mut h);
            c.group.hash(&mut h);
        }
        for t in view.traffic {
            for kind in flock_proto::MessageKind::ALL {
                (t.messages(kind), t.bytes(kind)).hash(&mut h);
            }
        }
        self.0.push(h.finish());
        Ok(())
    }
}

#[test]
fn the_number_of_threads_does_not_change_a_run() {
    // Case 1 past its split: beacons, SGGP counts and growth between the threads' shares.
    let scenario = shipped("case1-split.toml", &["duration=1.5"]);
    let run = |threads: usize| {
        let mut digest = Digest::default();
        let mut snapshot = flock_sim::Snapshot::start(&scenario).expect("starts").with_threads(threads);
        snapshot.run_until(scenario.steps() + 1, &mut digest, &mut |_| {}).expect("runs");
        let summary = snapshot.finish(&scenario);
        (digest.0, summary.messages_by_kind, summary.splits)
    };
    let one = run(1);
    assert!(one.2.first().is_some_and(|s| s.protocol_messages > 0), "the split ran: {:?}", one.2);
    for threads in [2, 3, 7] {
        let other = run(threads);
        assert_eq!(other.0.len(), one.0.len());
        let first_difference = one.0.iter().zip(&other.0).position(|(a, b)| a != b);
        assert_eq!(first_difference, None, "{threads} threads: the first tick that differs");
        assert_eq!(
            (other.1, other.2),
            (one.1.clone(), one.2.clone()),
            "{threads} threads: the summary's traffic and split"
        );
    }
}
