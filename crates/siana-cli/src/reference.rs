//! Reference files for evaluation (`siana evaluate`, `analyze --reference`,
//! `siana.evaluate`): their formats, told from the file, and reading them
//! into [`Reference`].

use std::path::Path;

use clap::ValueEnum;
use siana_lab::eval::Reference;

use crate::error::UsageError;

/// Reference file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReferenceFormat {
    /// The simulator's PREFIX.truth.json: exact events and all metrics.
    Truth,
    /// A pyshoe-vicon TRIAL.reference.csv: stride length, foot height, mean speed, event bounds.
    Pyshoe,
    /// A gaitmap-walk *_foot.reference.csv: mocap events and stride length.
    Gaitmap,
}

fn usage(e: siana_lab::eval::EvalError) -> UsageError {
    UsageError(e.to_string())
}

/// The reference format from the flag, or from the file itself.
pub fn reference_format(
    path: &Path,
    flag: Option<ReferenceFormat>,
) -> Result<ReferenceFormat, UsageError> {
    if let Some(f) = flag {
        return Ok(f);
    }
    let name = path.display();
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    {
        return Ok(ReferenceFormat::Truth);
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| UsageError(format!("{name}: cannot read: {e}")))?;
    let header = text.lines().next().unwrap_or("");
    if header.contains("still_end_s") {
        Ok(ReferenceFormat::Pyshoe)
    } else if header.contains("initial_contact_s") {
        Ok(ReferenceFormat::Gaitmap)
    } else {
        Err(UsageError(format!(
            "{name}: line 1: cannot tell the reference format from the header; pass --reference-format truth|pyshoe|gaitmap"
        )))
    }
}

/// Reads a reference in the given format.
pub fn load_reference(
    path: &Path,
    format: ReferenceFormat,
    left: Option<&Path>,
) -> Result<Reference, UsageError> {
    match format {
        ReferenceFormat::Truth => Reference::from_truth_json(path),
        ReferenceFormat::Pyshoe => Reference::from_pyshoe_csv(path),
        ReferenceFormat::Gaitmap => Reference::from_gaitmap_csv(path, left),
    }
    .map_err(usage)
}
