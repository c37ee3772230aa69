//! The impact detector shared by the right landing D_o and the left landing
//! I_o (SPEC §4; seed §2.6.1 and §2.6.3). Both are the same four steps with
//! different constants ([`ImpactSettings::RIGHT_LANDING`],
//! [`ImpactSettings::LEFT_LANDING`]):
//!
//! 1. artifact: each accelerometer axis high-passed at its own p-th
//!    percentile frequency, absolute value, summed over the three axes;
//! 2. mask: A_z low-passed at its 60th percentile, the mean of the whole
//!    signal subtracted, inverted (right) or not (left), normalised, times
//!    a gain;
//! 3. their point-wise product (the other foot's bursts go negative);
//! 4. peaks with height, distance and prominence conditions.
//!
//! "Normalised" is not defined by the seed. Here it is **division by the
//! largest |mask| sample**, so the mask spans [−1, 1] before the gain and the
//! product keeps the artifact's unit (m/s²) with the gain as its largest
//! amplification — which is what lets the seed's thresholds be stated in
//! mG. A mask that is zero everywhere (A_z constant) stays zero.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use crate::dsp::butterworth::FilterKind;
use crate::dsp::peaks::{distance_samples, find_peaks, PeakSettings};
use crate::dsp::spectral_filter::{percentile_filter, PercentileFilterSettings};
use crate::error::CoreError;
use crate::sensor::ImuSeries;

/// Settings of one impact detector. Accelerations in m/s² (the seed's mG
/// thresholds converted with 1 g = 9.80665 m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ImpactSettings {
    /// Step 1: spectral percentile used as each axis's high-pass cut-off.
    pub artifact_high_pass_percentile: f64,
    /// Step 2: spectral percentile used as A_z's low-pass cut-off.
    pub mask_low_pass_percentile: f64,
    /// Step 2: negate the mask (right foot: A_z dips before its landing).
    pub mask_inverted: bool,
    /// Step 2: factor applied to the normalised mask.
    pub mask_gain: f64,
    /// Step 4: minimum peak height of the masked artifact, m/s².
    pub min_height_m_s2: f64,
    /// Step 4: minimum time between two events, s (rounded up to samples).
    pub min_distance_s: f64,
    /// Step 4: minimum peak prominence, m/s².
    pub min_prominence_m_s2: f64,
    /// Butterworth order and Welch segment of the percentile filters.
    pub filter: PercentileFilterSettings,
}

impl ImpactSettings {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), CoreError> {
        for (name, p) in [
            (
                "artifact_high_pass_percentile",
                self.artifact_high_pass_percentile,
            ),
            ("mask_low_pass_percentile", self.mask_low_pass_percentile),
        ] {
            if !(p > 0.0 && p <= 100.0) {
                return Err(CoreError::setting_with(
                    name,
                    "percentile must be in (0, 100], got {}",
                    &[p],
                ));
            }
        }
        if !(self.mask_gain.is_finite() && self.mask_gain > 0.0) {
            return Err(CoreError::setting_with(
                "mask_gain",
                "mask gain must be a positive number, got {}",
                &[self.mask_gain],
            ));
        }
        for (name, v) in [
            ("min_height_m_s2", self.min_height_m_s2),
            ("min_distance_s", self.min_distance_s),
            ("min_prominence_m_s2", self.min_prominence_m_s2),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(CoreError::setting_with(
                    name,
                    "must be a finite number >= 0, got {}",
                    &[v],
                ));
            }
        }
        self.filter.validate()
    }
}

/// Steps 1–3: the masked artifact signal, m/s², one value per sample.
/// Its positive peaks are the candidate impacts (useful for plots too).
pub fn impact_signal(series: &ImuSeries, settings: &ImpactSettings) -> Result<Vec<f64>, CoreError> {
    settings.validate()?;
    let fs = series.sample_rate_hz;
    let mut artifact = alloc::vec![0.0; series.len()];
    for (axis, name) in ["A_x", "A_y", "A_z"].iter().enumerate() {
        let p = settings.artifact_high_pass_percentile;
        let hp = percentile_filter(
            &series.acc_axis(axis),
            fs,
            FilterKind::HighPass,
            p,
            &settings.filter,
        )
        .map_err(|e| {
            e.prefix(
                &[name, " high-pass at its {}th spectral percentile: "],
                &[p],
            )
        })?;
        for (a, v) in artifact.iter_mut().zip(hp.signal) {
            *a += libm::fabs(v);
        }
    }
    let mask = mask(series, settings)?;
    Ok(artifact.iter().zip(mask).map(|(a, m)| a * m).collect())
}

/// Step 2: A_z low-passed, centred, optionally inverted, divided by its
/// largest magnitude and scaled by the gain.
fn mask(series: &ImuSeries, settings: &ImpactSettings) -> Result<Vec<f64>, CoreError> {
    let p = settings.mask_low_pass_percentile;
    let lp = percentile_filter(
        &series.acc_axis(2),
        series.sample_rate_hz,
        FilterKind::LowPass,
        p,
        &settings.filter,
    )
    .map_err(|e| {
        e.prefix(
            &["A_z mask low-pass at its {}th spectral percentile: "],
            &[p],
        )
    })?;
    let mut m = lp.signal;
    let mean = m.iter().sum::<f64>() / m.len().max(1) as f64;
    let sign = if settings.mask_inverted { -1.0 } else { 1.0 };
    for v in m.iter_mut() {
        *v = sign * (*v - mean);
    }
    let peak = m.iter().fold(0.0f64, |acc, v| acc.max(libm::fabs(*v)));
    let scale = if peak > 0.0 {
        settings.mask_gain / peak
    } else {
        0.0
    };
    for v in m.iter_mut() {
        *v *= scale;
    }
    Ok(m)
}

/// Step 4 on top of [`impact_signal`]: the sample indices of the impacts,
/// increasing.
pub fn detect_impacts(
    series: &ImuSeries,
    settings: &ImpactSettings,
) -> Result<Vec<usize>, CoreError> {
    let signal = impact_signal(series, settings)?;
    let peaks = PeakSettings {
        min_height: Some(settings.min_height_m_s2),
        min_distance_samples: Some(distance_samples(
            settings.min_distance_s,
            series.sample_rate_hz,
        )?),
        min_prominence: Some(settings.min_prominence_m_s2),
    };
    find_peaks(&signal, &peaks)
}
