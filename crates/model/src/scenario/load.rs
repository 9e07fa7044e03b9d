//! Reading a scenario file, applying `--set` overrides, checking it.

use super::error::{ScenarioError, ValidationError};
use super::overrides::apply_override;
use super::validate::validate;
use super::Scenario;
use std::path::Path;

/// Reads `path`, applies each `key=value` of `overrides` (dotted paths), deserializes strictly
/// (unknown fields are errors), resolves relative paths against the file's folder, validates.
pub fn load(path: &Path, overrides: &[String]) -> Result<Scenario, ScenarioError> {
    let text = read_text(path, MAX_SCENARIO_BYTES)
        .map_err(|source| ScenarioError::Read { path: path.to_path_buf(), source })?;
    let mut scenario = from_toml_str(&text, path, overrides)?;
    if let Some(csv) = &scenario.sensors.initial_state {
        if csv.is_relative() {
            let base = path.parent().unwrap_or(Path::new("."));
            let joined = base.join(csv);
            scenario.sensors.initial_state = Some(std::path::absolute(&joined).unwrap_or(joined));
        }
    }
    Ok(scenario)
}

/// [`load`] for the in-process runtime, which refuses process faults (`[[faults.processes]]`):
/// each acts on what only a real sensor process has (signals, the bytes and identities of its
/// shared-memory ports, wall-clock time), so it cannot be modelled in one process.
pub fn load_in_process(path: &Path, overrides: &[String]) -> Result<Scenario, ScenarioError> {
    let scenario = load(path, overrides)?;
    let errors: Vec<ValidationError> = scenario
        .faults
        .processes
        .iter()
        .enumerate()
        .map(|(k, p)| {
            ValidationError::new(
                format!("faults.processes[{k}].kind"),
                p.kind.name(),
                "is a fault of a real sensor process, which the in-process runtime does not have: run it with `flock run`",
            )
        })
        .collect();
    if errors.is_empty() {
        Ok(scenario)
    } else {
        Err(ScenarioError::Invalid { path: path.to_path_buf(), errors })
    }
}

/// Largest scenario file read.
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// The text of file `path`, refused if it holds more than `limit` bytes (whatever it is: a
/// device such as `/dev/zero` never ends, and would otherwise be read until memory runs out).
pub fn read_text(path: &Path, limit: u64) -> std::io::Result<String> {
    use std::io::Read;
    let mut text = String::new();
    std::fs::File::open(path)?.take(limit + 1).read_to_string(&mut text)?;
    if text.len() as u64 > limit {
        return Err(std::io::Error::other(format!("larger than {limit} bytes, the most read")));
    }
    Ok(text)
}

/// Parses and validates scenario text; `path` names it in errors.
pub fn from_toml_str(text: &str, path: &Path, overrides: &[String]) -> Result<Scenario, ScenarioError> {
    let parse_error = |e: toml::de::Error| ScenarioError::Parse { path: path.to_path_buf(), message: e.to_string() };
    let mut table: toml::Table = text.parse().map_err(parse_error)?;
    for assignment in overrides {
        apply_override(&mut table, assignment).map_err(|reason| ScenarioError::Override {
            path: path.to_path_buf(),
            assignment: assignment.clone(),
            reason,
        })?;
    }
    let scenario: Scenario = table.try_into().map_err(parse_error)?;
    let errors = validate(&scenario);
    if errors.is_empty() {
        Ok(scenario)
    } else {
        Err(ScenarioError::Invalid { path: path.to_path_buf(), errors })
    }
}
