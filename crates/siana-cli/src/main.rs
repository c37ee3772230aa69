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

/// glibc's malloc raises its mmap threshold to the size of each large
/// block freed (up to 32 MiB), and from then on serves blocks below it
/// from the heap, where a freed one stays resident while a later one lies
/// above it. The batch's whole-recording arrays are such blocks (8 B a
/// sample: 11 MB on an hour at 400 Hz): freed stage by stage, they stayed
/// resident (the simulated hour: peak RSS 131,688 KiB, 119,176 with the
/// threshold fixed at its default, as here; heap peak by massif
/// 117.5 MB). A fixed threshold keeps each in its own mapping, returned to
/// the system when freed (issue 21).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn return_freed_arrays_to_the_system() {
    // SAFETY: mallopt only sets an allocator parameter; it is called
    // before any thread is started and takes no pointer.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 128 * 1024);
    }
}

fn main() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    return_freed_arrays_to_the_system();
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
