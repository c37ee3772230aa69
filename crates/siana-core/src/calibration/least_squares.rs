//! The least-squares steps of the fits with a fixed number `N` of
//! parameters (both pose fits' 9: [`super::multipose`]'s accelerometer
//! model, [`super::pose_gyroscope`]'s K_ω; [`super::gait_offset_closure`]'s
//! 10): the normal equations, their solve and the parameters' dilution.
//! Written by hand: a fixed N × N system in `no_std` (the core's only
//! linear algebra crate, nalgebra, is a dev-dependency).

/// `JᵀJ` and `Jᵀr`.
pub(crate) fn normal_equations<const N: usize>(
    r: &[f64],
    jac: &[[f64; N]],
) -> ([[f64; N]; N], [f64; N]) {
    let mut a = [[0.0; N]; N];
    let mut g = [0.0; N];
    for (row, &ri) in jac.iter().zip(r) {
        for i in 0..N {
            g[i] += row[i] * ri;
            for j in 0..N {
                a[i][j] += row[i] * row[j];
            }
        }
    }
    (a, g)
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting; `None`
/// when `a` is singular to working precision (relative pivot ≤ 1e-12).
pub(crate) fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    let scale = a
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0f64, |m, &x| m.max(libm::fabs(x)));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for c in 0..N {
        let p = (c..N).max_by(|&i, &j| libm::fabs(a[i][c]).total_cmp(&libm::fabs(a[j][c])))?;
        let pivot = libm::fabs(a[p][c]);
        if pivot.is_nan() || pivot <= 1e-12 * scale {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        let row_c = a[c];
        for (i, row) in a.iter_mut().enumerate().skip(c + 1) {
            let f = row[c] / row_c[c];
            for (x, &y) in row[c..].iter_mut().zip(&row_c[c..]) {
                *x -= f * y;
            }
            b[i] -= f * b[c];
        }
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        let s: f64 = (i + 1..N).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    Some(x)
}

/// The standard error of each free parameter per unit error of a pose
/// mean's length (`√((JᵀJ)⁻¹)_jj`, frozen parameters 0), or `None` when
/// the free parameters are not determined at all.
pub(crate) fn dilution<const N: usize>(jtj: &[[f64; N]; N], free: &[bool; N]) -> Option<[f64; N]> {
    let mut a = *jtj;
    for i in 0..N {
        if !free[i] {
            a[i] = [0.0; N];
            a[i][i] = 1.0;
        }
    }
    let mut out = [0.0; N];
    for j in (0..N).filter(|&j| free[j]) {
        let mut e = [0.0; N];
        e[j] = 1.0;
        let col = solve(a, e)?;
        if !(col[j] >= 0.0 && col[j].is_finite()) {
            return None;
        }
        out[j] = libm::sqrt(col[j]);
    }
    Some(out)
}
