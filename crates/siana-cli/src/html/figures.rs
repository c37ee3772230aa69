//! The report's figures from an analysis: which data goes in which panel.

use siana_core::metrics::StrideMetrics;
use siana_core::pipeline::Analysis;
use siana_core::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};
use siana_lab::eval::{BlandAltman, Evaluation};

use super::plots::{
    envelope, grid, histogram, Mark, Panel, Trace, AFTER, BEFORE, LANDING, LEFT_LANDING, SIGNAL,
    TOE_OFF,
};

const AXES: [&str; 3] = ["x (right)", "y (forward)", "z (up)"];

/// Strides shown in the readable window.
pub const WINDOW_STRIDES: usize = 5;

/// Columns of the whole-run figure: about one per pixel of a wide page.
const ENVELOPE_BUCKETS: usize = 1200;

/// The six calibrated signals as (title, unit, values), acc then gyro.
fn signals(calibrated: &ImuSeries) -> Vec<(String, &'static str, Vec<f64>)> {
    let mut out = Vec::new();
    for (axis, name) in AXES.iter().enumerate() {
        out.push((format!("acc {name}"), "m/s²", calibrated.acc_axis(axis)));
    }
    for (axis, name) in AXES.iter().enumerate() {
        out.push((format!("gyro {name}"), "rad/s", calibrated.gyr_axis(axis)));
    }
    out
}

pub fn event_marks(a: &Analysis) -> Vec<Mark> {
    let fs = a.sample_rate_hz;
    let e = &a.events;
    let mut marks = Vec::new();
    for (list, color) in [
        (&e.right_initial_contact, LANDING),
        (&e.right_toe_off, TOE_OFF),
        (&e.left_initial_contact, LEFT_LANDING),
    ] {
        marks.extend(list.iter().map(|&i| Mark::X(i as f64 / fs, color)));
    }
    marks
}

/// The readable window: [`WINDOW_STRIDES`] strides from the middle of the
/// run, or the first 5 s without strides.
pub fn window_s(a: &Analysis, duration_s: f64) -> (f64, f64) {
    let s = &a.strides;
    if s.is_empty() {
        return (0.0, duration_s.clamp(1e-3, 5.0));
    }
    let n = WINDOW_STRIDES.min(s.len());
    let first = (s.len() - n) / 2;
    let pad = 0.1;
    (
        (s[first].start_s - pad).max(0.0),
        (s[first + n - 1].end_s + pad).min(duration_s),
    )
}

/// The six signals with the events, over `(t0, t1)` (decimated to an
/// envelope when the span holds many samples).
pub fn signals_svg(
    a: &Analysis,
    calibrated: &ImuSeries,
    (t0, t1): (f64, f64),
    cols: usize,
    w: u32,
    h: u32,
    with_events: bool,
) -> anyhow::Result<String> {
    let fs = calibrated.sample_rate_hz;
    let i0 = ((t0 * fs).floor().max(0.0) as usize).min(calibrated.len());
    let i1 = ((t1 * fs).ceil().max(0.0) as usize).clamp(i0, calibrated.len());
    let mut marks = vec![Mark::Span(
        a.calibration.rest_s.0,
        a.calibration.rest_s.1,
        SIGNAL,
    )];
    if with_events {
        marks.extend(event_marks(a));
    }
    let panels: Vec<Panel> = signals(calibrated)
        .into_iter()
        .map(|(title, unit, v)| {
            let mut p = Panel::new(format!("{title} ({unit})"), "time (s)", unit);
            p.traces.push(Trace {
                points: envelope(i0 as f64 / fs, 1.0 / fs, &v[i0..i1], ENVELOPE_BUCKETS),
                color: SIGNAL,
                dots: false,
            });
            p.marks = marks.clone();
            p.x_range = Some((t0, t1.max(t0 + 1e-3)));
            p
        })
        .collect();
    grid(&panels, cols, w, h)
}

/// A per-stride metric of the report: title, unit, value.
pub type MetricOf = (
    &'static str,
    &'static str,
    fn(&StrideMetrics) -> Option<f64>,
);

/// The main metrics, and the force/energy ones when a mass was given.
pub fn main_metrics(strides: &[StrideMetrics]) -> Vec<MetricOf> {
    let mut m: Vec<MetricOf> = vec![
        ("stride length", "m", |s| Some(s.stride_length_m)),
        ("stride time", "s", |s| Some(s.stride_time_s)),
        ("stance time", "s", |s| s.stance_time_s),
        ("swing time", "s", |s| s.swing_time_s),
        ("foot vertical oscillation, eq. 44", "m", |s| {
            Some(s.vertical_oscillation_m)
        }),
        ("mean speed (L/T)", "m/s", |s| Some(s.mean_speed_m_s)),
    ];
    if strides.iter().any(|s| s.landing_force_n.is_some()) {
        m.push(("foot inertial force at landing, eq. 47", "N", |s| {
            s.landing_force_n
        }));
        m.push(("foot power, eq. 51", "W", |s| s.power_w));
    }
    m
}

/// The running dynamics (docs/metrics.md), those with a value in some stride.
pub fn dynamics_metrics(strides: &[StrideMetrics]) -> Vec<MetricOf> {
    let all: [MetricOf; 7] = [
        (
            "peak vertical force, spring–mass (Morin 2005)",
            "BW",
            |s| s.peak_vertical_force_bw,
        ),
        ("COM vertical oscillation, spring–mass", "m", |s| {
            s.com_vertical_oscillation_m
        }),
        ("vertical stiffness, spring–mass", "kN/m", |s| {
            s.vertical_stiffness_kn_m
        }),
        ("leg stiffness, spring–mass", "kN/m", |s| {
            s.leg_stiffness_kn_m
        }),
        (
            "running power, 1 W/kg per m/s × Minetti grade",
            "W/kg",
            |s| s.running_power_w_kg,
        ),
        ("impact peak", "g", |s| s.impact_peak_g),
        ("braking peak", "g", |s| s.braking_peak_g),
    ];
    all.into_iter()
        .filter(|(_, _, f)| strides.iter().any(|s| f(s).is_some()))
        .collect()
}

/// Most strides whose trend points are drawn as dots too.
const TREND_DOTS_MAX: usize = 80;

/// Each main metric against the stride's start time.
pub fn trends_svg(strides: &[StrideMetrics]) -> anyhow::Result<String> {
    trends_of_svg(strides, main_metrics(strides))
}

/// Each metric of `metrics` against the stride's start time.
pub fn trends_of_svg(strides: &[StrideMetrics], metrics: Vec<MetricOf>) -> anyhow::Result<String> {
    let panels: Vec<Panel> = metrics
        .into_iter()
        .map(|(name, unit, f)| {
            let mut p = Panel::new(format!("{name} ({unit})"), "stride start (s)", unit);
            let points: Vec<(f64, f64)> = strides
                .iter()
                .filter_map(|s| f(s).map(|v| (s.start_s, v)))
                .collect();
            p.traces.push(Trace {
                points: points.clone(),
                color: AFTER,
                dots: false,
            });
            // Dots only while they stay apart (a few per 100 px).
            if strides.len() <= TREND_DOTS_MAX {
                p.traces.push(Trace {
                    points,
                    color: AFTER,
                    dots: true,
                });
            }
            p
        })
        .collect();
    grid(&panels, 2, 520, 230)
}

/// A histogram of each main metric.
pub fn distributions_svg(strides: &[StrideMetrics]) -> anyhow::Result<String> {
    let panels: Vec<Panel> = main_metrics(strides)
        .into_iter()
        .map(|(name, unit, f)| {
            let mut p = Panel::new(format!("{name} ({unit})"), unit, "strides");
            let v: Vec<f64> = strides.iter().filter_map(f).collect();
            p.bars = histogram(&v);
            p
        })
        .collect();
    grid(&panels, 3, 347, 230)
}

/// |a| and |ω| over the rest, raw (after units and axes only) and
/// calibrated: a good calibration puts |a| on g and |ω| on 0.
pub fn calibration_svg(
    raw: &ImuSeries,
    calibrated: &ImuSeries,
    a: &Analysis,
) -> anyhow::Result<String> {
    let fs = raw.sample_rate_hz;
    let (r0, r1) = a.calibration.rest_s;
    let i0 = ((r0 * fs).round().max(0.0) as usize).min(raw.len());
    let i1 = ((r1 * fs).round().max(0.0) as usize).clamp(i0, raw.len());
    let norm_trace = |s: &ImuSeries, acc: bool, color| {
        let v: Vec<f64> = (i0..i1)
            .map(|i| {
                if acc {
                    s.acc_m_s2[i].norm()
                } else {
                    s.gyr_rad_s[i].norm()
                }
            })
            .collect();
        Trace {
            points: envelope(i0 as f64 / fs, 1.0 / fs, &v, ENVELOPE_BUCKETS / 2),
            color,
            dots: false,
        }
    };
    let mut acc = Panel::new("|a| at rest (m/s²)", "time (s)", "m/s²");
    acc.traces = vec![
        norm_trace(raw, true, BEFORE),
        norm_trace(calibrated, true, AFTER),
    ];
    acc.marks = vec![Mark::Y(STANDARD_GRAVITY_M_S2, SIGNAL, true)];
    let mut gyr = Panel::new("|ω| at rest (rad/s)", "time (s)", "rad/s");
    gyr.traces = vec![
        norm_trace(raw, false, BEFORE),
        norm_trace(calibrated, false, AFTER),
    ];
    gyr.marks = vec![Mark::Y(0.0, SIGNAL, true)];
    grid(&[acc, gyr], 2, 520, 260)
}

/// Bland–Altman panels (Altman & Bland 1983) of every event and metric
/// with at least two exact pairs.
pub fn bland_altman_svg(e: &Evaluation) -> anyhow::Result<Option<String>> {
    let z = e.settings.loa_multiplier;
    let mut sets: Vec<(String, String, Vec<siana_lab::eval::PairedValue>)> = e
        .events
        .iter()
        .map(|ev| {
            (
                format!("{} ({})", ev.event.key(), ev.symbol),
                "s".to_string(),
                ev.paired_values(),
            )
        })
        .collect();
    sets.extend(
        e.strides
            .metrics
            .iter()
            .map(|m| (m.metric.key().to_string(), m.unit.clone(), m.pairs.clone())),
    );
    let panels: Vec<Panel> = sets
        .into_iter()
        .filter_map(|(title, unit, pairs)| {
            let ba = BlandAltman::from_pairs(&pairs, z)?;
            let mut p = Panel::new(
                title,
                &format!("mean of the two ({unit})"),
                &format!("detected − reference ({unit})"),
            );
            p.traces.push(Trace {
                points: pairs.iter().map(|q| (q.mean(), q.difference())).collect(),
                color: AFTER,
                dots: true,
            });
            p.marks = vec![
                Mark::Y(0.0, GRID_MARK, true),
                Mark::Y(ba.mean_difference, LANDING, false),
                Mark::Y(ba.lower_limit, BEFORE, true),
                Mark::Y(ba.upper_limit, BEFORE, true),
            ];
            Some(p)
        })
        .collect();
    if panels.is_empty() {
        return Ok(None);
    }
    grid(&panels, 2, 520, 300).map(Some)
}

const GRID_MARK: plotters::style::RGBColor = plotters::style::RGBColor(150, 150, 150);
