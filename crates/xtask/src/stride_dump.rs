//! `cargo xtask strides`: one CSV row per reference stride of every
//! PyShoe trial with the default method's matched stride beside it, for
//! diagnosing a day's bias stride by stride (issue 17: 2017-12-15's
//! jogging). A development diagnostic, not part of the report.
//!
//! Columns: the trial, its day (the fold), its kind (jogging by the
//! trial's median stride time, as the report), whether a VICON hold
//! overlaps the reference stride, the reference stride's times, length,
//! mean speed and max foot height, the matched detected stride's times
//! and length (empty when unmatched), the stride-length change of the
//! track moved to the accelerometer (lever arm, empty when the fit
//! fails), and the trial's fitted lever arm (sensor frame, m).

//!
//! ## What it found (issue 17: 2017-12-15's jogging bias, measured)
//!
//! Default method, mid-stance strides without VICON holds, bias of the
//! stride length in cm (`cargo xtask strides --out s.csv --lever`, and
//! `--pivot-height-m 0.04` / `0.09`; analysed per day and speed band).
//! Days: 11-22 walking (n 312), 11-27 jogging (n 222), 12-15 jogging
//! (n 35), 12-15 walking (n 32).
//!
//! | candidate | 11-22 walk | 11-27 jog | 12-15 jog | 12-15 walk | verdict |
//! |---|---|---|---|---|---|
//! | as scored | −0.59 | −1.73 | −2.72 | −0.69 | 12-15 jog misses 2.25 |
//! | accelerometer scale: rest \|g\| | 9.804 | 9.801 | 9.796 m/s² | 9.796 | ≤ 0.08 % apart (≤ 1.2 mm on 1.5 m); the same day's walking reads as 11-22 (−0.43 % vs −0.53 % of length): not a scale error. No multi-pose recording of the PyShoe sensor exists (`pyshoe_multipose` applies a known error to the trials and simulates the poses), so its own scale cannot be calibrated |
//! | accelerometer range | — | peaks 6–7 g, single samples | 5.5–7.3 g | — | no clipping |
//! | pivot height 4 / 6.5 / 9 cm | −1.14 / −0.59 / −0.04 | −2.28 / −1.73 / −1.17 | −3.34 / −2.72 / −2.09 | −1.28 / −0.69 / −0.09 | +0.22–0.25 cm per cm on every day alike: moves all days, cannot explain one day's jogging |
//! | VICON track moved to the accelerometer (lever arm) | −0.22 | −1.37 | −2.01 | +0.09 | the arm takes 0.7 cm off 12-15's jog vs 0.36 on 11-27; 12-15's sensor is pitched 26° at rest (14–17° other days: another mount), its fitted forward arm 0.7–2.6 cm (1.9–4.1 cm other days); 18-02-28's held-out arms disagree (changes alternate −1.5 / +0.5 cm by parity): the fit is unsure there |
//! | mid-stance instant vs the reference's still centre | −35 / −23 ms | +5 / +10 ms | +5 / +10 ms | −47 / −30 ms | start/end offsets (median) identical on both jog days: not the cause |
//! | track scale | −0.53 % | — | — | −0.43 % | the same day's walking reads as 11-22: the track's scale on 12-15 is not off by more than ~0.1 % |
//! | speed | 1.00 m/s | 1.67 (63 of 222 strides < 1.5) | 1.89 (2 of 35 < 1.5) | 1.38 | same speed band, same bias: 1.5–2 m/s 11-27 −2.26 / 12-15 −2.40 (lever-moved −1.49 / −1.44); 11-27 reweighted to 12-15's speeds −2.08. The "jogging" kind is by trial, and 11-27's jogs hold walking-speed strides (−0.99): 0.35 cm of the 1.0 cm gap is composition |
//! | ≥ 2 m/s strides | — | −1.64 (n 61) | −3.83 (n 11, 10 from 18-02-28) | — | the rest of the gap: 11 strides; without a track spike 8 / −3.87 vs 11-27's 58 / −1.64 (1.5–2 m/s without a spike: −1.94 vs −2.27): 18-02-28's fast strides themselves. That trial's rest is 0.72 s (gyro < 0.1 rad/s from the start), the shortest with 11-27-11-13-41's 0.81 s, whose −2.80 cm is its day's worst: but calibrating five long-rest jogs (11-27-11-11-53, -23-18, -19-16, -22-22, 12-15-18-01-18) from their first 0.7 s instead of their whole rest (`siana analyze --rest 0:0.7` vs `--rest 0:END`, the binary before the clipping prior) shortens them by only 0.00–0.21 cm per stride: a short rest is not the cause either; what makes 18-02-28's fast strides short is not found |
//! | raw track spikes (> 12 m/s, the data README's cleaning rule) inside the stride | −0.61 (n 21) vs −0.59 | −0.58 (n 6) vs −1.76 | **−5.04 (n 5)** vs −2.33 (n 30) | −5.68 (n 1) vs −0.53 | on 12-15 the strides whose reference was interpolated over a spike read 5 cm short (worst −11.2 cm at 18-01-18 10.06 s, −7.7 at 18-02-28 13.88 s); elsewhere spikes do not bias. Without them 12-15 jog −2.33, lever-moved −1.64 |
//!
//! Verdict: no single physical cause of the analysis; the whole PyShoe
//! jogging reads ≈ 2 cm short at 1.5–2.2 m/s on both days (the simulator
//! reads −1.5 cm from sensor scale errors). 12-15 looks worse because
//! its jogs have no walking-speed strides, because of 11 strides
//! ≥ 2 m/s, and because 5 of its 35 strides have a reference interpolated
//! over a track spike (−5 cm). Nothing here is a rule: no constant was
//! changed.
//!
//! ## What the simulator and VICON said next (issue 17, measured)
//!
//! The simulator's own jogging bias is not the real one. With every
//! sensor error of `SensorErrors::default` but one removed (40 strides,
//! 400 Hz, seed 1, 2–5 m/s, strides landing to landing against the truth;
//! a throwaway probe, not kept): the default reads −0.56 … −0.65 %, of
//! which the accelerometer offset along gravity is the most (alone
//! −0.43 … −0.47 %: one rest cannot tell it from a scale, and 20 % of it is
//! taken as scale, `strides::inertial::offset_share`; with the true offset
//! given the default reads −0.16 … −0.20 %). That is a first-order error
//! (the opposite offset reads +0.35 … +0.45 %), and the PyShoe sensor's rest
//! reads 1 g within 0.08 % on every day. A 1 % scale error of the
//! gyroscope's pitch axis moves the strides by only +0.06 … +0.10 % (and
//! −0.07 … −0.10 % for −1 %); it read −0.6 … −1.2 % whatever its sign
//! only through the gait accelerometer offset (`calibration::gait::
//! accelerometer_offset`, before it fitted the gyro scale jointly, session 14), which took the rotation error for a 0.24 g
//! offset (−2.2, −0.9, −0.2 m/s², accepted: its standard-error gate sees
//! the strides' scatter, not a systematic error); a gyroscope clipped at
//! ±7 rad/s made it do the same (−1.3 % at 2 m/s), and with that offset
//! off the restored clipping reads 0.00–0.02 %. No jogging trial has an
//! accelerometer offset from the gait (none of their strides is flat), so
//! this does not reach the real jogging bias; on the walking trials
//! (offsets 0.01–0.43 m/s²) turning it off moves each trial's mean stride
//! by −0.9 … +1.2 cm, about zero on the day. Not changed here (left for the calibration's owner).
//!
//! The simulator's running mid-stance does not roll: with an ideal
//! sensor, moving its IMU 4–12 cm above the sole (the update keeping
//! 6.5 cm) moves its strides at 2–4 m/s by 0.00 % (walking ±0.1–0.2 %).
//! A real running foot rolls at 0.35–0.78 rad/s at the update samples, and
//! VICON (`crate::pivot`) reads the IMU's height above its rolling contact
//! there at 8.6 cm (2017-11-22, walking), 10.0 (2017-11-27) and 11.5 cm
//! (2017-12-15), not 6.5: the pivot height, measured on 2017-11-22 alone,
//! is the default since (the report's before/after table). Estimated
//! from the IMU alone (the horizontal velocity change over each contact
//! regressed on the pivot rate's change, a per-stance drift removed) h
//! reads the simulator's 6.2–6.5 cm and 6–11 cm on the PyShoe walks but
//! 2–6 cm on the jogs (a running contact is no roll without slip over its
//! whole length), so it is no per-recording rule. Loosening the running
//! update (`StanceSettings::lever_arm_m` 0.1 → 0.2 m) also takes the
//! jogging bias to −1.1 / −1.9 cm, but has no measurement behind it and
//! raises 2017-12-15's walking RMSE 3.2 → 3.6 cm: not adopted.
use std::fmt::Write as _;

use anyhow::Context;
use siana_cli::error::UsageError;
use siana_cli::input;
use siana_core::metrics::StrideBoundary;
use siana_core::pipeline::{PipelineSettings, TrajectoryMethod};
use siana_lab::eval::pool::Dataset;
use siana_lab::eval::{evaluate, EvaluationSettings};

use crate::accuracy::{aligned_strides, holds_of, read_vicon, DEFAULT_METHOD};
use crate::cli::StridesArgs;
use crate::folds::fold_of;
use crate::targets::strides_with_holds;
use crate::trials::{analysis_json_with, real_trials};

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.4}"))
}

pub fn run(args: &StridesArgs) -> anyhow::Result<()> {
    let data = match &args.data {
        Some(d) => d.clone(),
        None => siana_lab::data::data_dir().ok_or_else(|| {
            UsageError("the shared recordings were not found (--data DIR or SIANA_DATA_DIR)".into())
        })?,
    };
    if !data.is_dir() {
        return Err(UsageError(format!("--data {}: not a directory", data.display())).into());
    }
    let mut settings = PipelineSettings::for_method(DEFAULT_METHOD);
    settings.strides.boundary = StrideBoundary::MidStance;
    settings.metrics.mass_kg = Some(70.0);
    if let (Some(h), TrajectoryMethod::Kalman(k)) =
        (args.pivot_height_m, &mut settings.strides.trajectory)
    {
        k.pivot_height_m = h;
    }
    let mut out = String::from(
        "trial,day,kind,held,ref_start_s,ref_end_s,ref_still_end_s,ref_next_still_start_s,ref_length_m,ref_speed_m_s,ref_max_height_m,det_start_s,det_end_s,det_length_m,lever_change_m,lever_x_m,lever_y_m,lever_z_m\n",
    );
    for trial in real_trials(&data)? {
        let Some(dataset) = Dataset::of_reference(&trial.reference) else {
            continue;
        };
        if !matches!(dataset, Dataset::PyshoeWalking | Dataset::PyshoeJogging) {
            continue;
        }
        let series = input::load(&trial.path, &trial.frame)?;
        let analysis = analysis_json_with(&series, &trial, DEFAULT_METHOD, &settings)?;
        let evaluation = evaluate(&analysis, &trial.reference, &EvaluationSettings::default())?;
        let track = read_vicon(&trial)?;
        let holds = track
            .as_ref()
            .map(|t| holds_of(&series, t))
            .unwrap_or_default();
        let held = strides_with_holds(&trial.reference, &holds);
        let aligned = match &track {
            Some(t) if args.lever => aligned_strides(&trial, &series, t, &settings)?.ok(),
            _ => None,
        };
        let kind = match dataset {
            Dataset::PyshoeJogging => "jogging",
            _ => "walking",
        };
        let name = trial.name.rsplit('/').next().unwrap_or(&trial.name);
        for (i, s) in trial.reference.strides.iter().enumerate() {
            let r = &s.record;
            let (se, ns) = trial.reference.still_edges(i).unzip();
            let det = evaluation
                .strides
                .pairs
                .iter()
                .find(|p| p.reference_index == i)
                .and_then(|p| analysis.strides.get(p.detected_index));
            let change = aligned
                .as_ref()
                .and_then(|a| a.length_change_m.get(i).copied().flatten());
            let arm = aligned.as_ref().map(|a| a.alignment.lever_m);
            let _ = writeln!(
                out,
                "{name},{},{kind},{},{:.4},{:.4},{},{},{},{},{},{},{},{},{},{},{},{}",
                fold_of(name, dataset),
                held.get(i).copied().unwrap_or(false),
                r.start_s,
                r.end_s,
                opt(se),
                opt(ns),
                opt(r.stride_length_m),
                opt(r.mean_speed_m_s),
                opt(r.vertical_oscillation_m),
                opt(det.map(|d| d.start_s)),
                opt(det.map(|d| d.end_s)),
                opt(det.and_then(|d| d.stride_length_m)),
                opt(change),
                opt(arm.map(|a| a.x())),
                opt(arm.map(|a| a.y())),
                opt(arm.map(|a| a.z())),
            );
        }
        eprintln!("{name}");
    }
    std::fs::write(&args.out, out).with_context(|| format!("writing {}", args.out.display()))?;
    Ok(())
}
