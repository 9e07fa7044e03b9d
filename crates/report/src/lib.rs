//! Everything a run leaves on disk (docs/outputs.md): the run directory with the resolved
//! scenario, `trajectory.csv`, `metrics.csv`, `events.jsonl`, `summary.json`, figures, and `replay.html`.

pub mod collector;
pub mod csv;
pub mod figures;
pub mod recorder;
pub mod replay;
pub mod run_dir;
pub mod saved_run;

pub use collector::SeriesCollector;
pub use recorder::{mark_incomplete, write_summary, RunRecorder, SavedRecorder, INCOMPLETE};
pub use run_dir::{create_run_directory, scenario_text, write_json, write_scenario};
pub use saved_run::{SavedRun, SavedRunError};
