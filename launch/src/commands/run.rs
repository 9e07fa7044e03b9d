//! `flock run SCENARIO`: one world process and one process per sensor over iceoryx2, writing the
//! same run directory as `flock sim` plus `logs/`.

use crate::cli::RunArgs;
use crate::supervise::{Outcome, Role, Spawn, Supervisor};
use anyhow::Context;
use flock_ipc::{listener_limit, remove_run_files, RunId};
use flock_model::scenario::load;
use flock_report::create_run_directory;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Ctrl-C or SIGTERM stopped the run (exit status 130).
#[derive(Debug, thiserror::Error)]
#[error("interrupted; every process of the run was stopped; {0} is incomplete")]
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
    anyhow::ensure!(
        !scenario.faults.any(),
        "{}: the [faults] table is injected by the in-process runtime only; run it with `flock sim`",
        sim.scenario.scenario.display()
    );
    let wait = args.wait;
    let run_id = match &args.run_id {
        Some(id) => RunId::new(id)?,
        None => RunId::new(&default_run_id())?,
    };
    let (world_bin, agent_bin) = (sibling("flock-world")?, sibling("flock-agent")?);
    let dir = create_run_directory(sim.out.as_deref(), &scenario).context("creating the run directory")?;
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    remove_run_files(&run_id).context("removing files of an earlier run with the same id")?;

    let mut shared = vec![
        "--run".to_string(),
        run_id.as_str().to_string(),
        "--scenario".to_string(),
        sim.scenario.scenario.display().to_string(),
        "--wait".to_string(),
        wait.name().to_string(),
        "--pace".to_string(),
        args.pace.name().to_string(),
    ];
    for o in &overrides {
        shared.extend(["--set".to_string(), o.clone()]);
    }
    let n = scenario.sensors.count;
    let listeners = match args.max_listeners {
        Some(k) => k.max(1),
        None => listener_limit(n, densest_neighbourhood(&scenario, &initial)),
    };
    shared.extend(["--max-listeners".to_string(), listeners.to_string()]);
    tracing::info!(dir = %dir.display(), run = run_id.as_str(), sensors = n, "multi-process run starts");
    let started = Instant::now();
    let launched_at_us =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_micros());
    let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
    let outcome = runtime.block_on(async {
        let mut supervisor = Supervisor::new(dir.join("trajectory.csv"));
        let mut world_args = shared.clone();
        world_args.extend([
            "--out".to_string(),
            dir.display().to_string(),
            "--deadline-ms".to_string(),
            args.deadline_ms.to_string(),
            "--launched-at-us".to_string(),
            launched_at_us.to_string(),
        ]);
        let world = Spawn { role: Role::World, program: world_bin, args: world_args, log: logs.join("world.log") };
        let world_pid = supervisor.start(&world)?;
        for id in flock_proto::AgentId::all(n) {
            let mut agent_args = shared.clone();
            agent_args.extend([
                "--id".to_string(),
                id.to_string(),
                "--world-pid".to_string(),
                world_pid.to_string(),
                "--ports-record".to_string(),
                logs.join(format!("agent-{id}.ports.csv")).display().to_string(),
                "--stats".to_string(),
                logs.join(format!("agent-{id}.json")).display().to_string(),
            ]);
            let log = logs.join(format!("agent-{id}.log"));
            supervisor.start(&Spawn { role: Role::Agent(id), program: agent_bin.clone(), args: agent_args, log })?;
        }
        supervisor.supervise().await
    });
    let removed = remove_run_files(&run_id).context("removing the run's shared-memory files")?;
    tracing::info!(removed, "run files removed");
    let outcome = outcome?;
    let wall = started.elapsed().as_secs_f64();
    finish(&dir, &outcome, wall, n, sim.quiet)
}

/// Reports how the run ended; amends `summary.json` with the CPU the processes used.
fn finish(dir: &Path, outcome: &Outcome, wall: f64, n: usize, quiet: bool) -> anyhow::Result<()> {
    if outcome.interrupted {
        return Err(Interrupted(dir.display().to_string()).into());
    }
    if !outcome.world_finished {
        let mut text = String::new();
        for f in &outcome.failures {
            text.push_str(&f.to_string());
        }
        match outcome.orphans_exited_within {
            Some(t) => text.push_str(&format!("every sensor exited by itself {} ms after the world\n", t.as_millis())),
            None => text.push_str(&format!("{} processes had to be killed\n", outcome.killed)),
        }
        anyhow::bail!("the world did not finish; {} is incomplete\n{text}", dir.display());
    }
    let summary_path = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary_path).with_context(|| format!("reading {}", summary_path.display()))?;
    let mut summary: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", summary_path.display()))?;
    let cpu = children_cpu_seconds();
    if let Some(mp) = summary.get_mut("multi_process").and_then(|v| v.as_object_mut()) {
        mp.insert("launch_wall_seconds".into(), wall.into());
        mp.insert("cpu_seconds_all_processes".into(), cpu.into());
        mp.insert("cpu_cores_busy".into(), (cpu / wall.max(1e-9)).into());
        mp.insert("processes_killed_at_end".into(), outcome.killed.into());
        mp.insert("agents".into(), agent_figures(&dir.join("logs"), n));
    }
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)? + "\n")
        .with_context(|| format!("writing {}", summary_path.display()))?;
    if !quiet {
        println!("run directory: {}", dir.display());
        println!("{}", serde_json::to_string_pretty(&summary)?);
    }
    if !outcome.failures.is_empty() {
        let who: Vec<String> = outcome.failures.iter().map(|f| f.role.to_string()).collect();
        return Err(SensorsDied(format!("{} died: {}", who.len(), who.join(", "))).into());
    }
    if outcome.killed > 0 {
        anyhow::bail!("{} processes did not exit after the run and were killed", outcome.killed);
    }
    Ok(())
}

/// Peak memory and ports of the sensor processes, from the figures each wrote at its end.
fn agent_figures(logs: &Path, n: usize) -> serde_json::Value {
    let mut rss = Vec::new();
    let (mut opened, mut opening_ms) = (0u64, 0.0);
    for id in 0..n {
        let Ok(text) = std::fs::read_to_string(logs.join(format!("agent-{id}.json"))) else { continue };
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else { continue };
        rss.push(v["peak_rss_kb"].as_u64().unwrap_or(0));
        opened += v["ports_opened"].as_u64().unwrap_or(0);
        opening_ms += v["opening_ms"].as_f64().unwrap_or(0.0);
    }
    let reported = rss.len();
    let max = rss.iter().copied().max().unwrap_or(0);
    let mean = if reported > 0 { rss.iter().sum::<u64>() as f64 / reported as f64 } else { 0.0 };
    serde_json::json!({
        "reported": reported,
        "peak_rss_kb_max": max,
        "peak_rss_kb_mean": mean,
        "ports_opened": opened,
        "ms_opening_ports": opening_ms,
    })
}

/// The largest number of radio neighbours of one sensor at tick 0.
fn densest_neighbourhood(
    scenario: &flock_model::scenario::Scenario,
    initial: &[flock_model::initial::InitialState],
) -> usize {
    let world = flock_model::World::new(scenario.world_config(), initial);
    world.observations().iter().map(|o| o.radio.len()).max().unwrap_or(0)
}

/// CPU time (user + system) of every child process that has ended.
fn children_cpu_seconds() -> f64 {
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
fn sibling(name: &str) -> anyhow::Result<PathBuf> {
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
