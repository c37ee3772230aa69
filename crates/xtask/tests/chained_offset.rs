//! The accelerometer offset the strides chained from the rest measure
//! (`calibration::gait_offset_closure`, issue 18) is not made up by how
//! the recording was taken: every PyShoe gait trial with a reference, its
//! gyroscope clipped at ±5.2, ±7 and ±8.7 rad/s (the accuracy report's
//! clipping levels: a ±300, ±400 or ±500 °/s part) or at half its rate
//! (`xtask::rate::half_rate`, the report's decimation diagnostic), must not
//! have an offset used where the trial as recorded has none: neither
//! changes the accelerometer. (The converse is not asserted: a clipped
//! chain is less certain, `gait_offset_closure` module docs, and refusing
//! an offset leaves the rest's calibration.) Session 18's standard error
//! (the odd and even strides' split) failed this on 2017-11-27-11-12-18
//! (±8.7 and ±7), -11-23-18 (±8.7) and -11-25-12 (±8.7 and at half rate).
//! Skips visibly without the shared recordings.

use siana_cli::input;
use siana_core::pipeline::{analyze, Method, PipelineSettings};
use siana_core::sensor::{ImuSeries, SensorFrameSettings};
use siana_lab::data::{data_dir_or_skip, pyshoe_reference, pyshoe_trials};
use xtask::rate::half_rate;

/// Whether the analysis used an accelerometer offset measured from the gait.
fn offset_used(series: &ImuSeries) -> bool {
    let settings = PipelineSettings::for_method(Method::CycleKalman);
    analyze(series, &settings, None, None, &mut ())
        .expect("analyses")
        .calibration
        .calibration
        .acc_offset_m_s2
        .is_some()
}

#[test]
fn clipping_or_decimating_a_recording_makes_no_accelerometer_offset() {
    let Some(dir) = data_dir_or_skip("chained accelerometer offset") else {
        return;
    };
    let mut failures = Vec::new();
    let mut trials = 0;
    for trial in pyshoe_trials(&dir) {
        if pyshoe_reference(&trial).is_none() {
            continue;
        }
        trials += 1;
        let series = input::load(&trial, &SensorFrameSettings::PYSHOE).expect("loads");
        if offset_used(&series) {
            continue;
        }
        let mut copies: Vec<(String, ImuSeries)> = [5.2, 7.0, 8.7]
            .iter()
            .map(|&level: &f64| {
                let mut s = series.clone();
                for w in &mut s.gyr_rad_s {
                    w.0 = w.0.map(|v| v.clamp(-level, level));
                }
                (format!("gyro clipped at ±{level} rad/s"), s)
            })
            .collect();
        copies.push((
            "at half rate".into(),
            half_rate(&series).expect("decimates"),
        ));
        for (what, copy) in copies {
            if offset_used(&copy) {
                failures.push(format!("{}: {what}", trial.display()));
            }
        }
    }
    assert_eq!(trials, 31, "the PyShoe gait trials with a reference");
    assert!(
        failures.is_empty(),
        "an offset used where the trial as recorded has none:\n{}",
        failures.join("\n")
    );
}
