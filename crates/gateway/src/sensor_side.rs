//! The gateway on a host other than the world's. To its host's sensors it is the world: it
//! publishes their observations, notifies `tick`, and collects their controls (they greet it
//! and take its pid as the world's). It also publishes, on the beacon service of every sensor
//! of another host, what that sensor sent, and subscribes to the beacons of its own sensors
//! that another host may hear ([`Border`]).
//!
//! Round k begins when the world's host's [`Frame::Observe`] of round k has come, and from
//! every other host still there its last [`Frame::Answer`] of round k − 1 (the end-of-round
//! marker): only then are the envelopes of round k − 1 of other hosts all in, and they are put
//! on their beacon ports before any observation of round k, so every sensor finds them when it
//! wakes. Once every live sensor of the host has answered round k, one answer goes to each
//! other host: the controls (to the world's host only) and the envelopes of round k that the
//! host may hear. A sensor still silent after a while is looked for: if its process is gone the
//! answer says so; an answer with what is in goes out meanwhile, so that a hung sensor holds up
//! only its own control (the world declares it dead after its deadlines, and says so in the next
//! round's observations).

use crate::border::Border;
use crate::frame::{Frame, Relayed};
use crate::link::{Input, Link};
use crate::plan::{HostIndex, Plan, WORLD_HOST};
use crate::watched::Watched;
use crate::GatewayError;
use flock_ipc::{
    agent_node_name, alive_node_names, beacon_limits, control_block, observation_limits, run_node, ControlSample,
    ControlSender, ControlSubscriber, EnvelopePublisher, EventLimits, ObservationPublisher, RunId, ServiceNames,
    WakeListener, WakeNotifier, HELLO_TICK, WORLD_NODE_NAME,
};
use flock_model::scenario::Scenario;
use flock_proto::{codec, AgentId, Observation};
use iceoryx2::prelude::*;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// Longest single wait, so that frames and deadlines are looked at in time.
const BLOCK_AT_MOST: Duration = Duration::from_millis(10);

/// How long into a round silent sensors are looked for, and a partial answer goes out.
const LOOK_AFTER: Duration = Duration::from_millis(50);

/// How the gateway's run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorSideEnding {
    /// The world's host said the run is over.
    Ended,
    /// The world's host's gateway is gone.
    WorldHostLost,
    /// This host's launcher (`flock host`) is gone.
    LauncherGone,
}

/// The gateway on a host other than the world's.
pub struct SensorSide {
    plan: Plan,
    me: HostIndex,
    run: RunId,
    node: Node<ipc::Service>,
    observations: Vec<Option<ObservationPublisher>>,
    controls_in: BTreeMap<usize, ControlSubscriber>,
    tick: WakeNotifier,
    done: WakeListener,
    remote_beacons: Vec<Option<EnvelopePublisher>>,
    watched: Watched,
    border: Border,
    link: Link,
    lost: Vec<bool>,
    /// Frames that came ahead of their round: the world's host's observations by round, and
    /// other hosts' answers (envelopes and whether complete) by (host, round).
    observe: BTreeMap<u64, Frame>,
    answers: BTreeMap<(HostIndex, u64), (Vec<Relayed>, bool)>,
    /// The sensors observed this round and whether each answered.
    observed: Vec<AgentId>,
    answered: Vec<bool>,
    /// Sensors whose processes are gone.
    gone: Vec<bool>,
    ended: Option<SensorSideEnding>,
    /// The launcher (`flock host`): if it goes, nobody would clean up, so the gateway ends.
    parent: u32,
}

impl SensorSide {
    /// Opens every port of host `me`'s side of run `plan` and joins the run over `session`.
    pub fn new(
        plan: Plan,
        me: HostIndex,
        scenario: &Scenario,
        max_listeners: usize,
        session: zenoh::Session,
    ) -> Result<Self, GatewayError> {
        let run = RunId::new(&plan.local_run(me))?;
        let names = ServiceNames::new(run.clone());
        let n = plan.assignment.len();
        let node = run_node(WORLD_NODE_NAME, &run)?;
        let limits = observation_limits(n, scenario.targets.len(), scenario.obstacles.len(), scenario.sensing);
        let beacon_limits = beacon_limits(max_listeners, n);
        let (mut observations, mut remote_beacons, mut controls_in) = (Vec::new(), Vec::new(), BTreeMap::new());
        for id in AgentId::all(n) {
            if plan.host_of(id) == me {
                observations.push(Some(ObservationPublisher::create(&node, &names.observation(id), &limits)?));
                remote_beacons.push(None);
                let block = control_block(id);
                if let std::collections::btree_map::Entry::Vacant(e) = controls_in.entry(block) {
                    e.insert(ControlSubscriber::create(&node, &names.control_block(block), block)?);
                }
            } else {
                observations.push(None);
                remote_beacons.push(Some(EnvelopePublisher::create(&node, &names.beacon(id), &beacon_limits)?));
            }
        }
        let tick = WakeNotifier::create(&node, &names.tick_event(), &EventLimits::tick(n))?;
        let done = WakeListener::create(&node, &names.done_event(), &EventLimits::done(n))?;
        let hosts = plan.hosts.len();
        let border = Border::new(me, &plan.assignment, hosts, scenario.radio.port_linger_rounds);
        let link = Link::join(session, &plan, me)?;
        Ok(Self {
            me,
            run,
            watched: Watched::new(names, beacon_limits),
            node,
            observations,
            controls_in,
            tick,
            done,
            remote_beacons,
            border,
            link,
            lost: vec![false; hosts],
            observe: BTreeMap::new(),
            answers: BTreeMap::new(),
            observed: Vec::new(),
            answered: vec![false; n],
            gone: vec![false; n],
            ended: None,
            parent: std::os::unix::process::parent_id(),
            plan,
        })
    }

    /// Waits until every sensor of the host has greeted (at most `timeout`), then tells the
    /// world's host it is ready. The error names the sensors still silent.
    pub fn await_greetings(&mut self, timeout: Duration) -> Result<(), GatewayError> {
        let mine: Vec<AgentId> = self.plan.sensors_of(self.me).collect();
        let mut greeted = vec![false; self.plan.assignment.len()];
        let until = Instant::now() + timeout;
        while mine.iter().any(|id| !greeted[id.index()]) {
            for port in self.controls_in.values_mut() {
                while let Some((sender, sample)) = port.receive()? {
                    if let (ControlSender::Sensor(id), HELLO_TICK) = (sender, sample.tick) {
                        greeted[id.index()] = true;
                    }
                }
            }
            if Instant::now() >= until {
                let silent = mine.iter().filter(|id| !greeted[id.index()]).map(|id| id.0).take(20).collect();
                return Err(GatewayError::Greetings { silent, waited: timeout });
            }
            if let Some(Input::Left(WORLD_HOST)) = self.link.next(Duration::ZERO) {
                return Err(GatewayError::HostLeft(self.plan.name(WORLD_HOST).to_string()));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        self.link.send(WORLD_HOST, &Frame::Ready { from: self.me })?;
        tracing::info!(sensors = mine.len(), "every sensor of this host greeted; ready");
        Ok(())
    }

    /// Relays rounds until the world's host ends the run or is lost; then reports what this
    /// host sent across.
    pub fn run(mut self) -> Result<SensorSideEnding, GatewayError> {
        let mut next = 0u64;
        loop {
            let Some(observe) = self.await_round(next)? else { break };
            let round = self.begin_round(observe)?;
            self.collect(round)?;
            next = round + 1;
        }
        let ending = self.ended.unwrap_or(SensorSideEnding::Ended);
        // The sensors end once their observation service has lost its publisher.
        self.observations.iter_mut().for_each(|o| *o = None);
        if ending == SensorSideEnding::Ended {
            let crossings = self.link.crossings.clone();
            self.link.send(WORLD_HOST, &Frame::Report { from: self.me, crossings })?;
        }
        self.link.close();
        Ok(ending)
    }

    /// Waits until the next round from `next` on may begin (its observations have come, and
    /// every other host's last answer of the round before); its observations, or `None` at the
    /// end.
    fn await_round(&mut self, next: u64) -> Result<Option<Frame>, GatewayError> {
        loop {
            self.watch_launcher();
            if self.ended.is_some() {
                return Ok(None);
            }
            if let Some(round) = self.observe.keys().copied().find(|&r| r >= next) {
                let others_done = (self.plan.sensor_hosts())
                    .filter(|&h| h != self.me && !self.lost[h as usize])
                    .all(|h| round == 0 || self.answers.get(&(h, round - 1)).is_some_and(|(_, complete)| *complete));
                if others_done {
                    return Ok(self.observe.remove(&round));
                }
            }
            if let Some(input) = self.link.next(BLOCK_AT_MOST) {
                self.take(input);
            }
        }
    }

    /// Acts on one input.
    fn take(&mut self, input: Input) {
        match input {
            Input::Frame(frame @ Frame::Observe { .. }) => {
                if let Frame::Observe { round, lost, .. } = &frame {
                    for &h in lost {
                        self.lose(h);
                    }
                    self.observe.insert(*round, frame);
                }
            }
            Input::Frame(Frame::Answer { from, round, envelopes, complete, .. }) => {
                let entry = self.answers.entry((from, round)).or_default();
                entry.0.extend(envelopes);
                entry.1 |= complete;
            }
            Input::Frame(Frame::End) => self.ended = Some(SensorSideEnding::Ended),
            Input::Frame(Frame::Ready { .. } | Frame::Report { .. }) | Input::Joined(_) => {}
            Input::Garbage(why) => tracing::warn!("a frame that does not decode: {why}"),
            Input::Left(WORLD_HOST) => self.ended = Some(SensorSideEnding::WorldHostLost),
            Input::Left(host) => self.lose(host),
        }
    }

    /// Ends the run if this host's launcher is gone.
    fn watch_launcher(&mut self) {
        if std::os::unix::process::parent_id() != self.parent {
            self.ended.get_or_insert(SensorSideEnding::LauncherGone);
        }
    }

    fn lose(&mut self, host: HostIndex) {
        if host != self.me && !self.lost[host as usize] {
            self.lost[host as usize] = true;
            tracing::warn!(host = %self.plan.name(host), "host lost");
        }
    }

    /// Puts the other hosts' envelopes of round `round − 1` on their beacon ports, then this
    /// host's observations of round `round` on theirs, and wakes the sensors; returns the round.
    fn begin_round(&mut self, observe: Frame) -> Result<u64, GatewayError> {
        let Frame::Observe { round: observed_round, observations, envelopes, unobserved, .. } = observe else {
            return Err(GatewayError::Protocol("a round begins only with the world's host's observations"));
        };
        let mut all = envelopes;
        let earlier: Vec<(HostIndex, u64)> =
            self.answers.keys().filter(|(_, r)| *r < observed_round).copied().collect();
        for key in earlier {
            if let Some((envelopes, _)) = self.answers.remove(&key) {
                if key.1 + 1 == observed_round {
                    all.extend(envelopes);
                }
            }
        }
        // As the in-process bus offers them: by sender, each sender's in sending order.
        all.sort_by_key(|e| e.sensor);
        for e in &all {
            if let Some(port) = self.remote_beacons.get_mut(e.sensor as usize).and_then(Option::as_mut) {
                port.send_bytes(&e.bytes)?;
            }
        }
        for id in unobserved {
            // The world declared it dead: its process learns so when its publisher goes.
            if let Some(slot) = self.observations.get_mut(id as usize) {
                *slot = None;
            }
        }
        self.observed.clear();
        let mut decoded = Vec::with_capacity(observations.len());
        for o in &observations {
            if let Ok(obs) = codec::decode::<Observation>(&o.bytes) {
                self.border.note(obs.tick, obs.id, &obs.radio);
                decoded.push(obs.id);
            }
        }
        self.watched.follow(&self.node, &self.border, self.plan.sensors_of(self.me), observed_round)?;
        for (o, id) in observations.iter().zip(decoded) {
            let Some(port) = self.observations.get_mut(id.index()).and_then(Option::as_mut) else { continue };
            port.send_bytes(&o.bytes)?;
            self.answered[id.index()] = false;
            self.observed.push(id);
        }
        self.tick.notify(0)?;
        Ok(observed_round)
    }

    /// Collects the controls of round `round` and sends the answers.
    fn collect(&mut self, round: u64) -> Result<(), GatewayError> {
        let started = Instant::now();
        let mut looked = false;
        let mut controls: Vec<ControlSample> = Vec::new();
        let mut answering: Vec<AgentId> = Vec::new();
        let mut gone_now: Vec<u32> = Vec::new();
        let mut woken = Vec::new();
        loop {
            woken.clear();
            self.done.wait(BLOCK_AT_MOST, |id| woken.push(id))?;
            self.read_controls(round, &mut controls, &mut answering)?;
            let missing: Vec<AgentId> = self
                .observed
                .iter()
                .copied()
                .filter(|id| !self.answered[id.index()] && !self.gone[id.index()])
                .collect();
            if missing.is_empty() {
                return self.answer(round, &mut controls, &mut answering, &mut gone_now, true);
            }
            if !looked && started.elapsed() >= LOOK_AFTER {
                looked = true;
                let alive = alive_node_names(&self.run)?;
                for id in missing {
                    if !alive.contains(&agent_node_name(id)) {
                        self.gone[id.index()] = true;
                        self.observations[id.index()] = None;
                        gone_now.push(id.0);
                        tracing::warn!(sensor = %id, "the sensor's process is gone");
                    }
                }
                // What is in goes out now; the silent sensors' controls follow if they come.
                self.answer(round, &mut controls, &mut answering, &mut gone_now, false)?;
                continue;
            }
            while let Some(input) = self.link.next(Duration::ZERO) {
                self.take(input);
            }
            self.watch_launcher();
            // The world went on without the silent sensors (it declared them dead), or ended.
            if self.ended.is_some() || self.observe.keys().any(|&r| r > round) {
                return self.answer(round, &mut controls, &mut answering, &mut gone_now, true);
            }
        }
    }

    /// Reads the controls of round `round` waiting on the control ports of the host's sensors.
    fn read_controls(
        &mut self,
        round: u64,
        controls: &mut Vec<ControlSample>,
        answering: &mut Vec<AgentId>,
    ) -> Result<(), GatewayError> {
        for port in self.controls_in.values_mut() {
            for _ in 0..flock_ipc::CONTROL_BLOCK * flock_ipc::CONTROL_BUFFER {
                let Some((sender, sample)) = port.receive()? else { break };
                let ControlSender::Sensor(id) = sender else { continue };
                if sample.tick == round && !self.answered[id.index()] && self.observed.contains(&id) {
                    self.answered[id.index()] = true;
                    controls.push(sample);
                    answering.push(id);
                }
            }
        }
        Ok(())
    }

    /// Sends what is in of round `round`: the controls to the world's host, and to every host
    /// the envelopes of the answering sensors it may hear; `complete` marks the last.
    fn answer(
        &mut self,
        round: u64,
        controls: &mut Vec<ControlSample>,
        answering: &mut Vec<AgentId>,
        gone: &mut Vec<u32>,
        complete: bool,
    ) -> Result<(), GatewayError> {
        answering.sort();
        let mut envelopes = Vec::new();
        for &id in answering.iter() {
            self.watched.drain(id, &mut envelopes)?;
        }
        for host in 0..self.plan.hosts.len() as HostIndex {
            if host == self.me || self.lost[host as usize] {
                continue;
            }
            let mut relayed = Vec::new();
            for (from, sent, kind, bytes) in &envelopes {
                if *sent == round && self.border.reaches(*from, *sent, host) {
                    self.link.crossings.message(self.me, host, *kind, bytes.len());
                    relayed.push(Relayed { sensor: from.0, bytes: bytes.clone() });
                }
            }
            let (to_world, gone_list) = match host {
                WORLD_HOST => (controls.clone(), gone.clone()),
                _ => (Vec::new(), Vec::new()),
            };
            if host == WORLD_HOST {
                for _ in &to_world {
                    self.link.crossings.message(
                        self.me,
                        host,
                        flock_proto::MessageKind::Control,
                        flock_proto::codec::CONTROL_WIRE_BYTES,
                    );
                }
            }
            if !complete && relayed.is_empty() && to_world.is_empty() && gone_list.is_empty() {
                continue;
            }
            let frame = Frame::Answer {
                from: self.me,
                round,
                controls: to_world,
                envelopes: relayed,
                gone: gone_list,
                complete,
            };
            self.link.send(host, &frame)?;
        }
        controls.clear();
        answering.clear();
        gone.clear();
        Ok(())
    }
}
