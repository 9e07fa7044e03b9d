//! `flock study table1`: the paper's Table 1 (Section 5.2.1). Case 1 with SGGP and with random
//! selection (RS) on the same random initial states; `D_tt`, `t_T`, `t_F` of each group
//! ([`super::split_metrics`]), their means, and the paper's combined figures
//! `Σ max(t_T, t_F)` and `Σ D_tt` with the ratios SGGP/RS. Writes `table1.csv`, `table1.md`.

use super::split_metrics::{GroupFigures, SplitRecorder};
use crate::cli::Table1Args;
use anyhow::Context;
use flock_model::scenario::{load_in_process, Scenario};
use flock_proto::TargetId;
use std::fmt::Write as _;
use std::path::Path;

const METHODS: [&str; 2] = ["sggp", "rs"];

/// One group of one run.
#[derive(Debug, Clone)]
struct Row {
    run: u64,
    seed: u64,
    method: &'static str,
    figures: GroupFigures,
    violations: usize,
}

/// Runs the study.
pub fn run(args: Table1Args) -> anyhow::Result<()> {
    let path = crate::installed::scenario_or_shipped(&args.scenario, "scenarios/case1-split.toml")?;
    let base = load_in_process(&path, &args.options.overrides)?;
    super::first_split(&base, &path)?;
    let out = super::study_directory(args.options.out.as_deref(), "table1-study", args.options.force)?;
    let jobs: Vec<(&'static str, u64)> = (0..args.runs).flat_map(|r| METHODS.iter().map(move |&m| (m, r))).collect();
    let progress = super::progress::StudyProgress::new(jobs.len(), args.options.quiet);
    let results = super::parallel(&jobs, args.options.jobs, |&(method, run)| {
        let rows = run_one(&path, &args.options.overrides, &base, method, run);
        if let Ok(rows) = &rows {
            let groups: Vec<String> = rows
                .iter()
                .map(|r| {
                    let f = &r.figures;
                    format!(
                        "group {}: size {}, D_tt {:.0}, t_T {}, t_F {}",
                        f.target,
                        f.size,
                        f.travelled,
                        super::progress::shown(f.tracking_time, 3),
                        super::progress::shown(f.formation_time, 3)
                    )
                })
                .collect();
            progress.finished(format_args!("run {run:2} {method:4}: {}", groups.join("; ")));
        }
        rows
    });
    let mut rows = Vec::new();
    for result in results {
        rows.extend(result?);
    }
    write_csv(&out.join("table1.csv"), &rows)?;
    let table = markdown(&rows, &base, args.runs);
    std::fs::write(out.join("table1.md"), &table).context("writing table1.md")?;
    println!("{table}");
    println!("study directory: {}", out.display());
    Ok(())
}

fn run_one(
    path: &Path,
    overrides: &[String],
    base: &Scenario,
    method: &'static str,
    run: u64,
) -> anyhow::Result<Vec<Row>> {
    let mut overrides = overrides.to_vec();
    overrides.push(format!("partition={method}"));
    overrides.push(format!("seed={}", base.seed + run));
    let scenario = load_in_process(path, &overrides)?;
    let split = super::first_split(&scenario, path)?;
    let mut recorder = SplitRecorder::new(split, scenario.dt);
    let summary = flock_sim::run(&scenario, &mut recorder, &mut |_| {})?;
    let (theta_t, theta_f) = (scenario.metrics.tracking_threshold, scenario.metrics.formation_variance_threshold);
    let mut groups: Vec<TargetId> = scenario.targets.iter().map(|t| t.id).collect();
    groups.sort_unstable();
    Ok(groups
        .into_iter()
        .map(|g| Row {
            run,
            seed: scenario.seed,
            method,
            figures: recorder.figures(g, theta_t, theta_f),
            violations: summary.invariant_violations.len(),
        })
        .collect())
}

fn cell(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v}"))
}

fn write_csv(path: &Path, rows: &[Row]) -> anyhow::Result<()> {
    let mut text = String::from("run,seed,method,group,size,d_tt,t_t,t_f,max_t_t_t_f,invariant_violations\n");
    for r in rows {
        let f = &r.figures;
        let _ = writeln!(
            text,
            "{},{},{},{},{},{},{},{},{},{}",
            r.run,
            r.seed,
            r.method,
            f.target,
            f.size,
            f.travelled,
            cell(f.tracking_time),
            cell(f.formation_time),
            cell(worst(f)),
            r.violations
        );
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// `max(t_T, t_F)`, `None` if either never happened.
fn worst(f: &GroupFigures) -> Option<f64> {
    Some(f.tracking_time?.max(f.formation_time?))
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let v: Vec<f64> = values.collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn markdown(rows: &[Row], base: &Scenario, runs: u64) -> String {
    let mut groups: Vec<TargetId> = rows.iter().map(|r| r.figures.target).collect();
    groups.sort_unstable();
    groups.dedup();
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Table 1 over {runs} runs of `{}` (seeds {}–{}), Θ_T = {}, Θ_F = {}; means over the runs in which the event happened.\n",
        base.name,
        base.seed,
        base.seed + runs.saturating_sub(1),
        base.metrics.tracking_threshold,
        base.metrics.formation_variance_threshold
    );
    let _ =
        writeln!(t, "| method | group | D_tt (units) | t_T (s) | t_F (s) | runs never tracked | runs never formed |");
    let _ = writeln!(t, "| --- | --- | --- | --- | --- | --- | --- |");
    let mut combined = Vec::new();
    for method in ["rs", "sggp"] {
        let mut sum_worst = 0.0;
        let mut sum_distance = 0.0;
        for &g in &groups {
            let of: Vec<&GroupFigures> =
                rows.iter().filter(|r| r.method == method && r.figures.target == g).map(|r| &r.figures).collect();
            let d = mean(of.iter().map(|f| f.travelled));
            let tt = mean(of.iter().filter_map(|f| f.tracking_time));
            let tf = mean(of.iter().filter_map(|f| f.formation_time));
            let never_t = of.iter().filter(|f| f.tracking_time.is_none()).count();
            let never_f = of.iter().filter(|f| f.formation_time.is_none()).count();
            let _ = writeln!(
                t,
                "| {} | G{g} | {:.1} | {:.3} | {:.3} | {never_t} | {never_f} |",
                method.to_uppercase(),
                d.unwrap_or(f64::NAN),
                tt.unwrap_or(f64::NAN),
                tf.unwrap_or(f64::NAN)
            );
            sum_worst += tt.unwrap_or(f64::NAN).max(tf.unwrap_or(f64::NAN));
            sum_distance += d.unwrap_or(f64::NAN);
        }
        combined.push((method, sum_worst, sum_distance));
    }
    let _ = writeln!(t, "\n| method | Σ max(t_T, t_F) (s) | Σ D_tt (units) |\n| --- | --- | --- |");
    for (method, w, d) in &combined {
        let _ = writeln!(t, "| {} | {w:.3} | {d:.1} |", method.to_uppercase());
    }
    if let [(_, rs_w, rs_d), (_, sg_w, sg_d)] = combined.as_slice() {
        let _ = writeln!(
            t,
            "\nSGGP/RS: Σ max(t_T, t_F) {:.3} ({:.1} % lower), Σ D_tt {:.3} ({:.1} % shorter). The paper: 49.28 % and 7 %.",
            sg_w / rs_w,
            100.0 * (1.0 - sg_w / rs_w),
            sg_d / rs_d,
            100.0 * (1.0 - sg_d / rs_d)
        );
    }
    let first = groups.first().copied();
    let violations: usize = rows.iter().filter(|r| Some(r.figures.target) == first).map(|r| r.violations).sum();
    let _ = writeln!(t, "\nInvariant violations over all runs: {violations}.");
    t
}
