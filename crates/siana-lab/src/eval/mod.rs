//! Evaluation of an analysis against a reference (SPEC §8): one-to-one
//! matching of events and strides, RMSE, bias, ICC(2,1) and ICC(3,1)
//! (Shrout & Fleiss 1979), Bland–Altman limits and plot, detection
//! sensitivity / precision / specificity.
//!
//! ```no_run
//! use siana_lab::eval::{evaluate, render_text, AnalysisJson, EvaluationSettings, Reference};
//! # fn main() -> Result<(), siana_lab::eval::EvalError> {
//! let analysis = AnalysisJson::from_path("trial.analysis.json".as_ref())?;
//! let reference = Reference::from_pyshoe_csv("TRIAL.reference.csv".as_ref())?;
//! let evaluation = evaluate(&analysis, &reference, &EvaluationSettings::default())?;
//! print!("{}", render_text(&evaluation));
//! # Ok(()) }
//! ```

pub mod analysis;
pub mod detection;
pub mod dynamics;
pub mod error;
pub mod evaluate;
pub mod fmt;
pub mod grf;
pub mod matching;
pub mod metric;
mod parse;
pub mod plot;
pub mod pool;
pub mod reference;
pub mod stats;
pub mod text;

pub use analysis::{AnalysisEvents, AnalysisInput, AnalysisJson, AnalysisSummary, StrideRecord};
pub use detection::{DetectionCounts, DetectionRates};
pub use error::EvalError;
pub use evaluate::{
    evaluate, Detection, Evaluation, EvaluationSettings, EventEvaluation, EventReferenceKind,
    MetricEvaluation, StrideEvaluation, TotalDistance,
};
pub use matching::{
    match_events, match_strides, match_windows, EventMatching, EventPair, EventWindow, Span,
    StrideMatching, StridePair,
};
pub use metric::{Event, Metric};
pub use parse::TRUTH_FORMAT;
pub use plot::bland_altman_svg;
pub use reference::{
    Coverage, EventBounds, EventReference, EventTimes, Reference, ReferenceFormat, ReferenceStride,
};
pub use stats::{Agreement, BlandAltman, MeanSquares, PairedValue};
pub use text::render_text;
