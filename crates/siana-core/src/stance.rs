//! Stance detection for zero-velocity updates, with a per-sample velocity
//! uncertainty from the foot's rotation.
//!
//! A foot in stance is not perfectly still: it rolls over the heel, then
//! over the metatarsal heads, and a sensor on the instep a lever arm `r`
//! from the contact pivot moves at `|v| ≈ |ω| r`. On the PyShoe VICON
//! recordings the sensor speed over angular rate in stance and push-off is
//! 0.10–0.12 m (measured; the instep-to-metatarsal-head distance of an adult
//! foot). So instead of a hard still/not-still decision with a threshold
//! only walking reaches (the SHOE statistic of Skog et al. 2010 with sensor
//! noise σ's), every sample whose windowed angular rate and acceleration
//! look like stance gets a zero-velocity pseudo-measurement with standard
//! deviation `σ_v = √(σ_0² + (r·ω_rms)²)`: almost exact at foot-flat, loose
//! in the short stance of running, which the Kalman filter weighs
//! accordingly.
//!
//! Which samples: (1) plainly still ones (windowed RMS rate and
//! acceleration deviation under the still bounds: `r·ω < 5 cm/s`), which
//! covers a walking foot-flat; (2) in every gait cycle, the least rotating
//! instant (a local minimum of the windowed rate, at most one per shortest
//! stride) and its neighbours within a factor of its rate — the mid-stance
//! of running, where a jogging foot never gets under the still bounds
//! (PyShoe jogging: windowed rate at mid-stance 0.3–0.8 rad/s). A minimum
//! within [`StanceSettings::still_exclusion_s`] of a still sample is that
//! stance's terminal swing, where the foot's rotation reverses before a
//! walking heel strike while it still moves at ≈ 1 m/s, and is skipped.
//! A minimum (and its neighbours) must also be level and still: the
//! window's mean specific force along the vertical of the plainly still
//! samples (the rest, foot-flats), and the acceleration near gravity over
//! the window, on its mean or at the sample (`detect_stances`); a swing
//! instant whose rate passes through zero, the foot pitched, is not a
//! stance (simulator sweep, 4.5 m/s: such instants put the events half a
//! cycle off).

#[cfg(feature = "alloc")]
use alloc::vec;
#[cfg(feature = "alloc")]
use alloc::vec::Vec;
#[cfg(feature = "alloc")]
use core::sync::atomic::{AtomicUsize, Ordering};

#[cfg(feature = "alloc")]
use crate::dsp::peaks::{find_peaks_of, PeakSettings};
use crate::error::CoreError;
use crate::events::signal::Real;
use crate::math::Vec3;
use crate::dsp::ring::Ring;
use crate::math32::{add, at_least, dot, f32_above, norm, scale, sqrtf, sub, V3};
#[cfg(feature = "alloc")]
use crate::sensor::ImuSeries;
use crate::sensor::STANDARD_GRAVITY_M_S2;

/// Settings of the stance detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceSettings {
    /// Centred window of the angular-rate and acceleration statistics, s.
    pub window_s: f64,
    /// Still: windowed RMS angular rate below this, rad/s …
    pub still_gyro_rad_s: f64,
    /// … and RMS acceleration deviation from gravity below this, m/s².
    pub still_acc_m_s2: f64,
    /// A local minimum of the windowed angular rate is a mid-stance when the
    /// rate there is below this, rad/s …
    pub stance_gyro_rad_s: f64,
    /// … and the acceleration deviation below this, m/s².
    pub stance_acc_m_s2: f64,
    /// Around a mid-stance, samples whose rate is within this factor of the
    /// minimum's also get a zero-velocity update (dimensionless, ≥ 1).
    pub stance_spread: f64,
    /// Shortest stride: mid-stances at least this far apart, s.
    pub min_stride_s: f64,
    /// A local minimum this close to a still sample belongs to that still
    /// stance's gait cycle (the foot's rotation reverses in the terminal
    /// swing, ≈ 0.2–0.4 s before a walking foot-flat), and is ignored, s.
    pub still_exclusion_s: f64,
    /// Distance from the contact pivot to the sensor, m.
    pub lever_arm_m: f64,
    /// Velocity uncertainty of a foot at rest, m/s.
    pub velocity_floor_m_s: f64,
    /// Zero-velocity runs closer than this are one stance, s (shorter than
    /// any swing: ≈ 0.3 s even when sprinting).
    pub min_swing_s: f64,
}

impl Default for StanceSettings {
    fn default() -> Self {
        StanceSettings {
            window_s: 0.04,
            still_gyro_rad_s: 0.5,
            still_acc_m_s2: 1.0,
            stance_gyro_rad_s: 2.5,
            stance_acc_m_s2: 5.0,
            stance_spread: 1.5,
            min_stride_s: 0.4,
            still_exclusion_s: 0.5,
            lever_arm_m: 0.1,
            velocity_floor_m_s: 0.01,
            min_swing_s: 0.2,
        }
    }
}

impl StanceSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        let positive = [
            ("stance.window_s", self.window_s),
            ("stance.still_gyro_rad_s", self.still_gyro_rad_s),
            ("stance.still_acc_m_s2", self.still_acc_m_s2),
            ("stance.stance_gyro_rad_s", self.stance_gyro_rad_s),
            ("stance.stance_acc_m_s2", self.stance_acc_m_s2),
            ("stance.min_stride_s", self.min_stride_s),
            ("stance.still_exclusion_s", self.still_exclusion_s),
            ("stance.velocity_floor_m_s", self.velocity_floor_m_s),
            ("stance.min_swing_s", self.min_swing_s),
        ];
        CoreError::require_positive(&positive)?;
        if !(self.stance_spread.is_finite() && self.stance_spread >= 1.0) {
            return Err(CoreError::setting(
                "stance.stance_spread",
                "must be at least 1",
            ));
        }
        if !(self.lever_arm_m.is_finite() && self.lever_arm_m >= 0.0) {
            return Err(CoreError::setting(
                "stance.lever_arm_m",
                "must be a non-negative number",
            ));
        }
        Ok(())
    }
}

/// One stance `[start, end)` in samples and its mid-stance instant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stance {
    pub start: usize,
    pub end: usize,
    /// The middle of the stance, `(start + end) / 2`. Positions are read
    /// here; any instant of a still foot gives the same stride length, and
    /// the middle also gives stride times like the PyShoe reference's
    /// (centres of the still periods): the mean speed L/T over mid-stance
    /// to mid-stance has a median error of 5.1 cm/s there against 6.7 cm/s
    /// with the least-rotating instant.
    pub instant: usize,
}

#[cfg(feature = "alloc")]
/// The standard deviation of the zero-velocity pseudo-measurement of each
/// sample, m/s, or none where the foot is not in stance: held as the runs
/// of samples that have one and their values only (issue 21: alive from
/// the stances to the end of the Kalman pass, it was one `f64` a sample,
/// 8 B, with NaN for none; on the simulated 1-hour run at 3.5 m/s, whose
/// zero-velocity samples are 7.9 % in 5,063 runs, it is 0.72 B a sample,
/// massif). A look-up costs a few instructions more than an index (the
/// cursor below): 27 a sample in all on the simulated 10-minute run
/// (callgrind, the Kalman passes).
/// A sigma is never NaN: `detect_stances` gives one only where the
/// windowed rate passed its bounds, which a NaN fails, and `√(σ_0² + (r·ω)²)`
/// of a finite ω is finite.
#[derive(Debug, Default)]
pub struct VelocitySigmas {
    /// The number of samples.
    len: usize,
    /// The runs of samples with a sigma, in time order, disjoint and apart.
    runs: Vec<SigmaRun>,
    /// The sigmas of the runs' samples, run after run.
    values: Vec<f64>,
    /// The run [`VelocitySigmas::get`] found last: the Kalman passes read
    /// the samples in order (forward, or backward on a reversed copy), so a
    /// look-up is that run or a neighbour, not a search. Atomic (relaxed:
    /// a hint, any value gives the same answers) so the sigmas stay `Sync`.
    cursor: AtomicUsize,
}

#[cfg(feature = "alloc")]
/// Samples `start..end` have sigmas, from `values[at]` on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct SigmaRun {
    start: usize,
    end: usize,
    at: usize,
}

#[cfg(feature = "alloc")]
impl Clone for VelocitySigmas {
    fn clone(&self) -> Self {
        VelocitySigmas {
            len: self.len,
            runs: self.runs.clone(),
            values: self.values.clone(),
            cursor: AtomicUsize::new(self.cursor.load(Ordering::Relaxed)),
        }
    }
}

#[cfg(feature = "alloc")]
impl VelocitySigmas {
    /// The number of samples.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The sigma of sample `k`, m/s; `None` out of stance or past the end.
    #[inline]
    pub fn get(&self, k: usize) -> Option<f64> {
        let c = self.cursor.load(Ordering::Relaxed);
        if let Some(r) = self.runs.get(c) {
            // In the run found last (a stance read in order)…
            if k.wrapping_sub(r.start) < r.end - r.start {
                return self.values.get(r.at + (k - r.start)).copied();
            }
            // …or after it and before the next (the swing that follows).
            if k >= r.end && self.runs.get(c + 1).is_none_or(|next| k < next.start) {
                return None;
            }
        }
        self.search(k)
    }

    /// [`Self::get`] elsewhere: the run that ends after `k`, which the
    /// cursor keeps (or the one before it, when `k` is in the gap before it:
    /// the gap's next samples are then read at once).
    fn search(&self, k: usize) -> Option<f64> {
        let i = self.runs.partition_point(|r| r.end <= k);
        match self.runs.get(i) {
            Some(r) if r.start <= k => {
                self.cursor.store(i, Ordering::Relaxed);
                self.values.get(r.at + (k - r.start)).copied()
            }
            _ => {
                self.cursor.store(i.saturating_sub(1), Ordering::Relaxed);
                None
            }
        }
    }

    /// Every sample's, in time order.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = Option<f64>> + ExactSizeIterator + '_ {
        (0..self.len).map(|k| self.get(k))
    }

    /// The samples of `range`'s (panics past the end, as a slice).
    pub fn slice(&self, range: core::ops::Range<usize>) -> VelocitySigmas {
        assert!(
            range.start <= range.end && range.end <= self.len,
            "sigma range {range:?} out of {} samples",
            self.len
        );
        range.map(|k| self.get(k)).collect()
    }

    /// The samples in reverse order.
    pub fn reversed(self) -> VelocitySigmas {
        let n = self.len;
        let mut runs: Vec<SigmaRun> = Vec::with_capacity(self.runs.len());
        let mut values = Vec::with_capacity(self.values.len());
        for r in self.runs.iter().rev() {
            let v = self.values.get(r.at..r.at + (r.end - r.start)).unwrap_or(&[]);
            runs.push(SigmaRun {
                start: n - r.end,
                end: n - r.start,
                at: values.len(),
            });
            values.extend(v.iter().rev());
        }
        VelocitySigmas {
            len: n,
            runs,
            values,
            cursor: AtomicUsize::new(0),
        }
    }
}

#[cfg(feature = "alloc")]
impl FromIterator<Option<f64>> for VelocitySigmas {
    /// A `Some(NaN)` reads as none (`detect_stances` gives none).
    fn from_iter<I: IntoIterator<Item = Option<f64>>>(iter: I) -> Self {
        let mut out = VelocitySigmas::default();
        let mut open = false;
        for (k, s) in iter.into_iter().enumerate() {
            match s.filter(|s| !s.is_nan()) {
                Some(v) => {
                    if !open {
                        out.runs.push(SigmaRun {
                            start: k,
                            end: k,
                            at: out.values.len(),
                        });
                        open = true;
                    }
                    out.values.push(v);
                    if let Some(r) = out.runs.last_mut() {
                        r.end = k + 1;
                    }
                }
                None => open = false,
            }
            out.len = k + 1;
        }
        out.runs.shrink_to_fit();
        out.values.shrink_to_fit();
        out
    }
}

#[cfg(feature = "alloc")]
impl PartialEq for VelocitySigmas {
    /// Equal when every sample's `Option` is (NaN is none, not a value).
    fn eq(&self, other: &Self) -> bool {
        self.iter().eq(other.iter())
    }
}

#[cfg(feature = "alloc")]
/// The detector's output.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StanceDetection {
    /// Standard deviation of the zero-velocity pseudo-measurement of each
    /// sample, m/s; none where the foot is not in stance.
    pub velocity_sigma_m_s: VelocitySigmas,
    /// The stances, in time order.
    pub stances: Vec<Stance>,
}

#[cfg(feature = "alloc")]
/// Windowed RMS angular rate and RMS acceleration deviation from gravity
/// along the window's mean direction, over centred windows of `half` samples
/// either side (O(n) with prefix sums:
/// `Σ‖a_i − g â̄‖² = Σ‖a_i‖² − 2g â̄·Σa_i + m g²`). The prefix sums are
/// kept only over the window (a ring of at least `2·half + 2`, the window's ends
/// `lo` and `hi` at most `2·half + 1` apart): the same running sums in the
/// same order as whole-recording ones, so the same bits, without their
/// 40 B a sample (issue 21).
///
/// The deviation is computed only where the RMS rate is at most
/// `rate_bound` (`f64::INFINITY`: everywhere); elsewhere it is `+∞` (its
/// reader decides nothing there: [`detect_stances_of`]), which saves its
/// normalisation and roots in the swings.
///
/// Each sample's pair is handed to `sink(rate, deviation)` in order, not
/// kept: the detector keeps the rate and only the two comparisons it makes
/// of the deviation (issue 21: 8 B a sample less at the batch's peak).
fn window_statistics(
    n: usize,
    acc_at: impl Fn(usize) -> Vec3,
    gyr_at: impl Fn(usize) -> Vec3,
    half: usize,
    rate_bound: f64,
    mut sink: impl FnMut(f64, f64),
) {
    // Prefix k (the sums of samples [0, k)) sits at k & mask, in a ring
    // of at least `2·half + 2`: a power of two, so the index is a mask, not
    // a division (issue 21: the two `%` a sample were a fifth of the
    // detector's instructions; the same sums, so the same bits).
    let len = (2 * half + 2).next_power_of_two();
    let mask = len - 1;
    let (mut sum_a, mut sum_a2, mut sum_w2) = (vec![Vec3::ZERO; len], vec![0.0; len], vec![0.0; len]);
    // Slices of `mask + 1` elements: an index `& mask` needs no bounds
    // check (issue 21).
    let (sum_a, sum_a2, sum_w2) = (&mut sum_a[..=mask], &mut sum_a2[..=mask], &mut sum_w2[..=mask]);
    // Prefixes [0, next) have been computed.
    let mut next = 1;
    let g = STANDARD_GRAVITY_M_S2;
    for i in 0..n {
        let lo = i.saturating_sub(half);
        let hi = (i + half + 1).min(n);
        while next <= hi {
            let (p, k) = ((next - 1) & mask, next & mask);
            let a = acc_at(next - 1);
            sum_a[k] = sum_a[p] + a;
            sum_a2[k] = sum_a2[p] + a.norm_squared();
            sum_w2[k] = sum_w2[p] + gyr_at(next - 1).norm_squared();
            next += 1;
        }
        let (l, h) = (lo & mask, hi & mask);
        let m = (hi - lo) as f64;
        let gyro = libm::sqrt((sum_w2[h] - sum_w2[l]).max(0.0) / m);
        // Not at most the bound: above it, or NaN.
        if gyro > rate_bound || gyro.is_nan() {
            sink(gyro, f64::INFINITY);
            continue;
        }
        let sa = sum_a[h] - sum_a[l];
        let dir = sa.normalized().unwrap_or(Vec3::Z);
        let dev = (sum_a2[h] - sum_a2[l]) - 2.0 * g * dir.dot(sa) + m * g * g;
        sink(gyro, libm::sqrt(dev.max(0.0) / m));
    }
}

#[cfg(feature = "alloc")]
/// Whether each of the samples `at` (increasing, as `find_peaks` gives
/// them) is at most `radius` samples from a `true` of `mask`: the nearest
/// `true` at or before it and at or after it, found by two cursors that
/// only move forward, so O(n) reads of the mask in all (issue 21: a
/// whole-recording mask, 27 instructions a sample, was made to be read
/// at the mid-stances only). An index out of order starts the cursors
/// again (still right, only slower).
fn near_true(mask: &[bool], at: &[usize], radius: usize) -> Vec<bool> {
    let n = mask.len();
    // `before`: the last `true` below `read`; `after`: the first `true` at
    // or beyond `seek` (n when none).
    let (mut read, mut before) = (0usize, None::<usize>);
    let (mut seek, mut after) = (0usize, n);
    let mut previous = 0usize;
    at.iter()
        .map(|&m| {
            if m < previous {
                (read, before, seek, after) = (0, None, 0, n);
            }
            previous = m;
            let m = m.min(n.saturating_sub(1));
            while read <= m && read < n {
                if mask[read] {
                    before = Some(read);
                }
                read += 1;
            }
            if after < m || (seek <= m && after == n) {
                seek = seek.max(m);
                after = n;
                while seek < n {
                    if mask[seek] {
                        after = seek;
                        break;
                    }
                    seek += 1;
                }
            }
            before.is_some_and(|l| m - l <= radius) || (after < n && after - m <= radius)
        })
        .collect()
}

#[cfg(feature = "alloc")]
/// The vertical in the sensor frame: the mean specific-force direction
/// over the plainly still samples, if at least `window` of them exist.
fn level_reference(acc_at: impl Fn(usize) -> Vec3, still: &[bool], window: usize) -> Option<Vec3> {
    let (sum, count) = still
        .iter()
        .enumerate()
        .filter(|(_, s)| **s)
        .fold((Vec3::ZERO, 0usize), |(s, c), (k, _)| (s + acc_at(k), c + 1));
    (count >= window).then(|| sum.normalized()).flatten()
}

#[cfg(feature = "alloc")]
/// The mean specific force `f̄` of a centred window of `count` samples
/// whose specific forces sum to `sum`.
fn window_mean(sum: Vec3, count: usize) -> Vec3 {
    sum * (1.0 / count as f64)
}

#[cfg(feature = "alloc")]
/// `|f̄ − g·up|`, m/s², with `g` standard gravity: how far the window's
/// mean `mean` ([`window_mean`]) is from a level, still foot's.
fn level_offset(mean: Vec3, up: Vec3) -> f64 {
    (mean - up * STANDARD_GRAVITY_M_S2).norm()
}

#[cfg(feature = "alloc")]
/// `g·|f̄/|f̄| − up|`, m/s²: how far the direction of the window's mean
/// `mean` alone is from the vertical (infinite for a zero mean).
fn level_tilt(mean: Vec3, up: Vec3) -> f64 {
    mean.normalized()
        .map_or(f64::INFINITY, |d| ((d - up) * STANDARD_GRAVITY_M_S2).norm())
}

/// The mid-stance's acceleration rule, both drivers': still (the window's
/// deviation `acc_dev`, or the window mean's from `g` up `level_mean`, or
/// the sample's `level_sample`, under `bound`) and level (the mean's
/// direction off the vertical by `tilt` under `bound`), all in m/s²
/// (`detect_stances`). Each measure after the first is computed only
/// when the rule reads it.
#[inline(always)]
pub(crate) fn level_and_still<T: PartialOrd + Copy>(
    acc_dev: T,
    level_mean: impl FnOnce() -> T,
    level_sample: impl FnOnce() -> T,
    tilt: impl FnOnce() -> T,
    bound: T,
) -> bool {
    (acc_dev < bound || level_mean() < bound || level_sample() < bound) && tilt() < bound
}

/// Σa, Σ‖a‖², Σ‖ω‖² over the samples `[lo, hi]` of a ring of (a, ω),
/// updated as the window slides and recomputed every [`RESUM_EVERY`]
/// slides, which bounds the f32 rounding a running sum accumulates.
#[derive(Debug, Clone, Copy, Default)]
struct WindowSums {
    lo: u64,
    /// One past the last sample included.
    end: u64,
    sa: V3,
    sa2: f32,
    sw2: f32,
    slides: u32,
}

const RESUM_EVERY: u32 = 64;

impl WindowSums {
    #[inline(always)]
    fn add(&mut self, x: &(V3, V3), sign: f32) {
        let (a, w) = x;
        self.sa = add(self.sa, scale(*a, sign));
        self.sa2 += sign * dot(*a, *a);
        self.sw2 += sign * dot(*w, *w);
    }

    /// The sums over `[lo, hi]` (both only ever grow) and the count.
    fn advance<const D: usize>(
        &mut self,
        input: &Ring<(V3, V3), D>,
        lo: u64,
        hi: u64,
    ) -> (V3, f32, f32, f32) {
        self.slides += 1;
        if self.slides >= RESUM_EVERY || lo < self.lo || hi + 1 < self.end || self.end < lo {
            *self = WindowSums {
                lo,
                end: lo,
                ..WindowSums::default()
            };
        }
        while self.end <= hi {
            if let Some(x) = input.get(self.end) {
                self.add(x, 1.0);
            }
            self.end += 1;
        }
        while self.lo < lo {
            if let Some(x) = input.get(self.lo) {
                self.add(x, -1.0);
            }
            self.lo += 1;
        }
        // Via u32: one VCVT on a Cortex-M4F, not the soft u64 conversion
        // (the window is a few dozen samples, exact either way).
        let m = (self.end - self.lo) as u32 as f32;
        (self.sa, self.sa2, self.sw2, m)
    }
}


/// What [`RunningStance::sample`] says of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceSample {
    /// Windowed RMS angular rate, rad/s.
    pub gyro_rms: f32,
    /// Acceleration deviation under `still_acc_m_s2`.
    pub still_acc: bool,
    /// … and the rate under `stance_gyro_rad_s` (quasi-static).
    pub quasi: bool,
    /// … and the rate under `still_gyro_rad_s` (plainly still).
    pub still: bool,
    /// Level and still enough for a mid-stance (`level_and_still`).
    pub stance_acc: bool,
}

/// The stance statistics of [`detect_stances`] one sample at a time, in
/// `f32` (the streaming driver's per-sample path): the windowed RMS rate
/// and acceleration deviation of the centred window as running sums over
/// a ring of (a, ω), the still and quasi-static tests, and the level test
/// against the vertical of the still samples so far (the batch's are the
/// whole recording's; after a rest at the start, the same). The
/// thresholds are the `f32` that compare as the `f64` settings do
/// ([`f32_above`]).
#[derive(Debug, Clone, Copy)]
pub struct RunningStance {
    window: WindowSums,
    /// Σ of the specific force over the still samples so far, and the
    /// vertical it gives (`g` along it; `None` while it is zero), kept as
    /// it changes only on still samples.
    still_acc_sum: V3,
    up: Option<V3>,
    /// Acc still, gyro stance, gyro still, acc stance.
    thresholds: [f32; 4],
}

impl RunningStance {
    /// `still_acc_sum`: Σ of the specific force over the still samples
    /// before the first (the rest's).
    pub fn new(settings: &StanceSettings, still_acc_sum: V3) -> Self {
        let mut s = RunningStance {
            window: WindowSums::default(),
            still_acc_sum,
            up: None,
            thresholds: [
                f32_above(settings.still_acc_m_s2),
                f32_above(settings.stance_gyro_rad_s),
                f32_above(settings.still_gyro_rad_s),
                f32_above(settings.stance_acc_m_s2),
            ],
        };
        s.set_vertical(still_acc_sum);
        s
    }

    /// Replaces the still samples' Σ of the specific force.
    pub fn set_vertical(&mut self, still_acc_sum: V3) {
        self.still_acc_sum = still_acc_sum;
        let n = norm(still_acc_sum);
        self.up = (n > 0.0).then(|| scale(still_acc_sum, G / n));
    }

    /// The sample `acc` whose centred window is `[lo, hi]` of `input`
    /// (out of line: inlined, it pulled the strapdown step into the
    /// stream's `aligned`, 1,982 instead of 1,962 instructions a sample on
    /// the Cortex-M4F, `scripts/mcu.sh`).
    #[inline(never)]
    pub fn sample<const D: usize>(
        &mut self,
        input: &Ring<(V3, V3), D>,
        lo: u64,
        hi: u64,
        acc: V3,
    ) -> StanceSample {
        let (sa, sa2, sw2, m) = self.window.advance(input, lo, hi);
        // `window_statistics`: Σ‖a_i − g â̄‖² = Σ‖a_i‖² − 2g |Σa_i| + m g².
        let n_sa = norm(sa);
        let proj = if n_sa > 0.0 { n_sa } else { 0.0 };
        let dev = sa2 - 2.0 * G * proj + m * G * G;
        let m = at_least(m, 1.0);
        let acc_dev = sqrtf(at_least(dev, 0.0) / m);
        let gyro_rms = sqrtf(at_least(sw2, 0.0) / m);
        let [still_acc_max, stance_gyro_max, still_gyro_max, stance_acc_max] = self.thresholds;
        let still_acc = acc_dev < still_acc_max;
        let quasi = still_acc && gyro_rms < stance_gyro_max;
        let still = still_acc && gyro_rms < still_gyro_max;
        if still {
            self.set_vertical(add(self.still_acc_sum, acc));
        }
        let stance_acc = match self.up {
            Some(up) => {
                // Each measure only when the rule reads it (most swing
                // samples end at the sample's level, most stance samples
                // at the window's deviation): the same values, so the
                // same answer.
                let mean = scale(sa, 1.0 / m);
                let tilt = || {
                    let n_mean = norm(mean);
                    if n_mean > 0.0 {
                        norm(sub(scale(mean, G / n_mean), up))
                    } else {
                        f32::INFINITY
                    }
                };
                let (level_mean, level_sample) = (|| norm(sub(mean, up)), || norm(sub(acc, up)));
                level_and_still(acc_dev, level_mean, level_sample, tilt, stance_acc_max)
            }
            None => acc_dev < stance_acc_max,
        };
        StanceSample {
            gyro_rms,
            still_acc,
            quasi,
            still,
            stance_acc,
        }
    }
}

/// g in `f32`.
const G: f32 = STANDARD_GRAVITY_M_S2 as f32;

/// The samples around a least-rotating instant `m` that share its stance:
/// the run within `[first, end)` on which `near` holds (the rate within
/// `stance_spread` of `m`'s, level and still), `m` always in it; `(lo,
/// hi)` inclusive. Both drivers' rule.
pub(crate) fn spread_around(m: u64, first: u64, end: u64, near: impl Fn(u64) -> bool) -> (u64, u64) {
    let mut lo = m;
    while lo > first && near(lo - 1) {
        lo -= 1;
    }
    let mut hi = m;
    while hi + 1 < end && near(hi + 1) {
        hi += 1;
    }
    (lo, hi)
}

/// Whether zero-velocity samples `last` and `next` (> `last`) are one
/// stance: fewer than `max_gap` samples (`min_swing_s`, shorter than any
/// swing) between them. Both drivers' rule.
pub(crate) fn one_stance(last: u64, next: u64, max_gap: u64) -> bool {
    next - last - 1 < max_gap
}

#[cfg(feature = "alloc")]
/// Finds the stances and the zero-velocity uncertainty of every sample.
pub fn detect_stances(
    series: &ImuSeries,
    settings: &StanceSettings,
) -> Result<StanceDetection, CoreError> {
    let (acc_m_s2, gyr_rad_s) = (&series.acc_m_s2, &series.gyr_rad_s);
    detect_stances_of(
        series.len(),
        series.sample_rate_hz,
        |k| acc_m_s2[k],
        |k| gyr_rad_s[k],
        settings,
    )
}

#[cfg(feature = "alloc")]
/// [`detect_stances`] on the `n` samples at `fs` Hz that `acc_at` (m/s²)
/// and `gyr_at` (rad/s) give by index: a series read through a
/// correction (the gait calibration's gain and gyro offset) without a
/// corrected copy of it (issue 21: 48 B a sample). Both are called with
/// every index in `0..n` only.
pub fn detect_stances_of(
    n: usize,
    fs: f64,
    acc_at: impl Fn(usize) -> Vec3 + Copy,
    gyr_at: impl Fn(usize) -> Vec3,
    settings: &StanceSettings,
) -> Result<StanceDetection, CoreError> {
    let (gyro, zupt) = zero_velocity(n, fs, acc_at, gyr_at, settings)?;
    let (floor, lever) = (settings.velocity_floor_m_s, settings.lever_arm_m);
    let velocity_sigma_m_s: VelocitySigmas = (0..n)
        .map(|i| zupt[i].then(|| libm::sqrt(stance_velocity_var(floor, lever, gyro[i]))))
        .collect();
    drop(gyro);
    Ok(StanceDetection {
        velocity_sigma_m_s,
        stances: stance_runs(&zupt, fs, settings),
    })
}

/// The variance of a stance sample's velocity, m²/s²: the still foot's
/// floor `floor_m_s` and the sensor's roll about its ground pivot, the
/// lever arm `lever_arm_m` times the windowed rate `rate_rad_s`,
/// `σ_0² + (r ω)²`. The batch's stance update (its σ_v, `f64`) and the
/// stream's per-stance tilt update (`strides::stance_tilt`, `f32`) both
/// weigh a pin by it.
#[inline(always)]
pub fn stance_velocity_var<T: Real>(floor_m_s: T, lever_arm_m: T, rate_rad_s: T) -> T {
    let lever = lever_arm_m * rate_rad_s;
    floor_m_s * floor_m_s + lever * lever
}

/// The horizontal velocity of a sensor `h_m` above its rolling foot's
/// ground pivot, `ω_G × (0, 0, h)` for the angular rate `(ω_x, ω_y)` in
/// the global frame G (its vertical part moves nothing): `(h ω_y, −h ω_x)`,
/// m/s. The batch's stance update expects it at every stance sample
/// (`strides::eskf::ZuptKalman::pivot_velocity`, `f64`), the stream's swing
/// readout at its pins and over its stances (`strides::readout::read_swing`,
/// `f32`): one rule for both (issue 17 item 3).
#[inline(always)]
pub fn pivot_velocity_xy<T: Real>(rate_g_rad_s: [T; 2], h_m: T) -> [T; 2] {
    [rate_g_rad_s[1] * h_m, -(rate_g_rad_s[0] * h_m)]
}

#[cfg(feature = "alloc")]
/// [`detect_stances_of`]'s stances alone, without the per-sample sigmas
/// (the gait calibration reads no more: issue 21, the sigmas' pass and
/// their arrays were 16 of its detector's 349 instructions a sample on
/// the simulated 10-minute run, callgrind).
pub fn detect_stance_runs_of(
    n: usize,
    fs: f64,
    acc_at: impl Fn(usize) -> Vec3 + Copy,
    gyr_at: impl Fn(usize) -> Vec3,
    settings: &StanceSettings,
) -> Result<Vec<Stance>, CoreError> {
    let (_, zupt) = zero_velocity(n, fs, acc_at, gyr_at, settings)?;
    Ok(stance_runs(&zupt, fs, settings))
}

#[cfg(feature = "alloc")]
/// [`detect_stances_of`]'s windowed RMS rate of every sample and which
/// samples get a zero-velocity update.
fn zero_velocity(
    n: usize,
    fs: f64,
    acc_at: impl Fn(usize) -> Vec3 + Copy,
    gyr_at: impl Fn(usize) -> Vec3,
    settings: &StanceSettings,
) -> Result<(Vec<f64>, Vec<bool>), CoreError> {
    settings.validate()?;
    let half = ((settings.window_s * fs * 0.5) as usize).max(1);
    // Level and still is read only where the rate is low enough for a
    // stance: under `stance_gyro_rad_s` (the score), or at most a
    // mid-stance's rate (itself under it) times `stance_spread` (the
    // spread around it; rounding is monotone, so at most this product).
    // Elsewhere (the swings) it is not decided (`acc_ok` false, never
    // read), and neither is the deviation, which it and `still` (under
    // `still_gyro_rad_s` only) alone read: the same stances.
    let rate_gate = settings.stance_gyro_rad_s * settings.stance_spread;
    let deviation_gate = rate_gate.max(settings.still_gyro_rad_s);
    // The deviation is only compared with two bounds: the comparisons are
    // kept (`still`, and `acc_below` for the level-and-still test), not the
    // values (issue 21: 1 B a sample instead of 8; the same comparisons of
    // the same values, so the same answers).
    let bound = settings.stance_acc_m_s2;
    // Written in place, sample by sample (issue 21: three pushes a sample
    // were a capacity test each).
    let (mut gyro, mut still, mut acc_below) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut slots = gyro.iter_mut().zip(still.iter_mut()).zip(acc_below.iter_mut());
    let mut calls = 0usize;
    window_statistics(n, acc_at, gyr_at, half, deviation_gate, |rate, dev| {
        calls += 1;
        if let Some(((g, s), b)) = slots.next() {
            (*g, *s, *b) = (rate, rate < settings.still_gyro_rad_s && dev < settings.still_acc_m_s2, dev < bound);
        }
    });
    // One call a sample: fewer would leave a rate of 0.0 (read as still).
    debug_assert_eq!(calls, n, "window_statistics called back {calls} times for {n} samples");
    // At mid-stance the foot is level and still. Still: the acceleration
    // deviates little from gravity over the window, or on the window's
    // mean where a loose strap's wobble or the shoe's ringing (zero-mean
    // oscillations of the sensor on a still foot) shakes it, or at the
    // sample itself where the foot is flat for less than the window (a
    // sprint's heel-strike stance: ≈ 15 ms flat in the simulator at
    // 6.5 m/s, with the slap and the push-off inside the window). Level: the
    // window's mean specific force points along the vertical the plainly
    // still samples show (a foot at rest or flat is level), within the
    // same bound (a still foot tilted by θ is off by 2g·sin(θ/2): 5 m/s²
    // is ≈ 30°, more than a running grade or a stance's roll at its least
    // rotating instant); a swing instant whose rate passes through zero,
    // with the foot pitched, is not. Without still samples, the deviation
    // alone.
    let up = level_reference(acc_at, &still, 2 * half + 1);
    // The window's samples in a ring, each read once from `acc_at` (a
    // series read on the fly makes a sample per read: issue 21), and the
    // running prefix sums of the specific force in a second ring (prefix k,
    // the sum of samples [0, k), at k & mask, in a ring of at least len + 1): the window's sum is a
    // difference of two, 3 subtractions instead of the window's 3·len
    // additions (issue 21; `window_statistics` sums the same way). The
    // window `[lo, hi)` spans at most `len` samples, which the ring holds
    // up to `hi`.
    // Both rings are powers of two at least as long as they need to be
    // (`len` samples, `len + 1` prefixes), indexed by a mask rather than a
    // division (issue 21; the same values read, so the same bits).
    let len = 2 * half + 1;
    let (samples, prefixes) = match up {
        Some(_) => (len.next_power_of_two(), (len + 1).next_power_of_two()),
        None => (1, 1),
    };
    let (sample_mask, prefix_mask) = (samples - 1, prefixes - 1);
    let (mut ring, mut prefix) = (vec![Vec3::ZERO; samples], vec![Vec3::ZERO; prefixes]);
    // Indexed `& mask` in slices of `mask + 1`, and the per-sample arrays
    // in slices of `n`: no bounds checks in the loop (issue 21).
    let (ring, prefix) = (&mut ring[..=sample_mask], &mut prefix[..=prefix_mask]);
    let gyro_n = &gyro[..n];
    let mut read = 0;
    // Above `rate_gate` the window's tests are skipped (the sums still
    // slide over every sample). Level and still is written in the place of
    // the deviation's comparison, which only its own sample reads, before
    // it is overwritten (issue 21: 1 B a sample less, no second array).
    let mut acc_ok = acc_below;
    for (i, slot) in acc_ok[..n].iter_mut().enumerate() {
        let acc_below = *slot;
        *slot = match up {
            Some(u) => {
                let hi = (i + half + 1).min(n);
                while read < hi {
                    let a = acc_at(read);
                    ring[read & sample_mask] = a;
                    prefix[(read + 1) & prefix_mask] = prefix[read & prefix_mask] + a;
                    read += 1;
                }
                if gyro_n[i] > rate_gate || gyro_n[i].is_nan() {
                    // Not decided, as in a fresh array (never read).
                    *slot = false;
                    continue;
                }
                let lo = i.saturating_sub(half);
                let sum = prefix[hi & prefix_mask] - prefix[lo & prefix_mask];
                // `level_and_still` with each measure computed only when
                // the rule reads it (a swing sample is decided by its
                // first three, most by the window's deviation alone: issue
                // 21), the same values, so the same answer.
                let mean = window_mean(sum, hi - lo);
                let still = acc_below
                    || level_offset(mean, u) < bound
                    || (ring[i & sample_mask] - u * STANDARD_GRAVITY_M_S2).norm() < bound;
                still && level_tilt(mean, u) < bound
            }
            None => acc_below,
        };
    }
    // Mid-stances: the least rotating instant of each gait cycle.
    let (gyro_n, acc_ok_n) = (&gyro[..n], &acc_ok[..n]);
    let score_at = |i: usize| {
        let ok = gyro_n[i] < settings.stance_gyro_rad_s && acc_ok_n[i];
        if ok {
            -gyro_n[i]
        } else {
            -settings.stance_gyro_rad_s
        }
    };
    let criteria = PeakSettings {
        min_height: None,
        min_distance_samples: Some(((settings.min_stride_s * fs) as usize).max(1)),
        min_prominence: None,
    };
    // The score read as it is made (issue 21: no whole-recording array of
    // it beside the rates, 8 B a sample at the batch's peak).
    let minima = find_peaks_of(n, score_at, &criteria)?;
    let near_still = near_true(&still, &minima, (settings.still_exclusion_s * fs) as usize);
    // The zero-velocity samples: the still ones and the spreads around the
    // mid-stances, marked in `still`'s place once it is read no more
    // (issue 21: no copy of it, 1 B a sample).
    let mut zupt = still;
    for (&m, &near_still) in minima.iter().zip(&near_still) {
        if score_at(m) <= -settings.stance_gyro_rad_s || near_still {
            continue;
        }
        let limit = gyro[m] * settings.stance_spread;
        let near = |k: u64| gyro[k as usize] <= limit && acc_ok[k as usize];
        let (lo, hi) = spread_around(m as u64, 0, n as u64, near);
        zupt[lo as usize..=hi as usize].iter_mut().for_each(|z| *z = true);
    }
    Ok((gyro, zupt))
}

#[cfg(feature = "alloc")]
/// Stances: the zero-velocity runs of `zupt`, merged across gaps shorter
/// than a swing, each with its middle as its instant.
fn stance_runs(zupt: &[bool], fs: f64, settings: &StanceSettings) -> Vec<Stance> {
    let n = zupt.len();
    let max_gap = (settings.min_swing_s * fs) as usize;
    let mut stances: Vec<Stance> = Vec::new();
    let mut i = 0;
    while i < n {
        if !zupt[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && zupt[i] {
            i += 1;
        }
        match stances.last_mut() {
            Some(last) if one_stance(last.end as u64 - 1, start as u64, max_gap as u64) => {
                last.end = i
            }
            _ => stances.push(Stance {
                start,
                end: i,
                instant: start,
            }),
        }
    }
    for s in &mut stances {
        s.instant = (s.start + s.end) / 2;
    }
    stances
}

#[cfg(test)]
mod shared_rule_tests {
    use super::*;

    #[cfg(feature = "alloc")]
    /// [`window_statistics`]' rates and deviations, collected.
    fn statistics(
        n: usize,
        acc_at: impl Fn(usize) -> Vec3,
        gyr_at: impl Fn(usize) -> Vec3,
        half: usize,
        rate_bound: f64,
    ) -> (Vec<f64>, Vec<f64>) {
        let (mut gyro, mut dev) = (Vec::with_capacity(n), Vec::with_capacity(n));
        window_statistics(n, acc_at, gyr_at, half, rate_bound, |r, d| {
            gyro.push(r);
            dev.push(d);
        });
        (gyro, dev)
    }

    #[cfg(feature = "alloc")]
    #[test]
    fn the_running_statistics_are_the_batchs_window_statistics() {
        // 2 s at 200 Hz: a rest, then a foot swinging about x.
        let fs = 200.0;
        let n = 400;
        let g = STANDARD_GRAVITY_M_S2;
        let (acc, gyr): (Vec<Vec3>, Vec<Vec3>) = (0..n)
            .map(|k| {
                let t = k as f64 / fs;
                let w = if k < 150 { 0.0 } else { libm::sin(2.0 * core::f64::consts::PI * 1.3 * t) };
                (Vec3::new(0.3 * w, 2.0 * w, g + 4.0 * w * w), Vec3::new(5.0 * w, 0.2 * w, 0.0))
            })
            .unzip();
        let series = ImuSeries {
            sample_rate_hz: fs,
            acc_m_s2: acc.clone(),
            gyr_rad_s: gyr.clone(),
        };
        let settings = StanceSettings::default();
        let half = ((settings.window_s * fs * 0.5) as usize).max(1);
        let (gyro, dev) = statistics(
            n,
            |k| series.acc_m_s2[k],
            |k| series.gyr_rad_s[k],
            half,
            f64::INFINITY,
        );
        let f = |v: Vec3| v.0.map(|x| x as f32);
        let mut ring: Ring<(V3, V3), 512> = Ring::new(([0.0; 3], [0.0; 3]));
        for k in 0..n {
            ring.push((f(acc[k]), f(gyr[k])));
        }
        let mut running = RunningStance::new(&settings, [0.0; 3]);
        let mut still_seen = 0;
        for i in 0..n {
            let (lo, hi) = (i.saturating_sub(half), (i + half).min(n - 1));
            let s = running.sample(&ring, lo as u64, hi as u64, f(acc[i]));
            // f32 running sums of ≈ 100 m²/s² terms over a few dozen
            // samples: ≈ 1e-4 of the RMS values.
            assert!((f64::from(s.gyro_rms) - gyro[i]).abs() < 1e-3 * (1.0 + gyro[i]), "{i}");
            let margin = |x: f64, t: f64| (x - t).abs() > 1e-2;
            if margin(gyro[i], settings.still_gyro_rad_s) && margin(dev[i], settings.still_acc_m_s2) {
                let want = gyro[i] < settings.still_gyro_rad_s && dev[i] < settings.still_acc_m_s2;
                assert_eq!(s.still, want, "{i}");
                still_seen += usize::from(want);
            }
        }
        // The rest's samples (all but the window's edge) were still.
        assert!(still_seen > 130, "{still_seen}");
    }

    #[cfg(feature = "alloc")]
    #[test]
    fn the_windowed_prefix_sums_give_the_whole_recordings_bits() {
        // Whole-recording prefix sums, as before issue 21, against the
        // window-long ring: every output bit-equal, for windows shorter
        // and longer than the series.
        let n = 300;
        let acc: Vec<Vec3> = (0..n)
            .map(|k| {
                let t = k as f64 * 0.013;
                Vec3::new(libm::sin(3.0 * t), 2.0 * libm::cos(t), 9.8 + 4.0 * libm::sin(7.0 * t))
            })
            .collect();
        let gyr: Vec<Vec3> = (0..n)
            .map(|k| Vec3::new(libm::sin(0.1 * k as f64) * 5.0, 0.3, -0.01 * k as f64))
            .collect();
        for half in [1, 4, 17, 299, 400] {
            let mut sum_a = vec![Vec3::ZERO; n + 1];
            let mut sum_a2 = vec![0.0; n + 1];
            let mut sum_w2 = vec![0.0; n + 1];
            for i in 0..n {
                sum_a[i + 1] = sum_a[i] + acc[i];
                sum_a2[i + 1] = sum_a2[i] + acc[i].norm_squared();
                sum_w2[i + 1] = sum_w2[i] + gyr[i].norm_squared();
            }
            let (gyro, dev) = statistics(n, |k| acc[k], |k| gyr[k], half, f64::INFINITY);
            let g = STANDARD_GRAVITY_M_S2;
            for i in 0..n {
                let (lo, hi) = (i.saturating_sub(half), (i + half + 1).min(n));
                let m = (hi - lo) as f64;
                let sa = sum_a[hi] - sum_a[lo];
                let dir = sa.normalized().unwrap_or(Vec3::Z);
                let d = (sum_a2[hi] - sum_a2[lo]) - 2.0 * g * dir.dot(sa) + m * g * g;
                assert_eq!(dev[i].to_bits(), libm::sqrt(d.max(0.0) / m).to_bits(), "{half} {i}");
                let w = libm::sqrt((sum_w2[hi] - sum_w2[lo]).max(0.0) / m);
                assert_eq!(gyro[i].to_bits(), w.to_bits(), "{half} {i}");
            }
        }
    }

    #[cfg(feature = "alloc")]
    #[test]
    fn the_velocity_sigmas_read_back_as_given() {
        let given = [Some(0.01), None, Some(0.25), None, None, Some(1e-300)];
        let sigmas: VelocitySigmas = given.iter().copied().collect();
        assert_eq!(sigmas.len(), given.len());
        assert!(sigmas.iter().eq(given.iter().copied()));
        assert_eq!(sigmas.get(2), Some(0.25));
        assert_eq!(sigmas.get(3), None);
        assert_eq!(sigmas.get(99), None);
        assert!(sigmas.slice(1..3).iter().eq([None, Some(0.25)]));
        assert!(sigmas.clone().reversed().iter().eq(given.iter().rev().copied()));
        assert_ne!(sigmas, sigmas.slice(0..5));
    }

    /// The runs and their cursor answer as a plain per-sample list, on
    /// seeded random lists (runs of every length, at the ends or not) read
    /// forward, backward, at random and past the end, and on their slices
    /// and reversed copies.
    #[cfg(feature = "alloc")]
    #[test]
    fn the_runs_read_as_the_per_sample_list_in_any_order() {
        let mut next = crate::xorshift64(0x2545_f491_4f6c_dd1d_u64);
        for _ in 0..300 {
            let n = (next() % 200) as usize;
            let mut given: Vec<Option<f64>> = Vec::with_capacity(n);
            let mut on = next() % 2 == 0;
            while given.len() < n {
                let run = 1 + (next() % 12) as usize;
                for _ in 0..run.min(n - given.len()) {
                    given.push(on.then(|| (next() % 1000) as f64 * 1e-3));
                }
                on = !on;
            }
            let sigmas: VelocitySigmas = given.iter().copied().collect();
            assert_eq!(sigmas.len(), n);
            assert!(sigmas.iter().eq(given.iter().copied()));
            assert!(sigmas.iter().rev().eq(given.iter().rev().copied()));
            for _ in 0..200 {
                let k = (next() % (n as u64 + 5)) as usize;
                assert_eq!(sigmas.get(k), given.get(k).copied().flatten(), "{k}");
            }
            let a = (next() % (n as u64 + 1)) as usize;
            let b = a + (next() % ((n - a) as u64 + 1)) as usize;
            assert!(sigmas.slice(a..b).iter().eq(given[a..b].iter().copied()));
            let back = sigmas.clone().reversed();
            assert!(back.iter().eq(given.iter().rev().copied()));
            assert!(back.reversed().iter().eq(given.iter().copied()));
        }
    }

    #[test]
    fn a_mid_stance_is_still_on_one_reading_and_level() {
        // Still by the window, its mean or the sample; never when tilted.
        assert!(level_and_still(0.5, || 9.0, || 9.0, || 0.5, 1.0));
        assert!(level_and_still(9.0, || 0.5, || 9.0, || 0.5, 1.0));
        assert!(level_and_still(9.0, || 9.0, || 0.5, || 0.5, 1.0));
        assert!(!level_and_still(9.0, || 9.0, || 9.0, || 0.5, 1.0));
        assert!(!level_and_still(0.5, || 0.5, || 0.5, || 1.5, 1.0));
    }

    /// `near_true` reads as the whole-recording mask it replaced (every
    /// sample within `radius` of a `true` one, by a forward and a backward
    /// pass), on seeded random masks, at increasing and at unordered
    /// indices.
    #[test]
    fn near_true_is_the_whole_masks_reading() {
        fn within(mask: &[bool], radius: usize) -> Vec<bool> {
            let n = mask.len();
            let mut out = vec![false; n];
            let mut last: Option<usize> = None;
            for i in 0..n {
                if mask[i] {
                    last = Some(i);
                }
                out[i] = last.is_some_and(|l| i - l <= radius);
            }
            let mut next: Option<usize> = None;
            for i in (0..n).rev() {
                if mask[i] {
                    next = Some(i);
                }
                out[i] |= next.is_some_and(|j| j - i <= radius);
            }
            out
        }
        let mut next = crate::xorshift64(0x2545_f491_4f6c_dd1d_u64);
        for (n, one_in, radius) in [(0, 2, 3), (1, 1, 0), (500, 40, 7), (500, 3, 0), (2000, 400, 60), (300, 1000, 5)] {
            let mask: Vec<bool> = (0..n).map(|_| next() % one_in == 0).collect();
            let whole = within(&mask, radius);
            let increasing: Vec<usize> = (0..n).filter(|_| next() % 4 == 0).collect();
            let unordered: Vec<usize> = (0..n / 3).map(|_| (next() % n.max(1) as u64) as usize).filter(|_| n > 0).collect();
            let all: Vec<usize> = (0..n).collect();
            for at in [&increasing, &unordered, &all] {
                let expected: Vec<bool> = at.iter().map(|&m| whole[m]).collect();
                assert_eq!(near_true(&mask, at, radius), expected, "{n} {one_in} {radius}");
            }
        }
    }

    #[test]
    fn zero_velocity_samples_fewer_than_max_gap_apart_are_one_stance() {
        // max_gap 3: up to 2 samples between them merge, 3 do not.
        assert!(one_stance(10, 11, 3));
        assert!(one_stance(10, 13, 3));
        assert!(!one_stance(10, 14, 3));
    }

    #[test]
    fn the_spread_stops_at_the_first_sample_outside_it_and_at_the_bounds() {
        let ok = [false, true, true, true, false, true];
        let near = |k: u64| ok[k as usize];
        assert_eq!(spread_around(2, 0, 6, near), (1, 3));
        assert_eq!(spread_around(2, 2, 6, near), (2, 3));
        assert_eq!(spread_around(2, 0, 3, near), (1, 2));
        // The instant itself is always in, whatever `near` says there.
        assert_eq!(spread_around(4, 0, 6, near), (1, 5));
    }
}
