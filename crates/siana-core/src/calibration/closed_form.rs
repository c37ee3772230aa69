//! The accelerometer's closed form from a rest's window sums (eq. 12),
//! without an allocator: the batch's `accelerometer::closed_form` and the
//! stream's rest calibration (`calibration::online_rest`) both call it.

use crate::math::{Mat3, Quat, Vec3};

/// ‖g‖ in mG.
pub const GRAVITY_MG: f64 = 1000.0;

/// `accelerometer::closed_form` from the mean `a_bar` of the window means and their
/// sums Σ‖A_i‖², Σ‖A_i‖⁴ (mG): the stream keeps only these running sums
/// (`calibration::online_rest`). `None` when the mean is zero or not finite.
pub(crate) fn closed_form_of_sums(a_bar: Vec3, sum2: f64, sum4: f64) -> Option<Mat3> {
    let norm = a_bar.norm();
    if !(norm > 0.0 && norm.is_finite()) {
        return None;
    }
    let s = if sum4 > 0.0 && sum4.is_finite() {
        libm::sqrt(GRAVITY_MG * GRAVITY_MG * sum2 / sum4)
    } else {
        GRAVITY_MG / norm
    };
    Some(Quat::rotation_to(a_bar, Vec3::Z).to_matrix().scale(s))
}
