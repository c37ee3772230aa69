//! The standing rest at the start of a recording (SPEC §3: "a rest period at
//! the start of the recording (typically 10 s …) is the only reference").
//!
//! [`detect_rest`] finds it automatically; [`RestPeriod::from_seconds`]
//! validates one given by the user. Intervals are `[start, end)` in samples.
//!
//! # The still test
//!
//! The series is cut into consecutive windows of `window_s` (default 0.1 s).
//! A still sensor reads a constant offset plus white noise, so a window is
//! *still* when all four hold:
//!
//! 1. ‖mean ω‖ ≤ `gyro_offset_max_rad_s` — the zero-rate offset a MEMS gyro
//!    may show before calibration (default 0.05 rad/s ≈ 3 °/s, the usual
//!    datasheet bound for consumer parts);
//! 2. RMS of ‖ω − mean ω‖ ≤ k·√3·σ_ω — three axes of white noise of σ_ω
//!    each (default σ_ω = 0.01 rad/s; the PyShoe IMU measures 0.008), k =
//!    `noise_factor` (default 3);
//! 3. standard deviation of ‖a‖ ≤ k·σ_a — at rest ‖a‖ fluctuates by the
//!    noise along gravity (default σ_a = 0.03 m/s²; PyShoe 0.017–0.03);
//! 4. |mean ‖a‖ − g| ≤ `acc_scale_tolerance`·g — a still accelerometer reads
//!    1 g up to its scale error (default 5 %); this also catches wrong units.
//!
//! The rest is the first run of consecutive still windows that starts within
//! `max_start_s` of the beginning and lasts at least `min_duration_s`,
//! truncated to `max_duration_s` (default 10 s, the seed's typical rest).
//!
//! `min_duration_s` defaults to 0.5 s: at 200 Hz that is the 100 samples the
//! longest gyroscope window needs (SPEC §3.4, k ≤ 100), and it averages the
//! gyro bias down to σ_ω/√100 = 0.001 rad/s. On the PyShoe VICON trials this
//! finds 0.5–10 s rests in 36 of 43; the other 7 start moving within 0.4 s
//! and have no such rest (the error says so; pass the rest explicitly or
//! lower the minimum).

use crate::error::CoreError;
#[cfg(feature = "alloc")]
use crate::math::Vec3;
#[cfg(feature = "alloc")]
use crate::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};

/// Shortest still run the fallback rest search accepts, s: two of the
/// detector's 0.1 s windows, enough for the ten eq. 12 window means.
pub const FALLBACK_MIN_REST_S: f64 = 0.2;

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
    /// Largest gyro zero-rate offset ‖b‖ accepted as still, rad/s.
    pub gyro_offset_max_rad_s: f64,
    /// Gyro white-noise standard deviation per axis, rad/s.
    pub gyro_noise_rad_s: f64,
    /// Accelerometer white-noise standard deviation per axis, m/s².
    pub acc_noise_m_s2: f64,
    /// Accepted |mean ‖a‖ − g| as a fraction of g (accelerometer scale error).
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
            gyro_offset_max_rad_s: 0.05,
            gyro_noise_rad_s: 0.01,
            acc_noise_m_s2: 0.03,
            acc_scale_tolerance: 0.05,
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

/// Why one window failed the still test (for the error message).
#[derive(Clone, Copy, PartialEq)]
enum Verdict {
    Still,
    Moving,
    /// Quiet, but ‖a‖ is not near 1 g: a units or scale problem.
    NotOneG(f64),
}

#[cfg(feature = "alloc")]
fn window_verdict(acc: &[Vec3], gyr: &[Vec3], s: &RestSettings) -> Verdict {
    let n = acc.len() as f64;
    let gyr_mean = Vec3::mean(gyr).unwrap_or(Vec3::ZERO);
    let gyr_dev_rms = libm::sqrt(
        gyr.iter()
            .map(|&w| (w - gyr_mean).norm_squared())
            .sum::<f64>()
            / n,
    );
    let acc_norm_mean = acc.iter().map(|a| a.norm()).sum::<f64>() / n;
    let acc_norm_sd = libm::sqrt(
        acc.iter()
            .map(|a| {
                let d = a.norm() - acc_norm_mean;
                d * d
            })
            .sum::<f64>()
            / n,
    );
    let quiet = gyr_mean.norm() <= s.gyro_offset_max_rad_s
        && gyr_dev_rms <= s.noise_factor * libm::sqrt(3.0) * s.gyro_noise_rad_s
        && acc_norm_sd <= s.noise_factor * s.acc_noise_m_s2;
    if !quiet {
        Verdict::Moving
    } else if libm::fabs(acc_norm_mean - STANDARD_GRAVITY_M_S2)
        > s.acc_scale_tolerance * STANDARD_GRAVITY_M_S2
    {
        Verdict::NotOneG(acc_norm_mean)
    } else {
        Verdict::Still
    }
}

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
    let mut off_gravity: Option<f64> = None;
    for i in 0..=windows {
        let verdict = if i < windows {
            let r = i * w..(i + 1) * w;
            window_verdict(&series.acc_m_s2[r.clone()], &series.gyr_rad_s[r], settings)
        } else {
            Verdict::Moving // sentinel: closes a run that reaches the end
        };
        if let Verdict::NotOneG(g) = verdict {
            off_gravity.get_or_insert(g);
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

    let mut e = CoreError::input_with(
        "no rest found: looked for at least {:.2} s of stillness starting within the first {:.1} s \
         ({:.2} s windows with ‖mean ω‖ <= {} rad/s, RMS ω deviation <= {:.3} rad/s, ‖a‖ std <= {:.3} \
         m/s², mean ‖a‖ within {} % of 1 g)",
        &[
            settings.min_duration_s,
            settings.max_start_s,
            settings.window_s,
            settings.gyro_offset_max_rad_s,
            settings.noise_factor * libm::sqrt(3.0) * settings.gyro_noise_rad_s,
            settings.noise_factor * settings.acc_noise_m_s2,
            settings.acc_scale_tolerance * 100.0,
        ],
    );
    if longest.1 > 0 {
        e = e.then(
            &["; the longest still run was {:.2} s at {:.2} s"],
            &[longest.1 as f64 / rate, longest.0 as f64 / rate],
        );
    }
    if let Some(g) = off_gravity {
        e = e.then(
            &[
                "; quiet windows read ‖a‖ = {:.3} m/s², not 1 g = {} m/s²: check the \
             accelerometer unit",
            ],
            &[g, STANDARD_GRAVITY_M_S2],
        );
    }
    Err(e.then(
        &["; give the rest period explicitly with --rest START_S:END_S, or reuse a saved calibration with --calibration FILE (from `siana calibrate`)"],
        &[],
    ))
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
        // mG read as m/s²: quiet but 1000 × g.
        let e = detect_rest(
            &series(g * (1000.0 / STANDARD_GRAVITY_M_S2), Vec3::ZERO, 500),
            &RestSettings::default(),
        );
        assert!(alloc::format!("{}", e.unwrap_err()).contains("check the accelerometer unit"));
        // Empty input: an error, not a panic.
        assert!(detect_rest(&series(g, Vec3::ZERO, 0), &RestSettings::default()).is_err());
    }

    #[test]
    fn later_rest_is_found_when_the_start_moves() {
        let g = Vec3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2);
        let mut s = series(g, Vec3::ZERO, 1000);
        for i in 0..300 {
            s.gyr_rad_s[i] = Vec3::new(0.0, 0.0, 1.0);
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
