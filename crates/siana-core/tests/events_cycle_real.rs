//! The cycle detector (`gyro-zupt`) on real recordings: gaitmap-walk
//! (walking, mocap events) and the PyShoe VICON trials (walking and
//! jogging, same instep placement as the device). Skips visibly when the
//! data directory is absent (see `shared/data/README.md`).

use std::path::{Path, PathBuf};

mod common;

use siana_core::events::cycle::{detect_cycles, CycleEventSettings, Gait};
use siana_core::sensor::SensorFrameSettings;

#[test]
fn gaitmap_walking_lands_at_the_mocap_contacts() {
    let Some(dir) = common::data_dir("events_cycle_real", &["pyshoe-vicon", "gaitmap-walk"]) else {
        return;
    };
    let g = dir.join("gaitmap-walk");
    let series = common::read_series(&g.join("right_foot.csv"), &SensorFrameSettings::GAITMAP);
    let (cycles, _) = detect_cycles(&series, &CycleEventSettings::default()).unwrap();
    let fs = series.sample_rate_hz;
    // Every cycle of this walk is read as walking (mocap duty factor 0.68).
    assert!(cycles.iter().all(|c| c.gait == Gait::Walking));
    let mut sq = Vec::new();
    for r in common::rows(&g.join("right_foot.reference.csv")) {
        let ic = r[2];
        let nearest = cycles
            .iter()
            .map(|c| c.initial_contact as f64 / fs - ic)
            .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap();
        assert!(nearest.abs() < 0.05, "no landing near {ic} s");
        sq.push(nearest * nearest);
    }
    let rmse = (sq.iter().sum::<f64>() / sq.len() as f64).sqrt();
    eprintln!("gaitmap D_o RMSE {:.1} ms over {}", rmse * 1e3, sq.len());
    // The walking rule is the zero fall of ω_x, at the heel strike: the
    // error is the sample grid (4.9 ms, ±½ sample) and the mocap's own
    // event resolution (one 204.8 Hz frame): two samples RMSE.
    assert!(rmse < 2.0 / fs, "RMSE {rmse} s");
}

/// Jogging: median reference stride < 0.9 s (as siana-lab's eval/pool.rs)
/// and median speed above 1 m/s. Trial 2017-11-27-11-12-44 has short
/// strides at 0.7 m/s (small quick steps, VICON duty factor ≈ 0.8): not a
/// jog, and it is left out of both groups.
fn gait_of(reference: &Path) -> Option<bool> {
    let r = common::rows(reference);
    let stride = common::median(r.iter().map(|r| r[1] - r[0]).collect());
    let speed = common::median(r.iter().map(|r| r[6]).collect());
    match (stride < 0.9, speed > 1.0) {
        (true, true) => Some(true),
        (false, _) => Some(false),
        (true, false) => None,
    }
}

#[test]
fn pyshoe_gait_is_read_from_the_duty_factor() {
    let Some(dir) = common::data_dir("events_cycle_real", &["pyshoe-vicon", "gaitmap-walk"]) else {
        return;
    };
    let p = dir.join("pyshoe-vicon");
    let mut refs: Vec<PathBuf> = std::fs::read_dir(&p)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|f| f.to_string_lossy().ends_with(".reference.csv"))
        .collect();
    refs.sort();
    let (mut walk, mut jog) = ((0, 0), (0, 0));
    for r in refs {
        let name = r.to_string_lossy().replace(".reference.csv", ".csv");
        let series = common::read_series(Path::new(&name), &SensorFrameSettings::PYSHOE);
        let (cycles, _) = detect_cycles(&series, &CycleEventSettings::default()).unwrap();
        // Only cycles whose own duty factor was measured (turns and stops
        // inherit a neighbour's gait).
        let measured: Vec<_> = cycles.iter().filter(|c| c.duty_factor.is_some()).collect();
        let running = measured.iter().filter(|c| c.gait == Gait::Running).count();
        let Some(jogging) = gait_of(&r) else { continue };
        let tally = if jogging { &mut jog } else { &mut walk };
        tally.0 += running;
        tally.1 += measured.len();
    }
    eprintln!(
        "pyshoe: walking trials {}/{} cycles read as running, jogging trials {}/{}",
        walk.0, walk.1, jog.0, jog.1
    );
    // VICON duty factors: walking 0.57 ± 0.05, jogging 0.40 ± 0.04 (see
    // scripts/event_features.py); the bracket-middle estimate is within
    // ≈ 0.04 of the true landing. Walking trials include starts, stops and
    // turns on the spot, jogging trials their first and last strides, so a
    // few cycles on either side are expected: at most 10 % misread.
    assert!(walk.0 * 10 <= walk.1, "walking read as running: {walk:?}");
    assert!(
        (jog.1 - jog.0) * 10 <= jog.1,
        "jogging read as walking: {jog:?}"
    );
}

/// Backward walking (PyShoe 2017-11-27-11-17-28 walks backward for three
/// strides at 4.6–7.1 s, before it jogs: the foot moves against its forward axis at 0.9–1.0
/// of its swing speed, by the trajectory) is read as backward steps, one
/// landing and one lift-off per reference stride; forward gait never is
/// (gaitmap's mocap walk, and every PyShoe reference stride at jogging
/// pace, ≥ 1.5 m/s: these trials walk backward only slowly, at their start).
#[test]
fn backward_steps_are_read_where_the_foot_walks_backward() {
    let Some(dir) = common::data_dir("events_cycle_real", &["pyshoe-vicon", "gaitmap-walk"]) else {
        return;
    };
    let s = CycleEventSettings::default();
    for foot in ["left_foot", "right_foot"] {
        let path = dir.join("gaitmap-walk").join(format!("{foot}.csv"));
        let series = common::read_series(&path, &SensorFrameSettings::GAITMAP);
        let (cycles, _) = detect_cycles(&series, &s).unwrap();
        assert!(cycles.iter().all(|c| !c.backward), "gaitmap {foot}");
    }
    let p = dir.join("pyshoe-vicon");
    let mut jogging_strides = 0;
    for e in std::fs::read_dir(&p).unwrap().filter_map(|e| e.ok()) {
        let r = e.path();
        if !r.to_string_lossy().ends_with(".reference.csv") {
            continue;
        }
        let name = r.to_string_lossy().replace(".reference.csv", ".csv");
        let series = common::read_series(Path::new(&name), &SensorFrameSettings::PYSHOE);
        let (cycles, _) = detect_cycles(&series, &s).unwrap();
        let fs = series.sample_rate_hz;
        for row in common::rows(&r).iter().filter(|row| row[6] >= 1.5) {
            jogging_strides += 1;
            let inside = |k: usize| (row[0]..row[1]).contains(&(k as f64 / fs));
            assert!(
                !cycles
                    .iter()
                    .any(|c| c.backward && inside(c.initial_contact)),
                "{name} {}–{} s",
                row[0],
                row[1]
            );
        }
    }
    assert!(jogging_strides > 200, "{jogging_strides} jogging strides");

    let trial = p.join("2017-11-27-11-17-28.csv");
    let series = common::read_series(&trial, &SensorFrameSettings::PYSHOE);
    let (cycles, toe_offs) = detect_cycles(&series, &s).unwrap();
    let fs = series.sample_rate_hz;
    let reference = common::rows(&p.join("2017-11-27-11-17-28.reference.csv"));
    let backward: Vec<&Vec<f64>> = reference
        .iter()
        .filter(|r| r[0] >= 4.6 && r[1] <= 7.1)
        .collect();
    assert_eq!(backward.len(), 3, "{backward:?}");
    for r in backward {
        let (a, b) = (r[0], r[1]);
        let inside = |k: usize| (a..b).contains(&(k as f64 / fs));
        let landings: Vec<_> = cycles
            .iter()
            .filter(|c| inside(c.initial_contact))
            .collect();
        let lift_offs = toe_offs.iter().filter(|&&k| inside(k)).count();
        assert_eq!(landings.len(), 1, "{a}–{b} s: {landings:?}");
        assert!(landings[0].backward, "{a}–{b} s: {landings:?}");
        assert_eq!(lift_offs, 1, "{a}–{b} s");
    }
    // With the swing direction ignored the same strides fail the rule.
    let blind = CycleEventSettings {
        step_min_length_m: f64::INFINITY,
        ..s
    };
    let (cycles, toe_offs) = detect_cycles(&series, &blind).unwrap();
    let ok = reference
        .iter()
        .filter(|r| r[0] >= 4.6 && r[1] <= 7.1)
        .all(|r| {
            let inside = |k: usize| (r[0]..r[1]).contains(&(k as f64 / fs));
            cycles.iter().filter(|c| inside(c.initial_contact)).count() == 1
                && toe_offs.iter().filter(|&&k| inside(k)).count() == 1
        });
    assert!(!ok, "the forward rules alone pass these strides too");
}
