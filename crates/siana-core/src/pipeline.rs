//! The only code that knows the stage order (DESIGN.md): sensor frame →
//! calibration → sensor yaw and events → strides (with smoothing for the
//! thesis's method) → metrics.

mod observer;
mod settings;
mod trajectory;

use alloc::vec::Vec;

use crate::calibration::rest::RestPeriod;
use crate::calibration::series::calibrate_for_analysis;
use crate::error::CoreError;
use crate::calibration::CalibratedSamples;
use crate::events::cycle::direction::{
    classify as classify_measured, measure_swings, travel_direction, MeasuredSwing,
};
use crate::events::cycle::{
    detect_cycle_events, detect_cycle_events_in, CycleEventSettings, SwingInput,
};
use crate::events::{detect_events, GaitEvents};
use crate::metrics::{
    add_rotation_metrics, add_shock_metrics, rebound, stride_metrics, StrideBoundary,
    StrideMetrics, Summary,
};
use crate::sensor::{ImuSamples, ImuSeries};
use crate::sensor_yaw::{
    events_in_foot_frame, events_in_foot_frame_of, landing_impact_of, turn_about_z,
    turned_about_z, SensorYawReport, ZTurn,
};
use crate::strides::inertial::into_inertial;
use crate::strides::segment_strides;
use crate::strides::strapdown::strapdown_stances;
use trajectory::{foot_motion, MotionInput};

pub use crate::calibration::series::{calibrate_series, CalibrationResult, RestSource};
pub use crate::sensor_yaw::{landing_impact, SensorYaw, YawSource};
pub use crate::strides::thesis::SmoothingSettings;
pub use observer::{Observer, Stage};
pub use settings::{EventDetector, Method, PipelineSettings, StrideSettings, TrajectoryMethod};

/// The pipeline's output.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    pub calibration: CalibrationResult,
    /// Events as sample indices at `sample_rate_hz`.
    pub events: GaitEvents,
    pub sample_rate_hz: f64,
    pub strides: Vec<StrideMetrics>,
    pub summary: Summary,
    /// The stride boundary the strides were cut at (the requested one, or
    /// initial contact when the trajectory has no stances).
    pub stride_boundary: StrideBoundary,
    /// Gyroscope axis readings (a sample counts once per clipped axis)
    /// found clipped at the sensor's full scale and restored before the
    /// trajectory ([`crate::strides::declip`]).
    pub clipped_gyro_samples: usize,
    /// How the sensor was turned about the vertical ([`SensorYaw`]).
    pub sensor_yaw: SensorYawReport,
}

/// The whole pipeline. `calibration` reuses a saved calibration instead of
/// computing one (a device is calibrated once, used many times); `rest`
/// overrides the automatic rest detection. [`analyze_owned`] on a copy of
/// `series` (the copy becomes the calibrated series: the same peak memory
/// as before; a caller done with its series hands it over instead).
pub fn analyze(
    series: &ImuSeries,
    settings: &PipelineSettings,
    calibration: Option<&CalibrationResult>,
    rest: Option<RestPeriod>,
    observer: &mut dyn Observer,
) -> Result<Analysis, CoreError> {
    analyze_owned(series.clone(), settings, calibration, rest, observer)
}

/// [`analyze`] of a series the caller hands over. With the cycle detector
/// and a trajectory that does not read the calibrated series (the Kalman
/// and zero-velocity ones) the recording is held once: the stances, the
/// swings and the events read the calibrated and the inertial series on
/// the fly from it (`CalibratedSamples`, `InertialSamples`), and it then
/// becomes the inertial series in place (issue 21). Otherwise (the
/// thesis's trajectory or detector) it is held twice: it is calibrated in
/// place after both sensors in one frame (`strides::inertial`) are made
/// from it. The results are bit-identical to [`analyze`]'s: each sample
/// goes through the same arithmetic.
pub fn analyze_owned(
    series: ImuSeries,
    settings: &PipelineSettings,
    calibration: Option<&CalibrationResult>,
    rest: Option<RestPeriod>,
    observer: &mut dyn Observer,
) -> Result<Analysis, CoreError> {
    series.validate()?;
    settings.metrics.validate()?;
    let fs = series.sample_rate_hz;
    let duration_s = series.duration_s();
    let n = series.len();

    observer.stage_started(Stage::Calibration);
    let (calibration, own_rest) =
        calibrate_for_analysis(&series, &settings.calibration, calibration, rest)?;
    observer.stage_finished(Stage::Calibration);

    observer.stage_started(Stage::Events);
    // The stances of both sensors in one frame (`strides::inertial`, read
    // on the fly from the raw series: no copy of it yet), found once for
    // the swing classification of the events and for the Kalman trajectory
    // (with its clipped gyro peaks restored: lost rotation tilts the
    // gravity a strapdown removes).
    let kalman = match settings.strides.trajectory {
        TrajectoryMethod::Kalman(k) => Some(k),
        _ => None,
    };
    let classify =
        matches!(&settings.events, EventDetector::Cycle(e) if e.step_min_length_m.is_finite());
    let cal = &calibration.calibration;
    let mut clipped_gyro_samples = 0;
    let shared = match classify || kalman.is_some() {
        true => Some(strapdown_stances(
            &series,
            cal,
            kalman.as_ref(),
            &mut clipped_gyro_samples,
        )?),
        false => None,
    };
    // The swings, measured once: for the sensor's yaw and the events.
    let measured = match (&shared, classify) {
        (Some(s), true) => measure_swings(&s.samples(&series), &s.detection.stances),
        _ => Vec::new(),
    };
    let travel = match &settings.events {
        EventDetector::Cycle(e) if classify => travel_direction(&measured, e.step_min_length_m),
        _ => None,
    };
    // Where the gyroscope clipped (the toe-off of a clipped push-off).
    let clipped: Vec<bool> = match &shared {
        Some(s) if !s.clipping.is_empty() => (0..n).map(|k| s.clipping.near_clipped(k)).collect(),
        _ => Vec::new(),
    };
    let swing_input = SwingMeasures {
        classify,
        measured: &measured,
        clipped: &clipped,
    };
    // Both sensors in one frame, as the trajectories read them, made in
    // the raw series' place when the calibrated one is not kept.
    let inertial_of = |raw: ImuSeries| match &shared {
        Some(s) => s.inertial_in_place(raw, cal),
        None => into_inertial(raw, cal, |_| {}),
    };
    let thesis_trajectory = matches!(settings.strides.trajectory, TrajectoryMethod::Thesis);
    let (events, sensor_yaw, calibrated, mut inertial) = match &settings.events {
        // The cycle detector reads the calibrated series on the fly, and
        // only the thesis's trajectory reads it afterwards: no calibrated
        // copy (issue 21), the raw series becomes the inertial one.
        EventDetector::Cycle(e) if !thesis_trajectory => {
            let calibrated = |deg: f64| CalibratedSamples {
                raw: &series,
                calibration: cal,
                turn: ZTurn::by_deg(deg),
            };
            let (events, sensor_yaw) = events_in_foot_frame_of(
                settings.sensor_yaw,
                travel,
                classify,
                |deg| cycle_events(&calibrated(deg), deg, e, swing_input),
                |ev| landing_impact_of(&calibrated(0.0), &ev.right_initial_contact),
            )?;
            (events, sensor_yaw, None, inertial_of(series))
        }
        _ => {
            let inertial = inertial_of(series.clone());
            let mut calibrated = series;
            cal.apply_in_place(&mut calibrated);
            let events_of = |series: &ImuSeries, deg: f64| -> Result<GaitEvents, CoreError> {
                match &settings.events {
                    EventDetector::Thesis(e) => detect_events(series, e),
                    EventDetector::Cycle(e) => cycle_events(series, deg, e, swing_input),
                }
            };
            let (events, sensor_yaw) = events_in_foot_frame(
                &mut calibrated,
                settings.sensor_yaw,
                travel,
                classify,
                events_of,
            )?;
            (events, sensor_yaw, Some(calibrated), inertial)
        }
    };
    let yaw = sensor_yaw.applied_deg;
    turn_about_z(&mut inertial, yaw);
    let shared = shared.map(|mut s| {
        s.clipping.map_axes(|v| turned_about_z(v, yaw));
        (s.detection, s.clipping)
    });
    observer.stage_finished(Stage::Events);

    observer.stage_started(Stage::Strides);
    let segments = segment_strides(&events);
    let motion = foot_motion(
        MotionInput {
            calibrated,
            inertial,
            shared,
            own_rest,
            segments: &segments,
            sensor_errors: trajectory::sensor_class(&settings.strides.sensor_errors, &calibration),
        },
        settings,
        observer,
    )?;
    observer.stage_finished(Stage::Strides);

    observer.stage_started(Stage::Metrics);
    let mid_stances = motion
        .mid_stances
        .filter(|_| settings.strides.boundary == StrideBoundary::MidStance);
    let stride_boundary = match mid_stances {
        Some(_) => StrideBoundary::MidStance,
        None => StrideBoundary::InitialContact,
    };
    let mut strides: Vec<StrideMetrics> = segments
        .iter()
        .zip(&motion.motions)
        .enumerate()
        .map(|(i, (segment, (m, length_m)))| {
            stride_metrics(i, segment, m, *length_m, fs, &settings.metrics)
        })
        .collect();
    // Stance rotation from the gyroscope in the accelerometer's levelled
    // frame (`strides::inertial`): its axes are the foot's, not the tilted
    // sensor's (with the Kalman trajectory, its clipped peaks restored).
    let levelled = &motion.levelled;
    add_rotation_metrics(
        &mut strides,
        &segments,
        &levelled.gyr_rad_s,
        fs,
        motion.headings.as_deref(),
    );
    add_shock_metrics(&mut strides, &segments, &levelled.acc_m_s2, fs);
    if let Some(sd) = &motion.length_sd_m {
        for (s, sd) in strides.iter_mut().zip(sd) {
            s.stride_length_sd_m = sd.map(|sd| sd.total_m());
            s.stride_length_noise_sd_m = sd.map(|sd| sd.noise_m);
        }
    }
    if let Some(bounds) = &mid_stances {
        for (s, &(a, b)) in strides.iter_mut().zip(bounds) {
            rebound(s, a, b, fs);
        }
    }
    let summary = crate::metrics::summary::summarize(
        &strides,
        events.right_initial_contact.len(),
        events.left_initial_contact.len(),
        duration_s,
    );
    observer.stage_finished(Stage::Metrics);

    Ok(Analysis {
        calibration,
        events,
        sample_rate_hz: fs,
        strides,
        summary,
        stride_boundary,
        clipped_gyro_samples,
        sensor_yaw,
    })
}

/// What the cycle detector reads of the swings: whether they are
/// classified, measured once ([`measure_swings`]), and where the gyroscope
/// clipped.
#[derive(Clone, Copy)]
struct SwingMeasures<'a> {
    classify: bool,
    measured: &'a [MeasuredSwing],
    clipped: &'a [bool],
}

/// The cycle detector's events of `series`, the calibrated series turned
/// by `deg` (its swings classified in that frame when `swings` are).
fn cycle_events<S: ImuSamples + ?Sized>(
    series: &S,
    deg: f64,
    e: &CycleEventSettings,
    swings: SwingMeasures<'_>,
) -> Result<GaitEvents, CoreError> {
    if !swings.classify {
        return detect_cycle_events(series, e);
    }
    let classified = classify_measured(swings.measured, deg.to_radians(), e);
    let motion = SwingInput {
        swings: &classified,
        clipped: swings.clipped,
    };
    detect_cycle_events_in(series, motion, e)
}
