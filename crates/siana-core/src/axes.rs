//! The sensor frame read from the data (issue 18, item 4): whether the
//! gyroscope and the accelerometer agree on how the foot turns (which
//! checks the rate, the gyroscope unit and the handedness at once), where
//! gravity points, about which axis the swings rotate, and from these the
//! rotation to the local frame L (X right, Y forward, Z up) for `--axes auto`.
//!
//! The agreement is kinematics: a vector fixed in the world, seen from a
//! rotating sensor, turns as `ġ = g × ω` (ω the sensor's angular rate in
//! its own right-handed axes). Gravity is such a vector, and away from the
//! swing's accelerations the accelerometer reads it; so the least-squares
//! factor `s` in `ġ ≈ s (g × ω)` is +1 when the rate, the gyroscope unit and
//! the axes are right. A mirrored (left-handed) frame flips the cross
//! product: `s ≈ −1`. A rate assumed `k` times too high makes `ġ` (per
//! assumed second) `k` times too large: `s ≈ k`. A gyroscope unit `k` times
//! too small makes `ω` too small: `s ≈ k`.

use alloc::vec::Vec;

use crate::dsp::butterworth::{butter, FilterKind};
use crate::dsp::filtfilt::sosfiltfilt;
use crate::error::CoreError;
use crate::math::{Mat3, Vec3};
use crate::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};

/// Low-pass cut-off of both signals before `ġ` is differentiated, Hz: the
/// foot's roll over heel and forefoot and its swing rotation lie below it
/// (a stride is ≈ 1 Hz, a stance 0.2–0.7 s), impact ringing above it.
pub const GRAVITY_TURN_CUTOFF_HZ: f64 = 5.0;

/// A low-passed specific force within this share of 1 g counts as
/// gravity's direction: the linear acceleration is then small beside it.
pub const GRAVITY_TURN_MAX_DEVIATION: f64 = 0.15;

/// A sample is still (for gravity's direction) below this angular rate,
/// rad/s, with its specific force within [`STILL_MAX_DEVIATION`] of 1 g.
pub const STILL_MAX_RATE_RAD_S: f64 = 0.5;
/// See [`STILL_MAX_RATE_RAD_S`].
pub const STILL_MAX_DEVIATION: f64 = 0.05;

/// The swings' rotation axis is found from samples turning faster than
/// this, rad/s: a walking foot's swing peaks at 5–10 rad/s, running at
/// 10–20; stance rolls stay under it.
pub const SWING_MIN_RATE_RAD_S: f64 = 2.0;

/// How the gyroscope turns the accelerometer's gravity ([`gravity_turn`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravityTurn {
    /// The factor `s` in `ġ ≈ s (g × ω)`: +1 right, −1 mirrored, `k` for a
    /// rate `k` times too high or a gyroscope unit `k` times too small.
    pub factor: f64,
    /// Share of the variance of `ġ` the fit explains (0–1): how much the
    /// factor can be trusted.
    pub explained: f64,
    /// Samples used.
    pub samples: usize,
}

/// The least-squares factor of [`GravityTurn`], from both sensors low-passed
/// at [`GRAVITY_TURN_CUTOFF_HZ`] and the samples whose specific force is
/// within [`GRAVITY_TURN_MAX_DEVIATION`] of 1 g. `None` when the recording
/// is too short to filter or nothing turns.
pub fn gravity_turn(series: &ImuSeries) -> Result<Option<GravityTurn>, CoreError> {
    let fs = series.sample_rate_hz;
    let n = series.len();
    if fs <= 2.0 * GRAVITY_TURN_CUTOFF_HZ {
        return Ok(None);
    }
    let sos = butter(2, GRAVITY_TURN_CUTOFF_HZ, FilterKind::LowPass, fs)?;
    if n < 3 * crate::dsp::filtfilt::sosfiltfilt_padlen(&sos) + 3 {
        return Ok(None);
    }
    let mut a = [Vec::new(), Vec::new(), Vec::new()];
    let mut w = [Vec::new(), Vec::new(), Vec::new()];
    for k in 0..3 {
        a[k] = sosfiltfilt(&sos, &series.acc_axis(k))?;
        w[k] = sosfiltfilt(&sos, &series.gyr_axis(k))?;
    }
    let at = |c: &[Vec<f64>; 3], i: usize| Vec3::new(c[0][i], c[1][i], c[2][i]);
    let (mut num, mut den, mut total) = (0.0, 0.0, 0.0);
    let mut used = 0;
    for i in 1..n - 1 {
        let g = at(&a, i);
        if (g.norm() / STANDARD_GRAVITY_M_S2 - 1.0).abs() > GRAVITY_TURN_MAX_DEVIATION {
            continue;
        }
        let g_dot = (at(&a, i + 1) - at(&a, i - 1)) * (fs / 2.0);
        let predicted = g.cross(at(&w, i));
        num += g_dot.dot(predicted);
        den += predicted.norm_squared();
        total += g_dot.norm_squared();
        used += 1;
    }
    if den <= 0.0 || total <= 0.0 {
        return Ok(None);
    }
    let factor = num / den;
    // Residual of the fit against the variance of ġ.
    let residual = total - 2.0 * factor * num + factor * factor * den;
    Ok(Some(GravityTurn {
        factor,
        explained: (1.0 - residual / total).clamp(0.0, 1.0),
        samples: used,
    }))
}

/// A swing's edges: it starts and ends where the angular rate falls
/// below this, rad/s (the foot is then flat, or nearly, in stance).
pub const SWING_EDGE_RATE_RAD_S: f64 = 1.0;
/// A swing's peak angular rate is at least this, rad/s (a walking foot
/// swings at 5–10 rad/s; stance rolls and a shuffle stay under it).
pub const SWING_PEAK_RATE_RAD_S: f64 = 3.0;
/// Samples before a swing whose specific force levels its start, s.
pub const SWING_LEVEL_S: f64 = 0.02;

/// The swings of a recording: runs of samples turning faster than
/// [`SWING_EDGE_RATE_RAD_S`] that peak above [`SWING_PEAK_RATE_RAD_S`],
/// between slower stretches of at least [`SWING_LEVEL_S`] (a swing's own
/// sagittal rate crosses zero, briefly slow, inside it; the simulator's
/// swings do). Sample ranges, each with a slow stretch before it.
pub fn swings(series: &ImuSeries) -> Vec<core::ops::Range<usize>> {
    let level = (libm::ceil(SWING_LEVEL_S * series.sample_rate_hz) as usize).max(1);
    let w = &series.gyr_rad_s;
    let slow = |i: usize| w[i].norm() <= SWING_EDGE_RATE_RAD_S;
    let mut out = Vec::new();
    let mut i = 0;
    while i < w.len() {
        if slow(i) {
            i += 1;
            continue;
        }
        let start = i;
        let mut peak = 0.0f64;
        let mut end = i;
        // Until `level` slow samples in a row.
        let mut quiet = 0;
        while i < w.len() && quiet < level {
            if slow(i) {
                quiet += 1;
            } else {
                quiet = 0;
                peak = peak.max(w[i].norm());
                end = i + 1;
            }
            i += 1;
        }
        let settled = quiet >= level;
        let rested = start >= level && (start - level..start).all(slow);
        if peak >= SWING_PEAK_RATE_RAD_S && rested && settled {
            out.push(start..end);
        }
    }
    out
}

/// How well the swings end at rest when integrated ([`swing_rest`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingRest {
    /// Median over the swings of the speed left at the swing's end,
    /// divided by what gravity alone adds over the swing (g·T): 0 when
    /// every swing ends at rest; a frame, rate or gyroscope unit that
    /// turns gravity wrongly leaves a large share (0.3 and more).
    pub residual: f64,
    /// Swings integrated.
    pub swings: usize,
    /// Median swing duration, s (at the rate tried).
    pub median_swing_s: f64,
}

/// Strapdown integration of each swing ([`swings`]) from rest, its start
/// levelled by the specific force just before it: a foot swings from one
/// stance to the next, so in the right frame, at the right rate and with
/// the right gyroscope unit its velocity returns to about zero. Tried with
/// the rate multiplied by `rate_factor` and, with `mirror`, the frame made
/// left-handed (Z negated on both sensors). `None` without swings.
pub fn swing_rest(series: &ImuSeries, rate_factor: f64, mirror: bool) -> Option<SwingRest> {
    let fs = series.sample_rate_hz * rate_factor;
    let dt = 1.0 / fs;
    let flip = |v: Vec3| match mirror {
        true => Vec3::new(v.x(), v.y(), -v.z()),
        false => v,
    };
    let level = (libm::ceil(SWING_LEVEL_S * series.sample_rate_hz) as usize).max(1);
    let mut residuals: Vec<f64> = Vec::new();
    let mut durations: Vec<f64> = Vec::new();
    for r in swings(series) {
        let mut before = Vec3::ZERO;
        for a in &series.acc_m_s2[r.start - level..r.start] {
            before += flip(*a);
        }
        let mut q = crate::math::Quat::rotation_to(before, Vec3::Z);
        let mut v = Vec3::ZERO;
        for k in r.clone() {
            let a = q.rotate(flip(series.acc_m_s2[k]));
            v += (a - Vec3::Z * STANDARD_GRAVITY_M_S2) * dt;
            q = q.integrate_euler(flip(series.gyr_rad_s[k]), dt);
        }
        let t = r.len() as f64 * dt;
        residuals.push(v.norm() / (STANDARD_GRAVITY_M_S2 * t));
        durations.push(t);
    }
    if residuals.is_empty() {
        return None;
    }
    let median = |x: &mut Vec<f64>| {
        let m = x.len() / 2;
        *x.select_nth_unstable_by(m, f64::total_cmp).1
    };
    Some(SwingRest {
        residual: median(&mut residuals),
        swings: durations.len(),
        median_swing_s: median(&mut durations),
    })
}

/// Gravity's direction ("up", where the accelerometer reads +1 g) in the
/// series' frame: the mean specific force over its still samples
/// ([`STILL_MAX_RATE_RAD_S`], [`STILL_MAX_DEVIATION`]), or over every
/// sample when none is still (a run that never stops: the swing's
/// accelerations average out over whole strides, gravity does not).
pub fn up_direction(series: &ImuSeries) -> Option<Vec3> {
    let still = |i: &usize| {
        series.gyr_rad_s[*i].norm() < STILL_MAX_RATE_RAD_S
            && (series.acc_m_s2[*i].norm() / STANDARD_GRAVITY_M_S2 - 1.0).abs()
                < STILL_MAX_DEVIATION
    };
    let mut sum = Vec3::ZERO;
    let mut count = 0usize;
    for i in (0..series.len()).filter(still) {
        sum += series.acc_m_s2[i];
        count += 1;
    }
    if count == 0 {
        for a in &series.acc_m_s2 {
            sum += *a;
        }
    }
    sum.normalized()
}

/// The axis the swings rotate about, perpendicular to `up`: the principal
/// axis of the horizontal part of the angular rate over the samples faster
/// than [`SWING_MIN_RATE_RAD_S`] (the sagittal rotation dominates every
/// swing). Its sign makes the largest rates positive (the third moment of
/// the rate along it is positive), a rule of the data alone, so the axis
/// turns with the sensor; which way is forward is then decided by the
/// direction of travel (`SensorYaw::Auto`). `None` without swings.
pub fn swing_axis(series: &ImuSeries, up: Vec3) -> Option<Vec3> {
    // A basis of the horizontal plane.
    let helper = if up.x().abs() < 0.9 {
        Vec3::new(1.0, 0.0, 0.0)
    } else {
        Vec3::new(0.0, 1.0, 0.0)
    };
    let e1 = helper.cross(up).normalized()?;
    let e2 = up.cross(e1);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    let mut count = 0usize;
    for w in &series.gyr_rad_s {
        if w.norm() < SWING_MIN_RATE_RAD_S {
            continue;
        }
        let (x, y) = (w.dot(e1), w.dot(e2));
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
        count += 1;
    }
    if count < 10 {
        return None;
    }
    // Principal axis of the 2×2 covariance.
    let angle = 0.5 * libm::atan2(2.0 * sxy, sxx - syy);
    let mut axis = e1 * libm::cos(angle) + e2 * libm::sin(angle);
    let skew: f64 = series
        .gyr_rad_s
        .iter()
        .filter(|w| w.norm() >= SWING_MIN_RATE_RAD_S)
        .map(|w| libm::pow(w.dot(axis), 3.0))
        .sum();
    if skew < 0.0 {
        axis = -axis;
    }
    Some(axis)
}

/// The rotation `R` (rows: local X, Y, Z in the series' frame) with
/// `local = R · v`: Z up ([`up_direction`]), X along the swings' axis
/// ([`swing_axis`]), Y = Z × X. `None` when the recording has no swings.
pub fn auto_rotation(series: &ImuSeries) -> Option<Mat3> {
    let z = up_direction(series)?;
    let x = swing_axis(series, z)?;
    let y = z.cross(x);
    Some(Mat3([x.0, y.0, z.0]))
}

/// The angle between gravity's direction and the frame's ±Z axis, degrees
/// (0: along Z, up or down; 90: lying in the XY plane).
pub fn vertical_tilt_deg(up: Vec3) -> f64 {
    libm::acos(up.z().abs().min(1.0)).to_degrees()
}

/// The 99th percentile of the angular rate's magnitude, rad/s (a swing's
/// peak rate, robust to a few spikes). 0 for an empty series.
pub fn peak_rate_rad_s(series: &ImuSeries) -> f64 {
    let mut r: Vec<f64> = series.gyr_rad_s.iter().map(|w| w.norm()).collect();
    if r.is_empty() {
        return 0.0;
    }
    let k = (r.len() * 99 / 100).min(r.len() - 1);
    *r.select_nth_unstable_by(k, f64::total_cmp).1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sensor rocking about X (gravity turning in the YZ plane), exact
    /// kinematics: g(t) in the body = R(θ(t))ᵀ ẑ.
    fn rocking(fs: f64, rate_factor: f64, mirror: bool) -> ImuSeries {
        let n = (10.0 * fs) as usize;
        let mut s = ImuSeries {
            sample_rate_hz: fs * rate_factor,
            ..Default::default()
        };
        for i in 0..n {
            let t = i as f64 / fs;
            let theta = 0.5 * libm::sin(2.0 * core::f64::consts::PI * 1.0 * t);
            let theta_dot =
                0.5 * 2.0 * core::f64::consts::PI * libm::cos(2.0 * core::f64::consts::PI * t);
            // Body rotated by θ about X: gravity seen in the body.
            let g = Vec3::new(0.0, libm::sin(theta), libm::cos(theta)) * STANDARD_GRAVITY_M_S2;
            let w = Vec3::new(theta_dot, 0.0, 0.0);
            let (g, w) = match mirror {
                // z negated in both columns: a left-handed frame.
                true => (
                    Vec3::new(g.x(), g.y(), -g.z()),
                    Vec3::new(w.x(), w.y(), -w.z()),
                ),
                false => (g, w),
            };
            s.acc_m_s2.push(g);
            s.gyr_rad_s.push(w);
        }
        s
    }

    #[test]
    fn gravity_turn_reads_handedness_and_rate() {
        let right = gravity_turn(&rocking(200.0, 1.0, false)).unwrap().unwrap();
        assert!((right.factor - 1.0).abs() < 0.01, "{right:?}");
        let mirrored = gravity_turn(&rocking(200.0, 1.0, true)).unwrap().unwrap();
        assert!((mirrored.factor + 1.0).abs() < 0.01, "{mirrored:?}");
        // Read at twice its rate (the low-pass then sits at 2.5 Hz of the
        // true rate and takes a little more of the 1 Hz rocking: 1.6 %).
        let fast = gravity_turn(&rocking(200.0, 2.0, false)).unwrap().unwrap();
        assert!((fast.factor - 2.0).abs() < 0.05, "{fast:?}");
    }
}
