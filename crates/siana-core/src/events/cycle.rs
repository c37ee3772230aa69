//! A better Phase II: events located inside each gait cycle of the
//! sagittal angular rate (`--method gyro-zupt`).
//!
//! The seed finds each event type on its own, by thresholds on the whole
//! recording, so one foot's impact is often taken for the other's and
//! broad peaks are located late or early. Foot-mounted IMU practice
//! (Mariani et al. 2010, Rampp et al. 2015, Falbriard et al. 2018) anchors
//! every cycle on the mid-swing peak of the sagittal angular rate ω_x, the
//! largest and most regular feature of gait, and reads the events around it.
//!
//! **The landing bracket.** After mid-swing ω_x falls through zero (the
//! foot stops dorsiflexing) and then dips into one plantar-flexion lobe
//! (the foot slap, ended when the forefoot is down). The first contact
//! lies inside `[zero fall, lobe minimum]` in every gait (the minimum found
//! on the 20 Hz signal and read on the 40 Hz one, as the toe-off: a
//! fore-foot landing's minimum is where the ground turns the rotation into
//! the heel drop, a lopsided extreme the 20 Hz filter moves ≈ 11 ms early);
//! where depends on the gait ([`landing`]):
//!
//! - **walking**: the heel meets the ground with the foot at its peak
//!   dorsiflexion, so the contact *is* the zero fall (gaitmap mocap:
//!   +1 ± 4 ms); the impact burst comes ≈ 20 ms later, when the soft heel
//!   strike has built up force, and the slap's peak ≈ 60 ms later;
//! - **running** (a flight phase): leg retraction ends the swing, so the
//!   foot already rotates toward plantar flexion in the air and the zero
//!   fall comes tens of ms before contact (PyShoe VICON: the foot's contact
//!   point still moves at 1.5–2 m/s then, ≈ 6 cm above its stance height).
//!   The contact is the one thing that makes an impact: D_o is the onset of
//!   the high-frequency acceleration burst, kept inside the bracket; with no
//!   burst, the lobe minimum (Falbriard et al. 2018's most precise feature).
//!
//! **Which gait.** Running is the gait with a flight phase: the foot's
//! stance is shorter than half the stride (duty factor < 0.5; walking
//! ≳ 0.58, jogging ≈ 0.40, Novacheck 1998). Each cycle's duty factor is
//! measured from the bracket's middle (within half a bracket, ≤ 4 % of the
//! stride, of the true landing in either gait) to the toe-off, so the
//! decision does not depend on the rule it selects.
//!
//! - D_f, right toe-off: the peak plantar-flexion rate (minimum of ω_x) in
//!   the push-off before mid-swing — the seed's own feature (§2.6.2),
//!   Falbriard et al.'s for terminal contact — found on the 20 Hz signal
//!   and read on a 40 Hz one (`toe_off_low_pass_hz`), whose minimum the
//!   filter moves less. A toe-off (or a backward step's lift-off) ends a
//!   stance, so one found before the middle of the stance its swing leaves
//!   is none (a short first step read in the slap of the landing before
//!   it; with the swing classification only, which lists the stances);
//! - I_o, left landing: the onset of the strongest acceleration burst near
//!   the middle of the right cycle. The window encodes one prior: steps of
//!   healthy gait split the stride nearly in half (step asymmetry well
//!   under 10 % of the stride), so the left landing lies within
//!   ±`left_window_half_width` of mid-cycle.
//!
//! **Which way, and whether a step at all** ([`direction`]). Each swing
//! between two stances is integrated on its own: one that moves the foot
//! under [`CycleEventSettings::step_min_length_m`] is no step (a shuffle, a
//! turn on the spot), and its mid-swing peak is dropped, as is a rate peak
//! inside a stance (the foot shifting while it stands), and a forward swing
//! keeps only one peak (one swing is one step): its highest, unless that
//! one sits on an impact ([`REBOUND_REACH_S`]: the slap's rebound of a
//! high-stepping walk, whose swing rotates slowly) and a maximum clear of
//! impacts exists (a "swing" of 1.5 typical strides or more has lost a
//! stance, and each of its peaks is a step). The recording's opening swing,
//! before its first stance, is one forward swing too (a recording that
//! starts in motion has no stance to integrate it from): a fore-foot
//! landing's heel drop rotates faster than the first half swing from
//! standing, and was read as its mid-swing, the landing ≈ 50 ms late. One
//! that moves it against its
//! forward axis is a backward step. Backward walking is forward
//! walking in reverse (Grasso et al. 1998), so its mid-swing rate is a
//! negative peak and its events are the forward rules mirrored in time
//! ([`landing`]): the lift-off at the zero fall before that peak (a forward
//! landing reversed), the landing at the positive peak after it (a forward
//! toe-off reversed). Simulator played backward: landing 1.3–1.7 ms,
//! lift-off 2.9–3.1 ms RMSE (`siana-lab/tests/sim_backward.rs`).

#[path = "cycle/direction.rs"]
pub mod direction;
#[path = "cycle/landing.rs"]
pub mod landing;
#[path = "cycle/settings.rs"]
mod settings;

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

#[cfg(feature = "alloc")]
use crate::dsp::butterworth::{butter, FilterKind, Sos};
#[cfg(feature = "alloc")]
use crate::dsp::filtfilt::{
    sosfiltfilt_extended, sosfiltfilt_lanes_of, sosfiltfilt_of, FiltfiltStates, OddExtension,
};
#[cfg(feature = "alloc")]
use crate::dsp::peaks::{distance_samples, find_peaks, PeakSettings};
use crate::error::CoreError;
use crate::events::signal::{Real, Signal};
#[cfg(feature = "alloc")]
use crate::events::GaitEvents;
#[cfg(feature = "alloc")]
use crate::sensor::{ImuSamples, ImuSeries};

pub use landing::{Anchor, Cycle, Gait};
pub(crate) use landing::{
    bracket, chosen_gait, duty_factor, gait_of, initial_contact, toe_off,
};
pub use settings::{CycleEventSettings, GaitChoice};

#[cfg(feature = "alloc")]
/// The filter `design` ([`design`]) of the `n` samples `x` gives, or the
/// samples themselves when the cut-off is at or above Nyquist (`None`:
/// nothing to remove).
fn filtered_by(
    design: Option<Sos>,
    n: usize,
    x: impl Fn(usize) -> f64,
    kind: FilterKind,
) -> Result<Vec<f64>, CoreError> {
    match design {
        Some(sos) => sosfiltfilt_of(&sos, n, x),
        None => Ok(match kind {
            FilterKind::LowPass => (0..n).map(x).collect(),
            FilterKind::HighPass => alloc::vec![0.0; n],
        }),
    }
}

#[cfg(feature = "alloc")]
/// The 4th-order Butterworth at `cutoff_hz` the event signals are filtered
/// with, or `None` when the cut-off is at or above Nyquist (nothing to
/// design: a low-pass keeps the samples, a high-pass leaves nothing).
fn design(fs: f64, cutoff_hz: f64, kind: FilterKind) -> Result<Option<Sos>, CoreError> {
    if cutoff_hz >= 0.5 * fs {
        return Ok(None);
    }
    butter(4, cutoff_hz, kind, fs).map(Some)
}

#[cfg(feature = "alloc")]
/// A low-pass at `cutoff_hz` of the `n` samples `x` gives, read sample by
/// sample ([`Signal`]) without a whole-recording array: the filter's
/// states every few samples ([`FiltfiltStates`]: each value the bit of
/// [`filtered_by`]'s), or the samples themselves at or above Nyquist. For a
/// signal read in a few short windows (the toe-off's refinement: issue 21).
enum LowPassed<X> {
    Filtered(FiltfiltStates<X>),
    Raw { n: usize, x: X },
}

#[cfg(feature = "alloc")]
impl<X: Fn(usize) -> f64> Signal for LowPassed<X> {
    type Value = f64;
    fn end(&self) -> u64 {
        match self {
            LowPassed::Filtered(f) => f.len() as u64,
            LowPassed::Raw { n, .. } => *n as u64,
        }
    }
    fn at(&self, k: u64) -> f64 {
        match self {
            LowPassed::Filtered(f) => f.value(k as usize),
            LowPassed::Raw { x, .. } => x(k as usize),
        }
    }
}

#[cfg(feature = "alloc")]
/// The impact signal: Σ over the accelerometer axes of |high-passed a|,
/// summed in axis order. The three axes are filtered side by side, each
/// sample read twice, by the forward pass and by its block's re-run
/// before the backward pass ([`sosfiltfilt_lanes_of`], each axis the bits
/// of its own filter; issue 21: three filters of one axis each read every
/// sample three times, 342 instructions a sample on the simulated
/// 10-minute run, callgrind), and summed as the backward pass goes: the one
/// whole-recording array of the sum (the lanes' three were the process's
/// peak, 24 B a sample: massif, 1-hour run).
fn burst_signal<S: ImuSamples + ?Sized>(
    series: &S,
    s: &CycleEventSettings,
) -> Result<Vec<f64>, CoreError> {
    let fs = series.sample_rate_hz();
    let n = series.len();
    // At or above Nyquist the high-pass leaves nothing (`filtered`).
    let Some(sos) = design(fs, s.burst_high_pass_hz, FilterKind::HighPass)? else {
        return Ok(alloc::vec![0.0; n]);
    };
    sosfiltfilt_lanes_of(
        &sos,
        n,
        |k| series.acc_at(k).0,
        |h| libm::fabs(h[0]) + libm::fabs(h[1]) + libm::fabs(h[2]),
    )
}

#[cfg(feature = "alloc")]
/// The right foot's gait cycles of a calibrated series: one per landing,
/// with its bracket, its gait and the chosen D_o, plus the toe-offs. The
/// swings are classified ([`direction`]) on `series` itself, with its
/// stances found there: both its sensors must share one frame (a raw
/// recording does; [`detect_cycles_in`] takes a separate one).
pub fn detect_cycles(
    series: &ImuSeries,
    settings: &CycleEventSettings,
) -> Result<(Vec<Cycle>, Vec<usize>), CoreError> {
    let swings = direction::classify_swings(series, settings)?;
    detect_cycles_in(
        series,
        SwingInput {
            swings: &swings,
            clipped: &[],
        },
        settings,
    )
}

/// The swings the cycle detector reads ([`direction`]): classified on the
/// recording with both sensors in the accelerometer's frame
/// ([`inertial_series`](crate::strides::inertial::inertial_series); the
/// calibrated series rotates only the accelerometer by K_A, which would
/// tilt every swing by that rotation) and the stances found on it. Empty:
/// no classification (every positive mid-swing peak is a forward step).
#[derive(Debug, Clone, Copy)]
pub struct SwingInput<'a> {
    pub swings: &'a [(core::ops::Range<usize>, direction::Swing)],
    /// Per sample: whether a gyroscope reading there or next to it clipped
    /// at the sensor's full scale
    /// ([`GyroClipping::near_clipped`](crate::strides::clipping::GyroClipping::near_clipped));
    /// empty when none did. A toe-off in a clipped push-off trough is read
    /// where the trough's flanks meet (`clipped_trough`).
    pub clipped: &'a [bool],
}

#[cfg(feature = "alloc")]
/// [`detect_cycles`] with the swings classified beforehand (`motion`).
pub fn detect_cycles_in(
    series: &ImuSeries,
    motion: SwingInput<'_>,
    settings: &CycleEventSettings,
) -> Result<(Vec<Cycle>, Vec<usize>), CoreError> {
    cycles_with_burst(series, motion, settings).map(|(c, t, _)| (c, t))
}

#[cfg(feature = "alloc")]
/// The cycles, the toe-offs and the impact signal ([`cycles_with_burst`]).
type CyclesWithBurst = (Vec<Cycle>, Vec<usize>, Vec<f64>);

#[cfg(feature = "alloc")]
/// [`detect_cycles_in`] and the impact signal it read ([`burst_signal`],
/// empty for a series too short for cycles): the left landings are read
/// on the same signal, made once (three zero-phase filters over the
/// whole recording).
fn cycles_with_burst<S: ImuSamples + ?Sized>(
    series: &S,
    motion: SwingInput<'_>,
    settings: &CycleEventSettings,
) -> Result<CyclesWithBurst, CoreError> {
    settings.validate()?;
    series.validate_samples()?;
    if motion
        .swings
        .last()
        .is_some_and(|(r, _)| r.end > series.len())
    {
        return Err(CoreError::input(
            "the swings reach past the end of the recording",
        ));
    }
    let fs = series.sample_rate_hz();
    let n = series.len();
    if n < 32 {
        return Ok((Vec::new(), Vec::new(), Vec::new()));
    }
    let rate_x = |k: usize| series.gyr_axis_at(k, 0);
    // The whole-recording signals are made one after another, so that at
    // most two are held at once (issue 21): the toe-off's finer ω_x first
    // (its values are read only around each toe-off: kept as its filter's
    // states, the array that found them freed), then the impact signal
    // (with one axis's filtered signal beside it), then ω_x at 20 Hz.
    // Both low-passes of ω_x filter one odd extension of it when their
    // designs pad alike (the 4th-order designs in use do): read once, its
    // copy kept for the 20 Hz one while the impact signal is made (two
    // arrays at once, as when that one is filtered; issue 21: the rate
    // read and extended twice, ≈ 40 instructions a sample each). The same
    // values filtered the same way: the same bits.
    let fine_design = design(fs, settings.toe_off_low_pass_hz, FilterKind::LowPass)?;
    // Its error, if any, comes where the 20 Hz filter is made, as before.
    let w_design = design(fs, settings.gyro_low_pass_hz, FilterKind::LowPass);
    let (fine, mut w_extension) = match &fine_design {
        Some(sos) => {
            let ext = OddExtension::new(sos, n, rate_x)?;
            let copy = match &w_design {
                Ok(Some(w_sos)) if ext.fits(w_sos) => Some(ext.clone()),
                _ => None,
            };
            let fine = LowPassed::Filtered(FiltfiltStates::from_extension(sos, rate_x, ext)?);
            (fine, copy)
        }
        None => (LowPassed::Raw { n, x: rate_x }, None),
    };
    let burst = burst_signal(series, settings)?;
    let mut w = match (w_design?, w_extension.take()) {
        (Some(sos), Some(ext)) => sosfiltfilt_extended(&sos, ext)?,
        (w_design, _) => filtered_by(w_design, n, rate_x, FilterKind::LowPass)?,
    };
    let peaks = PeakSettings {
        min_height: Some(settings.swing_min_peak_rad_s),
        min_distance_samples: Some(distance_samples(settings.min_stride_s, fs)?),
        min_prominence: Some(settings.swing_min_prominence_rad_s),
    };
    let impact_near = |p: usize| {
        let reach = (REBOUND_REACH_S * fs) as usize;
        let hi = (p + reach + 1).min(burst.len());
        burst[p.saturating_sub(reach)..hi]
            .iter()
            .any(|&b| b >= settings.impact_min_m_s2)
    };
    // The middle of each stance (in time order): a toe-off ends a stance,
    // so it cannot come before the middle of the stance its swing leaves.
    let stance_mids: Vec<usize> = motion
        .swings
        .iter()
        .filter(|(_, kind)| *kind == direction::Swing::Stance)
        .map(|(r, _)| (r.start + r.end) / 2)
        .collect();
    let swings = anchors(motion, &mut w, &peaks, settings, impact_near)?;
    let (cycles, mut toe_offs) =
        landing::cycles(&w, &fine, &burst, &swings, &stance_mids, fs, settings)?;
    // Read no more: gone before the unfiltered rate is made (issue 21).
    drop((w, fine));
    if motion.clipped.len() == n {
        let raw = series.gyr_axis_of(0);
        for i in 0..toe_offs.len() {
            let Some(t) = clipped_trough(&raw, motion.clipped, toe_offs[i]) else {
                continue;
            };
            let ordered =
                (i == 0 || toe_offs[i - 1] < t) && toe_offs.get(i + 1).is_none_or(|&b| t < b);
            if ordered {
                toe_offs[i] = t;
            }
        }
    }
    Ok((cycles, toe_offs, burst))
}

/// D_f in a push-off trough of ω_x (`raw`, unfiltered) that clipped at the
/// gyroscope's full scale around sample `m` (`clipped`, per sample): the
/// filtered minimum falls anywhere on the flat run (the simulator at
/// ±400 °/s: +17 ms late), but the rate's extremum lies where the tangents
/// of the trough's two flanks, just outside the run, meet (the top of a
/// concave peak cut off by the full scale is bounded by its flanks' slopes,
/// as `strides::clipping` bounds the missing rate). `None` when `m` is not
/// in a clipped run at negative ω_x, or the flanks do not fall into and
/// rise out of it.
pub(crate) fn clipped_trough(raw: &[f64], clipped: &[bool], m: usize) -> Option<usize> {
    let n = raw.len().min(clipped.len());
    if m >= n || !clipped[m] || raw[m] >= 0.0 {
        return None;
    }
    // The run's ends are the first free samples either side (a sample
    // next to a clipped one counts as near-clipped).
    let mut lo = m;
    while lo > 0 && clipped[lo - 1] {
        lo -= 1;
    }
    let mut hi = m;
    while hi + 1 < n && clipped[hi + 1] {
        hi += 1;
    }
    if lo == 0 || hi + 1 >= n {
        return None;
    }
    let left = raw[lo] - raw[lo - 1];
    let right = raw[hi + 1] - raw[hi];
    if !(left < 0.0 && right > 0.0) {
        return None;
    }
    // raw[lo] + left (k − lo) = raw[hi] + right (k − hi)
    let k = (raw[hi] - raw[lo] + left * lo as f64 - right * hi as f64) / (left - right);
    Some(libm::round(k.clamp(lo as f64, hi as f64)) as usize)
}

/// A rate peak within this time of an impact burst (at least
/// `impact_min_m_s2`) is the foot's rebound off the ground, not mid-swing,
/// s: the 20 Hz low-pass spreads a contact's rate spike ≈ 1/(2·20 Hz) either
/// side. A high-stepping walk (PyShoe 2017-11-27-11-12-44: the foot lifted
/// ≈ 20 cm for 0.6 m strides) swings with a low dorsiflexion rate and
/// lands with a slap whose rebound is the swing's highest peak.
pub const REBOUND_REACH_S: f64 = 0.025;

#[cfg(feature = "alloc")]
/// The mid-swing peaks, in time order: the positive peaks of ω_x outside
/// the stances and the swings [`direction`] finds backward or in place
/// (found with those ranges' positive lobes flattened, so that none of them
/// takes a real peak's place under the distance rule), at most one per
/// forward swing (one swing is one step; the opening swing before the
/// first stance counts as one unless it spans 1.5 typical strides) — the highest of those with no
/// impact near (`impact_near`, [`REBOUND_REACH_S`]), or the highest when
/// every one has — and in each backward swing its lowest ω_x, when at
/// least `swing_min_peak_rad_s` deep.
fn anchors(
    motion: SwingInput<'_>,
    w: &mut [f64],
    peaks: &PeakSettings,
    settings: &CycleEventSettings,
    impact_near: impl Fn(usize) -> bool,
) -> Result<Vec<Anchor>, CoreError> {
    use direction::Swing;
    let swings = motion.swings;
    let forward = |p: usize| Anchor {
        mid_swing: p,
        backward: false,
    };
    if swings.is_empty() {
        return Ok(find_peaks(w, peaks)?.into_iter().map(forward).collect());
    }
    let mut out: Vec<Anchor> = Vec::new();
    for (r, kind) in swings {
        let span = r.start.min(w.len())..r.end.min(w.len());
        if *kind == Swing::Backward {
            let lowest = span
                .clone()
                .fold(span.start, |m, k| if w[k] < w[m] { k } else { m });
            if span.contains(&lowest) && -w[lowest] >= settings.swing_min_peak_rad_s {
                out.push(Anchor {
                    mid_swing: lowest,
                    backward: true,
                });
            }
        }
    }
    // The peaks are found with the positive lobes of the other ranges
    // flattened in `w` itself, the values overwritten kept and put back
    // after (no copy of the whole signal: issue 21).
    let found = {
        let mut flattened = Flattened::default();
        for (r, kind) in swings {
            if *kind != Swing::Forward {
                flattened.flatten(w, r.start.min(w.len())..r.end.min(w.len()));
            }
        }
        let found = find_peaks(w, peaks);
        flattened.restore(w);
        found?
    };
    let w = &*w;
    // The classified range containing sample k (in time order, disjoint).
    let within = |k: usize| {
        let i = swings.partition_point(|(r, _)| r.end <= k);
        swings.get(i).filter(|(r, _)| r.contains(&k)).map(|_| i)
    };
    // A forward "swing" of 1.5 typical strides or more has lost a stance
    // (one too short or too rotating to be found: a heel-striking sprint on
    // a loose strap, simulator sweep seed 2026086) and holds two steps or
    // more: each of its peaks is one, as between classified swings (the
    // readout's own gap bound, `readout::whole_swing`). The typical stride:
    // the median start-to-start of consecutive forward swings (one a
    // stride; the list holds the stances too).
    let typical = {
        let starts: Vec<usize> = swings
            .iter()
            .filter(|(_, kind)| *kind == Swing::Forward)
            .map(|(r, _)| r.start)
            .collect();
        let mut d: Vec<u64> = starts.windows(2).map(|p| (p[1] - p[0]) as u64).collect();
        d.sort_unstable();
        d.get(d.len() / 2).copied()
    };
    let lost_stance = |i: usize| {
        typical.is_some_and(|t| !crate::strides::readout::whole_swing(swings[i].0.len() as u64, t))
    };
    // The recording's opening swing, before its first stance (a recording
    // that starts in motion, or the first step from standing with no rest
    // at the start): no stance before it to integrate from, so it is not
    // classified, but it is one swing as well, its landing the first
    // stance's, unless it is too long for one ([`lost_stance`]'s bound). A
    // fore-foot landing's heel drop rotates the foot toward dorsiflexion
    // right after the forefoot's impact, faster than a first half swing
    // from standing (simulator sweep, fore-foot runs with no rest: 6.1 vs
    // 3.4 rad/s at 5.5 m/s, seed 2026064): one peak, the rebound rule's.
    let opening = swings.first().map_or(0, |(r, _)| r.start.min(w.len()));
    let opening_is_swing = opening > 0
        && typical.is_some_and(|t| crate::strides::readout::whole_swing(opening as u64, t));
    // Per forward swing (the opening swing last): its best peak and whether
    // an impact is near it.
    let mut best: Vec<Option<(usize, bool)>> = alloc::vec![None; swings.len() + 1];
    let mut keep_best = |i: usize, p: usize| {
        let rebound = impact_near(p);
        // Clear of impacts beats near one; then the higher.
        let better = best[i].is_none_or(|(b, b_rebound)| {
            (b_rebound && !rebound) || (b_rebound == rebound && w[p] > w[b])
        });
        if better {
            best[i] = Some((p, rebound));
        }
    };
    for p in found {
        if p < opening && opening_is_swing {
            keep_best(swings.len(), p);
            continue;
        }
        match within(p) {
            Some(i) if swings[i].1 == Swing::Forward && lost_stance(i) => out.push(forward(p)),
            Some(i) if swings[i].1 == Swing::Forward => keep_best(i, p),
            Some(_) => {}
            None => out.push(forward(p)),
        }
    }
    // A swing whose every peak is a rebound: its mid-swing is the highest
    // local maximum clear of impacts, if one reaches `swing_min_peak_rad_s`
    // (a low dorsiflexion rate has too little prominence to be a peak).
    for (i, b) in best.iter_mut().enumerate() {
        let Some((p, true)) = *b else { continue };
        let r = swings.get(i).map_or(0..opening, |(r, _)| r.clone());
        let clear = (r.start.max(1)..r.end.min(w.len().saturating_sub(1)))
            .filter(|&k| w[k - 1] < w[k] && w[k] >= w[k + 1])
            .filter(|&k| w[k] >= settings.swing_min_peak_rad_s && !impact_near(k))
            .fold(None, |m: Option<usize>, k| match m {
                Some(m) if w[m] >= w[k] => Some(m),
                _ => Some(k),
            });
        *b = Some((clear.unwrap_or(p), clear.is_none()));
    }
    out.extend(best.into_iter().flatten().map(|(p, _)| forward(p)));
    out.sort_by_key(|a| a.mid_swing);
    Ok(out)
}

#[cfg(feature = "alloc")]
/// The samples of a signal set to `min(x, 0)` in place ([`anchors`]), the
/// values they had kept as runs of consecutive samples, to put back.
#[derive(Default)]
struct Flattened {
    /// `(start, end)` of each run of overwritten samples, in order.
    runs: Vec<(usize, usize)>,
    /// Their values before, run after run.
    values: Vec<f64>,
}

#[cfg(feature = "alloc")]
impl Flattened {
    /// Sets `w[span]` to `min(x, 0)`, keeping every value that changes.
    fn flatten(&mut self, w: &mut [f64], span: core::ops::Range<usize>) {
        for k in span {
            let (x, flat) = (w[k], w[k].min(0.0));
            if x.to_bits() == flat.to_bits() {
                continue;
            }
            match self.runs.last_mut() {
                Some(run) if run.1 == k => run.1 += 1,
                _ => self.runs.push((k, k + 1)),
            }
            self.values.push(x);
            w[k] = flat;
        }
    }

    /// Puts the kept values back (last first, so a sample flattened twice
    /// gets its first value).
    fn restore(self, w: &mut [f64]) {
        let mut values = self.values.iter().rev();
        for &(a, b) in self.runs.iter().rev() {
            for (x, v) in w[a..b].iter_mut().rev().zip(values.by_ref()) {
                *x = *v;
            }
        }
    }
}

#[cfg(feature = "alloc")]
/// D_o, D_f and I_o from the gait cycles of a calibrated series (swings
/// classified on the series itself, as [`detect_cycles`]).
pub fn detect_cycle_events<S: ImuSamples + ?Sized>(
    series: &S,
    settings: &CycleEventSettings,
) -> Result<GaitEvents, CoreError> {
    let swings = direction::classify_swings(series, settings)?;
    let motion = SwingInput {
        swings: &swings,
        clipped: &[],
    };
    let (cycles, toe_offs, burst) = cycles_with_burst(series, motion, settings)?;
    Ok(cycle_events(cycles, toe_offs, &burst, settings))
}

#[cfg(feature = "alloc")]
/// [`detect_cycle_events`] with the swings classified on `motion`
/// ([`detect_cycles_in`]).
pub fn detect_cycle_events_in<S: ImuSamples + ?Sized>(
    series: &S,
    motion: SwingInput<'_>,
    settings: &CycleEventSettings,
) -> Result<GaitEvents, CoreError> {
    let (cycles, toe_offs, burst) = cycles_with_burst(series, motion, settings)?;
    Ok(cycle_events(cycles, toe_offs, &burst, settings))
}

#[cfg(feature = "alloc")]
/// The events of the cycles found, the left landings added (read on the
/// cycles' own impact signal `burst`).
fn cycle_events(
    cycles: Vec<Cycle>,
    toe_offs: Vec<usize>,
    burst: &[f64],
    settings: &CycleEventSettings,
) -> GaitEvents {
    let mut events = GaitEvents {
        right_initial_contact: cycles.iter().map(|c| c.initial_contact).collect(),
        right_toe_off: toe_offs,
        left_initial_contact: Vec::new(),
    };
    if events.right_initial_contact.len() >= 2 {
        events.left_initial_contact =
            left_landings(burst, &events.right_initial_contact, settings);
    }
    events
}

/// The mid-cycle prior of the left landing at cycle phase `phase` (0 at
/// the right landing, 1 at the next): the window's bound as a Gaussian of
/// σ = half the half-width, so the window is ±2σ. Of two bursts, the one
/// nearer mid-cycle needs less strength to win: the sensor foot's own
/// heel-off and push-off (≈ 0.4–0.6 of a walking cycle) make bursts in the
/// window too (measured on gaitmap's two sensors, the only real left
/// landings here: 44.5 → 35.9 ms RMSE pooled; the simulator's clean bursts
/// are unchanged).
pub(crate) fn mid_cycle_weight<T: Real>(phase: T, half_width: T) -> T {
    let z = (phase - T::of(0.5)) / (T::of(0.5) * half_width);
    (T::of(-0.5) * z * z).exp()
}

/// The first index of the largest `score` in `[lo, hi)` (`lo` if the span
/// is empty), each score computed once; generic like [`uphill`].
pub(crate) fn first_max<T: PartialOrd>(score: impl Fn(u64) -> T, lo: u64, hi: u64) -> u64 {
    let mut best = (lo, score(lo));
    for k in lo + 1..hi {
        let sk = score(k);
        if sk > best.1 {
            best = (k, sk);
        }
    }
    best.0
}

/// The top of the burst that contains `k`: uphill from `k` within
/// `[lo, hi)` (a plateau's first sample). `value(k)` reads the signal;
/// generic so the stream's `f32` history uses it too.
pub(crate) fn uphill<T: PartialOrd>(value: impl Fn(u64) -> T, mut k: u64, lo: u64, hi: u64) -> u64 {
    loop {
        if k + 1 < hi && value(k + 1) > value(k) {
            k += 1;
        } else if k > lo && value(k - 1) > value(k) {
            k -= 1;
        } else {
            return k;
        }
    }
}

/// I_o in the right stride `[a, b)`: the onset of the strongest burst
/// within ±`half_width` (of the stride) of mid-cycle, its strength weighed
/// by [`mid_cycle_weight`]; the onset is where the burst first rises
/// above `fraction` of its own top, no earlier than twice the half-width
/// before mid-cycle. `(onset, top)`, or `None` when the window is empty.
/// Both drivers' rule ([`Signal`]).
pub(crate) fn left_onset<S: Signal + ?Sized>(
    burst: &S,
    a: u64,
    b: u64,
    half_width: f64,
    fraction: f64,
) -> Option<(u64, u64)> {
    let t = (b - a) as f64;
    let lo = a + ((0.5 - half_width) * t) as u64;
    let hi = (a + ((0.5 + half_width) * t) as u64)
        .min(b)
        .min(burst.end());
    if hi <= lo {
        return None;
    }
    let of = S::Value::of;
    let (h, tf) = (of(half_width), S::Value::of_count(b - a));
    let score = |k: u64| burst.at(k) * mid_cycle_weight(S::Value::of_count(k - a) / tf, h);
    let chosen = first_max(score, lo, hi);
    // The weight only chooses the burst: its onset is read from the
    // burst's own top, which the weight would move onto the flank
    // nearer mid-cycle (a lower floor, an earlier onset).
    let peak = uphill(|k| burst.at(k), chosen, lo, hi);
    let floor = of(fraction) * burst.at(peak);
    let earliest = a + ((0.5 - 2.0 * half_width) * t) as u64;
    let mut k = peak;
    while k > earliest && burst.at(k - 1) >= floor {
        k -= 1;
    }
    Some((k, peak))
}

#[cfg(feature = "alloc")]
/// I_o: in each right cycle, the onset of the strongest high-frequency
/// acceleration burst within the mid-cycle window, its strength weighed
/// by [`mid_cycle_weight`]. After the last right
/// landing the left foot still lands once more (the step that ends the
/// walk): that window is placed as if the last stride repeated, and its
/// burst is a landing only if it reaches half the median peak of the
/// recording's other left landings (a foot standing still makes no burst).
fn left_landings(burst: &[f64], landings: &[usize], s: &CycleEventSettings) -> Vec<usize> {
    let mut out = Vec::with_capacity(landings.len());
    let mut peaks: Vec<f64> = Vec::with_capacity(landings.len());
    let mut pairs: Vec<(usize, usize)> = landings.windows(2).map(|w| (w[0], w[1])).collect();
    let n_real = pairs.len();
    if let Some(&(a, b)) = pairs.last() {
        // Only if its whole window lies inside the recording.
        let next = b + (b - a);
        if b + ((0.5 + s.left_window_half_width) * (b - a) as f64) as usize <= burst.len() {
            pairs.push((b, next));
        }
    }
    for (i, &(a, b)) in pairs.iter().enumerate() {
        let h = s.left_window_half_width;
        let Some((k, peak)) = left_onset(burst, a as u64, b as u64, h, s.left_onset_fraction)
        else {
            continue;
        };
        let (k, peak) = (k as usize, peak as usize);
        if i >= n_real {
            peaks.sort_by(f64::total_cmp);
            let median = peaks.get(peaks.len() / 2).copied().unwrap_or(f64::INFINITY);
            if burst[peak] < 0.5 * median {
                break;
            }
        }
        if burst[peak] > 0.0 {
            out.push(k);
            peaks.push(burst[peak]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A burst signal of one 1000-sample cycle with rectangular bursts
    /// `(phase, height)` 10 samples wide.
    fn bursts(list: &[(f64, f64)]) -> Vec<f64> {
        let mut b = alloc::vec![0.0; 2000];
        for &(phase, height) in list {
            let k = (phase * 1000.0) as usize;
            b[k..k + 10].iter_mut().for_each(|x| *x = height);
        }
        b
    }

    /// ω_x of one forward swing over samples 100..400 at 200 Hz: a low
    /// mid-swing hump (1.5 rad/s at 250) and a tall narrow spike (6 rad/s
    /// at 380, the slap's rebound), plus a normal swing's peak elsewhere.
    fn rebound_swing() -> Vec<f64> {
        (0..500)
            .map(|k| {
                let k = k as f64;
                let hump = 1.5 * libm::exp(-0.5 * ((k - 250.0) / 30.0) * ((k - 250.0) / 30.0));
                let spike = 6.0 * libm::exp(-0.5 * ((k - 380.0) / 4.0) * ((k - 380.0) / 4.0));
                hump + spike
            })
            .collect()
    }

    #[test]
    fn a_swing_peak_on_an_impact_gives_way_to_the_highest_maximum_clear_of_impacts() {
        use direction::Swing;
        let s = CycleEventSettings::default();
        let w = rebound_swing();
        let swings = [(100..400, Swing::Forward)];
        let peaks = PeakSettings {
            min_height: Some(s.swing_min_peak_rad_s),
            min_distance_samples: Some(90),
            min_prominence: Some(s.swing_min_prominence_rad_s),
        };
        let motion = || SwingInput {
            swings: &swings,
            clipped: &[],
        };
        // An impact at 375–385: the spike is a rebound, the hump the swing.
        let at_impact = |k: usize| (375..=385).any(|i: usize| i.abs_diff(k) <= 5);
        let a = anchors(motion(), &mut w.clone(), &peaks, &s, at_impact).unwrap();
        assert_eq!(a.iter().map(|a| a.mid_swing).collect::<Vec<_>>(), [250]);
        // No impact anywhere: the highest peak, as before.
        let a = anchors(motion(), &mut w.clone(), &peaks, &s, |_| false).unwrap();
        assert_eq!(a.iter().map(|a| a.mid_swing).collect::<Vec<_>>(), [380]);
        // Impacts everywhere: nothing is clear, the highest peak stays.
        let a = anchors(motion(), &mut w.clone(), &peaks, &s, |_| true).unwrap();
        assert_eq!(a.iter().map(|a| a.mid_swing).collect::<Vec<_>>(), [380]);
        // A hump under swing_min_peak_rad_s is no mid-swing either.
        let low: Vec<f64> = w
            .iter()
            .enumerate()
            .map(|(k, &x)| if (200..300).contains(&k) { 0.5 * x } else { x })
            .collect();
        let a = anchors(motion(), &mut low.clone(), &peaks, &s, at_impact).unwrap();
        assert_eq!(a.iter().map(|a| a.mid_swing).collect::<Vec<_>>(), [380]);
    }

    #[test]
    fn the_opening_swing_before_the_first_stance_is_one_step() {
        use direction::Swing;
        let s = CycleEventSettings::default();
        let gauss = |k: usize, at: f64, width: f64| {
            let z = (k as f64 - at) / width;
            libm::exp(-0.5 * z * z)
        };
        // The rebound swing (hump at 250, spike at 380) opens the recording
        // before its first stance (from `shift` + 400); two classified
        // forward swings follow, 400 samples apart (the typical stride),
        // peaking at 650 and 1050 (all `shift` later).
        let opening = rebound_swing();
        let signal = |shift: usize| -> Vec<f64> {
            (0..1300 + shift)
                .map(|k| {
                    let j = k.wrapping_sub(shift);
                    let rest = 4.0 * gauss(j, 650.0, 30.0) + 4.0 * gauss(j, 1050.0, 30.0);
                    let early = if k < shift { 4.0 * gauss(k, 100.0, 20.0) } else { 0.0 };
                    opening.get(j).copied().unwrap_or(0.0) + rest + early
                })
                .collect()
        };
        let layout = |shift: usize| -> Vec<(core::ops::Range<usize>, Swing)> {
            [
                (400..500, Swing::Stance),
                (500..800, Swing::Forward),
                (800..900, Swing::Stance),
                (900..1200, Swing::Forward),
                (1200..1300, Swing::Stance),
            ]
            .into_iter()
            .map(|(r, kind)| (r.start + shift..r.end + shift, kind))
            .collect()
        };
        let peaks = PeakSettings {
            min_height: Some(s.swing_min_peak_rad_s),
            min_distance_samples: Some(90),
            min_prominence: Some(s.swing_min_prominence_rad_s),
        };
        let mids = |shift: usize, impact_near: &dyn Fn(usize) -> bool| -> Vec<usize> {
            let swings = layout(shift);
            let motion = SwingInput {
                swings: &swings,
                clipped: &[],
            };
            anchors(motion, &mut signal(shift), &peaks, &s, impact_near)
                .unwrap()
                .iter()
                .map(|a| a.mid_swing)
                .collect()
        };
        let at_impact = |k: usize| (375..=385).any(|i: usize| i.abs_diff(k) <= 5);
        // One peak in the opening swing: the hump, the spike being a
        // rebound (before this rule, both were mid-swings) …
        assert_eq!(mids(0, &at_impact), [250, 650, 1050]);
        // … or with no impact near either the highest, as in any forward
        // swing.
        assert_eq!(mids(0, &|_| false), [380, 650, 1050]);
        // An opening of 1.5 typical strides or more (600 samples here) has
        // lost a stance: every peak `find_peaks` keeps in it is a step (the
        // low hump, under `swing_min_prominence_rad_s`, is none), the
        // rebound included, as before this rule.
        let late = |k: usize| at_impact(k.wrapping_sub(200));
        assert_eq!(mids(200, &late), [100, 580, 850, 1250]);
    }

    #[test]
    fn a_clipped_trough_is_read_where_its_flanks_meet() {
        // A V-shaped trough, falling 1 per sample to its bottom at 20.4 and
        // rising 2 per sample after it, clipped at −5.
        let bottom = 20.4;
        let raw: Vec<f64> = (0..40)
            .map(|k| {
                let k = k as f64;
                let v = if k < bottom {
                    -(k - 10.0)
                } else {
                    -(bottom - 10.0) + 2.0 * (k - bottom)
                };
                v.clamp(-5.0, 0.0)
            })
            .collect();
        let clipped: Vec<bool> = (0..40)
            .map(|k: usize| (k.saturating_sub(1)..=(k + 1).min(39)).any(|j| raw[j] <= -5.0))
            .collect();
        // The filtered minimum anywhere on the run reads the bottom.
        for m in 15..=22 {
            assert_eq!(clipped_trough(&raw, &clipped, m), Some(20), "from {m}");
        }
        // Not clipped there, or no clipping: none.
        assert_eq!(clipped_trough(&raw, &clipped, 5), None);
        assert_eq!(clipped_trough(&raw, &[], 18), None);
    }

    #[test]
    fn a_lone_burst_off_mid_cycle_is_the_left_landing() {
        let s = CycleEventSettings::default();
        let b = bursts(&[(0.42, 1.0)]);
        assert_eq!(left_landings(&b, &[0, 1000], &s), alloc::vec![420]);
    }

    #[test]
    fn of_two_bursts_the_prior_prefers_the_one_near_mid_cycle_unless_clearly_weaker() {
        let s = CycleEventSettings::default();
        // Weights (σ = 5 % of the stride): 0.45 → 0.61, its last sample
        // 0.459 → 0.71; 0.50 → 1.
        let b = bursts(&[(0.45, 1.0), (0.50, 0.5)]);
        assert_eq!(left_landings(&b, &[0, 1000], &s), alloc::vec![450]);
        let b = bursts(&[(0.45, 1.0), (0.50, 0.8)]);
        assert_eq!(left_landings(&b, &[0, 1000], &s), alloc::vec![500]);
        assert!((mid_cycle_weight(0.45, 0.1) - libm::exp(-0.5)).abs() < 1e-12);
        assert!((mid_cycle_weight(0.45f32, 0.1) - libm::expf(-0.5)).abs() < 1e-6);
    }

    #[test]
    fn the_onset_is_read_from_the_chosen_bursts_own_top() {
        // A burst rising from 400 to its top at 440, then sagging to 0.9
        // at 470: the weight picks its flank near 470, the onset (half of
        // the top, 1.0) is still where the rise crosses 0.5, at 420 (not at
        // 418, half of the flank's 0.9).
        let s = CycleEventSettings::default();
        let mut b = alloc::vec![0.0; 2000];
        for (k, x) in b.iter_mut().enumerate().take(471).skip(400) {
            *x = if k <= 440 {
                (k - 400) as f64 / 40.0
            } else {
                1.0 - 0.1 * (k - 440) as f64 / 30.0
            };
        }
        assert_eq!(left_landings(&b, &[0, 1000], &s), alloc::vec![420]);
    }
}
