//! Events of a run (`events.jsonl`): targets appearing and disappearing, formation,
//! connectivity lost and regained, contact with obstacles, sensors declared dead, faults of the
//! schedule (restarts, partitions), SGGP seeds and the end of each split and merge, and
//! violated invariants.

use flock_core::metrics::NetworkMetrics;
use flock_core::{AgentId, TargetId};
use serde::{Deserialize, Serialize};

/// Something that happened at a tick.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// Tick.
    pub tick: u64,
    /// Time (s).
    pub t: f64,
    /// What happened.
    #[serde(flatten)]
    pub kind: EventKind,
}

/// The kinds of events.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "kebab-case")]
pub enum EventKind {
    /// A target became present.
    TargetAppeared {
        /// Its id.
        target: TargetId,
    },
    /// A target stopped being present.
    TargetDisappeared {
        /// Its id.
        target: TargetId,
    },
    /// The whole network became connected for the first time (C(t) = 1): "after formation"
    /// in the summary starts here.
    Formed,
    /// After formation, the network fell apart.
    ConnectivityLost {
        /// Number of components.
        components: usize,
    },
    /// After a loss, the network is connected again.
    ConnectivityRestored,
    /// Some sensor is inside an obstacle.
    ObstacleEntered {
        /// Smallest signed clearance (negative).
        clearance: f64,
    },
    /// No sensor is inside an obstacle any more.
    ObstacleLeft,
    /// The runtime declared a sensor dead: it gets no more observations, leaves every radio
    /// list, and its body brakes to rest.
    SensorDied {
        /// The sensor.
        sensor: AgentId,
        /// Why.
        reason: String,
    },
    /// A crashed sensor started again with a fresh state (fault schedule).
    SensorRestarted {
        /// The sensor.
        sensor: AgentId,
    },
    /// A partition of the fault schedule began: no message crosses between `side` and the rest.
    PartitionStarted {
        /// Its index in the scenario's `faults.partitions`.
        partition: usize,
        /// The sensors on one side.
        side: Vec<AgentId>,
    },
    /// A partition ended.
    PartitionEnded {
        /// Its index.
        partition: usize,
    },
    /// A seed won its election and began the growth of a session.
    SeedActed {
        /// The session's epoch (tick of its target event).
        epoch: u64,
        /// Its part (merges).
        part: u16,
        /// The donor group.
        donor: TargetId,
        /// The receiver group.
        receiver: TargetId,
        /// The attempt.
        attempt: u16,
        /// The seed.
        seed: AgentId,
    },
    /// No sensor is in the session any more: a split, or a part of a merge, is over.
    SessionDone {
        /// The session's epoch.
        epoch: u64,
        /// Its part.
        part: u16,
        /// The donor group.
        donor: TargetId,
        /// The receiver group.
        receiver: TargetId,
        /// Sensors that moved from donor to receiver.
        moved: usize,
        /// Rounds since the event.
        rounds: u64,
        /// Protocol messages sent in it.
        protocol_messages: u64,
    },
    /// An SGGP invariant was violated ([`crate::invariants`]).
    InvariantViolated {
        /// Which.
        rule: String,
        /// What was seen.
        detail: String,
    },
}

/// Turns per-tick observations into events at their transitions.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct EventDetector {
    targets: Vec<TargetId>,
    formed: bool,
    connected: bool,
    inside: bool,
}

impl EventDetector {
    /// Appends the events of the tick at `t` (targets present, metrics) to `out`.
    pub fn observe(
        &mut self,
        tick: u64,
        t: f64,
        active_targets: &[TargetId],
        metrics: &NetworkMetrics,
        out: &mut Vec<Event>,
    ) {
        let (connectivity, components, min_clearance) =
            (metrics.connectivity, metrics.components, metrics.min_obstacle_clearance);
        let mut push = |kind| out.push(Event { tick, t, kind });
        for &id in active_targets {
            if !self.targets.contains(&id) {
                push(EventKind::TargetAppeared { target: id });
            }
        }
        for &id in &self.targets {
            if !active_targets.contains(&id) {
                push(EventKind::TargetDisappeared { target: id });
            }
        }
        self.targets.clear();
        self.targets.extend_from_slice(active_targets);

        let connected = connectivity >= 1.0;
        if connected && !self.formed {
            self.formed = true;
            push(EventKind::Formed);
        } else if self.formed && self.connected && !connected {
            push(EventKind::ConnectivityLost { components });
        } else if self.formed && !self.connected && connected {
            push(EventKind::ConnectivityRestored);
        }
        self.connected = connected;

        let inside = min_clearance.is_some_and(|c| c < 0.0);
        if inside && !self.inside {
            push(EventKind::ObstacleEntered { clearance: min_clearance.unwrap_or(0.0) });
        } else if !inside && self.inside {
            push(EventKind::ObstacleLeft);
        }
        self.inside = inside;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transitions_only() {
        let mut d = EventDetector::default();
        let mut out = Vec::new();
        let m = |connectivity, components, clearance| NetworkMetrics {
            connectivity,
            components,
            min_obstacle_clearance: Some(clearance),
            ..NetworkMetrics::default()
        };
        d.observe(0, 0.0, &[TargetId(0)], &m(0.5, 3, 1.0), &mut out);
        d.observe(1, 0.1, &[TargetId(0)], &m(1.0, 1, 1.0), &mut out);
        d.observe(2, 0.2, &[TargetId(0)], &m(1.0, 1, -0.1), &mut out);
        d.observe(3, 0.3, &[TargetId(0), TargetId(1)], &m(0.9, 2, -0.2), &mut out);
        d.observe(4, 0.4, &[TargetId(1)], &m(1.0, 1, 0.3), &mut out);
        let kinds: Vec<_> = out.iter().map(|e| (e.tick, e.kind.clone())).collect();
        assert_eq!(
            kinds,
            vec![
                (0, EventKind::TargetAppeared { target: TargetId(0) }),
                (1, EventKind::Formed),
                (2, EventKind::ObstacleEntered { clearance: -0.1 }),
                (3, EventKind::TargetAppeared { target: TargetId(1) }),
                (3, EventKind::ConnectivityLost { components: 2 }),
                (4, EventKind::TargetDisappeared { target: TargetId(0) }),
                (4, EventKind::ConnectivityRestored),
                (4, EventKind::ObstacleLeft),
            ]
        );
    }
}
