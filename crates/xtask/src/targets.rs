//! The targets of issue 4 ("centimetre strides and millisecond events"),
//! measured for one method and stated met / missed.
//!
//! Inputs: the method's evaluations with strides landing to landing (the
//! simulator truth's strides, gaitmap's exact events) and with strides
//! mid-stance to mid-stance (`--stride-boundary mid-stance`, like the
//! PyShoe and gaitmap references), the stride-detection rule per trial
//! ([`stride_rule`]) and the strides found in the non-gait recordings.

use std::fmt::Write;

use crate::lever::LeverAlignment;
use siana_lab::eval::analysis::AnalysisJson;
use siana_lab::eval::fmt::{fixed, percent};
use siana_lab::eval::pool::{pool, Dataset, PooledGroup, TrialEvaluation};
use siana_lab::eval::reference::Reference;
use siana_lab::eval::stats::{mean_bias, rmse, PairedValue};
use siana_lab::eval::{Event, Metric};

/// The stride-detection rule on one trial: of the reference strides
/// (mid-stance to mid-stance), how many hold exactly one detected right
/// landing and exactly one detected right toe-off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StrideRule {
    pub reference_strides: usize,
    pub satisfied: usize,
}

/// Counts [`StrideRule`] for one analysis against its reference. A
/// reference stride is `[start_s, end_s)`, so an event on a shared
/// boundary counts once.
pub fn stride_rule(analysis: &AnalysisJson, reference: &Reference) -> StrideRule {
    stride_rule_where(analysis, reference, |_| true)
}

/// [`stride_rule`] on the reference strides `keep` accepts (by index).
pub fn stride_rule_where(
    analysis: &AnalysisJson,
    reference: &Reference,
    keep: impl Fn(usize) -> bool,
) -> StrideRule {
    let inside = |times: &[f64], a: f64, b: f64| times.iter().filter(|&&t| a <= t && t < b).count();
    let mut rule = StrideRule::default();
    for (i, s) in reference.strides.iter().enumerate() {
        if !keep(i) {
            continue;
        }
        let (a, b) = (s.record.start_s, s.record.end_s);
        rule.reference_strides += 1;
        if inside(&analysis.events.right_initial_contact_s, a, b) == 1
            && inside(&analysis.events.right_toe_off_s, a, b) == 1
        {
            rule.satisfied += 1;
        }
    }
    rule
}

/// The `metric` pairs of the matched strides whose reference stride
/// `keep` accepts (by its index in the reference).
pub fn pairs_where(
    evaluation: &siana_lab::eval::Evaluation,
    analysis: &AnalysisJson,
    reference: &Reference,
    metric: Metric,
    keep: impl Fn(usize) -> bool,
) -> Vec<PairedValue> {
    let r = &reference.strides;
    pairs_against(evaluation, analysis, metric, |i| {
        keep(i).then(|| metric.of(&r.get(i)?.record)).flatten()
    })
}

/// The `metric` of each matched stride against a reference value computed
/// apart (by reference stride index; `None` leaves the pair out), e.g. a
/// height from the VICON track moved to the accelerometer ([`crate::lever`]).
pub fn pairs_against(
    evaluation: &siana_lab::eval::Evaluation,
    analysis: &AnalysisJson,
    metric: Metric,
    reference_value: impl Fn(usize) -> Option<f64>,
) -> Vec<PairedValue> {
    evaluation
        .strides
        .pairs
        .iter()
        .filter_map(|p| {
            Some(PairedValue {
                detected: metric.of(analysis.strides.get(p.detected_index)?)?,
                reference: reference_value(p.reference_index)?,
            })
        })
        .collect()
}

/// Mean-speed pairs of the matched strides whose reference stride shares
/// both ends with its neighbours (the previous stride ends where it
/// starts, the next starts where it ends). PyShoe's reference splits a
/// stance's still period in two when VICON sees the foot move above
/// 0.35 m/s inside it (≈ 15 % of consecutive strides): such a stride's
/// end is not its stance's centre, and its time is not comparable.
pub fn unsplit_mean_speed_pairs(
    evaluation: &siana_lab::eval::Evaluation,
    analysis: &AnalysisJson,
    reference: &Reference,
) -> Vec<PairedValue> {
    const SAME_S: f64 = 1e-3;
    let r = &reference.strides;
    let unsplit = |i: usize| {
        i > 0
            && i + 1 < r.len()
            && (r[i - 1].record.end_s - r[i].record.start_s).abs() < SAME_S
            && (r[i + 1].record.start_s - r[i].record.end_s).abs() < SAME_S
    };
    pairs_where(
        evaluation,
        analysis,
        reference,
        Metric::MeanSpeedMS,
        unsplit,
    )
}

/// Shortest frozen VICON stretch counted as a hold, s (first to last of
/// 11 identical rows at 200 Hz).
pub const HOLD_MIN_S: f64 = 0.05;
/// Mean IMU angular rate above which a frozen VICON position cannot be a
/// still foot, rad/s: a point 5 cm from the rotation axis then moves
/// ≥ 5 mm in those 50 ms, 500× the track's 10 µm resolution.
pub const HOLD_MIN_RATE_RAD_S: f64 = 2.0;

/// VICON holds: stretches `[t_a, t_b]` of at least [`HOLD_MIN_S`] where the
/// position repeats exactly (a dropped marker, the track held) while the
/// IMU turns faster than [`HOLD_MIN_RATE_RAD_S`] on average. `rate_at(t)`
/// gives the IMU's |ω| at time `t`. The PyShoe reference's still rule
/// (speed < 0.35 m/s for ≥ 30 ms) reads such a hold as a stance.
pub fn vicon_holds(
    times_s: &[f64],
    positions_m: &[[f64; 3]],
    rate_at: impl Fn(f64) -> Option<f64>,
) -> Vec<(f64, f64)> {
    let n = times_s.len().min(positions_m.len());
    let mut holds = Vec::new();
    let mut k = 1;
    while k < n {
        if positions_m[k] != positions_m[k - 1] {
            k += 1;
            continue;
        }
        let start = k - 1;
        while k < n && positions_m[k] == positions_m[start] {
            k += 1;
        }
        let (a, b) = (times_s[start], times_s[k - 1]);
        // Rows are timed to 10 µs in the CSV: allow for the rounding.
        if b - a >= HOLD_MIN_S - 1e-6 {
            let rates: Vec<f64> = times_s[start..k]
                .iter()
                .filter_map(|&t| rate_at(t))
                .collect();
            let mean = rates.iter().sum::<f64>() / rates.len().max(1) as f64;
            if !rates.is_empty() && mean > HOLD_MIN_RATE_RAD_S {
                holds.push((a, b));
            }
        }
    }
    holds
}

/// Per hold: the larger of the track's one-row jumps into and out of it,
/// m (a marker lost and found again jumps; a foot moves ≤ 5 cm per 5 ms
/// row even at 10 m/s).
pub fn hold_edge_jumps(
    times_s: &[f64],
    positions_m: &[[f64; 3]],
    holds: &[(f64, f64)],
) -> Vec<f64> {
    let n = times_s.len().min(positions_m.len());
    let jump = |i: usize, j: usize| -> f64 {
        (0..3)
            .map(|k| positions_m[j][k] - positions_m[i][k])
            .map(|d| d * d)
            .sum::<f64>()
            .sqrt()
    };
    holds
        .iter()
        .map(|&(a, b)| {
            let first = times_s[..n].partition_point(|&t| t < a);
            let last = times_s[..n].partition_point(|&t| t <= b);
            let into = if first > 0 && first < n {
                jump(first - 1, first)
            } else {
                0.0
            };
            let out = if last > 0 && last < n {
                jump(last - 1, last)
            } else {
                0.0
            };
            into.max(out)
        })
        .collect()
}

/// The track's horizontal mean speed over `[start_s, end_s]`: its
/// horizontal displacement between the two instants (linear interpolation
/// between rows) over the time, m/s. `None` for an empty interval, an
/// instant outside the track, or a non-finite position.
pub fn track_mean_speed(
    times_s: &[f64],
    positions_m: &[[f64; 3]],
    start_s: f64,
    end_s: f64,
) -> Option<f64> {
    let n = times_s.len().min(positions_m.len());
    let at = |t: f64| -> Option<[f64; 2]> {
        if !(times_s[0] <= t && t <= times_s[n - 1]) {
            return None;
        }
        let k = times_s[..n].partition_point(|&x| x <= t);
        let (i, j) = (k.checked_sub(1)?, k.min(n - 1));
        let span = times_s[j] - times_s[i];
        let w = if span > 0.0 {
            (t - times_s[i]) / span
        } else {
            0.0
        };
        let p =
            |axis: usize| positions_m[i][axis] + w * (positions_m[j][axis] - positions_m[i][axis]);
        let xy = [p(0), p(1)];
        xy.iter().all(|v| v.is_finite()).then_some(xy)
    };
    if n == 0 || end_s.partial_cmp(&start_s) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let (a, b) = (at(start_s)?, at(end_s)?);
    Some((b[0] - a[0]).hypot(b[1] - a[1]) / (end_s - start_s))
}

/// Per matched stride whose reference stride `keep` accepts (by index):
/// the analysis's reported mean speed, its own `L/T` over its own
/// `[start_s, end_s]`, against `truth(start_s, end_s)`, the reference's
/// mean speed over that same interval (`None` leaves the pair out). Both
/// sides then time the same stretch, so the pair measures the speed, not
/// where each side cuts a stance.
pub fn same_interval_speed_pairs(
    evaluation: &siana_lab::eval::Evaluation,
    analysis: &AnalysisJson,
    keep: impl Fn(usize) -> bool,
    truth: impl Fn(f64, f64) -> Option<f64>,
) -> Vec<PairedValue> {
    evaluation
        .strides
        .pairs
        .iter()
        .filter(|p| keep(p.reference_index))
        .filter_map(|p| {
            let s = analysis.strides.get(p.detected_index)?;
            Some(PairedValue {
                detected: s.mean_speed_m_s?,
                reference: truth(s.start_s, s.end_s)?,
            })
        })
        .collect()
}

/// Per reference stride: whether a hold ([`vicon_holds`]) overlaps it.
pub fn strides_with_holds(reference: &Reference, holds: &[(f64, f64)]) -> Vec<bool> {
    reference
        .strides
        .iter()
        .map(|s| {
            holds
                .iter()
                .any(|&(a, b)| a < s.record.end_s && b >= s.record.start_s)
        })
        .collect()
}

/// Strides found in a recording with no gait reference (crawling,
/// shuffling, broken tracks).
#[derive(Debug, Clone, PartialEq)]
pub struct NonGaitTrial {
    pub trial: String,
    pub strides: usize,
    /// Of those, the strides the PyShoe reference's own rule would keep
    /// (at least [`REFERENCE_MIN_LENGTH_M`], at most
    /// [`REFERENCE_MAX_TIME_S`] mid-stance to mid-stance, as the reference
    /// times them: pass a mid-stance analysis): stride-like motion, walking
    /// with a broken track, rather than turning on the spot or stopping.
    pub stride_like: usize,
    pub duration_s: f64,
}

/// The PyShoe reference leaves out strides shorter than this, m (turning
/// on the spot; data README).
pub const REFERENCE_MIN_LENGTH_M: f64 = 0.3;
/// … and longer than this, s (stopping).
pub const REFERENCE_MAX_TIME_S: f64 = 2.5;

impl NonGaitTrial {
    /// The trial's strides and how many of them are stride-like.
    pub fn of(trial: &str, analysis: &AnalysisJson) -> NonGaitTrial {
        let stride_like = analysis
            .strides
            .iter()
            .filter(|s| {
                s.stride_length_m
                    .is_some_and(|l| l >= REFERENCE_MIN_LENGTH_M)
                    && s.end_s - s.start_s <= REFERENCE_MAX_TIME_S
            })
            .count();
        NonGaitTrial {
            trial: trial.to_string(),
            strides: analysis.strides.len(),
            stride_like,
            duration_s: analysis.duration_s().unwrap_or(0.0),
        }
    }
}

/// Everything the targets are read from (module doc).
#[derive(Debug, Clone, Default)]
pub struct TargetInputs {
    /// The method whose targets these are.
    pub method: String,
    /// Evaluations of every method, strides landing to landing.
    pub initial_contact: Vec<TrialEvaluation>,
    /// The method's evaluations on the real data, strides mid-stance to mid-stance.
    pub mid_stance: Vec<TrialEvaluation>,
    /// The same on the real data decimated to half its sample rate
    /// ([`crate::rate::half_rate`]; diagnostic rows).
    pub half_rate: Vec<TrialEvaluation>,
    /// The stride-detection rule per real trial.
    pub rules: Vec<StrideRule>,
    pub non_gait: Vec<NonGaitTrial>,
    /// [`unsplit_mean_speed_pairs`] per PyShoe dataset (a diagnostic row).
    pub unsplit_speed: Vec<(Dataset, PairedValue)>,
    /// Per PyShoe reference stride without a VICON hold: the trajectory's
    /// mean speed over the reference's own instants against the
    /// reference's (diagnostic, [`crate::lever::speed_checks`]).
    pub window_speed: Vec<(Dataset, PairedValue)>,
    /// The same strides: the track's mean speed cut at its slowest instants
    /// instead of the still centres, against the reference's (diagnostic:
    /// the reference against itself).
    pub recut_speed: Vec<(Dataset, PairedValue)>,
    /// Stride-length pairs of the PyShoe reference strides without a VICON
    /// hold ([`vicon_holds`]), per dataset (the targets; the pooled
    /// evaluations give every stride, a diagnostic row).
    pub unheld_length: Vec<(Dataset, PairedValue)>,
    /// The stride rule on the reference strides without a hold (all of a
    /// trial's when it has no VICON track), per real trial (the target).
    pub rules_unheld: Vec<StrideRule>,
    /// Per matched PyShoe stride without a VICON hold in its reference
    /// stride or at either of its own ends: the reported mean speed against the
    /// VICON track's over the same interval ([`same_interval_speed_pairs`],
    /// [`track_mean_speed`]; the target).
    pub same_interval_speed: Vec<(Dataset, PairedValue)>,
    /// Per VICON hold of every PyShoe trial: its edge jump, m
    /// ([`hold_edge_jumps`]).
    pub hold_jumps_m: Vec<f64>,
    /// Max-foot-height pairs against the PyShoe track moved to the
    /// accelerometer ([`crate::lever`]), reference strides without a VICON
    /// hold, per dataset.
    pub aligned_height: Vec<(Dataset, PairedValue)>,
    /// Stride-length pairs against the CSV's length plus the change of
    /// moving the track to the accelerometer ([`crate::lever::length_changes`]).
    pub aligned_length: Vec<(Dataset, PairedValue)>,
    /// The lever-arm fit of each PyShoe trial with a track (on all its
    /// strides; the heights use the held-out halves).
    pub alignments: Vec<(Dataset, LeverAlignment)>,
    /// PyShoe trials whose track could not be aligned, with why.
    pub alignment_skipped: Vec<String>,
    /// The cross-validation folds and the clipping test ([`crate::folds`]).
    pub folds: crate::folds::FoldInputs,
}

/// One target row.
struct Row {
    target: String,
    data: String,
    measured: String,
    goal: String,
    met: Option<bool>,
}

fn pairs_of(g: &PooledGroup, metric: Metric) -> &[PairedValue] {
    g.metrics
        .iter()
        .find(|m| m.metric == metric)
        .map_or(&[][..], |m| &m.pairs[..])
}

fn event_pairs(g: &PooledGroup, event: Event) -> &[PairedValue] {
    g.events
        .iter()
        .find(|e| e.event == event)
        .map_or(&[][..], |e| &e.pairs[..])
}

fn of_dataset(pairs: &[(Dataset, PairedValue)], dataset: Dataset) -> Vec<PairedValue> {
    pairs
        .iter()
        .filter(|(d, _)| *d == dataset)
        .map(|(_, p)| *p)
        .collect()
}

fn cm(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{} cm", fixed(100.0 * v, 1)))
}

fn ms(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{} ms", fixed(1000.0 * v, 1)))
}

fn at_most(v: Option<f64>, goal: f64) -> Option<bool> {
    v.map(|v| v.abs() <= goal)
}

/// The paragraph on the PyShoe lever-arm fits: what the height target is
/// measured against, and the spread of the fitted arms and lags.
fn write_alignments(s: &mut String, alignments: &[(Dataset, LeverAlignment)], skipped: &[String]) {
    if !skipped.is_empty() {
        let _ = writeln!(
            s,
            "Not aligned (left out of the max-foot-height target): {}.\n",
            skipped.join("; ")
        );
    }
    if alignments.is_empty() {
        return;
    }
    let stat = |f: &dyn Fn(&LeverAlignment) -> f64| {
        let v: Vec<f64> = alignments.iter().map(|(_, a)| f(a)).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        (mean, lo, hi)
    };
    let cm3 = |(m, l, h): (f64, f64, f64)| {
        format!(
            "{} cm ({} … {})",
            fixed(100.0 * m, 1),
            fixed(100.0 * l, 1),
            fixed(100.0 * h, 1)
        )
    };
    let (lag, lag_lo, lag_hi) = stat(&|a| a.lag_s);
    let _ = writeln!(
        s,
        "The PyShoe track follows the origin of a marker body on the shoe, not the accelerometer. Rigid-body kinematics give the offset between them from the recording itself, without the analysis's trajectory: the vertical acceleration of the track minus the accelerometer's is `uᵀ([α]× + [ω]×²) r` (tilt `u`, angular rate `ω`, its derivative `α`), linear in the lever arm `r`, fitted per trial with the time offset (`siana_lab::eval::lever`). The max-foot-height target compares with the track moved to the accelerometer, `z − uᵀr`, each stride moved by the arm fitted on the trial's other strides (odd on even, even on odd); the reference CSV's own column is the diagnostic row. The fit uses the analysis's attitude (its tilt errors enter the regression). Moved the same way, stride lengths change by the arm's horizontal displacement between the two mid-stances, turned into the track's frame (mirrored relative to ours, one angle per trial fitted on the stride displacements): a diagnostic row, since it moves the RMSE little. Over {} trials the arm is right {}, forward {}, up {}; the track lags the IMU by {} ms ({} … {}).\n",
        alignments.len(),
        cm3(stat(&|a| a.lever_m.x())),
        cm3(stat(&|a| a.lever_m.y())),
        cm3(stat(&|a| a.lever_m.z())),
        fixed(1000.0 * lag, 1),
        fixed(1000.0 * lag_lo, 1),
        fixed(1000.0 * lag_hi, 1),
    );
}

/// How the holds begin or end: "N holds; M of them entered or left by a
/// jump of at least 10 cm in one row".
fn hold_summary(jumps_m: &[f64]) -> String {
    const JUMP_M: f64 = 0.10;
    let big = jumps_m.iter().filter(|&&j| j >= JUMP_M).count();
    let max = jumps_m.iter().fold(0.0f64, |m, &j| m.max(j));
    format!(
        "{} holds in the tracks of the trials with a reference; {big} of them entered or left by a jump of {} cm or more in one row, up to {} cm",
        jumps_m.len(),
        fixed(100.0 * JUMP_M, 0),
        fixed(100.0 * max, 0)
    )
}

/// Renders the "Targets" section: one row per target, met / missed.
pub fn render_targets(inputs: &TargetInputs) -> String {
    let mine = |t: &&TrialEvaluation| t.method == inputs.method;
    let ic: Vec<TrialEvaluation> = inputs
        .initial_contact
        .iter()
        .filter(mine)
        .cloned()
        .collect();
    let ic = pool(&ic);
    let mid = pool(&inputs.mid_stance);
    let mut rows: Vec<Row> = Vec::new();

    for g in &mid {
        if !matches!(
            g.dataset,
            Dataset::PyshoeWalking | Dataset::PyshoeJogging | Dataset::GaitmapWalk
        ) {
            continue;
        }
        let pyshoe = g.dataset != Dataset::GaitmapWalk;
        let all_length = pairs_of(g, Metric::StrideLengthM);
        // PyShoe: the reference strides with a real track (no VICON hold).
        let unheld = of_dataset(&inputs.unheld_length, g.dataset);
        let length = if pyshoe { &unheld[..] } else { all_length };
        let data = format!(
            "{} (n {}), mid-stance{}",
            g.dataset.label(),
            length.len(),
            if pyshoe { ", without VICON holds" } else { "" }
        );
        let e = rmse(length);
        rows.push(Row {
            target: "stride length RMSE".into(),
            data: data.clone(),
            measured: cm(e),
            goal: "≤ 4 cm".into(),
            met: at_most(e, 0.04),
        });
        if pyshoe {
            let b = mean_bias(length);
            rows.push(Row {
                target: "stride length |bias|".into(),
                data,
                measured: cm(b),
                goal: "≤ 1.5 cm".into(),
                met: at_most(b, 0.015),
            });
            for (pairs, what) in [
                (
                    all_length,
                    "(diagnostic) stride length RMSE / bias, every matched stride (VICON holds included: there the reference is a frozen marker)",
                ),
                (
                    &of_dataset(&inputs.aligned_length, g.dataset)[..],
                    "(diagnostic) stride length RMSE / bias, VICON track moved to the accelerometer (every matched stride)",
                ),
            ] {
                rows.push(Row {
                    target: what.into(),
                    data: format!("{} (n {}), mid-stance", g.dataset.label(), pairs.len()),
                    measured: format!("{} / {}", cm(rmse(pairs)), cm(mean_bias(pairs))),
                    goal: "—".into(),
                    met: None,
                });
            }
            let a: Vec<PairedValue> = of_dataset(&inputs.aligned_height, g.dataset);
            let ea = rmse(&a);
            rows.push(Row {
                target: "max foot height RMSE (VICON track moved to the accelerometer)".into(),
                data: format!(
                    "{} (n {}), mid-stance, without VICON holds",
                    g.dataset.label(),
                    a.len()
                ),
                measured: format!("{} (bias {})", cm(ea), cm(mean_bias(&a))),
                goal: "≤ 2 cm".into(),
                met: at_most(ea, 0.02),
            });
            let h = pairs_of(g, Metric::VerticalOscillationM);
            rows.push(Row {
                target: "(diagnostic) max foot height RMSE against the reference CSV (the marker body's origin)".into(),
                data: format!("{} (n {}), mid-stance", g.dataset.label(), h.len()),
                measured: format!("{} (bias {})", cm(rmse(h)), cm(mean_bias(h))),
                goal: "—".into(),
                met: None,
            });
            let v = of_dataset(&inputs.same_interval_speed, g.dataset);
            let ev = rmse(&v);
            let speed = |e: Option<f64>| e.map_or("—".into(), |v| format!("{} m/s", fixed(v, 3)));
            rows.push(Row {
                target: "per-stride mean speed RMSE (the reported L/T against the VICON track over the same interval)".into(),
                data: format!(
                    "{} (n {}), mid-stance, without VICON holds",
                    g.dataset.label(),
                    v.len()
                ),
                measured: format!("{} (bias {})", speed(ev), speed(mean_bias(&v))),
                goal: "≤ 0.05 m/s".into(),
                met: at_most(ev, 0.05),
            });
            let csv = pairs_of(g, Metric::MeanSpeedMS);
            for (pairs, what) in [
                (
                    csv,
                    "(diagnostic) mean speed RMSE against the reference CSV's mean_speed_m_s (timed between its own still centres, every matched stride)",
                ),
                (
                    &of_dataset(&inputs.unsplit_speed, g.dataset)[..],
                    "(diagnostic) the same, reference strides without split stills",
                ),
                (
                    &of_dataset(&inputs.window_speed, g.dataset)[..],
                    "(diagnostic) mean speed RMSE over the reference's own stride instants (the trajectory read there; every aligned reference stride without a VICON hold, matched or not)",
                ),
                (
                    &of_dataset(&inputs.recut_speed, g.dataset)[..],
                    "(diagnostic) the reference against itself: the mean speed of the VICON track cut at its slowest instant of each still period (gaitmap's mid-stance) instead of the still's centre (the same strides, where both slowest instants lie in the track)",
                ),
            ] {
                rows.push(Row {
                    target: what.into(),
                    data: format!("{} (n {}), mid-stance", g.dataset.label(), pairs.len()),
                    measured: speed(rmse(pairs)),
                    goal: "—".into(),
                    met: None,
                });
            }
        }
    }
    for g in &ic {
        match g.dataset {
            Dataset::Simulator { .. } => {
                let length = pairs_of(g, Metric::StrideLengthM);
                let mean_ref = (!length.is_empty())
                    .then(|| length.iter().map(|p| p.reference).sum::<f64>() / length.len() as f64);
                let rel = rmse(length).zip(mean_ref).map(|(e, l)| e / l);
                rows.push(Row {
                    target: "stride length RMSE / mean stride length".into(),
                    data: format!("{} (n {})", g.dataset.label(), length.len()),
                    measured: percent(rel),
                    goal: "≤ 2 %".into(),
                    met: at_most(rel, 0.02),
                });
                for (event, goal) in [
                    (Event::RightInitialContact, 0.005),
                    (Event::RightToeOff, 0.005),
                    (Event::LeftInitialContact, 0.010),
                ] {
                    let p = event_pairs(g, event);
                    let e = rmse(p);
                    rows.push(Row {
                        target: format!("{} RMSE", event.symbol()),
                        data: format!("{} (n {})", g.dataset.label(), p.len()),
                        measured: ms(e),
                        goal: format!("≤ {} ms", fixed(1000.0 * goal, 0)),
                        met: at_most(e, goal),
                    });
                }
                let counts = g
                    .events
                    .iter()
                    .fold(siana_lab::eval::DetectionCounts::default(), |c, e| {
                        c.plus(e.counts)
                    });
                let r = counts.rates();
                let ok = r
                    .sensitivity
                    .zip(r.precision)
                    .map(|(s, p)| s >= 0.995 && p >= 0.995);
                rows.push(Row {
                    target: "event sensitivity / precision (D_o, D_f, I_o pooled)".into(),
                    data: format!("{} (n {})", g.dataset.label(), counts.true_positives),
                    measured: format!("{} / {}", percent(r.sensitivity), percent(r.precision)),
                    goal: "≥ 99.5 % each".into(),
                    met: ok,
                });
            }
            Dataset::GaitmapWalk => {
                for (event, name) in [
                    (Event::RightInitialContact, "initial contact"),
                    (Event::RightToeOff, "toe-off"),
                ] {
                    let p = event_pairs(g, event);
                    let e = rmse(p);
                    rows.push(Row {
                        target: format!("{name} RMSE vs mocap"),
                        data: format!("{} (n {})", g.dataset.label(), p.len()),
                        measured: format!("{} (bias {})", ms(e), ms(mean_bias(p))),
                        goal: "≤ 20 ms".into(),
                        met: at_most(e, 0.020),
                    });
                }
            }
            _ => {}
        }
    }
    // The real data at half its rate: how the targets' quantities fare
    // with a slower IMU.
    for g in &pool(&inputs.half_rate) {
        let length = pairs_of(g, Metric::StrideLengthM);
        let data = format!(
            "{} (n {}), mid-stance, at half the sample rate",
            g.dataset.label(),
            length.len()
        );
        rows.push(Row {
            target: "(diagnostic) stride length RMSE / bias, the recording decimated by 2 (anti-alias low-pass at 0.8 of the new Nyquist)".into(),
            data: data.clone(),
            measured: format!("{} / {}", cm(rmse(length)), cm(mean_bias(length))),
            goal: "—".into(),
            met: None,
        });
        if g.dataset == Dataset::GaitmapWalk {
            let p = |e| event_pairs(g, e);
            let (d_o, d_f) = (p(Event::RightInitialContact), p(Event::RightToeOff));
            rows.push(Row {
                target: "(diagnostic) initial contact / toe-off RMSE vs mocap, the recording decimated by 2".into(),
                data: format!("{} (n {} / {}), at half the sample rate", g.dataset.label(), d_o.len(), d_f.len()),
                measured: format!(
                    "{} (bias {}) / {} (bias {})",
                    ms(rmse(d_o)),
                    ms(mean_bias(d_o)),
                    ms(rmse(d_f)),
                    ms(mean_bias(d_f))
                ),
                goal: "—".into(),
                met: None,
            });
        }
    }
    for (target, rules, data, goal) in [
        (
            "reference strides with exactly one D_o and one D_f inside",
            &inputs.rules_unheld,
            "../shared/data without VICON holds,",
            Some(0.995),
        ),
        (
            "(diagnostic) the same rule, every reference stride (VICON holds included)",
            &inputs.rules,
            "../shared/data, all",
            None,
        ),
    ] {
        let total = rules.iter().fold(StrideRule::default(), |a, r| StrideRule {
            reference_strides: a.reference_strides + r.reference_strides,
            satisfied: a.satisfied + r.satisfied,
        });
        let share = (total.reference_strides > 0)
            .then(|| total.satisfied as f64 / total.reference_strides as f64);
        rows.push(Row {
            target: target.into(),
            data: format!("{data} {} reference strides", total.reference_strides),
            measured: format!(
                "{} ({} of {})",
                percent(share),
                total.satisfied,
                total.reference_strides
            ),
            goal: goal.map_or("—".into(), |g| format!("≥ {} %", fixed(100.0 * g, 1))),
            met: goal.and_then(|g| share.map(|s| s >= g)),
        });
    }
    let strides: usize = inputs.non_gait.iter().map(|t| t.strides).sum();
    let stride_like: usize = inputs.non_gait.iter().map(|t| t.stride_like).sum();
    let minutes: f64 = inputs.non_gait.iter().map(|t| t.duration_s).sum::<f64>() / 60.0;
    let rate = (minutes > 0.0).then(|| strides as f64 / minutes);
    let like_rate = (minutes > 0.0).then(|| stride_like as f64 / minutes);
    rows.push(Row {
        target: "strides in non-gait recordings".into(),
        data: format!(
            "pyshoe-vicon without reference, {} trials, {} min",
            inputs.non_gait.len(),
            fixed(minutes, 1)
        ),
        measured: format!(
            "{} strides/min ({strides} strides; {} strides/min, {stride_like}, by the reference's own stride rule)",
            rate.map_or("—".into(), |r| fixed(r, 1)),
            like_rate.map_or("—".into(), |r| fixed(r, 1))
        ),
        goal: "few or none (stated)".into(),
        met: None,
    });

    let mut s = String::new();
    let _ = writeln!(s, "## Targets (issue 4, method `{}`)\n", inputs.method);
    let _ = writeln!(s, "Strides on PyShoe and gaitmap are cut mid-stance to mid-stance (`--stride-boundary mid-stance`, as their references); simulator strides and gaitmap events use the default landing-to-landing strides. The stride-detection rule counts detected events inside each reference stride `[start, end)`. A VICON hold is a stretch of ≥ 50 ms where the PyShoe track repeats its position exactly while the IMU turns faster than 2 rad/s: a dropped marker whose last position was held ({}), which the reference's still rule reads as a stance. There the reference is no measurement, so the PyShoe targets score the reference strides no hold overlaps; the diagnostic rows marked so give every stride. The per-stride mean speed is the stride's reported L/T against the VICON track's horizontal displacement over the same `[start, end]`: the reference CSV's own speeds are timed between its still centres, and that choice alone moves them as much as the row \"the reference against itself\" shows, so a comparison with them measures where each side cuts a stance, not the speed (diagnostic rows).\n", hold_summary(&inputs.hold_jumps_m));
    let _ = writeln!(s, "| target | data | measured | goal | status |");
    let _ = writeln!(s, "|---|---|---:|---:|---|");
    for r in &rows {
        let status = match (r.met, r.goal.as_str()) {
            (Some(true), _) => "met",
            (Some(false), _) => "**missed**",
            (None, "—") => "diagnostic",
            (None, _) => "stated",
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {status} |",
            r.target, r.data, r.measured, r.goal
        );
    }
    let _ = writeln!(s);
    write_alignments(&mut s, &inputs.alignments, &inputs.alignment_skipped);
    if !inputs.non_gait.is_empty() {
        let _ = writeln!(s, "Non-gait recordings (strides detected / duration). The reference's own stride rule keeps strides of at least {REFERENCE_MIN_LENGTH_M} m and at most {REFERENCE_MAX_TIME_S} s (it leaves out turning on the spot and stopping): what it would keep here is stride-like motion, such as walking whose track broke.\n");
        let _ = writeln!(
            s,
            "| trial | strides | by the reference's stride rule | duration [s] |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|");
        for t in &inputs.non_gait {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                t.trial,
                t.strides,
                t.stride_like,
                fixed(t.duration_s, 1)
            );
        }
        let _ = writeln!(s);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use siana_lab::eval::{evaluate, EvaluationSettings};

    const HEADER: &str = "stride_start_s,stride_end_s,still_end_s,next_still_start_s,stride_length_m,max_foot_height_m,mean_speed_m_s\n";

    /// Four reference strides of 1 s; the third starts 0.2 s after the
    /// second ends (a split still period).
    fn reference() -> Reference {
        let text = format!(
            "{HEADER}1.0,2.0,1.2,1.8,1.0,0.1,1.0\n2.0,3.0,2.2,2.8,1.0,0.1,1.0\n3.2,4.2,3.4,4.0,1.0,0.1,1.0\n4.2,5.2,4.4,5.0,1.0,0.1,1.0\n5.2,6.2,5.4,6.0,1.0,0.1,1.0\n"
        );
        Reference::from_pyshoe_csv_str(&text, "test").unwrap()
    }

    fn analysis(landings: &[f64], toe_offs: &[f64]) -> AnalysisJson {
        let strides: Vec<serde_json::Value> = (0..5)
            .map(|i| {
                let start = 1.0 + i as f64 + if i >= 2 { 0.2 } else { 0.0 };
                serde_json::json!({"index": i, "start_s": start, "end_s": start + 1.0,
                    "stride_length_m": 1.0, "mean_speed_m_s": 1.0 + 0.1 * i as f64})
            })
            .collect();
        let doc = serde_json::json!({
            "input": {"duration_s": 8.0},
            "events": {"right_initial_contact_s": landings, "right_toe_off_s": toe_offs,
                       "left_initial_contact_s": []},
            "strides": strides,
        });
        AnalysisJson::from_json_str(&doc.to_string(), "test").unwrap()
    }

    #[test]
    fn the_stride_rule_counts_exactly_one_of_each_inside() {
        let r = reference();
        // Stride 1 (2.0–3.0) has two landings, stride 3 (4.2–5.2) no
        // toe-off; a landing on the boundary 6.2 belongs to no stride.
        let a = analysis(&[1.9, 2.5, 2.9, 4.0, 5.0, 5.9, 6.2], &[1.3, 2.3, 3.5, 5.5]);
        let rule = stride_rule(&a, &r);
        assert_eq!(rule.reference_strides, 5);
        assert_eq!(rule.satisfied, 3, "{rule:?}");
    }

    #[test]
    fn only_strides_with_shared_ends_give_unsplit_speeds() {
        let r = reference();
        let a = analysis(&[1.9, 2.9, 4.0, 5.0, 6.0], &[1.3, 2.3, 3.5, 4.5, 5.5]);
        let e = evaluate(&a, &r, &EvaluationSettings::default()).unwrap();
        let p = unsplit_mean_speed_pairs(&e, &a, &r);
        // Strides 0 and 4 have a missing neighbour, 1 and 2 sit on the
        // split: only stride 3 (detected speed 1.3) is left.
        assert_eq!(p.len(), 1, "{p:?}");
        assert!((p[0].detected - 1.3).abs() < 1e-12 && p[0].reference == 1.0);
    }

    #[test]
    fn non_gait_strides_count_those_the_reference_rule_would_keep() {
        // 0.2 m (turning on the spot), 0.3 m in 2.5 s (both bounds kept),
        // 1 m in 3 s (a stop), no length, and 1 m in 1 s.
        let strides = serde_json::json!([
            {"start_s": 0.0, "end_s": 1.0, "stride_length_m": 0.2},
            {"start_s": 1.0, "end_s": 3.5, "stride_length_m": 0.3},
            {"start_s": 3.5, "end_s": 6.5, "stride_length_m": 1.0},
            {"start_s": 6.5, "end_s": 7.5},
            {"start_s": 7.5, "end_s": 8.5, "stride_length_m": 1.0},
        ]);
        let doc = serde_json::json!({
            "input": {"duration_s": 60.0},
            "events": {"right_initial_contact_s": [], "right_toe_off_s": [],
                       "left_initial_contact_s": []},
            "strides": strides,
        });
        let a = AnalysisJson::from_json_str(&doc.to_string(), "test").unwrap();
        let t = NonGaitTrial::of("x", &a);
        assert_eq!((t.strides, t.stride_like, t.duration_s), (5, 2, 60.0));
    }

    #[test]
    fn holds_need_an_exact_repeat_of_50_ms_while_the_imu_turns() {
        // 200 Hz: samples 10..=20 frozen (50 ms), 40..=45 frozen (25 ms).
        let t: Vec<f64> = (0..60).map(|k| k as f64 / 200.0).collect();
        let pos: Vec<[f64; 3]> = (0..60)
            .map(|k| {
                let k = match k {
                    10..=20 => 10,
                    40..=45 => 40,
                    k => k,
                };
                [k as f64 * 1e-3, 0.0, 0.0]
            })
            .collect();
        // The IMU turns at 3 rad/s: only the 50 ms stretch is a hold.
        let turning = vicon_holds(&t, &pos, |_| Some(3.0));
        assert_eq!(turning, vec![(0.05, 0.1)]);
        // A still IMU: a frozen track may be a still foot, not a hold.
        assert!(vicon_holds(&t, &pos, |_| Some(0.5)).is_empty());
        // No IMU samples there: not counted.
        assert!(vicon_holds(&t, &pos, |_| None).is_empty());
        let r = reference();
        let flags = strides_with_holds(&r, &[(2.95, 3.05)]);
        let first_hit = r
            .strides
            .iter()
            .position(|s| s.record.start_s <= 3.05 && 2.95 < s.record.end_s);
        assert_eq!(flags.iter().position(|&f| f), first_hit);
        assert!(flags.iter().filter(|&&f| f).count() >= 1);
    }

    #[test]
    fn the_track_mean_speed_is_the_horizontal_displacement_over_the_time() {
        // 10 Hz rows: x at 1 m/s, y at 0.5 m/s, z climbing (ignored).
        let t: Vec<f64> = (0..11).map(|k| k as f64 / 10.0).collect();
        let pos: Vec<[f64; 3]> = t.iter().map(|&t| [t, 0.5 * t, 3.0 * t]).collect();
        let v = track_mean_speed(&t, &pos, 0.25, 0.85).unwrap();
        assert!((v - 1.25f64.sqrt()).abs() < 1e-12, "{v}");
        // An instant outside the track, an empty or reversed interval.
        assert!(track_mean_speed(&t, &pos, 0.5, 1.05).is_none());
        assert!(track_mean_speed(&t, &pos, -0.1, 0.5).is_none());
        assert!(track_mean_speed(&t, &pos, 0.5, 0.5).is_none());
        assert!(track_mean_speed(&t, &pos, 0.6, 0.5).is_none());
        // The last row itself is inside.
        assert!(track_mean_speed(&t, &pos, 0.0, 1.0).is_some());
    }

    #[test]
    fn same_interval_speeds_pair_each_stride_with_the_truth_over_its_own_ends() {
        let r = reference();
        let a = analysis(&[1.9, 2.9, 4.0, 5.0, 6.0], &[1.3, 2.3, 3.5, 4.5, 5.5]);
        let e = evaluate(&a, &r, &EvaluationSettings::default()).unwrap();
        // The truth reads the detected stride's own ends: 1 m/s per unit start.
        let p = same_interval_speed_pairs(&e, &a, |i| i != 1, |a, b| (b > a).then_some(a));
        let detected: Vec<f64> = p.iter().map(|p| p.detected).collect();
        let truth: Vec<f64> = p.iter().map(|p| p.reference).collect();
        // Reference stride 1 is refused; the others keep their own ends.
        assert_eq!(detected.len(), 4, "{p:?}");
        for (d, t) in detected.iter().zip(&truth) {
            let i = ((d - 1.0) / 0.1).round();
            let start = 1.0 + i + if i >= 2.0 { 0.2 } else { 0.0 };
            assert!((t - start).abs() < 1e-12, "{d} {t}");
        }
        assert!(!detected.iter().any(|&d| (d - 1.1).abs() < 1e-12));
        // A truth without a value leaves the pair out.
        assert!(same_interval_speed_pairs(&e, &a, |_| true, |_, _| None).is_empty());
    }
}
