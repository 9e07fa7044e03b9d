//! The beacon subscriptions of one sensor process: opened and closed exactly as the sensor's
//! [`flock_proto::ListeningSet`] says, drained every round through the sensor's
//! [`Admission`], with a record of every change (`logs/agent-<id>.ports.csv`:
//! `tick,change,sender`).

use flock_ipc::{EnvelopeSubscriber, PortError, PortLimits, ServiceNames};
use flock_proto::admission::Admission;
use flock_proto::{AgentId, Envelope, ListeningSet};
use iceoryx2::prelude::*;
use std::collections::BTreeMap;
use std::io::Write;

/// Open beacon subscriptions, by sender.
pub struct NeighbourPorts {
    names: ServiceNames,
    /// The limits of every beacon service of the run (a service opens only with its creator's).
    limits: PortLimits,
    /// Samples a beacon port buffers: the most read from one port in a round.
    ports: BTreeMap<AgentId, EnvelopeSubscriber>,
    /// Envelopes received early (sent in the current round or later), kept for later rounds.
    early: Vec<Envelope>,
    record: Option<std::io::BufWriter<std::fs::File>>,
    admission: Admission,
    /// The most envelopes held early at once.
    held_most: usize,
    opened: u64,
    opening: std::time::Duration,
}

impl NeighbourPorts {
    /// No subscriptions yet, on beacon services of limits `limits` ([`flock_ipc::beacon_limits`]),
    /// admitting messages up to `lead` rounds ahead ([`Admission::new`]); changes are recorded
    /// to `record` if given.
    pub fn new(names: ServiceNames, limits: PortLimits, lead: u64, record: Option<std::fs::File>) -> Self {
        Self {
            names,
            limits,
            ports: BTreeMap::new(),
            early: Vec::new(),
            record: record.map(std::io::BufWriter::new),
            admission: Admission::new(lead),
            held_most: 0,
            opened: 0,
            opening: std::time::Duration::ZERO,
        }
    }

    /// Appends to `inbox` what the senders in `radio` sent from round `oldest` to round
    /// `tick − 1`; keeps what they sent in round `tick` or later (neighbours already a round
    /// ahead) for the next rounds, and drops older envelopes. Only what the [`Admission`]
    /// admits is kept. Lingering ports (senders out of radio range) are not read: nothing from
    /// them counts, and their services overwrite the oldest sample when the small buffer is
    /// full.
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
        for &sender in radio {
            let Some(port) = self.ports.get_mut(&sender) else { continue };
            // At most a buffer's worth a round: a sender that floods its port while this sensor
            // reads it cannot keep it reading.
            for _ in 0..self.limits.buffer {
                let Some((envelope, _)) = port.receive()? else { break };
                if self.admission.admit(sender, &envelope, tick, oldest).is_err() {
                    continue;
                }
                if envelope.sent_round() >= tick {
                    self.early.push(envelope);
                } else if envelope.sent_round() >= oldest {
                    inbox.push(envelope);
                }
            }
            self.admission.undecodable(sender, port.take_decode_errors());
            self.admission.end_round(sender, tick);
        }
        self.held_most = self.held_most.max(self.early.len());
        Ok(())
    }

    /// Opens and closes subscriptions as `listening` changed in round `tick`.
    pub fn apply(&mut self, node: &Node<ipc::Service>, tick: u64, listening: &ListeningSet) -> Result<(), PortError> {
        for &sender in listening.closed() {
            if let Some(mut port) = self.ports.remove(&sender) {
                self.admission.undecodable(sender, port.take_decode_errors());
            }
            self.note(tick, "close", sender);
        }
        let ports = &self.ports;
        self.admission.retain_senders(|id| ports.contains_key(&id));
        for &sender in listening.opened() {
            let started = std::time::Instant::now();
            let name = self.names.beacon(sender);
            let port = EnvelopeSubscriber::create(node, &name, &self.limits).map_err(|e| match e {
                // Outsiders hold slots: raising the limit is not the way out.
                PortError::Taken { .. } => e,
                e => PortError::TooManyListeners {
                    name: name.clone(),
                    listeners: self.limits.max_subscribers,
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

    /// The names of the run's services.
    pub fn names(&self) -> &ServiceNames {
        &self.names
    }

    /// Subscriptions opened so far, and the time spent opening them.
    pub fn opened(&self) -> (u64, std::time::Duration) {
        (self.opened, self.opening)
    }

    /// Subscriptions open now.
    pub fn open_count(&self) -> usize {
        self.ports.len()
    }

    /// What the sensor admitted and rejected so far (the decode errors of ports still open
    /// that were not read since are counted at the next read or close).
    pub fn admission(&self) -> &Admission {
        &self.admission
    }

    /// The most envelopes held early at once: at most
    /// [`flock_proto::admission::held_per_sender`] of the lead per open port.
    pub fn held_most(&self) -> usize {
        self.held_most
    }

    /// Writes the record out.
    pub fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.record {
            Some(record) => record.flush(),
            None => Ok(()),
        }
    }
}
