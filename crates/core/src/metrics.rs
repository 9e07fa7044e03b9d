//! Per-tick metrics of the network (paper 5.1 and 5.2.1, plus safety figures). Computed by the
//! runtimes from ground truth, never by a sensor.
//!
//! A dead sensor is a body at rest that takes no part in the network: it counts in a group's
//! `size` (the group it last reported) and in the safety figures (pair distance, clearance),
//! and nowhere else. Connectivity, components, edges, neighbour distances, velocity mismatch
//! and tracking error are those of the living sensors.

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
    /// Each sensor's group (the id of the target it tracks; a dead sensor's last one).
    pub group: &'a [TargetId],
    /// Whether each sensor is alive.
    pub live: &'a [bool],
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
    /// Number of sensors, dead ones included (a dead sensor stays in the group it last
    /// reported).
    pub size: usize,
    /// Number of living sensors.
    pub alive: usize,
    /// `C(t)` of the graph of the group's living sensors.
    pub connectivity: f64,
    /// Mean squared deviation of the living sensors' velocities from their mean.
    pub velocity_mismatch: f64,
    /// `‖q̄ − q_mt‖` (26), `q̄` the centre of the living sensors; `None` while the target is
    /// absent or no sensor of the group lives.
    pub tracking_error: Option<f64>,
    /// Variance of the lengths of the group's edges (the formation measure of `t_F`).
    pub edge_length_variance: f64,
}

/// Metrics of the whole network in one tick.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NetworkMetrics {
    /// `C(t) = (n − components)/(n − 1)` over the undirected neighbour graph of the `n` living
    /// sensors (an edge when either sensor has the other within its active range).
    pub connectivity: f64,
    /// Number of connected components of the living sensors.
    pub components: usize,
    /// Number of living sensors.
    pub alive: usize,
    /// Mean squared deviation of the living sensors' velocities from their mean.
    pub velocity_mismatch: f64,
    /// Mean length of the graph's edges (`None` without edges).
    pub mean_neighbour_distance: Option<f64>,
    /// Variance of the lengths of the graph's edges.
    pub neighbour_distance_variance: f64,
    /// Number of edges.
    pub edges: usize,
    /// Smallest distance between two sensors, dead ones included, closer than the largest
    /// active range (`None`: no such pair).
    pub min_pair_distance: Option<f64>,
    /// Smallest signed distance from a sensor, dead or alive, to an obstacle surface (negative:
    /// inside).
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
                if input.live[i] && input.live[j] && dist <= range_i.max(input.range[j]) {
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
            let size = input.group.iter().filter(|&&g| g == target).count();
            let living: Vec<usize> = (0..n).filter(|&i| input.group[i] == target && input.live[i]).collect();
            roots.clear();
            roots.extend(living.iter().map(|&i| self.within_group.find(i)));
            roots.sort_unstable();
            roots.dedup();
            let centre = mean(living.iter().map(|&i| input.q[i]));
            groups.push(GroupMetrics {
                target,
                size,
                alive: living.len(),
                connectivity: connectivity(living.len(), roots.len()),
                velocity_mismatch: velocity_mismatch(living.iter().map(|&i| input.p[i])),
                tracking_error: input
                    .targets
                    .iter()
                    .find(|(id, _)| *id == target && !living.is_empty())
                    .map(|(_, q_t)| (centre - q_t).norm()),
                edge_length_variance: group_edges[g_slot].variance(),
            });
        }
        // A dead sensor has no edge, so it is a component of its own in `network`.
        let alive = input.live.iter().filter(|&&l| l).count();
        let components = self.network.components() - (n - alive);

        let clearance = input
            .q
            .iter()
            .flat_map(|q| input.obstacles.iter().map(move |o| o.clearance(q)))
            .fold(None, |acc: Option<f64>, c| Some(acc.map_or(c, |a| a.min(c))));
        let living_velocities = input.p.iter().zip(input.live).filter(|(_, &l)| l).map(|(p, _)| *p);
        NetworkMetrics {
            connectivity: connectivity(alive, components),
            components,
            alive,
            velocity_mismatch: velocity_mismatch(living_velocities),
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
    use proptest::prelude::*;

    /// A random network: positions in a 40 × 40 box, ranges 3–9, three groups, some dead.
    fn network() -> impl Strategy<Value = Vec<(Vec2, Vec2, f64, TargetId, bool)>> {
        let sensor = (0.0..40.0f64, 0.0..40.0f64, -2.0..2.0f64, -2.0..2.0f64, 3.0..9.0f64, 0u32..3, 0u32..4);
        proptest::collection::vec(sensor, 1..50).prop_map(|v| {
            v.into_iter()
                .map(|(x, y, px, py, r, g, d)| (Vec2::new(x, y), Vec2::new(px, py), r, TargetId(g), d != 0))
                .collect()
        })
    }

    fn metrics_of(sensors: &[(Vec2, Vec2, f64, TargetId, bool)], everyone_lives: bool) -> NetworkMetrics {
        let q: Vec<_> = sensors.iter().map(|s| s.0).collect();
        let p: Vec<_> = sensors.iter().map(|s| s.1).collect();
        let range: Vec<_> = sensors.iter().map(|s| s.2).collect();
        let group: Vec<_> = sensors.iter().map(|s| s.3).collect();
        let live: Vec<_> = sensors.iter().map(|s| everyone_lives || s.4).collect();
        let targets = [(TargetId(0), Vec2::new(10.0, 10.0)), (TargetId(2), Vec2::new(30.0, 5.0))];
        MetricsEngine::new().compute(&MetricsInput {
            q: &q,
            p: &p,
            range: &range,
            group: &group,
            live: &live,
            obstacles: &[],
            targets: &targets,
        })
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
    }

    fn close_opt(a: Option<f64>, b: Option<f64>) -> bool {
        match (a, b) {
            (Some(a), Some(b)) => close(a, b),
            (a, b) => a.is_none() && b.is_none(),
        }
    }

    proptest! {
        /// The figures of a network with dead sensors are those of its living sensors alone,
        /// except the sizes (which count the dead in their last group).
        #[test]
        fn dead_sensors_count_only_in_the_sizes(sensors in network()) {
            let all = metrics_of(&sensors, false);
            let living: Vec<_> = sensors.iter().copied().filter(|s| s.4).collect();
            let alone = metrics_of(&living, true);
            prop_assert_eq!(all.alive, living.len());
            prop_assert_eq!(all.components, alone.components);
            prop_assert_eq!(all.edges, alone.edges);
            prop_assert!(close(all.connectivity, alone.connectivity));
            prop_assert!(close(all.velocity_mismatch, alone.velocity_mismatch));
            prop_assert!(close_opt(all.mean_neighbour_distance, alone.mean_neighbour_distance));
            prop_assert!(close(all.neighbour_distance_variance, alone.neighbour_distance_variance));
            for g in &all.groups {
                let size = sensors.iter().filter(|s| s.3 == g.target).count();
                prop_assert_eq!(g.size, size);
                match alone.groups.iter().find(|x| x.target == g.target) {
                    Some(x) => {
                        prop_assert_eq!(g.alive, x.size);
                        prop_assert!(close(g.connectivity, x.connectivity));
                        prop_assert!(close(g.velocity_mismatch, x.velocity_mismatch));
                        prop_assert!(close_opt(g.tracking_error, x.tracking_error));
                        prop_assert!(close(g.edge_length_variance, x.edge_length_variance));
                    }
                    None => {
                        prop_assert_eq!(g.alive, 0);
                        prop_assert_eq!(g.tracking_error, None);
                    }
                }
            }
            // The dead are still bodies: the closest pair is over every sensor.
            let everyone = metrics_of(&sensors, true);
            prop_assert_eq!(all.min_pair_distance, everyone.min_pair_distance);
        }
    }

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
            live: &[true; 4],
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
            live: &[true; 2],
            obstacles: &[],
            targets: &[],
        });
        assert_eq!(m.connectivity, 1.0);
    }
}
