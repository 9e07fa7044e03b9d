//! Files shipped with flock (the scenarios, the NumPy baseline), found from where this `flock`
//! is installed, not from the current folder: a study's default scenario is found wherever the
//! study is started.

use crate::commands::BadInput;
use std::path::{Path, PathBuf};

/// `relative` (e.g. `scenarios/case1-split.toml`) in the repository this `flock` was built in:
/// the first folder above the executable that holds it (`target/release/flock` lies two below
/// the root), else the root the build was made from.
pub fn shipped(relative: &str) -> Result<PathBuf, BadInput> {
    let exe = std::env::current_exe().and_then(std::fs::canonicalize).ok();
    let built_in = Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf);
    let roots: Vec<PathBuf> =
        exe.iter().flat_map(|exe| exe.ancestors().skip(1).map(Path::to_path_buf)).chain(built_in).collect();
    roots.iter().map(|root| root.join(relative)).find(|path| path.is_file()).ok_or_else(|| {
        BadInput(format!(
            "{relative}, shipped with flock, is not in any folder above this flock ({}) nor in the repository it was built in: give the file",
            exe.as_deref().unwrap_or(Path::new("?")).display()
        ))
    })
}

/// The scenario a study was given, or its default shipped one.
pub fn scenario_or_shipped(given: &Option<PathBuf>, default: &str) -> Result<PathBuf, BadInput> {
    match given {
        Some(path) => Ok(path.clone()),
        None => shipped(default),
    }
}
