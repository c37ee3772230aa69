//! Phase I without a rest, in a stream (issue 18, item 2): the first
//! strides' raw samples, kept in the memory of the history ring (which the
//! analyser fills only once calibrated), calibrate the stream from its
//! gait as the batch does ([`gait`](crate::calibration::gait),
//! [`gait_closure`](crate::calibration::gait_closure)); the stream then
//! replays them and goes on (docs/streaming.md, row "Rest").
//!
//! - **Storage**: one raw sample (local frame, SI, `f32`: what the stream
//!   would have processed) per history [`Slot`] (24 of its 28 bytes: six `f32`, bit
//!   for bit, [`pack`] / [`unpack`]), so no byte of state is added: the
//!   ring holds up to `N` samples, here at most [`BUFFER_S`] (2.7 s).
//! - **Stances**: the mid-stance instants are the least windowed RMS rate
//!   (the stance detector's window, `StanceSettings::window_s`) of each run
//!   under `stance_gyro_rad_s`, at least `min_stride_s` apart (the lower
//!   rate kept): the batch detector's rate rules for its per-cycle minima
//!   ([`detect_stances`](crate::stance::detect_stances)), on the raw rate.
//!   (Merging runs closer than `min_swing_s`, as the batch merges its
//!   zero-velocity runs, chained a whole 3 m/s simulated run into one: its
//!   swing dips under the bound.)
//!   Its acceleration rule is left out, as the batch's gait calibration
//!   leaves it out on a fast run: the strides whose ends are not both at
//!   rest are dropped instead (the batch's `strides_at_rest`: the speed
//!   change `T ‖g_k − median g‖` at most 0.5 m/s).
//! - **Gravity** from the strides between consecutive mid-stances (the
//!   specific force, turned into the first mid-stance's frame by the gyro,
//!   integrates to `T g`: the batch's `stride_gravities`), its length
//!   giving K_A's scale, its direction at the first mid-stance the
//!   strapdown's initial tilt.
//! - **Gyro offset**: along gravity the stances' rate (each axis's median
//!   of the stances' window means: a turn in stance is a real rotation
//!   about the vertical, which the closure cannot tell from an offset,
//!   and the pooled mean took it for one); across it the
//!   batch's velocity closure ([`gait_closure`](crate::calibration::gait_closure):
//!   every stride's integral in one frame equals `T_k G`, Levenberg–Marquardt
//!   on the two components across ĝ, finite-difference Jacobian, at most
//!   [`MAX_ITERATIONS`]), from the stances' rate. Two passes, the
//!   second about the gravity the first found, as the batch.
//! - Not done here (the batch does them): the tilt closure's start (the
//!   closure starts from the stances' rate), the clipped peaks'
//!   restoration before the fit, the accelerometer offset across gravity,
//!   a second stance detection on calibrated signals.
//!
//! Arithmetic: the integrals in `f32` (as the stream's strapdown, the same
//! first-order quaternion step), the 2×2 solves in `f64`; all of it once,
//! when the buffer is full (≈ 80 passes over ≤ 1,080 samples: a few
//! million instructions once, none per sample).

use super::{closed_form_of_sums, Calibration, GRAVITY_MG};
use crate::math::{Mat3, Vec3};
use crate::math32::{add, dot, norm, scale, sub, Q, V3};
use crate::sensor::STANDARD_GRAVITY_M_S2;
use crate::stance::StanceSettings;
use crate::stream::slot::Slot;

/// Longest raw buffer, s: 2.7 s, the default history at 400 Hz (3–4
/// running strides, 2–3 walking ones). The replay emits at most the strides
/// it holds at once, and the analyser queues four.
pub const BUFFER_S: f64 = 2.7;
/// Most mid-stances read from the buffer.
pub const MAX_STANCES: usize = 8;
/// Fewest strides (pairs of consecutive mid-stances) to calibrate from:
/// two give six closure equations for the two offsets across gravity and
/// the three of `G` (the batch asks three of a whole recording).
pub const MIN_STRIDES: usize = 2;
/// Levenberg–Marquardt iterations at most (as `gait_closure`).
pub const MAX_ITERATIONS: usize = 20;
/// The batch's `MAX_STANCE_SPEED_CHANGE_M_S`: both ends of a stride at rest.
const MAX_SPEED_CHANGE_M_S: f32 = 0.5;
/// The batch's `MAX_STRIDE_S`: consecutive mid-stances further apart are
/// no stride, s.
const MAX_STRIDE_S: f64 = 3.0;

/// The note of a stream calibrated from its first strides' gait (the
/// batch's "calibrated from the gait itself", for the stream's buffer):
/// the host's `siana analyze --stream` and the firmware print it.
pub const NOTE: &str = "no still period in the first strides: calibrated from the gait itself (gravity from the strides between mid-stances, the gyro offset from their velocity closure, level ground assumed; the first 2.7 s at most, replayed: the first strides come out late); start recordings with a few seconds standing still, or pass --calibration";

/// One raw sample in 24 of a history slot's 28 bytes, bit for bit (the
/// pivot's rate in G left zero).
pub fn pack(acc: V3, gyr: V3) -> Slot {
    let hi = |x: f32| (x.to_bits() >> 16) as u16;
    let lo = |x: f32| x.to_bits() as u16;
    Slot {
        wx: gyr[0],
        var_m2_s2: gyr[1],
        burst_cm_s2: hi(gyr[2]),
        gyro_rms: lo(gyr[2]),
        wx_fine: hi(acc[0]) as i16,
        wy: lo(acc[0]) as i16,
        v_mm_s: [hi(acc[1]) as i16, lo(acc[1]) as i16, hi(acc[2]) as i16],
        az_cm_s2: lo(acc[2]) as i16,
        w_g: [0; 2],
    }
}

/// The raw sample [`pack`] stored: `(acc, gyr)`.
pub fn unpack(s: &Slot) -> (V3, V3) {
    let f = |hi: u16, lo: u16| f32::from_bits((u32::from(hi) << 16) | u32::from(lo));
    let v = s.v_mm_s.map(|c| c as u16);
    (
        [
            f(s.wx_fine as u16, s.wy as u16),
            f(v[0], v[1]),
            f(v[2], s.az_cm_s2 as u16),
        ],
        [s.wx, s.var_m2_s2, f(s.burst_cm_s2, s.gyro_rms)],
    )
}

/// What the first strides gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitStart {
    pub calibration: Calibration,
    /// Gravity in the calibrated sensor frame: the strides' mean, which
    /// K_A turns to the vertical, as a rest's mean is (the stance rule's
    /// vertical). Not the first stride's own: one stride's gravity can be
    /// far off the mean (PyShoe 2017-11-22-11-40-44 cut of its rests: 40°,
    /// beyond the stance rule's ≈ 30°, so every second mid-stance was
    /// missed and the cut streamed 66.2 m against the batch's 36.1 m;
    /// with the mean, 36.9 m; the other days' cuts unchanged), m/s².
    pub mean_acc_m_s2: Vec3,
    /// … and at the buffer's first sample, turned there by the gyro (the
    /// strapdown's initial tilt: the replay starts at sample 0, so that
    /// the landing before the first mid-stance is seen; the batch runs its
    /// trajectory backwards from the first stance, `strides::start`), m/s².
    pub start_acc_m_s2: Vec3,
    /// The first mid-stance of a stride at rest, buffer samples.
    pub first: usize,
    /// The stance run around `first`, buffer samples `[start, end)`.
    pub stance: (usize, usize),
    /// Strides the closure was fitted on.
    pub strides: usize,
    /// Its RMS residual a stride, m/s.
    pub rms_m_s: f64,
}

/// The mid-stances: `(instant, run start, run end)`, at most [`MAX_STANCES`].
type Stances = ([(usize, usize, usize); MAX_STANCES], usize);

#[inline(never)]
fn find_stances(n: usize, raw: &impl Fn(usize) -> (V3, V3), fs: f64, s: &StanceSettings) -> Stances {
    let half = ((s.window_s * fs * 0.5) as usize).max(1);
    let bound = s.stance_gyro_rad_s as f32;
    let bound2 = bound * bound;
    let min_stride = (s.min_stride_s * fs) as usize;
    let mut out: Stances = ([(0, 0, 0); MAX_STANCES], 0);
    let mut rates = [f32::MAX; MAX_STANCES];
    let mut keep = |out: &mut Stances, c: (usize, f32, usize, usize)| {
        let (ref mut list, ref mut count) = *out;
        let item = (c.0, c.2, c.3 + 1);
        if *count > 0 && c.0 - list[*count - 1].0 < min_stride {
            if c.1 < rates[*count - 1] {
                list[*count - 1] = item;
                rates[*count - 1] = c.1;
            }
        } else if *count < MAX_STANCES {
            list[*count] = item;
            rates[*count] = c.1;
            *count += 1;
        }
    };
    // (least rate's sample, its mean square rate, run start, last sample under the bound)
    let mut run: Option<(usize, f32, usize, usize)> = None;
    for k in half..n.saturating_sub(half) {
        let mut sum = 0.0f32;
        for i in k - half..=k + half {
            let w = raw(i).1;
            sum += dot(w, w);
        }
        let r2 = sum / (2 * half + 1) as f32;
        // NaN is no stance.
        if r2.is_nan() || r2 >= bound2 {
            continue;
        }
        match run.as_mut() {
            Some(c) if k - c.3 == 1 => {
                if r2 < c.1 {
                    (c.0, c.1) = (k, r2);
                }
                c.3 = k;
            }
            _ => {
                if let Some(c) = run.take() {
                    keep(&mut out, c);
                }
                run = Some((k, r2, k, k));
            }
        }
    }
    if let Some(c) = run {
        keep(&mut out, c);
    }
    out
}

/// The consecutive mid-stance pairs one stride apart, at most
/// `MAX_STANCES − 1`.
type Pairs = ([(usize, usize); MAX_STANCES], usize);

/// Each stride's specific force integrated in the frame of the first
/// pair's start (`m_k`, m/s), its duration `T_k` (s), and its gravity in
/// its own start's frame (`m_k / T_k` turned back), with the gyro less
/// `b`: the batch's `rotated_integrals` scheme (the rotation by the mean
/// of two consecutive rates, the trapezoid on the force), the stream's
/// first-order quaternion step.
#[inline(never)]
fn integrals(raw: &impl Fn(usize) -> (V3, V3), pairs: &Pairs, b: V3, dt: f32) -> [(V3, f32, V3); MAX_STANCES] {
    let mut out = [([0.0; 3], 0.0, [0.0; 3]); MAX_STANCES];
    let (list, count) = pairs;
    if *count == 0 {
        return out;
    }
    let mut q = Q::IDENTITY;
    let mut at = list[0].0;
    let mut w_prev = raw(at).1;
    let step = |q: Q, at: usize, w_prev: &mut V3| -> (Q, V3) {
        let (f, w) = raw(at + 1);
        let mean = scale(sub(scale(add(*w_prev, w), 0.5), b), dt);
        *w_prev = w;
        (q.product(Q::small_unnormalized(mean)).normalized(), f)
    };
    for (i, &(a, z)) in list[..*count].iter().enumerate() {
        while at < a {
            q = step(q, at, &mut w_prev).0;
            at += 1;
        }
        let q_a = q;
        let mut h_prev = q.rotate(raw(a).0);
        let mut m = [0.0f32; 3];
        while at < z {
            let (qn, f) = step(q, at, &mut w_prev);
            q = qn;
            at += 1;
            let h = q.rotate(f);
            m = add(m, scale(add(h_prev, h), 0.5 * dt));
            h_prev = h;
        }
        let t = (z - a) as f32 * dt;
        let conj = Q([q_a.0[0], -q_a.0[1], -q_a.0[2], -q_a.0[3]]);
        out[i] = (m, t, scale(conj.rotate(m), 1.0 / t));
    }
    out
}

/// The closure residuals `m_k − T_k G` (`G` their least-squares value),
/// three a stride, m/s, into `r`; their sum of squares.
#[inline(never)]
fn residuals(raw: &impl Fn(usize) -> (V3, V3), pairs: &Pairs, b: V3, dt: f32, r: &mut [f32; 3 * MAX_STANCES]) -> f32 {
    let each = integrals(raw, pairs, b, dt);
    let each = &each[..pairs.1];
    let (mut num, mut den) = ([0.0f32; 3], 0.0f32);
    for &(m, t, _) in each {
        num = add(num, scale(m, t));
        den += t * t;
    }
    let g = scale(num, 1.0 / den);
    let mut cost = 0.0;
    for (k, &(m, t, _)) in each.iter().enumerate() {
        let d = sub(m, scale(g, t));
        r[3 * k..3 * k + 3].copy_from_slice(&d);
        cost += dot(d, d);
    }
    cost
}

/// `Σ x_i y_i`. Out of line, as [`difference`]: the Cortex-M build unrolls
/// every loop without a call four times, which put 4 KB of `fit` in flash.
#[inline(never)]
fn dot_n(x: &[f32], y: &[f32]) -> f32 {
    x.iter().zip(y).map(|(x, y)| x * y).sum()
}

/// `x ← (x − y) s`.
#[inline(never)]
fn difference(x: &mut [f32], y: &[f32], s: f32) {
    for (x, y) in x.iter_mut().zip(y) {
        *x = (*x - y) * s;
    }
}

/// `v / ‖v‖`, `None` for a zero or non-finite `v`.
fn unit(v: V3) -> Option<V3> {
    let n = norm(v);
    (n > 0.0 && n.is_finite()).then(|| scale(v, 1.0 / n))
}

/// The velocity closure's Levenberg–Marquardt fit of the offset across
/// `g_hat` from `b` (`gait_closure::fit_closure`, bounded, in `f32`: the
/// residuals are ≳ 1e-3 m/s, their rounding ≈ 1e-6): the offset and the
/// RMS residual a stride, `None` when it does not converge.
#[inline(never)]
fn fit(raw: &impl Fn(usize) -> (V3, V3), pairs: &Pairs, dt: f32, b: V3, g_hat: V3) -> Option<(V3, f32)> {
    let t = if libm::fabsf(g_hat[0]) < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let e1 = unit(sub(t, scale(g_hat, dot(t, g_hat))))?;
    let basis = [e1, crate::math32::cross(g_hat, e1)];
    let m = 3 * pairs.1;
    let mut b = b;
    let mut r0 = [0.0f32; 3 * MAX_STANCES];
    let mut r = r0;
    let mut jac = [r0; 2];
    let mut c0 = residuals(raw, pairs, b, dt, &mut r0);
    // Finite-difference step, rad/s: far above the f32 integrals' rounding
    // (≈ 1e-6 m/s over a stride), far below any offset that matters.
    const DELTA: f32 = 1e-3;
    let mut lambda = 1e-3f32;
    for _ in 0..MAX_ITERATIONS {
        for (jj, e) in jac.iter_mut().zip(basis) {
            residuals(raw, pairs, add(b, scale(e, DELTA)), dt, jj);
            difference(&mut jj[..m], &r0[..m], 1.0 / DELTA);
        }
        let (j0, j1) = (&jac[0][..m], &jac[1][..m]);
        let a = [dot_n(j0, j0), dot_n(j0, j1), dot_n(j1, j1)];
        let g = [-dot_n(j0, &r0[..m]), -dot_n(j1, &r0[..m])];
        let mut moved = None;
        while lambda <= 1e6 {
            let (a11, a22) = (a[0] * (1.0 + lambda), a[2] * (1.0 + lambda));
            let det = a11 * a22 - a[1] * a[1];
            if !(det.is_finite() && det > 0.0) {
                return None;
            }
            let step = [(a22 * g[0] - a[1] * g[1]) / det, (a11 * g[1] - a[1] * g[0]) / det];
            let bn = add(b, add(scale(basis[0], step[0]), scale(basis[1], step[1])));
            let c = residuals(raw, pairs, bn, dt, &mut r);
            if c <= c0 {
                (b, r0, c0) = (bn, r, c);
                lambda = (lambda * 0.1).max(1e-9);
                moved = Some(step);
                break;
            }
            lambda *= 10.0;
        }
        // No step lowers the cost (at the minimum), or the step is under
        // 10 µrad/s (`gait_closure::STEP_RAD_S`).
        match moved {
            Some(s) if libm::fabsf(s[0]).max(libm::fabsf(s[1])) >= 1e-5 => {}
            _ => {
                let rms = crate::math32::sqrtf(c0 / pairs.1 as f32);
                return (norm(b).is_finite() && rms.is_finite()).then_some((b, rms));
            }
        }
    }
    None
}

/// The median of the `n` ≤ [`MAX_STANCES`] values `v` (an insertion sort:
/// a few values, and no sort routine in the firmware's flash).
#[inline(never)]
fn median(mut v: [f32; MAX_STANCES], n: usize) -> f32 {
    for i in 1..n {
        let mut k = i;
        while k > 0 && v[k - 1] > v[k] {
            v.swap(k - 1, k);
            k -= 1;
        }
    }
    v[n / 2]
}

/// Calibrates from the `n` raw samples `raw(k)` (local frame, SI) at `fs`
/// (module docs), or `None` when they hold fewer than [`MIN_STRIDES`]
/// strides at rest or the fit fails.
#[inline(never)]
pub fn calibrate(n: usize, raw: impl Fn(usize) -> (V3, V3), fs: f64, stance: &StanceSettings) -> Option<GaitStart> {
    let dt = (1.0 / fs) as f32;
    let (st, count) = find_stances(n, &raw, fs, stance);
    if count < MIN_STRIDES + 1 {
        return None;
    }
    // The stances' window means (the stance detector's window).
    let half = ((stance.window_s * fs * 0.5) as usize).max(1);
    // The rate: each axis's median of the stances' means, not their pooled
    // mean: a turn in stance (a real rotation about the vertical, up to
    // ≈ 50 °/s on the PyShoe walking cuts) moved the pooled mean's vertical
    // component to 0.90 rad/s on 2017-11-22-11-40-44 cut of its rests, where
    // the trial's rest reads 0.002 rad/s; the median keeps the stances that
    // do not turn (most of them).
    let mut acc_sum = [0.0f32; 3];
    let mut rates = [[0.0f32; MAX_STANCES]; 3];
    for (j, &(k, _, _)) in st[..count].iter().enumerate() {
        let mut gyr_sum = [0.0f32; 3];
        let mut samples = 0u32;
        for i in k.saturating_sub(half)..(k + half + 1).min(n) {
            let (a, w) = raw(i);
            acc_sum = add(acc_sum, a);
            gyr_sum = add(gyr_sum, w);
            samples += 1;
        }
        for (axis, r) in rates.iter_mut().enumerate() {
            r[j] = gyr_sum[axis] / samples.max(1) as f32;
        }
    }
    let stance_median: V3 = core::array::from_fn(|i| median(rates[i], count));
    // The pooled mean still starts the closure and tests the strides at
    // rest: started from the median, the 2017-11-22-11-40-44 cut's first
    // two buffers failed to calibrate (29 strides streamed, the batch 35).
    let stance_rate: V3 = core::array::from_fn(|i| rates[i][..count].iter().sum::<f32>() / count as f32);
    let mut pairs: Pairs = ([(0, 0); MAX_STANCES], 0);
    let max_gap = (MAX_STRIDE_S * fs) as usize;
    for p in st[..count].windows(2) {
        if p[1].0 - p[0].0 <= max_gap {
            pairs.0[pairs.1] = (p[0].0, p[1].0);
            pairs.1 += 1;
        }
    }
    if pairs.1 < MIN_STRIDES {
        return None;
    }
    // Both ends at rest: each stride's gravity against their median.
    let each = integrals(&raw, &pairs, stance_rate, dt);
    let med: V3 = core::array::from_fn(|i| median(each.map(|e| e.2[i]), pairs.1));
    let mut kept: Pairs = ([(0, 0); MAX_STANCES], 0);
    for (p, e) in pairs.0[..pairs.1].iter().zip(&each) {
        if norm(sub(e.2, med)) * e.1 <= MAX_SPEED_CHANGE_M_S {
            kept.0[kept.1] = *p;
            kept.1 += 1;
        }
    }
    if kept.1 >= MIN_STRIDES {
        pairs = kept;
    }
    // Along ĝ the stances' median rate, or, when the fit fails from it,
    // their pooled mean (as before the median); across ĝ the closure.
    let solve = |along: V3| {
    let mut g_hat = unit(acc_sum)?;
    let mut b = stance_rate;
    let mut rms = f32::NAN;
    let mut each = each;
    let mut g = [0.0f32; 3];
    for _pass in 0..2 {
        b = add(sub(b, scale(g_hat, dot(b, g_hat))), scale(g_hat, dot(along, g_hat)));
        (b, rms) = fit(&raw, &pairs, dt, b, g_hat)?;
        each = integrals(&raw, &pairs, b, dt);
        g = [0.0; 3];
        for e in &each[..pairs.1] {
            g = add(g, e.2);
        }
        g = scale(g, 1.0 / pairs.1 as f32);
        g_hat = unit(g)?;
    }
    // The rest's own plausibility bound (1 rad/s, beyond any MEMS gyro's).
    let b_norm = f64::from(norm(b));
    if b_norm.is_nan() || b_norm > crate::calibration::rest::RestSettings::default().gyro_offset_max_rad_s {
        return None;
    }
    Some((b, rms, each, g))
    };
    let (b, rms, each, g) = solve(stance_median).or_else(|| solve(stance_rate))?;
    let v64 = |v: V3| Vec3(v.map(f64::from));
    let g_mg = v64(g) * (GRAVITY_MG / STANDARD_GRAVITY_M_S2);
    let n2 = g_mg.norm_squared();
    let k_a = closed_form_of_sums(g_mg, n2, n2 * n2)?;
    let first = pairs.0[0].0;
    // Gravity at sample 0: the rotation from there to `first` (it turns
    // the frame at `first` into the frame at 0).
    let mut q = Q::IDENTITY;
    for k in 0..first {
        let w = scale(sub(scale(add(raw(k).1, raw(k + 1).1), 0.5), b), dt);
        q = q.product(Q::small_unnormalized(w)).normalized();
    }
    let stance = st[..count].iter().find(|s| s.0 == first).map_or((first, first + 1), |s| (s.1, s.2));
    Some(GaitStart {
        calibration: Calibration {
            k_a,
            gyro_bias_rad_s: v64(b),
            k_omega: Mat3::IDENTITY,
            acc_offset_m_s2: None,
        },
        mean_acc_m_s2: k_a.mul_vec(v64(g)),
        start_acc_m_s2: k_a.mul_vec(v64(q.rotate(each[0].2))),
        first,
        stance,
        strides: pairs.1,
        rms_m_s: f64::from(rms),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slot_holds_a_raw_sample_bit_for_bit() {
        let acc = [-9.80665, 1.5e-3, f32::MIN_POSITIVE];
        let gyr = [-0.0, 33.3, -1234.5];
        let (a, g) = unpack(&pack(acc, gyr));
        assert_eq!((a.map(f32::to_bits), g.map(f32::to_bits)), (acc.map(f32::to_bits), gyr.map(f32::to_bits)));
    }
}
