//! Accepted input variants, gaps, determinism and the write path: the
//! European CSV and Windows line endings give the same analysis as the
//! plain file; gaps are analysed around; runs repeat byte for byte.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dir(case: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("formats")
        .join(case);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A simulated 8-stride device recording, as text.
fn simulated(d: &Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_siana"))
        .args(["simulate", "--strides", "8", "--seed", "3", "--out"])
        .arg(d.join("sim"))
        .output()
        .unwrap();
    assert!(o.status.success());
    std::fs::read_to_string(d.join("sim.csv")).unwrap()
}

/// Runs `siana analyze -q rec.csv --json out.json ARGS` in `d` (so the JSON
/// names the same input everywhere); returns (exit code, stderr, JSON bytes).
fn analyze(d: &Path, contents: &[u8], args: &[&str]) -> (i32, String, Vec<u8>) {
    std::fs::write(d.join("rec.csv"), contents).unwrap();
    let _ = std::fs::remove_file(d.join("out.json"));
    let o = Command::new(env!("CARGO_BIN_EXE_siana"))
        .args(["analyze", "-q", "rec.csv", "--json", "out.json"])
        .args(args)
        .current_dir(d)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        std::fs::read(d.join("out.json")).unwrap_or_default(),
    )
}

#[test]
fn bom_crlf_semicolon_and_decimal_comma_give_the_same_json() {
    let d = dir("variants");
    let text = simulated(&d);
    let (code, err, plain) = analyze(&d, text.as_bytes(), &[]);
    assert_eq!(code, 0, "{err}");
    assert!(!plain.is_empty());
    let crlf = format!("\u{feff}{}", text.replace('\n', "\r\n"));
    let european = text.replace(',', ";").replace('.', ",");
    let tabs = text.replace(',', "\t");
    let variants: [(&str, String, &[&str]); 5] = [
        ("BOM + CRLF", crlf, &[]),
        ("; and decimal comma, detected", european.clone(), &[]),
        (
            "; and decimal comma, given",
            european,
            &["--delimiter", ";", "--decimal-comma"],
        ),
        ("tabs, detected", tabs.clone(), &[]),
        ("tabs, given", tabs, &["--delimiter", "tab"]),
    ];
    for (what, contents, args) in variants {
        let (code, err, json) = analyze(&d, contents.as_bytes(), args);
        assert_eq!(code, 0, "{what}: {err}");
        assert!(
            json == plain,
            "{what}: the JSON differs from the plain file's"
        );
    }
}

#[test]
fn the_same_input_gives_byte_identical_json_every_run() {
    let d = dir("determinism");
    let text = simulated(&d);
    let (_, err, first) = analyze(&d, text.as_bytes(), &[]);
    assert!(!first.is_empty(), "{err}");
    for _ in 0..2 {
        let (_, _, again) = analyze(&d, text.as_bytes(), &[]);
        assert!(again == first, "a second run wrote different JSON");
    }
}

fn strides(json: &[u8]) -> Vec<(f64, f64, f64)> {
    let v: serde_json::Value = serde_json::from_slice(json).unwrap();
    v["strides"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            (
                s["start_s"].as_f64().unwrap(),
                s["end_s"].as_f64().unwrap(),
                s["stride_length_m"].as_f64().unwrap_or(f64::NAN),
            )
        })
        .collect()
}

#[test]
fn a_gap_is_reported_and_analysed_around_at_true_times() {
    let d = dir("gap");
    let text = simulated(&d);
    let (code, err, whole) = analyze(&d, text.as_bytes(), &[]);
    assert_eq!(code, 0, "{err}");
    // Drop 0.5 s (200 samples, file lines 4001–4200) mid-run; the last
    // sample kept before the gap is line 4000, sample 3998: 9.995 s.
    let lines: Vec<&str> = text.lines().collect();
    let mut cut: Vec<&str> = lines[..4000].to_vec();
    cut.extend_from_slice(&lines[4200..]);
    let gap_from: f64 = lines[3999].split(',').next().unwrap().parse().unwrap();
    let gap_to: f64 = lines[4200].split(',').next().unwrap().parse().unwrap();
    let (code, err, gapped) = analyze(&d, (cut.join("\n") + "\n").as_bytes(), &[]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("1 gap in time_s")
            && err.contains("0.500 s at 9.995 s (line 4001, ~200 samples)"),
        "{err}"
    );
    let whole = strides(&whole);
    let gapped = strides(&gapped);
    assert!(!gapped.is_empty() && gapped.len() < whole.len());
    for &(start, end, length) in &gapped {
        // No stride spans the gap.
        assert!(
            end <= gap_from + 1e-9 || start >= gap_to - 1e-9,
            "{start}–{end} spans the gap"
        );
        // Each is a stride of the whole recording at its true time: the
        // events come from the same samples, so within 2 samples (5 ms);
        // the lengths agree within 5 cm (a separate Kalman run per segment).
        let m = whole
            .iter()
            .find(|w| (w.0 - start).abs() < 0.005)
            .unwrap_or_else(|| panic!("no stride of the whole run starts at {start}"));
        assert!((m.2 - length).abs() < 0.05, "{start}: {} vs {length}", m.2);
    }
}
