//! `flock study faults --runtime multi-process`: the schedules of the in-process study, each a
//! real `flock run` (a process per sensor, message faults drawn in each receiving process,
//! crashes that kill processes, restarts that start fresh ones) ended once its protocol has
//! settled (`--stop-when-settled`), as the in-process forks end. Its rows equal the
//! in-process rows of the same schedules (tested).

use super::faults::{row, Campaign, Row};
use anyhow::Context;
use flock_model::scenario::Scenario;
use std::path::Path;
use std::process::Command;

/// The row of `scenario` (schedule number `index`) from a `flock run` of it in `dir`, which is
/// removed afterwards unless the schedule broke an invariant or did not complete.
pub(super) fn run(campaign: &Campaign, index: u64, scenario: &Scenario, dir: &Path) -> anyhow::Result<Row> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let file = dir.join("scenario.toml");
    flock_report::write_scenario(&file, scenario).with_context(|| format!("writing {}", file.display()))?;
    let out = dir.join("run");
    let flock = std::env::current_exe().context("locating the flock executable")?;
    let run_id = format!("fs{}-{index}", std::process::id());
    let mut command = Command::new(flock);
    command.arg("run").arg(&file).args(["--quiet", "--stop-when-settled", "--run-id", &run_id, "--out"]).arg(&out);
    // 0: done; 3: done, but a sensor nobody scheduled died (its row says what followed).
    let what = format!("flock run of schedule {index} ({})", file.display());
    let summary = super::run_for_summary(command, &what, &out, &[3])?;
    let row = row(index, scenario, &summary, campaign.seed_sensor);
    if row.violations() == 0 && row.completed {
        std::fs::remove_dir_all(dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    Ok(row)
}
