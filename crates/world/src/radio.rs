//! The physical radio model: which sensors can hear which. A symmetric disc of fixed range,
//! computed each tick with a spatial grid (O(n), never O(n²)).

use flock_core::grid::SpatialGrid;
use flock_core::Vec2;
use flock_proto::AgentId;

/// Reusable state of the radio model.
#[derive(Debug, Default)]
pub struct Radio {
    grid: SpatialGrid,
}

impl Radio {
    /// Fills `lists[i]` with the ids of the sensors within `range` of sensor `i`, by
    /// increasing id.
    pub fn neighbour_lists<'a>(
        &mut self,
        q: &[Vec2],
        range: f64,
        lists: impl Iterator<Item = &'a mut Vec<AgentId>>,
    ) {
        self.grid.rebuild(q, range);
        for (i, list) in lists.enumerate() {
            list.clear();
            self.grid.neighbours_sorted(q, i, range, list);
        }
    }
}
