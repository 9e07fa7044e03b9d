//! Action functions: σ₁, the uneven sigmoid φ (10), φ_α (9)/(31) and φ_β (15).

use crate::bump::bump;

/// `σ₁(z) = z/√(1 + z²)`, a smooth saturation to (−1, 1).
pub fn sigma1(z: f64) -> f64 {
    z / (1.0 + z * z).sqrt()
}

/// The uneven sigmoid `φ(z) = ½[(a + b)σ₁(z + c) + (a − b)]` of (10), `c = |a − b|/√(4ab)`,
/// with `0 < a ≤ b` so that `φ(0) = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sigmoid {
    a: f64,
    b: f64,
    c: f64,
}

impl Sigmoid {
    /// The sigmoid for `0 < a ≤ b` (checked by scenario validation).
    pub fn new(a: f64, b: f64) -> Self {
        Self { a, b, c: (a - b).abs() / (4.0 * a * b).sqrt() }
    }

    /// `φ(z)`.
    pub fn eval(&self, z: f64) -> f64 {
        0.5 * ((self.a + self.b) * sigma1(z + self.c) + (self.a - self.b))
    }
}

/// `φ_α(z) = ρ_h(z/r_bump) φ(z − d)` in σ-units: (9) with `r_bump = r_α`, `d = d_α`, and the
/// adaptive (31) with `d = d_i^α` and `r_bump` either `r_i^α` (project default) or `r_α`.
pub fn phi_alpha(z: f64, r_bump: f64, d: f64, h: f64, sigmoid: &Sigmoid) -> f64 {
    phi_alpha_bumped(bump(z / r_bump, h), z, d, sigmoid)
}

/// [`phi_alpha`] with its bump `ρ_h(z/r)` already computed (the α term's adjacency weight is
/// the same bump when both ranges are equal).
pub fn phi_alpha_bumped(rho: f64, z: f64, d: f64, sigmoid: &Sigmoid) -> f64 {
    rho * sigmoid.eval(z - d)
}

/// `φ_β(z) = ρ_h(z/d_β)(σ₁(z − d_β) − 1)` of (15): purely repulsive, vanishes for `z ≥ d_β`.
pub fn phi_beta(z: f64, d_beta: f64, h: f64) -> f64 {
    bump(z / d_beta, h) * (sigma1(z - d_beta) - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn phi_of_zero_is_zero() {
        for (a, b) in [(5.0, 5.0), (1.0, 5.0), (2.0, 3.0)] {
            assert!(Sigmoid::new(a, b).eval(0.0).abs() < 1e-12, "a={a} b={b}");
        }
    }

    #[test]
    fn phi_alpha_is_zero_at_the_desired_spacing() {
        let s = Sigmoid::new(5.0, 5.0);
        assert!(phi_alpha(14.0, 20.0, 14.0, 0.2, &s).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn phi_is_increasing_with_limits(a in 0.1f64..10.0, extra in 0.0f64..10.0, z in -100.0f64..100.0) {
            let s = Sigmoid::new(a, a + extra);
            prop_assert!(s.eval(z) <= s.eval(z + 0.01) + 1e-12);
            prop_assert!(s.eval(z) > -(a + extra) - 1e-9 && s.eval(z) < a + 1e-9);
        }

        #[test]
        fn phi_alpha_repels_inside_attracts_outside(z in 0.0f64..30.0) {
            let s = Sigmoid::new(5.0, 5.0);
            let (r, d) = (20.0, 14.0);
            let v = phi_alpha(z, r, d, 0.2, &s);
            if z < d { prop_assert!(v <= 0.0); } else { prop_assert!(v >= 0.0); }
            if z >= r { prop_assert!(v.abs() < 1e-12); }
        }

        #[test]
        fn phi_beta_repels_and_vanishes_beyond_range(z in 0.0f64..50.0, d_beta in 0.5f64..20.0) {
            let v = phi_beta(z, d_beta, 0.9);
            prop_assert!((-2.0..=0.0).contains(&v));
            if z >= d_beta { prop_assert!(v.abs() < 1e-12); }
        }
    }
}
