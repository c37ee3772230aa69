//! The Kalman trajectory over a recording: the forward filter
//! ([`ZuptKalman`]) and, if set, the fixed-lag smoother
//! ([`smoother`]) driven sample by sample, with the
//! iterated passes that restore clipped gyroscope readings.

use alloc::vec::Vec;
use core::cell::{Cell, RefCell};
use core::ops::Range;

use super::smoother;
use super::{slice3, FootTrajectory, KalmanSettings, Record, Step, TrajectorySample, ZuptKalman, N};
use crate::error::CoreError;
use crate::math::{Quat, Vec3};
use crate::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};
use crate::stance::{detect_stances, StanceDetection, VelocitySigmas};
use crate::strides::attitude::{rest_mean, tilt_from_rest};
use crate::strides::clipping::GyroClipping;
use crate::strides::length_sd::SampleError;

/// Filter and, if set, fixed-lag smoother over `series`, with the stances
/// `detection` found on it (by [`detect_stances`] with `settings.stance`).
/// `rest` is the initial rest (samples), whose mean acceleration gives the
/// initial tilt. Calls `sink(k, sample)` once for every sample k, in
/// time order. Memory is bounded by the smoother's lag ([`SmootherSettings`](super::SmootherSettings)).
pub fn estimate_each<F: FnMut(usize, &TrajectorySample)>(
    series: &ImuSeries,
    detection: &StanceDetection,
    rest: Range<usize>,
    settings: &KalmanSettings,
    sink: F,
) -> Result<(), CoreError> {
    estimate_each_clipped(series, detection, None, rest, settings, sink)
}

/// Sample `k` through the filter `f`: propagated from `k − 1` (not at the
/// first sample), with the stance update where `sigma` has one; the record
/// the smoother keeps, written into `out`.
#[allow(clippy::too_many_arguments)] // the step's inputs and its output
#[inline(always)] // into each driver's step closure: one call a sample less
fn filter_step(
    f: &mut ZuptKalman,
    out: &mut Record,
    k: usize,
    acc: &[Vec3],
    gyr: &[Vec3],
    sigma: &VelocitySigmas,
    clipping: Option<&GyroClipping>,
    settings: &KalmanSettings,
) {
    let step = if k > 0 {
        f.propagate_clipped(acc[k], gyr[k], clipping.map(|c| (c, k)))
    } else {
        Step::default()
    };
    let sigma_k = sigma.get(k);
    let update = sigma_k.map_or([0.0; N], |s| {
        let expected = f.pivot_velocity(gyr[k], settings.pivot_height_m);
        f.stance_velocity(expected, s)
    });
    f.record_into(out, step.force_m_s2, slice3(&update, 0), sigma_k.is_some());
}

/// The drivers' filter: without P's δp–δp block, which nothing reads, and
/// when smoothing without δp at all, as the smoothed positions are the
/// smoothed velocity integrated ([`ZuptKalman::without_position_errors`]);
/// without the smoother the positions are the filter's, so it keeps δp.
fn lean(filter: ZuptKalman, settings: &KalmanSettings) -> ZuptKalman {
    match settings.smooth {
        true => filter.without_position_errors(),
        false => filter.without_position_covariance(),
    }
}

/// The estimators' common checks: the settings, and stances for every
/// sample; the recording's length, `None` when it is empty.
fn checked_len(
    series: &ImuSeries,
    detection: &StanceDetection,
    settings: &KalmanSettings,
) -> Result<Option<usize>, CoreError> {
    settings.validate()?;
    let n = series.len();
    if detection.velocity_sigma_m_s.len() != n {
        return Err(CoreError::input(
            "stance detection and recording differ in length",
        ));
    }
    Ok((n > 0).then_some(n))
}

/// [`estimate_each`] on a recording whose gyroscope clipped at `clipping`
/// (found on the raw rates, [`GyroClipping::detect`], and mapped into the
/// series' frame): the missing rotation of those readings is restored by
/// the stances around them ([`crate::strides::clipping`]).
pub fn estimate_each_clipped<F: FnMut(usize, &TrajectorySample)>(
    series: &ImuSeries,
    detection: &StanceDetection,
    clipping: Option<&GyroClipping>,
    rest: Range<usize>,
    settings: &KalmanSettings,
    mut sink: F,
) -> Result<(), CoreError> {
    let Some(n) = checked_len(series, detection, settings)? else {
        return Ok(());
    };
    let acc = &series.acc_m_s2;
    let gyr = &series.gyr_rad_s;
    let q0 = tilt_from_rest(rest_mean(acc, rest));
    let mut filter = lean(
        ZuptKalman::new(settings, series.sample_rate_hz, q0, acc[0], gyr[0])?,
        settings,
    );
    let g = Vec3::Z * STANDARD_GRAVITY_M_S2;
    let mut emit = |k: usize, r: &Record| {
        sink(
            k,
            &TrajectorySample {
                orientation: r.orientation,
                linear_acc_m_s2: r.orientation.rotate(acc[k]) - g,
                velocity_m_s: r.velocity_m_s,
                position_m: r.position_m,
                zero_velocity: r.zero_velocity,
            },
        )
    };
    let sigma = &detection.velocity_sigma_m_s;
    let advance = |f: &mut ZuptKalman, k: usize, out: &mut Record| {
        filter_step(f, out, k, acc, gyr, sigma, clipping, settings)
    };
    if settings.smooth {
        let fs = series.sample_rate_hz;
        smoother::smooth(&settings.smoother, fs, filter, n, advance, &mut emit);
    } else {
        let mut record = filter.record_with(Vec3::ZERO, Vec3::ZERO, false);
        for k in 0..n {
            advance(&mut filter, k, &mut record);
            emit(k, &record);
        }
    }
    Ok(())
}

/// [`estimate_each_clipped`] with the clipped rates of `series` restored
/// first, the iterated smoother of [`ClipSettings::passes`](crate::strides::clipping::ClipSettings::passes) started from
/// the prior's mean of each excess ([`GyroClipping::start_restoration`]): every pass but
/// the last runs over the stretches around the clipped readings alone
/// ([`GyroClipping::stretches`]: from the stance before to the stance after,
/// plus the smoother's lookahead), each started from the last pass's
/// filter as it reaches the stretch, and restores the stretch's rates
/// ([`GyroClipping::restore_within`]) before the last pass filters it.
/// The last pass runs over the whole recording and hands its samples to
/// `sink`; `series`'s gyroscope is left restored. Without clipping (or with
/// one pass) it is [`estimate_each_clipped`].
pub fn estimate_each_restoring<F: FnMut(usize, &TrajectorySample)>(
    series: &mut ImuSeries,
    detection: &StanceDetection,
    clipping: &GyroClipping,
    rest: Range<usize>,
    settings: &KalmanSettings,
    mut sink: F,
) -> Result<(), CoreError> {
    let q0 = tilt_from_rest(rest_mean(&series.acc_m_s2, rest));
    let sink = |k: usize, s: &TrajectorySample, _: &SampleError<'_>| sink(k, s);
    estimate_each_restoring_with_error(series, detection, clipping, q0, settings, sink)
}

/// [`estimate_each_restoring`] started still at the attitude `q0` (the
/// rest's levelling, or `strides::start`'s for a recording that does not
/// start at rest), also handing out each sample's error model
/// ([`SampleError`]: its filtered covariance and update), for the stride
/// lengths' SD ([`crate::strides::length_sd`]).
pub fn estimate_each_restoring_with_error<F>(
    series: &mut ImuSeries,
    detection: &StanceDetection,
    clipping: &GyroClipping,
    q0: Quat,
    settings: &KalmanSettings,
    mut sink: F,
) -> Result<(), CoreError>
where
    F: FnMut(usize, &TrajectorySample, &SampleError<'_>),
{
    let Some(n) = checked_len(series, detection, settings)? else {
        return Ok(());
    };
    let fs = series.sample_rate_hz;
    let dt_s = 1.0 / fs;
    let clip = (!clipping.is_empty()).then_some(clipping);
    let passes = clip.map_or(1, |_| settings.clipping.passes);
    // What the smoother lets reach a sample (float-to-int casts saturate),
    // nothing without it.
    let tail = match settings.smooth {
        true => (settings.smoother.lookahead_s * fs) as usize,
        false => 0,
    };
    let stretches = match passes > 1 {
        true => clipping.stretches(&detection.stances, n, tail),
        false => Vec::new(),
    };
    let filter = lean(
        ZuptKalman::new(settings, fs, q0, series.acc_m_s2[0], series.gyr_rad_s[0])?,
        settings,
    );
    let model = filter.model();
    let gyr = RefCell::new(core::mem::take(&mut series.gyr_rad_s));
    // The clipped readings as read, which each restoration is bounded
    // against (a few bytes per clipped sample).
    let original = match passes > 1 {
        true => clipping.readings_of(&gyr.borrow()),
        false => Vec::new(),
    };
    // The first pass starts from the prior's mean of each excess
    // (`GyroClipping::start_restoration`).
    if let Some(c) = clip {
        c.start_restoration(&mut gyr.borrow_mut());
    }
    let acc = &series.acc_m_s2;
    let sigma = &detection.velocity_sigma_m_s;
    let step_at = |f: &mut ZuptKalman,
                   out: &mut Record,
                   k: usize,
                   gyr: &[Vec3],
                   c: Option<&GyroClipping>| {
        filter_step(f, out, k, acc, gyr, sigma, c, settings)
    };
    // The passes before the last over one stretch, from `f` (the last
    // pass's filter one sample before the stretch).
    let restore_stretch = |f: &ZuptKalman, r: &Range<usize>| {
        if clip.is_none() {
            return;
        }
        let Some(c) = clip else {
            return;
        };
        for _ in 1..passes {
            let mut smoothed = Vec::new();
            {
                let g = gyr.borrow();
                let local = |lf: &mut ZuptKalman, j: usize, out: &mut Record| {
                    step_at(lf, out, r.start + j, &g, Some(c))
                };
                let mut keep = |j: usize, record: &Record| {
                    if c.near_clipped(r.start + j) {
                        smoothed.push((r.start + j, record.orientation));
                    }
                };
                if settings.smooth {
                    smoother::smooth(&settings.smoother, fs, f.clone(), r.len(), local, &mut keep);
                } else {
                    let mut lf = f.clone();
                    let mut record = lf.record_with(Vec3::ZERO, Vec3::ZERO, false);
                    for j in 0..r.len() {
                        local(&mut lf, j, &mut record);
                        keep(j, &record);
                    }
                }
            }
            c.restore_within(&mut gyr.borrow_mut(), &original, &smoothed, dt_s, r.clone());
        }
    };
    // The next stretch to restore: each once, as the last pass's forward
    // filter first reaches it (the smoother's replays of earlier blocks
    // come back to samples already passed).
    let next = Cell::new(0usize);
    let advance = |f: &mut ZuptKalman, k: usize, out: &mut Record| {
        while let Some(r) = stretches.get(next.get()).filter(|r| r.start <= k) {
            next.set(next.get() + 1);
            if r.start == k {
                restore_stretch(f, r);
            }
        }
        step_at(f, out, k, &gyr.borrow(), clip)
    };
    let g = Vec3::Z * STANDARD_GRAVITY_M_S2;
    let mut emit = |k: usize, r: &Record| {
        let sample = TrajectorySample {
            orientation: r.orientation,
            linear_acc_m_s2: r.orientation.rotate(acc[k]) - g,
            velocity_m_s: r.velocity_m_s,
            position_m: r.position_m,
            zero_velocity: r.zero_velocity,
        };
        let sigma_m_s = sigma.get(k);
        sink(k, &sample, &SampleError { record: r, model, sigma_m_s })
    };
    if settings.smooth {
        smoother::smooth(&settings.smoother, fs, filter, n, advance, &mut emit);
    } else {
        let mut filter = filter;
        let mut record = filter.record_with(Vec3::ZERO, Vec3::ZERO, false);
        for k in 0..n {
            advance(&mut filter, k, &mut record);
            emit(k, &record);
        }
    }
    series.gyr_rad_s = gyr.into_inner();
    Ok(())
}

/// [`estimate_each`] with its own stance detection, collected into a
/// [`FootTrajectory`] (O(n) memory for the output).
pub fn estimate(
    series: &ImuSeries,
    rest: Range<usize>,
    settings: &KalmanSettings,
) -> Result<FootTrajectory, CoreError> {
    settings.validate()?;
    let detection = detect_stances(series, &settings.stance)?;
    let n = series.len();
    let mut traj = FootTrajectory {
        orientation: Vec::with_capacity(n),
        linear_acc_m_s2: Vec::with_capacity(n),
        velocity_m_s: Vec::with_capacity(n),
        position_m: Vec::with_capacity(n),
        stances: Vec::new(),
        zero_velocity: Vec::with_capacity(n),
    };
    estimate_each(series, &detection, rest, settings, |_, s| {
        traj.orientation.push(s.orientation);
        traj.linear_acc_m_s2.push(s.linear_acc_m_s2);
        traj.velocity_m_s.push(s.velocity_m_s);
        traj.position_m.push(s.position_m);
        traj.zero_velocity.push(s.zero_velocity);
    })?;
    traj.stances = detection.stances;
    Ok(traj)
}

