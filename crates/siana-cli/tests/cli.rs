//! End-to-end tests of the `siana` binary: contract, exit codes, errors,
//! determinism, calibration reuse, device format, golden output.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use siana_lab::eval::Metric;

fn siana() -> Command {
    Command::new(env!("CARGO_BIN_EXE_siana"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn example() -> PathBuf {
    repo().join("examples/pyshoe-jog.csv")
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("the siana binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn help_teaches_the_commands_and_flags() {
    let o = run(siana().arg("--help"));
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for word in ["analyze", "calibrate", "Exit codes"] {
        assert!(text.contains(word), "--help lacks {word}: {text}");
    }
    let o = run(siana().args(["analyze", "--help"]));
    let text = String::from_utf8_lossy(&o.stdout);
    for flag in [
        "--preset",
        "--axes",
        "--left-handed",
        "--mass",
        "--json",
        "--csv",
        "--rest",
        "--calibration",
        "--method",
    ] {
        assert!(text.contains(flag), "analyze --help lacks {flag}");
    }
}

#[test]
fn analyze_example_writes_every_contract_key() {
    let json = tmp("example.json");
    let csv = tmp("example.csv");
    let o = run(siana()
        .args(["analyze", "--preset", "pyshoe", "--mass", "70"])
        .arg(example())
        .arg("--json")
        .arg(&json)
        .arg("--csv")
        .arg(&csv));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    for k in ["path", "sample_rate_hz", "samples", "duration_s", "preset"] {
        assert!(!v["input"][k].is_null(), "input.{k}");
    }
    for k in [
        "K_A",
        "gyro_bias_rad_s",
        "K_omega",
        "accelerometer_loss_before",
        "accelerometer_loss_after",
        "gyroscope_loss_before",
        "gyroscope_loss_after",
        "iterations",
    ] {
        assert!(!v["calibration"][k].is_null(), "calibration.{k}");
    }
    for k in [
        "right_initial_contact_s",
        "right_toe_off_s",
        "left_initial_contact_s",
    ] {
        assert!(v["events"][k].is_array(), "events.{k}");
    }
    let strides = v["strides"].as_array().unwrap();
    assert!(!strides.is_empty(), "no stride on a jogging trial");
    let keys: Vec<&str> = ["index", "start_s", "end_s"]
        .into_iter()
        .chain(Metric::ALL.map(Metric::key))
        .collect();
    for &k in &keys {
        assert!(strides[0].get(k).is_some(), "strides[].{k}");
    }
    // With a mass, the force/energy/power metrics are numbers.
    assert!(strides[0]["landing_force_n"].is_number());
    assert!(strides[0]["energy_j"].is_number());
    // The default method's error model gives every stride a length SD: a
    // positive length well under the stride's (its size is judged in the
    // accuracy report's calibration of it).
    for s in strides {
        let sd = s["stride_length_sd_m"]
            .as_f64()
            .expect("stride_length_sd_m");
        let length = s["stride_length_m"].as_f64().unwrap();
        assert!(sd > 0.0 && sd < 0.1 * length, "sd {sd} of {length}");
    }
    for k in [
        "stride_count",
        "step_count",
        "distance_m",
        "duration_s",
        "mean_stride_length_m",
    ] {
        assert!(!v["summary"][k].is_null(), "summary.{k}");
    }
    let csv_text = std::fs::read_to_string(&csv).unwrap();
    let header = csv_text.lines().next().unwrap();
    // The SPEC §7 columns first, then the appended running metrics; every
    // column is a key of the JSON strides.
    assert!(header.starts_with(&keys.join(",")), "{header}");
    for k in header.split(',') {
        assert!(
            strides[0].get(k).is_some(),
            "CSV column {k} not in strides[]"
        );
    }
    assert_eq!(csv_text.lines().count(), strides.len() + 1);
}

#[test]
fn without_mass_the_summary_says_why_values_are_null() {
    let json = tmp("nomass.json");
    let o = run(siana()
        .args(["analyze", "--preset", "pyshoe"])
        .arg(example())
        .arg("--json")
        .arg(&json));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert!(v["strides"][0]["landing_force_n"].is_null());
    let notes = v["summary"]["notes"].to_string();
    assert!(notes.contains("--mass"), "{notes}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("--mass"));
}

#[test]
fn same_input_gives_the_same_bytes() {
    let a = tmp("det-a.json");
    let b = tmp("det-b.json");
    for p in [&a, &b] {
        let o = run(siana()
            .args(["analyze", "--preset", "pyshoe", "-q"])
            .arg(example())
            .arg("--json")
            .arg(p));
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn bad_input_exits_2_naming_file_line_and_column() {
    let bad = tmp("bad.csv");
    std::fs::write(
        &bad,
        "acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n1,2,3,4,5,6\n1,2,x,4,5,6\n",
    )
    .unwrap();
    let o = run(siana().arg("analyze").arg(&bad));
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("bad.csv") && e.contains("line 3") && e.contains("acc_z"),
        "{e}"
    );

    let o = run(siana().args(["analyze", "/nonexistent/file.csv"]));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent/file.csv"));

    let o = run(siana().args(["analyze", "--rate=-5"]).arg(example()));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("rate"), "{}", stderr(&o));

    let o = run(siana()
        .args(["analyze", "--preset", "pyshoe", "--axes", "x,y,-z"])
        .arg(example()));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--left-handed"), "{}", stderr(&o));

    let o = run(siana()
        .args(["analyze", "--preset", "pyshoe", "--mass=-1"])
        .arg(example()));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("mass"), "{}", stderr(&o));

    let o = run(siana()
        .args(["analyze", "--preset", "pyshoe", "--rest", "nonsense"])
        .arg(example()));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--rest"), "{}", stderr(&o));
}

#[test]
fn time_column_is_checked_against_the_rate() {
    // The example is 200 Hz; the siana preset says 400 Hz.
    let o = run(siana()
        .args([
            "analyze",
            "--acc-unit",
            "m/s2",
            "--gyro-unit",
            "rad/s",
            "--axes",
            "y,x,-z",
        ])
        .arg(example()));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("time_s"), "{}", stderr(&o));
}

#[test]
fn a_saved_calibration_is_reused() {
    let calib = tmp("calib.json");
    let o = run(siana()
        .args(["calibrate", "--preset", "pyshoe"])
        .arg(example())
        .arg("--out")
        .arg(&calib));
    assert!(o.status.success(), "{}", stderr(&o));
    let direct = tmp("direct.json");
    let reused = tmp("reused.json");
    let o = run(siana()
        .args(["analyze", "--preset", "pyshoe", "-q"])
        .arg(example())
        .arg("--json")
        .arg(&direct));
    assert!(o.status.success());
    let o = run(siana()
        .args(["analyze", "--preset", "pyshoe", "-q"])
        .arg(example())
        .arg("--calibration")
        .arg(&calib)
        .arg("--json")
        .arg(&reused));
    assert!(o.status.success(), "{}", stderr(&o));
    let a: serde_json::Value = serde_json::from_slice(&std::fs::read(&direct).unwrap()).unwrap();
    let b: serde_json::Value = serde_json::from_slice(&std::fs::read(&reused).unwrap()).unwrap();
    // Same recording, same calibration: the same analysis.
    assert_eq!(a["calibration"], b["calibration"]);
    assert_eq!(a["strides"], b["strides"]);

    let broken = tmp("broken-calib.json");
    std::fs::write(&broken, "{\"format\": 3}").unwrap();
    let o = run(siana()
        .args(["analyze", "--preset", "pyshoe"])
        .arg(example())
        .arg("--calibration")
        .arg(&broken));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("broken-calib.json"), "{}", stderr(&o));
}

#[test]
fn timings_name_every_stage_including_calibration() {
    let o = run(siana()
        .args(["analyze", "--preset", "pyshoe", "-q", "--timings"])
        .arg(example()));
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    for stage in ["calibration", "events", "strides", "metrics"] {
        assert!(
            e.lines()
                .any(|l| l.starts_with(&format!("timing {stage} "))),
            "no timing line for {stage}: {e}"
        );
    }
}

/// Change indication for the whole pipeline: the analysis of the bundled
/// trial by the thesis method and by the default method is compared byte
/// for byte with committed golden files. Regenerate deliberately with
/// `SIANA_BLESS=1 cargo nextest run -p siana-cli golden`.
#[test]
fn golden_analysis_of_the_bundled_trial() {
    for method in ["seed", "gyro-zupt"] {
        let out = tmp(&format!("golden-{method}.json"));
        let o = run(siana()
            .args([
                "analyze", "--preset", "pyshoe", "-q", "--mass", "70", "--method", method,
            ])
            .arg("examples/pyshoe-jog.csv")
            .current_dir(repo())
            .arg("--json")
            .arg(&out));
        assert!(o.status.success(), "{}", stderr(&o));
        let golden = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("tests/golden/pyshoe-jog.{method}.json"));
        let got = std::fs::read(&out).unwrap();
        if std::env::var_os("SIANA_BLESS").is_some() {
            std::fs::write(&golden, &got).unwrap();
        }
        let want = std::fs::read(&golden).expect("golden file exists (SIANA_BLESS=1 to create)");
        assert!(
            got == want,
            "the {method} analysis changed; if intended, regenerate with SIANA_BLESS=1"
        );
    }
}

#[test]
fn a_given_rest_that_is_not_still_is_warned_about() {
    let o = run(siana()
        .args(["analyze", "--preset", "pyshoe", "-q", "--rest", "3:8"])
        .arg(example()));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("does not look like standing still"),
        "{}",
        stderr(&o)
    );
    // The trial's real rest (0–1.5 s) passes without a warning.
    let o = run(siana()
        .args(["analyze", "--preset", "pyshoe", "-q", "--rest", "0:1.4"])
        .arg(example()));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

#[test]
fn simulate_gyro_range_clips_the_swing_peaks() {
    // A 5 m/s run pitches faster than 450 °/s in swing: with --gyro-range
    // 450 no reading exceeds ±450 000 mdeg/s and some sit at it; the
    // default ±2000 °/s sensor reads past 450 °/s.
    let peak = |range: Option<&str>| {
        let prefix = tmp(&format!("gyro-range-{}", range.unwrap_or("default")));
        let mut cmd = siana();
        cmd.args(["simulate", "--speed", "5", "--strides", "6", "--out"])
            .arg(&prefix);
        if let Some(r) = range {
            cmd.args(["--gyro-range", r]);
        }
        let o = run(&mut cmd);
        assert!(o.status.success(), "{}", stderr(&o));
        let csv = std::fs::read_to_string(prefix.with_extension("csv")).unwrap();
        let values: Vec<f64> = csv
            .lines()
            .skip(1)
            .flat_map(|l| {
                l.split(',')
                    .skip(4)
                    .take(3)
                    .map(|v| v.parse::<f64>().unwrap().abs())
                    .collect::<Vec<_>>()
            })
            .collect();
        let max = values.iter().cloned().fold(0.0, f64::max);
        let at_max = values.iter().filter(|&&v| v == max).count();
        (max, at_max)
    };
    let (clipped, at_range) = peak(Some("450"));
    assert_eq!(clipped, 450_000.0);
    assert!(at_range >= 3, "{at_range}");
    let (full, _) = peak(None);
    assert!(full > 450_000.0, "{full}");
    // A full scale that would clip a standing foot is refused in the flag's unit.
    let o = run(siana()
        .args(["simulate", "--out"])
        .arg(tmp("gyro-range-bad"))
        .args(["--gyro-range", "3"]));
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("invalid value '3' for --gyro-range"),
        "{}",
        stderr(&o)
    );
}
