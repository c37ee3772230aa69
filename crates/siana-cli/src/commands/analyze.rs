//! `siana analyze`: the whole pipeline on one recording (or, with several
//! inputs or `--out-dir`, a batch: [`super::batch`]; with `--stream`, the
//! streaming driver: [`super::stream`]). Both single and batch runs read
//! and analyse each recording through [`super::runner`].

use std::io::Write;

use siana_core::pipeline::{Method, Observer, Stage};
use siana_core::strides::eskf::TrajectorySample;

use super::runner::{analyze_file, prepare};
use super::{batch, write_file, Watch};
use crate::cli::AnalyzeArgs;
use crate::error::UsageError;
use crate::html;
use crate::output::{self, Exporter, Report};
use siana_cli::atomic::AtomicFile;
use siana_cli::output::trajectory::TrajectoryCsv;

/// What watches one analysis: the progress bar, and the trajectory's
/// consumers (`--trajectory`'s CSV, the report's foot path).
struct Observers<'a> {
    watch: Watch,
    csv: Option<TrajectoryCsv<AtomicFile>>,
    path: Option<&'a mut html::path::FootPath>,
}

impl Observer for Observers<'_> {
    fn stage_started(&mut self, stage: Stage) {
        self.watch.stage_started(stage);
    }
    fn stage_finished(&mut self, stage: Stage) {
        self.watch.stage_finished(stage);
    }
    fn progress(&mut self, stage: Stage, done: usize, total: usize) {
        self.watch.progress(stage, done, total);
    }
    fn wants_trajectory(&self) -> bool {
        self.csv.is_some() || self.path.is_some()
    }
    fn trajectory(&mut self, k: usize, sample: &TrajectorySample) {
        if let Some(c) = &mut self.csv {
            c.trajectory(k, sample);
        }
        if let Some(p) = &mut self.path {
            p.trajectory(k, sample);
        }
    }
    fn part(&mut self, number: usize) {
        if let Some(c) = &mut self.csv {
            c.part(number);
        }
        if let Some(p) = &mut self.path {
            p.part(number);
        }
    }
}

/// Refuses two outputs at one path (one would silently replace the other).
fn refuse_shared_outputs(args: &AnalyzeArgs) -> Result<(), UsageError> {
    let outputs = [
        ("--json", args.json.as_deref()),
        ("--csv", args.csv.as_deref()),
        ("--trajectory", args.trajectory.as_deref()),
        ("--report", args.report_batch.report.as_deref()),
    ];
    for (i, (flag, path)) in outputs.iter().enumerate() {
        let Some(path) = path else { continue };
        for (other, earlier) in &outputs[..i] {
            if let Some(earlier) = earlier {
                if siana_cli::atomic::same_path(path, earlier) {
                    return Err(UsageError(format!(
                        "{} is given to both {other} and {flag}: one would replace the other — choose two paths",
                        path.display()
                    )));
                }
            }
        }
    }
    Ok(())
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
    // Refuse before reading or writing anything: an output named like an input.
    let mut inputs = vec![input.as_path()];
    inputs.extend(args.calibration_file.as_deref());
    for p in args
        .json
        .iter()
        .chain(&args.csv)
        .chain(&args.trajectory)
        .chain(&args.report_batch.report)
    {
        siana_cli::atomic::refuse_overwriting_input(p, &inputs)?;
    }
    refuse_shared_outputs(args)?;
    if args.trajectory.is_some() && prepared.method == Method::Thesis {
        return Err(UsageError(
            "--trajectory needs a method with a whole-recording trajectory (gyro-zupt, kalman, zupt): the seed integrates each stride apart".into(),
        )
        .into());
    }
    let mut foot_path = (args.report_batch.report.is_some() && prepared.method != Method::Thesis)
        .then(html::path::FootPath::new);
    let keep = args.report_batch.report.is_some();
    let (done, trajectory) = {
        let mut observers = Observers {
            watch: Watch::new(args.timings, args.quiet),
            csv: match &args.trajectory {
                Some(p) => Some(TrajectoryCsv::new(
                    AtomicFile::create(p)?,
                    prepared.frame.sample_rate_hz,
                )),
                None => None,
            },
            path: foot_path.as_mut(),
        };
        let bar = observers.watch.bar().clone();
        let warn = |text: &str| super::warn_above(&bar, text);
        let result = analyze_file(input, &prepared, args, keep, &mut observers, &warn)?;
        let csv = match (observers.csv.take(), &args.trajectory) {
            (Some(csv), Some(p)) => Some(
                csv.finish()
                    .map_err(|e| UsageError(format!("{}: cannot write: {e}", p.display())))?
                    .0,
            ),
            _ => None,
        };
        (result, csv)
    };

    let path = input.display().to_string();
    let pose_path = prepared
        .model
        .and(args.calibration_file.as_ref())
        .map(|p| p.display().to_string());
    let (analysis, foot) = (&done.analysis, done.foot);
    let report = Report {
        analysis,
        input_path: &path,
        preset: args.frame.preset().name(),
        samples: done.samples,
        method: prepared.method.name(),
        requested_boundary: prepared.settings.strides.boundary,
        leg_length_given: prepared.settings.metrics.leg_length_m.is_some(),
        foot,
        pose_calibration: pose_path.as_deref(),
    };
    if let Some(p) = &args.json {
        write_file(p, &output::json::Json.render(&report)?)?;
    }
    if let Some(p) = &args.csv {
        write_file(p, &output::csv::Csv.render(&report)?)?;
    }
    if let Some(p) = &args.report_batch.report {
        let series = done.series.as_ref().ok_or_else(|| {
            anyhow::anyhow!("the series for the report was not kept (an internal error)")
        })?;
        let html = html::render(&report, series, &args.report_batch, foot_path.as_ref())?;
        write_file(p, html.as_bytes())?;
    }
    // Last: a run that failed on an earlier output (a bad --reference in
    // the report) leaves no trajectory behind.
    if let Some(file) = trajectory {
        file.commit()?;
    }
    if !args.quiet {
        let mut out = std::io::stdout().lock();
        out.write_all(&output::text::Text.render(&report)?)?;
        out.flush()?;
    }
    Ok(())
}
