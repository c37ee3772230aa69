//! `siana analyze`: the whole pipeline on one recording.

use std::io::Write;

use siana_core::pipeline::{Method, PipelineSettings};

use super::gaps::analyze_around_gaps;
use super::{calibration_settings, rest_arg, write_file, Watch};
use crate::cli::{AnalyzeArgs, MethodArg};
use crate::error::UsageError;
use crate::input;
use crate::output::{self, Exporter, Report};

/// Shortest recording `analyze` accepts, s: a 0.5 s rest and one stride
/// (about 1 s running, 1.4 s walking) do not fit in less.
pub const MIN_RECORDING_S: f64 = 2.0;

pub fn run(args: &AnalyzeArgs) -> anyhow::Result<()> {
    let frame = args.frame.frame()?;
    let name = args.input.display().to_string();
    let recording = input::load_recording(&args.input, &frame, &args.frame.csv()?)?;
    input::checks::check_duration(&recording.series, MIN_RECORDING_S, &name)?;
    for w in &recording.warnings {
        eprintln!("siana: warning: {w}");
    }
    let series = &recording.series;
    let method = match args.method {
        MethodArg::Seed => Method::Seed,
        MethodArg::Zupt => Method::Zupt,
        MethodArg::GyroZupt => Method::GyroZupt,
        MethodArg::Kalman => Method::Kalman,
    };
    let mut settings = PipelineSettings::for_method(method);
    settings.calibration = calibration_settings(&args.calibration);
    if let Some(beta) = args.beta {
        if method != Method::Seed {
            return Err(UsageError(format!(
                "--beta sets the seed method's Madgwick gain; --method {} uses its own dynamic β (add --method seed, or drop --beta)",
                method.name()
            ))
            .into());
        }
        settings.madgwick.beta = beta;
    }
    settings.metrics.mass_kg = args.mass;
    settings.metrics.energy_constant = args.energy_constant;
    let saved = args
        .calibration_file
        .as_deref()
        .map(super::calibrate::load)
        .transpose()?;
    let rest = rest_arg(&args.calibration, series)?;
    let mut watch = Watch::new(args.timings, args.quiet);
    let (analysis, warnings) = analyze_around_gaps(
        series,
        &recording.gaps,
        &settings,
        saved.as_ref(),
        rest,
        &mut watch,
    )
    .map_err(|e| UsageError(format!("{name}: {e}")))?;
    for w in warnings {
        eprintln!("siana: warning: {name}: {w}");
    }
    if analysis.strides.is_empty() {
        eprintln!(
            "siana: warning: {name}: no strides found ({} right landings detected): \
             the result is empty. Is the sensor on the right instep, and does the recording contain walking or running?",
            analysis.events.right_initial_contact.len()
        );
    }

    let path = args.input.display().to_string();
    let report = Report {
        analysis: &analysis,
        input_path: &path,
        preset: args.frame.preset.name(),
        samples: series.len(),
        method: method.name(),
    };
    // Refuse before writing anything: an output named like an input.
    let mut inputs = vec![args.input.as_path()];
    inputs.extend(args.calibration_file.as_deref());
    for p in args.json.iter().chain(&args.csv) {
        siana_cli::atomic::refuse_overwriting_input(p, &inputs)?;
    }
    if let Some(p) = &args.json {
        write_file(p, &output::json::Json.render(&report)?)?;
    }
    if let Some(p) = &args.csv {
        write_file(p, &output::csv::Csv.render(&report)?)?;
    }
    if !args.quiet {
        let mut out = std::io::stdout().lock();
        out.write_all(&output::text::Text.render(&report)?)?;
        out.flush()?;
    }
    Ok(())
}
