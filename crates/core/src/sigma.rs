//! The σ-norm of Olfati-Saber (paper section 2.2) and the quantities derived from it.

use crate::VecN;

/// σ-norm of a vector: `‖z‖_σ = (√(1 + ε‖z‖²) − 1)/ε`. Differentiable everywhere, unlike `‖z‖`.
pub fn sigma_norm<const D: usize>(z: &VecN<D>, epsilon: f64) -> f64 {
    sigma_norm_of_length(z.norm(), epsilon)
}

/// σ-norm of a vector given its Euclidean length `s ≥ 0` (e.g. `d_α = ‖d‖_σ`).
pub fn sigma_norm_of_length(s: f64, epsilon: f64) -> f64 {
    ((1.0 + epsilon * s * s).sqrt() - 1.0) / epsilon
}

/// Inverse of [`sigma_norm_of_length`]: the Euclidean length whose σ-norm is `s ≥ 0`,
/// `σ⁻¹(s) = √(((ε s + 1)² − 1)/ε)`. Used by the adaptive law, (23)–(24).
pub fn sigma_inverse(s: f64, epsilon: f64) -> f64 {
    let e = epsilon * s + 1.0;
    ((e * e - 1.0) / epsilon).max(0.0).sqrt()
}

/// The vector `n_ij = (q_j − q_i)/√(1 + ε‖q_j − q_i‖²)` of (12) and (16), the gradient of the
/// σ-norm. `z` is `q_j − q_i`.
pub fn sigma_gradient<const D: usize>(z: &VecN<D>, epsilon: f64) -> VecN<D> {
    z / (1.0 + epsilon * z.norm_squared()).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec2;
    use proptest::prelude::*;

    #[test]
    fn sigma_norm_of_zero_is_zero() {
        assert_eq!(sigma_norm(&Vec2::zeros(), 0.1), 0.0);
    }

    #[test]
    fn paper_spacing_in_sigma_units() {
        // d = 7, ε = 0.1: (√5.9 − 1)/0.1
        let d_alpha = sigma_norm_of_length(7.0, 0.1);
        assert!((d_alpha - (5.9f64.sqrt() - 1.0) * 10.0).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn inverse_undoes_the_norm(s in 0.0f64..1e3, eps in 0.01f64..1.0) {
            let back = sigma_inverse(sigma_norm_of_length(s, eps), eps);
            prop_assert!((back - s).abs() <= 1e-9 * (1.0 + s));
        }

        #[test]
        fn norm_is_monotone_and_below_euclid(a in 0.0f64..500.0, b in 0.0f64..500.0) {
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            prop_assert!(sigma_norm_of_length(lo, 0.1) <= sigma_norm_of_length(hi, 0.1));
            // ‖z‖_σ ≤ ‖z‖²/2 (tangent at 0) and grows like ‖z‖/√ε at infinity.
            prop_assert!(sigma_norm_of_length(a, 0.1) <= a * a / 2.0 + 1e-12);
        }

        #[test]
        fn gradient_is_parallel_and_shorter(x in -100.0f64..100.0, y in -100.0f64..100.0) {
            let z = Vec2::new(x, y);
            let n = sigma_gradient(&z, 0.1);
            prop_assert!(n.norm() <= z.norm() + 1e-12);
            prop_assert!((n.x * z.y - n.y * z.x).abs() <= 1e-9 * (1.0 + z.norm_squared()));
        }

        #[test]
        fn gradient_matches_finite_difference(x in -50.0f64..50.0, y in -50.0f64..50.0) {
            let z = Vec2::new(x, y);
            let h = 1e-6;
            let fd = Vec2::new(
                (sigma_norm(&(z + Vec2::new(h, 0.0)), 0.1) - sigma_norm(&(z - Vec2::new(h, 0.0)), 0.1)) / (2.0 * h),
                (sigma_norm(&(z + Vec2::new(0.0, h)), 0.1) - sigma_norm(&(z - Vec2::new(0.0, h)), 0.1)) / (2.0 * h),
            );
            prop_assert!((fd - sigma_gradient(&z, 0.1)).norm() < 1e-5);
        }
    }
}
