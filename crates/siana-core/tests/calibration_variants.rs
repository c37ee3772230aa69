//! Issue 18: the real PyShoe walking and jogging trials (pyshoe-vicon, 200
//! Hz, the 31 with a reference; the others are crawling and shuffling) as
//! another sensor would record them — a gyro zero-rate offset, an
//! accelerometer offset or scale error, the rest cut off — give the
//! original's strides: the same stride count (±1) and the distance within
//! 2 %, plus what the single-rest model cannot remove, stated per variant:
//!
//! - a scale error e, or an offset along gravity, reads as a rest length
//!   ‖ā‖ ≠ 1 g; the model takes the share f = `offset_share()` (0.8) of it
//!   as an offset along gravity and the rest as scale, which leaves a scale
//!   error of f·e/(1 + (1 − f)·e) on the swing (scale) or (1 − f)·o/g
//!   (offset o along gravity) — added to the 2 %. (The 5 % for a
//!   ±10 % scale is not met by one rest: up to 8.5 % here; a multi-pose
//!   calibration, issue 18 item 3, is what removes it.)
//! - an offset across gravity reads as a tilt at the rest; it is measured
//!   from the flat-footed strides of a walk, or, where fewer than three
//!   strides have both ends flat (`calibration::gait`'s `FLAT_RATE_RAD_S`:
//!   a running foot rolls at mid-stance), from the strides chained from
//!   the rest (`calibration::gait_offset_closure`), used only beyond a
//!   consumer part's 1σ offset by three standard errors; asserted where it
//!   was used (`Calibration::acc_offset_m_s2`), printed, not asserted,
//!   where not. Sessions 18–19: 352 → 370 asserted, no trial as recorded
//!   moved; the acc-offset variants beyond 2 % 62 → 51 (2017-11-22 8 → 8,
//!   2017-11-27 39 → 31, 2017-12-15 15 → 12). Session 20 (the restored
//!   runs' uncertainty propagated through the fit instead of bounded by
//!   g · their rotation): 370 → 375 asserted, 51 → 49 beyond 2 %
//!   (2017-11-22 8 → 5: the jog 11-30-14's (±150, ±150, ±150) and
//!   (+150, −150, 0) mG −12.8 / +25.1 / −6.9 → −3.5 / −0.5 / −1.8 %;
//!   2017-11-27 31 → 32: 11-23-18 (0, 0, −150) mG +1.0 → +3.0 %, within
//!   its asserted 4.9 %; 2017-12-15 12 → 12). (Session 18's standard error
//!   from the odd and even strides' split read 379 and 46, 5 / 30 / 11,
//!   but used offsets the trial as recorded did not on the same trials
//!   clipped or decimated: chained_offset_pyshoe.) Before it, on the 13 trials
//!   the flat-ended fit gives nothing on, (+150, +150, +150) mG read
//!   −12.5 … +13.7 %, (+150, −150, 0) −12.2 … +10.3 %, (−150, −150, −150)
//!   −12.4 … +25.5 %.
//!
//! The gyro offset variants must also find the original's rest (the rest
//! test reads stillness, not the offset: no "no standing rest at the start"
//! note because of an offset). Skips visibly when the data directory is
//! absent.

use std::path::{Path, PathBuf};

mod common;

use siana_core::math::Vec3;
use siana_core::pipeline::{analyze, Method, PipelineSettings, RestSource};
use siana_core::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};
use siana_core::strides::inertial::offset_share;

/// With `SIANA_VARIANT_FIT` set, what the gait's offset fit read on a
/// series (printed as `FIT` lines for the original and each accelerometer
/// offset variant: issue 18's per-variant list, session 22), with the
/// rest and gyro offset Phase I finds (`calibration::series::
/// calibrate_series`): the flat-ended fit when it gives one; when that is
/// refused, also the chained fit with its three standard errors, which
/// Phase I does not try then (PyShoe 2017-11-27-11-12-44 and
/// 2017-12-15-18-02-28: four to eight flat strides, standard error
/// 0.8–1.5 m/s²); else the chained fit alone.
fn fit_line(series: &ImuSeries) -> String {
    use siana_core::calibration::gait;
    let mut settings = PipelineSettings::for_method(Method::CycleKalman).calibration;
    settings.gait_acc_offset = false;
    let Ok(c) = siana_core::pipeline::calibrate_series(series, &settings, None) else {
        return "no calibration".into();
    };
    let fs = series.sample_rate_hz;
    let at = |t: f64| ((t * fs).round().max(0.0) as usize).min(series.len());
    let rest = at(c.rest_s.0)..at(c.rest_s.1);
    let bias = c.calibration.gyro_bias_rad_s;
    let gain = c.calibration.k_a.determinant().cbrt();
    let Ok(st) = gait::stances_of(series, bias, gain) else {
        return "no stances".into();
    };
    let g_hat = Vec3::mean(&series.acc_m_s2[rest.clone()]).unwrap_or(Vec3::Z);
    let r3 = |v: Vec3| v.0.map(|x| (x * 1000.0).round() / 1000.0);
    let mut line = String::new();
    if let Some(f) = gait::accelerometer_offset_fit(series, bias, g_hat, &st) {
        line = format!(
            "flat fit {:?} se {:.3} strides {} accepted {}",
            r3(f.offset_m_s2),
            f.offset_se_m_s2,
            f.strides,
            f.accepted()
        );
        if f.accepted() {
            return line;
        }
        line += " | ";
    }
    line + &match gait::rest_chained_offset(series, bias, &st, rest) {
        None => "chained fit none".into(),
        Some(f) => format!(
            "chained fit {:?} |o| {:.3} se {:.3} (cov {:.3} jack {:.3} rest {:.3}) strides {} kappa {:.4} u {:?} used {}",
            r3(f.offset_m_s2),
            f.offset_m_s2.norm(),
            f.offset_se_m_s2,
            f.covariance_se_m_s2,
            f.jackknife_se_m_s2,
            f.restoration_se_m_s2,
            f.strides,
            f.gyro_scale_error,
            r3(f.mid_stance_velocity_m_s),
            f.used().is_some()
        ),
    }
}

fn trials(dir: &Path) -> Vec<PathBuf> {
    let mut t: Vec<PathBuf> = std::fs::read_dir(dir.join("pyshoe-vicon"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            let s = p.to_string_lossy();
            s.ends_with(".csv")
                && !s.ends_with(".reference.csv")
                && !s.ends_with(".vicon.csv")
                && Path::new(&s.replace(".csv", ".reference.csv")).exists()
        })
        .collect();
    t.sort();
    t
}

struct Outcome {
    strides: usize,
    distance_m: f64,
    rest_source: RestSource,
    rest_s: (f64, f64),
    acc_offset_measured: bool,
}

fn run(series: &ImuSeries) -> Result<Outcome, String> {
    let settings = PipelineSettings::for_method(Method::CycleKalman);
    analyze(series, &settings, None, None, &mut ())
        .map(|a| Outcome {
            strides: a.strides.len(),
            distance_m: a.summary.distance_m,
            rest_source: a.calibration.rest_source,
            rest_s: a.calibration.rest_s,
            acc_offset_measured: a.calibration.calibration.acc_offset_m_s2.is_some(),
        })
        .map_err(|e| e.to_string())
}

/// What a variant changed.
#[derive(Clone, Copy)]
enum Change {
    GyroOffset,
    /// Accelerometer offset, m/s² (sensor axes).
    AccOffset(Vec3),
    AccScale(f64),
    RestCut,
}

fn with(series: &ImuSeries, acc: impl Fn(Vec3) -> Vec3, gyr: impl Fn(Vec3) -> Vec3) -> ImuSeries {
    ImuSeries {
        sample_rate_hz: series.sample_rate_hz,
        acc_m_s2: series.acc_m_s2.iter().map(|&a| acc(a)).collect(),
        gyr_rad_s: series.gyr_rad_s.iter().map(|&w| gyr(w)).collect(),
    }
}

/// The variants of one trial: (name, series, what changed).
fn variants(series: &ImuSeries, rest_end_s: f64) -> Vec<(String, ImuSeries, Change)> {
    let mut v = Vec::new();
    let dps = |d: f64| d.to_radians();
    let mg = |m: f64| m * 1e-3 * STANDARD_GRAVITY_M_S2;
    for b in [
        Vec3::new(2.0, 2.0, 2.0),
        Vec3::new(3.0, 3.0, 3.0),
        Vec3::new(-20.0, 20.0, -20.0),
        Vec3::new(20.0, -20.0, 20.0),
        Vec3::new(20.0, 20.0, 20.0),
    ] {
        let b = b * dps(1.0);
        v.push((
            format!("gyro offset {:?} deg/s", (b * (1.0 / dps(1.0))).0),
            with(series, |a| a, |w| w + b),
            Change::GyroOffset,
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
            Change::AccOffset(o * mg(1.0)),
        ));
    }
    for s in [0.9, 1.075, 1.1] {
        v.push((
            format!("acc scale {s}"),
            with(series, |a| a * s, |w| w),
            Change::AccScale(s),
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
            Change::RestCut,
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
    let (mut asserted, mut unasserted) = (0usize, 0usize);
    let mut worst: std::collections::BTreeMap<String, f64> = Default::default();
    for path in trials(&dir) {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        if let Some(o) = &only {
            if !name.starts_with(o.as_str()) {
                continue;
            }
        }
        let series = common::read_pyshoe(&path);
        let settings = PipelineSettings::for_method(Method::CycleKalman);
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

        let rest_end = match original.calibration.rest_source {
            RestSource::Detected if original.calibration.rest_s.0 < 0.5 => {
                original.calibration.rest_s.1
            }
            _ => 0.0,
        };
        // Gravity's direction at the rest (sensor axes), for the share of
        // an offset along it.
        let fs = series.sample_rate_hz;
        let (r0, r1) = original.calibration.rest_s;
        let rest = (r0 * fs) as usize..((r1 * fs) as usize).min(series.len());
        let g_hat = Vec3::mean(&series.acc_m_s2[rest])
            .and_then(Vec3::normalized)
            .unwrap_or(Vec3::Z);
        let f = offset_share();
        let probe = std::env::var_os("SIANA_VARIANT_FIT").is_some();
        if probe {
            eprintln!("FIT {name} original: {}", fit_line(&series));
        }
        for (what, variant, change) in variants(&series, rest_end) {
            if probe && matches!(change, Change::AccOffset(_)) {
                eprintln!("FIT {name} {what}: {}", fit_line(&variant));
            }
            let out = match run(&variant) {
                Ok(o) => o,
                Err(e) => {
                    failures.push(format!("{name} {what}: {e}"));
                    continue;
                }
            };
            let rel = (out.distance_m - d0) / d0;
            let e = worst.entry(what.clone()).or_default();
            if rel.abs() > e.abs() {
                *e = rel;
            }
            eprintln!(
                "{name} {what}: {} strides (orig {n0}), distance {:.2} m ({:+.2} %), rest {:?}, acc offset measured {}",
                out.strides,
                out.distance_m,
                rel * 100.0,
                out.rest_source,
                out.acc_offset_measured
            );
            let g = STANDARD_GRAVITY_M_S2;
            // The tolerance: 2 % plus what one rest cannot remove (module docs).
            let tol = match change {
                Change::GyroOffset | Change::RestCut => Some(0.02),
                Change::AccScale(s) => {
                    let e = s - 1.0;
                    Some(0.02 + (f * e / (1.0 + (1.0 - f) * e)).abs())
                }
                Change::AccOffset(o) => {
                    let along = o.dot(g_hat);
                    let across = (o - g_hat * along).norm();
                    // Across gravity only where the gait measured it.
                    (out.acc_offset_measured || across < 0.01 * g)
                        .then(|| 0.02 + (1.0 - f) * along.abs() / g)
                }
            };
            let Some(tol) = tol else {
                unasserted += 1;
                continue;
            };
            asserted += 1;
            if out.strides.abs_diff(n0) > 1 || rel.abs() > tol {
                failures.push(format!(
                    "{name} {what}: {} strides vs {n0}, distance {:+.2} % (tolerance {:.1} %)",
                    out.strides,
                    rel * 100.0,
                    tol * 100.0
                ));
            }
            if matches!(change, Change::GyroOffset)
                && (out.rest_source, out.rest_s)
                    != (
                        original.calibration.rest_source,
                        original.calibration.rest_s,
                    )
            {
                failures.push(format!(
                    "{name} {what}: rest {:?} {:?}, the original's {:?} {:?}",
                    out.rest_source,
                    out.rest_s,
                    original.calibration.rest_source,
                    original.calibration.rest_s
                ));
            }
        }
    }
    for (k, v) in &worst {
        eprintln!("worst {k}: {:+.2} %", v * 100.0);
    }
    eprintln!(
        "{asserted} variants asserted, {unasserted} not (an offset across gravity the gait did not measure: a jog)"
    );
    // 31 trials × 14 variants, less the jogs' unmeasured offsets (349 of
    // 429 when written, 370 with the chained fit, session 19, 375 with its
    // restoration's error propagated, session 20): the check must not
    // quietly shrink.
    assert!(asserted >= 375, "only {asserted} variants asserted");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
