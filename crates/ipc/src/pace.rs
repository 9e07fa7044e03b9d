//! How the world advances: lock-step (the default) or on the wall clock.

/// How the world advances from tick to tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pace {
    /// Every round waits for every live sensor's control: deterministic, identical to
    /// `flock sim`.
    #[default]
    Lockstep,
    /// One round per `dt` of wall clock; a sensor whose control is late keeps its newest one
    /// and counts a deadline miss.
    Realtime,
}

impl Pace {
    /// The name used on the command line and in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Pace::Lockstep => "lockstep",
            Pace::Realtime => "realtime",
        }
    }

    /// The pace named `name`.
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "lockstep" => Ok(Pace::Lockstep),
            "realtime" => Ok(Pace::Realtime),
            _ => Err(format!("`{name}`: use lockstep or realtime")),
        }
    }
}
