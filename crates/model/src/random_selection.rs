//! The paper's baseline RS (Section 5.2.1): when a target appears, a seeded random choice of
//! sensors switches to it, as many as SGGP would move; when one disappears, its sensors are
//! dealt at random to the remaining groups in the sizes SGGP's merge uses. The world makes this
//! choice (it is no protocol: only a baseline to compare with) and tells each chosen sensor in
//! its observation.

use flock_proto::sggp::quota::{merge_parts, split_share};
use flock_proto::{AgentId, TargetId};

/// The assignments of one target event: `before` and `after` are the target ids (sorted) of
/// the previous and the current tick, `groups[i]` sensor `i`'s group, `live[i]` whether it
/// lives, `n` the nominal network size.
pub fn assignments(
    seed: u64,
    tick: u64,
    n: usize,
    before: &[TargetId],
    after: &[TargetId],
    groups: &[TargetId],
    live: &[bool],
) -> Vec<(AgentId, TargetId)> {
    let shuffled = |group: TargetId| {
        let mut ids: Vec<AgentId> =
            AgentId::all(groups.len()).filter(|&i| live[i.index()] && groups[i.index()] == group).collect();
        ids.sort_by_key(|&i| (draw(seed, tick, i), i));
        ids
    };
    let mut out = Vec::new();
    if let Some(&new) = after.iter().find(|t| !before.contains(t)) {
        for &donor in before {
            if let Some(share) = split_share(n, before, new, donor) {
                out.extend(shuffled(donor).into_iter().take(share.before - share.keep).map(|i| (i, new)));
            }
        }
    } else if let Some(&gone) = before.iter().find(|t| !after.contains(t)) {
        let mut members = shuffled(gone).into_iter();
        let parts = merge_parts(n, before, gone);
        let last = parts.len().saturating_sub(1);
        for (k, (group, size)) in parts.into_iter().enumerate() {
            let take = if k == last { usize::MAX } else { size };
            out.extend(members.by_ref().take(take).map(|i| (i, group)));
        }
    }
    out.sort_unstable();
    out
}

/// A uniform 64-bit draw for sensor `id` at `tick` (splitmix64 of the three).
fn draw(seed: u64, tick: u64, id: AgentId) -> u64 {
    let mut z = seed ^ tick.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (id.0 as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_of_one_group_switches_and_the_seed_decides_which() {
        let groups = vec![TargetId(1); 120];
        let live = vec![true; 120];
        let a = assignments(7, 630, 120, &[TargetId(1)], &[TargetId(1), TargetId(2)], &groups, &live);
        assert_eq!(a.len(), 60);
        assert!(a.iter().all(|&(_, g)| g == TargetId(2)));
        assert_eq!(a, assignments(7, 630, 120, &[TargetId(1)], &[TargetId(1), TargetId(2)], &groups, &live));
        assert_ne!(a, assignments(8, 630, 120, &[TargetId(1)], &[TargetId(1), TargetId(2)], &groups, &live));
    }

    #[test]
    fn a_vanished_group_is_dealt_to_the_others() {
        let groups: Vec<TargetId> = (0..120).map(|i| TargetId([1, 2, 3][i % 3])).collect();
        let live = vec![true; 120];
        let a = assignments(
            1,
            9,
            120,
            &[TargetId(1), TargetId(2), TargetId(3)],
            &[TargetId(1), TargetId(3)],
            &groups,
            &live,
        );
        assert_eq!(a.len(), 40);
        assert_eq!(a.iter().filter(|x| x.1 == TargetId(1)).count(), 20);
        assert_eq!(a.iter().filter(|x| x.1 == TargetId(3)).count(), 20);
    }
}
