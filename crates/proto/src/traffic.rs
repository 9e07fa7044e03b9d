//! Traffic counters: how many messages of each kind a sensor sent. The runtimes add the bytes
//! they carried and the observation and control traffic of their own.

use serde::{Deserialize, Serialize};

/// The categories of sensor-to-sensor messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MessageKind {
    /// The per-round state broadcast.
    Beacon,
}

impl MessageKind {
    /// Every kind, in a fixed order (for tables and CSV columns).
    pub const ALL: [MessageKind; 1] = [MessageKind::Beacon];

    /// Stable name used in output files.
    pub fn name(self) -> &'static str {
        match self {
            MessageKind::Beacon => "beacon",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// Messages sent, per kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TrafficCounters {
    sent: [u64; MessageKind::ALL.len()],
}

impl TrafficCounters {
    /// Counts one message of `kind`.
    pub fn record(&mut self, kind: MessageKind) {
        self.sent[kind.index()] += 1;
    }

    /// Messages of `kind` sent so far.
    pub fn sent(&self, kind: MessageKind) -> u64 {
        self.sent[kind.index()]
    }
}

/// Messages and their bytes on the wire (version byte included, see [`crate::codec`]), per
/// kind: what a runtime carried.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TrafficTally {
    messages: [u64; MessageKind::ALL.len()],
    bytes: [u64; MessageKind::ALL.len()],
}

impl TrafficTally {
    /// Counts one message of `kind` of `bytes` bytes.
    pub fn record(&mut self, kind: MessageKind, bytes: usize) {
        self.messages[kind.index()] += 1;
        self.bytes[kind.index()] += bytes as u64;
    }

    /// Messages of `kind`.
    pub fn messages(&self, kind: MessageKind) -> u64 {
        self.messages[kind.index()]
    }

    /// Bytes of the messages of `kind`.
    pub fn bytes(&self, kind: MessageKind) -> u64 {
        self.bytes[kind.index()]
    }
}
