//! `flock host --connect ENDPOINT --name NAME`: a host of runs over several hosts. It waits
//! until the world's host (`flock run --hosts`) is reachable and offers it a run, starts its
//! gateway and its sensors, supervises them, and once the run has ended or failed removes its
//! shared memory and waits for the next run.
//!
//! While waiting it holds a zenoh client session to the endpoint (and to nothing else), with a
//! liveliness token `flock/hosts/<name>` and a queryable on the same key on which the offer
//! comes.

use crate::cli::HostArgs;
use crate::supervise::{Role, Spawn, Supervisor};
use anyhow::Context;
use flock_gateway::session::{self, waiting_host};
use flock_gateway::{GatewayArgs, HostName, Offer, OfferReply, OverZenoh, Secret, Side};
use flock_ipc::{remove_run_files, RunId, RunLock, RunServices, RunShape};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How long `flock host` waits between attempts to reach the world's host.
const RETRY_EVERY: Duration = Duration::from_millis(500);

/// Serves runs until interrupted (or `--runs` of them).
pub fn run(args: HostArgs) -> anyhow::Result<()> {
    let name = HostName::new(&args.name).map_err(|why| super::BadInput(format!("--name {:?}: {why}", args.name)))?;
    session::check_endpoint(&args.connect)
        .map_err(|why| super::BadInput(format!("--connect {:?}: {why}", args.connect)))?;
    let secret = Secret::read(&args.secret).map_err(|e| super::BadInput(format!("--secret: {e}")))?;
    let secret_path = std::path::absolute(&args.secret).unwrap_or(args.secret.clone());
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("/tmp/flock-host-{name}")));
    let (gateway_bin, agent_bin) = (super::run::sibling("flock-gateway")?, super::run::sibling("flock-agent")?);
    let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(1).enable_all().build()?;
    runtime.block_on(async {
        let mut interrupt = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::interrupt())?;
        let mut terminate = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())?;
        let mut served = 0u64;
        while args.runs.is_none_or(|runs| served < runs) {
            let offer = tokio::select! {
                offer = wait_for_offer(&args.connect, &name, &secret) => offer?,
                _ = interrupt.recv() => return Ok(()),
                _ = terminate.recv() => return Ok(()),
            };
            let (offer, session) = offer;
            served += 1;
            let part = Part {
                offer: &offer,
                secret: &secret_path,
                out: &out,
                gateway_bin: &gateway_bin,
                agent_bin: &agent_bin,
            };
            match part.serve().await {
                Ok(ended) => eprintln!("flock host {name}: run {}: {ended}", offer.plan.run),
                Err(e) => eprintln!("flock host {name}: run {} failed: {e:#}", offer.plan.run),
            }
            let _ = session.close().await;
        }
        Ok(())
    })
}

/// Connects to `endpoint` (retrying until it answers), says host `name` waits, and returns
/// the first offer of a run made to it (after accepting it), with the session.
async fn wait_for_offer(endpoint: &str, name: &HostName, secret: &Secret) -> anyhow::Result<(Offer, zenoh::Session)> {
    let mut told = false;
    let session = loop {
        let config =
            session::client_config(endpoint, secret).map_err(|e| anyhow::anyhow!("zenoh configuration: {e}"))?;
        match zenoh::open(config).await {
            Ok(session) => break session,
            Err(e) => {
                if !told {
                    eprintln!("flock host {name}: waiting for the world's host at {endpoint} ({e})");
                    told = true;
                }
                tokio::time::sleep(RETRY_EVERY).await;
            }
        }
    };
    let key = waiting_host(name.as_str());
    let queryable = session.declare_queryable(&key).await.map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    let token = session.liveliness().declare_token(&key).await.map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    eprintln!("flock host {name}: connected to {endpoint}; waiting for a run");
    loop {
        let query = tokio::select! {
            query = queryable.recv_async() => query.map_err(|e| anyhow::anyhow!("zenoh: {e}"))?,
            _ = lost_the_router(&session) => {
                eprintln!("flock host {name}: the world's host at {endpoint} went away; connecting again");
                drop(token);
                drop(queryable);
                let _ = session.close().await;
                return Box::pin(wait_for_offer(endpoint, name, secret)).await;
            }
        };
        let bytes = query.payload().map(|p| p.to_bytes().into_owned()).unwrap_or_default();
        let (reply, offer) = match Offer::decode(&bytes) {
            Ok(offer) => match check(&offer, name) {
                Ok(()) => (OfferReply::Accepted, Some(offer)),
                Err(why) => (OfferReply::Refused(why), None),
            },
            Err(e) => (OfferReply::Refused(format!("the offer does not decode: {e}")), None),
        };
        query.reply(query.key_expr().clone(), reply.encode()).await.map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
        if let Some(offer) = offer {
            drop(token);
            drop(queryable);
            return Ok((offer, session));
        }
    }
}

/// Returns once `session` has been without its router for a second (the world's host ended
/// a run it did not offer this host, or went away).
async fn lost_the_router(session: &zenoh::Session) {
    let mut without = 0;
    loop {
        tokio::time::sleep(Duration::from_millis(250)).await;
        let connected = session.info().routers_zid().await.next().is_some();
        without = if connected { 0 } else { without + 1 };
        if without >= 4 {
            return;
        }
    }
}

/// Whether this host can take `offer`: it names this host, and its scenario is valid here.
fn check(offer: &Offer, name: &HostName) -> Result<(), String> {
    if offer.plan.hosts.get(offer.host as usize) != Some(name) {
        return Err(format!("the offer is for host {:?}, this is {name}", offer.plan.hosts.get(offer.host as usize)));
    }
    flock_model::scenario::from_toml_str(&offer.scenario_text, Path::new(&offer.scenario_name), &offer.overrides)
        .map(|_| ())
        .map_err(|e| format!("its scenario is not valid here: {e}"))
}

/// This host's part of one run.
struct Part<'a> {
    offer: &'a Offer,
    secret: &'a Path,
    out: &'a Path,
    gateway_bin: &'a Path,
    agent_bin: &'a Path,
}

impl Part<'_> {
    /// Starts the gateway and the sensors, supervises them to the end, and removes the host's
    /// shared memory; returns how the run ended.
    async fn serve(&self) -> anyhow::Result<String> {
        let plan = &self.offer.plan;
        let me = self.offer.host;
        let run = RunId::new(&plan.local_run(me))?;
        let dir = self.out.join(plan.run.as_str());
        let logs = dir.join("logs");
        std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
        let scenario_path = dir.join(&self.offer.scenario_name);
        std::fs::write(&scenario_path, &self.offer.scenario_text)
            .with_context(|| format!("writing {}", scenario_path.display()))?;
        let scenario = flock_model::scenario::load(&scenario_path, &self.offer.overrides)?;
        let plan_file = dir.join("plan.json");
        std::fs::write(&plan_file, serde_json::to_string_pretty(plan)?)?;
        let lock = RunLock::acquire(&run).with_context(|| format!("claiming the run id {}", run.as_str()))?;
        remove_run_files(&run).context("removing files of an earlier run with the same id")?;
        // Whatever happens from here on, the host's shared memory goes at the end.
        let _cleanup = RemoveOnDrop(run.clone());
        let shared = flock_ipc::RunArgs {
            run: run.as_str().to_string(),
            scenario: scenario_path.clone(),
            overrides: self.offer.overrides.clone(),
            wait: flock_ipc::WaitStrategy::parse(&self.offer.wait).map_err(anyhow::Error::msg)?,
            pace: flock_ipc::Pace::parse(&self.offer.pace).map_err(anyhow::Error::msg)?,
            max_listeners: self.offer.max_listeners,
            await_services: true,
        };
        let shape = RunShape {
            sensors: plan.assignment.len(),
            targets: scenario.targets.len(),
            obstacles: scenario.obstacles.len(),
            sensing: scenario.sensing,
            max_listeners: self.offer.max_listeners,
            events: true,
        };
        let own: Vec<flock_proto::AgentId> = plan.sensors_of(me).collect();
        let (go, mut go_writer) = std::io::pipe().context("making the go pipe")?;
        let go = std::sync::Arc::new(go);
        let started = dir.join("started");
        let _ = std::fs::remove_file(&started);
        let mut supervisor = Supervisor::led_by(Role::Gateway, started.clone());
        let gateway_args = GatewayArgs {
            run: shared.clone(),
            side: Side::Sensors,
            plan: plan_file,
            host: plan.name(me).to_string(),
            secret: self.secret.to_path_buf(),
            world_pid: None,
            report: None,
            started: Some(started),
            startup_timeout_s: flock_world::STARTUP_TIMEOUT_S,
        };
        let gateway = Spawn {
            role: Role::Gateway,
            program: self.gateway_bin.to_path_buf(),
            args: gateway_args.to_args(),
            log: logs.join("gateway.log"),
            go: Some(go.clone()),
        };
        let gateway_pid = supervisor.start(&gateway)?;
        for &id in &own {
            supervisor.start(&Spawn::agent(self.agent_bin, &shared, &logs, gateway_pid, id, 0, &go))?;
        }
        let services = RunServices::create(&run, &shape)
            .with_context(|| format!("making the services of {} (another process made one first?)", run.as_str()))?;
        use std::io::Write;
        go_writer.write_all(&vec![1u8; own.len() + 1]).context("letting the host's processes go")?;
        drop(go_writer);
        let outcome = supervisor.supervise(&|| services.outsiders(), &|_| {}, &Vec::new).await;
        drop(services);
        drop(_cleanup);
        drop(lock);
        let outcome = outcome?;
        let died: Vec<String> = outcome.failures.iter().map(|f| f.role.to_string()).collect();
        Ok(match (outcome.world_finished, died.is_empty()) {
            (true, true) => format!("{} sensors, ended; logs in {}", own.len(), logs.display()),
            (true, false) => format!("ended, but {} died; logs in {}", died.join(", "), logs.display()),
            (false, _) => format!("the gateway did not finish ({}); logs in {}", died.join(", "), logs.display()),
        })
    }
}

/// Removes the files of a host's part of a run when dropped (its end, or an error on the way).
struct RemoveOnDrop(RunId);

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        match remove_run_files(&self.0) {
            Ok(removed) => tracing::info!(removed, "host's run files removed"),
            Err(e) => eprintln!("flock host: removing the files of {}: {e}", self.0.as_str()),
        }
    }
}
