//! Time integration of `q̇ = p, ṗ = u` (4). The paper does not say which; it is a named choice.

use flock_core::Vec2;
use serde::{Deserialize, Serialize};

/// The integration scheme of the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// `p += u·dt; q += p·dt` (symplectic; project default).
    #[default]
    SemiImplicitEuler,
    /// `q += p·dt; p += u·dt`.
    ExplicitEuler,
}

impl Integrator {
    /// Advances one body by `dt` under acceleration `u`.
    pub fn advance(self, q: &mut Vec2, p: &mut Vec2, u: &Vec2, dt: f64) {
        match self {
            Integrator::SemiImplicitEuler => {
                *p += u * dt;
                *q += *p * dt;
            }
            Integrator::ExplicitEuler => {
                *q += *p * dt;
                *p += u * dt;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_schemes_integrate_constant_acceleration() {
        for scheme in [Integrator::SemiImplicitEuler, Integrator::ExplicitEuler] {
            let (mut q, mut p) = (Vec2::zeros(), Vec2::zeros());
            let u = Vec2::new(2.0, 0.0);
            let dt = 1e-4;
            for _ in 0..10_000 {
                scheme.advance(&mut q, &mut p, &u, dt);
            }
            // q(1) = ½·2·1² = 1, error O(dt).
            assert!((q.x - 1.0).abs() < 1e-3, "{scheme:?}: {}", q.x);
            assert!((p.x - 2.0).abs() < 1e-9);
        }
    }
}
