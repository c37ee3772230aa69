//! The accuracy report's cross-validation sections (issue 17): every
//! stride-length target per recording day of `pyshoe-vicon` (the date in
//! the trial name), gaitmap and the simulator as folds of their own; the
//! constants and rules set by looking at data, with the trials they were
//! designed on and the score on the other days; and the gyroscope
//! clipping test. Kept apart from [`crate::targets`] so that other report
//! sections merge without touching these.
//!
//! A target is met only when it holds pooled **and** on its worst judged
//! fold within 1.5× the goal; a fold with fewer than [`MIN_JUDGED`]
//! strides of a kind is reported, not judged.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::targets::StrideRule;
use siana_lab::eval::fmt::fixed;
use siana_lab::eval::pool::Dataset;
use siana_lab::eval::stats::{mean_bias, rmse, PairedValue};

/// Fewest strides of a kind for a fold to be judged.
pub const MIN_JUDGED: usize = 30;
/// The worst judged fold may miss a goal by this factor.
pub const WORST_FOLD_FACTOR: f64 = 1.5;
/// Strides at least this fast (reference mean speed, m/s) have goals of
/// their own.
pub const FAST_M_S: f64 = 2.0;

/// The fold of a trial: its recording day for PyShoe
/// (`pyshoe-vicon/2017-11-22-11-22-03` → `2017-11-22`), the dataset
/// otherwise.
pub fn fold_of(trial: &str, dataset: Dataset) -> String {
    match dataset {
        Dataset::PyshoeWalking | Dataset::PyshoeJogging => {
            let stem = trial.rsplit('/').next().unwrap_or(trial);
            stem.get(..10).unwrap_or(stem).to_string()
        }
        Dataset::GaitmapWalk => "gaitmap-walk".into(),
        Dataset::Simulator { .. } => "simulator".into(),
    }
}

/// The kinds of stride a goal is set for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    Walking,
    Jogging,
    /// Reference mean speed ≥ [`FAST_M_S`], any gait.
    Fast,
}

impl Kind {
    pub const ALL: [Kind; 3] = [Kind::Walking, Kind::Jogging, Kind::Fast];

    fn label(self) -> &'static str {
        match self {
            Kind::Walking => "walking",
            Kind::Jogging => "jogging",
            Kind::Fast => "strides ≥ 2 m/s",
        }
    }

    /// (RMSE, |bias|) goals, m.
    fn goals(self) -> (f64, f64) {
        match self {
            Kind::Walking | Kind::Jogging => (0.04, 0.015),
            Kind::Fast => (0.05, 0.02),
        }
    }
}

/// One scored stride length, with its fold and kinds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldPair {
    pub kind: Kind,
    pub pair: PairedValue,
}

/// What the cross-validation sections read.
#[derive(Debug, Clone, Default)]
pub struct FoldInputs {
    /// Stride-length pairs per fold (a fast stride appears twice: under
    /// its gait and as [`Kind::Fast`]).
    pub length: BTreeMap<String, Vec<FoldPair>>,
    /// The stride rule per fold, summed over its trials.
    pub rules: BTreeMap<String, StrideRule>,
    /// The gyroscope clipping test.
    pub clipping: Vec<ClipRun>,
    /// The same PyShoe strides with the previous rule (clipping restored
    /// by shape), for the before/after table.
    pub previous: BTreeMap<String, Vec<FoldPair>>,
    /// The same PyShoe strides with the clipping excess's previous prior
    /// (`ExcessPrior::Bound`; the default is `ExcessPrior::Uniform`).
    pub bound_prior: BTreeMap<String, Vec<FoldPair>>,
    /// The same PyShoe strides with the previous stance pivot height
    /// ([`PREVIOUS_PIVOT_HEIGHT_M`]), for the before/after table.
    pub previous_pivot: BTreeMap<String, Vec<FoldPair>>,
    /// The same PyShoe strides with what the day-by-day diagnosis reads
    /// of each ([`render_day_diagnostics`]).
    pub diagnostics: BTreeMap<String, Vec<DayDiagnostic>>,
}

/// One PyShoe stride of a fold (without a VICON hold) with the
/// reference-side facts the per-day diagnosis splits by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DayDiagnostic {
    /// Walking or jogging (the trial's kind).
    pub kind: Kind,
    pub pair: PairedValue,
    /// The reference stride's mean speed, m/s.
    pub speed_m_s: Option<f64>,
    /// Stride-length change of the track moved to the accelerometer, m
    /// (held-out lever arm, [`crate::lever::length_changes`]).
    pub lever_change_m: Option<f64>,
    /// Whether the raw track steps faster than [`crate::lever::SPIKE_M_S`]
    /// inside the stride (the data README's spike rule: the reference was
    /// interpolated there).
    pub track_spike: bool,
}

impl FoldInputs {
    /// Adds the pairs of one trial of `dataset`: `all` of them under its
    /// gait, `fast` also as [`Kind::Fast`].
    pub fn add_length(
        &mut self,
        fold: &str,
        dataset: Dataset,
        all: &[PairedValue],
        fast: &[PairedValue],
    ) {
        let gait = match dataset {
            Dataset::PyshoeJogging => Kind::Jogging,
            Dataset::Simulator { speed_m_s } if speed_m_s >= 1.5 => Kind::Jogging,
            _ => Kind::Walking,
        };
        let v = self.length.entry(fold.to_string()).or_default();
        v.extend(all.iter().map(|&pair| FoldPair { kind: gait, pair }));
        v.extend(fast.iter().map(|&pair| FoldPair {
            kind: Kind::Fast,
            pair,
        }));
    }

    /// [`add_length`](Self::add_length) for the previous rule.
    pub fn add_previous(
        &mut self,
        fold: &str,
        dataset: Dataset,
        all: &[PairedValue],
        fast: &[PairedValue],
    ) {
        add_length_to(&mut self.previous, fold, dataset, all, fast);
    }

    /// [`add_length`](Self::add_length) for the clipping excess's previous
    /// prior.
    pub fn add_bound_prior(
        &mut self,
        fold: &str,
        dataset: Dataset,
        all: &[PairedValue],
        fast: &[PairedValue],
    ) {
        add_length_to(&mut self.bound_prior, fold, dataset, all, fast);
    }

    /// [`add_length`](Self::add_length) for the previous stance pivot
    /// height.
    pub fn add_previous_pivot(
        &mut self,
        fold: &str,
        dataset: Dataset,
        all: &[PairedValue],
        fast: &[PairedValue],
    ) {
        add_length_to(&mut self.previous_pivot, fold, dataset, all, fast);
    }

    pub fn add_rule(&mut self, fold: &str, rule: StrideRule) {
        let r = self.rules.entry(fold.to_string()).or_default();
        r.reference_strides += rule.reference_strides;
        r.satisfied += rule.satisfied;
    }
}

fn cm(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{} cm", fixed(100.0 * v, 1)))
}

/// [`FoldInputs::add_length`] into another map of the same shape (an
/// alternative rule's strides).
fn add_length_to(
    map: &mut BTreeMap<String, Vec<FoldPair>>,
    fold: &str,
    dataset: Dataset,
    all: &[PairedValue],
    fast: &[PairedValue],
) {
    let mut other = FoldInputs::default();
    other.add_length(fold, dataset, all, fast);
    for (f, v) in other.length {
        map.entry(f).or_default().extend(v);
    }
}

fn pairs(v: &[FoldPair], kind: Kind) -> Vec<PairedValue> {
    v.iter()
        .filter(|p| p.kind == kind)
        .map(|p| p.pair)
        .collect()
}

/// A per-fold table of two analyses of the same reference strides, RMSE /
/// bias of each, one row per fold and kind; `heads` names the count
/// column and the two sides.
fn side_by_side<'a>(
    s: &mut String,
    heads: (&str, &str, &str),
    rows: impl Iterator<Item = (&'a String, &'a Vec<FoldPair>, &'a Vec<FoldPair>)>,
) {
    let _ = writeln!(
        s,
        "| fold | kind | {} | {} | {} |",
        heads.0, heads.1, heads.2
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for (fold, left, right) in rows {
        for kind in Kind::ALL {
            let (l, r) = (pairs(left, kind), pairs(right, kind));
            if l.is_empty() && r.is_empty() {
                continue;
            }
            let _ = writeln!(
                s,
                "| {fold} | {} | {} / {} | {} / {} | {} / {} |",
                kind.label(),
                l.len(),
                r.len(),
                cm(rmse(&l)),
                cm(mean_bias(&l)),
                cm(rmse(&r)),
                cm(mean_bias(&r))
            );
        }
    }
    let _ = writeln!(s);
}

/// Whether the PyShoe days (the folds a rule could be designed on) are the
/// fold: everything but gaitmap and the simulator.
fn is_day(fold: &str) -> bool {
    fold.starts_with("20")
}

/// Bias cell of a set of pairs: "n / bias".
fn bias_cell(p: &[PairedValue]) -> String {
    if p.is_empty() {
        return "—".into();
    }
    format!("{} / {}", p.len(), cm(mean_bias(p)))
}

/// Issue 17's per-day diagnosis of the stride-length bias: the same
/// PyShoe strides as the per-day table (without VICON holds) split by
/// what could make one day read differently. Diagnostic only: no row
/// judges a target.
pub fn render_day_diagnostics(inputs: &FoldInputs) -> String {
    let mut s = String::new();
    if inputs.diagnostics.is_empty() {
        return s;
    }
    let _ = writeln!(s, "Per-day diagnosis of the stride-length bias (diagnostic, no target): the PyShoe strides of the table above, each cell n / bias. \"Track moved\" scores against the VICON track moved to the accelerometer (held-out lever arm, as the diagnostic row of the targets table). The speed bands are the reference's mean speed. \"Track spike\" strides hold a raw track step faster than {} m/s (the data README's cleaning rule: the reference was interpolated there). A day whose bias sits in its ≥ 2 m/s strides or in its spiked strides, while its 1.5–2 m/s strides read as the other days', differs by its strides, not by its sensor or track scale (`cargo xtask strides` writes every stride for a closer look).\n", fixed(crate::lever::SPIKE_M_S, 0));
    let _ = writeln!(s, "| fold | kind | as scored | track moved | < 1.5 m/s | 1.5–2 m/s | ≥ 2 m/s | track spike | no track spike |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for (fold, v) in &inputs.diagnostics {
        for kind in [Kind::Walking, Kind::Jogging] {
            let d: Vec<&DayDiagnostic> = v.iter().filter(|d| d.kind == kind).collect();
            if d.is_empty() {
                continue;
            }
            let sel = |f: &dyn Fn(&DayDiagnostic) -> bool| -> Vec<PairedValue> {
                d.iter().filter(|x| f(x)).map(|x| x.pair).collect()
            };
            let speed = |lo: f64, hi: f64| {
                sel(&|x: &DayDiagnostic| x.speed_m_s.is_some_and(|v| lo <= v && v < hi))
            };
            let moved: Vec<PairedValue> = d
                .iter()
                .filter_map(|x| {
                    Some(PairedValue {
                        detected: x.pair.detected,
                        reference: x.pair.reference + x.lever_change_m?,
                    })
                })
                .collect();
            let _ = writeln!(
                s,
                "| {fold} | {} | {} | {} | {} | {} | {} | {} | {} |",
                kind.label(),
                bias_cell(&sel(&|_| true)),
                bias_cell(&moved),
                bias_cell(&speed(0.0, 1.5)),
                bias_cell(&speed(1.5, FAST_M_S)),
                bias_cell(&speed(FAST_M_S, f64::INFINITY)),
                bias_cell(&sel(&|x: &DayDiagnostic| x.track_spike)),
                bias_cell(&sel(&|x: &DayDiagnostic| !x.track_spike)),
            );
        }
    }
    let _ = writeln!(s);
    s
}

/// The "Per recording day" section: every stride-length target per fold
/// and the verdict (pooled and worst judged fold within 1.5× the goal),
/// then the stride rule's misses per fold.
pub fn render_per_day(inputs: &FoldInputs) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Per recording day (cross-validation folds)\n");
    let _ = writeln!(s, "Every stride-length target of the default method per recording day of `pyshoe-vicon` (the date in the trial name: three days have references, two of them with jogging), with gaitmap and the simulator as folds of their own (PyShoe and gaitmap mid-stance strides, PyShoe without VICON holds; simulator strides landing to landing against its truth, walking below 1.5 m/s). A target is met only when it holds on the PyShoe strides pooled **and** its worst judged fold is within {}× the goal; a fold with fewer than {MIN_JUDGED} strides of a kind is reported, not judged (—). Strides ≥ 2 m/s are those whose reference mean speed is at least 2 m/s, of any gait.\n", fixed(WORST_FOLD_FACTOR, 1));
    let _ = writeln!(
        s,
        "| fold | kind | n | RMSE | bias | judged: within 1.5× (RMSE / bias) |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---|");
    for (fold, v) in &inputs.length {
        for kind in Kind::ALL {
            let p = pairs(v, kind);
            if p.is_empty() {
                continue;
            }
            let (e, b) = (rmse(&p), mean_bias(&p));
            let (ge, gb) = kind.goals();
            let judged = if p.len() < MIN_JUDGED {
                "— (reported)".to_string()
            } else {
                let ok = |v: Option<f64>, g: f64| {
                    if v.is_some_and(|v| v.abs() <= WORST_FOLD_FACTOR * g) {
                        "yes"
                    } else {
                        "**no**"
                    }
                };
                format!("{} / {}", ok(e, ge), ok(b, gb))
            };
            let _ = writeln!(
                s,
                "| {fold} | {} | {} | {} | {} | {judged} |",
                kind.label(),
                p.len(),
                cm(e),
                cm(b)
            );
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "| target | goal | PyShoe pooled | worst judged fold (≤ 1.5× goal) | met |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for kind in Kind::ALL {
        let (ge, gb) = kind.goals();
        for (what, goal, stat) in [
            (
                "RMSE",
                ge,
                &(|p: &[PairedValue]| rmse(p)) as &dyn Fn(&[PairedValue]) -> Option<f64>,
            ),
            ("|bias|", gb, &|p: &[PairedValue]| mean_bias(p)),
        ] {
            let pooled: Vec<PairedValue> = inputs
                .length
                .iter()
                .filter(|(f, _)| is_day(f))
                .flat_map(|(_, v)| pairs(v, kind))
                .collect();
            let pooled_v = stat(&pooled);
            let worst = inputs
                .length
                .iter()
                .filter_map(|(f, v)| {
                    let p = pairs(v, kind);
                    (p.len() >= MIN_JUDGED).then(|| (f.clone(), stat(&p)))
                })
                .filter_map(|(f, v)| v.map(|v| (f, v)))
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
            let pooled_ok = pooled_v.is_some_and(|v| v.abs() <= goal);
            let worst_ok = worst
                .as_ref()
                .is_none_or(|(_, v)| v.abs() <= WORST_FOLD_FACTOR * goal);
            let _ = writeln!(
                s,
                "| stride length {what}, {} | ≤ {} cm | {} (n {}) | {} | {} |",
                kind.label(),
                fixed(100.0 * goal, 1),
                cm(pooled_v),
                pooled.len(),
                worst.map_or("—".into(), |(f, v)| format!("{f}: {}", cm(Some(v)))),
                if pooled_ok && worst_ok {
                    "met"
                } else {
                    "**missed**"
                }
            );
        }
    }
    let _ = writeln!(s);
    if !inputs.previous.is_empty() {
        // The old rule's strides on the left, today's on the right.
        let _ = writeln!(s, "Before and after issue 17's clipping by physics (`strides::clipping`), the same PyShoe trials: the previous rule restored clipped peaks by their shape (`strides::declip`). RMSE / bias of the same reference strides before and after (mid-stance, without VICON holds).\n");
        let rows = inputs
            .previous
            .iter()
            .filter_map(|(f, b)| Some((f, b, inputs.length.get(f)?)));
        side_by_side(
            &mut s,
            ("n before / after", "before (shape)", "after (physics)"),
            rows,
        );
    }
    if !inputs.bound_prior.is_empty() {
        // The previous prior's strides on the left, today's on the right.
        let _ = writeln!(s, "Before and after the clipped excess's prior (`ClipSettings::prior`, `strides::clipping`'s module doc, \"The excess inside its bound\"): before, each clipped reading's missing rate had zero mean and the standard deviation of its flanks' bound b_j, and a restoration was not held under b_j (`ExcessPrior::Bound`); now it is uniform on [0, b_j], all the physics says of it: the first pass starts from b_j/2, the noise is b_j/√12, and each restoration is held inside [0, b_j] (`ExcessPrior::Uniform`, the default). RMSE / bias of the same reference strides (mid-stance, without VICON holds). One section moves the other way: without the rest (section \"No rest\", calibrated from the gait) the jogging days read a little shorter with the uniform prior, measured when it was adopted: 2017-11-27 4.0 / −2.3 → 4.1 / −2.4 cm, 2017-12-15 9.0 / −1.3 → 9.0 / −1.6 cm, 2017-11-22 walking −0.6 → −0.7 cm (2017-12-15 walking −1.9 → −1.6 cm): with less freedom at the clipped readings, the gait calibration's own tilt errors go into the swing instead.\n");
        let rows = inputs
            .bound_prior
            .iter()
            .filter_map(|(f, b)| Some((f, b, inputs.length.get(f)?)));
        side_by_side(
            &mut s,
            (
                "n before / after",
                "before (SD = bound)",
                "after (uniform in the bound)",
            ),
            rows,
        );
    }
    if !inputs.previous_pivot.is_empty() {
        // The previous pivot height's strides on the left, today's on the right.
        let _ = writeln!(s, "Before and after the stance pivot height measured with VICON (`KalmanSettings::pivot_height_m`, `crates/xtask/src/pivot.rs`): before, the stance update expected the sensor's roll about its ground pivot `ω_G × (0, 0, h)` with h = {} cm, the simulator's shoe anatomy; now h is what the VICON track, moved to the accelerometer, reads at the update samples of 2017-11-22 alone (the IMU's forward velocity over the forward pivot rate, least squares over the 15 walking trials: 8.6 cm; the other days, not used, read 10.0 cm on 2017-11-27 and 11.5 cm on 2017-12-15; `crates/xtask/tests/pivot_height.rs`). RMSE / bias of the same reference strides (mid-stance, without VICON holds): 2017-11-27 and 2017-12-15 are the days it was not measured on.\n", fixed(100.0 * PREVIOUS_PIVOT_HEIGHT_M, 1));
        let rows = inputs
            .previous_pivot
            .iter()
            .filter_map(|(f, b)| Some((f, b, inputs.length.get(f)?)));
        side_by_side(
            &mut s,
            ("n before / after", "before (6.5 cm)", "after (8.6 cm)"),
            rows,
        );
    }
    let _ = writeln!(s, "Stride rule per fold (reference strides without VICON holds holding exactly one D_o and one D_f; gaitmap all): misses of each fold.\n");
    let _ = writeln!(s, "| fold | reference strides | misses |");
    let _ = writeln!(s, "|---|---:|---:|");
    for (fold, r) in &inputs.rules {
        let _ = writeln!(
            s,
            "| {fold} | {} | {} |",
            r.reference_strides,
            r.reference_strides - r.satisfied.min(r.reference_strides)
        );
    }
    let _ = writeln!(s);
    s
}

/// One constant or rule set by looking at data.
struct Chosen {
    what: &'static str,
    value: &'static str,
    /// Where it lives.
    code: &'static str,
    /// The trials / days it was designed on and how (from the code's
    /// comments and the git log).
    designed_on: &'static str,
    /// The PyShoe days it was designed on (empty: none, or not a PyShoe
    /// choice); the score is then given on the other days.
    days: &'static [&'static str],
    /// What it mainly moves (the score column's quantity).
    moves: Kind,
}

/// The stance pivot height before it was measured with VICON (the
/// simulator's shoe anatomy), m: the before/after table's "before".
pub const PREVIOUS_PIVOT_HEIGHT_M: f64 = 0.065;

const CHOSEN: &[Chosen] = &[
    Chosen {
        what: "stance pivot height h (stance velocity ω_G × (0, 0, h))",
        value: "8.6 cm (was 6.5 cm)",
        code: "strides/eskf.rs `KalmanSettings::pivot_height_m`",
        designed_on: "measured, not fitted to a stride score: the VICON track moved to the accelerometer, its forward velocity at the stance-update samples over the forward pivot rate, on 2017-11-22's 15 walking trials alone (8.6 cm, `crates/xtask/src/pivot.rs`, `crates/xtask/tests/pivot_height.rs`; the other days read 10.0 and 11.5 cm). Before: 6.5 cm, the simulator's shoe anatomy, adopted because the PyShoe strides read 1.6 cm short with h = 0 (all shared trials, docs/metrics.md)",
        days: &["2017-11-22"],
        moves: Kind::Jogging,
    },
    Chosen {
        what: "acceleration interpolation error κ",
        value: "0.05",
        code: "strides/eskf.rs `KalmanSettings::acc_interpolation_error`",
        designed_on: "gaitmap-walk (stride length RMSE 4.8 → 2.6 cm) and all PyShoe trials (kept within 0.1 cm)",
        days: &["2017-11-22", "2017-11-27", "2017-12-15"],
        moves: Kind::Walking,
    },
    Chosen {
        what: "accelerometer and gyroscope error densities σ_a, σ_ω",
        value: "0.05 m/s²/√Hz, 0.002 rad/s/√Hz",
        code: "strides/eskf.rs `KalmanSettings`",
        designed_on: "the PyShoe sensor's noise at rest (all trials), scaled for motion; stride length within 1 cm over a decade",
        days: &["2017-11-22", "2017-11-27", "2017-12-15"],
        moves: Kind::Jogging,
    },
    Chosen {
        what: "stance: sensor lever r over the pivot (σ_v = √(σ_0² + (r ω)²)) and the running mid-stance rule",
        value: "0.10–0.12 m measured; rate minimum per cycle",
        code: "stance.rs",
        designed_on: "PyShoe VICON speed over angular rate in stance (all trials); jogging mid-stance rates 0.3–0.8 rad/s (the jogging trials, 2017-11-27 and 2017-12-15)",
        days: &["2017-11-22", "2017-11-27", "2017-12-15"],
        moves: Kind::Jogging,
    },
    Chosen {
        what: "rebound reach: a swing's rate peak within this of an impact is the slap's rebound",
        value: "25 ms",
        code: "events/cycle.rs `REBOUND_REACH_S`",
        designed_on: "2017-11-27-11-12-44 (a high-stepping walk); checked on six walking/jogging trials and gaitmap (a9bb496)",
        days: &["2017-11-27"],
        moves: Kind::Walking,
    },
    Chosen {
        what: "a toe-off before the middle of the stance its swing leaves is dropped",
        value: "rule",
        code: "events/cycle/ (969d03b)",
        designed_on: "2017-11-27-11-17-28's first short step",
        days: &["2017-11-27"],
        moves: Kind::Jogging,
    },
    Chosen {
        what: "one stride per swing (two strides never read the same mid-stances)",
        value: "rule",
        code: "strides/readout.rs (63bcbe3, 1527a2d)",
        designed_on: "2017-11-27-11-17-28 and 2017-11-22-11-27-30",
        days: &["2017-11-22", "2017-11-27"],
        moves: Kind::Walking,
    },
    Chosen {
        what: "landing search after mid-swing",
        value: "0.6 s",
        code: "events/cycle.rs `CycleEventSettings::landing_search_s`",
        designed_on: "PyShoe slow walking (plateaus up to 0.45 s; walking trials of 2017-11-22 and 2017-12-15)",
        days: &["2017-11-22", "2017-12-15"],
        moves: Kind::Walking,
    },
    Chosen {
        what: "running impact threshold",
        value: "impact_min_m_s2 (PyShoe jogging median peak ≈ 7 g)",
        code: "events/cycle.rs `CycleEventSettings::impact_min_m_s2`",
        designed_on: "PyShoe jogging (2017-11-27, 2017-12-15)",
        days: &["2017-11-27", "2017-12-15"],
        moves: Kind::Jogging,
    },
    Chosen {
        what: "left-landing window",
        value: "left_window_half_width, left_onset_fraction",
        code: "events/cycle.rs",
        designed_on: "gaitmap's two sensors (the only real left landings)",
        days: &[],
        moves: Kind::Walking,
    },
    Chosen {
        what: "walking/jogging split of a PyShoe trial",
        value: "median stride time < 0.9 s",
        code: "siana-lab eval/pool.rs `PYSHOE_JOGGING_MAX_STRIDE_TIME_S`",
        designed_on: "all PyShoe trials (walking 0.96–1.72 s, jogging 0.71–0.82 s)",
        days: &["2017-11-22", "2017-11-27", "2017-12-15"],
        moves: Kind::Jogging,
    },
    Chosen {
        what: "VICON-hold filter (the track frozen ≥ 50 ms while the IMU turns > 2 rad/s)",
        value: "50 ms, 2 rad/s",
        code: "xtask targets.rs `HOLD_MIN_S`, `HOLD_MIN_RATE_RAD_S`",
        designed_on: "2017-12-15-18-01-18 at 13.50 s (a 78 cm jump and a 175 ms freeze), then every track",
        days: &["2017-12-15"],
        moves: Kind::Jogging,
    },
    Chosen {
        what: "stance: level and still at mid-stance (the window's mean specific force along the still samples' vertical; still over the window, on its mean or at the sample)",
        value: "the existing 5 m/s² (≈ 30°); no new constant",
        code: "stance.rs",
        designed_on: "physics (the foot is level and still at mid-stance); the two simulator sweep recordings that broke the old test, seeds 2026006 (4.5 m/s, loose 3 mm strap: mid-swing instants taken for stances) and 2026228 (6.5 m/s heel strike: a 15 ms foot-flat); no shared trial",
        days: &[],
        moves: Kind::Jogging,
    },
    Chosen {
        what: "toe-off in a clipped push-off trough: where the tangents of its flanks meet",
        value: "rule",
        code: "events/cycle.rs `clipped_trough`",
        designed_on: "the simulator sweep's ±400 °/s recordings (the filtered minimum falls anywhere on the flat run: 17 ms late); no shared trial",
        days: &[],
        moves: Kind::Fast,
    },
    Chosen {
        what: "a recording that does not start at rest: the trajectory runs forwards and backwards from the mid-stance of its rest's stance, levelled by the next stride's velocity closure",
        value: "rule (no constant but the 2.5 s longest stride)",
        code: "strides/start.rs",
        designed_on: "physics (the foot is still at mid-stance; strapdown runs backwards as forwards); the two simulator sweep recordings whose first strides read 6–37 % long, seeds 2026011 (6.5 m/s, ±400 °/s, no rest) and 2026168 (5.5 m/s, loose 3 mm strap, no rest); on the shared data only the trials whose rest is not at their start move (third decimal)",
        days: &[],
        moves: Kind::Fast,
    },
    Chosen {
        what: "a forward swing of 1.5 typical strides or more has lost a stance: each of its mid-swing peaks is a step (not only its highest)",
        value: "the readout's existing gap bound (`readout::whole_swing`); no new constant",
        code: "events/cycle.rs `anchors`",
        designed_on: "the simulator sweep's two recordings with gross landing errors, seeds 2026086 and 2026152 (6.5 m/s heel sprints, ±400 °/s, loose 3 mm strap, 200 and 100 Hz: a stance too short to be found merged two swings, and one cycle was dropped); no shared trial",
        days: &[],
        moves: Kind::Fast,
    },
    Chosen {
        what: "a recording with no rest: the gyro offset across gravity from the strides' velocity closure (each stride's specific force, turned into one frame, integrates to the same gravity), not from level mid-stances; the offset along gravity from the median of the stance means (the stream's rule; a turn made in stance is a real yaw); at most 20 Levenberg–Marquardt steps, else the tilt closure's offset",
        value: "rule (20 steps)",
        code: "calibration/gait_closure.rs",
        designed_on: "physics (the velocity is zero at both mid-stances of a stride; a running foot is not level there); the bundled jog 2017-11-27-11-14-03 cut to 1.9–11.5 s (−3.0 % → −0.5 % distance); its own score is in the section \"No rest\" (the default with a rest does not use it)",
        days: &["2017-11-27"],
        moves: Kind::Jogging,
    },
    Chosen {
        what: "gyroscope clipping: the excess of a clipped reading, its prior, passes",
        value: "uniform between the full scale and the flanks' slope bound b_j (the tangents through the free readings next to the run where its readings allow a concave top, else through the full scale; capped at 1.0 × full scale): start at b_j/2, SD b_j/√12, held in [0, b_j]; 2 passes",
        code: "strides/clipping.rs `ClipSettings`",
        designed_on: "physics (a swing peak is concave at its top; it rarely reaches twice the range); passes chosen on all PyShoe trials clipped at ±5.2 rad/s (1 pass: 8 of 31 trials beyond 2 %, 2 passes: 3, with the bound 2); the cap alone insensitive over 0.25–4 × full scale; the uniform prior (no constant) adopted on all PyShoe trials after the landing-impact runs of 2017-11-27 and 2017-12-15 were over-restored (every day moves the right way or stays: the before/after table above); the tangents through the free readings (no constant; a run whose readings refute a concave top keeps the full scale's) adopted on all PyShoe trials clamped at ±5.2, ±7 and ±8.7 rad/s against the same trials unclipped (strides/clipping.rs module doc, \"The tangents through the free readings\")",
        days: &["2017-11-22", "2017-11-27", "2017-12-15"],
        moves: Kind::Fast,
    },
    Chosen {
        what: "an accelerometer offset across gravity on a jog (no stride flat at both ends): the strides chained from the rest by the gyro, their velocity closure fitted with one mid-stance velocity in the sensor frame; used only beyond a consumer part's 1σ offset by 3 standard errors, the error the largest of the covariance's, a delete-one-stride jackknife's and the clipped swings' restoration's; at least 7 strides",
        value: "0.1 m/s mid-stance speed prior, 3 SE, 7 strides (degrees of freedom)",
        code: "calibration/gait_offset_closure.rs",
        designed_on: "physics (velocity closes between mid-stances; the offset turns with the foot, the rest's tilt does not); the gate judged on every PyShoe trial with offsets added (calibration_variants: variants asserted 352 → 370) and every PyShoe trial clipped at ±5.2, ±7, ±8.7 rad/s or decimated by 2 with none added (crates/xtask/tests/chained_offset.rs: no offset used); it fires on none of the unmodified trials, so its score below is the default's",
        days: &["2017-11-22", "2017-11-27", "2017-12-15"],
        moves: Kind::Jogging,
    },
];

/// The "What was chosen on what data" section: each constant or rule set
/// by looking at data, the trials it was designed on, and the default
/// method's score (with it) on the PyShoe days it was not designed on.
pub fn render_chosen(inputs: &FoldInputs) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## What was chosen on what data\n");
    let _ = writeln!(s, "Every constant or rule of the default method (and of the scoring) set by looking at recordings, from the code's comments and the git log, with the trials it was designed on. The score is the default method's stride length (RMSE / bias, PyShoe mid-stance strides without VICON holds, of the kind the choice mainly moves) on the PyShoe days it was **not** designed on, and on gaitmap and the simulator; a choice designed on every day has no held-out PyShoe day, and only gaitmap and the simulator (folds no PyShoe choice saw) judge it. The score is with the choice in place, not an ablation.\n");
    let _ = writeln!(
        s,
        "| choice | value | where | designed on | score on the other folds |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for c in CHOSEN {
        let mut held_out = Vec::new();
        for (fold, v) in &inputs.length {
            if c.days.contains(&fold.as_str()) {
                continue;
            }
            let p = pairs(v, c.moves);
            if p.is_empty() {
                continue;
            }
            held_out.push(format!(
                "{fold} {}: {} / {} (n {})",
                c.moves.label(),
                cm(rmse(&p)),
                cm(mean_bias(&p)),
                p.len()
            ));
        }
        let score = if held_out.is_empty() {
            "— (no other fold has strides of this kind)".to_string()
        } else {
            held_out.join("; ")
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {score} |",
            c.what, c.value, c.code, c.designed_on
        );
    }
    let _ = writeln!(s);
    s
}

/// One trial of the clipping test at one level.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipRun {
    pub trial: String,
    pub fold: String,
    pub level_rad_s: f64,
    pub strides: (u64, u64),
    /// Distance unclipped and clipped, m.
    pub distance_m: (f64, f64),
    /// Stride-length pairs of the clipped run against the reference.
    pub length: Vec<PairedValue>,
}

/// The clipping target: distance within this fraction of the unclipped run.
pub const CLIP_DISTANCE_TOLERANCE: f64 = 0.02;

/// The "Gyroscope clipping" section.
pub fn render_clipping(runs: &[ClipRun]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Gyroscope clipping\n");
    let _ = writeln!(s, "Every PyShoe gait trial's gyroscope clipped at ±5.2, ±7 and ±8.7 rad/s (±300, ±400, ±500 °/s; the trials peak at 9.8 rad/s and their own sensor clips at ≈ 9.2), analysed by the default method with the full scale found in the data (`strides::clipping`: the clipped readings' missing rotation restored from the stances around them). Target: the stride count of the unclipped run and its distance within 2 %, per trial. Stride length against the reference per day (every matched stride).\n");
    let mut levels: Vec<f64> = runs.iter().map(|r| r.level_rad_s).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let _ = writeln!(s, "| clipped at | trials | stride count unchanged | distance within 2 % | worst distance change | misses | met |");
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---|---|");
    for &level in &levels {
        let at: Vec<&ClipRun> = runs.iter().filter(|r| r.level_rad_s == level).collect();
        let change = |r: &ClipRun| {
            if r.distance_m.0 > 0.0 {
                r.distance_m.1 / r.distance_m.0 - 1.0
            } else {
                0.0
            }
        };
        let same = at.iter().filter(|r| r.strides.0 == r.strides.1).count();
        let within = at
            .iter()
            .filter(|r| change(r).abs() <= CLIP_DISTANCE_TOLERANCE)
            .count();
        let worst =
            at.iter()
                .map(|r| change(r))
                .fold(0.0f64, |m, c| if c.abs() > m.abs() { c } else { m });
        let misses: Vec<String> = at
            .iter()
            .filter(|r| r.strides.0 != r.strides.1 || change(r).abs() > CLIP_DISTANCE_TOLERANCE)
            .map(|r| {
                format!(
                    "{} ({} → {} strides, {:+.1} %)",
                    r.trial,
                    r.strides.0,
                    r.strides.1,
                    100.0 * change(r)
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "| ±{} rad/s | {} | {same} | {within} | {:+.1} % | {} | {} |",
            fixed(level, 1),
            at.len(),
            100.0 * worst,
            if misses.is_empty() {
                "—".to_string()
            } else {
                misses.join("; ")
            },
            if misses.is_empty() {
                "met"
            } else {
                "**missed**"
            }
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "| clipped at | day | n | stride length RMSE | bias |");
    let _ = writeln!(s, "|---|---|---:|---:|---:|");
    for &level in &levels {
        let mut by_day: BTreeMap<&str, Vec<PairedValue>> = BTreeMap::new();
        for r in runs.iter().filter(|r| r.level_rad_s == level) {
            by_day.entry(r.fold.as_str()).or_default().extend(&r.length);
        }
        for (day, p) in by_day {
            let _ = writeln!(
                s,
                "| ±{} rad/s | {day} | {} | {} | {} |",
                fixed(level, 1),
                p.len(),
                cm(rmse(&p)),
                cm(mean_bias(&p))
            );
        }
    }
    let _ = writeln!(s);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pairs_with_error(n: usize, error_m: f64) -> Vec<PairedValue> {
        (0..n)
            .map(|i| PairedValue {
                detected: 1.0 + 0.01 * i as f64 + error_m,
                reference: 1.0 + 0.01 * i as f64,
            })
            .collect()
    }

    #[test]
    fn the_day_diagnosis_splits_by_speed_spike_and_lever() {
        // Jogging: two 1.8 m/s strides 2 cm short, one 2.1 m/s stride
        // 6 cm short over a track spike whose moved track is 1 cm shorter.
        let d = |error_m: f64, speed: f64, lever: f64, spike: bool| DayDiagnostic {
            kind: Kind::Jogging,
            pair: PairedValue {
                detected: 1.5 + error_m,
                reference: 1.5,
            },
            speed_m_s: Some(speed),
            lever_change_m: Some(lever),
            track_spike: spike,
        };
        let mut f = FoldInputs::default();
        f.diagnostics.insert(
            "2017-12-15".into(),
            vec![
                d(-0.02, 1.8, 0.0, false),
                d(-0.02, 1.8, 0.0, false),
                d(-0.06, 2.1, -0.01, true),
            ],
        );
        let text = render_day_diagnostics(&f);
        let row = text
            .lines()
            .find(|l| l.starts_with("| 2017-12-15 | jogging"))
            .expect("a jogging row");
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        // as scored, track moved, < 1.5, 1.5–2, ≥ 2, spike, no spike.
        assert_eq!(
            &cells[3..10],
            &[
                "3 / -3.3 cm",
                "3 / -3.0 cm",
                "—",
                "2 / -2.0 cm",
                "1 / -6.0 cm",
                "1 / -6.0 cm",
                "2 / -2.0 cm"
            ]
        );
        assert!(render_day_diagnostics(&FoldInputs::default()).is_empty());
    }

    #[test]
    fn a_pyshoe_trial_folds_by_its_day() {
        assert_eq!(
            fold_of("pyshoe-vicon/2017-11-22-11-22-03", Dataset::PyshoeWalking),
            "2017-11-22"
        );
        assert_eq!(
            fold_of("gaitmap-walk/right_foot", Dataset::GaitmapWalk),
            "gaitmap-walk"
        );
    }

    #[test]
    fn a_target_needs_its_worst_judged_day_within_one_and_a_half_goals() {
        // Walking bias goal 1.5 cm: pooled 1.0 cm is met, but a judged day
        // at 2.5 cm (> 2.25) misses the target; a day under 30 strides at
        // 5 cm is reported, not judged.
        let mut f = FoldInputs::default();
        f.add_length(
            "2017-11-22",
            Dataset::PyshoeWalking,
            &pairs_with_error(300, 0.008),
            &[],
        );
        f.add_length(
            "2017-12-15",
            Dataset::PyshoeWalking,
            &pairs_with_error(40, 0.025),
            &[],
        );
        let text = render_per_day(&f);
        let bias_row = text
            .lines()
            .find(|l| l.starts_with("| stride length |bias|, walking"))
            .expect("walking bias row");
        assert!(bias_row.contains("**missed**"), "{bias_row}");
        assert!(bias_row.contains("2017-12-15: 2.5 cm"), "{bias_row}");
        // The small day is reported only; the target then holds.
        let mut g = FoldInputs::default();
        g.add_length(
            "2017-11-22",
            Dataset::PyshoeWalking,
            &pairs_with_error(300, 0.008),
            &[],
        );
        g.add_length(
            "2017-12-15",
            Dataset::PyshoeWalking,
            &pairs_with_error(20, 0.05),
            &[],
        );
        let text = render_per_day(&g);
        assert!(text.contains("| 2017-12-15 | walking | 20 | 5.0 cm | 5.0 cm | — (reported) |"));
        let bias_row = text
            .lines()
            .find(|l| l.starts_with("| stride length |bias|, walking"))
            .expect("walking bias row");
        assert!(bias_row.ends_with("| met |"), "{bias_row}");
    }

    #[test]
    fn the_clipping_section_lists_each_miss() {
        let run = |trial: &str, strides: (u64, u64), d: (f64, f64)| ClipRun {
            trial: trial.into(),
            fold: "2017-11-27".into(),
            level_rad_s: 7.0,
            strides,
            distance_m: d,
            length: Vec::new(),
        };
        let text = render_clipping(&[
            run("a", (10, 10), (10.0, 10.1)),
            run("b", (10, 11), (10.0, 10.0)),
            run("c", (10, 10), (10.0, 10.5)),
        ]);
        let row = text
            .lines()
            .find(|l| l.starts_with("| ±7.0 rad/s | 3 |"))
            .expect("level row");
        assert!(row.contains("b (10 → 11 strides, +0.0 %)"), "{row}");
        assert!(row.contains("c (10 → 10 strides, +5.0 %)"), "{row}");
        assert!(!row.contains("a ("), "{row}");
        assert!(row.ends_with("**missed** |"), "{row}");
    }
}
