//! Streaming toe-off (D_f) against the batch's (`--method gyro-zupt`
//! without the swing classification, the stream's twin: `common::stream`) and
//! against the truth: the simulator's exact toe-offs, gaitmap's mocap
//! (both feet) and, for agreement only, the PyShoe trials (no toe-off
//! reference there). Prints what it measures.
//!
//! The stream reads the toe-off with the batch's rules on the batch's
//! zero-phase signals (the backward pass over its history,
//! `stream::cycles`), so the toe-offs are the same samples but for
//! perturbations of mrad/s order: the stream's K_ω is the identity where
//! the batch fits one, its bias comes from its own rest, `f32` and the
//! history's 2 mrad/s quantum, the backward pass's start-up transient
//! (≤ e⁻⁸). Such a perturbation moves a minimum only where the trough is
//! flat within it, by a sample or two. Before the zero-phase reading
//! (causal filters, group delay compensated) the stream read 95 % of the
//! simulator's toe-offs 1–5 samples away from the batch's (mean −1.5
//! samples), and 4 of gaitmap's 61 by 9–11 samples (another minimum of a
//! two-minimum push-off).

mod common;

use common::stream::{batch, load, mean, quantile, simulator_suite, stream};
use siana_core::sensor::{ImuSeries, SensorFrameSettings};
use siana_lab::data::{data_dir_or_skip, pyshoe_trials};

/// The stream's toe-offs (one per emitted stride that has one), s.
fn stream_toe_offs(series: &ImuSeries) -> Vec<f64> {
    let fs = series.sample_rate_hz;
    let (strides, _) = stream(series);
    strides
        .iter()
        .filter_map(|st| st.events.toe_off)
        .map(|k| k as f64 / fs)
        .collect()
}

/// The batch's toe-offs, s.
fn batch_toe_offs(series: &ImuSeries) -> Vec<f64> {
    batch(series)
        .map(|a| {
            let fs = a.sample_rate_hz;
            a.events
                .right_toe_off
                .iter()
                .map(|&k| k as f64 / fs)
                .collect()
        })
        .unwrap_or_default()
}

/// (jogging, ≈ 0.25 s), so a toe-off cannot pair with its neighbour.
fn differences(detected: &[f64], reference: &[f64], tol_s: f64) -> Vec<f64> {
    detected
        .iter()
        .filter_map(|&d| {
            reference
                .iter()
                .map(|&r| d - r)
                .min_by(|x, y| x.abs().total_cmp(&y.abs()))
                .filter(|x| x.abs() <= tol_s)
        })
        .collect()
}

const PAIR_S: f64 = 0.1;

/// The toe-offs of `a` with one of `b` within [`PAIR_S`] (the same strides
/// for the accuracy comparison: the batch also reads the gait's first
/// toe-off, from standing, which the stream's strides do not include).
fn paired(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter()
        .copied()
        .filter(|&x| b.iter().any(|&y| (x - y).abs() <= PAIR_S))
        .collect()
}

fn rmse(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// Stream − batch toe-off differences of one data set, and the count of
/// stream toe-offs with no batch toe-off within [`PAIR_S`].
#[derive(Default)]
struct Agreement {
    stream: usize,
    delta: Vec<f64>,
}

impl Agreement {
    fn add(&mut self, stream: &[f64], batch: &[f64]) {
        self.stream += stream.len();
        self.delta.extend(differences(stream, batch, PAIR_S));
    }
    fn equal(&self) -> usize {
        self.delta.iter().filter(|d| d.abs() < 1e-9).count()
    }
    fn max(&self) -> f64 {
        quantile(&self.delta, 1.0)
    }
    /// The rules of the module doc: all but `flips` of the paired toe-offs
    /// the same sample, none more than `samples` apart.
    fn check(&self, what: &str, min_equal: f64, samples: f64, fs: f64) {
        assert!(
            self.equal() as f64 >= min_equal * self.delta.len() as f64,
            "{what}: {} of {} equal",
            self.equal(),
            self.delta.len()
        );
        // Half a sample of float slack on the sample times.
        assert!(
            self.max() <= (samples + 0.5) / fs,
            "{what}: {} s",
            self.max()
        );
    }
    fn print(&self, what: &str) {
        let exact = self.equal();
        eprintln!(
            "TOE-OFF stream vs batch, {what}: {} stream toe-offs, {} paired, {} equal; \
             |Δ| median {:.1} ms, p95 {:.1} ms, max {:.1} ms; mean Δ {:+.2} ms",
            self.stream,
            self.delta.len(),
            exact,
            1e3 * quantile(&self.delta, 0.5),
            1e3 * quantile(&self.delta, 0.95),
            1e3 * quantile(&self.delta, 1.0),
            1e3 * mean(&self.delta),
        );
    }
}

fn print_truth(what: &str, stream: &[f64], batch: &[f64]) {
    eprintln!(
        "TOE-OFF vs {what}: stream RMSE {:.1} ms (bias {:+.1} ms, n {}); \
         batch RMSE {:.1} ms (bias {:+.1} ms, n {})",
        1e3 * rmse(stream),
        1e3 * mean(stream),
        stream.len(),
        1e3 * rmse(batch),
        1e3 * mean(batch),
        batch.len(),
    );
}

#[test]
fn stream_toe_offs_agree_with_batch_on_the_simulator() {
    let mut agreement = Agreement::default();
    let (mut truth_s, mut truth_b) = (Vec::new(), Vec::new());
    for (speed, seed, rec) in simulator_suite() {
        let s = stream_toe_offs(&rec.series);
        let b = batch_toe_offs(&rec.series);
        agreement.add(&s, &b);
        let truth = &rec.truth.events.right_toe_off_s;
        let ds = differences(&s, truth, PAIR_S);
        let db = differences(&paired(&b, &s), truth, PAIR_S);
        eprintln!(
            "sim {speed} m/s seed {seed}: stream {} batch {} truth {}; vs truth stream bias {:+.1} ms, batch {:+.1} ms",
            s.len(),
            b.len(),
            truth.len(),
            1e3 * mean(&ds),
            1e3 * mean(&db)
        );
        truth_s.extend(ds);
        truth_b.extend(db);
    }
    agreement.print("simulator 1-5 m/s, 2 seeds");
    print_truth("simulator truth", &truth_s, &truth_b);
    // Every stream toe-off has the batch's (the same strides, the
    // agreement test), 95 % the same sample, none more than one apart.
    assert_eq!(agreement.delta.len(), agreement.stream);
    assert!(agreement.stream >= 100);
    agreement.check("simulator", 0.95, 1.0, 400.0);
    // As accurate as the batch: one-sample flips on ≤ 5 % of the
    // toe-offs move the RMSE by at most √0.05 · 2.5 ms = 0.56 ms.
    assert_eq!(truth_s.len(), truth_b.len());
    assert!(rmse(&truth_s) <= rmse(&truth_b) + 0.56e-3);
}

#[test]
fn stream_toe_offs_agree_with_batch_on_the_shared_recordings() {
    let Some(dir) = data_dir_or_skip("stream/batch toe-off agreement on shared data") else {
        return;
    };
    let mut gaitmap = Agreement::default();
    let (mut mocap_s, mut mocap_b) = (Vec::new(), Vec::new());
    for foot in ["left_foot", "right_foot"] {
        let path = dir.join("gaitmap-walk").join(format!("{foot}.csv"));
        let series = load(&path, &SensorFrameSettings::GAITMAP);
        let s = stream_toe_offs(&series);
        let b = batch_toe_offs(&series);
        gaitmap.add(&s, &b);
        for (x, d) in s.iter().zip(differences(&s, &b, PAIR_S)) {
            if d.abs() > 0.01 {
                eprintln!("DEBUG {foot} stream {x:.4} Δ {:.1} ms", 1e3 * d);
            }
        }
        let text = std::fs::read_to_string(path.with_extension("reference.csv")).unwrap();
        let truth: Vec<f64> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(3).unwrap().trim().parse().unwrap())
            .collect();
        mocap_s.extend(differences(&s, &truth, PAIR_S));
        mocap_b.extend(differences(&paired(&b, &s), &truth, PAIR_S));
    }
    let mut pyshoe = Agreement::default();
    for trial in pyshoe_trials(&dir) {
        let series = load(&trial, &SensorFrameSettings::PYSHOE);
        pyshoe.add(&stream_toe_offs(&series), &batch_toe_offs(&series));
    }
    gaitmap.print("gaitmap both feet");
    pyshoe.print("pyshoe all trials");
    print_truth("gaitmap mocap", &mocap_s, &mocap_b);
    // gaitmap: the same strides, 95 % the same sample, ≤ 1 apart.
    assert_eq!(gaitmap.delta.len(), gaitmap.stream);
    gaitmap.check("gaitmap", 0.95, 1.0, 204.8);
    // PyShoe (turns, stops, jogging; one trial's only rest at its end):
    // 97 % of the stream's toe-offs have a batch one (as 97 % of its
    // strides pair in stream_agreement.rs); of those 95 % the same
    // sample and none more than two apart (the calibration differs more
    // on real data than on the simulator's: module doc).
    assert!(pyshoe.delta.len() as f64 >= 0.97 * pyshoe.stream as f64);
    pyshoe.check("pyshoe", 0.95, 2.0, 200.0);
    // As accurate against mocap as the batch (flips: see the simulator).
    assert_eq!(mocap_s.len(), mocap_b.len());
    assert!(rmse(&mocap_s) <= rmse(&mocap_b) + (0.05f64).sqrt() / 204.8);
}
