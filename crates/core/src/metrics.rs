//! Per-tick metrics of the network (paper 5.1 and 5.2.1, plus safety figures). Computed by the
//! runtimes from ground truth, never by a sensor.

use crate::components::{connectivity, UnionFind};
use crate::grid::SpatialGrid;
use crate::obstacle::Obstacle;
use crate::{TargetId, Vec2};
use serde::{Deserialize, Serialize};

/// Ground truth of one tick, indexed by sensor.
#[derive(Debug, Clone, Copy)]
pub struct MetricsInput<'a> {
    /// Positions.
    pub q: &'a [Vec2],
    /// Velocities.
    pub p: &'a [Vec2],
    /// Each sensor's active range `r_i` (Euclidean).
    pub range: &'a [f64],
    /// Each sensor's group (the id of the target it tracks).
    pub group: &'a [TargetId],
    /// Obstacles.
    pub obstacles: &'a [Obstacle<2>],
    /// Active targets `(id, position)`.
    pub targets: &'a [(TargetId, Vec2)],
}

/// Metrics of one group (the sensors tracking one target).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupMetrics {
    /// The target the group tracks.
    pub target: TargetId,
    /// Number of sensors.
    pub size: usize,
    /// `C(t)` of the group's own graph.
    pub connectivity: f64,
    /// Mean squared deviation of velocities from the group's mean velocity.
    pub velocity_mismatch: f64,
    /// `‖q̄ − q_mt‖` (26); `None` while the target is absent.
    pub tracking_error: Option<f64>,
    /// Variance of the lengths of the group's edges (the formation measure of `t_F`).
    pub edge_length_variance: f64,
}

/// Metrics of the whole network in one tick.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NetworkMetrics {
    /// `C(t) = (n − components)/(n − 1)` over the undirected neighbour graph (an edge when
    /// either sensor has the other within its active range).
    pub connectivity: f64,
    /// Number of connected components.
    pub components: usize,
    /// Mean squared deviation of velocities from the network's mean velocity.
    pub velocity_mismatch: f64,
    /// Mean length of the graph's edges (`None` without edges).
    pub mean_neighbour_distance: Option<f64>,
    /// Variance of the lengths of the graph's edges.
    pub neighbour_distance_variance: f64,
    /// Number of edges.
    pub edges: usize,
    /// Smallest distance between two sensors within range of each other (`None`: no such pair).
    pub min_pair_distance: Option<f64>,
    /// Smallest signed distance from a sensor to an obstacle surface (negative: inside).
    pub min_obstacle_clearance: Option<f64>,
    /// Per group, by increasing target id.
    pub groups: Vec<GroupMetrics>,
}

/// Reusable buffers for computing [`NetworkMetrics`] in O(n) per tick.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct MetricsEngine {
    grid: SpatialGrid,
    network: UnionFind,
    within_group: UnionFind,
}

#[derive(Default, Clone, Copy)]
struct Moments {
    count: f64,
    sum: f64,
    sum_sq: f64,
}

impl Moments {
    fn add(&mut self, x: f64) {
        self.count += 1.0;
        self.sum += x;
        self.sum_sq += x * x;
    }
    fn mean(&self) -> Option<f64> {
        (self.count > 0.0).then(|| self.sum / self.count)
    }
    fn variance(&self) -> f64 {
        match self.mean() {
            Some(m) => (self.sum_sq / self.count - m * m).max(0.0),
            None => 0.0,
        }
    }
}

impl MetricsEngine {
    /// An engine with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// All metrics of one tick.
    pub fn compute(&mut self, input: &MetricsInput<'_>) -> NetworkMetrics {
        let n = input.q.len();
        let max_range = input.range.iter().cloned().fold(0.0, f64::max);
        self.grid.rebuild(input.q, max_range.max(1e-9));
        self.network.reset(n);
        self.within_group.reset(n);

        let mut group_ids: Vec<TargetId> = input.group.to_vec();
        group_ids.sort_unstable();
        group_ids.dedup();
        let slot = |g: TargetId| group_ids.binary_search(&g).unwrap_or(0);
        let mut edge_lengths = Moments::default();
        let mut group_edges = vec![Moments::default(); group_ids.len()];
        let mut min_pair = f64::INFINITY;
        for i in 0..n {
            let (range_i, group_i) = (input.range[i], input.group[i]);
            let (network, within_group) = (&mut self.network, &mut self.within_group);
            self.grid.for_each_within(&input.q[i], i, max_range, |j, d2| {
                if j < i {
                    return;
                }
                let dist = d2.sqrt();
                min_pair = min_pair.min(dist);
                if dist <= range_i.max(input.range[j]) {
                    network.union(i, j);
                    edge_lengths.add(dist);
                    if input.group[j] == group_i {
                        within_group.union(i, j);
                        group_edges[slot(group_i)].add(dist);
                    }
                }
            });
        }

        let mut groups = Vec::with_capacity(group_ids.len());
        let mut roots = Vec::new();
        for (g_slot, &target) in group_ids.iter().enumerate() {
            let members: Vec<usize> = (0..n).filter(|&i| input.group[i] == target).collect();
            roots.clear();
            roots.extend(members.iter().map(|&i| self.within_group.find(i)));
            roots.sort_unstable();
            roots.dedup();
            let centre = mean(members.iter().map(|&i| input.q[i]));
            groups.push(GroupMetrics {
                target,
                size: members.len(),
                connectivity: connectivity(members.len(), roots.len()),
                velocity_mismatch: velocity_mismatch(members.iter().map(|&i| input.p[i])),
                tracking_error: input
                    .targets
                    .iter()
                    .find(|(id, _)| *id == target)
                    .map(|(_, q_t)| (centre - q_t).norm()),
                edge_length_variance: group_edges[g_slot].variance(),
            });
        }

        let clearance = input
            .q
            .iter()
            .flat_map(|q| input.obstacles.iter().map(move |o| o.clearance(q)))
            .fold(None, |acc: Option<f64>, c| Some(acc.map_or(c, |a| a.min(c))));
        NetworkMetrics {
            connectivity: connectivity(n, self.network.components()),
            components: self.network.components(),
            velocity_mismatch: velocity_mismatch(input.p.iter().copied()),
            mean_neighbour_distance: edge_lengths.mean(),
            neighbour_distance_variance: edge_lengths.variance(),
            edges: edge_lengths.count as usize,
            min_pair_distance: min_pair.is_finite().then_some(min_pair),
            min_obstacle_clearance: clearance,
            groups,
        }
    }
}

fn mean(points: impl Iterator<Item = Vec2>) -> Vec2 {
    let (mut sum, mut count) = (Vec2::zeros(), 0.0);
    for p in points {
        sum += p;
        count += 1.0;
    }
    if count > 0.0 {
        sum / count
    } else {
        sum
    }
}

/// `(1/n) Σ ‖p_i − p̄‖²`, the velocity mismatch of Fig. 8.
fn velocity_mismatch(velocities: impl Iterator<Item = Vec2> + Clone) -> f64 {
    let centre = mean(velocities.clone());
    let (mut sum, mut count) = (0.0, 0.0);
    for p in velocities {
        sum += (p - centre).norm_squared();
        count += 1.0;
    }
    if count > 0.0 {
        sum / count
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacle::Circle;

    #[test]
    fn two_clusters_and_a_group_split() {
        // Sensors 0,1,2 on a line 5 apart; 3 far away. Group 1 = {2}.
        let q = [Vec2::new(0.0, 0.0), Vec2::new(5.0, 0.0), Vec2::new(10.0, 0.0), Vec2::new(100.0, 0.0)];
        let p = [Vec2::new(1.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(-3.0, 0.0)];
        let range = [6.0; 4];
        let group = [0, 0, 1, 0].map(TargetId);
        let obstacles = [Obstacle::Circle(Circle { centre: Vec2::new(5.0, 10.0), radius: 4.0 })];
        let targets = [(TargetId(0), Vec2::new(35.0, 0.0))];
        let m = MetricsEngine::new().compute(&MetricsInput {
            q: &q,
            p: &p,
            range: &range,
            group: &group,
            obstacles: &obstacles,
            targets: &targets,
        });
        assert_eq!(m.components, 2);
        assert!((m.connectivity - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(m.edges, 2);
        assert_eq!(m.mean_neighbour_distance, Some(5.0));
        assert_eq!(m.min_pair_distance, Some(5.0));
        assert_eq!(m.min_obstacle_clearance, Some(6.0));
        assert_eq!(m.groups.len(), 2);
        let g0 = &m.groups[0];
        assert_eq!((g0.size, g0.connectivity), (3, 0.5));
        assert!((g0.tracking_error.expect("target 0 present") - 0.0).abs() < 1e-12);
        assert_eq!(m.groups[1].tracking_error, None);
        assert!((m.velocity_mismatch - 3.0).abs() < 1e-12);
    }

    #[test]
    fn one_sided_range_still_makes_an_edge() {
        let q = [Vec2::new(0.0, 0.0), Vec2::new(5.0, 0.0)];
        let m = MetricsEngine::new().compute(&MetricsInput {
            q: &q,
            p: &[Vec2::zeros(); 2],
            range: &[6.0, 1.0],
            group: &[TargetId(0); 2],
            obstacles: &[],
            targets: &[],
        });
        assert_eq!(m.connectivity, 1.0);
    }
}
