//! The `hang` process faults of a scenario: the world stops a sensor's process with SIGSTOP at
//! the start of a round, before publishing that round's observations, and continues it with
//! SIGCONT at the start of a later round if the fault says so. The stopped sensor does not
//! answer; the world then treats it as any silent sensor (deadlines, then dead). A process
//! continued after it was declared dead finds its observation service gone and exits.

use flock_ipc::{agent_node_name, node_process, process_stopped, RunId};
use flock_model::scenario::{ProcessFaultKind, Scenario};
use flock_proto::AgentId;
use flock_sim::HangRecord;
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use std::time::{Duration, Instant};

/// How long the world waits for a process it stopped to be seen stopped.
const STOP_TIMEOUT: Duration = Duration::from_secs(2);

/// The hangs of a run and what became of them.
#[derive(Debug, Default)]
pub struct Hangs {
    /// Each hang: the sensor, its stop round, its continue round.
    plan: Vec<(AgentId, u64, Option<u64>)>,
    /// The processes stopped so far, by sensor.
    stopped: Vec<(AgentId, u32)>,
    records: Vec<HangRecord>,
}

impl Hangs {
    /// The `hang` faults of `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        let plan = scenario
            .faults
            .processes
            .iter()
            .filter(|p| p.kind == ProcessFaultKind::Hang)
            .map(|p| (p.sensor, p.round, p.resume_round))
            .collect();
        Self { plan, ..Self::default() }
    }

    /// Stops and continues the processes the plan names for round `tick`. A sensor whose
    /// process is gone already is passed over. The processes are the run's own only (children
    /// of `launcher`).
    pub fn apply(&mut self, run: &RunId, tick: u64, launcher: u32) -> Result<(), flock_ipc::PortError> {
        for k in 0..self.plan.len() {
            let (sensor, stop, resume) = self.plan[k];
            if stop == tick {
                match node_process(run, &agent_node_name(sensor), launcher)? {
                    Some(pid) => {
                        stop_process(pid);
                        tracing::info!(%sensor, pid, round = tick, "stopped the sensor's process (SIGSTOP, process fault)");
                        self.stopped.push((sensor, pid));
                        self.records.push(HangRecord { sensor, stopped_at: tick, continued_at: None });
                    }
                    None => tracing::warn!(%sensor, round = tick, "a sensor to stop has no process any more"),
                }
            }
            if resume == Some(tick) {
                if let Some(&(_, pid)) = self.stopped.iter().find(|(s, _)| *s == sensor) {
                    // The process may have been killed since: signalling a gone pid fails harmlessly,
                    // and a pid is only reused once its parent (the launcher) has reaped it.
                    let _ = kill(Pid::from_raw(pid as i32), Signal::SIGCONT);
                    tracing::info!(%sensor, pid, round = tick, "continued the sensor's process (SIGCONT, process fault)");
                    if let Some(r) = self.records.iter_mut().find(|r| r.sensor == sensor) {
                        r.continued_at = Some(tick);
                    }
                }
            }
        }
        Ok(())
    }

    /// What was stopped and continued.
    pub fn records(&self) -> &[HangRecord] {
        &self.records
    }
}

/// Sends SIGSTOP to `pid` and waits until the kernel shows it stopped, so that it cannot see
/// the observations published after (at most [`STOP_TIMEOUT`]).
fn stop_process(pid: u32) {
    if kill(Pid::from_raw(pid as i32), Signal::SIGSTOP).is_err() {
        return;
    }
    let until = Instant::now() + STOP_TIMEOUT;
    while !process_stopped(pid) && Instant::now() < until {
        std::thread::sleep(Duration::from_micros(200));
    }
}
