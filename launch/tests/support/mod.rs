//! Helpers of the end-to-end tests: `flock` started with a watchdog, on top of what every test
//! shares (`flock_testkit`: the workspace, temporary directories, run guards that leave no
//! process and no shared-memory file behind, also when the test fails).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use flock_testkit::workspace;

/// A started `flock` process with its stderr in a file.
pub struct Launched {
    /// The child.
    pub child: std::process::Child,
    /// Where its stderr goes.
    pub stderr: PathBuf,
}

/// Starts `flock args...` in the workspace, stderr to `stderr`.
pub fn launch(args: &[String], stderr: PathBuf) -> Launched {
    let file = std::fs::File::create(&stderr).expect("stderr file");
    let child = Command::new(env!("CARGO_BIN_EXE_flock"))
        .args(args)
        .current_dir(workspace())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(file)
        .spawn()
        .expect("flock starts");
    Launched { child, stderr }
}

impl Launched {
    /// Waits for the process; panics (the guard cleans up) if it takes longer than `watchdog`.
    pub fn wait(mut self, watchdog: Duration) -> (ExitStatus, String) {
        let until = Instant::now() + watchdog;
        loop {
            if let Some(status) = self.child.try_wait().expect("try_wait") {
                return (status, std::fs::read_to_string(&self.stderr).unwrap_or_default());
            }
            if Instant::now() > until {
                let _ = self.child.kill();
                let _ = self.child.wait();
                let text = std::fs::read_to_string(&self.stderr).unwrap_or_default();
                panic!("watchdog: flock still running after {watchdog:?}; stderr:\n{text}");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

/// Waits until `path` contains `text` (at most `watchdog`).
pub fn wait_for_text(path: &Path, text: &str, watchdog: Duration) {
    let until = Instant::now() + watchdog;
    while !std::fs::read_to_string(path).unwrap_or_default().contains(text) {
        assert!(Instant::now() < until, "watchdog: {} never contained {text:?}", path.display());
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Arguments as owned strings.
pub fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}
