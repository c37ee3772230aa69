//! The calibrated signals in one frame, as strapdown integration needs.
//!
//! Calibration maps the accelerometer by `K_A` (SPEC eq. 12), which from a
//! single rest is mostly a rotation levelling the rest vector (17° on the
//! PyShoe shoe), and leaves the gyroscope in the sensor frame. Integrating
//! the gyroscope in one frame and the accelerometer in another tilts every
//! swing by that angle. [`inertial_series`] rotates the gyroscope by the
//! rotation part R of `K_A` (polar decomposition `K_A = R S`), so both
//! sensors share the levelled frame: `ω = R K_ω (ω_raw − b)`, `a = K_A a_raw`.

use crate::calibration::Calibration;
use crate::math::{Mat3, Vec3};
use crate::math32::Affine;
#[cfg(feature = "alloc")]
use crate::sensor::{ImuSamples, ImuSeries};
#[cfg(feature = "alloc")]
use alloc::vec::Vec;
#[cfg(feature = "alloc")]
use core::cell::Cell;
use crate::sensor::STANDARD_GRAVITY_M_S2;

/// Typical zero-g offset of a consumer MEMS accelerometer after soldering,
/// 1σ, as a fraction of g (ICM-42688, LSM6DSO data sheets: ±20 mg).
pub const ACC_OFFSET_SIGMA_G: f64 = 0.020;
/// Typical sensitivity (scale) error of the same parts, 1σ (±0.5–1 %).
pub const ACC_SCALE_SIGMA: f64 = 0.010;

/// The share of the rest-length error attributed to an offset along the rest
/// gravity direction rather than to scale: the two explain one rest
/// equally well (SPEC §3), so they are split by their prior variances,
/// σ_o² / (σ_o² + σ_s²) with both in g (0.8 with the constants above).
pub fn offset_share() -> f64 {
    let o = ACC_OFFSET_SIGMA_G * ACC_OFFSET_SIGMA_G;
    let s = ACC_SCALE_SIGMA * ACC_SCALE_SIGMA;
    o / (o + s)
}

/// The orthogonal polar factor R of `m = R S` (Higham 1986: Newton's
/// iteration `X ← (X + X⁻ᵀ)/2`, quadratically convergent), or `None` if `m`
/// is singular or a reflection.
pub fn rotation_part(m: &Mat3) -> Option<Mat3> {
    let mut x = *m;
    for _ in 0..30 {
        let det = x.determinant();
        if !(det.is_finite() && det > 1e-12) {
            return None;
        }
        // X⁻ᵀ = cof(X) / det(X).
        let a = &x.0;
        let cof: [[f64; 3]; 3] = core::array::from_fn(|i| {
            core::array::from_fn(|j| {
                let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
                let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
                (a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]) / det
            })
        });
        let next = Mat3(core::array::from_fn(|i| {
            core::array::from_fn(|j| 0.5 * (a[i][j] + cof[i][j]))
        }));
        let step = next.frobenius_distance(&x);
        x = next;
        if step < 1e-14 {
            break;
        }
    }
    Some(x)
}

#[cfg(feature = "alloc")]
/// The calibrated series with the gyroscope in the accelerometer's frame
/// (module doc). A `K_A` without a proper rotation part leaves the
/// calibrated series as it is.
///
/// The accelerometer, too, is re-read for strapdown. The thesis's K_A puts
/// the whole error of the rest length into a scale (b = 0, eq. 9–12): a
/// consumer part's 20–50 mG offset then becomes a 2–5 % scale on every
/// swing, and a stride-length error of the same size that no
/// zero-velocity update can see (the foot starts and ends each stride at
/// rest). With `K_A = s R` and a rest that read `‖ā‖ = g (1 + ε)` raw
/// (`s = 1/(1 + ε)`), the share [`offset_share`] of ε is taken as an
/// offset along the levelled rest direction ẑ and the rest as scale:
/// `a = (R a_raw − f ε g ẑ) / (1 + (1 − f) ε)`. The rest still reads
/// exactly 1 g up.
pub fn inertial_series(raw: &ImuSeries, calibration: &Calibration) -> ImuSeries {
    inertial_series_with(raw, calibration, |_| {})
}

#[cfg(feature = "alloc")]
/// [`inertial_series`], with `prepare_gyro` applied to the calibrated
/// angular rates before they are turned into the accelerometer's frame,
/// while they are still along the sensor's own axes (where a clipped axis
/// is flat: [`crate::strides::declip`]).
pub fn inertial_series_with(
    raw: &ImuSeries,
    calibration: &Calibration,
    prepare_gyro: impl FnOnce(&mut [Vec3]),
) -> ImuSeries {
    into_inertial(raw.clone(), calibration, prepare_gyro)
}

#[cfg(feature = "alloc")]
/// [`inertial_series_with`] of a raw series the caller hands over, made in
/// its place (no second copy of the recording): the same values.
pub fn into_inertial(
    mut raw: ImuSeries,
    calibration: &Calibration,
    prepare_gyro: impl FnOnce(&mut [Vec3]),
) -> ImuSeries {
    let map = InertialMap::new(calibration);
    raw.acc_m_s2.iter_mut().for_each(|a| *a = map.acc(*a));
    raw.gyr_rad_s
        .iter_mut()
        .for_each(|w| *w = calibration.apply_gyr(*w));
    prepare_gyro(&mut raw.gyr_rad_s);
    raw.gyr_rad_s.iter_mut().for_each(|w| *w = map.turn_gyr(*w));
    raw
}

/// [`inertial_series`] of one raw sample: the accelerometer's map
/// ([`strapdown_acc`], or the calibration where there is none) and the
/// rotation that turns the calibrated gyroscope into its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertialMap {
    calibration: Calibration,
    rotation: Option<Mat3>,
    acc: Option<StrapdownAcc>,
}

impl InertialMap {
    pub fn new(calibration: &Calibration) -> Self {
        let rotation = rotation_part(&calibration.k_a);
        InertialMap {
            calibration: *calibration,
            rotation,
            acc: rotation.and_then(|_| strapdown_acc(calibration)),
        }
    }
    /// One raw accelerometer reading in the inertial frame.
    // `#[inline]`: copied into every codegen unit, so the detectors' loops
    // inline it (`acc_at`) wherever the crate's partition puts them (a
    // helper added to dsp/filtfilt.rs moved the partition and left it a
    // call in `detect_stances_of` and `measure_swings`: +66 instructions
    // a sample, callgrind, the bench's 10-minute run).
    #[inline]
    pub fn acc(&self, a_raw: Vec3) -> Vec3 {
        match &self.acc {
            Some(m) => m.apply(a_raw),
            None => self.calibration.apply_acc(a_raw),
        }
    }
    /// One calibrated angular rate (sensor axes) in the inertial frame.
    pub fn turn_gyr(&self, w: Vec3) -> Vec3 {
        match &self.rotation {
            Some(r) => r.mul_vec(w),
            None => w,
        }
    }
}

#[cfg(feature = "alloc")]
/// The inertial series of a raw one, read on the fly ([`ImuSamples`]):
/// the values of [`inertial_series_with`] whose `prepare_gyro` changed the
/// calibrated rates at the samples of `prepared` (in sample order, the
/// calibrated rate there after it: [`prepared_gyro`]), with no copy of the
/// recording (issue 21: 48 B a sample).
#[derive(Debug, Clone)]
pub struct InertialSamples<'a, R: ?Sized = ImuSeries> {
    /// The raw series, in any store read through [`ImuSamples`].
    pub raw: &'a R,
    pub map: &'a InertialMap,
    pub prepared: &'a [(usize, Vec3)],
    /// Where the last look-up in `prepared` ended: the readers go forward
    /// in time, so the next one starts there (a search only when they go
    /// back).
    pub cursor: Cell<usize>,
}

#[cfg(feature = "alloc")]
impl<'a, R: ?Sized> InertialSamples<'a, R> {
    pub fn new(raw: &'a R, map: &'a InertialMap, prepared: &'a [(usize, Vec3)]) -> Self {
        InertialSamples {
            raw,
            map,
            prepared,
            cursor: Cell::new(0),
        }
    }

    /// The restored calibrated rate of sample `k`, if it was restored.
    #[inline]
    fn prepared_at(&self, k: usize) -> Option<Vec3> {
        let p = self.prepared;
        let mut i = self.cursor.get().min(p.len());
        if i > 0 && p[i - 1].0 >= k {
            i = p.partition_point(|&(j, _)| j < k);
        }
        while i < p.len() && p[i].0 < k {
            i += 1;
        }
        self.cursor.set(i);
        p.get(i).filter(|&&(j, _)| j == k).map(|&(_, w)| w)
    }
}

#[cfg(feature = "alloc")]
impl<R: ImuSamples + ?Sized> ImuSamples for InertialSamples<'_, R> {
    fn sample_rate_hz(&self) -> f64 {
        self.raw.sample_rate_hz()
    }
    fn len(&self) -> usize {
        self.raw.len()
    }
    // Inlined into the detectors' loops (two per sample: the strapdown
    // stances, the events' swing measure): a call of its own cost about 34
    // of its 80 instructions (callgrind), the two matrix products the rest.
    #[inline]
    fn acc_at(&self, k: usize) -> Vec3 {
        self.map.acc(self.raw.acc_at(k))
    }
    #[inline]
    fn gyr_at(&self, k: usize) -> Vec3 {
        let w = match self.prepared_at(k) {
            Some(w) => w,
            None => self.map.calibration.apply_gyr(self.raw.gyr_at(k)),
        };
        self.map.turn_gyr(w)
    }
}

#[cfg(feature = "alloc")]
/// The calibrated rates of `raw` (sensor axes) that `prepare_gyro` changes,
/// as `(sample, rate after it)` in sample order, and how many readings it
/// changed, which it returns (none: nothing to compare). Its input is made
/// once and dropped (24 B a sample while it runs).
pub fn prepared_gyro(
    raw: &ImuSeries,
    calibration: &Calibration,
    prepare_gyro: impl FnOnce(&mut [Vec3]) -> usize,
) -> (Vec<(usize, Vec3)>, usize) {
    let calibrated = |w: &Vec3| calibration.apply_gyr(*w);
    let mut g: Vec<Vec3> = raw.gyr_rad_s.iter().map(calibrated).collect();
    let out = prepare_gyro(&mut g);
    if out == 0 {
        return (Vec::new(), 0);
    }
    let same = |a: Vec3, b: Vec3| (0..3).all(|i| a.0[i].to_bits() == b.0[i].to_bits());
    let changed = g
        .iter()
        .zip(&raw.gyr_rad_s)
        .enumerate()
        .filter(|(_, (w, w_raw))| !same(**w, calibrated(w_raw)))
        .map(|(k, (w, _))| (k, *w))
        .collect();
    (changed, out)
}

/// The accelerometer map for strapdown, `a = (R (a_raw − o) − p) · s`
/// ([`inertial_series`]): R the rotation part of K_A, o the calibration's
/// accelerometer offset, p an offset along the levelled vertical and s a
/// scale that together read the rest's remaining length error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrapdownAcc {
    pub rotation: Mat3,
    pub pre_offset: Vec3,
    pub post_offset: Vec3,
    pub scale: f64,
}

impl StrapdownAcc {
    pub fn apply(&self, a_raw: Vec3) -> Vec3 {
        (self.rotation.mul_vec(a_raw - self.pre_offset) - self.post_offset) * self.scale
    }
}

/// The strapdown accelerometer map of `calibration`, or `None` when K_A
/// has no proper rotation part or no positive scale. The offset o
/// ([`Calibration::acc_offset_m_s2`], measured from the gait) lies across
/// gravity; the rest's length error left after removing it is split
/// between an offset along gravity and a scale by [`offset_share`]
/// (module docs).
pub fn strapdown_acc(calibration: &Calibration) -> Option<StrapdownAcc> {
    let rotation = rotation_part(&calibration.k_a)?;
    let s = libm::cbrt(calibration.k_a.determinant());
    if !(s.is_finite() && s > 0.0) {
        return None;
    }
    let eps = 1.0 / s - 1.0;
    let f = offset_share();
    Some(StrapdownAcc {
        rotation,
        pre_offset: calibration.acc_offset(),
        post_offset: Vec3::Z * (f * eps * STANDARD_GRAVITY_M_S2),
        scale: 1.0 / (1.0 + (1.0 - f) * eps),
    })
}

/// The calibration and the strapdown frame of [`inertial_series`] as `f32`
/// maps of one raw sample, built once (the streaming driver's per-sample
/// path).
#[derive(Debug, Clone, Copy)]
pub struct CalibratedMaps {
    /// `K_A a` (events).
    pub acc_cal: Affine,
    /// Row x of `K_ω (ω − b)` (events).
    pub gyr_cal: Affine,
    /// The strapdown frame (as [`inertial_series`]).
    pub acc_in: Affine,
    pub gyr_in: Affine,
}

impl CalibratedMaps {
    pub fn new(c: &Calibration) -> Self {
        let acc_cal = Affine::new(&c.k_a, c.acc_offset(), Vec3::ZERO, 1.0);
        let gyr_cal = Affine::new(&c.k_omega, c.gyro_bias_rad_s, Vec3::ZERO, 1.0);
        let (acc_in, gyr_in) = match (rotation_part(&c.k_a), strapdown_acc(c)) {
            (Some(r), map) => {
                let gyr_in =
                    Affine::new(&r.mul_mat(&c.k_omega), c.gyro_bias_rad_s, Vec3::ZERO, 1.0);
                match map {
                    Some(m) => (
                        Affine::new(&m.rotation, m.pre_offset, m.post_offset, m.scale),
                        gyr_in,
                    ),
                    None => (acc_cal, gyr_in),
                }
            }
            (None, _) => (acc_cal, gyr_cal),
        };
        CalibratedMaps {
            acc_cal,
            gyr_cal,
            acc_in,
            gyr_in,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Quat, Vec3};

    #[test]
    fn a_rest_length_error_is_split_into_offset_and_scale() {
        // A sensor tilted 0.2 rad reading 1.03 g at rest (a 30 mG error):
        // K_A = R/1.03 from the closed form.
        let g = STANDARD_GRAVITY_M_S2;
        let tilt = Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), 0.2);
        let rest_raw = tilt.conjugate().rotate(Vec3::Z * (1.03 * g));
        let r = tilt.to_matrix();
        let cal = Calibration {
            k_a: r.scale(1.0 / 1.03),
            gyro_bias_rad_s: Vec3::ZERO,
            k_omega: Mat3::IDENTITY,
            acc_offset_m_s2: None,
        };
        // A forward swing acceleration of 20 m/s² in the levelled frame.
        let swing_raw = rest_raw + tilt.conjugate().rotate(Vec3::Y * 20.0);
        let raw = ImuSeries {
            sample_rate_hz: 100.0,
            acc_m_s2: alloc::vec![rest_raw, swing_raw],
            gyr_rad_s: alloc::vec![Vec3::ZERO; 2],
        };
        let out = inertial_series(&raw, &cal);
        // The rest still reads exactly 1 g up.
        assert!(
            (out.acc_m_s2[0] - Vec3::Z * g).norm() < 1e-9,
            "{:?}",
            out.acc_m_s2[0]
        );
        // The swing is scaled by 1/(1 + 0.2·0.03), not 1/1.03.
        let f = offset_share();
        assert!((f - 0.8).abs() < 1e-12);
        let forward = out.acc_m_s2[1].y();
        assert!(
            (forward - 20.0 / (1.0 + (1.0 - f) * 0.03)).abs() < 1e-9,
            "{forward}"
        );
    }

    /// A calibration with every term away from identity: K_A a rotation
    /// scaled by 1.01, a gyro offset, K_ω with scale and cross-axis
    /// terms, an accelerometer offset.
    fn tilted_calibration() -> Calibration {
        let r = Quat::from_axis_angle(Vec3::new(1.0, 0.3, 0.0), 0.29);
        Calibration {
            k_a: r.to_matrix().scale(1.01),
            gyro_bias_rad_s: Vec3::new(0.01, -0.02, 0.005),
            k_omega: Mat3([[1.01, 0.002, 0.0], [0.0, 0.99, 0.001], [0.0, 0.0, 1.0]]),
            acc_offset_m_s2: Some(Vec3::new(0.1, -0.05, 0.0)),
        }
    }

    #[test]
    fn the_series_read_on_the_fly_are_the_stored_ones_bit_for_bit() {
        use crate::calibration::CalibratedSamples;
        use crate::sensor_yaw::{turn_about_z, ZTurn};
        use crate::strides::declip::{declip_axes, DeclipSettings};
        let cal = tilted_calibration();
        // A swing whose x rate clips flat at 6 rad/s for 6 samples (the
        // shape restoration raises it there and nowhere else).
        let n = 200;
        let raw = ImuSeries {
            sample_rate_hz: 100.0,
            acc_m_s2: (0..n)
                .map(|k| Vec3::new(libm::sin(k as f64 * 0.1), 0.5, 9.7 + 0.01 * k as f64))
                .collect(),
            gyr_rad_s: (0..n)
                .map(|k| {
                    let x = 9.0 * libm::sin(core::f64::consts::PI * k as f64 / 40.0);
                    Vec3::new(x.min(6.0), 0.3 * x, -0.1)
                })
                .collect(),
        };
        let settings = DeclipSettings::default();
        let mut restored = 0;
        let stored = inertial_series_with(&raw, &cal, |g| restored = declip_axes(g, &settings));
        let (prepared, count) = prepared_gyro(&raw, &cal, |g| declip_axes(g, &settings));
        assert!(restored > 0 && count == restored && !prepared.is_empty());
        let map = InertialMap::new(&cal);
        let view = InertialSamples::new(&raw, &map, &prepared);
        let bits = |v: Vec3| v.0.map(f64::to_bits);
        for k in 0..n {
            assert_eq!(bits(view.acc_at(k)), bits(stored.acc_m_s2[k]), "{k}");
            assert_eq!(bits(view.gyr_at(k)), bits(stored.gyr_rad_s[k]), "{k}");
        }
        // Read backward, too (the look-up's cursor searches again).
        for k in (0..n).rev() {
            assert_eq!(bits(view.gyr_at(k)), bits(stored.gyr_rad_s[k]), "{k}");
        }
        let in_place = into_inertial(raw.clone(), &cal, |g| {
            prepared.iter().for_each(|&(k, w)| g[k] = w)
        });
        assert_eq!(in_place, stored);
        // The calibrated series, turned.
        for deg in [0.0, 90.0, 180.0, -37.0] {
            let mut turned = cal.apply(&raw);
            turn_about_z(&mut turned, deg);
            let view = CalibratedSamples {
                raw: &raw,
                calibration: &cal,
                turn: ZTurn::by_deg(deg),
            };
            for k in 0..n {
                assert_eq!(bits(view.acc_at(k)), bits(turned.acc_m_s2[k]), "{deg} {k}");
                assert_eq!(bits(view.gyr_at(k)), bits(turned.gyr_rad_s[k]), "{deg} {k}");
            }
            for axis in 0..3 {
                let same = |a: Vec<f64>, b: Vec<f64>| {
                    a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits())
                };
                assert!(same(view.acc_axis_of(axis), turned.acc_axis(axis)), "{deg} {axis}");
                assert!(same(view.gyr_axis_of(axis), turned.gyr_axis(axis)), "{deg} {axis}");
            }
        }
    }

    #[test]
    fn the_calibrated_series_read_on_the_fly_is_checked_as_the_stored_one() {
        use crate::calibration::CalibratedSamples;
        use crate::sensor_yaw::ZTurn;
        let cal = Calibration {
            k_a: Mat3::IDENTITY.scale(1e200),
            ..Calibration::default()
        };
        let mut raw = ImuSeries {
            sample_rate_hz: 100.0,
            acc_m_s2: alloc::vec![Vec3::Z; 10],
            gyr_rad_s: alloc::vec![Vec3::ZERO; 10],
        };
        // Sample 6's 1e200 g overflows to ∞ through a K_A of 1e200: past
        // the bound, each sample is checked, and it is named.
        raw.acc_m_s2[6] = Vec3::Z * 1e200;
        let err = |raw: &ImuSeries, cal: &Calibration| {
            let view = CalibratedSamples {
                raw,
                calibration: cal,
                turn: ZTurn::by_deg(90.0),
            };
            let stored = cal.apply(raw);
            let (a, b) = (view.validate_samples(), stored.validate());
            assert_eq!(a.is_ok(), b.is_ok());
            a.err().map(|e| alloc::format!("{e}"))
        };
        assert!(err(&raw, &cal).is_some_and(|e| e.contains("sample 6")));
        // A finite series through a finite calibration, within the bound.
        assert_eq!(err(&raw, &Calibration::default()), None);
        raw.gyr_rad_s[3].0[1] = f64::NAN;
        assert!(err(&raw, &Calibration::default()).is_some_and(|e| e.contains("sample 3")));
    }

    #[test]
    fn polar_factor_of_a_scaled_rotation_is_the_rotation() {
        let r = Quat::from_axis_angle(Vec3::new(1.0, 0.2, 0.0), 0.3).to_matrix();
        // K = R S with a symmetric positive stretch S.
        let s = Mat3([[1.02, 0.01, 0.0], [0.01, 0.98, 0.0], [0.0, 0.0, 1.0]]);
        let got = rotation_part(&r.mul_mat(&s)).unwrap();
        assert!(got.frobenius_distance(&r) < 1e-12, "{got:?}");
        assert!(rotation_part(&Mat3::ZERO).is_none());
        let mirror = Mat3([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(rotation_part(&mirror).is_none());
    }

    #[test]
    fn the_gyroscope_follows_the_accelerometer_rotation() {
        let r = Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), 0.29);
        let cal = Calibration {
            k_a: r.to_matrix().scale(1.01),
            gyro_bias_rad_s: Vec3::new(0.01, 0.0, 0.0),
            k_omega: Mat3::IDENTITY,
            acc_offset_m_s2: None,
        };
        let raw = ImuSeries {
            sample_rate_hz: 100.0,
            acc_m_s2: alloc::vec![Vec3::Z],
            gyr_rad_s: alloc::vec![Vec3::new(1.01, 2.0, 3.0)],
        };
        let out = inertial_series(&raw, &cal);
        let want = r.rotate(Vec3::new(1.0, 2.0, 3.0));
        assert!((out.gyr_rad_s[0] - want).norm() < 1e-12);
        // The accelerometer: rotation, then the rest-length error split
        // into offset and scale (K_A's scale 1.01 is ε = 1/1.01 − 1).
        let (f, eps) = (offset_share(), 1.0 / 1.01 - 1.0);
        let want_a = (r.rotate(Vec3::Z) - Vec3::Z * (f * eps * STANDARD_GRAVITY_M_S2))
            * (1.0 / (1.0 + (1.0 - f) * eps));
        assert!((out.acc_m_s2[0] - want_a).norm() < 1e-12);
    }

    #[test]
    fn the_f32_maps_are_the_calibration_and_the_inertial_series() {
        let cal = tilted_calibration();
        let (a, w) = (Vec3::new(1.5, -2.0, 9.5), Vec3::new(3.0, -1.25, 0.5));
        let raw = ImuSeries {
            sample_rate_hz: 100.0,
            acc_m_s2: alloc::vec![a],
            gyr_rad_s: alloc::vec![w],
        };
        let (calibrated, inertial) = (cal.apply(&raw), inertial_series(&raw, &cal));
        let maps = CalibratedMaps::new(&cal);
        let f = |v: Vec3| v.0.map(|x| x as f32);
        let close = |got: [f32; 3], want: Vec3| {
            // f32 rounding of ≈ 10 m/s² and ≈ 3 rad/s values.
            (0..3).all(|i| (f64::from(got[i]) - want.0[i]).abs() < 1e-5)
        };
        assert!(close(maps.acc_cal.apply(f(a)), calibrated.acc_m_s2[0]));
        assert!(close(maps.gyr_cal.apply(f(w)), calibrated.gyr_rad_s[0]));
        assert!(close(maps.acc_in.apply(f(a)), inertial.acc_m_s2[0]));
        assert!(close(maps.gyr_in.apply(f(w)), inertial.gyr_rad_s[0]));
    }
}
