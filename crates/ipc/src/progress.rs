//! How far a multi-process run has come, as the world process tells the launcher: a small
//! file in the run directory that the world replaces (write, then rename) a few times a second
//! and the launcher reads to draw its progress bar and warn when real-time pace is not kept.

use std::path::Path;

/// The file's name in the run directory.
pub const PROGRESS_FILE: &str = "progress.bin";

/// How often the world replaces the file at most.
pub const PROGRESS_EVERY: std::time::Duration = std::time::Duration::from_millis(200);

/// The world's progress after a tick.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RunProgress {
    /// Ticks done (the last tick run, plus one).
    pub ticks: u64,
    /// Ticks the run has in all (`steps + 1`).
    pub total: u64,
    /// Sensors declared dead so far (scheduled crashes included).
    pub deaths: u64,
    /// Controls that missed their tick's deadline so far, over all sensors.
    pub late_controls: u64,
    /// Real-time pace only: how far the last tick ended after its due time (µs; 0 in time or
    /// in lock-step).
    pub behind_us: u64,
}

/// Bytes of the encoded progress: five little-endian `u64`.
const BYTES: usize = 5 * 8;

impl RunProgress {
    /// The fields, in order.
    fn fields(&self) -> [u64; 5] {
        [self.ticks, self.total, self.deaths, self.late_controls, self.behind_us]
    }

    /// Encodes it.
    pub fn to_bytes(&self) -> [u8; BYTES] {
        let mut bytes = [0u8; BYTES];
        for (chunk, value) in bytes.chunks_exact_mut(8).zip(self.fields()) {
            chunk.copy_from_slice(&value.to_le_bytes());
        }
        bytes
    }

    /// Decodes it; `None` unless exactly [`BYTES`] bytes.
    pub fn from_bytes(bytes: &[u8]) -> Option<Self> {
        if bytes.len() != BYTES {
            return None;
        }
        let mut v = bytes.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8])));
        let mut next = || v.next().unwrap_or(0);
        Some(Self { ticks: next(), total: next(), deaths: next(), late_controls: next(), behind_us: next() })
    }

    /// Replaces the progress file of run directory `dir` (a reader never sees half a file).
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let partial = dir.join(format!("{PROGRESS_FILE}.partial"));
        std::fs::write(&partial, self.to_bytes())?;
        std::fs::rename(&partial, dir.join(PROGRESS_FILE))
    }

    /// The progress file of run directory `dir`, if there is one.
    pub fn read(dir: &Path) -> Option<Self> {
        Self::from_bytes(&std::fs::read(dir.join(PROGRESS_FILE)).ok()?)
    }

    /// Removes the progress file of run directory `dir` (a finished run has none).
    pub fn remove(dir: &Path) {
        let _ = std::fs::remove_file(dir.join(PROGRESS_FILE));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn progress_round_trips(f in proptest::array::uniform5(any::<u64>())) {
            let p = RunProgress { ticks: f[0], total: f[1], deaths: f[2], late_controls: f[3], behind_us: f[4] };
            prop_assert_eq!(RunProgress::from_bytes(&p.to_bytes()), Some(p));
            prop_assert_eq!(RunProgress::from_bytes(&p.to_bytes()[1..]), None);
        }
    }
}
