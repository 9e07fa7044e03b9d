//! Agent-steps per second of the in-process runtime with the full sensor logic, in free space,
//! from 120 to 100 000 sensors. Divan prints the throughput (items = sensor rounds).
//!
//! `cargo bench -p flock-sim --bench agent_steps`

use flock_sim::InProcessRuntime;
use flock_world::initial::initial_states;
use flock_world::scenario::from_toml_str;
use std::path::Path;

fn main() {
    divan::main();
}

/// Sensors at the density of an α-lattice with spacing d = 7 (about seven radio neighbours
/// each), following a slow target with the saturated navigation term (18), so that the density
/// stays the same at every n and the cost per agent-step is comparable across sizes.
fn free_space(n: usize) -> InProcessRuntime {
    let side = 7.0 * (n as f64).sqrt();
    let text = format!(
        r#"
name = "bench-free-space"
duration = 1.0
controller = "adaptive"
navigation = "sigma1"
[sensors]
count = {n}
random_box = {{ min = [0.0, 0.0], max = [{side}, {side}] }}
max_initial_speed = 1.0
[flocking]
d = 7.0
k = 1.2
r_prime = 5.0
[gains]
c1_alpha = 30.0
c1_beta = 1500.0
c1_mt = 3.0
[[targets]]
id = 0
path = {{ kind = "line", start = [0.0, 0.0], velocity = [10.0, 10.0] }}
"#
    );
    let scenario = from_toml_str(&text, Path::new("<bench>"), &[]).expect("valid bench scenario");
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
        let m = flock_sim::run::tick_metrics(runtime.world(), runtime.agents(), &mut engine, &mut ranges, &mut groups);
        runtime.integrate();
        m.connectivity
    });
}
