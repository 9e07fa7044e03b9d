//! Ports that carry variable-size messages (envelopes, observations) over iceoryx2
//! publish-subscribe services of bytes, one sample per message, encoded by
//! [`flock_proto::codec`]. Malformed samples are counted and dropped.

use flock_proto::codec::{self, WireMessage};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::marker::PhantomData;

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
    /// Largest message a publisher sends, in bytes on the wire. The publisher's shared memory
    /// is sized for it once (a resizable segment would cost every port about 290 KB of private
    /// memory for its bookkeeping, measured here).
    pub max_message_bytes: usize,
}

/// iceoryx2's own error, kept as the source of a [`PortError`].
pub type Iceoryx2Error = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Why a port could not be made or used. iceoryx2's error is the source (`{:#}` prints it).
#[derive(Debug, thiserror::Error)]
pub enum PortError {
    /// The service name is not valid for iceoryx2.
    #[error("service name `{name}`")]
    Name {
        /// The name.
        name: String,
        /// iceoryx2's reason.
        #[source]
        source: Iceoryx2Error,
    },
    /// The process's node could not be created.
    #[error("creating the node `{name}`")]
    Node {
        /// The node's name.
        name: String,
        /// iceoryx2's reason.
        #[source]
        source: Iceoryx2Error,
    },
    /// The nodes of a run could not be listed.
    #[error("listing the nodes of run {run}")]
    ListNodes {
        /// The run.
        run: String,
        /// iceoryx2's reason.
        #[source]
        source: Iceoryx2Error,
    },
    /// The service could not be opened or created (for instance other limits than its
    /// creator's).
    #[error("service `{name}`")]
    Service {
        /// The name.
        name: String,
        /// iceoryx2's reason.
        #[source]
        source: Iceoryx2Error,
    },
    /// A publisher or subscriber could not be created.
    #[error("port on `{name}`")]
    Port {
        /// The service.
        name: String,
        /// iceoryx2's reason.
        #[source]
        source: Iceoryx2Error,
    },
    /// Every slot of a kind of port on the service is taken, some of them by processes that
    /// are not the run's (the slot of a service's one publisher is meant for its owner alone).
    #[error("port on `{name}`: its {max} {kind} slot(s) are taken, {} of them by processes outside this run (pids {outsiders:?})", outsiders.len())]
    Taken {
        /// The service.
        name: String,
        /// `publisher`, `subscriber`, `notifier` or `listener`.
        kind: &'static str,
        /// The slots of that kind.
        max: usize,
        /// The pids of the processes holding a slot that are not processes of this run.
        outsiders: Vec<u32>,
    },
    /// Sending or receiving failed.
    #[error("transfer on `{name}`")]
    Transfer {
        /// The service.
        name: String,
        /// iceoryx2's reason.
        #[source]
        source: Iceoryx2Error,
    },
    /// A sensor could not subscribe to a neighbour's beacons: more sensors listen to it than
    /// its service allows.
    #[error("port on `{name}`: more than {listeners} sensors may listen to one sensor; raise --max-listeners")]
    TooManyListeners {
        /// The service.
        name: String,
        /// The subscriber limit of every beacon service.
        listeners: usize,
        /// Why the subscription failed.
        #[source]
        source: Box<PortError>,
    },
}

pub(crate) type Factory = iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [u8], ()>;

/// `name` as an iceoryx2 service name.
pub(crate) fn service_name(name: &str) -> Result<ServiceName, PortError> {
    ServiceName::new(name).map_err(|e| PortError::Name { name: name.to_string(), source: Box::new(e) })
}

/// A [`PortError::Service`] for `name`.
pub(crate) fn service_error(name: &str, e: impl Into<Iceoryx2Error>) -> PortError {
    PortError::Service { name: name.to_string(), source: e.into() }
}

/// A [`PortError::Port`] for `name`.
pub(crate) fn port_error(name: &str, e: impl Into<Iceoryx2Error>) -> PortError {
    PortError::Port { name: name.to_string(), source: e.into() }
}

/// The live pids among `pids` that are not processes of the run launched by `launcher`: a
/// run's processes are its launcher and the launcher's children (a process that died leaves
/// stale ports until they are cleaned up; it is no intruder).
pub(crate) fn outsiders(pids: impl IntoIterator<Item = u32>, launcher: u32) -> Vec<u32> {
    let foreign = |pid: u32| {
        pid != launcher && crate::liveness::parent_of(pid) != Some(launcher) && crate::liveness::process_alive(pid)
    };
    let mut found: Vec<u32> = pids.into_iter().filter(|&pid| foreign(pid)).collect();
    found.sort_unstable();
    found.dedup();
    found
}

/// The pid of the process of node `node`, if iceoryx2 can tell.
pub(crate) fn node_pid(node: &iceoryx2::identifiers::UniqueNodeId) -> Option<u32> {
    node.pid::<ipc::Service>().ok().and_then(|p| u32::try_from(p.value()).ok())
}

/// The pids of the processes attached to a publish-subscribe service as `kind` (`publisher`
/// or `subscriber`).
pub(crate) fn attached<P: std::fmt::Debug + IceoryxSend + ?Sized>(
    service: &iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, P, ()>,
    kind: &str,
) -> Vec<u32> {
    let state = service.dynamic_config();
    let mut pids = Vec::new();
    if kind == "publisher" {
        state.list_publishers(|p| {
            pids.extend(node_pid(&p.node_id));
            CallbackProgression::Continue
        });
    } else {
        state.list_subscribers(|p| {
            pids.extend(node_pid(&p.node_id));
            CallbackProgression::Continue
        });
    }
    pids
}

/// A port of `kind` on service `name` could not be made, and `attached` are the pids holding
/// such ports: [`PortError::Taken`] naming the outsiders among them if there are any, else a
/// [`PortError::Port`] with iceoryx2's reason.
pub(crate) fn refused(
    name: &str,
    kind: &'static str,
    max: usize,
    attached: Vec<u32>,
    e: impl Into<Iceoryx2Error>,
) -> PortError {
    // The process making the port is one of the run's: its parent is the launcher.
    let outsiders = outsiders(attached, std::os::unix::process::parent_id());
    if outsiders.is_empty() {
        port_error(name, e)
    } else {
        PortError::Taken { name: name.to_string(), kind, max, outsiders }
    }
}

/// A [`PortError::Transfer`] for `name`.
pub(crate) fn transfer_error(name: &str, e: impl Into<Iceoryx2Error>) -> PortError {
    PortError::Transfer { name: name.to_string(), source: e.into() }
}

/// Whether a service is made by the caller or may exist already.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Making {
    /// Create it; fail if it exists (the launcher makes every service of a run).
    Create,
    /// Open it, or create it if it does not exist yet (the run's processes, and tests).
    OpenOrCreate,
}

/// The service `name` of bytes with `limits`.
pub(crate) fn open(
    node: &Node<ipc::Service>,
    name: &str,
    limits: &PortLimits,
    making: Making,
) -> Result<Factory, PortError> {
    let builder = node
        .service_builder(&service_name(name)?)
        .publish_subscribe::<[u8]>()
        .max_publishers(limits.max_publishers)
        .max_subscribers(limits.max_subscribers)
        .max_nodes(limits.max_nodes)
        .subscriber_max_buffer_size(limits.buffer)
        .subscriber_max_borrowed_samples(1)
        .history_size(0);
    match making {
        Making::Create => builder.create().map_err(|e| service_error(name, e)),
        Making::OpenOrCreate => builder.open_or_create().map_err(|e| service_error(name, e)),
    }
}

/// Sends messages of type `T` on one service.
#[derive(Debug)]
pub struct MessagePublisher<T: WireMessage> {
    name: String,
    publisher: Publisher<ipc::Service, [u8], ()>,
    buffer: Vec<u8>,
    max: usize,
    kind: PhantomData<fn(&T)>,
}

/// Sends envelopes (beacons, protocol messages).
pub type EnvelopePublisher = MessagePublisher<flock_proto::Envelope>;

/// Sends observations.
pub type ObservationPublisher = MessagePublisher<flock_proto::Observation>;

impl<T: WireMessage> MessagePublisher<T> {
    /// A publisher on service `name`, created with `limits` if it does not exist yet.
    pub fn create(node: &Node<ipc::Service>, name: &str, limits: &PortLimits) -> Result<Self, PortError> {
        let service = open(node, name, limits, Making::OpenOrCreate)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(limits.max_message_bytes)
            .allocation_strategy(AllocationStrategy::Static)
            .create()
            .map_err(|e| {
                let pids = attached(&service, "publisher");
                refused(name, "publisher", limits.max_publishers, pids, e)
            })?;
        let buffer = Vec::with_capacity(limits.max_message_bytes);
        Ok(Self { name: name.to_string(), publisher, buffer, max: limits.max_message_bytes, kind: PhantomData })
    }

    /// Sends `message` to every current subscriber; returns its size on the wire. A message
    /// larger than the port's limit is refused.
    pub fn send(&mut self, message: &T) -> Result<usize, PortError> {
        self.buffer.clear();
        codec::encode(message, &mut self.buffer);
        if self.buffer.len() > self.max {
            let why = format!("a message of {} bytes exceeds the limit of {} bytes", self.buffer.len(), self.max);
            return Err(transfer_error(&self.name, why));
        }
        let sample = self.publisher.loan_slice_uninit(self.buffer.len()).map_err(|e| transfer_error(&self.name, e))?;
        sample.write_from_slice(&self.buffer).send().map_err(|e| transfer_error(&self.name, e))?;
        Ok(self.buffer.len())
    }

    /// Sends `bytes` as they are, whether they are a message or not: what a faulty process
    /// puts on its port (fault injection). iceoryx2 refuses more bytes than the port's shared
    /// memory was sized for ([`PortLimits::max_message_bytes`]): nothing larger can reach a
    /// subscriber.
    pub fn send_bytes(&mut self, bytes: &[u8]) -> Result<usize, PortError> {
        let sample = self.publisher.loan_slice_uninit(bytes.len()).map_err(|e| transfer_error(&self.name, e))?;
        sample.write_from_slice(bytes).send().map_err(|e| transfer_error(&self.name, e))?;
        Ok(bytes.len())
    }
}

/// Receives messages of type `T` from one service.
#[derive(Debug)]
pub struct MessageSubscriber<T: WireMessage> {
    name: String,
    service: Factory,
    subscriber: Subscriber<ipc::Service, [u8], ()>,
    decode_errors: u64,
    /// Decode errors already handed out by [`MessageSubscriber::take_decode_errors`].
    taken: u64,
    kind: PhantomData<fn() -> T>,
}

/// Receives envelopes.
pub type EnvelopeSubscriber = MessageSubscriber<flock_proto::Envelope>;

/// Receives observations.
pub type ObservationSubscriber = MessageSubscriber<flock_proto::Observation>;

impl<T: WireMessage> MessageSubscriber<T> {
    /// A subscriber on service `name`, created with `limits` if it does not exist yet.
    pub fn create(node: &Node<ipc::Service>, name: &str, limits: &PortLimits) -> Result<Self, PortError> {
        let service = open(node, name, limits, Making::OpenOrCreate)?;
        let subscriber = service.subscriber_builder().create().map_err(|e| {
            let pids = attached(&service, "subscriber");
            refused(name, "subscriber", limits.max_subscribers, pids, e)
        })?;
        Ok(Self { name: name.to_string(), service, subscriber, decode_errors: 0, taken: 0, kind: PhantomData })
    }

    /// The next message received, with its size on the wire, or `None` if nothing is waiting.
    /// Samples that do not decode are counted ([`MessageSubscriber::decode_errors`]) and
    /// skipped.
    pub fn receive(&mut self) -> Result<Option<(T, usize)>, PortError> {
        loop {
            let sample = self.subscriber.receive().map_err(|e| transfer_error(&self.name, e))?;
            let Some(sample) = sample else { return Ok(None) };
            match codec::decode::<T>(sample.payload()) {
                Ok(message) => return Ok(Some((message, sample.payload().len()))),
                Err(_) => self.decode_errors += 1,
            }
        }
    }

    /// The next sample's bytes as they arrived, decoded or not, handed to `take`: what a host
    /// gateway relays to another host unchanged. `None` if nothing is waiting.
    pub fn receive_bytes<R>(&mut self, take: impl FnOnce(&[u8]) -> R) -> Result<Option<R>, PortError> {
        let sample = self.subscriber.receive().map_err(|e| transfer_error(&self.name, e))?;
        Ok(sample.map(|sample| take(sample.payload())))
    }

    /// Appends every message received since the last call to `out`, in arrival order; returns
    /// how many.
    pub fn receive_all(&mut self, out: &mut Vec<T>) -> Result<usize, PortError> {
        let mut received = 0;
        while let Some((message, _)) = self.receive()? {
            out.push(message);
            received += 1;
        }
        Ok(received)
    }

    /// Samples dropped because they did not decode.
    pub fn decode_errors(&self) -> u64 {
        self.decode_errors
    }

    /// The decode errors since the last call.
    pub fn take_decode_errors(&mut self) -> u64 {
        let new = self.decode_errors - self.taken;
        self.taken = self.decode_errors;
        new
    }

    /// Whether any publisher is connected to the service: a sensor learns that the world has
    /// declared it dead when its observation service loses its publisher.
    pub fn has_publisher(&self) -> bool {
        self.service.dynamic_config().number_of_publishers() > 0
    }
}
