//! The stance's zero-velocity tilt update in closed form: the streaming
//! driver's form of the batch filter's tilt correction at every stance
//! (the velocity–tilt cross-covariance of [`eskf`](crate::strides::eskf)),
//! taken once per stance instead of per sample.
//!
//! A tilt error δθ (global frame: the attitude turns the true specific
//! force `f` into `f + δθ × f`) leaks gravity into the strapdown velocity,
//! `δv' = g δθ × ẑ`. Per horizontal axis that is a two-state model, the
//! velocity error δv and the tilt component s that feeds it (`δv' = g s`):
//! s starts at the swing's first pin a′ with variance σ₀², walks with the
//! gyroscope's σ_ω and turns at its bias error σ_b ([`TiltPrior`]), and a
//! clipped run `l` s before the closing pin b′ adds the variance σ_c² of
//! the rotation it can have lost. Over the `T` s from a′ to b′
//! (`δv(a′) = 0`, the previous stance's pin):
//!
//! - `P_θθ = σ₀² + σ_ω² T + σ_b² T² + σ_c²`
//! - `P_vθ = g (σ₀² T + σ_ω² T²/2 + σ_b² T³/2 + σ_c² l)`
//! - `P_vv = W + g² (σ₀² T² + σ_ω² T³/3 + σ_b² T⁴/4 + σ_c² l²)`, with `W`
//!   the accelerometer's random walk (the readout's `pinned_var`).
//!
//! The velocity left at b′, `z = v(b′) − v(a′)`, measures δv with the
//! variance `R` of what the two pins are not at rest (below); the Kalman
//! update gives the tilt `ŝ = P_vθ / (P_vv + R) z`, so `δθ̂ = K ẑ × z`, and
//! the tilt's variance after it, `P_θθ − K P_vθ`.
//!
//! `R`: a stance pin is the foot rolling about its ground contact, the
//! sensor a lever arm r from the pivot (`StanceSettings::lever_arm_m`), so
//! its velocity is `|v| ≤ r |ω|` with ω the windowed rate there, on top of
//! the still foot's floor σ_0 — the batch's stance σ_v at that sample
//! (`√(σ_0² + (r ω)²)`, [`stance`](crate::stance)); the readout models the
//! forward part of that roll (`read_swing`'s pivot), the update takes all
//! of it as noise. `R = σ_v²(a′) + σ_v²(b′)`.

use crate::math32::{cross, scale, V3};
use crate::sensor::STANDARD_GRAVITY_M_S2;
use crate::strides::readout::TiltPrior;

/// The tilt a clipped run can have lost, as a prior: variance (rad², per
/// horizontal axis) entering `lever_s` before the closing pin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ClipTilt {
    pub var_rad2: f32,
    pub lever_s: f32,
}

impl ClipTilt {
    /// The rotation of readings that can have lost up to `lost_rad` (the
    /// sum of their bounds, [`ClipRuns`](crate::strides::clip_restore::ClipRuns):
    /// the flanks' tangents of each run, `declip::Flanks`, the batch's
    /// b_j), `lever_s` before the pin: the loss uniform on `[0, lost]` (as
    /// the batch's prior, `strides::clipping`), of second moment `lost²/3`
    /// about zero (its sign in the horizontal plane is not kept). With the
    /// full scale for each reading as the bound instead (before session
    /// 22) the prior was 3–7 times too wide: on the PyShoe VICON trials
    /// clamped at ±7 rad/s the runs' true loss is 0.14 / 0.14 / 0.16 of
    /// that per day (2017-11-22 / 2017-11-27 / 2017-12-15) and 0.65 / 0.58
    /// / 0.51 of the tangents' (the uniform's mean is 0.5); at ±5.2 0.23 /
    /// 0.28 / 0.34 against 0.69 / 0.67 / 0.67.
    pub fn of_lost(lost_rad: f32, lever_s: f32) -> Self {
        ClipTilt {
            var_rad2: lost_rad * lost_rad / 3.0,
            lever_s,
        }
    }
}

/// What one stance's zero velocity tells of the tilt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiltUpdate {
    /// The tilt error δθ̂ at the closing pin (global frame, rad): the
    /// attitude is corrected by its opposite.
    pub error_rad: V3,
    /// The tilt's variance after the update, per horizontal axis, rad².
    pub var_rad2: f32,
}

/// The update (module doc) for the residual `z` (m/s; only its horizontal
/// part is read) of a swing `big_t_s` long between its pins, with the
/// random walk's variance `walk_var` and the pins' `pin_var` (m²/s²).
pub fn stance_tilt(
    z: V3,
    tilt: &TiltPrior,
    big_t_s: f32,
    walk_var: f32,
    clip: ClipTilt,
    pin_var: f32,
) -> TiltUpdate {
    let g = STANDARD_GRAVITY_M_S2 as f32;
    let t = big_t_s;
    let (c, l) = (g * g * clip.var_rad2, clip.lever_s);
    // TiltPrior keeps g² σ²: the three covariances, each times g^(2 − k).
    let g2_p_tt = tilt.g2_var0 + t * (tilt.g2_rate + t * tilt.g2_bias) + c;
    let g_p_vt = t * (tilt.g2_var0 + t * (0.5 * tilt.g2_rate + 0.5 * t * tilt.g2_bias)) + c * l;
    let p_vv = walk_var.max(0.0) + tilt.ramp_cov(t, t) + c * l * l;
    let innovation = p_vv + pin_var.max(0.0);
    if innovation <= 0.0 || g_p_vt <= 0.0 {
        return TiltUpdate {
            error_rad: [0.0; 3],
            var_rad2: g2_p_tt / (g * g),
        };
    }
    // K in rad per m/s: (g P_vθ) / g over the innovation.
    let k = g_p_vt / (g * innovation);
    let horizontal = [z[0], z[1], 0.0];
    TiltUpdate {
        error_rad: scale(cross([0.0, 0.0, 1.0], horizontal), k),
        var_rad2: ((g2_p_tt - k * g * g_p_vt) / (g * g)).max(0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clipped_tilt_alone_is_read_whole_from_the_residual() {
        // A tilt δθ = 0.1 rad about +X lost 0.3 s before the pin leaks
        // g δθ × ẑ · 0.3 s = (0, −g 0.03, 0) m/s; with no other error and
        // exact pins the update reads it back whole and leaves no variance.
        let g = STANDARD_GRAVITY_M_S2 as f32;
        let z = [0.0, -g * 0.1 * 0.3, 0.0];
        let clip = ClipTilt::of_lost(0.3, 0.3);
        let u = stance_tilt(z, &TiltPrior::NONE, 0.5, 0.0, clip, 0.0);
        assert!((u.error_rad[0] - 0.1).abs() < 1e-5, "{u:?}");
        assert!(u.error_rad[1].abs() < 1e-6 && u.error_rad[2] == 0.0, "{u:?}");
        assert!(u.var_rad2.abs() < 1e-6, "{u:?}");
    }

    #[test]
    fn the_gain_is_the_tilts_share_of_the_innovation() {
        // A constant prior σ₀ only: P_vθ = g σ₀² T, P_vv = g² σ₀² T²; with a
        // pin variance equal to P_vv the tilt read is half the residual's.
        let g = STANDARD_GRAVITY_M_S2 as f32;
        let (sigma, t) = (0.02, 0.4);
        let prior = TiltPrior::new(sigma, 0.0, 0.0);
        let p_vv = g * g * sigma * sigma * t * t;
        let z = [g * 0.01 * t, 0.0, 0.0];
        let u = stance_tilt(z, &prior, t, 0.0, ClipTilt::default(), p_vv);
        // δθ = ẑ × z k: along +Y.
        assert!((u.error_rad[1] - 0.005).abs() < 1e-6, "{u:?}");
        assert!((u.var_rad2 - sigma * sigma / 2.0).abs() < 1e-8, "{u:?}");
        // A random walk as large as everything else halves it again.
        let u = stance_tilt(z, &prior, t, 2.0 * p_vv, ClipTilt::default(), 0.0);
        assert!((u.error_rad[1] - 0.01 / 3.0).abs() < 1e-6, "{u:?}");
        // No prior, no update.
        let none = stance_tilt(z, &TiltPrior::NONE, t, p_vv, ClipTilt::default(), p_vv);
        assert_eq!(none.error_rad, [0.0; 3]);
    }
}
