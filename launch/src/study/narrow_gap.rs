//! `flock study narrow-gap`: the regular law (20) and the adaptive law (32) on the same random
//! initial states (paper section 5.1, Figs. 6–9). Writes `narrow-gap.csv`, `narrow-gap.md`,
//! the Fig. 9 averages, and full run directories of trial 0 for both laws.

use super::progress::shown;
use crate::cli::NarrowGapArgs;
use anyhow::Context;
use flock_core::obstacles_passed::sensors_past;
use flock_model::scenario::{load_in_process, Scenario};
use flock_report::figures::{draw_series_figure, LabelledSeries, SeriesPoint};
use flock_report::{create_run_directory, RunRecorder, SeriesCollector};
use flock_sim::RunSummary;
use std::fmt::Write as _;
use std::path::Path;

/// A regrown network's mean neighbour distance lies within this fraction of `d`.
const REGROWTH_TOLERANCE: f64 = 0.05;

/// One row of `narrow-gap.csv`: the run's summary plus the study's own columns.
#[derive(Debug, Clone)]
struct TrialRow {
    trial: u64,
    summary: RunSummary,
    sensors_past_obstacles: usize,
    passed_gap: bool,
    kept_connectivity: bool,
    regrown: bool,
    entered_obstacle: bool,
}

const CONTROLLERS: [&str; 2] = ["regular", "adaptive"];

/// Runs the study: every trial of both laws, spread over `--jobs` threads; the outputs do not
/// depend on the number of threads.
pub fn run(args: NarrowGapArgs) -> anyhow::Result<()> {
    let path = crate::installed::scenario_or_shipped(&args.scenario, "scenarios/narrow-gap.toml")?;
    let base = load_in_process(&path, &args.options.overrides)?;
    let out = super::study_directory(args.options.out.as_deref(), "narrow-gap-study", args.options.force)?;
    let jobs: Vec<(&str, u64)> =
        CONTROLLERS.iter().flat_map(|&c| (0..args.trials).map(move |trial| (c, trial))).collect();
    let progress = super::progress::StudyProgress::new(jobs.len(), args.options.quiet);
    let results = super::parallel(&jobs, args.options.jobs, |&(controller, trial)| {
        let result = run_trial(&args, &path, &base, &out, controller, trial);
        if let Ok((row, _)) = &result {
            progress.finished(format_args!(
                "trial {trial:2} {controller:8}: passed the gap: {}, min C after formation {}, final tracking error {}, final mean distance {}",
                if row.passed_gap { "yes" } else { "no" },
                shown(row.summary.min_connectivity_after_formation, 3),
                shown(row.summary.final_tracking_error, 2),
                shown(row.summary.final_mean_neighbour_distance, 2)
            ));
        }
        result
    });
    anyhow::ensure!(results.len() == jobs.len(), "a trial did not run");
    let mut rows = Vec::new();
    let mut sums: Vec<Vec<Sums>> = vec![Vec::new(); CONTROLLERS.len()];
    for (result, (controller, _)) in results.into_iter().zip(&jobs) {
        let (row, series) = result?;
        let law = CONTROLLERS.iter().position(|c| c == controller).unwrap_or(0);
        accumulate(&mut sums[law], series.points());
        rows.push(row);
    }
    let averages: Vec<LabelledSeries> = CONTROLLERS
        .iter()
        .zip(&sums)
        .map(|(controller, sums)| LabelledSeries { label: label(controller), points: average(sums) })
        .collect();
    write_csv(&out.join("narrow-gap.csv"), &rows)?;
    let table = markdown(&rows, &base);
    std::fs::write(out.join("narrow-gap.md"), &table).context("writing narrow-gap.md")?;
    draw_series_figure(&out, "narrow-gap-averages", &format!("averages over {} trials", args.trials), &averages)
        .context("drawing the averages")?;
    println!("{table}");
    println!("study directory: {}", out.display());
    Ok(())
}

/// What one trial yields: its row and its time series.
type TrialResult = anyhow::Result<(TrialRow, SeriesCollector)>;

/// One trial of one law; trial 0 is written out as a full run directory.
fn run_trial(
    args: &NarrowGapArgs,
    path: &Path,
    base: &Scenario,
    out: &Path,
    controller: &str,
    trial: u64,
) -> TrialResult {
    let mut overrides = args.options.overrides.clone();
    overrides.push(format!("controller={controller}"));
    overrides.push(format!("seed={}", base.seed + trial));
    let scenario = load_in_process(path, &overrides)?;
    let (summary, series) = if trial == 0 {
        run_recorded(&scenario, &overrides, &out.join(format!("trial-0-{controller}")))?
    } else {
        run_in_memory(&scenario)?
    };
    Ok((trial_row(trial, &scenario, summary, &series), series))
}

fn label(controller: &str) -> String {
    match controller {
        "regular" => "regular (20)".into(),
        _ => "adaptive (32)".into(),
    }
}

fn run_recorded(
    scenario: &Scenario,
    overrides: &[String],
    dir: &Path,
) -> anyhow::Result<(RunSummary, SeriesCollector)> {
    let dir = create_run_directory(Some(dir), scenario, overrides, false)?;
    let mut recorder = RunRecorder::create(&dir, scenario, overrides)?;
    let summary = flock_sim::run(scenario, &mut recorder, &mut |_| {})?;
    let series = recorder.series().clone();
    recorder.finish(&summary)?;
    Ok((summary, series))
}

fn run_in_memory(scenario: &Scenario) -> anyhow::Result<(RunSummary, SeriesCollector)> {
    let mut collector = SeriesCollector::new(scenario.steps(), 4000);
    let summary = flock_sim::run(scenario, &mut collector, &mut |_| {})?;
    Ok((summary, collector))
}

fn trial_row(trial: u64, scenario: &Scenario, summary: RunSummary, series: &SeriesCollector) -> TrialRow {
    let direction = series.final_target_velocity().unwrap_or_else(|| flock_core::Vec2::new(1.0, 0.0));
    let past = sensors_past(series.final_positions(), &scenario.obstacles(), direction);
    let d = scenario.flocking.d;
    TrialRow {
        trial,
        sensors_past_obstacles: past,
        passed_gap: past == summary.run.sensors && summary.final_connectivity >= 1.0,
        kept_connectivity: summary.min_connectivity_after_formation == Some(1.0),
        regrown: summary.final_mean_neighbour_distance.is_some_and(|m| (m - d).abs() <= REGROWTH_TOLERANCE * d),
        entered_obstacle: summary.min_obstacle_clearance.is_some_and(|c| c < 0.0),
        summary,
    }
}

/// Per sample: the sums of the four series and how many runs had a finite value of each.
type Sums = (SeriesPoint, [f64; 4]);

fn values(p: &SeriesPoint) -> [f64; 4] {
    [p.connectivity, p.velocity_mismatch, p.tracking_error, p.mean_neighbour_distance]
}

fn accumulate(sums: &mut Vec<Sums>, points: &[SeriesPoint]) {
    for (k, p) in points.iter().enumerate() {
        if sums.len() <= k {
            let zero = SeriesPoint {
                t: p.t,
                connectivity: 0.0,
                velocity_mismatch: 0.0,
                tracking_error: 0.0,
                mean_neighbour_distance: 0.0,
            };
            sums.push((zero, [0.0; 4]));
        }
        let (sum, counts) = &mut sums[k];
        let mut total = values(sum);
        for (i, v) in values(p).into_iter().enumerate() {
            if v.is_finite() {
                total[i] += v;
                counts[i] += 1.0;
            }
        }
        [sum.connectivity, sum.velocity_mismatch, sum.tracking_error, sum.mean_neighbour_distance] = total;
    }
}

fn average(sums: &[Sums]) -> Vec<SeriesPoint> {
    let mean = |s: f64, n: f64| if n > 0.0 { s / n } else { f64::NAN };
    sums.iter()
        .map(|(s, n)| SeriesPoint {
            t: s.t,
            connectivity: mean(s.connectivity, n[0]),
            velocity_mismatch: mean(s.velocity_mismatch, n[1]),
            tracking_error: mean(s.tracking_error, n[2]),
            mean_neighbour_distance: mean(s.mean_neighbour_distance, n[3]),
        })
        .collect()
}

/// A column of `narrow-gap.csv`: its name and its cell in a row.
type Column = (&'static str, fn(&TrialRow) -> String);

/// A cell that is empty for `None`; floats read back as the same double.
fn optional(x: Option<f64>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// Every column, in order; the header and the rows both come from this one list.
fn columns() -> Vec<Column> {
    vec![
        ("trial", |r| r.trial.to_string()),
        ("controller", |r| r.summary.run.controller.to_string()),
        ("seed", |r| r.summary.run.seed.to_string()),
        ("sensors", |r| r.summary.run.sensors.to_string()),
        ("steps", |r| r.summary.run.steps.to_string()),
        ("dt", |r| r.summary.run.dt.to_string()),
        ("runtime", |r| r.summary.run.runtime.clone()),
        ("formation_time", |r| optional(r.summary.formation_time)),
        ("min_connectivity_after_formation", |r| optional(r.summary.min_connectivity_after_formation)),
        ("final_connectivity", |r| r.summary.final_connectivity.to_string()),
        ("final_components", |r| r.summary.final_components.to_string()),
        ("final_tracking_error", |r| optional(r.summary.final_tracking_error)),
        ("max_tracking_error_after_formation", |r| optional(r.summary.max_tracking_error_after_formation)),
        ("min_pair_distance", |r| optional(r.summary.min_pair_distance)),
        ("min_obstacle_clearance", |r| optional(r.summary.min_obstacle_clearance)),
        ("final_mean_neighbour_distance", |r| optional(r.summary.final_mean_neighbour_distance)),
        ("messages_beacon", |r| r.summary.messages_by_kind.get("beacon").copied().unwrap_or(0).to_string()),
        ("messages_total", |r| r.summary.messages_total.to_string()),
        ("bytes_total", |r| r.summary.bytes_total.to_string()),
        ("wall_seconds", |r| r.summary.wall_seconds.to_string()),
        ("stepping_seconds", |r| r.summary.stepping_seconds.to_string()),
        ("agent_steps_per_second", |r| r.summary.agent_steps_per_second.to_string()),
        ("sensors_past_obstacles", |r| r.sensors_past_obstacles.to_string()),
        ("passed_gap", |r| r.passed_gap.to_string()),
        ("kept_connectivity", |r| r.kept_connectivity.to_string()),
        ("regrown", |r| r.regrown.to_string()),
        ("entered_obstacle", |r| r.entered_obstacle.to_string()),
    ]
}

fn write_csv(path: &Path, rows: &[TrialRow]) -> anyhow::Result<()> {
    let columns = columns();
    let mut text = columns.iter().map(|(name, _)| *name).collect::<Vec<_>>().join(",");
    text.push('\n');
    for r in rows {
        let cells: Vec<String> = columns.iter().map(|(_, cell)| cell(r)).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

fn markdown(rows: &[TrialRow], base: &Scenario) -> String {
    let f = |x: Option<f64>| x.map(|v| format!("{v:.3}")).unwrap_or_else(|| "–".into());
    let mut md = String::from(
        "| trial | law | seed | formed at (s) | min C after formation | final C | final tracking error | max tracking error | min clearance | min pair distance | final mean distance | past obstacles | passed gap |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let s = &r.summary;
        let run = &s.run;
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.3} | {} | {} | {} | {} | {} | {}/{} | {} |",
            r.trial,
            run.controller,
            run.seed,
            f(s.formation_time),
            f(s.min_connectivity_after_formation),
            s.final_connectivity,
            f(s.final_tracking_error),
            f(s.max_tracking_error_after_formation),
            f(s.min_obstacle_clearance),
            f(s.min_pair_distance),
            f(s.final_mean_neighbour_distance),
            r.sensors_past_obstacles,
            run.sensors,
            if r.passed_gap { "yes" } else { "no" }
        );
    }
    let _ = writeln!(
        md,
        "\nd = {}; regrown: final mean neighbour distance within {:.0} % of d.\n",
        base.flocking.d,
        REGROWTH_TOLERANCE * 100.0
    );
    md.push_str("| law | trials | C = 1 after formation | passed gap | regrown | entered an obstacle | lost connectivity or stalled |\n|---|---|---|---|---|---|---|\n");
    for controller in CONTROLLERS {
        let of: Vec<&TrialRow> = rows.iter().filter(|r| r.summary.run.controller == controller).collect();
        let count = |p: &dyn Fn(&TrialRow) -> bool| of.iter().filter(|r| p(r)).count();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            label(controller),
            of.len(),
            count(&|r| r.kept_connectivity),
            count(&|r| r.passed_gap),
            count(&|r| r.regrown),
            count(&|r| r.entered_obstacle),
            count(&|r| !r.kept_connectivity || !r.passed_gap)
        );
    }
    md
}
