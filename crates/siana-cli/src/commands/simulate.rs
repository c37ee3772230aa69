//! `siana simulate`: a recording with exact truth from the physical model
//! (siana-lab's simulator), in any preset.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use anyhow::Context;
use siana_core::sensor::SensorFrameSettings;
use siana_lab::sim::{
    simulate, simulate_poses, write_csv, write_truth_json, LandingStyle, PoseRecordingSettings,
    SensorErrors, SimulationSettings, StrapWobble, Turn,
};

use crate::cli::SimulateArgs;
use crate::error::UsageError;

/// The truth trajectory's rate: the sample rate decimated by the whole
/// factor that brings it closest to 100 Hz (the simulator needs a divisor).
pub fn trajectory_rate_hz(sample_rate_hz: f64) -> f64 {
    let factor = (sample_rate_hz / 100.0).round().max(1.0);
    sample_rate_hz / factor
}

/// Parses `--turn FIRST:STRIDES:DEG`.
fn parse_turn(text: &str) -> Result<Turn, UsageError> {
    let bad = || {
        UsageError(format!("invalid value '{text}' for --turn: expected FIRST_STRIDE:STRIDES:DEGREES, e.g. 10:4:90"))
    };
    let parts: Vec<&str> = text.split(':').map(str::trim).collect();
    let [first, strides, angle] = parts.as_slice() else {
        return Err(bad());
    };
    Ok(Turn {
        first_stride: first.parse().map_err(|_| bad())?,
        strides: strides.parse().map_err(|_| bad())?,
        angle_deg: angle.parse().map_err(|_| bad())?,
    })
}

/// `PREFIX.csv` and `PREFIX.truth.json`.
pub fn output_paths(prefix: &Path) -> (PathBuf, PathBuf) {
    let name = prefix
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    (
        prefix.with_file_name(format!("{name}.csv")),
        prefix.with_file_name(format!("{name}.truth.json")),
    )
}

/// Simulates and writes both files; returns their paths.
pub fn write(
    prefix: &Path,
    settings: &SimulationSettings,
    frame: &SensorFrameSettings,
) -> anyhow::Result<(PathBuf, PathBuf)> {
    let rec = simulate(settings).map_err(|e| UsageError(e.to_string()))?;
    let (csv, truth) = output_paths(prefix);
    if let Some(dir) = csv.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let f = File::create(&csv).with_context(|| format!("cannot write {}", csv.display()))?;
    write_csv(BufWriter::new(f), &rec.series, frame)
        .with_context(|| format!("cannot write {}", csv.display()))?;
    let f = File::create(&truth).with_context(|| format!("cannot write {}", truth.display()))?;
    write_truth_json(BufWriter::new(f), &rec.truth)
        .with_context(|| format!("cannot write {}", truth.display()))?;
    Ok((csv, truth))
}

pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let mut frame = args.preset.frame();
    if let Some(rate) = args.rate {
        frame.sample_rate_hz = rate;
    }
    let mut settings = SimulationSettings {
        speed_m_s: args.speed,
        strides: args.strides,
        seed: args.seed,
        sample_rate_hz: frame.sample_rate_hz,
        trajectory_rate_hz: trajectory_rate_hz(frame.sample_rate_hz),
        mass_kg: args.mass,
        step_fraction: args.step_fraction,
        grade: args.grade / 100.0,
        turns: args
            .turn
            .iter()
            .map(|t| parse_turn(t))
            .collect::<Result<_, _>>()?,
        ..SimulationSettings::default()
    };
    if let Some(pitch) = args.mount_pitch {
        settings.mounting.pitch_deg = pitch;
    }
    if args.ideal {
        settings.errors = SensorErrors::NONE;
    }
    if args.no_impacts {
        settings.impact_scale = 0.0;
    }
    settings.landing = args.landing.map(|l| match l {
        crate::cli::LandingArg::Heel => LandingStyle::Heel,
        crate::cli::LandingArg::MidFoot => LandingStyle::MidFoot,
        crate::cli::LandingArg::ForeFoot => LandingStyle::ForeFoot,
    });
    if let Some(h) = args.sensor_height {
        settings.foot.sensor_m.0[2] = h;
    }
    settings.vibration_frequency_scale = args.vibration_scale;
    settings.anti_alias_fraction = args.anti_alias;
    if let Some(text) = &args.strap {
        let parsed = text.split_once(':').and_then(|(mm, hz)| {
            Some((
                mm.trim().parse::<f64>().ok()?,
                hz.trim().parse::<f64>().ok()?,
            ))
        });
        let Some((mm, hz)) = parsed else {
            return Err(UsageError(format!(
                "invalid value '{text}' for --strap: give MM:HZ, e.g. 2:30 (a 2 mm wobble at 30 Hz)"
            ))
            .into());
        };
        settings.strap = Some(StrapWobble {
            amplitude_m: mm / 1000.0,
            frequency_hz: hz,
        });
    }
    if args.no_rest {
        settings.no_rest();
    }
    if let Some(dps) = args.gyro_range {
        // The simulator's own bound (0.1 rad/s) in the flag's unit, and a
        // floor that leaves a standing foot's noise unclipped.
        if !(dps.is_finite() && dps >= 10.0) {
            return Err(UsageError(format!(
                "invalid value '{dps}' for --gyro-range: expected a full scale of at least 10 °/s (e.g. 250, 500, 2000)"
            ))
            .into());
        }
        settings.errors.gyroscope.range = dps.to_radians();
    }
    if let Some(n) = args.poses {
        return write_poses(&args.out, &settings, n, &frame, args.preset.name());
    }
    let (csv, truth) = write(&args.out, &settings, &frame)?;
    println!(
        "simulated {} strides at {} m/s ({} Hz, preset {}): {} and {}",
        args.strides,
        args.speed,
        frame.sample_rate_hz,
        args.preset.name(),
        csv.display(),
        truth.display()
    );
    Ok(())
}

/// `siana simulate --poses N`: the pose recording as PREFIX.csv and its
/// truth as PREFIX.poses.json.
fn write_poses(
    prefix: &Path,
    settings: &SimulationSettings,
    poses: usize,
    frame: &SensorFrameSettings,
    preset: &str,
) -> anyhow::Result<()> {
    let (series, truth) = simulate_poses(settings, &PoseRecordingSettings::new(poses))
        .map_err(|e| UsageError(e.to_string()))?;
    let (csv, _) = output_paths(prefix);
    let name = prefix
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let truth_path = prefix.with_file_name(format!("{name}.poses.json"));
    if let Some(dir) = csv.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let f = File::create(&csv).with_context(|| format!("cannot write {}", csv.display()))?;
    write_csv(BufWriter::new(f), &series, frame)
        .with_context(|| format!("cannot write {}", csv.display()))?;
    let mut text = serde_json::to_vec_pretty(&truth)?;
    text.push(b'\n');
    std::fs::write(&truth_path, text)
        .with_context(|| format!("cannot write {}", truth_path.display()))?;
    println!(
        "simulated {poses} static poses ({} Hz, preset {preset}): {} and {}",
        frame.sample_rate_hz,
        csv.display(),
        truth_path.display()
    );
    Ok(())
}
