//! Clipped gyroscope readings restored by physics in bounded memory: the
//! streaming driver's form of [`clipping`](crate::strides::clipping).
//!
//! A clipped reading misses rotation, and the attitude carries the tilt it
//! lost into the rest of the swing, where gravity, wrongly removed, turns
//! it into a velocity error. The stream keeps no covariance to smooth it
//! back; instead, the stance after the swing re-levels the attitude by θ
//! from its accelerometer (the foot reads gravity again), and when the
//! swing had clipped readings that tilt is taken as theirs (a foot's
//! gyroscope drifts by milliradians over a swing otherwise; a tilt larger
//! than the readings can have lost, their count × Δt × the full scale,
//! `ClipSettings::excess_ratio` 1, is not theirs). From the readings'
//! centre c on, the swing's specific force was rotated by −θ, so the
//! strapdown velocity misses `θ × ∫_c f dt`, with `∫_c f dt = v(k) − v(c) +
//! g ẑ (t_k − t_c)` from the history's own velocities
//! ([`restored_velocity`]). The rotation about the vertical is not
//! restored (θ has none: the stance's accelerometer cannot see it).

use crate::math32::{add, cross, norm, sub, V3};
use crate::sensor::STANDARD_GRAVITY_M_S2;

/// The clipped gyroscope readings since the last re-levelling.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ClipSum {
    first: u64,
    samples: u32,
    index_sum: u64,
    /// The most rotation they can have lost, rad.
    pub lost_rad: f32,
}

impl ClipSum {
    /// Readings `[start, start + samples)` at `level` rad/s (the full
    /// scale), `dt` s apart.
    pub fn note(&mut self, start: u64, samples: u32, level: f32, dt: f32) {
        if self.samples == 0 {
            self.first = start;
        }
        self.samples += samples;
        let n = u64::from(samples);
        self.index_sum += n * start + n * n.saturating_sub(1) / 2;
        // The most a run can lose: the full scale again for each reading.
        self.lost_rad += samples as f32 * level * dt;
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

impl Level {
    /// For the swing `(a, b)` (`b` its closing stance's first pinned
    /// sample) read before the next swing's `peak`: the clipped readings'
    /// centre c and the tilt θ they lost, when this re-levelling belongs to
    /// that stance and its clipped readings to that swing.
    pub fn correction(&self, a: u64, b: u64, peak: u64) -> Option<(u64, V3)> {
        let c = &self.clips;
        let ours = self.at >= b && self.at < peak && c.samples > 0 && c.first > a && c.first < b;
        (ours && norm(self.theta) <= c.lost_rad).then(|| (c.index_sum / u64::from(c.samples), self.theta))
    }
}

/// The velocity `v` at `t` s after the clipped readings' centre, where the
/// velocity was `v_c`, restored by the tilt `theta` they lost.
pub fn restored_velocity(v: V3, v_c: V3, theta: V3, t: f32) -> V3 {
    let g = STANDARD_GRAVITY_M_S2 as f32;
    add(v, cross(theta, add(sub(v, v_c), [0.0, 0.0, g * t])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lost_tilt_is_the_swings_and_turns_gravity_back() {
        let mut clips = ClipSum::default();
        // Two runs of 4 and 2 readings at 9 rad/s, 200 Hz.
        clips.note(100, 4, 9.0, 0.005);
        clips.note(110, 2, 9.0, 0.005);
        // Centre: (100 + 101 + 102 + 103 + 110 + 111) / 6 = 104.5 → 104.
        let level = |theta: V3| Level { at: 150, theta, clips };
        assert_eq!(level([0.1, 0.0, 0.0]).correction(50, 140, 200), Some((104, [0.1, 0.0, 0.0])));
        // More than 6 × 5 ms × 9 rad/s = 0.27 rad: not the readings'.
        assert_eq!(level([0.3, 0.0, 0.0]).correction(50, 140, 200), None);
        // Another swing's readings, or a re-levelling of another stance.
        assert_eq!(level([0.1, 0.0, 0.0]).correction(100, 140, 200), None);
        assert_eq!(level([0.1, 0.0, 0.0]).correction(50, 160, 200), None);
        assert_eq!(level([0.1, 0.0, 0.0]).correction(50, 140, 150), None);
        // Standing still 1 s after the clip with the tilt θ about x: the
        // strapdown read g sin θ of gravity as forward acceleration, the
        // restored velocity removes it (to first order: θ × g ẑ t).
        let theta = [0.01, 0.0, 0.0];
        let g = STANDARD_GRAVITY_M_S2 as f32;
        let v = [0.0, g * 0.01, 0.0];
        let r = restored_velocity(v, [0.0; 3], theta, 1.0);
        assert!(norm(r) < 1e-3 * g, "{r:?}");
    }
}
