//! Every wait of the protocol in one table. A timer is armed at a round and runs from there; the
//! protocol reads it in rounds, never in wall-clock time.
//!
//! | timer | armed when | runs for | then |
//! | --- | --- | --- | --- |
//! | [`Timer::Attempt`] | the session begins (its deadlines count from there; postponed a round in every round the sensor hears of what is still owed, up to the earlier changes' deadline) | `(attempt + 1) · attempt_rounds`, half an attempt more unless the sensor holds itself the best candidate | the next attempt begins (unless a win was heard) |
//! | [`Timer::Growth`] | the sensor learns of the attempt's win | `attempt_rounds` | the session ends for it, whatever the growth moved stays moved |
//! | [`Timer::Count`] | it sends its count to its father | `retry_rounds` unacknowledged, [`STALE_RETRIES`] `· retry_rounds` anyway | the count goes again |
//! | [`Timer::Grow`] | it sends its `Grow` | likewise (a son still waiting; a son not grown) | the `Grow` goes again |
//! | [`Timer::Grown`] | it reports `Grown` to its father | likewise (while the father's digest says it still grows) | the report goes again |
//! | [`Timer::Linger`] | its session ends (again while a neighbour is behind) | `linger_rounds` | it stops telling that the session is done |
//! | [`Timer::Admission`] | it tells the admission of a finished session | `retry_rounds` | it tells admitted neighbours still in the donor again |
//!
//! `Sggp::handle_timeout` acts on the first two and on `Linger`; the others are
//! retransmission timers, read where their message is built
//! ([`Timers::resend_due`]): a message goes again once its timer has run and its receiver has
//! not acknowledged it. [`crate::sggp::Sggp::poll_timeout`] says when the next one runs out.
use serde::{Deserialize, Serialize};

/// A message unacknowledged after this many retries is sent again even though its receiver
/// seems to hold it: the acknowledgement is a bit of a 64-bit mask ([`crate::sggp::heard_bit`])
/// that two ids can share.
pub const STALE_RETRIES: u64 = 16;

/// The protocol's timers (see the module's table).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timer {
    /// The session's attempt deadlines count from its start.
    Attempt = 0,
    /// The growth of a won attempt ends `attempt_rounds` after the sensor learnt of the win.
    Growth,
    /// The count sent to the father.
    Count,
    /// The `Grow` sent to the sons.
    Grow,
    /// The `Grown` report sent to the father.
    Grown,
    /// Telling that a finished session is done.
    Linger,
    /// Telling the admission of a finished session.
    Admission,
}

impl Timer {
    /// Every timer, in the table's order.
    pub const ALL: [Timer; 7] =
        [Timer::Attempt, Timer::Growth, Timer::Count, Timer::Grow, Timer::Grown, Timer::Linger, Timer::Admission];
}

impl Timer {
    /// The timers of one attempt: a new attempt starts them afresh.
    pub const OF_ATTEMPT: [Timer; 4] = [Timer::Growth, Timer::Count, Timer::Grow, Timer::Grown];

    /// The timers of a session: they mean nothing outside it.
    pub const OF_SESSION: [Timer; 5] = [Timer::Attempt, Timer::Growth, Timer::Count, Timer::Grow, Timer::Grown];
}

/// The round each timer was armed at (`None`: not armed).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Timers {
    armed: [Option<u64>; Timer::ALL.len()],
}

impl Timers {
    /// Arms `timer` at `round` (again, if it ran already).
    pub fn arm(&mut self, timer: Timer, round: u64) {
        self.armed[timer as usize] = Some(round);
    }

    /// Makes armed `timer` at least `rounds` old in round `now` (never younger than it is):
    /// a retransmission asked for goes at once if its other conditions hold
    /// ([`Timers::resend_due`]).
    pub fn backdate(&mut self, timer: Timer, now: u64, rounds: u64) {
        if let Some(at) = &mut self.armed[timer as usize] {
            *at = (*at).min(now.saturating_sub(rounds));
        }
    }

    /// Moves armed `timer` `rounds` later, as if armed that much later: its clock stands still
    /// for those rounds.
    pub fn postpone(&mut self, timer: Timer, rounds: u64) {
        if let Some(at) = &mut self.armed[timer as usize] {
            *at = at.saturating_add(rounds);
        }
    }

    /// Disarms `timer`.
    pub fn disarm(&mut self, timer: Timer) {
        self.armed[timer as usize] = None;
    }

    /// Disarms every one of `timers`.
    pub fn disarm_all(&mut self, timers: &[Timer]) {
        for &timer in timers {
            self.disarm(timer);
        }
    }

    /// The round `timer` was armed at.
    pub fn armed(&self, timer: Timer) -> Option<u64> {
        self.armed[timer as usize]
    }

    /// Whether `timer` is armed.
    pub fn is_armed(&self, timer: Timer) -> bool {
        self.armed(timer).is_some()
    }

    /// Rounds since `timer` was armed, in round `now` (`None`: not armed).
    pub fn since(&self, timer: Timer, now: u64) -> Option<u64> {
        self.armed(timer).map(|at| now.saturating_sub(at))
    }

    /// Whether the message of retransmission timer `timer` goes again in round `now`: it was
    /// sent `retry` rounds ago and its receiver is `waiting` for it, or [`STALE_RETRIES`] times
    /// that and it is `unfinished`. Not armed: never.
    pub fn resend_due(&self, timer: Timer, now: u64, retry: u64, waiting: bool, unfinished: bool) -> bool {
        self.since(timer, now)
            .is_some_and(|since| (waiting && since >= retry) || (unfinished && since >= STALE_RETRIES * retry))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_retransmission_waits_for_its_retry_or_the_stale_bound() {
        let mut t = Timers::default();
        assert!(!t.resend_due(Timer::Count, 100, 4, true, true), "not armed");
        t.arm(Timer::Count, 100);
        assert!(!t.resend_due(Timer::Count, 103, 4, true, true));
        assert!(t.resend_due(Timer::Count, 104, 4, true, false));
        assert!(!t.resend_due(Timer::Count, 104, 4, false, true), "acknowledged: only after the stale bound");
        assert!(!t.resend_due(Timer::Count, 163, 4, false, true));
        assert!(t.resend_due(Timer::Count, 164, 4, false, true));
        assert!(!t.resend_due(Timer::Count, 1000, 4, false, false), "acknowledged and finished: never");
    }

    #[test]
    fn a_backdated_timer_is_due_at_once_but_never_made_younger() {
        let mut t = Timers::default();
        t.backdate(Timer::Grown, 100, 4);
        assert!(!t.is_armed(Timer::Grown), "not armed: stays so");
        t.arm(Timer::Grown, 99);
        t.backdate(Timer::Grown, 100, 4);
        assert!(t.resend_due(Timer::Grown, 100, 4, true, false), "asked for: goes now if unacknowledged");
        assert!(!t.resend_due(Timer::Grown, 100, 4, false, true), "acknowledged: only after the stale bound");
        t.arm(Timer::Grown, 10);
        t.backdate(Timer::Grown, 100, 4);
        assert_eq!(t.since(Timer::Grown, 100), Some(90), "an older timer keeps its age");
        t.disarm(Timer::Count);
        assert_eq!(t.since(Timer::Count, 1000), None);
        t.postpone(Timer::Count, 5);
        assert!(!t.is_armed(Timer::Count), "not armed: stays so");
        t.arm(Timer::Attempt, 10);
        t.postpone(Timer::Attempt, 3);
        assert_eq!(t.since(Timer::Attempt, 20), Some(7), "its clock stood still for three rounds");
        t.arm(Timer::Linger, 7);
        assert_eq!((t.since(Timer::Linger, 10), t.armed(Timer::Grow)), (Some(3), None));
    }
}
