//! Phase I — in-place calibration from a standing rest (SPEC §3).

#[cfg(feature = "alloc")]
pub mod acc_offset_fit;
#[cfg(feature = "alloc")]
pub mod accelerometer;
pub mod closed_form;
pub mod device_model;
#[cfg(feature = "alloc")]
pub mod gait;
#[cfg(feature = "alloc")]
pub mod gait_closure;
#[cfg(feature = "alloc")]
pub mod gait_offset_closure;
#[cfg(feature = "alloc")]
pub mod gyroscope;
#[cfg(feature = "alloc")]
mod least_squares;
#[cfg(feature = "alloc")]
pub mod multipose;
pub mod online_rest;
#[cfg(feature = "alloc")]
pub mod pose_gyroscope;
#[cfg(feature = "alloc")]
mod poses;
#[cfg(feature = "alloc")]
pub mod qhadam;
pub mod rest;
pub mod stream_gait;
#[cfg(feature = "alloc")]
pub mod series;
#[cfg(feature = "alloc")]
mod stride_row;

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use crate::error::CoreError;
use crate::math::{Mat3, Vec3};
#[cfg(feature = "alloc")]
use crate::sensor::ImuSeries;
#[cfg(feature = "alloc")]
use crate::sensor::{peak_component, validate_each, ImuSamples};
#[cfg(feature = "alloc")]
use crate::sensor_yaw::ZTurn;

#[cfg(feature = "alloc")]
pub use accelerometer::{AccelerometerSettings, AccelerometerSolver};
#[cfg(feature = "alloc")]
pub use gyroscope::GyroscopeSettings;
#[cfg(feature = "alloc")]
pub use qhadam::QhadamSettings;
#[cfg(feature = "alloc")]
pub use rest::detect_rest;
pub use rest::{RestPeriod, RestSettings};

pub use closed_form::GRAVITY_MG;
pub(crate) use closed_form::closed_form_of_sums;

/// A device calibration: `a = K_A (a_raw − o)`, `ω = K_ω (ω_raw − b)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Calibration {
    /// Accelerometer characteristic matrix K_A (eq. 12), dimensionless.
    pub k_a: Mat3,
    /// Gyroscope static bias b, rad/s (mean over the rest).
    pub gyro_bias_rad_s: Vec3,
    /// Gyroscope characteristic matrix K_ω (eq. 13–18), dimensionless.
    pub k_omega: Mat3,
    /// Accelerometer offset o in the sensor's axes, m/s², when the gait
    /// measured it ([`gait::accelerometer_offset`]); `None`: not measured
    /// (a rest alone cannot), and the rest's length error is split between
    /// offset and scale by [`crate::strides::inertial::offset_share`].
    #[cfg_attr(feature = "serde", serde(default))]
    pub acc_offset_m_s2: Option<Vec3>,
}

impl Default for Calibration {
    fn default() -> Self {
        Calibration {
            k_a: Mat3::IDENTITY,
            gyro_bias_rad_s: Vec3::ZERO,
            k_omega: Mat3::IDENTITY,
            acc_offset_m_s2: None,
        }
    }
}

impl Calibration {
    /// The accelerometer offset o (zero when not measured).
    pub fn acc_offset(&self) -> Vec3 {
        self.acc_offset_m_s2.unwrap_or(Vec3::ZERO)
    }

    #[cfg(feature = "alloc")]
    /// Applies the calibration to a whole series.
    pub fn apply(&self, series: &ImuSeries) -> ImuSeries {
        ImuSeries {
            sample_rate_hz: series.sample_rate_hz,
            acc_m_s2: series.acc_m_s2.iter().map(|&a| self.apply_acc(a)).collect(),
            gyr_rad_s: series.gyr_rad_s.iter().map(|&w| self.apply_gyr(w)).collect(),
        }
    }

    #[cfg(feature = "alloc")]
    /// [`Calibration::apply`] in place: the same values, no second copy.
    pub fn apply_in_place(&self, series: &mut ImuSeries) {
        series.acc_m_s2.iter_mut().for_each(|a| *a = self.apply_acc(*a));
        series.gyr_rad_s.iter_mut().for_each(|w| *w = self.apply_gyr(*w));
    }

    /// One accelerometer reading calibrated: `K_A (a − o)`.
    pub fn apply_acc(&self, a: Vec3) -> Vec3 {
        self.k_a.mul_vec(a - self.acc_offset())
    }

    /// One gyroscope reading calibrated: `K_ω (ω − b)`.
    pub fn apply_gyr(&self, w: Vec3) -> Vec3 {
        self.k_omega.mul_vec(w - self.gyro_bias_rad_s)
    }
}

#[cfg(feature = "alloc")]
/// The calibrated series of a raw one, read on the fly ([`ImuSamples`]),
/// turned about the vertical by `turn`: sample by sample the values of
/// [`Calibration::apply_in_place`] and then
/// [`turn_about_z`](crate::sensor_yaw::turn_about_z), with no copy of the
/// recording (issue 21: 48 B a sample).
#[derive(Debug, Clone, Copy)]
pub struct CalibratedSamples<'a, R: ?Sized = ImuSeries> {
    /// The raw series: stored as [`ImuSeries`], or in any other store
    /// read through [`ImuSamples`] (e.g. [`PackedSeries`], 24 B a sample).
    ///
    /// [`PackedSeries`]: crate::sensor::packed::PackedSeries
    pub raw: &'a R,
    pub calibration: &'a Calibration,
    pub turn: ZTurn,
}

#[cfg(feature = "alloc")]
impl<R: ImuSamples + ?Sized> ImuSamples for CalibratedSamples<'_, R> {
    fn sample_rate_hz(&self) -> f64 {
        self.raw.sample_rate_hz()
    }
    fn len(&self) -> usize {
        self.raw.len()
    }
    #[inline]
    fn acc_at(&self, k: usize) -> Vec3 {
        self.turn.apply(self.calibration.apply_acc(self.raw.acc_at(k)))
    }
    #[inline]
    fn gyr_at(&self, k: usize) -> Vec3 {
        self.turn.apply(self.calibration.apply_gyr(self.raw.gyr_at(k)))
    }
    /// A finite raw series through a finite calibration stays finite
    /// unless a product overflows: each component of `M (x − o)` is at most
    /// `3 max|M| (max|x| + max|o|)`, and a turn about the vertical keeps the
    /// norm (≤ √2 that). Only past that bound (or with a non-finite raw
    /// sample) is each sample checked as read ([`validate_each`]): the same
    /// outcome, without a map per sample. A store that does not know its
    /// peaks ([`ImuSamples::component_peaks`]) is checked as itself first
    /// (rate, lengths, finite values), then sample by sample as read.
    fn validate_samples(&self) -> Result<(), CoreError> {
        let Some((a, w)) = self.raw.component_peaks() else {
            self.raw.validate_samples()?;
            return validate_each(self);
        };
        let c = self.calibration;
        let largest = |m: &Mat3| m.0.iter().flatten().fold(0.0f64, |p, x| p.max(libm::fabs(*x)));
        let bound = |m: &Mat3, peak: f64, o: Vec3| {
            let o = peak_component(&[o]);
            let b = 3.0 * largest(m) * (peak + o) * 2.0;
            m.0.iter().flatten().all(|x| x.is_finite()) && b < 1e300
        };
        let fs = self.raw.sample_rate_hz();
        let safe = fs.is_finite()
            && fs > 0.0
            && bound(&c.k_a, a, c.acc_offset())
            && bound(&c.k_omega, w, c.gyro_bias_rad_s);
        match safe {
            true => Ok(()),
            false => validate_each(self),
        }
    }
    fn acc_axis_at(&self, k: usize, axis: usize) -> f64 {
        let v = self.raw.acc_at(k) - self.calibration.acc_offset();
        self.turn.apply_axis(axis, |i| row(&self.calibration.k_a, i, v))
    }
    fn gyr_axis_at(&self, k: usize, axis: usize) -> f64 {
        let v = self.raw.gyr_at(k) - self.calibration.gyro_bias_rad_s;
        self.turn.apply_axis(axis, |i| row(&self.calibration.k_omega, i, v))
    }
}

#[cfg(feature = "alloc")]
/// Row `i` of `m · v`, as [`Mat3::mul_vec`] computes it.
fn row(m: &Mat3, i: usize, v: Vec3) -> f64 {
    let r = &m.0[i];
    r[0] * v.0[0] + r[1] * v.0[1] + r[2] * v.0[2]
}

#[cfg(feature = "alloc")]
/// Settings of Phase I (SPEC §3). `Default` = the seed's values, with the
/// accelerometer offset measured from the gait.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CalibrationSettings {
    /// How [`detect_rest`] finds the rest when none is given.
    pub rest: RestSettings,
    /// K_A solver and its QHAdam settings (eq. 12).
    pub accelerometer: AccelerometerSettings,
    /// Bias, K_ω windows (incl. the seed of their draw), QHAdam and guards
    /// (eq. 13–18).
    pub gyroscope: GyroscopeSettings,
    /// Measure the accelerometer offset across gravity from the walking
    /// strides ([`gait::accelerometer_offset`]; default true). The stream
    /// cannot, and its batch twin in the agreement tests turns it off.
    #[cfg_attr(feature = "serde", serde(default = "yes"))]
    pub gait_acc_offset: bool,
}

#[cfg(feature = "serde")]
fn yes() -> bool {
    true
}

#[cfg(feature = "alloc")]
impl Default for CalibrationSettings {
    fn default() -> Self {
        CalibrationSettings {
            rest: RestSettings::default(),
            accelerometer: AccelerometerSettings::default(),
            gyroscope: GyroscopeSettings::default(),
            gait_acc_offset: true,
        }
    }
}

#[cfg(feature = "alloc")]
impl CalibrationSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        self.rest.validate()?;
        self.accelerometer.validate()?;
        self.gyroscope.validate()
    }
}

/// How well the calibration fits the rest (compare with the seed's Table 3).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CalibrationReport {
    /// L(K_A = I) of eq. 12 on the ten rest windows, mG-based units.
    pub accelerometer_loss_before: f64,
    /// L(K_A) of eq. 12 on the same windows.
    pub accelerometer_loss_after: f64,
    /// L of eq. 18 as the seed's reference: K_ω = I on the **raw** gyro (no
    /// bias removed) and the raw accelerometer (K_A = I), same windows.
    pub gyroscope_loss_before: f64,
    /// L of eq. 18 as calibrated: K_ω on ω − b, accelerometer through K_A.
    pub gyroscope_loss_after: f64,
    /// QHAdam steps for K_A (0 for the closed form).
    pub accelerometer_iterations: usize,
    /// QHAdam steps for K_ω (0 when L ≤ stop already at K_ω = I).
    pub gyroscope_iterations: usize,
}

#[cfg(feature = "alloc")]
/// Phase I: calibrates the accelerometer (K_A) and gyroscope (b, K_ω) from
/// the rest period `rest` of `series` (local frame, SI). Deterministic: the
/// same input and `settings.gyroscope.seed` give the same bits.
pub fn calibrate(
    series: &ImuSeries,
    rest: RestPeriod,
    settings: &CalibrationSettings,
) -> Result<(Calibration, CalibrationReport), CoreError> {
    settings.validate()?;
    series.validate()?;
    if rest.is_empty() || rest.end > series.len() {
        return Err(CoreError::input_with(
            "rest period [{}, {}) is empty or outside the recording of {} samples",
            &[rest.start as f64, rest.end as f64, series.len() as f64],
        ));
    }
    let acc = &series.acc_m_s2[rest.start..rest.end];
    let gyr = &series.gyr_rad_s[rest.start..rest.end];

    let acc_fit = accelerometer::fit_accelerometer(acc, &settings.accelerometer)?;

    let g = &settings.gyroscope;
    let windows = gyroscope::draw_windows(rest.len(), g)?;
    let bias = gyroscope::static_bias(gyr)?;
    let dt = series.dt_s();
    let (gyroscope_loss_before, _) =
        gyroscope::loss_and_gradient(&Mat3::IDENTITY, gyr, acc, &windows, dt, false);
    let gyr_unbiased: Vec<Vec3> = gyr.iter().map(|&w| w - bias).collect();
    let acc_calibrated: Vec<Vec3> = acc.iter().map(|&a| acc_fit.k_a.mul_vec(a)).collect();
    let k_fit = gyroscope::fit_k_omega(&gyr_unbiased, &acc_calibrated, &windows, dt, g)?;

    let calibration = Calibration {
        k_a: acc_fit.k_a,
        gyro_bias_rad_s: bias,
        k_omega: k_fit.k_omega,
        acc_offset_m_s2: None,
    };
    let report = CalibrationReport {
        accelerometer_loss_before: acc_fit.loss_before,
        accelerometer_loss_after: acc_fit.loss_after,
        gyroscope_loss_before,
        gyroscope_loss_after: k_fit.loss,
        accelerometer_iterations: acc_fit.iterations,
        gyroscope_iterations: k_fit.iterations,
    };
    Ok((calibration, report))
}
