//! The local-average consensus (25) on `d_i^α`, `r_i^α` and `r_i`.

use flock_core::control::AdaptiveSpacing;

/// `x_i ← (x_i^own + Σ_{j∈N_i} x_j)/(|N_i| + 1)` for each of the three values, where the own
/// term is this round's (22)–(24) value and `x_j` are the consensus values the neighbours
/// broadcast in their last beacons (never read from their memory). Far from obstacles the own
/// term is the nominal value, so the network regrows by itself once it has passed.
pub fn local_average(own: AdaptiveSpacing, neighbours: impl Iterator<Item = AdaptiveSpacing>) -> AdaptiveSpacing {
    let (mut d, mut ra, mut r, mut count) = (own.d_alpha, own.r_alpha, own.r, 1.0);
    for b in neighbours {
        d += b.d_alpha;
        ra += b.r_alpha;
        r += b.r;
        count += 1.0;
    }
    AdaptiveSpacing { d_alpha: d / count, r_alpha: ra / count, r: r / count }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn result_lies_between_min_and_max(values in proptest::collection::vec(0.1f64..20.0, 1..12)) {
            let own = AdaptiveSpacing { d_alpha: values[0], r_alpha: values[0] * 1.2, r: values[0] * 1.1 };
            let neighbours = values[1..].iter().map(|&v| AdaptiveSpacing { d_alpha: v, r_alpha: v * 1.2, r: v * 1.1 });
            let out = local_average(own, neighbours);
            let lo = values.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(out.d_alpha >= lo - 1e-12 && out.d_alpha <= hi + 1e-12);
            prop_assert!(out.r_alpha >= 1.2 * lo - 1e-9 && out.r_alpha <= 1.2 * hi + 1e-9);
        }
    }
}
