//! Issue 18, item 2 in the stream: a recording that never stands still is
//! calibrated from its first strides' gait (`calibration::stream_gait`:
//! the raw samples kept in the history's memory until 2.7 s are held) and
//! streamed from its first sample. Its strides against the batch's, which
//! calibrates from the whole recording's gait (`calibration::gait`), and
//! against the simulator's truth: the stride count within ±1 and the
//! distance within issue 18's 2 %. Prints what it measures.

mod common;

use std::path::Path;
use std::process::Command;

use common::stream::{batch_default, stream};
use serde_json::Value;
use siana_core::math::Vec3;
use siana_lab::sim::{simulate, SimulationSettings};

/// The stream and the batch on a simulated run that never stands still,
/// with `bias` (rad/s) in the simulated gyro instead of its default
/// (0.5, −0.3, 0.2 °/s).
fn simulated(speed: f64, seed: u64, bias: Option<Vec3>, failures: &mut Vec<String>) {
    let mut settings = SimulationSettings {
        speed_m_s: speed,
        strides: 30,
        seed,
        ..SimulationSettings::default()
    };
    settings.no_rest();
    if let Some(b) = bias {
        settings.errors.gyroscope.bias = b;
    }
    let rec = simulate(&settings).expect("simulates");
    let (strides, summary) = stream(&rec.series);
    let batch = batch_default(&rec.series).expect("the batch analyses");
    let truth_n = rec.truth.strides.len();
    let truth_d = rec.truth.summary.distance_m;
    let what = format!(
        "{speed} m/s seed {seed}{}",
        if bias.is_some() {
            ", 20 °/s gyro offset"
        } else {
            ""
        }
    );
    let rel = |d: f64, r: f64| d / r - 1.0;
    let first = strides.first().map_or(f64::NAN, |s| {
        s.emitted_at as f64 / rec.series.sample_rate_hz
    });
    eprintln!(
        "NO_REST {what}: stream {} strides, {:.2} m; batch {} strides, {:.2} m ({:+.2} %); truth {truth_n}, {truth_d:.2} m (stream {:+.2} %); first stride emitted at {first:.2} s",
        strides.len(),
        summary.distance_m,
        batch.strides.len(),
        batch.summary.distance_m,
        100.0 * rel(summary.distance_m, batch.summary.distance_m),
        100.0 * rel(summary.distance_m, truth_d),
    );
    for (against, n, d) in [
        ("batch", batch.strides.len(), batch.summary.distance_m),
        ("truth", truth_n, truth_d),
    ] {
        let r = rel(summary.distance_m, d);
        if strides.len().abs_diff(n) > 1 || r.is_nan() || r.abs() > 0.02 {
            failures.push(format!(
                "{what}: {} strides against the {against}'s {n}, distance {:+.2} %",
                strides.len(),
                100.0 * r
            ));
        }
    }
}

#[test]
fn a_simulated_run_that_never_stands_still_streams_the_batchs_strides() {
    let mut failures = Vec::new();
    for speed in [1.4, 3.0, 5.0, 6.5] {
        for seed in [1, 2] {
            simulated(speed, seed, None, &mut failures);
        }
        // An MPU-6050's bound, which only the gait can tell here.
        let b = Vec3::new(20.0, -20.0, 20.0) * 1f64.to_radians();
        simulated(speed, 1, Some(b), &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `siana analyze --stream` on `input`: the stride lines and the summary line.
fn stream_cli(input: &Path, args: &[&str]) -> (Vec<Value>, Value) {
    let out = Command::new(env!("CARGO_BIN_EXE_siana"))
        .args(["analyze", "--stream"])
        .arg(input)
        .args(args)
        .output()
        .expect("the siana binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut lines: Vec<Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let summary = lines.pop().expect("a summary line");
    (lines, summary)
}

/// The bundled jog cut to 1.9–11.5 s (no rest at either end, the cut of
/// `any_imu`'s `the_bundled_jog_without_its_rests_is_calibrated_from_its_gait`):
/// streamed, calibrated from its gait, against the batch on the same cut.
#[test]
fn the_bundled_jog_without_its_rests_streams_the_batchs_strides() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(repo.join("examples/pyshoe-jog.csv")).unwrap();
    let mut lines = text.lines();
    let mut cut = String::from(lines.next().unwrap());
    cut.push('\n');
    for l in lines {
        let t: f64 = l.split(',').next().unwrap().parse().unwrap();
        if (1.9..11.5).contains(&t) {
            cut.push_str(l);
            cut.push('\n');
        }
    }
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("stream-no-rest");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("jog-no-rest.csv");
    std::fs::write(&path, cut).unwrap();
    let batch = common::analyze_json(
        &path,
        &["--preset", "pyshoe"],
        &dir.join("jog-no-rest.json"),
    );
    assert_eq!(batch["calibration"]["rest_source"], "gait");
    let (strides, summary) = stream_cli(&path, &["--preset", "pyshoe"]);
    assert_eq!(summary["calibration"]["source"], "gait", "{summary}");
    let notes = summary["notes"].as_array().expect("notes");
    assert!(
        notes
            .iter()
            .any(|n| n.as_str().unwrap().contains("calibrated from the gait")),
        "{notes:?}"
    );
    let n_batch = batch["strides"].as_array().unwrap().len();
    let d = |v: &Value| v["summary"]["distance_m"].as_f64().unwrap();
    let rel = d(&summary) / d(&batch) - 1.0;
    eprintln!(
        "NO_REST bundled jog 1.9–11.5 s: stream {} strides, {:.2} m; batch {n_batch}, {:.2} m ({:+.2} %); first stride emitted at {:.2} s",
        strides.len(),
        d(&summary),
        d(&batch),
        100.0 * rel,
        strides[0]["emitted_at_s"].as_f64().unwrap()
    );
    assert!(
        strides.len().abs_diff(n_batch) <= 1,
        "{} strides, the batch {n_batch}",
        strides.len()
    );
    assert!(
        rel.abs() <= 0.02,
        "distance {:+.2} % off the batch's",
        100.0 * rel
    );
}
