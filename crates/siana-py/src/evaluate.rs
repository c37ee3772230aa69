//! `siana.evaluate`: an analysis against a reference, as `siana evaluate
//! --json` computes it (the same reader of references, the same
//! `siana_lab::eval::evaluate`, the same serialisation).

use std::path::Path;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use siana_cli::error::UsageError;
use siana_cli::reference::{load_reference, reference_format, ReferenceFormat};
use siana_lab::eval::{evaluate, AnalysisJson, EvaluationSettings};

fn run(
    analysis_json: &str,
    source: &str,
    reference: &str,
    format: Option<&str>,
    left_reference: Option<&str>,
    tolerance_s: f64,
) -> Result<String, UsageError> {
    let analysis = AnalysisJson::from_json_str(analysis_json, source)
        .map_err(|e| UsageError(e.to_string()))?;
    let format = format
        .map(|f| crate::options::choice::<ReferenceFormat>("reference_format", f))
        .transpose()?;
    let path = Path::new(reference);
    let format = reference_format(path, format)?;
    if left_reference.is_some() && format != ReferenceFormat::Gaitmap {
        return Err(UsageError(
            "left_reference is the other foot's gaitmap reference; it applies to reference_format=\"gaitmap\" only".into(),
        ));
    }
    let reference = load_reference(path, format, left_reference.map(Path::new))?;
    let settings = EvaluationSettings {
        event_tolerance_s: tolerance_s,
        ..EvaluationSettings::default()
    };
    let evaluation =
        evaluate(&analysis, &reference, &settings).map_err(|e| UsageError(e.to_string()))?;
    serde_json::to_string(&evaluation)
        .map_err(|e| UsageError(format!("cannot render the evaluation: {e}")))
}

/// The evaluation JSON of `analysis_json` (what `siana analyze --json`
/// writes; `source` names it in errors) against the reference file.
#[pyfunction]
#[pyo3(signature = (analysis_json, source, reference, reference_format, left_reference, tolerance_s))]
pub fn evaluate_json(
    py: Python<'_>,
    analysis_json: &str,
    source: &str,
    reference: &str,
    reference_format: Option<&str>,
    left_reference: Option<&str>,
    tolerance_s: f64,
) -> PyResult<String> {
    py.detach(|| {
        run(
            analysis_json,
            source,
            reference,
            reference_format,
            left_reference,
            tolerance_s,
        )
    })
    .map_err(|e| PyValueError::new_err(e.0))
}
