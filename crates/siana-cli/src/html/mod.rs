//! `analyze --report FILE`: one self-contained HTML page (inline CSS and
//! SVG, no script, nothing fetched) to look at a run before reading it:
//! summary, the six signals with the detected events, per-stride trends and
//! distributions, the calibration, and the agreement with a reference.

mod figures;
pub mod path;
mod plots;

use std::fmt::Write;

use siana_lab::eval::fmt::{agreement_cells, fixed, percent};
use siana_lab::eval::{evaluate, AnalysisJson, Evaluation, EvaluationSettings};

use crate::cli::ReportBatchArgs;
use crate::error::UsageError;
use crate::output::{self, thesis_summary, Exporter, Report};
use siana_cli::reference::{load_reference, reference_format};
use siana_core::sensor::ImuSeries;

const STYLE: &str = include_str!("report.css");

/// HTML-escapes text for element content and attribute values.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

/// The analysis against `--reference`, through the same JSON contract that
/// `siana evaluate` reads.
fn evaluation(report: &Report<'_>, flags: &ReportBatchArgs) -> anyhow::Result<Option<Evaluation>> {
    let Some(path) = &flags.reference else {
        return Ok(None);
    };
    let format = reference_format(path, flags.reference_format)?;
    let reference = load_reference(path, format, flags.left_reference.as_deref())?;
    let json = String::from_utf8(output::json::Json.render(report)?)?;
    let analysis = AnalysisJson::from_json_str(&json, report.input_path)
        .map_err(|e| UsageError(e.to_string()))?;
    let e = evaluate(&analysis, &reference, &EvaluationSettings::default())
        .map_err(|e| UsageError(e.to_string()))?;
    Ok(Some(e))
}

fn table(out: &mut String, head: &[&str], rows: &[Vec<String>]) {
    out.push_str("<table><thead><tr>");
    for h in head {
        let _ = write!(out, "<th>{}</th>", escape(h));
    }
    out.push_str("</tr></thead><tbody>");
    for r in rows {
        out.push_str("<tr>");
        for c in r {
            let _ = write!(out, "<td>{}</td>", escape(c));
        }
        out.push_str("</tr>");
    }
    out.push_str("</tbody></table>\n");
}

fn figure(out: &mut String, svg: &str, caption: &str) {
    let _ = writeln!(
        out,
        "<figure>{svg}<figcaption>{}</figcaption></figure>",
        escape(caption)
    );
}

const LEGEND: &str = r#"<p class="legend"><span class="sw landing"></span>right landing D<sub>o</sub> <span class="sw toeoff"></span>right toe-off D<sub>f</sub> <span class="sw left"></span>left landing I<sub>o</sub> <span class="sw rest"></span>rest used for the calibration</p>"#;

fn summary_rows(r: &Report<'_>) -> Vec<Vec<String>> {
    let s = &r.analysis.summary;
    let mut rows = Vec::new();
    for (name, v, digits, unit) in thesis_summary(s) {
        rows.push(vec![name.to_string(), with_unit(v, digits, unit)]);
        if name == "speed (eq. 45)" {
            rows.push(vec![
                "mean speed (L/T)".to_string(),
                with_unit(s.mean_stride_speed_m_s, 3, "m/s"),
            ]);
        }
    }
    rows.push(vec!["step count".into(), s.step_count.to_string()]);
    rows.push(vec!["stride count".into(), s.stride_count.to_string()]);
    for (name, v, digits, unit) in output::dynamics_summary(s) {
        if v.is_some() {
            rows.push(vec![
                format!("{name} (running dynamics)"),
                with_unit(v, digits, unit),
            ]);
        }
    }
    rows
}

/// `v` with its unit, or "—".
fn with_unit(v: Option<f64>, decimals: usize, unit: &str) -> String {
    v.map_or("—".to_string(), |x| {
        format!("{} {unit}", fixed(x, decimals))
    })
}

fn matrix_rows(name: &str, m: &[[f64; 3]; 3]) -> Vec<Vec<String>> {
    m.iter()
        .enumerate()
        .map(|(i, row)| {
            let mut r = vec![if i == 0 {
                name.to_string()
            } else {
                String::new()
            }];
            r.extend(row.iter().map(|x| fixed(*x, 5)));
            r
        })
        .collect()
}

fn agreement_section(out: &mut String, e: &Evaluation) -> anyhow::Result<()> {
    let _ = writeln!(
        out,
        "<section id=\"reference\"><h2>Agreement with the reference</h2><p class=\"meta\">{} reference <code>{}</code>; events match within ±{} s; limits of agreement mean ± {}·SD.</p>",
        escape(&format!("{:?}", e.reference_format).to_lowercase()),
        escape(&e.reference_source),
        fixed(e.settings.event_tolerance_s, 2),
        fixed(e.settings.loa_multiplier, 2)
    );
    let loa = |a: String, b: String| format!("{a} … {b}");
    let mut rows = Vec::new();
    for ev in &e.events {
        let mut r = vec![
            format!("{} ({})", ev.event.key(), ev.symbol),
            ev.reference_count.to_string(),
            ev.detected_count.to_string(),
            percent(ev.detection.rates.sensitivity),
            percent(ev.detection.rates.precision),
        ];
        r.extend(agreement_cells(ev.agreement.as_ref(), 3, loa));
        rows.push(r);
    }
    out.push_str("<h3>Events</h3>");
    table(
        out,
        &[
            "event",
            "reference",
            "detected",
            "sensitivity",
            "precision",
            "n",
            "RMSE (s)",
            "bias (s)",
            "ICC(2,1)",
            "ICC(3,1)",
            "limits of agreement (s)",
        ],
        &rows,
    );
    let st = &e.strides;
    let _ = write!(
        out,
        "<h3>Strides</h3><p>{} reference strides, {} detected, {} matched, {} missed, {} extra.</p>",
        st.reference_count,
        st.detected_count,
        st.pairs.len(),
        st.missed_reference.len(),
        st.extra_detected.len()
    );
    let rows: Vec<Vec<String>> = st
        .metrics
        .iter()
        .map(|m| {
            let mut r = vec![format!("{} ({})", m.metric.key(), m.unit)];
            r.extend(agreement_cells(m.agreement.as_ref(), 3, loa));
            r
        })
        .collect();
    table(
        out,
        &[
            "metric",
            "n",
            "RMSE",
            "bias",
            "ICC(2,1)",
            "ICC(3,1)",
            "limits of agreement",
        ],
        &rows,
    );
    if let Some(t) = &st.total_distance {
        let _ = write!(
            out,
            "<p>Distance over the {} matched strides: {} m detected, {} m reference.</p>",
            t.strides,
            fixed(t.detected_m, 2),
            fixed(t.reference_m, 2)
        );
    }
    match figures::bland_altman_svg(e)? {
        Some(svg) => figure(out, &svg, "Bland–Altman: difference against mean of each matched pair; solid line the mean difference, dashed the limits of agreement."),
        None => out.push_str("<p class=\"note\">No Bland–Altman plot: a plot needs at least two matched pairs with exact reference values.</p>"),
    }
    out.push_str("</section>\n");
    Ok(())
}

/// The whole page. `raw` is the recording as read (units and axes applied,
/// not calibrated).
pub fn render(
    r: &Report<'_>,
    raw: &ImuSeries,
    flags: &ReportBatchArgs,
    foot_path: Option<&path::FootPath>,
) -> anyhow::Result<String> {
    let evaluation = evaluation(r, flags)?;
    let a = r.analysis;
    // In the frame the analysis read: turned as the sensor sat on the foot.
    let mut calibrated = a.calibration.calibration.apply(raw);
    siana_core::sensor_yaw::turn_about_z(&mut calibrated, a.sensor_yaw.applied_deg);
    let duration = raw.duration_s();
    let mut o = String::new();
    let title = format!("SIANA Motion — {}", r.input_path);
    let _ = writeln!(
        o,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title><style>{STYLE}</style></head><body><main>",
        escape(&title)
    );
    let _ = writeln!(
        o,
        "<header><h1>{}</h1><p class=\"meta\">{} samples at {} Hz ({} s) · preset {} · method {} · siana {}</p></header>",
        escape(&title),
        r.samples,
        a.sample_rate_hz,
        fixed(duration, 1),
        escape(r.preset),
        escape(r.method),
        env!("CARGO_PKG_VERSION")
    );
    // Without a stride the path is a standing foot's dot: left out.
    let foot_path = foot_path.filter(|p| !p.is_empty() && !a.strides.is_empty());
    o.push_str("<nav><a href=\"#summary\">Summary</a><a href=\"#signals\">Signals</a>");
    if foot_path.is_some() {
        o.push_str("<a href=\"#path\">Foot path</a>");
    }
    o.push_str("<a href=\"#strides\">Strides</a><a href=\"#calibration\">Calibration</a>");
    if evaluation.is_some() {
        o.push_str("<a href=\"#reference\">Reference</a>");
    }
    o.push_str("</nav>\n");

    // Summary.
    o.push_str("<section id=\"summary\"><h2>Summary</h2><div class=\"cards\">");
    let s = &a.summary;
    for (label, value) in [
        ("strides", s.stride_count.to_string()),
        ("distance", format!("{} m", fixed(s.distance_m, 1))),
        ("stride length", with_unit(s.mean_stride_length_m, 2, "m")),
        // The summary's own cadence (120 / T_Tr per stride, averaged), as
        // stdout and the JSON give it.
        (
            "cadence",
            with_unit(s.mean_cadence_steps_min, 1, "steps/min"),
        ),
        ("mean speed", with_unit(s.mean_stride_speed_m_s, 2, "m/s")),
    ] {
        let _ = write!(
            o,
            "<div class=\"card\"><div class=\"v\">{}</div><div class=\"k\">{}</div></div>",
            escape(&value),
            label
        );
    }
    o.push_str("</div>");
    let e = &a.events;
    let (landings, toe_offs, other) = crate::input::foot::event_names(r.foot);
    let _ = write!(
        o,
        "<p>{} {landings}, {} {toe_offs}, {} {other}; {} complete strides.</p>",
        e.right_initial_contact.len(),
        e.right_toe_off.len(),
        e.left_initial_contact.len(),
        a.strides.len()
    );
    table(
        &mut o,
        &["metric (mean per stride)", "value"],
        &summary_rows(r),
    );
    for n in output::notes(r) {
        let _ = write!(o, "<p class=\"note\">Note: {}</p>", escape(&n));
    }
    o.push_str("</section>\n");

    // Signals.
    o.push_str("<section id=\"signals\"><h2>Signals</h2>");
    match r.foot {
        crate::input::Foot::Right | crate::input::Foot::Auto => o.push_str(LEGEND),
        // The same marks, named for a left-foot sensor.
        crate::input::Foot::Left => o.push_str(
            &LEGEND
                .replace("right landing", "LANDING")
                .replace("left landing", "right landing")
                .replace("LANDING", "left landing")
                .replace("right toe-off", "left toe-off"),
        ),
    }
    let win = figures::window_s(a, duration);
    let svg = figures::signals_svg(a, &calibrated, win, 2, 520, 220, true)?;
    figure(
        &mut o,
        &svg,
        &format!(
            "Calibrated signals, {}–{} s ({}), sensor frame: x right, y forward, z up.",
            fixed(win.0, 2),
            fixed(win.1, 2),
            match figures::WINDOW_STRIDES.min(a.strides.len()) {
                0 => "the start: no complete stride".to_string(),
                n => format!("{n} strides from the middle of the run"),
            }
        ),
    );
    let svg = figures::signals_svg(
        a,
        &calibrated,
        (0.0, duration),
        1,
        1040,
        150,
        a.strides.len() <= 150,
    )?;
    figure(
        &mut o,
        &svg,
        "The whole run (minimum/maximum envelope per column).",
    );
    o.push_str("</section>\n");

    // Foot path.
    if let Some(p) = foot_path {
        o.push_str("<section id=\"path\"><h2>Foot path</h2>");
        let svg = p.svg(a, win, figures::event_marks(a))?;
        figure(
            &mut o,
            &svg,
            &format!(
                "The trajectory the strides are read off (analyze --trajectory FILE writes it per sample): the whole run from above, in the sensor's axes at the rest, levelled, from where it starts (one line per part between time gaps), and the foot's height over the signals' window, {}–{} s, with the events.",
                fixed(win.0, 2),
                fixed(win.1, 2)
            ),
        );
        o.push_str("</section>\n");
    }

    // Strides.
    o.push_str("<section id=\"strides\"><h2>Strides</h2>");
    if a.strides.is_empty() {
        o.push_str("<p class=\"note\">No complete stride: nothing to plot.</p>");
    } else {
        figure(
            &mut o,
            &figures::trends_svg(&a.strides)?,
            "Per-stride values over the run.",
        );
        figure(
            &mut o,
            &figures::distributions_svg(&a.strides)?,
            "Distributions over the strides (Sturges bins).",
        );
        let dynamics = figures::dynamics_metrics(&a.strides);
        if !dynamics.is_empty() {
            o.push_str("<h3>Running dynamics</h3>");
            figure(
                &mut o,
                &figures::trends_of_svg(&a.strides, dynamics)?,
                "Running dynamics per stride (docs/metrics.md): the spring–mass model of Morin et al. 2005 from contact and flight times; running power 1 W/kg per m/s scaled by Minetti et al. 2002's grade factor; the foot's impact and braking peaks from the accelerometer.",
            );
        }
    }
    o.push_str("</section>\n");

    // Calibration.
    let c = &a.calibration;
    let _ = write!(
        o,
        "<section id=\"calibration\"><h2>Calibration</h2><p>Rest {}–{} s ({}). Loss (SPEC eq. 12 and 18), raw → calibrated: accelerometer {:.3e} → {:.3e}, gyroscope {:.3e} → {:.3e}.</p>",
        fixed(c.rest_s.0, 2),
        fixed(c.rest_s.1, 2),
        escape(&format!("{:?}", c.rest_source).to_lowercase()),
        c.report.accelerometer_loss_before,
        c.report.accelerometer_loss_after,
        c.report.gyroscope_loss_before,
        c.report.gyroscope_loss_after
    );
    figure(
        &mut o,
        &figures::calibration_svg(raw, &calibrated, a)?,
        "Before (orange: units and axes only) and after (blue: K_A a, K_ω(ω − b)) the calibration, over the rest; dashed: g = 9.80665 m/s² and 0 rad/s.",
    );
    let k = &c.calibration;
    let mut rows = matrix_rows("K_A", &k.k_a.0);
    rows.extend(matrix_rows("K_ω", &k.k_omega.0));
    let mut b = vec!["gyro bias b (rad/s)".to_string()];
    b.extend(k.gyro_bias_rad_s.0.iter().map(|x| fixed(*x, 5)));
    rows.push(b);
    table(&mut o, &["", "x", "y", "z"], &rows);
    o.push_str("</section>\n");

    if let Some(e) = &evaluation {
        agreement_section(&mut o, e)?;
    }
    o.push_str("<footer>Made by <code>siana analyze --report</code>. Metrics: docs/metrics.md; output keys: docs/output.md.</footer>\n</main></body></html>\n");
    Ok(o)
}
