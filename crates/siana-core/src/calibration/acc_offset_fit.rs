//! What the gait's accelerometer-offset fits share (`gait`, flat-ended
//! strides; `gait_offset_closure`, strides chained from the rest): the fit
//! as it is used and the bounds both apply. Its own module so that the two
//! fits' files do not import each other (`scripts/layering.py`).

use crate::sensor::STANDARD_GRAVITY_M_S2;
use crate::math::Vec3;
use crate::strides::inertial::ACC_OFFSET_SIGMA_G;

/// Largest accelerometer offset accepted from the gait, m/s²: twice the
/// norm of ±150 mG on every axis (0.26 g); a larger one is a failed fit.
/// Not the class's norm itself: a recording with ±150 mG added to its
/// sensor's own offset (PyShoe 2017-12-15-18-00-13 + (150, 150, 150) mG,
/// `calibration_variants`) fits beyond it, and refused it reads −17.8 %
/// against +2.9 % (a tighter bound is not what keeps a gyro scale out:
/// `gait::accelerometer_offset`'s joint fit does).
pub const MAX_ACC_OFFSET_M_S2: f64 = 0.52 * STANDARD_GRAVITY_M_S2;

/// Largest change of velocity between the two ends of a stride, m/s, for
/// both ends to count as mid-stances: a foot at mid-stance moves at the
/// lever arm times its roll rate (0.1 m × 0.3–0.8 rad/s on the PyShoe
/// jogs: ≤ 0.1 m/s), a swinging foot at least at the walker's speed
/// (≥ 1 m/s, even at the swing's slow turn, where the stance detector can
/// read a "mid-stance" when a recording starts or ends in a swing).
pub const MAX_STANCE_SPEED_CHANGE_M_S: f64 = 0.5;

/// The joint fit behind `gait::accelerometer_offset` (or the chained
/// fit's, `gait_offset_closure`), accepted or not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccOffsetFit {
    /// The offset across gravity, m/s² (sensor axes).
    pub offset_m_s2: Vec3,
    /// The gyro's common scale error fitted with it (dimensionless; the
    /// gyro read as (1 + κ) ω): a nuisance, not used.
    pub gyro_scale_error: f64,
    /// The offset's standard error from the strides' scatter, m/s².
    pub offset_se_m_s2: f64,
    /// Strides fitted.
    pub strides: usize,
}

impl AccOffsetFit {
    /// The offset is used: its standard error below a consumer part's 1σ
    /// offset (`strides::inertial::ACC_OFFSET_SIGMA_G`, 20 mG: the
    /// measurement says more than the prior) and its norm within
    /// [`MAX_ACC_OFFSET_M_S2`].
    pub fn accepted(&self) -> bool {
        let prior = ACC_OFFSET_SIGMA_G * STANDARD_GRAVITY_M_S2;
        // NaN fails too.
        self.offset_se_m_s2 <= prior && self.offset_m_s2.norm() <= MAX_ACC_OFFSET_M_S2
    }
}
