//! Lossless 4-byte storage of a recording's columns (issue 21: the batch
//! holds the input once, in 4 bytes a value where that is exact).
//!
//! A CSV number is a decimal `d = m / 10^k` with an integer mantissa `m`;
//! a correct parser returns the correctly rounded `d`, and so does the one
//! IEEE division `(m as f64) / 10^k` whenever `|m| < 2^53` and `k ≤ 22`
//! (both operands exact: Clinger 1990; `fast_csv::decimal` reads it so).
//! A column is therefore stored as `i32` mantissas and one power of ten
//! (and one unit factor `f`, applied as the reader's conversion applies
//! it: `value = ((m as f64) / 10^k) · f`, one rounded product, the same
//! arithmetic as `SensorFrameSettings::to_local`), and read back bit for
//! bit.
//!
//! Nothing here trusts that argument: every value is checked when packed
//! (its mantissa decoded must give its own bits), and a column with one
//! value that does not fit (more than nine significant digits, an exponent
//! beyond 10⁹, NaN, ±∞, a product that does not round back) is kept in
//! `f64` as it is. `-0.0` has its own mantissa (`i32::MIN`, never a
//! decimal's here: mantissas stay within ±(2³¹ − 1)). So a packed column
//! reads every value exactly as stored: a change of storage, not of
//! arithmetic.
//!
//! A larger power of ten found later in a column (`1.0, 2.0, …, 2.5`)
//! rescales the mantissas so far by `10^d` (exact in `i32` when it fits):
//! `(m · 10^d) / 10^(k+d)` is the same rational as `m / 10^k`, and both
//! divisions round it to the same `f64`.
//!
//! Not yet on the analysis path: no stage reads a [`PackedSeries`] today
//! (its one use, the default preset's raw rows kept for the fitting-preset
//! hint, cost 379 instructions a sample and was reverted). It is the store
//! the 40 B a sample of issue 21 needs once calibration, the Kalman path
//! and the events read through [`ImuSamples`] (`crates/siana-cli/tests/
//! packed.rs` checks every shared recording packs bit for bit).

use alloc::vec::Vec;

use crate::error::CoreError;
use crate::math::Vec3;
use crate::sensor::{ImuSamples, ImuSeries};

/// Largest power of ten a column's mantissas are stored over (`10^9`
/// keeps 9 decimals: the simulator writes 6, the shared recordings ≤ 9
/// significant digits).
pub const MAX_DECIMALS: usize = 9;

/// Exact powers of ten `10^0 … 10^MAX_DECIMALS` (exact as `f64`).
const POW10: [f64; MAX_DECIMALS + 1] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9];
/// The same as integers, for rescaling mantissas.
const POW10_I64: [i64; MAX_DECIMALS + 1] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
    1_000_000_000,
];

/// The mantissa that stands for `-0.0` (no decimal here has it: packed
/// mantissas stay within `±i32::MAX`).
const NEGATIVE_ZERO: i32 = i32::MIN;

/// One column of values: `i32` mantissas over one power of ten times one
/// factor, or `f64` values where a value does not fit.
#[derive(Debug, Clone, PartialEq)]
pub struct PackedColumn {
    store: Store,
}

#[derive(Debug, Clone, PartialEq)]
enum Store {
    /// `((m as f64) / pow10) · factor`, `m == NEGATIVE_ZERO` for `-0.0`.
    Decimal {
        mantissas: Vec<i32>,
        decimals: usize,
        factor: f64,
    },
    /// The values as they are.
    Float(Vec<f64>),
}

#[inline(always)]
fn decode(m: i32, pow10: f64, factor: f64) -> f64 {
    let d = if m == NEGATIVE_ZERO { -0.0 } else { m as f64 };
    (d / pow10) * factor
}

/// The mantissa of `x` over `pow10` (times `factor`), if it decodes to
/// `x` bit for bit. The guess is rounded half away from zero by adding
/// ±0.5 and truncating (a few instructions where `libm::round` is a call:
/// packing the six columns of the simulated 10-minute run's rows took
/// 475 instructions a sample with it, 373 so, callgrind); a wrong guess
/// could only fail the check that follows, never pass it.
#[inline(always)]
fn mantissa_of(x: f64, pow10: f64, factor: f64) -> Option<i32> {
    let y = x / factor * pow10;
    let half = if y < 0.0 { -0.5 } else { 0.5 };
    let guess = y + half;
    if guess.is_nan() || guess.abs() >= i32::MAX as f64 {
        return None;
    }
    let mut m = guess as i32;
    if m == 0 && x.is_sign_negative() {
        m = NEGATIVE_ZERO;
    }
    (decode(m, pow10, factor).to_bits() == x.to_bits()).then_some(m)
}

impl PackedColumn {
    /// `values` packed with the unit factor `factor` (each value is
    /// `decimal · factor` as read: 1 for values in their input unit).
    /// Lossless: see the module docs.
    pub fn pack(values: impl IntoIterator<Item = f64>, factor: f64) -> PackedColumn {
        let mut values = values.into_iter();
        let mut mantissas: Vec<i32> = Vec::with_capacity(values.size_hint().0);
        let mut decimals = 0;
        let mut rest = None;
        // A non-finite or zero factor packs nothing.
        let ok = factor.is_finite() && factor != 0.0;
        let mut pow10 = POW10[decimals];
        for x in values.by_ref() {
            if !ok {
                rest = Some(x);
                break;
            }
            if let Some(m) = mantissa_of(x, pow10, factor) {
                mantissas.push(m);
                continue;
            }
            // A finer power of ten for this value, the earlier ones rescaled.
            let finer = (decimals + 1..=MAX_DECIMALS).find_map(|k| {
                let m = mantissa_of(x, POW10[k], factor)?;
                let scale = POW10_I64[k - decimals];
                let fits = mantissas.iter().all(|&p| {
                    p == NEGATIVE_ZERO || (i64::from(p) * scale).abs() <= i64::from(i32::MAX)
                });
                fits.then_some((k, m, scale))
            });
            match finer {
                Some((k, m, scale)) => {
                    for p in mantissas.iter_mut().filter(|p| **p != NEGATIVE_ZERO) {
                        *p = (i64::from(*p) * scale) as i32;
                    }
                    decimals = k;
                    pow10 = POW10[k];
                    mantissas.push(m);
                }
                None => {
                    rest = Some(x);
                    break;
                }
            }
        }
        if rest.is_none() {
            return PackedColumn {
                store: Store::Decimal {
                    mantissas,
                    decimals,
                    factor,
                },
            };
        }
        // Kept as it is: the values so far decoded (exact), this one, the rest.
        let pow10 = POW10[decimals];
        let mut floats: Vec<f64> = Vec::with_capacity(mantissas.len() + values.size_hint().0 + 1);
        floats.extend(mantissas.iter().map(|&m| decode(m, pow10, factor)));
        drop(mantissas);
        floats.extend(rest);
        floats.extend(values);
        PackedColumn {
            store: Store::Float(floats),
        }
    }

    pub fn len(&self) -> usize {
        match &self.store {
            Store::Decimal { mantissas, .. } => mantissas.len(),
            Store::Float(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `k` (`k < len()`), bit for bit the one packed.
    #[inline]
    pub fn at(&self, k: usize) -> f64 {
        match &self.store {
            Store::Decimal {
                mantissas,
                decimals,
                factor,
            } => decode(mantissas[k], POW10[*decimals], *factor),
            Store::Float(v) => v[k],
        }
    }

    /// The largest magnitude of any value, NaN if one is not finite
    /// ([`crate::sensor::peak_component`] of the column). A decimal
    /// column's is its largest `|m|` decoded with `|factor|`: `|(m / p) · f|`
    /// is `(|m| / p) · |f|` bit for bit (IEEE rounding is symmetric in
    /// sign) and rounding is monotone, so no other value decodes larger.
    pub fn peak(&self) -> f64 {
        match &self.store {
            Store::Decimal {
                mantissas,
                decimals,
                factor,
            } => {
                let m = mantissas
                    .iter()
                    .filter(|&&m| m != NEGATIVE_ZERO)
                    .map(|&m| m.unsigned_abs())
                    .max()
                    .unwrap_or(0);
                decode(m as i32, POW10[*decimals], libm::fabs(*factor))
            }
            Store::Float(v) => {
                let (peak, zero) = v.iter().fold((0.0f64, 0.0f64), |(p, z), &x| {
                    (p.max(libm::fabs(x)), z + x * 0.0)
                });
                if zero == 0.0 {
                    peak
                } else {
                    f64::NAN
                }
            }
        }
    }

    /// Whether the column is stored in 4 bytes a value (else 8: a value
    /// did not fit).
    pub fn is_packed(&self) -> bool {
        matches!(self.store, Store::Decimal { .. })
    }

    /// Bytes a value takes in this column.
    pub fn bytes_per_value(&self) -> usize {
        match self.store {
            Store::Decimal { .. } => 4,
            Store::Float(_) => 8,
        }
    }

    /// The values, in order.
    pub fn iter(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.len()).map(|k| self.at(k))
    }
}

/// The three columns of `rows`, packed with `factor` each.
pub fn pack_rows(rows: &[[f64; 3]], factor: f64) -> [PackedColumn; 3] {
    core::array::from_fn(|c| PackedColumn::pack(rows.iter().map(|r| r[c]), factor))
}

/// Rows of three packed columns, read back.
pub fn unpack_rows(columns: &[PackedColumn; 3]) -> Vec<[f64; 3]> {
    let n = columns[0].len();
    (0..n)
        .map(|k| [columns[0].at(k), columns[1].at(k), columns[2].at(k)])
        .collect()
}

/// An [`ImuSeries`] stored in [`PackedColumn`]s (local frame, SI): the
/// same samples in 24 bytes each where they are decimals times a unit
/// factor, read through [`ImuSamples`].
#[derive(Debug, Clone, PartialEq)]
pub struct PackedSeries {
    pub sample_rate_hz: f64,
    acc: [PackedColumn; 3],
    gyr: [PackedColumn; 3],
}

impl PackedSeries {
    /// `series` packed, its accelerometer values read as decimals times
    /// `acc_factor` and its gyroscope values times `gyr_factor` (the unit
    /// factors to SI: `AccUnit::to_m_s2`, `GyroUnit::to_rad_s`); a column
    /// where that does not hold is kept in `f64`. The series is consumed
    /// sensor by sensor (at most one sensor's `f64` copy beside the packed
    /// columns while packing).
    pub fn pack(series: ImuSeries, acc_factor: f64, gyr_factor: f64) -> PackedSeries {
        let ImuSeries {
            sample_rate_hz,
            acc_m_s2,
            gyr_rad_s,
        } = series;
        let columns = |v: Vec<Vec3>, f: f64| -> [PackedColumn; 3] {
            let c = core::array::from_fn(|a| PackedColumn::pack(v.iter().map(|s| s.0[a]), f));
            drop(v);
            c
        };
        let acc = columns(acc_m_s2, acc_factor);
        let gyr = columns(gyr_rad_s, gyr_factor);
        PackedSeries {
            sample_rate_hz,
            acc,
            gyr,
        }
    }

    /// The series in `f64`, bit for bit the one packed.
    pub fn to_series(&self) -> ImuSeries {
        let vec3 = |c: &[PackedColumn; 3]| -> Vec<Vec3> {
            (0..c[0].len())
                .map(|k| Vec3([c[0].at(k), c[1].at(k), c[2].at(k)]))
                .collect()
        };
        ImuSeries {
            sample_rate_hz: self.sample_rate_hz,
            acc_m_s2: vec3(&self.acc),
            gyr_rad_s: vec3(&self.gyr),
        }
    }

    /// [`to_series`](Self::to_series), each sensor's packed columns freed
    /// once its `f64` copy is made.
    pub fn into_series(self) -> ImuSeries {
        let PackedSeries {
            sample_rate_hz,
            acc,
            gyr,
        } = self;
        let vec3 = |c: [PackedColumn; 3]| -> Vec<Vec3> {
            (0..c[0].len())
                .map(|k| Vec3([c[0].at(k), c[1].at(k), c[2].at(k)]))
                .collect()
        };
        let acc_m_s2 = vec3(acc);
        let gyr_rad_s = vec3(gyr);
        ImuSeries {
            sample_rate_hz,
            acc_m_s2,
            gyr_rad_s,
        }
    }

    /// Bytes per sample of the stored columns (24 when all six are packed,
    /// 48 when none is).
    pub fn bytes_per_sample(&self) -> usize {
        self.acc
            .iter()
            .chain(&self.gyr)
            .map(PackedColumn::bytes_per_value)
            .sum()
    }

    /// [`ImuSeries::validate`] of the samples: the same checks and messages.
    pub fn validate(&self) -> Result<(), CoreError> {
        self.validate_samples()
    }
}

impl ImuSamples for PackedSeries {
    fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }
    fn len(&self) -> usize {
        self.acc[0].len()
    }
    #[inline]
    fn acc_at(&self, k: usize) -> Vec3 {
        Vec3([self.acc[0].at(k), self.acc[1].at(k), self.acc[2].at(k)])
    }
    #[inline]
    fn gyr_at(&self, k: usize) -> Vec3 {
        Vec3([self.gyr[0].at(k), self.gyr[1].at(k), self.gyr[2].at(k)])
    }
    #[inline]
    fn acc_axis_at(&self, k: usize, axis: usize) -> f64 {
        self.acc[axis].at(k)
    }
    #[inline]
    fn gyr_axis_at(&self, k: usize, axis: usize) -> f64 {
        self.gyr[axis].at(k)
    }
    fn component_peaks(&self) -> Option<(f64, f64)> {
        let n = self.len();
        if self.acc.iter().chain(&self.gyr).any(|c| c.len() != n) {
            return None;
        }
        // NaN wins as in `peak_component` (`f64::max` would drop it).
        let peak = |c: &[PackedColumn; 3]| {
            c.iter().map(PackedColumn::peak).fold(0.0f64, |p, x| match x.is_nan() {
                true => f64::NAN,
                false => p.max(x),
            })
        };
        Some((peak(&self.acc), peak(&self.gyr)))
    }
    fn validate_samples(&self) -> Result<(), CoreError> {
        // The same message as `ImuSeries::validate`: the first sample
        // (accelerometer first) with a non-finite value.
        let fs = self.sample_rate_hz;
        if !(fs.is_finite() && fs > 0.0) {
            return Err(CoreError::setting("rate", "sample rate must be positive"));
        }
        if self.acc.iter().chain(&self.gyr).any(|c| c.len() != self.len()) {
            return Err(CoreError::input(
                "accelerometer and gyroscope lengths differ",
            ));
        }
        // A packed column holds finite values only (NaN and ±∞ do not fit).
        let bad = |c: &[PackedColumn; 3]| {
            (0..self.len()).position(|k| c.iter().any(|c| !c.is_packed() && !c.at(k).is_finite()))
        };
        match bad(&self.acc).or_else(|| bad(&self.gyr)) {
            Some(i) => Err(CoreError::input_with(
                "sample {} is not finite (NaN or infinity)",
                &[i as f64],
            )),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::format;
    use alloc::string::String;

    /// A deterministic generator (xorshift64*), no dependency.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }
    }

    /// Decimal text with `decimals` digits after the point, as a CSV holds it.
    fn decimal_text(rng: &mut Rng, int_digits: u32, decimals: usize) -> String {
        let m = rng.next() % 10u64.pow(int_digits + decimals as u32);
        let sign = if rng.next() % 2 == 0 { "-" } else { "" };
        let s = format!("{m:0width$}", width = decimals + 1);
        let (i, f) = s.split_at(s.len() - decimals);
        match decimals {
            0 => format!("{sign}{i}"),
            _ => format!("{sign}{i}.{f}"),
        }
    }

    fn bits(v: impl Iterator<Item = f64>) -> Vec<u64> {
        v.map(f64::to_bits).collect()
    }

    #[test]
    fn parsed_decimals_times_a_unit_factor_read_back_bit_for_bit_in_four_bytes() {
        let mut rng = Rng(0x5eed);
        // The unit factors of the frames (sensor.rs), and 1 (input units).
        let factors = [
            1.0,
            crate::sensor::AccUnit::MilliG.to_m_s2(),
            crate::sensor::AccUnit::G.to_m_s2(),
            crate::sensor::GyroUnit::DegPerS.to_rad_s(),
            crate::sensor::GyroUnit::MilliDegPerS.to_rad_s(),
        ];
        for decimals in 0..=6 {
            for &factor in &factors {
                // As the reader makes them: the parsed decimal (str::parse,
                // correctly rounded) times the unit factor.
                let values: Vec<f64> = (0..2000)
                    .map(|_| {
                        let t = decimal_text(&mut rng, 3, decimals);
                        t.parse::<f64>().unwrap() * factor
                    })
                    .collect();
                let c = PackedColumn::pack(values.iter().copied(), factor);
                assert!(c.is_packed(), "{decimals} decimals, factor {factor}");
                assert_eq!(c.bytes_per_value(), 4);
                assert_eq!(bits(c.iter()), bits(values.iter().copied()));
            }
        }
    }

    #[test]
    fn a_finer_decimal_later_in_a_column_rescales_the_earlier_mantissas_exactly() {
        let values = [1.0, -2.0, 3.0, -0.0, 0.0, 2.5, 0.125, -7.0, 1e-6];
        let c = PackedColumn::pack(values, 1.0);
        assert!(c.is_packed());
        assert_eq!(bits(c.iter()), bits(values.into_iter()));
        // −0.0 keeps its sign.
        assert!(c.at(3).is_sign_negative() && c.at(3) == 0.0);
        assert!(c.at(4).is_sign_positive());
    }

    #[test]
    fn a_value_that_does_not_fit_keeps_the_column_in_f64_as_it_is() {
        for odd in [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.1234567891234,   // 13 significant digits
            3_000_000_000.0,   // beyond i32
            1e-12,             // beyond 10^-9
            core::f64::consts::PI,
        ] {
            let values = [1.5, -2.25, odd, 4.0];
            let c = PackedColumn::pack(values, 1.0);
            assert!(!c.is_packed(), "{odd}");
            assert_eq!(c.bytes_per_value(), 8);
            assert_eq!(bits(c.iter()), bits(values.into_iter()), "{odd}");
        }
        // A non-finite or zero factor packs nothing, and keeps every value.
        for factor in [0.0, f64::NAN, f64::INFINITY] {
            let c = PackedColumn::pack([1.0, -0.0, 2.5], factor);
            assert!(!c.is_packed());
            assert_eq!(bits(c.iter()), bits([1.0, -0.0, 2.5].into_iter()));
        }
    }

    #[test]
    fn a_packed_series_reads_the_same_samples_and_validates_alike() {
        let mut rng = Rng(7);
        let f = crate::sensor::AccUnit::MilliG.to_m_s2();
        let g = crate::sensor::GyroUnit::MilliDegPerS.to_rad_s();
        let mut v = |k: f64| decimal_text(&mut rng, 4, 0).parse::<f64>().unwrap() * k;
        let n = 500;
        let series = ImuSeries {
            sample_rate_hz: 400.0,
            acc_m_s2: (0..n).map(|_| Vec3([v(f), v(f), v(f)])).collect(),
            gyr_rad_s: (0..n).map(|_| Vec3([v(g), v(g), v(g)])).collect(),
        };
        let packed = PackedSeries::pack(series.clone(), f, g);
        assert_eq!(packed.bytes_per_sample(), 24);
        assert_eq!(packed.len(), n);
        for k in 0..n {
            assert_eq!(bits(packed.acc_at(k).0.into_iter()), bits(series.acc_m_s2[k].0.into_iter()));
            assert_eq!(bits(packed.gyr_at(k).0.into_iter()), bits(series.gyr_rad_s[k].0.into_iter()));
        }
        assert_eq!(packed.to_series(), series);
        assert!(packed.validate().is_ok());
        assert_eq!(packed.clone().into_series(), series);
        // A non-finite sample: the same error as the f64 series'.
        let mut bad = series.clone();
        bad.gyr_rad_s[123].0[1] = f64::NAN;
        let packed = PackedSeries::pack(bad.clone(), f, g);
        assert_eq!(packed.bytes_per_sample(), 28);
        assert_eq!(
            format!("{}", packed.validate().unwrap_err()),
            format!("{}", bad.validate().unwrap_err())
        );
    }

    /// The stages' views of the raw series ([`CalibratedSamples`] for the
    /// events, [`InertialSamples`] for the stances and swings) read a packed
    /// raw series bit for bit as they read the `f64` one, check it alike,
    /// and its peaks are the `f64` series' (the calibrated view's overflow
    /// bound).
    ///
    /// [`CalibratedSamples`]: crate::calibration::CalibratedSamples
    /// [`InertialSamples`]: crate::strides::inertial::InertialSamples
    #[test]
    fn the_stage_views_read_a_packed_raw_series_bit_for_bit() {
        use crate::calibration::{CalibratedSamples, Calibration};
        use crate::math::{Mat3, Quat};
        use crate::sensor::peak_component;
        use crate::sensor_yaw::ZTurn;
        use crate::strides::inertial::{InertialMap, InertialSamples};
        let mut rng = Rng(11);
        // gaitmap's units: m/s² with 6 decimals, deg/s with 3.
        let f = 1.0;
        let g = crate::sensor::GyroUnit::DegPerS.to_rad_s();
        let mut v = |d: usize, k: f64| decimal_text(&mut rng, 2, d).parse::<f64>().unwrap() * k;
        let n = 400;
        let mut series = ImuSeries {
            sample_rate_hz: 204.8,
            acc_m_s2: (0..n).map(|_| Vec3([v(6, f), v(6, f), v(6, f)])).collect(),
            gyr_rad_s: (0..n).map(|_| Vec3([v(3, g), v(3, g), v(3, g)])).collect(),
        };
        series.acc_m_s2[5].0[2] = -0.0;
        let packed = PackedSeries::pack(series.clone(), f, g);
        assert_eq!(packed.bytes_per_sample(), 24);
        let peaks = (peak_component(&series.acc_m_s2), peak_component(&series.gyr_rad_s));
        let got = packed.component_peaks().unwrap();
        assert_eq!((got.0.to_bits(), got.1.to_bits()), (peaks.0.to_bits(), peaks.1.to_bits()));
        let r = Quat::from_axis_angle(Vec3::new(1.0, 0.3, 0.0), 0.29);
        let cal = Calibration {
            k_a: r.to_matrix().scale(1.01),
            gyro_bias_rad_s: Vec3::new(0.01, -0.02, 0.005),
            k_omega: Mat3([[1.01, 0.002, 0.0], [0.0, 0.99, 0.001], [0.0, 0.0, 1.0]]),
            acc_offset_m_s2: Some(Vec3::new(0.1, -0.05, 0.0)),
        };
        let b = |v: Vec3| v.0.map(f64::to_bits);
        for deg in [0.0, 90.0, -37.0] {
            let turn = ZTurn::by_deg(deg);
            let of_f64 = CalibratedSamples { raw: &series, calibration: &cal, turn };
            let of_packed = CalibratedSamples { raw: &packed, calibration: &cal, turn };
            for k in 0..n {
                assert_eq!(b(of_packed.acc_at(k)), b(of_f64.acc_at(k)), "{deg} {k}");
                assert_eq!(b(of_packed.gyr_at(k)), b(of_f64.gyr_at(k)), "{deg} {k}");
                for axis in 0..3 {
                    let (p, q) = (of_packed.acc_axis_at(k, axis), of_f64.acc_axis_at(k, axis));
                    assert_eq!(p.to_bits(), q.to_bits(), "{deg} {k} {axis}");
                    let (p, q) = (of_packed.gyr_axis_at(k, axis), of_f64.gyr_axis_at(k, axis));
                    assert_eq!(p.to_bits(), q.to_bits(), "{deg} {k} {axis}");
                }
            }
            assert!(of_packed.validate_samples().is_ok() && of_f64.validate_samples().is_ok());
        }
        let map = InertialMap::new(&cal);
        let prepared = [(17, Vec3::new(9.0, 0.0, 0.0)), (18, Vec3::new(9.5, 0.1, 0.0))];
        let of_f64 = InertialSamples::new(&series, &map, &prepared);
        let of_packed = InertialSamples::new(&packed, &map, &prepared);
        for k in 0..n {
            assert_eq!(b(of_packed.acc_at(k)), b(of_f64.acc_at(k)), "{k}");
            assert_eq!(b(of_packed.gyr_at(k)), b(of_f64.gyr_at(k)), "{k}");
        }
        // Through a calibration whose products overflow, the first sample
        // that does is named alike (the packed store is checked per sample).
        let huge = Calibration {
            k_a: Mat3::IDENTITY.scale(1e307),
            ..Calibration::default()
        };
        let err = |raw: &dyn Fn() -> Result<(), CoreError>| raw().err().map(|e| format!("{e}"));
        let turn = ZTurn::by_deg(0.0);
        let a = err(&|| CalibratedSamples { raw: &packed, calibration: &huge, turn }.validate_samples());
        let c = err(&|| CalibratedSamples { raw: &series, calibration: &huge, turn }.validate_samples());
        assert!(a.is_some() && a == c, "{a:?} {c:?}");
    }

    #[test]
    fn rows_round_trip() {
        let rows = [[1.0, -0.0, 2.5], [-3.0, 1e-3, 1e300]];
        let c = pack_rows(&rows, 1.0);
        assert_eq!(
            [c[0].is_packed(), c[1].is_packed(), c[2].is_packed()],
            [true, true, false]
        );
        let back = unpack_rows(&c);
        for (a, b) in back.iter().zip(&rows) {
            assert_eq!(bits(a.iter().copied()), bits(b.iter().copied()));
        }
    }
}
