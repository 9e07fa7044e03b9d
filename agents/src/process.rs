//! One sensor process from greeting to the last tick.

use crate::misbehaviour::Misbehaviour;
use crate::neighbour_ports::NeighbourPorts;
use crate::{AgentArgs, AgentError};
use flock_ipc::InboxFaultSample;
use flock_ipc::{
    agent_node_name, observation_limits, process_alive, run_node, ControlPublisher, ControlSample, EnvelopePublisher,
    EventLimits, ObservationSubscriber, Pace, ServiceNames, Step, WaitStrategy, WakeListener, WakeNotifier,
};
use flock_model::faults::{FaultCounts, InboxFaults, Schedule};
use flock_proto::{AgentId, Envelope, MessageKind, Observation, SensorAgent, TrafficTally};
use iceoryx2::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The signal (SIGINT, SIGTERM) that asked the process to end, 0 while none did.
static SIGNALLED: AtomicUsize = AtomicUsize::new(0);

/// A SIGTERM a process that ignores it receives: noted, and never read.
static IGNORED: AtomicUsize = AtomicUsize::new(0);

/// How often a waiting sensor of a run of `n` sensors checks that the world and the launcher
/// are still there (reading `/proc`), and repeats its greeting before the first observation:
/// every 0.4 ms × n, at least every 50 ms and at most every second, so that all the sensors
/// of a run together look about 2 500 times a second at any n (at 2 000 sensors every 50 ms
/// they took more of the machine than the run itself while it started and ended).
fn check_every(n: usize) -> Duration {
    Duration::from_micros(400 * n as u64).clamp(Duration::from_millis(50), Duration::from_secs(1))
}

/// How the process ended without error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// The scenario's last tick was answered.
    Finished,
    /// The world or the launcher disappeared.
    WorldGone,
    /// The world stopped observing this sensor: it declared it dead (it was silent for too
    /// long: stopped or hung), or it ended the run early (its protocol settled, or a signal).
    Unobserved,
    /// SIGINT or SIGTERM (the launcher stopping the run) asked it to end.
    Signalled(i32),
    /// The fault schedule crashes it (it raises SIGKILL after writing its figures).
    Crashing,
}

impl Ending {
    /// How the process ended, in its figures.
    pub fn name(self) -> &'static str {
        match self {
            Ending::Finished => "finished",
            Ending::WorldGone => "world-gone",
            Ending::Unobserved => "unobserved",
            Ending::Signalled(_) => "signalled",
            Ending::Crashing => "crashing",
        }
    }
}

/// Makes SIGINT and SIGTERM ask the process to end (it writes its figures first), or, for a
/// process that is to ignore SIGTERM, makes SIGTERM do nothing.
fn install_signals(ignore_sigterm: bool) -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    signal_hook::flag::register_usize(SIGINT, &SIGNALLED, SIGINT as usize)?;
    let flag = if ignore_sigterm { &IGNORED } else { &SIGNALLED };
    signal_hook::flag::register_usize(SIGTERM, flag, SIGTERM as usize)?;
    Ok(())
}

/// The signal that asked the process to end, if one did.
fn signalled() -> Option<i32> {
    match SIGNALLED.load(Ordering::SeqCst) {
        0 => None,
        signal => Some(signal as i32),
    }
}

/// The ports of the process.
struct Ports {
    node: Node<ipc::Service>,
    observation: ObservationSubscriber,
    control: ControlPublisher,
    beacon: EnvelopePublisher,
    tick: Option<WakeListener>,
    done: Option<WakeNotifier>,
}

/// Runs the sensor until the end of the scenario.
pub fn run(args: &AgentArgs) -> Result<Ending, AgentError> {
    let scenario = flock_model::scenario::load(&args.run.scenario, &args.run.overrides)?;
    let n = scenario.sensors.count;
    if args.id.index() >= n {
        return Err(AgentError::NoSuchSensor { id: args.id, sensors: n });
    }
    let run = args.run.run_id()?;
    let names = ServiceNames::new(run.clone());
    let wait = args.run.wait;
    let node = run_node(&agent_node_name(args.id), &run)?;
    let beacon_limits = flock_ipc::beacon_limits(args.run.max_listeners, n);
    let mut ports = Ports {
        observation: ObservationSubscriber::create(
            &node,
            &names.observation(args.id),
            &observation_limits(n, scenario.targets.len(), scenario.obstacles.len(), scenario.sensing),
        )?,
        control: ControlPublisher::create(&node, &names.control(args.id))?,
        beacon: EnvelopePublisher::create(&node, &names.beacon(args.id), &beacon_limits)?,
        tick: if wait.notifies() {
            Some(WakeListener::create(&node, &names.tick_event(), &EventLimits::tick(n))?)
        } else {
            None
        },
        done: if wait.notifies() {
            Some(WakeNotifier::create(&node, &names.done_event(), &EventLimits::done(n))?)
        } else {
            None
        },
        node,
    };
    let record = match &args.ports_record {
        Some(path) => Some(std::fs::File::create(path).map_err(|source| write_error(path, source))?),
        None => None,
    };
    let ports_record = args.ports_record.clone().unwrap_or_default();
    let lead = match args.run.pace {
        Pace::Lockstep => flock_proto::admission::LOCKSTEP_LEAD,
        Pace::Realtime => flock_proto::admission::REALTIME_LEAD,
    };
    let mut neighbours = NeighbourPorts::new(names, beacon_limits, lead, record);
    let mut agent = SensorAgent::new(args.id, Arc::new(scenario.sensor_config()));
    let mut faults = Schedule::new(&scenario.faults, scenario.seed).map(|s| InboxFaults::new(s, args.id));
    let mut misbehaviour = Misbehaviour::new(&scenario, args.id, beacon_limits);
    let ignore_sigterm = misbehaviour.as_ref().is_some_and(Misbehaviour::ignores_sigterm);
    install_signals(ignore_sigterm).map_err(|source| AgentError::Signals { source })?;
    if ignore_sigterm {
        tracing::info!(id = %args.id, "ignoring SIGTERM (process fault)");
    }
    let last_tick = scenario.steps();
    let parent = std::os::unix::process::parent_id();
    let gone = || std::os::unix::process::parent_id() != parent || args.world_pid.is_some_and(|p| !process_alive(p));
    // Every ending writes the process's figures and its port record.
    let end =
        |ending: Ending, agent: &SensorAgent, neighbours: &mut NeighbourPorts, misbehaviour: &Option<Misbehaviour>| {
            neighbours.flush().map_err(|source| write_error(&ports_record, source))?;
            if let Some(path) = &args.stats {
                write_stats(path, ending, agent, neighbours, misbehaviour.as_ref())?;
            }
            Ok::<Ending, AgentError>(ending)
        };
    let (mut inbox, mut outbox) = (Vec::new(), Vec::new());
    let mut greeting = true;
    // Greet (and look around) at once.
    let every = check_every(n);
    let mut checked = Instant::now() - every;
    tracing::info!(id = %args.id, sensors = n, wait = wait.name(), "sensor ready");
    loop {
        let obs = match next_observation(&mut ports, wait, args.id, &mut greeting, (&mut checked, every), &gone)? {
            Ok(obs) => obs,
            Err(ending) => return end(ending, &agent, &mut neighbours, &misbehaviour),
        };
        inbox.clear();
        // Lock-step: exactly the previous round, as the in-process bus delivers. Real time:
        // anything older than this round (the sensor keeps the newest per neighbour).
        let oldest = match args.run.pace {
            Pace::Lockstep => obs.tick.saturating_sub(1),
            Pace::Realtime => 0,
        };
        neighbours.collect(obs.tick, oldest, &obs.radio, &mut inbox)?;
        in_bus_order(&mut inbox, args.id, &obs.radio);
        let mut faulted = InboxFaultSample::default();
        if let Some(faults) = &mut faults {
            // Faults act on what the sensor will hear: a port opened last round may or may not
            // have caught what its sender sent in that round (the in-process runtime does the same).
            let listening = agent.listening();
            inbox.retain(|e| listening.will_hear(&obs.radio, e.from, e.sent_round()));
            let before = faults.counts();
            faults.pass(obs.tick, &mut inbox);
            faulted = fault_sample(&before, &faults.counts());
        }
        outbox.clear();
        let control = agent.step(&obs, &inbox, &mut outbox);
        neighbours.apply(&ports.node, obs.tick, agent.listening())?;
        let mut sent = TrafficTally::default();
        for envelope in &outbox {
            let bytes = ports.beacon.send(envelope)?;
            sent.record(envelope.kind(), bytes);
        }
        if let Some(m) = &mut misbehaviour {
            m.after_messages(obs.tick, &outbox, &mut ports.beacon, &ports.node, neighbours.names())?;
            m.before_control(obs.tick, &ports.control)?;
        }
        let settled = agent.sggp().settled() && !faults.as_ref().is_some_and(InboxFaults::holds_protocol);
        let sample = ControlSample::new(obs.tick, args.id, &control, &sent, faulted, settled);
        ports.control.send(sample)?;
        if let Some(m) = &mut misbehaviour {
            m.after_control(obs.tick, sample, &ports.control)?;
        }
        if let Some(done) = &ports.done {
            done.notify(args.id.index())?;
        }
        if faults.as_ref().is_some_and(|f| f.schedule().crashes_at(obs.tick + 1).any(|s| s == args.id)) {
            // The fault schedule crashes this sensor in the next round: it dies now, by
            // SIGKILL, having answered this one (the world marks it dead at the start of the
            // next round and waits for its process to end). Its figures are written first.
            end(Ending::Crashing, &agent, &mut neighbours, &misbehaviour)?;
            tracing::info!(id = %args.id, round = obs.tick + 1, "crashing (fault schedule)");
            // Raising SIGKILL cannot fail for the process itself; if it returned, exit as killed.
            let _ = nix::sys::signal::raise(nix::sys::signal::Signal::SIGKILL);
            std::process::exit(137);
        }
        if obs.tick >= last_tick {
            tracing::info!(
                id = %args.id,
                beacons = agent.traffic().sent(MessageKind::Beacon),
                open_ports = neighbours.open_count(),
                ports_opened = neighbours.opened().0,
                opening_ms = neighbours.opened().1.as_secs_f64() * 1e3,
                rejected = neighbours.admission().total().total(),
                "last tick answered"
            );
            linger(&ports, every, &gone);
            return end(Ending::Finished, &agent, &mut neighbours, &misbehaviour);
        }
    }
}

/// Keeps the process's ports after its last control until the world has ended the run (its
/// observation service lost its publisher) or is gone, or a signal asks the process to end:
/// iceoryx2 drops what a publisher sent when the publisher goes before its subscriber read it,
/// so a sensor that ended at once could take its last control with it.
/// It looks at its observation service every `every / 5` and at `/proc` every `every`.
fn linger(ports: &Ports, every: Duration, gone: &dyn Fn() -> bool) {
    let mut looked = 0u64;
    while ports.observation.has_publisher() && signalled().is_none() && !(looked.is_multiple_of(5) && gone()) {
        std::thread::sleep(every / 5);
        looked += 1;
    }
}

/// Puts what the ports gave in the order in which the in-process bus offers a receiver its
/// round: only envelopes for `me` from the senders in `radio` (sorted by id), by sender, each
/// sender's in the order it sent them (the sort is stable and a port delivers in order).
/// Message faults draw by this place, so both runtimes draw the same.
fn in_bus_order(inbox: &mut Vec<Envelope>, me: AgentId, radio: &[AgentId]) {
    inbox.retain(|e| e.is_for(me) && radio.binary_search(&e.from).is_ok());
    inbox.sort_by_key(|e| e.from);
}

/// What the message faults did between the counts `before` and `after`.
fn fault_sample(before: &FaultCounts, after: &FaultCounts) -> InboxFaultSample {
    let step = |a: u64, b: u64| (b - a) as u32;
    InboxFaultSample {
        lost: step(before.lost, after.lost),
        duplicated: step(before.duplicated, after.duplicated),
        delayed: step(before.delayed, after.delayed),
        partitioned: step(before.partitioned, after.partitioned),
    }
}

/// Writes the process's figures ([`crate::AgentStats`]).
fn write_stats(
    path: &std::path::Path,
    ending: Ending,
    agent: &SensorAgent,
    ports: &NeighbourPorts,
    misbehaviour: Option<&Misbehaviour>,
) -> Result<(), AgentError> {
    let peak_rss_kb = flock_ipc::peak_rss_kb();
    let (opened, opening) = ports.opened();
    let stats = crate::AgentStats {
        peak_rss_kb,
        ports_opened: opened,
        opening_ms: opening.as_secs_f64() * 1e3,
        beacons_sent: agent.traffic().sent(MessageKind::Beacon),
        rejected: ports.admission().rejected().clone(),
        quarantines: ports.admission().quarantines().to_vec(),
        held_most: ports.held_most(),
        misbehaved: misbehaviour.map(Misbehaviour::did),
        ending: ending.name().to_string(),
    };
    // A struct of numbers and maps keyed by numbers always serializes.
    let text = serde_json::to_string(&stats).unwrap_or_default() + "\n";
    std::fs::write(path, text).map_err(|source| write_error(path, source))
}

/// A failed write of the process's file `path`.
fn write_error(path: &std::path::Path, source: std::io::Error) -> AgentError {
    AgentError::Write { path: path.to_path_buf(), source }
}

/// Waits for the next observation (the newest, if several are waiting). Every `every` of wall
/// clock ([`check_every`]; `checked`: the last time, kept across rounds, so a busy sensor looks too) it
/// checks that the world and the launcher are still there, and before the first observation
/// it repeats its greeting, so the world learns that this sensor's ports are open whenever it
/// starts listening. After the first observation, a service without publisher means the world
/// has declared this sensor dead. `Err(ending)` when the world or the launcher is gone, the
/// sensor was declared dead, or a signal asked it to end.
fn next_observation(
    ports: &mut Ports,
    wait: WaitStrategy,
    id: AgentId,
    greeting: &mut bool,
    (checked, every): (&mut Instant, Duration),
    gone: &dyn Fn() -> bool,
) -> Result<Result<Observation, Ending>, AgentError> {
    let started = Instant::now();
    loop {
        if let Some(signal) = signalled() {
            return Ok(Err(Ending::Signalled(signal)));
        }
        if checked.elapsed() >= every {
            if gone() {
                return Ok(Err(Ending::WorldGone));
            }
            if !*greeting && !ports.observation.has_publisher() {
                return Ok(Err(Ending::Unobserved));
            }
            if *greeting {
                ports.control.send(ControlSample::hello(id))?;
            }
            *checked = Instant::now();
        }
        let mut newest = None;
        while let Some((obs, _)) = ports.observation.receive()? {
            newest = Some(obs);
        }
        if let Some(obs) = newest {
            *greeting = false;
            return Ok(Ok(obs));
        }
        match (wait.next_step(started), &ports.tick) {
            (Step::Block, Some(listener)) => {
                listener.wait(every, |_| {})?;
            }
            _ => std::thread::yield_now(),
        }
    }
}
