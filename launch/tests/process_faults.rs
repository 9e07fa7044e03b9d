//! Process faults (`[[faults.processes]]`) under `flock run`, each with its outcome: the run goes
//! on, what the others rejected is counted per sensor and in `summary.json`, memory stays within
//! its bound, and the report names the faulty sensor. The faulty sensors, their rounds and
//! their rates are drawn from a seed per test.

#[allow(dead_code)]
mod support;

use flock_core::draws::Draws;
use flock_testkit::{workspace, RunGuard, TempDir};
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::ExitStatus;
use support::{args, assert_nothing_left, assert_same_outputs, flock_sim, launch, read, signal, WATCHDOG};

/// Free space with `sensors` sensors for `duration` s, started close enough that every sensor
/// hears others from the first round (a faulty sensor nobody hears harms nobody): `(sets,
/// rounds answered)`.
fn free_space(sensors: u32, duration: f64) -> (Vec<String>, u64) {
    let sets = vec![
        format!("sensors.count={sensors}"),
        format!("duration={duration}"),
        "sensors.random_box.max=[35.0, 35.0]".to_string(),
    ];
    (sets, (duration / 0.002).round() as u64 + 1)
}

/// `scenario` (in the workspace) with `faults` appended, written to `tmp`'s `name`.
fn with_faults(tmp: &TempDir, scenario: &str, name: &str, faults: &str) -> String {
    let text = std::fs::read_to_string(workspace().join(scenario)).expect("scenario");
    let path = tmp.path(name);
    std::fs::write(&path, format!("{text}\n{faults}")).expect("write");
    path.display().to_string()
}

/// The command line of `flock run scenario --set sets... extra...` into `tmp`'s `run-<tag>`
/// under the guard's run id, and that directory.
fn run_args(
    tmp: &TempDir,
    guard: &RunGuard,
    scenario: &str,
    sets: &[String],
    extra: &[&str],
    tag: &str,
) -> (String, Vec<String>) {
    let dir = tmp.arg(&format!("run-{tag}"));
    let mut run = args(&["run", scenario, "--quiet", "--out", &dir, "--run-id", guard.run()]);
    for s in sets {
        run.extend(args(&["--set", s]));
    }
    run.extend(args(extra));
    (dir, run)
}

/// Runs [`run_args`]' `flock run`; returns the run directory, the exit status and stderr.
fn flock_run(
    tmp: &TempDir,
    guard: &RunGuard,
    scenario: &str,
    sets: &[String],
    extra: &[&str],
    tag: &str,
) -> (String, ExitStatus, String) {
    let (dir, run) = run_args(tmp, guard, scenario, sets, extra, tag);
    let (status, err) = launch(&run, tmp.path(&format!("run-{tag}.err"))).wait(WATCHDOG);
    (dir, status, err)
}

fn json(dir: &str, name: &str) -> Value {
    serde_json::from_slice(&read(dir, name)).unwrap_or_else(|e| panic!("{dir}/{name}: {e}"))
}

/// Sensor `id`'s own figures (`logs/agent-<id>.json`).
fn stats(dir: &str, id: u32) -> Value {
    json(dir, &format!("logs/agent-{id}.json"))
}

/// The sensors `summary.json` names as suspects.
fn suspects(summary: &Value) -> BTreeSet<u64> {
    let list = summary["multi_process"]["suspects"].as_array().expect("suspects");
    list.iter().map(|s| s["sensor"].as_u64().expect("id")).collect()
}

/// Asserts that `summary.json` names every sensor of `faulty` as a suspect, and any other only
/// for deadlines it missed (an honest sensor of a loaded machine can miss a short deadline).
fn assert_suspects(summary: &Value, faulty: &[u64]) {
    let list = summary["multi_process"]["suspects"].as_array().expect("suspects");
    for id in faulty {
        assert!(suspects(summary).contains(id), "sensor {id} is not named: {list:?}");
    }
    for s in list.iter().filter(|s| !faulty.contains(&u(&s["sensor"]))) {
        let why = s["why"].as_array().expect("why");
        assert!(why.iter().all(|l| l.as_str().is_some_and(|l| l.starts_with("missed "))), "an honest suspect: {s}");
    }
}

/// The senders whose messages someone rejected.
fn rejected_senders(summary: &Value) -> BTreeSet<u64> {
    let by_sender = summary["multi_process"]["rejected"]["by_sender"].as_object().expect("by_sender");
    by_sender.keys().map(|k| k.parse().expect("id")).collect()
}

/// `k` distinct sensors of `0..n`.
fn distinct(draws: &mut Draws, n: u64, k: usize) -> Vec<u64> {
    let mut picked = Vec::new();
    while picked.len() < k {
        let id = draws.below(n);
        if !picked.contains(&id) {
            picked.push(id);
        }
    }
    picked
}

fn u(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

/// Forgeries, garbage, a flood within the port's buffer and slow steps, each by another sensor:
/// every bad sample is rejected and counted against its sender, and the run is exactly the
/// clean run of `flock sim` (an honest sensor of free space sends one beacon a round, and each
/// faulty one at most three more, so its port's buffer of eight holds two rounds of them and
/// none of its honest messages is lost).
#[test]
fn forgeries_garbage_small_floods_and_slow_steps_are_rejected_and_change_nothing() {
    let tmp = TempDir::new("pf-reject");
    let guard = RunGuard::new("pf-reject");
    let mut draws = Draws(0x5EED_0017);
    let (n, (sets, rounds)) = (30, free_space(30, 0.4));
    let ids = distinct(&mut draws, n, 5);
    let (forger, claimed, garbler, flooder, slow) = (ids[0], ids[1], ids[2], ids[3], ids[4]);
    let (g_from, g_len) = (draws.below(100), 20 + draws.below(60));
    let (s_from, s_len) = (10 + draws.below(150), 6);
    let per_round = 1 + draws.below(3);
    let faults = format!(
        "[[faults.processes]]\nsensor = {forger}\nkind = \"forge\"\nclaims = {claimed}\nper_round = {per_round}\n\
         [[faults.processes]]\nsensor = {garbler}\nkind = \"garbage\"\nround = {g_from}\nend_round = {}\n\
         [[faults.processes]]\nsensor = {flooder}\nkind = \"flood\"\nper_round = {per_round}\n\
         [[faults.processes]]\nsensor = {slow}\nkind = \"slow\"\nround = {s_from}\nend_round = {}\nextra_ms = 300\n",
        g_from + g_len,
        s_from + s_len
    );
    let scenario = with_faults(&tmp, "scenarios/free-space.toml", "faulty.toml", &faults);
    let sets_ref: Vec<&str> = sets.iter().map(String::as_str).collect();
    let sim = flock_sim(&tmp, "scenarios/free-space.toml", &sets_ref, "clean");
    // A deadline of 200 ms: each slow step (300 ms) misses one, and the world waits on.
    let (run, status, err) = flock_run(&tmp, &guard, &scenario, &sets, &["--deadline-ms", "200"], "faulty");
    assert!(status.success(), "flock run: {err}");
    assert_same_outputs(&sim, &run);
    assert_nothing_left(&guard);

    let summary = json(&run, "summary.json");
    let mp = &summary["multi_process"];
    let by_sender = &mp["rejected"]["by_sender"];
    let misbehaved = |id: u64| &mp["misbehaved"][id.to_string()];
    // Each faulty process's own account of what it did.
    assert_eq!(u(&misbehaved(forger)["forged"]), per_round * rounds);
    assert_eq!(u(&misbehaved(forger)["foreign_publisher_refused"]), 1, "the claimed sensor's port is its own");
    assert_eq!(u(&misbehaved(garbler)["garbage_samples"]), g_len);
    assert_eq!(u(&misbehaved(garbler)["oversized_refused"]), g_len, "no sample beyond the port's size is sent");
    assert_eq!(u(&misbehaved(garbler)["garbage_controls"]), g_len);
    assert_eq!(u(&misbehaved(flooder)["flood_beacons"]), per_round * rounds);
    assert_eq!(u(&misbehaved(flooder)["flood_controls"]), per_round * rounds);
    assert_eq!(u(&misbehaved(slow)["slow_ms"]), 300 * s_len);
    // What the others rejected, by reason, against the right sender only.
    assert_eq!(rejected_senders(&summary), BTreeSet::from([forger, garbler, flooder]), "{faults}{}", mp["rejected"]);
    let only = |id: u64, reason: &str| {
        let r = &by_sender[id.to_string()];
        let total: u64 =
            ["undecodable", "forged", "excess", "from_the_future", "quarantined"].iter().map(|k| u(&r[k])).sum();
        assert!(u(&r[reason]) > 0 && u(&r[reason]) == total, "sensor {id}: only `{reason}`: {r}");
        total
    };
    // Every listener of the forger rejects each forgery: at least one per round.
    assert!(only(forger, "forged") >= per_round * rounds);
    assert!(only(garbler, "undecodable") <= g_len * 29);
    assert!(only(flooder, "excess") <= per_round * rounds * 29);
    let controls = &mp["controls_rejected"];
    let g = &controls[garbler.to_string()];
    assert_eq!(u(&g["other_sender"]) + u(&g["nonsense"]), g_len, "every control of random bits: {g}");
    // The flood's copies of its controls (some are pushed out of the control port's buffer of
    // four by the next ones before the world reads them).
    let f = u(&controls[flooder.to_string()]["excess"]);
    assert!((1..=per_round * rounds).contains(&f), "{f} copies of controls rejected");
    assert_eq!(controls.as_object().map(|c| c.len()), Some(2), "{controls}");
    // The slow sensor: a deadline missed each slow step, and the slowest answers.
    // At least one a slow step (more only on a machine loaded beyond another 100 ms).
    let missed = u(&mp["deadline_misses"][slow.to_string()]);
    assert!((s_len..=2 * s_len).contains(&missed), "{}", mp["deadline_misses"]);
    let slowest = &mp["slowest_answers"][0];
    assert_eq!(u(&slowest["sensor"]), slow);
    assert!(slowest["max_ms"].as_f64().is_some_and(|ms| ms >= 300.0), "{slowest}");
    assert_suspects(&summary, &[forger, garbler, flooder, slow]);
    for id in 0..n as u32 {
        assert_eq!(stats(&run, id)["ending"], "finished", "sensor {id}");
    }
}

/// A flood far beyond its port's buffer: the neighbours read at most a buffer of its samples a
/// round and keep at most one beacon of it, so neither their work nor their memory grows with
/// the flood; the flooder only drowns its own messages (its neighbours miss some of its
/// beacons), and the run goes on with every sensor.
#[test]
fn a_flood_beyond_its_ports_buffer_costs_the_others_a_bounded_memory() {
    let tmp = TempDir::new("pf-flood");
    let (clean_guard, guard) = (RunGuard::new("pf-clean"), RunGuard::new("pf-flood"));
    let mut draws = Draws(0x5EED_0023);
    let (n, (sets, rounds)) = (30, free_space(30, 0.4));
    let flooder = draws.below(n);
    let per_round = 500 + draws.below(1500);
    let faults = format!("[[faults.processes]]\nsensor = {flooder}\nkind = \"flood\"\nper_round = {per_round}\n");
    let scenario = with_faults(&tmp, "scenarios/free-space.toml", "flood.toml", &faults);
    let (clean, status, err) = flock_run(&tmp, &clean_guard, "scenarios/free-space.toml", &sets, &[], "clean");
    assert!(status.success(), "clean flock run: {err}");
    let (run, status, err) = flock_run(&tmp, &guard, &scenario, &sets, &[], "flood");
    assert!(status.success(), "flock run with a flood: {err}");
    assert_nothing_left(&guard);
    assert_nothing_left(&clean_guard);

    let summary = json(&run, "summary.json");
    let mp = &summary["multi_process"];
    assert_eq!(u(&mp["misbehaved"][flooder.to_string()]["flood_beacons"]), per_round * rounds);
    assert_eq!(rejected_senders(&summary), BTreeSet::from([flooder]));
    let excess = u(&mp["rejected"]["by_sender"][flooder.to_string()]["excess"]);
    assert!(excess > 0, "copies of the flood are rejected");
    // Its neighbours put it in quarantine, and only it.
    let quarantined_by = mp["rejected"]["quarantined_by"].as_object().expect("quarantined_by");
    assert_eq!(quarantined_by.keys().collect::<Vec<_>>(), vec![&flooder.to_string()]);
    assert!(u(&mp["rejected"]["by_sender"][flooder.to_string()]["quarantined"]) > 0);
    // Each receiver reads at most its buffer (8) of the flooder's port a round.
    let by_receiver = mp["rejected"]["by_receiver"].as_object().expect("by_receiver");
    for (receiver, count) in by_receiver {
        assert!(u(count) <= 8 * rounds, "sensor {receiver} rejected {count} in {rounds} rounds");
    }
    let listeners = u(&mp["max_listeners"]) as usize;
    let held = u(&mp["rejected"]["held_most"]) as usize;
    assert!(
        held <= flock_proto::admission::held_per_sender(flock_proto::admission::LOCKSTEP_LEAD) * listeners,
        "held {held}"
    );
    let clean_summary = json(&clean, "summary.json");
    let rss = |s: &Value| u(&s["multi_process"]["agents"]["peak_rss_kb_max"]);
    assert!(
        rss(&summary) <= rss(&clean_summary) + 2048,
        "peak RSS {} kB against {} kB",
        rss(&summary),
        rss(&clean_summary)
    );
    assert_eq!(u(&mp["agents"]["reported"]), n, "every sensor lived to write its figures");
    assert_eq!(summary["deaths"], serde_json::json!([]));
    assert_suspects(&summary, &[flooder]);
    let copies = u(&mp["controls_rejected"][flooder.to_string()]["excess"]);
    assert!(copies > 0, "the world rejects the copies of the flooder's controls");
}

/// Two hung sensors: the world stops each process at its round, waits five deadlines and
/// declares it dead there; the one continued later finds itself dead and exits, the one never
/// continued is killed when the run ends. The run before the first hang is the clean run's.
#[test]
fn a_hung_sensor_is_declared_dead_within_its_deadlines_and_its_process_ends() {
    let tmp = TempDir::new("pf-hang");
    let guard = RunGuard::new("pf-hang");
    let mut draws = Draws(0x5EED_0029);
    let (n, (sets, _)) = (20, free_space(20, 0.5));
    let ids = distinct(&mut draws, n, 2);
    let (resumed, never) = (ids[0], ids[1]);
    let (first, second) = (20 + draws.below(60), 120 + draws.below(100));
    let faults = format!(
        "[[faults.processes]]\nsensor = {resumed}\nkind = \"hang\"\nround = {first}\nresume_round = {}\n\
         [[faults.processes]]\nsensor = {never}\nkind = \"hang\"\nround = {second}\n",
        first + 30
    );
    let scenario = with_faults(&tmp, "scenarios/free-space.toml", "hang.toml", &faults);
    let (run, status, err) = flock_run(&tmp, &guard, &scenario, &sets, &["--deadline-ms", "100"], "hang");
    assert_eq!(status.code(), Some(3), "the run completes with sensors dead: {err}");
    assert_nothing_left(&guard);

    let summary = json(&run, "summary.json");
    let mp = &summary["multi_process"];
    let deaths: Vec<(u64, u64, String)> = (summary["deaths"].as_array().expect("deaths").iter())
        .map(|d| (u(&d["sensor"]), u(&d["tick"]), d["reason"].as_str().unwrap_or_default().to_string()))
        .collect();
    let silent = "missed 5 deadlines in a row".to_string();
    assert_eq!(deaths, vec![(resumed, first, silent.clone()), (never, second, silent)]);
    for id in [resumed, never] {
        let ms = mp["detection_ms"][id.to_string()].as_f64().expect("detection time");
        assert!((500.0..3000.0).contains(&ms), "sensor {id} declared dead {ms} ms into its round");
    }
    let hangs = &mp["hangs"];
    assert_eq!((u(&hangs[0]["sensor"]), u(&hangs[0]["continued_at"])), (resumed, first + 30), "{hangs}");
    assert!(hangs[1]["continued_at"].is_null(), "{hangs}");
    assert_eq!(stats(&run, resumed as u32)["ending"], "unobserved", "the continued process exits by itself");
    assert_eq!(mp["declared_dead_killed"], serde_json::json!([never]));
    assert_eq!(u(&mp["processes_killed_at_end"]), 0);
    assert_suspects(&summary, &[resumed, never]);
    assert!(err.contains(&format!("sensor {never} was declared dead")), "{err}");
    let alive: u64 = summary["groups"].as_array().expect("groups").iter().map(|g| u(&g["alive"])).sum();
    assert_eq!(alive, n - 2);
    // Up to the first hang, nothing differs from the clean run.
    let sets_ref: Vec<&str> = sets.iter().map(String::as_str).collect();
    let sim = flock_sim(&tmp, "scenarios/free-space.toml", &sets_ref, "clean");
    let before = |dir: &str| -> Vec<String> {
        let text = String::from_utf8(read(dir, "trajectory.csv")).expect("utf-8");
        text.lines()
            .filter(|l| l.split(',').next().and_then(|t| t.parse::<u64>().ok()) < Some(first))
            .map(String::from)
            .collect()
    };
    assert_eq!(before(&sim), before(&run));
}

/// A sensor that ignores SIGTERM: when the run is interrupted, every other process ends on the
/// launcher's SIGTERM (and writes its figures); this one runs on until it sees the world gone,
/// and the report names it.
#[test]
fn a_sensor_that_ignores_sigterm_is_named_and_the_interrupted_run_ends_cleanly() {
    let tmp = TempDir::new("pf-sigterm");
    let guard = RunGuard::new("pf-term");
    let mut draws = Draws(0x5EED_0031);
    let (n, (sets, _)) = (20, free_space(20, 30.0));
    let stubborn = draws.below(n);
    let faults = format!("[[faults.processes]]\nsensor = {stubborn}\nkind = \"ignore-sigterm\"\n");
    let scenario = with_faults(&tmp, "scenarios/free-space.toml", "stubborn.toml", &faults);
    let (dir, run) = run_args(&tmp, &guard, &scenario, &sets, &[], "stubborn");
    let mut launched = launch(&run, tmp.path("run-stubborn.err"));
    launched.wait_for_text(&Path::new(&dir).join("trajectory.csv"), "\n300,");
    signal(launched.child.id(), nix::sys::signal::Signal::SIGINT);
    let (status, err) = launched.wait(WATCHDOG);
    assert_eq!(status.code(), Some(130), "{err}");
    assert_nothing_left(&guard);
    assert!(Path::new(&dir).join("INCOMPLETE").is_file(), "an interrupted run is marked");

    let summary = json(&dir, "summary.json");
    let mp = &summary["multi_process"];
    let ignored = mp["ignored_sigterm"].as_array().expect("ignored_sigterm");
    assert_eq!(ignored.len(), 1, "{ignored:?}");
    assert!(ignored[0].as_str().is_some_and(|l| l.starts_with(&format!("sensor {stubborn}: "))), "{ignored:?}");
    assert_suspects(&summary, &[stubborn]);
    for id in 0..n {
        let ending = stats(&dir, id as u32)["ending"].clone();
        if id == stubborn {
            // It saw the world end the run (its observation service lost its publisher), or gone.
            assert!(ending == "unobserved" || ending == "world-gone", "sensor {id}: {ending}");
        } else {
            assert_eq!(ending, "signalled", "sensor {id}");
        }
    }
    assert_eq!(u(&mp["processes_killed_at_end"]), 0, "no process had to be killed");
}

/// During Case 1's split one sensor forges beacons and SGGP messages in another sensor's name
/// and another floods its port: each forgery is rejected (the port names its sender), the
/// flooder's neighbours put it in quarantine (it drowns its own protocol messages in its
/// port, so they would wait for them forever), the split completes with the shares (the
/// flooder, cut off, may end on either side) and the invariant checker finds nothing.
#[test]
fn forgeries_and_a_flood_during_a_split_are_rejected_and_the_split_completes() {
    let tmp = TempDir::new("pf-sggp");
    let guard = RunGuard::new("pf-sggp");
    let mut draws = Draws(0x5EED_0037);
    let ids = distinct(&mut draws, 120, 3);
    let (forger, claimed, flooder) = (ids[0], ids[1], ids[2]);
    let faults = format!(
        "[[faults.processes]]\nsensor = {forger}\nkind = \"forge\"\nclaims = {claimed}\nround = 600\nper_round = 3\n\
         [[faults.processes]]\nsensor = {flooder}\nkind = \"flood\"\nround = 600\nper_round = 1000\n"
    );
    let scenario = with_faults(&tmp, "scenarios/case1-split.toml", "faulty-split.toml", &faults);
    let sets = vec!["duration=3".to_string()];
    let (run, status, err) = flock_run(&tmp, &guard, &scenario, &sets, &["--stop-when-settled"], "split");
    assert!(status.success(), "flock run: {err}");
    assert_nothing_left(&guard);

    let summary = json(&run, "summary.json");
    let mp = &summary["multi_process"];
    let did = &mp["misbehaved"][forger.to_string()];
    assert!(u(&did["forged_protocol"]) > 0, "SGGP messages were forged: {did}");
    assert_eq!(rejected_senders(&summary), BTreeSet::from([forger, flooder]));
    let r = &mp["rejected"]["by_sender"][forger.to_string()];
    assert!(u(&r["forged"]) >= u(&did["forged"]) && u(&r["excess"]) == 0, "{r}");
    let quarantined_by = mp["rejected"]["quarantined_by"].as_object().expect("quarantined_by");
    assert_eq!(quarantined_by.keys().collect::<Vec<_>>(), vec![&flooder.to_string()], "only the flooder");
    let sizes: Vec<u64> = summary["groups"].as_array().expect("groups").iter().map(|g| u(&g["size"])).collect();
    assert!(sizes.len() == 2 && sizes.iter().all(|&s| s.abs_diff(60) <= 1), "{sizes:?}");
    assert_eq!(summary["invariant_violations"], serde_json::json!([]));
    assert!(summary["splits"][0]["rounds_to_complete"].is_u64(), "the split completed: {}", summary["splits"]);
    assert_suspects(&summary, &[forger, flooder]);
}
