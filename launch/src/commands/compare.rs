//! `flock compare RUN_A RUN_B`: two run directories' key figures side by side, and whether
//! their recorded files are identical (the test of the two runtimes, of a resumed run, of a
//! change that should not change results).

use crate::cli::CompareArgs;
use crate::commands::BadInput;
use flock_sim::RunSummary;
use serde::Serialize;
use std::io::BufRead;
use std::path::Path;

/// The files whose bytes say whether two runs are the same run.
const RECORDED: [&str; 4] = ["trajectory.csv", "metrics.csv", "traffic.csv", "events.jsonl"];

/// One row of the comparison: a figure of each run.
#[derive(Debug, Serialize)]
struct Figure {
    name: &'static str,
    a: String,
    b: String,
}

/// How one recorded file of the two runs compares.
#[derive(Debug, Serialize)]
struct FileComparison {
    file: &'static str,
    identical: bool,
    /// The first line that differs (1-based), if any.
    first_difference: Option<usize>,
}

/// The whole comparison, as `--json` prints it.
#[derive(Debug, Serialize)]
struct Comparison {
    a: String,
    b: String,
    identical: bool,
    files: Vec<FileComparison>,
    figures: Vec<Figure>,
}

/// Compares the runs and prints the comparison.
pub fn run(args: CompareArgs) -> anyhow::Result<()> {
    let (a, b) = (summary(&args.a)?, summary(&args.b)?);
    let files =
        RECORDED.iter().map(|&file| compare_file(&args.a, &args.b, file)).collect::<anyhow::Result<Vec<_>>>()?;
    let comparison = Comparison {
        a: args.a.display().to_string(),
        b: args.b.display().to_string(),
        identical: files.iter().all(|f| f.identical),
        files,
        figures: figures(&a, &b),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&comparison)?);
        return Ok(());
    }
    let width = comparison.figures.iter().map(|f| f.a.len()).max().unwrap_or(0);
    println!("{:34} {:width$}  B", "", "A");
    for f in &comparison.figures {
        let mark = if f.a == f.b { " " } else { "≠" };
        println!("{:34} {:width$}  {} {mark}", f.name, f.a, f.b);
    }
    println!("A: {}\nB: {}", comparison.a, comparison.b);
    for f in &comparison.files {
        match f.first_difference {
            None => println!("{}: identical", f.file),
            Some(line) => println!("{}: differ from line {line}", f.file),
        }
    }
    let verdict = match comparison.identical {
        true => "the runs are identical (same trajectory, metrics, traffic and events, byte for byte)",
        false => "the runs differ",
    };
    println!("{verdict}");
    Ok(())
}

/// The run's `summary.json`.
fn summary(dir: &Path) -> anyhow::Result<RunSummary> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        let why = match dir.join(flock_report::INCOMPLETE).is_file() {
            true => "the run did not finish (see its INCOMPLETE)".to_string(),
            false => format!("not a finished run directory ({e})"),
        };
        BadInput(format!("{}: {why}", path.display()))
    })?;
    serde_json::from_str(&text).map_err(|e| BadInput(format!("{}: not a run's summary: {e}", path.display())).into())
}

/// Whether `file` of both runs holds the same bytes, and where they first differ.
fn compare_file(a: &Path, b: &Path, file: &'static str) -> anyhow::Result<FileComparison> {
    let open = |dir: &Path| {
        std::fs::File::open(dir.join(file))
            .map(std::io::BufReader::new)
            .map_err(|e| BadInput(format!("{}: {e}", dir.join(file).display())))
    };
    let (mut lines_a, mut lines_b) = (open(a)?.lines(), open(b)?.lines());
    for number in 1.. {
        match (lines_a.next().transpose()?, lines_b.next().transpose()?) {
            (None, None) => break,
            (x, y) if x == y => {}
            _ => return Ok(FileComparison { file, identical: false, first_difference: Some(number) }),
        }
    }
    Ok(FileComparison { file, identical: true, first_difference: None })
}

/// The key figures of both summaries, in the order a reader looks for them.
fn figures(a: &RunSummary, b: &RunSummary) -> Vec<Figure> {
    let rows: Vec<Row> = vec![
        ("scenario", |s| s.run.scenario.clone()),
        ("runtime", |s| s.run.runtime.clone()),
        ("sensors", |s| s.run.sensors.to_string()),
        ("ticks", |s| (s.run.steps + 1).to_string()),
        ("seed", |s| s.run.seed.to_string()),
        ("controller", |s| s.run.controller.clone()),
        ("completed", |s| s.completed.to_string()),
        ("formation time (s)", |s| opt(s.formation_time)),
        ("min C after formation", |s| opt(s.min_connectivity_after_formation)),
        ("final C (whole network)", |s| format!("{:.4}", s.final_connectivity)),
        ("final components", |s| s.final_components.to_string()),
        ("groups (target: size, connected)", groups),
        ("final tracking error (largest)", |s| opt(s.final_tracking_error)),
        ("min pair distance", |s| opt(s.min_pair_distance)),
        ("min obstacle clearance", |s| opt(s.min_obstacle_clearance)),
        ("final mean neighbour distance", |s| opt(s.final_mean_neighbour_distance)),
        ("splits, merges", |s| format!("{}, {}", s.splits.len(), s.merges.len())),
        ("invariant violations", |s| s.invariant_violations.len().to_string()),
        ("deaths", |s| s.deaths.len().to_string()),
        ("messages", |s| s.messages_total.to_string()),
        ("bytes", |s| s.bytes_total.to_string()),
        ("wall time (s)", |s| format!("{:.2}", s.wall_seconds)),
        ("ticks/s", |s| format!("{:.0}", s.ticks_per_second)),
    ];
    rows.into_iter().map(|(name, f)| Figure { name, a: f(a), b: f(b) }).collect()
}

/// A row of the comparison: its name and how to read it off a summary.
type Row = (&'static str, fn(&RunSummary) -> String);

/// An optional figure to 4 decimals, `-` for none.
fn opt(x: Option<f64>) -> String {
    x.map_or("-".to_string(), |x| format!("{x:.4}"))
}

/// `1: 60 yes, 2: 60 yes`.
fn groups(s: &RunSummary) -> String {
    let each: Vec<String> = s
        .groups
        .iter()
        .map(|g| format!("{}: {} {}", g.target, g.size, if g.connected { "yes" } else { "no" }))
        .collect();
    each.join(", ")
}
