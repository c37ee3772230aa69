//! The input of the whole-recording trajectories: both sensors in one
//! frame ([`inertial`](crate::strides::inertial)) with the stances found on
//! it and, for the Kalman trajectory, the gyroscope's clipped readings; and
//! the Kalman trajectory's passes over it.


use crate::calibration::Calibration;
use crate::error::CoreError;
use crate::sensor::ImuSeries;
use crate::stance::{detect_stances_of, StanceDetection, StanceSettings};
use crate::strides::clipping::GyroClipping;
use crate::strides::declip::declip_axes;
use crate::strides::attitude::{rest_mean, tilt_from_rest};
use crate::strides::eskf::{self, KalmanSettings, TrajectorySample};
use crate::strides::length_sd::SampleError;
use crate::math::Vec3;
use crate::sensor::ImuSamples;
use crate::strides::inertial::{
    into_inertial, prepared_gyro, InertialMap,
    InertialSamples,
};
use alloc::vec::Vec;

/// Both sensors in one frame (`strides::inertial`) and the stances found
/// on it: with the Kalman trajectory `kalman`, its clipped gyroscope
/// readings found on the raw rates ([`GyroClipping`], their count added to
/// `clipped`), its shape restoration if enabled (`declip`) and its stance
/// settings. The inertial series is not made: the stances are found
/// on it read on the fly from the raw `series` ([`InertialSamples`]), and
/// the calibrated rates the shape restoration changed are returned
/// (`prepared`, [`prepared_gyro`]) for the series to be made later in the
/// raw one's place ([`into_inertial`] with them): the same values, one
/// whole-recording copy less while the events are found (issue 21).
pub fn strapdown_stances(
    series: &ImuSeries,
    calibration: &Calibration,
    kalman: Option<&KalmanSettings>,
    clipped: &mut usize,
) -> Result<StrapdownStances, CoreError> {
    let clipping = match kalman {
        Some(k) => gyro_clipping(series, calibration, k),
        None => GyroClipping::default(),
    };
    let (prepared, restored) = match kalman {
        Some(k) if k.declip.enabled => {
            prepared_gyro(series, calibration, |g| declip_axes(g, &k.declip))
        }
        _ => (Vec::new(), 0),
    };
    *clipped = clipping.readings.max(restored);
    let stance = kalman.map_or_else(StanceSettings::default, |k| k.stance);
    let map = InertialMap::new(calibration);
    let inertial = InertialSamples::new(series, &map, &prepared);
    let detection = detect_stances_of(
        series.len(),
        series.sample_rate_hz,
        |k| inertial.acc_at(k),
        |k| inertial.gyr_at(k),
        &stance,
    )?;
    Ok(StrapdownStances {
        map,
        prepared,
        detection,
        clipping,
    })
}

/// What [`strapdown_stances`] finds: the inertial frame's map, the
/// restored calibrated rates, the stances and the clipped readings.
#[derive(Debug, Clone)]
pub struct StrapdownStances {
    pub map: InertialMap,
    pub prepared: Vec<(usize, Vec3)>,
    pub detection: StanceDetection,
    pub clipping: GyroClipping,
}

impl StrapdownStances {
    /// The inertial series of `raw` read on the fly.
    pub fn samples<'a>(&'a self, raw: &'a ImuSeries) -> InertialSamples<'a> {
        InertialSamples::new(raw, &self.map, &self.prepared)
    }

    /// The inertial series made in the place of `raw` (the values of
    /// [`inertial_series_with`](crate::strides::inertial::inertial_series_with)
    /// with the shape restoration). Named for `raw`, which it consumes, not
    /// for `self` (an `into_*` method would take `self` by value).
    pub fn inertial_in_place(&self, raw: ImuSeries, calibration: &Calibration) -> ImuSeries {
        into_inertial(raw, calibration, |g| {
            for &(k, w) in &self.prepared {
                g[k] = w;
            }
        })
    }
}

/// The Kalman trajectory ([`eskf::driver::estimate_each_clipped`]) of `inertial`
/// with its stances `detection`, handed to `sink` in time order. When the
/// gyroscope clipped, earlier passes ([`ClipSettings::passes`]) restore the
/// clipped rates of `inertial` from the stances around them
/// ([`GyroClipping::restore`]) and the last pass starts from those (an
/// iterated smoother); the earlier passes run over the stretches around
/// the clipped readings alone ([`eskf::driver::estimate_each_restoring`]); without
/// clipping, one pass.
///
/// [`ClipSettings::passes`]: crate::strides::clipping::ClipSettings::passes
pub fn kalman_trajectory_each<F: FnMut(usize, &TrajectorySample)>(
    inertial: &mut ImuSeries,
    detection: &StanceDetection,
    clipping: &GyroClipping,
    rest: core::ops::Range<usize>,
    settings: &KalmanSettings,
    mut sink: F,
) -> Result<(), CoreError> {
    kalman_trajectory_each_with_error(inertial, detection, clipping, rest, settings, |k, s, _| {
        sink(k, s)
    })
}

/// [`kalman_trajectory_each`] that also hands out each sample's error
/// model (`None` for the samples a recording that does not start at rest
/// has before it, which the time-reversed run gives: `strides::start`).
pub fn kalman_trajectory_each_with_error<F>(
    inertial: &mut ImuSeries,
    detection: &StanceDetection,
    clipping: &GyroClipping,
    rest: core::ops::Range<usize>,
    settings: &KalmanSettings,
    mut sink: F,
) -> Result<(), CoreError>
where
    F: FnMut(usize, &TrajectorySample, Option<&SampleError<'_>>),
{
    if crate::strides::start::starts_moving(detection, &rest) {
        // Forwards and backwards from the rest (`strides::start`).
        return crate::strides::start::estimate_both_ways(
            inertial, detection, clipping, rest, settings, sink,
        );
    }
    let q0 = tilt_from_rest(rest_mean(&inertial.acc_m_s2, rest));
    eskf::driver::estimate_each_restoring_with_error(inertial, detection, clipping, q0, settings, |k, s, e| {
        sink(k, s, Some(e))
    })
}

/// The clipped gyroscope readings of the raw `series` as the Kalman
/// trajectory `kalman` finds them, mapped into the trajectory's frame.
pub fn gyro_clipping(
    series: &ImuSeries,
    calibration: &Calibration,
    kalman: &KalmanSettings,
) -> GyroClipping {
    GyroClipping::detect(&series.gyr_rad_s, &kalman.clipping, &kalman.declip)
        .in_frame_of(calibration)
}
