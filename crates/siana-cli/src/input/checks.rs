//! Plausibility of the samples: impossible values, saturation, units.

use siana_core::axes;
use siana_core::math::Vec3;
use siana_core::sensor::{AccUnit, ImuSeries, SensorFrameSettings, STANDARD_GRAVITY_M_S2};

use super::columns::COLUMNS;
use super::reader::RawRecording;
use crate::error::UsageError;

/// Largest accelerometer reading accepted, m/s² (1000 g): sports IMUs
/// saturate at 16–400 g; larger values are wrong units or corrupt data.
pub const MAX_ACC_M_S2: f64 = 1000.0 * STANDARD_GRAVITY_M_S2;
/// Largest angular rate accepted, rad/s (≈ 57 000 deg/s; gyros saturate at
/// 2000–4000 deg/s).
pub const MAX_GYRO_RAD_S: f64 = 1000.0;

/// Refuses physically impossible readings, naming line and column, with a
/// hint at the unit flags (the usual cause).
pub fn check_range(
    rec: &RawRecording,
    frame: &SensorFrameSettings,
    name: &str,
) -> Result<(), UsageError> {
    check_range_with(rec, frame, name, &column_peaks(rec).peak)
}

/// [`check_range`] with the rows' peaks ([`ColumnPeaks::peak`]) already found.
pub fn check_range_with(
    rec: &RawRecording,
    frame: &SensorFrameSettings,
    name: &str,
    peaks: &[f64; 6],
) -> Result<(), UsageError> {
    let ka = frame.acc_unit.to_m_s2();
    let kg = frame.gyro_unit.to_rad_s();
    // No reading beyond a limit unless a column's largest is: |a·k| is
    // |a|·k, and rounding is monotone, so the largest reading decides
    // (NaN passes both ways). Only then the rows are searched for the first.
    let beyond = |k: usize| match k < 3 {
        true => peaks[k] * ka > MAX_ACC_M_S2,
        false => peaks[k] * kg > MAX_GYRO_RAD_S,
    };
    if !(0..6).any(beyond) {
        return Ok(());
    }
    let rows = rec.acc.iter().zip(&rec.gyr).enumerate();
    for (i, (a, g)) in rows {
        for (k, col) in COLUMNS.iter().enumerate() {
            let (raw, si, limit, hint) = if k < 3 {
                (a[k], a[k] * ka, MAX_ACC_M_S2, "--acc-unit")
            } else {
                (g[k - 3], g[k - 3] * kg, MAX_GYRO_RAD_S, "--gyro-unit")
            };
            if si.abs() > limit {
                return Err(UsageError(format!(
                    "{name}: line {}, column '{col}': {raw} is beyond any IMU's range ({} in SI; the limit is {limit:.0}); check {hint} or the data",
                    rec.first_line + i as u64,
                    si
                )));
            }
        }
    }
    Ok(())
}

/// Each column's (`acc_x … gyr_z`) largest absolute reading, with what
/// [`saturation_warnings`] reads at it, from one pass over the rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColumnPeaks {
    /// The largest absolute reading (NaN skipped, 0 for none).
    pub peak: [f64; 6],
    /// Readings at the peak (`|v| ≥ peak`).
    pub hits: [usize; 6],
    /// Two consecutive readings at the peak, somewhere.
    pub flat: [bool; 6],
}

/// The rows' [`ColumnPeaks`], in one pass: the peak so far, and the hits
/// and the flat pair counted at it, started again when it rises. No
/// reading before a new peak is at it, so these are the counts at the
/// last peak, the recording's (the peak as the fold of `f64::max` from 0:
/// a NaN is neither above nor at it). Issue 21: one pass instead of a pass
/// for the peaks and another for the hits.
pub fn column_peaks(rec: &RawRecording) -> ColumnPeaks {
    let mut p = ColumnPeaks {
        peak: [0.0; 6],
        hits: [0; 6],
        flat: [false; 6],
    };
    // Whether the row before was at the peak so far.
    let mut previous = [false; 6];
    for (a, g) in rec.acc.iter().zip(&rec.gyr) {
        for k in 0..6 {
            let v = if k < 3 { a[k] } else { g[k - 3] }.abs();
            // Most readings are under the peak: one comparison.
            if v < p.peak[k] {
                previous[k] = false;
            } else if v > p.peak[k] {
                p.peak[k] = v;
                p.hits[k] = 1;
                p.flat[k] = false;
                previous[k] = true;
            } else if v == p.peak[k] {
                p.hits[k] += 1;
                p.flat[k] |= previous[k];
                previous[k] = true;
            } else {
                // NaN.
                previous[k] = false;
            }
        }
    }
    p
}

/// The accelerometer units `--acc-unit` offers, with their flag values.
const ACC_UNITS: [(AccUnit, &str, &str); 3] = [
    (AccUnit::MilliG, "mg", "mG"),
    (AccUnit::G, "g", "g"),
    (AccUnit::MetersPerSecond2, "m/s2", "m/s²"),
];

/// The specific force's magnitude where the foot is stillest, in input
/// units: the median over [`axes::stillest_windows`] (ranked by both
/// sensors' variance, so in any unit) of each window's mean vector's
/// length. At a rest that is 1 g; in a run that never stands still it is
/// the mid-stances', where the foot is flat and (nearly) still, also about
/// 1 g — unlike the whole recording's median, which fast running lifts to
/// 3–4 g (a 5.5 m/s simulated run: 3.6 g). At most ~100 000 windows are
/// ranked (evenly spaced stretches of the recording; bounded work).
fn still_magnitude(acc: &[[f64; 3]], gyr: &[[f64; 3]], rate_hz: f64) -> f64 {
    let window = ((axes::STILLNESS_WINDOW_S * rate_hz).round() as usize).clamp(1, acc.len().max(1));
    // Whole windows of the recording, every `step`-th one.
    let step = (acc.len() / window / 100_000).max(1);
    let starts: Vec<usize> = (0..acc.len() / window)
        .step_by(step)
        .map(|w| w * window)
        .collect();
    let n = starts.len() * window;
    // Sample k of the kept windows joined. With every window (`step` 1) it
    // is the recording's own, read directly without the index arithmetic:
    // the choice is made once, here, by the readers the ranking and the
    // means are given, not at every read.
    let mut norms = match step {
        1 => still_window_norms(n, window, |k| Vec3(acc[k]), |k| Vec3(gyr[k])),
        _ => {
            let at = |k: usize, v: &[[f64; 3]]| Vec3(v[starts[k / window] + k % window]);
            still_window_norms(n, window, |k| at(k, acc), |k| at(k, gyr))
        }
    };
    if norms.is_empty() {
        return 0.0;
    }
    let mid = norms.len() / 2;
    *norms.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// The finite lengths of the mean specific force of the stillest windows
/// ([`axes::stillest_windows`]) of the `n` samples that `acc` and `gyr`
/// read ([`still_magnitude`]).
fn still_window_norms(
    n: usize,
    window: usize,
    acc: impl Fn(usize) -> Vec3 + Copy,
    gyr: impl Fn(usize) -> Vec3,
) -> Vec<f64> {
    axes::stillest_windows(n, window, acc, gyr)
        .into_iter()
        .filter_map(|r| {
            let k = r.len() as f64;
            let sum = r.fold(Vec3::ZERO, |s, k| s + acc(k));
            Some((sum * (1.0 / k)).norm()).filter(|m| m.is_finite())
        })
        .collect()
}

/// Refuses an accelerometer unit that makes gravity implausible. Where
/// the foot is stillest (`still_magnitude`: a rest, or the mid-stances
/// of a run that never stops) the specific force reads 1 g within a few
/// tenths; a wrong unit is off by 9.81×, 1000× or 102×, far outside the
/// accepted 0.3–3 g.
pub fn check_gravity(
    rec: &RawRecording,
    frame: &SensorFrameSettings,
    name: &str,
) -> Result<(), UsageError> {
    let raw = still_magnitude(&rec.acc, &rec.gyr, frame.sample_rate_hz);
    let in_g = raw * frame.acc_unit.to_m_s2() / STANDARD_GRAVITY_M_S2;
    if (0.3..=3.0).contains(&in_g) {
        return Ok(());
    }
    let chosen = ACC_UNITS
        .iter()
        .find(|u| u.0 == frame.acc_unit)
        .map_or("?", |u| u.2);
    // The unit that puts the median closest to 1 g, if it is plausible.
    let best = ACC_UNITS
        .iter()
        .map(|u| (u, (raw * u.0.to_m_s2() / STANDARD_GRAVITY_M_S2).ln().abs()))
        .filter(|(_, off)| off.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .filter(|(u, off)| *off < 3.0_f64.ln() && u.0 != frame.acc_unit);
    let advice = match best {
        Some((u, _)) => format!("that looks like {}: use --acc-unit {}", u.2, u.1),
        None if raw == 0.0 => "the accelerometer columns are all zero: check the export".into(),
        None => {
            "no accelerometer unit makes that 1 g: check the acc_* columns and --acc-unit".into()
        }
    };
    Err(UsageError(format!(
        "{name}: the accelerometer reads {raw:.4} (median magnitude where the foot is stillest) in {chosen}, i.e. {in_g:.3} g, \
         where a foot-worn sensor reads about 1 g; {advice}"
    )))
}

/// Fewest samples at an axis's extreme reading that count as clipping: a
/// real peak is hit once, a saturated sensor repeats its full scale.
const SATURATION_MIN_SAMPLES: usize = 3;

/// Warnings for axes that hit a full scale: the most extreme reading of
/// the axis, repeated at least `SATURATION_MIN_SAMPLES` times and held
/// for two consecutive samples at least once (a clipped peak is flat; a
/// sharp impact peak that merely recurs over a long recording is not),
/// and large (over 2 g or 4 rad/s ≈ 230 deg/s, below which no IMU
/// saturates), so a constant or quiet axis never trips it.
pub fn saturation_warnings(
    rec: &RawRecording,
    frame: &SensorFrameSettings,
    name: &str,
) -> Vec<String> {
    saturation_warnings_with(frame, name, &column_peaks(rec))
}

/// [`saturation_warnings`] with the rows' [`column_peaks`] already found.
pub fn saturation_warnings_with(
    frame: &SensorFrameSettings,
    name: &str,
    peaks: &ColumnPeaks,
) -> Vec<String> {
    let ka = frame.acc_unit.to_m_s2();
    let kg = frame.gyro_unit.to_rad_s();
    let mut out = Vec::new();
    for (k, col) in COLUMNS.iter().enumerate() {
        let (scale, floor) = if k < 3 {
            (ka, 2.0 * STANDARD_GRAVITY_M_S2)
        } else {
            (kg, 4.0)
        };
        let peak = peaks.peak[k];
        if peak * scale < floor {
            continue;
        }
        let (hits, flat) = (peaks.hits[k], peaks.flat[k]);
        if hits >= SATURATION_MIN_SAMPLES && flat {
            out.push(format!(
                "{name}: column '{col}' sits at ±{peak} (its full scale?) in {hits} samples: the sensor saturated; \
                 peaks there are clipped, so forces and speeds of those strides read low"
            ));
        }
    }
    out
}

/// Shortest recording `analyze` accepts, s: a 0.5 s rest and one stride
/// (about 1 s running, 1.4 s walking) do not fit in less.
pub const MIN_RECORDING_S: f64 = 2.0;

/// Refuses a recording shorter than `min_s` seconds, saying what it needs.
pub fn check_duration(series: &ImuSeries, min_s: f64, name: &str) -> Result<(), UsageError> {
    let d = series.len() as f64 / series.sample_rate_hz;
    if d < min_s {
        return Err(UsageError(format!(
            "{name}: the recording is too short: {} samples at {} Hz = {d:.3} s; an analysis needs at least {min_s} s \
             (a rest of 0.5 s standing still, then walking or running)",
            series.len(),
            series.sample_rate_hz
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(acc_z: &[f64]) -> RawRecording {
        RawRecording {
            acc: acc_z.iter().map(|&z| [0.0, 0.0, z]).collect(),
            gyr: vec![[0.0; 3]; acc_z.len()],
            time_s: None,
            first_line: 2,
            header: None,
        }
    }

    /// The one-pass peaks, hits and flat pairs are those of the two
    /// passes they replaced (the peaks' fold, then the hits counted at
    /// them): on seeded rows on a coarse grid (many ties, peaks that
    /// rise, negative zeros, NaN).
    #[test]
    fn the_column_peaks_are_those_of_two_passes() {
        fn reference(rec: &RawRecording) -> ColumnPeaks {
            let col = |i: usize, k: usize| {
                if k < 3 {
                    rec.acc[i][k]
                } else {
                    rec.gyr[i][k - 3]
                }
            };
            let n = rec.acc.len();
            let peak: [f64; 6] =
                std::array::from_fn(|k| (0..n).fold(0.0f64, |m, i| m.max(col(i, k).abs())));
            let at = |i: usize, k: usize| col(i, k).abs() >= peak[k];
            ColumnPeaks {
                peak,
                hits: std::array::from_fn(|k| (0..n).filter(|&i| at(i, k)).count()),
                flat: std::array::from_fn(|k| (1..n).any(|i| at(i, k) && at(i - 1, k))),
            }
        }
        use rand_core::{RngCore, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(21);
        for n in [0usize, 1, 2, 5, 50, 400] {
            let mut value = || match rng.next_u64() % 9 {
                0 => f64::NAN,
                1 => -0.0,
                v => (v as f64 - 5.0) * 1000.0,
            };
            let rows: Vec<[f64; 3]> = (0..2 * n).map(|_| [value(), value(), value()]).collect();
            let r = RawRecording {
                acc: rows[..n].to_vec(),
                gyr: rows[n..].to_vec(),
                time_s: None,
                first_line: 2,
                header: None,
            };
            let (got, want) = (column_peaks(&r), reference(&r));
            assert_eq!(
                got.peak.map(f64::to_bits),
                want.peak.map(f64::to_bits),
                "n {n}"
            );
            assert_eq!((got.hits, got.flat), (want.hits, want.flat), "n {n}");
        }
    }

    #[test]
    fn flat_clipping_warns_but_recurring_sharp_peaks_do_not() {
        let frame = SensorFrameSettings::SIANA; // mG
                                                // A sharp 8 g peak recurring every 100 samples (a repeated stride).
        let mut z: Vec<f64> = (0..1000)
            .map(|i| if i % 100 == 50 { -8000.0 } else { -1000.0 })
            .collect();
        assert!(saturation_warnings(&rec(&z), &frame, "r").is_empty());
        // The same peaks clipped flat at 4 g over three samples each.
        for p in (50..1000).step_by(100) {
            z[p - 1..=p + 1].fill(-4000.0);
        }
        let w = saturation_warnings(&rec(&z), &frame, "r");
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("'acc_z' sits at ±4000") && w[0].contains("30 samples"),
            "{}",
            w[0]
        );
        // A quiet constant axis never warns.
        assert!(saturation_warnings(&rec(&[-1000.0; 50]), &frame, "r").is_empty());
    }

    #[test]
    fn gravity_in_the_wrong_unit_names_the_right_one() {
        let g = STANDARD_GRAVITY_M_S2;
        let frame = SensorFrameSettings::SIANA; // mG
        assert!(check_gravity(&rec(&[-1000.0; 10]), &frame, "r").is_ok());
        let err = check_gravity(&rec(&[-g; 10]), &frame, "r").unwrap_err().0;
        assert!(err.contains("--acc-unit m/s2"), "{err}");
        let err = check_gravity(&rec(&[-1.0; 10]), &frame, "r").unwrap_err().0;
        assert!(err.contains("--acc-unit g"), "{err}");
        let err = check_gravity(&rec(&[0.0; 10]), &frame, "r").unwrap_err().0;
        assert!(err.contains("all zero"), "{err}");
    }

    #[test]
    fn gravity_is_read_where_the_foot_is_stillest_not_over_the_whole_run() {
        // A run that never stands still, 400 Hz, strides of 0.25 s: a
        // 40 ms flat mid-stance (1 g, a few mG of noise, slow rates), then
        // a swing whose specific force swings between 2 and 6 g and whose
        // rate swings at 10 rad/s (in mdeg/s). The whole-run median is
        // ≈ 4 g; the stillest windows read 1 g.
        let mut r = rec(&[]);
        for stride in 0..40 {
            for i in 0..100 {
                let noise = (((stride * 100 + i) * 7919) % 13) as f64 - 6.0;
                if i < 16 {
                    r.acc.push([noise, 0.5 * noise, -1000.0 + noise]);
                    r.gyr.push([300.0 * noise, -200.0 * noise, 100.0 * noise]);
                } else {
                    let p = (i as f64 * 0.3).sin();
                    r.acc.push([1500.0 * p, 500.0, -4000.0 - 2000.0 * p]);
                    r.gyr.push([573_000.0 * p, 50_000.0 * p, 0.0]);
                }
            }
        }
        let frame = SensorFrameSettings::SIANA; // mG, mdeg/s, 400 Hz
        assert!(median_of(&r.acc) > 3000.0);
        let still = still_magnitude(&r.acc, &r.gyr, frame.sample_rate_hz);
        assert!((still - 1000.0).abs() < 20.0, "{still}");
        assert!(check_gravity(&r, &frame, "r").is_ok());
    }

    /// Past 100 000 windows only every `step`-th is ranked (here every
    /// other one): 400 000 samples at 100 Hz, windows of 2 samples, the
    /// even windows varying a little at 1000, the odd ones perfectly still
    /// at 3000. Ranking every window would keep only odd ones (3000); the
    /// kept even ones, read through the joined index, read 1000.
    #[test]
    fn still_magnitude_ranks_only_every_step_th_window_of_a_long_recording() {
        let (mut acc, mut gyr) = (Vec::new(), Vec::new());
        for w in 0..200_000usize {
            let d = 1.0 + (w % 7) as f64;
            let (a, g) = if w % 2 == 0 {
                (
                    [[0.0, 0.0, 1000.0 + d], [0.0, 0.0, 1000.0 - d]],
                    [[d, 0.0, 0.0], [-d, 0.0, 0.0]],
                )
            } else {
                ([[0.0, 0.0, 3000.0]; 2], [[0.0; 3]; 2])
            };
            acc.extend_from_slice(&a);
            gyr.extend_from_slice(&g);
        }
        assert_eq!(still_magnitude(&acc, &gyr, 100.0), 1000.0);
        // Under 100 000 windows, every one is ranked: the still odd ones.
        assert_eq!(still_magnitude(&acc[..1000], &gyr[..1000], 100.0), 3000.0);
    }

    fn median_of(acc: &[[f64; 3]]) -> f64 {
        let mut n: Vec<f64> = acc
            .iter()
            .map(|a| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt())
            .collect();
        n.sort_by(f64::total_cmp);
        n[n.len() / 2]
    }
}
