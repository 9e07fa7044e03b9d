//! The sensor process (`flock-agent --id I ...`): one [`flock_proto::SensorAgent`] between
//! iceoryx2 ports. Each round it waits for its observation, hands the sensor the envelopes of
//! its radio neighbours' beacon services, opens and closes those subscriptions as the sensor's
//! listening set says, then publishes its own beacon and its control. It exits after the
//! scenario's last tick, or within about 100 ms when the world or the launcher is gone.

mod misbehaviour;
mod neighbour_ports;
mod process;

use clap::Parser;
use std::process::ExitCode;

/// Why a sensor process stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    /// The scenario file did not load.
    #[error(transparent)]
    Scenario(#[from] flock_model::scenario::ScenarioError),
    /// `--id` names no sensor of the scenario.
    #[error("--id {id} is not a sensor of a scenario with {sensors} sensors")]
    NoSuchSensor {
        /// The id given.
        id: flock_proto::AgentId,
        /// The scenario's sensors.
        sensors: usize,
    },
    /// `--run` is not a valid run id.
    #[error(transparent)]
    RunId(#[from] flock_ipc::RunIdError),
    /// A node, service or port of the run failed.
    #[error(transparent)]
    Port(#[from] flock_ipc::PortError),
    /// The handlers of SIGINT and SIGTERM could not be installed.
    #[error("installing the handlers of SIGINT and SIGTERM")]
    Signals {
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A file of the process could not be written.
    #[error("writing {}", path.display())]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// What a sensor process reports of itself at its end (`--stats`, JSON), for the launcher's
/// summary: it writes them however it ends, except when killed by someone else.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct AgentStats {
    /// Peak resident memory (`VmHWM` of /proc/self/status), kB.
    pub peak_rss_kb: u64,
    /// Beacon subscriptions opened.
    pub ports_opened: u64,
    /// Time spent opening them (ms).
    pub opening_ms: f64,
    /// Beacons sent.
    pub beacons_sent: u64,
    /// What it rejected from its neighbours' ports, by sender (only senders with a rejection).
    pub rejected: std::collections::BTreeMap<flock_proto::AgentId, flock_proto::admission::Rejected>,
    /// The senders it put in quarantine ([`flock_proto::admission::STRIKES`]), each with its
    /// round, in order.
    #[serde(default)]
    pub quarantines: Vec<(flock_proto::AgentId, u64)>,
    /// The most admitted messages it held at once for later rounds (at most
    /// [`flock_proto::admission::held_per_sender`] of its pace's lead per open port).
    pub held_most: usize,
    /// What it did of its own process faults (absent for an honest process).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misbehaved: Option<flock_model::faults::Misbehaved>,
    /// How it ended: `finished` (its last tick), `world-gone`, `unobserved` (declared dead, or
    /// the world ended the run early), `signalled`, or
    /// `crashing` (the round before its scheduled crash).
    pub ending: String,
}

/// Command line of `flock-agent`.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(name = "flock-agent", about = "One sensor of a multi-process flock run (started by `flock run`).")]
pub struct AgentArgs {
    /// What the whole run shares.
    #[command(flatten)]
    pub run: flock_ipc::RunArgs,
    /// This sensor's id, `0..n`.
    #[arg(long)]
    pub id: flock_proto::AgentId,
    /// Exit when this process (the world) is gone.
    #[arg(long)]
    pub world_pid: Option<u32>,
    /// Record every beacon subscription opened and closed to this CSV file.
    #[arg(long)]
    pub ports_record: Option<std::path::PathBuf>,
    /// Write this process's figures at the end (peak memory, ports, messages) to this JSON
    /// file.
    #[arg(long)]
    pub stats: Option<std::path::PathBuf>,
}

impl AgentArgs {
    /// These arguments as the command line [`AgentArgs::parse`] reads back (without the program
    /// name): what `flock run` passes.
    pub fn to_args(&self) -> Vec<String> {
        let mut args = self.run.to_args();
        args.extend(["--id".to_string(), self.id.to_string()]);
        if let Some(pid) = self.world_pid {
            args.extend(["--world-pid".to_string(), pid.to_string()]);
        }
        if let Some(path) = &self.ports_record {
            args.extend(["--ports-record".to_string(), path.display().to_string()]);
        }
        if let Some(path) = &self.stats {
            args.extend(["--stats".to_string(), path.display().to_string()]);
        }
        args
    }
}

/// A sensor that ended on signal `s` exits with status `128 + s` (130 for SIGINT, 143 for
/// SIGTERM), as a shell reports a process the signal ended.
pub const EXIT_SIGNALLED_BASE: u8 = 128;

/// Runs the sensor process; the exit status says how it ended.
pub fn main() -> ExitCode {
    flock_ipc::close_inherited_files();
    let args = AgentArgs::parse();
    flock_ipc::init_logging();
    if args.run.await_services && !flock_ipc::wait_for_the_services() {
        tracing::error!(id = %args.id, "the launcher did not make the run's services; exiting");
        return ExitCode::FAILURE;
    }
    match process::run(&args) {
        Ok(process::Ending::Finished) => ExitCode::SUCCESS,
        Ok(process::Ending::WorldGone) => {
            tracing::warn!(id = %args.id, "the world is gone; exiting");
            ExitCode::from(3)
        }
        Ok(process::Ending::Unobserved) => {
            tracing::warn!(id = %args.id, "the world stopped observing this sensor (declared it dead, or ended the run); exiting");
            ExitCode::SUCCESS
        }
        // A crashing process raises SIGKILL instead of returning.
        Ok(process::Ending::Crashing) => ExitCode::FAILURE,
        Ok(process::Ending::Signalled(signal)) => {
            tracing::info!(id = %args.id, signal, "asked to end by a signal; exiting");
            ExitCode::from(EXIT_SIGNALLED_BASE + signal as u8)
        }
        Err(e) => {
            tracing::error!(id = %args.id, "{}", flock_ipc::error_chain(&e));
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_ipc::{Pace, RunArgs, WaitStrategy};
    use std::path::PathBuf;

    /// What `flock run` builds is what `flock-agent` parses, with and without the optional
    /// arguments.
    #[test]
    fn the_agent_arguments_round_trip_through_the_command_line() {
        let run = RunArgs {
            run: "r42-7".into(),
            scenario: PathBuf::from("scenarios/narrow-gap.toml"),
            overrides: vec!["partition=rs".into()],
            wait: WaitStrategy::Poll,
            pace: Pace::Lockstep,
            max_listeners: 32,
            await_services: true,
        };
        let full = AgentArgs {
            run: run.clone(),
            id: flock_proto::AgentId(17),
            world_pid: Some(4242),
            ports_record: Some(PathBuf::from("logs/agent-17.ports.csv")),
            stats: Some(PathBuf::from("logs/agent-17.json")),
        };
        let bare = AgentArgs { run, id: flock_proto::AgentId(0), world_pid: None, ports_record: None, stats: None };
        for args in [full, bare] {
            let parsed = AgentArgs::try_parse_from(std::iter::once("flock-agent".to_string()).chain(args.to_args()));
            assert_eq!(parsed.ok(), Some(args));
        }
    }
}
