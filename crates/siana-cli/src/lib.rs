//! The parts of the `siana` command that other targets reuse: the recording
//! reader ([`input`]) and the error type with its exit codes ([`error`]), and
//! atomic output writing ([`atomic`]).
//! The fuzz targets (fuzz/) call the reader through this library; the
//! binary (main.rs) re-exports both modules as its own.

pub mod atomic;
pub mod error;
pub mod input;
