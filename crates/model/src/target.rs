//! Scripted moving targets: a path in time, an appearance and a disappearance time.

use flock_core::{TargetId, Vec2};
use flock_proto::SensedTarget;
use serde::{Deserialize, Serialize};

/// A target's trajectory as a function of the run's time `t`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TargetPath {
    /// `start + velocity·t`.
    Line {
        /// Position at `t = 0`.
        start: [f64; 2],
        /// Constant velocity.
        velocity: [f64; 2],
    },
    /// `start + velocity·t + amplitude·sin(frequency·t + phase)`, e.g. the paper's
    /// `[50 + 35t, 295 − 35 sin t]`.
    Sine {
        /// Offset at `t = 0` (before the sine).
        start: [f64; 2],
        /// Drift velocity.
        velocity: [f64; 2],
        /// Amplitude vector of the sine.
        amplitude: [f64; 2],
        /// Angular frequency (rad/s).
        frequency: f64,
        /// Phase (rad).
        #[serde(default)]
        phase: f64,
    },
    /// Piecewise linear through `[t, x, y]` points with increasing `t`; held at the ends.
    Waypoints {
        /// `[t, x, y]` rows.
        points: Vec<[f64; 3]>,
    },
}

impl TargetPath {
    /// Position at time `t`.
    pub fn position(&self, t: f64) -> Vec2 {
        match self {
            TargetPath::Line { start, velocity } => Vec2::from(*start) + Vec2::from(*velocity) * t,
            TargetPath::Sine { start, velocity, amplitude, frequency, phase } => {
                Vec2::from(*start) + Vec2::from(*velocity) * t + Vec2::from(*amplitude) * (frequency * t + phase).sin()
            }
            TargetPath::Waypoints { points } => {
                let at = |row: &[f64; 3]| Vec2::new(row[1], row[2]);
                match points.iter().position(|row| row[0] > t) {
                    None => points.last().map(at).unwrap_or_else(Vec2::zeros),
                    Some(0) => at(&points[0]),
                    Some(i) => {
                        let (a, b) = (&points[i - 1], &points[i]);
                        let s = (t - a[0]) / (b[0] - a[0]);
                        at(a) + (at(b) - at(a)) * s
                    }
                }
            }
        }
    }

    /// Analytic velocity at time `t` (the right derivative at waypoints).
    pub fn velocity(&self, t: f64) -> Vec2 {
        match self {
            TargetPath::Line { velocity, .. } => Vec2::from(*velocity),
            TargetPath::Sine { velocity, amplitude, frequency, phase, .. } => {
                Vec2::from(*velocity) + Vec2::from(*amplitude) * (frequency * (frequency * t + phase).cos())
            }
            TargetPath::Waypoints { points } => match points.iter().position(|row| row[0] > t) {
                None | Some(0) => Vec2::zeros(),
                Some(i) => {
                    let (a, b) = (&points[i - 1], &points[i]);
                    (Vec2::new(b[1], b[2]) - Vec2::new(a[1], a[2])) / (b[0] - a[0])
                }
            },
        }
    }
}

/// How sensors learn the target's velocity `p_mt`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TargetVelocity {
    /// The derivative of the scripted path (project default).
    #[default]
    Analytic,
    /// `(q_mt(t) − q_mt(t − dt))/dt`, as the paper computes it.
    FiniteDifference,
}

/// A target of the scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScriptedTarget {
    /// Its id; the group tracking it is named by it.
    pub id: TargetId,
    /// Time it appears (s).
    #[serde(default)]
    pub appear: f64,
    /// Time it disappears (s); never if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disappear: Option<f64>,
    /// Its trajectory.
    pub path: TargetPath,
}

impl ScriptedTarget {
    /// Whether the target exists at time `t`.
    pub fn is_active(&self, t: f64) -> bool {
        t >= self.appear && self.disappear.is_none_or(|end| t < end)
    }

    /// Position and velocity at time `t`.
    pub fn state(&self, t: f64, dt: f64, mode: TargetVelocity) -> (Vec2, Vec2) {
        let q = self.path.position(t);
        let p = match mode {
            TargetVelocity::Analytic => self.path.velocity(t),
            TargetVelocity::FiniteDifference => (q - self.path.position(t - dt)) / dt,
        };
        (q, p)
    }
}

/// The targets of `targets` present at time `t`, by id, as the sensors sense them (velocity
/// by `mode` over ticks of `dt`), into `out`: the world's targets, and those `flock plot`
/// reads a run back with.
pub fn targets_present(targets: &[ScriptedTarget], t: f64, dt: f64, mode: TargetVelocity, out: &mut Vec<SensedTarget>) {
    out.clear();
    out.extend(targets.iter().filter(|x| x.is_active(t)).map(|x| {
        let (q, p) = x.state(t, dt, mode);
        SensedTarget { id: x.id, q, p }
    }));
    out.sort_by_key(|x| x.id);
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn paths() -> Vec<TargetPath> {
        vec![
            TargetPath::Line { start: [100.0, 0.0], velocity: [130.0, 1.0] },
            TargetPath::Sine {
                start: [50.0, 295.0],
                velocity: [35.0, 0.0],
                amplitude: [0.0, -35.0],
                frequency: 1.0,
                phase: 0.0,
            },
            TargetPath::Waypoints { points: vec![[0.0, 0.0, 0.0], [1.0, 10.0, 0.0], [3.0, 10.0, 20.0]] },
        ]
    }

    proptest! {
        #[test]
        fn analytic_velocity_matches_finite_difference(t in 0.01f64..2.9) {
            for path in paths() {
                let h = 1e-6;
                let fd = (path.position(t + h) - path.position(t - h)) / (2.0 * h);
                // Waypoint corners are excluded by the tolerance on a small window.
                if let TargetPath::Waypoints { .. } = path { if (t - 1.0).abs() < 1e-3 { continue; } }
                prop_assert!((fd - path.velocity(t)).norm() < 1e-4, "{:?} at {}", path, t);
            }
        }
    }

    #[test]
    fn paper_paths() {
        let line = &paths()[0];
        assert_eq!(line.position(1.0), Vec2::new(230.0, 1.0));
        let sine = &paths()[1];
        let expect = Vec2::new(50.0 + 35.0 * 2.0, 295.0 - 35.0 * 2f64.sin());
        assert!((sine.position(2.0) - expect).norm() < 1e-12);
        let wp = &paths()[2];
        assert_eq!(wp.position(2.0), Vec2::new(10.0, 10.0));
        assert_eq!(wp.position(9.0), Vec2::new(10.0, 20.0));
    }

    #[test]
    fn appears_and_disappears() {
        let t = ScriptedTarget { id: TargetId(1), appear: 1.26, disappear: Some(8.4), path: paths()[0].clone() };
        assert!(!t.is_active(1.0) && t.is_active(1.26) && t.is_active(8.39) && !t.is_active(8.4));
    }
}
