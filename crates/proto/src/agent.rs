//! `SensorAgent`: one mobile sensor's whole logic behind one call, [`SensorAgent::step`].

use crate::beacon::Beacon;
use crate::config::{AcrossGroups, ControllerKind, GradientBump, PartitionMethod, SensorConfig};
use crate::consensus::local_average;
use crate::envelope::{Body, Destination, Envelope};
use crate::listening::ListeningSet;
use crate::neighbours::{Heard, NeighbourTable};
use crate::observation::{Control, Observation};
use crate::sggp::{Peer, Sggp, SggpInput, JOIN_MARGIN};
use crate::traffic::TrafficCounters;
use crate::{AgentId, TargetId};
use flock_core::control::{
    alpha_repulsion, alpha_term, beta_term, navigation_term, shrunk_spacing, AdaptiveSpacing, AlphaShape, BetaShape,
};
use flock_core::params::FlockingParams;
use flock_core::Vec2;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// One sensor: its configuration, what it has heard, and its adaptive state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SensorAgent {
    id: AgentId,
    config: Arc<SensorConfig>,
    sggp: Sggp,
    /// Scratch: this round's neighbours as the control law sees them ([`perceive`]).
    #[serde(skip)]
    perceived: Vec<Perceived>,
    /// The world tick of the last observation.
    round: u64,
    neighbours: NeighbourTable,
    listening: ListeningSet,
    spacing: AdaptiveSpacing,
    active_neighbours: usize,
    traffic: TrafficCounters,
}

impl SensorAgent {
    /// A sensor that has heard nothing yet. Sensors of one process may share one
    /// configuration (it is read-only).
    pub fn new(id: AgentId, config: Arc<SensorConfig>) -> Self {
        Self {
            id,
            sggp: Sggp::new(id, config.group, config.sggp),
            perceived: Vec::new(),
            round: 0,
            neighbours: NeighbourTable::default(),
            listening: ListeningSet::default(),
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
        self.sggp.group()
    }

    /// The sensor's SGGP state machine.
    pub fn sggp(&self) -> &Sggp {
        &self.sggp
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

    /// The senders this sensor listens to, with the ports the last step opened and closed
    /// (the multi-process runtime opens and closes its beacon subscriptions from it).
    pub fn listening(&self) -> &ListeningSet {
        &self.listening
    }

    /// Messages this sensor sent, per kind.
    pub fn traffic(&self) -> &TrafficCounters {
        &self.traffic
    }

    /// One round: learn from `inbox` (beacons of earlier rounds), compute the control for
    /// `obs`, and append this round's beacon to `outbox`. Only envelopes meant for this sensor,
    /// from a sender in `obs.radio`, sent after this sensor started listening to it
    /// ([`ListeningSet`]) count, so a runtime may hand over more. Deterministic: the result
    /// depends on the contents of `inbox`, not on its order.
    pub fn step<'e, I>(&mut self, obs: &Observation, inbox: I, outbox: &mut Vec<Envelope>) -> Control
    where
        I: IntoIterator<Item = &'e Envelope>,
    {
        self.round = obs.tick;
        self.listening.update(obs.tick, &obs.radio, self.config.port_linger_rounds);
        let (me, listening) = (self.id, &self.listening);
        let heard = inbox.into_iter().filter(|e| e.is_for(me) && listening.hears(e.from, e.sent_round()));
        // One pass over what was heard: the beacons go into the table, the protocol's
        // messages (few, and only during sessions) aside in the order heard.
        let mut messages = Vec::new();
        let beacons = heard.filter_map(|e| match &e.body {
            Body::Beacon(beacon) if beacon.id == e.from => Some(beacon),
            Body::Beacon(_) => None,
            Body::Protocol(m) => {
                messages.push((e.from, m));
                None
            }
        });
        self.neighbours.hear_all(beacons, self.round);
        let cfg = &*self.config;
        self.neighbours.expire(self.round, cfg.beacon_timeout_rounds.max(cfg.sggp.presence_rounds));

        match (cfg.partition, obs.assignment) {
            (_, Some(group)) => self.sggp.assign(group),
            (PartitionMethod::Sggp, None) => {
                let start = outbox.len();
                let peers = collect_peers(&self.neighbours, cfg, self.spacing.r, obs);
                let input = SggpInput {
                    round: self.round,
                    q: obs.q,
                    range: self.spacing.r,
                    targets: &obs.targets,
                    peers: &peers,
                };
                self.sggp.step(&input, messages.into_iter(), outbox);
                for envelope in &outbox[start..] {
                    self.traffic.record(envelope.kind());
                }
            }
            (PartitionMethod::Rs, None) => {}
        }

        let u = self.control(obs);
        self.broadcast_beacon(obs, outbox);
        Control {
            u,
            desired_distance: self.desired_distance(),
            active_range: self.spacing.r,
            group: self.sggp.group(),
            sggp: self.sggp.status(),
        }
    }

    fn control(&mut self, obs: &Observation) -> Vec2 {
        let cfg = &*self.config;
        let shape = Shapes::new(&cfg.params);
        let (q, p) = (obs.q, obs.p);
        let beta = beta_term(&q, &p, obs.obstacles.iter(), &shape.beta, cfg.gains.beta);
        perceive(&self.neighbours, cfg, obs, &mut self.perceived);
        let perceived = &self.perceived;

        let alpha_shape = match cfg.controller {
            ControllerKind::Regular => shape.alpha,
            ControllerKind::Adaptive => {
                let own = shrunk_spacing(beta.repulsion, &cfg.params, cfg.adaptive.c_a);
                self.spacing = if cfg.adaptive.consensus {
                    let range2 = self.spacing.r * self.spacing.r;
                    local_average(own, perceived.iter().filter(|n| n.dist2 <= range2).map(|n| n.spacing))
                } else {
                    own
                };
                AlphaShape {
                    spacing: self.spacing.d_alpha,
                    gradient_range: match cfg.adaptive.gradient_bump {
                        GradientBump::Shrunk => self.spacing.r_alpha,
                        GradientBump::Literal => shape.alpha.gradient_range,
                    },
                    adjacency_range: self.spacing.r_alpha,
                    ..shape.alpha
                }
            }
        };
        let range2 = self.spacing.r * self.spacing.r;
        let group = self.sggp.group();
        // (34): the α term over every neighbour, whatever its group (only the navigation term
        // follows the sensor's own group), unless neighbours of other groups only repel.
        let full = cfg.across_groups == AcrossGroups::Full;
        let active = || perceived.iter().filter(move |n| n.dist2 <= range2);
        let kin = move || active().filter(move |n| full || n.group == group);
        self.active_neighbours = kin().count();
        let weak = self.active_neighbours < cfg.gains.weak_neighbours;
        let (alpha_gains, target_gains) = match (cfg.controller, weak) {
            (ControllerKind::Adaptive, true) => (cfg.gains.alpha_weak, cfg.gains.target_weak),
            _ => (cfg.gains.alpha, cfg.gains.target),
        };
        let alpha = alpha_term(&q, &p, kin().map(|n| (n.q, n.p)), &alpha_shape, alpha_gains);
        let others = active().filter(|n| !full && n.group != group).map(|n| n.q);
        let alpha = alpha + alpha_repulsion(&q, others, &alpha_shape, alpha_gains.c1);
        // The target it heads for: its group's, or the receiver's while it waits, admitted,
        // to touch it (`Sggp::heading`); its group's if that one is not sensed.
        let heading = self.sggp.heading();
        let navigation = obs
            .targets
            .iter()
            .find(|t| t.id == heading)
            .or_else(|| obs.targets.iter().find(|t| t.id == group))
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
            group: self.sggp.group(),
            sggp: self.sggp.digest(),
            progress: self.sggp.progress(),
        };
        let envelope = Envelope { from: self.id, to: Destination::Broadcast, body: Body::Beacon(beacon) };
        self.traffic.record(envelope.kind());
        outbox.push(envelope);
    }
}

/// This round's neighbours as the control law sees them, by id, into `out`, each with its
/// squared distance from the sensor. Under beacon sensing (`obs.sensed` empty): every neighbour
/// held, its position predicted to the time of `obs` (when configured). Under ideal sensing:
/// every sensor in radio range at its current position and velocity, with the consensus
/// values and group of its last beacon, or the nominal values and the initial group before
/// one arrived (every sensor starts so).
fn perceive(table: &NeighbourTable, config: &SensorConfig, obs: &Observation, out: &mut Vec<Perceived>) {
    let (round, timeout) = (obs.tick, config.beacon_timeout_rounds);
    let fresh = |h: &&Heard| round.saturating_sub(h.heard_in) <= timeout;
    out.clear();
    if obs.sensed.is_empty() {
        out.extend(table.iter().filter(fresh).map(|h| {
            let b = &h.beacon;
            let q = predicted(b, obs.t, config.extrapolate_beacons);
            Perceived { q, p: Vec2::from(b.p), dist2: (q - obs.q).norm_squared(), spacing: b.spacing(), group: b.group }
        }));
        return;
    }
    let nominal = AdaptiveSpacing::nominal(&config.params);
    let mut held = table.iter().filter(fresh).peekable();
    for (&id, sensed) in obs.radio.iter().zip(&obs.sensed) {
        while held.next_if(|h| h.beacon.id < id).is_some() {}
        let beacon = held.next_if(|h| h.beacon.id == id).map(|h| &h.beacon);
        out.push(Perceived {
            q: sensed.q,
            p: sensed.p,
            dist2: (sensed.q - obs.q).norm_squared(),
            spacing: beacon.map_or(nominal, Beacon::spacing),
            group: beacon.map_or(config.group, |b| b.group),
        });
    }
}

/// This round's neighbours for the protocol: those heard within the presence window and still
/// in radio range, by id, marked near when within the active range `range`; at their current
/// positions under ideal sensing. Both the table and `obs.radio` are sorted by id, so one
/// forward pass matches them.
fn collect_peers<'t>(table: &'t NeighbourTable, config: &SensorConfig, range: f64, obs: &Observation) -> Vec<Peer<'t>> {
    let presence = config.sggp.presence_rounds;
    let mut peers = Vec::with_capacity(table.len());
    let fresh = table.iter().filter(|h| obs.tick.saturating_sub(h.heard_in) <= presence);
    let mut at = 0;
    for h in fresh {
        let b = &h.beacon;
        at += obs.radio[at..].partition_point(|&id| id < b.id);
        if obs.radio.get(at) != Some(&b.id) {
            continue;
        }
        let q = match obs.sensed.get(at) {
            Some(sensed) => sensed.q,
            None => predicted(b, obs.t, config.extrapolate_beacons),
        };
        let dist2 = (q - obs.q).norm_squared();
        let near = dist2 <= range * range;
        let touching = dist2 <= (range * (1.0 - JOIN_MARGIN)).powi(2);
        peers.push(Peer {
            id: b.id,
            q,
            group: b.group,
            digest: b.sggp.as_ref(),
            progress: b.progress.as_ref(),
            near,
            touching,
        });
    }
    peers
}

/// Where the sender of `b` is at time `t`: its position as sent, or predicted over the delay
/// with its velocity when `extrapolate`.
fn predicted(b: &Beacon, t: f64, extrapolate: bool) -> Vec2 {
    let (sent, p) = (Vec2::from(b.q), Vec2::from(b.p));
    if extrapolate {
        sent + p * (t - b.t)
    } else {
        sent
    }
}

/// A neighbour as this sensor perceives it this round.
#[derive(Debug, Clone, Copy)]
struct Perceived {
    /// Position (predicted to the own observation time, when configured).
    q: Vec2,
    /// Velocity as reported.
    p: Vec2,
    /// Squared distance from the own position.
    dist2: f64,
    /// The neighbour's consensus values.
    spacing: AdaptiveSpacing,
    /// The neighbour's group.
    group: TargetId,
}

/// Shapes of the α and β terms, derived once from the parameters.
#[derive(Debug, Clone, Copy)]
struct Shapes {
    alpha: AlphaShape,
    beta: BetaShape,
}

impl Shapes {
    fn new(params: &FlockingParams) -> Self {
        Self { alpha: AlphaShape::nominal(params), beta: BetaShape::of(params) }
    }
}
