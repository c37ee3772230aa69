//! Running dynamics from contact and flight times: the spring–mass model
//! of Morin et al. (2005) for the peak vertical ground reaction force, the
//! centre of mass's vertical excursion and the vertical and leg stiffness,
//! and running power as running power meters report it, scaled for the
//! grade by Minetti et al. (2002). docs/metrics.md gives the models, their
//! validity and their measured accuracy.
//!
//! These are the body's quantities, estimated from timing; the thesis's
//! `landing_force_n`, `energy_j` and `power_w` (SPEC eq. 47–51) are the
//! foot's own inertial force and energy, and stay as they are.

use crate::sensor::STANDARD_GRAVITY_M_S2;

const PI: f64 = core::f64::consts::PI;

/// Leg length over standing height (Morin et al. 2005 after Winter 1979:
/// the great trochanter at 0.53 of the height).
pub const LEG_LENGTH_PER_HEIGHT: f64 = 0.53;

/// Running power on the flat per unit mass and speed, W/kg per m/s
/// (= J/kg/m): running power meters (Stryd, Garmin) report ≈ 1 W/kg per
/// m/s on level ground, i.e. ≈ 1 kJ/kg/km, the net external work rate they
/// model rather than the metabolic cost.
pub const FLAT_POWER_W_KG_PER_M_S: f64 = 1.0;

/// Largest |grade| (rise over run) Minetti et al.'s polynomial was fitted
/// on; steeper grades are read at this bound.
pub const MAX_GRADE: f64 = 0.45;

/// The spring–mass model of one step (Morin et al. 2005, "A simple method
/// for measuring stiffness during running", J Appl Biomech 21:167–180).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringMass {
    /// `F_max / (m g) = (π/2)(t_f/t_c + 1)` (Morin eq. 4 over body weight).
    pub peak_force_bw: f64,
    /// Downward displacement of the centre of mass from landing to
    /// mid-stance, m: `Δy_c = F_max t_c² / (m π²) − g t_c² / 8` (Morin
    /// eq. 5; the paper writes it as the signed, negative displacement
    /// `−F_max t_c²/(m π²) + g t_c²/8`).
    pub contact_drop_m: f64,
    /// Peak-to-trough vertical excursion of the centre of mass over the
    /// step, m: `Δy_c + g t_f² / 8` (the rise of a ballistic flight of
    /// `t_f` above the take-off height is `g t_f²/8`, and take-off and
    /// landing are at the same height).
    pub oscillation_m: f64,
    /// `k_vert / m = F_max / (m Δy_c)`, N/m per kg (Morin eq. 6 over m).
    pub vertical_stiffness_n_m_kg: f64,
}

/// [`SpringMass`] of a step with contact time `contact_s` and the flight
/// time `flight_s` that follows it. `None` without flight (`flight_s ≤ 0`:
/// walking, to which the model does not apply), for a non-positive or
/// non-finite time, or when the model gives no downward excursion.
pub fn spring_mass(contact_s: f64, flight_s: f64) -> Option<SpringMass> {
    if !(contact_s.is_finite() && flight_s.is_finite() && contact_s > 0.0 && flight_s > 0.0) {
        return None;
    }
    let g = STANDARD_GRAVITY_M_S2;
    let peak_force_bw = 0.5 * PI * (flight_s / contact_s + 1.0);
    let f_per_kg = peak_force_bw * g;
    let tc2 = contact_s * contact_s;
    let contact_drop_m = f_per_kg * tc2 / (PI * PI) - g * tc2 / 8.0;
    // F_max/m > g·π²/8 ≈ 1.23 g always holds with flight (F_max ≥ π/2 BW),
    // so the drop is positive; the check guards the arithmetic.
    if contact_drop_m.is_nan() || contact_drop_m <= 0.0 {
        return None;
    }
    Some(SpringMass {
        peak_force_bw,
        contact_drop_m,
        oscillation_m: contact_drop_m + g * flight_s * flight_s / 8.0,
        vertical_stiffness_n_m_kg: f_per_kg / contact_drop_m,
    })
}

/// Leg compression `ΔL = L − √(L² − (v t_c / 2)²) + Δy_c`, m (Morin eq. 8,
/// the leg's half sweep angle from the distance `v t_c` the body travels
/// over the contact), for leg length `leg_m`, speed `speed_m_s`, contact
/// `contact_s` and the model's `contact_drop_m`. `None` when the half
/// distance exceeds the leg or an input is not positive.
pub fn leg_compression_m(
    leg_m: f64,
    speed_m_s: f64,
    contact_s: f64,
    contact_drop_m: f64,
) -> Option<f64> {
    let half = 0.5 * speed_m_s * contact_s;
    if !(leg_m > 0.0 && half > 0.0 && half < leg_m && contact_drop_m > 0.0) {
        return None;
    }
    Some(leg_m - libm::sqrt(leg_m * leg_m - half * half) + contact_drop_m)
}

/// Energy cost of running on grade `i` (rise over run), J/kg/m (Minetti
/// et al. 2002, "Energy cost of walking and running at extreme uphill and
/// downhill slopes", J Appl Physiol 93:1039–1046, eq. for C_r):
/// `C_r(i) = 155.4 i⁵ − 30.4 i⁴ − 43.3 i³ + 46.3 i² + 19.5 i + 3.6`,
/// fitted for −0.45 ≤ i ≤ 0.45.
pub fn minetti_running_cost_j_kg_m(i: f64) -> f64 {
    ((((155.4 * i - 30.4) * i - 43.3) * i + 46.3) * i + 19.5) * i + 3.6
}

/// The grade factor `C_r(i) / C_r(0)` with `i` clamped to ±[`MAX_GRADE`]
/// (the fitted range; a steeper stride reads as ±0.45). Its minimum, 0.49
/// at i ≈ −0.18, is the cheapest downhill; 1.12 at −0.45 and 5.40 at +0.45.
pub fn grade_factor(grade: f64) -> f64 {
    let i = grade.clamp(-MAX_GRADE, MAX_GRADE);
    minetti_running_cost_j_kg_m(i) / minetti_running_cost_j_kg_m(0.0)
}

/// Running power per kg, W/kg: [`FLAT_POWER_W_KG_PER_M_S`] × speed ×
/// [`grade_factor`]. `None` for a non-positive or non-finite speed or a
/// non-finite grade.
pub fn running_power_w_kg(speed_m_s: f64, grade: f64) -> Option<f64> {
    (speed_m_s.is_finite() && speed_m_s > 0.0 && grade.is_finite())
        .then(|| FLAT_POWER_W_KG_PER_M_S * speed_m_s * grade_factor(grade))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morins_equations_by_hand() {
        // t_c = 0.25 s, t_f = 0.125 s: F_max = (π/2)·1.5 BW.
        let s = spring_mass(0.25, 0.125).unwrap();
        let bw = 0.75 * PI;
        assert!((s.peak_force_bw - bw).abs() < 1e-12);
        let g = STANDARD_GRAVITY_M_S2;
        let drop = bw * g * 0.0625 / (PI * PI) - g * 0.0625 / 8.0;
        assert!((s.contact_drop_m - drop).abs() < 1e-12);
        // ≈ 0.0697 m in contact + 0.0192 m in flight.
        assert!(
            (s.contact_drop_m - 0.0697).abs() < 1e-4,
            "{}",
            s.contact_drop_m
        );
        assert!((s.oscillation_m - drop - g * 0.125 * 0.125 / 8.0).abs() < 1e-12);
        assert!((s.vertical_stiffness_n_m_kg - bw * g / drop).abs() < 1e-9);
    }

    #[test]
    fn the_drop_is_the_sine_force_integrated_twice() {
        // The model's own motion, integrated numerically (independent of
        // the closed form, which the issue once stated with the wrong sign):
        // landing at −g t_f/2, a = F_max sin(π t/t_c)/m − g over contact.
        let g = STANDARD_GRAVITY_M_S2;
        for (t_c, t_f) in [(0.25, 0.125), (0.18, 0.12), (0.3, 0.05)] {
            let s = spring_mass(t_c, t_f).unwrap();
            let f = s.peak_force_bw * g;
            let steps = 200_000;
            let dt = t_c / steps as f64;
            let (mut v, mut y, mut lowest) = (-g * t_f / 2.0, 0.0f64, 0.0f64);
            for k in 0..steps {
                let t = (k as f64 + 0.5) * dt;
                let a = f * libm::sin(PI * t / t_c) - g;
                y += v * dt + 0.5 * a * dt * dt;
                v += a * dt;
                lowest = lowest.min(y);
            }
            // The drop to mid-stance, and take-off at the landing's speed
            // reversed (a symmetric bounce).
            assert!((-lowest - s.contact_drop_m).abs() < 1e-6, "{t_c} {t_f}");
            assert!((v - g * t_f / 2.0).abs() < 1e-6, "{v}");
            assert!(y.abs() < 1e-6, "{y}");
        }
    }

    #[test]
    fn the_model_needs_flight() {
        assert!(spring_mass(0.6, 0.0).is_none());
        assert!(spring_mass(0.6, -0.1).is_none());
        assert!(spring_mass(0.0, 0.1).is_none());
        assert!(spring_mass(f64::NAN, 0.1).is_none());
        // The smallest flight still gives a positive drop (F ≥ π/2 BW).
        assert!(spring_mass(0.3, 1e-6).unwrap().contact_drop_m > 0.0);
    }

    #[test]
    fn leg_compression_by_hand() {
        // L = 1 m, v t_c / 2 = 0.6 m: L − 0.8 = 0.2 m, plus Δy_c.
        let d = leg_compression_m(1.0, 4.0, 0.3, 0.05).unwrap();
        assert!((d - 0.25).abs() < 1e-12);
        assert!(leg_compression_m(0.5, 4.0, 0.3, 0.05).is_none());
        assert!(leg_compression_m(1.0, 0.0, 0.3, 0.05).is_none());
    }

    #[test]
    fn the_grade_factor_follows_minetti() {
        assert_eq!(grade_factor(0.0), 1.0);
        // i = 0.1: 155.4e-5 − 30.4e-4 − 43.3e-3 + 46.3e-2 + 1.95 + 3.6.
        let c = 155.4e-5 - 30.4e-4 - 43.3e-3 + 46.3e-2 + 1.95 + 3.6;
        assert!((grade_factor(0.1) - c / 3.6).abs() < 1e-12);
        // Uphill costs more, a gentle downhill less, a steep one more again.
        assert!(grade_factor(0.1) > 1.5 && grade_factor(-0.1) < 0.8);
        assert!(grade_factor(-0.45) > grade_factor(-0.2));
        // Outside the fitted range the bound's factor.
        assert_eq!(grade_factor(0.9), grade_factor(MAX_GRADE));
        assert_eq!(grade_factor(-3.0), grade_factor(-MAX_GRADE));
        // Flat: 1 W/kg per m/s.
        assert_eq!(running_power_w_kg(3.5, 0.0), Some(3.5));
        assert_eq!(running_power_w_kg(-1.0, 0.0), None);
        assert_eq!(running_power_w_kg(3.0, f64::NAN), None);
    }
}
