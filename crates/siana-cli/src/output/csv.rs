//! `--csv FILE`: one row per stride, the JSON stride keys as columns; an
//! empty cell is a missing value.

use super::{Exporter, Report};

pub struct Csv;

/// The columns: `index, start_s, end_s`, then the per-stride metric keys in
/// SPEC §7 order (the same keys the JSON and the evaluator use), then the
/// running wearables' metrics and the running dynamics (docs/metrics.md),
/// appended, then the stride length's standard deviation and its white-noise part.
pub const HEADER: [&str; 39] = [
    "index",
    "start_s",
    "end_s",
    "step_time_s",
    "stride_time_s",
    "stance_time_s",
    "swing_time_s",
    "stride_length_m",
    "vertical_oscillation_m",
    "speed_m_s",
    "mean_speed_m_s",
    "landing_force_n",
    "takeoff_force_n",
    "energy_j",
    "power_w",
    "cadence_steps_min",
    "ground_contact_time_s",
    "flight_time_s",
    "duty_factor",
    "foot_strike_angle_deg",
    "strike_type",
    "pronation_excursion_deg",
    "peak_pronation_velocity_deg_s",
    "max_foot_clearance_m",
    "turning_angle_deg",
    "step_time_asymmetry_pct",
    "grade_pct",
    "peak_vertical_force_n",
    "peak_vertical_force_bw",
    "com_vertical_oscillation_m",
    "vertical_ratio_pct",
    "vertical_stiffness_kn_m",
    "leg_stiffness_kn_m",
    "running_power_w",
    "running_power_w_kg",
    "impact_peak_g",
    "braking_peak_g",
    "stride_length_sd_m",
    "stride_length_noise_sd_m",
];

/// The JSON spelling of a strike type.
fn strike_name(t: siana_core::metrics::running::StrikeType) -> &'static str {
    use siana_core::metrics::running::StrikeType;
    match t {
        StrikeType::Rearfoot => "rearfoot",
        StrikeType::Midfoot => "midfoot",
        StrikeType::Forefoot => "forefoot",
    }
}

impl Exporter for Csv {
    fn render(&self, r: &Report<'_>) -> anyhow::Result<Vec<u8>> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(HEADER)?;
        let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
        for s in &r.analysis.strides {
            w.write_record([
                s.index.to_string(),
                s.start_s.to_string(),
                s.end_s.to_string(),
                opt(s.step_time_s),
                s.stride_time_s.to_string(),
                opt(s.stance_time_s),
                opt(s.swing_time_s),
                s.stride_length_m.to_string(),
                s.vertical_oscillation_m.to_string(),
                s.speed_m_s.to_string(),
                s.mean_speed_m_s.to_string(),
                opt(s.landing_force_n),
                opt(s.takeoff_force_n),
                opt(s.energy_j),
                opt(s.power_w),
                opt(s.cadence_steps_min),
                opt(s.ground_contact_time_s),
                opt(s.flight_time_s),
                opt(s.duty_factor),
                opt(s.foot_strike_angle_deg),
                s.strike_type
                    .map(strike_name)
                    .unwrap_or_default()
                    .to_string(),
                opt(s.pronation_excursion_deg),
                opt(s.peak_pronation_velocity_deg_s),
                opt(s.max_foot_clearance_m),
                opt(s.turning_angle_deg),
                opt(s.step_time_asymmetry_pct),
                opt(s.grade_pct),
                opt(s.peak_vertical_force_n),
                opt(s.peak_vertical_force_bw),
                opt(s.com_vertical_oscillation_m),
                opt(s.vertical_ratio_pct),
                opt(s.vertical_stiffness_kn_m),
                opt(s.leg_stiffness_kn_m),
                opt(s.running_power_w),
                opt(s.running_power_w_kg),
                opt(s.impact_peak_g),
                opt(s.braking_peak_g),
                opt(s.stride_length_sd_m),
                opt(s.stride_length_noise_sd_m),
            ])?;
        }
        Ok(w.into_inner()?)
    }
}

#[cfg(test)]
mod tests {
    use super::HEADER;
    use siana_lab::eval::Metric;

    #[test]
    fn header_is_the_evaluators_metric_list() {
        assert_eq!(HEADER[..3], ["index", "start_s", "end_s"]);
        let keys: Vec<&str> = Metric::ALL.iter().map(|m| m.key()).collect();
        assert_eq!(HEADER[3..3 + keys.len()], keys[..]);
    }
}
