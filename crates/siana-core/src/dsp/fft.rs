//! Discrete Fourier transform of a real segment, in f64, for Welch's method.
//!
//! Hand-written on purpose: `microfft` (the no_std FFT already in the
//! dependency tree) computes in f32 only, which leaves PSD values about 1e-7
//! from numpy's f64 `rfft` and can move a spectral-edge frequency by a bin on
//! near-ties; the f64 FFT crates (rustfft, realfft) need std. The
//! transforms here are the textbook ones:
//! - power-of-two lengths: iterative radix-2 Cooley–Tukey, twiddles computed
//!   directly as `exp(−2πik/N)` (no recurrence, so no error build-up);
//! - other lengths (only when a signal is shorter than the Welch segment):
//!   the plain O(N²) DFT with a twiddle table indexed by `k·n mod N`.

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use num_complex::Complex64;

/// `numpy.fft.rfft(x)`: bins 0..=N/2 of the DFT `X_k = Σ x_n e^{−2πikn/N}`.
pub fn rfft(x: &[f64]) -> Vec<Complex64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let bins = n / 2 + 1;
    let twiddle = twiddles(n);
    if n.is_power_of_two() {
        let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
        radix2_in_place(&mut buf, &twiddle);
        buf.truncate(bins);
        buf
    } else {
        (0..bins)
            .map(|k| {
                x.iter()
                    .enumerate()
                    .fold(Complex64::new(0.0, 0.0), |acc, (i, &v)| {
                        acc + twiddle[(k * i) % n] * v
                    })
            })
            .collect()
    }
}

/// `exp(−2πik/N)` for k = 0..N.
fn twiddles(n: usize) -> Vec<Complex64> {
    (0..n)
        .map(|k| {
            let theta = -2.0 * core::f64::consts::PI * k as f64 / n as f64;
            Complex64::new(libm::cos(theta), libm::sin(theta))
        })
        .collect()
}

/// In-place decimation-in-time radix-2 FFT; `buf.len()` is a power of two
/// and `twiddle` its `exp(−2πik/N)` table.
fn radix2_in_place(buf: &mut [Complex64], twiddle: &[Complex64]) {
    let n = buf.len();
    // Bit-reversal permutation.
    let mut j = 0usize;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            buf.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let stride = n / len;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let w = twiddle[k * stride];
                let a = buf[start + k];
                let b = buf[start + k + len / 2] * w;
                buf[start + k] = a + b;
                buf[start + k + len / 2] = a - b;
            }
        }
        len <<= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(x: &[f64]) -> Vec<Complex64> {
        let n = x.len();
        (0..n / 2 + 1)
            .map(|k| {
                x.iter()
                    .enumerate()
                    .fold(Complex64::new(0.0, 0.0), |acc, (i, &v)| {
                        let t = -2.0 * core::f64::consts::PI * (k * i) as f64 / n as f64;
                        acc + Complex64::new(libm::cos(t), libm::sin(t)) * v
                    })
            })
            .collect()
    }

    #[test]
    fn radix2_matches_the_definition() {
        // Deterministic pseudo-random input; the radix-2 result must equal
        // the O(N²) definition to rounding (≈ log2(N)·eps relative).
        let x: Vec<f64> = (0..256)
            .map(|i| libm::sin(0.37 * i as f64 * i as f64) + 0.1 * i as f64)
            .collect();
        let (a, b) = (rfft(&x), naive(&x));
        let scale = b.iter().map(|c| c.norm()).fold(0.0, f64::max);
        for (u, v) in a.iter().zip(b.iter()) {
            assert!((u - v).norm() < 1e-12 * scale);
        }
    }

    #[test]
    fn impulse_and_odd_lengths() {
        let mut x = alloc::vec![0.0; 7];
        x[0] = 1.0;
        assert!(rfft(&x)
            .iter()
            .all(|c| (c - Complex64::new(1.0, 0.0)).norm() < 1e-15));
        assert_eq!(rfft(&x).len(), 4);
        assert!(rfft(&[]).is_empty());
        assert_eq!(rfft(&[3.0]), [Complex64::new(3.0, 0.0)]);
    }
}
