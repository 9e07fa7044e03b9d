//! Agent-steps per second of the in-process runtime with the full sensor logic, in free space,
//! from 120 to 100 000 sensors. Divan prints the throughput (items = sensor rounds).
//!
//! `cargo bench -p flock-sim --bench agent_steps`

use flock_model::initial::initial_states;
use flock_model::scenario::load;
use flock_sim::InProcessRuntime;
use std::path::Path;

fn main() {
    divan::main();
}

/// `scenarios/free-space.toml` with n sensors at the density of an α-lattice with d = 7 (about
/// seven radio neighbours each), following the target with the saturated navigation term (18)
/// so that the density stays the same during the measurement at every n.
fn free_space(n: usize) -> InProcessRuntime {
    let side = 7.0 * (n as f64).sqrt();
    let overrides: Vec<String> = [
        format!("sensors.count={n}"),
        format!("sensors.random_box.max=[{side}, {side}]"),
        "sensors.max_initial_speed=1.0".to_string(),
        "flocking.d=7.0".to_string(),
        "navigation=sigma1".to_string(),
    ]
    .into();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/free-space.toml");
    let scenario = load(&path, &overrides).expect("the shipped free-space scenario loads");
    let initial = initial_states(&scenario).expect("random states");
    InProcessRuntime::new(scenario.world_config(), scenario.sensor_config(), &initial)
}

/// One lock-step round: every sensor senses and decides, then the world integrates.
#[divan::bench(args = [120, 1_000, 10_000, 100_000], sample_count = 20, sample_size = 5)]
fn round(bencher: divan::Bencher, n: usize) {
    let mut runtime = free_space(n);
    for _ in 0..3 {
        runtime.sense_and_decide();
        runtime.integrate();
    }
    bencher.counter(divan::counter::ItemsCount::new(n)).bench_local(|| {
        runtime.sense_and_decide();
        runtime.integrate();
    });
    let heard: usize = runtime.world().observations().iter().map(|o| o.radio.len()).sum();
    eprintln!("n = {n}: {:.2} radio neighbours per sensor after the benchmark", heard as f64 / n as f64);
}

/// A round plus the per-tick metrics the run loop computes (connectivity, distances, groups).
#[divan::bench(args = [120, 1_000, 10_000, 100_000], sample_count = 20, sample_size = 5)]
fn round_with_metrics(bencher: divan::Bencher, n: usize) {
    let mut runtime = free_space(n);
    let mut engine = flock_core::metrics::MetricsEngine::new();
    let (mut ranges, mut groups) = (Vec::new(), Vec::new());
    bencher.counter(divan::counter::ItemsCount::new(n)).bench_local(|| {
        runtime.sense_and_decide();
        let controls = flock_sim::Rounds::controls(&runtime);
        let m = flock_sim::run::tick_metrics(runtime.world(), controls, &mut engine, &mut ranges, &mut groups);
        runtime.integrate();
        m.connectivity
    });
}
