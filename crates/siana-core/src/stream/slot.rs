//! The history's record of one aligned sample ([`Slot`]) and its fixed-point
//! quanta: what the events, the stances and the swing readout read back.

use crate::dsp::ring::Ring;
use crate::math32::{quantize_int, scale, V3};
use crate::strides::readout::{SwingSample, SwingStore};

/// Velocity quantum of the history, m/s (i16: ±32 m/s).
pub const V_LSB_M_S: f32 = 1e-3;
/// Vertical acceleration quantum of the history, m/s² (i16: ±327 m/s²).
pub const AZ_LSB_M_S2: f32 = 1e-2;

/// What the history keeps of one aligned sample (28 bytes; quantised
/// where a quantum far below the physics suffices).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Slot {
    /// Low-passed calibrated ω_x, rad/s (events).
    pub wx: f32,
    /// Calibrated ω_x low-passed causally at `toe_off_low_pass_hz` (the
    /// forward pass of the toe-off's zero-phase filter) at the newest
    /// sample, `D` after this one (at the end of input: the last),
    /// [`FINE_LSB_RAD_S`] units. It takes the bytes the struct's alignment
    /// padded before.
    pub wx_fine: i16,
    /// Accumulated velocity-error variance since the last zero-velocity
    /// instant, m²/s² ([`motion`](super::motion)'s de-drift weights).
    pub var_m2_s2: f32,
    /// Σ|high-passed calibrated a|, [`BURST_LSB_M_S2`] units (cm/s²;
    /// impacts).
    pub burst_cm_s2: u16,
    /// Windowed RMS angular rate, [`GYRO_LSB_RAD_S`] units (stances), in
    /// the low 14 bits ([`RATE_MASK`]: up to 16.4 rad/s, where the stance
    /// rules read below `stance_gyro_rad_s` = 2.5 and its spread; faster
    /// reads as the most), and the [`STILL_ACC`] and
    /// [`STANCE_ACC`] flags of the windowed acceleration deviation in the
    /// top two ([`Slot::pack`]).
    pub gyro_rms: u16,
    /// ω_y in the strapdown (levelled) frame, [`FINE_LSB_RAD_S`] units:
    /// the stance's roll (pronation metrics).
    pub wy: i16,
    /// Strapdown velocity in G, [`V_LSB_M_S`] units (mm/s).
    pub v_mm_s: [i16; 3],
    /// Gravity-free vertical acceleration, [`AZ_LSB_M_S2`] units (cm/s²).
    pub az_cm_s2: i16,
    /// The angular rate's horizontal part in G, [`FINE_LSB_RAD_S`] units
    /// (the pivot roll the swing readout adds at its pins and stances).
    pub w_g: [i16; 2],
}

/// A history as the swing readout's store ([`Slot::swings`]): its runs
/// read slot after slot ([`Ring::try_each`]).
#[derive(Debug, Clone, Copy)]
pub struct Swings<'a, const N: usize>(&'a Ring<Slot, N>);

impl<const N: usize> SwingStore for Swings<'_, N> {
    #[inline(always)]
    fn sample(&self, k: u64) -> Option<SwingSample> {
        self.0.get(k).map(Slot::swing_sample)
    }
    #[inline(always)]
    fn run(&self, first: u64, last: u64, mut f: impl FnMut(u64, SwingSample) -> Option<()>) -> Option<()> {
        self.0.try_each(first, last, |k, x| f(k, x.swing_sample()))
    }
}

/// Flag: acceleration deviation under `still_acc_m_s2`.
pub const STILL_ACC: u8 = 1;
/// Flag: acceleration deviation under `stance_acc_m_s2`.
pub const STANCE_ACC: u8 = 2;
/// The rate bits of [`Slot::gyro_rms`].
pub const RATE_MASK: u16 = (1 << 14) - 1;
/// Burst quantum, m/s² (u16: up to 655 m/s², 3 axes × 22 g).
pub const BURST_LSB_M_S2: f32 = 1e-2;
/// Windowed-rate quantum, rad/s (14 bits of a u16: up to 16.4 rad/s).
pub const GYRO_LSB_RAD_S: f32 = 1e-3;
/// Quantum of the toe-off's ω_x and of ω_y, rad/s (i16: ±65 rad/s, past a 3,000 °/s
/// gyroscope). Only its minimum's position is read: one sample from a
/// push-off trough (depth ≳ 3 rad/s, width ≲ 0.1 s, curvature ≳ 8·3/0.1²
/// rad/s³) the signal is ≳ 7 mrad/s higher at 400 Hz, more than 2 quanta.
pub const FINE_LSB_RAD_S: f32 = 2e-3;

impl Slot {
    pub fn burst_m_s2(&self) -> f32 {
        f32::from(self.burst_cm_s2) * BURST_LSB_M_S2
    }
    pub fn gyro_rad_s(&self) -> f32 {
        f32::from(self.gyro_rate()) * GYRO_LSB_RAD_S
    }
    /// The windowed rate in [`GYRO_LSB_RAD_S`] units.
    pub fn gyro_rate(&self) -> u16 {
        self.gyro_rms & RATE_MASK
    }
    /// The least windowed rate, [`GYRO_LSB_RAD_S`] units, that does not
    /// read under `limit_rad_s`: `gyro_rad_s() < limit_rad_s` exactly when
    /// `gyro_rate() < Slot::rate_end(limit_rad_s)` (the reading is
    /// monotone in the rate), so the history's scans compare integers
    /// (once per setting, a binary search of the 14 bits).
    pub fn rate_end(limit_rad_s: f32) -> u16 {
        let under = |r: u16| f32::from(r) * GYRO_LSB_RAD_S < limit_rad_s;
        let (mut lo, mut hi) = (0u16, RATE_MASK + 1);
        // Invariant: every rate under `lo` reads under, none from `hi` on.
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if under(mid) {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    }
    /// The [`STILL_ACC`] and [`STANCE_ACC`] flags.
    pub fn flags(&self) -> u8 {
        (self.gyro_rms >> 14) as u8
    }
    /// [`Slot::gyro_rms`] of a windowed rate (rad/s, clamped to the 14
    /// bits) and the flags.
    pub fn pack(rate_rad_s: f32, flags: u8) -> u16 {
        let rate = quantize_int(rate_rad_s / GYRO_LSB_RAD_S, 0, i32::from(RATE_MASK)) as u16;
        rate | (u16::from(flags & 3) << 14)
    }
    pub fn wy_rad_s(&self) -> f32 {
        f32::from(self.wy) * FINE_LSB_RAD_S
    }
    /// The swing readout's store over a history.
    #[inline(always)]
    pub fn swings<const N: usize>(ring: &Ring<Slot, N>) -> Swings<'_, N> {
        Swings(ring)
    }
    /// Removes the velocity `r` (m/s) from the history as a ramp, `r (k −
    /// from) / (to − from)` at samples `k` in `(from, to]`, and `r` whole
    /// after `to` up to `end` (the clipped readings' restoration,
    /// [`ClipRamp`](crate::strides::clip_restore::ClipRamp): once per swing
    /// that had them, on the history, so that every later read of it reads
    /// the restored velocities).
    pub fn remove_ramp<const N: usize>(ring: &mut Ring<Slot, N>, from: u64, to: u64, end: u64, r: V3) {
        let span = to.saturating_sub(from).max(1);
        let step = scale(r, 1.0 / (span as u32 as f32 * V_LSB_M_S));
        let q = |x: f32| quantize_int(x, -32767, 32767) as i16;
        let quantized = |n: f32| [q(step[0] * n), q(step[1] * n), q(step[2] * n)];
        let whole = quantized(span as u32 as f32);
        for k in from.max(ring.oldest()) + 1..=end {
            if let Some(x) = ring.get_mut(k) {
                let n = k - from;
                x.sub_velocity_mm(if n < span { quantized(n as u32 as f32) } else { whole });
            }
        }
    }
    /// Subtracts `d` ([`V_LSB_M_S`] units) from the velocity, saturating.
    #[inline(always)]
    pub fn sub_velocity_mm(&mut self, d: [i16; 3]) {
        // Written out, not `array::from_fn` (a loop with its drop guard at
        // opt-level "s"; per history sample).
        let v = self.v_mm_s;
        self.v_mm_s = [v[0].saturating_sub(d[0]), v[1].saturating_sub(d[1]), v[2].saturating_sub(d[2])];
    }
    /// What the swing readout reads of the slot.
    #[inline(always)]
    pub fn swing_sample(&self) -> SwingSample {
        SwingSample {
            // Written out, not `array::map` (a loop at opt-level "s"; read
            // for every sample of every swing).
            v_m_s: [
                f32::from(self.v_mm_s[0]) * V_LSB_M_S,
                f32::from(self.v_mm_s[1]) * V_LSB_M_S,
                f32::from(self.v_mm_s[2]) * V_LSB_M_S,
            ],
            var_m2_s2: self.var_m2_s2,
            rate_g_rad_s: [
                f32::from(self.w_g[0]) * FINE_LSB_RAD_S,
                f32::from(self.w_g[1]) * FINE_LSB_RAD_S,
            ],
        }
    }
    pub fn wx_fine_rad_s(&self) -> f32 {
        f32::from(self.wx_fine) * FINE_LSB_RAD_S
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rate_reads_under_a_limit_exactly_when_it_is_under_its_end() {
        // The stance settings' limits, limits between and at quanta, and
        // the special values, against every 14-bit rate.
        let limits = [0.0, 1e-9, 0.0005, 0.001, 0.0010001, 0.6, 2.5, 1.234_567, 16.383, 16.384, 100.0, -1.0];
        let next_up = |x: f32| f32::from_bits(x.to_bits() + 1);
        let specials = [next_up(0.6), next_up(0.001), f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
        for limit in limits.into_iter().chain(specials) {
            let end = Slot::rate_end(limit);
            for r in 0..=RATE_MASK {
                let x = Slot { gyro_rms: r, ..Slot::default() };
                assert_eq!(x.gyro_rad_s() < limit, x.gyro_rate() < end, "{limit} {r}");
            }
        }
    }
}
