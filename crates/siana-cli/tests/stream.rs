//! `siana analyze --stream`: strides come out as JSON lines while the
//! input is still arriving, and a file and a pipe give the same lines.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use siana_core::sensor::SensorFrameSettings;
use siana_lab::sim::{simulate, write_csv, SimulationSettings};

/// A simulated jog in the device's own units (mG, mdeg/s, 400 Hz).
fn device_csv(strides: usize) -> String {
    let rec = simulate(&SimulationSettings {
        speed_m_s: 2.5,
        strides,
        seed: 7,
        ..Default::default()
    })
    .unwrap();
    let mut out = Vec::new();
    write_csv(&mut out, &rec.series, &SensorFrameSettings::SIANA).unwrap();
    String::from_utf8(out).unwrap()
}

fn siana() -> Command {
    Command::new(env!("CARGO_BIN_EXE_siana"))
}

/// Writes `contents` to `DIR/NAME` under the test scratch directory.
fn scratch_file(dir: &str, name: &str, contents: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

/// `siana analyze --stream [EXTRA…] PATH`, which must succeed: its stdout.
fn stream_file(path: &std::path::Path, extra: &[&std::ffi::OsStr]) -> Vec<u8> {
    let out = siana()
        .args(["analyze", "--stream"])
        .args(extra)
        .arg(path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

#[test]
fn a_stride_line_arrives_before_stdin_is_closed() {
    let csv = device_csv(8);
    let lines: Vec<&str> = csv.lines().collect();
    let mut child = siana()
        .args(["analyze", "--stream", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel::<String>();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            if tx.send(line.unwrap()).is_err() {
                break;
            }
        }
    });
    let mut stdin = child.stdin.take().unwrap();
    // Write the first 80 % (10 s rest + 6 of the 8 strides), line by line,
    // keep stdin open and wait for a stride line: a driver that waited for
    // the end of input would send nothing and the wait would time out.
    let written = lines.len() * 8 / 10;
    for l in &lines[..written] {
        writeln!(stdin, "{l}").unwrap();
    }
    stdin.flush().unwrap();
    let line = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("no stride line while stdin was open");
    let v: serde_json::Value = serde_json::from_str(&line).unwrap();
    assert_eq!(v["record"], "stride");
    assert_eq!(v["stride"]["index"], 0);
    // Latency (issue 7: at most one stride + 0.5 s after the stride ends),
    // in samples of the input: the line came by the sample written last.
    let end_s = v["stride"]["end_s"].as_f64().unwrap();
    let stride_s = v["stride"]["stride_time_s"].as_f64().unwrap();
    let emitted_s = v["emitted_at_s"].as_f64().unwrap();
    assert!(
        emitted_s - end_s <= stride_s + 0.5,
        "{emitted_s} {end_s} {stride_s}"
    );
    // It was emitted at a sample already written (header: line 0).
    assert!(emitted_s <= (written - 1) as f64 / 400.0, "{emitted_s}");
    // The rest of the input.
    for l in &lines[written..] {
        writeln!(stdin, "{l}").unwrap();
    }
    drop(stdin);
    let rest: Vec<String> = rx.iter().collect();
    reader.join().unwrap();
    assert!(child.wait().unwrap().success());
    let last: serde_json::Value = serde_json::from_str(rest.last().unwrap()).unwrap();
    assert_eq!(last["record"], "summary");
    assert_eq!(last["format"], "siana-stream/1");
}

#[test]
fn file_and_pipe_give_the_same_lines() {
    let csv = device_csv(6);
    let path = scratch_file("stream", "jog.csv", &csv);
    let from_file = stream_file(&path, &[]);
    let mut child = siana()
        .args(["analyze", "--stream", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(csv.as_bytes())
        .unwrap();
    let from_pipe = child.wait_with_output().unwrap();
    assert_eq!(from_file, from_pipe.stdout);
    let text = String::from_utf8(from_file).unwrap();
    let records: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    // 6 simulated strides: 5 or 6 complete (the first landing after the
    // rest may open the first stride), one summary line at the end.
    let strides = records.iter().filter(|r| r["record"] == "stride").count();
    assert!((5..=6).contains(&strides), "{strides}");
    assert_eq!(records.last().unwrap()["record"], "summary");
    assert_eq!(
        records.last().unwrap()["summary"]["stride_count"]
            .as_u64()
            .unwrap() as usize,
        strides + 1
    );
}

#[test]
fn stdin_without_stream_and_unsupported_flags_are_usage_errors() {
    for args in [
        vec!["analyze", "-"],
        vec!["analyze", "--stream", "--method", "seed", "-"],
        vec!["analyze", "--stream", "--json", "x.json", "-"],
        vec!["analyze", "--stream", "--quiet", "-"],
    ] {
        let out = siana().args(&args).stdin(Stdio::null()).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn a_saved_calibration_streams_the_same_strides() {
    let path = scratch_file("stream-cal", "jog.csv", &device_csv(6));
    let cal = path.with_file_name("cal.json");
    let o = siana()
        .args(["calibrate", "--out"])
        .arg(&cal)
        .arg(&path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run = |extra: &[&std::ffi::OsStr]| -> Vec<serde_json::Value> {
        String::from_utf8(stream_file(&path, extra))
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    };
    let own = run(&[]);
    let saved = run(&["--calibration".as_ref(), cal.as_os_str()]);
    let landings = |r: &[serde_json::Value]| -> Vec<f64> {
        r.iter()
            .filter(|x| x["record"] == "stride")
            .map(|x| x["stride"]["start_s"].as_f64().unwrap())
            .collect()
    };
    // The same rest calibrates both (the saved K_ω is the batch's fit, the
    // stream's own is the identity): the same landings.
    assert_eq!(landings(&own), landings(&saved));
    assert!(saved.last().unwrap()["calibration"].is_null());
}

/// The stream reads with the same reader as the batch: a European export
/// (UTF-8 BOM, CRLF, `;` and decimal commas) streams the same lines as the
/// plain file.
#[test]
fn a_european_csv_streams_the_same_lines_as_the_plain_file() {
    let csv = device_csv(5);
    let european: String = "\u{feff}".to_string()
        + &csv
            .lines()
            .map(|l| l.replace(',', ";").replace('.', ","))
            .collect::<Vec<_>>()
            .join("\r\n");
    let plain = scratch_file("stream-eu", "plain.csv", &csv);
    let eu = scratch_file("stream-eu", "eu.csv", &european);
    let run = |p: &std::path::Path| stream_file(p, &[]);
    let a = run(&plain);
    assert!(String::from_utf8_lossy(&a).contains("\"record\":\"stride\""));
    assert_eq!(a, run(&eu));
}
