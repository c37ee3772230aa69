//! The noiseless signals are the derivatives of the truth trajectory
//! (SPEC §2 conventions): strapdown integration of `q ⊗ f_L ⊗ q* − g` with
//! the true orientation recovers the position, and integrating the
//! gyroscope recovers the orientation. These run on the full-rate truth
//! trajectory (`trajectory_rate_hz = sample_rate_hz`), `SensorErrors::NONE`.

mod common;
use common::{gyro_error_rad, strapdown_error_m};
use siana_lab::sim::{simulate, SensorErrors, SimulatedRecording, SimulationSettings, Turn};

fn noiseless(
    speed_m_s: f64,
    strides: usize,
    rate_hz: f64,
    impact_scale: f64,
) -> SimulatedRecording {
    let settings = SimulationSettings {
        speed_m_s,
        strides,
        sample_rate_hz: rate_hz,
        trajectory_rate_hz: rate_hz,
        errors: SensorErrors::NONE,
        impact_scale,
        initial_rest_s: 2.0,
        ..Default::default()
    };
    simulate(&settings).unwrap()
}

#[test]
fn strapdown_recovers_the_trajectory_at_the_device_rate() {
    // 60 strides at 400 Hz without the landing vibrations. The motion is
    // C³, so the trapezoid rule's O(dt²) error does not accumulate; what
    // accumulates are the O(dt³)-per-join velocity errors left where the
    // fourth derivative jumps (septic-Hermite joins). Measured 2.1, 9.6
    // and 1.5 cm over 68, 126 and 195 m; bound: 1 mm per metre travelled.
    // (A wrong derivative anywhere would give metres: a 1 % error in the
    // acceleration of a 5 m/s swing is 0.05 m/s per stride.)
    for speed in [1.0, 3.0, 5.0] {
        let rec = noiseless(speed, 60, 400.0, 0.0);
        let err = strapdown_error_m(&rec);
        let distance = rec.truth.summary.distance_m;
        assert!(
            err < 1e-3 * distance,
            "{speed} m/s: {err} m over {distance} m"
        );
    }
    // Laps: two 180° turns, each over 4 strides (heading changes in swing).
    let turns = vec![
        Turn {
            first_stride: 10,
            strides: 4,
            angle_deg: 180.0,
        },
        Turn {
            first_stride: 30,
            strides: 4,
            angle_deg: 180.0,
        },
    ];
    let settings = SimulationSettings {
        strides: 60,
        turns,
        trajectory_rate_hz: 400.0,
        errors: SensorErrors::NONE,
        impact_scale: 0.0,
        ..Default::default()
    };
    let rec = simulate(&settings).unwrap();
    let (err, distance) = (strapdown_error_m(&rec), rec.truth.summary.distance_m);
    assert!(err < 1e-3 * distance, "laps: {err} m over {distance} m");
}

#[test]
fn strapdown_error_converges_with_the_landing_vibrations_included() {
    // With the vibrations (50–120 Hz components) 400 Hz sampling aliases
    // them (a 60-stride run then drifts by ≈ 4 m, ≈ 1 cm/s of velocity
    // error per landing), so consistency is shown by convergence: quartering dt must cut
    // the error of a second-order (or better) scheme by ≥ 16; measured
    // 3.6 cm at 1 kHz → 0.16 mm at 4 kHz (×226) over 10 strides.
    let coarse = strapdown_error_m(&noiseless(3.0, 10, 1000.0, 1.0));
    let fine = strapdown_error_m(&noiseless(3.0, 10, 4000.0, 1.0));
    assert!(fine < 1e-3, "4 kHz: {fine} m");
    assert!(coarse / fine > 16.0, "1 kHz {coarse} m, 4 kHz {fine} m");
}

#[test]
fn gyro_integration_recovers_the_orientation() {
    // The midpoint exponential update is second order (its coning error is
    // ∝ dt²|ω × ω̇|). Measured after 60 strides at 3 m/s: 0.70° at 400 Hz,
    // 0.084° at 800 Hz, 0.021° at 1.6 kHz with the landing vibrations;
    // 0.274°, 0.069°, 0.017° without. Bound 1° at the device's 400 Hz, and
    // halving dt must divide the error by 4 ± 0.5, which no inconsistency
    // between ω and q would do. That ratio is checked where the expansion
    // in dt holds: without vibrations from 400 Hz, with them from 800 Hz
    // (at 400 Hz their 120 Hz component has 3.3 samples per period and
    // rides on the foot slap's −7 rad/s, so the error is not yet ∝ dt²).
    let e400 = gyro_error_rad(&noiseless(3.0, 60, 400.0, 1.0)).to_degrees();
    assert!(e400 < 1.0, "{e400}°");
    for (impact, coarse_hz) in [(0.0, 400.0), (1.0, 800.0)] {
        let coarse = gyro_error_rad(&noiseless(3.0, 60, coarse_hz, impact)).to_degrees();
        let fine = gyro_error_rad(&noiseless(3.0, 60, 2.0 * coarse_hz, impact)).to_degrees();
        assert!(
            (3.5..4.5).contains(&(coarse / fine)),
            "vibrations × {impact}: {coarse}° at {coarse_hz} Hz → {fine}°"
        );
    }
}
