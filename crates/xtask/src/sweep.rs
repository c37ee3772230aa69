//! The simulator sweep of `cargo xtask accuracy`: seeded recordings whose gait,
//! shoe, mount and sensor vary in ways the gait rules were not tuned on,
//! each factor drawn independently, and the default method's errors
//! reported against each factor's levels (each marginal over the others).
//!
//! What a level is: see [`FACTORS`]. What is measured per recording, from
//! the same evaluation `siana evaluate` runs against the simulator's truth:
//! - stride length: relative error of every matched stride, %;
//! - D_o (right landing): the recording's median offset, ms (a constant
//!   offset is the detector's definition; its *spread* across recordings is
//!   what no per-device constant can remove), and gross errors: a landing
//!   more than [`GROSS_MS`] from the recording's own median offset (a
//!   landing read in mid-swing), or a true landing missed or an extra one;
//! - D_f (toe-off) and I_o (left landing): RMSE of the offsets, ms.

use std::fmt::Write as _;

use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use siana_core::metrics::StrideBoundary;
use siana_core::pipeline::Method;
use siana_core::sensor::SensorFrameSettings;
use siana_lab::eval::stats::median;
use siana_lab::eval::{evaluate, Evaluation, EvaluationSettings, Event, Metric, Reference};
use siana_lab::sim::{simulate, LandingStyle, Mounting, SimulationSettings, StrapWobble};

use crate::trials::{analysis_json_of, Trial};

/// A landing this far from its recording's median offset is a gross error,
/// ms: beyond any shift a landing's own variability explains (the
/// simulator's impact timing varies by a few ms), well short of the
/// ≈ 86 ms of a landing read in mid-swing.
pub const GROSS_MS: f64 = 40.0;

/// The factors and their levels.
pub const FACTORS: [(&str, &[&str]); 9] = [
    (
        "speed, m/s",
        &["1", "1.5", "2.5", "3.5", "4.5", "5.5", "6.5"],
    ),
    ("sample rate, Hz", &["100", "200", "400", "1000"]),
    ("gyro full scale, °/s", &["±400", "±1000", "±2000"]),
    ("mount pitch", &["0°", "−15°", "−30°"]),
    ("sensor height above the sole", &["3 cm", "6.5 cm", "10 cm"]),
    ("shoe vibration", &["30–72 Hz", "50–120 Hz", "62–150 Hz"]),
    (
        "strap",
        &[
            "tight",
            "loose 1 mm 20 Hz",
            "loose 2 mm 30 Hz",
            "loose 3 mm 40 Hz",
        ],
    ),
    ("strike", &["rear-foot", "mid-foot", "fore-foot"]),
    ("rest", &["10 s at the start", "none at either end"]),
];

/// The strike factor's levels as the simulator's landings (rear-foot: the
/// heel first).
const STRIKES: [(LandingStyle, &str); 3] = [
    (LandingStyle::Heel, "heel"),
    (LandingStyle::MidFoot, "mid-foot"),
    (LandingStyle::ForeFoot, "fore-foot"),
];
/// The index of the strike factor.
const STRIKE: usize = 7;
/// The index of the rest factor.
const REST: usize = 8;
/// The first speed level that runs (2.5 m/s; the simulator runs from 2).
const RUNNING_FROM_LEVEL: usize = 2;

/// One recording's draw: the level index of each factor.
#[derive(Debug, Clone, Copy)]
struct Draw([usize; FACTORS.len()]);

impl Draw {
    fn random(rng: &mut Xoshiro256PlusPlus) -> Draw {
        Draw(core::array::from_fn(|f| {
            (rng.next_u64() % FACTORS[f].1.len() as u64) as usize
        }))
    }

    fn settings(&self, seed: u64, strides: usize) -> SimulationSettings {
        let [speed, rate, range, pitch, height, vibration, strap, strike, rest] = self.0;
        let mut s = SimulationSettings {
            speed_m_s: [1.0, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5][speed],
            strides,
            seed,
            sample_rate_hz: [100.0, 200.0, 400.0, 1000.0][rate],
            trajectory_rate_hz: 100.0,
            vibration_frequency_scale: [0.6, 1.0, 1.25][vibration],
            strap: [
                None,
                Some((0.001, 20.0)),
                Some((0.002, 30.0)),
                Some((0.003, 40.0)),
            ][strap]
                .map(|(amplitude_m, frequency_hz)| StrapWobble {
                    amplitude_m,
                    frequency_hz,
                }),
            // Every recording, walking or running, draws its strike (a
            // fore-foot walk is toe-walking).
            landing: Some(STRIKES[strike].0),
            mounting: Mounting {
                pitch_deg: [0.0, -15.0, -30.0][pitch],
                ..Mounting::default()
            },
            ..SimulationSettings::default()
        };
        s.errors.gyroscope.range = [400.0f64, 1000.0, 2000.0][range].to_radians();
        s.foot.sensor_m.0[2] = [0.03, 0.065, 0.10][height];
        if rest == 1 {
            // As `siana simulate --no-rest` (the command below): no rest
            // and no ramp of slower strides from and to standing.
            s.no_rest();
        }
        s
    }

    /// The `siana simulate` flags that write this draw's recording (the
    /// sweep's analysis then runs `siana analyze` on it with the default
    /// method and `--mass 70`).
    fn command(&self, seed: u64, strides: usize) -> String {
        let [_, _, range, pitch, height, vibration, _, strike, rest] = self.0;
        let settings = self.settings(seed, strides);
        let mut c = format!(
            "siana simulate --out sweep --seed {seed} --strides {strides} --speed {} --rate {} \
--gyro-range {} --mount-pitch {} --sensor-height {} --vibration-scale {} --landing {}",
            settings.speed_m_s,
            settings.sample_rate_hz,
            [400, 1000, 2000][range],
            [0, -15, -30][pitch],
            [0.03, 0.065, 0.10][height],
            [0.6, 1.0, 1.25][vibration],
            STRIKES[strike].1
        );
        if let Some(w) = settings.strap {
            let _ = write!(c, " --strap {}:{}", w.amplitude_m * 1e3, w.frequency_hz);
        }
        if rest == 1 {
            c.push_str(" --no-rest");
        }
        c
    }

    fn name(&self) -> String {
        let levels: Vec<&str> = self.0.iter().zip(&FACTORS).map(|(&l, f)| f.1[l]).collect();
        levels.join(" / ")
    }
}

/// What one recording measured.
#[derive(Debug, Clone, Default)]
struct Outcome {
    /// The analysis refused the recording (the message).
    failed: Option<String>,
    /// Relative stride-length errors of the matched strides, %.
    length_errors_pct: Vec<f64>,
    /// Reference strides, and those matched.
    strides: (usize, usize),
    /// D_o offsets, ms.
    landing_offsets_ms: Vec<f64>,
    /// D_o: landings far from the median, missed or extra.
    gross: usize,
    /// D_f and I_o offsets, ms.
    toe_off_offsets_ms: Vec<f64>,
    left_offsets_ms: Vec<f64>,
    /// The matched strides' errors with their `stride_length_sd_m`
    /// ([`crate::uncertainty`]).
    sd: Vec<crate::uncertainty::SdPair>,
}

fn offsets_ms(e: &Evaluation, event: Event) -> Vec<f64> {
    e.event(event)
        .map(|ev| {
            ev.paired_values()
                .iter()
                .map(|p| 1e3 * p.difference())
                .collect()
        })
        .unwrap_or_default()
}

fn outcome(draw: &Draw, seed: u64, strides: usize) -> anyhow::Result<Outcome> {
    let settings = draw.settings(seed, strides);
    let rec = simulate(&settings)?;
    let name = format!("sweep/{seed}");
    let truth = serde_json::to_string(&rec.truth)?;
    let trial = Trial {
        name: name.clone(),
        path: name.clone().into(),
        preset: "siana",
        frame: SensorFrameSettings {
            sample_rate_hz: settings.sample_rate_hz,
            ..SensorFrameSettings::SIANA
        },
        reference: Reference::from_truth_json_str(&truth, &name)?,
    };
    // The file `siana simulate` writes, read back through the input checks
    // `siana analyze FILE --rate R` runs on it (units, gravity, range,
    // rate, axes): a recording a user's analysis would refuse fails here.
    let series = match as_analyze_reads(&rec.series, &trial.frame, &name) {
        Ok(s) => s,
        Err(e) => {
            return Ok(Outcome {
                failed: Some(format!("{e:#}")),
                strides: (rec.truth.strides.len(), 0),
                ..Outcome::default()
            })
        }
    };
    let analysis = match analysis_json_of(
        &series,
        &trial,
        Method::CycleKalman,
        StrideBoundary::InitialContact,
        Some(70.0),
    ) {
        Ok(a) => a,
        Err(e) => {
            return Ok(Outcome {
                failed: Some(format!("{e:#}")),
                strides: (rec.truth.strides.len(), 0),
                ..Outcome::default()
            })
        }
    };
    let e = evaluate(&analysis, &trial.reference, &EvaluationSettings::default())?;
    let landing = offsets_ms(&e, Event::RightInitialContact);
    let centre = median(&landing).unwrap_or(0.0);
    let counts = e
        .event(Event::RightInitialContact)
        .map(|ev| ev.detection.counts);
    let lengths: Vec<f64> = e
        .strides
        .metrics
        .iter()
        .find(|m| m.metric == Metric::StrideLengthM)
        .map(|m| {
            m.pairs
                .iter()
                .map(|p| 100.0 * p.difference() / p.reference)
                .collect()
        })
        .unwrap_or_default();
    let speed: Option<f64> = FACTORS[0].1[draw.0[0]].parse().ok();
    let sd = crate::uncertainty::sd_pairs(&analysis, &e, &trial.reference, |_| true, |_| speed);
    Ok(Outcome {
        failed: None,
        sd: sd.into_iter().map(|(_, _, p)| p).collect(),
        strides: (e.strides.reference_count, lengths.len()),
        length_errors_pct: lengths,
        gross: landing
            .iter()
            .filter(|o| (*o - centre).abs() > GROSS_MS)
            .count()
            + counts.map_or(0, |c| c.false_negatives + c.false_positives),
        landing_offsets_ms: landing,
        toe_off_offsets_ms: offsets_ms(&e, Event::RightToeOff),
        left_offsets_ms: offsets_ms(&e, Event::LeftInitialContact),
    })
}

/// `series` as `siana analyze FILE --rate R` reads the CSV file `siana
/// simulate` writes of it in `frame`: written, parsed and checked by the
/// same code (no unit, axis or preset flag given, as a user would run it).
fn as_analyze_reads(
    series: &siana_core::sensor::ImuSeries,
    frame: &SensorFrameSettings,
    name: &str,
) -> anyhow::Result<siana_core::sensor::ImuSeries> {
    let mut csv = Vec::new();
    siana_lab::sim::write_csv(&mut csv, series, frame)?;
    let raw = siana_cli::input::parse_csv(std::str::from_utf8(&csv)?, name)?;
    let flags = siana_cli::input::InputFrame {
        settings: *frame,
        preset_given: false,
        rate_given: true,
        acc_unit_given: false,
        gyro_unit_given: false,
        axes_given: false,
        axes_auto: false,
        foot: siana_cli::input::Foot::Right,
    };
    Ok(siana_cli::input::check_recording(raw, &flags, name)?.series)
}

/// The sweep's size.
#[derive(Debug, Clone, Copy)]
pub struct SweepSettings {
    pub recordings: usize,
    pub strides: usize,
    pub seed: u64,
    /// The rest factor's level for every recording (an index into its
    /// levels), or `None` to draw it like the others.
    pub rest: Option<usize>,
}

impl SweepSettings {
    /// The simulator's seed of the sweep's `i`-th recording.
    fn recording_seed(&self, i: usize) -> u64 {
        self.seed * 1000 + i as u64
    }
}

impl Default for SweepSettings {
    fn default() -> Self {
        SweepSettings {
            recordings: 240,
            strides: 16,
            seed: 2026,
            rest: None,
        }
    }
}

/// The recordings of the sweep with what each measured.
pub struct Sweep {
    settings: SweepSettings,
    runs: Vec<(Draw, Outcome)>,
}

impl Sweep {
    /// Each matched stride's error and SD with its recording's level of
    /// every factor `(factor, level)`.
    pub fn sd_pairs(
        &self,
    ) -> Vec<(
        Vec<(&'static str, &'static str)>,
        crate::uncertainty::SdPair,
    )> {
        self.runs
            .iter()
            .flat_map(|(draw, outcome)| {
                let levels: Vec<(&'static str, &'static str)> = draw
                    .0
                    .iter()
                    .zip(&FACTORS)
                    .map(|(&l, f)| (f.0, f.1[l]))
                    .collect();
                outcome.sd.iter().map(move |p| (levels.clone(), *p))
            })
            .collect()
    }
}

/// Runs the sweep; `progress(done, total)` after each recording.
pub fn run(
    settings: &SweepSettings,
    mut progress: impl FnMut(usize, usize),
) -> anyhow::Result<Sweep> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(settings.seed);
    let mut runs = Vec::with_capacity(settings.recordings);
    for i in 0..settings.recordings {
        let mut draw = Draw::random(&mut rng);
        if let Some(rest) = settings.rest {
            draw.0[REST] = rest;
        }
        let seed = settings.recording_seed(i);
        runs.push((draw, outcome(&draw, seed, settings.strides)?));
        progress(i + 1, settings.recordings);
    }
    Ok(Sweep {
        settings: *settings,
        runs,
    })
}

fn rms(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut n, mut s) = (0usize, 0.0);
    for x in v {
        n += 1;
        s += x * x;
    }
    (n > 0).then(|| (s / n as f64).sqrt())
}

fn sd(v: &[f64]) -> Option<f64> {
    let n = v.len();
    (n >= 2).then(|| {
        let m = v.iter().sum::<f64>() / n as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    })
}

/// One row of a factor's table: everything measured at one level.
#[derive(Debug, Clone, Default)]
struct LevelRow {
    recordings: usize,
    failed: usize,
    reference_strides: usize,
    matched_strides: usize,
    length_bias_pct: Option<f64>,
    length_rmse_pct: Option<f64>,
    /// Median |error| of the strides, %, and recordings whose own RMSE is
    /// over the goal.
    length_median_abs_pct: Option<f64>,
    recordings_over_goal: usize,
    /// SD of the per-recording median D_o offsets, ms (recordings ≥ 200 Hz).
    landing_spread_ms: Option<f64>,
    gross: usize,
    toe_off_rmse_ms: Option<f64>,
    left_rmse_ms: Option<f64>,
}

impl LevelRow {
    fn of<'a>(runs: impl Iterator<Item = &'a (Draw, Outcome)>) -> LevelRow {
        let runs: Vec<&(Draw, Outcome)> = runs.collect();
        let ok: Vec<&Outcome> = runs
            .iter()
            .map(|(_, o)| o)
            .filter(|o| o.failed.is_none())
            .collect();
        let lengths: Vec<f64> = ok
            .iter()
            .flat_map(|o| o.length_errors_pct.clone())
            .collect();
        let medians: Vec<f64> = runs
            .iter()
            .filter(|(d, o)| o.failed.is_none() && d.0[1] >= 1)
            .filter_map(|(_, o)| median(&o.landing_offsets_ms))
            .collect();
        LevelRow {
            recordings: runs.len(),
            failed: runs.len() - ok.len(),
            reference_strides: runs.iter().map(|(_, o)| o.strides.0).sum(),
            matched_strides: ok.iter().map(|o| o.strides.1).sum(),
            length_bias_pct: (!lengths.is_empty())
                .then(|| lengths.iter().sum::<f64>() / lengths.len() as f64),
            length_rmse_pct: rms(lengths.iter().copied()),
            length_median_abs_pct: median(&lengths.iter().map(|e| e.abs()).collect::<Vec<_>>()),
            recordings_over_goal: ok
                .iter()
                .filter(|o| {
                    rms(o.length_errors_pct.iter().copied())
                        .is_some_and(|r| r > LENGTH_RMSE_GOAL_PCT)
                })
                .count(),
            landing_spread_ms: sd(&medians),
            gross: ok.iter().map(|o| o.gross).sum(),
            toe_off_rmse_ms: rms(ok.iter().flat_map(|o| o.toe_off_offsets_ms.clone())),
            left_rmse_ms: rms(ok.iter().flat_map(|o| o.left_offsets_ms.clone())),
        }
    }
}

fn cell(v: Option<f64>, decimals: usize) -> String {
    v.map_or("—".into(), |x| format!("{x:.decimals$}"))
}

/// Targets of the sweep (issue "Accuracy that transfers"), each level of
/// each factor judged on its own.
const LENGTH_RMSE_GOAL_PCT: f64 = 2.0;
const LANDING_SPREAD_GOAL_MS: f64 = 5.0;
const TOE_OFF_GOAL_MS: f64 = 5.0;
const LEFT_GOAL_MS: f64 = 10.0;
/// Recordings listed in the table of the worst.
const WORST_SHOWN: usize = 12;

impl Sweep {
    /// The report section (markdown); with `plot_dir` (relative to the
    /// report) each factor's table is followed by its plot
    /// ([`Sweep::plots`]).
    pub fn markdown(&self, plot_dir: Option<&str>) -> String {
        let s = &self.settings;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "\n## Simulator sweep: factors the rules were not tuned on\n\n\
{} simulated recordings of {} strides each (seed {}), the default method (`gyro-zupt`), \
strides from landing to landing against the simulator's truth. Each recording draws every \
factor's level independently and uniformly, so each row below is marginal over the other \
factors (`crates/xtask/src/sweep.rs`). A failed recording is one the analysis \
refused; its strides count as missed. The strike is drawn by every recording, walking or \
running (docs/simulator.md): rear-foot (the heel first, ≈ 20–25° toes-up, a heel roll to flat), \
mid-foot (≈ 5° toes-up, flat within tens of ms) or fore-foot (the ball of the foot first, ≈ 7° \
nose-down running and 10° walking, the heel dropping after about the metatarsal heads: no heel \
roll; a fore-foot walk is toe-walking). D_o spread: the SD across recordings of each \
recording's median landing offset, at 200 Hz and above; gross: landings more than {GROSS_MS} ms \
from their recording's median offset, plus missed and extra landings.\n",
            s.recordings, s.strides, s.seed
        );
        if let Some(rest) = s.rest {
            let _ = writeln!(
                out,
                "The rest factor is fixed (`--sweep-rest`): every recording has {}.\n",
                FACTORS[REST].1[rest]
            );
        }
        let all = LevelRow::of(self.runs.iter());
        let mut worst: Vec<(String, f64, f64, String)> = Vec::new();
        for (f, (factor, levels)) in FACTORS.iter().enumerate() {
            let _ = writeln!(
                out,
                "| {factor} | recordings (failed) | strides matched / reference | length bias % | length RMSE % | length median abs. % | recordings over 2 % | D_o spread ms | D_o gross | D_f RMSE ms | I_o RMSE ms |\n|---|---|---|---|---|---|---|---|---|---|---|"
            );
            for (l, level) in levels.iter().enumerate() {
                let row = LevelRow::of(self.runs.iter().filter(|(d, _)| d.0[f] == l));
                let _ = writeln!(
                    out,
                    "| {level} | {} ({}) | {} / {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    row.recordings,
                    row.failed,
                    row.matched_strides,
                    row.reference_strides,
                    cell(row.length_bias_pct, 2),
                    cell(row.length_rmse_pct, 2),
                    cell(row.length_median_abs_pct, 2),
                    row.recordings_over_goal,
                    cell(row.landing_spread_ms, 1),
                    row.gross,
                    cell(row.toe_off_rmse_ms, 1),
                    cell(row.left_rmse_ms, 1),
                );
                let at = format!("{factor} {level}");
                for (what, value, goal) in [
                    (
                        "stride length RMSE, %",
                        row.length_rmse_pct,
                        LENGTH_RMSE_GOAL_PCT,
                    ),
                    (
                        "D_o spread, ms (≥ 200 Hz)",
                        row.landing_spread_ms,
                        LANDING_SPREAD_GOAL_MS,
                    ),
                    ("D_f RMSE, ms", row.toe_off_rmse_ms, TOE_OFF_GOAL_MS),
                    ("I_o RMSE, ms", row.left_rmse_ms, LEFT_GOAL_MS),
                ] {
                    // A level with a failure is its worst; one the target
                    // does not apply to (D_o spread below 200 Hz) is skipped.
                    let v = match (row.failed, value) {
                        (0, Some(v)) => v,
                        (0, None) => continue,
                        _ => f64::INFINITY,
                    };
                    match worst.iter_mut().find(|w| w.0 == what) {
                        Some(w) if v > w.1 => *w = (what.into(), v, goal, at.clone()),
                        Some(_) => {}
                        None => worst.push((what.into(), v, goal, at.clone())),
                    }
                }
            }
            out.push('\n');
            if let Some(dir) = plot_dir {
                let _ = writeln!(
                    out,
                    "![stride length error by {factor}]({dir}/{})\n",
                    plot_name(factor)
                );
            }
        }
        let _ = writeln!(
            out,
            "All {} recordings: {} failed; stride length bias {} %, RMSE {} %; D_o gross errors {}.\n",
            all.recordings,
            all.failed,
            cell(all.length_bias_pct, 2),
            cell(all.length_rmse_pct, 2),
            all.gross
        );
        let _ = writeln!(
            out,
            "| sweep target (every level of every factor) | goal | worst level | value | status |\n|---|---|---|---|---|"
        );
        for (what, value, goal, at) in &worst {
            let shown = match value.is_finite() {
                true => format!("{value:.2}"),
                false => "failed or unmeasured".into(),
            };
            let status = if *value <= *goal { "met" } else { "**missed**" };
            let _ = writeln!(out, "| {what} | ≤ {goal} | {at} | {shown} | {status} |");
        }
        let _ = writeln!(
            out,
            "| D_o gross errors | 0 | all | {} | {} |",
            all.gross,
            if all.gross == 0 { "met" } else { "**missed**" }
        );
        out.push_str(&self.spread_readings());
        out.push_str(&self.strike_offsets());
        // The recordings that fail worst, each with the command that
        // writes it, so that a failure can be reproduced and studied.
        let mut ranked: Vec<(usize, f64)> = self
            .runs
            .iter()
            .enumerate()
            .filter(|(_, (_, o))| o.failed.is_none())
            .map(|(i, (_, o))| {
                let rmse = rms(o.length_errors_pct.iter().copied()).unwrap_or(f64::INFINITY);
                (i, rmse + 100.0 * o.gross as f64)
            })
            .collect();
        ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let _ = writeln!(
            out,
            "\nThe {WORST_SHOWN} worst recordings (by D_o gross errors, then stride length RMSE), with the command that writes each:\n\n\
| seed | stride length RMSE % | strides matched / reference | D_o gross | levels | command |\n|---:|---:|---|---:|---|---|"
        );
        for &(i, _) in ranked.iter().take(WORST_SHOWN) {
            let (d, o) = &self.runs[i];
            let seed = self.settings.recording_seed(i);
            let _ = writeln!(
                out,
                "| {seed} | {} | {} / {} | {} | {} | `{}` |",
                cell(rms(o.length_errors_pct.iter().copied()), 1),
                o.strides.1,
                o.strides.0,
                o.gross,
                d.name(),
                d.command(seed, self.settings.strides)
            );
        }
        let failures: Vec<&(Draw, Outcome)> = self
            .runs
            .iter()
            .filter(|(_, o)| o.failed.is_some())
            .collect();
        if !failures.is_empty() {
            let _ = writeln!(
                out,
                "\nRefused recordings (first 10 of {}):\n",
                failures.len()
            );
            for (d, o) in failures.iter().take(10) {
                let msg = o.failed.as_deref().unwrap_or("");
                let short: String = msg.chars().take(160).collect();
                let _ = writeln!(out, "- {}: {short}", d.name());
            }
        }
        out
    }
}

/// The D_o offset of a recording at 200 Hz and above that the analysis
/// did not refuse: the median of its landings' offsets, ms.
fn spread_median(d: &Draw, o: &Outcome) -> Option<f64> {
    (o.failed.is_none() && d.0[1] >= 1)
        .then(|| median(&o.landing_offsets_ms))
        .flatten()
}

/// Whether a recording walks on a mid- or fore-foot strike: the landings
/// whose motion before contact the simulator assumes (`sim/gait.rs`: its
/// key values were not read off a real trial).
fn assumed_walk(d: &Draw) -> bool {
    d.0[STRIKE] >= 1 && d.0[0] < RUNNING_FROM_LEVEL
}

impl Sweep {
    /// The issue's D_o spread beside two readings of it, each at its worst
    /// level of every factor: without the mid- and fore-foot walks, and
    /// about each strike and gait's own median offset; and why.
    fn spread_readings(&self) -> String {
        // Each strike and gait's median over its recordings' medians.
        let centre = |d: &Draw| {
            let running = d.0[0] >= RUNNING_FROM_LEVEL;
            let medians: Vec<f64> = self
                .runs
                .iter()
                .filter(|(e, _)| {
                    e.0[STRIKE] == d.0[STRIKE] && (e.0[0] >= RUNNING_FROM_LEVEL) == running
                })
                .filter_map(|(e, o)| spread_median(e, o))
                .collect();
            median(&medians)
        };
        type Reading<'a> = (&'a str, Box<dyn Fn(&Draw, &Outcome) -> Option<f64> + 'a>);
        let readings: [Reading; 3] = [
            (
                "every recording (the issue's measure)",
                Box::new(|d: &Draw, o: &Outcome| spread_median(d, o)),
            ),
            (
                "without the mid- and fore-foot walks",
                Box::new(|d: &Draw, o: &Outcome| {
                    (!assumed_walk(d)).then(|| spread_median(d, o)).flatten()
                }),
            ),
            (
                "about each strike and gait's own median offset",
                Box::new(|d: &Draw, o: &Outcome| Some(spread_median(d, o)? - centre(d)?)),
            ),
        ];
        let mut out = String::from(
            "\nThe D_o spread read three ways, each at its worst level of every factor (≥ 200 Hz):\n\n\
| D_o spread over | worst level | ms | goal ≤ 5 ms |\n|---|---|---|---|\n",
        );
        for (what, value) in &readings {
            let mut worst: Option<(f64, String)> = None;
            for (f, (factor, levels)) in FACTORS.iter().enumerate() {
                for (l, level) in levels.iter().enumerate() {
                    let v: Vec<f64> = self
                        .runs
                        .iter()
                        .filter(|(d, _)| d.0[f] == l)
                        .filter_map(|(d, o)| value(d, o))
                        .collect();
                    if let Some(s) = sd(&v) {
                        if worst.as_ref().is_none_or(|w| s > w.0) {
                            worst = Some((s, format!("{factor} {level}")));
                        }
                    }
                }
            }
            let (v, at) = worst.map_or(("—".into(), "—".into()), |(v, at)| {
                (format!("{v:.2}"), at)
            });
            let met = v.parse::<f64>().is_ok_and(|v| v <= LANDING_SPREAD_GOAL_MS);
            let _ = writeln!(
                out,
                "| {what} | {at} | {v} | {} |",
                if met { "met" } else { "**missed**" }
            );
        }
        out.push_str(
            "\nIs the measure right? The simulator's truth landing is its first contact: the instant \
the contact point (the heel; the metatarsal heads in a fore-foot strike) reaches the unloaded \
sole's height, the foot in the air before it (`siana-lab` `sim/motion.rs`, `landing_contact`): \
where a force plate's threshold or a mocap contact rule puts initial contact, within the few ms \
the force takes to build. What is not established is the gyroscope before it in a mid- or \
fore-foot walk: the simulator has the pitch peak 30 ms (mid-foot) and 40 ms (fore-foot) before \
contact, the foot plantar-flexing in the air (`sim/gait.rs`: those key values were not read off \
a real trial), running's leg retraction carried over to walking. In a walking heel strike the \
zero fall is the contact (gaitmap mocap: +1 ± 4 ms) because the ground's push on the heel, \
behind the ankle, is what reverses the rotation, and a mid-foot walk 5° toes-up lands heel first \
too; the one real flat walking landing studied (2017-11-22-11-37-47 at 38.050 s, its lobe ≈ 4°, \
below) has its zero fall where the VICON foot becomes still, at contact. The shared data \
cannot settle it: its 22 walking landings whose lobe covers < 8° (pyshoe-vicon, all 2017-11-22, \
slow and turning steps among them) have the impact burst's onset 45 ms after the zero fall (IQR \
2–73), later than its 332 landings of ≥ 15°, 30 ms (20–40), as in the simulator's mid- and \
fore-foot walks (50 and 55 ms; its heel strike 15 ms): a zero fall before contact and a forefoot \
contact at the zero fall whose heel drop makes the burst read alike (a throwaway probe: the zero \
fall and lobe on the 20 Hz ω_x, the burst's 30 % onset on the 15 Hz high-pass). No study found \
describes a foot-mounted gyroscope's sagittal rate at contact in mid- or fore-foot walking (the \
toe-walking IMU studies found, Chalmers et al. 2014, Gait & Posture 39, and a 2023 study of \
idiopathic toe walking, Micromachines 14:277, report the foot's angle and event agreement, not \
that rate). So the mid- and fore-foot walks' offsets below measure the simulator's assumption as \
much as the rule: the second reading leaves those recordings out (every running strike is read by \
its impact, the rear-foot walk's motion was read off PyShoe), the third removes each strike and \
gait's constant offset (what is left is the rule's own scatter; a constant per strike is what a \
mix of strikes cannot remove, which is why the issue's measure pools them). The issue's \
measure stays the target.\n",
        );
        out
    }

    /// Where each strike's landings are read, walking and running: the
    /// median over recordings (≥ 200 Hz) of each recording's median D_o
    /// offset, and the gross errors, with what causes the differences.
    fn strike_offsets(&self) -> String {
        let mut out = String::from(
            "\nD_o by strike and gait: the median over recordings (at 200 Hz and above) of each \
recording's median landing offset, ms, its spread (SD), and the gross errors (all rates); \
a constant offset per strike is one no per-device constant removes when strikes mix.\n\n\
| strike | walking: median offset ms | SD ms | gross | running: median offset ms | SD ms | gross |\n|---|---|---|---|---|---|---|\n",
        );
        for (l, level) in FACTORS[STRIKE].1.iter().enumerate() {
            let mut cells = Vec::new();
            for running in [false, true] {
                let runs: Vec<&(Draw, Outcome)> = self
                    .runs
                    .iter()
                    .filter(|(d, o)| {
                        d.0[STRIKE] == l
                            && (d.0[0] >= RUNNING_FROM_LEVEL) == running
                            && o.failed.is_none()
                    })
                    .collect();
                let medians: Vec<f64> = runs
                    .iter()
                    .filter(|(d, _)| d.0[1] >= 1)
                    .filter_map(|(_, o)| median(&o.landing_offsets_ms))
                    .collect();
                cells.push(format!(
                    "{} | {} | {}",
                    cell(median(&medians), 1),
                    cell(sd(&medians), 1),
                    runs.iter().map(|(_, o)| o.gross).sum::<usize>()
                ));
            }
            let _ = writeln!(out, "| {level} | {} | {} |", cells[0], cells[1]);
        }
        out.push_str(
            "\nWhy the strikes differ (`siana simulate --landing fore-foot`, docs/simulator.md): \
walking, D_o is ω_x's zero fall (the heel lands at peak dorsiflexion); a mid- or fore-foot walk \
arrives plantar-flexing, its pitch peaks 30–40 ms before contact, so its landings read that much \
early. A physical fix was tried and not kept: reading a walking landing at the lobe minimum when the \
lobe after the zero fall covers less than a rear-foot strike's 8° (Altman & Davis 2012) brings the \
simulator's mid- and fore-foot walks to +10 and −4 ms, but moves the shared data: pyshoe-vicon \
walking D_o in bounds 370 → 363, the stride rule 99.6 → 99.4 % (2017-11-22: 1 → 2 misses). \
On the 240-recording sweep it takes the worst level's D_o spread 16.9 → 7.0 ms (loose strap, 3 mm; walking \
mid-foot −30.7 → +9.6 ms, fore-foot −37.8 → −4.1 ms; 0 gross, stride lengths unchanged). \
The extra miss is one stride: 2017-11-22-11-37-47's reference stride 37.130–38.085 s (0.86 m, \
0.90 m/s), the step into a turn on the spot (the reference resumes at 38.53 s; yaw rate 3–4.5 rad/s \
at the landing). Its zero fall, 38.050 s, is where the VICON foot becomes still (38.050 s); the lobe \
after it covers ≈ 4° (raw gyroscope), so the rule reads the lobe minimum, 38.155 s (+105 ms), past \
the reference's stride end and before its next stride: the stride holds no D_o. The accelerometer \
does not separate it: at the zero fall |a| is 1 g (no burst), the burst (24 m/s²) comes at \
38.16 s, at the lobe minimum, so a test for an impact at the zero fall reads it late as well (the \
second rule below also loses a stride that day). The marker still while the foot yaws at 3 rad/s \
reads as a pivot on the forefoot from the zero fall, the heel dropping at the burst: here the zero \
fall is the contact although the lobe is small. \
Of the 684 pyshoe-vicon landings, the rule moves 47 (5–125 ms later); the 6 it moves past their \
stride's VICON still start (of the report's 7 out of bounds) are slow stopping or turning steps (0.30–0.90 m/s, slower than any simulated \
walk, ≥ 1 m/s), moved 35–110 ms where the simulator's walks move 34–41 ms, with yaw rates \
1.0–3.7 rad/s where landings kept in bounds reach 9.3, and |a| at the zero fall 10.0–15.3 m/s² \
where the 41 others moved span 2.8–36.5: neither the lobe's length, the yaw rate, |a| nor the \
burst's timing separates them from the simulator's mid- and fore-foot walks, so walking keeps \
the zero fall. \
A second rule, picked by what the accelerometer shows at each landing, was tried and not kept \
either: a walking landing at the lobe minimum when the impact burst's onset (the running rule's, \
not clamped to the bracket) comes only after that minimum (the foot still in the air through the \
lobe), else at the zero fall. Fore-foot walks −37.8 → −4.4 ms (SD 0.6), mid-foot walks split \
(median −30.2 ms, SD 0.7 → 16.7 ms, 12 gross errors at 100 Hz), the worst level's spread \
16.9 → 15.1 ms; and the shared data moved: pyshoe-vicon walking D_o in bounds 370 → 368, the \
stride rule 99.6 → 99.4 % (683 of 687; 2017-11-22: 1 → 2 misses), gaitmap I_o 35.9 → 34.0 ms \
RMSE. A third rule, tried and not kept (commit 71c3035, reverted): the first rule's small \
lobe (< 8°) and the foot still braking its swing at the zero fall (mean |a| over ±12.5 ms above \
2 g; a foot resting on the ground reads ≈ 1 g) read the lobe minimum. The sweep's worst level \
16.9 → 5.7 ms (speed 1.5 m/s: walking mid-foot −30.7 → +9.3 ms, SD 0.7 → 4.2, its flat lobe \
minimum read late; fore-foot −37.8 → +0.1 ms), still missed, and 7 gross errors (first \
landings from rest at 1 m/s: |a| 17–22 m/s², left at the zero fall). The shared data barely \
moved at 2 g (pyshoe-vicon D_o in bounds 370, stride-rule misses per day unchanged, jogging \
mean-speed RMSE 0.165 → 0.163 m/s), but the bound was set between the slow and turning steps of \
2017-11-22 whose lobe minimum leaves its VICON bounds (|a| 10.0–16.3 m/s²) and the simulator's \
first steps from rest (17–22 m/s²; its later walking steps ≥ 24), 0.7 m/s² apart: at 1.5 g the \
gross errors are 0 but pyshoe-vicon walking D_o in bounds 370 → 366 (gaitmap I_o 35.9 → \
34.0 ms). The accelerometer's |a| minimum between the zero fall and the lobe minimum (the end of \
the swing's braking, where the sole starts to push) reads the simulator's contact 2–4 ms early \
at 1000 Hz but 13–21 ms early at 200 Hz (a throwaway probe on 16 mid- and fore-foot walks, not \
kept). Running, D_o is the impact burst's onset, kept inside the bracket. Fore-foot runs read \
−10.6 ms, and the 15 Hz high-pass was thought the cause; it is not: it is zero-phase (no group \
delay to compensate), and the onset itself reads ≈ +5 ms after contact (a throwaway probe on \
`siana simulate --landing fore-foot --speed 3.5 --rate 400 --seed 11`, not a sweep recording). \
The bracket's end was: a fore-foot landing's lobe minimum is where the ground turns the rotation \
into the heel drop (the raw rate's minimum +2 ms after contact), a lopsided extreme, slow \
plantar flexion into a fast dorsiflexion, that the 20 Hz low-pass moves 11 ms early (the 40 Hz one \
3 ms), and the onset was clamped to it. The bracket's end is now refined as the toe-off is, to the \
40 Hz signal's minimum within 20 ms (no new constant; batch and stream, `landing::refine_lobe_min`): \
on this 240-recording sweep fore-foot running −10.6 → −3.1 ms (SD 0.5 → 1.0), mid-foot running \
+0.7 → +0.4 ms, the running speed levels' D_o spread 5.1–5.8 → 1.9–2.8 ms, the spread without \
the mid- and fore-foot walks 5.82 ms (its worst level, strap loose 3 mm 40 Hz, was the fore-foot \
runs' −10.6 ms among the other runs' +0.7–1.0 ms) → 2.87 ms, met; walking unchanged; the shared \
data's D_o in bounds, stride rule and per-day tables unchanged (pyshoe-vicon jogging mean-speed \
RMSE 0.167 → 0.166 m/s). It first moved one landing of the jog 2017-11-27-11-23-18 (5.690 → \
5.685 s) whose stream reading was already 100 ms later (5.790 s), and the stream-agreement test \
lost that pair (its pairing tolerance is 0.1 s). The disagreement was the mid-swing peak, not the \
rule: after the heel's impact (≈ 5.62 s: the VICON marker's horizontal speed falls 4.4 → 2.3 m/s \
in 45 ms, |a| 60 m/s²) ω_x has two peaks 85 ms apart, 5.650 and 5.735 s, the first higher on the \
batch's zero-phase 20 Hz signal (7.14 against 6.98 rad/s), the second on the stream's causal one \
(7.71 against 7.20), and the distance rule keeps the higher; both landings lie before the VICON \
foot is still (5.785 s), the batch's nearer the impact. The stream now decides such a contest on \
the zero-phase signal, as the batch (`stream::cycles::rival_wins`): PyShoe pairs 653 → 654. \
What the zero-phase high-pass does do: a heel strike \
without vibrations (`--no-impacts`) reads its onset −10 ms (the filter's acausal precursor on the \
sole's compression; +1.5 ms on a causal high-pass of the same order, whose group delay, 22 ms at \
20 Hz and 2.6 ms at 50 Hz, depends on the burst's spectrum, so no constant compensates it either); \
every sweep recording has vibrations. A fore-foot run without \
rest read its first landing 42–56 ms late (21 gross errors, one in each such recording, before \
the opening-swing rule): the first swing from standing rotates slowly (ω_x ≈ 3.4 rad/s at \
5.5 m/s, seed 2026064), the heel drop right after the forefoot lands faster (6.1 rad/s), and the \
swing before the recording's first stance was not a classified swing, so the distance rule kept \
the heel drop as its mid-swing peak. That opening swing is now one forward swing under the \
rebound rule (`events::cycle`, `anchors`): the heel drop sits on the forefoot's impact, so the \
swing's highest maximum clear of impacts is its mid-swing. Gross errors 21 → 0, the shared data \
unchanged (its recordings start at rest: no opening swing); the stream keeps the old reading \
(docs/streaming.md, row \"Swing direction\").\n",
        );
        out
    }
}

/// The file name of a factor's plot: `sweep_` and the factor's name in
/// lower-case ASCII words joined by `_` ("speed, m/s" → `sweep_speed_m_s.svg`).
fn plot_name(factor: &str) -> String {
    let words: Vec<String> = factor
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_ascii_lowercase)
        .collect();
    format!("sweep_{}.svg", words.join("_"))
}

impl Sweep {
    /// One plot per factor (SVG, written by hand as the Bland–Altman plots
    /// are): each level's stride-length bias (dot) and RMSE (square), %,
    /// with the ±2 % goal; `(file name, SVG)`.
    pub fn plots(&self) -> Vec<(String, String)> {
        FACTORS
            .iter()
            .enumerate()
            .map(|(f, (factor, levels))| {
                let rows: Vec<LevelRow> = (0..levels.len())
                    .map(|l| LevelRow::of(self.runs.iter().filter(|(d, _)| d.0[f] == l)))
                    .collect();
                (plot_name(factor), level_plot(factor, levels, &rows))
            })
            .collect()
    }
}

/// A factor's plot ([`Sweep::plots`]).
fn level_plot(factor: &str, levels: &[&str], rows: &[LevelRow]) -> String {
    const W: f64 = 640.0;
    const H: f64 = 360.0;
    const LEFT: f64 = 70.0;
    const RIGHT: f64 = 20.0;
    const TOP: f64 = 40.0;
    const BOTTOM: f64 = 80.0;
    let values = rows
        .iter()
        .flat_map(|r| [r.length_bias_pct, r.length_rmse_pct])
        .flatten();
    let hi = values.clone().fold(LENGTH_RMSE_GOAL_PCT, f64::max).max(0.0) * 1.15;
    let lo = values.fold(-LENGTH_RMSE_GOAL_PCT, f64::min).min(0.0) * 1.15;
    let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
    let px = |i: usize| LEFT + (i as f64 + 0.5) / levels.len() as f64 * pw;
    let py = |y: f64| TOP + (hi - y) / (hi - lo) * ph;
    let esc = |t: &str| {
        t.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="22" text-anchor="middle" font-size="14">Simulator sweep: stride length error by {}</text>"#,
        W / 2.0,
        esc(factor)
    );
    let _ = writeln!(
        s,
        r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    // The zero line and the ±goal.
    for (y, dash) in [
        (0.0, ""),
        (LENGTH_RMSE_GOAL_PCT, r#" stroke-dasharray="6 4""#),
        (-LENGTH_RMSE_GOAL_PCT, r#" stroke-dasharray="6 4""#),
    ] {
        let _ = writeln!(
            s,
            r#"<line x1="{LEFT}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="gray"{dash}/>"#,
            py(y),
            LEFT + pw,
            py(y)
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{y:+.0} %</text>"#,
            LEFT - 6.0,
            py(y) + 4.0
        );
    }
    for (i, (level, row)) in levels.iter().zip(rows).enumerate() {
        let x = px(i);
        let _ = writeln!(
            s,
            r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            TOP + ph + 18.0,
            esc(level)
        );
        let _ = writeln!(
            s,
            r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle" fill="gray">n {}</text>"#,
            TOP + ph + 34.0,
            row.matched_strides
        );
        if let Some(b) = row.length_bias_pct {
            let _ = writeln!(
                s,
                r#"<circle cx="{x:.1}" cy="{:.1}" r="5" fill="steelblue"/>"#,
                py(b)
            );
        }
        if let Some(r) = row.length_rmse_pct {
            let _ = writeln!(
                s,
                r#"<rect x="{:.1}" y="{:.1}" width="10" height="10" fill="darkorange"/>"#,
                x - 5.0,
                py(r) - 5.0
            );
        }
    }
    let ly = H - 18.0;
    let _ = writeln!(
        s,
        r#"<circle cx="{LEFT}" cy="{:.1}" r="5" fill="steelblue"/><text x="{:.1}" y="{ly:.1}">bias %</text>"#,
        ly - 4.0,
        LEFT + 10.0
    );
    let _ = writeln!(
        s,
        r#"<rect x="{:.1}" y="{:.1}" width="10" height="10" fill="darkorange"/><text x="{:.1}" y="{ly:.1}">RMSE %</text>"#,
        LEFT + 95.0,
        ly - 9.0,
        LEFT + 110.0
    );
    let _ = writeln!(
        s,
        r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="gray" stroke-dasharray="6 4"/><text x="{:.1}" y="{ly:.1}">goal: RMSE ≤ {LENGTH_RMSE_GOAL_PCT} %</text>"#,
        LEFT + 190.0,
        ly - 4.0,
        LEFT + 220.0,
        ly - 4.0,
        LEFT + 226.0
    );
    s.push_str("</svg>\n");
    s
}

impl Sweep {
    /// One CSV row per recording (`--sweep-csv`), in sweep order: its seed,
    /// levels, strides, stride-length RMSE and bias %, gross landings and
    /// the command that writes it; a refused recording has empty numbers
    /// and its error.
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "seed,levels,reference_strides,matched_strides,length_rmse_pct,length_bias_pct,gross,failed,command\n",
        );
        let quote = |t: &str| format!("\"{}\"", t.replace('"', "\"\""));
        let num = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:.3}"));
        for (i, (d, o)) in self.runs.iter().enumerate() {
            let seed = self.settings.recording_seed(i);
            let n = o.length_errors_pct.len();
            let bias = (n > 0).then(|| o.length_errors_pct.iter().sum::<f64>() / n as f64);
            let _ = writeln!(
                out,
                "{seed},{},{},{},{},{},{},{},{}",
                quote(&d.name()),
                o.strides.0,
                o.strides.1,
                num(rms(o.length_errors_pct.iter().copied())),
                num(bias),
                o.gross,
                quote(o.failed.as_deref().unwrap_or("")),
                quote(&d.command(seed, self.settings.strides)),
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_level_of_every_factor_is_a_valid_simulation() {
        for (f, (_, levels)) in FACTORS.iter().enumerate() {
            for l in 0..levels.len() {
                let mut draw = Draw([0; FACTORS.len()]);
                draw.0[f] = l;
                let s = draw.settings(1, 4);
                assert!(s.validate().is_ok(), "{}: {:?}", draw.name(), s.validate());
            }
        }
    }

    #[test]
    fn the_sweep_reads_its_recordings_through_the_input_checks() {
        let draw = Draw([5, 2, 2, 0, 1, 1, 0, 0, 1]); // 5.5 m/s, 400 Hz, no rest
        let settings = draw.settings(2026064, 8);
        let rec = simulate(&settings).unwrap();
        let frame = SensorFrameSettings {
            sample_rate_hz: settings.sample_rate_hz,
            ..SensorFrameSettings::SIANA
        };
        // The file as written and checked: the same samples (to the CSV's
        // six decimals of mG and mdeg/s).
        let read = as_analyze_reads(&rec.series, &frame, "t").unwrap();
        assert_eq!(read.len(), rec.series.len());
        let worst = read
            .acc_m_s2
            .iter()
            .zip(&rec.series.acc_m_s2)
            .map(|(a, b)| (*a - *b).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "{worst}");
        // A recording a user's analysis refuses is refused here too: the
        // accelerometer 1000× too large (g written as mG) fails the
        // gravity check.
        let mut wrong = rec.series.clone();
        for a in &mut wrong.acc_m_s2 {
            *a = *a * 1000.0;
        }
        let err = format!("{:#}", as_analyze_reads(&wrong, &frame, "t").unwrap_err());
        assert!(err.contains("--acc-unit"), "{err}");
    }

    #[test]
    fn a_small_sweep_is_deterministic_and_reports_every_factor() {
        let settings = SweepSettings {
            recordings: 3,
            strides: 6,
            seed: 5,
            rest: None,
        };
        let sweep = run(&settings, |_, _| {}).unwrap();
        let a = sweep.markdown(Some("img"));
        assert_eq!(a, run(&settings, |_, _| {}).unwrap().markdown(Some("img")));
        // One plot per factor, each linked under its table.
        let plots = sweep.plots();
        assert_eq!(plots.len(), FACTORS.len());
        for (name, svg) in &plots {
            assert!(a.contains(&format!("(img/{name})")), "{name}");
            assert!(
                svg.starts_with("<svg") && svg.ends_with("</svg>\n"),
                "{name}"
            );
        }
        assert!(plots.iter().any(|(n, _)| n == "sweep_speed_m_s.svg"));
        for (factor, _) in FACTORS {
            assert!(a.contains(&format!("| {factor} |")), "{factor}");
        }
        // Three recordings of six strides: 18 reference strides in all.
        let rows: usize = a
            .lines()
            .filter(|l| {
                l.starts_with("| 1 |")
                    || l.starts_with("| 1.5 |")
                    || l.starts_with("| 2.5 |")
                    || l.starts_with("| 3.5 |")
                    || l.starts_with("| 4.5 |")
                    || l.starts_with("| 5.5 |")
                    || l.starts_with("| 6.5 |")
            })
            .map(|l| {
                l.split('|')
                    .nth(2)
                    .unwrap()
                    .trim()
                    .split(' ')
                    .next()
                    .unwrap()
                    .parse::<usize>()
                    .unwrap()
            })
            .sum();
        assert_eq!(rows, 3);
    }
}
