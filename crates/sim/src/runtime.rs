//! `InProcessRuntime`: one lock-step round at a time.

use crate::agent_store::AgentStore;
use crate::bus::MessageBus;
use crate::rounds::{Death, RoundError, Rounds};
use flock_proto::{codec, AgentId, Control, Envelope, MessageKind, SensorAgent, SensorConfig, TrafficTally};
use flock_world::initial::InitialState;
use flock_world::{World, WorldConfig};

/// Every this many rounds the sensors are stored anew in the world's spatial order (the order
/// drifts slowly as sensors move; copying them costs about as much as one round).
const RELOCATE_EVERY: u64 = 64;

/// The world, every sensor and the bus between them.
#[derive(Debug)]
pub struct InProcessRuntime {
    world: World,
    agents: AgentStore,
    rounds: u64,
    bus: MessageBus,
    controls: Vec<(AgentId, Control)>,
    by_id: Vec<Control>,
    traffic: Vec<TrafficTally>,
    inbox: Vec<Envelope>,
    outbox: Vec<Envelope>,
}

impl InProcessRuntime {
    /// Sensors `0..n` in the given initial states, all with `sensor`'s configuration.
    pub fn new(world: WorldConfig, sensor: SensorConfig, initial: &[InitialState]) -> Self {
        let n = initial.len();
        Self {
            world: World::new(world, initial),
            agents: {
                let shared = std::sync::Arc::new(sensor);
                AgentStore::new((0..n).map(|i| SensorAgent::new(i as AgentId, shared.clone())).collect())
            },
            rounds: 0,
            bus: MessageBus::new(n),
            controls: Vec::with_capacity(n),
            by_id: vec![Control::default(); n],
            traffic: vec![TrafficTally::default(); n],
            inbox: Vec::new(),
            outbox: Vec::new(),
        }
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
        for obs in self.world.observations() {
            let agent = self.agents.get_mut(obs.id);
            let id = agent.id();
            self.inbox.clear();
            self.bus.deliver(id, &obs.radio, &mut self.inbox);
            self.outbox.clear();
            let control = agent.step(obs, &self.inbox, &mut self.outbox);
            self.bus.publish(id, &self.outbox);
            self.controls.push((id, control));
            self.by_id[id as usize] = control;
            let tally = &mut self.traffic[id as usize];
            *tally = TrafficTally::default();
            tally.record(MessageKind::Observation, codec::encoded_len(obs));
            for envelope in &self.outbox {
                tally.record(envelope.kind(), codec::encoded_len(envelope));
            }
            tally.record(MessageKind::Control, codec::CONTROL_WIRE_BYTES);
        }
        self.bus.end_round();
    }

    /// Step 3 of a round: the world integrates the controls and moves to the next tick.
    pub fn integrate(&mut self) {
        self.world.step(&self.controls);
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

    fn take_deaths(&mut self, _out: &mut Vec<Death>) {}
}
