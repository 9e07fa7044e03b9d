//! Which of a host's senders another host may hear, from the radio lists of the observations
//! its gateway relays: the listening rule of one host (`flock_proto::ListeningSet`), applied
//! to a host as a whole.
//!
//! A sensor hears sender `j`'s message of round `s` only if it listened to `j` in round `s`,
//! which it does while `j` was in its radio list at some round of `[s − linger, s]`. So a
//! host `H` may hear `j`'s message of round `s` only if some sensor of `H` had `j` in its radio
//! list within `linger` rounds before `s`: exactly then the gateway of `j`'s host sends it to
//! `H`. Radio range is symmetric (one range, the same distance both ways), so either list of a
//! pair tells: the world's host sees the lists of every other host's sensors, another host
//! those of its own.

use crate::plan::HostIndex;
use flock_proto::AgentId;

/// The hosts that may hear each sender of this host, and since when.
#[derive(Debug, Clone)]
pub struct Border {
    me: HostIndex,
    assignment: Vec<HostIndex>,
    hosts: usize,
    linger: u64,
    /// Per sensor (only this host's are used) and host: the last round the host had the
    /// sensor in a radio list of one of its sensors.
    heard: Vec<Vec<Option<u64>>>,
}

impl Border {
    /// The border of host `me` with `assignment` (the host of each sensor) and the scenario's
    /// `linger` (`radio.port_linger_rounds`).
    pub fn new(me: HostIndex, assignment: &[HostIndex], hosts: usize, linger: u64) -> Self {
        let heard = vec![vec![None; hosts]; assignment.len()];
        Self { me, assignment: assignment.to_vec(), hosts, linger, heard }
    }

    /// Notes the radio list `radio` of sensor `owner`'s observation of `round`.
    pub fn note(&mut self, round: u64, owner: AgentId, radio: &[AgentId]) {
        let host = |id: AgentId| self.assignment.get(id.index()).copied();
        let Some(owner_host) = host(owner) else { return };
        for &other in radio {
            let Some(other_host) = host(other) else { continue };
            if owner_host == self.me && other_host != self.me {
                self.heard[owner.index()][other_host as usize] = Some(round);
            } else if owner_host != self.me && other_host == self.me {
                self.heard[other.index()][owner_host as usize] = Some(round);
            }
        }
    }

    /// Whether host `to` may hear sender `from`'s message of round `sent`.
    pub fn reaches(&self, from: AgentId, sent: u64, to: HostIndex) -> bool {
        let heard = self.heard.get(from.index()).and_then(|h| h.get(to as usize)).copied().flatten();
        heard.is_some_and(|r| sent.saturating_sub(r) <= self.linger)
    }

    /// Whether any other host may hear sender `from`'s message of round `sent` (or of the round
    /// after: a port opened now catches it): the gateway keeps a subscription to it.
    pub fn watched(&self, from: AgentId, sent: u64) -> bool {
        (0..self.hosts as HostIndex).any(|h| h != self.me && self.reaches(from, sent.saturating_sub(1), h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_proto::ListeningSet;
    use proptest::prelude::*;

    proptest! {
        /// Whatever the radio lists (symmetric, as the world makes them), every message a sensor
        /// of another host would count under the listening rule is sent to its host.
        #[test]
        fn a_host_gets_every_message_its_sensors_would_count(
            rounds in proptest::collection::vec(proptest::collection::btree_set((0u32..8, 0u32..8), 0..20), 1..30),
            linger in 0u64..4,
            assignment in proptest::collection::vec(0u16..3, 8),
        ) {
            let n = 8;
            let lists: Vec<Vec<Vec<AgentId>>> = rounds.iter().map(|pairs| {
                let mut lists = vec![Vec::new(); n];
                for &(a, b) in pairs {
                    if a != b {
                        lists[a as usize].push(AgentId(b));
                        lists[b as usize].push(AgentId(a));
                    }
                }
                for l in &mut lists { l.sort(); l.dedup(); }
                lists
            }).collect();
            for me in 0..3u16 {
                let mut border = Border::new(me, &assignment, 3, linger);
                let mut sets = vec![ListeningSet::default(); n];
                for (round, lists_now) in lists.iter().enumerate() {
                    let round = round as u64;
                    for (i, radio) in lists_now.iter().enumerate() {
                        sets[i].update(round, radio, linger);
                    }
                    // Messages of round − 1 count now; the sender's gateway decided on them with
                    // the lists up to round − 1.
                    if let Some(sent) = round.checked_sub(1) {
                        for (i, set) in sets.iter().enumerate() {
                            for j in 0..n {
                                let (from, to, sender) = (assignment[j], assignment[i], AgentId(j as u32));
                                if from == me && to != me && set.hears(sender, sent) {
                                    prop_assert!(border.reaches(sender, sent, to), "round {}: {} → {} not sent", round, j, i);
                                    prop_assert!(border.watched(sender, sent), "round {}: {} not watched", round, j);
                                }
                            }
                        }
                    }
                    // Each gateway sees the lists of its own sensors; the world's host's, all others'.
                    for (i, radio) in lists_now.iter().enumerate() {
                        if (me == 0 && assignment[i] != 0) || (me != 0 && assignment[i] == me) {
                            border.note(round, AgentId(i as u32), radio);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_host_that_never_heard_a_sender_gets_nothing() {
        let mut border = Border::new(1, &[0, 1, 1], 2, 5);
        border.note(3, AgentId(1), &[AgentId(2)]);
        assert!(!border.reaches(AgentId(1), 3, 0), "only hosts whose sensors are in range");
        border.note(4, AgentId(1), &[AgentId(0)]);
        assert!(
            border.reaches(AgentId(1), 4, 0) && border.reaches(AgentId(1), 9, 0) && !border.reaches(AgentId(1), 10, 0)
        );
        assert!(!border.reaches(AgentId(2), 4, 0));
    }
}
