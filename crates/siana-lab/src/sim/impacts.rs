//! Landing vibrations, modelled as part of the motion: a small damped
//! oscillation of the sensor (translation and rotation) on top of the rigid
//! foot, so the signals stay the exact derivatives of the truth trajectory.
//!
//! Envelope `e(τ) = (1 − e^{−τ/τr})⁴ e^{−τ/τd}`, normalised to peak 1: its
//! τ⁴ onset makes the offset C³ at the landing instant.
//! - Right landing: components near 50, 85 and 120 Hz, τr = 3 ms,
//!   τd = 7 ms (≈ 30 ms burst), strongest; it rides on the heel's deceleration in the sole
//!   (see `motion.rs`), which gives the burst its low-frequency part.
//! - Left landing, felt through the body: 15–60 Hz (a broader, lower
//!   spectrum), τr = 5 ms, τd = 10 ms (≈ 40 ms burst), weaker.

use core::f64::consts::TAU;

use rand_distr::{Distribution, StandardNormal, Uniform};
use rand_xoshiro::Xoshiro256PlusPlus;
use siana_core::math::Vec3;

use super::jet::{JQuat, JVec3, Jet};
use core::ops::Mul;

/// One sinusoidal component of a burst.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Component {
    omega_rad_s: f64,
    phase_rad: f64,
    /// Displacement amplitude along a unit direction, m.
    displacement_m: Vec3,
    /// Rotation amplitude about a unit axis, rad (axis · angle).
    rotation_rad: Vec3,
}

/// A damped multi-component vibration starting at `t0_s`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Burst {
    t0_s: f64,
    tau_rise_s: f64,
    tau_decay_s: f64,
    /// 1 / max e(τ).
    norm: f64,
    components: Vec<Component>,
}

/// Which foot landed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    Right,
    Left,
}

impl Burst {
    /// A burst with peak acceleration ≈ `acc_m_s2` and peak rate ≈ `rate_rad_s`.
    /// `frequency_scale` multiplies the components' frequencies.
    pub fn new(
        side: Side,
        t0_s: f64,
        (acc_m_s2, rate_rad_s): (f64, f64),
        frequency_scale: f64,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Burst {
        let (tau_rise_s, tau_decay_s, freqs): (f64, f64, &[(f64, f64)]) = match side {
            Side::Right => (0.003, 0.007, &[(50.0, 1.0), (85.0, 0.7), (120.0, 0.4)]),
            Side::Left => (
                0.005,
                0.010,
                &[(15.0, 1.0), (25.0, 0.8), (40.0, 0.6), (60.0, 0.4)],
            ),
        };
        // Mostly vertical and fore-aft translation; rotation mostly about
        // the medio-lateral and long axes of the foot.
        let random_dir = |rng: &mut Xoshiro256PlusPlus, w: [f64; 3]| {
            let d = Vec3(w.map(|wi| {
                let z: f64 = StandardNormal.sample(rng);
                wi * z
            }));
            d.normalized().unwrap_or(Vec3::Z)
        };
        let jitter = Uniform::new(0.9, 1.1).ok();
        let phase = Uniform::new(0.0, TAU).ok();
        let total: f64 = freqs.iter().map(|f| f.1).sum();
        let components = freqs
            .iter()
            .map(|&(f, rel)| {
                let f = f * frequency_scale * jitter.map_or(1.0, |u| u.sample(rng));
                let omega = TAU * f;
                let share = rel / total;
                Component {
                    omega_rad_s: omega,
                    phase_rad: phase.map_or(0.0, |u| u.sample(rng)),
                    displacement_m: random_dir(rng, [0.6, 0.8, 1.0])
                        * (acc_m_s2 * share / (omega * omega)),
                    rotation_rad: random_dir(rng, [1.0, 0.8, 0.4]) * (rate_rad_s * share / omega),
                }
            })
            .collect();
        let envelope =
            |tau: f64| (1.0 - (-tau / tau_rise_s).exp()).powi(4) * (-tau / tau_decay_s).exp();
        let peak = (1..400)
            .map(|k| envelope(k as f64 * tau_decay_s / 100.0))
            .fold(0.0, f64::max);
        let mut burst = Burst {
            t0_s,
            tau_rise_s,
            tau_decay_s,
            norm: 1.0 / peak.max(1e-12),
            components,
        };
        burst.normalise(acc_m_s2, rate_rad_s);
        burst
    }

    /// A loose strap's wobble after a landing at `t0_s` ([`StrapWobble`]):
    /// one component, peak displacement `amplitude_m`, peak rotation
    /// `amplitude_m / 0.1 m`.
    ///
    /// [`StrapWobble`]: super::StrapWobble
    pub fn strap(
        t0_s: f64,
        amplitude_m: f64,
        frequency_hz: f64,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Burst {
        let (tau_rise_s, tau_decay_s) = (0.002, 0.030);
        let envelope =
            |tau: f64| (1.0 - (-tau / tau_rise_s).exp()).powi(4) * (-tau / tau_decay_s).exp();
        let peak = (1..400)
            .map(|k| envelope(k as f64 * tau_decay_s / 100.0))
            .fold(0.0, f64::max);
        let direction = |rng: &mut Xoshiro256PlusPlus| {
            let d = Vec3(core::array::from_fn(|_| StandardNormal.sample(rng)));
            d.normalized().unwrap_or(Vec3::Z)
        };
        let phase: f64 = Uniform::new(0.0, TAU).map_or(0.0, |u| u.sample(rng));
        Burst {
            t0_s,
            tau_rise_s,
            tau_decay_s,
            norm: 1.0 / peak.max(1e-12),
            components: vec![Component {
                omega_rad_s: TAU * frequency_hz,
                phase_rad: phase,
                displacement_m: direction(rng) * amplitude_m,
                rotation_rad: direction(rng) * (amplitude_m / 0.1),
            }],
        }
    }

    /// Scales the components so the burst's peak acceleration and peak
    /// rate (the envelope's own derivatives included) are the targets.
    fn normalise(&mut self, acc_m_s2: f64, rate_rad_s: f64) {
        let (mut acc_peak, mut rate_peak) = (0.0_f64, 0.0_f64);
        let step = self.tau_rise_s.min(0.25e-3);
        let steps = (10.0 * self.tau_decay_s / step) as usize;
        for k in 1..steps {
            let t = Jet::time(self.t0_s + k as f64 * step);
            let (mut offset, mut rotation) = (
                JVec3::default(),
                JQuat::constant(siana_core::math::Quat::IDENTITY),
            );
            self.apply(t, &mut offset, &mut rotation);
            acc_peak = acc_peak.max(offset.d2().norm());
            rate_peak = rate_peak.max(super::jet::body_rate(&rotation).norm());
        }
        let (ka, kr) = (
            acc_m_s2 / acc_peak.max(1e-12),
            rate_rad_s / rate_peak.max(1e-12),
        );
        for c in &mut self.components {
            c.displacement_m = c.displacement_m * ka;
            c.rotation_rad = c.rotation_rad * kr;
        }
    }

    pub fn t0_s(&self) -> f64 {
        self.t0_s
    }

    /// Whether the burst is not negligible at `t` (30 decay times: e^{−30} ≈ 1e−13).
    fn active(&self, t: f64) -> bool {
        t > self.t0_s && t < self.t0_s + 30.0 * self.tau_decay_s
    }

    fn envelope(&self, tau: Jet) -> Jet {
        let rise = Jet::constant(1.0) - (tau * (-1.0 / self.tau_rise_s)).exp();
        rise.powi(4) * (tau * (-1.0 / self.tau_decay_s)).exp() * self.norm
    }

    /// Displacement of the sensor and its rotation at `t` (added to the rigid foot pose).
    pub fn apply(&self, t: Jet, offset: &mut JVec3, rotation: &mut JQuat) {
        if !self.active(t.v) {
            return;
        }
        let tau = t - self.t0_s;
        let e = self.envelope(tau);
        for c in &self.components {
            let osc = e * (tau * c.omega_rad_s + c.phase_rad).sin();
            *offset = *offset + JVec3::along(c.displacement_m, osc);
            if let Some(axis) = c.rotation_rad.normalized() {
                *rotation = rotation.mul(JQuat::axis_angle(axis, osc * c.rotation_rad.norm()));
            }
        }
    }
}
