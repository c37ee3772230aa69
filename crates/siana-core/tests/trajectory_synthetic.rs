//! The Kalman foot trajectory on a hand-computable synthetic foot.
//!
//! The foot rests 2 s, then takes strides of known length L and height H:
//! a still stance of 0.4 s, then a 0.6 s swing along +Y with
//!
//! ```text
//! y(τ) = L (τ − sin(2πτ)/2π)        τ = t / T_swing ∈ [0, 1]
//! z(τ) = 64 H τ³ (1 − τ)³           (max H at τ = ½)
//! θ(τ) = Θ sin²(πτ)                 pitch about the ankle axis X
//! ```
//!
//! all with zero velocity and acceleration at both ends of the swing. The
//! IMU reads `ω_L = (θ̇, 0, 0)` and `a_L = R(θ)ᵀ (p̈ + g ẑ)`. So each stride
//! is exactly L long and H high, and the foot is exactly still in stance.

use siana_core::math::{Quat, Vec3};
use siana_core::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};
use siana_core::strides::eskf::driver::estimate;
use siana_core::strides::eskf::KalmanSettings;
use siana_core::strides::readout::stride_motion;
use siana_core::strides::StrideSegment;

const FS: f64 = 200.0;
const REST_S: f64 = 2.0;
const STANCE_S: f64 = 0.4;
const SWING_S: f64 = 0.6;
const LENGTH_M: f64 = 1.2;
const HEIGHT_M: f64 = 0.1;
const PITCH_RAD: f64 = 0.5;
const STRIDES: usize = 6;

/// The synthetic recording and the sample of each landing (swing end).
fn synthetic_walk() -> (ImuSeries, Vec<usize>) {
    use core::f64::consts::PI;
    let g = STANDARD_GRAVITY_M_S2;
    let (mut acc, mut gyr, mut landings) = (Vec::new(), Vec::new(), Vec::new());
    let rest = Vec3::Z * g;
    let push_still = |acc: &mut Vec<Vec3>, gyr: &mut Vec<Vec3>, seconds: f64| {
        for _ in 0..(seconds * FS) as usize {
            acc.push(rest);
            gyr.push(Vec3::ZERO);
        }
    };
    push_still(&mut acc, &mut gyr, REST_S);
    let t_sw = SWING_S;
    let swing_samples = (SWING_S * FS) as usize;
    for _ in 0..STRIDES {
        for k in 0..swing_samples {
            let tau = k as f64 / swing_samples as f64;
            let y_dd = 2.0 * PI * LENGTH_M / (t_sw * t_sw) * libm::sin(2.0 * PI * tau);
            let u = tau - tau * tau;
            let z_dd = 64.0 * HEIGHT_M * (6.0 * u * (1.0 - 2.0 * tau).powi(2) - 6.0 * u * u)
                / (t_sw * t_sw);
            let theta = PITCH_RAD * libm::sin(PI * tau).powi(2);
            let theta_d = PITCH_RAD * PI * libm::sin(2.0 * PI * tau) / t_sw;
            let q = Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), theta);
            let specific_global = Vec3::new(0.0, y_dd, z_dd + g);
            acc.push(q.conjugate().rotate(specific_global));
            gyr.push(Vec3::new(theta_d, 0.0, 0.0));
        }
        landings.push(acc.len());
        push_still(&mut acc, &mut gyr, STANCE_S);
    }
    push_still(&mut acc, &mut gyr, 1.0);
    let series = ImuSeries {
        sample_rate_hz: FS,
        acc_m_s2: acc,
        gyr_rad_s: gyr,
    };
    (series, landings)
}

/// Strides between consecutive landings (the first from the rest's end).
fn segments(landings: &[usize]) -> Vec<StrideSegment> {
    let first = (REST_S * FS) as usize - 40;
    core::iter::once(first)
        .chain(landings.iter().copied())
        .collect::<Vec<_>>()
        .windows(2)
        .map(|w| StrideSegment {
            start: w[0],
            end: w[1],
            toe_off: None,
            left_contact: None,
        })
        .collect()
}

#[test]
fn known_strides_come_out_with_their_length_and_height() {
    let (series, landings) = synthetic_walk();
    let rest_end = (REST_S * FS) as usize;
    let traj = estimate(&series, 0..rest_end, &KalmanSettings::default()).unwrap();
    // One stance per stride plus the initial rest, centred on the still
    // intervals by construction (± 2 samples: the swing's first and last
    // samples barely move and may count as still).
    assert_eq!(traj.stances.len(), STRIDES + 1, "{:?}", traj.stances);
    let n = series.len();
    let mut centres = vec![(REST_S * FS) as usize / 2];
    for (j, &l) in landings.iter().enumerate() {
        let end = landings
            .get(j + 1)
            .map_or(n, |&next| next - (SWING_S * FS) as usize);
        centres.push((l + end) / 2);
    }
    for (s, &c) in traj.stances.iter().zip(&centres) {
        assert!(s.instant.abs_diff(c) <= 2, "{s:?} vs centre {c}");
    }
    for (i, seg) in segments(&landings).into_iter().enumerate() {
        let (motion, length) = stride_motion(&traj, &seg);
        // Error budget: the trapezoidal strapdown's truncation at 200 Hz
        // (attitude error ≈ (θ̇Δt)²/12 per step with θ̇ ≤ 2.6 rad/s, i.e.
        // < 1e-5 rad per stride, ≈ 0.1 mm of position) and the zero-velocity
        // updates on the swing's first and last samples, where the foot
        // moves < 3 mm/s for ≈ 5 ms. Both are far below 2 mm.
        assert!((length - LENGTH_M).abs() < 2e-3, "{seg:?}: length {length}");
        assert!(
            (motion.max_height_m - HEIGHT_M).abs() < 2e-3,
            "{seg:?}: height {}",
            motion.max_height_m
        );
        // Mean forward velocity between mid-stances: L over the time
        // between the two centres (to 2 samples of 1 s: 1 %).
        let mean_speed = LENGTH_M * FS / (centres[i + 1] - centres[i]) as f64;
        assert!(
            (motion.forward_speed_m_s - mean_speed).abs() < 0.01 * mean_speed,
            "{seg:?}: {}",
            motion.forward_speed_m_s
        );
    }
    // The whole walk: STRIDES × L along +Y (heading is yaw 0 at rest).
    let end = traj.position_m.last().unwrap();
    assert!(
        (end.y() - STRIDES as f64 * LENGTH_M).abs() < 1e-2,
        "{end:?}"
    );
    assert!(end.x().abs() < 1e-2 && end.z().abs() < 1e-2, "{end:?}");
}

#[test]
fn the_trajectory_is_deterministic() {
    let (series, _) = synthetic_walk();
    let settings = KalmanSettings::default();
    let a = estimate(&series, 0..400, &settings).unwrap();
    let b = estimate(&series, 0..400, &settings).unwrap();
    assert_eq!(a, b);
}

#[test]
fn without_zero_velocity_updates_the_same_walk_drifts() {
    // Honest check that the updates do the work: a residual gyroscope bias
    // of 0.01 rad/s on the two tilt axes (0.6 °/s, a consumer MEMS part's
    // turn-on bias) tilts the attitude by 0.01 rad per second; without
    // updates gravity leaks in as ≈ g·0.01·t m/s², metres after the 10 s
    // walk. With them the tilt is re-estimated at every stance, leaving
    // ≈ 0.006 rad per swing: ≈ g·0.006·0.6²/6 ≈ 4 mm per stride.
    let (mut series, landings) = synthetic_walk();
    series
        .gyr_rad_s
        .iter_mut()
        .for_each(|w| *w += Vec3::new(0.01, 0.01, 0.0));
    let rest_end = (REST_S * FS) as usize;
    let with = estimate(&series, 0..rest_end, &KalmanSettings::default()).unwrap();
    let mut off = KalmanSettings::default();
    off.stance.still_gyro_rad_s = 1e-9;
    off.stance.stance_gyro_rad_s = 1e-9;
    let without = estimate(&series, 0..rest_end, &off).unwrap();
    assert!(without.zero_velocity.iter().all(|&z| !z));
    let seg = *segments(&landings).last().unwrap();
    let (_, l_with) = stride_motion(&with, &seg);
    let (_, l_without) = stride_motion(&without, &seg);
    assert!((l_with - LENGTH_M).abs() < 0.01, "with updates: {l_with}");
    assert!((l_without - LENGTH_M).abs() > 0.1, "without: {l_without}");
}
