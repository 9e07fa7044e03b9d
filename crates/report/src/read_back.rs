//! A finished run directory read back into what its figures are drawn from: the resolved
//! `scenario.toml` (and the overrides named in its header), `metrics.csv` and
//! `trajectory.csv`. A run recorded at every tick gives back the very figures the run drew.

use crate::figure_data::{FigureData, GroupAtTick, TickFigures};
use crate::figures::{Frame, SeriesPoint};
use flock_core::Vec2;
use flock_model::target::targets_present;
use flock_proto::TargetId;
use std::collections::HashMap;
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// Why a run directory cannot be read back.
#[derive(Debug, thiserror::Error)]
pub enum ReadBackError {
    /// A file is missing or unreadable.
    #[error("{}: cannot read", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A file is not what the run wrote.
    #[error("{}:{line}: {message}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// 1-based line (0: the whole file).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Its `scenario.toml` does not load.
    #[error(transparent)]
    Scenario(#[from] flock_model::scenario::ScenarioError),
    /// A snapshot time outside the run.
    #[error("--snapshots {0}: not a time of the run (0 to {1} s)")]
    SnapshotTime(f64, f64),
}

/// What reading back found besides the data: notes for the user.
pub struct ReadBack {
    /// The figures' data.
    pub figures: FigureData,
    /// Anything the figures lack compared with the run's own (a run recorded every K-th tick).
    pub notes: Vec<String>,
}

/// Reads run directory `dir` back; `snapshots` replaces the snapshot times (s).
pub fn read_back(dir: &Path, snapshots: Option<&[f64]>) -> Result<ReadBack, ReadBackError> {
    let path = dir.join("scenario.toml");
    let text = flock_model::scenario::read_text(&path, flock_model::scenario::MAX_SCENARIO_BYTES)
        .map_err(|source| ReadBackError::Read { path: path.clone(), source })?;
    let overrides = crate::title::header_overrides(&text);
    let mut scenario = flock_model::scenario::from_toml_str(&text, &path, &[])?;
    let every = scenario.output.record_every.max(1);
    let mut notes = Vec::new();
    if every > 1 {
        notes.push(format!(
            "the run recorded every {every}-th tick (output.record_every): the figures show those ticks only, and snapshots at the nearest of them"
        ));
    }
    let duration = scenario.steps() as f64 * scenario.dt;
    if let Some(times) = snapshots {
        if let Some(&bad) = times.iter().find(|t| !(0.0..=duration).contains(*t)) {
            return Err(ReadBackError::SnapshotTime(bad, duration));
        }
        scenario.output.snapshots = times.to_vec();
    }
    if every > 1 {
        let recorded = |t: f64| ((t / scenario.dt / every as f64).round() * every as f64 * scenario.dt).min(duration);
        let times = crate::snapshot_times::snapshot_ticks(&scenario);
        scenario.output.snapshots = times.iter().map(|&k| recorded(k as f64 * scenario.dt)).collect();
    }
    let mut figures = FigureData::new(&scenario, &overrides);
    let metrics = read_metrics(&dir.join("metrics.csv"), figures.group_ids())?;
    let wanted: Vec<u64> = metrics.iter().map(|m| m.tick).filter(|&k| figures.wants_frame(k)).collect();
    let mut frames = read_frames(&dir.join("trajectory.csv"), &wanted, scenario.sensors.count)?;
    let mut present = Vec::new();
    for m in &metrics {
        targets_present(&scenario.targets, m.t, scenario.dt, scenario.target_velocity, &mut present);
        let targets: Vec<(TargetId, Vec2)> = present.iter().map(|x| (x.id, x.q)).collect();
        let at = TickFigures {
            tick: m.tick,
            t: m.t,
            point: m.point,
            groups: &m.groups,
            targets: &targets,
            target_velocity: present.first().map(|x| x.p),
        };
        let frame =
            frames.remove(&m.tick).map(|(q, range, group)| Frame { t: m.t, q, range, group, targets: targets.clone() });
        figures.keep(&at, frame);
    }
    Ok(ReadBack { figures, notes })
}

/// A row of `metrics.csv`.
struct MetricsRow {
    tick: u64,
    t: f64,
    point: SeriesPoint,
    groups: Vec<GroupAtTick>,
}

fn malformed(path: &Path, line: usize, message: impl Into<String>) -> ReadBackError {
    ReadBackError::Malformed { path: path.to_path_buf(), line, message: message.into() }
}

fn open(path: &Path) -> Result<std::io::BufReader<std::fs::File>, ReadBackError> {
    let file = std::fs::File::open(path).map_err(|source| ReadBackError::Read { path: path.to_path_buf(), source })?;
    Ok(std::io::BufReader::new(file))
}

/// Every row of `metrics.csv`, with the columns of the groups of `group_ids`.
fn read_metrics(path: &Path, group_ids: &[TargetId]) -> Result<Vec<MetricsRow>, ReadBackError> {
    let mut lines = open(path)?.lines();
    let header = match lines.next() {
        Some(line) => line.map_err(|source| ReadBackError::Read { path: path.to_path_buf(), source })?,
        None => return Err(malformed(path, 0, "empty")),
    };
    let columns: HashMap<&str, usize> = header.split(',').enumerate().map(|(i, name)| (name, i)).collect();
    let column =
        |name: &str| columns.get(name).copied().ok_or_else(|| malformed(path, 1, format!("no column `{name}`")));
    let (tick, t, c, mismatch, mean) = (
        column("tick")?,
        column("t")?,
        column("connectivity")?,
        column("velocity_mismatch")?,
        column("mean_neighbour_distance")?,
    );
    let group_columns = group_ids
        .iter()
        .map(|g| {
            let of = |what: &str| column(&format!("g{g}_{what}"));
            Ok((*g, of("size")?, of("alive")?, of("connectivity")?, of("tracking_error")?))
        })
        .collect::<Result<Vec<_>, ReadBackError>>()?;
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let number = k + 2;
        let line = line.map_err(|source| ReadBackError::Read { path: path.to_path_buf(), source })?;
        let cells: Vec<&str> = line.split(',').collect();
        let cell = |i: usize| cells.get(i).copied().ok_or_else(|| malformed(path, number, format!("no cell {i}")));
        let number_at = |i: usize| -> Result<f64, ReadBackError> {
            let text = cell(i)?;
            text.parse().map_err(|_| malformed(path, number, format!("`{text}` is not a number")))
        };
        let optional = |i: usize| -> Result<Option<f64>, ReadBackError> {
            match cell(i)? {
                "" => Ok(None),
                _ => number_at(i).map(Some),
            }
        };
        let groups = group_columns
            .iter()
            .map(|&(target, size, alive, connectivity, tracking)| {
                Ok(GroupAtTick {
                    target,
                    size: number_at(size)? as usize,
                    alive: number_at(alive)? as usize,
                    connectivity: optional(connectivity)?.unwrap_or(0.0),
                    tracking_error: optional(tracking)?,
                })
            })
            .collect::<Result<Vec<_>, ReadBackError>>()?;
        let worst = (groups.iter().filter(|g| g.size > 0))
            .filter_map(|g| g.tracking_error)
            .fold(None, |acc: Option<f64>, e| Some(acc.map_or(e, |a| a.max(e))));
        let t_now = number_at(t)?;
        rows.push(MetricsRow {
            tick: number_at(tick)? as u64,
            t: t_now,
            point: SeriesPoint {
                t: t_now,
                connectivity: number_at(c)?,
                velocity_mismatch: number_at(mismatch)?,
                tracking_error: worst.unwrap_or(f64::NAN),
                mean_neighbour_distance: optional(mean)?.unwrap_or(f64::NAN),
            },
            groups,
        });
    }
    Ok(rows)
}

/// Positions, active ranges and groups of every sensor, by id.
type FrameData = (Vec<Vec2>, Vec<f64>, Vec<TargetId>);

/// The sensors at each tick of `ticks` from `trajectory.csv` (`tick,t,id,qx,qy,px,py,d_i,r_i,group`).
fn read_frames(path: &Path, ticks: &[u64], sensors: usize) -> Result<HashMap<u64, FrameData>, ReadBackError> {
    let wanted: std::collections::HashSet<u64> = ticks.iter().copied().collect();
    let mut frames: HashMap<u64, FrameData> = HashMap::new();
    for (k, line) in open(path)?.lines().enumerate().skip(1) {
        let number = k + 1;
        let line = line.map_err(|source| ReadBackError::Read { path: path.to_path_buf(), source })?;
        let Some((tick, rest)) = line.split_once(',') else {
            return Err(malformed(path, number, "not a row"));
        };
        let tick: u64 = tick.parse().map_err(|_| malformed(path, number, format!("tick `{tick}`")))?;
        if !wanted.contains(&tick) {
            continue;
        }
        let cells: Vec<&str> = rest.split(',').collect();
        if cells.len() != 9 {
            return Err(malformed(path, number, format!("{} cells, not 10", cells.len() + 1)));
        }
        let num = |i: usize| -> Result<f64, ReadBackError> {
            cells[i].parse().map_err(|_| malformed(path, number, format!("`{}` is not a number", cells[i])))
        };
        let id = num(1)? as usize;
        let group = TargetId(cells[8].parse().map_err(|_| malformed(path, number, format!("group `{}`", cells[8])))?);
        let (q, range, groups) = frames
            .entry(tick)
            .or_insert_with(|| (vec![Vec2::zeros(); sensors], vec![0.0; sensors], vec![TargetId(0); sensors]));
        if id >= sensors {
            return Err(malformed(path, number, format!("sensor {id} of {sensors}")));
        }
        q[id] = Vec2::new(num(2)?, num(3)?);
        range[id] = num(7)?;
        groups[id] = group;
    }
    Ok(frames)
}
