//! Output formats of `siana analyze`, one file each behind one small trait
//! (like hyperfine's exporters).

pub mod csv;
pub mod json;
pub mod text;
pub mod trajectory;

use siana_core::pipeline::Analysis;

/// What every exporter sees: the analysis and where it came from.
pub struct Report<'a> {
    pub analysis: &'a Analysis,
    pub input_path: &'a str,
    pub preset: &'a str,
    pub samples: usize,
    pub method: &'a str,
    /// The `--stride-boundary` asked for (the analysis says which was used).
    pub requested_boundary: siana_core::metrics::StrideBoundary,
}

/// One output format.
pub trait Exporter {
    fn render(&self, report: &Report<'_>) -> anyhow::Result<Vec<u8>>;
}

/// Why a summary value is missing, said once in every format.
pub fn notes(report: &Report<'_>) -> Vec<String> {
    let mut notes = Vec::new();
    let c = &report.analysis.calibration;
    if c.rest_source == siana_core::pipeline::RestSource::Detected && c.rest_s.0 > 1.0 {
        notes.push(format!(
            "the standing rest used starts at {:.2} s, not at the start of the recording: start recordings standing still",
            c.rest_s.0
        ));
    }
    if report.analysis.calibration.rest_source == siana_core::pipeline::RestSource::Fallback {
        let (a, b) = report.analysis.calibration.rest_s;
        notes.push(format!(
            "no standing rest at the start of the recording: calibrated from the still run at {a:.2}–{b:.2} s; start recordings with a few seconds standing still, or pass --rest / --calibration"
        ));
    }
    if report
        .analysis
        .strides
        .iter()
        .all(|s| s.landing_force_n.is_none())
        && !report.analysis.strides.is_empty()
    {
        notes.push(
            "landing/take-off force, energy and power are null: they need the runner's mass (--mass KG)".to_string(),
        );
    }
    if report.requested_boundary != report.analysis.stride_boundary {
        notes.push(format!(
            "--stride-boundary {} needs stance detection, which --method {} has not: strides run {}",
            report.requested_boundary.name(),
            report.method,
            report.analysis.stride_boundary.name()
        ));
    }
    let yaw = &report.analysis.sensor_yaw;
    if let (Some(rejected), Some(t)) = (yaw.rejected_deg, yaw.travel) {
        notes.push(format!(
            "the foot travelled {:.0}° from the sensor's forward axis over {} steps, but with the axes as they are the landings match the impacts better: read as walking backward (or sideways) with the sensor on the foot's axis; --sensor-yaw {rejected:.0} turns it",
            t.heading_rad.to_degrees(),
            t.swings,
        ));
    }
    if yaw.applied_deg != 0.0 {
        notes.push(match (yaw.source, yaw.travel) {
            (siana_core::pipeline::YawSource::Estimated, Some(t)) => format!(
                "the foot travelled {:.0}° from the sensor's forward axis over {} steps: the sensor sits turned {:.0}° on the foot (turned in its mount), so its axes were turned back for the events and metrics; --sensor-yaw 0 keeps them as they are (a recording walked backward throughout reads like this)",
                t.heading_rad.to_degrees(),
                t.swings,
                yaw.applied_deg
            ),
            _ => format!(
                "the sensor's axes were turned {}° about the vertical (--sensor-yaw)",
                // Whole degrees as such, anything else to 0.1°.
                match (yaw.applied_deg * 10.0).round() / 10.0 {
                    d if d == d.round() => format!("{d:.0}"),
                    d => format!("{d:.1}"),
                }
            ),
        });
    }
    if report.analysis.clipped_gyro_samples > 0 {
        notes.push(format!(
            "the gyroscope clipped at its full scale in {} axis readings (fast swings): the trajectory restored their missing tilt and velocity from the stances around them (the heading is unobservable); a sensor with a larger range (±2000 °/s for running) avoids it",
            report.analysis.clipped_gyro_samples
        ));
    }
    if report.analysis.strides.is_empty() {
        notes.push(if report.analysis.events.right_initial_contact.len() < 2 {
            "no stride: fewer than two right landings were detected".to_string()
        } else {
            "no stride".to_string()
        });
    }
    notes
}

/// One summary line of the thesis's metrics: label, value, decimals, unit.
pub type SummaryLine = (&'static str, Option<f64>, usize, &'static str);

/// The thesis's summary metrics (means per stride and the distance) in the
/// order the text summary lists them; the text and HTML reports format
/// these same lines, each in its own way.
pub fn thesis_summary(s: &siana_core::metrics::Summary) -> [SummaryLine; 12] {
    [
        ("step time", s.mean_step_time_s, 3, "s"),
        ("stride time", s.mean_stride_time_s, 3, "s"),
        ("stance time", s.mean_stance_time_s, 3, "s"),
        ("swing time", s.mean_swing_time_s, 3, "s"),
        ("stride length", s.mean_stride_length_m, 3, "m"),
        (
            "vertical oscillation",
            s.mean_vertical_oscillation_m,
            3,
            "m",
        ),
        ("speed (eq. 45)", s.mean_speed_m_s, 3, "m/s"),
        ("distance", Some(s.distance_m), 2, "m"),
        ("landing force", s.mean_landing_force_n, 0, "N"),
        ("take-off force", s.mean_takeoff_force_n, 0, "N"),
        ("energy", s.mean_energy_j, 1, "J"),
        ("power", s.mean_power_w, 1, "W"),
    ]
}
