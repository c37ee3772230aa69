//! `cargo bench -p siana-lab --bench pipeline`: speed and memory of the
//! pipeline, measured side by side in one run (the machines are shared and
//! noisy, so ratios matter more than absolute times).
//!
//! - calibration: the closed-form K_A solver vs the thesis's QHAdam, same rest;
//! - the whole pipeline per method on the bundled jog, on a simulated
//!   400 Hz device recording (1 minute) and on a simulated 10-minute run:
//!   wall time, real-time factor (recording seconds per second of
//!   computing) and peak heap (a counting allocator). The Kalman methods
//!   also run with the whole-recording RTS smoother (`…/whole` rows);
//! - the Kalman trajectory stage alone (stances given, strides read as the
//!   samples come), fixed-lag against whole-recording smoother, on the
//!   1- and 10-minute runs: peak heap, and how much the strides differ.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use siana_core::calibration::{calibrate, detect_rest, AccelerometerSolver, CalibrationSettings};
use siana_core::pipeline::{analyze, Method, PipelineSettings, TrajectoryMethod};
use siana_core::sensor::{ImuSeries, SensorFrameSettings};
use siana_core::stance::detect_stances;
use siana_core::strides::eskf::driver::estimate_each;
use siana_core::strides::eskf::KalmanSettings;
use siana_core::strides::eskf::SmootherSettings;
use siana_lab::sim::{simulate, SimulationSettings};

/// Counts live and peak heap bytes.
struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn load_example() -> ImuSeries {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/pyshoe-jog.csv");
    let text = std::fs::read_to_string(path).expect("the bundled example");
    let (mut acc, mut gyr) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.parse().expect("a number"))
            .collect();
        acc.push([v[1], v[2], v[3]]);
        gyr.push([v[4], v[5], v[6]]);
    }
    SensorFrameSettings::PYSHOE
        .to_local(&acc, &gyr)
        .expect("valid")
}

/// Every method, and the Kalman ones again with the whole-recording smoother.
fn variants() -> Vec<(String, PipelineSettings)> {
    let mut out = Vec::new();
    for method in Method::ALL {
        let settings = PipelineSettings::for_method(method);
        out.push((method.name().to_string(), settings));
        if let TrajectoryMethod::Kalman(_) = settings.strides.trajectory {
            let mut whole = settings;
            if let TrajectoryMethod::Kalman(k) = &mut whole.strides.trajectory {
                k.smoother = SmootherSettings::WHOLE_RECORDING;
            }
            out.push((format!("{}/whole", method.name()), whole));
        }
    }
    out
}

/// Median of `reps` timings of `f`, in seconds.
fn time<F: FnMut()>(reps: usize, mut f: F) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

/// Median time of `reps` runs of `f` and the peak heap of the first, bytes.
fn time_and_heap<F: FnMut()>(reps: usize, mut f: F) -> (f64, usize) {
    let mut heap = 0;
    let mut first = true;
    let t = time(reps, || {
        if first {
            heap = peak_heap(&mut f);
            first = false;
        } else {
            f();
        }
    });
    (t, heap)
}

/// Peak heap above what was live before `f`, in bytes.
fn peak_heap<F: FnMut()>(mut f: F) -> usize {
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    f();
    PEAK.load(Ordering::Relaxed) - base
}

fn main() {
    let jog = load_example();
    let device = simulate(&SimulationSettings {
        speed_m_s: 3.5,
        strides: 60,
        ..SimulationSettings::default()
    })
    .expect("simulate")
    .series;
    let long_run = simulate(&SimulationSettings {
        speed_m_s: 3.5,
        strides: 900,
        ..SimulationSettings::default()
    })
    .expect("simulate")
    .series;

    println!("calibration on the bundled jog's rest (median of 9):");
    let rest = detect_rest(&jog, &CalibrationSettings::default().rest).expect("rest");
    let mut closed = CalibrationSettings::default();
    closed.accelerometer.solver = AccelerometerSolver::ClosedForm;
    let mut qhadam = closed;
    qhadam.accelerometer.solver = AccelerometerSolver::Qhadam;
    let t_closed = time(9, || {
        calibrate(&jog, rest, &closed).expect("calibrate");
    });
    let t_qhadam = time(9, || {
        calibrate(&jog, rest, &qhadam).expect("calibrate");
    });
    println!("  closed-form K_A : {:>10.6} s", t_closed);
    println!(
        "  QHAdam K_A      : {:>10.6} s   ({:.0}× the closed form)",
        t_qhadam,
        t_qhadam / t_closed
    );

    // The long run is timed once: each Kalman run takes a good fraction of
    // a second there.
    for (name, series, reps) in [
        ("bundled jog, 200 Hz", &jog, 9),
        ("simulated device run, 400 Hz", &device, 9),
        ("simulated 10-minute run, 400 Hz", &long_run, 1),
    ] {
        println!(
            "\nwhole pipeline on the {name} ({} samples, {:.1} s), median of {reps}:",
            series.len(),
            series.duration_s()
        );
        println!(
            "  {:<16} {:>10} {:>14} {:>14}",
            "method", "time s", "× real time", "peak heap KiB"
        );
        for (label, settings) in variants() {
            let (t, heap) = time_and_heap(reps, || {
                analyze(series, &settings, None, None, &mut ()).expect("analyze");
            });
            println!(
                "  {:<16} {:>10.5} {:>14.0} {:>14.0}",
                label,
                t,
                series.duration_s() / t,
                heap as f64 / 1024.0
            );
        }
        println!(
            "  (input itself: {:.0} KiB: 6 × f64 per sample)",
            (series.len() * 48) as f64 / 1024.0
        );
    }

    trajectory_alone(&[("1-minute", &device), ("10-minute", &long_run)]);
    stride_changes(&long_run);
}

/// Peak heap of the Kalman trajectory itself: the stance detection (its
/// own O(n) stage) and then the filter + smoother with a sink that keeps
/// nothing, as the pipeline's stride readout does.
fn trajectory_alone(runs: &[(&str, &ImuSeries)]) {
    println!("\nKalman trajectory stage alone, peak heap KiB:");
    println!(
        "  {:<10} {:>16} {:>16} {:>16}",
        "run", "stance detection", "20 s lag", "whole recording"
    );
    let settings = KalmanSettings::default();
    for (name, series) in runs {
        let mut detection = None;
        let stances = peak_heap(|| {
            detection = Some(detect_stances(series, &settings.stance).expect("stances"));
        });
        let detection = detection.expect("detected");
        let rest_end = series.sample_rate_hz as usize; // 1 s
        let heap = |smoother| {
            let k = KalmanSettings {
                smoother,
                ..settings
            };
            peak_heap(|| {
                estimate_each(series, &detection, 0..rest_end, &k, |_, _| {}).expect("estimate");
            })
        };
        println!(
            "  {:<10} {:>16.0} {:>16.0} {:>16.0}",
            name,
            stances as f64 / 1024.0,
            heap(SmootherSettings::default()) as f64 / 1024.0,
            heap(SmootherSettings::WHOLE_RECORDING) as f64 / 1024.0
        );
    }
}

/// How much the strides of the fixed-lag smoother differ from the whole
/// recording's on the long run.
fn stride_changes(series: &ImuSeries) {
    let variants = variants();
    let strides = |label: &str| {
        let (_, settings) = variants
            .iter()
            .find(|(l, _)| l == label)
            .expect("a variant");
        analyze(series, settings, None, None, &mut ())
            .expect("analyze")
            .strides
    };
    let (windowed, whole) = (strides("gyro-zupt"), strides("gyro-zupt/whole"));
    let mut changes: Vec<f64> = windowed
        .iter()
        .zip(&whole)
        .map(|(a, b)| (a.stride_length_m - b.stride_length_m).abs())
        .collect();
    changes.sort_by(f64::total_cmp);
    let at = |q: f64| changes[((changes.len() - 1) as f64 * q) as usize] * 1000.0;
    println!(
        "\ngyro-zupt on the 10-minute run, 20 s lag vs whole recording: {} vs {} strides, \
         |Δ stride length| median {:.3} mm, p99 {:.3} mm, max {:.3} mm",
        windowed.len(),
        whole.len(),
        at(0.5),
        at(0.99),
        at(1.0)
    );
}
