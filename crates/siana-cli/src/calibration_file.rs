//! The calibration file `siana calibrate` writes and `analyze
//! --calibration` (and `siana.analyze(calibration=…)`) reads: Phase I saved
//! once for a device, reused for its recordings.

use serde::{Deserialize, Serialize};
use siana_core::pipeline::CalibrationResult;

use crate::error::UsageError;

/// The saved calibration file.
#[derive(Serialize, Deserialize)]
pub struct CalibrationFile {
    pub format: String,
    pub source: String,
    pub sample_rate_hz: f64,
    #[serde(flatten)]
    pub result: CalibrationResult,
}

pub const FORMAT: &str = "siana-calibration/1";

/// Reads a file written by `siana calibrate`.
pub fn load(path: &std::path::Path) -> Result<CalibrationResult, UsageError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        UsageError(format!(
            "{}: cannot read the calibration: {e}",
            path.display()
        ))
    })?;
    parse(&text, &path.display().to_string())
}

/// Parses the text of a calibration file; `source` names it in errors.
pub fn parse(text: &str, source: &str) -> Result<CalibrationResult, UsageError> {
    let file: CalibrationFile = serde_json::from_str(text).map_err(|e| {
        UsageError(format!(
            "{source}: line {}, column {}: not a calibration written by `siana calibrate`: {e}",
            e.line(),
            e.column()
        ))
    })?;
    if file.format != FORMAT {
        return Err(UsageError(format!(
            "{source}: format '{}' is not '{FORMAT}'",
            file.format
        )));
    }
    if !(file.result.calibration.k_a.is_finite() && file.result.calibration.k_omega.is_finite()) {
        return Err(UsageError(format!("{source}: the matrices are not finite")));
    }
    Ok(file.result)
}

/// The file's bytes (pretty JSON and a final newline) for a calibration of
/// the recording `source` at `sample_rate_hz`.
pub fn render(source: &str, sample_rate_hz: f64, result: CalibrationResult) -> Vec<u8> {
    let file = CalibrationFile {
        format: FORMAT.to_string(),
        source: source.to_string(),
        sample_rate_hz,
        result,
    };
    // A struct of numbers and strings always serialises.
    let mut bytes = serde_json::to_vec_pretty(&file).unwrap_or_default();
    bytes.push(b'\n');
    bytes
}
