//! `siana calibrate`: Phase I alone, saved for reuse.

use std::time::Instant;

use serde::{Deserialize, Serialize};
use siana_core::pipeline::{calibrate_series, CalibrationResult};

use super::{calibration_settings, rest_arg, write_output};
use crate::cli::CalibrateArgs;
use crate::error::UsageError;
use crate::input;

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

pub fn run(args: &CalibrateArgs) -> anyhow::Result<()> {
    let frame = args.frame.frame()?;
    let recording = input::load_recording(&args.input, &frame, &args.frame.csv()?)?;
    for w in &recording.warnings {
        eprintln!("siana: warning: {w}");
    }
    let series = recording.series;
    let rest = rest_arg(&args.calibration, &series)?;
    let t = Instant::now();
    let result = calibrate_series(&series, &calibration_settings(&args.calibration), rest)
        .map_err(|e| UsageError(format!("{}: {e}", args.input.display())))?;
    if args.timings {
        eprintln!("timing calibration {:.6}", t.elapsed().as_secs_f64());
    }
    let file = CalibrationFile {
        format: FORMAT.to_string(),
        source: args.input.display().to_string(),
        sample_rate_hz: series.sample_rate_hz,
        result,
    };
    let mut bytes = serde_json::to_vec_pretty(&file)?;
    bytes.push(b'\n');
    write_output(&args.out, &bytes, &[args.input.as_path()])?;
    let r = &result.report;
    println!(
        "calibrated from rest {:.2}–{:.2} s: accelerometer loss {:.3e} → {:.3e} ({} iterations), gyroscope loss {:.3e} → {:.3e} ({} iterations); saved {}",
        result.rest_s.0,
        result.rest_s.1,
        r.accelerometer_loss_before,
        r.accelerometer_loss_after,
        r.accelerometer_iterations,
        r.gyroscope_loss_before,
        r.gyroscope_loss_after,
        r.gyroscope_iterations,
        args.out.display()
    );
    Ok(())
}
