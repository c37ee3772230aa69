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

/// [`stance_rotation_of`] on quantised rates, without its per-sample `f64`
/// (soft-float on a Cortex-M4F: ≈ 75,000 instructions a stride, 12 % of
/// the stream, issue 20): each sample is ω_x in rad/s (`f32`), ω_y in
/// units of `roll_lsb_rad_s` and the rotation measure in any integer unit
/// (its least sample is foot flat). ω_y and the rotation being integers,
/// the roll's trapezoid sums, its extreme and the least rate are exact
/// integer sums and comparisons; ω_x is summed with Neumaier's
/// compensation (error ≈ one `f32` rounding of the sum, not one per term).
/// The trapezoid to sample k is `½·dt·(2·Σ_{i≤k} x_i − x_0 − x_k)`; each
/// result is scaled once, in `f64`. Against the `f64` route: the same
/// foot-flat sample and roll extreme, values within `f32` rounding of its
/// inputs. `None` for fewer than two samples.
pub fn stance_rotation_quantized(
    stance: impl Iterator<Item = (f32, i16, u16)>,
    roll_lsb_rad_s: f32,
    fs: f64,
) -> Option<StanceRotation> {
    if fs.is_nan() || fs <= 0.0 {
        return None;
    }
    let mut samples = 0usize;
    // ω_x: Neumaier's sum (hi + lo), the first sample, and at foot flat
    // (the first least rate) the sum and the sample.
    let (mut hi, mut lo) = (0.0f32, 0.0f32);
    let mut first_wx = 0.0f32;
    let mut least = u16::MAX;
    let mut at_flat = None::<(f32, f32, f32)>;
    // ω_y in LSB: the trapezoid's running sum Σ (y_i + y_{i−1}), its
    // lowest value (the most eversion), the lowest sample.
    let mut prev_wy = 0i32;
    let mut roll = 0i32;
    let mut roll_min = 0i32;
    let mut wy_min = i32::MAX;
    for (wx, wy, rate) in stance {
        let wy = i32::from(wy);
        if samples == 0 {
            first_wx = wx;
        } else {
            roll += wy + prev_wy;
        }
        let t = hi + wx;
        lo += if libm::fabsf(hi) >= libm::fabsf(wx) {
            (hi - t) + wx
        } else {
            (wx - t) + hi
        };
        hi = t;
        if rate < least || at_flat.is_none() {
            least = rate;
            at_flat = Some((hi, lo, wx));
        }
        roll_min = roll_min.min(roll);
        wy_min = wy_min.min(wy);
        prev_wy = wy;
        samples += 1;
    }
    let (hi, lo, wx_flat) = at_flat?;
    if samples < 2 {
        return None;
    }
    let dt = 1.0 / fs;
    let lsb = f64::from(roll_lsb_rad_s);
    let pitch_at_flat =
        0.5 * dt * (2.0 * (f64::from(hi) + f64::from(lo)) - f64::from(first_wx) - f64::from(wx_flat));
    // −roll's maximum, at least 0 (the batch's excursion starts at 0).
    let excursion = 0.5 * dt * lsb * f64::from(-roll_min);
    // −ω_y's maximum as the batch reads it (−(y·LSB) in f32, exactly
    // f32(−y)·LSB).
    let peak = f64::from((-wy_min) as f32 * roll_lsb_rad_s);
    Some(StanceRotation {
        strike_angle_deg: (-pitch_at_flat).to_degrees(),
        pronation_excursion_deg: excursion.to_degrees(),
        peak_pronation_velocity_deg_s: peak.to_degrees(),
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

    #[test]
    fn the_stance_rotation_in_f32_and_integers_is_the_f64_routes() {
        use rand_core::{RngCore, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(20);
        let mut unit = || (rng.next_u32() >> 8) as f32 / (1u32 << 24) as f32;
        // The stream history's ω_y quantum, rad/s.
        let lsb = 2e-3f32;
        for trial in 0..200 {
            let len = 2 + trial % 180;
            // A stance's rates: ω_x a few rad/s with a swing-like ramp,
            // ω_y ± 3 rad/s, an integer rotation measure with ties.
            let samples: Vec<(f32, i16, u16)> = (0..len)
                .map(|i| {
                    let wx = 4.0 * (unit() - 0.5) + 0.01 * i as f32;
                    let wy = crate::math32::quantize_int(6.0 * (unit() - 0.5) / lsb, -32767, 32767);
                    let rate = (unit() * 20.0) as u16 * 50;
                    (wx, wy as i16, rate)
                })
                .collect();
            let fs = if trial % 2 == 0 { 400.0 } else { 200.0 };
            let got = stance_rotation_quantized(samples.iter().copied(), lsb, fs).unwrap();
            let want = stance_rotation_of(
                samples.iter().map(|&(wx, wy, rate)| StanceRate {
                    pitch_rad_s: f64::from(wx),
                    roll_rad_s: f64::from(f32::from(wy) * lsb),
                    rotation_rad_s: f64::from(rate),
                }),
                fs,
            )
            .unwrap();
            // Within f32 rounding of the largest partial sum (f32 inputs:
            // 2⁻²⁴ relative each), in degrees: |Σ|·dt·57.3·2⁻²³.
            let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1.2e-7 * scale + 1e-12;
            let pitch_scale = 2.0 * 4.0 * len as f64 / fs * 57.3;
            assert!(close(got.strike_angle_deg, want.strike_angle_deg, pitch_scale), "{trial}: {got:?} {want:?}");
            let roll_scale = 2.0 * 3.0 * len as f64 / fs * 57.3;
            assert!(close(got.pronation_excursion_deg, want.pronation_excursion_deg, roll_scale), "{trial}: {got:?} {want:?}");
            assert_eq!(got.peak_pronation_velocity_deg_s, want.peak_pronation_velocity_deg_s);
        }
        // One sample, or no rate: none.
        assert!(stance_rotation_quantized([(1.0, 1, 1)].into_iter(), lsb, 400.0).is_none());
        assert!(stance_rotation_quantized([(1.0, 1, 1); 3].into_iter(), lsb, 0.0).is_none());
    }
}
