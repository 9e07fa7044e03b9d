//! Pure flocking math of La & Sheng, *Dynamic target tracking and observing in a mobile sensor
//! network* (RAS 2012), built on Olfati-Saber's framework.
//!
//! Nothing here does I/O, reads a clock or allocates per call on the hot path. Equation numbers
//! in the doc comments are the paper's.

pub mod action;
pub mod bump;
pub mod components;
pub mod control;
pub mod draws;
pub mod grid;
pub mod ids;
pub mod metrics;
pub mod obstacle;
pub mod obstacles_passed;
pub mod params;
pub mod sigma;
pub mod vector;

pub use ids::{AgentId, TargetId};
pub use vector::{Vec2, VecN};
