//! The stream on clipped gyroscopes (issue 17 item 2, in bounded memory):
//! every PyShoe gait trial (those with a VICON reference) with its
//! gyroscope clamped at ±8.7, ±7 and ±5.2 rad/s (±500, ±400, ±300 °/s; the
//! trials peak at ≈ 9.8), streamed with the clipped-reading restoration
//! (`StreamSettings::restore_clipping`, `stream::motion`'s clip
//! correction) and without, against the same trial unclipped. Prints what
//! it measures; the rule it asserts is in its body.

mod common;

use common::stream::{load, local_frame, MASS_KG};
use siana_core::math::Vec3;
use siana_core::sensor::{ImuSeries, SensorFrameSettings};
use siana_core::stream::{StreamAnalyzer, StreamSettings};
use siana_lab::data::{data_dir_or_skip, pyshoe_reference, pyshoe_trials};

/// Stride count and distance (Σ stride length) of the stream.
fn run(series: &ImuSeries, restore: bool) -> (usize, f64) {
    let mut settings = StreamSettings::new(local_frame(series.sample_rate_hz));
    settings.metrics.mass_kg = Some(MASS_KG);
    settings.restore_clipping = restore;
    let mut s: StreamAnalyzer = StreamAnalyzer::new(&settings).unwrap();
    let mut strides = Vec::new();
    for (a, w) in series.acc_m_s2.iter().zip(&series.gyr_rad_s) {
        let f = |v: [f64; 3]| v.map(|x| x as f32);
        if let Some(st) = s.push(f(a.0), f(w.0)) {
            strides.push(st);
        }
    }
    s.finish(|st| strides.push(st));
    let distance = strides.iter().map(|s| s.metrics.stride_length_m).sum();
    (strides.len(), distance)
}

#[test]
fn the_stream_restores_clipped_gyroscope_readings() {
    let Some(dir) = data_dir_or_skip("stream on clipped gyroscopes") else {
        return;
    };
    let trials: Vec<ImuSeries> = pyshoe_trials(&dir)
        .into_iter()
        .filter(|t| pyshoe_reference(t).is_some())
        .map(|t| load(&t, &SensorFrameSettings::PYSHOE))
        .collect();
    for limit in [8.7, 7.0, 5.2] {
        // [without, with] the restoration: trials within 2 % of the
        // unclipped distance, pooled |Δ distance| %, worst, same counts.
        let mut stats = [(0usize, 0.0f64, 0.0f64, 0usize); 2];
        let mut total = [0.0; 2];
        for series in &trials {
            let mut clipped = series.clone();
            let clamp = |v: Vec3| {
                Vec3::new(
                    v.x().clamp(-limit, limit),
                    v.y().clamp(-limit, limit),
                    v.z().clamp(-limit, limit),
                )
            };
            clipped.gyr_rad_s.iter_mut().for_each(|w| *w = clamp(*w));
            for (i, restore) in [false, true].into_iter().enumerate() {
                // Against the same trial unclipped, streamed the same way.
                let (n0, d0) = run(series, restore);
                total[i] += d0;
                let (n, d) = run(&clipped, restore);
                let rel = if d0 > 0.0 { (d - d0) / d0 } else { 0.0 };
                let s = &mut stats[i];
                s.0 += usize::from(rel.abs() <= 0.02);
                s.1 += (d - d0).abs();
                if rel.abs() > s.2.abs() {
                    s.2 = rel;
                }
                s.3 += usize::from(n == n0);
            }
        }
        for (i, what) in ["without", "with"].iter().enumerate() {
            let s = stats[i];
            eprintln!(
                "CLIPPED ±{limit} rad/s, {what} the restoration: distance within 2 % on {} of {} trials, pooled |Δ| {:.1} %, worst {:+.1} %; stride count unchanged on {} of {}",
                s.0,
                trials.len(),
                100.0 * s.1 / total[i],
                100.0 * s.2,
                s.3,
                trials.len()
            );
        }
        // Clipping never changes the stride count; the restoration keeps
        // more trials within 2 % and the pooled distance nearer the
        // unclipped one at every full scale (measured at this commit:
        // 31 → 31, 19 → 26, 8 → 15 trials; pooled 0.3 → 0.2, 2.2 → 1.3,
        // 4.6 → 3.5 %).
        assert_eq!(stats[1].3, trials.len(), "±{limit}");
        assert!(
            stats[1].0 > stats[0].0 || stats[1].0 == trials.len(),
            "±{limit}: {stats:?}"
        );
        assert!(
            stats[1].1 / total[1] < stats[0].1 / total[0],
            "±{limit}: {stats:?}"
        );
    }
}
