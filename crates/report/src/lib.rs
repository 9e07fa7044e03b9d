//! Everything a run leaves on disk (docs/outputs.md): the run directory with the resolved
//! scenario, `trajectory.csv`, `metrics.csv`, `events.jsonl`, `summary.json`, figures, and `replay.html`.

pub mod collector;
pub mod csv;
pub mod figure_data;
pub mod figures;
pub mod read_back;
pub mod recorder;
pub mod replay;
pub mod run_dir;
pub mod saved_run;
pub mod snapshot_times;
pub mod title;

pub use collector::SeriesCollector;
pub use read_back::{read_back, ReadBack, ReadBackError};
pub use recorder::{mark_incomplete, write_summary, RunRecorder, SavedRecorder, INCOMPLETE};
pub use run_dir::{
    create_run_directory, prepare_output_directory, scenario_text, write_json, write_scenario, OutputDirError,
    OUTPUT_MARKER,
};
pub use saved_run::{SavedRun, SavedRunError};
pub use title::{figure_title, header_overrides, scenario_header};
