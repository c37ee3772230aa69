//! The "No rest: real recordings with their rest cut off" section: every
//! PyShoe gait trial analysed without any still period, as a run that
//! never stands still would be recorded, against the same strides of the
//! trial analysed whole (issue "Any consumer IMU", item 2, on real data).
//!
//! The cut: from 0.5 s after the trial's rest (the first still run of the
//! rest detector's 0.5 s, anywhere) to the first such still run after it,
//! so nothing of 0.5 s still is left and the analysis calibrates from the
//! gait. Its times are put back on the trial's axis (the analysis counts
//! from its first sample) before it is scored against the trial's VICON
//! reference.

use std::fmt::Write;

use siana_cli::input;
use siana_core::calibration::rest::{detect_rest, RestSettings};
use siana_core::metrics::StrideBoundary;
use siana_core::pipeline::Method;
use siana_core::sensor::ImuSeries;
use siana_lab::eval::pool::Dataset;
use siana_lab::eval::stats::{mean_bias, rmse, PairedValue};
use siana_lab::eval::{evaluate, AnalysisJson, EvaluationSettings, Metric, ReferenceFormat};

use crate::folds::fold_of;
use crate::targets::pairs_where;
use crate::trials::{analysis_json_of, Trial};

/// Kept after the rest before the cut starts, s (the rest's end is found
/// to a still-test window; this keeps its last window out).
const AFTER_REST_S: f64 = 0.5;

/// One trial with its rest cut off.
pub struct NoRestRun {
    pub fold: String,
    pub dataset: Dataset,
    /// Stride length pairs of the reference strides inside the cut: the
    /// whole trial's analysis, and the cut's.
    pub with_rest: Vec<PairedValue>,
    pub without_rest: Vec<PairedValue>,
    /// The cut's `calibration.rest_source` (`gait` when nothing still was
    /// left), or the analysis's error.
    pub source: String,
}

/// The first still run of the rest detector's length anywhere in `series`.
fn first_still_run(series: &ImuSeries) -> Option<(usize, usize)> {
    let settings = RestSettings {
        max_start_s: series.len() as f64 / series.sample_rate_hz,
        ..RestSettings::default()
    };
    detect_rest(series, &settings)
        .ok()
        .map(|r| (r.start, r.end))
}

/// `analysis`'s times moved by `t0_s` (its events and strides; the other
/// `_s` fields are durations).
fn shifted(mut analysis: AnalysisJson, t0_s: f64) -> AnalysisJson {
    let e = &mut analysis.events;
    for times in [
        &mut e.right_initial_contact_s,
        &mut e.right_toe_off_s,
        &mut e.left_initial_contact_s,
        &mut e.left_toe_off_s,
    ] {
        times.iter_mut().for_each(|t| *t += t0_s);
    }
    for s in &mut analysis.strides {
        s.start_s += t0_s;
        s.end_s += t0_s;
    }
    analysis
}

/// Every PyShoe gait trial of `real` with its rest cut off, the default
/// method `method` with mid-stance strides.
pub fn runs(
    real: &[Trial],
    method: Method,
    settings: &EvaluationSettings,
) -> anyhow::Result<Vec<NoRestRun>> {
    let mut out = Vec::new();
    for trial in real
        .iter()
        .filter(|t| t.reference.format == ReferenceFormat::Pyshoe)
    {
        let Some(dataset) = Dataset::of_reference(&trial.reference) else {
            continue;
        };
        let series = input::load(&trial.path, &trial.frame)?;
        let fs = series.sample_rate_hz;
        let Some((_, rest_end)) = first_still_run(&series) else {
            continue;
        };
        let from = rest_end + (AFTER_REST_S * fs) as usize;
        if from >= series.len() {
            continue;
        }
        let tail = series.samples(from..series.len());
        let to = from + first_still_run(&tail).map_or(tail.len(), |(s, _)| s);
        let (t_from, t_to) = (from as f64 / fs, to as f64 / fs);
        let inside = |i: usize| {
            trial
                .reference
                .strides
                .get(i)
                .is_some_and(|s| s.record.start_s >= t_from && s.record.end_s <= t_to)
        };
        // A cut with no reference stride in it (the trial's still runs
        // follow each other) says nothing.
        if !(0..trial.reference.strides.len()).any(inside) {
            continue;
        }
        let whole = analysis_json_of(&series, trial, method, StrideBoundary::MidStance, None)?;
        let e = evaluate(&whole, &trial.reference, settings)?;
        let with_rest = pairs_where(&e, &whole, &trial.reference, Metric::StrideLengthM, inside);
        let cut = series.samples(from..to);
        let (without_rest, source) =
            match analysis_json_of(&cut, trial, method, StrideBoundary::MidStance, None) {
                Ok(a) => {
                    let source = a.calibration["rest_source"]
                        .as_str()
                        .unwrap_or("?")
                        .to_string();
                    let a = shifted(a, t_from);
                    let e = evaluate(&a, &trial.reference, settings)?;
                    let p = pairs_where(&e, &a, &trial.reference, Metric::StrideLengthM, inside);
                    (p, source)
                }
                Err(err) => (Vec::new(), format!("refused: {err:#}")),
            };
        out.push(NoRestRun {
            fold: fold_of(&trial.name, dataset),
            dataset,
            with_rest,
            without_rest,
            source,
        });
    }
    Ok(out)
}

/// The section, per recording day and kind.
pub fn render(runs: &[NoRestRun]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## No rest: the PyShoe trials with their rest cut off\n");
    let _ = writeln!(
        s,
        "Every PyShoe gait trial with a reference stride between its still runs, analysed from {AFTER_REST_S} s after its rest to the first still run of 0.5 s after it (none is left: the analysis calibrates from the gait, `calibration::gait`, and its trajectory runs both ways from the first stance, `strides::start`), its times put back on the trial's axis; the same reference strides inside the cut, scored against the trial analysed whole (default method, mid-stance strides, every matched stride: VICON holds not removed). Issue 18 asks for strides within 2 % of the truth without a rest; a day's bias here is that comparison on real strides.\n"
    );
    let _ = writeln!(
        s,
        "| fold | kind | trials (calibrated from the gait) | n with / without the rest | with the rest: RMSE / bias | without: RMSE / bias |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|");
    let mut keys: Vec<(String, bool)> = runs
        .iter()
        .map(|r| (r.fold.clone(), r.dataset == Dataset::PyshoeJogging))
        .collect();
    keys.sort();
    keys.dedup();
    let cm = |p: &[PairedValue]| match (rmse(p), mean_bias(p)) {
        (Some(r), Some(b)) => format!("{:.1} / {:.1} cm", 100.0 * r, 100.0 * b),
        _ => "—".into(),
    };
    for (fold, jogging) in keys {
        let of: Vec<&NoRestRun> = runs
            .iter()
            .filter(|r| r.fold == fold && (r.dataset == Dataset::PyshoeJogging) == jogging)
            .collect();
        let with: Vec<PairedValue> = of.iter().flat_map(|r| r.with_rest.clone()).collect();
        let without: Vec<PairedValue> = of.iter().flat_map(|r| r.without_rest.clone()).collect();
        let gait = of.iter().filter(|r| r.source == "gait").count();
        let _ = writeln!(
            s,
            "| {fold} | {} | {} ({gait}) | {} / {} | {} | {} |",
            if jogging { "jogging" } else { "walking" },
            of.len(),
            with.len(),
            without.len(),
            cm(&with),
            cm(&without)
        );
    }
    let _ = writeln!(
        s,
        "\nThe gyro offset across gravity comes from the strides' velocity closure (`calibration::gait_closure`: every stride's specific force, turned by the gyroscope into one frame, integrates to the same gravity between two still mid-stances), which assumes nothing of the foot's attitude at mid-stance; the tilt closure it replaced (consecutive mid-stances equally level) was measured at commit 9802502 with the same cut: 2017-11-22 walking 1.8 / -0.4 cm, 2017-11-27 jogging 4.9 / -2.9 cm, 2017-12-15 walking 3.5 / -1.7 cm, 2017-12-15 jogging 9.3 / -3.5 cm. The jogging days, whose running foot is not level at mid-stance, move 0.6 and 2.2 cm nearer; the walking days 0.2 cm further: a walking foot is flat at mid-stance, where the tilt closure is already exact and the velocity closure adds the noise of the sensor's speed at mid-stance (a rolling foot's, ≈ 0.1 m/s). The rule was chosen on the bundled jog (2017-11-27-11-14-03 cut to 1.9–11.5 s, issue 18); 2017-12-15 is the day it was not designed on."
    );
    let refused: Vec<&NoRestRun> = runs
        .iter()
        .filter(|r| r.source.starts_with("refused"))
        .collect();
    if !refused.is_empty() {
        let _ = writeln!(s, "\nRefused without their rest:\n");
        for r in refused {
            let short: String = r.source.chars().take(300).collect();
            let _ = writeln!(
                s,
                "- {} ({}): {short}",
                r.fold,
                if r.dataset == Dataset::PyshoeJogging {
                    "jogging"
                } else {
                    "walking"
                }
            );
        }
    }
    s.push('\n');
    s
}
