//! `flock sim SCENARIO`: one run in process, written to a run directory.

use super::BadInput;
use crate::cli::SimArgs;
use anyhow::Context;
use flock_model::scenario::{load_in_process, Scenario};
use flock_report::{create_run_directory, scenario_text, RunRecorder, SavedRun};
use flock_sim::Snapshot;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;

/// Runs the scenario and prints where its outputs are.
pub fn run(args: SimArgs) -> anyhow::Result<()> {
    let mut overrides = args.scenario.all_overrides();
    if let Some(k) = args.record_every {
        overrides.push(format!("output.record_every={k}"));
    }
    let scenario = load_in_process(&args.scenario.scenario, &overrides)?;
    flock_model::initial::initial_states(&scenario)?;
    let save_at = args.save_at.map(|t| save_tick(&scenario, t)).transpose()?;
    let resumed = args.resume.as_deref().map(|path| resume(path, &scenario)).transpose()?;
    // A resumed run's directory names the overrides of the run it goes on with.
    let made_with = resumed.as_ref().map_or(&overrides, |saved| &saved.overrides);
    let dir = create_run_directory(args.out.as_deref(), &scenario, made_with, args.force)
        .context("creating the run directory")?;
    // Ctrl-C and SIGTERM end the run after its current tick, every file ending at that tick.
    flock_sim::interrupt::install().context("installing the handler of SIGINT and SIGTERM")?;
    tracing::info!(dir = %dir.display(), sensors = scenario.sensors.count, steps = scenario.steps(), "run starts");
    let opened = match &resumed {
        Some(saved) => RunRecorder::resume(&dir, &saved.recorder),
        None => RunRecorder::create(&dir, &scenario, &overrides),
    };
    let mut recorder = opened.with_context(|| format!("opening outputs in {}", dir.display()))?;
    let threads = args.threads.unwrap_or_else(|| flock_sim::threads_worth_it(scenario.sensors.count, super::cores()));
    let mut run = match resumed {
        Some(saved) => saved.run,
        None => Snapshot::start(&scenario)?,
    }
    .with_threads(threads);
    let report = super::finished::Report::of(args.quiet, args.json);
    let bar = progress_bar(scenario.steps() + 1, !report.shows_progress());
    bar.set_position(run.next_tick());
    let mut progress = |tick: u64| {
        if tick.is_multiple_of(64) {
            bar.set_position(tick + 1);
        }
    };
    let failed = || format!("run {}", dir.display());
    if let Some(tick) = save_at.filter(|&tick| tick >= run.next_tick()) {
        run.run_until(tick, &mut recorder, &mut progress).with_context(failed)?;
        let saved = SavedRun {
            scenario: scenario_text(&scenario)?,
            run: run.clone(),
            recorder: recorder.save()?,
            overrides: overrides.clone(),
        };
        let path = dir.join("snapshot.bin");
        saved.write(&path).with_context(|| format!("writing {}", path.display()))?;
        tracing::info!(tick, path = %path.display(), "run saved");
    }
    run.run_until(scenario.steps() + 1, &mut recorder, &mut progress).with_context(failed)?;
    let mut summary = run.finish(&scenario);
    summary.peak_rss_kb = Some(flock_ipc::peak_rss_kb());
    bar.finish_and_clear();
    recorder.finish(&summary).with_context(|| format!("writing outputs in {}", dir.display()))?;
    if !summary.completed {
        return Err(super::run::Interrupted(dir.display().to_string()).into());
    }
    report.print(&dir, &summary)
}

/// The tick `--save-at SECONDS` saves before: the first at or after that time.
fn save_tick(scenario: &Scenario, seconds: f64) -> Result<u64, BadInput> {
    let duration = scenario.steps() as f64 * scenario.dt;
    if !(0.0..=duration).contains(&seconds) {
        return Err(BadInput(format!("--save-at {seconds}: not a time of the run (0 to {duration} s)")));
    }
    Ok((seconds / scenario.dt - 1e-9).ceil().max(0.0) as u64)
}

/// The run saved in `path`, which must have been saved from `scenario` (as resolved here).
fn resume(path: &Path, scenario: &Scenario) -> anyhow::Result<SavedRun> {
    let saved = SavedRun::read(path)?;
    if saved.scenario != scenario_text(scenario)? {
        let why = "was saved from another scenario (or other --set values); give the run directory's scenario.toml";
        return Err(BadInput(format!("--resume {}: {why}", path.display())).into());
    }
    Ok(saved)
}

/// A progress bar on a terminal, nothing elsewhere or with `--quiet`.
pub fn progress_bar(len: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} ticks ({rate} ticks/s, {eta} left) {msg}") {
        let rate = |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = write!(w, "{:.0}", state.per_sec());
        };
        bar.set_style(style.with_key("rate", rate));
    }
    bar
}
