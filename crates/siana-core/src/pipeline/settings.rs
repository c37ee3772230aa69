//! The pipeline's settings: a method's stage choices ([`Method`]) and every
//! stage's settings ([`PipelineSettings`]).

use crate::calibration::CalibrationSettings;
use crate::events::cycle::CycleEventSettings;
use crate::events::EventSettings;
use crate::metrics::{MetricSettings, StrideBoundary};
use crate::orientation::madgwick::MadgwickSettings;
use crate::sensor_yaw::SensorYaw;
use crate::strides::eskf::KalmanSettings;
use crate::strides::thesis::SmoothingSettings;
use crate::strides::zupt::ZuptSettings;

/// A named set of stage choices, selected with `--method` (by
/// [`Method::name`]: the names the CLI, the outputs and the docs use).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// `seed`: the 2022 thesis (the project's seed), reproduced faithfully.
    #[default]
    Thesis,
    /// `zupt`: the thesis's calibration and events, with zero-velocity-aided
    /// strapdown integration and linear de-drifting over the whole
    /// recording ([`zupt`](crate::strides::zupt)).
    Zupt,
    /// `gyro-zupt`: events read inside each gait cycle of the sagittal
    /// angular rate ([`cycle`](crate::events::cycle)) and the Kalman
    /// trajectory ([`eskf`](crate::strides::eskf), zero-velocity updates in
    /// every stance): the most accurate method.
    CycleKalman,
    /// `kalman`: the thesis's calibration and events with the Kalman
    /// trajectory.
    Kalman,
}

impl Method {
    pub const ALL: [Method; 4] = [Method::Thesis, Method::Zupt, Method::CycleKalman, Method::Kalman];

    pub fn name(self) -> &'static str {
        match self {
            Method::Thesis => "seed",
            Method::Zupt => "zupt",
            Method::CycleKalman => "gyro-zupt",
            Method::Kalman => "kalman",
        }
    }
}

/// Which Phase II detector runs (the swappable stage).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventDetector {
    /// The thesis's three detectors (SPEC §4).
    Thesis(EventSettings),
    /// Events inside each gait cycle of ω_x.
    Cycle(CycleEventSettings),
}

impl Default for EventDetector {
    fn default() -> Self {
        EventDetector::Thesis(EventSettings::default())
    }
}

/// How Phase IV turns the signals into foot motion (the swappable stage).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum TrajectoryMethod {
    #[default]
    /// Per stride: `q_s`, Madgwick, double integral from zero velocity at
    /// the landing (SPEC §6–7).
    Thesis,
    /// Whole recording: dynamic-β Madgwick, ZUPT and linear de-drifting.
    Zupt(ZuptSettings),
    /// Whole recording: error-state Kalman filter with zero-velocity
    /// updates in every stance and an RTS smoother
    /// ([`eskf`](crate::strides::eskf)).
    Kalman(KalmanSettings),
}

/// Phase IV.3–4 stride processing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrideSettings {
    pub trajectory: TrajectoryMethod,
    /// Window at the start of each stride assumed at rest for `q_z`, s
    /// (thesis: 0.25 s, §2.8 footnote 4).
    pub rest_window_s: f64,
    /// Where strides start and end. [`StrideBoundary::MidStance`] needs a
    /// stance detector: with [`TrajectoryMethod::Thesis`] and
    /// [`TrajectoryMethod::Zupt`] strides stay landing to landing
    /// ([`Analysis::stride_boundary`](crate::pipeline::Analysis::stride_boundary)
    /// says which was used).
    pub boundary: StrideBoundary,
    /// The sensor errors the stride length's SD allows for beyond white
    /// noise (`strides::sensor_sd`; the Kalman trajectory only).
    pub sensor_errors: crate::strides::sensor_sd::SensorErrorClass,
}

impl Default for StrideSettings {
    fn default() -> Self {
        StrideSettings {
            trajectory: TrajectoryMethod::Thesis,
            rest_window_s: 0.25,
            boundary: StrideBoundary::InitialContact,
            sensor_errors: crate::strides::sensor_sd::SensorErrorClass::default(),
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
            Method::Thesis => {}
            Method::Zupt => s.strides.trajectory = TrajectoryMethod::Zupt(ZuptSettings::default()),
            Method::Kalman => s.strides.trajectory = TrajectoryMethod::Kalman(KalmanSettings::default()),
            Method::CycleKalman => {
                s.strides.trajectory = TrajectoryMethod::Kalman(KalmanSettings::default());
                s.events = EventDetector::Cycle(CycleEventSettings::default());
            }
        }
        s
    }
}
