//! Phase V — the 14 metrics (SPEC §7, eq. 39–53), the running
//! wearables' metrics of [`running`], and the running dynamics of
//! [`dynamics`] and [`shock`] (docs/metrics.md).

#[path = "metrics/dynamics.rs"]
pub mod dynamics;
#[path = "metrics/running.rs"]
pub mod running;
#[path = "metrics/shock.rs"]
pub mod shock;
#[path = "metrics/summary.rs"]
pub mod summary;

use crate::math::Vec3;
use running::StrikeType;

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

/// Where the spring–mass model ([`dynamics::spring_mass`]) takes the
/// flight time `t_f` of the step that follows the right foot's contact
/// (docs/metrics.md measures both on the simulator).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum FlightSource {
    /// The measured flight `t_f = I_o − D_f` (`flight_time_s`), or, in a
    /// stride without a left landing, [`FlightSource::SameFoot`]'s. On the
    /// simulator its per-stride error is the smaller at every speed, and
    /// it follows asymmetric steps, which the same-foot estimate cannot
    /// (+7 % on the peak force at a step symmetry index of −12 %).
    #[default]
    LeftLanding,
    /// The same foot's events only: `t_f = T_Tr / 2 − t_c`, i.e. the step
    /// `t_c + t_f` is half the stride (symmetric steps). It does not need
    /// the left landing I_o, felt through the body.
    SameFoot,
}

/// Settings of the metric stage.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MetricSettings {
    /// Runner's mass m, kg. Without it forces, energy and power are `None`.
    pub mass_kg: Option<f64>,
    /// Energy calibration constant K_E (eq. 49), dimensionless; thesis: 1.
    pub energy_constant: f64,
    /// Leg length L (great trochanter to the ground standing), m, for the
    /// leg stiffness; `None`: `leg_stiffness_kn_m` is `None`.
    pub leg_length_m: Option<f64>,
    /// The spring–mass model's flight time.
    pub flight_source: FlightSource,
}

impl Default for MetricSettings {
    fn default() -> Self {
        MetricSettings {
            mass_kg: None,
            energy_constant: 1.0,
            leg_length_m: None,
            flight_source: FlightSource::default(),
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
        if let Some(l) = self.leg_length_m {
            if !(l.is_finite() && (LEG_LENGTH_RANGE_M.0..=LEG_LENGTH_RANGE_M.1).contains(&l)) {
                return Err(CoreError::setting(
                    "leg-length",
                    "the leg length must be 0.3–1.5 m (great trochanter to the ground; about 0.53 × the height)",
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

/// Leg lengths [`MetricSettings::leg_length_m`] accepts, m: a child's to
/// the tallest adult's (0.53 × 0.6–2.8 m).
pub const LEG_LENGTH_RANGE_M: (f64, f64) = (0.3, 1.5);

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
    // Running wearables' metrics (docs/metrics.md); appended to the contract.
    /// Steps per minute, `120 / (D_o(i+1) − D_o(i))`.
    pub cadence_steps_min: Option<f64>,
    /// Ground contact time `D_f(i) − D_o(i)` (the thesis's T_A), s.
    pub ground_contact_time_s: Option<f64>,
    /// `max(0, I_o(i) − D_f(i))`, s.
    pub flight_time_s: Option<f64>,
    /// Ground contact time over `D_o(i+1) − D_o(i)`.
    pub duty_factor: Option<f64>,
    /// Foot pitch at contact relative to foot flat, degrees, toe up positive.
    pub foot_strike_angle_deg: Option<f64>,
    /// Rearfoot / midfoot / forefoot by the strike angle.
    pub strike_type: Option<StrikeType>,
    /// Largest eversion after contact during the stance, degrees.
    pub pronation_excursion_deg: Option<f64>,
    /// Peak eversion rate during the stance, deg/s.
    pub peak_pronation_velocity_deg_s: Option<f64>,
    /// Highest point of the sensor above its stance height, m.
    pub max_foot_clearance_m: Option<f64>,
    /// Heading change of the stride's displacement from the previous
    /// stride's, degrees, left turn positive.
    pub turning_angle_deg: Option<f64>,
    /// Symmetry index of right step `T_P` vs left step `T_Tr − T_P`, %.
    pub step_time_asymmetry_pct: Option<f64>,
    // Running dynamics (docs/metrics.md, [`dynamics`], [`shock`]); appended.
    /// The stride's grade, vertical over horizontal displacement of the
    /// foot between the stride's ends, %.
    pub grade_pct: Option<f64>,
    /// Spring–mass peak vertical ground reaction force, N (needs the mass).
    pub peak_vertical_force_n: Option<f64>,
    /// The same in body weights.
    pub peak_vertical_force_bw: Option<f64>,
    /// The centre of mass's peak-to-trough vertical excursion over the
    /// step, m (spring–mass model).
    pub com_vertical_oscillation_m: Option<f64>,
    /// `com_vertical_oscillation_m` over the step length `L_Tr / 2`, %.
    pub vertical_ratio_pct: Option<f64>,
    /// `F_max / Δy_c`, kN/m (needs the mass).
    pub vertical_stiffness_kn_m: Option<f64>,
    /// `F_max / ΔL`, kN/m (needs the mass and the leg length).
    pub leg_stiffness_kn_m: Option<f64>,
    /// Running power, W (needs the mass).
    pub running_power_w: Option<f64>,
    /// Running power per kg, W/kg.
    pub running_power_w_kg: Option<f64>,
    /// Peak ‖a‖ at landing, g.
    pub impact_peak_g: Option<f64>,
    /// Peak forward deceleration in stance, g.
    pub braking_peak_g: Option<f64>,
    // Uncertainty (docs/output.md); appended.
    /// Standard deviation of `stride_length_m`, m: the Kalman trajectory's
    /// white-noise model (`strides::length_sd`) and the sensor errors the
    /// calibration leaves (`strides::sensor_sd`) combined; `None` for the
    /// methods without an error model and in the stream.
    pub stride_length_sd_m: Option<f64>,
    /// The white-noise part of `stride_length_sd_m` alone, m (the SD before
    /// the sensor errors were added).
    pub stride_length_noise_sd_m: Option<f64>,
}

impl StrideMetrics {
    /// The foot strike angle and type, pronation excursion and peak
    /// pronation velocity of the stride's stance.
    pub fn set_stance_rotation(&mut self, r: &running::StanceRotation) {
        self.foot_strike_angle_deg = Some(r.strike_angle_deg);
        self.strike_type = Some(StrikeType::of_angle(r.strike_angle_deg));
        self.pronation_excursion_deg = Some(r.pronation_excursion_deg);
        self.peak_pronation_velocity_deg_s = Some(r.peak_pronation_velocity_deg_s);
    }

    /// The impact and braking peaks of the stride's stance.
    pub fn set_shock(&mut self, s: &shock::StanceShock) {
        self.impact_peak_g = Some(s.impact_peak_g);
        self.braking_peak_g = Some(s.braking_peak_g);
    }

    /// The contact and flight times the spring–mass model reads: `t_c` the
    /// ground contact time, `t_f` by `source` ([`FlightSource`]); `None`
    /// without a toe-off.
    pub fn model_times_s(&self, source: FlightSource) -> Option<(f64, f64)> {
        let t_c = self.ground_contact_time_s?;
        let same_foot = 0.5 * self.stride_time_s - t_c;
        let t_f = match source {
            FlightSource::SameFoot => same_foot,
            FlightSource::LeftLanding => self.flight_time_s.unwrap_or(same_foot),
        };
        Some((t_c, t_f))
    }
}

/// The running dynamics of [`StrideMetrics`] from its contact and flight
/// times, landing-to-landing speed `speed_m_s`, stride length and grade
/// (docs/metrics.md): spring–mass ([`dynamics::spring_mass`]) and running
/// power ([`dynamics::running_power_w_kg`]). Without flight (walking) all
/// of them are `None`: the models are of running.
pub fn set_dynamics(m: &mut StrideMetrics, speed_m_s: f64, settings: &MetricSettings) {
    let mass = settings.mass_kg;
    let times = m.model_times_s(settings.flight_source);
    let Some(((t_c, _), model)) =
        times.and_then(|(c, f)| Some(((c, f), dynamics::spring_mass(c, f)?)))
    else {
        return;
    };
    let g = STANDARD_GRAVITY_M_S2;
    m.peak_vertical_force_bw = Some(model.peak_force_bw);
    m.peak_vertical_force_n = mass.map(|kg| kg * g * model.peak_force_bw);
    m.com_vertical_oscillation_m = Some(model.oscillation_m);
    let step_m = 0.5 * m.stride_length_m;
    m.vertical_ratio_pct = (step_m > 0.0).then(|| 100.0 * model.oscillation_m / step_m);
    m.vertical_stiffness_kn_m = mass.map(|kg| kg * model.vertical_stiffness_n_m_kg / 1e3);
    m.leg_stiffness_kn_m = match (mass, settings.leg_length_m) {
        (Some(kg), Some(leg)) => {
            dynamics::leg_compression_m(leg, speed_m_s, t_c, model.contact_drop_m)
                .map(|dl| kg * g * model.peak_force_bw / dl / 1e3)
        }
        _ => None,
    };
    let grade = m.grade_pct.map_or(0.0, |p| p / 100.0);
    m.running_power_w_kg = dynamics::running_power_w_kg(speed_m_s, grade);
    m.running_power_w = mass.and_then(|kg| m.running_power_w_kg.map(|p| kg * p));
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
    let step_time_s = segment.left_contact.map(|s| t(s) - start_s);
    let contact_s = segment.toe_off.map(|s| t(s) - start_s);
    let energy_j = mass.map(|m| {
        let vmax = motion.max_forward_velocity_m_s;
        let vmin = motion.min_forward_velocity_m_s;
        settings.energy_constant
            * (m * STANDARD_GRAVITY_M_S2 * vertical_oscillation_m
                + 0.5 * m * (vmax * vmax - vmin * vmin))
    });
    let mut m = StrideMetrics {
        index,
        start_s,
        end_s,
        step_time_s,
        stride_time_s,
        stance_time_s: contact_s,
        swing_time_s: segment.toe_off.map(|s| end_s - t(s)),
        stride_length_m,
        vertical_oscillation_m,
        speed_m_s: motion.forward_speed_m_s,
        mean_speed_m_s: stride_length_m / stride_time_s,
        landing_force_n: mass.map(|m| m * motion.vertical_acc_at_start_m_s2),
        takeoff_force_n: mass.and_then(|m| motion.vertical_acc_at_toe_off_m_s2.map(|a| m * a)),
        energy_j,
        power_w: energy_j.map(|e| e / stride_time_s),
        cadence_steps_min: running::cadence_steps_min(stride_time_s),
        ground_contact_time_s: contact_s,
        flight_time_s: running::flight_time_s(segment.toe_off.map(t), segment.left_contact.map(t)),
        duty_factor: contact_s
            .filter(|_| stride_time_s > 0.0)
            .map(|c| c / stride_time_s),
        foot_strike_angle_deg: None,
        strike_type: None,
        pronation_excursion_deg: None,
        peak_pronation_velocity_deg_s: None,
        max_foot_clearance_m: vertical_oscillation_m
            .is_finite()
            .then_some(vertical_oscillation_m),
        turning_angle_deg: None,
        step_time_asymmetry_pct: running::step_time_asymmetry_pct(step_time_s, stride_time_s),
        grade_pct: (motion.horizontal_displacement_m > 0.0
            && motion.vertical_displacement_m.is_finite())
        .then(|| 100.0 * motion.vertical_displacement_m / motion.horizontal_displacement_m),
        peak_vertical_force_n: None,
        peak_vertical_force_bw: None,
        com_vertical_oscillation_m: None,
        vertical_ratio_pct: None,
        vertical_stiffness_kn_m: None,
        leg_stiffness_kn_m: None,
        running_power_w: None,
        running_power_w_kg: None,
        impact_peak_g: None,
        braking_peak_g: None,
        stride_length_sd_m: None,
        stride_length_noise_sd_m: None,
    };
    set_dynamics(&mut m, stride_length_m / stride_time_s, settings);
    m
}

/// Fills the impact and braking peaks of [`shock::stance_shock`] from the
/// accelerations `acc_m_s2` (frame L levelled, +Y the foot's forward axis;
/// the samples the events were found in).
pub fn add_shock_metrics(
    strides: &mut [StrideMetrics],
    segments: &[StrideSegment],
    acc_m_s2: &[Vec3],
    sample_rate_hz: f64,
) {
    for (m, seg) in strides.iter_mut().zip(segments) {
        let Some(toe_off) = seg.toe_off else { continue };
        if let Some(s) = shock::stance_shock(acc_m_s2, sample_rate_hz, seg.start, toe_off) {
            m.set_shock(&s);
        }
    }
}

/// Fills the stance-rotation metrics of [`running::stance_rotation`] from
/// the angular rates `gyr_rad_s` (frame L, the same samples the events
/// were found in) and the turning angles from the strides' headings
/// (`None` where the trajectory has none).
pub fn add_rotation_metrics(
    strides: &mut [StrideMetrics],
    segments: &[StrideSegment],
    gyr_rad_s: &[Vec3],
    sample_rate_hz: f64,
    headings_rad: Option<&[Option<f64>]>,
) {
    for (m, seg) in strides.iter_mut().zip(segments) {
        let Some(toe_off) = seg.toe_off else { continue };
        if let Some(r) = running::stance_rotation(gyr_rad_s, sample_rate_hz, seg.start, toe_off) {
            m.set_stance_rotation(&r);
        }
    }
    if let Some(h) = headings_rad {
        // Only consecutive strides (sharing a landing) have a turn between them.
        for i in 1..strides.len().min(h.len()).min(segments.len()) {
            if segments[i - 1].end == segments[i].start {
                strides[i].turning_angle_deg = running::turning_angle_deg(h[i - 1], h[i]);
            }
        }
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
    /// Mean over the strides of L_Tr / T_Tr
    /// ([`StrideMetrics::mean_speed_m_s`]; its key keeps the `mean_` of
    /// every summary mean: `mean_mean_speed_m_s`).
    #[cfg_attr(feature = "serde", serde(rename = "mean_mean_speed_m_s"))]
    pub mean_stride_speed_m_s: Option<f64>,
    pub mean_landing_force_n: Option<f64>,
    pub mean_takeoff_force_n: Option<f64>,
    pub mean_energy_j: Option<f64>,
    pub mean_power_w: Option<f64>,
    // Appended (docs/metrics.md).
    pub mean_cadence_steps_min: Option<f64>,
    pub mean_ground_contact_time_s: Option<f64>,
    pub mean_flight_time_s: Option<f64>,
    pub mean_duty_factor: Option<f64>,
    pub mean_foot_strike_angle_deg: Option<f64>,
    /// Strides of each strike type.
    pub rearfoot_strikes: usize,
    pub midfoot_strikes: usize,
    pub forefoot_strikes: usize,
    pub mean_pronation_excursion_deg: Option<f64>,
    pub mean_peak_pronation_velocity_deg_s: Option<f64>,
    pub mean_max_foot_clearance_m: Option<f64>,
    /// Σ turning angle, degrees (net heading change).
    pub total_turning_angle_deg: Option<f64>,
    pub mean_step_time_asymmetry_pct: Option<f64>,
    /// Stride-to-stride variability: coefficient of variation, %.
    pub stride_time_cv_pct: Option<f64>,
    pub stride_length_cv_pct: Option<f64>,
    pub ground_contact_time_cv_pct: Option<f64>,
    // Running dynamics, appended.
    pub mean_grade_pct: Option<f64>,
    pub mean_peak_vertical_force_n: Option<f64>,
    pub mean_peak_vertical_force_bw: Option<f64>,
    pub mean_com_vertical_oscillation_m: Option<f64>,
    pub mean_vertical_ratio_pct: Option<f64>,
    pub mean_vertical_stiffness_kn_m: Option<f64>,
    pub mean_leg_stiffness_kn_m: Option<f64>,
    pub mean_running_power_w: Option<f64>,
    pub mean_running_power_w_kg: Option<f64>,
    pub mean_impact_peak_g: Option<f64>,
    pub mean_braking_peak_g: Option<f64>,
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
            forward_speed_m_s: 0.3,
            max_forward_velocity_m_s: 6.0,
            min_forward_velocity_m_s: -1.0,
            vertical_acc_at_start_m_s2: 25.0,
            vertical_acc_at_toe_off_m_s2: Some(-4.0),
            vertical_displacement_m: 0.25,
        }
    }

    #[test]
    fn hand_computed_stride() {
        let settings = MetricSettings {
            mass_kg: Some(70.0),
            ..MetricSettings::default()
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
        let sum = summary::summarize(&[a, b], 3, 2, 10.0);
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
            ..MetricSettings::default()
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
    fn running_dynamics_of_a_hand_computed_stride() {
        let settings = MetricSettings {
            mass_kg: Some(70.0),
            leg_length_m: Some(0.9),
            ..MetricSettings::default()
        };
        let s = stride_metrics(0, &segment(), &motion(), 2.4, 400.0, &settings);
        // t_c = 0.25 s; t_f = I_o − D_f = 0.15 s (= 0.8/2 − 0.25 here).
        for source in [FlightSource::SameFoot, FlightSource::LeftLanding] {
            let (c, f) = s.model_times_s(source).unwrap();
            assert!((c - 0.25).abs() < 1e-12 && (f - 0.15).abs() < 1e-12);
        }
        // A left landing 20 ms later tells the two sources apart: I_o − D_f
        // = 0.2 s, while T/2 − t_c stays 0.15 s.
        let late_left = StrideSegment {
            left_contact: Some(580),
            ..segment()
        };
        let l = stride_metrics(0, &late_left, &motion(), 2.4, 400.0, &settings);
        let (_, f) = l.model_times_s(FlightSource::LeftLanding).unwrap();
        assert!((f - 0.2).abs() < 1e-12, "{f}");
        let (_, f) = l.model_times_s(FlightSource::SameFoot).unwrap();
        assert!((f - 0.15).abs() < 1e-12, "{f}");
        // Without a left landing, the measured source falls back on T/2 − t_c.
        let no_left = StrideSegment {
            left_contact: None,
            ..segment()
        };
        let n = stride_metrics(0, &no_left, &motion(), 2.4, 400.0, &settings);
        let (_, f) = n.model_times_s(FlightSource::LeftLanding).unwrap();
        assert!((f - 0.15).abs() < 1e-12);
        let (t_c, t_f) = (0.25, 0.15);
        let model = dynamics::spring_mass(t_c, t_f).unwrap();
        let g = STANDARD_GRAVITY_M_S2;
        let bw = core::f64::consts::FRAC_PI_2 * (t_f / t_c + 1.0);
        assert!((s.peak_vertical_force_bw.unwrap() - bw).abs() < 1e-9);
        assert!((s.peak_vertical_force_n.unwrap() - 70.0 * g * bw).abs() < 1e-6);
        assert!((s.com_vertical_oscillation_m.unwrap() - model.oscillation_m).abs() < 1e-12);
        // Step length 1.2 m.
        let ratio = 100.0 * model.oscillation_m / 1.2;
        assert!((s.vertical_ratio_pct.unwrap() - ratio).abs() < 1e-9);
        let k_vert = 70.0 * g * bw / model.contact_drop_m / 1e3;
        assert!((s.vertical_stiffness_kn_m.unwrap() - k_vert).abs() < 1e-9);
        // v = 3 m/s: half sweep 0.375 m of a 0.9 m leg.
        let dl = 0.9 - libm::sqrt(0.81 - 0.375 * 0.375) + model.contact_drop_m;
        assert!((s.leg_stiffness_kn_m.unwrap() - 70.0 * g * bw / dl / 1e3).abs() < 1e-9);
        // Grade 0.25 m over 2.5 m: 10 %; power 3 m/s × C_r(0.1)/C_r(0).
        assert!((s.grade_pct.unwrap() - 10.0).abs() < 1e-12);
        let p = 3.0 * dynamics::grade_factor(0.1);
        assert!((s.running_power_w_kg.unwrap() - p).abs() < 1e-9);
        assert!((s.running_power_w.unwrap() - 70.0 * p).abs() < 1e-9);
        // Without mass or leg length, only the mass-free keys.
        let s = stride_metrics(
            0,
            &segment(),
            &motion(),
            2.4,
            400.0,
            &MetricSettings::default(),
        );
        assert!(s.peak_vertical_force_bw.is_some() && s.com_vertical_oscillation_m.is_some());
        assert!(s.running_power_w_kg.is_some() && s.vertical_ratio_pct.is_some());
        assert!(s.peak_vertical_force_n.is_none() && s.vertical_stiffness_kn_m.is_none());
        assert!(s.leg_stiffness_kn_m.is_none() && s.running_power_w.is_none());
    }

    #[test]
    fn walking_has_no_running_dynamics() {
        // Contact 0.5 s of a 0.8 s stride: the steps overlap, no flight.
        let walk = StrideSegment {
            toe_off: Some(600),
            ..segment()
        };
        let settings = MetricSettings {
            mass_kg: Some(70.0),
            leg_length_m: Some(0.9),
            ..MetricSettings::default()
        };
        for source in [FlightSource::SameFoot, FlightSource::LeftLanding] {
            let s = stride_metrics(
                0,
                &walk,
                &motion(),
                2.4,
                400.0,
                &MetricSettings {
                    flight_source: source,
                    ..settings
                },
            );
            assert!(s.peak_vertical_force_bw.is_none() && s.running_power_w.is_none());
            assert!(s.com_vertical_oscillation_m.is_none() && s.leg_stiffness_kn_m.is_none());
            assert!(s.grade_pct.is_some());
        }
    }

    #[test]
    fn invalid_mass_is_refused() {
        let s = MetricSettings {
            mass_kg: Some(-3.0),
            ..MetricSettings::default()
        };
        assert!(matches!(
            s.validate(),
            Err(CoreError::InvalidSetting { name: "mass", .. })
        ));
        for leg in [0.1, 2.0, f64::NAN] {
            let s = MetricSettings {
                leg_length_m: Some(leg),
                ..MetricSettings::default()
            };
            assert!(matches!(
                s.validate(),
                Err(CoreError::InvalidSetting {
                    name: "leg-length",
                    ..
                })
            ));
        }
    }
}
