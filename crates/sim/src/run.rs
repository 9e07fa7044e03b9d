//! Running a whole scenario: rounds 0..=steps of any [`Rounds`] runtime, metrics every tick,
//! events, and the summary. Output files are the observer's business (crate `flock-report`).

use crate::events::{Event, EventDetector, EventKind};
use crate::invariants::{InvariantChecker, RoundFacts};
use crate::rounds::{RoundError, Rounds, RuntimeEvent};
use crate::sessions::SessionTracker;
use crate::snapshot::Snapshot;
use crate::summary::{DeathRecord, RunIdentity, RunSummary, SummaryBuilder, Timing};
use flock_core::metrics::{MetricsEngine, MetricsInput, NetworkMetrics};
use flock_core::Vec2;
use flock_model::scenario::{Scenario, ScenarioError};
use flock_model::World;
use flock_proto::sggp::change::{changes, TargetSet};
use flock_proto::sggp::plan::{start, Start};
use flock_proto::sggp::SessionId;
use flock_proto::{AgentId, Control, TargetId, TrafficTally};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// Why a run stopped before its end.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The initial states could not be made.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The observer failed (e.g. a file could not be written); the I/O error is the source.
    #[error("recording the run failed")]
    Observer(#[from] std::io::Error),
    /// The runtime failed.
    #[error("runtime failed at tick {tick}")]
    Runtime {
        /// The tick.
        tick: u64,
        /// What failed.
        #[source]
        error: RoundError,
    },
}

/// Everything known after round `tick`: the state at that tick, the sensors after their step
/// of that round, and the tick's metrics and events.
#[derive(Debug)]
pub struct TickView<'a> {
    /// Tick.
    pub tick: u64,
    /// Time (s).
    pub t: f64,
    /// The world at this tick.
    pub world: &'a World,
    /// Every sensor's control of this round, by id (with what the world records of it).
    pub controls: &'a [Control],
    /// What each sensor's round carried, by id.
    pub traffic: &'a [TrafficTally],
    /// Metrics of this tick.
    pub metrics: &'a NetworkMetrics,
    /// Events of this tick.
    pub events: &'a [Event],
}

/// Receives every tick of a run.
pub trait RunObserver {
    /// Called once per tick, in order.
    fn on_tick(&mut self, view: &TickView<'_>) -> std::io::Result<()>;
}

/// Runs `scenario` to its end in process. `progress(tick)` is called after every tick.
pub fn run(
    scenario: &Scenario,
    observer: &mut dyn RunObserver,
    progress: &mut dyn FnMut(u64),
) -> Result<RunSummary, RunError> {
    let mut snapshot = Snapshot::start(scenario)?;
    snapshot.run_until(scenario.steps() + 1, observer, progress)?;
    Ok(snapshot.finish(scenario))
}

/// An observer that keeps nothing (studies that need only the summary).
#[derive(Debug, Default)]
pub struct Discard;

impl RunObserver for Discard {
    fn on_tick(&mut self, _: &TickView<'_>) -> std::io::Result<()> {
        Ok(())
    }
}

/// Runs `scenario` to its end on `runtime` (already holding the scenario's initial states),
/// named `runtime_name` in the summary. `progress(tick)` is called after every tick.
pub fn run_rounds(
    scenario: &Scenario,
    runtime: &mut dyn Rounds,
    runtime_name: &str,
    observer: &mut dyn RunObserver,
    progress: &mut dyn FnMut(u64),
) -> Result<RunSummary, RunError> {
    let mut state = RunState::new(scenario, runtime.controls().len());
    state.run_until(runtime, scenario.steps() + 1, observer, progress)?;
    Ok(state.finish(scenario, runtime, runtime_name))
}

/// [`run_rounds`], but ending the run once its protocol has settled after the scenario's last
/// target event ([`RunState::skip_settled`]), as the fault study's in-process forks do
/// ([`crate::Snapshot::finish_when_settled`]): `flock run --stop-when-settled`.
pub fn run_rounds_until_settled(
    scenario: &Scenario,
    runtime: &mut dyn Rounds,
    runtime_name: &str,
    observer: &mut dyn RunObserver,
) -> Result<RunSummary, RunError> {
    let last_event = scenario.target_events().last().map_or(0, |&(tick, _)| tick);
    let mut state = RunState::new(scenario, runtime.controls().len());
    state.run_until_settled(runtime, last_event, Some(observer))?;
    Ok(state.finish(scenario, runtime, runtime_name))
}

/// A run between two ticks: everything the run loop keeps besides the runtime and the
/// observer (metrics, events, sessions, the checker, the summary so far). With a copy of the
/// runtime it forks the run: the fault study runs the fault-free ticks before the event once
/// and every schedule on from there.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunState {
    next: u64,
    steps: u64,
    sensors: usize,
    sggp: bool,
    engine: MetricsEngine,
    detector: EventDetector,
    builder: SummaryBuilder,
    ranges: Vec<f64>,
    groups: Vec<TargetId>,
    died: Vec<DeathRecord>,
    traffic: TrafficTally,
    sessions: SessionTracker,
    checker: InvariantChecker,
    previous_targets: Vec<TargetId>,
    stepping: Duration,
    wall: Duration,
    settled_at: Option<u64>,
    /// The last tick run without measuring it, if it was ([`RunState::run_protocol_until`]).
    #[serde(skip)]
    unmeasured: Option<Unmeasured>,
    /// The signal that stopped the run early ([`crate::interrupt`]), if one did.
    #[serde(skip)]
    interrupted: Option<i32>,
}

impl RunState {
    /// Whether a stop was requested ([`crate::interrupt`]) and the run ended early.
    pub fn interrupted(&self) -> bool {
        self.interrupted.is_some()
    }

    /// The state before tick 0 of `scenario` with `sensors` sensors.
    pub fn new(scenario: &Scenario, sensors: usize) -> Self {
        Self {
            next: 0,
            steps: scenario.steps(),
            sensors,
            sggp: scenario.partition == flock_proto::PartitionMethod::Sggp,
            engine: MetricsEngine::new(),
            detector: EventDetector::default(),
            builder: SummaryBuilder::default(),
            ranges: Vec::new(),
            groups: Vec::new(),
            died: Vec::new(),
            traffic: TrafficTally::default(),
            sessions: SessionTracker::default(),
            checker: InvariantChecker::new(scenario.sensor_config().sggp),
            previous_targets: Vec::new(),
            stepping: Duration::ZERO,
            wall: Duration::ZERO,
            settled_at: None,
            unmeasured: None,
            interrupted: None,
        }
    }

    /// The next tick to run (past the last: the run is over).
    pub fn next_tick(&self) -> u64 {
        self.next
    }

    /// Runs tick by tick to the end, or until the protocol has settled after the last target
    /// event `last_event` ([`RunState::skip_settled`]), measured and shown to `observer` if
    /// there is one (without: motion is measured only at the last tick, as
    /// [`RunState::run_protocol_until`]).
    pub fn run_until_settled(
        &mut self,
        runtime: &mut dyn Rounds,
        last_event: u64,
        mut observer: Option<&mut dyn RunObserver>,
    ) -> Result<(), RunError> {
        while self.next <= self.steps && self.interrupted.is_none() {
            let next = self.next;
            let shown: Option<&mut dyn RunObserver> = match &mut observer {
                Some(o) => Some(&mut **o),
                None => None,
            };
            self.run_ticks(runtime, next + 1, shown, &mut |_| {})?;
            if next >= last_event && runtime.protocol_settled() {
                self.skip_settled(runtime);
            }
        }
        Ok(())
    }

    /// Runs the ticks from the next one up to `until` (exclusive; at most to the last tick)
    /// on `runtime`, which must be where this state left it.
    pub fn run_until(
        &mut self,
        runtime: &mut dyn Rounds,
        until: u64,
        observer: &mut dyn RunObserver,
        progress: &mut dyn FnMut(u64),
    ) -> Result<(), RunError> {
        self.run_ticks(runtime, until, Some(observer), progress)
    }

    /// [`RunState::run_until`] for the protocol alone, with no observer: the sessions, the
    /// checker, the traffic and the deaths as there, but no metrics or events of motion. Only
    /// the last tick run is measured, once the run stops ([`RunState::finish`]): the summary's
    /// final figures (groups, connectivity, tracking) are then those of the measured run, but
    /// its figures over time (formation, smallest distances, largest tracking error) leave
    /// out the ticks run so. The fault study forks its schedules this way.
    pub fn run_protocol_until(&mut self, runtime: &mut dyn Rounds, until: u64) -> Result<(), RunError> {
        self.run_ticks(runtime, until, None, &mut |_| {})
    }

    /// The ticks up to `until`, measured and shown to `observer` if there is one.
    fn run_ticks(
        &mut self,
        runtime: &mut dyn Rounds,
        until: u64,
        mut observer: Option<&mut dyn RunObserver>,
        progress: &mut dyn FnMut(u64),
    ) -> Result<(), RunError> {
        let started = Instant::now();
        let mut events = Vec::new();
        let mut happened: Vec<RuntimeEvent> = Vec::new();
        let mut session_events = Vec::new();
        let failed = |tick| move |error| RunError::Runtime { tick, error };
        while self.next < until.min(self.steps + 1) {
            let tick = self.next;
            if let Some(signal) = crate::interrupt::requested() {
                self.interrupted = Some(signal);
                break;
            }
            let round = Instant::now();
            match runtime.sense_and_decide() {
                Ok(()) => {}
                Err(RoundError::Interrupted) => {
                    self.interrupted = Some(crate::interrupt::requested().unwrap_or(0));
                    break;
                }
                Err(error) => return Err(failed(tick)(error)),
            }
            self.stepping += round.elapsed();
            let (world, controls) = (runtime.world(), runtime.controls());
            let metrics = match observer {
                Some(_) => {
                    self.unmeasured = None;
                    tick_metrics(world, controls, &mut self.engine, &mut self.ranges, &mut self.groups)
                }
                None => {
                    self.unmeasured.get_or_insert_with(Unmeasured::default).keep(world);
                    NetworkMetrics::default()
                }
            };
            let t = world.time();
            let targets = target_ids(world);
            events.clear();
            runtime.take_events(&mut happened);
            for h in happened.drain(..) {
                let kind = match h {
                    RuntimeEvent::Died(death) => {
                        self.died.push(DeathRecord { sensor: death.sensor, tick, reason: death.reason.clone() });
                        EventKind::SensorDied { sensor: death.sensor, reason: death.reason }
                    }
                    RuntimeEvent::Restarted(sensor) => EventKind::SensorRestarted { sensor },
                    RuntimeEvent::PartitionStarted { index, side } => {
                        EventKind::PartitionStarted { partition: index, side }
                    }
                    RuntimeEvent::PartitionEnded { index } => EventKind::PartitionEnded { partition: index },
                };
                events.push(Event { tick, t, kind });
            }
            let (world, controls) = (runtime.world(), runtime.controls());
            if observer.is_some() {
                self.detector.observe(tick, t, &targets, &metrics, &mut events);
            }
            let live = live_of(world, controls.len());
            if tick > 0 {
                let (before, after) =
                    (TargetSet::of(self.previous_targets.iter().copied()), TargetSet::of(targets.iter().copied()));
                // A group that a change dissolves into one other joins it at once, with no
                // session: the protocol's own rule says when.
                for change in changes(tick, before, after).iter().filter(|c| !c.appears()) {
                    if let Start::Join(into) = start(change, self.sensors, change.target) {
                        self.sessions.direct_merge(change, into);
                    }
                }
            }
            self.previous_targets.clone_from(&targets);
            session_events.clear();
            let ended = self.sessions.observe(
                tick,
                world.positions(),
                controls,
                runtime.round_traffic(),
                &live,
                &mut session_events,
            );
            let open: Vec<_> = self.sessions.open().copied().collect();
            let facts = self.facts(world, controls, &targets, &live, &open, &ended);
            let mut violations = self.checker.check(tick, &facts);
            if tick == self.steps {
                violations.extend(self.checker.check_end(tick, &targets, controls, &live));
            }
            events.extend(session_events.drain(..).map(|kind| Event { tick, t, kind }));
            events.extend(violations.into_iter().map(|v| Event {
                tick,
                t,
                kind: EventKind::InvariantViolated { rule: v.rule.name().to_string(), detail: v.detail },
            }));
            for tally in runtime.round_traffic() {
                self.traffic.add(tally);
            }
            if let Some(observer) = observer.as_deref_mut() {
                self.builder.observe(t, &metrics);
                let traffic = runtime.round_traffic();
                let view = TickView { tick, t, world, controls, traffic, metrics: &metrics, events: &events };
                observer.on_tick(&view)?;
            }
            if tick < self.steps {
                let round = Instant::now();
                runtime.integrate().map_err(failed(tick))?;
                self.stepping += round.elapsed();
            }
            self.next += 1;
            progress(tick);
        }
        self.wall += started.elapsed();
        Ok(())
    }

    /// What the checker judges of a round.
    fn facts<'a>(
        &self,
        world: &'a World,
        controls: &'a [Control],
        targets: &'a [TargetId],
        live: &'a [bool],
        open: &'a [SessionId],
        ended: &'a [SessionId],
    ) -> RoundFacts<'a> {
        RoundFacts {
            sggp: self.sggp,
            n: self.sensors,
            targets,
            controls,
            live,
            positions: world.positions(),
            open,
            ended,
        }
    }

    /// Ends a run whose protocol settled ([`crate::InProcessRuntime::protocol_settled`]) with no
    /// target event left: from here on no sensor changes group, so the checker judges the
    /// remaining ticks as they would be without running them. The summary's figures of motion
    /// then stop at this tick; its sessions, groups and violations are those of the whole run.
    pub fn skip_settled(&mut self, runtime: &dyn Rounds) {
        if self.next > self.steps {
            return;
        }
        let (world, controls) = (runtime.world(), runtime.controls());
        let targets = target_ids(world);
        let live = live_of(world, controls.len());
        let open: Vec<_> = self.sessions.open().copied().collect();
        let facts = self.facts(world, controls, &targets, &live, &open, &[]);
        self.checker.check_settled(self.next, self.steps, &facts);
        self.checker.check_end(self.steps, &targets, controls, &live);
        self.settled_at = Some(self.next - 1);
        self.next = self.steps + 1;
    }

    /// The summary of the run on `runtime`, named `runtime_name`.
    pub fn finish(mut self, scenario: &Scenario, runtime: &dyn Rounds, runtime_name: &str) -> RunSummary {
        if let Some(last) = self.unmeasured.take() {
            let motion = Motion { q: &last.q, p: &last.p, live: &last.live, targets: &last.targets };
            let obstacles = &runtime.world().config().obstacles;
            let (engine, ranges, groups) = (&mut self.engine, &mut self.ranges, &mut self.groups);
            let metrics = metrics_of(motion, obstacles, runtime.controls(), engine, ranges, groups);
            self.builder.observe(last.t, &metrics);
        }
        let identity = RunIdentity {
            scenario: scenario.name.clone(),
            sensors: self.sensors,
            steps: self.steps,
            dt: scenario.dt,
            seed: scenario.seed,
            controller: controller_name(scenario),
            runtime: runtime_name.to_string(),
        };
        let timing = Timing { wall_seconds: self.wall.as_secs_f64(), stepping_seconds: self.stepping.as_secs_f64() };
        let mut summary = self.builder.finish(identity, &self.traffic, timing);
        summary.sensors_past_obstacles = sensors_past_obstacles(runtime.world());
        summary.deaths = self.died;
        let (splits, merges) = self.sessions.finish();
        summary.splits = splits;
        summary.merges = merges;
        summary.invariant_violations = self.checker.into_violations();
        summary.faults = runtime.fault_counts();
        summary.settled_at = self.settled_at;
        if let Some(signal) = self.interrupted {
            summary.completed = false;
            let name = crate::interrupt::signal_name(signal);
            summary.incomplete = Some(match self.next.checked_sub(1) {
                Some(last) => {
                    format!("stopped by {name} after tick {last} of {}; every file ends at that tick", self.steps)
                }
                None => format!("stopped by {name} before tick 0"),
            });
        }
        summary
    }
}

/// The ids of the targets present in `world`.
fn target_ids(world: &World) -> Vec<TargetId> {
    world.active_targets().iter().map(|x| x.id).collect()
}

/// Whether each of the `n` sensors lives, by id.
fn live_of(world: &World, n: usize) -> Vec<bool> {
    (0..n).map(|i| world.is_live(AgentId::of_index(i))).collect()
}

/// How many sensors have passed the circular obstacles at the end ([`RunSummary::sensors_past_obstacles`]).
fn sensors_past_obstacles(world: &flock_model::World) -> Option<usize> {
    let obstacles = &world.config().obstacles;
    if !obstacles.iter().any(|o| matches!(o, flock_core::obstacle::Obstacle::Circle(_))) {
        return None;
    }
    let direction = world.active_targets().first().map_or(flock_core::Vec2::new(1.0, 0.0), |x| x.p);
    Some(flock_core::obstacles_passed::sensors_past(world.positions(), obstacles, direction))
}

fn controller_name(scenario: &Scenario) -> String {
    flock_model::scenario::spelled(&scenario.controller)
}

/// The metrics of the current tick from ground truth and the active range and group each
/// sensor reported in its control (by id).
pub fn tick_metrics(
    world: &World,
    controls: &[Control],
    engine: &mut MetricsEngine,
    ranges: &mut Vec<f64>,
    groups: &mut Vec<TargetId>,
) -> NetworkMetrics {
    let targets: Vec<(TargetId, Vec2)> = world.active_targets().iter().map(|x| (x.id, x.q)).collect();
    let motion = Motion { q: world.positions(), p: world.velocities(), live: world.live(), targets: &targets };
    metrics_of(motion, &world.config().obstacles, controls, engine, ranges, groups)
}

/// Where the sensors and targets are at a tick, and how the sensors move.
#[derive(Debug, Clone, Copy)]
struct Motion<'a> {
    q: &'a [Vec2],
    p: &'a [Vec2],
    live: &'a [bool],
    targets: &'a [(TargetId, Vec2)],
}

/// The metrics of a tick's `motion` among `obstacles`, with the active range and group each
/// sensor reported in its control (by id).
fn metrics_of(
    motion: Motion<'_>,
    obstacles: &[flock_core::obstacle::Obstacle<2>],
    controls: &[Control],
    engine: &mut MetricsEngine,
    ranges: &mut Vec<f64>,
    groups: &mut Vec<TargetId>,
) -> NetworkMetrics {
    ranges.clear();
    ranges.extend(controls.iter().map(|c| c.active_range));
    groups.clear();
    groups.extend(controls.iter().map(|c| c.group));
    engine.compute(&MetricsInput {
        q: motion.q,
        p: motion.p,
        range: ranges,
        group: groups,
        live: motion.live,
        obstacles,
        targets: motion.targets,
    })
}

/// The motion of the last tick a run ran without measuring it ([`RunState::run_protocol_until`]),
/// kept to measure once the run stops.
#[derive(Debug, Clone, Default)]
struct Unmeasured {
    t: f64,
    q: Vec<Vec2>,
    p: Vec<Vec2>,
    live: Vec<bool>,
    targets: Vec<(TargetId, Vec2)>,
}

impl Unmeasured {
    /// Keeps the motion of `world` at time `t`, reusing the buffers.
    fn keep(&mut self, world: &World) {
        self.t = world.time();
        self.q.clear();
        self.q.extend_from_slice(world.positions());
        self.p.clear();
        self.p.extend_from_slice(world.velocities());
        self.live.clear();
        self.live.extend_from_slice(world.live());
        self.targets.clear();
        self.targets.extend(world.active_targets().iter().map(|x| (x.id, x.q)));
    }
}
