//! Issue 18, item 3: the multi-pose calibration removes what one rest
//! cannot tell apart. A sensor whose accelerometer reads 8 % high on the
//! forward axis, with 100 mG offsets on every axis and 1° of misalignment
//! (and a 3 °/s gyro offset per axis, with the simulator's 0.4–0.5 % gyro
//! scale errors) is calibrated from a pose recording
//! of the same seed (`siana simulate --poses 12`, same sensor errors), and
//! the gait recording analysed with that calibration gives the distance
//! within 0.5 % of the truth; without it (one rest alone) it is printed,
//! and must be worse. Printed beside: the same recording from a perfect
//! sensor (the algorithm's own error, which the calibration cannot remove).

use siana_core::calibration::multipose::{calibrate_poses, ModelKind, MultiposeSettings};
use siana_core::math::{Mat3, Vec3};
use siana_core::pipeline::{analyze, Analysis, Method, PipelineSettings};
use siana_core::sensor::{ImuSeries, STANDARD_GRAVITY_M_S2};
use siana_lab::sim::{simulate, simulate_poses, PoseRecordingSettings, SimulationSettings};

const G: f64 = STANDARD_GRAVITY_M_S2;

fn settings(speed_m_s: f64, seed: u64) -> SimulationSettings {
    let mut s = SimulationSettings {
        speed_m_s,
        strides: 30,
        seed,
        ..SimulationSettings::default()
    };
    let a = 1f64.to_radians().sin();
    // measured = M · true + b: the forward (y) axis reads 8 % high; the
    // x and y axes are 1° from orthogonal.
    s.errors.accelerometer.matrix = Mat3([[1.0, a, 0.0], [0.0, 1.08, 0.0], [0.0, 0.0, 1.0]]);
    s.errors.accelerometer.bias = Vec3::new(0.1, -0.1, 0.1) * G;
    s.errors.gyroscope.bias = Vec3::new(3.0, -3.0, 3.0) * 1f64.to_radians();
    s
}

fn analysis(series: &ImuSeries) -> Analysis {
    let settings = PipelineSettings::for_method(Method::CycleKalman);
    analyze(series, &settings, None, None, &mut ()).expect("analyses")
}

#[test]
fn the_pose_calibration_removes_scale_offset_and_misalignment() {
    let mut failures = Vec::new();
    for (speed, seed) in [(1.4, 1), (3.0, 2), (5.0, 3)] {
        let s = settings(speed, seed);
        let rec = simulate(&s).expect("simulates");
        let (poses, _) = simulate_poses(&s, &PoseRecordingSettings::new(12)).expect("poses");
        let fit = calibrate_poses(&poses, &MultiposeSettings::default()).expect("calibrates");
        let truth_d = rec.truth.summary.distance_m;
        let rel = |a: &Analysis| (a.summary.distance_m - truth_d) / truth_d;
        let plain = analysis(&rec.series);
        let calibrated = analysis(&fit.model.apply(&rec.series));
        // The same recording from a perfect sensor: the algorithm's own error.
        let ideal_series = {
            let mut i = s.clone();
            i.errors = siana_lab::sim::SensorErrors::NONE;
            simulate(&i).expect("simulates").series
        };
        let ideal = analysis(&ideal_series);
        // What the fit should find: true = M⁻¹ (raw − b), up to a rotation
        // (the levelling of each recording's rest takes it up), so compare
        // (T K)ᵀ(T K) with M⁻ᵀ M⁻¹: Mᵀ (T K)ᵀ(T K) M = I.
        let m = fit.model.accelerometer.matrix();
        let mtm = m.transpose().mul_mat(&m);
        let truth_m = s.errors.accelerometer.matrix;
        let lhs = truth_m.transpose().mul_mat(&mtm).mul_mat(&truth_m);
        let shape_err = lhs.frobenius_distance(&Mat3::IDENTITY);
        let offset_err_mg =
            (fit.model.accelerometer.offset_m_s2 - s.errors.accelerometer.bias).norm() / G * 1000.0;
        let gyro_err = (fit.model.gyro_bias_rad_s - s.errors.gyroscope.bias).norm();
        eprintln!(
            "{speed} m/s seed {seed}: {} poses ({:?}, rms {:.1} → {:.3} mG, worst σ {:.5}); \
             ‖Mᵀ(TK)ᵀ(TK)M − I‖ = {shape_err:.5}, offset error {offset_err_mg:.2} mG, gyro offset error {:.5} rad/s; \
             distance vs truth {truth_d:.2} m: one rest {:+.2} %, multi-pose {:+.2} %, perfect sensor {:+.2} % \
             ({} / {} / {} strides, truth {})",
            fit.poses.len(),
            fit.kind,
            fit.rms_before_mg,
            fit.rms_after_mg,
            fit.worst_parameter_error,
            gyro_err,
            rel(&plain) * 100.0,
            rel(&calibrated) * 100.0,
            rel(&ideal) * 100.0,
            plain.strides.len(),
            calibrated.strides.len(),
            ideal.strides.len(),
            rec.truth.strides.len(),
        );
        if fit.kind != ModelKind::Full || fit.poses.len() != 12 {
            failures.push(format!(
                "{speed}: {} poses, {:?}",
                fit.poses.len(),
                fit.kind
            ));
        }
        // The fit accepts parameters known to the settings' 0.5 % (5 mG
        // for an offset): the recovered ones must be within that.
        let bound = MultiposeSettings::default().max_parameter_error;
        if shape_err > 2.0 * bound || offset_err_mg > bound * 1000.0 {
            failures.push(format!(
                "{speed}: shape error {shape_err:.5}, offset error {offset_err_mg:.2} mG"
            ));
        }
        // The gyro's scale from the turns (the diagonal of K_ω; the true
        // one is 1/M_g's), to the fit's 0.5 %.
        let g = s.errors.gyroscope.matrix.0;
        let k = fit.model.gyro_scale.0;
        if fit.gyro.is_none() || (0..3).any(|i| (k[i] * g[i][i] - 1.0).abs() > bound) {
            failures.push(format!("{speed}: gyro scale {k:?} (sensor {g:?})"));
        }
        // The gyro's noise averaged over the ~13,000 pose samples is
        // 1.2e-3/√13000 ≈ 1e-5 rad/s per axis: 1e-4 is several σ.
        if gyro_err > 1e-4 {
            failures.push(format!("{speed}: gyro offset error {gyro_err:.5} rad/s"));
        }
        if rel(&calibrated).abs() > 0.005 {
            failures.push(format!(
                "{speed}: multi-pose distance {:+.2} %",
                rel(&calibrated) * 100.0
            ));
        }
        if rel(&plain).abs() <= rel(&calibrated).abs() {
            failures.push(format!("{speed}: one rest is no worse than the poses"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
