//! The foot's shock and braking, as RunScribe reports them: the peak of
//! the acceleration's magnitude at landing and the peak forward
//! deceleration in stance, in g, read from the accelerometer (sensor frame
//! levelled at the rest and turned to the foot's axis, gravity included).
//! docs/metrics.md says how they depend on the sample rate, the mount and
//! the accelerometer's range.

use crate::math::Vec3;
use crate::sensor::STANDARD_GRAVITY_M_S2;

/// The landing's impact is looked for from `.0` before to `.1` after the
/// landing, s: a heel or forefoot strike's transient follows contact
/// within 10–30 ms; 10 ms before allows for the detector's own error
/// (the mount check's window too: `sensor_yaw::landing_impact`).
pub const IMPACT_WINDOW_S: (f64, f64) = (0.01, 0.05);

/// Shock and braking of one stance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceShock {
    /// `max ‖a‖ / g` in [`IMPACT_WINDOW_S`] around the landing (1 at rest).
    pub impact_peak_g: f64,
    /// `max(0, −min a_Y) / g` over the braking half of the stance, from
    /// D_o to the middle of `[D_o, D_f]` (in the spring–mass model the body
    /// brakes until mid-stance, then propels: a_Y of the push-off, with the
    /// heel raised 30–60° and gravity's `g sin(pitch)` on the tilted axis,
    /// is not braking), a_Y the sensor's forward axis (gravity's share at
    /// the landing's own pitch included).
    pub braking_peak_g: f64,
}

/// [`StanceShock`] of the stance from sample `contact` to `toe_off` of the
/// accelerations `acc_m_s2` (frame L, +Y forward) at `fs` Hz. `None` when
/// the stance is empty or out of the series.
pub fn stance_shock(
    acc_m_s2: &[Vec3],
    fs: f64,
    contact: usize,
    toe_off: usize,
) -> Option<StanceShock> {
    if toe_off <= contact || toe_off >= acc_m_s2.len() || !(fs.is_finite() && fs > 0.0) {
        return None;
    }
    let before = libm::round(IMPACT_WINDOW_S.0 * fs) as usize;
    let after = libm::round(IMPACT_WINDOW_S.1 * fs) as usize;
    let window = contact.saturating_sub(before)
        ..contact
            .saturating_add(after)
            .saturating_add(1)
            .min(acc_m_s2.len());
    let impact = acc_m_s2[window]
        .iter()
        .map(|a| a.norm())
        .fold(0.0, f64::max);
    let mid_stance = contact + (toe_off - contact) / 2;
    let forward_min = acc_m_s2[contact..=mid_stance]
        .iter()
        .map(|a| a.y())
        .fold(f64::INFINITY, f64::min);
    Some(StanceShock {
        impact_peak_g: impact / STANDARD_GRAVITY_M_S2,
        braking_peak_g: (-forward_min).max(0.0) / STANDARD_GRAVITY_M_S2,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_by_hand() {
        // 100 Hz, 1 g up; a 5 g (norm) impact 20 ms after contact at 10, a
        // 2 g forward deceleration at 14, stance 10–30.
        let g = STANDARD_GRAVITY_M_S2;
        let mut a = alloc::vec![Vec3::new(0.0, 0.0, g); 40];
        a[12] = Vec3::new(0.0, -3.0 * g, 4.0 * g);
        a[14] = Vec3::new(0.0, -2.0 * g, g);
        let s = stance_shock(&a, 100.0, 10, 30).unwrap();
        assert!((s.impact_peak_g - 5.0).abs() < 1e-12);
        assert!((s.braking_peak_g - 3.0).abs() < 1e-12);
        // An impact 60 ms after contact is outside the window (≤ 50 ms).
        let mut late = alloc::vec![Vec3::new(0.0, 0.0, g); 40];
        late[16] = Vec3::new(0.0, 0.0, 6.0 * g);
        let s = stance_shock(&late, 100.0, 10, 30).unwrap();
        assert!((s.impact_peak_g - 1.0).abs() < 1e-12);
        // No forward deceleration: 0.
        assert_eq!(s.braking_peak_g, 0.0);
        // A push-off's forward reading (heel raised, at 25, past the
        // stance's middle at 20) is not braking.
        let mut push = alloc::vec![Vec3::new(0.0, 0.0, g); 40];
        push[25] = Vec3::new(0.0, -0.8 * g, 0.6 * g);
        push[18] = Vec3::new(0.0, -0.5 * g, g);
        let s = stance_shock(&push, 100.0, 10, 30).unwrap();
        assert!((s.braking_peak_g - 0.5).abs() < 1e-12);
        assert!(stance_shock(&a, 100.0, 30, 30).is_none());
        assert!(stance_shock(&a, 100.0, 10, 40).is_none());
        assert!(stance_shock(&a, f64::INFINITY, 10, 30).is_none());
    }
}
