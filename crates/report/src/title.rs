//! The title of a run's figures and replay: the scenario, the choices that tell two runs of it
//! apart (law, partition method, seed) and every override given on the command line.

use flock_model::scenario::{spelled, Scenario};

/// `case1-split: adaptive law, partition rs, seed 1 (--set partition=rs)`.
pub fn figure_title(scenario: &Scenario, overrides: &[String]) -> String {
    let mut title = format!("{}: {} law", scenario.name, spelled(&scenario.controller));
    if scenario.targets.len() > 1 {
        title.push_str(&format!(", partition {}", spelled(&scenario.partition)));
    }
    title.push_str(&format!(", seed {}", scenario.seed));
    if !overrides.is_empty() {
        let given: Vec<String> = overrides.iter().map(|o| format!("--set {o}")).collect();
        title.push_str(&format!(" ({})", given.join(" ")));
    }
    title
}

/// The first lines of a run directory's `scenario.toml`: what it is, and the overrides it was
/// made with (already applied below them), one per line, for `flock plot` to title its figures.
pub fn scenario_header(overrides: &[String]) -> String {
    let mut text =
        String::from("# The scenario of this run with every default filled in: `flock sim` of this file repeats it.\n");
    for o in overrides {
        text.push_str(&format!("{OVERRIDE_LINE}{o}\n"));
    }
    text
}

/// How [`scenario_header`] starts the line of an override.
const OVERRIDE_LINE: &str = "# --set ";

/// The overrides named in the header of a run directory's `scenario.toml` text.
pub fn header_overrides(text: &str) -> Vec<String> {
    text.lines()
        .take_while(|l| l.starts_with('#'))
        .filter_map(|l| l.strip_prefix(OVERRIDE_LINE))
        .map(str::to_string)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_gives_back_its_overrides() {
        let overrides = vec!["partition=rs".to_string(), "seed=3".to_string(), "targets.0.appear=1.5".to_string()];
        let text = format!("{}name = \"x\"\n# --set not-this=1\n", scenario_header(&overrides));
        assert_eq!(header_overrides(&text), overrides);
        assert!(header_overrides("name = \"x\"\n").is_empty());
    }
}
