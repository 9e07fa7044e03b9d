//! Command-line interface of `flock` (clap).

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Mobile sensor networks tracking moving targets (La & Sheng 2012).
#[derive(Debug, Parser)]
#[command(name = "flock", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario with every sensor in this process and write a run directory.
    Sim(SimArgs),
    /// Run a scenario with one OS process per sensor and a world process (iceoryx2), and write
    /// the same run directory as `sim`, plus a log file per process under `logs/`.
    Run(RunArgs),
    /// Check a scenario file; exit status 2 with every error if it is invalid.
    Validate(ValidateArgs),
    /// Wait for runs over several hosts and take part in each: start this host's gateway and
    /// sensors when the world's host offers a run, end them and clean up when it ends.
    Host(HostArgs),
    /// Remove the shared-memory files of runs that have no process left.
    Clean(CleanArgs),
    /// Draw the figures and replay of a finished run again from its files (e.g. at other
    /// snapshot times), into the run directory or `--out`.
    Plot(PlotArgs),
    /// Compare two run directories: their key figures side by side, and whether their
    /// trajectories, metrics, traffic and events are identical.
    Compare(CompareArgs),
    /// Print the completion script of a shell (bash, zsh, fish, elvish, powershell) on stdout.
    Completions(CompletionsArgs),
    /// Print flock's manual page on stdout, or write one per command into `--out`.
    Man(ManArgs),
    /// Run one of the paper's studies.
    #[command(subcommand)]
    Study(StudyCommand),
}

/// How a scenario is chosen and changed on the command line.
#[derive(Debug, Args, Clone)]
pub struct ScenarioArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Override a field by its dotted path, e.g. `--set controller=regular`; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
}

impl ScenarioArgs {
    /// Every override, the `--seed` included.
    pub fn all_overrides(&self) -> Vec<String> {
        let mut all = self.overrides.clone();
        if let Some(seed) = self.seed {
            all.push(format!("seed={seed}"));
        }
        all
    }
}

/// `flock sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Run directory (default: a fresh `runs/<scenario>-<time>/`). One that holds files is
    /// refused, unless `--force`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Empty the `--out` folder first if it holds an earlier run (only a folder flock wrote).
    #[arg(long)]
    pub force: bool,
    /// Record every K-th tick in trajectory.csv and metrics.csv (overrides output.record_every).
    #[arg(long, value_name = "K")]
    pub record_every: Option<u64>,
    /// No progress bar and nothing on stdout.
    #[arg(long, conflicts_with = "json")]
    pub quiet: bool,
    /// Print only the run's summary (summary.json) on stdout, for scripts (`| jq`); no
    /// progress bar.
    #[arg(long)]
    pub json: bool,
    /// Save the whole run before the tick at this time (s) to `snapshot.bin` in the run
    /// directory, and go on (in process only).
    #[arg(long, value_name = "SECONDS")]
    pub save_at: Option<f64>,
    /// Go on from a `snapshot.bin` saved by `--save-at` of this scenario: the run directory
    /// comes out as the uninterrupted run's (in process only).
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,
    /// Threads each round is shared among (default: one per 250 sensors, at most one per core;
    /// in process only). The run directory does not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// `flock run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario, where to write and what to record, as for `flock sim`.
    #[command(flatten)]
    pub sim: SimArgs,
    /// How every process waits for its next message: event, poll or spin-then-block.
    #[arg(long, default_value = "event", value_parser = flock_ipc::WaitStrategy::parse)]
    pub wait: flock_ipc::WaitStrategy,
    /// lockstep (identical to `flock sim`) or realtime (dt of wall clock per round).
    #[arg(long, default_value = "lockstep", value_parser = flock_ipc::Pace::parse)]
    pub pace: flock_ipc::Pace,
    /// Lock-step: the world checks a silent sensor's process after this long (ms).
    #[arg(long, default_value_t = 1000)]
    pub deadline_ms: u64,
    /// Most sensors that may listen to one sensor's beacons at once (default: derived from the
    /// densest radio neighbourhood at the start).
    #[arg(long)]
    pub max_listeners: Option<usize>,
    /// The run's id in every service and shared-memory file name (default: made from the
    /// launcher's process id and the time); 1–32 characters of a-z, 0-9 and -.
    #[arg(long)]
    pub run_id: Option<String>,
    /// End the run once its protocol has settled after the last target event (no sensor can
    /// change group any more), as the fault study does; the files end at that tick.
    #[arg(long)]
    pub stop_when_settled: bool,
    /// Run the sensors on several hosts: the hosts file names them (this one, the world's,
    /// first), the endpoint this host listens on, the run's secret and which sensors each runs
    /// (docs/multi-host.md). Every other host must be waiting in `flock host`.
    #[arg(long, value_name = "HOSTS.toml")]
    pub hosts: Option<PathBuf>,
}

/// `flock host`.
#[derive(Debug, Args)]
pub struct HostArgs {
    /// The world's host's endpoint, as its hosts file's `listen`, e.g. tcp/192.168.1.10:7447.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: String,
    /// This host's name in the hosts file.
    #[arg(long)]
    pub name: String,
    /// The run's secret file (`user:password`, mode 600), a copy of the world's host's.
    #[arg(long)]
    pub secret: PathBuf,
    /// Where each run's logs go, in a folder per run (default: /tmp/flock-host-<name>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Serve this many runs, then exit (default: serve until interrupted).
    #[arg(long)]
    pub runs: Option<u64>,
}

/// `flock clean`.
#[derive(Debug, Args)]
pub struct CleanArgs {
    /// Only list what would be removed.
    #[arg(long)]
    pub dry_run: bool,
}

/// `flock plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// The run directory (of `flock sim` or `flock run`).
    pub run: PathBuf,
    /// Times (s) of the snapshots, e.g. `--snapshots 0,1.8,3.5` (default: those of the run).
    #[arg(long, value_delimiter = ',', value_name = "SECONDS")]
    pub snapshots: Option<Vec<f64>>,
    /// Where to write the figures (default: into the run directory, replacing its figures).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `flock compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The first run directory.
    pub a: PathBuf,
    /// The second run directory.
    pub b: PathBuf,
    /// Print the comparison as JSON on stdout (for scripts).
    #[arg(long)]
    pub json: bool,
}

/// `flock completions`.
#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// `flock man`.
#[derive(Debug, Args)]
pub struct ManArgs {
    /// Write `flock.1` and a page per command (`flock-sim.1`, ...) into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `flock validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

/// The studies.
#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// Section 5.1 / Fig. 9: regular vs adaptive flocking through a narrow gap, on the same
    /// random initial states.
    NarrowGap(NarrowGapArgs),
    /// The runtimes' speed side by side for each number of sensors: `flock sim` on one thread
    /// and on every core, `flock run` under each wait strategy, the NumPy baseline, and
    /// optionally another build; agent-steps/s, sensor-ticks/s, CPU, start-up, memory.
    Speed(SpeedStudyArgs),
    /// Table 1 (Section 5.2.1): Case 1 split by SGGP and by random selection on the same
    /// random initial states; D_tt, t_T, t_F per group and method.
    Table1(Table1Args),
    /// Case 1 under random fault schedules: safety violations, completion, sizes.
    Faults(FaultsArgs),
    /// Message traffic against the network's size: a scenario scaled to each n (same density,
    /// one split and one merge); messages and bytes per sensor and round by kind, per split and
    /// per merge, with log-log figures and fitted growth exponents.
    Traffic(TrafficStudyArgs),
}

/// The runtime a study runs its cases on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StudyRuntime {
    /// In this process (the runtime of `flock sim`).
    InProcess,
    /// Real processes (each case a `flock run`).
    MultiProcess,
}

impl StudyRuntime {
    /// Its name on the command line and in the studies' tables.
    pub fn name(self) -> &'static str {
        match self {
            StudyRuntime::InProcess => "in-process",
            StudyRuntime::MultiProcess => "multi-process",
        }
    }
}

/// `flock study traffic`.
#[derive(Debug, Args)]
pub struct TrafficStudyArgs {
    /// Numbers of sensors.
    #[arg(long, value_delimiter = ',', default_value = "50,120,500,2000,10000,100000")]
    pub n: Vec<usize>,
    /// in-process (the runtime in this process) or multi-process (each n a real `flock run`,
    /// its traffic read back from the run's traffic.csv).
    #[arg(long, value_enum, default_value = "in-process")]
    pub runtime: StudyRuntime,
    /// The scenario to scale (it needs sensors.random_box, a target that appears after the
    /// start and one that vanishes) [default: the shipped scenarios/traffic.toml].
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Keep the run directories of the multi-process runs (by default only the tables are kept).
    #[arg(long)]
    pub keep_runs: bool,
    /// Multi-process: run every n over the hosts of this hosts file (`flock run --hosts`; each
    /// other host waiting in `flock host`), and report what crossed between hosts.
    #[arg(long, value_name = "HOSTS.toml", conflicts_with = "simulated_hosts")]
    pub hosts: Option<PathBuf>,
    /// Multi-process: run every n over this many hosts simulated on this machine (each other
    /// one a `flock host` with its own iceoryx2 folder), sensors shared by position.
    #[arg(long, value_name = "K")]
    pub simulated_hosts: Option<usize>,
    /// What every study takes (`--set` applies before the scaling; `--jobs` caps the threads a
    /// round of the in-process runtime is shared among).
    #[command(flatten)]
    pub options: StudyOptions,
}

/// `flock study speed`.
#[derive(Debug, Args)]
pub struct SpeedStudyArgs {
    /// Numbers of sensors (the scenario scaled to each at its density, as the traffic study).
    #[arg(long, value_delimiter = ',', default_value = "50,120,500")]
    pub n: Vec<usize>,
    /// Runtimes to time: in-process (`flock sim` on one thread and on every core) and
    /// multi-process (`flock run` under each wait strategy).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "in-process,multi-process")]
    pub runtime: Vec<StudyRuntime>,
    /// Wait strategies of `flock run`.
    #[arg(long, value_delimiter = ',', default_value = "event,poll,spin-then-block", value_parser = flock_ipc::WaitStrategy::parse)]
    pub waits: Vec<flock_ipc::WaitStrategy>,
    /// Runs of each combination.
    #[arg(long, default_value_t = 1)]
    pub repeats: usize,
    /// Simulated seconds of each run.
    #[arg(long, default_value_t = 2.0)]
    pub duration: f64,
    /// Numbers of hosts of the `flock run` runs: 1 is one machine; k > 1 simulates k hosts on
    /// this one (k − 1 `flock host` processes with their own iceoryx2 folders, bridged by
    /// zenoh over loopback), and the table says what a message crossing hosts costs.
    #[arg(long, value_delimiter = ',', default_value = "1")]
    pub hosts: Vec<usize>,
    /// How the simulated hosts share the sensors (a hosts file's `assign`).
    #[arg(long, default_value = "by-position", value_parser = ["by-position", "round-robin"])]
    pub assign: String,
    /// The scenario to scale [default: the shipped scenarios/speed.toml].
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// A folder with another build's `flock`, `flock-world` and `flock-agent` (e.g. of the
    /// commit before a change): every run is repeated with it, right after, and the table
    /// gives the ratio.
    #[arg(long, value_name = "DIR")]
    pub baseline: Option<PathBuf>,
    /// The Python with NumPy that times `baselines/numpy/flock.py` on the same scenario under
    /// `sensing = "ideal"` (`none`: do not).
    #[arg(long, default_value = "python3")]
    pub python: String,
    /// Keep every run's directory (by default only the tables are kept).
    #[arg(long)]
    pub keep_runs: bool,
    /// Output directory (default: a fresh `runs/speed-study-<time>/`). One that holds files
    /// is refused, unless `--force`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Empty the `--out` folder first if it holds an earlier study (only a folder flock wrote).
    #[arg(long)]
    pub force: bool,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

/// `flock study narrow-gap`.
#[derive(Debug, Args)]
pub struct NarrowGapArgs {
    /// Number of random initial states (trial i uses seed + i).
    #[arg(long, default_value_t = 10)]
    pub trials: u64,
    /// The scenario to study [default: the shipped scenarios/narrow-gap.toml].
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// What every study takes.
    #[command(flatten)]
    pub options: StudyOptions,
}

/// `flock study table1`.
#[derive(Debug, Args)]
pub struct Table1Args {
    /// Random initial states (run i uses the scenario's seed + i), each with both methods.
    #[arg(long, default_value_t = 50)]
    pub runs: u64,
    /// The scenario to study [default: the shipped scenarios/case1-split.toml].
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// What every study takes.
    #[command(flatten)]
    pub options: StudyOptions,
}

/// `flock study faults`.
#[derive(Debug, Args)]
pub struct FaultsArgs {
    /// Random fault schedules to run.
    #[arg(long, default_value_t = 1000)]
    pub schedules: u64,
    /// Seed of the study: schedule i has a seed derived from it and i.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run only the schedule of this fault seed (printed in faults.csv) and keep its run
    /// directory: a failing schedule replays from its seed alone.
    #[arg(long)]
    pub only: Option<u64>,
    /// The scenario (its split is the one studied) [default: the shipped
    /// scenarios/case1-split.toml].
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Hunt for the worst schedules instead (an evolutionary search from `--seed`): invariant
    /// violations, splits that never complete, sizes off the shares, the most rounds.
    #[arg(long)]
    pub search: bool,
    /// With `--search`: stop after this many minutes.
    #[arg(long, default_value_t = 30.0)]
    pub minutes: f64,
    /// With `--search`: schedules kept from one generation to the next.
    #[arg(long, default_value_t = 16)]
    pub population: usize,
    /// in-process (forks of one run, many at once) or multi-process (each schedule a real
    /// `flock run`, one after the other; the run directory of a schedule that broke an
    /// invariant or did not complete is kept in `processes/`).
    #[arg(long, value_enum, default_value = "in-process")]
    pub runtime: StudyRuntime,
    /// What every study takes.
    #[command(flatten)]
    pub options: StudyOptions,
}

/// The options every study of many in-process runs takes.
#[derive(Debug, Args)]
pub struct StudyOptions {
    /// Output directory (default: a fresh `runs/<study>-<time>/`). One that holds files is
    /// refused, unless `--force`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Empty the `--out` folder first if it holds an earlier study (only a folder flock wrote).
    #[arg(long)]
    pub force: bool,
    /// Override a field of the scenario in every run; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Threads to run on (default: one per core). The outputs do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}
