//! Output formats of `siana analyze`, one file each behind one small trait
//! (like hyperfine's exporters).

pub mod csv;
pub mod json;
pub mod text;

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
    if report.analysis.strides.is_empty() {
        notes.push(if report.analysis.events.right_initial_contact.len() < 2 {
            "no stride: fewer than two right landings were detected".to_string()
        } else {
            "no stride".to_string()
        });
    }
    notes
}
