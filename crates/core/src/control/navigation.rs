//! The navigation term that makes the flock follow its target: the linear term of (20)
//! (the paper's default) or Olfati-Saber's σ₁-saturated term (18).

use crate::params::GainPair;
use crate::VecN;
use serde::{Deserialize, Serialize};

/// Which navigation feedback a sensor uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Navigation {
    /// `−c₁(q_i − q_mt) − c₂(p_i − p_mt)`, (20).
    #[default]
    Linear,
    /// `−c₁ σ₁(q_i − q_mt) − c₂(p_i − p_mt)` with `σ₁(z) = z/√(1 + ‖z‖²)`, (18).
    Sigma1,
}

/// The navigation term towards a target at `q_t` moving with `p_t`.
pub fn navigation_term<const D: usize>(
    q_i: &VecN<D>,
    p_i: &VecN<D>,
    q_t: &VecN<D>,
    p_t: &VecN<D>,
    gains: GainPair,
    kind: Navigation,
) -> VecN<D> {
    let offset = q_i - q_t;
    let position = match kind {
        Navigation::Linear => offset,
        Navigation::Sigma1 => offset / (1.0 + offset.norm_squared()).sqrt(),
    };
    -(position * gains.c1) - (p_i - p_t) * gains.c2
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec2;

    #[test]
    fn zero_on_the_target_and_saturated_far_away() {
        let g = GainPair { c1: 2.0, c2: 1.0 };
        let q = Vec2::new(3.0, 4.0);
        let p = Vec2::new(1.0, 0.0);
        assert_eq!(navigation_term(&q, &p, &q, &p, g, Navigation::Linear), Vec2::zeros());
        let far = navigation_term(&Vec2::new(1e6, 0.0), &p, &Vec2::zeros(), &p, g, Navigation::Sigma1);
        assert!((far.norm() - 2.0).abs() < 1e-6);
        let lin = navigation_term(&Vec2::new(10.0, 0.0), &p, &Vec2::zeros(), &p, g, Navigation::Linear);
        assert_eq!(lin, Vec2::new(-20.0, 0.0));
    }
}
