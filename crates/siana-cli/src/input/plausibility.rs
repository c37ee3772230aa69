//! Units, rate and axes checked against the data, or the axes found from
//! them (`--axes auto`); the physics is in `siana_core::axes`.
//!
//! - Gyroscope unit: a foot that moves (its specific force varies by more
//!   than [`MOVING_ACC_SD_G`]) swings at several rad/s; a peak rate under
//!   [`MIN_MOVING_PEAK_RAD_S`] is a unit too small, over
//!   [`MAX_PEAK_RAD_S`] (beyond a ±4000 °/s gyroscope's range) too large.
//! - Rate and handedness: each swing integrated from rest ends at rest
//!   only at the right rate and in a right-handed frame
//!   ([`axes::swing_rest`]); another rate or the mirrored frame that ends
//!   the swings at rest [`DECISIVE_RATIO`] times better says the flags are
//!   wrong.
//! - Vertical: at rest gravity lies within [`MAX_VERTICAL_TILT_DEG`] of the
//!   frame's ±Z axis (an instep's slope tilts a sensor 14–28° on the
//!   shared PyShoe trials; upside down is fine, the calibration levels it).

use std::ops::Range;

use siana_core::axes;
use siana_core::math::Vec3;
use siana_core::sensor::{
    AxisMap, GyroUnit, ImuSeries, SensorFrameSettings, STANDARD_GRAVITY_M_S2,
};

use super::frame::{gyro_unit_name, InputFrame, Preset};
use super::reader::RawRecording;
use crate::error::UsageError;

/// Standard deviation of ‖a‖ (in g) above which the recording holds
/// movement: a rest reads 1 g ± a few mg; walking varies by 0.3–1 g.
pub const MOVING_ACC_SD_G: f64 = 0.2;
/// Least 99th-percentile angular rate of a moving foot, rad/s: the shared
/// gait trials peak at 5–11 rad/s, their shuffling and crawling trials at
/// 1.2–4.5; a unit 57× or 1000× too small reads under 0.2.
pub const MIN_MOVING_PEAK_RAD_S: f64 = 0.5;
/// Largest 99th-percentile angular rate any gyroscope reads, rad/s (±4000 °/s = 70 rad/s, minus margin).
pub const MAX_PEAK_RAD_S: f64 = 60.0;
/// Fewest swings for the rate and handedness checks.
pub const MIN_SWINGS: usize = 8;
/// How much better (residual ratio) another rate or the mirrored frame
/// must end the swings at rest to refuse the flags. Set at 1.5 while
/// developing, looking at all shared trials with an earlier swing rule
/// (no merging of slow dips), so not chosen on a held-out fold; with the
/// final rule, by recording day: right frame and rate, the mirrored frame
/// or the rate halved or doubled is at most 1.11× better on 2017-11-22, 0.56× on 2017-11-27,
/// 0.40× on 2017-12-15, 1.18× on 2018-02 (crawling, shuffling) and 0.37×
/// on gaitmap; wrong (mirrored, or the rate 2× off), the gait trials with
/// a reference end 1.76× worse at the least (docs/input.md has the counts).
pub const DECISIVE_RATIO: f64 = 1.5;
/// The same for a frame a named `--preset` stated: twice the margin
/// (mirrored frames of the shared trials measured 1.76× and more; the
/// ones between 1.5× and 3× get a warning instead).
pub const PRESET_DECISIVE_RATIO: f64 = 3.0;
/// Largest angle between gravity at rest and the frame's ±Z axis, degrees.
pub const MAX_VERTICAL_TILT_DEG: f64 = 50.0;
/// Rate factors the rate check tries.
const RATE_FACTORS: [f64; 6] = [0.125, 0.25, 0.5, 2.0, 4.0, 8.0];
/// Rates sensors are commonly run at, Hz: a rate found within 6 % of one is
/// named as it.
const COMMON_RATES_HZ: [f64; 22] = [
    25.0, 50.0, 52.0, 60.0, 100.0, 102.4, 104.0, 120.0, 128.0, 200.0, 204.8, 208.0, 250.0, 256.0,
    400.0, 416.0, 500.0, 512.0, 800.0, 833.0, 1000.0, 1024.0,
];

/// The recording in the local frame: with the flags' axes, checked for
/// plausibility, or with the axes found from the data (`--axes auto`).
/// `take_rows`: made in the place of `rec`'s rows, which are left empty
/// ([`SensorFrameSettings::to_local_owned`]).
pub fn local_series(
    rec: &mut RawRecording,
    frame: &InputFrame,
    mut settings: SensorFrameSettings,
    name: &str,
    warnings: &mut Vec<String>,
    take_rows: bool,
) -> Result<(ImuSeries, SensorFrameSettings), UsageError> {
    if frame.axes_auto {
        settings.axes = AxisMap::IDENTITY;
        settings.left_handed = false;
    }
    let local = match take_rows {
        true => {
            settings.to_local_owned(core::mem::take(&mut rec.acc), core::mem::take(&mut rec.gyr))
        }
        false => settings.to_local(&rec.acc, &rec.gyr),
    };
    let mut series = local.map_err(|e| UsageError(format!("{name}: {e}")))?;
    // What the user stated is kept, with a warning; what a preset assumed
    // is refused.
    let mut judge = |given: bool, flag: &str, r: Result<(), String>| match r {
        Ok(()) => Ok(()),
        Err(m) if given => {
            warnings.push(format!("{m} (kept, as {flag} was given)"));
            Ok(())
        }
        Err(m) => Err(UsageError(m)),
    };
    // The swings, found once for every rate and frame tried on them (they
    // depend on neither).
    let all = axes::swings(&series);
    // How they end at rest as given: for the rate and the axes checks.
    let as_given = axes::swing_rest_of(&series, &all, 1.0, false);
    judge(
        frame.gyro_unit_given,
        "--gyro-unit",
        check_gyro_unit(&series, &settings, name),
    )?;
    // Without time_s nothing else says the rate.
    if rec.time_s.is_none() {
        judge(
            frame.rate_given,
            "--rate",
            check_rate(&series, &all, as_given, frame.rate_given, name),
        )?;
    }
    if !frame.axes_auto {
        if frame.preset_given && !frame.axes_given {
            // A preset named with --preset states its axes: only decisive
            // evidence overturns it, a weaker case is a warning (the
            // handedness test can fail on a recording it was not designed
            // on: a short simulated 2 m/s run's swings end 167 % of
            // gravity's speed from rest as given, 110 % mirrored; a
            // refusal would lose the whole recording).
            // The evidence read once, judged at both margins.
            let evidence = AxesEvidence::of(&series, &all, as_given);
            evidence
                .check(name, PRESET_DECISIVE_RATIO)
                .map_err(UsageError)?;
            if let Err(m) = evidence.check(name, DECISIVE_RATIO) {
                warnings.push(format!(
                    "{m} (kept, as --preset was given: only a mirrored frame {PRESET_DECISIVE_RATIO}× closer to rest refuses it)"
                ));
            }
        } else {
            judge(
                frame.axes_given,
                "--axes/--left-handed",
                AxesEvidence::of(&series, &all, as_given).check(name, DECISIVE_RATIO),
            )?;
        }
        return Ok((series, settings));
    }
    // --axes auto: handedness, then the rotation.
    let as_is = as_given;
    let mirrored = axes::swing_rest_of(&series, &all, 1.0, true);
    let mut left = false;
    if let (Some(a), Some(m)) = (as_is, mirrored) {
        if m.residual < a.residual {
            left = true;
            for v in series
                .acc_m_s2
                .iter_mut()
                .chain(series.gyr_rad_s.iter_mut())
            {
                v.0[2] = -v.0[2];
            }
        }
    }
    let Some(r) = axes::auto_rotation(&series) else {
        return Err(UsageError(format!(
            "{name}: --axes auto needs swings to find the axes from (samples turning faster than {} rad/s), and this recording has none; give the axes with --axes or --preset",
            axes::SWING_MIN_RATE_RAD_S
        )));
    };
    series.rotate(&r);
    let row = |v: [f64; 3]| format!("({:.2}, {:.2}, {:.2})", v[0], v[1], v[2]);
    warnings.push(format!(
        "{name}: --axes auto: {}; up (Z) is {} in the input axes (gravity at rest), right (X) {} (the swings' axis), forward (Y) {}; the direction of travel then turns it by quarter turns (--sensor-yaw auto)",
        if left {
            "the frame is left-handed (the gyroscope turns gravity the mirrored way: swings end at rest only with Z negated), made right-handed by negating z"
        } else {
            "the frame is right-handed (swings end at rest as it is)"
        },
        row(r.0[2]),
        row(r.0[0]),
        row(r.0[1]),
    ));
    Ok((series, settings))
}

/// Standard deviation of ‖a‖, in g. Two passes over the samples, each
/// ‖a‖ computed in both (no vector of n of them).
fn acc_sd_g(series: &ImuSeries) -> f64 {
    let n = series.len().max(1) as f64;
    let in_g = |a: &Vec3| a.norm() / STANDARD_GRAVITY_M_S2;
    let mean = series.acc_m_s2.iter().map(in_g).sum::<f64>() / n;
    let sq = series
        .acc_m_s2
        .iter()
        .map(in_g)
        .map(|x| (x - mean) * (x - mean));
    (sq.sum::<f64>() / n).sqrt()
}

const GYRO_UNITS: [GyroUnit; 3] = [GyroUnit::MilliDegPerS, GyroUnit::DegPerS, GyroUnit::RadPerS];

/// Refuses a gyroscope unit that makes a moving foot turn too slowly or
/// faster than any gyroscope reads, naming the unit that fits.
fn check_gyro_unit(series: &ImuSeries, s: &SensorFrameSettings, name: &str) -> Result<(), String> {
    let (slow, fast) = peak_rate_beyond(series, MIN_MOVING_PEAK_RAD_S, MAX_PEAK_RAD_S)
        .unwrap_or_else(|| {
            let peak = axes::peak_rate_rad_s(series);
            (peak < MIN_MOVING_PEAK_RAD_S, peak > MAX_PEAK_RAD_S)
        });
    // Whether the foot moves matters only for a slow peak.
    let too_slow = slow && acc_sd_g(series) > MOVING_ACC_SD_G;
    if !(too_slow || fast) {
        return Ok(());
    }
    let peak = axes::peak_rate_rad_s(series);
    let raw = peak / s.gyro_unit.to_rad_s();
    // The unit that puts the peak nearest 8 rad/s (a swing's), if in range.
    let best = GYRO_UNITS
        .iter()
        .map(|&u| (u, raw * u.to_rad_s()))
        .filter(|(_, p)| (MIN_MOVING_PEAK_RAD_S..=MAX_PEAK_RAD_S).contains(p))
        .min_by(|a, b| (a.1 / 8.0).ln().abs().total_cmp(&(b.1 / 8.0).ln().abs()));
    let advice = match best {
        Some((u, p)) if u != s.gyro_unit => {
            format!(
                "in {} it peaks at {p:.1} rad/s, as a swinging foot does: use --gyro-unit {}",
                gyro_unit_name(u),
                gyro_unit_name(u)
            )
        }
        _ => "check the gyr_* columns and --gyro-unit".into(),
    };
    let why = if too_slow {
        format!("but the accelerometer shows movement (‖a‖ varies by {:.2} g), and a moving foot swings at several rad/s", acc_sd_g(series))
    } else {
        format!("faster than any gyroscope reads (±4000 °/s is {MAX_PEAK_RAD_S:.0}+ rad/s)")
    };
    Err(format!(
        "{name}: the gyroscope peaks at {peak:.4} rad/s (99th percentile) read in {}, {why}; {advice}",
        gyro_unit_name(s.gyro_unit)
    ))
}

/// Whether [`axes::peak_rate_rad_s`] (the rates' k-th smallest, k = 99 %
/// of them) is below `lo_rad_s` and whether above `hi_rad_s`, from two
/// counts in one pass rather than a selection over a vector of every rate
/// (issue 21): the k-th smallest is below `lo` exactly when more than k
/// rates are, and above `hi` exactly when at most k are not. `None` for
/// an empty series or a NaN rate (where `total_cmp`'s order decides).
fn peak_rate_beyond(series: &ImuSeries, lo_rad_s: f64, hi_rad_s: f64) -> Option<(bool, bool)> {
    let n = series.len();
    let k = (n * 99 / 100).min(n.checked_sub(1)?);
    let (mut below, mut within, mut nan) = (0usize, 0usize, false);
    for w in &series.gyr_rad_s {
        let r = w.norm();
        below += usize::from(r < lo_rad_s);
        within += usize::from(r <= hi_rad_s);
        nan |= r.is_nan();
    }
    (!nan).then_some((below > k, within <= k))
}

/// The common rate within 6 % of `hz`, or `hz` rounded.
fn common_rate(hz: f64) -> f64 {
    COMMON_RATES_HZ
        .iter()
        .copied()
        .filter(|r| (r / hz - 1.0).abs() < 0.06)
        .min_by(|a, b| (a / hz - 1.0).abs().total_cmp(&(b / hz - 1.0).abs()))
        .unwrap_or(hz.round())
}

/// Refuses a rate at which the swings do not end at rest when another,
/// 2, 4 or 8 times off, makes them end at rest [`DECISIVE_RATIO`] times
/// better (a recording without `time_s`: nothing else says the rate).
/// `as_given`: [`axes::swing_rest_of`] the series at its rate.
fn check_rate(
    series: &ImuSeries,
    all: &[Range<usize>],
    as_given: Option<axes::SwingRest>,
    rate_given: bool,
    name: &str,
) -> Result<(), String> {
    let Some(here) = as_given else {
        return Ok(());
    };
    if here.swings < MIN_SWINGS {
        return Ok(());
    }
    let best = RATE_FACTORS
        .iter()
        .filter_map(|&k| axes::swing_rest_of(series, all, k, false).map(|r| (k, r)))
        .min_by(|a, b| a.1.residual.total_cmp(&b.1.residual));
    let Some((k, there)) = best else {
        return Ok(());
    };

    if there.residual * DECISIVE_RATIO > here.residual {
        return Ok(());
    }
    let fs = series.sample_rate_hz;
    let found = common_rate(fs * k);
    Err(format!(
        "{name}: at {fs} Hz ({}) the foot's swings do not end at rest: integrated from one stance, {:.0} % of gravity's speed is left at the next \
         (swings {:.2} s long), against {:.0} % at about {found} Hz (swings {:.2} s); the recording has no time_s column to say its rate: \
         give it with --rate (about {found} Hz from the data)",
        if rate_given { "--rate" } else { "the preset's rate" },
        100.0 * here.residual,
        here.median_swing_s,
        100.0 * there.residual,
        there.median_swing_s,
    ))
}

/// What the axes checks read from a series, once for every margin they
/// are judged at ([`AxesEvidence::check`]; a named `--preset` is judged
/// at two).
struct AxesEvidence {
    /// Gravity at rest and its angle from ±Z, degrees, when that is over
    /// [`MAX_VERTICAL_TILT_DEG`] in a recording that moves.
    tilted: Option<(Vec3, f64)>,
    /// How the swings end at rest as given and mirrored.
    rest: Option<(axes::SwingRest, axes::SwingRest)>,
}

impl AxesEvidence {
    /// `as_given`: [`axes::swing_rest_of`] the series as it is.
    fn of(series: &ImuSeries, all: &[Range<usize>], as_given: Option<axes::SwingRest>) -> Self {
        let tilted = axes::up_direction(series)
            .map(|up| (up, axes::vertical_tilt_deg(up)))
            .filter(|&(_, tilt)| {
                tilt > MAX_VERTICAL_TILT_DEG && acc_sd_g(series) > MOVING_ACC_SD_G
            });
        let rest = as_given.zip(axes::swing_rest_of(series, all, 1.0, true));
        AxesEvidence { tilted, rest }
    }

    /// Refuses axes that put gravity off the vertical at rest or mirror
    /// the frame (the swings end at rest `decisive` times better mirrored).
    fn check(&self, name: &str, decisive: f64) -> Result<(), String> {
        if let Some((up, tilt)) = self.tilted {
            return Err(format!(
                "{name}: with these axes gravity at rest points {} — {tilt:.0}° from the vertical (Z), where a sensor on the instep reads it within {MAX_VERTICAL_TILT_DEG:.0}°: \
                 the axis map is wrong (or the sensor sits on the side of the shoe); use --axes auto to find the axes from the data, or give them with --axes",
                direction(up)
            ));
        }
        let Some((a, m)) = self.rest else {
            return Ok(());
        };
        if a.swings >= MIN_SWINGS && m.residual * decisive <= a.residual {
            return Err(format!(
            "{name}: the axes mirror the sensor's frame: the gyroscope turns gravity the other way from the accelerometer \
             (integrated from one stance, the swings leave {:.0} % of gravity's speed at the next as given, {:.0} % mirrored); \
             the axis map or --left-handed is wrong: use --axes auto to find the axes from the data, or negate one axis (or toggle --left-handed)",
            100.0 * a.residual,
            100.0 * m.residual
            ));
        }
        Ok(())
    }
}

/// "+Z", "−X" …: the frame axis nearest `v`.
fn direction(v: Vec3) -> String {
    let k = (0..3)
        .max_by(|&i, &j| v.0[i].abs().total_cmp(&v.0[j].abs()))
        .unwrap_or(2);
    format!(
        "along {}{}",
        if v.0[k] < 0.0 { "−" } else { "+" },
        ["X", "Y", "Z"][k]
    )
}

/// The presets whose units, rate and axes pass every check on `rec`.
pub fn fitting_presets(rec: &RawRecording, name: &str) -> Vec<Preset> {
    [Preset::Siana, Preset::Pyshoe, Preset::Gaitmap]
        .into_iter()
        .filter(|p| {
            let f = p.frame();
            if let Some(t) = &rec.time_s {
                if super::time::check_time(t, f.sample_rate_hz, name, rec.first_line).is_err() {
                    return false;
                }
            }
            if super::checks::check_gravity(rec, &f, name).is_err()
                || super::checks::check_range(rec, &f, name).is_err()
            {
                return false;
            }
            let Ok(series) = f.to_local(&rec.acc, &rec.gyr) else {
                return false;
            };
            let all = axes::swings(&series);
            let as_given = axes::swing_rest_of(&series, &all, 1.0, false);
            check_gyro_unit(&series, &f, name).is_ok()
                && (rec.time_s.is_some()
                    || check_rate(&series, &all, as_given, false, name).is_ok())
                && AxesEvidence::of(&series, &all, as_given)
                    .check(name, DECISIVE_RATIO)
                    .is_ok()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The counts decide as the selection does: on seeded rates on a
    /// coarse grid (many ties), with the bounds at the 99th percentile
    /// itself, just beside it and far off.
    #[test]
    fn the_peak_rate_counts_decide_as_the_selection() {
        use rand_core::{RngCore, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2026);
        // Uniform in [0, 1).
        let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        for n in [1usize, 2, 7, 100, 101, 1000] {
            let gyr: Vec<Vec3> = (0..n)
                .map(|_| Vec3::new((8.0 * unit()).round() * 0.5, 0.0, (4.0 * unit()).round()))
                .collect();
            let series = ImuSeries {
                sample_rate_hz: 100.0,
                acc_m_s2: vec![Vec3::Z; n],
                gyr_rad_s: gyr,
            };
            let p = axes::peak_rate_rad_s(&series);
            // The neighbouring doubles (p ≥ 0).
            let up = f64::from_bits(p.to_bits() + 1);
            let down = if p > 0.0 {
                f64::from_bits(p.to_bits() - 1)
            } else {
                -1e-300
            };
            for bound in [0.0, p, down, up, 0.5 * p, 2.0 * p + 1.0] {
                for (lo, hi) in [(bound, 1e9), (-1.0, bound), (bound, bound)] {
                    assert_eq!(
                        peak_rate_beyond(&series, lo, hi),
                        Some((p < lo, p > hi)),
                        "n {n}, peak {p}, bounds {lo} {hi}"
                    );
                }
            }
        }
        let empty = ImuSeries {
            sample_rate_hz: 100.0,
            acc_m_s2: Vec::new(),
            gyr_rad_s: Vec::new(),
        };
        assert_eq!(peak_rate_beyond(&empty, 0.5, 60.0), None);
    }
}
