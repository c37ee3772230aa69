//! The sample store the gait rules read, so each rule is written once for
//! both drivers: the batch reads `f64` slices of the whole recording, the
//! stream its `f32` ring history of the last few seconds
//! ([`Read`] over `dsp::ring::Ring`). A rule takes `&S where S:
//! Signal + ?Sized` and does its arithmetic in `S::Value` ([`Real`]), so
//! the batch's results are the `f64` ones it always had and the stream's
//! the `f32` ones the Cortex-M4F's FPU computes.

use core::ops::{Add, Div, Mul, Neg, Sub};

/// The floating-point type of a store: `f64` (batch) or `f32` (stream).
pub trait Real:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    const ZERO: Self;
    const INFINITY: Self;
    /// `x` in this type (rounded to nearest for `f32`).
    fn of(x: f64) -> Self;
    fn to_f64(self) -> f64;
    /// A sample count (`f32`: through `u32`, one VCVT on a Cortex-M4F
    /// instead of the soft `u64` conversion; counts here are far below
    /// 2³²).
    fn of_count(n: u64) -> Self;
    fn exp(self) -> Self;
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const INFINITY: Self = f64::INFINITY;
    fn of(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn of_count(n: u64) -> Self {
        n as f64
    }
    fn exp(self) -> Self {
        libm::exp(self)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const INFINITY: Self = f32::INFINITY;
    fn of(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn of_count(n: u64) -> Self {
        n as u32 as f32
    }
    fn exp(self) -> Self {
        libm::expf(self)
    }
}

/// A signal indexed by sample: `at(k)` for `k < end()`.
pub trait Signal {
    type Value: Real;
    /// One past the last sample.
    fn end(&self) -> u64;
    fn at(&self, k: u64) -> Self::Value;
}

impl<T: Real> Signal for [T] {
    type Value = T;
    fn end(&self) -> u64 {
        self.len() as u64
    }
    fn at(&self, k: u64) -> T {
        self[k as usize]
    }
}

/// A signal read by a closure over the samples before `end` (the stream's
/// history: `end` is the next sample's index; a slot it no longer holds
/// reads 0).
#[derive(Clone, Copy)]
pub struct Read<F> {
    pub end: u64,
    pub read: F,
}

impl<T: Real, F: Fn(u64) -> T> Signal for Read<F> {
    type Value = T;
    fn end(&self) -> u64 {
        self.end
    }
    // Inlined: the stream reads its history through it, sample by sample
    // (out of line at opt-level "s").
    #[inline(always)]
    fn at(&self, k: u64) -> T {
        (self.read)(k)
    }
}

/// The index of the least value of `values`, visited in descending index
/// order; on a tie `keep` if it is among the least, else the earliest.
/// The batch's folds (ascending, strict `<`, from `keep`) give the same.
pub(crate) fn least_descending<T: PartialOrd>(
    values: impl Iterator<Item = (u64, T)>,
    keep: u64,
) -> Option<u64> {
    let mut best: Option<(u64, T)> = None;
    for (i, z) in values {
        let better = match &best {
            None => true,
            Some((b, v)) => z < *v || (z == *v && (i == keep || *b != keep)),
        };
        if better {
            best = Some((i, z));
        }
    }
    best.map(|(i, _)| i)
}

/// The largest and least of a stride's forward speeds and their trapezoid
/// sum (Δt = 1 sample), in the order given: `(max, min, Σ)`, `(−∞, ∞, 0)`
/// for none. Both drivers' readout (`strides::readout`, `stream::motion`).
#[inline(always)]
pub(crate) fn forward_speeds<T: Real>(speeds: impl Iterator<Item = T>) -> (T, T, T) {
    let mut acc = ForwardSpeeds::new();
    for v in speeds {
        acc.push(v);
    }
    acc.finish()
}

/// [`forward_speeds`] one speed at a time (the stream's readout pushes
/// them from a pass over its history).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ForwardSpeeds<T: Real> {
    max: T,
    min: T,
    integral: T,
    previous: Option<T>,
}

impl<T: Real> ForwardSpeeds<T> {
    #[inline(always)]
    pub(crate) fn new() -> Self {
        ForwardSpeeds {
            max: -T::INFINITY,
            min: T::INFINITY,
            integral: T::ZERO,
            previous: None,
        }
    }
    #[inline(always)]
    pub(crate) fn push(&mut self, v: T) {
        if let Some(p) = self.previous {
            self.integral = self.integral + T::of(0.5) * (v + p);
        }
        self.previous = Some(v);
        if v > self.max {
            self.max = v;
        }
        if v < self.min {
            self.min = v;
        }
    }
    /// `(max, min, Σ)`.
    #[inline(always)]
    pub(crate) fn finish(self) -> (T, T, T) {
        (self.max, self.min, self.integral)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::events::cycle::landing::impact_onset;
    use crate::events::cycle::{bracket, left_onset, toe_off};

    /// A deterministic pseudo-random walk, small integers (exact in
    /// `f32` and `f64`), with ties.
    fn walk(seed: u64, n: usize) -> alloc::vec::Vec<f64> {
        use rand_core::{RngCore, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut v = 0.0;
        (0..n)
            .map(|_| {
                v += (rng.next_u64() % 7) as f64 - 3.0;
                v
            })
            .collect()
    }

    #[test]
    fn least_descending_is_the_batch_fold() {
        for seed in 0..200 {
            let w = walk(seed, 40);
            let keep = (seed % 40) as usize;
            // The batch's fold: ascending, strict <, from `keep`.
            let fold = (0..40).fold(keep, |b, k| if w[k] < w[b] { k } else { b });
            let desc = (0..40u64).rev().map(|k| (k, w[k as usize]));
            assert_eq!(least_descending(desc, keep as u64), Some(fold as u64), "{seed}");
        }
        assert_eq!(least_descending(core::iter::empty::<(u64, f64)>(), 3), None);
    }

    #[test]
    fn each_rule_reads_the_same_sample_from_a_slice_and_from_an_f32_store() {
        for seed in 0..100 {
            let w = walk(seed, 300);
            let burst: alloc::vec::Vec<f64> = w.iter().map(|x| x.abs()).collect();
            let w32 = Read {
                end: 300,
                read: |k: u64| w[k as usize] as f32,
            };
            let b32 = Read {
                end: 300,
                read: |k: u64| burst[k as usize] as f32,
            };
            let p = 20 + seed % 200;
            assert_eq!(bracket(&w[..], p, 60, 20), bracket(&w32, p, 60, 20), "{seed}");
            assert_eq!(
                impact_onset(&burst[..], p, p + 15, 10, 0.3, 1.0),
                impact_onset(&b32, p, p + 15, 10, 0.3, 1.0),
                "{seed}"
            );
            // The left landing's onset (its burst's top may be another
            // sample of a plateau: the mid-cycle weight is computed in
            // each store's precision, and integer data ties).
            assert_eq!(
                left_onset(&burst[..], p / 2, p + 60, 0.1, 0.5).map(|x| x.0),
                left_onset(&b32, p / 2, p + 60, 0.1, 0.5).map(|x| x.0),
                "{seed}"
            );
            let before64 = (p.saturating_sub(40)..p).rev().map(|k| (k, w[k as usize]));
            let before32 = (p.saturating_sub(40)..p).rev().map(|k| (k, w32.at(k)));
            assert_eq!(toe_off(before64, 40), toe_off(before32, 40), "{seed}");
        }
    }

    #[test]
    fn forward_speeds_are_max_min_and_the_trapezoid() {
        assert_eq!(forward_speeds([1.0, 3.0, -1.0].into_iter()), (3.0, -1.0, 3.0));
        let (max, min, sum) = forward_speeds(core::iter::empty::<f32>());
        assert!(max == f32::NEG_INFINITY && min == f32::INFINITY && sum == 0.0);
    }
}
