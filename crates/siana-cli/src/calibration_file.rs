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
    let file: CalibrationFile = serde_json::from_str(&text).map_err(|e| {
        UsageError(format!(
            "{}: line {}, column {}: not a calibration written by `siana calibrate`: {e}",
            path.display(),
            e.line(),
            e.column()
        ))
    })?;
    if file.format != FORMAT {
        return Err(UsageError(format!(
            "{}: format '{}' is not '{FORMAT}'",
            path.display(),
            file.format
        )));
    }
    if !(file.result.calibration.k_a.is_finite() && file.result.calibration.k_omega.is_finite()) {
        return Err(UsageError(format!(
            "{}: the matrices are not finite",
            path.display()
        )));
    }
    Ok(file.result)
}
