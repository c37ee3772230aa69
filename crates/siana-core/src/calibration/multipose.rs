//! Multi-pose calibration of the accelerometer's offset, scale and
//! misalignment, and of the gyro offset (Tedaldi, Pretto and Menegatti
//! 2014, "A robust and easy to implement method for IMU calibration
//! without external equipments", ICRA 2014, §IV-A).
//!
//! # Why more than one rest
//!
//! A still accelerometer reads gravity, whose length is known (1 g) and
//! whose direction is not. One rest gives one equation, `‖a‖ = g`: a scale
//! and an offset along gravity cannot be told apart, nor the other axes'
//! errors seen ([`super::rest`] says what one rest calibrates). Rested in
//! many orientations, each pose adds an equation, and with 9 distinct
//! orientations (12 or more recommended, as in Tedaldi et al.) the nine
//! parameters below are determined.
//!
//! # Model (Tedaldi eq. 5–9, in the direction that calibrates)
//!
//! `a = T K (a_raw − o)`: `o` the offset (m/s²), `K = diag(k_x, k_y, k_z)`
//! the scale, and `T` a **symmetric** misalignment with a unit diagonal
//! (`T_xy = T_yx = α_xy`, …). Tedaldi's triangular `T` fixes one sensor
//! axis as the reference and so turns the calibrated frame by up to the
//! misalignment; the symmetric `T` turns it by nothing (a symmetric
//! matrix has no rotation part to first order), which keeps the calibrated
//! accelerometer nearest the gyroscope's axes — the rotation between the
//! two sensors is not observable from static poses. Any rotation left is
//! taken up by the levelling of each recording's own rest.
//!
//! The fit is Levenberg–Marquardt (Marquardt 1963, the diagonal-scaled
//! damping) on the residuals `r_i = (‖T K (ā_i − o)‖ − g) / g` of the pose
//! means ā_i, written by hand: nine parameters and a 9×9 normal equation
//! solved by Gaussian elimination, because no maintained no_std LM crate
//! fits the core (nalgebra is only a dev-dependency, for the Madgwick
//! comparison with the `ahrs` crate; making it a dependency of the
//! firmware's crate for one 9×9 solve is not worth its size).
//!
//! # Poses found by stillness alone
//!
//! A pose is a run of consecutive windows that pass the rest detector's
//! still test ([`RestSettings::verdict`](crate::calibration::rest::RestSettings::verdict): the variance of both sensors
//! about their window mean, never the mean's magnitude) and lasts at least
//! `min_pose_s`. Only its middle half is used: a turn slowing to a stop
//! passes the still test (its rate varies by less than the gyro's noise
//! bound, 0.05 rad/s) while it still turns, which biased the gyro offset by
//! 1e-4 rad/s on the simulator's 200 Hz pose recording when only the first
//! and last 0.1 s window were dropped.
//!
//! # When the poses do not determine the model
//!
//! From the Jacobian J at the solution (offsets in g), a pose mean whose
//! length is off by `pose_error_mg` moves each parameter by
//! `pose_error · √((JᵀJ)⁻¹)_jj`. The fit is accepted when every parameter
//! is determined to `max_parameter_error` (0.5 %, or 5 mG for an offset: a
//! 0.5 % scale error is a 0.5 % stride-length error, the accuracy issue 18
//! asks of the multi-pose file; 12 random attitudes of the simulator
//! determine every parameter to 0.21–0.27 % in siana-lab's
//! tests/sim_multipose.rs, and were refused at 0.2 %). `pose_error_mg` = 1 mG is the spread of
//! window norms in the PyShoe rests (±0.6 mG, [`super::accelerometer`]).
//! Six axis-aligned poses (the six-position test) determine scale and
//! offset but not the misalignment, which changes the length of gravity
//! only to second order there: the full model is tried first (with at
//! least 9 poses), then scale and offset alone with the misalignment left
//! at zero, and the fit says which.
//!
//! The gyroscope's offset is the poses' mean rate; its matrix K_ω (into
//! the calibrated accelerometer's axes) comes from the turns between the
//! poses ([`super::pose_gyroscope`]), of which the scale is applied
//! ([`SensorModel::gyro_scale`] says why not the rest).

use alloc::vec::Vec;

use super::least_squares::{dilution, normal_equations, solve};
use super::pose_gyroscope::{fit_gyroscope, GyroFit};
pub use super::poses::{AccelerometerModel, MultiposeSettings, Pose};
use super::rest::{Verdict, WindowStats};
use crate::error::{CoreError, Reason};
use crate::math::{Mat3, Vec3};
use crate::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};

/// Fewest poses of the full model (its nine parameters).
pub const MIN_POSES: usize = 9;
/// Fewest poses of scale and offset alone (the six-position test).
pub const MIN_SCALE_OFFSET_POSES: usize = 6;
/// Two poses count as distinct orientations when their gravity directions
/// differ by more than this, degrees (for the message; the decision is the
/// determinability test).
pub const DISTINCT_DEG: f64 = 10.0;

/// A device's intrinsic errors from the poses: applied to a raw recording
/// before its own Phase I, which then only levels it (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SensorModel {
    pub accelerometer: AccelerometerModel,
    /// The gyro's zero-rate offset, rad/s (mean over the poses).
    pub gyro_bias_rad_s: Vec3,
    /// The gyro's per-axis scale, `ω = diag(s) (ω_raw − b)`: the diagonal
    /// of K_ω from the turns between the poses ([`super::pose_gyroscope`];
    /// ones when they did not determine it). K_ω's off-diagonal part (the
    /// gyro's misalignment and its rotation to the accelerometer) is not
    /// applied: mixing the axes before the pipeline hides clipped readings
    /// from its clipping restoration, which finds them flat along the
    /// sensor's own axes (on the PyShoe trials a mixing of 1e-4 moved
    /// distances by up to 0.33 %; the scale alone, 0.01 %).
    #[cfg_attr(feature = "serde", serde(default = "ones"))]
    pub gyro_scale: Vec3,
}

#[cfg(feature = "serde")]
fn ones() -> Vec3 {
    Vec3::new(1.0, 1.0, 1.0)
}

impl SensorModel {
    /// The series with the model applied to every sample.
    pub fn apply(&self, series: &ImuSeries) -> ImuSeries {
        let m = self.accelerometer.matrix();
        let o = self.accelerometer.offset_m_s2;
        ImuSeries {
            sample_rate_hz: series.sample_rate_hz,
            acc_m_s2: series.acc_m_s2.iter().map(|&a| m.mul_vec(a - o)).collect(),
            gyr_rad_s: series
                .gyr_rad_s
                .iter()
                .map(|&w| {
                    let d = w - self.gyro_bias_rad_s;
                    let k = self.gyro_scale;
                    Vec3::new(d.x() * k.x(), d.y() * k.y(), d.z() * k.z())
                })
                .collect(),
        }
    }
}

/// Which parameters the poses determined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ModelKind {
    /// Offset, scale and misalignment (nine parameters).
    Full,
    /// Offset and scale; the misalignment left at zero (six-position test).
    ScaleOffset,
}

/// The multi-pose calibration and how well the poses determined it.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiposeFit {
    pub model: SensorModel,
    pub kind: ModelKind,
    pub poses: Vec<Pose>,
    /// Poses whose gravity directions differ by more than [`DISTINCT_DEG`].
    pub distinct_orientations: usize,
    /// RMS of ‖a‖ − g over the pose means, mG, raw and calibrated.
    pub rms_before_mg: f64,
    pub rms_after_mg: f64,
    /// The largest standard error of a parameter (module docs).
    pub worst_parameter_error: f64,
    pub iterations: usize,
    /// The gyroscope's K_ω from the turns, when they determined it.
    pub gyro: Option<GyroFit>,
}

/// The static poses of `series`, found by stillness (module docs).
pub fn find_poses(
    series: &ImuSeries,
    settings: &MultiposeSettings,
) -> Result<Vec<Pose>, CoreError> {
    settings.validate()?;
    series.validate()?;
    let rate = series.sample_rate_hz;
    let w = (libm::round(settings.rest.window_s * rate) as usize).max(1);
    let min_windows = (libm::ceil(settings.min_pose_s * rate / w as f64 - 1e-9) as usize).max(1);
    let windows = series.len() / w;
    let mut poses = Vec::new();
    let mut run: Option<usize> = None;
    for i in 0..=windows {
        let still = i < windows && {
            let r = i * w..(i + 1) * w;
            let stats = WindowStats::of(&series.acc_m_s2[r.clone()], &series.gyr_rad_s[r]);
            settings.rest.verdict(&stats) == Verdict::Still
        };
        match (still, run) {
            (true, None) => run = Some(i),
            (false, Some(first)) => {
                if i - first >= min_windows {
                    // The middle half of the run: away from the turns'
                    // slow ends, which pass the still test yet rotate.
                    let (a, b) = (first * w, i * w);
                    let (start, end) = (a + (b - a) / 4, b - (b - a) / 4);
                    poses.push(Pose {
                        start,
                        end,
                        acc_mean_m_s2: Vec3::mean(&series.acc_m_s2[start..end])
                            .unwrap_or(Vec3::ZERO),
                        gyr_mean_rad_s: Vec3::mean(&series.gyr_rad_s[start..end])
                            .unwrap_or(Vec3::ZERO),
                    });
                }
                run = None;
            }
            _ => {}
        }
    }
    Ok(poses)
}

/// How many of `directions` differ from every earlier distinct one by more
/// than [`DISTINCT_DEG`].
pub fn distinct_orientations(acc_means: &[Vec3]) -> usize {
    let cos_max = libm::cos(DISTINCT_DEG.to_radians());
    let mut kept: Vec<Vec3> = Vec::new();
    for u in acc_means.iter().filter_map(|a| a.normalized()) {
        if kept.iter().all(|k| k.dot(u) < cos_max) {
            kept.push(u);
        }
    }
    kept.len()
}

/// Parameters `[k_x, k_y, k_z, α_xy, α_xz, α_yz, o_x, o_y, o_z]`, offsets in g.
type Params = [f64; 9];
const NAMES: [&str; 9] = [
    "the x scale",
    "the y scale",
    "the z scale",
    "the x–y misalignment",
    "the x–z misalignment",
    "the y–z misalignment",
    "the x offset",
    "the y offset",
    "the z offset",
];

fn model_of(p: &Params) -> AccelerometerModel {
    AccelerometerModel {
        scale: Vec3::new(p[0], p[1], p[2]),
        misalignment_rad: Vec3::new(p[3], p[4], p[5]),
        offset_m_s2: Vec3::new(p[6], p[7], p[8]) * STANDARD_GRAVITY_M_S2,
    }
}

/// Residuals `‖T K (a − o)‖ − 1` (a in g) and their Jacobian rows; the
/// columns of parameters not `free` are zero.
fn residuals(p: &Params, means_g: &[Vec3], free: &[bool; 9]) -> (Vec<f64>, Vec<Params>) {
    let model = model_of(p);
    let m = model.matrix();
    let t = model.misalignment_rad.0;
    let o = Vec3::new(p[6], p[7], p[8]);
    let tm = Mat3([[1.0, t[0], t[1]], [t[0], 1.0, t[2]], [t[1], t[2], 1.0]]);
    let mut r = Vec::with_capacity(means_g.len());
    let mut jac = Vec::with_capacity(means_g.len());
    for &a in means_g {
        let d = a - o;
        let y = m.mul_vec(d);
        let n = y.norm();
        r.push(n - 1.0);
        let u = if n > 0.0 { y * (1.0 / n) } else { Vec3::ZERO };
        let k = [p[0], p[1], p[2]];
        let col = |j: usize| Vec3::new(tm.0[0][j], tm.0[1][j], tm.0[2][j]);
        let mcol = |j: usize| Vec3::new(m.0[0][j], m.0[1][j], m.0[2][j]);
        let mut row: Params = [
            u.dot(col(0)) * d[0],
            u.dot(col(1)) * d[1],
            u.dot(col(2)) * d[2],
            u[0] * k[1] * d[1] + u[1] * k[0] * d[0],
            u[0] * k[2] * d[2] + u[2] * k[0] * d[0],
            u[1] * k[2] * d[2] + u[2] * k[1] * d[1],
            -u.dot(mcol(0)),
            -u.dot(mcol(1)),
            -u.dot(mcol(2)),
        ];
        for (x, &f) in row.iter_mut().zip(free) {
            if !f {
                *x = 0.0;
            }
        }
        jac.push(row);
    }
    (r, jac)
}

fn cost(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

/// Levenberg–Marquardt from `K = I/‖ā‖`, `T = I`, `o = 0`. Returns the
/// parameters, the steps taken and the per-parameter dilution.
fn levenberg_marquardt(
    means_g: &[Vec3],
    free: &[bool; 9],
    max_iterations: usize,
) -> (Params, usize, Option<Params>) {
    let mean_norm = means_g.iter().map(|a| a.norm()).sum::<f64>() / means_g.len().max(1) as f64;
    let k0 = if mean_norm > 0.0 {
        1.0 / mean_norm
    } else {
        1.0
    };
    let mut p: Params = [k0, k0, k0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut lambda = 1e-3;
    let (mut r, mut jac) = residuals(&p, means_g, free);
    let mut c = cost(&r);
    let mut steps = 0;
    while steps < max_iterations {
        steps += 1;
        let (jtj, jtr) = normal_equations(&r, &jac);
        let mut a = jtj;
        for i in 0..9 {
            // Marquardt's scaling; a frozen parameter's row is the identity.
            a[i][i] = if free[i] {
                jtj[i][i] * (1.0 + lambda) + 1e-15
            } else {
                1.0
            };
        }
        let Some(delta) = solve(a, jtr.map(|x| -x)) else {
            break;
        };
        let trial: Params = core::array::from_fn(|i| p[i] + delta[i]);
        let (tr, tj) = residuals(&trial, means_g, free);
        let tc = cost(&tr);
        if tc.is_finite() && tc <= c {
            let done =
                c - tc <= 1e-15 * c.max(1e-30) || delta.iter().all(|&d| libm::fabs(d) < 1e-13);
            p = trial;
            (r, jac, c) = (tr, tj, tc);
            lambda = (lambda * 0.1).max(1e-12);
            if done {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e12 {
                break;
            }
        }
    }
    let (jtj, _) = normal_equations(&r, &jac);
    (p, steps, dilution(&jtj, free))
}

fn rms_mg(means_g: &[Vec3], model: &AccelerometerModel) -> f64 {
    let n = means_g.len().max(1) as f64;
    let s: f64 = means_g
        .iter()
        .map(|&a| {
            let e = model.apply(a * STANDARD_GRAVITY_M_S2).norm() / STANDARD_GRAVITY_M_S2 - 1.0;
            e * e
        })
        .sum();
    1000.0 * libm::sqrt(s / n)
}

/// Fits the parameters of `kind` to pose means (m/s²) by
/// Levenberg–Marquardt. Returns the model, the standard error of each
/// parameter (order: scale x, y, z; misalignment xy, xz, yz; offset x, y, z
/// in g; 0 where not fitted) for a pose length known to
/// `settings.pose_error_mg`, `None` when they are not determined at all,
/// and the steps taken.
pub fn fit_model(
    acc_means_m_s2: &[Vec3],
    kind: ModelKind,
    settings: &MultiposeSettings,
) -> (AccelerometerModel, Option<[f64; 9]>, usize) {
    let means_g: Vec<Vec3> = acc_means_m_s2
        .iter()
        .map(|&a| a * (1.0 / STANDARD_GRAVITY_M_S2))
        .collect();
    let free = match kind {
        ModelKind::Full => [true; 9],
        ModelKind::ScaleOffset => [true, true, true, false, false, false, true, true, true],
    };
    let (p, steps, dilution) = levenberg_marquardt(&means_g, &free, settings.max_iterations);
    let model = model_of(&p);
    let error = settings.pose_error_mg / 1000.0;
    let errors = dilution
        .filter(|_| model.is_finite())
        .map(|d| d.map(|x| x * error));
    (model, errors, steps)
}

/// Fits the model to pose means (m/s²): the full model when at least
/// [`MIN_POSES`] poses determine it, else scale and offset alone (module
/// docs). Returns the model, its kind, the worst standard error and the
/// steps taken.
pub fn fit_poses(
    acc_means_m_s2: &[Vec3],
    settings: &MultiposeSettings,
) -> Result<(AccelerometerModel, ModelKind, f64, usize), CoreError> {
    settings.validate()?;
    let n = acc_means_m_s2.len();
    let distinct = distinct_orientations(acc_means_m_s2);
    if n < MIN_SCALE_OFFSET_POSES || distinct < MIN_SCALE_OFFSET_POSES {
        return Err(CoreError::input_with(
            "found {} static poses in {} distinct orientations (gravity directions more than {}° apart); \
             the multi-pose calibration needs at least 9 distinct orientations (12 or more recommended) \
             or the 6 axis-aligned poses of the six-position test, each held still for at least {} s",
            &[n as f64, distinct as f64, DISTINCT_DEG, settings.min_pose_s],
        ));
    }
    let kinds: &[ModelKind] = match n >= MIN_POSES {
        true => &[ModelKind::Full, ModelKind::ScaleOffset],
        false => &[ModelKind::ScaleOffset],
    };
    let mut worst: Option<(usize, f64)> = None;
    for &kind in kinds {
        let (model, errors, steps) = fit_model(acc_means_m_s2, kind, settings);
        let Some(errors) = errors else {
            continue;
        };
        let (j, sigma) =
            errors
                .iter()
                .enumerate()
                .fold((0, 0.0f64), |m, (j, &d)| if d > m.1 { (j, d) } else { m });
        if sigma <= settings.max_parameter_error {
            return Ok((model, kind, sigma, steps));
        }
        // The last model tried (the least demanding) names the culprit.
        worst = Some((j, sigma));
    }
    let reason = match worst {
        Some((j, sigma)) => {
            let (unit_text, value, bound) = match j >= 6 {
                // An offset, in g: said in mG.
                true => (
                    " would be known only to ±{:.1} mG (a pose's length known to {} mG; at most {:.1} mG accepted); \
                     turn the shoe to more different orientations, each axis pointing up and down",
                    sigma * 1000.0,
                    settings.max_parameter_error * 1000.0,
                ),
                false => (
                    " would be known only to ±{:.2} % (a pose's length known to {} mG; at most {:.2} % accepted); \
                     turn the shoe to more different orientations, each axis pointing up and down",
                    sigma * 100.0,
                    settings.max_parameter_error * 100.0,
                ),
            };
            Reason::with(
                "the {} static poses ({} distinct orientations) do not determine the calibration: ",
                &[n as f64, distinct as f64],
            )
            .then(
                &[NAMES[j], unit_text],
                &[value, settings.pose_error_mg, bound],
            )
        }
        None => Reason::with(
            "the {} static poses ({} distinct orientations) do not determine the calibration \
             (the problem is singular): turn the shoe to more different orientations, each axis \
             pointing up and down",
            &[n as f64, distinct as f64],
        ),
    };
    Err(CoreError::InvalidInput(reason))
}

/// The multi-pose calibration of a recording of static poses (module docs).
pub fn calibrate_poses(
    series: &ImuSeries,
    settings: &MultiposeSettings,
) -> Result<MultiposeFit, CoreError> {
    let poses = find_poses(series, settings)?;
    let means: Vec<Vec3> = poses.iter().map(|p| p.acc_mean_m_s2).collect();
    let (accelerometer, kind, worst_parameter_error, iterations) = fit_poses(&means, settings)?;
    // The gyro offset: every pose sample weighs the same.
    let samples: usize = poses.iter().map(|p| p.end - p.start).sum();
    let gyro_bias_rad_s = poses.iter().fold(Vec3::ZERO, |s, p| {
        s + p.gyr_mean_rad_s * (p.end - p.start) as f64
    }) * (1.0 / samples.max(1) as f64);
    let means_g: Vec<Vec3> = means
        .iter()
        .map(|&a| a * (1.0 / STANDARD_GRAVITY_M_S2))
        .collect();
    let gyro = fit_gyroscope(series, &poses, &accelerometer, gyro_bias_rad_s, settings);
    Ok(MultiposeFit {
        model: SensorModel {
            accelerometer,
            gyro_bias_rad_s,
            gyro_scale: gyro.map_or(Vec3::new(1.0, 1.0, 1.0), |g| {
                Vec3::new(g.k_omega.0[0][0], g.k_omega.0[1][1], g.k_omega.0[2][2])
            }),
        },
        gyro,
        kind,
        distinct_orientations: distinct_orientations(&means),
        rms_before_mg: rms_mg(&means_g, &AccelerometerModel::IDENTITY),
        rms_after_mg: rms_mg(&means_g, &accelerometer),
        worst_parameter_error,
        iterations,
        poses,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;
    use alloc::vec;

    const G: f64 = STANDARD_GRAVITY_M_S2;

    /// A raw accelerometer with `true = T K (raw − o)`, i.e. `raw = (T K)⁻¹ true + o`.
    fn truth() -> AccelerometerModel {
        AccelerometerModel {
            scale: Vec3::new(1.0 / 1.08, 1.01, 0.97),
            misalignment_rad: Vec3::new(0.0175, -0.01, 0.005),
            offset_m_s2: Vec3::new(0.1, -0.1, 0.1) * G,
        }
    }

    fn inverse(m: &Mat3) -> Mat3 {
        let a = &m.0;
        let det = m.determinant();
        Mat3(core::array::from_fn(|i| {
            core::array::from_fn(|j| {
                let (i1, i2) = ((j + 1) % 3, (j + 2) % 3);
                let (j1, j2) = ((i + 1) % 3, (i + 2) % 3);
                (a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]) / det
            })
        }))
    }

    fn raw_of(model: &AccelerometerModel, up_in_sensor: Vec3) -> Vec3 {
        inverse(&model.matrix()).mul_vec(up_in_sensor * G) + model.offset_m_s2
    }

    /// Deterministic directions spread over the sphere (a golden spiral).
    fn directions(n: usize) -> Vec<Vec3> {
        (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let r = libm::sqrt(1.0 - z * z);
                let phi = i as f64 * 2.399_963;
                Vec3::new(r * libm::cos(phi), r * libm::sin(phi), z)
            })
            .collect()
    }

    #[test]
    fn inverse_is_right() {
        let m = truth().matrix();
        let p = m.mul_mat(&inverse(&m));
        assert!(p.frobenius_distance(&Mat3::IDENTITY) < 1e-12);
    }

    #[test]
    fn twelve_poses_recover_the_nine_parameters() {
        let t = truth();
        let means: Vec<Vec3> = directions(12).into_iter().map(|u| raw_of(&t, u)).collect();
        let (m, kind, sigma, _) = fit_poses(&means, &MultiposeSettings::default()).unwrap();
        assert_eq!(kind, ModelKind::Full);
        assert!(sigma <= 0.005, "{sigma}");
        // Noise-free poses: the model is recovered to the solver's precision.
        let d = m.matrix().frobenius_distance(&t.matrix());
        assert!(d < 1e-8, "{d}: {m:?}");
        assert!((m.offset_m_s2 - t.offset_m_s2).norm() < 1e-7, "{m:?}");
    }

    #[test]
    fn six_axis_poses_give_scale_and_offset() {
        let t = AccelerometerModel {
            misalignment_rad: Vec3::ZERO,
            ..truth()
        };
        let axes = [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::Y,
            -Vec3::Y,
            Vec3::Z,
            -Vec3::Z,
        ];
        let means: Vec<Vec3> = axes.iter().map(|&u| raw_of(&t, u)).collect();
        let (m, kind, _, _) = fit_poses(&means, &MultiposeSettings::default()).unwrap();
        assert_eq!(kind, ModelKind::ScaleOffset);
        assert!((m.scale - t.scale).norm() < 1e-9, "{m:?}");
        assert!((m.offset_m_s2 - t.offset_m_s2).norm() < 1e-8, "{m:?}");
        assert_eq!(m.misalignment_rad, Vec3::ZERO);
    }

    #[test]
    fn too_few_or_alike_poses_are_refused_with_the_cause() {
        let t = truth();
        let s = MultiposeSettings::default();
        let five: Vec<Vec3> = directions(5).into_iter().map(|u| raw_of(&t, u)).collect();
        let e = alloc::format!("{}", fit_poses(&five, &s).unwrap_err());
        assert!(e.contains("found 5 static poses"), "{e}");
        // Twelve poses within 20° of "up": distinct, but not enough.
        let near: Vec<Vec3> = (0..12)
            .map(|i| {
                let q = Quat::from_axis_angle(
                    Vec3::new(libm::cos(i as f64), libm::sin(i as f64), 0.0),
                    (12.0 + i as f64).to_radians(),
                );
                raw_of(&t, q.rotate(Vec3::Z))
            })
            .collect();
        let e = alloc::format!("{}", fit_poses(&near, &s).unwrap_err());
        assert!(e.contains("do not determine the calibration"), "{e}");
    }

    #[test]
    fn jacobian_matches_central_differences() {
        let means: Vec<Vec3> = directions(4)
            .into_iter()
            .map(|u| raw_of(&truth(), u) * (1.0 / G))
            .collect();
        let p: Params = [1.02, 0.97, 1.05, 0.01, -0.02, 0.03, 0.05, -0.04, 0.02];
        let (_, jac) = residuals(&p, &means, &[true; 9]);
        for j in 0..9 {
            let h = 1e-6;
            let (mut a, mut b) = (p, p);
            a[j] += h;
            b[j] -= h;
            let (ra, _) = residuals(&a, &means, &[true; 9]);
            let (rb, _) = residuals(&b, &means, &[true; 9]);
            for i in 0..means.len() {
                let fd = (ra[i] - rb[i]) / (2.0 * h);
                // Truncation O(h²) and rounding O(1e-16/h): 1e-8 is ample.
                assert!(
                    (fd - jac[i][j]).abs() < 1e-8,
                    "{i} {j}: {fd} vs {}",
                    jac[i][j]
                );
            }
        }
    }

    #[test]
    fn poses_are_found_by_stillness_and_the_gyro_offset_averaged() {
        let t = truth();
        let bias = Vec3::new(0.05, -0.03, 0.02);
        let rate = 100.0;
        let mut series = ImuSeries {
            sample_rate_hz: rate,
            acc_m_s2: vec![],
            gyr_rad_s: vec![],
        };
        for (k, u) in directions(12).into_iter().enumerate() {
            for _ in 0..300 {
                series.acc_m_s2.push(raw_of(&t, u));
                series.gyr_rad_s.push(bias);
            }
            // A turn between poses: the gyro varies.
            for i in 0..50 {
                series.acc_m_s2.push(raw_of(&t, u));
                series
                    .gyr_rad_s
                    .push(bias + Vec3::new(2.0 * libm::sin(i as f64 * 0.3 + k as f64), 0.0, 0.0));
            }
        }
        let fit = calibrate_poses(&series, &MultiposeSettings::default()).unwrap();
        assert_eq!(fit.poses.len(), 12);
        assert_eq!(fit.kind, ModelKind::Full);
        assert!((fit.model.gyro_bias_rad_s - bias).norm() < 1e-12);
        assert!(
            fit.rms_after_mg < 1e-6 && fit.rms_before_mg > 10.0,
            "{fit:?}"
        );
    }
}
