//! `flock study speed`: the speed of the runtimes side by side. For each n it scales the
//! scenario ([`super::scaled`]) and times, one run right after the other:
//! - `flock sim` on one thread and on every core;
//! - `flock run` under each wait strategy;
//! - the NumPy baseline (`baselines/numpy/flock.py`) on the same scenario under
//!   `sensing = "ideal"`;
//! - with `--baseline DIR`, the same runs with another build's binaries.
//!
//! It writes `speed.csv`, `speed.md` and `speed.png`/`.svg`: agent-steps/s (sensor-ticks/s
//! for `flock run`), CPU cores busy, start-up, and the peak resident memory of `flock sim`, of
//! the world process and of a sensor process.

use super::scaled::scaled;
use crate::cli::{SpeedStudyArgs, StudyRuntime};
use anyhow::Context;
use flock_model::scenario::load_in_process;
use flock_proto::Sensing;
use flock_report::figures::{draw_scaling_figure, ScalingLine, ScalingPanel};
use flock_sim::RunSummary;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One measured run.
#[derive(Debug, Clone)]
struct Measured {
    n: usize,
    /// `this` or `baseline`.
    build: &'static str,
    /// `in-process`, `multi-process` or `numpy`.
    runtime: &'static str,
    /// Threads of `flock sim`, the wait strategy of `flock run`, or `vectorised`.
    mode: String,
    repeat: usize,
    /// Sensor steps per second of the rounds alone (in process), or of the whole run
    /// (`ticks/s · n` for `flock run`, the sensor-ticks/s).
    agent_steps_per_second: f64,
    ticks_per_second: Option<f64>,
    cpu_cores_busy: Option<f64>,
    launch_to_first_round_seconds: Option<f64>,
    /// Peak resident memory of `flock sim`, or of the world process under `flock run` (kB).
    main_rss_kb: Option<f64>,
    /// The largest peak resident memory of a sensor process (kB).
    sensor_rss_kb: Option<f64>,
    deadline_misses: Option<f64>,
    /// Hosts of a `flock run` (1 on one machine).
    hosts: usize,
    /// Messages that crossed between hosts per round.
    crossings_per_round: Option<f64>,
}

const COLUMNS: [&str; 14] = [
    "n",
    "build",
    "runtime",
    "mode",
    "repeat",
    "agent_steps_per_second",
    "ticks_per_second",
    "cpu_cores_busy",
    "launch_to_first_round_seconds",
    "main_peak_rss_kb",
    "sensor_peak_rss_kb",
    "deadline_misses",
    "hosts",
    "crossings_per_round",
];

/// The binaries of one build.
struct Build {
    name: &'static str,
    flock: PathBuf,
    /// Whether its `flock sim` takes `--threads`.
    threads: bool,
}

/// Runs the study and prints where its table is.
pub fn run(args: SpeedStudyArgs) -> anyhow::Result<()> {
    let path = crate::installed::scenario_or_shipped(&args.scenario, "scenarios/speed.toml")?;
    let base = load_in_process(&path, &[])?;
    let mut builds = vec![Build {
        name: "this",
        flock: std::env::current_exe().context("locating the flock executable")?,
        threads: true,
    }];
    if let Some(dir) = &args.baseline {
        let flock = dir.join("flock");
        if !flock.is_file() {
            return Err(crate::commands::BadInput(format!("--baseline {}: no flock in it", dir.display())).into());
        }
        let help = Command::new(&flock).args(["sim", "--help"]).output().context("asking the baseline's flock sim")?;
        let threads = String::from_utf8_lossy(&help.stdout).contains("--threads");
        builds.push(Build { name: "baseline", flock, threads });
    }
    let out = super::study_directory(args.out.as_deref(), "speed-study", args.force)?;
    let cores = crate::commands::cores();
    let script = match args.python.as_str() {
        "none" => None,
        _ => Some(crate::installed::shipped("baselines/numpy/flock.py")?),
    };
    if args.hosts.contains(&0) {
        return Err(crate::commands::BadInput("--hosts: every number of hosts is at least 1".into()).into());
    }
    // The hosts simulated for each number of hosts above 1; they serve every run of it.
    let mut simulated = std::collections::BTreeMap::new();
    if args.runtime.contains(&StudyRuntime::MultiProcess) {
        for &k in args.hosts.iter().filter(|&&k| k > 1) {
            let hosts = super::simulated_hosts::SimulatedHosts::start(
                &builds[0].flock,
                k,
                &args.assign,
                &out.join(format!("hosts-{k}")),
            )?;
            simulated.insert(k, hosts);
        }
    }
    let per_build = |b: &Build| {
        let in_process = if b.threads && cores > 1 { 2 } else { 1 };
        let in_process = if args.runtime.contains(&StudyRuntime::InProcess) { in_process } else { 0 };
        let hosts = if b.name == "this" { args.hosts.len() } else { 1 };
        in_process + if args.runtime.contains(&StudyRuntime::MultiProcess) { args.waits.len() * hosts } else { 0 }
    };
    let per_repeat = builds.iter().map(per_build).sum::<usize>() + usize::from(args.python != "none");
    let progress = super::progress::StudyProgress::new(args.n.len() * args.repeats * per_repeat, args.quiet);
    let mut rows = Vec::new();
    for &n in &args.n {
        let mut scenario = scaled(&base, n, &out.join(format!("initial-n{n}.csv")))?;
        scenario.duration = args.duration;
        let file = out.join(format!("scenario-n{n}.toml"));
        flock_report::write_scenario(&file, &scenario).with_context(|| format!("writing {}", file.display()))?;
        for repeat in 0..args.repeats {
            for build in &builds {
                if args.runtime.contains(&StudyRuntime::InProcess) {
                    let mut threads = vec![1];
                    if build.threads && cores > 1 {
                        threads.push(cores);
                    }
                    for t in threads {
                        let dir = out.join(format!("sim-n{n}-{}-{t}-{repeat}", build.name));
                        let extra = if build.threads { vec!["--threads".to_string(), t.to_string()] } else { vec![] };
                        let summary = launch(&build.flock, "sim", &file, &extra, &dir, args.keep_runs)?;
                        let mode = if t == 1 { "1 thread".to_string() } else { format!("{t} threads") };
                        rows.push(measured(n, build.name, StudyRuntime::InProcess.name(), mode, repeat, &summary));
                        report(&progress, rows.last());
                    }
                }
                if args.runtime.contains(&StudyRuntime::MultiProcess) {
                    for wait in args.waits.iter().map(|w| w.name()) {
                        // One machine and the simulated hosts one right after the other.
                        let counts = if build.name == "this" { args.hosts.clone() } else { vec![1] };
                        for k in counts {
                            let dir = out.join(format!("run-n{n}-{}-{wait}-h{k}-{repeat}", build.name));
                            let mut extra = vec!["--wait".to_string(), wait.to_string()];
                            let mut mode = wait.to_string();
                            if let Some(hosts) = simulated.get(&k) {
                                extra.extend(["--hosts".to_string(), hosts.file.display().to_string()]);
                                mode = format!("{wait}, {k} hosts");
                            }
                            let summary = launch(&build.flock, "run", &file, &extra, &dir, args.keep_runs)?;
                            let runtime = StudyRuntime::MultiProcess.name();
                            rows.push(measured(n, build.name, runtime, mode, repeat, &summary));
                            report(&progress, rows.last());
                        }
                    }
                }
            }
            if let Some(script) = &script {
                let ideal = out.join(format!("scenario-n{n}-ideal.toml"));
                let mut paper = scenario.clone();
                paper.sensing = Sensing::Ideal;
                flock_report::write_scenario(&ideal, &paper).with_context(|| format!("writing {}", ideal.display()))?;
                if let Some(rate) = numpy(&args.python, script, &ideal, n, scenario.steps())? {
                    rows.push(Measured {
                        n,
                        build: "this",
                        runtime: "numpy",
                        mode: "vectorised".into(),
                        repeat,
                        agent_steps_per_second: rate,
                        ticks_per_second: Some(rate / n as f64),
                        cpu_cores_busy: None,
                        launch_to_first_round_seconds: None,
                        main_rss_kb: None,
                        sensor_rss_kb: None,
                        deadline_misses: None,
                        hosts: 1,
                        crossings_per_round: None,
                    });
                    report(&progress, rows.last());
                }
            }
        }
        // Written after every n, so a long study leaves its table so far.
        write_outputs(&out, &rows)?;
    }
    if !args.quiet {
        println!("{}", std::fs::read_to_string(out.join("speed.md")).unwrap_or_default());
        println!("study directory: {}", out.display());
    }
    Ok(())
}

fn report(progress: &super::progress::StudyProgress, row: Option<&Measured>) {
    if let Some(r) = row {
        progress.finished(format_args!(
            "n = {:6} {:8} {:13} {:16}: {:10.0} agent-steps/s{}",
            r.n,
            r.build,
            r.runtime,
            r.mode,
            r.agent_steps_per_second,
            r.cpu_cores_busy.map_or(String::new(), |c| format!(", {c:.2} cores busy"))
        ));
    }
}

/// Agent-steps per second of the NumPy baseline on `scenario` (at most 200 steps; none above
/// 3 000 sensors, whose n × n arrays would take gigabytes), or `None` without Python/NumPy.
fn numpy(python: &str, script: &Path, scenario: &Path, n: usize, steps: u64) -> anyhow::Result<Option<f64>> {
    if n > 3000 {
        return Ok(None);
    }
    let steps = steps.clamp(1, 200).to_string();
    let output = match Command::new(python).arg(script).arg(scenario).args(["--time", "--steps", &steps]).output() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("the NumPy baseline did not run ({python}: {e}); no NumPy rows");
            return Ok(None);
        }
    };
    if !output.status.success() {
        eprintln!("the NumPy baseline did not run: {}", String::from_utf8_lossy(&output.stderr).trim());
        return Ok(None);
    }
    let text = String::from_utf8_lossy(&output.stdout);
    Ok(Some(text.trim().parse().with_context(|| format!("the NumPy baseline printed {text:?}"))?))
}

/// Runs `flock <command>` on the scenario file (recording only tick 0) and returns its summary.
fn launch(
    flock: &Path,
    command: &str,
    scenario: &Path,
    extra: &[String],
    dir: &Path,
    keep: bool,
) -> anyhow::Result<RunSummary> {
    let mut cmd = Command::new(flock);
    cmd.arg(command).arg(scenario).args(["--quiet", "--record-every", "1000000", "--out"]).arg(dir).args(extra);
    let what = format!("{} {command} {}", flock.display(), extra.join(" "));
    let summary = super::run_for_summary(cmd, &what, dir, &[])?;
    if !keep {
        std::fs::remove_dir_all(dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    Ok(summary)
}

fn measured(
    n: usize,
    build: &'static str,
    runtime: &'static str,
    mode: String,
    repeat: usize,
    s: &RunSummary,
) -> Measured {
    let mp = s.multi_process.as_ref();
    let launch = mp.and_then(|m| m.launch.as_ref());
    let rate = match runtime {
        "in-process" => s.agent_steps_per_second,
        _ => s.ticks_per_second * n as f64,
    };
    Measured {
        n,
        build,
        runtime,
        mode,
        repeat,
        agent_steps_per_second: rate,
        ticks_per_second: Some(s.ticks_per_second),
        cpu_cores_busy: launch.map(|l| l.cpu_cores_busy),
        launch_to_first_round_seconds: mp.and_then(|m| m.launch_to_first_round_seconds),
        main_rss_kb: s.peak_rss_kb.map(|k| k as f64),
        sensor_rss_kb: launch.map(|l| l.agents.peak_rss_kb_max as f64),
        deadline_misses: mp.map(|m| m.deadline_misses_total as f64),
        hosts: launch.and_then(|l| l.hosts.as_ref()).map_or(1, |h| h.hosts.len()),
        crossings_per_round: (launch.and_then(|l| l.hosts.as_ref()))
            .map(|h| h.crossing_messages as f64 / (s.run.steps + 1) as f64),
    }
}

fn cell(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x:.3}"))
}

fn csv(rows: &[Measured]) -> String {
    let mut text = COLUMNS.join(",") + "\n";
    for r in rows {
        let cells = [
            r.n.to_string(),
            r.build.to_string(),
            r.runtime.to_string(),
            r.mode.clone(),
            r.repeat.to_string(),
            format!("{:.3}", r.agent_steps_per_second),
            cell(r.ticks_per_second),
            cell(r.cpu_cores_busy),
            cell(r.launch_to_first_round_seconds),
            cell(r.main_rss_kb),
            cell(r.sensor_rss_kb),
            cell(r.deadline_misses),
            r.hosts.to_string(),
            cell(r.crossings_per_round),
        ];
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    text
}

/// The median of the values (the lower middle of an even count); `None` if there are none.
fn median(mut v: Vec<f64>) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    (!v.is_empty()).then(|| v[(v.len() - 1) / 2])
}

/// The median of `f` over the rows of one n, build, runtime and mode.
fn of(
    rows: &[Measured],
    n: usize,
    build: &str,
    runtime: &str,
    mode: &str,
    f: fn(&Measured) -> Option<f64>,
) -> Option<f64> {
    median(
        rows.iter()
            .filter(|r| (r.n, r.build, r.runtime, r.mode.as_str()) == (n, build, runtime, mode))
            .filter_map(f)
            .collect(),
    )
}

fn rate(r: &Measured) -> Option<f64> {
    Some(r.agent_steps_per_second)
}

fn modes(rows: &[Measured]) -> Vec<(&'static str, String)> {
    let mut keys: Vec<(&'static str, String)> = Vec::new();
    for r in rows.iter().filter(|r| r.runtime != "numpy") {
        if !keys.contains(&(r.runtime, r.mode.clone())) {
            keys.push((r.runtime, r.mode.clone()));
        }
    }
    keys
}

fn ns(rows: &[Measured]) -> Vec<usize> {
    let mut ns: Vec<usize> = rows.iter().map(|r| r.n).collect();
    ns.dedup();
    ns
}

fn markdown(rows: &[Measured]) -> String {
    let fmt = |v: Option<f64>, digits: usize| v.map_or("–".to_string(), |x| format!("{x:.digits$}"));
    let mut t = String::from(
        "Agent-steps/s: sensor steps per second of the rounds (`flock sim`: `agent_steps_per_second`, the rounds without metrics and recording; `flock run`: `ticks_per_second` × n, the sensor-ticks/s of the whole run). Medians over the repeats.\n\n",
    );
    t.push_str("| n | runtime | mode | agent-steps/s | baseline build | ratio | × NumPy | CPU cores busy | launch to round 0 (s) | main RSS (MB) | sensor RSS (MB) |\n");
    t.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for n in ns(rows) {
        let numpy = of(rows, n, "this", "numpy", "vectorised", rate);
        for (runtime, mode) in modes(rows) {
            let this = of(rows, n, "this", runtime, &mode, rate);
            let Some(this) = this else { continue };
            let baseline = of(rows, n, "baseline", runtime, &mode, rate);
            let mb =
                |f: fn(&Measured) -> Option<f64>| fmt(of(rows, n, "this", runtime, &mode, f).map(|k| k / 1024.0), 1);
            let _ = writeln!(
                t,
                "| {n} | {runtime} | {mode} | {this:.0} | {} | {} | {} | {} | {} | {} | {} |",
                fmt(baseline, 0),
                fmt(baseline.map(|b| this / b), 2),
                fmt(numpy.map(|p| this / p), 1),
                fmt(of(rows, n, "this", runtime, &mode, |r| r.cpu_cores_busy), 2),
                fmt(of(rows, n, "this", runtime, &mode, |r| r.launch_to_first_round_seconds), 2),
                mb(|r| r.main_rss_kb),
                mb(|r| r.sensor_rss_kb),
            );
        }
        if let Some(p) = numpy {
            let _ =
                writeln!(t, "| {n} | NumPy baseline | vectorised, `sensing = \"ideal\"` | {p:.0} | | | 1.0 | | | | |");
        }
    }
    t.push_str(&across_hosts(rows));
    let _ = writeln!(
        t,
        "\n{} runs. Every figure comes from the runs' summary.json (NumPy: its own timing of its steps).",
        rows.len()
    );
    t
}

/// What crossing hosts costs: each `flock run` over k > 1 hosts against the same n and wait
/// strategy on one machine (medians over the repeats): milliseconds per round, the messages
/// that crossed per round, and the extra time per round over them.
fn across_hosts(rows: &[Measured]) -> String {
    let over: Vec<&Measured> = rows.iter().filter(|r| r.hosts > 1 && r.build == "this").collect();
    if over.is_empty() {
        return String::new();
    }
    let mut t = String::from("\nAcross hosts (simulated on this machine: each other host a `flock host` with its own iceoryx2 folder, its gateway on loopback TCP):\n\n");
    t.push_str("| n | wait | hosts | ms per round, 1 host | ms per round | ratio | crossings per round | extra µs per crossing |\n");
    t.push_str("| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    let mut seen = Vec::new();
    for r in over {
        if seen.contains(&(r.n, r.mode.clone())) {
            continue;
        }
        seen.push((r.n, r.mode.clone()));
        let wait = r.mode.split(',').next().unwrap_or_default();
        let ms = |mode: &str| of(rows, r.n, "this", "multi-process", mode, |m| m.ticks_per_second.map(|t| 1e3 / t));
        let (Some(one), Some(many)) = (ms(wait), ms(&r.mode)) else { continue };
        let crossings = of(rows, r.n, "this", "multi-process", &r.mode, |m| m.crossings_per_round).unwrap_or(0.0);
        let per = if crossings > 0.0 { format!("{:.1}", (many - one) * 1e3 / crossings) } else { "–".into() };
        let _ = writeln!(
            t,
            "| {} | {wait} | {} | {one:.3} | {many:.3} | {:.2} | {crossings:.1} | {per} |",
            r.n,
            r.hosts,
            many / one,
        );
    }
    t
}

fn panels(rows: &[Measured]) -> Vec<ScalingPanel> {
    let line = |label: String,
                build: &'static str,
                runtime: &'static str,
                mode: String,
                f: fn(&Measured) -> Option<f64>| ScalingLine {
        label,
        points: ns(rows).into_iter().filter_map(|n| Some((n as f64, of(rows, n, build, runtime, &mode, f)?))).collect(),
    };
    let mut speed = Vec::new();
    let mut memory = Vec::new();
    for (runtime, mode) in modes(rows) {
        speed.push(line(format!("{runtime}, {mode}"), "this", runtime, mode.clone(), rate));
        if rows.iter().any(|r| r.build == "baseline" && r.runtime == runtime && r.mode == mode) {
            speed.push(line(format!("baseline build: {runtime}, {mode}"), "baseline", runtime, mode.clone(), rate));
        }
        let whose = if runtime == "in-process" { "flock sim" } else { "world process" };
        memory.push(line(format!("{whose} ({mode})"), "this", runtime, mode.clone(), |r| {
            r.main_rss_kb.map(|k| k / 1024.0)
        }));
        if runtime == "multi-process" {
            memory.push(line(format!("a sensor process ({mode})"), "this", runtime, mode, |r| {
                r.sensor_rss_kb.map(|k| k / 1024.0)
            }));
        }
    }
    speed.push(line("NumPy baseline".into(), "this", "numpy", "vectorised".into(), rate));
    vec![
        ScalingPanel { axis: "agent-steps/s (sensor-ticks/s)".into(), lines: speed },
        ScalingPanel { axis: "peak resident memory (MB)".into(), lines: memory },
    ]
}

fn write_outputs(out: &Path, rows: &[Measured]) -> anyhow::Result<()> {
    std::fs::write(out.join("speed.csv"), csv(rows)).context("writing speed.csv")?;
    std::fs::write(out.join("speed.md"), markdown(rows)).context("writing speed.md")?;
    if !rows.is_empty() {
        draw_scaling_figure(out, "speed", "speed of the runtimes against n", &panels(rows))
            .context("drawing speed.png")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(n: usize, build: &'static str, runtime: &'static str, mode: &str, rate: f64) -> Measured {
        Measured {
            n,
            build,
            runtime,
            mode: mode.into(),
            repeat: 0,
            agent_steps_per_second: rate,
            ticks_per_second: None,
            cpu_cores_busy: None,
            launch_to_first_round_seconds: None,
            main_rss_kb: Some(2048.0),
            sensor_rss_kb: None,
            deadline_misses: None,
            hosts: 1,
            crossings_per_round: None,
        }
    }

    /// A `flock run` row of `ms` per round over `hosts` hosts with `crossings` per round.
    fn over_hosts(mode: &str, hosts: usize, ms: f64, crossings: Option<f64>) -> Measured {
        let mut r = row(50, "this", "multi-process", mode, 50.0 * 1e3 / ms);
        (r.ticks_per_second, r.hosts, r.crossings_per_round) = (Some(1e3 / ms), hosts, crossings);
        r
    }

    #[test]
    fn the_cost_of_a_crossing_is_the_extra_time_per_round_over_the_crossings() {
        let rows = vec![
            over_hosts("event", 1, 1.0, None),
            over_hosts("event, 2 hosts", 2, 3.0, Some(400.0)),
            over_hosts("event, 2 hosts", 2, 5.0, Some(400.0)),
            over_hosts("event, 2 hosts", 2, 4.0, Some(400.0)),
        ];
        let table = across_hosts(&rows);
        // Median 4 ms against 1 ms: 3 ms more per round over 400 crossings, 7.5 µs each.
        let line = table.lines().find(|l| l.starts_with("| 50 | event | 2 |")).expect("a line");
        assert_eq!(line, "| 50 | event | 2 | 1.000 | 4.000 | 4.00 | 400.0 | 7.5 |");
        assert!(across_hosts(&rows[..1]).is_empty(), "no table without a run over hosts");
    }

    #[test]
    fn the_table_gives_medians_and_the_ratios_to_the_baselines() {
        let rows = vec![
            row(120, "this", "in-process", "1 thread", 3.0e6),
            row(120, "this", "in-process", "1 thread", 1.0e6),
            row(120, "this", "in-process", "1 thread", 2.0e6),
            row(120, "baseline", "in-process", "1 thread", 1.0e6),
            row(120, "this", "numpy", "vectorised", 2.0e4),
        ];
        let table = markdown(&rows);
        let line = table.lines().find(|l| l.starts_with("| 120 | in-process")).expect("a line");
        assert!(line.contains("| 2000000 | 1000000 | 2.00 | 100.0 |"), "{line}");
        assert!(line.contains("| 2.0 |"), "2 MB of flock sim: {line}");
        assert!(table.contains("| 120 | NumPy baseline |"), "{table}");
    }
}
