//! [`MultiProcessRuntime`]: the world's side of the lock-step rounds over iceoryx2. Each round
//! it publishes every live sensor's observation on that sensor's service, wakes the sensors,
//! and collects one control per live sensor; a sensor whose process is gone, or that misses
//! too many deadlines, is declared dead.

use crate::WorldError;
use flock_ipc::BadControl;
use flock_ipc::{
    agent_node_name, alive_node_names, control_block, control_blocks, observation_limits, reclaim_dead_nodes, run_node,
    ControlSender, ControlSubscriber, EventLimits, ObservationPublisher, Pace, RunId, ServiceNames, Step, WaitStrategy,
    WakeListener, WakeNotifier, HELLO_TICK, WORLD_NODE_NAME,
};
use flock_model::faults::{FaultCounts, Schedule};
use flock_model::initial::InitialState;
use flock_model::scenario::Scenario;
use flock_model::World;
use flock_proto::{codec, AgentId, Control, MessageKind, TrafficTally};
use flock_sim::{AnswerTimes, ControlRejects, Death, MultiProcessReport, RoundError, Rounds, RuntimeEvent};
use iceoryx2::prelude::*;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// How the world waits and when it gives up on a sensor.
#[derive(Debug, Clone)]
pub struct Options {
    /// Wait strategy (shared with the sensors).
    pub wait: WaitStrategy,
    /// Lock-step or real time.
    pub pace: Pace,
    /// Lock-step: silence after which a sensor's process is checked.
    pub deadline: Duration,
    /// Lock-step: deadlines in a row an alive but silent sensor may miss.
    pub missed_deadlines: u32,
    /// Subscriber limit of the beacon services (reported only; the sensors use it).
    pub max_listeners: usize,
    /// The run directory the world tells its progress in ([`flock_ipc::RunProgress`]), if any.
    pub progress_dir: Option<std::path::PathBuf>,
}

/// How long into a round the world first looks whether the processes of the sensors still
/// silent are gone (at most; a tenth of the deadline if that is shorter), so that a killed
/// sensor costs the others this long rather than a whole deadline.
const LOOK_FOR_THE_GONE_AFTER: Duration = Duration::from_millis(100);

/// How long the world waits for a restarted sensor's fresh process to greet, and for a
/// crashed sensor's process to end.
const RESTART_TIMEOUT: Duration = Duration::from_secs(crate::STARTUP_TIMEOUT_S);

/// A restarted sensor's fresh process did not greet in time.
#[derive(Debug, thiserror::Error)]
#[error("sensor {sensor} was to restart, but no fresh process greeted within {waited:?}")]
struct NoRestart {
    sensor: AgentId,
    waited: Duration,
}

/// How long one sensor's answers took, from the publication of its observation to the arrival
/// of its control.
#[derive(Debug, Clone, Copy, Default)]
struct AnswerTally {
    count: u64,
    total_ms: f64,
    max_ms: f64,
    max_at_tick: u64,
}

impl AnswerTally {
    /// An answer of `ms` to the observation of `tick`.
    fn add(&mut self, ms: f64, tick: u64) {
        self.count += 1;
        self.total_ms += ms;
        if ms > self.max_ms {
            (self.max_ms, self.max_at_tick) = (ms, tick);
        }
    }
}

/// Sensors named in the report's slowest answers.
const SLOWEST_REPORTED: usize = 5;

/// Longest single block on the done event, so deadlines are checked on time.
const BLOCK_AT_MOST: Duration = Duration::from_millis(10);

/// The world process's runtime.
pub struct MultiProcessRuntime {
    run: RunId,
    options: Options,
    world: World,
    /// Kept alive for as long as the ports (they belong to it).
    _node: Node<ipc::Service>,
    /// Each sensor's observation publisher; dropped when the sensor is declared dead, which
    /// tells a process that is still there (it was stopped or hung, and wakes) to exit.
    observations: Vec<Option<ObservationPublisher>>,
    /// The control services, one per block of sensors ([`flock_ipc::CONTROL_BLOCK`]).
    controls_in: Vec<ControlSubscriber>,
    tick_event: Option<WakeNotifier>,
    done_event: Option<WakeListener>,
    controls: Vec<Control>,
    applied: Vec<(AgentId, Control)>,
    traffic: Vec<TrafficTally>,
    answered: Vec<bool>,
    missing: Vec<AgentId>,
    woken: Vec<AgentId>,
    silent_deadlines: Vec<u32>,
    late_ticks: Vec<u32>,
    deadline_misses: Vec<u64>,
    /// What happened to sensors this round, for `events.jsonl`, in order.
    events: Vec<RuntimeEvent>,
    /// The scenario's `[faults]`: crashes and restarts the world applies, partitions it reports
    /// (the sensors apply the message faults to their own inboxes).
    schedule: Option<Schedule>,
    /// Crashes and restarts, and what the sensors' inboxes reported of message faults.
    fault_counts: FaultCounts,
    /// Whether each sensor said in its last control that its protocol has settled.
    settled: Vec<bool>,
    /// Sensors crashed this round whose processes may not be gone yet.
    crashing: Vec<AgentId>,
    /// The `hang` process faults.
    hangs: crate::hang::Hangs,
    /// Control samples rejected, per sensor.
    control_rejects: Vec<ControlRejects>,
    /// Per sensor: how long its answers took.
    answers: Vec<AnswerTally>,
    /// When this round's observations were published.
    published: Instant,
    /// How long into its round each sensor declared dead was declared (ms).
    detection_ms: BTreeMap<String, f64>,
    names: ServiceNames,
    observation_limits: flock_ipc::PortLimits,
    created: Instant,
    parent: u32,
    startup: Duration,
    clock: Option<Instant>,
    /// Real-time pace: how far the last tick ended after its due time.
    behind: Duration,
    /// Ticks the run has in all (for its progress).
    total_ticks: u64,
    /// When the progress was last told.
    progress_told: Option<Instant>,
}

fn round_error(e: impl std::error::Error + Send + Sync + 'static) -> RoundError {
    RoundError::Transport(Box::new(e))
}

impl MultiProcessRuntime {
    /// The world of `scenario` in the given initial states, with every port of the world side
    /// of run `run` open.
    pub fn new(
        run: &RunId,
        scenario: &Scenario,
        initial: &[InitialState],
        options: Options,
    ) -> Result<Self, WorldError> {
        let n = initial.len();
        let names = ServiceNames::new(run.clone());
        let node = run_node(WORLD_NODE_NAME, run)?;
        let limits = observation_limits(n, scenario.targets.len(), scenario.obstacles.len(), scenario.sensing);
        let mut observations = Vec::with_capacity(n);
        for id in AgentId::all(n) {
            observations.push(Some(ObservationPublisher::create(&node, &names.observation(id), &limits)?));
        }
        let controls_in = (0..control_blocks(n))
            .map(|block| ControlSubscriber::create(&node, &names.control_block(block), block))
            .collect::<Result<Vec<_>, _>>()?;
        let (tick_event, done_event) = if options.wait.notifies() {
            (
                Some(WakeNotifier::create(&node, &names.tick_event(), &EventLimits::tick(n))?),
                Some(WakeListener::create(&node, &names.done_event(), &EventLimits::done(n))?),
            )
        } else {
            (None, None)
        };
        Ok(Self {
            run: run.clone(),
            options,
            world: World::new(scenario.world_config(), initial),
            _node: node,
            observations,
            controls_in,
            tick_event,
            done_event,
            controls: vec![Control::default(); n],
            applied: Vec::with_capacity(n),
            traffic: vec![TrafficTally::default(); n],
            answered: vec![false; n],
            missing: Vec::with_capacity(n),
            woken: Vec::new(),
            silent_deadlines: vec![0; n],
            late_ticks: vec![0; n],
            deadline_misses: vec![0; n],
            events: Vec::new(),
            schedule: Schedule::new(&scenario.faults, scenario.seed),
            fault_counts: FaultCounts::default(),
            crashing: Vec::new(),
            hangs: crate::hang::Hangs::new(scenario),
            control_rejects: vec![ControlRejects::default(); n],
            answers: vec![AnswerTally::default(); n],
            published: Instant::now(),
            detection_ms: BTreeMap::new(),
            settled: vec![false; n],
            names,
            observation_limits: limits,
            created: Instant::now(),
            parent: std::os::unix::process::parent_id(),
            startup: Duration::ZERO,
            clock: None,
            behind: Duration::ZERO,
            total_ticks: scenario.steps() + 1,
            progress_told: None,
        })
    }

    /// Waits until every sensor has greeted (its ports are open), at most `timeout`; the error
    /// names the sensors still silent.
    pub fn await_greetings(&mut self, timeout: Duration) -> Result<(), WorldError> {
        let n = self.controls.len();
        let mut greeted = vec![false; n];
        let mut left = n;
        let until = Instant::now() + timeout;
        while left > 0 {
            for port in &mut self.controls_in {
                while let Some((sender, sample)) = port.receive()? {
                    match sender {
                        ControlSender::Sensor(id) if sample.tick == HELLO_TICK && !greeted[id.index()] => {
                            greeted[id.index()] = true;
                            left -= 1;
                        }
                        ControlSender::Sensor(_) | ControlSender::Unknown => {}
                    }
                }
            }
            if std::os::unix::process::parent_id() != self.parent {
                return Err(WorldError::LauncherGone);
            }
            if flock_sim::interrupt::requested().is_some() {
                return Err(WorldError::Interrupted);
            }
            if Instant::now() >= until {
                let silent: Vec<usize> = (0..n).filter(|&i| !greeted[i]).take(20).collect();
                return Err(WorldError::Greetings { left, sensors: n, timeout, silent });
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        self.startup = self.created.elapsed();
        Ok(())
    }

    /// Seconds from the creation of the world's ports to the last greeting.
    pub fn startup_seconds(&self) -> f64 {
        self.startup.as_secs_f64()
    }

    /// The multi-process part of the summary; `since_launch`: seconds from the launcher's start
    /// to the last greeting, if known.
    pub fn report(&self, since_launch: Option<f64>) -> MultiProcessReport {
        let deadline_misses: BTreeMap<String, u64> = self
            .deadline_misses
            .iter()
            .enumerate()
            .filter(|(_, &m)| m > 0)
            .map(|(id, &m)| (id.to_string(), m))
            .collect();
        let controls_rejected = (self.control_rejects.iter().enumerate())
            .filter(|(_, r)| r.total() > 0)
            .map(|(id, r)| (id.to_string(), *r))
            .collect();
        let mut slowest: Vec<AnswerTimes> = (self.answers.iter().enumerate())
            .filter(|(_, a)| a.count > 0)
            .map(|(id, a)| AnswerTimes {
                sensor: AgentId::of_index(id),
                mean_ms: a.total_ms / a.count as f64,
                max_ms: a.max_ms,
                max_at_tick: a.max_at_tick,
            })
            .collect();
        let mut means: Vec<f64> = slowest.iter().map(|a| a.mean_ms).collect();
        means.sort_by(f64::total_cmp);
        let answer_ms_median = means.get(means.len() / 2).copied().unwrap_or(0.0);
        slowest.sort_by(|a, b| b.max_ms.total_cmp(&a.max_ms).then(a.sensor.cmp(&b.sensor)));
        slowest.truncate(SLOWEST_REPORTED);
        MultiProcessReport {
            wait: self.options.wait.name().to_string(),
            pace: self.options.pace.name().to_string(),
            max_listeners: self.options.max_listeners,
            startup_seconds: self.startup.as_secs_f64(),
            launch_to_first_round_seconds: since_launch,
            deadline_misses_total: self.deadline_misses.iter().sum(),
            deadline_misses,
            controls_rejected,
            controls_from_unknown_ports: self.controls_in.iter().map(ControlSubscriber::from_unknown_ports).sum(),
            slowest_answers: slowest,
            answer_ms_median,
            detection_ms: self.detection_ms.clone(),
            hangs: self.hangs.records().to_vec(),
            launch: None,
        }
    }

    fn publish_observations(&mut self) -> Result<(), RoundError> {
        self.missing.clear();
        for obs in self.world.observations() {
            let id = obs.id.index();
            // Only live sensors are observed, and only dead ones have lost their publisher.
            let Some(publisher) = self.observations[id].as_mut() else { continue };
            let bytes = publisher.send(obs).map_err(round_error)?;
            let tally = &mut self.traffic[id];
            *tally = TrafficTally::default();
            tally.record(MessageKind::Observation, bytes);
            self.answered[id] = false;
            self.missing.push(obs.id);
        }
        self.published = Instant::now();
        if let Some(event) = &self.tick_event {
            event.notify(0).map_err(round_error)?;
        }
        Ok(())
    }

    /// Reads what the sensors of control block `block` sent, at most a buffer's worth per
    /// sensor (a sensor flooding its port cannot keep the world reading), and takes each
    /// sample of a live sensor ([`MultiProcessRuntime::take`]). A dead sensor's late samples
    /// are no business of this round.
    fn take_block(&mut self, block: usize, tick: u64) -> Result<(), RoundError> {
        for _ in 0..flock_ipc::CONTROL_BLOCK * flock_ipc::CONTROL_BUFFER {
            let Some((sender, sample)) = self.controls_in[block].receive().map_err(round_error)? else { break };
            match sender {
                ControlSender::Sensor(id) if self.world.is_live(id) => self.take(id, sample, tick),
                ControlSender::Sensor(_) | ControlSender::Unknown => {}
            }
        }
        Ok(())
    }

    /// Takes `sample`, sent from sensor `id`'s port: the control of `tick` counts; in real
    /// time a late one only replaces its newest control; greetings are skipped. Every other
    /// sample is rejected and counted ([`ControlRejects`]): one that is no control of this
    /// sensor ([`flock_ipc::ControlSample::check`]), a further control of a tick already
    /// answered or past, one of a tick to come.
    fn take(&mut self, id: AgentId, sample: flock_ipc::ControlSample, tick: u64) {
        let i = id.index();
        let rejects = &mut self.control_rejects[i];
        match sample.check(id) {
            Err(BadControl::OtherSender) => rejects.other_sender += 1,
            Err(BadControl::Nonsense) => rejects.nonsense += 1,
            Ok(()) if sample.tick == HELLO_TICK => {}
            Ok(()) if sample.tick > tick => rejects.from_the_future += 1,
            Ok(()) if self.answered[i] => rejects.excess += 1,
            Ok(()) if sample.tick < tick => match self.options.pace {
                Pace::Realtime => self.controls[i] = sample.control(),
                Pace::Lockstep => rejects.excess += 1,
            },
            Ok(()) => {
                self.controls[i] = sample.control();
                self.answered[i] = true;
                self.silent_deadlines[i] = 0;
                self.late_ticks[i] = 0;
                self.traffic[i].add(&sample.sent());
                self.traffic[i].record(MessageKind::Control, codec::CONTROL_WIRE_BYTES);
                self.settled[i] = sample.settled();
                let f = sample.faults;
                let (lost, duplicated, delayed, partitioned) =
                    (f.lost as u64, f.duplicated as u64, f.delayed as u64, f.partitioned as u64);
                self.fault_counts.add_messages(&FaultCounts {
                    lost,
                    duplicated,
                    delayed,
                    partitioned,
                    ..FaultCounts::default()
                });
                self.answers[i].add(self.published.elapsed().as_secs_f64() * 1e3, tick);
            }
        }
    }

    fn poll(&mut self, ids: Option<&[AgentId]>, tick: u64) -> Result<(), RoundError> {
        match ids {
            Some(ids) => {
                // The blocks of the live sensors still to answer that woke the world (a sensor
                // declared dead that wakes later may still send: no business of this round).
                let mut last = None;
                for &id in ids {
                    let waited_for = id.index() < self.answered.len() && !self.answered[id.index()];
                    if waited_for && self.world.is_live(id) && last != Some(control_block(id)) {
                        last = Some(control_block(id));
                        self.take_block(control_block(id), tick)?;
                    }
                }
            }
            None => {
                // `missing` is in the order of ids, so each block is read once.
                let mut last = None;
                for k in 0..self.missing.len() {
                    let block = control_block(self.missing[k]);
                    if last != Some(block) {
                        last = Some(block);
                        self.take_block(block, tick)?;
                    }
                }
            }
        }
        let answered = &self.answered;
        self.missing.retain(|&id| !answered[id.index()]);
        Ok(())
    }

    /// Blocks on the done event (or yields), noting which sensors woke the world.
    fn pause(&mut self, since: Instant, until: Instant) -> Result<bool, RoundError> {
        match (self.options.wait.next_step(since), &self.done_event) {
            (Step::Block, Some(listener)) => {
                let left = until.saturating_duration_since(Instant::now()).min(BLOCK_AT_MOST);
                let woken = &mut self.woken;
                woken.clear();
                listener.wait(left, |id| woken.push(AgentId::of_index(id))).map_err(round_error)?;
                Ok(true)
            }
            _ => {
                std::thread::yield_now();
                Ok(false)
            }
        }
    }

    fn wait_lockstep(&mut self, tick: u64) -> Result<(), RoundError> {
        let started = Instant::now();
        let mut deadline = started + self.options.deadline;
        let mut look_for_the_gone = Some(started + LOOK_FOR_THE_GONE_AFTER.min(self.options.deadline / 10));
        self.poll(None, tick)?;
        while !self.missing.is_empty() {
            if flock_sim::interrupt::requested().is_some() {
                return Err(RoundError::Interrupted);
            }
            let now = Instant::now();
            if now >= deadline {
                self.poll(None, tick)?;
                for k in 0..self.missing.len() {
                    self.deadline_misses[self.missing[k].index()] += 1;
                }
                self.check_silent(tick)?;
                deadline = Instant::now() + self.options.deadline;
                continue;
            }
            if look_for_the_gone.is_some_and(|at| now >= at) {
                look_for_the_gone = None;
                self.poll(None, tick)?;
                self.bury_the_gone(tick)?;
                continue;
            }
            self.wait_once(started, look_for_the_gone.unwrap_or(deadline).min(deadline), tick)?;
        }
        Ok(())
    }

    /// One step of waiting for controls of `tick`: block or yield, then read what came (after
    /// a wake-up only the sensors that woke the world; after a block that timed out, all that
    /// are missing).
    fn wait_once(&mut self, started: Instant, until: Instant, tick: u64) -> Result<(), RoundError> {
        if self.pause(started, until)? && !self.woken.is_empty() {
            let woken = std::mem::take(&mut self.woken);
            self.poll(Some(&woken), tick)?;
            self.woken = woken;
            Ok(())
        } else {
            self.poll(None, tick)
        }
    }

    fn wait_realtime(&mut self, tick: u64) -> Result<(), RoundError> {
        let dt = Duration::from_secs_f64(self.world.config().dt);
        let clock = *self.clock.get_or_insert_with(Instant::now);
        let due = clock + dt * (tick as u32 + 1);
        let started = Instant::now();
        self.poll(None, tick)?;
        while !self.missing.is_empty() && Instant::now() < due {
            if flock_sim::interrupt::requested().is_some() {
                return Err(RoundError::Interrupted);
            }
            self.wait_once(started, due, tick)?;
        }
        let now = Instant::now();
        self.behind = now.saturating_duration_since(due);
        if let Some(left) = due.checked_duration_since(now) {
            std::thread::sleep(left);
        }
        let ticks_per_deadline = (self.options.deadline.as_secs_f64() / self.world.config().dt).max(1.0) as u32;
        let mut check = false;
        for k in 0..self.missing.len() {
            let i = self.missing[k].index();
            self.deadline_misses[i] += 1;
            self.late_ticks[i] += 1;
            check |= self.late_ticks[i] >= ticks_per_deadline;
        }
        if check {
            self.check_silent(tick)?;
            for k in 0..self.missing.len() {
                self.late_ticks[self.missing[k].index()] = 0;
            }
        }
        Ok(())
    }

    /// A deadline passed with sensors still silent: those whose process is gone die now, the
    /// others after `missed_deadlines` deadlines in a row.
    fn check_silent(&mut self, tick: u64) -> Result<(), RoundError> {
        self.bury_the_gone(tick)?;
        for k in 0..self.missing.len() {
            let id = self.missing[k];
            let i = id.index();
            self.silent_deadlines[i] += 1;
            tracing::warn!(sensor = %id, missed = self.silent_deadlines[i], "sensor missed its deadline");
            if self.silent_deadlines[i] >= self.options.missed_deadlines {
                self.declare_dead(id, format!("missed {} deadlines in a row", self.options.missed_deadlines));
            }
        }
        let world = &self.world;
        self.missing.retain(|&id| world.is_live(id));
        Ok(())
    }

    /// Declares dead every silent sensor whose process is gone, and drops it from the missing.
    /// The processes are listed first and the controls read again after: a sensor that sent
    /// its control and ended in between is not silent. Only then are the resources of dead
    /// processes removed (which would lose what they sent). The run ends if the launcher is
    /// gone (nobody would clean up or report).
    fn bury_the_gone(&mut self, tick: u64) -> Result<(), RoundError> {
        if std::os::unix::process::parent_id() != self.parent {
            return Err(RoundError::LauncherGone);
        }
        let alive = alive_node_names(&self.run).map_err(round_error)?;
        self.poll(None, tick)?;
        let mut buried = false;
        for k in 0..self.missing.len() {
            let id = self.missing[k];
            if !alive.contains(&agent_node_name(id)) {
                self.declare_dead(id, "process gone".to_string());
                buried = true;
            }
        }
        let world = &self.world;
        self.missing.retain(|&id| world.is_live(id));
        if buried {
            let reclaimed = reclaim_dead_nodes(&self.run).map_err(round_error)?;
            if reclaimed > 0 {
                tracing::info!(reclaimed, "removed the resources of dead processes");
            }
        }
        Ok(())
    }

    /// Crashes, restarts and partitions of the fault schedule that begin in round `tick`, as
    /// the in-process runtime applies them. A crashing sensor's process kills itself after
    /// its control of the round before (it knows the schedule too): it is dead from this round
    /// on whenever its process ends, and the round is integrated only once it has
    /// ([`MultiProcessRuntime::await_the_crashed`]). A restarted sensor's fresh process (the
    /// launcher starts it when the old one has ended) greets the world, which then observes
    /// it again from this round on.
    fn apply_schedule(&mut self, tick: u64) -> Result<(), RoundError> {
        let Some(schedule) = &self.schedule else { return Ok(()) };
        let crashes: Vec<AgentId> = schedule.crashes_at(tick).collect();
        let restarts: Vec<AgentId> = schedule.restarts_at(tick).collect();
        for id in crashes {
            if self.world.mark_dead(id) {
                tracing::info!(sensor = %id, "sensor crashed (fault schedule)");
                self.fault_counts.crashes += 1;
                self.traffic[id.index()] = TrafficTally::default();
                self.observations[id.index()] = None;
                self.events.push(RuntimeEvent::Died(Death { sensor: id, reason: flock_sim::CRASHED.to_string() }));
                self.crashing.push(id);
            }
        }
        for id in restarts {
            if !self.world.is_live(id) {
                self.await_greeting(id, tick)?;
                let publisher =
                    ObservationPublisher::create(&self._node, &self.names.observation(id), &self.observation_limits)
                        .map_err(round_error)?;
                self.observations[id.index()] = Some(publisher);
                self.world.revive(id);
                let i = id.index();
                (self.silent_deadlines[i], self.late_ticks[i]) = (0, 0);
                self.fault_counts.restarts += 1;
                self.events.push(RuntimeEvent::Restarted(id));
                tracing::info!(sensor = %id, "sensor restarted (fault schedule)");
            }
        }
        if let Some(schedule) = &self.schedule {
            flock_sim::partition_events(schedule, tick, &mut self.events);
        }
        Ok(())
    }

    /// Waits for the greeting of sensor `id`'s fresh process, at most [`RESTART_TIMEOUT`],
    /// from whichever port (its old process's port is gone). What the block's other sensors
    /// send meanwhile is taken as in round `tick`.
    fn await_greeting(&mut self, id: AgentId, tick: u64) -> Result<(), RoundError> {
        let until = Instant::now() + RESTART_TIMEOUT;
        let block = control_block(id);
        self.controls_in[block].forget(id);
        loop {
            while let Some((sender, sample)) = self.controls_in[block].receive().map_err(round_error)? {
                match sender {
                    ControlSender::Sensor(from) if from == id && sample.tick == HELLO_TICK => return Ok(()),
                    ControlSender::Sensor(from) if self.world.is_live(from) => self.take(from, sample, tick),
                    ControlSender::Sensor(_) | ControlSender::Unknown => {}
                }
            }
            if std::os::unix::process::parent_id() != self.parent {
                return Err(RoundError::LauncherGone);
            }
            if flock_sim::interrupt::requested().is_some() {
                return Err(RoundError::Interrupted);
            }
            if Instant::now() >= until {
                return Err(round_error(NoRestart { sensor: id, waited: RESTART_TIMEOUT }));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Waits until the processes of the sensors crashed this round are gone (they kill
    /// themselves; the world removes what they leave in shared memory), so that the launcher
    /// can start a fresh one for a restart.
    fn await_the_crashed(&mut self) -> Result<(), RoundError> {
        let until = Instant::now() + RESTART_TIMEOUT;
        while !self.crashing.is_empty() {
            reclaim_dead_nodes(&self.run).map_err(round_error)?;
            let alive = alive_node_names(&self.run).map_err(round_error)?;
            self.crashing.retain(|&id| alive.contains(&agent_node_name(id)));
            if self.crashing.is_empty() {
                break;
            }
            if Instant::now() >= until {
                tracing::warn!(sensors = ?self.crashing, "crashed sensors' processes are still there; going on");
                self.crashing.clear();
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(())
    }

    fn declare_dead(&mut self, id: AgentId, reason: String) {
        if self.world.mark_dead(id) {
            let ms = self.published.elapsed().as_secs_f64() * 1e3;
            self.detection_ms.insert(id.to_string(), ms);
            tracing::warn!(sensor = %id, reason = %reason, ms, "sensor declared dead");
            self.traffic[id.index()] = TrafficTally::default();
            self.observations[id.index()] = None;
            self.events.push(RuntimeEvent::Died(Death { sensor: id, reason }));
        }
    }
}

impl MultiProcessRuntime {
    /// Replaces the progress file after `tick`, at most every [`flock_ipc::PROGRESS_EVERY`]
    /// (and at the last tick). A failure to write it costs the launcher's bar, not the run.
    fn tell_progress(&mut self, tick: u64) {
        let Some(dir) = &self.options.progress_dir else { return };
        let last = tick + 1 == self.total_ticks;
        if !last && self.progress_told.is_some_and(|t| t.elapsed() < flock_ipc::PROGRESS_EVERY) {
            return;
        }
        self.progress_told = Some(Instant::now());
        let n = self.controls.len();
        let progress = flock_ipc::RunProgress {
            ticks: tick + 1,
            total: self.total_ticks,
            deaths: (0..n).filter(|&i| !self.world.is_live(AgentId::of_index(i))).count() as u64,
            late_controls: self.deadline_misses.iter().sum(),
            behind_us: self.behind.as_micros() as u64,
        };
        if let Err(e) = progress.write(dir) {
            tracing::debug!("telling the progress: {e}");
        }
    }
}

impl Rounds for MultiProcessRuntime {
    fn sense_and_decide(&mut self) -> Result<(), RoundError> {
        let tick = self.world.tick();
        if std::os::unix::process::parent_id() != self.parent {
            return Err(RoundError::LauncherGone);
        }
        self.apply_schedule(tick)?;
        self.hangs.apply(&self.run, tick, self.parent).map_err(round_error)?;
        self.publish_observations()?;
        match self.options.pace {
            Pace::Lockstep => self.wait_lockstep(tick)?,
            Pace::Realtime => self.wait_realtime(tick)?,
        }
        self.await_the_crashed()?;
        self.tell_progress(tick);
        self.applied.clear();
        for obs in self.world.observations() {
            self.applied.push((obs.id, self.controls[obs.id.index()]));
        }
        Ok(())
    }

    fn integrate(&mut self) -> Result<(), RoundError> {
        self.world.step(&self.applied);
        Ok(())
    }

    fn world(&self) -> &World {
        &self.world
    }

    fn controls(&self) -> &[Control] {
        &self.controls
    }

    fn round_traffic(&self) -> &[TrafficTally] {
        &self.traffic
    }

    fn take_events(&mut self, out: &mut Vec<RuntimeEvent>) {
        out.append(&mut self.events);
    }

    fn protocol_settled(&self) -> bool {
        let tick = self.world.tick();
        let idle = (0..self.settled.len()).all(|i| self.settled[i] || !self.world.is_live(AgentId::of_index(i)));
        idle && self.schedule.as_ref().is_none_or(|s| s.nothing_scheduled_from(tick))
    }

    fn fault_counts(&self) -> Option<FaultCounts> {
        self.schedule.as_ref().map(|_| self.fault_counts)
    }
}
