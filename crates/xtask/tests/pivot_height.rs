//! The stance pivot height of the Kalman stance update
//! (`KalmanSettings::pivot_height_m`) against its measurement with VICON
//! (`xtask::pivot`, module doc): the IMU's forward velocity at the update
//! samples over the forward pivot rate, the track moved to the
//! accelerometer. The default was measured on 2017-11-22 alone (walking);
//! the other days are printed, not judged here (their strides judge the
//! choice: docs/accuracy.md, "What was chosen on what data"). Skips
//! visibly without the shared recordings.
//!
//! Bound: 0.5 cm, the standard error of the day's estimate (its 15 trials
//! read 6.1–12.7 cm, SD 1.6 cm, /√15 ≈ 0.4 cm).

use std::collections::BTreeMap;
use std::path::Path;

use siana_core::pipeline::{Method, PipelineSettings};
use siana_core::sensor::{ImuSeries, SensorFrameSettings};
use siana_core::strides::eskf::KalmanSettings;
use siana_lab::data::{data_dir_or_skip, pyshoe_reference, pyshoe_trials};
use xtask::pivot::{pin_height, PinHeight};

fn columns(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .enumerate()
        .skip(1)
        .map(|(n, line)| {
            line.split(',')
                .map(|f| {
                    f.trim()
                        .parse()
                        .unwrap_or_else(|e| panic!("{}:{}: {e}", path.display(), n + 1))
                })
                .collect()
        })
        .collect()
}

fn series(path: &Path) -> ImuSeries {
    let rows = columns(path);
    let acc: Vec<[f64; 3]> = rows.iter().map(|v| [v[1], v[2], v[3]]).collect();
    let gyr: Vec<[f64; 3]> = rows.iter().map(|v| [v[4], v[5], v[6]]).collect();
    SensorFrameSettings::PYSHOE.to_local(&acc, &gyr).unwrap()
}

#[test]
fn the_default_pivot_height_is_the_one_vicon_measures_on_2017_11_22() {
    let Some(dir) = data_dir_or_skip("pivot height from VICON") else {
        return;
    };
    let settings = PipelineSettings::for_method(Method::CycleKalman);
    let mut days: BTreeMap<String, PinHeight> = BTreeMap::new();
    for trial in pyshoe_trials(&dir) {
        if pyshoe_reference(&trial).is_none() {
            continue;
        }
        let track: Vec<[f64; 3]> = columns(&trial.with_extension("vicon.csv"))
            .iter()
            .map(|v| [v[1], v[2], v[3]])
            .collect();
        let name = trial.file_stem().unwrap().to_string_lossy().to_string();
        let Some(h) = pin_height(&series(&trial), &track, &settings) else {
            eprintln!("{name}: no lever-arm fit");
            continue;
        };
        eprintln!(
            "{name}: {:.1} cm over {} update samples",
            100.0 * h.height_m().unwrap_or(f64::NAN),
            h.samples
        );
        let day = days.entry(name[..10].to_string()).or_default();
        *day = *day + h;
    }
    for (day, h) in &days {
        eprintln!(
            "{day}: {:.2} cm over {} update samples",
            100.0 * h.height_m().unwrap_or(f64::NAN),
            h.samples
        );
    }
    let measured = days
        .get("2017-11-22")
        .and_then(|h| h.height_m())
        .expect("2017-11-22 has update samples");
    let default = KalmanSettings::default().pivot_height_m;
    assert!(
        (measured - default).abs() <= 0.005,
        "2017-11-22 measures {measured:.4} m, the default is {default} m"
    );
}
