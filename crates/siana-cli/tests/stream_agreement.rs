//! Streaming (`siana_core::stream`) against batch (`--method gyro-zupt`,
//! the default): the same strides and per-stride metrics within stated
//! tolerances, on every trial of ../shared/data (skipped visibly when
//! absent) and on a simulator suite; and the streaming accuracy against
//! the simulator's truth next to the batch's. Prints the measured agreement.

mod common;

use std::path::Path;

use common::stream::{
    batch, batch_default, batch_mid_stance, batch_without_restoration, load, mean, quantile,
    simulator_suite, stream,
};
use siana_core::metrics::StrideMetrics;
use siana_core::sensor::SensorFrameSettings;
use siana_core::stream::{StreamStride, DEFAULT_HISTORY};
use siana_lab::data::{data_dir_or_skip, pyshoe_reference, pyshoe_trials};

/// Pairs of (batch, stream) strides whose landings are within `tol_s`.
fn pair<'a>(
    b: &'a [StrideMetrics],
    s: &'a [StreamStride],
    tol_s: f64,
) -> Vec<(&'a StrideMetrics, &'a StreamStride)> {
    b.iter()
        .filter_map(|m| {
            s.iter()
                .min_by(|x, y| {
                    (x.metrics.start_s - m.start_s)
                        .abs()
                        .total_cmp(&(y.metrics.start_s - m.start_s).abs())
                })
                .filter(|x| (x.metrics.start_s - m.start_s).abs() <= tol_s)
                .map(|x| (m, x))
        })
        .collect()
}

#[derive(Default)]
struct Agreement {
    trials: usize,
    batch_strides: usize,
    stream_strides: usize,
    paired: usize,
    count_diffs: Vec<i64>,
    start: Vec<f64>,
    toe_off: Vec<f64>,
    length: Vec<f64>,
    length_rel: Vec<f64>,
    height: Vec<f64>,
    speed: Vec<f64>,
    /// Stance rotation of the pairs whose landing and toe-off are the
    /// same samples (the same stance read two ways): foot strike angle,
    /// pronation excursion (deg), peak pronation velocity (deg/s), and
    /// whether the strike type is the same.
    strike: Vec<f64>,
    excursion: Vec<f64>,
    peak_rate: Vec<f64>,
    same_type: Vec<bool>,
    /// Turning angle of the pairs where both have one, deg.
    turning: Vec<f64>,
    /// Pairs with a stance rotation on one side only, and of those, with a
    /// toe-off on both sides (the stance had left the stream's history).
    rotation_one_sided: usize,
    rotation_lost: usize,
    /// Emission time after the stride's end minus (stride time + 0.5 s),
    /// for strides emitted before the end of input.
    latency_excess: Vec<f64>,
    latency: Vec<f64>,
    /// Running dynamics (docs/metrics.md) of the pairs that read the same
    /// D_o, D_f, I_o and D_o(i+1) samples: the largest relative
    /// difference of the peak force (BW) and the COM oscillation; and of
    /// every same-stance pair, the relative difference of the running
    /// power per kg (which reads each side's own speed and grade).
    dynamics_same_events: Vec<f64>,
    power_rel: Vec<f64>,
    /// `landing_force_n` (thesis eq. 47, m a_z at D_o) of the pairs whose
    /// D_o is the same sample, stream − batch, N; and of those a sample
    /// apart.
    landing_same: Vec<f64>,
    landing_one_off: Vec<f64>,
    /// Set before `add`: the batch calibrated from another rest than the
    /// stream can (issue 18: the batch's fallback takes a still run of
    /// 0.5 s anywhere, or the gait; the stream its first 0.2 s run), so the
    /// stance rotation and the turning, read in each one's levelled frame,
    /// are not compared.
    skip_rotation: bool,
    rotation_skipped_trials: usize,
    /// Per trial: the batch's and the stream's stride counts, and the
    /// batch's strides that begin before the stream's first.
    others_counts: Vec<(usize, usize, usize)>,
}

impl Agreement {
    fn add(&mut self, name: &str, b: &[StrideMetrics], s: &[StreamStride], fs: f64) {
        self.trials += 1;
        self.rotation_skipped_trials += usize::from(self.skip_rotation);
        let last = s.iter().map(|x| x.emitted_at).max().unwrap_or(0);
        for x in s.iter().filter(|x| x.emitted_at < last) {
            let after_end = x.emitted_at as f64 / fs - x.metrics.end_s;
            self.latency.push(after_end);
            self.latency_excess
                .push(after_end - (x.metrics.stride_time_s + 0.5));
        }
        self.batch_strides += b.len();
        self.stream_strides += s.len();
        self.count_diffs.push(s.len() as i64 - b.len() as i64);
        let first = s.first().map_or(f64::INFINITY, |x| x.metrics.start_s);
        let before = b.iter().filter(|m| m.start_s < first - 0.1).count();
        self.others_counts.push((b.len(), s.len(), before));
        let pairs = pair(b, s, 0.1);
        self.paired += pairs.len();
        let mut worst: f64 = 0.0;
        for (m, x) in &pairs {
            let y = &x.metrics;
            self.start.push(y.start_s - m.start_s);
            if let (Some(a), Some(c)) = (m.stance_time_s, y.stance_time_s) {
                self.toe_off.push(c - a);
            }
            self.length.push(y.stride_length_m - m.stride_length_m);
            self.length_rel
                .push((y.stride_length_m - m.stride_length_m) / m.stride_length_m.max(0.1));
            self.height
                .push(y.vertical_oscillation_m - m.vertical_oscillation_m);
            self.speed.push(y.mean_speed_m_s - m.mean_speed_m_s);
            worst = worst.max((y.stride_length_m - m.stride_length_m).abs());
            // Diagnosis (`SIANA_PAIRS`): every pair, to set beside a
            // reference or another build's stream (issue 17 item 3).
            if std::env::var_os("SIANA_PAIRS").is_some() {
                eprintln!(
                    "STRIDE {name} {:.3} batch {:.4} stream {:.4} mid-stances {:?}",
                    m.start_s, m.stride_length_m, y.stride_length_m, x.mid_stances
                );
            }
            // Diagnosis (`SIANA_PAIRS`): every pair over 3 cm apart, with
            // or without a reference, and where each side read it.
            if std::env::var_os("SIANA_PAIRS").is_some()
                && (y.stride_length_m - m.stride_length_m).abs() > 0.03
            {
                eprintln!(
                    "APART {name} {:.3}..{:.3} s: batch {:.3} m stream {:.3} m, stream mid-stances {:?}",
                    m.start_s,
                    m.end_s,
                    m.stride_length_m,
                    y.stride_length_m,
                    x.mid_stances
                );
            }
            let same_stance = (y.start_s - m.start_s).abs() < 0.5 / fs
                && m.stance_time_s
                    .zip(y.stance_time_s)
                    .is_some_and(|(a, c)| (a - c).abs() < 0.5 / fs);
            let same = |a: Option<f64>, c: Option<f64>| {
                a.zip(c).is_some_and(|(a, c)| (a - c).abs() < 0.5 / fs)
            };
            if same_stance
                && same(m.step_time_s, y.step_time_s)
                && (m.end_s - m.start_s - (y.end_s - y.start_s)).abs() < 0.5 / fs
            {
                let rel = |f: fn(&StrideMetrics) -> Option<f64>| {
                    f(y).zip(f(m)).map(|(c, a)| ((c - a) / a).abs())
                };
                let worst = [
                    rel(|x| x.peak_vertical_force_bw),
                    rel(|x| x.com_vertical_oscillation_m),
                ]
                .into_iter()
                .flatten()
                .fold(0.0, f64::max);
                self.dynamics_same_events.push(worst);
            }
            if let (Some(a), Some(c)) = (m.landing_force_n, y.landing_force_n) {
                let off = ((y.start_s - m.start_s).abs() * fs).round();
                if off == 0.0 {
                    self.landing_same.push(c - a);
                } else if off == 1.0 {
                    self.landing_one_off.push(c - a);
                }
            }
            if same_stance {
                if let (Some(a), Some(c)) = (m.running_power_w_kg, y.running_power_w_kg) {
                    self.power_rel.push((c - a) / a);
                }
            }
            if self.skip_rotation {
                continue;
            }
            match (m.foot_strike_angle_deg, y.foot_strike_angle_deg) {
                (Some(a), Some(c)) if same_stance => {
                    self.strike.push(c - a);
                    let d =
                        |f: fn(&StrideMetrics) -> Option<f64>| f(y).zip(f(m)).map(|(c, a)| c - a);
                    self.excursion.extend(d(|x| x.pronation_excursion_deg));
                    self.peak_rate
                        .extend(d(|x| x.peak_pronation_velocity_deg_s));
                    self.same_type.push(m.strike_type == y.strike_type);
                }
                (Some(_), None) | (None, Some(_)) => {
                    self.rotation_one_sided += 1;
                    // A toe-off on both sides but a stance rotation on one:
                    // the stance left the stream's history.
                    if m.stance_time_s.is_some() && y.stance_time_s.is_some() {
                        // Only because of the history bound: the stance began
                        // more than the history's length before the stride
                        // was emitted (a stop, a long stance).
                        let age_s = x.emitted_at as f64 / fs - y.start_s;
                        assert!(
                            age_s > DEFAULT_HISTORY as f64 / fs,
                            "{name}: stride at {} s lost its stance rotation {age_s} s after its landing",
                            y.start_s
                        );
                        self.rotation_lost += 1;
                    }
                }
                _ => {}
            }
            if let (Some(a), Some(c)) = (m.turning_angle_deg, y.turning_angle_deg) {
                self.turning.push(c - a);
            }
        }
        eprintln!(
            "{name}: batch {} stream {} paired {} worst |ΔL| {:.3} m",
            b.len(),
            s.len(),
            pairs.len(),
            worst
        );
    }

    fn print_rotation(&self, what: &str) {
        let same = self.same_type.iter().filter(|&&x| x).count();
        eprintln!(
            "ROTATION {what}: {} of {} trials not compared (the batch calibrated from a rest the stream cannot use)",
            self.rotation_skipped_trials, self.trials
        );
        eprintln!(
            "ROTATION {what}: same stance {} pairs: |Δ strike angle| median {:.2}° p95 {:.2}° max {:.2}°, \
             strike type the same {same} of {} ({:.1} %); |Δ pronation excursion| p95 {:.2}° max {:.2}°; \
             |Δ peak pronation velocity| p95 {:.1} °/s max {:.1} °/s; turning both {} |Δ| median {:.2}° p95 {:.2}°; \
             rotation on one side only {} (with toe-offs on both: {})",
            self.strike.len(),
            quantile(&self.strike, 0.5),
            quantile(&self.strike, 0.95),
            quantile(&self.strike, 1.0),
            self.same_type.len(),
            100.0 * same as f64 / self.same_type.len().max(1) as f64,
            quantile(&self.excursion, 0.95),
            quantile(&self.excursion, 1.0),
            quantile(&self.peak_rate, 0.95),
            quantile(&self.peak_rate, 1.0),
            self.turning.len(),
            quantile(&self.turning, 0.5),
            quantile(&self.turning, 0.95),
            self.rotation_one_sided,
            self.rotation_lost,
        );
    }

    fn print_dynamics(&self, what: &str) {
        eprintln!(
            "DYNAMICS {what}: same events {} pairs: |Δ| of peak force (BW) and COM oscillation max {:.4} %; \
             same stance {} pairs: running power per kg Δ median {:+.2} %, |Δ| p95 {:.2} %",
            self.dynamics_same_events.len(),
            100.0 * quantile(&self.dynamics_same_events, 1.0),
            self.power_rel.len(),
            100.0 * {
                let mut v = self.power_rel.clone();
                v.sort_by(f64::total_cmp);
                v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
            },
            100.0 * quantile(&self.power_rel, 0.95),
        );
        eprintln!(
            "LANDING FORCE {what} (eq. 47, {} kg): same D_o sample {} pairs |Δ| median {:.0} N p95 {:.0} N; one sample apart {} pairs |Δ| median {:.0} N p95 {:.0} N",
            common::stream::MASS_KG,
            self.landing_same.len(),
            quantile(&self.landing_same, 0.5),
            quantile(&self.landing_same, 0.95),
            self.landing_one_off.len(),
            quantile(&self.landing_one_off, 0.5),
            quantile(&self.landing_one_off, 0.95),
        );
    }

    fn max_count_diff(&self) -> i64 {
        self.count_diffs.iter().map(|d| d.abs()).max().unwrap_or(0)
    }

    fn print(&self, what: &str) {
        eprintln!(
            "AGREEMENT {what}: {} trials, strides batch {} stream {} paired {}; \
             |Δ landing| median {:.1} ms p95 {:.1} ms; |Δ stance| median {:.1} ms p95 {:.1} ms; \
             |Δ length| median {:.4} m p95 {:.4} m max {:.3} m (p95 {:.1} %); \
             |Δ height| p95 {:.3} m; |Δ mean speed| p95 {:.3} m/s; \
             emitted after the stride's end: median {:.2} s, max {:.2} s, \
             max over (stride time + 0.5 s) {:+.2} s",
            self.trials,
            self.batch_strides,
            self.stream_strides,
            self.paired,
            1e3 * quantile(&self.start, 0.5),
            1e3 * quantile(&self.start, 0.95),
            1e3 * quantile(&self.toe_off, 0.5),
            1e3 * quantile(&self.toe_off, 0.95),
            quantile(&self.length, 0.5),
            quantile(&self.length, 0.95),
            quantile(&self.length, 1.0),
            100.0 * quantile(&self.length_rel, 0.95),
            quantile(&self.height, 0.95),
            quantile(&self.speed, 0.95),
            quantile(&self.latency, 0.5),
            quantile(&self.latency, 1.0),
            self.latency_excess
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max),
        );
    }
}

/// One paired stride's error against VICON (m): the batch twin, the twin
/// without its clipping restoration, the stream.
struct Restored {
    day: String,
    batch: f64,
    unrestored: f64,
    stream: f64,
    /// The clipped runs that end inside the stride's swing or at its
    /// closing landing ([`ClipRun`]): the bound of their missing
    /// rotation, Σ b_j Δt (rad), of the landing-impact runs and of the
    /// swing-peak runs.
    impact_rad: f64,
    swing_rad: f64,
    /// The batch stride's mean speed, m/s.
    speed_m_s: f64,
}

/// A kind of moved stride and the test of it.
type Kind = (&'static str, fn(&Restored) -> bool);

/// One run of clipped readings on one raw axis, as the batch's
/// `strides::clipping` finds them (its plateau rule on the raw rates), with
/// the bound of its missing rotation `Σ b_j Δt` (rad): b_j the flanks'
/// tangents of a concave top, capped at the full scale (the module's
/// `excess_variance`, recomputed here from the rates).
struct ClipRun {
    start_s: f64,
    end_s: f64,
    bound_rad: f64,
}

/// The clipped runs of `series` (raw rates, local frame).
fn clip_runs(series: &siana_core::sensor::ImuSeries) -> Vec<ClipRun> {
    use siana_core::strides::clipping::{ClipSettings, GyroClipping};
    use siana_core::strides::eskf::KalmanSettings;
    let gyr = &series.gyr_rad_s;
    let fs = series.sample_rate_hz;
    let found = GyroClipping::detect(
        gyr,
        &ClipSettings::default(),
        &KalmanSettings::default().declip,
    );
    let samples: Vec<usize> = found.clipped_samples().collect();
    let mut out = Vec::new();
    for axis in 0..3 {
        let full = found.full_scale_rad_s[axis];
        if full <= 0.0 {
            continue;
        }
        let x = |k: usize| gyr[k].0[axis];
        let on = |k: usize| samples.binary_search(&k).is_ok() && x(k).abs() >= 0.95 * full;
        let mut i = 0;
        while i < samples.len() {
            let a = samples[i];
            if !on(a) {
                i += 1;
                continue;
            }
            let mut b = a + 1;
            while b < gyr.len() && on(b) && x(b).signum() == x(a).signum() {
                b += 1;
            }
            let s_in = if a >= 2 {
                (x(a - 1) - x(a - 2)).abs()
            } else {
                full
            };
            let s_out = if b + 1 < gyr.len() {
                (x(b) - x(b + 1)).abs()
            } else {
                full
            };
            let bound: f64 = (a..b)
                .map(|k| {
                    (s_in * (k - a + 1) as f64)
                        .min(s_out * (b - k) as f64)
                        .min(full)
                })
                .sum();
            out.push(ClipRun {
                start_s: a as f64 / fs,
                end_s: b as f64 / fs,
                bound_rad: bound / fs,
            });
            i = samples.partition_point(|&k| k < b);
        }
    }
    out
}

/// The bound of the missing rotation of the clipped runs of stride `m`
/// (`landings`: every landing of the recording, s): (landing impact, swing
/// peak), rad. A run is the stride's when it lies after its first
/// landing's impact and up to its closing landing's (it tilts the
/// trajectory the closing mid-stance reads); it is a landing impact when
/// it lies within 20 ms before to 40 ms after a landing.
fn stride_clips(m: &StrideMetrics, runs: &[ClipRun], landings: &[f64]) -> (f64, f64) {
    let (mut impact, mut swing) = (0.0, 0.0);
    for r in runs {
        let mid = 0.5 * (r.start_s + r.end_s);
        if !(mid > m.start_s + 0.04 && mid <= m.end_s + 0.04) {
            continue;
        }
        let at_landing = landings.iter().any(|&l| mid >= l - 0.02 && mid <= l + 0.04);
        match at_landing {
            true => impact += r.bound_rad,
            false => swing += r.bound_rad,
        }
    }
    (impact, swing)
}

/// The recording days of `all`, sorted, once each.
fn days(all: &[Restored]) -> Vec<&str> {
    let mut days: Vec<&str> = all.iter().map(|r| r.day.as_str()).collect();
    days.sort_unstable();
    days.dedup();
    days
}

/// Root mean square (0 for none).
fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// Diagnosis (`SIANA_PAIRS`; docs/streaming.md, "Where they disagree"):
/// per recording day, the strides the batch's restoration moves by more
/// than 0.5 cm against those it does not (the day's own bias, the
/// control); strides under 15 cm of error.
fn print_restoration(all: &[Restored]) {
    for day in days(all) {
        let of = |moved: bool| -> Vec<&Restored> {
            all.iter()
                .filter(|r| r.day == day && r.unrestored.abs() < 0.15)
                .filter(|r| ((r.batch - r.unrestored).abs() > 0.005) == moved)
                .collect()
        };
        let (moved, still) = (of(true), of(false));
        let col =
            |v: &[&Restored], f: fn(&Restored) -> f64| v.iter().map(|r| f(r)).collect::<Vec<f64>>();
        let (b, u, st) = (
            col(&moved, |r| r.batch),
            col(&moved, |r| r.unrestored),
            col(&moved, |r| r.stream),
        );
        let moves = col(&moved, |r| r.batch - r.unrestored);
        eprintln!(
            "RESTORATION {day}: moved {} (mean move {:+.1} cm): batch without -> with RMSE {:.1} -> {:.1} cm, bias {:+.1} -> {:+.1} cm; stream RMSE {:.1} bias {:+.1} cm; unmoved {}: bias batch {:+.1} stream {:+.1} cm",
            moved.len(),
            100.0 * mean(&moves),
            100.0 * rms(&u),
            100.0 * rms(&b),
            100.0 * mean(&u),
            100.0 * mean(&b),
            100.0 * rms(&st),
            100.0 * mean(&st),
            still.len(),
            100.0 * mean(&col(&still, |r| r.batch)),
            100.0 * mean(&col(&still, |r| r.stream)),
        );
        // The moved strides by the kind of their clipped runs: at the
        // closing landing's impact only, in the swing only, both, none
        // of the stride's own (moved through a neighbour's).
        let kinds: [Kind; 4] = [
            ("impact only", |r| r.impact_rad > 0.0 && r.swing_rad == 0.0),
            ("swing only", |r| r.impact_rad == 0.0 && r.swing_rad > 0.0),
            ("both", |r| r.impact_rad > 0.0 && r.swing_rad > 0.0),
            ("neither", |r| r.impact_rad == 0.0 && r.swing_rad == 0.0),
        ];
        for (kind, is) in kinds {
            let v: Vec<&Restored> = moved.iter().copied().filter(|r| is(r)).collect();
            if v.is_empty() {
                continue;
            }
            let moves = col(&v, |r| r.batch - r.unrestored);
            // The control at the same speed: a day's bias depends on the
            // speed, and the clipped strides are its fastest. For each
            // moved stride, the mean error of the day's unmoved strides
            // within 0.15 m/s of its speed (where there are 3 or more).
            let matched: Vec<(f64, f64)> = v
                .iter()
                .filter_map(|r| {
                    let near: Vec<&&Restored> = still
                        .iter()
                        .filter(|q| (q.speed_m_s - r.speed_m_s).abs() <= 0.15)
                        .collect();
                    (near.len() >= 3).then(|| {
                        let n = near.len() as f64;
                        (
                            near.iter().map(|q| q.batch).sum::<f64>() / n,
                            near.iter().map(|q| q.stream).sum::<f64>() / n,
                        )
                    })
                })
                .collect();
            let (mb, ms): (Vec<f64>, Vec<f64>) = matched.iter().copied().unzip();
            eprintln!(
                "RESTORATION {day} {kind} speed: moved mean {:.2} m/s, unmoved mean {:.2} m/s; unmoved within 0.15 m/s of each ({} of {} matched): bias batch {:+.1} stream {:+.1} cm",
                mean(&col(&v, |r| r.speed_m_s)),
                mean(&col(&still, |r| r.speed_m_s)),
                matched.len(),
                v.len(),
                100.0 * mean(&mb),
                100.0 * mean(&ms),
            );
            eprintln!(
                "RESTORATION {day} {kind}: {} strides, mean move {:+.1} cm, bound Σb·Δt impact {:.3} swing {:.3} rad; batch without -> with bias {:+.1} -> {:+.1} cm RMSE {:.1} -> {:.1}; stream bias {:+.1} RMSE {:.1} cm",
                v.len(),
                100.0 * mean(&moves),
                mean(&col(&v, |r| r.impact_rad)),
                mean(&col(&v, |r| r.swing_rad)),
                100.0 * mean(&col(&v, |r| r.unrestored)),
                100.0 * mean(&col(&v, |r| r.batch)),
                100.0 * rms(&col(&v, |r| r.unrestored)),
                100.0 * rms(&col(&v, |r| r.batch)),
                100.0 * mean(&col(&v, |r| r.stream)),
                100.0 * rms(&col(&v, |r| r.stream)),
            );
        }
    }
}

/// Diagnosis (`SIANA_PAIRS`; issue 17 item 3): per recording day, the
/// pairs whose stride's own swing or closing landing has clipped gyro
/// readings (so a restoration acts on it) against those without, and of
/// each the pairs more than 3 cm apart (the goal's p95 line): how many,
/// and which side VICON backs there (RMSE and bias against it, the count
/// nearer). Strides under 15 cm of error without the batch's restoration,
/// as in [`print_restoration`].
fn print_causes(all: &[Restored]) {
    for day in days(all) {
        for clipped in [true, false] {
            let of: Vec<&Restored> = all
                .iter()
                .filter(|r| r.day == day && r.unrestored.abs() < 0.15)
                .filter(|r| (r.impact_rad + r.swing_rad > 0.0) == clipped)
                .collect();
            let apart: Vec<&Restored> = of
                .iter()
                .copied()
                .filter(|r| (r.batch - r.stream).abs() > 0.03)
                .collect();
            let col = |v: &[&Restored], f: fn(&Restored) -> f64| -> Vec<f64> {
                v.iter().map(|r| f(r)).collect()
            };
            let nearer = apart
                .iter()
                .filter(|r| r.batch.abs() < r.stream.abs())
                .count();
            eprintln!(
                "CAUSE {day} {}: {} pairs (batch RMSE {:.1} bias {:+.1}, stream RMSE {:.1} bias {:+.1} cm); over 3 cm apart {}: batch RMSE {:.1} bias {:+.1}, stream RMSE {:.1} bias {:+.1} cm, batch nearer VICON on {}",
                if clipped { "own clipped readings" } else { "no own clipped readings" },
                of.len(),
                100.0 * rms(&col(&of, |r| r.batch)),
                100.0 * mean(&col(&of, |r| r.batch)),
                100.0 * rms(&col(&of, |r| r.stream)),
                100.0 * mean(&col(&of, |r| r.stream)),
                apart.len(),
                100.0 * rms(&col(&apart, |r| r.batch)),
                100.0 * mean(&col(&apart, |r| r.batch)),
                100.0 * rms(&col(&apart, |r| r.stream)),
                100.0 * mean(&col(&apart, |r| r.stream)),
                nearer,
            );
        }
    }
}

/// Stride-length errors against the VICON reference: the reference
/// stride (mid-stance to mid-stance) is the first starting after the
/// stride's landing, within 60 % of its duration; strides both methods
/// have are compared.
fn vicon_errors(
    name: &str,
    reference: &Path,
    b: &[StrideMetrics],
    s: &[StreamStride],
    (mid, off, runs, gyr): (
        &[StrideMetrics],
        &[StrideMetrics],
        &[ClipRun],
        &[siana_core::math::Vec3],
    ),
    fs: f64,
    (out, restoration): (&mut (Vec<f64>, Vec<f64>), &mut Vec<Restored>),
) {
    let landings: Vec<f64> = b
        .iter()
        .map(|m| m.start_s)
        .chain(b.last().map(|m| m.end_s))
        .collect();
    let text = std::fs::read_to_string(reference).unwrap();
    let refs: Vec<(f64, f64)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], v[4])
        })
        .collect();
    let find = |m: &StrideMetrics| {
        refs.iter()
            .find(|(start, _)| *start > m.start_s && *start < m.start_s + 0.6 * m.stride_time_s)
            .map(|r| r.1)
    };
    for (m, x) in pair(b, s, 0.1) {
        if let (Some(rb), Some(rs)) = (find(m), find(&x.metrics)) {
            out.0.push(m.stride_length_m - rb);
            out.1.push(x.metrics.stride_length_m - rs);
            // The batch twin without its restoration, at the same landing.
            let unrestored = off
                .iter()
                .find(|q| (q.start_s - m.start_s).abs() < 0.5 / fs)
                .and_then(|q| find(q).map(|r| q.stride_length_m - r));
            // (With the placebo, only the trials that did not clip.)
            let placebo = std::env::var_os("SIANA_TWIN_PLACEBO").is_some();
            if let Some(e) = unrestored.filter(|_| !placebo || runs.is_empty()) {
                let (impact_rad, swing_rad) = stride_clips(m, runs, &landings);
                restoration.push(Restored {
                    impact_rad,
                    swing_rad,
                    speed_m_s: m.mean_speed_m_s,
                    day: name.get(..10).unwrap_or(name).to_string(),
                    batch: m.stride_length_m - rb,
                    unrestored: e,
                    stream: x.metrics.stride_length_m - rs,
                });
            }
            // The pairs that disagree most, with which side VICON backs.
            let y = &x.metrics;
            if std::env::var_os("SIANA_PAIRS").is_some() {
                // And the swing's rotation (toe-off to the closing
                // landing): its peak |ω| (rad/s) and ∫|ω| dt (rad), the
                // batch without its restoration (NaN if unpaired), the
                // stride's speed (m/s) and its clipped runs' bound (rad).
                let toe_off = m.start_s + m.stance_time_s.unwrap_or(0.0);
                let swing = (toe_off * fs).round() as usize..(m.end_s * fs).round() as usize;
                let rates: Vec<f64> = gyr
                    .get(swing)
                    .unwrap_or_default()
                    .iter()
                    .map(|w| w.norm())
                    .collect();
                let (impact, swing) = stride_clips(m, runs, &landings);
                eprintln!(
                    "PAIR {name} {:.3} {:.4} {:.4} {:.2} {:.3} {:.4} {:.3} {:.3}",
                    m.start_s,
                    m.stride_length_m - rb,
                    y.stride_length_m - rs,
                    rates.iter().copied().fold(0.0, f64::max),
                    rates.iter().sum::<f64>() / fs,
                    unrestored.unwrap_or(f64::NAN),
                    m.mean_speed_m_s,
                    impact + swing
                );
            }
            if (y.stride_length_m - m.stride_length_m).abs() > 0.03 {
                eprintln!(
                    "DISAGREE {name} {:.2} s: Δ {:+.3} m; vs VICON batch {:+.3} stream {:+.3}; \
                     Δ landing {:+.0} ms, Δ end {:+.0} ms, Δ stance {:+.0} ms; speed {:.2} m/s; \
                     stride {:.2} s",
                    m.start_s,
                    y.stride_length_m - m.stride_length_m,
                    m.stride_length_m - rb,
                    y.stride_length_m - rs,
                    1e3 * (y.start_s - m.start_s),
                    1e3 * (y.end_s - m.end_s),
                    1e3 * y
                        .stance_time_s
                        .zip(m.stance_time_s)
                        .map_or(f64::NAN, |(c, a)| c - a),
                    m.mean_speed_m_s,
                    m.stride_time_s
                );
                // Where each side read the stride (its mid-stance
                // instants: the batch's with the mid-stance boundary).
                let i = b.iter().position(|q| std::ptr::eq(q, m));
                if let (Some(bm), Some((sa, sb))) = (i.and_then(|i| mid.get(i)), x.mid_stances) {
                    eprintln!(
                        "  MID {name} batch {:.0}..{:.0} stream {sa}..{sb} (Δ {:+.0}, {:+.0} samples)",
                        bm.start_s * fs,
                        bm.end_s * fs,
                        sa as f64 - bm.start_s * fs,
                        sb as f64 - bm.end_s * fs
                    );
                }
            }
        }
    }
}

/// Diagnosis (`SIANA_PAIRS`): when and from what the stream calibrated.
fn print_calibration(name: &str, series: &siana_core::sensor::ImuSeries) {
    let settings =
        siana_core::stream::StreamSettings::new(common::stream::local_frame(series.sample_rate_hz));
    let Ok(mut a) = siana_core::stream::StreamAnalyzer::<DEFAULT_HISTORY>::new(&settings) else {
        return;
    };
    for (k, (x, w)) in series.acc_m_s2.iter().zip(&series.gyr_rad_s).enumerate() {
        let _ = a.push(x.0.map(|v| v as f32), w.0.map(|v| v as f32));
        if let (true, Some(r)) = (a.is_calibrated(), a.rest()) {
            let fs = series.sample_rate_hz;
            eprintln!(
                "CALIBRATED {name} at {:.2} s from {} {:.2}..{:.2} s",
                k as f64 / fs,
                if r.gait {
                    "the gait, its stance"
                } else {
                    "a rest"
                },
                r.start as f64 / fs,
                r.end as f64 / fs
            );
            return;
        }
    }
    eprintln!("CALIBRATED {name}: never");
}

#[test]
fn stream_agrees_with_batch_on_the_shared_recordings() {
    let Some(dir) = data_dir_or_skip("stream/batch agreement on shared data") else {
        return;
    };
    let mut vicon = (Vec::new(), Vec::new());
    let mut restoration = Vec::new();
    let mut left_diffs: [std::collections::BTreeMap<i64, usize>; 2] = Default::default();
    let (mut walking, mut other, mut gaitmap) = (
        Agreement::default(),
        Agreement::default(),
        Agreement::default(),
    );
    // Strides of the default batch (with the swing classification), for
    // the record: the stream matches its twin without it.
    let mut default_counts = [(0, 0); 2];
    for trial in pyshoe_trials(&dir) {
        let series = load(&trial, &SensorFrameSettings::PYSHOE);
        let name = trial.file_stem().unwrap().to_string_lossy().into_owned();
        // The stream as in the product: with the calibration from the gait
        // (`StreamSettings::gait_calibration`, on by default; tested in
        // stream_no_rest.rs). Only 2018-02-22-10-09-36 (crawling, no still
        // run: the batch's fallback rest at 23.6 s) uses it; `SIANA_PAIRS`
        // prints when each trial without a reference calibrated.
        let (s, stream_summary) = stream(&series);
        if std::env::var_os("SIANA_PAIRS").is_some() && pyshoe_reference(&trial).is_none() {
            print_calibration(&name, &series);
        }
        let analysis = batch(&series);
        let own_rest = analysis.as_ref().is_some_and(|a| {
            matches!(
                a.calibration.rest_source,
                siana_core::pipeline::RestSource::Fallback | siana_core::pipeline::RestSource::Gait
            )
        });
        if let Some(a) = &analysis {
            eprintln!("CLIPPED {name}: {} gyro readings", a.clipped_gyro_samples);
            // Left landings (step_count − stride_count), stream − batch:
            // the batch also counts one after the last right landing
            // (docs/streaming.md, row "Cycle events"), the stream not.
            let left =
                |x: &siana_core::metrics::Summary| x.step_count as i64 - x.stride_count as i64;
            let d = left(&stream_summary) - left(&a.summary);
            *left_diffs[usize::from(pyshoe_reference(&trial).is_none())]
                .entry(d)
                .or_insert(0) += 1;
        }
        let b = analysis.map(|a| a.strides).unwrap_or_default();
        walking.skip_rotation = own_rest;
        other.skip_rotation = own_rest;
        let d = batch_default(&series).map_or(0, |a| a.strides.len());
        let c = &mut default_counts[usize::from(pyshoe_reference(&trial).is_none())];
        *c = (c.0 + d, c.1 + s.len());
        match pyshoe_reference(&trial) {
            Some(r) => {
                let mid = if std::env::var_os("SIANA_PAIRS").is_some() {
                    batch_mid_stance(&series)
                        .map(|a| a.strides)
                        .unwrap_or_default()
                } else {
                    Vec::new()
                };
                let off = if std::env::var_os("SIANA_PAIRS").is_some() {
                    batch_without_restoration(&series)
                        .map(|a| a.strides)
                        .unwrap_or_default()
                } else {
                    Vec::new()
                };
                let runs = if std::env::var_os("SIANA_PAIRS").is_some() {
                    clip_runs(&series)
                } else {
                    Vec::new()
                };
                vicon_errors(
                    &name,
                    &r,
                    &b,
                    &s,
                    (&mid, &off, &runs, &series.gyr_rad_s),
                    200.0,
                    (&mut vicon, &mut restoration),
                );
                walking.add(&name, &b, &s, 200.0)
            }
            None => other.add(&name, &b, &s, 200.0),
        }
    }
    for foot in ["left_foot", "right_foot"] {
        let path = dir.join("gaitmap-walk").join(format!("{foot}.csv"));
        let series = load(&path, &SensorFrameSettings::GAITMAP);
        let (s, _) = stream(&series);
        let b = batch(&series).map(|a| a.strides).unwrap_or_default();
        gaitmap.add(foot, &b, &s, 204.8);
    }
    walking.print("pyshoe walking/jogging (with reference)");
    print_restoration(&restoration);
    print_causes(&restoration);
    eprintln!(
        "LEFT LANDINGS stream − batch (count of trials): pyshoe with reference {:?}, without {:?}",
        left_diffs[0], left_diffs[1]
    );
    other.print("pyshoe other (no reference)");
    eprintln!(
        "DEFAULT BATCH (swing classification on) strides / stream strides: pyshoe with reference {} / {}, without {} / {}",
        default_counts[0].0, default_counts[0].1, default_counts[1].0, default_counts[1].1
    );
    // The classification drops steps in place: on the crawling/shuffling
    // trials the default batch counts fewer strides than its twin.
    if other.trials > 0 {
        assert!(
            default_counts[1].0 < other.batch_strides,
            "{default_counts:?}"
        );
    }
    gaitmap.print("gaitmap both feet");
    walking.print_rotation("pyshoe walking/jogging (with reference)");
    gaitmap.print_rotation("gaitmap both feet");
    walking.print_dynamics("pyshoe walking/jogging (with reference)");
    // The same events give the same running dynamics (one function, the
    // batch's, reads them): within 1 % (issue 19). Checked here, where the
    // two drivers put 39 strides' events on the same samples; on the
    // simulator they differ by a sample on nearly every stride (one pair
    // at most), so there it is checked where there are any.
    assert!(
        walking.dynamics_same_events.len() >= 20,
        "{} same-event pairs",
        walking.dynamics_same_events.len()
    );
    assert!(quantile(&walking.dynamics_same_events, 1.0) < 0.01);
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    eprintln!(
        "ACCURACY pyshoe stride length vs VICON (strides both methods read): RMSE batch {:.3} m, stream {:.3} m; bias batch {:+.3} m, stream {:+.3} m; median |error| batch {:.3} m, stream {:.3} m (n {})",
        rms(&vicon.0),
        rms(&vicon.1),
        mean(&vicon.0),
        mean(&vicon.1),
        quantile(&vicon.0, 0.5),
        quantile(&vicon.1, 0.5),
        vicon.0.len()
    );
    if walking.trials == 0 {
        return;
    }
    // Stride count: equal, or ±1 where one side reads one gait cycle
    // differently (a turn, the first cycle after the rest, the last
    // before the end: the stream decides a cycle's gait from the previous
    // cycle and cannot calibrate from a rest at the end).
    assert!(walking.max_count_diff() <= 1, "{:?}", walking.count_diffs);
    assert_eq!(gaitmap.max_count_diff(), 0, "{:?}", gaitmap.count_diffs);
    // Crawling/shuffling trials (no reference): the stream reads at most
    // three strides more than the batch on a trial (where the batch reads
    // a stop or a shuffle, strides of 1.1-6.4 s, as fewer strides: +3 on
    // 2018-02-09-11-29-43, +2 on 2017-11-22-11-28-03; 150 against 145 in
    // all; no reference says which is right; the bound is the measured
    // count), and fewer only by the batch's strides that begin
    // before the stream's first (the stream cannot read a stride before it
    // is calibrated: on 2018-02-22-10-09-36 the gait calibration's first
    // two 2.7 s buffers hold too few strides at rest, the third, from
    // 5.4 s, calibrates it at 8.1 s and is replayed; the batch's three
    // strides from 1.9 to 5.5 s are lost, 11 against 14), within one.
    for &(batch_n, stream_n, before) in &other.others_counts {
        assert!(stream_n <= batch_n + 3, "{:?}", other.others_counts);
        assert!(
            stream_n + before + 1 >= batch_n,
            "{:?}",
            other.others_counts
        );
    }
    // 97 % of the strides pair within 0.1 s of landing.
    assert!(walking.paired as f64 >= 0.97 * walking.batch_strides as f64);
    // Landings: the causal filter's delay is compensated at 2 Hz; what
    // remains is its phase distortion at a zero crossing (≤ 1 sample) and
    // the walking/running rule of a cycle where the gait changes: the
    // median is exact, the 95th percentile within the 30–50 ms slap lobe.
    assert!(quantile(&walking.start, 0.5) <= 0.005);
    assert!(quantile(&walking.start, 0.95) <= 0.040);
    // Stride length (issue 17's goal: median 1 cm, p95 3 cm). Walking
    // with a flat foot: both pin zero velocity over the still samples, so
    // only the smoother versus the de-drift differ (gaitmap measured 2.0 cm
    // p95; PyShoe 2017-11-22, walking, 2.9 cm). Jogging (PyShoe
    // 2017-11-27): the foot is not still at mid-stance, σ_v = lever·ω ≈
    // 0.1 m × 2.5 rad/s = 0.25 m/s, which the batch weighs softly and the
    // stream pins at the instant, a difference of up to σ_v·T/2 ≈ 0.1 m
    // over a 0.75 s stride; both correct the tilt at every stance, the
    // batch at every stance sample, the stream once at its pin
    // (`strides::stance_tilt`); and where the gyroscope clipped the two
    // restore the lost rotation differently (docs/streaming.md "Where
    // they disagree"). Bounds: measured 0.96 cm median (the goal itself),
    // 5.19 cm p95 (a margin of 9 %, as before the stance tilt update's
    // 5.57 cm under 0.061; gaitmap 2.03 cm p95, 13 %).
    assert!(quantile(&gaitmap.length, 0.95) <= 0.023);
    assert!(quantile(&walking.length, 0.5) <= 0.010);
    assert!(quantile(&walking.length, 0.95) <= 0.057);
    // Latency (issue 7) on walking/jogging: within one stride + 0.5 s.
    assert!(walking.latency_excess.iter().all(|&e| e <= 0.0));
    assert!(gaitmap.latency_excess.iter().all(|&e| e <= 0.0));
    // Against VICON the typical stride is as good as the batch's.
    assert!(quantile(&vicon.1, 0.5) <= quantile(&vicon.0, 0.5) + 0.01);
    for a in [&walking, &gaitmap] {
        stance_rotation_agrees(a);
    }
    // Turning: both read the heading of each stride's displacement, from
    // different trajectories (strapdown pinned at the mid-stances against
    // the smoothed ESKF), so the stride-length differences above turn into
    // heading differences; bounds: the measured values with a margin.
    assert!(quantile(&walking.turning, 0.5) <= 1.5);
    assert!(quantile(&walking.turning, 0.95) <= 6.0);
    assert!(quantile(&gaitmap.turning, 0.95) <= 3.0);
}

/// The stance rotation of a stance both read. Pronation: the same ω_y
/// samples (the stream's 2 mrad/s quantum = 0.11 °/s, its identity K_ω
/// against the batch's fitted one, ≲ 1 % of a 500 °/s peak). Strike
/// angle: the stream integrates the events' 20 Hz ω_x, in the calibrated
/// sensor frame (not levelled), where the batch integrates the raw
/// levelled rate; the low-pass spreads the slap's rotation over ±12 ms
/// (one 20 Hz half-period), ≈ 3° at a 5 rad/s slap, ≈ 7° at 10 rad/s.
/// The bounds are the values measured at this commit (docs/streaming.md)
/// with a margin of about 10 %, the mechanism saying why they are not 0.
/// A stance whose samples left the stream's history loses its metrics
/// (checked where counted: only stances that began more than the history
/// before their stride was emitted, i.e. stops).
fn stance_rotation_agrees(a: &Agreement) {
    assert!(a.strike.len() >= 40, "{} same-stance pairs", a.strike.len());
    assert!(quantile(&a.strike, 0.5) <= 2.0);
    assert!(quantile(&a.strike, 0.95) <= 3.5);
    assert!(quantile(&a.strike, 1.0) <= 10.0);
    let same = a.same_type.iter().filter(|&&x| x).count();
    assert!(same as f64 >= 0.97 * a.same_type.len() as f64);
    assert!(quantile(&a.excursion, 0.95) <= 0.1);
    assert!(quantile(&a.excursion, 1.0) <= 0.5);
    assert!(quantile(&a.peak_rate, 0.95) <= 0.5);
    assert!(quantile(&a.peak_rate, 1.0) <= 6.0);
}

#[test]
fn stream_agrees_with_batch_on_the_simulator() {
    let mut agreement = Agreement::default();
    let (mut truth_batch, mut truth_stream) = (Vec::new(), Vec::new());
    for (speed, seed, rec) in simulator_suite() {
        let (s, _) = stream(&rec.series);
        let b = batch(&rec.series).map(|a| a.strides).unwrap_or_default();
        for t in &rec.truth.strides {
            let near = |start_s: f64| (start_s - t.start_s).abs() <= 0.1;
            if let Some(m) = b.iter().find(|m| near(m.start_s)) {
                truth_batch.push(m.stride_length_m - t.stride_length_m);
            }
            if let Some(x) = s.iter().find(|x| near(x.metrics.start_s)) {
                truth_stream.push(x.metrics.stride_length_m - t.stride_length_m);
            }
        }
        agreement.add(&format!("sim {speed} m/s seed {seed}"), &b, &s, 400.0);
    }
    agreement.print("simulator");
    agreement.print_rotation("simulator");
    agreement.print_dynamics("simulator");
    // (The same-events dynamics check is the shared recordings' test: here
    // at most one stride has the same event samples in both drivers.)
    assert!(
        agreement.dynamics_same_events.is_empty()
            || quantile(&agreement.dynamics_same_events, 1.0) < 0.01
    );
    // Same strides (equal counts), every batch stride paired.
    assert_eq!(agreement.max_count_diff(), 0, "{:?}", agreement.count_diffs);
    assert_eq!(agreement.paired, agreement.batch_strides);
    // Landings within 6 samples at 400 Hz (see the shared-data test).
    assert!(quantile(&agreement.start, 0.95) <= 0.015);
    // Strides of 1–3.5 m on a noiseless-attitude simulator, the same
    // mid-stances: the 1 cm median and 3 cm p95; measured 0.1 cm,
    // 0.2 cm p95 and 0.5 cm at worst (bounds with a margin of 1–2 mm).
    assert!(quantile(&agreement.length, 0.5) <= 0.002);
    assert!(quantile(&agreement.length, 0.95) <= 0.003);
    assert!(quantile(&agreement.length, 1.0) <= 0.007);
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    eprintln!(
        "ACCURACY simulator stride length RMSE vs truth: batch {:.3} m (n {}), stream {:.3} m (n {}); bias batch {:+.4} m, stream {:+.4} m",
        rms(&truth_batch),
        truth_batch.len(),
        rms(&truth_stream),
        truth_stream.len(),
        mean(&truth_batch),
        mean(&truth_stream)
    );
    // Latency (issue 7): every stride out within one stride + 0.5 s of its end.
    assert!(agreement.latency_excess.iter().all(|&e| e <= 0.0));
    // Streaming accuracy next to the batch's: within 1 cm RMSE.
    assert!(rms(&truth_stream) <= rms(&truth_batch) + 0.01);
    // The simulator's rates are smooth at the landing (no slap spike to
    // spread): the stance rotations agree to a fraction of a degree, and
    // the headings of the same mid-stance displacements to 0.5°.
    assert!(agreement.strike.len() >= 20);
    assert!(quantile(&agreement.strike, 1.0) <= 1.0);
    assert!(agreement.same_type.iter().all(|&x| x));
    assert!(quantile(&agreement.excursion, 1.0) <= 0.1);
    assert_eq!(agreement.rotation_one_sided, 0);
}

/// A 90° left turn over three strides of a 1.5 m/s walk: the stream's
/// turning angles are the batch's stride by stride and sum to the turn
/// (the batch's own test, `siana-lab/tests/running_metrics.rs`: 5° is the
/// stride heading's noise bound).
#[test]
fn the_stream_reads_a_simulated_turn_as_the_batch() {
    use siana_lab::sim::{simulate, SimulationSettings, Turn};
    let rec = simulate(&SimulationSettings {
        speed_m_s: 1.5,
        strides: 20,
        turns: vec![Turn {
            first_stride: 8,
            strides: 3,
            angle_deg: 90.0,
        }],
        ..Default::default()
    })
    .unwrap();
    let (s, summary) = stream(&rec.series);
    let b = batch(&rec.series).unwrap();
    let total = summary.total_turning_angle_deg.unwrap();
    assert!((total - 90.0).abs() < 5.0, "{total}");
    let pairs = pair(&b.strides, &s, 0.1);
    assert!(pairs.len() + 1 >= b.strides.len());
    let mut compared = 0;
    for (m, x) in pairs {
        if let (Some(a), Some(c)) = (m.turning_angle_deg, x.metrics.turning_angle_deg) {
            assert!(
                (a - c).abs() < 1.0,
                "stride at {} s: batch {a}°, stream {c}°",
                m.start_s
            );
            compared += 1;
        }
    }
    // Every stride but the first has a turn on both sides.
    assert!(
        compared + 2 >= b.strides.len(),
        "{compared} of {}",
        b.strides.len()
    );
}
