//! What the simulated sensor integrates back to: the truth's position and
//! orientation from its own accelerometer and gyroscope (shared by
//! sim_strapdown.rs and sim_strike.rs); and the aligned simulated
//! recording with given sensor matrices (gait_acc_offset_gyro_scale.rs,
//! sim_length_sd.rs).

// Each test binary uses only some of these helpers.
#![allow(dead_code)]

use siana_core::math::{Mat3, Quat, Vec3};
use siana_core::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};
use siana_lab::sim::{simulate, Mounting, SensorErrors, SimulatedRecording, SimulationSettings};

/// 12 strides at `speed_m_s` (seed 3, the mounting aligned) from a sensor
/// whose only errors are the accelerometer's matrix `acc` and the
/// gyroscope's `gyro` (no accelerometer offset).
pub fn aligned_recording(speed_m_s: f64, acc: Mat3, gyro: Mat3) -> ImuSeries {
    let mut errors = SensorErrors::default();
    errors.accelerometer.matrix = acc;
    errors.gyroscope.matrix = gyro;
    errors.accelerometer.bias = Vec3::ZERO;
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

/// Max |position error| of trapezoidal double integration of
/// `q f_L q* − g` from the true initial state (standing: zero velocity).
pub fn strapdown_error_m(rec: &SimulatedRecording) -> f64 {
    let tr = &rec.truth.trajectory;
    assert_eq!(tr.time_s.len(), rec.series.len(), "full-rate trajectory");
    let dt = 1.0 / rec.series.sample_rate_hz;
    let g = Vec3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2);
    let a: Vec<Vec3> = rec
        .series
        .acc_m_s2
        .iter()
        .zip(&tr.orientation)
        .map(|(f, q)| Quat(*q).rotate(*f) - g)
        .collect();
    let (mut v, mut p, mut worst) = (Vec3::ZERO, Vec3(tr.position_m[0]), 0.0_f64);
    for n in 1..a.len() {
        let v_next = v + (a[n - 1] + a[n]) * (0.5 * dt);
        p += (v + v_next) * (0.5 * dt);
        v = v_next;
        worst = worst.max((p - Vec3(tr.position_m[n])).norm());
    }
    worst
}

/// Max angle (rad) between the true orientation and the gyro integrated
/// with the midpoint rate, `q ← q ⊗ exp(½ ω̄ dt)`, from the true start.
pub fn gyro_error_rad(rec: &SimulatedRecording) -> f64 {
    let tr = &rec.truth.trajectory;
    let dt = 1.0 / rec.series.sample_rate_hz;
    let w = &rec.series.gyr_rad_s;
    let (mut q, mut worst) = (Quat(tr.orientation[0]), 0.0_f64);
    for n in 1..w.len() {
        let mid = (w[n - 1] + w[n]) * 0.5;
        q = q
            .mul(Quat::from_axis_angle(mid, mid.norm() * dt))
            .normalized();
        worst = worst.max(Quat(tr.orientation[n]).conjugate().mul(q).angle_rad());
    }
    worst
}
