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
    /// A multi-pose calibration's device model (`siana calibrate --poses`,
    /// a `siana-calibration/2` poses file), applied to every sample in the
    /// sensor frame before anything else reads it, as the batch applies it
    /// to the series before its Phase I; the rest (or the saved rest
    /// calibration) then calibrates what is left.
    pub device: Option<DeviceModel>,
}

/// The device errors a multi-pose calibration removes, in `f32` for the
/// per-sample path: `a = M (a_raw − o)`, `ω = diag(s) (ω_raw − b)`
/// ([`SensorModel::apply`](crate::calibration::multipose::SensorModel::apply)'s
/// maps). Cost: 21 multiply-adds and 6 subtractions per sample
/// (one 3×3 product, two offsets, a per-axis scale), an estimated ≈ 40
/// instructions on the Cortex-M4F (not measured; without a model, one
/// branch); 48 bytes of state (52 with the `Option`'s tag).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceModel {
    /// `M = T K`, misalignment times scale.
    pub acc_matrix: [[f32; 3]; 3],
    pub acc_offset_m_s2: [f32; 3],
    pub gyro_bias_rad_s: [f32; 3],
    pub gyro_scale: [f32; 3],
}

impl DeviceModel {
    /// One sample (SI units, sensor frame) with the model applied.
    #[inline]
    pub fn apply(&self, acc: [f32; 3], gyr: [f32; 3]) -> ([f32; 3], [f32; 3]) {
        let d: [f32; 3] = core::array::from_fn(|i| acc[i] - self.acc_offset_m_s2[i]);
        let m = &self.acc_matrix;
        let a = core::array::from_fn(|i| m[i][0] * d[0] + m[i][1] * d[1] + m[i][2] * d[2]);
        let w = core::array::from_fn(|i| (gyr[i] - self.gyro_bias_rad_s[i]) * self.gyro_scale[i]);
        (a, w)
    }
}

#[cfg(feature = "alloc")]
impl From<&crate::calibration::multipose::SensorModel> for DeviceModel {
    fn from(m: &crate::calibration::multipose::SensorModel) -> Self {
        let f = |v: crate::math::Vec3| v.0.map(|x| x as f32);
        DeviceModel {
            acc_matrix: m.accelerometer.matrix().0.map(|row| row.map(|x| x as f32)),
            acc_offset_m_s2: f(m.accelerometer.offset_m_s2),
            gyro_bias_rad_s: f(m.gyro_bias_rad_s),
            gyro_scale: f(m.gyro_scale),
        }
    }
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
            device: None,
        }
    }
}

#[cfg(all(test, feature = "alloc"))]
mod tests {
    use super::*;
    use crate::calibration::multipose::{AccelerometerModel, SensorModel};
    use crate::math::Vec3;
    use crate::sensor::ImuSeries;

    #[test]
    fn the_device_model_is_the_batchs_sensor_model_in_f32() {
        let m = SensorModel {
            accelerometer: AccelerometerModel {
                scale: Vec3::new(0.99, 1.007, 0.994),
                misalignment_rad: Vec3::new(0.004, -0.003, 0.002),
                offset_m_s2: Vec3::new(0.29, -0.2, 0.25),
            },
            gyro_bias_rad_s: Vec3::new(0.009, -0.005, 0.003),
            gyro_scale: Vec3::new(1.01, 0.98, 1.003),
        };
        let (acc, gyr) = (Vec3::new(1.5, -9.1, 3.2), Vec3::new(4.0, -0.5, 2.25));
        let series = ImuSeries {
            sample_rate_hz: 400.0,
            acc_m_s2: alloc::vec![acc],
            gyr_rad_s: alloc::vec![gyr],
        };
        let want = m.apply(&series);
        let f = |v: Vec3| v.0.map(|x| x as f32);
        let (a, w) = DeviceModel::from(&m).apply(f(acc), f(gyr));
        // f32 rounding of ≈ 10 m/s² and ≈ 4 rad/s values: a few 1e-6.
        for i in 0..3 {
            assert!((f64::from(a[i]) - want.acc_m_s2[0].0[i]).abs() < 1e-5, "acc {i}");
            assert!((f64::from(w[i]) - want.gyr_rad_s[0].0[i]).abs() < 1e-5, "gyr {i}");
        }
    }
}
