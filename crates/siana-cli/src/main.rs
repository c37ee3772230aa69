//! `siana` — gait metrics from one foot-mounted IMU.
//!
//! Table of contents: parse the command line ([`cli`]), run the command
//! ([`commands`]), print an error once with its context, exit 0 / 1 / 2.

mod cli;
mod commands;
mod html;

// Formats, errors and atomic writes live in the library (src/lib.rs), shared
// with the Python package and the fuzz targets; `crate::input` etc. stay valid.
use siana_cli::{error, input, output};

use clap::Parser;

fn main() {
    let cli = cli::Cli::parse();
    let result = match cli.command {
        cli::Command::Analyze(args) => commands::analyze::run(&args),
        cli::Command::Calibrate(args) => commands::calibrate::run(&args),
        cli::Command::Evaluate(args) => commands::evaluate::run(&args),
        cli::Command::Simulate(args) => commands::simulate::run(&args),
        cli::Command::Completions(args) => commands::completions::run(&args),
    };
    if let Err(err) = result {
        if error::is_broken_pipe(&err) {
            std::process::exit(0);
        }
        eprintln!("siana: error: {err:#}");
        std::process::exit(error::exit_code(&err));
    }
}
