//! A multi-pose calibration recording (issue 18, `siana simulate --poses N`):
//! the shoe rests in `N` static orientations of random attitude, drawn from
//! the seed, each held [`PoseRecordingSettings::hold_s`], turned from one to
//! the next in [`PoseRecordingSettings::turn_s`] along a minimum-jerk
//! rotation about one fixed body axis; measured through the same sensor
//! errors (and noise) as a gait recording of the same settings.
//!
//! The sensor turns about its own centre: the specific force is gravity
//! alone, `f_L = q* ⊗ [0, 0, g] ⊗ q`; with `q(t) = q_a ⊗ exp(s(t) θ n / 2)`
//! the body rate is `ω_L = ṡ(t) θ n`, exact.

use rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use siana_core::math::{Quat, Vec3};
use siana_core::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};

use super::error::SimError;
use super::sensor_errors::SensorErrors;
use super::settings::SimulationSettings;

/// The truth file's format.
pub const POSES_TRUTH_FORMAT: &str = "siana-poses-truth/1";

/// How the poses are held and turned between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseRecordingSettings {
    /// Number of static orientations.
    pub poses: usize,
    /// How long each pose is held still, s.
    pub hold_s: f64,
    /// How long each turn between poses takes, s.
    pub turn_s: f64,
}

impl PoseRecordingSettings {
    /// `poses` poses held 3 s each, turned in 1.5 s (a hand turning a shoe).
    pub fn new(poses: usize) -> Self {
        PoseRecordingSettings {
            poses,
            hold_s: 3.0,
            turn_s: 1.5,
        }
    }
}

/// One pose of the truth: when it is held and where gravity points in the
/// sensor's axes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TruthPose {
    pub start_s: f64,
    pub end_s: f64,
    pub up_in_sensor: [f64; 3],
}

/// What the pose recording really was.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PosesTruth {
    pub format: String,
    pub seed: u64,
    pub sample_rate_hz: f64,
    pub poses: Vec<TruthPose>,
    /// The sensor errors applied (`measured = M · true + b + noise`).
    pub errors: SensorErrors,
}

/// A uniformly random attitude (Shoemake: a normalised 4-D Gaussian).
fn random_attitude(rng: &mut Xoshiro256PlusPlus) -> Quat {
    loop {
        let c: [f64; 4] = core::array::from_fn(|_| StandardNormal.sample(&mut *rng));
        let q = Quat(c);
        if q.norm() > 1e-3 {
            return q.normalized();
        }
    }
}

/// Simulates the pose recording (module docs). Deterministic for a given
/// `settings` (its seed, rate and errors) and `poses`.
pub fn simulate_poses(
    settings: &SimulationSettings,
    poses: &PoseRecordingSettings,
) -> Result<(ImuSeries, PosesTruth), SimError> {
    settings.validate()?;
    if !(1..=1000).contains(&poses.poses) {
        return Err(SimError::setting(
            "poses",
            format!("must be 1 to 1000 static poses, got {}", poses.poses),
        ));
    }
    for (name, v) in [("hold_s", poses.hold_s), ("turn_s", poses.turn_s)] {
        if !(v.is_finite() && (0.1..=600.0).contains(&v)) {
            return Err(SimError::setting(
                name,
                format!("must be 0.1 to 600 s, got {v}"),
            ));
        }
    }
    // Attitudes from their own stream of the seed; the noise from the same
    // stream as a gait recording's.
    let mut attitude_rng = Xoshiro256PlusPlus::seed_from_u64(settings.seed ^ 0x5057_4f53_4553);
    let mut noise_rng = Xoshiro256PlusPlus::seed_from_u64(settings.seed);
    noise_rng.jump();
    let attitudes: Vec<Quat> = (0..poses.poses)
        .map(|_| random_attitude(&mut attitude_rng))
        .collect();

    let fs = settings.sample_rate_hz;
    let hold = (poses.hold_s * fs).round() as usize;
    let turn = (poses.turn_s * fs).round() as usize;
    let errors = &settings.errors;
    let (acc_sigma, gyr_sigma) = (
        errors.accelerometer.noise_sigma(fs),
        errors.gyroscope.noise_sigma(fs),
    );
    let gravity = Vec3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2);
    let mut series = ImuSeries {
        sample_rate_hz: fs,
        acc_m_s2: Vec::new(),
        gyr_rad_s: Vec::new(),
    };
    let mut truth_poses = Vec::new();
    let mut push = |series: &mut ImuSeries, q: Quat, w: Vec3| {
        let f = q.conjugate().rotate(gravity);
        series
            .acc_m_s2
            .push(errors.accelerometer.measure(f, acc_sigma, &mut noise_rng));
        series
            .gyr_rad_s
            .push(errors.gyroscope.measure(w, gyr_sigma, &mut noise_rng));
    };
    for (k, &q) in attitudes.iter().enumerate() {
        let start = series.acc_m_s2.len();
        for _ in 0..hold {
            push(&mut series, q, Vec3::ZERO);
        }
        truth_poses.push(TruthPose {
            start_s: start as f64 / fs,
            end_s: series.acc_m_s2.len() as f64 / fs,
            up_in_sensor: q.conjugate().rotate(Vec3::Z).0,
        });
        let Some(&next) = attitudes.get(k + 1) else {
            break;
        };
        // The body-frame turn q* ⊗ next, the short way round.
        let mut delta = q.conjugate().mul(next).normalized();
        if delta.w() < 0.0 {
            delta = delta.scale(-1.0);
        }
        let theta = delta.angle_rad();
        let axis = delta.vector().normalized().unwrap_or(Vec3::Z);
        let period = turn as f64 / fs;
        for i in 0..turn {
            let tau = i as f64 / turn as f64;
            let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
            let s_dot = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / period;
            let qt = q.mul(Quat::from_axis_angle(axis, s * theta));
            push(&mut series, qt, axis * (s_dot * theta));
        }
    }
    let truth = PosesTruth {
        format: POSES_TRUTH_FORMAT.to_string(),
        seed: settings.seed,
        sample_rate_hz: fs,
        poses: truth_poses,
        errors: *errors,
    };
    Ok((series, truth))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_ideal_pose_recording_reads_gravity_and_the_turns_integrate() {
        let settings = SimulationSettings {
            errors: SensorErrors::NONE,
            sample_rate_hz: 200.0,
            ..SimulationSettings::default()
        };
        let (series, truth) = simulate_poses(&settings, &PoseRecordingSettings::new(4)).unwrap();
        assert_eq!(truth.poses.len(), 4);
        // Integrating the rates through the turn from pose 0 arrives at pose 1.
        let fs = 200.0;
        let (a, b) = (truth.poses[0], truth.poses[1]);
        // Only gravity's direction is compared: turn it by the rates.
        let mut up = Vec3(a.up_in_sensor);
        let (i0, i1) = ((a.end_s * fs) as usize, (b.start_s * fs) as usize);
        for w in &series.gyr_rad_s[i0..i1] {
            // A world-fixed vector seen in the body turns by −ω.
            let step = Quat::from_axis_angle(w.normalized().unwrap_or(Vec3::Z), w.norm() / fs);
            up = step.conjugate().rotate(up);
        }
        let err = (up - Vec3(b.up_in_sensor)).norm();
        assert!(err < 1e-3, "{err}");
        for (i, p) in truth.poses.iter().enumerate() {
            let k = ((p.start_s + p.end_s) * 0.5 * fs) as usize;
            let f = series.acc_m_s2[k] * (1.0 / STANDARD_GRAVITY_M_S2);
            assert!((f - Vec3(p.up_in_sensor)).norm() < 1e-12, "pose {i}");
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_recording() {
        let s = SimulationSettings::default();
        let p = PoseRecordingSettings::new(3);
        assert_eq!(
            simulate_poses(&s, &p).unwrap(),
            simulate_poses(&s, &p).unwrap()
        );
    }
}
