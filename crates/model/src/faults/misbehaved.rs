//! What a misbehaving sensor process did of its process faults (`[[faults.processes]]`),
//! counted by itself: the other side of what its neighbours and the world rejected.

use serde::{Deserialize, Serialize};

/// What a misbehaving process did, counted by itself (in its `logs/agent-<id>.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Misbehaved {
    /// Samples of random bytes sent on its beacon port.
    pub garbage_samples: u64,
    /// Samples larger than its port allows that iceoryx2 refused to send.
    pub oversized_refused: u64,
    /// Control samples of random bits sent.
    pub garbage_controls: u64,
    /// Messages sent claiming another sender.
    pub forged: u64,
    /// Of those, SGGP protocol messages (the others are beacons).
    pub forged_protocol: u64,
    /// Attempts to publish on the claimed sensor's own beacon service that iceoryx2 refused
    /// (its one publisher slot is that sensor's).
    pub foreign_publisher_refused: u64,
    /// Extra copies of its beacon sent.
    pub flood_beacons: u64,
    /// Extra copies of its control sent.
    pub flood_controls: u64,
    /// Time added to its steps (ms).
    pub slow_ms: u64,
}
