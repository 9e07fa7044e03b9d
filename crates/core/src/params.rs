//! Flocking parameters of the paper (section 2.2) and the gains of the control laws.

use crate::action::Sigmoid;
use crate::sigma::sigma_norm_of_length;
use serde::{Deserialize, Serialize};

/// Geometry and shape parameters shared by every sensor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlockingParams {
    /// Desired Euclidean spacing `d` of the α-lattice (5).
    pub d: f64,
    /// Scaling factor `k`: interaction range `r = k·d`.
    pub k: f64,
    /// ε of the σ-norm (default 0.1).
    #[serde(default = "defaults::epsilon")]
    pub epsilon: f64,
    /// `a` of the uneven sigmoid (10), `0 < a ≤ b` (default 5).
    #[serde(default = "defaults::sigmoid")]
    pub a: f64,
    /// `b` of the uneven sigmoid (10) (default 5).
    #[serde(default = "defaults::sigmoid")]
    pub b: f64,
    /// Bump parameter `h` of the α terms (default 0.2).
    #[serde(default = "defaults::h_alpha")]
    pub h_alpha: f64,
    /// Bump parameter `h` of the β terms (default 0.9).
    #[serde(default = "defaults::h_beta")]
    pub h_beta: f64,
    /// Obstacle detection range `r'` (2), Euclidean.
    pub r_prime: f64,
}

impl FlockingParams {
    /// Interaction (active) range `r = k·d` (1).
    pub fn r(&self) -> f64 {
        self.k * self.d
    }
    /// `d_α = ‖d‖_σ`.
    pub fn d_alpha(&self) -> f64 {
        sigma_norm_of_length(self.d, self.epsilon)
    }
    /// `r_α = ‖r‖_σ`.
    pub fn r_alpha(&self) -> f64 {
        sigma_norm_of_length(self.r(), self.epsilon)
    }
    /// `d_β = ‖r'‖_σ` (17).
    pub fn d_beta(&self) -> f64 {
        sigma_norm_of_length(self.r_prime, self.epsilon)
    }
    /// The uneven sigmoid φ of (10).
    pub fn sigmoid(&self) -> Sigmoid {
        Sigmoid::new(self.a, self.b)
    }
}

/// A position gain and a velocity gain `(c₁, c₂)` of one term of a control law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GainPair {
    /// Position (gradient) gain `c₁`.
    pub c1: f64,
    /// Velocity (damping/consensus) gain `c₂`; the paper uses `2√c₁`.
    pub c2: f64,
}

impl GainPair {
    /// The pair `(c₁, 2√c₁)` the paper recommends.
    pub fn critically_damped(c1: f64) -> Self {
        Self { c1, c2: 2.0 * c1.sqrt() }
    }
}

/// All gains of (20) and the weak-connection gains of (27)–(28).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    /// α (neighbour) term.
    pub alpha: GainPair,
    /// β (obstacle) term.
    pub beta: GainPair,
    /// Navigation (moving target) term.
    pub target: GainPair,
    /// α term of a weakly connected sensor (fewer than `weak_neighbours` neighbours), (27).
    pub alpha_weak: GainPair,
    /// Navigation term of a weakly connected sensor, (28).
    pub target_weak: GainPair,
    /// A sensor with fewer neighbours than this is weakly connected (the paper: 3).
    pub weak_neighbours: usize,
}

/// The paper's values of the shape parameters (section 5.1).
mod defaults {
    pub fn epsilon() -> f64 {
        0.1
    }
    pub fn sigmoid() -> f64 {
        5.0
    }
    pub fn h_alpha() -> f64 {
        0.2
    }
    pub fn h_beta() -> f64 {
        0.9
    }
}
