//! The paper's splitting and merging (Section 5.2) in process: Case 1 splits 120 sensors into
//! two connected groups of 60 by SGGP, quickly and in formation; Case 2 merges them back; three
//! targets give three equal groups and then two; the random-selection baseline moves the same
//! number. Every check reads ground truth (metrics) or what the sensors reported.

use flock_model::scenario::{load, Scenario};
use flock_sim::{RunObserver, RunSummary, TickView};
use flock_testkit::workspace;

/// One group at one tick: target, size, connectivity, edge-length variance, tracking error.
type GroupAt = (u32, usize, f64, f64, Option<f64>);

/// Per tick: time and each group.
#[derive(Default)]
struct Groups {
    ticks: Vec<(f64, Vec<GroupAt>)>,
}

impl RunObserver for Groups {
    fn on_tick(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        let groups = view
            .metrics
            .groups
            .iter()
            .map(|g| (g.target.0, g.size, g.connectivity, g.edge_length_variance, g.tracking_error))
            .collect();
        self.ticks.push((view.t, groups));
        Ok(())
    }
}

fn scenario(name: &str, overrides: &[&str]) -> Scenario {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    load(&workspace().join("scenarios").join(name), &overrides).expect("valid scenario")
}

fn run(s: &Scenario) -> (Groups, RunSummary) {
    let mut groups = Groups::default();
    let summary = flock_sim::run(s, &mut groups, &mut |_| {}).expect("run");
    (groups, summary)
}

fn group_at(g: &Groups, t: f64, target: u32) -> Option<(usize, f64, f64, Option<f64>)> {
    let (_, groups) = g.ticks.iter().find(|(time, _)| *time >= t - 1e-9)?;
    groups.iter().find(|x| x.0 == target).map(|x| (x.1, x.2, x.3, x.4))
}

#[test]
fn case_1_splits_into_two_connected_groups_of_60_in_formation_and_in_time() {
    let s = scenario("case1-split.toml", &[]);
    let (g, summary) = run(&s);
    assert_eq!(summary.invariant_violations, vec![], "violations");
    let [split] = summary.splits.as_slice() else { panic!("one split expected: {:?}", summary.splits) };
    assert_eq!((split.donor.0, split.receiver.0, split.moved, split.attempts), (1, 2, 60, 1));
    assert_eq!(split.seeds.len(), 1, "one seed acted");
    let diameter = split.donor_hop_diameter.expect("measured") as u64;
    let rounds = split.rounds_to_complete.expect("completed");
    assert!(rounds <= 2 * diameter + 10, "{rounds} rounds for hop diameter {diameter}");
    let start = split.epoch as f64 * s.dt;
    let end = start + split.rounds_to_done.expect("done") as f64 * s.dt;
    let theta_f = s.metrics.formation_variance_threshold;
    for (t, groups) in g.ticks.iter().filter(|(t, _)| *t >= start && *t <= end) {
        for &(target, size, connectivity, _, _) in groups {
            if size > 1 {
                assert_eq!(connectivity, 1.0, "group {target} disconnected at t = {t} during the split");
            }
        }
    }
    for target in [1, 2] {
        let (size, connectivity, variance, _) = group_at(&g, end, target).expect("group");
        assert_eq!((size, connectivity), (60, 1.0), "group {target} after the split");
        assert!(variance < theta_f, "group {target}: edge variance {variance} ≥ Θ_F = {theta_f} after the split");
    }
    // Each group follows its target afterwards: over the last two seconds its centre stays
    // within two lattice spacings of it, and group 2 ends nearer its target than it began.
    for target in [1, 2] {
        let late = g.ticks.iter().filter(|(t, _)| *t >= s.duration - 2.0);
        let worst = late.filter_map(|(_, gs)| gs.iter().find(|x| x.0 == target)?.4).fold(0.0f64, f64::max);
        assert!(worst < 2.0 * s.flocking.d, "group {target} strays {worst} from its target");
    }
    let first = group_at(&g, end, 2).and_then(|x| x.3).expect("tracking error");
    let last = group_at(&g, s.duration, 2).and_then(|x| x.3).expect("tracking error");
    assert!(last < first, "group 2 did not close in: {first} → {last}");
    let messages = split.protocol_messages;
    assert!(messages > 0 && messages <= 4 * 120, "{messages} protocol messages");
}

#[test]
fn case_2_merges_everyone_back_into_one_connected_group() {
    let s = scenario("case2-merge.toml", &[]);
    let (g, summary) = run(&s);
    assert_eq!(summary.invariant_violations, vec![]);
    assert_eq!(summary.merges.len(), 1, "{:?}", summary.merges);
    assert_eq!(summary.merges[0].moved, 60);
    let (size, connectivity, _, _) = group_at(&g, s.duration, 1).expect("group 1");
    assert_eq!((size, connectivity), (120, 1.0));
    assert!(group_at(&g, s.duration, 2).is_none_or(|x| x.0 == 0), "group 2 still holds sensors");
}

#[test]
fn three_targets_give_equal_groups_after_every_event_and_all_stay_connected() {
    let s = scenario("three-targets.toml", &[]);
    let (g, summary) = run(&s);
    assert_eq!(summary.invariant_violations, vec![]);
    let done = |epoch: u64| {
        let sessions = summary.splits.iter().chain(&summary.merges).filter(|x| x.epoch == epoch);
        sessions.map(|x| x.epoch + x.rounds_to_done.expect("done")).max().expect("a session")
    };
    let events = [(630u64, vec![1, 2]), (2000, vec![1, 2, 3]), (3500, vec![1, 3])];
    for (epoch, targets) in events {
        let t = done(epoch) as f64 * s.dt + 0.1;
        let sizes: Vec<usize> = targets.iter().map(|&x| group_at(&g, t, x).map_or(0, |y| y.0)).collect();
        let (lo, hi) = (sizes.iter().min().copied().unwrap_or(0), sizes.iter().max().copied().unwrap_or(0));
        assert!(hi - lo <= 1 && sizes.iter().sum::<usize>() == 120, "sizes {sizes:?} after the event at tick {epoch}");
    }
    for target in [1, 3] {
        assert_eq!(group_at(&g, s.duration, target).map(|x| x.1), Some(1.0), "group {target} at the end");
    }
}

#[test]
fn random_selection_moves_as_many_sensors_without_a_protocol() {
    let s = scenario("case1-split.toml", &["partition=rs", "duration=1.4"]);
    let (g, summary) = run(&s);
    assert_eq!(summary.splits, vec![], "no SGGP session under the baseline");
    assert_eq!(summary.messages_by_kind.get("count").copied().unwrap_or(0), 0);
    assert_eq!(group_at(&g, 1.3, 2).map(|x| x.0), Some(60));
    assert_eq!(group_at(&g, 1.3, 1).map(|x| x.0), Some(60));
}
