//! `siana calibrate`: Phase I alone, saved for reuse.

use std::time::Instant;

use siana_core::pipeline::calibrate_series;

use super::{calibration_settings, rest_arg, write_output};
use crate::cli::CalibrateArgs;
use crate::error::UsageError;
use crate::input;
pub use siana_cli::calibration_file::load;
use siana_cli::calibration_file::render;

pub fn run(args: &CalibrateArgs) -> anyhow::Result<()> {
    let frame = args.frame.input_frame()?;
    if frame.foot == input::Foot::Auto {
        return Err(UsageError(
            "calibrate does not take --foot auto (a rest has no stances to tell the foot by): give --foot left or right".into(),
        )
        .into());
    }
    let recording = input::load_recording(&args.input, &frame, &args.frame.csv()?)?;
    for w in &recording.warnings {
        eprintln!("siana: warning: {w}");
    }
    let series = recording.series;
    // No progress line here: plain stderr.
    let rest = rest_arg(&args.calibration, &series, &|text| {
        eprintln!("siana: warning: {text}")
    })?;
    let t = Instant::now();
    let result = calibrate_series(&series, &calibration_settings(&args.calibration), rest)
        .map_err(|e| UsageError(format!("{}: {e}", args.input.display())))?;
    if args.timings {
        eprintln!("timing calibration {:.6}", t.elapsed().as_secs_f64());
    }
    // Saved in the sensor's own axes (a left foot was analysed mirrored).
    let mut result = result;
    if recording.foot == input::Foot::Left {
        result.calibration = input::foot::mirror_calibration(&result.calibration);
    }
    let bytes = render(
        &args.input.display().to_string(),
        series.sample_rate_hz,
        result,
    );
    write_output(&args.out, &bytes, &[args.input.as_path()])?;
    let r = &result.report;
    if result.rest_source == siana_core::pipeline::RestSource::Gait {
        println!(
            "no still period in the recording: calibrated from the gait itself (gravity from the strides between mid-stances, the gyro offset from the zero net tilt between them; K_ω left at the identity)"
        );
    }
    let from = match result.rest_source {
        siana_core::pipeline::RestSource::Gait => "every stance, the first at",
        _ => "rest",
    };
    println!(
        "calibrated from {from} {:.2}–{:.2} s: accelerometer loss {:.3e} → {:.3e} ({} iterations), gyroscope loss {:.3e} → {:.3e} ({} iterations); saved {}",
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
