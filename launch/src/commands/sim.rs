//! `flock sim SCENARIO`: one run in process, written to a run directory.

use crate::cli::SimArgs;
use anyhow::Context;
use flock_model::scenario::load;
use flock_report::{create_run_directory, RunRecorder};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// Runs the scenario and prints where its outputs are.
pub fn run(args: SimArgs) -> anyhow::Result<()> {
    let mut overrides = args.scenario.all_overrides();
    if let Some(k) = args.record_every {
        overrides.push(format!("output.record_every={k}"));
    }
    let scenario = load(&args.scenario.scenario, &overrides)?;
    flock_model::initial::initial_states(&scenario)?;
    let dir = create_run_directory(args.out.as_deref(), &scenario).context("creating the run directory")?;
    tracing::info!(dir = %dir.display(), sensors = scenario.sensors.count, steps = scenario.steps(), "run starts");
    let mut recorder =
        RunRecorder::create(&dir, &scenario).with_context(|| format!("opening outputs in {}", dir.display()))?;
    let bar = progress_bar(scenario.steps() + 1, args.quiet);
    let summary = flock_sim::run(&scenario, &mut recorder, &mut |tick| {
        if tick.is_multiple_of(64) {
            bar.set_position(tick + 1);
        }
    })
    .with_context(|| format!("run {}", dir.display()))?;
    bar.finish_and_clear();
    recorder.finish(&summary).with_context(|| format!("writing outputs in {}", dir.display()))?;
    if !args.quiet {
        println!("run directory: {}", dir.display());
        println!("{}", serde_json::to_string_pretty(&summary)?);
    }
    Ok(())
}

/// A progress bar on a terminal, nothing elsewhere or with `--quiet`.
pub fn progress_bar(len: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} ticks ({per_sec}, eta {eta})") {
        bar.set_style(style);
    }
    bar
}
