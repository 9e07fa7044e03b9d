//! Which neighbours a sensor listens to, and since when: the rule that makes what a sensor hears
//! the same in both runtimes.
//!
//! A sensor listens to sender `j` from the tick `j` first appears in its radio list, and keeps
//! listening for `linger` ticks after `j` left it (hysteresis: a neighbour at the edge of the
//! radio range does not make the multi-process runtime reopen a port every tick). Over
//! iceoryx2 a port opened during tick `o` may or may not catch `j`'s message of tick `o`
//! (history 0), but always catches those of later ticks, because `j` sends them only after the
//! world has the control of tick `o`, which the sensor sends after opening the port. So a
//! message counts only if it was sent after the port opened, and only from a sender in the
//! current radio list: the in-process bus delivers more, the agent process may catch more, and
//! both are cut down to exactly this.

use crate::AgentId;
use serde::{Deserialize, Serialize};

/// One sender listened to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
struct Port {
    sender: AgentId,
    /// Tick in which listening started.
    opened: u64,
    /// Last tick in which the sender was in the radio list.
    last_in_range: u64,
}

/// The senders a sensor listens to, by increasing id, with what changed in the last update.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct ListeningSet {
    ports: Vec<Port>,
    scratch: Vec<Port>,
    opened: Vec<AgentId>,
    closed: Vec<AgentId>,
    tick: u64,
}

impl ListeningSet {
    /// Brings the set to tick `tick` with `radio` (ids by increasing id): senders new in range
    /// are opened, senders out of range for more than `linger` ticks are closed.
    pub fn update(&mut self, tick: u64, radio: &[AgentId], linger: u64) {
        self.tick = tick;
        self.opened.clear();
        self.closed.clear();
        // Usual case: the same neighbours as last round and none lingering.
        if self.ports.len() == radio.len() && self.ports.iter().zip(radio).all(|(p, &id)| p.sender == id) {
            for port in &mut self.ports {
                port.last_in_range = tick;
            }
            return;
        }
        self.scratch.clear();
        let (mut a, mut b) = (0, 0);
        while a < self.ports.len() || b < radio.len() {
            let held = self.ports.get(a).copied();
            let heard = radio.get(b).copied();
            match (held, heard) {
                (Some(port), Some(id)) if port.sender == id => {
                    self.scratch.push(Port { last_in_range: tick, ..port });
                    a += 1;
                    b += 1;
                }
                (Some(port), Some(id)) if port.sender < id => {
                    self.keep_or_close(port, linger);
                    a += 1;
                }
                (Some(port), None) => {
                    self.keep_or_close(port, linger);
                    a += 1;
                }
                (_, Some(id)) => {
                    self.opened.push(id);
                    self.scratch.push(Port { sender: id, opened: tick, last_in_range: tick });
                    b += 1;
                }
                (None, None) => break,
            }
        }
        std::mem::swap(&mut self.ports, &mut self.scratch);
    }

    fn keep_or_close(&mut self, port: Port, linger: u64) {
        if self.tick.saturating_sub(port.last_in_range) <= linger {
            self.scratch.push(port);
        } else {
            self.closed.push(port.sender);
        }
    }

    /// Whether a message `sender` sent in tick `sent` counts in the current tick: the sender is
    /// in radio range now and was listened to before it sent.
    pub fn hears(&self, sender: AgentId, sent: u64) -> bool {
        match self.ports.binary_search_by_key(&sender, |p| p.sender) {
            Ok(at) => {
                let port = &self.ports[at];
                port.last_in_range == self.tick && port.opened < sent
            }
            Err(_) => false,
        }
    }

    /// Whether a message `sender` sent in tick `sent` will count in the next update's tick, in
    /// which the radio list is `radio` (ids by increasing id): as [`ListeningSet::hears`] will
    /// say after that update (which opens ports only for later messages). A runtime hands its
    /// fault layer only such messages, so both runtimes draw faults over exactly what a
    /// sensor process can receive (a port opened in a round may or may not catch what was
    /// sent in it).
    pub fn will_hear(&self, radio: &[AgentId], sender: AgentId, sent: u64) -> bool {
        radio.binary_search(&sender).is_ok()
            && self.ports.binary_search_by_key(&sender, |p| p.sender).is_ok_and(|at| self.ports[at].opened < sent)
    }

    /// Senders listened to (in range or lingering), by increasing id.
    pub fn senders(&self) -> impl Iterator<Item = AgentId> + '_ {
        self.ports.iter().map(|p| p.sender)
    }

    /// Senders whose port the last update opened, by increasing id.
    pub fn opened(&self) -> &[AgentId] {
        &self.opened
    }

    /// Senders whose port the last update closed, by increasing id.
    pub fn closed(&self) -> &[AgentId] {
        &self.closed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_new_sender_counts_from_the_tick_after_opening() {
        let mut set = ListeningSet::default();
        set.update(5, &[AgentId(2), AgentId(7)], 3);
        assert_eq!(set.opened(), &[AgentId(2), AgentId(7)]);
        assert!(!set.hears(AgentId(2), 4) && !set.hears(AgentId(2), 5), "sent before or while the port opened");
        assert!(set.hears(AgentId(2), 6));
        assert!(!set.hears(AgentId(3), 6), "never in range");
    }

    #[test]
    fn lingering_ports_stay_open_but_do_not_count() {
        let mut set = ListeningSet::default();
        set.update(1, &[AgentId(4)], 2);
        set.update(2, &[], 2);
        assert!(set.closed().is_empty() && !set.hears(AgentId(4), 2), "out of range: kept, not heard");
        set.update(3, &[AgentId(4)], 2);
        assert!(set.opened().is_empty() && set.hears(AgentId(4), 2), "back within the linger: heard at once");
        set.update(6, &[], 2);
        assert_eq!(set.closed(), &[AgentId(4)]);
        set.update(7, &[AgentId(4)], 2);
        assert_eq!(set.opened(), &[AgentId(4)]);
        assert!(!set.hears(AgentId(4), 6));
    }

    proptest! {
        #[test]
        fn ports_follow_the_radio_lists(lists in proptest::collection::vec(proptest::collection::btree_set(0u32..12, 0..8), 1..40), linger in 0u64..5) {
            let mut set = ListeningSet::default();
            let mut open = std::collections::BTreeSet::new();
            for (tick, radio) in lists.iter().enumerate() {
                let radio: Vec<AgentId> = radio.iter().copied().map(AgentId).collect();
                set.update(tick as u64, &radio, linger);
                for id in set.opened() { prop_assert!(open.insert(*id), "opened twice"); }
                for id in set.closed() { prop_assert!(open.remove(id), "closed unopened"); }
                let held: std::collections::BTreeSet<AgentId> = set.senders().collect();
                prop_assert_eq!(&held, &open);
                for id in &radio { prop_assert!(held.contains(id), "every radio neighbour is listened to"); }
                for id in &held {
                    let recent = lists[tick.saturating_sub(linger as usize)..=tick].iter().any(|l| l.contains(&id.0));
                    prop_assert!(recent, "a port closes after the linger");
                }
            }
        }
    }
}
