//! Attacks on a running `flock run` from a process outside it (this test process), as another
//! process of the same user or another user would make them: a second launcher with the same
//! run id, services made before the run, a sensor's publisher slot taken, subscriber slots
//! squatted, files opened by another user. Each is refused or reported; none lets a forged
//! message in.

#[allow(dead_code)]
mod support;

use flock_ipc::{run_config, RunId};
use flock_proto::{codec, AgentId, Beacon, Body, Destination, Envelope, TargetId};
use flock_testkit::{files_of, RunGuard, TempDir};
use iceoryx2::prelude::*;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use support::{assert_nothing_left, assert_same_outputs, flock_run_args, flock_sim, launch, read, WATCHDOG};

const SETS: [&str; 2] = ["sensors.count=20", "duration=2"];

/// The run's own iceoryx2 node in this (outside) process. Its ports outlive the run's files
/// (the launcher removes them all at its end), which iceoryx2 would warn about on drop.
fn outsider_node(run: &RunId) -> Node<ipc::Service> {
    set_log_level(LogLevel::Fatal);
    NodeBuilder::new().config(&run_config(run)).create::<ipc::Service>().expect("node")
}

/// Waits until the launcher of run `run` has begun making its services (watching the folder
/// of service entries, as an attacker would: a node of its own made earlier would make the
/// launcher refuse the run id), then opens service `name` as soon as it exists (never makes
/// it). The node is returned with the service, which belongs to it.
fn open_when_made(
    run: &RunId,
    name: &str,
) -> (Node<ipc::Service>, iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [u8], ()>) {
    let until = Instant::now() + WATCHDOG;
    let services = Path::new(&flock_ipc::root_path()).join("services");
    let prefix = format!("flock_{}_", run.as_str());
    let begun = || {
        std::fs::read_dir(&services)
            .map(|d| d.flatten().any(|e| e.file_name().to_string_lossy().starts_with(&prefix)))
            .unwrap_or(false)
    };
    while !begun() {
        assert!(Instant::now() < until, "the run never made a service");
        std::thread::yield_now();
    }
    let node = outsider_node(run);
    let name = ServiceName::new(name).expect("name");
    loop {
        if let Ok(service) = node.service_builder(&name).publish_subscribe::<[u8]>().open() {
            return (node, service);
        }
        assert!(Instant::now() < until, "the run never made {name}");
        std::thread::yield_now();
    }
}

/// A well-formed beacon claiming to come from `id`, at a position that is not a number.
fn forged_beacon(id: u32, round: u64) -> Vec<u8> {
    let beacon = Beacon {
        id: AgentId(id),
        round,
        t: round as f64 * 0.002,
        q: [f64::NAN, f64::NAN],
        p: [0.0, 0.0],
        d_alpha: 7.0,
        r_alpha: 8.4,
        r: 8.4,
        group: TargetId(0),
        sggp: None,
        progress: None,
    };
    let envelope = Envelope { from: AgentId(id), to: Destination::Broadcast, body: Body::Beacon(beacon) };
    let mut bytes = Vec::new();
    codec::encode(&envelope, &mut bytes);
    bytes
}

#[test]
fn a_second_run_with_a_run_id_in_use_is_refused_and_the_first_is_untouched() {
    let tmp = TempDir::new("acc-twice");
    let guard = RunGuard::new("twice");
    let sim = flock_sim(&tmp, "scenarios/free-space.toml", &SETS, "event");
    let (dir, run) = flock_run_args(&tmp, &guard, "scenarios/free-space.toml", &SETS, "event");
    let mut first = launch(&run, tmp.path("first.err"));
    first.wait_for_text(&Path::new(&dir).join("logs/world.log"), "run starts");
    let second_dir = tmp.arg("second");
    let mut second = run.clone();
    let out = second.iter().position(|a| a == "--out").expect("--out") + 1;
    second[out] = second_dir.clone();
    let (status, err) = launch(&second, tmp.path("second.err")).wait(WATCHDOG);
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("run id `{}` is in use", guard.run())), "{err}");
    assert!(!Path::new(&second_dir).exists(), "a refused run makes no run directory");
    let (status, err) = first.wait(WATCHDOG);
    assert!(status.success(), "the first run is not disturbed: {err}");
    assert_same_outputs(&sim, &dir);
    assert_nothing_left(&guard);
}

#[test]
fn a_run_whose_id_has_a_live_process_already_is_refused() {
    let tmp = TempDir::new("acc-made");
    let guard = RunGuard::new("made");
    let node = outsider_node(&guard.id);
    // A beacon service made before the run, with room for two publishers.
    let name = ServiceName::new(&format!("flock/{}/beacon/5", guard.run())).expect("name");
    let _service = node.service_builder(&name).publish_subscribe::<[u8]>().max_publishers(2).create().expect("made");
    let (dir, run) = flock_run_args(&tmp, &guard, "scenarios/free-space.toml", &SETS, "event");
    let (status, err) = launch(&run, tmp.path("run.err")).wait(WATCHDOG);
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("has live processes"), "{err}");
    assert!(!Path::new(&dir).exists(), "a refused run makes no run directory");
}

#[test]
fn a_process_that_takes_a_sensors_publisher_slot_gets_no_beacon_accepted() {
    let tmp = TempDir::new("acc-forge");
    let guard = RunGuard::new("forge");
    let sim = flock_sim(&tmp, "scenarios/free-space.toml", &SETS, "event");
    let (dir, run) = flock_run_args(&tmp, &guard, "scenarios/free-space.toml", &SETS, "event");
    let stop = Arc::new(AtomicBool::new(false));
    let forger = {
        let (run, stop) = (guard.id.clone(), stop.clone());
        std::thread::spawn(move || {
            let (_node, service) = open_when_made(&run, &format!("flock/{}/beacon/5", run.as_str()));
            let Ok(publisher) = service.publisher_builder().initial_max_slice_len(2048).create() else {
                return false;
            };
            let mut round = 0;
            while !stop.load(Ordering::Relaxed) {
                let bytes = forged_beacon(5, round);
                if let Ok(sample) = publisher.loan_slice_uninit(bytes.len()) {
                    let _ = sample.write_from_slice(&bytes).send();
                }
                round += 1;
                std::thread::sleep(Duration::from_micros(200));
            }
            true
        })
    };
    let (status, err) = launch(&run, tmp.path("run.err")).wait(WATCHDOG);
    stop.store(true, Ordering::Relaxed);
    let took_the_slot = forger.join().expect("forger");
    eprintln!("the forger {} the publisher slot", if took_the_slot { "took" } else { "did not get" });
    if took_the_slot {
        assert_eq!(status.code(), Some(1), "{err}");
        let outsider = format!("outside this run (pids [{}])", std::process::id());
        assert!(err.contains("beacon/5") && err.contains(&outsider), "the sensor names the outsider: {err}");
        assert!(!Path::new(&dir).join("trajectory.csv").exists(), "no round ran: {err}");
    } else {
        // The sensor was first: its slot was the only one, so nothing forged went out.
        assert!(status.success(), "{err}");
        assert_same_outputs(&sim, &dir);
    }
    assert_nothing_left(&guard);
}

#[test]
fn squatted_subscriber_slots_are_reported_with_the_squatter_not_blamed_on_the_limit() {
    let tmp = TempDir::new("acc-squat");
    let guard = RunGuard::new("squat");
    let (dir, mut run) = flock_run_args(&tmp, &guard, "scenarios/free-space.toml", &SETS, "event");
    run.extend(["--max-listeners".to_string(), "19".to_string()]);
    let stop = Arc::new(AtomicBool::new(false));
    let squatter = {
        let (run, stop) = (guard.id.clone(), stop.clone());
        std::thread::spawn(move || {
            let (_node, service) = open_when_made(&run, &format!("flock/{}/beacon/5", run.as_str()));
            let mut held = Vec::new();
            while let Ok(subscriber) = service.subscriber_builder().create() {
                held.push(subscriber);
            }
            while !stop.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(5));
            }
            held.len()
        })
    };
    let (status, err) = launch(&run, tmp.path("run.err")).wait(WATCHDOG);
    stop.store(true, Ordering::Relaxed);
    let squatted = squatter.join().expect("squatter");
    assert!(squatted > 0, "the squatter took slots");
    assert_ne!(status.code(), Some(0), "{err}");
    let pid = std::process::id();
    assert!(err.contains(&format!("process {pid} holds a subscriber on `flock/{}/beacon/5`", guard.run())), "{err}");
    assert!(!err.contains("raise --max-listeners"), "the limit is not blamed: {err}");
    if Path::new(&dir).join("summary.json").exists() {
        let summary: serde_json::Value = serde_json::from_slice(&read(&dir, "summary.json")).expect("summary");
        let listed = summary["multi_process"]["outsiders"].as_array().map_or(0, Vec::len);
        assert!(listed > 0, "summary.json lists the outsiders: {summary}");
    }
    assert_nothing_left(&guard);
}

#[test]
fn no_file_of_a_run_is_open_to_other_users() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = TempDir::new("acc-modes");
    let guard = RunGuard::new("modes");
    let (dir, run) = flock_run_args(&tmp, &guard, "scenarios/free-space.toml", &SETS, "event");
    let mut launched = launch(&run, tmp.path("run.err"));
    launched.wait_for_text(&Path::new(&dir).join("logs/world.log"), "run starts");
    let files = files_of(guard.run());
    assert!(files.len() > 20, "the run's files: {files:?}");
    let mode = |p: &Path| std::fs::metadata(p).map(|m| m.permissions().mode() & 0o777).unwrap_or(0);
    let open: Vec<String> =
        files.iter().filter(|p| mode(p) & 0o077 != 0).map(|p| format!("{} {:o}", p.display(), mode(p))).collect();
    assert!(open.is_empty(), "files open to others: {open:?}");
    assert_eq!(mode(Path::new(&flock_ipc::root_path())), 0o700, "the iceoryx2 folder is this user's alone");
    use std::os::unix::fs::MetadataExt;
    use std::os::unix::process::CommandExt;
    if std::fs::metadata("/proc/self").map(|m| m.uid()).ok() == Some(0) {
        // As `nobody`: the node-counter segment that every user could once write to.
        let mgmt = files.iter().find(|p| p.to_string_lossy().ends_with(".global_mgmt")).expect("management segment");
        let write = std::process::Command::new("sh")
            .args(["-c", &format!("printf 0123456789abcdef > {}", mgmt.display())])
            .uid(65534)
            .gid(65534)
            .stderr(std::process::Stdio::null())
            .status()
            .expect("sh as nobody");
        assert!(!write.success(), "another user wrote to {}", mgmt.display());
    }
    let (status, err) = launched.wait(WATCHDOG);
    assert!(status.success(), "{err}");
    assert_nothing_left(&guard);
}
