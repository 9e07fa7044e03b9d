//! Errors of loading a scenario, each naming the file, the field and the value.

use std::path::PathBuf;

/// One rule a scenario breaks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field} = {value}: {rule}")]
pub struct ValidationError {
    /// Dotted path of the field, e.g. `flocking.h_alpha`.
    pub field: String,
    /// The offending value as written.
    pub value: String,
    /// What it must be.
    pub rule: String,
}

impl ValidationError {
    /// An error for `field` holding `value`, which must satisfy `rule`.
    pub fn new(field: impl Into<String>, value: impl ToString, rule: impl Into<String>) -> Self {
        Self { field: field.into(), value: value.to_string(), rule: rule.into() }
    }
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read. The I/O error is the source, printed after this message by
    /// `{:#}` (not written here too, or it would appear twice).
    #[error("{}: cannot read", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML does not parse or does not fit the schema (unknown field, wrong type, ...).
    #[error("{}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, which names the field and shows the line.
        message: String,
    },
    /// A `--set key=value` override is malformed or names no field.
    #[error("{}: --set {assignment}: {reason}", path.display())]
    Override {
        /// The scenario file the override applies to.
        path: PathBuf,
        /// The `key=value` as given.
        assignment: String,
        /// What is wrong.
        reason: String,
    },
    /// Values break the rules of the schema.
    #[error("{}: {}", path.display(), errors.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("; "))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Every broken rule.
        errors: Vec<ValidationError>,
    },
    /// The initial-state CSV is unreadable or malformed.
    #[error("{}: line {line}: {message}", path.display())]
    InitialState {
        /// The CSV file.
        path: PathBuf,
        /// 1-based line number (0: the whole file).
        line: usize,
        /// What is wrong, naming the column and value.
        message: String,
    },
}
