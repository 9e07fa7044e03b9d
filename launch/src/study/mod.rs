//! Studies: many runs, one table, figures. The paper's narrow gap, and the runtimes' speed.

pub mod ipc;
pub mod narrow_gap;
mod obstacles_passed;

use anyhow::Context;
use std::path::{Path, PathBuf};

/// The study's output directory: `out`, or a fresh `runs/<name>-<unix seconds>/`.
fn study_directory(out: Option<&Path>, name: &str) -> anyhow::Result<PathBuf> {
    let dir = match out {
        Some(d) => d.to_path_buf(),
        None => {
            let stamp =
                std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
            PathBuf::from("runs").join(format!("{name}-{stamp}"))
        }
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir)
}
