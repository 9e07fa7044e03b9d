//! A request to stop a run early (Ctrl-C's SIGINT, the launcher's SIGTERM), noticed by the run
//! loop between two rounds: the run then ends as if its last tick had been the last one, with
//! every output file ending at that same complete tick and the summary saying it did not
//! complete and why. Without [`install`] (tests, studies) nothing ever asks.

use std::sync::atomic::{AtomicUsize, Ordering};

/// The signal that asked to stop, 0 while none did.
static REQUESTED: AtomicUsize = AtomicUsize::new(0);

/// Makes SIGINT and SIGTERM ask the run to stop instead of ending the process at once. A
/// second signal still only asks; a caller that must end the process at once uses SIGKILL.
pub fn install() -> std::io::Result<()> {
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // The handler stores the signal's number into an atomic: async-signal-safe.
        signal_hook::flag::register_usize(signal, &REQUESTED, signal as usize)?;
    }
    Ok(())
}

/// The signal that asked the run to stop, if one did.
pub fn requested() -> Option<i32> {
    match REQUESTED.load(Ordering::SeqCst) {
        0 => None,
        signal => Some(signal as i32),
    }
}

/// The name of signal `signal`.
pub fn signal_name(signal: i32) -> String {
    match signal {
        signal_hook::consts::SIGINT => "SIGINT".to_string(),
        signal_hook::consts::SIGTERM => "SIGTERM".to_string(),
        other => format!("signal {other}"),
    }
}
