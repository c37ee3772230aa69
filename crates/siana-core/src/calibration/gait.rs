//! Phase I without a rest: the calibration a standing rest would give,
//! read off the gait itself (issue 18, item 2).
//!
//! A recording that never stands still still has a mid-stance in every
//! stride, where the foot is flat on the ground — level, as it is at a
//! standing rest — and between two consecutive mid-stances on level ground
//! the foot turns only about the vertical (the walker's turns): its tilt
//! comes back. Those two facts give what one rest gives:
//!
//! 1. **Gravity** (direction and magnitude, hence K_A): from the strides
//!    between consecutive mid-stances, where the velocity is zero at both
//!    ends, so the specific force turned into the first mid-stance's frame
//!    by the gyro integrates to gravity alone (`stride_gravities`); the
//!    mean over the strides whose ends are both at rest. This holds
//!    however the foot moves
//!    at mid-stance itself: a running foot rolls and its sensor, a lever
//!    arm from the pivot, accelerates there, and the mean over each
//!    stance's middle (used first) read a PyShoe jog's gravity 12 % long
//!    and 3° off. Without strides, that stance mean.
//! 2. **Gyro offset**, first the component *across* gravity from the
//!    tilt: the offset b that zeroes the net tilt between consecutive
//!    mid-stances, i.e. the attitude integrated from ω − b over each stride
//!    must bring gravity ĝ back onto itself. Gauss–Newton on those
//!    residuals (two per stride, the component along ĝ has none: it is a
//!    turn), with the Jacobian by finite differences, on the gyro with its
//!    clipped peaks restored by their shape ([`declip_axes`](crate::strides::declip::declip_axes): a clipped
//!    swing's lost rotation would read as offset). This assumes the foot
//!    lies the same way at every mid-stance, which a walking foot-flat
//!    does and a jogging foot does not (it rolls, and is pitched
//!    differently at each stride's least rotating instant): on the bundled
//!    jog without its rests it read 0.094 rad/s against the rest's 0.003.
//!    So that is only the start of the **velocity closure**
//!    ([`gait_closure`](super::gait_closure)): the offset across ĝ that makes every stride's
//!    specific force, turned by the gyro into one frame, integrate to one
//!    gravity (zero velocity at both ends), which assumes nothing about
//!    the foot's attitude (0.026 rad/s there, distance 3.0 % → 0.5 % short
//!    of the whole recording's); the tilt closure's when it does not
//!    converge.
//! 3. **Gyro offset along gravity**: unobservable from the tilt (it looks
//!    like turning), so it is ĝ · the mid-stances' median rate (each
//!    axis's median of the stance means, as in the stream), where a
//!    planted foot does not yaw: the median, not the pooled mean, because
//!    a turn made in stance is a real yaw and moves a mean (the velocity
//!    closure leaves it: fitted there too it wandered, [`gait_closure`](super::gait_closure)).
//!
//! 4. **Accelerometer offset** o (what no rest can tell from a tilt or a
//!    scale): between two zero-velocity instants the specific force,
//!    turned into the first one's frame by the gyro, integrates to gravity
//!    alone, `∫ R(t) f_true dt = T g u` with `g u = (f̄₀ − o)/s` the
//!    first instant's (scaled) reading. A constant offset adds
//!    `∫ R(t) dt · o`, so `(∫ (R(t) − I) dt) o = ∫ R(t) f dt − T f̄₀`: linear
//!    in o and free of the scale s. Every stride adds three equations;
//!    least squares over all of them, with a ridge of 10⁻³ of the mean
//!    diagonal for the direction the foot never turns about (the
//!    pitch axis, along which an offset reads as a roll tilt and — the foot
//!    turning about that axis — cancels in the strapdown anyway). No
//!    level ground is needed for this one. The rotation R comes from the
//!    gyro, so a gyro *scale* error κ (a consumer part's ±1–3 %) enters
//!    the same equations, `∂(∫ R f dt)/∂κ · κ`, and the strides alone
//!    barely tell it from an offset: fitted without it, a 1 % scale on
//!    the simulator (1.2 m/s, seed 3) read as an offset of 0.27 g, which
//!    turned K_A by 16° and every stride by −22 mm (the response to
//!    +0.5/+1/+2/−1 % was −4.5/−22.4/+9.0/−26.9 mm, against ±2.3/4.5/9.0
//!    mm with the fit off). So κ is fitted with o (a third unknown, no
//!    ridge, then dropped: K_ω stays the identity), and the offset is used
//!    only when its standard error from the strides' scatter (the
//!    covariance's offset block, which grows with how much of it a scale
//!    could explain) is below a consumer part's 1σ offset and its norm
//!    within [`MAX_ACC_OFFSET_M_S2`] ([`AccOffsetFit::accepted`]). With κ
//!    in the fit the same runs move by the fit-off amounts to within
//!    0.04 mm (fitted offsets ≤ 7 mG); the PyShoe walks whose offset is
//!    used read κ = −1.3…+2.4 %. When the strides do not detect a scale
//!    (|κ| within three of its standard errors) the fit without κ is kept
//!    (the nested model: the scale's unknown would only inflate the
//!    offset's covariance, which refused a used offset on a PyShoe walk
//!    clipped at ±5.2 rad/s and moved it −4.4 %); on the simulator the
//!    scale is detected from 0.2 %, and at 0.1 % the kept fit reads
//!    0.27 m/s², which moves a stride by 0.3 mm. Not detecting a scale is
//!    not showing it absent when the strides cannot tell the two apart:
//!    the simulator's strides are all alike (seed 3, aligned mounting, its
//!    default sensor errors), the joint fit's offset standard error is
//!    0.3–0.8 m/s² there against 0.02–0.13 on the PyShoe walks, and with
//!    (+150, −150, 0) mG added at 1.2 m/s κ fell within its three standard
//!    errors, so the fit without κ was used (standard error 0.06 m/s²) and
//!    read (−2.54, −1.98, 0.08) m/s², 3.2 m/s² for an added 2.1: −3.8 %
//!    distance against the run without the offset (session 15). Measured
//!    again on siana-lab's `aligned_recording` (seed 3, 12 strides, no
//!    gyro scale): the fit without κ read (−0.85, −1.76, −0.14) m/s²
//!    (standard error 0.03), distance −1.57 % at 1.2 m/s and −1.60 % at
//!    2.5 m/s. A gate on the offset an undetected scale could make (the
//!    scale's column regressed on the offset's, times κ's standard error)
//!    is not supported by the data: one standard error's alias is
//!    0.15 m/s² there (0.16 with no offset added, 0.18–0.22 at 2.5 m/s),
//!    below the 1σ prior of 0.196, and 0.02–0.25 m/s² on the PyShoe walks;
//!    at one standard error it would refuse the offsets of 2017-12-15-
//!    17-59-50's variants (within 2 % as used), at three the simulator's
//!    run without an offset and most walks' variants.
//!    Running strides have no flat end (the fit's `FLAT_RATE_RAD_S`) and
//!    give nothing here; after a standing rest the strides chained from
//!    it do ([`rest_chained_offset`], sessions 18–19). Tried in commit
//!    b6daa08 (its message has the numbers)
//!    and taken out: the velocity closure of the strides chained from the
//!    standing rest, `∫_k Q f dt − T_k ā = (M_k − T_k I) o + λ T_k ĝ`
//!    with the gyro offset across gravity and the gyro scale fitted with
//!    it. It brought most jogs' tilt variants within 2–4 % (2017-11-27-
//!    11-23-18 (+150, +150, +150) mG +10.5 → −3.5 %) but accepted offsets
//!    of 0.1–0.5 m/s² on the trials as recorded, which moved the jogging
//!    strides against VICON from 3.4 / −1.4 to 3.8 / −1.6 cm RMSE / bias
//!    (the bias target is 1.5 cm) and one (0, 0, +150) mG variant to
//!    −4.0 %; with gravity left free in the first mid-stance's frame
//!    (no rest needed) the jogs read 4.6 cm. Tried outside the code, not
//!    used: the *norm closure*,
//!    which needs no level foot (between zero-velocity instants
//!    ‖∫ R f dt − ∫ R dt · o‖ = T ‖ā_rest − o‖ for an isotropic scale: one
//!    equation a stride in o across gravity and κ). On the 13 PyShoe
//!    trials this fit gives nothing on, it brought the (+150, +150, +150)
//!    mG variants from −12.5 … +13.7 % to −8.1 … +0.9 % (5 of 13 within
//!    2 %), with standard errors of 0.23–1.33 m/s², all above the prior;
//!    on the 18 others it read worse than this fit (3 within 2 %, this
//!    fit 14).
//!
//! The stances are found by the Kalman trajectory's own detector
//! ([`detect_stances`](crate::stance::detect_stances), without its acceleration bound when it finds fewer
//! than [`MIN_STANCES`]: `gait_stances`) on the signals corrected by a
//! first guess (the rate per axis and ‖a‖ over the stillest windows,
//! `axes::stillest_windows_of`), then again on the signals corrected by
//! the first estimate ("refined as the recording goes": every stride of
//! the recording contributes, the second pass with stances found on
//! calibrated signals). A stride counts only when both its ends are at
//! rest ([`MAX_STANCE_SPEED_CHANGE_M_S`]).
//!
//! K_ω stays the identity (as in the stream): from rest data it is weakly
//! determined (SPEC §3.4), and from gait data a fit of it with the offset
//! gave no sensor's gains ([`gait_closure`](super::gait_closure)). The assumptions: level
//! ground (a stair or a slope tilts the foot between mid-stances and is
//! read as offset), and enough strides
//! ([`MIN_STANCES`]).

use alloc::vec::Vec;

use crate::calibration::accelerometer::{closed_form, loss, GRAVITY_MG};
use crate::calibration::gait_closure::{fit_closure, rotated_integrals};
pub use crate::calibration::acc_offset_fit::{AccOffsetFit, MAX_ACC_OFFSET_M_S2, MAX_STANCE_SPEED_CHANGE_M_S};
use crate::calibration::gait_offset_closure::{rest_chained_offset_fit, ChainedFit};
use crate::calibration::stride_row::stride_rows;
use crate::calibration::Calibration;
use crate::math::{Mat3, Quat, Vec3};
use crate::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};
use crate::stance::{detect_stance_runs_of, Stance, StanceSettings};
use crate::strides::declip::{declip_overlay, DeclipSettings};

/// Fewest stances the gait calibration needs (three strides between them).
pub const MIN_STANCES: usize = 4;

/// Consecutive mid-stances further apart than this are not one stride
/// (a pause or a gap between them), s: the slowest walking stride is
/// ≈ 1.5–2 s.
pub const MAX_STRIDE_S: f64 = 3.0;

/// A calibration from the gait.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitCalibration {
    pub calibration: Calibration,
    /// Stances the gravity and the offset along it were read from.
    pub stances: usize,
    /// Strides (pairs of consecutive mid-stances) the offset across gravity
    /// was fitted on.
    pub strides: usize,
    /// The middle half of the first stance, samples: the trajectory's
    /// initial attitude.
    pub first_stance: core::ops::Range<usize>,
    /// Eq. 12's loss on the stances' mean accelerations (mG), before
    /// (K_A = I) and after.
    pub accelerometer_loss: (f64, f64),
    /// The velocity closure's RMS residual a stride, m/s
    /// ([`fit_closure`]), when it gave the gyro offset (else the tilt
    /// closure did).
    pub closure_rms_m_s: Option<f64>,
}

/// The middle half of a stance, at least one sample.
fn middle(s: &Stance) -> core::ops::Range<usize> {
    let q = (s.end - s.start) / 4;
    let (a, b) = (s.start + q, s.end - q);
    a..b.max(a + 1)
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The net rotation from the instant `a` to `b` of ω − `bias` (body rates,
/// `q ← q ⊗ exp(½ ω Δt)`): it turns vectors of the frame at `b` into the
/// frame at `a`.
fn net_rotation<G: core::ops::Index<usize, Output = Vec3> + ?Sized>(gyr: &G, a: usize, b: usize, bias: Vec3, dt: f64) -> Quat {
    let mut q = Quat::IDENTITY;
    for k in a..b {
        let w = gyr[k] - bias;
        let angle = w.norm() * dt;
        if angle > 0.0 {
            q = q.mul(Quat::from_axis_angle(w * (1.0 / w.norm()), angle));
        }
    }
    q.normalized()
}

/// The stances of `series` corrected by `bias` (rad/s) and `gain` on the
/// accelerometer, found by [`detect_stances`](crate::stance::detect_stances).
pub fn stances_of(series: &ImuSeries, bias: Vec3, gain: f64) -> Result<Vec<Stance>, &'static str> {
    corrected_stances(series, bias, gain, &StanceSettings::default())
}

/// [`detect_stances`](crate::stance::detect_stances) with `settings` on `series` with its gain and gyro
/// offset corrected, read through the correction sample by sample
/// ([`detect_stance_runs_of`]) rather than from a corrected copy (48 B a
/// sample; issue 21), the same bits.
fn corrected_stances(
    series: &ImuSeries,
    bias: Vec3,
    gain: f64,
    settings: &StanceSettings,
) -> Result<Vec<Stance>, &'static str> {
    let (acc, gyr) = (&series.acc_m_s2, &series.gyr_rad_s);
    detect_stance_runs_of(
        series.len(),
        series.sample_rate_hz,
        |k| acc[k] * gain,
        |k| gyr[k] - bias,
        settings,
    )
    .map_err(|_| "the stance detector failed")
}

/// The stances the gait calibration reads: [`stances_of`], and when that
/// finds fewer than [`MIN_STANCES`], the same detector without its
/// acceleration bound (`StanceSettings::stance_acc_m_s2`, 5 m/s²), which
/// a fast run's mid-stance exceeds: at 6.5 m/s the foot rolls from heel to
/// toe in ≈ 0.15 s and the sensor, a lever arm from the pivot, reads
/// 8–14 m/s² off gravity at its least rotating instant (simulator, seed
/// 2026005, with and without a loose strap). The rate bound (2.5 rad/s;
/// a running swing turns at 10–30 rad/s) and one mid-stance per shortest
/// stride still tell stance from swing, and gravity is read from the
/// strides between the mid-stances ([`stride_gravities`]), which the
/// foot's acceleration at mid-stance does not bias.
fn gait_stances(series: &ImuSeries, bias: Vec3, gain: f64) -> Result<Vec<Stance>, &'static str> {
    let stances = stances_of(series, bias, gain)?;
    if stances.len() >= MIN_STANCES {
        return Ok(stances);
    }
    let settings = StanceSettings {
        stance_acc_m_s2: f64::MAX,
        ..StanceSettings::default()
    };
    corrected_stances(series, bias, gain, &settings)
}

/// Consecutive mid-stance instants one stride apart.
fn stride_pairs(stances: &[Stance], fs: f64) -> Vec<(usize, usize)> {
    let max_gap = (MAX_STRIDE_S * fs) as usize;
    stances
        .windows(2)
        .map(|p| (p[0].instant, p[1].instant))
        .filter(|&(a, b)| b > a && b - a <= max_gap)
        .collect()
}

/// The accelerometer offset o across gravity `g_hat` (sensor axes) from
/// the strides between `stances` (module docs, 4), with the gyro offset
/// `gyro_bias` (the gyro's clipped peaks restored first,
/// [`declip_axes`](crate::strides::declip::declip_axes)), fitted jointly with the gyro's common scale (module
/// docs, 4); `None` with fewer than three strides or a fit not
/// [`AccOffsetFit::accepted`]. The component along gravity is left out: a
/// foot pitching by θ sees it only through 1 − cos θ, too weakly for a
/// velocity error of a few cm/s at mid-stance not to swamp it (on the
/// PyShoe walks it came out 0.2–0.6 m/s² on a calibrated sensor).
pub fn accelerometer_offset(
    series: &ImuSeries,
    gyro_bias: Vec3,
    g_hat: Vec3,
    stances: &[Stance],
) -> Option<Vec3> {
    accelerometer_offset_fit(series, gyro_bias, g_hat, stances)
        .filter(|f| f.accepted())
        .map(|f| f.offset_m_s2)
}

/// Without three strides whose ends are flat (a run: the foot rolls at
/// mid-stance), the offset across gravity from the strides chained from
/// the standing rest `rest` (samples): [`rest_chained_offset_fit`] on the
/// strides after the rest whose ends are both at rest
/// (`strides_at_rest`), the gyro less `gyro_bias` with its clipped peaks
/// restored, and the rotation each restored run added
/// (`Declipped::restored_runs`). Used or not is the caller's.
pub fn rest_chained_offset(
    series: &ImuSeries,
    gyro_bias: Vec3,
    stances: &[Stance],
    rest: core::ops::Range<usize>,
) -> Option<ChainedFit> {
    let dt = series.dt_s();
    let acc = &series.acc_m_s2;
    let gyr = Declipped::of(&series.gyr_rad_s);
    let after: Vec<(usize, usize)> = stride_pairs(stances, series.sample_rate_hz)
        .into_iter()
        .filter(|&(a, _)| a >= rest.end)
        .collect();
    let span = rest.end..after.last().map_or(rest.end, |p| p.1);
    let runs = gyr.restored_runs(span, dt);
    rest_chained_offset_fit(acc, &gyr, rest, &after, dt, gyro_bias, &runs)
}

/// [`accelerometer_offset`]'s fit with its standard error, whether
/// accepted or not; `None` with fewer than three strides or a singular
/// system.
pub fn accelerometer_offset_fit(
    series: &ImuSeries,
    gyro_bias: Vec3,
    g_hat: Vec3,
    stances: &[Stance],
) -> Option<AccOffsetFit> {
    let dt = series.dt_s();
    let acc = &series.acc_m_s2;
    // The gyro less its bias with its clipped peaks restored
    // ([`declip_axes`]), read through the restored samples kept apart
    // (`declip_overlay`) rather than as a whole-recording copy (issue 21):
    // the same values.
    let raw = &series.gyr_rad_s;
    let restored = declip_overlay(raw, gyro_bias, &DeclipSettings::default());
    let clipped = restored.iter().any(|r| !r.is_empty());
    let gyr_at = |k: usize| -> Vec3 {
        let mut w = raw[k] - gyro_bias;
        if !clipped {
            return w;
        }
        for (i, r) in restored.iter().enumerate() {
            if let Some(&v) = r.get(&k) {
                w.0[i] = v;
            }
        }
        w
    };
    let g_hat = g_hat.normalized()?;
    let e1 = {
        let t = if g_hat.x().abs() < 0.9 {
            Vec3::new(1.0, 0.0, 0.0)
        } else {
            Vec3::Y
        };
        (t - g_hat * t.dot(g_hat)).normalized()?
    };
    let e2 = g_hat.cross(e1);
    // The normal matrix and right-hand side of the three unknowns
    // (h1, h2, κ): the offset along e1, e2 and the gyro's common scale
    // error κ (module docs, 4).
    let mut a = [[0.0f64; 3]; 3];
    let mut b = [0.0f64; 3];
    let mut strides = 0usize;
    let mut rows: Vec<[Vec3; 4]> = Vec::new();
    // A stance whose middle rotates at most this RMS rate, rad/s: with the
    // 0.1 m lever arm of the stance detector the foot moves ≤ 2.5 cm/s there
    // (a walking foot-flat; a running foot rolls at 0.3–0.8 rad/s and its
    // strides are not used).
    const FLAT_RATE_RAD_S: f64 = 0.25;
    let flat = |s: &Stance| {
        let r = middle(s);
        let n = r.len() as f64;
        libm::sqrt(r.map(|k| gyr_at(k).norm_squared()).sum::<f64>() / n) <= FLAT_RATE_RAD_S
    };
    let pairs = stride_pairs(stances, series.sample_rate_hz);
    // The first stance at an instant: by bisection when the instants
    // increase, as the detector's do (the same stance as a search from the
    // start, without its cost of stances × strides).
    let increasing = stances.windows(2).all(|w| w[0].instant < w[1].instant);
    let stance_at = |instant: usize| match increasing {
        true => stances
            .binary_search_by_key(&instant, |s| s.instant)
            .ok()
            .map(|i| &stances[i]),
        false => stances.iter().find(|s| s.instant == instant),
    };
    // The strides used (each its first mid-stance, last, and the first's
    // mean specific force), integrated together (`stride_rows`: two at a
    // time), then summed in their order.
    let mut used: Vec<(usize, usize, Vec3)> = Vec::new();
    for &(sa_i, z) in &pairs {
        let (Some(sa), Some(sz)) = (stance_at(sa_i), stance_at(z)) else {
            continue;
        };
        if !(flat(sa) && flat(sz)) || z >= raw.len() {
            continue;
        }
        let Some(f0) = Vec3::mean(&acc[middle(sa)]) else {
            continue;
        };
        if acc.get(sa_i..=z).is_none() {
            continue;
        }
        used.push((sa_i, z, f0));
    }
    let spans: Vec<(usize, usize)> = used.iter().map(|&(a, z, _)| (a, z - a + 1)).collect();
    let each = stride_rows(&spans, |k| acc[k], gyr_at, e1, e2, dt);
    for (&(sa_i, z, f0), &[m1, m2, y, m3]) in used.iter().zip(&each) {
        let y = y - f0 * ((z - sa_i) as f64 * dt);
        let m = [m1, m2, m3];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += m[i].dot(m[j]);
            }
            b[i] += m[i].dot(y);
        }
        rows.push([m1, m2, m3, y]);
        strides += 1;
    }
    if strides + 1 < MIN_STANCES {
        return None;
    }
    // The ridge on the offset's two unknowns only (module docs, 4): the
    // scale is left free, so that nothing a gyro scale explains is read
    // as an offset.
    let ridge = 1e-3 * (a[0][0] + a[1][1]) / 2.0;
    a[0][0] += ridge;
    a[1][1] += ridge;
    let inv = inverse_symmetric(&a)?;
    let x: [f64; 3] = core::array::from_fn(|i| (0..3).map(|j| inv[i][j] * b[j]).sum());
    let (h1, h2) = (x[0], x[1]);
    // Its standard error from the strides' own scatter (3 equations a
    // stride, 3 unknowns): used only when it is below a consumer part's
    // own 1σ offset (`strides::inertial::ACC_OFFSET_SIGMA_G`, 20 mG), i.e.
    // when the measurement says more than the prior. A run's few flat
    // strides (its slow start or end) measured 0.2 g on a calibrated
    // sensor (PyShoe 2017-11-27-11-12-44) with a standard error above it.
    // With the scale in the fit, an offset the strides cannot tell from a
    // gyro scale has a large standard error here (its covariance is the
    // inverse's block) and is refused, rather than fitted to 0.25 g.
    let dof = (3 * rows.len()).saturating_sub(3).max(1) as f64;
    let sigma2 = rows
        .iter()
        .map(|&[m1, m2, m3, y]| (y - m1 * h1 - m2 * h2 - m3 * x[2]).norm_squared())
        .sum::<f64>()
        / dof;
    // Cov = σ² A⁻¹; the trace of its offset block, and the scale's SE.
    let se = libm::sqrt(sigma2 * (inv[0][0] + inv[1][1]));
    let se_scale = libm::sqrt(sigma2 * inv[2][2]);
    // The nested model without the scale (κ = 0: the fit as it was), used
    // when the strides do not detect a scale (|κ| within
    // SCALE_DETECTED_SE of its standard error): then the scale's unknown
    // only inflates the offset's covariance (a gyro clipped far below its
    // peaks scatters the strides: PyShoe 2017-11-22-11-40-44 at ±5.2
    // rad/s read κ = 2.2 % and an offset of 0.23 m/s² standard error,
    // refused, against 0.17 m/s² used unclipped: −4.4 % distance). A
    // detected scale (the simulator's 1 %) keeps the joint fit.
    if libm::fabs(x[2]) <= SCALE_DETECTED_SE * se_scale {
        let det = a[0][0] * a[1][1] - a[0][1] * a[0][1];
        if !(det.is_finite() && det > 0.0) {
            return None;
        }
        let g1 = (a[1][1] * b[0] - a[0][1] * b[1]) / det;
        let g2 = (a[0][0] * b[1] - a[0][1] * b[0]) / det;
        let dof2 = (3 * rows.len()).saturating_sub(2).max(1) as f64;
        let s2 = rows
            .iter()
            .map(|&[m1, m2, _, y]| (y - m1 * g1 - m2 * g2).norm_squared())
            .sum::<f64>()
            / dof2;
        return Some(AccOffsetFit {
            offset_m_s2: e1 * g1 + e2 * g2,
            gyro_scale_error: 0.0,
            offset_se_m_s2: libm::sqrt(s2 * (a[0][0] + a[1][1]) / det),
            strides,
        });
    }
    Some(AccOffsetFit {
        offset_m_s2: e1 * h1 + e2 * h2,
        gyro_scale_error: x[2],
        offset_se_m_s2: se,
        strides,
    })
}

/// A gyro series with its clipped peaks restored ([`declip_axes`](crate::strides::declip::declip_axes)),
/// indexed as the series: the samples `declip_axes` would change, each
/// with its restored vector, in order, over the series itself.
struct Declipped<'a> {
    raw: &'a [Vec3],
    restored: Vec<(usize, Vec3)>,
}

impl<'a> Declipped<'a> {
    fn of(raw: &'a [Vec3]) -> Self {
        let axes = declip_overlay(raw, Vec3::ZERO, &DeclipSettings::default());
        let mut at: Vec<usize> = axes.iter().flat_map(|a| a.keys().copied()).collect();
        at.sort_unstable();
        at.dedup();
        let restored = at
            .into_iter()
            .map(|k| {
                let mut w = raw[k];
                for (i, a) in axes.iter().enumerate() {
                    if let Some(&v) = a.get(&k) {
                        w.0[i] = v;
                    }
                }
                (k, w)
            })
            .collect();
        Declipped { raw, restored }
    }

    /// The runs of consecutive restored samples within `span`, each as
    /// its first sample and the rotation the restoration added there
    /// (∫ (restored − raw) dt, rad, sensor axes): what
    /// `gait_offset_closure` propagates as the restoration's uncertainty
    /// (its module docs).
    fn restored_runs(&self, span: core::ops::Range<usize>, dt: f64) -> Vec<(usize, Vec3)> {
        let mut runs: Vec<(usize, Vec3)> = Vec::new();
        let mut end = 0;
        for &(k, w) in self.restored.iter().filter(|(k, _)| span.contains(k)) {
            let r = (w - self.raw[k]) * dt;
            match runs.last_mut() {
                Some((_, sum)) if end + 1 == k => *sum += r,
                _ => runs.push((k, r)),
            }
            end = k;
        }
        runs
    }
}

impl core::ops::Index<usize> for Declipped<'_> {
    type Output = Vec3;
    fn index(&self, k: usize) -> &Vec3 {
        if self.restored.is_empty() {
            return &self.raw[k];
        }
        match self.restored.binary_search_by_key(&k, |r| r.0) {
            Ok(i) => &self.restored[i].1,
            Err(_) => &self.raw[k],
        }
    }
}

/// A fitted gyro scale counts as detected beyond this many of its
/// standard errors (a three-sigma test of the nested model κ = 0).
const SCALE_DETECTED_SE: f64 = 3.0;

/// The inverse of a symmetric 3×3 matrix by its cofactors; `None` when it
/// is singular or not finite.
fn inverse_symmetric(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
    };
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    if !(det.is_finite() && det > 0.0) {
        return None;
    }
    Some(core::array::from_fn(|i| {
        core::array::from_fn(|j| c(j, i) / det)
    }))
}

/// Gravity in the sensor frame at each stride's first mid-stance, from the
/// strides between consecutive mid-stances `pairs`: the velocity is zero
/// at both ends, so the specific force `f − o`, turned into the first
/// mid-stance's frame by the gyro (`gyr` less `bias`), integrates to
/// gravity alone, `(1/T) ∫ R(t) (f(t) − o) dt = g`, whatever the foot does
/// in between and however it moves at mid-stance itself (a jogging foot
/// rolls there and its sensor accelerates: the mean over a stance's
/// middle read gravity 12 % long and 3° off on PyShoe 2017-11-27-11-19-16
/// with its rest cut off). On level ground the mid-stance frames differ
/// by a turn about the vertical only, so every stride gives the same g.
fn stride_gravities<G: core::ops::Index<usize, Output = Vec3> + ?Sized>(
    acc: &[Vec3],
    gyr: &G,
    bias: Vec3,
    o: Vec3,
    pairs: &[(usize, usize)],
    dt: f64,
) -> Vec<Vec3> {
    pairs
        .iter()
        .map(|&(a, z)| {
            let [y] = rotated_integrals(gyr, bias, a, z, dt, |k, q| [q.rotate(acc[k] - o)]);
            y * (1.0 / ((z - a) as f64 * dt))
        })
        .collect()
}

/// The median per axis of `v`, the centre [`strides_at_rest`] judges
/// each stride's g against: a "stride" whose ends are not both at rest (a
/// mid-stance read in a swing's slow turn) gives a wrong g, and a few of
/// them must not move it. `None` when empty.
fn median_vec(v: &[Vec3]) -> Option<Vec3> {
    (!v.is_empty()).then(|| {
        Vec3(core::array::from_fn(|i| {
            median(v.iter().map(|g| g[i]).collect())
        }))
    })
}

/// Gravity at mid-stance from the strides ([`stride_gravities`], their
/// mean; the strides already those at rest, [`strides_at_rest`]). `None`
/// without strides.
fn strapdown_gravity<G: core::ops::Index<usize, Output = Vec3> + ?Sized>(
    acc: &[Vec3],
    gyr: &G,
    bias: Vec3,
    o: Vec3,
    pairs: &[(usize, usize)],
    dt: f64,
) -> Option<Vec3> {
    let each = stride_gravities(acc, gyr, bias, o, pairs, dt);
    (!each.is_empty())
        .then(|| each.iter().fold(Vec3::ZERO, |s, &g| s + g) * (1.0 / each.len() as f64))
}

/// The strides of `pairs` whose ends are both at rest: the speed change
/// `T ‖g_k − g‖` from each stride's gravity ([`stride_gravities`]) against
/// their median at most [`MAX_STANCE_SPEED_CHANGE_M_S`]; all of them when
/// fewer than three would be left.
fn strides_at_rest<G: core::ops::Index<usize, Output = Vec3> + ?Sized>(
    acc: &[Vec3],
    gyr: &G,
    bias: Vec3,
    pairs: Vec<(usize, usize)>,
    dt: f64,
) -> Vec<(usize, usize)> {
    let each = stride_gravities(acc, gyr, bias, Vec3::ZERO, &pairs, dt);
    let Some(g) = median_vec(&each) else {
        return pairs;
    };
    let kept: Vec<(usize, usize)> = pairs
        .iter()
        .zip(&each)
        .filter(|(&(a, z), &gk)| {
            ((gk - g) * ((z - a) as f64 * dt)).norm() <= MAX_STANCE_SPEED_CHANGE_M_S
        })
        .map(|(&p, _)| p)
        .collect();
    if kept.len() + 1 < MIN_STANCES {
        pairs
    } else {
        kept
    }
}

/// Calibrates `series` (raw, SI) from its gait (module docs), or says why it
/// cannot.
pub fn calibrate_from_gait(series: &ImuSeries) -> Result<GaitCalibration, &'static str> {
    let n = series.len();
    if n == 0 {
        return Err("the recording is empty");
    }
    let dt = series.dt_s();
    let (acc, gyr) = (&series.acc_m_s2, &series.gyr_rad_s);
    // First guess: the rate per axis and ‖a‖ where the foot is stillest
    // (`axes::stillest_windows_of`: the mid-stances, the median over them).
    // Not the whole recording's medians: the foot is in stance for 35–60 %
    // of a walking stride but 25–30 % of a fast run's, whose median ‖a‖ is
    // 3–4 g (a simulated 5.5 m/s run: 3.6 g) and whose median rate per axis
    // is the swing's; a stance detector fed a 3.6× low gain finds the wrong
    // stances.
    let still = crate::axes::stillest_windows_of(series);
    let still_means = |v: &[Vec3]| -> Vec<Vec3> {
        still
            .iter()
            .filter_map(|r| Vec3::mean(&v[r.clone()]))
            .collect()
    };
    let (still_acc, still_gyr) = (still_means(acc), still_means(gyr));
    let mut bias = Vec3(core::array::from_fn(|i| {
        median(still_gyr.iter().map(|w| w[i]).collect())
    }));
    let norm = median(still_acc.iter().map(|a| a.norm()).collect());
    if !(norm.is_finite() && norm > 0.0) {
        return Err("the accelerometer reads no gravity");
    }
    let mut gain = STANDARD_GRAVITY_M_S2 / norm;
    // The tilt residuals read the gyro with its clipped peaks restored
    // ([`declip_axes`], as the accelerometer offset below does): a
    // clipped swing loses rotation about the clipped axis, which the fit
    // would otherwise read as offset (a ±400 °/s gyro at 6.5 m/s clips in
    // every swing: 0.15 rad/s of offset read on its pitch axis).
    // (Read through the restored samples kept apart, [`Declipped`]: no
    // whole-recording copy, the same values: issue 21.)
    let gyr_fit = Declipped::of(gyr);
    let mut result = Err("no gait cycle found");
    // Gravity's direction the previous pass found, for the next one's tilt
    // residuals.
    let mut g_prev: Option<Vec3> = None;
    for _pass in 0..2 {
        let stances = gait_stances(series, bias, gain)?;
        if stances.len() < MIN_STANCES {
            return Err("fewer than 4 stances (foot-flat moments of a gait) were found");
        }
        // 3. The offset along gravity: the stances' median rate along ĝ
        // (each axis's median of the stances' means, as the stream's
        // `stream_gait`): a turn in stance is a real rotation about the
        // vertical (the stream's pooled mean read 0.90 rad/s on PyShoe
        // 2017-11-22-11-40-44 cut of its rests, whose rest reads
        // 0.002 rad/s); the median keeps the stances that do not turn.
        // The pooled mean still starts the tilt closure across ĝ (as in
        // the stream).
        let stance_rates: Vec<Vec3> = stances
            .iter()
            .filter_map(|s| Vec3::mean(&gyr[middle(s)]))
            .collect();
        let stance_rate = Vec3::mean(&stance_rates).ok_or("no stance samples")?;
        let stance_median = median_vec(&stance_rates).ok_or("no stance samples")?;
        let means: Vec<Vec3> = stances
            .iter()
            .filter_map(|s| Vec3::mean(&acc[middle(s)]))
            .collect();
        let g_hat = match g_prev {
            Some(g) => g,
            None => Vec3::mean(&means)
                .and_then(Vec3::normalized)
                .ok_or("the accelerometer reads no gravity")?,
        };
        let b_along = stance_median.dot(g_hat);
        // 2. Across gravity: zero net tilt between consecutive mid-stances.
        let pairs = strides_at_rest(
            acc,
            &gyr_fit,
            bias,
            stride_pairs(&stances, series.sample_rate_hz),
            dt,
        );
        if pairs.len() + 1 < MIN_STANCES {
            return Err("fewer than 3 strides between consecutive stances were found");
        }
        // A basis across ĝ.
        let e1 = {
            let t = if g_hat.x().abs() < 0.9 {
                Vec3::new(1.0, 0.0, 0.0)
            } else {
                Vec3::Y
            };
            (t - g_hat * t.dot(g_hat))
                .normalized()
                .ok_or("no basis across gravity")?
        };
        let e2 = g_hat.cross(e1);
        // Start across ĝ from the stance mean (exact for a foot-flat walk).
        let mut h = [stance_rate.dot(e1), stance_rate.dot(e2)];
        let bias_of = |h: [f64; 2]| g_hat * b_along + e1 * h[0] + e2 * h[1];
        let residuals = |b: Vec3| -> Vec<[f64; 2]> {
            pairs
                .iter()
                .map(|&(a, z)| {
                    let r = net_rotation(&gyr_fit, a, z, b, dt).rotate(g_hat) - g_hat;
                    [r.dot(e1), r.dot(e2)]
                })
                .collect()
        };
        for _ in 0..4 {
            let b = bias_of(h);
            let r0 = residuals(b);
            let delta = 1e-3; // rad/s
            let jac: [Vec<[f64; 2]>; 2] = core::array::from_fn(|j| {
                let mut hd = h;
                hd[j] += delta;
                residuals(bias_of(hd))
                    .iter()
                    .zip(&r0)
                    .map(|(r, r0)| [(r[0] - r0[0]) / delta, (r[1] - r0[1]) / delta])
                    .collect()
            });
            // Normal equations JᵀJ Δ = −Jᵀr (2×2).
            let (mut a11, mut a12, mut a22, mut g1, mut g2) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for k in 0..r0.len() {
                let (j1, j2) = (jac[0][k], jac[1][k]);
                a11 += j1[0] * j1[0] + j1[1] * j1[1];
                a12 += j1[0] * j2[0] + j1[1] * j2[1];
                a22 += j2[0] * j2[0] + j2[1] * j2[1];
                g1 += j1[0] * r0[k][0] + j1[1] * r0[k][1];
                g2 += j2[0] * r0[k][0] + j2[1] * r0[k][1];
            }
            let det = a11 * a22 - a12 * a12;
            if !(det.is_finite() && det > 1e-12) {
                return Err("the strides do not determine the gyro offset");
            }
            let step = [-(a22 * g1 - a12 * g2) / det, -(a11 * g2 - a12 * g1) / det];
            h = [h[0] + step[0], h[1] + step[1]];
            if step[0].abs().max(step[1].abs()) < 1e-6 {
                break;
            }
        }
        bias = bias_of(h);
        // 2'. The velocity closure from there ([`gait_closure`](super::gait_closure)): the
        // offset across ĝ with no level foot assumed.
        let closure = fit_closure(acc, &gyr_fit, &pairs, dt, bias, g_hat);
        if let Some(fit) = closure {
            bias = fit.bias_rad_s;
        }
        if !(bias.norm().is_finite()) {
            return Err("the gyro offset fit diverged");
        }
        // The rest's own plausibility bound (`RestSettings::
        // gyro_offset_max_rad_s`, 1 rad/s = 57 °/s, beyond any MEMS gyro's
        // offset): a larger one is a recording that turns throughout, not
        // a gait whose stances stand still.
        if bias.norm() > crate::calibration::rest::RestSettings::default().gyro_offset_max_rad_s {
            return Err("the gyro offset the stances imply is beyond any MEMS gyro's (over 1 rad/s): the recording turns throughout, no gait");
        }
        // 4. The accelerometer offset, then 1. gravity without it.
        let offset = accelerometer_offset(series, bias, g_hat, &stances);
        let o = offset.unwrap_or(Vec3::ZERO);
        // Gravity from the strides (module docs, 1), or, without them,
        // the stances' mean vector less the offset.
        let g_raw = match strapdown_gravity(acc, &gyr_fit, bias, o, &pairs, dt) {
            Some(g) => g,
            None => Vec3::mean(&means).ok_or("no stance samples")? - o,
        };
        // Its length from the mean vector, not the mean of each stride's
        // (or stance's) length: a stride whose ends still ring (a loose
        // strap, the shoe's vibration) or roll adds a zero-mean error e to
        // gravity, and ‖g + e‖ ≈ √(g² + e²) is biased long (a 6.5 m/s run
        // on a 3 mm strap read 1.8 g that way from the stances); across
        // the strides e averages out, and at every mid-stance gravity lies
        // the same way in the foot's frame (the foot is flat).
        let g_norm = g_raw.norm();
        let g_hat = g_raw
            .normalized()
            .ok_or("the accelerometer reads no gravity")?;
        gain = STANDARD_GRAVITY_M_S2 / g_norm;
        g_prev = Some(g_hat);
        // K_A: the closed form on the mean gravity, with the stances' mean
        // length (mG), as from a rest.
        let mg = GRAVITY_MG / STANDARD_GRAVITY_M_S2;
        let k_a = closed_form(&[g_hat * (g_norm * mg)]).map_err(|_| "no gravity")?;
        let means_mg: Vec<Vec3> = means.iter().map(|&m| (m - o) * mg).collect();
        result = Ok(GaitCalibration {
            calibration: Calibration {
                k_a,
                gyro_bias_rad_s: bias,
                k_omega: Mat3::IDENTITY,
                acc_offset_m_s2: offset,
            },
            stances: stances.len(),
            strides: pairs.len(),
            // The first stance a stride at rest starts from (not one read
            // in a swing the recording starts in).
            first_stance: stances
                .iter()
                .find(|s| s.instant == pairs[0].0)
                .map_or_else(|| middle(&stances[0]), middle),
            accelerometer_loss: (loss(&Mat3::IDENTITY, &means_mg), loss(&k_a, &means_mg)),
            closure_rms_m_s: closure.map(|c| c.rms_m_s),
        });
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::stride_row::stride_row;

    #[test]
    fn the_net_rotation_of_a_constant_rate_is_its_angle() {
        let gyr = alloc::vec![Vec3::new(0.0, 0.0, 0.5); 100];
        let q = net_rotation(&gyr, 0, 100, Vec3::new(0.0, 0.0, 0.25), 0.01);
        assert!((q.angle_rad() - 0.25).abs() < 1e-9, "{}", q.angle_rad());
    }
    /// A stride-like motion, `n + 1` samples `dt` apart: the rates (a
    /// pitch swing with roll and yaw) and a specific force that varies.
    fn stride_like(n: usize, dt: f64) -> (Vec<Vec3>, Vec<Vec3>) {
        let t = |k: usize| k as f64 * dt;
        let gyr = (0..=n)
            .map(|k| {
                let t = t(k);
                Vec3::new(
                    0.8 * libm::sin(3.1 * t),
                    6.0 * libm::sin(core::f64::consts::PI * t),
                    -1.5 * libm::cos(2.3 * t),
                )
            })
            .collect();
        let acc = (0..=n)
            .map(|k| {
                let t = t(k);
                Vec3::new(2.0 * libm::cos(5.0 * t), 0.5, 9.8 + 4.0 * libm::sin(7.0 * t))
            })
            .collect();
        (gyr, acc)
    }
    /// [`stride_row`]'s own loop (the attitude's matrix, the plain sum for
    /// the trapezoid) gives the rows [`rotated_integrals`] with the
    /// quaternion's rotations gave (`∫ (R − I) e dt` term by term,
    /// `∫ R f dt`, its scale derivative) to rounding: a stride-like
    /// motion ([`stride_like`]), 300 samples at 100 Hz, the basis of a
    /// tilted gravity.
    #[test]
    fn the_matrix_stride_row_is_the_quaternion_one() {
        let dt = 0.01;
        let n = 300;
        let (gyr, acc) = stride_like(n, dt);
        let g = Vec3::new(0.2, -0.3, 1.0).normalized().unwrap();
        let e1 = (Vec3::new(1.0, 0.0, 0.0) - g * g.x()).normalized().unwrap();
        let e2 = g.cross(e1);
        let (a, z) = (7, n - 3);
        let got = stride_row(&acc[a..=z], &gyr[a..=z], e1, e2, dt);
        let mut psi = Vec3::ZERO;
        let want = rotated_integrals(&gyr, Vec3::ZERO, a, z, dt, |k, q| {
            if k > a {
                psi += q.rotate((gyr[k - 1] + gyr[k]) * 0.5) * dt;
            }
            let rf = q.rotate(acc[k]);
            [q.rotate(e1) - e1, q.rotate(e2) - e2, rf, psi.cross(rf)]
        });
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            // Rounding: ≈ 10⁻¹⁶ of each integrand's size (≤ 50) a step
            // over ≈ 300 steps.
            let err = (*g - *w).norm();
            assert!(err <= 1e-11 * (1.0 + w.norm()), "term {i}: {g:?} vs {w:?} ({err})");
            assert!(w.norm() > 1e-3, "term {i} must not vanish: {w:?}");
        }
    }
    #[test]
    fn the_scale_derivative_is_the_central_difference_of_the_integral() {
        // A stride-like motion: a pitch swing with roll and yaw, and a
        // specific force that varies, 200 samples at 100 Hz.
        let dt = 0.01;
        let n = 200;
        let (gyr, acc) = stride_like(n, dt);
        let (e1, e2) = (Vec3::new(1.0, 0.0, 0.0), Vec3::Y);
        let [_, _, y, m3] = stride_row(&acc, &gyr, e1, e2, dt);
        // Central difference of ∫ R f dt in κ: its error is h² times the
        // third derivative (≈ 10⁻¹⁰ of it here) plus rounding ≈ ε ‖y‖ / h
        // (≈ 10⁻¹⁰ m/s), far below the bound.
        let h = 1e-5;
        let at = |kappa: f64| {
            let g: Vec<Vec3> = gyr.iter().map(|&w| w * (1.0 + kappa)).collect();
            let [y] = rotated_integrals(&g, Vec3::ZERO, 0, n, dt, |k, q| [q.rotate(acc[k])]);
            y
        };
        let central = (at(h) - at(-h)) * (0.5 / h);
        let err = (m3 - central).norm();
        assert!(
            err <= 1e-6 * central.norm(),
            "analytic {m3:?} vs central {central:?} ({err}), y {y:?}"
        );
        assert!(central.norm() > 1.0, "the motion must depend on the scale");
    }
}
