//! The run directory: `--out DIR`, or a fresh `runs/<scenario>-<time>/`.

use flock_model::scenario::Scenario;
use std::path::{Path, PathBuf};

/// Creates the run directory and writes the resolved `scenario.toml` into it, so the run can
/// be repeated exactly. Without `out`: `runs/<name>-<unix seconds>[-k]/` below the current
/// folder.
pub fn create_run_directory(out: Option<&Path>, scenario: &Scenario) -> std::io::Result<PathBuf> {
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
    std::fs::create_dir_all(&dir)?;
    write_scenario(&dir.join("scenario.toml"), scenario)?;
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
