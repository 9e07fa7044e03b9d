//! Removing what a run leaves behind: iceoryx2 keeps a small management segment after a clean
//! exit and, after a crash, the shared memory and entries of the dead processes. Every file of
//! a run carries the run's prefix, so they can be found and removed by name once no process of
//! the run is left.

use crate::config::{run_config, RunId};
use std::path::{Path, PathBuf};

/// Where iceoryx2 keeps shared memory on Linux.
const SHARED_MEMORY: &str = "/dev/shm";

/// Removes every file of run `run` from the shared-memory folder and from iceoryx2's root
/// folder; returns how many it removed. Call it only when no process of the run is alive.
pub fn remove_run_files(run: &RunId) -> std::io::Result<usize> {
    let prefix = format!("flock_{}_", run.as_str());
    let config = run_config(run);
    let root = PathBuf::from(config.global.root_path().to_string());
    let mut removed = remove_matching(Path::new(SHARED_MEMORY), &prefix, false)?;
    if root.is_dir() {
        removed += remove_matching(&root, &prefix, true)?;
    }
    Ok(removed)
}

fn remove_matching(dir: &Path, prefix: &str, recurse: bool) -> std::io::Result<usize> {
    let mut removed = 0;
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    for entry in entries {
        let entry = entry?;
        let path = entry.path();
        let ours = entry.file_name().to_string_lossy().starts_with(prefix);
        let kind = entry.file_type()?;
        if ours && kind.is_dir() {
            std::fs::remove_dir_all(&path)?;
            removed += 1;
        } else if ours {
            std::fs::remove_file(&path)?;
            removed += 1;
        } else if recurse && kind.is_dir() {
            removed += remove_matching(&path, prefix, true)?;
        }
    }
    Ok(removed)
}
