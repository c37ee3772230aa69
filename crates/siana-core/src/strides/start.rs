//! A recording that does not start at rest: the Kalman trajectory runs
//! both ways from its first rest.
//!
//! The filter starts still, at the origin, levelled by a rest's mean
//! specific force. When the recording starts moving — its rest found later
//! (`RestSource::Fallback`, or given), or none at all (the calibration from
//! the gait, whose rest is the middle of a stance) — no state at sample 0
//! is known: levelling sample 0 by a later window's specific force and
//! starting it still tilts the whole start of the trajectory (a 6.5 m/s
//! sprint without a rest read its first and third strides 6 % and 17 %
//! long, simulator sweep seed 2026011; cut at its first rest, the same
//! recording reads them within 2 %).
//!
//! Physics gives both ends instead. At the mid-stance the foot's velocity
//! is known (about zero), and strapdown integration runs backwards in time
//! as well as forwards (played backwards, a recording is a motion whose
//! specific force is the same and whose angular rate is negated;
//! docs/simulator.md, "Backward walking"). So the filter and smoother run
//! forwards from the mid-stance of the stance the rest lies in, over the
//! rest of the recording, and over the time-reversed recording from there
//! back to sample 0, both started still at that instant as a recording
//! that starts at rest is. The reversed run's velocities are negated back,
//! and the positions of both put at the origin at sample 0.
//!
//! The attitude at that mid-stance comes from the stride that follows it:
//! the velocity is the same at both mid-stances, so the specific force
//! turned into the first one's frame by the gyroscope integrates to
//! gravity alone, `(1/T) ∫ R(t) f(t) dt = g` (as the calibration from the
//! gait reads gravity, `calibration::gait`), whatever the foot does at
//! mid-stance. Neither a rest's mean nor a stance's is that exact when the
//! foot rolls or rings: one 10 ms instant of a 5.5 m/s mid-stance on a
//! loose strap read the first strides 37 % long (sweep seed 2026168), the
//! middle half of a 6.5 m/s heel strike's stance tilted the trajectory
//! until z drifted 1.6 m in a second (seed 2026011). Without a next stance
//! within a stride, the rest's mean levels it, as for a recording that
//! starts at rest.
//!
//! Cost: a copy of the samples on each side of the rest, for recordings
//! that do not start at rest only.

use alloc::vec::Vec;
use core::ops::Range;

use crate::error::CoreError;
use crate::math::{Quat, Vec3};
use crate::sensor::ImuSeries;
use crate::stance::{Stance, StanceDetection};
use crate::calibration::gait_closure::rotated_integrals;
use crate::strides::attitude::{rest_mean, tilt_from_rest};
use crate::strides::clipping::GyroClipping;
use crate::strides::declip::{declip_axes, DeclipSettings};
use crate::strides::eskf::{self, KalmanSettings, TrajectorySample};
use crate::strides::length_sd::SampleError;

/// Whether the trajectory of a recording with stances `detection` and the
/// rest `rest` must start moving: some sample before the rest is in no
/// stance.
pub fn starts_moving(detection: &StanceDetection, rest: &Range<usize>) -> bool {
    let before = rest.start.min(detection.velocity_sigma_m_s.len());
    detection
        .velocity_sigma_m_s
        .iter()
        .take(before)
        .any(|s| s.is_none())
}

/// Longest stride whose velocity closure levels the start, s (a slow
/// walk's stride is ≈ 1.7 s; beyond, the two stances are not one stride
/// apart, as `calibration::gait`'s `MAX_STRIDE_S`).
const MAX_STRIDE_S: f64 = 2.5;

/// The instant the two runs start from and the attitude there: the
/// mid-stance of the stance the rest starts in, levelled by the velocity
/// closure of the stride to the next stance (module docs); without one, the
/// rest's first sample levelled by the rest's mean.
fn anchor(inertial: &ImuSeries, rest: &Range<usize>, stances: &[Stance]) -> (usize, Quat) {
    let n = inertial.len();
    let by_rest = (
        rest.start.min(n - 1),
        tilt_from_rest(rest_mean(&inertial.acc_m_s2, rest.clone())),
    );
    let Some(i) = stances
        .iter()
        .position(|s| s.start <= rest.start && rest.start < s.end)
    else {
        return by_rest;
    };
    let k0 = stances[i].instant.min(n - 1);
    let max = (MAX_STRIDE_S * inertial.sample_rate_hz) as usize;
    let Some(k1) = stances
        .get(i + 1)
        .map(|s| s.instant)
        .filter(|&k1| k1 > k0 && k1 - k0 <= max && k1 < n)
    else {
        return by_rest;
    };
    // The stride's clipped peaks restored by their shape first, as the
    // calibration from the gait does: the closure needs its rotation.
    let mut gyr = inertial.gyr_rad_s[k0..=k1].to_vec();
    declip_axes(&mut gyr, &DeclipSettings::default());
    let acc = &inertial.acc_m_s2[k0..=k1];
    let [sum] = rotated_integrals(&gyr, Vec3::ZERO, 0, k1 - k0, inertial.dt_s(), |j, q| {
        [q.rotate(acc[j])]
    });
    let g = sum * (1.0 / ((k1 - k0) as f64 * inertial.dt_s()));
    match g.norm() > 0.0 {
        true => (k0, tilt_from_rest(g)),
        false => by_rest,
    }
}

/// `series` over `range` as a recording of its own, or, `reversed`,
/// time-reversed (the samples in reverse order, the angular rate negated).
fn part_of(series: &ImuSeries, range: Range<usize>, reversed: bool) -> ImuSeries {
    let mut part = series.samples(range);
    if reversed {
        part.acc_m_s2.reverse();
        part.gyr_rad_s.reverse();
        part.gyr_rad_s.iter_mut().for_each(|w| *w = *w * -1.0);
    }
    part
}

/// The stances of `range` as those of the recording [`part_of`] makes of
/// it (cut to the range).
fn stances_of(detection: &StanceDetection, range: Range<usize>, reversed: bool) -> StanceDetection {
    let sigma = detection.velocity_sigma_m_s.slice(range.clone());
    let (a, e) = (range.start, range.end);
    let mut stances: Vec<Stance> = detection
        .stances
        .iter()
        .filter(|s| s.end > a && s.start < e)
        .map(|s| {
            let (start, end) = (s.start.max(a), s.end.min(e));
            let instant = s.instant.clamp(start, end - 1);
            match reversed {
                false => Stance {
                    start: start - a,
                    end: end - a,
                    instant: instant - a,
                },
                true => Stance {
                    start: e - end,
                    end: e - start,
                    instant: e - 1 - instant,
                },
            }
        })
        .collect();
    if reversed {
        stances.reverse();
    }
    StanceDetection {
        velocity_sigma_m_s: match reversed {
            false => sigma,
            true => sigma.reversed(),
        },
        stances,
    }
}

/// [`eskf::driver::estimate_each_restoring`] of a recording that starts moving
/// (module docs): forwards from the rest `rest` and backwards from it to
/// sample 0, handed to `sink` in time order.
pub fn estimate_both_ways<F>(
    inertial: &ImuSeries,
    detection: &StanceDetection,
    clipping: &GyroClipping,
    rest: Range<usize>,
    settings: &KalmanSettings,
    mut sink: F,
) -> Result<(), CoreError>
where
    F: FnMut(usize, &TrajectorySample, Option<&SampleError<'_>>),
{
    let n = inertial.len();
    let (a, q0) = anchor(inertial, &rest, &detection.stances);
    // Backwards: samples 0..=a reversed, the anchor first.
    let mut before: Vec<TrajectorySample> = Vec::with_capacity(a);
    {
        let mut series = part_of(inertial, 0..a + 1, true);
        let stances = stances_of(detection, 0..a + 1, true);
        let clipped = clipping.part(0..a + 1, true);
        eskf::driver::estimate_each_restoring_with_error(&mut series, &stances, &clipped, q0, settings, |j, s, _| {
            // Reversed sample j is sample a − j; the forward run gives a.
            if j > 0 {
                before.push(TrajectorySample {
                    velocity_m_s: s.velocity_m_s * -1.0,
                    ..*s
                });
            }
        })?;
    }
    // The origin at sample 0.
    let origin = before.last().map_or(Vec3::ZERO, |s| s.position_m);
    // Their error model is the reversed filter's, in reversed time: none
    // is handed out (a stride's SD needs the forward one).
    for (k, s) in before.iter().rev().enumerate() {
        sink(
            k,
            &TrajectorySample {
                position_m: s.position_m - origin,
                ..*s
            },
            None,
        );
    }
    drop(before);
    let mut series = part_of(inertial, a..n, false);
    let stances = stances_of(detection, a..n, false);
    let clipped = clipping.part(a..n, false);
    eskf::driver::estimate_each_restoring_with_error(&mut series, &stances, &clipped, q0, settings, |j, s, e| {
        sink(
            a + j,
            &TrajectorySample {
                position_m: s.position_m - origin,
                ..*s
            },
            Some(e),
        )
    })
}
