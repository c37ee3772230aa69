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
//! stays: the accelerometer reads `f + E f_xy + e_b(f)` in the
//! levelled body frame, `E` the 3×2 matrix of the x and y columns' errors
//! (per-axis scale relative to z's on the diagonal, cross-axis off it) and
//! `e_b` the bias's error after the calibration ([`bias_error`]): `b (1 −
//! f_z/g)` (the rest pose reads true: bias and z-column cancel there) plus
//! what the calibration's turn and scale, made to absorb the bias at rest,
//! do to the swing's other forces, `ẑ (b_xy · f_xy)/g − (b_z/g) f_xy`. The gyroscope's bias
//! is measured at rest; its scale and cross-axis errors `E_ω` (3×3) are
//! not (its `K_ω` is regularised to the identity: rest data barely
//! determine it, `calibration::gyroscope`). These 18 numbers `β` are
//! constant over a recording and unknown; their spread is the sensor
//! class's ([`SensorErrorClass`]).
//!
//! # How they reach the stride
//!
//! The error state `x = (δv, δθ)` (estimate − truth, global frame; the
//! filter's `F = [[I, −[f]× Δt], [0, I]]`) obeys, per step, `δv += Δt (δθ ×
//! f + R (E f_b,xy + e_b(f_b)))` and `δθ += R E_ω Δθ_b` (R the
//! body-to-global orientation, `f_b` the body specific force, `Δθ_b` the
//! body rotation increment, all read from the filter's own trajectory, by
//! its trapezoid). A stride's length is read between two mid-stances, and
//! the stances pin the velocity: what a sensor error does to it is made in
//! the stride's own swing, so its sensitivity is computed there, per
//! stride ([`SwingSensitivity`]): from the last stance update before the
//! swing (error zero: the stance has pinned the velocity, and the tilt the
//! foot returns to at every stance reads as it did at the rest), the
//! strapdown sensitivities `∂δv/∂β`, `∂δθ/∂β` and the position's
//! `∂δp/∂β` (the trapezoid of the velocity's, as the smoothed positions
//! take it) to the first stance update after the swing. There the
//! smoother removes the velocity error the update finds, and moves the
//! position increment by the fixed-point smoother's own gain for a pinned
//! velocity, `Cov⁻(w, δv) (P⁻_vv)⁻¹` (w the increment,
//! [`length_sd`](crate::strides::length_sd), whose white-noise tracker
//! carries `Cov(w, δv)`): `∂w/∂β = ∂δp/∂β − Cov⁻(w, δv) (P⁻_vv)⁻¹ ∂δv/∂β`.
//! The length's variance from the sensor is `dᵀ Cov(β) d`, `d_p = uᵀ
//! ∂w_xy/∂β_p`, u the stride's horizontal direction. The filter's gains
//! are not changed: this is the uncertainty the estimate has, not a better
//! estimate.
//!
//! The accelerometer's z scale is what the rest reads: the strapdown frame
//! takes the rest's length error 0.8 as an offset along ẑ and 0.2 as a
//! scale, so the z scale enters as a correlated share of the x and y
//! columns and the vertical bias ([`SensorErrorClass::variance`]); the rest's
//! turn, which makes the z column read along z, adds the z column's
//! cross-axis terms to the z row's ([`SensorErrorClass::variances`]). Where
//! the gait measured the accelerometer offset across gravity and the
//! calibration subtracted it (`calibration::gait::accelerometer_offset`),
//! the horizontal bias left is that fit's standard error
//! ([`SensorErrorClass::with_measured_bias_across_gravity`]): on PyShoe's
//! 2017-11-22 room walks a 30 mG bias moves the strides by 43 mm RMS with
//! the fit off (41 predicted) and by 4.2 mm with it.
//!
//! The sensor's white noise goes through the same swing in closed form
//! ([`SensorErrorClass::white_noise_variance`]): the SD's noise part.
//!
//! The accelerometer bias's tilt is in: the filter starts from the rest
//! (and each stance re-levels it) with the attitude error that makes the
//! stance pose read level, constant in the global frame over the swing
//! (`stance_tilt`). Left out: the tilt error the other sensor errors
//! leave at the stance (the stance observes the tilt through the velocity
//! only, weakly in one stance, so the smoother learns it from many
//! stances after the swing: the gyroscope's cross-axis term is 50 % high
//! at 1.2 m/s without it, measured in `sim_length_sd.rs`); the
//! stance's own soft pins (a running stance pins the velocity loosely).
//! Checked against the whole pipeline's change under a sensor error
//! (`crates/siana-lab/tests/sim_length_sd.rs`) and the smoothed length's
//! (`length_sd::sensor_tests`).
//!
//! # Cost
//!
//! Nothing outside a swing. In a swing, per sample, the six forces into
//! three sums (≈ 20 multiply-adds and a rotation); per step of
//! [`SENSOR_STEP_S`] (20 ms: every eighth sample at 400 Hz) the step's
//! contribution to the two sums of the 18 parameters × 3 rows (≈ 500
//! multiply-adds, [`SwingSensitivity`]); 2,320 B per live stride (its
//! fields, with the bias's 72 B stance tilt; 2,032 B with a step per
//! sample).
//! Measured (callgrind, `siana analyze` of 900 simulated strides at
//! 3 m/s, 400 Hz, `siana simulate --strides 900 --preset siana`): the
//! batch at 9,150 instructions per sample with every sample a step (the
//! sensor part ≈ 780 of them: 8,372 without it) and 8,974 with
//! 10 ms steps (−176: the sensor part ≈ 600). What 10 ms steps cost the
//! SD (measured at 10 ms, before session 18): at most 0.08 % of the sensor
//! part (0.07 % of the SD) on simulated runs at 1, 3 and 5 m/s sampled at
//! 400 and 1,000 Hz (20 strides each), 0.28 % (0.25 %) on a 3 m/s run
//! with 3× the landing vibration and a 3 mm, 40 Hz strap wobble (the
//! wobble turns the sensor at 40 Hz: the one coefficient that is not
//! smooth); at 100 Hz a 10 ms step was one sample (exact). Point samples
//! every 10 ms instead of the forces' sums were off by 5–17 % (the
//! landing's impact, caught or missed). At the 20 ms step a step is one
//! sample (exact) at 50 Hz; its interpolation bound and measured error on
//! a smooth swing are in the test
//! `steps_of_several_samples_keep_the_sensitivity_of_a_smooth_swing`.
//!
//! Session 18 (issue 21) doubled the step to 20 ms: on the simulated
//! 10-minute run (`siana simulate --speed 3.5 --strides 900 --preset
//! siana`, 256,112 samples) `SwingSensitivity::advance` went from 94.8 M
//! to 48.1 M instructions (callgrind; the whole batch 6,640 → 6,428 a
//! sample), and the 900 strides' `stride_length_sd_m` moved by at most
//! 0.054 % (RMS 0.014 %) from the 10 ms step's, nothing else in the
//! output; in the accuracy report's uncertainty section the drawn-sensor
//! simulator's ±1 SD share went 65.0 → 64.9 % (one stride of 1,200 at
//! 1 m/s), ±2 94.3 → 94.4 %, PyShoe's by day unchanged (84.6 / 67.6 /
//! 70.1 %).

use crate::math::{Quat, Vec3};
use crate::sensor::STANDARD_GRAVITY_M_S2;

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
    /// The accelerometer bias across gravity (the levelled x and y), m/s²
    /// per axis, when the calibration measured it from the gait
    /// (`calibration::gait::accelerometer_offset`, subtracted before the
    /// strapdown): what is left is the fit's error, not the class's spread
    /// ([`with_measured_bias_across_gravity`](Self::with_measured_bias_across_gravity)).
    /// `None`: not measured, [`acc_bias_m_s2`](Self::acc_bias_m_s2).
    pub acc_bias_across_gravity_m_s2: Option<f64>,
    /// The accelerometer's white-noise density, m/s²/√Hz per axis (the
    /// data sheets' noise spectral density): the white-noise part of the
    /// stride-length SD ([`white_noise_variance`](SensorErrorClass::white_noise_variance)).
    pub acc_noise_m_s2_per_sqrt_hz: f64,
    /// The gyroscope's white-noise density, rad/s/√Hz per axis.
    pub gyro_noise_rad_s_per_sqrt_hz: f64,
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
    /// scale ±0.5 %, cross-axis ±0.5 %), each taken as one SD; white noise
    /// 120 µg/√Hz and 0.005 °/s/√Hz (within the data sheets' 70–180 µg/√Hz
    /// and 2.8–7 m°/s/√Hz: ICM-42688, LSM6DSO, BMI160). The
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
        acc_bias_across_gravity_m_s2: None,
        acc_noise_m_s2_per_sqrt_hz: 120e-6 * STANDARD_GRAVITY_M_S2,
        gyro_noise_rad_s_per_sqrt_hz: 0.005 * core::f64::consts::PI / 180.0,
    };

    /// No sensor errors, no white noise (the SD is zero: the filter's own
    /// covariance stays in [`LengthSd::filter_m`](crate::strides::length_sd::LengthSd::filter_m)).
    pub const NONE: SensorErrorClass = SensorErrorClass {
        acc_scale: 0.0,
        acc_cross_axis: 0.0,
        acc_bias_m_s2: 0.0,
        gyro_scale: 0.0,
        gyro_cross_axis: 0.0,
        acc_scale_common_xy: 0.0,
        gyro_scale_common: 0.0,
        acc_bias_across_gravity_m_s2: None,
        acc_noise_m_s2_per_sqrt_hz: 0.0,
        gyro_noise_rad_s_per_sqrt_hz: 0.0,
    };

    /// This class for a recording whose accelerometer offset across gravity
    /// the gait measured with standard error `se_m_s2` (the norm's: the two
    /// components' variances sum to its square, taken equal, `se/√2` each;
    /// `calibration::gait::AccOffsetFit::offset_se_m_s2`). The offset is
    /// subtracted before the strapdown (`strides::inertial::strapdown_acc`),
    /// so the horizontal bias the stride feels is the fit's error; the
    /// bias along gravity is not fitted and keeps the class's spread. A
    /// class without a bias stays without.
    pub fn with_measured_bias_across_gravity(mut self, se_m_s2: f64) -> Self {
        if self.acc_bias_m_s2 > 0.0 && se_m_s2.is_finite() && se_m_s2 >= 0.0 {
            let per_axis = se_m_s2 * core::f64::consts::FRAC_1_SQRT_2;
            self.acc_bias_across_gravity_m_s2 = Some(per_axis.min(self.acc_bias_m_s2));
        }
        self
    }

    /// The variance of each consider parameter, in `Sensitivity`'s order:
    /// `E[i][j]` at `2 i + j` (i: x, y, z row; j: x, y column), `b[i]` at
    /// `6 + i`, `E_ω[i][j]` at `9 + 3 i + j`: the x and y scales' own
    /// spread (the z scale's share is [`variance`](Self::variance)'s), the
    /// cross-axis terms of the z row twice theirs (the rest's turn, which
    /// makes the z column read along z, moves `E[2][j]` by `−E[j][2]`: two
    /// independent draws), the bias across gravity as measured when it
    /// was.
    pub fn variances(&self) -> [f64; P] {
        let sq = |x: f64| x * x;
        core::array::from_fn(|p| match p {
            0 | 3 => sq(self.acc_scale),
            1 | 2 => sq(self.acc_cross_axis),
            4 | 5 => 2.0 * sq(self.acc_cross_axis),
            6 | 7 => sq(self.acc_bias_across_gravity_m_s2.unwrap_or(self.acc_bias_m_s2)),
            8 => sq(self.acc_bias_m_s2),
            9 | 13 | 17 => sq(self.gyro_scale),
            _ => sq(self.gyro_cross_axis),
        })
    }

    /// The variance `dᵀ Cov(β) d` of a quantity with sensitivity `d` to
    /// the parameters (per unit of each): the per-parameter variances, the
    /// accelerometer's z scale and the two common-mode scales.
    ///
    /// The z scale `s_z` reads the rest `(1 + s_z) g`: the strapdown frame
    /// takes that length error as an offset along ẑ (the share f_o,
    /// `strides::inertial::offset_share`) and a scale (the rest), so a
    /// force f reads in error by `−(1 − f_o) s_z f_xy − f_o s_z g (1 −
    /// f_z/g) ẑ` (first order): the x and y columns' `−(1 − f_o)` and,
    /// through the vertical bias's error `(1 − f_o)(−f_xy/g + (1 −
    /// f_z/g) ẑ)` per unit (`bias_error`), `d_z = −(d_xx + d_yy) − f_o g
    /// d_bz / (1 − f_o)`. (Taken whole as a scale, as until session 16,
    /// the x and y scales relative to z read `2 σ²` each and
    /// over-predicted the change under per-axis scales by 28–40 %, measured
    /// through the pipeline on the simulator.)
    pub fn variance(&self, d: &[f64; P]) -> f64 {
        let v = self.variances();
        let own: f64 = (0..P).map(|p| v[p] * d[p] * d[p]).sum();
        let f_o = crate::strides::inertial::offset_share();
        let z = if f_o < 1.0 {
            -(d[0] + d[3]) - f_o * STANDARD_GRAVITY_M_S2 * d[8] / (1.0 - f_o)
        } else {
            0.0
        };
        let z_scale = self.acc_scale * z;
        let acc = self.acc_scale_common_xy * (d[0] + d[3]);
        let gyro = self.gyro_scale_common * (d[9] + d[13] + d[17]);
        own + z_scale * z_scale + acc * acc + gyro * gyro
    }

    /// Whether the class has no sensor errors and no white noise
    /// ([`NONE`](Self::NONE)): the swings' sensitivities are then not
    /// computed, and both parts are zero.
    pub fn is_none(&self) -> bool {
        *self == Self::NONE
    }

    /// The variance of a stride length from the sensor's white noise, m²,
    /// for a swing of `t_s` seconds from the stance update before it to the
    /// one after, where the smoother moves the increment by `g = Gᵀ u`
    /// per unit of the pinned velocity error (G the fixed-point gain
    /// `Cov⁻(w, δv) (P⁻_vv)⁻¹`, u the stride's horizontal direction).
    ///
    /// The same sensitivities as the sensor part, driven by white noise:
    /// an accelerometer impulse `R n dt` at time t before the pin moves the
    /// position by `(T − t)` and the velocity by 1, so the pinned increment
    /// along u moves by `((T − t) u − g)ᵀ R n dt`; with isotropic noise of
    /// density q_a (any R), `Var = q_a ∫₀ᵀ |(T − t) u − g|² dt = q_a (T³/3 −
    /// T² u·g + T |g|²)` (for g = T/2 u, the Brownian bridge's T³/12). A
    /// gyroscope impulse tilts the attitude by `n dt` for the rest of the
    /// swing, which turns gravity into a horizontal force `g_0 (n × ẑ)`:
    /// with x = T − t, the increment moves by `(x²/2 u − x g_h)ᵀ g_0 (n ×
    /// ẑ) dt`, and `Var = q_ω g_0² ∫₀ᵀ |x²/2 u − x g_h|² dx = q_ω g_0² (T⁵/20
    /// − T⁴/4 u·g_h + T³/3 |g_h|²)` (g_h the horizontal part of g; the
    /// swing's other forces turned by the tilt are left out: first order
    /// in a term that is 1/100 of the accelerometer's). Left out: the
    /// noise inside the stances (the stance updates pin the velocity, and
    /// the noise over a stance's samples averages out of the tilt), and
    /// every error that is not white noise at the sensor (vibration,
    /// impacts and the foot's roll at the stance are motion, not noise).
    pub fn white_noise_variance(&self, t_s: f64, u: [f64; 3], g: [f64; 3]) -> f64 {
        let t = t_s.max(0.0);
        let ug = u[0] * g[0] + u[1] * g[1] + u[2] * g[2];
        let gg = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
        let qa = self.acc_noise_m_s2_per_sqrt_hz * self.acc_noise_m_s2_per_sqrt_hz;
        let acc = qa * (t * t * t / 3.0 - t * t * ug + t * gg);
        let ugh = u[0] * g[0] + u[1] * g[1];
        let ggh = g[0] * g[0] + g[1] * g[1];
        let g0 = STANDARD_GRAVITY_M_S2;
        let qw = self.gyro_noise_rad_s_per_sqrt_hz * self.gyro_noise_rad_s_per_sqrt_hz * g0 * g0;
        let t3 = t * t * t;
        let gyro = qw * (t3 * t * t / 20.0 - t3 * t / 4.0 * ugh + t3 / 3.0 * ggh);
        (acc + gyro).max(0.0)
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
            self.acc_bias_across_gravity_m_s2.unwrap_or(0.0),
            self.acc_noise_m_s2_per_sqrt_hz,
            self.gyro_noise_rad_s_per_sqrt_hz,
        ]
        .iter()
        .all(|x| x.is_finite() && *x >= 0.0)
    }
}

/// One sample of the trajectory as the sensitivity reads it: its
/// orientation (body → global) and its global specific force, m/s².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub orientation: Quat,
    pub force_m_s2: Vec3,
}

/// What a step of the trajectory gives every swing in progress: the
/// injections of the sensor errors at its end pose and its rotation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// `R` at the step's end (rows: global axes).
    r: [[f64; 3]; 3],
    /// The step's global specific force at its end, m/s².
    force: [f64; 3],
    /// The body force at its end, `(f_b,x, f_b,y, 1 − f_b,z/g)`.
    body: [f64; 3],
    /// `R_mid Δθ_b` split by the gyroscope's columns: the attitude change
    /// per unit of `E_ω[i][j]` is `R_mid[:, i] Δθ_b[j]`.
    r_mid: [[f64; 3]; 3],
    dtheta_b: [f64; 3],
}

/// The step from `previous` (with its rotation matrix `r_previous`) to
/// `now`.
pub fn step(previous: &Pose, r_previous: &[[f64; 3]; 3], now: &Pose) -> Step {
    // The body rotation increment: q_{k−1}* ⊗ q_k = exp(Δθ_b / 2), taken
    // as 2 vec(·): a step turns by ≤ 0.05 rad (10 rad/s at 200 Hz), where
    // 2 sin(|Δθ|/2) is |Δθ| to 1e-4.
    let dq = previous.orientation.conjugate().mul(now.orientation);
    let v = dq.vector() * if dq.w() < 0.0 { -2.0 } else { 2.0 };
    let r = now.orientation.to_matrix().0;
    // The midpoint's orientation, to O(Δθ²).
    let r_mid: [[f64; 3]; 3] =
        core::array::from_fn(|i| core::array::from_fn(|j| 0.5 * (r[i][j] + r_previous[i][j])));
    Step {
        r,
        force: now.force_m_s2.0,
        body: body_force(&r, now.force_m_s2),
        r_mid,
        dtheta_b: v.0,
    }
}

impl Step {
    /// The rotation matrix at the step's end (the next step's start).
    pub fn end_rotation(&self) -> [[f64; 3]; 3] {
        self.r
    }
}

/// The accelerometer's error in the strapdown frame from a bias `b` after
/// the rest calibration, at body force `f` (first order in `b`).
///
/// The strapdown frame (`strides::inertial::strapdown_acc`) turns both
/// sensors by the rest's rotation Q (so the frame stays rigid: a turn is
/// no error between accelerometer and gyroscope) and splits the rest's
/// length error ε = b_z/g between an offset along ẑ (the share
/// `f_o = offset_share()`, 0.8) and a scale: `a = (Q (f + b) − f_o ε g ẑ)
/// / (1 + (1 − f_o) ε)`. In Q's frame, to first order,
///
/// ```text
/// e = b_xy + (1 − f_o) b_z (ẑ − f/g)
/// ```
///
/// The rest's horizontal bias is not removed by Q: it is what makes the
/// filter start (and the stance re-level it) with the tilt that cancels it
/// at the stance pose (`stance_tilt`). The model until session 15,
/// `b (1 − f_z/g)` in the body frame, took that tilt as turning with the
/// foot, and the whole ε as a scale (a closed-form `s Q`), which moved the
/// vertical bias by `b_z/g` of every forward force: 5 times the 20 % it is.
pub fn bias_error(b: Vec3, f: Vec3) -> Vec3 {
    let k = (1.0 - crate::strides::inertial::offset_share()) * b.z();
    let g = STANDARD_GRAVITY_M_S2;
    Vec3::new(
        b.x() - k * f.x() / g,
        b.y() - k * f.y() / g,
        k * (1.0 - f.z() / g),
    )
}

/// `∂δθ₀/∂b` (row i: per unit of `b_i`): the filter's tilt error that makes
/// the stance read level, `δθ₀ × g ẑ = −(R e)_xy` at the stance pose,
/// i.e. `δθ₀ = (R e) × ẑ / g` (e the [`bias_error`] per unit of `b_i`).
/// The rest's initial attitude is that tilt, and every stance's velocity
/// updates pull towards it at the pose the foot stands in: the rest's own
/// (flat, the levelled frame's) turned to the swing's heading, so `R` is the
/// heading of `r` (the body's x axis projected on the ground; its y axis if
/// x is vertical) and `e = x̂, ŷ, 0` (the vertical bias reads true at rest).
/// Not the swing's first pose: the stance's last update may come with the
/// heel already lifted, and the tilt is set by the whole flat stance.
fn stance_tilt(r: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let g = STANDARD_GRAVITY_M_S2;
    let (mut c, mut s) = (r[0][0], r[1][0]);
    let mut norm = libm::hypot(c, s);
    if norm < 1e-6 {
        // Body x's heading is body y's turned by −90°.
        (c, s) = (r[1][1], -r[0][1]);
        norm = libm::hypot(c, s);
    }
    if norm < 1e-12 {
        return [[0.0; 3]; 3];
    }
    let (c, s) = (c / norm, s / norm);
    // R_ψ x̂ = (c, s, 0), R_ψ ŷ = (−s, c, 0); a × ẑ = (a_y, −a_x, 0).
    [[s / g, -c / g, 0.0], [c / g, s / g, 0.0], [0.0; 3]]
}

/// `(f_b,x, f_b,y, 1 − f_b,z/g)` of a global force under `r`.
fn body_force(r: &[[f64; 3]; 3], f: Vec3) -> [f64; 3] {
    let fb: [f64; 3] = core::array::from_fn(|i| r[0][i] * f.x() + r[1][i] * f.y() + r[2][i] * f.z());
    [fb[0], fb[1], 1.0 - fb[2] / STANDARD_GRAVITY_M_S2]
}

/// The sensitivities of one stride's swing ([module docs](self)): rows the
/// global axes, columns the parameters. The velocity and position are the
/// filter's trapezoids of the rate `r_k = ∂δv̇_k/∂β` over the swing's
/// samples `0..=n`, kept as two sums: with `A = Σ r_i`, `B = Σ i r_i`,
/// `v_n = Δt (A − ½ r_0 − ½ r_n)` and `p_n = Δt (Σ_{k=1..n} v_k − ½ v_n)`,
/// `Σ_{k=1..n} v_k = Δt ((n + ½) A − B − ½ (n + 1) r_0)`.
///
/// Each rate is a smooth coefficient times a force: `R[row][i] x_j` (x the
/// body force's `(f_x, f_y, 1 − f_z/g)`) for the accelerometer's
/// parameters, `δθ_u f_w − δθ_w f_u` (f the global force) for the
/// gyroscope's. The force is not smooth — the landing's impact, a few
/// milliseconds of tens of m/s², ends every swing before the stance's first
/// update — but the coefficients are (the foot's attitude and its
/// integral): so every sample adds only its six forces to three sums
/// (`Σ x`, `Σ τ x`, `Σ τ² x`, τ the sample's place in the step), and every
/// step of [`SENSOR_STEP_S`] adds the step's exact contribution to `A` and
/// `B` with the coefficients linear between its ends. One sample per step
/// is the filter's trapezoid exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct SwingSensitivity {
    /// `∂δθ/∂E_ω` at the last step's end (the accelerometer's parameters
    /// leave the attitude).
    theta: [[f64; 9]; 3],
    /// `∂δθ₀/∂b_i` (row i): the tilt the stance leaves the filter with,
    /// the one that makes the swing's start pose read level
    /// ([`stance_tilt`]); constant over the swing.
    tilt: [[f64; 3]; 3],
    /// `A` and `B`.
    sum: [[f64; P]; 3],
    moment: [[f64; P]; 3],
    /// `r_0` and `r_n` (the rate at the last step's end).
    first: [[f64; P]; 3],
    last: [[f64; P]; 3],
    /// `n`: samples since the swing's start to the last step's end.
    n: usize,
    dt_s: f64,
    /// The swing's first sample.
    start: usize,
    /// The last step's end: its pose and rotation matrix.
    from_pose: Pose,
    from_r: [[f64; 3]; 3],
    /// The forces of the samples since then: `Σ x`, `Σ τ x`, `Σ τ² x` of
    /// `(body x, body y, 1 − body z/g, global x, y, z)`, and their number.
    forces: [[f64; 6]; 3],
    pending: usize,
}

/// The length of the swing's steps, s (≈; a whole number of samples, at
/// least one): 20 ms, 50 Hz (10 ms until session 18: the module docs'
/// "Cost"). Over a step the foot's attitude and the gyroscope errors'
/// attitude change smoothly (≤ 0.4 rad at 20 rad/s), so
/// the coefficients' linear interpolation is good to their curvature; the
/// force enters every sample. Measured: the sensor SD at this step against
/// every sample's ([`length_sd`](crate::strides::length_sd) module docs).
pub const SENSOR_STEP_S: f64 = 0.02;

impl SwingSensitivity {
    /// At the swing's start pose, sample `index`: the stance's last update
    /// has pinned the velocity and left the attitude as at every stance.
    pub fn start(index: usize, pose: &Pose) -> Self {
        let r = pose.orientation.to_matrix().0;
        let body = body_force(&r, pose.force_m_s2);
        let theta = [[0.0; 9]; 3];
        let tilt = stance_tilt(&r);
        let mut first = [[0.0; P]; 3];
        for (row, out) in first.iter_mut().enumerate() {
            rate_row(row, &r, &pose.force_m_s2.0, &body, &theta, &tilt, out);
        }
        SwingSensitivity {
            theta,
            tilt,
            sum: first,
            moment: [[0.0; P]; 3],
            first,
            last: first,
            n: 0,
            dt_s: 0.0,
            start: index,
            from_pose: *pose,
            from_r: r,
            forces: [[0.0; 6]; 3],
            pending: 0,
        }
    }

    /// The sample the current step starts from, its pose and rotation
    /// matrix.
    pub fn from(&self) -> (usize, &Pose, &[[f64; 3]; 3]) {
        (self.start + self.n, &self.from_pose, &self.from_r)
    }

    /// A sample inside the current step (not its end): its forces.
    pub fn accumulate(&mut self, now: &Pose) {
        self.pending += 1;
        let x = forces(now);
        add_forces(&mut self.forces, self.pending as f64, &x);
    }

    /// The current step's end, sample `index` at pose `now` (`step` is
    /// `step(from, now)`), samples of `dt_s`: the step's contribution to
    /// `A` and `B`.
    // Index loops: the sums as the module docs write them.
    #[allow(clippy::needless_range_loop)]
    pub fn advance(&mut self, step: &Step, dt_s: f64, index: usize, now: &Pose) {
        self.pending += 1;
        let steps = self.pending;
        debug_assert_eq!(index, self.start + self.n + steps);
        let x = [
            step.body[0],
            step.body[1],
            step.body[2],
            step.force[0],
            step.force[1],
            step.force[2],
        ];
        // The step's end adds to the sums in place (they start again from
        // zero after it).
        add_forces(&mut self.forces, steps as f64, &x);
        let f = &self.forces;
        let theta_s = self.theta;
        for (row, theta) in self.theta.iter_mut().enumerate() {
            for i in 0..3 {
                let a = step.r_mid[row][i];
                for j in 0..3 {
                    theta[3 * i + j] += a * step.dtheta_b[j];
                }
            }
        }
        let per = 1.0 / steps as f64;
        // The attitude sensitivity's change per sample over the step, once
        // per row (each row is read as u and as w).
        let d_theta: [[f64; 9]; 3] = core::array::from_fn(|row| {
            core::array::from_fn(|m| (self.theta[row][m] - theta_s[row][m]) * per)
        });
        let s0 = self.n as f64;
        let rs = &self.from_r;
        for row in 0..3 {
            // T0 = Σ_τ r_τ and T1 = Σ_τ τ r_τ over the step's samples
            // τ = 1..=steps, r_τ = (c_s + τ/steps Δc) x_τ.
            let (t0, t1) = {
                let mut t0 = [0.0; P];
                let mut t1 = [0.0; P];
                // Σ_τ R[row][i]_τ x_j,τ and Σ_τ τ R[row][i]_τ x_j,τ.
                let term = |i: usize, j: usize| {
                    let c = rs[row][i];
                    let d = (step.r[row][i] - c) * per;
                    (c * f[0][j] + d * f[1][j], c * f[1][j] + d * f[2][j])
                };
                for i in 0..3 {
                    for (j, q) in [(0, 2 * i), (1, 2 * i + 1)] {
                        (t0[q], t1[q]) = term(i, j);
                    }
                }
                // The bias ([`bias_error`]): its body-frame error, linear
                // in the body forces (b_x, b_y: a constant x̂, ŷ), and the
                // stance's tilt δθ₀ × f (δθ₀ constant over the swing) on
                // the global forces.
                let k = (1.0 - crate::strides::inertial::offset_share()) / STANDARD_GRAVITY_M_S2;
                let (z0, z1) = term(2, 2);
                let (bx0, bx1) = term(0, 0);
                let (by0, by1) = term(1, 1);
                let (u, w) = ((row + 1) % 3, (row + 2) % 3);
                for i in 0..3 {
                    let c = &self.tilt[i];
                    let (a0, a1) = (
                        c[u] * f[0][3 + w] - c[w] * f[0][3 + u],
                        c[u] * f[1][3 + w] - c[w] * f[1][3 + u],
                    );
                    let (e0, e1) = if i < 2 {
                        let c = rs[row][i];
                        constant_sums(c, (step.r[row][i] - c) * per, steps)
                    } else {
                        (
                            k * (STANDARD_GRAVITY_M_S2 * z0 - bx0 - by0),
                            k * (STANDARD_GRAVITY_M_S2 * z1 - bx1 - by1),
                        )
                    };
                    (t0[6 + i], t1[6 + i]) = (e0 + a0, e1 + a1);
                }
                let (u, w) = ((row + 1) % 3, (row + 2) % 3);
                for m in 0..9 {
                    let (cu, cw) = (theta_s[u][m], theta_s[w][m]);
                    let (du, dw) = (d_theta[u][m], d_theta[w][m]);
                    t0[9 + m] = cu * f[0][3 + w] - cw * f[0][3 + u] + du * f[1][3 + w]
                        - dw * f[1][3 + u];
                    t1[9 + m] = cu * f[1][3 + w] - cw * f[1][3 + u] + du * f[2][3 + w]
                        - dw * f[2][3 + u];
                }
                (t0, t1)
            };
            for q in 0..P {
                self.sum[row][q] += t0[q];
                self.moment[row][q] += s0 * t0[q] + t1[q];
            }
            rate_row(
                row,
                &step.r,
                &step.force,
                &step.body,
                &self.theta,
                &self.tilt,
                &mut self.last[row],
            );
        }
        self.n += steps;
        self.dt_s = dt_s;
        self.from_pose = *now;
        self.from_r = step.r;
        self.forces = [[0.0; 6]; 3];
        self.pending = 0;
    }

    /// `∂δv/∂β` (3 rows) and `∂δp_xy/∂β` (2 rows) at the last step's end.
    fn velocity_and_position(&self) -> ([[f64; P]; 3], [[f64; P]; 2]) {
        let dt = self.dt_s;
        let n = self.n as f64;
        let v: [[f64; P]; 3] = core::array::from_fn(|row| {
            core::array::from_fn(|p| {
                dt * (self.sum[row][p] - 0.5 * self.first[row][p] - 0.5 * self.last[row][p])
            })
        });
        let position: [[f64; P]; 2] = core::array::from_fn(|row| {
            core::array::from_fn(|p| {
                let sum_v = dt
                    * ((n + 0.5) * self.sum[row][p]
                        - self.moment[row][p]
                        - 0.5 * (n + 1.0) * self.first[row][p]);
                dt * (sum_v - 0.5 * v[row][p])
            })
        });
        (v, position)
    }

    /// `∂w_xy/∂β` once the stance after the swing pins the velocity, with
    /// the fixed-point gain `gain = Cov⁻(w, δv) (P⁻_vv)⁻¹` (3×3).
    pub fn pinned(&self, gain: &[[f64; 3]; 3]) -> [[f64; P]; 2] {
        let (v, mut d) = self.velocity_and_position();
        for (row, out) in d.iter_mut().enumerate() {
            for (p, x) in out.iter_mut().enumerate() {
                *x -= (0..3).map(|l| gain[row][l] * v[l][p]).sum::<f64>();
            }
        }
        d
    }
}

/// `(Σ_τ (c + τ d), Σ_τ τ (c + τ d))` over `τ = 1..=n`: a coefficient
/// linear over a step times a constant force of one.
fn constant_sums(c: f64, d: f64, n: usize) -> (f64, f64) {
    let n = n as f64;
    let s1 = n * (n + 1.0) / 2.0;
    let s2 = n * (n + 1.0) * (2.0 * n + 1.0) / 6.0;
    (c * n + d * s1, c * s1 + d * s2)
}

/// A pose's six forces: the body force's `(f_x, f_y, 1 − f_z/g)` and the
/// global force.
fn forces(pose: &Pose) -> [f64; 6] {
    let b = pose.orientation.conjugate().rotate(pose.force_m_s2);
    let f = pose.force_m_s2;
    [
        b.x(),
        b.y(),
        1.0 - b.z() / STANDARD_GRAVITY_M_S2,
        f.x(),
        f.y(),
        f.z(),
    ]
}

/// `Σ x`, `Σ τ x`, `Σ τ² x` += the sample at `tau`.
fn add_forces(sums: &mut [[f64; 6]; 3], tau: f64, x: &[f64; 6]) {
    for (j, &v) in x.iter().enumerate() {
        sums[0][j] += v;
        sums[1][j] += tau * v;
        sums[2][j] += tau * tau * v;
    }
}

/// Row `row` of `∂δv̇/∂β` at a pose (`r`, global force `f`, body force
/// `body`) with the attitude sensitivity `theta`.
fn rate_row(
    row: usize,
    r: &[[f64; 3]; 3],
    f: &[f64; 3],
    body: &[f64; 3],
    theta: &[[f64; 9]; 3],
    tilt: &[[f64; 3]; 3],
    out: &mut [f64; P],
) {
    for i in 0..3 {
        let a = r[row][i];
        out[2 * i] = a * body[0];
        out[2 * i + 1] = a * body[1];
    }
    // The bias ([`bias_error`]): its body-frame error turned to the global
    // frame, and the stance's tilt δθ₀ × f.
    let k = 1.0 - crate::strides::inertial::offset_share();
    let (u, w) = ((row + 1) % 3, (row + 2) % 3);
    for (i, c) in tilt.iter().enumerate() {
        let e = if i < 2 {
            r[row][i]
        } else {
            k * (r[row][2] * body[2]
                - (r[row][0] * body[0] + r[row][1] * body[1]) / STANDARD_GRAVITY_M_S2)
        };
        out[6 + i] = e + c[u] * f[w] - c[w] * f[u];
    }
    // δθ × f for the gyroscope's columns.
    let (u, w) = ((row + 1) % 3, (row + 2) % 3);
    for m in 0..9 {
        out[9 + m] = theta[u][m] * f[w] - theta[w][m] * f[u];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bias_error_is_what_the_rest_calibration_leaves_in_the_strapdown_frame() {
        // The real calibration: a rest reading g ẑ + b (window means in
        // mG), K_A from it, the strapdown map of it applied to a swing's
        // force f + b, against the true force in the map's frame, Q f.
        // First order: the remainder is the turn's and scale's second
        // order, ≈ (|b|/g)² |f|; the level-only model's error,
        // `b (1 − f_z/g)`, is off by ≈ |b| |f| / g (checked below).
        use crate::calibration::Calibration;
        use crate::strides::inertial::strapdown_acc;
        let g = STANDARD_GRAVITY_M_S2;
        let mg = 1000.0 / g;
        let forces = [
            Vec3::new(15.0, -3.0, 4.0),
            Vec3::new(-8.0, 2.0, 25.0),
            Vec3::new(0.0, 0.0, g),
            Vec3::new(20.0, 5.0, -2.0),
        ];
        let mut largest_left_out = 0.0f64;
        for b in [
            Vec3::new(0.3, 0.0, 0.0),
            Vec3::new(0.0, -0.3, 0.0),
            Vec3::new(0.0, 0.0, 0.3),
            Vec3::new(0.2, -0.15, 0.25),
        ] {
            let rest = (Vec3::Z * g + b) * mg;
            let k_a = crate::calibration::accelerometer::closed_form(&[rest; 10]).unwrap();
            let map = strapdown_acc(&Calibration { k_a, ..Calibration::default() }).unwrap();
            // The rest reads 1 g up.
            assert!((map.apply(Vec3::Z * g + b) - Vec3::Z * g).norm() < 1e-9);
            for f in forces {
                let got = map.apply(f + b) - map.rotation.mul_vec(f);
                let want = bias_error(b, f);
                let second_order = (b.norm() / g).powi(2) * f.norm();
                assert!(
                    (got - want).norm() <= 2.0 * second_order + 1e-12,
                    "b {b:?} f {f:?}: {got:?} vs {want:?}"
                );
                let level_only = b * (1.0 - f.z() / g);
                largest_left_out = largest_left_out.max((got - level_only).norm());
            }
        }
        assert!(largest_left_out > 0.3, "{largest_left_out}");
    }

    #[test]
    fn the_stance_tilt_cancels_a_horizontal_bias_at_the_stance() {
        // A foot flat but turned 0.7 rad in heading: the bias along the
        // body's x and y reads, through the tilt δθ₀, as nothing at the
        // stance's force g ẑ, and as its vertical share under a forward
        // push.
        let g = STANDARD_GRAVITY_M_S2;
        let q = Quat::from_axis_angle(Vec3::Z, 0.7);
        let r = q.to_matrix().0;
        let stance = pose(q, Vec3::Z * g);
        let s = SwingSensitivity::start(0, &stance);
        for row in 0..3 {
            for i in 0..3 {
                assert!(s.first[row][6 + i].abs() < 1e-12, "{row} {i}: {}", s.first[row][6 + i]);
            }
        }
        // Forward push along the heading, body x: f_g = (10 cos, 10 sin, g).
        let f = Vec3::new(10.0 * libm::cos(0.7), 10.0 * libm::sin(0.7), g);
        let mut out = [0.0; P];
        let body = body_force(&r, f);
        rate_row(2, &r, &f.0, &body, &[[0.0; 9]; 3], &s.tilt, &mut out);
        // Per unit b_x: the tilt turns 10 m/s² forward into 10/g up.
        assert!((out[6] - 10.0 / g).abs() < 1e-12, "{}", out[6]);
        assert!(out[7].abs() < 1e-12, "{}", out[7]);
    }

    fn pose(orientation: Quat, force_m_s2: Vec3) -> Pose {
        Pose { orientation, force_m_s2 }
    }

    #[test]
    fn a_resting_level_sensor_reads_true_and_accrues_no_sensitivity() {
        // At rest, level: f_b = g ẑ, no rotation: the calibration made
        // this pose exact, so no parameter moves the error.
        let rest = pose(Quat::IDENTITY, Vec3::Z * STANDARD_GRAVITY_M_S2);
        let mut s = SwingSensitivity::start(0, &rest);
        for k in 1..=100 {
            if k % 4 == 0 {
                s.advance(&step(&rest, &rest.orientation.to_matrix().0, &rest), 0.005, k, &rest);
            } else {
                s.accumulate(&rest);
            }
        }
        let (v, p) = s.velocity_and_position();
        assert!(v.iter().flatten().all(|&x| x == 0.0), "{v:?}");
        assert!(p.iter().flatten().all(|&x| x == 0.0));
    }

    #[test]
    fn a_forward_push_is_felt_by_the_x_scale_and_turns_by_the_gyro_scale() {
        // 10 m/s² forward for 0.1 s, level: δv_x = 0.1 × 10 per unit of
        // E_xx (and 0.1 per unit of b_x: 1 − f_z/g = 1 with no vertical
        // force), δp_x = ½ 0.1² 10 = 0.05; nothing else on the
        // accelerometer side.
        let push = pose(Quat::IDENTITY, Vec3::new(10.0, 0.0, 0.0));
        let mut s = SwingSensitivity::start(0, &push);
        for k in 1..=10 {
            s.advance(&step(&push, &push.orientation.to_matrix().0, &push), 0.01, k, &push);
        }
        let (v, p) = s.velocity_and_position();
        assert!((v[0][0] - 1.0).abs() < 1e-12, "{}", v[0][0]);
        assert!((v[0][6] - 0.1).abs() < 1e-12);
        assert!((p[0][0] - 0.05).abs() < 1e-12, "{}", p[0][0]);
        assert_eq!(v[1][0], 0.0);
        // A 0.2 rad turn about z in one step: E_ω[z][z] turns δθ_z by 0.2
        // per unit (to the small-angle midpoint's 1e-3).
        let q = Quat::from_axis_angle(Vec3::Z, 0.2);
        let still = |o| pose(o, Vec3::ZERO);
        let mut s = SwingSensitivity::start(0, &still(Quat::IDENTITY));
        s.advance(&step(&still(Quat::IDENTITY), &Quat::IDENTITY.to_matrix().0, &still(q)), 0.1, 1, &still(q));
        assert!((s.theta[2][8] - 0.2).abs() < 1e-3, "{}", s.theta[2][8]);
        assert!(s.theta[0][8].abs() < 1e-12 && s.theta[1][8].abs() < 1e-12);
    }

    #[test]
    fn steps_of_several_samples_keep_the_sensitivity_of_a_smooth_swing() {
        // A force swinging at 2 Hz while the foot turns at up to 6 rad/s,
        // 400 Hz, and at the end a landing's impact (5 samples, 12 ms, of
        // 150 m/s² forward and up, which point samples 10 ms apart would
        // catch or miss): the sensitivities taken every sample and every
        // step of h = SENSOR_STEP_S (the shipped step) or 10 ms (its value
        // until session 18), with a last step of 2 samples, agree to the
        // coefficients' linear interpolation's bound, their curvature's
        // chord error over a step, (θ'² + |θ''|) h² / 8 = (6² + 6 · 4π) h² / 8
        // of the largest entry: ≈ 1.4e-3 at 10 ms, ≈ 5.6e-3 at 20 ms
        // (measured: 1.0e-3 on the position and 0.6e-3 on the velocity at
        // 10 ms, 4.4e-3 and 2.3e-3 at 20 ms, one-signed over the swing);
        // point samples every fourth are off by ≥ 5 % (measured through the
        // pipeline), a lost step by more.
        let dt = 0.0025;
        let poses: alloc::vec::Vec<Pose> = (0..171)
            .map(|k| {
                let t = k as f64 * dt;
                let w = 2.0 * core::f64::consts::PI * 2.0;
                pose(
                    Quat::from_axis_angle(
                        Vec3::new(0.0, 1.0, 0.2).normalized().unwrap(),
                        3.0 / w * libm::sin(w * t) * 2.0,
                    ),
                    Vec3::new(
                        20.0 * libm::sin(w * t),
                        3.0 - t,
                        STANDARD_GRAVITY_M_S2 + 8.0 * libm::cos(w * t),
                    ) + if (161..166).contains(&k) {
                        Vec3::new(150.0, 0.0, 150.0)
                    } else {
                        Vec3::ZERO
                    },
                )
            })
            .collect();
        let run = |every: usize| {
            let mut s = SwingSensitivity::start(0, &poses[0]);
            let last = poses.len() - 1;
            for (k, now) in poses.iter().enumerate().skip(1) {
                if k % every == 0 || k == last {
                    let (_, p0, r0) = s.from();
                    let (p0, r0) = (*p0, *r0);
                    s.advance(&step(&p0, &r0, now), dt, k, now);
                } else {
                    s.accumulate(now);
                }
            }
            s.velocity_and_position()
        };
        let (v1, p1) = run(1);
        let scale = |a: &[[f64; P]]| a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        let (sv, sp) = (scale(&v1), scale(&p1));
        assert!(sv > 0.1 && sp > 0.01, "{sv} {sp}");
        let shipped = libm::round(SENSOR_STEP_S / dt) as usize;
        assert!(shipped > 1 && 170 % shipped != 0, "a step of {shipped} samples");
        for every in [4, shipped] {
            let h = every as f64 * dt;
            let bound = (6.0 * 6.0 + 6.0 * 4.0 * core::f64::consts::PI) * h * h / 8.0;
            let (v, p) = run(every);
            for (a, b) in v1.iter().flatten().zip(v.iter().flatten()) {
                assert!((a - b).abs() <= bound * sv, "{h} s: velocity {a} vs {b} (of {sv})");
            }
            for (a, b) in p1.iter().flatten().zip(p.iter().flatten()) {
                assert!((a - b).abs() <= bound * sp, "{h} s: position {a} vs {b} (of {sp})");
            }
        }
    }

    #[test]
    fn the_steps_are_the_filters_trapezoids() {
        // A force ramping and turning: the velocity and position against
        // the trapezoids of the rate taken step by step, one step per
        // sample.
        let dt = 0.01;
        let poses: alloc::vec::Vec<Pose> = (0..50)
            .map(|k| {
                let t = k as f64 * dt;
                pose(
                    Quat::from_axis_angle(Vec3::new(0.0, 1.0, 0.2).normalized().unwrap(), 2.0 * t),
                    Vec3::new(5.0 * t, 3.0 - t, STANDARD_GRAVITY_M_S2 + 2.0 * t),
                )
            })
            .collect();
        let mut s = SwingSensitivity::start(0, &poses[0]);
        let (mut v, mut p, mut last) = ([[0.0; P]; 3], [[0.0; P]; 2], s.first);
        for k in 1..poses.len() {
            s.advance(&step(&poses[k - 1], &poses[k - 1].orientation.to_matrix().0, &poses[k]), dt, k, &poses[k]);
            let r = s.last;
            for row in 0..3 {
                for q in 0..P {
                    let v0 = v[row][q];
                    v[row][q] += 0.5 * dt * (last[row][q] + r[row][q]);
                    if row < 2 {
                        p[row][q] += 0.5 * dt * (v0 + v[row][q]);
                    }
                }
            }
            last = r;
        }
        let (v2, p2) = s.velocity_and_position();
        for (a, b) in v.iter().flatten().zip(v2.iter().flatten()) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + a.abs()), "{a} vs {b}");
        }
        for (a, b) in p.iter().flatten().zip(p2.iter().flatten()) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + a.abs()), "{a} vs {b}");
        }
        assert!(p.iter().flatten().any(|x| x.abs() > 1e-3));
    }
}
