//! The parts of the `siana` command that other targets reuse: reading
//! recordings ([`input`]), the output contract ([`output`], docs/output.md),
//! analysing around `time_s` gaps ([`gaps`]), the saved calibration
//! ([`calibration_file`]), atomic output writing ([`atomic`]) and the usage error with its exit codes
//! ([`error`]). The binary (src/main.rs), the Python package (crates/siana-py)
//! and the fuzz targets (fuzz/) all use these, so a recording read and
//! rendered by any of them gives the same bytes.

pub mod atomic;
pub mod body;
pub mod calibration_file;
pub mod error;
pub mod fast_csv;
pub mod gaps;
pub mod input;
pub mod output;
pub mod reference;
