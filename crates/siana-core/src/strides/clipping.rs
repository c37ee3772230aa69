//! Gyroscope clipping restored by physics: which readings sat at the full
//! scale, and the error model the Kalman trajectory
//! ([`eskf`](crate::strides::eskf)) gives them.
//!
//! A clipped axis reads its full scale while the foot turns faster: the
//! true rate is the reading plus an unknown excess `e ≥ 0` (of the
//! reading's sign). Integrated, the orientation misses `e Δt` of rotation
//! about that axis per clipped sample, an attitude error made in the
//! swing that gravity, wrongly removed, turns into a velocity error for the
//! rest of it. Both are observed at the next stance: the accelerometer of a
//! foot standing still again reads gravity alone, so the tilt the filter
//! carries into the stance makes the velocity drift there (`δv' = −[f]× δθ`),
//! and the stance's zero-velocity update sees the velocity error the swing
//! built. What the filter lacks is the knowledge of *where* that error was
//! made: with the gyroscope's white noise alone (σ_ω = 0.002 rad/s/√Hz, a
//! few milliradians over a swing) it explains a large tilt at the stance
//! mostly by accelerometer noise spread over the whole swing. So each
//! clipped sample adds the missing rotation's variance to the attitude's
//! process noise, along the clipped axis as the filter sees it in the
//! global frame (`R̂ u`, with `u` the raw axis in the trajectory's frame):
//!
//! ```text
//! Q_θ += (2m − 1) (σ_e Δt)² (R̂ u)(R̂ u)ᵀ      at the m-th clipped sample of a run
//! ```
//!
//! so that after a run of m samples the added variance is `(m σ_e Δt)²`, the
//! variance of an excess of standard deviation σ_e held over the run
//! (the excess of a clipped peak is one smooth bump, not white noise; in
//! the code σ_e varies over the run, `excess_variance`: the increments
//! `(S_j)² − (S_{j−1})²` with `S_j = Σ_{i≤j} σ_i`). The
//! RTS smoother then puts the tilt found at the stance, and the velocity
//! error it caused, at the clipped samples — the swing's missing pitch and
//! roll come back from the accelerometer at the next stance and the
//! missing velocity from its zero velocity, with no model of the peak's
//! shape. Two passes ([`ClipSettings::passes`]; the missing rotation can be
//! tenths of a radian, past one linearisation): the second starts from
//! the rates the first restored ([`GyroClipping::restore`]). The passes
//! before the last run only over the stretches around the clipped readings
//! ([`GyroClipping::stretches`]: from the stance before to the stance after,
//! plus the smoother's lookahead), each started from the last pass's filter
//! as it reaches the stretch (`eskf::driver::estimate_each_restoring`): a stance
//! pins velocity and tilt, so a stretch is independent of the rest of the
//! recording to first order, and a recording with a few chance plateaus no
//! longer pays a second whole pass (on the simulated 10-minute run, 4 of
//! them cost 6,400 instructions per sample). The excess has a physical
//! bound b_j at each sample: a swing's rate peak is concave at its top, so
//! its slope only falls across the run, and the true rate stays under the
//! lines of the flanks' slopes through the last free reading before and the
//! first after (`excess_variance`; "The tangents through the free
//! readings" below); it is capped at
//! [`ClipSettings::excess_ratio`] times the full scale (a foot whose swing
//! peaks past a sensor's range rarely reaches twice it). A short plateau
//! entered slowly can then hide little, a long one a lot.
//!
//! The tangents through the free readings ([`ClipSettings::tangent`],
//! issue 17). The free reading next to a run sits below the full scale by
//! its gap, so the tangent through it is lower than a line of the same
//! slope through the full scale, by that gap at every clipped sample (the
//! rule before, [`FlankTangent::FullScale`]: 2–4 times the true excess on
//! the shallow clips, clip2, session 16). But the tangent bounds only a
//! concave top, and a run's own readings can refute that: a concave rate
//! past the free reading rises at most by the step into it, so the first
//! clipped reading, at least the full scale, needs `s_in ≥ gap_in` (and
//! the last `s_out ≥ gap_out`). A run that fails either was entered (or
//! left) faster than its flank's last step — a landing impact's spike, or a
//! peak with a shoulder — and keeps the lines through the full scale; no
//! constant is chosen. Measured on the PyShoe gait trials clamped at ±5.2 /
//! ±7 / ±8.7 rad/s against the unclipped trial (every run of the exact clamp,
//! any length, by a throwaway probe, bound2, session 17; at ±8.7 the
//! truth itself stops at the sensor's own ≈ 9.2 rad/s): the runs that fail the test have a true
//! excess pooled per day of 0.94–1.18 / 0.76–1.26 / 0.35–0.43 of the tight
//! tangents (the tangents through the full scale: 0.74–0.82 / 0.54–0.65 /
//! 0.15–0.24), and exceed them on 66–79 % / 54–77 % / 10–50 % of runs; the
//! runs that pass 0.64–0.67 / 0.50–0.65 / 0.23–0.26, exceeding them on
//! 17–24 % / 16–22 % / 0–8 % of runs (no bound per run: a real top is not
//! exactly concave; `tests/clipping_pyshoe.rs`, the runs as the batch
//! finds them, asserts it pooled per level, day and kind). On the shared
//! data (`cargo xtask strides`, mid-stance strides without VICON holds,
//! RMSE / bias, full scale → this rule): 2017-11-27 jogging 3.37 / −1.26 →
//! 3.29 / −1.18 cm, its strides ≥ 2 m/s 3.39 / −1.05 → 3.33 / −0.85;
//! 2017-12-15 jogging 3.52 / −2.19 → 3.51 / −2.14; 2017-11-22 walking 1.90
//! / −0.13 unchanged; 2017-12-15 walking 3.11 / −0.19 → 3.20 / −0.04 (one
//! stride, 2017-12-15-18-00-40 at 6.35 s, +6.1 → +7.3 cm); the jogging
//! pool 3.39 / −1.39 → 3.32 / −1.31, walking 2.05 / −0.14 → 2.06 / −0.12.
//! Not kept: the tight tangents on every run (the lead's experiment,
//! f8aaf09: jogging 3.1 / −0.9 cm but ±5.2 rad/s 29 of 31, 2017-12-15-18-00-40
//! +9.1 %); only on flanks whose slope falls towards the run (973f163: still
//! 29 of 31); the test above per flank instead of per run (each flank's
//! tangent through its reading where that flank passes: jogging 3.26 /
//! −1.27 cm, every day at least as good, but ±5.2 rad/s 30 of 31,
//! 2017-12-15-18-00-40 +2.7 %: a refuted flank says the top is not concave,
//! so the other flank's tangent is no bound either).
//!
//! The excess inside its bound ([`ClipSettings::prior`], issue 17). All the
//! physics says of the excess is `0 ≤ e_j ≤ b_j` (the true rate is at least
//! the full scale, at most the flanks' tangents), so its prior is uniform
//! on `[0, b_j]`, taken to its first two moments: mean `b_j/2`, SD
//! `σ_j = b_j/√12`. The first pass starts from the mean
//! ([`GyroClipping::start_restoration`]), each run adds the variance of that
//! SD held over the run (above), and every restoration, the total over the
//! passes, is projected on `[0, b_j]` ([`GyroClipping::restore`]). Why:
//! the rule before ([`ExcessPrior::Bound`]) gave each reading zero mean and
//! SD b_j, 3.5 times the uniform's, not held under b_j; split by where the
//! clipped run lies, the PyShoe jogging strides whose gyro clipped only at
//! the landing impact (74 strides, 2017-11-27 and 2017-12-15) read −3.2 cm
//! against −1.1 cm for the jogging strides with no clipped reading, and
//! the smoother had restored 1.1 × b_j on average over those runs (0.054
//! rad against 0.049): the landing impact's clipped run sits right before
//! the stance whose accelerometer and zero velocity measure the tilt, and
//! with that much freedom it took the tilt and velocity errors made
//! elsewhere too (a tilt-only restoration, the clipped axis's vertical
//! part dropped, read the same −1.9 cm on 2017-11-27's jogging; without
//! the landing runs' noise it read 0.0 there but missed the ±5.2 rad/s
//! test on 13 of 31 trials: the excess is real and must be restored).
//! Measured (`cargo xtask accuracy`, PyShoe mid-stance strides without
//! VICON holds, RMSE / bias, before → after): 2017-11-27 jogging 3.9 /
//! −1.9 → 3.6 / −1.7 cm, its strides ≥ 2 m/s 4.3 / −2.2 → 3.7 / −1.6;
//! 2017-12-15 jogging 4.1 / −2.9 → 3.8 / −2.7, walking 3.3 / −1.1 → 3.2 /
//! −0.7; 2017-11-22 walking 2.0 / −0.6 unchanged, gaitmap unchanged
//! (nothing clips there); the jogging per-stride speed RMSE 0.052 → 0.048
//! m/s. Every day moves the right way or stays, and no constant was chosen
//! (1/√12 and 1/2 are the uniform's moments; b_j is the bound the model
//! already had). 2017-12-15's jogging stays −2.7 cm: its strides with no
//! clipped reading read as short (2017-12-15-18-01-18 and -18-02-28), so
//! what is left there is not clipping. Without the rest (docs/accuracy.md
//! "No rest", calibrated from the gait) the jogging days read a little
//! shorter (2017-11-27 −2.3 → −2.4 cm, 2017-12-15 −1.3 → −1.6 cm;
//! 2017-11-22 walking −0.6 → −0.7, 2017-12-15 walking −1.9 → −1.6): the gait
//! calibration's own tilt errors, which the wider prior let the clipped
//! readings take, go into the swing. Three passes with it instead of two
//! gain nothing (jogging the same −1.9 cm, strides ≥ 2 m/s −2.0 cm, the
//! ±5.2 rad/s test's worst −2.0 %). The rule before is kept as
//! [`ExcessPrior::Bound`] for the accuracy report's before/after table.
//! The multi-pose test (`siana-lab/tests/pyshoe_multipose.rs`, 0.5 %) reads
//! at most 0.457 % (2017-12-15-18-01-18); an earlier try, the old prior
//! held under b_j with the passes after modelling only the room left
//! (`hold_bound`, removed), read 0.509 % there and +2.2 % on the ±5.2 rad/s
//! test on 2017-12-15-18-00-40: with SD b_j the smoother pressed against
//! the bound, where the room model then left it nothing.
//!
//! What this cannot restore: the rotation about the vertical. The clipped
//! axis's component along gravity (the yaw in the global frame) changes no
//! tilt, so the stance's accelerometer cannot see it; only the swing's own
//! horizontal acceleration, turned by the heading error, leaves a trace in
//! the velocity at the stance, where it mixes with the other errors. For a
//! foot pitching about its lateral axis that component is the sine of the
//! axis's tilt (a few degrees in a level swing), and a heading error δψ
//! after the clip turns the rest of the swing's displacement d by δψ: the
//! stride length changes by `d (1 − cos δψ) ≈ d δψ²/2` (0.015 % for 1°), the
//! lateral position by `d δψ` (the path's direction, not its length). The
//! tilt is bounded by the stance's measurement (the filter's tilt σ at
//! mid-stance) and the velocity by the zero-velocity updates on both sides
//! of the swing, as for any swing; the length error left is that of the
//! tilt's timing inside the clipped run (the model spreads it over the run,
//! the truth concentrates it at the peak's top), a fraction τ of the
//! run's ≈ 5–40 ms: a tilt δθ placed τ early or late gives the rest of the
//! swing (T) a velocity error `g δθ τ` and the stride `g δθ τ T`, 1 mm for
//! δθ = 0.05 rad, τ = 10 ms, T = 0.2 s.
//!
//! Measured: every shared PyShoe gait trial's gyroscope clamped at ±8.7,
//! ±7 and ±5.2 rad/s keeps its stride count and its distance within 2 % of
//! the unclipped run on 31, 31 and 31 of 31 trials (worst −1.2, −1.4,
//! +1.9 %, 2017-12-15-18-00-40; with the tangents through the full scale
//! −1.2, −1.4, −1.8 %; with the prior before, 31 of 31 each, worst −1.2,
//! −1.8, −2.0 %;
//! the shape restoration: 30, 21 and 5, worst +33 %;
//! `tests/clipping_pyshoe.rs`, docs/accuracy.md "Gyroscope clipping"); on
//! the simulator (2.2–5 m/s through ±400 and ±300 °/s against ±2000 °/s)
//! the mean stride is at most 0.6 cm shorter than the unclipped sensor's.
//!
//! Where the full scale comes from ([`GyroRange`]): given (`--gyro-range
//! DPS`), a reading within [`ClipSettings::given_margin`] of it is clipped;
//! from the data, the plateaus at each axis's extreme that
//! [`declip`](crate::strides::declip) finds (runs of ≥ 2 readings at the
//! extreme, entered and left by steep steps; a clamp repeats the same
//! reading exactly).

use alloc::vec;
use alloc::vec::Vec;
use core::ops::Range;

use crate::calibration::Calibration;
use crate::error::CoreError;
use crate::math::{Quat, Vec3};
use crate::strides::declip::{plateaus, AxisView, DeclipSettings, Flanks};
use crate::strides::inertial::rotation_part;
use crate::stance::Stance;

/// Where the gyroscope's full scale comes from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum GyroRange {
    /// Found in the data: the plateaus at each axis's extreme.
    #[default]
    FromData,
    /// Given, rad/s (the CLI's `--gyro-range DPS`).
    FullScale { rad_s: f64 },
}

/// Settings of the clipping model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipSettings {
    /// Model clipped readings in the trajectory's attitude noise at all.
    pub enabled: bool,
    pub range: GyroRange,
    /// With a given full scale, readings within this fraction of it count
    /// as clipped (dimensionless): a reading at the full scale is its
    /// largest code, and a unit conversion rounds (0.5 %, ≈ 2.5 °/s of
    /// ±500 °/s, under one quantum of most 16-bit parts at that range
    /// after rounding to a printed decimal).
    pub given_margin: f64,
    /// The largest bound b_j of the rate a clipped reading misses, as a
    /// fraction of the full scale (module doc; the flanks' slopes bound it
    /// below that on most runs).
    pub excess_ratio: f64,
    /// Passes of the trajectory when a reading clipped (≥ 1): each pass
    /// after the first starts from the rates the one before restored
    /// ([`GyroClipping::restore`]; an iterated smoother, as the missing
    /// rotation can be tenths of a radian, where one linearisation is
    /// not enough).
    pub passes: usize,
    /// What the model knows of a clipped reading's excess before the
    /// stances speak ([`ExcessPrior`]; module doc, "The excess inside its
    /// bound").
    pub prior: ExcessPrior,
    /// Where each flank's tangent starts ([`FlankTangent`]; module doc,
    /// "The tangents through the free readings").
    pub tangent: FlankTangent,
}

/// Where the flanks' tangents that bound a clipped run's excess start
/// (`excess_variance`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FlankTangent {
    /// Through the last free reading before the run and the first after
    /// it, where the run's own readings allow a concave top (each tangent
    /// reaches the full scale by the run's first or last reading: `s ≥
    /// gap`); through the full scale on the runs whose readings refute it.
    #[default]
    FreeReading,
    /// The rule before it (kept for the accuracy report's before/after
    /// table): each tangent through the full scale at the free reading's
    /// instant, looser by that reading's gap below the full scale.
    FullScale,
}

/// The prior of a clipped reading's excess `e_j` (the rate it misses), whose
/// physical bound is `b_j` (the flanks' tangents of a concave peak top,
/// `excess_variance`): `0 ≤ e_j ≤ b_j`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ExcessPrior {
    /// Nothing but the bound: `e_j` uniform on `[0, b_j]`, to first and
    /// second moment mean `b_j/2` and standard deviation `b_j/√12`. The
    /// first pass starts from the mean ([`GyroClipping::start_restoration`]),
    /// the attitude noise is that SD (fully correlated over a run), and
    /// each restoration is held inside `[0, b_j]`
    /// ([`GyroClipping::restore`]).
    #[default]
    Uniform,
    /// The rule before it (kept for the accuracy report's before/after
    /// table): zero mean and standard deviation `b_j`, each pass's
    /// restoration only kept of the reading's sign, not held under `b_j`.
    Bound,
}

impl Default for ClipSettings {
    fn default() -> Self {
        ClipSettings {
            enabled: true,
            range: GyroRange::FromData,
            given_margin: 0.005,
            excess_ratio: 1.0,
            passes: 2,
            prior: ExcessPrior::Uniform,
            tangent: FlankTangent::FreeReading,
        }
    }
}

impl ClipSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        CoreError::require_positive(&[
            ("clipping.excess_ratio", self.excess_ratio),
            ("clipping.given_margin", self.given_margin),
        ])?;
        if let GyroRange::FullScale { rad_s } = self.range {
            // 10 °/s: no gyroscope made for motion has a smaller range.
            if !(rad_s.is_finite() && rad_s >= 10f64.to_radians()) {
                return Err(CoreError::setting(
                    "gyro_range",
                    "must be a full scale of at least 10 degrees/s",
                ));
            }
        }
        if self.passes == 0 {
            return Err(CoreError::setting("clipping.passes", "must be at least 1"));
        }
        if self.given_margin >= 0.5 {
            return Err(CoreError::setting(
                "clipping.given_margin",
                "must be below 0.5",
            ));
        }
        Ok(())
    }
}

/// The clipped gyroscope readings of a recording and what the trajectory's
/// error model needs of them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GyroClipping {
    /// The samples with a clipped reading on any axis, ascending; `runs`
    /// and `variance` hold theirs, in the same order (kept for those
    /// samples alone: a few bytes per clipped sample, none per sample of
    /// the recording).
    samples: Vec<usize>,
    /// Per clipped sample and raw axis: the sample's place (1, 2, …) in its
    /// run of clipped readings, negative where the axis clipped at its
    /// negative full scale, 0 if that axis did not clip.
    runs: Vec<[i16; 3]>,
    /// Per clipped sample and raw axis: the attitude variance the sample
    /// adds, in (rad/s)² (times Δt² in use; module doc).
    variance: Vec<[f64; 3]>,
    /// Per clipped sample and raw axis: the physical bound of the excess
    /// there, rad/s (b_j of `excess_variance`).
    bound: Vec<[f64; 3]>,
    /// Each raw axis in the trajectory's frame (its calibrated image).
    axes: [Vec3; 3],
    /// [`ClipSettings::prior`].
    prior: ExcessPrior,
    /// Clipped axis readings (a sample counts once per clipped axis).
    pub readings: usize,
    /// The full scale per raw axis, rad/s (the given one, or the largest
    /// clipped reading found), 0 where that axis never clipped.
    pub full_scale_rad_s: [f64; 3],
}

impl GyroClipping {
    /// Finds the clipped readings of the raw (uncalibrated, SI) angular
    /// rates, `declip` giving the plateau detection's settings.
    pub fn detect(gyr_rad_s: &[Vec3], settings: &ClipSettings, declip: &DeclipSettings) -> Self {
        let n = gyr_rad_s.len();
        // 0: not clipped; ±1: clipped at the positive / negative full scale.
        let mut clipped = vec![[0i8; 3]; n];
        let mut full_scale = [0.0f64; 3];
        // The samples from the first marked one to the last: outside them
        // every entry is 0 and the passes below find nothing (issue 21:
        // two whole-recording passes over the marks, 31 instructions a
        // sample on the simulated 10-minute run, which clips nowhere).
        let (mut first, mut end_marked) = (n, 0usize);
        let mut mark = |span: core::ops::Range<usize>| {
            if !span.is_empty() {
                first = first.min(span.start);
                end_marked = end_marked.max(span.end);
            }
        };
        if settings.enabled {
            match settings.range {
                GyroRange::FullScale { rad_s } => {
                    let at = rad_s * (1.0 - settings.given_margin);
                    for (k, (c, w)) in clipped.iter_mut().zip(gyr_rad_s).enumerate() {
                        for axis in 0..3 {
                            if w.0[axis].abs() >= at {
                                c[axis] = if w.0[axis] > 0.0 { 1 } else { -1 };
                                full_scale[axis] = rad_s;
                                mark(k..k + 1);
                            }
                        }
                    }
                }
                GyroRange::FromData => {
                    for axis in 0..3 {
                        let signal = AxisView(gyr_rad_s, axis);
                        for (start, end, sign) in plateaus(&signal, declip) {
                            mark(start..end);
                            for (k, c) in clipped[start..end].iter_mut().enumerate() {
                                c[axis] = if sign > 0.0 { 1 } else { -1 };
                                let v = sign * gyr_rad_s[start + k].0[axis];
                                full_scale[axis] = full_scale[axis].max(v);
                            }
                        }
                    }
                }
            }
        }
        let marked = first.min(end_marked)..end_marked;
        let readings = clipped[marked.clone()]
            .iter()
            .map(|c| c.iter().filter(|&&b| b != 0).count())
            .sum();
        // The clipped samples alone, each with its place in its runs.
        let mut samples: Vec<usize> = Vec::new();
        let mut runs: Vec<[i16; 3]> = Vec::new();
        for (k, c) in clipped.iter().enumerate().take(marked.end).skip(marked.start) {
            if c.iter().all(|&b| b == 0) {
                continue;
            }
            let before = match (k.checked_sub(1), samples.last(), runs.last()) {
                (Some(j), Some(&s), Some(r)) if s == j => *r,
                _ => [0; 3],
            };
            let mut run = [0i16; 3];
            for axis in 0..3 {
                let sign = c[axis];
                if sign != 0 {
                    // A run continues only at the same full scale.
                    let m = if before[axis].signum() == i16::from(sign) {
                        before[axis].unsigned_abs()
                    } else {
                        0
                    };
                    let m = i16::try_from(m.saturating_add(1)).unwrap_or(i16::MAX);
                    run[axis] = m * i16::from(sign);
                }
            }
            samples.push(k);
            runs.push(run);
        }
        let (variance, bound) = excess_variance(
            gyr_rad_s,
            &samples,
            &runs,
            &full_scale,
            settings.excess_ratio,
            settings.prior,
            settings.tangent,
        );
        GyroClipping {
            samples,
            runs,
            variance,
            bound,
            prior: settings.prior,
            axes: [Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::Z],
            readings,
            full_scale_rad_s: full_scale,
        }
    }

    /// The raw axes mapped as the trajectory's gyroscope is
    /// ([`crate::strides::inertial`]): `R K_ω`.
    pub fn in_frame_of(mut self, calibration: &Calibration) -> Self {
        let r = rotation_part(&calibration.k_a);
        self.axes = self.axes.map(|e| {
            let w = calibration.k_omega.mul_vec(e);
            r.map_or(w, |r| r.mul_vec(w))
        });
        self
    }

    /// Each raw axis's image turned by `turn` (as the series is, e.g. a
    /// mount yaw).
    pub fn map_axes(&mut self, turn: impl Fn(Vec3) -> Vec3) {
        self.axes = self.axes.map(turn);
    }

    /// The clipped readings of the samples `range` as those of a recording
    /// of their own: sample `k` becomes `k − range.start`, or, `reversed`,
    /// `range.end − 1 − k` of the time-reversed recording, whose rates are
    /// negated (so a reading clipped at the positive full scale clipped at
    /// the negative one there), its runs counted in the new order.
    pub fn part(&self, range: Range<usize>, reversed: bool) -> GyroClipping {
        let from = self.samples.partition_point(|&k| k < range.start);
        let to = self.samples.partition_point(|&k| k < range.end);
        let mut order: Vec<usize> = (from..to).collect();
        if reversed {
            order.reverse();
        }
        let mut samples = Vec::with_capacity(order.len());
        let mut runs: Vec<[i16; 3]> = Vec::with_capacity(order.len());
        let mut variance = Vec::with_capacity(order.len());
        let mut bound = Vec::with_capacity(order.len());
        for i in order {
            let k = self.samples[i];
            let j = match reversed {
                true => range.end - 1 - k,
                false => k - range.start,
            };
            let before = match (j.checked_sub(1), samples.last(), runs.last()) {
                (Some(p), Some(&s), Some(r)) if s == p => *r,
                _ => [0; 3],
            };
            let mut run = [0i16; 3];
            for axis in 0..3 {
                let sign = self.runs[i][axis].signum() * if reversed { -1 } else { 1 };
                if sign != 0 {
                    let m = match before[axis].signum() == sign {
                        true => before[axis].unsigned_abs(),
                        false => 0,
                    };
                    run[axis] = i16::try_from(m.saturating_add(1)).unwrap_or(i16::MAX) * sign;
                }
            }
            samples.push(j);
            runs.push(run);
            variance.push(self.variance[i]);
            bound.push(self.bound[i]);
        }
        let readings = runs
            .iter()
            .map(|r| r.iter().filter(|&&m| m != 0).count())
            .sum();
        GyroClipping {
            samples,
            runs,
            variance,
            bound,
            prior: self.prior,
            axes: self.axes,
            readings,
            full_scale_rad_s: self.full_scale_rad_s,
        }
    }

    /// Per clipped sample, in time order: the sample, its place in its run
    /// per raw axis (1, 2, …; negative at the negative full scale, 0 where
    /// that axis did not clip) and the bound b_j of its excess per raw axis,
    /// rad/s (`excess_variance`). For tests and diagnostics.
    pub fn excess_bounds(&self) -> impl Iterator<Item = (usize, [i16; 3], [f64; 3])> + '_ {
        self.samples
            .iter()
            .zip(&self.runs)
            .zip(&self.bound)
            .map(|((&k, &r), &b)| (k, r, b))
    }

    /// Whether any reading clipped.
    pub fn is_empty(&self) -> bool {
        self.readings == 0
    }

    /// The stretches of the recording (`n` samples, stances `stances` in
    /// time order) that the passes before the last need
    /// ([`ClipSettings::passes`]): each clipped reading's, from the start of
    /// the last stance that starts at or before it (0 if none) to the end of
    /// the first stance that starts after it (the recording's end if none),
    /// plus `tail` samples; overlapping stretches merged, in time order.
    /// A stance pins the velocity and the tilt, so the trajectory over a
    /// stretch, started from the filter's state at its start, is the one
    /// the whole recording gives to first order (the heading, unobservable,
    /// only turns it); `tail` lets the smoother's lookahead reach the
    /// stretch's last clipped readings as it does in the whole recording.
    pub fn stretches(&self, stances: &[Stance], n: usize, tail: usize) -> Vec<Range<usize>> {
        let mut out: Vec<Range<usize>> = Vec::new();
        for &k in self.samples.iter().take_while(|&&k| k < n) {
            // Stances are in time order: the first that starts after k.
            let after = stances.partition_point(|s| s.start <= k);
            // (From the sample before k at the latest: the step into k is
            // read off the smoothed orientations at k − 1 and k.)
            let start = after
                .checked_sub(1)
                .map_or(0, |i| stances[i].start)
                .min(k.saturating_sub(1));
            let end = stances
                .get(after)
                .map_or(n, |s| s.end.saturating_add(tail).min(n))
                .max(k + 1);
            match out.last_mut() {
                Some(last) if start <= last.end => last.end = last.end.max(end),
                _ => out.push(start..end),
            }
        }
        out
    }

    /// The samples with a clipped reading on any axis, in time order: the
    /// only ones [`restore`](Self::restore) changes.
    pub fn clipped_samples(&self) -> impl Iterator<Item = usize> + '_ {
        self.samples.iter().copied()
    }

    /// Where sample `k` is in `samples` (and `runs`, `variance`), if it
    /// clipped.
    fn index(&self, k: usize) -> Option<usize> {
        match (self.samples.first(), self.samples.last()) {
            (Some(&a), Some(&b)) if (a..=b).contains(&k) => self.samples.binary_search(&k).ok(),
            _ => None,
        }
    }

    /// Sample `k`'s place in its run per raw axis (0 if that axis did not
    /// clip there; `runs`).
    fn run(&self, k: usize) -> [i16; 3] {
        self.index(k)
            .and_then(|i| self.runs.get(i))
            .copied()
            .unwrap_or([0; 3])
    }

    /// Whether sample `k` or a neighbour clipped: the samples whose smoothed
    /// orientation [`restore`](Self::restore) reads.
    pub fn near_clipped(&self, k: usize) -> bool {
        let clipped = |j: usize| self.index(j).is_some();
        clipped(k) || clipped(k + 1) || (k > 0 && clipped(k - 1))
    }

    /// The rates `gyr` (the trajectory's) at the clipped samples, in the
    /// order of [`clipped_samples`](Self::clipped_samples): the readings as
    /// first read, which [`restore`](Self::restore) bounds its restoration
    /// against.
    pub fn readings_of(&self, gyr: &[Vec3]) -> Vec<Vec3> {
        self.samples
            .iter()
            .map(|&k| gyr.get(k).copied().unwrap_or(Vec3::ZERO))
            .collect()
    }

    /// The first pass's nominal rates with [`ExcessPrior::Uniform`]: each
    /// clipped reading of `gyr` (the trajectory's rates, as read) raised
    /// along its clipped axis by the prior's mean, half its bound b_j (the
    /// midpoint between the full scale, which the true rate is at least,
    /// and the flanks' tangents, which it stays under). Nothing with
    /// [`ExcessPrior::Bound`] (zero mean).
    pub fn start_restoration(&self, gyr: &mut [Vec3]) {
        if self.prior != ExcessPrior::Uniform {
            return;
        }
        for ((&k, runs), bound) in self.samples.iter().zip(&self.runs).zip(&self.bound) {
            let Some(g) = gyr.get_mut(k) else {
                continue;
            };
            for ((&m, &b), &u) in runs.iter().zip(bound).zip(&self.axes) {
                if m != 0 {
                    *g += u * (f64::from(m.signum()) * 0.5 * b);
                }
            }
        }
    }

    /// The next pass's nominal rates (an iterated smoother: the next pass
    /// linearises about this one's estimate): each clipped reading of `gyr`
    /// (the trajectory's rates) raised by the rotation the smoothed
    /// orientations `smoothed` (sample, orientation; at least the samples
    /// [`near_clipped`](Self::near_clipped), in order) put on its step
    /// beyond the reading, along the clipped axis. The step out of
    /// a run, whose trapezoid averages its last clipped reading with the
    /// first free one, is given to the last clipped reading, so the run's
    /// total rotation is the smoother's. This pass's excess is never below
    /// the reading (the true rate is at least the full scale). With
    /// [`ExcessPrior::Uniform`], the excess restored so far, over the
    /// reading as first read (`original`, [`readings_of`](Self::readings_of)),
    /// is instead held inside what physics allows (the estimate projected
    /// on its constraints): at least 0 and at most the flanks' bound b_j of
    /// that sample (`excess_variance`: a concave peak top stays under the
    /// tangents of its flanks). Returns the largest change, rad/s.
    pub fn restore(
        &self,
        gyr: &mut [Vec3],
        original: &[Vec3],
        smoothed: &[(usize, Quat)],
        dt_s: f64,
    ) -> f64 {
        self.restore_within(gyr, original, smoothed, dt_s, 0..gyr.len())
    }

    /// [`restore`](Self::restore) of the clipped readings in `within` alone
    /// (the samples of one stretch, [`stretches`](Self::stretches)): the
    /// same changes there, nothing outside, and only that stretch copied.
    /// `within` must not split a run of clipped readings (no stretch does):
    /// the step into its first sample is read from the rates as they are.
    pub fn restore_within(
        &self,
        gyr: &mut [Vec3],
        original: &[Vec3],
        smoothed: &[(usize, Quat)],
        dt_s: f64,
        within: Range<usize>,
    ) -> f64 {
        let at = |k: usize| {
            smoothed
                .binary_search_by_key(&k, |&(j, _)| j)
                .ok()
                .map(|i| smoothed[i].1)
        };
        let end = within.end.min(gyr.len());
        let start = within.start.min(end);
        // The readings as they were, from the one before the stretch to the
        // one after it (the steps into and out of its samples).
        let first = start.saturating_sub(1);
        let read_from = gyr[first..(end + 1).min(gyr.len())].to_vec();
        let read = |k: usize| read_from[k - first];
        // The rate the smoother adds on the step into sample k, body frame.
        let extra = |k: usize| -> Option<Vec3> {
            let (a, b) = (at(k.checked_sub(1)?)?, at(k)?);
            let w = (read(k - 1) + read(k)) * 0.5;
            let nominal = rotation(w * dt_s);
            let r = nominal.conjugate().mul(a.conjugate().mul(b)).normalized();
            // Rotation vector of r (small): 2 vec(r) with the shorter sign.
            let v = r.vector() * if r.w() < 0.0 { -2.0 } else { 2.0 };
            Some(v * (1.0 / dt_s))
        };
        let mut largest = 0.0f64;
        let from = self.samples.partition_point(|&k| k < start);
        let to = self.samples.partition_point(|&k| k < end);
        for (i, (&k, runs)) in self.samples[from..to]
            .iter()
            .zip(&self.runs[from..to])
            .enumerate()
        {
            let i = from + i;
            let (Some(bound), Some(&first_read)) = (self.bound.get(i), original.get(i)) else {
                continue;
            };
            let next = self.run(k + 1);
            for (axis, &m) in runs.iter().enumerate() {
                if m == 0 {
                    continue;
                }
                let last = next[axis] == 0;
                let mut add = extra(k).unwrap_or(Vec3::ZERO);
                if last {
                    add += extra(k + 1).unwrap_or(Vec3::ZERO);
                }
                let u = self.axes[axis];
                let uu = u.norm_squared();
                if uu <= 0.0 {
                    continue;
                }
                let Some(g) = gyr.get_mut(k) else {
                    continue;
                };
                // The excess on this raw axis, of the reading's sign (with
                // the bound held: the total so far and this pass's,
                // projected on [0, σ_j]).
                let sign = f64::from(m.signum());
                let e = match self.prior == ExcessPrior::Uniform {
                    true => {
                        let so_far = sign * u.dot(*g - first_read) / uu;
                        let total = (so_far + sign * u.dot(add) / uu).clamp(0.0, bound[axis]);
                        sign * (total - so_far)
                    }
                    // This pass's excess alone, never below the reading.
                    false => {
                        let e = u.dot(add) / uu;
                        if e * sign > 0.0 {
                            e
                        } else {
                            0.0
                        }
                    }
                };
                *g += u * e;
                largest = largest.max(e.abs());
            }
        }
        largest
    }

    /// The attitude process noise sample `k` adds (module doc) with the
    /// filter at `orientation`, for steps of `dt_s`: the upper triangle of
    /// the symmetric 3×3 block (xx, xy, xz, yy, yz, zz), rad².
    pub(crate) fn attitude_noise(&self, k: usize, orientation: Quat, dt_s: f64) -> [f64; 6] {
        let mut q = [0.0; 6];
        let Some(i) = self.index(k) else {
            return q;
        };
        let (Some(runs), Some(variance)) = (self.runs.get(i), self.variance.get(i)) else {
            return q;
        };
        for ((&run, &v), &axis) in runs.iter().zip(variance).zip(&self.axes) {
            if run == 0 {
                continue;
            }
            let var = v * dt_s * dt_s;
            let u = orientation.rotate(axis).0;
            let mut i = 0;
            for a in 0..3 {
                for b in a..3 {
                    q[i] += var * u[a] * u[b];
                    i += 1;
                }
            }
        }
        q
    }
}

/// Per clipped sample (`samples`, with their `runs`) and raw axis, the
/// attitude variance increment of a clipped reading, (rad/s)² (to be
/// multiplied by Δt²; module doc), and the physical bound b_j of its excess,
/// rad/s. A swing's rate peak is concave at its top, so its slope only
/// falls across the run: past the last free reading `x_{a−1}` the true rate
/// is at most `x_{a−1} + s_in (j − a + 1)`, `s_in` the slope into that
/// reading (`|x_{a−1} − x_{a−2}|`, per sample), and likewise before the
/// first free reading after it ([`FlankTangent::FreeReading`]; where the
/// run's readings refute a concave top, `s_in` below the gap `FS − x_{a−1}`
/// or `s_out` below its own, and with [`FlankTangent::FullScale`], the
/// lines start at FS instead). b_j is the smaller of the two (capped at `cap × FS`):
/// a run of 2 samples entered at 1 rad/s per sample can hide at most ≈ 1
/// rad/s, a run of 20 some 10. Without a flank (the run at the recording's
/// edge) the cap is the bound. Over a run the increments sum to
/// `(Σ_j σ_j)²`, the variance of an excess whose standard deviation is σ_j
/// at sample j and that is one bump over the run (fully correlated), with
/// σ_j the prior's SD: `b_j/√12` for [`ExcessPrior::Uniform`] (uniform on
/// `[0, b_j]`), b_j itself for [`ExcessPrior::Bound`].
fn excess_variance(
    gyr_rad_s: &[Vec3],
    samples: &[usize],
    runs: &[[i16; 3]],
    full_scale: &[f64; 3],
    cap: f64,
    prior: ExcessPrior,
    tangent: FlankTangent,
) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    // The prior's SD per unit of bound: 1/√12 for a uniform on [0, b].
    let spread = match prior {
        ExcessPrior::Uniform => 1.0 / libm::sqrt(12.0),
        ExcessPrior::Bound => 1.0,
    };
    let n = gyr_rad_s.len();
    let m = samples.len().min(runs.len());
    let mut out = vec![[0.0f64; 3]; m];
    let mut bounds = vec![[0.0f64; 3]; m];
    for axis in 0..3 {
        let ceiling = cap * full_scale[axis];
        let x = |k: usize| gyr_rad_s.get(k).map_or(f64::NAN, |w| w.0[axis]);
        let slope = |a: usize, b: usize| {
            let d = (x(a) - x(b)).abs();
            if d.is_finite() {
                d
            } else {
                ceiling
            }
        };
        // Entries i..j: one run on this axis, samples a..b (consecutive).
        let mut i = 0;
        while i < m {
            if runs[i][axis] == 0 {
                i += 1;
                continue;
            }
            let sign = runs[i][axis].signum();
            let a = samples[i];
            let mut j = i;
            while j < m && runs[j][axis].signum() == sign && samples[j] == a + (j - i) {
                j += 1;
            }
            let b = a + (j - i);
            let s_in = if a >= 2 { slope(a - 1, a - 2) } else { ceiling };
            let s_out = if b + 1 < n { slope(b, b + 1) } else { ceiling };
            // How far the free readings next to the run sit below the full
            // scale (0 at the recording's edge).
            let fs = full_scale[axis];
            let gap = |k: usize| {
                let g = fs - f64::from(sign) * x(k);
                if g.is_finite() {
                    g.max(0.0)
                } else {
                    0.0
                }
            };
            let gap_in = if a >= 1 { gap(a - 1) } else { 0.0 };
            let gap_out = if b < n { gap(b) } else { 0.0 };
            // A concave top lies under the tangents through the free
            // readings, unless the run's readings refute it (`Flanks::concave`,
            // the stream's rule too): then the looser lines through the full
            // scale.
            let flanks = Flanks { s_in, gap_in, s_out, gap_out };
            let flanks = match (tangent, flanks.concave()) {
                (FlankTangent::FreeReading, true) => flanks,
                _ => flanks.through_full_scale(),
            };
            let len = b - a;
            let mut total = 0.0f64;
            for ((&k, o), bd) in samples[i..j].iter().zip(&mut out[i..j]).zip(&mut bounds[i..j]) {
                let b = flanks.bound(k - a, len, ceiling);
                bd[axis] = b;
                let next = total + spread * b;
                o[axis] = next * next - total * total;
                total = next;
            }
            i = j;
        }
    }
    (out, bounds)
}

/// `exp(θ)`: the rotation by the rotation vector θ.
fn rotation(theta: Vec3) -> Quat {
    let angle = theta.norm();
    if angle < 1e-12 {
        Quat::new(1.0, 0.5 * theta.x(), 0.5 * theta.y(), 0.5 * theta.z()).normalized()
    } else {
        Quat::from_axis_angle(theta, angle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clamped(limit: f64) -> Vec<Vec3> {
        (0..1000)
            .map(|k| {
                let phase = (k % 200) as f64 / 40.0;
                let peak = if phase < 1.0 {
                    12.0 * libm::sin(core::f64::consts::PI * phase)
                } else {
                    0.0
                };
                Vec3::new(0.1, peak.clamp(-limit, limit), -0.05)
            })
            .collect()
    }

    /// The bound b_k of the y run `a..b` of `gyr` clamped at `fs`: the
    /// flanks' tangents (the slope of the last two free readings either
    /// side) through the free readings next to the run, capped at `fs`.
    fn tangent_bound(gyr: &[Vec3], a: usize, b: usize, k: usize, fs: f64) -> f64 {
        let y = |k: usize| gyr[k].y();
        let (s_in, s_out) = ((y(a - 1) - y(a - 2)).abs(), (y(b) - y(b + 1)).abs());
        let (gap_in, gap_out) = (fs - y(a - 1), fs - y(b));
        assert!(s_in >= gap_in && s_out >= gap_out, "a concave top");
        (s_in * (k - a + 1) as f64 - gap_in)
            .max(0.0)
            .min((s_out * (b - k) as f64 - gap_out).max(0.0))
            .min(fs)
    }

    #[test]
    fn a_run_whose_readings_refute_a_concave_top_keeps_the_full_scale_tangents() {
        // A spike entered faster than its flank's last step (convex): the
        // reading before the run sits 3 rad/s under the full scale, the
        // step into it is 1 rad/s, so the tangent through it reaches the
        // full scale only 3 samples into the run.
        let mut gyr = vec![Vec3::ZERO; 40];
        for (k, v) in [(10, 2.0), (11, 3.0), (12, 4.0), (13, 7.0), (14, 7.0), (15, 7.0), (16, 7.0)] {
            gyr[k] = Vec3::new(0.0, v, 0.0);
        }
        for (k, v) in [(17, 6.5), (18, 5.5), (19, 4.5), (20, 3.0)] {
            gyr[k] = Vec3::new(0.0, v, 0.0);
        }
        let given = ClipSettings {
            range: GyroRange::FullScale { rad_s: 7.0 },
            ..ClipSettings::default()
        };
        let full_scale = ClipSettings {
            tangent: FlankTangent::FullScale,
            ..given
        };
        let bounds = |gyr: &[Vec3], s: &ClipSettings| {
            let c = GyroClipping::detect(gyr, s, &DeclipSettings::default());
            c.bound.iter().map(|b| b[1]).collect::<Vec<f64>>()
        };
        // Refuted: both rules give the lines through the full scale,
        // min(1 (k − 12), 1 (17 − k)).
        assert_eq!(bounds(&gyr, &given), vec![1.0, 2.0, 2.0, 1.0]);
        assert_eq!(bounds(&gyr, &full_scale), bounds(&gyr, &given));
        // Entered at 3 rad/s per sample from 1 rad/s under the full scale
        // (concave enough): the tangents through the free readings,
        // min(3 (k − 12) − 1, 1 (17 − k) − 0.5).
        gyr[12] = Vec3::new(0.0, 6.0, 0.0);
        gyr[11] = Vec3::new(0.0, 3.0, 0.0);
        assert_eq!(bounds(&gyr, &given), vec![2.0, 2.5, 1.5, 0.5]);
        assert_eq!(bounds(&gyr, &full_scale), vec![3.0, 3.0, 2.0, 1.0]);
    }

    #[test]
    fn a_clamp_is_found_from_the_data_and_from_a_given_range() {
        let gyr = clamped(7.0);
        let truth: usize = gyr.iter().filter(|w| w.y() >= 7.0).count();
        let found =
            GyroClipping::detect(&gyr, &ClipSettings::default(), &DeclipSettings::default());
        assert_eq!(found.readings, truth);
        assert_eq!(found.full_scale_rad_s, [0.0, 7.0, 0.0]);
        let given = ClipSettings {
            range: GyroRange::FullScale { rad_s: 7.0 },
            ..ClipSettings::default()
        };
        let found = GyroClipping::detect(&gyr, &given, &DeclipSettings::default());
        assert_eq!(found.readings, truth);
        // Unclipped, nothing from the data; a range above the peak, nothing.
        let free = clamped(20.0);
        assert!(
            GyroClipping::detect(&free, &ClipSettings::default(), &DeclipSettings::default())
                .is_empty()
        );
        let wide = ClipSettings {
            range: GyroRange::FullScale { rad_s: 13.0 },
            ..ClipSettings::default()
        };
        assert!(GyroClipping::detect(&free, &wide, &DeclipSettings::default()).is_empty());
    }

    /// The passes over the marks cover the first marked sample to the last
    /// (here the recording's first and last samples): every clipped reading
    /// is counted and listed with its run, and unclipped samples around the
    /// recording change nothing but the indices.
    #[test]
    fn clipped_readings_at_both_ends_are_counted_and_listed() {
        let n = 40;
        let mut gyr = vec![Vec3::new(1.0, -2.0, 0.5); n];
        gyr[0] = Vec3::new(7.0, 0.0, 0.0);
        for w in &mut gyr[10..15] {
            *w = Vec3::new(0.0, -7.0, 7.0);
        }
        gyr[n - 1] = Vec3::new(0.0, 0.0, 7.0);
        let given = ClipSettings {
            range: GyroRange::FullScale { rad_s: 7.0 },
            ..ClipSettings::default()
        };
        let found = GyroClipping::detect(&gyr, &given, &DeclipSettings::default());
        assert_eq!(found.readings, 1 + 5 * 2 + 1);
        let listed: Vec<usize> = [0].into_iter().chain(10..15).chain([n - 1]).collect();
        assert_eq!(found.samples, listed);
        assert_eq!(found.run(0), [1, 0, 0]);
        assert_eq!(found.run(14), [0, -5, 5]);
        assert_eq!(found.run(n - 1), [0, 0, 1]);
        let pad = 7;
        let quiet = Vec3::new(1.0, -2.0, 0.5);
        let padded: Vec<Vec3> = core::iter::repeat_n(quiet, pad)
            .chain(gyr.iter().copied())
            .chain(core::iter::repeat_n(quiet, pad))
            .collect();
        let shifted = GyroClipping::detect(&padded, &given, &DeclipSettings::default());
        assert_eq!(shifted.readings, found.readings);
        let moved: Vec<usize> = listed.iter().map(|k| k + pad).collect();
        assert_eq!(shifted.samples, moved);
        assert_eq!(shifted.runs, found.runs);
        assert_eq!(shifted.bound, found.bound);
    }

    #[test]
    fn a_run_adds_the_variance_of_one_excess_bounded_by_its_flanks() {
        let gyr = clamped(7.0);
        let c = GyroClipping::detect(&gyr, &ClipSettings::default(), &DeclipSettings::default());
        let dt = 0.005;
        // The first run on y (the filter level, so y stays y in G).
        let run: Vec<usize> = (0..200).filter(|&k| c.run(k)[1] != 0).collect();
        let (a, b) = (run[0], run[run.len() - 1] + 1);
        assert_eq!(run.len(), b - a, "one contiguous run");
        let total: f64 = run
            .iter()
            .map(|&k| c.attitude_noise(k, Quat::IDENTITY, dt)[3])
            .sum();
        // b_j: the concave top's bound from the flanks' tangents through
        // the free readings next to the run, capped.
        let sum: f64 = (a..b).map(|k| tangent_bound(&gyr, a, b, k, 7.0)).sum();
        // The default prior's SD: uniform on [0, b_j], b_j/√12.
        let sd = sum * dt / 12f64.sqrt();
        let want = sd * sd;
        assert!((total - want).abs() < 1e-12 * want, "{total} vs {want}");
        // The truth's missing rotation lies inside that bound: the sine's
        // excess over the run is smaller than Σ σ_j Δt.
        let missing: f64 = (a..b)
            .map(|k| {
                let phase = (k % 200) as f64 / 40.0;
                12.0 * libm::sin(core::f64::consts::PI * phase) - 7.0
            })
            .sum::<f64>()
            * dt;
        assert!(
            missing > 0.0 && missing < sum * dt,
            "{missing} vs {}",
            sum * dt
        );
        // Nothing about the other axes, nothing outside the runs.
        let q = c.attitude_noise(run[0], Quat::IDENTITY, dt);
        assert_eq!([q[0], q[1], q[2], q[4], q[5]], [0.0; 5]);
        assert_eq!(c.attitude_noise(150, Quat::IDENTITY, dt), [0.0; 6]);
    }

    #[test]
    fn stretches_run_from_the_stance_before_to_the_stance_after_and_merge() {
        let gyr = clamped(7.0);
        let c = GyroClipping::detect(&gyr, &ClipSettings::default(), &DeclipSettings::default());
        // Every 200-sample period clips in its first 40 samples; stances
        // in the still part of each period.
        let stance = |start: usize, end: usize| Stance {
            start,
            end,
            instant: (start + end) / 2,
        };
        let stances: Vec<Stance> = (0..5)
            .map(|p| stance(p * 200 + 60, p * 200 + 180))
            .collect();
        let first: Vec<usize> = c.clipped_samples().collect();
        assert_eq!(first.len(), c.readings, "one axis clips");
        // No tail: each period's clipping lies between the stance of the
        // period before (none for the first) and its own stance, and the
        // stance shared by neighbours merges them into one stretch.
        assert_eq!(c.stretches(&stances, 1000, 0), vec![0..980]);
        // Only the stances of the first and last periods: the clipping in
        // between runs from the first to the last.
        let sparse = [stances[0], stances[4]];
        assert_eq!(c.stretches(&sparse, 1000, 0), vec![0..980]);
        let far = [stance(100, 150), stance(500, 560), stance(590, 599)];
        // The runs at 0.., 200.., 400.., 600.., 800..: 0 and 200 before the
        // stance at 500 (one stretch 0..560), 600 and 800 after the stance
        // at 590 (no stance after: to the end).
        assert_eq!(c.stretches(&far, 1000, 0), vec![0..560, 590..1000]);
        // A tail that reaches the next stretch merges them.
        assert_eq!(c.stretches(&far, 1000, 40), vec![0..1000]);
        // Every clipped sample lies in a stretch.
        for r in [c.stretches(&far, 1000, 0), c.stretches(&stances, 1000, 0)] {
            assert!(first.iter().all(|k| r.iter().any(|s| s.contains(k))));
        }
    }

    #[test]
    fn restoring_within_stretches_is_restoring_the_whole() {
        let gyr = clamped(7.0);
        let c = GyroClipping::detect(&gyr, &ClipSettings::default(), &DeclipSettings::default());
        // Smoothed orientations turning about y faster than the readings.
        let dt = 0.005;
        let mut q = Quat::IDENTITY;
        let smoothed: Vec<(usize, Quat)> = (0..gyr.len())
            .map(|k| {
                if k > 0 {
                    let w = (gyr[k - 1] + gyr[k]) * 0.5 + Vec3::new(0.0, 1.5, 0.0);
                    q = q.mul(rotation(w * dt)).normalized();
                }
                (k, q)
            })
            .filter(|&(k, _)| c.near_clipped(k))
            .collect();
        let mut whole = gyr.clone();
        let original = c.readings_of(&gyr);
        let largest = c.restore(&mut whole, &original, &smoothed, dt);
        assert!(largest > 1.0, "{largest}");
        // The stretches of stances at 100, 500 and 590 (the test above):
        // 0..560 and 590..1000.
        let stance = |start: usize, end: usize| Stance {
            start,
            end,
            instant: (start + end) / 2,
        };
        let far = [stance(100, 150), stance(500, 560), stance(590, 599)];
        let mut parts = gyr.clone();
        for r in c.stretches(&far, 1000, 0) {
            c.restore_within(&mut parts, &original, &smoothed, dt, r);
        }
        let differ: Vec<usize> = (0..1000).filter(|&k| whole[k] != parts[k]).collect();
        assert!(differ.is_empty(), "{differ:?}");
        // Nothing outside the stretch given.
        let mut one = gyr.clone();
        c.restore_within(&mut one, &original, &smoothed, dt, 180..400);
        assert!((0..1000)
            .filter(|k| !(180..400).contains(k))
            .all(|k| one[k] == gyr[k]));
        assert!(one != gyr);
    }

    #[test]
    fn a_restoration_starts_at_half_the_bound_and_stays_inside_it() {
        let gyr = clamped(7.0);
        let previous = ClipSettings {
            prior: ExcessPrior::Bound,
            ..ClipSettings::default()
        };
        let dt = 0.005;
        // Smoothed orientations turning about y 20 rad/s faster than the
        // readings: far past what the flanks allow.
        let mut q = Quat::IDENTITY;
        let smoothed: Vec<(usize, Quat)> = (0..gyr.len())
            .map(|k| {
                if k > 0 {
                    let w = (gyr[k - 1] + gyr[k]) * 0.5 + Vec3::new(0.0, 20.0, 0.0);
                    q = q.mul(rotation(w * dt)).normalized();
                }
                (k, q)
            })
            .collect();
        for (settings, uniform) in [(ClipSettings::default(), true), (previous, false)] {
            let c = GyroClipping::detect(&gyr, &settings, &DeclipSettings::default());
            let original = c.readings_of(&gyr);
            // The first run on y and its bound from the flanks (the unit
            // test above).
            let run: Vec<usize> = (0..200).filter(|&k| c.run(k)[1] != 0).collect();
            let (a, b) = (run[0], run[run.len() - 1] + 1);
            let bound = |k: usize| tangent_bound(&gyr, a, b, k, 7.0);
            // The first pass's nominal: the prior's mean (uniform: half the
            // bound; the previous prior: the reading).
            let mut start = gyr.clone();
            c.start_restoration(&mut start);
            for &k in &run {
                let e = start[k].y() - gyr[k].y();
                let want = if uniform { 0.5 * bound(k) } else { 0.0 };
                assert!((e - want).abs() < 1e-12, "{k}: {e} vs {want}");
            }
            assert!((0..1000)
                .filter(|&k| c.run(k) == [0; 3])
                .all(|k| start[k] == gyr[k]));
            let mut restored = start.clone();
            c.restore(&mut restored, &original, &smoothed, dt);
            for &k in &run {
                let e = restored[k].y() - gyr[k].y();
                if uniform {
                    // Held: at most the bound, whatever the smoother says.
                    assert!((e - bound(k)).abs() < 1e-9, "{k}: {e} vs bound {}", bound(k));
                } else {
                    // Unheld, the smoother's 20 rad/s (to the composition
                    // of the steps' small rotations, 0.05 %; the last
                    // reading also takes the step out of the run).
                    assert!(e > 19.98 && e > bound(k), "{k}: {e}");
                }
            }
            // The noise: the prior's SD, b_j/√12 (uniform) or b_j, summed
            // over the run (one bump).
            let total: f64 = run
                .iter()
                .map(|&k| c.attitude_noise(k, Quat::IDENTITY, dt)[3])
                .sum();
            let spread = if uniform { 1.0 / 12f64.sqrt() } else { 1.0 };
            let sum: f64 = run.iter().map(|&k| spread * bound(k)).sum::<f64>() * dt;
            assert!((total - sum * sum).abs() < 1e-12 * sum * sum, "{total}");
        }
    }

    #[test]
    fn a_bad_range_is_refused() {
        for rad_s in [0.0, -3.0, f64::NAN, 0.1] {
            let s = ClipSettings {
                range: GyroRange::FullScale { rad_s },
                ..ClipSettings::default()
            };
            assert!(s.validate().is_err(), "{rad_s}");
        }
    }
}
