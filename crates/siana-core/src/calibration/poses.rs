//! The static poses of a multi-pose calibration, its settings and the
//! accelerometer model they fit ([`super::multipose`]; the K_ω fit of
//! [`super::pose_gyroscope`] reads them too).

use super::rest::RestSettings;
use crate::error::CoreError;
use crate::math::{Mat3, Vec3};

/// Settings of the multi-pose calibration (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MultiposeSettings {
    /// The still test (the rest detector's noise bounds and window).
    pub rest: RestSettings,
    /// Shortest still run taken as a pose, s.
    pub min_pose_s: f64,
    /// Error of one pose mean's length, mG (module docs).
    pub pose_error_mg: f64,
    /// Largest accepted standard error of any parameter (a fraction; an
    /// offset's is in g).
    pub max_parameter_error: f64,
    /// Levenberg–Marquardt gives up after this many steps.
    pub max_iterations: usize,
}

impl Default for MultiposeSettings {
    fn default() -> Self {
        MultiposeSettings {
            rest: RestSettings::default(),
            min_pose_s: 1.0,
            pose_error_mg: 1.0,
            max_parameter_error: 0.005,
            max_iterations: 200,
        }
    }
}

impl MultiposeSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        self.rest.validate()?;
        CoreError::require_positive(&[
            ("multipose.min_pose_s", self.min_pose_s),
            ("multipose.pose_error_mg", self.pose_error_mg),
            ("multipose.max_parameter_error", self.max_parameter_error),
        ])?;
        if self.max_iterations == 0 {
            return Err(CoreError::setting(
                "multipose.max_iterations",
                "must be at least 1",
            ));
        }
        Ok(())
    }
}

/// One static pose: `[start, end)` in samples and its means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub start: usize,
    pub end: usize,
    pub acc_mean_m_s2: Vec3,
    pub gyr_mean_rad_s: Vec3,
}

/// The accelerometer model `a = T K (a_raw − o)` (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AccelerometerModel {
    /// The scale `K = diag(k)`, dimensionless.
    pub scale: Vec3,
    /// The symmetric misalignment's off-diagonal `[α_xy, α_xz, α_yz]`, rad
    /// (small angles).
    pub misalignment_rad: Vec3,
    /// The offset o, m/s², in the sensor's axes.
    pub offset_m_s2: Vec3,
}

impl AccelerometerModel {
    /// No error.
    pub const IDENTITY: AccelerometerModel = AccelerometerModel {
        scale: Vec3::new(1.0, 1.0, 1.0),
        misalignment_rad: Vec3::ZERO,
        offset_m_s2: Vec3::ZERO,
    };

    /// `T K`.
    pub fn matrix(&self) -> Mat3 {
        let [xy, xz, yz] = self.misalignment_rad.0;
        let t = Mat3([[1.0, xy, xz], [xy, 1.0, yz], [xz, yz, 1.0]]);
        let k = self.scale.0;
        Mat3(core::array::from_fn(|i| {
            core::array::from_fn(|j| t.0[i][j] * k[j])
        }))
    }

    /// One calibrated reading, m/s².
    pub fn apply(&self, a_raw_m_s2: Vec3) -> Vec3 {
        self.matrix().mul_vec(a_raw_m_s2 - self.offset_m_s2)
    }

    pub fn is_finite(&self) -> bool {
        [self.scale, self.misalignment_rad, self.offset_m_s2]
            .iter()
            .all(|v| v.0.iter().all(|x| x.is_finite()))
            && self.scale.0.iter().all(|&k| k > 0.0)
    }
}
