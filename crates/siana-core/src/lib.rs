//! # siana-core — the SIANA Motion gait algorithm
//!
//! From one right-foot instep IMU (accelerometer + gyroscope) to the 14 gait
//! metrics of the SIANA Motion thesis (see `SPEC.md`): calibration (Phase I),
//! gait events (Phase II), orientation (Phase III), segmentation and
//! integration (Phase IV) and metrics (Phase V). The thesis's method
//! ([`Method::Thesis`], `--method seed`) follows each stride's attitude with
//! Madgwick's filter (the Rust default, `PipelineSettings::default()`); the
//! CLI's default ([`Method::CycleKalman`], `gyro-zupt`)
//! estimates attitude, velocity and position together with an error-state
//! Kalman filter and smoother, zero-velocity updates in every stance.
//!
//! Two drivers: [`analyze`] (batch, a whole recording in memory) and
//! [`StreamAnalyzer`] (bounded memory, no allocation, `f32` per sample). The
//! crate root is their public face; the `internals` feature makes every
//! stage's module public too.
//!
//! `#![no_std]` + `alloc`: no I/O, builds for `thumbv7em-none-eabihf`.
//! Inside the core everything is SI (m/s², rad/s, s) in the right-handed
//! local frame L (X right, Y forward, Z up); the sensor stage
//! ([`SensorFrameSettings`]) converts device units and axes at the edge.
//!
//! ```
//! use siana_core::{analyze, ImuSeries, PipelineSettings, Vec3};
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
// Two `unsafe` places: the Cortex-M4F's VSQRT.F32 (math32::sqrtf) and the
// SSE2 lanes of calibration::stride_row (x86-64 only).
#![deny(unsafe_code)]
// Without `alloc` only the streaming driver is built: the batch helpers its
// modules share are then unused (items needing `Vec` are behind the feature).
// Without `internals` the stages are private: the helpers only siana-lab,
// siana-cli and the tests reach (reference solvers, single-stage entry
// points, the whole-trajectory collectors) are then unused here. (With it,
// as before the feature, every stage item is public and none is reported.)
#![cfg_attr(
    any(not(feature = "alloc"), not(feature = "internals")),
    allow(dead_code, unused_imports)
)]
// … and the stages' docs link to what the face hides.
#![cfg_attr(not(feature = "internals"), allow(rustdoc::private_intra_doc_links))]

#[cfg(feature = "alloc")]
extern crate alloc;

/// The algorithm's stages, one module each. Public with the `internals`
/// feature (siana-lab, siana-cli, siana-py, the fuzz targets, the firmware
/// and the tests enable it, to reach single stages); otherwise private, and
/// the public face is the re-exports below.
macro_rules! stages {
    ($($(#[$attr:meta])* mod $name:ident;)*) => {$(
        $(#[$attr])*
        #[cfg(feature = "internals")]
        pub mod $name;
        $(#[$attr])*
        #[cfg(not(feature = "internals"))]
        mod $name;
    )*};
}

stages! {
    #[cfg(feature = "alloc")]
    mod axes;
    mod calibration;
    mod dsp;
    mod error;
    mod events;
    mod math;
    // f32 for the stream's per-sample path.
    mod math32;
    mod metrics;
    #[cfg(feature = "alloc")]
    mod orientation;
    #[cfg(feature = "alloc")]
    mod pipeline;
    mod sensor;
    #[cfg(feature = "alloc")]
    mod sensor_yaw;
    // Below both the events (swing classification) and the strides (the
    // Kalman filter's zero-velocity updates).
    mod stance;
    mod stream;
    mod strides;
}

// The public face: the two drivers (the batch `analyze` and the streaming
// `StreamAnalyzer`), their settings and outputs, the calibration and the
// error.

// The batch driver and what it takes and gives.
pub use calibration::rest::RestPeriod;
#[cfg(feature = "alloc")]
pub use events::GaitEvents;
pub use math::Vec3;
#[cfg(feature = "alloc")]
pub use pipeline::{
    analyze, analyze_owned, calibrate_series, Analysis, CalibrationResult, Method, Observer,
    PipelineSettings, RestSource, SensorYaw, Stage, YawSource,
};
#[cfg(feature = "alloc")]
pub use sensor::ImuSeries;
#[cfg(feature = "alloc")]
pub use sensor_yaw::SensorYawReport;
#[cfg(feature = "alloc")]
pub use strides::eskf::TrajectorySample;

// The streaming driver (no allocation) and what it takes and gives.
pub use calibration::online_rest::StreamRest;
pub use stream::{I16Lsb, StreamAnalyzer, StreamSettings, StreamStride, DEFAULT_HISTORY};

// The device's units and axes (both drivers).
pub use sensor::{AccUnit, AxisMap, GyroUnit, SensorFrameSettings, SignedAxis};

// Both drivers' outputs.
pub use metrics::running::StrikeType;
pub use metrics::{FlightSource, StrideBoundary, StrideMetrics, Summary};
pub use strides::StrideSegment;

pub use calibration::rest::NoRestFound;
pub use calibration::{Calibration, CalibrationReport};
pub use error::{CoreError, Reason};

/// Tests' seeded random numbers: Marsaglia's xorshift64 from `state`
/// (non-zero), one `u64` a call.
#[cfg(test)]
pub(crate) fn xorshift64(mut state: u64) -> impl FnMut() -> u64 {
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    }
}
