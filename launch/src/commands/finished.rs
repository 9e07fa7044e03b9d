//! What `flock sim` and `flock run` print on stdout when a run has finished: a few lines for a
//! person (`--json`: the summary alone, for scripts; `--quiet`: nothing).

use flock_sim::RunSummary;
use std::fmt::Write as _;
use std::path::Path;

/// How a finished run reports on stdout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Report {
    /// A short summary for a person, and where the rest is.
    Human,
    /// Only `summary.json`'s document.
    Json,
    /// Nothing.
    Quiet,
}

impl Report {
    /// From the `--quiet` and `--json` flags (clap makes them exclusive).
    pub fn of(quiet: bool, json: bool) -> Self {
        match (quiet, json) {
            (true, _) => Report::Quiet,
            (_, true) => Report::Json,
            _ => Report::Human,
        }
    }

    /// Whether a progress bar may be drawn (on stderr, if it is a terminal).
    pub fn shows_progress(self) -> bool {
        self == Report::Human
    }

    /// Prints the report of the run in `dir`.
    pub fn print(self, dir: &Path, summary: &RunSummary) -> anyhow::Result<()> {
        match self {
            Report::Human => print!("{}", human(dir, summary)),
            Report::Json => println!("{}", serde_json::to_string_pretty(summary)?),
            Report::Quiet => {}
        }
        Ok(())
    }
}

/// The run in a few lines: its speed, C(t), the passage of the obstacles, the groups, the
/// protocol's sessions and deaths, and where every file is.
pub fn human(dir: &Path, s: &RunSummary) -> String {
    let r = &s.run;
    let mut text = String::new();
    let simulated = r.steps as f64 * r.dt;
    let rate = match r.runtime.as_str() {
        "in-process" => format!("{} agent-steps/s", si(s.agent_steps_per_second)),
        _ => format!("{} sensor-ticks/s", si(s.ticks_per_second * r.sensors as f64)),
    };
    let _ = writeln!(
        text,
        "{}: {} sensors, {} ticks of {} s ({simulated:.2} s simulated) in {:.1} s: {:.0} ticks/s, {rate}",
        r.scenario, r.sensors, r.steps, r.dt, s.wall_seconds, s.ticks_per_second,
    );
    let formation = match (s.formation_time, s.min_connectivity_after_formation) {
        (Some(t), Some(c)) => format!("connected at {t:.3} s, then C(t) ≥ {c:.3}"),
        _ => "never connected (C(t) < 1 throughout)".to_string(),
    };
    let _ = writeln!(
        text,
        "  connectivity: {formation}; at the end C = {:.3} over {} {}",
        s.final_connectivity,
        s.final_components,
        if s.final_components == 1 { "component" } else { "components" }
    );
    if s.groups.len() > 1 {
        let _ = writeln!(text, "    (C counts the whole network; each group's own connectivity is below)");
    }
    if let Some(c) = s.min_obstacle_clearance {
        let entered = if c < 0.0 { "a sensor entered an obstacle" } else { "no sensor entered an obstacle" };
        let past = match s.sensors_past_obstacles {
            Some(k) if k == r.sensors => "every sensor passed them, ".to_string(),
            Some(k) => format!("{k} of {} sensors passed them, ", r.sensors),
            None => String::new(),
        };
        let _ = writeln!(text, "  obstacles: {past}{entered} (closest clearance {c:.2})");
    }
    for g in &s.groups {
        let tracking = g.tracking_error.map_or("target absent".to_string(), |e| format!("tracking error {e:.2}"));
        let dead = if g.alive < g.size { format!(" ({} dead)", g.size - g.alive) } else { String::new() };
        let connected = if g.connected { "connected" } else { "NOT connected" };
        let _ = writeln!(text, "  group of target {}: {} sensors{dead}, {connected}, {tracking}", g.target, g.size);
    }
    if !s.splits.is_empty() || !s.merges.is_empty() {
        let done =
            |sessions: &[flock_sim::SessionSummary]| sessions.iter().filter(|x| x.rounds_to_done.is_some()).count();
        let _ = writeln!(
            text,
            "  SGGP: {} of {} splits and {} of {} merges done",
            done(&s.splits),
            s.splits.len(),
            done(&s.merges),
            s.merges.len()
        );
    }
    if !s.invariant_violations.is_empty() || !s.deaths.is_empty() {
        let _ = writeln!(
            text,
            "  {} invariant violations, {} declared dead (crashes included)",
            s.invariant_violations.len(),
            super::plural(s.deaths.len(), "sensor")
        );
    }
    if let Some(mp) = &s.multi_process {
        if mp.deadline_misses_total > 0 {
            let _ = writeln!(text, "  {} controls missed their deadline ({} pace)", mp.deadline_misses_total, mp.pace);
        }
    }
    let _ = writeln!(text, "run directory: {}", dir.display());
    let _ = writeln!(text, "  every figure in summary.json; pictures in snapshots.png and replay.html");
    text
}

/// `1.24 M`, `17.5 k`, `950`.
fn si(x: f64) -> String {
    if x >= 1e6 {
        format!("{:.2} M", x / 1e6)
    } else if x >= 1e3 {
        format!("{:.1} k", x / 1e3)
    } else {
        format!("{x:.0}")
    }
}
