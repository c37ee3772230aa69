//! The cycle detector on hand-built gaits whose features are known by
//! construction: a walk (duty factor 0.6, heel landing at the zero fall of
//! ω_x) and a run (duty factor 0.39, the foot plantar-flexing 20 ms before
//! an impact that marks the contact).

use core::f64::consts::PI;

use siana_core::events::cycle::{
    detect_cycle_events, detect_cycles, CycleEventSettings, Gait, GaitChoice,
};
use siana_core::events::GaitEvents;
use siana_core::math::Vec3;
use siana_core::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};

/// Half-sine lobe of `peak` over `[t0, t0 + len)`, else 0.
fn lobe(t: f64, t0: f64, len: f64, peak: f64) -> f64 {
    if (t0..t0 + len).contains(&t) {
        peak * (PI * (t - t0) / len).sin()
    } else {
        0.0
    }
}

/// A damped sinusoid starting at `t0` (an impact felt by the sensor).
fn ring(t: f64, t0: f64, amp: f64, hz: f64, tau: f64) -> f64 {
    if t >= t0 {
        amp * (-(t - t0) / tau).exp() * (2.0 * PI * hz * (t - t0)).sin()
    } else {
        0.0
    }
}

/// `strides` strides of `stride_s` after 1 s of rest; stride k's contact at
/// `1 + k·stride_s`. Relative to each contact: ω_x falls through zero at
/// `zero_lead_s` before it, dips into a slap lobe of `slap_len_s`, rises
/// back to rest; a push-off trough with its minimum (the toe-off) at
/// `to_s` after contact, 0.16 s long; a swing lobe up to the next zero
/// fall. A 60 Hz right impact at `impact_s` after contact, a 20 Hz left one
/// half a stride later.
struct Gait6 {
    stride_s: f64,
    zero_lead_s: f64,
    slap_len_s: f64,
    to_s: f64,
    impact_s: f64,
}

impl Gait6 {
    fn contact(&self, k: usize) -> f64 {
        1.0 + k as f64 * self.stride_s
    }

    fn series(&self, fs: f64, strides: usize) -> ImuSeries {
        let n = ((2.0 + strides as f64 * self.stride_s) * fs) as usize;
        let mut s = ImuSeries {
            sample_rate_hz: fs,
            acc_m_s2: vec![Vec3::Z * STANDARD_GRAVITY_M_S2; n],
            gyr_rad_s: vec![Vec3::ZERO; n],
        };
        for i in 0..n {
            let t = i as f64 / fs;
            let (mut w, mut a) = (0.0, 0.0);
            for k in 0..=strides {
                let c = self.contact(k);
                let z = c - self.zero_lead_s;
                w += lobe(t, z, self.slap_len_s, -6.0);
                if k < strides {
                    let to = c + self.to_s;
                    w += lobe(t, to - 0.08, 0.16, -7.0);
                    let next_zero = self.contact(k + 1) - self.zero_lead_s;
                    w += lobe(t, to + 0.08, next_zero - to - 0.08, 8.0);
                    a += ring(t, c + 0.5 * self.stride_s, 8.0, 20.0, 0.02);
                }
                a += ring(t, c + self.impact_s, 30.0, 60.0, 0.01);
            }
            s.gyr_rad_s[i] = Vec3::new(w, 0.0, 0.0);
            s.acc_m_s2[i] += Vec3::new(0.0, 0.3 * a, a);
        }
        s
    }
}

const WALK: Gait6 = Gait6 {
    stride_s: 1.1,
    zero_lead_s: 0.0,
    slap_len_s: 0.12,
    to_s: 0.68,
    impact_s: 0.02,
};

const RUN: Gait6 = Gait6 {
    stride_s: 0.7,
    zero_lead_s: 0.02,
    slap_len_s: 0.09,
    to_s: 0.27,
    impact_s: 0.0,
};

/// Each detected time matched to the nearest expected one: the worst error, s.
fn worst(detected: &[usize], fs: f64, expected: &[f64]) -> f64 {
    detected
        .iter()
        .map(|&k| {
            let t = k as f64 / fs;
            expected
                .iter()
                .map(|e| (t - e).abs())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

#[test]
fn walking_lands_at_the_zero_fall() {
    for fs in [400.0, 200.0] {
        let g = WALK;
        let series = g.series(fs, 8);
        let (cycles, _) = detect_cycles(&series, &CycleEventSettings::default()).unwrap();
        assert_eq!(cycles.len(), 8, "{fs} Hz: one landing per swing");
        assert!(cycles.iter().all(|c| c.gait == Gait::Walking));
        // Duty factor by construction (0.68 − 0.06 slap half) / 1.1 = 0.62
        // from the bracket middle (zero fall + slap minimum)/2.
        for c in cycles.iter().filter_map(|c| c.duty_factor) {
            assert!((c - (0.68 - 0.03) / 1.1).abs() < 0.01, "duty factor {c}");
        }
        let ev = detect_cycle_events(&series, &CycleEventSettings::default()).unwrap();
        let contacts: Vec<f64> = (1..=8).map(|k| g.contact(k)).collect();
        // D_o is the last sample before the fall through zero; the 20 Hz
        // low-pass moves a 0.12 s lobe's zero by well under a sample.
        assert!(worst(&ev.right_initial_contact, fs, &contacts) <= 1.5 / fs);
        // D_f at the push-off minimum, every one of the 8 push-offs: the
        // first follows a landing with no swing before it (as a walk's
        // first step from standing) and is reported too.
        let toe_offs: Vec<f64> = (0..8).map(|k| g.contact(k) + g.to_s).collect();
        assert_eq!(ev.right_toe_off.len(), 8);
        assert!(worst(&ev.right_toe_off, fs, &toe_offs) <= 1.5 / fs);
        // I_o: the 20 Hz left burst's onset, within a quarter period
        // (12.5 ms) plus the zero-phase high-pass's spread (≈ 1/(2·15 Hz)).
        // The first (before the first detected right landing) is not
        // searched; after the last right landing there is no left burst,
        // and none is invented.
        let left: Vec<f64> = (0..8).map(|k| g.contact(k) + 0.5 * g.stride_s).collect();
        assert_eq!(ev.left_initial_contact.len(), 7);
        assert!(worst(&ev.left_initial_contact, fs, &left) < 0.0125 + 0.033);
    }
}

#[test]
fn running_lands_at_the_impact_inside_the_bracket() {
    for fs in [400.0, 200.0] {
        let g = RUN;
        let series = g.series(fs, 8);
        let s = CycleEventSettings::default();
        let (cycles, _) = detect_cycles(&series, &s).unwrap();
        assert_eq!(cycles.len(), 8);
        assert!(cycles.iter().all(|c| c.gait == Gait::Running));
        for c in cycles.iter().filter_map(|c| c.duty_factor) {
            // Bracket middle: (−0.02 + 0.025) / 2 = +2.5 ms after contact;
            // (0.27 − 0.0025) / 0.7 = 0.382.
            assert!((c - (0.27 - 0.0025) / 0.7).abs() < 0.01, "duty factor {c}");
        }
        let contacts: Vec<f64> = (1..=8).map(|k| g.contact(k)).collect();
        let ev = detect_cycle_events(&series, &s).unwrap();
        // The impact's onset: its first 60 Hz half-wave reaches 30 % of the
        // peak 0.8 ms after contact; the zero-phase 15 Hz high-pass spreads
        // it by a fraction of its impulse response. Within a quarter period
        // of the 60 Hz ring (4.2 ms) plus one sample.
        assert!(
            worst(&ev.right_initial_contact, fs, &contacts) < 0.0042 + 1.0 / fs,
            "{fs} Hz"
        );
        // Forcing the walking rule gives the zero fall, 20 ms early. The
        // synthetic ω_x has a slope kink there (swing end 76 rad/s², slap
        // start 209 rad/s²) that the zero-phase 20 Hz low-pass rounds off,
        // pulling the crossing toward the steeper side by ≲ τ·(209 − 76) /
        // (209 + 76) ≈ 3.7 ms (τ = 1/(2π·20 Hz)): within 4 ms plus a sample.
        let walk = CycleEventSettings {
            gait: GaitChoice::Walking,
            ..s
        };
        let ev_w = detect_cycle_events(&series, &walk).unwrap();
        let zero_falls: Vec<f64> = contacts.iter().map(|c| c - g.zero_lead_s).collect();
        assert!(worst(&ev_w.right_initial_contact, fs, &zero_falls) <= 0.004 + 1.0 / fs);
    }
}

#[test]
fn without_an_impact_running_lands_at_the_slap_minimum() {
    let fs = 400.0;
    let mut series = RUN.series(fs, 6);
    series
        .acc_m_s2
        .iter_mut()
        .for_each(|a| *a = Vec3::Z * STANDARD_GRAVITY_M_S2);
    let ev = detect_cycle_events(&series, &CycleEventSettings::default()).unwrap();
    // Slap minimum = zero fall + half the lobe = contact + 25 ms.
    let expected: Vec<f64> = (1..=6).map(|k| RUN.contact(k) + 0.025).collect();
    assert_eq!(ev.right_initial_contact.len(), 6);
    assert!(worst(&ev.right_initial_contact, fs, &expected) <= 1.5 / fs);
}

#[test]
fn rest_gives_no_events() {
    let s = ImuSeries {
        sample_rate_hz: 200.0,
        acc_m_s2: vec![Vec3::Z * STANDARD_GRAVITY_M_S2; 2000],
        gyr_rad_s: vec![Vec3::ZERO; 2000],
    };
    let ev = detect_cycle_events(&s, &CycleEventSettings::default()).unwrap();
    assert_eq!(ev, GaitEvents::default());
    let short = ImuSeries {
        sample_rate_hz: 200.0,
        acc_m_s2: vec![Vec3::Z; 5],
        gyr_rad_s: vec![Vec3::ZERO; 5],
    };
    assert_eq!(
        detect_cycle_events(&short, &CycleEventSettings::default()).unwrap(),
        GaitEvents::default()
    );
}

#[test]
fn invalid_settings_are_refused_by_name() {
    let bad = CycleEventSettings {
        run_max_duty_factor: 1.5,
        ..Default::default()
    };
    let s = WALK.series(200.0, 2);
    let e = detect_cycle_events(&s, &bad).unwrap_err().to_string();
    assert!(e.contains("events.run_max_duty_factor"), "{e}");
}

/// The left foot's last landing, after the right's last one (the step that
/// ends a walk), is found where the last stride repeated would put it; a
/// weaker burst there (under half the other left landings') is not taken.
#[test]
fn the_last_left_landing_after_the_last_right_one() {
    let fs = 200.0;
    let g = WALK;
    let strides = 8;
    let t_left = g.contact(strides) + 0.5 * g.stride_s;
    for (amp, expect) in [(8.0, 8), (2.0, 7)] {
        let mut series = g.series(fs, strides);
        for (i, a) in series.acc_m_s2.iter_mut().enumerate() {
            let r = ring(i as f64 / fs, t_left, amp, 20.0, 0.02);
            *a += Vec3::new(0.0, 0.3 * r, r);
        }
        let ev = detect_cycle_events(&series, &CycleEventSettings::default()).unwrap();
        assert_eq!(ev.left_initial_contact.len(), expect, "amplitude {amp}");
        if expect == 8 {
            let last = *ev.left_initial_contact.last().unwrap() as f64 / fs;
            // As for the others: a quarter period plus the high-pass spread.
            assert!((last - t_left).abs() < 0.0125 + 0.033, "{last} vs {t_left}");
        }
    }
}
