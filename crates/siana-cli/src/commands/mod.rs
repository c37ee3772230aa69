//! One file per subcommand, plus what they share.

pub mod accuracy;
pub mod analyze;
pub mod calibrate;
pub mod evaluate;
pub mod gaps;
pub mod simulate;

use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

use siana_core::calibration::rest::RestPeriod;
use siana_core::calibration::{AccelerometerSolver, CalibrationSettings};
use siana_core::pipeline::{Observer, Stage};
use siana_core::sensor::ImuSeries;

use crate::cli::{AccSolverArg, CalibrationArgs};
use crate::error::UsageError;

/// `--rest`, if given, against the recording.
pub fn rest_arg(
    args: &CalibrationArgs,
    series: &ImuSeries,
) -> Result<Option<RestPeriod>, UsageError> {
    let rest = args
        .rest
        .as_deref()
        .map(|r| rest_period(r, series))
        .transpose()?;
    if let (Some(r), Some(text)) = (rest, args.rest.as_deref()) {
        if let Some(why) = not_still(series, r) {
            eprintln!(
                "siana: warning: --rest {text} does not look like standing still ({why}); the calibration assumes it is"
            );
        }
    }
    Ok(rest)
}

/// Why a window is not a rest, if it is not: mean angular rate above
/// 0.2 rad/s or specific-force magnitude spread above 0.5 m/s² RMS (about
/// ten times what a still sensor shows, so only motion trips it).
fn not_still(series: &ImuSeries, rest: RestPeriod) -> Option<String> {
    let gyr = &series.gyr_rad_s[rest.start..rest.end];
    let acc = &series.acc_m_s2[rest.start..rest.end];
    let n = gyr.len().max(1) as f64;
    let mean_rate = gyr.iter().map(|w| w.norm()).sum::<f64>() / n;
    let norms: Vec<f64> = acc.iter().map(|a| a.norm()).collect();
    let mean = norms.iter().sum::<f64>() / n;
    let spread = (norms.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    if mean_rate > 0.2 {
        Some(format!("mean angular rate {mean_rate:.2} rad/s"))
    } else if spread > 0.5 {
        Some(format!(
            "acceleration magnitude varies by {spread:.2} m/s² RMS"
        ))
    } else {
        None
    }
}

/// Parses `--rest START_S:END_S` against the recording.
pub fn rest_period(text: &str, series: &ImuSeries) -> Result<RestPeriod, UsageError> {
    let bad = || {
        UsageError(format!(
            "invalid value '{text}' for --rest: expected START_S:END_S, e.g. 0:8.5"
        ))
    };
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let start: f64 = a.trim().parse().map_err(|_| bad())?;
    let end: f64 = b.trim().parse().map_err(|_| bad())?;
    RestPeriod::from_seconds(start, end, series.sample_rate_hz, series.len())
        .map_err(|e| UsageError(format!("--rest {text}: {e}")))
}

/// Calibration settings from the shared flags.
pub fn calibration_settings(args: &CalibrationArgs) -> CalibrationSettings {
    let mut s = CalibrationSettings::default();
    s.accelerometer.solver = match args.acc_solver {
        AccSolverArg::ClosedForm => AccelerometerSolver::ClosedForm,
        AccSolverArg::Qhadam => AccelerometerSolver::Qhadam,
    };
    s.gyroscope.seed = args.seed;
    s
}

/// Times stages for `--timings` and shows progress on an interactive stderr.
pub struct Watch {
    timings: bool,
    interactive: bool,
    started: Option<(Stage, Instant)>,
}

impl Watch {
    pub fn new(timings: bool, quiet: bool) -> Self {
        Watch {
            timings,
            interactive: !quiet && std::io::stderr().is_terminal(),
            started: None,
        }
    }
}

impl Observer for Watch {
    fn stage_started(&mut self, stage: Stage) {
        if self.interactive {
            eprint!("\r\x1b[K{} …", stage.name());
        }
        self.started = Some((stage, Instant::now()));
    }
    fn stage_finished(&mut self, stage: Stage) {
        if let Some((s, t)) = self.started.take() {
            if s == stage && self.timings {
                if self.interactive {
                    eprint!("\r\x1b[K");
                }
                eprintln!("timing {} {:.6}", stage.name(), t.elapsed().as_secs_f64());
            }
        }
        if self.interactive {
            eprint!("\r\x1b[K");
        }
    }
    fn progress(&mut self, stage: Stage, done: usize, total: usize) {
        if self.interactive && (done % 16 == 0 || done == total) {
            eprint!("\r\x1b[K{} {done}/{total}", stage.name());
        }
    }
}

/// Writes a whole output file atomically (temporary file + rename: an
/// existing file is replaced whole or not at all), naming it on failure (a
/// path the user gave that cannot be written is bad usage: exit 2).
pub fn write_file(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    Ok(siana_cli::atomic::write_atomic(path, bytes)?)
}

/// [`write_file`], refusing an output that is one of the `inputs`.
pub fn write_output(path: &Path, bytes: &[u8], inputs: &[&Path]) -> anyhow::Result<()> {
    siana_cli::atomic::refuse_overwriting_input(path, inputs)?;
    write_file(path, bytes)
}
