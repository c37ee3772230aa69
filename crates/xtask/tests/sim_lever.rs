//! The lever-arm alignment of a motion-capture track (`xtask::lever`, used
//! by docs/accuracy.md's max-foot-height target) end to end on the
//! simulator: a marker fixed to the simulated shoe, sampled late, is found
//! with the analysis's own attitude from the simulated IMU, and the track
//! moved by it gives the sensor's true height.
//!
//! Measured (walking 1.2 m/s, running 3 m/s; consumer sensor errors or an
//! ideal sensor): the lag exactly, the arm within 9 mm — the fit absorbs
//! the attitude's tilt errors, which add ≈ |f|·δθ to the vertical
//! acceleration — and the moved track's max height per stride within
//! 1.0–2.1 mm of the sensor's true one (the marker as it is: 31–49 mm).
//! Bounds: 3 mm on the height, 15 % of the 2 cm target, so the alignment
//! cannot decide it; 12 mm on the arm; one 0.5 ms grid step on the lag.

use siana_core::math::{Quat, Vec3};
use siana_core::pipeline::{Method, PipelineSettings};
use siana_lab::sim::{simulate, SimulationSettings};
use xtask::lever;

#[test]
fn a_marker_on_the_simulated_shoe_is_found_and_moved_to_the_sensor() {
    for (speed_m_s, ideal) in [(1.2, false), (3.0, false), (1.2, true), (3.0, true)] {
        let fs = 200.0;
        let r = simulate(&SimulationSettings {
            speed_m_s,
            strides: 30,
            sample_rate_hz: fs,
            trajectory_rate_hz: fs,
            errors: if ideal {
                siana_lab::sim::SensorErrors::NONE
            } else {
                Default::default()
            },
            ..Default::default()
        })
        .unwrap();
        let tr = &r.truth.trajectory;
        assert_eq!(tr.position_m.len(), r.series.len());
        // The marker: 3 cm forward, 4.5 cm up, 1 cm right of the sensor;
        // the track one sample (5 ms) late.
        let arm = Vec3::new(0.01, 0.03, 0.045);
        let marker = |k: usize| {
            let p = tr.position_m[k];
            let m = Quat(tr.orientation[k]).rotate(arm);
            [p[0] + m.x(), p[1] + m.y(), p[2] + m.z()]
        };
        let n = tr.position_m.len();
        let track: Vec<[f64; 3]> = (0..n).map(|k| marker(k.saturating_sub(1))).collect();
        let kinematics = lever::kinematics_of(
            &r.series,
            &PipelineSettings::for_method(Method::CycleKalman),
        )
        .unwrap();
        let a = lever::fit(&track, &kinematics.view()).expect("fit");
        let err = a.lever_m - arm;
        eprintln!(
            "{speed_m_s} m/s ideal {ideal}: arm error {:.1} {:.1} {:.1} mm, lag {:.1} ms",
            1e3 * err.x(),
            1e3 * err.y(),
            1e3 * err.z(),
            1e3 * a.lag_s
        );
        let h = lever::sensor_height(&track, &kinematics.view(), &a).unwrap();
        let truth_z: Vec<f64> = tr.position_m.iter().map(|p| p[2]).collect();
        let raw_z: Vec<f64> = track.iter().map(|p| p[2]).collect();
        let (mut worst, mut worst_raw) = (0.0f64, 0.0f64);
        for s in &r.truth.strides {
            let want = lever::max_height_m(&truth_z, fs, s.start_s, s.end_s).unwrap();
            let got = lever::max_height_m(&h, fs, s.start_s, s.end_s).unwrap();
            let raw = lever::max_height_m(&raw_z, fs, s.start_s, s.end_s).unwrap();
            worst = worst.max((got - want).abs());
            worst_raw = worst_raw.max((raw - want).abs());
        }
        eprintln!(
            "{speed_m_s} m/s: max height worst {:.1} mm (marker as is: {:.1} mm)",
            1e3 * worst,
            1e3 * worst_raw
        );
        assert!((a.lag_s - 0.005).abs() <= lever::LAG_STEP_S, "{a:?}");
        assert!(err.norm() < 0.012, "{speed_m_s} m/s: arm {a:?}");
        assert!(
            worst < 0.003,
            "{speed_m_s} m/s: moved height off by {worst}"
        );
        assert!(worst_raw > 0.02, "the marker must differ: {worst_raw}");
    }
}
