//! Reader for the analysis JSON written by `siana analyze --json`.
//!
//! The key names are fixed by the CLI; every per-stride value may be
//! `null` (an `Option<f64>` here). Unknown keys are ignored so the CLI can
//! add fields without breaking old readers.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::{read_text, EvalError};

/// The whole analysis file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnalysisJson {
    pub input: AnalysisInput,
    /// Calibration results, kept as opaque JSON (the evaluation does not read them).
    #[serde(default)]
    pub calibration: serde_json::Value,
    pub events: AnalysisEvents,
    #[serde(default)]
    pub strides: Vec<StrideRecord>,
    #[serde(default)]
    pub summary: AnalysisSummary,
}

/// What was analysed.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct AnalysisInput {
    #[serde(default)]
    pub path: Option<String>,
    #[serde(default)]
    pub sample_rate_hz: Option<f64>,
    #[serde(default)]
    pub samples: Option<u64>,
    #[serde(default)]
    pub duration_s: Option<f64>,
    #[serde(default)]
    pub preset: Option<String>,
    /// `right` or `left` (`--foot`; absent in files from before it: right).
    #[serde(default)]
    pub foot: Option<String>,
}

/// Detected event times in seconds from the first sample.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct AnalysisEvents {
    /// D_o (SPEC §4).
    #[serde(default)]
    pub right_initial_contact_s: Vec<f64>,
    /// D_f (SPEC §4).
    #[serde(default)]
    pub right_toe_off_s: Vec<f64>,
    /// I_o (SPEC §4).
    #[serde(default)]
    pub left_initial_contact_s: Vec<f64>,
    /// A left-foot sensor's D_f (`--foot left`).
    #[serde(default)]
    pub left_toe_off_s: Vec<f64>,
}

/// One stride `[start_s, end_s)` = `[D_o(i), D_o(i+1))` and its metrics
/// (SPEC §7). The simulator's truth file uses the same keys.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StrideRecord {
    #[serde(default)]
    pub index: usize,
    pub start_s: f64,
    pub end_s: f64,
    #[serde(default)]
    pub step_time_s: Option<f64>,
    #[serde(default)]
    pub stride_time_s: Option<f64>,
    #[serde(default)]
    pub stance_time_s: Option<f64>,
    #[serde(default)]
    pub swing_time_s: Option<f64>,
    #[serde(default)]
    pub stride_length_m: Option<f64>,
    #[serde(default)]
    pub vertical_oscillation_m: Option<f64>,
    #[serde(default)]
    pub speed_m_s: Option<f64>,
    #[serde(default)]
    pub mean_speed_m_s: Option<f64>,
    #[serde(default)]
    pub landing_force_n: Option<f64>,
    #[serde(default)]
    pub takeoff_force_n: Option<f64>,
    #[serde(default)]
    pub energy_j: Option<f64>,
    #[serde(default)]
    pub power_w: Option<f64>,
    /// The SD of `stride_length_m` (the default method's error model), m;
    /// not part of the simulator's truth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stride_length_sd_m: Option<f64>,
    /// Its white-noise part alone, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stride_length_noise_sd_m: Option<f64>,
}

/// Whole-recording results. The means the CLI adds are kept in `other`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct AnalysisSummary {
    #[serde(default)]
    pub stride_count: Option<u64>,
    #[serde(default)]
    pub step_count: Option<u64>,
    #[serde(default)]
    pub distance_m: Option<f64>,
    #[serde(default)]
    pub duration_s: Option<f64>,
    #[serde(flatten)]
    pub other: BTreeMap<String, serde_json::Value>,
}

impl AnalysisJson {
    /// Reads and parses an analysis JSON file.
    pub fn from_path(path: &Path) -> Result<Self, EvalError> {
        let text = read_text(path)?;
        Self::from_json_str(&text, &path.display().to_string())
    }

    /// Parses analysis JSON text; `source` names it in errors.
    /// A left-foot analysis (`input.foot` = `left`) is read in the sensor
    /// foot's terms: its own landings and toe-offs as D_o and D_f (the
    /// `right_*` fields here), the other foot's landings as I_o, so a
    /// reference of the sensor's foot is matched as a right foot's is.
    pub fn from_json_str(text: &str, source: &str) -> Result<Self, EvalError> {
        let mut a: AnalysisJson = serde_json::from_str(text).map_err(|e| EvalError::Json {
            path: source.to_string(),
            source: e,
        })?;
        if a.input.foot.as_deref() == Some("left") {
            let e = &mut a.events;
            std::mem::swap(
                &mut e.right_initial_contact_s,
                &mut e.left_initial_contact_s,
            );
            std::mem::swap(&mut e.right_toe_off_s, &mut e.left_toe_off_s);
        }
        Ok(a)
    }

    /// Recording length in seconds: `input.duration_s`, else
    /// `samples / sample_rate_hz`, else `summary.duration_s`.
    pub fn duration_s(&self) -> Option<f64> {
        let from_samples = match (self.input.samples, self.input.sample_rate_hz) {
            (Some(n), Some(fs)) if fs > 0.0 => Some(n as f64 / fs),
            _ => None,
        };
        self.input
            .duration_s
            .or(from_samples)
            .or(self.summary.duration_s)
            .filter(|d| d.is_finite())
    }
}
