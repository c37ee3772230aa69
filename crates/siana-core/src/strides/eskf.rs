//! Foot trajectory by an error-state Kalman filter with stance velocity
//! pseudo-measurements and a Rauch–Tung–Striebel smoother (`--method
//! gyro-zupt` and `kalman`).
//!
//! Nominal state: position p, velocity v (global frame G, Z up) and
//! orientation q (local → global, SPEC §2), propagated by strapdown
//! integration of the calibrated signals (trapezoidal in ω and in the
//! specific force). Error state (9): δp, δv and the attitude error δθ in G,
//! with `R_true = (I + [δθ]×) R̂` (Foxlin 2005; Skog et al. 2010, OpenShoe;
//! Solà 2017, "Quaternion kinematics for the error-state Kalman filter",
//! §7 with a global angular error):
//!
//! ```text
//! δp' = δv
//! δv' = −[f]× δθ + n_a        f = R̂ a, the global specific force
//! δθ' = n_ω
//! ```
//!
//! discretised to first order, `F = I + A Δt`, `Q = diag(0, q_v, σ_ω² Δt)` with
//! `q_v = σ_a² Δt + (κ ‖a_k − a_{k−1}‖ Δt)²`: white error plus the
//! uncertainty of integrating an acceleration that jumps between samples
//! (an impact, see [`KalmanSettings::acc_interpolation_error`]).
//! In stance ([`stance`](crate::stance)) a pseudo-measurement
//! `v = ω_G × (0, 0, h)` — the sensor rolling about its ground pivot, see
//! [`KalmanSettings::pivot_height_m`]; `v = 0` with h = 0 — with the
//! sample's own σ_v corrects all nine errors through their
//! correlations: velocity directly, tilt through `−[f]× δθ`, position
//! through `δv` (the smoothing drivers leave δp out, as their positions
//! are the smoothed velocity integrated:
//! `ZuptKalman::without_position_errors`). The update uses the Joseph form, so P stays symmetric
//! positive definite. Heading is unobservable (no magnetometer), which the
//! stride length — a horizontal distance — does not need.
//!
//! The filter runs forward over the recording; the RTS smoother (Rauch,
//! Tung & Striebel 1965) then runs backward, so each swing is corrected by
//! the stances on both sides. In error-state form, with `s_k` the smoothed
//! correction of the filtered state at k and `δ_k` the filter's update there:
//!
//! ```text
//! s_{N−1} = 0,   s_k = C_k (s_{k+1} + δ_{k+1}),   C_k = P_{k|k} F_kᵀ P_{k+1|k}⁻¹
//! ```
//!
//! The backward pass has a fixed lag: a sample is handed out once 20 s of
//! later samples have been filtered, which is all that reaches it in
//! practice ([`smoother`], where memory is
//! bounded by the lag, ≈ 5 MB at 400 Hz, not by the recording). [`driver::estimate_each`]
//! hands the smoothed samples to a callback in time order (the pipeline
//! reads strides off them as they come, [`readout::StrideReadout`]);
//! [`driver::estimate`] collects them into a [`FootTrajectory`]. [`ZuptKalman`]
//! alone is the causal, O(1)-memory forward filter.
//!
//! [`readout::StrideReadout`]: crate::strides::readout::StrideReadout

// The RTS smoother over a bounded window: part of this filter (it reads
// the forward pass's records).
pub mod smoother;
// The estimators over a recording: the forward filter and the smoother
// driven together (they use both, so neither imports them).
#[cfg(feature = "alloc")]
pub mod driver;

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use crate::error::CoreError;
use crate::math::{Quat, Vec3};
use crate::sensor::STANDARD_GRAVITY_M_S2;
use crate::stance::{Stance, StanceSettings};
#[cfg(feature = "alloc")]
use crate::strides::clipping::{ClipSettings, GyroClipping};
use crate::strides::declip::DeclipSettings;
#[cfg(test)]
use crate::strides::linalg::{identity, mul, mul_transposed, symmetrize, transpose};
use crate::strides::linalg::{cholesky, cholesky_solve, zeros, Mat};

/// Error-state size: δp, δv, δθ.
pub const N: usize = 9;
const P: usize = 0;
pub(crate) const V: usize = 3;
const TH: usize = 6;
/// The smoothed error states, δv and δθ (the filter's from [`V`] on):
/// what the smoother needs of each sample's covariance.
pub(crate) const M: usize = N - V;

/// Settings of the Kalman trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanSettings {
    pub stance: StanceSettings,
    /// Accelerometer error density σ_a, m/s²/√Hz. The PyShoe sensor's
    /// white noise is 0.002 (0.02 m/s² at 200 Hz); on a moving foot the
    /// error is dominated by vibration, impacts and scale error, so the
    /// default is 25× that. Stride length changes by < 1 cm over 0.02–0.3.
    pub acc_noise_m_s2: f64,
    /// Gyroscope error density σ_ω, rad/s/√Hz: 2.5× the white noise
    /// measured at rest (0.0008, from 0.008 rad/s at 200 Hz), for scale
    /// and misalignment error at swing rates. Insensitive over 0.0008–0.01.
    pub gyro_noise_rad_s: f64,
    /// Standard deviation of the initial tilt (from the rest's mean
    /// acceleration), rad.
    pub initial_tilt_rad: f64,
    /// κ: the integral of the acceleration over one step is uncertain by
    /// `κ·‖a_k − a_{k−1}‖·Δt` (dimensionless, ≤ ½). The trapezoid assumes
    /// the acceleration is linear between samples, which an impact shorter
    /// than the sample period breaks (a heel strike spans one 5 ms sample
    /// on gaitmap's recording, and hits the 16 g full scale); ½ is the
    /// worst case, any value between the two samples. Q_v grows by the
    /// square, so the smoother puts the velocity error found at the next
    /// stance where it was made. Chosen on both datasets: 0.05 takes most
    /// of the gaitmap gain (stride length RMSE 4.8 → 2.6 cm; 1.9 at 0.1)
    /// and leaves PyShoe within 0.1 cm (jogging median 2.3 → 2.4 cm; 2.8
    /// at 0.1).
    pub acc_interpolation_error: f64,
    /// Height of the sensor above the sole's contact point at foot-flat, m
    /// (0: the classic zero-velocity update). A foot in stance rolls over
    /// the heel and then over the metatarsal heads; either pivot is on the
    /// ground, so a sensor `h` above it moves horizontally at
    /// `ω_G × (0, 0, h)`. Its horizontal offset r from the pivot, which
    /// changes sign between the two rockers, adds `ω × r`: vertical for the
    /// pitch and roll, horizontal only through the yaw rate, small in stance
    /// (a turn pivots about the forefoot); both stay in the update's
    /// uncertainty. The stance update expects that velocity instead of zero.
    ///
    /// Default 8.6 cm, measured, not fitted to a stride score: the IMU's
    /// forward velocity at the stance-update samples over the forward pivot
    /// rate `(ω_G × ẑ)·x̂`, least squares through the origin, from the VICON
    /// track moved to the accelerometer (its lever arm fitted per trial,
    /// `xtask::lever`) on the 15 walking trials of **2017-11-22 alone**
    /// (per trial 6.1–12.7 cm): 8.58 cm with the previous 6.5 cm in the
    /// filter, 8.64 cm (26,229 update samples) with this default
    /// (`xtask::pivot`, `crates/xtask/tests/pivot_height.rs`). Measured the
    /// same way the other days read 10.0 cm (2017-11-27, jogging) and
    /// 11.5 cm (2017-12-15): a real shoe's roll puts the instep sensor
    /// higher above its rolling contact than the simulator's 6.5 cm shoe
    /// anatomy (the previous default). Judged on the days it was not
    /// measured on (docs/accuracy.md, "What was chosen on what data"); the
    /// simulator, whose shoe is 6.5 cm, is insensitive to it at running
    /// speeds (its sweep varies the sensor height 3–10 cm).
    pub pivot_height_m: f64,
    /// Clipped gyroscope peaks restored by their shape before integration
    /// ([`declip`](crate::strides::declip); its plateau detection also
    /// finds the clipped readings for [`clipping`](Self::clipping)).
    pub declip: DeclipSettings,
    /// Clipped gyroscope readings restored by physics: their missing
    /// rotation is attitude process noise ([`crate::strides::clipping`]).
    #[cfg(feature = "alloc")]
    pub clipping: ClipSettings,
    /// Run the RTS smoother after the forward filter.
    pub smooth: bool,
    /// The smoother's lag.
    pub smoother: SmootherSettings,
}

impl Default for KalmanSettings {
    fn default() -> Self {
        KalmanSettings {
            stance: StanceSettings::default(),
            acc_noise_m_s2: 0.05,
            gyro_noise_rad_s: 0.002,
            initial_tilt_rad: 0.01,
            acc_interpolation_error: 0.05,
            pivot_height_m: 0.086,
            declip: DeclipSettings {
                enabled: false,
                ..DeclipSettings::default()
            },
            #[cfg(feature = "alloc")]
            clipping: ClipSettings::default(),
            smooth: true,
            smoother: SmootherSettings::default(),
        }
    }
}

impl KalmanSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        self.stance.validate()?;
        self.smoother.validate()?;
        self.declip.validate()?;
        #[cfg(feature = "alloc")]
        self.clipping.validate()?;
        let positive = [
            ("kalman.acc_noise_m_s2", self.acc_noise_m_s2),
            ("kalman.gyro_noise_rad_s", self.gyro_noise_rad_s),
            ("kalman.initial_tilt_rad", self.initial_tilt_rad),
        ];
        CoreError::require_positive(&positive)?;
        if !(self.pivot_height_m.is_finite() && (0.0..=0.5).contains(&self.pivot_height_m)) {
            return Err(CoreError::setting(
                "kalman.pivot_height_m",
                "must be in [0, 0.5] m",
            ));
        }
        if !(self.acc_interpolation_error >= 0.0 && self.acc_interpolation_error <= 0.5) {
            return Err(CoreError::setting(
                "kalman.acc_interpolation_error",
                "must be in [0, 0.5]",
            ));
        }
        Ok(())
    }
}

/// The smoother's lag (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmootherSettings {
    /// How much of the recording after a sample reaches it, s: a sample is
    /// handed out once this much has been filtered past it. Largest change
    /// of a stride length against the whole-recording smoother, PyShoe (31
    /// trials, 17–56 s) and gaitmap, 616 strides: 28 mm at 2 s, 11 mm at
    /// 5 s, 2.2 mm at 10 s, 0.13 mm at 20 s, 0.05 mm at 30 s (without the clipping model; with
    /// it, whose yaw noise lets later stances tell more about the heading,
    /// 2.5 mm at 20 s: `crate::strides::clipping`); on a simulated
    /// 10-minute run (900 strides) 0.24 mm at 20 s. Memory grows in
    /// proportion to the lag (≈ 0.6 KB per sample of it; as its square
    /// root beyond `KEEP_RECORDS_UP_TO`, at twice the time).
    pub lookahead_s: f64,
}

impl Default for SmootherSettings {
    fn default() -> Self {
        SmootherSettings { lookahead_s: 20.0 }
    }
}

impl SmootherSettings {
    /// One backward pass after the whole recording.
    pub const WHOLE_RECORDING: SmootherSettings = SmootherSettings {
        lookahead_s: f64::INFINITY,
    };

    pub fn validate(&self) -> Result<(), CoreError> {
        if self.lookahead_s.is_nan() || self.lookahead_s < 0.0 {
            return Err(CoreError::setting(
                "kalman.smoother.lookahead_s",
                "must be a non-negative number of seconds",
            ));
        }
        Ok(())
    }
}

#[cfg(feature = "alloc")]
/// The whole-recording foot trajectory in G (yaw 0 at the initial rest, the
/// origin at the first sample), as [`driver::estimate`] collects it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FootTrajectory {
    pub orientation: Vec<Quat>,
    /// Gravity-free global acceleration, m/s².
    pub linear_acc_m_s2: Vec<Vec3>,
    pub velocity_m_s: Vec<Vec3>,
    pub position_m: Vec<Vec3>,
    pub stances: Vec<Stance>,
    /// Whether a zero-velocity update was applied at each sample.
    pub zero_velocity: Vec<bool>,
}

#[cfg(test)]
fn skew(v: Vec3) -> Mat<3, 3> {
    let [x, y, z] = v.0;
    [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]]
}

/// `exp(θ)`: the rotation by the rotation vector θ. Up to 0.1 rad (a
/// strapdown step at 400 Hz turns < 0.08 rad at 30 rad/s; a correction
/// far less) by the Taylor series of `cos(|θ|/2)` and `sin(|θ|/2)/|θ|` in
/// `h² = |θ|²/4` to `h⁸`, whose first term left out is below 3e-20 (far
/// under the 1.1e-16 of rounding): no square root, no sine, no division.
fn rotation_vector(theta: Vec3) -> Quat {
    let a2 = theta.dot(theta);
    if a2 <= 0.01 {
        let h2 = 0.25 * a2;
        let c = 1.0 - h2 / 2.0 * (1.0 - h2 / 12.0 * (1.0 - h2 / 30.0 * (1.0 - h2 / 56.0)));
        let s = 0.5 * (1.0 - h2 / 6.0 * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0 * (1.0 - h2 / 72.0))));
        Quat::new(c, s * theta.x(), s * theta.y(), s * theta.z())
    } else {
        Quat::from_axis_angle(theta, libm::sqrt(a2))
    }
}

fn slice3(dx: &[f64; N], at: usize) -> Vec3 {
    Vec3::new(dx[at], dx[at + 1], dx[at + 2])
}

/// The error-state model of one strapdown step: `F` and the diagonal of `Q`
/// from a [`Step`] (module doc).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepModel {
    dt_s: f64,
    /// Diagonal of Q per step, before the interpolation term.
    noise: [f64; N],
}

impl StepModel {
    pub(crate) fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The dense transition, for the tests' textbook oracles.
    #[cfg(test)]
    pub(crate) fn transition(&self, step: &Step) -> Mat<N, N> {
        transition(step.force_m_s2, self.dt_s)
    }

    /// The structured transition of one step.
    pub(crate) fn structure(&self, step: &Step) -> Transition {
        Transition::new(step.force_m_s2, self.dt_s)
    }

    /// Adds the step's attitude noise from clipping ([`Step::attitude_noise`])
    /// to the δθ block of a prior over the 9 states (S = 9) or (δv, δθ) (S = 6).
    pub(crate) fn add_attitude_noise<const S: usize>(&self, step: &Step, p: &mut Mat<S, S>) {
        let q = &step.attitude_noise;
        if q.iter().all(|&v| v == 0.0) {
            return;
        }
        let t = S - 3;
        let mut i = 0;
        for a in 0..3 {
            for b in a..3 {
                p[t + a][t + b] += q[i];
                if a != b {
                    p[t + b][t + a] += q[i];
                }
                i += 1;
            }
        }
    }

    /// Diagonal of Q for one step.
    pub(crate) fn noise(&self, step: &Step) -> [f64; N] {
        let mut q = self.noise;
        for qv in &mut q[V..V + 3] {
            *qv += step.extra_velocity_variance;
        }
        q
    }
}

/// Error-state transition `F = I + A Δt` for the global specific force `f`.
#[cfg(test)]
fn transition(f: Vec3, dt: f64) -> Mat<N, N> {
    let mut m = identity::<N>();
    let s = skew(f);
    for i in 0..3 {
        m[P + i][V + i] = dt;
        for j in 0..3 {
            m[V + i][TH + j] = -s[i][j] * dt;
        }
    }
    m
}

/// `F = I + A Δt` by its non-zero blocks: Δt I from δv into δp and
/// `G = −[f]× Δt` from δθ into δv (zero diagonal).
///
/// G is kept as `u = f Δt`, its three distinct magnitudes:
/// `G = [[0, u_z, −u_y], [−u_z, 0, u_x], [u_y, −u_x, 0]]`. The dense
/// `−[f]× Δt` has the same entries bit for bit (`−(−z)·Δt = z·Δt`, and
/// `(−y)·Δt = −(y·Δt)`: rounding is symmetric), and a product with a
/// negated entry added, `a + (−u)·x`, is `a − u·x` exactly (IEEE 754
/// defines the subtraction so), so [`row_times`](Self::row_times) and
/// [`transpose_apply`](Self::transpose_apply) give the dense entries' bits
/// with 3 multiplications to build G instead of 9 and no negations
/// (issue 21: G is built three times a sample, in the filter, the block
/// maps and the hand-out).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Transition {
    dt_s: f64,
    /// `f Δt`, m/s.
    force_dt: [f64; 3],
}

impl Transition {
    fn new(f: Vec3, dt: f64) -> Self {
        Transition {
            dt_s: dt,
            force_dt: [f.x() * dt, f.y() * dt, f.z() * dt],
        }
    }

    /// Row `i` of `G` times the column `(x0, x1, x2)`. `G = −[f]× Δt` is
    /// skew-symmetric, its diagonal zero (−0: `−s[i][i]·Δt` of
    /// [`skew`]'s 0), so each row has two terms, not three: the dense
    /// row's sum `(g_i0 x0 + g_i1 x1) + g_i2 x2` less its zero term, which
    /// adds ±0 and changes no bit but an exact zero's sign (issue 21: a
    /// third of the coupling's multiply-adds). With the entries of
    /// [`Transition`]: `g_01 x1 + g_02 x2 = u_z x1 − u_y x2`, and so on (a
    /// sum's terms swapped where the negative one comes first: addition
    /// commutes exactly).
    #[inline(always)]
    fn row_times(&self, i: usize, x0: f64, x1: f64, x2: f64) -> f64 {
        let [ux, uy, uz] = self.force_dt;
        match i {
            0 => uz * x1 - uy * x2,
            1 => ux * x2 - uz * x0,
            _ => uy * x0 - ux * x1,
        }
    }

    /// `x ← Fᵀ x` for the (δv, δθ) block of F (`x` over δv, δθ): adds
    /// `Gᵀ x_v` to the δθ part (`(Gᵀ x_v)_j = Σ_i g_ij x_i`, its zero
    /// term `g_jj x_j` left out as in [`row_times`](Self::row_times)):
    /// `g_10 x1 + g_20 x2 = u_y x2 − u_z x1`, and so on.
    #[inline(always)]
    pub(crate) fn transpose_apply(&self, x: &mut [f64; M]) {
        let [ux, uy, uz] = self.force_dt;
        let (x0, x1, x2) = (x[0], x[1], x[2]);
        x[3] += uy * x2 - uz * x1;
        x[4] += uz * x0 - ux * x2;
        x[5] += ux * x1 - uy * x0;
    }

    /// [`transpose_apply`](Self::transpose_apply) on every column of `rows`
    /// (a 6 × C matrix by rows, `rows[c][j]` entry c of column j): each
    /// column gets the same sums as [`transpose_apply`](Self::transpose_apply)
    /// gives it alone, the columns side by side (two at a time in the
    /// compiler's vector registers: issue 21, the block maps').
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // constant bounds: fully unrolled
    pub(crate) fn transpose_apply_rows<const C: usize>(&self, rows: &mut [[f64; C]; M]) {
        let [ux, uy, uz] = self.force_dt;
        for j in 0..C {
            let (x0, x1, x2) = (rows[0][j], rows[1][j], rows[2][j]);
            rows[3][j] += uy * x2 - uz * x1;
            rows[4][j] += uz * x0 - ux * x2;
            rows[5][j] += ux * x1 - uy * x0;
        }
    }

    /// `self` followed, one step back, by `earlier`: the transition of the
    /// two steps, as `Fᵀ_earlier Fᵀ_self = [[I, 0], [(G + G')ᵀ, I]]` over
    /// (δv, δθ) exactly and G is linear in `f Δt` (summed here, which
    /// rounds: `smoother::transfer`'s gain over a swing).
    #[inline(always)]
    pub(crate) fn absorb(&mut self, earlier: &Transition) {
        for (u, e) in self.force_dt.iter_mut().zip(&earlier.force_dt) {
            *u += e;
        }
    }

    /// `P ← F P Fᵀ + Q` (P symmetric) by blocks, the upper triangle
    /// computed and mirrored. With `A = F P` (rows: `A_p = P_p + Δt P_v`,
    /// `A_v = P_v + G P_θ`, `A_θ = P_θ`) and `P' = A Fᵀ` (columns: `·_p +
    /// Δt ·_v`, `·_v + ·_θ Gᵀ`, `·_θ`):
    ///
    /// ```text
    /// P'_θθ = P_θθ              P'_vθ = P_vθ + G P_θθ      P'_pθ = P_pθ + Δt P_vθ
    /// P'_vv = (P_vv + G P_θv) + P'_vθ Gᵀ
    /// P'_pv = (P_pv + Δt P_vv) + P'_pθ Gᵀ
    /// P'_pp = (P_pp + Δt P_vp) + Δt (P_pv + Δt P_vv)
    /// ```
    ///
    /// ≈ 100 multiply-adds instead of the dense products' 1,458 (G's zero
    /// diagonal skipped, [`row_times`](Self::row_times)); the same sums as
    /// the dense `F P Fᵀ` but for their order (a test holds them to
    /// rounding). Every new block is computed from the old P before any is
    /// written, so P is not copied. With [`PositionErrors::WithoutBlock`],
    /// `P_pp` is left as it is (see
    /// [`ZuptKalman::without_position_covariance`]), with
    /// [`PositionErrors::Without`] every δp row and column
    /// ([`ZuptKalman::without_position_errors`]); every other entry gets
    /// the same bits.
    ///
    /// Inlined into the filter's step (issue 21: the call and its
    /// argument copies).
    #[inline(always)]
    pub(crate) fn predict(&self, p: &mut Mat<N, N>, q: &[f64; N], position: PositionErrors) {
        // One loop body per case, each without a test per entry.
        match position {
            PositionErrors::Full => self.predict_blocks::<2>(p, q),
            PositionErrors::WithoutBlock => self.predict_blocks::<1>(p, q),
            PositionErrors::Without => self.predict_blocks::<0>(p, q),
        }
    }

    /// [`predict`](Self::predict), `POS` its `position` (2 full, 1 without
    /// the δp–δp block, 0 without δp).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // the indices are the formulas'
    fn predict_blocks<const POS: u8>(&self, p: &mut Mat<N, N>, q: &[f64; N]) {
        let d = self.dt_s;
        // (G X)[i][j] for the 3×3 block X of P at rows `r0`, column `c`.
        let g_col = |p: &Mat<N, N>, i: usize, r0: usize, c: usize| {
            self.row_times(i, p[r0][c], p[r0 + 1][c], p[r0 + 2][c])
        };
        // (X Gᵀ)[i][j] = Σ_m X[i][m] G[j][m]: row j of G times row i of X.
        let times_gt = |x: &[[f64; 3]; 3], i: usize, j: usize| {
            self.row_times(j, x[i][0], x[i][1], x[i][2])
        };
        let o: &Mat<N, N> = p;
        // Plain loops, not `array::from_fn`, whose closures the compiler
        // left as calls here.
        let (mut vt, mut pt, mut apv) = ([[0.0; 3]; 3], [[0.0; 3]; 3], [[0.0; 3]; 3]);
        for i in 0..3 {
            for j in 0..3 {
                vt[i][j] = o[V + i][TH + j] + g_col(o, i, TH, TH + j);
                if POS > 0 {
                    pt[i][j] = o[P + i][TH + j] + d * o[V + i][TH + j];
                    apv[i][j] = o[P + i][V + j] + d * o[V + i][V + j];
                }
            }
        }
        // P'_pv in full; the upper triangles (j ≥ i) of the symmetric blocks.
        let (mut pv, mut vv, mut pp) = ([[0.0; 3]; 3], [[0.0; 3]; 3], [[0.0; 3]; 3]);
        for i in 0..3 {
            if POS > 0 {
                for j in 0..3 {
                    pv[i][j] = apv[i][j] + times_gt(&pt, i, j);
                }
            }
            for j in i..3 {
                vv[i][j] = (o[V + i][V + j] + g_col(o, i, TH, V + j)) + times_gt(&vt, i, j);
                if POS > 1 {
                    pp[i][j] = (o[P + i][P + j] + d * o[V + i][P + j]) + d * apv[i][j];
                }
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                p[V + i][TH + j] = vt[i][j];
                p[TH + j][V + i] = vt[i][j];
                if POS > 0 {
                    p[P + i][TH + j] = pt[i][j];
                    p[TH + j][P + i] = pt[i][j];
                    p[P + i][V + j] = pv[i][j];
                    p[V + j][P + i] = pv[i][j];
                }
            }
            for j in i..3 {
                p[V + i][V + j] = vv[i][j];
                p[V + j][V + i] = vv[i][j];
                if POS > 1 {
                    p[P + i][P + j] = pp[i][j];
                    p[P + j][P + i] = pp[i][j];
                }
            }
        }
        let first = if POS > 1 { 0 } else { V };
        for (i, qi) in q.iter().enumerate().skip(first) {
            p[i][i] += qi;
        }
    }
}

/// `F P Fᵀ + Q` for a dense F, as `(F (F P)ᵀ)ᵀ` (P symmetric): the tests'
/// oracle for [`Transition::predict`].
#[cfg(test)]
pub(crate) fn predict<const S: usize>(f: &Mat<S, S>, p: &Mat<S, S>, q: &[f64; S]) -> Mat<S, S> {
    let mut out = transpose(&mul(f, &transpose(&mul(f, p))));
    for (i, qi) in q.iter().enumerate() {
        out[i][i] += qi;
    }
    symmetrize(&mut out);
    out
}

/// Adds an error-state correction to a nominal state.
pub(crate) fn inject(p: &mut Vec3, v: &mut Vec3, q: &mut Quat, dx: &[f64; N]) {
    *p += slice3(dx, P);
    let mut motion = [0.0; M];
    motion.copy_from_slice(&dx[V..]);
    inject_motion(v, q, &motion);
}

/// [`inject`]'s velocity and attitude part: adds the correction
/// `(δv, δθ)` to `v` and `q` (the smoother's hand-out, whose positions are
/// its own: issue 21, no zero δp added to a position then overwritten,
/// inlined there instead of a call with a 9-entry correction built).
#[inline(always)]
pub(crate) fn inject_motion(v: &mut Vec3, q: &mut Quat, dx: &[f64; M]) {
    *v += motion3(dx, V);
    *q = rotation_vector(motion3(dx, TH)).mul(*q).normalized();
}

/// [`slice3`] of a motion correction (the error state from [`V`] on), `at`
/// indexing the whole error state.
#[inline(always)]
fn motion3(dx: &[f64; M], at: usize) -> Vec3 {
    let at = at - V;
    Vec3::new(dx[at], dx[at + 1], dx[at + 2])
}

/// The forward error-state filter: one call per sample, O(1) memory (the
/// on-device part of the method).
#[derive(Debug, Clone)]
pub struct ZuptKalman {
    model: StepModel,
    pub position_m: Vec3,
    pub velocity_m_s: Vec3,
    pub orientation: Quat,
    covariance: Mat<N, N>,
    /// κ of [`KalmanSettings::acc_interpolation_error`].
    interpolation_error: f64,
    /// Specific force of the last sample in G, for the trapezoid.
    last_force: Vec3,
    last_acc: Vec3,
    last_gyro: Vec3,
    /// The gain of the last stance update (zero if its S was not positive
    /// definite), for the smoother: a record takes it only at a sample with
    /// an update ([`record_into`](Self::record_into)), so a step leaves it
    /// as it is (issue 21: resetting it every step and copying its 168
    /// bytes into every record cost ≈ 40 instructions a sample).
    stance_gain: StanceGain,
    /// How much of δp the filter carries
    /// ([`without_position_covariance`](Self::without_position_covariance),
    /// [`without_position_errors`](Self::without_position_errors)).
    position: PositionErrors,
}

/// How much of the position error δp a [`ZuptKalman`] carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PositionErrors {
    /// All of P, the position corrected at each stance update.
    Full,
    /// All but P's δp–δp block, which nothing else reads.
    WithoutBlock,
    /// None: P's δp rows and columns are left at their start and an update
    /// corrects no position (the smoothing drivers': they integrate the
    /// smoothed velocity, which needs no δp).
    Without,
}

/// What the smoother's backward pass needs of a stance update at one
/// sample ([`smoother`]: the modified Bryson–Frazier recursion): the
/// (δv, δθ) columns of `Kᵀ = S⁻¹ H P⁻` and the weighted innovation
/// `S⁻¹ y`. A sample without an update has none (its record's is stale,
/// [`Record::stance_gain`]): the backward step through it is the
/// transition alone.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct StanceGain {
    /// Row i: the gains of velocity axis i's measurement on (δv, δθ).
    pub(crate) gain_t: [[f64; M]; 3],
    /// `S⁻¹ y`, m/s per (m/s)² (the innovation over its covariance).
    pub(crate) weighted_innovation: [f64; 3],
}

/// What the error-state transition of one strapdown step depends on, kept
/// for the smoother.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Step {
    /// Global specific force over the step, m/s².
    force_m_s2: Vec3,
    /// Interpolation variance added to Q's velocity block, m²/s².
    extra_velocity_variance: f64,
    /// Attitude variance of clipped readings added to Q's δθ block, rad²
    /// (upper triangle xx, xy, xz, yy, yz, zz; [`crate::strides::clipping`]).
    attitude_noise: [f64; 6],
}

#[cfg(test)]
impl Step {
    /// The global specific force over the step, m/s² (what a record keeps
    /// of it).
    pub(crate) fn force_m_s2(&self) -> Vec3 {
        self.force_m_s2
    }
}

impl ZuptKalman {
    /// A filter at rest at the origin with orientation `q0`, whose first
    /// sample is `(acc, gyr)`.
    pub fn new(
        settings: &KalmanSettings,
        sample_rate_hz: f64,
        q0: Quat,
        acc_m_s2: Vec3,
        gyr_rad_s: Vec3,
    ) -> Result<Self, CoreError> {
        settings.validate()?;
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(CoreError::setting("rate", "must be a positive number"));
        }
        let dt_s = 1.0 / sample_rate_hz;
        let mut covariance = zeros::<N, N>();
        let tilt2 = settings.initial_tilt_rad * settings.initial_tilt_rad;
        for i in 0..3 {
            // Position and velocity start known (origin, at rest); the
            // heading is yaw 0 by definition. Small variances keep P
            // positive definite.
            covariance[P + i][P + i] = 1e-6;
            covariance[V + i][V + i] = 1e-6;
            covariance[TH + i][TH + i] = if i < 2 { tilt2 } else { 1e-6 };
        }
        let qa = settings.acc_noise_m_s2 * settings.acc_noise_m_s2 * dt_s;
        let qw = settings.gyro_noise_rad_s * settings.gyro_noise_rad_s * dt_s;
        // A tiny position noise keeps P_{k+1|k} invertible for the smoother.
        let noise = [1e-12, 1e-12, 1e-12, qa, qa, qa, qw, qw, qw];
        let q0 = q0.normalized();
        Ok(ZuptKalman {
            model: StepModel { dt_s, noise },
            position_m: Vec3::ZERO,
            velocity_m_s: Vec3::ZERO,
            orientation: q0,
            covariance,
            interpolation_error: settings.acc_interpolation_error,
            last_force: q0.rotate(acc_m_s2),
            last_acc: acc_m_s2,
            last_gyro: gyr_rad_s,
            stance_gain: StanceGain::default(),
            position: PositionErrors::Full,
        })
    }

    /// The filter without the δp–δp block of P, which is left at its
    /// start. Nothing else reads it: δp enters no measurement and no other
    /// row of F, the gain's δp rows are `P_pv S⁻¹`, and the Joseph update
    /// and the prediction of every other block read `P_pv`, `P_pθ` and the
    /// (δv, δθ) block only (module doc), so every estimate, update, record
    /// and smoothed sample has the same bits; only
    /// [`covariance`](Self::covariance)'s δp–δp block is stale. The
    /// drivers use it (issue 21: 6 of the prediction's 45 distinct entries
    /// and their stores, and 6 of the stance update's).
    pub(crate) fn without_position_covariance(mut self) -> Self {
        self.position = PositionErrors::WithoutBlock;
        self
    }

    /// The filter without the position error δp at all: P's δp rows and
    /// columns stay at their start, a stance update leaves the position as
    /// predicted (the update's δp part, [`Record::position_update_m`], is
    /// zero). Velocity, attitude, their covariance and the stance gains
    /// have the full filter's bits (δp enters none of them); the position
    /// is the strapdown integral of the filtered velocity alone. For the
    /// smoothing drivers, whose positions are the smoothed velocity
    /// integrated from the filter's predicted steps
    /// (`smoother::hand_out`: `p̂⁻_{k+1} − p̂_k` is the same step with or
    /// without the position's corrections, up to the rounding of the
    /// absolute positions it is taken from). Issue 21: the prediction's
    /// `P_pv` and `P_pθ` (≈ 40 multiply-adds and 36 stores a sample) and
    /// the update's δp rows.
    #[cfg(feature = "alloc")]
    pub(crate) fn without_position_errors(mut self) -> Self {
        self.position = PositionErrors::Without;
        self
    }

    /// The step model, for the smoother.
    pub(crate) fn model(&self) -> StepModel {
        self.model
    }

    /// The record of the sample just filtered, reached by a step with the
    /// specific force `force_m_s2` and
    /// corrected by `update` (the tests'; the drivers write theirs in place,
    /// [`record_into`](Self::record_into)).
    #[cfg(test)]
    pub(crate) fn record(&self, force_m_s2: Vec3, update: [f64; N], zero_velocity: bool) -> Record {
        self.record_with(force_m_s2, slice3(&update, P), zero_velocity)
    }

    /// [`record`](Self::record) from the update's position part alone.
    pub(crate) fn record_with(
        &self,
        force_m_s2: Vec3,
        position_update_m: Vec3,
        zero_velocity: bool,
    ) -> Record {
        Record {
            position_m: self.position_m,
            velocity_m_s: self.velocity_m_s,
            orientation: self.orientation,
            covariance: {
                let mut c = [[0.0; M]; M];
                for (c, p) in c.iter_mut().zip(&self.covariance[V..]) {
                    c.copy_from_slice(&p[V..]);
                }
                c
            },
            force_m_s2,
            position_update_m,
            stance_gain: match zero_velocity {
                true => self.stance_gain,
                false => StanceGain::default(),
            },
            zero_velocity,
        }
    }

    /// [`record_with`](Self::record_with) written into `out` field by
    /// field, in place (issue 21: building the 592-byte record and
    /// returning it cost two copies of it a sample), but for the stance
    /// gain, written only at a sample with an update: without one, `out`'s
    /// is left as it was, which nothing reads ([`Record::stance_gain`]).
    pub(crate) fn record_into(
        &self,
        out: &mut Record,
        force_m_s2: Vec3,
        position_update_m: Vec3,
        zero_velocity: bool,
    ) {
        out.position_m = self.position_m;
        out.velocity_m_s = self.velocity_m_s;
        out.orientation = self.orientation;
        for (c, p) in out.covariance.iter_mut().zip(&self.covariance[V..]) {
            c.copy_from_slice(&p[V..]);
        }
        out.force_m_s2 = force_m_s2;
        out.position_update_m = position_update_m;
        if zero_velocity {
            out.stance_gain = self.stance_gain;
        }
        out.zero_velocity = zero_velocity;
    }

    /// The error-state covariance P (δp, δv, δθ); its δp–δp block is the
    /// start's in a filter made
    /// `without_position_covariance`
    /// (the drivers').
    pub fn covariance(&self) -> &Mat<N, N> {
        &self.covariance
    }

    #[cfg(feature = "alloc")]
    /// Strapdown step to the next sample `(acc, gyr)`.
    pub fn propagate(&mut self, acc_m_s2: Vec3, gyr_rad_s: Vec3) -> Step {
        self.propagate_clipped(acc_m_s2, gyr_rad_s, None)
    }

    /// [`propagate`](Self::propagate) to sample `k` of a recording whose
    /// clipped readings are `clipping`: their missing rotation is added to
    /// the attitude's process noise ([`crate::strides::clipping`]).
    /// Inlined into the drivers' step (issue 21: the call, its saved
    /// registers and the returned [`Step`]'s unread stores cost ≈ 40
    /// instructions a sample).
    #[cfg(feature = "alloc")]
    #[inline(always)]
    pub fn propagate_clipped(
        &mut self,
        acc_m_s2: Vec3,
        gyr_rad_s: Vec3,
        clipping: Option<(&GyroClipping, usize)>,
    ) -> Step {
        let dt = self.model.dt_s;
        let w = (self.last_gyro + gyr_rad_s) * 0.5;
        let q_next = self.orientation.mul(rotation_vector(w * dt)).normalized();
        let f_next = q_next.rotate(acc_m_s2);
        let force = (self.last_force + f_next) * 0.5;
        let a = force - Vec3::Z * STANDARD_GRAVITY_M_S2;
        self.position_m += self.velocity_m_s * dt + a * (0.5 * dt * dt);
        self.velocity_m_s += a * dt;
        self.orientation = q_next;
        let sd = self.interpolation_error * (acc_m_s2 - self.last_acc).norm() * dt;
        let attitude_noise = match clipping {
            Some((c, k)) => c.attitude_noise(k, q_next, dt),
            None => [0.0; 6],
        };
        let step = Step {
            force_m_s2: force,
            extra_velocity_variance: sd * sd,
            attitude_noise,
        };
        self.model.structure(&step).predict(
            &mut self.covariance,
            &self.model.noise(&step),
            self.position,
        );
        // Without clipping the attitude noise is zero: nothing to add.
        if clipping.is_some() {
            self.model.add_attitude_noise(&step, &mut self.covariance);
        }
        self.last_force = f_next;
        self.last_acc = acc_m_s2;
        self.last_gyro = gyr_rad_s;
        step
    }

    /// Zero-velocity pseudo-measurement with standard deviation `sigma_m_s`
    /// (H selects δv: `S = P_vv + σ² I`, `K = P Hᵀ S⁻¹`, innovation `−v`).
    /// Returns the error-state correction it applied (zero if S were not
    /// positive definite, which a valid σ > 0 rules out).
    pub fn zero_velocity(&mut self, sigma_m_s: f64) -> [f64; N] {
        self.stance_velocity(Vec3::ZERO, sigma_m_s)
    }

    /// The stance velocity of a sensor `h` above its rolling foot's ground
    /// pivot, `ω_G × (0, 0, h)` for the body rate `gyr_rad_s` (see
    /// [`KalmanSettings::pivot_height_m`]), in the filter's current
    /// orientation.
    pub fn pivot_velocity(&self, gyr_rad_s: Vec3, h_m: f64) -> Vec3 {
        let w = self.orientation.rotate(gyr_rad_s);
        let [x, y] = crate::stance::pivot_velocity_xy([w.x(), w.y()], h_m);
        Vec3::new(x, y, 0.0)
    }

    /// Velocity pseudo-measurement `v = expected` with standard deviation
    /// `sigma_m_s` per axis (as [`zero_velocity`](Self::zero_velocity),
    /// innovation `expected − v`). `expected` is taken as known: its
    /// dependence on the attitude error, ≤ |ω|·h·|δθ| ≈ 2.5 rad/s · 8.6 cm ·
    /// 0.01 rad ≈ 2 mm/s in stance, is left out of H.
    pub fn stance_velocity(&mut self, expected: Vec3, sigma_m_s: f64) -> [f64; N] {
        let cov = &self.covariance;
        let r = sigma_m_s * sigma_m_s;
        let mut s = zeros::<3, 3>();
        for i in 0..3 {
            for j in 0..3 {
                s[i][j] = cov[V + i][V + j];
            }
            s[i][i] += r;
        }
        let Some(l) = cholesky(&s) else {
            self.stance_gain = StanceGain::default();
            return [0.0; N];
        };
        let v = expected - self.velocity_m_s;
        let y = [v.x(), v.y(), v.z()];

        // Kᵀ from S Kᵀ = H P, column by column (each column's solve is its
        // own: the same bits for any set of columns). Without δp its
        // columns are read by nothing and left zero (issue 21: a third of
        // the solve).
        // Without δp the innovation is solved beside them, one more column
        // of the same solve (issue 21: a second call cost ≈ 70
        // instructions an update).
        let mut kt = zeros::<3, N>();
        let weighted = match self.position {
            PositionErrors::Without => {
                let mut hp = zeros::<3, { M + 1 }>();
                for ((h, c), yi) in hp.iter_mut().zip(&cov[V..V + 3]).zip(y) {
                    h[..M].copy_from_slice(&c[V..]);
                    h[M] = yi;
                }
                let solved = cholesky_solve(&l, &hp);
                for (k, solved) in kt.iter_mut().zip(&solved) {
                    k[V..].copy_from_slice(&solved[..M]);
                }
                solved.map(|row| [row[M]])
            }
            _ => {
                let mut hp = zeros::<3, N>();
                hp.copy_from_slice(&cov[V..V + 3]);
                kt = cholesky_solve(&l, &hp);
                cholesky_solve(&l, &[[y[0]], [y[1]], [y[2]]])
            }
        };
        // Plain loops, not `array::from_fn` (its closures were left as
        // calls); the sums in the same order.
        let mut gain_t = [[0.0; M]; 3];
        for (g, k) in gain_t.iter_mut().zip(&kt) {
            g.copy_from_slice(&k[V..]);
        }
        self.stance_gain = StanceGain {
            gain_t,
            weighted_innovation: [weighted[0][0], weighted[1][0], weighted[2][0]],
        };
        // Without δp its rows and columns of P are not read nor written,
        // and the update's δp part is zero.
        let first = match self.position {
            PositionErrors::Without => V,
            _ => P,
        };
        let mut dx = [0.0; N];
        for (r_, d) in dx.iter_mut().enumerate().skip(first) {
            *d = (0..3).map(|i| kt[i][r_] * y[i]).sum();
        }
        // The covariance by the Joseph form, in place.
        match self.position {
            PositionErrors::Full => joseph::<2>(&mut self.covariance, &kt, r),
            PositionErrors::WithoutBlock => joseph::<1>(&mut self.covariance, &kt, r),
            PositionErrors::Without => joseph::<0>(&mut self.covariance, &kt, r),
        }
        inject(
            &mut self.position_m,
            &mut self.velocity_m_s,
            &mut self.orientation,
            &dx,
        );
        dx
    }
}

/// The Joseph form `P = (I − KH) P (I − KH)ᵀ + K R Kᵀ` in place from `Kᵀ`
/// ([`ZuptKalman::stance_velocity`]), by its structure: H selects δv, so
/// `X = (I − KH) P = P − K (H P)` with `H P` the δv rows of P, and
/// `X (I − KH)ᵀ = X − (X Hᵀ) Kᵀ` with `X Hᵀ` the δv columns of X; the
/// upper triangle, mirrored (the dense products' sums but for their
/// order, at a quarter of the multiply-adds). Every entry but, with `POS`
/// 1, the δp–δp block, with `POS` 0 every δp row and column, is written
/// ([`PositionErrors`]); X is computed over the rows and columns from
/// `first` (0, or δv's without δp), a constant, so its loops unroll.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // the indices are the formulas'
fn joseph<const POS: u8>(p: &mut Mat<N, N>, kt: &Mat<3, N>, r: f64) {
    let first = if POS == 0 { V } else { P };
    let mut x: Mat<N, N> = zeros();
    for row in first..N {
        for col in first..N {
            x[row][col] = p[row][col]
                - ((kt[0][row] * p[V][col] + kt[1][row] * p[V + 1][col])
                    + kt[2][row] * p[V + 2][col]);
        }
    }
    // X holds all the update reads of P: P is written in place.
    for row in first..N {
        let from = if POS == 1 && row < V { V } else { row };
        for col in from..N {
            let back = (x[row][V] * kt[0][col] + x[row][V + 1] * kt[1][col])
                + x[row][V + 2] * kt[2][col];
            let noise =
                (kt[0][row] * kt[0][col] + kt[1][row] * kt[1][col]) + kt[2][row] * kt[2][col];
            let c = (x[row][col] - back) + r * noise;
            p[row][col] = c;
            p[col][row] = c;
        }
    }
}

/// One sample of the smoothed foot trajectory in G.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    pub orientation: Quat,
    /// Gravity-free global acceleration, m/s².
    pub linear_acc_m_s2: Vec3,
    pub velocity_m_s: Vec3,
    pub position_m: Vec3,
    /// Whether a zero-velocity update was applied at this sample.
    pub zero_velocity: bool,
}

/// The filter's nominal state and what the backward pass needs of one
/// sample.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Record {
    pub position_m: Vec3,
    pub velocity_m_s: Vec3,
    pub orientation: Quat,
    /// The (δv, δθ) block of P_{k|k}, all the smoother needs.
    pub covariance: Mat<M, M>,
    /// The global specific force of the step into this sample (zero for
    /// the first): F's δθ → δv coupling, all the backward pass needs of
    /// the step.
    pub force_m_s2: Vec3,
    /// The position part of the correction the update at this sample
    /// applied (zero if none): the filter's prediction is the position
    /// less it.
    pub position_update_m: Vec3,
    /// The gain of that update, for the backward pass and the length SD;
    /// meaningful only with [`zero_velocity`](Self::zero_velocity) (the
    /// drivers leave a record slot's earlier gain in place without an
    /// update, [`ZuptKalman::record_into`]: both readers look at it only
    /// at an update).
    pub stance_gain: StanceGain,
    pub zero_velocity: bool,
}

#[cfg(feature = "alloc")]
impl FootTrajectory {
    /// Sample `k`, if every series has it.
    pub fn sample(&self, k: usize) -> Option<TrajectorySample> {
        Some(TrajectorySample {
            orientation: *self.orientation.get(k)?,
            linear_acc_m_s2: *self.linear_acc_m_s2.get(k)?,
            velocity_m_s: *self.velocity_m_s.get(k)?,
            position_m: *self.position_m.get(k)?,
            zero_velocity: *self.zero_velocity.get(k)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series form of `exp(θ)` is the trigonometric one to rounding,
    /// from 1e-9 rad to its 0.1 rad bound (measured ≤ 6.9e-18 per
    /// component; bound 4.4e-16: two ulp), and a unit quaternion.
    #[test]
    fn small_rotations_by_series_are_the_trigonometric_ones() {
        let mut worst = 0.0_f64;
        for k in 0..=1000 {
            let angle = 1e-9 * libm::pow(1e8, k as f64 / 1000.0);
            let axis = Vec3::new(0.3, -0.5, 0.81).normalized().unwrap();
            let got = rotation_vector(axis * angle);
            let want = Quat::from_axis_angle(axis, angle);
            for (g, w) in got.0.iter().zip(want.0) {
                worst = worst.max((g - w).abs());
            }
            assert!((got.norm() - 1.0).abs() < 4.4e-16, "{angle}");
        }
        assert!(worst <= 4.4e-16, "worst {worst:e}");
    }

    /// A symmetric positive definite P with no zero entries.
    fn test_covariance() -> Mat<N, N> {
        core::array::from_fn(|i| {
            core::array::from_fn(|j| {
                let base = 1e-3 / (1.0 + (i as f64 - j as f64).abs());
                if i == j {
                    base * (2.0 + i as f64)
                } else {
                    base * 0.3
                }
            })
        })
    }

    /// Largest entry of |a − b| over the largest entry of |b|.
    fn relative_gap(a: &Mat<N, N>, b: &Mat<N, N>) -> f64 {
        let scale = b.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
        let gap = a
            .iter()
            .flatten()
            .zip(b.iter().flatten())
            .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
        gap / scale
    }

    /// The block prediction is the dense `F P Fᵀ + Q` summed in another
    /// order: equal to the rounding of a few additions (measured 2.7e-18 of
    /// the largest entry; bound: a few ulp, 1e-16), and exactly symmetric.
    #[test]
    fn block_prediction_is_the_dense_one() {
        let dt = 1.0 / 400.0;
        let force = Vec3::new(3.1, -7.25, 11.5);
        let p = test_covariance();
        let q = [1e-12, 1e-12, 1e-12, 6e-6, 6e-6, 6e-6, 1e-8, 1e-8, 1e-8];
        let mut got = p;
        Transition::new(force, dt).predict(&mut got, &q, PositionErrors::Full);
        let want = predict(&transition(force, dt), &p, &q);
        let gap = relative_gap(&got, &want);
        assert!(gap < 1e-16, "relative gap {gap:e}");
        assert_eq!(got, transpose(&got));
    }

    /// [`Transition`]'s G from `f Δt` is the dense `−[f]× Δt` bit for bit:
    /// its row and column products are the dense entries' two-term sums,
    /// in their order, on seeded forces and vectors over ten decades
    /// (signed zeros among them).
    #[test]
    fn the_coupling_is_the_dense_ones_bit_for_bit() {
        let mut next = crate::xorshift64(0x9e37_79b9_7f4a_7c15_u64);
        let mut value = || {
            let u = next();
            match u % 9 {
                0 => 0.0,
                1 => -0.0,
                _ => ((u >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * libm::pow(10.0, ((u >> 4) % 10) as f64 - 3.0),
            }
        };
        let dt = 1.0 / 400.0;
        for _ in 0..20_000 {
            let f = Vec3::new(value(), value(), value());
            let x: [f64; M] = core::array::from_fn(|_| value());
            let dense = transition(f, dt);
            let g = |i: usize, j: usize| dense[V + i][TH + j];
            let t = Transition::new(f, dt);
            let bits = |v: f64| v.to_bits();
            // Rows of G times x_v (the prediction's products).
            let rows = [g(0, 1) * x[1] + g(0, 2) * x[2], g(1, 0) * x[0] + g(1, 2) * x[2], g(2, 0) * x[0] + g(2, 1) * x[1]];
            for (i, want) in rows.iter().enumerate() {
                assert_eq!(bits(t.row_times(i, x[0], x[1], x[2])), bits(*want), "row {i} {f:?} {x:?}");
            }
            // Fᵀ x (the smoother's step back).
            let mut want = x;
            want[3] += g(1, 0) * x[1] + g(2, 0) * x[2];
            want[4] += g(0, 1) * x[0] + g(2, 1) * x[2];
            want[5] += g(0, 2) * x[0] + g(1, 2) * x[1];
            let mut got = x;
            t.transpose_apply(&mut got);
            assert_eq!(got.map(bits), want.map(bits), "{f:?} {x:?}");
        }
    }

    /// Seeded noise uniform on [−0.5, 0.5) for the lean-filter tests
    /// (`crate::xorshift64`, the same sequence for each test).
    fn centred_unit_noise() -> impl FnMut() -> f64 {
        let mut next = crate::xorshift64(0x2545_f491_4f6c_dd1d_u64);
        move || (next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    /// A filter without P's δp–δp block is the full filter bit for bit in
    /// everything else: states, the rest of P, and the stance gains, over
    /// swings and stance updates (foot-like inputs, seeded).
    #[test]
    fn the_filter_without_the_position_block_has_the_same_bits() {
        let settings = KalmanSettings::default();
        let new = || {
            ZuptKalman::new(&settings, 400.0, Quat::IDENTITY, Vec3::Z * 9.81, Vec3::ZERO).unwrap()
        };
        let (mut full, mut lean) = (new(), new().without_position_covariance());
        let mut unit = centred_unit_noise();
        for k in 0..4000 {
            let stance = k % 400 < 120;
            let (a, w) = if stance { (0.1, 0.05) } else { (30.0, 8.0) };
            let acc = Vec3::new(unit() * a, unit() * a, 9.81 + unit() * a);
            let gyr = Vec3::new(unit() * w, unit() * w, unit() * w);
            let (sf, sl) = (full.propagate(acc, gyr), lean.propagate(acc, gyr));
            assert_eq!(sf, sl);
            if stance {
                let expected = full.pivot_velocity(gyr, 0.086);
                assert_eq!(full.stance_velocity(expected, 0.02), lean.stance_velocity(expected, 0.02));
            }
            assert_eq!(full.stance_gain, lean.stance_gain);
            assert_eq!(
                (full.position_m, full.velocity_m_s, full.orientation),
                (lean.position_m, lean.velocity_m_s, lean.orientation)
            );
            for i in 0..N {
                for j in 0..N {
                    if i >= V || j >= V {
                        assert_eq!(full.covariance[i][j].to_bits(), lean.covariance[i][j].to_bits());
                    }
                }
            }
        }
        // The full filter's position block moved; the lean one's did not.
        assert!(full.covariance[P][P] > 1e-6);
        assert_eq!(lean.covariance[P][P], 1e-6);
    }

    /// A filter without δp is the full filter bit for bit in velocity,
    /// attitude, their covariance, the stance gains and the updates'
    /// (δv, δθ) parts; its updates correct no position, so its position is
    /// the full filter's less the sum of the full filter's position
    /// corrections (to the rounding of positions of a few metres summed
    /// over 4000 steps: measured 2.2e-15 m; bound 1e-12 m, a rounding of
    /// ≈ 1e-16 m per step and sum).
    #[test]
    fn the_filter_without_position_errors_has_the_same_bits_but_position() {
        let settings = KalmanSettings::default();
        let new = || {
            ZuptKalman::new(&settings, 400.0, Quat::IDENTITY, Vec3::Z * 9.81, Vec3::ZERO).unwrap()
        };
        let (mut full, mut lean) = (new(), new().without_position_errors());
        let mut unit = centred_unit_noise();
        let (mut corrections, mut worst, mut updates) = (Vec3::ZERO, 0.0_f64, 0);
        for k in 0..4000 {
            let stance = k % 400 < 120;
            let (a, w) = if stance { (0.1, 0.05) } else { (30.0, 8.0) };
            let acc = Vec3::new(unit() * a, unit() * a, 9.81 + unit() * a);
            let gyr = Vec3::new(unit() * w, unit() * w, unit() * w);
            assert_eq!(full.propagate(acc, gyr), lean.propagate(acc, gyr));
            if stance {
                let expected = full.pivot_velocity(gyr, 0.086);
                let (df, dl) = (full.stance_velocity(expected, 0.02), lean.stance_velocity(expected, 0.02));
                assert_eq!(dl[..V], [0.0; 3]);
                assert_eq!(df[V..].iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                           dl[V..].iter().map(|v| v.to_bits()).collect::<Vec<_>>());
                corrections += slice3(&df, P);
                updates += usize::from(df[P] != 0.0);
                assert_eq!(full.stance_gain, lean.stance_gain);
            }
            assert_eq!(
                (full.velocity_m_s, full.orientation),
                (lean.velocity_m_s, lean.orientation)
            );
            worst = worst.max((full.position_m - corrections - lean.position_m).norm());
            for i in V..N {
                for j in V..N {
                    assert_eq!(full.covariance[i][j].to_bits(), lean.covariance[i][j].to_bits());
                }
            }
        }
        assert!(updates > 1000, "the full filter corrected positions ({updates} updates)");
        assert!(corrections.norm() > 1e-6, "corrections {corrections:?}");
        assert!(worst < 1e-12, "position gap {worst:e} m");
    }

    /// The structured Joseph update is the dense Joseph form
    /// `(I − KH) P (I − KH)ᵀ + K R Kᵀ` to rounding (measured 8.7e-17 of the
    /// largest entry; bound 1e-15: a few ulp of the sums), and symmetric.
    #[test]
    fn structured_joseph_update_is_the_dense_one() {
        let settings = KalmanSettings::default();
        let mut f = ZuptKalman::new(&settings, 400.0, Quat::IDENTITY, Vec3::Z, Vec3::ZERO).unwrap();
        f.covariance = test_covariance();
        f.velocity_m_s = Vec3::new(0.02, -0.01, 0.005);
        let (p, sigma) = (f.covariance, 0.01);
        f.stance_velocity(Vec3::ZERO, sigma);
        // The dense oracle: K from S = H P Hᵀ + R, Joseph by dense products.
        let r = sigma * sigma;
        let mut s = zeros::<3, 3>();
        for i in 0..3 {
            for j in 0..3 {
                s[i][j] = p[V + i][V + j];
            }
            s[i][i] += r;
        }
        let l = cholesky(&s).unwrap();
        let mut hp = zeros::<3, N>();
        hp.copy_from_slice(&p[V..V + 3]);
        let kt = cholesky_solve(&l, &hp);
        let mut ikh = identity::<N>();
        for (row, ikh_row) in ikh.iter_mut().enumerate() {
            for i in 0..3 {
                ikh_row[V + i] -= kt[i][row];
            }
        }
        let mut want = mul_transposed(&mul(&ikh, &p), &ikh);
        for (row, w) in want.iter_mut().enumerate() {
            for (col, c) in w.iter_mut().enumerate() {
                *c += r * (0..3).map(|i| kt[i][row] * kt[i][col]).sum::<f64>();
            }
        }
        symmetrize(&mut want);
        let gap = relative_gap(&f.covariance, &want);
        assert!(gap < 1e-15, "relative gap {gap:e}");
        assert_eq!(f.covariance, transpose(&f.covariance));
    }
}
