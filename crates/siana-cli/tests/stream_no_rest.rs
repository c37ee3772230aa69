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
use siana_core::calibration::stream_gait::BUFFER_S;
use siana_core::math::Vec3;
use siana_core::sensor::ImuSeries;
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
    // The latency: a stride the replay holds comes out with the
    // calibration, at the buffer's end (`stream_gait::BUFFER_S`); any
    // other within the stream's bound, one stride + 0.5 s after its end
    // (docs/streaming.md, row "latency"; the last sample's, `finish`'s,
    // excepted as in stream_agreement.rs).
    let fs = rec.series.sample_rate_hz;
    let last = strides.iter().map(|x| x.emitted_at).max().unwrap_or(0);
    for x in strides.iter().filter(|x| x.emitted_at < last) {
        let at_s = x.emitted_at as f64 / fs;
        let bound_s = (x.metrics.end_s + x.metrics.stride_time_s + 0.5).max(BUFFER_S + 1.0 / fs);
        if at_s > bound_s {
            failures.push(format!(
                "{what}: the stride ending at {:.2} s emitted at {at_s:.2} s (bound {bound_s:.2} s)",
                x.metrics.end_s
            ));
        }
    }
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

/// A recording shorter than the gait buffer, without a rest: `finish`
/// calibrates from the gait it holds (before, such a recording gave no
/// strides in the stream; the batch refuses it: fewer than the three
/// strides its gait calibration asks). The simulated run at 3 m/s cut to
/// its first 2.5 s (< `BUFFER_S`), against the simulator's strides inside
/// the cut: their count ±1, and the length of those the stream read
/// within issue 18's 2 % in sum.
#[test]
fn a_recording_shorter_than_the_gait_buffer_is_calibrated_at_its_end() {
    let mut settings = SimulationSettings {
        speed_m_s: 3.0,
        strides: 30,
        seed: 1,
        ..SimulationSettings::default()
    };
    settings.no_rest();
    let rec = simulate(&settings).expect("simulates");
    let fs = rec.series.sample_rate_hz;
    let cut_s = 2.5;
    assert!(cut_s < BUFFER_S);
    let n = (cut_s * fs) as usize;
    let cut = ImuSeries {
        sample_rate_hz: fs,
        acc_m_s2: rec.series.acc_m_s2[..n].to_vec(),
        gyr_rad_s: rec.series.gyr_rad_s[..n].to_vec(),
    };
    let (strides, summary) = stream(&cut);
    let truth: Vec<_> = rec
        .truth
        .strides
        .iter()
        .filter(|t| t.end_s <= cut_s)
        .collect();
    // Each streamed stride with the truth's that starts within 0.1 s.
    let pairs: Vec<(f64, f64)> = strides
        .iter()
        .filter_map(|s| {
            truth
                .iter()
                .find(|t| (t.start_s - s.metrics.start_s).abs() < 0.1)
                .map(|t| (s.metrics.stride_length_m, t.stride_length_m))
        })
        .collect();
    let (got, want) = pairs
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let rel = got / want - 1.0;
    eprintln!(
        "NO_REST 3 m/s seed 1 cut to {cut_s} s: stream {} strides ({} paired with the truth's, {got:.2} m against {want:.2} m, {:+.2} %), summary {:.2} m; truth {} strides inside the cut; batch: {}",
        strides.len(),
        pairs.len(),
        100.0 * rel,
        summary.distance_m,
        truth.len(),
        batch_default(&cut).map_or("refused".to_string(), |b| format!("{} strides", b.strides.len()))
    );
    assert!(!strides.is_empty(), "no strides from the {cut_s} s cut");
    assert!(
        // `finish` stamps them with the last sample.
        strides.iter().all(|s| s.emitted_at == n as u64 - 1),
        "emitted at the end ({n}): {:?}",
        strides.iter().map(|s| s.emitted_at).collect::<Vec<_>>()
    );
    assert!(
        strides.len().abs_diff(truth.len()) <= 1,
        "{} strides, the truth {}",
        strides.len(),
        truth.len()
    );
    assert!(
        !pairs.is_empty() && rel.abs() <= 0.02,
        "length {:+.2} % of the truth's",
        100.0 * rel
    );
    let (off, _) = stream_with_gait_off(&cut);
    assert!(
        off.is_empty(),
        "without the gait calibration: {} strides",
        off.len()
    );
}

/// [`stream`] with `StreamSettings::gait_calibration` off.
fn stream_with_gait_off(
    series: &ImuSeries,
) -> (
    Vec<siana_core::stream::StreamStride>,
    siana_core::metrics::Summary,
) {
    common::stream::stream_with(series, false)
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

/// The first still run of the rest detector's 0.5 s anywhere in `series`
/// (xtask's `no_rest::first_still_run`).
fn first_still_run(series: &ImuSeries) -> Option<(usize, usize)> {
    use siana_core::calibration::rest::{detect_rest, RestSettings};
    let settings = RestSettings {
        max_start_s: series.len() as f64 / series.sample_rate_hz,
        ..RestSettings::default()
    };
    detect_rest(series, &settings)
        .ok()
        .map(|r| (r.start, r.end))
}

/// The PyShoe trials with VICON reference cut of their rests as the
/// accuracy report's "No rest" section cuts them (from 0.5 s after the
/// first still run of 0.5 s to the next such run: nothing still of 0.5 s
/// left), streamed and calibrated from their first strides' gait, against
/// the stream's batch twin on the same cut (calibrated from the whole
/// cut's gait). Per recording day (the natural folds): the strides within
/// ±1 a trial, and the day's distance within issue 18's 2 %.
#[test]
fn the_pyshoe_trials_without_their_rests_stream_the_batchs_strides() {
    use common::stream::{batch, load};
    use siana_core::sensor::SensorFrameSettings;
    use siana_lab::data::{data_dir_or_skip, pyshoe_reference, pyshoe_trials};
    use std::collections::BTreeMap;
    let Some(dir) = data_dir_or_skip("the PyShoe trials without their rests, streamed") else {
        return;
    };
    let mut days: BTreeMap<String, (usize, usize, f64, f64, usize)> = BTreeMap::new();
    let mut failures = Vec::new();
    for trial in pyshoe_trials(&dir) {
        if pyshoe_reference(&trial).is_none() {
            continue;
        }
        let name = trial.file_stem().unwrap().to_string_lossy().into_owned();
        let series = load(&trial, &SensorFrameSettings::PYSHOE);
        let fs = series.sample_rate_hz;
        let Some((_, rest_end)) = first_still_run(&series) else {
            continue;
        };
        let from = rest_end + (0.5 * fs) as usize;
        if from >= series.len() {
            continue;
        }
        let tail = series.samples(from..series.len());
        let to = from + first_still_run(&tail).map_or(tail.len(), |(s, _)| s);
        let cut = series.samples(from..to);
        let Some(b) = batch(&cut) else {
            eprintln!(
                "NO_REST_PYSHOE {name}: {:.1} s cut, the batch refuses it",
                cut.len() as f64 / fs
            );
            continue;
        };
        let (s, summary) = stream(&cut);
        let rel = summary.distance_m / b.summary.distance_m - 1.0;
        eprintln!(
            "NO_REST_PYSHOE {name}: {:.1}-{:.1} s, stream {} strides {:.2} m, batch {} strides {:.2} m ({:+.2} %), first stride emitted {:.2} s into the cut",
            from as f64 / fs,
            to as f64 / fs,
            s.len(),
            summary.distance_m,
            b.strides.len(),
            b.summary.distance_m,
            100.0 * rel,
            s.first().map_or(f64::NAN, |x| x.emitted_at as f64 / fs),
        );
        if s.len().abs_diff(b.strides.len()) > 1 {
            failures.push(format!(
                "{name}: {} strides, the batch {}",
                s.len(),
                b.strides.len()
            ));
        }
        let day = days.entry(name[..10].to_string()).or_default();
        day.0 += s.len();
        day.1 += b.strides.len();
        day.2 += summary.distance_m;
        day.3 += b.summary.distance_m;
        day.4 += 1;
    }
    for (day, (ns, nb, ds, db, trials)) in &days {
        let rel = ds / db - 1.0;
        eprintln!(
            "NO_REST_PYSHOE day {day}: {trials} trials, stream {ns} strides {ds:.1} m, batch {nb} strides {db:.1} m ({:+.2} %)",
            100.0 * rel
        );
        if rel.is_nan() || rel.abs() > 0.02 {
            failures.push(format!(
                "{day}: distance {:+.2} % of the batch's",
                100.0 * rel
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
