//! Properties of the error-state Kalman filter: the covariance stays a
//! covariance, and degenerate input does not break the trajectory.

use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use siana_core::math::{Quat, Vec3};
use siana_core::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};
use siana_core::strides::eskf::driver::estimate;
use siana_core::strides::eskf::{KalmanSettings, ZuptKalman, N};
use siana_core::strides::linalg::cholesky;

/// Uniform in [-1, 1).
fn unit(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

fn random_vec(rng: &mut Xoshiro256PlusPlus, scale: f64) -> Vec3 {
    Vec3::new(unit(rng) * scale, unit(rng) * scale, unit(rng) * scale)
}

#[test]
fn covariance_stays_symmetric_positive_definite() {
    // Foot-like random motion: ±6 g and ±10 rad/s, a zero-velocity update
    // on one sample in three with σ from 1 mm/s (near the floor that makes
    // the update almost exact and the Joseph form matter) to 0.3 m/s.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let settings = KalmanSettings::default();
    let g = Vec3::Z * STANDARD_GRAVITY_M_S2;
    let mut kf = ZuptKalman::new(&settings, 200.0, Quat::IDENTITY, g, Vec3::ZERO).unwrap();
    for step in 0..20_000 {
        let acc = g + random_vec(&mut rng, 60.0);
        let gyr = random_vec(&mut rng, 10.0);
        kf.propagate(acc, gyr);
        if step % 3 == 0 {
            let sigma = 0.001 + 0.3 * (unit(&mut rng) + 1.0) / 2.0;
            kf.zero_velocity(sigma);
        }
        let p = kf.covariance();
        let scale = (0..N).map(|i| p[i][i]).fold(0.0, f64::max);
        for (i, row) in p.iter().enumerate() {
            assert!(row[i] > 0.0, "step {step}: P[{i}][{i}] = {}", row[i]);
            for (j, &pij) in row.iter().enumerate() {
                // Exactly symmetric: every step ends with (P + Pᵀ)/2.
                assert_eq!(pij, p[j][i], "step {step}: asymmetric at {i},{j}");
                assert!(pij.is_finite());
            }
        }
        // Positive definite: the Cholesky factorisation exists. Checked on
        // P scaled to unit largest variance so the test does not hinge on
        // the absolute size of the unobservable position variance.
        let mut scaled = *p;
        scaled.iter_mut().flatten().for_each(|x| *x /= scale);
        assert!(cholesky(&scaled).is_some(), "step {step}: P not PD");
        assert!((kf.orientation.norm() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn a_zero_velocity_update_shrinks_the_velocity_variance() {
    // After 1 s of free propagation, one update with σ = 1 cm/s leaves the
    // velocity variance at most σ² per axis: the posterior of a direct
    // measurement is never less certain than the measurement itself.
    let g = Vec3::Z * STANDARD_GRAVITY_M_S2;
    let settings = KalmanSettings::default();
    let mut kf = ZuptKalman::new(&settings, 100.0, Quat::IDENTITY, g, Vec3::ZERO).unwrap();
    for _ in 0..100 {
        kf.propagate(g, Vec3::ZERO);
    }
    let before = kf.covariance()[3][3];
    kf.zero_velocity(0.01);
    let after = kf.covariance()[3][3];
    assert!(before > 1e-4, "{before}");
    assert!(after < 1e-4 && after < before, "{before} → {after}");
}

#[test]
fn empty_short_and_constant_recordings_do_not_break_it() {
    let settings = KalmanSettings::default();
    for n in [0, 1, 2, 5, 4000] {
        let series = ImuSeries {
            sample_rate_hz: 200.0,
            acc_m_s2: vec![Vec3::Z * STANDARD_GRAVITY_M_S2; n],
            gyr_rad_s: vec![Vec3::ZERO; n],
        };
        let traj = estimate(&series, 0..n / 2, &settings).unwrap();
        assert_eq!(traj.position_m.len(), n);
        // At rest the foot stays at the origin.
        assert!(traj.position_m.iter().all(|p| p.norm() < 1e-9));
        assert!(traj.zero_velocity.iter().all(|&z| z));
    }
    // A rest index past the end is clamped, not a panic.
    let series = ImuSeries {
        sample_rate_hz: 200.0,
        acc_m_s2: vec![Vec3::Z * STANDARD_GRAVITY_M_S2; 10],
        gyr_rad_s: vec![Vec3::ZERO; 10],
    };
    assert!(estimate(&series, 0..1000, &settings).is_ok());
}

#[test]
fn invalid_settings_name_the_parameter() {
    let settings = KalmanSettings {
        acc_noise_m_s2: -1.0,
        ..KalmanSettings::default()
    };
    let err = ZuptKalman::new(&settings, 200.0, Quat::IDENTITY, Vec3::Z, Vec3::ZERO).unwrap_err();
    assert!(err.to_string().contains("kalman.acc_noise_m_s2"), "{err}");
    let mut settings = KalmanSettings::default();
    settings.stance.stance_spread = 0.5;
    let series = ImuSeries {
        sample_rate_hz: 200.0,
        acc_m_s2: vec![Vec3::Z; 10],
        gyr_rad_s: vec![Vec3::ZERO; 10],
    };
    let err = estimate(&series, 0..5, &settings).unwrap_err();
    assert!(err.to_string().contains("stance.stance_spread"), "{err}");
}

#[test]
fn a_foot_rolling_toe_down_moves_its_sensor_forward() {
    // Local frame X right, Y forward, Z up. A toe-down pitch is a negative
    // rate about X; a sensor h above the ground pivot (heel or metatarsal
    // heads) then moves forward at |ω| h, and not sideways or vertically.
    let g = Vec3::Z * STANDARD_GRAVITY_M_S2;
    let settings = KalmanSettings::default();
    let kf = ZuptKalman::new(&settings, 200.0, Quat::IDENTITY, g, Vec3::ZERO).unwrap();
    let v = kf.pivot_velocity(Vec3::new(-2.0, 0.0, 0.0), 0.065);
    assert!((v.y() - 0.13).abs() < 1e-15, "{v:?}");
    assert_eq!((v.x(), v.z()), (0.0, 0.0));
    // A roll about +Y (right side down) moves it to the right (+X)…
    let v = kf.pivot_velocity(Vec3::new(0.0, 1.0, 0.0), 0.1);
    assert!((v.x() - 0.1).abs() < 1e-15 && v.y() == 0.0, "{v:?}");
    // … and a turn about the vertical does not move it (h is on the axis).
    assert_eq!(kf.pivot_velocity(Vec3::Z * 3.0, 0.1), Vec3::ZERO);
}

#[test]
fn a_stance_update_pulls_the_velocity_to_the_expected_one() {
    // After 1 s of propagation at rest, a near-exact
    // update to 0.13 m/s forward leaves the velocity within a few σ of it,
    // and the same update to zero leaves it at zero.
    let g = Vec3::Z * STANDARD_GRAVITY_M_S2;
    let settings = KalmanSettings::default();
    let expected = Vec3::new(0.0, 0.13, 0.0);
    for (target, label) in [(expected, "pivot"), (Vec3::ZERO, "zero")] {
        let mut kf = ZuptKalman::new(&settings, 100.0, Quat::IDENTITY, g, Vec3::ZERO).unwrap();
        for _ in 0..100 {
            kf.propagate(g, Vec3::ZERO);
        }
        kf.stance_velocity(target, 1e-4);
        let e = kf.velocity_m_s - target;
        assert!(e.norm() < 1e-3, "{label}: {:?}", kf.velocity_m_s);
    }
}
