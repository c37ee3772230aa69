//! Causal filtering, one sample at a time in `f32`: the 4th-order
//! Butterworth of [`butterworth`](super::butterworth) as scipy's `sosfilt`
//! started at `sosfilt_zi` of the first sample, with its group delay, for
//! drivers that cannot run a filter backward over the whole recording.

use super::butterworth::{butter4_sections, FilterKind};
use crate::error::CoreError;
use crate::math32::V3;

/// A 4th-order Butterworth (two second-order sections, direct form II
/// transposed) run causally, with its initial state at the steady state of
/// the first input (scipy's `lfilter_zi`), so a recording that starts at
/// rest starts without a transient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butter4 {
    /// `[b0, b1, b2, a1, a2]` per section.
    sections: [[f32; 5]; 2],
    state: [[f32; 2]; 2],
    /// `None`: the cut-off is at or above Nyquist (pass-through / zero).
    pass: Option<bool>,
    started: bool,
}

/// One second-order section `[b0, b1, b2, a1, a2]` (transposed direct
/// form II, state `z`) on `u`.
#[inline(always)]
fn section_step(s: &[f32; 5], z: &mut [f32; 2], u: f32) -> f32 {
    let [b0, b1, b2, a1, a2] = *s;
    let y = b0 * u + z[0];
    z[0] = b1 * u - a1 * y + z[1];
    z[1] = b2 * u - a2 * y;
    y
}

impl Butter4 {
    pub fn new(cutoff_hz: f64, kind: FilterKind, fs: f64) -> Result<Self, CoreError> {
        if cutoff_hz >= 0.5 * fs {
            // As sections, so that `push` has no branch for it: `y = x`
            // (low-pass) or `y = 0` (high-pass) for every finite input.
            let b0 = if kind == FilterKind::LowPass { 1.0 } else { 0.0 };
            return Ok(Butter4 {
                sections: [[b0, 0.0, 0.0, 0.0, 0.0]; 2],
                state: [[0.0; 2]; 2],
                pass: Some(kind == FilterKind::LowPass),
                started: false,
            });
        }
        // The closed form: the general design's 19 KB of flash (issue 20).
        let sos = butter4_sections(cutoff_hz, kind, fs)?;
        let mut sections = [[0.0f32; 5]; 2];
        for (dst, s) in sections.iter_mut().zip(sos.iter()) {
            *dst = [s[0], s[1], s[2], s[4], s[5]].map(|x| x as f32);
        }
        Ok(Butter4 {
            sections,
            state: [[0.0; 2]; 2],
            pass: None,
            started: false,
        })
    }

    /// Forgets the input: the next push restarts at its steady state.
    pub fn reset(&mut self) {
        self.started = false;
    }

    /// The state at the steady state of a constant `x` (once a start).
    #[cold]
    #[inline(never)]
    fn start(&mut self, x: f32) {
        self.started = true;
        let mut u = x;
        for (s, z) in self.sections.iter().zip(&mut self.state) {
            let [b0, b1, b2, a1, a2] = *s;
            let y = u * (b0 + b1 + b2) / (1.0 + a1 + a2);
            z[1] = b2 * u - a2 * y;
            z[0] = b1 * u - a1 * y + z[1];
            u = y;
        }
    }

    #[inline(always)]
    pub fn push(&mut self, x: f32) -> f32 {
        if !self.started {
            self.start(x);
        }
        // The two sections written out, not a loop over them: at
        // opt-level "s" the loop stays (and its zip) on every sample.
        let [s0, s1] = &self.sections;
        let [z0, z1] = &mut self.state;
        let y = section_step(s0, z0, x);
        section_step(s1, z1, y)
    }

    /// Group delay at `f_hz`, samples (−dφ/dω of the frequency response,
    /// exactly: per polynomial Σ c_k e^(−ikω), −d arg/dω is
    /// Re(Σ k·c_k e^(−ikω) / Σ c_k e^(−ikω)); the numerators' less the
    /// denominators'): the lag the causal filter adds, which the driver
    /// subtracts from event times. Without atan2 or libm's large-argument
    /// sin/cos (6 KB of the firmware's flash, dsp/trig; issue 18).
    pub fn group_delay_samples(&self, f_hz: f64, fs: f64) -> f64 {
        if self.pass.is_some() {
            return 0.0;
        }
        let w = 2.0 * core::f64::consts::PI * f_hz / fs;
        let (s1, c1) = super::trig::sin_cos(w);
        // e^(−iω) and e^(−2iω) as (re, im).
        let e1 = (c1, -s1);
        let e2 = ((c1 - s1) * (c1 + s1), -2.0 * s1 * c1);
        // −d arg/dω of c0 + c1 e^(−iω) + c2 e^(−2iω).
        let delay = |c: [f64; 3]| -> f64 {
            let p = (c[0] + c[1] * e1.0 + c[2] * e2.0, c[1] * e1.1 + c[2] * e2.1);
            let q = (c[1] * e1.0 + 2.0 * c[2] * e2.0, c[1] * e1.1 + 2.0 * c[2] * e2.1);
            // Re(q / p) = Re(q·p̄) / |p|².
            (q.0 * p.0 + q.1 * p.1) / (p.0 * p.0 + p.1 * p.1)
        };
        self.sections
            .iter()
            .map(|s| {
                let [b0, b1, b2, a1, a2] = s.map(f64::from);
                delay([b0, b1, b2]) - delay([1.0, a1, a2])
            })
            .sum()
    }
}

/// Three channels through one [`Butter4`] design (the accelerometer's
/// axes): each channel's arithmetic exactly as `Butter4::push`'s, the
/// coefficients loaded once for the three (issue 20: three separate
/// filters each load their own ten).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butter4x3 {
    design: Butter4,
    state: [[[f32; 2]; 2]; 3],
}

impl Butter4x3 {
    pub fn new(design: Butter4) -> Self {
        Butter4x3 {
            design,
            state: [[[0.0; 2]; 2]; 3],
        }
    }

    /// Forgets the input: the next push restarts at its steady state.
    pub fn reset(&mut self) {
        self.design.started = false;
    }

    #[cold]
    #[inline(never)]
    fn start(&mut self, x: V3) {
        for (c, state) in self.state.iter_mut().enumerate() {
            let mut f = self.design;
            f.start(x[c]);
            *state = f.state;
        }
        self.design.started = true;
    }

    /// Inlined: with the `stream-gait` feature the stream's per-sample
    /// path has a second caller (the gait's replay), and out of line this
    /// cost the calibrated path ≈ 20 instructions a sample (issue 18).
    #[inline(always)]
    pub fn push(&mut self, x: V3) -> V3 {
        if !self.design.started {
            self.start(x);
        }
        // The three channels written out, not a loop over them: at
        // opt-level "s" the loop stays on every sample.
        let [s0, s1] = &self.design.sections;
        let [c0, c1, c2] = &mut self.state;
        let [z00, z01] = c0;
        let [z10, z11] = c1;
        let [z20, z21] = c2;
        [
            section_step(s1, z01, section_step(s0, z00, x[0])),
            section_step(s1, z11, section_step(s0, z10, x[1])),
            section_step(s1, z21, section_step(s0, z20, x[2])),
        ]
    }
}

/// Time constants a backward pass runs before its output is read: its
/// start-up transient (from the steady state of the first value) decays as
/// e^(−t/τ), here to e^(−8) ≈ 3·10⁻⁴ of the signal's change over the run
/// (a few rad/s → ≲ 1 mrad/s, under the stream history's 2 mrad/s quantum).
const SETTLE_TIME_CONSTANTS: f64 = 8.0;

/// The slowest time constant of the 4th-order Butterworth low-pass at
/// `cutoff_hz`, s: its slower pole pair has real part
/// −ω_c sin(π/8) (analog prototype; 10.4 ms at 40 Hz: 33 samples of
/// settling at 400 Hz).
fn slowest_time_constant_s(cutoff_hz: f64) -> f64 {
    // sin(π/8) as libm gives it (dsp/butterworth checks the constant).
    1.0 / (super::butterworth::SIN_PI_8 * 2.0 * core::f64::consts::PI * cutoff_hz)
}

/// Samples a backward pass of the low-pass at `cutoff_hz` runs before its
/// output is read (`SETTLE_TIME_CONSTANTS` of its slowest pole).
pub fn settle_samples(cutoff_hz: f64, fs: f64) -> u64 {
    libm::ceil(SETTLE_TIME_CONSTANTS * slowest_time_constant_s(cutoff_hz) * fs) as u64
}

/// The zero-phase signal at indices `top, top − 1, …, first` (descending),
/// from its causal pass: `filter`'s sections, reset, run backward over
/// `causal(j)`, the forward output held `delay` samples early (zero-phase
/// index i is causal index i − delay; one not held, `None`, reads 0).
/// Forward then backward is `sosfiltfilt`; only the start-up transients
/// differ (run the backward pass [`settle_samples`] past what is read).
pub fn backward_pass<'a>(
    filter: &Butter4,
    delay: u64,
    first: u64,
    top: u64,
    causal: impl Fn(u64) -> Option<f32> + 'a,
) -> impl Iterator<Item = (u64, f32)> + 'a {
    let mut back = *filter;
    back.reset();
    (first..=top).rev().map(move |i| {
        let x = i.checked_sub(delay).and_then(&causal).unwrap_or(0.0);
        (i, back.push(x))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn butterworth_starts_at_steady_state_and_has_unit_dc_gain() {
        let mut lp = Butter4::new(20.0, FilterKind::LowPass, 400.0).unwrap();
        for _ in 0..50 {
            assert!((lp.push(3.0) - 3.0).abs() < 1e-4);
        }
        let mut hp = Butter4::new(15.0, FilterKind::HighPass, 400.0).unwrap();
        for _ in 0..50 {
            assert!(hp.push(9.8).abs() < 1e-3);
        }
        // Three channels in one: each exactly its own Butter4.
        let design = Butter4::new(15.0, FilterKind::HighPass, 400.0).unwrap();
        let mut three = Butter4x3::new(design);
        let mut one = [design; 3];
        for round in 0..2 {
            for k in 0..300 {
                let x = [k as f32 * 0.37 - 4.0, (k as f32 * 0.11).sin() * 9.0, 9.81 + (k % 7) as f32];
                let y = three.push(x);
                for c in 0..3 {
                    assert_eq!(y[c].to_bits(), one[c].push(x[c]).to_bits(), "{round} {k} {c}");
                }
            }
            three.reset();
            one.iter_mut().for_each(Butter4::reset);
        }
        // At or above Nyquist: pass-through (low-pass) or zero (high-pass).
        let mut all = Butter4::new(250.0, FilterKind::LowPass, 400.0).unwrap();
        let mut none = Butter4::new(250.0, FilterKind::HighPass, 400.0).unwrap();
        for x in [3.0, -1.5, 1e6, 0.0, 7.25] {
            assert_eq!(all.push(x), x);
            assert_eq!(none.push(x), 0.0);
        }
        assert_eq!(all.group_delay_samples(2.0, 400.0), 0.0);
        // Analog 4th-order Butterworth: DC group delay 2.613/ω_c; at 20 Hz
        // that is 20.8 ms = 8.3 samples at 400 Hz (the bilinear warp moves
        // it by well under one sample).
        let d = lp.group_delay_samples(1.0, 400.0);
        assert!((d - 8.3).abs() < 0.3, "{d}");
    }

    #[test]
    fn group_delay_is_the_phase_slope() {
        // The closed form against −dφ/dω by a central difference of the
        // phase (libm's atan2 of the response, h = 10⁻⁴ of the frequency:
        // truncation O(h²) ≈ 10⁻⁸ of the delay), for the stream's designs
        // and rates; the delays the stream rounds to samples included.
        let phase = |f: &Butter4, hz: f64, fs: f64| -> f64 {
            let w = 2.0 * core::f64::consts::PI * hz / fs;
            let mut total = 0.0;
            for s in &f.sections {
                let [b0, b1, b2, a1, a2] = s.map(f64::from);
                let (c1, s1) = (libm::cos(w), -libm::sin(w));
                let (c2, s2) = (libm::cos(2.0 * w), -libm::sin(2.0 * w));
                let num = (b0 + b1 * c1 + b2 * c2, b1 * s1 + b2 * s2);
                let den = (1.0 + a1 * c1 + a2 * c2, a1 * s1 + a2 * s2);
                total += libm::atan2(num.1, num.0) - libm::atan2(den.1, den.0);
            }
            total
        };
        let mut n = 0;
        for fs in [100.0, 200.0, 400.0, 1000.0] {
            for (fc, kind) in [(20.0, FilterKind::LowPass), (40.0, FilterKind::LowPass), (15.0, FilterKind::HighPass)] {
                let f = Butter4::new(fc, kind, fs).unwrap();
                for at in [0.5, 2.0, 10.0, 0.4 * fs] {
                    let h = 1e-4 * at;
                    let dphi = libm::remainder(phase(&f, at + h, fs) - phase(&f, at - h, fs), 2.0 * core::f64::consts::PI);
                    let want = -dphi / (2.0 * core::f64::consts::PI * 2.0 * h / fs);
                    let got = f.group_delay_samples(at, fs);
                    assert!((got - want).abs() <= 1e-6 * want.abs().max(1.0), "{fc} Hz {kind:?} at {fs} Hz, {at} Hz: {got} vs {want}");
                    n += 1;
                }
            }
        }
        assert_eq!(n, 48);
    }

    #[test]
    fn forward_then_backward_is_sosfiltfilt_once_settled() {
        use crate::dsp::{butter, sosfiltfilt};
        let (fs, hz) = (400.0, 20.0);
        // A gait-like ω_x: a 1.2 Hz swing, a 9 Hz ripple, a step.
        let x: alloc::vec::Vec<f64> = (0..1200)
            .map(|k| {
                let t = k as f64 / fs;
                4.0 * libm::sin(2.0 * core::f64::consts::PI * 1.2 * t)
                    + 0.5 * libm::sin(2.0 * core::f64::consts::PI * 9.0 * t)
                    + if k > 600 { 1.0 } else { 0.0 }
            })
            .collect();
        let want = sosfiltfilt(&butter(4, hz, FilterKind::LowPass, fs).unwrap(), &x).unwrap();
        let mut forward = Butter4::new(hz, FilterKind::LowPass, fs).unwrap();
        let y: alloc::vec::Vec<f32> = x.iter().map(|&v| forward.push(v as f32)).collect();
        let settle = settle_samples(hz, fs);
        // τ = 1/(sin(π/8)·2π·20 Hz) = 20.8 ms; 8 τ at 400 Hz is 66.5 samples.
        assert_eq!(settle, 67);
        // Held 5 samples early (index j holds the forward output at
        // j + 5); read [300, 800] with the pass started `settle` past it:
        // the forward start-up at 0 decayed long before.
        let d = 5u64;
        let early = |j: u64| y.get((j + d) as usize).copied();
        let got: alloc::vec::Vec<(u64, f32)> = backward_pass(&forward, d, 300, 800 + settle, early)
            .skip_while(|&(i, _)| i > 800)
            .collect();
        assert_eq!(got.len(), 501);
        for (i, v) in got {
            let k = i as usize;
            // e^(−8) of a ≈ 5 rad/s change, and f32 rounding.
            assert!((f64::from(v) - want[k]).abs() < 2e-3, "{k}: {v} {}", want[k]);
        }
    }
}
