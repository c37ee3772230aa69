//! QHAdam — quasi-hyperbolic Adam (Ma & Yarats 2019, "Quasi-hyperbolic
//! momentum and Adam for deep learning", ICLR), the optimiser the seed uses
//! for both calibration losses (SPEC §3, eq. 12 and 18).
//!
//! The update rule and the defaults are those of torch-optimizer's `QHAdam`
//! (the implementation the seed cites, \[28\]): `lr = 1e-3`,
//! `betas = (0.9, 0.999)`, `nus = (1.0, 1.0)`, `eps = 1e-8`. Per parameter,
//! at step t:
//!
//! ```text
//! w1 ← 1 + β1·w1            w2 ← 1 + β2·w2           (w = Σ β^i, bias correction)
//! m  ← (1 − 1/w1)·m + (1/w1)·g                       (= bias-corrected EMA of g)
//! v  ← (1 − 1/w2)·v + (1/w2)·g²
//! θ  ← θ − lr · (ν1·m + (1 − ν1)·g) / (√(ν2·v + (1 − ν2)·g²) + eps)
//! ```
//!
//! With `nus = (1, 1)` this is Adam. torch-optimizer's `weight_decay` is left
//! out on purpose: it pulls parameters toward **zero**, which for K_ω is the
//! trivial solution the seed warns about (SPEC §3.4); the gyroscope stage
//! regularises toward the identity instead.
//!
//! Written by hand (about 40 lines) because no `no_std` Rust crate provides
//! QHAdam for a fixed-size parameter array.

use crate::error::CoreError;

/// QHAdam hyper-parameters (torch-optimizer's names and defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct QhadamSettings {
    /// Learning rate α; Adam-family steps are at most about `lr` per parameter.
    pub lr: f64,
    /// EMA factor of the gradient, β1 ∈ [0, 1).
    pub beta1: f64,
    /// EMA factor of the squared gradient, β2 ∈ [0, 1).
    pub beta2: f64,
    /// Immediate discount ν1 ∈ [0, 1] (1 = Adam's momentum).
    pub nu1: f64,
    /// Immediate discount ν2 ∈ [0, 1] (1 = Adam's second moment).
    pub nu2: f64,
    /// Added to the denominator, eps ≥ 0.
    pub eps: f64,
}

impl Default for QhadamSettings {
    fn default() -> Self {
        QhadamSettings {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            nu1: 1.0,
            nu2: 1.0,
            eps: 1e-8,
        }
    }
}

impl QhadamSettings {
    /// Checks the ranges torch-optimizer checks (and that ν lie in [0, 1]).
    pub fn validate(&self) -> Result<(), CoreError> {
        let check = |name: &'static str, v: f64, ok: bool, range: &'static str| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(CoreError::setting_with(name, "must be ", &[]).then(&[range, ", got {}"], &[v]))
            }
        };
        check("qhadam.lr", self.lr, self.lr > 0.0, "> 0")?;
        check(
            "qhadam.beta1",
            self.beta1,
            (0.0..1.0).contains(&self.beta1),
            "in [0, 1)",
        )?;
        check(
            "qhadam.beta2",
            self.beta2,
            (0.0..1.0).contains(&self.beta2),
            "in [0, 1)",
        )?;
        check(
            "qhadam.nu1",
            self.nu1,
            (0.0..=1.0).contains(&self.nu1),
            "in [0, 1]",
        )?;
        check(
            "qhadam.nu2",
            self.nu2,
            (0.0..=1.0).contains(&self.nu2),
            "in [0, 1]",
        )?;
        check("qhadam.eps", self.eps, self.eps >= 0.0, ">= 0")
    }
}

/// Optimiser state for `N` parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Qhadam<const N: usize> {
    settings: QhadamSettings,
    beta1_weight: f64,
    beta2_weight: f64,
    exp_avg: [f64; N],
    exp_avg_sq: [f64; N],
}

impl<const N: usize> Qhadam<N> {
    /// A fresh optimiser (no steps taken yet).
    pub fn new(settings: &QhadamSettings) -> Result<Self, CoreError> {
        settings.validate()?;
        Ok(Qhadam {
            settings: *settings,
            beta1_weight: 0.0,
            beta2_weight: 0.0,
            exp_avg: [0.0; N],
            exp_avg_sq: [0.0; N],
        })
    }

    /// One QHAdam step on `params` with gradient `grad` (module docs).
    pub fn step(&mut self, params: &mut [f64; N], grad: &[f64; N]) {
        let s = &self.settings;
        self.beta1_weight = 1.0 + s.beta1 * self.beta1_weight;
        self.beta2_weight = 1.0 + s.beta2 * self.beta2_weight;
        let beta1_adj = 1.0 - 1.0 / self.beta1_weight;
        let beta2_adj = 1.0 - 1.0 / self.beta2_weight;
        for i in 0..N {
            let g = grad[i];
            let g_sq = g * g;
            self.exp_avg[i] = self.exp_avg[i] * beta1_adj + (1.0 - beta1_adj) * g;
            self.exp_avg_sq[i] = self.exp_avg_sq[i] * beta2_adj + (1.0 - beta2_adj) * g_sq;
            let avg_grad = s.nu1 * self.exp_avg[i] + (1.0 - s.nu1) * g;
            let avg_grad_rms =
                libm::sqrt(s.nu2 * self.exp_avg_sq[i] + (1.0 - s.nu2) * g_sq) + s.eps;
            params[i] -= s.lr * avg_grad / avg_grad_rms;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's form (Ma & Yarats 2019, Algorithm "QHAdam" with bias
    /// correction): g ← β1 g + (1−β1)∇, ĝ = g/(1−β1^t), same for s, then
    /// θ ← θ − α (ν1 ĝ + (1−ν1)∇)/(√(ν2 ŝ + (1−ν2)∇²) + ε). torch-optimizer's
    /// weight trick must equal it to rounding.
    #[test]
    fn matches_the_papers_bias_corrected_form() {
        let settings = QhadamSettings {
            lr: 0.01,
            beta1: 0.8,
            beta2: 0.99,
            nu1: 0.7,
            nu2: 0.9,
            eps: 1e-8,
        };
        let mut opt = Qhadam::<2>::new(&settings).unwrap();
        let mut theta = [0.5, -1.0];
        let (mut g, mut s) = ([0.0; 2], [0.0; 2]);
        let mut reference = theta;
        for t in 1..=60 {
            // Gradient of a simple quadratic plus a deterministic wobble.
            let grad = [2.0 * theta[0] + libm::sin(t as f64), -3.0 * theta[1]];
            let grad_ref = [
                2.0 * reference[0] + libm::sin(t as f64),
                -3.0 * reference[1],
            ];
            opt.step(&mut theta, &grad);
            for i in 0..2 {
                let d = grad_ref[i];
                g[i] = settings.beta1 * g[i] + (1.0 - settings.beta1) * d;
                s[i] = settings.beta2 * s[i] + (1.0 - settings.beta2) * d * d;
                let g_hat = g[i] / (1.0 - libm::pow(settings.beta1, t as f64));
                let s_hat = s[i] / (1.0 - libm::pow(settings.beta2, t as f64));
                let num = settings.nu1 * g_hat + (1.0 - settings.nu1) * d;
                let den =
                    libm::sqrt(settings.nu2 * s_hat + (1.0 - settings.nu2) * d * d) + settings.eps;
                reference[i] -= settings.lr * num / den;
            }
            for i in 0..2 {
                // Two algebraically equal recursions: only rounding differs.
                assert!(
                    (theta[i] - reference[i]).abs() < 1e-12,
                    "step {t}: {theta:?} vs {reference:?}"
                );
            }
        }
    }

    #[test]
    fn first_step_is_lr_times_the_gradient_sign() {
        // At t = 1 the bias-corrected moments are g and g², so the step is
        // −lr·g/(|g| + eps): −lr·sign(g) up to eps/|g|.
        let mut opt = Qhadam::<3>::new(&QhadamSettings::default()).unwrap();
        let mut p = [0.0; 3];
        opt.step(&mut p, &[4.0, -0.5, 0.0]);
        assert!((p[0] + 1e-3 * 4.0 / (4.0 + 1e-8)).abs() < 1e-18);
        assert!((p[1] - 1e-3 * 0.5 / (0.5 + 1e-8)).abs() < 1e-18);
        assert_eq!(p[2], 0.0);
    }

    #[test]
    fn bad_settings_are_named() {
        let s = QhadamSettings {
            beta2: 1.0,
            ..QhadamSettings::default()
        };
        assert!(matches!(
            Qhadam::<1>::new(&s),
            Err(CoreError::InvalidSetting {
                name: "qhadam.beta2",
                ..
            })
        ));
    }
}
