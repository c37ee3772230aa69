//! The only code that knows the stage order (DESIGN.md): sensor frame →
//! calibration → events → smoothing → strides → metrics.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use crate::calibration::accelerometer;
use crate::calibration::gait::{self, calibrate_from_gait};
use crate::calibration::rest::{detect_rest, RestPeriod, RestSettings};
use crate::calibration::{calibrate, Calibration, CalibrationReport, CalibrationSettings};
use crate::dsp::butterworth::FilterKind;
use crate::dsp::spectral_filter::{percentile_filter, PercentileFilterSettings};
use crate::error::CoreError;
use crate::events::cycle::direction::{
    classify as classify_measured, measure_swings, travel_direction, TravelDirection,
};
use crate::events::cycle::{
    detect_cycle_events, detect_cycle_events_in, CycleEventSettings, SwingInput,
};
use crate::events::{detect_events, EventSettings, GaitEvents};
use crate::math::{Quat, Vec3};
use crate::metrics::{
    add_rotation_metrics, add_shock_metrics, rebound, stride_metrics, summarize, MetricSettings,
    StrideBoundary, StrideMetrics, Summary,
};
use crate::orientation::madgwick::{Madgwick, MadgwickSettings};
use crate::sensor::ImuSeries;
use crate::strides::attitude::{heading_from_mean, initial_attitude, tilt_from_rest};
use crate::strides::clipping::GyroClipping;
use crate::strides::declip::declip_axes;
use crate::strides::eskf::{self, KalmanSettings, TrajectorySample};
use crate::strides::inertial::{inertial_series, inertial_series_with};
use crate::strides::integration::{global_linear_acceleration, SeedIntegrator, StrideMotion};
use crate::strides::readout::StrideReadout;
use crate::strides::stance::{detect_stances, StanceDetection, StanceSettings};
use crate::strides::zupt::{self, ZuptSettings};
use crate::strides::{segment_strides, StrideSegment};

/// A named set of stage choices, selected with `--method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The 2022 thesis, reproduced faithfully.
    #[default]
    Seed,
    /// The thesis's calibration and events, with zero-velocity-aided
    /// strapdown integration and linear de-drifting over the whole
    /// recording ([`zupt`]).
    Zupt,
    /// Events read inside each gait cycle of the sagittal angular rate
    /// ([`cycle`](crate::events::cycle)) and the Kalman trajectory
    /// ([`eskf`]): the most accurate method.
    GyroZupt,
    /// The thesis's calibration and events with the Kalman trajectory.
    Kalman,
}

impl Method {
    pub const ALL: [Method; 4] = [Method::Seed, Method::Zupt, Method::GyroZupt, Method::Kalman];

    pub fn name(self) -> &'static str {
        match self {
            Method::Seed => "seed",
            Method::Zupt => "zupt",
            Method::GyroZupt => "gyro-zupt",
            Method::Kalman => "kalman",
        }
    }
}

/// Which Phase II detector runs (the swappable stage).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventDetector {
    /// The thesis's three detectors (SPEC §4).
    Seed(EventSettings),
    /// Events inside each gait cycle of ω_x.
    Cycle(CycleEventSettings),
}

impl Default for EventDetector {
    fn default() -> Self {
        EventDetector::Seed(EventSettings::default())
    }
}

/// How Phase IV turns the signals into foot motion (the swappable stage).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Trajectory {
    #[default]
    /// Per stride: `q_s`, Madgwick, double integral from zero velocity at
    /// the landing (SPEC §6–7).
    Seed,
    /// Whole recording: dynamic-β Madgwick, ZUPT and linear de-drifting.
    Zupt(ZuptSettings),
    /// Whole recording: error-state Kalman filter with zero-velocity
    /// updates in every stance and an RTS smoother ([`eskf`]).
    Kalman(KalmanSettings),
}

/// Phase IV.1 noise reduction: a forward-backward Butterworth low-pass of
/// each signal at its own spectral percentile (SPEC §6.1, Table 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothingSettings {
    /// Percentiles for A_x, A_y, A_z (thesis: 60, 60, 70).
    pub acc_percentiles: [f64; 3],
    /// Percentiles for ω_x, ω_y, ω_z (thesis: 90, 90, 90).
    pub gyr_percentiles: [f64; 3],
    pub filter: PercentileFilterSettings,
}

impl Default for SmoothingSettings {
    fn default() -> Self {
        SmoothingSettings {
            acc_percentiles: [60.0, 60.0, 70.0],
            gyr_percentiles: [90.0; 3],
            filter: PercentileFilterSettings::default(),
        }
    }
}

/// Phase IV.3–4 stride processing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrideSettings {
    pub trajectory: Trajectory,
    /// Window at the start of each stride assumed at rest for `q_z`, s
    /// (thesis: 0.25 s, §2.8 footnote 4).
    pub rest_window_s: f64,
    /// Where strides start and end. [`StrideBoundary::MidStance`] needs a
    /// stance detector: with [`Trajectory::Seed`] and [`Trajectory::Zupt`]
    /// strides stay landing to landing ([`Analysis::stride_boundary`] says
    /// which was used).
    pub boundary: StrideBoundary,
}

impl Default for StrideSettings {
    fn default() -> Self {
        StrideSettings {
            trajectory: Trajectory::Seed,
            rest_window_s: 0.25,
            boundary: StrideBoundary::InitialContact,
        }
    }
}

/// Everything the pipeline needs besides the samples.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PipelineSettings {
    pub calibration: CalibrationSettings,
    /// How the sensor sits on the foot about the vertical.
    pub sensor_yaw: SensorYaw,
    pub events: EventDetector,
    pub smoothing: SmoothingSettings,
    pub madgwick: MadgwickSettings,
    pub strides: StrideSettings,
    pub metrics: MetricSettings,
}

impl PipelineSettings {
    /// The stage choices of a method, with every other setting at its default.
    pub fn for_method(method: Method) -> Self {
        let mut s = PipelineSettings::default();
        match method {
            Method::Seed => {}
            Method::Zupt => s.strides.trajectory = Trajectory::Zupt(ZuptSettings::default()),
            Method::Kalman => s.strides.trajectory = Trajectory::Kalman(KalmanSettings::default()),
            Method::GyroZupt => {
                s.strides.trajectory = Trajectory::Kalman(KalmanSettings::default());
                s.events = EventDetector::Cycle(CycleEventSettings::default());
            }
        }
        s
    }
}

/// The sensor's yaw on the foot: the angle from its forward axis (+Y of
/// frame L) to the foot's, counter-clockwise seen from above. The analysis
/// turns the calibrated signals by it, so that +Y is the foot's forward
/// axis for the events (which read the pitch rate on X) and the rotation
/// metrics (roll about Y).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SensorYaw {
    /// From the steps, where the swings are measured (`--method
    /// gyro-zupt`): a device turned in its mount sits a quarter, half or
    /// three quarters of a turn from the foot's axis, so the direction the
    /// foot travels in ([`TravelDirection`]) is rounded to the nearest
    /// quarter turn, and used when at least [`MOUNT_MIN_STEPS`] steps agree
    /// on it ([`MOUNT_MIN_RESULTANT`]). A sensor within 45° of the foot's
    /// axis is left as it is: the foot's own toe-out (≈ 5–20°) is in that
    /// angle, and the events read the sagittal rate well there.
    #[default]
    Auto,
    /// Turned by this many degrees (0: as it is).
    Given(f64),
}

impl SensorYaw {
    /// `auto`, or an angle in degrees (the CLI's `--sensor-yaw`).
    pub fn parse(text: &str) -> Result<SensorYaw, CoreError> {
        match text.trim() {
            "auto" => Ok(SensorYaw::Auto),
            v => match v.parse::<f64>() {
                Ok(deg) if deg.is_finite() => Ok(SensorYaw::Given(deg)),
                _ => Err(CoreError::setting(
                    "sensor_yaw",
                    "takes `auto` or an angle in degrees (e.g. 180 for a sensor mounted backward)",
                )),
            },
        }
    }
}

/// Fewest steps (swings of at least `step_min_length_m`) [`SensorYaw::Auto`]
/// turns the sensor on.
pub const MOUNT_MIN_STEPS: usize = 6;

/// Mean resultant length of the steps' headings (0–1) [`SensorYaw::Auto`]
/// needs: 0.5 is a circular spread of ≈ 67°, which walking and running
/// with turns stay well inside (0.7–1.0 on the shared gait recordings) and
/// shuffling, crawling and turning on the spot do not.
pub const MOUNT_MIN_RESULTANT: f64 = 0.5;

/// How the analysis turned the sensor ([`SensorYaw`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorYawReport {
    /// The yaw the signals were turned by, degrees in (−180, 180].
    pub applied_deg: f64,
    pub source: YawSource,
    /// The foot's travel direction in the sensor's frame, where the swings
    /// were measured.
    pub travel: Option<TravelDirection>,
    /// The turn the steps proposed (their travel 45° or more off the
    /// sensor's axis) when, read with the sensor as it is, the landings
    /// matched the impacts better ([`landing_impact`]): it was kept as it
    /// is (a walk backward or sideways, not a turned sensor).
    pub rejected_deg: Option<f64>,
}

/// After a landing, the impact window of the shock metrics (one window
/// for both): from `.0` before to `.1` after it.
pub use crate::metrics::shock::IMPACT_WINDOW_S;

/// How strongly the impacts follow the `landings` (samples) of `series`:
/// the median over the landings of the largest rate of change of ‖a‖
/// (m/s³, frame-free) in [`IMPACT_WINDOW_S`]. 0 without a landing.
pub fn landing_impact(series: &ImuSeries, landings: &[usize]) -> f64 {
    let fs = series.sample_rate_hz;
    let acc = &series.acc_m_s2;
    let (before, after) = (
        libm::round(IMPACT_WINDOW_S.0 * fs) as usize,
        libm::round(IMPACT_WINDOW_S.1 * fs) as usize,
    );
    let mut peaks: Vec<f64> = landings
        .iter()
        .filter_map(|&k| {
            let (a, b) = (k.saturating_sub(before).max(1), (k + after).min(acc.len()));
            (a < b).then(|| {
                (a..b)
                    .map(|i| (acc[i].norm() - acc[i - 1].norm()).abs() * fs)
                    .fold(0.0, f64::max)
            })
        })
        .collect();
    if peaks.is_empty() {
        return 0.0;
    }
    peaks.sort_by(f64::total_cmp);
    peaks[peaks.len() / 2]
}

/// Where [`SensorYawReport::applied_deg`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YawSource {
    /// From the steps ([`SensorYaw::Auto`]).
    Estimated,
    /// [`SensorYaw::Given`].
    Given,
    /// [`SensorYaw::Auto`] with a method that measures no swings: as it is.
    #[default]
    AsIs,
}

impl YawSource {
    pub fn name(self) -> &'static str {
        match self {
            YawSource::Estimated => "estimated",
            YawSource::Given => "given",
            YawSource::AsIs => "as-is",
        }
    }
}

/// `deg` in (−180, 180].
fn wrap_deg(deg: f64) -> f64 {
    let d = libm::fmod(deg, 360.0) + 0.0; // + 0.0: no −0
    if d > 180.0 {
        d - 360.0
    } else if d <= -180.0 {
        d + 360.0
    } else {
        d
    }
}

/// The quarter turn nearest `deg`, degrees in (−180, 180].
pub fn nearest_quarter_turn_deg(deg: f64) -> f64 {
    wrap_deg(libm::round(deg / 90.0) * 90.0)
}

/// The yaw [`SensorYaw::Auto`] applies for the travel direction found.
fn mount_yaw_deg(travel: Option<&TravelDirection>) -> f64 {
    match travel {
        Some(t) if t.swings >= MOUNT_MIN_STEPS && t.resultant >= MOUNT_MIN_RESULTANT => {
            nearest_quarter_turn_deg(t.heading_rad.to_degrees())
        }
        _ => 0.0,
    }
}

/// Both sensors of `series` expressed in a frame turned by `deg` about Z
/// (counter-clockwise seen from above): its +Y is the old frame's direction
/// `deg` from +Y. Quarter turns are exact (axes swapped and negated). The
/// calibrated series keeps the gyroscope in the sensor's own axes (only the
/// accelerometer is levelled by K_A), so there both are turned about the
/// sensor's Z: a device turned in its mount turns about that axis, and for
/// another angle the difference from the levelled vertical is at most the
/// sensor's tilt.
pub fn turn_about_z(series: &mut ImuSeries, deg: f64) {
    let Some((s, c)) = turn_sin_cos(deg) else {
        return;
    };
    // v' = R_z(−d) v.
    let turn = |v: &mut Vec3| *v = turn_by(*v, s, c);
    series.acc_m_s2.iter_mut().for_each(turn);
    series.gyr_rad_s.iter_mut().for_each(turn);
}

/// One vector turned as [`turn_about_z`] turns a series.
pub fn turned_about_z(v: Vec3, deg: f64) -> Vec3 {
    turn_sin_cos(deg).map_or(v, |(s, c)| turn_by(v, s, c))
}

/// `(sin, cos)` of a turn by `deg`, exact for quarter turns; `None` for none.
fn turn_sin_cos(deg: f64) -> Option<(f64, f64)> {
    let d = wrap_deg(deg);
    if d == 0.0 {
        return None;
    }
    Some(match d {
        90.0 => (1.0, 0.0),
        180.0 => (0.0, -1.0),
        -90.0 => (-1.0, 0.0),
        _ => {
            let r = d.to_radians();
            (libm::sin(r), libm::cos(r))
        }
    })
}

/// `R_z(−d) v` for `(sin d, cos d)`.
fn turn_by(v: Vec3, s: f64, c: f64) -> Vec3 {
    let (x, y) = (v.x(), v.y());
    Vec3::new(c * x + s * y, -s * x + c * y, v.z())
}

/// The pipeline stages, for timings and progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Calibration,
    Events,
    Smoothing,
    Strides,
    Metrics,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Calibration => "calibration",
            Stage::Events => "events",
            Stage::Smoothing => "smoothing",
            Stage::Strides => "strides",
            Stage::Metrics => "metrics",
        }
    }
}

/// Watches the pipeline run (timings, progress). The core has no clock: the
/// caller measures time in these callbacks.
pub trait Observer {
    fn stage_started(&mut self, _stage: Stage) {}
    fn stage_finished(&mut self, _stage: Stage) {}
    /// `done` of `total` units of work of a stage are finished.
    fn progress(&mut self, _stage: Stage, _done: usize, _total: usize) {}
    /// Whether [`Observer::trajectory`] should be called (building the
    /// samples of the `zupt` trajectory costs a pass).
    fn wants_trajectory(&self) -> bool {
        false
    }
    /// The foot trajectory's sample `k`, in time order, for the methods
    /// that estimate one over the whole recording (`gyro-zupt`, `kalman`,
    /// `zupt`; the seed integrates each stride on its own and gives none).
    fn trajectory(&mut self, _k: usize, _sample: &TrajectorySample) {}
    /// The caller analyses the recording in parts (the CLI: between
    /// `time_s` gaps): what follows belongs to part `number` (1, 2, …,
    /// counting the parts too short to analyse).
    fn part(&mut self, _number: usize) {}
}

impl Observer for () {}

/// Where the rest period of a calibration came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum RestSource {
    /// Given by the caller (`--rest`).
    Given,
    /// Detected at the start of the recording (the normal case).
    Detected,
    /// No rest at the start: the first still run of at least the rest's
    /// `min_duration_s` (0.5 s) anywhere in the recording was used.
    Fallback,
    /// No still run anywhere: calibrated from the gait itself
    /// ([`crate::calibration::gait`]); `rest_s` is the middle of the first
    /// stance (the trajectory's initial attitude), the calibration used
    /// every stance.
    Gait,
}

pub use crate::calibration::rest::FALLBACK_MIN_REST_S;

/// A calibration with the rest it came from and its losses.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CalibrationResult {
    pub calibration: Calibration,
    pub report: CalibrationReport,
    /// The rest period used, in seconds `[start, end)`.
    pub rest_s: (f64, f64),
    pub rest_source: RestSource,
}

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

/// Without a rest at the start and no saved calibration's own, the
/// trajectory's initial tilt is taken from this many seconds at the start;
/// the first zero-velocity update corrects it.
const TILT_FALLBACK_S: f64 = 0.25;

/// The rest: given, detected within the first seconds, or (fallback) the
/// first still run of at least the rest's `min_duration_s` anywhere.
fn find_rest(
    series: &ImuSeries,
    settings: &RestSettings,
    given: Option<RestPeriod>,
) -> Result<(RestPeriod, RestSource), CoreError> {
    if let Some(r) = given {
        return Ok((r, RestSource::Given));
    }
    match detect_rest(series, settings) {
        Ok(r) => Ok((r, RestSource::Detected)),
        Err(first) => {
            let relaxed = RestSettings {
                min_duration_s: settings.min_duration_s,
                max_start_s: series.duration_s(),
                ..*settings
            };
            // Report the error of the normal search if the relaxed one fails too.
            let r = detect_rest(series, &relaxed).map_err(|_| first)?;
            Ok((r, RestSource::Fallback))
        }
    }
}

/// A `[start, end)` in seconds as samples of a series of `len` samples.
fn rest_samples(rest_s: (f64, f64), fs: f64, len: usize) -> core::ops::Range<usize> {
    let at = |t: f64| (libm::round(t * fs).max(0.0) as usize).min(len);
    at(rest_s.0)..at(rest_s.1)
}

/// Phase I on its own (`siana calibrate`): finds the rest (or uses `rest`)
/// and calibrates from it.
pub fn calibrate_series(
    series: &ImuSeries,
    settings: &CalibrationSettings,
    rest: Option<RestPeriod>,
) -> Result<CalibrationResult, CoreError> {
    series.validate()?;
    let fs = series.sample_rate_hz;
    let (rest, rest_source) = match find_rest(series, &settings.rest, rest) {
        Ok(found) => found,
        Err(CoreError::NoRest(mut seen)) => {
            settings.validate()?;
            let gait = calibrate_from_gait(series).map_err(|why| {
                seen.gait = Some(why);
                CoreError::NoRest(seen)
            })?;
            let r = gait.first_stance;
            return Ok(CalibrationResult {
                calibration: gait.calibration,
                report: CalibrationReport {
                    accelerometer_loss_before: gait.accelerometer_loss.0,
                    accelerometer_loss_after: gait.accelerometer_loss.1,
                    // No rest windows for eq. 18: K_ω is the identity.
                    gyroscope_loss_before: 0.0,
                    gyroscope_loss_after: 0.0,
                    accelerometer_iterations: 0,
                    gyroscope_iterations: 0,
                },
                rest_s: (r.start as f64 / fs, r.end as f64 / fs),
                rest_source: RestSource::Gait,
            });
        }
        Err(e) => return Err(e),
    };
    let (mut calibration, mut report) = calibrate(series, rest, settings)?;
    // What one rest cannot see, the gait can: the accelerometer offset.
    let gain = libm::cbrt(calibration.k_a.determinant());
    if let Some(o) = gait::stances_of(series, calibration.gyro_bias_rad_s, gain)
        .ok()
        .filter(|_| settings.gait_acc_offset)
        .and_then(|st| {
            let g_hat = Vec3::mean(&series.acc_m_s2[rest.start..rest.end]).unwrap_or(Vec3::Z);
            gait::accelerometer_offset(series, calibration.gyro_bias_rad_s, g_hat, &st)
        })
    {
        let shifted: Vec<Vec3> = series.acc_m_s2[rest.start..rest.end]
            .iter()
            .map(|&a| a - o)
            .collect();
        let fit = accelerometer::fit_accelerometer(&shifted, &settings.accelerometer)?;
        calibration.k_a = fit.k_a;
        calibration.acc_offset_m_s2 = Some(o);
        report.accelerometer_loss_after = fit.loss_after;
        report.accelerometer_iterations = fit.iterations;
    }
    Ok(CalibrationResult {
        calibration,
        report,
        rest_s: (rest.start as f64 / fs, rest.end as f64 / fs),
        rest_source,
    })
}

/// Both sensors in one frame (`strides::inertial`) and the stances found
/// on it: with the Kalman trajectory `kalman`, its clipped gyroscope
/// readings found on the raw rates ([`GyroClipping`], their count added to
/// `clipped`), its shape restoration if enabled (`declip`) and its stance
/// settings.
fn strapdown_input(
    series: &ImuSeries,
    calibration: &Calibration,
    kalman: Option<&KalmanSettings>,
    clipped: &mut usize,
) -> Result<(ImuSeries, StanceDetection, GyroClipping), CoreError> {
    let clipping = match kalman {
        Some(k) => gyro_clipping(series, calibration, k),
        None => GyroClipping::default(),
    };
    let mut restored = 0;
    let inertial = match kalman {
        Some(k) => inertial_series_with(series, calibration, |g| {
            restored = declip_axes(g, &k.declip)
        }),
        None => inertial_series(series, calibration),
    };
    *clipped = clipping.readings.max(restored);
    let stance = kalman.map_or_else(StanceSettings::default, |k| k.stance);
    let detection = detect_stances(&inertial, &stance)?;
    Ok((inertial, detection, clipping))
}

/// The Kalman trajectory ([`eskf::estimate_each_clipped`]) of `inertial`
/// with its stances `detection`, handed to `sink` in time order. When the
/// gyroscope clipped, earlier passes ([`ClipSettings::passes`]) restore the
/// clipped rates of `inertial` from the stances around them
/// ([`GyroClipping::restore`]) and the last pass starts from those (an
/// iterated smoother); without clipping, one pass.
///
/// [`ClipSettings::passes`]: crate::strides::clipping::ClipSettings::passes
pub fn kalman_trajectory_each<F: FnMut(usize, &TrajectorySample)>(
    inertial: &mut ImuSeries,
    detection: &StanceDetection,
    clipping: &GyroClipping,
    rest: core::ops::Range<usize>,
    settings: &KalmanSettings,
    sink: F,
) -> Result<(), CoreError> {
    let clipping = (!clipping.is_empty()).then_some(clipping);
    if let Some(c) = clipping {
        let dt_s = 1.0 / inertial.sample_rate_hz;
        for _ in 1..settings.clipping.passes {
            let mut smoothed = Vec::new();
            eskf::estimate_each_clipped(
                inertial,
                detection,
                Some(c),
                rest.clone(),
                settings,
                |i, s| {
                    if c.near_clipped(i) {
                        smoothed.push((i, s.orientation));
                    }
                },
            )?;
            c.restore(&mut inertial.gyr_rad_s, &smoothed, dt_s);
        }
    }
    eskf::estimate_each_clipped(inertial, detection, clipping, rest, settings, sink)
}

/// The clipped gyroscope readings of the raw `series` as the Kalman
/// trajectory `kalman` finds them, mapped into the trajectory's frame.
pub fn gyro_clipping(
    series: &ImuSeries,
    calibration: &Calibration,
    kalman: &KalmanSettings,
) -> GyroClipping {
    GyroClipping::detect(&series.gyr_rad_s, &kalman.clipping, &kalman.declip)
        .in_frame_of(calibration)
}

/// The whole pipeline. `calibration` reuses a saved calibration instead of
/// computing one (a device is calibrated once, used many times); `rest`
/// overrides the automatic rest detection.
pub fn analyze(
    series: &ImuSeries,
    settings: &PipelineSettings,
    calibration: Option<&CalibrationResult>,
    rest: Option<RestPeriod>,
    observer: &mut dyn Observer,
) -> Result<Analysis, CoreError> {
    series.validate()?;
    settings.metrics.validate()?;
    let fs = series.sample_rate_hz;

    observer.stage_started(Stage::Calibration);
    let calibration_given = calibration.is_some();
    let calibration = match calibration {
        Some(c) => *c,
        None => calibrate_series(series, &settings.calibration, rest)?,
    };
    // The trajectory's initial tilt comes from this recording's own rest:
    // the one it was calibrated from, or, with a calibration saved from
    // another recording, the rest found here as Phase I would find it.
    let own_rest = match calibration_given {
        false => rest_samples(calibration.rest_s, fs, series.len()),
        true => find_rest(series, &settings.calibration.rest, rest)
            .map(|(r, _)| r.start..r.end)
            .unwrap_or(0..(libm::round(TILT_FALLBACK_S * fs) as usize).min(series.len())),
    };
    let mut calibrated = calibration.calibration.apply(series);
    observer.stage_finished(Stage::Calibration);

    observer.stage_started(Stage::Events);
    // Both sensors in one frame (`strides::inertial`) and the stances found
    // on it, made once for the swing classification of the events and for
    // the Kalman trajectory (with its clipped gyro peaks restored: lost
    // rotation tilts the gravity a strapdown removes).
    let kalman = match settings.strides.trajectory {
        Trajectory::Kalman(k) => Some(k),
        _ => None,
    };
    let classify =
        matches!(&settings.events, EventDetector::Cycle(e) if e.step_min_length_m.is_finite());
    let mut clipped_gyro_samples = 0;
    let mut shared = match classify || kalman.is_some() {
        true => Some(strapdown_input(
            series,
            &calibration.calibration,
            kalman.as_ref(),
            &mut clipped_gyro_samples,
        )?),
        false => None,
    };
    // The swings, measured once: for the sensor's yaw and the events.
    let measured = match (&shared, classify) {
        (Some((inertial, detection, _)), true) => measure_swings(inertial, &detection.stances),
        _ => Vec::new(),
    };
    let travel = match &settings.events {
        EventDetector::Cycle(e) if classify => travel_direction(&measured, e.step_min_length_m),
        _ => None,
    };
    if let SensorYaw::Given(d) = settings.sensor_yaw {
        if !d.is_finite() {
            return Err(CoreError::setting(
                "sensor_yaw",
                "must be a finite angle in degrees",
            ));
        }
    }
    let mut sensor_yaw = SensorYawReport {
        applied_deg: match settings.sensor_yaw {
            SensorYaw::Auto => mount_yaw_deg(travel.as_ref()),
            SensorYaw::Given(d) => wrap_deg(d),
        },
        source: match settings.sensor_yaw {
            SensorYaw::Given(_) => YawSource::Given,
            SensorYaw::Auto if classify => YawSource::Estimated,
            SensorYaw::Auto => YawSource::AsIs,
        },
        travel,
        rejected_deg: None,
    };
    // Where the gyroscope clipped (the toe-off of a clipped push-off).
    let clipped: Vec<bool> = match &shared {
        Some((_, _, c)) if !c.is_empty() => (0..series.len()).map(|k| c.near_clipped(k)).collect(),
        _ => Vec::new(),
    };
    // The events of `series`, the calibrated series turned by `deg`.
    let events_of = |series: &ImuSeries, deg: f64| -> Result<GaitEvents, CoreError> {
        Ok(match &settings.events {
            EventDetector::Seed(e) => detect_events(series, e)?,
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
    let proposed = sensor_yaw.applied_deg;
    let events = if sensor_yaw.source == YawSource::Estimated && proposed != 0.0 {
        // Steps that go backward or sideways along the sensor could also
        // be a walk backward (or sideways) from start to end with the
        // sensor on the foot's axis: read as it is, its landings fall on
        // the impacts; read turned, elsewhere (a backward walk's
        // lift-offs). The reading whose landings the impacts follow is kept.
        let mut turned = calibrated.clone();
        turn_about_z(&mut turned, proposed);
        let on_turned = events_of(&turned, proposed)?;
        let as_is = events_of(&calibrated, 0.0)?;
        let impact = |e: &GaitEvents| landing_impact(&calibrated, &e.right_initial_contact);
        if impact(&as_is) > impact(&on_turned) {
            sensor_yaw.applied_deg = 0.0;
            sensor_yaw.rejected_deg = Some(proposed);
            as_is
        } else {
            calibrated = turned;
            on_turned
        }
    } else {
        turn_about_z(&mut calibrated, proposed);
        events_of(&calibrated, proposed)?
    };
    let yaw = sensor_yaw.applied_deg;
    if let Some((inertial, _, clipping)) = &mut shared {
        turn_about_z(inertial, yaw);
        clipping.map_axes(|v| turned_about_z(v, yaw));
    }
    let inertial_of = |s: &ImuSeries| {
        let mut i = inertial_series(s, &calibration.calibration);
        turn_about_z(&mut i, yaw);
        i
    };
    observer.stage_finished(Stage::Events);

    observer.stage_started(Stage::Strides);
    let segments = segment_strides(&events);
    let mut motions = Vec::with_capacity(segments.len());
    // The mid-stances around each stride's swing, where the trajectory has them.
    let mut mid_stances: Option<Vec<(usize, usize)>> = None;
    let mut headings: Option<Vec<Option<f64>>> = None;
    // Both sensors in the accelerometer's levelled frame, kept from the
    // trajectory for the rotation metrics (one whole-series copy, not two).
    let mut levelled: Option<ImuSeries> = None;
    match settings.strides.trajectory {
        Trajectory::Seed => {
            // Phase IV.1 belongs to the seed's integration only.
            observer.stage_started(Stage::Smoothing);
            let smooth = smooth(&calibrated, &settings.smoothing)?;
            observer.stage_finished(Stage::Smoothing);
            for (i, segment) in segments.iter().enumerate() {
                let mut m = seed_stride_motion(&smooth, segment, settings)?;
                // Each stride's double integral from rest at its landing
                // drifts (the bundled level jog reads grades of 12–41 %):
                // its rise is no grade, so the running power is read on
                // the flat.
                m.vertical_displacement_m = f64::NAN;
                motions.push((m, m.forward_displacement_m));
                observer.progress(Stage::Strides, i + 1, segments.len());
            }
        }
        Trajectory::Zupt(z) => {
            // The zero-velocity detector needs the unsmoothed signals: the
            // low-pass spreads the swing's rotation into the stance. Both
            // sensors must share one frame for strapdown (`strides::inertial`).
            let inertial = shared
                .take()
                .map_or_else(|| inertial_of(series), |(s, _, _)| s);
            let still = zupt::detect_still(&inertial, &z);
            let traj = zupt::integrate(&inertial, &still, own_rest.clone(), &z)?;
            if observer.wants_trajectory() {
                for k in 0..traj.position_m.len() {
                    observer.trajectory(
                        k,
                        &TrajectorySample {
                            orientation: traj.orientation[k],
                            linear_acc_m_s2: traj.linear_acc_m_s2[k],
                            velocity_m_s: traj.velocity_m_s[k],
                            position_m: traj.position_m[k],
                            zero_velocity: traj.still[k],
                        },
                    );
                }
            }
            motions.extend(segments.iter().map(|seg| zupt::stride_motion(&traj, seg)));
            levelled = Some(inertial);
        }
        Trajectory::Kalman(k) => {
            // Strides are read off as the smoother hands the samples out:
            // no whole-recording trajectory is kept.
            // The declipped series and its stances (made before the events).
            let (mut inertial, detection, clipping) = match shared.take() {
                Some(made) => made,
                None => {
                    let (mut i, d, mut c) = strapdown_input(
                        series,
                        &calibration.calibration,
                        Some(&k),
                        &mut clipped_gyro_samples,
                    )?;
                    turn_about_z(&mut i, yaw);
                    c.map_axes(|v| turned_about_z(v, yaw));
                    (i, d, c)
                }
            };
            let mut strides = StrideReadout::new(&segments, &detection.stances, inertial.len());
            let wants = observer.wants_trajectory();
            // The trajectory's passes restore the clipped rates in a copy:
            // the rotation metrics read the rates as measured (a clipped
            // impact's restored excess is the trajectory's estimate, not a
            // measured stance rate), as the stream does.
            let mut restored = (!clipping.is_empty()).then(|| inertial.clone());
            let rest = own_rest.clone();
            kalman_trajectory_each(
                restored.as_mut().unwrap_or(&mut inertial),
                &detection,
                &clipping,
                rest,
                &k,
                |i, sample| {
                    strides.push(i, sample);
                    if wants {
                        observer.trajectory(i, sample);
                    }
                },
            )?;
            mid_stances = Some(strides.mid_stances());
            headings = Some(strides.headings_rad());
            motions.extend(strides.finish());
            levelled = Some(inertial);
        }
    }
    observer.stage_finished(Stage::Strides);

    observer.stage_started(Stage::Metrics);
    let mid_stances =
        mid_stances.filter(|_| settings.strides.boundary == StrideBoundary::MidStance);
    let stride_boundary = match mid_stances {
        Some(_) => StrideBoundary::MidStance,
        None => StrideBoundary::InitialContact,
    };
    let mut strides: Vec<StrideMetrics> = segments
        .iter()
        .zip(&motions)
        .enumerate()
        .map(|(i, (segment, (motion, length_m)))| {
            stride_metrics(i, segment, motion, *length_m, fs, &settings.metrics)
        })
        .collect();
    // Stance rotation from the gyroscope in the accelerometer's levelled
    // frame (`strides::inertial`): its axes are the foot's, not the tilted
    // sensor's (with the Kalman trajectory, its clipped peaks restored).
    let levelled = levelled.unwrap_or_else(|| inertial_of(series));
    add_rotation_metrics(
        &mut strides,
        &segments,
        &levelled.gyr_rad_s,
        fs,
        headings.as_deref(),
    );
    add_shock_metrics(&mut strides, &segments, &levelled.acc_m_s2, fs);
    if let Some(bounds) = &mid_stances {
        for (s, &(a, b)) in strides.iter_mut().zip(bounds) {
            rebound(s, a, b, fs);
        }
    }
    let summary = summarize(
        &strides,
        events.right_initial_contact.len(),
        events.left_initial_contact.len(),
        series.duration_s(),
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

/// Phase IV.1: each of the six signals low-passed at its own percentile.
fn smooth(series: &ImuSeries, settings: &SmoothingSettings) -> Result<ImuSeries, CoreError> {
    let fs = series.sample_rate_hz;
    let lowpass = |x: Vec<f64>, percentile: f64| {
        percentile_filter(&x, fs, FilterKind::LowPass, percentile, &settings.filter)
            .map(|f| f.signal)
    };
    let mut acc = [Vec::new(), Vec::new(), Vec::new()];
    let mut gyr = [Vec::new(), Vec::new(), Vec::new()];
    for axis in 0..3 {
        acc[axis] = lowpass(series.acc_axis(axis), settings.acc_percentiles[axis])?;
        gyr[axis] = lowpass(series.gyr_axis(axis), settings.gyr_percentiles[axis])?;
    }
    let join = |c: &[Vec<f64>; 3]| -> Vec<Vec3> {
        (0..series.len())
            .map(|i| Vec3::new(c[0][i], c[1][i], c[2][i]))
            .collect()
    };
    Ok(ImuSeries {
        sample_rate_hz: fs,
        acc_m_s2: join(&acc),
        gyr_rad_s: join(&gyr),
    })
}

/// Phase IV.3–4 for one stride: `q_s`, Madgwick from `q_s`, rotation to the
/// global frame, gravity removed, seed integration.
fn seed_stride_motion(
    series: &ImuSeries,
    segment: &StrideSegment,
    settings: &PipelineSettings,
) -> Result<StrideMotion, CoreError> {
    let fs = series.sample_rate_hz;
    let acc = &series.acc_m_s2[segment.start..segment.end];
    let gyr = &series.gyr_rad_s[segment.start..segment.end];
    let rest_len = (libm::round(settings.strides.rest_window_s * fs) as usize).clamp(1, acc.len());
    let q_z = tilt_from_rest(Vec3::mean(&acc[..rest_len]).unwrap_or(Vec3::Z));
    let tilted: Vec<Vec3> = acc.iter().map(|&a| q_z.rotate(a)).collect();
    let q_xy = heading_from_mean(Vec3::mean(&tilted).unwrap_or(Vec3::ZERO));
    let q_s: Quat = initial_attitude(q_z, q_xy);

    let mut filter = Madgwick::new(&settings.madgwick, fs, q_s)?;
    let mut integrator = SeedIntegrator::new(series.dt_s());
    for (k, (&a, &w)) in acc.iter().zip(gyr).enumerate() {
        // The first sample is taken at q_s itself; the filter then advances.
        let q = if k == 0 { q_s } else { filter.update(w, a) };
        let is_toe_off = segment.toe_off == Some(segment.start + k);
        integrator.push(global_linear_acceleration(q, a), is_toe_off);
    }
    integrator
        .finish()
        .ok_or_else(|| CoreError::input("empty stride"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn travel(deg: f64, resultant: f64, swings: usize) -> TravelDirection {
        TravelDirection {
            heading_rad: deg.to_radians(),
            resultant,
            swings,
        }
    }

    #[test]
    fn auto_turns_only_a_clear_quarter_turn_or_more() {
        let yaw = |t: TravelDirection| mount_yaw_deg(Some(&t));
        // The foot's toe-out and a sensor on the foot's axis: as it is.
        assert_eq!(yaw(travel(29.0, 0.97, 30)), 0.0);
        assert_eq!(yaw(travel(-44.0, 0.97, 30)), 0.0);
        // A device turned in its mount.
        assert_eq!(yaw(travel(46.0, 0.97, 30)), 90.0);
        assert_eq!(yaw(travel(-177.0, 0.99, 12)), 180.0);
        assert_eq!(yaw(travel(178.0, 0.99, 12)), 180.0);
        assert_eq!(yaw(travel(-95.0, 0.9, 6)), -90.0);
        // Too few steps, or steps every way (shuffling, turning on the spot).
        assert_eq!(yaw(travel(180.0, 0.99, MOUNT_MIN_STEPS - 1)), 0.0);
        assert_eq!(yaw(travel(180.0, 0.49, 30)), 0.0);
        assert_eq!(mount_yaw_deg(None), 0.0);
    }

    #[test]
    fn a_quarter_turn_maps_the_axes_exactly() {
        let series = |v: Vec3| ImuSeries {
            sample_rate_hz: 100.0,
            acc_m_s2: alloc::vec![v],
            gyr_rad_s: alloc::vec![v * 2.0],
        };
        let v = Vec3::new(0.3, -1.7, 9.0);
        for (deg, want) in [
            (90.0, Vec3::new(-1.7, -0.3, 9.0)),
            (180.0, Vec3::new(-0.3, 1.7, 9.0)),
            (-90.0, Vec3::new(1.7, 0.3, 9.0)),
            (270.0, Vec3::new(1.7, 0.3, 9.0)),
            (360.0, v),
        ] {
            let mut s = series(v);
            turn_about_z(&mut s, deg);
            assert_eq!((s.acc_m_s2[0], s.gyr_rad_s[0]), (want, want * 2.0), "{deg}");
        }
        // The foot's forward direction, `deg` from the sensor's +Y, becomes +Y.
        let mut s = series(Vec3::new(-libm::sin(0.5), libm::cos(0.5), 0.0));
        turn_about_z(&mut s, 0.5f64.to_degrees());
        assert!(
            (s.acc_m_s2[0] - Vec3::Y).norm() < 1e-12,
            "{:?}",
            s.acc_m_s2[0]
        );
    }

    #[test]
    fn the_landings_impacts_follow_score_higher() {
        // 1 g with a 3 g, 10 ms burst 20 ms after each of three landings.
        let fs = 200.0;
        let landings = [100usize, 300, 500];
        let acc = (0..700)
            .map(|k| {
                let burst = landings.iter().any(|&l| (l + 4..l + 6).contains(&k));
                Vec3::Z * if burst { 30.0 } else { 9.8 }
            })
            .collect();
        let series = ImuSeries {
            sample_rate_hz: fs,
            acc_m_s2: acc,
            gyr_rad_s: alloc::vec![Vec3::ZERO; 700],
        };
        let on = landing_impact(&series, &landings);
        assert!((on - 20.2 * fs).abs() < 1e-9, "{on}");
        // Landings 100 ms before or 215 ms after the bursts: no impact
        // follows them.
        assert_eq!(landing_impact(&series, &[84, 284, 484]), 0.0);
        assert_eq!(landing_impact(&series, &[148, 348, 548]), 0.0);
        assert_eq!(landing_impact(&series, &[]), 0.0);
    }

    #[test]
    fn sensor_yaw_parses_auto_and_degrees_only() {
        assert_eq!(SensorYaw::parse("auto").unwrap(), SensorYaw::Auto);
        assert_eq!(SensorYaw::parse(" -90 ").unwrap(), SensorYaw::Given(-90.0));
        for bad in ["", "backward", "inf", "NaN", "90deg"] {
            assert!(SensorYaw::parse(bad).is_err(), "{bad}");
        }
    }
}
