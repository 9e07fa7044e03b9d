//! `flock study faults`: Case 1 under many random fault schedules (loss, delay, duplicates,
//! reordering, crashes, some of the seed during its election or growth). One row per schedule
//! in `faults.csv`; `faults.md` sums them up. Every schedule is a pure function of its own seed
//! (`--only SEED` runs that one schedule again and keeps its run directory), and the scenario of
//! every schedule that broke an invariant or did not complete is written to `failures/`.

use crate::cli::{FaultsArgs, StudyRuntime};
use anyhow::Context;
pub(super) use flock_core::draws::Draws;
use flock_model::scenario::{load_in_process, CrashSpec, FaultsSpec, Scenario};
use flock_proto::{AgentId, TargetId};
use flock_report::{create_run_directory, RunRecorder};
use flock_sim::{Discard, RunSummary, Snapshot};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

/// The largest rates a schedule draws.
pub(super) const MAX_LOSS: f64 = 0.3;
pub(super) const MAX_DUPLICATE: f64 = 0.2;
pub(super) const MAX_DELAY: u64 = 5;
/// At most this fraction of the sensors crashes.
pub(super) const MAX_CRASHED: f64 = 0.1;
/// Rounds after the split event in which crashes fall (election and growth take about 50).
pub(super) const CRASH_WINDOW: u64 = 80;

/// A fault schedule drawn from `seed` for `n` sensors, a split at tick `split` whose seed
/// sensor (without faults) is `seed_sensor`.
pub fn schedule(seed: u64, n: usize, split: u64, seed_sensor: Option<AgentId>) -> FaultsSpec {
    let mut draws = Draws(seed);
    let crashes_max = ((n as f64) * MAX_CRASHED).floor() as u64;
    let count = draws.below(crashes_max + 1);
    let mut crashes: Vec<CrashSpec> = Vec::new();
    if let (Some(s), true) = (seed_sensor, draws.unit() < 0.25) {
        crashes.push(CrashSpec { sensor: s, round: split + draws.below(CRASH_WINDOW / 2), restart_round: None });
    }
    while (crashes.len() as u64) < count {
        let sensor = draws.below(n as u64) as u32;
        if crashes.iter().any(|c| c.sensor == AgentId(sensor)) {
            continue;
        }
        let round = split + draws.below(CRASH_WINDOW);
        let restart_round = (draws.unit() < 0.3).then(|| round + 50 + draws.below(150));
        crashes.push(CrashSpec { sensor: AgentId(sensor), round, restart_round });
    }
    FaultsSpec {
        seed: Some(seed),
        from_round: split,
        loss: draws.unit() * MAX_LOSS,
        duplicate: draws.unit() * MAX_DUPLICATE,
        max_delay_rounds: draws.below(MAX_DELAY + 1),
        reorder: draws.unit() < 0.5,
        partitions: Vec::new(),
        crashes,
        processes: Vec::new(),
    }
}

/// One schedule's outcome.
#[derive(Debug, Clone)]
pub(super) struct Row {
    pub(super) index: u64,
    pub(super) faults: FaultsSpec,
    pub(super) seed_crashed: bool,
    pub(super) completed: bool,
    pub(super) rounds: Option<u64>,
    pub(super) attempts: u16,
    /// The rules violated, by name, with how often.
    pub(super) rules: BTreeMap<flock_sim::Rule, usize>,
    pub(super) sizes: Vec<(TargetId, usize)>,
    /// Sensors that crashed (restarted or not), and those that stayed down.
    pub(super) crashed: usize,
    pub(super) crashed_for_good: usize,
    /// How many sensors the final sizes are off the shares (half the sum over the groups of
    /// each size's distance from its share).
    pub(super) off: usize,
    pub(super) protocol_messages: u64,
    /// Rounds from the split until the protocol settled (no session, nothing told, nothing
    /// more in the schedule), if it did before the end.
    pub(super) settled: Option<u64>,
}

impl Row {
    /// The invariant violations of the run.
    pub(super) fn violations(&self) -> usize {
        self.rules.values().sum()
    }

    /// Whether the final sizes are off the shares by no more than the sensors that crashed.
    pub(super) fn within_crashed(&self) -> bool {
        self.off <= self.crashed
    }

    /// … by no more than those that stayed down (a restarted sensor comes back with nothing
    /// and takes the group of its nearest neighbour).
    pub(super) fn within_crashed_for_good(&self) -> bool {
        self.off <= self.crashed_for_good
    }
}

/// What every schedule of a study shares: the scenario (7 s by default), its split, and the
/// fault-free run up to the split, which runs once; each schedule forks from there (its faults
/// begin at the split) and stops once its protocol has settled.
pub(super) struct Campaign {
    pub(super) base: Scenario,
    pub(super) split: u64,
    last_event: u64,
    pub(super) before_split: Snapshot,
    /// The seed of the fault-free split.
    pub(super) seed_sensor: Option<AgentId>,
}

impl Campaign {
    /// The campaign on `scenario` with `overrides`.
    pub(super) fn new(scenario: &std::path::Path, overrides: &[String]) -> anyhow::Result<Self> {
        // 7 s by default: the split is at 1.26 s, and a session may last its bound of
        // 4.5 · attempt_rounds (5.4 s) and then linger (0.1 s), so a schedule still running at
        // the end has overrun it (`session-overdue`).
        let mut all = vec!["duration=7".to_string()];
        all.extend(overrides.iter().cloned());
        let base = load_in_process(scenario, &all)?;
        let split = super::first_split(&base, scenario)?;
        let last_event = base.target_events().last().map_or(0, |&(tick, _)| tick);
        let mut before_split = Snapshot::start(&base)?;
        before_split.run_until(split, &mut Discard, &mut |_| {})?;
        let clean = before_split.clone().finish_when_settled(&base, last_event)?;
        let seed_sensor = clean.splits.first().and_then(|s| s.seed);
        Ok(Self { base, split, last_event, before_split, seed_sensor })
    }

    /// The scenario of `faults`.
    pub(super) fn scenario(&self, faults: FaultsSpec) -> Scenario {
        let mut s = self.base.clone();
        s.faults = faults;
        s
    }

    /// The summary of `scenario` (the base with a schedule), forked at the split and stopped
    /// once settled.
    pub(super) fn summary(&self, scenario: &Scenario) -> anyhow::Result<RunSummary> {
        let fork = self.before_split.clone().with_faults(&scenario.faults, scenario.seed);
        Ok(fork.finish_when_settled(scenario, self.last_event)?)
    }

    /// The row of `scenario`, schedule number `index`.
    pub(super) fn run(&self, index: u64, scenario: &Scenario) -> anyhow::Result<Row> {
        Ok(row(index, scenario, &self.summary(scenario)?, self.seed_sensor))
    }
}

/// Runs the study.
pub fn run(args: FaultsArgs) -> anyhow::Result<()> {
    let scenario = crate::installed::scenario_or_shipped(&args.scenario, "scenarios/case1-split.toml")?;
    let campaign = Campaign::new(&scenario, &args.options.overrides)?;
    let out = super::study_directory(args.options.out.as_deref(), "faults-study", args.options.force)?;
    if args.search || (args.only.is_some() && args.runtime != StudyRuntime::InProcess) {
        if args.runtime != StudyRuntime::InProcess {
            let why = "--search and --only run in process only; drop --runtime multi-process";
            return Err(crate::commands::BadInput(why.to_string()).into());
        }
        return super::search::run(&campaign, &args, &out);
    }
    let (base, split, seed_sensor) = (&campaign.base, campaign.split, campaign.seed_sensor);
    let n = base.sensors.count;
    if let Some(only) = args.only {
        let scenario = campaign.scenario(schedule(only, n, split, seed_sensor));
        let dir = create_run_directory(Some(&out.join(format!("schedule-{only}"))), &scenario, &[], false)?;
        let mut recorder = RunRecorder::create(&dir, &scenario, &[])?;
        let summary = flock_sim::run(&scenario, &mut recorder, &mut |_| {})?;
        recorder.finish(&summary)?;
        // The whole run is in the directory; the row is the study's (which also says when
        // the protocol settled): the same but for that.
        let mut row = row(only, &scenario, &summary, seed_sensor);
        row.settled = campaign.run(only, &scenario)?.settled;
        println!("{}", csv_header());
        println!("{}", csv_line(&row));
        println!("run directory: {}", dir.display());
        return Ok(());
    }
    let seeds: Vec<(u64, u64)> = (0..args.schedules).map(|i| (i, schedule_seed(args.seed, i))).collect();
    let started = std::time::Instant::now();
    let on_processes = args.runtime == StudyRuntime::MultiProcess;
    // Each `flock run` takes every core: one schedule at a time.
    let jobs = if on_processes { Some(1) } else { args.options.jobs };
    // A line per real run; in process, a line per 100 schedules.
    let progress = super::progress::StudyProgress::new(seeds.len(), args.options.quiet)
        .printing_every(if on_processes { 1 } else { 100 });
    let results = super::parallel(&seeds, jobs, |&(index, seed)| {
        let scenario = campaign.scenario(schedule(seed, n, split, seed_sensor));
        let r = match on_processes {
            true => {
                let dir = out.join("processes").join(format!("schedule-{seed}"));
                super::faults_on_processes::run(&campaign, index, &scenario, &dir)?
            }
            false => campaign.run(index, &scenario)?,
        };
        progress.finished(format_args!("schedule {index} (fault seed {seed})"));
        if r.violations() > 0 || !r.completed {
            write_failure(&out, &format!("schedule-{seed}"), &scenario)?;
        }
        Ok::<Row, anyhow::Error>(r)
    });
    let mut rows = Vec::new();
    for r in results {
        rows.push(r?);
    }
    let seconds = started.elapsed().as_secs_f64();
    if on_processes {
        // Kept only for schedules that broke something: removed if none did.
        let _ = std::fs::remove_dir(out.join("processes"));
    }
    let mut text = csv_header() + "\n";
    for r in &rows {
        text += &(csv_line(r) + "\n");
    }
    std::fs::write(out.join("faults.csv"), text).context("writing faults.csv")?;
    let mut table = markdown(&rows, base, args.seed, seconds);
    if on_processes {
        table = format!("Each schedule a `flock run` (a process per sensor), ended once settled.\n\n{table}");
    }
    std::fs::write(out.join("faults.md"), &table).context("writing faults.md")?;
    println!("{table}");
    println!("study directory: {}", out.display());
    Ok(())
}

/// The seed of schedule `index` of a study with seed `study` (53 bits: it stays exact in TOML,
/// JSON and spreadsheets).
pub fn schedule_seed(study: u64, index: u64) -> u64 {
    let mut d = Draws(study ^ index.wrapping_mul(0xD6E8_FEB8_6659_FD93));
    d.next_u64() >> 11
}

/// Writes the scenario of a schedule that failed to `failures/NAME.toml` in `out`.
pub(super) fn write_failure(out: &std::path::Path, name: &str, scenario: &Scenario) -> anyhow::Result<()> {
    let dir = out.join("failures");
    std::fs::create_dir_all(&dir)?;
    flock_report::write_scenario(&dir.join(format!("{name}.toml")), scenario)?;
    Ok(())
}

pub(super) fn row(index: u64, scenario: &Scenario, summary: &RunSummary, seed_sensor: Option<AgentId>) -> Row {
    let split = summary.splits.first();
    let crashed: BTreeSet<AgentId> = scenario.faults.crashes.iter().map(|c| c.sensor).collect();
    let for_good: BTreeSet<AgentId> =
        scenario.faults.crashes.iter().filter(|c| c.restart_round.is_none()).map(|c| c.sensor).collect();
    let sizes: Vec<(TargetId, usize)> = summary.groups.iter().map(|g| (g.target, g.size)).collect();
    let n = scenario.sensors.count;
    let mut targets: Vec<TargetId> = scenario.targets.iter().map(|t| t.id).collect();
    targets.sort_unstable();
    let shares = flock_proto::sggp::quota::shares(n, &targets);
    let off: usize = shares
        .iter()
        .map(|&(t, share)| share.abs_diff(sizes.iter().find(|s| s.0 == t).map_or(0, |s| s.1)))
        .sum::<usize>()
        / 2;
    Row {
        index,
        faults: scenario.faults.clone(),
        seed_crashed: scenario.faults.crashes.iter().any(|c| Some(c.sensor) == seed_sensor),
        completed: split.is_some_and(|s| s.rounds_to_done.is_some()),
        rounds: split.and_then(|s| s.rounds_to_complete),
        attempts: split.map_or(0, |s| s.attempts),
        rules: summary.invariant_violations.iter().fold(BTreeMap::new(), |mut m, v| {
            *m.entry(v.rule).or_insert(0) += 1;
            m
        }),
        sizes,
        crashed: crashed.len(),
        crashed_for_good: for_good.len(),
        off,
        protocol_messages: split.map_or(0, |s| s.protocol_messages),
        settled: summary.settled_at.zip(split).map(|(at, s)| at - s.epoch),
    }
}

pub(super) fn csv_header() -> String {
    "schedule,fault_seed,loss,duplicate,max_delay_rounds,reorder,crashes,crashed,crashed_for_good,seed_crashed,completed,rounds_to_complete,attempts,invariant_violations,violated_rules,group_sizes,sizes_within_crashed,sizes_within_crashed_for_good,protocol_messages,rounds_to_settle".into()
}

pub(super) fn csv_line(r: &Row) -> String {
    let crashes: Vec<String> = r
        .faults
        .crashes
        .iter()
        .map(|c| match c.restart_round {
            Some(back) => format!("{}@{}-{}", c.sensor, c.round, back),
            None => format!("{}@{}", c.sensor, c.round),
        })
        .collect();
    format!(
        "{},{},{:.4},{:.4},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        r.index,
        r.faults.seed.unwrap_or(0),
        r.faults.loss,
        r.faults.duplicate,
        r.faults.max_delay_rounds,
        r.faults.reorder,
        crashes.join(" "),
        r.crashed,
        r.crashed_for_good,
        r.seed_crashed,
        r.completed,
        r.rounds.map_or(String::new(), |x| x.to_string()),
        r.attempts,
        r.violations(),
        r.rules.iter().map(|(rule, k)| format!("{rule}:{k}")).collect::<Vec<_>>().join(" "),
        group_sizes(r),
        r.within_crashed(),
        r.within_crashed_for_good(),
        r.protocol_messages,
        r.settled.map_or(String::new(), |x| x.to_string())
    )
}

/// A row's final group sizes as `faults.csv` and the worst cases write them: `1:60 2:60`.
fn group_sizes(r: &Row) -> String {
    r.sizes.iter().map(|(g, k)| format!("{g}:{k}")).collect::<Vec<_>>().join(" ")
}

fn markdown(rows: &[Row], base: &Scenario, seed: u64, seconds: f64) -> String {
    let n = rows.len().max(1);
    let count = |f: &dyn Fn(&Row) -> bool| rows.iter().filter(|r| f(r)).count();
    let percent = |k: usize| 100.0 * k as f64 / n as f64;
    let completed = count(&|r| r.completed);
    let within = count(&|r| r.within_crashed());
    let within_for_good = count(&|r| r.within_crashed_for_good());
    let violations: usize = rows.iter().map(Row::violations).sum();
    let with_violation = count(&|r| r.violations() > 0);
    let seed_crashed = count(&|r| r.seed_crashed);
    let mut rounds: Vec<u64> = rows.iter().filter_map(|r| r.rounds).collect();
    rounds.sort_unstable();
    let quantile = |q: f64| rounds.get(((rounds.len() as f64 - 1.0) * q).round() as usize).copied().unwrap_or(0);
    let mut t = String::new();
    let _ = writeln!(t, "`{}` under {} random fault schedules (study seed {seed}; loss ≤ {MAX_LOSS}, duplicates ≤ {MAX_DUPLICATE}, delay ≤ {MAX_DELAY} rounds, reordering in half, up to {:.0} % of the sensors crashing within {CRASH_WINDOW} rounds of the split, the fault-free seed among them in about a quarter; {:.0} s on this machine).\n", base.name, rows.len(), MAX_CRASHED * 100.0, seconds);
    let _ = writeln!(t, "| figure | value |\n| --- | --- |");
    let mut by_rule: BTreeMap<flock_sim::Rule, usize> = BTreeMap::new();
    for r in rows {
        for (rule, k) in &r.rules {
            *by_rule.entry(*rule).or_insert(0) += k;
        }
    }
    let by_rule: Vec<String> = by_rule.iter().map(|(rule, k)| format!("{rule} {k}")).collect();
    let by_rule = if by_rule.is_empty() { String::new() } else { format!(": {}", by_rule.join(", ")) };
    let _ = writeln!(t, "| invariant violations | {violations} (in {with_violation} schedules){by_rule} |");
    let _ = writeln!(t, "| splits completed | {completed} ({:.2} %) |", percent(completed));
    let _ = writeln!(
        t,
        "| final sizes off the shares by no more than the sensors that crashed | {within} ({:.2} %) |",
        percent(within)
    );
    let _ = writeln!(
        t,
        "| … by no more than those that crashed for good (not restarted) | {within_for_good} ({:.2} %) |",
        percent(within_for_good)
    );
    let _ = writeln!(t, "| schedules that crashed the seed | {seed_crashed} |");
    let _ = writeln!(
        t,
        "| rounds to complete: median, 90 %, 99 %, max | {}, {}, {}, {} |",
        quantile(0.5),
        quantile(0.9),
        quantile(0.99),
        rounds.last().copied().unwrap_or(0)
    );
    let _ = writeln!(t, "| attempts > 1 | {} |", count(&|r| r.attempts > 1));
    t + &worst_cases(rows)
}

/// One figure of a schedule's row, if it has it.
type Figure = dyn Fn(&Row) -> Option<u64>;

/// The worst schedules of a study, each with its fault seed to replay it (`--only`): the most
/// rounds to complete, to settle and protocol messages, the furthest off the shares, then every
/// schedule with a violation or an unfinished split (the first ten).
fn worst_cases(rows: &[Row]) -> String {
    let worst = |value: &Figure| {
        rows.iter().filter_map(|r| value(r).map(|v| (v, r))).max_by_key(|&(v, r)| (v, std::cmp::Reverse(r.index)))
    };
    let mut t = String::from(
        "\nWorst cases (replay one with `flock study faults --only FAULT_SEED`):\n\n| worst by | schedule | fault seed | value | crashed (for good) | loss | delay | group sizes | violations |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let line = |what: &str, value: String, r: &Row| {
        let rules: Vec<String> = r.rules.iter().map(|(rule, k)| format!("{rule} {k}")).collect();
        format!(
            "| {what} | {} | {} | {value} | {} ({}) | {:.4} | {} | {} | {} |\n",
            r.index,
            r.faults.seed.unwrap_or(0),
            r.crashed,
            r.crashed_for_good,
            r.faults.loss,
            r.faults.max_delay_rounds,
            group_sizes(r),
            if rules.is_empty() { "0".to_string() } else { rules.join(", ") }
        )
    };
    let by: [(&str, &Figure); 4] = [
        ("rounds to complete", &|r| r.rounds),
        ("rounds until settled", &|r| r.settled),
        ("protocol messages", &|r| Some(r.protocol_messages)),
        ("sensors off the shares", &|r| Some(r.off as u64)),
    ];
    for (what, value) in by {
        if let Some((v, r)) = worst(value) {
            t += &line(what, v.to_string(), r);
        }
    }
    for r in rows.iter().filter(|r| r.violations() > 0 || !r.completed).take(10) {
        let what = if r.completed { "a violation" } else { "not completed" };
        t += &line(what, r.rounds.map_or("-".to_string(), |x| x.to_string()), r);
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped Case 1 scenario.
    fn case1() -> std::path::PathBuf {
        flock_testkit::workspace().join("scenarios/case1-split.toml")
    }

    /// A row of schedule `index` whose split took `rounds` and `messages`, `off` the shares,
    /// with `violations` of `donor-disconnected`.
    fn made_row(index: u64, rounds: Option<u64>, messages: u64, off: usize, violations: usize) -> Row {
        Row {
            index,
            faults: FaultsSpec { seed: Some(1000 + index), ..FaultsSpec::default() },
            seed_crashed: false,
            completed: rounds.is_some(),
            rounds,
            attempts: 1,
            rules: (violations > 0).then_some((flock_sim::Rule::DonorDisconnected, violations)).into_iter().collect(),
            sizes: vec![(TargetId(1), 60 + off), (TargetId(2), 60 - off)],
            crashed: 3,
            crashed_for_good: 1,
            off,
            protocol_messages: messages,
            settled: rounds.map(|r| r + 100),
        }
    }

    /// Each worst case names the schedule with the largest value (the first of equals), with
    /// its fault seed; the schedules with a violation or an unfinished split follow.
    #[test]
    fn the_worst_cases_name_the_schedules_to_replay() {
        let rows = [
            made_row(0, Some(300), 900, 0, 0),
            made_row(1, Some(700), 800, 2, 0),
            made_row(2, Some(500), 5000, 2, 1),
            made_row(3, None, 100, 4, 0),
        ];
        let table = worst_cases(&rows);
        let line = |what: &str| table.lines().find(|l| l.starts_with(&format!("| {what} |"))).unwrap_or("").to_string();
        assert!(line("rounds to complete").starts_with("| rounds to complete | 1 | 1001 | 700 |"), "{table}");
        assert!(line("rounds until settled").starts_with("| rounds until settled | 1 | 1001 | 800 |"), "{table}");
        assert!(line("protocol messages").starts_with("| protocol messages | 2 | 1002 | 5000 |"), "{table}");
        assert!(line("sensors off the shares").starts_with("| sensors off the shares | 3 | 1003 | 4 |"), "{table}");
        assert!(
            line("a violation").contains("| 1002 |") && line("a violation").contains("donor-disconnected 1"),
            "{table}"
        );
        assert!(line("not completed").starts_with("| not completed | 3 | 1003 | - |"), "{table}");
    }

    /// A schedule forked from the fault-free run at the split and stopped once its protocol
    /// settled gives the row, sessions and violations of the same schedule run from scratch
    /// to the end (six schedules; `FLOCK_FORK_CASES=N` for more: 60 passed).
    #[test]
    fn a_forked_schedule_stopped_when_settled_is_the_run_from_scratch() {
        let campaign = Campaign::new(&case1(), &["duration=3".to_string()]).expect("case 1");
        let (base, split, seed) = (&campaign.base, campaign.split, campaign.seed_sensor);
        let n = base.sensors.count;
        let (mut stopped_early, mut seed_crashed, mut restarts) = (0, 0, 0);
        let schedules = std::env::var("FLOCK_FORK_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(6);
        for index in 0..schedules {
            let scenario = campaign.scenario(schedule(schedule_seed(1, index), n, split, seed));
            let forked = campaign.summary(&scenario).expect("forked");
            let scratch = flock_sim::run(&scenario, &mut Discard, &mut |_| {}).expect("from scratch");
            let (mut a, b) = (row(index, &scenario, &forked, seed), row(index, &scenario, &scratch, seed));
            let settled = a.settled.take();
            assert_eq!(csv_line(&a), csv_line(&b), "schedule {index}");
            assert_eq!(forked.splits, scratch.splits, "schedule {index}");
            assert_eq!(forked.invariant_violations, scratch.invariant_violations, "schedule {index}");
            assert_eq!(scratch.settled_at, None);
            stopped_early += usize::from(settled.is_some() && forked.settled_at < Some(base.steps()));
            let crashes = &scenario.faults.crashes;
            seed_crashed += usize::from(a.seed_crashed);
            restarts += usize::from(crashes.iter().any(|c| c.restart_round.is_some()));
        }
        // The schedules stop early, crash the seed and restart sensors.
        let figures = format!("{stopped_early} stopped early, {seed_crashed} crashed the seed, {restarts} restart");
        assert!(stopped_early >= 3 && seed_crashed >= 1 && restarts >= 1, "{figures}");
    }

    /// Schedules of the 10 000-schedule study that cut the donor (docs/protocol.md, "Waiting
    /// for the count to settle"): a sensor crashed 3–16 rounds before the win, and the seed won
    /// without the sons it cut off (a peninsula of three or five sensors), which it left behind
    /// among admitted ones. Now each split completes, sizes within the crashed, no violation.
    #[test]
    fn a_crash_just_before_the_win_leaves_no_pocket_of_the_donor() {
        // Schedules 1021 (sensor 8 crashed 16 rounds before the win), 1107 and 1403.
        clean_rows(&[6_491_021_795_765_290, 8_061_163_506_847_581, 8_908_007_984_297_691]);
    }

    /// The row (and its CSV line) of the faults of `launch/tests/data/<name>.toml`, a scenario
    /// the search wrote, forked from `campaign`.
    fn search_row(campaign: &Campaign, name: &str) -> (Row, String) {
        let path = flock_testkit::workspace().join(format!("launch/tests/data/{name}.toml"));
        let found = load_in_process(&path, &[]).expect("a scenario the search wrote");
        let row = campaign.run(0, &campaign.scenario(found.faults)).expect("schedule");
        let line = csv_line(&row);
        (row, line)
    }

    /// The rows of the schedules of `fault_seeds` on Case 1, each asserted to complete with
    /// sizes within the crashed and no violation.
    fn clean_rows(fault_seeds: &[u64]) -> Vec<String> {
        let campaign = Campaign::new(&case1(), &[]).expect("case 1");
        let (n, split, seed) = (campaign.base.sensors.count, campaign.split, campaign.seed_sensor);
        let mut lines = Vec::new();
        for &fault_seed in fault_seeds {
            let scenario = campaign.scenario(schedule(fault_seed, n, split, seed));
            let row = campaign.run(0, &scenario).expect("schedule");
            let line = csv_line(&row);
            assert!(row.completed && row.within_crashed(), "{line}");
            assert_eq!(row.violations(), 0, "{line}");
            lines.push(line);
        }
        lines
    }

    /// The schedule of `fault_seed` on Case 1 ends clean ([`clean_rows`]) with the group sizes
    /// `sizes` (`1:60 2:60`).
    fn ends_clean_at(fault_seed: u64, sizes: &str) {
        let line = &clean_rows(&[fault_seed])[0];
        assert!(line.contains(&format!(",{sizes},")), "{line}");
    }

    /// Schedule 681 of the 10 000-schedule study (eleven crashed): the growth left sensor 101
    /// of the donor alone among admitted ones (docs/protocol.md, "A sensor left alone"). It
    /// goes over to the receiver when it stops lingering: no violation, and the receiver holds
    /// that one sensor more than its share.
    #[test]
    fn a_sensor_the_growth_left_alone_goes_over_to_the_group_it_reaches() {
        ends_clean_at(3_466_244_633_570_719, "1:59 2:61");
    }

    /// Schedule 5765 of the 10 000-schedule study (twelve crashed): sensor 29 joined the new
    /// group touching it (8.81 for a range of 9), flocking drew it off to 9.01 by the
    /// growth's last join and on to 9.9 while it lingered, among donor sensors
    /// (`receiver-disconnected`). A receiver sensor its split left alone goes back to the
    /// donor when it stops lingering, beside the donor's main part: 61/59, within the
    /// crashed. In schedule 1657 the receiver sensor left alone (90) is beside a donor sensor
    /// left alone too (91), which goes over: 90 stays, 59/61 (going back as well, the two
    /// swapped groups, each alone again: 60/60).
    #[test]
    fn a_receiver_sensor_drawn_off_during_the_growth_goes_back_beside_the_donor() {
        let lines = clean_rows(&[8_565_452_284_483_416, 2_629_308_812_910_284]);
        assert!(lines[0].contains(",1:61 2:59,"), "{}", lines[0]);
        assert!(lines[1].contains(",1:59 2:61,"), "{}", lines[1]);
    }

    /// Schedule 442 of the 10 000-schedule study (five crashed): the growth left sensors 99
    /// and 101 of the donor linked to each other and to the receiver only. The pocket knows it
    /// is one and goes over when it stops lingering: 58/62, within the crashed. Schedule 4745
    /// (ten crashed), whose growth left a pocket of three before the attempt's links, ends
    /// clean too.
    #[test]
    fn a_pocket_the_growth_cut_from_the_donor_goes_over_to_the_receiver() {
        let lines = clean_rows(&[5_191_925_860_784_241, 4_016_241_114_056_122]);
        assert!(lines[0].contains(",1:58 2:62,"), "{}", lines[0]);
        // Schedule 822 (no crash): a donor sensor that motion drew off the donor while it
        // lingered, not the growth; moved, it left the sizes off by more than the crashed. A
        // pocket goes over only if it was one in every round it lingered. (1555, seven
        // crashed, was another.)
        let lines = clean_rows(&[7_980_367_622_428_346, 6_762_909_918_768_438]);
        assert!(lines[0].contains(",1:60 2:60,"), "{}", lines[0]);
    }

    /// Schedule 2200 of the 10 000-schedule study (ten crashed, 18 % loss): a link near the
    /// seed hovered about the active range (8.93–9.10 for a range of 9, eight crossings in 260
    /// rounds), every crossing changed the keys of a subtree and started a recount, and the
    /// seed never held a count that stood still: the session ended after `election_rounds`
    /// with nothing moved (`sizes-unsettled`). A link lost in the attempt now comes back only
    /// once the neighbour touches the sensor again.
    #[test]
    fn a_link_hovering_about_the_range_does_not_stall_the_count() {
        ends_clean_at(7_363_046_245_163_471, "1:60 2:60");
    }

    /// Two of the worst the search (`--search --minutes 5 --seed 1`) found, replayed from
    /// the scenarios it wrote (`launch/tests/data/search-*.toml`): 698, the seed crashed in
    /// the round after the event, two partitions (18 and 96 rounds) and 24 % loss with
    /// delays of 5 rounds, ended with nothing moved after three attempts (`sizes-unsettled`,
    /// 10 740 messages), as most of the search's finds did; 284 (another fault seed and
    /// partition) left a donor sensor alone among admitted ones, which flocking brought back
    /// to the donor before it would have gone over (`donor-disconnected`). Both now end clean
    /// at 60/60.
    #[test]
    fn the_worst_the_search_found_end_right() {
        let campaign = Campaign::new(&case1(), &[]).expect("case 1");
        for name in ["search-698", "search-284"] {
            let (row, line) = search_row(&campaign, name);
            assert!(row.completed && row.within_crashed() && row.violations() == 0, "{name}: {line}");
            assert!(line.contains(",1:60 2:60,"), "{name}: {line}");
        }
    }

    /// Schedule 7361 of the 10 000-schedule study (eight crashed): the growth ended with
    /// sensor 91 apart from the donor, its donor neighbour 101 at 9.1 for a range of 9; by
    /// the beacons, 101 was within range, so 91 did not go over, and flocking brought the two
    /// within 8.4 before the session's sensors stopped lingering. The cut was mended in time:
    /// no violation.
    #[test]
    fn a_cut_that_flocking_mends_while_the_session_lingers_is_no_violation() {
        clean_rows(&[3_619_608_465_313_730]);
    }

    /// Schedules 1323 and 6631 of the 10 000-schedule study (six and five crashed, 15 % and 2 %
    /// loss): the growth left sensor 91 alone in the donor beside the receiver; it went over
    /// when it stopped lingering, up to five rounds after the checker had judged the cut at
    /// `linger_rounds` after the session's end (a neighbour's stale digest kept it lingering).
    /// Judged `linger_rounds + presence_rounds` after: no violation.
    #[test]
    fn a_sensor_left_alone_that_lingers_a_little_longer_is_no_violation() {
        clean_rows(&[5_599_855_993_397_499, 477_775_762_565_181]);
    }

    /// Schedule 1684 of the 10 000-schedule study: ten crashed, sensor 43 among them restarted
    /// at round 773. Its father held a count of its earlier life, numbered above those of its
    /// new one, and waited for ever; the session ended after `election_rounds` with nothing
    /// moved (`sizes-unsettled`). A count's number is now at least the rounds since the
    /// change plus one, so the new life's counts are newer: the split gives its share (the
    /// sizes end within the crashed, `1:59 2:61`: a restarted sensor took the receiver's
    /// group after the session).
    #[test]
    fn a_restarted_sensor_does_not_stall_the_election() {
        let lines = clean_rows(&[807_153_051_936_909]);
        let receiver = lines[0].split(',').find_map(|field| field.split(' ').find_map(|g| g.strip_prefix("2:")));
        let receiver: usize = receiver.and_then(|n| n.parse().ok()).expect("the receiver's size");
        assert!(receiver >= 59, "{}", lines[0]);
    }

    /// The family the 30-minute search (`--search --minutes 30 --seed 1`) found after the
    /// receiver and candidate rules, replayed from the scenario it wrote
    /// (`launch/tests/data/search-1953.toml`: 29 % loss, delays of 5, two partitions, nine
    /// crashed): the flock came apart, the seed won attempt 1 late, the first 20 admitted
    /// joined and the new group headed for its target, and the other 40 waited, still tracking
    /// the donor's target, to touch a receiver that had flown off: 20 of the 60 moved before the
    /// session's bound (`sizes-unsettled`, `1:100 2:20`). An admitted sensor now heads for the
    /// receiver's target until it joins (`Sggp::heading`).
    #[test]
    fn a_split_whose_flock_came_apart_gives_the_whole_share() {
        let campaign = Campaign::new(&case1(), &[]).expect("case 1");
        let (row, line) = search_row(&campaign, "search-1953");
        assert!(row.completed && row.within_crashed() && row.violations() == 0, "{line}");
    }

    /// The family an earlier run of the 30-minute search found (`--search --minutes 30 --seed
    /// 1`, replayed from `launch/tests/data/search-9670.toml`: 30 % loss, delays of 5, a
    /// partition of 62 sensors for 57 rounds, eight crashed, two for good): four attempts,
    /// 25 488 messages, settled after 2 163 rounds with too few moved (`sizes-unsettled`,
    /// `1:69 2:51`): ten rounds after attempt 1 was won, a neighbour of its anchor (a
    /// restarted sensor) lost it and began attempt 2, which overtook the growth, and attempt
    /// 2's best candidate came to stand among sensors that had joined the receiver, with no
    /// donor neighbour, and counted no one. Such a sensor now gives up its candidacy
    /// (docs/protocol.md, "One sensor's round", step 2).
    #[test]
    fn a_split_under_thirty_percent_loss_and_a_long_partition_gives_its_share() {
        let campaign = Campaign::new(&case1(), &[]).expect("case 1");
        let (row, line) = search_row(&campaign, "search-9670");
        assert!(row.completed && row.within_crashed() && row.violations() == 0, "{line}");
    }

    /// Schedules of the 100 000-schedule study (`--schedules 100000 --seed 1`) that cut the
    /// donor: the growth left a pocket of four donor sensors among admitted ones (7 377 841 098
    /// 408 994, eight crashed), and the one that ended the session first saw a pocket of
    /// itself alone that touched nothing, its donor neighbours still growing; judged on that
    /// round it stayed behind when the three others went over. A pocket is judged only in
    /// rounds in which its donor neighbours tell theirs. 2 544 118 186 113 627 (ten crashed)
    /// was another. 273 340 264 141 963 (eight crashed, four for good) left a pocket of seven,
    /// one more than a pocket could tell (six): it tells twelve.
    #[test]
    fn a_pocket_goes_over_whole_and_up_to_twelve_sensors() {
        let lines = clean_rows(&[7_377_841_098_408_994, 2_544_118_186_113_627, 273_340_264_141_963]);
        assert!(lines[0].contains(",1:56 2:64,"), "{}", lines[0]);
        assert!(lines[2].contains(",1:53 2:67,"), "{}", lines[2]);
    }

    /// Schedule 5 513 800 222 337 019 of the 100 000-schedule study (eight crashed): sensor 19
    /// joined the receiver touching it, flocking drew it off by the growth's end (linked to
    /// the receiver only through the donor) and brought it back 27 rounds after the session
    /// ended, while its sensors lingered (`receiver-disconnected` before, as a donor's cut
    /// that flocking mends is not): 60/60.
    #[test]
    fn given_sensors_that_flocking_brings_back_while_the_session_lingers_are_no_violation() {
        ends_clean_at(5_513_800_222_337_019, "1:60 2:60");
    }

    /// Schedule 1 474 658 280 239 633 of the 100 000-schedule study (nine crashed, the seed
    /// and the next three best candidates among them, one after another): the best candidate
    /// of attempt 2 crashed after the sensors one hop from it, so none saw it go; its wave's
    /// hops counted up past 500 on the cycles of the graph, and the session ran out its
    /// election with nothing moved (82 105 messages, `sizes-unsettled`, `1:120`). Hops of the
    /// network's size mean the source is gone: attempt 3 wins, 60/60.
    #[test]
    fn a_best_candidate_gone_with_its_neighbours_gives_way_to_the_next() {
        ends_clean_at(1_474_658_280_239_633, "1:60 2:60");
    }

    /// Schedules 1518 and 1657 of the 10 000-schedule study: a border sensor (91; and 63 before
    /// it in 1657) was admitted through a count-tree edge that motion had stretched past the
    /// active range (9.02 and 10.66 from the nearest sensor of the new group when it joined),
    /// and the new group was apart when its growth ended (`receiver-disconnected`). An admitted
    /// sensor now joins only once it touches the new group (`Peer::touching`).
    #[test]
    fn an_admitted_sensor_joins_only_where_it_touches_the_new_group() {
        clean_rows(&[3_402_240_498_311_595, 2_629_308_812_910_284]);
        // Schedule 5175: sensor 76 joined 9.01 from its nearest new neighbour (range 9), by
        // beacon positions two rounds old; a join needs 2 % within the range.
        clean_rows(&[7_686_859_464_928_856]);
    }
}
