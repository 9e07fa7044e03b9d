//! The sensor process (`flock-agent --id I ...`): one [`flock_proto::SensorAgent`] between
//! iceoryx2 ports. Each round it waits for its observation, hands the sensor the envelopes of
//! its radio neighbours' beacon services, opens and closes those subscriptions as the sensor's
//! listening set says, then publishes its own beacon and its control. It exits after the
//! scenario's last tick, or within about 100 ms when the world or the launcher is gone.

mod neighbour_ports;
mod process;

use clap::Parser;
use std::process::ExitCode;

/// Command line of `flock-agent`.
#[derive(Debug, Parser)]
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

/// Runs the sensor process; the exit status says how it ended.
pub fn main() -> ExitCode {
    let args = AgentArgs::parse();
    flock_ipc::init_logging();
    match process::run(&args) {
        Ok(process::Ending::Finished) => ExitCode::SUCCESS,
        Ok(process::Ending::WorldGone) => {
            tracing::warn!(id = %args.id, "the world is gone; exiting");
            ExitCode::from(3)
        }
        Err(e) => {
            tracing::error!(id = %args.id, "{e:#}");
            eprintln!("flock-agent {}: error: {e:#}", args.id);
            ExitCode::FAILURE
        }
    }
}
