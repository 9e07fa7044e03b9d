//! A study's progress on stderr: one line per finished run, with how many are done, the time
//! so far and an estimate of the time left.

use std::fmt::Display;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Counts a study's finished runs (from any thread) and reports each.
pub struct StudyProgress {
    total: usize,
    done: AtomicUsize,
    started: Instant,
    quiet: bool,
    every: usize,
}

impl StudyProgress {
    /// A study of `total` runs; `quiet` prints nothing.
    pub fn new(total: usize, quiet: bool) -> Self {
        Self { total, done: AtomicUsize::new(0), started: Instant::now(), quiet, every: 1 }
    }

    /// Prints only every `k`-th run, and the last (for studies of thousands of short runs).
    pub fn printing_every(self, k: usize) -> Self {
        Self { every: k.max(1), ..self }
    }

    /// One run finished: prints `[k/total, 12 s, about 40 s left] what`.
    pub fn finished(&self, what: impl Display) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if !self.quiet && (done.is_multiple_of(self.every) || done == self.total) {
            eprintln!("[{}] {what}", self.status(done));
        }
    }

    /// `k/total, 12 s, about 40 s left` after `done` runs.
    fn status(&self, done: usize) -> String {
        let elapsed = self.started.elapsed().as_secs_f64();
        let left = self.total.saturating_sub(done);
        let eta = match (left, done) {
            (0, _) => "done".to_string(),
            (_, 0) => "?".to_string(),
            _ => format!("about {} left", seconds(elapsed / done as f64 * left as f64)),
        };
        format!("{done}/{}, {}, {eta}", self.total, seconds(elapsed))
    }
}

/// `42 s`, `3 min 5 s`, `1 h 2 min`.
pub fn seconds(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        _ => format!("{} h {} min", s / 3600, s % 3600 / 60),
    }
}

/// `0.979` (to `digits`), or `-` for none.
pub fn shown(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".to_string(), |x| format!("{x:.digits$}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_scales_the_time_so_far() {
        let p = StudyProgress::new(4, true);
        assert!(p.status(1).starts_with("1/4, 0 s, about 0 s left"), "{}", p.status(1));
        assert_eq!(p.status(4), "4/4, 0 s, done");
        assert_eq!(seconds(185.0), "3 min 5 s");
        assert_eq!(seconds(3720.0), "1 h 2 min");
        assert_eq!(shown(Some(0.97912), 3), "0.979");
        assert_eq!(shown(None, 3), "-");
    }
}
