//! The report's section "Uncertainty of the stride length": how well the
//! default method's `stride_length_sd_m` covers its real errors. The SD is
//! a stated sensor class's white noise (`stride_length_noise_sd_m`) and the
//! calibration errors it leaves, carried through each stride's swing as
//! consider parameters and pinned by the smoother's own gain
//! (`siana_core::strides::sensor_sd`, `length_sd`): nothing in it is
//! fitted to errors.
//!
//! On the simulator (exact truth) an SD that is right has ≈ 68.3 % of the
//! errors within ±1 SD and ≈ 95.4 % within ±2 SD — over recordings whose
//! sensors are drawn from the class ([`drawn_sensor`]); the report's suite
//! has one sensor (the simulator's default), so its coverage is that of one
//! draw. Against PyShoe's VICON the reference has errors of its own, so the
//! share is of errors within ±k √(SD² + σ_ref²), σ_ref measured on the
//! track itself, never on our errors (see [`ReferenceNoise`]).

use std::collections::BTreeMap;
use std::fmt::Write;

use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use siana_core::math::{Mat3, Vec3};
use siana_core::strides::sensor_sd::SensorErrorClass;
use siana_lab::eval::{AnalysisJson, Evaluation, Reference};
use siana_lab::sim::SensorErrors;

/// ±1 SD of a normal distribution holds this share.
pub const ONE_SIGMA: f64 = 0.682_689;
/// ±2 SD.
pub const TWO_SIGMA: f64 = 0.954_500;

/// One matched stride: our error against the reference and our SD.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdPair {
    /// Detected − reference stride length, m.
    pub error_m: f64,
    /// `stride_length_sd_m`: white noise and the sensor class combined, m.
    pub sd_m: f64,
    /// `stride_length_noise_sd_m`: the white-noise part alone (the
    /// sensor's white noise through the swing), m.
    pub noise_sd_m: f64,
    /// The reference's mean speed (or the simulator's nominal speed), m/s.
    pub speed_m_s: f64,
    /// Our stride length, m.
    pub length_m: f64,
    /// The recording the stride is from ([`recording_id`] of its trial's
    /// name; `None`: not known). Strides of one recording share its sensor
    /// and its reference's set-up, so the shares' sampling uncertainty is
    /// taken over recordings (`share_se`).
    pub recording: Option<u64>,
}

/// A recording's id for [`SdPair::recording`]: its trial's name, hashed
/// (FNV-1a; deterministic).
pub fn recording_id(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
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
                    noise_sd_m: d.stride_length_noise_sd_m?,
                    speed_m_s: speed_of(p.reference_index)?,
                    length_m: d.stride_length_m?,
                    recording: None,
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
    /// The report's simulator suite (one sensor: the simulator's default).
    pub simulator: Vec<SdPair>,
    /// The simulator with every recording's sensor errors drawn from the
    /// class the SD assumes ([`drawn_sensor`]).
    pub drawn: Vec<SdPair>,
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

/// The standard error of [`share`] with the strides' errors correlated
/// within a recording (one sensor, one set-up): the cluster (sandwich)
/// estimate over recordings, `√(R/(R − 1) Σ_r (c_r − p n_r)²) / Σ_r n_r`
/// (`c_r` of the `n_r` strides of recording r inside, `p` the share; e.g.
/// Cameron & Miller 2015, "A Practitioner's Guide to Cluster-Robust
/// Inference"). It is the binomial `√(p (1 − p) / R)` over recordings when
/// a recording's strides are all in or all out, and the binomial over
/// strides when they are independent. `None` with fewer than two
/// recordings or a stride without one.
fn share_se(v: &[(f64, f64, Option<u64>)], k: f64) -> Option<(usize, f64)> {
    let mut by: BTreeMap<u64, (f64, f64)> = BTreeMap::new();
    for &(e, s, r) in v {
        let c = by.entry(r?).or_default();
        c.0 += f64::from(u8::from(e.abs() <= k * s));
        c.1 += 1.0;
    }
    let r = by.len();
    let n: f64 = by.values().map(|c| c.1).sum();
    if r < 2 || n == 0.0 {
        return None;
    }
    let p = by.values().map(|c| c.0).sum::<f64>() / n;
    let ss: f64 = by.values().map(|c| (c.0 - p * c.1).powi(2)).sum();
    Some((r, (r as f64 / (r as f64 - 1.0) * ss).sqrt() / n))
}

/// Recordings per speed of the drawn-sensor simulator set, and strides in
/// each: 200 sensors in all (5 speeds), ≈ 1,000 strides. The strides of
/// one recording share its sensor, so the coverage is a statement about
/// the recordings' number of sensors, not the strides': few strides of
/// many sensors test the class (40 sensors of 20 strides, session 14, read
/// 92.5 % in steps of whole recordings; 200 of 6 read 88.7 % ± 2.2 %).
pub const DRAWN_SEEDS: u64 = 40;
pub const DRAWN_STRIDES: usize = 6;

/// The simulator's default sensor with its scale, cross-axis and bias
/// errors drawn from `class` (normal, one SD each; seeded): what the SD
/// assumes of a sensor, so the drawn recordings test it.
pub fn drawn_sensor(class: &SensorErrorClass, seed: u64) -> SensorErrors {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x5D_0000 + seed);
    let matrix = |rng: &mut Xoshiro256PlusPlus, scale: f64, cross: f64| {
        Mat3(core::array::from_fn(|i| {
            core::array::from_fn(|j| {
                if i == j {
                    1.0 + scale * normal(rng)
                } else {
                    cross * normal(rng)
                }
            })
        }))
    };
    let mut s = SensorErrors::default();
    s.accelerometer.matrix = matrix(&mut rng, class.acc_scale, class.acc_cross_axis);
    s.gyroscope.matrix = matrix(&mut rng, class.gyro_scale, class.gyro_cross_axis);
    let b = class.acc_bias_m_s2;
    s.accelerometer.bias = Vec3::new(
        b * normal(&mut rng),
        b * normal(&mut rng),
        b * normal(&mut rng),
    );
    s
}

/// One standard normal draw (Box–Muller).
fn normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let mut uniform = || ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let (u, v) = (uniform(), uniform());
    (-2.0 * u.ln()).sqrt() * (2.0 * core::f64::consts::PI * v).cos()
}

/// The strides by speed (tenths of m/s).
fn by_speed(v: &[SdPair]) -> BTreeMap<u64, Vec<&SdPair>> {
    let mut m: BTreeMap<u64, Vec<&SdPair>> = BTreeMap::new();
    for p in v {
        m.entry((p.speed_m_s * 10.0).round() as u64)
            .or_default()
            .push(p);
    }
    m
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
        let class = SensorErrorClass::default();
        let _ = writeln!(o, "\n## Uncertainty of the stride length\n");
        let _ = writeln!(
            o,
            "Each stride of the default method has `stride_length_sd_m` = √(noise² + sensor²), both parts the sensor's, carried through each stride's own swing, from the stance update before it to the one after, where the smoother's own fixed-point gain moves the stride by the velocity error the stance pins (`crates/siana-core/src/strides/length_sd.rs`, `sensor_sd.rs`): **noise**, `stride_length_noise_sd_m`, the sensor's white noise (the class's densities, {:.0} µg/√Hz and {:.3} °/s/√Hz) through that swing — the accelerometer's noise integrated twice and pinned, the gyroscope's tilting gravity (`SensorErrorClass::white_noise_variance`, closed form per stride); not the filter's covariance, whose process noise is 25× a sensor's white noise (a robustness tuning, not a model of the error; until session 16 it was this part) — and **sensor**, the sensor errors the in-place calibration cannot observe, carried as *consider* parameters: the accelerometer's response to forces along the levelled x and y axes (per-axis scale relative to the z scale the rest sets, cross-axis) and its bias as the rest calibration's strapdown frame leaves it (the frame turns both sensors and splits the rest's length error 0.8 offset / 0.2 scale, so a horizontal bias stays, cancelled at every stance by the filter's tilt, fixed in the global frame while the foot pitches: `sensor_sd::bias_error`, `stance_tilt`; where the gait measured the offset across gravity and the calibration subtracted it, `calibration::gait::accelerometer_offset`, the horizontal bias left is that fit's standard error, not the class's spread: `SensorErrorClass::with_measured_bias_across_gravity`), and the gyroscope's scale and cross-axis errors; their spread is a stated sensor class, the consumer MEMS IMU's data-sheet tolerances taken as one SD (accelerometer scale {:.1} %, cross-axis {:.1} %, bias {:.0} mG; gyroscope scale {:.1} %, cross-axis {:.1} %; `SensorErrorClass::CONSUMER_MEMS`). **Nothing in the SD is fitted to errors**: no scale, no term chosen on any dataset below, so every row is a test. Left out, so rows may under-cover where they matter: the stance's own motion (a rolling foot's sensor is not still where the stance update says it is), landing vibration and impacts (motion, not noise), the tilt the other sensor errors leave at the stance (each swing starts as the stance before it), and the reference's errors on real data (σ_ref, below). An SD that is right has 68.3 % of the errors within ±1 SD and 95.4 % within ±2 SD (`crates/xtask/src/uncertainty.rs`).\n",
            1e6 * class.acc_noise_m_s2_per_sqrt_hz / siana_core::sensor::STANDARD_GRAVITY_M_S2,
            class.gyro_noise_rad_s_per_sqrt_hz.to_degrees(),
            100.0 * class.acc_scale,
            100.0 * class.acc_cross_axis,
            1000.0 * class.acc_bias_m_s2 / siana_core::sensor::STANDARD_GRAVITY_M_S2,
            100.0 * class.gyro_scale,
            100.0 * class.gyro_cross_axis,
        );
        let header = |o: &mut String, first: &str, bound: &str| {
            let _ = writeln!(
                o,
                "| {first} | n | RMS error cm | RMS noise SD cm | RMS SD cm | noise alone: within ±1 {bound} | noise alone: ±2 | **within ±1 {bound}** | **±2** | recordings | SE of ±1, over recordings |"
            );
            let _ = writeln!(o, "|---|---|---|---|---|---|---|---|---|---|---|");
        };
        // One row: the noise part alone and the final bound, each with
        // σ_ref added in quadrature.
        let row = |o: &mut String, label: &str, v: &[&SdPair], sigma_ref_m: f64| {
            let bound = |sd: fn(&SdPair) -> f64| -> Vec<(f64, f64)> {
                v.iter()
                    .map(|p| (p.error_m, sd(p).hypot(sigma_ref_m)))
                    .collect()
            };
            let raw = bound(|p| p.noise_sd_m);
            let fin = bound(|p| p.sd_m);
            let clustered: Vec<(f64, f64, Option<u64>)> = v
                .iter()
                .map(|p| (p.error_m, p.sd_m.hypot(sigma_ref_m), p.recording))
                .collect();
            let se = share_se(&clustered, 1.0);
            let _ = writeln!(
                o,
                "| {label} | {} | {} | {} | {} | {} | {} | **{}** | **{}** | {} | {} |",
                v.len(),
                cm(rms(v.iter().map(|p| p.error_m))),
                cm(rms(v.iter().map(|p| p.noise_sd_m))),
                cm(rms(v.iter().map(|p| p.sd_m))),
                pct(share(&raw, 1.0)),
                pct(share(&raw, 2.0)),
                pct(share(&fin, 1.0)),
                pct(share(&fin, 2.0)),
                se.map_or("—".into(), |(r, _)| r.to_string()),
                pct(se.map(|(_, x)| x)),
            );
        };
        // Simulator, drawn sensors: the calibration test.
        let _ = writeln!(
            o,
            "### Simulator, sensors drawn from the class (exact truth; strides landing to landing)\n\nThe test of the SD as a statement about a sensor of its class: {DRAWN_SEEDS} recordings per speed, {DRAWN_STRIDES} strides each, every recording's accelerometer and gyroscope scale, cross-axis and accelerometer bias drawn from the class (normal, seeded: `drawn_sensor`), the rest of the simulator at its defaults. Strides of one recording share their sensor, so the shares' sampling uncertainty is over recordings ({} sensors in all), not strides: the last column is the ±1 share's standard error, the cluster estimate over recordings (`share_se`; for all-in-or-all-out recordings it is the binomial √(p (1 − p) / R)). A right SD reads 68.3 % to within about 2 of it.\n",
            self.drawn
                .iter()
                .filter_map(|p| p.recording)
                .collect::<std::collections::BTreeSet<_>>()
                .len()
        );
        header(&mut o, "speed", "SD");
        for (s, v) in by_speed(&self.drawn) {
            row(&mut o, &format!("{:.1} m/s", s as f64 / 10.0), &v, 0.0);
        }
        row(&mut o, "all", &self.drawn.iter().collect::<Vec<_>>(), 0.0);
        let _ = writeln!(
            o,
            "\nThe same recordings with the filter's own covariance as the noise part (the SD until session 16, measured on this set with the same sensor part): 86.3 % within ±1 SD (88.7 % before the gait-measured bias, session 15's merged code), 99.0 % within ±2."
        );
        // Simulator suite: one sensor.
        let _ = writeln!(
            o,
            "\n### Simulator, the report's suite (one sensor: the simulator's default instance of the class)\n\nEvery recording of the suite has the same sensor errors (accelerometer scale +1.0 / −0.7 / +0.6 %, gyroscope +0.5 / −0.4 / +0.4 %, `SensorErrors::default`), so its strides test one draw, not the class: an SD right for the class may over- or under-cover it.\n"
        );
        header(&mut o, "speed", "SD");
        for (s, v) in by_speed(&self.simulator) {
            row(&mut o, &format!("{:.1} m/s", s as f64 / 10.0), &v, 0.0);
        }
        row(
            &mut o,
            "all",
            &self.simulator.iter().collect::<Vec<_>>(),
            0.0,
        );
        if !self.sweep.is_empty() {
            let _ = writeln!(
                o,
                "\nThe simulator sweep (section \"Simulator sweep\" below: {} strides, each factor's level marginal over the others, strides landing to landing; the simulator's default sensor throughout):\n",
                self.sweep.len()
            );
            header(&mut o, "factor | level", "SD");
            for &(f, levels) in self.sweep_factors {
                for &l in levels {
                    let v: Vec<&SdPair> = self
                        .sweep
                        .iter()
                        .filter(|(ls, _)| ls.iter().any(|&(g, m)| g == f && m == l))
                        .map(|(_, p)| p)
                        .collect();
                    row(&mut o, &format!("{f} | {l}"), &v, 0.0);
                }
            }
        }
        // PyShoe.
        let (lever, instants, point, sigma_ref) = self.reference_sigma();
        let _ = writeln!(
            o,
            "\n### PyShoe VICON (strides without a VICON hold, mid-stance to mid-stance)\n"
        );
        let _ = writeln!(
            o,
            "The reference is not the length we estimate. Its own uncertainty σ_ref, measured on the track and never on our errors: (1) the **lever arm** — the track follows the marker body's origin, ≈ 3 cm forward and 4 cm above the accelerometer (section \"Targets\", lever-arm fit); a rigid offset cancels in a displacement except where the foot's attitude differs between the two mid-stances (turns, a tilted stance), and moving the track to the accelerometer changes the reference length by an RMS **{} cm** (`lever::length_changes`, each stride moved by the arm fitted on the trial's other strides); (2) the **instants** — the reference reads the track at the centres of its still periods (VICON speed < 0.35 m/s), we read the accelerometer at our mid-stances, and a rolling foot is not still: the track's displacement between our instants differs from that between the reference's by an RMS **{} cm**; (3) the **track noise** at the two ends: √2 × the white noise of its horizontal position (the RMS second difference over √6 in the first, still second of each trial; the median trial's), **{} cm**. σ_ref = √(sum of squares) = **{} cm**, one value for every stride (the parts are RMS over strides, so they describe the spread, not the stride). The bounds below are ±k √(SD² + σ_ref²). PyShoe's sensor is a VectorNav VN-100, factory-calibrated for bias, scale and misalignment (its user manual, \"Static (Factory) Calibration\"), so the consumer class may overstate its sensor errors: PyShoe tests the class as an upper bound.\n",
            cm(lever),
            cm(instants),
            cm(point),
            cm(sigma_ref)
        );
        let sr = sigma_ref.unwrap_or(0.0);
        header(&mut o, "day", "√(SD²+σ_ref²)");
        let mut all: Vec<&SdPair> = Vec::new();
        for (day, v) in &self.real {
            let pairs: Vec<&SdPair> = v.iter().map(|p| &p.pair).collect();
            row(&mut o, day, &pairs, sr);
            all.extend(pairs);
        }
        row(&mut o, "all days", &all, sr);
        let _ = writeln!(o, "\nBy speed (all days):\n");
        header(&mut o, "reference speed", "√(SD²+σ_ref²)");
        for (lo, hi, label) in SPEED_BINS {
            let v: Vec<&SdPair> = all
                .iter()
                .filter(|p| lo <= p.speed_m_s && p.speed_m_s < hi)
                .copied()
                .collect();
            if !v.is_empty() {
                row(&mut o, label, &v, sr);
            }
        }
        let _ = writeln!(o, "\n{}", self.reading(sr));
        o
    }

    /// The section's closing paragraph, from its numbers.
    fn reading(&self, sigma_ref_m: f64) -> String {
        let one = |v: &[&SdPair], r: f64, raw: bool| {
            let z: Vec<(f64, f64)> = v
                .iter()
                .map(|p| {
                    (
                        p.error_m,
                        (if raw { p.noise_sd_m } else { p.sd_m }).hypot(r),
                    )
                })
                .collect();
            share(&z, 1.0)
        };
        let drawn: Vec<&SdPair> = self.drawn.iter().collect();
        let days: Vec<String> = self
            .real
            .iter()
            .map(|(d, v)| {
                let v: Vec<&SdPair> = v.iter().map(|p| &p.pair).collect();
                format!(
                    "{d} {} → {}",
                    pct(one(&v, sigma_ref_m, true)),
                    pct(one(&v, sigma_ref_m, false))
                )
            })
            .collect();
        let se = share_se(
            &self
                .drawn
                .iter()
                .map(|p| (p.error_m, p.sd_m, p.recording))
                .collect::<Vec<_>>(),
            1.0,
        );
        let verdict = match (one(&drawn, 0.0, false), se) {
            (Some(p), Some((r, se))) if se > 0.0 => format!(
                " On the simulator the ±1 share is {} ± {} over {r} sensors (SE over recordings): {:+.1} SE from 68.3 %, so the SD is {}.",
                pct(Some(p)),
                pct(Some(se)),
                (p - ONE_SIGMA) / se,
                if (p - ONE_SIGMA).abs() <= 2.0 * se {
                    "right to within its sampling"
                } else if p > ONE_SIGMA {
                    "too large for its class (over-covers beyond sampling)"
                } else {
                    "too small for its class (under-covers beyond sampling)"
                }
            ),
            _ => String::new(),
        };
        format!(
            "Reading: within ±1 SD, noise part alone → final: simulator with drawn sensors {} → **{}**; PyShoe by day (with σ_ref) {}.{verdict} The noise part is a fraction of a millimetre (a sensor's white noise over a half-second swing): the SD is the sensor's calibration errors, which grow with the stride (a scale-like error: the force's and the rotation's errors integrate over the swing). Rows that over-cover (PyShoe's 2017-11-22 walks) have errors smaller than a sensor of the class would make (PyShoe's VN-100 is factory-calibrated; the suite's one sensor is a mild draw); rows that under-cover have errors the model has not got (the stance's own motion, the reference's beyond σ_ref). **Checked**, each term one at a time: the sensor part is the length's first-order change under a sensor error, run through the whole pipeline on the simulator (`crates/siana-lab/tests/sim_length_sd.rs`, 12 strides at 1.2 and 3.5 m/s, the gait's accelerometer-offset fit off to isolate the trajectory's first order; RMS measured vs predicted): a 1 % common gyroscope scale 4.52 / 1.91 mm vs 4.51 / 2.06; a 1 % scale of the accelerometer's horizontal axes 6.56 / 17.32 vs 6.49 / 16.82; the three accelerometer scales 1 % each in turn 6.09 / 14.17 vs 6.02 / 13.71 (the z scale as the strapdown frame takes it, 0.8 offset and 0.2 scale: taken whole as a scale until session 16, the model read 40 % high); the six accelerometer cross-axis terms 3.79 / 10.37 vs 3.81 / 10.28 (the z row's twice, the rest's turn adding the z column's); a 30 mG bias along each axis 5.51 / 13.04 vs 5.37 / 12.89, and with the offset fit on 4.93 / 12.87 vs 4.95 / 12.74. **Open**: the gyroscope's cross-axis terms, 1.69 mm measured vs 2.53 predicted at 1.2 m/s (the test is ignored while open), the smallest term. **PyShoe's 2017-11-22**: a 30 mG bias moves those room walks' strides by 43 mm RMS (2017-11-22-11-40-44, the offset fit off; 41 predicted: a lateral bias the turns leave uncancelled), which made the SD 3.6 cm there with session 15's bias model; but the default calibration measures that offset from the gait and subtracts it (4.2 mm left), so the SD now takes the fit's standard error for the bias across gravity where the fit is used (`SensorErrorClass::with_measured_bias_across_gravity`). The mount's tilt is not it: on the simulator the bias term reads 5.1–5.4 mm at a pitch of 0, ±16 and −26° and a roll of 3°.",
            pct(one(&drawn, 0.0, true)),
            pct(one(&drawn, 0.0, false)),
            days.join(", ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_share_counts_errors_within_k_sigma() {
        // |e| = 1 … 100 mm against σ = 20 mm: 20 within ±1σ, 40 within ±2σ.
        let v: Vec<(f64, f64)> = (1..=100).map(|i| (-(i as f64) * 0.001, 0.02)).collect();
        assert_eq!(share(&v, 1.0), Some(0.20));
        assert_eq!(share(&v, 2.0), Some(0.40));
        assert_eq!(share(&[], 1.0), None);
    }

    #[test]
    fn the_shares_error_is_over_recordings() {
        // 10 recordings of 8 strides, 4 all inside ±1σ, 6 all outside: the
        // share is 0.4 and its SE the binomial over the 10 recordings,
        // √(10/9 · (4 · 4.8² + 6 · 3.2²)) / 80 = √(0.24 / 9) (not the
        // 80 strides' √(0.24 / 80)).
        let v: Vec<(f64, f64, Option<u64>)> = (0..80u64)
            .map(|i| (if i / 8 < 4 { 0.01 } else { 0.03 }, 0.02, Some(i / 8)))
            .collect();
        let (r, se) = share_se(&v, 1.0).unwrap();
        assert_eq!(r, 10);
        assert!((se - (0.24f64 / 9.0).sqrt()).abs() < 1e-12, "{se}");
        // Independent strides, one per recording: the binomial over strides
        // with the R/(R − 1) correction.
        let w: Vec<(f64, f64, Option<u64>)> = (0..80u64)
            .map(|i| (if i % 5 < 2 { 0.01 } else { 0.03 }, 0.02, Some(i)))
            .collect();
        let (_, se) = share_se(&w, 1.0).unwrap();
        assert!((se - (0.24f64 / 79.0).sqrt()).abs() < 1e-12, "{se}");
        // A stride of no known recording: no SE.
        assert_eq!(
            share_se(&[(0.0, 1.0, None), (0.0, 1.0, Some(1))], 1.0),
            None
        );
    }

    #[test]
    fn drawn_sensors_spread_as_the_class_says() {
        // 2,000 sensors: the SD of the accelerometer's diagonal errors is
        // the class's 1 % to within sampling (1/√(2·6000) ≈ 1 % of itself;
        // 5 % allowed), and a seed repeats its sensor.
        let class = SensorErrorClass::CONSUMER_MEMS;
        let (mut s2, mut n) = (0.0, 0usize);
        for seed in 0..2000 {
            let m = drawn_sensor(&class, seed).accelerometer.matrix.0;
            for (i, row) in m.iter().enumerate() {
                s2 += (row[i] - 1.0).powi(2);
                n += 1;
            }
        }
        let sd = (s2 / n as f64).sqrt();
        assert!((sd / class.acc_scale - 1.0).abs() < 0.05, "{sd}");
        assert_eq!(drawn_sensor(&class, 7), drawn_sensor(&class, 7));
    }
}
