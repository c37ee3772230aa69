//! Stride length of the Kalman trajectory against VICON on every PyShoe
//! trial with a reference (one IMU on top of the right shoe, 200 Hz,
//! walking and jogging), and against motion capture on gaitmap's walk (IMU
//! on the lateral side of the shoe, 204.8 Hz); see `shared/data/README.md`.
//! Also: the fixed-lag smoother reads the same strides as the
//! whole-recording one on these recordings. Skips visibly when the data
//! directory is absent.
//!
//! Strides are matched as `siana evaluate` does: a reference stride's swing
//! anchor `(still_end_s + next_still_start_s) / 2` must lie in exactly one
//! detected stride `[start_s, end_s)` that holds no other anchor.

use std::path::{Path, PathBuf};

mod common;

use siana_core::metrics::StrideMetrics;
use siana_core::pipeline::{analyze, Method, PipelineSettings, TrajectoryMethod};
use siana_core::sensor::{ImuSeries, SensorFrameSettings};
use siana_core::strides::eskf::SmootherSettings;

/// The PyShoe trials with a reference, sorted.
fn referenced_trials(dir: &Path) -> Vec<PathBuf> {
    let mut trials: Vec<PathBuf> = std::fs::read_dir(dir.join("pyshoe-vicon"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(".reference.csv"))
        .collect();
    trials.sort();
    trials
}

/// Absolute stride-length errors `(walking, jogging)` of all matched strides.
/// A trial is jogging when its median reference stride time is under 0.9 s.
fn stride_length_errors(dir: &Path, settings: &PipelineSettings) -> (Vec<f64>, Vec<f64>) {
    let trials = referenced_trials(dir);
    assert!(trials.len() >= 30, "expected the 31 referenced trials");
    let (mut walk, mut jog) = (Vec::new(), Vec::new());
    for reference in trials {
        let recording = PathBuf::from(reference.to_string_lossy().replace(".reference", ""));
        let series = common::read_pyshoe(&recording);
        let analysis = analyze(&series, settings, None, None, &mut ()).unwrap();
        let refs = common::rows(&reference);
        let mut times: Vec<f64> = refs.iter().map(|r| r[1] - r[0]).collect();
        times.sort_by(f64::total_cmp);
        let out = if times[times.len() / 2] < 0.9 {
            &mut jog
        } else {
            &mut walk
        };
        let anchors: Vec<f64> = refs.iter().map(|r| 0.5 * (r[2] + r[3])).collect();
        for s in &analysis.strides {
            let inside: Vec<usize> = (0..refs.len())
                .filter(|&j| s.start_s <= anchors[j] && anchors[j] < s.end_s)
                .collect();
            if let [j] = inside[..] {
                out.push((s.stride_length_m - refs[j][4]).abs());
            }
        }
    }
    (walk, jog)
}

/// Bound on the median |error| of each group, m. Measured: 2.5 cm walking
/// (346 strides), 2.4 cm jogging (269). The reference is good to about a
/// centimetre (VICON still-period centres, 10 Hz low-passed, a marker body
/// ≈ 5 cm from the IMU), so 4 cm is the measurement plus margin for
/// float and platform differences, and fails on any return of the errors
/// this method removed: the previous `gyro-zupt` had 10.4 cm, gaitmap's
/// RtsKalman 5.6 cm, and the filter without zero-velocity updates metres.
const MEDIAN_BOUND_M: f64 = 0.04;

#[test]
fn stride_length_median_error_is_a_few_centimetres_walking_and_jogging() {
    let Some(dir) = common::data_dir("trajectory_pyshoe", &["pyshoe-vicon"]) else {
        return;
    };
    let settings = PipelineSettings::for_method(Method::CycleKalman);
    let (walk, jog) = stride_length_errors(&dir, &settings);
    assert!(
        walk.len() > 300 && jog.len() > 200,
        "{} {}",
        walk.len(),
        jog.len()
    );
    let (mw, mj) = (common::median(walk), common::median(jog));
    eprintln!("median |stride length error|: walking {mw:.4} m, jogging {mj:.4} m");
    assert!(mw < MEDIAN_BOUND_M, "walking median {mw}");
    assert!(mj < MEDIAN_BOUND_M, "jogging median {mj}");
}

#[test]
fn without_zero_velocity_updates_the_bound_fails() {
    let Some(dir) = common::data_dir("trajectory_pyshoe", &["pyshoe-vicon"]) else {
        return;
    };
    let mut settings = PipelineSettings::for_method(Method::CycleKalman);
    let TrajectoryMethod::Kalman(k) = &mut settings.strides.trajectory else {
        panic!("gyro-zupt uses the Kalman trajectory");
    };
    k.stance.still_gyro_rad_s = 1e-9;
    k.stance.stance_gyro_rad_s = 1e-9;
    let (walk, jog) = stride_length_errors(&dir, &settings);
    let (mw, mj) = (common::median(walk), common::median(jog));
    eprintln!("without updates: walking {mw:.3} m, jogging {mj:.3} m");
    assert!(mw > MEDIAN_BOUND_M && mj > MEDIAN_BOUND_M);
}

#[test]
fn gaitmap_walk_stride_length_rmse_beats_gaitmaps_own_pipeline() {
    let Some(dir) = common::data_dir("trajectory_pyshoe", &["pyshoe-vicon"]) else {
        return;
    };
    let walk = dir.join("gaitmap-walk");
    let series = common::read_series(&walk.join("right_foot.csv"), &SensorFrameSettings::GAITMAP);
    let settings = PipelineSettings::for_method(Method::CycleKalman);
    let analysis = analyze(&series, &settings, None, None, &mut ()).unwrap();
    // Reference: stride_start_s, stride_end_s, initial_contact_s,
    // toe_off_s, stride_length_m; swing anchor between toe-off and contact.
    let refs = common::rows(&walk.join("right_foot.reference.csv"));
    let anchors: Vec<f64> = refs.iter().map(|r| 0.5 * (r[2] + r[3])).collect();
    let mut sq = Vec::new();
    for s in &analysis.strides {
        let inside: Vec<usize> = (0..refs.len())
            .filter(|&j| s.start_s <= anchors[j] && anchors[j] < s.end_s)
            .collect();
        if let [j] = inside[..] {
            sq.push((s.stride_length_m - refs[j][4]).powi(2));
        }
    }
    assert!(sq.len() >= 25, "{} matched strides", sq.len());
    let rmse = (sq.iter().sum::<f64>() / sq.len() as f64).sqrt();
    eprintln!(
        "gaitmap-walk right foot: {} strides, RMSE {rmse:.4} m",
        sq.len()
    );
    // Measured 2.6 cm (29 strides). gaitmap 2.6.0's own pipeline reaches
    // 4.7 cm on this recording (both feet, 35 strides; README); 4 cm is
    // our measurement plus margin, still under theirs.
    assert!(rmse < 0.04, "RMSE {rmse}");
}

/// The PyShoe trials (17–56 s) and gaitmap's walk (39 s).
fn all_recordings(dir: &Path) -> Vec<ImuSeries> {
    let mut out: Vec<ImuSeries> = referenced_trials(dir)
        .iter()
        .map(|r| {
            common::read_pyshoe(&PathBuf::from(
                r.to_string_lossy().replace(".reference", ""),
            ))
        })
        .collect();
    out.push(common::read_series(
        &dir.join("gaitmap-walk/right_foot.csv"),
        &SensorFrameSettings::GAITMAP,
    ));
    out
}

/// Largest per-stride change of (length m, vertical oscillation m, speed
/// m/s) from the whole-recording smoother to `smoother`, over all
/// recordings (the same strides must come out).
fn largest_change(recordings: &[ImuSeries], smoother: SmootherSettings) -> [f64; 3] {
    largest_change_with(recordings, smoother, false)
}

/// [`largest_change`], with the clipping model (`strides::clipping`) on
/// or off.
fn largest_change_with(
    recordings: &[ImuSeries],
    smoother: SmootherSettings,
    clipping: bool,
) -> [f64; 3] {
    let with = |smoother| {
        let mut s = PipelineSettings::for_method(Method::CycleKalman);
        let TrajectoryMethod::Kalman(k) = &mut s.strides.trajectory else {
            panic!("gyro-zupt uses the Kalman trajectory");
        };
        k.smoother = smoother;
        k.clipping.enabled = clipping;
        s
    };
    let (whole, windowed) = (with(SmootherSettings::WHOLE_RECORDING), with(smoother));
    let mut worst = [0.0_f64; 3];
    for series in recordings {
        let a = analyze(series, &whole, None, None, &mut ())
            .unwrap()
            .strides;
        let b = analyze(series, &windowed, None, None, &mut ())
            .unwrap()
            .strides;
        assert_eq!(a.len(), b.len());
        let metrics =
            |s: &StrideMetrics| [s.stride_length_m, s.vertical_oscillation_m, s.speed_m_s];
        for (x, y) in a.iter().zip(&b) {
            assert_eq!((x.start_s, x.end_s), (y.start_s, y.end_s));
            for ((w, mx), my) in worst.iter_mut().zip(metrics(x)).zip(metrics(y)) {
                *w = w.max((mx - my).abs());
            }
        }
    }
    worst
}

/// The criterion for "the same result": no stride's length or vertical
/// oscillation moves by more than 0.5 mm, nor its speed by 0.5 mm/s. That
/// is 1/50 of the method's median stride-length error here (2.5 cm) and
/// 1/20 of the reference's own accuracy (≈ 1 cm).
const SAME_M: f64 = 5e-4;

#[test]
fn the_fixed_lag_smoother_reads_the_whole_recording_strides() {
    let Some(dir) = common::data_dir("trajectory_pyshoe", &["pyshoe-vicon"]) else {
        return;
    };
    let recordings = all_recordings(&dir);
    // Measured with the default 20 s lag over the 616 strides, the
    // clipping model off (the next test has it on): 0.13 mm, 0.02 mm,
    // 0.11 mm/s (a stride more than 20 s before a trial's end misses only
    // what the rest of the trial tells about its heading).
    let worst = largest_change(&recordings, SmootherSettings::default());
    eprintln!("20 s lag vs whole recording: largest change {worst:?}");
    assert!(worst.iter().all(|&w| w < SAME_M), "{worst:?}");
    // Not a test that cannot fail: a 2 s lag (about two strides) drops
    // information the later stances carry (measured: 2.8 cm on a stride).
    let short = largest_change(&recordings, SmootherSettings { lookahead_s: 2.0 });
    eprintln!("2 s lag: largest change {short:?}");
    assert!(short[0] > 10.0 * SAME_M, "{short:?}");
}

/// With the clipping model (the default: the PyShoe gyroscope clips at
/// ≈ 9.2 rad/s in most jogging strides), each clipped reading adds attitude
/// noise along its axis, yaw included: the heading is then less certain
/// after every clipped swing, and later stances, through the swing's
/// horizontal accelerations, tell more about it, from further away. The
/// 20 s lag then differs from the whole-recording smoother by 2.5 mm on a
/// stride (measured at this commit, against 0.13 mm without the model):
/// still 1/10 of the method's median stride-length error, but above the
/// 0.5 mm of "the same result". The bound is that measurement with a
/// factor 2 (a change of the model that moves information further shows).
#[test]
fn with_clipping_the_fixed_lag_smoother_stays_within_millimetres() {
    let Some(dir) = common::data_dir("trajectory_pyshoe", &["pyshoe-vicon"]) else {
        return;
    };
    let recordings = all_recordings(&dir);
    let worst = largest_change_with(&recordings, SmootherSettings::default(), true);
    eprintln!("clipping model, 20 s lag vs whole recording: largest change {worst:?}");
    assert!(worst.iter().all(|&w| w < 10.0 * SAME_M), "{worst:?}");
}
