//! The stance pivot height measured with VICON (issue 17): the height `h`
//! of the IMU above its rolling contact, the one number of the Kalman
//! stance update's expected velocity `ω_G × (0, 0, h)`
//! (`KalmanSettings::pivot_height_m`).
//!
//! A foot rolling on the ground without slipping turns about its contact
//! point, so any point of it moves horizontally at `ω × (0, 0, height
//! above the contact)`. At the samples that get the stance update, the
//! IMU's forward velocity from the VICON track, over the forward pivot
//! rate `u = (ω_G × ẑ)·x̂` (the analysis's own attitude and rates), is that
//! height. The track follows a marker body, not the accelerometer: its
//! lever arm `r` (sensor frame, fitted per trial by [`lever::fit`]) adds
//! `u · (ûᵀ r)` (`û` the up direction in the sensor frame, `ûᵀ r` the
//! marker's height above the accelerometer), which is taken off. The
//! estimate is least squares through the origin, `h = Σ u (v − u ûᵀr) /
//! Σ u²`, over every update sample of the strides whose two neighbouring
//! mid-stances lie ≥ 0.5 m apart on the track (the forward direction
//! `x̂` of each side from its own displacement between them; the track's
//! velocity by a central difference over ±2 samples, read `lag` later;
//! samples where the track moves faster than 1 m/s along an axis are a
//! spike or a dropout and are skipped). The sums are returned so that
//! trials pool into one estimate per day.
//!
//! What it measured (`crates/xtask/tests/pivot_height.rs`): with h =
//! 8.6 cm in the update (the default it chose), 2017-11-22 (walking, 15
//! trials, 26,229 update samples) 8.64 cm, per trial 6.1–12.7 cm;
//! 2017-11-27 (jogging, 11 trials, 2,632) 9.97 cm; 2017-12-15 (5 trials,
//! 1,565) 11.46 cm. With the previous 6.5 cm in the update (a first
//! version of this estimate on the plain filtered trajectory, without the
//! clipping restoration) 2017-11-22 read 8.58 cm, the other days 10.06
//! and 11.54 cm. The marker itself reads 2.5–6 cm higher than the IMU.

use siana_core::math::Vec3;
use siana_core::pipeline::{calibrate_series, PipelineSettings, TrajectoryMethod};
use siana_core::sensor::ImuSeries;
use siana_core::stance::detect_stances;
use siana_core::strides::declip::declip_axes;
use siana_core::strides::inertial::inertial_series_with;

use crate::lever;

/// A track step over ±2 samples faster than this along an axis is no
/// foot in stance (a spike, a dropout), m/s.
const MAX_STANCE_TRACK_SPEED_M_S: f64 = 1.0;
/// The neighbouring mid-stances must lie this far apart for a forward
/// direction, m (turning on the spot has none).
const MIN_DIRECTION_M: f64 = 0.5;

/// Least-squares sums of one or more trials (module doc).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PinHeight {
    /// `Σ u (v − u ûᵀr)`, m²/s².
    pub moment: f64,
    /// `Σ u²`, 1/s².
    pub weight: f64,
    /// Update samples used.
    pub samples: usize,
}

impl PinHeight {
    /// The height, m (`None` without samples).
    pub fn height_m(&self) -> Option<f64> {
        (self.weight > 0.0).then(|| self.moment / self.weight)
    }
}

impl std::ops::Add for PinHeight {
    type Output = PinHeight;

    /// The sums of two sets of samples.
    fn add(self, o: PinHeight) -> PinHeight {
        PinHeight {
            moment: self.moment + o.moment,
            weight: self.weight + o.weight,
            samples: self.samples + o.samples,
        }
    }
}

/// The sums of one trial: its series, its VICON track (one position per
/// IMU sample) and the analysis settings (the Kalman trajectory's);
/// `None` when the lever arm cannot be fitted or the trajectory fails.
pub fn pin_height(
    series: &ImuSeries,
    track_m: &[[f64; 3]],
    settings: &PipelineSettings,
) -> Option<PinHeight> {
    let TrajectoryMethod::Kalman(k) = settings.strides.trajectory else {
        return None;
    };
    let kinematics = lever::kinematics_of(series, settings).ok()?;
    let arm = lever::fit(track_m, &kinematics.view())?;
    let calibration = calibrate_series(series, &settings.calibration, None).ok()?;
    let inertial = inertial_series_with(series, &calibration.calibration, |g| {
        declip_axes(g, &k.declip);
    });
    let detection = detect_stances(&inertial, &k.stance).ok()?;
    let fs = series.sample_rate_hz;
    let lag = (arm.lag_s * fs).round().max(0.0) as usize;
    let n = track_m.len().min(kinematics.position_m.len());
    let mut out = PinHeight::default();
    for w in detection.stances.windows(3) {
        let (a, c) = (w[0].instant, w[2].instant);
        if a < 2 || c + lag + 2 >= n {
            continue;
        }
        let along = |d: [f64; 2]| {
            let l = d[0].hypot(d[1]);
            (l >= MIN_DIRECTION_M).then(|| [d[0] / l, d[1] / l])
        };
        let (ta, tc) = (track_m[a + lag], track_m[c + lag]);
        let (pa, pc) = (kinematics.position_m[a], kinematics.position_m[c]);
        let (Some(x_track), Some(x_ours)) = (
            along([tc[0] - ta[0], tc[1] - ta[1]]),
            along([pc.x() - pa.x(), pc.y() - pa.y()]),
        ) else {
            continue;
        };
        for i in w[1].start..w[1].end {
            if detection.velocity_sigma_m_s.get(i).is_none() {
                continue;
            }
            let j = i + lag;
            let v = [
                (track_m[j + 2][0] - track_m[j - 2][0]) * fs / 4.0,
                (track_m[j + 2][1] - track_m[j - 2][1]) * fs / 4.0,
            ];
            if !v.iter().all(|x| x.abs() < MAX_STANCE_TRACK_SPEED_M_S) {
                continue;
            }
            let q = kinematics.orientation[i];
            let w_g = q.rotate(kinematics.gyr_rad_s[i]);
            let u = w_g.y() * x_ours[0] - w_g.x() * x_ours[1];
            let marker_up = q.conjugate().rotate(Vec3::Z).dot(arm.lever_m);
            let v_fwd = v[0] * x_track[0] + v[1] * x_track[1];
            out.moment += u * (v_fwd - u * marker_up);
            out.weight += u * u;
            out.samples += 1;
        }
    }
    Some(out)
}
