//! `--set key=value`: dotted paths into the scenario's TOML table.

/// Sets `key` (dotted, array elements by index: `targets.0.appear`) to `value`, read as a TOML
/// value (`3.5`, `true`, `[1, 2]`) or else as a plain string (`controller=regular`). The
/// result is checked like the file itself, so a misspelt key is reported as an unknown field.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), String> {
    let (key, raw) = assignment.split_once('=').ok_or_else(|| "expected key=value".to_string())?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(format!("malformed key `{key}`"));
    }
    let segments: Vec<&str> = key.split('.').collect();
    let mut root = toml::Value::Table(std::mem::take(table));
    let result = set(&mut root, &segments, parse_value(raw.trim()), key);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    result
}

fn set(node: &mut toml::Value, path: &[&str], value: toml::Value, key: &str) -> Result<(), String> {
    let Some((segment, rest)) = path.split_first() else {
        *node = value;
        return Ok(());
    };
    let child = match node {
        toml::Value::Table(t) if rest.is_empty() => {
            t.insert(segment.to_string(), value);
            return Ok(());
        }
        toml::Value::Table(t) => t.entry(segment.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new())),
        toml::Value::Array(items) => {
            let index: usize = segment.parse().map_err(|_| format!("`{key}`: `{segment}` is not an array index"))?;
            let len = items.len();
            items.get_mut(index).ok_or_else(|| format!("`{key}`: index {index} out of range (length {len})"))?
        }
        _ => return Err(format!("`{key}`: `{segment}` goes into a value, not a table or array")),
    };
    set(child, rest, value, key)
}

fn parse_value(raw: &str) -> toml::Value {
    let wrapped = format!("v = {raw}");
    match wrapped.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> toml::Table {
        "controller = \"adaptive\"\n[flocking]\nd = 7.0\n[[targets]]\nid = 0\n".parse().expect("valid")
    }

    #[test]
    fn sets_strings_numbers_and_array_elements() {
        let mut t = table();
        apply_override(&mut t, "controller=regular").expect("ok");
        apply_override(&mut t, "flocking.d=7.5").expect("ok");
        apply_override(&mut t, "targets.0.appear=1.26").expect("ok");
        assert_eq!(t["controller"].as_str(), Some("regular"));
        assert_eq!(t["flocking"]["d"].as_float(), Some(7.5));
        assert_eq!(t["targets"][0]["appear"].as_float(), Some(1.26));
    }

    #[test]
    fn rejects_malformed_assignments() {
        let mut t = table();
        assert!(apply_override(&mut t, "no-equals").is_err());
        assert!(apply_override(&mut t, "flocking..d=1").is_err());
        assert!(apply_override(&mut t, "targets.5.appear=1").is_err());
        assert!(apply_override(&mut t, "controller.x=1").is_err());
    }
}
