//! `cargo xtask accuracy`'s command line: help with examples, the command
//! the report names, and bad usage (exit 2, the cause named) before any
//! work is done.

use std::process::{Command, Output};

fn xtask(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("the xtask binary runs")
}

#[test]
fn accuracy_help_has_examples_of_the_cargo_alias() {
    let o = xtask(&["accuracy", "--help"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("Examples:"), "{text}");
    assert!(text.contains("cargo xtask accuracy --check"), "{text}");
}

#[test]
fn the_report_names_the_command_that_regenerates_it() {
    use clap::Parser;
    let parse = |args: &[&str]| match xtask::cli::Cli::parse_from(args).command {
        xtask::cli::Command::Accuracy(a) => a.command_line(),
        other => panic!("not the accuracy task: {other:?}"),
    };
    assert_eq!(parse(&["xtask", "accuracy"]), "cargo xtask accuracy");
    assert_eq!(
        parse(&["xtask", "accuracy", "--sweep", "0", "--seeds", "1"]),
        "cargo xtask accuracy --sweep 0 --seeds 1"
    );
}

#[test]
fn a_data_path_that_is_not_a_directory_is_bad_usage() {
    let missing = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-such-data-dir");
    let o = xtask(&[
        "accuracy",
        "--data",
        missing.to_str().unwrap(),
        "--out",
        "/dev/null",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("not a directory"), "{err}");
}

#[test]
fn the_strides_diagnostic_rejects_a_data_path_that_is_not_a_directory() {
    let missing = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-such-data-dir");
    let o = xtask(&[
        "strides",
        "--data",
        missing.to_str().unwrap(),
        "--out",
        "/dev/null",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("not a directory"), "{err}");
}
