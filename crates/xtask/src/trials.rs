//! The trials of the accuracy report: the shared recordings with a
//! reference, those without one, the fixed simulator suite, and each
//! analysed through the same JSON contract `siana analyze --json` writes.

use std::path::{Path, PathBuf};

use anyhow::Context;

use siana_cli::error::UsageError;
use siana_cli::input;
use siana_cli::output::{json::Json, Exporter, Report};
use siana_core::metrics::StrideBoundary;
use siana_core::pipeline::{analyze, Method, PipelineSettings};
use siana_core::sensor::{ImuSeries, SensorFrameSettings};
use siana_lab::data::{pyshoe_reference, pyshoe_trials};
use siana_lab::eval::{AnalysisJson, Reference};
use siana_lab::sim::{simulate, write_csv, write_truth_json, SimulationSettings};

/// One recording with its reference, ready to analyse.
#[derive(Clone)]
pub struct Trial {
    pub name: String,
    pub path: PathBuf,
    pub preset: &'static str,
    pub frame: SensorFrameSettings,
    pub reference: Reference,
}

/// Analyses one trial with one method and returns the JSON document, parsed
/// back through the evaluation side's reader (the public contract).
pub fn analysis_json(
    trial: &Trial,
    method: Method,
    boundary: StrideBoundary,
    mass_kg: Option<f64>,
) -> anyhow::Result<AnalysisJson> {
    let series = input::load(&trial.path, &trial.frame)?;
    analysis_json_of(&series, trial, method, boundary, mass_kg)
}

/// [`analysis_json`] of a series already loaded (or derived from the
/// trial's, as [`crate::rate::half_rate`]).
pub fn analysis_json_of(
    series: &ImuSeries,
    trial: &Trial,
    method: Method,
    boundary: StrideBoundary,
    mass_kg: Option<f64>,
) -> anyhow::Result<AnalysisJson> {
    let mut settings = PipelineSettings::for_method(method);
    settings.strides.boundary = boundary;
    settings.metrics.mass_kg = mass_kg;
    analysis_json_with(series, trial, method, &settings)
}

/// [`analysis_json_of`] with the pipeline's settings given (`method` names
/// them in the JSON).
pub fn analysis_json_with(
    series: &ImuSeries,
    trial: &Trial,
    method: Method,
    settings: &PipelineSettings,
) -> anyhow::Result<AnalysisJson> {
    let boundary = settings.strides.boundary;
    let analysis = analyze(series, settings, None, None, &mut ())
        .map_err(|e| UsageError(format!("{}: {e}", trial.path.display())))?;
    let path = trial.path.display().to_string();
    let report = Report {
        foot: input::Foot::Right,
        analysis: &analysis,
        input_path: &path,
        preset: trial.preset,
        samples: series.len(),
        method: method.name(),
        requested_boundary: boundary,
        leg_length_given: false,
        pose_calibration: None,
    };
    let bytes = Json.render(&report)?;
    let text = String::from_utf8(bytes)?;
    Ok(AnalysisJson::from_json_str(&text, &path)?)
}

pub fn real_trials(data: &Path) -> anyhow::Result<Vec<Trial>> {
    let mut trials = Vec::new();
    let gaitmap = data.join("gaitmap-walk");
    for (foot, other) in [("right_foot", "left_foot"), ("left_foot", "right_foot")] {
        let rec = gaitmap.join(format!("{foot}.csv"));
        let reference = gaitmap.join(format!("{foot}.reference.csv"));
        let other_reference = gaitmap.join(format!("{other}.reference.csv"));
        if rec.is_file() && reference.is_file() {
            trials.push(Trial {
                name: format!("gaitmap-walk/{foot}"),
                path: rec,
                preset: "gaitmap",
                frame: SensorFrameSettings::GAITMAP,
                reference: Reference::from_gaitmap_csv(
                    &reference,
                    Some(&other_reference)
                        .filter(|p| p.is_file())
                        .map(|p| p.as_path()),
                )?,
            });
        }
    }
    for rec in pyshoe_trials(data) {
        if let Some(reference) = pyshoe_reference(&rec) {
            let stem = rec
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            trials.push(Trial {
                name: format!("pyshoe-vicon/{stem}"),
                path: rec,
                preset: "pyshoe",
                frame: SensorFrameSettings::PYSHOE,
                reference: Reference::from_pyshoe_csv(&reference)?,
            });
        }
    }
    Ok(trials)
}

/// The pyshoe recordings without a reference (crawling, shuffling, broken
/// tracks): must not invent strides.
pub fn non_gait_trials(data: &Path) -> anyhow::Result<Vec<Trial>> {
    // No reference strides: an empty pyshoe reference (the header only).
    let none = Reference::from_pyshoe_csv_str(
        "stride_start_s,stride_end_s,still_end_s,next_still_start_s,stride_length_m,max_foot_height_m,mean_speed_m_s\n",
        "no reference",
    )?;
    Ok(pyshoe_trials(data)
        .into_iter()
        .filter(|rec| pyshoe_reference(rec).is_none())
        .map(|rec| Trial {
            name: format!(
                "pyshoe-vicon/{}",
                rec.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            ),
            path: rec,
            preset: "pyshoe",
            frame: SensorFrameSettings::PYSHOE,
            reference: none.clone(),
        })
        .collect())
}

/// The report's fixed simulator suite: each speed × `seeds` seeds, 40
/// strides, device format (siana preset, 400 Hz), written into `dir` as
/// `siana simulate` writes a recording (PREFIX.csv, PREFIX.truth.json).
pub fn simulator_suite(dir: &Path, speeds: &[f64], seeds: u64) -> anyhow::Result<Vec<Trial>> {
    simulator_suite_with(dir, speeds, seeds, "sim", |_| {})
}

/// [`simulator_suite`] with each recording's settings edited by `edit`
/// (after speed, strides, seed and rate are set) and named `{prefix}-…`.
pub fn simulator_suite_with(
    dir: &Path,
    speeds: &[f64],
    seeds: u64,
    prefix: &str,
    edit: impl Fn(&mut SimulationSettings),
) -> anyhow::Result<Vec<Trial>> {
    let frame = SensorFrameSettings::SIANA;
    let mut trials = Vec::new();
    for &speed in speeds {
        for seed in 1..=seeds {
            let name = format!("{prefix}-{speed}ms-seed{seed}");
            let mut settings = SimulationSettings {
                speed_m_s: speed,
                strides: 40,
                seed,
                sample_rate_hz: frame.sample_rate_hz,
                ..SimulationSettings::default()
            };
            edit(&mut settings);
            let rec = simulate(&settings).map_err(|e| UsageError(e.to_string()))?;
            let csv = dir.join(format!("{name}.csv"));
            let truth = dir.join(format!("{name}.truth.json"));
            let file = |p: &Path| {
                std::fs::File::create(p)
                    .map(std::io::BufWriter::new)
                    .with_context(|| format!("cannot write {}", p.display()))
            };
            write_csv(file(&csv)?, &rec.series, &frame)
                .with_context(|| format!("cannot write {}", csv.display()))?;
            write_truth_json(file(&truth)?, &rec.truth)
                .with_context(|| format!("cannot write {}", truth.display()))?;
            trials.push(Trial {
                name: format!("simulator/{name}"),
                path: csv,
                preset: "siana",
                frame,
                reference: Reference::from_truth_json(&truth)?,
            });
        }
    }
    Ok(trials)
}
