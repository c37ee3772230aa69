//! Walking backward, against the simulator played in reverse.
//!
//! Backward walking is, kinematically, forward walking in reverse
//! (Thorstensson 1986; Grasso et al. 1998), and a recording played
//! backward is an exact recording of the reversed motion: the specific
//! force keeps its sign (a second derivative), the angular rate flips (a
//! first derivative). So a simulated forward walk, reversed, is a backward
//! walk with known events: each forward toe-off is a backward landing and
//! each forward landing a backward lift-off.

use siana_core::events::cycle::direction::{classify_swings, Swing};
use siana_core::events::cycle::CycleEventSettings;
use siana_core::pipeline::{analyze, Analysis, EventDetector, Method, PipelineSettings, SensorYaw};
use siana_core::sensor::ImuSeries;
use siana_lab::sim::{simulate, SimulatedRecording, SimulationSettings};

fn walk(speed_m_s: f64, seed: u64) -> SimulatedRecording {
    simulate(&SimulationSettings {
        speed_m_s,
        strides: 20,
        seed,
        // The reversed recording starts with this rest: as long as the
        // forward one's, for the calibration.
        final_rest_s: 10.0,
        ..SimulationSettings::default()
    })
    .expect("simulates")
}

/// Sample k of the result is sample n − 1 − k of `s`, its rate negated.
fn reversed(s: &ImuSeries) -> ImuSeries {
    ImuSeries {
        sample_rate_hz: s.sample_rate_hz,
        acc_m_s2: s.acc_m_s2.iter().rev().copied().collect(),
        gyr_rad_s: s.gyr_rad_s.iter().rev().map(|&w| w * -1.0).collect(),
    }
}

/// The default method with `events`, the sensor's axes kept as they are
/// (`--sensor-yaw 0`): a walk backward from start to end goes backward
/// along the sensor, as a forward walk with the sensor turned round does.
/// The default `auto` tells them apart by the impacts, which follow a real
/// walk's landings, backward or forward; played backward, the simulator's
/// impacts come before its lift-offs instead, so `auto` reads this
/// recording as a turned sensor (asserted below).
fn run(series: &ImuSeries, events: CycleEventSettings) -> Analysis {
    let mut settings = PipelineSettings::for_method(Method::CycleKalman);
    settings.events = EventDetector::Cycle(events);
    settings.sensor_yaw = SensorYaw::Given(0.0);
    analyze(series, &settings, None, None, &mut ()).expect("analyses")
}

/// RMSE of each truth time (s) to its nearest detected sample, and how many
/// truth times have none within 50 ms.
fn timing(truth_s: &[f64], detected: &[usize], fs: f64) -> (f64, usize) {
    let mut sq = 0.0;
    let mut missed = 0;
    for &t in truth_s {
        let e = detected
            .iter()
            .map(|&k| k as f64 / fs - t)
            .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap_or(f64::INFINITY);
        if e.abs() > 0.05 {
            missed += 1;
        } else {
            sq += e * e;
        }
    }
    ((sq / (truth_s.len() - missed).max(1) as f64).sqrt(), missed)
}

#[test]
fn a_reversed_walk_is_read_as_backward_steps_with_mirrored_events() {
    for (speed, seed) in [(1.0, 1), (1.4, 2)] {
        let r = walk(speed, seed);
        let fs = r.series.sample_rate_hz;
        let back = reversed(&r.series);
        let t_end = (r.series.len() - 1) as f64 / fs;
        let defaults = CycleEventSettings::default();

        // Direction: no forward swing read otherwise, every reversed one
        // backward.
        let kinds = |s: &ImuSeries| -> Vec<Swing> {
            classify_swings(s, &defaults)
                .unwrap()
                .into_iter()
                .map(|(_, k)| k)
                .filter(|k| *k != Swing::Stance && *k != Swing::Forward)
                .collect()
        };
        assert!(
            kinds(&r.series).is_empty(),
            "{speed} m/s forward: {:?}",
            kinds(&r.series)
        );
        let backward = kinds(&back);
        let n_back = backward.iter().filter(|&&k| k == Swing::Backward).count();
        // 20 strides and the first step from standing: 21 swings.
        assert!(
            n_back >= 20 && n_back == backward.len(),
            "{speed} m/s reversed: {backward:?}"
        );

        // Events: backward landings are the forward toe-offs reversed,
        // lift-offs the forward landings reversed.
        let ev = &r.truth.events;
        let landings: Vec<f64> = ev.right_toe_off_s.iter().map(|t| t_end - t).collect();
        let lift_offs: Vec<f64> = ev
            .right_initial_contact_s
            .iter()
            .map(|t| t_end - t)
            .collect();
        let a = run(&back, defaults);
        let auto = PipelineSettings::for_method(Method::CycleKalman);
        let turned = analyze(&back, &auto, None, None, &mut ()).expect("analyses");
        assert_eq!(turned.sensor_yaw.applied_deg, 180.0, "{speed} m/s");
        let (ic_rmse, ic_missed) = timing(&landings, &a.events.right_initial_contact, fs);
        let (to_rmse, to_missed) = timing(&lift_offs, &a.events.right_toe_off, fs);
        eprintln!(
            "{speed} m/s backward: landing RMSE {:.1} ms ({ic_missed} missed of {}), lift-off RMSE {:.1} ms ({to_missed} missed of {})",
            ic_rmse * 1e3,
            landings.len(),
            to_rmse * 1e3,
            lift_offs.len()
        );
        // The forward targets (issue 4: D_o, D_f RMSE ≤ 5 ms); the first
        // and last events (gait start and end) may be missed, as forward.
        assert!(
            ic_missed <= 1 && to_missed <= 1,
            "{ic_missed} / {to_missed} missed"
        );
        assert!(
            ic_rmse < 0.005 && to_rmse < 0.005,
            "{ic_rmse} / {to_rmse} s"
        );
        // And nothing else detected: every landing and lift-off is one of
        // the truth's (precision, the other half of the issue's ≥ 99.5 %).
        let secs = |v: &[usize]| v.iter().map(|&k| k as f64 / fs).collect::<Vec<_>>();
        let samples = |v: &[f64]| {
            v.iter()
                .map(|t| (t * fs).round() as usize)
                .collect::<Vec<_>>()
        };
        let (_, false_landings) = timing(
            &secs(&a.events.right_initial_contact),
            &samples(&landings),
            fs,
        );
        let (_, false_lift_offs) = timing(&secs(&a.events.right_toe_off), &samples(&lift_offs), fs);
        assert_eq!((false_landings, false_lift_offs), (0, 0));
        // The stride length: each backward stride holds one forward swing
        // played in reverse, whose true length is that of the truth stride
        // holding the swing (the first, from standing, has none). Within
        // the simulator target (≤ 2 %).
        let swing_mid = |from: f64, to: f64| {
            let lift = ev.right_toe_off_s.iter().find(|&&t| t >= from && t < to)?;
            let land = ev.right_initial_contact_s.iter().find(|&&t| t > *lift)?;
            Some(0.5 * (lift + land))
        };
        let mut rel = Vec::new();
        for s in &a.strides {
            let Some(mid) = swing_mid(t_end - s.end_s, t_end - s.start_s) else {
                continue;
            };
            if let Some(t) = r
                .truth
                .strides
                .iter()
                .find(|t| t.start_s < mid && mid < t.end_s)
            {
                rel.push((s.stride_length_m - t.stride_length_m) / t.stride_length_m);
            }
        }
        let mean = rel.iter().sum::<f64>() / rel.len() as f64;
        let rms = (rel.iter().map(|x| x * x).sum::<f64>() / rel.len() as f64).sqrt();
        eprintln!(
            "{speed} m/s backward: {} strides, {} paired with the truth, length error mean {:+.2} %, RMS {:.2} %",
            a.strides.len(),
            rel.len(),
            mean * 100.0,
            rms * 100.0
        );
        // 20 strides: the 21 landings; all but the first (from standing,
        // with no truth stride) paired.
        assert_eq!(a.strides.len(), 20);
        assert_eq!(rel.len(), 19);
        assert!(rms < 0.02, "stride length RMS {rms:.4} of the truth");

        // Without the swing direction, the forward rules misread the same
        // recording: the check above can fail.
        let blind = run(
            &back,
            CycleEventSettings {
                step_min_length_m: f64::INFINITY,
                ..defaults
            },
        );
        let (blind_rmse, blind_missed) = timing(&landings, &blind.events.right_initial_contact, fs);
        assert!(
            blind_missed > 5 || blind_rmse > 0.02,
            "forward rules on a backward walk: {blind_rmse} s, {blind_missed} missed"
        );
    }
}
