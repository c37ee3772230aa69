//! One stride's terms of the gait's accelerometer-offset fit
//! ([`gait::accelerometer_offset_fit`](super::gait::accelerometer_offset_fit)),
//! two strides at a time.
//!
//! [`stride_row`]'s integrals: `∫ (R − I) e1 dt`, `∫ (R − I) e2 dt`,
//! `∫ R f dt` and that integral's derivative along the gyro's common scale
//! κ (the gyro read as (1 + κ) ω), by [`rotated_integrals`](super::gait_closure::rotated_integrals)' scheme
//! (its step, [`turned`](super::gait_closure::turned), and the trapezoid),
//! over the samples from mid-stance to mid-stance. The attitude perturbed
//! by the scale is R exp([κ φ]×), whose body angle follows φ' = ω − ω × φ
//! (discretely φ_{k+1} = C_kᵀ φ_k + ω_k Δt, C_k the step's rotation), so
//! ∂(R f)/∂κ = R (φ × f) = ψ × (R f) with ψ = R φ in the first
//! mid-stance's frame, and ψ sums R_k ω_k Δt (C_k leaves ω_k, its own
//! axis, unturned: the step's rate turned by the attitude at either of its
//! ends). Exact to first order for the scheme's own steps; it replaced a
//! finite difference of 10⁻³ in κ that integrated every stride twice
//! (+309 instructions a sample of the batch, issue 21) and agreed with it
//! within that step's own error (the fitted offsets within 0.007 m/s², κ
//! within 6·10⁻⁵, on the simulator and PyShoe).
//!
//! Its own loop rather than `rotated_integrals`' (issue 21; the same
//! integrals to rounding, a test in `gait`): the attitude is turned into
//! its matrix once a step, one product for `R f` and one for ψ's rate
//! instead of four rotations of a quaternion, and `∫ R dt` summed by its
//! entries (`∫ (R − I) e dt = (∫ R dt) e − T e`); the trapezoid as the
//! plain sum of the samples less half of its two ends, times Δt once at the
//! end, not a mean of every two samples; and the step's rate, read once,
//! serves ψ.
//!
//! Two strides at a time (issue 21: the fit was 434 instructions a sample
//! of the batch, callgrind, the 10-minute simulated run): the strides are
//! independent, so each step's arithmetic is done on a pair of lanes, one
//! stride in each ([`Pair`]), the operations of the one-stride step
//! ([`step`], generic in its [`Lane`]) in the same order on each lane, so
//! each lane gives the bits the stride alone gives (a test); the longer
//! stride of a pair finishes alone, and an odd one out is integrated alone.
//! The branches of the step (a zero rate leaves the attitude, a zero norm
//! normalises to the identity or the z axis) become a choice per lane of
//! the value the branch would give. The last sample's terms (the
//! trapezoid's half) are made again from the final attitude after the loop
//! rather than kept at every step.

use alloc::vec::Vec;
use core::ops::{Add, Div, Mul, Sub};

use crate::math::{Mat3, Vec3};

/// A number the step runs on: one stride's `f64`, or a [`Pair`] of them.
/// Every operation is the IEEE one of each lane (no fused or reordered
/// arithmetic), so a lane's bits are those of the `f64` step.
trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    type Mask: Copy;
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    /// `self > 0.0`, per lane.
    fn positive(self) -> Self::Mask;
    /// A norm that normalises (`n > f64::MIN_POSITIVE && n.is_finite()`,
    /// the test of `Vec3::normalized` and `Quat::normalized`), per lane.
    fn normalises(self) -> Self::Mask;
    /// `a` where `m`, else `b`, per lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// `libm::sincos` of each lane.
    fn sincos(self) -> (Self, Self);
}

impl Lane for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    #[inline(always)]
    fn positive(self) -> bool {
        self > 0.0
    }
    #[inline(always)]
    fn normalises(self) -> bool {
        self > f64::MIN_POSITIVE && self.is_finite()
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        libm::sincos(self)
    }
}

/// Two strides' values, lane by lane ([`Pair`], or the plain pair in the
/// tests): the step's [`Lane`] arithmetic and the pair made of, and read
/// back into, its two strides' `f64`s.
trait Lanes: Lane {
    /// Lane 0 `a`, lane 1 `b`.
    fn new(a: f64, b: f64) -> Self;
    /// Lane `l` (0 or 1).
    fn lane(self, l: usize) -> f64;
}

/// Two strides' values, lane by lane: SSE2's two `f64` lanes on x86-64
/// (each instruction is the IEEE operation of each lane: `addpd`,
/// `sqrtpd`, … and a compare's mask for the choices), a plain pair
/// elsewhere (`plain`, also built for the tests on x86-64 so that they run
/// it; the compiler left the plain pair's arithmetic in scalars on
/// x86-64: 455 instructions a step of two strides, against ≈ 370 of one
/// stride alone before, callgrind on the 10-minute run).
///
/// The intrinsics are `unsafe` only as functions that need a target
/// feature: SAFETY: this module is compiled only where SSE2 is enabled
/// for the whole build (`target_feature = "sse2"`, part of every x86-64
/// target's baseline), so the instructions exist on every CPU the binary
/// runs on; and they compute on registers only (no memory is read or
/// written, no pointer is involved), so no other condition applies.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[allow(unsafe_code)]
mod pair {
    use core::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub(super) struct Pair(__m128d);

    macro_rules! pair_op {
        ($tr:ident, $f:ident, $op:ident) => {
            impl core::ops::$tr for Pair {
                type Output = Pair;
                #[inline(always)]
                fn $f(self, o: Pair) -> Pair {
                    Pair(unsafe { $op(self.0, o.0) })
                }
            }
        };
    }
    pair_op!(Add, add, _mm_add_pd);
    pair_op!(Sub, sub, _mm_sub_pd);
    pair_op!(Mul, mul, _mm_mul_pd);
    pair_op!(Div, div, _mm_div_pd);

    impl super::Lanes for Pair {
        #[inline(always)]
        fn new(a: f64, b: f64) -> Pair {
            Pair(unsafe { _mm_set_pd(b, a) })
        }
        #[inline(always)]
        fn lane(self, l: usize) -> f64 {
            match l {
                0 => unsafe { _mm_cvtsd_f64(self.0) },
                _ => unsafe { _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)) },
            }
        }
    }

    impl super::Lane for Pair {
        type Mask = __m128d;
        #[inline(always)]
        fn splat(x: f64) -> Self {
            Pair(unsafe { _mm_set1_pd(x) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Pair(unsafe { _mm_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn positive(self) -> __m128d {
            // Ordered: a NaN lane is not above zero, as `x > 0.0`.
            unsafe { _mm_cmpgt_pd(self.0, _mm_setzero_pd()) }
        }
        #[inline(always)]
        fn normalises(self) -> __m128d {
            // Above the least normal (so neither NaN nor negative), it is
            // finite exactly when below +∞.
            unsafe {
                _mm_and_pd(
                    _mm_cmpgt_pd(self.0, _mm_set1_pd(f64::MIN_POSITIVE)),
                    _mm_cmplt_pd(self.0, _mm_set1_pd(f64::INFINITY)),
                )
            }
        }
        #[inline(always)]
        fn select(m: __m128d, a: Self, b: Self) -> Self {
            Pair(unsafe { _mm_or_pd(_mm_and_pd(m, a.0), _mm_andnot_pd(m, b.0)) })
        }
        #[inline(always)]
        fn sincos(self) -> (Self, Self) {
            use super::Lanes;
            let ((s0, c0), (s1, c1)) = (libm::sincos(self.lane(0)), libm::sincos(self.lane(1)));
            (Pair::new(s0, s1), Pair::new(c0, c1))
        }
    }
}

#[cfg(any(test, not(all(target_arch = "x86_64", target_feature = "sse2"))))]
mod plain {
    use super::Lane;

    #[derive(Clone, Copy)]
    pub(super) struct Pair([f64; 2]);

    macro_rules! pair_op {
        ($tr:ident, $f:ident, $op:tt) => {
            impl core::ops::$tr for Pair {
                type Output = Pair;
                #[inline(always)]
                fn $f(self, o: Pair) -> Pair {
                    Pair([self.0[0] $op o.0[0], self.0[1] $op o.0[1]])
                }
            }
        };
    }
    pair_op!(Add, add, +);
    pair_op!(Sub, sub, -);
    pair_op!(Mul, mul, *);
    pair_op!(Div, div, /);

    impl super::Lanes for Pair {
        #[inline(always)]
        fn new(a: f64, b: f64) -> Pair {
            Pair([a, b])
        }
        #[inline(always)]
        fn lane(self, l: usize) -> f64 {
            self.0[l]
        }
    }

    impl Lane for Pair {
        type Mask = [bool; 2];
        #[inline(always)]
        fn splat(x: f64) -> Self {
            Pair([x, x])
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Pair(self.0.map(libm::sqrt))
        }
        #[inline(always)]
        fn positive(self) -> [bool; 2] {
            self.0.map(|x| x.positive())
        }
        #[inline(always)]
        fn normalises(self) -> [bool; 2] {
            self.0.map(|x| x.normalises())
        }
        #[inline(always)]
        fn select(m: [bool; 2], a: Self, b: Self) -> Self {
            Pair([f64::select(m[0], a.0[0], b.0[0]), f64::select(m[1], a.0[1], b.0[1])])
        }
        #[inline(always)]
        fn sincos(self) -> (Self, Self) {
            let ((s0, c0), (s1, c1)) = (libm::sincos(self.0[0]), libm::sincos(self.0[1]));
            (Pair([s0, s1]), Pair([c0, c1]))
        }
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
use pair::Pair;
#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
use plain::Pair;

type V<T> = [T; 3];

/// `Vec3::dot` of a vector with itself: `(x x + y y) + z z`.
#[inline(always)]
fn norm_squared<T: Lane>(v: V<T>) -> T {
    v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
}

/// `Mat3::mul_vec`.
#[inline(always)]
fn mul_vec<T: Lane>(m: &[V<T>; 3], v: V<T>) -> V<T> {
    core::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

/// `Quat::to_matrix` of `[w, x, y, z]`.
#[inline(always)]
fn to_matrix<T: Lane>(q: [T; 4]) -> [V<T>; 3] {
    let [w, x, y, z] = q;
    let (one, two) = (T::splat(1.0), T::splat(2.0));
    [
        [
            one - two * (y * y + z * z),
            two * (x * y - w * z),
            two * (x * z + w * y),
        ],
        [
            two * (x * y + w * z),
            one - two * (x * x + z * z),
            two * (y * z - w * x),
        ],
        [
            two * (x * z - w * y),
            two * (y * z + w * x),
            one - two * (x * x + y * y),
        ],
    ]
}

/// The attitude and the sums of one stride (or a pair's, lane by lane):
/// Σ R, Σ R f, Σ ψ × R f over the samples so far, the first one's (R = I,
/// ψ = 0) in from the start.
#[derive(Debug, Clone, Copy)]
struct State<T> {
    q: [T; 4],
    psi: V<T>,
    sum_r: [V<T>; 3],
    sum_f: V<T>,
    sum_d: V<T>,
}

impl State<f64> {
    /// At the stride's first sample, its specific force `first_f`.
    fn start(first_f: Vec3) -> Self {
        State {
            q: [1.0, 0.0, 0.0, 0.0],
            psi: [0.0; 3],
            sum_r: Mat3::IDENTITY.0,
            sum_f: first_f.0,
            sum_d: [0.0; 3],
        }
    }
}

impl<P: Lanes> State<P> {
    /// Two strides' states side by side.
    fn pair(a: &State<f64>, b: &State<f64>) -> Self {
        let p = P::new;
        State {
            q: core::array::from_fn(|i| p(a.q[i], b.q[i])),
            psi: core::array::from_fn(|i| p(a.psi[i], b.psi[i])),
            sum_r: core::array::from_fn(|i| core::array::from_fn(|j| p(a.sum_r[i][j], b.sum_r[i][j]))),
            sum_f: core::array::from_fn(|i| p(a.sum_f[i], b.sum_f[i])),
            sum_d: core::array::from_fn(|i| p(a.sum_d[i], b.sum_d[i])),
        }
    }

    /// Lane `l`'s state.
    fn lane(&self, l: usize) -> State<f64> {
        State {
            q: self.q.map(|x| x.lane(l)),
            psi: self.psi.map(|x| x.lane(l)),
            sum_r: self.sum_r.map(|r| r.map(|x| x.lane(l))),
            sum_f: self.sum_f.map(|x| x.lane(l)),
            sum_d: self.sum_d.map(|x| x.lane(l)),
        }
    }
}

/// One step of the stride from the sample with rate `w0` to the next, with
/// rate `w1` and specific force `f` (the gyro already less its offset):
/// the attitude turned by the step's mean rate
/// ([`turned`](super::gait_closure::turned): `q ⊗ exp(½ w dt)` by
/// `Quat::from_axis_angle`, normalised; `q` itself for a zero rate), ψ
/// advanced by the step's rate in the first frame, and the new sample's
/// terms summed. The operations, in their order, of `turned`,
/// `Quat::from_axis_angle`, `Quat::mul`, `Quat::normalized`,
/// `Quat::to_matrix`, `Mat3::mul_vec` and `Vec3::cross`.
#[inline(always)]
fn step<T: Lane>(s: &mut State<T>, w0: V<T>, w1: V<T>, f: V<T>, dt: T) {
    let (zero, half, one) = (T::splat(0.0), T::splat(0.5), T::splat(1.0));
    let rate: V<T> = core::array::from_fn(|i| (w0[i] + w1[i]) * half);
    // `turned`: the angle, and the axis w (1/‖w‖).
    let norm = norm_squared(rate).sqrt();
    let angle = norm * dt;
    let inv = one / norm;
    let axis: V<T> = rate.map(|x| x * inv);
    // `from_axis_angle`: its sine and cosine, its axis normalised again
    // (`Vec3::Z` when it does not normalise).
    let (sn, cs) = (angle * half).sincos();
    let an = norm_squared(axis).sqrt();
    let ok = an.normalises();
    let ainv = one / an;
    let unit = [
        T::select(ok, axis[0] * ainv, zero),
        T::select(ok, axis[1] * ainv, zero),
        T::select(ok, axis[2] * ainv, one),
    ];
    let [a2, b2, c2, d2] = [cs, unit[0] * sn, unit[1] * sn, unit[2] * sn];
    // `Quat::mul`, then `Quat::normalized` (the identity when it does not
    // normalise).
    let [a1, b1, c1, d1] = s.q;
    let m = [
        a1 * a2 - b1 * b2 - c1 * c2 - d1 * d2,
        a1 * b2 + b1 * a2 + c1 * d2 - d1 * c2,
        a1 * c2 - b1 * d2 + c1 * a2 + d1 * b2,
        a1 * d2 + b1 * c2 - c1 * b2 + d1 * a2,
    ];
    let n = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2] + m[3] * m[3]).sqrt();
    let okq = n.normalises();
    let qinv = one / n;
    let identity = [one, zero, zero, zero];
    let turned: [T; 4] = core::array::from_fn(|i| T::select(okq, m[i] * qinv, identity[i]));
    // A zero (or not a number) angle leaves the attitude.
    let moving = angle.positive();
    s.q = core::array::from_fn(|i| T::select(moving, turned[i], s.q[i]));
    let r = to_matrix(s.q);
    let rv = mul_vec(&r, rate);
    s.psi = core::array::from_fn(|i| s.psi[i] + rv[i] * dt);
    let rf = mul_vec(&r, f);
    let [p1, p2, p3] = s.psi;
    let d = [p2 * rf[2] - p3 * rf[1], p3 * rf[0] - p1 * rf[2], p1 * rf[1] - p2 * rf[0]];
    for (sr, x) in s.sum_r.iter_mut().zip(&r) {
        *sr = [sr[0] + x[0], sr[1] + x[1], sr[2] + x[2]];
    }
    s.sum_f = core::array::from_fn(|i| s.sum_f[i] + rf[i]);
    s.sum_d = core::array::from_fn(|i| s.sum_d[i] + d[i]);
}

/// The stride's rows from its final state `s` after `n` samples (the
/// last one's specific force `last`): the trapezoid's ends halved.
fn rows(s: &State<f64>, n: usize, first_f: Vec3, last: Vec3, e1: Vec3, e2: Vec3, dt: f64) -> [Vec3; 4] {
    // The last sample's terms, made again from the final attitude (the
    // step's own, so the same values); a one-sample stride has none but
    // the first's.
    let (last_r, last_f, last_d) = match n >= 2 {
        true => {
            let r = Mat3(to_matrix(s.q));
            let rf = r.mul_vec(last);
            (r, rf, Vec3(s.psi).cross(rf))
        }
        false => (Mat3::IDENTITY, first_f, Vec3::ZERO),
    };
    let (sum_r, sum_f, sum_d) = (Mat3(s.sum_r), Vec3(s.sum_f), Vec3(s.sum_d));
    // The trapezoid: the ends count half (a one-sample stride: nothing).
    let ends = |s: f64, a: f64, b: f64| (s - (a + b) * 0.5) * dt;
    let int_r = Mat3(core::array::from_fn(|i| {
        core::array::from_fn(|j| ends(sum_r.0[i][j], f64::from(u8::from(i == j)), last_r.0[i][j]))
    }));
    let int_v = |s: Vec3, a: Vec3, b: Vec3| Vec3(core::array::from_fn(|i| ends(s[i], a[i], b[i])));
    let t = n.saturating_sub(1) as f64 * dt;
    let less_identity = |e: Vec3| int_r.mul_vec(e) - e * t;
    [
        less_identity(e1),
        less_identity(e2),
        int_v(sum_f, first_f, last_f),
        int_v(sum_d, Vec3::ZERO, last_d),
    ]
}

/// The rows (module docs) of the strides `spans` (each its first sample
/// and its count of samples, at least one), their specific force read
/// from `acc` and their gyro, already less its offset, from `gyr` (both
/// indexed by sample): two strides at a time, each lane's bits those of
/// the stride alone ([`stride_row`]).
pub(crate) fn stride_rows(
    spans: &[(usize, usize)],
    acc: impl Fn(usize) -> Vec3,
    gyr: impl Fn(usize) -> Vec3,
    e1: Vec3,
    e2: Vec3,
    dt: f64,
) -> Vec<[Vec3; 4]> {
    stride_rows_in::<Pair>(spans, acc, gyr, e1, e2, dt)
}

/// [`stride_rows`] on the pair `P` (the build's [`Pair`]; the tests run the
/// plain pair too).
#[inline(always)]
fn stride_rows_in<P: Lanes>(
    spans: &[(usize, usize)],
    acc: impl Fn(usize) -> Vec3,
    gyr: impl Fn(usize) -> Vec3,
    e1: Vec3,
    e2: Vec3,
    dt: f64,
) -> Vec<[Vec3; 4]> {
    debug_assert!(spans.iter().all(|&(_, n)| n >= 1), "a stride of no sample: {spans:?}");
    // One stride alone from its step `from` (its state there), to the end.
    let alone = |s: &mut State<f64>, (a, n): (usize, usize), from: usize| {
        let mut w0 = gyr(a + from - 1).0;
        for k in from..n {
            let w1 = gyr(a + k).0;
            step(s, w0, w1, acc(a + k).0, dt);
            w0 = w1;
        }
    };
    let finish = |s: &State<f64>, (a, n): (usize, usize)| {
        rows(s, n, acc(a), acc(a + n.max(1) - 1), e1, e2, dt)
    };
    let mut out = Vec::with_capacity(spans.len());
    let mut pairs = spans.chunks_exact(2);
    for p in &mut pairs {
        let (sa, sb) = (p[0], p[1]);
        let (fa, fb) = (acc(sa.0), acc(sb.0));
        let mut both = State::<P>::pair(&State::start(fa), &State::start(fb));
        // The steps both strides have, side by side.
        let common = sa.1.min(sb.1);
        let two = |k: usize| {
            let (x, y) = (gyr(sa.0 + k).0, gyr(sb.0 + k).0);
            core::array::from_fn(|i| P::new(x[i], y[i]))
        };
        let dt2 = P::splat(dt);
        if common >= 2 {
            let mut w0: V<P> = two(0);
            for k in 1..common {
                let w1 = two(k);
                let (x, y) = (acc(sa.0 + k).0, acc(sb.0 + k).0);
                let f: V<P> = core::array::from_fn(|i| P::new(x[i], y[i]));
                step(&mut both, w0, w1, f, dt2);
                w0 = w1;
            }
        }
        // The longer one's remaining steps alone.
        let (mut a, mut b) = (both.lane(0), both.lane(1));
        let from = common.max(1);
        alone(&mut a, sa, from);
        alone(&mut b, sb, from);
        out.push(finish(&a, sa));
        out.push(finish(&b, sb));
    }
    for &s in pairs.remainder() {
        let mut one = State::start(acc(s.0));
        alone(&mut one, s, 1);
        out.push(finish(&one, s));
    }
    out
}

/// One stride's rows (module docs), its samples from mid-stance to
/// mid-stance given (`acc`, and `gyr` already less its offset; as long as
/// each other, else the shorter's count), alone: [`stride_rows`]' lane
/// (the tests' entry).
#[cfg(test)]
pub(crate) fn stride_row(acc: &[Vec3], gyr: &[Vec3], e1: Vec3, e2: Vec3, dt: f64) -> [Vec3; 4] {
    let n = acc.len().min(gyr.len());
    match n {
        0 => {
            let s = State::start(Vec3::ZERO);
            rows(&s, 0, Vec3::ZERO, Vec3::ZERO, e1, e2, dt)
        }
        _ => stride_rows(&[(0, n)], |k| acc[k], |k| gyr[k], e1, e2, dt)[0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::gait_closure::turned;
    use crate::math::Quat;

    /// The one-stride loop as it was before the pairs (session 20, commit
    /// d3caac2), the oracle of the bits.
    fn one_at_a_time(acc: &[Vec3], gyr: &[Vec3], e1: Vec3, e2: Vec3, dt: f64) -> [Vec3; 4] {
        let n = acc.len().min(gyr.len());
        let mut q = Quat::IDENTITY;
        let mut psi = Vec3::ZERO;
        let first_f = acc.first().copied().unwrap_or(Vec3::ZERO);
        let (mut sum_r, mut sum_f, mut sum_d) = (Mat3::IDENTITY, first_f, Vec3::ZERO);
        let (mut last_r, mut last_f, mut last_d) = (Mat3::IDENTITY, first_f, Vec3::ZERO);
        for (w, &f) in gyr[..n].windows(2).zip(&acc[1..n]) {
            let rate = (w[0] + w[1]) * 0.5;
            q = turned(q, rate, dt);
            let r = q.to_matrix();
            psi += r.mul_vec(rate) * dt;
            let rf = r.mul_vec(f);
            let d = psi.cross(rf);
            for (s, x) in sum_r.0.iter_mut().zip(&r.0) {
                *s = [s[0] + x[0], s[1] + x[1], s[2] + x[2]];
            }
            sum_f += rf;
            sum_d += d;
            (last_r, last_f, last_d) = (r, rf, d);
        }
        let ends = |s: f64, a: f64, b: f64| (s - (a + b) * 0.5) * dt;
        let int_r = Mat3(core::array::from_fn(|i| {
            core::array::from_fn(|j| ends(sum_r.0[i][j], f64::from(u8::from(i == j)), last_r.0[i][j]))
        }));
        let int_v = |s: Vec3, a: Vec3, b: Vec3| Vec3(core::array::from_fn(|i| ends(s[i], a[i], b[i])));
        let t = n.saturating_sub(1) as f64 * dt;
        let less_identity = |e: Vec3| int_r.mul_vec(e) - e * t;
        [
            less_identity(e1),
            less_identity(e2),
            int_v(sum_f, first_f, last_f),
            int_v(sum_d, Vec3::ZERO, last_d),
        ]
    }

    /// A stride-like motion of `n` samples at 100 Hz whose rate is exactly
    /// zero over each of `still` (the step's branch that leaves the
    /// attitude).
    fn motion(n: usize, phase: f64, still: &[core::ops::Range<usize>]) -> (Vec<Vec3>, Vec<Vec3>) {
        let gyr = (0..n)
            .map(|k| match still.iter().any(|r| r.contains(&k)) {
                true => Vec3::ZERO,
                false => {
                    let t = k as f64 * 0.01 + phase;
                    Vec3::new(0.7 * libm::sin(3.0 * t), 6.0 * libm::sin(9.0 * t), -1.3 * libm::cos(4.0 * t))
                }
            })
            .collect();
        let acc = (0..n)
            .map(|k| {
                let t = k as f64 * 0.01 + phase;
                Vec3::new(2.0 * libm::cos(5.0 * t), 0.5, 9.8 + 4.0 * libm::sin(7.0 * t))
            })
            .collect();
        (acc, gyr)
    }

    fn bits(r: &[Vec3; 4]) -> [[u64; 3]; 4] {
        r.map(|v| v.0.map(f64::to_bits))
    }

    /// Two strides at a time, on the pair `P`, give each stride the bits it
    /// gives alone, in the order given: strides of unequal lengths (the
    /// longer one's tail alone), an odd one out, one of a single sample and
    /// one of two, stretches of zero rate at several attitudes in both lanes
    /// (the attitude left as it is, ‖q‖ not rounded to 1), and one huge
    /// finite rate in lane 1 (its square overflows: the axis that does not
    /// normalise and the quaternion that does not, per lane).
    fn pairs_give_each_stride_its_own_bits_on<P: Lanes>() {
        let dt = 0.01;
        let still = [40..50, 100..104, 200..210, 260..263, 400..410, 460..470, 620..625, 740..750, 850..860];
        let (acc, mut gyr) = motion(1200, 0.3, &still);
        // Inside (600, 170), lane 1 of the third pair, away from its stills.
        gyr[700] = Vec3::new(1e200, 0.0, 0.0);
        let g = Vec3::new(0.2, -0.3, 1.0).normalized().unwrap();
        let e1 = (Vec3::new(1.0, 0.0, 0.0) - g * g.x()).normalized().unwrap();
        let e2 = g.cross(e1);
        let spans = [(5, 140), (150, 131), (300, 1), (320, 2), (390, 150), (600, 170), (800, 160)];
        let got = stride_rows_in::<P>(&spans, |k| acc[k], |k| gyr[k], e1, e2, dt);
        assert_eq!(got.len(), spans.len());
        for (&(a, n), g) in spans.iter().zip(&got) {
            let want = one_at_a_time(&acc[a..a + n], &gyr[a..a + n], e1, e2, dt);
            assert_eq!(bits(g), bits(&want), "stride at {a}, {n} samples: {g:?} vs {want:?}");
            let alone = stride_row(&acc[a..a + n], &gyr[a..a + n], e1, e2, dt);
            assert_eq!(bits(&alone), bits(&want), "stride at {a} alone");
        }
        // The motion turns: the rows are not trivially equal.
        assert!(got[0][3].norm() > 1e-3 && got[0][0].norm() > 1e-3, "{:?}", got[0]);
    }

    /// The build's pair (SSE2's lanes on x86-64).
    #[test]
    fn pairs_give_each_stride_its_own_bits() {
        pairs_give_each_stride_its_own_bits_on::<Pair>();
    }

    /// The plain pair, the other targets' (built for the tests everywhere).
    #[test]
    fn plain_pairs_give_each_stride_its_own_bits() {
        pairs_give_each_stride_its_own_bits_on::<plain::Pair>();
    }
}
