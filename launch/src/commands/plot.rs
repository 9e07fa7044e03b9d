//! `flock plot RUN_DIR`: the figures and replay of a finished run drawn again from its files.

use crate::cli::PlotArgs;
use anyhow::Context;

/// Reads the run back and draws its figures into the run directory or `--out`.
pub fn run(args: PlotArgs) -> anyhow::Result<()> {
    let read = flock_report::read_back(&args.run, args.snapshots.as_deref())?;
    let out = match &args.out {
        Some(out) => {
            flock_report::prepare_output_directory(out, false)?;
            out.clone()
        }
        None => args.run.clone(),
    };
    for note in &read.notes {
        eprintln!("flock plot: note: {note}");
    }
    read.figures.draw(&out).with_context(|| format!("drawing the figures into {}", out.display()))?;
    println!(
        "figures of {} drawn into {}: snapshots.png, timeseries.png, replay.html",
        args.run.display(),
        out.display()
    );
    Ok(())
}
