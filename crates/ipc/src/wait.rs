//! How a process waits for its next message: the named strategies measured in docs/results.md.

use std::time::{Duration, Instant};

/// How long [`WaitStrategy::SpinThenBlock`] polls before it blocks.
pub const SPIN: Duration = Duration::from_micros(200);

/// How a process waits for the message it needs next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WaitStrategy {
    /// Block on an event service; every sender notifies after sending. Least CPU.
    #[default]
    Event,
    /// Poll, yielding the CPU between polls; no notifications are sent.
    Poll,
    /// Poll for [`SPIN`], yielding between polls, then block on the event service.
    SpinThenBlock,
}

impl WaitStrategy {
    /// The name used on the command line and in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            WaitStrategy::Event => "event",
            WaitStrategy::Poll => "poll",
            WaitStrategy::SpinThenBlock => "spin-then-block",
        }
    }

    /// The strategy named `name` (also the command-line parser of `--wait`).
    pub fn parse(name: &str) -> Result<Self, String> {
        [WaitStrategy::Event, WaitStrategy::Poll, WaitStrategy::SpinThenBlock]
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| format!("`{name}`: use event, poll or spin-then-block"))
    }

    /// Whether senders notify the event service after sending.
    pub fn notifies(self) -> bool {
        self != WaitStrategy::Poll
    }

    /// What to do after a poll found nothing, `since` the wait began: yield, or block on the
    /// event service for at most the returned time.
    pub fn next_step(self, since: Instant) -> Step {
        match self {
            WaitStrategy::Poll => Step::Yield,
            WaitStrategy::Event => Step::Block,
            WaitStrategy::SpinThenBlock if since.elapsed() < SPIN => Step::Yield,
            WaitStrategy::SpinThenBlock => Step::Block,
        }
    }
}

/// One step of a wait loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Give the CPU away, then poll again.
    Yield,
    /// Block on the event service, then poll again.
    Block,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_spinning_ends_in_blocking() {
        for s in [WaitStrategy::Event, WaitStrategy::Poll, WaitStrategy::SpinThenBlock] {
            assert_eq!(WaitStrategy::parse(s.name()), Ok(s));
        }
        assert!(WaitStrategy::parse("busy").is_err());
        let now = Instant::now();
        assert_eq!(WaitStrategy::SpinThenBlock.next_step(now), Step::Yield);
        let long_ago = now - Duration::from_millis(5);
        assert_eq!(WaitStrategy::SpinThenBlock.next_step(long_ago), Step::Block);
        assert_eq!(WaitStrategy::Poll.next_step(long_ago), Step::Yield);
        assert!(!WaitStrategy::Poll.notifies() && WaitStrategy::Event.notifies());
    }
}
