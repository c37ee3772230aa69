//! The report's section "Uncertainty of the stride length": how well the
//! default method's `stride_length_sd_m` (the Kalman trajectory's own
//! error model, `siana_core::strides::length_sd`) covers its real errors.
//!
//! On the simulator (exact truth) an SD that is right has ≈ 68.3 % of the
//! errors within ±1 SD and ≈ 95.4 % within ±2 SD. Against PyShoe's VICON the
//! reference has errors of its own, so the share is of errors within
//! ±k √(SD² + σ_ref²), σ_ref measured on the track itself, never on our
//! errors (see [`ReferenceNoise`]).
//!
//! The filter's process noise is tuned (25× the sensor's white noise, for
//! vibration, impacts and scale error) and the model has no systematic
//! errors, so the raw SD need not be calibrated. The section states the
//! raw coverage and one scale, chosen on the simulator alone (the factor
//! that puts 68.3 % of the simulator's errors within ±1 scaled SD), and
//! judges it on every PyShoe recording day and on the simulator's ±2 SD.

use std::collections::BTreeMap;
use std::fmt::Write;

use siana_lab::eval::{AnalysisJson, Evaluation, Reference};

/// ±1 SD of a normal distribution holds this share.
pub const ONE_SIGMA: f64 = 0.682_689;
/// ±2 SD.
pub const TWO_SIGMA: f64 = 0.954_500;

/// One matched stride: our error against the reference and our SD.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdPair {
    /// Detected − reference stride length, m.
    pub error_m: f64,
    pub sd_m: f64,
    /// The reference's mean speed (or the simulator's nominal speed), m/s.
    pub speed_m_s: f64,
    /// Our stride length, m.
    pub length_m: f64,
}

/// The matched strides of one analysis with an SD and a reference length.
pub fn sd_pairs(
    analysis: &AnalysisJson,
    evaluation: &Evaluation,
    reference: &Reference,
    keep: impl Fn(usize) -> bool,
    speed_of: impl Fn(usize) -> Option<f64>,
) -> Vec<(usize, usize, SdPair)> {
    evaluation
        .strides
        .pairs
        .iter()
        .filter(|p| keep(p.reference_index))
        .filter_map(|p| {
            let d = analysis.strides.get(p.detected_index)?;
            let r = reference.strides.get(p.reference_index)?;
            Some((
                p.detected_index,
                p.reference_index,
                SdPair {
                    error_m: d.stride_length_m? - r.record.stride_length_m?,
                    sd_m: d.stride_length_sd_m?,
                    speed_m_s: speed_of(p.reference_index)?,
                    length_m: d.stride_length_m?,
                },
            ))
        })
        .collect()
}

/// A PyShoe stride with what moves its reference length away from the
/// length of our interval at the accelerometer (each measured on the track).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealPair {
    pub pair: SdPair,
    /// The change of the reference length when the track is moved from the
    /// marker to the accelerometer (`lever::length_changes`, the arm fitted
    /// on the trial's other strides), m.
    pub lever_m: Option<f64>,
    /// The track's horizontal displacement between our two mid-stance
    /// instants minus that between the reference's, m: the reference and
    /// we read the (rolling) foot at different instants of its stances.
    pub instants_m: Option<f64>,
}

/// The track's noise: the white noise of its horizontal position over a
/// still second, per trial, m.
#[derive(Debug, Clone, Default)]
pub struct ReferenceNoise {
    pub point_sd_m: Vec<f64>,
}

/// What the section reads.
#[derive(Debug, Clone, Default)]
pub struct UncertaintyInputs {
    pub simulator: Vec<SdPair>,
    /// PyShoe strides without a VICON hold, by recording day.
    pub real: BTreeMap<String, Vec<RealPair>>,
    pub noise: ReferenceNoise,
    /// The simulator sweep's strides with their recording's factor levels
    /// (`--sweep N`; empty without it).
    pub sweep: Vec<(Vec<(&'static str, &'static str)>, SdPair)>,
    /// The sweep's factors and their levels, in the order the rows take
    /// (`sweep::FACTORS`, set with `sweep`: given, so this module does not
    /// import the sweep, which imports it).
    pub sweep_factors: &'static [(&'static str, &'static [&'static str])],
}

fn rms(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    (n > 0).then(|| (s / n as f64).sqrt())
}

fn median(v: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    (!v.is_empty()).then(|| v[v.len() / 2])
}

/// Share of `|e| ≤ k σ`.
fn share(v: &[(f64, f64)], k: f64) -> Option<f64> {
    (!v.is_empty())
        .then(|| v.iter().filter(|(e, s)| e.abs() <= k * s).count() as f64 / v.len() as f64)
}

/// The factor `c` with a share [`ONE_SIGMA`] of `|e| ≤ c σ` (the 68.3rd
/// percentile of `|e| / σ`).
pub fn scale_for_one_sigma(v: &[(f64, f64)]) -> Option<f64> {
    let mut z: Vec<f64> = v
        .iter()
        .filter(|(_, s)| *s > 0.0)
        .map(|(e, s)| e.abs() / s)
        .collect();
    if z.is_empty() {
        return None;
    }
    z.sort_by(f64::total_cmp);
    let at = ((ONE_SIGMA * z.len() as f64).ceil() as usize).clamp(1, z.len()) - 1;
    Some(z[at])
}

/// The PyShoe recording day the real-data scale is chosen on: 2017-11-27,
/// the day with walking and the most jogging strides (2017-11-22 is
/// walking, 2017-12-15 has 67 strides); it is judged on the other two.
pub const SCALE_DAY: &str = "2017-11-27";

/// The factor `c` with a share [`ONE_SIGMA`] of `|e| ≤ √((c σ)² + σ_ref²)`
/// (bisection: the share grows with c), `None` if no c ≤ 100 reaches it or
/// σ_ref alone does.
pub fn scale_with_reference(v: &[SdPair], sigma_ref_m: f64) -> Option<f64> {
    let covered = |c: f64| {
        let within = v
            .iter()
            .filter(|p| p.error_m.abs() <= ((c * p.sd_m).powi(2) + sigma_ref_m.powi(2)).sqrt())
            .count();
        within as f64 / v.len() as f64
    };
    if v.is_empty() || covered(0.0) >= ONE_SIGMA || covered(100.0) < ONE_SIGMA {
        return None;
    }
    let (mut lo, mut hi) = (0.0, 100.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if covered(mid) >= ONE_SIGMA {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// The two-term model `σ² = (c SD)² + (ρ L)²`: the filter's SD scaled,
/// plus an error in proportion to the stride length L (what a scale-like
/// error, not in the filter's model, gives). `(c, ρ)` by maximum likelihood
/// of normal errors, `Σ ln σ² + e²/σ²` minimised over a grid (c 0.05–5 in
/// 0.05, ρ 0–5 % in 0.01 %).
pub fn fit_scale_and_proportion(v: &[SdPair]) -> Option<(f64, f64)> {
    let cost = |c: f64, rho: f64| -> f64 {
        v.iter()
            .map(|p| {
                let var = (c * p.sd_m).powi(2) + (rho * p.length_m).powi(2);
                var.ln() + p.error_m * p.error_m / var
            })
            .sum()
    };
    let mut best: Option<(f64, f64, f64)> = None;
    for i in 1..=100 {
        for j in 0..=500 {
            let (c, rho) = (0.05 * i as f64, 0.0001 * j as f64);
            let k = cost(c, rho);
            if k.is_finite() && best.is_none_or(|b| k < b.0) {
                best = Some((k, c, rho));
            }
        }
    }
    best.filter(|_| !v.is_empty()).map(|(_, c, rho)| (c, rho))
}

fn pct(v: Option<f64>) -> String {
    v.map_or("—".into(), |x| format!("{:.1} %", 100.0 * x))
}

fn cm(v: Option<f64>) -> String {
    v.map_or("—".into(), |x| format!("{:.2}", 100.0 * x))
}

/// Speed bins of the tables, m/s.
const SPEED_BINS: [(f64, f64, &str); 4] = [
    (0.0, 1.5, "< 1.5 m/s"),
    (1.5, 2.5, "1.5–2.5 m/s"),
    (2.5, 3.5, "2.5–3.5 m/s"),
    (3.5, f64::INFINITY, "≥ 3.5 m/s"),
];

impl UncertaintyInputs {
    /// σ_ref's parts, m: the lever arm's, the instants', the track noise's
    /// (two ends), and their root sum of squares.
    pub fn reference_sigma(&self) -> (Option<f64>, Option<f64>, Option<f64>, Option<f64>) {
        let all = || self.real.values().flatten();
        let lever = rms(all().filter_map(|p| p.lever_m));
        let instants = rms(all().filter_map(|p| p.instants_m));
        // The median trial's: a few tracks jump in their first second.
        let point = median(&self.noise.point_sd_m).map(|s| s * 2f64.sqrt());
        let total = [lever, instants, point]
            .iter()
            .flatten()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt();
        (lever, instants, point, Some(total).filter(|t| *t > 0.0))
    }

    /// The section's markdown.
    pub fn markdown(&self) -> String {
        let mut o = String::new();
        let _ = writeln!(o, "\n## Uncertainty of the stride length\n");
        let _ = writeln!(
            o,
            "Each stride of the default method has `stride_length_sd_m`: the standard deviation of its length from the Kalman trajectory's error model, the covariance of the position increment between the stride's two mid-stances given every stance update up to the end of the stance after it (`crates/siana-core/src/strides/length_sd.rs`). An SD that is right has 68.3 % of the errors within ±1 SD and 95.4 % within ±2 SD. The model knows only white noise (the process noise is tuned: 25× the accelerometer's white noise) and none of the systematic errors (pivot height, scale, a heel's roll), so the raw SD is checked, and one scale for it is chosen **on the simulator alone** and judged on every PyShoe recording day (`crates/xtask/src/uncertainty.rs`).\n"
        );
        // Simulator.
        let sim: Vec<(f64, f64)> = self.simulator.iter().map(|p| (p.error_m, p.sd_m)).collect();
        let scale = scale_for_one_sigma(&sim);
        let _ = writeln!(
            o,
            "### Simulator (exact truth; the report's suite, strides landing to landing)\n"
        );
        let _ = writeln!(
            o,
            "| speed | n | RMS error cm | RMS SD cm | within ±1 SD | within ±2 SD | within ±1 scaled SD | within ±2 scaled SD |"
        );
        let _ = writeln!(o, "|---|---|---|---|---|---|---|---|");
        let c = scale.unwrap_or(1.0);
        let mut by_speed: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
        for p in &self.simulator {
            by_speed
                .entry(format!("{:.1} m/s", p.speed_m_s))
                .or_default()
                .push((p.error_m, p.sd_m));
        }
        let row = |o: &mut String, label: &str, v: &[(f64, f64)], c: f64| {
            let scaled: Vec<(f64, f64)> = v.iter().map(|&(e, s)| (e, c * s)).collect();
            let _ = writeln!(
                o,
                "| {label} | {} | {} | {} | {} | {} | {} | {} |",
                v.len(),
                cm(rms(v.iter().map(|p| p.0))),
                cm(rms(v.iter().map(|p| p.1))),
                pct(share(v, 1.0)),
                pct(share(v, 2.0)),
                pct(share(&scaled, 1.0)),
                pct(share(&scaled, 2.0)),
            );
        };
        for (label, v) in &by_speed {
            row(&mut o, label, v, c);
        }
        row(&mut o, "all", &sim, c);
        let _ = writeln!(
            o,
            "\nScale chosen here: **{}** (the 68.3rd percentile of |error| / SD over the {} simulator strides above; by construction the \"all\" row holds 68.3 % within ±1 scaled SD, so only its ±2 column and the PyShoe tables below judge it).\n",
            scale.map_or("—".into(), |s| format!("{s:.2}")),
            sim.len()
        );
        if !self.sweep.is_empty() {
            let _ = writeln!(
                o,
                "The simulator sweep (section \"Simulator sweep\" below: {} strides, each factor's level marginal over the others, strides landing to landing; \"scaled\" is the suite's c above, judged on these recordings, which it was not chosen on):\n",
                self.sweep.len()
            );
            let _ = writeln!(
                o,
                "| factor | level | n | RMS error cm | RMS SD cm | within ±1 SD | within ±2 SD | within ±1 scaled SD | within ±2 scaled SD |"
            );
            let _ = writeln!(o, "|---|---|---|---|---|---|---|---|---|");
            for &(f, levels) in self.sweep_factors {
                for &l in levels {
                    let v: Vec<(f64, f64)> = self
                        .sweep
                        .iter()
                        .filter(|(ls, _)| ls.iter().any(|&(g, m)| g == f && m == l))
                        .map(|(_, p)| (p.error_m, p.sd_m))
                        .collect();
                    let scaled: Vec<(f64, f64)> = v.iter().map(|&(e, s)| (e, c * s)).collect();
                    let _ = writeln!(
                        o,
                        "| {f} | {l} | {} | {} | {} | {} | {} | {} | {} |",
                        v.len(),
                        cm(rms(v.iter().map(|p| p.0))),
                        cm(rms(v.iter().map(|p| p.1))),
                        pct(share(&v, 1.0)),
                        pct(share(&v, 2.0)),
                        pct(share(&scaled, 1.0)),
                        pct(share(&scaled, 2.0)),
                    );
                }
            }
            let _ = writeln!(o);
        }
        // PyShoe.
        let (lever, instants, point, sigma_ref) = self.reference_sigma();
        let _ = writeln!(
            o,
            "### PyShoe VICON (strides without a VICON hold, mid-stance to mid-stance)\n"
        );
        let _ = writeln!(
            o,
            "The reference is not the length we estimate. Its own uncertainty σ_ref, measured on the track and never on our errors: (1) the **lever arm** — the track follows the marker body's origin, ≈ 3 cm forward and 4 cm above the accelerometer (section \"Targets\", lever-arm fit); a rigid offset cancels in a displacement except where the foot's attitude differs between the two mid-stances (turns, a tilted stance), and moving the track to the accelerometer changes the reference length by an RMS **{} cm** (`lever::length_changes`, each stride moved by the arm fitted on the trial's other strides); (2) the **instants** — the reference reads the track at the centres of its still periods (VICON speed < 0.35 m/s), we read the accelerometer at our mid-stances, and a rolling foot is not still: the track's displacement between our instants differs from that between the reference's by an RMS **{} cm**; (3) the **track noise** at the two ends: √2 × the white noise of its horizontal position (the RMS second difference over √6 in the first, still second of each trial; the median trial's), **{} cm**. σ_ref = √(sum of squares) = **{} cm**, one value for every stride (the parts are RMS over strides, so they describe the spread, not the stride).\n",
            cm(lever),
            cm(instants),
            cm(point),
            cm(sigma_ref)
        );
        let sr = sigma_ref.unwrap_or(0.0);
        let day_pairs: Vec<SdPair> = self
            .real
            .get(SCALE_DAY)
            .map(|v| v.iter().map(|p| p.pair).collect())
            .unwrap_or_default();
        let day_scale = scale_with_reference(&day_pairs, sr);
        let d = day_scale.unwrap_or(1.0);
        let _ = writeln!(
            o,
            "Two scales are judged: c = {} from the simulator (above), and c_d = **{}**, chosen on PyShoe day {SCALE_DAY} alone (the factor that puts 68.3 % of that day's errors within ±√((c_d·SD)² + σ_ref²); `SCALE_DAY`), so its row is not a test; the other days' rows are.\n",
            scale.map_or("—".into(), |s| format!("{s:.2}")),
            day_scale.map_or("—".into(), |s| format!("{s:.2}")),
        );
        let header = |o: &mut String, first: &str| {
            let _ = writeln!(
                o,
                "| {first} | n | RMS error cm | RMS SD cm | within ±√(SD²+σ_ref²) | ±2√(SD²+σ_ref²) | ±√((c·SD)²+σ_ref²) | ±2√((c·SD)²+σ_ref²) | ±√((c_d·SD)²+σ_ref²) | ±2√((c_d·SD)²+σ_ref²) | ±1 SD alone |"
            );
            let _ = writeln!(o, "|---|---|---|---|---|---|---|---|---|---|---|");
        };
        header(&mut o, "day");
        let real_row = |o: &mut String, label: &str, v: &[SdPair]| {
            let with_ref = |c: f64| -> Vec<(f64, f64)> {
                v.iter()
                    .map(|p| (p.error_m, ((c * p.sd_m).powi(2) + sr * sr).sqrt()))
                    .collect()
            };
            let raw: Vec<(f64, f64)> = v.iter().map(|p| (p.error_m, p.sd_m)).collect();
            let _ = writeln!(
                o,
                "| {label} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                v.len(),
                cm(rms(v.iter().map(|p| p.error_m))),
                cm(rms(v.iter().map(|p| p.sd_m))),
                pct(share(&with_ref(1.0), 1.0)),
                pct(share(&with_ref(1.0), 2.0)),
                pct(share(&with_ref(c), 1.0)),
                pct(share(&with_ref(c), 2.0)),
                pct(share(&with_ref(d), 1.0)),
                pct(share(&with_ref(d), 2.0)),
                pct(share(&raw, 1.0)),
            );
        };
        let mut all = Vec::new();
        for (day, v) in &self.real {
            let pairs: Vec<SdPair> = v.iter().map(|p| p.pair).collect();
            real_row(&mut o, day, &pairs);
            all.extend(pairs);
        }
        real_row(&mut o, "all days", &all);
        let _ = writeln!(o, "\nBy speed (all days):\n");
        header(&mut o, "reference speed");
        for (lo, hi, label) in SPEED_BINS {
            let v: Vec<SdPair> = all
                .iter()
                .filter(|p| lo <= p.speed_m_s && p.speed_m_s < hi)
                .copied()
                .collect();
            if !v.is_empty() {
                real_row(&mut o, label, &v);
            }
        }
        // The two-term model, chosen on the simulator, judged on PyShoe.
        if let Some((c2, rho)) = fit_scale_and_proportion(&self.simulator) {
            let _ = writeln!(
                o,
                "\n#### A length-proportional term\n\nσ² = (c₂·SD)² + (ρ·L)², L the stride length: the filter's SD scaled plus an error in proportion to the length (a scale-like error, which the filter does not model), c₂ = **{c2:.2}** and ρ = **{:.2} %** by maximum likelihood on the simulator's strides alone (`fit_scale_and_proportion`), then judged on PyShoe with σ_ref added (√(σ² + σ_ref²)). Not applied to `stride_length_sd_m`.\n",
                100.0 * rho
            );
            let _ = writeln!(
                o,
                "| strides | n | RMS error cm | RMS σ cm | within ±1σ | within ±2σ |"
            );
            let _ = writeln!(o, "|---|---|---|---|---|---|");
            let model = |p: &SdPair, r: f64| {
                ((c2 * p.sd_m).powi(2) + (rho * p.length_m).powi(2) + r * r).sqrt()
            };
            let line = |o: &mut String, label: &str, v: &[&SdPair], r: f64| {
                let z: Vec<(f64, f64)> = v.iter().map(|p| (p.error_m, model(p, r))).collect();
                let _ = writeln!(
                    o,
                    "| {label} | {} | {} | {} | {} | {} |",
                    v.len(),
                    cm(rms(v.iter().map(|p| p.error_m))),
                    cm(rms(z.iter().map(|p| p.1))),
                    pct(share(&z, 1.0)),
                    pct(share(&z, 2.0)),
                );
            };
            let mut speeds: BTreeMap<String, Vec<&SdPair>> = BTreeMap::new();
            for p in &self.simulator {
                speeds
                    .entry(format!("simulator {:.1} m/s", p.speed_m_s))
                    .or_default()
                    .push(p);
            }
            for (label, v) in &speeds {
                line(&mut o, label, v, 0.0);
            }
            for (day, v) in &self.real {
                let v: Vec<&SdPair> = v.iter().map(|p| &p.pair).collect();
                line(&mut o, &format!("PyShoe {day}"), &v, sr);
            }
            for (lo, hi, label) in SPEED_BINS {
                let v: Vec<&SdPair> = all
                    .iter()
                    .filter(|p| lo <= p.speed_m_s && p.speed_m_s < hi)
                    .collect();
                if !v.is_empty() {
                    line(&mut o, &format!("PyShoe {label}"), &v, sr);
                }
            }
        }
        // What the tables say about the SD's shape: the ratio of the RMS
        // error to the RMS SD at the slowest and the fastest simulated speed.
        let ratio =
            |v: &[(f64, f64)]| Some(rms(v.iter().map(|p| p.0))? / rms(v.iter().map(|p| p.1))?);
        let slowest = by_speed.values().next().and_then(|v| ratio(v));
        let fastest = by_speed.values().last().and_then(|v| ratio(v));
        let two = fit_scale_and_proportion(&self.simulator);
        let _ = writeln!(
            o,
            "\nReading: the SD is **not calibrated as it stands**, and a single scale cannot calibrate it across speeds. The RMS error over the RMS SD is {} at the slowest simulated speed and {} at the fastest: the model's SD hardly grows with speed while the errors do, on PyShoe as on the simulator (walking over-covered, jogging under-covered in the speed tables). What the model lacks are errors that are not white noise: on the simulator a length-proportional error (the two-term fit puts c₂ at {} and ρ at {}: the filter's SD explains almost none of the simulator's errors), on PyShoe's jogs larger ones still (clipping, the jogging stance), which a term chosen on the simulator does not cover. So `stride_length_sd_m` stays the raw model SD, documented (docs/output.md) as covering the modelled white-noise part only; a calibrated uncertainty needs an error model of the systematic errors, chosen on one dataset and judged on another, which is not done.\n",
            slowest.map_or("—".into(), |r| format!("{r:.2}")),
            fastest.map_or("—".into(), |r| format!("{r:.2}")),
            two.map_or("—".into(), |t| format!("{:.2}", t.0)),
            two.map_or("—".into(), |t| format!("{:.2} %", 100.0 * t.1)),
        );
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_one_sigma_scale_is_the_quantile_of_the_normalised_errors() {
        // |e| / σ = 1 … 100: the 68.3rd percentile is the 69th value.
        let v: Vec<(f64, f64)> = (1..=100).map(|i| (-(i as f64) * 0.02, 0.02)).collect();
        let c = scale_for_one_sigma(&v).unwrap();
        assert!((c - 69.0).abs() < 1e-9, "{c}");
        let scaled: Vec<(f64, f64)> = v.iter().map(|&(e, s)| (e, c * s)).collect();
        assert_eq!(share(&scaled, 1.0), Some(0.69));
        assert_eq!(share(&v, 10.0), Some(0.10));
        assert_eq!(scale_for_one_sigma(&[]), None);
    }
}
