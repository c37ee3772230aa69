//! A physically based simulator of the right-foot instep IMU with exact
//! ground truth (docs/simulator.md describes the model).
//!
//! The sensor's pose (position p(t), orientation q(t), local → global) is
//! a C² function of time built from a rigid-foot gait model plus landing
//! vibrations. Its derivatives come from forward-mode automatic
//! differentiation (`jet.rs`), so the noiseless signals are exact:
//! - specific force `f_L = q* ⊗ (p̈ + [0, 0, g]) ⊗ q` (reads +1 g up at rest),
//! - angular rate `ω_L = 2 · vec(q* ⊗ q̇)`,
//!
//! then pass through the IMU's errors ([`SensorErrors`]).
//!
//! ```
//! use siana_lab::sim::{simulate, SimulationSettings};
//! let settings = SimulationSettings { speed_m_s: 2.5, strides: 4, ..Default::default() };
//! let rec = simulate(&settings).unwrap();
//! assert_eq!(rec.truth.strides.len(), 4);
//! assert_eq!(rec.series.sample_rate_hz, 400.0);
//! ```

mod csv;
mod error;
mod gait;
mod impacts;
mod jet;
mod motion;
mod poses;
mod sensor_errors;
mod settings;
mod truth;

pub use csv::{write_csv, CSV_HEADER};
pub use error::SimError;
pub use poses::{simulate_poses, PoseRecordingSettings, PosesTruth, TruthPose, POSES_TRUTH_FORMAT};
pub use sensor_errors::{AxisErrors, SensorErrors, MILLI_DEG_S_RAD_S, MILLI_G_M_S2};
pub use settings::{
    FootGeometry, GaitMode, LandingStyle, Mounting, SimulationSettings, StrapWobble, Turn,
    ANTI_ALIAS_INTERNAL_RATE_HZ, BMI160_BANDWIDTH_FRACTION, MID_FOOT_FROM_SPEED_M_S,
    RUN_FROM_SPEED_M_S,
};
pub use truth::{Truth, TruthEvents, TruthStride, TruthSummary, TruthTrajectory, TRUTH_FORMAT};

use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use siana_core::math::Vec3;
use siana_core::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};

use jet::{body_rate, Jet};
use motion::Motion;

/// A simulated recording: what the IMU measured, and what really happened.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedRecording {
    /// Local frame L, SI units, with the sensor errors applied.
    pub series: ImuSeries,
    pub truth: Truth,
}

/// Simulates a recording: rest, `strides` strides at `speed_m_s`, rest.
/// Deterministic for a given `settings` (including `seed`).
pub fn simulate(settings: &SimulationSettings) -> Result<SimulatedRecording, SimError> {
    settings.validate()?;
    let mut motion_rng = Xoshiro256PlusPlus::seed_from_u64(settings.seed);
    // An independent stream for the noise, so switching sensor errors on or
    // off leaves the motion unchanged.
    let mut noise_rng = motion_rng.clone();
    noise_rng.jump();
    let plan = gait::plan(settings, &mut motion_rng);
    let (motion, events) = Motion::build(settings, &plan, &mut motion_rng);

    let fs = settings.sample_rate_hz;
    let duration_s = events.motion_end_s + settings.final_rest_s;
    let n = (duration_s * fs).ceil() as usize;
    let decimation = (fs / settings.trajectory_rate_hz).round() as usize;
    let errors = &settings.errors;
    let (acc_sigma, gyr_sigma) = (
        errors.accelerometer.noise_sigma(fs),
        errors.gyroscope.noise_sigma(fs),
    );
    let gravity = Vec3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2);

    // The sensor's true signals on the internal grid (`oversampling` points
    // per output sample), then its anti-alias low-pass, then the output
    // samples with the sensor's errors.
    let oversampling = settings.anti_alias_oversampling();
    let fine_n = n * oversampling;
    let fine_fs = fs * oversampling as f64;
    let mut force = [
        Vec::with_capacity(fine_n),
        Vec::with_capacity(fine_n),
        Vec::with_capacity(fine_n),
    ];
    let mut rate = [
        Vec::with_capacity(fine_n),
        Vec::with_capacity(fine_n),
        Vec::with_capacity(fine_n),
    ];
    let mut position_m = Vec::with_capacity(n);
    let mut velocity_m_s = Vec::with_capacity(n);
    let mut trajectory = TruthTrajectory::default();
    for j in 0..fine_n {
        let t = j as f64 / fine_fs;
        let (p, q) = motion.pose(Jet::time(t));
        let q_value = q.value();
        let specific_force = q_value.conjugate().rotate(p.d2() + gravity);
        let omega = body_rate(&q);
        for axis in 0..3 {
            force[axis].push(specific_force.0[axis]);
            rate[axis].push(omega.0[axis]);
        }
        if j % oversampling != 0 {
            continue;
        }
        let i = j / oversampling;
        position_m.push(p.value());
        velocity_m_s.push(p.d1());
        if i % decimation == 0 {
            trajectory.time_s.push(t);
            trajectory.position_m.push(p.value().0);
            trajectory.orientation.push(q_value.0);
        }
    }
    if oversampling > 1 {
        anti_alias(
            &mut force,
            &mut rate,
            settings.anti_alias_fraction * fs,
            fine_fs,
        )?;
    }
    let at = |channels: &[Vec<f64>; 3], i: usize| {
        Vec3(core::array::from_fn(|axis| {
            channels[axis][i * oversampling]
        }))
    };
    let mut series = ImuSeries {
        sample_rate_hz: fs,
        acc_m_s2: Vec::with_capacity(n),
        gyr_rad_s: Vec::with_capacity(n),
    };
    for i in 0..n {
        series.acc_m_s2.push(errors.accelerometer.measure(
            at(&force, i),
            acc_sigma,
            &mut noise_rng,
        ));
        series.gyr_rad_s.push(
            errors
                .gyroscope
                .measure(at(&rate, i), gyr_sigma, &mut noise_rng),
        );
    }

    let samples = truth::SampleStates {
        sample_rate_hz: fs,
        position_m: &position_m,
        velocity_m_s: &velocity_m_s,
    };
    let strides = truth::strides(&motion, &events, &samples, settings.mass_kg);
    let summary = TruthSummary {
        stride_count: strides.len(),
        step_count: events.right_ic.len() + events.left_ic.len(),
        distance_m: strides.iter().map(|s| s.stride_length_m).sum(),
        duration_s: n as f64 / fs,
    };
    let truth = Truth {
        format: TRUTH_FORMAT.to_string(),
        sample_rate_hz: fs,
        mass_kg: settings.mass_kg,
        speed_m_s: settings.speed_m_s,
        seed: settings.seed,
        events: TruthEvents {
            right_initial_contact_s: events.right_ic,
            right_toe_off_s: events.right_to,
            left_initial_contact_s: events.left_ic,
            left_toe_off_s: events.left_to,
        },
        strides,
        summary,
        trajectory,
    };
    Ok(SimulatedRecording { series, truth })
}

/// The IMU's anti-alias low-pass on the internal grid: a 2nd-order
/// Butterworth run forward and backward, so its magnitude is a 4th-order
/// one's and it adds no delay (the truth's events stay where the motion has
/// them; a real sensor's filter delays its output by a constant few ms,
/// which a driver's timestamps may or may not remove). The forward–backward
/// pair is −3 dB at `bandwidth_hz`: each pass is −1.5 dB there, so the
/// design cut-off is `bandwidth_hz / (√2 − 1)^(1/4)`.
fn anti_alias(
    force: &mut [Vec<f64>; 3],
    rate: &mut [Vec<f64>; 3],
    bandwidth_hz: f64,
    fine_fs: f64,
) -> Result<(), SimError> {
    use siana_core::dsp::filtfilt::sosfiltfilt_padlen;
    use siana_core::dsp::{butter, sosfiltfilt, FilterKind};
    let cutoff_hz = bandwidth_hz / (core::f64::consts::SQRT_2 - 1.0).powf(0.25);
    let sos = butter(2, cutoff_hz, FilterKind::LowPass, fine_fs)
        .map_err(|e| SimError::setting("anti_alias_fraction", e.to_string()))?;
    for channel in force.iter_mut().chain(rate.iter_mut()) {
        if channel.len() <= sosfiltfilt_padlen(&sos) {
            continue; // too short to filter: a recording of a few samples
        }
        *channel = sosfiltfilt(&sos, channel)
            .map_err(|e| SimError::setting("anti_alias_fraction", e.to_string()))?;
    }
    Ok(())
}

/// Writes the truth JSON (same as [`Truth::write_json`]).
pub fn write_truth_json<W: std::io::Write>(writer: W, truth: &Truth) -> Result<(), SimError> {
    truth.write_json(writer)
}
