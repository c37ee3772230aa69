//! The "percentile filter" of SPEC §4 and §6: a 4th-order Butterworth
//! low- or high-pass, applied forward and backward, whose cut-off is the
//! signal's own spectral edge frequency for percentile p (Welch PSD).
//!
//! In scipy terms:
//! ```text
//! f, P = welch(x, fs, nperseg=256)
//! fc   = spectral_edge(f, P, p)                 # see welch::spectral_edge_hz
//! y    = sosfiltfilt(butter(4, fc, kind, fs=fs, output='sos'), x)
//! ```

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use super::butterworth::{butter, FilterKind};
use super::filtfilt::sosfiltfilt;
use super::welch::{spectral_edge_hz, welch, WelchSettings};
use crate::error::CoreError;

/// How a percentile filter is built. Default: the thesis's 4th-order
/// Butterworth and scipy's Welch defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PercentileFilterSettings {
    /// Butterworth order (SPEC §4: 4; forward-backward doubles it).
    pub order: usize,
    /// The Welch estimate the spectral edge is read from.
    pub welch: WelchSettings,
}

impl Default for PercentileFilterSettings {
    fn default() -> Self {
        Self::THESIS
    }
}

impl PercentileFilterSettings {
    /// 4th-order Butterworth, Welch with scipy's 256-sample segments.
    pub const THESIS: PercentileFilterSettings = PercentileFilterSettings {
        order: 4,
        welch: WelchSettings { nperseg: 256 },
    };

    /// scipy's `sosfiltfilt` padlen for a Butterworth of this order: the
    /// shortest signal the filter takes has `padlen + 1` samples. Always
    /// `3·(order + 1)`: `order/2` biquads (ntaps = order + 1), or for odd
    /// orders one more section whose b2 = a2 = 0 (ntaps = order + 2 − 1).
    pub fn padlen(&self) -> usize {
        3 * (self.order + 1)
    }

    pub fn validate(&self) -> Result<(), CoreError> {
        if self.order == 0 || self.order > super::butterworth::MAX_ORDER {
            return Err(CoreError::setting_with(
                "order",
                "Butterworth order must be in 1..={}, got {}",
                &[super::butterworth::MAX_ORDER as f64, self.order as f64],
            ));
        }
        self.welch.validate()
    }
}

/// A filtered signal and the cut-off that was used.
#[derive(Debug, Clone, PartialEq)]
pub struct PercentileFiltered {
    pub signal: Vec<f64>,
    /// The spectral edge frequency for the percentile, Hz; `None` when the
    /// signal has no power (constant).
    pub edge_hz: Option<f64>,
    /// The Butterworth cut-off applied, Hz: the edge when it lies strictly
    /// between 0 and Nyquist; `None` when the filter's limit was used
    /// instead (see [`percentile_filter`]).
    pub cutoff_hz: Option<f64>,
}

/// Low- or high-passes `x` at its own `percentile`-th spectral edge
/// frequency (SPEC §4, §6).
///
/// Where no Butterworth filter exists, the filter's limit is used, and
/// `cutoff_hz` is `None`:
/// - a constant signal (all samples equal, or zero Welch power) has no
///   edge: a low-pass returns it unchanged (DC gain 1), a high-pass returns
///   it minus its mean, i.e. zeros (DC gain 0);
/// - an edge at 0 Hz (the percentile's power sits in the DC bin): the
///   limit of a cut-off → 0, the signal's mean for a low-pass and the
///   signal minus its mean for a high-pass;
/// - an edge at Nyquist (only with coarse bins, e.g. very short signals, or
///   power piled up at fs/2): the limit of a cut-off → fs/2, the signal
///   unchanged for a low-pass, zeros for a high-pass.
///
/// Errors: invalid settings or percentile; an empty or non-finite signal; a
/// signal not longer than the forward-backward padding
/// ([`PercentileFilterSettings::padlen`], 15 samples for order 4), whatever
/// its content.
pub fn percentile_filter(
    x: &[f64],
    sample_rate_hz: f64,
    kind: FilterKind,
    percentile: f64,
    settings: &PercentileFilterSettings,
) -> Result<PercentileFiltered, CoreError> {
    settings.validate()?;
    let padlen = settings.padlen();
    if x.len() <= padlen {
        return Err(CoreError::input_with(
            "percentile filter: the signal has {} samples; the forward-backward Butterworth of \
             order {} needs more than padlen = {}",
            &[x.len() as f64, settings.order as f64, padlen as f64],
        ));
    }
    let psd = welch(x, sample_rate_hz, &settings.welch)?;
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let limit = |pass_all: bool, edge_hz: Option<f64>| {
        let signal = match (kind, pass_all) {
            (FilterKind::LowPass, true) => x.to_vec(),
            (FilterKind::LowPass, false) => alloc::vec![mean; x.len()],
            (FilterKind::HighPass, true) => x.iter().map(|v| v - mean).collect(),
            (FilterKind::HighPass, false) => alloc::vec![0.0; x.len()],
        };
        PercentileFiltered {
            signal,
            edge_hz,
            cutoff_hz: None,
        }
    };
    let edge = spectral_edge_hz(&psd, percentile)?;
    let constant = x.iter().all(|&v| v == x[0]);
    let Some(edge_hz) = edge.filter(|_| !constant) else {
        // Constant: low-pass keeps it, high-pass leaves x − mean = 0.
        return Ok(limit(kind == FilterKind::LowPass, None));
    };
    if edge_hz <= 0.0 {
        // Cut-off → 0: low-pass keeps only the mean, high-pass removes it.
        return Ok(limit(kind == FilterKind::HighPass, Some(edge_hz)));
    }
    if edge_hz >= sample_rate_hz / 2.0 {
        // Cut-off → Nyquist: low-pass passes all, high-pass nothing.
        return Ok(limit(kind == FilterKind::LowPass, Some(edge_hz)));
    }
    let sos = butter(settings.order, edge_hz, kind, sample_rate_hz)?;
    let signal = sosfiltfilt(&sos, x)?;
    Ok(PercentileFiltered {
        signal,
        edge_hz: Some(edge_hz),
        cutoff_hz: Some(edge_hz),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dsp::filtfilt::sosfiltfilt_padlen;

    #[test]
    fn padlen_formula_matches_the_designed_filters() {
        for order in 1..=9 {
            let s = PercentileFilterSettings {
                order,
                ..PercentileFilterSettings::THESIS
            };
            for kind in [FilterKind::LowPass, FilterKind::HighPass] {
                let sos = butter(order, 10.0, kind, 400.0).unwrap();
                assert_eq!(s.padlen(), sosfiltfilt_padlen(&sos), "order {order}");
            }
        }
    }

    #[test]
    fn constant_signal_gets_the_filter_limit() {
        let s = PercentileFilterSettings::THESIS;
        // 9.80665 is not exact in binary: segment means round, so Welch may
        // see rounding-level power; the all-equal check still applies.
        for c in [2.0, 9.80665] {
            let lp = percentile_filter(&[c; 500], 400.0, FilterKind::LowPass, 60.0, &s).unwrap();
            assert_eq!((lp.signal, lp.cutoff_hz), (alloc::vec![c; 500], None));
            let hp = percentile_filter(&[c; 500], 400.0, FilterKind::HighPass, 95.0, &s).unwrap();
            assert_eq!((hp.signal, hp.cutoff_hz), (alloc::vec![0.0; 500], None));
        }
    }

    #[test]
    fn edge_at_nyquist_gets_the_limit() {
        // Alternating ±1 has all its power at fs/2: no Butterworth exists
        // there; low-pass passes it all, high-pass nothing.
        let x: alloc::vec::Vec<f64> = (0..64)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let s = PercentileFilterSettings::THESIS;
        let lp = percentile_filter(&x, 400.0, FilterKind::LowPass, 60.0, &s).unwrap();
        assert_eq!((lp.edge_hz, lp.cutoff_hz), (Some(200.0), None));
        assert_eq!(lp.signal, x);
        let hp = percentile_filter(&x, 400.0, FilterKind::HighPass, 60.0, &s).unwrap();
        assert!(hp.signal.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn too_short_is_refused_whatever_the_content() {
        let s = PercentileFilterSettings::THESIS;
        for x in [&[1.0; 15][..], &[0.0, 1.0, 0.0], &[]] {
            assert!(percentile_filter(x, 400.0, FilterKind::LowPass, 60.0, &s).is_err());
        }
        assert!(percentile_filter(&[1.0; 16], 400.0, FilterKind::LowPass, 60.0, &s).is_ok());
    }
}
