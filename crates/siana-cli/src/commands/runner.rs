//! The analysis of one recording, as `siana analyze` runs it on one file
//! and the batch on each: the flags checked once ([`prepare`]), then each
//! recording read, checked and analysed ([`analyze_file`]).

use std::path::Path;

use siana_core::metrics::StrideBoundary;
use siana_core::pipeline::{
    Analysis, Method, Observer, PipelineSettings, SensorYaw, TrajectoryMethod,
};
use siana_core::sensor::{ImuSeries, SensorFrameSettings};
use siana_core::strides::clipping::GyroRange;

use super::{calibration_settings, rest_arg};
use crate::cli::{AnalyzeArgs, MethodArg, StrideBoundaryArg};
use crate::error::UsageError;
use crate::input;
use crate::input::checks::MIN_RECORDING_S;
use siana_cli::calibration_file::Saved;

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
        MethodArg::Seed => Method::Thesis,
        MethodArg::Zupt => Method::Zupt,
        MethodArg::GyroZupt => Method::CycleKalman,
        MethodArg::Kalman => Method::Kalman,
    };
    let mut settings = PipelineSettings::for_method(method);
    settings.calibration = calibration_settings(&args.calibration);
    if let Some(beta) = args.beta {
        if method != Method::Thesis {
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
    if let TrajectoryMethod::Kalman(k) = &mut settings.strides.trajectory {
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
        Some(Saved::Rest(_)) if args.calibration.rest.is_some() => {
            return Err(UsageError(format!(
                "--rest cannot be combined with --calibration {}: that file is a rest's calibration (`siana calibrate` without --poses), used instead of a rest, so there is no rest left to pick; give one or the other (a multi-pose file, `siana calibrate --poses`, does take --rest: the recording's own rest then gives the gyro offset and the tilt)",
                args.calibration_file
                    .as_deref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_default()
            ))
            .into())
        }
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

/// One recording analysed ([`analyze_file`]).
pub struct Analysed {
    pub analysis: Analysis,
    pub foot: input::Foot,
    /// The recording's length, samples.
    pub samples: usize,
    /// With `keep`: the series in the sensor's own axes (the report's
    /// signals); else dropped as soon as the pipeline is done with it.
    pub series: Option<ImuSeries>,
}

/// Reads and analyses one recording: input warnings through `warn` (on
/// stderr above the progress line, [`super::warn_above`]), the recording
/// analysed around its `time_s` gaps, a warning when no stride is found
/// (an empty result is not an error). The series is kept for the caller
/// with `keep` only: else it is handed to the pipeline, which calibrates
/// it in place.
pub fn analyze_file(
    path: &Path,
    p: &Prepared,
    args: &AnalyzeArgs,
    keep: bool,
    observer: &mut dyn Observer,
    warn: &dyn Fn(&str),
) -> anyhow::Result<Analysed> {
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
    let samples = series.len();
    // A left foot's results (and its signals, for the report) in its own axes.
    let done = input::foot::analyze_foot(
        series,
        keep,
        &recording.gaps,
        &p.settings,
        p.saved.as_ref(),
        rest,
        recording.foot,
        observer,
    )
    .map_err(|e| UsageError(format!("{name}: {e}")))?;
    for w in &done.warnings {
        warn(&format!("{name}: {w}"));
    }
    let (analysis, foot) = (done.analysis, done.foot);
    if analysis.strides.is_empty() {
        warn(&format!(
            "{name}: no strides found ({} {} detected): \
             the result is empty. Is the sensor on the {} instep (--foot), and does the recording contain walking or running?",
            analysis.events.right_initial_contact.len(),
            input::foot::event_names(foot).0,
            foot.name()
        ));
    }
    Ok(Analysed {
        analysis,
        foot,
        samples,
        series: done.series,
    })
}
