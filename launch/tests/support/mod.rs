//! Helpers of the end-to-end tests: the workspace, temporary directories removed on drop, and
//! multi-process runs with a watchdog that leave no process and no shared-memory file behind,
//! also when the test fails.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("launch/ is inside the workspace").to_path_buf()
}

/// A fresh directory, removed on drop (also when the test fails).
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// `<tmp>/flock-<tag>-<pid>`, empty.
    pub fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("flock-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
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

/// A multi-process run of the test: on drop every process of the run is killed and its files
/// are removed, whatever happened.
pub struct RunGuard {
    /// The run id.
    pub run: String,
}

impl RunGuard {
    /// A run id no other test or test process uses.
    pub fn new(tag: &str) -> Self {
        Self { run: format!("t{}-{tag}", std::process::id()) }
    }
}

impl Drop for RunGuard {
    fn drop(&mut self) {
        for (pid, _) in processes_of(&self.run) {
            let _ = nix::sys::signal::kill(nix::unistd::Pid::from_raw(pid as i32), nix::sys::signal::Signal::SIGKILL);
        }
        if let Ok(id) = flock_ipc::RunId::new(&self.run) {
            std::thread::sleep(Duration::from_millis(50));
            let _ = flock_ipc::remove_run_files(&id);
        }
    }
}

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
