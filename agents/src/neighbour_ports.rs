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
    sensors: usize,
    ports: BTreeMap<AgentId, EnvelopeSubscriber>,
    /// Envelopes received early (sent in the current round or later), kept for later rounds.
    early: Vec<Envelope>,
    record: Option<std::io::BufWriter<std::fs::File>>,
    decode_errors: u64,
}

impl NeighbourPorts {
    /// No subscriptions yet; changes are recorded to `record` if given.
    pub fn new(names: ServiceNames, sensors: usize, record: Option<std::fs::File>) -> Self {
        Self {
            names,
            sensors,
            ports: BTreeMap::new(),
            early: Vec::new(),
            record: record.map(std::io::BufWriter::new),
            decode_errors: 0,
        }
    }

    /// Appends to `inbox` every envelope received that was sent before round `tick`; keeps the
    /// others (from neighbours already in round `tick`) for the next rounds.
    pub fn collect(&mut self, tick: u64, inbox: &mut Vec<Envelope>) -> Result<(), PortError> {
        let mut kept = 0;
        for i in 0..self.early.len() {
            let envelope = self.early[i];
            if envelope.sent_round() < tick {
                inbox.push(envelope);
            } else {
                self.early[kept] = envelope;
                kept += 1;
            }
        }
        self.early.truncate(kept);
        for port in self.ports.values_mut() {
            while let Some((envelope, _)) = port.receive()? {
                if envelope.sent_round() < tick {
                    inbox.push(envelope);
                } else {
                    self.early.push(envelope);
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
            let port = EnvelopeSubscriber::create(node, &self.names.beacon(sender), &beacon_limits(self.sensors))?;
            self.ports.insert(sender, port);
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
