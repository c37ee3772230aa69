//! One file per subcommand, plus what they share.

pub mod analyze;
pub mod batch;
pub mod calibrate;
pub mod completions;
pub mod evaluate;
pub mod runner;
pub mod simulate;
pub mod stream;

use std::io::IsTerminal;
use std::path::Path;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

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
    warn: &dyn Fn(&str),
) -> Result<Option<RestPeriod>, UsageError> {
    let rest = args
        .rest
        .as_deref()
        .map(|r| rest_period(r, series))
        .transpose()?;
    if let (Some(r), Some(text)) = (rest, args.rest.as_deref()) {
        if let Some(why) = not_still(series, r) {
            warn(&format!(
                "--rest {text} does not look like standing still ({why}); the calibration assumes it is"
            ));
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

/// Times stages for `--timings` and shows progress (an indicatif spinner,
/// a bar while strides are counted) on an interactive stderr; nothing is
/// drawn when stderr is not a terminal or with `--quiet`.
pub struct Watch {
    timings: bool,
    bar: ProgressBar,
    started: Option<(Stage, Instant)>,
}

/// True when progress may be drawn: stderr is a terminal and not `--quiet`.
pub fn interactive(quiet: bool) -> bool {
    !quiet && std::io::stderr().is_terminal()
}

impl Watch {
    pub fn new(timings: bool, quiet: bool) -> Self {
        let bar = if interactive(quiet) {
            let bar = ProgressBar::new_spinner();
            bar.set_style(
                ProgressStyle::with_template("{spinner} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            bar.set_message("reading the recording …");
            bar.enable_steady_tick(Duration::from_millis(100));
            bar
        } else {
            ProgressBar::hidden()
        };
        Watch {
            timings,
            bar,
            started: None,
        }
    }
}

impl Watch {
    /// The progress line, for printing above it ([`warn_above`]).
    pub fn bar(&self) -> &ProgressBar {
        &self.bar
    }
}

/// Prints `siana: warning: {text}` on stderr above the progress line
/// `bar` (hidden or not), so a drawn spinner does not overwrite it or
/// break it in two.
pub fn warn_above(bar: &ProgressBar, text: &str) {
    bar.suspend(|| eprintln!("siana: warning: {text}"));
}

impl Drop for Watch {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

impl Observer for Watch {
    fn stage_started(&mut self, stage: Stage) {
        self.bar.set_message(format!("{} …", stage.name()));
        self.started = Some((stage, Instant::now()));
    }
    fn stage_finished(&mut self, stage: Stage) {
        if let Some((s, t)) = self.started.take() {
            if s == stage && self.timings {
                // Above the bar when one is drawn; plain stderr otherwise.
                self.bar.suspend(|| {
                    eprintln!("timing {} {:.6}", stage.name(), t.elapsed().as_secs_f64())
                });
            }
        }
    }
    fn progress(&mut self, stage: Stage, done: usize, total: usize) {
        if self.bar.is_hidden() {
            return;
        }
        if self.bar.length() != Some(total as u64) {
            self.bar.set_style(
                ProgressStyle::with_template("{spinner} {msg} [{bar:30}] {pos}/{len}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            self.bar.set_length(total as u64);
            self.bar.set_message(stage.name());
        }
        self.bar.set_position(done as u64);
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

/// `--leg-length M`, or `--height M` × 0.53 ([`siana_cli::body`]).
pub fn leg_length_m(
    args: &crate::cli::AnalyzeArgs,
) -> Result<Option<f64>, crate::error::UsageError> {
    siana_cli::body::leg_length_m(args.leg_length, args.height, "--leg-length", "--height")
}
