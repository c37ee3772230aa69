//! A better Phase IV: zero-velocity-aided strapdown over the whole recording
//! (`--method zupt`).
//!
//! The seed integrates each stride from zero velocity at the landing, which
//! is wrong when running and lets drift grow unchecked (SPEC §7, last
//! paragraph). Here, as in foot-mounted inertial navigation (Foxlin 2005;
//! Skog et al. 2010, the SHOE detector), the foot's still instants are found
//! from the signals themselves and used twice: the velocity is reset to zero
//! there (ZUPT), and the velocity error accumulated between two still
//! instants is removed linearly over the gap (linear de-drifting, as in
//! gaitmap's `ForwardBackwardIntegration`). Orientation comes from a
//! Madgwick filter with a dynamic β (the seed's own future-work proposal,
//! §3.4): the accelerometer is trusted only while the foot is still.
//!
//! Input: both sensors in one frame ([`inertial_series`]); the calibrated
//! series alone has the accelerometer levelled by `K_A` and the gyroscope
//! not, which tilts every swing. The Kalman trajectory ([`eskf`]) is more
//! accurate; this one is kept as the linear de-drifting baseline.
//!
//! [`inertial_series`]: crate::strides::inertial::inertial_series
//! [`eskf`]: crate::strides::eskf

#[cfg(feature = "alloc")]
use alloc::vec;
#[cfg(feature = "alloc")]
use alloc::vec::Vec;
use core::ops::Range;

use crate::dsp::peaks::{find_peaks, PeakSettings};
use crate::error::CoreError;
use crate::math::{Quat, Vec3};
use crate::orientation::madgwick::{Madgwick, MadgwickSettings};
use crate::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};
use crate::strides::attitude::{rest_mean, tilt_from_rest};
use crate::strides::integration::{global_linear_acceleration, StrideMotion};
use crate::strides::StrideSegment;

/// Settings of the zero-velocity-aided integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZuptSettings {
    /// Window of the SHOE statistic, s.
    pub window_s: f64,
    /// Accelerometer noise σ_a of the SHOE statistic, m/s².
    pub sigma_acc_m_s2: f64,
    /// Gyroscope noise σ_ω of the SHOE statistic, rad/s.
    pub sigma_gyr_rad_s: f64,
    /// Still when the statistic is below this (dimensionless).
    pub still_threshold: f64,
    /// A local minimum of the statistic is also a still instant when its
    /// windowed mean angular rate is below this, rad/s (the short
    /// mid-stance of running, where the fixed threshold is rarely met).
    pub stance_max_gyro_rad_s: f64,
    /// Minimum time between two stance minima, s (shorter than any stride).
    pub min_stride_s: f64,
    /// Madgwick β while still, rad/s.
    pub beta_still: f64,
    /// Madgwick β while moving, rad/s (0: gyro only).
    pub beta_moving: f64,
}

impl Default for ZuptSettings {
    fn default() -> Self {
        ZuptSettings {
            window_s: 0.03,
            sigma_acc_m_s2: 0.5,
            sigma_gyr_rad_s: 0.1,
            still_threshold: 3.0,
            stance_max_gyro_rad_s: 1.5,
            min_stride_s: 0.45,
            beta_still: 0.5,
            beta_moving: 0.0,
        }
    }
}

impl ZuptSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        let positive = [
            ("zupt.window_s", self.window_s),
            ("zupt.sigma_acc_m_s2", self.sigma_acc_m_s2),
            ("zupt.sigma_gyr_rad_s", self.sigma_gyr_rad_s),
            ("zupt.still_threshold", self.still_threshold),
            ("zupt.stance_max_gyro_rad_s", self.stance_max_gyro_rad_s),
            ("zupt.min_stride_s", self.min_stride_s),
        ];
        CoreError::require_positive(&positive)?;
        if !(self.beta_still >= 0.0 && self.beta_moving >= 0.0) {
            return Err(CoreError::setting("zupt.beta", "must be non-negative"));
        }
        Ok(())
    }
}

/// The whole-recording trajectory in the global frame (heading set by the
/// initial rest: yaw 0 there).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ZuptTrajectory {
    pub orientation: Vec<Quat>,
    /// Gravity-free global acceleration, m/s².
    pub linear_acc_m_s2: Vec<Vec3>,
    /// De-drifted velocity, m/s.
    pub velocity_m_s: Vec<Vec3>,
    pub position_m: Vec<Vec3>,
    /// Zero-velocity instants.
    pub still: Vec<bool>,
}

/// The SHOE statistic (Skog et al. 2010) over a centred window:
/// `T = mean(‖a − g â̄‖²/σ_a² + ‖ω‖²/σ_ω²)`, â̄ the window's mean direction.
pub fn shoe_statistic(series: &ImuSeries, settings: &ZuptSettings) -> Vec<f64> {
    let n = series.len();
    let half = ((settings.window_s * series.sample_rate_hz) as usize / 2).max(1);
    let mut out = vec![0.0; n];
    for (i, slot) in out.iter_mut().enumerate() {
        let lo = i.saturating_sub(half);
        let hi = (i + half + 1).min(n);
        let acc = &series.acc_m_s2[lo..hi];
        let dir = Vec3::mean(acc)
            .and_then(Vec3::normalized)
            .unwrap_or(Vec3::Z);
        let g = dir * STANDARD_GRAVITY_M_S2;
        let sa = settings.sigma_acc_m_s2 * settings.sigma_acc_m_s2;
        let sg = settings.sigma_gyr_rad_s * settings.sigma_gyr_rad_s;
        let sum: f64 = acc
            .iter()
            .zip(&series.gyr_rad_s[lo..hi])
            .map(|(&a, &w)| (a - g).norm_squared() / sa + w.norm_squared() / sg)
            .sum();
        *slot = sum / (hi - lo) as f64;
    }
    out
}

/// Still instants: the statistic below its threshold, plus each stance's
/// minimum (one per stride at most every `min_stride_s`) when the foot's
/// angular rate there is low enough to be a stance at all.
pub fn detect_still(series: &ImuSeries, settings: &ZuptSettings) -> Vec<bool> {
    let t = shoe_statistic(series, settings);
    let mut still: Vec<bool> = t.iter().map(|&x| x < settings.still_threshold).collect();
    let neg: Vec<f64> = t.iter().map(|&x| -x).collect();
    let distance = ((settings.min_stride_s * series.sample_rate_hz) as usize).max(1);
    let criteria = PeakSettings {
        min_height: None,
        min_distance_samples: Some(distance),
        min_prominence: None,
    };
    let max_t = settings.stance_max_gyro_rad_s * settings.stance_max_gyro_rad_s
        / (settings.sigma_gyr_rad_s * settings.sigma_gyr_rad_s);
    let half = ((settings.window_s * series.sample_rate_hz) as usize / 2).max(1);
    // find_peaks only fails on invalid settings, which `distance` is not.
    for p in find_peaks(&neg, &criteria).unwrap_or_default() {
        if t[p] < max_t {
            let lo = p.saturating_sub(half / 2);
            let hi = (p + half / 2 + 1).min(still.len());
            still[lo..hi].iter_mut().for_each(|s| *s = true);
        }
    }
    still
}

/// Strapdown with ZUPT and linear velocity de-drifting over the recording.
/// `rest` is the initial rest in samples (its mean gives the initial tilt).
pub fn integrate(
    series: &ImuSeries,
    still: &[bool],
    rest: Range<usize>,
    settings: &ZuptSettings,
) -> Result<ZuptTrajectory, CoreError> {
    settings.validate()?;
    let n = series.len();
    if still.len() != n {
        return Err(CoreError::input(
            "zero-velocity mask and series lengths differ",
        ));
    }
    let dt = series.dt_s();
    let q0 = tilt_from_rest(rest_mean(&series.acc_m_s2, rest));
    let mut filter = Madgwick::new(
        &MadgwickSettings {
            beta: settings.beta_still,
        },
        series.sample_rate_hz,
        q0,
    )?;
    let mut traj = ZuptTrajectory {
        orientation: Vec::with_capacity(n),
        linear_acc_m_s2: Vec::with_capacity(n),
        velocity_m_s: Vec::with_capacity(n),
        position_m: Vec::with_capacity(n),
        still: still.to_vec(),
    };
    // Forward pass: orientation, acceleration, velocity with ZUPT resets.
    let mut v = Vec3::ZERO;
    let mut prev_a = Vec3::ZERO;
    let samples = still
        .iter()
        .zip(series.acc_m_s2.iter().zip(&series.gyr_rad_s));
    for (i, (&is_still, (&acc, &gyr))) in samples.enumerate() {
        let q = if i == 0 {
            q0
        } else {
            filter.set_beta(if is_still {
                settings.beta_still
            } else {
                settings.beta_moving
            });
            filter.update(gyr, acc)
        };
        let a = global_linear_acceleration(q, acc);
        if i > 0 {
            v += (a + prev_a) * (0.5 * dt);
        }
        traj.orientation.push(q);
        traj.linear_acc_m_s2.push(a);
        traj.velocity_m_s.push(v);
        if is_still {
            v = Vec3::ZERO;
        }
        prev_a = a;
    }
    dedrift(&mut traj.velocity_m_s, still);
    // Position: trapezoidal integral of the de-drifted velocity.
    let mut p = Vec3::ZERO;
    for i in 0..n {
        if i > 0 {
            p += (traj.velocity_m_s[i] + traj.velocity_m_s[i - 1]) * (0.5 * dt);
        }
        traj.position_m.push(p);
    }
    Ok(traj)
}

/// Removes, between consecutive still instants a < b, the straight line
/// from v(a) = 0 to the velocity error v(b) accumulated over the gap, and
/// zeroes every still sample.
fn dedrift(velocity: &mut [Vec3], still: &[bool]) {
    let mut last_still: Option<usize> = None;
    for b in 0..velocity.len() {
        if !still[b] {
            continue;
        }
        if let Some(a) = last_still {
            if b > a + 1 {
                let err = velocity[b];
                let span = (b - a) as f64;
                for (k, v) in velocity.iter_mut().enumerate().take(b).skip(a + 1) {
                    *v = *v - err * ((k - a) as f64 / span);
                }
            }
        }
        velocity[b] = Vec3::ZERO;
        last_still = Some(b);
    }
}

/// Reads one stride off the trajectory. The stride's foot positions are
/// taken at the first still instant at or after each landing, so the stride
/// length is the horizontal displacement between two consecutive stances
/// (the same whichever stance instant is used, since the foot is still).
pub fn stride_motion(traj: &ZuptTrajectory, segment: &StrideSegment) -> (StrideMotion, f64) {
    let n = traj.position_m.len();
    let first_still = |from: usize| {
        (from..n)
            .find(|&i| traj.still[i])
            .unwrap_or(from.min(n - 1))
    };
    let a = first_still(segment.start);
    let b = first_still(segment.end.min(n - 1));
    let d = traj.position_m[b] - traj.position_m[a];
    let horizontal = Vec3::new(d.x(), d.y(), 0.0);
    let length = horizontal.norm();
    let forward = horizontal.normalized().unwrap_or(Vec3::Y);
    let z0 = traj.position_m[a].z();
    let mut m = StrideMotion {
        forward_displacement_m: length,
        horizontal_displacement_m: length,
        max_height_m: f64::NEG_INFINITY,
        max_forward_velocity_m_s: f64::NEG_INFINITY,
        min_forward_velocity_m_s: f64::INFINITY,
        vertical_acc_at_start_m_s2: traj.linear_acc_m_s2[segment.start].z(),
        vertical_acc_at_toe_off_m_s2: segment.toe_off.map(|t| traj.linear_acc_m_s2[t].z()),
        forward_speed_m_s: 0.0,
        vertical_displacement_m: d.z(),
    };
    let mut sum_forward = 0.0;
    for i in segment.start..segment.end.min(n) {
        sum_forward += traj.velocity_m_s[i].dot(forward);
        m.max_height_m = m.max_height_m.max(traj.position_m[i].z() - z0);
        let vf = traj.velocity_m_s[i].dot(forward);
        m.max_forward_velocity_m_s = m.max_forward_velocity_m_s.max(vf);
        m.min_forward_velocity_m_s = m.min_forward_velocity_m_s.min(vf);
    }
    // The thesis's V_Tr (eq. 45) is the velocity at the stride's end, which a
    // ZUPT makes zero by construction; this method reports instead the mean
    // forward velocity of the foot over the stride.
    m.forward_speed_m_s = sum_forward / segment.len().max(1) as f64;
    (m, length)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dedrift_removes_a_linear_velocity_error_exactly() {
        // True velocity 0 → bump → 0, plus a drift growing linearly.
        let still: Vec<bool> = (0..11).map(|i| i == 0 || i == 10).collect();
        let truth: Vec<f64> = (0..11)
            .map(|i| if (3..8).contains(&i) { 1.0 } else { 0.0 })
            .collect();
        let mut v: Vec<Vec3> = (0..11)
            .map(|i| Vec3::new(0.0, truth[i] + 0.05 * i as f64, 0.0))
            .collect();
        dedrift(&mut v, &still);
        for i in 0..11 {
            assert!((v[i].y() - truth[i]).abs() < 1e-12, "{i}: {:?}", v[i]);
        }
    }

    #[test]
    fn rest_is_still_and_a_rotation_is_not() {
        let fs = 200.0;
        let mut series = ImuSeries {
            sample_rate_hz: fs,
            acc_m_s2: vec![Vec3::Z * STANDARD_GRAVITY_M_S2; 400],
            gyr_rad_s: vec![Vec3::ZERO; 400],
        };
        for w in &mut series.gyr_rad_s[200..300] {
            *w = Vec3::new(5.0, 0.0, 0.0);
        }
        let still = detect_still(&series, &ZuptSettings::default());
        assert!(still[..190].iter().all(|&s| s));
        assert!(still[210..290].iter().all(|&s| !s));
        assert!(still[310..].iter().all(|&s| s));
    }
}
