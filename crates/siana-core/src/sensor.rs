//! The sensor-frame stage (SPEC §1–2, Phase I.1): units, axis map and
//! chirality. Turns raw device columns into the right-handed local frame L
//! (X right, Y forward, Z up) in SI units: m/s² and rad/s.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use crate::error::CoreError;
use crate::math::{Mat3, Vec3};

pub use crate::math::STANDARD_GRAVITY_M_S2;

#[cfg(feature = "alloc")]
pub mod packed;

/// Accelerometer unit of the input columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum AccUnit {
    /// milli-g (the device's unit).
    MilliG,
    /// g.
    G,
    /// m/s².
    MetersPerSecond2,
}

impl AccUnit {
    /// Multiply a value in this unit by this to get m/s².
    pub fn to_m_s2(self) -> f64 {
        match self {
            AccUnit::MilliG => STANDARD_GRAVITY_M_S2 / 1000.0,
            AccUnit::G => STANDARD_GRAVITY_M_S2,
            AccUnit::MetersPerSecond2 => 1.0,
        }
    }
}

/// Gyroscope unit of the input columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum GyroUnit {
    /// milli-degrees per second (the device's unit).
    MilliDegPerS,
    /// degrees per second.
    DegPerS,
    /// radians per second.
    RadPerS,
}

impl GyroUnit {
    /// Multiply a value in this unit by this to get rad/s.
    pub fn to_rad_s(self) -> f64 {
        match self {
            GyroUnit::MilliDegPerS => core::f64::consts::PI / 180.0 / 1000.0,
            GyroUnit::DegPerS => core::f64::consts::PI / 180.0,
            GyroUnit::RadPerS => 1.0,
        }
    }
}

/// One local axis as a signed input column: `column` 0, 1, 2 = x, y, z.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SignedAxis {
    pub column: u8,
    pub negate: bool,
}

impl SignedAxis {
    /// Input column `column` (0, 1, 2 = x, y, z) as it is.
    pub const fn plus(column: u8) -> Self {
        SignedAxis {
            column,
            negate: false,
        }
    }
    /// Input column `column`, negated.
    pub const fn minus(column: u8) -> Self {
        SignedAxis {
            column,
            negate: true,
        }
    }
}

/// Which signed input column gives each local axis X, Y, Z; the same map is
/// applied to both sensors. `x,y,-z` is the chirality change of SPEC eq. 8.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AxisMap(pub [SignedAxis; 3]);

impl AxisMap {
    pub const IDENTITY: AxisMap = AxisMap([
        SignedAxis::plus(0),
        SignedAxis::plus(1),
        SignedAxis::plus(2),
    ]);

    /// The signed permutation matrix M with `local = M · input`.
    pub fn matrix(&self) -> Mat3 {
        let mut m = Mat3::ZERO;
        for (row, axis) in self.0.iter().enumerate() {
            m.0[row][axis.column as usize] = if axis.negate { -1.0 } else { 1.0 };
        }
        m
    }

    /// +1 for a proper rotation, −1 for a change of handedness.
    pub fn determinant(&self) -> f64 {
        self.matrix().determinant()
    }

    /// Checks that each input column is used exactly once.
    pub fn validate(&self) -> Result<(), CoreError> {
        let mut seen = [false; 3];
        for axis in &self.0 {
            let c = axis.column as usize;
            if c > 2 || seen[c] {
                return Err(CoreError::setting(
                    "axes",
                    "each of the input columns x, y, z must appear exactly once",
                ));
            }
            seen[c] = true;
        }
        Ok(())
    }

    /// Maps one input triple to the local frame.
    pub fn apply(&self, v: [f64; 3]) -> Vec3 {
        let pick = |a: SignedAxis| {
            let x = v[a.column as usize];
            if a.negate {
                -x
            } else {
                x
            }
        };
        Vec3([pick(self.0[0]), pick(self.0[1]), pick(self.0[2])])
    }

    /// [`apply`](Self::apply) with the map read once, for a whole series:
    /// each local axis's column (at most 2: a validated map's are; a
    /// larger one is read as 2 here, where `apply` would panic) and its
    /// sign flipped by the sign bit, which is what `-x` does, so the same
    /// bits (NaN included), without a branch or a bounds check a component
    /// (issue 21: the input's conversion to the local frame).
    pub fn applier(&self) -> impl Fn([f64; 3]) -> Vec3 + Copy {
        let columns = self.0.map(|a| usize::from(a.column).min(2));
        let signs = self.0.map(|a| u64::from(a.negate) << 63);
        move |v: [f64; 3]| {
            Vec3(core::array::from_fn(|i| {
                f64::from_bits(v[columns[i]].to_bits() ^ signs[i])
            }))
        }
    }

    #[cfg(feature = "alloc")]
    /// `rows` mapped by [`applier`](Self::applier) and scaled by `k`
    /// (`apply(v) * k`), each row in its own place (a mapped `Vec`'s
    /// `into_iter` collects into its allocation). A map that keeps every
    /// column in place (the device's, which negates z, and the identity)
    /// only flips sign bits: its rows are read with no indexed pick or
    /// bounds check (issue 21: 32 instructions a row, callgrind, most of
    /// them the pick's), the same operations, so the same bits.
    pub(crate) fn apply_owned(&self, rows: Vec<[f64; 3]>, k: f64) -> Vec<Vec3> {
        if self.0.iter().enumerate().all(|(i, a)| usize::from(a.column) == i) {
            let [s0, s1, s2] = self.0.map(|a| u64::from(a.negate) << 63);
            let flip = |x: f64, s: u64| f64::from_bits(x.to_bits() ^ s);
            rows.into_iter()
                .map(|v| Vec3([flip(v[0], s0) * k, flip(v[1], s1) * k, flip(v[2], s2) * k]))
                .collect()
        } else {
            let apply = self.applier();
            rows.into_iter().map(|v| apply(v) * k).collect()
        }
    }

    /// The map that undoes this one (`inverse().apply(apply(v)) == v`).
    pub fn inverse(&self) -> AxisMap {
        let mut out = AxisMap::IDENTITY;
        for (row, axis) in self.0.iter().enumerate() {
            out.0[axis.column as usize] = SignedAxis {
                column: row as u8,
                negate: axis.negate,
            };
        }
        out
    }
}

/// How raw input columns become the local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SensorFrameSettings {
    pub sample_rate_hz: f64,
    pub acc_unit: AccUnit,
    pub gyro_unit: GyroUnit,
    pub axes: AxisMap,
    /// The input frame is left-handed: confirms an axis map with determinant −1.
    pub left_handed: bool,
}

impl SensorFrameSettings {
    /// The device itself (SPEC §1): mG, mdeg/s, 400 Hz, left-handed IMU
    /// frame made right-handed by negating Z (eq. 8).
    pub const SIANA: SensorFrameSettings = SensorFrameSettings {
        sample_rate_hz: 400.0,
        acc_unit: AccUnit::MilliG,
        gyro_unit: GyroUnit::MilliDegPerS,
        axes: AxisMap([
            SignedAxis::plus(0),
            SignedAxis::plus(1),
            SignedAxis::minus(2),
        ]),
        left_handed: true,
    };
    /// PyShoe VICON recordings: m/s², rad/s, 200 Hz, X fwd, Y right, Z down;
    /// `X_L = Y, Y_L = X, Z_L = −Z`.
    pub const PYSHOE: SensorFrameSettings = SensorFrameSettings {
        sample_rate_hz: 200.0,
        acc_unit: AccUnit::MetersPerSecond2,
        gyro_unit: GyroUnit::RadPerS,
        axes: AxisMap([
            SignedAxis::plus(1),
            SignedAxis::plus(0),
            SignedAxis::minus(2),
        ]),
        left_handed: false,
    };
    /// gaitmap foot sensor frame: m/s², deg/s, 204.8 Hz, X toe, Y left,
    /// Z up; `X_L = −Y, Y_L = X, Z_L = Z`.
    pub const GAITMAP: SensorFrameSettings = SensorFrameSettings {
        sample_rate_hz: 204.8,
        acc_unit: AccUnit::MetersPerSecond2,
        gyro_unit: GyroUnit::DegPerS,
        axes: AxisMap([
            SignedAxis::minus(1),
            SignedAxis::plus(0),
            SignedAxis::plus(2),
        ]),
        left_handed: false,
    };

    /// Validates rate, axis map and handedness.
    pub fn validate(&self) -> Result<(), CoreError> {
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return Err(CoreError::setting_with(
                "rate",
                "sample rate must be a positive number of Hz, got {}",
                &[self.sample_rate_hz],
            ));
        }
        self.axes.validate()?;
        let det = self.axes.determinant();
        if det < 0.0 && !self.left_handed {
            return Err(CoreError::setting(
                "axes",
                "this axis map has determinant -1: it mirrors the frame (a change of handedness, \
                 like SPEC eq. 8's chirality change). That is only right when the input frame is \
                 left-handed; confirm it with --left-handed, or use a proper rotation",
            ));
        }
        if det > 0.0 && self.left_handed {
            return Err(CoreError::setting(
                "left-handed",
                "the input frame is declared left-handed, but the axis map has determinant +1 and \
                 would leave it left-handed; negate one axis (e.g. x,y,-z) to make it right-handed",
            ));
        }
        Ok(())
    }

    #[cfg(feature = "alloc")]
    /// The settings checked for `n_acc` and `n_gyr` raw rows, and the unit
    /// scales to SI (accelerometer, gyroscope).
    fn scales_for(&self, n_acc: usize, n_gyr: usize) -> Result<(f64, f64), CoreError> {
        self.validate()?;
        if n_acc != n_gyr {
            return Err(CoreError::input(
                "accelerometer and gyroscope lengths differ",
            ));
        }
        Ok((self.acc_unit.to_m_s2(), self.gyro_unit.to_rad_s()))
    }

    #[cfg(feature = "alloc")]
    /// Converts raw rows (input units, input axes) to the local frame in SI.
    pub fn to_local(
        &self,
        acc_raw: &[[f64; 3]],
        gyr_raw: &[[f64; 3]],
    ) -> Result<ImuSeries, CoreError> {
        let (ka, kg) = self.scales_for(acc_raw.len(), gyr_raw.len())?;
        // The map is validated (`scales_for`): its applier is `apply`.
        let apply = self.axes.applier();
        Ok(ImuSeries {
            sample_rate_hz: self.sample_rate_hz,
            acc_m_s2: acc_raw.iter().map(|&v| apply(v) * ka).collect(),
            gyr_rad_s: gyr_raw.iter().map(|&v| apply(v) * kg).collect(),
        })
    }

    #[cfg(feature = "alloc")]
    /// [`to_local`](Self::to_local) of rows handed over: each converted in
    /// its own place (`[f64; 3]` and [`Vec3`] share a layout, and a mapped
    /// `Vec`'s `into_iter` collects into its allocation), so the raw and
    /// the local series are not held together (issue 21: 48 B a sample);
    /// the same values.
    pub fn to_local_owned(
        &self,
        acc_raw: Vec<[f64; 3]>,
        gyr_raw: Vec<[f64; 3]>,
    ) -> Result<ImuSeries, CoreError> {
        let (ka, kg) = self.scales_for(acc_raw.len(), gyr_raw.len())?;
        Ok(ImuSeries {
            sample_rate_hz: self.sample_rate_hz,
            acc_m_s2: self.axes.apply_owned(acc_raw, ka),
            gyr_rad_s: self.axes.apply_owned(gyr_raw, kg),
        })
    }

    #[cfg(feature = "alloc")]
    /// The inverse of [`to_local`](Self::to_local): local SI rows back to raw
    /// input units and axes (used by the simulator to write any preset).
    pub fn from_local(&self, series: &ImuSeries) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
        let inv = self.axes.inverse();
        let ka = 1.0 / self.acc_unit.to_m_s2();
        let kg = 1.0 / self.gyro_unit.to_rad_s();
        let acc = series
            .acc_m_s2
            .iter()
            .map(|v| (inv.apply(v.0) * ka).0)
            .collect();
        let gyr = series
            .gyr_rad_s
            .iter()
            .map(|v| (inv.apply(v.0) * kg).0)
            .collect();
        (acc, gyr)
    }
}

/// The size of one sensor count, in the frame's input units
/// ([`SensorFrameSettings::acc_unit`], [`SensorFrameSettings::gyro_unit`]):
/// `push_i16` pushes `count as f32 * lsb` (one `f32` multiplication, so
/// a host fed those products as `f32` runs on the same numbers).
///
/// An LSM6DS-class part at ±16 g and ±2000 °/s reads 0.488 mG and
/// 70 mdeg/s per count ([`I16Lsb::LSM6DS_16G_2000DPS`]); the device's own
/// mG and mdeg/s would not fit an `i16` at gait rates (2000 °/s is
/// 2,000,000 mdeg/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct I16Lsb {
    /// Accelerometer input units per count.
    pub acc: f32,
    /// Gyroscope input units per count.
    pub gyr: f32,
}

impl I16Lsb {
    /// One count is one input unit (the default).
    pub const UNIT: I16Lsb = I16Lsb { acc: 1.0, gyr: 1.0 };
    /// ±16 g, 0.488 mG/LSB; ±2000 °/s, 70 mdeg/s/LSB, for a frame in mG
    /// and mdeg/s ([`SensorFrameSettings::SIANA`]).
    pub const LSM6DS_16G_2000DPS: I16Lsb = I16Lsb {
        acc: 0.488,
        gyr: 70.0,
    };
}

impl Default for I16Lsb {
    fn default() -> Self {
        I16Lsb::UNIT
    }
}

#[cfg(feature = "alloc")]
/// Six synchronous signals in the local frame L, SI units.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImuSeries {
    pub sample_rate_hz: f64,
    /// Specific force, m/s² (reads +1 g up at rest).
    pub acc_m_s2: Vec<Vec3>,
    /// Angular rate, rad/s.
    pub gyr_rad_s: Vec<Vec3>,
}

#[cfg(feature = "alloc")]
impl ImuSeries {
    /// The samples `range` as a recording of their own.
    pub fn samples(&self, range: core::ops::Range<usize>) -> ImuSeries {
        ImuSeries {
            sample_rate_hz: self.sample_rate_hz,
            acc_m_s2: self.acc_m_s2[range.clone()].to_vec(),
            gyr_rad_s: self.gyr_rad_s[range].to_vec(),
        }
    }
    pub fn len(&self) -> usize {
        self.acc_m_s2.len()
    }
    pub fn is_empty(&self) -> bool {
        self.acc_m_s2.is_empty()
    }
    pub fn dt_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }
    pub fn duration_s(&self) -> f64 {
        self.len() as f64 / self.sample_rate_hz
    }
    #[cfg(feature = "alloc")]
    /// One component (0 = X, 1 = Y, 2 = Z) of the accelerometer as a series.
    pub fn acc_axis(&self, axis: usize) -> Vec<f64> {
        self.acc_m_s2.iter().map(|v| v.0[axis]).collect()
    }
    #[cfg(feature = "alloc")]
    /// One component of the gyroscope as a series.
    pub fn gyr_axis(&self, axis: usize) -> Vec<f64> {
        self.gyr_rad_s.iter().map(|v| v.0[axis]).collect()
    }
    /// Mirrors the recording through the sagittal (Y–Z) plane: a left foot's
    /// signals become those of a right foot moving the same way. The
    /// specific force is a vector (`x → −x`); the angular rate a
    /// pseudovector, which a mirror also negates (`ω → −M ω`: `y, z → −y, −z`).
    /// Its own inverse.
    pub fn mirror_sagittal(&mut self) {
        for a in &mut self.acc_m_s2 {
            a.0[0] = -a.0[0];
        }
        for w in &mut self.gyr_rad_s {
            w.0[1] = -w.0[1];
            w.0[2] = -w.0[2];
        }
    }

    /// Both sensors expressed in another frame: `v → r · v` (`r` a proper
    /// rotation, e.g. the one `--axes auto` finds).
    pub fn rotate(&mut self, r: &Mat3) {
        for v in self.acc_m_s2.iter_mut().chain(self.gyr_rad_s.iter_mut()) {
            *v = r.mul_vec(*v);
        }
    }

    /// Checks every sample is finite and the rate is valid.
    pub fn validate(&self) -> Result<(), CoreError> {
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return Err(CoreError::setting("rate", "sample rate must be positive"));
        }
        if self.acc_m_s2.len() != self.gyr_rad_s.len() {
            return Err(CoreError::input(
                "accelerometer and gyroscope lengths differ",
            ));
        }
        // The sum of every value is finite unless one is NaN or ±∞ (which
        // the sum carries to its end) or the sum overflows: one sum, without
        // a branch or a product per value, says whether any sample may not
        // be finite (this runs over every sample at each stage's entry;
        // issue 21: 3 additions a triple instead of 3 products and 3
        // additions); only then is the first one searched for, which finds
        // none after a mere overflow.
        let all_finite = |v: &[Vec3]| {
            v.iter()
                .fold(0.0, |s: f64, v| s + v.0[0] + v.0[1] + v.0[2])
                .is_finite()
        };
        if all_finite(&self.acc_m_s2) && all_finite(&self.gyr_rad_s) {
            return Ok(());
        }
        let bad = self
            .acc_m_s2
            .iter()
            .chain(self.gyr_rad_s.iter())
            .position(|v| !v.0.iter().all(|x| x.is_finite()));
        if let Some(i) = bad {
            return Err(CoreError::input_with(
                "sample {} is not finite (NaN or infinity)",
                &[(i % self.len().max(1)) as f64],
            ));
        }
        Ok(())
    }
}

#[cfg(feature = "alloc")]
/// A recording read sample by sample: a stored [`ImuSeries`], or one made
/// on the fly from another by a per-sample map (the pipeline's calibrated
/// and inertial series of the raw one: issue 21, no whole-recording copy
/// for a stage that only reads). Every sample of a map reads the same
/// value as the stored series the map would have made.
pub trait ImuSamples {
    fn sample_rate_hz(&self) -> f64;
    fn len(&self) -> usize;
    /// Specific force of sample `k`, m/s² (`k < len()`).
    fn acc_at(&self, k: usize) -> Vec3;
    /// Angular rate of sample `k`, rad/s (`k < len()`).
    fn gyr_at(&self, k: usize) -> Vec3;

    /// Component `axis` (0 = X, 1 = Y, 2 = Z) of [`ImuSamples::acc_at`]
    /// (a map may make it alone, with the same value).
    fn acc_axis_at(&self, k: usize, axis: usize) -> f64 {
        self.acc_at(k).0[axis]
    }
    /// Component `axis` of [`ImuSamples::gyr_at`].
    fn gyr_axis_at(&self, k: usize, axis: usize) -> f64 {
        self.gyr_at(k).0[axis]
    }

    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    fn dt_s(&self) -> f64 {
        1.0 / self.sample_rate_hz()
    }
    /// One component (0 = X, 1 = Y, 2 = Z) of the accelerometer as a series.
    fn acc_axis_of(&self, axis: usize) -> Vec<f64> {
        (0..self.len()).map(|k| self.acc_axis_at(k, axis)).collect()
    }
    /// One component of the gyroscope as a series.
    fn gyr_axis_of(&self, axis: usize) -> Vec<f64> {
        (0..self.len()).map(|k| self.gyr_axis_at(k, axis)).collect()
    }
    /// [`ImuSeries::validate`] of the samples as read: the same checks and
    /// messages.
    fn validate_samples(&self) -> Result<(), CoreError> {
        validate_each(self)
    }
    /// The largest magnitude of any accelerometer and of any gyroscope
    /// component ([`peak_component`] of each sensor: NaN where one is not
    /// finite), when the store has them at hand for both sensors of the
    /// same length; `None` (the default) when it does not, and a reader
    /// checks each sample instead.
    fn component_peaks(&self) -> Option<(f64, f64)> {
        None
    }
}

#[cfg(feature = "alloc")]
/// [`ImuSamples::validate_samples`] sample by sample, as read.
pub fn validate_each<S: ImuSamples + ?Sized>(series: &S) -> Result<(), CoreError> {
    let fs = series.sample_rate_hz();
    if !(fs.is_finite() && fs > 0.0) {
        return Err(CoreError::setting("rate", "sample rate must be positive"));
    }
    let finite = |v: Vec3| v.0.iter().all(|x| x.is_finite());
    let n = series.len();
    let bad = (0..n)
        .position(|k| !finite(series.acc_at(k)))
        .or_else(|| (0..n).position(|k| !finite(series.gyr_at(k))));
    match bad {
        Some(i) => Err(CoreError::input_with(
            "sample {} is not finite (NaN or infinity)",
            &[i as f64],
        )),
        None => Ok(()),
    }
}

#[cfg(feature = "alloc")]
/// The largest magnitude of any component of `v`, or NaN if one is not
/// finite (NaN or ±∞: `x · 0` is ±0 only for a finite x).
///
/// Read on the magnitudes' bits (the sign bit cleared): for numbers that
/// are not NaN their order as integers is their order as magnitudes, and
/// ±∞ and NaN are exactly the bits from `0x7ff0…0` up, so one integer
/// maximum gives both the peak (the same value `max` of the magnitudes
/// gives) and whether any component is not finite (issue 21: a third of
/// the instructions of the float maximum and the `x · 0` sum it replaces).
///
/// That integer maximum has no instruction of its own on x86-64's SSE2
/// (its 64-bit compare is emulated, 15 instructions a pair), so the
/// magnitudes' float maximum is taken first, two vectors at a time side by
/// side, with their sum beside it: a sum of magnitudes is finite only when
/// every one is (NaN and ±∞ carry to its end), and then the float maximum
/// is the same value as the integer one (the same order); otherwise (a
/// non-finite component, or a sum past `f64::MAX`) the integer maximum
/// decides. Issue 21: 55 → 21 instructions a sample of the calibrated
/// series' check, callgrind on the simulated 10-minute run.
pub fn peak_component(v: &[Vec3]) -> f64 {
    let pairs = v.chunks_exact(2);
    let rest = pairs.remainder();
    let (mut top, mut sum) = ([0.0f64; 6], [0.0f64; 6]);
    for p in pairs {
        let x = [p[0].0, p[1].0];
        for (i, c) in x.iter().flatten().enumerate() {
            let a = libm::fabs(*c);
            top[i] = if top[i] > a { top[i] } else { a };
            sum[i] += a;
        }
    }
    for c in rest.iter().flat_map(|v| v.0) {
        let a = libm::fabs(c);
        top[0] = if top[0] > a { top[0] } else { a };
        sum[0] += a;
    }
    if sum.iter().all(|s| s.is_finite()) {
        return top.iter().fold(0.0, |m: f64, &t| if m > t { m } else { t });
    }
    peak_on_bits(v)
}

#[cfg(feature = "alloc")]
/// [`peak_component`] as one integer maximum of the magnitudes' bits.
fn peak_on_bits(v: &[Vec3]) -> f64 {
    const MAGNITUDE: u64 = !(1 << 63);
    const NOT_FINITE: u64 = 0x7ff0_0000_0000_0000;
    let top = v.iter().fold(0u64, |m, v| {
        let [x, y, w] = v.0.map(|c| c.to_bits() & MAGNITUDE);
        m.max(x).max(y).max(w)
    });
    if top < NOT_FINITE {
        f64::from_bits(top)
    } else {
        f64::NAN
    }
}

#[cfg(feature = "alloc")]
impl ImuSamples for ImuSeries {
    fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }
    fn len(&self) -> usize {
        self.acc_m_s2.len()
    }
    #[inline]
    fn acc_at(&self, k: usize) -> Vec3 {
        self.acc_m_s2[k]
    }
    #[inline]
    fn gyr_at(&self, k: usize) -> Vec3 {
        self.gyr_rad_s[k]
    }
    fn acc_axis_of(&self, axis: usize) -> Vec<f64> {
        self.acc_axis(axis)
    }
    fn gyr_axis_of(&self, axis: usize) -> Vec<f64> {
        self.gyr_axis(axis)
    }
    fn validate_samples(&self) -> Result<(), CoreError> {
        self.validate()
    }
    fn component_peaks(&self) -> Option<(f64, f64)> {
        (self.acc_m_s2.len() == self.gyr_rad_s.len())
            .then(|| (peak_component(&self.acc_m_s2), peak_component(&self.gyr_rad_s)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(feature = "alloc")]
    /// The series applier, and the whole-series `apply_owned` with a
    /// scale, give `apply`'s bits for every valid axis map (all 48 signed
    /// permutations) on values of every kind: ±0, ±∞, NaN of either sign,
    /// subnormals and seeded random ones.
    #[test]
    fn the_applier_is_apply_bit_for_bit() {
        let mut next = crate::xorshift64(0x00a1_1e55_0021_0017);
        let mut values = alloc::vec![
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::MIN_POSITIVE / 4.0,
            -1.5,
            1e300
        ];
        values.extend((0..60).map(|_| f64::from_bits(next())));
        let perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
        for p in perms {
            for signs in 0..8u8 {
                let map = AxisMap(core::array::from_fn(|i| SignedAxis {
                    column: p[i],
                    negate: signs & (1 << i) != 0,
                }));
                map.validate().unwrap();
                let apply = map.applier();
                for w in values.chunks(3).filter(|w| w.len() == 3) {
                    let v = [w[0], w[1], w[2]];
                    let (want, got) = (map.apply(v), apply(v));
                    for i in 0..3 {
                        assert_eq!(got.0[i].to_bits(), want.0[i].to_bits(), "{map:?} {v:?}");
                    }
                }
                // The whole-series form, scaled, by either of its loops.
                let rows: Vec<[f64; 3]> = values
                    .chunks(3)
                    .filter(|w| w.len() == 3)
                    .map(|w| [w[0], w[1], w[2]])
                    .collect();
                for k in [1.0, 0.009_806_65, -3.5e-310, f64::NAN] {
                    let got = map.apply_owned(rows.clone(), k);
                    assert_eq!(got.len(), rows.len());
                    for (g, &v) in got.iter().zip(&rows) {
                        let want = map.apply(v) * k;
                        for i in 0..3 {
                            assert_eq!(g.0[i].to_bits(), want.0[i].to_bits(), "{map:?} {v:?} {k}");
                        }
                    }
                }
            }
        }
    }

    #[cfg(feature = "alloc")]
    /// `peak_component` on the magnitudes' bits is the float maximum with
    /// the `x · 0` test for a non-finite component it replaced, bit for
    /// bit: empty, zeros of both signs, one non-finite component anywhere,
    /// and seeded random vectors of every exponent.
    #[test]
    fn the_peak_on_bits_is_the_float_peak() {
        fn float_peak(v: &[Vec3]) -> f64 {
            let (peak, zero) = v.iter().fold((0.0f64, 0.0f64), |(m, z), v| {
                let [x, y, w] = v.0;
                (
                    m.max(libm::fabs(x)).max(libm::fabs(y)).max(libm::fabs(w)),
                    z + x * 0.0 + y * 0.0 + w * 0.0,
                )
            });
            if zero == 0.0 {
                peak
            } else {
                f64::NAN
            }
        }
        let mut next = crate::xorshift64(0x0beb_0017_0021_5eed);
        let same = |v: &[Vec3]| {
            let (a, b) = (peak_component(v), float_peak(v));
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "{a} {b} {v:?}");
        };
        same(&[]);
        same(&[Vec3::new(-0.0, 0.0, -0.0)]);
        for bad in [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for at in 0..3 {
                let mut v = alloc::vec![Vec3::new(1.0, -2.0, 3.0); 5];
                v[2].0[at] = bad;
                same(&v);
            }
        }
        for _ in 0..200 {
            // Random bits: every exponent, now and then a non-finite one.
            let v: Vec<Vec3> = (0..7)
                .map(|_| Vec3::new(f64::from_bits(next()), f64::from_bits(next()), f64::from_bits(next())))
                .collect();
            same(&v);
            // Ordinary readings, all finite.
            let v: Vec<Vec3> = (0..50)
                .map(|_| Vec3::new((next() >> 11) as f64 * 1e-12 - 4e3, -((next() >> 40) as f64), 9.81))
                .collect();
            same(&v);
        }
    }

    #[cfg(feature = "alloc")]
    #[test]
    fn a_series_with_any_non_finite_reading_is_refused_at_that_sample() {
        let series = |acc: Vec3, gyr: Vec3, at: usize| {
            let mut s = ImuSeries {
                sample_rate_hz: 100.0,
                acc_m_s2: alloc::vec![Vec3::new(1e300, -0.0, 9.8); 10],
                gyr_rad_s: alloc::vec![Vec3::new(-1e-300, 0.0, 1e300); 10],
            };
            s.acc_m_s2[at] = acc;
            s.gyr_rad_s[at] = gyr;
            s
        };
        let ok = Vec3::new(0.0, 0.0, 9.8);
        // Huge and tiny finite readings pass, also where their sum
        // overflows (the quick sum's false alarm; the search finds none).
        assert!(series(ok, ok, 3).validate().is_ok());
        let huge = Vec3::new(f64::MAX, f64::MAX, -f64::MAX);
        assert!(series(huge, huge, 3).validate().is_ok());
        let all_huge = ImuSeries {
            sample_rate_hz: 100.0,
            acc_m_s2: alloc::vec![Vec3::new(f64::MAX, f64::MAX, f64::MAX); 4],
            gyr_rad_s: alloc::vec![Vec3::new(-f64::MAX, -f64::MAX, -f64::MAX); 4],
        };
        assert!(all_huge.validate().is_ok());
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for axis in 0..3 {
                let mut v = ok;
                v.0[axis] = bad;
                for (acc, gyr) in [(v, ok), (ok, v)] {
                    let err = series(acc, gyr, 7).validate().unwrap_err();
                    assert!(alloc::format!("{err}").contains("sample 7"), "{err}");
                }
            }
        }
    }


    #[test]
    fn presets_have_the_documented_handedness() {
        assert_eq!(SensorFrameSettings::SIANA.axes.determinant(), -1.0);
        assert_eq!(SensorFrameSettings::PYSHOE.axes.determinant(), 1.0);
        assert_eq!(SensorFrameSettings::GAITMAP.axes.determinant(), 1.0);
        for p in [
            SensorFrameSettings::SIANA,
            SensorFrameSettings::PYSHOE,
            SensorFrameSettings::GAITMAP,
        ] {
            p.validate().unwrap();
        }
    }

    #[test]
    fn mirror_map_is_refused_without_left_handed() {
        let mut s = SensorFrameSettings::SIANA;
        s.left_handed = false;
        assert!(matches!(
            s.validate(),
            Err(CoreError::InvalidSetting { name: "axes", .. })
        ));
    }

    #[test]
    fn axis_maps_round_trip() {
        let v = [1.0, -2.0, 3.5];
        for p in [
            SensorFrameSettings::SIANA,
            SensorFrameSettings::PYSHOE,
            SensorFrameSettings::GAITMAP,
        ] {
            let local = p.axes.apply(v);
            assert_eq!(p.axes.inverse().apply(local.0).0, v);
        }
    }

    #[test]
    fn pyshoe_rest_reads_plus_one_g_up() {
        // PyShoe at rest: acc_z ≈ −9.8 (Z down) → local Z_L = +9.8.
        let s = SensorFrameSettings::PYSHOE;
        let series = s
            .to_local(&[[0.0, 0.0, -9.81]], &[[0.1, 0.2, 0.3]])
            .unwrap();
        assert_eq!(series.acc_m_s2[0], Vec3::new(0.0, 0.0, 9.81));
        assert_eq!(series.gyr_rad_s[0], Vec3::new(0.2, 0.1, -0.3));
    }

    #[test]
    fn device_units_convert_to_si() {
        let s = SensorFrameSettings::SIANA;
        let series = s
            .to_local(&[[0.0, 0.0, -1000.0]], &[[180_000.0, 0.0, 0.0]])
            .unwrap();
        assert!((series.acc_m_s2[0].z() - STANDARD_GRAVITY_M_S2).abs() < 1e-12);
        assert!((series.gyr_rad_s[0].x() - core::f64::consts::PI).abs() < 1e-12);
    }
}
