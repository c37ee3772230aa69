//! Phase V — the 14 metrics (SPEC §7, eq. 39–53).

use crate::error::CoreError;
use crate::sensor::STANDARD_GRAVITY_M_S2;
use crate::strides::integration::StrideMotion;
use crate::strides::StrideSegment;

/// Where a stride starts and ends (`--stride-boundary`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum StrideBoundary {
    /// `[D_o(i), D_o(i+1))`, landing to landing, as the thesis (SPEC §7).
    #[default]
    InitialContact,
    /// Between the mid-stance (zero-velocity) instants of the stances
    /// around the stride's swing, as the mocap references (gaitmap's
    /// min-velocity strides, PyShoe's still-period centres). The stride
    /// time and the mean speed then use these ends; the event-based times
    /// (step, stance, swing) stay measured from D_o.
    MidStance,
}

impl StrideBoundary {
    pub fn name(self) -> &'static str {
        match self {
            StrideBoundary::InitialContact => "initial-contact",
            StrideBoundary::MidStance => "mid-stance",
        }
    }
}

/// Re-times a stride to run `[start, end]` in samples (the mid-stances of
/// [`StrideBoundary::MidStance`]): `start_s`, `end_s`, `stride_time_s`,
/// `mean_speed_m_s = L_Tr / T_Tr` and `power_w = E_Tr / T_Tr` follow. A
/// span of zero samples leaves the stride as it was.
pub fn rebound(m: &mut StrideMetrics, start: usize, end: usize, sample_rate_hz: f64) {
    if end <= start {
        return;
    }
    m.start_s = start as f64 / sample_rate_hz;
    m.end_s = end as f64 / sample_rate_hz;
    m.stride_time_s = m.end_s - m.start_s;
    m.mean_speed_m_s = m.stride_length_m / m.stride_time_s;
    m.power_w = m.energy_j.map(|e| e / m.stride_time_s);
}

/// Settings of the metric stage.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MetricSettings {
    /// Runner's mass m, kg. Without it forces, energy and power are `None`.
    pub mass_kg: Option<f64>,
    /// Energy calibration constant K_E (eq. 49), dimensionless; thesis: 1.
    pub energy_constant: f64,
}

impl Default for MetricSettings {
    fn default() -> Self {
        MetricSettings {
            mass_kg: None,
            energy_constant: 1.0,
        }
    }
}

impl MetricSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        if let Some(m) = self.mass_kg {
            if !(m.is_finite() && m > 0.0) {
                return Err(CoreError::setting(
                    "mass",
                    "the mass must be a positive number of kg",
                ));
            }
        }
        if !(self.energy_constant.is_finite() && self.energy_constant >= 0.0) {
            return Err(CoreError::setting(
                "energy-constant",
                "K_E must be a finite, non-negative number",
            ));
        }
        Ok(())
    }
}

/// The per-stride metrics. Times in s, lengths in m, speeds in m/s, forces
/// in N, energy in J, power in W. `None` where an event is missing or the
/// mass is unknown.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StrideMetrics {
    pub index: usize,
    /// D_o(i), s.
    pub start_s: f64,
    /// D_o(i+1), s.
    pub end_s: f64,
    /// 1. T_P = I_o(i) − D_o(i) (eq. 39).
    pub step_time_s: Option<f64>,
    /// 2. T_Tr = D_o(i+1) − D_o(i) (eq. 40).
    pub stride_time_s: f64,
    /// 3. T_A = D_f(i) − D_o(i) (eq. 41).
    pub stance_time_s: Option<f64>,
    /// 4. T_B = D_o(i+1) − D_f(i) (eq. 42).
    pub swing_time_s: Option<f64>,
    /// 5. L_Tr, stride length (eq. 43; method-dependent integration).
    pub stride_length_m: f64,
    /// 6. O_Tr, vertical oscillation: max foot height in the stride (eq. 44).
    pub vertical_oscillation_m: f64,
    /// 7. V_Tr, the seed's speed: single integral of a_y (eq. 45).
    pub speed_m_s: f64,
    /// L_Tr / T_Tr, the physically meaningful mean speed.
    pub mean_speed_m_s: f64,
    /// 9. F_A = m a_z at D_o (eq. 47).
    pub landing_force_n: Option<f64>,
    /// 10. F_D = m a_z at D_f (eq. 48).
    pub takeoff_force_n: Option<f64>,
    /// 11. E_Tr = K_E (m g O_Tr + ½ m (V_ymax² − V_ymin²)) (eq. 49).
    pub energy_j: Option<f64>,
    /// 12. P_Tr = E_Tr / T_Tr (eq. 51).
    pub power_w: Option<f64>,
}

/// Computes the metrics of one stride from its segment and integrated motion.
/// `stride_length_m` is passed separately: the integration method decides
/// which displacement is the stride length.
pub fn stride_metrics(
    index: usize,
    segment: &StrideSegment,
    motion: &StrideMotion,
    stride_length_m: f64,
    sample_rate_hz: f64,
    settings: &MetricSettings,
) -> StrideMetrics {
    let t = |sample: usize| sample as f64 / sample_rate_hz;
    let start_s = t(segment.start);
    let end_s = t(segment.end);
    let stride_time_s = end_s - start_s;
    let mass = settings.mass_kg;
    let vertical_oscillation_m = motion.max_height_m;
    let energy_j = mass.map(|m| {
        let vmax = motion.max_forward_velocity_m_s;
        let vmin = motion.min_forward_velocity_m_s;
        settings.energy_constant
            * (m * STANDARD_GRAVITY_M_S2 * vertical_oscillation_m
                + 0.5 * m * (vmax * vmax - vmin * vmin))
    });
    StrideMetrics {
        index,
        start_s,
        end_s,
        step_time_s: segment.left_contact.map(|s| t(s) - start_s),
        stride_time_s,
        stance_time_s: segment.toe_off.map(|s| t(s) - start_s),
        swing_time_s: segment.toe_off.map(|s| end_s - t(s)),
        stride_length_m,
        vertical_oscillation_m,
        speed_m_s: motion.end_forward_velocity_m_s,
        mean_speed_m_s: stride_length_m / stride_time_s,
        landing_force_n: mass.map(|m| m * motion.vertical_acc_at_start_m_s2),
        takeoff_force_n: mass.and_then(|m| motion.vertical_acc_at_toe_off_m_s2.map(|a| m * a)),
        energy_j,
        power_w: energy_j.map(|e| e / stride_time_s),
    }
}

/// Totals and means over the recording.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Summary {
    /// C_Tr = #D_o, metric 14 (eq. 53). The list of strides has one fewer entry,
    /// since a stride needs the next landing to close it.
    pub stride_count: usize,
    /// 13. C_P = #D_o + #I_o (eq. 52).
    pub step_count: usize,
    /// 8. L_To = Σ L_Tr (eq. 46), m.
    pub distance_m: f64,
    /// Recording duration, s.
    pub duration_s: f64,
    pub mean_step_time_s: Option<f64>,
    pub mean_stride_time_s: Option<f64>,
    pub mean_stance_time_s: Option<f64>,
    pub mean_swing_time_s: Option<f64>,
    pub mean_stride_length_m: Option<f64>,
    pub mean_vertical_oscillation_m: Option<f64>,
    pub mean_speed_m_s: Option<f64>,
    pub mean_mean_speed_m_s: Option<f64>,
    pub mean_landing_force_n: Option<f64>,
    pub mean_takeoff_force_n: Option<f64>,
    pub mean_energy_j: Option<f64>,
    pub mean_power_w: Option<f64>,
}

fn mean_of(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let (sum, n) = values
        .flatten()
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// Summary over strides (means skip missing values).
pub fn summarize(
    strides: &[StrideMetrics],
    right_landings: usize,
    left_landings: usize,
    duration_s: f64,
) -> Summary {
    let m = |f: fn(&StrideMetrics) -> Option<f64>| mean_of(strides.iter().map(f));
    Summary {
        stride_count: right_landings,
        step_count: right_landings + left_landings,
        // A fold from +0.0: an empty `sum()` of f64 is −0.0.
        distance_m: strides.iter().fold(0.0, |d, s| d + s.stride_length_m),
        duration_s,
        mean_step_time_s: m(|s| s.step_time_s),
        mean_stride_time_s: m(|s| Some(s.stride_time_s)),
        mean_stance_time_s: m(|s| s.stance_time_s),
        mean_swing_time_s: m(|s| s.swing_time_s),
        mean_stride_length_m: m(|s| Some(s.stride_length_m)),
        mean_vertical_oscillation_m: m(|s| Some(s.vertical_oscillation_m)),
        mean_speed_m_s: m(|s| Some(s.speed_m_s)),
        mean_mean_speed_m_s: m(|s| Some(s.mean_speed_m_s)),
        mean_landing_force_n: m(|s| s.landing_force_n),
        mean_takeoff_force_n: m(|s| s.takeoff_force_n),
        mean_energy_j: m(|s| s.energy_j),
        mean_power_w: m(|s| s.power_w),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn segment() -> StrideSegment {
        StrideSegment {
            start: 400,
            end: 720,
            toe_off: Some(500),
            left_contact: Some(560),
        }
    }

    fn motion() -> StrideMotion {
        StrideMotion {
            forward_displacement_m: 2.4,
            horizontal_displacement_m: 2.5,
            max_height_m: 0.12,
            end_forward_velocity_m_s: 0.3,
            max_forward_velocity_m_s: 6.0,
            min_forward_velocity_m_s: -1.0,
            vertical_acc_at_start_m_s2: 25.0,
            vertical_acc_at_toe_off_m_s2: Some(-4.0),
        }
    }

    #[test]
    fn hand_computed_stride() {
        let settings = MetricSettings {
            mass_kg: Some(70.0),
            energy_constant: 1.0,
        };
        let s = stride_metrics(3, &segment(), &motion(), 2.4, 400.0, &settings);
        assert_eq!(s.index, 3);
        assert!((s.start_s - 1.0).abs() < 1e-15 && (s.end_s - 1.8).abs() < 1e-15);
        assert!((s.stride_time_s - 0.8).abs() < 1e-12);
        assert!((s.stance_time_s.unwrap() - 0.25).abs() < 1e-12);
        assert!((s.swing_time_s.unwrap() - 0.55).abs() < 1e-12);
        assert!((s.step_time_s.unwrap() - 0.4).abs() < 1e-12);
        assert!((s.mean_speed_m_s - 3.0).abs() < 1e-12);
        assert_eq!(s.speed_m_s, 0.3);
        assert_eq!(s.landing_force_n, Some(1750.0));
        assert_eq!(s.takeoff_force_n, Some(-280.0));
        // E = 70·9.80665·0.12 + ½·70·(36 − 1) = 82.37586 + 1225.
        let e = 70.0 * 9.80665 * 0.12 + 0.5 * 70.0 * 35.0;
        assert!((s.energy_j.unwrap() - e).abs() < 1e-9);
        assert!((s.power_w.unwrap() - e / 0.8).abs() < 1e-9);
    }

    #[test]
    fn no_mass_means_no_force_energy_or_power() {
        let s = stride_metrics(
            0,
            &segment(),
            &motion(),
            2.4,
            400.0,
            &MetricSettings::default(),
        );
        assert!(s.landing_force_n.is_none() && s.takeoff_force_n.is_none());
        assert!(s.energy_j.is_none() && s.power_w.is_none());
    }

    #[test]
    fn summary_counts_follow_eq_52_53() {
        let a = stride_metrics(
            0,
            &segment(),
            &motion(),
            2.0,
            400.0,
            &MetricSettings::default(),
        );
        let b = stride_metrics(
            1,
            &segment(),
            &motion(),
            3.0,
            400.0,
            &MetricSettings::default(),
        );
        let sum = summarize(&[a, b], 3, 2, 10.0);
        assert_eq!(sum.stride_count, 3);
        assert_eq!(sum.step_count, 5);
        assert_eq!(sum.distance_m, 5.0);
        assert_eq!(sum.mean_stride_length_m, Some(2.5));
        assert_eq!(sum.mean_energy_j, None);
    }

    #[test]
    fn a_mid_stance_boundary_retimes_the_stride() {
        let settings = MetricSettings {
            mass_kg: Some(70.0),
            energy_constant: 1.0,
        };
        let mut s = stride_metrics(0, &segment(), &motion(), 2.4, 400.0, &settings);
        let before = s;
        // Mid-stances at 1.1 s and 1.9 s: 0.8 s, as landing to landing.
        rebound(&mut s, 440, 760, 400.0);
        assert!((s.start_s - 1.1).abs() < 1e-12 && (s.end_s - 1.9).abs() < 1e-12);
        assert!((s.stride_time_s - 0.8).abs() < 1e-12);
        assert!((s.mean_speed_m_s - 3.0).abs() < 1e-12);
        // Event-based times do not move.
        assert_eq!(s.stance_time_s, before.stance_time_s);
        assert_eq!(s.step_time_s, before.step_time_s);
        // 0.6 s between mid-stances: 4 m/s.
        rebound(&mut s, 440, 680, 400.0);
        assert!((s.mean_speed_m_s - 4.0).abs() < 1e-12);
        assert!((s.power_w.unwrap() - s.energy_j.unwrap() / 0.6).abs() < 1e-9);
        let kept = s;
        rebound(&mut s, 500, 500, 400.0);
        assert_eq!(s, kept);
    }

    #[test]
    fn invalid_mass_is_refused() {
        let s = MetricSettings {
            mass_kg: Some(-3.0),
            energy_constant: 1.0,
        };
        assert!(matches!(
            s.validate(),
            Err(CoreError::InvalidSetting { name: "mass", .. })
        ));
    }
}
