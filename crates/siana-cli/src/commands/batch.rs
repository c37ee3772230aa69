//! `siana analyze DIR_OR_FILES… --out-dir OUT`: many recordings in
//! parallel (rayon), one JSON and one stride CSV each plus `summary.csv`.
//! Results are gathered in input order, so every file written is the same
//! whatever the number of threads; a failing recording is reported and the
//! others finish.

use std::io::Write;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use siana_core::metrics::Summary;

use super::runner::{analyze_file, Prepared};
use super::{interactive, write_file};
use crate::cli::AnalyzeArgs;
use crate::error::UsageError;
use crate::output::{self, Exporter, Report};

/// The recordings of a batch and where their results go.
pub struct Plan {
    pub out_dir: PathBuf,
    /// (recording, NAME) in processing order.
    pub recordings: Vec<(PathBuf, String)>,
    /// Files of the given directories that are not recordings.
    pub skipped: Vec<PathBuf>,
}

/// A file of a directory that is a reference or an output, not a recording.
pub fn is_companion(name: &str) -> bool {
    let lower = name.to_ascii_lowercase();
    [".reference.csv", ".vicon.csv", ".strides.csv"]
        .iter()
        .any(|s| lower.ends_with(s))
        || lower == "summary.csv"
}

/// The batch to run, or `None` for a single recording without `--out-dir`.
pub fn plan(args: &AnalyzeArgs) -> Result<Option<Plan>, UsageError> {
    let batch = args.inputs.len() > 1
        || args.report_batch.out_dir.is_some()
        || args.inputs.iter().any(|p| p.is_dir());
    if !batch {
        return Ok(None);
    }
    let Some(out_dir) = args.report_batch.out_dir.clone() else {
        return Err(UsageError(
            "several recordings (or a directory) are a batch: add --out-dir DIR for their results"
                .into(),
        ));
    };
    for (flag, given) in [
        ("--json", args.json.is_some()),
        ("--csv", args.csv.is_some()),
        ("--trajectory", args.trajectory.is_some()),
        ("--report", args.report_batch.report.is_some()),
        ("--timings", args.timings),
    ] {
        if given {
            return Err(UsageError(format!(
                "{flag} applies to one recording; with --out-dir every recording gets OUT/NAME.json and OUT/NAME.strides.csv"
            )));
        }
    }
    let mut recordings = Vec::new();
    let mut skipped = Vec::new();
    for input in &args.inputs {
        if !input.is_dir() {
            recordings.push(input.clone());
            continue;
        }
        let entries = std::fs::read_dir(input).map_err(|e| {
            UsageError(format!(
                "{}: cannot read the directory: {e}",
                input.display()
            ))
        })?;
        let mut found = Vec::new();
        for entry in entries {
            let path = entry
                .map_err(|e| UsageError(format!("{}: {e}", input.display())))?
                .path();
            let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let is_recording = path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
                || crate::input::npy::is_npy(&path);
            if !is_recording || path.is_dir() {
                continue;
            }
            if is_companion(name) {
                skipped.push(path);
            } else {
                found.push(path);
            }
        }
        if found.is_empty() {
            return Err(UsageError(format!(
                "{}: no *.csv or *.npy recording in this directory",
                input.display()
            )));
        }
        found.sort();
        recordings.extend(found);
    }
    skipped.sort();
    let mut named: Vec<(PathBuf, String)> = Vec::with_capacity(recordings.len());
    for path in recordings {
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .filter(|s| !s.is_empty())
            .ok_or_else(|| UsageError(format!("{}: not a file name", path.display())))?
            .to_string();
        if let Some((other, _)) = named.iter().find(|(_, n)| *n == name) {
            return Err(UsageError(format!(
                "{} and {} would both write {}/{name}.json: give recordings different names",
                other.display(),
                path.display(),
                out_dir.display()
            )));
        }
        named.push((path, name));
    }
    Ok(Some(Plan {
        out_dir,
        recordings: named,
        skipped,
    }))
}

/// What one recording gave.
struct Outcome {
    samples: usize,
    summary: Summary,
}

fn process(
    path: &Path,
    name: &str,
    out_dir: &Path,
    p: &Prepared,
    args: &AnalyzeArgs,
    bar: &ProgressBar,
) -> anyhow::Result<Outcome> {
    let warn = |text: &str| super::warn_above(bar, text);
    let done = analyze_file(path, p, args, false, &mut (), &warn)?;
    let (analysis, foot, samples) = (done.analysis, done.foot, done.samples);
    let input_path = path.display().to_string();
    let pose_path = p
        .model
        .and(args.calibration_file.as_ref())
        .map(|f| f.display().to_string());
    let report = Report {
        analysis: &analysis,
        input_path: &input_path,
        preset: args.frame.preset().name(),
        foot,
        samples,
        method: p.method.name(),
        requested_boundary: p.settings.strides.boundary,
        leg_length_given: p.settings.metrics.leg_length_m.is_some(),
        pose_calibration: pose_path.as_deref(),
    };
    write_file(
        &out_dir.join(format!("{name}.json")),
        &output::json::Json.render(&report)?,
    )?;
    write_file(
        &out_dir.join(format!("{name}.strides.csv")),
        &output::csv::Csv.render(&report)?,
    )?;
    Ok(Outcome {
        samples,
        summary: analysis.summary,
    })
}

/// The columns of summary.csv; the running dynamics' means are appended
/// after `error` (columns are only ever added).
pub const SUMMARY_HEADER: [&str; 32] = [
    "file",
    "status",
    "samples",
    "duration_s",
    "stride_count",
    "step_count",
    "distance_m",
    "mean_step_time_s",
    "mean_stride_time_s",
    "mean_stance_time_s",
    "mean_swing_time_s",
    "mean_stride_length_m",
    "mean_vertical_oscillation_m",
    "mean_speed_m_s",
    "mean_mean_speed_m_s",
    "mean_landing_force_n",
    "mean_takeoff_force_n",
    "mean_energy_j",
    "mean_power_w",
    "json",
    "error",
    "mean_peak_vertical_force_bw",
    "mean_peak_vertical_force_n",
    "mean_com_vertical_oscillation_m",
    "mean_vertical_ratio_pct",
    "mean_vertical_stiffness_kn_m",
    "mean_leg_stiffness_kn_m",
    "mean_running_power_w",
    "mean_running_power_w_kg",
    "mean_grade_pct",
    "mean_impact_peak_g",
    "mean_braking_peak_g",
];

/// Columns up to and including `error`.
const BEFORE_APPENDED: usize = 21;

fn summary_row(file: &str, name: &str, result: &Result<Outcome, String>) -> Vec<String> {
    let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    match result {
        Ok(o) => {
            let s = &o.summary;
            let mut row = vec![
                file.to_string(),
                "ok".to_string(),
                o.samples.to_string(),
                s.duration_s.to_string(),
                s.stride_count.to_string(),
                s.step_count.to_string(),
                s.distance_m.to_string(),
            ];
            row.extend(
                [
                    s.mean_step_time_s,
                    s.mean_stride_time_s,
                    s.mean_stance_time_s,
                    s.mean_swing_time_s,
                    s.mean_stride_length_m,
                    s.mean_vertical_oscillation_m,
                    s.mean_speed_m_s,
                    s.mean_stride_speed_m_s,
                    s.mean_landing_force_n,
                    s.mean_takeoff_force_n,
                    s.mean_energy_j,
                    s.mean_power_w,
                ]
                .map(opt),
            );
            row.push(format!("{name}.json"));
            row.push(String::new());
            row.extend(
                [
                    s.mean_peak_vertical_force_bw,
                    s.mean_peak_vertical_force_n,
                    s.mean_com_vertical_oscillation_m,
                    s.mean_vertical_ratio_pct,
                    s.mean_vertical_stiffness_kn_m,
                    s.mean_leg_stiffness_kn_m,
                    s.mean_running_power_w,
                    s.mean_running_power_w_kg,
                    s.mean_grade_pct,
                    s.mean_impact_peak_g,
                    s.mean_braking_peak_g,
                ]
                .map(opt),
            );
            row
        }
        Err(msg) => {
            let mut row = vec![file.to_string(), "failed".to_string()];
            row.resize(BEFORE_APPENDED - 1, String::new());
            row.push(msg.clone());
            row.resize(SUMMARY_HEADER.len(), String::new());
            row
        }
    }
}

pub fn run(args: &AnalyzeArgs, p: &Prepared, plan: &Plan) -> anyhow::Result<()> {
    let out = &plan.out_dir;
    std::fs::create_dir_all(out).map_err(|e| {
        UsageError(format!(
            "{}: cannot create the output directory: {e}",
            out.display()
        ))
    })?;
    if !plan.skipped.is_empty() && !args.quiet {
        eprintln!(
            "siana: skipped {} {} that are references or outputs, not recordings (*.reference.csv, *.vicon.csv, *.strides.csv, summary.csv)",
            plan.skipped.len(),
            if plan.skipped.len() == 1 { "file" } else { "files" }
        );
    }
    let n = plan.recordings.len();
    let bar = if interactive(args.quiet) {
        let bar = ProgressBar::new(n as u64);
        bar.set_style(
            ProgressStyle::with_template("{spinner} [{bar:30}] {pos}/{len} recordings {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    let job = || -> Vec<(anyhow::Result<Outcome>, bool)> {
        plan.recordings
            .par_iter()
            .map(|(path, name)| {
                let r = process(path, name, out, p, args, &bar);
                bar.inc(1);
                let usage = r
                    .as_ref()
                    .err()
                    .is_some_and(|e| crate::error::exit_code(e) == 2);
                (r, usage)
            })
            .collect()
    };
    let results = match args.report_batch.jobs {
        Some(0) => return Err(UsageError("--jobs must be at least 1".into()).into()),
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(j)
            .build()
            .map_err(|e| anyhow::anyhow!("cannot start {j} worker threads: {e}"))?
            .install(job),
        None => job(),
    };
    bar.finish_and_clear();

    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(SUMMARY_HEADER)?;
    let (mut failed, mut failed_usage) = (0, 0);
    let mut table = String::new();
    for ((path, name), (result, usage)) in plan.recordings.iter().zip(results) {
        let file = path.display().to_string();
        let result = result.map_err(|e| {
            // Every error of a recording names its file already.
            eprintln!("siana: error: {e:#}");
            failed += 1;
            failed_usage += usize::from(usage);
            format!("{e:#}")
        });
        if let Ok(o) = &result {
            table.push_str(&format!(
                "{file}: {} strides, {:.1} m, mean stride length {}\n",
                o.summary.stride_count,
                o.summary.distance_m,
                o.summary
                    .mean_stride_length_m
                    .map_or("—".into(), |v| format!("{v:.3} m"))
            ));
        }
        w.write_record(summary_row(&file, name, &result))?;
    }
    let summary = out.join("summary.csv");
    write_file(&summary, &w.into_inner()?)?;
    if !args.quiet {
        let mut stdout = std::io::stdout().lock();
        writeln!(
            stdout,
            "{table}{} of {n} recordings analysed; summary in {}",
            n - failed,
            summary.display()
        )?;
        stdout.flush()?;
    }
    if failed == 0 {
        Ok(())
    } else {
        let msg = format!(
            "{failed} of {n} recordings failed (see {})",
            summary.display()
        );
        if failed_usage == failed {
            Err(UsageError(msg).into())
        } else {
            Err(anyhow::anyhow!(msg))
        }
    }
}
