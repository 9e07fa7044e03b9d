//! Reading a scenario file, applying `--set` overrides, checking it.

use super::collect::{deserialize_all, within};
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

/// Parses and validates scenario text; `path` names it in errors. Every error is reported at
/// once (a TOML syntax error aside), each naming the `--set` it came from if one did.
pub fn from_toml_str(text: &str, path: &Path, overrides: &[String]) -> Result<Scenario, ScenarioError> {
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ScenarioError::Parse { path: path.to_path_buf(), message: e.to_string() })?;
    let mut errors = Vec::new();
    let mut applied = Vec::new();
    for assignment in overrides {
        match apply_override(&mut table, assignment) {
            Ok(()) => applied.push(assignment),
            Err(reason) => errors
                .push(ValidationError { origin: Some(assignment.clone()), ..ValidationError::new("", "", reason) }),
        }
    }
    let collected = deserialize_all(table);
    errors.extend(collected.errors);
    if let Some(scenario) = &collected.scenario {
        // A rule broken at (or around) a field taken out or stood in for is the stand-in's.
        let stood_in =
            |e: &ValidationError| collected.touched.iter().any(|t| within(&e.field, t) || within(t, &e.field));
        errors.extend(validate(scenario).into_iter().filter(|e| !stood_in(e)));
    }
    for e in errors.iter_mut().filter(|e| e.origin.is_none()) {
        let key = |a: &str| a.split_once('=').map_or("", |(key, _)| key.trim()).to_string();
        if let Some(assignment) = applied.iter().find(|a| within(&e.field, &key(a))) {
            e.origin = Some(assignment.to_string());
        }
    }
    match collected.scenario {
        Some(scenario) if errors.is_empty() => Ok(scenario),
        _ => Err(ScenarioError::Invalid { path: path.to_path_buf(), errors }),
    }
}
