//! The simulated landing and toe-off sit where real instep IMUs put them,
//! relative to the exact truth events (scripts/event_features.py measures
//! the real side):
//!
//! | feature (vs event) | gaitmap walk (mocap) | PyShoe jog (VICON) |
//! |---|---|---|
//! | ω_x zero fall − IC | +1 ± 4 ms | −34 ms vs the VICON contact (itself 0–20 ms late): −15…−35 ms |
//! | slap minimum − IC | +62 ± 10 ms | +7 ms vs VICON: +7…+27 ms |
//! | impact onset − IC | +21 ± 12 ms | −18 ms vs VICON: ≈ 0 |
//! | push-off minimum − TO | −14 ± 7 ms | −8 ms vs VICON (±15 ms) |
//!
//! and `gyro-zupt` recovers the truth's D_o from them in both gaits.

use siana_core::events::cycle::{detect_cycles, CycleEventSettings, Gait};
use siana_lab::sim::{simulate, SimulatedRecording, SimulationSettings};

fn rec(speed_m_s: f64) -> SimulatedRecording {
    simulate(&SimulationSettings {
        speed_m_s,
        strides: 20,
        ..Default::default()
    })
    .unwrap()
}

/// ω_x low-passed as the detector does (20 Hz, zero phase) is what the
/// features are read from; here the raw gyro is smooth enough (the
/// vibrations are ≥ 50 Hz and ≤ 1.5 + 1.5 v rad/s) to read the zero fall
/// and minima after a 5-sample moving average (12.5 ms at 400 Hz).
fn smoothed_wx(r: &SimulatedRecording) -> Vec<f64> {
    let w: Vec<f64> = r.series.gyr_rad_s.iter().map(|g| g.x()).collect();
    (0..w.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(2), (i + 3).min(w.len()));
            w[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect()
}

/// (zero fall − IC, slap minimum − IC) per landing, s.
fn landing_offsets(r: &SimulatedRecording) -> Vec<(f64, f64)> {
    let fs = r.series.sample_rate_hz;
    let w = smoothed_wx(r);
    let ev = &r.truth.events;
    ev.right_initial_contact_s[1..]
        .iter()
        .map(|&ic| {
            let k = (ic * fs) as usize;
            let lo = k - (0.3 * fs) as usize;
            let peak = (lo..k).fold(lo, |b, j| if w[j] > w[b] { j } else { b });
            let z = (peak..k + (0.1 * fs) as usize)
                .find(|&j| w[j] >= 0.0 && w[j + 1] < 0.0)
                .unwrap();
            let m = (z..z + (0.15 * fs) as usize).fold(z, |b, j| if w[j] < w[b] { j } else { b });
            (z as f64 / fs - ic, m as f64 / fs - ic)
        })
        .collect()
}

/// Push-off minimum of ω_x − TO per toe-off, s.
fn toe_off_offsets(r: &SimulatedRecording) -> Vec<f64> {
    let fs = r.series.sample_rate_hz;
    let w = smoothed_wx(r);
    r.truth.events.right_toe_off_s[1..]
        .iter()
        .map(|&to| {
            let k = (to * fs) as usize;
            let (a, b) = (k - (0.1 * fs) as usize, k + (0.1 * fs) as usize);
            let m = (a..b).fold(a, |best, j| if w[j] < w[best] { j } else { best });
            m as f64 / fs - to
        })
        .collect()
}

#[test]
fn walking_lands_at_peak_dorsiflexion() {
    for v in [1.0, 1.5] {
        let r = rec(v);
        for (z, m) in landing_offsets(&r) {
            // gaitmap: +1 ± 4 ms; the heel lands with zero pitch rate.
            assert!(z.abs() < 0.005, "{v} m/s: zero fall {z}");
            // gaitmap: +62 ± 10 ms (2 SD).
            assert!((0.042..0.082).contains(&m), "{v} m/s: slap minimum {m}");
        }
        for d in toe_off_offsets(&r) {
            // gaitmap −14 ± 7 ms, PyShoe walking ≈ −5 ms: before TO, by < 28 ms.
            assert!((-0.028..0.0).contains(&d), "{v} m/s: push-off minimum {d}");
        }
    }
}

#[test]
fn running_foot_plantar_flexes_before_it_lands() {
    for v in [2.0, 3.0] {
        let r = rec(v);
        for (z, m) in landing_offsets(&r) {
            assert!((-0.035..-0.010).contains(&z), "{v} m/s: zero fall {z}");
            assert!((0.005..0.040).contains(&m), "{v} m/s: slap minimum {m}");
        }
        for d in toe_off_offsets(&r) {
            // VICON: −8 ms, its toe-off ±15 ms.
            assert!(
                (-0.023..0.007).contains(&d),
                "{v} m/s: push-off minimum {d}"
            );
        }
    }
}

#[test]
fn gyro_zupt_recovers_the_landings_in_both_gaits() {
    for (v, gait) in [
        (1.2, Gait::Walking),
        (3.0, Gait::Running),
        (5.0, Gait::Running),
    ] {
        let r = rec(v);
        let fs = r.series.sample_rate_hz;
        let (cycles, _) = detect_cycles(&r.series, &CycleEventSettings::default()).unwrap();
        assert!(cycles.iter().all(|c| c.gait == gait), "{v} m/s");
        for &ic in &r.truth.events.right_initial_contact_s {
            let err = cycles
                .iter()
                .map(|c| c.initial_contact as f64 / fs - ic)
                .min_by(|a, b| a.abs().total_cmp(&b.abs()))
                .unwrap();
            // Walking: the zero fall is at IC (±1 sample + the low-pass's
            // rounding of the slap's onset). Running: the impact's onset,
            // a few ms after IC (its envelope rises as (1 − e^{−τ/3 ms})⁴);
            // measured +0.5 and +3 ms mean. 10 ms either way.
            assert!(err.abs() < 0.010, "{v} m/s: D_o at IC {ic} off by {err}");
        }
    }
}

#[test]
fn gyro_zupt_toe_off_is_read_where_the_filter_does_not_move_it() {
    // The 20 Hz zero-phase low-pass moves the asymmetric push-off trough
    // by ≈ −7 ms at 1 m/s; D_f is read on the 40 Hz signal instead. What
    // is left: the simulator's own trough offset (−1.2 ms at 1 m/s, raw)
    // and the 2.5 ms sample grid at 400 Hz (RMS 0.7 ms): within 3 ms RMS
    // at every speed, and ≤ 3 ms mean either way. Read at 20 Hz only
    // (`toe_off_refine_s` 0) the 1 m/s case fails both.
    for (v, refine_s, holds) in [
        (1.0, 0.02, true),
        (3.0, 0.02, true),
        (5.0, 0.02, true),
        (1.0, 0.0, false),
    ] {
        let r = rec(v);
        let fs = r.series.sample_rate_hz;
        let s = CycleEventSettings {
            toe_off_refine_s: refine_s,
            ..Default::default()
        };
        let (_, toe_offs) = detect_cycles(&r.series, &s).unwrap();
        let err: Vec<f64> = r
            .truth
            .events
            .right_toe_off_s
            .iter()
            .map(|&to| {
                toe_offs
                    .iter()
                    .map(|&k| k as f64 / fs - to)
                    .min_by(|a, b| a.abs().total_cmp(&b.abs()))
                    .unwrap()
            })
            .collect();
        let n = err.len() as f64;
        let mean = err.iter().sum::<f64>() / n;
        let rms = (err.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
        eprintln!("{v} m/s, refine {refine_s} s: D_f mean {mean:.4} s, RMS {rms:.4} s");
        assert_eq!(
            rms <= 0.003 && mean.abs() <= 0.003,
            holds,
            "{v} m/s, refine {refine_s} s: D_f mean {mean}, RMS {rms}"
        );
    }
}
