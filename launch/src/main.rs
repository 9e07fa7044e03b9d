//! `flock`: the user's entry point. `flock sim` runs a scenario in process, `flock validate`
//! checks a scenario file, `flock run` runs it with one process per sensor, `flock study narrow-gap` reproduces the paper's section 5.1.

mod cli;
mod commands;
mod installed;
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

/// Whether the error, or any cause of it, is bad input: a scenario that does not load or
/// validate, a bad option's value, a saved run that does not fit, an output folder in use.
fn is_bad_input(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause.is::<flock_model::scenario::ScenarioError>()
            || cause.is::<commands::BadInput>()
            || cause.is::<flock_report::SavedRunError>()
            || cause.is::<flock_report::ReadBackError>()
            || cause.downcast_ref::<flock_report::OutputDirError>().is_some_and(|e| e.is_bad_input())
    })
}

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let result = match args.command {
        cli::Command::Sim(a) => commands::sim::run(a),
        cli::Command::Run(a) => commands::run::run(a),
        cli::Command::Validate(a) => commands::validate::run(a),
        cli::Command::Host(a) => commands::host::run(a),
        cli::Command::Clean(a) => commands::clean::run(a),
        cli::Command::Plot(a) => commands::plot::run(a),
        cli::Command::Compare(a) => commands::compare::run(a),
        cli::Command::Completions(a) => commands::manual::completions(a),
        cli::Command::Man(a) => commands::manual::man(a),
        cli::Command::Study(cli::StudyCommand::NarrowGap(a)) => study::narrow_gap::run(a),
        cli::Command::Study(cli::StudyCommand::Speed(a)) => study::speed::run(a),
        cli::Command::Study(cli::StudyCommand::Table1(a)) => study::table1::run(a),
        cli::Command::Study(cli::StudyCommand::Faults(a)) => study::faults::run(a),
        cli::Command::Study(cli::StudyCommand::Traffic(a)) => study::traffic::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            for line in format!("{e:#}").lines() {
                eprintln!("error: {line}");
            }
            if is_bad_input(&e) {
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
