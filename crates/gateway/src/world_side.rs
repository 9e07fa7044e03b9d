//! The gateway on the world's host. To the world it stands in for every sensor of the other
//! hosts: for each it holds a node named as that sensor's process (`agent-<id>`, which the
//! world's liveness checks look for), the sensor's control port, its done notifier and its
//! beacon publisher (on which it puts what the sensor sent on its own host). It subscribes to
//! those sensors' observations itself, and to the beacons of the world host's own sensors that
//! another host may hear ([`Border`]).
//!
//! Round k: when the world's tick event says the observations are out, it reads the other
//! hosts' observations and the beacons and protocol messages its own sensors sent in round
//! k − 1 (all out: the world has every control of k − 1), and sends each host one
//! [`Frame::Observe`]. As each host's [`Frame::Answer`]s come, it puts their envelopes on the
//! proxies' beacon ports first, then their controls on the proxies' control ports, and
//! notifies done: the world integrates round k only with every control, so its own sensors
//! find round k's envelopes of other hosts waiting when round k + 1 begins.

use crate::border::Border;
use crate::frame::{Frame, Relayed};
use crate::link::{Input, Link, LinkError};
use crate::plan::{HostIndex, Plan, WORLD_HOST};
use crate::watched::{Outgoing, Watched};
use crate::GatewayError;
use flock_ipc::{
    agent_node_name, beacon_limits, observation_limits, process_alive, run_node, ControlPublisher, ControlSample,
    EnvelopePublisher, EventLimits, ObservationSubscriber, RunId, ServiceNames, WakeListener, WakeNotifier,
};
use flock_model::scenario::Scenario;
use flock_proto::{codec, AgentId, MessageKind, Observation};
use iceoryx2::prelude::*;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// One sensor of another host, as the world sees it.
struct Proxy {
    _node: Node<ipc::Service>,
    control: ControlPublisher,
    done: WakeNotifier,
    beacon: EnvelopePublisher,
}

/// Longest single wait, so that the world's end and lost hosts are noticed in time.
const BLOCK_AT_MOST: Duration = Duration::from_millis(10);

/// How long the gateway waits for the other hosts' reports at the end.
const REPORT_TIMEOUT: Duration = Duration::from_secs(5);

/// What the world's host's gateway reports at its end (`logs/gateway.json`).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct WorldSideReport {
    /// Every host's crossings, this one's included.
    pub crossings: crate::crossings::Crossings,
    /// Hosts lost during the run, with the round the loss was noticed in.
    pub lost: BTreeMap<String, u64>,
    /// Hosts that sent no report at the end.
    pub unreported: Vec<String>,
    /// Rounds relayed.
    pub rounds: u64,
    /// Frames that were no frame.
    pub garbage_frames: u64,
}

/// The gateway on the world's host.
pub struct WorldSide {
    plan: Plan,
    node: Node<ipc::Service>,
    tick: WakeListener,
    observations: Vec<Option<ObservationSubscriber>>,
    proxies: Vec<Option<Proxy>>,
    watched: Watched,
    /// Envelopes of this host's sensors read ahead of their round.
    early: Vec<Outgoing>,
    border: Border,
    link: Link,
    lost: Vec<bool>,
    complete: Vec<bool>,
    world_pid: u32,
    report: WorldSideReport,
    decoded: Vec<Observation>,
}

impl WorldSide {
    /// Opens every port of the world's host's side of run `plan` (iceoryx2 run `run`) and joins
    /// the run over `session`.
    pub fn new(
        plan: Plan,
        scenario: &Scenario,
        max_listeners: usize,
        world_pid: u32,
        session: zenoh::Session,
    ) -> Result<Self, GatewayError> {
        let run = RunId::new(&plan.run)?;
        let names = ServiceNames::new(run.clone());
        let n = plan.assignment.len();
        let node = run_node("gateway", &run)?;
        let tick = WakeListener::create(&node, &names.tick_event(), &EventLimits::tick(n))?;
        let limits = observation_limits(n, scenario.targets.len(), scenario.obstacles.len(), scenario.sensing);
        let beacon_limits = beacon_limits(max_listeners, n);
        let (mut observations, mut proxies) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for id in AgentId::all(n) {
            if plan.host_of(id) == WORLD_HOST {
                observations.push(None);
                proxies.push(None);
                continue;
            }
            observations.push(Some(ObservationSubscriber::create(&node, &names.observation(id), &limits)?));
            let proxy_node = run_node(&agent_node_name(id), &run)?;
            proxies.push(Some(Proxy {
                control: ControlPublisher::create(&proxy_node, &names.control(id))?,
                done: WakeNotifier::create(&proxy_node, &names.done_event(), &EventLimits::done(n))?,
                beacon: EnvelopePublisher::create(&proxy_node, &names.beacon(id), &beacon_limits)?,
                _node: proxy_node,
            }));
        }
        let hosts = plan.hosts.len();
        let border = Border::new(WORLD_HOST, &plan.assignment, hosts, scenario.radio.port_linger_rounds);
        let link = Link::join(session, &plan, WORLD_HOST)?;
        Ok(Self {
            watched: Watched::new(names, beacon_limits),
            node,
            tick,
            observations,
            proxies,
            early: Vec::new(),
            border,
            link,
            lost: vec![false; hosts],
            complete: vec![false; hosts],
            world_pid,
            report: WorldSideReport::default(),
            decoded: Vec::new(),
            plan,
        })
    }

    /// Waits until every other host's gateway is ready (its sensors have greeted it), at most
    /// `timeout`, then greets the world for their sensors. The error names the hosts not ready.
    pub fn await_hosts(&mut self, timeout: Duration) -> Result<(), GatewayError> {
        let until = Instant::now() + timeout;
        let mut ready = vec![false; self.plan.hosts.len()];
        ready[WORLD_HOST as usize] = true;
        while !ready.iter().all(|&r| r) {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                let hosts =
                    (self.plan.sensor_hosts()).filter(|&h| !ready[h as usize]).map(|h| self.plan.name(h).to_string());
                return Err(GatewayError::NotReady { hosts: hosts.collect(), waited: timeout });
            }
            match self.link.next(left.min(BLOCK_AT_MOST)) {
                Some(Input::Frame(Frame::Ready { from })) => ready[from as usize] = true,
                Some(Input::Left(host)) => return Err(GatewayError::HostLeft(self.plan.name(host).to_string())),
                Some(_) | None => {}
            }
            if !process_alive(self.world_pid) {
                return Err(GatewayError::WorldGone);
            }
        }
        for id in AgentId::all(self.plan.assignment.len()) {
            if let Some(proxy) = &self.proxies[id.index()] {
                proxy.control.send(ControlSample::hello(id))?;
            }
        }
        tracing::info!(hosts = self.plan.hosts.len() - 1, "every host is ready; greeted the world for their sensors");
        Ok(())
    }

    /// Relays rounds until the world has ended the run; then tells the other hosts and
    /// collects their reports.
    pub fn run(mut self) -> Result<WorldSideReport, GatewayError> {
        let mut tick_pending = false;
        loop {
            if !tick_pending && !self.await_tick()? {
                break;
            }
            tick_pending = match self.begin_round()? {
                Some(round) => {
                    self.report.rounds += 1;
                    self.await_answers(round)?
                }
                None => false,
            };
        }
        self.end()
    }

    /// Waits for the world's tick event; `false` when the world has ended the run instead.
    fn await_tick(&mut self) -> Result<bool, GatewayError> {
        let mut last_check = Instant::now();
        loop {
            let mut fired = false;
            self.tick.wait(BLOCK_AT_MOST, |_| fired = true)?;
            if fired {
                return Ok(true);
            }
            while let Some(input) = self.link.next(Duration::ZERO) {
                self.take(input, None)?;
            }
            if last_check.elapsed() >= Duration::from_millis(50) {
                last_check = Instant::now();
                if !process_alive(self.world_pid) {
                    return Ok(false);
                }
            }
        }
    }

    /// Reads round k's observations of the other hosts' sensors and this host's envelopes of
    /// round k − 1, and sends each host its [`Frame::Observe`]; returns k, or `None` if no
    /// sensor of another host is observed any more (the world goes on without them).
    fn begin_round(&mut self) -> Result<Option<u64>, GatewayError> {
        let n = self.plan.assignment.len();
        let mut by_host: Vec<Vec<Relayed>> = vec![Vec::new(); self.plan.hosts.len()];
        self.decoded.clear();
        let mut round = None;
        for id in AgentId::all(n) {
            let Some(port) = self.observations[id.index()].as_mut() else { continue };
            // Lock-step: one observation a round; a newer one replaces an unread older one.
            while let Some((bytes, decoded)) =
                port.receive_bytes(|b| (b.to_vec(), codec::decode::<Observation>(b).ok()))?
            {
                let Some(obs) = decoded else { continue };
                round = Some(obs.tick);
                let host = self.plan.host_of(id);
                by_host[host as usize].retain(|r| r.sensor != id.0);
                by_host[host as usize].push(Relayed { sensor: id.0, bytes });
                self.decoded.push(obs);
            }
        }
        let Some(round) = round else { return Ok(None) };
        for obs in &self.decoded {
            self.border.note(obs.tick, obs.id, &obs.radio);
        }
        let envelopes = self.own_envelopes(round)?;
        self.watched.follow(&self.node, &self.border, self.plan.sensors_of(WORLD_HOST), round)?;
        for host in self.plan.sensor_hosts() {
            self.complete[host as usize] = false;
            if self.lost[host as usize] {
                continue;
            }
            let unobserved = (self.plan.sensors_of(host))
                .filter(|id| self.observations[id.index()].as_ref().is_some_and(|p| !p.has_publisher()))
                .map(|id| id.0)
                .collect();
            let mut frame_envelopes = Vec::new();
            for (from, sent, kind, bytes) in &envelopes {
                if self.border.reaches(*from, *sent, host) {
                    self.link.crossings.message(WORLD_HOST, host, *kind, bytes.len());
                    frame_envelopes.push(Relayed { sensor: from.0, bytes: bytes.clone() });
                }
            }
            let observations = std::mem::take(&mut by_host[host as usize]);
            for o in &observations {
                self.link.crossings.message(WORLD_HOST, host, MessageKind::Observation, o.bytes.len());
            }
            let lost = (0..self.lost.len()).filter(|&h| self.lost[h]).map(|h| h as HostIndex).collect();
            let frame = Frame::Observe { round, observations, envelopes: frame_envelopes, unobserved, lost };
            self.link.send(host, &frame)?;
        }
        Ok(Some(round))
    }

    /// This host's envelopes of round `round − 1` from the senders watched, by sender, each
    /// sender's in sending order; those of `round` already out wait for the next round.
    fn own_envelopes(&mut self, round: u64) -> Result<Vec<Outgoing>, GatewayError> {
        let mut read = std::mem::take(&mut self.early);
        self.watched.drain_all(&mut read)?;
        let (mut out, mut early) = (Vec::new(), Vec::new());
        for e in read {
            match e.1 + 1 {
                sent_next if sent_next == round => out.push(e),
                sent_next if sent_next > round => early.push(e),
                _ => {}
            }
        }
        self.early = early;
        // The sort is stable: each sender's stay in sending order.
        out.sort_by_key(|e| e.0);
        Ok(out)
    }

    /// Relays the answers of round `round` until every host still there has sent its last;
    /// `true` if the world's next tick came first (it went on without some sensors).
    fn await_answers(&mut self, round: u64) -> Result<bool, GatewayError> {
        let mut last_check = Instant::now();
        loop {
            let waiting = (self.plan.sensor_hosts()).any(|h| !self.lost[h as usize] && !self.complete[h as usize]);
            if !waiting {
                return Ok(false);
            }
            if let Some(input) = self.link.next(BLOCK_AT_MOST) {
                self.take(input, Some(round))?;
                continue;
            }
            let mut fired = false;
            self.tick.wait(Duration::ZERO, |_| fired = true)?;
            if fired {
                return Ok(true);
            }
            if last_check.elapsed() >= Duration::from_millis(50) {
                last_check = Instant::now();
                if !process_alive(self.world_pid) {
                    return Ok(false);
                }
            }
        }
    }

    /// Acts on one input during round `round` (`None` between rounds).
    fn take(&mut self, input: Input, round: Option<u64>) -> Result<(), GatewayError> {
        match input {
            Input::Frame(Frame::Answer { from, round: answered, controls, envelopes, gone, complete }) => {
                if Some(answered) != round {
                    tracing::debug!(host = from, answered, "an answer of another round; dropped");
                    return Ok(());
                }
                for e in &envelopes {
                    if let Some(proxy) = self.proxies.get_mut(e.sensor as usize).and_then(Option::as_mut) {
                        proxy.beacon.send_bytes(&e.bytes)?;
                    }
                }
                for sample in &controls {
                    if let Some(proxy) = self.proxies.get(sample.id as usize).and_then(Option::as_ref) {
                        proxy.control.send(*sample)?;
                        proxy.done.notify(sample.id as usize)?;
                    }
                }
                for id in gone {
                    if self.proxies.get_mut(id as usize).and_then(Option::take).is_some() {
                        tracing::warn!(sensor = id, host = %self.plan.name(from), "the sensor's process on its host is gone");
                    }
                }
                if complete {
                    if let Some(c) = self.complete.get_mut(from as usize) {
                        *c = true;
                    }
                }
            }
            Input::Frame(Frame::Report { crossings, .. }) => self.report.crossings.add(&crossings),
            Input::Frame(Frame::Ready { .. } | Frame::Observe { .. } | Frame::End) => {}
            Input::Garbage(why) => {
                self.report.garbage_frames += 1;
                tracing::warn!("a frame that does not decode: {why}");
            }
            Input::Left(host) if host != WORLD_HOST && !self.lost[host as usize] => self.lose(host, round),
            Input::Left(_) | Input::Joined(_) => {}
        }
        Ok(())
    }

    /// Host `host` is gone: its sensors' stand-ins go, so the world finds their processes gone.
    fn lose(&mut self, host: HostIndex, round: Option<u64>) {
        self.lost[host as usize] = true;
        let name = self.plan.name(host).to_string();
        let sensors: Vec<AgentId> = self.plan.sensors_of(host).collect();
        for id in &sensors {
            self.proxies[id.index()] = None;
        }
        tracing::warn!(host = %name, sensors = sensors.len(), round, "host lost: its sensors are gone");
        self.report.lost.insert(name, round.unwrap_or(0));
    }

    /// The world has ended the run: every host is told, and their reports are collected.
    fn end(mut self) -> Result<WorldSideReport, GatewayError> {
        let hosts: Vec<HostIndex> = self.plan.sensor_hosts().filter(|&h| !self.lost[h as usize]).collect();
        for &host in &hosts {
            self.link.send(host, &Frame::End)?;
        }
        let mut reported = vec![false; self.plan.hosts.len()];
        let until = Instant::now() + REPORT_TIMEOUT;
        while hosts.iter().any(|&h| !reported[h as usize] && !self.lost[h as usize]) && Instant::now() < until {
            match self.link.next(BLOCK_AT_MOST) {
                Some(Input::Frame(Frame::Report { from, crossings })) => {
                    reported[from as usize] = true;
                    self.report.crossings.add(&crossings);
                }
                Some(Input::Left(host)) => self.lost[host as usize] = true,
                _ => {}
            }
        }
        self.report.unreported =
            hosts.iter().filter(|&&h| !reported[h as usize]).map(|&h| self.plan.name(h).to_string()).collect();
        self.report.crossings.add(&self.link.crossings);
        let report = self.report.clone();
        self.link.close();
        Ok(report)
    }
}

impl From<LinkError> for GatewayError {
    fn from(e: LinkError) -> Self {
        GatewayError::Link(e)
    }
}
