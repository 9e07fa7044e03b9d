//! A uniform spatial grid over the plane, rebuilt each tick in O(n) by counting sort, so that
//! "who is within range of whom" never costs O(n²).

use crate::{AgentId, Vec2};
use serde::{Deserialize, Serialize};

/// Cells over the bounding box of the points; each cell holds its points' positions and
/// indices contiguously, so a query reads memory in order.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct SpatialGrid {
    cell: f64,
    origin: Vec2,
    columns: usize,
    rows: usize,
    /// `cell_start[c]..cell_start[c + 1]` indexes `entries` for cell `c`.
    cell_start: Vec<u32>,
    /// Where the next point of each cell goes while filling.
    cursor: Vec<u32>,
    /// `(position, index)` of every point, sorted by cell.
    entries: Vec<(Vec2, u32)>,
}

impl SpatialGrid {
    /// An empty grid; call [`SpatialGrid::rebuild`] before queries.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sorts `points` into cells at least `min_cell` wide. The cell grows when the points are
    /// spread so thinly that the grid would need more than about four cells per point.
    pub fn rebuild(&mut self, points: &[Vec2], min_cell: f64) {
        let n = points.len();
        self.entries.clear();
        self.cell_start.clear();
        self.cursor.clear();
        if n == 0 {
            self.columns = 0;
            self.rows = 0;
            return;
        }
        let (mut lo, mut hi) = (points[0], points[0]);
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let extent = hi - lo;
        let max_cells = (4 * n + 16) as f64;
        let mut cell = min_cell.max(f64::MIN_POSITIVE);
        if (extent.x / cell + 1.0) * (extent.y / cell + 1.0) > max_cells {
            cell = cell.max(((extent.x + cell) * (extent.y + cell) / max_cells).sqrt());
            while (extent.x / cell + 1.0) * (extent.y / cell + 1.0) > max_cells {
                cell *= 1.25;
            }
        }
        self.cell = cell;
        self.origin = lo;
        self.columns = (extent.x / cell) as usize + 1;
        self.rows = (extent.y / cell) as usize + 1;
        let cells = self.columns * self.rows;
        self.cell_start.resize(cells + 1, 0);
        for p in points {
            let c = self.cell_index(p);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cursor.extend_from_slice(&self.cell_start[..cells]);
        self.entries.resize(n, (Vec2::zeros(), 0));
        for (i, p) in points.iter().enumerate() {
            let c = self.cell_index(p);
            self.entries[self.cursor[c] as usize] = (*p, i as u32);
            self.cursor[c] += 1;
        }
    }

    fn cell_coords(&self, p: &Vec2) -> (usize, usize) {
        let x = ((p.x - self.origin.x) / self.cell).max(0.0) as usize;
        let y = ((p.y - self.origin.y) / self.cell).max(0.0) as usize;
        (x.min(self.columns - 1), y.min(self.rows - 1))
    }

    fn cell_index(&self, p: &Vec2) -> usize {
        let (x, y) = self.cell_coords(p);
        y * self.columns + x
    }

    /// Every point's index, in cell order: iterating sensors in this order keeps memory
    /// accesses of neighbouring sensors close together.
    pub fn spatial_order(&self) -> impl Iterator<Item = AgentId> + '_ {
        self.entries.iter().map(|e| AgentId(e.1))
    }

    /// Calls `visit(j, distance²)` for every point `j ≠ exclude` within `range` of `p`, in no
    /// particular order. `range` must not exceed the `min_cell` of the last rebuild.
    pub fn for_each_within(&self, p: &Vec2, exclude: usize, range: f64, mut visit: impl FnMut(usize, f64)) {
        if self.entries.is_empty() {
            return;
        }
        let (cx, cy) = self.cell_coords(p);
        let range2 = range * range;
        for y in cy.saturating_sub(1)..=(cy + 1).min(self.rows - 1) {
            let row = y * self.columns;
            let first = row + cx.saturating_sub(1);
            let last = row + (cx + 1).min(self.columns - 1);
            // The cells of one row are contiguous in `entries`.
            let (start, end) = (self.cell_start[first] as usize, self.cell_start[last + 1] as usize);
            for &(q, j) in &self.entries[start..end] {
                let j = j as usize;
                if j == exclude {
                    continue;
                }
                let d2 = (q - p).norm_squared();
                if d2 <= range2 {
                    visit(j, d2);
                }
            }
        }
    }

    /// Appends to `out`, in increasing order, the indices of the points within `range` of
    /// point `i` (at `p`).
    pub fn neighbours_sorted(&self, p: &Vec2, i: usize, range: f64, out: &mut Vec<AgentId>) {
        let start = out.len();
        self.for_each_within(p, i, range, |j, _| out.push(AgentId::of_index(j)));
        out[start..].sort_unstable();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute_force(points: &[Vec2], i: usize, range: f64) -> Vec<AgentId> {
        (0..points.len())
            .filter(|&j| j != i && (points[j] - points[i]).norm() <= range)
            .map(AgentId::of_index)
            .collect()
    }

    proptest! {
        #[test]
        fn matches_brute_force(
            coords in proptest::collection::vec((-200.0f64..200.0, -200.0f64..200.0), 1..150),
            range in 0.5f64..60.0,
            spread in prop_oneof![Just(1.0), Just(1e-3), Just(50.0)],
        ) {
            let points: Vec<Vec2> = coords.iter().map(|&(x, y)| Vec2::new(x * spread, y)).collect();
            let mut grid = SpatialGrid::new();
            grid.rebuild(&points, range);
            let mut out = Vec::new();
            for i in 0..points.len() {
                out.clear();
                grid.neighbours_sorted(&points[i], i, range, &mut out);
                prop_assert_eq!(&out, &brute_force(&points, i, range));
            }
        }
    }

    #[test]
    fn coincident_points_are_neighbours() {
        let points = vec![Vec2::new(1.0, 1.0); 3];
        let mut grid = SpatialGrid::new();
        grid.rebuild(&points, 1.0);
        let mut out = Vec::new();
        grid.neighbours_sorted(&points[1], 1, 0.0, &mut out);
        assert_eq!(out, vec![AgentId(0), AgentId(2)]);
        let mut order: Vec<AgentId> = grid.spatial_order().collect();
        order.sort_unstable();
        assert_eq!(order, AgentId::all(3).collect::<Vec<_>>());
    }
}
