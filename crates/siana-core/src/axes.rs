//! The sensor frame read from the data (issue 18, item 4): whether the
//! rate, the gyroscope unit and the handedness fit the data, where gravity
//! points, about which axis the swings rotate, and from these the rotation
//! to the local frame L (X right, Y forward, Z up) for `--axes auto`.
//!
//! The test of rate, unit and handedness is the strapdown's own: a foot
//! swings from one stance to the next, so a swing integrated from rest
//! (attitude from the gyroscope, gravity removed from the specific force)
//! ends at rest only when the gyroscope turns the sensor the way the
//! accelerometer sees gravity turn. A mirrored (left-handed) frame turns it
//! the other way; a rate or gyroscope unit off by a factor turns it too
//! little or too much ([`swing_rest`]). (Tried first and dropped: the
//! least-squares factor of `ġ = g × ω` on the low-passed accelerometer,
//! which the swing's and the heel roll's own accelerations swamp on the
//! shared gait trials: it read −1 in their right frames.)

use alloc::vec::Vec;

use crate::math::{Mat3, Vec3};
use crate::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};

/// A sample is still (for gravity's direction) below this angular rate,
/// rad/s, with its specific force within [`STILL_MAX_DEVIATION`] of 1 g.
pub const STILL_MAX_RATE_RAD_S: f64 = 0.5;
/// See [`STILL_MAX_RATE_RAD_S`].
pub const STILL_MAX_DEVIATION: f64 = 0.05;

/// The swings' rotation axis is found from samples turning faster than
/// this, rad/s: a walking foot's swing peaks at 5–10 rad/s, running at
/// 10–20; stance rolls stay under it.
pub const SWING_MIN_RATE_RAD_S: f64 = 2.0;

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

/// Most swings [`swing_rest`] integrates: that many, evenly spread over the
/// recording, when it has more. The shared trials have at most 65; a
/// median over 128 is as good a test, and an hour's recording (≈ 4000
/// swings) is checked in the time of a few minutes'.
pub const MAX_SWINGS_INTEGRATED: usize = 128;

/// How well the swings end at rest when integrated ([`swing_rest`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingRest {
    /// Median over the swings of the speed left at the swing's end,
    /// divided by what gravity alone adds over the swing (g·T): 0 when
    /// every swing ends at rest; a frame, rate or gyroscope unit that
    /// turns gravity wrongly leaves a large share (0.3 and more).
    pub residual: f64,
    /// Swings found (at most [`MAX_SWINGS_INTEGRATED`] of them integrated).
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
    swing_rest_of(series, &swings(series), rate_factor, mirror)
}

/// [`swing_rest`] of the swings `all` (those [`swings`] finds in `series`:
/// they depend on neither the rate factor nor the mirroring, so a caller
/// trying several finds them once; finding them costs more than the
/// integration of at most [`MAX_SWINGS_INTEGRATED`] of them).
pub fn swing_rest_of(
    series: &ImuSeries,
    all: &[core::ops::Range<usize>],
    rate_factor: f64,
    mirror: bool,
) -> Option<SwingRest> {
    let fs = series.sample_rate_hz * rate_factor;
    let dt = 1.0 / fs;
    let flip = |v: Vec3| match mirror {
        true => Vec3::new(v.x(), v.y(), -v.z()),
        false => v,
    };
    let level = (libm::ceil(SWING_LEVEL_S * series.sample_rate_hz) as usize).max(1);
    let mut residuals: Vec<f64> = Vec::new();
    let mut durations: Vec<f64> = Vec::new();
    let step = all.len().div_ceil(MAX_SWINGS_INTEGRATED).max(1);
    for r in all.iter().step_by(step).cloned() {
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
        swings: all.len(),
        median_swing_s: median(&mut durations),
    })
}

/// Length of the windows [`stillest_windows`] ranks, s: short enough to
/// fit inside the flat part of a stance at 7 m/s (a stance of ≈ 0.17 s).
pub const STILLNESS_WINDOW_S: f64 = 0.02;
/// Share of the windows [`stillest_windows`] keeps: under the share of a
/// stride the foot is flat even in the fastest running (the middle third
/// of a stance of ≈ 28 % of the stride at 7 m/s is ≈ 9 %), so a recording
/// that never stands still keeps only mid-stances; one with a rest keeps
/// (mostly) the rest.
pub const STILLEST_FRACTION: f64 = 0.05;

/// The stillest windows of a recording, for what only a still foot shows
/// (gravity's magnitude and direction): consecutive windows of `window`
/// samples, ranked by the variance of each sensor over the window (the sum
/// over the axes), the `STILLEST_FRACTION` whose worse rank of the two is
/// lowest. Ranks, not values: the choice is the same in any unit and with
/// any constant offset or scale error of either sensor, so the check of a
/// unit can use it before the unit is known. `acc` and `gyr` give sample
/// `i`'s readings (any units); at least one window when `n ≥ window`.
pub fn stillest_windows(
    n: usize,
    window: usize,
    acc: impl Fn(usize) -> Vec3,
    gyr: impl Fn(usize) -> Vec3,
) -> Vec<core::ops::Range<usize>> {
    let window = window.max(1);
    let windows: Vec<core::ops::Range<usize>> = (0..n / window)
        .map(|w| w * window..(w + 1) * window)
        .collect();
    if windows.is_empty() {
        return windows;
    }
    let keep = ((windows.len() as f64 * STILLEST_FRACTION) as usize).clamp(1, windows.len());
    let (va, vg) = (window_keys(&windows, &acc), window_keys(&windows, &gyr));
    // A window whose worse rank is below `m` is among the `m` lowest of
    // both sensors, and those windows' ranks are their places in the `m`
    // lowest, sorted: with at least `keep` windows in both sets the `keep`
    // lowest keys are all among them (the worse rank orders first), and
    // no other window's rank is needed. `m` starts at `keep` (at most `m`
    // windows are in both) and doubles; at the windows' count it is the
    // full ranking. The same windows as ranking all of them (issue 21: the
    // two whole sorts were most of the check's cost), a test below.
    let len = windows.len();
    let mut m = keep;
    let mut ra = alloc::vec![usize::MAX; len];
    let mut rg = alloc::vec![usize::MAX; len];
    let mut keys: Vec<(usize, usize, usize)> = Vec::new();
    loop {
        lowest_ranks(&va, m, &mut ra);
        lowest_ranks(&vg, m, &mut rg);
        keys.clear();
        keys.extend(
            (0..len)
                .filter(|&i| ra[i] < m && rg[i] < m)
                .map(|i| (ra[i].max(rg[i]), ra[i] + rg[i], i)),
        );
        if keys.len() >= keep || m >= len {
            break;
        }
        m = (2 * m).min(len);
    }
    // The `keep` lowest keys (all distinct: the window's index is in them)
    // are a set that needs no sort, only a selection; handed out in window
    // order.
    if keep < keys.len() {
        keys.select_nth_unstable(keep - 1);
    }
    let mut chosen: Vec<usize> = keys[..keep.min(keys.len())].iter().map(|k| k.2).collect();
    chosen.sort_unstable();
    chosen.into_iter().map(|i| windows[i].clone()).collect()
}

/// Each window's variance (`Σ‖f(i) − mean‖² / k`) among `windows` as a
/// key ordered as `total_cmp` orders the variances, with the window's
/// index (ties in window order): the pair `(total_order_key, index)`
/// packed in one `u128` ordered as the pair is ([`pack_key`]), so the
/// selection and the sort compare inline (issue 21: the pairs' comparison
/// was a call each, ≈ 20 instructions a sample on the simulated 10-minute
/// run, callgrind; the keys are distinct, so the same selection). Generic
/// in `f`, so the per-sample reads inline (this runs over every sample of
/// a recording).
fn window_keys<F: Fn(usize) -> Vec3>(
    windows: &[core::ops::Range<usize>],
    f: &F,
) -> Vec<u128> {
    let variance = |r: core::ops::Range<usize>| {
        let k = r.len() as f64;
        let mean = r.clone().fold(Vec3::ZERO, |s, i| s + f(i)) * (1.0 / k);
        r.fold(0.0, |s, i| s + (f(i) - mean).norm_squared()) / k
    };
    windows
        .iter()
        .enumerate()
        .map(|(i, r)| pack_key(total_order_key(variance(r.clone())), i))
        .collect()
}

/// `(key, index)` as one `u128` whose order is the pair's: the key's sign
/// bit flipped (`i64` order as `u64` order) in the high half, the index in
/// the low one.
fn pack_key(key: i64, index: usize) -> u128 {
    (u128::from((key as u64) ^ (1 << 63)) << 64) | index as u128
}

/// The rank of each of the `m` lowest of `keys` (all distinct: (key,
/// index) pairs, so an unstable selection and sort give the stable order
/// of `total_cmp`) into `rank`, by index; the others' ranks are left as
/// they were (at least `m`, or `usize::MAX`).
fn lowest_ranks(keys: &[u128], m: usize, rank: &mut [usize]) {
    let mut lowest = keys.to_vec();
    if m < lowest.len() {
        lowest.select_nth_unstable(m - 1);
        lowest.truncate(m);
    }
    lowest.sort_unstable();
    for (k, &p) in lowest.iter().enumerate() {
        // The index: the low half.
        rank[p as u64 as usize] = k;
    }
}

/// An integer ordered as [`f64::total_cmp`] orders `x` (the transform it
/// documents: negative numbers' bits other than the sign flipped).
fn total_order_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    bits ^ ((((bits >> 63) as u64) >> 1) as i64)
}

/// [`stillest_windows`] of a series, with windows of
/// [`STILLNESS_WINDOW_S`] at its rate.
pub fn stillest_windows_of(series: &ImuSeries) -> Vec<core::ops::Range<usize>> {
    let window = libm::round(STILLNESS_WINDOW_S * series.sample_rate_hz) as usize;
    stillest_windows(
        series.len(),
        window,
        |i| series.acc_m_s2[i],
        |i| series.gyr_rad_s[i],
    )
}

/// Gravity's direction ("up", where the accelerometer reads +1 g) in the
/// series' frame: the mean specific force over its still samples
/// ([`STILL_MAX_RATE_RAD_S`], [`STILL_MAX_DEVIATION`]), or, when none is
/// still (a run that never stops), over its stillest windows
/// ([`stillest_windows_of`]: the mid-stances, where the foot is flat).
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
        for r in stillest_windows_of(series) {
            for a in &series.acc_m_s2[r] {
                sum += *a;
            }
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
    use crate::math::Quat;

    /// The stable sorts `stillest_windows` used before its selection
    /// (issue 21), by hand: the same windows, in the same order, on seeded
    /// random readings with many ties (readings on a coarse grid, windows
    /// of constant readings, negative zeros), for several window lengths.
    #[test]
    fn the_stillest_windows_are_those_of_the_stable_sorts() {
        fn reference(
            n: usize,
            window: usize,
            acc: &dyn Fn(usize) -> Vec3,
            gyr: &dyn Fn(usize) -> Vec3,
        ) -> Vec<core::ops::Range<usize>> {
            let windows: Vec<_> = (0..n / window).map(|w| w * window..(w + 1) * window).collect();
            let ranks = |f: &dyn Fn(usize) -> Vec3| {
                let v: Vec<f64> = windows
                    .iter()
                    .map(|r| {
                        let k = r.len() as f64;
                        let mean = r.clone().fold(Vec3::ZERO, |s, i| s + f(i)) * (1.0 / k);
                        r.clone().fold(0.0, |s, i| s + (f(i) - mean).norm_squared()) / k
                    })
                    .collect();
                let mut order: Vec<usize> = (0..v.len()).collect();
                order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
                let mut rank = alloc::vec![0usize; v.len()];
                for (k, &i) in order.iter().enumerate() {
                    rank[i] = k;
                }
                rank
            };
            let (ra, rg) = (ranks(acc), ranks(gyr));
            let mut order: Vec<usize> = (0..windows.len()).collect();
            order.sort_by_key(|&i| (ra[i].max(rg[i]), ra[i] + rg[i], i));
            let keep = ((windows.len() as f64 * STILLEST_FRACTION) as usize).max(1);
            let mut out: Vec<_> = order[..keep.min(order.len())].iter().map(|&i| windows[i].clone()).collect();
            out.sort_by_key(|r| r.start);
            out
        }
        let mut next = crate::xorshift64(0x9e37_79b9_7f4a_7c15_u64);
        // `apart`: the two sensors still at different times (overlapping
        // by one window in 50 at most), so that the `keep` lowest of each
        // have few windows in common and the selection widens its search.
        for apart in [false, true] {
            for (n, window) in [(5000, 8), (4096, 1), (999, 40), (7, 8), (300, 3), (40_000, 8)] {
                let mut a = Vec::new();
                let mut g = Vec::new();
                for i in 0..n {
                    let still_a = (i / 50) % 3 == 0;
                    let still_g = match apart {
                        false => still_a,
                        true => ((i + 1) / 50) % 3 == 1,
                    };
                    let mut r = |still: bool| if still { 0.0 } else { (next() % 5) as f64 - 2.0 };
                    a.push(Vec3::new(r(still_a), r(still_a), -0.0 + r(still_a)));
                    g.push(Vec3::new(r(still_g), r(still_g), r(still_g)));
                }
                let (fa, fg) = (|i: usize| a[i], |i: usize| g[i]);
                assert_eq!(
                    stillest_windows(n, window, fa, fg),
                    reference(n, window, &fa, &fg),
                    "{n} {window} {apart}"
                );
            }
        }
    }

    /// A foot-like swing, exact kinematics: from rest, the sensor pitches
    /// about X by θ(t) = A sin²(πt/T)·sin(2πt/T) (back to level at T) while
    /// it moves forward and up and comes to rest again; specific force and
    /// rate derived from that motion, sampled at `fs`, with still stretches
    /// around each swing.
    fn swings_series(fs: f64) -> ImuSeries {
        let (t_swing, still) = (0.5, 0.3);
        let mut s = ImuSeries {
            sample_rate_hz: fs,
            ..Default::default()
        };
        let g = Vec3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2);
        let pi = core::f64::consts::PI;
        for _ in 0..10 {
            for _ in 0..(still * fs) as usize {
                s.acc_m_s2.push(g);
                s.gyr_rad_s.push(Vec3::ZERO);
            }
            let n = (t_swing * fs) as usize;
            for i in 0..n {
                let t = i as f64 / fs;
                let u = pi * t / t_swing;
                // Pitch and its rate.
                let a = 1.2;
                let theta = a * libm::sin(u) * libm::sin(u) * libm::sin(2.0 * u);
                let d = |t: f64| {
                    let u = pi * t / t_swing;
                    a * libm::sin(u) * libm::sin(u) * libm::sin(2.0 * u)
                };
                let h = 1e-5;
                let theta_dot = (d(t + h) - d(t - h)) / (2.0 * h);
                // World acceleration, forward and vertical, of the same
                // smooth shape: its integral over the swing is zero (the
                // foot ends at rest) and it starts as gently as the pitch.
                let acc_y = 40.0 * libm::sin(u) * libm::sin(u) * libm::sin(2.0 * u);
                let acc_z = 15.0 * libm::sin(u) * libm::sin(u) * libm::sin(4.0 * u);
                let world = Vec3::new(0.0, acc_y, acc_z) + g;
                // Body from world: rotation by θ about X.
                let q = Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), theta);
                s.acc_m_s2.push(q.conjugate().rotate(world));
                s.gyr_rad_s.push(Vec3::new(theta_dot, 0.0, 0.0));
            }
        }
        s
    }

    #[test]
    fn swings_end_at_rest_only_at_the_right_rate_and_handedness() {
        let s = swings_series(400.0);
        let right = swing_rest(&s, 1.0, false).unwrap();
        assert_eq!(right.swings, 10);
        let mirrored = swing_rest(&s, 1.0, true).unwrap();
        let fast = swing_rest(&s, 2.0, false).unwrap();
        let slow = swing_rest(&s, 0.5, false).unwrap();
        for wrong in [mirrored, fast, slow] {
            assert!(
                wrong.residual > 3.0 * right.residual,
                "{right:?} vs {wrong:?}"
            );
        }
    }

    #[test]
    fn the_auto_rotation_turns_with_the_sensor() {
        let s = swings_series(400.0);
        let r = auto_rotation(&s).unwrap();
        // Up along Z, the swing axis along ±X.
        assert!((r.0[2][2] - 1.0).abs() < 1e-9, "{r:?}");
        assert!(r.0[0][0].abs() > 0.999, "{r:?}");
        // The same recording turned by any rotation gives the rotation
        // that undoes the turn.
        let turn = Quat::from_axis_angle(Vec3::new(0.3, -0.5, 0.8), 2.0).to_matrix();
        let mut turned = s.clone();
        turned.rotate(&turn);
        let r2 = auto_rotation(&turned).unwrap();
        let back = r2.mul_mat(&turn);
        assert!(back.frobenius_distance(&r) < 1e-9, "{back:?} vs {r:?}");
    }
}

#[cfg(test)]
mod pack_key_tests {
    use super::*;
    use alloc::vec::Vec;

    /// The packed `(total_order_key, index)` orders as `f64::total_cmp`
    /// then the index order, over the values whose order is special (both
    /// NaNs, both infinities, both zeros, the subnormals next to zero) and
    /// equal keys at different indices (0 to `usize::MAX`).
    #[test]
    fn the_packed_key_orders_as_total_cmp_then_index() {
        let values = [
            -f64::NAN,
            f64::NEG_INFINITY,
            -f64::MAX,
            -1.0,
            -f64::from_bits(1),
            -0.0,
            0.0,
            f64::from_bits(1),
            f64::MIN_POSITIVE,
            1.0,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
        ];
        let indices = [0, 1, 2, usize::MAX - 1, usize::MAX];
        let pairs: Vec<(f64, usize)> = values
            .iter()
            .flat_map(|&x| indices.iter().map(move |&i| (x, i)))
            .collect();
        for &(x, i) in &pairs {
            for &(y, j) in &pairs {
                let want = x.total_cmp(&y).then(i.cmp(&j));
                let got = pack_key(total_order_key(x), i).cmp(&pack_key(total_order_key(y), j));
                assert_eq!(got, want, "({x:?}, {i}) against ({y:?}, {j})");
            }
        }
        // The list is in total_cmp order, −NaN first and +NaN last.
        assert!(values.windows(2).all(|w| w[0].total_cmp(&w[1]).is_lt()));
    }
}
