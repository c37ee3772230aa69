//! The streaming driver refuses settings outside their domain, naming the
//! parameter, and accepts the domain's ends.

use siana_core::error::CoreError;
use siana_core::sensor::SensorFrameSettings;
use siana_core::stream::{StreamAnalyzer, StreamSettings};

fn with_pivot(h: f64) -> Result<StreamAnalyzer, CoreError> {
    let mut s = StreamSettings::new(SensorFrameSettings::SIANA);
    s.pivot_height_m = h;
    StreamAnalyzer::new(&s)
}

#[test]
fn the_pivot_height_is_validated() {
    for h in [-0.01, 0.51, f64::NAN, f64::INFINITY] {
        match with_pivot(h) {
            Err(CoreError::InvalidSetting { name, .. }) => {
                assert_eq!(name, "stream.pivot_height_m", "{h}")
            }
            other => panic!("{h}: {other:?}"),
        }
    }
    // 0 turns the pivot off (zero velocity at mid-stance, as before).
    for h in [0.0, 0.065, 0.5] {
        assert!(with_pivot(h).is_ok(), "{h}");
    }
}

/// Gait-like input at rates where the toe-off filters change character
/// (40 Hz at or above Nyquist: pass-through; 200 Hz; the delay line's
/// ≈ 1 kHz limit), with seeded noise: no panic, and every toe-off read
/// lies inside its stride, as the batch's (`toe_off` strictly between the
/// landings).
#[test]
fn odd_rates_and_noise_keep_toe_offs_inside_their_strides() {
    use rand_core::{RngCore, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
    let mut noise = |a: f64| a * (2.0 * (rng.next_u64() as f64 / u64::MAX as f64) - 1.0);
    for fs in [50.0, 80.0, 200.0, 1000.0, 1500.0] {
        let mut frame = SensorFrameSettings::SIANA;
        frame.sample_rate_hz = fs;
        let Ok(mut s) = StreamAnalyzer::<1080>::new(&StreamSettings::new(frame)) else {
            // Only past the delay line's limit.
            assert!(fs > 1000.0, "{fs}");
            continue;
        };
        let mut strides = Vec::new();
        for k in 0..(fs * 20.0) as usize {
            let t = k as f64 / fs - 2.0;
            let (mut wx, mut ay) = (0.0, 0.0);
            if t > 0.0 && (t % 1.0) >= 0.4 {
                let p = ((t % 1.0) - 0.4) / 0.6 * 2.0 * std::f64::consts::PI;
                wx = 6.0 * p.sin();
                ay = 20.0 * p.sin();
            }
            let mg = |a: f64| (a / 9.80665 * 1000.0) as f32;
            let mdps = |w: f64| w.to_degrees() as f32 * 1000.0;
            let acc = [
                mg(noise(0.05)),
                mg(ay + noise(0.05)),
                -1000.0 + mg(noise(0.05)),
            ];
            let gyr = [mdps(wx + noise(0.01)), mdps(noise(0.01)), mdps(noise(0.01))];
            strides.extend(s.push(acc, gyr));
        }
        s.finish(|st, _| strides.push(st));
        for st in &strides {
            let e = &st.events;
            if let Some(t) = e.toe_off {
                assert!(t > e.start && t < e.end, "{fs} Hz: {e:?}");
            }
        }
        // 18 cycles after the rest: all but the first and last strides
        // read, each with its toe-off.
        let toe_offs = strides.iter().filter(|s| s.events.toe_off.is_some());
        assert!(strides.len() >= 15, "{fs} Hz: {} strides", strides.len());
        assert!(toe_offs.count() >= strides.len() - 1, "{fs} Hz");
    }
}
