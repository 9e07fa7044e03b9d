//! A run saved between two ticks (`flock sim --save-at`): the scenario, the whole in-process
//! state and what the recorder wrote and keeps, so that `flock sim --resume` goes on exactly as
//! the uninterrupted run would, down to the bytes of every output file.

use crate::recorder::SavedRecorder;
use flock_proto::codec::{decode_snapshot, encode_snapshot, SnapshotError};
use flock_sim::Snapshot;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A run saved before one of its ticks.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SavedRun {
    /// The scenario, resolved, as TOML ([`crate::run_dir::scenario_text`]: the run directory's
    /// `scenario.toml`).
    pub scenario: String,
    /// The world, every sensor and the run loop.
    pub run: Snapshot,
    /// The recorder and its files so far.
    pub recorder: SavedRecorder,
    /// The `--set` overrides the run was made with (the resumed run directory's
    /// `scenario.toml` names them, as the uninterrupted one's does).
    #[serde(default)]
    pub overrides: Vec<String>,
}

/// Why a saved run could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SavedRunError {
    /// The file could not be read.
    #[error("{}: cannot read", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Its bytes are no snapshot of this version.
    #[error("{}: {source}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: SnapshotError,
    },
}

impl SavedRun {
    /// Writes the saved run to `path`.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, encode_snapshot(self))
    }

    /// The saved run in `path`.
    pub fn read(path: &Path) -> Result<Self, SavedRunError> {
        let bytes = std::fs::read(path).map_err(|source| SavedRunError::Read { path: path.into(), source })?;
        decode_snapshot(&bytes).map_err(|source| SavedRunError::Format { path: path.into(), source })
    }
}
