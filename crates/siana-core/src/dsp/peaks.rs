//! Peak picking with the semantics of `scipy.signal.find_peaks(x, height=,
//! distance=, prominence=)` (SPEC §4: "local maxima filtered by height,
//! distance and prominence").
//!
//! The conditions are applied in scipy's order — local maxima, then height,
//! then distance, then prominence (computed on the survivors of the first
//! two, `wlen=None`) — since the order changes the result.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use crate::error::CoreError;

/// Conditions a peak must meet; `None` = not checked. Thresholds are in the
/// unit of the signal.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PeakSettings {
    /// scipy `height`: keep peaks with `x[peak] >= min_height`.
    pub min_height: Option<f64>,
    /// scipy `distance`: peaks at least this many samples apart (≥ 1);
    /// lower peaks within it of a higher one are removed.
    pub min_distance_samples: Option<usize>,
    /// scipy `prominence`: keep peaks with prominence `>= min_prominence`.
    pub min_prominence: Option<f64>,
}

impl PeakSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        if self.min_distance_samples == Some(0) {
            return Err(CoreError::setting(
                "min_distance_samples",
                "peak distance must be at least 1 sample",
            ));
        }
        for (name, v) in [
            ("min_height", self.min_height),
            ("min_prominence", self.min_prominence),
        ] {
            if let Some(v) = v {
                if v.is_nan() {
                    return Err(CoreError::setting(name, "threshold is NaN"));
                }
            }
        }
        Ok(())
    }
}

/// One local maximum: a single sample or a plateau `[left_edge, right_edge]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LocalMaximum {
    /// The peak's index: the plateau's middle, `(left + right) / 2` rounded
    /// down (scipy picks the left of the two middle samples).
    pub index: usize,
    pub left_edge: usize,
    pub right_edge: usize,
}

/// scipy's `_local_maxima_1d`: samples (or flat runs) strictly higher than
/// both neighbours. The first and last samples are never peaks, and a flat
/// run touching either end is not one either.
pub fn local_maxima(x: &[f64]) -> Vec<LocalMaximum> {
    local_maxima_of(x.len(), |i| x[i])
}

/// [`local_maxima`] of the `n` samples `x` gives by index.
fn local_maxima_of(n: usize, x: impl Fn(usize) -> f64) -> Vec<LocalMaximum> {
    let mut out = Vec::new();
    each_local_maximum(n, x, |m| out.push(m));
    out
}

/// [`local_maxima_of`] handed to `found` in order, not collected (issue 21:
/// [`find_peaks_of`] keeps their indices alone, 8 B each instead of 24: the
/// 20 Hz ω_x's maxima were 0.8 MB at the 1-hour run's peak, massif).
fn each_local_maximum(n: usize, x: impl Fn(usize) -> f64, mut found: impl FnMut(LocalMaximum)) {
    if n < 3 {
        return;
    }
    let i_max = n - 1;
    // `before` is x(i − 1), carried so that a sample is not read again as
    // the next one's left neighbour (a signal made on the fly makes a value
    // per read). After a rise the samples read ahead (`next`, through a
    // plateau) are read once more as `xi` unless they end a peak, which the
    // loop jumps past: a rise that is not a peak reads its next sample, or
    // its plateau, twice.
    let mut before = x(0);
    let mut i = 1;
    while i < i_max {
        let xi = x(i);
        before = match before < xi {
            false => xi,
            true => {
                let mut ahead = i + 1;
                let mut next = x(ahead);
                while ahead < i_max && next == xi {
                    ahead += 1;
                    next = x(ahead);
                }
                if next < xi {
                    let (left, right) = (i, ahead - 1);
                    found(LocalMaximum {
                        index: (left + right) / 2,
                        left_edge: left,
                        right_edge: right,
                    });
                    i = ahead;
                    next
                } else {
                    xi
                }
            }
        };
        i += 1;
    }
}

/// Prominence of one peak and the bases it was measured from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prominence {
    pub prominence: f64,
    pub left_base: usize,
    pub right_base: usize,
}

/// `scipy.signal.peak_prominences(x, peaks, wlen=None)`: from each peak,
/// walk left (right) while the signal does not rise above the peak and take
/// the minimum; the prominence is the peak's height above the higher of
/// the two minima. Indices out of range get prominence 0 at the peak.
pub fn peak_prominences(x: &[f64], peaks: &[usize]) -> Vec<Prominence> {
    peaks
        .iter()
        .map(|&peak| {
            if peak >= x.len() {
                return Prominence {
                    prominence: 0.0,
                    left_base: peak,
                    right_base: peak,
                };
            }
            let top = x[peak];
            let (mut left_base, mut left_min) = (peak, top);
            let mut i = peak;
            loop {
                if rises_above(x[i], top) {
                    break;
                }
                if x[i] < left_min {
                    left_min = x[i];
                    left_base = i;
                }
                if i == 0 {
                    break;
                }
                i -= 1;
            }
            let (mut right_base, mut right_min) = (peak, top);
            for (j, &v) in x.iter().enumerate().skip(peak) {
                if rises_above(v, top) {
                    break;
                }
                if v < right_min {
                    right_min = v;
                    right_base = j;
                }
            }
            Prominence {
                prominence: top - left_min.max(right_min),
                left_base,
                right_base,
            }
        })
        .collect()
}

/// scipy's walk condition `x[i] <= x[peak]` negated: true above the peak
/// and at NaN (where scipy's walk stops too).
fn rises_above(v: f64, top: f64) -> bool {
    !matches!(
        v.partial_cmp(&top),
        Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal)
    )
}

/// scipy's `_select_by_peak_distance`: visit peaks from highest to lowest
/// and drop every not-yet-dropped peak closer than `distance` samples to a
/// kept one. Equal heights: the peak with the larger index is visited first
/// (a stable ascending sort visited from the end, as numpy's argsort gives
/// on small inputs; scipy's own tie order depends on numpy's sort kind).
fn select_by_distance(peaks: &[usize], x: impl Fn(usize) -> f64, distance: usize) -> Vec<bool> {
    let mut keep = alloc::vec![true; peaks.len()];
    let mut order: Vec<usize> = (0..peaks.len()).collect();
    order.sort_by(|&a, &b| {
        x(peaks[a])
            .partial_cmp(&x(peaks[b]))
            .unwrap_or(core::cmp::Ordering::Equal)
    });
    for &j in order.iter().rev() {
        if !keep[j] {
            continue;
        }
        let mut k = j;
        while k > 0 && peaks[j] - peaks[k - 1] < distance {
            keep[k - 1] = false;
            k -= 1;
        }
        let mut k = j + 1;
        while k < peaks.len() && peaks[k] - peaks[j] < distance {
            keep[k] = false;
            k += 1;
        }
    }
    keep
}

/// `scipy.signal.find_peaks(x, height=min_height, distance=min_distance_samples,
/// prominence=min_prominence)`: indices of the peaks, increasing.
///
/// Errors only on invalid settings; any input (empty, constant, NaN) is
/// accepted (NaN samples compare false and so are never peaks).
pub fn find_peaks(x: &[f64], settings: &PeakSettings) -> Result<Vec<usize>, CoreError> {
    find_peaks_of(x.len(), |i| x[i], settings)
}

/// [`find_peaks`] of the `n` samples `x` gives by index (a signal made on
/// the fly, without a whole-recording array of it: issue 21); the same
/// reads of the same values, so the same peaks.
pub fn find_peaks_of(
    n: usize,
    x: impl Fn(usize) -> f64 + Copy,
    settings: &PeakSettings,
) -> Result<Vec<usize>, CoreError> {
    settings.validate()?;
    let mut peaks: Vec<usize> = Vec::new();
    each_local_maximum(n, x, |m| peaks.push(m.index));
    if let Some(h) = settings.min_height {
        peaks.retain(|&p| h <= x(p));
    }
    if let Some(d) = settings.min_distance_samples {
        let keep = select_by_distance(&peaks, x, d);
        peaks = peaks
            .iter()
            .zip(keep)
            .filter(|(_, k)| *k)
            .map(|(&p, _)| p)
            .collect();
    }
    if let Some(pmin) = settings.min_prominence {
        peaks.retain(|&p| prominent(n, x, p, pmin));
    }
    Ok(peaks)
}

/// Whether `peak`'s prominence ([`peak_prominences`]) is at least `pmin`,
/// without always walking to its bases: with `m` the higher of the two
/// walks' minima, the test `pmin ≤ x[peak] − m` only becomes false as `m`
/// grows (a rounded subtraction is monotone), so it holds for the higher
/// minimum exactly when it holds for both, and each walk's minimum only
/// falls as it goes on: a walk stops as soon as its minimum passes the
/// test (the rest of it could not undo that), or where scipy's walk
/// stops. The same answer as the whole walks (issue 21: the highest swing
/// peaks walked strides back to a higher one; most walks now end on the
/// peak's own flank).
fn prominent(n: usize, x: impl Fn(usize) -> f64, peak: usize, pmin: f64) -> bool {
    if peak >= n {
        // Out of range: prominence 0 (`peak_prominences`).
        return pmin <= 0.0;
    }
    let top = x(peak);
    let passes = |m: f64| pmin <= top - m;
    if passes(top) {
        return true;
    }
    // Left: from the peak down to the first sample that rises above it.
    let mut left_min = top;
    let mut left = false;
    for v in (0..=peak).rev().map(&x) {
        if rises_above(v, top) {
            break;
        }
        if v < left_min {
            left_min = v;
            if passes(left_min) {
                left = true;
                break;
            }
        }
    }
    if !left {
        return false;
    }
    let mut right_min = top;
    for v in (peak..n).map(&x) {
        if rises_above(v, top) {
            break;
        }
        if v < right_min {
            right_min = v;
            if passes(right_min) {
                return true;
            }
        }
    }
    false
}

/// Peak distance in samples for a distance in seconds: `ceil(distance_s · fs)`,
/// at least 1 (scipy rounds a fractional `distance` up the same way).
pub fn distance_samples(distance_s: f64, sample_rate_hz: f64) -> Result<usize, CoreError> {
    let d = distance_s * sample_rate_hz;
    if !(d.is_finite() && d >= 0.0) {
        return Err(CoreError::setting_with(
            "min_distance_s",
            "peak distance must be a non-negative number of seconds, got {} s at {} Hz",
            &[distance_s, sample_rate_hz],
        ));
    }
    Ok((libm::ceil(d) as usize).max(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`prominent`] of a slice.
    fn prominent_in(x: &[f64], peak: usize, pmin: f64) -> bool {
        prominent(x.len(), |k| x[k], peak, pmin)
    }

    /// The prominence test with early-stopping walks keeps exactly the
    /// peaks the whole walks' prominences keep (`peak_prominences` then
    /// `pmin <= prominence`), on seeded random walks, smoothed ones with
    /// plateaus, NaNs, and every threshold from none to all.
    #[test]
    fn the_early_stopping_prominence_test_keeps_the_whole_walks_peaks() {
        let mut next = crate::xorshift64(0x0000_9ea4_0017_0021);
        let mut uniform = move || (next() >> 11) as f64 / (1u64 << 53) as f64;
        for case in 0..60 {
            let n = 50 + case * 37;
            let mut v = 0.0;
            let mut x: Vec<f64> = (0..n)
                .map(|_| {
                    v += uniform() - 0.5;
                    v
                })
                .collect();
            if case % 3 == 1 {
                // Coarse steps: plateaus and equal heights.
                x.iter_mut().for_each(|v| *v = libm::round(*v * 2.0) / 2.0);
            }
            if case % 5 == 2 {
                for k in (3..n).step_by(41) {
                    x[k] = f64::NAN;
                }
            }
            let all: Vec<usize> = local_maxima(&x).iter().map(|m| m.index).collect();
            let proms = peak_prominences(&x, &all);
            for pmin in [f64::NEG_INFINITY, -1.0, 0.0, 0.1, 0.3, 0.5, 1.0, 2.0, 5.0, f64::INFINITY] {
                let want: Vec<usize> = all
                    .iter()
                    .zip(&proms)
                    .filter(|(_, pr)| pmin <= pr.prominence)
                    .map(|(&p, _)| p)
                    .collect();
                let got: Vec<usize> = all.iter().copied().filter(|&p| prominent_in(&x, p, pmin)).collect();
                assert_eq!(got, want, "case {case}, pmin {pmin}");
                let settings = PeakSettings {
                    min_prominence: Some(pmin),
                    ..PeakSettings::default()
                };
                assert_eq!(find_peaks(&x, &settings).unwrap(), want);
            }
        }
        assert!(!prominent_in(&[0.0, 1.0, 0.0], 5, 0.1));
        assert!(prominent_in(&[0.0, 1.0, 0.0], 5, 0.0));
    }

    #[test]
    fn plateau_midpoint_rounds_left() {
        // scipy: find_peaks([0, 1, 1, 0]) → [1]; [0, 2, 2, 2, 0] → [2].
        assert_eq!(
            find_peaks(&[0.0, 1.0, 1.0, 0.0], &PeakSettings::default()).unwrap(),
            [1]
        );
        assert_eq!(
            find_peaks(&[0.0, 2.0, 2.0, 2.0, 0.0], &PeakSettings::default()).unwrap(),
            [2]
        );
        // A plateau running into the end is not a peak.
        assert!(find_peaks(&[0.0, 1.0, 1.0], &PeakSettings::default())
            .unwrap()
            .is_empty());
    }

    #[test]
    fn short_and_degenerate_input() {
        let s = PeakSettings {
            min_height: Some(0.0),
            min_distance_samples: Some(3),
            min_prominence: Some(0.0),
        };
        for x in [&[][..], &[1.0], &[1.0, 2.0], &[f64::NAN; 5], &[3.0; 9]] {
            assert!(find_peaks(x, &s).unwrap().is_empty());
        }
        assert!(find_peaks(
            &[0.0, 1.0, 0.0],
            &PeakSettings {
                min_distance_samples: Some(0),
                ..s
            }
        )
        .is_err());
    }

    #[test]
    fn seconds_to_samples_rounds_up() {
        assert_eq!(distance_samples(0.25, 400.0).unwrap(), 100);
        assert_eq!(distance_samples(0.25, 200.0).unwrap(), 50);
        assert_eq!(distance_samples(0.25, 204.8).unwrap(), 52);
        assert!(distance_samples(-1.0, 400.0).is_err());
    }
}
