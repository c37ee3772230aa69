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

/// The passes before the last run over the stretches around the clipped
/// readings alone (`GyroClipping::stretches`, `eskf::driver::estimate_each_restoring`),
/// not the whole recording: against the whole-recording passes (written
/// out here with the public pieces), the same restored rates and strides.
#[test]
fn the_earlier_passes_over_the_clipped_stretches_give_the_whole_recording_passes() {
    use siana_core::calibration::series::calibrate_series;
    use siana_core::math::Vec3;
    use siana_core::stance::detect_stances;
    use siana_core::strides::eskf::driver::estimate_each_clipped;
    use siana_core::strides::inertial::inertial_series;
    use siana_core::strides::strapdown::{gyro_clipping, kalman_trajectory_each};
    // The last case with the previous prior of the excess
    // (`ExcessPrior::Bound`: no start at the prior's mean, no hold).
    use siana_core::strides::clipping::ExcessPrior;
    for (speed, range_dps, lookahead_s, prior) in [
        (4.0, 430.0, 20.0, ExcessPrior::Uniform),
        (4.0, 470.0, 2.0, ExcessPrior::Uniform),
        (4.0, 460.0, 1.0, ExcessPrior::Uniform),
        (4.5, 500.0, 1.0, ExcessPrior::Uniform),
        (4.0, 460.0, 1.0, ExcessPrior::Bound),
    ] {
        let series = run(speed, 3, range_dps);
        let settings = PipelineSettings::for_method(Method::CycleKalman);
        let TrajectoryMethod::Kalman(mut k) = settings.strides.trajectory else {
            panic!("the default trajectory is the Kalman filter")
        };
        k.smoother.lookahead_s = lookahead_s;
        k.clipping.prior = prior;
        let calibration =
            calibrate_series(&series, &settings.calibration, None).expect("calibrates");
        let fs = series.sample_rate_hz;
        let at = |t: f64| ((t * fs).round() as usize).min(series.len());
        let rest = at(calibration.rest_s.0)..at(calibration.rest_s.1);
        let inertial = inertial_series(&series, &calibration.calibration);
        let clipping = gyro_clipping(&series, &calibration.calibration, &k);
        let detection = detect_stances(&inertial, &k.stance).expect("stances");
        let n = inertial.len();
        let tail = (k.smoother.lookahead_s * fs) as usize;
        let stretches = clipping.stretches(&detection.stances, n, tail);
        // The whole-recording passes, the first from the prior's mean of
        // each excess (`start_restoration`).
        let mut whole = inertial.clone();
        let original = clipping.readings_of(&inertial.gyr_rad_s);
        clipping.start_restoration(&mut whole.gyr_rad_s);
        for _ in 1..k.clipping.passes {
            let mut smoothed = Vec::new();
            estimate_each_clipped(
                &whole,
                &detection,
                Some(&clipping),
                rest.clone(),
                &k,
                |i, s| {
                    if clipping.near_clipped(i) {
                        smoothed.push((i, s.orientation));
                    }
                },
            )
            .expect("filters");
            clipping.restore(&mut whole.gyr_rad_s, &original, &smoothed, 1.0 / fs);
        }
        let mut p_whole = vec![Vec3::ZERO; n];
        estimate_each_clipped(
            &whole,
            &detection,
            Some(&clipping),
            rest.clone(),
            &k,
            |i, s| p_whole[i] = s.position_m,
        )
        .expect("filters");
        // By stretches.
        let mut local = inertial.clone();
        let mut p_local = vec![Vec3::ZERO; n];
        kalman_trajectory_each(&mut local, &detection, &clipping, rest, &k, |i, s| {
            p_local[i] = s.position_m
        })
        .expect("filters");
        let rate = whole
            .gyr_rad_s
            .iter()
            .zip(&local.gyr_rad_s)
            .map(|(a, b)| (*a - *b).norm())
            .fold(0.0, f64::max);
        let raised = whole
            .gyr_rad_s
            .iter()
            .zip(&inertial.gyr_rad_s)
            .map(|(a, b)| (*a - *b).norm())
            .fold(0.0, f64::max);
        let mids: Vec<usize> = detection.stances.iter().map(|s| s.instant).collect();
        let stride = mids
            .windows(2)
            .map(|w| {
                let d = |p: &[Vec3]| p[w[1]] - p[w[0]];
                (d(&p_whole) - d(&p_local)).norm()
            })
            .fold(0.0, f64::max);
        eprintln!(
            "{speed} m/s, ±{range_dps} °/s, lookahead {lookahead_s} s: {} clipped readings, {} stretches ({} of {n} samples); restored by up to {raised:.3} rad/s, rates differ by {rate:.2e} rad/s, stride vectors by {stride:.2e} m",
            clipping.readings,
            stretches.len(),
            stretches.iter().map(|r| r.len()).sum::<usize>()
        );
        assert!(
            clipping.readings > 0 && raised > 0.5,
            "the run must clip and be restored"
        );
        if lookahead_s < 20.0 {
            // Sparse clipping and a short lookahead: separate stretches,
            // each started from a filter that has passed the restored
            // stretches before it (the whole-recording pass had not).
            assert!(stretches.len() >= 2, "{} stretches", stretches.len());
        }
        // One stretch from the start is the whole-recording pass, bit for
        // bit; separate ones differ only through the earlier restorations'
        // effect on the state at a stretch's start, pinned by the stance
        // there. Measured with the excess's prior uniform in its bound (the
        // default, `ExcessPrior::Uniform`): the rates within 1.6 % of the
        // largest restoration, the stride vectors within 0.22 mm (4 m/s,
        // ±460 °/s, 1 s lag; 0.016 mm and 0.5 % with the previous prior,
        // `ExcessPrior::Bound`, whose first pass started from the readings;
        // not the hold at b_j: without it the same 0.22 mm). Bounds: 2 % of
        // the restoration, and 0.5 mm, a fifth of the fixed lag's own
        // departure from the whole-recording smoother with the clipping
        // model (2.5 mm at 20 s, `SmootherSettings`) and 0.02 % of these
        // 3.2 m strides.
        assert!(
            rate <= 0.02 * raised,
            "rates differ by {rate} of {raised} rad/s"
        );
        assert!(stride <= 5e-4, "stride vectors differ by {stride} m");
    }
}
