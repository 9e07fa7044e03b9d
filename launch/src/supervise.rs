//! Supervising the processes of a multi-process run: spawn the world and the sensors with
//! their logs in `logs/`, watch them, forward Ctrl-C and SIGTERM, and report any process that
//! dies unexpectedly with its id and the tail of its log.

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use std::path::{Path, PathBuf};
use std::process::{ExitStatus, Stdio};
use std::time::{Duration, Instant};
use tokio::process::{Child, Command};
use tokio::sync::mpsc;

/// How long sensors may take to finish after the world has written its outputs.
const FINISH_GRACE: Duration = Duration::from_secs(10);

/// How long processes get between SIGTERM and SIGKILL.
const TERM_GRACE: Duration = Duration::from_secs(2);

/// How long sensors get to notice by themselves that the world died.
const ORPHAN_GRACE: Duration = Duration::from_secs(1);

/// Lines of a log shown when its process dies.
const TAIL_LINES: usize = 15;

/// One process of the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The world.
    World,
    /// Sensor `id`.
    Agent(flock_proto::AgentId),
    /// The host's gateway of a run over several hosts.
    Gateway,
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Role::World => write!(f, "the world"),
            Role::Agent(id) => write!(f, "sensor {id}"),
            Role::Gateway => write!(f, "the host's gateway"),
        }
    }
}

/// A process to start.
#[derive(Debug, Clone)]
pub struct Spawn {
    /// Its role.
    pub role: Role,
    /// Program.
    pub program: PathBuf,
    /// Arguments.
    pub args: Vec<String>,
    /// Its log file (stdout and stderr).
    pub log: PathBuf,
    /// Its stdin: the read end of the launcher's go pipe for the processes started before the
    /// run's services exist ([`flock_ipc::wait_for_the_services`]); none (`/dev/null`) for a
    /// restarted sensor.
    pub go: Option<std::sync::Arc<std::io::PipeReader>>,
}

impl Spawn {
    /// Sensor `id`'s process of the run `shared` describes: the first (`life` 0, waiting on
    /// `go` for the services) or the fresh one of its `life`-th restart, with its logs and
    /// figures in `logs`, taking `world_pid` as the world's.
    pub fn agent(
        program: &Path,
        shared: &flock_ipc::RunArgs,
        logs: &Path,
        world_pid: u32,
        id: flock_proto::AgentId,
        life: usize,
        go: &std::sync::Arc<std::io::PipeReader>,
    ) -> Self {
        let name = match life {
            0 => format!("agent-{id}"),
            k => format!("agent-{id}.restart-{k}"),
        };
        let agent_args = flock_agent::AgentArgs {
            run: flock_ipc::RunArgs { await_services: life == 0, ..shared.clone() },
            id,
            world_pid: Some(world_pid),
            ports_record: Some(logs.join(format!("{name}.ports.csv"))),
            stats: Some(logs.join(format!("{name}.json"))),
        };
        Spawn {
            role: Role::Agent(id),
            program: program.to_path_buf(),
            args: agent_args.to_args(),
            log: logs.join(format!("{name}.log")),
            go: (life == 0).then(|| go.clone()),
        }
    }
}

/// A process that ended before it should have.
#[derive(Debug, Clone)]
pub struct Failure {
    /// Its role.
    pub role: Role,
    /// How it ended.
    pub status: String,
    /// The last lines of its log.
    pub tail: String,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "{} died ({}); last lines of its log:", self.role, self.status)?;
        for line in self.tail.lines() {
            writeln!(f, "    {line}")?;
        }
        Ok(())
    }
}

/// How the run's processes ended.
#[derive(Debug, Default)]
pub struct Outcome {
    /// The world finished its run and wrote its outputs.
    pub world_finished: bool,
    /// Processes that died unexpectedly, in the order noticed.
    pub failures: Vec<Failure>,
    /// Ctrl-C or SIGTERM reached the launcher.
    pub interrupted: bool,
    /// After the world died: how long the last sensor took to exit by itself, if all did
    /// within [`ORPHAN_GRACE`].
    pub orphans_exited_within: Option<Duration>,
    /// Processes that had to be killed at the end.
    pub killed: usize,
    /// Processes outside the run seen attached to its services, once each.
    pub outsiders: Vec<flock_ipc::Outsider>,
    /// Sensor processes that did not end on the launcher's SIGTERM: how each ended instead.
    pub ignored_sigterm: Vec<(flock_proto::AgentId, String)>,
    /// Sensors the world had declared dead whose processes were still there when it ended
    /// (hung, never continued): killed at once.
    pub declared_dead_killed: Vec<flock_proto::AgentId>,
}

/// How often the launcher looks for processes outside the run attached to its services.
const AUDIT_EVERY: Duration = Duration::from_secs(1);

/// The world's pid is needed by the sensors, so the world is spawned first.
pub struct Supervisor {
    children: Vec<(Role, u32)>,
    /// Sensors the fault schedule crashes, each crash in order with the process to start
    /// when it has happened (a restart), if any.
    crashes: std::collections::BTreeMap<flock_proto::AgentId, std::collections::VecDeque<Option<Spawn>>>,
    exits: mpsc::UnboundedReceiver<(Role, std::io::Result<ExitStatus>, PathBuf)>,
    sender: mpsc::UnboundedSender<(Role, std::io::Result<ExitStatus>, PathBuf)>,
    running: usize,
    started_marker: PathBuf,
    /// When the launcher first sent SIGTERM to every process.
    terminated_at: Option<Instant>,
    /// The process whose end ends the run: the world, or on a host other than the world's
    /// its gateway (which is the world to its sensors).
    lead: Role,
}

impl Supervisor {
    /// Nothing started yet. `started_marker` is a file the world creates when its rounds begin
    /// (its `trajectory.csv`): a sensor that dies before it exists can never join, so the run
    /// is stopped at once instead of the world waiting for the greeting until its timeout.
    pub fn new(started_marker: PathBuf) -> Self {
        Self::led_by(Role::World, started_marker)
    }

    /// As [`Supervisor::new`], with `lead` the process whose end ends the run.
    pub fn led_by(lead: Role, started_marker: PathBuf) -> Self {
        let (sender, exits) = mpsc::unbounded_channel();
        Self {
            children: Vec::new(),
            crashes: Default::default(),
            exits,
            sender,
            running: 0,
            started_marker,
            terminated_at: None,
            lead,
        }
    }

    /// Starts `spawn`; returns its pid.
    pub fn start(&mut self, spawn: &Spawn) -> anyhow::Result<u32> {
        let log =
            std::fs::File::create(&spawn.log).map_err(|e| anyhow::anyhow!("creating {}: {e}", spawn.log.display()))?;
        let err = log.try_clone().map_err(|e| anyhow::anyhow!("{}: {e}", spawn.log.display()))?;
        let stdin = match &spawn.go {
            Some(pipe) => Stdio::from(pipe.try_clone().map_err(|e| anyhow::anyhow!("the go pipe: {e}"))?),
            None => Stdio::null(),
        };
        let child: Child = Command::new(&spawn.program)
            .args(&spawn.args)
            .stdin(stdin)
            .stdout(log)
            .stderr(err)
            .kill_on_drop(true)
            .spawn()
            .map_err(|e| anyhow::anyhow!("starting {} ({}): {e}", spawn.role, spawn.program.display()))?;
        let pid = child.id().unwrap_or(0);
        self.children.push((spawn.role, pid));
        self.running += 1;
        let (sender, role, log) = (self.sender.clone(), spawn.role, spawn.log.clone());
        tokio::spawn(async move {
            let mut child = child;
            let status = child.wait().await;
            let _ = sender.send((role, status, log));
        });
        Ok(pid)
    }

    /// Expects sensor `id`'s process to end by the fault schedule's next crash of it (it kills
    /// itself), and then starts `restart` if given.
    pub fn expect_crash(&mut self, id: flock_proto::AgentId, restart: Option<Spawn>) {
        self.crashes.entry(id).or_default().push_back(restart);
    }

    /// Sends `signal` to every process still alive; SIGTERM is followed by SIGCONT, so that a
    /// stopped process acts on it too (as a shell's `kill` does for a stopped job).
    fn signal_all(&mut self, signal: Signal) {
        if signal == Signal::SIGTERM {
            self.terminated_at.get_or_insert_with(Instant::now);
        }
        for &(_, pid) in &self.children {
            if pid > 0 && flock_ipc::process_alive(pid) {
                let _ = kill(Pid::from_raw(pid as i32), signal);
                if signal == Signal::SIGTERM {
                    let _ = kill(Pid::from_raw(pid as i32), Signal::SIGCONT);
                }
            }
        }
    }

    /// Kills the processes of `sensors` (each death the world declared, which has ended) that
    /// are still there; returns those it killed. A sensor restarted after a death has a fresh
    /// process that was not declared dead: only a sensor with as many deaths as processes has
    /// its last process killed.
    fn kill_the_declared_dead(&self, sensors: &[flock_proto::AgentId]) -> Vec<flock_proto::AgentId> {
        let mut killed = Vec::new();
        let count = |id| self.children.iter().filter(|(role, _)| *role == Role::Agent(id)).count();
        for (k, &(role, pid)) in self.children.iter().enumerate() {
            let Role::Agent(id) = role else { continue };
            let last = !self.children[k + 1..].iter().any(|(later, _)| *later == role);
            let deaths = sensors.iter().filter(|&&s| s == id).count();
            if last && deaths >= count(id) && pid > 0 && flock_ipc::process_alive(pid) {
                eprintln!("flock run: sensor {id} was declared dead but its process {pid} is still there; killing it");
                let _ = kill(Pid::from_raw(pid as i32), Signal::SIGKILL);
                killed.push(id);
            }
        }
        killed
    }

    /// Waits until every process has ended, reacting to deaths and signals; every
    /// [`AUDIT_EVERY`] it asks `audit` for processes outside the run attached to its services
    /// and reports each new one.
    /// `reclaim` removes what a crashed sensor's process left in shared memory before its
    /// restart; `declared_dead` tells, once the world has finished, which sensors it declared
    /// dead.
    pub async fn supervise(
        mut self,
        audit: &dyn Fn() -> Vec<flock_ipc::Outsider>,
        reclaim: &dyn Fn(flock_proto::AgentId),
        declared_dead: &dyn Fn() -> Vec<flock_proto::AgentId>,
    ) -> anyhow::Result<Outcome> {
        let mut outcome = Outcome::default();
        let mut audits = tokio::time::interval(AUDIT_EVERY);
        let mut interrupt = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::interrupt())?;
        let mut terminate = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())?;
        let mut world_running = true;
        let mut give_up_at: Option<(Instant, &'static str)> = None;
        let mut world_died_at: Option<Instant> = None;
        // The launcher is stopping every process itself: their ends are not deaths.
        let mut stopping = false;
        while self.running > 0 {
            let timeout =
                give_up_at.map_or(Duration::from_secs(3600), |(at, _)| at.saturating_duration_since(Instant::now()));
            tokio::select! {
                exit = self.exits.recv() => {
                    let Some((role, status, log)) = exit else { break };
                    self.running -= 1;
                    let status = status.map_err(|e| anyhow::anyhow!("waiting for {role}: {e}"))?;
                    match role {
                        lead if lead == self.lead => {
                            world_running = false;
                            if status.success() {
                                outcome.world_finished = true;
                                give_up_at = Some((Instant::now() + FINISH_GRACE, "finish"));
                                outcome.declared_dead_killed = self.kill_the_declared_dead(&declared_dead());
                            } else if !outcome.interrupted && !stopping {
                                let f = failure(role, status, &log);
                                eprintln!("flock run: {f}");
                                outcome.failures.push(f);
                                world_died_at = Some(Instant::now());
                                give_up_at = Some((Instant::now() + ORPHAN_GRACE, "notice the world's death"));
                            }
                        }
                        Role::Agent(id) if crashed_by_schedule(status) && self.crashes.get(&id).is_some_and(|c| !c.is_empty()) => {
                            let restart = self.crashes.get_mut(&id).and_then(|c| c.pop_front()).flatten();
                            tracing::info!(sensor = %id, restart = restart.is_some(), "sensor crashed (fault schedule)");
                            if let (Some(spawn), true) = (restart, world_running && !outcome.interrupted && !stopping) {
                                reclaim(id);
                                self.start(&spawn)?;
                            }
                        }
                        Role::Agent(id) if self.terminated_at.is_some() && !ended_on_signal(status) => {
                            let ms = self.terminated_at.map_or(0, |at| at.elapsed().as_millis());
                            let how = status_text(status);
                            eprintln!("flock run: sensor {id} did not end on SIGTERM: {how}, {ms} ms after it");
                            outcome.ignored_sigterm.push((id, format!("sensor {id}: {how}, {ms} ms after SIGTERM")));
                        }
                        Role::Agent(_) | Role::Gateway | Role::World => {
                            // A sensor exits 0 after the last tick, and non-zero once the
                            // world is gone; anything else while the world runs is a death
                            // (a gateway's too: its host's sensors are lost with it).
                            if !status.success() && world_running && !outcome.interrupted && !stopping {
                                let f = failure(role, status, &log);
                                eprintln!("flock run: {f}");
                                outcome.failures.push(f);
                                if !self.started_marker.exists() && give_up_at.is_none() {
                                    eprintln!("flock run: {role} died before the run started; stopping every process");
                                    stopping = true;
                                    self.signal_all(Signal::SIGTERM);
                                    give_up_at = Some((Instant::now() + TERM_GRACE, "stop after SIGTERM"));
                                }
                            }
                        }
                    }
                    if self.running == 0 {
                        if let Some(died) = world_died_at {
                            outcome.orphans_exited_within = Some(died.elapsed());
                        }
                    }
                }
                _ = interrupt.recv() => {
                    outcome.interrupted = true;
                    self.signal_all(Signal::SIGTERM);
                    give_up_at = Some((Instant::now() + TERM_GRACE, "stop after SIGTERM"));
                }
                _ = terminate.recv() => {
                    outcome.interrupted = true;
                    self.signal_all(Signal::SIGTERM);
                    give_up_at = Some((Instant::now() + TERM_GRACE, "stop after SIGTERM"));
                }
                _ = audits.tick() => note_outsiders(&mut outcome, audit()),
                _ = tokio::time::sleep(timeout) => {
                    if let Some((_, what)) = give_up_at.take() {
                        let left = self.children.iter().filter(|(_, pid)| flock_ipc::process_alive(*pid)).count();
                        eprintln!("flock run: {left} processes did not {what} in time; killing them");
                        outcome.killed += left;
                        self.signal_all(Signal::SIGKILL);
                    }
                }
            }
        }
        // Once more at the end: an outsider that came after the last look is named too.
        note_outsiders(&mut outcome, audit());
        Ok(outcome)
    }
}

/// Reports each outsider not reported yet, and keeps it in `outcome`.
fn note_outsiders(outcome: &mut Outcome, found: Vec<flock_ipc::Outsider>) {
    for outsider in found {
        if !outcome.outsiders.contains(&outsider) {
            eprintln!("flock run: {outsider}, but it is not a process of this run");
            outcome.outsiders.push(outsider);
        }
    }
}

/// Whether a sensor process ended as SIGINT or SIGTERM asks it to: with status 128 + the
/// signal.
fn ended_on_signal(status: ExitStatus) -> bool {
    let base = i32::from(flock_agent::EXIT_SIGNALLED_BASE);
    [Signal::SIGINT, Signal::SIGTERM].iter().any(|&s| status.code() == Some(base + s as i32))
}

/// Whether a process ended as a crash of the fault schedule ends it: by SIGKILL, which it
/// raises itself.
fn crashed_by_schedule(status: ExitStatus) -> bool {
    use std::os::unix::process::ExitStatusExt;
    status.signal() == Some(Signal::SIGKILL as i32)
}

fn failure(role: Role, status: ExitStatus, log: &Path) -> Failure {
    Failure { role, status: status_text(status), tail: tail(log, TAIL_LINES) }
}

/// `exit status N` or `killed by signal N`.
fn status_text(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exit status {code}"),
        (None, Some(signal)) => format!("killed by signal {signal}"),
        (None, None) => "unknown status".to_string(),
    }
}

/// The last `lines` lines of the file at `path` (empty if it cannot be read).
pub fn tail(path: &Path, lines: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
}
