//! `siana analyze` on every real trial in ../shared/data: no error, all 14
//! metrics present, strides found on every walking/jogging trial.
//! Skips visibly when the shared data is absent (a user's fresh clone).

use std::path::Path;

mod common;

use siana_lab::data::{data_dir_or_skip, pyshoe_reference, pyshoe_trials};

fn analyze(trial: &Path, preset: &str, name: &str) -> serde_json::Value {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("shared");
    std::fs::create_dir_all(&dir).unwrap();
    common::analyze_json(
        trial,
        &["--preset", preset],
        &dir.join(format!("{name}.json")),
    )
}

#[test]
fn every_pyshoe_trial_runs_and_walking_jogging_trials_have_strides() {
    let Some(dir) = data_dir_or_skip("pyshoe-vicon end-to-end") else {
        return;
    };
    let trials = pyshoe_trials(&dir);
    assert!(
        trials.len() >= 30,
        "expected the pyshoe trials, found {}",
        trials.len()
    );
    let mut table = Vec::new();
    for trial in &trials {
        let name = trial.file_stem().unwrap().to_string_lossy().into_owned();
        let v = analyze(trial, "pyshoe", &name);
        if let Some(reference) = pyshoe_reference(trial) {
            let n_ref = std::fs::read_to_string(reference).unwrap().lines().count() - 1;
            let n = common::check_all_metrics(&v, &name);
            assert!(
                n > 0,
                "{name}: a walking/jogging trial with {n_ref} reference strides gave none"
            );
            table.push(format!(
                "{name}: {n} strides found, {n_ref} in the reference"
            ));
        } else {
            table.push(format!(
                "{name}: no reference; {} strides",
                v["strides"].as_array().unwrap().len()
            ));
        }
    }
    eprintln!("{}", table.join("\n"));
}

/// Shortest swing a foot makes in gait, s: walking swings last ≈ 0.4 s and
/// running's ≈ 0.35–0.45 s even at sprint cadence (Novacheck 1998); under
/// 0.2 s an event pair is not a swing (e.g. a cycle anchored on a landing's
/// rebound reads its toe-off 0.04–0.15 s before that landing).
const MIN_SWING_S: f64 = 0.2;

#[test]
fn pyshoe_gait_strides_are_read_once_each_with_a_swing_a_foot_can_make() {
    let Some(dir) = data_dir_or_skip("pyshoe-vicon stride sanity") else {
        return;
    };
    let mut strides = 0;
    for trial in pyshoe_trials(&dir) {
        if pyshoe_reference(&trial).is_none() {
            continue;
        }
        let name = trial.file_stem().unwrap().to_string_lossy().into_owned();
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("shared-mid");
        std::fs::create_dir_all(&dir).unwrap();
        let v = common::analyze_json(
            &trial,
            &["--preset", "pyshoe", "--stride-boundary", "mid-stance"],
            &dir.join(format!("{name}.json")),
        );
        let list = v["strides"].as_array().unwrap();
        strides += list.len();
        let f = |s: &serde_json::Value, k: &str| s[k].as_f64();
        // Mid-stance to mid-stance strides follow each other: two that
        // overlap read one swing twice (and count it twice in the distance).
        for w in list.windows(2) {
            let (a, b) = (f(&w[0], "end_s").unwrap(), f(&w[1], "start_s").unwrap());
            assert!(b >= a - 1e-9, "{name}: strides overlap ({a} s > {b} s)");
        }
        for s in list {
            if let Some(swing) = f(s, "swing_time_s") {
                assert!(
                    swing >= MIN_SWING_S,
                    "{name}: a {swing:.3} s swing at {} s",
                    f(s, "start_s").unwrap()
                );
            }
        }
    }
    assert!(strides > 600, "{strides} strides");
    eprintln!("{strides} strides: none overlapping, every swing ≥ {MIN_SWING_S} s");
}

#[test]
fn gaitmap_walk_both_feet_run() {
    let Some(dir) = data_dir_or_skip("gaitmap-walk end-to-end") else {
        return;
    };
    for foot in ["right_foot", "left_foot"] {
        let v = analyze(
            &dir.join(format!("gaitmap-walk/{foot}.csv")),
            "gaitmap",
            foot,
        );
        let n = common::check_all_metrics(&v, foot);
        eprintln!("gaitmap {foot}: {n} strides");
    }
}
