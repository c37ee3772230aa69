//! The gyro offset across gravity from the velocity closure of the gait's
//! strides, no level-foot assumption (issue 18, item 2).
//!
//! Between two consecutive mid-stances the velocity is zero at both ends,
//! so the specific force, turned by the gyro into one fixed frame (the
//! first mid-stance's, `Q(t)`), integrates over each stride `k` of
//! duration `T_k` to gravity alone: `∫ Q(t) f(t) dt = T_k G`, the same `G`
//! (the fixed frame's gravity) for every stride, whatever attitude the
//! foot has at each mid-stance. A gyro offset turns `Q` away from the
//! truth by about `b t` and each stride's integral with it; the fit is the
//! `b` that makes the strides agree: Levenberg–Marquardt on the residuals
//! `∫_k Q f dt − T_k G` (m/s: the velocity each stride fails to close by,
//! the error at its ends, which does not grow with the stride's length),
//! with `G` their least-squares value for each `b` (it enters linearly:
//! `G = Σ T_k ∫_k / Σ T_k²`). The frame runs on through a stride left out
//! (its ends not both at rest) or a pause: only the gyro's rotation over
//! it is needed. (Restarting the frame and `G` there instead read the
//! 2017-11-27 jogs' strides 4.3 / −2.6 cm RMSE / bias without their rest,
//! against 4.0 / −2.3 cm running on; the report's "No rest" section.)
//!
//! Only the two components across the mid-stances' gravity are fitted; the
//! one along it (a turn about the vertical, which leaves gravity where it
//! is) is the caller's. Fitting it too left a flat valley: on PyShoe
//! 2017-11-27-11-11-53 with its rest cut off the fit walked to 0.4 rad/s
//! (against 0.003 at its rest) for a 40 % lower cost, and on 2017-12-15
//! trials it had not converged after 20 iterations.
//!
//! The tilt closure it refines (`gait.rs`, "level at mid-stance": the net
//! rotation between mid-stances brings gravity back) needs the foot's
//! attitude to be the same at every mid-stance; a jogging foot's is not.
//! On the bundled jog with its rests cut off (PyShoe 2017-11-27-11-14-03,
//! 1.9–11.5 s) the tilt closure read 0.094 rad/s of offset against its
//! rest's 0.003, this fit 0.026 (most of it the component along gravity,
//! the stances' mean rate). Its residual there is 0.13 m/s RMS a stride,
//! the speed of a rolling foot's sensor at mid-stance (0.1 m lever arm ×
//! 0.3–0.8 rad/s); a gyro gain and misalignment matrix fitted as well
//! (9 more unknowns) lowered it to 0.08 m/s with a 10 % gain on one axis,
//! no sensor's, and a shorter distance: not fitted.

use alloc::vec::Vec;

use crate::math::{Quat, Vec3};
use core::ops::Index;

/// Fewest strides the fit needs (as the tilt closure, `gait::MIN_STANCES`).
pub const MIN_STRIDES: usize = 3;

/// What the closure fit found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosureFit {
    /// Gyro offset, rad/s (along gravity the start's).
    pub bias_rad_s: Vec3,
    /// RMS over the strides of `|∫_k Q f dt − T_k G|`, m/s.
    pub rms_m_s: f64,
    /// Strides fitted.
    pub strides: usize,
    /// Levenberg–Marquardt iterations to convergence.
    pub iterations: usize,
}

/// Levenberg–Marquardt iterations at most (3–4 sufficed on the PyShoe
/// trials with their rests cut off).
const MAX_ITERATIONS: usize = 20;
/// Converged when no component of the step exceeds this, rad/s: over a
/// 1 s stride 10 µrad of tilt, 0.1 mm/s of velocity.
const STEP_RAD_S: f64 = 1e-5;

/// `∫ₐᶻ h(t, R(t)) dt` over samples `a..=z` for `M` vector functions `h`,
/// with `R(t)` the rotation from the frame at `a` (the gyro `gyr` less
/// `bias` integrated from the identity): the same second-order scheme as
/// the trajectory (`strides::eskf`: the rotation by the mean of two
/// consecutive rates, the trapezoid on `h`). A first-order one (the
/// rectangle rule on the rate and on `h`) lags the attitude by half a
/// sample: at 100 Hz its error over a walking stride's 1.5 rad of pitch,
/// which is consistent from stride to stride, passed for an accelerometer
/// offset of 2.6 m/s² on an ideal simulated sensor (`siana simulate
/// --speed 1.2 --seed 2 --rate 100 --no-impacts --ideal`).
pub(crate) fn rotated_integrals<const M: usize, G: Index<usize, Output = Vec3> + ?Sized>(
    gyr: &G,
    bias: Vec3,
    a: usize,
    z: usize,
    dt: f64,
    mut h: impl FnMut(usize, Quat) -> [Vec3; M],
) -> [Vec3; M] {
    let mut q = Quat::IDENTITY;
    let mut last = h(a, q);
    let mut sum = [Vec3::ZERO; M];
    for k in a..z {
        q = turned(q, (gyr[k] + gyr[k + 1]) * 0.5 - bias, dt);
        let next = h(k + 1, q);
        for j in 0..M {
            sum[j] += (last[j] + next[j]) * (0.5 * dt);
        }
        last = next;
    }
    sum
}

/// One step of [`rotated_integrals`]' scheme: the attitude `q` turned by
/// the rate `w` (the mean of the step's two samples, less the offset) for
/// `dt` (`q ⊗ exp(½ w dt)`, normalised); `q` itself for a zero rate.
/// Inlined into the loops (issue 21: a call of its own, its quaternions
/// passed through memory, on every sample the gait fits integrate).
#[inline(always)]
pub(crate) fn turned(q: Quat, w: Vec3, dt: f64) -> Quat {
    let angle = w.norm() * dt;
    match angle > 0.0 {
        true => q.mul(Quat::from_axis_angle(w * (1.0 / w.norm()), angle)).normalized(),
        false => q,
    }
}

/// One stride from mid-stance `a` to `b`, the gyro less `bias`: its
/// specific force integrated in the frame at `a` and the net rotation
/// (frame at `z` to frame at `a`), by `rotated_integrals`, the trajectory's second-order scheme.
pub fn stride_integral<G: Index<usize, Output = Vec3> + ?Sized>(
    acc: &[Vec3],
    gyr: &G,
    bias: Vec3,
    a: usize,
    z: usize,
    dt: f64,
) -> (Vec3, Quat) {
    // The rotation at `z` is the one `rotated_integrals` hands the
    // integrand last.
    let mut end = Quat::IDENTITY;
    let [sum] = rotated_integrals(gyr, bias, a, z, dt, |k, q| {
        end = q;
        [q.rotate(acc[k])]
    });
    (sum, end)
}

/// The residuals (3 a stride, m/s) for `bias`: every stride's integral in
/// the frame of the first one's start, less `T_k G`.
fn residuals<G: Index<usize, Output = Vec3> + ?Sized>(
    acc: &[Vec3],
    gyr: &G,
    bias: Vec3,
    pairs: &[(usize, usize)],
    dt: f64,
) -> Vec<f64> {
    let mut strides: Vec<(Vec3, f64)> = Vec::with_capacity(pairs.len());
    let mut q = Quat::IDENTITY;
    let mut prev_end: Option<usize> = None;
    for &(a, z) in pairs {
        // Through a stride left out or a pause: its rotation only.
        if let Some(e) = prev_end.filter(|&e| e < a) {
            let (_, r) = stride_integral(acc, gyr, bias, e, a, dt);
            q = q.mul(r).normalized();
        }
        let (m, r) = stride_integral(acc, gyr, bias, a, z, dt);
        strides.push((q.rotate(m), (z - a) as f64 * dt));
        q = q.mul(r).normalized();
        prev_end = Some(z);
    }
    let (num, den) = strides
        .iter()
        .fold((Vec3::ZERO, 0.0), |(n, d), &(m, t)| (n + m * t, d + t * t));
    let g = num * (1.0 / den);
    strides
        .iter()
        .flat_map(|&(m, t)| (m - g * t).0)
        .collect()
}

/// Fits the gyro offset across `g_hat` (the mid-stances' gravity, sensor
/// axes) to the velocity closure of the strides between the mid-stance
/// pairs `pairs` (in order, none overlapping the next; module docs) from `bias` (whose component along
/// `g_hat` is kept), on `gyr` (the gyro with its clipped peaks restored).
/// `None` with fewer than [`MIN_STRIDES`] strides, or a fit that does not
/// converge to finite values in `MAX_ITERATIONS`.
pub fn fit_closure<G: Index<usize, Output = Vec3> + ?Sized>(
    acc: &[Vec3],
    gyr: &G,
    pairs: &[(usize, usize)],
    dt: f64,
    bias: Vec3,
    g_hat: Vec3,
) -> Option<ClosureFit> {
    let g_hat = g_hat.normalized()?;
    let t = if g_hat.x().abs() < 0.9 {
        Vec3::new(1.0, 0.0, 0.0)
    } else {
        Vec3::Y
    };
    let e1 = (t - g_hat * t.dot(g_hat)).normalized()?;
    let basis = [e1, g_hat.cross(e1)];
    let mut b = bias;
    let strides = pairs.len();
    if strides < MIN_STRIDES || pairs.windows(2).any(|p| p[1].0 < p[0].1) {
        return None;
    }
    let mut r0 = residuals(acc, gyr, b, pairs, dt);
    // Finite-difference step, rad/s: 0.06°/s, far below any offset that
    // matters and far above f64 rounding of the integrals.
    const DELTA: f64 = 1e-4;
    let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
    let mut c0 = cost(&r0);
    // Levenberg–Marquardt: the Gauss–Newton step, damped by λ on the
    // diagonal while it does not lower the cost.
    let mut lambda = 1e-3;
    let mut converged = false;
    let mut iterations = 0;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let jac: [Vec<f64>; 2] = core::array::from_fn(|j| {
            let bd = b + basis[j] * DELTA;
            residuals(acc, gyr, bd, pairs, dt)
                .iter()
                .zip(&r0)
                .map(|(r, r0)| (r - r0) / DELTA)
                .collect()
        });
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(x, y)| x * y).sum::<f64>();
        let a: [[f64; 2]; 2] =
            core::array::from_fn(|i| core::array::from_fn(|j| dot(&jac[i], &jac[j])));
        let g: [f64; 2] = core::array::from_fn(|i| -dot(&jac[i], &r0));
        let step = loop {
            let (a11, a22) = (a[0][0] * (1.0 + lambda), a[1][1] * (1.0 + lambda));
            let det = a11 * a22 - a[0][1] * a[1][0];
            if !(det.is_finite() && det > 0.0) {
                return None;
            }
            let step = [
                (a22 * g[0] - a[0][1] * g[1]) / det,
                (a11 * g[1] - a[1][0] * g[0]) / det,
            ];
            let db = basis[0] * step[0] + basis[1] * step[1];
            let r = residuals(acc, gyr, b + db, pairs, dt);
            let c = cost(&r);
            if c <= c0 {
                b += db;
                (r0, c0) = (r, c);
                lambda = (lambda * 0.1).max(1e-9);
                break Some(step);
            }
            lambda *= 10.0;
            if lambda > 1e6 {
                break None;
            }
        };
        // No step lowers the cost: at the minimum (to rounding).
        let Some(step) = step else {
            converged = true;
            break;
        };
        if step.iter().all(|s| s.abs() < STEP_RAD_S) {
            converged = true;
            break;
        }
    }
    let rms_m_s = libm::sqrt(r0.iter().map(|x| x * x).sum::<f64>() / strides as f64);
    (converged && b.norm().is_finite() && rms_m_s.is_finite()).then_some(ClosureFit {
        bias_rad_s: b,
        rms_m_s,
        strides,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::STANDARD_GRAVITY_M_S2;

    /// A foot that rolls, pitches and yaws in every stride without its
    /// rotations cancelling (its attitude differs at every mid-stance, as a
    /// jogging foot's does) and moves 1.5 m a stride with zero velocity at
    /// the mid-stances, sampled at 200 Hz with a gyro offset: the fit finds
    /// the offset, from a start 0.11 rad/s off.
    #[test]
    fn the_offset_is_found_whatever_the_foot_does_at_mid_stance() {
        let fs = 200.0;
        let dt = 1.0 / fs;
        let t_stride = 0.8;
        let per = (t_stride * fs) as usize;
        let strides = 8;
        let n = per * strides + 1;
        let bias = Vec3::new(0.02, -0.035, 0.01);
        let tau = core::f64::consts::TAU;
        let rate = |t: f64| {
            let p = tau * t / t_stride;
            Vec3::new(0.6 * libm::sin(p), 6.0 * libm::sin(p) + 0.05, 0.8 * libm::sin(2.0 * p))
        };
        // The world acceleration: x(t) = L (t/T − sin(2πt/T)/2π) a stride,
        // z(t) = h (1 − cos(2πt/T))/2.
        let (l, h) = (1.5, 0.12);
        let acc_world = |t: f64| {
            let p = tau * t / t_stride;
            let w = tau / t_stride;
            Vec3::new(
                l / t_stride * w * libm::sin(p) * 1.0,
                0.0,
                h / 2.0 * w * w * libm::cos(p) + STANDARD_GRAVITY_M_S2,
            )
        };
        // The attitude from the rate, 20 substeps a sample.
        let mut q = Quat::IDENTITY;
        let (mut acc, mut gyr) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let t = i as f64 * dt;
            acc.push(q.conjugate().rotate(acc_world(t)));
            gyr.push(rate(t) + bias);
            for s in 0..20 {
                let w = rate(t + (s as f64 + 0.5) * dt / 20.0);
                q = q
                    .mul(Quat::from_axis_angle(w * (1.0 / w.norm()), w.norm() * dt / 20.0))
                    .normalized();
            }
        }
        let pairs: Vec<(usize, usize)> = (0..strides).map(|k| (k * per, (k + 1) * per)).collect();
        let fit = fit_closure(&acc, &gyr, &pairs, dt, bias + Vec3::new(0.1, 0.05, 0.0), Vec3::Z).unwrap();
        let err = (fit.bias_rad_s - bias).norm();
        // The integration scheme's own error at 200 Hz over 6 rad/s swings
        // (second order) and the substepped truth differ by far less.
        assert!(err < 1e-3, "{err} {:?} after {} iterations, rms {} m/s", fit.bias_rad_s, fit.iterations, fit.rms_m_s);
        assert!(fit.rms_m_s < 0.01, "{}", fit.rms_m_s);
    }
}
