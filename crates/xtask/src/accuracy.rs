//! `cargo xtask accuracy`: regenerates docs/accuracy.md — every method on
//! every shared trial with a reference and on a fixed simulator suite,
//! through the same JSON contract `siana analyze --json` writes and
//! `siana evaluate` reads.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::Context;
use siana_cli::atomic::write_atomic;
use siana_cli::error::UsageError;
use siana_cli::input;
use siana_core::metrics::StrideBoundary;
use siana_core::pipeline::{Method, PipelineSettings, TrajectoryMethod};
use siana_core::sensor::ImuSeries;
use siana_core::strides::clipping::ExcessPrior;
use siana_lab::eval::pool::{Dataset, TrialEvaluation};
use siana_lab::eval::stats::PairedValue;
use siana_lab::eval::Metric;
use siana_lab::eval::{evaluate, AnalysisJson, EvaluationSettings, Reference};
use siana_lab::report::{bland_altman_plots, render_accuracy_markdown_with_targets, ReportMeta};

use crate::cli::AccuracyArgs;
use crate::folds::{self, fold_of, ClipRun, FAST_M_S};
use crate::lever::{self, LeverAlignment};
use crate::rate;
use crate::target_table::{render_targets, TargetInputs};
use crate::targets::{
    hold_edge_jumps, pairs_against, pairs_where, same_interval_speed_pairs, stride_rule,
    stride_rule_where, strides_with_holds, track_mean_speed, unsplit_mean_speed_pairs, vicon_holds,
    NonGaitTrial,
};
use crate::trials::{
    analysis_json, analysis_json_of, analysis_json_with, non_gait_trials, real_trials,
    simulator_suite, Trial,
};
use crate::uncertainty::{sd_pairs, RealPair, SdPair};

/// The issue-4 targets of the default method: its mid-stance strides on
/// the real data, the stride-detection rule, the non-gait recordings.
fn targets(
    real: &[Trial],
    non_gait: &[Trial],
    initial_contact: &[TrialEvaluation],
    settings: &EvaluationSettings,
) -> anyhow::Result<TargetInputs> {
    let method = DEFAULT_METHOD;
    let mut out = TargetInputs {
        method: method.name().to_string(),
        initial_contact: initial_contact.to_vec(),
        ..TargetInputs::default()
    };
    for trial in real {
        // The recording, read once for every use below.
        let series = input::load(&trial.path, &trial.frame)?;
        let analysis = analysis_json_of(
            &series,
            trial,
            method,
            StrideBoundary::MidStance,
            Some(70.0),
        )?;
        out.rules.push(stride_rule(&analysis, &trial.reference));
        let evaluation = evaluate(&analysis, &trial.reference, settings)
            .with_context(|| format!("evaluating {}", trial.name))?;
        let dataset = Dataset::of_reference(&trial.reference)
            .with_context(|| format!("{}: reference has no dataset", trial.name))?;
        if trial.reference.format == siana_lab::eval::ReferenceFormat::Pyshoe {
            out.unsplit_speed.extend(
                unsplit_mean_speed_pairs(&evaluation, &analysis, &trial.reference)
                    .into_iter()
                    .map(|p| (dataset, p)),
            );
            let track = read_vicon(trial)?;
            let holds = match &track {
                Some(track) => holds_of(&series, track),
                None => Vec::new(),
            };
            if let Some((times, pos)) = &track {
                out.hold_jumps_m.extend(hold_edge_jumps(times, pos, &holds));
            }
            let held = strides_with_holds(&trial.reference, &holds);
            let unheld = |i: usize| !held.get(i).copied().unwrap_or(false);
            if let Some((times, pos)) = &track {
                // The reported speed against the track over the stride's own
                // ends (reference strides without a hold). The track is read
                // at the two ends only, so a pair is left out only when an
                // end is held: inside a hold or before the row after it,
                // which the interpolation there blends with the held one.
                let held_at = |t: f64| {
                    holds.iter().any(|&(ha, hb)| {
                        let after = times.get(times.partition_point(|&x| x <= hb));
                        ha <= t && after.is_none_or(|&r| t < r)
                    })
                };
                let truth = |a: f64, b: f64| {
                    (!held_at(a) && !held_at(b))
                        .then(|| track_mean_speed(times, pos, a, b))
                        .flatten()
                };
                out.same_interval_speed.extend(
                    same_interval_speed_pairs(&evaluation, &analysis, unheld, truth)
                        .into_iter()
                        .map(|p| (dataset, p)),
                );
            }
            let mut lever_changes: Option<Vec<Option<f64>>> = None;
            if let Some(track) = &track {
                let settings = PipelineSettings::for_method(method);
                match aligned_strides(trial, &series, track, &settings)? {
                    Ok(aligned) => {
                        out.alignments.push((dataset, aligned.alignment));
                        lever_changes = Some(aligned.length_change_m.clone());
                        let r = &trial.reference.strides;
                        // Per reference stride without a VICON hold,
                        // matched or not: both read the reference's own
                        // instants.
                        for (values, sink) in [
                            (&aligned.speeds.window_m_s, &mut out.window_speed),
                            (&aligned.speeds.recut_m_s, &mut out.recut_speed),
                        ] {
                            sink.extend(r.iter().zip(values).enumerate().filter_map(
                                |(i, (s, v))| {
                                    unheld(i).then_some(())?;
                                    Some((
                                        dataset,
                                        PairedValue {
                                            detected: (*v)?,
                                            reference: s.record.mean_speed_m_s?,
                                        },
                                    ))
                                },
                            ));
                        }
                        for (metric, sink, value) in [
                            (
                                Metric::VerticalOscillationM,
                                &mut out.aligned_height,
                                &aligned.max_height_m,
                            ),
                            (
                                Metric::StrideLengthM,
                                &mut out.aligned_length,
                                &aligned.length_change_m,
                            ),
                        ] {
                            let pairs = pairs_against(&evaluation, &analysis, metric, |i| {
                                // Heights are a target: real tracks only.
                                if metric == Metric::VerticalOscillationM && !unheld(i) {
                                    return None;
                                }
                                let v = value.get(i).copied().flatten()?;
                                // Heights are the moved track's own; lengths
                                // keep the CSV's and add the change.
                                Some(match metric {
                                    Metric::StrideLengthM => r.get(i)?.record.stride_length_m? + v,
                                    _ => v,
                                })
                            });
                            sink.extend(pairs.into_iter().map(|p| (dataset, p)));
                        }
                    }
                    Err(why) => out.alignment_skipped.push(format!("{}: {why}", trial.name)),
                }
            }
            let length = pairs_where(
                &evaluation,
                &analysis,
                &trial.reference,
                Metric::StrideLengthM,
                unheld,
            );
            let fast = pairs_where(
                &evaluation,
                &analysis,
                &trial.reference,
                Metric::StrideLengthM,
                |i| unheld(i) && is_fast(&trial.reference, i),
            );
            let fold = fold_of(&trial.name, dataset);
            out.folds.add_length(&fold, dataset, &length, &fast);
            // The per-day diagnosis: the same strides with the facts it
            // splits by.
            let kind = match dataset {
                Dataset::PyshoeJogging => folds::Kind::Jogging,
                _ => folds::Kind::Walking,
            };
            let spike_in = |a: f64, b: f64| {
                track.as_ref().is_some_and(|(times, pos)| {
                    times.windows(2).zip(pos.windows(2)).any(|(t, p)| {
                        let dt = t[1] - t[0];
                        let d = ((p[1][0] - p[0][0]).powi(2)
                            + (p[1][1] - p[0][1]).powi(2)
                            + (p[1][2] - p[0][2]).powi(2))
                        .sqrt();
                        a <= t[1] && t[1] < b && dt > 0.0 && d / dt > lever::SPIKE_M_S
                    })
                })
            };
            let rs = &trial.reference.strides;
            let diagnostics = evaluation.strides.pairs.iter().filter_map(|p| {
                let i = p.reference_index;
                unheld(i).then_some(())?;
                let r = &rs.get(i)?.record;
                Some(folds::DayDiagnostic {
                    kind,
                    pair: PairedValue {
                        detected: analysis.strides.get(p.detected_index)?.stride_length_m?,
                        reference: r.stride_length_m?,
                    },
                    speed_m_s: r.mean_speed_m_s,
                    lever_change_m: lever_changes
                        .as_ref()
                        .and_then(|c| c.get(i).copied().flatten()),
                    track_spike: spike_in(r.start_s, r.end_s),
                })
            });
            out.folds
                .diagnostics
                .entry(fold.clone())
                .or_default()
                .extend(diagnostics);
            // The SD's calibration: our errors with what moves the
            // reference off our interval, each from the track.
            let r = &trial.reference.strides;
            let speed = |i: usize| r.get(i)?.record.mean_speed_m_s;
            let mut real = sd_pairs(&analysis, &evaluation, &trial.reference, unheld, speed);
            for (_, _, p) in &mut real {
                p.recording = Some(crate::uncertainty::recording_id(&trial.name));
            }
            let displacement = |a: f64, b: f64| {
                let (times, pos) = track.as_ref()?;
                Some(track_mean_speed(times, pos, a, b)? * (b - a))
            };
            out.uncertainty
                .real
                .entry(fold.clone())
                .or_default()
                .extend(real.into_iter().map(|(d, i, pair)| {
                    let ours = &analysis.strides[d];
                    let theirs = &r[i].record;
                    RealPair {
                        pair,
                        lever_m: lever_changes
                            .as_ref()
                            .and_then(|l| l.get(i).copied().flatten()),
                        instants_m: displacement(ours.start_s, ours.end_s)
                            .zip(displacement(theirs.start_s, theirs.end_s))
                            .map(|(a, b)| a - b),
                    }
                }));
            if let Some((times, pos)) = &track {
                out.uncertainty
                    .noise
                    .point_sd_m
                    .extend(still_track_sd_m(times, pos));
            }
            // The same strides under an alternative clipping rule: all and
            // the fast ones, without VICON holds.
            let alternative = |alt: &PipelineSettings, what: &str| -> anyhow::Result<_> {
                let json = analysis_json_with(&series, trial, method, alt)?;
                let eval = evaluate(&json, &trial.reference, settings)
                    .with_context(|| format!("evaluating {} ({what})", trial.name))?;
                let pairs = |keep: &dyn Fn(usize) -> bool| {
                    pairs_where(&eval, &json, &trial.reference, Metric::StrideLengthM, keep)
                };
                Ok((
                    pairs(&unheld),
                    pairs(&|i| unheld(i) && is_fast(&trial.reference, i)),
                ))
            };
            // Restored by shape, the rule physics is compared with (the
            // before/after table).
            let (all, fast) = alternative(&shape_declipping(), "shape declipping")?;
            out.folds.add_previous(&fold, dataset, &all, &fast);
            // The clipping excess's previous prior (before/after table).
            let (all, fast) = alternative(&bound_prior(), "the previous clipping prior")?;
            out.folds.add_bound_prior(&fold, dataset, &all, &fast);
            // The previous stance pivot height (before/after table).
            let (all, fast) = alternative(&previous_pivot(), "the previous pivot height")?;
            out.folds.add_previous_pivot(&fold, dataset, &all, &fast);
            out.unheld_length
                .extend(length.into_iter().map(|p| (dataset, p)));
            let rule = stride_rule_where(&analysis, &trial.reference, unheld);
            out.folds.add_rule(&fold, rule);
            out.rules_unheld.push(rule);
        } else {
            let rule = stride_rule(&analysis, &trial.reference);
            let fold = fold_of(&trial.name, dataset);
            let length = pairs_where(
                &evaluation,
                &analysis,
                &trial.reference,
                Metric::StrideLengthM,
                |_| true,
            );
            out.folds.add_length(&fold, dataset, &length, &[]);
            out.folds.add_rule(&fold, rule);
            out.rules_unheld.push(rule);
        }
        out.mid_stance.push(TrialEvaluation {
            dataset,
            method: method.name().to_string(),
            trial: trial.name.clone(),
            evaluation,
        });
        // The same trial at half its rate (a slower IMU, `rate`).
        let slow = rate::half_rate(&series)
            .map_err(|e| UsageError(format!("{}: {e}", trial.path.display())))?;
        let analysis = analysis_json_of(&slow, trial, method, StrideBoundary::MidStance, None)?;
        out.half_rate.push(TrialEvaluation {
            dataset,
            method: method.name().to_string(),
            trial: trial.name.clone(),
            evaluation: evaluate(&analysis, &trial.reference, settings)
                .with_context(|| format!("evaluating {} at half rate", trial.name))?,
        });
    }
    // The simulator as a fold of its own (strides landing to landing).
    for te in initial_contact.iter().filter(|t| t.method == method.name()) {
        if let Dataset::Simulator { speed_m_s } = te.dataset {
            let groups = siana_lab::eval::pool::pool(std::slice::from_ref(te));
            let length: Vec<PairedValue> = groups
                .iter()
                .flat_map(|g| g.metrics.iter())
                .filter(|m| m.metric == Metric::StrideLengthM)
                .flat_map(|m| m.pairs.iter().copied())
                .collect();
            let fast = if speed_m_s >= FAST_M_S {
                length.clone()
            } else {
                Vec::new()
            };
            out.folds
                .add_length(&fold_of(&te.trial, te.dataset), te.dataset, &length, &fast);
        }
    }
    out.folds.clipping = clipping_runs(real, settings)?;
    for trial in non_gait {
        // Mid-stance strides, as the reference's own stride rule times them
        // (the same strides as landing to landing, cut elsewhere).
        let analysis = analysis_json(trial, method, StrideBoundary::MidStance, None)?;
        out.non_gait.push(NonGaitTrial::of(&trial.name, &analysis));
    }
    Ok(out)
}

/// The white noise of a track's horizontal position, m: over its first
/// second (each PyShoe trial starts with 1–9 s standing still, data
/// README), the RMS second difference over √6 (white noise of SD σ has
/// second differences of SD √6 σ; a slow weight shift, which some trials
/// have there, adds almost nothing at 200 Hz), both axes pooled. The raw
/// track's: the reference's 10 Hz low-pass lowers it further.
fn still_track_sd_m(times: &[f64], pos: &[[f64; 3]]) -> Option<f64> {
    let t0 = *times.first()?;
    let still: Vec<&[f64; 3]> = times
        .iter()
        .zip(pos)
        .take_while(|(t, _)| **t < t0 + 1.0)
        .map(|(_, p)| p)
        .collect();
    let second: Vec<f64> = still
        .windows(3)
        .flat_map(|w| (0..2).map(move |axis| w[2][axis] - 2.0 * w[1][axis] + w[0][axis]))
        .filter(|d| d.is_finite())
        .collect();
    if second.len() < 20 {
        return None;
    }
    let ms = second.iter().map(|d| d * d).sum::<f64>() / second.len() as f64;
    Some((ms / 6.0).sqrt())
}

/// The default method's mid-stance settings with gyroscope clipping
/// restored by shape (`strides::declip`) instead of physics, for the
/// report's before/after table.
fn shape_declipping() -> PipelineSettings {
    let mut settings = PipelineSettings::for_method(DEFAULT_METHOD);
    settings.strides.boundary = StrideBoundary::MidStance;
    if let TrajectoryMethod::Kalman(k) = &mut settings.strides.trajectory {
        k.declip.enabled = true;
        k.clipping.enabled = false;
    }
    settings
}

/// The default method's mid-stance settings with the clipping excess's
/// previous prior (`ExcessPrior::Bound`: zero mean, SD the flanks' bound,
/// not held under it), for the report's before/after table of the prior.
fn bound_prior() -> PipelineSettings {
    let mut settings = PipelineSettings::for_method(DEFAULT_METHOD);
    settings.strides.boundary = StrideBoundary::MidStance;
    if let TrajectoryMethod::Kalman(k) = &mut settings.strides.trajectory {
        k.clipping.prior = ExcessPrior::Bound;
    }
    settings
}

/// The default method's mid-stance settings with the stance pivot height
/// before it was measured with VICON (`folds::PREVIOUS_PIVOT_HEIGHT_M`),
/// for the report's before/after table of the pivot height.
fn previous_pivot() -> PipelineSettings {
    let mut settings = PipelineSettings::for_method(DEFAULT_METHOD);
    settings.strides.boundary = StrideBoundary::MidStance;
    if let TrajectoryMethod::Kalman(k) = &mut settings.strides.trajectory {
        k.pivot_height_m = crate::folds::PREVIOUS_PIVOT_HEIGHT_M;
    }
    settings
}

/// Whether reference stride `i` is at least [`FAST_M_S`] (its mean speed).
fn is_fast(reference: &Reference, i: usize) -> bool {
    reference
        .strides
        .get(i)
        .and_then(|s| s.record.mean_speed_m_s)
        .is_some_and(|v| v >= FAST_M_S)
}

/// The gyroscope clipping levels of the report's test, rad/s (±300, ±400,
/// ±500 °/s).
const CLIP_LEVELS_RAD_S: [f64; 3] = [5.2, 7.0, 8.7];

/// The clipping test ([`crate::folds::render_clipping`]): every
/// PyShoe gait trial with its gyroscope clamped at each level, against the
/// same trial unclipped (default method, mid-stance strides, the full
/// scale found in the data).
fn clipping_runs(real: &[Trial], settings: &EvaluationSettings) -> anyhow::Result<Vec<ClipRun>> {
    let mut runs = Vec::new();
    for trial in real
        .iter()
        .filter(|t| t.reference.format == siana_lab::eval::ReferenceFormat::Pyshoe)
    {
        let series = input::load(&trial.path, &trial.frame)?;
        let Some(dataset) = Dataset::of_reference(&trial.reference) else {
            continue;
        };
        let base = analysis_json_of(
            &series,
            trial,
            DEFAULT_METHOD,
            StrideBoundary::MidStance,
            None,
        )?;
        for level in CLIP_LEVELS_RAD_S {
            let mut clipped = series.clone();
            for w in &mut clipped.gyr_rad_s {
                w.0 = w.0.map(|v| v.clamp(-level, level));
            }
            let a = analysis_json_of(
                &clipped,
                trial,
                DEFAULT_METHOD,
                StrideBoundary::MidStance,
                None,
            )?;
            let evaluation = evaluate(&a, &trial.reference, settings)
                .with_context(|| format!("evaluating {} clipped", trial.name))?;
            let length = pairs_where(
                &evaluation,
                &a,
                &trial.reference,
                Metric::StrideLengthM,
                |_| true,
            );
            let count = |j: &AnalysisJson| j.summary.stride_count.unwrap_or(0);
            let distance = |j: &AnalysisJson| j.summary.distance_m.unwrap_or(0.0);
            runs.push(ClipRun {
                trial: trial.name.clone(),
                fold: fold_of(&trial.name, dataset),
                level_rad_s: level,
                strides: (count(&base), count(&a)),
                distance_m: (distance(&base), distance(&a)),
                length,
            });
        }
    }
    Ok(runs)
}

/// A VICON track: times, s, and positions, m.
pub(crate) type Track = (Vec<f64>, Vec<[f64; 3]>);

/// A PyShoe trial's VICON track (TRIAL.vicon.csv beside the recording),
/// or `None` when there is none.
pub(crate) fn read_vicon(trial: &Trial) -> anyhow::Result<Option<Track>> {
    let Some(stem) = trial.path.to_str().and_then(|p| p.strip_suffix(".csv")) else {
        return Ok(None);
    };
    let vicon = PathBuf::from(format!("{stem}.vicon.csv"));
    let Ok(text) = std::fs::read_to_string(&vicon) else {
        return Ok(None);
    };
    let (mut times, mut pos) = (Vec::new(), Vec::new());
    for (n, line) in text.lines().enumerate().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .map(|f| f.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{}: line {}", vicon.display(), n + 1))?;
        let [t, x, y, z] = v[..] else {
            anyhow::bail!(
                "{}: line {}: expected time_s,x_m,y_m,z_m",
                vicon.display(),
                n + 1
            );
        };
        times.push(t);
        pos.push([x, y, z]);
    }
    Ok(Some((times, pos)))
}

/// Where a PyShoe trial's VICON track holds still while the IMU turns
/// ([`vicon_holds`]).
pub(crate) fn holds_of(series: &ImuSeries, (times, pos): &Track) -> Vec<(f64, f64)> {
    let fs = series.sample_rate_hz;
    let rate_at = |t: f64| {
        let k = (t * fs).round();
        (k >= 0.0)
            .then(|| series.gyr_rad_s.get(k as usize).map(|w| w.norm()))
            .flatten()
    };
    vicon_holds(times, pos, rate_at)
}

/// A trial's lever-arm fit (all strides) and, per reference stride, what
/// the track moved to the accelerometer gives with held-out arms.
pub(crate) struct Aligned {
    pub(crate) alignment: LeverAlignment,
    /// Max foot height of the moved track, m.
    max_height_m: Vec<Option<f64>>,
    /// Change of the horizontal stride length, m ([`lever::length_changes`]).
    pub(crate) length_change_m: Vec<Option<f64>>,
    /// Per reference stride: the trajectory's mean speed over the
    /// reference's own instants, and the reference's recut at VICON's
    /// slowest instants ([`lever::speed_checks`]).
    speeds: lever::SpeedChecks,
}

/// The lever-arm fit of a PyShoe track and, per reference stride, the max
/// foot height and the stride-length change of the track moved to the
/// accelerometer ([`lever`]). Each stride is moved by the arm fitted on
/// the other strides (even on odd, odd on even), so no stride shapes the
/// arm it is measured with. `Ok(Err(reason))` when the track cannot be
/// used: its rows are not the recording's instants (data README), or a
/// fit fails.
pub(crate) fn aligned_strides(
    trial: &Trial,
    series: &ImuSeries,
    track: &Track,
    settings: &PipelineSettings,
) -> anyhow::Result<Result<Aligned, String>> {
    let fs = series.sample_rate_hz;
    let (times, positions) = track;
    if let Some(k) = (0..times.len()).find(|&k| (times[k] - k as f64 / fs).abs() > 0.5 / fs) {
        return Ok(Err(format!(
            "track row {} is at {} s, not the recording's sample instant",
            k + 2,
            times[k]
        )));
    }
    let kinematics = lever::kinematics_of(series, settings)
        .with_context(|| format!("{}: attitude for the lever-arm fit", trial.path.display()))?;
    let imu = kinematics.view();
    let strides = &trial.reference.strides;
    let spans: Vec<(f64, f64)> = strides
        .iter()
        .map(|s| (s.record.start_s, s.record.end_s))
        .collect();
    // Which reference stride (its parity) each sample lies in.
    let mut parity: Vec<Option<usize>> = vec![None; series.len()];
    for (i, &(start, end)) in spans.iter().enumerate() {
        let a = ((start * fs).round().max(0.0) as usize).min(parity.len());
        let b = ((end * fs).round().max(0.0) as usize + 1).min(parity.len());
        if a < b {
            parity[a..b].iter_mut().for_each(|p| *p = Some(i % 2));
        }
    }
    let Some(alignment) = lever::fit(positions, &imu) else {
        return Ok(Err("no lever-arm fit".into()));
    };
    // Per parity of the scored stride: its height track and length changes.
    let mut moved = Vec::with_capacity(2);
    for held_out in 0..2 {
        let fitted_on = 1 - held_out;
        let Some(a) = lever::fit_where(positions, &imu, |k| parity[k] == Some(fitted_on)) else {
            return Ok(Err(format!(
                "no lever-arm fit on the strides of parity {fitted_on}"
            )));
        };
        let Some(height) = lever::sensor_height(positions, &imu, &a) else {
            return Ok(Err("the moved track is not finite".into()));
        };
        let lengths = lever::length_changes(positions, &kinematics, &a, &spans)
            .unwrap_or_else(|| vec![None; spans.len()]);
        moved.push((height, lengths));
    }
    let max_height_m = spans
        .iter()
        .enumerate()
        .map(|(i, &(start, end))| lever::max_height_m(&moved[i % 2].0, fs, start, end))
        .collect();
    let length_change_m = (0..spans.len()).map(|i| moved[i % 2].1[i]).collect();
    let still: Vec<lever::StillStride> = strides
        .iter()
        .enumerate()
        .map(|(i, s)| {
            // A stride without still edges reads NaN: no recut speed.
            let (still_end_s, next_still_start_s) = trial
                .reference
                .still_edges(i)
                .unwrap_or((f64::NAN, f64::NAN));
            lever::StillStride {
                start_s: s.record.start_s,
                end_s: s.record.end_s,
                still_end_s,
                next_still_start_s,
            }
        })
        .collect();
    let speeds = lever::speed_checks(positions, &kinematics.position_m, fs, &still);
    Ok(Ok(Aligned {
        alignment,
        max_height_m,
        length_change_m,
        speeds,
    }))
}

/// The report's cross-validation sections (issue 17), appended after the
/// others: per recording day, what was chosen on what data, clipping.
fn cross_validation_sections(targets: &TargetInputs) -> String {
    let f = &targets.folds;
    let mut s = String::from("\n");
    s.push_str(&folds::render_per_day(f));
    s.push_str(&folds::render_day_diagnostics(f));
    s.push_str(&folds::render_chosen(f));
    s.push_str(&folds::render_clipping(&f.clipping));
    s
}

/// `siana analyze`'s default `--method` (siana-cli's cli.rs), whose
/// targets the report states.
pub(crate) const DEFAULT_METHOD: Method = Method::CycleKalman;

fn git_commit() -> String {
    let run = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match run(&["rev-parse", "--short=12", "HEAD"]) {
        Some(c) => {
            let dirty = run(&[
                "status",
                "--porcelain",
                "--untracked-files=no",
                "--",
                "crates",
            ])
            .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{c} (with uncommitted changes to crates/)")
            } else {
                c
            }
        }
        None => "unknown (not a git checkout)".to_string(),
    }
}

pub fn run(args: &AccuracyArgs) -> anyhow::Result<()> {
    let data = match &args.data {
        Some(d) => Some(d.clone()),
        None => siana_lab::data::data_dir(),
    };
    let mut trials = Vec::new();
    let mut non_gait = Vec::new();
    match &data {
        Some(d) if d.is_dir() => {
            trials.extend(real_trials(d)?);
            non_gait = non_gait_trials(d)?;
        }
        Some(d) => {
            return Err(UsageError(format!("--data {}: not a directory", d.display())).into())
        }
        None => {
            if args.check {
                return Err(UsageError(
                    "cannot check docs/accuracy.md: the shared recordings it covers were not found (--data DIR or SIANA_DATA_DIR)".into(),
                )
                .into());
            }
            if args.out == Path::new("docs/accuracy.md") {
                return Err(UsageError(
                    "the shared recordings were not found (--data DIR or SIANA_DATA_DIR): refusing to overwrite docs/accuracy.md with a simulator-only report; pass --out FILE for one".into(),
                )
                .into());
            }
            eprintln!(
                "note: no shared data found (--data DIR or SIANA_DATA_DIR): simulator suite only"
            );
        }
    }
    let sim_dir = args.work_dir.join("simulated");
    std::fs::create_dir_all(&sim_dir)
        .with_context(|| format!("cannot create {}", sim_dir.display()))?;
    trials.extend(simulator_suite(&sim_dir, &args.speeds, args.seeds)?);

    let settings = EvaluationSettings::default();
    let mut evaluations = Vec::new();
    let mut simulated_sd: Vec<SdPair> = Vec::new();
    let total = trials.len() * Method::ALL.len();
    let interactive = std::io::stderr().is_terminal();
    for method in Method::ALL {
        for trial in &trials {
            if interactive {
                eprint!(
                    "\r\x1b[Kaccuracy: {}/{} {} {}",
                    evaluations.len() + 1,
                    total,
                    method.name(),
                    trial.name
                );
            }
            let analysis =
                analysis_json(trial, method, StrideBoundary::InitialContact, Some(70.0))?;
            let evaluation = evaluate(&analysis, &trial.reference, &settings)
                .with_context(|| format!("evaluating {}", trial.name))?;
            let dataset = Dataset::of_reference(&trial.reference)
                .with_context(|| format!("{}: reference has no dataset", trial.name))?;
            if let (Dataset::Simulator { speed_m_s }, true) = (dataset, method == DEFAULT_METHOD) {
                let pairs = sd_pairs(
                    &analysis,
                    &evaluation,
                    &trial.reference,
                    |_| true,
                    |_| Some(speed_m_s),
                );
                let recording = Some(crate::uncertainty::recording_id(&trial.name));
                simulated_sd.extend(pairs.into_iter().map(|(_, _, p)| SdPair { recording, ..p }));
            }
            evaluations.push(TrialEvaluation {
                dataset,
                method: method.name().to_string(),
                trial: trial.name.clone(),
                evaluation,
            });
        }
    }
    if interactive {
        eprint!("\r\x1b[K");
    }
    // The report links the plots relative to its own directory.
    let out_dir = args.out.parent().unwrap_or(Path::new(""));
    let plot_dir = args
        .plots
        .as_ref()
        .map(|p| p.strip_prefix(out_dir).unwrap_or(p).display().to_string());
    let meta = ReportMeta {
        command: args.command_line(),
        git_commit: git_commit(),
        plot_dir: plot_dir.clone(),
    };
    let real: Vec<Trial> = trials
        .iter()
        .filter(|t| t.reference.format != siana_lab::eval::ReferenceFormat::Truth)
        .cloned()
        .collect();
    let mut targets = targets(&real, &non_gait, &evaluations, &settings)?;
    targets.uncertainty.simulator = simulated_sd;
    targets.uncertainty.drawn = drawn_sensor_pairs(&sim_dir, &args.speeds, &settings)?;
    let mut markdown =
        render_accuracy_markdown_with_targets(&evaluations, Some(&render_targets(&targets)), &meta);
    markdown.push_str(&cross_validation_sections(&targets));
    markdown.push_str(&crate::no_rest::render(&crate::no_rest::runs(
        &real,
        DEFAULT_METHOD,
        &settings,
    )?));
    let mut sweep_markdown = String::new();
    let mut sweep_plots = Vec::new();
    if args.sweep > 0 {
        let sweep_settings = crate::sweep::SweepSettings {
            recordings: args.sweep,
            rest: args.sweep_rest.map(|r| match r {
                crate::cli::SweepRest::Start => 0,
                crate::cli::SweepRest::None => 1,
            }),
            ..Default::default()
        };
        let sweep = crate::sweep::run(&sweep_settings, |done, total| {
            if interactive {
                eprint!("\r\x1b[Kaccuracy: simulator sweep {done}/{total}");
            }
        })?;
        if interactive {
            eprint!("\r\x1b[K");
        }
        targets.uncertainty.sweep = sweep.sd_pairs();
        targets.uncertainty.sweep_factors = &crate::sweep::FACTORS;
        sweep_markdown = sweep.markdown(plot_dir.as_deref());
        if args.plots.is_some() {
            sweep_plots = sweep.plots();
        }
        if let Some(path) = &args.sweep_csv {
            std::fs::write(path, sweep.csv())
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    markdown.push_str(&targets.uncertainty.markdown());
    markdown.push_str(&sweep_markdown);
    markdown.push_str(&running_dynamics_sections(data.as_deref())?);
    let mut files = vec![(args.out.clone(), markdown)];
    if let Some(dir) = &args.plots {
        let groups = siana_lab::eval::pool::pool(&evaluations);
        files.extend(
            bland_altman_plots(&groups)
                .into_iter()
                .chain(sweep_plots)
                .map(|(name, svg)| (dir.join(name), svg)),
        );
    }
    if args.check {
        return check(&files);
    }
    if let Some(dir) = &args.plots {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    for (path, text) in &files {
        write_atomic(path, text.as_bytes())?;
    }
    println!(
        "wrote {} and {} plots ({} trials × {} methods)",
        args.out.display(),
        files.len() - 1,
        trials.len(),
        Method::ALL.len()
    );
    Ok(())
}

/// The running dynamics' sections (issue 19), appended to the report: the
/// simulator check of `siana_lab::eval::dynamics` and, with the shared
/// data, the force-plate check of `siana_lab::eval::grf`.
fn running_dynamics_sections(data: Option<&Path>) -> anyhow::Result<String> {
    let mut o = String::from("\n");
    if let Some(grf) = data.map(|d| d.join("grf-treadmill")).filter(|d| d.is_dir()) {
        o.push_str(&siana_lab::eval::grf::grf_section(&grf).map_err(anyhow::Error::msg)?);
    }
    o.push_str(&siana_lab::eval::dynamics::simulator_section()?);
    Ok(o)
}

/// The line that names the commit: it differs between the commit a report
/// was generated from and the one that commits it, so `--check` skips it.
fn without_commit_line(text: &str) -> String {
    text.lines()
        .filter(|l| !l.contains("Produced from commit"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// `--check`: the committed report and plots must equal a fresh rendering.
fn check(files: &[(PathBuf, String)]) -> anyhow::Result<()> {
    let mut stale = Vec::new();
    for (path, fresh) in files {
        let on_disk = std::fs::read_to_string(path).unwrap_or_default();
        if without_commit_line(&on_disk) != without_commit_line(fresh) {
            stale.push(path.display().to_string());
        }
    }
    if stale.is_empty() {
        println!("accuracy report and {} plots are current", files.len() - 1);
        Ok(())
    } else {
        anyhow::bail!(
            "stale or missing (regenerate with `cargo xtask accuracy`): {}",
            stale.join(", ")
        )
    }
}

/// The default method's matched simulator strides with their SDs on
/// recordings whose sensors are drawn from the SD's sensor class
/// (`uncertainty::drawn_sensor`; section "Uncertainty of the stride length").
fn drawn_sensor_pairs(
    dir: &Path,
    speeds: &[f64],
    settings: &EvaluationSettings,
) -> anyhow::Result<Vec<SdPair>> {
    use crate::uncertainty::{drawn_sensor, DRAWN_SEEDS, DRAWN_STRIDES};
    let class = siana_core::strides::sensor_sd::SensorErrorClass::default();
    let trials = crate::trials::simulator_suite_with(dir, speeds, DRAWN_SEEDS, "drawn", |s| {
        s.strides = DRAWN_STRIDES;
        // One sensor per recording: the seed and the speed pick it.
        s.errors = drawn_sensor(&class, s.seed + 1000 * (s.speed_m_s * 10.0).round() as u64);
    })?;
    let mut pairs = Vec::new();
    for trial in &trials {
        let analysis = analysis_json(
            trial,
            DEFAULT_METHOD,
            StrideBoundary::InitialContact,
            Some(70.0),
        )?;
        let evaluation = evaluate(&analysis, &trial.reference, settings)
            .with_context(|| format!("evaluating {}", trial.name))?;
        let speed = match Dataset::of_reference(&trial.reference) {
            Some(Dataset::Simulator { speed_m_s }) => Some(speed_m_s),
            _ => None,
        };
        pairs.extend(
            sd_pairs(
                &analysis,
                &evaluation,
                &trial.reference,
                |_| true,
                |_| speed,
            )
            .into_iter()
            .map(|(_, _, p)| SdPair {
                recording: Some(crate::uncertainty::recording_id(&trial.name)),
                ..p
            }),
        );
    }
    Ok(pairs)
}
