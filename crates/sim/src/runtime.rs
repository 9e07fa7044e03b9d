//! `InProcessRuntime`: one lock-step round at a time.

use crate::agent_store::AgentStore;
use crate::bus::MessageBus;
use crate::rounds::{Death, RoundError, Rounds, RuntimeEvent};
use flock_model::faults::{FaultCounts, FaultLayer};
use flock_model::initial::InitialState;
use flock_model::{World, WorldConfig};
use flock_proto::{codec, AgentId, Control, Envelope, MessageKind, SensorAgent, SensorConfig, TrafficTally};
use serde::{Deserialize, Serialize};

/// Every this many rounds the sensors are stored anew in the world's spatial order (the order
/// drifts slowly as sensors move; copying them costs about as much as one round).
const RELOCATE_EVERY: u64 = 64;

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
    outbox: Vec<Envelope>,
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
            outbox: Vec::new(),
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
    /// memory locality) gives exactly the results of id order.
    pub fn sense_and_decide(&mut self) {
        self.controls.clear();
        if self.rounds.is_multiple_of(RELOCATE_EVERY) {
            self.agents.relocate(self.world.observations().iter().map(|o| o.id));
        }
        self.rounds += 1;
        let tick = self.world.tick();
        self.apply_schedule(tick);
        let Self { world, agents, bus, controls, by_id, traffic, outbox, faults, .. } = self;
        // The inboxes point into the bus and the fault layer's round: nothing that arrives is
        // copied.
        let (delivering, mut publishing) = bus.halves();
        let taken = faults.as_mut().map(|f| f.take_round(tick, delivering.all())).unwrap_or_default();
        let mut inbox: Vec<&Envelope> = Vec::new();
        for obs in world.observations() {
            let agent = agents.get_mut(obs.id);
            let id = agent.id();
            inbox.clear();
            let offered = delivering.offered(id, &obs.radio);
            match faults {
                None => inbox.extend(offered.map(|(_, e)| e)),
                Some(faults) => {
                    // Faults act on what the sensor will hear, as a process's ports receive it.
                    let listening = agent.listening();
                    let heard = offered.filter(|(_, e)| listening.will_hear(&obs.radio, e.from, e.sent_round()));
                    faults.pass(tick, id, heard, &taken, &mut inbox)
                }
            }
            outbox.clear();
            let control = agent.step(obs, inbox.iter().copied(), outbox);
            // What a sensor process admits from a port holds an honest sender to this budget;
            // every in-process test run in debug checks that no sensor exceeds it.
            debug_assert!(flock_proto::admission::within_budget(outbox.iter()), "sensor {id} exceeded its budget");
            publishing.publish(id, outbox);
            controls.push((id, control));
            by_id[id.index()] = control;
            let tally = &mut traffic[id.index()];
            *tally = TrafficTally::default();
            tally.record(MessageKind::Observation, codec::encoded_len(obs));
            for envelope in outbox.iter() {
                tally.record(envelope.kind(), codec::encoded_len(envelope));
            }
            tally.record(MessageKind::Control, codec::CONTROL_WIRE_BYTES);
        }
        drop(inbox);
        if let Some(faults) = faults {
            faults.end_round(tick, taken);
        }
        bus.end_round();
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
