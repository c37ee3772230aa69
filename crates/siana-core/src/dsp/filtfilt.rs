//! Second-order-section filtering with scipy semantics: `sosfilt`,
//! `sosfilt_zi` and `sosfiltfilt` (SPEC §4: "applied forward and backward,
//! zero phase, effective 8th order").
//!
//! `sosfiltfilt` follows scipy's defaults exactly: odd extension of
//! `padlen = 3 · ntaps` samples at both ends (`ntaps = 2·sections + 1`, minus
//! the sections that are really first order), forward pass started from the
//! steady state of the step response (`sosfilt_zi`) scaled by the first
//! padded sample, backward pass likewise scaled by the last forward output,
//! padding removed. SPEC cites Gustafsson (1996) for the initial states;
//! scipy's default (`method='pad'`) is this steady-state start, not
//! Gustafsson's optimisation (`filtfilt(method='gust')`), and scipy is what
//! the seed used, so this is what is implemented.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use super::butterworth::Sos;
use crate::error::CoreError;

/// Filter state of one section: the two delay registers of the transposed
/// direct form II (scipy's `zi[section]`).
pub type SectionState = [f64; 2];

/// `scipy.signal.sosfilt(sos, x, zi=zi)`: filters `x` through the cascade,
/// transposed direct form II per section. `zi = None` starts at rest.
/// Returns the output and the final state (scipy's `zf`).
///
/// Errors if `zi` has a different number of sections than `sos`.
pub fn sosfilt(
    sos: &Sos,
    x: &[f64],
    zi: Option<&[SectionState]>,
) -> Result<(Vec<f64>, Vec<SectionState>), CoreError> {
    let mut state: Vec<SectionState> = match zi {
        Some(zi) if zi.len() != sos.sections.len() => {
            return Err(CoreError::input_with(
                "sosfilt: initial state has {} sections, the filter has {}",
                &[zi.len() as f64, sos.sections.len() as f64],
            ))
        }
        Some(zi) => zi.to_vec(),
        None => alloc::vec![[0.0; 2]; sos.sections.len()],
    };
    let y = x.iter().map(|&xn| step(sos, &mut state, xn)).collect();
    Ok((y, state))
}

/// One sample through all sections (the loop of scipy's `_sosfilt`).
#[inline]
fn step(sos: &Sos, state: &mut [SectionState], xn: f64) -> f64 {
    let mut x_cur = xn;
    for (s, z) in sos.sections.iter().zip(state.iter_mut()) {
        let x_new = s[0] * x_cur + z[0];
        z[0] = s[1] * x_cur - s[4] * x_new + z[1];
        z[1] = s[2] * x_cur - s[5] * x_new;
        x_cur = x_new;
    }
    x_cur
}

/// `scipy.signal.sosfilt_zi(sos)`: the state of each section in the steady
/// state of a unit step, each section's input scaled by the DC gain of the
/// sections before it. Multiply by `x[0]` to start a filter "already
/// settled" on a signal that begins at `x[0]`.
pub fn sosfilt_zi(sos: &Sos) -> Vec<SectionState> {
    let mut scale = 1.0;
    sos.sections
        .iter()
        .map(|s| {
            let zi = lfilter_zi_biquad(s);
            let out = [scale * zi[0], scale * zi[1]];
            scale *= (s[0] + s[1] + s[2]) / (s[3] + s[4] + s[5]);
            out
        })
        .collect()
}

/// `scipy.signal.lfilter_zi(b, a)` for one section: solves
/// `(I − Aᵀ) zi = b[1:] − a[1:]·b[0]` with A the companion matrix of a,
/// in closed form for the 2×2 case.
fn lfilter_zi_biquad(s: &[f64; 6]) -> SectionState {
    let a0 = s[3];
    let (b0, b1, b2) = (s[0] / a0, s[1] / a0, s[2] / a0);
    let (a1, a2) = (s[4] / a0, s[5] / a0);
    let r0 = b1 - a1 * b0;
    let r1 = b2 - a2 * b0;
    // (1 + a1) z0 − z1 = r0,  a2 z0 + z1 = r1.
    let z0 = (r0 + r1) / (1.0 + a1 + a2);
    [z0, r1 - a2 * z0]
}

/// scipy's default `padlen` for `sosfiltfilt`: `3 · ntaps`, with
/// `ntaps = 2·sections + 1 − min(#sections with b2 = 0, #with a2 = 0)`.
pub fn sosfiltfilt_padlen(sos: &Sos) -> usize {
    let n = sos.sections.len();
    let b2_zero = sos.sections.iter().filter(|s| s[2] == 0.0).count();
    let a2_zero = sos.sections.iter().filter(|s| s[5] == 0.0).count();
    3 * (2 * n + 1 - b2_zero.min(a2_zero))
}

/// `scipy.signal.sosfiltfilt(sos, x)` with its defaults (`padtype='odd'`,
/// `padlen` = [`sosfiltfilt_padlen`]): zero-phase forward-backward filtering.
///
/// Errors when `x.len() <= padlen`, naming padlen (scipy raises the same).
pub fn sosfiltfilt(sos: &Sos, x: &[f64]) -> Result<Vec<f64>, CoreError> {
    sosfiltfilt_of(sos, x.len(), |k| x[k])
}

/// [`sosfiltfilt`] of the `n` samples `x` gives by index (a signal made on
/// the fly from a series: no whole-signal copy of the input beside the
/// output; issue 21).
pub fn sosfiltfilt_of(
    sos: &Sos,
    n: usize,
    x: impl Fn(usize) -> f64,
) -> Result<Vec<f64>, CoreError> {
    let edge = sosfiltfilt_padlen(sos);
    if n <= edge {
        return Err(CoreError::input_with(
            "sosfiltfilt: the signal has {} samples; it must be longer than padlen = {} \
             (3 × (2 × {} sections + 1)) for the odd extension at both ends",
            &[n as f64, edge as f64, sos.sections.len() as f64],
        ));
    }
    // One buffer, filtered in place both ways (the forward pass reads each
    // sample before it overwrites it), then cut to the signal's span: the
    // same values as separate copies, one whole-signal array instead of three.
    let mut y = odd_ext(n, x, edge);
    let zi = sosfilt_zi(sos);
    let scaled =
        |v: f64| -> Vec<SectionState> { zi.iter().map(|z| [z[0] * v, z[1] * v]).collect() };

    let mut state = scaled(y[0]);
    for v in y.iter_mut() {
        *v = step(sos, &mut state, *v);
    }
    let mut state = scaled(y[y.len() - 1]);
    for v in y.iter_mut().rev() {
        *v = step(sos, &mut state, *v);
    }
    y.copy_within(edge..edge + n, 0);
    y.truncate(n);
    Ok(y)
}

/// scipy's `odd_ext(x, n)` of the `len` samples `x` gives: point
/// reflection about each end sample, `2·x[0] − x[n..=1]` before and
/// `2·x[last] − x[last−1..=last−n]` after. Needs `len > n` (checked by
/// the caller).
fn odd_ext(len: usize, x: impl Fn(usize) -> f64, n: usize) -> Vec<f64> {
    let last = len - 1;
    let (first, end) = (x(0), x(last));
    let mut ext = Vec::with_capacity(len + 2 * n);
    ext.extend((1..=n).rev().map(|i| 2.0 * first - x(i)));
    ext.extend((0..len).map(&x));
    ext.extend((1..=n).map(|i| 2.0 * end - x(last - i)));
    ext
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dsp::butterworth::{butter, FilterKind};

    #[test]
    fn odd_extension_matches_scipy_docstring() {
        // scipy.signal._arraytools.odd_ext docstring: odd_ext([1,2,3,4,5], 2)
        // = [-1, 0, 1, 2, 3, 4, 5, 6, 7].
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(
            odd_ext(x.len(), |k| x[k], 2),
            [-1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
        );
    }

    #[test]
    fn zi_is_the_step_steady_state() {
        // Filtering a constant from zi·c leaves output = DC gain · c from
        // the first sample (no transient).
        let sos = butter(4, 10.0, FilterKind::LowPass, 400.0).unwrap();
        let zi: Vec<SectionState> = sosfilt_zi(&sos)
            .iter()
            .map(|z| [z[0] * 2.5, z[1] * 2.5])
            .collect();
        let (y, _) = sosfilt(&sos, &[2.5; 50], Some(&zi)).unwrap();
        assert!(y.iter().all(|v| (v - 2.5).abs() < 1e-12));
    }

    #[test]
    fn too_short_is_an_error_naming_padlen() {
        let sos = butter(4, 10.0, FilterKind::LowPass, 400.0).unwrap();
        assert_eq!(sosfiltfilt_padlen(&sos), 15);
        let e = sosfiltfilt(&sos, &[0.0; 15]).unwrap_err();
        assert!(alloc::format!("{e}").contains("padlen = 15"), "{e}");
        assert!(sosfiltfilt(&sos, &[]).is_err());
        assert_eq!(sosfiltfilt(&sos, &[1.0; 16]).unwrap().len(), 16);
    }
}
