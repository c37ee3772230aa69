//! `f32` arithmetic for the per-sample path of the streaming driver
//! (no `f64`: soft-float on a Cortex-M4F): 3-vectors, quaternions with the
//! conventions of [`crate::math`] (Hamilton, scalar first,
//! `x_G = q ⊗ x_L ⊗ q*`), an affine map built once from `f64` matrices,
//! the FPU's square root, comparisons of `f32` samples against `f64`
//! settings, and rounding to fixed-point quanta.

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

/// One of the crate's two `unsafe` places (the other: the SSE2 lanes of
/// `calibration::stride_row`): one FPU instruction. rustc lets `asm!` name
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
    #[inline(always)]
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
    #[inline(always)]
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
    #[inline(always)]
    pub fn normalized(self) -> Q {
        // Written out (the sum in the same order as `iter().sum()`): at
        // opt-level "s" the iterator and `array::map` stay loops.
        let [w, x, y, z] = self.0;
        let n = sqrtf(w * w + x * x + y * y + z * z);
        // Positive and finite (NaN fails both) in two float comparisons:
        // `is_finite` is integer work on the bits (≈ 10 instructions a
        // sample on a Cortex-M4F).
        if n > 0.0 && n < f32::INFINITY {
            Q([w / n, x / n, y / n, z / n])
        } else {
            Q::IDENTITY
        }
    }
    /// The small rotation by the rotation vector `theta` (first order,
    /// normalised: exact to O(|θ|³), |θ| ≤ 0.1 rad per sample even at
    /// 40 rad/s and 400 Hz).
    #[inline(always)]
    pub fn small(theta: V3) -> Q {
        Q::small_unnormalized(theta).normalized()
    }
    /// [`small`](Self::small) before its normalisation, for a product that
    /// is normalised anyway (the product is bilinear: normalising once, after
    /// it, gives the same rotation; one square root and four divisions less
    /// per sample on the stream's attitude step).
    #[inline(always)]
    pub fn small_unnormalized(theta: V3) -> Q {
        Q([1.0, 0.5 * theta[0], 0.5 * theta[1], 0.5 * theta[2]])
    }
    /// `q ⊗ [0, v] ⊗ q*` (the rotation matrix written out).
    #[inline(always)]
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
    fn quantize_rounds_half_away_and_its_integer_form_is_the_float_one() {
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
}
