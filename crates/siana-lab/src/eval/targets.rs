//! The targets of issue 4 ("centimetre strides and millisecond events"),
//! measured for one method and stated met / missed.
//!
//! Inputs: the method's evaluations with strides landing to landing (the
//! simulator truth's strides, gaitmap's exact events) and with strides
//! mid-stance to mid-stance (`--stride-boundary mid-stance`, like the
//! PyShoe and gaitmap references), the stride-detection rule per trial
//! ([`stride_rule`]) and the strides found in the non-gait recordings.

use std::fmt::Write;

use super::analysis::AnalysisJson;
use super::fmt::{fixed, percent};
use super::pool::{pool, Dataset, PooledGroup, TrialEvaluation};
use super::reference::Reference;
use super::stats::{mean_bias, rmse, PairedValue};
use super::{Event, Metric};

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
    let inside = |times: &[f64], a: f64, b: f64| times.iter().filter(|&&t| a <= t && t < b).count();
    let mut rule = StrideRule::default();
    for s in &reference.strides {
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

/// Strides found in a recording with no gait reference (crawling,
/// shuffling, broken tracks).
#[derive(Debug, Clone, PartialEq)]
pub struct NonGaitTrial {
    pub trial: String,
    pub strides: usize,
    pub duration_s: f64,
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
    /// The stride-detection rule per real trial.
    pub rules: Vec<StrideRule>,
    pub non_gait: Vec<NonGaitTrial>,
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

fn cm(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{} cm", fixed(100.0 * v, 1)))
}

fn ms(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{} ms", fixed(1000.0 * v, 1)))
}

fn at_most(v: Option<f64>, goal: f64) -> Option<bool> {
    v.map(|v| v.abs() <= goal)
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
        let length = pairs_of(g, Metric::StrideLengthM);
        let data = format!("{} (n {}), mid-stance", g.dataset.label(), length.len());
        let e = rmse(length);
        rows.push(Row {
            target: "stride length RMSE".into(),
            data: data.clone(),
            measured: cm(e),
            goal: "≤ 4 cm".into(),
            met: at_most(e, 0.04),
        });
        if g.dataset != Dataset::GaitmapWalk {
            let b = mean_bias(length);
            rows.push(Row {
                target: "stride length |bias|".into(),
                data,
                measured: cm(b),
                goal: "≤ 1.5 cm".into(),
                met: at_most(b, 0.015),
            });
            let h = pairs_of(g, Metric::VerticalOscillationM);
            let eh = rmse(h);
            rows.push(Row {
                target: "max foot height RMSE".into(),
                data: format!("{} (n {}), mid-stance", g.dataset.label(), h.len()),
                measured: format!("{} (bias {})", cm(eh), cm(mean_bias(h))),
                goal: "≤ 2 cm".into(),
                met: at_most(eh, 0.02),
            });
            let v = pairs_of(g, Metric::MeanSpeedMS);
            let ev = rmse(v);
            rows.push(Row {
                target: "per-stride mean speed RMSE".into(),
                data: format!("{} (n {}), mid-stance", g.dataset.label(), v.len()),
                measured: ev.map_or("—".into(), |v| format!("{} m/s", fixed(v, 3))),
                goal: "≤ 0.05 m/s".into(),
                met: at_most(ev, 0.05),
            });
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
                    .fold(super::DetectionCounts::default(), |c, e| c.plus(e.counts));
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
    let total = inputs
        .rules
        .iter()
        .fold(StrideRule::default(), |a, r| StrideRule {
            reference_strides: a.reference_strides + r.reference_strides,
            satisfied: a.satisfied + r.satisfied,
        });
    let share = (total.reference_strides > 0)
        .then(|| total.satisfied as f64 / total.reference_strides as f64);
    rows.push(Row {
        target: "reference strides with exactly one D_o and one D_f inside".into(),
        data: format!(
            "../shared/data, all {} reference strides",
            total.reference_strides
        ),
        measured: format!(
            "{} ({} of {})",
            percent(share),
            total.satisfied,
            total.reference_strides
        ),
        goal: "≥ 99.5 %".into(),
        met: share.map(|s| s >= 0.995),
    });
    let strides: usize = inputs.non_gait.iter().map(|t| t.strides).sum();
    let minutes: f64 = inputs.non_gait.iter().map(|t| t.duration_s).sum::<f64>() / 60.0;
    let rate = (minutes > 0.0).then(|| strides as f64 / minutes);
    rows.push(Row {
        target: "strides in non-gait recordings".into(),
        data: format!(
            "pyshoe-vicon without reference, {} trials, {} min",
            inputs.non_gait.len(),
            fixed(minutes, 1)
        ),
        measured: format!(
            "{} strides/min ({strides} strides)",
            rate.map_or("—".into(), |r| fixed(r, 1))
        ),
        goal: "few or none (stated)".into(),
        met: None,
    });

    let mut s = String::new();
    let _ = writeln!(s, "## Targets (issue 4, method `{}`)\n", inputs.method);
    let _ = writeln!(s, "Strides on PyShoe and gaitmap are cut mid-stance to mid-stance (`--stride-boundary mid-stance`, as their references); simulator strides and gaitmap events use the default landing-to-landing strides. The stride-detection rule counts detected events inside each reference stride `[start, end)`.\n");
    let _ = writeln!(s, "| target | data | measured | goal | status |");
    let _ = writeln!(s, "|---|---|---:|---:|---|");
    for r in &rows {
        let status = match r.met {
            Some(true) => "met",
            Some(false) => "**missed**",
            None => "stated",
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {status} |",
            r.target, r.data, r.measured, r.goal
        );
    }
    let _ = writeln!(s);
    if !inputs.non_gait.is_empty() {
        let _ = writeln!(s, "Non-gait recordings (strides detected / duration):\n");
        let _ = writeln!(s, "| trial | strides | duration [s] |");
        let _ = writeln!(s, "|---|---:|---:|");
        for t in &inputs.non_gait {
            let _ = writeln!(
                s,
                "| {} | {} | {} |",
                t.trial,
                t.strides,
                fixed(t.duration_s, 1)
            );
        }
        let _ = writeln!(s);
    }
    s
}
