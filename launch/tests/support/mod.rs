//! Helpers of the end-to-end tests: `flock` started with a watchdog, on top of what every test
//! shares (`flock_testkit`: the workspace, temporary directories, run guards that leave no
//! process and no shared-memory file behind, also when the test fails).

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use flock_testkit::{files_of, processes_of, workspace, RunGuard, TempDir};

/// The longest any one `flock` of these tests may take.
pub const WATCHDOG: Duration = Duration::from_secs(600);

/// A started `flock` process with its stderr in a file.
pub struct Launched {
    /// The child.
    pub child: std::process::Child,
    /// Where its stderr goes.
    pub stderr: PathBuf,
}

/// Starts `flock args...` in the workspace, stderr to `stderr`, in a process group of its own
/// (its pid), which its world and sensors join: a test can stop and continue the whole run as
/// Ctrl-Z and `fg` would, without stopping itself.
pub fn launch(args: &[String], stderr: PathBuf) -> Launched {
    let file = std::fs::File::create(&stderr).expect("stderr file");
    let child = Command::new(env!("CARGO_BIN_EXE_flock"))
        .args(args)
        .current_dir(workspace())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(file)
        .process_group(0)
        .spawn()
        .expect("flock starts");
    Launched { child, stderr }
}

impl Launched {
    /// Waits until `path` contains `text`; panics with the process's stderr and the file if the
    /// process ends first or the text takes longer than [`WATCHDOG`].
    pub fn wait_for_text(&mut self, path: &Path, text: &str) {
        let until = Instant::now() + WATCHDOG;
        while !std::fs::read_to_string(path).unwrap_or_default().contains(text) {
            let ended = self.child.try_wait().expect("try_wait");
            if ended.is_some() || Instant::now() > until {
                let err = std::fs::read_to_string(&self.stderr).unwrap_or_default();
                let file = std::fs::read_to_string(path).unwrap_or_default();
                let file = &file[file.len().saturating_sub(4000)..];
                panic!("{} never contained {text:?} ({ended:?}); stderr:\n{err}\nthe file:\n{file}", path.display());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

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

/// Arguments as owned strings.
pub fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// Runs `flock sim` on `scenario` with the overrides `sets` into `tmp`'s folder `sim-<tag>`;
/// returns that folder.
pub fn flock_sim(tmp: &TempDir, scenario: &str, sets: &[&str], tag: &str) -> String {
    let dir = tmp.arg(&format!("sim-{tag}"));
    let mut sim = args(&["sim", scenario, "--quiet", "--out", &dir]);
    for s in sets {
        sim.extend(args(&["--set", s]));
    }
    let (status, err) = launch(&sim, tmp.path(&format!("sim-{tag}.err"))).wait(WATCHDOG);
    assert!(status.success(), "flock sim: {err}");
    dir
}

/// `flock run` of `scenario` with the overrides `sets` into `tmp`'s folder `run-<wait>`, with
/// the guard's run id and wait strategy `wait`.
pub fn flock_run_args(
    tmp: &TempDir,
    guard: &RunGuard,
    scenario: &str,
    sets: &[&str],
    wait: &str,
) -> (String, Vec<String>) {
    let dir = tmp.arg(&format!("run-{wait}"));
    let mut run = args(&["run", scenario, "--quiet", "--out", &dir, "--run-id", guard.run(), "--wait", wait]);
    for s in sets {
        run.extend(args(&["--set", s]));
    }
    (dir, run)
}

/// Runs `flock sim` and `flock run` (with `wait`) on the same scenario and overrides; returns
/// their run directories.
pub fn run_both(tmp: &TempDir, guard: &RunGuard, scenario: &str, sets: &[&str], wait: &str) -> (String, String) {
    let sim_dir = flock_sim(tmp, scenario, sets, wait);
    let (run_dir, run) = flock_run_args(tmp, guard, scenario, sets, wait);
    let (status, err) = launch(&run, tmp.path(&format!("run-{wait}.err"))).wait(WATCHDOG);
    assert!(status.success(), "flock run: {err}");
    (sim_dir, run_dir)
}

/// `flock run scenarios/free-space.toml --quiet --out DIR --run-id RUN` with `sensors` sensors
/// for `duration` seconds, then `extra`.
pub fn free_space_run(dir: &str, run: &str, sensors: u32, duration: f64, extra: &[&str]) -> Vec<String> {
    let (count, time) = (format!("sensors.count={sensors}"), format!("duration={duration}"));
    let mut all = args(&["run", "scenarios/free-space.toml", "--quiet", "--out", dir, "--run-id", run]);
    all.extend(args(&["--set", &count, "--set", &time]));
    all.extend(args(extra));
    all
}

/// The bytes of file `name` of run directory `dir`.
pub fn read(dir: &str, name: &str) -> Vec<u8> {
    std::fs::read(Path::new(dir).join(name)).unwrap_or_else(|e| panic!("{dir}/{name}: {e}"))
}

/// Asserts that the runs in `sim` and `run` wrote the same trajectory, metrics, traffic and
/// events, and that `run` is a multi-process run with its figures.
pub fn assert_same_outputs(sim: &str, run: &str) {
    for name in ["trajectory.csv", "metrics.csv", "traffic.csv", "events.jsonl"] {
        let (a, b) = (read(sim, name), read(run, name));
        assert!(a.len() > 100 || name == "events.jsonl", "{name} is too short to compare");
        assert!(a == b, "{name} differs between flock sim and flock run");
    }
    let summary: serde_json::Value = serde_json::from_slice(&read(run, "summary.json")).expect("summary");
    // Every figure of the run itself is the same to the last bit (floats read back exactly).
    let of_the_run = |dir: &str| {
        let mut figures: serde_json::Value = serde_json::from_slice(&read(dir, "summary.json")).expect("summary");
        let machine = [
            "runtime",
            "wall_seconds",
            "stepping_seconds",
            "agent_steps_per_second",
            "ticks_per_second",
            "peak_rss_kb",
        ];
        for key in machine.into_iter().chain(["multi_process"]) {
            figures.as_object_mut().expect("an object").remove(key);
        }
        figures
    };
    assert_eq!(of_the_run(sim), of_the_run(run), "summary.json differs between flock sim and flock run");
    assert!(!Path::new(run).join("logs/world-summary.json").exists(), "the hand-over file is removed");
    assert_eq!(summary["runtime"], "multi-process");
    assert_eq!(summary["completed"], true);
    assert!(!Path::new(run).join("INCOMPLETE").exists(), "a completed run has no INCOMPLETE marker");
    assert!(summary["ticks_per_second"].as_f64().is_some_and(|t| t > 0.0));
    assert!(summary["multi_process"]["cpu_seconds_all_processes"].as_f64().is_some_and(|t| t > 0.0));
}

/// Asserts that no process and no shared-memory file of the guard's run is left.
pub fn assert_nothing_left(guard: &RunGuard) {
    let left = processes_of(guard.run());
    assert!(left.is_empty(), "processes left behind: {left:?}");
    let files = files_of(guard.run());
    assert!(files.is_empty(), "files left behind: {files:?}");
}

/// The pid of sensor `id`'s process of run `run`.
pub fn agent_pid(run: &str, id: u32) -> u32 {
    let id = id.to_string();
    let found = processes_of(run)
        .into_iter()
        .find(|(_, a)| a[0].ends_with("flock-agent") && a.windows(2).any(|w| w[0] == "--id" && w[1] == id));
    found.map(|(pid, _)| pid).unwrap_or_else(|| panic!("sensor {id} of run {run} is not running"))
}

/// The pid of the world process of run `run`.
pub fn world_pid(run: &str) -> u32 {
    let found = processes_of(run).into_iter().find(|(_, a)| a[0].ends_with("flock-world"));
    found.map(|(pid, _)| pid).expect("the world is running")
}

/// Sends SIGKILL to process `pid`.
pub fn sigkill(pid: u32) {
    nix::sys::signal::kill(nix::unistd::Pid::from_raw(pid as i32), nix::sys::signal::Signal::SIGKILL).expect("kill");
}

/// Sends `signal` to process `pid`.
pub fn signal(pid: u32, signal: nix::sys::signal::Signal) {
    nix::sys::signal::kill(nix::unistd::Pid::from_raw(pid as i32), signal).expect("kill");
}

/// Sends `signal` to every process of the process group `group`.
pub fn signal_group(group: u32, signal: nix::sys::signal::Signal) {
    nix::sys::signal::killpg(nix::unistd::Pid::from_raw(group as i32), signal).expect("killpg");
}
