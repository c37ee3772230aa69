//! `siana analyze DIR_OR_FILES… --out-dir`: batch runs, progress on a
//! non-terminal, completions and help.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/pyshoe-jog.csv");
const EXAMPLE_REF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/pyshoe-jog.reference.csv"
);

fn siana(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_siana"))
        .args(args)
        .output()
        .expect("the siana binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A directory with two good recordings, one broken one and a reference
/// that must be skipped.
fn batch_dir(name: &str) -> PathBuf {
    let d = scratch(name);
    std::fs::copy(EXAMPLE, d.join("a.csv")).unwrap();
    std::fs::copy(EXAMPLE, d.join("b.csv")).unwrap();
    std::fs::copy(EXAMPLE_REF, d.join("a.reference.csv")).unwrap();
    std::fs::write(d.join("c.csv"), "acc_x,acc_y\n1,2\n").unwrap();
    d
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn batch_writes_each_recording_as_a_single_run_would_and_reports_failures() {
    let input = batch_dir("batch-in");
    let out1 = scratch("batch-out-1");
    let out2 = scratch("batch-out-2");
    let run = |out: &Path, jobs: &str| {
        siana(&[
            "analyze",
            s(&input),
            "--preset",
            "pyshoe",
            "--mass",
            "70",
            "--out-dir",
            s(out),
            "--jobs",
            jobs,
        ])
    };
    let o1 = run(&out1, "1");
    let o2 = run(&out2, "2");
    assert_eq!(o2.status.code(), Some(2));
    // One broken recording: exit 2 (bad input), the others still written.
    assert_eq!(
        o1.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o1.stderr)
    );
    let err = String::from_utf8_lossy(&o1.stderr);
    assert!(err.contains("c.csv") && err.contains("acc_z"), "{err}");
    assert!(err.contains("skipped 1 file"), "{err}");
    // The same files, byte for byte, with 1 and 2 threads.
    assert_eq!(files(&out1), files(&out2));
    let names: Vec<String> = files(&out1).into_iter().map(|f| f.0).collect();
    assert_eq!(
        names,
        [
            "a.json",
            "a.strides.csv",
            "b.json",
            "b.strides.csv",
            "summary.csv"
        ]
    );
    // a.json is what `siana analyze a.csv --json` writes on its own.
    let single = scratch("batch-single").join("a.json");
    let o = siana(&[
        "analyze",
        "-q",
        s(&input.join("a.csv")),
        "--preset",
        "pyshoe",
        "--mass",
        "70",
        "--json",
        s(&single),
    ]);
    assert!(o.status.success());
    assert_eq!(
        std::fs::read(&single).unwrap(),
        std::fs::read(out1.join("a.json")).unwrap()
    );

    // summary.csv: one row per recording in name order, the reference skipped.
    let mut r = csv::Reader::from_path(out1.join("summary.csv")).unwrap();
    let header = r.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 3);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out1.join("a.json")).unwrap()).unwrap();
    for (row, file, status) in [
        (&rows[0], "a.csv", "ok"),
        (&rows[1], "b.csv", "ok"),
        (&rows[2], "c.csv", "failed"),
    ] {
        assert!(row[col("file")].ends_with(file), "{row:?}");
        assert_eq!(&row[col("status")], status);
    }
    assert_eq!(
        rows[0][col("stride_count")].parse::<u64>().unwrap(),
        json["summary"]["stride_count"].as_u64().unwrap()
    );
    assert_eq!(
        rows[0][col("mean_stride_length_m")].parse::<f64>().unwrap(),
        json["summary"]["mean_stride_length_m"].as_f64().unwrap()
    );
    assert!(rows[2][col("error")].contains("acc_z"));
    assert_eq!(&rows[2][col("stride_count")], "");
    // The running dynamics' means, appended after `error`.
    assert!(col("mean_running_power_w_kg") > col("error"));
    assert_eq!(
        rows[0][col("mean_peak_vertical_force_bw")]
            .parse::<f64>()
            .ok(),
        json["summary"]["mean_peak_vertical_force_bw"].as_f64()
    );
    assert_eq!(&rows[2][col("mean_peak_vertical_force_bw")], "");
}

#[test]
fn several_files_need_an_out_dir_and_distinct_names() {
    let o = siana(&["analyze", EXAMPLE, EXAMPLE, "--preset", "pyshoe"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--out-dir"));
    let out = scratch("batch-dup");
    let o = siana(&["analyze", EXAMPLE, EXAMPLE, "--out-dir", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("different names"));
    let o = siana(&["analyze", EXAMPLE, "--out-dir", s(&out), "--json", "x.json"]);
    assert_eq!(o.status.code(), Some(2));
    let empty = scratch("batch-empty");
    let o = siana(&["analyze", s(&empty), "--out-dir", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no *.csv or *.npy recording"));
}

#[test]
fn no_progress_escape_codes_when_stderr_is_not_a_terminal() {
    // The test harness's stderr is a pipe: the progress bar must not draw.
    let out = scratch("batch-tty");
    for args in [
        vec!["analyze", EXAMPLE, "--preset", "pyshoe", "--timings"],
        vec![
            "analyze",
            EXAMPLE,
            "--preset",
            "pyshoe",
            "--out-dir",
            s(&out),
        ],
    ] {
        let o = siana(&args);
        assert!(o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !err.contains('\x1b') && !err.contains('\r'),
            "{args:?}: {err:?}"
        );
    }
    // --timings still prints its lines without a terminal.
    let o = siana(&["analyze", EXAMPLE, "--preset", "pyshoe", "--timings", "-q"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("timing calibration "));
}

#[test]
fn completions_are_generated_for_each_shell() {
    for (shell, marker) in [
        ("bash", "_siana()"),
        ("zsh", "#compdef siana"),
        ("fish", "complete -c siana"),
    ] {
        let o = siana(&["completions", shell]);
        assert!(o.status.success(), "{shell}");
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains(marker), "{shell}: no {marker}");
        // The new flags are completed too.
        assert!(
            text.contains("out-dir") && text.contains("report"),
            "{shell}"
        );
    }
    assert_eq!(siana(&["completions", "tcsh"]).status.code(), Some(2));
}

#[test]
fn every_subcommand_help_has_an_example() {
    for cmd in [
        "analyze",
        "calibrate",
        "evaluate",
        "simulate",
        "completions",
    ] {
        let o = siana(&[cmd, "--help"]);
        assert!(o.status.success());
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.contains("Examples:"),
            "siana {cmd} --help has no example"
        );
        assert!(text.contains(&format!("siana {cmd}")), "siana {cmd} --help");
    }
    let o = siana(&["--help"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("Examples:"));
    // The accuracy harness is a development task (`cargo xtask accuracy`),
    // not a command of the product.
    assert!(!text.contains("accuracy"), "siana --help: {text}");
    assert_eq!(siana(&["accuracy"]).status.code(), Some(2));
}
