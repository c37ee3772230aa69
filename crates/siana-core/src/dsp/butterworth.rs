//! Butterworth low-/high-pass design as second-order sections, reproducing
//! `scipy.signal.butter(N, Wn, btype, fs=fs, output='sos')` step by step
//! (SPEC §4: "4th-order Butterworth"):
//!
//! 1. analog prototype `buttap(N)`: no zeros, poles `−exp(iπm/2N)`,
//!    m = −N+1, −N+3, …, N−1, gain 1;
//! 2. pre-warping `w = 4·tan(π·Wn/2)` with `Wn = 2·f_c/f_s` (scipy designs
//!    at a normalised rate of 2);
//! 3. `lp2lp_zpk` (poles × w) or `lp2hp_zpk` (poles → w/p, N zeros at 0);
//! 4. `bilinear_zpk` at rate 2 (`s → 4(z−1)/(z+1)`, zeros at ∞ → −1);
//! 5. `zpk2sos(pairing='nearest')`: sections ordered so the poles closest to
//!    the unit circle come last, gain folded into the first section.
//!
//! Step 5 is written out in full (not specialised to Butterworth) so the
//! pairing, the section order and the odd-order padding section match
//! scipy's exactly.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use num_complex::Complex64;

use crate::error::CoreError;

/// Highest order accepted; far beyond anything the pipeline uses (4), it
/// only guards against absurd allocations from a bad setting.
pub const MAX_ORDER: usize = 32;

/// Which band a filter keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum FilterKind {
    LowPass,
    HighPass,
}

/// One second-order section `[b0, b1, b2, a0, a1, a2]` with `a0 = 1`:
/// a row of scipy's `sos` array.
pub type Section = [f64; 6];

/// A cascade of second-order sections (scipy's `output='sos'`).
#[cfg(feature = "alloc")]
#[derive(Debug, Clone, PartialEq)]
pub struct Sos {
    pub sections: Vec<Section>,
}

/// Most sections a design has (`MAX_ORDER / 2`, rounded up).
pub const MAX_SECTIONS: usize = MAX_ORDER.div_ceil(2);

/// Poles or zeros of one design: at most `MAX_ORDER` plus the odd-order
/// padding one.
const CAP: usize = MAX_ORDER + 2;

/// A fixed-capacity list, so the design needs no allocator (the streaming
/// driver designs its filters on a microcontroller). Elements past the
/// capacity are dropped, which the order check makes impossible.
#[derive(Debug, Clone, Copy)]
pub struct Buf<T: Copy + Default, const N: usize> {
    items: [T; N],
    len: usize,
}

impl<T: Copy + Default, const N: usize> Buf<T, N> {
    fn new() -> Self {
        Buf {
            items: [T::default(); N],
            len: 0,
        }
    }
    fn push(&mut self, x: T) {
        if self.len < N {
            self.items[self.len] = x;
            self.len += 1;
        }
    }
    /// A stable sort (insertion sort: at most `CAP` elements), as
    /// `slice::sort_by`, which needs an allocator.
    fn sort_by(&mut self, mut cmp: impl FnMut(&T, &T) -> core::cmp::Ordering) {
        for i in 1..self.len {
            let mut j = i;
            while j > 0 && cmp(&self.items[j - 1], &self.items[j]) == core::cmp::Ordering::Greater {
                self.items.swap(j - 1, j);
                j -= 1;
            }
        }
    }
    fn remove(&mut self, i: usize) -> T {
        let x = self.items[i];
        self.items.copy_within(i + 1..self.len, i);
        self.len -= 1;
        x
    }
}

impl<T: Copy + Default, const N: usize> core::ops::Deref for Buf<T, N> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.items[..self.len]
    }
}

impl<T: Copy + Default, const N: usize> core::ops::DerefMut for Buf<T, N> {
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.items[..self.len]
    }
}

impl<T: Copy + Default, const N: usize> FromIterator<T> for Buf<T, N> {
    fn from_iter<I: IntoIterator<Item = T>>(iter: I) -> Self {
        let mut b = Buf::new();
        for x in iter {
            b.push(x);
        }
        b
    }
}

impl<T: Copy + Default, const N: usize> Extend<T> for Buf<T, N> {
    fn extend<I: IntoIterator<Item = T>>(&mut self, iter: I) {
        for x in iter {
            self.push(x);
        }
    }
}

type Roots = Buf<Complex64, CAP>;

/// The sections of a design ([`butter_sections`]).
pub type Sections = Buf<Section, MAX_SECTIONS>;

/// Designs an `order`-th order digital Butterworth filter with cut-off
/// `cutoff_hz` (−3 dB) at `sample_rate_hz`, as
/// `scipy.signal.butter(order, cutoff_hz, kind, fs=sample_rate_hz, output='sos')`.
///
/// Errors name the offending setting: `order` must be in 1..=[`MAX_ORDER`],
/// `sample_rate_hz` positive, and `0 < cutoff_hz < sample_rate_hz / 2`.
#[cfg(feature = "alloc")]
pub fn butter(
    order: usize,
    cutoff_hz: f64,
    kind: FilterKind,
    sample_rate_hz: f64,
) -> Result<Sos, CoreError> {
    let sections = butter_sections(order, cutoff_hz, kind, sample_rate_hz)?;
    Ok(Sos {
        sections: sections.to_vec(),
    })
}

/// [`butter`] without an allocator: the same sections, in a fixed-capacity
/// list.
pub fn butter_sections(
    order: usize,
    cutoff_hz: f64,
    kind: FilterKind,
    sample_rate_hz: f64,
) -> Result<Sections, CoreError> {
    if order == 0 || order > MAX_ORDER {
        return Err(CoreError::setting_with(
            "order",
            "Butterworth order must be in 1..={}, got {}",
            &[MAX_ORDER as f64, order as f64],
        ));
    }
    check_band(cutoff_hz, sample_rate_hz)?;

    // 1. Analog prototype (scipy `buttap`).
    let n = order as f64;
    let prototype: Roots = (0..order)
        .map(|i| {
            let m = -n + 1.0 + 2.0 * i as f64;
            let theta = core::f64::consts::PI * m / (2.0 * n);
            -Complex64::new(libm::cos(theta), libm::sin(theta))
        })
        .collect();

    // 2. Pre-warping at scipy's normalised rate fs = 2.
    let wn = 2.0 * cutoff_hz / sample_rate_hz;
    let warped = 2.0 * 2.0 * libm::tan(core::f64::consts::PI * wn / 2.0);

    // 3. Frequency transformation (`lp2lp_zpk` / `lp2hp_zpk`).
    let (zeros, poles, gain) = match kind {
        FilterKind::LowPass => {
            let poles: Roots = prototype.iter().map(|p| p * warped).collect();
            (Roots::new(), poles, libm::pow(warped, n))
        }
        FilterKind::HighPass => {
            let poles: Roots = prototype
                .iter()
                .map(|p| Complex64::new(warped, 0.0) / p)
                .collect();
            let prod_neg_p = prototype
                .iter()
                .fold(Complex64::new(1.0, 0.0), |acc, p| acc * -p);
            let gain = (Complex64::new(1.0, 0.0) / prod_neg_p).re;
            let zeros: Roots = core::iter::repeat_n(Complex64::new(0.0, 0.0), order).collect();
            (zeros, poles, gain)
        }
    };

    // 4. Bilinear transform at fs = 2 (`bilinear_zpk`).
    let fs2 = Complex64::new(4.0, 0.0);
    let mut z_z: Roots = zeros.iter().map(|z| (fs2 + z) / (fs2 - z)).collect();
    let p_z: Roots = poles.iter().map(|p| (fs2 + p) / (fs2 - p)).collect();
    let degree = poles.len() - zeros.len();
    z_z.extend(core::iter::repeat_n(Complex64::new(-1.0, 0.0), degree));
    let prod = |v: &[Complex64], f: &dyn Fn(&Complex64) -> Complex64| {
        v.iter().fold(Complex64::new(1.0, 0.0), |acc, x| acc * f(x))
    };
    let k_z = gain * (prod(&zeros, &|z| fs2 - z) / prod(&poles, &|p| fs2 - p)).re;

    Ok(zpk2sos_nearest(z_z, p_z, k_z))
}

/// `cos` and `sin` of the 4th-order prototype's pole angles π/8 and 3π/8
/// (as `libm::cos`/`libm::sin` give them; [`butter4_sections`]'s test
/// checks it against the general design, which calls libm).
const COS_PI_8: f64 = 0.9238795325112867;
pub(crate) const SIN_PI_8: f64 = 0.3826834323650898;
const COS_3PI_8: f64 = 0.38268343236508984;
const SIN_3PI_8: f64 = 0.9238795325112867;

/// The 4th-order case of [`butter_sections`] in closed form, for the
/// streaming driver (which designs its filters on a microcontroller, where
/// the general design's sorting and pairing took 19 KB of flash, issue 20).
///
/// The same steps in the same floating-point operations, so the same
/// coefficients to the bit: the prototype's poles `−exp(±iπ/8)`,
/// `−exp(±i3π/8)`; pre-warping; `lp2lp`/`lp2hp`; the bilinear transform;
/// and scipy's `zpk2sos(pairing='nearest')`, which for these poles pairs
/// each with its conjugate, puts the pair nearer the unit circle last and
/// the gain in the first section's numerator: `[k, 2k, k]` (low-pass,
/// zeros at −1) or `[k, −2k, k]` (high-pass, zeros at 1), over
/// `[1, −2 Re p, |p|²]`. What differs: `w⁴` as `(w·w)·(w·w)` instead of
/// `pow(w, 4)` (within an ulp of f64), and the pre-warping's `tan` from
/// `trig` (within a few ulp of libm's, without its 6 KB of
/// large-argument reduction on the firmware: issue 18).
pub fn butter4_sections(
    cutoff_hz: f64,
    kind: FilterKind,
    sample_rate_hz: f64,
) -> Result<[Section; 2], CoreError> {
    check_band(cutoff_hz, sample_rate_hz)?;
    let c = Complex64::new;
    // 1. buttap(4), poles in scipy's order (m = −3, −1, 1, 3).
    let prototype = [
        -c(COS_3PI_8, -SIN_3PI_8),
        -c(COS_PI_8, -SIN_PI_8),
        -c(COS_PI_8, SIN_PI_8),
        -c(COS_3PI_8, SIN_3PI_8),
    ];
    // 2. Pre-warping at the normalised rate 2.
    let wn = 2.0 * cutoff_hz / sample_rate_hz;
    let warped = 2.0 * 2.0 * super::trig::tan(core::f64::consts::PI * wn / 2.0);
    // 3. lp2lp / lp2hp; 4. bilinear at rate 2.
    let fs2 = c(4.0, 0.0);
    let one = c(1.0, 0.0);
    let (poles, gain, zeros_factor, b1) = match kind {
        FilterKind::LowPass => {
            let w2 = warped * warped;
            (prototype.map(|p| p * warped), w2 * w2, one, 2.0)
        }
        FilterKind::HighPass => {
            let prod_neg_p = prototype.iter().fold(one, |acc, p| acc * -p);
            let gain = (one / prod_neg_p).re;
            // Four zeros at 0: Π (4 − 0) = 256.
            let zf = (0..4).fold(one, |acc, _| acc * (fs2 - c(0.0, 0.0)));
            (prototype.map(|p| c(warped, 0.0) / p), gain, zf, -2.0)
        }
    };
    let p_z = poles.map(|p| (fs2 + p) / (fs2 - p));
    let k_z = gain * (zeros_factor / poles.iter().fold(one, |acc, p| acc * (fs2 - p))).re;
    // 5. One member of each conjugate pair (positive imaginary part): the
    // pair nearer the unit circle (larger |p|) goes last.
    let upper: [Complex64; 2] = {
        let mut u = [c(0.0, 0.0); 2];
        let mut n = 0;
        for p in p_z.iter().filter(|p| p.im > 0.0) {
            if n < 2 {
                u[n] = *p;
                n += 1;
            }
        }
        u
    };
    let (first, last) = if upper[0].norm_sqr() > upper[1].norm_sqr() {
        (upper[1], upper[0])
    } else {
        (upper[0], upper[1])
    };
    let section = |p: Complex64, k: f64| -> Section {
        // poly([p, p*]) as scipy's `_single_zpksos` forms it.
        let a1 = -p.re + -p.re;
        let a2 = (-p * -p.conj()).re;
        [k, b1 * k, k, 1.0, a1, a2]
    };
    Ok([section(first, k_z), section(last, 1.0)])
}

/// The rate and cut-off checks of [`butter_sections`].
fn check_band(cutoff_hz: f64, sample_rate_hz: f64) -> Result<(), CoreError> {
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(CoreError::setting_with(
            "sample_rate_hz",
            "sample rate must be a positive number of Hz, got {}",
            &[sample_rate_hz],
        ));
    }
    let nyquist_hz = sample_rate_hz / 2.0;
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < nyquist_hz) {
        return Err(CoreError::setting_with(
            "cutoff_hz",
            "cut-off must satisfy 0 < cutoff < fs/2 = {} Hz, got {} Hz",
            &[nyquist_hz, cutoff_hz],
        ));
    }
    Ok(())
}

/// scipy's `_cplxreal`: one member (positive imaginary part) of each complex
/// pair, sorted by real part, followed by the real values sorted ascending.
fn cplxreal(mut v: Roots) -> Roots {
    let tol = 100.0 * f64::EPSILON;
    // lexsort((|imag|, real)): by real part, then |imag| (stable).
    v.sort_by(|a, b| {
        let by = |x: f64, y: f64| x.partial_cmp(&y).unwrap_or(core::cmp::Ordering::Equal);
        by(a.re, b.re).then(by(libm::fabs(a.im), libm::fabs(b.im)))
    });
    let is_real = |z: &Complex64| libm::fabs(z.im) <= tol * z.norm();
    let reals: Roots = v
        .iter()
        .filter(|z| is_real(z))
        .map(|z| Complex64::new(z.re, 0.0))
        .collect();
    let complex: Roots = v.iter().copied().filter(|z| !is_real(z)).collect();
    let positive: Roots = complex.iter().copied().filter(|z| z.im > 0.0).collect();
    let negative: Roots = complex.iter().copied().filter(|z| z.im < 0.0).collect();
    // Butterworth poles come in exact conjugate pairs with distinct real parts
    // within each half, so scipy's per-run re-sorting by |imag| is a no-op here.
    let mut out: Roots = positive
        .iter()
        .zip(negative.iter())
        .map(|(p, n)| (*p + n.conj()) / 2.0)
        .collect();
    out.extend(reals.iter().copied());
    out
}

fn is_real(z: &Complex64) -> bool {
    z.im == 0.0
}

/// `np.argmin(np.abs(1 - np.abs(p)))`: the pole closest to the unit circle
/// (first one on ties).
fn idx_worst(p: &[Complex64], candidates: impl Iterator<Item = usize>) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for i in candidates {
        let d = libm::fabs(1.0 - p[i].norm());
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
}

#[derive(Clone, Copy, PartialEq)]
enum Which {
    Real,
    Complex,
    Any,
}

/// scipy's `_nearest_real_complex_idx`: the element of `from` nearest to
/// `to` among the wanted kind (stable order on equal distances).
fn nearest_idx(from: &[Complex64], to: Complex64, which: Which) -> Option<usize> {
    let mut order: Buf<usize, CAP> = (0..from.len()).collect();
    order.sort_by(|&a, &b| {
        let (da, db) = ((from[a] - to).norm(), (from[b] - to).norm());
        da.partial_cmp(&db).unwrap_or(core::cmp::Ordering::Equal)
    });
    order.iter().copied().find(|&i| match which {
        Which::Any => true,
        Which::Real => is_real(&from[i]),
        Which::Complex => !is_real(&from[i]),
    })
}

/// scipy's `_single_zpksos`: polynomial coefficients of up to two zeros and
/// poles, right-aligned in their halves of the section.
fn single_section(z: &[Complex64], p: &[Complex64]) -> Section {
    fn poly(roots: &[Complex64]) -> Buf<f64, 3> {
        let mut c: Buf<Complex64, 3> = core::iter::once(Complex64::new(1.0, 0.0)).collect();
        for r in roots {
            let mut next: Buf<Complex64, 3> =
                core::iter::repeat_n(Complex64::new(0.0, 0.0), c.len() + 1).collect();
            for (i, ci) in c.iter().enumerate() {
                next[i] += ci;
                next[i + 1] += ci * -r;
            }
            c = next;
        }
        c.iter().map(|x| x.re).collect()
    }
    let mut s = [0.0; 6];
    let b = poly(z);
    let a = poly(p);
    s[3 - b.len()..3].copy_from_slice(&b);
    s[6 - a.len()..6].copy_from_slice(&a);
    s
}

/// `scipy.signal.zpk2sos(z, p, k, pairing='nearest')` for a digital filter.
fn zpk2sos_nearest(mut z: Roots, mut p: Roots, k: f64) -> Sections {
    let zero = Complex64::new(0.0, 0.0);
    // Equal numbers of poles and zeros; an odd count gets one extra pole and
    // zero at the origin.
    while p.len() < z.len() {
        p.push(zero);
    }
    while z.len() < p.len() {
        z.push(zero);
    }
    let n_sections = p.len().div_ceil(2);
    if p.len() % 2 == 1 {
        p.push(zero);
        z.push(zero);
    }
    let mut z = cplxreal(z);
    let mut p = cplxreal(p);
    let mut sections: Sections = core::iter::repeat_n([0.0; 6], n_sections).collect();
    let count_real = |v: &[Complex64]| v.iter().filter(|x| is_real(x)).count();

    for si in (0..n_sections).rev() {
        let Some(i1) = idx_worst(&p, 0..p.len()) else {
            break;
        };
        let p1 = p.remove(i1);
        if is_real(&p1) && count_real(&p) == 0 {
            // Special case 1: the last remaining real pole.
            let z1 = take_nearest(&mut z, p1, Which::Real);
            sections[si] = single_section(&[z1, zero], &[p1, zero]);
        } else if p.len() + 1 == z.len()
            && !is_real(&p1)
            && count_real(&p) == 1
            && count_real(&z) == 1
        {
            // Special case 2: one real pole and one real zero left; this
            // complex pole must take a complex zero.
            let z1 = take_nearest(&mut z, p1, Which::Complex);
            sections[si] = single_section(&[z1, z1.conj()], &[p1, p1.conj()]);
        } else {
            let p2 = if is_real(&p1) {
                let reals = (0..p.len()).filter(|&i| is_real(&p[i]));
                let i2 = idx_worst(&p, reals);
                take(&mut p, i2)
            } else {
                p1.conj()
            };
            if z.is_empty() {
                sections[si] = single_section(&[], &[p1, p2]);
            } else {
                let z1 = take_nearest(&mut z, p1, Which::Any);
                if !is_real(&z1) {
                    sections[si] = single_section(&[z1, z1.conj()], &[p1, p2]);
                } else if z.is_empty() {
                    sections[si] = single_section(&[z1], &[p1, p2]);
                } else {
                    let z2 = take_nearest(&mut z, p1, Which::Real);
                    sections[si] = single_section(&[z1, z2], &[p1, p2]);
                }
            }
        }
    }
    if let Some(first) = sections.first_mut() {
        for c in first.iter_mut().take(3) {
            *c *= k;
        }
    }
    sections
}

/// Removes and returns the element of `v` nearest to `to` (see [`nearest_idx`]).
fn take_nearest(v: &mut Roots, to: Complex64, which: Which) -> Complex64 {
    let i = nearest_idx(v, to, which);
    take(v, i)
}

/// Removes and returns `v[i]`; a missing index (impossible for the
/// Butterworth pole/zero sets built above) yields 0 instead of panicking.
fn take(v: &mut Roots, i: Option<usize>) -> Complex64 {
    match i {
        Some(i) if i < v.len() => v.remove(i),
        _ => Complex64::new(0.0, 0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_cutoff_outside_open_band() {
        for fc in [0.0, -1.0, 200.0, 250.0, f64::NAN] {
            let e = butter(4, fc, FilterKind::LowPass, 400.0).unwrap_err();
            assert!(
                matches!(
                    e,
                    CoreError::InvalidSetting {
                        name: "cutoff_hz",
                        ..
                    }
                ),
                "{fc}: {e}"
            );
        }
        assert!(butter(0, 10.0, FilterKind::LowPass, 400.0).is_err());
        assert!(butter(4, 10.0, FilterKind::LowPass, 0.0).is_err());
    }

    #[test]
    fn the_closed_form_4th_order_is_the_general_design() {
        // The constants are libm's values (the general design calls it).
        let pi = core::f64::consts::PI;
        assert_eq!(libm::cos(pi / 8.0), COS_PI_8);
        assert_eq!(libm::sin(pi / 8.0), SIN_PI_8);
        assert_eq!(libm::cos(3.0 * pi / 8.0), COS_3PI_8);
        assert_eq!(libm::sin(3.0 * pi / 8.0), SIN_3PI_8);
        // Rates and cut-offs the stream meets (0.5–180 Hz at 100–1000 Hz),
        // on a grid: the same sections within 14 ε of f64, of the section's
        // scale (its largest numerator coefficient; 1 for the denominator's,
        // whose a₀ is 1): the gain goes as the pre-warped frequency's 4th
        // power, so dsp/trig's tan (≤ 2.5 ε from libm's) moves it by ≤ 10 ε,
        // and `w⁴` by multiplication, not `pow`, by ≤ 4 ε. And the same f32
        // coefficients the stream runs on.
        let mut f32_differ = 0;
        let mut f64_differ = 0;
        let mut cases = 0;
        for fs in [100.0, 104.0, 200.0, 204.8, 256.0, 400.0, 500.0, 800.0, 1000.0] {
            let mut fc = 0.3;
            while fc < 0.5 * fs {
                for kind in [FilterKind::LowPass, FilterKind::HighPass] {
                    let want = butter_sections(4, fc, kind, fs).unwrap();
                    let got = butter4_sections(fc, kind, fs).unwrap();
                    assert_eq!(want.len(), 2);
                    cases += 1;
                    for (g, w, scale) in got.iter().zip(want.iter()).flat_map(|(gs, ws)| {
                        let scale = ws[..3].iter().fold(0.0f64, |m, x| m.max(x.abs()));
                        gs.iter().zip(ws.iter()).enumerate().map(move |(j, (g, w))| (g, w, if j < 3 { scale } else { 1.0 }))
                    }) {
                        let err = (g - w).abs() / (f64::EPSILON * scale);
                        assert!(err <= 14.0, "{fc} Hz at {fs} Hz {kind:?}: {err} ε: {got:?} vs {want:?}");
                        if *g as f32 != *w as f32 {
                            f32_differ += 1;
                        }
                        if g != w {
                            f64_differ += 1;
                        }
                    }
                }
                fc *= 1.07;
            }
        }
        // Measured: 2,554 of the 19,920 f64 coefficients (1,660 designs) differ (by at most
        // 5.7 ε of the section's scale; 1,140 with libm's tan, from `pow`
        // alone), none once rounded to f32 (an f64 that close to an f32
        // rounding boundary is a ≈ 2⁻²⁸ chance). The defaults
        // (20, 40 Hz low-pass, 15 Hz high-pass at 200 and 400 Hz) included.
        assert_eq!(f32_differ, 0, "of {cases} designs ({f64_differ} f64 coefficients differ)");
        for (fc, fs) in [(20.0, 400.0), (40.0, 400.0), (15.0, 400.0), (20.0, 200.0), (40.0, 200.0), (15.0, 200.0)] {
            for kind in [FilterKind::LowPass, FilterKind::HighPass] {
                let want = butter_sections(4, fc, kind, fs).unwrap();
                let got = butter4_sections(fc, kind, fs).unwrap();
                for (g, w) in got.iter().flatten().zip(want.iter().flatten()) {
                    assert_eq!(*g as f32, *w as f32, "{fc} Hz at {fs} Hz {kind:?}");
                }
            }
        }
        assert!(butter4_sections(200.0, FilterKind::LowPass, 400.0).is_err());
        assert!(butter4_sections(10.0, FilterKind::LowPass, f64::NAN).is_err());
    }

    #[test]
    fn dc_and_nyquist_gains() {
        // |H(1)| = 1 for low-pass, |H(−1)| = 1 for high-pass (Butterworth is
        // maximally flat at its passband centre); the other end is a zero.
        let gain_at = |sos: &Sos, z: f64| {
            sos.sections.iter().fold(1.0, |g, s| {
                g * (s[0] + s[1] * z + s[2] * z * z) / (s[3] + s[4] * z + s[5] * z * z)
            })
        };
        for order in 1..=6 {
            let lp = butter(order, 20.0, FilterKind::LowPass, 400.0).unwrap();
            assert!((gain_at(&lp, 1.0) - 1.0).abs() < 1e-12);
            assert!(gain_at(&lp, -1.0).abs() < 1e-12);
            let hp = butter(order, 20.0, FilterKind::HighPass, 400.0).unwrap();
            assert!((gain_at(&hp, -1.0).abs() - 1.0).abs() < 1e-12);
            assert!(gain_at(&hp, 1.0).abs() < 1e-12);
            assert_eq!(lp.sections.len(), order.div_ceil(2));
        }
    }
}
