//! What a multi-process run saw of misbehaving sensor processes: the rejections the sensors
//! counted on each other's ports, gathered from their figures, and the sensors that gave
//! themselves away, each with how.

use flock_agent::AgentStats;
use flock_proto::admission::Rejected;
use flock_proto::AgentId;
use flock_sim::{MultiProcessReport, RejectReport, RunSummary, Suspect};
use std::collections::BTreeMap;

/// A sensor whose mean answer took more than this many times the median sensor's (and
/// [`SLOW_MS`] more) is a suspect.
const SLOW_FACTOR: f64 = 5.0;

/// See [`SLOW_FACTOR`] (ms).
const SLOW_MS: f64 = 5.0;

/// The rejections of every sensor process's figures (`stats`: each process's, by sensor).
pub fn reject_report(stats: &[(AgentId, AgentStats)]) -> RejectReport {
    let mut report = RejectReport::default();
    let mut by_sender: BTreeMap<AgentId, Rejected> = BTreeMap::new();
    for (receiver, s) in stats {
        let mut of_receiver = 0;
        for (sender, r) in &s.rejected {
            by_sender.entry(*sender).or_default().add(r);
            report.total.add(r);
            of_receiver += r.total();
        }
        if of_receiver > 0 {
            *report.by_receiver.entry(receiver.to_string()).or_default() += of_receiver;
        }
        report.held_most = report.held_most.max(s.held_most);
        for (sender, _) in &s.quarantines {
            let by = report.quarantined_by.entry(sender.to_string()).or_default();
            if !by.contains(receiver) {
                by.push(*receiver);
            }
        }
    }
    report.by_sender = by_sender.into_iter().map(|(id, r)| (id.to_string(), r)).collect();
    report
}

/// What gave a sensor away.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sign {
    /// Its neighbours or the world rejected what it sent.
    Rejected,
    /// The world declared it dead, or it missed deadlines: already named in `flock run`'s
    /// closing message when it died.
    Silence,
    /// It did not end on SIGTERM (the launcher said so when it ended).
    IgnoredSigterm,
    /// Its answers were far slower than the others'.
    Slow,
}

/// Every sensor the run saw misbehave, in id order, each sign with its line.
pub struct Signs(BTreeMap<AgentId, Vec<(Sign, String)>>);

impl Signs {
    /// What gave each sensor away: its messages rejected by its neighbours (and quarantines),
    /// its control samples rejected by the world, its death by silence, deadlines missed,
    /// SIGTERM ignored (`ignored`: the sensors and how they ended), answers far slower than
    /// the others'.
    pub fn of(
        summary: &RunSummary,
        mp: &MultiProcessReport,
        rejected: &RejectReport,
        ignored: &[(AgentId, String)],
    ) -> Self {
        let mut why: BTreeMap<AgentId, Vec<(Sign, String)>> = BTreeMap::new();
        let mut note = |id: Option<AgentId>, sign: Sign, line: String| {
            if let Some(id) = id {
                why.entry(id).or_default().push((sign, line));
            }
        };
        let id_of = |key: &str| key.parse::<u32>().ok().map(AgentId);
        for (sender, r) in &rejected.by_sender {
            let line = format!(
            "its neighbours rejected {} of its messages (undecodable {}, forged {}, excess {}, from the future {}, in quarantine {})",
            r.total(),
            r.undecodable,
            r.forged,
            r.excess,
            r.from_the_future,
            r.quarantined
        );
            note(id_of(sender), Sign::Rejected, line);
        }
        for (sender, by) in &rejected.quarantined_by {
            note(id_of(sender), Sign::Rejected, format!("{} of its neighbours put it in quarantine", by.len()));
        }
        for (sensor, r) in &mp.controls_rejected {
            let line = format!(
            "the world rejected {} of its control samples (another sender {}, nonsense {}, excess {}, from the future {})",
            r.total(),
            r.other_sender,
            r.nonsense,
            r.excess,
            r.from_the_future
        );
            note(id_of(sensor), Sign::Rejected, line);
        }
        for d in summary.deaths.iter().filter(|d| d.reason != flock_sim::CRASHED) {
            let after = mp.detection_ms.get(&d.sensor.to_string()).map(|ms| format!(", {ms:.0} ms into its round"));
            let line = format!("declared dead at tick {}: {}{}", d.tick, d.reason, after.unwrap_or_default());
            note(Some(d.sensor), Sign::Silence, line);
        }
        for (sensor, misses) in &mp.deadline_misses {
            note(id_of(sensor), Sign::Silence, format!("missed {misses} deadlines"));
        }
        for (id, line) in ignored {
            note(Some(*id), Sign::IgnoredSigterm, format!("did not end on SIGTERM ({line})"));
        }
        let median = mp.answer_ms_median;
        for a in mp.slowest_answers.iter().filter(|a| a.mean_ms > SLOW_FACTOR * median + SLOW_MS) {
            let line = format!(
                "its answers took {:.1} ms on average (the median sensor's {:.2} ms), the longest {:.0} ms at tick {}",
                a.mean_ms, median, a.max_ms, a.max_at_tick
            );
            note(Some(a.sensor), Sign::Slow, line);
        }
        Signs(why)
    }

    /// Every suspect with one line per sign, for `summary.json`.
    pub fn suspects(&self) -> Vec<Suspect> {
        let lines = |why: &[(Sign, String)]| why.iter().map(|(_, l)| l.clone()).collect();
        self.0.iter().map(|(&sensor, why)| Suspect { sensor, why: lines(why) }).collect()
    }

    /// The lines `flock run` prints on stderr at its end: each suspect's signs but those it
    /// has named already (a death, deadlines missed, SIGTERM ignored).
    pub fn news(&self) -> Vec<String> {
        let told = |sign: &Sign| matches!(sign, Sign::Rejected | Sign::Slow);
        (self.0.iter())
            .filter_map(|(sensor, why)| {
                let lines: Vec<&str> = why.iter().filter(|(sign, _)| told(sign)).map(|(_, l)| l.as_str()).collect();
                (!lines.is_empty()).then(|| format!("sensor {sensor} misbehaved: {}", lines.join("; ")))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(rejected: &[(u32, Rejected)], held_most: usize) -> AgentStats {
        AgentStats {
            rejected: rejected.iter().map(|&(id, r)| (AgentId(id), r)).collect(),
            held_most,
            ..AgentStats::default()
        }
    }

    /// Rejections add up by sender and by receiver, whoever counted them.
    #[test]
    fn rejections_add_up_by_sender_and_by_receiver() {
        let forged = |k| Rejected { forged: k, ..Rejected::default() };
        let excess = |k| Rejected { excess: k, ..Rejected::default() };
        let all = [
            (AgentId(1), stats(&[(7, forged(3)), (8, excess(1))], 4)),
            (AgentId(2), stats(&[(7, forged(2))], 2)),
            (AgentId(3), stats(&[], 0)),
        ];
        let report = reject_report(&all);
        assert_eq!(report.by_sender["7"], forged(5));
        assert_eq!(report.by_sender["8"], excess(1));
        assert_eq!(report.by_receiver, [("1".to_string(), 4), ("2".to_string(), 2)].into());
        assert_eq!(report.total.total(), 6);
        assert_eq!(report.held_most, 4);
    }
}
