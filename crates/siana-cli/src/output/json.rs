//! `--json FILE`: the stable JSON contract documented in docs/output.md.

use serde::Serialize;
use siana_core::metrics::{StrideMetrics, Summary};

use super::{notes, Exporter, Report};
use crate::input::Foot;

pub struct Json;

#[derive(Serialize)]
struct Input<'a> {
    path: &'a str,
    sample_rate_hz: f64,
    samples: usize,
    duration_s: f64,
    preset: &'a str,
    /// Appended: the foot that carries the sensor (`--foot`).
    foot: &'static str,
    /// Appended: the multi-pose calibration file applied, or null.
    pose_calibration: Option<&'a str>,
}

#[derive(Serialize)]
struct Iterations {
    accelerometer: u64,
    gyroscope: u64,
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct CalibrationJson {
    K_A: [[f64; 3]; 3],
    gyro_bias_rad_s: [f64; 3],
    K_omega: [[f64; 3]; 3],
    accelerometer_loss_before: f64,
    accelerometer_loss_after: f64,
    gyroscope_loss_before: f64,
    gyroscope_loss_after: f64,
    iterations: Iterations,
    rest_s: [f64; 2],
    rest_source: siana_core::pipeline::RestSource,
    acc_offset_m_s2: Option<[f64; 3]>,
}

#[derive(Serialize)]
struct Events {
    right_initial_contact_s: Vec<f64>,
    right_toe_off_s: Vec<f64>,
    left_initial_contact_s: Vec<f64>,
    /// Appended: a left-foot sensor's toe-offs (empty for a right foot).
    left_toe_off_s: Vec<f64>,
}

#[derive(Serialize)]
struct SummaryJson<'a> {
    #[serde(flatten)]
    summary: &'a Summary,
    notes: Vec<String>,
}

#[derive(Serialize)]
struct Mounting {
    sensor_yaw_deg: f64,
    sensor_yaw_source: &'static str,
    travel_heading_deg: Option<f64>,
    travel_steps: usize,
    travel_resultant: Option<f64>,
    kept_by_impacts: bool,
}

#[derive(Serialize)]
struct Document<'a> {
    format: &'static str,
    method: &'a str,
    /// Appended: `initial-contact` or `mid-stance` (docs/output.md).
    stride_boundary: &'static str,
    input: Input<'a>,
    calibration: CalibrationJson,
    events: Events,
    strides: &'a [StrideMetrics],
    summary: SummaryJson<'a>,
    /// Appended: how the sensor sits on the foot (`--sensor-yaw`).
    mounting: Mounting,
}

impl Exporter for Json {
    fn render(&self, r: &Report<'_>) -> anyhow::Result<Vec<u8>> {
        let a = r.analysis;
        let c = &a.calibration;
        let secs = |v: &[usize]| v.iter().map(|&i| i as f64 / a.sample_rate_hz).collect();
        let doc = Document {
            format: "siana-analysis/1",
            method: r.method,
            stride_boundary: a.stride_boundary.name(),
            input: Input {
                path: r.input_path,
                sample_rate_hz: a.sample_rate_hz,
                samples: r.samples,
                duration_s: a.summary.duration_s,
                preset: r.preset,
                foot: r.foot.name(),
                pose_calibration: r.pose_calibration,
            },
            calibration: CalibrationJson {
                K_A: c.calibration.k_a.0,
                gyro_bias_rad_s: c.calibration.gyro_bias_rad_s.0,
                K_omega: c.calibration.k_omega.0,
                accelerometer_loss_before: c.report.accelerometer_loss_before,
                accelerometer_loss_after: c.report.accelerometer_loss_after,
                gyroscope_loss_before: c.report.gyroscope_loss_before,
                gyroscope_loss_after: c.report.gyroscope_loss_after,
                iterations: Iterations {
                    accelerometer: c.report.accelerometer_iterations as u64,
                    gyroscope: c.report.gyroscope_iterations as u64,
                },
                rest_s: [c.rest_s.0, c.rest_s.1],
                rest_source: c.rest_source,
                acc_offset_m_s2: c.calibration.acc_offset_m_s2.map(|o| o.0),
            },
            // The analysis names the sensor's foot "right"; a left-foot
            // sensor's events go under the left keys, the other foot's
            // landings (felt through the body) under the right.
            events: match r.foot {
                // `auto` is decided before a report is made.
                Foot::Right | Foot::Auto => Events {
                    right_initial_contact_s: secs(&a.events.right_initial_contact),
                    right_toe_off_s: secs(&a.events.right_toe_off),
                    left_initial_contact_s: secs(&a.events.left_initial_contact),
                    left_toe_off_s: Vec::new(),
                },
                Foot::Left => Events {
                    right_initial_contact_s: secs(&a.events.left_initial_contact),
                    right_toe_off_s: Vec::new(),
                    left_initial_contact_s: secs(&a.events.right_initial_contact),
                    left_toe_off_s: secs(&a.events.right_toe_off),
                },
            },
            strides: &a.strides,
            summary: SummaryJson {
                summary: &a.summary,
                notes: notes(r),
            },
            mounting: {
                let y = &a.sensor_yaw;
                Mounting {
                    sensor_yaw_deg: y.applied_deg,
                    sensor_yaw_source: y.source.name(),
                    travel_heading_deg: y.travel.map(|t| t.heading_rad.to_degrees()),
                    travel_steps: y.travel.map_or(0, |t| t.swings),
                    travel_resultant: y.travel.map(|t| t.resultant),
                    kept_by_impacts: y.rejected_deg.is_some(),
                }
            },
        };
        let mut out = serde_json::to_vec_pretty(&doc)?;
        out.push(b'\n');
        Ok(out)
    }
}
