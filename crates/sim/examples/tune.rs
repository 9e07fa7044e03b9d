//! Scratch tuning tool (not committed).
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = std::path::Path::new(&args[0]);
    let overrides = &args[1..];
    let s = flock_world::scenario::load(path, overrides).unwrap_or_else(|e| panic!("{e}"));
    struct Obs(Vec<f64>, f64);
    impl flock_sim::RunObserver for Obs {
        fn on_tick(&mut self, v: &flock_sim::TickView<'_>) -> std::io::Result<()> {
            self.0 = v.world.positions().iter().map(|q| q.x).collect();
            if v.tick.is_multiple_of(250) {
                self.1 = v.metrics.connectivity;
            }
            Ok(())
        }
    }
    let mut o = Obs(Vec::new(), 0.0);
    let sum = flock_sim::run(&s, &mut o, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let xmax = s
        .obstacles()
        .iter()
        .map(|ob| match ob {
            flock_core::obstacle::Obstacle::Circle(c) => c.centre.x + c.radius,
            _ => 0.0,
        })
        .fold(0.0, f64::max);
    let past = o.0.iter().filter(|&&x| x > xmax).count();
    println!("{:8} seed={:2} formed={:?} minC={:.3?} finC={:.3} comps={} err={:.1?} maxerr={:.1?} mnd={:.2?} clr={:.2?} pair={:.2?} past={}",
        sum.controller, sum.seed, sum.formation_time, sum.min_connectivity_after_formation, sum.final_connectivity, sum.final_components,
        sum.final_tracking_error, sum.max_tracking_error_after_formation, sum.final_mean_neighbour_distance, sum.min_obstacle_clearance, sum.min_pair_distance, past);
}
