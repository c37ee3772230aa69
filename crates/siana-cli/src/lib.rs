//! The file formats of the `siana` command as a library: reading recordings
//! ([`input`]), the output contract ([`output`], docs/output.md) and the
//! usage error ([`error`]). The binary (src/main.rs) and the Python package
//! (crates/siana-py) both use these, so a recording read and rendered by
//! either gives the same bytes.

pub mod error;
pub mod fast_csv;
pub mod input;
pub mod output;
