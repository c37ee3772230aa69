//! Invariants over random finite inputs (proptest, seeded by its default
//! deterministic config + the persisted failure file): the pipeline never
//! panics, what it returns is finite, event lists are strictly increasing,
//! counts match the event lists, and Madgwick keeps a unit quaternion.

use proptest::prelude::*;
use siana_core::math::{Quat, Vec3};
use siana_core::orientation::madgwick::{Madgwick, MadgwickSettings};
use siana_core::pipeline::{analyze, Method, PipelineSettings};
use siana_core::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};

/// A gait-like recording: 1.5 s standing, then a periodic swing whose
/// cadence, amplitudes and noise are drawn, so events may or may not be
/// found; every value finite and within sensor ranges.
fn gaitish(
    rate_hz: f64,
    cadence_hz: f64,
    acc_amp: f64,
    gyr_amp: f64,
    noise: &[f64],
    secs: f64,
) -> ImuSeries {
    let n = (secs * rate_hz) as usize;
    let g = STANDARD_GRAVITY_M_S2;
    let (mut acc, mut gyr) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        let t = i as f64 / rate_hz;
        let e = noise[i % noise.len()];
        if t < 1.5 {
            acc.push(Vec3::new(0.01 * e, 0.01 * e, g));
            gyr.push(Vec3::new(0.001 * e, 0.0, 0.0));
            continue;
        }
        let ph = 2.0 * std::f64::consts::PI * cadence_hz * (t - 1.5);
        let swing = ph.sin().max(0.0);
        acc.push(Vec3::new(
            0.5 * acc_amp * swing * ph.cos() + e,
            acc_amp * swing * (2.0 * ph).sin() + e,
            g + acc_amp * swing * ph.cos() + e,
        ));
        gyr.push(Vec3::new(
            gyr_amp * swing * (2.0 * ph).sin() + 0.1 * e,
            0.2 * gyr_amp * swing + 0.1 * e,
            0.1 * gyr_amp * swing * ph.cos(),
        ));
    }
    ImuSeries {
        sample_rate_hz: rate_hz,
        acc_m_s2: acc,
        gyr_rad_s: gyr,
    }
}

fn strictly_increasing(v: &[usize]) -> bool {
    v.windows(2).all(|w| w[0] < w[1])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn pipeline_outputs_are_finite_ordered_and_counted(
        rate_hz in prop_oneof![Just(100.0), Just(200.0), Just(400.0), 50.0..500.0f64],
        cadence_hz in 0.3..2.5f64,
        acc_amp in 0.0..60.0f64,
        gyr_amp in 0.0..15.0f64,
        noise in prop::collection::vec(-1.0..1.0f64, 1..64),
        secs in 2.0..12.0f64,
        method in 0..4usize,
    ) {
        let series = gaitish(rate_hz, cadence_hz, acc_amp, gyr_amp, &noise, secs);
        let settings = PipelineSettings::for_method(Method::ALL[method]);
        // Refusing the input is allowed (a typed error); panicking is not.
        if let Ok(a) = analyze(&series, &settings, None, None, &mut ()) {
            let ev = &a.events;
            prop_assert!(strictly_increasing(&ev.right_initial_contact));
            prop_assert!(strictly_increasing(&ev.right_toe_off));
            prop_assert!(strictly_increasing(&ev.left_initial_contact));
            prop_assert!(ev.right_initial_contact.iter().chain(&ev.right_toe_off).chain(&ev.left_initial_contact).all(|&i| i < series.len()));
            prop_assert_eq!(a.summary.stride_count, ev.right_initial_contact.len());
            prop_assert_eq!(a.summary.step_count, ev.right_initial_contact.len() + ev.left_initial_contact.len());
            // Each stride starts at its own right landing.
            prop_assert!(a.strides.len() <= ev.right_initial_contact.len());
            let mut last_start = f64::NEG_INFINITY;
            for (k, s) in a.strides.iter().enumerate() {
                prop_assert_eq!(s.index, k);
                prop_assert!(s.start_s.is_finite() && s.end_s.is_finite() && s.start_s < s.end_s);
                prop_assert!(s.start_s > last_start);
                last_start = s.start_s;
                for v in [s.stride_time_s, s.stride_length_m, s.vertical_oscillation_m, s.speed_m_s, s.mean_speed_m_s] {
                    prop_assert!(v.is_finite(), "{:?}", s);
                }
                for v in [s.step_time_s, s.stance_time_s, s.swing_time_s, s.landing_force_n, s.takeoff_force_n, s.energy_j, s.power_w].into_iter().flatten() {
                    prop_assert!(v.is_finite(), "{:?}", s);
                }
            }
            prop_assert!(a.summary.distance_m.is_finite());
            prop_assert!(a.summary.duration_s.is_finite());
        }
    }

    #[test]
    fn madgwick_keeps_a_unit_quaternion(
        init in prop::array::uniform4(-1.0..1.0f64),
        samples in prop::collection::vec((prop::array::uniform3(-35.0..35.0f64), prop::array::uniform3(-400.0..400.0f64)), 1..400),
        rate_hz in 10.0..2000.0f64,
        beta in 0.0..2.0f64,
    ) {
        let q0 = Quat(init);
        prop_assume!(q0.norm() > 1e-3);
        let settings = MadgwickSettings { beta };
        let mut f = Madgwick::new(&settings, rate_hz, q0).unwrap();
        for (w, a) in samples {
            let q = f.update(Vec3(w), Vec3(a));
            // Normalised after every update: |q| = 1 to rounding (a few ulp
            // per operation, 1e-12 leaves orders of margin).
            prop_assert!((q.norm() - 1.0).abs() < 1e-12, "{:?}", q);
        }
    }
}

/// The generator is not vacuous: typical draws give strides with every
/// method, so the invariants above are checked on real stride lists.
#[test]
fn the_generator_makes_strides_for_every_method() {
    for (cadence_hz, acc_amp, gyr_amp) in [(1.0, 20.0, 8.0), (1.4, 40.0, 12.0), (0.8, 10.0, 5.0)] {
        let s = gaitish(400.0, cadence_hz, acc_amp, gyr_amp, &[0.3, -0.2, 0.1], 12.0);
        for m in Method::ALL {
            let a = analyze(&s, &PipelineSettings::for_method(m), None, None, &mut ()).unwrap();
            assert!(
                a.strides.len() >= 5,
                "{m:?} at {cadence_hz} Hz: {} strides",
                a.strides.len()
            );
        }
    }
}
