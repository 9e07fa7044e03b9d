//! The paper's studies: many runs, one table, averaged figures.

pub mod narrow_gap;
mod obstacles_passed;
