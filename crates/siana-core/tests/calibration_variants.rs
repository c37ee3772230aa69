//! Issue 18: the real PyShoe trials (pyshoe-vicon, 200 Hz) as another
//! sensor would record them — a gyro zero-rate offset, an accelerometer
//! offset or scale error, the rest cut off — give the original's strides:
//! the same stride count (±1) and the distance within 2 % (within 5 % for
//! an accelerometer scale error, which one rest cannot tell from an offset
//! along gravity: `strides::inertial::offset_share`). Skips visibly when
//! the data directory is absent.

use std::path::{Path, PathBuf};

mod common;

use siana_core::math::Vec3;
use siana_core::pipeline::{analyze, Method, PipelineSettings, RestSource};
use siana_core::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};

fn trials(dir: &Path) -> Vec<PathBuf> {
    let mut t: Vec<PathBuf> = std::fs::read_dir(dir.join("pyshoe-vicon"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            let s = p.to_string_lossy();
            s.ends_with(".csv") && !s.ends_with(".reference.csv") && !s.ends_with(".vicon.csv")
        })
        .collect();
    t.sort();
    t
}

/// (stride count, distance m, rest source, accelerometer offset measured).
fn run(series: &ImuSeries) -> Result<(usize, f64, RestSource, bool), String> {
    let settings = PipelineSettings::for_method(Method::GyroZupt);
    analyze(series, &settings, None, None, &mut ())
        .map(|a| {
            (
                a.strides.len(),
                a.summary.distance_m,
                a.calibration.rest_source,
                a.calibration.calibration.acc_offset_m_s2.is_some(),
            )
        })
        .map_err(|e| e.to_string())
}

fn with(series: &ImuSeries, acc: impl Fn(Vec3) -> Vec3, gyr: impl Fn(Vec3) -> Vec3) -> ImuSeries {
    ImuSeries {
        sample_rate_hz: series.sample_rate_hz,
        acc_m_s2: series.acc_m_s2.iter().map(|&a| acc(a)).collect(),
        gyr_rad_s: series.gyr_rad_s.iter().map(|&w| gyr(w)).collect(),
    }
}

/// The variants of one trial: (name, series, distance tolerance).
fn variants(series: &ImuSeries, rest_end_s: f64) -> Vec<(String, ImuSeries, f64)> {
    let mut v = Vec::new();
    let dps = |d: f64| d.to_radians();
    let mg = |m: f64| m * 1e-3 * STANDARD_GRAVITY_M_S2;
    for b in [
        Vec3::new(3.0, 3.0, 3.0),
        Vec3::new(-20.0, 20.0, -20.0),
        Vec3::new(20.0, -20.0, 20.0),
        Vec3::new(20.0, 20.0, 20.0),
    ] {
        let b = b * dps(1.0);
        v.push((
            format!("gyro offset {:?} deg/s", (b * (1.0 / dps(1.0))).0),
            with(series, |a| a, |w| w + b),
            0.02,
        ));
    }
    for o in [
        Vec3::new(150.0, 150.0, 150.0),
        Vec3::new(-150.0, -150.0, -150.0),
        Vec3::new(150.0, -150.0, 0.0),
        Vec3::new(0.0, 0.0, 150.0),
        Vec3::new(0.0, 0.0, -150.0),
    ] {
        v.push((
            format!("acc offset {:?} mG", o.0),
            with(series, |a| a + o * mg(1.0), |w| w),
            0.02,
        ));
    }
    for s in [0.9, 1.075, 1.1] {
        v.push((
            format!("acc scale {s}"),
            with(series, |a| a * s, |w| w),
            0.05,
        ));
    }
    // The rest cut off: from the end of the detected rest on.
    let cut = (rest_end_s * series.sample_rate_hz) as usize;
    if cut > 0 && cut < series.len() {
        v.push((
            "rest cut off".into(),
            ImuSeries {
                sample_rate_hz: series.sample_rate_hz,
                acc_m_s2: series.acc_m_s2[cut..].to_vec(),
                gyr_rad_s: series.gyr_rad_s[cut..].to_vec(),
            },
            0.02,
        ));
    }
    v
}

#[test]
fn other_sensors_recordings_give_the_original_strides() {
    let Some(dir) = common::data_dir("calibration variants", &["pyshoe-vicon"]) else {
        return;
    };
    let only = std::env::var("SIANA_VARIANT_TRIALS").ok();
    let mut failures = Vec::new();
    let mut worst: std::collections::BTreeMap<String, f64> = Default::default();
    for path in trials(&dir) {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        if let Some(o) = &only {
            if !name.starts_with(o.as_str()) {
                continue;
            }
        }
        let series = common::read_pyshoe(&path);
        let settings = PipelineSettings::for_method(Method::GyroZupt);
        let original = analyze(&series, &settings, None, None, &mut ()).unwrap();
        let (n0, d0) = (original.strides.len(), original.summary.distance_m);
        if n0 < 3 {
            continue;
        }
        eprintln!(
            "{name} original: acc offset {:?} m/s², gyro bias {:?}, rest {:?} {:?}",
            original
                .calibration
                .calibration
                .acc_offset_m_s2
                .map(|o| o.0.map(|x| (x * 1000.0).round() / 1000.0)),
            original.calibration.calibration.gyro_bias_rad_s.0,
            original.calibration.rest_source,
            original.calibration.rest_s
        );
        if std::env::var("SIANA_VARIANT_ORIGINAL_ONLY").is_ok() {
            continue;
        }
        let rest_end = match original.calibration.rest_source {
            RestSource::Detected if original.calibration.rest_s.0 < 0.5 => {
                original.calibration.rest_s.1
            }
            _ => 0.0,
        };
        for (what, variant, tol) in variants(&series, rest_end) {
            match run(&variant) {
                Ok((n, d, source, measured)) => {
                    let rel = (d - d0) / d0;
                    let e = worst.entry(what.clone()).or_default();
                    if rel.abs() > e.abs() {
                        *e = rel;
                    }
                    eprintln!(
                        "{name} {what}: {n} strides (orig {n0}), distance {d:.2} m ({:+.2} %), rest {source:?}, acc offset measured {measured}",
                        rel * 100.0
                    );
                    if n.abs_diff(n0) > 1 || rel.abs() > tol {
                        failures.push(format!(
                            "{name} {what}: {n} strides vs {n0}, distance {:+.2} % (tolerance {:.0} %)",
                            rel * 100.0,
                            tol * 100.0
                        ));
                    }
                }
                Err(e) => failures.push(format!("{name} {what}: {e}")),
            }
        }
    }
    for (k, v) in &worst {
        eprintln!("worst {k}: {:+.2} %", v * 100.0);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
