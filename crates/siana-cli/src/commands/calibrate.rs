//! `siana calibrate`: Phase I alone, saved for reuse.

use std::time::Instant;

use siana_core::pipeline::calibrate_series;

use super::{calibration_settings, rest_arg, write_output};
use crate::cli::CalibrateArgs;
use crate::error::UsageError;
use crate::input;
use siana_cli::calibration_file::{render, render_poses};
use siana_core::calibration::multipose::{calibrate_poses, ModelKind, MultiposeSettings};
use siana_core::sensor::ImuSeries;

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
    if args.poses {
        return run_poses(args, &series, recording.foot);
    }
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
            "no still period in the recording: calibrated from the gait itself (gravity from the strides between mid-stances, the gyro offset from their velocity closure; K_ω left at the identity)"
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

/// `siana calibrate --poses`: the multi-pose calibration, saved in the
/// sensor's own axes.
fn run_poses(args: &CalibrateArgs, series: &ImuSeries, foot: input::Foot) -> anyhow::Result<()> {
    let t = Instant::now();
    let mut fit = calibrate_poses(series, &MultiposeSettings::default())
        .map_err(|e| UsageError(format!("{}: {e}", args.input.display())))?;
    if args.timings {
        eprintln!("timing calibration {:.6}", t.elapsed().as_secs_f64());
    }
    // A left foot's series was mirrored on reading: saved unmirrored.
    let model = input::foot::model_for(&fit.model, foot);
    if foot == input::Foot::Left {
        if let Some(g) = &mut fit.gyro {
            g.k_omega = input::foot::mirror_gyro_matrix(&g.k_omega);
        }
    }
    let bytes = render_poses(
        &args.input.display().to_string(),
        series.sample_rate_hz,
        model,
        &fit,
    );
    write_output(&args.out, &bytes, &[args.input.as_path()])?;
    let a = &model.accelerometer;
    let what = match fit.kind {
        ModelKind::Full => "offset, scale and misalignment",
        ModelKind::ScaleOffset => {
            "offset and scale (the poses do not determine the misalignment, e.g. the six axis-aligned poses: left at zero)"
        }
    };
    println!(
        "calibrated from {} static poses ({} distinct orientations): accelerometer {what}; |a| − 1 g RMS {:.1} → {:.2} mG ({} iterations, every parameter known to ±{:.2} %); saved {}",
        fit.poses.len(),
        fit.distinct_orientations,
        fit.rms_before_mg,
        fit.rms_after_mg,
        fit.iterations,
        fit.worst_parameter_error * 100.0,
        args.out.display()
    );
    let g = siana_core::sensor::STANDARD_GRAVITY_M_S2;
    println!(
        "accelerometer scale {:.4} {:.4} {:.4}, misalignment {:.2} {:.2} {:.2} °, offset {:.1} {:.1} {:.1} mG; gyro offset {:.3} {:.3} {:.3} °/s",
        a.scale.x(),
        a.scale.y(),
        a.scale.z(),
        a.misalignment_rad.x().to_degrees(),
        a.misalignment_rad.y().to_degrees(),
        a.misalignment_rad.z().to_degrees(),
        a.offset_m_s2.x() / g * 1000.0,
        a.offset_m_s2.y() / g * 1000.0,
        a.offset_m_s2.z() / g * 1000.0,
        model.gyro_bias_rad_s.x().to_degrees(),
        model.gyro_bias_rad_s.y().to_degrees(),
        model.gyro_bias_rad_s.z().to_degrees(),
    );
    match fit.gyro {
        Some(g) => {
            let k = &g.k_omega.0;
            println!(
                "gyro K_ω from the {} turns between the poses (gravity residual RMS {:.4} → {:.5} rad, {} iterations): [{:.4} {:.4} {:.4}; {:.4} {:.4} {:.4}; {:.4} {:.4} {:.4}]; its scale {:.4} {:.4} {:.4} is applied, its misalignment is saved, not applied (docs/input.md)",
                fit.poses.len() - 1,
                g.rms_before_rad,
                g.rms_after_rad,
                g.iterations,
                k[0][0], k[0][1], k[0][2], k[1][0], k[1][1], k[1][2], k[2][0], k[2][1], k[2][2],
                model.gyro_scale.x(),
                model.gyro_scale.y(),
                model.gyro_scale.z(),
            );
        }
        None => println!(
            "gyro scale left at 1: the turns between the poses do not determine K_ω (at least 5 turns about different axes)"
        ),
    }
    Ok(())
}
