//! One module per subcommand.

/// Bad input that is not a scenario's (an option's value, a snapshot file): exit status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

pub mod clean;
pub mod compare;
pub mod finished;
pub mod host;
pub mod manual;
pub mod plot;
pub mod run;
pub mod sim;
pub mod validate;
pub mod world_host;

/// The cores of this machine (1 if unknown).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// `1 sensor`, `2 sensors`.
pub fn plural(count: usize, noun: &str) -> String {
    if count == 1 {
        format!("1 {noun}")
    } else {
        format!("{count} {noun}s")
    }
}
