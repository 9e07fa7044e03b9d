//! Ports that carry envelopes over iceoryx2 publish-subscribe services of bytes, one sample
//! per envelope, encoded by [`flock_proto::codec`]. Malformed samples are counted and dropped.

use flock_proto::{codec, Envelope};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

/// The limits of one service. Every process that opens the service must use the same values
/// as its creator, so they are fixed here rather than chosen at each call site.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PortLimits {
    /// Publishers on the service.
    pub max_publishers: usize,
    /// Subscribers on the service.
    pub max_subscribers: usize,
    /// Nodes that may open the service.
    pub max_nodes: usize,
    /// Samples a subscriber buffers before the oldest is dropped.
    pub buffer: usize,
}

/// Why a port could not be made or used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PortError {
    /// The service name is not valid for iceoryx2.
    #[error("service name `{name}`: {message}")]
    Name {
        /// The name.
        name: String,
        /// iceoryx2's reason.
        message: String,
    },
    /// The service could not be opened or created (for instance other limits than its
    /// creator's).
    #[error("service `{name}`: {message}")]
    Service {
        /// The name.
        name: String,
        /// iceoryx2's reason.
        message: String,
    },
    /// A publisher or subscriber could not be created.
    #[error("port on `{name}`: {message}")]
    Port {
        /// The service.
        name: String,
        /// iceoryx2's reason.
        message: String,
    },
    /// Sending or receiving failed.
    #[error("transfer on `{name}`: {message}")]
    Transfer {
        /// The service.
        name: String,
        /// iceoryx2's reason.
        message: String,
    },
}

type Factory = iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [u8], ()>;

fn open(node: &Node<ipc::Service>, name: &str, limits: &PortLimits) -> Result<Factory, PortError> {
    let service_name =
        ServiceName::new(name).map_err(|e| PortError::Name { name: name.to_string(), message: format!("{e:?}") })?;
    node.service_builder(&service_name)
        .publish_subscribe::<[u8]>()
        .max_publishers(limits.max_publishers)
        .max_subscribers(limits.max_subscribers)
        .max_nodes(limits.max_nodes)
        .subscriber_max_buffer_size(limits.buffer)
        .history_size(0)
        .open_or_create()
        .map_err(|e| PortError::Service { name: name.to_string(), message: format!("{e:?}") })
}

/// Sends envelopes on one service.
#[derive(Debug)]
pub struct EnvelopePublisher {
    name: String,
    publisher: Publisher<ipc::Service, [u8], ()>,
    buffer: Vec<u8>,
}

impl EnvelopePublisher {
    /// A publisher on service `name`, created with `limits` if it does not exist yet.
    pub fn create(node: &Node<ipc::Service>, name: &str, limits: &PortLimits) -> Result<Self, PortError> {
        let publisher = open(node, name, limits)?
            .publisher_builder()
            .initial_max_slice_len(128)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| PortError::Port { name: name.to_string(), message: format!("{e:?}") })?;
        Ok(Self { name: name.to_string(), publisher, buffer: Vec::with_capacity(128) })
    }

    /// Sends `envelope` to every current subscriber; returns its size on the wire.
    pub fn send(&mut self, envelope: &Envelope) -> Result<usize, PortError> {
        self.buffer.clear();
        codec::encode(envelope, &mut self.buffer);
        let fail = |e: &dyn std::fmt::Debug| PortError::Transfer { name: self.name.clone(), message: format!("{e:?}") };
        let sample = self.publisher.loan_slice_uninit(self.buffer.len()).map_err(|e| fail(&e))?;
        sample.write_from_slice(&self.buffer).send().map_err(|e| fail(&e))?;
        Ok(self.buffer.len())
    }
}

/// Receives envelopes from one service.
#[derive(Debug)]
pub struct EnvelopeSubscriber {
    name: String,
    subscriber: Subscriber<ipc::Service, [u8], ()>,
    decode_errors: u64,
}

impl EnvelopeSubscriber {
    /// A subscriber on service `name`, created with `limits` if it does not exist yet.
    pub fn create(node: &Node<ipc::Service>, name: &str, limits: &PortLimits) -> Result<Self, PortError> {
        let subscriber = open(node, name, limits)?
            .subscriber_builder()
            .create()
            .map_err(|e| PortError::Port { name: name.to_string(), message: format!("{e:?}") })?;
        Ok(Self { name: name.to_string(), subscriber, decode_errors: 0 })
    }

    /// Appends every envelope received since the last call to `out`, in arrival order.
    /// Samples that do not decode are counted ([`EnvelopeSubscriber::decode_errors`]) and
    /// dropped.
    pub fn receive_all(&mut self, out: &mut Vec<Envelope>) -> Result<usize, PortError> {
        let mut received = 0;
        loop {
            let sample = self
                .subscriber
                .receive()
                .map_err(|e| PortError::Transfer { name: self.name.clone(), message: format!("{e:?}") })?;
            let Some(sample) = sample else { return Ok(received) };
            match codec::decode::<Envelope>(sample.payload()) {
                Ok(envelope) => {
                    out.push(envelope);
                    received += 1;
                }
                Err(_) => self.decode_errors += 1,
            }
        }
    }

    /// Samples dropped because they did not decode.
    pub fn decode_errors(&self) -> u64 {
        self.decode_errors
    }
}
