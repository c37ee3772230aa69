//! Phase II in a stream: the default method's gyro-cycle events
//! ([`events::cycle`](crate::events::cycle), [`landing`]) read off a
//! bounded history instead of the whole recording.
//!
//! - Mid-swing peaks of the low-passed ω_x: the batch takes `find_peaks`
//!   with height, distance and prominence over the whole signal. Here a
//!   peak is confirmed once ω_x has fallen `swing_min_prominence_rad_s`
//!   below it after rising as much above the trough before it (hysteresis):
//!   the prominence measured against the neighbouring troughs instead of
//!   the bases at the nearest higher peaks, which for gait (each swing peak
//!   followed by the negative slap lobe) is the same peak set. A peak
//!   within `min_stride_s` of the previous one replaces it when higher and
//!   not yet read, as `find_peaks`' distance rule keeps the higher.
//! - Each peak's cycle (toe-off before it, landing bracket and impact
//!   after it) is read with the batch's rules once the look-ahead the
//!   rules need has arrived: `landing_search_s + landing_lobe_s` + 50 ms.
//! - The toe-off is found on the 20 Hz signal and refined, as the batch
//!   does, to the minimum of ω_x low-passed at `toe_off_low_pass_hz`
//!   within `toe_off_refine_s`, both zero-phase as the batch's: the
//!   history holds the causal passes ([`Slot::wx`], [`Slot::wx_fine`]) and
//!   the cycle runs the same filters backward over the samples it reads (a
//!   forward-backward filter is `sosfiltfilt`'s; only its start-up
//!   transient differs, see `toe_off` and `refine_min`). Read on the
//!   causal signals, with their group delay compensated, the toe-off was
//!   1–2 samples early (a causal filter's skewed impulse response moves a
//!   narrow trough's minimum; simulator, 400 Hz: 3.5 ms bias with the
//!   causal 40 Hz refinement) and, where the push-off has two minima, at
//!   the other one.
//! - The gait of a cycle (walking/running landing rule) comes from the
//!   latest measured duty factor — the previous cycle's; the batch uses the
//!   cycle's own, which needs the next cycle. They differ only where the
//!   gait changes.
//!
//! [`landing`]: crate::events::cycle::landing

use crate::events::cycle::{
    bracket, chosen_gait, duty_factor, gait_of, initial_contact, left_onset, toe_off,
    CycleEventSettings, Gait,
};
use crate::events::signal::{least_descending, Read, Signal};

use crate::dsp::causal::{backward_pass, settle_samples, Butter4};
use crate::dsp::ring::Ring;
use crate::math32::f32_above;
use super::slot::{Slot, AZ_LSB_M_S2};

/// One gait cycle's landing as read.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CycleRead {
    zero_fall: u64,
    lobe_min: u64,
    initial_contact: u64,
    /// The toe-off before this cycle's swing (after the filter of the
    /// batch: after the previous landing's zero fall and the last toe-off).
    toe_off_before: Option<u64>,
}

/// The events of one stride `[start, end)`, in aligned samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrideEvents {
    pub start: u64,
    pub end: u64,
    pub toe_off: Option<u64>,
    pub left_contact: Option<u64>,
    /// Gravity-free vertical acceleration at the landing and toe-off, m/s².
    pub az_start_m_s2: f32,
    pub az_toe_off_m_s2: Option<f32>,
}

/// The event filters' designs (their states are not used): the toe-off
/// is read zero-phase by running them backward over the history.
#[derive(Debug, Clone, Copy)]
pub struct ToeOffFilters<'a> {
    /// The `gyro_low_pass_hz` filter, whose causal output the history holds
    /// `coarse_delay` samples early ([`Slot::wx`]).
    pub coarse: &'a Butter4,
    pub coarse_delay: u64,
    /// The `toe_off_low_pass_hz` filter, whose causal output the history
    /// holds `fine_delay` samples early ([`Slot::wx_fine`]).
    pub fine: &'a Butter4,
    pub fine_delay: u64,
}

/// Sample counts derived from the settings.
#[derive(Debug, Clone, Copy)]
struct Spans {
    search: u64,
    lobe: u64,
    toe_off: u64,
    refine: u64,
    /// Samples the backward passes run before the samples they are read
    /// at (the fine and the coarse filter).
    settle: u64,
    settle_coarse: u64,
    impact: u64,
    min_distance: u64,
}

#[derive(Debug, Clone)]
pub struct CycleDetector {
    s: CycleEventSettings,
    spans: Spans,
    rising: bool,
    extreme: (f32, u64),
    /// Confirmed peaks not yet read (at most two within the look-ahead).
    pending: [Option<Pending>; 2],
    last_peak: Option<(f32, u64)>,
    last_cycle: Option<CycleRead>,
    last_toe_off: Option<u64>,
    last_gait: Option<Gait>,
    pub right_landings: u64,
    pub left_landings: u64,
    /// `s.swing_min_prominence_rad_s as f32`, once (no f64 per sample),
    /// and the peak height as the `f32` that compares as the `f64` does.
    prominence: f32,
    min_peak: f32,
}

/// A confirmed mid-swing peak not yet read, and a later one within
/// `min_stride_s` of it (its rival under the distance rule), whose
/// contest is decided when the first is read ([`rival_wins`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending {
    peak: (f32, u64),
    rival: Option<(f32, u64)>,
}

/// What reading one cycle gave.
#[derive(Debug, Clone, Copy, Default)]
pub struct CycleOutput {
    /// A mid-swing peak confirmed at this sample (starts a stance search).
    pub peak: Option<u64>,
    /// A stride whose events are now complete.
    pub stride: Option<StrideEvents>,
}

impl CycleDetector {
    pub fn new(s: &CycleEventSettings, fs: f64) -> Self {
        let n = |t: f64| (t * fs) as u64;
        let settle = |hz: f64| settle_samples(hz, fs);
        CycleDetector {
            s: *s,
            spans: Spans {
                search: n(s.landing_search_s),
                lobe: n(s.landing_lobe_s).max(1),
                toe_off: n(s.toe_off_search_s),
                refine: n(s.toe_off_refine_s),
                settle: settle(s.toe_off_low_pass_hz),
                settle_coarse: settle(s.gyro_low_pass_hz),
                impact: n(0.05),
                min_distance: (libm::round(s.min_stride_s * fs) as u64).max(1),
            },
            rising: true,
            extreme: (f32::NEG_INFINITY, 0),
            pending: [None; 2],
            last_peak: None,
            last_cycle: None,
            last_toe_off: None,
            last_gait: None,
            right_landings: 0,
            left_landings: 0,
            prominence: s.swing_min_prominence_rad_s as f32,
            min_peak: f32_above(s.swing_min_peak_rad_s),
        }
    }

    /// Look-ahead after a peak before its cycle is read, samples.
    fn lookahead(&self) -> u64 {
        self.spans.search + self.spans.lobe + self.spans.impact + 1
    }

    /// The newest aligned sample `j` is in `ring`.
    pub fn push<const N: usize>(
        &mut self,
        j: u64,
        ring: &Ring<Slot, N>,
        filters: ToeOffFilters<'_>,
    ) -> CycleOutput {
        let mut out = CycleOutput::default();
        let w = ring.get(j).map_or(0.0, |s| s.wx);
        let prom = self.prominence;
        if self.rising {
            if w > self.extreme.0 {
                self.extreme = (w, j);
            } else if w < self.extreme.0 - prom {
                let peak = self.extreme;
                if peak.0 >= self.min_peak {
                    out.peak = self.accept(peak).then_some(peak.1);
                }
                self.rising = false;
                self.extreme = (w, j);
            }
        } else if w < self.extreme.0 {
            self.extreme = (w, j);
        } else if w > self.extreme.0 + prom {
            self.rising = true;
            self.extreme = (w, j);
        }
        if let Some(e) = self.pending[0] {
            if j >= e.peak.1 + self.lookahead() && !self.contest(ring, filters) {
                out.stride = self.read_next(ring, filters);
            }
        }
        out
    }

    /// Decides the first pending peak's contest with its rival, if it has
    /// one: true when the rival, higher on the zero-phase signal, took its
    /// place (to be read after its own look-ahead: it comes later).
    fn contest<const N: usize>(&mut self, ring: &Ring<Slot, N>, filters: ToeOffFilters<'_>) -> bool {
        let Some(e) = self.pending[0] else {
            return false;
        };
        let Some(r) = e.rival else {
            return false;
        };
        self.pending[0] = Some(if rival_wins(ring, e.peak.1, r.1, self.spans.settle_coarse, &filters) {
            Pending { peak: r, rival: None }
        } else {
            Pending { peak: e.peak, rival: None }
        });
        self.pending[0] != Some(Pending { peak: e.peak, rival: None })
    }

    /// Reads the first pending peak's cycle.
    fn read_next<const N: usize>(
        &mut self,
        ring: &Ring<Slot, N>,
        filters: ToeOffFilters<'_>,
    ) -> Option<StrideEvents> {
        let e = self.pending[0]?;
        self.pending = [self.pending[1], None];
        self.read_cycle(e.peak.1, ring, filters)
    }

    /// Applies the distance rule; true when the peak is kept (higher than
    /// the previous one within `min_stride_s` on the causal signal: it ends
    /// the stance search there). A peak within `min_stride_s` of a pending
    /// one becomes that one's rival (the higher of two rivals on the causal
    /// signal stays), and which of the two is read is decided on the
    /// zero-phase signal when the first is read ([`rival_wins`]), as the
    /// batch's `find_peaks` keeps the higher of two close peaks of its
    /// zero-phase ω_x.
    fn accept(&mut self, peak: (f32, u64)) -> bool {
        if let Some((v, p)) = self.last_peak {
            if peak.1 - p < self.spans.min_distance {
                let entry = self
                    .pending
                    .iter_mut()
                    .flatten()
                    .find(|e| e.peak.1 == p || e.rival.is_some_and(|r| r.1 == p));
                let Some(e) = entry else {
                    // The previous one is read: too late for a contest.
                    return false;
                };
                match e.rival {
                    Some(r) if peak.0 <= r.0 => return false,
                    _ => e.rival = Some(peak),
                }
                if peak.0 > v {
                    self.last_peak = Some(peak);
                    return true;
                }
                return false;
            }
        }
        self.last_peak = Some(peak);
        let new = Pending { peak, rival: None };
        match self.pending.iter_mut().find(|s| s.is_none()) {
            Some(s) => *s = Some(new),
            // Two unread peaks within the look-ahead: impossible with
            // min_stride_s ≥ the look-ahead / 2; drop the newest.
            None => return false,
        }
        true
    }

    /// Reads every pending cycle with the history there is (end of input).
    pub fn flush<const N: usize>(
        &mut self,
        ring: &Ring<Slot, N>,
        filters: ToeOffFilters<'_>,
    ) -> [Option<StrideEvents>; 2] {
        let mut out = [None; 2];
        for o in &mut out {
            if self.pending[0].is_some() {
                // The contest first, with the history there is.
                self.contest(ring, filters);
                *o = self.read_next(ring, filters);
            }
        }
        out
    }

    /// The batch's per-cycle rules (`cycle/landing.rs`) on the history.
    /// Out of line: its f64 (the duty factor) is per cycle, and
    /// scripts/mcu.sh's check of the per-sample path stops at this symbol.
    #[inline(never)]
    fn read_cycle<const N: usize>(
        &mut self,
        p: u64,
        ring: &Ring<Slot, N>,
        filters: ToeOffFilters<'_>,
    ) -> Option<StrideEvents> {
        let end = ring.next_index();
        let w = Read {
            end,
            read: |k: u64| ring.get(k).map_or(0.0, |s| s.wx),
        };
        let burst = Read {
            end,
            read: |k: u64| ring.get(k).map_or(0.0, |s| s.burst_m_s2()),
        };
        let sp = self.spans;
        // D_f before mid-swing p, on the zero-phase signals.
        let to = toe_off_before(ring, p, sp.toe_off, sp.settle_coarse, &filters)
            .map(|m| refine_min(ring, m, sp.refine, sp.settle, &filters));
        let prev = self.last_cycle;
        let to = to.filter(|&m| {
            prev.is_some_and(|c| c.zero_fall < m) && self.last_toe_off.is_none_or(|l| m > l)
        });
        if let Some(m) = to {
            self.last_toe_off = Some(m);
        }
        // The landing bracket after p.
        let (zero_fall, lobe_min) = bracket(&w, p, sp.search, sp.lobe)?;
        // Its end refined on the zero-phase 40 Hz signal, as the batch's
        // (`landing::refine_lobe_min`); within the look-ahead (the refine
        // radius is under the impact span).
        let lobe_min = refine_min(ring, lobe_min, sp.refine, sp.settle, &filters).max(zero_fall + 1);
        if prev.is_some_and(|c| zero_fall <= c.lobe_min) {
            return None;
        }
        // The previous cycle's duty factor, now measurable.
        if let (Some(c), Some(t)) = (prev, to) {
            if let Some(d) = duty_factor((c.zero_fall, c.lobe_min), (zero_fall, lobe_min), t) {
                self.last_gait = Some(gait_of(d, &self.s));
            }
        }
        let gait = chosen_gait(self.s.gait, || self.last_gait);
        let initial_contact =
            initial_contact(gait, &burst, (zero_fall, lobe_min), sp.impact, &self.s);
        let cycle = CycleRead {
            zero_fall,
            lobe_min,
            initial_contact,
            toe_off_before: to,
        };
        self.last_cycle = Some(cycle);
        self.right_landings += 1;
        let c = prev?;
        let (a, b) = (c.initial_contact, initial_contact);
        let toe_off = cycle.toe_off_before.filter(|&t| t > a && t < b);
        // I_o: the batch's rule; a burst of zero is none.
        let s = &self.s;
        let left_contact = left_onset(&burst, a, b, s.left_window_half_width, s.left_onset_fraction)
            .filter(|&(_, peak)| burst.at(peak) > 0.0)
            .map(|(k, _)| k);
        self.left_landings += u64::from(left_contact.is_some());
        let az = |k: u64| {
            ring.get(k)
                .map_or(0.0, |s| f32::from(s.az_cm_s2) * AZ_LSB_M_S2)
        };
        Some(StrideEvents {
            start: a,
            end: b,
            toe_off,
            left_contact,
            az_start_m_s2: az(a),
            az_toe_off_m_s2: toe_off.map(az),
        })
    }
}

/// The batch's D_f search ([`toe_off`]) on ω_x low-passed zero-phase at
/// `gyro_low_pass_hz`, before mid-swing `p` (within `span`). The
/// zero-phase signal is the backward pass over the history's causal one;
/// as that is held `coarse_delay` samples early, the backward output at
/// slot `j` is the zero-phase value at `j + coarse_delay` (exactly: the
/// delay is a whole number of samples either way), and it comes in the
/// descending order the rule reads. Why zero-phase: a push-off trough
/// with two minima (heel rise, then toe-off) is read at the same one as
/// the batch; the causal filter deepens the first (gaitmap: 4 of 61
/// toe-offs 44–54 ms early).
fn toe_off_before<const N: usize>(
    ring: &Ring<Slot, N>,
    p: u64,
    span: u64,
    settle: u64,
    f: &ToeOffFilters<'_>,
) -> Option<u64> {
    let newest = ring.next_index().checked_sub(1)?;
    let d = f.coarse_delay;
    // Zero-phase index i is slot i − d.
    let first = p.saturating_sub(span).max(ring.oldest() + d);
    let top = (p + settle).min(newest + d);
    if p == 0 || top < first {
        return None;
    }
    let before = backward_pass(f.coarse, d, first, top, |j| ring.get(j).map(|s| s.wx)).skip_while(|&(i, _)| i >= p);
    toe_off(before, span)
}

/// Whether the rival peak `r` beats the pending peak `p` under the batch's
/// distance rule: higher on ω_x low-passed zero-phase at
/// `gyro_low_pass_hz` (the backward pass over the history, as in
/// [`toe_off_before`]), each peak's height the signal's maximum within
/// `coarse_delay` samples of it (the causal signal's peaks, compensated at
/// the low-pass's group delay at 2 Hz, sit within a fraction of that delay
/// of the zero-phase ones). PyShoe 2017-11-27-11-23-18 at 5.65 s: two
/// peaks 85 ms apart after the heel's impact, the first higher zero-phase
/// (7.14 against 6.98 rad/s) and the second causally (7.71 against 7.20);
/// the batch read the landing after the first, the stream 105 ms later.
fn rival_wins<const N: usize>(
    ring: &Ring<Slot, N>,
    p: u64,
    r: u64,
    settle: u64,
    f: &ToeOffFilters<'_>,
) -> bool {
    let Some(newest) = ring.next_index().checked_sub(1) else {
        return false;
    };
    let d = f.coarse_delay;
    let first = p.saturating_sub(d).max(ring.oldest() + d);
    let top = (r + d + settle).min(newest + d);
    if top < first {
        return false;
    }
    let (mut at_p, mut at_r) = (f32::NEG_INFINITY, f32::NEG_INFINITY);
    for (i, v) in backward_pass(f.coarse, d, first, top, |j| ring.get(j).map(|s| s.wx)) {
        if i.abs_diff(r) <= d {
            at_r = at_r.max(v);
        }
        if i.abs_diff(p) <= d {
            at_p = at_p.max(v);
        }
    }
    at_r > at_p
}

/// The minimum within `radius` samples of `k` of ω_x low-passed zero-phase
/// at `toe_off_low_pass_hz`, as the batch's `refine_min` (ties keep `k`,
/// then the earliest). The history holds the forward pass y, `fine_delay`
/// samples early; the backward pass runs the filter's sections over it
/// from `settle` samples after the window down to its start, which is
/// `sosfiltfilt`'s signal there (shifted by the whole `fine_delay`, as in
/// [`toe_off`]) once the start-up transient has decayed. Bounded by what
/// the history holds.
fn refine_min<const N: usize>(
    ring: &Ring<Slot, N>,
    k: u64,
    radius: u64,
    settle: u64,
    f: &ToeOffFilters<'_>,
) -> u64 {
    let Some(newest) = ring.next_index().checked_sub(1) else {
        return k;
    };
    let d = f.fine_delay;
    // Zero-phase index i is slot i − d.
    let hi = (k + radius).min(newest + d);
    let lo = k.saturating_sub(radius).max(ring.oldest() + d).min(hi);
    let top = (hi + settle).min(newest + d);
    let values = backward_pass(f.fine, d, lo, top, |j| ring.get(j).map(Slot::wx_fine_rad_s)).skip_while(|&(i, _)| i > hi);
    least_descending(values, k.min(hi)).unwrap_or(k.min(hi))
}

#[cfg(all(test, feature = "alloc"))]
mod tests {
    use super::*;
    use crate::dsp::butterworth::{butter, FilterKind};
    use crate::dsp::filtfilt::sosfiltfilt;
    use alloc::vec::Vec;

    /// ω_x (local frame: the sensor's gyr_y), rad/s, of PyShoe
    /// 2017-11-27-11-23-18 from 5.400 to 5.900 s at 200 Hz: the swing's
    /// peak (5.535 s), the heel's impact (≈ 5.62 s), two peaks after it
    /// (5.650 and 5.735 s), the stance.
    const PYSHOE_5_4_S: [f64; 101] = [
        1.274, 2.314, 2.405, 1.970, 1.865, 1.840, 1.784, 1.881, 2.252, 2.617, 3.013, 3.291, 3.499,
        3.622, 3.675, 3.770, 3.890, 4.011, 4.107, 4.196, 4.394, 4.621, 5.026, 5.473, 5.780, 6.063,
        6.158, 6.151, 6.048, 5.933, 5.798, 5.685, 5.638, 5.620, 5.597, 5.481, 5.237, 4.907, 4.379,
        3.629, 2.676, 1.768, 1.077, 0.598, 0.270, 0.618, 1.737, 3.854, 5.845, 7.308, 8.207, 7.631,
        5.668, 2.966, 0.436, -1.803, -3.279, -3.537, -3.162, -2.634, -1.458, -0.495, -0.350,
        -0.828, 1.354, 6.005, 8.134, 8.895, 8.516, 5.741, 3.482, 2.817, 2.622, 3.081, 3.683,
        3.302, 2.281, 0.770, 0.039, -0.857, -1.322, -1.035, -1.543, -0.873, -0.516, -0.711,
        -0.774, -0.785, -0.710, -0.593, -0.500, -0.486, -0.483, -0.519, -0.541, -0.570, -0.626,
        -0.720, -0.878, -1.004, -1.180,
    ];

    struct Case {
        /// The contest's verdict, the zero-phase one (`sosfiltfilt`, f64,
        /// each peak's maximum within the delay) and the causal history's.
        contest: bool,
        zero_phase: (f64, f64),
        causal: bool,
    }

    /// The history of `x` (200 Hz) as the stream holds it, the peaks near
    /// `t1` and `t2` found on it, and the three rankings of the two.
    fn case(x: &[f64], t1: u64, t2: u64) -> Case {
        let fs = 200.0;
        let lp = Butter4::new(20.0, FilterKind::LowPass, fs).unwrap();
        let d = libm::round(lp.group_delay_samples(2.0, fs)) as u64;
        let filters = ToeOffFilters {
            coarse: &lp,
            coarse_delay: d,
            fine: &lp,
            fine_delay: d,
        };
        let zero_phase = sosfiltfilt(&butter(4, 20.0, FilterKind::LowPass, fs).unwrap(), x).unwrap();
        let mut f = lp;
        let y: Vec<f32> = x.iter().map(|&v| f.push(v as f32)).collect();
        // Slot j holds the causal output at j + d (compensated).
        let mut ring: Ring<Slot, 512> = Ring::new(Slot::default());
        for &wx in &y[d as usize..] {
            ring.push(Slot { wx, ..Slot::default() });
        }
        let wx = |k: u64| ring.get(k).unwrap().wx;
        let peak_near = |at: u64| (at - 6..=at + 6).max_by(|&a, &b| wx(a).total_cmp(&wx(b))).unwrap();
        let (p, r) = (peak_near(t1), peak_near(t2));
        let zp_max = |k: u64| {
            (k - d..=k + d)
                .map(|i| zero_phase[i as usize])
                .fold(f64::NEG_INFINITY, f64::max)
        };
        Case {
            contest: rival_wins(&ring, p, r, settle_samples(20.0, fs), &filters),
            zero_phase: (zp_max(p), zp_max(r)),
            causal: wx(r) > wx(p),
        }
    }

    #[test]
    fn the_rival_contest_ranks_the_recorded_peaks_as_the_batch() {
        // 0.5 s of the edge values either side (the filters' memory is
        // ≈ 40 ms): the two peaks at 150 and 167.
        let x: Vec<f64> = core::iter::repeat_n(PYSHOE_5_4_S[0], 100)
            .chain(PYSHOE_5_4_S)
            .chain(core::iter::repeat_n(PYSHOE_5_4_S[100], 100))
            .collect();
        let c = case(&x, 150, 167);
        // Zero-phase the first is higher (the batch's 7.14 against 6.98
        // rad/s, there on the calibrated rate), causally the second: the
        // contest keeps the first.
        assert!(c.zero_phase.0 > c.zero_phase.1 + 0.05, "{:?}", c.zero_phase);
        assert!(c.causal);
        assert!(!c.contest);
    }

    /// Two peaks 85 ms apart at 200 Hz, the first narrow, the second
    /// broader, the second's height stepped through the first's.
    #[test]
    fn the_rival_contest_ranks_two_close_peaks_as_the_zero_phase_signal() {
        let mut compared = 0;
        for step in 0..41 {
            let h2 = 0.8 + 0.01 * step as f64;
            let x: Vec<f64> = (0..400)
                .map(|k| {
                    let g = |at: f64, width: f64| {
                        let z = (k as f64 - at) / width;
                        libm::exp(-0.5 * z * z)
                    };
                    g(150.0, 1.5) + h2 * g(167.0, 3.0)
                })
                .collect();
            let c = case(&x, 150, 167);
            let (zp, zr) = c.zero_phase;
            if (zp - zr).abs() < 1e-3 {
                continue; // a tie within the f32 history's precision
            }
            compared += 1;
            assert_eq!(c.contest, zr > zp, "h2 {h2}: zero-phase {zp} vs {zr}");
        }
        assert!(compared >= 30, "{compared}");
    }
}
