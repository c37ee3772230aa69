//! The part of a stride length's uncertainty that is not white noise: the
//! sensor's scale, cross-axis and bias errors that the in-place
//! calibration cannot observe, carried through the Kalman trajectory as
//! *consider* parameters (a sensitivity analysis of the suboptimal filter:
//! Maybeck 1979, "Stochastic Models, Estimation and Control" vol. 1, §6.8;
//! Brown & Hwang, "Introduction to Random Signals and Applied Kalman
//! Filtering", §7.6, "consider" states).
//!
//! # What the calibration leaves
//!
//! The rest calibration (`calibration::accelerometer`, closed form) scales
//! and turns the accelerometer so that the rest's mean reads exactly `g`
//! along the levelled frame's z: the response to a force along z is then
//! exact, and a bias is indistinguishable from a tilt and a scale at that
//! one pose. What it cannot see — the response to forces along x and y —
//! stays: the accelerometer reads `f + E f_xy + b (1 − f_z / g)` in the
//! levelled body frame, `E` the 3×2 matrix of the x and y columns' errors
//! (per-axis scale relative to z's on the diagonal, cross-axis off it) and
//! `b` the bias (the factor `1 − f_z/g` is the constraint that the rest
//! pose reads true: bias and z-column cancel there). The gyroscope's bias
//! is measured at rest; its scale and cross-axis errors `E_ω` (3×3) are
//! not (its `K_ω` is regularised to the identity: rest data barely
//! determine it, `calibration::gyroscope`). These 18 numbers `β` are
//! constant over a recording and unknown; their spread is the sensor
//! class's ([`SensorErrorClass`]).
//!
//! # How they reach the stride
//!
//! The error state `x = (δv, δθ)` (estimate − truth, global frame; the
//! filter's `F = [[I, −[f]× Δt], [0, I]]`) obeys
//! `x_k = F x_{k−1} + G_k β` with, per step, `δv += Δt R (E f_b,xy + b (1 −
//! f_b,z/g))` and `δθ += R E_ω Δθ_b` (R the body-to-global orientation,
//! `f_b` the body specific force, `Δθ_b` the body rotation increment, both
//! read from the filter's own trajectory); a stance update applies the
//! filter's gain, `x⁺ = x⁻ − K δv⁻`, and the fixed-point increment `w`
//! ([`length_sd`](crate::strides::length_sd)) its own,
//! `w⁺ = w⁻ − Cov⁻(w, δv) S⁻¹ δv⁻`. So the sensitivities `Σ_k = ∂x_k/∂β`
//! (6×18, from the recording's start) and `D = ∂w/∂β` (3×18, per stride)
//! follow the same recursions as the errors, and the length's variance
//! from the sensor is `Σ_p σ_p² (uᵀ D_p)²`, u the stride's horizontal
//! direction. The filter's gains are not changed: this is the
//! uncertainty the estimate has, not a better estimate.

use crate::math::{Quat, Vec3};
use crate::sensor::STANDARD_GRAVITY_M_S2;
use crate::strides::eskf::M;
use crate::strides::linalg::{zeros, Mat};

/// Number of consider parameters: the accelerometer's x and y columns (6),
/// its bias (3), the gyroscope's scale and cross-axis matrix (9).
pub const P: usize = 18;

/// The spread (one standard deviation) of the sensor errors the in-place
/// calibration leaves ([module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorErrorClass {
    /// Accelerometer per-axis scale error, fraction (the x and y scales
    /// relative to the z scale the rest sets: `√2 ×` this).
    pub acc_scale: f64,
    /// Accelerometer cross-axis sensitivity, fraction.
    pub acc_cross_axis: f64,
    /// Accelerometer bias, m/s² per axis.
    pub acc_bias_m_s2: f64,
    /// Gyroscope per-axis scale error, fraction.
    pub gyro_scale: f64,
    /// Gyroscope cross-axis sensitivity (including misalignment), fraction.
    pub gyro_cross_axis: f64,
    /// A scale error common to the accelerometer's x and y axes (relative
    /// to z: MEMS sense in-plane and out-of-plane forces with different
    /// structures), fraction; fully correlated, added to the per-axis part.
    pub acc_scale_common_xy: f64,
    /// A scale error common to the gyroscope's three axes, fraction; fully
    /// correlated, added to the per-axis part.
    pub gyro_scale_common: f64,
}

impl Default for SensorErrorClass {
    /// [`CONSUMER_MEMS`](Self::CONSUMER_MEMS).
    fn default() -> Self {
        Self::CONSUMER_MEMS
    }
}

impl SensorErrorClass {
    /// A consumer 6-axis MEMS IMU, the wearable's class (the ICM-42688 /
    /// LSM6DSO data sheets' typical initial tolerances: accelerometer
    /// scale ±1 %, cross-axis ±0.5 %, zero-g offset ±30 mG; gyroscope
    /// scale ±0.5 %, cross-axis ±0.5 %), each taken as one SD. The
    /// simulator's default sensor is one instance of it (siana-lab
    /// `SensorErrors::default`).
    pub const CONSUMER_MEMS: SensorErrorClass = SensorErrorClass {
        acc_scale: 0.01,
        acc_cross_axis: 0.005,
        acc_bias_m_s2: 0.030 * STANDARD_GRAVITY_M_S2,
        gyro_scale: 0.005,
        gyro_cross_axis: 0.005,
        // The data sheets give per-axis tolerances only.
        acc_scale_common_xy: 0.0,
        gyro_scale_common: 0.0,
    };

    /// No sensor errors beyond white noise (the SD is the filter's alone).
    pub const NONE: SensorErrorClass = SensorErrorClass {
        acc_scale: 0.0,
        acc_cross_axis: 0.0,
        acc_bias_m_s2: 0.0,
        gyro_scale: 0.0,
        gyro_cross_axis: 0.0,
        acc_scale_common_xy: 0.0,
        gyro_scale_common: 0.0,
    };

    /// The variance of each consider parameter, in [`Sensitivity`]'s order:
    /// `E[i][j]` at `2 i + j` (i: x, y, z row; j: x, y column), `b[i]` at
    /// `6 + i`, `E_ω[i][j]` at `9 + 3 i + j`.
    pub fn variances(&self) -> [f64; P] {
        let sq = |x: f64| x * x;
        core::array::from_fn(|p| match p {
            // The x and y scales relative to the z scale the rest fixed.
            0 | 3 => 2.0 * sq(self.acc_scale),
            1 | 2 | 4 | 5 => sq(self.acc_cross_axis),
            6..=8 => sq(self.acc_bias_m_s2),
            9 | 13 | 17 => sq(self.gyro_scale),
            _ => sq(self.gyro_cross_axis),
        })
    }

    /// The variance `dᵀ Cov(β) d` of a quantity with sensitivity `d` to
    /// the parameters (per unit of each): the per-parameter variances plus
    /// the two common-mode scales.
    pub fn variance(&self, d: &[f64; P]) -> f64 {
        let v = self.variances();
        let own: f64 = (0..P).map(|p| v[p] * d[p] * d[p]).sum();
        let acc = self.acc_scale_common_xy * (d[0] + d[3]);
        let gyro = self.gyro_scale_common * (d[9] + d[13] + d[17]);
        own + acc * acc + gyro * gyro
    }

    /// Whether every spread is finite and non-negative.
    pub fn is_valid(&self) -> bool {
        [
            self.acc_scale,
            self.acc_cross_axis,
            self.acc_bias_m_s2,
            self.gyro_scale,
            self.gyro_cross_axis,
            self.acc_scale_common_xy,
            self.gyro_scale_common,
        ]
        .iter()
        .all(|x| x.is_finite() && *x >= 0.0)
    }
}

/// `∂(δv, δθ)/∂β` of the filter at one sample (6×[`P`]).
pub type Sensitivity = Mat<M, P>;

/// The zero sensitivity (at the recording's first sample: the rest pose
/// reads true).
pub fn start() -> Sensitivity {
    zeros()
}

/// One sample of the trajectory as the sensitivity reads it: its
/// orientation (body → global) and its global specific force, m/s².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub orientation: Quat,
    pub force_m_s2: Vec3,
}

/// `−[f]×`'s action on column p of the attitude sensitivity.
fn cross_force(f: Vec3, theta: &[[f64; P]; 3], p: usize) -> [f64; 3] {
    let t = [theta[0][p], theta[1][p], theta[2][p]];
    // −f × t = t × f.
    [
        t[1] * f.z() - t[2] * f.y(),
        t[2] * f.x() - t[0] * f.z(),
        t[0] * f.y() - t[1] * f.x(),
    ]
}

/// The prior sensitivity at sample k from the posterior at k − 1: the
/// first-order change of the filter's own trapezoidal mechanisation
/// (`eskf::ZuptKalman::propagate_clipped`: the rate averaged over the
/// step, the velocity by the mean of the two samples' global forces), not
/// the filter's simplified F. The difference matters: the stance update
/// removes most of a swing's velocity error, and the length keeps the
/// rest, so a 1–2 % error of the propagation (the filter's F against its
/// mechanisation at 6 rad/s and 200 Hz) would be the whole of a gyro
/// error's effect.
///
/// - attitude: `δθ_k = δθ_{k−1} + R_mid E_ω Δθ_b` (Δθ_b the body rotation
///   of the step, R_mid its midpoint orientation);
/// - velocity: `δv_k = δv_{k−1} + ½ Δt Σ_{j ∈ {k−1, k}} (δθ_j × f_j + R_j
///   (E f_b,j,xy + b (1 − f_b,j,z/g)))`.
// Index loops: the matrix products as the equations write them.
#[allow(clippy::needless_range_loop)]
pub fn predict(posterior: &Sensitivity, previous: &Pose, now: &Pose, dt_s: f64) -> Sensitivity {
    let mut s = *posterior;
    // The body rotation increment: q_{k−1}* ⊗ q_k = exp(Δθ_b / 2).
    let dq = previous.orientation.conjugate().mul(now.orientation);
    let dq = if dq.w() < 0.0 { dq.scale(-1.0) } else { dq };
    let v = dq.vector();
    let sin_half = v.norm();
    let angle = 2.0 * libm::atan2(sin_half, dq.w());
    let dtheta_b = if sin_half > 0.0 {
        v * (angle / sin_half)
    } else {
        Vec3::ZERO
    };
    let mid = match dtheta_b.normalized() {
        Some(axis) => previous.orientation.mul(Quat::from_axis_angle(axis, 0.5 * angle)),
        None => previous.orientation,
    };
    let r_mid = mid.to_matrix().0;
    for i in 0..3 {
        for j in 0..3 {
            for row in 0..3 {
                s[3 + row][9 + 3 * i + j] += r_mid[row][i] * dtheta_b.0[j];
            }
        }
    }
    // The velocity: half a step at each end, the attitude error of each.
    let half = 0.5 * dt_s;
    let ends = [
        (previous, [posterior[3], posterior[4], posterior[5]]),
        (now, [s[3], s[4], s[5]]),
    ];
    for (pose, theta_rows) in ends {
        let r = pose.orientation.to_matrix().0;
        let f_b = pose.orientation.conjugate().rotate(pose.force_m_s2);
        let level = 1.0 - f_b.z() / STANDARD_GRAVITY_M_S2;
        let mut dv = [[0.0; P]; 3];
        for p in 0..P {
            let c = cross_force(pose.force_m_s2, &theta_rows, p);
            for row in 0..3 {
                dv[row][p] = c[row];
            }
        }
        for i in 0..3 {
            for row in 0..3 {
                let a = r[row][i];
                dv[row][2 * i] += a * f_b.x();
                dv[row][2 * i + 1] += a * f_b.y();
                dv[row][6 + i] += a * level;
            }
        }
        for row in 0..3 {
            for p in 0..P {
                s[row][p] += half * dv[row][p];
            }
        }
    }
    s
}

/// The posterior after a stance update with the filter's `Kᵀ = S⁻¹ P⁻_{v·}`
/// (3×6): `Σ⁺ = Σ⁻ − K Σ⁻_v`.
pub fn update(prior: &Sensitivity, gain_t: &Mat<3, M>) -> Sensitivity {
    let mut s = *prior;
    for (j, row) in s.iter_mut().enumerate() {
        for (p, x) in row.iter_mut().enumerate() {
            *x -= (0..3).map(|l| gain_t[l][j] * prior[l][p]).sum::<f64>();
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_resting_level_sensor_reads_true_and_accrues_no_sensitivity() {
        // At rest, level: f_b = g ẑ, no rotation: the calibration made
        // this pose exact, so no parameter moves the error.
        let rest = Pose {
            orientation: Quat::IDENTITY,
            force_m_s2: Vec3::Z * STANDARD_GRAVITY_M_S2,
        };
        let s = predict(&start(), &rest, &rest, 0.005);
        assert!(s.iter().flatten().all(|&x| x == 0.0), "{s:?}");
    }

    #[test]
    fn a_forward_push_is_felt_by_the_x_scale_and_turns_by_the_gyro_scale() {
        // 10 m/s² forward for 0.1 s, level: δv_x = 0.1 × 10 per unit of
        // E_xx (and of b_x: 1 − f_z/g = 1 with no vertical force), nothing
        // else on the accelerometer side.
        let push = Pose {
            orientation: Quat::IDENTITY,
            force_m_s2: Vec3::new(10.0, 0.0, 0.0),
        };
        let s = predict(&start(), &push, &push, 0.1);
        assert!((s[0][0] - 1.0).abs() < 1e-12);
        assert!((s[0][6] - 0.1).abs() < 1e-12);
        assert_eq!(s[1][0], 0.0);
        // A 0.2 rad turn about z: E_ω[z][z] turns δθ_z by 0.2 per unit.
        let still = |orientation| Pose {
            orientation,
            force_m_s2: Vec3::ZERO,
        };
        let q = Quat::from_axis_angle(Vec3::Z, 0.2);
        let s = predict(&start(), &still(Quat::IDENTITY), &still(q), 0.1);
        assert!((s[5][17] - 0.2).abs() < 1e-9, "{}", s[5][17]);
        assert!(s[3][17].abs() < 1e-12 && s[4][17].abs() < 1e-12);
    }
}
