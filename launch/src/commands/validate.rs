//! `flock validate SCENARIO`.

use crate::cli::ValidateArgs;
use flock_model::scenario::load;

/// Loads and validates; prints a one-line description of a valid scenario.
pub fn run(args: ValidateArgs) -> anyhow::Result<()> {
    let path = &args.scenario.scenario;
    let scenario = load(path, &args.scenario.all_overrides())?;
    flock_model::initial::initial_states(&scenario)?;
    println!(
        "{}: valid: {} sensors, {} ticks of {} s, {} target(s), {} obstacle(s), controller {}",
        path.display(),
        scenario.sensors.count,
        scenario.steps(),
        scenario.dt,
        scenario.targets.len(),
        scenario.obstacles.len(),
        flock_model::scenario::spelled(&scenario.controller)
    );
    Ok(())
}
