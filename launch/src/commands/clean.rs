//! `flock clean`: removes the shared-memory files of runs that have no process left (what a
//! `flock run` that was itself killed with SIGKILL leaves behind).

use crate::cli::CleanArgs;

/// Removes the files of every run without a live process (or only lists them).
pub fn run(args: CleanArgs) -> anyhow::Result<()> {
    let mut removed_runs = 0;
    for run in flock_ipc::runs_with_files()? {
        let alive = flock_ipc::processes_of_run(&run);
        if !alive.is_empty() {
            println!("run {}: {} processes alive, kept", run.as_str(), alive.len());
            continue;
        }
        if args.dry_run {
            println!("run {}: no process alive, would be removed", run.as_str());
        } else {
            let files = flock_ipc::remove_run_files(&run)?;
            println!("run {}: no process alive, removed {files} files", run.as_str());
            removed_runs += 1;
        }
    }
    if !args.dry_run {
        let folders = flock_ipc::remove_empty_node_folders(std::time::Duration::from_secs(60))?;
        let locks = flock_ipc::remove_stale_locks()?;
        println!(
            "{removed_runs} runs cleaned, {folders} empty node folders older than a minute and {locks} stale run locks removed"
        );
    }
    Ok(())
}
