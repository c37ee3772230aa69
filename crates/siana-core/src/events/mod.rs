//! Phase II — gait events of the right-foot sensor (SPEC §4, seed §2.6).
//!
//! [`detect_events`] runs the three detectors on the calibrated series:
//! right landing D_o and left landing I_o share one impact detector
//! ([`impact`]) with different constants; right toe-off D_f reads −ω_x
//! ([`right_toe_off`]). The left toe-off I_f is not observable from the
//! right foot and is not computed.

pub mod cycle;
#[cfg(feature = "alloc")]
pub mod impact;
#[cfg(feature = "alloc")]
pub mod left_landing;
#[cfg(feature = "alloc")]
pub mod right_landing;
#[cfg(feature = "alloc")]
pub mod right_toe_off;
pub mod signal;

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use crate::error::CoreError;
#[cfg(feature = "alloc")]
use crate::sensor::ImuSeries;

#[cfg(feature = "alloc")]
pub use impact::ImpactSettings;
#[cfg(feature = "alloc")]
pub use right_toe_off::ToeOffSettings;

#[cfg(feature = "alloc")]
/// Detected events as sample indices, each list strictly increasing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GaitEvents {
    /// D_o: right initial contact (landing).
    pub right_initial_contact: Vec<usize>,
    /// D_f: right terminal contact (toe-off).
    pub right_toe_off: Vec<usize>,
    /// I_o: left initial contact, felt through the body.
    pub left_initial_contact: Vec<usize>,
}

#[cfg(feature = "alloc")]
/// Settings of Phase II. `Default` = the thesis's values.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EventSettings {
    /// D_o ([`ImpactSettings::RIGHT_LANDING`]).
    pub right_landing: ImpactSettings,
    /// D_f ([`ToeOffSettings::THESIS`]).
    pub right_toe_off: ToeOffSettings,
    /// I_o ([`ImpactSettings::LEFT_LANDING`]).
    pub left_landing: ImpactSettings,
}

#[cfg(feature = "alloc")]
impl Default for EventSettings {
    #[cfg(feature = "alloc")]
    fn default() -> Self {
        EventSettings {
            right_landing: ImpactSettings::RIGHT_LANDING,
            right_toe_off: ToeOffSettings::THESIS,
            left_landing: ImpactSettings::LEFT_LANDING,
        }
    }
}

#[cfg(feature = "alloc")]
impl EventSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        self.right_landing
            .validate()
            .map_err(|e| with_context("right landing", e))?;
        self.right_toe_off
            .validate()
            .map_err(|e| with_context("right toe-off", e))?;
        self.left_landing
            .validate()
            .map_err(|e| with_context("left landing", e))
    }

    /// Fewest samples a recording needs: more than the forward-backward
    /// filters' padding (16 with the thesis's order 4).
    pub fn min_samples(&self) -> usize {
        let padlen = [
            self.right_landing.filter.padlen(),
            self.right_toe_off.filter.padlen(),
            self.left_landing.filter.padlen(),
        ];
        padlen.iter().copied().max().unwrap_or(0) + 1
    }
}

#[cfg(feature = "alloc")]
/// Phase II: D_o, D_f and I_o of a calibrated series (m/s², rad/s, frame L).
///
/// A recording at rest (constant or noise only) yields empty lists; so does
/// any signal whose spectral edge has no Butterworth filter (0 Hz, Nyquist,
/// constant axis: see [`percentile_filter`](crate::dsp::percentile_filter)).
/// Errors: invalid settings (named) or series (non-finite samples, bad
/// rate, unequal lengths), or fewer than [`EventSettings::min_samples`]
/// samples; each message names the detector.
pub fn detect_events(
    series: &ImuSeries,
    settings: &EventSettings,
) -> Result<GaitEvents, CoreError> {
    settings.validate()?;
    series.validate()?;
    let need = settings.min_samples();
    if series.len() < need {
        return Err(CoreError::input_with(
            "event detection needs at least {} samples (the forward-backward filters pad {} \
             samples at each end), the recording has {}",
            &[need as f64, (need - 1) as f64, series.len() as f64],
        ));
    }
    Ok(GaitEvents {
        right_initial_contact: impact::detect_impacts(series, &settings.right_landing)
            .map_err(|e| with_context("D_o (right landing)", e))?,
        right_toe_off: right_toe_off::detect_toe_offs(series, &settings.right_toe_off)
            .map_err(|e| with_context("D_f (right toe-off)", e))?,
        left_initial_contact: impact::detect_impacts(series, &settings.left_landing)
            .map_err(|e| with_context("I_o (left landing)", e))?,
    })
}

/// Prefixes an error's message with where it happened, keeping its kind
/// (and a setting's name).
pub(crate) fn with_context(context: &'static str, e: CoreError) -> CoreError {
    e.with_context(context)
}
