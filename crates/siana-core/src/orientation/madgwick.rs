//! The 6-DoF (IMU) Madgwick filter (Madgwick 2010, "An efficient orientation
//! filter for inertial and inertial/magnetic sensor arrays", report; the
//! `MadgwickAHRSupdateIMU` form of x-io Technologies' `MadgwickAHRS.c`),
//! SPEC §5, seed eq. 19–32.
//!
//! Convention (SPEC §2): q maps local to global, `x_G = q ⊗ x_L ⊗ q*`, ĝ =
//! [0, 0, 1] (the accelerometer reads +1 g up at rest). Per sample:
//!
//! ```text
//! q̇_ω = ½ q ⊗ [0, ω]                                   (eq. 19)
//! f    = q* ⊗ ĝ ⊗ q − â                                 (eq. 21)
//!      = [2(xz − wy) − âx,  2(wx + yz) − ây,  2(½ − x² − y²) − âz]
//! ∇f   = Jᵀ f                                            (J = ∂f/∂[w,x,y,z])
//! q̇    = q̇_ω − β ∇f/‖∇f‖                                (eq. 31–32)
//! q    ← normalise(q + q̇ Δt)                             (eq. 30)
//! ```
//!
//! A zero (or non-finite) acceleration has no direction: the correction step
//! is skipped and the gyro alone is integrated, as in x-io's code; so is a
//! zero gradient (q already fits â exactly). A non-finite gyro sample is
//! ignored (the state is kept), so one bad sample cannot poison the filter.

use crate::error::CoreError;
use crate::math::{Quat, Vec3};

/// ω̃ behind [`DEFAULT_BETA`]: the mean zero gyroscope measurement error per
/// axis assumed after calibration, rad/s (≈ 2.9 °/s). Once the static bias
/// is removed, the gyro error on a running foot is dominated by scale and
/// cross-axis error (~1 %) at typical foot rates of ~5 rad/s.
pub const DEFAULT_GYRO_ERROR_RAD_S: f64 = 0.05;

/// Madgwick's rule `β = √(3/4)·ω̃` (2010 report) with ω̃ =
/// [`DEFAULT_GYRO_ERROR_RAD_S`]: β ≈ 0.0433 rad/s. (x-io's C code ships a
/// generic 0.1.)
pub const DEFAULT_BETA: f64 = 0.866_025_403_784_438_6 * DEFAULT_GYRO_ERROR_RAD_S;

/// Settings of the Madgwick filter.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MadgwickSettings {
    /// Gain of the accelerometer correction, rad/s (quaternion-rate units).
    pub beta: f64,
}

impl Default for MadgwickSettings {
    fn default() -> Self {
        MadgwickSettings { beta: DEFAULT_BETA }
    }
}

impl MadgwickSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        if self.beta.is_finite() && self.beta >= 0.0 {
            Ok(())
        } else {
            Err(CoreError::setting_with(
                "beta",
                "must be a number >= 0, got {}",
                &[self.beta],
            ))
        }
    }
}

/// Filter state: the current orientation and the fixed step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Madgwick {
    beta: f64,
    dt_s: f64,
    q: Quat,
}

impl Madgwick {
    /// A filter at `sample_rate_hz` starting from `initial` (normalised; it
    /// must be finite and non-zero).
    pub fn new(
        settings: &MadgwickSettings,
        sample_rate_hz: f64,
        initial: Quat,
    ) -> Result<Madgwick, CoreError> {
        settings.validate()?;
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(CoreError::setting(
                "rate",
                "sample rate must be a positive number of Hz",
            ));
        }
        let n = initial.norm();
        if !(n.is_finite() && n > f64::MIN_POSITIVE) {
            return Err(CoreError::input(
                "initial quaternion must be finite and non-zero",
            ));
        }
        Ok(Madgwick {
            beta: settings.beta,
            dt_s: 1.0 / sample_rate_hz,
            q: initial.scale(1.0 / n),
        })
    }

    /// Changes β from the next update on (a dynamic β, the seed's §3.4
    /// proposal). Negative or non-finite values are ignored.
    pub fn set_beta(&mut self, beta: f64) {
        if beta.is_finite() && beta >= 0.0 {
            self.beta = beta;
        }
    }

    /// Current orientation (local → global).
    pub fn quaternion(&self) -> Quat {
        self.q
    }

    /// One sample: gyro in rad/s, accelerometer in m/s² (only its direction
    /// is used). Returns the new orientation.
    pub fn update(&mut self, gyr_rad_s: Vec3, acc_m_s2: Vec3) -> Quat {
        if !gyr_rad_s.0.iter().all(|x| x.is_finite()) {
            return self.q;
        }
        let q = self.q;
        let mut q_dot = q.mul(Quat::pure(gyr_rad_s)).scale(0.5);
        if let Some(a) = acc_m_s2.normalized() {
            let [w, x, y, z] = q.0;
            // f = q* ĝ q − â: gravity seen in the local frame minus â.
            let f = [
                2.0 * (x * z - w * y) - a.x(),
                2.0 * (w * x + y * z) - a.y(),
                2.0 * (0.5 - x * x - y * y) - a.z(),
            ];
            // ∇f = Jᵀ f with J rows ∂f_i/∂[w, x, y, z].
            let grad = Quat::new(
                -2.0 * y * f[0] + 2.0 * x * f[1],
                2.0 * z * f[0] + 2.0 * w * f[1] - 4.0 * x * f[2],
                -2.0 * w * f[0] + 2.0 * z * f[1] - 4.0 * y * f[2],
                2.0 * x * f[0] + 2.0 * y * f[1],
            );
            let n = grad.norm();
            if n > 0.0 && n.is_finite() {
                q_dot = q_dot.add(grad.scale(-self.beta / n));
            }
        }
        let next = q.add(q_dot.scale(self.dt_s));
        let n = next.norm();
        if n > f64::MIN_POSITIVE && n.is_finite() {
            self.q = next.scale(1.0 / n);
        }
        self.q
    }
}
