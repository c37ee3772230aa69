//! `siana analyze --stream FILE|-`: the bounded-memory driver
//! (`siana_core::stream`) fed one CSV line at a time, each stride printed
//! as one JSON line the moment it completes, then one summary line
//! (docs/output.md, "Streamed strides"). With `-` the samples are read
//! from standard input as they arrive (a Bluetooth bridge, `tail -f`).
//!
//! The CSV conventions are `input.rs`'s (header names, `#` comments,
//! `time_s` optional, the same range limits); the reading is line by line
//! here because `input::parse_csv` needs the whole text.

use std::fs::File;
use std::io::{Read, Write};

use serde::Serialize;
use siana_core::metrics::{StrideMetrics, Summary};
use siana_core::pipeline::SensorYaw;
use siana_core::stream::{StreamAnalyzer, StreamSettings, StreamStride};

use crate::cli::{AnalyzeArgs, MethodArg};
use crate::error::UsageError;
use crate::input::columns::Header;
use crate::input::npy;
use crate::input::reader::{for_each_row, Row};
use crate::input::{Foot, MAX_ACC_M_S2, MAX_GYRO_RAD_S};

/// A stride's events named by the foot they belong to: for a right-foot
/// sensor the four keys of `siana-stream/1`; for a left-foot sensor its
/// own landings and toe-off under `left_*` keys and the right landing felt
/// through the body under `right_initial_contact_s`.
#[derive(Serialize)]
struct StrideEvents {
    #[serde(skip_serializing_if = "Option::is_none")]
    right_initial_contact_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    next_right_initial_contact_s: Option<f64>,
    #[serde(skip_serializing_if = "skip_right_toe_off")]
    right_toe_off_s: Option<Option<f64>>,
    left_initial_contact_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    next_left_initial_contact_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    left_toe_off_s: Option<Option<f64>>,
}

fn skip_right_toe_off(v: &Option<Option<f64>>) -> bool {
    v.is_none()
}

impl StrideEvents {
    /// The sensor foot's landings `start`, `end` and toe-off, and the other
    /// foot's landing felt through the body, under the keys of `foot`.
    fn new(foot: Foot, start: f64, end: f64, toe_off: Option<f64>, other: Option<f64>) -> Self {
        match foot {
            Foot::Right | Foot::Auto => StrideEvents {
                right_initial_contact_s: Some(start),
                next_right_initial_contact_s: Some(end),
                right_toe_off_s: Some(toe_off),
                left_initial_contact_s: other,
                next_left_initial_contact_s: None,
                left_toe_off_s: None,
            },
            Foot::Left => StrideEvents {
                right_initial_contact_s: other,
                next_right_initial_contact_s: None,
                right_toe_off_s: None,
                left_initial_contact_s: Some(start),
                next_left_initial_contact_s: Some(end),
                left_toe_off_s: Some(toe_off),
            },
        }
    }
}

#[derive(Serialize)]
struct StrideLine<'a> {
    record: &'static str,
    stride: &'a StrideMetrics,
    events: StrideEvents,
    /// Mid-stance instants the trajectory was read between, s.
    mid_stances_s: Option<[f64; 2]>,
    emitted_at_s: f64,
    summary: &'a Summary,
}

#[derive(Serialize)]
struct Rest {
    rest_s: [f64; 2],
    provisional: bool,
    /// Appended: `rest` (a still period) or `gait` (none in the first
    /// strides: calibrated from their gait, `rest_s` the first stance).
    source: &'static str,
}

#[derive(Serialize)]
struct SummaryLine<'a> {
    record: &'static str,
    format: &'static str,
    samples: u64,
    sample_rate_hz: f64,
    /// The foot that carries the sensor.
    foot: &'static str,
    calibration: Option<Rest>,
    summary: &'a Summary,
    /// Appended: the multi-pose calibration file applied, or null.
    pose_calibration: Option<String>,
    /// Appended: the batch's `summary.notes` the stream has (so far: the
    /// calibration from the gait).
    notes: Vec<String>,
}

/// Version of the JSON-lines records.
pub const FORMAT: &str = "siana-stream/1";

fn refuse(what: &str) -> anyhow::Result<()> {
    Err(UsageError(format!("--stream does not support {what}")).into())
}

pub fn run(args: &AnalyzeArgs) -> anyhow::Result<()> {
    if args.method != MethodArg::GyroZupt {
        return refuse("--method (it streams the default method, gyro-zupt)");
    }
    if args.gyro_range.is_some() {
        return refuse(
            "--gyro-range (the stream finds clipped readings in the data only: docs/streaming.md)",
        );
    }
    if args.json.is_some() || args.csv.is_some() || args.trajectory.is_some() {
        return refuse("--json/--csv/--trajectory (it prints JSON lines on stdout)");
    }
    if args.quiet || args.timings {
        return refuse("--quiet or --timings (the JSON lines are the output)");
    }
    if args.beta.is_some() || args.calibration.rest.is_some() {
        return refuse("--beta or --rest (the rest is found in the stream)");
    }
    let [input] = args.inputs.as_slice() else {
        return refuse("several inputs (give one file, or - for standard input)");
    };
    if args.report_batch.out_dir.is_some() || args.report_batch.report.is_some() {
        return refuse("--out-dir or --report (it prints JSON lines on stdout)");
    }
    // The stream keeps the axes as they are: `--sensor-yaw 0` says just that.
    if args
        .sensor_yaw
        .as_deref()
        .is_some_and(|v| SensorYaw::parse(v).ok() != Some(SensorYaw::Given(0.0)))
    {
        return refuse(
            "--sensor-yaw other than 0 (it keeps the sensor's axes as they are: turn them with --axes)",
        );
    }
    if args.frame.axes_auto() {
        return refuse(
            "--axes auto (it needs the rest and the strides before the first sample is analysed: give the axes, e.g. with --preset)",
        );
    }
    if args.frame.foot == Foot::Auto {
        return refuse(
            "--foot auto (it reads the whole recording both ways: give --foot left or right)",
        );
    }
    let input_frame = args.frame.input_frame()?;
    let foot = input_frame.foot;
    let frame = input_frame.settings;
    let mut settings = StreamSettings::new(frame);
    settings.metrics.mass_kg = args.mass;
    settings.metrics.energy_constant = args.energy_constant;
    let mut pose_file = false;
    if let Some(path) = &args.calibration_file {
        match siana_cli::calibration_file::load_saved(path)? {
            siana_cli::calibration_file::Saved::Rest(saved) => {
                settings.calibration = Some(saved.calibration);
            }
            // The device model, on the samples as the CLI pushes them (a
            // left foot's mirrored to a right foot's, as the batch reads it).
            siana_cli::calibration_file::Saved::Poses(model) => {
                let model = crate::input::foot::model_for(&model, foot);
                settings.device = Some((&model).into());
                pose_file = true;
            }
        }
    }
    let name = input.display().to_string();
    let fs = frame.sample_rate_hz;
    let mut out = std::io::stdout().lock();
    let mut print = |s: &StreamStride, summary: &Summary| -> anyhow::Result<()> {
        let t = |k: usize| k as f64 / fs;
        let line = StrideLine {
            record: "stride",
            stride: &s.metrics,
            events: StrideEvents::new(
                foot,
                t(s.events.start),
                t(s.events.end),
                s.events.toe_off.map(t),
                s.events.left_contact.map(t),
            ),
            mid_stances_s: s.mid_stances.map(|(a, b)| [t(a), t(b)]),
            emitted_at_s: s.emitted_at as f64 / fs,
            summary,
        };
        let mut text = serde_json::to_vec(&line)?;
        text.push(b'\n');
        // One write per line, flushed: a reader sees each stride at once.
        out.write_all(&text)?;
        out.flush()?;
        Ok(())
    };

    // The library's reader (BOM, CRLF, delimiters, decimal commas, exact
    // line numbers), one row at a time as the lines arrive.
    let mut last_time: Option<f64> = None;
    let mut samples = 0u64;
    // The header decides the units the flags leave open (and names the
    // columns in messages); the analyzer is built from it before the
    // first sample.
    let header: std::cell::RefCell<Option<Header>> = Default::default();
    struct Ready {
        analyzer: Box<StreamAnalyzer>,
        ka: f64,
        kg: f64,
        /// Raw columns a left foot negates (its mirror to a right foot).
        acc_mirror: [f64; 3],
        gyr_mirror: [f64; 3],
        names: [String; 6],
    }
    let mut ready: Option<Ready> = None;
    let mut notes: Vec<String> = Vec::new();
    let mut on_row = |row: &Row| -> anyhow::Result<()> {
        if ready.is_none() {
            let h = header.borrow();
            let (frame, n) = crate::input::apply_unit_hints(&input_frame, h.as_ref(), &name);
            notes.extend(n);
            let mut s = settings;
            s.frame = frame;
            let analyzer =
                Box::new(StreamAnalyzer::new(&s).map_err(|e| UsageError(format!("{e}")))?);
            let (mut acc_mirror, mut gyr_mirror) = ([1.0; 3], [1.0; 3]);
            if foot == Foot::Left {
                acc_mirror[frame.axes.0[0].column as usize] = -1.0;
                gyr_mirror[frame.axes.0[1].column as usize] = -1.0;
                gyr_mirror[frame.axes.0[2].column as usize] = -1.0;
            }
            ready = Some(Ready {
                analyzer,
                ka: frame.acc_unit.to_m_s2(),
                kg: frame.gyro_unit.to_rad_s(),
                acc_mirror,
                gyr_mirror,
                names: core::array::from_fn(|k| {
                    h.as_ref().map_or_else(
                        || crate::input::COLUMNS[k].to_string(),
                        |h| h.names[k].clone(),
                    )
                }),
            });
        }
        let Some(r) = ready.as_mut() else {
            return Ok(());
        };
        let line_no = row.line;
        let v = [
            row.acc[0], row.acc[1], row.acc[2], row.gyr[0], row.gyr[1], row.gyr[2],
        ];
        for (k, &x) in v.iter().enumerate() {
            let (si, limit) = match k < 3 {
                true => (x * r.ka, MAX_ACC_M_S2),
                false => (x * r.kg, MAX_GYRO_RAD_S),
            };
            if si.abs() > limit {
                return Err(UsageError(format!(
                    "{name}: line {line_no}, column '{}': {x} is beyond any IMU's range; check --acc-unit/--gyro-unit or the data",
                    r.names[k]
                ))
                .into());
            }
        }
        if let Some(t) = row.time_s {
            if let Some(prev) = last_time {
                let dt = t - prev;
                if !(dt > 0.0 && dt <= 1.5 / fs) {
                    return Err(UsageError(format!(
                        "{name}: line {line_no}, column 'time_s': step of {dt:.6} s; at {fs} Hz each step should be {:.6} s (samples missing, out of order, or a wrong --rate)",
                        1.0 / fs
                    ))
                    .into());
                }
            }
            last_time = Some(t);
        }
        samples += 1;
        let f = |x: f64| x as f32;
        let (am, gm) = (r.acc_mirror, r.gyr_mirror);
        if let Some(s) = r.analyzer.push(
            [f(v[0] * am[0]), f(v[1] * am[1]), f(v[2] * am[2])],
            [f(v[3] * gm[0]), f(v[4] * gm[1]), f(v[5] * gm[2])],
        ) {
            print(&s, &r.analyzer.summary())?;
        }
        Ok(())
    };
    if npy::is_npy(input) {
        // A binary array is read whole (it holds no lines to wait for) and
        // has no header; its samples are pushed one by one as a CSV's rows.
        let rec = npy::read_npy(input)?;
        for (k, (&acc, &gyr)) in rec.acc.iter().zip(&rec.gyr).enumerate() {
            let time_s = rec.time_s.as_ref().map(|t| t[k]);
            on_row(&Row {
                line: k as u64 + 1,
                acc,
                gyr,
                time_s,
            })?;
        }
    } else {
        // No BufReader: the reader reads in chunks of its own, and a buffer
        // here would only copy every byte once more.
        let reader: Box<dyn Read> = if name == "-" {
            Box::new(std::io::stdin().lock())
        } else {
            let f =
                File::open(input).map_err(|e| UsageError(format!("{name}: cannot read: {e}")))?;
            Box::new(f)
        };
        let on_header = |h: &Header| -> anyhow::Result<()> {
            *header.borrow_mut() = Some(h.clone());
            Ok(())
        };
        for_each_row(reader, &name, &args.frame.csv()?, on_header, on_row)?;
    }
    if let Some(path) = args.calibration_file.as_ref().filter(|_| pose_file) {
        notes.push(siana_cli::output::pose_note(&path.display().to_string()));
    }
    for n in &notes {
        eprintln!("siana: note: {n}");
    }
    // A header and no sample: an analyzer that saw nothing.
    let mut analyzer = match ready {
        Some(r) => r.analyzer,
        None => Box::new(StreamAnalyzer::new(&settings).map_err(|e| UsageError(format!("{e}")))?),
    };
    let mut failed: Option<anyhow::Error> = None;
    let summary = analyzer.finish(|s, summary| {
        if failed.is_none() {
            failed = print(&s, summary).err();
        }
    });
    if let Some(e) = failed {
        return Err(e);
    }
    let calibration = analyzer.rest().map(|r| Rest {
        rest_s: [r.start as f64 / fs, r.end as f64 / fs],
        provisional: r.provisional,
        source: if r.gait { "gait" } else { "rest" },
    });
    let mut summary_notes = Vec::new();
    if let Some(note) = analyzer.rest().and_then(|r| r.note()) {
        eprintln!("siana: note: {note}");
        summary_notes.push(note.to_string());
    }
    if calibration.is_none() && settings.calibration.is_none() {
        eprintln!("siana: warning: {name}: no still period and no gait (3 stances in 2.7 s) found to calibrate from; no strides were analysed");
    }
    let line = SummaryLine {
        record: "summary",
        format: FORMAT,
        samples,
        sample_rate_hz: fs,
        foot: foot.name(),
        calibration,
        summary: &summary,
        pose_calibration: pose_file
            .then(|| {
                args.calibration_file
                    .as_ref()
                    .map(|p| p.display().to_string())
            })
            .flatten(),
        notes: summary_notes,
    };
    let mut text = serde_json::to_vec(&line)?;
    text.push(b'\n');
    let mut out = std::io::stdout().lock();
    out.write_all(&text)?;
    out.flush()?;
    Ok(())
}
