//! Rotation to the global frame and integration over one stride (SPEC §6.4,
//! eq. 37, 43–45, 50).

use crate::math::{Quat, Vec3};
use crate::sensor::STANDARD_GRAVITY_M_S2;

/// What the integration of one stride yields; all in the global frame G
/// (Z up, Y the stride's forward direction set by `q_xy`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StrideMotion {
    /// Forward displacement over the stride, m (eq. 43).
    pub forward_displacement_m: f64,
    /// Horizontal displacement magnitude over the stride, m.
    pub horizontal_displacement_m: f64,
    /// Highest vertical displacement reached, m (eq. 44).
    pub max_height_m: f64,
    /// The stride's forward speed, m/s (eq. 45, the metrics' `speed_m_s`):
    /// the thesis's integral reads the forward velocity at the stride's
    /// end; the whole-recording trajectories (ZUPT, Kalman, the stream) the
    /// mean forward velocity over the stride.
    pub forward_speed_m_s: f64,
    /// Largest and smallest running forward velocity, m/s (eq. 50).
    pub max_forward_velocity_m_s: f64,
    pub min_forward_velocity_m_s: f64,
    /// Gravity-free vertical acceleration at the stride's first sample, m/s².
    pub vertical_acc_at_start_m_s2: f64,
    /// Gravity-free vertical acceleration at the toe-off sample, m/s².
    pub vertical_acc_at_toe_off_m_s2: Option<f64>,
    /// Vertical displacement over the stride (end − start, up positive),
    /// m: with the horizontal displacement, the stride's grade.
    pub vertical_displacement_m: f64,
}

/// Gravity-free global acceleration: `a_G = q ⊗ a_L ⊗ q* − [0, 0, g]`
/// (eq. 37 and the gravity removal of SPEC §6.4).
pub fn global_linear_acceleration(q: Quat, acc_local_m_s2: Vec3) -> Vec3 {
    q.rotate(acc_local_m_s2) - Vec3::Z * STANDARD_GRAVITY_M_S2
}

/// Running state of the thesis's integration: rectangle-rule sums starting from
/// zero velocity and position at the stride's first sample (eq. 43–45):
/// `v_j = Σ_{t≤j} a_t Δt`, `p_j = Σ_{t≤j} v_t Δt`.
#[derive(Debug, Clone, Copy)]
pub struct ThesisIntegrator {
    dt_s: f64,
    velocity_m_s: Vec3,
    position_m: Vec3,
    motion: StrideMotion,
    samples: usize,
}

impl ThesisIntegrator {
    pub fn new(dt_s: f64) -> Self {
        ThesisIntegrator {
            dt_s,
            velocity_m_s: Vec3::ZERO,
            position_m: Vec3::ZERO,
            motion: StrideMotion {
                max_height_m: f64::NEG_INFINITY,
                max_forward_velocity_m_s: f64::NEG_INFINITY,
                min_forward_velocity_m_s: f64::INFINITY,
                ..StrideMotion::default()
            },
            samples: 0,
        }
    }

    /// Adds one gravity-free global acceleration sample; `is_toe_off` marks
    /// the D_f sample so its vertical acceleration is kept.
    pub fn push(&mut self, linear_acc_m_s2: Vec3, is_toe_off: bool) {
        if self.samples == 0 {
            self.motion.vertical_acc_at_start_m_s2 = linear_acc_m_s2.z();
        }
        if is_toe_off {
            self.motion.vertical_acc_at_toe_off_m_s2 = Some(linear_acc_m_s2.z());
        }
        self.velocity_m_s += linear_acc_m_s2 * self.dt_s;
        self.position_m += self.velocity_m_s * self.dt_s;
        let m = &mut self.motion;
        m.max_height_m = m.max_height_m.max(self.position_m.z());
        m.max_forward_velocity_m_s = m.max_forward_velocity_m_s.max(self.velocity_m_s.y());
        m.min_forward_velocity_m_s = m.min_forward_velocity_m_s.min(self.velocity_m_s.y());
        self.samples += 1;
    }

    /// The stride's motion; `None` if no sample was pushed.
    pub fn finish(self) -> Option<StrideMotion> {
        if self.samples == 0 {
            return None;
        }
        let p = self.position_m;
        Some(StrideMotion {
            forward_displacement_m: p.y(),
            horizontal_displacement_m: libm::hypot(p.x(), p.y()),
            forward_speed_m_s: self.velocity_m_s.y(),
            vertical_displacement_m: p.z(),
            ..self.motion
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_forward_acceleration_integrates_as_rectangle_sums() {
        // a = 2 m/s² for n samples: v_n = 2 n Δt, p_n = 2 Δt² n(n+1)/2.
        let dt = 0.01;
        let n = 50;
        let mut integ = ThesisIntegrator::new(dt);
        for _ in 0..n {
            integ.push(Vec3::new(0.0, 2.0, 0.0), false);
        }
        let m = integ.finish().unwrap();
        let nf = n as f64;
        assert!((m.forward_speed_m_s - 2.0 * nf * dt).abs() < 1e-12);
        assert!((m.forward_displacement_m - 2.0 * dt * dt * nf * (nf + 1.0) / 2.0).abs() < 1e-12);
        assert_eq!(m.max_height_m, 0.0);
        assert!((m.max_forward_velocity_m_s - 1.0).abs() < 1e-12);
        assert!((m.min_forward_velocity_m_s - 0.02).abs() < 1e-12);
    }

    #[test]
    fn gravity_is_removed_after_rotation() {
        let q = Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), 0.4);
        let at_rest_local = q.conjugate().rotate(Vec3::Z * STANDARD_GRAVITY_M_S2);
        assert!(global_linear_acceleration(q, at_rest_local).norm() < 1e-12);
    }

    #[test]
    fn toe_off_and_start_accelerations_are_kept() {
        let mut integ = ThesisIntegrator::new(0.01);
        integ.push(Vec3::new(0.0, 0.0, 30.0), false);
        integ.push(Vec3::new(0.0, 0.0, -5.0), true);
        let m = integ.finish().unwrap();
        assert_eq!(m.vertical_acc_at_start_m_s2, 30.0);
        assert_eq!(m.vertical_acc_at_toe_off_m_s2, Some(-5.0));
        assert!(ThesisIntegrator::new(0.01).finish().is_none());
    }
}
