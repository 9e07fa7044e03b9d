//! The limits of every service of a run, in one place: iceoryx2 refuses to open a service with
//! other limits than its creator's, so every process must derive them from the same numbers.

use crate::message_port::PortLimits;

/// Most subscribers a sensor's beacon service takes (the sensors listening to it at once).
pub const MAX_LISTENERS_PER_BEACON: usize = 32;

/// A sensor's observation service: the world publishes, the sensor subscribes. Four samples
/// buffered (lock-step needs one; under real-time pace the sensor takes the newest).
pub fn observation_limits() -> PortLimits {
    PortLimits { max_publishers: 1, max_subscribers: 1, max_nodes: 2, buffer: 4 }
}

/// A sensor's beacon service in a run of `n` sensors: the sensor publishes, up to
/// `min(n − 1, 32)` neighbours subscribe; two samples buffered (the sensor drains every
/// round, and a neighbour is at most one round ahead). Every send visits each subscriber slot,
/// so the limit is kept small: 1.8 µs per send at 32, 3.3 µs at 64 (measured here).
pub fn beacon_limits(n: usize) -> PortLimits {
    let subscribers = n.saturating_sub(1).clamp(1, MAX_LISTENERS_PER_BEACON);
    PortLimits { max_publishers: 1, max_subscribers: subscribers, max_nodes: subscribers + 1, buffer: 2 }
}
