//! `flock study ipc`: the speed of the runtimes side by side. For each number of sensors it
//! runs the free-space scenario (its box scaled to keep the density of 120 sensors in 90 × 90)
//! with `flock sim` and with `flock run` under each wait strategy, and writes `ipc.csv` and
//! `ipc.md`: ticks per second, CPU cores busy, start-up time, sensor memory, deadline misses.

use crate::cli::IpcStudyArgs;
use anyhow::Context;
use flock_sim::RunSummary;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// One measured run.
#[derive(Debug, Clone)]
struct Measured {
    sensors: usize,
    runtime: String,
    wait: String,
    pace: String,
    repeat: usize,
    ticks_per_second: f64,
    cpu_cores_busy: Option<f64>,
    launch_to_first_round_seconds: Option<f64>,
    launch_wall_seconds: Option<f64>,
    agent_peak_rss_kb_max: Option<f64>,
    deadline_misses: Option<f64>,
}

const COLUMNS: [&str; 11] = [
    "sensors",
    "runtime",
    "wait",
    "pace",
    "repeat",
    "ticks_per_second",
    "cpu_cores_busy",
    "launch_to_first_round_seconds",
    "launch_wall_seconds",
    "agent_peak_rss_kb_max",
    "deadline_misses",
];

/// Runs the study and prints where its table is.
pub fn run(args: IpcStudyArgs) -> anyhow::Result<()> {
    let out = super::study_directory(args.out.as_deref(), "ipc-study")?;
    let flock = std::env::current_exe().context("locating the flock executable")?;
    let mut rows = Vec::new();
    for &n in &args.sensors {
        let side = 90.0 * (n as f64 / 120.0).sqrt();
        let sets = vec![
            format!("sensors.count={n}"),
            format!("sensors.random_box.max=[{side:.3}, {side:.3}]"),
            format!("duration={}", args.duration),
        ];
        for repeat in 0..args.repeats {
            let dir = out.join(format!("sim-n{n}-{repeat}"));
            let summary = launch(&flock, "sim", &args.scenario, &sets, &[], &dir)?;
            rows.push(measured(n, "in-process", "-", "lockstep", repeat, &summary));
            for wait in args.waits.iter().map(|w| w.name()) {
                for pace in args.paces.iter().map(|p| p.name()) {
                    let dir = out.join(format!("run-n{n}-{wait}-{pace}-{repeat}"));
                    let extra = ["--wait".to_string(), wait.to_string(), "--pace".to_string(), pace.to_string()];
                    let summary = launch(&flock, "run", &args.scenario, &sets, &extra, &dir)?;
                    let row = measured(n, "multi-process", wait, pace, repeat, &summary);
                    if !args.quiet {
                        eprintln!(
                            "n = {n:4} {wait:15} {pace:8}: {:7.1} ticks/s, {:.2} cores busy",
                            row.ticks_per_second,
                            row.cpu_cores_busy.unwrap_or(0.0)
                        );
                    }
                    rows.push(row);
                }
            }
            if !args.keep_runs {
                for entry in std::fs::read_dir(&out)?.flatten() {
                    if entry.path().is_dir() {
                        std::fs::remove_dir_all(entry.path())?;
                    }
                }
            }
        }
    }
    write_csv(&out.join("ipc.csv"), &rows)?;
    let table = markdown(&rows);
    std::fs::write(out.join("ipc.md"), &table)?;
    if !args.quiet {
        println!("{table}");
        println!("study directory: {}", out.display());
    }
    Ok(())
}

/// Runs `flock <command>` on the scenario and returns its summary.
fn launch(
    flock: &Path,
    command: &str,
    scenario: &Path,
    sets: &[String],
    extra: &[String],
    dir: &Path,
) -> anyhow::Result<RunSummary> {
    let mut cmd = Command::new(flock);
    cmd.arg(command).arg(scenario).arg("--quiet").arg("--record-every").arg("10").arg("--out").arg(dir);
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    cmd.args(extra);
    let output = cmd.output().with_context(|| format!("starting flock {command}"))?;
    anyhow::ensure!(
        output.status.success(),
        "flock {command} {} failed ({}): {}",
        extra.join(" "),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

fn measured(n: usize, runtime: &str, wait: &str, pace: &str, repeat: usize, s: &RunSummary) -> Measured {
    let mp = s.multi_process.as_ref();
    let launch = mp.and_then(|m| m.launch.as_ref());
    Measured {
        sensors: n,
        runtime: runtime.to_string(),
        wait: wait.to_string(),
        pace: pace.to_string(),
        repeat,
        ticks_per_second: s.ticks_per_second,
        cpu_cores_busy: launch.map(|l| l.cpu_cores_busy),
        launch_to_first_round_seconds: mp.and_then(|m| m.launch_to_first_round_seconds),
        launch_wall_seconds: launch.map(|l| l.launch_wall_seconds),
        agent_peak_rss_kb_max: launch.map(|l| l.agents.peak_rss_kb_max as f64),
        deadline_misses: mp.map(|m| m.deadline_misses_total as f64),
    }
}

fn cell(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x:.3}"))
}

fn write_csv(path: &Path, rows: &[Measured]) -> anyhow::Result<()> {
    let mut text = COLUMNS.join(",") + "\n";
    for r in rows {
        let cells = [
            r.sensors.to_string(),
            r.runtime.clone(),
            r.wait.clone(),
            r.pace.clone(),
            r.repeat.to_string(),
            format!("{:.3}", r.ticks_per_second),
            cell(r.cpu_cores_busy),
            cell(r.launch_to_first_round_seconds),
            cell(r.launch_wall_seconds),
            cell(r.agent_peak_rss_kb_max),
            cell(r.deadline_misses),
        ];
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Ranges over the repeats: `min–max`.
fn range(values: impl Iterator<Item = f64>, digits: usize) -> String {
    let v: Vec<f64> = values.collect();
    if v.is_empty() {
        return "–".into();
    }
    let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    if (hi - lo).abs() < 10f64.powi(-(digits as i32)) {
        format!("{lo:.digits$}")
    } else {
        format!("{lo:.digits$}–{hi:.digits$}")
    }
}

fn markdown(rows: &[Measured]) -> String {
    let mut t = String::from(
        "| sensors | runtime | wait | pace | ticks/s | CPU cores busy | launch to round 0 (s) | launch to end (s) | sensor peak RSS (MB) | deadline misses |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut keys: Vec<(usize, String, String, String)> = Vec::new();
    for r in rows {
        let key = (r.sensors, r.runtime.clone(), r.wait.clone(), r.pace.clone());
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    for key in keys {
        let same: Vec<&Measured> = rows
            .iter()
            .filter(|r| (r.sensors, &r.runtime, &r.wait, &r.pace) == (key.0, &key.1, &key.2, &key.3))
            .collect();
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            key.0,
            key.1,
            key.2,
            key.3,
            range(same.iter().map(|r| r.ticks_per_second), 0),
            range(same.iter().filter_map(|r| r.cpu_cores_busy), 2),
            range(same.iter().filter_map(|r| r.launch_to_first_round_seconds), 2),
            range(same.iter().filter_map(|r| r.launch_wall_seconds), 2),
            range(same.iter().filter_map(|r| r.agent_peak_rss_kb_max.map(|k| k / 1024.0)), 1),
            range(same.iter().filter_map(|r| r.deadline_misses), 0),
        );
    }
    t.push_str(&format!(
        "\n{} runs; ranges are min–max over the repeats. Every number comes from the runs' summary.json.\n",
        rows.len()
    ));
    t
}
