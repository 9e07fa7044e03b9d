//! The α term `f_i^α` of (8), and its adaptive form in (32).

use crate::action::{phi_alpha, phi_alpha_bumped, Sigmoid};
use crate::bump::bump;
use crate::params::{FlockingParams, GainPair};
use crate::sigma::{sigma_gradient, sigma_norm};
use crate::VecN;

/// Shape of the α interaction, all lengths in σ-units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlphaShape {
    /// Desired spacing: `d_α` in (9), `d_i^α` in (31).
    pub spacing: f64,
    /// Range of the bump inside φ_α: `r_α` in (9); `r_i^α` or `r_α` in (31).
    pub gradient_range: f64,
    /// Range of the adjacency bump `a_ij`: `r_α` in (13), `r_i^α` in (30).
    pub adjacency_range: f64,
    /// Bump parameter `h`.
    pub h: f64,
    /// ε of the σ-norm.
    pub epsilon: f64,
    /// The sigmoid φ.
    pub sigmoid: Sigmoid,
}

impl AlphaShape {
    /// The shape of the regular law (9): spacing `d_α`, both bumps over `r_α`.
    pub fn nominal(params: &FlockingParams) -> Self {
        Self {
            spacing: params.d_alpha(),
            gradient_range: params.r_alpha(),
            adjacency_range: params.r_alpha(),
            h: params.h_alpha,
            epsilon: params.epsilon,
            sigmoid: params.sigmoid(),
        }
    }
}

/// `c₁ Σ_j φ_α(‖q_j − q_i‖_σ) n_ij + c₂ Σ_j a_ij (p_j − p_i)` over the neighbours
/// `(q_j, p_j)`, summed in the order given (callers pass them in id order).
pub fn alpha_term<const D: usize>(
    q_i: &VecN<D>,
    p_i: &VecN<D>,
    neighbours: impl Iterator<Item = (VecN<D>, VecN<D>)>,
    shape: &AlphaShape,
    gains: GainPair,
) -> VecN<D> {
    let mut gradient = VecN::<D>::zeros();
    let mut consensus = VecN::<D>::zeros();
    // With equal ranges (the default) the gradient's bump is the adjacency weight: one cosine.
    let same_range = shape.gradient_range == shape.adjacency_range;
    for (q_j, p_j) in neighbours {
        let z = q_j - q_i;
        let z_sigma = sigma_norm(&z, shape.epsilon);
        let a_ij = bump(z_sigma / shape.adjacency_range, shape.h);
        let phi = match same_range {
            true => phi_alpha_bumped(a_ij, z_sigma, shape.spacing, &shape.sigmoid),
            false => phi_alpha(z_sigma, shape.gradient_range, shape.spacing, shape.h, &shape.sigmoid),
        };
        gradient += sigma_gradient(&z, shape.epsilon) * phi;
        consensus += (p_j - p_i) * a_ij;
    }
    gradient * gains.c1 + consensus * gains.c2
}

/// The repulsive half of the α gradient, `c₁ Σ_j min(φ_α, 0) n_ij`, towards neighbours of
/// another group: sensors of different groups keep apart (no collisions) but neither attract
/// nor match velocities, so groups can separate.
pub fn alpha_repulsion<const D: usize>(
    q_i: &VecN<D>,
    others: impl Iterator<Item = VecN<D>>,
    shape: &AlphaShape,
    c1: f64,
) -> VecN<D> {
    let mut gradient = VecN::<D>::zeros();
    for q_j in others {
        let z = q_j - q_i;
        let z_sigma = sigma_norm(&z, shape.epsilon);
        let phi = phi_alpha(z_sigma, shape.gradient_range, shape.spacing, shape.h, &shape.sigmoid);
        gradient += sigma_gradient(&z, shape.epsilon) * phi.min(0.0);
    }
    gradient * c1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sigma::sigma_norm_of_length;
    use crate::Vec2;
    use proptest::prelude::*;

    fn shape() -> AlphaShape {
        AlphaShape {
            spacing: sigma_norm_of_length(7.0, 0.1),
            gradient_range: sigma_norm_of_length(8.4, 0.1),
            adjacency_range: sigma_norm_of_length(8.4, 0.1),
            h: 0.2,
            epsilon: 0.1,
            sigmoid: Sigmoid::new(5.0, 5.0),
        }
    }

    proptest! {
        #[test]
        fn pairwise_forces_are_antisymmetric(x in -9.0f64..9.0, y in -9.0f64..9.0, vx in -5.0f64..5.0) {
            let (qi, qj) = (Vec2::zeros(), Vec2::new(x, y));
            let (pi, pj) = (Vec2::zeros(), Vec2::new(vx, 0.0));
            let g = GainPair { c1: 3.0, c2: 1.5 };
            let fi = alpha_term(&qi, &pi, std::iter::once((qj, pj)), &shape(), g);
            let fj = alpha_term(&qj, &pj, std::iter::once((qi, pi)), &shape(), g);
            prop_assert!((fi + fj).norm() < 1e-9);
        }

        #[test]
        fn repulsion_pushes_apart_within_the_spacing_and_never_attracts(dist in 0.5f64..20.0, ang in 0.0f64..6.3) {
            let dir = Vec2::new(ang.cos(), ang.sin());
            let f = alpha_repulsion(&Vec2::zeros(), std::iter::once(dir * dist), &shape(), 1.0);
            prop_assert!(f.dot(&dir) <= 1e-12, "pulls towards the other sensor: {f:?}");
            if dist < 6.9 {
                prop_assert!(f.dot(&dir) < 0.0);
            }
        }

        #[test]
        fn vanishes_beyond_range(dist in 8.4f64..100.0, ang in 0.0f64..6.3) {
            let qj = Vec2::new(ang.cos(), ang.sin()) * dist;
            let f = alpha_term(&Vec2::zeros(), &Vec2::zeros(), std::iter::once((qj, Vec2::new(1.0, 2.0))), &shape(), GainPair { c1: 1.0, c2: 1.0 });
            prop_assert!(f.norm() < 1e-9);
        }
    }

    #[test]
    fn zero_at_desired_spacing_and_signs_around_it() {
        let g = GainPair { c1: 1.0, c2: 0.0 };
        let f = |x: f64| {
            alpha_term(&Vec2::zeros(), &Vec2::zeros(), std::iter::once((Vec2::new(x, 0.0), Vec2::zeros())), &shape(), g)
                .x
        };
        assert!(f(7.0).abs() < 1e-9);
        assert!(f(5.0) < 0.0, "too close: pushed away");
        assert!(f(8.0) > 0.0, "too far: pulled in");
    }
}
