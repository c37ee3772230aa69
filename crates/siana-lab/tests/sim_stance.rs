//! The stance rule against the simulator's contacts, on the sweep's
//! recordings that broke it (docs/accuracy.md, "Simulator sweep"): at
//! mid-stance the foot is level and still (`siana_core::stance`).
//!
//! - Seed 2026006, 4.5 m/s, a loose strap (3 mm at 40 Hz): the wobble's
//!   acceleration (up to ≈ 19 g, decaying in ≈ 0.1 s) failed every running
//!   mid-stance's acceleration test, and mid-swing instants where ω passes
//!   through zero with |f| ≈ g were taken for stances instead; the events
//!   came out half a cycle off (7 of 16 strides matched, 24 gross
//!   landings).
//! - Seed 2026228, 6.5 m/s heel strike: the foot is flat for ≈ 15 ms, less
//!   than the 40 ms window whose mean and spread the slap and the push-off
//!   fill.

use siana_core::pipeline::{analyze, calibrate_series, Method, PipelineSettings};
use siana_core::stance::{detect_stances, StanceSettings};
use siana_core::strides::inertial::inertial_series;
use siana_lab::sim::{
    simulate, LandingStyle, Mounting, SimulatedRecording, SimulationSettings, StrapWobble,
};

/// The sweep's draw (`crates/siana-cli/src/commands/sweep.rs`): speed,
/// rate, gyro range °/s, mount pitch °, sensor height, vibration scale,
/// landing, strap.
#[allow(clippy::too_many_arguments)]
fn sweep_recording(
    seed: u64,
    speed_m_s: f64,
    rate_hz: f64,
    range_dps: f64,
    pitch_deg: f64,
    height_m: f64,
    vibration: f64,
    landing: LandingStyle,
    strap: Option<(f64, f64)>,
) -> SimulatedRecording {
    let mut s = SimulationSettings {
        speed_m_s,
        strides: 16,
        seed,
        sample_rate_hz: rate_hz,
        trajectory_rate_hz: 100.0,
        vibration_frequency_scale: vibration,
        strap: strap.map(|(amplitude_m, frequency_hz)| StrapWobble {
            amplitude_m,
            frequency_hz,
        }),
        landing: Some(landing),
        mounting: Mounting {
            pitch_deg,
            ..Mounting::default()
        },
        ..SimulationSettings::default()
    };
    s.errors.gyroscope.range = range_dps.to_radians();
    s.foot.sensor_m.0[2] = height_m;
    simulate(&s).expect("simulates")
}

fn loose_strap() -> SimulatedRecording {
    sweep_recording(
        2026006,
        4.5,
        200.0,
        400.0,
        0.0,
        0.03,
        1.25,
        LandingStyle::MidFoot,
        Some((0.003, 40.0)),
    )
}

fn heel_sprint() -> SimulatedRecording {
    sweep_recording(
        2026228,
        6.5,
        400.0,
        2000.0,
        -30.0,
        0.065,
        0.6,
        LandingStyle::Heel,
        None,
    )
}

/// Every stance found after the rest lies in a true contact (landing to
/// the next toe-off), and every true contact but the last holds one.
fn stances_are_contacts(r: &SimulatedRecording, what: &str) {
    let fs = r.series.sample_rate_hz;
    let cal = calibrate_series(&r.series, &Default::default(), None).expect("calibrates");
    let inertial = inertial_series(&r.series, &cal.calibration);
    let stances = detect_stances(&inertial, &StanceSettings::default())
        .expect("stances")
        .stances;
    let ev = &r.truth.events;
    let contacts: Vec<(f64, f64)> = ev
        .right_initial_contact_s
        .iter()
        .filter_map(|&ic| {
            let to = ev.right_toe_off_s.iter().find(|&&t| t > ic)?;
            Some((ic, *to))
        })
        .collect();
    let first = contacts.first().expect("contacts").0;
    let last = contacts.last().expect("contacts").1;
    let gait: Vec<(f64, f64)> = stances
        .iter()
        .map(|s| (s.start as f64 / fs, s.end as f64 / fs))
        .filter(|&(a, b)| b > first && a < last)
        .collect();
    for &(a, b) in &gait {
        let mid = 0.5 * (a + b);
        assert!(
            contacts.iter().any(|&(ic, to)| mid > ic && mid < to),
            "{what}: a stance {a:.3}–{b:.3} s outside every contact"
        );
    }
    for &(ic, to) in &contacts[..contacts.len() - 1] {
        assert!(
            gait.iter().any(|&(a, b)| b > ic && a < to),
            "{what}: no stance in the contact {ic:.3}–{to:.3} s"
        );
    }
}

#[test]
fn a_loose_straps_wobble_leaves_the_stances_in_the_contacts() {
    stances_are_contacts(&loose_strap(), "4.5 m/s, strap 3 mm 40 Hz");
}

#[test]
fn a_sprints_brief_foot_flat_is_a_stance() {
    stances_are_contacts(&heel_sprint(), "6.5 m/s heel strike");
}

#[test]
fn with_a_loose_strap_every_landing_is_read_at_its_contact() {
    let r = loose_strap();
    let fs = r.series.sample_rate_hz;
    let settings = PipelineSettings::for_method(Method::CycleKalman);
    let a = analyze(&r.series, &settings, None, None, &mut ()).expect("analyses");
    let truth = &r.truth.events.right_initial_contact_s;
    let detected = &a.events.right_initial_contact;
    assert_eq!(detected.len(), truth.len(), "landings");
    // The sweep's gross bound (40 ms from the recording's own offset; the
    // rule's offset is a few ms): a landing read half a cycle off, as
    // before, is ≈ 330 ms away.
    for (&k, &t) in detected.iter().zip(truth) {
        let e = k as f64 / fs - t;
        assert!(e.abs() < 0.04, "landing {t:.3} s read {e:+.3} s off");
    }
}
