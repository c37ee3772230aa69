//! Welch power spectral density (Welch 1967) with the defaults of
//! `scipy.signal.welch(x, fs)`, and the spectral edge frequency that SPEC §4
//! calls "percentile p of the spectrum".
//!
//! scipy defaults reproduced: `nperseg = 256`, or `len(x)` when the signal is
//! shorter; periodic Hann window (`get_window('hann')`, i.e.
//! `0.5 − 0.5·cos(2πn/N)`, and `[1]` for N = 1); `noverlap = nperseg // 2`;
//! `(len − noverlap) // (nperseg − noverlap)` segments, trailing samples
//! that do not fill a segment ignored; each segment has its mean removed
//! (`detrend='constant'`) before windowing; `scaling='density'`
//! (`1 / (fs · Σ w²)`); one-sided, every bin but DC (and Nyquist for even
//! N) doubled; mean over segments.
//!
//! The DFT is the f64 one of the private `dsp::fft` module: radix-2 FFT for power-of-two
//! segment lengths (the default 256), a plain DFT for other lengths.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use super::fft::rfft;
use crate::error::CoreError;

/// Segment length of the Welch estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WelchSettings {
    /// Samples per segment (scipy's `nperseg`; default 256, as scipy). Used
    /// as `min(nperseg, len(x))`. A power of two takes the FFT path.
    pub nperseg: usize,
}

impl Default for WelchSettings {
    fn default() -> Self {
        WelchSettings { nperseg: 256 }
    }
}

/// Largest accepted segment (a guard against absurd settings only).
pub const MAX_NPERSEG: usize = 1 << 16;

impl WelchSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        if self.nperseg == 0 || self.nperseg > MAX_NPERSEG {
            return Err(CoreError::setting_with(
                "nperseg",
                "Welch segment length must be in 1..={} samples, got {}",
                &[MAX_NPERSEG as f64, self.nperseg as f64],
            ));
        }
        Ok(())
    }
}

/// A one-sided power spectral density.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Bin frequencies `k · fs / nperseg`, k = 0..=nperseg/2, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Power spectral density, (signal unit)² / Hz.
    pub density: Vec<f64>,
}

/// `scipy.signal.welch(x, fs=sample_rate_hz, nperseg=settings.nperseg)`.
///
/// Errors on an empty or non-finite signal, a bad rate or segment length.
pub fn welch(x: &[f64], sample_rate_hz: f64, settings: &WelchSettings) -> Result<Psd, CoreError> {
    settings.validate()?;
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(CoreError::setting_with(
            "sample_rate_hz",
            "sample rate must be a positive number of Hz, got {}",
            &[sample_rate_hz],
        ));
    }
    if x.is_empty() {
        return Err(CoreError::input("welch: the signal is empty"));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(CoreError::input_with(
            "welch: sample {} is not finite",
            &[i as f64],
        ));
    }
    let nperseg = settings.nperseg.min(x.len());
    let noverlap = nperseg / 2;
    let hop = nperseg - noverlap;
    let n_segments = (x.len() - noverlap) / hop;
    let window = hann_periodic(nperseg);
    let window_power: f64 = window.iter().map(|w| w * w).sum();
    let scale = 1.0 / (sample_rate_hz * window_power);
    let bins = nperseg / 2 + 1;

    let mut density = alloc::vec![0.0; bins];
    let mut segment = alloc::vec![0.0; nperseg];
    for s in 0..n_segments {
        let chunk = &x[s * hop..s * hop + nperseg];
        let mean = chunk.iter().sum::<f64>() / nperseg as f64;
        for ((out, &v), &w) in segment.iter_mut().zip(chunk).zip(&window) {
            *out = (v - mean) * w;
        }
        for (d, c) in density.iter_mut().zip(rfft(&segment)) {
            *d += c.norm_sqr() * scale;
        }
    }
    // One-sided: double all but DC, and Nyquist when it exists (even N).
    let doubled_end = if nperseg % 2 == 0 { bins - 1 } else { bins };
    for d in density.iter_mut().take(doubled_end).skip(1) {
        *d *= 2.0;
    }
    for d in density.iter_mut() {
        *d /= n_segments as f64;
    }
    // numpy's rfftfreq: k · (1 / (n · d)) with d = 1/fs.
    let df = 1.0 / (nperseg as f64 * (1.0 / sample_rate_hz));
    let frequencies_hz = (0..bins).map(|k| k as f64 * df).collect();
    Ok(Psd {
        frequencies_hz,
        density,
    })
}

/// scipy's `get_window('hann', n)` (periodic, "DFT-even"); `[1]` for n ≤ 1.
pub fn hann_periodic(n: usize) -> Vec<f64> {
    if n <= 1 {
        return alloc::vec![1.0; n];
    }
    (0..n)
        .map(|i| 0.5 - 0.5 * libm::cos(2.0 * core::f64::consts::PI * i as f64 / n as f64))
        .collect()
}

/// Spectral edge frequency: the frequency below which `percentile` % of the
/// total power lies (SPEC §4, "percentile p of the spectrum").
///
/// Precisely: with `C_k = P_0 + … + P_k` the running sum of the PSD bins
/// (summed in order) and `C_last` the total, the result is `f_k` for the
/// smallest k with `C_k >= percentile / 100 · C_last`. No interpolation
/// between bins: the answer is always a bin frequency, so its resolution is
/// `fs / nperseg` (1.5625 Hz at 400 Hz with the default 256).
///
/// Returns `Ok(None)` when the total power is zero (a constant signal, whose
/// segments are all zero after mean removal). Errors if `percentile` is not
/// in (0, 100] or the PSD is not finite.
pub fn spectral_edge_hz(psd: &Psd, percentile: f64) -> Result<Option<f64>, CoreError> {
    if !(percentile > 0.0 && percentile <= 100.0) {
        return Err(CoreError::setting_with(
            "percentile",
            "spectral percentile must be in (0, 100], got {}",
            &[percentile],
        ));
    }
    let mut cumulative = Vec::with_capacity(psd.density.len());
    let mut acc = 0.0;
    for &p in &psd.density {
        acc += p;
        cumulative.push(acc);
    }
    if !acc.is_finite() {
        return Err(CoreError::input(
            "spectral edge: the power spectral density is not finite",
        ));
    }
    if acc <= 0.0 {
        return Ok(None);
    }
    let target = percentile / 100.0 * acc;
    let k = cumulative
        .iter()
        .position(|&c| c >= target)
        .unwrap_or(cumulative.len() - 1);
    Ok(psd.frequencies_hz.get(k).copied())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sine_power_integrates_to_its_variance() {
        // A sine at a bin centre: the density integrates (Σ P · df) to the
        // signal's mean power A²/2 — Parseval with the 'density' scaling.
        let fs = 400.0;
        let x: Vec<f64> = (0..4000)
            .map(|i| 3.0 * libm::sin(2.0 * core::f64::consts::PI * 25.0 * i as f64 / fs))
            .collect();
        let psd = welch(&x, fs, &WelchSettings::default()).unwrap();
        let df = psd.frequencies_hz[1];
        let power: f64 = psd.density.iter().sum::<f64>() * df;
        assert!((power - 4.5).abs() < 1e-9, "{power}");
        let k = psd
            .density
            .iter()
            .enumerate()
            .fold(0, |b, (i, &v)| if v > psd.density[b] { i } else { b });
        assert_eq!(psd.frequencies_hz[k], 25.0);
        assert_eq!(spectral_edge_hz(&psd, 50.0).unwrap(), Some(25.0));
    }

    #[test]
    fn constant_has_no_edge() {
        let psd = welch(&[4.0; 1000], 400.0, &WelchSettings::default()).unwrap();
        assert_eq!(spectral_edge_hz(&psd, 95.0).unwrap(), None);
        assert!(spectral_edge_hz(&psd, 0.0).is_err());
        assert!(spectral_edge_hz(&psd, 101.0).is_err());
    }

    #[test]
    fn degenerate_inputs() {
        assert!(welch(&[], 400.0, &WelchSettings::default()).is_err());
        assert!(welch(&[1.0, f64::NAN], 400.0, &WelchSettings::default()).is_err());
        let one = welch(&[1.0], 400.0, &WelchSettings::default()).unwrap();
        assert_eq!(one.density, [0.0]);
        assert!(welch(&[1.0; 10], 400.0, &WelchSettings { nperseg: 0 }).is_err());
    }
}
