//! # siana-core — the SIANA Motion gait algorithm
//!
//! From one right-foot instep IMU (accelerometer + gyroscope) to the 14 gait
//! metrics of the SIANA Motion thesis (see `SPEC.md`): calibration (Phase I),
//! gait events (Phase II), Madgwick orientation (Phase III), segmentation and
//! integration (Phase IV) and metrics (Phase V).
//!
//! `#![no_std]` + `alloc`: no I/O, builds for `thumbv7em-none-eabihf`.
//! Inside the core everything is SI (m/s², rad/s, s) in the right-handed
//! local frame L (X right, Y forward, Z up); the [`sensor`] stage converts
//! device units and axes at the edge.
//!
//! ```
//! use siana_core::pipeline::{analyze, PipelineSettings};
//! use siana_core::sensor::ImuSeries;
//! use siana_core::math::Vec3;
//!
//! // Ten seconds standing still at 400 Hz: a valid recording with no strides.
//! let n = 4000;
//! let series = ImuSeries {
//!     sample_rate_hz: 400.0,
//!     acc_m_s2: vec![Vec3::new(0.0, 0.0, 9.80665); n],
//!     gyr_rad_s: vec![Vec3::ZERO; n],
//! };
//! let analysis = analyze(&series, &PipelineSettings::default(), None, None, &mut ()).unwrap();
//! assert_eq!(analysis.summary.stride_count, 0);
//! ```
#![no_std]
// One `unsafe` item: the Cortex-M4F's VSQRT.F32 (stream::fixed::sqrtf).
#![deny(unsafe_code)]
// Without `alloc` only the streaming driver is built: the batch helpers its
// modules share are then unused (items needing `Vec` are behind the feature).
#![cfg_attr(not(feature = "alloc"), allow(dead_code, unused_imports))]

#[cfg(feature = "alloc")]
extern crate alloc;

#[cfg(feature = "alloc")]
pub mod axes;
pub mod calibration;
pub mod dsp;
pub mod error;
pub mod events;
pub mod math;
pub mod metrics;
#[cfg(feature = "alloc")]
pub mod orientation;
#[cfg(feature = "alloc")]
pub mod pipeline;
pub mod sensor;
#[cfg(feature = "alloc")]
pub mod sensor_yaw;
// Below both the events (swing classification) and the strides (the
// Kalman filter's zero-velocity updates).
pub mod stance;
pub mod stream;
pub mod strides;

pub use error::CoreError;
