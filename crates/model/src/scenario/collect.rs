//! Every schema error of a scenario table at once (unknown fields, wrong types, unknown enum
//! values), not only serde's first: deserialize, note the error and the path of its field,
//! take the field out (or put a stand-in of a type that fits where the field is required),
//! and deserialize again.

use super::error::ValidationError;
use super::Scenario;

/// Most errors collected from one table (each costs one deserialization of the table).
const MOST_ERRORS: usize = 64;

/// What a pass over a table found.
pub struct Collected {
    /// The scenario, if the table deserializes once its faulty fields are taken out or stood in
    /// for (then it carries defaults and stand-ins there, and is only fit for further checks).
    pub scenario: Option<Scenario>,
    /// Every schema error, in the order found.
    pub errors: Vec<ValidationError>,
    /// The fields taken out or stood in for: a rule broken there is the stand-in's, not the file's.
    pub touched: Vec<String>,
}

/// Deserializes `table` as a [`Scenario`], collecting every schema error.
pub fn deserialize_all(mut table: toml::Table) -> Collected {
    let mut errors = Vec::new();
    let mut touched: Vec<String> = Vec::new();
    // Tables in which an enum tag was stood in for: the stand-in variant's own demands there
    // are not the file's errors.
    let mut muted: Vec<Vec<Segment>> = Vec::new();
    while errors.len() < MOST_ERRORS {
        let error = match first_error(&table) {
            Ok(scenario) => return Collected { scenario: Some(scenario), errors, touched },
            Err(error) => error,
        };
        let path = error.path;
        let shown = show_path(&path);
        let message = error.message;
        let muted_here = muted.iter().any(|m| path.starts_with(m));
        if !muted_here {
            errors.push(match message.strip_prefix("missing field `").and_then(|rest| rest.split('`').next()) {
                Some(name) => {
                    let field = show_path(&[path.clone(), vec![Segment::Key(name.to_string())]].concat());
                    ValidationError::new(field, "", "is required and missing")
                }
                None => {
                    let value = get(&table, &path).map_or_else(String::new, show_value);
                    ValidationError::new(shown.clone(), value, message.clone())
                }
            });
        }
        touched.push(shown);
        match repair(&mut table, &path, &message) {
            Repair::TakenOut => {}
            Repair::StoodIn(field) => {
                touched.push(show_path(&field));
                muted.push(field);
            }
            Repair::Stuck => break,
        }
        if message.starts_with("unknown variant") && path.len() > 1 {
            muted.push(path[..path.len() - 1].to_vec());
        }
    }
    Collected { scenario: None, errors, touched }
}

/// One step of a path into the table: a key or an index of an array.
#[derive(Debug, Clone, PartialEq)]
enum Segment {
    Key(String),
    Index(usize),
}

/// Serde's first error, with the path of its field.
struct FirstError {
    path: Vec<Segment>,
    message: String,
}

fn first_error(table: &toml::Table) -> Result<Scenario, FirstError> {
    serde_path_to_error::deserialize(toml::Value::Table(table.clone())).map_err(|e| {
        let path = e
            .path()
            .iter()
            .filter_map(|s| match s {
                serde_path_to_error::Segment::Map { key } => Some(Segment::Key(key.clone())),
                serde_path_to_error::Segment::Seq { index } => Some(Segment::Index(*index)),
                _ => None,
            })
            .collect();
        // toml adds `in `a.b.c`` on a line of its own: the path says it better.
        let message = e.into_inner().to_string();
        let message = message.split("\nin `").next().unwrap_or_default().trim().to_string();
        FirstError { path, message }
    })
}

/// How an error was got past.
enum Repair {
    /// The faulty field was taken out (its default applies).
    TakenOut,
    /// A stand-in was put at this field: what it lacks inside is not the file's error.
    StoodIn(Vec<Segment>),
    /// Nothing got past it.
    Stuck,
}

/// Gets past the error at `path`: takes the faulty field out, or (where the field is required,
/// or missing) puts in the first stand-in that deserializes there.
fn repair(table: &mut toml::Table, path: &[Segment], message: &str) -> Repair {
    let missing = message.strip_prefix("missing field `").and_then(|rest| rest.split('`').next());
    let (field, original) = match missing {
        Some(name) => ([path, &[Segment::Key(name.to_string())]].concat(), None),
        None => (path.to_vec(), Some(())),
    };
    let Some((Segment::Key(last), parent)) = field.split_last() else {
        // The faulty thing is an element of an array as a whole (e.g. an obstacle whose kind
        // tags it): taking it out would renumber the elements after it.
        return Repair::Stuck;
    };
    let original = match original {
        Some(()) => match get_mut_table(table, parent).and_then(|holder| holder.remove(last)) {
            Some(value) => Some(value),
            None => return Repair::Stuck,
        },
        None => None,
    };
    // Still an error at or inside the field (other than a field missing inside a stand-in
    // table, which the stand-in's own next repairs fill), or the field missing.
    let still_here = |table: &toml::Table| {
        first_error(table).is_err_and(|e| {
            (e.path.starts_with(&field) && !(e.path == field && e.message.starts_with("missing field")))
                || (e.path == parent && e.message == format!("missing field `{last}`"))
        })
    };
    if message.starts_with("unknown field") || !still_here(table) {
        return Repair::TakenOut;
    }
    for stand_in in stand_ins(message) {
        if let Some(holder) = get_mut_table(table, parent) {
            holder.insert(last.clone(), stand_in);
        }
        if !still_here(table) {
            return Repair::StoodIn(field);
        }
    }
    if let (Some(holder), Some(original)) = (get_mut_table(table, parent), original) {
        holder.insert(last.clone(), original);
    }
    Repair::Stuck
}

/// Values of every common type, and the first variant an unknown-variant message expects.
fn stand_ins(message: &str) -> Vec<toml::Value> {
    use toml::Value;
    let mut values = Vec::new();
    if let Some(expected) = message.split("expected").nth(1) {
        if let Some(variant) = expected.split('`').nth(1) {
            values.push(Value::String(variant.to_string()));
        }
    }
    values.extend([
        Value::Float(1.0),
        Value::Integer(1),
        Value::String(String::new()),
        Value::Boolean(false),
        Value::Array(Vec::new()),
        Value::Array(vec![Value::Float(0.0), Value::Float(0.0)]),
        Value::Table(toml::Table::new()),
    ]);
    values
}

fn get<'a>(table: &'a toml::Table, path: &[Segment]) -> Option<&'a toml::Value> {
    let (first, rest) = path.split_first()?;
    let Segment::Key(key) = first else { return None };
    let mut value = table.get(key)?;
    for segment in rest {
        value = match (segment, value) {
            (Segment::Key(k), toml::Value::Table(t)) => t.get(k)?,
            (Segment::Index(i), toml::Value::Array(a)) => a.get(*i)?,
            _ => return None,
        };
    }
    Some(value)
}

/// The table at `path` (the root for an empty path).
fn get_mut_table<'a>(table: &'a mut toml::Table, path: &[Segment]) -> Option<&'a mut toml::Table> {
    let Some((first, rest)) = path.split_first() else {
        return Some(table);
    };
    let Segment::Key(key) = first else { return None };
    let mut value = table.get_mut(key)?;
    for segment in rest {
        value = match (segment, value) {
            (Segment::Key(k), toml::Value::Table(t)) => t.get_mut(k)?,
            (Segment::Index(i), toml::Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    match value {
        toml::Value::Table(t) => Some(t),
        _ => None,
    }
}

/// `a.b[0].c`, as the rules of [`super::validate`] name fields.
fn show_path(path: &[Segment]) -> String {
    let mut text = String::new();
    for segment in path {
        match segment {
            Segment::Key(k) if text.is_empty() => text.push_str(k),
            Segment::Key(k) => {
                text.push('.');
                text.push_str(k);
            }
            Segment::Index(i) => text.push_str(&format!("[{i}]")),
        }
    }
    text
}

/// A value as a scenario file writes it (`"fast"`, `3.5`, `[1, 2]`).
fn show_value(value: &toml::Value) -> String {
    match value {
        toml::Value::Table(_) => "{…}".to_string(),
        other => other.to_string(),
    }
}

/// `targets.0.appear` (a `--set` key) as a field path `targets[0].appear`.
pub fn field_of_key(key: &str) -> String {
    let mut text = String::new();
    for segment in key.split('.') {
        match segment.parse::<usize>() {
            Ok(i) if !text.is_empty() => text.push_str(&format!("[{i}]")),
            _ if text.is_empty() => text.push_str(segment),
            _ => {
                text.push('.');
                text.push_str(segment);
            }
        }
    }
    text
}

/// Whether field `field` (as [`show_path`] writes it) is `key`'s field or lies inside it.
pub fn within(field: &str, key: &str) -> bool {
    let key = field_of_key(key);
    field == key || field.strip_prefix(&key).is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
}
