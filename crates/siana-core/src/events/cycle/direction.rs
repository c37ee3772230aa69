//! Which swings are steps, and which way they go.
//!
//! The cycle detector anchors each gait cycle on the positive mid-swing
//! peak of ω_x. Walking backward is, kinematically, forward walking played
//! in reverse (Thorstensson 1986; Grasso et al. 1998: joint-angle patterns
//! of backward walking match time-reversed forward walking): its mid-swing
//! rate is a *negative* peak, and the positive lobes around it are the
//! lift-off and the landing. ω_x alone cannot tell the two apart reliably —
//! a running stance with no zero crossing merges its two negative lobes
//! into one as large as the mid-swing — but the foot's displacement can:
//! it moves along the sensor's forward axis in one gait and against it in
//! the other.
//!
//! Each swing between two consecutive stances (found by
//! [`detect_stances`](crate::stance::detect_stances)) is integrated on its own, from the last sample of
//! one stance to the first of the next: attitude from the mean
//! acceleration over the end of the first stance (its last
//! [`TILT_WINDOW_S`]), strapdown through the swing, and the
//! velocity error found at the second stance removed as a linear drift
//! (a drift `v_b t / T` displaces the foot by `v_b T / 2`). A swing whose
//! horizontal displacement is under [`CycleEventSettings::step_min_length_m`]
//! is no step at all ([`Swing::InPlace`]: a shuffle, a turn on the spot, a
//! foot lifted and put back); a longer one is backward when it points more
//! than 120° away from the foot's forward axis (the sensor's +Y, levelled,
//! averaged over the swing's two ends). A side step is forward. The
//! stances themselves are listed too ([`Swing::Stance`]): a rate peak there
//! is the foot shifting while it stands.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;
use core::ops::Range;

use super::settings::CycleEventSettings;
use crate::error::CoreError;
use crate::math::{Quat, Vec3};
#[cfg(feature = "alloc")]
use crate::sensor::{ImuSamples, STANDARD_GRAVITY_M_S2};
#[cfg(feature = "alloc")]
use crate::stance::{detect_stance_runs_of, Stance, StanceSettings};
use crate::strides::attitude::tilt_from_rest;

/// Swings longer than this are not integrated, s: the longest stride a
/// gait reference keeps (PyShoe's 2.5 s); past it the foot stopped, and an
/// integration that long drifts more than a step is long.
pub const MAX_SWING_S: f64 = 2.5;

/// The end of a stance whose mean acceleration gives the swing's initial
/// tilt, s: long enough to average a walking foot-flat's sensor noise, short
/// enough to stay in one stance posture.
pub const TILT_WINDOW_S: f64 = 0.1;

/// A backward displacement points at least this far from forward: its
/// forward component is below −cos 60° of its length.
pub const BACKWARD_COSINE: f64 = -0.5;

/// What a swing between two stances was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Swing {
    Forward,
    Backward,
    /// The foot moved less than a step.
    InPlace,
    /// Not a swing: a stance (still runs merged across gaps shorter than a
    /// swing, `crate::stance`), where a rate peak is the foot shifting
    /// in place.
    Stance,
}

#[cfg(feature = "alloc")]
/// Every swing of a calibrated series (m/s², rad/s, frame L) and what it
/// was, as the sample range from the end of one stance to the start of the
/// next, and every stance (`[start, end)`), in time order, none
/// overlapping. Empty when [`CycleEventSettings::step_min_length_m`] is
/// infinite. (Swings longer than [`MAX_SWING_S`] are not listed.)
pub fn classify_swings<S: ImuSamples + ?Sized>(
    series: &S,
    settings: &CycleEventSettings,
) -> Result<Vec<(Range<usize>, Swing)>, CoreError> {
    if !settings.step_min_length_m.is_finite() {
        return Ok(Vec::new());
    }
    let stances = detect_stance_runs_of(
        series.len(),
        series.sample_rate_hz(),
        |k| series.acc_at(k),
        |k| series.gyr_at(k),
        &StanceSettings::default(),
    )?;
    Ok(classify_swings_between(series, &stances, settings))
}

#[cfg(feature = "alloc")]
/// [`classify_swings`] with the stances already found on `series` (the
/// trajectory's own, `stance::detect_stances`).
pub fn classify_swings_between<S: ImuSamples + ?Sized>(
    series: &S,
    stances: &[Stance],
    settings: &CycleEventSettings,
) -> Vec<(Range<usize>, Swing)> {
    if !settings.step_min_length_m.is_finite() {
        return Vec::new();
    }
    classify(&measure_swings(series, stances), 0.0, settings)
}

/// A stance, or a swing between two stances with where it took the foot.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredSwing {
    /// The stance `[start, end)`, or the swing from the end of one stance
    /// to the start of the next.
    pub range: Range<usize>,
    pub stance: bool,
    /// Horizontal displacement of the foot over the swing, m (0 for a stance).
    pub length_m: f64,
    /// Its direction from the sensor's forward axis (+Y, levelled),
    /// counter-clockwise seen from above, rad in (−π, π].
    pub heading_rad: f64,
}

#[cfg(feature = "alloc")]
/// Every stance and every swing between two of them (swings longer than
/// [`MAX_SWING_S`] left out), in time order, measured on `series` with its
/// `stances`. Empty if a stance lies past the series.
pub fn measure_swings<S: ImuSamples + ?Sized>(series: &S, stances: &[Stance]) -> Vec<MeasuredSwing> {
    if stances.iter().any(|s| s.end > series.len()) {
        return Vec::new();
    }
    let fs = series.sample_rate_hz();
    let max_len = (MAX_SWING_S * fs) as usize;
    let window = ((TILT_WINDOW_S * fs) as usize).max(1);
    let mut out = Vec::new();
    for (i, s0) in stances.iter().enumerate() {
        out.push(MeasuredSwing {
            range: s0.start..s0.end,
            stance: true,
            length_m: 0.0,
            heading_rad: 0.0,
        });
        let Some(s1) = stances.get(i + 1) else {
            break;
        };
        // Stances are `[start, end)` with end > start; the swing is
        // integrated from the last stance sample.
        let (a, b) = (s0.end - 1, s1.start);
        if b <= a || b - a > max_len {
            continue;
        }
        let from = s0.start.max(s0.end.saturating_sub(window));
        // Vec3::mean's sum, in its order.
        let tilt = match s0.end - from {
            0 => Vec3::Z,
            len => {
                (from..s0.end).fold(Vec3::ZERO, |acc, k| acc + series.acc_at(k))
                    * (1.0 / len as f64)
            }
        };
        let (d, forward) = swing_displacement(series, tilt_from_rest(tilt), a, b);
        out.push(MeasuredSwing {
            range: s0.end..b,
            stance: false,
            length_m: libm::hypot(d.x(), d.y()),
            heading_rad: libm::atan2(forward.x() * d.y() - forward.y() * d.x(), forward.dot(d)),
        });
    }
    out
}

#[cfg(feature = "alloc")]
/// What each measured swing was, with the foot's forward axis `yaw_rad`
/// from the sensor's (counter-clockwise seen from above; see
/// [`travel_direction`]).
pub fn classify(
    measured: &[MeasuredSwing],
    yaw_rad: f64,
    settings: &CycleEventSettings,
) -> Vec<(Range<usize>, Swing)> {
    if !settings.step_min_length_m.is_finite() {
        return Vec::new();
    }
    measured
        .iter()
        .map(|m| {
            let kind = if m.stance {
                Swing::Stance
            } else if m.length_m < settings.step_min_length_m {
                Swing::InPlace
            } else if libm::cos(m.heading_rad - yaw_rad) < BACKWARD_COSINE {
                Swing::Backward
            } else {
                Swing::Forward
            };
            (m.range.clone(), kind)
        })
        .collect()
}

/// Which way the foot travels in the sensor's levelled frame, from its
/// steps: the length-weighted circular mean of the headings of the swings
/// of at least `min_length_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TravelDirection {
    /// From the sensor's +Y, counter-clockwise seen from above, rad in (−π, π].
    pub heading_rad: f64,
    /// Mean resultant length of the weighted headings, 0–1: 1 when every
    /// step goes the same way, ≈ 0 when they go every way.
    pub resultant: f64,
    /// Steps it was taken from.
    pub swings: usize,
}

/// [`TravelDirection`] of the measured swings; `None` without a step.
pub fn travel_direction(measured: &[MeasuredSwing], min_length_m: f64) -> Option<TravelDirection> {
    let (mut c, mut s, mut w, mut n) = (0.0, 0.0, 0.0, 0);
    for m in measured
        .iter()
        .filter(|m| !m.stance && m.length_m >= min_length_m)
    {
        c += m.length_m * libm::cos(m.heading_rad);
        s += m.length_m * libm::sin(m.heading_rad);
        w += m.length_m;
        n += 1;
    }
    (n > 0 && w > 0.0).then(|| TravelDirection {
        heading_rad: libm::atan2(s, c),
        resultant: libm::hypot(c, s) / w,
        swings: n,
    })
}

#[cfg(feature = "alloc")]
/// The de-drifted horizontal displacement of the foot from sample `a` to
/// `b` (both still) starting at attitude `q0`, and the levelled forward axis
/// (unit, horizontal) averaged over the two ends.
fn swing_displacement<S: ImuSamples + ?Sized>(
    series: &S,
    q0: Quat,
    a: usize,
    b: usize,
) -> (Vec3, Vec3) {
    let dt = series.dt_s();
    let acc = |k: usize| series.acc_at(k);
    let gyr = |k: usize| series.gyr_at(k);
    let g = Vec3::Z * STANDARD_GRAVITY_M_S2;
    let level = |q: Quat| {
        let f = q.rotate(Vec3::Y);
        Vec3::new(f.x(), f.y(), 0.0)
    };
    let mut q = q0;
    let mut v = Vec3::ZERO;
    let mut p = Vec3::ZERO;
    let mut f_prev = q.rotate(acc(a)) - g;
    // Each rate read once (a series read on the fly maps it per read).
    let mut w_prev = gyr(a);
    for k in a + 1..=b {
        let w = gyr(k);
        q = q.integrate_euler((w_prev + w) * 0.5, dt);
        w_prev = w;
        let f = q.rotate(acc(k)) - g;
        let v_next = v + (f + f_prev) * (0.5 * dt);
        p += (v + v_next) * (0.5 * dt);
        v = v_next;
        f_prev = f;
    }
    let d = p - v * (0.5 * (b - a) as f64 * dt);
    let forward = (level(q0) + level(q)).normalized().unwrap_or(Vec3::Y);
    (Vec3::new(d.x(), d.y(), 0.0), forward)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::ImuSeries;
    use crate::stance::detect_stances;

    /// A level foot at rest for 0.75 s, then moving `length` m along `dir`
    /// (its sensor axes at the start) with a half-sine velocity profile
    /// over `duration_s` while it yaws 0.5 rad (at a rate `(1 − cos)`, zero
    /// only at the ends: a real swing never stops rotating, so no sample
    /// inside it looks still), then at rest for 0.75 s.
    fn stepping(dir: Vec3, length: f64, duration_s: f64, fs: f64) -> ImuSeries {
        use core::f64::consts::PI;
        let (t0, t1) = (0.75, 0.75 + duration_s);
        let n = ((t1 + 0.75) * fs) as usize;
        let peak = length * PI / (2.0 * duration_s); // m/s
        let turn = 0.5; // rad
        let (mut acc, mut gyr) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for k in 0..n {
            let t = k as f64 / fs;
            let (a, yaw, rate) = if (t0..t1).contains(&t) {
                let s = (t - t0) / duration_s;
                (
                    peak * PI / duration_s * libm::cos(PI * s),
                    turn * (s - libm::sin(2.0 * PI * s) / (2.0 * PI)),
                    turn / duration_s * (1.0 - libm::cos(2.0 * PI * s)),
                )
            } else {
                (0.0, if t < t0 { 0.0 } else { turn }, 0.0)
            };
            let world = dir * a + Vec3::Z * STANDARD_GRAVITY_M_S2;
            acc.push(Quat::from_axis_angle(Vec3::Z, -yaw).rotate(world));
            gyr.push(Vec3::Z * rate);
        }
        ImuSeries {
            sample_rate_hz: fs,
            acc_m_s2: acc,
            gyr_rad_s: gyr,
        }
    }

    #[test]
    fn a_swing_is_forward_backward_or_in_place_by_its_displacement() {
        let s = CycleEventSettings::default();
        let kinds = |dir: Vec3, length: f64, duration_s: f64| -> Vec<Swing> {
            let all = classify_swings(&stepping(dir, length, duration_s, 400.0), &s).unwrap();
            // The rest before and after the step.
            assert_eq!(all.iter().filter(|(_, k)| *k == Swing::Stance).count(), 2);
            all.into_iter()
                .map(|(_, k)| k)
                .filter(|k| *k != Swing::Stance)
                .collect()
        };
        let (fwd, side) = (Vec3::Y, Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(kinds(fwd, 0.6, 0.5), alloc::vec![Swing::Forward]);
        assert_eq!(kinds(fwd * -1.0, 0.6, 0.5), alloc::vec![Swing::Backward]);
        // A side step is not backward (90° from forward).
        assert_eq!(kinds(side, 0.6, 0.5), alloc::vec![Swing::Forward]);
        // 135° from forward is.
        let back_side = (fwd * -1.0 + side).normalized().unwrap();
        assert_eq!(kinds(back_side, 0.6, 0.5), alloc::vec![Swing::Backward]);
        // 10 cm in 0.2 s, either way: no step.
        assert_eq!(kinds(fwd, 0.1, 0.2), alloc::vec![Swing::InPlace]);
        assert_eq!(kinds(fwd * -1.0, 0.1, 0.2), alloc::vec![Swing::InPlace]);
        // Switched off: nothing is classified.
        let off = CycleEventSettings {
            step_min_length_m: f64::INFINITY,
            ..s
        };
        assert!(
            classify_swings(&stepping(fwd * -1.0, 0.6, 0.5, 400.0), &off)
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn the_displacement_of_a_half_sine_step_is_its_integral() {
        let fs = 400.0;
        let s = stepping(Vec3::new(0.0, -1.0, 0.0), 0.6, 0.5, fs);
        let (d, forward) = swing_displacement(&s, Quat::IDENTITY, 0, s.len() - 1);
        assert!((d.y() + 0.6).abs() < 2e-3 && d.x().abs() < 2e-3, "{d:?}");
        // The forward axis halfway through the 0.5 rad yaw.
        let half = Quat::from_axis_angle(Vec3::Z, 0.25).rotate(Vec3::Y);
        assert!((forward - half).norm() < 1e-3, "{forward:?}");
    }

    #[test]
    fn the_travel_direction_is_the_steps_heading_from_the_sensors_forward_axis() {
        let fs = 400.0;
        let heading = |deg: f64| {
            let r = deg.to_radians();
            // Counter-clockwise from +Y seen from above: +90° is −X.
            let dir = Vec3::new(-libm::sin(r), libm::cos(r), 0.0);
            let s = stepping(dir, 0.6, 0.5, fs);
            let stances = detect_stances(&s, &StanceSettings::default())
                .unwrap()
                .stances;
            travel_direction(&measure_swings(&s, &stances), 0.15).expect("one step")
        };
        for deg in [0.0, 30.0, 90.0, -120.0, 180.0] {
            let t = heading(deg);
            // The step yaws 0.5 rad on its way; the heading is taken from
            // the forward axis averaged over its ends, so it reads 0.25 rad
            // (14.3°) less.
            let want = deg - 0.25f64.to_degrees();
            let err = libm::remainder(t.heading_rad.to_degrees() - want, 360.0);
            assert!(err.abs() < 1.0, "{deg}°: {}", t.heading_rad.to_degrees());
            assert_eq!(t.swings, 1);
            assert!((t.resultant - 1.0).abs() < 1e-12);
        }
        // A step shorter than the minimum is no step.
        let s = stepping(Vec3::Y, 0.1, 0.2, fs);
        let stances = detect_stances(&s, &StanceSettings::default())
            .unwrap()
            .stances;
        assert_eq!(travel_direction(&measure_swings(&s, &stances), 0.15), None);
    }
}
