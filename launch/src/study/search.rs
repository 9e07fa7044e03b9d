//! `flock study faults --search`: an evolutionary hunt for the worst fault schedules of the
//! study's model (loss, duplicates, delay, reordering, up to 10 % crashes with restarts, the
//! seed among them, partitions). Each generation mutates the worst schedules found so far and
//! keeps the worst of old and new; a schedule is the worse the more invariants it violates,
//! if its split never completes, if its sizes end off the shares by more than the crashed,
//! and the more rounds the protocol takes to settle. Every schedule is a forked run of the
//! study ([`super::faults::Campaign`]); `search.csv` lists them all, `search.md` the worst,
//! and `failures/` holds the scenario of every one that broke something.

use super::faults::{
    csv_header, csv_line, schedule, schedule_seed, write_failure, Campaign, Draws, Row, CRASH_WINDOW, MAX_CRASHED,
    MAX_DELAY, MAX_DUPLICATE, MAX_LOSS,
};
use crate::cli::FaultsArgs;
use anyhow::Context;
use flock_model::scenario::{CrashSpec, FaultsSpec, PartitionSpec};
use flock_proto::AgentId;
use std::fmt::Write as _;
use std::path::Path;

/// One schedule the search ran, and how bad it was.
struct Found {
    generation: u64,
    score: f64,
    row: Row,
}

/// How bad a schedule's outcome is: broken invariants first, then a split that never
/// completes, then sizes off the shares by more than the crashed, then rounds to settle.
fn score(r: &Row, never_settled: u64) -> f64 {
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    1e6 * r.violations() as f64
        + 1e5 * flag(!r.completed)
        + 1e4 * flag(!r.within_crashed())
        + r.settled.unwrap_or(never_settled) as f64
}

/// Whether the outcome broke something the protocol promises.
fn broke(r: &Row) -> bool {
    r.violations() > 0 || !r.completed || !r.within_crashed()
}

/// The worst `size` schedules found, by score, keeping the first of those with the same
/// outcome (rounds to complete and to settle, messages, sizes).
fn parents(all: &[Found], size: usize) -> Vec<&Found> {
    let mut ranked = by_score(all);
    let mut seen = std::collections::BTreeSet::new();
    ranked.retain(|f| seen.insert((f.row.rounds, f.row.settled, f.row.protocol_messages, f.row.sizes.clone())));
    ranked.truncate(size);
    ranked
}

/// Every schedule found, the worst first (ties: the earlier schedule).
fn by_score(all: &[Found]) -> Vec<&Found> {
    let mut ranked: Vec<&Found> = all.iter().collect();
    ranked.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.row.index.cmp(&b.row.index)));
    ranked
}

/// A mutation of `parent` within the study's fault model: rates nudged, a crash added,
/// removed, moved or given a restart, the seed crashed, a partition added, or the fault seed
/// drawn anew.
fn mutate(parent: &FaultsSpec, campaign: &Campaign, draws: &mut Draws) -> FaultsSpec {
    let mut f = parent.clone();
    let n = campaign.base.sensors.count;
    let split = campaign.split;
    let nudge = |x: f64, max: f64, d: &mut Draws| (x + (d.unit() - 0.5) * 0.2 * max).clamp(0.0, max);
    for _ in 0..=draws.below(2) {
        match draws.below(9) {
            0 => f.loss = nudge(f.loss, MAX_LOSS, draws),
            1 => f.duplicate = nudge(f.duplicate, MAX_DUPLICATE, draws),
            2 => f.max_delay_rounds = (f.max_delay_rounds + draws.below(3)).saturating_sub(1).min(MAX_DELAY),
            3 => f.reorder = !f.reorder,
            4 if (f.crashes.len() as f64) < (n as f64 * MAX_CRASHED).floor() => {
                let sensor = match (campaign.seed_sensor, draws.unit() < 0.3) {
                    (Some(seed), true) => seed,
                    _ => AgentId(draws.below(n as u64) as u32),
                };
                if f.crashes.iter().all(|c| c.sensor != sensor) {
                    let round = split + draws.below(2 * CRASH_WINDOW);
                    let restart_round = (draws.unit() < 0.3).then(|| round + 1 + draws.below(200));
                    f.crashes.push(CrashSpec { sensor, round, restart_round });
                }
            }
            5 if !f.crashes.is_empty() => {
                let k = draws.below(f.crashes.len() as u64) as usize;
                f.crashes.remove(k);
            }
            6 if !f.crashes.is_empty() => {
                let k = draws.below(f.crashes.len() as u64) as usize;
                let c = &mut f.crashes[k];
                let shift = draws.below(41) as i64 - 20;
                let round = (c.round as i64 + shift).max(split as i64) as u64;
                c.restart_round = match c.restart_round {
                    Some(r) if draws.unit() < 0.5 => Some(r.max(round + 1)),
                    Some(_) => None,
                    None => Some(round + 1 + draws.below(200)),
                };
                c.round = round;
            }
            7 if f.partitions.len() < 2 => f.partitions.push(partition(campaign, draws)),
            _ => f.seed = Some(draws.next_u64() >> 11),
        }
    }
    f
}

/// A partition along a random line through the centre of the network at the split, for 1 to
/// 100 rounds within the first crash window.
fn partition(campaign: &Campaign, draws: &mut Draws) -> PartitionSpec {
    let q = campaign.before_split.world().positions();
    let centre = q.iter().fold(flock_core::Vec2::zeros(), |a, p| a + p) / q.len().max(1) as f64;
    let angle = draws.unit() * std::f64::consts::TAU;
    let normal = flock_core::Vec2::new(angle.cos(), angle.sin());
    let side = (0..q.len()).filter(|&i| (q[i] - centre).dot(&normal) > 0.0).map(AgentId::of_index).collect();
    let start_round = campaign.split + draws.below(CRASH_WINDOW);
    PartitionSpec { start_round, end_round: start_round + 1 + draws.below(100), side }
}

/// Runs the search and writes its outputs to `out`.
pub fn run(campaign: &Campaign, args: &FaultsArgs, out: &Path) -> anyhow::Result<()> {
    let n = campaign.base.sensors.count;
    let never_settled = campaign.base.steps() - campaign.split;
    let size = args.population.max(2);
    let started = std::time::Instant::now();
    let mut draws = Draws(args.seed ^ 0x5EA5_C4ED);
    let mut next_index = 0u64;
    let mut all: Vec<Found> = Vec::new();
    let evaluate = |generation: u64, jobs: Vec<(u64, FaultsSpec)>| -> anyhow::Result<Vec<Found>> {
        let results = super::parallel(&jobs, args.options.jobs, |(index, faults)| {
            let scenario = campaign.scenario(faults.clone());
            let row = campaign.run(*index, &scenario)?;
            if broke(&row) {
                write_failure(out, &format!("search-{index}"), &scenario)?;
            }
            Ok::<Found, anyhow::Error>(Found { generation, score: score(&row, never_settled), row })
        });
        results.into_iter().collect()
    };
    let first: Vec<(u64, FaultsSpec)> = (0..size as u64)
        .map(|i| (i, schedule(schedule_seed(args.seed, i), n, campaign.split, campaign.seed_sensor)))
        .collect();
    next_index += size as u64;
    all.extend(evaluate(0, first)?);
    let mut generation = 0;
    while started.elapsed().as_secs_f64() < args.minutes * 60.0 {
        generation += 1;
        // The worst `size` so far, one per outcome (schedules that differ only in what
        // changes nothing would fill the population), are the parents; each child mutates the
        // worse of two drawn at random.
        let ranked = parents(&all, size);
        let children: Vec<(u64, FaultsSpec)> = (0..size as u64)
            .map(|k| {
                let (a, b) = (draws.below(size as u64) as usize, draws.below(size as u64) as usize);
                let parent = ranked[a.min(b).min(ranked.len() - 1)];
                (next_index + k, mutate(&parent.row.faults, campaign, &mut draws))
            })
            .collect();
        next_index += size as u64;
        let found = evaluate(generation, children)?;
        if !args.options.quiet {
            let worst = found.iter().map(|f| f.score).fold(0.0, f64::max);
            let broken = found.iter().filter(|f| broke(&f.row)).count();
            let (elapsed, budget) = (started.elapsed().as_secs_f64(), args.minutes * 60.0);
            eprintln!(
                "[generation {generation}, {}, {} left] worst score {worst:.0}, {broken} broke something",
                super::progress::seconds(elapsed),
                super::progress::seconds(budget - elapsed)
            );
        }
        all.extend(found);
    }
    let seconds = started.elapsed().as_secs_f64();
    let mut text = format!("generation,score,{}\n", csv_header());
    for f in &all {
        let _ = writeln!(text, "{},{:.0},{}", f.generation, f.score, csv_line(&f.row));
    }
    std::fs::write(out.join("search.csv"), text).context("writing search.csv")?;
    let table = markdown(&all, campaign, args, generation, seconds);
    std::fs::write(out.join("search.md"), &table).context("writing search.md")?;
    println!("{table}");
    println!("study directory: {}", out.display());
    Ok(())
}

fn markdown(all: &[Found], campaign: &Campaign, args: &FaultsArgs, generations: u64, seconds: f64) -> String {
    let mut t = String::new();
    let broken: Vec<&Found> = all.iter().filter(|f| broke(&f.row)).collect();
    let _ = writeln!(
        t,
        "Search for the worst fault schedules of `{}` (study seed {}, population {}): {} schedules in {generations} generations, {seconds:.0} s.\n",
        campaign.base.name,
        args.seed,
        args.population,
        all.len()
    );
    let _ = writeln!(t, "| figure | value |\n| --- | --- |");
    let _ = writeln!(t, "| schedules that broke something | {} |", broken.len());
    let count = |f: &dyn Fn(&Row) -> bool| all.iter().filter(|x| f(&x.row)).count();
    let _ = writeln!(t, "| with an invariant violation | {} |", count(&|r| r.violations() > 0));
    let _ = writeln!(t, "| split never completed | {} |", count(&|r| !r.completed));
    let _ = writeln!(t, "| sizes off the shares by more than the crashed | {} |", count(&|r| !r.within_crashed()));
    let most = all.iter().filter_map(|f| f.row.settled).max().unwrap_or(0);
    let _ = writeln!(t, "| most rounds to settle | {most} |");
    let ranked = by_score(all);
    let _ = writeln!(t, "\nThe ten worst (`failures/search-<schedule>.toml` replays each with `flock sim`):\n");
    let _ = writeln!(t, "| schedule | generation | score | row of faults.csv |\n| --- | --- | --- | --- |");
    for f in ranked.iter().take(10) {
        let _ = writeln!(t, "| {} | {} | {:.0} | `{}` |", f.row.index, f.generation, f.score, csv_line(&f.row));
    }
    t
}
