//! The thesis's Phase IV (SPEC §6–7, `--method seed`): each signal
//! low-passed at its own spectral percentile, then each stride on its own:
//! `q_s`, Madgwick from `q_s`, rotation to the global frame, gravity
//! removed, double integral from zero velocity at the landing.

use alloc::vec::Vec;

use crate::dsp::butterworth::FilterKind;
use crate::dsp::spectral_filter::{percentile_filter, PercentileFilterSettings};
use crate::error::CoreError;
use crate::math::{Quat, Vec3};
use crate::orientation::madgwick::{Madgwick, MadgwickSettings};
use crate::sensor::ImuSeries;
use crate::strides::attitude::{heading_from_mean, initial_attitude, tilt_from_rest};
use crate::strides::integration::{global_linear_acceleration, ThesisIntegrator, StrideMotion};
use crate::strides::StrideSegment;

/// Phase IV.1 noise reduction: a forward-backward Butterworth low-pass of
/// each signal at its own spectral percentile (SPEC §6.1, Table 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothingSettings {
    /// Percentiles for A_x, A_y, A_z (thesis: 60, 60, 70).
    pub acc_percentiles: [f64; 3],
    /// Percentiles for ω_x, ω_y, ω_z (thesis: 90, 90, 90).
    pub gyr_percentiles: [f64; 3],
    pub filter: PercentileFilterSettings,
}

impl Default for SmoothingSettings {
    fn default() -> Self {
        SmoothingSettings {
            acc_percentiles: [60.0, 60.0, 70.0],
            gyr_percentiles: [90.0; 3],
            filter: PercentileFilterSettings::default(),
        }
    }
}

/// Phase IV.1: each of the six signals low-passed at its own percentile.
pub fn smooth(series: &ImuSeries, settings: &SmoothingSettings) -> Result<ImuSeries, CoreError> {
    let fs = series.sample_rate_hz;
    let lowpass = |x: Vec<f64>, percentile: f64| {
        percentile_filter(&x, fs, FilterKind::LowPass, percentile, &settings.filter)
            .map(|f| f.signal)
    };
    let mut acc = [Vec::new(), Vec::new(), Vec::new()];
    let mut gyr = [Vec::new(), Vec::new(), Vec::new()];
    for axis in 0..3 {
        acc[axis] = lowpass(series.acc_axis(axis), settings.acc_percentiles[axis])?;
        gyr[axis] = lowpass(series.gyr_axis(axis), settings.gyr_percentiles[axis])?;
    }
    let join = |c: &[Vec<f64>; 3]| -> Vec<Vec3> {
        (0..series.len())
            .map(|i| Vec3::new(c[0][i], c[1][i], c[2][i]))
            .collect()
    };
    Ok(ImuSeries {
        sample_rate_hz: fs,
        acc_m_s2: join(&acc),
        gyr_rad_s: join(&gyr),
    })
}

/// Phase IV.3–4 for one stride of the smoothed `series`: `q_s` from the
/// first `rest_window_s`, Madgwick from `q_s`, rotation to the
/// global frame, gravity removed, the thesis's integration.
pub fn stride_motion(
    series: &ImuSeries,
    segment: &StrideSegment,
    rest_window_s: f64,
    madgwick: &MadgwickSettings,
) -> Result<StrideMotion, CoreError> {
    let fs = series.sample_rate_hz;
    let acc = &series.acc_m_s2[segment.start..segment.end];
    let gyr = &series.gyr_rad_s[segment.start..segment.end];
    let rest_len = (libm::round(rest_window_s * fs) as usize).clamp(1, acc.len());
    let q_z = tilt_from_rest(Vec3::mean(&acc[..rest_len]).unwrap_or(Vec3::Z));
    let tilted: Vec<Vec3> = acc.iter().map(|&a| q_z.rotate(a)).collect();
    let q_xy = heading_from_mean(Vec3::mean(&tilted).unwrap_or(Vec3::ZERO));
    let q_s: Quat = initial_attitude(q_z, q_xy);

    let mut filter = Madgwick::new(madgwick, fs, q_s)?;
    let mut integrator = ThesisIntegrator::new(series.dt_s());
    for (k, (&a, &w)) in acc.iter().zip(gyr).enumerate() {
        // The first sample is taken at q_s itself; the filter then advances.
        let q = if k == 0 { q_s } else { filter.update(w, a) };
        let is_toe_off = segment.toe_off == Some(segment.start + k);
        integrator.push(global_linear_acceleration(q, a), is_toe_off);
    }
    integrator
        .finish()
        .ok_or_else(|| CoreError::input("empty stride"))
}
