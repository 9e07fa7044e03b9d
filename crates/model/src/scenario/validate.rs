//! The rules a scenario must satisfy beyond its types. Every rule names the field and value.

use super::{ObstacleSpec, ProcessFaultKind, ProcessFaultSpec, Scenario, ValidationError};
use crate::target::TargetPath;
use flock_proto::sggp::change::MAX_TARGET_ID;

fn validate_faults(v: &mut Rules, s: &Scenario) {
    let f = &s.faults;
    for (name, p) in [("faults.loss", f.loss), ("faults.duplicate", f.duplicate)] {
        if !(0.0..=1.0).contains(&p) {
            v.fail(name, p, "must be a probability in [0, 1]");
        }
    }
    let n = s.sensors.count as u64;
    for (k, p) in f.partitions.iter().enumerate() {
        if p.start_round >= p.end_round {
            v.fail(&format!("faults.partitions[{k}].end_round"), p.end_round, "must exceed start_round");
        }
        for &id in &p.side {
            if id.0 as u64 >= n {
                v.fail(&format!("faults.partitions[{k}].side"), id, format!("no such sensor (0..{n})"));
            }
        }
    }
    for (k, c) in f.crashes.iter().enumerate() {
        if c.sensor.0 as u64 >= n {
            v.fail(&format!("faults.crashes[{k}].sensor"), c.sensor, format!("no such sensor (0..{n})"));
        }
        if c.restart_round.is_some_and(|r| r <= c.round) {
            v.fail(&format!("faults.crashes[{k}].restart_round"), c.restart_round.unwrap_or(0), "must exceed round");
        }
    }
    for (k, p) in f.processes.iter().enumerate() {
        validate_process_fault(v, s, k, p);
    }
}

/// Most bad messages a misbehaving process sends a round (`per_round`).
pub const MAX_BAD_PER_ROUND: u32 = 10_000;

/// Longest extra time of a slow step (ms).
pub const MAX_EXTRA_MS: u64 = 60_000;

/// The rules of `faults.processes[k]`: the fields its kind uses, in range; no other fields.
fn validate_process_fault(v: &mut Rules, s: &Scenario, k: usize, p: &ProcessFaultSpec) {
    use ProcessFaultKind::*;
    let at = |field: &str| format!("faults.processes[{k}].{field}");
    let n = s.sensors.count as u64;
    let kind = p.kind.name();
    if p.sensor.0 as u64 >= n {
        v.fail(&at("sensor"), p.sensor, format!("no such sensor (0..{n})"));
    }
    if s.faults.processes[..k].iter().any(|q| q.sensor == p.sensor && q.kind == p.kind) {
        v.fail(&at("kind"), kind, format!("sensor {} has an earlier `{kind}` entry: give one per sensor", p.sensor));
    }
    let not_for = |v: &mut Rules, field: &str, given: Option<String>| {
        if let Some(value) = given {
            v.fail(&at(field), value, format!("is not a field of `{kind}`"));
        }
    };
    let shown = |x: Option<u64>| x.map(|x| x.to_string());
    if !matches!(p.kind, Hang) {
        not_for(v, "resume_round", shown(p.resume_round));
    }
    if !matches!(p.kind, Garbage | Forge | Flood) {
        not_for(v, "per_round", shown(p.per_round.map(u64::from)));
    }
    if !matches!(p.kind, Forge) {
        not_for(v, "claims", p.claims.map(|c| c.to_string()));
    }
    if !matches!(p.kind, Slow) {
        not_for(v, "extra_ms", shown(p.extra_ms));
    }
    match p.kind {
        Hang | IgnoreSigterm => not_for(v, "end_round", shown(p.end_round)),
        Garbage | Forge | Flood | Slow => {
            if p.end_round.is_some_and(|end| end <= p.round) {
                v.fail(&at("end_round"), p.end_round.unwrap_or(0), "must exceed round");
            }
        }
    }
    if matches!(p.kind, IgnoreSigterm) && p.round != 0 {
        v.fail(&at("round"), p.round, "`ignore-sigterm` acts from the start: leave round out");
    }
    if matches!(p.kind, Hang) {
        if p.resume_round.is_some_and(|r| r <= p.round) {
            v.fail(&at("resume_round"), p.resume_round.unwrap_or(0), "must exceed round");
        }
        if s.faults.crashes.iter().any(|c| c.sensor == p.sensor) {
            v.fail(&at("sensor"), p.sensor, "also crashes in faults.crashes: a sensor either hangs or crashes");
        }
    }
    if let Some(per) = p.per_round {
        if !(1..=MAX_BAD_PER_ROUND).contains(&per) {
            v.fail(&at("per_round"), per, format!("must lie in [1, {MAX_BAD_PER_ROUND}]"));
        }
    }
    if matches!(p.kind, Forge) {
        match p.claims {
            None => v.fail(&at("claims"), "(missing)", "`forge` needs the id its messages claim"),
            Some(c) if c == p.sensor => v.fail(&at("claims"), c, "must be another sensor than the forger"),
            Some(c) if c.0 as u64 >= n => v.fail(&at("claims"), c, format!("no such sensor (0..{n})")),
            Some(_) => {}
        }
    }
    if matches!(p.kind, Slow) {
        match p.extra_ms {
            None => v.fail(&at("extra_ms"), "(missing)", "`slow` needs the extra time of a step"),
            Some(ms) if !(1..=MAX_EXTRA_MS).contains(&ms) => {
                v.fail(&at("extra_ms"), ms, format!("must lie in [1, {MAX_EXTRA_MS}]"))
            }
            Some(_) => {}
        }
    }
}

/// Largest coordinate of any position in a scenario (boxes, targets, obstacles), in units:
/// far beyond any experiment, and small enough that squared distances and the σ-norm stay
/// exact to many digits (a box of 1e308 gave infinite distances and NaN states).
pub const MAX_COORDINATE: f64 = 1e6;

/// Largest speed, gain, spacing or range in a scenario.
pub const MAX_MAGNITUDE: f64 = 1e6;

/// Most sensors in a scenario (one sensor's state in process is a few kilobytes).
pub const MAX_SENSORS: usize = 1_000_000;

/// Longest scenario name: it names the run directory (`runs/<name>-<seconds>/`).
pub const MAX_NAME_CHARS: usize = 64;

/// Every broken rule of `s` (empty: valid).
pub fn validate(s: &Scenario) -> Vec<ValidationError> {
    let mut v = Rules::default();
    v.file_name("name", &s.name);
    v.positive("dt", s.dt);
    v.positive("duration", s.duration);
    if s.dt.is_finite() && s.duration.is_finite() && s.dt > 0.0 && s.duration / s.dt > 1e9 {
        v.fail("duration", s.duration, "more than 10⁹ ticks at this dt");
    }
    v.at_least("beacon_timeout_rounds", s.beacon_timeout_rounds as f64, 1.0);
    validate_faults(&mut v, s);

    v.within("sensors.count", s.sensors.count as f64, 1.0, MAX_SENSORS as f64);
    v.non_negative("sensors.max_initial_speed", s.sensors.max_initial_speed);
    match (&s.sensors.random_box, &s.sensors.initial_state) {
        (None, None) => v.fail("sensors", "{}", "give either random_box or initial_state"),
        (Some(_), Some(_)) => v.fail("sensors", "random_box and initial_state", "give only one of them"),
        (Some(b), None) => {
            for axis in 0..2 {
                v.coordinate(&format!("sensors.random_box.min[{axis}]"), b.min[axis]);
                v.coordinate(&format!("sensors.random_box.max[{axis}]"), b.max[axis]);
                if b.min[axis] >= b.max[axis] {
                    v.fail(&format!("sensors.random_box.max[{axis}]"), b.max[axis], "must exceed min");
                }
            }
        }
        (None, Some(_)) => {}
    }

    let f = &s.flocking;
    v.positive("flocking.d", f.d);
    if f.k.is_nan() || f.k <= 1.0 {
        v.fail("flocking.k", f.k, "must exceed 1 (the range r = k·d must exceed the spacing d)");
    }
    v.positive("flocking.epsilon", f.epsilon);
    v.positive("flocking.a", f.a);
    v.positive("flocking.b", f.b);
    if f.a > f.b {
        v.fail("flocking.a", f.a, format!("must not exceed b = {} (0 < a ≤ b keeps φ(0) = 0)", f.b));
    }
    v.open_unit("flocking.h_alpha", f.h_alpha);
    v.open_unit("flocking.h_beta", f.h_beta);
    v.positive("flocking.r_prime", f.r_prime);

    let g = &s.gains;
    v.positive("gains.c1_alpha", g.c1_alpha);
    v.positive("gains.c1_beta", g.c1_beta);
    v.positive("gains.c1_mt", g.c1_mt);
    for (name, value) in [
        ("gains.c2_alpha", g.c2_alpha),
        ("gains.c2_beta", g.c2_beta),
        ("gains.c2_mt", g.c2_mt),
        ("gains.c1_alpha_weak", g.c1_alpha_weak),
        ("gains.c1_mt_weak", g.c1_mt_weak),
    ] {
        if let Some(x) = value {
            v.non_negative(name, x);
        }
    }

    v.positive("adaptive.c_a", s.adaptive.c_a);
    if let Some(range) = s.radio.range {
        v.positive("radio.range", range);
        if range.is_finite() && f.r().is_finite() && range < f.r() {
            v.fail("radio.range", range, format!("must be at least the active range r = k·d = {}", f.r()));
        }
    }

    if s.targets.is_empty() {
        v.fail("targets", "[]", "at least one target is needed");
    }
    for (i, t) in s.targets.iter().enumerate() {
        let at = format!("targets[{i}]");
        if s.targets[..i].iter().any(|o| o.id == t.id) {
            v.fail(&format!("{at}.id"), t.id, "ids must be unique");
        }
        if t.id.0 > MAX_TARGET_ID {
            v.fail(
                &format!("{at}.id"),
                t.id,
                format!("at most {MAX_TARGET_ID} (the protocol names targets in a 64-bit mask)"),
            );
        }
        v.non_negative(&format!("{at}.appear"), t.appear);
        if let Some(end) = t.disappear {
            v.finite(&format!("{at}.disappear"), end);
            if end <= t.appear {
                v.fail(&format!("{at}.disappear"), end, format!("must come after appear = {}", t.appear));
            }
        }
        match &t.path {
            TargetPath::Line { start, velocity } => {
                v.finite_pair(&format!("{at}.path.start"), start);
                v.finite_pair(&format!("{at}.path.velocity"), velocity);
            }
            TargetPath::Sine { start, velocity, amplitude, frequency, phase } => {
                v.finite_pair(&format!("{at}.path.start"), start);
                v.finite_pair(&format!("{at}.path.velocity"), velocity);
                v.finite_pair(&format!("{at}.path.amplitude"), amplitude);
                v.finite(&format!("{at}.path.frequency"), *frequency);
                v.finite(&format!("{at}.path.phase"), *phase);
            }
            TargetPath::Waypoints { points } => {
                if points.is_empty() {
                    v.fail(&format!("{at}.path.points"), "[]", "at least one point");
                }
                for (j, row) in points.iter().enumerate() {
                    for (c, x) in row.iter().enumerate() {
                        v.finite(&format!("{at}.path.points[{j}][{c}]"), *x);
                    }
                    if j > 0 && row[0] <= points[j - 1][0] {
                        v.fail(&format!("{at}.path.points[{j}][0]"), row[0], "times must increase");
                    }
                }
            }
        }
    }

    let p = &s.sggp;
    v.within("sggp.attempt_rounds", p.attempt_rounds as f64, 10.0, flock_proto::sggp::MAX_ATTEMPT_ROUNDS as f64);
    v.at_least("sggp.retry_rounds", p.retry_rounds as f64, 1.0);
    v.at_least("sggp.linger_rounds", p.linger_rounds as f64, 1.0);
    v.at_least("sggp.presence_rounds", p.presence_rounds as f64, 1.0);

    for (i, o) in s.obstacles.iter().enumerate() {
        let at = format!("obstacles[{i}]");
        match o {
            ObstacleSpec::Circle { centre, radius } => {
                v.finite_pair(&format!("{at}.centre"), centre);
                v.positive(&format!("{at}.radius"), *radius);
            }
            ObstacleSpec::Wall { point, normal } => {
                v.finite_pair(&format!("{at}.point"), point);
                v.finite_pair(&format!("{at}.normal"), normal);
                if normal[0] == 0.0 && normal[1] == 0.0 {
                    v.fail(&format!("{at}.normal"), "[0, 0]", "must be a non-zero vector");
                }
            }
        }
    }

    v.positive("metrics.tracking_threshold", s.metrics.tracking_threshold);
    v.positive("metrics.formation_variance_threshold", s.metrics.formation_variance_threshold);
    v.at_least("output.record_every", s.output.record_every as f64, 1.0);
    for (i, &t) in s.output.snapshots.iter().enumerate() {
        v.non_negative(&format!("output.snapshots[{i}]"), t);
        if t.is_finite() && t > s.duration {
            v.fail(&format!("output.snapshots[{i}]"), t, format!("must not exceed duration = {}", s.duration));
        }
    }
    v.errors
}

/// `x` as a reader wants it in an error: in exponent form when very large or very small.
fn show(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-6..1e16).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

#[derive(Default)]
struct Rules {
    errors: Vec<ValidationError>,
}

impl Rules {
    fn fail(&mut self, field: &str, value: impl ToString, rule: impl Into<String>) {
        self.errors.push(ValidationError::new(field, value, rule));
    }
    fn finite(&mut self, field: &str, x: f64) {
        if !x.is_finite() {
            self.fail(field, show(x), "must be a finite number");
        }
    }
    /// A finite number of magnitude at most [`MAX_COORDINATE`].
    fn coordinate(&mut self, field: &str, x: f64) {
        if !(x.is_finite() && x.abs() <= MAX_COORDINATE) {
            self.fail(field, show(x), format!("must be a finite number within ±{MAX_COORDINATE:e}"));
        }
    }
    /// Both components of a position, velocity or direction within ±[`MAX_COORDINATE`].
    fn finite_pair(&mut self, field: &str, x: &[f64; 2]) {
        for (i, c) in x.iter().enumerate() {
            self.coordinate(&format!("{field}[{i}]"), *c);
        }
    }
    /// Something that names a file: 1 to [`MAX_NAME_CHARS`] of `A-Z a-z 0-9 . _ -`, not
    /// starting with a dot (`../x` would put the run directory elsewhere).
    fn file_name(&mut self, field: &str, x: &str) {
        let chars = x.chars().count();
        let allowed = x.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'));
        if x.is_empty() || chars > MAX_NAME_CHARS || !allowed || x.starts_with('.') {
            let shown: String = x.chars().take(MAX_NAME_CHARS + 8).collect();
            let shown = if chars > MAX_NAME_CHARS + 8 { format!("{shown}… ({chars} characters)") } else { shown };
            self.fail(
                field,
                format!("{shown:?}"),
                format!("must be 1 to {MAX_NAME_CHARS} characters of A-Z a-z 0-9 . _ - (it names the run directory), not starting with a dot"),
            );
        }
    }
    fn positive(&mut self, field: &str, x: f64) {
        if !(x.is_finite() && x > 0.0 && x <= MAX_MAGNITUDE) {
            self.fail(field, show(x), format!("must be a finite number > 0, at most {MAX_MAGNITUDE:e}"));
        }
    }
    fn non_negative(&mut self, field: &str, x: f64) {
        if !(0.0..=MAX_MAGNITUDE).contains(&x) {
            self.fail(field, show(x), format!("must be a finite number ≥ 0, at most {MAX_MAGNITUDE:e}"));
        }
    }
    fn at_least(&mut self, field: &str, x: f64, min: f64) {
        if x < min {
            self.fail(field, show(x), format!("must be at least {min}"));
        }
    }
    fn within(&mut self, field: &str, x: f64, min: f64, max: f64) {
        if !(min..=max).contains(&x) {
            self.fail(field, show(x), format!("must lie in [{min}, {max}]"));
        }
    }
    fn open_unit(&mut self, field: &str, x: f64) {
        if !(x > 0.0 && x < 1.0) {
            self.fail(field, show(x), "must lie in (0, 1)");
        }
    }
}
