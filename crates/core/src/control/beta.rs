//! The β (obstacle) term `f_i^β` of (14).

use crate::action::phi_beta;
use crate::bump::bump;
use crate::obstacle::Obstacle;
use crate::params::{FlockingParams, GainPair};
use crate::sigma::{sigma_gradient, sigma_norm};
use crate::VecN;

/// Shape of the β interaction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BetaShape {
    /// Detection range `r'` (Euclidean) that makes a β-neighbour (2).
    pub detection_range: f64,
    /// `d_β = ‖r'‖_σ` (17).
    pub d_beta: f64,
    /// Bump parameter `h` of the β terms.
    pub h: f64,
    /// ε of the σ-norm.
    pub epsilon: f64,
}

impl BetaShape {
    /// The shape the parameters give: `r'`, `d_β = ‖r'‖_σ`, `h_β`.
    pub fn of(params: &FlockingParams) -> Self {
        Self { detection_range: params.r_prime, d_beta: params.d_beta(), h: params.h_beta, epsilon: params.epsilon }
    }
}

/// The β term and what the adaptive law needs of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BetaTerm<const D: usize> {
    /// `f_i^β`.
    pub force: VecN<D>,
    /// `Σ_k φ_β(‖q̂_{i,k} − q_i‖_σ)` over β-neighbours (≤ 0), the repulsion of (22).
    pub repulsion: f64,
    /// Number of β-neighbours.
    pub neighbours: usize,
}

/// `c₁^β Σ_k φ_β(‖q̂ − q_i‖_σ) n̂_{i,k} + c₂^β Σ_k b_{i,k}(p̂ − p_i)` over the obstacles whose
/// β-agent lies within `r'` of the sensor.
pub fn beta_term<'a, const D: usize>(
    q_i: &VecN<D>,
    p_i: &VecN<D>,
    obstacles: impl Iterator<Item = &'a Obstacle<D>>,
    shape: &BetaShape,
    gains: GainPair,
) -> BetaTerm<D> {
    let mut gradient = VecN::<D>::zeros();
    let mut damping = VecN::<D>::zeros();
    let mut repulsion = 0.0;
    let mut neighbours = 0;
    for obstacle in obstacles {
        let Some(beta) = obstacle.beta_agent(q_i, p_i) else {
            continue;
        };
        let z = beta.q - q_i;
        if z.norm() > shape.detection_range {
            continue;
        }
        let z_sigma = sigma_norm(&z, shape.epsilon);
        let phi = phi_beta(z_sigma, shape.d_beta, shape.h);
        repulsion += phi;
        neighbours += 1;
        gradient += sigma_gradient(&z, shape.epsilon) * phi;
        damping += (beta.p - p_i) * bump(z_sigma / shape.d_beta, shape.h);
    }
    BetaTerm { force: gradient * gains.c1 + damping * gains.c2, repulsion, neighbours }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacle::Circle;
    use crate::sigma::sigma_norm_of_length;
    use crate::Vec2;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn pushes_away_from_a_circle_and_vanishes_beyond_range(gap in 0.05f64..20.0, ang in 0.0f64..6.3) {
            let ob = Obstacle::Circle(Circle { centre: Vec2::zeros(), radius: 10.0 });
            let dir = Vec2::new(ang.cos(), ang.sin());
            let q = dir * (10.0 + gap);
            let shape = BetaShape { detection_range: 6.0, d_beta: sigma_norm_of_length(6.0, 0.1), h: 0.9, epsilon: 0.1 };
            let t = beta_term(&q, &Vec2::zeros(), std::iter::once(&ob), &shape, GainPair { c1: 10.0, c2: 1.0 });
            if gap > 6.0 {
                prop_assert_eq!(t.neighbours, 0);
                prop_assert!(t.force.norm() == 0.0);
            } else {
                prop_assert!(t.force.dot(&dir) >= 0.0);
                prop_assert!(t.repulsion <= 0.0);
            }
        }
    }
}
