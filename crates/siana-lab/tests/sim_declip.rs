//! Restoring clipped gyroscope peaks, against the simulator: the same run
//! (same seed, so the same motion and noise) recorded by a ±2000 °/s and a
//! ±450 °/s gyroscope differ only where the smaller one clipped. What
//! matters is the trajectory: with the clipping restored (by physics, the
//! default: `strides::clipping`), the strides of the clipping sensor must
//! come out as the unclipped sensor's do. The shape restoration
//! (`strides::declip`, off by default) is checked on the rates.

use siana_core::pipeline::{analyze, Analysis, Method, PipelineSettings, TrajectoryMethod};
use siana_core::sensor::ImuSeries;
use siana_core::strides::declip::{declip_gyro, DeclipSettings};
use siana_lab::sim::{simulate, SimulationSettings};

fn run(speed_m_s: f64, seed: u64, range_dps: f64) -> ImuSeries {
    let mut settings = SimulationSettings {
        speed_m_s,
        strides: 30,
        seed,
        ..SimulationSettings::default()
    };
    settings.errors.gyroscope.range = range_dps.to_radians();
    simulate(&settings).expect("simulates").series
}

fn strides(series: &ImuSeries, restore: bool) -> Analysis {
    let mut settings = PipelineSettings::for_method(Method::CycleKalman);
    if let TrajectoryMethod::Kalman(k) = &mut settings.strides.trajectory {
        k.declip.enabled = false;
        k.clipping.enabled = restore;
    }
    analyze(series, &settings, None, None, &mut ()).expect("analyses")
}

fn mean_length(a: &Analysis) -> f64 {
    let l: Vec<f64> = a.strides.iter().map(|s| s.stride_length_m).collect();
    l.iter().sum::<f64>() / l.len() as f64
}

#[test]
fn a_clipping_gyroscope_gives_the_unclipped_stride_length_once_restored() {
    // 5 m/s pitches at up to 9.8 rad/s in swing: ±450 °/s (7.85 rad/s)
    // clips every swing peak.
    for seed in [1, 2] {
        let full = run(5.0, seed, 2000.0);
        let clipped = run(5.0, seed, 450.0);
        assert!(
            declip_gyro(&full, &DeclipSettings::default()).is_none(),
            "seed {seed}: unclipped left alone"
        );
        let reference = mean_length(&strides(&full, true));
        let as_clipped = mean_length(&strides(&clipped, false)) - reference;
        let restored = mean_length(&strides(&clipped, true)) - reference;
        eprintln!("seed {seed}: mean stride {reference:.4} m; clipped {as_clipped:+.4} m, restored {restored:+.4} m");
        // Clipping moves the mean stride by ≈ 1 cm; restored, it must come
        // back to within a third of that and of 0.5 cm (the run-to-run
        // spread of a 30-stride mean on the simulator is ≈ 0.1 cm).
        assert!(
            as_clipped.abs() > 0.005,
            "seed {seed}: clipping moved the mean by only {as_clipped:.4} m"
        );
        assert!(
            restored.abs() < as_clipped.abs() / 3.0 && restored.abs() < 0.005,
            "seed {seed}: clipped {as_clipped:+.4} m, restored {restored:+.4} m"
        );
    }
}

#[test]
fn restoring_brings_back_rotation_and_never_touches_an_unclipped_recording() {
    // Σ|ω_clipped − ω_full|: the rotation the clipping removed. About
    // 40 % comes back on this motion: the 1-sample impact spikes cannot,
    // and a parabola through a peak's shoulders is only its top's shape.
    let distance = |a: &ImuSeries, b: &ImuSeries| -> f64 {
        a.gyr_rad_s
            .iter()
            .zip(&b.gyr_rad_s)
            .map(|(x, y)| (*x - *y).0.iter().map(|v| v.abs()).sum::<f64>())
            .sum()
    };
    for speed in [4.0, 5.0] {
        let full = run(speed, 5, 2000.0);
        let clipped = run(speed, 5, 450.0);
        let lost = distance(&full, &clipped);
        let (restored, n) =
            declip_gyro(&clipped, &DeclipSettings::default()).expect("finds the clipping");
        let left = distance(&full, &restored);
        eprintln!("{speed} m/s: lost {lost:.1}, left {left:.1} rad/s·samples ({n} samples raised)");
        assert!(
            n > 0 && left < 0.8 * lost,
            "{speed} m/s: {lost:.1} → {left:.1} ({n} samples)"
        );
        assert!(
            declip_gyro(&full, &DeclipSettings::default()).is_none(),
            "{speed} m/s"
        );
    }
}
