//! Phase I on a recording: which rest the calibration comes from (given,
//! detected at the start, the first still run anywhere, or the gait itself)
//! and the calibration from it; and, for an analysis, the rest the
//! trajectory's initial tilt comes from.

use alloc::vec::Vec;
use core::ops::Range;

use crate::calibration::accelerometer;
use crate::calibration::gait::{self, calibrate_from_gait};
use crate::calibration::rest::{detect_rest, RestPeriod, RestSettings};
use crate::calibration::{calibrate, Calibration, CalibrationReport, CalibrationSettings};
use crate::error::CoreError;
use crate::math::Vec3;
use crate::sensor::ImuSeries;

/// Where the rest period of a calibration came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum RestSource {
    /// Given by the caller (`--rest`).
    Given,
    /// Detected at the start of the recording (the normal case).
    Detected,
    /// No rest at the start: the first still run of at least the rest's
    /// `min_duration_s` (0.5 s) anywhere in the recording was used.
    Fallback,
    /// No still run anywhere: calibrated from the gait itself
    /// ([`crate::calibration::gait`]); `rest_s` is the middle of the first
    /// stance (the trajectory's initial attitude), the calibration used
    /// every stance.
    Gait,
}

/// A calibration with the rest it came from and its losses.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CalibrationResult {
    pub calibration: Calibration,
    pub report: CalibrationReport,
    /// The rest period used, in seconds `[start, end)`.
    pub rest_s: (f64, f64),
    pub rest_source: RestSource,
    /// The standard error of the accelerometer offset the gait measured
    /// ([`Calibration::acc_offset_m_s2`]; `gait::AccOffsetFit::offset_se_m_s2`),
    /// m/s²: the stride-length SD's horizontal bias
    /// (`strides::sensor_sd::SensorErrorClass::with_measured_bias_across_gravity`).
    /// `None`: not measured, or not known (a calibration saved before it
    /// was kept, or the gait calibration without a rest).
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub acc_offset_se_m_s2: Option<f64>,
}

/// Without a rest at the start and no saved calibration's own, the
/// trajectory's initial tilt is taken from this many seconds at the start;
/// the first zero-velocity update corrects it.
const TILT_FALLBACK_S: f64 = 0.25;

/// The rest: given, detected within the first seconds, or (fallback) the
/// first still run of at least the rest's `min_duration_s` anywhere.
fn find_rest(
    series: &ImuSeries,
    settings: &RestSettings,
    given: Option<RestPeriod>,
) -> Result<(RestPeriod, RestSource), CoreError> {
    if let Some(r) = given {
        return Ok((r, RestSource::Given));
    }
    match detect_rest(series, settings) {
        Ok(r) => Ok((r, RestSource::Detected)),
        Err(first) => {
            let relaxed = RestSettings {
                min_duration_s: settings.min_duration_s,
                max_start_s: series.duration_s(),
                ..*settings
            };
            // Report the error of the normal search if the relaxed one fails too.
            let r = detect_rest(series, &relaxed).map_err(|_| first)?;
            Ok((r, RestSource::Fallback))
        }
    }
}

/// A `[start, end)` in seconds as samples of a series of `len` samples.
fn rest_samples(rest_s: (f64, f64), fs: f64, len: usize) -> core::ops::Range<usize> {
    let at = |t: f64| (libm::round(t * fs).max(0.0) as usize).min(len);
    at(rest_s.0)..at(rest_s.1)
}

/// Phase I on its own (`siana calibrate`): finds the rest (or uses `rest`)
/// and calibrates from it.
pub fn calibrate_series(
    series: &ImuSeries,
    settings: &CalibrationSettings,
    rest: Option<RestPeriod>,
) -> Result<CalibrationResult, CoreError> {
    series.validate()?;
    let fs = series.sample_rate_hz;
    let (rest, rest_source) = match find_rest(series, &settings.rest, rest) {
        Ok(found) => found,
        Err(CoreError::NoRest(mut seen)) => {
            settings.validate()?;
            let gait = calibrate_from_gait(series).map_err(|why| {
                seen.gait = Some(why);
                CoreError::NoRest(seen)
            })?;
            let r = gait.first_stance;
            return Ok(CalibrationResult {
                calibration: gait.calibration,
                report: CalibrationReport {
                    accelerometer_loss_before: gait.accelerometer_loss.0,
                    accelerometer_loss_after: gait.accelerometer_loss.1,
                    // No rest windows for eq. 18: K_ω is the identity.
                    gyroscope_loss_before: 0.0,
                    gyroscope_loss_after: 0.0,
                    accelerometer_iterations: 0,
                    gyroscope_iterations: 0,
                },
                rest_s: (r.start as f64 / fs, r.end as f64 / fs),
                rest_source: RestSource::Gait,
                acc_offset_se_m_s2: None,
            });
        }
        Err(e) => return Err(e),
    };
    let (mut calibration, mut report) = calibrate(series, rest, settings)?;
    // What one rest cannot see, the gait can: the accelerometer offset.
    let gain = libm::cbrt(calibration.k_a.determinant());
    let mut acc_offset_se_m_s2 = None;
    if let Some(fit) = gait::stances_of(series, calibration.gyro_bias_rad_s, gain)
        .ok()
        .filter(|_| settings.gait_acc_offset)
        .and_then(|st| {
            let g_hat = Vec3::mean(&series.acc_m_s2[rest.start..rest.end]).unwrap_or(Vec3::Z);
            // `gait::accelerometer_offset`, with its standard error kept.
            match gait::accelerometer_offset_fit(series, calibration.gyro_bias_rad_s, g_hat, &st) {
                Some(f) => Some(f).filter(|f| f.accepted()),
                // No three flat-ended strides (a run): the strides chained
                // from the rest (`gait_offset_closure`).
                None => gait::rest_chained_offset(
                    series,
                    calibration.gyro_bias_rad_s,
                    &st,
                    rest.start..rest.end,
                )
                .and_then(|f| f.used()),
            }
        })
    {
        let o = fit.offset_m_s2;
        acc_offset_se_m_s2 = Some(fit.offset_se_m_s2);
        let shifted: Vec<Vec3> = series.acc_m_s2[rest.start..rest.end]
            .iter()
            .map(|&a| a - o)
            .collect();
        let fit = accelerometer::fit_accelerometer(&shifted, &settings.accelerometer)?;
        calibration.k_a = fit.k_a;
        calibration.acc_offset_m_s2 = Some(o);
        report.accelerometer_loss_after = fit.loss_after;
        report.accelerometer_iterations = fit.iterations;
    }
    Ok(CalibrationResult {
        calibration,
        report,
        rest_s: (rest.start as f64 / fs, rest.end as f64 / fs),
        rest_source,
        acc_offset_se_m_s2,
    })
}

/// Phase I of an analysis: `saved` (a calibration saved from another
/// recording) or a calibration of `series` ([`calibrate_series`]), with the
/// samples of this recording's own rest, where the trajectory's initial
/// tilt comes from: the rest it was calibrated from, or, with a saved
/// calibration, the rest found here as Phase I would find it.
pub fn calibrate_for_analysis(
    series: &ImuSeries,
    settings: &CalibrationSettings,
    saved: Option<&CalibrationResult>,
    rest: Option<RestPeriod>,
) -> Result<(CalibrationResult, Range<usize>), CoreError> {
    let fs = series.sample_rate_hz;
    let calibration = match saved {
        Some(c) => *c,
        None => calibrate_series(series, settings, rest)?,
    };
    let own_rest = match saved.is_some() {
        false => rest_samples(calibration.rest_s, fs, series.len()),
        true => find_rest(series, &settings.rest, rest)
            .map(|(r, _)| r.start..r.end)
            .unwrap_or(0..(libm::round(TILT_FALLBACK_S * fs) as usize).min(series.len())),
    };
    Ok((calibration, own_rest))
}
