//! `siana analyze`: the whole pipeline on one recording.

use std::io::Write;

use siana_core::metrics::StrideBoundary;
use siana_core::pipeline::{analyze, Method, PipelineSettings};

use super::{calibration_settings, rest_arg, write_file, Watch};
use crate::cli::{AnalyzeArgs, MethodArg, StrideBoundaryArg};
use crate::error::UsageError;
use crate::input;
use crate::output::{self, Exporter, Report};

pub fn run(args: &AnalyzeArgs) -> anyhow::Result<()> {
    let frame = args.frame.frame()?;
    let series = input::load(&args.input, &frame)?;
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
    settings.strides.boundary = match args.stride_boundary {
        StrideBoundaryArg::InitialContact => StrideBoundary::InitialContact,
        StrideBoundaryArg::MidStance => StrideBoundary::MidStance,
    };
    settings.metrics.mass_kg = args.mass;
    settings.metrics.energy_constant = args.energy_constant;
    let saved = args
        .calibration_file
        .as_deref()
        .map(super::calibrate::load)
        .transpose()?;
    let rest = rest_arg(&args.calibration, &series)?;
    let mut watch = Watch::new(args.timings, args.quiet);
    let analysis = analyze(&series, &settings, saved.as_ref(), rest, &mut watch)
        .map_err(|e| UsageError(format!("{}: {e}", args.input.display())))?;

    let path = args.input.display().to_string();
    let report = Report {
        analysis: &analysis,
        input_path: &path,
        preset: args.frame.preset.name(),
        samples: series.len(),
        method: method.name(),
        requested_boundary: settings.strides.boundary,
    };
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
