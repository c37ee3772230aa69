//! The running wearables' metrics (docs/metrics.md) against the
//! simulator's truth: its events (cadence, contact time, duty factor,
//! flight time), its landing style (foot strike angle and type) and its
//! turns (turning angle).

use siana_core::metrics::running::StrikeType;
use siana_core::pipeline::{analyze, Analysis, Method, PipelineSettings};
use siana_lab::sim::{simulate, LandingStyle, SimulatedRecording, SimulationSettings, Turn};

fn run(settings: SimulationSettings) -> (SimulatedRecording, Analysis) {
    let rec = simulate(&settings).unwrap();
    let a = analyze(
        &rec.series,
        &PipelineSettings::for_method(Method::CycleKalman),
        None,
        None,
        &mut (),
    )
    .unwrap();
    (rec, a)
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = v.collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn timing_metrics_follow_the_truth_events() {
    for speed in [1.2, 3.0] {
        let (rec, a) = run(SimulationSettings {
            speed_m_s: speed,
            strides: 20,
            ..Default::default()
        });
        let t = &rec.truth;
        let cadence = mean(t.strides.iter().map(|s| 120.0 / s.stride_time_s));
        let duty = mean(t.strides.iter().map(|s| s.stance_time_s / s.stride_time_s));
        // Flight after the toe-off of each right stance, up to the first
        // left landing after that stance began (walking: before the
        // toe-off, no flight).
        let after = |list: &[f64], t0: f64| list.iter().copied().find(|&x| x > t0);
        let flight = mean(t.strides.iter().filter_map(|s| {
            let to = after(&t.events.right_toe_off_s, s.start_s)?;
            let l = after(&t.events.left_initial_contact_s, s.start_s)?;
            Some((l - to).max(0.0))
        }));
        let s = &a.summary;
        // Event errors ≤ 5 ms RMSE (docs/accuracy.md): a stride of ≥ 0.6 s
        // is off by < 1 %, cadence alike; contact time by ≤ 10 ms, i.e. the
        // duty factor by ≤ 0.02; flight time by ≤ 10 ms.
        assert!((s.mean_cadence_steps_min.unwrap() / cadence - 1.0).abs() < 0.01);
        assert!((s.mean_duty_factor.unwrap() - duty).abs() < 0.02);
        assert!((s.mean_flight_time_s.unwrap() - flight).abs() < 0.010);
    }
}

#[test]
fn heel_midfoot_and_forefoot_landings_read_as_their_strike_types() {
    for (landing, expect) in [
        (LandingStyle::Heel, StrikeType::Rearfoot),
        (LandingStyle::MidFoot, StrikeType::Midfoot),
        (LandingStyle::ForeFoot, StrikeType::Forefoot),
    ] {
        let (_, a) = run(SimulationSettings {
            speed_m_s: 3.0,
            strides: 20,
            landing: Some(landing),
            ..Default::default()
        });
        let angles: Vec<f64> = a
            .strides
            .iter()
            .filter_map(|s| s.foot_strike_angle_deg)
            .collect();
        // The simulator's heel landing pitches the foot ≈ 20–25° toes-up
        // at contact, its mid-foot landing ≈ 5°, its forefoot landing ≈ 7°
        // nose-down (the heel drop turns it up at ≈ 0.3°/ms after contact,
        // so a few ms late still reads below −1.6°); the strike angle is read
        // from the detected contact, a few ms after the truth's.
        assert!(!angles.is_empty());
        let share = a
            .strides
            .iter()
            .filter(|s| s.strike_type == Some(expect))
            .count() as f64
            / a.strides.len() as f64;
        assert!(share >= 0.9, "{landing:?}: {share}");
    }
}

#[test]
fn a_turn_sums_to_its_angle() {
    let (_, a) = run(SimulationSettings {
        speed_m_s: 1.5,
        strides: 20,
        turns: vec![Turn {
            first_stride: 8,
            strides: 3,
            angle_deg: 90.0,
        }],
        ..Default::default()
    });
    let total = a.summary.total_turning_angle_deg.unwrap();
    // The per-stride changes telescope to heading(last) − heading(first):
    // only the trajectory's heading drift over the ≈ 20 s walk counts, and
    // the simulated gyro's bias is removed at the rest, leaving its noise
    // (≈ 1° over the walk); 5° is the stride heading's own noise bound.
    assert!((total - 90.0).abs() < 5.0, "{total}");
}
