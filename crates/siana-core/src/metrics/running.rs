//! Metrics users of running wearables expect (RunScribe, Stryd, Garmin),
//! from the events and the inertial signals of one right-foot sensor.
//! Definitions, formulas and sources: docs/metrics.md.
//!
//! Angles are in degrees (`_deg`), angular rates in degrees per second
//! (`_deg_s`), as those products report them. The sensor frame is SPEC's
//! L: X right, Y forward, Z up. Sagittal (pitch) rate is ω_x, positive
//! dorsiflexing (toe up); rate about the forward axis is ω_y, and for the
//! right foot a rotation of −Y (the top of the foot rolling medially, to
//! −X) is eversion, i.e. pronation.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use crate::math::Vec3;

/// Foot strike type by the foot strike angle (Altman & Davis 2012,
/// "A kinematic method for footstrike pattern detection in barefoot and
/// shod runners", Gait & Posture 35:298): rearfoot above 8°, forefoot
/// below −1.6°, midfoot between.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum StrikeType {
    Rearfoot,
    Midfoot,
    Forefoot,
}

/// Rearfoot strikes have a foot strike angle above this, degrees.
pub const REARFOOT_MIN_DEG: f64 = 8.0;
/// Forefoot strikes have a foot strike angle below this, degrees.
pub const FOREFOOT_MAX_DEG: f64 = -1.6;

impl StrikeType {
    /// The type of a strike at `angle_deg` (module doc, Altman & Davis).
    pub fn of_angle(angle_deg: f64) -> StrikeType {
        if angle_deg > REARFOOT_MIN_DEG {
            StrikeType::Rearfoot
        } else if angle_deg < FOREFOOT_MAX_DEG {
            StrikeType::Forefoot
        } else {
            StrikeType::Midfoot
        }
    }
}

/// What the gyroscope says about one stance `[contact, toe_off]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceRotation {
    /// Foot strike angle: the foot's pitch at contact relative to its pitch
    /// at foot flat, degrees, toe up positive: `−∫_{D_o}^{flat} ω_x dt`.
    pub strike_angle_deg: f64,
    /// Pronation excursion: largest eversion reached after contact,
    /// `max_t −∫_{D_o}^{t} ω_y dt` over the stance, degrees (≥ 0).
    pub pronation_excursion_deg: f64,
    /// Peak pronation velocity: `max −ω_y` over the stance, deg/s.
    pub peak_pronation_velocity_deg_s: f64,
}

/// The rotation of the stance from sample `contact` to `toe_off` of the
/// angular rates `gyr_rad_s` (rad/s, frame L) at `fs` Hz. Foot flat is the
/// least-rotating sample of the stance (smallest |ω|). `None` when the
/// stance is empty or out of the series.
pub fn stance_rotation(
    gyr_rad_s: &[Vec3],
    fs: f64,
    contact: usize,
    toe_off: usize,
) -> Option<StanceRotation> {
    if toe_off <= contact || toe_off >= gyr_rad_s.len() {
        return None;
    }
    stance_rotation_of(
        gyr_rad_s[contact..=toe_off].iter().map(|w| StanceRate {
            pitch_rad_s: w.x(),
            roll_rad_s: w.y(),
            rotation_rad_s: w.norm(),
        }),
        fs,
    )
}

/// One stance sample as [`stance_rotation_of`] reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceRate {
    /// ω_x, rad/s (dorsiflexing positive).
    pub pitch_rad_s: f64,
    /// ω_y, rad/s (eversion negative for the right foot).
    pub roll_rad_s: f64,
    /// How much the foot rotates, any non-negative measure (|ω|, or a
    /// windowed RMS rate): its smallest sample is foot flat.
    pub rotation_rad_s: f64,
}

/// [`stance_rotation`] of the stance samples from contact to toe-off (both
/// included) at `fs` Hz, whatever holds them (the batch's series, the
/// stream's history). `None` for fewer than two samples.
pub fn stance_rotation_of(
    stance: impl Iterator<Item = StanceRate>,
    fs: f64,
) -> Option<StanceRotation> {
    if fs.is_nan() || fs <= 0.0 {
        return None;
    }
    let dt = 1.0 / fs;
    // Trapezoidal integrals from the contact sample; the strike angle is
    // the pitch at the first least-rotating sample.
    let mut pitch = 0.0;
    let mut roll = 0.0;
    let mut strike = 0.0;
    let mut least = f64::INFINITY;
    let mut excursion: f64 = 0.0;
    let mut peak_rate = f64::NEG_INFINITY;
    let mut previous: Option<StanceRate> = None;
    let mut samples = 0usize;
    for w in stance {
        if let Some(p) = previous {
            pitch += 0.5 * (w.pitch_rad_s + p.pitch_rad_s) * dt;
            roll += 0.5 * (w.roll_rad_s + p.roll_rad_s) * dt;
        }
        if w.rotation_rad_s < least {
            least = w.rotation_rad_s;
            strike = -pitch;
        }
        excursion = excursion.max(-roll);
        peak_rate = peak_rate.max(-w.roll_rad_s);
        previous = Some(w);
        samples += 1;
    }
    (samples >= 2).then(|| StanceRotation {
        strike_angle_deg: strike.to_degrees(),
        pronation_excursion_deg: excursion.to_degrees(),
        peak_pronation_velocity_deg_s: peak_rate.to_degrees(),
    })
}

/// Cadence, steps per minute, of a stride of `stride_time_s`: two steps
/// per stride, `120 / T_Tr`.
pub fn cadence_steps_min(stride_time_s: f64) -> Option<f64> {
    (stride_time_s > 0.0).then(|| 120.0 / stride_time_s)
}

/// Flight time after the right foot's toe-off: `max(0, I_o − D_f)`, s (no
/// flight while walking: the left foot lands before the right leaves).
pub fn flight_time_s(toe_off_s: Option<f64>, left_contact_s: Option<f64>) -> Option<f64> {
    Some((left_contact_s? - toe_off_s?).max(0.0))
}

/// Symmetry index of the right step `T_P` against the left step
/// `T_Tr − T_P` (Robinson et al. 1987): `200 (R − L) / (R + L)` %; 0 for
/// perfectly symmetric steps, positive when the right step is longer.
pub fn step_time_asymmetry_pct(step_time_s: Option<f64>, stride_time_s: f64) -> Option<f64> {
    let right = step_time_s?;
    let left = stride_time_s - right;
    (right > 0.0 && left > 0.0).then(|| 200.0 * (right - left) / (right + left))
}

/// Heading change from the previous stride, degrees, counter-clockwise
/// (left turn) positive, wrapped to (−180, 180].
pub fn turning_angle_deg(previous_rad: Option<f64>, this_rad: Option<f64>) -> Option<f64> {
    let d = (this_rad? - previous_rad?).to_degrees();
    let mut w = libm::fmod(d, 360.0);
    if w > 180.0 {
        w -= 360.0;
    } else if w <= -180.0 {
        w += 360.0;
    }
    Some(w)
}

#[cfg(feature = "alloc")]
/// Coefficient of variation, `100 · SD / mean` % (sample SD, n − 1), of
/// the values; `None` under two values or with a zero mean.
pub fn cv_pct(values: impl Iterator<Item = f64>) -> Option<f64> {
    let v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    if v.len() < 2 {
        return None;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean != 0.0).then(|| 100.0 * libm::sqrt(var) / libm::fabs(mean))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_heel_strike_rolls_down_and_everts_by_hand_computed_angles() {
        // 100 Hz. Contact at 0: the foot plantar-flexes at −2 rad/s for
        // 0.1 s (10 samples), is still for 0.2 s, then pushes off. Roll:
        // −1 rad/s for 0.1 s from contact.
        let fs = 100.0;
        let mut g = alloc::vec![Vec3::new(0.0, 0.0, 0.0); 41];
        for (k, w) in g.iter_mut().enumerate() {
            let x = if k <= 10 {
                -2.0
            } else if k >= 30 {
                -4.0
            } else {
                0.0
            };
            let y = if k <= 10 { -1.0 } else { 0.0 };
            // A little rotation everywhere but foot flat (k = 20).
            let z = if k == 20 { 0.0 } else { 0.01 };
            *w = Vec3::new(x, y, z);
        }
        let r = stance_rotation(&g, fs, 0, 40).unwrap();
        // Pitch integral to foot flat: 10 full samples at −2 (0.1 s) plus
        // the half trapezoid from sample 10 to 11: −0.2 − 0.01 = −0.21 rad.
        assert!((r.strike_angle_deg - 0.21f64.to_degrees()).abs() < 1e-9);
        // Eversion: 0.1 s at 1 rad/s plus a half step = 0.105 rad.
        assert!((r.pronation_excursion_deg - 0.105f64.to_degrees()).abs() < 1e-9);
        assert!((r.peak_pronation_velocity_deg_s - 1f64.to_degrees()).abs() < 1e-9);
        assert_eq!(
            StrikeType::of_angle(r.strike_angle_deg),
            StrikeType::Rearfoot
        );
        assert_eq!(StrikeType::of_angle(-5.0), StrikeType::Forefoot);
        assert_eq!(StrikeType::of_angle(3.0), StrikeType::Midfoot);
        assert!(stance_rotation(&g, fs, 40, 40).is_none());
        assert!(stance_rotation(&g, fs, 0, 41).is_none());
    }

    #[test]
    fn timing_metrics_by_hand() {
        assert_eq!(cadence_steps_min(0.75), Some(160.0));
        assert_eq!(cadence_steps_min(0.0), None);
        // Running: toe-off 0.25 s, left landing 0.375 s: 0.125 s of flight.
        assert_eq!(flight_time_s(Some(0.25), Some(0.375)), Some(0.125));
        // Walking: the left lands before the right leaves.
        assert_eq!(flight_time_s(Some(0.65), Some(0.55)), Some(0.0));
        assert_eq!(flight_time_s(None, Some(0.5)), None);
        // Right step 0.55 s, left 0.45 s: 200·0.1/1.0 = 20 %.
        let a = step_time_asymmetry_pct(Some(0.55), 1.0).unwrap();
        assert!((a - 20.0).abs() < 1e-12);
        assert_eq!(step_time_asymmetry_pct(Some(0.5), 1.0), Some(0.0));
        assert_eq!(step_time_asymmetry_pct(Some(1.2), 1.0), None);
    }

    #[test]
    fn turning_wraps_and_cv_is_the_sample_cv() {
        let deg = |d: f64| Some(d.to_radians());
        let t = turning_angle_deg(deg(170.0), deg(-170.0)).unwrap();
        assert!((t - 20.0).abs() < 1e-9, "{t}");
        let t = turning_angle_deg(deg(-170.0), deg(170.0)).unwrap();
        assert!((t + 20.0).abs() < 1e-9, "{t}");
        assert_eq!(turning_angle_deg(None, deg(3.0)), None);
        // 1, 2, 3: mean 2, sample SD 1 → 50 %.
        let cv = cv_pct([1.0, 2.0, 3.0].into_iter()).unwrap();
        assert!((cv - 50.0).abs() < 1e-12);
        assert_eq!(cv_pct([1.0].into_iter()), None);
    }
}
