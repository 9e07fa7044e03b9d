//! Errors of loading a scenario, each naming the file, the field and the value.

use std::path::PathBuf;

/// One rule a scenario breaks, or one field that does not fit the schema.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidationError {
    /// Dotted path of the field, e.g. `flocking.h_alpha` or `targets[0].appear` (empty for a
    /// malformed `--set` that names none).
    pub field: String,
    /// The offending value as written (empty for a missing field).
    pub value: String,
    /// What it must be.
    pub rule: String,
    /// The `--set key=value` the value came from (`None`: from the file).
    pub origin: Option<String>,
}

impl ValidationError {
    /// An error for `field` holding `value`, which must satisfy `rule`.
    pub fn new(field: impl Into<String>, value: impl ToString, rule: impl Into<String>) -> Self {
        Self { field: field.into(), value: value.to_string(), rule: rule.into(), origin: None }
    }
}

impl std::fmt::Display for ValidationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}", self.rule)
        } else if self.value.is_empty() {
            write!(f, "{}: {}", self.field, self.rule)
        } else {
            write!(f, "{} = {}: {}", self.field, self.value, self.rule)
        }
    }
}

impl std::error::Error for ValidationError {}

/// Every error of `errors`, one per line, each naming where its value came from: the file
/// `path`, or a `--set` on it.
fn lines(path: &std::path::Path, errors: &[ValidationError]) -> String {
    let line = |e: &ValidationError| match &e.origin {
        None => format!("{}: {e}", path.display()),
        Some(assignment) => format!("--set {assignment} (on {}): {e}", path.display()),
    };
    errors.iter().map(line).collect::<Vec<_>>().join("\n")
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
    /// The file is not TOML (a syntax error: nothing after it can be read).
    #[error("{}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, which shows the line.
        message: String,
    },
    /// Fields that do not fit the schema (unknown field, wrong type, unknown value), values
    /// that break its rules and malformed `--set` overrides: all of them, one per line.
    #[error("{}", lines(path, errors))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Every error, in the order found.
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
