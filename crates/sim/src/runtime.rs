//! `InProcessRuntime`: one lock-step round at a time.

use crate::agent_store::AgentStore;
use crate::bus::MessageBus;
use crate::rounds::{Death, RoundError, Rounds, RuntimeEvent};
use flock_model::faults::{FaultCounts, FaultLayer};
use flock_model::initial::InitialState;
use flock_model::{World, WorldConfig};
use flock_proto::{
    codec, AgentId, Control, Envelope, MessageKind, Observation, SensorAgent, SensorConfig, TrafficTally,
};
use serde::{Deserialize, Serialize};

/// Every this many rounds the sensors are stored anew in the world's spatial order (the order
/// drifts slowly as sensors move; copying them costs about as much as one round).
const RELOCATE_EVERY: u64 = 64;

/// Below this many sensors per thread, sharing a round costs more than it saves on this kind of
/// machine (measured: docs/performance.md): handing out the pieces of a round, and the other
/// core's cache misses on the sensors it takes, cost about what a round of 120 sensors does.
pub const MIN_SENSORS_PER_THREAD: usize = 250;

/// A round is cut into this many pieces per thread. The threads take pieces one at a time, so
/// one that starts late (woken from sleep) or runs slower takes fewer.
const PIECES_PER_THREAD: usize = 4;

/// How long the pool's threads wait awake for the next round before they go to sleep. Waking
/// a sleeping thread costs tens of microseconds on this kind of machine (a virtual core that
/// halted), as much as a whole round of a few hundred sensors. A thread waiting awake yields
/// its core to any other thread that wants it.
const AWAKE_BETWEEN_ROUNDS: std::time::Duration = std::time::Duration::from_millis(2);

/// The threads worth sharing a round of `sensors` sensors among, with `cores` cores.
pub fn threads_worth_it(sensors: usize, cores: usize) -> usize {
    (sensors / MIN_SENSORS_PER_THREAD).clamp(1, cores.max(1))
}

/// What one sensor decided in a round.
#[derive(Debug, Clone, Copy)]
struct Stepped {
    id: AgentId,
    control: Control,
    tally: TrafficTally,
    /// The end of its envelopes in [`Decided::envelopes`] (they follow the sensor before's).
    end: usize,
}

/// What the sensors of one share of a round decided, in the order they were stepped.
#[derive(Debug, Clone, Default)]
struct Decided {
    sensors: Vec<Stepped>,
    envelopes: Vec<Envelope>,
}

/// Steps every sensor of `agents` on its observation of `observations` (the same order), its
/// inbox filled by `inbox_of`, into `out`: its control, what it sent, and the round's traffic.
fn step_share<'e>(
    observations: &'e [Observation],
    agents: &mut [&mut SensorAgent],
    mut inbox_of: impl FnMut(&'e Observation, &SensorAgent, &mut Vec<&'e Envelope>),
    out: &mut Decided,
) {
    out.sensors.clear();
    out.envelopes.clear();
    let mut inbox: Vec<&'e Envelope> = Vec::new();
    for (obs, agent) in observations.iter().zip(agents.iter_mut()) {
        inbox.clear();
        inbox_of(obs, agent, &mut inbox);
        let start = out.envelopes.len();
        let control = agent.step(obs, inbox.iter().copied(), &mut out.envelopes);
        let sent = &out.envelopes[start..];
        // What a sensor process admits from a port holds an honest sender to this budget;
        // every in-process test run in debug checks that no sensor exceeds it.
        debug_assert!(flock_proto::admission::within_budget(sent.iter()), "sensor {} exceeded its budget", agent.id());
        let mut tally = TrafficTally::default();
        tally.record(MessageKind::Observation, codec::encoded_len(obs));
        for envelope in sent {
            tally.record(envelope.kind(), codec::encoded_len(envelope));
        }
        tally.record(MessageKind::Control, codec::CONTROL_WIRE_BYTES);
        out.sensors.push(Stepped { id: agent.id(), control, tally, end: out.envelopes.len() });
    }
}

/// Gives each thread of `pool` a wait, awake, until the next round is shared (`rounds` moves
/// on) or [`AWAKE_BETWEEN_ROUNDS`] has passed, so that the next round finds them awake.
fn wait_awake(pool: &rayon::ThreadPool, rounds: &std::sync::Arc<std::sync::atomic::AtomicU64>) {
    use std::sync::atomic::Ordering;
    let round = rounds.load(Ordering::Acquire);
    for _ in 0..pool.current_num_threads() {
        let rounds = rounds.clone();
        pool.spawn(move || {
            let since = std::time::Instant::now();
            while rounds.load(Ordering::Acquire) == round && since.elapsed() < AWAKE_BETWEEN_ROUNDS {
                std::thread::yield_now();
            }
        });
    }
}

/// `f` as a filler of a sensor's inbox with envelopes as long-lived as the observations (a
/// closure's lifetimes are inferred from here).
fn inbox_filler<'e, F: FnMut(&'e Observation, &SensorAgent, &mut Vec<&'e Envelope>)>(f: F) -> F {
    f
}

/// The world, every sensor and the bus between them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InProcessRuntime {
    world: World,
    agents: AgentStore,
    rounds: u64,
    bus: MessageBus,
    controls: Vec<(AgentId, Control)>,
    by_id: Vec<Control>,
    traffic: Vec<TrafficTally>,
    /// Scratch: what each thread's share of a round decided.
    #[serde(skip)]
    decided: Vec<Decided>,
    /// The threads beside the caller's that a round is shared with, alive for the whole run
    /// (`None`: the caller's alone; [`InProcessRuntime::with_threads`]).
    #[serde(skip)]
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    /// Rounds shared with the pool so far: its threads wait awake until this moves on.
    #[serde(skip)]
    pool_rounds: std::sync::Arc<std::sync::atomic::AtomicU64>,
    config: std::sync::Arc<SensorConfig>,
    faults: Option<FaultLayer>,
    events: Vec<RuntimeEvent>,
}

impl InProcessRuntime {
    /// Sensors `0..n` in the given initial states, all with `sensor`'s configuration.
    pub fn new(world: WorldConfig, sensor: SensorConfig, initial: &[InitialState]) -> Self {
        let n = initial.len();
        let config = std::sync::Arc::new(sensor);
        Self {
            world: World::new(world, initial),
            agents: AgentStore::new((0..n).map(|i| SensorAgent::new(AgentId::of_index(i), config.clone())).collect()),
            rounds: 0,
            bus: MessageBus::new(n),
            controls: Vec::with_capacity(n),
            by_id: vec![Control::default(); n],
            traffic: vec![TrafficTally::default(); n],
            decided: Vec::new(),
            pool: None,
            pool_rounds: Default::default(),
            config,
            faults: None,
            events: Vec::new(),
        }
    }

    /// The same runtime with a fault layer between the bus and the receivers (`None`: none).
    pub fn with_faults(mut self, faults: Option<FaultLayer>) -> Self {
        self.faults = faults;
        self
    }

    /// Crashes, restarts and partitions of the fault schedule that begin in round `tick`.
    fn apply_schedule(&mut self, tick: u64) {
        let Some(faults) = &mut self.faults else { return };
        let crashes: Vec<AgentId> = faults.schedule().crashes_at(tick).collect();
        let restarts: Vec<AgentId> = faults.schedule().restarts_at(tick).collect();
        for id in crashes {
            if self.world.mark_dead(id) {
                faults.count_crash(false);
                faults.forget(id);
                self.traffic[id.index()] = TrafficTally::default();
                let reason = crate::rounds::CRASHED.to_string();
                self.events.push(RuntimeEvent::Died(Death { sensor: id, reason }));
            }
        }
        for id in restarts {
            if self.world.revive(id) {
                faults.count_crash(true);
                *self.agents.get_mut(id) = SensorAgent::new(id, self.config.clone());
                self.events.push(RuntimeEvent::Restarted(id));
            }
        }
        crate::rounds::partition_events(faults.schedule(), tick, &mut self.events);
    }

    /// Steps 1–2 of a round: every sensor reads what it received, computes its control and
    /// publishes its beacon. The world does not move yet. Sensors of one round are independent
    /// of each other, so stepping them in the order of the world's observations (spatial, for
    /// memory locality) gives exactly the results of id order. Without faults the round is
    /// shared among [`InProcessRuntime::with_threads`] threads, each stepping a contiguous run
    /// of the observations at a time; what they decided is published in the observations'
    /// order, so the results do not depend on the number of threads.
    pub fn sense_and_decide(&mut self) {
        self.controls.clear();
        if self.rounds.is_multiple_of(RELOCATE_EVERY) {
            self.agents.relocate(self.world.observations().iter().map(|o| o.id));
        }
        self.rounds += 1;
        let tick = self.world.tick();
        self.apply_schedule(tick);
        let Self { world, agents, bus, controls, by_id, traffic, decided, faults, pool, pool_rounds, .. } = self;
        let observations = world.observations();
        let mut stepped = agents.in_order_mut(observations.iter().map(|o| o.id));
        debug_assert_eq!(stepped.len(), observations.len(), "one sensor per observation");
        // The inboxes point into the bus and the fault layer's round: nothing that arrives is
        // copied.
        let (delivering, mut publishing) = bus.halves();
        let pool = pool.as_deref().filter(|_| faults.is_none());
        let pieces = match pool {
            Some(pool) => ((pool.current_num_threads() + 1) * PIECES_PER_THREAD).min(observations.len()).max(1),
            None => 1,
        };
        decided.resize_with(pieces.max(decided.len()), Decided::default);
        match faults {
            None => {
                // Copied into each thread: it holds only the delivering half of the bus.
                let offered = inbox_filler(move |obs, agent, inbox| {
                    inbox.extend(delivering.offered(agent.id(), &obs.radio).map(|(_, e)| e));
                });
                let size = observations.len().div_ceil(pieces).max(1);
                let work = observations.chunks(size).zip(stepped.chunks_mut(size)).zip(decided.iter_mut());
                let work = std::sync::Mutex::new(work);
                // Steps pieces until none is left (a panic of another thread is reported by
                // the pool's scope, not here).
                let take_pieces = || loop {
                    let piece = work.lock().unwrap_or_else(std::sync::PoisonError::into_inner).next();
                    let Some(((obs, agents), out)) = piece else { break };
                    step_share(obs, agents, offered, out);
                };
                match pool {
                    Some(pool) => {
                        pool.in_place_scope(|scope| {
                            for _ in 0..pool.current_num_threads() {
                                scope.spawn(|_| take_pieces());
                            }
                            pool_rounds.fetch_add(1, std::sync::atomic::Ordering::Release);
                            take_pieces();
                        });
                        wait_awake(pool, pool_rounds);
                    }
                    None => take_pieces(),
                }
            }
            Some(faults) => {
                let taken = faults.take_round(tick, delivering.all());
                let heard = inbox_filler(|obs, agent, inbox| {
                    // Faults act on what the sensor will hear, as a process's ports receive it.
                    let listening = agent.listening();
                    let offered = delivering.offered(agent.id(), &obs.radio);
                    let heard = offered.filter(|(_, e)| listening.will_hear(&obs.radio, e.from, e.sent_round()));
                    faults.pass(tick, agent.id(), heard, &taken, inbox)
                });
                step_share(observations, &mut stepped, heard, &mut decided[0]);
                faults.end_round(tick, taken);
            }
        }
        for share in &mut decided[..pieces] {
            let (mut start, mut sent) = (0, share.envelopes.drain(..));
            for s in &share.sensors {
                publishing.publish(s.id, sent.by_ref().take(s.end - start));
                start = s.end;
                controls.push((s.id, s.control));
                by_id[s.id.index()] = s.control;
                traffic[s.id.index()] = s.tally;
            }
        }
        bus.end_round();
    }

    /// The same runtime sharing each round among `threads` threads: the caller's and
    /// `threads − 1` started here, which live as long as the runtime (never under faults,
    /// whose layer draws in the sensors' order). [`threads_worth_it`] says how many pay off.
    /// If the system refuses to start threads, the rounds run on the caller's alone.
    pub fn with_threads(mut self, threads: usize) -> Self {
        let pool = (threads > 1)
            .then(|| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads - 1)
                    .thread_name(|k| format!("flock-round-{}", k + 1))
                    .build()
                    .ok()
            })
            .flatten();
        self.pool = pool.map(std::sync::Arc::new);
        self
    }

    /// Step 3 of a round: the world integrates the controls and moves to the next tick.
    pub fn integrate(&mut self) {
        self.world.step(&self.controls);
    }

    /// Whether the protocol can do nothing more unless a target appears or vanishes (the
    /// caller rules that out): every live sensor is in no SGGP session and tells nothing, and
    /// the fault schedule holds nothing more ([`FaultLayer::settled_from`]). From here on no
    /// sensor changes group; the flock only moves.
    pub fn protocol_settled(&self) -> bool {
        let tick = self.world.tick();
        let idle = self.agents.iter().filter(|a| self.world.is_live(a.id())).all(|a| a.sggp().settled());
        idle && self.faults.as_ref().is_none_or(|f| f.settled_from(tick))
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The sensors.
    pub fn agents(&self) -> &AgentStore {
        &self.agents
    }
}

impl Rounds for InProcessRuntime {
    fn sense_and_decide(&mut self) -> Result<(), RoundError> {
        InProcessRuntime::sense_and_decide(self);
        Ok(())
    }

    fn integrate(&mut self) -> Result<(), RoundError> {
        InProcessRuntime::integrate(self);
        Ok(())
    }

    fn world(&self) -> &World {
        &self.world
    }

    fn controls(&self) -> &[Control] {
        &self.by_id
    }

    fn round_traffic(&self) -> &[TrafficTally] {
        &self.traffic
    }

    fn take_events(&mut self, out: &mut Vec<RuntimeEvent>) {
        out.append(&mut self.events);
    }

    fn protocol_settled(&self) -> bool {
        InProcessRuntime::protocol_settled(self)
    }

    fn fault_counts(&self) -> Option<FaultCounts> {
        self.faults.as_ref().map(FaultLayer::counts)
    }
}
