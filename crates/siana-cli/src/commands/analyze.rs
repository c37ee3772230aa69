//! `siana analyze`: the whole pipeline on one recording (or, with several
//! inputs or `--out-dir`, a batch: [`super::batch`]).

use std::io::Write;
use std::path::Path;

use siana_core::pipeline::{analyze, Analysis, Method, Observer, PipelineSettings};
use siana_core::sensor::{ImuSeries, SensorFrameSettings};

use super::{batch, calibration_settings, rest_arg, write_file, Watch};
use crate::cli::{AnalyzeArgs, MethodArg};
use crate::error::UsageError;
use crate::html;
use crate::input;
use crate::output::{self, Exporter, Report};

/// What every recording of one `analyze` run shares: the flags, checked once.
pub struct Prepared {
    pub frame: SensorFrameSettings,
    pub method: Method,
    pub settings: PipelineSettings,
    pub saved: Option<siana_core::pipeline::CalibrationResult>,
}

pub fn prepare(args: &AnalyzeArgs) -> anyhow::Result<Prepared> {
    let frame = args.frame.frame()?;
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
    Ok(Prepared {
        frame,
        method,
        settings,
        saved,
    })
}

/// Reads and analyses one recording.
pub fn analyze_file(
    path: &Path,
    p: &Prepared,
    args: &AnalyzeArgs,
    observer: &mut dyn Observer,
) -> anyhow::Result<(ImuSeries, Analysis)> {
    let series = input::load(path, &p.frame)?;
    let rest = rest_arg(&args.calibration, &series)?;
    let analysis = analyze(&series, &p.settings, p.saved.as_ref(), rest, observer)
        .map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
    Ok((series, analysis))
}

pub fn run(args: &AnalyzeArgs) -> anyhow::Result<()> {
    if args.stream {
        return super::stream::run(args);
    }
    if args.inputs.iter().any(|p| p.as_os_str() == "-") {
        return Err(UsageError("reading standard input ('-') needs --stream".into()).into());
    }
    let prepared = prepare(args)?;
    if let Some(plan) = batch::plan(args)? {
        return batch::run(args, &prepared, &plan);
    }
    let input = &args.inputs[0];
    let (series, analysis) = {
        let mut watch = Watch::new(args.timings, args.quiet);
        analyze_file(input, &prepared, args, &mut watch)?
    };

    let path = input.display().to_string();
    let report = Report {
        analysis: &analysis,
        input_path: &path,
        preset: args.frame.preset.name(),
        samples: series.len(),
        method: prepared.method.name(),
    };
    if let Some(p) = &args.json {
        write_file(p, &output::json::Json.render(&report)?)?;
    }
    if let Some(p) = &args.csv {
        write_file(p, &output::csv::Csv.render(&report)?)?;
    }
    if let Some(p) = &args.tool.report {
        let html = html::render(&report, &series, &args.tool)?;
        write_file(p, html.as_bytes())?;
    }
    if !args.quiet {
        let mut out = std::io::stdout().lock();
        out.write_all(&output::text::Text.render(&report)?)?;
        out.flush()?;
    }
    Ok(())
}
