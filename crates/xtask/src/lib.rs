//! # xtask — SIANA Motion's development tasks
//!
//! `cargo xtask accuracy` (the alias in `.cargo/config.toml`) regenerates
//! docs/accuracy.md. Everything here exists for that report and is not
//! part of the `siana` binary or of siana-lab's API: the trials and their
//! analysis through the JSON contract ([`trials`]), the issue-4 targets as
//! a table of goals ([`targets`]), the cross-validation folds ([`folds`]),
//! the lever arm that moves a VICON track to the accelerometer
//! ([`lever`]), a recording at half its rate ([`rate`]), the trials
//! without their rest ([`no_rest`]), the simulator sweep ([`sweep`]) and
//! the calibration of the stride length's SD ([`uncertainty`]).
//! `cargo xtask strides` writes one CSV row per PyShoe reference stride
//! with the default method's match, for diagnosing a day's bias
//! ([`stride_dump`], whose doc holds issue 17's diagnosis of 2017-12-15).

pub mod accuracy;
pub mod cli;
pub mod folds;
pub mod lever;
pub mod no_rest;
pub mod rate;
pub mod stride_dump;
pub mod sweep;
pub mod target_table;
pub mod targets;
pub mod trials;
pub mod uncertainty;
