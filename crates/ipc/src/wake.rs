//! Wake-ups over iceoryx2 event services: the world wakes every sensor once per tick (one
//! notification reaches every listener), each sensor wakes the world when its control is sent
//! (the event id names the sensor).

use crate::limits::LAUNCHER;
use crate::message_port::{node_pid, refused, service_error, service_name, transfer_error, Making, PortError};
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use std::time::Duration;

/// The shape of an event service; every process opening it must use the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EventLimits {
    /// Notifiers.
    pub max_notifiers: usize,
    /// Listeners.
    pub max_listeners: usize,
    /// Nodes.
    pub max_nodes: usize,
    /// Largest event id.
    pub max_event_id: usize,
}

impl EventLimits {
    /// The world's tick event of a run of `n` sensors: one notifier, `n` listeners.
    pub fn tick(n: usize) -> Self {
        Self { max_notifiers: 1, max_listeners: n.max(1), max_nodes: n + 1 + LAUNCHER, max_event_id: 1 }
    }

    /// The sensors' done event of a run of `n` sensors: `n` notifiers, one listener, one id per
    /// sensor.
    pub fn done(n: usize) -> Self {
        Self { max_notifiers: n.max(1), max_listeners: 1, max_nodes: n + 1 + LAUNCHER, max_event_id: n.max(1) }
    }
}

pub(crate) type Factory = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;

/// The event service `name` with `limits`.
pub(crate) fn open(
    node: &Node<ipc::Service>,
    name: &str,
    limits: &EventLimits,
    making: Making,
) -> Result<Factory, PortError> {
    let builder = node
        .service_builder(&service_name(name)?)
        .event()
        .max_notifiers(limits.max_notifiers)
        .max_listeners(limits.max_listeners)
        .max_nodes(limits.max_nodes)
        .event_id_max_value(limits.max_event_id);
    match making {
        Making::Create => builder.create().map_err(|e| service_error(name, e)),
        Making::OpenOrCreate => builder.open_or_create().map_err(|e| service_error(name, e)),
    }
}

/// The pids of the processes attached to an event service as `kind` (`notifier` or
/// `listener`).
pub(crate) fn attached(service: &Factory, kind: &str) -> Vec<u32> {
    let mut pids = Vec::new();
    let state = service.dynamic_config();
    if kind == "notifier" {
        state.list_notifiers(|p| {
            pids.extend(node_pid(&p.node_id));
            CallbackProgression::Continue
        });
    } else {
        state.list_listeners(|p| {
            pids.extend(node_pid(&p.node_id));
            CallbackProgression::Continue
        });
    }
    pids
}

/// Sends wake-ups.
#[derive(Debug)]
pub struct WakeNotifier {
    name: String,
    notifier: Notifier<ipc::Service>,
}

impl WakeNotifier {
    /// A notifier on event service `name`.
    pub fn create(node: &Node<ipc::Service>, name: &str, limits: &EventLimits) -> Result<Self, PortError> {
        let service = open(node, name, limits, Making::OpenOrCreate)?;
        let notifier = service
            .notifier_builder()
            .create()
            .map_err(|e| refused(name, "notifier", limits.max_notifiers, attached(&service, "notifier"), e))?;
        Ok(Self { name: name.to_string(), notifier })
    }

    /// Wakes every listener with event `id`.
    pub fn notify(&self, id: usize) -> Result<(), PortError> {
        self.notifier
            .notify_with_custom_event_id(EventId::new(id))
            .map(|_| ())
            .map_err(|e| transfer_error(&self.name, e))
    }
}

/// Receives wake-ups.
#[derive(Debug)]
pub struct WakeListener {
    name: String,
    listener: Listener<ipc::Service>,
}

/// The shortest timeout [`WakeListener::wait`] blocks for.
pub const SHORTEST_BLOCK: Duration = Duration::from_millis(1);

impl WakeListener {
    /// A listener on event service `name`.
    pub fn create(node: &Node<ipc::Service>, name: &str, limits: &EventLimits) -> Result<Self, PortError> {
        let service = open(node, name, limits, Making::OpenOrCreate)?;
        let listener = service
            .listener_builder()
            .create()
            .map_err(|e| refused(name, "listener", limits.max_listeners, attached(&service, "listener"), e))?;
        Ok(Self { name: name.to_string(), listener })
    }

    /// Blocks up to `timeout` for wake-ups; calls `woken(id)` for each id that fired (pending
    /// ones included) and returns how many fired. A wait interrupted by a signal (the process
    /// was stopped and continued, say: a socket wait with a timeout then fails with EINTR even
    /// without a handler) returns as if it had timed out: the caller polls and waits again.
    /// A timeout shorter than [`SHORTEST_BLOCK`] does not block: the socket's timeout is kept
    /// in whole microseconds, and one of zero blocks forever (a world whose deadline came due
    /// between its check and its wait would wait for a stopped sensor that never wakes it).
    pub fn wait(&self, timeout: Duration, mut woken: impl FnMut(usize)) -> Result<u64, PortError> {
        let waited = if timeout < SHORTEST_BLOCK {
            self.listener.try_wait(|a| woken(a.id.as_value()))
        } else {
            self.listener.timed_wait(|a| woken(a.id.as_value()), timeout)
        };
        match waited {
            Ok(fired) => Ok(fired),
            Err(ListenerWaitError::InterruptSignal) => Ok(0),
            Err(e) => Err(transfer_error(&self.name, e)),
        }
    }
}
