//! The streaming driver's settings: the input frame, the `i16` count sizes
//! and the batch stages' own settings.

use crate::calibration::rest::RestSettings;
use crate::calibration::Calibration;
use crate::events::cycle::CycleEventSettings;
use crate::metrics::MetricSettings;
use crate::calibration::device_model::DeviceModel;
use crate::sensor::{I16Lsb, SensorFrameSettings};
use crate::stance::StanceSettings;
use crate::strides::declip::DeclipSettings;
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
    /// σ_ω and the initial tilt's σ of the batch's Kalman filter, which
    /// bound the tilt error whose leaked gravity the stride's horizontal
    /// velocity error also is ([`TiltPrior`](crate::strides::readout::TiltPrior)).
    pub gyro_noise_rad_s: f64,
    pub initial_tilt_rad: f64,
    /// The batch's [`KalmanSettings::pivot_height_m`]: the velocity the
    /// mid-stance instants are pinned to is the sensor's roll about its
    /// ground pivot ([`read_swing`](crate::strides::readout::read_swing)).
    pub pivot_height_m: f64,
    /// Remove the velocity error clipped gyroscope readings leave: a
    /// share of the swing's residual at its closing pin taken off the
    /// history as a ramp from the first clipped reading
    /// ([`ClipRamp`](crate::strides::clip_restore::ClipRamp)), and
    /// re-level after such a swing from a shorter quasi-static run
    /// ([`Strapdown`](super::motion::Strapdown)); the lost rotation itself
    /// is not restored. The clipped readings are found
    /// by the batch's plateau rule one sample at a time
    /// ([`RunningPlateau`](crate::strides::declip::RunningPlateau);
    /// `clip_plateaus.enabled`, the batch's shape restoration, is not used).
    pub restore_clipping: bool,
    pub clip_plateaus: DeclipSettings,
    pub metrics: MetricSettings,
    /// A saved calibration: used from the first sample, no rest needed
    /// (the initial tilt is then the first sample's, re-levelled at the
    /// first stance).
    pub calibration: Option<Calibration>,
    /// What one count of [`StreamAnalyzer::push_i16`](super::StreamAnalyzer::push_i16) is worth.
    pub i16_lsb: I16Lsb,
    /// A multi-pose calibration's device model (`siana calibrate --poses`,
    /// a `siana-calibration/2` poses file), applied to every sample in the
    /// sensor frame before anything else reads it, as the batch applies it
    /// to the series before its Phase I; the rest (or the saved rest
    /// calibration) then calibrates what is left.
    pub device: Option<DeviceModel>,
    /// Without a rest in the first strides, calibrate from their gait
    /// (`calibration::stream_gait`, the `stream-gait` feature); off, the
    /// stream waits for a still run, as the agreement tests' twin of a
    /// batch calibrated from a rest does.
    pub gait_calibration: bool,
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
            gyro_noise_rad_s: KalmanSettings::default().gyro_noise_rad_s,
            initial_tilt_rad: KalmanSettings::default().initial_tilt_rad,
            pivot_height_m: KalmanSettings::default().pivot_height_m,
            restore_clipping: true,
            clip_plateaus: KalmanSettings::default().declip,
            metrics: MetricSettings::default(),
            calibration: None,
            i16_lsb: I16Lsb::UNIT,
            device: None,
            gait_calibration: true,
        }
    }
}
