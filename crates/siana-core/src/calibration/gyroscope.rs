//! Gyroscope static bias and characteristic matrix K_ω from one standing
//! rest (SPEC §3.4, seed eq. 13–18).
//!
//! - Bias b = mean ω over the rest.
//! - m = 100 windows drawn with a seeded Xoshiro256++: length k uniform in
//!   [10, 100] samples (capped at the rest length − 1), start s uniform so
//!   that sample s + k is still in the rest.
//! - ψ (eq. 13–16): from q_0 = I, `q_{i+1} = normalise(q_i + Δt·½ q_i ⊗
//!   [0, K_ω ω_{s+i}])` for i = 0..k; A_k = q_k ⊗ Â_{s+k} ⊗ q_k* (eq. 17).
//! - `L(K_ω) = Σ (‖Â_s × A_k‖·10)^8` (eq. 18), dimensionless; stop at
//!   L ≤ 100.
//!
//! # Guard against the trivial solution
//!
//! K_ω = 0 zeroes L at rest, and after bias removal a resting gyro reads only
//! noise, so rest data barely determine K_ω (SPEC §3.4). Three guards keep it
//! a sensible sensor correction:
//!
//! 1. QHAdam **starts at K_ω = I** and stops as soon as the seed's L ≤ 100
//!    (often at step 0: after bias removal the PyShoe rests score ≪ 1).
//! 2. It descends `L(K_ω) + λ‖K_ω − I‖²_F`, a **regulariser toward I**
//!    (not torch's weight decay, which pulls toward 0). Default λ =
//!    stop_loss / r² = 1e4: moving to the edge of the trust region below
//!    costs as much as the whole stop loss.
//! 3. After every step K_ω is **projected onto ‖K_ω − I‖_F ≤ r** (default
//!    r = 0.1: MEMS gyro scale, cross-axis and misalignment errors are a few
//!    per cent per element, and K = 0 lies at √3 ≈ 1.73). QHAdam's steps are
//!    themselves bounded by about `lr` = 1e-3 per element.
//!
//! The gradient is exact and cheap: since ‖q_i‖ = 1,
//! `normalise(q_i ⊗ h_i) = q_i ⊗ ĥ_i` with h_i = [1, (Δt/2) K_ω ω_i], so
//! q_k = ĥ_0 ⊗ … ⊗ ĥ_{k−1} and reverse-mode differentiation needs only the
//! prefix products and one backward sweep (≈ 3 quaternion products a sample).

#[cfg(feature = "alloc")]
use alloc::vec::Vec;

use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::accelerometer::{flatten, unflatten};
use super::qhadam::{Qhadam, QhadamSettings};
use crate::error::CoreError;
use crate::math::{Mat3, Quat, Vec3};

/// Settings of the gyroscope stage (defaults: the seed's values + guards).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GyroscopeSettings {
    /// m, number of random windows (seed: 100).
    pub window_count: usize,
    /// Shortest window k, samples (seed: 10).
    pub window_min_samples: usize,
    /// Longest window k, samples (seed: 100).
    pub window_max_samples: usize,
    /// Seed of the window draw: same input and seed → same bits.
    pub seed: u64,
    pub qhadam: QhadamSettings,
    /// Stop once L(K_ω) ≤ this (seed: 100).
    pub stop_loss: f64,
    /// QHAdam gives up after this many steps (the seed averaged 162).
    pub max_iterations: usize,
    /// λ of the regulariser λ‖K_ω − I‖²_F.
    pub regularisation: f64,
    /// Trust-region radius r: ‖K_ω − I‖_F ≤ r.
    pub max_distance_from_identity: f64,
}

impl Default for GyroscopeSettings {
    fn default() -> Self {
        GyroscopeSettings {
            window_count: 100,
            window_min_samples: 10,
            window_max_samples: 100,
            seed: 0x5EED_51A4A,
            qhadam: QhadamSettings::default(),
            stop_loss: 100.0,
            max_iterations: 1000,
            regularisation: 1e4,
            max_distance_from_identity: 0.1,
        }
    }
}

impl GyroscopeSettings {
    pub fn validate(&self) -> Result<(), CoreError> {
        self.qhadam.validate()?;
        if self.window_count == 0 {
            return Err(CoreError::setting(
                "gyroscope.window_count",
                "must be at least 1",
            ));
        }
        if self.window_min_samples == 0 || self.window_max_samples < self.window_min_samples {
            return Err(CoreError::setting(
                "gyroscope.window_max_samples",
                "windows need 1 <= window_min_samples <= window_max_samples",
            ));
        }
        let nonneg = [
            ("gyroscope.stop_loss", self.stop_loss),
            ("gyroscope.regularisation", self.regularisation),
            (
                "gyroscope.max_distance_from_identity",
                self.max_distance_from_identity,
            ),
        ];
        for (name, v) in nonneg {
            // +∞ is allowed for the radius (no trust region).
            if v.is_nan()
                || v < 0.0
                || (v.is_infinite() && name != "gyroscope.max_distance_from_identity")
            {
                return Err(CoreError::setting_with(
                    name,
                    "must be a number >= 0, got {}",
                    &[v],
                ));
            }
        }
        Ok(())
    }
}

/// One window of eq. 13–18: samples `[start, start + len]` of the rest (the
/// accelerometer is read at both ends, the gyro on `[start, start + len)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GyroWindow {
    pub start: usize,
    pub len: usize,
}

/// Unbiased uniform integer in `[0, n)` (Lemire's multiply-and-reject).
/// Hand-written rather than taken from `rand`: it is six lines, and `rand`'s
/// range algorithm may change between its versions, which would silently
/// change which windows a seed draws (and so the calibration's bits).
fn uniform_below(rng: &mut Xoshiro256PlusPlus, n: u64) -> u64 {
    let threshold = n.wrapping_neg() % n;
    loop {
        let m = (rng.next_u64() as u128) * (n as u128);
        if (m as u64) >= threshold {
            return (m >> 64) as u64;
        }
    }
}

/// Draws the m windows over a rest of `rest_len` samples.
pub fn draw_windows(
    rest_len: usize,
    settings: &GyroscopeSettings,
) -> Result<Vec<GyroWindow>, CoreError> {
    let k_min = settings.window_min_samples;
    if rest_len < k_min + 1 {
        return Err(CoreError::input_with(
            "the rest has {} samples; the gyroscope calibration needs at least {} (one window of \
             {} samples plus its end sample)",
            &[rest_len as f64, (k_min + 1) as f64, k_min as f64],
        ));
    }
    let k_max = settings.window_max_samples.min(rest_len - 1);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(settings.seed);
    Ok((0..settings.window_count)
        .map(|_| {
            let len = k_min + uniform_below(&mut rng, (k_max - k_min + 1) as u64) as usize;
            let start = uniform_below(&mut rng, (rest_len - len) as u64) as usize;
            GyroWindow { start, len }
        })
        .collect())
}

/// Static bias b: mean ω over the rest, rad/s.
pub fn static_bias(rest_gyr_rad_s: &[Vec3]) -> Result<Vec3, CoreError> {
    Vec3::mean(rest_gyr_rad_s).ok_or_else(|| CoreError::input("the rest period is empty"))
}

/// L(K_ω) of eq. 18 and, if `want_grad`, ∂L/∂K_ω.
///
/// `gyr` (rad/s) and `acc` (any units, only directions matter) are the rest
/// samples the windows index. Per window, with G = ∂t/∂v of the term
/// t = 10⁸ (‖Â_s × v‖²)⁴, v = q_k â q_k*: g_q = 2 [0, G] ⊗ q_k ⊗ [0, −â];
/// the adjoint of ĥ_i ↦ P_i ⊗ ĥ_i ⊗ S_i is P_i* ⊗ · ⊗ S_i* (unit P, S).
pub fn loss_and_gradient(
    k_omega: &Mat3,
    gyr: &[Vec3],
    acc: &[Vec3],
    windows: &[GyroWindow],
    dt_s: f64,
    want_grad: bool,
) -> (f64, Mat3) {
    let c = 0.5 * dt_s;
    let mut loss = 0.0;
    let mut grad = Mat3::ZERO;
    let mut prefix: Vec<Quat> = Vec::new();
    for w in windows {
        let end = w.start + w.len;
        let (Some(a0), Some(ak), Some(omega)) = (
            acc.get(w.start).and_then(|a| a.normalized()),
            acc.get(end).and_then(|a| a.normalized()),
            gyr.get(w.start..end),
        ) else {
            // Outside the data, or a zero acceleration with no direction to
            // compare: the window contributes nothing.
            continue;
        };
        // Forward: q_{i+1} = normalise(q_i + Δt·½ q_i ⊗ [0, K ω_i]) (eq. 16).
        prefix.clear();
        let mut q = Quat::IDENTITY;
        for &wi in omega {
            prefix.push(q);
            let u = k_omega.mul_vec(wi);
            q = q.add(q.mul(Quat::pure(u)).scale(c)).normalized();
        }
        let v = q.rotate(ak);
        let cr = a0.cross(v);
        let s = cr.norm_squared();
        loss += 1e8 * s * s * s * s;
        if !want_grad || s == 0.0 {
            continue;
        }
        // Backward sweep.
        let g_v = cr.cross(a0) * (8e8 * s * s * s);
        let g_q = Quat::pure(g_v).mul(q).mul(Quat::pure(-ak)).scale(2.0);
        let mut suffix = Quat::IDENTITY; // S_i = ĥ_{i+1} ⊗ … ⊗ ĥ_{k−1}
        for (i, &wi) in omega.iter().enumerate().rev() {
            let u = k_omega.mul_vec(wi);
            let n = libm::sqrt(1.0 + c * c * u.norm_squared());
            let h_hat = Quat::new(1.0 / n, c * u.x() / n, c * u.y() / n, c * u.z() / n);
            let g_h = prefix[i].conjugate().mul(g_q).mul(suffix.conjugate());
            let g_hv = g_h.vector();
            // ∂t/∂u through ĥ = [1, c u]/√(1 + c²‖u‖²).
            let g_u = g_hv * (c / n) - u * ((c * c / (n * n * n)) * (g_h.w() + c * g_hv.dot(u)));
            for r in 0..3 {
                for col in 0..3 {
                    grad.0[r][col] += g_u[r] * wi[col];
                }
            }
            suffix = h_hat.mul(suffix);
        }
    }
    (loss, grad)
}

/// Result of the K_ω descent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KOmegaFit {
    pub k_omega: Mat3,
    /// L(K_ω) at the returned K_ω (without the regulariser).
    pub loss: f64,
    /// QHAdam steps taken.
    pub iterations: usize,
}

/// Guarded QHAdam descent of L(K_ω) from K_ω = I (module docs). `gyr` must
/// already have the bias removed; `acc` should be K_A-calibrated.
pub fn fit_k_omega(
    gyr: &[Vec3],
    acc: &[Vec3],
    windows: &[GyroWindow],
    dt_s: f64,
    settings: &GyroscopeSettings,
) -> Result<KOmegaFit, CoreError> {
    settings.validate()?;
    if let Some(w) = windows
        .iter()
        .find(|w| w.start + w.len >= acc.len().min(gyr.len() + 1))
    {
        return Err(CoreError::input_with(
            "gyroscope window GyroWindow { start: {}, len: {} } runs past the rest",
            &[w.start as f64, w.len as f64],
        ));
    }
    // Usual case at rest: L(I) is already under the stop. Check it without
    // the gradient (a third of the cost of a gradient pass).
    let (l_identity, _) = loss_and_gradient(&Mat3::IDENTITY, gyr, acc, windows, dt_s, false);
    if l_identity <= settings.stop_loss || settings.max_iterations == 0 {
        return Ok(KOmegaFit {
            k_omega: Mat3::IDENTITY,
            loss: l_identity,
            iterations: 0,
        });
    }
    let mut opt = Qhadam::<9>::new(&settings.qhadam)?;
    let mut k = Mat3::IDENTITY;
    for it in 0..settings.max_iterations {
        let (l, g) = loss_and_gradient(&k, gyr, acc, windows, dt_s, true);
        if l <= settings.stop_loss {
            return Ok(KOmegaFit {
                k_omega: k,
                loss: l,
                iterations: it,
            });
        }
        let mut grad = flatten(&g);
        let mut p = flatten(&k);
        let id = flatten(&Mat3::IDENTITY);
        for i in 0..9 {
            grad[i] += 2.0 * settings.regularisation * (p[i] - id[i]);
        }
        opt.step(&mut p, &grad);
        // Trust region: project onto ‖K − I‖_F ≤ r.
        let dist = libm::sqrt((0..9).map(|i| (p[i] - id[i]) * (p[i] - id[i])).sum::<f64>());
        if dist > settings.max_distance_from_identity {
            let f = settings.max_distance_from_identity / dist;
            for i in 0..9 {
                p[i] = id[i] + (p[i] - id[i]) * f;
            }
        }
        k = unflatten(&p);
    }
    let (l, _) = loss_and_gradient(&k, gyr, acc, windows, dt_s, false);
    Ok(KOmegaFit {
        k_omega: k,
        loss: l,
        iterations: settings.max_iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_are_seeded_in_range_and_uniform() {
        let s = GyroscopeSettings::default();
        let a = draw_windows(2000, &s).unwrap();
        assert_eq!(
            a,
            draw_windows(2000, &s).unwrap(),
            "same seed, same windows"
        );
        let other = GyroscopeSettings { seed: 7, ..s };
        assert_ne!(a, draw_windows(2000, &other).unwrap());
        for w in &a {
            assert!(
                (10..=100).contains(&w.len) && w.start + w.len < 2000,
                "{w:?}"
            );
        }
        // A short rest caps k at rest_len − 1.
        for w in draw_windows(40, &s).unwrap() {
            assert!(w.len <= 39 && w.start + w.len < 40, "{w:?}");
        }
        assert!(draw_windows(10, &s).is_err());
        // Lemire sampling is unbiased: 91 outcomes, 91 000 draws, each count
        // ~ Binomial(91000, 1/91): mean 1000, sd ≈ 31.4; ±6 sd bounds.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut counts = [0u32; 91];
        for _ in 0..91_000 {
            counts[uniform_below(&mut rng, 91) as usize] += 1;
        }
        assert!(
            counts.iter().all(|&c| (812..=1188).contains(&c)),
            "{counts:?}"
        );
    }

    #[test]
    fn gradient_matches_central_differences() {
        // A slowly rotating gyro against a fixed accelerometer: L is large
        // enough for the difference quotient to be well resolved.
        let n = 300;
        let gyr: Vec<Vec3> = (0..n)
            .map(|i| {
                let t = i as f64 * 0.01;
                Vec3::new(
                    0.8 * libm::sin(3.0 * t),
                    0.5 + 0.3 * libm::cos(5.0 * t),
                    0.2,
                )
            })
            .collect();
        let acc: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(0.01 * (i % 7) as f64, 0.2, 9.8))
            .collect();
        let windows = draw_windows(n, &GyroscopeSettings::default()).unwrap();
        let k = Mat3([[1.02, 0.01, -0.03], [0.02, 0.97, 0.01], [-0.01, 0.04, 1.01]]);
        let (l, grad) = loss_and_gradient(&k, &gyr, &acc, &windows, 0.01, true);
        assert!(l > 1.0);
        for i in 0..3 {
            for j in 0..3 {
                let h = 1e-6;
                let (mut kp, mut km) = (k, k);
                kp.0[i][j] += h;
                km.0[i][j] -= h;
                let lp = loss_and_gradient(&kp, &gyr, &acc, &windows, 0.01, false).0;
                let lm = loss_and_gradient(&km, &gyr, &acc, &windows, 0.01, false).0;
                let fd = (lp - lm) / (2.0 * h);
                // Truncation O(h²) and rounding O(ε L / h): relative 1e-5 of
                // the largest gradient element is ample.
                let scale = grad.0.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(
                    (fd - grad.0[i][j]).abs() <= 1e-5 * scale,
                    "{i}{j}: {fd} vs {}",
                    grad.0[i][j]
                );
            }
        }
    }
}
