//! The stream on clipped gyroscopes (issue 17 item 2, in bounded memory):
//! every PyShoe gait trial (those with a VICON reference) with its
//! gyroscope clamped at ±8.7, ±7 and ±5.2 rad/s (±500, ±400, ±300 °/s; the
//! trials peak at ≈ 9.8), streamed with the clipped-reading restoration
//! (`StreamSettings::restore_clipping`, `strides::clip_restore`) and
//! without, against the same trial unclipped. Prints what it measures,
//! pooled and per recording day (`SIANA_CLIP_TRIALS=1`: per trial too);
//! the rule it asserts is in its body.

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
    s.finish(|st, _| strides.push(st));
    if std::env::var_os("SIANA_CLIP_STRIDES").is_some() {
        let l: Vec<String> = strides
            .iter()
            .map(|s| format!("{:.2}:{:.3}", s.metrics.start_s, s.metrics.stride_length_m))
            .collect();
        eprintln!("STRIDES {} {restore}: {}", series.len(), l.join(" "));
    }
    let distance = strides.iter().map(|s| s.metrics.stride_length_m).sum();
    (strides.len(), distance)
}

/// Per full scale and restoration off/on: trials within 2 % of the
/// unclipped distance, Σ |Δ distance| (m), the worst relative Δ, trials
/// with the stride count unchanged, and the unclipped distance (m).
#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    within: usize,
    abs_m: f64,
    worst: f64,
    same_count: usize,
    trials: usize,
    total_m: f64,
}

impl Tally {
    fn add(&mut self, (n0, d0): (usize, f64), (n, d): (usize, f64)) {
        let rel = if d0 > 0.0 { (d - d0) / d0 } else { 0.0 };
        self.within += usize::from(rel.abs() <= 0.02);
        self.abs_m += (d - d0).abs();
        if rel.abs() > self.worst.abs() {
            self.worst = rel;
        }
        self.same_count += usize::from(n == n0);
        self.trials += 1;
        self.total_m += d0;
    }
    fn pooled(&self) -> f64 {
        self.abs_m / self.total_m
    }
    fn line(&self) -> String {
        format!(
            "distance within 2 % on {} of {} trials, pooled |Δ| {:.1} %, worst {:+.1} %; stride count unchanged on {} of {}",
            self.within,
            self.trials,
            100.0 * self.pooled(),
            100.0 * self.worst,
            self.same_count,
            self.trials
        )
    }
}

/// The recording day of a PyShoe trial (`2017-11-22-11-22-03.csv`): the
/// folds of the accuracy report.
fn day(trial: &std::path::Path) -> String {
    let name = trial.file_name().and_then(|n| n.to_str()).unwrap_or("");
    name.get(..10).unwrap_or(name).to_string()
}

#[test]
fn the_stream_restores_clipped_gyroscope_readings() {
    let Some(dir) = data_dir_or_skip("stream on clipped gyroscopes") else {
        return;
    };
    let trials: Vec<(String, ImuSeries)> = pyshoe_trials(&dir)
        .into_iter()
        .filter(|t| pyshoe_reference(t).is_some())
        .map(|t| (day(&t), load(&t, &SensorFrameSettings::PYSHOE)))
        .collect();
    let mut days: Vec<String> = trials.iter().map(|t| t.0.clone()).collect();
    days.dedup();
    // Each trial unclipped, streamed the same way: [without, with].
    let unclipped: Vec<[(usize, f64); 2]> = trials
        .iter()
        .map(|(_, s)| [run(s, false), run(s, true)])
        .collect();
    let per_trial = std::env::var_os("SIANA_CLIP_TRIALS").is_some();
    let mut measured = Vec::new();
    for limit in [8.7, 7.0, 5.2] {
        // [without, with] the restoration, pooled and per day.
        let mut stats = [Tally::default(); 2];
        let mut by_day = vec![[Tally::default(); 2]; days.len()];
        for ((name, series), before) in trials.iter().zip(&unclipped) {
            let mut clipped = series.clone();
            let clamp = |v: Vec3| {
                Vec3::new(
                    v.x().clamp(-limit, limit),
                    v.y().clamp(-limit, limit),
                    v.z().clamp(-limit, limit),
                )
            };
            clipped.gyr_rad_s.iter_mut().for_each(|w| *w = clamp(*w));
            let d = days.iter().position(|d| d == name).unwrap_or(0);
            for (i, restore) in [false, true].into_iter().enumerate() {
                if per_trial && restore {
                    eprintln!("RUN ±{limit} {name}");
                }
                let after = run(&clipped, restore);
                stats[i].add(before[i], after);
                by_day[d][i].add(before[i], after);
                if per_trial && restore {
                    let rel = 100.0 * (after.1 - before[i].1) / before[i].1;
                    eprintln!(
                        "TRIAL ±{limit} {name}: {} → {} strides, {:.2} → {:.2} m ({rel:+.1} %)",
                        before[i].0, after.0, before[i].1, after.1
                    );
                }
            }
        }
        for (i, what) in ["without", "with"].iter().enumerate() {
            eprintln!(
                "CLIPPED ±{limit} rad/s, {what} the restoration: {}",
                stats[i].line()
            );
            for (name, t) in days.iter().zip(&by_day) {
                eprintln!("  DAY {name} ±{limit} rad/s, {what}: {}", t[i].line());
            }
        }
        measured.push((limit, stats));
    }
    // Clipping never changes the stride count; the restoration keeps
    // more trials within 2 % and the pooled distance nearer the
    // unclipped one at every full scale, and at least as many trials
    // within 2 % as measured at this commit (31, 29 and 20 of 31 at ±8.7,
    // ±7 and ±5.2; without it 31, 20 and 12; pooled |Δ| 0.2 → 0.2, 1.9 →
    // 1.0, 3.4 → 2.8 %). Session 20 raised ±7 from 25: the stance's
    // zero-velocity tilt update (`strides::stance_tilt`, every stance,
    // so the "without" runs moved too: they were 31, 19 and 7, pooled
    // 0.3, 2.2, 4.6 %). Asserted after every full scale is printed.
    // ±5.2 was 20 until session 19 corrected the UNCLIPPED stream of
    // 2017-11-22-11-49-03 (the still exclusion looking forward: its
    // 14.86 s stride 0.264 → 0.770 m, the batch's 0.772): that trial's
    // clipped run, restored as before, now reads +2.8 % against a right
    // unclipped run where it read +0.9 % against a wrong one
    // (SIANA_CLIP_STRIDES=1 prints its strides); no trial's restoration
    // changed. Session 22 raised ±5.2 from 19 (2017-11-27-11-22-22,
    // −2.2 → −1.8 %: 2017-11-27 4 → 5 of 11, no day lower): the stance
    // tilt update's clip prior from each run's flanks' tangents
    // (`declip::Flanks`, the batch's bound) instead of the full scale
    // again for each reading.
    for ((limit, stats), least) in measured.into_iter().zip([31, 29, 20]) {
        assert_eq!(stats[1].same_count, trials.len(), "±{limit}");
        assert!(
            stats[1].within > stats[0].within || stats[1].within == trials.len(),
            "±{limit}: {stats:?}"
        );
        assert!(stats[1].within >= least, "±{limit}: {stats:?}");
        assert!(stats[1].pooled() < stats[0].pooled(), "±{limit}: {stats:?}");
    }
}
