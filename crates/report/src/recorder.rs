//! `RunRecorder`: the observer that writes a run directory while the run goes on.

use crate::collector::{series_point, SeriesCollector};
use crate::csv::CsvLine;
use crate::figure_data::{FigureData, GroupAtTick, TickFigures};
use crate::figures::Frame;
use crate::run_dir::write_json;
use flock_core::Vec2;
use flock_model::scenario::Scenario;
use flock_proto::{MessageKind, TargetId};
use flock_sim::{RunObserver, RunSummary, TickView};
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The files a recorder writes tick by tick.
const FILES: [&str; 4] = ["trajectory.csv", "metrics.csv", "traffic.csv", "events.jsonl"];

/// Writes `trajectory.csv`, `metrics.csv`, `traffic.csv` and `events.jsonl` tick by tick and keeps what the
/// figures need; [`RunRecorder::finish`] writes `summary.json` and the figures.
pub struct RunRecorder {
    dir: PathBuf,
    trajectory: RoundFile,
    metrics: RoundFile,
    traffic: RoundFile,
    events: RoundFile,
    line: String,
    kept: Kept,
    written: Instant,
}

/// The marker file of a run directory whose run has not finished (its process is running, was
/// killed, or the run was stopped early: then it says why). Removed once a completed run has
/// written `summary.json`.
pub const INCOMPLETE: &str = "INCOMPLETE";

/// Writes the [`INCOMPLETE`] marker of a run that has not finished into `dir`.
pub fn mark_incomplete(dir: &Path) -> std::io::Result<()> {
    std::fs::write(dir.join(INCOMPLETE), "the run has not finished: it is going on, or its process ended early\n")
}

/// Writes `summary.json` into `dir` (once: the last file of a run), then removes the
/// [`INCOMPLETE`] marker, or writes into it why the run did not complete.
pub fn write_summary(dir: &Path, summary: &RunSummary) -> std::io::Result<()> {
    write_json(&dir.join("summary.json"), summary)?;
    match &summary.incomplete {
        None => match std::fs::remove_file(dir.join(INCOMPLETE)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
            _ => Ok(()),
        },
        Some(why) => std::fs::write(dir.join(INCOMPLETE), format!("{why}\n")),
    }
}

/// Pending bytes over all files after which a recorded tick is written out.
const WRITE_OUT_BYTES: usize = 1 << 20;

/// Longest time between two write-outs.
const WRITE_OUT_EVERY: Duration = Duration::from_millis(200);

/// An output file written out only at the end of a tick, so that every file of the run
/// always ends at the same complete tick (a `BufWriter` would write out mid-line whenever its
/// buffer fills).
struct RoundFile {
    file: File,
    pending: Vec<u8>,
}

impl RoundFile {
    fn new(file: File) -> Self {
        Self { file, pending: Vec::new() }
    }

    fn write_out(&mut self) -> std::io::Result<()> {
        self.file.write_all(&self.pending)?;
        self.pending.clear();
        Ok(())
    }
}

impl Write for RoundFile {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.pending.extend_from_slice(bytes);
        Ok(bytes.len())
    }

    /// Nothing: what is pending goes out with the other files at a tick's end
    /// ([`RoundFile::write_out`]), never alone.
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// What a recorder keeps between ticks besides its files.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Kept {
    record_every: u64,
    figures: FigureData,
}

/// A recorder saved between two ticks: what it keeps and the bytes of its files so far
/// ([`RunRecorder::save`], [`RunRecorder::resume`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SavedRecorder {
    kept: Kept,
    files: Vec<(String, Vec<u8>)>,
}

impl RunRecorder {
    /// Opens the output files in `dir` (which must exist) for `scenario`, made with `overrides`
    /// (`key=value` as `--set` takes them; they title the figures).
    pub fn create(dir: &Path, scenario: &Scenario, overrides: &[String]) -> std::io::Result<Self> {
        let open = |name: &str| File::create(dir.join(name));
        let kept = Kept { record_every: scenario.output.record_every, figures: FigureData::new(scenario, overrides) };
        let mut recorder = Self::with_files(dir, open, kept)?;
        writeln!(recorder.trajectory, "tick,t,id,qx,qy,px,py,d_i,r_i,group")?;
        let mut header = String::from(
            "tick,t,connectivity,components,alive,velocity_mismatch,mean_neighbour_distance,neighbour_distance_variance,edges,min_pair_distance,min_obstacle_clearance",
        );
        for g in recorder.kept.figures.group_ids() {
            for col in ["size", "alive", "connectivity", "velocity_mismatch", "tracking_error", "edge_length_variance"]
            {
                header.push_str(&format!(",g{g}_{col}"));
            }
        }
        writeln!(recorder.metrics, "{header}")?;
        let mut header = String::from("tick,id");
        for kind in MessageKind::ALL {
            header.push_str(&format!(",{0}_messages,{0}_bytes", kind.name()));
        }
        writeln!(recorder.traffic, "{header}")?;
        Ok(recorder)
    }

    /// What the recorder holds now, its files flushed and read back: with the run's
    /// [`flock_sim::Snapshot`] it resumes the run's outputs exactly.
    pub fn save(&mut self) -> std::io::Result<SavedRecorder> {
        self.flush()?;
        let files = FILES
            .iter()
            .map(|name| Ok((name.to_string(), std::fs::read(self.dir.join(name))?)))
            .collect::<std::io::Result<_>>()?;
        Ok(SavedRecorder { kept: self.kept.clone(), files })
    }

    /// The recorder of `saved` writing on in `dir` (which must exist): its files are written
    /// again as they were when it was saved.
    pub fn resume(dir: &Path, saved: &SavedRecorder) -> std::io::Result<Self> {
        let open = |name: &str| -> std::io::Result<File> {
            let bytes = saved.files.iter().find(|(n, _)| n == name).map_or(&[][..], |(_, b)| &b[..]);
            let mut file = File::create(dir.join(name))?;
            file.write_all(bytes)?;
            Ok(file)
        };
        Self::with_files(dir, open, saved.kept.clone())
    }

    /// The recorder in `dir` keeping `kept`, its [`FILES`] opened by `open`.
    fn with_files(dir: &Path, open: impl Fn(&str) -> std::io::Result<File>, kept: Kept) -> std::io::Result<Self> {
        mark_incomplete(dir)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            trajectory: RoundFile::new(open(FILES[0])?),
            metrics: RoundFile::new(open(FILES[1])?),
            traffic: RoundFile::new(open(FILES[2])?),
            events: RoundFile::new(open(FILES[3])?),
            line: String::new(),
            kept,
            written: Instant::now(),
        })
    }

    /// Writes every file out to the end of the last tick recorded.
    fn flush(&mut self) -> std::io::Result<()> {
        self.trajectory.write_out()?;
        self.metrics.write_out()?;
        self.traffic.write_out()?;
        self.events.write_out()?;
        self.written = Instant::now();
        Ok(())
    }

    fn pending(&self) -> usize {
        self.trajectory.pending.len() + self.metrics.pending.len() + self.traffic.pending.len()
    }

    fn write_traffic(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        for (i, tally) in view.traffic.iter().enumerate() {
            let mut line = CsvLine::new(&mut self.line);
            line.cell(view.tick).cell(i);
            for kind in MessageKind::ALL {
                line.cell(tally.messages(kind)).cell(tally.bytes(kind));
            }
            self.traffic.write_all(line.finish().as_bytes())?;
        }
        Ok(())
    }

    fn write_trajectory(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        let (q, p) = (view.world.positions(), view.world.velocities());
        for (i, control) in view.controls.iter().enumerate() {
            let mut line = CsvLine::new(&mut self.line);
            line.cell(view.tick).cell(view.t).cell(i);
            line.cell(q[i].x).cell(q[i].y).cell(p[i].x).cell(p[i].y);
            line.cell(control.desired_distance).cell(control.active_range).cell(control.group);
            self.trajectory.write_all(line.finish().as_bytes())?;
        }
        Ok(())
    }

    fn write_metrics(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        let m = view.metrics;
        let mut line = CsvLine::new(&mut self.line);
        line.cell(view.tick).cell(view.t).cell(m.connectivity).cell(m.components).cell(m.alive);
        line.cell(m.velocity_mismatch);
        line.opt(m.mean_neighbour_distance).cell(m.neighbour_distance_variance).cell(m.edges);
        line.opt(m.min_pair_distance).opt(m.min_obstacle_clearance);
        for g in self.kept.figures.group_ids() {
            match m.groups.iter().find(|x| x.target == *g) {
                Some(x) => {
                    line.cell(x.size).cell(x.alive).cell(x.connectivity).cell(x.velocity_mismatch);
                    line.opt(x.tracking_error).cell(x.edge_length_variance);
                }
                None => {
                    line.cell(0).cell(0).opt(None::<f64>).opt(None::<f64>).opt(None::<f64>).opt(None::<f64>);
                }
            }
        }
        self.metrics.write_all(line.finish().as_bytes())
    }

    fn keep_for_figures(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        let groups: Vec<GroupAtTick> = (view.metrics.groups.iter())
            .map(|g| GroupAtTick {
                target: g.target,
                size: g.size,
                alive: g.alive,
                connectivity: g.connectivity,
                tracking_error: g.tracking_error,
            })
            .collect();
        let targets: Vec<(TargetId, Vec2)> = view.world.active_targets().iter().map(|x| (x.id, x.q)).collect();
        let at = TickFigures {
            tick: view.tick,
            t: view.t,
            point: series_point(view),
            groups: &groups,
            targets: &targets,
            target_velocity: view.world.active_targets().first().map(|x| x.p),
        };
        let frame = self.kept.figures.wants_frame(view.tick).then(|| Frame {
            t: view.t,
            q: view.world.positions().to_vec(),
            range: view.controls.iter().map(|c| c.active_range).collect(),
            group: view.controls.iter().map(|c| c.group).collect(),
            targets: targets.clone(),
        });
        self.kept.figures.keep(&at, frame);
        Ok(())
    }

    /// Writes the files out and draws `snapshots.{png,svg}`, `timeseries.{png,svg}`,
    /// `groups.{png,svg}` and `replay.html`, then writes `summary.json` and removes the
    /// [`INCOMPLETE`] marker (or writes into it why the run did not complete).
    pub fn finish(self, summary: &RunSummary) -> std::io::Result<()> {
        let dir = self.dir.clone();
        self.finish_files()?;
        write_summary(&dir, summary)
    }

    /// Writes the files out and draws the figures, leaving `summary.json` and the
    /// [`INCOMPLETE`] marker to the caller ([`write_summary`]): the world process of a
    /// multi-process run, whose launcher adds its own figures to the summary.
    pub fn finish_files(mut self) -> std::io::Result<()> {
        self.flush()?;
        self.kept.figures.draw(&self.dir)
    }

    /// The sampled time series and final state.
    pub fn series(&self) -> &SeriesCollector {
        self.kept.figures.series()
    }
}

impl RunObserver for RunRecorder {
    fn on_tick(&mut self, view: &TickView<'_>) -> std::io::Result<()> {
        if view.tick.is_multiple_of(self.kept.record_every) {
            self.write_trajectory(view)?;
            self.write_metrics(view)?;
            self.write_traffic(view)?;
        }
        for event in view.events {
            let text = serde_json::to_string(event).map_err(std::io::Error::other)?;
            writeln!(self.events, "{text}")?;
        }
        // Events are written out as they happen; the rest at least every WRITE_OUT_EVERY.
        if !view.events.is_empty() || self.pending() >= WRITE_OUT_BYTES || self.written.elapsed() >= WRITE_OUT_EVERY {
            self.flush()?;
        }
        self.keep_for_figures(view)
    }
}
