//! Errors of the simulator and its writers.

/// Why a simulation or a writer failed.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A setting is out of its valid range; `name` is the field.
    #[error("invalid simulation setting `{name}`: {reason}")]
    InvalidSetting { name: &'static str, reason: String },
    /// Writing an output failed.
    #[error("could not write the simulation output: {0}")]
    Io(#[from] std::io::Error),
    /// Serialising the truth failed.
    #[error("could not serialise the truth JSON: {0}")]
    Json(#[from] serde_json::Error),
}

impl SimError {
    pub fn setting(name: &'static str, reason: impl Into<String>) -> Self {
        SimError::InvalidSetting {
            name,
            reason: reason.into(),
        }
    }
}

/// `Ok` when `lo ≤ v ≤ hi` and `v` is finite.
pub(crate) fn range(name: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), SimError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(SimError::setting(
            name,
            format!("must be within [{lo}, {hi}], got {v}"),
        ))
    }
}
