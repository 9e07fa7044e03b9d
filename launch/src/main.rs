//! `flock`: the user's entry point. `flock sim` runs a scenario in process, `flock validate`
//! checks a scenario file, `flock run` runs it with one process per sensor, `flock study narrow-gap` reproduces the paper's section 5.1.

mod cli;
mod commands;
mod study;
mod supervise;
mod suspects;

use clap::Parser;
use std::process::ExitCode;

/// Exit status for bad input (a scenario that does not load or validate).
const EXIT_BAD_INPUT: u8 = 2;

/// Exit status of a multi-process run that completed although sensors died.
const EXIT_SENSORS_DIED: u8 = 3;

/// Exit status of a run stopped by Ctrl-C or SIGTERM (128 + SIGINT).
const EXIT_INTERRUPTED: u8 = 130;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let result = match args.command {
        cli::Command::Sim(a) => commands::sim::run(a),
        cli::Command::Run(a) => commands::run::run(a),
        cli::Command::Validate(a) => commands::validate::run(a),
        cli::Command::Clean(a) => commands::clean::run(a),
        cli::Command::Study(cli::StudyCommand::NarrowGap(a)) => study::narrow_gap::run(a),
        cli::Command::Study(cli::StudyCommand::Speed(a)) => study::speed::run(a),
        cli::Command::Study(cli::StudyCommand::Table1(a)) => study::table1::run(a),
        cli::Command::Study(cli::StudyCommand::Faults(a)) => study::faults::run(a),
        cli::Command::Study(cli::StudyCommand::Traffic(a)) => study::traffic::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let bad_input = e.downcast_ref::<flock_model::scenario::ScenarioError>().is_some()
                || e.downcast_ref::<commands::BadInput>().is_some()
                || e.downcast_ref::<flock_report::SavedRunError>().is_some();
            if bad_input {
                ExitCode::from(EXIT_BAD_INPUT)
            } else if e.downcast_ref::<commands::run::SensorsDied>().is_some() {
                ExitCode::from(EXIT_SENSORS_DIED)
            } else if e.downcast_ref::<commands::run::Interrupted>().is_some() {
                ExitCode::from(EXIT_INTERRUPTED)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
