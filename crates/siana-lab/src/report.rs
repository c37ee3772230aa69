//! `docs/accuracy.md`: evaluated trials grouped by dataset and method,
//! in tables shaped like the thesis's Tables 4, 5 and 7, with the thesis's
//! own numbers beside them (SPEC §4, §7).
//!
//! Pooling is [`crate::eval::pool`]'s: matched pairs of all trials of a
//! (dataset, method) pooled, statistics computed once over the pool. The
//! output depends only on the set of inputs, never on their order, the
//! clock or the machine.

use std::fmt::Write;

use crate::eval::fmt::{fixed, percent};
use crate::eval::{
    bland_altman_svg, Agreement, EvaluationSettings, Event, EventReferenceKind, Metric,
};

pub use crate::eval::pool::{
    pool, Dataset, PooledEvent, PooledGroup, PooledMetric, TrialEvaluation,
    PYSHOE_JOGGING_MAX_STRIDE_TIME_S,
};

/// What the header says about how the report was made.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportMeta {
    /// The command that regenerates the report.
    pub command: String,
    /// The git commit the report was produced from.
    pub git_commit: String,
    /// Directory (relative to the report) holding the SVGs of
    /// [`bland_altman_plots`], if they are written; the report links them.
    pub plot_dir: Option<String>,
}

/// One row of the thesis's Tables 4–5: n, RMSE, ICC (form not stated).
#[derive(Debug, Clone, Copy, PartialEq)]
struct ThesisStat {
    n: usize,
    rmse: f64,
    icc: f64,
}

const fn thesis(n: usize, rmse: f64, icc: f64) -> ThesisStat {
    ThesisStat { n, rmse, icc }
}

/// Thesis Table 4 (Cuadro 4): RMSE in s.
const THESIS_EVENTS: [(Event, ThesisStat); 3] = [
    (Event::RightInitialContact, thesis(104, 0.0507, 0.9988)),
    (Event::RightToeOff, thesis(101, 0.0486, 0.9998)),
    (Event::LeftInitialContact, thesis(97, 0.1767, 0.9861)),
];

/// Thesis Table 5 (Cuadro 5): L_Tr [m], V_Tr [m/s], O_Tr [m], L_To [m].
const THESIS_LENGTH: ThesisStat = thesis(103, 0.7566, 0.6024);
const THESIS_SPEED: ThesisStat = thesis(103, 2.3837, 0.6967);
const THESIS_OSCILLATION: ThesisStat = thesis(103, 0.0619, 0.5625);
const THESIS_DISTANCE: ThesisStat = thesis(9, 1.5431, 0.5044);

/// Thesis Table 7 (Cuadro 7): sensitivity, specificity of C_Tr and C_P.
const THESIS_STRIDE_DETECTION: (f64, f64) = (0.9720, 0.9554);
const THESIS_STEP_DETECTION: (f64, f64) = (0.9526, 0.9078);

fn thesis_metric(m: Metric) -> Option<ThesisStat> {
    match m {
        Metric::StrideLengthM => Some(THESIS_LENGTH),
        Metric::SpeedMS | Metric::MeanSpeedMS => Some(THESIS_SPEED),
        Metric::VerticalOscillationM => Some(THESIS_OSCILLATION),
        _ => None,
    }
}

/// Table 5's metrics first (SPEC §7 names), then any other the reference has.
const TABLE_5_ORDER: [Metric; 4] = [
    Metric::StrideLengthM,
    Metric::SpeedMS,
    Metric::MeanSpeedMS,
    Metric::VerticalOscillationM,
];

fn metric_label(m: Metric) -> String {
    let name = match m {
        Metric::StrideLengthM => "stride length L_Tr",
        Metric::SpeedMS => "speed V_Tr (eq. 45)",
        Metric::MeanSpeedMS => "mean speed L_Tr/T_Tr",
        Metric::VerticalOscillationM => "vertical oscillation O_Tr",
        other => other.key(),
    };
    format!("{name} [{}]", m.unit())
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// Renders the whole report (deterministic; see the module doc).
pub fn render_accuracy_markdown(trials: &[TrialEvaluation], meta: &ReportMeta) -> String {
    render_accuracy_markdown_with_targets(trials, None, meta)
}

/// [`render_accuracy_markdown`] with a section rendered apart (the
/// targets of `cargo xtask accuracy`) after the method notes.
pub fn render_accuracy_markdown_with_targets(
    trials: &[TrialEvaluation],
    targets: Option<&str>,
    meta: &ReportMeta,
) -> String {
    let groups = pool(trials);
    let settings = trials
        .first()
        .map_or_else(EvaluationSettings::default, |t| t.evaluation.settings);
    let mut s = String::new();
    let _ = writeln!(s, "# SIANA Motion — accuracy against references\n");
    let _ = writeln!(
        s,
        "<!-- GENERATED FILE: never edit by hand; the command that regenerates it is below. -->\n"
    );
    let _ = writeln!(
        s,
        "> Generated, never hand-edited. Regenerate with `{}`.  \n> Produced from commit `{}`.\n",
        meta.command, meta.git_commit
    );
    write_method(&mut s, &settings);
    if let Some(t) = targets {
        s.push_str(t);
    }
    if groups.is_empty() {
        let _ = writeln!(s, "No trials were evaluated.");
        return s;
    }
    write_trials(&mut s, &groups);
    write_events(&mut s, &groups);
    write_metrics(&mut s, &groups);
    write_detection(&mut s, &groups);
    if let Some(dir) = &meta.plot_dir {
        write_plot_links(&mut s, &groups, dir);
    }
    s
}

fn write_method(s: &mut String, settings: &EvaluationSettings) {
    let _ = writeln!(s, "## How these numbers are made\n");
    for line in [
        format!("- **Matching.** Detected events are matched one-to-one to reference events within ±{} s (optimal: most pairs, then least total |Δt|). A detected stride matches the reference stride whose swing it contains (and no other). Detections outside the reference's covered strides are not scored.", fixed(settings.event_tolerance_s, 2)),
        "- **Pooling.** Per dataset and method, the matched pairs of all trials are pooled and each statistic is computed once over the pool; n counts pairs. Total distance is Σ stride length over a trial's matched strides, one pair per trial. Detection counts are summed.".to_string(),
        format!("- **Statistics.** RMSE and bias of detected − reference. ICC(2,1) (two-way random, absolute agreement) and ICC(3,1) (two-way mixed, consistency), single measures, Shrout & Fleiss 1979; the thesis does not name its ICC form. Bland–Altman limits: mean ± {} SD. ICC of event *times* is near 1 whatever the error, because the times spread over the whole recording: read the RMSE.", settings.loa_multiplier),
        "- **pyshoe-vicon events.** VICON gives no exact contact times, only bounds from the still periods (toe-off after the foot starts moving, landing before it is still again, each on its side of mid-swing). They are used for detection counts only, never for timing errors.".to_string(),
        format!("- **Specificity.** The thesis does not define it. Its sensitivities reproduce as pooled TP/(TP+FN) from its Table 4 n (104/107 = 97.20 %, 201/211 = 95.26 %); its specificities do not reproduce as precision. Here: each stretch of scored time between the reference events' matching windows (one per gait cycle) is a negative; specificity = share of those stretches with no false detection. Precision = TP/(TP+FP) is given too. pyshoe bounds are widened by {} s for the still-edge uncertainty.", fixed(settings.bound_slack_s, 3)),
        "- **Thesis columns.** The thesis's own results on its own dataset (SPEC §4, §7): a different recording set, shown for scale, not as a paired comparison. Stride detection = D_o (C_Tr = #D_o), step detection = D_o + I_o (C_P).".to_string(),
    ] {
        let _ = writeln!(s, "{line}");
    }
    let _ = writeln!(s);
}

fn write_trials(s: &mut String, groups: &[PooledGroup]) {
    let _ = writeln!(s, "## Trials\n");
    let _ = writeln!(
        s,
        "| dataset | method | trials | reference strides | detected strides | matched strides |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|");
    for g in groups {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            g.dataset.label(),
            cell(&g.method),
            g.trials.len(),
            g.reference_strides,
            g.detected_strides,
            g.matched_strides
        );
    }
    let _ = writeln!(s);
}

fn agreement_cells(a: Option<&Agreement>, decimals: usize) -> String {
    crate::eval::fmt::agreement_cells(a, decimals, |lo, hi| format!("{lo} … {hi}")).join(" | ")
}

fn thesis_cells(t: Option<ThesisStat>) -> String {
    t.map_or_else(
        || "— | — | —".to_string(),
        |t| format!("{} | {} | {}", t.n, fixed(t.rmse, 4), fixed(t.icc, 4)),
    )
}

fn write_events(s: &mut String, groups: &[PooledGroup]) {
    let _ = writeln!(s, "## Events (thesis Table 4)\n");
    let _ = writeln!(s, "| dataset | method | event | n | RMSE [s] | bias [s] | ICC(2,1) | ICC(3,1) | LoA [s] | thesis n | thesis RMSE [s] | thesis ICC |");
    let _ = writeln!(
        s,
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for g in groups {
        for e in &g.events {
            let thesis = THESIS_EVENTS.iter().find(|t| t.0 == e.event).map(|t| t.1);
            let stats = match e.kind {
                EventReferenceKind::Exact => agreement_cells(
                    Agreement::from_pairs(&e.pairs, g.loa_multiplier).as_ref(),
                    4,
                ),
                EventReferenceKind::Bounded => format!(
                    "{} in bounds | counts only (bounded reference) | — | — | — | —",
                    e.counts.true_positives
                ),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {stats} | {} |",
                g.dataset.label(),
                cell(&g.method),
                e.event.symbol(),
                thesis_cells(thesis)
            );
        }
    }
    let _ = writeln!(s);
}

fn write_metrics(s: &mut String, groups: &[PooledGroup]) {
    let _ = writeln!(s, "## Stride metrics (thesis Table 5)\n");
    let _ = writeln!(s, "| dataset | method | metric | n | RMSE | bias | ICC(2,1) | ICC(3,1) | LoA | thesis n | thesis RMSE | thesis ICC |");
    let _ = writeln!(
        s,
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for g in groups {
        let ordered = TABLE_5_ORDER
            .iter()
            .filter_map(|m| g.metrics.iter().find(|p| p.metric == *m))
            .chain(
                g.metrics
                    .iter()
                    .filter(|p| !TABLE_5_ORDER.contains(&p.metric)),
            );
        let mut rows: Vec<(String, Option<Agreement>, Option<ThesisStat>)> = ordered
            .map(|p| {
                (
                    metric_label(p.metric),
                    Agreement::from_pairs(&p.pairs, g.loa_multiplier),
                    thesis_metric(p.metric),
                )
            })
            .collect();
        if !g.total_distance.is_empty() {
            // Put total distance right after Table 5's per-stride rows.
            let at = rows
                .iter()
                .position(|r| r.2.is_none())
                .unwrap_or(rows.len());
            rows.insert(
                at,
                (
                    "total distance L_To per trial [m]".to_string(),
                    Agreement::from_pairs(&g.total_distance, g.loa_multiplier),
                    Some(THESIS_DISTANCE),
                ),
            );
        }
        for (label, a, thesis) in rows {
            let _ = writeln!(
                s,
                "| {} | {} | {label} | {} | {} |",
                g.dataset.label(),
                cell(&g.method),
                agreement_cells(a.as_ref(), 3),
                thesis_cells(thesis)
            );
        }
    }
    let _ = writeln!(s);
}

fn write_detection(s: &mut String, groups: &[PooledGroup]) {
    let _ = writeln!(s, "## Detection (thesis Table 7)\n");
    let _ = writeln!(s, "| dataset | method | detection | TP | FN | FP | sensitivity | precision | specificity | thesis sensitivity | thesis specificity |");
    let _ = writeln!(s, "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for g in groups {
        for (name, counts, thesis) in [
            ("stride (D_o)", g.stride_detection, THESIS_STRIDE_DETECTION),
            ("step (D_o + I_o)", g.step_detection, THESIS_STEP_DETECTION),
        ] {
            let Some(c) = counts else { continue };
            let _ = writeln!(
                s,
                "| {} | {} | {name} | {} | {} | {} | {} | {} | {} | {} | {} |",
                g.dataset.label(),
                cell(&g.method),
                c.true_positives,
                c.false_negatives,
                c.false_positives,
                percent(c.sensitivity()),
                percent(c.precision()),
                percent(c.specificity()),
                percent(Some(thesis.0)),
                percent(Some(thesis.1))
            );
        }
    }
    let _ = writeln!(s);
}

fn slug(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '_' {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect()
}

/// `(file name, SVG)` of every pooled Bland–Altman plot with ≥ 2 pairs:
/// exact-reference events and metrics (and total distance), named
/// `{dataset}_{method}_{quantity}.svg`. Deterministic.
/// The metrics plotted: those of the thesis's Table 5 (its Figures 13–15
/// plot the events). The tables give every metric; plotting all of them
/// for every dataset and method would put hundreds of files in the repo.
pub const PLOTTED_METRICS: [Metric; 3] = [
    Metric::StrideLengthM,
    Metric::VerticalOscillationM,
    Metric::MeanSpeedMS,
];

pub fn bland_altman_plots(groups: &[PooledGroup]) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for g in groups {
        let base = format!("{}_{}", g.dataset.slug(), slug(&g.method));
        let title = |what: &str| format!("{} — {} — {what}", g.dataset.label(), g.method);
        for e in g
            .events
            .iter()
            .filter(|e| e.kind == EventReferenceKind::Exact)
        {
            let name = e.event.symbol().to_string();
            if let Some(svg) = bland_altman_svg(&e.pairs, g.loa_multiplier, &title(&name), "s") {
                out.push((format!("{base}_{}.svg", slug(&name)), svg));
            }
        }
        for m in g
            .metrics
            .iter()
            .filter(|m| PLOTTED_METRICS.contains(&m.metric))
        {
            let label = metric_label(m.metric);
            if let Some(svg) =
                bland_altman_svg(&m.pairs, g.loa_multiplier, &title(&label), m.metric.unit())
            {
                out.push((format!("{base}_{}.svg", m.metric.key()), svg));
            }
        }
        if let Some(svg) = bland_altman_svg(
            &g.total_distance,
            g.loa_multiplier,
            &title("total distance per trial"),
            "m",
        ) {
            out.push((format!("{base}_total_distance_m.svg"), svg));
        }
    }
    out
}

fn write_plot_links(s: &mut String, groups: &[PooledGroup], dir: &str) {
    let plots = bland_altman_plots(groups);
    if plots.is_empty() {
        return;
    }
    let _ = writeln!(s, "## Bland–Altman plots\n");
    for (name, _) in plots {
        let _ = writeln!(s, "- [{name}]({dir}/{name})");
    }
    let _ = writeln!(s);
}
