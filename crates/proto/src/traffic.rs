//! Traffic counters: how many messages of each kind a sensor sent, and what a runtime carried
//! (messages and bytes per kind: the world's observations, the sensors' envelopes, their
//! controls).

use serde::{Deserialize, Serialize};

/// The categories of messages: world to sensor, sensor to sensor (each envelope body), sensor
/// to world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MessageKind {
    /// The world's observation of one sensor.
    Observation,
    /// The per-round state broadcast between sensors.
    Beacon,
    /// A sensor's control to the world.
    Control,
    /// SGGP: a son's count to its father.
    Count,
    /// SGGP: a father's growth message to its sons.
    Grow,
    /// SGGP: a son's report that the growth below it finished.
    Grown,
}

impl MessageKind {
    /// Every kind, in a fixed order (for tables and CSV columns).
    pub const ALL: [MessageKind; 6] = [
        MessageKind::Observation,
        MessageKind::Beacon,
        MessageKind::Control,
        MessageKind::Count,
        MessageKind::Grow,
        MessageKind::Grown,
    ];

    /// The kinds of the SGGP protocol's messages.
    pub const PROTOCOL: [MessageKind; 3] = [MessageKind::Count, MessageKind::Grow, MessageKind::Grown];

    /// Stable name used in output files.
    pub fn name(self) -> &'static str {
        match self {
            MessageKind::Observation => "observation",
            MessageKind::Beacon => "beacon",
            MessageKind::Control => "control",
            MessageKind::Count => "count",
            MessageKind::Grow => "grow",
            MessageKind::Grown => "grown",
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

    /// Counts `messages` messages of `kind` of `bytes` bytes in all.
    pub fn record_many(&mut self, kind: MessageKind, messages: u64, bytes: u64) {
        self.messages[kind.index()] += messages;
        self.bytes[kind.index()] += bytes;
    }

    /// Adds everything `other` counted.
    pub fn add(&mut self, other: &TrafficTally) {
        for k in 0..MessageKind::ALL.len() {
            self.messages[k] += other.messages[k];
            self.bytes[k] += other.bytes[k];
        }
    }

    /// Messages of every kind.
    pub fn messages_total(&self) -> u64 {
        self.messages.iter().sum()
    }

    /// Messages of the SGGP protocol (all its kinds).
    pub fn protocol_messages(&self) -> u64 {
        MessageKind::PROTOCOL.iter().map(|&k| self.messages(k)).sum()
    }

    /// Bytes of the SGGP protocol's messages.
    pub fn protocol_bytes(&self) -> u64 {
        MessageKind::PROTOCOL.iter().map(|&k| self.bytes(k)).sum()
    }
}
