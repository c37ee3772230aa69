//! Moving a VICON track to the accelerometer: the lever arm and time offset
//! between the point the motion capture follows and the point the IMU
//! measures, from rigid-body kinematics.
//!
//! The PyShoe VICON track is the origin of a marker body fixed to the
//! shoe, not the accelerometer inside the IMU. For two points of one rigid
//! body, `p_v = p_s + R r` with `r` the lever arm in the sensor frame, and
//! twice differentiated (Craig, *Introduction to Robotics*, §6.3):
//!
//! `p̈_v = p̈_s + R (α × r + ω × (ω × r))`.
//!
//! The vertical row needs only the sensor's tilt — the up direction in the
//! sensor frame, `u = Rᵀ ẑ` — not its heading, so the frames' unknown
//! relative yaw never enters: `z̈_v − z̈_s = uᵀ ([α]× + [ω]×²) r`, linear in
//! `r`. `z̈_s` (the gravity-free vertical acceleration `uᵀ f − g`), `u` and
//! `ω` come from the IMU and its attitude; `z̈_v` from the track. `r` is the
//! least-squares solution over the samples, for each trial time offset
//! `lag` on a grid (the track and the IMU are sampled at the same instants
//! but not exactly synchronised); the offset with the smallest residual
//! wins. No position or velocity of the IMU's trajectory is used, so the
//! fit does not absorb the analysis's own errors.
//!
//! The track is cleaned as the PyShoe reference was (data README): jumps
//! faster than [`SPIKE_M_S`] and exact repeats (a held marker) are dropped
//! and interpolated, then low-passed at [`LOW_PASS_HZ`] forward and
//! backward. The same low-pass is applied to the IMU side, and samples
//! within [`GUARD_S`] of a dropped one are left out of the fit.
//!
//! On the 31 PyShoe trials with a reference the fit gives a lag of about
//! one sample (the track late by ≈ 6 ms) and a lever arm of ≈ 3 cm forward
//! and ≈ 4 cm up (docs/accuracy.md states the spread).

use siana_core::dsp::{butter, sosfiltfilt, FilterKind};
use siana_core::math::{Quat, Vec3};
use siana_core::pipeline::{calibrate_series, PipelineSettings, TrajectoryMethod};
use siana_core::sensor::ImuSeries;
use siana_core::stance::detect_stances;
use siana_core::strides::declip::declip_axes;
use siana_core::strides::inertial::inertial_series_with;
use siana_core::strides::linalg::{cholesky, cholesky_solve};
use siana_core::strides::strapdown::{gyro_clipping, kalman_trajectory_each};
use siana_core::CoreError;

/// Track steps implying a speed above this are spikes, m/s (the data
/// README's cleaning rule).
pub const SPIKE_M_S: f64 = 12.0;
/// Cut-off of the zero-phase low-pass on both sides, Hz (the README's).
pub const LOW_PASS_HZ: f64 = 10.0;
/// Order of that Butterworth low-pass (one pass; forward and backward
/// doubles it).
pub const LOW_PASS_ORDER: usize = 2;
/// Samples this close to a dropped track sample are not fitted, s.
pub const GUARD_S: f64 = 0.1;
/// Time offsets tried, s: ±20 ms in 0.5 ms steps.
pub const MAX_LAG_S: f64 = 0.02;
pub const LAG_STEP_S: f64 = 0.0005;
/// Least mean square regressor, (rad/s)⁴ or (rad/s²)², for the arm to be
/// determined: a rotation of 0.1 rad/s everywhere gives 10⁻⁴.
pub const MIN_EXCITATION: f64 = 1e-4;

/// The IMU side of the fit, one entry per sample at `sample_rate_hz`
/// (the track's instants).
#[derive(Debug, Clone, Copy)]
pub struct ImuKinematics<'a> {
    pub sample_rate_hz: f64,
    /// Up direction in the sensor frame, `Rᵀ ẑ` (unit).
    pub up: &'a [Vec3],
    /// Gravity-free vertical acceleration of the accelerometer, m/s².
    pub vertical_acc_m_s2: &'a [f64],
    /// Angular rate in the sensor frame, rad/s.
    pub gyr_rad_s: &'a [Vec3],
}

/// [`ImuKinematics`] with its own storage, and the trajectory's attitude
/// and position (for the stride-length change of [`length_changes`]).
#[derive(Debug, Clone, Default)]
pub struct OwnedKinematics {
    pub sample_rate_hz: f64,
    pub up: Vec<Vec3>,
    pub vertical_acc_m_s2: Vec<f64>,
    pub gyr_rad_s: Vec<Vec3>,
    /// Sensor to global frame (`x_G = q ⊗ x_L ⊗ q*`).
    pub orientation: Vec<Quat>,
    pub position_m: Vec<Vec3>,
}

impl OwnedKinematics {
    pub fn view(&self) -> ImuKinematics<'_> {
        ImuKinematics {
            sample_rate_hz: self.sample_rate_hz,
            up: &self.up,
            vertical_acc_m_s2: &self.vertical_acc_m_s2,
            gyr_rad_s: &self.gyr_rad_s,
        }
    }
}

/// The IMU side of a recording as the analysis sees it with a Kalman
/// trajectory (`settings.strides.trajectory`): calibrated and declipped
/// rates, the smoothed attitude's up direction and the gravity-free
/// vertical acceleration, per sample. Errors as the analysis would, or if
/// the settings' trajectory is not the Kalman one.
pub fn kinematics_of(
    series: &ImuSeries,
    settings: &PipelineSettings,
) -> Result<OwnedKinematics, CoreError> {
    let TrajectoryMethod::Kalman(k) = settings.strides.trajectory else {
        return Err(CoreError::setting(
            "trajectory",
            "the lever-arm fit needs the Kalman trajectory's attitude",
        ));
    };
    let calibration = calibrate_series(series, &settings.calibration, None)?;
    let fs = series.sample_rate_hz;
    let at = |t: f64| ((t * fs).round().max(0.0) as usize).min(series.len());
    let rest = at(calibration.rest_s.0)..at(calibration.rest_s.1);
    let mut inertial = inertial_series_with(series, &calibration.calibration, |g| {
        declip_axes(g, &k.declip);
    });
    let clipping = gyro_clipping(series, &calibration.calibration, &k);
    let detection = detect_stances(&inertial, &k.stance)?;
    let n = inertial.len();
    let mut out = OwnedKinematics {
        sample_rate_hz: fs,
        up: vec![Vec3::Z; n],
        vertical_acc_m_s2: vec![0.0; n],
        gyr_rad_s: inertial.gyr_rad_s.clone(),
        orientation: vec![Quat::default(); n],
        position_m: vec![Vec3::ZERO; n],
    };
    kalman_trajectory_each(
        &mut inertial,
        &detection,
        &clipping,
        rest,
        &k,
        |i, sample| {
            out.up[i] = sample.orientation.conjugate().rotate(Vec3::Z);
            out.vertical_acc_m_s2[i] = sample.linear_acc_m_s2.z();
            out.orientation[i] = sample.orientation;
            out.position_m[i] = sample.position_m;
        },
    )?;
    Ok(out)
}

/// The fitted alignment of one track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeverAlignment {
    /// The track's time offset: track sample `k` belongs to the IMU at
    /// `k / fs − lag_s`, s (positive: the track is late).
    pub lag_s: f64,
    /// From the accelerometer to the tracked point, sensor frame, m.
    pub lever_m: Vec3,
    /// RMS vertical-acceleration residual of the fit, m/s².
    pub residual_m_s2: f64,
    /// Samples fitted.
    pub samples: usize,
}

/// The cleaned, low-passed track, one series per axis, and which samples
/// were dropped.
fn cleaned(positions_m: &[[f64; 3]], fs: f64) -> Option<([Vec<f64>; 3], Vec<bool>)> {
    let n = positions_m.len();
    let finite = |p: &[f64; 3]| p.iter().all(|v| v.is_finite());
    // The first finite sample anchors the spike test.
    let first = positions_m.iter().position(finite)?;
    let mut dropped = vec![false; n];
    dropped[..first].iter_mut().for_each(|d| *d = true);
    let mut last_good = first;
    for k in first + 1..n {
        let d = (0..3)
            .map(|i| positions_m[k][i] - positions_m[last_good][i])
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt();
        let steps = (k - last_good) as f64;
        let repeat = positions_m[k] == positions_m[k - 1];
        if repeat || !d.is_finite() || d * fs / steps > SPIKE_M_S {
            dropped[k] = true;
        } else {
            last_good = k;
        }
    }
    let good: Vec<usize> = (0..n).filter(|&k| !dropped[k]).collect();
    if good.len() < 2 {
        return None;
    }
    // Linear interpolation across the dropped samples.
    let axis = |i: usize| -> Option<Vec<f64>> {
        let mut x = vec![0.0; n];
        let mut g = 0;
        for (k, xk) in x.iter_mut().enumerate() {
            while g + 1 < good.len() && good[g + 1] <= k {
                g += 1;
            }
            let (a, b) = (good[g], good[(g + 1).min(good.len() - 1)]);
            *xk = if k <= a || a == b {
                positions_m[a][i]
            } else {
                let w = (k - a) as f64 / (b - a) as f64;
                positions_m[a][i] * (1.0 - w) + positions_m[b][i] * w
            };
        }
        low_pass(&x, fs)
    };
    Some(([axis(0)?, axis(1)?, axis(2)?], dropped))
}

/// The cleaned track's height and dropped samples ([`cleaned`]).
fn cleaned_height(positions_m: &[[f64; 3]], fs: f64) -> Option<(Vec<f64>, Vec<bool>)> {
    let ([_, _, z], dropped) = cleaned(positions_m, fs)?;
    Some((z, dropped))
}

fn low_pass(x: &[f64], fs: f64) -> Option<Vec<f64>> {
    let sos = butter(LOW_PASS_ORDER, LOW_PASS_HZ, FilterKind::LowPass, fs).ok()?;
    sosfiltfilt(&sos, x).ok()
}

/// Central second difference (one-sided ends repeat their neighbour).
fn second_difference(x: &[f64], fs: f64) -> Vec<f64> {
    let n = x.len();
    let mut d = vec![0.0; n];
    for k in 1..n.saturating_sub(1) {
        d[k] = (x[k + 1] - 2.0 * x[k] + x[k - 1]) * fs * fs;
    }
    if n >= 3 {
        d[0] = d[1];
        d[n - 1] = d[n - 2];
    }
    d
}

/// `x` read at fractional sample `k + shift` (linear interpolation), or
/// `None` outside.
fn at(x: &[f64], k: usize, shift: f64) -> Option<f64> {
    let t = k as f64 + shift;
    if t < 0.0 {
        return None;
    }
    let i = t.floor() as usize;
    let w = t - i as f64;
    match (x.get(i), x.get(i + 1)) {
        (Some(a), Some(b)) => Some(a * (1.0 - w) + b * w),
        (Some(a), None) if w == 0.0 => Some(*a),
        _ => None,
    }
}

/// Fits the lever arm and time offset of a track (module doc). `None` when
/// the track is too short or too broken, or the motion does not determine
/// the lever arm (a foot that never rotates).
pub fn fit(positions_m: &[[f64; 3]], imu: &ImuKinematics) -> Option<LeverAlignment> {
    fit_where(positions_m, imu, |_| true)
}

/// [`fit`] on the samples `keep` accepts only (by index), e.g. every
/// other stride, to score the rest with an arm they did not shape.
pub fn fit_where(
    positions_m: &[[f64; 3]],
    imu: &ImuKinematics,
    keep: impl Fn(usize) -> bool,
) -> Option<LeverAlignment> {
    let fs = imu.sample_rate_hz;
    let n = positions_m
        .len()
        .min(imu.up.len())
        .min(imu.vertical_acc_m_s2.len())
        .min(imu.gyr_rad_s.len());
    let (height, dropped) = cleaned_height(&positions_m[..n], fs)?;
    let track_acc = second_difference(&height, fs);
    // Regressors uᵀ([α]× + [ω]×²): column j is uᵀ(α × e_j + ω × (ω × e_j)).
    let alpha: Vec<Vec3> = (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            let span = (b - a).max(1) as f64;
            (imu.gyr_rad_s[b] - imu.gyr_rad_s[a]).scale(fs / span)
        })
        .collect();
    let axes = [Vec3::new(1.0, 0.0, 0.0), Vec3::Y, Vec3::Z];
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(3);
    for e in axes {
        let col: Vec<f64> = (0..n)
            .map(|k| {
                let w = imu.gyr_rad_s[k];
                imu.up[k].dot(alpha[k].cross(e) + w.cross(w.cross(e)))
            })
            .collect();
        columns.push(low_pass(&col, fs)?);
    }
    let sensor_acc = low_pass(&imu.vertical_acc_m_s2[..n], fs)?;
    let guard = (GUARD_S * fs).round() as usize;
    let near_drop = within(&dropped, guard);
    let usable: Vec<usize> = (guard..n.saturating_sub(guard))
        .filter(|&k| !near_drop[k] && keep(k))
        .collect();
    let steps = (MAX_LAG_S / LAG_STEP_S).round() as i64;
    let mut best: Option<LeverAlignment> = None;
    for s in -steps..=steps {
        let lag_s = s as f64 * LAG_STEP_S;
        let shift = lag_s * fs;
        let mut ata = [[0.0; 3]; 3];
        let mut atb = [[0.0; 1]; 3];
        let mut rows = Vec::with_capacity(usable.len());
        for &k in &usable {
            let Some(v) = at(&track_acc, k, shift) else {
                continue;
            };
            let y = v - sensor_acc[k];
            let x = [columns[0][k], columns[1][k], columns[2][k]];
            for i in 0..3 {
                for j in 0..3 {
                    ata[i][j] += x[i] * x[j];
                }
                atb[i][0] += x[i] * y;
            }
            rows.push((x, y));
        }
        // A rotation about one axis only leaves the arm's component along
        // it undetermined: a ridge of 10⁻⁶ of the mean diagonal sets that
        // component to zero and moves the others by a part in 10⁶.
        let trace = ata[0][0] + ata[1][1] + ata[2][2];
        let excited = trace > MIN_EXCITATION * rows.len() as f64;
        if rows.len() < 3 || !excited {
            continue;
        }
        for (i, row) in ata.iter_mut().enumerate() {
            row[i] += 1e-6 * trace / 3.0;
        }
        let Some(l) = cholesky(&ata) else {
            continue;
        };
        let r = cholesky_solve(&l, &atb);
        let r = [r[0][0], r[1][0], r[2][0]];
        let sse: f64 = rows
            .iter()
            .map(|(x, y)| {
                let e = y - (x[0] * r[0] + x[1] * r[1] + x[2] * r[2]);
                e * e
            })
            .sum();
        let residual_m_s2 = (sse / rows.len() as f64).sqrt();
        if best.is_none_or(|b| residual_m_s2 < b.residual_m_s2) {
            best = Some(LeverAlignment {
                lag_s,
                lever_m: Vec3::new(r[0], r[1], r[2]),
                residual_m_s2,
                samples: rows.len(),
            });
        }
    }
    best
}

/// The height of the accelerometer from the track (module doc): the
/// cleaned track read `lag_s` later, minus the lever arm's vertical part
/// `uᵀ r` (low-passed like the track), per IMU sample. `None` as [`fit`].
pub fn sensor_height(
    positions_m: &[[f64; 3]],
    imu: &ImuKinematics,
    alignment: &LeverAlignment,
) -> Option<Vec<f64>> {
    let fs = imu.sample_rate_hz;
    let n = positions_m.len().min(imu.up.len());
    let (height, _) = cleaned_height(&positions_m[..n], fs)?;
    let lever: Vec<f64> = imu.up[..n]
        .iter()
        .map(|u| u.dot(alignment.lever_m))
        .collect();
    let lever = low_pass(&lever, fs)?;
    // Near the ends the shifted instant may fall outside the track: read
    // the track's end sample there (the clamped instant).
    let last = (n - 1) as f64;
    let shift = alignment.lag_s * fs;
    let z: Vec<f64> = (0..n)
        .map(|k| {
            let t = (k as f64 + shift).clamp(0.0, last);
            at(&height, 0, t).unwrap_or(height[n - 1]) - lever[k]
        })
        .collect();
    z.iter().all(|v| v.is_finite()).then_some(z)
}

/// The highest point above the start of `[start_s, end_s]` of a height
/// track sampled at `fs` (the reference's `max_foot_height_m`), or `None`
/// outside the track.
pub fn max_height_m(height_m: &[f64], fs: f64, start_s: f64, end_s: f64) -> Option<f64> {
    let a = (start_s * fs).round();
    let b = (end_s * fs).round();
    if !(a >= 0.0 && b >= a) || b as usize >= height_m.len() {
        return None;
    }
    let (a, b) = (a as usize, b as usize);
    let z0 = height_m[a];
    height_m[a..=b]
        .iter()
        .map(|z| z - z0)
        .try_fold(f64::NEG_INFINITY, |m, h| h.is_finite().then(|| m.max(h)))
}

/// The speed of cleaned, low-passed track axes ([`cleaned`]), m/s per
/// sample, from central differences (one-sided at the ends).
fn speed_of(axes: &[Vec<f64>; 3], fs: f64) -> Vec<f64> {
    let n = axes[0].len();
    let rate = |x: &[f64], k: usize| {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n.saturating_sub(1)));
        (x[b] - x[a]) * fs / (b - a).max(1) as f64
    };
    (0..n)
        .map(|k| axes.iter().map(|x| rate(x, k).powi(2)).sum::<f64>().sqrt())
        .collect()
}

/// The sample of time `t_s` at `fs` from 0 s, rounded (sample instants
/// written with 3 decimals are not exact multiples of 1/fs).
fn sample_at(t_s: f64, fs: f64) -> Option<usize> {
    let k = (t_s * fs).round();
    (k >= 0.0 && k.is_finite()).then_some(k as usize)
}

/// The first sample of the lowest `speed` within `[lo_s, hi_s]` (the
/// ends rounded to samples): gaitmap's mid-stance (its minimum-velocity
/// definition), where PyShoe's reference takes the still period's
/// centre. `None` when no finite sample lies in the interval.
pub fn slowest_sample(speed: &[f64], fs: f64, lo_s: f64, hi_s: f64) -> Option<usize> {
    // Both ends clipped to the data (a NaN end: none; `max` would take
    // the 0).
    if lo_s.is_nan() {
        return None;
    }
    let a = sample_at(lo_s.max(0.0), fs)?;
    let b = sample_at(hi_s, fs)?.min(speed.len().checked_sub(1)?);
    (a..=b)
        .filter(|&k| speed[k].is_finite())
        .min_by(|&x, &y| speed[x].total_cmp(&speed[y]).then(x.cmp(&y)))
}

/// One reference stride for [`speed_checks`]: its instants (the centres
/// of the still periods it starts and ends in) and the two still-period
/// edges inside it (the end of the first, the start of the second), s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StillStride {
    pub start_s: f64,
    pub end_s: f64,
    pub still_end_s: f64,
    pub next_still_start_s: f64,
}

/// Per reference stride, two mean speeds the reference's own
/// `mean_speed_m_s` can be compared with (m/s; `None` outside the data):
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpeedChecks {
    /// The analysis's trajectory `position_m` (sampled at the recording's
    /// instants) read at the stride's own instants: its horizontal
    /// displacement over the stride's time. The analysis over exactly
    /// the reference's interval, free of where each side cuts a stance.
    pub window_m_s: Vec<Option<f64>>,
    /// The reference against itself: the cleaned track's horizontal
    /// displacement between the slowest instants of the stride's two still
    /// periods, over the time between them. How much the per-stride speed
    /// depends on the cutting convention alone.
    pub recut_m_s: Vec<Option<f64>>,
}

/// [`SpeedChecks`] of `strides` from the VICON track `track_m` and the
/// analysis's positions, both sampled at `fs` from 0 s.
pub fn speed_checks(
    track_m: &[[f64; 3]],
    position_m: &[Vec3],
    fs: f64,
    strides: &[StillStride],
) -> SpeedChecks {
    let horizontal = |dx: f64, dy: f64, dt: f64| (dt > 0.0).then(|| dx.hypot(dy) / dt);
    let window_m_s = strides
        .iter()
        .map(|s| {
            let (a, b) = (sample_at(s.start_s, fs)?, sample_at(s.end_s, fs)?);
            let d = *position_m.get(b)? - *position_m.get(a)?;
            horizontal(d.x(), d.y(), s.end_s - s.start_s)
        })
        .collect();
    let cleaned = cleaned(track_m, fs).map(|(axes, _)| {
        let speed = speed_of(&axes, fs);
        (axes, speed)
    });
    let recut_m_s = strides
        .iter()
        .map(|s| {
            let (axes, speed) = cleaned.as_ref()?;
            // The still periods are centred on the stride's instants.
            let a = slowest_sample(speed, fs, 2.0 * s.start_s - s.still_end_s, s.still_end_s)?;
            let b = slowest_sample(
                speed,
                fs,
                s.next_still_start_s,
                2.0 * s.end_s - s.next_still_start_s,
            )?;
            let dt = (b as f64 - a as f64) / fs;
            horizontal(axes[0][b] - axes[0][a], axes[1][b] - axes[1][a], dt)
        })
        .collect();
    SpeedChecks {
        window_m_s,
        recut_m_s,
    }
}

/// One stride's horizontal displacements: the track's (its frame), the
/// trajectory's and the arm's (the trajectory's global frame), m.
#[derive(Debug, Clone, Copy)]
struct Displacements {
    track: [f64; 2],
    ours: [f64; 2],
    arm: [f64; 2],
}

/// How much moving the track to the accelerometer changes each stride's
/// horizontal length, m: `|d − Δ| − |d|` with `d` the cleaned track's
/// displacement over `[start_s, end_s]` (read `lag_s` later) and `Δ` the
/// arm's displacement `R(b) r − R(a) r`, turned into the track's frame.
/// That frame's relation to the trajectory's global frame — a rotation
/// about the vertical, possibly mirrored (the PyShoe track's is) — is
/// fitted once per trial on the stride displacements, the way odometry
/// is aligned before its error is taken (Umeyama 1991, without scale):
/// one angle and one handedness, never a length. `None` per stride
/// outside the track; all `None` when there are fewer than 2 strides.
pub fn length_changes(
    positions_m: &[[f64; 3]],
    kinematics: &OwnedKinematics,
    alignment: &LeverAlignment,
    strides_s: &[(f64, f64)],
) -> Option<Vec<Option<f64>>> {
    let fs = kinematics.sample_rate_hz;
    let n = positions_m
        .len()
        .min(kinematics.orientation.len())
        .min(kinematics.position_m.len());
    let ([x, y, _], _) = cleaned(&positions_m[..n], fs)?;
    let last = n.checked_sub(1)? as f64;
    let track_at = |k: usize| {
        let t = (k as f64 + alignment.lag_s * fs).clamp(0.0, last);
        Some([at(&x, 0, t)?, at(&y, 0, t)?])
    };
    let index = |t: f64| {
        let k = (t * fs).round();
        (k >= 0.0 && k < n as f64).then_some(k as usize)
    };
    // Per stride: the track's and the trajectory's displacement, and the arm's.
    let displacement = |&(a, b): &(f64, f64)| -> Option<Displacements> {
        let (a, b) = (index(a)?, index(b)?);
        let (ta, tb) = (track_at(a)?, track_at(b)?);
        let ours = kinematics.position_m[b] - kinematics.position_m[a];
        let r = alignment.lever_m;
        let arm = kinematics.orientation[b].rotate(r) - kinematics.orientation[a].rotate(r);
        Some(Displacements {
            track: [tb[0] - ta[0], tb[1] - ta[1]],
            ours: [ours.x(), ours.y()],
            arm: [arm.x(), arm.y()],
        })
    };
    let strides: Vec<Option<Displacements>> = strides_s.iter().map(displacement).collect();
    let pairs: Vec<&Displacements> = strides.iter().flatten().collect();
    if pairs.len() < 2 {
        return None;
    }
    // Best rotation (and handedness) taking our displacements onto the track's.
    let fit = |mirror: f64| {
        let (mut c, mut s) = (0.0, 0.0);
        for p in &pairs {
            let (d, o) = (p.track, [p.ours[0], mirror * p.ours[1]]);
            c += o[0] * d[0] + o[1] * d[1];
            s += o[0] * d[1] - o[1] * d[0];
        }
        let angle = s.atan2(c);
        let (sn, cs) = angle.sin_cos();
        let sse: f64 = pairs
            .iter()
            .map(|p| {
                let (d, o) = (p.track, [p.ours[0], mirror * p.ours[1]]);
                let m = [cs * o[0] - sn * o[1], sn * o[0] + cs * o[1]];
                (m[0] - d[0]).powi(2) + (m[1] - d[1]).powi(2)
            })
            .sum();
        (sse, mirror, sn, cs)
    };
    let (a, b) = (fit(1.0), fit(-1.0));
    let (_, mirror, sn, cs) = if a.0 <= b.0 { a } else { b };
    Some(
        strides
            .iter()
            .map(|s| {
                let Displacements { track: d, arm, .. } = (*s)?;
                let arm = [arm[0], mirror * arm[1]];
                let arm = [cs * arm[0] - sn * arm[1], sn * arm[0] + cs * arm[1]];
                let moved = (d[0] - arm[0]).hypot(d[1] - arm[1]);
                Some(moved - d[0].hypot(d[1]))
            })
            .collect(),
    )
}

/// Marks every sample within `radius` of a marked one.
fn within(marks: &[bool], radius: usize) -> Vec<bool> {
    let n = marks.len();
    let mut out = vec![false; n];
    for (k, _) in marks.iter().enumerate().filter(|(_, &m)| m) {
        let lo = k.saturating_sub(radius);
        let hi = (k + radius + 1).min(n);
        out[lo..hi].iter_mut().for_each(|o| *o = true);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use siana_core::math::Quat;

    fn about(axis: Vec3, angle: f64) -> Quat {
        let h = 0.5 * angle;
        Quat([
            h.cos(),
            h.sin() * axis.x(),
            h.sin() * axis.y(),
            h.sin() * axis.z(),
        ])
    }

    /// A foot pitching and rising like a walking stride (and, with
    /// `all_axes`, rolling and turning too), its accelerometer at height
    /// `z_s`; a marker `r` away in the sensor frame, sampled `lag` late.
    /// Body rates are the attitude's derivative, `ω = 2 vec(q* q̇)`.
    fn synthetic(
        r: Vec3,
        lag_s: f64,
        fs: f64,
        all_axes: bool,
    ) -> (Vec<[f64; 3]>, OwnedKinematics, Vec<f64>) {
        let n = (20.0 * fs) as usize;
        let w = 2.0 * core::f64::consts::PI * 0.9; // 0.9 strides per second
        let z_s = |t: f64| 0.06 * (1.0 - (w * t).cos()) + 0.01 * (3.0 * w * t).sin();
        let z_s_acc = |t: f64| 0.06 * w * w * (w * t).cos() - 0.09 * w * w * (3.0 * w * t).sin();
        let k = if all_axes { 1.0 } else { 0.0 };
        let q = |t: f64| {
            let pitch = -0.3 * (1.0 - (w * t).cos()) + 0.2 * (2.0 * w * t).sin();
            let roll = k * 0.15 * (1.5 * w * t + 0.3).sin();
            let yaw = k * 0.4 * (0.5 * w * t).sin();
            about(Vec3::Z, yaw)
                .mul(about(Vec3::new(1.0, 0.0, 0.0), pitch))
                .mul(about(Vec3::Y, roll))
        };
        let rate = |t: f64| {
            let h = 1e-5;
            let dq = q(t + h).add(q(t - h).scale(-1.0)).scale(0.5 / h);
            q(t).conjugate().mul(dq).vector().scale(2.0)
        };
        let mut track = Vec::with_capacity(n);
        let (mut up, mut acc, mut gyr, mut truth) = (vec![], vec![], vec![], vec![]);
        for i in 0..n {
            let t = i as f64 / fs;
            let tv = t - lag_s;
            track.push([0.0, 0.0, z_s(tv) + q(tv).rotate(r).z()]);
            up.push(q(t).conjugate().rotate(Vec3::Z));
            acc.push(z_s_acc(t));
            gyr.push(rate(t));
            truth.push(z_s(t));
        }
        let imu = OwnedKinematics {
            sample_rate_hz: fs,
            up,
            vertical_acc_m_s2: acc,
            gyr_rad_s: gyr,
            ..OwnedKinematics::default()
        };
        (track, imu, truth)
    }

    /// RMS of `a − b` away from the filters' ends (2 s … 18 s at `fs`).
    fn interior_rms(a: &[f64], b: &[f64], fs: f64) -> f64 {
        let (lo, hi) = ((2.0 * fs) as usize, (18.0 * fs) as usize);
        let sse: f64 = (lo..hi).map(|k| (a[k] - b[k]).powi(2)).sum();
        (sse / (hi - lo) as f64).sqrt()
    }

    // Tolerances: the fit differentiates the track and the rates by
    // central differences and reads the track at a fractional lag by
    // linear interpolation, each < 1 % of these 3–5 cm arms at 200 Hz;
    // 1 mm bounds that, and one grid step bounds the lag. The moved
    // track's RMS error budget is 0.5 mm (the 10 Hz low-pass takes 0.5 %
    // of the 2.7 Hz harmonic's 1 cm), while reading the track with the
    // lag's sign wrong errs by ≈ 4 mm.

    #[test]
    fn the_lever_arm_and_lag_of_a_rigid_marker_are_recovered() {
        let fs = 200.0;
        let r = Vec3::new(0.0, 0.03, 0.045);
        let (track, imu, truth) = synthetic(r, 0.006, fs, false);
        let imu = imu.view();
        let a = fit(&track, &imu).expect("fit");
        // Rotation about X alone leaves r_x undetermined by z (the ridge
        // sets it to 0); y and z are fixed by pitch.
        assert!((a.lever_m.y() - 0.03).abs() < 1e-3, "{a:?}");
        assert!((a.lever_m.z() - 0.045).abs() < 1e-3, "{a:?}");
        assert!((a.lag_s - 0.006).abs() <= LAG_STEP_S, "{a:?}");
        let h = sensor_height(&track, &imu, &a).expect("height");
        let raw: Vec<f64> = track.iter().map(|p| p[2]).collect();
        assert!(
            interior_rms(&h, &truth, fs) < 5e-4,
            "{}",
            interior_rms(&h, &truth, fs)
        );
        assert!(
            interior_rms(&raw, &truth, fs) > 5e-3,
            "the marker must differ"
        );
        // And per stride, trough to trough.
        let (s, e) = (5.0 / 0.9, 6.0 / 0.9);
        let got = max_height_m(&h, fs, s, e).unwrap();
        let want = max_height_m(&truth, fs, s, e).unwrap();
        assert!((got - want).abs() < 1e-3, "{got} vs {want}");
    }

    #[test]
    fn all_three_components_are_recovered_when_the_foot_turns_about_every_axis() {
        let fs = 200.0;
        let r = Vec3::new(-0.015, 0.03, 0.045);
        let (track, imu, truth) = synthetic(r, -0.004, fs, true);
        let imu = imu.view();
        let a = fit(&track, &imu).expect("fit");
        assert!((a.lever_m - r).norm() < 1e-3, "{a:?}");
        assert!((a.lag_s + 0.004).abs() <= LAG_STEP_S, "{a:?}");
        let h = sensor_height(&track, &imu, &a).expect("height");
        assert!(
            interior_rms(&h, &truth, fs) < 5e-4,
            "{}",
            interior_rms(&h, &truth, fs)
        );
    }

    #[test]
    fn a_fit_on_half_the_samples_finds_the_same_arm() {
        let fs = 200.0;
        let r = Vec3::new(-0.015, 0.03, 0.045);
        let (track, imu, _) = synthetic(r, 0.0, fs, true);
        let imu = imu.view();
        let odd_seconds = |k: usize| (k / 200) % 2 == 1;
        let a = fit_where(&track, &imu, odd_seconds).expect("fit");
        assert!((a.lever_m - r).norm() < 1e-3, "{a:?}");
        assert!(a.samples < track.len() / 2 + 200, "{a:?}");
        assert_eq!(fit_where(&track, &imu, |_| false), None);
    }

    #[test]
    fn spikes_held_and_missing_samples_are_dropped_before_the_fit() {
        let fs = 200.0;
        let r = Vec3::new(0.0, 0.03, 0.045);
        let (clean, imu, _) = synthetic(r, 0.0, fs, false);
        let imu = imu.view();
        let reference = fit(&clean, &imu).expect("fit");
        let mut track = clean.clone();
        track[0] = [f64::NAN; 3]; // a missing first sample
        track[1000][2] += 0.5; // a 100 m/s jump
        for k in 2000..2030 {
            track[k] = track[1999]; // a held marker
        }
        let a = fit(&track, &imu).expect("fit");
        assert!(
            (a.lever_m - reference.lever_m).norm() < 1e-3,
            "{a:?} vs {reference:?}"
        );
        // The guard leaves out 0.1 s around each dropped sample.
        assert!(a.samples < reference.samples - 40 - 60, "{a:?}");
        // A spike kept in would move the arm by far more: a 0.5 m step's
        // second difference is 2·10⁴ m/s² against residuals of mm/s².
        let h = sensor_height(&track, &imu, &a).expect("height");
        assert!(h.iter().all(|z| z.is_finite()));
    }

    #[test]
    fn a_foot_that_never_rotates_has_no_lever_arm() {
        let n = 2000;
        // A slow lift, never an exact repeat: nothing is dropped, but the
        // regressors are all zero.
        let track: Vec<[f64; 3]> = (0..n).map(|k| [0.0, 0.0, 1e-4 * k as f64]).collect();
        let up = vec![Vec3::Z; n];
        let acc = vec![0.0; n];
        let gyr = vec![Vec3::ZERO; n];
        let imu = ImuKinematics {
            sample_rate_hz: 200.0,
            up: &up,
            vertical_acc_m_s2: &acc,
            gyr_rad_s: &gyr,
        };
        assert_eq!(fit(&track, &imu), None);
    }

    #[test]
    fn speed_checks_read_the_trajectory_and_the_cleaned_track_at_their_instants() {
        let fs = 200.0;
        // A foot creeping forward over [0, 1) s (speed 0.4·|t − 0.3| m/s,
        // slowest at 0.3 s), swinging along x over [1, 2) s, creeping over
        // [2, 3) s (slowest at 2.7 s): 1.696 m between the slowest
        // instants, 1.68 m between the reference's (0.5 and 2.5 s).
        let creep = |t: f64, c: f64| 0.2 * (t - c) * (t - c).abs();
        let x1 = creep(1.0, 0.3);
        let x = |t: f64| {
            if t < 1.0 {
                creep(t, 0.3)
            } else if t < 2.0 {
                x1 + 1.5 * (t - 1.0)
            } else {
                1.5 + x1 + creep(t, 2.7) - creep(2.0, 2.7)
            }
        };
        let n = 600;
        let mut track: Vec<[f64; 3]> = (0..n).map(|k| [x(k as f64 / fs), 0.0, 0.1]).collect();
        // A spike and a held stretch in the swing: cleaned away.
        track[300][0] += 0.4;
        for k in 320..340 {
            track[k] = track[319];
        }
        // The analysis's trajectory: along y at 0.6 m/s throughout, so
        // any other instants would read another displacement.
        let position: Vec<Vec3> = (0..n)
            .map(|k| Vec3::new(0.0, 0.6 * k as f64 / fs, 0.0))
            .collect();
        // Reference instants at the still periods' centres, 3-decimal.
        let stride = StillStride {
            start_s: 0.5,
            end_s: 2.5,
            still_end_s: 0.95,
            next_still_start_s: 2.05,
        };
        let c = speed_checks(&track, &position, fs, &[stride]);
        // 1.2 m over the reference's 2 s.
        let w = c.window_m_s[0].expect("window");
        assert!((w - 0.6).abs() < 1e-12, "{w}");
        // The track's own 1.696 m between its slowest instants (0.3 and
        // 2.7 s, to a sample after the low-pass) over those 2.4 s: 0.7067;
        // the reference's instants would give 0.700, its length over the
        // recut time 0.625.
        let r = c.recut_m_s[0].expect("recut");
        assert!((r - 1.696 / 2.4).abs() < 0.002, "{r}");
        // Outside the data: none.
        let late = StillStride {
            start_s: 2.5,
            end_s: 4.5,
            still_end_s: 2.9,
            next_still_start_s: 4.1,
        };
        let c = speed_checks(&track, &position, fs, &[late]);
        assert_eq!(c.window_m_s[0], None);
        assert_eq!(c.recut_m_s[0], None);
        // The slowest sample of a V-shaped speed is its vertex, ends
        // included after rounding; an empty or outside interval has none.
        let vee: Vec<f64> = (0..100).map(|k| (k as f64 - 63.0).abs()).collect();
        assert_eq!(slowest_sample(&vee, 100.0, 0.2, 0.9), Some(63));
        assert_eq!(slowest_sample(&vee, 100.0, 0.2, 0.5), Some(50));
        // 0.57·100 is 56.99999…: the end is sample 57 all the same.
        assert_eq!(slowest_sample(&vee, 100.0, 0.2, 0.57), Some(57));
        assert_eq!(slowest_sample(&vee, 100.0, 0.8, 0.7), None);
        assert_eq!(slowest_sample(&vee, 100.0, -0.5, 0.3), Some(30));
        assert_eq!(slowest_sample(&vee, 100.0, f64::NAN, 0.3), None);
        assert_eq!(slowest_sample(&vee, 100.0, 1.5, 2.0), None);
    }

    #[test]
    fn max_height_refuses_spans_outside_the_track_and_non_finite_values() {
        let h = [0.0, 0.25, 0.75, 0.5, f64::NAN];
        assert_eq!(max_height_m(&h, 1.0, 0.0, 3.0), Some(0.75));
        assert_eq!(max_height_m(&h, 1.0, 1.0, 3.0), Some(0.5));
        assert_eq!(max_height_m(&h, 1.0, 0.0, 4.0), None);
        assert_eq!(max_height_m(&h, 1.0, 0.0, 5.0), None);
        assert_eq!(max_height_m(&h, 1.0, 3.0, 2.0), None);
    }

    #[test]
    fn stride_lengths_move_with_the_arm_in_a_mirrored_rotated_track_frame() {
        // A foot walking a 2 m circle, its heading turning with the path
        // (≈ 46° per 1.6 s stride) and pitching; the track is the marker
        // 3 cm forward and 4 cm up, in a frame mirrored and turned by 1 rad.
        let fs = 200.0;
        let n = (20.0 * fs) as usize;
        let r = Vec3::new(0.0, 0.03, 0.04);
        let w = 0.5; // rad/s around the circle
        let q = |t: f64| {
            about(Vec3::Z, w * t).mul(about(Vec3::new(1.0, 0.0, 0.0), 0.3 * (7.0 * t).sin()))
        };
        let p_s = |t: f64| {
            Vec3::new(
                2.0 * (w * t).sin(),
                -2.0 * (w * t).cos(),
                0.05 * (7.0 * t).sin(),
            )
        };
        let (sn, cs) = 1.0f64.sin_cos();
        let to_track = |v: Vec3| {
            let m = Vec3::new(v.x(), -v.y(), v.z());
            [cs * m.x() - sn * m.y(), sn * m.x() + cs * m.y(), m.z()]
        };
        let mut kin = OwnedKinematics {
            sample_rate_hz: fs,
            ..OwnedKinematics::default()
        };
        let mut track = Vec::with_capacity(n);
        for i in 0..n {
            let t = i as f64 / fs;
            kin.orientation.push(q(t));
            kin.position_m.push(p_s(t));
            track.push(to_track(p_s(t) + q(t).rotate(r)));
        }
        let alignment = LeverAlignment {
            lag_s: 0.0,
            lever_m: r,
            residual_m_s2: 0.0,
            samples: n,
        };
        let strides: Vec<(f64, f64)> = (0..8)
            .map(|i| (3.0 + 1.6 * i as f64, 4.6 + 1.6 * i as f64))
            .collect();
        let changes = length_changes(&track, &kin, &alignment, &strides).expect("changes");
        let mut worst = 0.0f64;
        for (&(a, b), change) in strides.iter().zip(&changes) {
            let (ka, kb) = ((a * fs).round() as usize, (b * fs).round() as usize);
            let d = |k: usize| track[k];
            let marker = (d(kb)[0] - d(ka)[0]).hypot(d(kb)[1] - d(ka)[1]);
            let sensor = p_s(b) - p_s(a);
            let truth = sensor.x().hypot(sensor.y());
            let moved = marker + change.expect("inside");
            worst = worst.max((moved - truth).abs());
            // The marker's stride differs from the sensor's by millimetres.
            assert!((marker - truth).abs() > 2e-3, "{marker} vs {truth}");
        }
        // The 10 Hz low-pass of a 0.08 Hz circle moves it by < 0.1 mm.
        assert!(worst < 1e-4, "{worst}");
        assert_eq!(
            length_changes(&track, &kin, &alignment, &strides[..1]),
            None
        );
    }
}
