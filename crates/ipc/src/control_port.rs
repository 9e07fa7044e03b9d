//! Controls from a sensor to the world: a fixed-size `#[repr(C)]` sample sent zero-copy.

use crate::message_port::{attached, refused, service_error, service_name, transfer_error, Making, PortError};
use flock_proto::sggp::{Phase, SessionId, TargetSet};
use flock_proto::{codec, AgentId, Control, MessageKind, SggpStatus, TargetId, TrafficTally};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

/// The tick a sensor puts in its greeting: "my ports are open, start when you have everyone".
pub const HELLO_TICK: u64 = u64::MAX;

/// One sensor's control of one tick as it travels: the control, the tick it answers, and what
/// the sensor sent in that round besides (the world cannot see beacons; it records them from
/// here in `traffic.csv`).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize)]
#[repr(C)]
pub struct ControlSample {
    /// The tick of the observation this control answers ([`HELLO_TICK`] for the greeting).
    pub tick: u64,
    /// The sender ([`AgentId`]).
    pub id: u32,
    /// The target the sensor's group tracks ([`TargetId`]).
    pub group: u32,
    /// `u_i`.
    pub u: [f64; 2],
    /// The spacing the sensor wants.
    pub desired_distance: f64,
    /// Its active range.
    pub active_range: f64,
    /// Its SGGP state.
    pub sggp: StatusSample,
    /// Messages and bytes the sensor sent this round, by [`MessageKind::ALL`] index.
    pub sent: [[u32; 2]; MessageKind::ALL.len()],
    /// What the scenario's message faults did to the sensor's inbox this round: lost, extra
    /// copies, copies held back, cut by a partition. Instrumentation of the simulated radio,
    /// not part of the control a real sensor sends: not counted in its bytes
    /// ([`codec::CONTROL_WIRE_BYTES`]).
    pub faults: InboxFaultSample,
}

/// One round's message fault counts of one inbox ([`ControlSample::faults`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, serde::Serialize, serde::Deserialize)]
#[repr(C)]
pub struct InboxFaultSample {
    /// Messages lost.
    pub lost: u32,
    /// Extra copies.
    pub duplicated: u32,
    /// Copies held back a round or more.
    pub delayed: u32,
    /// Messages cut by a partition.
    pub partitioned: u32,
}

/// [`SggpStatus`] as plain fixed-size data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, serde::Serialize, serde::Deserialize)]
#[repr(C)]
pub struct StatusSample {
    /// The session's epoch.
    pub epoch: u64,
    /// The targets tracked before its change ([`flock_proto::sggp::TargetSet`]).
    pub before: u64,
    /// Its donor group.
    pub donor: u32,
    /// Its receiver group.
    pub receiver: u32,
    /// Its part.
    pub part: u16,
    /// The attempt.
    pub attempt: u16,
    /// Its change's step within the epoch.
    pub step: u16,
    /// The phase (0 electing, 1 growing, 2 done).
    pub phase: u8,
    /// Bit 0: in a session; bit 1: the seed of this attempt; bit 2: settled (the sensor's
    /// protocol can do nothing more unless a target appears or vanishes, and it holds no
    /// delayed protocol message back: [`ControlSample::settled`]).
    pub flags: u8,
}

impl StatusSample {
    fn new(status: &SggpStatus, settled: bool) -> Self {
        let s = status.session.unwrap_or(SessionId {
            epoch: 0,
            step: 0,
            part: 0,
            donor: TargetId(0),
            receiver: TargetId(0),
            before: TargetSet(0),
        });
        let phase = match status.phase {
            Phase::Electing => 0,
            Phase::Growing => 1,
            Phase::Done => 2,
        };
        let flags = u8::from(status.session.is_some()) | (u8::from(status.seed) << 1) | (u8::from(settled) << 2);
        Self {
            epoch: s.epoch,
            before: s.before.0,
            donor: s.donor.0,
            receiver: s.receiver.0,
            part: s.part,
            attempt: status.attempt,
            step: s.step,
            phase,
            flags,
        }
    }

    fn status(&self) -> SggpStatus {
        let session = (self.flags & 1 != 0).then_some(SessionId {
            epoch: self.epoch,
            step: self.step,
            part: self.part,
            donor: TargetId(self.donor),
            receiver: TargetId(self.receiver),
            before: TargetSet(self.before),
        });
        let phase = match self.phase {
            0 => Phase::Electing,
            1 => Phase::Growing,
            _ => Phase::Done,
        };
        SggpStatus { session, attempt: self.attempt, phase, seed: self.flags & 2 != 0 }
    }
}

const _: () = assert!(
    std::mem::size_of::<ControlSample>() == codec::CONTROL_WIRE_BYTES + std::mem::size_of::<InboxFaultSample>()
);

impl ControlSample {
    /// The sample of `control` for `tick` by sensor `id`, with what it sent (`sent` counts
    /// messages and bytes; only envelope kinds are taken from it), what faults did to its
    /// inbox this round, and whether its protocol has settled.
    pub fn new(
        tick: u64,
        id: AgentId,
        control: &Control,
        sent: &TrafficTally,
        faults: InboxFaultSample,
        settled: bool,
    ) -> Self {
        let mut counts = [[0u32; 2]; MessageKind::ALL.len()];
        for (slot, kind) in counts.iter_mut().zip(MessageKind::ALL) {
            *slot = [sent.messages(kind) as u32, sent.bytes(kind) as u32];
        }
        Self {
            tick,
            id: id.0,
            group: control.group.0,
            u: [control.u.x, control.u.y],
            desired_distance: control.desired_distance,
            active_range: control.active_range,
            sggp: StatusSample::new(&control.sggp, settled),
            sent: counts,
            faults,
        }
    }

    /// The greeting of sensor `id`.
    pub fn hello(id: AgentId) -> Self {
        Self::new(HELLO_TICK, id, &Control::default(), &TrafficTally::default(), InboxFaultSample::default(), false)
    }

    /// The control it carries.
    pub fn control(&self) -> Control {
        Control {
            u: flock_core::Vec2::new(self.u[0], self.u[1]),
            desired_distance: self.desired_distance,
            active_range: self.active_range,
            group: TargetId(self.group),
            sggp: self.sggp.status(),
        }
    }

    /// A sample of random bits, each field drawn from `next` (what a faulty process might put
    /// in its control port, and the fuzzing of this fixed-size message).
    pub fn of_random_bits(next: &mut dyn FnMut() -> u64) -> Self {
        let mut f = || f64::from_bits(next());
        let (u, desired_distance, active_range) = ([f(), f()], f(), f());
        let (a, b, c) = (next(), next(), next());
        Self {
            tick: next(),
            id: a as u32,
            group: (a >> 32) as u32,
            u,
            desired_distance,
            active_range,
            sggp: StatusSample {
                epoch: next(),
                before: next(),
                donor: b as u32,
                receiver: (b >> 32) as u32,
                part: c as u16,
                attempt: (c >> 16) as u16,
                step: (c >> 32) as u16,
                phase: (c >> 48) as u8,
                flags: (c >> 56) as u8,
            },
            sent: std::array::from_fn(|_| {
                let w = next();
                [w as u32, (w >> 32) as u32]
            }),
            faults: InboxFaultSample {
                lost: next() as u32,
                duplicated: next() as u32,
                delayed: next() as u32,
                partitioned: next() as u32,
            },
        }
    }

    /// Whether this sample can be sensor `id`'s control: it names `id`, and its numbers are
    /// ones a control law gives (finite, spacings and ranges not negative, accelerations at
    /// most [`MAX_CONTROL`], a known SGGP phase and flags). The world rejects any other
    /// sample: a faulty process must not move the world with NaN or 1e300.
    pub fn check(&self, id: AgentId) -> Result<(), BadControl> {
        if self.id != id.0 {
            return Err(BadControl::OtherSender);
        }
        let magnitude = |x: f64| x.is_finite() && x.abs() <= MAX_CONTROL;
        let sane = self.u.iter().all(|&x| magnitude(x))
            && magnitude(self.desired_distance)
            && magnitude(self.active_range)
            && self.desired_distance >= 0.0
            && self.active_range >= 0.0
            && self.sggp.phase <= 2
            && self.sggp.flags < 8;
        if sane {
            Ok(())
        } else {
            Err(BadControl::Nonsense)
        }
    }

    /// Whether the sensor said its protocol has settled ([`StatusSample::flags`]).
    pub fn settled(&self) -> bool {
        self.sggp.flags & 4 != 0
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

/// Largest acceleration (and spacing, range) in a control the world accepts: far beyond what
/// any control law of a valid scenario gives, and small enough that integrating it stays
/// finite.
pub const MAX_CONTROL: f64 = 1e12;

/// Why the world rejected a control sample ([`ControlSample::check`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BadControl {
    /// It names another sensor than the owner of its port.
    OtherSender,
    /// Its numbers are no control (NaN, infinite, too large, negative ranges, unknown phase).
    Nonsense,
}

pub(crate) type Factory =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, ControlSample, ()>;

/// Sensors that share one control service: sensors `b·CONTROL_BLOCK ..` publish on block `b`'s
/// service, and the world is its one subscriber. Per sensor the world then holds two file
/// descriptors for its controls (the connection and the sensor's segment) instead of five with
/// a service per sensor, which lets one world serve 2 000 sensor processes within the 20 000
/// descriptors a process may hold. Small enough that reading a block, which looks at each of
/// its publishers, stays cheap.
pub const CONTROL_BLOCK: usize = 16;

/// The control block of sensor `id` ([`CONTROL_BLOCK`]).
pub fn control_block(id: AgentId) -> usize {
    id.index() / CONTROL_BLOCK
}

/// The control blocks of a run of `n` sensors.
pub fn control_blocks(n: usize) -> usize {
    n.div_ceil(CONTROL_BLOCK)
}

/// The control service `name` (of one block).
pub(crate) fn open(node: &Node<ipc::Service>, name: &str, making: Making) -> Result<Factory, PortError> {
    let builder = node
        .service_builder(&service_name(name)?)
        .publish_subscribe::<ControlSample>()
        .max_publishers(CONTROL_BLOCK)
        .max_subscribers(1)
        .max_nodes(CONTROL_BLOCK + 1 + crate::limits::LAUNCHER)
        .subscriber_max_buffer_size(CONTROL_BUFFER)
        .subscriber_max_borrowed_samples(1)
        .history_size(0);
    match making {
        Making::Create => builder.create().map_err(|e| service_error(name, e)),
        Making::OpenOrCreate => builder.open_or_create().map_err(|e| service_error(name, e)),
    }
}

/// Samples a control subscriber buffers per sensor (lock-step needs one; a greeting may still
/// wait).
pub const CONTROL_BUFFER: usize = 4;

/// A sensor's end of its block's control service.
#[derive(Debug)]
pub struct ControlPublisher {
    name: String,
    publisher: Publisher<ipc::Service, ControlSample, ()>,
}

impl ControlPublisher {
    /// A publisher on service `name` (the sensor's block, [`crate::ServiceNames::control`]).
    pub fn create(node: &Node<ipc::Service>, name: &str) -> Result<Self, PortError> {
        let service = open(node, name, Making::OpenOrCreate)?;
        let publisher = service
            .publisher_builder()
            .create()
            .map_err(|e| refused(name, "publisher", CONTROL_BLOCK, attached(&service, "publisher"), e))?;
        Ok(Self { name: name.to_string(), publisher })
    }

    /// Sends `sample`.
    pub fn send(&self, sample: ControlSample) -> Result<(), PortError> {
        self.publisher.send_copy(sample).map(|_| ()).map_err(|e| transfer_error(&self.name, e))
    }
}

/// Who sent a control sample, as the world's end of a block knows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlSender {
    /// The port that greeted as this sensor of the block.
    Sensor(AgentId),
    /// A port that has not greeted as a sensor of the block (or greeted as one whose port
    /// greeted first): its samples are no sensor's.
    Unknown,
}

/// The world's end of one block's control service. A sample's port is known from iceoryx2
/// (the sample's origin, which the publisher cannot choose); each port is bound to the
/// sensor it greeted as ([`ControlSample::hello`]), once: a second port greeting as a bound
/// sensor stays [`ControlSender::Unknown`], and only [`ControlSubscriber::forget`] (a sensor about
/// to restart in a fresh process) frees the sensor for a new port.
#[derive(Debug)]
pub struct ControlSubscriber {
    name: String,
    subscriber: Subscriber<ipc::Service, ControlSample, ()>,
    block: usize,
    /// Port (its origin id) and the sensor it greeted as.
    owners: Vec<(u128, AgentId)>,
    /// Samples received from ports bound to no sensor.
    from_unknown_ports: u64,
}

impl ControlSubscriber {
    /// The subscriber of block `block`'s service `name`.
    pub fn create(node: &Node<ipc::Service>, name: &str, block: usize) -> Result<Self, PortError> {
        let service = open(node, name, Making::OpenOrCreate)?;
        let subscriber = service
            .subscriber_builder()
            .create()
            .map_err(|e| refused(name, "subscriber", 1, attached(&service, "subscriber"), e))?;
        let owners = Vec::with_capacity(CONTROL_BLOCK);
        Ok(Self { name: name.to_string(), subscriber, block, owners, from_unknown_ports: 0 })
    }

    /// The next sample waiting, if any, with its sender. A greeting from a port not yet bound
    /// binds it to the sensor it names if that sensor is of this block and has no port yet;
    /// samples of ports bound to no sensor are counted ([`ControlSubscriber::from_unknown_ports`]).
    pub fn receive(&mut self) -> Result<Option<(ControlSender, ControlSample)>, PortError> {
        let Some(sample) = self.subscriber.receive().map_err(|e| transfer_error(&self.name, e))? else {
            return Ok(None);
        };
        let (origin, payload) = (sample.origin().value(), *sample.payload());
        drop(sample);
        if let Some(&(_, id)) = self.owners.iter().find(|(port, _)| *port == origin) {
            return Ok(Some((ControlSender::Sensor(id), payload)));
        }
        let claimed = AgentId(payload.id);
        let free = !self.owners.iter().any(|&(_, id)| id == claimed);
        if payload.tick == HELLO_TICK && control_block(claimed) == self.block && free {
            self.owners.push((origin, claimed));
            return Ok(Some((ControlSender::Sensor(claimed), payload)));
        }
        self.from_unknown_ports += 1;
        Ok(Some((ControlSender::Unknown, payload)))
    }

    /// Samples received so far from ports bound to no sensor.
    pub fn from_unknown_ports(&self) -> u64 {
        self.from_unknown_ports
    }

    /// Unbinds sensor `id`'s port: its next greeting, from whichever port, binds anew.
    pub fn forget(&mut self, id: AgentId) {
        self.owners.retain(|&(_, owner)| owner != id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// A control sample is plain data: whatever bits a process puts in one (the fuzzing of
        /// the fixed-size message), reading it back never panics, and a sample made from a
        /// control reads back as that control.
        #[test]
        fn any_bits_read_back_without_panic(words in proptest::collection::vec(any::<u64>(), 40)) {
            let mut next = words.into_iter();
            let sample = ControlSample::of_random_bits(&mut || next.next().unwrap_or(0));
            let _ = sample.check(AgentId(sample.id));
            let control = sample.control();
            let _ = sample.sent();
            let again =
                ControlSample::new(sample.tick, AgentId(sample.id), &control, &TrafficTally::default(), sample.faults, true);
            prop_assert!(again.settled());
            prop_assert_eq!(again.control().sggp, control.sggp);
            prop_assert_eq!(again.control().group, control.group);
        }

        /// A control a sensor made passes the world's check; the same with another id, or a
        /// NaN or huge acceleration, does not.
        #[test]
        fn the_world_accepts_a_real_control_and_nothing_else(ux in -1e6f64..1e6, id in 0u32..1000) {
            let control = Control { u: flock_core::Vec2::new(ux, -ux), ..Control::default() };
            let sample = ControlSample::new(7, AgentId(id), &control, &TrafficTally::default(), InboxFaultSample::default(), false);
            prop_assert_eq!(sample.check(AgentId(id)), Ok(()));
            prop_assert_eq!(sample.check(AgentId(id + 1)), Err(BadControl::OtherSender));
            for bad in [f64::NAN, f64::INFINITY, 1e300] {
                let mut poisoned = sample;
                poisoned.u[0] = bad;
                prop_assert_eq!(poisoned.check(AgentId(id)), Err(BadControl::Nonsense));
            }
        }
    }
}
