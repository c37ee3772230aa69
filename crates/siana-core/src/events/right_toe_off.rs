//! D_f, right terminal contact (toe-off) — SPEC §4, seed §2.6.2.
//!
//! When the foot leaves the ground the Achilles tendon's stored energy is
//! released as a sharp plantar flexion about the ankle axis X, a rotation in
//! the negative X sense: a peak in −ω_x.
//!
//! 1. ω_x negated, low-passed (forward-backward Butterworth 4) at its 75th
//!    spectral percentile;
//! 2. peaks with prominence ≥ 5 rad/s (the seed sets no height or distance).

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use crate::dsp::butterworth::FilterKind;
use crate::dsp::peaks::{find_peaks, PeakSettings};
use crate::dsp::spectral_filter::{percentile_filter, PercentileFilterSettings};
use crate::error::CoreError;
use crate::sensor::ImuSeries;

/// Settings of the toe-off detector.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ToeOffSettings {
    /// Spectral percentile used as the low-pass cut-off of −ω_x.
    pub low_pass_percentile: f64,
    /// Minimum peak prominence of the filtered −ω_x, rad/s.
    pub min_prominence_rad_s: f64,
    /// Butterworth order and Welch segment of the percentile filter.
    pub filter: PercentileFilterSettings,
}

impl ToeOffSettings {
    /// Seed §2.6.2: low-pass at the 75th percentile, prominence ≥ 5 rad/s.
    pub const THESIS: ToeOffSettings = ToeOffSettings {
        low_pass_percentile: 75.0,
        min_prominence_rad_s: 5.0,
        filter: PercentileFilterSettings::THESIS,
    };

    pub fn validate(&self) -> Result<(), CoreError> {
        let p = self.low_pass_percentile;
        if !(p > 0.0 && p <= 100.0) {
            return Err(CoreError::setting_with(
                "low_pass_percentile",
                "percentile must be in (0, 100], got {}",
                &[p],
            ));
        }
        let m = self.min_prominence_rad_s;
        if !(m.is_finite() && m >= 0.0) {
            return Err(CoreError::setting_with(
                "min_prominence_rad_s",
                "must be a finite number >= 0, got {}",
                &[m],
            ));
        }
        self.filter.validate()
    }
}

impl Default for ToeOffSettings {
    fn default() -> Self {
        Self::THESIS
    }
}

/// Step 1: −ω_x low-passed at its percentile, rad/s (useful for plots too).
pub fn toe_off_signal(
    series: &ImuSeries,
    settings: &ToeOffSettings,
) -> Result<Vec<f64>, CoreError> {
    settings.validate()?;
    let minus_wx: Vec<f64> = series.gyr_rad_s.iter().map(|w| -w.x()).collect();
    let p = settings.low_pass_percentile;
    let lp = percentile_filter(
        &minus_wx,
        series.sample_rate_hz,
        FilterKind::LowPass,
        p,
        &settings.filter,
    )
    .map_err(|e| e.prefix(&["-w_x low-pass at its {}th spectral percentile: "], &[p]))?;
    Ok(lp.signal)
}

/// Steps 1–2: the sample indices of the toe-offs, increasing.
pub fn detect_toe_offs(
    series: &ImuSeries,
    settings: &ToeOffSettings,
) -> Result<Vec<usize>, CoreError> {
    let signal = toe_off_signal(series, settings)?;
    let peaks = PeakSettings {
        min_prominence: Some(settings.min_prominence_rad_s),
        ..PeakSettings::default()
    };
    find_peaks(&signal, &peaks)
}
