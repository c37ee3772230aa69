//! The summary of a run of strides, as one fold that both drivers share:
//! the batch folds its list of strides ([`summarize`]),
//! the stream each stride as it is returned, keeping no stride
//! (`StreamAnalyzer`). Means skip missing values.
//!
//! The one place they may differ is the coefficient of variation
//! ([`Spread`]): the batch keeps the values and takes the two-pass
//! sample SD ([`running::cv_pct`](super::running::cv_pct)), the stream
//! Welford's running form (no values kept); they agree to rounding.

use super::running::StrikeType;
use super::{StrideMetrics, Summary};

/// The type the summary's running sums are kept in: `f64`, or `f32` with
/// the `f32-summary` feature (the firmware's: a Cortex-M4F has an `f32`
/// FPU and runs `f64` in software: in `f32` the fold costs the simulated
/// run's speed build 47 instructions a sample less, 1,975 → 1,927, the
/// size build 50, 2,002 → 1,951; the chip budget of issues 17/18). The
/// values added and the summary are `f64` either way. In `f32` the
/// summary of the simulated run's 69 strides moves by 1.6e-6 relative at
/// most (its stride-length CV; `scripts/mcu_compare.py` holds the
/// firmware to the host's `f64` at 1e-4); the host never enables it (its
/// goldens are `f64`-printed).
#[cfg(not(feature = "f32-summary"))]
pub type Sum = f64;
/// See the `f64` definition above.
#[cfg(feature = "f32-summary")]
pub type Sum = f32;

/// `x` as a [`Sum`] (the identity without `f32-summary`).
#[inline(always)]
#[allow(clippy::unnecessary_cast)]
fn sum_of(x: f64) -> Sum {
    x as Sum
}

/// A [`Sum`] as `f64` (the identity without `f32-summary`).
#[inline(always)]
#[allow(clippy::useless_conversion)]
fn wide(x: Sum) -> f64 {
    f64::from(x)
}

/// A count as a [`Sum`] (exact: counts stay far below 2²⁴).
#[inline(always)]
fn count_of(n: u32) -> Sum {
    n as Sum
}

#[cfg(not(feature = "f32-summary"))]
use libm::{fabs as abs_sum, sqrt as sqrt_sum};
#[cfg(feature = "f32-summary")]
use libm::{fabsf as abs_sum, sqrtf as sqrt_sum};

/// Running sums for the coefficients of variation of three per-stride
/// values (stride time, stride length, ground contact time).
pub trait Spread: Default {
    fn add(&mut self, x: f64);
    /// Sample SD over |mean|, %; `None` under two finite values or with a
    /// zero mean.
    fn cv_pct(&self) -> Option<f64>;
}

/// Running mean and sum of squared deviations (Welford 1962): no values
/// kept, for the stream.
#[derive(Debug, Clone, Copy, Default)]
pub struct Welford {
    n: u32,
    mean: Sum,
    m2: Sum,
}

impl Spread for Welford {
    fn add(&mut self, x: f64) {
        if !x.is_finite() {
            return;
        }
        let x = sum_of(x);
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / count_of(self.n);
        self.m2 += d * (x - self.mean);
    }
    fn cv_pct(&self) -> Option<f64> {
        (self.n >= 2 && self.mean != 0.0).then(|| {
            wide(100.0 * sqrt_sum(self.m2 / count_of(self.n - 1)) / abs_sum(self.mean))
        })
    }
}

#[cfg(feature = "alloc")]
/// The values themselves, for the batch's two-pass SD.
#[derive(Debug, Clone, Default)]
pub struct Collected(alloc::vec::Vec<f64>);

#[cfg(feature = "alloc")]
impl Spread for Collected {
    fn add(&mut self, x: f64) {
        self.0.push(x);
    }
    fn cv_pct(&self) -> Option<f64> {
        super::running::cv_pct(self.0.iter().copied())
    }
}

/// How many per-stride values the summary averages ([`fields`]).
const MEANS: usize = 32;

/// The per-stride values whose means the summary holds, in the order
/// [`SummaryFold::summary`] reads them.
fn fields(m: &StrideMetrics) -> [Option<f64>; MEANS] {
    [
        m.step_time_s,
        Some(m.stride_time_s),
        m.stance_time_s,
        m.swing_time_s,
        Some(m.stride_length_m),
        Some(m.vertical_oscillation_m),
        Some(m.speed_m_s),
        Some(m.mean_speed_m_s),
        m.landing_force_n,
        m.takeoff_force_n,
        m.energy_j,
        m.power_w,
        m.cadence_steps_min,
        m.ground_contact_time_s,
        m.flight_time_s,
        m.duty_factor,
        m.foot_strike_angle_deg,
        m.pronation_excursion_deg,
        m.peak_pronation_velocity_deg_s,
        m.max_foot_clearance_m,
        m.step_time_asymmetry_pct,
        m.grade_pct,
        m.peak_vertical_force_n,
        m.peak_vertical_force_bw,
        m.com_vertical_oscillation_m,
        m.vertical_ratio_pct,
        m.vertical_stiffness_kn_m,
        m.leg_stiffness_kn_m,
        m.running_power_w,
        m.running_power_w_kg,
        m.impact_peak_g,
        m.braking_peak_g,
    ]
}

/// The summary's running sums: Σ and count of each mean (apart: a
/// `(f64, u32)` pair pads to 16 bytes, these take 12), the distance, the
/// strike types, the total turn and the spreads.
#[derive(Debug, Clone, Default)]
pub struct SummaryFold<S: Spread> {
    distance_m: Sum,
    sums: [Sum; MEANS],
    counts: [u32; MEANS],
    strikes: [usize; 3],
    turning_deg: Option<Sum>,
    /// Stride time, stride length, ground contact time.
    spread: [S; 3],
}

impl<S: Spread> SummaryFold<S> {
    /// Adds one stride (in time order).
    pub fn add(&mut self, m: &StrideMetrics) {
        self.distance_m += sum_of(m.stride_length_m);
        for ((s, n), v) in self.sums.iter_mut().zip(&mut self.counts).zip(fields(m)) {
            if let Some(v) = v {
                *s += sum_of(v);
                *n += 1;
            }
        }
        match m.strike_type {
            Some(StrikeType::Rearfoot) => self.strikes[0] += 1,
            Some(StrikeType::Midfoot) => self.strikes[1] += 1,
            Some(StrikeType::Forefoot) => self.strikes[2] += 1,
            None => {}
        }
        if let Some(t) = m.turning_angle_deg {
            self.turning_deg = Some(self.turning_deg.unwrap_or(0.0) + sum_of(t));
        }
        self.spread[0].add(m.stride_time_s);
        self.spread[1].add(m.stride_length_m);
        if let Some(t) = m.ground_contact_time_s {
            self.spread[2].add(t);
        }
    }

    /// The summary of the strides added so far, with the landing counts
    /// (C_Tr = #D_o, C_P = #D_o + #I_o: eq. 52–53) and the duration.
    pub fn summary(&self, right_landings: usize, left_landings: usize, duration_s: f64) -> Summary {
        let m: [Option<f64>; MEANS] = core::array::from_fn(|i| {
            (self.counts[i] > 0).then(|| wide(self.sums[i] / count_of(self.counts[i])))
        });
        Summary {
            stride_count: right_landings,
            step_count: right_landings + left_landings,
            distance_m: wide(self.distance_m),
            duration_s,
            mean_step_time_s: m[0],
            mean_stride_time_s: m[1],
            mean_stance_time_s: m[2],
            mean_swing_time_s: m[3],
            mean_stride_length_m: m[4],
            mean_vertical_oscillation_m: m[5],
            mean_speed_m_s: m[6],
            mean_stride_speed_m_s: m[7],
            mean_landing_force_n: m[8],
            mean_takeoff_force_n: m[9],
            mean_energy_j: m[10],
            mean_power_w: m[11],
            mean_cadence_steps_min: m[12],
            mean_ground_contact_time_s: m[13],
            mean_flight_time_s: m[14],
            mean_duty_factor: m[15],
            mean_foot_strike_angle_deg: m[16],
            rearfoot_strikes: self.strikes[0],
            midfoot_strikes: self.strikes[1],
            forefoot_strikes: self.strikes[2],
            mean_pronation_excursion_deg: m[17],
            mean_peak_pronation_velocity_deg_s: m[18],
            mean_max_foot_clearance_m: m[19],
            total_turning_angle_deg: self.turning_deg.map(wide),
            mean_step_time_asymmetry_pct: m[20],
            stride_time_cv_pct: self.spread[0].cv_pct(),
            stride_length_cv_pct: self.spread[1].cv_pct(),
            ground_contact_time_cv_pct: self.spread[2].cv_pct(),
            mean_grade_pct: m[21],
            mean_peak_vertical_force_n: m[22],
            mean_peak_vertical_force_bw: m[23],
            mean_com_vertical_oscillation_m: m[24],
            mean_vertical_ratio_pct: m[25],
            mean_vertical_stiffness_kn_m: m[26],
            mean_leg_stiffness_kn_m: m[27],
            mean_running_power_w: m[28],
            mean_running_power_w_kg: m[29],
            mean_impact_peak_g: m[30],
            mean_braking_peak_g: m[31],
        }
    }
}

/// Summary over strides (means skip missing values): the fold the stream
/// runs stride by stride ([`SummaryFold`]).
#[cfg(feature = "alloc")]
pub fn summarize(
    strides: &[StrideMetrics],
    right_landings: usize,
    left_landings: usize,
    duration_s: f64,
) -> Summary {
    let mut fold = SummaryFold::<Collected>::default();
    for s in strides {
        fold.add(s);
    }
    fold.summary(right_landings, left_landings, duration_s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{stride_metrics, MetricSettings};
    use crate::strides::integration::StrideMotion;
    use crate::strides::StrideSegment;

    /// The stream's fold (Welford) and the batch's (two-pass) give the same
    /// summary but for the last bits of the coefficients of variation.
    #[test]
    fn the_streams_fold_is_the_batchs_but_for_rounding_of_the_spread() {
        let settings = MetricSettings {
            mass_kg: Some(70.0),
            ..MetricSettings::default()
        };
        let strides: alloc::vec::Vec<StrideMetrics> = (0..25)
            .map(|i| {
                let start = 400 * i + (i * i) % 37;
                let segment = StrideSegment {
                    start,
                    end: start + 400 + (i * 7) % 23,
                    toe_off: (i % 5 != 0).then_some(start + 150 + i % 11),
                    left_contact: Some(start + 200),
                };
                let motion = StrideMotion {
                    forward_speed_m_s: 1.0 + 0.01 * i as f64,
                    max_height_m: 0.1,
                    ..StrideMotion::default()
                };
                stride_metrics(i, &segment, &motion, 1.2 + 0.013 * i as f64, 400.0, &settings)
            })
            .collect();
        let mut stream = SummaryFold::<Welford>::default();
        let mut batch = SummaryFold::<Collected>::default();
        for s in &strides {
            stream.add(s);
            batch.add(s);
        }
        let (a, b) = (stream.summary(26, 25, 30.0), batch.summary(26, 25, 30.0));
        let cv = |x: Option<f64>, y: Option<f64>| {
            let (x, y) = (x.unwrap(), y.unwrap());
            assert!((x - y).abs() <= 1e-9 * y.abs(), "{x} {y}");
        };
        cv(a.stride_time_cv_pct, b.stride_time_cv_pct);
        cv(a.stride_length_cv_pct, b.stride_length_cv_pct);
        cv(a.ground_contact_time_cv_pct, b.ground_contact_time_cv_pct);
        let strip = |mut s: Summary| {
            s.stride_time_cv_pct = None;
            s.stride_length_cv_pct = None;
            s.ground_contact_time_cv_pct = None;
            s
        };
        assert_eq!(strip(a), strip(b));
        assert_eq!(b.stride_count, 26);
        assert_eq!(b.step_count, 51);
        let mean = strides.iter().map(|s| s.stride_length_m).sum::<f64>() / 25.0;
        assert!((b.mean_stride_length_m.unwrap() - mean).abs() < 1e-12);
    }
}
