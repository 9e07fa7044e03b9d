//! Controls from a sensor to the world: a fixed-size `#[repr(C)]` sample sent zero-copy.

use crate::message_port::{port_error, service_error, service_name, transfer_error, PortError};
use flock_proto::{codec, AgentId, Control, MessageKind, TrafficTally};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

/// The tick a sensor puts in its greeting: "my ports are open, start when you have everyone".
pub const HELLO_TICK: u64 = u64::MAX;

/// One sensor's control of one tick as it travels: the control, the tick it answers, and what
/// the sensor sent in that round besides (the world cannot see beacons; it records them from
/// here in `traffic.csv`).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct ControlSample {
    /// The tick of the observation this control answers ([`HELLO_TICK`] for the greeting).
    pub tick: u64,
    /// The sender.
    pub id: AgentId,
    /// The target the sensor's group tracks.
    pub group: u32,
    /// `u_i`.
    pub u: [f64; 2],
    /// The spacing the sensor wants.
    pub desired_distance: f64,
    /// Its active range.
    pub active_range: f64,
    /// Messages and bytes the sensor sent this round, by [`MessageKind::ALL`] index.
    pub sent: [[u32; 2]; MessageKind::ALL.len()],
}

const _: () = assert!(std::mem::size_of::<ControlSample>() == codec::CONTROL_WIRE_BYTES);

impl ControlSample {
    /// The sample of `control` for `tick` by sensor `id`, with what it sent (`sent` counts
    /// messages and bytes; only envelope kinds are taken from it).
    pub fn new(tick: u64, id: AgentId, control: &Control, sent: &TrafficTally) -> Self {
        let mut counts = [[0u32; 2]; MessageKind::ALL.len()];
        for (slot, kind) in counts.iter_mut().zip(MessageKind::ALL) {
            *slot = [sent.messages(kind) as u32, sent.bytes(kind) as u32];
        }
        Self {
            tick,
            id,
            group: control.group,
            u: [control.u.x, control.u.y],
            desired_distance: control.desired_distance,
            active_range: control.active_range,
            sent: counts,
        }
    }

    /// The greeting of sensor `id`.
    pub fn hello(id: AgentId) -> Self {
        Self::new(HELLO_TICK, id, &Control::default(), &TrafficTally::default())
    }

    /// The control it carries.
    pub fn control(&self) -> Control {
        Control {
            u: flock_core::Vec2::new(self.u[0], self.u[1]),
            desired_distance: self.desired_distance,
            active_range: self.active_range,
            group: self.group,
        }
    }

    /// What the sensor sent this round, per kind.
    pub fn sent(&self) -> TrafficTally {
        let mut tally = TrafficTally::default();
        for (&[messages, bytes], kind) in self.sent.iter().zip(MessageKind::ALL) {
            tally.record_many(kind, messages as u64, bytes as u64);
        }
        tally
    }
}

type Factory = iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, ControlSample, ()>;

fn open(node: &Node<ipc::Service>, name: &str, buffer: usize) -> Result<Factory, PortError> {
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<ControlSample>()
        .max_publishers(1)
        .max_subscribers(1)
        .max_nodes(2)
        .subscriber_max_buffer_size(buffer)
        .history_size(0)
        .open_or_create()
        .map_err(|e| service_error(name, e))
}

/// Samples a control subscriber buffers (lock-step needs one; a greeting may still wait).
pub const CONTROL_BUFFER: usize = 4;

/// A sensor's end of its control service.
#[derive(Debug)]
pub struct ControlPublisher {
    name: String,
    publisher: Publisher<ipc::Service, ControlSample, ()>,
}

impl ControlPublisher {
    /// The publisher on service `name`.
    pub fn create(node: &Node<ipc::Service>, name: &str) -> Result<Self, PortError> {
        let publisher =
            open(node, name, CONTROL_BUFFER)?.publisher_builder().create().map_err(|e| port_error(name, e))?;
        Ok(Self { name: name.to_string(), publisher })
    }

    /// Sends `sample`.
    pub fn send(&self, sample: ControlSample) -> Result<(), PortError> {
        self.publisher.send_copy(sample).map(|_| ()).map_err(|e| transfer_error(&self.name, e))
    }
}

/// The world's end of one sensor's control service.
#[derive(Debug)]
pub struct ControlSubscriber {
    name: String,
    subscriber: Subscriber<ipc::Service, ControlSample, ()>,
}

impl ControlSubscriber {
    /// The subscriber on service `name`.
    pub fn create(node: &Node<ipc::Service>, name: &str) -> Result<Self, PortError> {
        let subscriber =
            open(node, name, CONTROL_BUFFER)?.subscriber_builder().create().map_err(|e| port_error(name, e))?;
        Ok(Self { name: name.to_string(), subscriber })
    }

    /// The next sample waiting, if any.
    pub fn receive(&self) -> Result<Option<ControlSample>, PortError> {
        let sample = self.subscriber.receive().map_err(|e| transfer_error(&self.name, e))?;
        Ok(sample.map(|s| *s.payload()))
    }
}
