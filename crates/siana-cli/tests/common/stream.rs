//! What the streaming tests share: running the stream and the batch on one
//! series, reading a shared-data CSV into the local frame, and the
//! summary statistics they print.

use std::path::Path;

use siana_core::metrics::Summary;
use siana_core::pipeline::{analyze, Analysis, EventDetector, Method, PipelineSettings};
use siana_core::sensor::{AccUnit, AxisMap, GyroUnit, ImuSeries, SensorFrameSettings};
use siana_core::stream::{StreamAnalyzer, StreamSettings, StreamStride};
use siana_lab::sim::{simulate, SimulatedRecording, SimulationSettings};

/// The frame of an `ImuSeries` already in the local frame, SI.
pub fn local_frame(fs: f64) -> SensorFrameSettings {
    SensorFrameSettings {
        sample_rate_hz: fs,
        acc_unit: AccUnit::MetersPerSecond2,
        gyro_unit: GyroUnit::RadPerS,
        axes: AxisMap::IDENTITY,
        left_handed: false,
    }
}

/// The runner's mass both sides are given, kg.
pub const MASS_KG: f64 = 70.0;

/// The streamed strides (as f32 samples, the device's way) and the summary.
pub fn stream(series: &ImuSeries) -> (Vec<StreamStride>, Summary) {
    stream_with(series, true)
}

/// [`stream`] with the calibration from the gait on or off
/// (`StreamSettings::gait_calibration`).
pub fn stream_with(series: &ImuSeries, gait_calibration: bool) -> (Vec<StreamStride>, Summary) {
    let mut settings = StreamSettings::new(local_frame(series.sample_rate_hz));
    settings.gait_calibration = gait_calibration;
    // Diagnosis (docs/streaming.md, "Where they disagree"): the stream's
    // clip restoration off.
    if std::env::var_os("SIANA_STREAM_NO_CLIP").is_some() {
        settings.restore_clipping = false;
    }
    // Diagnosis (issue 17 item 3): both sides' pivot height (m).
    if let Some(h) = pivot_probe_m() {
        settings.pivot_height_m = h;
    }
    // A mass, so that the kinetic metrics are compared too.
    settings.metrics.mass_kg = Some(MASS_KG);
    let mut s: StreamAnalyzer = StreamAnalyzer::new(&settings).unwrap();
    let mut out = Vec::new();
    for (a, w) in series.acc_m_s2.iter().zip(&series.gyr_rad_s) {
        let f = |v: [f64; 3]| v.map(|x| x as f32);
        if let Some(st) = s.push(f(a.0), f(w.0)) {
            out.push(st);
        }
    }
    let summary = s.finish(|st, _| out.push(st));
    (out, summary)
}

/// The batch analysis with the default method, if it succeeds.
pub fn batch_default(series: &ImuSeries) -> Option<Analysis> {
    let settings = PipelineSettings::for_method(Method::CycleKalman);
    analyze(series, &settings, None, None, &mut ()).ok()
}

/// The stream's batch twin: the default method without the swing
/// classification (`events.step_min_length_m = ∞`: every mid-swing peak a
/// forward step) and without the accelerometer offset from the gait
/// (`calibration.gait_acc_offset`), which the stream does not have
/// (docs/streaming.md, Limits). The agreement tests compare the stream
/// with this.
pub fn batch(series: &ImuSeries) -> Option<Analysis> {
    let mut settings = twin_settings();
    // Diagnosis (docs/streaming.md, "Where they disagree"): a placebo of
    // the batch's clipping model. `SIANA_TWIN_PLACEBO=f` gives the
    // recording's own largest rate as the full scale and marks every
    // reading within the fraction f of it clipped: readings that lost
    // nothing (on a trial that did not clip), whose restoration shows
    // what the model takes from the stances that is not missing rotation.
    if let Some(margin) = std::env::var("SIANA_TWIN_PLACEBO")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        if let siana_core::pipeline::TrajectoryMethod::Kalman(k) = &mut settings.strides.trajectory
        {
            let peak = series
                .gyr_rad_s
                .iter()
                .flat_map(|w| w.0)
                .fold(0.0f64, |m, x| m.max(x.abs()));
            k.clipping.range = siana_core::strides::clipping::GyroRange::FullScale { rad_s: peak };
            k.clipping.given_margin = margin;
        }
    }
    analyze(series, &settings, None, None, &mut ()).ok()
}

/// [`batch`] with its strides cut at the mid-stance instants it read them
/// between (the same motions: where each stride was read).
#[allow(dead_code)]
pub fn batch_mid_stance(series: &ImuSeries) -> Option<Analysis> {
    let mut settings = twin_settings();
    settings.strides.boundary = siana_core::metrics::StrideBoundary::MidStance;
    analyze(series, &settings, None, None, &mut ()).ok()
}

/// [`batch`] with its clipping restoration off (as `SIANA_TWIN_NO_CLIP`
/// does to [`batch`]): what the restoration moves.
#[allow(dead_code)]
pub fn batch_without_restoration(series: &ImuSeries) -> Option<Analysis> {
    let mut settings = twin_settings();
    if let siana_core::pipeline::TrajectoryMethod::Kalman(k) = &mut settings.strides.trajectory {
        k.clipping.enabled = false;
        k.declip.enabled = false;
    }
    analyze(series, &settings, None, None, &mut ()).ok()
}

/// Diagnosis (issue 17 item 3): `SIANA_PIVOT_M`, the stance pivot height
/// both the stream and its batch twin use, m (the default's part in their
/// difference).
fn pivot_probe_m() -> Option<f64> {
    std::env::var("SIANA_PIVOT_M")
        .ok()
        .and_then(|v| v.parse().ok())
}

/// The settings of [`batch`].
fn twin_settings() -> PipelineSettings {
    let mut settings = PipelineSettings::for_method(Method::CycleKalman);
    settings.metrics.mass_kg = Some(MASS_KG);
    settings.calibration.gait_acc_offset = false;
    if let EventDetector::Cycle(e) = &mut settings.events {
        e.step_min_length_m = f64::INFINITY;
    }
    if let siana_core::pipeline::TrajectoryMethod::Kalman(k) = &mut settings.strides.trajectory {
        if std::env::var_os("SIANA_TWIN_NO_CLIP").is_some() {
            k.clipping.enabled = false;
            k.declip.enabled = false;
        }
        if let Some(h) = pivot_probe_m() {
            k.pivot_height_m = h;
        }
        // Diagnosis (docs/streaming.md, "Where they disagree"): the batch
        // restoration's passes (`ClipSettings::passes`).
        if let Some(p) = std::env::var("SIANA_TWIN_PASSES")
            .ok()
            .and_then(|v| v.parse().ok())
        {
            k.clipping.passes = p;
        }
        // And the gyroscope's error density the trajectory assumes
        // (`KalmanSettings::gyro_noise_rad_s`): how much of a stance's tilt
        // the swing's other samples may take from the clipped ones.
        if let Some(v) = std::env::var("SIANA_TWIN_GYRO_NOISE")
            .ok()
            .and_then(|v| v.parse().ok())
        {
            k.gyro_noise_rad_s = v;
        }
    }
    settings
}

/// A shared-data CSV (`time_s` first, then the six columns) in the local frame.
pub fn load(path: &Path, frame: &SensorFrameSettings) -> ImuSeries {
    let text = std::fs::read_to_string(path).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|f| f.trim().parse().unwrap()).collect())
        .collect();
    let acc: Vec<[f64; 3]> = rows.iter().map(|r| [r[1], r[2], r[3]]).collect();
    let gyr: Vec<[f64; 3]> = rows.iter().map(|r| [r[4], r[5], r[6]]).collect();
    let mut series = frame.to_local(&acc, &gyr).unwrap();
    perturb(&mut series);
    series
}

/// Diagnosis (docs/streaming.md, "High-rate strides read long"): the
/// recording perturbed before both sides see it, to test a rate-dependent
/// sensor error against VICON. `SIANA_GYRO_LAG=τ` delays the gyroscope by
/// τ samples against the accelerometer (linear interpolation between
/// neighbours, |τ| ≤ 1; negative advances it): an attitude error `ω τ Δt`
/// at every sample, as a sample-time skew between the two sensors would
/// give. `SIANA_GYRO_SCALE=s` scales every rate by 1 + s: a tilt error
/// `s θ(t)` growing with the rotation, as a scale error would give.
pub fn perturb(series: &mut ImuSeries) {
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(tau) = var("SIANA_GYRO_LAG") {
        delay(&mut series.gyr_rad_s, tau);
    }
    // `SIANA_ACC_LAG=τ` delays the accelerometer the same way: with both
    // delayed by ½ both pass the same two-tap mean (the control of a
    // half-sample delay, which also low-passes).
    if let Some(tau) = var("SIANA_ACC_LAG") {
        delay(&mut series.acc_m_s2, tau);
    }
    if let Some(s) = var("SIANA_GYRO_SCALE") {
        for v in &mut series.gyr_rad_s {
            v.0 = v.0.map(|x| x * (1.0 + s));
        }
    }
}

/// `x` delayed by `tau` samples, |τ| ≤ 1 (else unchanged), by linear
/// interpolation between neighbours (negative: advanced).
fn delay(x: &mut [siana_core::math::Vec3], tau: f64) {
    if tau == 0.0 || tau.abs() > 1.0 || x.is_empty() {
        return;
    }
    let w: Vec<[f64; 3]> = x.iter().map(|v| v.0).collect();
    let n = w.len();
    for (k, out) in x.iter_mut().enumerate() {
        let j = if tau > 0.0 {
            k.saturating_sub(1)
        } else {
            (k + 1).min(n - 1)
        };
        let f = tau.abs();
        out.0 = core::array::from_fn(|i| (1.0 - f) * w[k][i] + f * w[j][i]);
    }
}

pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The `q` quantile of |v| (NaN if empty).
pub fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s: Vec<f64> = v.iter().map(|x| x.abs()).collect();
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * q).round() as usize]
}

/// The streaming tests' simulator suite: 12 strides at 1–5 m/s, two
/// seeds each, as `(speed, seed, recording)`.
pub fn simulator_suite() -> impl Iterator<Item = (f64, u64, SimulatedRecording)> {
    [1.0, 1.5, 2.5, 3.5, 5.0].into_iter().flat_map(|speed| {
        [1, 2].into_iter().map(move |seed| {
            let rec = simulate(&SimulationSettings {
                speed_m_s: speed,
                strides: 12,
                seed,
                ..Default::default()
            })
            .unwrap();
            (speed, seed, rec)
        })
    })
}
