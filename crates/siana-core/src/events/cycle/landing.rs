//! The landing of each cycle: its bracket in ω_x, the gait of the cycle
//! (walking or running, from the duty factor) and the landing rule that
//! gait calls for (see the parent module for the physiology).

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use super::settings::{CycleEventSettings, GaitChoice};
use crate::error::CoreError;
use crate::events::signal::{least_descending, Real, Signal};

/// The gait a cycle was read as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Gait {
    Walking,
    Running,
}

/// One right landing and what was read around it (sample indices).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cycle {
    /// The mid-swing peak of ω_x before the landing.
    pub mid_swing: usize,
    /// Last sample before ω_x falls through zero (start of the bracket).
    pub zero_fall: usize,
    /// Minimum of ω_x's plantar-flexion lobe after it (end of the bracket),
    /// refined on the 40 Hz signal (`refine_lobe_min`).
    pub lobe_min: usize,
    /// Duty factor of the stance this landing starts (bracket middle to
    /// the next toe-off, over the bracket-middle stride), when measurable.
    pub duty_factor: Option<f64>,
    pub gait: Gait,
    /// D_o: `zero_fall` walking, the impact onset (within the bracket)
    /// running; a backward step's landing (the positive peak after its
    /// negative mid-swing).
    pub initial_contact: usize,
    /// A backward step: `mid_swing` is a negative peak, and the bracket
    /// collapses onto its landing.
    pub backward: bool,
}

/// Where a cycle's mid-swing peak is and which way the swing goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Anchor {
    pub mid_swing: usize,
    pub backward: bool,
}

/// The zero fall after mid-swing `p` and the minimum of the lobe after it:
/// ω_x's first negative excursion, up to its return above zero or
/// `lobe_span` samples. Both drivers' rule ([`Signal`]).
pub(crate) fn bracket<S: Signal + ?Sized>(
    w: &S,
    p: u64,
    search: u64,
    lobe_span: u64,
) -> Option<(u64, u64)> {
    let zero = S::Value::ZERO;
    let n = w.end();
    let end = (p + search).min(n.saturating_sub(1));
    let k = (p..end).find(|&k| w.at(k) >= zero && w.at(k + 1) < zero)?;
    let stop = (k + 1 + lobe_span).min(n);
    let mut m = k + 1;
    for j in k + 1..stop {
        if w.at(j) >= zero {
            break;
        }
        if w.at(j) < w.at(m) {
            m = j;
        }
    }
    Some((k, m))
}

/// D_f before a mid-swing peak: the minimum of ω_x in the push-off before
/// the rise to mid-swing. `before` is ω_x at the samples before the peak,
/// in descending order down to the search's start (`toe_off_search_s`,
/// `span` samples, before the peak): the last negative sample (`rise`),
/// then the least within `span / 2` before it (ties: `rise`, else the
/// earliest). Descending, so the stream can feed it the zero-phase signal
/// it computes backward over its history (`stream::cycles`).
pub(crate) fn toe_off<T: Real>(
    before: impl Iterator<Item = (u64, T)>,
    span: u64,
) -> Option<u64> {
    let mut before = before;
    let (rise, z) = before.by_ref().find(|&(_, z)| z < T::ZERO)?;
    let lo = rise.saturating_sub(span / 2);
    least_descending(
        core::iter::once((rise, z)).chain(before.take_while(|&(i, _)| i >= lo)),
        rise,
    )
}

/// [`toe_off`] on a whole signal, before mid-swing `p`.
fn toe_off_in<S: Signal + ?Sized>(w: &S, p: u64, span: u64) -> Option<u64> {
    toe_off((p.saturating_sub(span)..p).rev().map(|k| (k, w.at(k))), span)
}

/// A backward step's lift-off before its negative mid-swing `p`: forward
/// walking's landing rule in reverse (the parent module), the last sample
/// before ω_x falls through zero into the mid-swing lobe, within `span`
/// (`landing_search_s`, the forward landing's window).
fn backward_lift_off(w: &[f64], p: usize, span: usize) -> Option<usize> {
    let start = p.saturating_sub(span);
    (start..p).rev().find(|&k| w[k] >= 0.0 && w[k + 1] < 0.0)
}

/// A backward step's landing after its negative mid-swing `p`: the forward
/// toe-off rule in reverse, the peak of the positive lobe ω_x rises into
/// after the mid-swing, within `span` (toe contact, as forward walking's
/// toe-off is the peak plantar-flexion rate); `span` is
/// `toe_off_search_s`, the forward toe-off's window.
fn backward_landing(w: &[f64], p: usize, span: usize) -> Option<usize> {
    let end = (p + span).min(w.len());
    let rise = (p..end).find(|&k| w[k] > 0.0)?;
    let hi = (rise + span / 2).min(w.len() - 1).max(rise);
    Some((rise..=hi).fold(rise, |best, k| if w[k] > w[best] { k } else { best }))
}

/// The minimum of `sign × fine` within `radius` samples of `k` (on a tie
/// `k`, else the earliest): with `sign` = 1 the toe-off read on the
/// less-smoothed ω_x (`toe_off_low_pass_hz`), with −1 a backward landing's
/// peak. The stream runs [`least_descending`] over its backward pass.
fn refine<F: Signal<Value = f64> + ?Sized>(fine: &F, k: u64, radius: u64, sign: f64) -> u64 {
    let Some(last) = fine.end().checked_sub(1) else {
        return k;
    };
    let hi = (k + radius).min(last);
    let lo = k.saturating_sub(radius).min(hi);
    let values = (lo..=hi).rev().map(|j| (j, sign * fine.at(j)));
    least_descending(values, k.min(hi)).unwrap_or(k.min(hi))
}

/// The bracket's end, the lobe minimum `m` of the 20 Hz ω_x after the
/// zero fall `k`, refined to the minimum of `fine` within `radius`
/// ([`refine`]; `toe_off_low_pass_hz` and `toe_off_refine_s`, the toe-off's
/// own), and kept after the zero fall. A fore-foot landing's lobe minimum is
/// where the ground reverses the rotation (the heel drops): a sharp,
/// lopsided extreme, a slow plantar flexion into a fast dorsiflexion, that
/// the 20 Hz filter moves ≈ 11 ms early and the 40 Hz one ≈ 3 ms
/// (simulator, 3.5 m/s fore-foot run at 400 Hz; the raw rate's +2 ms), as it
/// moves the toe-off's trough. The running rule keeps its impact onset
/// inside the bracket, so the early end read fore-foot runs 10.6 ms early
/// (the onset itself is ≈ +5 ms).
fn refine_lobe_min<F: Signal<Value = f64> + ?Sized>(fine: &F, k: u64, m: u64, radius: u64) -> u64 {
    refine_min(fine, m, radius).max(k + 1)
}

/// The toe-off refined to the minimum of `fine` ([`refine`]).
fn refine_min<F: Signal<Value = f64> + ?Sized>(fine: &F, k: u64, radius: u64) -> u64 {
    refine(fine, k, radius, 1.0)
}

/// A backward landing refined to the maximum of `fine` ([`refine`]).
fn refine_max<F: Signal<Value = f64> + ?Sized>(fine: &F, k: u64, radius: u64) -> u64 {
    refine(fine, k, radius, -1.0)
}

/// Running D_o: where the impact burst first rises above `fraction` of its
/// peak, the peak searched from the zero fall to `impact_span` past the
/// lobe minimum; kept inside `[zero_fall, lobe_min]`. No burst above
/// `min_peak` (none, or the high-pass at Nyquist): the lobe minimum.
/// That end is refined on the 40 Hz signal ([`refine_lobe_min`]): on the
/// 20 Hz one a fore-foot landing's minimum (the ground turning the rotation
/// into the heel drop, a lopsided extreme) sits ≈ 11 ms early, and the onset
/// clamped to it read fore-foot runs −10.6 ms (simulator sweep; −3.1 ms
/// refined).
pub(crate) fn impact_onset<S: Signal + ?Sized>(
    burst: &S,
    zero_fall: u64,
    lobe_min: u64,
    impact_span: u64,
    fraction: f64,
    min_peak: f64,
) -> u64 {
    let hi = (lobe_min + impact_span).min(burst.end().saturating_sub(1));
    let peak = (zero_fall..=hi).fold(zero_fall, |b, k| {
        if burst.at(k) > burst.at(b) {
            k
        } else {
            b
        }
    });
    if burst.at(peak).to_f64() < min_peak {
        return lobe_min;
    }
    let floor = S::Value::of(fraction) * burst.at(peak);
    let mut k = peak;
    while k > zero_fall && burst.at(k - 1) >= floor {
        k -= 1;
    }
    k.clamp(zero_fall, lobe_min)
}

/// The duty factor of the stance a landing starts: from the middle of its
/// bracket `a` (zero fall, lobe minimum) to the toe-off `to`, over the time
/// to the middle of the next landing's bracket `b`; `None` unless `to`
/// lies between them.
pub(crate) fn duty_factor(a: (u64, u64), b: (u64, u64), to: u64) -> Option<f64> {
    let mid = |c: (u64, u64)| 0.5 * (c.0 + c.1) as f64;
    let (a, b, to) = (mid(a), mid(b), to as f64);
    (b > a && to > a && to < b).then(|| (to - a) / (b - a))
}

/// The gait a measured duty factor calls for: running under
/// `run_max_duty_factor` (a flight phase), else walking.
pub(crate) fn gait_of(duty_factor: f64, s: &CycleEventSettings) -> Gait {
    if duty_factor < s.run_max_duty_factor {
        Gait::Running
    } else {
        Gait::Walking
    }
}

/// The gait a cycle is read as: the one chosen, or with `auto` the
/// measured one `measured` gives (walking when there is none).
pub(crate) fn chosen_gait(choice: GaitChoice, measured: impl FnOnce() -> Option<Gait>) -> Gait {
    match choice {
        GaitChoice::Walking => Gait::Walking,
        GaitChoice::Running => Gait::Running,
        GaitChoice::Auto => measured().unwrap_or(Gait::Walking),
    }
}

/// D_o of a forward cycle read as `gait`: the zero fall walking, the
/// impact onset ([`impact_onset`]) running.
pub(crate) fn initial_contact<S: Signal + ?Sized>(
    gait: Gait,
    burst: &S,
    bracket: (u64, u64),
    impact_span: u64,
    s: &CycleEventSettings,
) -> u64 {
    match gait {
        Gait::Walking => bracket.0,
        Gait::Running => impact_onset(
            burst,
            bracket.0,
            bracket.1,
            impact_span,
            s.right_onset_fraction,
            s.impact_min_m_s2,
        ),
    }
}

#[cfg(feature = "alloc")]
/// The cycles (one per landing found after a mid-swing peak in `swings`,
/// in time order) and the toe-offs (each after a landing), all strictly
/// increasing.
pub(super) fn cycles<F: Signal<Value = f64> + ?Sized>(
    w: &[f64],
    fine: &F,
    burst: &[f64],
    swings: &[Anchor],
    stance_mids: &[usize],
    fs: f64,
    s: &CycleEventSettings,
) -> Result<(Vec<Cycle>, Vec<usize>), CoreError> {
    let search = (s.landing_search_s * fs) as usize;
    let lobe_span = ((s.landing_lobe_s * fs) as u64).max(1);
    let to_span = (s.toe_off_search_s * fs) as usize;
    let refine = (s.toe_off_refine_s * fs) as u64;
    // The impact may peak after the slap's peak rate; look this far beyond it.
    let impact_span = (0.05 * fs) as u64;
    let mut out: Vec<Cycle> = Vec::with_capacity(swings.len());
    let mut toe_offs: Vec<usize> = Vec::with_capacity(swings.len());
    // The toe-off before each landing's swing (None: none found or not after
    // the previous landing), to measure the previous cycle's duty factor.
    let mut to_before: Vec<Option<usize>> = Vec::with_capacity(swings.len());
    for &Anchor {
        mid_swing: p,
        backward,
    } in swings
    {
        let to = if backward {
            backward_lift_off(w, p, search)
        } else {
            toe_off_in(w, p as u64, to_span as u64).map(|m| refine_min(fine, m, refine) as usize)
        };
        // The first swing's toe-off is the gait's initiation (from standing,
        // no landing before it); every later one follows a landing.
        let after_landing = |m: usize| out.last().is_none_or(|c| c.zero_fall < m);
        // … and ends a stance: not before the middle of the last one before
        // the swing (a short step's lift-off read in the slap of the landing
        // before it).
        let stance_mid = stance_mids[..stance_mids.partition_point(|&m| m < p)].last();
        let after_mid_stance = |m: usize| stance_mid.is_none_or(|&c| m > c);
        let to = to.filter(|&m| {
            after_landing(m) && after_mid_stance(m) && toe_offs.last().is_none_or(|&l| m > l)
        });
        if let Some(m) = to {
            toe_offs.push(m);
        }
        let bracketed = if backward {
            backward_landing(w, p, to_span)
                .map(|m| refine_max(fine, m as u64, refine) as usize)
                .map(|m| (m, m))
        } else {
            bracket(w, p as u64, search as u64, lobe_span)
                .map(|(k, m)| (k as usize, refine_lobe_min(fine, k, m, refine) as usize))
        };
        let Some((zero_fall, lobe_min)) = bracketed else {
            continue;
        };
        if out.last().is_some_and(|c| zero_fall <= c.lobe_min) {
            continue;
        }
        out.push(Cycle {
            mid_swing: p,
            zero_fall,
            lobe_min,
            duty_factor: None,
            gait: Gait::Walking,
            initial_contact: zero_fall,
            backward,
        });
        to_before.push(to);
    }
    // Duty factor of the stance starting at landing i: its toe-off is the
    // one before landing i + 1's swing.
    let bracket_of = |c: &Cycle| (c.zero_fall as u64, c.lobe_min as u64);
    for i in 0..out.len().saturating_sub(1) {
        if let Some(to) = to_before[i + 1] {
            out[i].duty_factor = duty_factor(bracket_of(&out[i]), bracket_of(&out[i + 1]), to as u64);
        }
    }
    // Gait per cycle; a cycle without a duty factor takes its nearest
    // measured neighbour's (the earlier on a tie), walking when none is.
    // Backward steps are walked and keep their own landing rule: their
    // duty factor decides no neighbour's gait.
    let measured: Vec<(usize, Gait)> = out
        .iter()
        .enumerate()
        .filter(|(_, c)| !c.backward)
        .filter_map(|(i, c)| {
            c.duty_factor.map(|d| (i, gait_of(d, s)))
        })
        .collect();
    for (i, c) in out.iter_mut().enumerate() {
        if c.backward {
            // Backward steps are walked: their landing is fixed above.
            continue;
        }
        c.gait = chosen_gait(s.gait, || nearest_measured(&measured, i));
        c.initial_contact =
            initial_contact(c.gait, burst, bracket_of(c), impact_span, s) as usize;
    }
    Ok((out, toe_offs))
}

/// The gait of the measured cycle nearest to cycle `i` (the earlier on a
/// tie). `measured` is sorted by cycle index, so a binary search finds the
/// two neighbours: O(log n) per cycle, where a scan of all measured cycles
/// made a day-long recording (~10⁵ cycles) quadratic.
fn nearest_measured(measured: &[(usize, Gait)], i: usize) -> Option<Gait> {
    let at = measured.partition_point(|&(j, _)| j < i);
    match (at.checked_sub(1).map(|b| measured[b]), measured.get(at)) {
        (Some((b, gb)), Some(&(a, ga))) => Some(if i - b <= a - i { gb } else { ga }),
        (Some((_, g)), None) | (None, Some(&(_, g))) => Some(g),
        (None, None) => None,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_toe_off_before_the_middle_of_the_stance_its_swing_leaves_is_dropped() {
        use super::{cycles, Anchor, CycleEventSettings};
        // ω_x at 100 Hz: a plantar-flexion dip (−3 rad/s at 265), a swing
        // peak (+4 at 300), the landing's lobe (−3 at 340).
        let w: alloc::vec::Vec<f64> = (0..500)
            .map(|k| {
                let g = |at: f64, width: f64| {
                    let z = (k as f64 - at) / width;
                    libm::exp(-0.5 * z * z)
                };
                -3.0 * g(265.0, 3.0) + 4.0 * g(300.0, 10.0) - 3.0 * g(340.0, 3.0)
            })
            .collect();
        let anchor = [Anchor {
            mid_swing: 300,
            backward: false,
        }];
        let s = CycleEventSettings::default();
        let run = |mids: &[usize]| {
            cycles(&w, &w[..], &[0.0; 500], &anchor, mids, 100.0, &s)
                .unwrap()
                .1
        };
        // Without stances, or with the stance's middle before the dip, the
        // dip is the toe-off; with the middle after it, the dip lies in the
        // first half of the stance and is no toe-off.
        assert_eq!(run(&[]), [265]);
        assert_eq!(run(&[240]), [265]);
        assert!(run(&[268]).is_empty());
        // At the middle itself: not after it, dropped.
        assert!(run(&[265]).is_empty());
        // The last stance before the peak decides, not an earlier one; a
        // stance after the peak has no say.
        assert!(run(&[100, 268]).is_empty());
        assert_eq!(run(&[240, 420]), [265]);
    }

    #[test]
    fn the_bracket_end_moves_to_the_finer_minimum_and_stays_after_the_zero_fall() {
        // The 20 Hz lobe minimum at 5; the 40 Hz one at 6 (a lopsided
        // extreme the coarser filter moved early).
        let fine = [0.0, 1.0, 0.5, -0.5, -1.0, -2.0, -3.0, 2.0, 4.0];
        assert_eq!(super::refine_lobe_min(&fine[..], 2, 5, 2), 6);
        // Radius 0 keeps the coarse minimum.
        assert_eq!(super::refine_lobe_min(&fine[..], 2, 5, 0), 5);
        // Never at or before the zero fall, whatever the finer signal says.
        let early = [-9.0, 0.0, 0.5, -0.5, -1.0, 0.0];
        assert_eq!(super::refine_lobe_min(&early[..], 2, 3, 3), 3);
    }

    #[test]
    fn refine_min_takes_the_lowest_sample_within_the_radius() {
        let fine = [0.0, -1.0, -3.0, -2.0, -4.0, 0.0, -9.0];
        // From 3 within 1 sample: samples 2..=4, lowest at 4.
        assert_eq!(super::refine_min(&fine[..], 3, 1), 4);
        // Radius 0 keeps the coarse sample; the window clips at both ends.
        assert_eq!(super::refine_min(&fine[..], 3, 0), 3);
        assert_eq!(super::refine_min(&fine[..], 0, 2), 2);
        assert_eq!(super::refine_min(&fine[..], 6, 10), 6);
        // A coarse index past the end is clipped, never out of bounds.
        assert_eq!(super::refine_min(&fine[..], 9, 1), 6);
        assert_eq!(super::refine_min(&[0.0f64; 0][..], 3, 2), 3);
    }

    use super::*;

    #[test]
    fn nearest_measured_prefers_the_earlier_on_a_tie() {
        let (w, r) = (Gait::Walking, Gait::Running);
        let m = [(2, w), (6, r), (9, w)];
        // Against the scan it replaces: min over (|i − j|, j > i).
        for i in 0..12usize {
            let scan = m
                .iter()
                .min_by_key(|(j, _)| (i.abs_diff(*j), *j > i))
                .map(|&(_, g)| g);
            assert_eq!(nearest_measured(&m, i), scan, "cycle {i}");
        }
        assert_eq!(nearest_measured(&[], 3), None);
        assert_eq!(nearest_measured(&m, 4), Some(w)); // tie 2 vs 6: earlier
    }

    #[test]
    fn a_backward_step_is_the_forward_rules_mirrored_in_time() {
        // A lift-off lobe, the negative mid-swing (minimum at 6), the
        // landing's positive lobe (peak at 10), a later bump that is not it.
        let w = [
            0.0, 1.0, 2.0, 0.5, -1.0, -3.0, -4.0, -2.0, -0.5, 1.0, 5.0, 3.0, 1.0, 0.5, 2.0,
        ];
        // The last sample before the fall into the mid-swing lobe …
        assert_eq!(backward_lift_off(&w, 6, 6), Some(3));
        // … within the span, and none with no fall before it.
        assert_eq!(backward_lift_off(&w, 6, 2), None);
        // The peak of the lobe ω_x rises into after it, within half the span
        // from the rise (sample 9: 9..=12, so not the bump at 14).
        assert_eq!(backward_landing(&w, 6, 6), Some(10));
        assert_eq!(backward_landing(&w, 6, 2), None);
        // Refined to the maximum of the finer signal nearby.
        let fine = [
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 6.0, 5.0, 0.0, 0.0, 0.0, 9.0,
        ];
        assert_eq!(refine_max(&fine[..], 10, 1), 9);
        assert_eq!(refine_max(&fine[..], 10, 0), 10);
    }

    #[test]
    fn bracket_spans_the_first_negative_lobe() {
        // Up, through zero after sample 3, a lobe with its minimum at 6,
        // back above zero at 8, a deeper dip later that is not this lobe's.
        let w = [1.0, 3.0, 2.0, 0.5, -1.0, -2.0, -3.0, -1.0, 0.5, -9.0, 0.0];
        assert_eq!(bracket(&w[..], 1, 10, 20), Some((3, 6)));
        // The lobe span caps the search.
        assert_eq!(bracket(&w[..], 1, 10, 2), Some((3, 5)));
        // No fall through zero within the search.
        assert_eq!(bracket(&w[..], 1, 2, 20), None);
    }

    #[test]
    fn impact_onset_stays_in_the_bracket() {
        let mut burst = [0.0; 40];
        // A burst rising at 12, peaking at 15, inside the bracket [10, 20].
        for (k, v) in [(12, 1.0), (13, 3.0), (14, 6.0), (15, 10.0), (16, 5.0)] {
            burst[k] = v;
        }
        // 30 % of 10: first sample ≥ 3 walking back from 15 is 13.
        assert_eq!(impact_onset(&burst[..], 10, 20, 5, 0.3, 1.0), 13);
        // A bracket ending before the onset clamps it to the lobe minimum.
        assert_eq!(impact_onset(&burst[..], 5, 11, 5, 0.3, 1.0), 11);
        // A burst below the minimum peak is no impact.
        assert_eq!(impact_onset(&burst[..], 10, 20, 5, 0.3, 11.0), 20);
        // No burst: the lobe minimum.
        assert_eq!(impact_onset(&[0.0; 40][..], 10, 20, 5, 0.3, 1.0), 20);
    }
}
