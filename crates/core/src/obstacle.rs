//! Obstacles and their β-agents: the projection of a sensor on an obstacle (3).

use crate::VecN;
use serde::{Deserialize, Serialize};

/// A circular (spherical) obstacle with centre `y_k` and radius `R_k`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Circle<const D: usize> {
    /// Centre `y_k`.
    pub centre: VecN<D>,
    /// Radius `R_k > 0`.
    pub radius: f64,
}

/// A half-plane wall of Olfati-Saber's framework: the points `x` with `(x − point)·normal ≤ 0`
/// are inside the obstacle; `normal` is a unit vector pointing to the free side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Wall<const D: usize> {
    /// Any point on the wall.
    pub point: VecN<D>,
    /// Unit normal pointing into free space.
    pub normal: VecN<D>,
}

/// An obstacle a sensor can sense.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub enum Obstacle<const D: usize> {
    /// Circle or sphere.
    Circle(Circle<D>),
    /// Half-plane (half-space) wall.
    Wall(Wall<D>),
}

/// The virtual β-agent a sensor induces on an obstacle: position `q̂` and velocity `p̂`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BetaAgent<const D: usize> {
    /// `q̂_{i,k}`, the closest point of the obstacle's surface.
    pub q: VecN<D>,
    /// `p̂_{i,k}`, the sensor's velocity projected on the surface's tangent (scaled by μ).
    pub p: VecN<D>,
}

impl<const D: usize> Obstacle<D> {
    /// Signed distance from `q` to the obstacle's surface (negative inside).
    pub fn clearance(&self, q: &VecN<D>) -> f64 {
        match self {
            Obstacle::Circle(c) => (q - c.centre).norm() - c.radius,
            Obstacle::Wall(w) => (q - w.point).dot(&w.normal),
        }
    }

    /// The β-agent of a sensor at `q` with velocity `p` (3). `None` when `q` is the centre of a
    /// circle, where the projection is undefined.
    pub fn beta_agent(&self, q: &VecN<D>, p: &VecN<D>) -> Option<BetaAgent<D>> {
        match self {
            Obstacle::Circle(c) => {
                let offset = q - c.centre;
                let dist = offset.norm();
                if dist <= 0.0 {
                    return None;
                }
                let mu = c.radius / dist;
                let a = offset / dist;
                // P p = p − a (a·p): no D×D matrix needed.
                let tangential = p - a * a.dot(p);
                Some(BetaAgent { q: c.centre + offset * mu, p: tangential * mu })
            }
            Obstacle::Wall(w) => {
                let depth = (q - w.point).dot(&w.normal);
                let tangential = p - w.normal * w.normal.dot(p);
                Some(BetaAgent { q: q - w.normal * depth, p: tangential })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec2;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn circle_beta_agent_on_surface_and_tangential(
            cx in -50.0f64..50.0, cy in -50.0f64..50.0, r in 0.5f64..30.0,
            ang in 0.0f64..std::f64::consts::TAU, gap in 0.01f64..40.0,
            px in -100.0f64..100.0, py in -100.0f64..100.0,
        ) {
            let c = Vec2::new(cx, cy);
            let q = c + Vec2::new(ang.cos(), ang.sin()) * (r + gap);
            let p = Vec2::new(px, py);
            let ob = Obstacle::Circle(Circle { centre: c, radius: r });
            let b = ob.beta_agent(&q, &p).expect("outside the centre");
            prop_assert!(((b.q - c).norm() - r).abs() < 1e-9 * (1.0 + r));
            prop_assert!(b.p.dot(&(b.q - c)).abs() < 1e-7 * (1.0 + p.norm() * r));
            prop_assert!(((b.q - q).norm() - ob.clearance(&q)).abs() < 1e-9 * (1.0 + r + gap));
        }

        #[test]
        fn wall_beta_agent_on_wall_and_tangential(
            qx in -50.0f64..50.0, qy in 0.0f64..50.0, px in -10.0f64..10.0, py in -10.0f64..10.0,
        ) {
            let ob = Obstacle::Wall(Wall { point: Vec2::zeros(), normal: Vec2::new(0.0, 1.0) });
            let b = ob.beta_agent(&Vec2::new(qx, qy), &Vec2::new(px, py)).expect("defined");
            prop_assert!(b.q.y.abs() < 1e-12 && (b.q.x - qx).abs() < 1e-12);
            prop_assert!(b.p.y.abs() < 1e-12);
        }
    }

    #[test]
    fn centre_of_circle_has_no_beta_agent() {
        let ob = Obstacle::Circle(Circle { centre: Vec2::zeros(), radius: 1.0 });
        assert!(ob.beta_agent(&Vec2::zeros(), &Vec2::zeros()).is_none());
    }
}
