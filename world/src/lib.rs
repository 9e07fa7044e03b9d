//! The world process (`flock-world`): owns the [`flock_model::World`], publishes each live
//! sensor's observation on that sensor's own service, waits for the controls of the round,
//! integrates, and records the run exactly as `flock sim` does (the same run loop,
//! [`flock_sim::run_rounds`], over [`runtime::MultiProcessRuntime`]).

mod hang;
pub mod runtime;

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Why the world process stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The scenario file did not load, or its initial states could not be made.
    #[error(transparent)]
    Scenario(#[from] flock_model::scenario::ScenarioError),
    /// `--run` is not a valid run id.
    #[error(transparent)]
    RunId(#[from] flock_ipc::RunIdError),
    /// A node, service or port of the run failed.
    #[error(transparent)]
    Port(#[from] flock_ipc::PortError),
    /// The launcher is gone: nobody would collect the run's outputs.
    #[error("the launcher is gone")]
    LauncherGone,
    /// SIGINT or SIGTERM arrived before the rounds began.
    #[error("stopped by a signal before the rounds began")]
    Interrupted,
    /// Sensors did not greet in time.
    #[error("{left} of {sensors} sensors did not greet within {timeout:?} (first: {silent:?})")]
    Greetings {
        /// Sensors still silent.
        left: usize,
        /// Sensors of the run.
        sensors: usize,
        /// How long the world waited.
        timeout: Duration,
        /// The first silent ones, by id.
        silent: Vec<usize>,
    },
    /// The run stopped before its end.
    #[error(transparent)]
    Run(#[from] flock_sim::RunError),
    /// The run directory could not be written.
    #[error("writing outputs in {}", dir.display())]
    Outputs {
        /// The run directory.
        dir: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// Lock-step: missed deadlines in a row after which an alive but silent sensor is dead.
pub const MISSED_DEADLINES: u32 = 5;

/// How long the world waits for every sensor's greeting (s).
pub const STARTUP_TIMEOUT_S: u64 = 120;

/// Where the world leaves its summary of the run for the launcher, in the run directory: the
/// launcher adds what only it measures and writes `summary.json` once from the two
/// (`flock run`), then removes this file.
pub const HANDED_OVER_SUMMARY: &str = "logs/world-summary.json";

/// Command line of `flock-world`.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(name = "flock-world", about = "The world of a multi-process flock run (started by `flock run`).")]
pub struct WorldArgs {
    /// What the whole run shares.
    #[command(flatten)]
    pub run: flock_ipc::RunArgs,
    /// The run directory (it exists and holds scenario.toml); outputs are written here.
    #[arg(long)]
    pub out: PathBuf,
    /// Lock-step: after this long without a sensor's control the world checks whether its
    /// process is alive (ms).
    #[arg(long, default_value_t = 1000)]
    pub deadline_ms: u64,
    /// Lock-step: a sensor whose process is alive but that misses this many deadlines in a row
    /// is declared dead.
    #[arg(long, default_value_t = MISSED_DEADLINES)]
    pub missed_deadlines: u32,
    /// How long to wait for every sensor's greeting before giving up (s).
    #[arg(long, default_value_t = STARTUP_TIMEOUT_S)]
    pub startup_timeout_s: u64,
    /// When the launcher started (Unix time in microseconds), so that the start-up time in
    /// `summary.json` covers spawning every process.
    #[arg(long)]
    pub launched_at_us: Option<u128>,
    /// End the run once its protocol has settled after the last target event.
    #[arg(long)]
    pub stop_when_settled: bool,
}

impl WorldArgs {
    /// These arguments as the command line [`WorldArgs::parse`] reads back (without the program
    /// name): what `flock run` passes.
    pub fn to_args(&self) -> Vec<String> {
        let mut args = self.run.to_args();
        args.extend([
            "--out".to_string(),
            self.out.display().to_string(),
            "--deadline-ms".to_string(),
            self.deadline_ms.to_string(),
            "--missed-deadlines".to_string(),
            self.missed_deadlines.to_string(),
            "--startup-timeout-s".to_string(),
            self.startup_timeout_s.to_string(),
        ]);
        if let Some(t) = self.launched_at_us {
            args.extend(["--launched-at-us".to_string(), t.to_string()]);
        }
        if self.stop_when_settled {
            args.push("--stop-when-settled".to_string());
        }
        args
    }
}

/// Runs the world process; the exit status says how it ended.
pub fn main() -> ExitCode {
    flock_ipc::close_inherited_files();
    let args = WorldArgs::parse();
    if !flock_ipc::begin(args.run.await_services) {
        return ExitCode::FAILURE;
    }
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{}", flock_ipc::error_chain(&e));
            ExitCode::FAILURE
        }
    }
}

fn run(args: &WorldArgs) -> Result<(), WorldError> {
    // SIGINT and SIGTERM end the run after its current round, with every output file ending at
    // the same tick and the summary saying why it did not complete.
    flock_sim::interrupt::install().map_err(|source| WorldError::Outputs { dir: args.out.clone(), source })?;
    let scenario = flock_model::scenario::load(&args.run.scenario, &args.run.overrides)?;
    let initial = flock_model::initial::initial_states(&scenario)?;
    let options = runtime::Options {
        wait: args.run.wait,
        pace: args.run.pace,
        deadline: Duration::from_millis(args.deadline_ms.max(1)),
        missed_deadlines: args.missed_deadlines.max(1),
        max_listeners: args.run.max_listeners,
        progress_dir: Some(args.out.clone()),
    };
    let mut runtime = runtime::MultiProcessRuntime::new(&args.run.run_id()?, &scenario, &initial, options)?;
    tracing::info!(sensors = initial.len(), wait = args.run.wait.name(), pace = args.run.pace.name(), "world ready");
    runtime.await_greetings(Duration::from_secs(args.startup_timeout_s))?;
    let since_launch = args.launched_at_us.map(|t0| {
        let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_micros());
        now.saturating_sub(t0) as f64 * 1e-6
    });
    tracing::info!(seconds = runtime.startup_seconds(), since_launch, "every sensor greeted; run starts");
    let outputs = |source| WorldError::Outputs { dir: args.out.clone(), source };
    let mut recorder = flock_report::RunRecorder::create(&args.out, &scenario, &args.run.overrides).map_err(outputs)?;
    let mut summary = match args.stop_when_settled {
        true => flock_sim::run_rounds_until_settled(&scenario, &mut runtime, "multi-process", &mut recorder)?,
        false => flock_sim::run_rounds(&scenario, &mut runtime, "multi-process", &mut recorder, &mut |_| {})?,
    };
    summary.multi_process = Some(runtime.report(since_launch));
    summary.peak_rss_kb = Some(flock_ipc::peak_rss_kb());
    recorder.finish_files().map_err(outputs)?;
    flock_report::write_json(&args.out.join(HANDED_OVER_SUMMARY), &summary).map_err(outputs)?;
    tracing::info!(ticks_per_second = summary.ticks_per_second, deaths = summary.deaths.len(), "run finished");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_ipc::{Pace, RunArgs, WaitStrategy};

    fn run_args(overrides: &[&str]) -> RunArgs {
        RunArgs {
            run: "r42-7".into(),
            scenario: PathBuf::from("scenarios/case1-split.toml"),
            overrides: overrides.iter().map(|s| s.to_string()).collect(),
            wait: WaitStrategy::SpinThenBlock,
            pace: Pace::Realtime,
            max_listeners: 77,
            await_services: false,
        }
    }

    /// What `flock run` builds is what `flock-world` parses: every field, also the ones at
    /// their defaults and the optional one absent.
    #[test]
    fn the_world_arguments_round_trip_through_the_command_line() {
        for (overrides, launched_at_us) in [(vec!["seed=3", "dt=0.001"], Some(1_700_000_000_000_000)), (vec![], None)] {
            let args = WorldArgs {
                run: run_args(&overrides),
                out: PathBuf::from("/tmp/run dir"),
                deadline_ms: 300,
                missed_deadlines: MISSED_DEADLINES + 2,
                startup_timeout_s: STARTUP_TIMEOUT_S,
                launched_at_us,
                stop_when_settled: launched_at_us.is_some(),
            };
            let parsed = WorldArgs::try_parse_from(std::iter::once("flock-world".to_string()).chain(args.to_args()));
            assert_eq!(parsed.ok(), Some(args));
        }
    }
}
