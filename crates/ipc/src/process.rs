//! What every process of a multi-process run is told on its command line, and its logging.

use crate::config::{RunId, RunIdError};
use crate::pace::Pace;
use crate::wait::WaitStrategy;
use std::path::PathBuf;

/// The arguments the world and every sensor process share.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct RunArgs {
    /// The run's id: the prefix of every service and file of the run.
    #[arg(long)]
    pub run: String,
    /// Scenario file (TOML); each process loads it with the same overrides.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Override a field by its dotted path; repeatable (as for `flock sim`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// How to wait for messages: event, poll or spin-then-block.
    #[arg(long, default_value = "event", value_parser = WaitStrategy::parse)]
    pub wait: WaitStrategy,
    /// lockstep (every round waits for every live sensor) or realtime (dt of wall clock per
    /// round; late sensors keep their newest control and count a deadline miss).
    #[arg(long, default_value = "lockstep", value_parser = Pace::parse)]
    pub pace: Pace,
    /// Most sensors listening to one sensor's beacons at once (the subscriber limit of every
    /// beacon service; `flock run` derives it from the initial states).
    #[arg(long, default_value_t = 32)]
    pub max_listeners: usize,
    /// Wait, before touching anything of iceoryx2, for the launcher's go on stdin
    /// ([`wait_for_the_services`]): the processes of a run start before its services exist.
    #[arg(long)]
    pub await_services: bool,
}

impl RunArgs {
    /// The checked run id.
    pub fn run_id(&self) -> Result<RunId, RunIdError> {
        RunId::new(&self.run)
    }

    /// These arguments as the command line its parser reads back: what a launcher passes.
    pub fn to_args(&self) -> Vec<String> {
        let mut args = vec![
            "--run".to_string(),
            self.run.clone(),
            "--scenario".to_string(),
            self.scenario.display().to_string(),
            "--wait".to_string(),
            self.wait.name().to_string(),
            "--pace".to_string(),
            self.pace.name().to_string(),
            "--max-listeners".to_string(),
            self.max_listeners.to_string(),
        ];
        for o in &self.overrides {
            args.extend(["--set".to_string(), o.clone()]);
        }
        if self.await_services {
            args.push("--await-services".to_string());
        }
        args
    }
}

/// Logs `tracing` events to stderr (the launcher sends it to the process's log file) at the
/// level named by `RUST_LOG` (`error`, `warn`, `info`, `debug`, `trace`; `info` otherwise).
/// A plain level rather than `tracing_subscriber::EnvFilter`: its regular-expression engine
/// costs every one of hundreds of sensor processes about a megabyte of memory.
pub fn init_logging() {
    let level = std::env::var("RUST_LOG")
        .ok()
        .and_then(|v| v.parse::<tracing_subscriber::filter::LevelFilter>().ok())
        .unwrap_or(tracing_subscriber::filter::LevelFilter::INFO);
    tracing_subscriber::fmt().with_max_level(level).with_writer(std::io::stderr).with_ansi(false).init();
}

/// Closes every file descriptor above stderr that this process inherited. iceoryx2 opens a
/// service's static configuration file without close-on-exec, so a process the launcher
/// starts once the services exist (a restarted sensor's) would otherwise hold one descriptor
/// per service of the run (about two per sensor) for nothing. Called first thing in `main`,
/// before the process opens anything of its own. It closes every number below the
/// size of the descriptor table (`FDSize` in `/proc/self/status`): a failed close of a free
/// number costs far less than listing `/proc/self/fd`, which makes an inode per descriptor.
pub fn close_inherited_files() {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let size: i32 =
        status.lines().find_map(|l| l.strip_prefix("FDSize:")).and_then(|v| v.trim().parse().ok()).unwrap_or(0);
    for fd in 3..size {
        let _ = nix::unistd::close(fd);
    }
}

/// The start of every process of a run once its arguments are read: logging on stderr, then,
/// if `await_services`, the launcher's go ([`wait_for_the_services`]); `false` (logged) if the
/// launcher did not make the run's services and the process must exit.
pub fn begin(await_services: bool) -> bool {
    init_logging();
    if await_services && !wait_for_the_services() {
        tracing::error!("the launcher did not make the run's services; exiting");
        return false;
    }
    true
}

/// Blocks until the launcher has made the run's services. The launcher starts its processes
/// first, while it holds few file descriptors (a process inherits its parent's descriptor
/// table, and copying and closing one of 10 000 descriptors for each of 2 000 processes took
/// most of the start-up), with a pipe as their stdin; once the services exist it writes one
/// byte per process. `false` when the pipe ends without the byte: the launcher failed to make
/// them, and the process is to end without opening anything.
pub fn wait_for_the_services() -> bool {
    // One byte straight from the descriptor: `std::io::stdin()` buffers, and one process's
    // buffered read would take every process's byte.
    let mut go = [0u8; 1];
    loop {
        match nix::unistd::read(std::io::stdin(), &mut go) {
            Ok(read) => return read == 1,
            Err(nix::errno::Errno::EINTR) => continue,
            Err(_) => return false,
        }
    }
}

/// `error` and every error below it (its sources), `: `-separated: what a process prints when
/// it stops with an error.
pub fn error_chain(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(e) = source {
        text.push_str(": ");
        text.push_str(&e.to_string());
        source = e.source();
    }
    text
}

/// This process's peak resident memory (`VmHWM` of /proc/self/status), kB; 0 if unknown.
pub fn peak_rss_kb() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_prints_with_its_sources() {
        let io = std::io::Error::other("disk full");
        let port = crate::PortError::Transfer { name: "flock/r/beacon/3".into(), source: Box::new(io) };
        assert_eq!(error_chain(&port), "transfer on `flock/r/beacon/3`: disk full");
    }
}
