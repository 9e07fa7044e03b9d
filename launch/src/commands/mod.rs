//! One module per subcommand.

pub mod run;
pub mod sim;
pub mod validate;
