//! `flock study traffic`: how message traffic grows with the network. For each n it runs the
//! scenario scaled to n sensors ([`super::scaled`]: same density, one split and one merge) in
//! one runtime and records, for every kind of message, the messages and bytes each sensor
//! sent or received in each round (mean, 99th percentile, largest), and per split and per merge
//! the protocol messages, their bytes, the rounds, and the donor's hop diameter. Writes
//! `traffic.csv`, `traffic.md` and a log-log figure with the fitted growth exponents.

use super::scaled::scaled;
use crate::cli::{StudyRuntime, TrafficStudyArgs};
use crate::commands::BadInput;
use anyhow::Context;
use flock_model::scenario::load_in_process;
use flock_proto::{MessageKind, TrafficTally};
use flock_report::figures::{draw_scaling_figure, growth_exponent, ScalingLine, ScalingPanel};
use flock_sim::{RunObserver, RunSummary, SessionSummary, TickView};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::BufRead;
use std::path::Path;
use std::process::Command;

/// The kinds of the table: every message kind, and the protocol messages together.
const KINDS: [&str; 7] = ["observation", "beacon", "control", "count", "grow", "grown", "protocol"];

/// Exact distribution of a non-negative integer quantity: counts by value.
#[derive(Debug, Clone, Default)]
struct Histogram {
    /// Counts of the values below `dense.len()`.
    dense: Vec<u64>,
    /// Counts of larger values.
    sparse: BTreeMap<u64, u64>,
    total: u64,
    sum: u128,
}

/// Values below this are counted in a plain array.
const DENSE: u64 = 1 << 16;

impl Histogram {
    fn add(&mut self, value: u64) {
        if value < DENSE {
            let at = value as usize;
            if at >= self.dense.len() {
                self.dense.resize(at + 1, 0);
            }
            self.dense[at] += 1;
        } else {
            *self.sparse.entry(value).or_default() += 1;
        }
        self.total += 1;
        self.sum += u128::from(value);
    }

    fn mean(&self) -> f64 {
        if self.total == 0 {
            0.0
        } else {
            self.sum as f64 / self.total as f64
        }
    }

    /// The smallest value with at least fraction `p` of the samples at or below it.
    fn quantile(&self, p: f64) -> u64 {
        let wanted = (p * self.total as f64).ceil().max(1.0) as u64;
        let mut seen = 0;
        let dense = self.dense.iter().enumerate().map(|(v, &c)| (v as u64, c));
        for (value, count) in dense.chain(self.sparse.iter().map(|(&v, &c)| (v, c))) {
            seen += count;
            if seen >= wanted {
                return value;
            }
        }
        0
    }

    fn max(&self) -> u64 {
        self.sparse
            .keys()
            .next_back()
            .copied()
            .or_else(|| self.dense.iter().rposition(|&c| c > 0).map(|v| v as u64))
            .unwrap_or(0)
    }
}

/// Messages and bytes per sensor and round, by kind, over a whole run.
#[derive(Debug, Clone, Default)]
struct PerSensorRound {
    messages: [Histogram; KINDS.len()],
    bytes: [Histogram; KINDS.len()],
    rounds: u64,
}

impl PerSensorRound {
    fn add_round<'a>(&mut self, sensors: impl Iterator<Item = &'a TrafficTally>) {
        self.rounds += 1;
        for tally in sensors {
            for (k, kind) in MessageKind::ALL.iter().enumerate() {
                self.messages[k].add(tally.messages(*kind));
                self.bytes[k].add(tally.bytes(*kind));
            }
            let protocol = KINDS.len() - 1;
            self.messages[protocol].add(tally.protocol_messages());
            self.bytes[protocol].add(tally.protocol_bytes());
        }
    }
}

impl RunObserver for PerSensorRound {
    fn on_tick(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        self.add_round(view.traffic.iter());
        Ok(())
    }
}

/// One n of the study.
#[derive(Debug, Clone)]
struct Row {
    n: usize,
    runtime: String,
    traffic: PerSensorRound,
    split: Option<SessionSummary>,
    merge: Option<SessionSummary>,
    violations: usize,
    wall_seconds: f64,
    /// Over several hosts: the hosts and what crossed between them.
    hosts: Option<flock_sim::HostsReport>,
}

/// Runs the study.
pub fn run(args: TrafficStudyArgs) -> anyhow::Result<()> {
    let path = crate::installed::scenario_or_shipped(&args.scenario, "scenarios/traffic.toml")?;
    let base = load_in_process(&path, &args.options.overrides)?;
    if base.target_events().len() < 2 {
        let why = "the traffic study needs a scenario with a split and a merge (a target that appears after the start, then one that vanishes)";
        return Err(BadInput(format!("{}: targets: {why}", path.display())).into());
    }
    let across = args.hosts.is_some() || args.simulated_hosts.is_some();
    if across && args.runtime != StudyRuntime::MultiProcess {
        return Err(
            BadInput("--hosts and --simulated-hosts run on processes: add --runtime multi-process".into()).into()
        );
    }
    if args.simulated_hosts.is_some_and(|k| k < 2) {
        return Err(BadInput("--simulated-hosts: at least 2 (this machine, the world's, and one more)".into()).into());
    }
    let out = super::study_directory(args.options.out.as_deref(), "traffic-study", args.options.force)?;
    let flock = std::env::current_exe().context("locating the flock executable")?;
    let simulated = match args.simulated_hosts {
        Some(k) => Some(super::simulated_hosts::SimulatedHosts::start(&flock, k, "by-position", &out.join("hosts"))?),
        None => None,
    };
    let hosts = simulated.as_ref().map(|s| s.file.clone()).or_else(|| args.hosts.clone());
    let progress = super::progress::StudyProgress::new(args.n.len(), args.options.quiet);
    let mut rows = Vec::new();
    for &n in &args.n {
        let scenario = scaled(&base, n, &out.join(format!("initial-n{n}.csv")))?;
        let file = out.join(format!("scenario-n{n}.toml"));
        flock_report::write_scenario(&file, &scenario).with_context(|| format!("writing {}", file.display()))?;
        let started = std::time::Instant::now();
        let (traffic, summary) = match args.runtime {
            StudyRuntime::InProcess => {
                let mut traffic = PerSensorRound::default();
                let steps = scenario.steps();
                let quiet = args.options.quiet;
                let mut progress = |tick: u64| {
                    if !quiet && tick.is_multiple_of((steps / 10).max(1)) {
                        eprintln!("  n = {n}: tick {tick} of {steps}");
                    }
                };
                let cores = args.options.jobs.unwrap_or_else(crate::commands::cores);
                let threads = flock_sim::threads_worth_it(n, cores);
                let mut run = flock_sim::Snapshot::start(&scenario)?.with_threads(threads);
                run.run_until(steps + 1, &mut traffic, &mut progress)?;
                (traffic, run.finish(&scenario))
            }
            StudyRuntime::MultiProcess => {
                multi_process(&flock, &file, hosts.as_deref(), &out.join(format!("run-n{n}")), args.keep_runs)?
            }
        };
        let across = summary.multi_process.as_ref().and_then(|m| m.launch.as_ref()).and_then(|l| l.hosts.clone());
        let row = Row {
            n,
            runtime: args.runtime.name().to_string(),
            traffic,
            split: summary.splits.first().cloned(),
            merge: summary.merges.first().cloned(),
            violations: summary.invariant_violations.len(),
            wall_seconds: started.elapsed().as_secs_f64(),
            hosts: across,
        };
        progress.finished(progress_line(&row));
        rows.push(row);
        // Written after every n, so a long study leaves its table so far.
        write_outputs(&out, &rows, &base.name)?;
    }
    println!("{}", std::fs::read_to_string(out.join("traffic.md")).unwrap_or_default());
    println!("study directory: {}", out.display());
    Ok(())
}

fn progress_line(row: &Row) -> String {
    let split = row.split.as_ref();
    format!(
        "n = {}: {} rounds, beacon {:.1} B/sensor/round, split {} protocol messages in {} rounds (hop diameter {}), {:.1} s",
        row.n,
        row.traffic.rounds,
        row.traffic.bytes[1].mean(),
        split.map_or(0, |s| s.protocol_messages),
        split.and_then(|s| s.rounds_to_done).map_or("-".into(), |r| r.to_string()),
        split.and_then(|s| s.donor_hop_diameter).map_or("-".into(), |d| d.to_string()),
        row.wall_seconds
    )
}

/// Runs the scenario `file` with `flock run` into `dir` and reads its per-sensor traffic back from
/// `traffic.csv` (the same rows `flock sim` writes).
fn multi_process(
    flock: &Path,
    file: &Path,
    hosts: Option<&Path>,
    dir: &Path,
    keep: bool,
) -> anyhow::Result<(PerSensorRound, RunSummary)> {
    let mut command = Command::new(flock);
    command.arg("run").arg(file).args(["--quiet", "--out"]).arg(dir);
    if let Some(hosts) = hosts {
        command.arg("--hosts").arg(hosts);
    }
    let summary = super::run_for_summary(command, &format!("flock run {}", file.display()), dir, &[])?;
    let traffic = read_traffic(&dir.join("traffic.csv"))?;
    if !keep {
        std::fs::remove_dir_all(dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    Ok((traffic, summary))
}

/// The rounds of a run directory's `traffic.csv`: `tick,id`, then messages and bytes of each
/// kind in [`MessageKind::ALL`]'s order (docs/outputs.md).
fn read_traffic(path: &Path) -> anyhow::Result<PerSensorRound> {
    let file = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut traffic = PerSensorRound::default();
    let (mut tick, mut round) = (None, Vec::new());
    for (number, line) in std::io::BufReader::new(file).lines().enumerate().skip(1) {
        let line = line.with_context(|| format!("reading {}", path.display()))?;
        let cells: Vec<u64> = line
            .split(',')
            .map(str::parse)
            .collect::<Result<_, _>>()
            .with_context(|| format!("{}:{}: not a row of numbers: {line:?}", path.display(), number + 1))?;
        anyhow::ensure!(
            cells.len() == 2 + 2 * MessageKind::ALL.len(),
            "{}:{}: {} cells",
            path.display(),
            number + 1,
            cells.len()
        );
        if tick != Some(cells[0]) && !round.is_empty() {
            traffic.add_round(round.iter());
            round.clear();
        }
        tick = Some(cells[0]);
        let mut tally = TrafficTally::default();
        for (k, kind) in MessageKind::ALL.iter().enumerate() {
            tally.record_many(*kind, cells[2 + 2 * k], cells[3 + 2 * k]);
        }
        round.push(tally);
    }
    if !round.is_empty() {
        traffic.add_round(round.iter());
    }
    Ok(traffic)
}

fn session_cells(s: Option<&SessionSummary>) -> String {
    let opt = |x: Option<u64>| x.map_or(String::new(), |v| v.to_string());
    match s {
        None => ",,,,,,".to_string(),
        Some(s) => format!(
            "{},{},{},{},{},{},{}",
            s.attempts,
            s.moved,
            opt(s.rounds_to_complete),
            opt(s.rounds_to_done),
            s.protocol_messages,
            s.protocol_bytes,
            opt(s.donor_hop_diameter.map(|d| d as u64))
        ),
    }
}

const SESSION_COLUMNS: [&str; 7] = [
    "attempts",
    "moved",
    "rounds_to_complete",
    "rounds_to_done",
    "protocol_messages",
    "protocol_bytes",
    "hop_diameter",
];

fn csv(rows: &[Row]) -> String {
    let mut header = vec!["n".to_string(), "runtime".into(), "rounds".into()];
    for kind in KINDS {
        for what in ["messages", "bytes"] {
            for stat in ["mean", "p99", "max"] {
                header.push(format!("{kind}_{what}_{stat}"));
            }
        }
    }
    for session in ["split", "merge"] {
        header.extend(SESSION_COLUMNS.iter().map(|c| format!("{session}_{c}")));
    }
    header.extend(["invariant_violations".into(), "wall_seconds".into()]);
    let mut text = header.join(",") + "\n";
    for r in rows {
        let _ = write!(text, "{},{},{}", r.n, r.runtime, r.traffic.rounds);
        for k in 0..KINDS.len() {
            for h in [&r.traffic.messages[k], &r.traffic.bytes[k]] {
                let _ = write!(text, ",{},{},{}", h.mean(), h.quantile(0.99), h.max());
            }
        }
        let _ = writeln!(
            text,
            ",{},{},{},{}",
            session_cells(r.split.as_ref()),
            session_cells(r.merge.as_ref()),
            r.violations,
            r.wall_seconds
        );
    }
    text
}

fn exponent(points: &[(f64, f64)]) -> String {
    growth_exponent(points).map_or("–".into(), |e| format!("{e:.2}"))
}

fn markdown(rows: &[Row], name: &str) -> String {
    let mut t = format!(
        "# Message traffic against n ({name}, scaled; runtime: {})\n\n",
        rows.first().map_or("", |r| r.runtime.as_str())
    );
    t.push_str("Per sensor and round, over every round of the run: mean / 99th percentile / largest.\n\n");
    t.push_str("| n | rounds | observation B | beacon B | control B | protocol messages | protocol B |\n");
    t.push_str("| --- | --- | --- | --- | --- | --- | --- |\n");
    let stats = |h: &Histogram| format!("{:.1} / {} / {}", h.mean(), h.quantile(0.99), h.max());
    let rare = |h: &Histogram| format!("{:.4} / {} / {}", h.mean(), h.quantile(0.99), h.max());
    for r in rows {
        let x = &r.traffic;
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {} | {} |",
            r.n,
            x.rounds,
            stats(&x.bytes[0]),
            stats(&x.bytes[1]),
            stats(&x.bytes[2]),
            rare(&x.messages[6]),
            stats(&x.bytes[6])
        );
    }
    t.push_str("\nThe split and the merge (protocol messages sent by every sensor during the session):\n\n");
    t.push_str("| n | split: attempts | moved | rounds to complete / done | messages | messages per sensor | bytes | hop diameter | merge: moved | rounds | messages | invariant violations |\n");
    t.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for r in rows {
        let dash = |x: Option<u64>| x.map_or("–".into(), |v| v.to_string());
        let (s, m) = (r.split.as_ref(), r.merge.as_ref());
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} / {} | {} | {:.2} | {} | {} | {} | {} | {} | {} |",
            r.n,
            dash(s.map(|s| u64::from(s.attempts))),
            dash(s.map(|s| s.moved as u64)),
            dash(s.and_then(|s| s.rounds_to_complete)),
            dash(s.and_then(|s| s.rounds_to_done)),
            dash(s.map(|s| s.protocol_messages)),
            s.map_or(0.0, |s| s.protocol_messages as f64 / r.n as f64),
            dash(s.map(|s| s.protocol_bytes)),
            dash(s.and_then(|s| s.donor_hop_diameter.map(|d| d as u64))),
            dash(m.map(|m| m.moved as u64)),
            dash(m.and_then(|m| m.rounds_to_done)),
            dash(m.map(|m| m.protocol_messages)),
            r.violations
        );
    }
    if rows.iter().any(|r| r.hosts.is_some()) {
        t.push_str(&across_hosts(rows));
    }
    t.push_str("\nFitted growth exponents (least squares of log y on log n; y ∝ n^e):\n\n");
    t.push_str("| quantity | e |\n| --- | --- |\n");
    for line in panels(rows).iter().flat_map(|p| p.lines.iter()) {
        let _ = writeln!(t, "| {} | {} |", line.label, exponent(&line.points));
    }
    t
}

/// The table of what crossed between hosts: per round, the messages and bytes that crossed
/// (each counted once per receiving host), by kind, and the share of the envelopes sent.
fn across_hosts(rows: &[Row]) -> String {
    let mut t = String::from("\nAcross hosts (per round; every message once per host that receives it):\n\n");
    t.push_str("| n | hosts | messages crossing | bytes crossing | observations | controls | beacons | protocol messages | zenoh frames | frame bytes |\n");
    t.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for r in rows {
        let Some(h) = &r.hosts else { continue };
        let rounds = r.traffic.rounds.max(1) as f64;
        let of = |kinds: &[&str]| -> f64 {
            let sum: u64 = h.crossings.iter().filter(|c| kinds.contains(&c.kind.as_str())).map(|c| c.messages).sum();
            sum as f64 / rounds
        };
        let frames: u64 = h.frames.iter().map(|f| f.messages).sum();
        let frame_bytes: u64 = h.frames.iter().map(|f| f.bytes).sum();
        let _ = writeln!(
            t,
            "| {} | {} | {:.1} | {:.0} | {:.1} | {:.1} | {:.1} | {:.3} | {:.1} | {:.0} |",
            r.n,
            h.hosts.len(),
            h.crossing_messages as f64 / rounds,
            h.crossing_bytes as f64 / rounds,
            of(&["observation"]),
            of(&["control"]),
            of(&["beacon"]),
            of(&["count", "grow", "grown"]),
            frames as f64 / rounds,
            frame_bytes as f64 / rounds,
        );
    }
    t
}

fn series(rows: &[Row], label: &str, f: impl Fn(&Row) -> Option<f64>) -> ScalingLine {
    ScalingLine { label: label.to_string(), points: rows.iter().filter_map(|r| Some((r.n as f64, f(r)?))).collect() }
}

fn panels(rows: &[Row]) -> Vec<ScalingPanel> {
    let mean = |k: usize| move |r: &Row| Some(r.traffic.bytes[k].mean());
    let split = |f: fn(&SessionSummary) -> Option<f64>| move |r: &Row| r.split.as_ref().and_then(f);
    vec![
        ScalingPanel {
            axis: "bytes per sensor per round".into(),
            lines: vec![
                series(rows, "observation (mean)", mean(0)),
                series(rows, "beacon (mean)", mean(1)),
                series(rows, "control (mean)", mean(2)),
                series(rows, "protocol (mean)", mean(6)),
                series(rows, "protocol (99th percentile)", |r| Some(r.traffic.bytes[6].quantile(0.99) as f64)),
                series(rows, "protocol (largest)", |r| Some(r.traffic.bytes[6].max() as f64)),
            ],
        },
        ScalingPanel {
            axis: "per split".into(),
            lines: vec![
                series(rows, "protocol messages", split(|s| Some(s.protocol_messages as f64))),
                series(rows, "protocol bytes", split(|s| Some(s.protocol_bytes as f64))),
            ],
        },
        ScalingPanel {
            axis: "rounds, hops".into(),
            lines: vec![
                series(rows, "rounds to complete the split", split(|s| s.rounds_to_complete.map(|r| r as f64))),
                series(rows, "rounds until the split is done", split(|s| s.rounds_to_done.map(|r| r as f64))),
                series(rows, "donor hop diameter", split(|s| s.donor_hop_diameter.map(|d| d as f64))),
            ],
        },
    ]
}

fn write_outputs(out: &Path, rows: &[Row], name: &str) -> anyhow::Result<()> {
    std::fs::write(out.join("traffic.csv"), csv(rows)).context("writing traffic.csv")?;
    std::fs::write(out.join("traffic.md"), markdown(rows, name)).context("writing traffic.md")?;
    let runtime = rows.first().map_or("", |r| r.runtime.as_str());
    let title = format!("message traffic against n ({name} scaled, {runtime})");
    draw_scaling_figure(out, "traffic", &title, &panels(rows)).context("drawing traffic.png")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_testkit::{shipped, TempDir};
    use proptest::prelude::*;

    fn same(a: &Histogram, b: &Histogram) -> bool {
        (a.total, a.sum, a.max(), a.quantile(0.5), a.quantile(0.99))
            == (b.total, b.sum, b.max(), b.quantile(0.5), b.quantile(0.99))
    }

    #[test]
    fn traffic_read_back_from_a_run_directory_is_what_the_runtime_carried() {
        let tmp = TempDir::new("traffic-read");
        let scenario = scaled(&shipped("traffic.toml", &[]), 120, &tmp.path("states.csv")).expect("scales");
        let mut observed = PerSensorRound::default();
        flock_sim::run(&scenario, &mut observed, &mut |_| {}).expect("runs");
        let dir = tmp.path("run");
        std::fs::create_dir_all(&dir).expect("a folder");
        let mut recorder = flock_report::RunRecorder::create(&dir, &scenario, &[]).expect("a run directory");
        let summary = flock_sim::run(&scenario, &mut recorder, &mut |_| {}).expect("runs");
        recorder.finish(&summary).expect("written");
        let read = read_traffic(&dir.join("traffic.csv")).expect("reads");
        assert_eq!(read.rounds, observed.rounds);
        assert!(
            summary.splits.first().is_some_and(|s| s.protocol_messages > 0),
            "the run splits: {:?}",
            summary.splits
        );
        for (k, kind) in KINDS.iter().enumerate() {
            assert!(same(&read.messages[k], &observed.messages[k]), "{kind} messages");
            assert!(same(&read.bytes[k], &observed.bytes[k]), "{kind} bytes");
        }
        assert!(observed.bytes[6].max() > 0, "protocol traffic counted");
    }

    proptest! {
        #[test]
        fn the_histogram_gives_the_exact_statistics(values in proptest::collection::vec(prop_oneof![0u64..300, 60_000u64..200_000], 1..400)) {
            let mut h = Histogram::default();
            values.iter().for_each(|&v| h.add(v));
            let mut sorted = values.clone();
            sorted.sort_unstable();
            let mean = values.iter().map(|&v| v as f64).sum::<f64>() / values.len() as f64;
            prop_assert!((h.mean() - mean).abs() <= 1e-9 * mean.max(1.0));
            prop_assert_eq!(h.max(), *sorted.last().expect("one value"));
            let rank = ((0.99 * values.len() as f64).ceil() as usize).max(1);
            prop_assert_eq!(h.quantile(0.99), sorted[rank - 1]);
            prop_assert_eq!(h.quantile(0.0), sorted[0]);
        }
    }
}
