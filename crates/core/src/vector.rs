//! Vector types. The math is generic over the dimension `D`; the project runs in the plane.

/// A vector of dimension `D` (positions, velocities, controls).
pub type VecN<const D: usize> = nalgebra::SVector<f64, D>;

/// The plane, the default dimension of every experiment of the paper.
pub type Vec2 = VecN<2>;
