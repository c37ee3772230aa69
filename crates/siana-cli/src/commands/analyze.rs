//! `siana analyze`: the whole pipeline on one recording (or, with several
//! inputs or `--out-dir`, a batch: [`super::batch`]).

use std::io::Write;
use std::path::Path;

use siana_core::metrics::StrideBoundary;
use siana_core::pipeline::{
    Analysis, Method, Observer, PipelineSettings, SensorYaw, Stage, Trajectory,
};
use siana_core::sensor::{ImuSeries, SensorFrameSettings};
use siana_core::strides::clipping::GyroRange;
use siana_core::strides::eskf::TrajectorySample;

use super::{batch, calibration_settings, rest_arg, write_file, Watch};
use crate::cli::{AnalyzeArgs, MethodArg, StrideBoundaryArg};
use crate::error::UsageError;
use crate::html;
use crate::input;
use crate::input::checks::MIN_RECORDING_S;
use crate::output::{self, Exporter, Report};
use siana_cli::atomic::AtomicFile;
use siana_cli::calibration_file::Saved;
use siana_cli::output::trajectory::TrajectoryCsv;

/// What every recording of one `analyze` run shares: the flags, checked once.
pub struct Prepared {
    pub frame: SensorFrameSettings,
    /// The flags' conventions and what they state (units from the header
    /// where not stated; `--axes auto`; `--foot`).
    pub input: input::InputFrame,
    pub csv: input::reader::CsvOptions,
    pub method: Method,
    pub settings: PipelineSettings,
    pub saved: Option<siana_core::pipeline::CalibrationResult>,
    /// A multi-pose calibration (`--calibration` of a `poses` file): the
    /// device's errors, removed from each recording before its Phase I.
    pub model: Option<siana_core::calibration::multipose::SensorModel>,
}

pub fn prepare(args: &AnalyzeArgs) -> anyhow::Result<Prepared> {
    let input = args.frame.input_frame()?;
    let frame = input.settings;
    let csv = args.frame.csv()?;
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
    settings.sensor_yaw = sensor_yaw(args.sensor_yaw.as_deref())?;
    if let Some(dps) = args.gyro_range {
        if !(dps.is_finite() && dps >= 10.0) {
            return Err(UsageError(format!(
                "--gyro-range takes the gyroscope's full scale in degrees/s, at least 10 (e.g. 500 for a ±500 °/s sensor), got {dps}"
            ))
            .into());
        }
    }
    if let Trajectory::Kalman(k) = &mut settings.strides.trajectory {
        if let Some(dps) = args.gyro_range {
            k.clipping.range = GyroRange::FullScale {
                rad_s: dps.to_radians(),
            };
        }
    }
    settings.metrics.mass_kg = args.mass;
    settings.metrics.leg_length_m = crate::commands::leg_length_m(args)?;
    settings.metrics.energy_constant = args.energy_constant;
    let (saved, model) = match args
        .calibration_file
        .as_deref()
        .map(siana_cli::calibration_file::load_saved)
        .transpose()?
    {
        Some(Saved::Rest(r)) => (Some(r), None),
        Some(Saved::Poses(m)) => (None, Some(m)),
        None => (None, None),
    };
    Ok(Prepared {
        frame,
        input,
        csv,
        method,
        settings,
        saved,
        model,
    })
}

/// `--sensor-yaw`: `auto` (or absent) or a finite angle in degrees.
fn sensor_yaw(arg: Option<&str>) -> Result<SensorYaw, UsageError> {
    arg.map_or(Ok(SensorYaw::Auto), |v| {
        SensorYaw::parse(v).map_err(|_| {
            UsageError(format!(
                "--sensor-yaw takes `auto` or an angle in degrees (e.g. 180 for a sensor mounted backward), got '{v}'"
            ))
        })
    })
}

/// Reads and analyses one recording: input warnings through `warn` (on
/// stderr above the progress line, [`super::warn_above`]), the recording
/// analysed around its `time_s` gaps, a warning when no stride is found
/// (an empty result is not an error).
pub fn analyze_file(
    path: &Path,
    p: &Prepared,
    args: &AnalyzeArgs,
    observer: &mut dyn Observer,
    warn: &dyn Fn(&str),
) -> anyhow::Result<(ImuSeries, Analysis, input::Foot)> {
    let name = path.display().to_string();
    let recording = input::load_recording(path, &p.input, &p.csv)?;
    input::checks::check_duration(&recording.series, MIN_RECORDING_S, &name)?;
    for w in &recording.warnings {
        warn(w);
    }
    let mut series = recording.series;
    if let Some(m) = &p.model {
        series = input::foot::model_for(m, recording.foot).apply(&series);
    }
    let rest = rest_arg(&args.calibration, &series, warn)?;
    // A left foot's results (and its signals, for the report) in its own axes.
    let (analysis, warnings, foot) = input::foot::analyze_foot(
        &mut series,
        &recording.gaps,
        &p.settings,
        p.saved.as_ref(),
        rest,
        recording.foot,
        observer,
    )
    .map_err(|e| UsageError(format!("{name}: {e}")))?;
    for w in warnings {
        warn(&format!("{name}: {w}"));
    }
    if analysis.strides.is_empty() {
        warn(&format!(
            "{name}: no strides found ({} {} detected): \
             the result is empty. Is the sensor on the {} instep (--foot), and does the recording contain walking or running?",
            analysis.events.right_initial_contact.len(),
            input::foot::event_names(foot).0,
            foot.name()
        ));
    }
    Ok((series, analysis, foot))
}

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
        ("--report", args.tool.report.as_deref()),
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
        .chain(&args.tool.report)
    {
        siana_cli::atomic::refuse_overwriting_input(p, &inputs)?;
    }
    refuse_shared_outputs(args)?;
    if args.trajectory.is_some() && prepared.method == Method::Seed {
        return Err(UsageError(
            "--trajectory needs a method with a whole-recording trajectory (gyro-zupt, kalman, zupt): the seed integrates each stride apart".into(),
        )
        .into());
    }
    let mut foot_path = (args.tool.report.is_some() && prepared.method != Method::Seed)
        .then(html::path::FootPath::new);
    let ((series, analysis, foot), trajectory) = {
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
        let result = analyze_file(input, &prepared, args, &mut observers, &warn)?;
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
    let report = Report {
        analysis: &analysis,
        input_path: &path,
        preset: args.frame.preset().name(),
        samples: series.len(),
        method: prepared.method.name(),
        requested_boundary: prepared.settings.strides.boundary,
        leg_length_given: prepared.settings.metrics.leg_length_m.is_some(),
        foot,
    };
    if let Some(p) = &args.json {
        write_file(p, &output::json::Json.render(&report)?)?;
    }
    if let Some(p) = &args.csv {
        write_file(p, &output::csv::Csv.render(&report)?)?;
    }
    if let Some(p) = &args.tool.report {
        let html = html::render(&report, &series, &args.tool, foot_path.as_ref())?;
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
