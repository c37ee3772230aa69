//! The 9-parameter least-squares steps both pose fits take
//! ([`super::multipose`]'s accelerometer model, [`super::pose_gyroscope`]'s
//! K_ω): the normal equations, their solve and the parameters' dilution.
//! Written by hand: a fixed 9 × 9 system in `no_std` (the core's only
//! linear algebra crate, nalgebra, is a dev-dependency).

/// `JᵀJ` and `Jᵀr`.
pub(crate) fn normal_equations(r: &[f64], jac: &[[f64; 9]]) -> ([[f64; 9]; 9], [f64; 9]) {
    let mut a = [[0.0; 9]; 9];
    let mut g = [0.0; 9];
    for (row, &ri) in jac.iter().zip(r) {
        for i in 0..9 {
            g[i] += row[i] * ri;
            for j in 0..9 {
                a[i][j] += row[i] * row[j];
            }
        }
    }
    (a, g)
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting; `None`
/// when `a` is singular to working precision (relative pivot ≤ 1e-12).
pub(crate) fn solve(mut a: [[f64; 9]; 9], mut b: [f64; 9]) -> Option<[f64; 9]> {
    let scale = a
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0f64, |m, &x| m.max(libm::fabs(x)));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for c in 0..9 {
        let p = (c..9).max_by(|&i, &j| libm::fabs(a[i][c]).total_cmp(&libm::fabs(a[j][c])))?;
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
    let mut x = [0.0; 9];
    for i in (0..9).rev() {
        let s: f64 = (i + 1..9).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    Some(x)
}

/// The standard error of each free parameter per unit error of a pose
/// mean's length (`√((JᵀJ)⁻¹)_jj`, frozen parameters 0), or `None` when
/// the free parameters are not determined at all.
pub(crate) fn dilution(jtj: &[[f64; 9]; 9], free: &[bool; 9]) -> Option<[f64; 9]> {
    let mut a = *jtj;
    for i in 0..9 {
        if !free[i] {
            a[i] = [0.0; 9];
            a[i][i] = 1.0;
        }
    }
    let mut out = [0.0; 9];
    for j in (0..9).filter(|&j| free[j]) {
        let mut e = [0.0; 9];
        e[j] = 1.0;
        let col = solve(a, e)?;
        if !(col[j] >= 0.0 && col[j].is_finite()) {
            return None;
        }
        out[j] = libm::sqrt(col[j]);
    }
    Some(out)
}
