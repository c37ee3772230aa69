//! Clipped gyroscope readings restored by physics in bounded memory: the
//! streaming driver's form of [`clipping`](crate::strides::clipping).
//!
//! A clipped reading misses rotation, and the attitude carries the tilt it
//! lost into the rest of the swing, where gravity, wrongly removed, turns
//! it into a velocity error. The stream keeps no covariance to smooth it
//! back; instead the stance after the swing gives back what it can:
//!
//! - Pitch and roll: the stance re-levels the attitude by θ from its
//!   accelerometer (the foot reads gravity again). When the swing had
//!   clipped readings that tilt is taken as theirs (a foot's gyroscope
//!   drifts by milliradians over a swing otherwise; a tilt larger than the
//!   readings can have lost, their count × Δt × the full scale
//!   ([`ClipSum::lost_rad`]), is not theirs).
//! - Velocity: the foot stands at the stance, so the strapdown velocity
//!   left at its first pinned sample b′, `r = v(b′) − v(a′)`, is error. A
//!   tilt δθ lost from the first clipped reading f on leaks `g δθ (t − t_f)`
//!   of gravity into the horizontal velocity: a ramp from f to b′, of
//!   variance `C = g² σ² (t_b′ − t_f)²` at b′, with σ the tilt the foot was
//!   last re-levelled by. The readout's de-drift
//!   ([`read_swing`](crate::strides::readout::read_swing)) shares `r` by
//!   the variance `D` of every other error it knows (the accelerometer's
//!   random walk, the tilt's prior); the smoother's answer for both is the
//!   share `C / (C + D)` of `r` removed as the ramp ([`ClipRamp`], once per
//!   swing, on the history) and the rest left to the readout. The ramp is
//!   bounded by what the readings can have lost: `|r| ≤ lost × |∫_f^{b′} f
//!   dt|`, with `∫ f dt = v(b′) − v(f) + g ẑ (t_b′ − t_f)` from the
//!   history's own velocities.
//! - Which swings: those whose stance re-levelled them by a tilt within
//!   what their clipped readings can have lost, and those with a run at the
//!   full scale ([`ClipRuns`]: a clipping gyroscope saturates at one value,
//!   so a run at the level of the one before is at it; a jog re-levels
//!   seldom).
//! - Heading is not restored: the rotation about the vertical lost in the
//!   clipped readings is invisible to the stance's accelerometer (θ has no
//!   vertical part) and to its zero velocity; the strides after the clip
//!   carry it as a turn. A stride's length (the norm of its horizontal
//!   displacement) does not depend on it.

use crate::math32::{add, norm, sub, V3};
#[cfg(doc)]
use crate::strides::declip::Flanks;
use crate::sensor::STANDARD_GRAVITY_M_S2;

/// The clipped gyroscope readings since the last re-levelling.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ClipSum {
    /// The first clipped reading (aligned sample).
    first: u64,
    samples: u32,
    /// The most rotation they can have lost, rad.
    pub lost_rad: f32,
}

/// The most rotation `samples` readings at `level` rad/s (the full scale),
/// `dt` s apart, can have lost: the full scale again for each reading.
fn most_lost_rad(samples: u32, level: f32, dt: f32) -> f32 {
    samples as f32 * level * dt
}

/// The latest clipped runs (a swing has a few: one per axis and peak): its
/// first reading, the most rotation it can have lost (rad), what its flanks'
/// tangents bound that loss by (rad, [`Flanks`]), and whether it sat at the
/// full scale (at the level of the run before it); and their sum since the
/// last re-levelling ([`ClipSum`]), both from one note per run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipRuns {
    runs: [ClipRun; RUNS],
    next: usize,
    last_level: f32,
    since: ClipSum,
}

/// Runs [`ClipRuns`] keeps: those from a swing's opening stance to the
/// next swing's peak, where the swing is read, and the history's delay
/// after it (≈ 1.5 s of a jog). In any 1.5 s of the PyShoe VICON trials
/// (all three days) with the gyroscope clamped at ±7 rad/s there are at
/// most 15 runs of ≥ 2 readings on the three axes (9 at ±8.7; at ±5.2 up
/// to 27, all on 2017-11-27-11-13-41). Past it the oldest run's loss is
/// handed on ([`ClipRuns::note`]). (32 runs measured 2,004 instructions
/// a sample on the MCU's speed build against 1,965, `scripts/mcu.sh`: the
/// analyser's later fields moved.)
const RUNS: usize = 16;

/// Two runs at levels closer than this (relative) are at one full scale: a
/// saturated reading repeats one value, where two peaks of a foot's rate
/// differ by percents.
const SAME_LEVEL: f32 = 1e-4;

/// One clipped run of [`ClipRuns`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct ClipRun {
    /// The first reading (aligned sample; `u64::MAX` for none).
    start: u64,
    /// The most rotation it can have lost, rad: the full scale again for
    /// each reading.
    lost_rad: f32,
    /// The most its flanks' tangents allow it to have lost, rad, with the
    /// run's sign (the rotation it missed is about its axis, that way).
    tangent_rad: f32,
    /// The gyroscope axis.
    axis: u8,
    /// At the level of the run before it (the full scale).
    full: bool,
}

/// What the runs between two pins can have lost ([`ClipRuns::within`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Within {
    /// The first run's start (`u64::MAX` for none).
    pub first: u64,
    /// The most rotation the runs can have lost, rad (the full scale for
    /// each reading).
    pub lost_rad: f32,
    /// The second moment of the rotation they missed, rad²: each run's
    /// excess uniform on `[0, B]` (B its flanks' tangents' bound, at most
    /// its share of `lost_rad`), independent, with its run's sign about its
    /// axis, summed as vectors: `Σ_axis (Σ ±B/2)² + Σ B²/12`.
    pub tilt_var_rad2: f32,
    /// Whether one is at the full scale.
    pub full: bool,
}

impl Default for ClipRuns {
    fn default() -> Self {
        ClipRuns {
            runs: [ClipRun { start: u64::MAX, lost_rad: 0.0, tangent_rad: 0.0, axis: 0, full: false }; RUNS],
            next: 0,
            last_level: 0.0,
            since: ClipSum::default(),
        }
    }
}

impl ClipRuns {
    /// Readings `[start, start + samples)` of gyroscope axis `axis` at
    /// `level` rad/s (`negative`: at the negative extreme), `dt` s apart,
    /// whose flanks' tangents bound their excess by `bound` rad/s × samples
    /// ([`Flanks`]). When the ring is full the oldest run's loss is added
    /// to the next one's (which keeps its first reading): a swing's bound
    /// may count it once too often, never lose it.
    #[allow(clippy::too_many_arguments)]
    pub fn note(&mut self, start: u64, samples: u32, level: f32, bound: f32, axis: usize, negative: bool, dt: f32) {
        let lost = most_lost_rad(samples, level, dt);
        let s = &mut self.since;
        if s.samples == 0 {
            s.first = start;
        }
        s.samples += samples;
        s.lost_rad += lost;
        let full = libm::fabsf(level - self.last_level) <= SAME_LEVEL * level;
        self.last_level = level;
        let slot = self.next;
        self.next = (slot + 1) % RUNS;
        let dropped = self.runs[slot];
        if dropped.start != u64::MAX {
            let next = &mut self.runs[self.next];
            next.lost_rad += dropped.lost_rad;
            // Its excess joins the next run's, on that run's axis and
            // sign: counted, never lost.
            next.tangent_rad += if (next.tangent_rad < 0.0) == (dropped.tangent_rad < 0.0) {
                dropped.tangent_rad
            } else {
                -dropped.tangent_rad
            };
        }
        let b = (bound * dt).min(lost);
        let tangent_rad = if negative { -b } else { b };
        self.runs[slot] = ClipRun { start, lost_rad: lost, tangent_rad, axis: axis as u8, full };
    }

    /// The most rotation the readings since the last re-levelling can have
    /// lost, rad.
    pub fn lost_since_rad(&self) -> f32 {
        self.since.lost_rad
    }

    /// The clipped readings since the last re-levelling, which a
    /// re-levelling takes.
    pub fn take_since(&mut self) -> ClipSum {
        core::mem::take(&mut self.since)
    }

    /// The ramp of the swing between the pins `(a, b)` when it has a run at
    /// the full scale: from its first run, bounded by all its runs, for the
    /// tilt `theta` the foot was last re-levelled by.
    pub fn at_full_scale(&self, a: u64, b: u64, theta: V3) -> Option<ClipRamp> {
        let w = self.within(a, b);
        w.full.then_some(ClipRamp { first: w.first, lost_rad: w.lost_rad, theta })
    }

    /// The runs that start in `(a, b)`.
    pub fn within(&self, a: u64, b: u64) -> Within {
        let mut w = Within { first: u64::MAX, lost_rad: 0.0, tilt_var_rad2: 0.0, full: false };
        let mut mean = [0.0f32; 3];
        let mut var = 0.0f32;
        for r in &self.runs {
            if r.start > a && r.start < b {
                w.first = w.first.min(r.start);
                w.lost_rad += r.lost_rad;
                w.full |= r.full;
                mean[usize::from(r.axis).min(2)] += 0.5 * r.tangent_rad;
                var += r.tangent_rad * r.tangent_rad / 12.0;
            }
        }
        w.tilt_var_rad2 = mean[0] * mean[0] + mean[1] * mean[1] + mean[2] * mean[2] + var;
        w
    }
}

/// A re-levelling: at which sample, by how much (global frame), and the
/// clipped readings since the one before.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    pub at: u64,
    pub theta: V3,
    pub clips: ClipSum,
}

/// The velocity restoration of one swing's clipped readings: a share of the
/// residual at the closing pin removed as a ramp from the first clipped
/// reading (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipRamp {
    /// The first clipped reading (aligned sample).
    pub first: u64,
    /// The most tilt the readings can have lost, rad.
    pub lost_rad: f32,
    /// The tilt the foot was last re-levelled by (global frame), rad.
    pub theta: V3,
}

impl Level {
    /// For the swing `(a, b)` (`b` its closing stance's first pinned
    /// sample) read before the next swing's `peak`: its clipped readings'
    /// ramp, when this re-levelling belongs to that stance, its clipped
    /// readings to that swing, and its tilt θ is within what they can have
    /// lost.
    pub fn ramp(&self, a: u64, b: u64, peak: u64) -> Option<ClipRamp> {
        let c = &self.clips;
        let ours = self.at >= b && self.at < peak && c.samples > 0 && c.first > a && c.first < b;
        (ours && norm(self.theta) <= c.lost_rad).then_some(ClipRamp {
            first: c.first,
            lost_rad: c.lost_rad,
            theta: self.theta,
        })
    }
}

impl ClipRamp {
    /// The velocity to remove at the closing pin b, `t_b` s after the first
    /// clipped reading f, where the readout's de-drift knows a horizontal
    /// error variance `readout_var` (m²/s²): the share `C / (C +
    /// readout_var)` of the horizontal residual `v_b − v_a` (the foot
    /// stands at b), that residual first shortened to the most a tilt of
    /// `lost_rad` turns of the specific force integrated from f, `v_b − v_f
    /// + g ẑ t_b`.
    pub fn amplitude(&self, v_a: V3, v_f: V3, v_b: V3, t_b: f32, readout_var: f32) -> V3 {
        let g = STANDARD_GRAVITY_M_S2 as f32;
        let residual = sub(v_b, v_a);
        let most = self.lost_rad * norm(add(sub(v_b, v_f), [0.0, 0.0, g * t_b]));
        let n = norm(residual);
        let bounded = if n > most { most / n } else { 1.0 };
        let sigma = norm(self.theta).min(self.lost_rad);
        let c = g * g * sigma * sigma * t_b * t_b;
        let share = if c > 0.0 { c / (c + readout_var.max(0.0)) } else { 0.0 };
        let k = bounded * share;
        [residual[0] * k, residual[1] * k, 0.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math32::scale;

    #[test]
    fn the_lost_tilt_is_the_swings_and_bounds_the_ramp() {
        let mut runs = ClipRuns::default();
        // Two runs of 4 and 2 readings at 9 rad/s, 200 Hz: at most
        // 6 × 5 ms × 9 rad/s = 0.27 rad lost.
        runs.note(100, 4, 9.0, 9.0 * 4.0, 0, false, 0.005);
        runs.note(110, 2, 9.0, 9.0 * 2.0, 0, false, 0.005);
        let clips = runs.take_since();
        assert_eq!(runs.lost_since_rad(), 0.0);
        let level = |theta: V3| Level { at: 150, theta, clips };
        let lost_rad = 6.0 * 9.0 * 0.005;
        let theta = [0.1, 0.0, 0.0];
        let ramp = ClipRamp { first: 100, lost_rad, theta };
        assert_eq!(level(theta).ramp(50, 140, 200), Some(ramp));
        // More than the readings can have lost: not theirs.
        assert_eq!(level([0.3, 0.0, 0.0]).ramp(50, 140, 200), None);
        // Another swing's readings, or a re-levelling of another stance.
        assert_eq!(level(theta).ramp(100, 140, 200), None);
        assert_eq!(level(theta).ramp(50, 160, 200), None);
        assert_eq!(level(theta).ramp(50, 140, 150), None);
        // Standing still 0.2 s after the clip, the readout knowing no
        // other error: the residual g θ t of gravity is removed whole …
        let g = STANDARD_GRAVITY_M_S2 as f32;
        let v = [0.0, g * 0.1 * 0.2, 0.0];
        assert_eq!(ramp.amplitude([0.0; 3], [0.0; 3], v, 0.2, 0.0), v);
        // … as much of it as the clip's variance is of the whole …
        let c = g * g * 0.1 * 0.1 * 0.2 * 0.2;
        let half = ramp.amplitude([0.0; 3], [0.0; 3], v, 0.2, c);
        assert!((half[1] - v[1] / 2.0).abs() < 1e-6, "{half:?}");
        // … and one larger than 0.27 rad can turn of ∫ f dt = v_b + g ẑ t
        // is shortened to that.
        let big = scale(v, 5.0);
        let r = ramp.amplitude([0.0; 3], [0.0; 3], big, 0.2, 0.0);
        assert!((norm(r) - 0.27 * norm([0.0, big[1], g * 0.2])).abs() < 1e-4, "{r:?}");
        assert!(r[0] == 0.0 && r[2] == 0.0 && r[1] > 0.0, "{r:?}");
    }

    #[test]
    fn a_run_at_the_level_of_the_one_before_is_at_the_full_scale() {
        let mut runs = ClipRuns::default();
        let theta = [0.05, 0.0, 0.0];
        // A natural peak's plateau, then another at another level: none at
        // the full scale.
        runs.note(100, 3, 8.91, 8.91 * 3.0, 0, false, 0.005);
        runs.note(120, 2, 9.37, 9.37 * 2.0, 0, false, 0.005);
        assert_eq!(runs.at_full_scale(50, 200, theta), None);
        // Two runs at 7 rad/s: the second is at the full scale, and the
        // swing's ramp starts at its first run.
        runs.note(300, 4, 7.0, 7.0 * 4.0, 0, false, 0.005);
        runs.note(320, 2, 7.0, 7.0 * 2.0, 0, false, 0.005);
        let ramp = runs.at_full_scale(250, 400, theta).unwrap();
        assert_eq!(ramp.first, 300);
        assert!((ramp.lost_rad - 6.0 * 7.0 * 0.005).abs() < 1e-6);
        // Not another swing's.
        assert_eq!(runs.at_full_scale(400, 600, theta), None);
    }

    #[test]
    fn a_full_ring_hands_its_oldest_loss_on() {
        let mut runs = ClipRuns::default();
        let theta = [0.05, 0.0, 0.0];
        // RUNS + 1 runs of 2 readings at 7 rad/s, 10 samples apart: the
        // first is dropped, its loss counted with the second's.
        for i in 0..=RUNS as u64 {
            runs.note(100 + 10 * i, 2, 7.0, 7.0 * 2.0, 0, false, 0.005);
        }
        let ramp = runs.at_full_scale(50, 100_000, theta).unwrap();
        assert_eq!(ramp.first, 110);
        let all = (RUNS + 1) as f32 * 2.0 * 7.0 * 0.005;
        assert!((ramp.lost_rad - all).abs() < 1e-4, "{} {all}", ramp.lost_rad);
    }
}
