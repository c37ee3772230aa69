//! The accelerometer offset across gravity from the velocity closure of
//! the strides chained in one frame from the standing rest: no flat foot
//! at mid-stance (issue 18: the running strides the flat-ended fit of
//! [`gait`](super::gait) gives nothing on).
//!
//! Between two consecutive mid-stances `a` and `z` the true specific
//! force, turned by the gyro into the rest's frame (`Q(t)`, run on from
//! the rest through every stride and every gap between them), integrates
//! to gravity and the change of velocity: `∫_k Q f dt = T_k G + v_z − v_a`.
//! In the rest's frame gravity is what the rest read less the offset,
//! `ā − o`, up to its length (the scale and the offset along gravity, one
//! unknown λ along ĝ = ā/‖ā‖); a constant offset `o` adds `M_k o` with
//! `M_k = ∫_k Q dt`. A running foot is not still at mid-stance (it rolls
//! about its contact, and the sensor, a lever arm from it, moves at
//! ≈ 0.1 m/s), but it rolls the same way at every mid-stance: its velocity
//! there is one vector `u` in the sensor's frame, `v_a = Q_a u`. So
//!
//! `y_k − T_k ā = (M_k − T_k I) o + λ T_k ĝ + (Q_z − Q_a) u`:
//!
//! three equations a stride, linear in `o` (across ĝ), λ and `u`, whatever
//! attitude the foot has at each mid-stance. The rest reads gravity tilted
//! by `o/g`, so gravity leaks into every stride's integral by `−T_k o`,
//! while the offset itself turns with the foot (`M_k o`): with the
//! walker's turns about the vertical (the PyShoe trials circle a room)
//! the two differ. What is assumed: the rest is still (its reading is
//! gravity plus the offset), and the foot's velocity at mid-stance is the
//! same vector in the foot's frame every stride; nothing about its tilt
//! there (a true tilt at mid-stance is in `Q`, read by the gyro).
//!
//! Two nuisances enter the same integrals and are fitted with it, to
//! first order (finite differences, one integration pass each):
//!
//! - the gyro offset across gravity left by the rest (`δb`, two
//!   unknowns): over the chain it tilts the frame by `∫ δb dt`
//!   (0.002 rad/s over 30 s is 0.6 m/s² of gravity), a signature that
//!   grows with time;
//! - the gyro's common scale κ (the flat-ended fit's, `gait` module docs,
//!   4).
//!
//! Least squares on the three equations a stride (ten unknowns). The
//! offset's standard error is the largest of three (session 19):
//!
//! - the covariance's, from the strides' scatter;
//! - the delete-one-stride jackknife's: the fit again without each stride
//!   in turn, `√((n − 1)/n · Σ ‖ô₍ₖ₎ − ô₍·₎‖²)`, which needs no model of
//!   the scatter, and grows where a few strides carry the fit (the
//!   covariance assumes every stride's error alike). It replaced half the
//!   odd and even strides' fits' difference (session 18): interleaved
//!   halves share what the strides of one trial have in common, and PyShoe
//!   2017-11-27-11-25-12, as recorded, read 0.40 m/s² at a split of 0.04
//!   (covariance 0.07), used as soon as it was decimated by 2 (0.48) or
//!   clipped at ±8.7 rad/s (0.49); its jackknife is 0.13;
//! - the clipped swings' restoration (the caller's `restored_runs`): the
//!   chain runs through every swing, and a rotation restored in a clipped
//!   run is an estimate; an error δ in it turns the frame of everything
//!   after it by δ about the run's axis φ̂, so every later stride's
//!   `∫ Q f dt` by `δ φ̂ × ∫ Q f dt` (gravity leaking across it). A run
//!   whose restoration is `r` is taken as uniform on [0, 2r] (the
//!   clipping's own prior on the excess, `strides::clipping`: uniform
//!   between the full scale and its bound), SD r/√3, the runs
//!   independent, and each run's leak is carried to the offset by the
//!   fit's own first order (`restoration_se`: the run turns the sensor's
//!   part of every column after it, the mid-stance velocity's `Q u` and
//!   the gyro's nuisances' as well as the offset's). Session 19 bounded it by
//!   g √(Σ r²/3), as if each tilt were read wholly as offset; but a tilt
//!   stays put in the rest's frame while the offset turns with the
//!   walker, so most of it goes to λ, δb and the residuals. (Session 20:
//!   the trial whose variants the bound refused most, PyShoe
//!   2017-11-22-11-30-14 as recorded, two restored runs of 0.08 rad: bound
//!   0.43 m/s², propagated 0.046 (jackknife 0.077, covariance 0.032); its
//!   (±150, ±150, ±150) and (+150, −150, 0) mG variants read
//!   −3.5 / −0.5 / −1.8 % where refused they read −12.8 / +25.1 / −6.9 %,
//!   calibration_variants.) What the term cannot hold are clipped samples
//!   the restoration does not find: the same jogs clamped at ±8.7 rad/s
//!   leave most of them unrestored (2017-11-27-11-12-18: 45 of 58; at
//!   ±7, 129 of 272), and the jackknife and the covariance are what refuse
//!   those copies (`xtask/tests/chained_offset.rs`).
//!
//! The model error on jogs as recorded (session 20, a Python copy of this
//! fit, the same numbers): the strides' residuals are 0.09–0.43 m/s RMS
//! (13 PyShoe jogs), and they are not one mid-stance velocity's scatter:
//! on 2017-11-27-11-25-12, whose heading turns 60–70° a stride, the
//! residual across gravity stays put in the rest's frame for 5–20 strides
//! (+0.07…+0.34 m/s on one axis over strides 0–19, −0.04…−0.34 over
//! 20–39, the step at a restored run): the chain's tilt wanders (0.3 m/s
//! in a 0.76 s stride is 2.7°). Their norm correlates with no stance
//! feature alike on every jog (stance rate, tilt, stride time, restored
//! samples: |r| ≤ 0.5, signs differing). Tried there, not used: the
//! pivot's roll velocity ω × r at each mid-stance instead of `u` (RMS
//! 0.233 → 0.226 on -25-12, 0.283 → 0.341 on -19-16); a finer gyro
//! integration (cubic rates, 4 substeps: 0.233 → 0.234, not the scheme);
//! the full K_ω (0.233 → 0.196, at gains of 1–20 %, the jackknife ×2–3);
//! the tilt as a random walk (generalised least squares, its variance by
//! maximum likelihood per trial, preferred on 10 of 13 jogs: 2017-11-27-
//! 11-22-22 read 1.58 → 0.35 m/s², 2017-12-15-18-00-40 0.98 → 0.17), which
//! with this restoration term would use an offset on 2017-11-27-11-25-12
//! clamped at ±7 rad/s (0.75 m/s², standard error 0.18).
//!
//! The caller uses the offset only beyond a consumer part's own offset by
//! three of these ([`ChainedFit::used`]).
//!
//! What is identifiable: an offset across gravity reads at the rest as a
//! tilt, the same in every stride's frame; the offset itself turns with
//! the foot. Only the walker's turns about the vertical (`M_k ≠ T_k I`)
//! tell them apart, so a trial walked straight gives a standard error
//! that refuses the fit. The foot's true tilt at mid-stance is in `Q`
//! (the gyro reads it) and needs no assumption; what is assumed is the
//! rest's stillness and one mid-stance velocity in the sensor's frame.

use alloc::vec::Vec;
use core::ops::{Index, Range};

use crate::calibration::acc_offset_fit::{AccOffsetFit, MAX_STANCE_SPEED_CHANGE_M_S};
use crate::calibration::least_squares::{dilution, normal_equations, solve};
use crate::math::{Quat, Vec3};
use crate::sensor::STANDARD_GRAVITY_M_S2;
use crate::strides::inertial::ACC_OFFSET_SIGMA_G;

/// Fewest strides the fit needs: the residuals' degrees of freedom at
/// least the unknowns' number (3 n − N ≥ N), so the scatter behind the
/// covariance's and the jackknife's errors is not itself a guess. (Session
/// 18's 12, two halves of six, chosen after PyShoe 2017-11-27-11-14-52 +
/// (150, −150, 0) mG moved −2.3 % with halves of five, gives the same
/// result on all 31 PyShoe trials' variants as 7 and 10 with the
/// jackknife, calibration_variants.)
pub const MIN_STRIDES: usize = (2 * N).div_ceil(3);

/// Finite-difference step of the gyro offset, rad/s (as
/// [`gait_closure`](super::gait_closure)'s: far below any offset that
/// matters, far above the integrals' rounding).
const DELTA_BIAS_RAD_S: f64 = 1e-4;
/// Finite-difference step of the gyro scale (a consumer part's scale error
/// is 1–3 %; the integrals are smooth in it).
const DELTA_SCALE: f64 = 1e-3;

/// Unknowns: o along e1, e2 and ĝ; λ; δb along e1, e2; κ; u (three).
const N: usize = 10;
/// The mid-stance velocity's unknowns.
const U: core::ops::Range<usize> = 7..10;
/// The prior of the foot's speed at mid-stance, m/s: the sensor a lever
/// arm of ≈ 0.1 m from the rolling contact at 0.3–0.8 rad/s (the PyShoe
/// jogs, `gait::MAX_STANCE_SPEED_CHANGE_M_S`).
const MID_STANCE_SPEED_M_S: f64 = 0.1;

/// The chained fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainedFit {
    /// The offset across the rest's gravity, m/s² (sensor axes).
    pub offset_m_s2: Vec3,
    /// Its standard error: the largest of the covariance's, the
    /// jackknife's and the restoration's (module docs), m/s².
    pub offset_se_m_s2: f64,
    /// The gyro's common scale error fitted with it (a nuisance).
    pub gyro_scale_error: f64,
    /// The foot's velocity at mid-stance, m/s (sensor axes).
    pub mid_stance_velocity_m_s: Vec3,
    /// Strides fitted.
    pub strides: usize,
    /// The covariance's standard error alone, m/s².
    pub covariance_se_m_s2: f64,
    /// The delete-one-stride jackknife's standard error, m/s².
    pub jackknife_se_m_s2: f64,
    /// The clipped swings' restoration's, propagated through the fit,
    /// m/s² (module docs).
    pub restoration_se_m_s2: f64,
}

impl ChainedFit {
    /// The fit as the flat-ended fit's, when it is used: its standard
    /// error below a consumer part's 1σ offset (`strides::inertial::
    /// ACC_OFFSET_SIGMA_G`, 20 mG, as [`AccOffsetFit::accepted`]) and the
    /// offset beyond that 1σ by [`DETECTED_SE`] of its standard errors: a
    /// part within its class's own 1σ is left as the rest reads it. Not
    /// the offset beyond [`DETECTED_SE`] standard errors of zero: the
    /// strides of a jog are not independent (the foot rolls alike every
    /// stride), and PyShoe 2017-11-27-11-25-12 as recorded read 0.40 m/s²
    /// at a covariance's 0.07 (5.5 of them; used, its distance +0.4 %, and
    /// in the lost branch of session 17 its strides against VICON worse;
    /// its jackknife's standard error is 0.13).
    pub fn used(&self) -> Option<AccOffsetFit> {
        let prior = ACC_OFFSET_SIGMA_G * STANDARD_GRAVITY_M_S2;
        let f = AccOffsetFit {
            offset_m_s2: self.offset_m_s2,
            gyro_scale_error: self.gyro_scale_error,
            offset_se_m_s2: self.offset_se_m_s2,
            strides: self.strides,
        };
        (f.accepted() && self.offset_m_s2.norm() - DETECTED_SE * self.offset_se_m_s2 > prior)
            .then_some(f)
    }
}

/// Standard errors beyond a consumer part's 1σ offset for the chained fit
/// to be used ([`ChainedFit::used`]; the three-sigma test of the gait
/// fit's gyro scale, `gait::SCALE_DETECTED_SE`).
pub const DETECTED_SE: f64 = 3.0;

/// One stride's integrals in the rest's frame: `∫ Q f dt`, `∫ Q e dt`
/// for the three basis vectors, and `Q_z − Q_a` applied to the sensor's
/// three axes.
type Row = [Vec3; 7];

/// A restored run as the chain meets it (module docs): the rotation it
/// added, turned into the rest's frame at its first sample, the first
/// stride whose integrals it turns, and, when it lies inside that
/// stride, the part of the stride's [`Row`] it does not turn: `∫ Q f dt`
/// and `∫ Q e dt` up to it, and `−Q_a` of the mid-stance velocity's
/// columns (`Q_z` turns, `Q_a` does not).
#[derive(Clone, Copy)]
struct RunAt {
    rotation_rad: Vec3,
    stride: usize,
    before: Row,
}

/// Every stride's [`Row`] in the frame at `start`, the gyro
/// `(ω − bias)(1 + scale)` integrated on through the gaps between strides
/// (the second-order scheme of `gait_closure::rotated_integrals`: the
/// rotation by the mean of two consecutive rates, the trapezoid on the
/// integrands), with each of the restored `runs` (first sample, rotation
/// added, sensor axes; in order) as the chain meets it ([`RunAt`]). `None`
/// when the strides overlap, are out of order or run past the samples.
#[allow(clippy::too_many_arguments)]
fn chain<G: Index<usize, Output = Vec3> + ?Sized>(
    acc: &[Vec3],
    gyr: &G,
    start: usize,
    pairs: &[(usize, usize)],
    dt: f64,
    bias: Vec3,
    scale: f64,
    basis: [Vec3; 3],
    runs: &[(usize, Vec3)],
) -> Option<(Vec<Row>, Vec<RunAt>)> {
    let step = |q: Quat, k: usize| -> Quat {
        let w = ((gyr[k] + gyr[k + 1]) * 0.5 - bias) * scale;
        let norm = w.norm();
        if norm * dt > 0.0 {
            q.mul(Quat::from_axis_angle(w * (1.0 / norm), norm * dt))
                .normalized()
        } else {
            q
        }
    };
    let h = |q: Quat, k: usize| -> [Vec3; 4] {
        [q.rotate(acc[k]), q.rotate(basis[0]), q.rotate(basis[1]), q.rotate(basis[2])]
    };
    let axes = [Vec3::new(1.0, 0.0, 0.0), Vec3::Y, Vec3::Z];
    let mut out = Vec::with_capacity(pairs.len());
    let mut met = Vec::with_capacity(runs.len());
    // The runs before the chain's start turn nothing it integrates.
    let mut next_run = runs.partition_point(|r| r.0 < start);
    let mut meet = |k: usize, q: Quat, stride: usize, before: Row| {
        while next_run < runs.len() && runs[next_run].0 <= k {
            let rotation_rad = q.rotate(runs[next_run].1);
            met.push(RunAt { rotation_rad, stride, before });
            next_run += 1;
        }
    };
    let (mut q, mut k) = (Quat::IDENTITY, start);
    for (i, &(a, z)) in pairs.iter().enumerate() {
        if a < k || z <= a || z >= acc.len() {
            return None;
        }
        while k < a {
            meet(k, q, i, [Vec3::ZERO; 7]);
            q = step(q, k);
            k += 1;
        }
        let q_a = q;
        let open = axes.map(|e| -q_a.rotate(e));
        let mut last = h(q, k);
        let mut sum = [Vec3::ZERO; 4];
        while k < z {
            meet(k, q, i, [sum[0], sum[1], sum[2], sum[3], open[0], open[1], open[2]]);
            q = step(q, k);
            k += 1;
            let next = h(q, k);
            for j in 0..4 {
                sum[j] += (last[j] + next[j]) * (0.5 * dt);
            }
            last = next;
        }
        let du = axes.map(|e| q.rotate(e) - q_a.rotate(e));
        out.push([sum[0], sum[1], sum[2], sum[3], du[0], du[1], du[2]]);
    }
    Some((out, met))
}

/// One least-squares solve of the columns `cols` and right-hand sides
/// `ys` (a stride each), the mid-stance velocity held to zero by `ridge`
/// on its three unknowns (module docs): the unknowns, the residuals' sum
/// of squares, the square roots of the inverse normal matrix's diagonal
/// and that matrix.
#[allow(clippy::type_complexity)]
fn fit(
    cols: &[[Vec3; N]],
    ys: &[Vec3],
    ridge: f64,
) -> Option<([f64; N], f64, [f64; N], [[f64; N]; N])> {
    let (r, jac): (Vec<f64>, Vec<[f64; N]>) = cols
        .iter()
        .zip(ys)
        .flat_map(|(c, y)| (0..3).map(move |i| (y.0[i], core::array::from_fn(|j| c[j].0[i]))))
        .unzip();
    let (mut a, b) = normal_equations(&r, &jac);
    for i in U {
        a[i][i] += ridge;
    }
    let x = solve(a, b)?;
    let ss = residuals(cols, ys, &x).map(|e| e * e).sum();
    Some((x, ss, dilution(&a, &[true; N])?, a))
}

/// Each stride's residual norm, m/s: the velocity it fails to close by.
fn residuals<'a>(
    cols: &'a [[Vec3; N]],
    ys: &'a [Vec3],
    x: &'a [f64; N],
) -> impl Iterator<Item = f64> + 'a {
    cols.iter().zip(ys).map(|(c, &y)| (y - combined(c, x)).norm())
}

/// The columns `c` weighted by the unknowns `x`.
fn combined(c: &[Vec3; N], x: &[f64; N]) -> Vec3 {
    (0..N).fold(Vec3::ZERO, |s, i| s + c[i] * x[i])
}

/// The offset across the rest's gravity from the strides between the
/// mid-stance pairs `pairs` (in order, after the rest), the frame chained
/// from the middle of the rest `rest` (samples) on `gyr` less `bias` (its
/// clipped peaks restored), with the nuisances fitted with it (module
/// docs); `restored_runs` are the runs of the gyro's restored samples
/// (first sample and the rotation the restoration added, sensor axes, in
/// order; none unclipped), whose uncertainty the fit propagates (module
/// docs). The
/// strides whose residual exceeds
/// [`MAX_STANCE_SPEED_CHANGE_M_S`] after a first fit are not both at rest
/// (a "mid-stance" read in a swing's slow turn) and are left out. `None`
/// with fewer than [`MIN_STRIDES`] strides, strides not after
/// the rest, or a singular system.
pub fn rest_chained_offset_fit<G: Index<usize, Output = Vec3> + ?Sized>(
    acc: &[Vec3],
    gyr: &G,
    rest: Range<usize>,
    pairs: &[(usize, usize)],
    dt: f64,
    bias: Vec3,
    restored_runs: &[(usize, Vec3)],
) -> Option<ChainedFit> {
    if pairs.len() < MIN_STRIDES || rest.is_empty() || rest.end > acc.len() {
        return None;
    }
    let a_rest = Vec3::mean(&acc[rest.clone()])?;
    let g_hat = a_rest.normalized()?;
    let t = if libm::fabs(g_hat.x()) < 0.9 {
        Vec3::new(1.0, 0.0, 0.0)
    } else {
        Vec3::Y
    };
    let e1 = (t - g_hat * t.dot(g_hat)).normalized()?;
    let e2 = g_hat.cross(e1);
    // The chain starts inside the rest (the foot is still there: any of
    // its instants has the rest's attitude).
    let start = (rest.start + rest.end) / 2;
    let run = |b: Vec3, s: f64| chain(acc, gyr, start, pairs, dt, b, s, [e1, e2, g_hat], restored_runs);
    let (base, runs_at) = run(bias, 1.0)?;
    let (b1, b1_at) = run(bias + e1 * DELTA_BIAS_RAD_S, 1.0)?;
    let (b2, b2_at) = run(bias + e2 * DELTA_BIAS_RAD_S, 1.0)?;
    let (scaled, scaled_at) = run(bias, 1.0 + DELTA_SCALE)?;
    // The nuisances' columns before each run, as their columns below.
    let d_before = |i: usize, other: &[RunAt], h: f64| {
        (other[i].before[0] - runs_at[i].before[0]) * (1.0 / h)
    };
    let nuisance_before: Vec<[Vec3; 3]> = (0..runs_at.len())
        .map(|i| {
            [
                d_before(i, &b1_at, -DELTA_BIAS_RAD_S),
                d_before(i, &b2_at, -DELTA_BIAS_RAD_S),
                d_before(i, &scaled_at, DELTA_SCALE),
            ]
        })
        .collect();
    let mut cols: Vec<[Vec3; N]> = Vec::with_capacity(pairs.len());
    let mut ys: Vec<Vec3> = Vec::with_capacity(pairs.len());
    for (k, &(a, z)) in pairs.iter().enumerate() {
        let [y, m1, m2, m3, u1, u2, u3] = base[k];
        let t_k = (z - a) as f64 * dt;
        let d = |other: &[Row], h: f64| (other[k][0] - y) * (1.0 / h);
        cols.push([
            m1 - e1 * t_k,
            m2 - e2 * t_k,
            // Along ĝ the offset is λ's at the rest; in the strides it
            // turns with the foot (a nuisance here: one rest cannot tell
            // it from a scale, `strides::inertial::offset_share`).
            m3 - g_hat * t_k,
            g_hat * t_k,
            // ∂y/∂(δb): the chain's integrals move against the offset's
            // direction (ω − bias), hence the sign.
            d(&b1, -DELTA_BIAS_RAD_S),
            d(&b2, -DELTA_BIAS_RAD_S),
            d(&scaled, DELTA_SCALE),
            u1,
            u2,
            u3,
        ]);
        ys.push(y - a_rest * t_k);
    }
    // A first fit, its residual's scale taken as the velocity's prior
    // (ridge 1), to find the strides not at rest.
    let (x, _, _, _) = fit(&cols, &ys, 1.0)?;
    let keep: Vec<bool> = residuals(&cols, &ys, &x)
        .map(|e| e <= MAX_STANCE_SPEED_CHANGE_M_S)
        .collect();
    // The kept strides' indices among `pairs` (for the restored runs).
    let kept: Vec<usize> = (0..keep.len()).filter(|&k| keep[k]).collect();
    let (cols, ys): (Vec<[Vec3; N]>, Vec<Vec3>) = cols
        .into_iter()
        .zip(ys)
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(p, _)| p)
        .unzip();
    if cols.len() < MIN_STRIDES {
        return None;
    }
    let dof = (3 * cols.len()).saturating_sub(N).max(1) as f64;
    let (_, ss, _, _) = fit(&cols, &ys, 1.0)?;
    // The ridge: the residual's variance a component over the velocity's
    // prior (a pseudo-observation u = 0 ± MID_STANCE_SPEED_M_S).
    let ridge = ss / dof / (MID_STANCE_SPEED_M_S * MID_STANCE_SPEED_M_S);
    let (x, ss, sd, normal) = fit(&cols, &ys, ridge)?;
    let sigma2 = ss / dof;
    let se = libm::sqrt(sigma2 * (sd[0] * sd[0] + sd[1] * sd[1]));
    let offset = e1 * x[0] + e2 * x[1];
    // The delete-one-stride jackknife (module docs).
    let n = cols.len();
    let deleted: Option<Vec<Vec3>> = (0..n)
        .map(|skip| {
            let (c, y): (Vec<[Vec3; N]>, Vec<Vec3>) = cols
                .iter()
                .zip(&ys)
                .enumerate()
                .filter(|(k, _)| *k != skip)
                .map(|(_, (c, y))| (*c, *y))
                .unzip();
            fit(&c, &y, ridge).map(|(x, _, _, _)| e1 * x[0] + e2 * x[1])
        })
        .collect();
    let jackknife = deleted.map_or(f64::INFINITY, |d| {
        let mean = d.iter().fold(Vec3::ZERO, |s, &v| s + v) * (1.0 / n as f64);
        let ss: f64 = d.iter().map(|&v| (v - mean).dot(v - mean)).sum();
        libm::sqrt(ss * (n - 1) as f64 / n as f64)
    });
    let restoration = restoration_se(
        &runs_at,
        &nuisance_before,
        &base,
        &kept,
        &cols,
        &ys,
        &normal,
        &x,
        [e1, e2],
    )?;
    let fit = ChainedFit {
        offset_m_s2: offset,
        offset_se_m_s2: se.max(jackknife).max(restoration),
        gyro_scale_error: x[6],
        mid_stance_velocity_m_s: Vec3::new(x[7], x[8], x[9]),
        strides: n,
        covariance_se_m_s2: se,
        jackknife_se_m_s2: jackknife,
        restoration_se_m_s2: restoration,
    };
    (offset.norm().is_finite() && fit.offset_se_m_s2.is_finite()).then_some(fit)
}

/// The offset's standard error from the restored runs (module docs): a
/// run whose restoration added the rotation `φ` (rest's frame) is wrong
/// by `δ φ̂` with `δ` uniform on [−‖φ‖, ‖φ‖] (SD ‖φ‖/√3), which turns
/// every later part of the chain, so each kept stride's integrals after
/// the run: what of each column is the sensor's after the run (`∫ Q e dt`
/// of the offset's, the gyro offset's and scale's, `Q u` of the
/// mid-stance velocity's; gravity, λ and the rest's reading do not turn)
/// turns by `δ φ̂ ×`, `δC`, and the stride's residual by
/// `δ φ̂ × ∫ Q f dt − δC x`. The least squares' first order,
/// `dx = normal⁻¹ (Cᵀ dr + δCᵀ r)` (the final fit's normal matrix,
/// columns `C` and residuals `r`), carries that to the offset, and the
/// runs add in quadrature (independent). (Session 20's first form turned
/// the offset's columns alone and left out `δCᵀ r`: 9.7 % under the fit's
/// response on strides rolling at 1 m/s at mid-stance, 8.8 % at rest,
/// the test below.) `None` when the normal matrix is singular.
#[allow(clippy::too_many_arguments)]
fn restoration_se(
    runs: &[RunAt],
    nuisance_before: &[[Vec3; 3]],
    rows: &[Row],
    kept: &[usize],
    cols: &[[Vec3; N]],
    ys: &[Vec3],
    normal: &[[f64; N]; N],
    x: &[f64; N],
    basis: [Vec3; 2],
) -> Option<f64> {
    let mut var = 0.0;
    for (run, nb) in runs.iter().zip(nuisance_before) {
        let Some(axis) = run.rotation_rad.normalized() else {
            continue;
        };
        let mut jt_r = [0.0; N];
        for ((&k, c), &y) in kept.iter().zip(cols).zip(ys) {
            let (before, nb) = match k.cmp(&run.stride) {
                core::cmp::Ordering::Less => continue,
                core::cmp::Ordering::Equal => (run.before, *nb),
                core::cmp::Ordering::Greater => ([Vec3::ZERO; 7], [Vec3::ZERO; 3]),
            };
            let after = |j: usize| rows[k][j] - before[j];
            // What of each column the run turns: the sensor's integrals
            // after it (∫ Q e dt, the nuisances', `Q u`), not gravity's.
            let turning: [Vec3; N] = [
                after(1),
                after(2),
                after(3),
                Vec3::ZERO,
                c[4] - nb[0],
                c[5] - nb[1],
                c[6] - nb[2],
                after(4),
                after(5),
                after(6),
            ];
            let dr = axis.cross(after(0) - combined(&turning, x));
            let residual = y - combined(c, x);
            for ((g, ci), ti) in jt_r.iter_mut().zip(c).zip(&turning) {
                *g += ci.dot(dr) + axis.cross(*ti).dot(residual);
            }
        }
        let dx = solve(*normal, jt_r)?;
        let d_offset = basis[0] * dx[0] + basis[1] * dx[1];
        var += run.rotation_rad.norm_squared() / 3.0 * d_offset.norm_squared();
    }
    Some(libm::sqrt(var))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::{RngCore, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// A second's standing rest, then 14 strides of a foot that pitches,
    /// rolls and turns (its heading goes round: 0.8 rad/s about the
    /// sensor's z) with the velocity `u_m_s` (sensor axes) at every
    /// mid-stance (the model's `Q u`; the rest ends at zero), 200 Hz, with
    /// an accelerometer offset of `offset` (sensor axes) and white noise of
    /// `noise_m_s2` per axis (uniform, seeded): the samples, the
    /// mid-stance pairs, the rest's samples and the step.
    #[allow(clippy::type_complexity)]
    fn turning_strides(
        offset: Vec3,
        u_m_s: Vec3,
        noise_m_s2: f64,
    ) -> (Vec<Vec3>, Vec<Vec3>, Vec<(usize, usize)>, usize, f64) {
        let fs = 200.0;
        let dt = 1.0 / fs;
        let (t_stride, strides, rest) = (0.8, 14, 200);
        let per = (t_stride * fs) as usize;
        let n = rest + per * strides + 1;
        let tau = core::f64::consts::TAU;
        let rate = |t: f64| {
            if t < 0.0 {
                return Vec3::ZERO;
            }
            let p = tau * t / t_stride;
            Vec3::new(0.6 * libm::sin(p), 6.0 * libm::sin(p) + 0.05, 0.8 + 0.8 * libm::sin(2.0 * p))
        };
        // x(t) = L (t/T − sin(2πt/T)/2π) a stride, z(t) = h (1 − cos(2πt/T))/2.
        let (l, h) = (1.5, 0.12);
        let acc_world = |t: f64| {
            let g = Vec3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2);
            if t < 0.0 {
                return g;
            }
            let (p, w) = (tau * t / t_stride, tau / t_stride);
            Vec3::new(l / t_stride * w * libm::sin(p), 0.0, h / 2.0 * w * w * libm::cos(p)) + g
        };
        // The attitude at every sample (substepped), then the samples.
        let mut q = Quat::IDENTITY;
        let (mut qs, mut gyr) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let t = (i as f64 - rest as f64) * dt;
            qs.push(q);
            gyr.push(rate(t));
            for s in 0..20 {
                let w = rate(t + (s as f64 + 0.5) * dt / 20.0);
                if w.norm() > 0.0 {
                    q = q
                        .mul(Quat::from_axis_angle(w * (1.0 / w.norm()), w.norm() * dt / 20.0))
                        .normalized();
                }
            }
        }
        // Each stride's velocity goes from `Q_a u` to `Q_z u` as
        // (1 − cos(πτ/T))/2, its acceleration zero at both mid-stances.
        let mid_stance = |k: usize| qs[rest + k * per].rotate(u_m_s);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(18);
        let mut acc = Vec::with_capacity(n);
        for (i, q) in qs.iter().enumerate() {
            let t = (i as f64 - rest as f64) * dt;
            let noise = Vec3(core::array::from_fn(|_| {
                (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            }));
            let stride = (i.saturating_sub(rest) / per).min(strides - 1);
            let roll = if t < 0.0 {
                Vec3::ZERO
            } else {
                let tau_s = t - stride as f64 * t_stride;
                (mid_stance(stride + 1) - mid_stance(stride))
                    * (core::f64::consts::PI / (2.0 * t_stride)
                        * libm::sin(core::f64::consts::PI * tau_s / t_stride))
            };
            acc.push(q.conjugate().rotate(acc_world(t) + roll) + offset + noise * noise_m_s2);
        }
        let pairs: Vec<(usize, usize)> =
            (0..strides).map(|k| (rest + k * per, rest + (k + 1) * per)).collect();
        (acc, gyr, pairs, rest, dt)
    }

    /// The offset of 1.8 m/s² across gravity: the fit finds it and uses it.
    #[test]
    fn an_offset_across_gravity_is_found_from_turning_strides() {
        let offset = Vec3::new(1.5, -1.0, 0.0);
        let (acc, gyr, pairs, rest, dt) = turning_strides(offset, Vec3::ZERO, 0.0);
        let fit = rest_chained_offset_fit(&acc, &gyr, 0..rest, &pairs, dt, Vec3::ZERO, &[]).unwrap();
        // The fit reads the offset across the rest's reading ĝ (which the
        // offset tilts): o − ĝ (ĝ · o).
        let g_hat = acc[0].normalized().unwrap();
        let across = offset - g_hat * g_hat.dot(offset);
        let err = (fit.offset_m_s2 - across).norm();
        // The second-order scheme's error at 200 Hz over 6 rad/s swings
        // against the substepped truth is far below this.
        assert!(err < 0.02, "{fit:?}: {err} m/s² off {across:?}");
        assert!(fit.used().is_some(), "{fit:?}");
    }

    /// The restoration's standard error is the fit's own response to a
    /// run's rotation: one sample in the fifth stride's swing turned by
    /// ±0.01 rad more (about the sensor's x, the roll a clipped run would
    /// lose) moves the fitted offset by what the propagation predicts for
    /// that run (`restoration_se` is its SD, δ/√3 times the response per
    /// radian), on strides with a mid-stance velocity of 1 m/s (ten times
    /// a jog's, so the velocity's turned columns weigh in the response).
    /// The accelerometer's noise (2 m/s² a sample, ≈ 0.1 m/s a stride)
    /// sets the residuals' scale, hence the mid-stance velocity's ridge,
    /// which the turn would move on noise-free strides (a ridge refitted
    /// from near-zero residuals: 0.026 m/s² moved for 0.002 predicted at
    /// 0.001 rad, more than at 0.01). Half the difference of the two turns
    /// is the first order alone (one turn's response is 13 % larger at
    /// −0.01 rad than at +0.01). Within 10 %: the ridge's own refit, which
    /// moves with the noise's draw (the propagation +2.4 % of the response
    /// with an LCG's draw, 2.8 % of it the ridge's, measured with the ridge
    /// held; −9.2 % with this generator's). The propagation without the
    /// turned velocity, nuisance and residual terms (session 20's first)
    /// predicted 9.7 % less on the LCG's draw: a bound this wide does not
    /// refuse it.
    #[test]
    fn the_restorations_error_is_the_fits_response_to_a_turned_run() {
        let u = Vec3::new(0.3, 0.9, -0.3) * (1.0 / libm::sqrt(0.99));
        let (acc, gyr, pairs, rest, dt) = turning_strides(Vec3::new(0.4, -0.3, 0.0), u, 2.0);
        let delta = 0.01;
        let k = pairs[4].0 + 80;
        let turn = Vec3::new(delta, 0.0, 0.0);
        let fit = |g: &[Vec3], runs: &[(usize, Vec3)]| {
            rest_chained_offset_fit(&acc, g, 0..rest, &pairs, dt, Vec3::ZERO, runs).unwrap()
        };
        let base = fit(&gyr, &[(k, turn)]);
        // The chain turns by the mean of two consecutive rates: half the
        // extra rate in each of the two steps around `k`.
        let turned = |sign: f64| {
            let mut g = gyr.clone();
            g[k] += turn * (sign / dt);
            fit(&g, &[]).offset_m_s2
        };
        let moved = ((turned(1.0) - turned(-1.0)) * 0.5).norm();
        let predicted = base.restoration_se_m_s2 * libm::sqrt(3.0);
        assert!(moved > 1e-3, "the turn must move the offset: {moved}");
        assert!(
            libm::fabs(moved - predicted) <= 0.1 * moved,
            "moved {moved} m/s², predicted {predicted}"
        );
    }
}
