//! The terms of the control laws (20) and (32): α (neighbours), β (obstacles), navigation
//! (target), and the adaptive spacing (22)–(24). Each sensor adds them up itself.

pub mod adaptive;
pub mod alpha;
pub mod beta;
pub mod navigation;

pub use adaptive::{shrunk_spacing, AdaptiveSpacing};
pub use alpha::{alpha_repulsion, alpha_term, AlphaShape};
pub use beta::{beta_term, BetaShape, BetaTerm};
pub use navigation::{navigation_term, Navigation};
