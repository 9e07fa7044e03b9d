//! The world of a run: it integrates the double-integrator dynamics (4), moves the scripted
//! targets, holds the obstacles, and tells each sensor what it may sense ([`World`]). Scenario
//! files describe a run ([`scenario`]).

pub mod faults;
pub mod initial;
pub mod integrator;
pub mod radio;
pub mod random_selection;
pub mod scenario;
pub mod target;
mod world;

pub use integrator::Integrator;
pub use world::{World, WorldConfig};
