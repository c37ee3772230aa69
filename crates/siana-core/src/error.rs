//! Errors of the core. Each names the parameter or input it is about.

use alloc::string::String;

/// Why a stage refused its settings or its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoreError {
    /// A setting is out of its valid range.
    #[error("invalid setting `{name}`: {reason}")]
    InvalidSetting { name: &'static str, reason: String },
    /// The input cannot be processed (too short, non-finite, no rest, …).
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// No still period to calibrate from (numbers only: what was looked for
    /// and what was seen instead).
    #[error("invalid input: {0}")]
    NoRest(crate::calibration::rest::NoRestFound),
}

impl CoreError {
    pub fn setting(name: &'static str, reason: impl Into<String>) -> Self {
        CoreError::InvalidSetting {
            name,
            reason: reason.into(),
        }
    }
    pub fn input(reason: impl Into<String>) -> Self {
        CoreError::InvalidInput(reason.into())
    }

    /// Settings validation shared by the stages: every `(name, value)` must
    /// be a finite number above zero; the first that is not is named.
    pub fn require_positive(values: &[(&'static str, f64)]) -> Result<(), CoreError> {
        match values.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            Some(&(name, v)) => Err(CoreError::setting(
                name,
                alloc::format!("must be a positive number, got {v}"),
            )),
            None => Ok(()),
        }
    }
}
