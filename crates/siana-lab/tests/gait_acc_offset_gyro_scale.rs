//! Regression (issues 17/18): the gait's accelerometer-offset fit
//! (`calibration::gait::accelerometer_offset`, on by default) must not
//! read a gyroscope scale error as an accelerometer offset across gravity.
//! Fitted without the scale it did: a 1 % common gyro scale on the
//! simulator walked the fit to an offset of ≈ 0.27 g, which turned K_A by
//! 16° and every stride by −22 mm (fit off: +4.5 mm, the scale's own first
//! order). Oracle: the same recording analysed with the fit off. The
//! simulated sensor has no accelerometer offset, so the fit must find none
//! beyond its noise, and the strides must be those of the fit-off run.

mod common;
use siana_core::math::Mat3;
use siana_core::pipeline::{analyze, Analysis, Method, PipelineSettings};
use siana_core::sensor::STANDARD_GRAVITY_M_S2;

fn recording(speed_m_s: f64, gyro_scale: f64) -> siana_core::sensor::ImuSeries {
    let k = 1.0 + gyro_scale;
    let gyro = Mat3([[k, 0.0, 0.0], [0.0, k, 0.0], [0.0, 0.0, k]]);
    common::aligned_recording(speed_m_s, Mat3::IDENTITY, gyro)
}

fn analysis(series: &siana_core::sensor::ImuSeries, fit: bool) -> Analysis {
    let mut settings = PipelineSettings::for_method(Method::CycleKalman);
    settings.calibration.gait_acc_offset = fit;
    analyze(series, &settings, None, None, &mut ()).expect("analyses")
}

/// Half a consumer part's 1σ accelerometer offset
/// (`strides::inertial::ACC_OFFSET_SIGMA_G`, 20 mG), m/s²: what the fit
/// may find on a sensor with none (measured ≤ 7 mG at ±0.5–2 %).
const NO_OFFSET_M_S2: f64 = 0.010 * STANDARD_GRAVITY_M_S2;

/// Largest change of a stride by the fit against the fit-off run, m: the
/// old failure moved 0.27 g → 22 mm, ≈ 0.08 mm per mG, so an offset within
/// [`NO_OFFSET_M_S2`] moves a stride by at most ≈ 0.8 mm; 1 mm.
/// (Measured ≤ 0.04 mm on the mean stride.)
const MAX_STRIDE_CHANGE_M: f64 = 1e-3;

#[test]
fn a_gyro_scale_is_not_read_as_an_accelerometer_offset() {
    let speed = 1.2;
    for scale in [
        0.001, 0.002, 0.005, 0.01, 0.02, -0.002, -0.005, -0.01, -0.02,
    ] {
        let series = recording(speed, scale);
        let (on, off) = (analysis(&series, true), analysis(&series, false));
        assert_eq!(on.strides.len(), off.strides.len(), "{scale}: same strides");
        assert!(
            on.strides.len() >= 8,
            "{scale}: {} strides",
            on.strides.len()
        );
        let offset = on.calibration.calibration.acc_offset_m_s2;
        let worst = on
            .strides
            .iter()
            .zip(&off.strides)
            .map(|(a, b)| (a.stride_length_m - b.stride_length_m).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "gyro scale {:+.1} %: offset {offset:?} m/s², worst stride change by the fit {:.3} mm",
            scale * 100.0,
            worst * 1e3
        );
        assert!(
            worst <= MAX_STRIDE_CHANGE_M,
            "{scale}: the fit moved a stride by {worst} m"
        );
        // From 0.5 % the fit detects the scale (beyond 3 of its standard
        // errors) and fits it; below, it keeps the model without it
        // (`calibration::gait::accelerometer_offset_fit`), which still
        // reads the scale as an offset in proportion (0.27 m/s² at
        // 0.1 %), harmless by the bound above.
        if scale.abs() >= 0.005 {
            if let Some(o) = offset {
                assert!(
                    o.norm() <= NO_OFFSET_M_S2,
                    "{scale}: the fit read the gyro scale as an offset {o:?}"
                );
            }
        }
    }
}
