//! References to evaluate against, in one shape whatever their source.
//!
//! Three formats (parsers in `parse.rs`):
//!
//! - **truth** (simulator JSON `siana-truth/1`): exact D_o, D_f, I_o times
//!   and every metric; strides `[D_o(i), D_o(i+1))` like the analysis. The
//!   whole recording is scored. Swing anchor of a stride: the middle of its
//!   swing, `end_s − swing_time_s / 2`; without a swing time, the middle of
//!   `[toe-off, end_s)` for the first right toe-off inside the stride;
//!   without either, the stride's middle.
//! - **gaitmap** (mocap, `*_foot.reference.csv`): strides mid-stance to
//!   mid-stance; `initial_contact_s` / `toe_off_s` of the right file are
//!   exact D_o / D_f, those of the left file (optional) exact I_o. Swing
//!   anchor: `(toe_off_s + initial_contact_s) / 2`. Metric: stride length.
//! - **pyshoe** (VICON, `TRIAL.reference.csv`): strides mid-stance to
//!   mid-stance with the edges of the still periods. There are no exact
//!   events; the data only bound them: toe-off lies after `still_end_s`,
//!   landing before `next_still_start_s`, and both on their own side of
//!   the swing. With swing anchor `a = (still_end_s + next_still_start_s)/2`
//!   the derived bounds are D_f ∈ `[still_end_s, a]` and
//!   D_o ∈ `[a, next_still_start_s]`. They are used **only to count**
//!   detections (hit / miss / extra) — never to compute a timing error.
//!   Metrics: stride length, vertical oscillation (`max_foot_height_m`)
//!   and mean speed.
//!
//! Stride lengths compare across stride definitions (mid-stance vs landing
//! boundaries) because the foot is in stance at both: the displacement
//! between consecutive stances is the same whichever stance instant bounds
//! the stride.
//!
//! Coverage: gaitmap and pyshoe list only some strides (pyshoe drops turns
//! and stops). Detections outside the reference's covered spans (runs of
//! contiguous reference strides) are *unscored*: neither hit nor extra.

use serde::{Deserialize, Serialize};

use super::analysis::StrideRecord;
use super::matching::Span;

/// Which kind of file the reference came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceFormat {
    Truth,
    Gaitmap,
    Pyshoe,
}

/// Where detections are scored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coverage {
    /// The whole recording (complete truth).
    Everywhere,
    /// Only inside these spans (sorted, disjoint).
    Spans(Vec<Span>),
}

impl Coverage {
    /// Whether time `t` is scored.
    pub fn contains(&self, t: f64) -> bool {
        match self {
            Coverage::Everywhere => true,
            Coverage::Spans(spans) => spans.iter().any(|s| s.contains(t)),
        }
    }

    /// The scored spans, with `Everywhere` cut to `recording` (if known).
    pub fn spans(&self, recording: Option<Span>) -> Vec<Span> {
        match self {
            Coverage::Everywhere => recording.into_iter().collect(),
            Coverage::Spans(s) => s.clone(),
        }
    }
}

/// Bounds on an event that the reference does not time exactly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EventBounds {
    pub earliest_s: f64,
    pub latest_s: f64,
}

/// Reference times of one event type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventTimes {
    /// Exact times (truth, mocap).
    Exact(Vec<f64>),
    /// Only bounds (pyshoe); used for detection counts, not timing errors.
    Bounded(Vec<EventBounds>),
}

impl EventTimes {
    /// Number of reference events.
    pub fn len(&self) -> usize {
        match self {
            EventTimes::Exact(t) => t.len(),
            EventTimes::Bounded(b) => b.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The reference for one event type and where it is scored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventReference {
    pub times: EventTimes,
    pub coverage: Coverage,
}

/// One reference stride: its span, swing anchor and metric values (only
/// those the format provides are `Some`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceStride {
    pub record: StrideRecord,
    /// A time inside this stride's swing (see the module doc).
    pub swing_anchor_s: f64,
}

/// A reference, whatever its source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    pub format: ReferenceFormat,
    /// File(s) it was read from.
    pub source: String,
    /// Simulator speed (truth only).
    pub nominal_speed_m_s: Option<f64>,
    pub right_initial_contact: Option<EventReference>,
    pub right_toe_off: Option<EventReference>,
    pub left_initial_contact: Option<EventReference>,
    pub strides: Vec<ReferenceStride>,
    /// Where detected strides are scored.
    pub stride_coverage: Coverage,
}

impl Reference {
    /// The reference of one event type, if the format has it.
    pub fn event(&self, event: super::metric::Event) -> Option<&EventReference> {
        use super::metric::Event;
        match event {
            Event::RightInitialContact => self.right_initial_contact.as_ref(),
            Event::RightToeOff => self.right_toe_off.as_ref(),
            Event::LeftInitialContact => self.left_initial_contact.as_ref(),
        }
    }

    /// The still-period edges of reference stride `i` where the format
    /// bounds its events (PyShoe): `(still_end_s, next_still_start_s)`,
    /// the end of the still period it starts in and the start of the one
    /// it ends in (the toe-off's earliest and the landing's latest bound).
    pub fn still_edges(&self, i: usize) -> Option<(f64, f64)> {
        let bound = |e: &Option<EventReference>| match e.as_ref().map(|e| &e.times) {
            Some(EventTimes::Bounded(b)) => b.get(i).copied(),
            _ => None,
        };
        Some((
            bound(&self.right_toe_off)?.earliest_s,
            bound(&self.right_initial_contact)?.latest_s,
        ))
    }

    /// Median reference stride duration (`end_s − start_s`), if any.
    pub fn median_stride_time_s(&self) -> Option<f64> {
        let mut t: Vec<f64> = self
            .strides
            .iter()
            .map(|s| s.record.end_s - s.record.start_s)
            .filter(|t| t.is_finite())
            .collect();
        if t.is_empty() {
            return None;
        }
        t.sort_by(f64::total_cmp);
        let m = t.len() / 2;
        Some(if t.len() % 2 == 1 {
            t[m]
        } else {
            0.5 * (t[m - 1] + t[m])
        })
    }
}

/// Spans of runs of contiguous strides: a new run starts when a stride
/// begins more than `gap_s` after the previous one ended.
pub(crate) fn contiguous_spans(strides: &[(f64, f64)], gap_s: f64) -> Vec<Span> {
    let mut spans: Vec<Span> = Vec::new();
    for &(start_s, end_s) in strides {
        match spans.last_mut() {
            Some(last) if start_s - last.end_s <= gap_s && start_s >= last.start_s => {
                last.end_s = last.end_s.max(end_s);
            }
            _ => spans.push(Span { start_s, end_s }),
        }
    }
    spans
}
