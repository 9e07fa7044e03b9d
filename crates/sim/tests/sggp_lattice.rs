//! SGGP on fixed graphs, without physics ([`flock_sim::harness`]): random connected
//! α-lattice-like networks of 20 to 300 sensors, a new target at a random place, perfect or
//! faulty links (the runtimes' own fault layer). The protocol must give the new group exactly
//! its share (but for sensors that went over from a pocket the growth left), keep both groups
//! connected, never put a sensor in two groups and act on one seed per attempt.

use flock_proto::sggp::border::INTERIOR_NEIGHBOURS;
use flock_proto::sggp::quota::split_share;
use flock_proto::{AgentId, SggpConfig, TargetId};
use flock_sim::harness::{Graph, Harness, Lcg, Outcome};
use proptest::prelude::*;
use std::collections::BTreeSet;

/// The round the new target appears.
const EPOCH: u64 = 1;

/// The new group's share in a network of `n`.
fn new_group_share(n: usize) -> usize {
    let share = split_share(n, &[TargetId(0)], TargetId(1), TargetId(0)).expect("one group gives half");
    share.before - share.keep
}

/// A harness on `graph` whose new target 1 appears at `target` in round [`EPOCH`].
fn split(graph: &Graph, target: flock_core::Vec2, seed: u64) -> Harness {
    let mut harness = Harness::new(graph.clone(), seed);
    harness.target_appears(TargetId(1), target, EPOCH);
    harness
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn a_split_on_perfect_links_gives_exactly_the_share_and_keeps_both_groups_connected(
        n in 20usize..300, seed in any::<u64>(), angle in 0.0f64..std::f64::consts::TAU, distance in 40.0f64..300.0,
    ) {
        let graph = Graph::lattice(n, seed);
        let out = split(&graph, graph.point_at(angle, distance), seed).run_until_settled(4000);
        prop_assert!(out.settled, "the split did not finish");
        let (new, old) = (out.members(TargetId(1)), out.members(TargetId(0)));
        // Exact, but for sensors the growth left apart that went over (a pocket, or one alone:
        // no split keeps both groups connected and the sizes exact on every graph,
        // docs/protocol.md, "Faults"; 298 sensors: one went over, 150 against 149).
        let share = new_group_share(n);
        prop_assert!(new.len().abs_diff(share) <= out.went_over.len(),
            "{} in the new group, share {}, {} went over", new.len(), share, out.went_over.len());
        prop_assert_eq!(old.len() + new.len(), n, "every sensor in exactly one of the two groups");
        prop_assert!(graph.connected(&new), "the new group is disconnected");
        prop_assert!(graph.connected(&old), "the donor is disconnected: {:?}", graph.components(&old).iter().map(|c| c.len()).collect::<Vec<_>>());
        prop_assert_eq!(out.seeds.len(), 1, "seeds: {:?}", out.seeds);
        let diameter = graph.hop_diameter() as u64;
        // Election there and back (2 × eccentricity of the seed) then growth (its radius); a
        // sensor that goes over does so once it stops lingering.
        let config = SggpConfig::for_network(n);
        let lingering = if out.went_over.is_empty() { 0 } else { config.linger_rounds + config.presence_rounds };
        prop_assert!(out.last_join - EPOCH <= 3 * diameter + 10 + lingering,
            "the last sensor joined {} rounds after the event; hop diameter {}", out.last_join - EPOCH, diameter);
        prop_assert!(out.messages <= 4 * n, "{} protocol messages for {} sensors", out.messages, n);
    }

    #[test]
    fn faulty_links_and_crashes_never_break_safety(
        n in 20usize..200, seed in any::<u64>(), angle in 0.0f64..std::f64::consts::TAU, loss in 0.0f64..0.3,
        duplicate in 0.0f64..0.3, max_delay in 0u64..5, reorder in any::<bool>(), crashes in 0usize..4,
        crash_round in 1u64..60,
    ) {
        let graph = Graph::lattice(n, seed);
        let mut harness = split(&graph, graph.point_at(angle, 120.0), seed);
        harness.links(loss, duplicate, max_delay, reorder);
        let mut rng = Lcg(seed ^ 77);
        for k in 0..crashes {
            harness.crash(AgentId::of_index(rng.below(n)), crash_round + 7 * k as u64, None);
        }
        let out = harness.run_until_settled(6000);
        let new = out.members(TargetId(1));
        let dead = out.alive.iter().filter(|a| !**a).count();
        // A sensor a crash left alone, with no live neighbour of its group, goes over to the
        // new group it reaches once its session is over: beyond the share, but not cut off.
        let alone = |s: &AgentId| graph.edges[s.index()].iter().all(|&j| !out.alive[j] || out.groups[j] != TargetId(0));
        let went_over = out.moved_outside_sessions.iter().filter(|s| alone(s)).count();
        prop_assert!(new.len() <= new_group_share(n) + went_over, "the new group grew past its share: {} ({} went over)", new.len(), went_over);
        let attempts: BTreeSet<u16> = out.seeds.iter().map(|s| s.0).collect();
        prop_assert_eq!(attempts.len(), out.seeds.len(), "two seeds in one attempt: {:?}", out.seeds);
        prop_assert!(out.settled, "the split did not finish ({} dead)", dead);
        prop_assert_eq!(out.groups.iter().zip(&out.alive).filter(|(g, a)| **a && g.0 > 1).count(), 0);
        // How close to the exact size the split comes under crashes, and whether both groups
        // stay connected, is measured by `flock study faults` (docs/results.md), not asserted
        // here.
    }
}

/// A crash during the election leaves sensor 58 a dead end of the cut level (its neighbours:
/// 38 of the same level, 50 of a lower one): kept while 38 is admitted, it would be alone
/// among the new group. The sensors farthest from the seed within a level go first.
#[test]
fn a_dead_end_of_the_cut_level_goes_with_the_new_group() {
    let (n, seed, angle) = (70usize, 6780987298095172571u64, 0.6047646809338106f64);
    let graph = Graph::lattice(n, seed);
    let mut harness = split(&graph, graph.point_at(angle, 120.0), seed);
    let out = harness.crash(AgentId(26), 1, None).crash(AgentId(46), 8, None).run_until_settled(6000);
    let (old, new) = (out.members(TargetId(0)), out.members(TargetId(1)));
    assert_eq!(graph.edges[58], vec![38, 46, 50], "the network this test was written for");
    assert_eq!(new.len(), new_group_share(n), "the first win gives the whole share, the crashed stay in the donor");
    assert!(graph.connected(&old), "donor apart: {:?}", graph.components(&old));
    assert!(graph.connected(&new), "new group apart: {:?}", graph.components(&new));
}

/// The split of a network of `n` finished, the new group has its share (a crashed sensor
/// stays in the donor), and the last sensor joined within one attempt's rounds of the event.
fn assert_share_moved_within_an_attempt(n: usize, out: &Outcome) {
    let attempt_rounds = SggpConfig::for_network(n).attempt_rounds;
    assert!(out.settled, "n = {n}: the split did not finish");
    assert!(
        out.last_join - EPOCH < attempt_rounds,
        "n = {n}: the last sensor joined {} rounds after the event (an attempt lasts {attempt_rounds})",
        out.last_join - EPOCH
    );
    assert_eq!(out.members(TargetId(1)).len(), new_group_share(n), "n = {n}: sizes");
}

/// The best candidate crashing during the election: the sensors next to it stop hearing it
/// and begin another attempt at once, rather than waiting out the attempt while its wave loops
/// through the network (hops counted to infinity).
#[test]
fn a_crashed_best_candidate_is_replaced_without_waiting_out_the_attempt() {
    for (n, seed, angle) in [(80usize, 11u64, 0.4f64), (150, 12, 2.5), (40, 13, 4.4)] {
        let graph = Graph::lattice(n, seed);
        let target = graph.point_at(angle, 120.0);
        let calm = split(&graph, target, seed).run_until_settled(4000);
        let &(_, first_seed) = calm.seeds.first().expect("a seed without faults");
        let out = split(&graph, target, seed).crash(first_seed, EPOCH + 4, None).run_until_settled(4000);
        assert!(out.seeds.iter().all(|&(_, s)| s != first_seed), "n = {n}: the crashed sensor acted as seed");
        assert_share_moved_within_an_attempt(n, &out);
    }
}

/// The anchor (the border sensor farthest from the new target) crashing during the election:
/// the hops from it would count to infinity through the cycles of the graph, every hop a new
/// growth key and a recount, and under loss and delay the attempt would not be won before its
/// deadline; the sensors next to it stop hearing it and begin another attempt at once.
#[test]
fn a_crashed_anchor_is_replaced_without_waiting_out_the_attempt() {
    for (n, seed, angle) in [(80usize, 11u64, 0.4f64), (150, 12, 2.5), (40, 13, 4.4)] {
        let graph = Graph::lattice(n, seed);
        let target = graph.point_at(angle, 120.0);
        let border = (0..n).filter(|&i| graph.edges[i].len() < INTERIOR_NEIGHBOURS);
        let anchor = AgentId::of_index(
            border
                .max_by(|&a, &b| (graph.q[a] - target).norm().total_cmp(&(graph.q[b] - target).norm()).then(b.cmp(&a)))
                .expect("a network has border sensors"),
        );
        // On perfect links a static network still agrees on the keys while the hops count up;
        // with some loss and delay it does not before the deadline.
        let mut harness = split(&graph, target, seed);
        harness.links(0.1, 0.0, 2, false).crash(anchor, EPOCH + 8, None);
        assert_share_moved_within_an_attempt(n, &harness.run_until_settled(4000));
    }
}

/// An attempt whose deadline falls a round after its seed won: only the best candidate, the
/// one that would win, gives an attempt up at its deadline (the others half an attempt
/// later), so the sensors that have not heard of the win yet never begin the next attempt and
/// cut the growth short. One seed acts, and the share moves.
#[test]
fn a_deadline_just_after_the_win_does_not_cut_the_growth() {
    for (n, seed, angle) in [(80usize, 11u64, 0.4f64), (150, 12, 2.5)] {
        let graph = Graph::lattice(n, seed);
        let target = graph.point_at(angle, 120.0);
        let calm = split(&graph, target, seed).run_until_settled(4000);
        let won = calm.won.expect("a seed wins without faults");
        let config = SggpConfig { attempt_rounds: won - EPOCH + 1, ..SggpConfig::for_network(n) };
        let mut harness = Harness::with_config(graph.clone(), config, seed);
        let out = harness.target_appears(TargetId(1), target, EPOCH).run_until_settled(4000);
        assert_eq!(out.won, Some(won), "n = {n}: the same election");
        assert!(out.settled, "n = {n}: the split did not finish");
        assert_eq!(out.seeds, calm.seeds, "n = {n}: one seed, of the first attempt");
        assert_eq!(out.members(TargetId(1)).len(), new_group_share(n), "n = {n}: sizes");
    }
}

/// A restarted sensor comes back with nothing: it adopts a group and the split still ends
/// with the share moved, the restarted sensor in one group.
#[test]
fn a_sensor_that_crashes_and_restarts_during_the_split_ends_in_one_group() {
    let (n, seed) = (90usize, 21u64);
    let graph = Graph::lattice(n, seed);
    let target = graph.point_at(1.0, 120.0);
    let mut harness = split(&graph, target, seed);
    harness.crash(AgentId(17), EPOCH + 3, Some(EPOCH + 40));
    let out = harness.run_until_settled(4000);
    assert!(out.settled && out.alive[17]);
    assert!(out.groups[17] == TargetId(0) || out.groups[17] == TargetId(1));
    let moved = out.members(TargetId(1)).len();
    assert!(moved.abs_diff(new_group_share(n)) <= 1, "moved {moved}, share {}", new_group_share(n));
}

/// A partition into two halves during the election: neither side counts more live donor
/// sensors than the donor keeps (half of it), so nothing is won until the partition heals;
/// then the split ends with the share.
#[test]
fn a_partition_into_halves_delays_the_split_until_it_heals() {
    let (n, seed) = (100usize, 5u64);
    let graph = Graph::lattice(n, seed);
    let mut by_x: Vec<usize> = (0..n).collect();
    by_x.sort_by(|&a, &b| graph.q[a].x.total_cmp(&graph.q[b].x));
    let side: Vec<AgentId> = by_x[..n / 2].iter().map(|&i| AgentId::of_index(i)).collect();
    let mut harness = split(&graph, graph.point_at(0.3, 120.0), seed);
    harness.partition(side, EPOCH, EPOCH + 80);
    let out = harness.run_until_settled(4000);
    assert!(out.won.is_some_and(|w| w >= EPOCH + 80), "won at {:?}, before the partition healed", out.won);
    assert_share_moved_within_an_attempt(n, &out);
}

/// A run with every kind of link fault and crashes replays exactly: one run is the same as the
/// next.
#[test]
fn a_faulty_run_replays_exactly_from_its_seed() {
    let graph = Graph::lattice(70, 6780987298095172571);
    let run = || {
        let mut harness = split(&graph, graph.point_at(0.6047646809338106, 120.0), 3);
        harness.links(0.2, 0.1, 3, true).crash(AgentId(26), 1, None).crash(AgentId(46), 8, None);
        harness.run_until_settled(6000)
    };
    let (a, b) = (run(), run());
    assert_eq!((a.groups, a.seeds, a.messages, a.rounds), (b.groups, b.seeds, b.messages, b.rounds));
}
