//! What crossed host borders in a run: messages and bytes by kind and host pair, counted by the
//! sending host's gateway, once per receiving host (a beacon heard by three sensors of another
//! host crosses once). Bytes are the messages' own bytes, as `traffic.csv` counts them; what
//! zenoh's frames added on top is counted apart.

use crate::plan::HostIndex;
use flock_proto::MessageKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Messages and bytes of one kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Count {
    /// Messages.
    pub messages: u64,
    /// Their bytes.
    pub bytes: u64,
}

/// The crossings one gateway sent (as JSON and in frames: a list of [`Line`]s).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(into = "Vec<Line>", from = "Vec<Line>")]
pub struct Crossings {
    /// By (from host, to host, kind name).
    pub messages: BTreeMap<(HostIndex, HostIndex, String), Count>,
    /// Frames sent, by (from, to), and their bytes (frame headers included).
    pub frames: BTreeMap<(HostIndex, HostIndex), Count>,
}

/// One host pair's count of one kind of message (`kind` "frame": the frames themselves).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Line {
    /// The sending host.
    pub from: HostIndex,
    /// The receiving host.
    pub to: HostIndex,
    /// The kind.
    pub kind: String,
    /// Messages and bytes.
    pub count: Count,
}

/// The kind of the lines that count frames.
pub const FRAME: &str = "frame";

impl From<Crossings> for Vec<Line> {
    fn from(c: Crossings) -> Self {
        let messages = (c.messages.into_iter()).map(|((from, to, kind), count)| Line { from, to, kind, count });
        let frames = (c.frames.into_iter()).map(|((from, to), count)| Line { from, to, kind: FRAME.into(), count });
        messages.chain(frames).collect()
    }
}

impl From<Vec<Line>> for Crossings {
    fn from(lines: Vec<Line>) -> Self {
        let mut c = Crossings::default();
        for line in lines {
            let slot = match line.kind.as_str() {
                FRAME => c.frames.entry((line.from, line.to)).or_default(),
                _ => c.messages.entry((line.from, line.to, line.kind)).or_default(),
            };
            slot.messages += line.count.messages;
            slot.bytes += line.count.bytes;
        }
        c
    }
}

impl Crossings {
    /// A message of `kind` of `bytes` bytes from host `from` to host `to`.
    pub fn message(&mut self, from: HostIndex, to: HostIndex, kind: MessageKind, bytes: usize) {
        let count = self.messages.entry((from, to, kind.name().to_string())).or_default();
        count.messages += 1;
        count.bytes += bytes as u64;
    }

    /// A frame of `bytes` bytes from `from` to `to`.
    pub fn frame(&mut self, from: HostIndex, to: HostIndex, bytes: usize) {
        let count = self.frames.entry((from, to)).or_default();
        count.messages += 1;
        count.bytes += bytes as u64;
    }

    /// Adds what `other` counted.
    pub fn add(&mut self, other: &Crossings) {
        for (key, c) in &other.messages {
            let count = self.messages.entry(key.clone()).or_default();
            count.messages += c.messages;
            count.bytes += c.bytes;
        }
        for (key, c) in &other.frames {
            let count = self.frames.entry(*key).or_default();
            count.messages += c.messages;
            count.bytes += c.bytes;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossings_read_back_from_json() {
        let mut c = Crossings::default();
        c.message(1, 0, MessageKind::Control, 120);
        c.message(1, 0, MessageKind::Control, 120);
        c.message(0, 2, MessageKind::Beacon, 95);
        c.frame(1, 0, 400);
        let text = serde_json::to_string(&c).expect("serializes");
        let back: Crossings = serde_json::from_str(&text).expect("reads back");
        assert_eq!(back, c);
        assert_eq!(back.messages[&(1, 0, "control".to_string())], Count { messages: 2, bytes: 240 });
    }
}
