//! Phases III–IV in a stream: strapdown integration between zero-velocity
//! instants, the bounded equivalent of the batch's whole-recording ESKF +
//! RTS smoother ([`eskf`](crate::strides::eskf)).
//!
//! - Attitude: `q_k = q_{k−1} ⊗ exp(½ (ω_{k−1} + ω_k) Δt)`, the specific
//!   force `f = q a` rotated to G, gravity removed, velocity by the
//!   trapezoid (as the ESKF's nominal state).
//! - Stances: between consecutive mid-swing peaks of ω_x lies one stance.
//!   With the stance detector's statistics ([`stance`]: windowed RMS rate,
//!   acceleration deviation) it is the run from the first to the last still
//!   sample there; without one (running), the least-rotating sample and its
//!   neighbours within `stance_spread` of its rate — the batch's two rules,
//!   applied per cycle instead of by `find_peaks` over the recording. The
//!   mid-stance instant is the middle of the run, as in the batch.
//! - At each mid-stance instant b the velocity must be zero, or rather
//!   the sensor's roll about its ground pivot, as the batch's stance
//!   update expects (added by [`read_swing`]); where a stance is a still
//!   run, at every still sample of it. The stride's velocities across
//!   the swing, between the pins a′ (the previous stance's last still
//!   sample, or its instant) and b′, are de-drifted,
//!   `v_c(k) = v(k) − v(a′) − s(k)·(v(b′) − v(a′))` with `s` the share of
//!   the error variance accumulated by k (Foxlin 2005; the batch's
//!   [`zupt`](crate::strides::zupt) de-drifts linearly over the
//!   recording), positions are the trapezoid of `v_c`, and the stride is
//!   read as the batch reads it ([`readout`]): length `‖(p_b − p_a)_xy‖`,
//!   height the highest point above `p_a`, speeds along the stride's
//!   horizontal direction. The velocity error found at b is removed from
//!   the samples after b, and the tilt is re-levelled from the mean specific
//!   force over the quasi-static samples of the stance (which must read
//!   +g ẑ), keeping the heading.
//! - A stance with no quasi-static run long enough to re-level from (a
//!   jog's) corrects the tilt from its zero velocity instead, as the
//!   batch's filter does at every stance — but only where the gyroscope
//!   bias was read from a measured rest of several samples (a calibration
//!   from the gait, or a saved one, has no measured bias variance to weigh
//!   the tilt by: no update then): the velocity left at b′ is the
//!   gravity the tilt leaked since a′, and a closed-form two-state update
//!   ([`stance_tilt`]) gives the tilt, its variance for the next swing's
//!   prior, and the clipped readings' lost rotation with it.
//!
//! [`stance`]: crate::stance
//! [`readout`]: crate::strides::readout

use crate::sensor::STANDARD_GRAVITY_M_S2;
use crate::stance::{one_stance, spread_around, stance_velocity_var, StanceSettings};
use crate::strides::integration::StrideMotion;
use crate::strides::clip_restore::{ClipRuns, Level};
use crate::strides::declip::Plateau;
use crate::strides::readout::{clamped_pins, horizontal_var, pinned_var, read_swing, TiltPrior};
use crate::strides::stance_tilt::{stance_tilt, ClipTilt, TiltUpdate};

use crate::dsp::ring::Ring;
use crate::math32::{add, cross, f32_above, norm, scale, sub, Q, V3};
use super::settings::StreamSettings;
use super::slot::{Slot, STANCE_ACC, STILL_ACC, V_LSB_M_S};

/// What one strapdown step gives the history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub v: V3,
    /// Gravity-free global acceleration, m/s².
    pub lin: V3,
    /// Velocity-error variance accumulated since the last instant, m²/s².
    pub var_m2_s2: f32,
    /// The angular rate's horizontal part in G, rad/s (the pivot roll,
    /// [`pivot_velocity_xy`](crate::stance::pivot_velocity_xy)).
    pub rate_g_rad_s: [f32; 2],
}

/// A stance `[start, end)` and its instant, aligned samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceRun {
    pub start: u64,
    pub end: u64,
    pub instant: u64,
    /// A run of still samples (not the least-rotating rule's).
    pub still: bool,
}

/// One swing between two mid-stance instants, read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingMotion {
    /// The gap between the stances, `[previous end, next start)`.
    pub gap: (u64, u64),
    /// The mid-stance instants it was read between.
    pub instants: (u64, u64),
    pub motion: StrideMotion,
    pub length_m: f64,
    /// The direction of its horizontal displacement in the strapdown
    /// frame, rad from +X counter-clockwise; NaN under
    /// [`MIN_HEADING_LENGTH_M`](crate::strides::readout::MIN_HEADING_LENGTH_M) (turning on the spot), as the batch's
    /// readout.
    pub heading_rad: f32,
}

#[derive(Debug, Clone)]
pub struct Strapdown {
    stance: StanceSettings,
    /// `stance.still_gyro_rad_s` and `stance.stance_gyro_rad_s` as the
    /// history's windowed rates under them ([`Slot::rate_end`] of the `f32`
    /// that compare exactly as the `f64` do, [`f32_above`]).
    still_gyro_max: u16,
    stance_gyro_max: u16,
    dt: f32,
    /// [`read_swing`]'s pivot height, m.
    pivot_height_m: f32,
    q: Q,
    v: V3,
    prev_lin: V3,
    prev_gyr: V3,
    prev_acc: V3,
    /// σ_a² Δt and κ Δt.
    white_var: f32,
    kappa_dt: f32,
    var: f32,
    started: bool,
    /// Σ f over the quasi-static samples since the last instant, and count.
    tilt_sum: V3,
    tilt_n: u32,
    interval_start: u64,
    previous: Option<StanceRun>,
    /// Start of the current run of still samples.
    still_since: Option<u64>,
    /// A standstill closed the stance; no other until the next peak.
    parked: bool,
    standstill: u64,
    min_level: u32,
    max_gap: u64,
    /// `stance.still_exclusion_s` in samples (the batch's truncation).
    still_exclusion: u64,
    /// The aligned sample of the last step.
    now: u64,
    /// The latest re-levelling with the clipped gyroscope readings before
    /// it: where a swing lost rotation, and the tilt its next stance found.
    level: Option<Level>,
    /// The latest clipped runs, each swing's, and those since the last
    /// re-levelling ([`ClipRuns`]; runs from the plateaus,
    /// [`RunningPlateau`](crate::strides::declip::RunningPlateau)).
    runs: ClipRuns,
    /// [`MIN_LEVEL_CLIPPED_S`] in samples.
    min_level_clipped: u32,
    /// The latest two re-levellings (or the start): the aligned sample and
    /// the tilt's variance there, rad² (where the tilt was last known, and
    /// how well).
    levelled_at: [(u64, f32); 2],
    /// The initial tilt's σ (rad) and σ_ω (rad/√s), as the batch's filter;
    /// the stance sigmas' floor σ_0 (m/s).
    tilt0_rad: f32,
    gyro_noise_rad_s: f32,
    velocity_floor_m_s: f32,
    /// The gyroscope bias's error variance, (rad/s)²: the rest's mean rate
    /// over its duration T, `σ_ω² / T`.
    bias_var: f32,
}

/// A still run this long closes the stance without waiting for the next
/// swing (the last stride before stopping is emitted then), s: longer
/// than a slow walk's foot-flat (≈ 0.5 s).
pub const STANDSTILL_S: f64 = 0.5;
/// Shortest quasi-static run to re-level from, s: a walking foot-flat
/// (0.2–0.4 s), where the mean specific force is gravity. The shorter
/// quasi-static runs of jogging are the roll-over, when the foot still
/// accelerates; re-levelling from them tilts the attitude (on PyShoe, runs
/// from 0.02 s: stride length Δ to the batch median 2.3 cm, p95 11.5 cm;
/// from 0.15 s: 1.7 cm, 8.7 cm; gaitmap's walking needs the re-levelling,
/// 1.0 s: 2.7 cm median there).
const MIN_LEVEL_S: f64 = 0.15;
/// … after a swing with clipped gyroscope readings, s, when the tilt it
/// finds is within what they can have lost (`strides::clip_restore`): the
/// clip's tilt (≈ 0.1 rad on PyShoe 2017-12-15) outweighs a short run's
/// roll-over error. Set once, looking at the three PyShoe VICON days
/// (2017-11-22 and 2017-12-15 better, 2017-11-27 a little worse:
/// docs/streaming.md); judged on the clamped-gyroscope test
/// (`tests/stream_clipping.rs`), data it was not chosen on.
const MIN_LEVEL_CLIPPED_S: f64 = 0.05;

impl Strapdown {
    /// `rest_samples`: the still samples the gyroscope bias was read from.
    pub fn new(settings: &StreamSettings, fs: f64, q0: Q, rest_samples: u64) -> Self {
        let dt = 1.0 / fs;
        let rest_s = (rest_samples.max(1) as f64 * dt) as f32;
        Strapdown {
            stance: settings.stance,
            still_gyro_max: Slot::rate_end(f32_above(settings.stance.still_gyro_rad_s)),
            stance_gyro_max: Slot::rate_end(f32_above(settings.stance.stance_gyro_rad_s)),
            dt: dt as f32,
            pivot_height_m: settings.pivot_height_m as f32,
            prev_acc: [0.0; 3],
            white_var: (settings.acc_noise_m_s2 * settings.acc_noise_m_s2 * dt) as f32,
            kappa_dt: (settings.acc_interpolation_error * dt) as f32,
            var: 0.0,
            q: q0,
            v: [0.0; 3],
            prev_lin: [0.0; 3],
            prev_gyr: [0.0; 3],
            started: false,
            tilt_sum: [0.0; 3],
            tilt_n: 0,
            interval_start: 0,
            previous: None,
            still_since: None,
            parked: false,
            standstill: (STANDSTILL_S * fs) as u64,
            min_level: ((MIN_LEVEL_S * fs) as u32).max(1),
            max_gap: (settings.stance.min_swing_s * fs) as u64,
            still_exclusion: (settings.stance.still_exclusion_s * fs) as u64,
            now: 0,
            min_level_clipped: ((MIN_LEVEL_CLIPPED_S * fs) as u32).max(1),
            runs: ClipRuns::default(),
            level: None,
            levelled_at: [(0, (settings.initial_tilt_rad * settings.initial_tilt_rad) as f32); 2],
            tilt0_rad: settings.initial_tilt_rad as f32,
            gyro_noise_rad_s: settings.gyro_noise_rad_s as f32,
            velocity_floor_m_s: settings.stance.velocity_floor_m_s as f32,
            bias_var: (settings.gyro_noise_rad_s * settings.gyro_noise_rad_s) as f32 / rest_s,
        }
    }

    /// One aligned sample. `quasi_static` marks samples used for
    /// re-levelling.
    ///
    /// While the foot stands still past [`STANDSTILL_S`] (parked), every
    /// still sample is a zero-velocity instant of its own: the velocity and
    /// its error variance are zeroed and the tilt re-levelled every
    /// 0.75 s — the batch's ZUPT at every still sample, which a
    /// long pause needs (0.4 m/s² of tilt residual over a 4 s pause is
    /// 1.6 m/s).
    pub fn step(&mut self, j: u64, acc: V3, gyr: V3, quasi_static: bool, still: bool) -> Step {
        self.now = j;
        if self.started {
            let w = scale(add(gyr, self.prev_gyr), 0.5 * self.dt);
            self.q = self.q.product(Q::small_unnormalized(w)).normalized();
        }
        let f = self.q.rotate(acc);
        let w_g = self.q.rotate(gyr);
        let lin = sub(f, [0.0, 0.0, STANDARD_GRAVITY_M_S2 as f32]);
        if self.started {
            self.v = add(self.v, scale(add(lin, self.prev_lin), 0.5 * self.dt));
            // The batch's Q_v per step: white error plus the trapezoid's
            // interpolation error across an acceleration jump (eskf.rs).
            let jump = self.kappa_dt * norm(sub(acc, self.prev_acc));
            self.var += self.white_var + jump * jump;
        }
        self.started = true;
        self.prev_lin = lin;
        self.prev_gyr = gyr;
        self.prev_acc = acc;
        if quasi_static {
            self.tilt_sum = add(self.tilt_sum, f);
            self.tilt_n += 1;
            if self.parked && still && self.tilt_n >= 5 * self.min_level {
                self.relevel();
                self.tilt_sum = [0.0; 3];
                self.tilt_n = 0;
            }
        } else if self.tilt_n > 0 {
            // The quasi-static run just ended: re-level now, before the swing.
            if self.tilt_n >= self.min_level {
                self.relevel();
            } else if self.runs.lost_since_rad() > 0.0 && self.tilt_n >= self.min_level_clipped {
                // A shorter run after clipped readings, for a tilt they can
                // have lost.
                if self.level_rotation().is_some_and(|t| norm(t) <= self.runs.lost_since_rad()) {
                    self.relevel();
                }
            }
            self.tilt_sum = [0.0; 3];
            self.tilt_n = 0;
        }
        if self.parked && still {
            self.v = [0.0; 3];
            self.var = 0.0;
        }
        Step {
            v: self.v,
            lin,
            var_m2_s2: self.var,
            rate_g_rad_s: [w_g[0], w_g[1]],
        }
    }

    /// The stance in `(interval_start, end)` by the two rules (module doc).
    /// Still runs closer than `max_gap` samples are one stance (the
    /// batch's `min_swing_s`); a longer gap is a swing, and the next run
    /// is returned by the next call (from its `end`). The least-rotating
    /// rule applies only where the interval has no still sample at all.
    fn find_stance<const N: usize>(
        &self,
        ring: &Ring<Slot, N>,
        from: u64,
        end: u64,
        any_still: bool,
    ) -> Option<StanceRun> {
        let s = &self.stance;
        let from = from.max(ring.oldest());
        let (still_max, stance_max) = (self.still_gyro_max, self.stance_gyro_max);
        let still = |x: &Slot| x.gyro_rate() < still_max && x.flags() & STILL_ACC != 0;
        let slot = |k: u64| ring.get(k).copied();
        if let Some(first) = self.first_still(ring, from, end) {
            let mut last = first;
            let mut k = first + 1;
            while k < end && one_stance(last, k, self.max_gap) {
                if slot(k).is_some_and(|x| still(&x)) {
                    last = k;
                }
                k += 1;
            }
            return Some(run(first, last + 1, true));
        }
        if any_still {
            return None;
        }
        let m = least_rotating(ring, from, end, stance_max)?;
        // The batch's still exclusion (`crate::stance`): a least-rotating
        // instant within `still_exclusion_s` of a still sample is the
        // swing next to that stance, the foot moving, and no stance. The
        // still sample before the interval is the previous stance's last
        // (a still run's end); after it, the still samples the history
        // holds (the stance is closed once it holds `still_exclusion_s`
        // after `m`: [`close_due`](Self::close_due)). PyShoe
        // 2017-11-22-11-52-02 at 15.1 s: a standstill closed the stance
        // at 14.7 s and the last step's push-off (windowed rate 2.0
        // rad/s, 0.4 s after the still run) was read as a mid-stance, the
        // stride 59 cm short of VICON. After: PyShoe 2017-11-22-11-37-47
        // at 6.7 and 8.1 s, a slow shuffle's swing whose rate reverses
        // (0.9–1.2 rad/s) 0.3–0.45 s before the next still run: read as
        // stances, strides 0.6–1.0 m short of the batch and VICON.
        let last_still = self.previous.and_then(|p| p.last_still());
        if last_still.is_some_and(|l| m.abs_diff(l) <= self.still_exclusion) {
            return None;
        }
        if self.first_still(ring, m + 1, m + self.still_exclusion + 1).is_some() {
            return None;
        }
        let limit = ring.get(m)?.gyro_rad_s() * s.stance_spread as f32;
        let near = |k: u64| {
            slot(k).is_some_and(|x| x.gyro_rad_s() <= limit && x.flags() & STANCE_ACC != 0)
        };
        let (lo, hi) = spread_around(m, from, end, near);
        Some(run(lo, hi + 1, false))
    }

    /// The first still sample of `[from, end)` the history holds (the
    /// held part read slot after slot, [`Ring::try_each`]).
    #[inline(never)]
    fn first_still<const N: usize>(&self, ring: &Ring<Slot, N>, from: u64, end: u64) -> Option<u64> {
        let still_max = self.still_gyro_max;
        let (lo, hi) = (from.max(ring.oldest()), end.min(ring.next_index()));
        if lo >= hi {
            return None;
        }
        let mut found = None;
        // `try_each` stops where the closure gives `None`: at the first.
        let _ = ring.try_each(lo, hi - 1, |k, x| {
            let still = x.gyro_rate() < still_max && x.flags() & STILL_ACC != 0;
            if still {
                found = Some(k);
            }
            (!still).then_some(())
        });
        found
    }

    /// The aligned sample from which the stance before the mid-swing peak
    /// `peak` can be closed: once the history holds `still_exclusion_s`
    /// after its least-rotating instant (the still exclusion's look
    /// forward, `find_stance`); at once when the
    /// interval has a still sample (a still run is the stance) or no
    /// candidate.
    pub fn close_due<const N: usize>(&self, ring: &Ring<Slot, N>, peak: u64) -> u64 {
        let from = (self.interval_start + 1).max(ring.oldest());
        if self.first_still(ring, from, peak).is_some() {
            return 0;
        }
        least_rotating(ring, from, peak, self.stance_gyro_max).map_or(0, |m| m + self.still_exclusion)
    }

    /// A mid-swing peak was confirmed at `peak` (the newest aligned sample
    /// is `now`): the stance before it closes. Returns the swing that ends
    /// there, if there was a stance before.
    pub fn close_stance<const N: usize>(
        &mut self,
        ring: &mut Ring<Slot, N>,
        peak: u64,
        now: u64,
        parked: bool,
    ) -> [Option<SwingMotion>; 3] {
        let mut out = [None; 3];
        let mut from = self.interval_start + 1;
        let mut any_still = false;
        for slot in &mut out {
            let mut update = None;
            let Some(stance) = self.find_stance(ring, from, peak, any_still) else {
                break;
            };
            any_still = true;
            from = stance.end;
            *slot = self.previous.and_then(|a| {
                let pins = (a.last_still().unwrap_or(a.instant), stance.first_still().unwrap_or(stance.instant));
                let (dt, h) = (self.dt, self.pivot_height_m);
                let tilt = self.tilt_prior(pins);
                update = self.stance_update(ring, (a.instant, stance.instant), pins, &tilt);
                self.restore_clipped(ring, (a.instant, stance.instant), pins, peak, now, &tilt);
                let read = read_swing(Slot::swings(ring), a.instant, stance.instant, pins, dt, h, tilt);
                read.map(|(motion, length_m, heading_rad)| SwingMotion {
                    gap: (a.end, stance.start),
                    instants: (a.instant, stance.instant),
                    motion,
                    length_m,
                    heading_rad,
                })
            });
            self.previous = Some(stance);
            let g = STANDARD_GRAVITY_M_S2 as f32;
            let leak_m_s2 = update.map_or([0.0; 3], |(u, _)| scale(cross(u.error_rad, [0.0, 0.0, 1.0]), g));
            self.zero_velocity_at(ring, stance.instant, now, leak_m_s2);
            if let Some((u, pin)) = update {
                self.correct_tilt(u, pin);
            }
        }
        self.interval_start = peak;
        self.parked = parked;
        out
    }

    /// The tilt error of the swing between the pins `(a′, b′)`: as known
    /// at the latest re-levelling before b′, walking with σ_ω since then.
    pub fn tilt_prior(&self, pins: (u64, u64)) -> TiltPrior {
        let [older, latest] = self.levelled_at;
        let (at, var) = if latest.0 <= pins.1 { latest } else { older };
        let since_s = pins.0.saturating_sub(at) as u32 as f32 * self.dt;
        let s = self.gyro_noise_rad_s;
        let var0 = var + s * s * since_s + self.bias_var * since_s * since_s;
        TiltPrior::new(libm::sqrtf(var0), s, libm::sqrtf(self.bias_var))
    }

    /// What the zero velocity at the closing pin b′ of the swing between
    /// the instants `(a, b)` tells of the tilt ([`stance_tilt`]), with b′:
    /// none where the stance re-levelled from its accelerometer after b′
    /// (which measured the tilt itself). The prior is the tilt as last
    /// known ([`tilt_prior`](Self::tilt_prior)) and, for a swing with a
    /// run at the full scale ([`ClipRuns::within`]), the rotation its runs
    /// can have lost from its first one on (a natural peak's plateau, not
    /// at the full scale, lost nothing). Every stance, clipped or not: the
    /// unclipped jogs' tilt drifts too (the batch corrects it at every
    /// stance). Measured (`tests/stream_clipping.rs`, `tests/stream_agreement.rs`,
    /// before → after): clamped at ±8.7 / ±7 / ±5.2 rad/s 31 / 25 / 19 → 31
    /// / 29 / 19 of 31 trials within 2 %, pooled |Δ| 0.2 / 1.4 / 3.2 → 0.2 /
    /// 1.0 / 2.8 %; unclipped, against the batch, PyShoe |Δ length| median
    /// 0.99 → 0.96 cm, p95 5.57 → 5.19 cm, the simulator's p95 0.25 →
    /// 0.21 cm; against VICON the stream's RMSE / bias per day 2017-11-27
    /// 3.7 / −1.7 → 3.5 / −1.4 cm (strides with clipped readings) and 3.5 /
    /// −1.3 → 3.3 / −1.0 (without), 2017-12-15 4.4 / −0.1 → 4.4 / −0.0 and
    /// 3.1 / −1.1 → 3.0 / −1.0, 2017-11-22 (walking: it re-levels)
    /// unchanged. Only on swings with clipped runs: 31 / 28 / 20, the
    /// unclipped stream unchanged, but at ±8.7 rad/s a pooled |Δ| of
    /// 0.33 % against 0.27 % without the restoration (the test's rule).
    fn stance_update<const N: usize>(
        &self,
        ring: &Ring<Slot, N>,
        (a, b): (u64, u64),
        pins: (u64, u64),
        tilt: &TiltPrior,
    ) -> Option<(TiltUpdate, u64)> {
        // Without a measured rest (a calibration from the gait or a saved
        // one: `bias_var` from a single sample) the prior's bias term is no
        // measurement, and the update would weigh the tilt by it: none
        // (tests/stream_no_rest.rs, 2017-12-15: +3.6 % of the batch's
        // distance with it, over the test's 2 %).
        let s = self.gyro_noise_rad_s;
        let rest_measured = self.bias_var * self.dt < 0.5 * s * s;
        if !rest_measured || self.levelled_at[1].0 > pins.1 || b < a {
            return None;
        }
        // The pins as the readout clamps them.
        let (pa, pb) = clamped_pins(a, b, pins);
        let runs = self.runs.within(pa, pb);
        let (sa, sb) = (ring.get(pa)?, ring.get(pb)?);
        let z = sub(sb.swing_sample().v_m_s, sa.swing_sample().v_m_s);
        let dt = self.dt;
        let clip = if runs.full {
            let lever_s = pb.saturating_sub(runs.first) as u32 as f32 * dt;
            ClipTilt { var_rad2: runs.tilt_var_rad2, lever_s }
        } else {
            ClipTilt::default()
        };
        // The sensor's lever arm from the stance pivot (once per stance:
        // no field for it, whose bytes cost the per-sample path on the MCU).
        let (floor, r) = (self.velocity_floor_m_s, self.stance.lever_arm_m as f32);
        let pin_var_m2_s2 = |x: &Slot| stance_velocity_var(floor, r, x.gyro_rad_s());
        let big_t_s = (pb - pa) as u32 as f32 * dt;
        // The random walk from a′ to b′ as the readout takes it.
        let (walk_var_m2_s2, _) = pinned_var(&Slot::swings(ring), (pa, pb), dt, tilt);
        let pins_var_m2_s2 = pin_var_m2_s2(sa) + pin_var_m2_s2(sb);
        Some((stance_tilt(z, tilt, big_t_s, walk_var_m2_s2, clip, pins_var_m2_s2), pb))
    }

    /// Corrects the attitude by the tilt error `u` found at the pin `pin`
    /// (the velocity its gravity leaked after the stance's instant is
    /// removed with its zero velocity, [`zero_velocity_at`](Self::zero_velocity_at)).
    /// The tilt is then known at `pin` with the update's variance.
    fn correct_tilt(&mut self, u: TiltUpdate, pin: u64) {
        self.q = Q::small(scale(u.error_rad, -1.0)).product(self.q).normalized();
        self.levelled_at = [self.levelled_at[1], (pin, u.var_rad2)];
    }

    /// The tilt's variance after a re-levelling from `n` quasi-static
    /// samples, rad²: what pinning their velocity at the stance sigmas'
    /// floor σ_0 tells of it (the batch's filter reads the tilt from the
    /// gravity it leaks into a still foot's velocity, `g δθ t`: a line
    /// fitted to n samples over T = n Δt has a slope σ of `σ_0 √12 / (T
    /// √n)`).
    fn levelled_var(&self, n: u32) -> f32 {
        let g = STANDARD_GRAVITY_M_S2 as f32;
        let t = n as f32 * self.dt;
        let sigma = self.velocity_floor_m_s * libm::sqrtf(12.0 / n.max(1) as f32) / (g * t);
        sigma * sigma
    }

    /// The clipped readings of the swing between the pins `(a′, b′)`
    /// restored on the history, once, before it is read, the newest sample
    /// `now` and the live velocity with it ([`ClipRamp`](crate::strides::clip_restore::ClipRamp): a share of the
    /// residual at b′ removed as a ramp from the first clipped reading).
    fn restore_clipped<const N: usize>(
        &mut self,
        ring: &mut Ring<Slot, N>,
        instants: (u64, u64),
        pins: (u64, u64),
        peak: u64,
        now: u64,
        tilt: &TiltPrior,
    ) {
        let theta = self.level.map_or([0.0; 3], |l| l.theta);
        let ramp = self.level.and_then(|l| l.ramp(pins.0, pins.1, peak));
        let Some(ramp) = ramp.or_else(|| self.runs.at_full_scale(pins.0, pins.1, theta)) else {
            return;
        };
        let f = ramp.first.max(pins.0);
        let v = |k: u64| ring.get(k).map(|x| x.swing_sample().v_m_s);
        if let (Some(va), Some(vf), Some(vb)) = (v(pins.0), v(f), v(pins.1)) {
            let t = pins.1.saturating_sub(f) as u32 as f32 * self.dt;
            // The horizontal error variance the readout shares the rest by.
            let (a, b) = instants;
            let readout_var = horizontal_var(Slot::swings(ring), a, b, pins, self.dt, tilt);
            let amplitude = ramp.amplitude(va, vf, vb, t, readout_var);
            if amplitude == [0.0; 3] {
                // No re-levelling yet (θ = 0, so σ = 0) or nothing to share.
                return;
            }
            Slot::remove_ramp(ring, f, pins.1, now, amplitude);
            self.v = sub(self.v, amplitude);
        }
    }

    /// A plateau of clipped readings of gyroscope axis `axis` (aligned
    /// sample indices), its excess bounded by its flanks' tangents.
    pub fn note_clipped(&mut self, axis: usize, p: Plateau) {
        self.runs.note(p.start, p.len, p.level, p.bound, axis, p.negative, self.dt);
    }

    /// Removes the velocity error found at `b` from the samples after it
    /// up to the newest, `now`, and from the live state, with the
    /// horizontal velocity a tilt error leaks at `leak_m_s2` (`g δθ̂ × ẑ`
    /// of the stance's tilt update) after b: the ramp `leak_m_s2 (t − t_b)`.
    /// The ramp is summed in integer steps of 2⁻¹⁶ of the history's
    /// quantum (a few instructions per history sample, once per stance).
    fn zero_velocity_at<const N: usize>(&mut self, ring: &mut Ring<Slot, N>, b: u64, now: u64, leak_m_s2: V3) {
        let since_s = now.saturating_sub(b) as u32 as f32 * self.dt;
        // A ramp past the history's ±32 m/s is no tilt's: none. The sums
        // below take one step per held slot, `now − b + 1` of them, each
        // at most `‖leak_m_s2‖ Δt` in 2⁻¹⁶ of the quantum: under 30 m/s
        // (1.97·10⁹ of them) over those steps, `rx` and `ry` stay inside
        // i32 (a NaN or infinite leak fails the test: none).
        let held_s = (now.saturating_sub(b) + 1) as u32 as f32 * self.dt;
        let leak_m_s2 = if norm(leak_m_s2) * held_s < 30.0 { leak_m_s2 } else { [0.0; 3] };
        let step = |a: f32| (a * self.dt * (65536.0 / V_LSB_M_S)) as i32;
        let (sx, sy) = (step(leak_m_s2[0]), step(leak_m_s2[1]));
        if let Some((vb, var_b)) = ring.get(b).map(|x| (x.v_mm_s, x.var_m2_s2)) {
            // From half a quantum: the steps round, not floor. b is held
            // (just read), so the held run starts at b: the k-th slot
            // visited is b + k, as the ramp needs.
            let (mut rx, mut ry) = (1i32 << 15, 1i32 << 15);
            ring.each_held_mut(b, now, |x| {
                let d = [vb[0].saturating_add((rx >> 16) as i16), vb[1].saturating_add((ry >> 16) as i16), vb[2]];
                x.sub_velocity_mm(d);
                x.var_m2_s2 -= var_b;
                rx += sx;
                ry += sy;
            });
            let err = vb.map(|x| f32::from(x) * V_LSB_M_S);
            self.v = sub(self.v, add(err, scale(leak_m_s2, since_s)));
            self.var -= var_b;
        }
    }

    /// Turns the attitude so the mean specific force of the quasi-static
    /// run reads +g ẑ (shortest arc, heading kept).
    fn relevel(&mut self) {
        if let Some(theta) = self.level_rotation() {
            self.q = Q::small(theta).product(self.q).normalized();
            self.levelled_at = [self.levelled_at[1], (self.now, self.levelled_var(self.tilt_n))];
            self.level = Some(Level {
                at: self.now,
                theta,
                clips: self.runs.take_since(),
            });
        }
    }

    /// The rotation (global frame) that turns the quasi-static run's mean
    /// specific force to +g ẑ (shortest arc: none about the vertical).
    fn level_rotation(&self) -> Option<V3> {
        let f = scale(self.tilt_sum, 1.0 / self.tilt_n as f32);
        let n = norm(f);
        if n > 0.0 {
            let axis = cross(scale(f, 1.0 / n), [0.0, 0.0, 1.0]);
            let s = norm(axis);
            let angle = libm::atan2f(s, f[2] / n);
            if s > 1e-9 {
                return Some(scale(axis, angle / s));
            }
        }
        None
    }

    /// A new calibration changed the sensor frame (at the end of a still
    /// run): restart the attitude from the rest's tilt with the foot still.
    /// The history's velocities over the still run `from..` are zeroed too
    /// (they were integrated in the old frame).
    pub fn restart<const N: usize>(&mut self, q0: Q, ring: &mut Ring<Slot, N>, from: u64, rest_samples: u64) {
        let rest_s = rest_samples.max(1) as u32 as f32 * self.dt;
        self.bias_var = self.gyro_noise_rad_s * self.gyro_noise_rad_s / rest_s;
        for k in from.max(ring.oldest())..ring.next_index() {
            if let Some(x) = ring.get_mut(k) {
                x.v_mm_s = [0; 3];
                x.var_m2_s2 = 0.0;
            }
        }
        self.var = 0.0;
        self.q = q0;
        self.levelled_at = [(self.now, self.tilt0_rad * self.tilt0_rad); 2];
        self.v = [0.0; 3];
        self.started = false;
        self.tilt_sum = [0.0; 3];
        self.tilt_n = 0;
    }

    /// Tracks still samples; true when a standstill should close the
    /// stance now ([`STANDSTILL_S`]).
    pub fn standstill(&mut self, j: u64, still: bool) -> bool {
        if !still {
            self.still_since = None;
            return false;
        }
        let since = *self.still_since.get_or_insert(j);
        if !self.parked && j - since >= self.standstill {
            self.parked = true;
            return true;
        }
        false
    }

    /// At the end of input: the stance after the last peak.
    pub fn close_last<const N: usize>(
        &mut self,
        ring: &mut Ring<Slot, N>,
        end: u64,
    ) -> [Option<SwingMotion>; 3] {
        if self.parked {
            return [None; 3];
        }
        let now = end.saturating_sub(1);
        self.close_stance(ring, end, now, false)
    }
}

impl StanceRun {
    /// The last sample of a still run: where its zero velocity ends.
    fn last_still(&self) -> Option<u64> {
        self.still.then(|| self.end.saturating_sub(1))
    }
    /// The first sample of a still run.
    fn first_still(&self) -> Option<u64> {
        self.still.then_some(self.start)
    }
}

/// The least-rotating sample of `[from, end)` whose window is level and
/// still (the batch's mid-stance candidate, `crate::stance`), the windowed
/// rate under `stance_max`; the earliest of equals.
#[inline(never)]
fn least_rotating<const N: usize>(ring: &Ring<Slot, N>, from: u64, end: u64, stance_max: u16) -> Option<u64> {
    let ok = |x: &Slot| x.gyro_rate() < stance_max && x.flags() & STANCE_ACC != 0;
    (from..end)
        .filter(|&k| ring.get(k).is_some_and(ok))
        .min_by(|&a, &b| {
            let g = |k: u64| ring.get(k).map_or(u16::MAX, |x| x.gyro_rate());
            g(a).cmp(&g(b))
        })
}

fn run(start: u64, end: u64, still: bool) -> StanceRun {
    StanceRun {
        start,
        end,
        still,
        instant: (start + end) / 2,
    }
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::SensorFrameSettings;

    /// The swings read from a history at 400 Hz: a still run [0, 200)
    /// closed by a standstill at 201, a push-off dip of the windowed rate
    /// to 2 rad/s (level and still by the acceleration) at `dip`, a
    /// mid-swing peak at `dip + 90`, a still run of 200 samples from
    /// `dip + after` closed at its end; the mid-stance instants of the
    /// swings read, and when the peak's stance was due
    /// ([`Strapdown::close_due`]).
    fn instants_with_dip_at(dip: u64, after: u64) -> ([Option<(u64, u64)>; 3], u64) {
        let settings = StreamSettings::new(SensorFrameSettings::SIANA);
        let mut s = Strapdown::new(&settings, 400.0, Q::IDENTITY, 400);
        let mut ring: Ring<Slot, 1080> = Ring::new(Slot::default());
        let end = dip + after + 200;
        for k in 0..end {
            let still = k < 200 || k >= dip + after;
            let gyro_rms = match k {
                _ if still => Slot::pack(0.05, STILL_ACC | STANCE_ACC),
                _ if k.abs_diff(dip) <= 3 => Slot::pack(2.0 + 0.1 * k.abs_diff(dip) as f32, STANCE_ACC),
                _ => Slot::pack(5.0, 0),
            };
            ring.push(Slot { gyro_rms, ..Slot::default() });
        }
        let mut out = [None; 3];
        let mut n = 0;
        let mut due = 0;
        for (close, now, parked) in [(201, 201, true), (dip + 90, dip + 100, false), (end, end - 1, true)] {
            if close == dip + 90 {
                due = s.close_due(&ring, close);
            }
            for w in s.close_stance(&mut ring, close, now, parked).into_iter().flatten() {
                out[n] = Some(w.instants);
                n += 1;
            }
        }
        (out, due)
    }

    #[test]
    fn a_push_off_next_to_a_still_run_is_no_stance() {
        // Within `still_exclusion_s` (0.5 s: 200 samples) of the still
        // run's last sample (200): the batch skips it; one swing from
        // still run to still run.
        let (near, _) = instants_with_dip_at(300, 140);
        assert_eq!(near, [Some((100, 540)), None, None]);
        // Beyond it both ways, the least-rotating rule's stance, as the
        // batch's, due once the history holds the exclusion after it.
        let (far, due) = instants_with_dip_at(500, 240);
        assert_eq!(far[0], Some((100, 500)));
        assert_eq!(far[1], Some((500, 840)));
        assert_eq!(due, 700);
        // Within it of the next still run's first sample (140 samples
        // after the dip): the batch's look forward skips it too.
        let (before, due) = instants_with_dip_at(500, 140);
        assert_eq!(before, [Some((100, 740)), None, None]);
        assert_eq!(due, 700);
    }
}
