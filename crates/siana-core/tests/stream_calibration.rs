//! The stream's Phase I against the batch's on the same input: the same
//! rest (the same still-test windows) and the same closed-form K_A and
//! gyro bias, from running sums instead of the stored rest.

use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use siana_core::math::{Quat, Vec3};
use siana_core::pipeline::calibrate_series;
use siana_core::sensor::{AccUnit, AxisMap, GyroUnit, ImuSeries, SensorFrameSettings};
use siana_core::stream::{StreamAnalyzer, StreamSettings};

/// Uniform noise in ±`a` (seeded).
fn noise(rng: &mut Xoshiro256PlusPlus, a: f64) -> f64 {
    a * (2.0 * (rng.next_u64() as f64 / u64::MAX as f64) - 1.0)
}

/// 4.3 s standing with the sensor tilted 0.2 rad and a gyro offset, then
/// 2 s of swinging.
fn recording() -> ImuSeries {
    let fs = 400.0;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let tilt = Quat::from_axis_angle(Vec3::new(1.0, 0.3, 0.0), 0.2);
    let g_local = tilt.conjugate().rotate(Vec3::Z * 9.80665 * 1.02);
    let bias = Vec3::new(0.01, -0.02, 0.005);
    let mut s = ImuSeries {
        sample_rate_hz: fs,
        acc_m_s2: Vec::new(),
        gyr_rad_s: Vec::new(),
    };
    for k in 0..(6.3 * fs) as usize {
        let t = k as f64 / fs;
        let moving = t > 4.3;
        let swing = if moving { (6.0 * t).sin() * 3.0 } else { 0.0 };
        // Rest noise well inside the still test (0.03 m/s², 0.01 rad/s).
        let n = |r: &mut Xoshiro256PlusPlus, a| Vec3::new(noise(r, a), noise(r, a), noise(r, a));
        s.acc_m_s2
            .push(g_local + Vec3::new(0.0, 2.0 * swing, 0.0) + n(&mut rng, 0.02));
        s.gyr_rad_s
            .push(bias + Vec3::new(swing, 0.0, 0.0) + n(&mut rng, 0.005));
    }
    s
}

#[test]
fn the_stream_calibrates_from_the_batch_rest_to_the_batch_k_a() {
    let series = recording();
    let batch = calibrate_series(&series, &Default::default(), None).unwrap();
    let frame = SensorFrameSettings {
        sample_rate_hz: series.sample_rate_hz,
        acc_unit: AccUnit::MetersPerSecond2,
        gyro_unit: GyroUnit::RadPerS,
        axes: AxisMap::IDENTITY,
        left_handed: false,
    };
    let mut s: Box<StreamAnalyzer> =
        Box::new(StreamAnalyzer::new(&StreamSettings::new(frame)).unwrap());
    for (a, w) in series.acc_m_s2.iter().zip(&series.gyr_rad_s) {
        s.push(a.0.map(|x| x as f32), w.0.map(|x| x as f32));
    }
    let rest = *s.rest().expect("a rest");
    let fs = series.sample_rate_hz;
    assert!(!rest.provisional);
    assert_eq!((rest.start as f64 / fs, rest.end as f64 / fs), batch.rest_s);
    // K_A: the batch averages ten overlapping windows, the stream the
    // 0.1 s still-test windows — the same samples, so the mean direction
    // agrees to the noise of a window mean (0.02/√40/9.8 ≈ 3e-4 rad) and
    // the scale to its square; f32 sums add ~1e-6.
    let d = rest
        .calibration
        .k_a
        .frobenius_distance(&batch.calibration.k_a);
    assert!(d < 1e-3, "K_A differs by {d}");
    // The bias is the mean over the same samples (f32 window sums).
    let db = (rest.calibration.gyro_bias_rad_s - batch.calibration.gyro_bias_rad_s).norm();
    assert!(db < 1e-6, "bias differs by {db}");
    // K_A levels the rest: the calibrated mean reads 1 g up.
    let up = rest.mean_acc_m_s2;
    assert!((up - Vec3::Z * 9.80665).norm() < 1e-3, "{up:?}");
}
