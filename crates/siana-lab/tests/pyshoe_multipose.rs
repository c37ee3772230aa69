//! Issue 18, item 3, on real gait: the PyShoe walking and jogging trials
//! with a reference (pyshoe-vicon, 200 Hz) as a sensor with a scale,
//! offset and misalignment error would record them, analysed with a
//! multi-pose calibration of that error, give the original's strides: the
//! same stride count (±1) and the distance within 0.5 % (the issue's "0.5 %
//! with a multi-pose calibration"); from the rest alone the distance is
//! printed (the single-rest model's limit, docs/input.md).
//!
//! The error `D` (`a' = M a + b`) is applied to the trial's samples and,
//! through the simulator, to a 12-pose recording of a sensor with only the
//! simulator's noise and quantisation besides, at the trial's rate (`siana simulate --poses 12`): the pose fit
//! must find `D`'s inverse, and the trial, corrected by it, read as the
//! original did. The PyShoe sensor's own errors stay in both readings.
//! Skips visibly when the data directory is absent.
//!
//! Measured (31 trials): 7.5 % high and 10 % low are removed to 0.010 and
//! 0.010 % (rest alone: up to 4.65 and 8.00 %); the mixed error to 0.44 %
//! (rest alone: up to 8.24 %). What is left of the mixed one is the
//! rotation part of its non-symmetric 1° misalignment, 0.5° between the
//! accelerometer and the gyroscope, which static poses cannot see: the
//! same misalignment made symmetric left 0.015 %, and a pure 0.5° rotation
//! of the accelerometer alone moves the distance by 0.44 % with or without
//! the pose file (tried while writing this test, not kept as a case).

use std::path::Path;

use siana_core::calibration::multipose::{calibrate_poses, MultiposeSettings};
use siana_core::math::{Mat3, Vec3};
use siana_core::pipeline::{analyze, Method, PipelineSettings};
use siana_core::sensor::{ImuSeries, SensorFrameSettings, STANDARD_GRAVITY_M_S2};
use siana_lab::data::{data_dir_or_skip, pyshoe_reference, pyshoe_trials};
use siana_lab::sim::{simulate_poses, PoseRecordingSettings, SimulationSettings};

fn read(path: &Path) -> ImuSeries {
    let text = std::fs::read_to_string(path).unwrap();
    let (mut acc, mut gyr) = (Vec::new(), Vec::new());
    for (n, line) in text.lines().enumerate().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .map(|f| {
                f.trim()
                    .parse()
                    .unwrap_or_else(|e| panic!("{}:{}: {e}", path.display(), n + 1))
            })
            .collect();
        acc.push([v[1], v[2], v[3]]);
        gyr.push([v[4], v[5], v[6]]);
    }
    SensorFrameSettings::PYSHOE.to_local(&acc, &gyr).unwrap()
}

/// The errors: (name, M, b in m/s²).
fn errors() -> Vec<(&'static str, Mat3, Vec3)> {
    let g = STANDARD_GRAVITY_M_S2;
    let a = 1f64.to_radians().sin();
    vec![
        ("acc 7.5 % high", Mat3::IDENTITY.scale(1.075), Vec3::ZERO),
        ("acc 10 % low", Mat3::IDENTITY.scale(0.9), Vec3::ZERO),
        (
            "forward axis 8 % high, 100 mG offsets, 1° misalignment",
            Mat3([[1.0, a, 0.0], [0.0, 1.08, 0.0], [0.0, 0.0, 1.0]]),
            Vec3::new(0.1, -0.1, 0.1) * g,
        ),
    ]
}

#[test]
fn a_pose_calibration_gives_the_original_distance_on_real_gait() {
    let Some(dir) = data_dir_or_skip("PyShoe multi-pose variants") else {
        return;
    };
    let settings = PipelineSettings::for_method(Method::CycleKalman);
    // One pose calibration per error, at PyShoe's 200 Hz.
    let models: Vec<_> = errors()
        .into_iter()
        .map(|(name, m, b)| {
            // The simulator's noise and 1 mG / 1 mdeg/s quantisation; no
            // other error but D (the trial's gyro has no added offset).
            let mut s = SimulationSettings {
                seed: 7,
                sample_rate_hz: 200.0,
                trajectory_rate_hz: 100.0,
                ..SimulationSettings::default()
            };
            s.errors.accelerometer.matrix = m;
            s.errors.accelerometer.bias = b;
            s.errors.gyroscope.matrix = Mat3::IDENTITY;
            s.errors.gyroscope.bias = Vec3::ZERO;
            let (poses, _) = simulate_poses(&s, &PoseRecordingSettings::new(12)).unwrap();
            let fit = calibrate_poses(&poses, &MultiposeSettings::default()).unwrap();
            eprintln!(
                "{name}: {:?} from {} poses, {:?}",
                fit.kind,
                fit.poses.len(),
                fit.model
            );
            (name, m, b, fit.model)
        })
        .collect();
    let mut failures = Vec::new();
    let mut worst = vec![(0.0f64, 0.0f64); models.len()];
    let mut trials = 0;
    for path in pyshoe_trials(&dir)
        .into_iter()
        .filter(|p| pyshoe_reference(p).is_some())
    {
        let trial = path.file_stem().unwrap().to_string_lossy().to_string();
        let series = read(&path);
        let original = analyze(&series, &settings, None, None, &mut ()).unwrap();
        let (n0, d0) = (original.strides.len(), original.summary.distance_m);
        if n0 < 3 {
            continue;
        }
        trials += 1;
        for (k, (name, m, b, model)) in models.iter().enumerate() {
            let variant = ImuSeries {
                sample_rate_hz: series.sample_rate_hz,
                acc_m_s2: series.acc_m_s2.iter().map(|&a| m.mul_vec(a) + *b).collect(),
                gyr_rad_s: series.gyr_rad_s.clone(),
            };
            let rel = |a: &siana_core::pipeline::Analysis| a.summary.distance_m / d0 - 1.0;
            let plain = analyze(&variant, &settings, None, None, &mut ()).map(|a| rel(&a));
            let corrected = analyze(&model.apply(&variant), &settings, None, None, &mut ());
            let Ok(c) = corrected else {
                failures.push(format!("{trial} {name}: {:?}", corrected.err()));
                continue;
            };
            let rc = rel(&c);
            eprintln!(
                "{trial} {name}: distance vs the original {d0:.2} m: pose calibration {:+.3} % ({} strides, original {n0}), rest alone {}",
                rc * 100.0,
                c.strides.len(),
                match &plain {
                    Ok(r) => format!("{:+.2} %", r * 100.0),
                    Err(e) => format!("fails: {e}"),
                }
            );
            worst[k].0 = worst[k].0.max(rc.abs());
            if let Ok(r) = plain {
                worst[k].1 = worst[k].1.max(r.abs());
            }
            if c.strides.len().abs_diff(n0) > 1 || rc.abs() > 0.005 {
                failures.push(format!(
                    "{trial} {name}: {} strides (original {n0}), distance {:+.3} %",
                    c.strides.len(),
                    rc * 100.0
                ));
            }
        }
    }
    for ((name, ..), (p, r)) in models.iter().zip(&worst) {
        eprintln!(
            "{name}: over {trials} trials the largest distance difference from the original is {:.3} % with the pose calibration, {:.2} % from the rest alone",
            p * 100.0,
            r * 100.0
        );
    }
    assert!(trials >= 20, "only {trials} trials with strides");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
