//! The report's charts, drawn by plotters' SVG backend into strings that the
//! page inlines. Every chart is a grid of panels sharing one style; colours
//! are fixed so the page is the same for the same analysis.

use plotters::coord::Shift;
use plotters::prelude::*;

/// Right landing (D_o), right toe-off (D_f), left landing (I_o).
pub const LANDING: RGBColor = RGBColor(214, 39, 40);
pub const TOE_OFF: RGBColor = RGBColor(31, 119, 180);
pub const LEFT_LANDING: RGBColor = RGBColor(44, 160, 44);
pub const SIGNAL: RGBColor = RGBColor(60, 60, 60);
pub const BEFORE: RGBColor = RGBColor(255, 127, 14);
pub const AFTER: RGBColor = RGBColor(31, 119, 180);
const GRID: RGBColor = RGBColor(225, 225, 225);
const FONT: &str = "sans-serif";

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("drawing a report chart: {e}")
}

/// A line or a set of dots of one panel.
pub struct Trace {
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    /// Dots instead of a line.
    pub dots: bool,
}

/// A vertical mark across a panel (an event) or a horizontal one (a level).
#[derive(Clone, Copy)]
pub enum Mark {
    X(f64, RGBColor),
    Y(f64, RGBColor, bool),
    /// A shaded span of x.
    Span(f64, f64, RGBColor),
}

/// One panel of a grid: title, axis labels, traces, marks, bars.
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub traces: Vec<Trace>,
    pub marks: Vec<Mark>,
    /// Histogram bars: (left edge, right edge, count).
    pub bars: Vec<(f64, f64, f64)>,
    /// Fixed x range (default: covering the data).
    pub x_range: Option<(f64, f64)>,
}

impl Panel {
    pub fn new(title: impl Into<String>, x_label: &str, y_label: &str) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            traces: Vec::new(),
            marks: Vec::new(),
            bars: Vec::new(),
            x_range: None,
        }
    }
}

/// `[min, max]` of finite values, padded by 5 % (a constant gets ±1 or
/// ±10 %), or `(0, 1)` with no finite value.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * lo.abs().max(1.0) {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Decimals that tell apart the ~5 ticks of an axis spanning `span`: the
/// tick step is about span/5, and ⌈−log₁₀ step⌉ decimals show it.
fn decimals(span: f64) -> usize {
    if !(span.is_finite() && span > 0.0) {
        return 2;
    }
    (-(span / 5.0).log10()).ceil().clamp(0.0, 5.0) as usize
}

/// A tick label: fixed decimals, no "-0".
fn label(v: f64, decimals: usize) -> String {
    siana_lab::eval::fmt::fixed(v, decimals)
}

fn draw_panel(area: &Area<'_>, p: &Panel) -> anyhow::Result<()> {
    let (x0, x1) = p.x_range.unwrap_or_else(|| {
        range(
            p.traces
                .iter()
                .flat_map(|t| t.points.iter().map(|q| q.0))
                .chain(p.bars.iter().flat_map(|b| [b.0, b.1])),
        )
    });
    let (y0, y1) = range(
        p.traces
            .iter()
            .flat_map(|t| {
                t.points
                    .iter()
                    .filter(|q| q.0 >= x0 && q.0 <= x1)
                    .map(|q| q.1)
            })
            .chain(p.bars.iter().flat_map(|b| [0.0, b.2]))
            .chain(p.marks.iter().filter_map(|m| match m {
                Mark::Y(y, _, _) => Some(*y),
                _ => None,
            })),
    );
    let (fx, fy) = (decimals(x1 - x0), decimals(y1 - y0));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 15))
        .margin(6)
        .margin_right(14)
        .x_label_area_size(34)
        .y_label_area_size(58)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_labels(6)
        .y_labels(5)
        .x_label_formatter(&|v| label(*v, fx))
        .y_label_formatter(&|v| label(*v, fy))
        .label_style((FONT, 11))
        .axis_desc_style((FONT, 12))
        .light_line_style(WHITE)
        .bold_line_style(GRID)
        .draw()
        .map_err(err)?;
    for m in &p.marks {
        match *m {
            Mark::Span(a, b, c) => {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a.max(x0), y0), (b.min(x1), y1)],
                        c.mix(0.15).filled(),
                    )))
                    .map_err(err)?;
            }
            Mark::X(x, c) if x >= x0 && x <= x1 => {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(x, y0), (x, y1)],
                        c.mix(0.7).stroke_width(1),
                    )))
                    .map_err(err)?;
            }
            _ => {}
        }
    }
    for b in &p.bars {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(b.0, 0.0), (b.1, b.2)],
                AFTER.mix(0.6).filled(),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(b.0, 0.0), (b.1, b.2)],
                WHITE.stroke_width(1),
            )))
            .map_err(err)?;
    }
    for t in &p.traces {
        let pts = t
            .points
            .iter()
            .copied()
            .filter(|q| q.0.is_finite() && q.1.is_finite());
        if t.dots {
            chart
                .draw_series(pts.map(|q| Circle::new(q, 3, t.color.mix(0.8).filled())))
                .map_err(err)?;
        } else {
            chart
                .draw_series(LineSeries::new(pts, t.color.stroke_width(1)))
                .map_err(err)?;
        }
    }
    for m in &p.marks {
        if let Mark::Y(y, c, dashed) = *m {
            let line = vec![(x0, y), (x1, y)];
            if dashed {
                chart
                    .draw_series(std::iter::once(plotters::element::DashedPathElement::new(
                        line,
                        6,
                        4,
                        c.stroke_width(1),
                    )))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(std::iter::once(PathElement::new(line, c.stroke_width(2))))
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}

/// Panels in a grid of `cols` columns, each `w × h` pixels, as one SVG.
pub fn grid(panels: &[Panel], cols: usize, w: u32, h: u32) -> anyhow::Result<String> {
    let cols = cols.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w * cols as u32, h * rows as u32))
            .into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let areas = root.split_evenly((rows, cols));
        for (area, panel) in areas.iter().zip(panels) {
            draw_panel(area, panel)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Min/max envelope of `values` in `buckets` columns: two points per column,
/// so a long run keeps its peaks at a few thousand points.
pub fn envelope(t0_s: f64, dt_s: f64, values: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    if values.len() <= 2 * buckets.max(1) {
        return values
            .iter()
            .enumerate()
            .map(|(i, &v)| (t0_s + i as f64 * dt_s, v))
            .collect();
    }
    let per = values.len().div_ceil(buckets.max(1));
    let mut out = Vec::with_capacity(2 * buckets);
    for (k, chunk) in values.chunks(per).enumerate() {
        let (lo, hi) = chunk
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let t = t0_s + (k * per) as f64 * dt_s;
        out.push((t, lo));
        out.push((t + (chunk.len() as f64 - 1.0) * dt_s, hi));
    }
    out
}

/// Histogram bars of finite `values`: Sturges' ⌈log₂ n⌉ + 1 bins between
/// the extremes (at least 3).
pub fn histogram(values: &[f64]) -> Vec<(f64, f64, f64)> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return Vec::new();
    }
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let bins = ((v.len() as f64).log2().ceil() as usize + 1).max(3);
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0.0; bins];
    for x in v {
        let k = (((x - lo) / width) as usize).min(bins - 1);
        counts[k] += 1.0;
    }
    counts
        .iter()
        .enumerate()
        .map(|(k, &c)| (lo + k as f64 * width, lo + (k + 1) as f64 * width, c))
        .collect()
}
