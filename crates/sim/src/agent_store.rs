//! `AgentStore`: the sensors of the in-process runtime, stored in the spatial order of a recent
//! round so that stepping them in spatial order reads memory in sequence.

use flock_proto::{AgentId, SensorAgent};
use serde::{Deserialize, Serialize};

/// Sensors `0..n`, looked up by id, stored in a layout of the runtime's choosing.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AgentStore {
    agents: Vec<SensorAgent>,
    /// `slot[id]` is where sensor `id` is stored.
    slot: Vec<u32>,
}

impl AgentStore {
    /// Sensors stored in id order.
    pub fn new(agents: Vec<SensorAgent>) -> Self {
        let slot = (0..agents.len() as u32).collect();
        Self { agents, slot }
    }

    /// Number of sensors.
    pub fn len(&self) -> usize {
        self.agents.len()
    }

    /// Whether there are no sensors.
    pub fn is_empty(&self) -> bool {
        self.agents.is_empty()
    }

    /// Sensor `id`.
    pub fn get(&self, id: AgentId) -> &SensorAgent {
        &self.agents[self.slot[id.index()] as usize]
    }

    /// Sensor `id`, mutably.
    pub fn get_mut(&mut self, id: AgentId) -> &mut SensorAgent {
        &mut self.agents[self.slot[id.index()] as usize]
    }

    /// The sensors of `ids` (each at most once), mutably, in that order.
    pub fn in_order_mut(&mut self, ids: impl Iterator<Item = AgentId>) -> Vec<&mut SensorAgent> {
        let mut by_slot: Vec<Option<&mut SensorAgent>> = self.agents.iter_mut().map(Some).collect();
        let slot = &self.slot;
        ids.filter_map(|id| by_slot.get_mut(slot[id.index()] as usize).and_then(Option::take)).collect()
    }

    /// Every sensor, by increasing id.
    pub fn iter(&self) -> impl Iterator<Item = &SensorAgent> + '_ {
        self.slot.iter().map(|&s| &self.agents[s as usize])
    }

    /// Stores the sensors anew in the order of `ids` (each id at most once; those missing, such
    /// as dead sensors, follow by increasing id), copying each one with its buffers so that
    /// their memory follows that order too.
    pub fn relocate(&mut self, ids: impl Iterator<Item = AgentId>) {
        let mut order: Vec<AgentId> = ids.collect();
        if order.len() < self.agents.len() {
            let mut listed = vec![false; self.agents.len()];
            for &id in &order {
                listed[id.index()] = true;
            }
            order.extend(AgentId::all(self.agents.len()).filter(|&id| !listed[id.index()]));
        }
        debug_assert_eq!(order.len(), self.agents.len());
        let agents: Vec<SensorAgent> = order.iter().map(|&id| self.get(id).clone()).collect();
        for (k, &id) in order.iter().enumerate() {
            self.slot[id.index()] = k as u32;
        }
        self.agents = agents;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_core::control::Navigation;
    use flock_core::params::{FlockingParams, GainPair, Gains};
    use flock_proto::{AdaptiveOptions, ControllerKind, SensorConfig};
    use std::sync::Arc;

    #[test]
    fn lookups_by_id_survive_relocation() {
        let params =
            FlockingParams { d: 7.0, k: 1.2, epsilon: 0.1, a: 5.0, b: 5.0, h_alpha: 0.2, h_beta: 0.9, r_prime: 5.0 };
        let g = GainPair::critically_damped(1.0);
        let config = Arc::new(SensorConfig {
            params,
            gains: Gains { alpha: g, beta: g, target: g, alpha_weak: g, target_weak: g, weak_neighbours: 3 },
            controller: ControllerKind::Adaptive,
            navigation: Navigation::Linear,
            adaptive: AdaptiveOptions::default(),
            beacon_timeout_rounds: 3,
            port_linger_rounds: 50,
            extrapolate_beacons: true,
            group: flock_proto::TargetId(0),
            partition: flock_proto::PartitionMethod::Sggp,
            across_groups: flock_proto::AcrossGroups::Full,
            sggp: flock_proto::SggpConfig::for_network(1),
        });
        let mut store = AgentStore::new((0..5).map(|i| SensorAgent::new(AgentId(i), config.clone())).collect());
        store.relocate([3, 1, 4, 0, 2].map(AgentId).into_iter());
        assert_eq!(store.iter().map(|a| a.id()).collect::<Vec<_>>(), AgentId::all(5).collect::<Vec<_>>());
        for id in 0..5 {
            assert_eq!(store.get(AgentId(id)).id(), AgentId(id));
            assert_eq!(store.get_mut(AgentId(id)).id(), AgentId(id));
        }
    }
}
