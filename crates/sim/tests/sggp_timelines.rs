//! SGGP under generated timelines of target events ([`flock_sim::harness`]): on random lattice
//! networks of 5–300 sensors, 1–6 targets appear and vanish at arbitrary rounds (several in one
//! round, one round apart, lifetimes from one round up), with perfect or faulty links. However
//! the events overlap, the network must settle with every live sensor in the group of a present
//! target and every group at its share of the present targets, off by no more than the sensors
//! that crashed.
//!
//! On perfect links 1 000 fresh timelines pass with every kept failure; under faults two runs
//! of 1 000 fresh timelines passed, and the last stopped on an open case, kept in the
//! regressions file and so replayed before any fresh one (44 sensors, three down for good:
//! docs/protocol.md, "Known limits"). A fixed draw of each runs in the suite (32 on perfect
//! links, 12 under faults). `FLOCK_TIMELINE_CASES=1000 cargo test --release -p flock-sim
//! --test sggp_timelines -- --ignored` runs the long ones; the failures they found are kept in
//! `sggp_timelines.proptest-regressions` and replayed first. The rebuilt failures run in the
//! suite, and so does the order property (every inbox shuffled, the same outcome; 24 fresh
//! timelines, `FLOCK_TIMELINE_CASES` more).

use flock_proto::sggp::quota::shares;
use flock_proto::{AgentId, TargetId};
use flock_sim::harness::{Graph, Harness, Lcg, Outcome};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestCaseError};

/// Every this many rounds a group in pieces gathers a little, as flocking makes it do
/// ([`Harness::gather`]).
const GATHER_ROUNDS: u64 = 10;

/// How many generated timelines the long run draws (`FLOCK_TIMELINE_CASES`, default `default`).
fn cases(default: u32) -> u32 {
    std::env::var("FLOCK_TIMELINE_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// One target's life in a timeline: it appears at `appears` (0: present from the start, only
/// target 0) and vanishes at `vanishes` (`None`: never).
#[derive(Debug, Clone)]
struct Life {
    id: TargetId,
    appears: u64,
    vanishes: Option<u64>,
    angle: f64,
}

/// A timeline: target 0 present from the start (it may vanish), up to five more appearing at
/// arbitrary rounds, clustered so that events overlap: several in one round, one apart, or
/// while an earlier split runs; lifetimes from one round up.
fn timeline() -> impl Strategy<Value = Vec<Life>> {
    let life = (1u64..120, prop_oneof![Just(None), (1u64..200).prop_map(Some)], 0.0f64..std::f64::consts::TAU);
    (prop::option::of(1u64..250), prop::collection::vec(life, 0..=5)).prop_map(|(home_ends, others)| {
        let mut lives = vec![Life { id: TargetId(0), appears: 0, vanishes: home_ends, angle: 0.0 }];
        for (k, (at, lifetime, angle)) in others.into_iter().enumerate() {
            // Appearances cluster: a quarter of them in one round, others spread.
            let appears = if at % 4 == 0 { 10 } else { at };
            lives.push(Life { id: TargetId(k as u32 + 1), appears, vanishes: lifetime.map(|l| appears + l), angle });
        }
        lives
    })
}

/// The targets present after the last event.
fn present_at_end(lives: &[Life]) -> Vec<TargetId> {
    lives.iter().filter(|l| l.vanishes.is_none()).map(|l| l.id).collect()
}

/// The harness of `lives` on `graph`.
fn harness(graph: &Graph, lives: &[Life], seed: u64) -> Harness {
    let mut h = Harness::new(graph.clone(), seed);
    h.gather(GATHER_ROUNDS);
    for l in lives {
        if l.id != TargetId(0) {
            h.target_appears(l.id, graph.point_at(l.angle, 120.0), l.appears);
        }
        if let Some(at) = l.vanishes {
            h.target_vanishes(l.id, at);
        }
    }
    h
}

/// Every live sensor is in the group of a present target, and every group holds its share of
/// `n` among them, off by no more than `crashed`; nothing is asked when no target is left.
fn check_final(out: &Outcome, n: usize, present: &[TargetId], crashed: usize) -> Result<(), String> {
    if present.is_empty() {
        return Ok(());
    }
    let lost: Vec<usize> = (0..n).filter(|&i| out.alive[i] && !present.contains(&out.groups[i])).collect();
    if !lost.is_empty() {
        return Err(format!(
            "sensors {lost:?} track no present target (groups {:?})",
            lost.iter().map(|&i| out.groups[i]).collect::<Vec<_>>()
        ));
    }
    for (t, share) in shares(n, present) {
        let have = out.members(t).len();
        if have.abs_diff(share) > crashed {
            let sizes: Vec<(TargetId, usize, usize)> =
                shares(n, present).into_iter().map(|(t, s)| (t, out.members(t).len(), s)).collect();
            return Err(format!(
                "group {t}: {have} sensors, share {share}, {crashed} crashed; (group, size, share): {sizes:?}"
            ));
        }
    }
    Ok(())
}

/// A timeline on perfect links settles with the shares.
fn perfect_links(n: usize, seed: u64, lives: &[Life]) -> Result<(), TestCaseError> {
    let graph = Graph::lattice(n, seed);
    let out = harness(&graph, lives, seed).run_until_settled(6000);
    prop_assert!(out.settled, "the network did not settle in {} rounds", out.rounds);
    if let Err(why) = check_final(&out, n, &present_at_end(lives), 0) {
        prop_assert!(false, "{}", why);
    }
    Ok(())
}

/// The link faults and crashes of one generated schedule.
#[derive(Debug, Clone)]
struct Faults {
    loss: f64,
    duplicate: f64,
    max_delay: u64,
    reorder: bool,
    crashes: usize,
    crash_round: u64,
    restart: bool,
}

impl Faults {
    /// Perfect links; `crashes` sensors down for good, from round 1 and every 9 rounds after.
    fn down_for_good_from_round_one(crashes: usize) -> Self {
        Faults { loss: 0.0, duplicate: 0.0, max_delay: 0, reorder: false, crashes, crash_round: 1, restart: false }
    }
}

fn faults() -> impl Strategy<Value = Faults> {
    (0.0f64..0.3, 0.0f64..0.2, 0u64..=5, any::<bool>(), 0usize..4, 1u64..150, any::<bool>()).prop_map(
        |(loss, duplicate, max_delay, reorder, crashes, crash_round, restart)| Faults {
            loss,
            duplicate,
            max_delay,
            reorder,
            crashes,
            crash_round,
            restart,
        },
    )
}

/// A timeline under `f` settles with the shares, off by no more than the crashed sensors.
fn under_faults(n: usize, seed: u64, lives: &[Life], f: &Faults) -> Result<(), TestCaseError> {
    let graph = Graph::lattice(n, seed);
    let mut h = harness(&graph, lives, seed);
    h.links(f.loss, f.duplicate, f.max_delay, f.reorder);
    let mut rng = Lcg(seed ^ 91);
    let crashes = f.crashes.min(n / 10);
    for k in 0..crashes {
        let at = f.crash_round + 9 * k as u64;
        h.crash(AgentId::of_index(rng.below(n)), at, f.restart.then_some(at + 30));
    }
    let out = h.run_until_settled(12000);
    prop_assert!(out.settled, "the network did not settle in {} rounds", out.rounds);
    if let Err(why) = check_final(&out, n, &present_at_end(lives), crashes + out.went_over.len()) {
        prop_assert!(false, "{}", why);
    }
    Ok(())
}

/// [`under_faults`] for one rebuilt timeline: a failure is the test's panic.
fn assert_under_faults(n: usize, seed: u64, lives: &[Life], f: &Faults) {
    if let Err(why) = under_faults(n, seed, lives, f) {
        panic!("{why}");
    }
}

/// The generated run: fresh timelines each time, `FLOCK_TIMELINE_CASES` of them (1 000 by
/// default).
fn long_run() -> ProptestConfig {
    ProptestConfig { cases: cases(1000), ..ProptestConfig::default() }
}

proptest! {
    #![proptest_config(long_run())]

    #[test]
    #[ignore = "long: 1 000 timelines (docs/protocol.md, Known limits); run with --ignored"]
    fn overlapping_target_events_on_perfect_links_end_with_the_shares(n in 5usize..300, seed in any::<u64>(), lives in timeline()) {
        perfect_links(n, seed, &lives)?;
    }

    #[test]
    #[ignore = "long: 1 000 timelines under faults (docs/protocol.md, Known limits); run with --ignored"]
    fn overlapping_target_events_under_faults_end_with_the_shares_within_the_crashed(n in 5usize..200, seed in any::<u64>(), lives in timeline(), f in faults()) {
        under_faults(n, seed, &lives, &f)?;
    }
}

proptest! {
    // The suite's short run: always the same 32 timelines (a fixed seed, so the suite
    // does not depend on the draw); the long run above draws fresh ones.
    #![proptest_config(ProptestConfig { cases: 32, rng_seed: RngSeed::Fixed(15), ..ProptestConfig::default() })]

    #[test]
    fn a_fixed_draw_of_timelines_on_perfect_links_ends_with_the_shares(n in 5usize..300, seed in any::<u64>(), lives in timeline()) {
        perfect_links(n, seed, &lives)?;
    }
}

proptest! {
    // The same under faults: always the same 12 timelines and schedules (not the long run's
    // kept failures, which it replays first).
    #![proptest_config(ProptestConfig {
        cases: 12,
        rng_seed: RngSeed::Fixed(15),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn a_fixed_draw_of_timelines_under_faults_ends_with_the_shares_within_the_crashed(n in 5usize..200, seed in any::<u64>(), lives in timeline(), f in faults()) {
        under_faults(n, seed, &lives, &f)?;
    }
}

/// A timeline on perfect links ends exactly alike whatever order each inbox arrives in
/// (the runtimes hand a sensor a round's envelopes in different orders): the same groups,
/// seeds, rounds and messages.
fn order_free(n: usize, seed: u64, lives: &[Life]) -> Result<(), TestCaseError> {
    let graph = Graph::lattice(n, seed);
    let ordered = harness(&graph, lives, seed).run_until_settled(6000);
    let shuffled = harness(&graph, lives, seed).links(0.0, 0.0, 0, true).run_until_settled(6000);
    prop_assert_eq!(&ordered.groups, &shuffled.groups);
    prop_assert_eq!(&ordered.seeds, &shuffled.seeds);
    prop_assert_eq!(
        (ordered.won, ordered.last_join, ordered.rounds),
        (shuffled.won, shuffled.last_join, shuffled.rounds)
    );
    prop_assert_eq!(ordered.messages, shuffled.messages);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(24), ..ProptestConfig::default() })]

    #[test]
    fn the_order_of_an_inbox_changes_no_timeline(n in 5usize..200, seed in any::<u64>(), lives in timeline()) {
        order_free(n, seed, &lives)?;
    }
}

/// The path 0–1–2 at (0, 0), (5, 0), (10, 0) with the new target at (4, 10): sensor 1 is
/// nearest but links its two neighbours, so it is no candidate; the seed (0) starts the new
/// group and both groups stay connected.
#[test]
fn the_seed_starts_the_new_group_and_never_cuts_the_donor() {
    let q = vec![flock_core::Vec2::new(0.0, 0.0), flock_core::Vec2::new(5.0, 0.0), flock_core::Vec2::new(10.0, 0.0)];
    let graph = Graph { q, edges: vec![vec![1], vec![0, 2], vec![1]] };
    let mut h = Harness::new(graph.clone(), 1);
    let out = h.target_appears(TargetId(1), flock_core::Vec2::new(4.0, 10.0), 1).run_until_settled(2000);
    assert!(out.settled);
    let new = out.members(TargetId(1));
    assert_eq!(new.len(), 1);
    let seeds: Vec<usize> = out.seeds.iter().map(|s| s.1.index()).collect();
    assert!(seeds.iter().all(|s| new.contains(s)), "seeds {seeds:?}, new group {new:?}");
    assert!(graph.connected(&out.members(TargetId(0))));
}

/// A target's id, the rounds it appears and vanishes at, and its direction from the network.
type Event = (u32, u64, Option<u64>, f64);

/// The lives of `events`: target 0 is present from the start, and an event of it says when
/// it vanishes.
fn lives_of(events: Vec<Event>) -> Vec<Life> {
    let mut lives = Vec::new();
    if events.iter().all(|e| e.0 != 0) {
        lives.push(Life { id: TargetId(0), appears: 0, vanishes: None, angle: 0.0 });
    }
    lives.extend(events.into_iter().map(|(id, appears, vanishes, angle)| Life {
        id: TargetId(id),
        appears,
        vanishes,
        angle,
    }));
    lives
}

/// Targets that come while a split runs, or go before it ends, on a lattice of 120 sensors:
/// the sessions of each group run one after the other, so every group ends at its share.
#[test]
fn events_during_a_split_end_with_the_shares() {
    let graph = Graph::lattice(120, 4);
    let cases: [(&str, Vec<Event>); 3] = [
        ("a third target two rounds after the second", vec![(1, 1, None, 0.3), (2, 3, None, 2.4)]),
        ("the second target gone before its split ends", vec![(1, 1, Some(5), 0.3)]),
        (
            "a target gone while the next one splits",
            vec![(1, 1, None, 0.3), (2, 30, Some(34), 2.4), (3, 32, None, 4.0)],
        ),
    ];
    for (name, lives) in cases {
        let mut h = Harness::new(graph.clone(), 4);
        let mut present = vec![TargetId(0)];
        for &(id, appears, vanishes, angle) in &lives {
            h.target_appears(TargetId(id), graph.point_at(angle, 120.0), appears);
            match vanishes {
                Some(at) => {
                    h.target_vanishes(TargetId(id), at);
                }
                None => present.push(TargetId(id)),
            }
        }
        let out = h.run_until_settled(6000);
        assert!(out.settled, "{name}: did not settle");
        if let Err(why) = check_final(&out, 120, &present, 0) {
            panic!("{name}: {why}");
        }
    }
}

/// Timelines the generated property found, rebuilt (they run in the suite; `Event` as above).
/// - 23 sensors, targets at rounds 5, 10 and two at 22, the one of round 10 gone at 92: its
///   group of four was a ring (two links that gathering made, each sensor's two neighbours
///   out of range of each other), so no sensor was a candidate for its merge's parts, and
///   all four went to the last group (5/5/5/8 against 6/6/6/5). After an attempt in which a
///   sensor knew no candidate, the next one lets it be one even if it links its neighbours.
/// - 19 sensors, five targets appearing in one round: the same ring in a split's donor.
/// - 180 sensors, target 4 gone at 79 and target 3 at 138 while the splits still ran: the
///   last of group 4's merge joined group 3 while group 3's own merge ran its second part,
///   began that merge at its first part, alone, and the second part's election waited for
///   them to the end (60/45/75 against 60 each). A later part next to a sensor ends its
///   part: parts run one after the other.
/// - 77 sensors, five targets coming and going, target 4 gone at 192: its merge's one grown
///   part found 13 sensors for a share of 13 and gave 12, keeping one that then left for the
///   merge's last group (38/39 against 39/38). A merge's donor dissolves: it may give all.
/// - 77 sensors again, another timeline: sensors that came into group 4 from earlier sessions
///   brought a new anchor, and a counted sensor counted again after the seed won, without the
///   former son through which it had counted ten admitted sensors. The growth never reached
///   them and the session ended with 3 of 13 moved (29/48 against 39/38). An admitted sensor
///   takes the sender of the `Grow` it hears for its father, and no sensor reports its growth
///   done while an admitted neighbour is still in the donor.
/// - 268 sensors, target 2 present for one round: sensors admitted into group 2 dissolved
///   back into the donor, group 1, where the lingering neighbours' admission took them into
///   group 2 again, round after round; the last went when the lingering ended and stayed
///   (11 sensors tracking nothing). A sensor that left a session's receiver is no longer
///   admitted by it, and a sensor with a change still to deal with is not settled.
/// - 8 sensors, target 0 gone in round 11, 1, 2 and 4 appearing in round 10, 3 in round 11,
///   4 gone in 12: group 2's split towards target 3 was run by its three sensors of the
///   change, and the fourth, which came into the group later (the remainder of target 4's
///   merge), took no part in it though it was their one link; the two sides never agreed and
///   the session ended with nothing moved (3/4/1 against 3/3/2). A newcomer passes such a
///   session on.
/// - 6 sensors, target 2 from 10 to 22, 1 at 13, 3 from 17 to 22: target 2's group, one
///   sensor that was still lingering on its split when both targets vanished, dissolved into
///   group 3 at once, found no neighbour of group 3 in a session and took itself for late to
///   group 3's merge; it joined the merge's last group, and group 3's one sensor, short of a
///   majority, ran the merge out (2/4 against 3/3). The same with no neighbour of the group
///   left: 6 sensors, targets 3 and 2 from 10 and 13 to 98, 0 gone at 11, 1 and 5 at 21, 4 at
///   53, group 3's one sensor out of reach (1/2/3 against 2/2/2). A sensor is late to its
///   group's merge only when the group's progress shows the merge run.
#[test]
fn rebuilt_timelines_end_with_the_shares() {
    let cases: [(&str, usize, u64, Vec<Event>); 9] = [
        (
            "a ring with no candidate in a merge",
            23,
            11_096_980_759_056_575_310,
            vec![
                (1, 22, None, 0.0),
                (2, 5, None, 5.300242776292984),
                (3, 10, Some(92), 1.3804421688893629),
                (4, 22, None, 0.0),
            ],
        ),
        (
            "a ring with no candidate in a split",
            19,
            228_580_197_298_698_168,
            vec![
                (1, 10, None, 5.158530682456694),
                (2, 10, None, 1.3881677620558701),
                (3, 10, None, 0.0),
                (4, 10, None, 0.0),
                (5, 10, None, 0.0),
            ],
        ),
        (
            "sensors that come into a group while its merge runs",
            180,
            14_721_790_003_162_641_009,
            vec![
                (1, 1, None, 0.0),
                (2, 1, None, 2.1939875939690543),
                (3, 78, Some(138), 0.0),
                (4, 21, Some(79), 4.088974758641051),
            ],
        ),
        (
            "a merge part that keeps one sensor back",
            77,
            4_711_739_967_114_176_263,
            vec![
                (1, 1, Some(116), 1.817655547533137),
                (2, 1, Some(116), 3.189036463886737),
                (3, 85, None, 0.0),
                (4, 57, Some(192), 0.0),
                (5, 1, Some(86), 0.0),
            ],
        ),
        (
            "a growth through a sensor that counted again after the win",
            77,
            6_298_731_922_096_584_252,
            vec![
                (1, 1, Some(116), 1.817655547533137),
                (2, 85, Some(116), 3.189036463886737),
                (3, 85, None, 0.0),
                (4, 57, Some(192), 4.34443154462091),
                (5, 1, Some(116), 1.55266272397934),
            ],
        ),
        (
            "sensors that go back and forth between a vanished receiver and the donor",
            268,
            7_021_643_832_992_129_494,
            vec![(0, 0, Some(1), 0.0), (1, 1, None, 0.0), (2, 10, Some(11), 1.393984132282659)],
        ),
        (
            "a newcomer that is the only link of a split's sensors",
            8,
            1_330_297_746_269_627_859,
            vec![
                (0, 0, Some(11), 0.0),
                (1, 10, None, 0.0),
                (2, 10, None, 6.196132369916847),
                (3, 11, None, 0.0),
                (4, 10, Some(12), 0.0),
            ],
        ),
        (
            "a group's one sensor taken for late to its merge",
            6,
            17_570_522_301_635_768_299,
            vec![(1, 13, None, 0.0), (2, 10, Some(22), 2.941464843606132), (3, 17, Some(22), 0.0)],
        ),
        (
            "a group's other sensor out of reach of one that came to its merge",
            6,
            2_166_654_484_198_954_196,
            vec![
                (0, 0, Some(11), 0.0),
                (1, 21, None, 0.0),
                (2, 13, Some(98), 6.045336704368587),
                (3, 10, Some(98), 0.0),
                (4, 53, None, 0.0),
                (5, 21, None, 3.318868945067196),
            ],
        ),
    ];
    for (name, n, seed, events) in cases {
        let lives = lives_of(events);
        if let Err(why) = perfect_links(n, seed, &lives) {
            panic!("{name}: {why}");
        }
    }
}

/// Timelines under faults the generated property found, rebuilt (in the suite).
/// - 41 sensors, target 0 gone in round 76, the round a crashed sensor came back: its
///   neighbours' beacons of the round before still named group 0, it took that group and,
///   knowing no change from before its restart, stayed in it for ever. A restarted sensor takes
///   only a group whose target it senses.
/// - 109 sensors, targets 1 and 3 in round 3, target 2 in round 113, a sensor crashed in round 12
///   and back in 42, 22 % loss: the restarted sensor knew nothing of target 3's split and went
///   on with target 2's as soon as it came; its group's neighbours, beginning target 3's split,
///   took it for left behind and ended theirs at once (46/27/18/18 against 28/27/27/27). A
///   neighbour in a later session makes a sensor left behind only when none is still in an
///   earlier one, and a sensor follows a neighbour into a later session only if no change it
///   has still to deal with comes first.
/// - 168 sensors, targets 2 and 3 in round 1, 1 in round 3, 2 gone in round 86 before its
///   split won; a sensor crashed in round 48 and back in 78 (it knew target 2's vanishing but
///   none of the splits before): admitted into group 2, it went on with target 2's merge while
///   the others lingered on the split that made the group. Group 2's sensors that began target
///   3's split saw a neighbour in a later session and only lingering ones besides, took
///   themselves for left behind and ended it with nothing moved (56/42/70 against 56 each). A
///   neighbour that came into the group by an earlier session, and says so while it lingers,
///   has this one still to come.
/// - 183 sensors, target 4 in round 10 (gone at 138), 3 at 29, 1 at 62, 5 from 75 to 77, 2 at
///   91; duplicates, delays of up to 5 rounds, reordering: target 2's split took 10 of group 3's
///   37 sensors while target 5's merge, part after part, had still to send group 3 its 9, and
///   group 3 kept them (46/46/47/44 against 46/46/46/45). A group gives only once the earlier
///   changes' sessions that bring it sensors are over (docs/protocol.md, "Waiting for what is
///   owed").
/// - 132 sensors, targets 2 and 3 in round 71, 0 and 1 gone in 119, one sensor down from round
///   22: group 2's split towards target 3 waited for the splits that made the group, and by
///   then the merges' remainders had come into it; its 26 sensors of the change lay in pieces
///   of 7, 13 and 6 that only the 11 newcomers linked, none counted more than the 22 it
///   keeps, and the session ran out with nothing moved (37/29/32/33 against 33 each). The
///   newcomers pass the session on.
/// - 45 sensors, target 0 gone at 66, 1 from 1 to 32, 3 and 4 at 10, 2 at 29; 18 % loss, two
///   sensors down for good from rounds 1 and 10: three sensors that came into group 0 by
///   target 1's merge went on with the group's own merge while the others still had target
///   2's split to do, and a sensor of the split whose only neighbours of the group they were
///   took itself for left behind and ended it; the split gave nothing (12/15/16 against 15
///   each). A newcomer's own changes wait for the group's sessions of earlier changes.
/// - 85 sensors, target 4 from 1 to 128, 3 at 3, 1 from 10 to 11, 2 at 33; two sensors down
///   from rounds 67 and 76, back 30 rounds later: one of them, back in group 4, knew only
///   target 4's vanishing and began 4's merge while the group still had target 2's split to
///   do; the sensors that came into group 4 by the remainder of target 1's merge took
///   themselves for left behind beside it and ended the split with nothing moved, and the
///   merge sent the surplus to group 3 (29/21/35 against 29/28/28). A restarted sensor's own
///   changes wait for its group's sessions of changes from before its restart, and a merge's
///   last part brings its remainder into the group as a receiver's session does.
/// - 152 sensors, target 0 gone at 28, 1 at 7, 2 from 10 to 127, 3 at 29; 4 % loss, one
///   sensor down from 66 to 96: back in group 0, whose target had gone, it found no group to
///   adopt (none of its neighbours' targets was sensed), took part in group 0's sessions and
///   came into group 2 by its merge, and 330 rounds after its restart adopted a neighbour's
///   group 1 in the middle of target 2's merge, which it had begun alone: no seed won in three
///   attempts and the remainder took all of group 2 (52/100 against 76/76). A restarted
///   sensor that takes part in a session of its group has a group.
/// - 33 sensors, targets 1 to 4 in round 1, 4 gone in round 2, 3 in round 39; 22 % loss, three
///   sensors down for good from rounds 3, 12 and 21, all of group 0: target 4's merge began
///   before the splits that owed it sensors had given them (they waited for the group's earlier
///   sessions), and its first part, back to group 0, counted no more than the later parts
///   keep, and ended with nothing (6/11/13 against 11 each). A merge's part wins with a
///   majority of its nominal donor.
/// - 171 sensors, target 1 at 15, 2 from 17 to 168, 3 at 17, 4 at 33; 17 % loss, duplicates;
///   one sensor down from 113 to 143: back in the group that target 2's split grew, it
///   lingered with its mates on that split and then began target 2's merge, the only change
///   it knew, while the group still had target 3's split to do; that split, counted without
///   it, never won in three attempts (34/44/37/56 against 43/43/43/42). A sensor's own
///   changes wait while a neighbour of its group lingers on a session of a change it cannot
///   know of.
/// - 184 sensors, target 4 at 10, 1 from 13 to 130, 2 from 25 to 94, 5 at 25, 3 at 82; 23 %
///   loss, duplicates; two sensors down for good from rounds 39 and 48: a sensor of group 2
///   admitted late in the second part of target 2's merge joined group 1 after the part had
///   ended, then began the merge's third part as its donor would, ended it at once beside
///   group 1's neighbours in a later session, and its `Done` ended the part for group 2:
///   nothing went to group 3 and the remainder took it (45/40/45/52 against 46 each). Only
///   the donor's sensors go on with a merge's next part.
/// - 104 sensors, targets 1 from 10 to 11, 2 from 10 to 119, 4 at 13, 3 at 53, 5 at 57; 20 %
///   loss; two sensors down for good from rounds 1 and 10: three sensors of group 3's split
///   towards target 5 lingered as a pocket of three touching group 5, linked to the rest of
///   group 3 only through sensors that target 2's merge had just brought in, and went over
///   (23/29 against 26/26). A pocket with a donor neighbour outside the session is open.
/// - 28 sensors, target 3 at 1, 1 from 89 to 275, 2 from 89 to 90, 4 at 97; two sensors down
///   for good from rounds 11 and 20, no link faults: target 3's split admitted the two crashed
///   sensors (held in the seed's count), so group 3 began two short, and its later gifts, and
///   group 1's, fell short: group 4 ended with 5 (10/11/5 against 10/9/9). A seed admits held
///   sensors only after every other.
/// - 32 sensors, target 2 at 10, 1 at 13, 0 and 2 gone at 114; 23 % loss; two sensors down
///   from rounds 130 and 139, back 30 rounds later: back in group 0 (they knew neither
///   vanishing), they took part in 0's merge and came into group 2 by its remainder, which had
///   already joined group 1; they counted as settled there the round before they would have
///   taken a group (sensors 18 and 28 tracked no target). A sensor in the group of a target
///   that is gone while others are tracked is not settled.
/// - 181 sensors, targets 3 and 4 at 1, 2 at 13, 1 at 21; 15 % loss, duplicates, delays of up
///   to 4; two sensors down from 93 and 102, back 30 rounds later: the seed of group 4's split
///   towards target 2 named a son whose `Grow` was lost; the son, admitted, took for father a
///   neighbour that had only overheard the growth and reported to no one, and the seed, which
///   took the son for handled by that father, ended the growth with six of fifteen joined
///   (37/27/36/36/45 against 37/36/36/36/36). A sensor that only overheard the growth becomes a
///   son of the sensor it overheard once it passes the admission on, and a father counts a son
///   as handled elsewhere only by a father that reports. The same in 61 sensors (targets 2 and
///   3 at 10, 0 gone at 11 as 1 appears, 3 gone at 12; 17 % loss): the first part of target
///   3's merge moved two of ten (23/38 against 31/30).
/// - 131 sensors, target 4 at 1, 2 and 3 at 7, 1 from 21 to 22, 3 gone at 22, 0 at 67, 5 at
///   69; 13 % loss, duplicates, delays of up to 4: group 4's split towards target 5 waited two
///   attempts for target 0's merge to send it its remainder, and in the last attempt, holding
///   no more than it keeps, ended with nothing as the remainder came (44/65/22 against
///   44/44/43). A seed does not end a session with nothing to give while it hears of what is
///   owed, in any attempt.
/// - 127 sensors, targets 2 and 5 at 10, 4 from 43 to 163, 3 from 79 to 117, 1 from 82 to
///   186; 25 % loss, delays of up to 5; three sensors down for good from rounds 50, 59 and 68:
///   the sessions ran 1 800 rounds behind the events; target 3's merge sent its part to
///   group 4 after group 4's own merge had run (group 4 never neighboured group 3, so it
///   never heard that it was owed the part), and the four sensors it brought ran group 4's
///   merge alone, which they could not win; group 1, owed a part of it, waited two attempts
///   of its own merge, whose best candidate had come into the group late, and its sensors
///   ended the last attempt 300 rounds into it with nothing moved (29/42/53 against
///   43/42/42). Every sensor but the best candidate ends the election half an attempt later,
///   as it ends each attempt.
/// - 116 sensors, target 3 from 1 to 38, 2 and 5 at 2, 1 from 37 to 38, 4 at 45; duplicates,
///   delays of up to 5; two sensors down from rounds 1 and 10, back 30 rounds later: group 0
///   began its split towards target 4 holding no more than it keeps, as target 3's merge had
///   still to send it its part, and ended it with nothing after an attempt; no sensor of group
///   0 neighboured group 3, so none heard that the group was owed; the part came 40 rounds
///   later and stayed (39/29/19/29 against 29 each). A seed knows from the changes it
///   observed which earlier merges owe its group a part, and its count tells it which have
///   come.
/// - 44 sensors, targets 1 and 4 from 1 to 71, 5 at 1, 3 from 13 to 48, 2 from 47 to 48;
///   three sensors down for good from rounds 1, 10 and 19: the groups, of 7 to 11 sensors,
///   were all short of their nominal sizes. Each seed waited for the sessions its group was
///   owed until its election's last attempt, also for those that brought it nothing (their
///   donors short too), so the waits chained and ran out before what they waited on came;
///   and a short merge gave its first parts their whole due, leaving too few for a majority
///   of the next part's base, whose parts then ran out one after another (15/26 against
///   22/22). The groups' progress is gossiped, so a seed stops waiting for a session that is
///   over; a merge's part leaves the next one a majority.
/// - 34 sensors, targets 1 and 5 at 1, 4 at 53, 2 at 57, 3 at 65, all but 0 and 5 gone at
///   74; three down for good: two newcomers that target 1's merge brought into group 4, next
///   to no other sensor of it, began group 4's merge while the group still had two splits to
///   give in; the group came to the merge in its last attempt and ran it out (11/20 against
///   17/17). A newcomer waits until its group's progress shows the sessions of the changes
///   before it came in over.
/// - 127 sensors, target 3 from 1 to 2, 2 at 79, 1 at 109; delays of up to 3; one sensor down
///   from round 78 to 108: back, it knew only target 1's appearance and began that split while
///   the group had target 2's still to run; its neighbours, in target 2's split beside no
///   other, took themselves for left behind and followed it, and the group skipped target 2's
///   split (106/21/0 against 43/42/42). A sensor is left behind only once its group's
///   progress shows the session finished.
#[test]
fn rebuilt_timelines_under_faults_end_with_the_shares() {
    let cases: [(&str, usize, u64, Vec<Event>, Faults); 22] = [
        (
            "a sensor that comes back as its group's target vanishes",
            41,
            3_829_009_855_516_150_670,
            vec![(0, 0, Some(76), 0.0), (1, 1, None, 0.0), (2, 1, Some(2), 0.0)],
            Faults {
                loss: 0.0,
                duplicate: 0.0,
                max_delay: 1,
                reorder: false,
                crashes: 3,
                crash_round: 28,
                restart: true,
            },
        ),
        (
            "a restarted sensor that missed a split",
            109,
            3_117_374_769_981_380_876,
            vec![(1, 3, None, 3.7703576107352355), (2, 113, None, 0.0), (3, 3, None, 0.0)],
            Faults {
                loss: 0.22041617699458435,
                duplicate: 0.0,
                max_delay: 1,
                reorder: true,
                crashes: 1,
                crash_round: 12,
                restart: true,
            },
        ),
        (
            "a sensor that lingers on the session it came into the group by",
            168,
            3_355_103_502_078_342_257,
            vec![(1, 3, None, 0.0), (2, 1, Some(86), 0.0), (3, 1, None, 0.0)],
            Faults {
                loss: 0.09269300842731958,
                duplicate: 0.146550642229354,
                max_delay: 2,
                reorder: false,
                crashes: 2,
                crash_round: 48,
                restart: true,
            },
        ),
        (
            "a split while a merge still owes the donor its part",
            183,
            5_101_007_867_703_849_682,
            vec![
                (1, 62, None, 0.7413150852867106),
                (2, 91, None, 1.0335056713983561),
                (3, 29, None, 4.290057925478668),
                (4, 10, Some(138), 5.080664342673177),
                (5, 75, Some(77), 1.0934551920575588),
            ],
            Faults {
                loss: 0.006916936094601076,
                duplicate: 0.13428727700183307,
                max_delay: 5,
                reorder: true,
                crashes: 0,
                crash_round: 72,
                restart: false,
            },
        ),
        (
            "newcomers that link a split's sensors",
            132,
            9_564_058_564_580_082_486,
            vec![
                (0, 0, Some(119), 0.0),
                (1, 13, Some(119), 1.181712742008039),
                (2, 71, None, 0.0),
                (3, 71, None, 0.0),
                (4, 1, None, 3.42891945025166),
                (5, 13, None, 0.0),
            ],
            Faults {
                loss: 0.0,
                duplicate: 0.0,
                max_delay: 0,
                reorder: false,
                crashes: 1,
                crash_round: 22,
                restart: false,
            },
        ),
        (
            "newcomers that go on with their group's later change",
            45,
            4_559_499_488_444_534_579,
            vec![
                (0, 0, Some(66), 0.0),
                (1, 1, Some(32), 2.281892116586682),
                (2, 29, None, 2.053692114461053),
                (3, 10, None, 0.9347472874103159),
                (4, 10, None, 1.876017197810094),
            ],
            Faults {
                loss: 0.1769284155606087,
                duplicate: 0.0,
                max_delay: 1,
                reorder: false,
                crashes: 2,
                crash_round: 1,
                restart: false,
            },
        ),
        (
            "a restarted sensor that began its group's merge before the group's split",
            85,
            11_133_747_928_933_522_971,
            vec![
                (1, 10, Some(11), 0.41604021422749654),
                (2, 33, None, 0.0),
                (3, 3, None, 0.0),
                (4, 1, Some(128), 5.632107881905988),
            ],
            Faults {
                loss: 0.0,
                duplicate: 0.0,
                max_delay: 0,
                reorder: false,
                crashes: 2,
                crash_round: 67,
                restart: true,
            },
        ),
        (
            "a restarted sensor that adopted another group in the middle of a session",
            152,
            17_578_418_302_314_757_680,
            vec![(0, 0, Some(28), 0.0), (1, 7, None, 5.885123209155518), (2, 10, Some(127), 0.0), (3, 29, None, 0.0)],
            Faults {
                loss: 0.038623219035159494,
                duplicate: 0.0,
                max_delay: 3,
                reorder: false,
                crashes: 1,
                crash_round: 66,
                restart: true,
            },
        ),
        (
            "a merge whose donor holds less than its nominal size",
            33,
            10_897_240_364_434_299_196,
            vec![
                (1, 1, None, 4.213649349111076),
                (2, 1, None, 0.6773214446292067),
                (3, 1, Some(39), 2.62153517007935),
                (4, 1, Some(2), 3.823361760610945),
            ],
            Faults {
                loss: 0.216813263204758,
                duplicate: 0.0,
                max_delay: 1,
                reorder: false,
                crashes: 3,
                crash_round: 3,
                restart: false,
            },
        ),
        (
            "a restarted sensor that went on while its mates lingered",
            171,
            5_029_477_526_165_940_770,
            vec![
                (1, 15, None, 5.245293340052225),
                (2, 17, Some(168), 2.465479814424534),
                (3, 17, None, 3.9944287545309716),
                (4, 33, None, 0.0),
            ],
            Faults {
                loss: 0.17306984727474825,
                duplicate: 0.09171169179148037,
                max_delay: 0,
                reorder: false,
                crashes: 1,
                crash_round: 113,
                restart: true,
            },
        ),
        (
            "a sensor admitted late that went on with the merge's next part",
            184,
            383_864_366_952_223_745,
            vec![
                (1, 13, Some(130), 1.0197112398242216),
                (2, 25, Some(94), 4.294969065556764),
                (3, 82, None, 5.613279264963254),
                (4, 10, None, 5.192009728388953),
                (5, 25, None, 2.346921093421806),
            ],
            Faults {
                loss: 0.2328471360613038,
                duplicate: 0.18193853774789,
                max_delay: 1,
                reorder: false,
                crashes: 2,
                crash_round: 39,
                restart: false,
            },
        ),
        (
            "a pocket linked to its donor by newcomers",
            104,
            14_273_379_634_697_802_346,
            vec![
                (1, 10, Some(11), 1.2242181349875898),
                (2, 10, Some(119), 3.847186676141823),
                (3, 53, None, 3.2028388996064896),
                (4, 13, None, 2.5950946377379887),
                (5, 57, None, 5.135373664620573),
            ],
            Faults {
                loss: 0.19701545222595632,
                duplicate: 0.03267125550269117,
                max_delay: 2,
                reorder: false,
                crashes: 2,
                crash_round: 1,
                restart: false,
            },
        ),
        (
            "a split that admitted crashed sensors",
            28,
            7_684_157_893_129_666_421,
            vec![(1, 89, Some(275), 0.0), (2, 89, Some(90), 0.0), (3, 1, None, 1.3718212503383915), (4, 97, None, 0.0)],
            Faults {
                loss: 0.0,
                duplicate: 0.0,
                max_delay: 0,
                reorder: false,
                crashes: 2,
                crash_round: 11,
                restart: false,
            },
        ),
        (
            "sensors back in a group whose target was gone",
            32,
            12_938_633_605_242_358_771,
            vec![(0, 0, Some(114), 0.0), (1, 13, None, 3.140379195454193), (2, 10, Some(114), 0.0)],
            Faults {
                loss: 0.2308094310926817,
                duplicate: 0.0,
                max_delay: 1,
                reorder: false,
                crashes: 2,
                crash_round: 130,
                restart: true,
            },
        ),
        (
            "a son that took for father a sensor that reports to no one",
            181,
            248_055_721_065_091_859,
            vec![
                (1, 21, None, 0.0),
                (2, 13, None, 0.5984203060168517),
                (3, 1, None, 2.1935232482269997),
                (4, 1, None, 4.24924172666136),
            ],
            Faults {
                loss: 0.14941748911558453,
                duplicate: 0.18021046790617787,
                max_delay: 4,
                reorder: false,
                crashes: 2,
                crash_round: 93,
                restart: true,
            },
        ),
        (
            "a split that ended with nothing as its remainder came",
            131,
            6_408_000_308_431_038_444,
            vec![
                (0, 0, Some(67), 0.0),
                (1, 21, Some(22), 2.514589044577721),
                (2, 7, None, 0.0),
                (3, 7, Some(22), 1.890312756523177),
                (4, 1, None, 0.0),
                (5, 69, None, 0.0),
            ],
            Faults {
                loss: 0.13396108733913228,
                duplicate: 0.06110572250044204,
                max_delay: 4,
                reorder: false,
                crashes: 0,
                crash_round: 1,
                restart: false,
            },
        ),
        (
            "a merge's part whose growth a lost admission cut short",
            61,
            7_456_307_908_788_204_929,
            vec![
                (0, 0, Some(11), 0.0),
                (1, 11, None, 1.9198824530656753),
                (2, 10, None, 0.3616421427982682),
                (3, 10, Some(12), 3.655521484972489),
            ],
            Faults {
                loss: 0.1682455262306298,
                duplicate: 0.0,
                max_delay: 0,
                reorder: false,
                crashes: 0,
                crash_round: 1,
                restart: false,
            },
        ),
        (
            "a merge's last attempt cut short",
            127,
            3_431_729_765_946_447_056,
            vec![
                (1, 82, Some(186), 5.404614007477259),
                (2, 10, None, 2.545373697395444),
                (3, 79, Some(117), 4.534796904019476),
                (4, 43, Some(163), 1.486742577025293),
                (5, 10, None, 2.128980860380011),
            ],
            Faults {
                loss: 0.25013508062526146,
                duplicate: 0.029012751452983696,
                max_delay: 5,
                reorder: false,
                crashes: 3,
                crash_round: 50,
                restart: false,
            },
        ),
        (
            "a merge that owes a part to a group it never neighbours",
            116,
            3_852_005_949_863_483_074,
            vec![
                (1, 37, Some(38), 0.0),
                (2, 2, None, 4.968870014573483),
                (3, 1, Some(38), 3.3138867312245206),
                (4, 45, None, 5.244481151124288),
                (5, 2, None, 0.22828395874288737),
            ],
            Faults {
                loss: 0.0,
                duplicate: 0.08992978672066161,
                max_delay: 5,
                reorder: false,
                crashes: 2,
                crash_round: 1,
                restart: true,
            },
        ),
        (
            "a small network whose groups all run short",
            44,
            6_524_305_567_247_042_079,
            vec![
                (1, 1, Some(71), 0.0),
                (2, 47, Some(48), 0.0),
                (3, 13, Some(48), 0.0),
                (4, 1, Some(71), 0.0),
                (5, 1, None, 0.0),
            ],
            Faults::down_for_good_from_round_one(3),
        ),
        (
            "newcomers that no sensor of their group neighbours",
            34,
            15_099_365_592_575_986_193,
            vec![
                (1, 1, Some(74), 0.39629423823297966),
                (2, 57, Some(74), 0.0),
                (3, 65, Some(74), 4.250931540164288),
                (4, 53, Some(74), 1.4885979871244286),
                (5, 1, None, 4.977630933984907),
            ],
            Faults::down_for_good_from_round_one(3),
        ),
        (
            "a restarted sensor ahead of its group",
            127,
            1_904_095_043_651_944_802,
            vec![(1, 109, None, 0.0), (2, 79, None, 0.0), (3, 1, Some(2), 4.634700000204928)],
            Faults { max_delay: 3, crash_round: 78, restart: true, ..Faults::down_for_good_from_round_one(1) },
        ),
    ];
    for (name, n, seed, events, f) in cases {
        let lives = lives_of(events);
        if let Err(why) = under_faults(n, seed, &lives, &f) {
            panic!("{name}: {why}");
        }
    }
}

/// A generated timeline (109 sensors, targets 2 and 4 in round 10, 4 gone in 21, 0 in 45, 1
/// appearing in 89, 3 from 115 to 282; the sensor that became the seed crashed in round 75 and
/// back in 105; 22 % loss, duplicates, reordering): sensor 39's only `Grown` to its father 71
/// was lost, and 71's acknowledgement bit of 39 was set by son 103 (ids 64 apart), so 39 never
/// reported again and the first growth ended only at its deadline (`attempt_rounds`, 600), 584
/// rounds after the win. A son's report goes again every `STALE_RETRIES` retries while its
/// father's digest says it still grows, acknowledged or not. (Where the timeline ends is
/// another matter: docs/protocol.md, "Known limits".)
#[test]
fn a_report_whose_acknowledgement_another_son_set_goes_again() {
    let lives = lives_of(vec![
        (0, 0, Some(45), 0.0),
        (1, 89, None, 1.0852237886321137),
        (2, 10, None, 3.7703576107352355),
        (3, 115, Some(282), 4.175329152976927),
        (4, 10, Some(21), 5.068182445709194),
    ]);
    let (n, seed) = (109, 14_255_118_209_276_339_200);
    let graph = Graph::lattice(n, seed);
    let mut h = harness(&graph, &lives, seed);
    h.links(0.22041617699458435, 0.1182971920434107, 1, true).crash(AgentId::of_index(97), 75, Some(105));
    let out = h.run_until_settled(12000);
    let (won, over) = (out.won.expect("a win"), out.first_growth_over.expect("the growth ends"));
    assert!(over - won < 200, "the first growth took {} rounds (won in {won})", over - won);
}

/// 138 sensors, target 4 from 1 to 96, 1 and 5 at 21, 3 from 54 to 58, 2 from 57 to 96, 0
/// gone at 96; 25 % loss, delays of up to 5, one sensor down for good from round 1. 23 of group 4's sensors began its merge at rounds
/// 987 to 1 000, while the merges of 0 and 2 still owed the group parts, and their election
/// ran its attempts while they waited; the 23 that those parts brought came in between 2 100
/// and 2 816 and joined it in its last attempt. The seed, one of them, won the part towards
/// group 1 at round 3 063; the first 23 ran their election out at 3 087 to 3 094, and their
/// `Done` ended the session for 27 sensors before the news of the win reached them: they
/// joined the merge's last group (65/72 against 69/69). A run-out election's `Done` ends no
/// one else's session now (docs/protocol.md, "One sensor's round", step 1).
#[test]
fn a_merge_won_at_the_end_of_its_election_gives_its_part() {
    let lives = lives_of(vec![
        (0, 0, Some(96), 0.0),
        (1, 21, None, 4.359717680652281),
        (2, 57, Some(96), 0.0),
        (3, 54, Some(58), 4.732024096756135),
        (4, 1, Some(96), 0.45779882473775063),
        (5, 21, None, 0.0),
    ]);
    let f = Faults { loss: 0.254461084793287, max_delay: 5, ..Faults::down_for_good_from_round_one(1) };
    assert_under_faults(138, 10_817_102_133_278_693_344, &lives, &f);
}

/// 44 sensors, three down for good from round 1, delays of up to 3, no loss; target 0 from 0
/// to 40, 1 from 50 to 51, 2 from 10, 3 from 22, 4 from 21 to 51, 5 from 57. Target 0's merge
/// ran its last grown part (to group 3) with the four sensors group 0 had left, and all four
/// joined: no sensor of group 0 was left to tell that the part was finished, so group 4, which
/// waited for the merge's remainder, waited through its whole election (2 200 rounds), the
/// waits after it chained, and the splits towards target 5 ran out before their owed parts
/// came: `2:17 3:24 5:0` against 15, 15 and 14. A sensor that a session took into the
/// receiver tells its donor's progress too (docs/protocol.md, "Messages").
#[test]
fn six_targets_on_a_small_network_with_three_down_end_with_the_shares() {
    let lives = lives_of(vec![
        (0, 0, Some(40), 0.0),
        (1, 50, Some(51), 5.252211306285338),
        (2, 10, None, 0.0),
        (3, 22, None, 0.0),
        (4, 21, Some(51), 0.0),
        (5, 57, None, 0.0),
    ]);
    let f = Faults { max_delay: 3, ..Faults::down_for_good_from_round_one(3) };
    assert_under_faults(44, 2_017_394_401_184_081_363, &lives, &f);
}

/// 165 sensors, target 2 from round 10, 1 from 23; delays of up to 2, sensor 134 down for good
/// at round 69. The seed won at 82 on a count that still held 134 (its father's recount had
/// not climbed to the seed yet) and admitted it, and sensor 158, whose only link to the
/// receiver was 134; 158 waited for its admission to take it somewhere it could join, and
/// the growth ran to its deadline (600 rounds) with 80 of 82 moved (56/55/53 against 55
/// each). A flock takes such a sensor to the receiver (it heads for the receiver's target);
/// the harness now links it there as the flock would ([`Harness::gather`]).
#[test]
fn a_sensor_admitted_behind_a_crashed_one_flies_to_the_receiver() {
    let lives = lives_of(vec![(0, 0, None, 0.0), (1, 23, None, 0.0), (2, 10, None, 2.759987672328721)]);
    let f = Faults { max_delay: 2, crash_round: 69, ..Faults::down_for_good_from_round_one(1) };
    assert_under_faults(165, 5_666_471_539_972_905_330, &lives, &f);
}

/// 124 sensors, targets 4 and 5 from round 1 (gone at 92 and 123), 2 from 17, 3 from 77 to
/// 123, 1 from 91 to 188; 5 % loss, 19 % duplicates, delays of up to 5, one sensor down for
/// good at round 70. Group 1's first 4 sensors began its merge at round 650; the sessions that
/// brought the other 37 ran until round 2 600, and the election ran out for the first ones
/// before it could win: they joined the merge's last group, and group 0 never got its part
/// (`0:42 2:81` against 62 each). The election's clock stands still while a sensor hears of
/// an earlier change's session still bringing sensors to its donor, up to those changes'
/// deadline (docs/protocol.md, "Waiting for what is owed").
#[test]
fn a_merge_whose_sensors_come_over_two_thousand_rounds_gives_its_part() {
    let lives = lives_of(vec![
        (0, 0, None, 0.0),
        (1, 91, Some(188), 5.478866158768369),
        (2, 17, None, 1.1188539946760423),
        (3, 77, Some(123), 1.0039505070651742),
        (4, 1, Some(92), 0.5702864625974979),
        (5, 1, Some(123), 3.084772931160799),
    ]);
    let f = Faults {
        loss: 0.05491856123275441,
        duplicate: 0.19308481640877825,
        max_delay: 5,
        crash_round: 70,
        ..Faults::down_for_good_from_round_one(1)
    };
    assert_under_faults(124, 13_790_635_385_688_482_647, &lives, &f);
}

/// 15 sensors, target 0 until round 20, 2 from 1 to 38, 3 from 1 to 2, 1 from 37; one
/// sensor down at round 1 and back at 31. Back, it took part in group 0's split towards
/// target 2 and stayed in group 0 after it: it never knew that target 0 had vanished, and no
/// group it could adopt had a sensor yet. Group 2's split towards target 1 took it for a
/// sensor of group 0 still to merge into group 2, and waited for it while its election's
/// clock stood still: the network never settled. Group 0's progress shows its merge over,
/// and then such a sensor owes nothing (docs/protocol.md, "Waiting for what is owed").
#[test]
fn a_restarted_sensor_left_in_a_vanished_group_is_owed_for_nothing() {
    let lives = lives_of(vec![
        (0, 0, Some(20), 0.0),
        (1, 37, None, 0.0),
        (2, 1, Some(38), 0.0),
        (3, 1, Some(2), 3.0308366141268275),
    ]);
    let f = Faults { restart: true, ..Faults::down_for_good_from_round_one(1) };
    assert_under_faults(15, 3_181_875_813_686_424_099, &lives, &f);
}
