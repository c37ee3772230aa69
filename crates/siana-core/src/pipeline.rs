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
use crate::events::cycle::direction::{
    classify as classify_measured, measure_swings, travel_direction,
};
use crate::events::cycle::{detect_cycle_events, detect_cycle_events_in, SwingInput};
use crate::events::{detect_events, GaitEvents};
use crate::metrics::{
    add_rotation_metrics, add_shock_metrics, rebound, stride_metrics, StrideBoundary,
    StrideMetrics, Summary,
};
use crate::sensor::ImuSeries;
use crate::sensor_yaw::{events_in_foot_frame, turn_about_z, turned_about_z, SensorYawReport};
use crate::strides::segment_strides;
use crate::strides::inertial::inertial_series;
use crate::strides::strapdown::strapdown_input;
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

/// [`analyze`] of a series the caller hands over: it is calibrated in
/// place (after the trajectories' input is made from it), so the
/// recording is held in memory twice at most (the calibrated series and
/// both sensors in one frame, `strides::inertial`), and the calibrated
/// copy is dropped once the events are found when the trajectory does not
/// read it (the Kalman and zero-velocity trajectories). The results are
/// bit-identical to [`analyze`]'s: each sample goes through the same
/// arithmetic.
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
    // Both sensors in one frame (`strides::inertial`) and the stances found
    // on it, made once for the swing classification of the events and for
    // the Kalman trajectory (with its clipped gyro peaks restored: lost
    // rotation tilts the gravity a strapdown removes).
    let kalman = match settings.strides.trajectory {
        TrajectoryMethod::Kalman(k) => Some(k),
        _ => None,
    };
    let classify =
        matches!(&settings.events, EventDetector::Cycle(e) if e.step_min_length_m.is_finite());
    let mut clipped_gyro_samples = 0;
    let mut shared = match classify || kalman.is_some() {
        true => Some(strapdown_input(
            &series,
            &calibration.calibration,
            kalman.as_ref(),
            &mut clipped_gyro_samples,
        )?),
        false => None,
    };
    // Without them, the trajectories still read both sensors in one frame
    // (and the metrics the levelled rates): made now, from the raw series,
    // which then becomes the calibrated one in place.
    let plain = match &shared {
        None => Some(inertial_series(&series, &calibration.calibration)),
        Some(_) => None,
    };
    let mut calibrated = series;
    calibration.calibration.apply_in_place(&mut calibrated);
    // The swings, measured once: for the sensor's yaw and the events.
    let measured = match (&shared, classify) {
        (Some((inertial, detection, _)), true) => measure_swings(inertial, &detection.stances),
        _ => Vec::new(),
    };
    let travel = match &settings.events {
        EventDetector::Cycle(e) if classify => travel_direction(&measured, e.step_min_length_m),
        _ => None,
    };
    // Where the gyroscope clipped (the toe-off of a clipped push-off).
    let clipped: Vec<bool> = match &shared {
        Some((_, _, c)) if !c.is_empty() => (0..n).map(|k| c.near_clipped(k)).collect(),
        _ => Vec::new(),
    };
    // The events of `series`, the calibrated series turned by `deg`.
    let events_of = |series: &ImuSeries, deg: f64| -> Result<GaitEvents, CoreError> {
        Ok(match &settings.events {
            EventDetector::Thesis(e) => detect_events(series, e)?,
            EventDetector::Cycle(e) if classify => {
                let swings = classify_measured(&measured, deg.to_radians(), e);
                let motion = SwingInput {
                    swings: &swings,
                    clipped: &clipped,
                };
                detect_cycle_events_in(series, motion, e)?
            }
            EventDetector::Cycle(e) => detect_cycle_events(series, e)?,
        })
    };
    let (events, sensor_yaw) = events_in_foot_frame(
        &mut calibrated,
        settings.sensor_yaw,
        travel,
        classify,
        events_of,
    )?;
    let yaw = sensor_yaw.applied_deg;
    if let Some((inertial, _, clipping)) = &mut shared {
        turn_about_z(inertial, yaw);
        clipping.map_axes(|v| turned_about_z(v, yaw));
    }
    observer.stage_finished(Stage::Events);

    observer.stage_started(Stage::Strides);
    let segments = segment_strides(&events);
    let motion = foot_motion(
        MotionInput {
            calibrated,
            shared,
            plain,
            own_rest,
            yaw_deg: yaw,
            segments: &segments,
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
