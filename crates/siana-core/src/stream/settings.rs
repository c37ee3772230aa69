//! The streaming driver's settings: the input frame, the `i16` count sizes
//! and the batch stages' own settings.

use crate::calibration::rest::RestSettings;
use crate::calibration::Calibration;
use crate::events::cycle::CycleEventSettings;
use crate::metrics::MetricSettings;
use crate::sensor::SensorFrameSettings;
use crate::stance::StanceSettings;
use crate::strides::eskf::KalmanSettings;

/// Settings of the streaming driver: the input frame and the batch stages'
/// own settings (defaults = the default method's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamSettings {
    /// Units, axes, chirality and rate of the pushed samples.
    pub frame: SensorFrameSettings,
    pub rest: RestSettings,
    /// The cycle rules. `step_min_length_m` is not used: the stream has no
    /// swing classification (docs/streaming.md, Limits).
    pub events: CycleEventSettings,
    pub stance: StanceSettings,
    /// σ_a and κ of the batch's Kalman process noise (`strides::eskf`),
    /// which weight where the stride's velocity error is put.
    pub acc_noise_m_s2: f64,
    pub acc_interpolation_error: f64,
    /// The batch's [`KalmanSettings::pivot_height_m`]: the velocity the
    /// mid-stance instants are pinned to is the sensor's roll about its
    /// ground pivot ([`read_swing`](super::motion::read_swing)).
    pub pivot_height_m: f64,
    pub metrics: MetricSettings,
    /// A saved calibration: used from the first sample, no rest needed
    /// (the initial tilt is then the first sample's, re-levelled at the
    /// first stance).
    pub calibration: Option<Calibration>,
    /// What one count of [`StreamAnalyzer::push_i16`](super::StreamAnalyzer::push_i16) is worth.
    pub i16_lsb: I16Lsb,
}

/// The size of one sensor count, in the frame's input units
/// ([`SensorFrameSettings::acc_unit`], [`SensorFrameSettings::gyro_unit`]):
/// `push_i16` pushes `count as f32 * lsb` (one `f32` multiplication, so
/// a host fed those products as `f32` runs on the same numbers).
///
/// An LSM6DS-class part at ±16 g and ±2000 °/s reads 0.488 mG and
/// 70 mdeg/s per count ([`I16Lsb::LSM6DS_16G_2000DPS`]); the device's own
/// mG and mdeg/s would not fit an `i16` at gait rates (2000 °/s is
/// 2,000,000 mdeg/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct I16Lsb {
    /// Accelerometer input units per count.
    pub acc: f32,
    /// Gyroscope input units per count.
    pub gyr: f32,
}

impl I16Lsb {
    /// One count is one input unit (the default).
    pub const UNIT: I16Lsb = I16Lsb { acc: 1.0, gyr: 1.0 };
    /// ±16 g, 0.488 mG/LSB; ±2000 °/s, 70 mdeg/s/LSB, for a frame in mG
    /// and mdeg/s ([`SensorFrameSettings::SIANA`]).
    pub const LSM6DS_16G_2000DPS: I16Lsb = I16Lsb {
        acc: 0.488,
        gyr: 70.0,
    };
}

impl Default for I16Lsb {
    fn default() -> Self {
        I16Lsb::UNIT
    }
}

impl StreamSettings {
    pub fn new(frame: SensorFrameSettings) -> Self {
        StreamSettings {
            frame,
            rest: RestSettings::default(),
            events: CycleEventSettings::default(),
            stance: KalmanSettings::default().stance,
            acc_noise_m_s2: KalmanSettings::default().acc_noise_m_s2,
            acc_interpolation_error: KalmanSettings::default().acc_interpolation_error,
            pivot_height_m: KalmanSettings::default().pivot_height_m,
            metrics: MetricSettings::default(),
            calibration: None,
            i16_lsb: I16Lsb::UNIT,
        }
    }
}
