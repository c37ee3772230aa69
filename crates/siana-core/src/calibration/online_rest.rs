//! Phase I one sample at a time (the streaming driver's): the first still
//! period is found window by window
//! (the batch [`detect_rest`](crate::calibration::rest::detect_rest) test,
//! the same windows and thresholds: stillness alone, the deviations of
//! both sensors about their window means, so no gyro offset, accelerometer
//! offset or scale hides a rest) and calibrated from running sums, so
//! no rest samples are kept.
//!
//! Per sample (`f32` only): two vector additions, two dot products, one
//! addition (Σ‖a‖², for the vector deviation) and a square root into the
//! window's sums. Once a window: the still test and the run's compensated
//! `f32` sums; `f64` only once a rest is found (the calibration).
//! State: the window's sums, and the still test's five bounds as `f32`
//! (20 bytes, not the whole `RestSettings`' 72). Without a still period in its first 2.7 s the stream calibrates
//! from the gait of those seconds ([`stream_gait`](super::stream_gait),
//! the `stream-gait` feature; the batch from the whole recording's,
//! [`crate::calibration::gait`]): docs/streaming.md, row "Rest".
//!
//! K_A is the batch's default closed form (shortest-arc rotation × scale,
//! [`closed_form`](crate::calibration::accelerometer::closed_form)), fed
//! the rest's window means: the mean of the means and `Σ‖A_i‖²`, `Σ‖A_i‖⁴`
//! are all the closed form reads, and they accumulate. The batch uses ten
//! overlapping windows; here every still-test window is one `A_i` — on a
//! rest both give the same mean direction and scale to the noise of one
//! window mean. The gyroscope bias is the rest mean (eq. 13). K_ω is left
//! at the identity: from rest data it is weakly determined (SPEC §3.4) and
//! the batch's regularised fit stays at or next to the identity; the
//! difference is part of the streaming/batch agreement measured in
//! `tests/stream_agreement.rs`.

use super::rest::{RestSettings, FALLBACK_MIN_REST_S};
use super::{closed_form_of_sums, Calibration, GRAVITY_MG};
use crate::error::CoreError;
use crate::math::{Mat3, Vec3};
use crate::sensor::STANDARD_GRAVITY_M_S2;

use crate::math32::{add, dot, norm, scale, sqrtf, V3};

/// g in `f32`, for the window means in mG.
const G_F32: f32 = STANDARD_GRAVITY_M_S2 as f32;

/// Sums over one still-test window (f32 per sample; the window is short).
#[derive(Debug, Clone, Copy, Default)]
struct Window {
    n: u32,
    acc: V3,
    gyr: V3,
    gyr2: f32,
    acc2: f32,
    acc_norm: f32,
    acc_norm2: f32,
}

/// Sums over the still run so far (updated once per window), each an
/// `f32` with Neumaier's compensation: no `f64` (soft-float on a
/// Cortex-M4F) inside `push`, and a sum of up to a few hundred windows
/// exact to about one `f32` rounding of the total, as the `f64` sum was
/// to within its inputs' (issue 20).
#[derive(Debug, Clone, Copy, Default)]
struct Run {
    start: u64,
    samples: u64,
    acc: [Sum; 3],
    gyr: [Sum; 3],
    /// Σ‖A_i‖², Σ‖A_i‖⁴ of the window means in mG.
    sum2: Sum,
    sum4: Sum,
}

/// A compensated `f32` sum (Neumaier 1974): `hi + lo` carries what each
/// addition rounded off.
#[derive(Debug, Clone, Copy, Default)]
struct Sum {
    hi: f32,
    lo: f32,
}

impl Sum {
    fn add(&mut self, x: f32) {
        let t = self.hi + x;
        self.lo += if libm::fabsf(self.hi) >= libm::fabsf(x) {
            (self.hi - t) + x
        } else {
            (x - t) + self.hi
        };
        self.hi = t;
    }
    /// The sum, in `f64` (once, at the calibration).
    fn value(&self) -> f64 {
        f64::from(self.hi) + f64::from(self.lo)
    }
}

/// The rest a stream was calibrated from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamRest {
    /// Samples `[start, end)`.
    pub start: u64,
    pub end: u64,
    pub calibration: Calibration,
    /// Mean calibrated acceleration over the rest, m/s² (initial tilt).
    pub mean_acc_m_s2: Vec3,
    /// A short still run (≥ [`FALLBACK_MIN_REST_S`]) used until a rest of
    /// `min_duration_s` starting within `max_start_s` arrives, which then
    /// replaces it.
    pub provisional: bool,
    /// No rest: calibrated from the first strides' gait
    /// ([`stream_gait`](super::stream_gait)); `start..end` is then the
    /// first stance the trajectory starts from.
    pub gait: bool,
}

impl StreamRest {
    /// The note a calibration from the gait carries (the batch's
    /// `summary.notes` has its own), `None` from a rest.
    pub fn note(&self) -> Option<&'static str> {
        self.gait.then_some(super::stream_gait::NOTE)
    }
}

/// The still test's bounds (`f32`, squared where compared squared),
/// from [`RestSettings`] once at construction.
#[derive(Debug, Clone, Copy)]
struct StillBounds {
    gyr_dev2: f32,
    acc_dev2: f32,
    acc_norm_sd2: f32,
    /// |‖mean a‖ − g| bound, m/s².
    acc_off_g: f32,
    gyr_mean: f32,
}

/// Finds the first rest and calibrates from it.
#[derive(Debug, Clone)]
pub struct RestCalibrator {
    bounds: StillBounds,
    window_len: u32,
    min_len: u64,
    fallback_len: u64,
    max_len: u64,
    max_start: u64,
    window: Window,
    run: Option<Run>,
    count: u64,
    provisional_given: bool,
    done: bool,
    /// Raw samples a stream keeps for a calibration from the gait when no
    /// rest comes ([`stream_gait::BUFFER_S`](super::stream_gait::BUFFER_S),
    /// at most its history's length; here, in the struct's padding, so
    /// that the analyser's layout does not move).
    gait_samples: u32,
}

impl RestCalibrator {
    pub fn new(settings: &RestSettings, fs: f64) -> Result<Self, CoreError> {
        settings.validate()?;
        let w = (libm::round(settings.window_s * fs) as u32).max(1);
        let min_len = (libm::ceil(settings.min_duration_s * fs - 1e-9) as u64).max(1);
        let fallback_len =
            (libm::ceil(FALLBACK_MIN_REST_S.min(settings.min_duration_s) * fs - 1e-9) as u64)
                .max(1);
        let sq = |b: f64| {
            let b = b as f32;
            b * b
        };
        Ok(RestCalibrator {
            bounds: StillBounds {
                gyr_dev2: sq(settings.gyr_dev_bound_rad_s()),
                acc_dev2: sq(settings.acc_dev_bound_m_s2()),
                acc_norm_sd2: sq(settings.acc_norm_sd_bound_m_s2()),
                acc_off_g: (settings.acc_scale_tolerance * STANDARD_GRAVITY_M_S2) as f32,
                gyr_mean: settings.gyro_offset_max_rad_s as f32,
            },
            window_len: w,
            min_len,
            fallback_len,
            max_len: (libm::round(settings.max_duration_s * fs) as u64).max(min_len),
            max_start: libm::round(settings.max_start_s * fs) as u64,
            window: Window::default(),
            run: None,
            count: 0,
            provisional_given: false,
            done: false,
            gait_samples: 1,
        })
    }

    /// Sets the gait buffer's length for a history of `n` samples at `fs`
    /// (once, at construction).
    pub fn set_gait_samples(&mut self, n: usize, fs: f64) {
        let want = libm::round(super::stream_gait::BUFFER_S * fs) as usize;
        self.gait_samples = want.clamp(1, n.max(1)) as u32;
    }

    /// Whether the still run so far is long enough to be a rest when it
    /// ends (at least the provisional one's 0.2 s): a stream keeps no raw
    /// samples for the gait then (they would only be dropped).
    pub fn holds_rest(&self) -> bool {
        self.run.is_some_and(|r| r.samples >= self.fallback_len)
    }

    /// The stream was calibrated from its gait: as after a provisional
    /// rest, only a full rest (within `max_start_s`) replaces it, and the
    /// search stops after that (no per-sample sums for the rest of a run
    /// that never stands still).
    pub fn gait_given(&mut self) {
        self.provisional_given = true;
    }

    /// The gait buffer's length, samples.
    pub fn gait_samples(&self) -> u64 {
        u64::from(self.gait_samples)
    }

    /// The next sample (local frame, SI); the rest and calibration once found.
    ///
    /// `#[inline]`: compiled in the caller's package, so the firmware's
    /// push (opt-level 3) has it at its level while the rest of siana-core
    /// is built for size there (firmware/Cargo.toml: 3.6 instructions a
    /// sample less than at "s", scripts/mcu.sh's run). The check that
    /// the search is over is inlined into the caller's push: a call that
    /// returns `None` for every sample after the rest cost the firmware
    /// ≈ 25 instructions a sample (`scripts/mcu.sh`'s run).
    #[inline(always)]
    pub fn push(&mut self, acc: V3, gyr: V3) -> Option<StreamRest> {
        if self.done {
            return None;
        }
        self.push_searching(acc, gyr)
    }

    /// [`push`](Self::push) while the search goes on.
    #[inline]
    fn push_searching(&mut self, acc: V3, gyr: V3) -> Option<StreamRest> {
        let w = &mut self.window;
        w.n += 1;
        w.acc = add(w.acc, acc);
        w.gyr = add(w.gyr, gyr);
        w.gyr2 += dot(gyr, gyr);
        let a2 = dot(acc, acc);
        w.acc2 += a2;
        let an = sqrtf(a2);
        w.acc_norm += an;
        w.acc_norm2 += a2;
        self.count += 1;
        if w.n < self.window_len {
            return None;
        }
        let window = core::mem::take(&mut self.window);
        let start = self.count - u64::from(window.n);
        if self.still(&window) {
            let run = self.run.get_or_insert(Run {
                start,
                ..Run::default()
            });
            // Via u32: one VCVT (the window is at most a few hundred samples).
            let n = window.n as f32;
            let mean_mg: V3 = core::array::from_fn(|i| window.acc[i] / n / G_F32 * 1e3);
            let m2 = dot(mean_mg, mean_mg);
            for i in 0..3 {
                run.acc[i].add(window.acc[i]);
                run.gyr[i].add(window.gyr[i]);
            }
            run.sum2.add(m2);
            run.sum4.add(m2 * m2);
            run.samples += u64::from(window.n);
            if run.samples >= self.max_len {
                return self.finish_run(false);
            }
        } else if let Some(run) = self.run {
            if run.start <= self.max_start && run.samples >= self.min_len {
                return self.finish_run(false);
            }
            if run.samples >= self.fallback_len && !self.provisional_given {
                self.provisional_given = true;
                return self.finish_run(true);
            }
            self.run = None;
        }
        // A full rest can no longer start: stop looking once one was used.
        if self.run.is_none() && self.count > self.max_start && self.provisional_given {
            self.done = true;
        }
        None
    }

    /// End of input: a still run that reaches it is a rest if long enough
    /// (the batch closes it there too).
    pub fn flush(&mut self) -> Option<StreamRest> {
        let run = self.run?;
        if self.done {
            return None;
        }
        let full = run.start <= self.max_start && run.samples >= self.min_len;
        if full || (run.samples >= self.fallback_len && !self.provisional_given) {
            return self.finish_run(!full);
        }
        None
    }

    /// The batch's still test of one window (`rest.rs`: the deviations of
    /// both sensors about their window means, then the plausibility of the
    /// means), from its sums, in `f32` (once a window).
    fn still(&self, w: &Window) -> bool {
        let b = &self.bounds;
        let n = w.n as f32;
        let gyr_mean = scale(w.gyr, 1.0 / n);
        let acc_mean = scale(w.acc, 1.0 / n);
        // E‖x − x̄‖² = E‖x‖² − ‖x̄‖².
        let gyr_dev2 = w.gyr2 / n - dot(gyr_mean, gyr_mean);
        let acc_dev2 = w.acc2 / n - dot(acc_mean, acc_mean);
        let norm_mean = w.acc_norm / n;
        let norm_sd2 = w.acc_norm2 / n - norm_mean * norm_mean;
        let g = STANDARD_GRAVITY_M_S2 as f32;
        // NaN fails every comparison: not still.
        gyr_dev2 <= b.gyr_dev2
            && acc_dev2 <= b.acc_dev2
            && norm_sd2 <= b.acc_norm_sd2
            && libm::fabsf(norm(acc_mean) - g) <= b.acc_off_g
            && norm(gyr_mean) <= b.gyr_mean
    }

    // Once per rest found (f64): out of line, so that the firmware's
    // disassembly check (scripts/mcu_f64.py) tells it apart from `push`.
    #[inline(never)]
    fn finish_run(&mut self, provisional: bool) -> Option<StreamRest> {
        let run = self.run.take()?;
        self.done |= !provisional;
        let n = run.samples as f64;
        let acc_mean = Vec3(run.acc.map(|x| x.value() / n));
        let bias = Vec3(run.gyr.map(|x| x.value() / n));
        let acc_mean_mg = acc_mean * (GRAVITY_MG / STANDARD_GRAVITY_M_S2);
        let k_a = closed_form_of_sums(acc_mean_mg, run.sum2.value(), run.sum4.value())?;
        let calibration = Calibration {
            k_a,
            gyro_bias_rad_s: bias,
            k_omega: Mat3::IDENTITY,
            acc_offset_m_s2: None,
        };
        Some(StreamRest {
            start: run.start,
            end: run.start + run.samples,
            calibration,
            mean_acc_m_s2: k_a.mul_vec(acc_mean),
            provisional,
            gait: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `still` samples at rest (gravity up, a gyro offset), then a foot
    /// swinging: the rest found and what it calibrates.
    fn run(still: u64, fs: f64) -> (Option<StreamRest>, u64) {
        let mut c = RestCalibrator::new(&RestSettings::default(), fs).unwrap();
        let g = STANDARD_GRAVITY_M_S2 as f32;
        for k in 0..still + 200 {
            let (acc, gyr) = if k < still {
                ([0.0, 0.0, g], [0.01, -0.02, 0.005])
            } else {
                let w = if k % 2 == 0 { 3.0 } else { -3.0 };
                ([w, 0.0, g + w], [w, 0.5 * w, 0.0])
            };
            if let Some(rest) = c.push(acc, gyr) {
                return (Some(rest), k + 1);
            }
        }
        (c.flush(), still + 200)
    }

    #[test]
    fn a_still_start_is_the_rest_and_its_means_calibrate() {
        // 1 s at 100 Hz: ten 0.1 s windows, closed by the first moving one.
        let (rest, at) = run(100, 100.0);
        let rest = rest.unwrap();
        assert_eq!((rest.start, rest.end, rest.provisional, at), (0, 100, false, 110));
        let b = rest.calibration.gyro_bias_rad_s;
        // f32 sums of 100 equal values: exact to a few f32 roundings.
        for (got, want) in b.0.iter().zip([0.01, -0.02, 0.005]) {
            assert!((got - want).abs() < 1e-8, "{b:?}");
        }
        // Gravity read exactly along z: K_A is the identity, the tilt 1 g up.
        let k = rest.calibration.k_a;
        assert!(k.frobenius_distance(&Mat3::IDENTITY) < 1e-6, "{k:?}");
        let up = rest.mean_acc_m_s2;
        assert!((up - Vec3::Z * STANDARD_GRAVITY_M_S2).norm() < 1e-5, "{up:?}");
    }

    #[test]
    fn a_still_run_shorter_than_a_rest_is_provisional_and_moving_is_none() {
        // 0.3 s: under the 0.5 s rest, over the 0.2 s provisional one.
        let (rest, _) = run(30, 100.0);
        let rest = rest.unwrap();
        assert!(rest.provisional);
        assert_eq!((rest.start, rest.end), (0, 30));
        // Moving from the first sample: no rest.
        assert_eq!(run(0, 100.0).0, None);
    }
}
