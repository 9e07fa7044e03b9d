//! The `flock-gateway` process: its command line, and how each side starts.

use crate::link::LinkError;
use crate::offer::{Offer, OfferReply};
use crate::plan::{HostIndex, Plan, WORLD_HOST};
use crate::sensor_side::{SensorSide, SensorSideEnding};
use crate::session::{self, Secret};
use crate::world_side::WorldSide;
use crate::{GatewayError, OverZenoh};
use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Which side of the border.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Side {
    /// The world's host: connects the other hosts, offers them the run, relays.
    World,
    /// Another host: relays for its own sensors.
    Sensors,
}

/// Command line of `flock-gateway`.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(
    name = "flock-gateway",
    about = "The host gateway of a flock run over several hosts (started by `flock run --hosts` and `flock host`)."
)]
pub struct GatewayArgs {
    /// What the host's processes share (`--run` is the host's own iceoryx2 run id).
    #[command(flatten)]
    pub run: flock_ipc::RunArgs,
    /// Which side.
    #[arg(long, value_enum)]
    pub side: Side,
    /// The run's plan (JSON).
    #[arg(long)]
    pub plan: PathBuf,
    /// This host's name.
    #[arg(long)]
    pub host: String,
    /// The run's secret file.
    #[arg(long)]
    pub secret: PathBuf,
    /// World side: the world process's pid (its end ends the run).
    #[arg(long)]
    pub world_pid: Option<u32>,
    /// Where to write the gateway's report (JSON) at the end.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Sensor side: a file created when the rounds begin.
    #[arg(long)]
    pub started: Option<PathBuf>,
    /// How long to wait for every host (world side) or sensor (sensor side) to be ready (s).
    #[arg(long, default_value_t = 120)]
    pub startup_timeout_s: u64,
}

impl GatewayArgs {
    /// These arguments as the command line [`GatewayArgs::parse`] reads back.
    pub fn to_args(&self) -> Vec<String> {
        let mut args = self.run.to_args();
        let side = match self.side {
            Side::World => "world",
            Side::Sensors => "sensors",
        };
        args.extend(["--side".into(), side.into(), "--plan".into(), self.plan.display().to_string()]);
        args.extend(["--host".into(), self.host.clone(), "--secret".into(), self.secret.display().to_string()]);
        if let Some(pid) = self.world_pid {
            args.extend(["--world-pid".into(), pid.to_string()]);
        }
        if let Some(path) = &self.report {
            args.extend(["--report".into(), path.display().to_string()]);
        }
        if let Some(path) = &self.started {
            args.extend(["--started".into(), path.display().to_string()]);
        }
        args.extend(["--startup-timeout-s".into(), self.startup_timeout_s.to_string()]);
        args
    }
}

/// Exit status of a gateway whose hosts never connected or refused: bad input of the run.
const EXIT_HOSTS: u8 = 2;

/// Runs the gateway process; the exit status says how it ended.
pub fn main() -> ExitCode {
    flock_ipc::close_inherited_files();
    let args = GatewayArgs::parse();
    if !flock_ipc::begin(args.run.await_services) {
        return ExitCode::FAILURE;
    }
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{}", flock_ipc::error_chain(&e));
            match e {
                GatewayError::NeverConnected { .. } | GatewayError::Refused { .. } => ExitCode::from(EXIT_HOSTS),
                _ => ExitCode::FAILURE,
            }
        }
    }
}

/// Reads the plan file `path`.
pub fn read_plan(path: &std::path::Path) -> Result<Plan, GatewayError> {
    let text = std::fs::read_to_string(path).map_err(|source| GatewayError::File { path: path.into(), source })?;
    serde_json::from_str(&text).map_err(|e| GatewayError::Plan { path: path.into(), message: e.to_string() })
}

fn run(args: &GatewayArgs) -> Result<(), GatewayError> {
    let plan = read_plan(&args.plan)?;
    let secret = Secret::read(&args.secret)?;
    let scenario = flock_model::scenario::load(&args.run.scenario, &args.run.overrides)?;
    let me = plan.host_named(&args.host).ok_or(GatewayError::Protocol("this host is not in the plan"))?;
    let timeout = Duration::from_secs(args.startup_timeout_s);
    match args.side {
        Side::World => {
            let config = session::router_config(&plan.endpoint, &secret).map_err(|source| open_error(&plan, source))?;
            let session = session::open(config).map_err(|source| open_error(&plan, source))?;
            tracing::info!(endpoint = %plan.endpoint, "listening for the other hosts");
            let world_pid = args.world_pid.ok_or(GatewayError::Protocol("the world side needs --world-pid"))?;
            let mut side = WorldSide::new(plan.clone(), &scenario, args.run.max_listeners, world_pid, session.clone())?;
            connect_hosts(&session, &plan, args)?;
            side.await_hosts(timeout)?;
            let report = side.run()?;
            if let Some(path) = &args.report {
                let json = serde_json::to_string_pretty(&report)
                    .map_err(|e| GatewayError::File { path: path.clone(), source: std::io::Error::other(e) })?;
                std::fs::write(path, json).map_err(|source| GatewayError::File { path: path.clone(), source })?;
            }
            tracing::info!(lost = report.lost.len(), rounds = report.rounds, "the run has ended");
        }
        Side::Sensors => {
            let config = session::client_config(&plan.endpoint, &secret).map_err(|source| open_error(&plan, source))?;
            let session = session::open(config).map_err(|source| open_error(&plan, source))?;
            let world_host = plan.name(WORLD_HOST).to_string();
            let mut side = SensorSide::new(plan, me, &scenario, args.run.max_listeners, session)?;
            side.await_greetings(timeout)?;
            if let Some(path) = &args.started {
                std::fs::write(path, b"").map_err(|source| GatewayError::File { path: path.clone(), source })?;
            }
            match side.run()? {
                SensorSideEnding::Ended => {}
                SensorSideEnding::WorldHostLost => {
                    return Err(GatewayError::HostLeft(format!("{world_host} (the world's)")))
                }
                SensorSideEnding::LauncherGone => return Err(GatewayError::LauncherGone),
            }
            tracing::info!("the run has ended");
        }
    }
    Ok(())
}

fn open_error(plan: &Plan, source: zenoh::Error) -> GatewayError {
    GatewayError::Open { endpoint: plan.endpoint.clone(), source }
}

/// Waits until every other host of `plan` waits for a run (at most the plan's connect
/// timeout), then offers each its part; the error names the hosts that never connected or the
/// first that refused.
fn connect_hosts(session: &zenoh::Session, plan: &Plan, args: &GatewayArgs) -> Result<(), GatewayError> {
    let waited = Duration::from_secs_f64(plan.connect_timeout_s);
    let until = Instant::now() + waited;
    let link = |what: &str| {
        let what = what.to_string();
        move |source| GatewayError::Link(LinkError::new(what, source))
    };
    loop {
        let replies =
            session.liveliness().get(session::waiting_host("*")).wait().map_err(link("listing the waiting hosts"))?;
        let mut present = Vec::new();
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result() {
                present.push(sample.key_expr().as_str().rsplit('/').next().unwrap_or_default().to_string());
            }
        }
        let missing: Vec<String> =
            plan.sensor_hosts().map(|h| plan.name(h).to_string()).filter(|name| !present.contains(name)).collect();
        if missing.is_empty() {
            break;
        }
        if Instant::now() >= until {
            return Err(GatewayError::NeverConnected { hosts: missing, endpoint: plan.endpoint.clone(), waited });
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let scenario_text = std::fs::read_to_string(&args.run.scenario)
        .map_err(|source| GatewayError::File { path: args.run.scenario.clone(), source })?;
    let scenario_name =
        args.run.scenario.file_name().map_or("scenario.toml".into(), |n| n.to_string_lossy().into_owned());
    for host in plan.sensor_hosts() {
        let offer = Offer {
            plan: plan.clone(),
            host,
            scenario_name: scenario_name.clone(),
            scenario_text: scenario_text.clone(),
            overrides: args.run.overrides.clone(),
            wait: args.run.wait.name().to_string(),
            pace: args.run.pace.name().to_string(),
            max_listeners: args.run.max_listeners,
        };
        offer_to(session, plan, host, &offer)?;
    }
    Ok(())
}

/// Offers host `host` its part and waits for its answer.
fn offer_to(session: &zenoh::Session, plan: &Plan, host: HostIndex, offer: &Offer) -> Result<(), GatewayError> {
    let name = plan.name(host).to_string();
    let refused = |why: String| GatewayError::Refused { host: name.clone(), why };
    let replies = session
        .get(session::waiting_host(&name))
        .payload(offer.encode())
        .timeout(Duration::from_secs(30))
        .wait()
        .map_err(|source| GatewayError::Link(LinkError::new(format!("offering the run to host {name}"), source)))?;
    let reply = replies.recv().map_err(|_| refused("no answer within 30 s".into()))?;
    let sample = reply.into_result().map_err(|e| refused(format!("it answered with an error: {e:?}")))?;
    match OfferReply::decode(&sample.payload().to_bytes()) {
        Ok(OfferReply::Accepted) => {
            tracing::info!(host = %name, "host accepted the run");
            Ok(())
        }
        Ok(OfferReply::Refused(why)) => Err(refused(why)),
        Err(e) => Err(refused(format!("its answer does not decode: {e}"))),
    }
}
