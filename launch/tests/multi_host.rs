//! End-to-end tests of runs over several hosts, on this one machine: each other "host" is a
//! `flock host` process with an iceoryx2 folder of its own (`FLOCK_IPC_ROOT`) and its own file
//! prefix (its run id `<run>-h<k>`), so nothing of iceoryx2 is shared between hosts; their
//! gateways talk zenoh over loopback TCP. Each test has its own run id, port and folders, and a
//! guard per host that kills the host's processes (its process group) and removes its files,
//! also when the test fails.

#[allow(dead_code)]
mod support;

use flock_testkit::{files_of, workspace, RunGuard, TempDir};
use std::os::unix::fs::PermissionsExt;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use support::{args, assert_nothing_left, assert_same_outputs, flock_sim, launch, read, WATCHDOG};

/// A simulated host: `flock host` in a process group of its own (its gateway and sensors join
/// it), with its own iceoryx2 folder.
struct SimulatedHost {
    child: Child,
    root: PathBuf,
    log: PathBuf,
}

impl SimulatedHost {
    /// Starts `flock host --name NAME` for one run against `endpoint` with `secret`.
    fn start(tmp: &TempDir, name: &str, endpoint: &str, secret: &Path) -> Self {
        let tag = tmp.0.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let root = PathBuf::from(format!("/dev/shm/{tag}-host-{name}"));
        let log = tmp.path(&format!("host-{name}.log"));
        let file = std::fs::File::create(&log).expect("log");
        let out = tmp.path(&format!("host-{name}"));
        let child = Command::new(env!("CARGO_BIN_EXE_flock"))
            .args(["host", "--connect", endpoint, "--name", name, "--runs", "1"])
            .arg("--secret")
            .arg(secret)
            .arg("--out")
            .arg(&out)
            .env("FLOCK_IPC_ROOT", &root)
            .current_dir(workspace())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(file)
            .process_group(0)
            .spawn()
            .expect("flock host starts");
        Self { child, root, log }
    }

    /// Kills the whole host at once (its `flock host`, gateway and sensors), as a machine that
    /// loses power.
    fn kill(&mut self) {
        let _ = nix::sys::signal::killpg(
            nix::unistd::Pid::from_raw(self.child.id() as i32),
            nix::sys::signal::Signal::SIGKILL,
        );
        let _ = self.child.wait();
    }

    /// Waits until `flock host` has ended (it serves one run); its stderr.
    fn finish(&mut self) -> String {
        let until = Instant::now() + Duration::from_secs(30);
        while self.child.try_wait().expect("try_wait").is_none() && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(20));
        }
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// The files of the host's part of run `run` (number `k` of the plan) left in shared memory.
    fn files_left(&self, run: &str, k: usize) -> Vec<PathBuf> {
        files_of(&format!("{run}-h{k}"))
    }
}

impl Drop for SimulatedHost {
    fn drop(&mut self) {
        self.kill();
        // What a killed host left: `flock clean` of its own folder removes it.
        let _ = Command::new(env!("CARGO_BIN_EXE_flock"))
            .arg("clean")
            .env("FLOCK_IPC_ROOT", &self.root)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
        let _ = std::fs::remove_dir_all(&self.root);
    }
}

/// A port of loopback nobody listens on.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("a port")
}

/// Writes a secret (`user:password`, mode 600) and a hosts file naming `hosts` (the world's
/// first) with `extra` lines; returns the hosts file, the secret and the endpoint.
fn hosts_file(tmp: &TempDir, hosts: &[&str], extra: &str, password: &str) -> (PathBuf, PathBuf, String) {
    let secret = tmp.path("run.secret");
    std::fs::write(&secret, format!("flock:{password}\n")).expect("secret");
    std::fs::set_permissions(&secret, std::fs::Permissions::from_mode(0o600)).expect("chmod");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let mut text = format!("listen = \"{endpoint}\"\nsecret = \"run.secret\"\n{extra}\n");
    for h in hosts {
        text.push_str(&format!("[[host]]\nname = \"{h}\"\n"));
    }
    let path = tmp.path("hosts.toml");
    std::fs::write(&path, text).expect("hosts file");
    (path, secret, endpoint)
}

const PASSWORD: &str = "a-password-of-this-test-0123456789";

/// `flock run SCENARIO --hosts FILE` with the guard's run id into `tmp`'s `run/`.
fn run_args(tmp: &TempDir, guard: &RunGuard, scenario: &str, hosts: &Path, sets: &[&str]) -> (String, Vec<String>) {
    let dir = tmp.arg("run");
    let mut run = args(&["run", scenario, "--quiet", "--out", &dir, "--run-id", guard.run()]);
    run.extend(["--hosts".to_string(), hosts.display().to_string()]);
    for s in sets {
        run.extend(args(&["--set", s]));
    }
    (dir, run)
}

fn summary(dir: &str) -> serde_json::Value {
    serde_json::from_slice(&read(dir, "summary.json")).expect("summary")
}

/// The crossing count of `kind` from `from` to `to` in a summary's hosts report.
fn crossed(summary: &serde_json::Value, from: &str, to: &str, kind: &str) -> u64 {
    let rows = summary["multi_process"]["hosts"]["crossings"].as_array().expect("crossings");
    let row = rows.iter().find(|r| r["from"] == from && r["to"] == to && r["kind"] == kind);
    row.and_then(|r| r["messages"].as_u64()).unwrap_or(0)
}

#[test]
fn the_narrow_gap_on_two_hosts_is_byte_identical_to_flock_sim() {
    let tmp = TempDir::new("mh-gap");
    let guard = RunGuard::new("mhgap");
    let (hosts, secret, endpoint) = hosts_file(&tmp, &["a", "b"], "assign = \"by-position\"", PASSWORD);
    let mut b = SimulatedHost::start(&tmp, "b", &endpoint, &secret);
    let (dir, run) = run_args(&tmp, &guard, "scenarios/narrow-gap.toml", &hosts, &[]);
    let (status, err) = launch(&run, tmp.path("run.err")).wait(WATCHDOG);
    assert!(status.success(), "flock run --hosts: {err}\nhost b: {}", b.finish());
    let sim = flock_sim(&tmp, "scenarios/narrow-gap.toml", &[], "gap");
    assert_same_outputs(&sim, &dir);
    let s = summary(&dir);
    let h = &s["multi_process"]["hosts"];
    assert_eq!(h["hosts"], serde_json::json!([{"name": "a", "sensors": 25}, {"name": "b", "sensors": 25}]));
    // Every round, each of b's 25 sensors is observed across and answers across.
    let rounds = s["steps"].as_u64().expect("steps") + 1;
    assert_eq!(crossed(&s, "a", "b", "observation"), 25 * rounds);
    assert_eq!(crossed(&s, "b", "a", "control"), 25 * rounds);
    // Stripes by position: only the pairs in range across the stripe's edge cross, far fewer
    // beacons than every sensor sends.
    let beacons_sent: u64 = s["messages_by_kind"]["beacon"].as_u64().expect("beacons");
    let crossing = crossed(&s, "a", "b", "beacon") + crossed(&s, "b", "a", "beacon");
    assert!(crossing > 0 && crossing < beacons_sent, "{crossing} of {beacons_sent} beacons crossed");
    let csv = String::from_utf8(read(&dir, "crossings.csv")).expect("utf-8");
    assert!(csv.starts_with("from,to,kind,messages,bytes\n") && csv.contains("\nb,a,control,"), "{csv}");
    let log = b.finish();
    assert!(log.contains("ended"), "host b: {log}");
    assert_nothing_left(&guard);
    assert!(b.files_left(guard.run(), 1).is_empty(), "host b left files");
}

#[test]
fn case_1_on_three_hosts_is_byte_identical_to_flock_sim() {
    let tmp = TempDir::new("mh-case1");
    let guard = RunGuard::new("mhc1");
    let (hosts, secret, endpoint) = hosts_file(&tmp, &["a", "b", "c"], "", PASSWORD);
    let mut b = SimulatedHost::start(&tmp, "b", &endpoint, &secret);
    let mut c = SimulatedHost::start(&tmp, "c", &endpoint, &secret);
    let (dir, run) = run_args(&tmp, &guard, "scenarios/case1-split.toml", &hosts, &[]);
    let (status, err) = launch(&run, tmp.path("run.err")).wait(WATCHDOG);
    assert!(status.success(), "flock run --hosts: {err}\nhost b: {}\nhost c: {}", b.finish(), c.finish());
    let sim = flock_sim(&tmp, "scenarios/case1-split.toml", &[], "case1");
    assert_same_outputs(&sim, &dir);
    let s = summary(&dir);
    let split = &s["splits"][0];
    assert_eq!(split["moved"].as_u64(), Some(60), "{split}");
    // SGGP's messages cross between the two other hosts too (through the world's router).
    let protocol: u64 =
        ["count", "grow", "grown"].iter().map(|k| crossed(&s, "b", "c", k) + crossed(&s, "c", "b", k)).sum();
    assert!(protocol > 0, "no protocol message crossed between b and c");
    for (host, log) in [("b", b.finish()), ("c", c.finish())] {
        assert!(log.contains("ended"), "host {host}: {log}");
    }
    assert_nothing_left(&guard);
    assert!(b.files_left(guard.run(), 1).is_empty() && c.files_left(guard.run(), 2).is_empty(), "hosts left files");
}

#[test]
fn a_killed_host_is_detected_reported_and_survived() {
    let tmp = TempDir::new("mh-kill");
    let guard = RunGuard::new("mhkill");
    let (hosts, secret, endpoint) = hosts_file(&tmp, &["a", "b", "c"], "", PASSWORD);
    let mut b = SimulatedHost::start(&tmp, "b", &endpoint, &secret);
    let mut c = SimulatedHost::start(&tmp, "c", &endpoint, &secret);
    let (dir, run) = run_args(&tmp, &guard, "scenarios/narrow-gap.toml", &hosts, &["duration=2.0"]);
    let mut launched = launch(&run, tmp.path("run.err"));
    // Kill host b once the rounds are well under way.
    launched.wait_for_text(&Path::new(&dir).join("trajectory.csv"), "\n200,");
    b.kill();
    let (status, err) = launched.wait(WATCHDOG);
    assert_eq!(status.code(), Some(3), "the run completes, with sensors dead: {err}");
    assert!(err.contains("host b was lost in round") && err.contains("of host b, lost in round"), "{err}");
    let s = summary(&dir);
    assert_eq!(s["completed"], true);
    let b_sensors: Vec<u64> = (0..50).filter(|i| i % 3 == 1).collect();
    let mut dead: Vec<u64> =
        s["deaths"].as_array().expect("deaths").iter().filter_map(|d| d["sensor"].as_u64()).collect();
    dead.sort_unstable();
    assert_eq!(dead, b_sensors, "exactly host b's sensors died");
    let ticks: std::collections::BTreeSet<u64> =
        s["deaths"].as_array().expect("deaths").iter().filter_map(|d| d["tick"].as_u64()).collect();
    assert_eq!(ticks.len(), 1, "all in one round: {ticks:?}");
    assert!(s["multi_process"]["hosts"]["lost"]["b"].as_u64().is_some(), "{}", s["multi_process"]["hosts"]);
    // Host c carried on to the end with the world.
    let log = c.finish();
    assert!(log.contains("16 sensors, ended"), "host c: {log}");
    assert_nothing_left(&guard);
    assert!(c.files_left(guard.run(), 2).is_empty(), "host c left files");
}

#[test]
fn a_host_that_never_connects_fails_the_run_fast_with_its_name() {
    let tmp = TempDir::new("mh-never");
    let guard = RunGuard::new("mhnever");
    let (hosts, secret, endpoint) = hosts_file(&tmp, &["a", "b", "c"], "connect_timeout_s = 2", PASSWORD);
    let _b = SimulatedHost::start(&tmp, "b", &endpoint, &secret);
    let (dir, run) = run_args(&tmp, &guard, "scenarios/narrow-gap.toml", &hosts, &[]);
    let started = Instant::now();
    let (status, err) = launch(&run, tmp.path("run.err")).wait(WATCHDOG);
    assert!(!status.success());
    assert!(err.contains("host c never connected to"), "{err}");
    assert!(started.elapsed() < Duration::from_secs(30), "took {:?}", started.elapsed());
    assert!(Path::new(&dir).join("INCOMPLETE").exists(), "the run directory says it is incomplete");
    assert_nothing_left(&guard);
}

#[test]
fn a_host_with_the_wrong_secret_is_refused() {
    let tmp = TempDir::new("mh-secret");
    let guard = RunGuard::new("mhsecret");
    let (hosts, _, endpoint) = hosts_file(&tmp, &["a", "b"], "connect_timeout_s = 3", PASSWORD);
    let wrong = tmp.path("wrong.secret");
    std::fs::write(&wrong, "flock:not-the-password-of-this-run-99\n").expect("secret");
    std::fs::set_permissions(&wrong, std::fs::Permissions::from_mode(0o600)).expect("chmod");
    let b = SimulatedHost::start(&tmp, "b", &endpoint, &wrong);
    let (_, run) = run_args(&tmp, &guard, "scenarios/narrow-gap.toml", &hosts, &[]);
    let (status, err) = launch(&run, tmp.path("run.err")).wait(WATCHDOG);
    assert!(!status.success());
    assert!(err.contains("host b never connected to"), "{err}");
    let log = std::fs::read_to_string(&b.log).unwrap_or_default();
    assert!(!log.contains("connected to tcp"), "the host was admitted: {log}");
    assert_nothing_left(&guard);
}

#[test]
fn what_a_run_over_hosts_cannot_do_is_refused_with_status_2() {
    let tmp = TempDir::new("mh-refuse");
    let guard = RunGuard::new("mhrefuse");
    let (hosts, _, _) = hosts_file(&tmp, &["a", "b"], "", PASSWORD);
    let hosts = hosts.display().to_string();
    let one = tmp.path("one.toml");
    std::fs::write(&one, "listen = \"tcp/127.0.0.1:7447\"\nsecret = \"run.secret\"\n[[host]]\nname = \"a\"\n")
        .expect("write");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (args(&["--pace", "realtime"]), "lock-step only"),
        (args(&["--wait", "poll"]), "--wait poll"),
        (args(&["--set", "faults.crashes=[{sensor=3,round=5}]"]), "faults.crashes"),
        (vec!["--hosts".into(), one.display().to_string()], "at least two hosts"),
    ];
    for (extra, expected) in cases {
        let mut run =
            args(&["run", "scenarios/narrow-gap.toml", "--quiet", "--out", &tmp.arg("never"), "--run-id", guard.run()]);
        if !extra.contains(&"--hosts".to_string()) {
            run.extend(["--hosts".to_string(), hosts.clone()]);
        }
        run.extend(extra);
        let (status, err) = launch(&run, tmp.path("refused.err")).wait(WATCHDOG);
        assert_eq!(status.code(), Some(2), "{err}");
        assert!(err.contains(expected), "{expected}: {err}");
        assert!(!tmp.path("never").exists(), "no run directory for a refused run");
    }
    assert_nothing_left(&guard);
}
