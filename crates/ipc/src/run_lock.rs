//! One launcher per run id: an exclusive lock on `<root>/flock_<run>.lock`, held for the life of
//! the run, so that a second `flock run` with the same `--run-id` is refused instead of removing
//! the first one's files and mixing its messages with the first one's.

use crate::config::{prepare_root, root_path, RootError, RunId};
use std::io::{Read, Seek, Write};
use std::path::PathBuf;

/// The claim of one launcher on a run id; released (and its file removed) on drop.
#[derive(Debug)]
pub struct RunLock {
    file: std::fs::File,
    path: PathBuf,
}

/// Why a run id could not be claimed.
#[derive(Debug, thiserror::Error)]
pub enum RunLockError {
    /// Another launcher holds the run id.
    #[error("run id `{run}` is in use by another flock run (pid {holder}); choose another --run-id")]
    InUse {
        /// The run id.
        run: String,
        /// The pid written by the holder (`?` if unreadable).
        holder: String,
    },
    /// Processes of the run id are alive without a launcher holding it (left from a launcher
    /// that was killed, or someone else's).
    #[error("run id `{run}` has live processes (nodes {nodes:?}); wait for them to exit or choose another --run-id")]
    LiveNodes {
        /// The run id.
        run: String,
        /// The names of its live nodes.
        nodes: Vec<String>,
    },
    /// This user's iceoryx2 folder cannot be used.
    #[error(transparent)]
    Root(#[from] RootError),
    /// The lock file could not be used.
    #[error("{}: {source}", path.display())]
    Io {
        /// The lock file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// The lock file of run `run`. Its name has no `_` after the id, so it is not one of the run's
/// iceoryx2 files (`flock_<run>_…`).
pub fn lock_path(run: &RunId) -> PathBuf {
    PathBuf::from(root_path()).join(format!("flock_{}.lock", run.as_str()))
}

impl RunLock {
    /// Claims run id `run` for this process: refused if another process holds it, or if a node
    /// of the run is alive anyway.
    pub fn acquire(run: &RunId) -> Result<Self, RunLockError> {
        prepare_root()?;
        let path = lock_path(run);
        let io = |source| RunLockError::Io { path: path.clone(), source };
        loop {
            let mut file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(io)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut holder = String::new();
                    let _ = file.read_to_string(&mut holder);
                    let holder = if holder.trim().is_empty() { "?".to_string() } else { holder.trim().to_string() };
                    return Err(RunLockError::InUse { run: run.as_str().to_string(), holder });
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
            }
            // The holder before us may have removed the file after we opened it: then the lock
            // is on a file nobody else can find; open the path again.
            use std::os::unix::fs::MetadataExt;
            let ours = file.metadata().map_err(io)?.ino();
            match std::fs::metadata(&path) {
                Ok(meta) if meta.ino() == ours => {}
                _ => continue,
            }
            file.set_len(0).map_err(io)?;
            file.rewind().map_err(io)?;
            write!(file, "{}", std::process::id()).map_err(io)?;
            // Dead nodes of an earlier run with this id are removed, live ones refuse the id.
            let _ = crate::reclaim_dead_nodes(run);
            let alive = crate::alive_node_names(run).unwrap_or_default();
            if !alive.is_empty() {
                let _ = std::fs::remove_file(&path);
                return Err(RunLockError::LiveNodes { run: run.as_str().to_string(), nodes: alive });
            }
            return Ok(Self { file, path });
        }
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        // Removed while still locked, so a launcher that opens the path afterwards creates a
        // new file (and one that opened the old one sees that it is gone).
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// Removes the lock files of runs that no process holds (left by a launcher killed with
/// SIGKILL); returns how many.
pub fn remove_stale_locks() -> std::io::Result<usize> {
    let mut removed = 0;
    let entries = match std::fs::read_dir(root_path()) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if !(name.starts_with("flock_") && name.ends_with(".lock")) {
            continue;
        }
        let Ok(file) = std::fs::OpenOptions::new().write(true).open(entry.path()) else { continue };
        if file.try_lock().is_ok() {
            std::fs::remove_file(entry.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_id_is_held_by_one_lock_at_a_time_and_free_after_it() {
        let run = RunId::new(&format!("lock-{}", std::process::id())).expect("valid");
        let first = RunLock::acquire(&run).expect("first claim");
        match RunLock::acquire(&run) {
            Err(RunLockError::InUse { holder, .. }) => assert_eq!(holder, std::process::id().to_string()),
            other => panic!("a second claim must be refused: {other:?}"),
        }
        drop(first);
        assert!(!lock_path(&run).exists(), "the lock file goes with its lock");
        let again = RunLock::acquire(&run).expect("free again");
        drop(again);
    }
}
