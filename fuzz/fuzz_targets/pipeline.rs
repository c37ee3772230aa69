//! The whole pipeline, every method, on arbitrary finite sample values and
//! rates: it may refuse the input (CoreError), never panic, and what it
//! returns must be finite.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use siana_core::math::Vec3;
use siana_core::pipeline::{analyze, Method, PipelineSettings};
use siana_core::sensor::ImuSeries;

#[derive(Debug, Arbitrary)]
struct Input {
    rate_hz: f32,
    /// Tenths of a second of standing still first (so calibration
    /// succeeds often and the later stages run), gravity along `down`.
    rest_tenths: u8,
    down: [i8; 3],
    method: u8,
    /// A base signal repeated (so short inputs still make long series).
    base: Vec<[i16; 6]>,
    repeats: u8,
    /// Scale of the i16 values: acceleration m/s² per count, gyro rad/s per count.
    acc_scale: f32,
    gyr_scale: f32,
}

fuzz_target!(|input: Input| {
    let rate = f64::from(input.rate_hz);
    // Rates the CLI accepts are any positive finite number; keep the series
    // length bounded so one run stays fast.
    if !(rate.is_finite() && rate > 0.0) || input.base.is_empty() {
        return;
    }
    let n = (input.base.len() * (1 + input.repeats as usize % 32)).min(20_000);
    let (ka, kg) = (f64::from(input.acc_scale), f64::from(input.gyr_scale));
    if !(ka.is_finite() && kg.is_finite()) || ka.abs() > 1.0 || kg.abs() > 0.05 {
        return;
    }
    let rest_n = ((f64::from(input.rest_tenths % 40) / 10.0) * rate).min(20_000.0) as usize;
    let d = Vec3::new(
        f64::from(input.down[0]),
        f64::from(input.down[1]),
        f64::from(input.down[2]),
    );
    let g = d
        .normalized()
        .unwrap_or(Vec3::new(0.0, 0.0, 1.0))
        .scale(siana_core::sensor::STANDARD_GRAVITY_M_S2);
    let (mut acc, mut gyr) = (
        Vec::with_capacity(n + rest_n),
        Vec::with_capacity(n + rest_n),
    );
    for _ in 0..rest_n {
        acc.push(g);
        gyr.push(Vec3::new(0.0, 0.0, 0.0));
    }
    for i in 0..n {
        let r = input.base[i % input.base.len()];
        acc.push(
            g + Vec3::new(
                f64::from(r[0]) * ka,
                f64::from(r[1]) * ka,
                f64::from(r[2]) * ka,
            ),
        );
        gyr.push(Vec3::new(
            f64::from(r[3]) * kg,
            f64::from(r[4]) * kg,
            f64::from(r[5]) * kg,
        ));
    }
    let series = ImuSeries {
        sample_rate_hz: rate,
        acc_m_s2: acc,
        gyr_rad_s: gyr,
    };
    let method = Method::ALL[input.method as usize % Method::ALL.len()];
    let settings = PipelineSettings::for_method(method);
    if let Ok(a) = analyze(&series, &settings, None, None, &mut ()) {
        for s in &a.strides {
            assert!(s.stride_length_m.is_finite(), "{s:?}");
            assert!(s.speed_m_s.is_finite(), "{s:?}");
            assert!(s.start_s.is_finite() && s.end_s.is_finite(), "{s:?}");
        }
        assert!(a.summary.distance_m.is_finite(), "{:?}", a.summary);
    }
});
