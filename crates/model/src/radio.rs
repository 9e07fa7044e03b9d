//! The physical radio model: which sensors can hear which. A symmetric disc of fixed range,
//! computed each tick with a spatial grid (O(n), never O(n²)).

use flock_core::grid::SpatialGrid;
use flock_core::Vec2;
use flock_proto::AgentId;
use serde::{Deserialize, Serialize};

/// Reusable state of the radio model.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct Radio {
    grid: SpatialGrid,
}

impl Radio {
    /// Sorts the sensors at `q` into the grid; call before [`Radio::neighbours_of`].
    pub fn update(&mut self, q: &[Vec2], range: f64) {
        self.grid.rebuild(q, range);
    }

    /// Replaces `list` with the ids of the sensors within `range` of sensor `i` at `q_i`, by
    /// increasing id. `range` must not exceed the one of the last update.
    pub fn neighbours_of(&self, q_i: &Vec2, i: usize, range: f64, list: &mut Vec<AgentId>) {
        list.clear();
        self.grid.neighbours_sorted(q_i, i, range, list);
    }

    /// Sensor ids in cell order (neighbours close together), from the last update.
    pub fn spatial_order(&self) -> impl Iterator<Item = AgentId> + '_ {
        self.grid.spatial_order()
    }
}
