//! `SensorAgent`: one mobile sensor's whole logic behind one call, [`SensorAgent::step`].

use crate::beacon::Beacon;
use crate::config::{ControllerKind, GradientBump, SensorConfig};
use crate::consensus::local_average;
use crate::envelope::{Body, Destination, Envelope};
use crate::neighbours::NeighbourTable;
use crate::observation::{Control, Observation};
use crate::traffic::TrafficCounters;
use crate::{AgentId, TargetId};
use flock_core::control::{
    alpha_term, beta_term, navigation_term, shrunk_spacing, AdaptiveSpacing, AlphaShape, BetaShape,
};
use flock_core::params::GainPair;
use flock_core::Vec2;

/// One sensor: its configuration, what it has heard, and its adaptive state.
#[derive(Debug, Clone)]
pub struct SensorAgent {
    id: AgentId,
    config: SensorConfig,
    group: TargetId,
    round: u64,
    neighbours: NeighbourTable,
    spacing: AdaptiveSpacing,
    active_neighbours: usize,
    traffic: TrafficCounters,
}

impl SensorAgent {
    /// A sensor that has heard nothing yet.
    pub fn new(id: AgentId, config: SensorConfig) -> Self {
        Self {
            id,
            group: config.group,
            round: 0,
            neighbours: NeighbourTable::default(),
            spacing: AdaptiveSpacing::nominal(&config.params),
            active_neighbours: 0,
            traffic: TrafficCounters::default(),
            config,
        }
    }

    /// This sensor's id.
    pub fn id(&self) -> AgentId {
        self.id
    }

    /// The target this sensor's group tracks.
    pub fn group(&self) -> TargetId {
        self.group
    }

    /// Current `(d_i^α, r_i^α, r_i)`; the nominal values under the regular law.
    pub fn spacing(&self) -> AdaptiveSpacing {
        self.spacing
    }

    /// The Euclidean spacing `σ⁻¹(d_i^α)` this sensor currently wants to its neighbours.
    pub fn desired_distance(&self) -> f64 {
        flock_core::sigma::sigma_inverse(self.spacing.d_alpha, self.config.params.epsilon)
    }

    /// Number of neighbours within the active range in the last round, `|N_i^α|`.
    pub fn active_neighbours(&self) -> usize {
        self.active_neighbours
    }

    /// Messages this sensor sent, per kind.
    pub fn traffic(&self) -> &TrafficCounters {
        &self.traffic
    }

    /// One round: learn from `inbox` (beacons of the previous round), compute the control for
    /// `obs`, and append this round's beacon to `outbox`. Deterministic: the result depends on
    /// the contents of `inbox`, not on its order.
    pub fn step(
        &mut self,
        obs: &Observation,
        inbox: &[Envelope],
        outbox: &mut Vec<Envelope>,
    ) -> Control {
        self.round += 1;
        for envelope in inbox {
            if !envelope.is_for(self.id) {
                continue;
            }
            match envelope.body {
                Body::Beacon(beacon) if beacon.id == envelope.from => {
                    self.neighbours.hear(beacon, self.round)
                }
                Body::Beacon(_) => {}
            }
        }
        self.neighbours
            .expire(self.round, self.config.beacon_timeout_rounds);

        let u = self.control(obs);
        self.broadcast_beacon(obs, outbox);
        Control { u }
    }

    fn control(&mut self, obs: &Observation) -> Vec2 {
        let cfg = &self.config;
        let params = &cfg.params;
        let (q, p) = (obs.q, obs.p);
        let beta_shape = BetaShape {
            detection_range: params.r_prime,
            d_beta: params.d_beta(),
            h: params.h_beta,
            epsilon: params.epsilon,
        };
        let beta = beta_term(&q, &p, obs.obstacles.iter(), &beta_shape, cfg.gains.beta);

        let shape = match cfg.controller {
            ControllerKind::Regular => AlphaShape {
                spacing: params.d_alpha(),
                gradient_range: params.r_alpha(),
                adjacency_range: params.r_alpha(),
                h: params.h_alpha,
                epsilon: params.epsilon,
                sigmoid: params.sigmoid(),
            },
            ControllerKind::Adaptive => {
                let own = shrunk_spacing(beta.repulsion, params, cfg.adaptive.c_a);
                self.spacing = if cfg.adaptive.consensus {
                    let range = self.spacing.r;
                    let horizon = if cfg.extrapolate_beacons {
                        Some(obs.t)
                    } else {
                        None
                    };
                    local_average(
                        own,
                        in_range(&self.neighbours, &q, range, horizon).map(|(b, _)| b),
                    )
                } else {
                    own
                };
                AlphaShape {
                    spacing: self.spacing.d_alpha,
                    gradient_range: match cfg.adaptive.gradient_bump {
                        GradientBump::Shrunk => self.spacing.r_alpha,
                        GradientBump::Literal => params.r_alpha(),
                    },
                    adjacency_range: self.spacing.r_alpha,
                    h: params.h_alpha,
                    epsilon: params.epsilon,
                    sigmoid: params.sigmoid(),
                }
            }
        };
        let range = self.spacing.r;
        let horizon = if cfg.extrapolate_beacons {
            Some(obs.t)
        } else {
            None
        };
        self.active_neighbours = in_range(&self.neighbours, &q, range, horizon).count();
        let weak = self.active_neighbours < cfg.gains.weak_neighbours;
        let (alpha_gains, target_gains): (GainPair, GainPair) = match (cfg.controller, weak) {
            (ControllerKind::Adaptive, true) => (cfg.gains.alpha_weak, cfg.gains.target_weak),
            _ => (cfg.gains.alpha, cfg.gains.target),
        };
        let neighbours =
            in_range(&self.neighbours, &q, range, horizon).map(|(b, q_j)| (q_j, Vec2::from(b.p)));
        let alpha = alpha_term(&q, &p, neighbours, &shape, alpha_gains);
        let navigation = obs
            .targets
            .iter()
            .find(|t| t.id == self.group)
            .map(|t| navigation_term(&q, &p, &t.q, &t.p, target_gains, cfg.navigation))
            .unwrap_or_else(Vec2::zeros);
        alpha + beta.force + navigation
    }

    fn broadcast_beacon(&mut self, obs: &Observation, outbox: &mut Vec<Envelope>) {
        let beacon = Beacon {
            id: self.id,
            round: self.round,
            t: obs.t,
            q: obs.q.into(),
            p: obs.p.into(),
            d_alpha: self.spacing.d_alpha,
            r_alpha: self.spacing.r_alpha,
            r: self.spacing.r,
            group: self.group,
        };
        let envelope = Envelope {
            from: self.id,
            to: Destination::Broadcast,
            body: Body::Beacon(beacon),
        };
        self.traffic.record(envelope.kind());
        outbox.push(envelope);
    }
}

/// The neighbours whose position, predicted to time `horizon` (or as sent, for `None`), lies
/// within `range` of `q`: their beacons and predicted positions, by id.
fn in_range<'a>(
    table: &'a NeighbourTable,
    q: &'a Vec2,
    range: f64,
    horizon: Option<f64>,
) -> impl Iterator<Item = (&'a Beacon, Vec2)> + 'a {
    let range2 = range * range;
    table
        .iter()
        .map(move |h| {
            let b = &h.beacon;
            let sent = Vec2::from(b.q);
            let predicted = match horizon {
                Some(t) => sent + Vec2::from(b.p) * (t - b.t),
                None => sent,
            };
            (b, predicted)
        })
        .filter(move |(_, q_j)| (q_j - q).norm_squared() <= range2)
}
