//! The standing rest at the start of a recording (SPEC §3: "a rest period at
//! the start of the recording (typically 10 s …) is the only reference").
//!
//! [`detect_rest`] finds it automatically; [`RestPeriod::from_seconds`]
//! validates one given by the user. Intervals are `[start, end)` in samples.
//!
//! # The still test: stillness alone
//!
//! The series is cut into consecutive windows of `window_s` (default 0.1 s).
//! A still sensor reads a constant — its zero-rate offset, gravity through
//! its scale and offset — plus white noise. The test reads only how much
//! each sensor *varies* about its own window mean, never what the mean is,
//! so a rest is found whatever the gyro offset (MPU-6050 class parts allow
//! ±20 °/s per axis), the accelerometer offset (±150 mG) or scale (±10 %).
//! A window is *still* when
//!
//! 1. RMS of ‖ω − mean ω‖ ≤ k·√3·σ_ω — three axes of white noise of σ_ω
//!    each (default σ_ω = 0.01 rad/s; the PyShoe IMU measures 0.008), and
//! 2. RMS of ‖a − mean a‖ ≤ k·√3·σ_a — the same for the accelerometer
//!    (default σ_a = 0.03 m/s²; PyShoe 0.017–0.03): a foot that turns or
//!    slides moves the gravity vector across the axes even when ‖a‖ stays
//!    1 g, which the vector deviation sees; and the standard deviation of
//!    ‖a‖ ≤ k·σ_a — along gravity, where one axis of noise is all a still
//!    sensor shows (the bound before issue 18, which keeps a rest from
//!    running into the first step's small changes of ‖a‖),
//!
//! with k = `noise_factor` (default 3). σ_ω and σ_a are noise *bounds*
//! stated for the sensor class (a consumer MEMS gyro's noise density of
//! ≈ 0.005–0.015 °/s/√Hz over a 100 Hz band is 0.001–0.003 rad/s; an
//! accelerometer's 100–300 µg/√Hz is 0.01–0.03 m/s²), not fitted to a trial:
//! the PyShoe values are where they were checked (36 of 43 trials have a
//! rest at their start, the other 7 start walking within 0.4 s; `siana
//! calibrate` on each).
//!
//! Two plausibility bounds on the means follow; a window quiet by 1–2 but
//! failing one is not a rest, and the error names what it read instead:
//!
//! 3. |mean ‖a‖ − g| ≤ `acc_scale_tolerance`·g (default 40 %): the largest
//!    errors a consumer part shows together (scale ±10 %, offset ±150 mG per
//!    axis, 260 mG in norm) read 0.64–1.39 g; a wrong unit (×9.81, ×1000,
//!    ÷1000) or a saturated accelerometer is far outside.
//! 4. ‖mean ω‖ ≤ `gyro_offset_max_rad_s` (default 1 rad/s = 57 °/s, beyond
//!    ±20 °/s on all three axes, 0.60 rad/s): a gyro that reads more while
//!    the accelerometer is still is not an offset but a unit read wrongly
//!    (deg/s taken as rad/s) or a saturated axis.
//!
//! The rest is the first run of consecutive still windows that starts within
//! `max_start_s` of the beginning and lasts at least `min_duration_s`,
//! truncated to `max_duration_s` (default 10 s, the seed's typical rest).
//!
//! `min_duration_s` defaults to 0.5 s: at 200 Hz that is the 100 samples the
//! longest gyroscope window needs (SPEC §3.4, k ≤ 100), and it averages the
//! gyro offset down to σ_ω/√100 = 0.001 rad/s.
//!
//! # What one rest calibrates
//!
//! The rest's mean angular rate is the gyro offset (all of it, whatever its
//! size), and its mean acceleration gives gravity's direction and magnitude
//! (K_A, [`accelerometer`](super::accelerometer)). How the magnitude error
//! is split between a scale and an offset along gravity — which one rest
//! cannot tell apart — is [`crate::strides::inertial::offset_share`].

use crate::error::CoreError;
pub use crate::error::NoRestFound;
use crate::math::Vec3;
#[cfg(feature = "alloc")]
use crate::sensor::ImuSeries;
use crate::sensor::STANDARD_GRAVITY_M_S2;

/// A rest period `[start, end)` in samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RestPeriod {
    pub start: usize,
    pub end: usize,
}

impl RestPeriod {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.end.saturating_sub(self.start)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Start time, s.
    pub fn start_s(&self, sample_rate_hz: f64) -> f64 {
        self.start as f64 / sample_rate_hz
    }
    /// End time (exclusive), s.
    pub fn end_s(&self, sample_rate_hz: f64) -> f64 {
        self.end as f64 / sample_rate_hz
    }

    /// A user-given rest `[start_s, end_s)` (e.g. `--rest 0,10`) for a series
    /// of `len` samples at `sample_rate_hz`. Times are rounded to the nearest
    /// sample; the rest must be non-empty and lie inside the recording.
    pub fn from_seconds(
        start_s: f64,
        end_s: f64,
        sample_rate_hz: f64,
        len: usize,
    ) -> Result<RestPeriod, CoreError> {
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(CoreError::setting(
                "rate",
                "sample rate must be a positive number of Hz",
            ));
        }
        if !(start_s.is_finite() && end_s.is_finite()) || start_s < 0.0 || end_s <= start_s {
            return Err(CoreError::setting_with(
                "rest",
                "rest must be START,END seconds with 0 <= START < END, got {},{}",
                &[start_s, end_s],
            ));
        }
        let duration_s = len as f64 / sample_rate_hz;
        // Half a sample of slack so `--rest 0,<duration>` is accepted.
        if end_s > duration_s + 0.5 / sample_rate_hz {
            return Err(CoreError::setting_with(
                "rest",
                "rest ends at {} s but the recording lasts {:.3} s",
                &[end_s, duration_s],
            ));
        }
        let start = libm::round(start_s * sample_rate_hz) as usize;
        let end = (libm::round(end_s * sample_rate_hz) as usize).min(len);
        if end <= start {
            return Err(CoreError::setting_with(
                "rest",
                "rest {}..{} s is shorter than one sample at {} Hz",
                &[start_s, end_s, sample_rate_hz],
            ));
        }
        Ok(RestPeriod { start, end })
    }
}

/// Settings of the automatic rest detector (module docs give the physics).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RestSettings {
    /// Length of one still-test window, s.
    pub window_s: f64,
    /// Largest steady angular rate ‖mean ω‖ a still window may read, rad/s:
    /// a plausibility bound far above any zero-rate offset (module docs, 4).
    pub gyro_offset_max_rad_s: f64,
    /// Gyro white-noise standard deviation per axis, rad/s.
    pub gyro_noise_rad_s: f64,
    /// Accelerometer white-noise standard deviation per axis, m/s².
    pub acc_noise_m_s2: f64,
    /// Accepted |mean ‖a‖ − g| as a fraction of g (module docs, 3).
    pub acc_scale_tolerance: f64,
    /// How many noise standard deviations a still window may show.
    pub noise_factor: f64,
    /// Shortest rest accepted, s.
    pub min_duration_s: f64,
    /// The rest is truncated to this length, s.
    pub max_duration_s: f64,
    /// The rest must start within this time from the beginning, s.
    pub max_start_s: f64,
}

impl Default for RestSettings {
    fn default() -> Self {
        RestSettings {
            window_s: 0.1,
            gyro_offset_max_rad_s: 1.0,
            gyro_noise_rad_s: 0.01,
            acc_noise_m_s2: 0.03,
            acc_scale_tolerance: 0.4,
            noise_factor: 3.0,
            min_duration_s: 0.5,
            max_duration_s: 10.0,
            max_start_s: 10.0,
        }
    }
}

impl RestSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        let positive = [
            ("rest.window_s", self.window_s),
            ("rest.gyro_offset_max_rad_s", self.gyro_offset_max_rad_s),
            ("rest.gyro_noise_rad_s", self.gyro_noise_rad_s),
            ("rest.acc_noise_m_s2", self.acc_noise_m_s2),
            ("rest.acc_scale_tolerance", self.acc_scale_tolerance),
            ("rest.noise_factor", self.noise_factor),
            ("rest.min_duration_s", self.min_duration_s),
            ("rest.max_duration_s", self.max_duration_s),
        ];
        CoreError::require_positive(&positive)?;
        if !(self.max_start_s.is_finite() && self.max_start_s >= 0.0) {
            return Err(CoreError::setting("rest.max_start_s", "must be >= 0"));
        }
        if self.max_duration_s < self.min_duration_s {
            return Err(CoreError::setting(
                "rest.max_duration_s",
                "must be at least rest.min_duration_s",
            ));
        }
        Ok(())
    }
}

/// The still-test statistics of one window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowStats {
    /// RMS of ‖ω − mean ω‖, rad/s.
    pub gyr_dev_rad_s: f64,
    /// RMS of ‖a − mean a‖, m/s².
    pub acc_dev_m_s2: f64,
    /// Standard deviation of ‖a‖, m/s².
    pub acc_norm_sd_m_s2: f64,
    /// ‖mean a‖, m/s².
    pub acc_mean_m_s2: f64,
    /// ‖mean ω‖, rad/s.
    pub gyr_mean_rad_s: f64,
}

impl WindowStats {
    /// The statistics of one window of both sensors (equal lengths ≥ 1).
    pub fn of(acc: &[Vec3], gyr: &[Vec3]) -> WindowStats {
        let n = acc.len().max(1) as f64;
        let dev = |v: &[Vec3]| {
            let mean = Vec3::mean(v).unwrap_or(Vec3::ZERO);
            let rms = libm::sqrt(v.iter().map(|&x| (x - mean).norm_squared()).sum::<f64>() / n);
            (rms, mean.norm())
        };
        let (gyr_dev_rad_s, gyr_mean_rad_s) = dev(gyr);
        let (acc_dev_m_s2, acc_mean_m_s2) = dev(acc);
        let norm_mean = acc.iter().map(|a| a.norm()).sum::<f64>() / n;
        let acc_norm_sd_m_s2 = libm::sqrt(
            acc.iter()
                .map(|a| {
                    let d = a.norm() - norm_mean;
                    d * d
                })
                .sum::<f64>()
                / n,
        );
        WindowStats {
            gyr_dev_rad_s,
            acc_dev_m_s2,
            acc_norm_sd_m_s2,
            acc_mean_m_s2,
            gyr_mean_rad_s,
        }
    }
}

/// Why one window failed the still test (for the error message).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    Still,
    /// The sensors vary more than their noise: the foot moves.
    Moving,
    /// Quiet, but ‖a‖ (m/s²) is not gravity within the tolerance: a unit
    /// or a saturated accelerometer.
    NotOneG(f64),
    /// Quiet, but the gyro reads a steady rate (rad/s) no zero-rate offset
    /// reaches: a unit (deg/s read as rad/s) or a saturated axis.
    SteadyRate(f64),
}

impl RestSettings {
    /// Bound on [`WindowStats::gyr_dev_rad_s`], rad/s (module docs, 1).
    pub fn gyr_dev_bound_rad_s(&self) -> f64 {
        self.noise_factor * libm::sqrt(3.0) * self.gyro_noise_rad_s
    }
    /// Bound on [`WindowStats::acc_dev_m_s2`], m/s² (module docs, 2).
    pub fn acc_dev_bound_m_s2(&self) -> f64 {
        self.noise_factor * libm::sqrt(3.0) * self.acc_noise_m_s2
    }
    /// Bound on [`WindowStats::acc_norm_sd_m_s2`], m/s² (module docs, 2).
    pub fn acc_norm_sd_bound_m_s2(&self) -> f64 {
        self.noise_factor * self.acc_noise_m_s2
    }
    /// The still test of one window (module docs).
    pub fn verdict(&self, w: &WindowStats) -> Verdict {
        // NaN fails every comparison: not still.
        let quiet = w.gyr_dev_rad_s <= self.gyr_dev_bound_rad_s()
            && w.acc_dev_m_s2 <= self.acc_dev_bound_m_s2()
            && w.acc_norm_sd_m_s2 <= self.acc_norm_sd_bound_m_s2();
        if !quiet {
            Verdict::Moving
        } else if libm::fabs(w.acc_mean_m_s2 - STANDARD_GRAVITY_M_S2)
            .partial_cmp(&(self.acc_scale_tolerance * STANDARD_GRAVITY_M_S2))
            .is_none_or(|o| o.is_gt())
        {
            Verdict::NotOneG(w.acc_mean_m_s2)
        } else if w
            .gyr_mean_rad_s
            .partial_cmp(&self.gyro_offset_max_rad_s)
            .is_none_or(|o| o.is_gt())
        {
            Verdict::SteadyRate(w.gyr_mean_rad_s)
        } else {
            Verdict::Still
        }
    }
}

/// Shortest still run the stream's provisional rest accepts, s: two of the
/// detector's 0.1 s windows, enough for the ten eq. 12 window means. The
/// batch's fallback no longer takes such a run (issue 18): a still run
/// under the rest's `min_duration_s` is a walking foot-flat, and the
/// calibration from every stance of the gait (`RestSource::Gait`) reads
/// more than one of them (PyShoe trials with their rest cut off: distance
/// within 1.6 % of the original's, against up to −4 % from a 0.2 s run).
pub const FALLBACK_MIN_REST_S: f64 = 0.2;

/// Finds the standing rest near the start of `series` (module docs).
#[cfg(feature = "alloc")]
pub fn detect_rest(series: &ImuSeries, settings: &RestSettings) -> Result<RestPeriod, CoreError> {
    settings.validate()?;
    series.validate()?;
    let rate = series.sample_rate_hz;
    let w = (libm::round(settings.window_s * rate) as usize).max(1);
    let min_len = (libm::ceil(settings.min_duration_s * rate - 1e-9) as usize).max(1);
    let max_len = (libm::round(settings.max_duration_s * rate) as usize).max(min_len);
    let max_start = libm::round(settings.max_start_s * rate) as usize;
    let windows = series.len() / w;

    let mut run_start: Option<usize> = None;
    let mut longest = (0usize, 0usize); // (start, len) of the longest still run seen
    let bounds = (
        settings.gyr_dev_bound_rad_s(),
        settings.acc_dev_bound_m_s2(),
    );
    let mut seen = NoRestFound {
        min_duration_s: settings.min_duration_s as f32,
        max_start_s: settings.max_start_s as f32,
        bounds: (bounds.0 as f32, bounds.1 as f32),
        ..NoRestFound::default()
    };
    // The quietest window, by its larger deviation relative to its bound.
    let mut quietest = f64::INFINITY;
    for i in 0..=windows {
        let verdict = if i < windows {
            let r = i * w..(i + 1) * w;
            let stats = WindowStats::of(&series.acc_m_s2[r.clone()], &series.gyr_rad_s[r]);
            let q = (stats.gyr_dev_rad_s / bounds.0).max(stats.acc_dev_m_s2 / bounds.1);
            if q < quietest {
                quietest = q;
                seen.quietest = Some((stats.gyr_dev_rad_s as f32, stats.acc_dev_m_s2 as f32));
            }
            settings.verdict(&stats)
        } else {
            Verdict::Moving // sentinel: closes a run that reaches the end
        };
        match verdict {
            Verdict::NotOneG(g) => {
                seen.off_gravity_m_s2.get_or_insert(g as f32);
            }
            Verdict::SteadyRate(r) => {
                seen.steady_rate_rad_s.get_or_insert(r as f32);
            }
            _ => {}
        }
        match (verdict == Verdict::Still, run_start) {
            (true, None) => run_start = Some(i * w),
            (false, Some(start)) => {
                let len = i * w - start;
                if len >= min_len && start <= max_start {
                    return Ok(RestPeriod {
                        start,
                        end: start + len.min(max_len),
                    });
                }
                if len > longest.1 && start <= max_start {
                    longest = (start, len);
                }
                run_start = None;
            }
            (true, Some(start)) if (i + 1) * w - start >= max_len => {
                return Ok(RestPeriod {
                    start,
                    end: start + max_len,
                });
            }
            _ => {}
        }
        if run_start.is_none() && (i + 1) * w > max_start {
            break;
        }
    }
    if longest.1 > 0 {
        seen.longest_s = Some((
            (longest.0 as f64 / rate) as f32,
            (longest.1 as f64 / rate) as f32,
        ));
    }
    Err(CoreError::NoRest(seen))
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;

    fn series(acc: Vec3, gyr: Vec3, n: usize) -> ImuSeries {
        ImuSeries {
            sample_rate_hz: 100.0,
            acc_m_s2: vec![acc; n],
            gyr_rad_s: vec![gyr; n],
        }
    }

    #[test]
    fn from_seconds_rounds_and_validates() {
        let r = RestPeriod::from_seconds(0.0, 10.0, 400.0, 4000).unwrap();
        assert_eq!(
            r,
            RestPeriod {
                start: 0,
                end: 4000
            }
        );
        assert_eq!(
            RestPeriod::from_seconds(1.0, 2.5, 200.0, 1000).unwrap(),
            RestPeriod {
                start: 200,
                end: 500
            }
        );
        for (a, b) in [
            (2.0, 1.0),
            (-1.0, 1.0),
            (0.0, 11.0),
            (f64::NAN, 1.0),
            (0.0, 0.001),
        ] {
            let e = RestPeriod::from_seconds(a, b, 400.0, 4000);
            assert!(
                matches!(e, Err(CoreError::InvalidSetting { name: "rest", .. })),
                "{a},{b}: {e:?}"
            );
        }
    }

    #[test]
    fn still_then_moving_is_found_and_capped() {
        let g = Vec3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2);
        let mut s = series(g, Vec3::new(0.01, 0.0, 0.0), 2000);
        for i in 1200..2000 {
            s.gyr_rad_s[i] = Vec3::new(3.0 * libm::sin(i as f64 * 0.1), 0.0, 0.0);
        }
        let r = detect_rest(&s, &RestSettings::default()).unwrap();
        assert_eq!(
            r,
            RestPeriod {
                start: 0,
                end: 1000
            },
            "capped at max 10 s"
        );
        let short = RestSettings {
            max_duration_s: 2.0,
            ..RestSettings::default()
        };
        assert_eq!(
            detect_rest(&s, &short).unwrap(),
            RestPeriod { start: 0, end: 200 }
        );
    }

    #[test]
    fn no_rest_names_what_was_looked_for() {
        let g = Vec3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2);
        let mut s = series(g, Vec3::ZERO, 500);
        for i in 0..500 {
            s.gyr_rad_s[i] = Vec3::new(0.0, 2.0 * libm::sin(i as f64 * 0.3), 0.0);
        }
        let e = detect_rest(&s, &RestSettings::default()).unwrap_err();
        let msg = alloc::format!("{e}");
        assert!(
            msg.contains("no rest found") && msg.contains("0.50 s"),
            "{msg}"
        );
        assert!(msg.contains("moves throughout"), "{msg}");
        // mG read as m/s²: quiet but 1000 × g.
        let e = detect_rest(
            &series(g * (1000.0 / STANDARD_GRAVITY_M_S2), Vec3::ZERO, 500),
            &RestSettings::default(),
        );
        assert!(alloc::format!("{}", e.unwrap_err()).contains("check the accelerometer unit"));
        // deg/s read as rad/s: a 3 °/s offset reads 3 "rad/s", steadily.
        let e = detect_rest(
            &series(g, Vec3::new(3.0, 0.0, 0.0), 500),
            &RestSettings::default(),
        );
        assert!(alloc::format!("{}", e.unwrap_err()).contains("check the gyroscope unit"));
        // Empty input: an error, not a panic.
        assert!(detect_rest(&series(g, Vec3::ZERO, 0), &RestSettings::default()).is_err());
    }

    #[test]
    fn offsets_and_scale_do_not_hide_a_rest() {
        // ±20 °/s per axis, 150 mG on every axis and a 10 % scale, with
        // noise at the PyShoe level: the rest is still found, whole.
        use rand_core::{RngCore, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(0x1234_5678);
        // Uniform with unit variance: [-√3, √3).
        let mut noise = move || {
            ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * libm::sqrt(3.0)
        };
        for (sign, scale) in [(1.0, 1.1), (-1.0, 0.9)] {
            let b = Vec3::new(1.0, -1.0, 1.0) * (sign * 20f64.to_radians());
            let o = Vec3::new(1.0, 1.0, -1.0) * (sign * 0.15 * STANDARD_GRAVITY_M_S2);
            let mut s = series(Vec3::ZERO, Vec3::ZERO, 700);
            for i in 0..700 {
                let n =
                    |f: &mut dyn FnMut() -> f64, sd: f64| Vec3::new(f() * sd, f() * sd, f() * sd);
                s.acc_m_s2[i] =
                    Vec3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2) * scale + o + n(&mut noise, 0.02);
                s.gyr_rad_s[i] = b + n(&mut noise, 0.008);
            }
            for i in 600..700 {
                s.gyr_rad_s[i] = b + Vec3::new(3.0 * libm::sin(i as f64 * 0.2), 0.0, 0.0);
            }
            assert_eq!(
                detect_rest(&s, &RestSettings::default()).unwrap(),
                RestPeriod { start: 0, end: 600 },
                "{sign} {scale}"
            );
        }
    }

    #[test]
    fn a_turning_foot_is_not_still_though_a_stays_1_g() {
        // The foot turns at 0.9 rad/s about X: ‖a‖ stays 1 g, the gyro
        // reads a steady rate within the plausibility bound, but gravity
        // moves across the axes: 0.09 rad in a 0.1 s window, an RMS
        // deviation of g·0.09/√12 = 0.25 m/s², above the 0.16 bound.
        let g = STANDARD_GRAVITY_M_S2;
        let mut s = series(Vec3::ZERO, Vec3::new(0.9, 0.0, 0.0), 500);
        for i in 0..500 {
            let t = i as f64 / 100.0 * 0.9;
            s.acc_m_s2[i] = Vec3::new(0.0, g * libm::sin(t), g * libm::cos(t));
        }
        assert!(detect_rest(&s, &RestSettings::default()).is_err());
    }

    #[test]
    fn later_rest_is_found_when_the_start_moves() {
        let g = Vec3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2);
        let mut s = series(g, Vec3::ZERO, 1000);
        for i in 0..300 {
            s.gyr_rad_s[i] = Vec3::new(0.0, 0.0, 2.0 * libm::sin(i as f64 * 0.3));
        }
        assert_eq!(
            detect_rest(&s, &RestSettings::default()).unwrap(),
            RestPeriod {
                start: 300,
                end: 1000
            }
        );
        let early = RestSettings {
            max_start_s: 2.0,
            ..RestSettings::default()
        };
        assert!(detect_rest(&s, &early).is_err());
    }
}
