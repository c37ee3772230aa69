//! `sin`, `cos` and `tan` in `f64` for the angles a filter design meets
//! (normalised frequencies, |x| ≤ 2π), without libm's large-argument
//! reduction.
//!
//! Why (issue 18, the firmware's flash): `libm::sin`/`cos`/`tan` reduce any
//! argument, up to 1e308, by the Payne–Hanek method, whose tables and code
//! are 6 KB of the Cortex-M4F's flash, and the stream called them only to
//! design its filters once at start (the pre-warping `tan` of
//! [`butter4_sections`](super::butterworth::butter4_sections) and the
//! group delay of [`Butter4`](super::causal::Butter4)). Here the
//! reduction is by one multiple of π/2 held in two parts (Cody–Waite: the
//! first 33 bits of π/2, so `n·PIO2_HI` is exact for |n| < 2²⁰, and the
//! next 53), and the kernels are the Taylor series, whose truncation on
//! |r| ≤ π/4 is below 10⁻¹⁹: within 1–2 ulp of libm (the test below
//! measures it), and exact to f32 for every coefficient the stream runs on
//! (dsp/butterworth's test of 1,660 designs).

/// π/2: its first 33 bits (fdlibm's `pio2_1`) and the rest (`pio2_1t`).
const PIO2_HI: f64 = 1.570_796_326_734_125_6;
const PIO2_LO: f64 = 6.077_100_506_506_192e-11;

/// sin r and cos r for |r| ≤ π/4 + ε: Taylor to r¹⁹ and r¹⁸ (the next
/// terms, r²¹/21! and r²⁰/20!, are < 10⁻¹⁹ there), by Horner in the
/// factorials' ratios: sin r = r(1 − z/(2·3)(1 − z/(4·5)(1 − …))),
/// cos r = 1 − z/(1·2)(1 − z/(3·4)(1 − …)), z = r². Out of line and a loop
/// (not unrolled: 0.3 KB of flash, not 1.4; it runs at start only).
#[inline(never)]
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let mut s = 1.0;
    let mut c = 1.0;
    let mut n = 18.0;
    while n > 0.0 {
        s = 1.0 - z / (n * (n + 1.0)) * s;
        c = 1.0 - z / ((n - 1.0) * n) * c;
        n -= 2.0;
    }
    (r * s, c)
}

/// (sin x, cos x), accurate to about 1 ulp for |x| ≤ 2π (and to a few ulp
/// up to 2²⁰·π/2, beyond which the reduction loses bits; NaN in, NaN out).
pub fn sin_cos(x: f64) -> (f64, f64) {
    let n = libm::round(x * core::f64::consts::FRAC_2_PI);
    let r = (x - n * PIO2_HI) - n * PIO2_LO;
    let (s, c) = kernel(r);
    // The quadrant: n mod 4 (n is a small integer; NaN falls to 0).
    match (n as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// tan x for |x| < π/2 (the pre-warping of a cut-off below Nyquist), as
/// sin x / cos x: within a few ulp of libm's.
pub fn tan(x: f64) -> f64 {
    let (s, c) = sin_cos(x);
    s / c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    #[test]
    fn within_an_ulp_or_two_of_libm_on_filter_angles() {
        // Every angle a design or a group delay takes: |x| ≤ 2π (sin, cos)
        // and (0, π/2) short of the pole at π/2 (tan), on a dense grid.
        let (mut worst_s, mut worst_c, mut worst_t) = (0.0f64, 0.0f64, 0.0f64);
        let n = 200_000;
        for i in 0..=n {
            let x = -2.0 * core::f64::consts::PI + 4.0 * core::f64::consts::PI * i as f64 / n as f64;
            let (s, c) = sin_cos(x);
            // Relative to the larger of the pair's magnitudes near a zero
            // crossing (an absolute error of 1 ulp of 1 there).
            worst_s = worst_s.max(ulps(s, libm::sin(x)).min((s - libm::sin(x)).abs() / f64::EPSILON));
            worst_c = worst_c.max(ulps(c, libm::cos(x)).min((c - libm::cos(x)).abs() / f64::EPSILON));
        }
        for i in 1..n {
            let x = 0.5 * core::f64::consts::PI * 0.999 * i as f64 / n as f64;
            worst_t = worst_t.max(ulps(tan(x), libm::tan(x)));
        }
        // Measured: sin and cos 0.5 ε (of the value, or of 1 near a zero
        // crossing), tan 2.0 ε; the bounds: the kernels' 1/2 ulp each and
        // their sum's and quotient's roundings.
        assert!(worst_s <= 1.0, "sin: {worst_s} ε");
        assert!(worst_c <= 1.0, "cos: {worst_c} ε");
        assert!(worst_t <= 2.5, "tan: {worst_t} ε");
        // π/2's first part has 33 significant bits (its 20 low bits zero:
        // n·PIO2_HI exact for |n| < 2²⁰), and the parts sum to π/2.
        assert_eq!(PIO2_HI.to_bits() & ((1 << 20) - 1), 0);
        assert_eq!(PIO2_HI + PIO2_LO, core::f64::consts::FRAC_PI_2);
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert!(sin_cos(f64::NAN).0.is_nan());
    }
}
