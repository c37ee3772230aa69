//! `cargo xtask TASK`: parse the command line ([`xtask::cli`]), run the
//! task, print an error once with its context; exit 0, 1, or 2 for bad
//! usage (as the `siana` binary).

use clap::Parser;
use xtask::cli::{Cli, Command};

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Accuracy(args) => xtask::accuracy::run(&args),
        Command::Strides(args) => xtask::stride_dump::run(&args),
    };
    if let Err(err) = result {
        eprintln!("xtask: error: {err:#}");
        std::process::exit(siana_cli::error::exit_code(&err));
    }
}
