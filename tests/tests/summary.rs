//! `summary.json` is a typed report both ways: what a run writes reads back into the same
//! [`RunSummary`], so `flock run` amends it through the type (its launch figures) rather than
//! by key, and studies read it through the type.

use flock_model::faults::Misbehaved;
use flock_proto::admission::Rejected;
use flock_proto::AgentId;
use flock_sim::{
    AgentFigures, AnswerTimes, ControlRejects, CrossingRecord, HangRecord, HostRecord, HostsReport, LaunchReport,
    MultiProcessReport, RejectReport, RunObserver, RunSummary, Suspect, TickView,
};
use flock_testkit::shipped;

/// Keeps nothing of the ticks.
struct Nothing;

impl RunObserver for Nothing {
    fn on_tick(&mut self, _: &TickView<'_>) -> std::io::Result<()> {
        Ok(())
    }
}

/// A split with faults (splits, a fault count, maybe violations) and the launch figures of a
/// multi-process run: every field survives the JSON round trip.
#[test]
fn a_summary_reads_back_into_the_same_report() {
    let scenario =
        shipped("case1-split.toml", &["duration=1.45", "output.record_every=50", "faults.loss=0.1", "faults.seed=3"]);
    let mut summary = flock_sim::run(&scenario, &mut Nothing, &mut |_| {}).expect("the run");
    assert!(!summary.splits.is_empty() && summary.faults.is_some(), "a split under faults: {:?}", summary.splits);
    summary.multi_process = Some(MultiProcessReport {
        wait: "event".into(),
        pace: "lockstep".into(),
        max_listeners: 40,
        startup_seconds: 0.75,
        launch_to_first_round_seconds: Some(1.5),
        deadline_misses_total: 2,
        deadline_misses: [("17".to_string(), 2)].into(),
        controls_rejected: [("7".to_string(), ControlRejects { nonsense: 3, excess: 40, ..Default::default() })].into(),
        controls_from_unknown_ports: 2,
        slowest_answers: vec![AnswerTimes { sensor: AgentId(7), mean_ms: 4.5, max_ms: 150.25, max_at_tick: 90 }],
        answer_ms_median: 0.5,
        detection_ms: [("9".to_string(), 5012.5)].into(),
        hangs: vec![HangRecord { sensor: AgentId(9), stopped_at: 300, continued_at: Some(600) }],
        launch: Some(LaunchReport {
            launch_wall_seconds: 12.5,
            cpu_seconds_all_processes: 20.25,
            cpu_cores_busy: 1.62,
            processes_killed_at_end: 0,
            agents: AgentFigures {
                reported: 120,
                peak_rss_kb_max: 9000,
                peak_rss_kb_mean: 8123.5,
                ports_opened: 900,
                ms_opening_ports: 33.0,
            },
            outsiders: vec!["process 77 holds a subscriber on `flock/r/beacon/5`".into()],
            rejected: RejectReport {
                total: Rejected { forged: 12, undecodable: 3, ..Default::default() },
                by_sender: [("7".to_string(), Rejected { forged: 12, undecodable: 3, ..Default::default() })].into(),
                by_receiver: [("6".to_string(), 10), ("8".to_string(), 5)].into(),
                quarantined_by: [("7".to_string(), vec![AgentId(6), AgentId(8)])].into(),
                held_most: 4,
            },
            suspects: vec![Suspect { sensor: AgentId(7), why: vec!["its neighbours rejected 15 messages".into()] }],
            misbehaved: [(
                "7".to_string(),
                Misbehaved { forged: 15, foreign_publisher_refused: 1, ..Default::default() },
            )]
            .into(),
            ignored_sigterm: vec!["sensor 3: exit status 3, 120 ms after SIGTERM".into()],
            declared_dead_killed: vec![AgentId(9)],
            hosts: Some(HostsReport {
                hosts: vec![HostRecord { name: "a".into(), sensors: 60 }, HostRecord { name: "b".into(), sensors: 60 }],
                lost: [("b".to_string(), 800)].into(),
                unreported: vec!["b".into()],
                crossings: vec![CrossingRecord {
                    from: "b".into(),
                    to: "a".into(),
                    kind: "beacon".into(),
                    messages: 9,
                    bytes: 855,
                }],
                crossing_messages: 9,
                crossing_bytes: 855,
                frames: vec![CrossingRecord {
                    from: "b".into(),
                    to: "a".into(),
                    kind: "frame".into(),
                    messages: 3,
                    bytes: 1000,
                }],
            }),
        }),
    });
    let text = serde_json::to_string_pretty(&summary).expect("serializes");
    let back: RunSummary = serde_json::from_str(&text).expect("reads back");
    assert_eq!(back, summary);
    let flat: serde_json::Value = serde_json::from_str(&text).expect("json");
    assert_eq!(flat["multi_process"]["cpu_cores_busy"], 1.62, "the launch figures sit beside the world's");
}
