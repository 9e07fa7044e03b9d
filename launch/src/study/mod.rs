//! Studies: many runs, one table, figures. The paper's narrow gap and Table 1, SGGP under
//! faults, and the runtimes' speed.

pub mod faults;
mod faults_on_processes;
pub mod narrow_gap;
mod progress;
mod scaled;
mod search;
mod simulated_hosts;
pub mod speed;
mod split_metrics;
pub mod table1;
pub mod traffic;

use anyhow::Context;
use flock_sim::RunSummary;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The tick of the scenario's first target event, the split these studies look at; bad input
/// naming `path` if there is none.
fn first_split(scenario: &flock_model::scenario::Scenario, path: &Path) -> Result<u64, crate::commands::BadInput> {
    scenario.target_events().first().map(|&(tick, _)| tick).ok_or_else(|| {
        let why = "no target appears after the start, so nothing splits";
        crate::commands::BadInput(format!("{}: targets: {why}", path.display()))
    })
}

/// The study's output directory: `out` (refused if it holds files, unless `force`), or a fresh
/// `runs/<name>-<unix seconds>/`.
fn study_directory(out: Option<&Path>, name: &str, force: bool) -> anyhow::Result<PathBuf> {
    let dir = match out {
        Some(d) => d.to_path_buf(),
        None => {
            let stamp =
                std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
            PathBuf::from("runs").join(format!("{name}-{stamp}"))
        }
    };
    flock_report::prepare_output_directory(&dir, force)?;
    Ok(dir)
}

/// Runs `command` (a `flock sim` or `flock run` writing the run directory `dir`) and returns
/// that run's `summary.json`. An exit status other than 0 and those in `also_ok` is an error
/// naming `what` and carrying the process's stderr.
fn run_for_summary(mut command: Command, what: &str, dir: &Path, also_ok: &[i32]) -> anyhow::Result<RunSummary> {
    let output = command.output().with_context(|| format!("starting {what}"))?;
    let ok = output.status.success() || output.status.code().is_some_and(|c| also_ok.contains(&c));
    anyhow::ensure!(ok, "{what} failed ({}): {}", output.status, String::from_utf8_lossy(&output.stderr));
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

/// `f` of every job, spread over `workers` threads (default: one per core), in the jobs'
/// order: the results do not depend on the number of threads.
fn parallel<J: Sync, R: Send>(jobs: &[J], workers: Option<usize>, f: impl Fn(&J) -> R + Sync) -> Vec<R> {
    let workers = workers.unwrap_or_else(crate::commands::cores).max(1);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<R>>> = jobs.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..workers.min(jobs.len()) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(job) = jobs.get(k) else { break };
                let result = f(job);
                if let Ok(mut slot) = results[k].lock() {
                    *slot = Some(result);
                }
            });
        }
    });
    results.into_iter().filter_map(|slot| slot.into_inner().ok().flatten()).collect()
}
