//! The IMU's errors: `measured = clamp(quantise(M · true + b + n))` per axis
//! of the local frame, for the accelerometer and the gyroscope (the
//! error model of SPEC eq. 9–11, plus noise, resolution and range).

use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use siana_core::math::{Mat3, Vec3};
use siana_core::sensor::STANDARD_GRAVITY_M_S2;

use super::error::{range, SimError};

/// Errors of one triaxial sensor (units: m/s² for the accelerometer,
/// rad/s for the gyroscope).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AxisErrors {
    /// Scale factors on the diagonal, cross-axis sensitivity off it.
    pub matrix: Mat3,
    /// Constant bias.
    pub bias: Vec3,
    /// White-noise density per √Hz; the per-sample standard deviation is
    /// `density · √(sample_rate / 2)` (noise over the Nyquist band).
    pub noise_density_per_sqrt_hz: f64,
    /// Quantisation step (0 = none).
    pub resolution: f64,
    /// Saturation: readings are clamped to `±range`.
    pub range: f64,
}

impl AxisErrors {
    /// A perfect sensor with unlimited range.
    pub const IDEAL: AxisErrors = AxisErrors {
        matrix: Mat3::IDENTITY,
        bias: Vec3::ZERO,
        noise_density_per_sqrt_hz: 0.0,
        resolution: 0.0,
        range: f64::MAX,
    };

    /// Per-sample noise standard deviation at `sample_rate_hz`.
    pub fn noise_sigma(&self, sample_rate_hz: f64) -> f64 {
        self.noise_density_per_sqrt_hz * (0.5 * sample_rate_hz).sqrt()
    }

    /// One reading from the true value.
    pub(crate) fn measure(&self, truth: Vec3, sigma: f64, rng: &mut Xoshiro256PlusPlus) -> Vec3 {
        let mut v = self.matrix.mul_vec(truth) + self.bias;
        for x in v.0.iter_mut() {
            if sigma > 0.0 {
                let n: f64 = StandardNormal.sample(rng);
                *x += sigma * n;
            }
            if self.resolution > 0.0 {
                *x = (*x / self.resolution).round() * self.resolution;
            }
            *x = x.clamp(-self.range, self.range);
        }
        v
    }

    fn validate(&self, name: &'static str) -> Result<(), SimError> {
        let ok = self.matrix.is_finite()
            && self.matrix.determinant() > 0.5
            && self.bias.0.iter().all(|b| b.is_finite())
            && self.noise_density_per_sqrt_hz.is_finite()
            && self.noise_density_per_sqrt_hz >= 0.0
            && self.resolution.is_finite()
            && self.resolution >= 0.0
            && self.range > 0.0;
        if ok {
            Ok(())
        } else {
            Err(SimError::setting(name, format!("needs a finite matrix with determinant > 0.5, finite bias, non-negative noise and resolution, positive range; got {self:?}")))
        }
    }
}

/// Both sensors' errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorErrors {
    pub accelerometer: AxisErrors,
    pub gyroscope: AxisErrors,
}

/// 1 mG in m/s²: the device's accelerometer resolution (SPEC §1).
pub const MILLI_G_M_S2: f64 = STANDARD_GRAVITY_M_S2 / 1000.0;
/// 1 mdeg/s in rad/s: the device's gyroscope resolution (SPEC §1).
pub const MILLI_DEG_S_RAD_S: f64 = core::f64::consts::PI / 180.0 / 1000.0;

impl Default for SensorErrors {
    /// A consumer 6-axis MEMS IMU (values typical of ICM-42688 / LSM6DSO
    /// data sheets): accelerometer ±16 g, 1 % scale and 0.5 % cross-axis
    /// errors, 30 mG bias, 120 µg/√Hz; gyroscope ±2000 dps, 0.5 % scale,
    /// 0.5°/s bias, 0.005 dps/√Hz; quantised to the device's 1 mG and 1 mdeg/s.
    fn default() -> Self {
        let g = STANDARD_GRAVITY_M_S2;
        let deg = core::f64::consts::PI / 180.0;
        SensorErrors {
            accelerometer: AxisErrors {
                matrix: Mat3([
                    [1.010, 0.004, -0.003],
                    [0.002, 0.993, 0.005],
                    [-0.004, 0.003, 1.006],
                ]),
                bias: Vec3::new(0.030 * g, -0.020 * g, 0.025 * g),
                noise_density_per_sqrt_hz: 120e-6 * g,
                resolution: MILLI_G_M_S2,
                range: 16.0 * g,
            },
            gyroscope: AxisErrors {
                matrix: Mat3([
                    [1.005, 0.003, -0.002],
                    [-0.002, 0.996, 0.004],
                    [0.003, -0.001, 1.004],
                ]),
                bias: Vec3::new(0.5 * deg, -0.3 * deg, 0.2 * deg),
                noise_density_per_sqrt_hz: 0.005 * deg,
                resolution: MILLI_DEG_S_RAD_S,
                range: 2000.0 * deg,
            },
        }
    }
}

impl SensorErrors {
    /// A perfect IMU: the signals are the exact derivatives of the motion.
    pub const NONE: SensorErrors = SensorErrors {
        accelerometer: AxisErrors::IDEAL,
        gyroscope: AxisErrors::IDEAL,
    };

    pub fn validate(&self) -> Result<(), SimError> {
        self.accelerometer.validate("errors.accelerometer")?;
        self.gyroscope.validate("errors.gyroscope")?;
        range(
            "errors.accelerometer.range",
            self.accelerometer.range.min(1e9),
            1.0,
            1e9,
        )?;
        range(
            "errors.gyroscope.range",
            self.gyroscope.range.min(1e9),
            0.1,
            1e9,
        )
    }
}
