//! `siana.simulate`: a recording with exact truth from siana-lab's
//! simulator, as `siana simulate` writes it.

use pyo3::prelude::*;
use pyo3::types::PyBytes;
use siana_cli::error::UsageError;
use siana_cli::input;
use siana_lab::sim::{self, SensorErrors, SimulationSettings};

use crate::options::preset;
use crate::value_error;

/// The truth trajectory's rate: the sample rate decimated by the whole
/// factor that brings it closest to 100 Hz (as `siana simulate` chooses it;
/// the simulator needs a divisor of the sample rate).
fn trajectory_rate_hz(sample_rate_hz: f64) -> f64 {
    let factor = (sample_rate_hz / 100.0).round().max(1.0);
    sample_rate_hz / factor
}

/// Settings of one simulated recording (the `siana simulate` flags).
struct Request {
    speed_m_s: f64,
    strides: usize,
    seed: u64,
    preset: String,
    rate_hz: Option<f64>,
    mass_kg: f64,
    mount_pitch_deg: Option<f64>,
    ideal: bool,
    impacts: bool,
}

/// The recording's rows in the preset's units and axes, exactly as the CSV
/// `siana simulate` writes reads back, its rate and the truth JSON.
fn run(r: &Request) -> Result<(Vec<u8>, f64, String), UsageError> {
    let mut frame = preset(&r.preset)?.frame();
    if let Some(rate) = r.rate_hz {
        frame.sample_rate_hz = rate;
    }
    let mut settings = SimulationSettings {
        speed_m_s: r.speed_m_s,
        strides: r.strides,
        seed: r.seed,
        sample_rate_hz: frame.sample_rate_hz,
        trajectory_rate_hz: trajectory_rate_hz(frame.sample_rate_hz),
        mass_kg: r.mass_kg,
        ..SimulationSettings::default()
    };
    if let Some(pitch) = r.mount_pitch_deg {
        settings.mounting.pitch_deg = pitch;
    }
    if r.ideal {
        settings.errors = SensorErrors::NONE;
    }
    if !r.impacts {
        settings.impact_scale = 0.0;
    }
    let err = |e: sim::SimError| UsageError(e.to_string());
    let rec = sim::simulate(&settings).map_err(err)?;
    // Through the CSV text, so the array equals what analyze reads from the
    // file `siana simulate` writes (the CSV rounds to its printed digits).
    let mut csv = Vec::new();
    sim::write_csv(&mut csv, &rec.series, &frame).map_err(err)?;
    let text = String::from_utf8(csv).map_err(|e| UsageError(e.to_string()))?;
    let raw = input::parse_csv(&text, "<simulated>")?;
    let mut samples = Vec::with_capacity(raw.acc.len() * 48);
    for (a, g) in raw.acc.iter().zip(&raw.gyr) {
        for v in a.iter().chain(g) {
            samples.extend_from_slice(&v.to_ne_bytes());
        }
    }
    let mut truth = Vec::new();
    sim::write_truth_json(&mut truth, &rec.truth).map_err(err)?;
    let truth = String::from_utf8(truth).map_err(|e| UsageError(e.to_string()))?;
    Ok((samples, frame.sample_rate_hz, truth))
}

/// Simulates a recording; returns (rows as native float64 bytes, rate in
/// Hz, truth JSON). The Python layer wraps it.
#[pyfunction]
#[pyo3(signature = (speed_m_s, strides, seed, preset, rate_hz, mass_kg, mount_pitch_deg, ideal, impacts))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    speed_m_s: f64,
    strides: usize,
    seed: u64,
    preset: String,
    rate_hz: Option<f64>,
    mass_kg: f64,
    mount_pitch_deg: Option<f64>,
    ideal: bool,
    impacts: bool,
) -> PyResult<(Bound<'py, PyBytes>, f64, String)> {
    let request = Request {
        speed_m_s,
        strides,
        seed,
        preset,
        rate_hz,
        mass_kg,
        mount_pitch_deg,
        ideal,
        impacts,
    };
    let (samples, rate, truth) = py.detach(|| run(&request)).map_err(value_error)?;
    Ok((PyBytes::new(py, &samples), rate, truth))
}
