//! What the tests of the workspace share: its root and shipped scenarios, temporary directories
//! removed on drop, and run ids whose processes and shared-memory files are removed on drop,
//! also when the test fails. The deterministic protocol harness is `flock_sim::harness`.

use flock_model::scenario::{load, Scenario};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap_or_else(|_| PathBuf::from("../.."))
}

/// The shipped scenario `scenarios/<name>` with `overrides` (`key=value`); panics if it does
/// not load (a shipped file must).
pub fn shipped(name: &str, overrides: &[&str]) -> Scenario {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let path = workspace().join("scenarios").join(name);
    load(&path, &overrides).unwrap_or_else(|e| panic!("shipped scenario {}: {e}", path.display()))
}

/// A number no other call in this process got: with the pid, a name no other test takes.
fn unique() -> usize {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    COUNTER.fetch_add(1, Ordering::Relaxed)
}

/// A fresh, empty directory under the system's temp folder, removed on drop (also when the
/// test fails).
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// `<tmp>/flock-<tag>-<pid>-<n>`, empty.
    pub fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("flock-{tag}-{}-{}", std::process::id(), unique()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("creating {}: {e}", dir.display()));
        Self(dir)
    }

    /// A path inside.
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    /// A path inside, as an argument.
    pub fn arg(&self, name: &str) -> String {
        self.path(name).display().to_string()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A run id of the test's own: on drop every process of the run is killed and its files are
/// removed, whatever happened. Declare it before the nodes and processes it names, so that
/// they are dropped first.
pub struct RunGuard {
    /// The run id.
    pub id: flock_ipc::RunId,
}

impl RunGuard {
    /// A run id no other test or test process uses: `t<pid>-<tag>-<n>`.
    pub fn new(tag: &str) -> Self {
        let text = format!("t{}-{tag}-{}", std::process::id(), unique());
        let id = flock_ipc::RunId::new(&text).unwrap_or_else(|e| panic!("run id {text}: {e}"));
        Self { id }
    }

    /// The run id as text (for `--run-id`).
    pub fn run(&self) -> &str {
        self.id.as_str()
    }
}

impl Drop for RunGuard {
    fn drop(&mut self) {
        let killed = processes_of(self.run());
        for (pid, _) in &killed {
            let _ = nix::sys::signal::kill(nix::unistd::Pid::from_raw(*pid as i32), nix::sys::signal::Signal::SIGKILL);
        }
        if !killed.is_empty() {
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = flock_ipc::remove_run_files(&self.id);
    }
}

/// The processes whose command line names run `run` (`--run <run>`), as `(pid, arguments)`.
pub fn processes_of(run: &str) -> Vec<(u32, Vec<String>)> {
    let Ok(id) = flock_ipc::RunId::new(run) else { return Vec::new() };
    let arguments = |pid: u32| {
        let raw = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        raw.split(|&b| b == 0).filter(|a| !a.is_empty()).map(|a| String::from_utf8_lossy(a).into_owned()).collect()
    };
    flock_ipc::processes_of_run(&id).into_iter().map(|pid| (pid, arguments(pid))).collect()
}

/// Files of run `run` left in /dev/shm and in iceoryx2's folders.
pub fn files_of(run: &str) -> Vec<PathBuf> {
    let prefix = format!("flock_{run}_");
    let mut found = Vec::new();
    let mut stack = vec![PathBuf::from("/dev/shm"), PathBuf::from("/tmp/iceoryx2")];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for entry in entries.flatten() {
            let path = entry.path();
            if entry.file_name().to_string_lossy().starts_with(&prefix) {
                found.push(path);
            } else if path.is_dir() {
                stack.push(path);
            }
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_temp_dir_is_fresh_and_gone_after_drop() {
        let (a, b) = (TempDir::new("kit"), TempDir::new("kit"));
        assert_ne!(a.0, b.0, "two directories of one tag");
        std::fs::write(a.path("x"), "1").expect("write");
        let path = a.0.clone();
        drop(a);
        assert!(!path.exists());
    }

    #[test]
    fn run_guards_have_distinct_ids_and_the_shipped_scenarios_load() {
        assert_ne!(RunGuard::new("kit").run(), RunGuard::new("kit").run());
        assert!(shipped("case1-split.toml", &[]).sensors.count > 0);
    }
}
