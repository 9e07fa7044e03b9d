//! What the runtime learns of every split and merge from the sensors' controls (their group
//! and SGGP status): seeds, completion, protocol traffic. For `summary.json` (`splits`,
//! `merges`) and `events.jsonl`; the sensors never read any of it.

use crate::events::EventKind;
use flock_core::Vec2;
use flock_proto::sggp::{Change, Phase, SessionId};
use flock_proto::{AgentId, Control, TargetId, TrafficTally};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Whether a session splits a group or merges one away.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SessionKind {
    /// The donor's target is still there.
    Split,
    /// The donor's target vanished.
    Merge,
}

/// One split (or one part of a merge) as the runtime saw it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionSummary {
    /// The tick of the target event (the session's epoch).
    pub epoch: u64,
    /// A split (the donor's target is still there) or a merge (it vanished).
    pub kind: SessionKind,
    /// Part of a merge (0 for a split).
    pub part: u16,
    /// The group that gave sensors.
    pub donor: TargetId,
    /// The group that received them.
    pub receiver: TargetId,
    /// The seed that acted last (`null`: none, e.g. a merge into the one group left).
    pub seed: Option<AgentId>,
    /// Every seed that acted, by attempt.
    pub seeds: Vec<(u16, AgentId)>,
    /// Attempts begun (1 without faults).
    pub attempts: u16,
    /// Rounds from the event to the last sensor's switch of group; `null` if none switched.
    pub rounds_to_complete: Option<u64>,
    /// Rounds from the event until no sensor was in the session any more; `null` if it never
    /// ended.
    pub rounds_to_done: Option<u64>,
    /// Sensors that switched from donor to receiver.
    pub moved: usize,
    /// Hop diameter of the donor group's live sensors when the session began (edge: either
    /// within the other's active range).
    pub donor_hop_diameter: Option<usize>,
    /// Protocol messages (count, grow, grown) sent in the session, by every sensor.
    pub protocol_messages: u64,
    /// Their bytes.
    pub protocol_bytes: u64,
}

/// Follows every session over a run.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct SessionTracker {
    open: BTreeMap<SessionId, Tracked>,
    closed: Vec<SessionSummary>,
    groups: Vec<TargetId>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct Tracked {
    summary: SessionSummary,
    last_seen: u64,
}

impl SessionTracker {
    /// The sessions of round `tick`: `controls` and `traffic` by sensor id, `live[i]` whether
    /// sensor `i` lives. Appends seed and completion events to `events`; returns the sessions
    /// that ended in this round.
    #[allow(clippy::too_many_arguments)]
    pub fn observe(
        &mut self,
        tick: u64,
        positions: &[Vec2],
        controls: &[Control],
        traffic: &[TrafficTally],
        live: &[bool],
        events: &mut Vec<EventKind>,
    ) -> Vec<SessionId> {
        if self.groups.len() != controls.len() {
            self.groups = controls.iter().map(|c| c.group).collect();
        }
        let newest = self.open.keys().next_back().copied();
        for (i, c) in controls.iter().enumerate() {
            if !live.get(i).copied().unwrap_or(false) {
                continue;
            }
            let status = c.sggp;
            let session = status.session.or(newest);
            if let Some(id) = session {
                let tracked = self.open.entry(id).or_insert_with(|| {
                    let mut summary = new_summary(id);
                    summary.donor_hop_diameter = Some(hop_diameter(positions, &self.groups, controls, live, id.donor));
                    Tracked { summary, last_seen: tick }
                });
                if status.session.is_some() {
                    tracked.last_seen = tick;
                    tracked.summary.attempts = tracked.summary.attempts.max(status.attempt + 1);
                }
                tracked.summary.protocol_messages += traffic[i].protocol_messages();
                tracked.summary.protocol_bytes += traffic[i].protocol_bytes();
                if status.seed
                    && status.session.is_some()
                    && !tracked.summary.seeds.contains(&(status.attempt, AgentId::of_index(i)))
                {
                    tracked.summary.seeds.push((status.attempt, AgentId::of_index(i)));
                    tracked.summary.seed = Some(AgentId::of_index(i));
                    events.push(EventKind::SeedActed {
                        epoch: id.epoch,
                        part: id.part,
                        donor: id.donor,
                        receiver: id.receiver,
                        attempt: status.attempt,
                        seed: AgentId::of_index(i),
                    });
                }
            }
            let before = self.groups[i];
            if before != c.group {
                let joined = self.open.iter_mut().rev().find(|(id, _)| id.donor == before && id.receiver == c.group);
                if let Some((_, tracked)) = joined {
                    tracked.summary.moved += 1;
                    tracked.summary.rounds_to_complete = Some(tick - tracked.summary.epoch);
                }
                self.groups[i] = c.group;
            }
        }
        let active = |id: &SessionId| {
            controls.iter().enumerate().any(|(i, c)| {
                live.get(i).copied().unwrap_or(false) && c.sggp.session == Some(*id) && c.sggp.phase != Phase::Done
            })
        };
        let finished: Vec<SessionId> =
            self.open.iter().filter(|(id, t)| t.last_seen < tick || !active(id)).map(|(id, _)| *id).collect();
        for &id in &finished {
            if let Some(mut tracked) = self.open.remove(&id) {
                tracked.summary.rounds_to_done = Some(tick - id.epoch);
                events.push(EventKind::SessionDone {
                    epoch: id.epoch,
                    part: id.part,
                    donor: id.donor,
                    receiver: id.receiver,
                    moved: tracked.summary.moved,
                    rounds: tick - id.epoch,
                    protocol_messages: tracked.summary.protocol_messages,
                });
                self.closed.push(tracked.summary);
            }
        }
        finished
    }

    /// A merge into the one group left needs no session: the runtime records it from the
    /// target's disappearance so that `merges` lists it too.
    pub fn direct_merge(&mut self, change: &Change, into: TargetId) {
        let id = SessionId {
            epoch: change.epoch,
            step: change.step,
            part: 0,
            donor: change.target,
            receiver: into,
            before: change.before,
        };
        self.open.entry(id).or_insert_with(|| Tracked { summary: new_summary(id), last_seen: change.epoch + 1 });
    }

    /// The sessions open now (for the invariant checker).
    pub fn open(&self) -> impl Iterator<Item = &SessionId> {
        self.open.keys()
    }

    /// Every session in order of epoch (those still open at the end included): the splits,
    /// then the merges.
    pub fn finish(mut self) -> (Vec<SessionSummary>, Vec<SessionSummary>) {
        let mut all = std::mem::take(&mut self.closed);
        all.extend(self.open.into_values().map(|t| t.summary));
        all.sort_by_key(|s| (s.epoch, s.part, s.donor, s.receiver));
        all.into_iter().partition(|s| s.kind == SessionKind::Split)
    }
}

fn new_summary(id: SessionId) -> SessionSummary {
    SessionSummary {
        epoch: id.epoch,
        kind: if id.is_merge() { SessionKind::Merge } else { SessionKind::Split },
        part: id.part,
        donor: id.donor,
        receiver: id.receiver,
        seed: None,
        seeds: Vec::new(),
        attempts: 0,
        rounds_to_complete: None,
        rounds_to_done: None,
        moved: 0,
        donor_hop_diameter: None,
        protocol_messages: 0,
        protocol_bytes: 0,
    }
}

/// Hop diameter of the live sensors of `group` (by `groups`), an edge wherever either of two is
/// within the other's active range; 0 for fewer than two.
fn hop_diameter(q: &[Vec2], groups: &[TargetId], controls: &[Control], live: &[bool], group: TargetId) -> usize {
    let members: Vec<usize> =
        (0..groups.len()).filter(|&i| live.get(i).copied().unwrap_or(false) && groups[i] == group).collect();
    let m = members.len();
    let mut edges = vec![Vec::new(); m];
    for a in 0..m {
        for b in a + 1..m {
            let (i, j) = (members[a], members[b]);
            let range = controls[i].active_range.max(controls[j].active_range);
            if (q[i] - q[j]).norm_squared() <= range * range {
                edges[a].push(b);
                edges[b].push(a);
            }
        }
    }
    let mut diameter = 0;
    let mut dist = vec![usize::MAX; m];
    for source in 0..m {
        dist.fill(usize::MAX);
        dist[source] = 0;
        let mut queue = std::collections::VecDeque::from([source]);
        while let Some(a) = queue.pop_front() {
            for &b in &edges[a] {
                if dist[b] == usize::MAX {
                    dist[b] = dist[a] + 1;
                    diameter = diameter.max(dist[b]);
                    queue.push_back(b);
                }
            }
        }
    }
    diameter
}
