//! Fixed-size dense matrices for the error-state Kalman filter ([`eskf`]).
//!
//! Hand-written rather than a linear-algebra crate: the filter needs a
//! handful of products of 9×9 and 3×3 arrays and one Cholesky solve, and a
//! general crate (nalgebra with `libm`) would be the largest dependency of
//! the embedded core for that. Row-major `[[f64; C]; R]`, sizes checked by
//! the type system.
//!
//! [`eskf`]: crate::strides::eskf

// Index loops here mirror the matrix formulas (L[i][j], x[k][c]).
#![allow(clippy::needless_range_loop)]

/// An `R × C` matrix, row-major.
pub type Mat<const R: usize, const C: usize> = [[f64; C]; R];

pub fn zeros<const R: usize, const C: usize>() -> Mat<R, C> {
    [[0.0; C]; R]
}

pub fn identity<const N: usize>() -> Mat<N, N> {
    let mut m = zeros::<N, N>();
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    m
}

/// `a · b`.
pub fn mul<const R: usize, const K: usize, const C: usize>(
    a: &Mat<R, K>,
    b: &Mat<K, C>,
) -> Mat<R, C> {
    let mut out = zeros::<R, C>();
    for (i, row) in out.iter_mut().enumerate() {
        for (k, &aik) in a[i].iter().enumerate() {
            if aik != 0.0 {
                for (o, &bkj) in row.iter_mut().zip(&b[k]) {
                    *o += aik * bkj;
                }
            }
        }
    }
    out
}

/// `a · b` for dense `a`: no test for zeros, so the loops vectorise. The
/// same sums as [`mul`] (a skipped zero term adds ±0).
pub fn mul_dense<const R: usize, const K: usize, const C: usize>(
    a: &Mat<R, K>,
    b: &Mat<K, C>,
) -> Mat<R, C> {
    let mut out = zeros::<R, C>();
    for (row, ai) in out.iter_mut().zip(a) {
        for (&aik, bk) in ai.iter().zip(b) {
            for (o, &bkj) in row.iter_mut().zip(bk) {
                *o += aik * bkj;
            }
        }
    }
    out
}

/// `a · bᵀ`.
pub fn mul_transposed<const R: usize, const K: usize, const C: usize>(
    a: &Mat<R, K>,
    b: &Mat<C, K>,
) -> Mat<R, C> {
    let mut out = zeros::<R, C>();
    for (i, row) in out.iter_mut().enumerate() {
        for (j, o) in row.iter_mut().enumerate() {
            *o = a[i].iter().zip(&b[j]).map(|(x, y)| x * y).sum();
        }
    }
    out
}

pub fn transpose<const R: usize, const C: usize>(a: &Mat<R, C>) -> Mat<C, R> {
    let mut out = zeros::<C, R>();
    for (i, row) in a.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            out[j][i] = v;
        }
    }
    out
}

/// `a · x`.
pub fn mul_vec<const R: usize, const C: usize>(a: &Mat<R, C>, x: &[f64; C]) -> [f64; R] {
    let mut out = [0.0; R];
    for (o, row) in out.iter_mut().zip(a) {
        *o = row.iter().zip(x).map(|(p, q)| p * q).sum();
    }
    out
}

/// `(a + aᵀ) / 2`: removes the rounding asymmetry a covariance picks up.
pub fn symmetrize<const N: usize>(a: &mut Mat<N, N>) {
    for i in 0..N {
        for j in 0..i {
            let m = 0.5 * (a[i][j] + a[j][i]);
            a[i][j] = m;
            a[j][i] = m;
        }
    }
}

/// Lower Cholesky factor `L` with `a = L Lᵀ`, or `None` if `a` is not
/// (numerically) symmetric positive definite.
pub fn cholesky<const N: usize>(a: &Mat<N, N>) -> Option<Mat<N, N>> {
    let mut l = zeros::<N, N>();
    for i in 0..N {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = a[i][i] - s;
                if !(d > 0.0 && d.is_finite()) {
                    return None;
                }
                l[i][i] = libm::sqrt(d);
            } else {
                l[i][j] = (a[i][j] - s) / l[j][j];
            }
        }
    }
    Some(l)
}

/// Solves `L Lᵀ X = B` for `X` given the Cholesky factor `L`. Row-oriented
/// (each step updates a whole row of X), so the inner loop runs over the
/// contiguous columns of B.
pub fn cholesky_solve<const N: usize, const C: usize>(l: &Mat<N, N>, b: &Mat<N, C>) -> Mat<N, C> {
    let mut x = *b;
    // Forward: L Y = B.
    for i in 0..N {
        for k in 0..i {
            let lik = l[i][k];
            if lik != 0.0 {
                let xk = x[k];
                for (xi, xkc) in x[i].iter_mut().zip(&xk) {
                    *xi -= lik * xkc;
                }
            }
        }
        let inv = 1.0 / l[i][i];
        x[i].iter_mut().for_each(|v| *v *= inv);
    }
    // Backward: Lᵀ X = Y.
    for i in (0..N).rev() {
        for k in i + 1..N {
            let lki = l[k][i];
            if lki != 0.0 {
                let xk = x[k];
                for (xi, xkc) in x[i].iter_mut().zip(&xk) {
                    *xi -= lki * xkc;
                }
            }
        }
        let inv = 1.0 / l[i][i];
        x[i].iter_mut().for_each(|v| *v *= inv);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_hand_computed_system() {
        // [[4, 2], [2, 3]] = L Lᵀ with L = [[2, 0], [1, √2]];
        // [[4, 2], [2, 3]] x = [2, 5] has x = [-0.5, 2].
        let a = [[4.0, 2.0], [2.0, 3.0]];
        let l = cholesky(&a).unwrap();
        assert!((l[0][0] - 2.0).abs() < 1e-15 && (l[1][0] - 1.0).abs() < 1e-15);
        assert!((l[1][1] - core::f64::consts::SQRT_2).abs() < 1e-15);
        let x = cholesky_solve(&l, &[[2.0], [5.0]]);
        assert!((x[0][0] + 0.5).abs() < 1e-14 && (x[1][0] - 2.0).abs() < 1e-14);
        assert!(cholesky(&[[1.0, 2.0], [2.0, 1.0]]).is_none());
    }

    #[test]
    fn products_match_their_definitions() {
        let a = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
        let b = [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]];
        assert_eq!(mul(&a, &b), [[4.0, 5.0], [10.0, 11.0]]);
        assert_eq!(mul_transposed(&a, &a), [[14.0, 32.0], [32.0, 77.0]]);
        assert_eq!(transpose(&b), [[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]);
        assert_eq!(mul_vec(&a, &[1.0, 1.0, 1.0]), [6.0, 15.0]);
        assert_eq!(mul(&identity::<2>(), &a), a);
        assert_eq!(mul_dense(&a, &b), [[4.0, 5.0], [10.0, 11.0]]);
    }
}
