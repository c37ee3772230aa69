//! The gyroscope's matrix K_ω from the turns between static poses
//! (Tedaldi, Pretto and Menegatti 2014, §IV-B): a multi-pose recording's
//! accelerometer, once calibrated ([`super::multipose`]), gives gravity's
//! direction u_k in each pose k; integrating the calibrated rates
//! `ω = K_ω (ω_raw − b)` from pose k to pose k + 1 must turn u_k onto
//! u_{k+1}. K_ω (nine parameters: the gyro's scale, its misalignment and
//! its rotation to the accelerometer's axes) is fitted by
//! Levenberg–Marquardt on the residuals `R_kᵀ u_k − u_{k+1}` of every turn,
//! with central-difference derivatives (each residual is an integral over
//! the turn's samples: no closed-form Jacobian worth writing).
//!
//! Why: static poses see no rotation, so the accelerometer's frame and the
//! gyroscope's may differ by one the accelerometer model cannot remove; on
//! the PyShoe trials a 0.5° rotation of the accelerometer alone moves the
//! distance by up to 0.44 % (siana-lab tests/pyshoe_multipose.rs). Each
//! turn constrains two of the nine parameters (a rotation about gravity
//! leaves u unchanged), so 5 turns are the least; the fit is accepted when
//! every entry of K_ω is known to the multi-pose settings'
//! `max_parameter_error` for a gravity direction known to `pose_error_mg`
//! / 1 g (rad), as the accelerometer's is; otherwise K_ω stays the
//! identity and the fit says so. Of the fitted K_ω only the diagonal (the
//! gyro's scale) is applied ([`super::multipose::SensorModel::gyro_scale`]
//! says why); the whole matrix is reported.

use alloc::vec::Vec;

use super::least_squares::{dilution, normal_equations, solve};
use super::poses::{AccelerometerModel, MultiposeSettings, Pose};
use crate::math::{Mat3, Quat, Vec3};
use crate::sensor::ImuSeries;

/// Fewest turns (pose-to-pose) for K_ω: nine parameters, two per turn.
pub const MIN_TURNS: usize = 5;

/// The fitted K_ω, its worst standard error and the RMS turn residual
/// (rad) before (K_ω = I) and after.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroFit {
    pub k_omega: Mat3,
    pub worst_parameter_error: f64,
    pub rms_before_rad: f64,
    pub rms_after_rad: f64,
    pub iterations: usize,
}

/// One turn: gravity's directions before and after, and the raw rates
/// between (bias removed).
struct Turn<'a> {
    from: Vec3,
    to: Vec3,
    rates: &'a [Vec3],
    bias: Vec3,
}

fn k_of(p: &[f64; 9]) -> Mat3 {
    Mat3(core::array::from_fn(|i| {
        core::array::from_fn(|j| p[3 * i + j])
    }))
}

/// Gravity's direction at the end of the turn, seen in the sensor's
/// axes: a world-fixed vector turns by the body's rotation's inverse.
fn predicted(turn: &Turn<'_>, k: &Mat3, dt: f64) -> Vec3 {
    let mut q = Quat::IDENTITY;
    for &w in turn.rates {
        let w = k.mul_vec(w - turn.bias);
        let angle = w.norm() * dt;
        if angle > 0.0 {
            q = q.mul(Quat::from_axis_angle(w, angle)).normalized();
        }
    }
    q.conjugate().rotate(turn.from)
}

fn residuals(turns: &[Turn<'_>], p: &[f64; 9], dt: f64) -> Vec<f64> {
    let k = k_of(p);
    turns
        .iter()
        .flat_map(|t| (predicted(t, &k, dt) - t.to).0)
        .collect()
}

fn cost(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

fn rms(r: &[f64], turns: usize) -> f64 {
    libm::sqrt(cost(r) / turns.max(1) as f64)
}

/// Central-difference Jacobian rows (one per residual).
fn jacobian(turns: &[Turn<'_>], p: &[f64; 9], dt: f64) -> Vec<[f64; 9]> {
    let h = 1e-6;
    let mut rows = alloc::vec![[0.0; 9]; 3 * turns.len()];
    for j in 0..9 {
        let (mut a, mut b) = (*p, *p);
        a[j] += h;
        b[j] -= h;
        let (ra, rb) = (residuals(turns, &a, dt), residuals(turns, &b, dt));
        for (row, (x, y)) in rows.iter_mut().zip(ra.iter().zip(&rb)) {
            row[j] = (x - y) / (2.0 * h);
        }
    }
    rows
}

/// Fits K_ω on the turns between `poses` of `series` (module docs), the
/// accelerometer calibrated by `acc` and the gyro offset `bias` removed.
/// `None` when there are too few turns or they do not determine K_ω.
pub fn fit_gyroscope(
    series: &ImuSeries,
    poses: &[Pose],
    acc: &AccelerometerModel,
    bias: Vec3,
    settings: &MultiposeSettings,
) -> Option<GyroFit> {
    let turns: Vec<Turn<'_>> = poses
        .windows(2)
        .filter_map(|w| {
            let from = acc.apply(w[0].acc_mean_m_s2).normalized()?;
            let to = acc.apply(w[1].acc_mean_m_s2).normalized()?;
            let rates = series.gyr_rad_s.get(w[0].end..w[1].start)?;
            Some(Turn {
                from,
                to,
                rates,
                bias,
            })
        })
        .collect();
    if turns.len() < MIN_TURNS {
        return None;
    }
    let dt = series.dt_s();
    let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let mut p = identity;
    let mut r = residuals(&turns, &p, dt);
    let rms_before_rad = rms(&r, turns.len());
    let mut c = cost(&r);
    let mut lambda = 1e-3;
    let mut steps = 0;
    while steps < settings.max_iterations {
        steps += 1;
        let jac = jacobian(&turns, &p, dt);
        let (jtj, jtr) = normal_equations(&r, &jac);
        let mut a = jtj;
        for (i, row) in a.iter_mut().enumerate() {
            row[i] = jtj[i][i] * (1.0 + lambda) + 1e-15;
        }
        let Some(delta) = solve(a, jtr.map(|x| -x)) else {
            break;
        };
        let trial: [f64; 9] = core::array::from_fn(|i| p[i] + delta[i]);
        let tr = residuals(&turns, &trial, dt);
        let tc = cost(&tr);
        if tc.is_finite() && tc <= c {
            let done =
                c - tc <= 1e-12 * c.max(1e-30) || delta.iter().all(|&d| libm::fabs(d) < 1e-10);
            (p, r, c) = (trial, tr, tc);
            lambda = (lambda * 0.1).max(1e-12);
            if done {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e12 {
                break;
            }
        }
    }
    let (jtj, _) = normal_equations(&r, &jacobian(&turns, &p, dt));
    let error = settings.pose_error_mg / 1000.0;
    let worst = dilution(&jtj, &[true; 9])?
        .iter()
        .fold(0.0f64, |m, &d| m.max(d * error));
    let k_omega = k_of(&p);
    (worst <= settings.max_parameter_error && k_omega.is_finite() && k_omega.determinant() > 0.0)
        .then_some(GyroFit {
            k_omega,
            worst_parameter_error: worst,
            rms_before_rad,
            rms_after_rad: rms(&r, turns.len()),
            iterations: steps,
        })
}
