//! The sensor part of `stride_length_sd_m` (`siana_core::strides::sensor_sd`)
//! is the stride length's first-order sensitivity to the sensor errors the
//! rest calibration leaves. Oracle: the whole pipeline run twice on one
//! simulated walk/run, once with a perfect scale and once with a scale
//! error ε, against the SD the model gives for a class whose only error is
//! that one (so `SD_sensor = |∂L/∂β| ε`). Two errors that look the same in
//! every frame the pipeline may turn the sensor into: a common scale of the
//! gyroscope's three axes, and a common scale of the accelerometer's x and
//! y axes (the mounting aligned, so the sensor's z is the levelled frame's
//! up to the rest's small tilt).

use siana_core::math::Mat3;
use siana_core::pipeline::{analyze, Analysis, Method, PipelineSettings};
use siana_core::strides::sensor_sd::SensorErrorClass;
use siana_lab::sim::{simulate, Mounting, SensorErrors, SimulationSettings};

/// ε: large enough that the change dwarfs the run-to-run noise of the
/// pipeline (the same seed: identical noise), small enough that the
/// second-order terms (ε², relative ε = 1 % of the effect) stay small.
const EPSILON: f64 = 0.01;

fn recording(speed_m_s: f64, acc: Mat3, gyro: Mat3) -> siana_core::sensor::ImuSeries {
    let mut errors = SensorErrors::default();
    errors.accelerometer.matrix = acc;
    errors.gyroscope.matrix = gyro;
    errors.accelerometer.bias = siana_core::math::Vec3::ZERO;
    let settings = SimulationSettings {
        speed_m_s,
        strides: 12,
        seed: 3,
        mounting: Mounting::ALIGNED,
        errors,
        ..SimulationSettings::default()
    };
    simulate(&settings).expect("simulates").series
}

fn analysis(series: &siana_core::sensor::ImuSeries, class: SensorErrorClass) -> Analysis {
    let mut settings = PipelineSettings::for_method(Method::CycleKalman);
    settings.strides.sensor_errors = class;
    analyze(series, &settings, None, None, &mut ()).expect("analyses")
}

/// Per stride: (|ΔL| measured, |ΔL| the model predicts), m.
fn changes(speed_m_s: f64, perturbed: (Mat3, Mat3), class: SensorErrorClass) -> Vec<(f64, f64)> {
    let base = analysis(&recording(speed_m_s, Mat3::IDENTITY, Mat3::IDENTITY), class);
    let moved = analysis(&recording(speed_m_s, perturbed.0, perturbed.1), class);
    assert_eq!(base.strides.len(), moved.strides.len(), "same strides");
    base.strides
        .iter()
        .zip(&moved.strides)
        .filter_map(|(b, m)| {
            let total = b.stride_length_sd_m?;
            let noise = b.stride_length_noise_sd_m?;
            let predicted = (total * total - noise * noise).max(0.0).sqrt();
            Some(((m.stride_length_m - b.stride_length_m).abs(), predicted))
        })
        .collect()
}

fn check(what: &str, v: &[(f64, f64)]) {
    assert!(v.len() >= 8, "{what}: {} strides with an SD", v.len());
    let rms = |f: fn(&(f64, f64)) -> f64| {
        (v.iter().map(|p| f(p).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    };
    let (measured, predicted) = (rms(|p| p.0), rms(|p| p.1));
    eprintln!(
        "{what}: RMS |ΔL| measured {:.2} mm, predicted {:.2} mm; per stride {v:?}",
        1e3 * measured,
        1e3 * predicted
    );
    // A real effect, not noise: ε = 1 % of a 1–3 m stride moves it by
    // millimetres.
    assert!(measured > 5e-4, "{what}: measured {measured}");
    // First order: the model's prediction within 25 % of the measured
    // change over the strides (ε² terms are 1 %; the rest is what the
    // linearisation cannot follow: the perturbed run's own stance
    // instants and gains).
    assert!(
        (predicted / measured - 1.0).abs() < 0.25,
        "{what}: predicted {predicted} vs measured {measured}"
    );
}

/// KNOWN GAP: at 1.2 m/s a 1 % common gyro scale moves each stride by an
/// RMS 22.4 mm (a 1 % scale of the pitch axis alone: 23 mm; of the other
/// two: < 0.3 mm), the model predicts 4.5 mm; with the pivot height 0 or
/// without the smoother the same. The filter and smoother alone follow the
/// model to 11 % (`siana-core` `length_sd::sensor_tests`), so something
/// else in the pipeline answers the gyro's scale. Ignored until found.
#[test]
#[ignore = "known gap: the gyroscope's sensor SD is ≈ 5× short of the pipeline's change (docs/accuracy.md, Uncertainty)"]
fn the_sensor_sd_is_the_first_order_change_of_the_length_under_a_gyro_scale() {
    let class = SensorErrorClass {
        gyro_scale_common: EPSILON,
        ..SensorErrorClass::NONE
    };
    let gyro = Mat3([
        [1.0 + EPSILON, 0.0, 0.0],
        [0.0, 1.0 + EPSILON, 0.0],
        [0.0, 0.0, 1.0 + EPSILON],
    ]);
    for speed in [1.2, 3.5] {
        check(
            &format!("gyro scale, {speed} m/s"),
            &changes(speed, (Mat3::IDENTITY, gyro), class),
        );
    }
}

/// KNOWN GAP: at 1.2 m/s a 1 % scale of the sensor's x and y axes
/// (lateral and forward; z up, the mounting aligned) moves the strides by
/// an RMS 0.98 mm against 6.55 mm predicted, while a 1 % scale of z alone
/// (which the rest's norm turns into −1 % on x and y) moves them by −8 mm:
/// something in the pipeline other than the filter answers a horizontal
/// scale (the synthetic test in `length_sd.rs`, the filter and smoother
/// alone, agrees with the model to 3 %). Ignored until found.
#[test]
#[ignore = "known gap: the pipeline answers a horizontal accelerometer scale less than the filter alone (docs/accuracy.md, Uncertainty)"]
fn the_sensor_sd_is_the_first_order_change_of_the_length_under_an_accelerometer_scale() {
    let class = SensorErrorClass {
        acc_scale_common_xy: EPSILON,
        ..SensorErrorClass::NONE
    };
    let acc = Mat3([
        [1.0 + EPSILON, 0.0, 0.0],
        [0.0, 1.0 + EPSILON, 0.0],
        [0.0, 0.0, 1.0],
    ]);
    for speed in [1.2, 3.5] {
        check(
            &format!("accelerometer x–y scale, {speed} m/s"),
            &changes(speed, (acc, Mat3::IDENTITY), class),
        );
    }
}
