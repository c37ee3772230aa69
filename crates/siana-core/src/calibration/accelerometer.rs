//! Accelerometer characteristic matrix K_A from one standing rest (SPEC §3.3,
//! seed eq. 12).
//!
//! # Windows
//!
//! The rest of N samples is split into [`WINDOW_COUNT`] = 10 equal windows
//! that overlap by [`WINDOW_OVERLAP`] = 33 % and exactly cover it: 10
//! windows of length w with hop (1 − 0.33)·w span w + 9·0.67·w = 7.03·w, so
//! w = round(N / 7.03), and window i starts at round(i·(N − w)/9) (first at
//! 0, last ending at N; the overlap is 33 % to within one sample).
//! Each window is averaged → A_i, in **mG** (1000 mG = 1 g = 9.80665 m/s²).
//!
//! # Loss (eq. 12), in mG as the seed computes it
//!
//! `L(K_A) = Σ_i (‖K_A A_i‖² − ‖g‖²)² + (‖ĝ × (K_A A_i)^‖ · 10)^8`,
//! ‖g‖ = 1000 mG, ĝ = [0, 0, 1]. Its values compare with the seed's Table 3
//! (7.35e8 before, 0.065 after).
//!
//! # Which K_A
//!
//! With one orientation the A_i are (nearly) one vector Ā, and every K with
//! K Ā = ‖g‖ ĝ zeroes the loss (SPEC §3.3). The two solvers return different
//! members of that family:
//!
//! - [`AccelerometerSolver::ClosedForm`] (default) returns `K_A = s·R`, R
//!   the shortest-arc rotation taking Ā to ĝ and s = ‖g‖/‖Ā‖, Ā the mean of
//!   the ten A_i. It is the member that is a *similarity* (a rotation times
//!   a uniform scale: no shear, axes stay orthogonal and equally scaled, so
//!   motion signals are not distorted) closest to the identity: for K = s·Q,
//!   ‖sQ − I‖²_F = 3s² − 2s·tr Q + 3 with tr Q = 1 + 2 cos θ_Q, minimal when
//!   the rotation angle θ_Q is; a rotation taking Ā onto ĝ turns by at least
//!   the angle between them, and only the shortest arc turns by exactly that.
//!   (The Frobenius-closest member overall, I + (‖g‖ĝ − Ā)Āᵀ/‖Ā‖², is a
//!   shear and is deliberately not used.)
//! - [`AccelerometerSolver::Qhadam`] runs QHAdam (the seed's method) from
//!   K_A = I with the analytic gradient until L ≤ `stop_loss` or
//!   `max_iterations`; it returns whichever (generally non-similarity) matrix
//!   near I its path reaches first.
//!
//! On real data the ten window means differ by the noise and sway of the
//! rest (PyShoe: ±0.6 mG in norm), which puts a floor of order
//! Σ(2·1000 mG·δ_i)² ≈ 1e6 under the magnitude term for *every* K (even
//! non-physical ones: a least-squares fit of a free quadratic form leaves
//! ≈ 1e6). The seed's stop `L ≤ 0.1` needs the window norms to agree to
//! 5e-5 mG and is reached only on near-noise-free data. There the closed
//! form reaches the floor of the similarity family (PyShoe: 4e5–8e7), while
//! QHAdam, never stopping, spends its 50,000 steps fitting the noise: it
//! lowers L further on most trials by bending K_A (PyShoe: K_xx ended
//! anywhere in [−0.3, 12.7]) and, because in mG units the direction term is
//! tiny next to the magnitude floor, leaves gravity up to 20° off. Use it
//! only to reproduce the seed.

use super::qhadam::{Qhadam, QhadamSettings};
use crate::error::CoreError;
use crate::math::{Mat3, Vec3};
use crate::sensor::STANDARD_GRAVITY_M_S2;

/// Number of rest windows (eq. 12).
pub const WINDOW_COUNT: usize = 10;
/// Overlap of consecutive windows, fraction of the window length (eq. 12).
pub const WINDOW_OVERLAP: f64 = 0.33;
pub use super::closed_form::GRAVITY_MG;
/// Fewest rest samples: 10 windows of at least 3 samples each.
pub const MIN_REST_SAMPLES: usize = 20;

/// How K_A is solved (module docs say which member each returns).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum AccelerometerSolver {
    /// Shortest-arc rotation × length-fixing scale: the closest-to-identity
    /// similarity in the zero-loss family. One pass, no iterations.
    #[default]
    ClosedForm,
    /// The seed's QHAdam descent from the identity.
    Qhadam,
}

/// Settings of the accelerometer stage.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AccelerometerSettings {
    pub solver: AccelerometerSolver,
    /// QHAdam hyper-parameters: torch-optimizer's defaults except lr = 0.01.
    /// With lr = 1e-3 the descent stalls above the stop for tilts ≳ 10°
    /// (noise-free 0.17 rad tilt: L = 9.3 after 200,000 steps); with 0.01 it
    /// stops after 5,768 steps — the seed reports 5,770.5 on average, which
    /// suggests it used 0.01 too.
    pub qhadam: QhadamSettings,
    /// QHAdam stops once L(K_A) ≤ this (seed: 0.1, in mG⁴ units of eq. 12).
    pub stop_loss: f64,
    /// QHAdam gives up after this many steps (the seed averaged 5,770).
    pub max_iterations: usize,
}

impl Default for AccelerometerSettings {
    fn default() -> Self {
        AccelerometerSettings {
            solver: AccelerometerSolver::ClosedForm,
            qhadam: QhadamSettings {
                lr: 0.01,
                ..QhadamSettings::default()
            },
            stop_loss: 0.1,
            max_iterations: 50_000,
        }
    }
}

impl AccelerometerSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        self.qhadam.validate()?;
        if !(self.stop_loss.is_finite() && self.stop_loss >= 0.0) {
            return Err(CoreError::setting(
                "accelerometer.stop_loss",
                "must be >= 0",
            ));
        }
        Ok(())
    }
}

/// Result of the accelerometer stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelerometerFit {
    pub k_a: Mat3,
    /// L(I) on the rest windows.
    pub loss_before: f64,
    /// L(K_A) on the rest windows.
    pub loss_after: f64,
    /// QHAdam steps taken (0 for the closed form).
    pub iterations: usize,
}

/// `[start, end)` of the ten windows over a rest of `n` samples (module docs).
pub fn window_bounds(n: usize) -> [(usize, usize); WINDOW_COUNT] {
    let span = WINDOW_COUNT as f64 - (WINDOW_COUNT - 1) as f64 * WINDOW_OVERLAP;
    let w = (libm::round(n as f64 / span) as usize).clamp(1, n.max(1));
    let hop = (n - w.min(n)) as f64 / (WINDOW_COUNT - 1) as f64;
    core::array::from_fn(|i| {
        let start = libm::round(i as f64 * hop) as usize;
        (start, (start + w).min(n))
    })
}

/// The ten window means A_i of the rest accelerometer samples, in mG.
pub fn window_means_mg(rest_acc_m_s2: &[Vec3]) -> Result<[Vec3; WINDOW_COUNT], CoreError> {
    if rest_acc_m_s2.len() < MIN_REST_SAMPLES {
        return Err(CoreError::input_with(
            "the rest has {} samples; the accelerometer calibration needs at least {} \
             (10 overlapping windows)",
            &[rest_acc_m_s2.len() as f64, MIN_REST_SAMPLES as f64],
        ));
    }
    let to_mg = GRAVITY_MG / STANDARD_GRAVITY_M_S2;
    let bounds = window_bounds(rest_acc_m_s2.len());
    Ok(core::array::from_fn(|i| {
        let (a, b) = bounds[i];
        Vec3::mean(&rest_acc_m_s2[a..b]).unwrap_or(Vec3::ZERO) * to_mg
    }))
}

/// L(K_A) of eq. 12 and its gradient ∂L/∂K_A (row-major, like K_A).
///
/// With y = K A: ∂/∂K of (‖y‖² − G²)² is 4(‖y‖² − G²)·y Aᵀ; the direction
/// term is 10⁸ r⁴ with r = ‖ĝ × ŷ‖² = (y_x² + y_y²)/‖y‖², and
/// ∂r/∂y = 2[y_x, y_y, 0]/‖y‖² − 2r·y/‖y‖².
pub fn loss_and_gradient(k_a: &Mat3, means_mg: &[Vec3]) -> (f64, Mat3) {
    let g2 = GRAVITY_MG * GRAVITY_MG;
    let mut loss = 0.0;
    let mut grad = Mat3::ZERO;
    for &a in means_mg {
        let y = k_a.mul_vec(a);
        let n2 = y.norm_squared();
        if !(n2 > 0.0 && n2.is_finite()) {
            return (f64::INFINITY, Mat3::ZERO);
        }
        let e = n2 - g2;
        let r = (y.x() * y.x() + y.y() * y.y()) / n2;
        let r2 = r * r;
        loss += e * e + 1e8 * r2 * r2;
        // dL/dy for this window.
        let c = 4e8 * r2 * r;
        let dr = Vec3::new(y.x(), y.y(), 0.0) * (2.0 / n2) - y * (2.0 * r / n2);
        let dy = y * (4.0 * e) + dr * c;
        for i in 0..3 {
            for j in 0..3 {
                grad.0[i][j] += dy[i] * a[j];
            }
        }
    }
    (loss, grad)
}

/// L(K_A) of eq. 12 alone.
pub fn loss(k_a: &Mat3, means_mg: &[Vec3]) -> f64 {
    loss_and_gradient(k_a, means_mg).0
}

/// The closed form `s·R` (module docs): R takes Ā = mean A_i onto ĝ by the
/// shortest arc, and s is the least-squares scale of eq. 12's magnitude
/// term: minimising Σ (s²‖A_i‖² − ‖g‖²)² over s² gives
/// `s² = ‖g‖² Σ‖A_i‖² / Σ‖A_i‖⁴` (for equal windows this is ‖g‖/‖A‖
/// exactly; with noisy windows it is the loss-optimal similarity scale).
pub fn closed_form(means_mg: &[Vec3]) -> Result<Mat3, CoreError> {
    let a_bar = Vec3::mean(means_mg).unwrap_or(Vec3::ZERO);
    let sum2: f64 = means_mg.iter().map(|a| a.norm_squared()).sum();
    let sum4: f64 = means_mg
        .iter()
        .map(|a| a.norm_squared() * a.norm_squared())
        .sum();
    super::closed_form::closed_form_of_sums(a_bar, sum2, sum4).ok_or_else(|| {
        CoreError::input("the mean rest acceleration is zero: no gravity to calibrate against")
    })
}

/// The seed's QHAdam descent from K_A = I. Returns (K_A, loss, steps).
pub fn solve_qhadam(
    means_mg: &[Vec3],
    settings: &AccelerometerSettings,
) -> Result<(Mat3, f64, usize), CoreError> {
    let mut opt = Qhadam::<9>::new(&settings.qhadam)?;
    let mut k = Mat3::IDENTITY;
    for it in 0..settings.max_iterations {
        let (l, grad) = loss_and_gradient(&k, means_mg);
        if l <= settings.stop_loss {
            return Ok((k, l, it));
        }
        let mut p = flatten(&k);
        opt.step(&mut p, &flatten(&grad));
        k = unflatten(&p);
    }
    Ok((k, loss(&k, means_mg), settings.max_iterations))
}

/// Fits K_A on the rest samples (m/s², local frame) with the chosen solver.
pub fn fit_accelerometer(
    rest_acc_m_s2: &[Vec3],
    settings: &AccelerometerSettings,
) -> Result<AccelerometerFit, CoreError> {
    settings.validate()?;
    let means = window_means_mg(rest_acc_m_s2)?;
    let loss_before = loss(&Mat3::IDENTITY, &means);
    let (k_a, loss_after, iterations) = match settings.solver {
        AccelerometerSolver::ClosedForm => {
            let k = closed_form(&means)?;
            (k, loss(&k, &means), 0)
        }
        AccelerometerSolver::Qhadam => solve_qhadam(&means, settings)?,
    };
    Ok(AccelerometerFit {
        k_a,
        loss_before,
        loss_after,
        iterations,
    })
}

pub(crate) fn flatten(m: &Mat3) -> [f64; 9] {
    core::array::from_fn(|i| m.0[i / 3][i % 3])
}

pub(crate) fn unflatten(p: &[f64; 9]) -> Mat3 {
    Mat3(core::array::from_fn(|i| {
        core::array::from_fn(|j| p[3 * i + j])
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_cover_the_rest_with_a_third_overlap() {
        for n in [20usize, 100, 703, 4000, 4001] {
            let b = window_bounds(n);
            assert_eq!(b[0].0, 0);
            assert_eq!(b[WINDOW_COUNT - 1].1, n, "n = {n}");
            let w = b[0].1 - b[0].0;
            for &(s, e) in &b {
                assert_eq!(e - s, w, "equal windows, n = {n}");
            }
            // Overlap 33 % to within one sample of rounding on each side.
            let overlap = (b[0].1 - b[1].0) as f64;
            assert!(
                (overlap - WINDOW_OVERLAP * w as f64).abs() <= 1.5,
                "n = {n}: {overlap} of {w}"
            );
        }
        // 4000 samples (10 s at 400 Hz): w = round(4000/7.03) = 569.
        assert_eq!(window_bounds(4000)[0], (0, 569));
    }

    #[test]
    fn gradient_matches_central_differences() {
        let means: [Vec3; 3] = [
            Vec3::new(120.0, -80.0, 985.0),
            Vec3::new(118.0, -79.0, 986.5),
            Vec3::new(30.0, 400.0, 920.0),
        ];
        let k = Mat3([[1.01, 0.02, -0.01], [0.0, 0.99, 0.03], [0.01, -0.02, 1.0]]);
        let (_, grad) = loss_and_gradient(&k, &means);
        for i in 0..3 {
            for j in 0..3 {
                let h = 1e-7;
                let (mut kp, mut km) = (k, k);
                kp.0[i][j] += h;
                km.0[i][j] -= h;
                let fd = (loss(&kp, &means) - loss(&km, &means)) / (2.0 * h);
                // Central differences: truncation O(h²·L''') and rounding
                // O(ε·L/h) ≈ 1e-16·1e10/1e-7 — relative 1e-6 is ample.
                assert!(
                    (fd - grad.0[i][j]).abs() <= 1e-6 * grad.0[i][j].abs().max(1.0),
                    "{i}{j}: {fd} vs {}",
                    grad.0[i][j]
                );
            }
        }
    }
}
