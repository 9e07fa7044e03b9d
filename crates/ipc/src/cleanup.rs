//! Removing what a run leaves behind: iceoryx2 keeps a small management segment after a clean
//! exit and, after a crash, the shared memory and entries of the dead processes. Every file of
//! a run carries the run's prefix, so they can be found and removed by name once no process of
//! the run is left.

use crate::config::{run_config, RunId};
use std::path::{Path, PathBuf};

/// Where iceoryx2 keeps shared memory on Linux.
const SHARED_MEMORY: &str = "/dev/shm";

/// Removes every file of run `run` from the shared-memory folder and from iceoryx2's root
/// folder, and the node folders they leave empty; returns how many entries it removed. Call it
/// only when no process of the run is alive.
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
            let inside = remove_matching(&path, prefix, true)?;
            removed += inside;
            // A folder emptied of this run's files belonged to one of its nodes (iceoryx2
            // names node folders by node id, without the prefix); another run's folder still
            // holds that run's files.
            if inside > 0 && std::fs::read_dir(&path)?.next().is_none() {
                std::fs::remove_dir(&path)?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}

/// The runs that have files in the shared-memory folder or iceoryx2's root folder, by id.
pub fn runs_with_files() -> std::io::Result<Vec<RunId>> {
    let mut runs: Vec<RunId> = Vec::new();
    let root = PathBuf::from(crate::config::root_path());
    let mut stack = vec![PathBuf::from(SHARED_MEMORY), root];
    while let Some(dir) = stack.pop() {
        let entries = match std::fs::read_dir(&dir) {
            Ok(entries) => entries,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(e),
        };
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let run = name.strip_prefix("flock_").and_then(|rest| rest.split_once('_')).map(|(id, _)| id);
            match run.and_then(|id| RunId::new(id).ok()) {
                Some(id) if !runs.contains(&id) => runs.push(id),
                Some(_) => {}
                None if dir != Path::new(SHARED_MEMORY) && entry.file_type()?.is_dir() => stack.push(entry.path()),
                None => {}
            }
        }
    }
    runs.sort_by(|a, b| a.as_str().cmp(b.as_str()));
    Ok(runs)
}

/// Removes the empty node folders in iceoryx2's root folder that are older than `min_age`
/// (a live node's folder always holds its files; iceoryx2 names node folders by node id, so
/// an empty one cannot be told apart by run); returns how many it removed.
pub fn remove_empty_node_folders(min_age: std::time::Duration) -> std::io::Result<usize> {
    let nodes = PathBuf::from(crate::config::root_path()).join("nodes");
    let entries = match std::fs::read_dir(&nodes) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let path = entry.path();
        let old = entry.metadata()?.modified()?.elapsed().is_ok_and(|age| age >= min_age);
        if old && path.is_dir() && std::fs::read_dir(&path)?.next().is_none() {
            std::fs::remove_dir(&path)?;
            removed += 1;
        }
    }
    Ok(removed)
}
