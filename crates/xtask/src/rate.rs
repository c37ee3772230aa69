//! A recording at half its sample rate, for asking how the analysis fares
//! with a slower IMU than the one that recorded it.
//!
//! A real IMU low-passes before it samples; so does this: each of the six
//! signals is low-passed zero-phase (4th-order Butterworth, forward and
//! backward) at [`ANTI_ALIAS_FRACTION`] of the new Nyquist frequency, then
//! every second sample is kept. The simulator has no such filter
//! (docs/simulator.md), which is why real recordings decimated this way,
//! not simulated ones, answer the question.

use siana_core::dsp::butterworth::{butter, FilterKind};
use siana_core::dsp::filtfilt::sosfiltfilt;
use siana_core::error::CoreError;
use siana_core::math::Vec3;
use siana_core::sensor::ImuSeries;

/// The anti-alias cut-off as a fraction of the new Nyquist frequency (as
/// scipy's `decimate`: 0.8; 40 Hz from 200 to 100 Hz).
pub const ANTI_ALIAS_FRACTION: f64 = 0.8;

/// `series` at half its rate (module doc): sample `k` of the result is
/// the filtered sample `2k`.
pub fn half_rate(series: &ImuSeries) -> Result<ImuSeries, CoreError> {
    series.validate()?;
    let fs = series.sample_rate_hz;
    let cutoff = ANTI_ALIAS_FRACTION * fs / 4.0;
    let sos = butter(4, cutoff, FilterKind::LowPass, fs)?;
    let mut acc = Vec::with_capacity(3);
    let mut gyr = Vec::with_capacity(3);
    for axis in 0..3 {
        acc.push(sosfiltfilt(&sos, &series.acc_axis(axis))?);
        gyr.push(sosfiltfilt(&sos, &series.gyr_axis(axis))?);
    }
    let pick = |c: &[Vec<f64>]| -> Vec<Vec3> {
        (0..series.len())
            .step_by(2)
            .map(|k| Vec3::new(c[0][k], c[1][k], c[2][k]))
            .collect()
    };
    Ok(ImuSeries {
        sample_rate_hz: fs / 2.0,
        acc_m_s2: pick(&acc),
        gyr_rad_s: pick(&gyr),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Amplitude of a sinusoid of `hz` over the middle of `x` at `fs`.
    fn amplitude(x: &[f64], fs: f64, hz: f64) -> f64 {
        let (lo, hi) = (x.len() / 4, 3 * x.len() / 4);
        let w = 2.0 * core::f64::consts::PI * hz / fs;
        let (mut c, mut s) = (0.0, 0.0);
        for (k, v) in x.iter().enumerate().take(hi).skip(lo) {
            c += v * (w * k as f64).cos();
            s += v * (w * k as f64).sin();
        }
        2.0 * c.hypot(s) / (hi - lo) as f64
    }

    #[test]
    fn gait_content_passes_and_what_would_alias_is_removed() {
        // 200 Hz: 2 Hz (gait) and 10 Hz (an impact's body) pass, 75 Hz
        // (above the new 50 Hz Nyquist: it would fold to 25 Hz) is removed.
        let fs = 200.0;
        let n = 4000;
        let sig = |k: usize| {
            let t = k as f64 / fs;
            let tau = 2.0 * core::f64::consts::PI;
            (tau * 2.0 * t).sin() + 0.5 * (tau * 10.0 * t).sin() + 0.3 * (tau * 75.0 * t).sin()
        };
        let v = |k: usize| Vec3::new(sig(k), 0.0, 9.8);
        let series = ImuSeries {
            sample_rate_hz: fs,
            acc_m_s2: (0..n).map(v).collect(),
            gyr_rad_s: (0..n).map(v).collect(),
        };
        let h = half_rate(&series).unwrap();
        assert_eq!(h.sample_rate_hz, 100.0);
        assert_eq!(h.len(), n / 2);
        for x in [h.acc_axis(0), h.gyr_axis(0)] {
            assert!((amplitude(&x, 100.0, 2.0) - 1.0).abs() < 1e-3);
            assert!((amplitude(&x, 100.0, 10.0) - 0.5).abs() < 0.01);
            // The 75 Hz tone folds to 25 Hz at 100 Hz: Butterworth 4 at
            // 40 Hz, forward and backward: |H(75)|² = 1/(1 + (75/40)^8) ≈ 0.0065.
            assert!(
                amplitude(&x, 100.0, 25.0) < 0.3 * 0.01,
                "{}",
                amplitude(&x, 100.0, 25.0)
            );
        }
        // A constant stays.
        assert!(h.acc_axis(2).iter().all(|z| (z - 9.8).abs() < 1e-9));
    }
}
