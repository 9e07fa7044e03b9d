//! Everything a run leaves on disk (docs/outputs.md): the run directory with the resolved
//! scenario, `trajectory.csv`, `metrics.csv`, `events.jsonl`, `summary.json`, figures, and `replay.html`.

pub mod collector;
pub mod csv;
pub mod figures;
pub mod recorder;
pub mod replay;
pub mod run_dir;

pub use collector::SeriesCollector;
pub use recorder::RunRecorder;
pub use run_dir::{create_run_directory, write_json, write_scenario};
