//! One module per subcommand.

pub mod clean;
pub mod run;
pub mod sim;
pub mod validate;
