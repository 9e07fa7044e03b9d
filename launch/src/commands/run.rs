//! `flock run SCENARIO`: one world process and one process per sensor over iceoryx2, writing the
//! same run directory as `flock sim` plus `logs/`.

use crate::cli::RunArgs;
use crate::supervise::{Outcome, Role, Spawn, Supervisor};
use anyhow::Context;
use flock_agent::AgentStats;
use flock_ipc::{listener_limit, remove_run_files, RunId, RunLock, RunLockError, RunServices, RunShape};
use flock_model::scenario::load;
use flock_report::{create_run_directory, mark_incomplete, write_summary};
use flock_sim::{AgentFigures, LaunchReport, RunSummary};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Ctrl-C or SIGTERM stopped the run (exit status 130).
#[derive(Debug, thiserror::Error)]
#[error("interrupted; {0} is incomplete (see its file INCOMPLETE)")]
pub struct Interrupted(pub String);

/// The run completed but sensors died on the way (exit status 3).
#[derive(Debug, thiserror::Error)]
#[error("the run completed, but {0}")]
pub struct SensorsDied(pub String);

/// Runs the scenario over processes and prints where its outputs are.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let sim = &args.sim;
    let mut overrides = sim.scenario.all_overrides();
    if let Some(k) = sim.record_every {
        overrides.push(format!("output.record_every={k}"));
    }
    let scenario = load(&sim.scenario.scenario, &overrides)?;
    let initial = flock_model::initial::initial_states(&scenario)?;
    if let Some(c) = scenario.faults.crashes.iter().find(|c| c.round == 0) {
        let why = format!(
            "faults.crashes: sensor {} crashes in round 0, before its process takes part in any round; \
             under `flock run` a crash round is 1 or later",
            c.sensor
        );
        return Err(super::BadInput(format!("{}: {why}", sim.scenario.scenario.display())).into());
    }
    if sim.save_at.is_some() || sim.resume.is_some() || sim.threads.is_some() {
        let why = "--save-at, --resume and --threads are for in-process runs only; use `flock sim`";
        return Err(super::BadInput(why.to_string()).into());
    }
    let wait = args.wait;
    let run_id = match &args.run_id {
        Some(id) => RunId::new(id).map_err(|e| super::BadInput(format!("--run-id: {e}")))?,
        None => RunId::new(&default_run_id())?,
    };
    let n = scenario.sensors.count;
    if let Some(k) = args.max_listeners {
        let most = n.saturating_sub(1).max(1);
        if !(1..=most).contains(&k) {
            let why = format!(
                "--max-listeners {k}: must lie in [1, {most}] (a sensor is heard by at most the {most} others)"
            );
            return Err(super::BadInput(why).into());
        }
    }
    let world_host = match &args.hosts {
        Some(path) => Some(super::world_host::WorldHost::prepare(path, &scenario, &initial, run_id.as_str(), &args)?),
        None => None,
    };
    // The sensors this host runs: all of them, or its share of a run over several hosts.
    let own: Vec<flock_proto::AgentId> = match &world_host {
        Some(host) => host.own_sensors(),
        None => flock_proto::AgentId::all(n).collect(),
    };
    ensure_file_descriptors(n)?;
    let (world_bin, agent_bin) = (sibling("flock-world")?, sibling("flock-agent")?);
    let gateway_bin = match &world_host {
        Some(_) => Some(sibling("flock-gateway")?),
        None => None,
    };
    let lock = match RunLock::acquire(&run_id) {
        Ok(lock) => lock,
        Err(e @ (RunLockError::InUse { .. } | RunLockError::LiveNodes { .. })) => {
            return Err(super::BadInput(e.to_string()).into())
        }
        Err(e) => return Err(e.into()),
    };
    let dir = create_run_directory(sim.out.as_deref(), &scenario, &overrides, sim.force)
        .context("creating the run directory")?;
    mark_incomplete(&dir).with_context(|| format!("writing in {}", dir.display()))?;
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    remove_run_files(&run_id).context("removing files of an earlier run with the same id")?;

    let max_listeners = match args.max_listeners {
        Some(k) => k,
        None => listener_limit(n, densest_neighbourhood(&scenario, &initial)),
    };
    let shape = RunShape {
        sensors: n,
        targets: scenario.targets.len(),
        obstacles: scenario.obstacles.len(),
        sensing: scenario.sensing,
        max_listeners,
        events: wait.notifies(),
    };
    let shared = flock_ipc::RunArgs {
        run: run_id.as_str().to_string(),
        scenario: sim.scenario.scenario.clone(),
        overrides: overrides.clone(),
        wait,
        pace: args.pace,
        max_listeners,
        await_services: true,
    };
    // The processes start first, each blocked on this pipe as its stdin, while the launcher
    // holds few file descriptors (each process inherits the launcher's table); then the
    // launcher makes the services and writes one byte per process.
    let (go, mut go_writer) = std::io::pipe().context("making the go pipe")?;
    let go = std::sync::Arc::new(go);
    tracing::info!(dir = %dir.display(), run = run_id.as_str(), sensors = n, "multi-process run starts");
    let started = Instant::now();
    // What processes before the run used (a build that `exec`ed this launcher, say) is not the run's.
    let cpu_before = children_cpu_seconds();
    let launched_at_us =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_micros());
    let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
    let outcome = runtime.block_on(async {
        let mut supervisor = Supervisor::new(dir.join("trajectory.csv"));
        let world_args = flock_world::WorldArgs {
            run: shared.clone(),
            out: dir.clone(),
            deadline_ms: args.deadline_ms,
            missed_deadlines: flock_world::MISSED_DEADLINES,
            startup_timeout_s: flock_world::STARTUP_TIMEOUT_S,
            launched_at_us: Some(launched_at_us),
            stop_when_settled: args.stop_when_settled,
        };
        let log = logs.join("world.log");
        let world =
            Spawn { role: Role::World, program: world_bin, args: world_args.to_args(), log, go: Some(go.clone()) };
        let world_pid = supervisor.start(&world)?;
        let agent = |id, life| Spawn::agent(&agent_bin, &shared, &logs, world_pid, id, life, &go);
        let mut processes = 1;
        if let (Some(host), Some(program)) = (&world_host, &gateway_bin) {
            supervisor.start(&host.gateway(program, &shared, &logs, world_pid, &go)?)?;
            processes += 1;
        }
        for &id in &own {
            supervisor.start(&agent(id, 0))?;
            processes += 1;
        }
        // Every process of the run is waiting: make the services, then let them go (a failure
        // closes the pipe with no byte in it, and they end without opening anything).
        let services = RunServices::create(&run_id, &shape).with_context(|| {
            format!("making the services of run {} (another process made one first?)", run_id.as_str())
        })?;
        tracing::info!(services = services.count(), "services made");
        use std::io::Write;
        go_writer.write_all(&vec![1u8; processes]).context("letting the run's processes go")?;
        drop(go_writer);
        // The fault schedule's crashes, in order of round: the end of each is expected, and a
        // restart starts a fresh process as soon as the old one has ended.
        let mut crashes = scenario.faults.crashes.clone();
        crashes.sort_by_key(|c| c.round);
        let mut lives = std::collections::BTreeMap::new();
        for c in &crashes {
            let life: &mut usize = lives.entry(c.sensor).or_default();
            *life += 1;
            supervisor.expect_crash(c.sensor, c.restart_round.map(|_| agent(c.sensor, *life)));
        }
        let declared_dead = || match handed_over_summary(&dir) {
            Ok(Some(summary)) => summary.deaths.iter().map(|d| d.sensor).collect(),
            _ => Vec::new(),
        };
        let report = super::finished::Report::of(sim.quiet, sim.json);
        let watcher = tokio::spawn(watch_progress(dir.clone(), report.shows_progress(), args.pace));
        let outcome =
            supervisor.supervise(&|| services.outsiders(), &|id| reclaim_sensor(&run_id, id), &declared_dead).await;
        watcher.abort();
        let _ = watcher.await;
        flock_ipc::RunProgress::remove(&dir);
        drop(services);
        outcome
    });
    let removed = remove_run_files(&run_id).context("removing the run's shared-memory files")?;
    drop(lock);
    tracing::info!(removed, "run files removed");
    let outcome = outcome?;
    let wall = started.elapsed().as_secs_f64();
    let cpu = children_cpu_seconds() - cpu_before;
    let report = super::finished::Report::of(sim.quiet, sim.json);
    finish(&dir, &outcome, (wall, cpu), n, world_host.as_ref(), report)
}

/// Writes `summary.json` once, from the world's summary of the run and what only the launcher
/// measures (`cpu`: the CPU seconds of the run's processes; the sensors' own figures,
/// outsiders), and reports how the run ended.
fn finish(
    dir: &Path,
    outcome: &Outcome,
    (wall, cpu): (f64, f64),
    n: usize,
    world_host: Option<&super::world_host::WorldHost>,
    report: super::finished::Report,
) -> anyhow::Result<()> {
    let hosts = world_host.map(|host| host.report(&dir.join("logs")));
    if let Some(hosts) = &hosts {
        super::world_host::write_crossings(dir, hosts)?;
        for (host, round) in &hosts.lost {
            eprintln!("flock run: host {host} was lost in round {round}: its sensors were declared dead");
        }
    }
    let summary = match handed_over_summary(dir)? {
        Some(mut summary) => {
            let stats = agent_stats(&dir.join("logs"), n);
            let rejected = crate::suspects::reject_report(&stats);
            if let Some(mp) = summary.multi_process.clone() {
                let signs = crate::suspects::Signs::of(&summary, &mp, &rejected, &outcome.ignored_sigterm);
                for line in signs.news() {
                    eprintln!("flock run: {line}");
                }
                let misbehaved =
                    (stats.iter()).filter_map(|(id, s)| s.misbehaved.map(|m| (id.to_string(), m))).collect();
                let launch = LaunchReport {
                    launch_wall_seconds: wall,
                    cpu_seconds_all_processes: cpu,
                    cpu_cores_busy: cpu / wall.max(1e-9),
                    processes_killed_at_end: outcome.killed,
                    agents: agent_figures(&stats),
                    outsiders: outcome.outsiders.iter().map(|o| o.to_string()).collect(),
                    rejected,
                    suspects: signs.suspects(),
                    misbehaved,
                    ignored_sigterm: outcome.ignored_sigterm.iter().map(|(_, how)| how.clone()).collect(),
                    declared_dead_killed: outcome.declared_dead_killed.clone(),
                    hosts: hosts.clone(),
                };
                if let Some(mp) = summary.multi_process.as_mut() {
                    mp.launch = Some(launch);
                }
            }
            write_summary(dir, &summary).with_context(|| format!("writing {}", dir.join("summary.json").display()))?;
            let handed = dir.join(flock_world::HANDED_OVER_SUMMARY);
            std::fs::remove_file(&handed).with_context(|| format!("removing {}", handed.display()))?;
            Some(summary)
        }
        None => None,
    };
    if outcome.interrupted || summary.as_ref().is_some_and(|s| !s.completed) {
        // Ctrl-C, or the world was stopped by a signal of its own: it ended the run after a
        // complete tick.
        return Err(Interrupted(dir.display().to_string()).into());
    }
    let summary = match summary {
        Some(summary) if outcome.world_finished => summary,
        _ => {
            // Each failure was reported, with its log, when it happened.
            // A gateway that gave up (a host never connected, or refused) says why last.
            let why = (outcome.failures.iter())
                .filter(|f| f.role == Role::Gateway)
                .find_map(|f| f.tail.lines().rev().find_map(|l| l.split_once(" ERROR ").map(|(_, e)| e.to_string())));
            if let Some(why) = why {
                let why = why.split_once(": ").map_or(why.as_str(), |(_, e)| e).to_string();
                anyhow::bail!("the run over several hosts did not start: {why}; {} is incomplete", dir.display());
            }
            let who: Vec<String> = outcome.failures.iter().map(|f| f.role.to_string()).collect();
            let ending = match outcome.orphans_exited_within {
                Some(t) => format!("every sensor exited by itself {} ms after the world", t.as_millis()),
                None => format!("{} processes had to be killed", outcome.killed),
            };
            anyhow::bail!(
                "the world did not finish; {} is incomplete; died: {}; {ending}",
                dir.display(),
                who.join(", ")
            );
        }
    };
    report.print(dir, &summary)?;
    if !outcome.outsiders.is_empty() {
        let who: Vec<String> = outcome.outsiders.iter().map(|o| o.to_string()).collect();
        anyhow::bail!("the run completed, but processes outside it attached to its services: {}", who.join("; "));
    }
    let lost = hosts.as_ref().map(|h| h.lost.clone()).unwrap_or_default();
    let dead = dead_sensors(outcome, &summary, world_host.filter(|_| !lost.is_empty()).map(|h| (&h.plan, &lost)));
    if !dead.0.is_empty() {
        let (named, count) = dead;
        return Err(SensorsDied(format!("{} died: {}", super::plural(count, "sensor"), named.join("; "))).into());
    }
    if outcome.killed > 0 {
        anyhow::bail!("{} processes did not exit after the run and were killed", outcome.killed);
    }
    Ok(())
}

/// Draws the run's progress bar from the world's progress file (ticks, ticks/s, deaths, late
/// controls) until aborted, and under real-time pace warns (at most every 5 s) when ticks end
/// after their due time: the run then goes slower than real time.
async fn watch_progress(dir: PathBuf, show: bool, pace: flock_ipc::Pace) {
    let bar = super::sim::progress_bar(0, !show);
    let _clear = ClearOnDrop(bar.clone());
    let mut warned: Option<Instant> = None;
    let mut late_then = 0;
    loop {
        tokio::time::sleep(flock_ipc::PROGRESS_EVERY).await;
        let Some(p) = flock_ipc::RunProgress::read(&dir) else { continue };
        bar.set_length(p.total);
        bar.set_position(p.ticks);
        bar.set_message(format!("{}, {} late", super::plural(p.deaths as usize, "death"), p.late_controls));
        let behind = std::time::Duration::from_micros(p.behind_us);
        let late = p.late_controls > late_then || behind > std::time::Duration::from_millis(10);
        if pace == flock_ipc::Pace::Realtime && late && warned.is_none_or(|t| t.elapsed().as_secs() >= 5) {
            warned = Some(Instant::now());
            late_then = p.late_controls;
            bar.suspend(|| {
                eprintln!(
                    "flock run: warning: real-time pace is not kept: tick {} of {} ended {:.0} ms after its due time, {} controls late so far",
                    p.ticks, p.total, behind.as_secs_f64() * 1e3, p.late_controls
                )
            });
        }
    }
}

/// Clears a progress bar when the task drawing it ends (an abort drops it).
struct ClearOnDrop(indicatif::ProgressBar);

impl Drop for ClearOnDrop {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}

/// Removes what sensor `id`'s ended process of run `run` left in shared memory, so that its
/// fresh process (a restart) can take the ports of the one that crashed.
fn reclaim_sensor(run: &RunId, id: flock_proto::AgentId) {
    let name = flock_ipc::agent_node_name(id);
    match flock_ipc::reclaim_node(run, &name, std::time::Duration::from_secs(5)) {
        Ok(true) => {}
        Ok(false) => tracing::warn!(sensor = %id, "the crashed process's node is still listed after 5 s"),
        Err(e) => tracing::warn!(sensor = %id, "removing the resources of the crashed process: {e}"),
    }
}

/// The summary the world process left in `dir` when it ended the run (completed or stopped by
/// a signal); `None` if it left none (it died).
fn handed_over_summary(dir: &Path) -> anyhow::Result<Option<RunSummary>> {
    let path = dir.join(flock_world::HANDED_OVER_SUMMARY);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    let summary = serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    Ok(Some(summary))
}

/// Every sensor that died, once each, with how: its process's end as the launcher saw it and
/// the world's declaration (`deaths` of the summary: a process gone, or one silent for too many
/// deadlines, which then exits by itself when it wakes).
///
/// The sensors of a host lost in a run over several hosts (`lost`: its name and round) are
/// named once, together, as that host's.
fn dead_sensors(
    outcome: &Outcome,
    summary: &RunSummary,
    lost: Option<(&flock_gateway::Plan, &std::collections::BTreeMap<String, u64>)>,
) -> (Vec<String>, usize) {
    let mut how: std::collections::BTreeMap<u32, Vec<String>> = std::collections::BTreeMap::new();
    for f in &outcome.failures {
        if let Role::Agent(id) = f.role {
            how.entry(id.0).or_default().push(f.status.clone());
        }
    }
    for d in summary.deaths.iter().filter(|d| d.reason != flock_sim::CRASHED) {
        how.entry(d.sensor.0).or_default().push(format!("declared dead at tick {}: {}", d.tick, d.reason));
    }
    let (mut named, count) = (Vec::new(), how.len());
    if let Some((plan, lost)) = lost {
        for (host, round) in lost {
            let Some(h) = plan.host_named(host) else { continue };
            let sensors: Vec<u32> = plan.sensors_of(h).map(|id| id.0).filter(|id| how.remove(id).is_some()).collect();
            named.push(format!("the {} of host {host}, lost in round {round}", super::plural(sensors.len(), "sensor")));
        }
    }
    named.extend(how.into_iter().map(|(id, how)| format!("sensor {id} ({})", how.join(", "))));
    (named, count)
}

/// The figures every sensor process wrote at its end (`agent-<id>.json`, and
/// `agent-<id>.restart-<k>.json` of restarted ones), by sensor; a process killed by someone
/// else wrote none.
fn agent_stats(logs: &Path, n: usize) -> Vec<(flock_proto::AgentId, AgentStats)> {
    let mut all = Vec::new();
    for id in flock_proto::AgentId::all(n) {
        let read = |name: String| std::fs::read_to_string(logs.join(name)).ok();
        let first = read(format!("agent-{id}.json"));
        let restarts = (1..).map_while(|k| read(format!("agent-{id}.restart-{k}.json")));
        let lives = first.into_iter().chain(restarts);
        all.extend(lives.filter_map(|text| serde_json::from_str(&text).ok()).map(|s| (id, s)));
    }
    all
}

/// Peak memory and ports of the sensor processes, from the figures each wrote at its end.
fn agent_figures(all: &[(flock_proto::AgentId, AgentStats)]) -> AgentFigures {
    let stats: Vec<&AgentStats> = all.iter().map(|(_, s)| s).collect();
    let reported = stats.len();
    AgentFigures {
        reported,
        peak_rss_kb_max: stats.iter().map(|s| s.peak_rss_kb).max().unwrap_or(0),
        peak_rss_kb_mean: if reported > 0 {
            stats.iter().map(|s| s.peak_rss_kb).sum::<u64>() as f64 / reported as f64
        } else {
            0.0
        },
        ports_opened: stats.iter().map(|s| s.ports_opened).sum(),
        // A fold from +0.0: an empty sum of floats is -0.0.
        ms_opening_ports: stats.iter().map(|s| s.opening_ms).fold(0.0, |a, b| a + b),
    }
}

/// Open files the world process holds per sensor: nine of its own (five for the observation
/// publisher, two for the control, two for the `tick` event) and three per control block of
/// [`flock_ipc::CONTROL_BLOCK`] sensors (measured 4 615 at 500 sensors); and besides them.
fn world_files(n: usize) -> u64 {
    9 * n as u64 + 3 * flock_ipc::control_blocks(n) as u64 + WORLD_FILES_BESIDES
}
const WORLD_FILES_BESIDES: u64 = 256;

/// Makes sure the processes may open the files a run of `n` sensors needs (the world holds the
/// most): raises the soft limit to the hard one if that suffices (the processes inherit it),
/// refuses the run with the numbers and the way out if not.
fn ensure_file_descriptors(n: usize) -> anyhow::Result<()> {
    use nix::sys::resource::{getrlimit, setrlimit, Resource};
    let needed = world_files(n);
    let (soft, hard) = getrlimit(Resource::RLIMIT_NOFILE)?;
    if needed > hard {
        let most = (1..=n).rev().find(|&m| world_files(m) <= hard).unwrap_or(0);
        return Err(super::BadInput(format!(
            "flock run of {n} sensors needs about {needed} open files in its world process (9 per sensor and 3 per block of {} sensors), but this machine allows {hard} (`ulimit -Hn`): raise the hard limit, run at most {most} sensors, or use `flock sim`", flock_ipc::CONTROL_BLOCK
        ))
        .into());
    }
    if needed > soft {
        setrlimit(Resource::RLIMIT_NOFILE, hard, hard)?;
        tracing::info!(from = soft, to = hard, "raised the limit of open files");
    }
    Ok(())
}

/// The largest number of radio neighbours of one sensor at tick 0.
fn densest_neighbourhood(
    scenario: &flock_model::scenario::Scenario,
    initial: &[flock_model::initial::InitialState],
) -> usize {
    let world = flock_model::World::new(scenario.world_config(), initial);
    world.observations().iter().map(|o| o.radio.len()).max().unwrap_or(0)
}

/// CPU time (user + system) of every child process that has ended (and of every process
/// this one replaced by `exec`, and their children).
pub(crate) fn children_cpu_seconds() -> f64 {
    use nix::sys::resource::{getrusage, UsageWho};
    match getrusage(UsageWho::RUSAGE_CHILDREN) {
        Ok(usage) => {
            let seconds = |t: nix::sys::time::TimeVal| t.tv_sec() as f64 + t.tv_usec() as f64 * 1e-6;
            seconds(usage.user_time()) + seconds(usage.system_time())
        }
        Err(_) => 0.0,
    }
}

/// `r<pid>-<microseconds>`: unique on this machine, within the 32 characters of a run id.
fn default_run_id() -> String {
    let micros = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_micros());
    format!("r{}-{}", std::process::id(), micros % 10_000_000_000)
}

/// The program `name` next to this executable (`FLOCK_BIN_DIR` overrides the folder).
pub(crate) fn sibling(name: &str) -> anyhow::Result<PathBuf> {
    let dir = match std::env::var_os("FLOCK_BIN_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => std::env::current_exe()?.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    let path = dir.join(name);
    anyhow::ensure!(
        path.is_file(),
        "{} not found (build it with `cargo build --release -p flock-launch`, or set FLOCK_BIN_DIR)",
        path.display()
    );
    Ok(path)
}
