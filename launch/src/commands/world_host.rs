//! `flock run --hosts`: the world's host's part of a run over several hosts. The hosts file
//! gives the plan (which host runs which sensor); this host runs the world, its own sensors and
//! the gateway that connects the others, and reports what crossed between hosts.

use crate::cli::RunArgs;
use crate::supervise::{Role, Spawn};
use flock_gateway::{GatewayArgs, HostsFile, Plan, Secret, Side, WorldSideReport, MAX_RUN_ID, WORLD_HOST};
use flock_model::initial::InitialState;
use flock_model::scenario::Scenario;
use flock_sim::{CrossingRecord, HostRecord, HostsReport};
use std::path::{Path, PathBuf};

/// The gateway's report, in the run directory's `logs/`.
const GATEWAY_REPORT: &str = "gateway.json";

/// The plan every gateway follows, in the run directory's `logs/`.
const PLAN_FILE: &str = "plan.json";

/// The world's host's part of a run over several hosts.
#[derive(Debug, Clone)]
pub struct WorldHost {
    /// The plan.
    pub plan: Plan,
    /// The run's secret file.
    pub secret: PathBuf,
}

impl WorldHost {
    /// Reads the hosts file `path` for run `run` of `scenario`, or refuses (exit status 2) what
    /// a run over several hosts cannot do.
    pub fn prepare(
        path: &Path,
        scenario: &Scenario,
        initial: &[InitialState],
        run: &str,
        args: &RunArgs,
    ) -> anyhow::Result<Self> {
        let refuse = |why: String| anyhow::Error::new(super::BadInput(format!("--hosts {}: {why}", path.display())));
        if run.len() > MAX_RUN_ID {
            return Err(refuse(format!(
                "the run id `{run}` is longer than the {MAX_RUN_ID} characters a run over several hosts takes"
            )));
        }
        if args.pace != flock_ipc::Pace::Lockstep {
            return Err(refuse("a run over several hosts is lock-step only (--pace lockstep)".into()));
        }
        if !args.wait.notifies() {
            return Err(refuse(format!(
                "--wait {}: the gateways wait on events; use event or spin-then-block",
                args.wait.name()
            )));
        }
        if !scenario.faults.crashes.is_empty() || !scenario.faults.processes.is_empty() {
            let why = "faults.crashes and faults.processes act on processes of one host; over several hosts only \
                       message faults and partitions are drawn (and a whole host can be killed)";
            return Err(refuse(why.into()));
        }
        let file = HostsFile::read(path).map_err(|e| anyhow::Error::new(super::BadInput(e.to_string())))?;
        let positions: Vec<_> = initial.iter().map(|s| s.q).collect();
        let plan = file.plan(path, run, &positions).map_err(|e| anyhow::Error::new(super::BadInput(e.to_string())))?;
        let secret = file.secret_path(path);
        Secret::read(&secret)
            .map_err(|e| anyhow::Error::new(super::BadInput(format!("{}: secret: {e}", path.display()))))?;
        let secret = std::path::absolute(&secret).unwrap_or(secret);
        Ok(Self { plan, secret })
    }

    /// The sensors this host runs.
    pub fn own_sensors(&self) -> Vec<flock_proto::AgentId> {
        self.plan.sensors_of(WORLD_HOST).collect()
    }

    /// Writes the plan into `logs` and returns the gateway's process, which waits on `go`.
    pub fn gateway(
        &self,
        program: &Path,
        shared: &flock_ipc::RunArgs,
        logs: &Path,
        world_pid: u32,
        go: &std::sync::Arc<std::io::PipeReader>,
    ) -> anyhow::Result<Spawn> {
        let plan_file = logs.join(PLAN_FILE);
        let json = serde_json::to_string_pretty(&self.plan)?;
        std::fs::write(&plan_file, json).map_err(|e| anyhow::anyhow!("writing {}: {e}", plan_file.display()))?;
        let args = GatewayArgs {
            run: shared.clone(),
            side: Side::World,
            plan: plan_file,
            host: self.plan.name(WORLD_HOST).to_string(),
            secret: self.secret.clone(),
            world_pid: Some(world_pid),
            report: Some(logs.join(GATEWAY_REPORT)),
            started: None,
            startup_timeout_s: flock_world::STARTUP_TIMEOUT_S,
        };
        Ok(Spawn {
            role: Role::Gateway,
            program: program.to_path_buf(),
            args: args.to_args(),
            log: logs.join("gateway.log"),
            go: Some(go.clone()),
        })
    }

    /// The hosts and their crossings, from the gateway's report in `logs` (every host
    /// unreported if it wrote none).
    pub fn report(&self, logs: &Path) -> HostsReport {
        let path = logs.join(GATEWAY_REPORT);
        let gateway: Option<WorldSideReport> =
            std::fs::read_to_string(&path).ok().and_then(|text| serde_json::from_str(&text).ok());
        let name = |h: u16| self.plan.name(h).to_string();
        let hosts = (0..self.plan.hosts.len() as u16)
            .map(|h| HostRecord { name: name(h), sensors: self.plan.sensors_of(h).count() })
            .collect();
        let Some(gateway) = gateway else {
            let unreported = self.plan.sensor_hosts().map(name).collect();
            return HostsReport { hosts, unreported, ..HostsReport::default() };
        };
        let crossings: Vec<CrossingRecord> = (gateway.crossings.messages.iter())
            .map(|((from, to, kind), c)| CrossingRecord {
                from: name(*from),
                to: name(*to),
                kind: kind.clone(),
                messages: c.messages,
                bytes: c.bytes,
            })
            .collect();
        let frames = (gateway.crossings.frames.iter())
            .map(|((from, to), c)| CrossingRecord {
                from: name(*from),
                to: name(*to),
                kind: "frame".into(),
                messages: c.messages,
                bytes: c.bytes,
            })
            .collect();
        HostsReport {
            hosts,
            lost: gateway.lost,
            unreported: gateway.unreported,
            crossing_messages: crossings.iter().map(|c| c.messages).sum(),
            crossing_bytes: crossings.iter().map(|c| c.bytes).sum(),
            crossings,
            frames,
        }
    }
}

/// Writes `crossings.csv` into the run directory `dir`: one line per host pair and kind of
/// message (and `frame`), with messages and bytes.
pub fn write_crossings(dir: &Path, report: &HostsReport) -> anyhow::Result<()> {
    let mut text = String::from("from,to,kind,messages,bytes\n");
    for c in report.crossings.iter().chain(&report.frames) {
        text.push_str(&format!("{},{},{},{},{}\n", c.from, c.to, c.kind, c.messages, c.bytes));
    }
    let path = dir.join("crossings.csv");
    std::fs::write(&path, text).map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
}
