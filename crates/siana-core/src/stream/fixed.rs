//! Fixed-size building blocks of the streaming driver, all `f32`: 3-vectors
//! and quaternions (the conventions of [`crate::math`]: Hamilton, scalar
//! first, `x_G = q ⊗ x_L ⊗ q*`), a causal Butterworth cascade, and a ring
//! buffer sized at compile time.

use crate::dsp::butterworth::{butter4_sections, FilterKind};
use crate::error::CoreError;
use crate::math::{Mat3, Vec3};

pub type V3 = [f32; 3];

pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn scale(a: V3, s: f32) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub fn norm(a: V3) -> f32 {
    sqrtf(dot(a, a))
}

/// √x: the FPU's `VSQRT.F32` on a hard-float Arm core (a Cortex-M4F: libm
/// has no Arm path, and its software `sqrtf` takes ≈ 100 instructions, 2.5
/// calls a sample, 9 % of the stream on the emulated core);
/// `libm::sqrtf` elsewhere. Both are correctly rounded (IEEE 754), so
/// the host and the device compute the same bits.
#[inline(always)]
pub fn sqrtf(x: f32) -> f32 {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    {
        vsqrt(x)
    }
    #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
    {
        libm::sqrtf(x)
    }
}

/// The crate's only `unsafe`: one FPU instruction. rustc lets `asm!` name
/// FPU registers only with its `vfp2` feature (double precision), which the
/// single-precision M4F target lacks; so the value goes through a core
/// register and `s0`, saved and restored around it.
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[allow(unsafe_code)]
#[inline(always)]
fn vsqrt(x: f32) -> f32 {
    let mut bits = x.to_bits();
    // SAFETY: s0 is pushed and popped, so no FPU register the compiler
    // uses changes; the only memory touched is the 4 bytes pushed below
    // the stack pointer; no condition flags change.
    unsafe {
        core::arch::asm!(
            "vpush {{s0}}",
            "vmov s0, {0}",
            "vsqrt.f32 s0, s0",
            "vmov {0}, s0",
            "vpop {{s0}}",
            inout(reg) bits,
            options(pure, nomem, preserves_flags)
        );
    }
    f32::from_bits(bits)
}

/// `x.max(c)` for a constant `c` that is not NaN, without the `fmaxf`
/// call `f32::max` is on a Cortex-M4F (no VMAXNM before Armv8): the same
/// value for every `x`, NaN included (it gives `c`).
#[inline(always)]
pub fn at_least(x: f32, c: f32) -> f32 {
    if x > c {
        x
    } else {
        c
    }
}

/// The smallest `f32` ≥ `t`: for an `f32` x, `x < f32_above(t)` exactly
/// when `f64::from(x) < t`, so `f64` settings compare per sample in `f32`.
pub fn f32_above(t: f64) -> f32 {
    let r = t as f32;
    if f64::from(r) >= t || !r.is_finite() {
        r
    } else if r == 0.0 {
        // Rounded down to zero: the smallest subnormal.
        f32::from_bits(1)
    } else if r > 0.0 {
        f32::from_bits(r.to_bits() + 1)
    } else {
        f32::from_bits(r.to_bits() - 1)
    }
}

/// A 3×3 matrix and offset in `f32`: `y = M x + o`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    pub m: [[f32; 3]; 3],
    pub o: V3,
}

impl Affine {
    /// `y = m (x − bias) · s − offset · s` built in f64 at start-up.
    pub fn new(m: &Mat3, pre_bias: Vec3, post_offset: Vec3, s: f64) -> Self {
        let shift = m.mul_vec(pre_bias);
        Affine {
            m: core::array::from_fn(|i| core::array::from_fn(|j| (m.0[i][j] * s) as f32)),
            o: core::array::from_fn(|i| (-(shift.0[i] + post_offset.0[i]) * s) as f32),
        }
    }
    pub fn apply(&self, x: V3) -> V3 {
        let m = &self.m;
        [
            m[0][0] * x[0] + m[0][1] * x[1] + m[0][2] * x[2] + self.o[0],
            m[1][0] * x[0] + m[1][1] * x[1] + m[1][2] * x[2] + self.o[1],
            m[2][0] * x[0] + m[2][1] * x[1] + m[2][2] * x[2] + self.o[2],
        ]
    }
}

/// Unit quaternion `[w, x, y, z]` in f32.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Q(pub [f32; 4]);

impl Q {
    pub const IDENTITY: Q = Q([1.0, 0.0, 0.0, 0.0]);

    /// The Hamilton product `self ⊗ o`.
    pub fn product(self, o: Q) -> Q {
        let [a1, b1, c1, d1] = self.0;
        let [a2, b2, c2, d2] = o.0;
        Q([
            a1 * a2 - b1 * b2 - c1 * c2 - d1 * d2,
            a1 * b2 + b1 * a2 + c1 * d2 - d1 * c2,
            a1 * c2 - b1 * d2 + c1 * a2 + d1 * b2,
            a1 * d2 + b1 * c2 - c1 * b2 + d1 * a2,
        ])
    }
    pub fn normalized(self) -> Q {
        let n = sqrtf(self.0.iter().map(|x| x * x).sum::<f32>());
        if n > 0.0 && n.is_finite() {
            Q(self.0.map(|x| x / n))
        } else {
            Q::IDENTITY
        }
    }
    /// The small rotation by the rotation vector `theta` (first order,
    /// normalised: exact to O(|θ|³), |θ| ≤ 0.1 rad per sample even at
    /// 40 rad/s and 400 Hz).
    pub fn small(theta: V3) -> Q {
        Q::small_unnormalized(theta).normalized()
    }
    /// [`small`](Self::small) before its normalisation, for a product that
    /// is normalised anyway (the product is bilinear: normalising once, after
    /// it, gives the same rotation; one square root and four divisions less
    /// per sample on the stream's attitude step).
    pub fn small_unnormalized(theta: V3) -> Q {
        Q([1.0, 0.5 * theta[0], 0.5 * theta[1], 0.5 * theta[2]])
    }
    /// `q ⊗ [0, v] ⊗ q*` (the rotation matrix written out).
    pub fn rotate(self, v: V3) -> V3 {
        let [w, x, y, z] = self.0;
        let u = [x, y, z];
        let t = scale(cross(u, v), 2.0);
        add(add(v, scale(t, w)), cross(u, t))
    }
    pub fn from_f64(q: crate::math::Quat) -> Q {
        Q(q.0.map(|x| x as f32))
    }
}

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

    pub fn push(&mut self, x: f32) -> f32 {
        if !self.started {
            self.start(x);
        }
        let mut u = x;
        for (s, z) in self.sections.iter().zip(&mut self.state) {
            let [b0, b1, b2, a1, a2] = *s;
            let y = b0 * u + z[0];
            z[0] = b1 * u - a1 * y + z[1];
            z[1] = b2 * u - a2 * y;
            u = y;
        }
        u
    }

    /// Group delay at `f_hz`, samples (−dφ/dω by a central difference of
    /// the phase of the frequency response): the lag the causal filter
    /// adds, which the driver subtracts from event times.
    pub fn group_delay_samples(&self, f_hz: f64, fs: f64) -> f64 {
        if self.pass.is_some() {
            return 0.0;
        }
        let phase = |f: f64| -> f64 {
            let w = 2.0 * core::f64::consts::PI * f / fs;
            let mut total = 0.0;
            for s in &self.sections {
                let c = |k: f64| (libm::cos(k * w), -libm::sin(k * w));
                let [b0, b1, b2, a1, a2] = s.map(f64::from);
                let (c1, s1) = c(1.0);
                let (c2, s2) = c(2.0);
                let num = (b0 + b1 * c1 + b2 * c2, b1 * s1 + b2 * s2);
                let den = (1.0 + a1 * c1 + a2 * c2, a1 * s1 + a2 * s2);
                total += libm::atan2(num.1, num.0) - libm::atan2(den.1, den.0);
            }
            total
        };
        let h = 0.01 * f_hz;
        let dphi = phase(f_hz + h) - phase(f_hz - h);
        // Unwrap a jump across ±π.
        let dphi = libm::remainder(dphi, 2.0 * core::f64::consts::PI);
        let dw = 2.0 * core::f64::consts::PI * 2.0 * h / fs;
        -dphi / dw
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

    pub fn push(&mut self, x: V3) -> V3 {
        if !self.design.started {
            self.start(x);
        }
        let [[b00, b01, b02, a01, a02], [b10, b11, b12, a11, a12]] = self.design.sections;
        let mut y = [0.0; 3];
        for (c, z) in self.state.iter_mut().enumerate() {
            let u = x[c];
            let v = b00 * u + z[0][0];
            z[0][0] = b01 * u - a01 * v + z[0][1];
            z[0][1] = b02 * u - a02 * v;
            let w = b10 * v + z[1][0];
            z[1][0] = b11 * v - a11 * w + z[1][1];
            z[1][1] = b12 * v - a12 * w;
            y[c] = w;
        }
        y
    }
}

/// The last `N` values pushed, addressed by their absolute sample index.
#[derive(Debug, Clone)]
pub struct Ring<T: Copy, const N: usize> {
    buf: [T; N],
    /// Index of the next value to push (= values pushed so far).
    next: u64,
    /// Its slot, `next % N`, kept to avoid a division per access.
    pos: usize,
}

impl<T: Copy, const N: usize> Ring<T, N> {
    pub fn new(fill: T) -> Self {
        Ring {
            buf: [fill; N],
            next: 0,
            pos: 0,
        }
    }
    pub fn push(&mut self, v: T) {
        if N > 0 {
            self.buf[self.pos] = v;
            self.pos = if self.pos + 1 == N { 0 } else { self.pos + 1 };
        }
        self.next += 1;
    }
    /// Absolute index of the next push.
    pub fn next_index(&self) -> u64 {
        self.next
    }
    /// Oldest absolute index still held.
    pub fn oldest(&self) -> u64 {
        self.next.saturating_sub(N as u64)
    }
    pub fn holds(&self, k: u64) -> bool {
        k < self.next && k >= self.oldest()
    }
    /// The slot of a held index: `back` = 1..=N samples before `next`.
    fn slot(&self, k: u64) -> usize {
        let back = (self.next - k) as usize;
        if self.pos >= back {
            self.pos - back
        } else {
            self.pos + N - back
        }
    }
    pub fn get(&self, k: u64) -> Option<&T> {
        self.holds(k).then(|| &self.buf[self.slot(k)])
    }
    pub fn get_mut(&mut self, k: u64) -> Option<&mut T> {
        if self.holds(k) {
            let i = self.slot(k);
            Some(&mut self.buf[i])
        } else {
            None
        }
    }
}

/// `round(x)` to the nearest integer, saturated to `[lo, hi]` (cheaper
/// than `libm::roundf` on the per-sample path).
pub fn quantize(x: f32, lo: f32, hi: f32) -> f32 {
    let r = if x >= 0.0 { x + 0.5 } else { x - 0.5 };
    // Truncation toward zero after ±0.5 rounds half away from zero.
    (r as i32 as f32).clamp(lo, hi)
}

/// [`quantize`] as an integer, clamped in integers: the same value for
/// every `x` (NaN gives 0, as `as i32` does), without the conversion back
/// to `f32` and the two float clamps (eight a sample into the history:
/// ≈ 10 instructions each on a Cortex-M4F, issue 20).
#[inline(always)]
pub fn quantize_int(x: f32, lo: i32, hi: i32) -> i32 {
    let r = if x >= 0.0 { x + 0.5 } else { x - 0.5 };
    (r as i32).clamp(lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_keeps_the_last_n_by_absolute_index() {
        let mut r: Ring<u32, 4> = Ring::new(0);
        assert_eq!(r.get(0), None);
        r.push(0);
        r.push(1);
        assert_eq!((r.get(0), r.get(1), r.get(2)), (Some(&0), Some(&1), None));
        assert_eq!(r.get(u64::MAX), None);
        assert!(!r.holds(u64::MAX - 2));
        for v in 2..10 {
            r.push(v);
        }
        assert_eq!(r.oldest(), 6);
        assert_eq!(r.get(5), None);
        assert_eq!(r.get(6), Some(&6));
        assert_eq!(r.get(9), Some(&9));
        assert_eq!(r.get(10), None);
        for k in 6..10 {
            *r.get_mut(k).unwrap() += 100;
            assert_eq!(r.get(k), Some(&(k as u32 + 100)));
        }
        assert_eq!(quantize(2.5, -9.0, 9.0), 3.0);
        assert_eq!(quantize(-2.5, -9.0, 9.0), -3.0);
        assert_eq!(quantize(-2.4, -9.0, 9.0), -2.0);
        assert_eq!(quantize(1e9, -9.0, 9.0), 9.0);
        // The integer form is the float one for every value, NaN and the
        // infinities included.
        // Every 7,919th f32 bit pattern from 0 to 1.05e6, both signs
        // (every exponent), and the special values.
        let mut bits = 0u32;
        let specials = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.5, -0.5, 32767.5, -32767.5, 65535.49];
        while bits < 0x4980_0000 {
            let x = f32::from_bits(bits);
            let extra = if bits == 0 { &specials[..] } else { &[] };
            for &v in [x, -x].iter().chain(extra) {
                for (lo, hi) in [(-32767, 32767), (0, 65535), (0, 16383)] {
                    let want = quantize(v, lo as f32, hi as f32);
                    assert_eq!(quantize_int(v, lo, hi) as f32, want, "{v}");
                }
            }
            bits += 7919;
        }
    }

    #[test]
    fn quaternion_rotation_matches_the_f64_one() {
        let q = crate::math::Quat::from_axis_angle(Vec3::new(0.3, -1.0, 0.5), 0.9);
        let v = Vec3::new(1.0, 2.0, -3.0);
        let want = q.rotate(v);
        let got = Q::from_f64(q).rotate([1.0, 2.0, -3.0]);
        for i in 0..3 {
            // f32 rounding of O(1) values: a few ulps of 4.
            assert!((got[i] as f64 - want.0[i]).abs() < 1e-5, "{got:?} {want:?}");
        }
    }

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
}
