//! The device errors a multi-pose calibration measured
//! ([`SensorModel`](crate::calibration::multipose::SensorModel)), in `f32`
//! for a per-sample path (the streaming driver's).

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
