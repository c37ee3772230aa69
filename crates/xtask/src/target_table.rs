//! The "Targets" section of docs/accuracy.md: the goals of issue 4
//! ("centimetre strides and millisecond events") as data — each a limit in
//! the unit it is stated in and the rule that judges a measured value by it
//! ([`GOALS`]) — and the table of what was measured ([`TargetInputs`]),
//! one row per target or diagnostic, met / missed.

use std::fmt::Write;

use siana_lab::eval::fmt::{fixed, percent};
use siana_lab::eval::pool::{pool, Dataset, PooledGroup, TrialEvaluation};
use siana_lab::eval::stats::{mean_bias, rmse, PairedValue};
use siana_lab::eval::{DetectionCounts, Event, Metric};

use crate::lever::LeverAlignment;
use crate::targets::{NonGaitTrial, StrideRule, REFERENCE_MAX_TIME_S, REFERENCE_MIN_LENGTH_M};

/// Everything the targets are read from: the method's evaluations with
/// strides landing to landing (the simulator truth's strides, gaitmap's
/// exact events) and mid-stance to mid-stance (as the PyShoe and gaitmap
/// references), the stride rule per trial, the non-gait recordings.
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
    /// [`crate::targets::unsplit_mean_speed_pairs`] per PyShoe dataset (a diagnostic row).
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
    /// hold ([`crate::targets::vicon_holds`]), per dataset (the targets; the pooled
    /// evaluations give every stride, a diagnostic row).
    pub unheld_length: Vec<(Dataset, PairedValue)>,
    /// The stride rule on the reference strides without a hold (all of a
    /// trial's when it has no VICON track), per real trial (the target).
    pub rules_unheld: Vec<StrideRule>,
    /// Per matched PyShoe stride without a VICON hold in its reference
    /// stride or at either of its own ends: the reported mean speed against the
    /// VICON track's over the same interval ([`crate::targets::same_interval_speed_pairs`],
    /// [`crate::targets::track_mean_speed`]; the target).
    pub same_interval_speed: Vec<(Dataset, PairedValue)>,
    /// Per VICON hold of every PyShoe trial: its edge jump, m
    /// ([`crate::targets::hold_edge_jumps`]).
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
    /// The calibration of the stride length's SD ([`crate::uncertainty`]).
    pub uncertainty: crate::uncertainty::UncertaintyInputs,
}

/// The unit a goal is stated in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    Cm,
    Ms,
    MPerS,
    Percent,
}

impl Unit {
    /// The unit per SI unit (m, s, m/s, 1).
    fn per_si(self) -> f64 {
        match self {
            Unit::Cm | Unit::Percent => 100.0,
            Unit::Ms => 1000.0,
            Unit::MPerS => 1.0,
        }
    }

    fn symbol(self) -> &'static str {
        match self {
            Unit::Cm => "cm",
            Unit::Ms => "ms",
            Unit::MPerS => "m/s",
            Unit::Percent => "%",
        }
    }
}

/// How a measured value is judged against a goal's limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// `|measured| ≤ limit` (an error: RMSE, bias).
    AtMost,
    /// `measured ≥ limit` (a share).
    AtLeast,
    /// Every one of several shares `≥ limit` (the row measures their minimum).
    EachAtLeast,
}

/// A goal: the limit in `unit` and the rule that judges by it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    pub limit: f64,
    pub unit: Unit,
    pub rule: Rule,
}

impl Goal {
    const fn new(rule: Rule, limit: f64, unit: Unit) -> Goal {
        Goal { limit, unit, rule }
    }

    /// The goal as the table states it, e.g. `≤ 4 cm`, `≥ 99.5 % each`.
    pub fn text(&self) -> String {
        let (sign, each) = match self.rule {
            Rule::AtMost => ("≤", ""),
            Rule::AtLeast => ("≥", ""),
            Rule::EachAtLeast => ("≥", " each"),
        };
        format!("{sign} {} {}{each}", self.limit, self.unit.symbol())
    }

    /// Whether `measured` (SI: m, s, m/s or a fraction) meets the goal.
    pub fn met(&self, measured: f64) -> bool {
        let limit = self.limit / self.unit.per_si();
        match self.rule {
            Rule::AtMost => measured.abs() <= limit,
            Rule::AtLeast | Rule::EachAtLeast => measured >= limit,
        }
    }
}

/// What is judged by a goal, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// Stride length RMSE on the real data, mid-stance strides.
    StrideLengthRmse,
    /// Stride length |bias| on PyShoe.
    StrideLengthBias,
    /// Max foot height RMSE against the track moved to the accelerometer.
    MaxFootHeightRmse,
    /// Per-stride mean speed RMSE against the track over the same interval.
    StrideSpeedRmse,
    /// Simulator: stride length RMSE over the mean stride length.
    SimulatorRelativeLength,
    /// Simulator event RMSE: D_o, D_f, I_o.
    SimulatorRightLanding,
    SimulatorToeOff,
    SimulatorLeftLanding,
    /// Simulator: sensitivity and precision of the three events pooled.
    SimulatorDetection,
    /// gaitmap: initial contact and toe-off RMSE against the mocap.
    MocapEventRmse,
    /// Reference strides with exactly one D_o and one D_f inside.
    StrideRule,
}

/// The goals of issue 4, one per target.
pub const GOALS: [(Target, Goal); 11] = [
    (
        Target::StrideLengthRmse,
        Goal::new(Rule::AtMost, 4.0, Unit::Cm),
    ),
    (
        Target::StrideLengthBias,
        Goal::new(Rule::AtMost, 1.5, Unit::Cm),
    ),
    (
        Target::MaxFootHeightRmse,
        Goal::new(Rule::AtMost, 2.0, Unit::Cm),
    ),
    (
        Target::StrideSpeedRmse,
        Goal::new(Rule::AtMost, 0.05, Unit::MPerS),
    ),
    (
        Target::SimulatorRelativeLength,
        Goal::new(Rule::AtMost, 2.0, Unit::Percent),
    ),
    (
        Target::SimulatorRightLanding,
        Goal::new(Rule::AtMost, 5.0, Unit::Ms),
    ),
    (
        Target::SimulatorToeOff,
        Goal::new(Rule::AtMost, 5.0, Unit::Ms),
    ),
    (
        Target::SimulatorLeftLanding,
        Goal::new(Rule::AtMost, 10.0, Unit::Ms),
    ),
    (
        Target::SimulatorDetection,
        Goal::new(Rule::EachAtLeast, 99.5, Unit::Percent),
    ),
    (
        Target::MocapEventRmse,
        Goal::new(Rule::AtMost, 20.0, Unit::Ms),
    ),
    (
        Target::StrideRule,
        Goal::new(Rule::AtLeast, 99.5, Unit::Percent),
    ),
];

/// The goal of `target` ([`GOALS`]).
pub fn goal(target: Target) -> Goal {
    GOALS
        .iter()
        .find(|(t, _)| *t == target)
        .map(|(_, g)| *g)
        .unwrap_or_else(|| unreachable!("every target has a goal in GOALS"))
}

/// The goal column of a row.
enum Judged {
    /// Judged by a goal; the measured value in SI, if any.
    By(Goal, Option<f64>),
    /// A goal stated in words, not judged.
    Stated(&'static str),
    /// A diagnostic row: no goal.
    Diagnostic,
}

/// One row of the table.
struct Row {
    target: String,
    data: String,
    measured: String,
    judged: Judged,
}

impl Row {
    fn judged(
        target: Target,
        name: impl Into<String>,
        data: String,
        measured: String,
        value: Option<f64>,
    ) -> Row {
        Row {
            target: name.into(),
            data,
            measured,
            judged: Judged::By(goal(target), value),
        }
    }

    fn diagnostic(name: impl Into<String>, data: String, measured: String) -> Row {
        Row {
            target: name.into(),
            data,
            measured,
            judged: Judged::Diagnostic,
        }
    }

    fn markdown(&self) -> String {
        let (goal, status) = match &self.judged {
            Judged::By(g, v) => (
                g.text(),
                match v.map(|v| g.met(v)) {
                    Some(true) => "met",
                    Some(false) => "**missed**",
                    None => "stated",
                },
            ),
            Judged::Stated(text) => (text.to_string(), "stated"),
            Judged::Diagnostic => ("—".to_string(), "diagnostic"),
        };
        format!(
            "| {} | {} | {} | {goal} | {status} |",
            self.target, self.data, self.measured
        )
    }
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

fn speed(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{} m/s", fixed(v, 3)))
}

/// `RMSE / bias` in cm.
fn cm_rmse_bias(pairs: &[PairedValue]) -> String {
    format!("{} / {}", cm(rmse(pairs)), cm(mean_bias(pairs)))
}

/// `RMSE (bias …)` with `unit` formatting both.
fn rmse_with_bias(pairs: &[PairedValue], unit: fn(Option<f64>) -> String) -> String {
    format!("{} (bias {})", unit(rmse(pairs)), unit(mean_bias(pairs)))
}

/// The rows of the real data, strides mid-stance to mid-stance.
fn mid_stance_rows(inputs: &TargetInputs, rows: &mut Vec<Row>) {
    for g in &pool(&inputs.mid_stance) {
        if !matches!(
            g.dataset,
            Dataset::PyshoeWalking | Dataset::PyshoeJogging | Dataset::GaitmapWalk
        ) {
            continue;
        }
        let label = g.dataset.label();
        let pyshoe = g.dataset != Dataset::GaitmapWalk;
        let all_length = pairs_of(g, Metric::StrideLengthM);
        // PyShoe: the reference strides with a real track (no VICON hold).
        let unheld = of_dataset(&inputs.unheld_length, g.dataset);
        let length = if pyshoe { &unheld[..] } else { all_length };
        let holds = if pyshoe { ", without VICON holds" } else { "" };
        let data = format!("{label} (n {}), mid-stance{holds}", length.len());
        let every = |pairs: &[PairedValue]| format!("{label} (n {}), mid-stance", pairs.len());
        let unheld_data = |pairs: &[PairedValue]| {
            format!(
                "{label} (n {}), mid-stance, without VICON holds",
                pairs.len()
            )
        };
        let e = rmse(length);
        rows.push(Row::judged(
            Target::StrideLengthRmse,
            "stride length RMSE",
            data.clone(),
            cm(e),
            e,
        ));
        if !pyshoe {
            continue;
        }
        let b = mean_bias(length);
        rows.push(Row::judged(
            Target::StrideLengthBias,
            "stride length |bias|",
            data,
            cm(b),
            b,
        ));
        let aligned_length = of_dataset(&inputs.aligned_length, g.dataset);
        for (pairs, what) in [
            (all_length, "(diagnostic) stride length RMSE / bias, every matched stride (VICON holds included: there the reference is a frozen marker)"),
            (&aligned_length[..], "(diagnostic) stride length RMSE / bias, VICON track moved to the accelerometer (every matched stride)"),
        ] {
            rows.push(Row::diagnostic(what, every(pairs), cm_rmse_bias(pairs)));
        }
        let a = of_dataset(&inputs.aligned_height, g.dataset);
        rows.push(Row::judged(
            Target::MaxFootHeightRmse,
            "max foot height RMSE (VICON track moved to the accelerometer)",
            unheld_data(&a),
            rmse_with_bias(&a, cm),
            rmse(&a),
        ));
        let h = pairs_of(g, Metric::VerticalOscillationM);
        rows.push(Row::diagnostic(
            "(diagnostic) max foot height RMSE against the reference CSV (the marker body's origin)",
            every(h),
            rmse_with_bias(h, cm),
        ));
        let v = of_dataset(&inputs.same_interval_speed, g.dataset);
        rows.push(Row::judged(
            Target::StrideSpeedRmse,
            "per-stride mean speed RMSE (the reported L/T against the VICON track over the same interval)",
            unheld_data(&v),
            rmse_with_bias(&v, speed),
            rmse(&v),
        ));
        let (unsplit, window, recut) = (
            of_dataset(&inputs.unsplit_speed, g.dataset),
            of_dataset(&inputs.window_speed, g.dataset),
            of_dataset(&inputs.recut_speed, g.dataset),
        );
        for (pairs, what) in [
            (pairs_of(g, Metric::MeanSpeedMS), "(diagnostic) mean speed RMSE against the reference CSV's mean_speed_m_s (timed between its own still centres, every matched stride)"),
            (&unsplit[..], "(diagnostic) the same, reference strides without split stills"),
            (&window[..], "(diagnostic) mean speed RMSE over the reference's own stride instants (the trajectory read there; every aligned reference stride without a VICON hold, matched or not)"),
            (&recut[..], "(diagnostic) the reference against itself: the mean speed of the VICON track cut at its slowest instant of each still period (gaitmap's mid-stance) instead of the still's centre (the same strides, where both slowest instants lie in the track)"),
        ] {
            rows.push(Row::diagnostic(what, every(pairs), speed(rmse(pairs))));
        }
    }
}

/// The rows of the simulator and gaitmap's events, strides landing to landing.
fn initial_contact_rows(inputs: &TargetInputs, rows: &mut Vec<Row>) {
    let mine: Vec<TrialEvaluation> = inputs
        .initial_contact
        .iter()
        .filter(|t| t.method == inputs.method)
        .cloned()
        .collect();
    for g in &pool(&mine) {
        let label = g.dataset.label();
        match g.dataset {
            Dataset::Simulator { .. } => {
                let length = pairs_of(g, Metric::StrideLengthM);
                let mean_ref = (!length.is_empty())
                    .then(|| length.iter().map(|p| p.reference).sum::<f64>() / length.len() as f64);
                let rel = rmse(length).zip(mean_ref).map(|(e, l)| e / l);
                rows.push(Row::judged(
                    Target::SimulatorRelativeLength,
                    "stride length RMSE / mean stride length",
                    format!("{label} (n {})", length.len()),
                    percent(rel),
                    rel,
                ));
                for (event, target) in [
                    (Event::RightInitialContact, Target::SimulatorRightLanding),
                    (Event::RightToeOff, Target::SimulatorToeOff),
                    (Event::LeftInitialContact, Target::SimulatorLeftLanding),
                ] {
                    let p = event_pairs(g, event);
                    let e = rmse(p);
                    rows.push(Row::judged(
                        target,
                        format!("{} RMSE", event.symbol()),
                        format!("{label} (n {})", p.len()),
                        ms(e),
                        e,
                    ));
                }
                let counts = g
                    .events
                    .iter()
                    .fold(DetectionCounts::default(), |c, e| c.plus(e.counts));
                let r = counts.rates();
                rows.push(Row::judged(
                    Target::SimulatorDetection,
                    "event sensitivity / precision (D_o, D_f, I_o pooled)",
                    format!("{label} (n {})", counts.true_positives),
                    format!("{} / {}", percent(r.sensitivity), percent(r.precision)),
                    r.sensitivity.zip(r.precision).map(|(s, p)| s.min(p)),
                ));
            }
            Dataset::GaitmapWalk => {
                for (event, name) in [
                    (Event::RightInitialContact, "initial contact"),
                    (Event::RightToeOff, "toe-off"),
                ] {
                    let p = event_pairs(g, event);
                    rows.push(Row::judged(
                        Target::MocapEventRmse,
                        format!("{name} RMSE vs mocap"),
                        format!("{label} (n {})", p.len()),
                        rmse_with_bias(p, ms),
                        rmse(p),
                    ));
                }
            }
            _ => {}
        }
    }
}

/// The real data at half its rate: how the targets' quantities fare with
/// a slower IMU (diagnostic rows).
fn half_rate_rows(inputs: &TargetInputs, rows: &mut Vec<Row>) {
    for g in &pool(&inputs.half_rate) {
        let label = g.dataset.label();
        let length = pairs_of(g, Metric::StrideLengthM);
        rows.push(Row::diagnostic(
            "(diagnostic) stride length RMSE / bias, the recording decimated by 2 (anti-alias low-pass at 0.8 of the new Nyquist)",
            format!("{label} (n {}), mid-stance, at half the sample rate", length.len()),
            cm_rmse_bias(length),
        ));
        if g.dataset == Dataset::GaitmapWalk {
            let (d_o, d_f) = (
                event_pairs(g, Event::RightInitialContact),
                event_pairs(g, Event::RightToeOff),
            );
            rows.push(Row::diagnostic(
                "(diagnostic) initial contact / toe-off RMSE vs mocap, the recording decimated by 2",
                format!("{label} (n {} / {}), at half the sample rate", d_o.len(), d_f.len()),
                format!("{} / {}", rmse_with_bias(d_o, ms), rmse_with_bias(d_f, ms)),
            ));
        }
    }
}

/// The stride-detection rule, pooled over the real trials, and the
/// strides found in the non-gait recordings.
fn rule_and_non_gait_rows(inputs: &TargetInputs, rows: &mut Vec<Row>) {
    for (name, rules, data, judged) in [
        (
            "reference strides with exactly one D_o and one D_f inside",
            &inputs.rules_unheld,
            "../shared/data without VICON holds,",
            true,
        ),
        (
            "(diagnostic) the same rule, every reference stride (VICON holds included)",
            &inputs.rules,
            "../shared/data, all",
            false,
        ),
    ] {
        let total = rules.iter().fold(StrideRule::default(), |a, r| StrideRule {
            reference_strides: a.reference_strides + r.reference_strides,
            satisfied: a.satisfied + r.satisfied,
        });
        let share = (total.reference_strides > 0)
            .then(|| total.satisfied as f64 / total.reference_strides as f64);
        let data = format!("{data} {} reference strides", total.reference_strides);
        let measured = format!(
            "{} ({} of {})",
            percent(share),
            total.satisfied,
            total.reference_strides
        );
        rows.push(if judged {
            Row::judged(Target::StrideRule, name, data, measured, share)
        } else {
            Row::diagnostic(name, data, measured)
        });
    }
    let strides: usize = inputs.non_gait.iter().map(|t| t.strides).sum();
    let stride_like: usize = inputs.non_gait.iter().map(|t| t.stride_like).sum();
    let minutes: f64 = inputs.non_gait.iter().map(|t| t.duration_s).sum::<f64>() / 60.0;
    let per_minute = |n: usize| (minutes > 0.0).then(|| fixed(n as f64 / minutes, 1));
    rows.push(Row {
        target: "strides in non-gait recordings".into(),
        data: format!(
            "pyshoe-vicon without reference, {} trials, {} min",
            inputs.non_gait.len(),
            fixed(minutes, 1)
        ),
        measured: format!(
            "{} strides/min ({strides} strides; {} strides/min, {stride_like}, by the reference's own stride rule)",
            per_minute(strides).unwrap_or_else(|| "—".into()),
            per_minute(stride_like).unwrap_or_else(|| "—".into())
        ),
        judged: Judged::Stated("few or none (stated)"),
    });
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
        "The PyShoe track follows the origin of a marker body on the shoe, not the accelerometer. Rigid-body kinematics give the offset between them from the recording itself, without the analysis's trajectory: the vertical acceleration of the track minus the accelerometer's is `uᵀ([α]× + [ω]×²) r` (tilt `u`, angular rate `ω`, its derivative `α`), linear in the lever arm `r`, fitted per trial with the time offset (`crates/xtask/src/lever.rs`). The max-foot-height target compares with the track moved to the accelerometer, `z − uᵀr`, each stride moved by the arm fitted on the trial's other strides (odd on even, even on odd); the reference CSV's own column is the diagnostic row. The fit uses the analysis's attitude (its tilt errors enter the regression). Moved the same way, stride lengths change by the arm's horizontal displacement between the two mid-stances, turned into the track's frame (mirrored relative to ours, one angle per trial fitted on the stride displacements): a diagnostic row, since it moves the RMSE little. Over {} trials the arm is right {}, forward {}, up {}; the track lags the IMU by {} ms ({} … {}).\n",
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
    let mut rows: Vec<Row> = Vec::new();
    mid_stance_rows(inputs, &mut rows);
    initial_contact_rows(inputs, &mut rows);
    half_rate_rows(inputs, &mut rows);
    rule_and_non_gait_rows(inputs, &mut rows);

    let mut s = String::new();
    let _ = writeln!(s, "## Targets (issue 4, method `{}`)\n", inputs.method);
    let _ = writeln!(s, "Strides on PyShoe and gaitmap are cut mid-stance to mid-stance (`--stride-boundary mid-stance`, as their references); simulator strides and gaitmap events use the default landing-to-landing strides. The stride-detection rule counts detected events inside each reference stride `[start, end)`. A VICON hold is a stretch of ≥ 50 ms where the PyShoe track repeats its position exactly while the IMU turns faster than 2 rad/s: a dropped marker whose last position was held ({}), which the reference's still rule reads as a stance. There the reference is no measurement, so the PyShoe targets score the reference strides no hold overlaps; the diagnostic rows marked so give every stride. The per-stride mean speed is the stride's reported L/T against the VICON track's horizontal displacement over the same `[start, end]`: the reference CSV's own speeds are timed between its still centres, and that choice alone moves them as much as the row \"the reference against itself\" shows, so a comparison with them measures where each side cuts a stance, not the speed (diagnostic rows).\n", hold_summary(&inputs.hold_jumps_m));
    let _ = writeln!(s, "| target | data | measured | goal | status |");
    let _ = writeln!(s, "|---|---|---:|---:|---|");
    for r in &rows {
        let _ = writeln!(s, "{}", r.markdown());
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

    #[test]
    fn goals_read_as_the_table_states_them_and_judge_in_si() {
        let length = goal(Target::StrideLengthRmse);
        assert_eq!(length.text(), "≤ 4 cm");
        assert!(length.met(0.04) && !length.met(0.0401));
        // A bias is judged by its size, either sign.
        let bias = goal(Target::StrideLengthBias);
        assert_eq!(bias.text(), "≤ 1.5 cm");
        assert!(bias.met(-0.015) && !bias.met(-0.0151) && !bias.met(0.0151));
        assert_eq!(goal(Target::StrideSpeedRmse).text(), "≤ 0.05 m/s");
        let detection = goal(Target::SimulatorDetection);
        assert_eq!(detection.text(), "≥ 99.5 % each");
        assert!(detection.met(0.995) && !detection.met(0.9949));
        let rule = goal(Target::StrideRule);
        assert_eq!(rule.text(), "≥ 99.5 %");
        assert!(rule.met(1.0) && !rule.met(0.99));
        assert_eq!(goal(Target::SimulatorLeftLanding).text(), "≤ 10 ms");
        assert!(goal(Target::SimulatorLeftLanding).met(0.010));
    }

    #[test]
    fn each_limit_in_si_is_exactly_the_goal_in_its_unit() {
        // The limit judged is limit / unit (IEEE division, correctly
        // rounded), so it is the same f64 as the SI literal.
        for (target, si) in [
            (Target::StrideLengthRmse, 0.04),
            (Target::StrideLengthBias, 0.015),
            (Target::MaxFootHeightRmse, 0.02),
            (Target::StrideSpeedRmse, 0.05),
            (Target::SimulatorRelativeLength, 0.02),
            (Target::SimulatorRightLanding, 0.005),
            (Target::SimulatorToeOff, 0.005),
            (Target::SimulatorLeftLanding, 0.010),
            (Target::SimulatorDetection, 0.995),
            (Target::MocapEventRmse, 0.020),
            (Target::StrideRule, 0.995),
        ] {
            let g = goal(target);
            assert_eq!(g.limit / g.unit.per_si(), si, "{target:?}");
            assert!(g.met(si), "{target:?}");
        }
    }

    #[test]
    fn every_target_has_exactly_one_goal() {
        for (target, _) in GOALS {
            assert_eq!(
                GOALS.iter().filter(|(t, _)| *t == target).count(),
                1,
                "{target:?}"
            );
        }
    }

    #[test]
    fn a_row_without_a_measurement_is_stated_not_judged() {
        let row = Row::judged(Target::MaxFootHeightRmse, "h", "d".into(), "—".into(), None);
        assert_eq!(row.markdown(), "| h | d | — | ≤ 2 cm | stated |");
        let row = Row::judged(
            Target::MaxFootHeightRmse,
            "h",
            "d".into(),
            "3 cm".into(),
            Some(0.03),
        );
        assert_eq!(row.markdown(), "| h | d | 3 cm | ≤ 2 cm | **missed** |");
        let row = Row::diagnostic("h", "d".into(), "x".into());
        assert_eq!(row.markdown(), "| h | d | x | — | diagnostic |");
    }
}
