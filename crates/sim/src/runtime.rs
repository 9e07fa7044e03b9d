//! `InProcessRuntime`: one lock-step round at a time.

use crate::agent_store::AgentStore;
use crate::bus::MessageBus;
use flock_proto::{AgentId, Control, Envelope, SensorAgent, SensorConfig, TrafficTally};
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
            self.inbox.clear();
            self.bus.deliver(agent.id(), &obs.radio, &mut self.inbox);
            self.outbox.clear();
            let control = agent.step(obs, &self.inbox, &mut self.outbox);
            self.bus.publish(agent.id(), &self.outbox);
            self.controls.push((agent.id(), control));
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

    /// Fills `out` with every sensor's control of the last round, by id: its acceleration and
    /// what the world records of it (what a world process receives).
    pub fn controls_by_id(&self, out: &mut Vec<Control>) {
        out.clear();
        out.resize(self.agents.len(), Control::default());
        for &(id, control) in &self.controls {
            out[id as usize] = control;
        }
    }

    /// Messages and bytes the bus carried so far, per kind.
    pub fn traffic(&self) -> &TrafficTally {
        self.bus.carried()
    }

    /// The sensors.
    pub fn agents(&self) -> &AgentStore {
        &self.agents
    }
}
