//! The adaptive spacing of (22)–(24): a sensor that feels obstacle repulsion shrinks its own
//! desired spacing and active range. Consensus (25) over neighbours happens in the sensor.

use crate::params::FlockingParams;
use crate::sigma::{sigma_inverse, sigma_norm_of_length};
use serde::{Deserialize, Serialize};

/// A sensor's spacing, active range in σ-units, and Euclidean active range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveSpacing {
    /// `d_i^α`, σ-units.
    pub d_alpha: f64,
    /// `r_i^α`, σ-units.
    pub r_alpha: f64,
    /// `r_i`, Euclidean.
    pub r: f64,
}

impl AdaptiveSpacing {
    /// The unshrunk values `(d^α, r^α, r)`.
    pub fn nominal(params: &FlockingParams) -> Self {
        Self { d_alpha: params.d_alpha(), r_alpha: params.r_alpha(), r: params.r() }
    }
}

/// (22)–(24) for a sensor whose β-neighbours give `repulsion = Σ φ_β` (≤ 0):
/// `d_i^α = d^α/(c_a(Σ|φ_β| + 1))`, then `d̂ = σ⁻¹(d_i^α)`, `r_i^α = ‖k d̂‖_σ`, `r_i = k d̂`
/// (docs/model.md: our reading of the garbled (23)). Without repulsion: the nominal values.
pub fn shrunk_spacing(repulsion: f64, params: &FlockingParams, c_a: f64) -> AdaptiveSpacing {
    if repulsion == 0.0 {
        return AdaptiveSpacing::nominal(params);
    }
    let d_alpha = params.d_alpha() / (c_a * (repulsion.abs() + 1.0));
    let r = params.k * sigma_inverse(d_alpha, params.epsilon);
    AdaptiveSpacing { d_alpha, r_alpha: sigma_norm_of_length(r, params.epsilon), r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn params() -> FlockingParams {
        FlockingParams { d: 7.0, k: 1.2, epsilon: 0.1, a: 5.0, b: 5.0, h_alpha: 0.2, h_beta: 0.9, r_prime: 6.0 }
    }

    proptest! {
        #[test]
        fn shrinks_monotonically_and_keeps_ratio_k(rep in -10.0f64..-1e-9) {
            let s = shrunk_spacing(rep, &params(), 1.0);
            let nominal = AdaptiveSpacing::nominal(&params());
            prop_assert!(s.d_alpha < nominal.d_alpha && s.r < nominal.r && s.r_alpha < nominal.r_alpha);
            let d_hat = sigma_inverse(s.d_alpha, 0.1);
            prop_assert!((s.r / d_hat - 1.2).abs() < 1e-9);
            let stronger = shrunk_spacing(rep * 2.0, &params(), 1.0);
            prop_assert!(stronger.d_alpha < s.d_alpha);
        }
    }

    #[test]
    fn continuous_at_the_switch_when_c_a_is_one() {
        let s = shrunk_spacing(-1e-12, &params(), 1.0);
        let n = AdaptiveSpacing::nominal(&params());
        assert!((s.d_alpha - n.d_alpha).abs() < 1e-9 && (s.r - n.r).abs() < 1e-9);
    }
}
