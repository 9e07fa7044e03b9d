//! The run directory: `--out DIR`, or a fresh `runs/<scenario>-<time>/`.

use flock_model::scenario::Scenario;
use std::path::{Path, PathBuf};

/// The file that marks a folder as flock's output (a run or a study directory): `--force`
/// empties only such folders, so a mistyped `--out` cannot wipe anything else.
pub const OUTPUT_MARKER: &str = ".flock-output";

/// Why an output folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum OutputDirError {
    /// It holds files and `--force` was not given.
    #[error("--out {}: exists and is not empty (give --force to empty it first, or another folder)", .0.display())]
    NotEmpty(PathBuf),
    /// `--force` was given but the folder is not flock's output.
    #[error("--out {}: not emptied, since it is not flock's output (it has no {OUTPUT_MARKER}); remove it yourself or choose another folder", .0.display())]
    NotOurs(PathBuf),
    /// It exists and is not a folder.
    #[error("--out {}: is not a folder", .0.display())]
    NotAFolder(PathBuf),
    /// Creating or emptying it failed.
    #[error("preparing {}", path.display())]
    Io {
        /// The folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl OutputDirError {
    /// Whether the error is the user's to fix (exit status 2), not the machine's.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, OutputDirError::Io { .. })
    }
}

/// Makes `dir` an empty output folder marked as flock's: creates it, or takes it as it is if
/// empty, or (with `force`) empties it if it is flock's output. A folder with files in it is
/// refused otherwise, so no file of an earlier run is left beside the new ones.
pub fn prepare_output_directory(dir: &Path, force: bool) -> Result<(), OutputDirError> {
    let io = |source| OutputDirError::Io { path: dir.to_path_buf(), source };
    match std::fs::read_dir(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotADirectory => return Err(OutputDirError::NotAFolder(dir.into())),
        Err(e) => return Err(io(e)),
        Ok(mut entries) => {
            if entries.next().is_some() {
                if !force {
                    return Err(OutputDirError::NotEmpty(dir.into()));
                }
                if !dir.join(OUTPUT_MARKER).is_file() {
                    return Err(OutputDirError::NotOurs(dir.into()));
                }
                for entry in std::fs::read_dir(dir).map_err(io)? {
                    let path = entry.map_err(io)?.path();
                    let removed = match path.is_dir() && !path.is_symlink() {
                        true => std::fs::remove_dir_all(&path),
                        false => std::fs::remove_file(&path),
                    };
                    removed.map_err(io)?;
                }
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(io)?;
    std::fs::write(dir.join(OUTPUT_MARKER), "written by flock; `--force` may empty this folder\n").map_err(io)
}

/// Creates the run directory (as [`prepare_output_directory`]) and writes the resolved
/// `scenario.toml` into it, so the run can be repeated exactly, headed by the `overrides` it
/// was resolved with. Without `out`:
/// `runs/<name>-<unix seconds>[-k]/` below the current folder.
pub fn create_run_directory(
    out: Option<&Path>,
    scenario: &Scenario,
    overrides: &[String],
    force: bool,
) -> Result<PathBuf, OutputDirError> {
    let dir = match out {
        Some(dir) => dir.to_path_buf(),
        None => {
            let stamp =
                std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
            let base = PathBuf::from("runs").join(format!("{}-{stamp}", scenario.name));
            let mut dir = base.clone();
            let mut k = 1;
            while dir.exists() {
                dir = PathBuf::from(format!("{}-{k}", base.display()));
                k += 1;
            }
            dir
        }
    };
    prepare_output_directory(&dir, force)?;
    let path = dir.join("scenario.toml");
    let text = scenario_text(scenario).map(|text| crate::title::scenario_header(overrides) + &text);
    text.and_then(|text| std::fs::write(&path, text)).map_err(|source| OutputDirError::Io { path, source })?;
    Ok(dir)
}

/// Writes `scenario` resolved (every default filled in) as TOML to `path`: `flock sim` runs it
/// again exactly.
pub fn write_scenario(path: &Path, scenario: &Scenario) -> std::io::Result<()> {
    std::fs::write(path, scenario_text(scenario)?)
}

/// `scenario` resolved as TOML, as [`write_scenario`] writes it.
pub fn scenario_text(scenario: &Scenario) -> std::io::Result<String> {
    toml::to_string(scenario).map_err(std::io::Error::other)
}

/// Writes `value` as pretty JSON to `path`.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
    std::fs::write(path, text + "\n")
}
