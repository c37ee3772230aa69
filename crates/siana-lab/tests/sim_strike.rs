//! The three foot strikes of the simulator (`LandingStyle`, `siana simulate
//! --landing`): rear-foot (heel first, a heel roll to flat), mid-foot
//! (nearly flat) and fore-foot (the ball of the foot first, nose-down, the
//! heel dropping after: no heel roll), read off the exact truth
//! trajectory; and the signals of each integrate to that trajectory.

mod common;
use common::{gyro_error_rad, strapdown_error_m};
use siana_core::math::{Quat, Vec3};
use siana_lab::sim::{
    simulate, FootGeometry, LandingStyle, SensorErrors, SimulatedRecording, SimulationSettings,
};

const STRIKES: [LandingStyle; 3] = [
    LandingStyle::Heel,
    LandingStyle::MidFoot,
    LandingStyle::ForeFoot,
];

/// A noiseless recording without landing vibrations, its truth trajectory
/// at the sample rate.
fn ideal(speed_m_s: f64, landing: LandingStyle, strides: usize) -> SimulatedRecording {
    simulate(&SimulationSettings {
        speed_m_s,
        strides,
        landing: Some(landing),
        sample_rate_hz: 1000.0,
        trajectory_rate_hz: 1000.0,
        initial_rest_s: 2.0,
        impact_scale: 0.0,
        errors: SensorErrors::NONE,
        ..Default::default()
    })
    .expect("simulates")
}

/// The foot's state at trajectory sample `i`: its pitch (elevation of its
/// long axis, rad, + = toes up) and the global positions of the heel's and
/// the metatarsal heads' contact points.
struct FootState {
    pitch: f64,
    heel: Vec3,
    ball: Vec3,
}

fn foot_state(rec: &SimulatedRecording, i: usize) -> FootState {
    let settings = SimulationSettings::default();
    let foot = FootGeometry::default();
    let tr = &rec.truth.trajectory;
    // Sensor orientation = foot ⊗ mounting.
    let q_foot = Quat(tr.orientation[i]).mul(settings.mounting.quaternion().conjugate());
    let p = Vec3(tr.position_m[i]);
    let long = q_foot.rotate(Vec3::Y);
    FootState {
        pitch: long.z().asin(),
        heel: p + q_foot.rotate(foot.sensor_m * -1.0),
        ball: p + q_foot.rotate(foot.forefoot_m - foot.sensor_m),
    }
}

fn index_of(rec: &SimulatedRecording, t_s: f64) -> usize {
    (t_s * rec.truth.trajectory_rate()).round() as usize
}

trait Rate {
    fn trajectory_rate(&self) -> f64;
}

impl Rate for siana_lab::sim::Truth {
    fn trajectory_rate(&self) -> f64 {
        let t = &self.trajectory.time_s;
        (t.len() - 1) as f64 / (t[t.len() - 1] - t[0])
    }
}

/// Speeds of a walk, a jog and a fast run (the simulator walks below 2 m/s).
const SPEEDS: [f64; 3] = [1.2, 3.0, 5.0];

/// The sample index of foot flat after the landing at `ic`: the first
/// sample from which the foot is level (|pitch| < 0.05°).
fn foot_flat(rec: &SimulatedRecording, ic: usize) -> usize {
    (ic..)
        .find(|&i| foot_state(rec, i).pitch.abs() < 0.05f64.to_radians())
        .expect("foot flat")
}

#[test]
fn each_strike_lands_at_its_foot_angle() {
    // Altman & Davis 2012 (Gait & Posture 35): a foot strike angle above
    // 8° is a rear-foot strike, below −1.6° a fore-foot one, mid-foot
    // between (siana_core::metrics::running::StrikeType).
    for speed in SPEEDS {
        for strike in STRIKES {
            let rec = ideal(speed, strike, 8);
            for &t in &rec.truth.events.right_initial_contact_s {
                let angle = foot_state(&rec, index_of(&rec, t)).pitch.to_degrees();
                let ok = match strike {
                    LandingStyle::Heel => angle > 8.0,
                    LandingStyle::MidFoot => angle > -1.6 && angle < 8.0,
                    LandingStyle::ForeFoot => angle < -1.6,
                };
                assert!(ok, "{speed} m/s {strike:?}: {angle:.1}° at {t:.3} s");
            }
        }
    }
}

#[test]
fn a_forefoot_landing_pivots_on_the_ball_and_the_heel_drops_after() {
    for speed in SPEEDS {
        let rec = ideal(speed, LandingStyle::ForeFoot, 8);
        let fs = rec.series.sample_rate_hz;
        for &t in &rec.truth.events.right_initial_contact_s {
            let ic = index_of(&rec, t);
            let flat = foot_flat(&rec, ic);
            let ground = foot_state(&rec, flat).heel.z();
            let at_ic = foot_state(&rec, ic);
            // The ball touches first; the heel is still ≥ 1.5 cm up
            // (−7° over the 18 cm from heel to ball is 2.2 cm).
            assert!(
                at_ic.heel.z() - at_ic.ball.z() > 0.015,
                "{speed} m/s at {t:.3} s: heel {:.4} m, ball {:.4} m",
                at_ic.heel.z(),
                at_ic.ball.z()
            );
            // Once the sole under the ball is compressed (30–40 ms) the
            // ball stays put while the heel drops to the ground: the foot
            // pivots on the ball, pitching up to flat, never toes-up (no
            // heel rocker).
            let loaded = ic + (0.04 * fs) as usize;
            assert!(
                loaded < flat,
                "{speed} m/s: flat {} ms after IC",
                (flat - ic) as f64 / fs * 1e3
            );
            let ball = foot_state(&rec, loaded).ball;
            let mut heel_z = f64::INFINITY;
            for i in loaded..=flat {
                let s = foot_state(&rec, i);
                assert!(
                    (s.ball - ball).norm() < 1e-6,
                    "{speed} m/s: the ball moves {:.2e} m at {:.3} s",
                    (s.ball - ball).norm(),
                    i as f64 / fs
                );
                assert!(s.heel.z() <= heel_z + 1e-9, "{speed} m/s: the heel rises");
                assert!(s.pitch <= 1e-9, "{speed} m/s: toes up in the heel drop");
                heel_z = s.heel.z();
            }
            assert!(
                (heel_z - ground).abs() < 1e-6,
                "{speed} m/s: the heel lands"
            );
        }
    }
}

#[test]
fn a_heel_landing_pivots_on_the_heel_and_the_ball_drops_after() {
    // The contrast: the rear-foot strike's heel stays put after its
    // compression while the ball comes down (the heel roll).
    for speed in SPEEDS {
        let rec = ideal(speed, LandingStyle::Heel, 8);
        let fs = rec.series.sample_rate_hz;
        for &t in &rec.truth.events.right_initial_contact_s {
            let ic = index_of(&rec, t);
            let flat = foot_flat(&rec, ic);
            let at_ic = foot_state(&rec, ic);
            assert!(
                at_ic.ball.z() - at_ic.heel.z() > 0.03,
                "{speed} m/s at {t:.3} s"
            );
            let loaded = ic + (0.04 * fs) as usize;
            let heel = foot_state(&rec, loaded.min(flat)).heel;
            for i in loaded.min(flat)..=flat {
                assert!(
                    (foot_state(&rec, i).heel - heel).norm() < 1e-6,
                    "{speed} m/s"
                );
            }
        }
    }
}

#[test]
fn the_late_swing_rises_to_the_landing_without_overshoot() {
    // From the swing's lowest pitch the foot dorsiflexes to the pitch's
    // peak (a dip of < 0.05° allowed: the 5 m/s heel landing's rate stalls
    // near zero once, by 0.02°), then at most plantar-flexes into the
    // landing (leg retraction: the rate ramps from 0 at the peak to the
    // rate at IC over the peak's 17–40 ms lead, a fall of ½ × |rate| ×
    // lead; 0.6 allows for the ramp's curvature). A key-frame overshoot
    // (the pitch rising past the landing's and coming back) shows as a
    // larger fall or an earlier peak, a stall as a dip in the rise.
    for speed in SPEEDS {
        for strike in STRIKES {
            let rec = ideal(speed, strike, 8);
            let ev = &rec.truth.events;
            for &t in &ev.right_initial_contact_s[1..] {
                let ic = index_of(&rec, t);
                let to = ev
                    .right_toe_off_s
                    .iter()
                    .rev()
                    .find(|&&x| x < t)
                    .map(|&x| index_of(&rec, x))
                    .expect("toe-off");
                let pitch: Vec<f64> = (to..=ic).map(|i| foot_state(&rec, i).pitch).collect();
                let low = (0..pitch.len())
                    .min_by(|&a, &b| pitch[a].total_cmp(&pitch[b]))
                    .unwrap_or(0);
                let high = (low..pitch.len())
                    .max_by(|&a, &b| pitch[a].total_cmp(&pitch[b]))
                    .unwrap_or(low);
                let what = format!("{speed} m/s {strike:?} landing at {t:.3} s");
                let dip = pitch[low..=high]
                    .windows(2)
                    .map(|w| w[0] - w[1])
                    .fold(0.0f64, f64::max);
                assert!(
                    dip < 0.05f64.to_radians(),
                    "{what}: the rise dips {:.2}°",
                    dip.to_degrees()
                );
                let n = pitch.len() - 1;
                let fs = rec.series.sample_rate_hz;
                let lead_s = (n - high) as f64 / fs;
                let rate_ic = (pitch[n] - pitch[n - 1]) * fs;
                let fall = pitch[high] - pitch[n];
                assert!(
                    fall <= 0.6 * rate_ic.abs() * lead_s + 1e-4,
                    "{what}: falls {:.2}° in the {:.0} ms before contact at {:.2} rad/s",
                    fall.to_degrees(),
                    lead_s * 1e3,
                    rate_ic
                );
                assert!(lead_s <= 0.045, "{what}: peaks {lead_s} s before contact");
            }
        }
    }
}

#[test]
fn the_signals_of_every_strike_integrate_to_the_truth() {
    // As tests/sim_strapdown.rs, for the new contact models: the noiseless
    // specific force integrates (with the true orientation) to the true
    // position within 1 mm per metre travelled, and the gyroscope to the
    // true orientation within 1° (measured at 1 kHz: well under both).
    for speed in [1.2, 4.0] {
        for strike in STRIKES {
            let rec = ideal(speed, strike, 20);
            let err = strapdown_error_m(&rec);
            let distance = rec.truth.summary.distance_m;
            assert!(
                err < 1e-3 * distance,
                "{speed} m/s {strike:?}: {err} m over {distance} m"
            );
            let angle = gyro_error_rad(&rec).to_degrees();
            assert!(angle < 1.0, "{speed} m/s {strike:?}: {angle}°");
            println!("{speed} m/s {strike:?}: position {err:.2e} m over {distance:.1} m, orientation {angle:.3}°");
        }
    }
}
