//! The beacon subscriptions of one sensor process: opened and closed exactly as the sensor's
//! [`flock_proto::ListeningSet`] says, drained every round, with a record of every change
//! (`logs/agent-<id>.ports.csv`: `tick,change,sender`).

use flock_ipc::{beacon_limits, EnvelopeSubscriber, PortError, ServiceNames};
use flock_proto::{AgentId, Envelope, ListeningSet};
use iceoryx2::prelude::*;
use std::collections::BTreeMap;
use std::io::Write;

/// Open beacon subscriptions, by sender.
pub struct NeighbourPorts {
    names: ServiceNames,
    listeners: usize,
    ports: BTreeMap<AgentId, EnvelopeSubscriber>,
    /// Envelopes received early (sent in the current round or later), kept for later rounds.
    early: Vec<Envelope>,
    record: Option<std::io::BufWriter<std::fs::File>>,
    decode_errors: u64,
    opened: u64,
    opening: std::time::Duration,
}

impl NeighbourPorts {
    /// No subscriptions yet, on beacon services of at most `listeners` subscribers; changes are
    /// recorded to `record` if given.
    pub fn new(names: ServiceNames, listeners: usize, record: Option<std::fs::File>) -> Self {
        Self {
            names,
            listeners,
            ports: BTreeMap::new(),
            early: Vec::new(),
            record: record.map(std::io::BufWriter::new),
            decode_errors: 0,
            opened: 0,
            opening: std::time::Duration::ZERO,
        }
    }

    /// Appends to `inbox` what the senders in `radio` sent from round `oldest` to round
    /// `tick − 1`; keeps what they sent in round `tick` or later (neighbours already a round
    /// ahead) for the next rounds, and drops older envelopes. Lingering ports (senders out of
    /// radio range) are not read: nothing from them counts, and their services overwrite the
    /// oldest sample when the small buffer is full.
    pub fn collect(
        &mut self,
        tick: u64,
        oldest: u64,
        radio: &[AgentId],
        inbox: &mut Vec<Envelope>,
    ) -> Result<(), PortError> {
        for envelope in std::mem::take(&mut self.early) {
            if envelope.sent_round() >= tick {
                self.early.push(envelope);
            } else if envelope.sent_round() >= oldest {
                inbox.push(envelope);
            }
        }
        for sender in radio {
            let Some(port) = self.ports.get_mut(sender) else { continue };
            while let Some((envelope, _)) = port.receive()? {
                if envelope.sent_round() >= tick {
                    self.early.push(envelope);
                } else if envelope.sent_round() >= oldest {
                    inbox.push(envelope);
                }
            }
        }
        Ok(())
    }

    /// Opens and closes subscriptions as `listening` changed in round `tick`.
    pub fn apply(&mut self, node: &Node<ipc::Service>, tick: u64, listening: &ListeningSet) -> Result<(), PortError> {
        for &sender in listening.closed() {
            if let Some(port) = self.ports.remove(&sender) {
                self.decode_errors += port.decode_errors();
            }
            self.note(tick, "close", sender);
        }
        for &sender in listening.opened() {
            let started = std::time::Instant::now();
            let name = self.names.beacon(sender);
            let port =
                EnvelopeSubscriber::create(node, &name, &beacon_limits(self.listeners)).map_err(|e| match e {
                    // Outsiders hold slots: raising the limit is not the way out.
                    PortError::Taken { .. } => e,
                    e => PortError::TooManyListeners {
                        name: name.clone(),
                        listeners: self.listeners,
                        source: Box::new(e),
                    },
                })?;
            self.ports.insert(sender, port);
            self.opening += started.elapsed();
            self.opened += 1;
            self.note(tick, "open", sender);
        }
        Ok(())
    }

    fn note(&mut self, tick: u64, change: &str, sender: AgentId) {
        if let Some(record) = &mut self.record {
            // The record is a diagnostic; a full disk must not stop the sensor.
            let _ = writeln!(record, "{tick},{change},{sender}");
        }
    }

    /// Subscriptions opened so far, and the time spent opening them.
    pub fn opened(&self) -> (u64, std::time::Duration) {
        (self.opened, self.opening)
    }

    /// Subscriptions open now.
    pub fn open_count(&self) -> usize {
        self.ports.len()
    }

    /// Samples dropped because they did not decode, over all subscriptions so far.
    pub fn decode_errors(&self) -> u64 {
        self.decode_errors + self.ports.values().map(|p| p.decode_errors()).sum::<u64>()
    }

    /// Writes the record out.
    pub fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.record {
            Some(record) => record.flush(),
            None => Ok(()),
        }
    }
}
