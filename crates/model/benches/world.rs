//! The world's hot paths: one integration step with its new observations (radio lists from the
//! spatial grid, targets, obstacles), and the radio grid alone (rebuilt, then every sensor's
//! neighbours within range), in free space at the density of an α-lattice with d = 7, from 120
//! to 100 000 sensors. Divan's throughput counts sensors.
//!
//! `cargo bench -p flock-model --bench world`

use flock_core::grid::SpatialGrid;
use flock_model::initial::initial_states;
use flock_model::scenario::load;
use flock_model::World;
use flock_proto::{AgentId, Control};
use std::path::Path;

fn main() {
    divan::main();
}

const SIZES: [usize; 4] = [120, 1_000, 10_000, 100_000];

/// `scenarios/free-space.toml` with `n` sensors about seven radio neighbours each.
fn free_space(n: usize) -> World {
    let side = 7.0 * (n as f64).sqrt();
    let overrides: Vec<String> = vec![
        format!("sensors.count={n}"),
        format!("sensors.random_box.max=[{side}, {side}]"),
        "flocking.d=7.0".to_string(),
    ];
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/free-space.toml");
    let scenario = load(&path, &overrides).expect("the shipped free-space scenario loads");
    let initial = initial_states(&scenario).expect("random states");
    World::new(scenario.world_config(), &initial)
}

/// One world step under small controls: integration, then every observation of the next tick.
#[divan::bench(args = SIZES, sample_count = 20, sample_size = 5)]
fn step(bencher: divan::Bencher, n: usize) {
    let mut world = free_space(n);
    let controls: Vec<(AgentId, Control)> =
        AgentId::all(n).map(|id| (id, Control { u: flock_core::Vec2::new(0.1, -0.1), ..Control::default() })).collect();
    bencher.counter(divan::counter::ItemsCount::new(n)).bench_local(|| world.step(&controls));
}

/// The radio grid: rebuilt over every position, then every sensor's neighbours within the
/// radio range, sorted by id.
#[divan::bench(args = SIZES, sample_count = 20, sample_size = 5)]
fn radio_grid(bencher: divan::Bencher, n: usize) {
    let world = free_space(n);
    let positions = world.positions().to_vec();
    let range = 1.25 * 1.2 * 7.0;
    let (mut grid, mut out) = (SpatialGrid::new(), Vec::new());
    bencher.counter(divan::counter::ItemsCount::new(n)).bench_local(|| {
        grid.rebuild(&positions, range);
        let mut heard = 0;
        for (i, p) in positions.iter().enumerate() {
            grid.neighbours_sorted(p, i, range, &mut out);
            heard += out.len();
        }
        divan::black_box(heard)
    });
}
