//! `InProcessRuntime`: one lock-step round at a time.

use crate::bus::MessageBus;
use flock_proto::{AgentId, Control, Envelope, SensorAgent, SensorConfig};
use flock_world::initial::InitialState;
use flock_world::{World, WorldConfig};

/// The world, every sensor and the bus between them.
#[derive(Debug)]
pub struct InProcessRuntime {
    world: World,
    agents: Vec<SensorAgent>,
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
            agents: (0..n)
                .map(|i| SensorAgent::new(i as AgentId, sensor))
                .collect(),
            bus: MessageBus::new(n),
            controls: Vec::with_capacity(n),
            inbox: Vec::new(),
            outbox: Vec::new(),
        }
    }

    /// Steps 1–2 of a round: every sensor, in id order, reads what it received, computes its
    /// control and publishes its beacon. The world does not move yet.
    pub fn sense_and_decide(&mut self) {
        self.controls.clear();
        for (agent, obs) in self.agents.iter_mut().zip(self.world.observations()) {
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

    /// The sensors, by id.
    pub fn agents(&self) -> &[SensorAgent] {
        &self.agents
    }

    /// The controls of the last round, by id.
    pub fn controls(&self) -> &[(AgentId, Control)] {
        &self.controls
    }
}
