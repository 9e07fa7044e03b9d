//! Running a whole scenario: rounds 0..=steps of any [`Rounds`] runtime, metrics every tick,
//! events, and the summary. Output files are the observer's business (crate `flock-report`).

use crate::events::{Event, EventDetector, EventKind};
use crate::invariants::{InvariantChecker, RoundFacts};
use crate::rounds::{RoundError, Rounds, RuntimeEvent};
use crate::runtime::InProcessRuntime;
use crate::sessions::SessionTracker;
use crate::summary::{DeathRecord, RunIdentity, RunSummary, SummaryBuilder, Timing};
use flock_core::metrics::{MetricsEngine, MetricsInput, NetworkMetrics};
use flock_core::Vec2;
use flock_model::initial::initial_states;
use flock_model::scenario::{Scenario, ScenarioError};
use flock_model::World;
use flock_proto::sggp::change::{changes, TargetSet};
use flock_proto::sggp::plan::{start, Start};
use flock_proto::{AgentId, Control, TargetId, TrafficTally};
use std::time::Instant;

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
    let initial = initial_states(scenario)?;
    let mut runtime = InProcessRuntime::new(scenario.world_config(), scenario.sensor_config(), &initial)
        .with_faults(crate::faults::FaultLayer::new(&scenario.faults, scenario.seed));
    run_rounds(scenario, &mut runtime, "in-process", observer, progress)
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
    let steps = scenario.steps();
    let sensors = runtime.controls().len();
    let mut engine = MetricsEngine::new();
    let mut detector = EventDetector::default();
    let mut builder = SummaryBuilder::default();
    let mut events = Vec::new();
    let mut ranges = Vec::new();
    let mut groups = Vec::new();
    let mut happened: Vec<RuntimeEvent> = Vec::new();
    let mut died = Vec::new();
    let mut traffic = TrafficTally::default();
    let mut sessions = SessionTracker::default();
    let mut checker = InvariantChecker::new(scenario.sensor_config().sggp);
    let mut session_events = Vec::new();
    let mut previous_targets: Vec<TargetId> = Vec::new();
    let sggp = scenario.partition == flock_proto::PartitionMethod::Sggp;
    let started = Instant::now();
    let mut stepping = std::time::Duration::ZERO;
    let failed = |tick| move |error| RunError::Runtime { tick, error };
    for tick in 0..=steps {
        let round = Instant::now();
        runtime.sense_and_decide().map_err(failed(tick))?;
        stepping += round.elapsed();
        let world = runtime.world();
        let controls = runtime.controls();
        let metrics = tick_metrics(world, controls, &mut engine, &mut ranges, &mut groups);
        let t = world.time();
        let targets: Vec<TargetId> = world.active_targets().iter().map(|x| x.id).collect();
        events.clear();
        happened.clear();
        runtime.take_events(&mut happened);
        for h in happened.drain(..) {
            let kind = match h {
                RuntimeEvent::Died(death) => {
                    died.push(DeathRecord { sensor: death.sensor, tick, reason: death.reason.clone() });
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
        detector.observe(tick, t, &targets, &metrics, &mut events);
        let live: Vec<bool> = (0..controls.len()).map(|i| world.is_live(AgentId::of_index(i))).collect();
        if tick > 0 {
            let (before, after) =
                (TargetSet::of(previous_targets.iter().copied()), TargetSet::of(targets.iter().copied()));
            // A group that a change dissolves into one other joins it at once, with no session:
            // the protocol's own rule says when.
            for change in changes(tick, before, after).iter().filter(|c| !c.appears()) {
                if let Start::Join(into) = start(change, sensors, change.target) {
                    sessions.direct_merge(change, into);
                }
            }
        }
        previous_targets.clone_from(&targets);
        session_events.clear();
        let ended =
            sessions.observe(tick, world.positions(), controls, runtime.round_traffic(), &live, &mut session_events);
        let open: Vec<_> = sessions.open().copied().collect();
        let facts = RoundFacts {
            sggp,
            n: sensors,
            targets: &targets,
            controls,
            live: &live,
            positions: world.positions(),
            open: &open,
            ended: &ended,
        };
        let mut violations = checker.check(tick, &facts);
        if tick == steps {
            violations.extend(checker.check_end(tick, &targets, controls, &live));
        }
        events.extend(session_events.drain(..).map(|kind| Event { tick, t, kind }));
        events.extend(violations.into_iter().map(|v| Event {
            tick,
            t,
            kind: EventKind::InvariantViolated { rule: v.rule.name().to_string(), detail: v.detail },
        }));
        builder.observe(t, &metrics);
        for tally in runtime.round_traffic() {
            traffic.add(tally);
        }
        let view =
            TickView { tick, t, world, controls, traffic: runtime.round_traffic(), metrics: &metrics, events: &events };
        observer.on_tick(&view)?;
        if tick < steps {
            let round = Instant::now();
            runtime.integrate().map_err(failed(tick))?;
            stepping += round.elapsed();
        }
        progress(tick);
    }
    let wall = started.elapsed().as_secs_f64();
    let identity = RunIdentity {
        scenario: scenario.name.clone(),
        sensors,
        steps,
        dt: scenario.dt,
        seed: scenario.seed,
        controller: controller_name(scenario),
        runtime: runtime_name.to_string(),
    };
    let mut summary =
        builder.finish(identity, &traffic, Timing { wall_seconds: wall, stepping_seconds: stepping.as_secs_f64() });
    summary.deaths = died;
    let (splits, merges) = sessions.finish();
    summary.splits = splits;
    summary.merges = merges;
    summary.invariant_violations = checker.into_violations();
    summary.faults = runtime.fault_counts();
    Ok(summary)
}

fn controller_name(scenario: &Scenario) -> String {
    match scenario.controller {
        flock_proto::ControllerKind::Regular => "regular".into(),
        flock_proto::ControllerKind::Adaptive => "adaptive".into(),
    }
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
    ranges.clear();
    ranges.extend(controls.iter().map(|c| c.active_range));
    groups.clear();
    groups.extend(controls.iter().map(|c| c.group));
    let targets: Vec<(TargetId, Vec2)> = world.active_targets().iter().map(|x| (x.id, x.q)).collect();
    engine.compute(&MetricsInput {
        q: world.positions(),
        p: world.velocities(),
        range: ranges,
        group: groups,
        obstacles: &world.config().obstacles,
        targets: &targets,
    })
}
