//! `cargo bench -p siana-lab --bench throughput`: criterion timings that
//! scripts/bench.sh reads back (target/criterion/*/new/estimates.json) to
//! write docs/performance.md, side by side with gaitmap and the whole
//! `siana analyze` process.
//!
//! - `calibration/*`: Phase I (K_A, gyro bias, K_ω) on the 10 s initial
//!   rest of a simulated 400 Hz recording, closed-form and QHAdam K_A
//!   solver, with realistic sensor errors and with an ideal sensor. The
//!   losses beside the thesis's stop thresholds (eq. 12: 0.1, eq. 18: 100)
//!   go to target/bench/calibration.json.
//! - `batch/*`: the default method (gyro-zupt), in process, on the longest
//!   shared recording (if ../shared/data is there) and on a simulated
//!   1-hour 400 Hz run; throughput in samples.

use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use siana_core::calibration::{
    calibrate, AccelerometerSolver, CalibrationReport, CalibrationSettings, RestPeriod,
};
use siana_core::pipeline::{analyze, PipelineSettings};
use siana_core::sensor::{ImuSeries, SensorFrameSettings};
use siana_lab::sim::{simulate, SensorErrors, SimulationSettings};

/// Where the bench leaves what criterion does not record.
fn out_dir() -> PathBuf {
    let dir = std::env::var_os("SIANA_BENCH_OUT").map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/bench"),
        PathBuf::from,
    );
    std::fs::create_dir_all(&dir).expect("bench output directory");
    dir
}

/// The simulated 1-hour run: 5060 strides at 3.5 m/s, 400 Hz (seed 1), the
/// same settings as `siana simulate --speed 3.5 --strides 5060` in the script.
pub const HOUR_STRIDES: usize = 5060;

fn simulated(strides: usize, errors: SensorErrors) -> ImuSeries {
    simulate(&SimulationSettings {
        speed_m_s: 3.5,
        strides,
        errors,
        ..SimulationSettings::default()
    })
    .expect("simulate")
    .series
}

/// The longest trial of the shared data (PyShoe format), if present.
fn longest_shared() -> Option<(String, ImuSeries)> {
    let dir = siana_lab::data::data_dir_or_skip("batch/longest shared trial")?;
    let mut best: Option<(usize, PathBuf)> = None;
    for entry in std::fs::read_dir(dir.join("pyshoe-vicon")).ok()?.flatten() {
        let path = entry.path();
        let name = path.file_name()?.to_string_lossy().to_string();
        if !name.ends_with(".csv") || name.matches('.').count() > 1 {
            continue;
        }
        let len = std::fs::metadata(&path).ok()?.len() as usize;
        if best.as_ref().is_none_or(|(l, _)| len > *l) {
            best = Some((len, path));
        }
    }
    let (_, path) = best?;
    let text = std::fs::read_to_string(&path).ok()?;
    let (mut acc, mut gyr) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').filter_map(|x| x.parse().ok()).collect();
        if v.len() >= 7 {
            acc.push([v[1], v[2], v[3]]);
            gyr.push([v[4], v[5], v[6]]);
        }
    }
    let series = SensorFrameSettings::PYSHOE.to_local(&acc, &gyr).ok()?;
    let stem = path.file_stem()?.to_string_lossy().to_string();
    Some((stem, series))
}

fn settings_for(solver: AccelerometerSolver) -> CalibrationSettings {
    let mut s = CalibrationSettings::default();
    s.accelerometer.solver = solver;
    s
}

fn report_json(label: &str, r: &CalibrationReport) -> String {
    format!(
        "  \"{label}\": {{\"acc_loss\": {:e}, \"acc_loss_before\": {:e}, \"acc_iterations\": {}, \
         \"gyro_loss\": {:e}, \"gyro_loss_before\": {:e}, \"gyro_iterations\": {}}}",
        r.accelerometer_loss_after,
        r.accelerometer_loss_before,
        r.accelerometer_iterations,
        r.gyroscope_loss_after,
        r.gyroscope_loss_before,
        r.gyroscope_iterations
    )
}

fn calibration(c: &mut Criterion) {
    // 2 strides: the recording is its 10 s initial rest plus a few seconds.
    let realistic = simulated(2, SensorErrors::default());
    let ideal = simulated(2, SensorErrors::NONE);
    let rest_len = (10.0 * realistic.sample_rate_hz) as usize;
    let rest = RestPeriod {
        start: 0,
        end: rest_len,
    };
    let mut group = c.benchmark_group("calibration");
    group.sample_size(20);
    group.warm_up_time(Duration::from_millis(500));
    let mut lines = Vec::new();
    for (sensor, series) in [("realistic", &realistic), ("ideal", &ideal)] {
        for (solver, name) in [
            (AccelerometerSolver::ClosedForm, "closed-form"),
            (AccelerometerSolver::Qhadam, "qhadam"),
        ] {
            let settings = settings_for(solver);
            let (_, report) = calibrate(series, rest, &settings).expect("calibrate");
            lines.push(report_json(&format!("{name}/{sensor}"), &report));
            group.bench_function(BenchmarkId::new(name, sensor), |b| {
                b.iter(|| calibrate(series, rest, &settings).expect("calibrate"))
            });
        }
    }
    group.finish();
    let json = format!(
        "{{\n  \"rest_samples\": {rest_len},\n  \"sample_rate_hz\": {},\n{}\n}}\n",
        realistic.sample_rate_hz,
        lines.join(",\n")
    );
    std::fs::write(out_dir().join("calibration.json"), json).expect("write calibration.json");
}

fn batch(c: &mut Criterion) {
    let settings = PipelineSettings::default();
    let mut group = c.benchmark_group("batch");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    if let Some((name, series)) = longest_shared() {
        group.throughput(Throughput::Elements(series.len() as u64));
        group.bench_function(BenchmarkId::new("gyro-zupt", "longest-shared"), |b| {
            b.iter(|| analyze(&series, &settings, None, None, &mut ()).expect("analyze"))
        });
        std::fs::write(
            out_dir().join("longest-shared.txt"),
            format!("{name} {}\n", series.len()),
        )
        .expect("write longest-shared.txt");
    }
    let hour = simulated(HOUR_STRIDES, SensorErrors::default());
    group.throughput(Throughput::Elements(hour.len() as u64));
    group.measurement_time(Duration::from_secs(20));
    group.bench_function(BenchmarkId::new("gyro-zupt", "simulated-hour"), |b| {
        b.iter(|| analyze(&hour, &settings, None, None, &mut ()).expect("analyze"))
    });
    std::fs::write(
        out_dir().join("simulated-hour.txt"),
        format!(
            "{} {:.1}\n",
            hour.len(),
            hour.len() as f64 / hour.sample_rate_hz
        ),
    )
    .expect("write simulated-hour.txt");
    group.finish();
}

criterion_group!(benches, calibration, batch);
criterion_main!(benches);
