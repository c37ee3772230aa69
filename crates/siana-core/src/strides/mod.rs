//! Phase IV — segmentation, initial attitude and integration (SPEC §6).
//!
//! A stride is `[D_o(i), D_o(i+1))` (SPEC §7). Each stride is processed on
//! its own: initial attitude `q_s` ([`attitude`]), orientation by a filter
//! started at `q_s`, rotation of the acceleration to the global frame,
//! gravity removed, and integration ([`integration`]).
//!
//! The better methods instead follow the foot over the whole recording and
//! read strides off between mid-stances: [`zupt`] (ZUPT + linear
//! de-drifting) and [`eskf`] (error-state Kalman filter with zero-velocity
//! updates from [`stance`](crate::stance), RTS smoother over a bounded window
//! ([`smoother`](eskf::smoother)); read off by [`readout`]), both
//! on [`inertial`] signals (gyroscope and accelerometer in one frame).

pub mod attitude;
pub mod clip_restore;
#[cfg(feature = "alloc")]
pub mod clipping;
pub mod declip;
pub mod eskf;
pub mod inertial;
pub mod integration;
#[cfg(feature = "alloc")]
pub mod length_sd;
pub mod sensor_sd;
pub mod linalg;
pub mod readout;
pub mod segmentation;
pub mod stance_tilt;
#[cfg(feature = "alloc")]
pub mod start;
#[cfg(feature = "alloc")]
pub mod strapdown;
#[cfg(feature = "alloc")]
pub mod thesis;
#[cfg(feature = "alloc")]
pub mod zupt;

#[cfg(feature = "alloc")]
pub use segmentation::segment_strides;
pub use segmentation::StrideSegment;
