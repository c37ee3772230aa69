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

/// A named set of stage choices, selected with `--method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The 2022 thesis, reproduced faithfully.
    #[default]
    Seed,
    /// The thesis's calibration and events, with zero-velocity-aided
    /// strapdown integration and linear de-drifting over the whole
    /// recording ([`zupt`](crate::strides::zupt)).
    Zupt,
    /// Events read inside each gait cycle of the sagittal angular rate
    /// ([`cycle`](crate::events::cycle)) and the Kalman trajectory
    /// ([`eskf`](crate::strides::eskf)): the most accurate method.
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
    /// updates in every stance and an RTS smoother
    /// ([`eskf`](crate::strides::eskf)).
    Kalman(KalmanSettings),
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
    /// strides stay landing to landing ([`Analysis::stride_boundary`](crate::pipeline::Analysis::stride_boundary) says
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
