//! The subscriptions a gateway holds to its own host's senders: exactly those another host may
//! hear ([`Border::watched`]), opened before the gateway relays the observation that made one
//! needed, and what they carried, with each envelope's round and kind.

use crate::border::Border;
use crate::GatewayError;
use flock_ipc::{EnvelopeSubscriber, PortLimits, ServiceNames};
use flock_proto::{codec, AgentId, Envelope, MessageKind};
use iceoryx2::prelude::*;
use std::collections::BTreeMap;

/// An envelope of this host's sensor on its way out: sender, round sent, kind, bytes.
pub type Outgoing = (AgentId, u64, MessageKind, Vec<u8>);

/// The watched senders of one host.
pub struct Watched {
    ports: BTreeMap<AgentId, EnvelopeSubscriber>,
    names: ServiceNames,
    limits: PortLimits,
}

impl Watched {
    /// None yet; ports of the beacon services `names` names, with `limits`.
    pub fn new(names: ServiceNames, limits: PortLimits) -> Self {
        Self { ports: BTreeMap::new(), names, limits }
    }

    /// Opens (on `node`) the subscriptions of the senders `own` another host may hear from
    /// round `round` on, and closes the others.
    pub fn follow(
        &mut self,
        node: &Node<ipc::Service>,
        border: &Border,
        own: impl Iterator<Item = AgentId>,
        round: u64,
    ) -> Result<(), GatewayError> {
        for id in own {
            match (border.watched(id, round), self.ports.contains_key(&id)) {
                (true, false) => {
                    let port = EnvelopeSubscriber::create(node, &self.names.beacon(id), &self.limits)?;
                    self.ports.insert(id, port);
                }
                (false, true) => {
                    self.ports.remove(&id);
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Appends what sender `id`'s port carried since the last read to `out`, in arrival order
    /// (bytes that are no envelope are dropped); nothing if it is not watched.
    pub fn drain(&mut self, id: AgentId, out: &mut Vec<Outgoing>) -> Result<(), GatewayError> {
        let Some(port) = self.ports.get_mut(&id) else { return Ok(()) };
        while let Some(sample) = port.receive_bytes(|b| (b.to_vec(), codec::decode::<Envelope>(b).ok()))? {
            if let (bytes, Some(envelope)) = sample {
                out.push((id, envelope.sent_round(), envelope.kind(), bytes));
            }
        }
        Ok(())
    }

    /// Appends what every watched port carried since the last read, by sender.
    pub fn drain_all(&mut self, out: &mut Vec<Outgoing>) -> Result<(), GatewayError> {
        let senders: Vec<AgentId> = self.ports.keys().copied().collect();
        for id in senders {
            self.drain(id, out)?;
        }
        Ok(())
    }
}
