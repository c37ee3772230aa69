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
    /// Whether a leg length (or height) was given.
    pub leg_length_given: bool,
    /// The foot that carries the sensor (`--foot`): names the events.
    pub foot: crate::input::Foot,
    /// The multi-pose calibration applied (`--calibration` of a
    /// `siana calibrate --poses` file): its path.
    pub pose_calibration: Option<&'a str>,
}

/// One output format.
pub trait Exporter {
    fn render(&self, report: &Report<'_>) -> anyhow::Result<Vec<u8>>;
}

/// The note that a multi-pose calibration was applied (batch and stream).
pub fn pose_note(path: &str) -> String {
    format!(
        "the multi-pose calibration {path} (siana calibrate --poses) was applied to every sample first: its accelerometer offset, scale and misalignment and its gyroscope offset and scale; the recording's own rest then gave the tilt and the gyroscope offset left"
    )
}

/// Why a summary value is missing, said once in every format.
pub fn notes(report: &Report<'_>) -> Vec<String> {
    let mut notes = Vec::new();
    if let Some(path) = report.pose_calibration {
        notes.push(pose_note(path));
    }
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
    if c.rest_source == siana_core::pipeline::RestSource::Gait {
        notes.push(
            "no still period anywhere in the recording: calibrated from the gait itself (gravity from the strides between mid-stances, the gyro offset from their velocity closure, level ground assumed); start recordings with a few seconds standing still, or pass --rest / --calibration".to_string(),
        );
    }
    if let Some(o) = c.calibration.acc_offset_m_s2 {
        let mg = o.norm() / siana_core::sensor::STANDARD_GRAVITY_M_S2 * 1e3;
        // 2.5 σ of a consumer part's offset (`strides::inertial::ACC_OFFSET_SIGMA_G`,
        // 20 mG): below, the PyShoe walks' own 10–40 mG, not worth a note.
        if mg >= 50.0 {
            notes.push(format!(
                "the accelerometer reads an offset of {mg:.0} mG across gravity (measured from the walking strides, removed)"
            ));
        }
    }
    let strides = &report.analysis.strides;
    if strides.iter().all(|s| s.landing_force_n.is_none()) && !strides.is_empty() {
        notes.push(
            "the forces in N, the stiffnesses, the running power in W and the thesis's foot force, energy and power are null: they need the runner's mass (--mass KG)".to_string(),
        );
    }
    let running = strides
        .iter()
        .filter(|s| s.peak_vertical_force_bw.is_some())
        .count();
    if running < strides.len() {
        notes.push(format!(
            "strides without flight (walking, or no toe-off): {} of {}; the spring–mass running dynamics and the running power are null for them",
            strides.len() - running,
            strides.len()
        ));
    }
    if running > 0 && strides.iter().all(|s| s.leg_stiffness_kn_m.is_none()) {
        notes.push(
            if report.leg_length_given {
                "the leg stiffness is null: it needs the mass (--mass KG), and the body's travel in contact (speed × contact time) shorter than twice the leg"
            } else {
                "the leg stiffness is null: it needs the leg length (--leg-length M, or --height M for 0.53 × the height) and the mass"
            }
            .to_string(),
        );
    }
    let steep = strides
        .iter()
        .filter(|s| {
            s.running_power_w_kg.is_some()
                && s.grade_pct
                    .is_some_and(|g| g.abs() > 100.0 * siana_core::metrics::dynamics::MAX_GRADE)
        })
        .count();
    if steep > 0 {
        notes.push(format!(
            "{steep} strides rose or fell more than 45 % (the range of Minetti's grade factor): their running power is read at ±45 %"
        ));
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
            format!(
                "no stride: fewer than two {} were detected",
                crate::input::foot::event_names(report.foot).0
            )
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
            "foot vertical oscillation (eq. 44)",
            s.mean_vertical_oscillation_m,
            3,
            "m",
        ),
        ("speed (eq. 45)", s.mean_speed_m_s, 3, "m/s"),
        ("distance", Some(s.distance_m), 2, "m"),
        (
            "foot inertial force, landing (eq. 47)",
            s.mean_landing_force_n,
            0,
            "N",
        ),
        (
            "foot inertial force, take-off (eq. 48)",
            s.mean_takeoff_force_n,
            0,
            "N",
        ),
        ("foot energy (eq. 49)", s.mean_energy_j, 1, "J"),
        ("foot power (eq. 51)", s.mean_power_w, 1, "W"),
    ]
}

/// The running dynamics' summary lines (docs/metrics.md), in the order
/// the text summary lists them; the HTML report shows the same.
pub fn dynamics_summary(s: &siana_core::metrics::Summary) -> [SummaryLine; 11] {
    [
        (
            "peak vertical force",
            s.mean_peak_vertical_force_bw,
            2,
            "BW",
        ),
        ("peak vertical force", s.mean_peak_vertical_force_n, 0, "N"),
        (
            "COM vertical oscillation",
            s.mean_com_vertical_oscillation_m,
            3,
            "m",
        ),
        ("vertical ratio", s.mean_vertical_ratio_pct, 1, "%"),
        (
            "vertical stiffness",
            s.mean_vertical_stiffness_kn_m,
            1,
            "kN/m",
        ),
        ("leg stiffness", s.mean_leg_stiffness_kn_m, 1, "kN/m"),
        ("running power", s.mean_running_power_w, 0, "W"),
        ("running power", s.mean_running_power_w_kg, 2, "W/kg"),
        ("grade", s.mean_grade_pct, 1, "%"),
        ("impact peak", s.mean_impact_peak_g, 1, "g"),
        ("braking peak", s.mean_braking_peak_g, 1, "g"),
    ]
}
