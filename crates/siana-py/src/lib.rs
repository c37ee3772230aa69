//! `siana._native`: the Rust side of the `siana` Python package.
//!
//! Thin on purpose: the recording is read (CSV, via the CLI's reader) or
//! taken as raw rows (numpy/pandas, via the Python layer), analysed by
//! `siana_core::pipeline::analyze` with the settings the CLI's flags would
//! give, and rendered by the CLI's JSON exporter, so a result equals
//! `siana analyze … --json` byte for byte. The Python layer
//! (python/siana/__init__.py) parses that JSON into dicts and holds the
//! docstrings and defaults.

mod evaluate;
mod options;
mod simulate;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use siana_cli::calibration_file;
use siana_cli::error::UsageError;
use siana_cli::input::Preset;
use siana_cli::input::{self, RawRecording};
use siana_cli::output::trajectory::TrajectoryCsv;
use siana_cli::output::{json::Json, Exporter, Report};
use siana_core::calibration::multipose::{calibrate_poses, MultiposeSettings};
use siana_core::pipeline::{calibrate_series, CalibrationResult, Method, PipelineSettings};

use options::AnalyzeOptions;

/// A usage error as Python's ValueError, with the CLI's message.
fn value_error(e: UsageError) -> PyErr {
    PyValueError::new_err(e.0)
}

/// The options checked and turned into settings before any input is read
/// (as clap checks the CLI's flags first).
struct Plan {
    preset: Preset,
    frame: input::InputFrame,
    method: Method,
    settings: PipelineSettings,
    /// A calibration saved by `siana calibrate` (`calibration=`).
    saved: Option<CalibrationResult>,
    /// A multi-pose calibration (a `poses` file), removed from the samples
    /// before their own Phase I.
    model: Option<siana_core::calibration::multipose::SensorModel>,
    /// Where the calibration came from (its path, or `calibration` for
    /// JSON text), for the note that a multi-pose one was applied.
    pose_source: Option<String>,
}

impl Plan {
    fn new(options: &AnalyzeOptions) -> Result<Plan, UsageError> {
        let (preset, frame) = options.frame()?;
        let method = options.method()?;
        let settings = options.pipeline(method)?;
        let file = match (&options.calibration, &options.calibration_json) {
            (Some(path), _) => Some(calibration_file::load_saved(std::path::Path::new(path))?),
            (None, Some(text)) => Some(calibration_file::parse_saved(text, "calibration")?),
            (None, None) => None,
        };
        let (saved, model) = match file {
            Some(calibration_file::Saved::Rest(_)) if options.rest_s.is_some() => {
                // As the CLI's --rest with a rest's --calibration.
                return Err(UsageError(
                    "rest_s cannot be combined with calibration=: that is a rest's calibration (`siana.calibrate` without poses=True), used instead of a rest, so there is no rest left to pick; give one or the other (a multi-pose calibration, `calibrate(poses=True)`, does take rest_s: the recording's own rest then gives the gyro offset and the tilt)".into(),
                ));
            }
            Some(calibration_file::Saved::Rest(r)) => (Some(r), None),
            Some(calibration_file::Saved::Poses(m)) => (None, Some(m)),
            None => (None, None),
        };
        Ok(Plan {
            preset,
            frame,
            method,
            settings,
            saved,
            model,
            pose_source: options.calibration.clone().or(options
                .calibration_json
                .as_ref()
                // A dict has no file to name: the note and
                // `input.pose_calibration` say where it came from.
                .map(|_| "passed to analyze()".into())),
        })
    }
}

/// Checks the raw rows as the CLI does, analyses them and renders the JSON.
fn run(
    raw: RawRecording,
    name: &str,
    plan: &Plan,
    options: &AnalyzeOptions,
) -> Result<(String, Vec<String>), UsageError> {
    run_observed(raw, name, plan, options, &mut ())
}

/// `siana analyze --trajectory`'s CSV of raw rows, in memory, and the
/// warnings (the JSON is not rendered).
fn run_trajectory(
    raw: RawRecording,
    name: &str,
    plan: &Plan,
    options: &AnalyzeOptions,
) -> Result<(String, Vec<String>), UsageError> {
    if plan.method == Method::Thesis {
        return Err(UsageError(
            "trajectory needs a method with a whole-recording trajectory (gyro-zupt, kalman, zupt): the seed integrates each stride apart".into(),
        ));
    }
    let mut csv = TrajectoryCsv::new(Vec::new(), plan.frame.settings.sample_rate_hz);
    let (_, warnings) = run_observed(raw, name, plan, options, &mut csv)?;
    let (bytes, _) = csv
        .finish()
        .map_err(|e| UsageError(format!("{name}: trajectory: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| UsageError(format!("{name}: {e}")))?;
    Ok((text, warnings))
}

/// [`run`] with an observer of the pipeline.
fn run_observed(
    raw: RawRecording,
    name: &str,
    plan: &Plan,
    options: &AnalyzeOptions,
    observer: &mut dyn siana_core::pipeline::Observer,
) -> Result<(String, Vec<String>), UsageError> {
    // The CLI's checks and its analysis around `time_s` gaps, with the
    // warnings the CLI prints on stderr (raised as Python warnings).
    let recording = input::check_recording(raw, &plan.frame, name)?;
    input::checks::check_duration(&recording.series, input::checks::MIN_RECORDING_S, name)?;
    let mut series = recording.series;
    if let Some(m) = &plan.model {
        series = input::foot::model_for(m, recording.foot).apply(&series);
    }
    let rest = options.rest(&series)?;
    let samples = series.len();
    let done = input::foot::analyze_foot(
        series,
        false,
        &recording.gaps,
        &plan.settings,
        plan.saved.as_ref(),
        rest,
        recording.foot,
        observer,
    )
    .map_err(|e| UsageError(format!("{name}: {e}")))?;
    let (analysis, gap_warnings, foot) = (done.analysis, done.warnings, done.foot);
    let mut warnings = recording.warnings;
    warnings.extend(gap_warnings.into_iter().map(|w| format!("{name}: {w}")));
    if analysis.strides.is_empty() {
        warnings.push(format!(
            "{name}: no strides found ({} right landings detected): the result is empty",
            analysis.events.right_initial_contact.len()
        ));
    }
    let report = Report {
        analysis: &analysis,
        input_path: name,
        preset: plan.preset.name(),
        samples,
        method: plan.method.name(),
        requested_boundary: plan.settings.strides.boundary,
        leg_length_given: plan.settings.metrics.leg_length_m.is_some(),
        foot,
        pose_calibration: plan.model.and(plan.pose_source.as_deref()),
    };
    let bytes = Json
        .render(&report)
        .map_err(|e| UsageError(format!("{name}: cannot render the JSON: {e}")))?;
    let json = String::from_utf8(bytes).map_err(|e| UsageError(format!("{name}: {e}")))?;
    Ok((json, warnings))
}

/// `siana analyze PATH --json`: reads the CSV at `path` (the CLI's reader)
/// and returns the analysis JSON and the warnings the CLI would print.
/// Releases the GIL while it works.
#[pyfunction]
fn analyze_csv(
    py: Python<'_>,
    path: &str,
    options: AnalyzeOptions,
) -> PyResult<(String, Vec<String>)> {
    py.detach(|| {
        let plan = Plan::new(&options)?;
        let raw = input::read_samples(std::path::Path::new(path), &options.csv()?)?;
        run(raw, path, &plan, &options)
    })
    .map_err(value_error)
}

/// Decodes native-endian f64s (`numpy.ndarray.tobytes()` of a C-contiguous
/// float64 array).
fn f64s(bytes: &[u8], what: &str) -> Result<Vec<f64>, UsageError> {
    if bytes.len() % 8 != 0 {
        return Err(UsageError(format!(
            "{what}: {} bytes is not a whole number of float64 values",
            bytes.len()
        )));
    }
    Ok(bytes
        .chunks_exact(8)
        .map(|c| {
            let mut b = [0u8; 8];
            b.copy_from_slice(c);
            f64::from_ne_bytes(b)
        })
        .collect())
}

/// The rows of an (n, 6) float64 array (acc_x, acc_y, acc_z, gyr_x, gyr_y,
/// gyr_z, in the preset's units and axes), checked as the CSV reader checks
/// its cells: finite, and rows named as CSV lines (row + 2).
fn rows(samples: &[u8], time_s: Option<&[u8]>, name: &str) -> Result<RawRecording, UsageError> {
    const COLUMNS: [&str; 6] = ["acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z"];
    let values = f64s(samples, name)?;
    if values.len() % 6 != 0 {
        return Err(UsageError(format!(
            "{name}: {} values do not make rows of six (acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z)",
            values.len()
        )));
    }
    if values.is_empty() {
        return Err(UsageError(format!("{name}: no samples")));
    }
    // Rows count as CSV lines: row + 2 (the header is line 1).
    let mut rec = RawRecording {
        first_line: 2,
        ..RawRecording::default()
    };
    for (i, row) in values.chunks_exact(6).enumerate() {
        if let Some(k) = row.iter().position(|v| !v.is_finite()) {
            return Err(UsageError(format!(
                "{name}: line {}, column '{}': '{}' is not finite",
                i + 2,
                COLUMNS[k],
                row[k]
            )));
        }
        rec.acc.push([row[0], row[1], row[2]]);
        rec.gyr.push([row[3], row[4], row[5]]);
    }
    if let Some(t) = time_s {
        let t = f64s(t, name)?;
        if t.len() != rec.acc.len() {
            return Err(UsageError(format!(
                "{name}: time_s has {} values for {} samples",
                t.len(),
                rec.acc.len()
            )));
        }
        rec.time_s = Some(t);
    }
    Ok(rec)
}

/// Analyses raw rows (see [`rows`]); `time_s`, if given, is checked against
/// the rate as the CLI checks a CSV's time_s column.
#[pyfunction]
#[pyo3(signature = (samples, time_s, name, options))]
fn analyze_samples(
    py: Python<'_>,
    samples: &[u8],
    time_s: Option<&[u8]>,
    name: &str,
    options: AnalyzeOptions,
) -> PyResult<(String, Vec<String>)> {
    py.detach(|| {
        let plan = Plan::new(&options)?;
        run(rows(samples, time_s, name)?, name, &plan, &options)
    })
    .map_err(value_error)
}

/// `siana analyze PATH --trajectory F`: the text of F and the warnings.
#[pyfunction]
fn trajectory_csv(
    py: Python<'_>,
    path: &str,
    options: AnalyzeOptions,
) -> PyResult<(String, Vec<String>)> {
    py.detach(|| {
        let plan = Plan::new(&options)?;
        let raw = input::read_samples(std::path::Path::new(path), &options.csv()?)?;
        run_trajectory(raw, path, &plan, &options)
    })
    .map_err(value_error)
}

/// [`trajectory_csv`] on raw rows (see [`rows`]).
#[pyfunction]
#[pyo3(signature = (samples, time_s, name, options))]
fn trajectory_samples(
    py: Python<'_>,
    samples: &[u8],
    time_s: Option<&[u8]>,
    name: &str,
    options: AnalyzeOptions,
) -> PyResult<(String, Vec<String>)> {
    py.detach(|| {
        let plan = Plan::new(&options)?;
        run_trajectory(rows(samples, time_s, name)?, name, &plan, &options)
    })
    .map_err(value_error)
}

/// Phase I alone on checked raw rows: the calibration file's text, as
/// `siana calibrate` writes it.
fn calibrate_raw(
    raw: RawRecording,
    name: &str,
    options: &AnalyzeOptions,
) -> Result<(String, Vec<String>), UsageError> {
    let plan = Plan::new(options)?;
    if plan.frame.foot == input::Foot::Auto {
        return Err(UsageError(
            "calibrate does not take foot='auto' (a rest has no stances to tell the foot by): give foot='left' or 'right'".into(),
        ));
    }
    // As `siana calibrate`: no minimum length (a rest alone is enough).
    let recording = input::check_recording(raw, &plan.frame, name)?;
    let series = recording.series;
    if options.poses {
        if options.rest_s.is_some() {
            return Err(UsageError(
                "rest_s does not apply with poses=True (every still pose is used)".into(),
            ));
        }
        let mut fit = calibrate_poses(&series, &MultiposeSettings::default())
            .map_err(|e| UsageError(format!("{name}: {e}")))?;
        let model = input::foot::model_for(&fit.model, recording.foot);
        if recording.foot == input::Foot::Left {
            if let Some(g) = &mut fit.gyro {
                g.k_omega = input::foot::mirror_gyro_matrix(&g.k_omega);
            }
        }
        let bytes = calibration_file::render_poses(name, series.sample_rate_hz, model, &fit);
        let text = String::from_utf8(bytes).map_err(|e| UsageError(format!("{name}: {e}")))?;
        return Ok((text, recording.warnings));
    }
    let rest = options.rest(&series)?;
    let mut result = calibrate_series(&series, &plan.settings.calibration, rest)
        .map_err(|e| UsageError(format!("{name}: {e}")))?;
    // Saved in the sensor's own axes (a left foot was analysed mirrored).
    if recording.foot == input::Foot::Left {
        result.calibration = input::foot::mirror_calibration(&result.calibration);
    }
    let bytes = calibration_file::render(name, series.sample_rate_hz, result);
    let text = String::from_utf8(bytes).map_err(|e| UsageError(format!("{name}: {e}")))?;
    Ok((text, recording.warnings))
}

/// `siana calibrate PATH --out F`: the text of F and the warnings the CLI
/// prints.
#[pyfunction]
fn calibrate_csv(
    py: Python<'_>,
    path: &str,
    options: AnalyzeOptions,
) -> PyResult<(String, Vec<String>)> {
    py.detach(|| {
        let raw = input::read_samples(std::path::Path::new(path), &options.csv()?)?;
        calibrate_raw(raw, path, &options)
    })
    .map_err(value_error)
}

/// [`calibrate_csv`] on raw rows (see [`rows`]).
#[pyfunction]
#[pyo3(signature = (samples, time_s, name, options))]
fn calibrate_samples(
    py: Python<'_>,
    samples: &[u8],
    time_s: Option<&[u8]>,
    name: &str,
    options: AnalyzeOptions,
) -> PyResult<(String, Vec<String>)> {
    py.detach(|| calibrate_raw(rows(samples, time_s, name)?, name, &options))
        .map_err(value_error)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(analyze_csv, m)?)?;
    m.add_function(wrap_pyfunction!(analyze_samples, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate_json, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_csv, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_samples, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_csv, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_samples, m)?)?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
