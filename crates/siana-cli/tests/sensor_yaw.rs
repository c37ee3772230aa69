//! `--sensor-yaw`: a sensor turned in its mount is found from the steps and
//! turned back, so the bundled jog gives the same events and strides with
//! its device turned by a quarter, half or three quarters of a turn; told
//! to keep the axes, the turned device gives other events.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sensor-yaw");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The bundled PyShoe jog with its device turned `quarter_turns` × 90°
/// about its own Z axis (PyShoe frame: X forward, Y right, Z down), written
/// as a new CSV: each turn maps (x, y) → (y, −x) on both sensors, exactly.
fn turned(quarter_turns: usize, test: &str) -> PathBuf {
    turned_with_gap(quarter_turns, test, None)
}

/// [`turned`], the time axis jumping by 1 s after `gap_after_s`.
fn turned_with_gap(quarter_turns: usize, test: &str, gap_after_s: Option<f64>) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("examples/pyshoe-jog.csv")).unwrap();
    let mut lines = text.lines();
    let mut out = String::from(lines.next().unwrap());
    out.push('\n');
    for line in lines {
        let mut c: Vec<String> = line.split(',').map(str::to_string).collect();
        for _ in 0..quarter_turns {
            for (x, y) in [(1, 2), (4, 5)] {
                let neg = |s: &str| match s.strip_prefix('-') {
                    Some(p) => p.to_string(),
                    None => format!("-{s}"),
                };
                let (old_x, old_y) = (c[x].clone(), c[y].clone());
                c[x] = old_y;
                c[y] = neg(&old_x);
            }
        }
        if let Some(g) = gap_after_s {
            let t: f64 = c[0].parse().unwrap();
            if t > g {
                c[0] = format!("{:.6}", t + 1.0);
            }
        }
        out.push_str(&c.join(","));
        out.push('\n');
    }
    let path = tmp(&format!("{test}-turned-{quarter_turns}.csv"));
    std::fs::write(&path, out).unwrap();
    path
}

fn analyze(input: &Path, args: &[&str], name: &str) -> serde_json::Value {
    let mut all = vec!["--preset", "pyshoe"];
    all.extend_from_slice(args);
    common::analyze_json(input, &all, &tmp(name))
}

/// `a` and `b` equal, numbers to a relative 1e-9 (floating-point rounding).
fn same(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{at}: {x} vs {y}");
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                same(p, q, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{at}"
            );
            for (k, p) in x {
                same(p, &y[k], &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

#[test]
fn a_device_turned_in_its_mount_gives_the_same_analysis() {
    let original = analyze(&turned(0, "same"), &[], "same-0.json");
    assert_eq!(original["mounting"]["sensor_yaw_deg"], 0.0);
    assert_eq!(original["mounting"]["sensor_yaw_source"], "estimated");
    let heading = original["mounting"]["travel_heading_deg"].as_f64().unwrap();
    assert!(heading.abs() < 45.0, "{heading}");
    for quarter_turns in 1..4 {
        let v = analyze(
            &turned(quarter_turns, "same"),
            &[],
            &format!("same-{quarter_turns}.json"),
        );
        // Turning the device by +90° about its Z (down) turns it by −90°
        // about the frame's up axis: the foot then travels +90° from it.
        let expected = [0.0, 90.0, 180.0, -90.0][quarter_turns];
        assert_eq!(
            v["mounting"]["sensor_yaw_deg"], expected,
            "{quarter_turns}: {}",
            v["mounting"]
        );
        // The same events; the same metrics up to the rounding of a
        // calibration computed in the turned frame (quarter turns of the
        // signals themselves are exact).
        assert_eq!(v["events"], original["events"], "{quarter_turns}");
        same(
            &v["strides"],
            &original["strides"],
            &format!("{quarter_turns}: strides"),
        );
        let without_notes = |v: &serde_json::Value| {
            let mut s = v["summary"].clone();
            s.as_object_mut().unwrap().remove("notes");
            s
        };
        same(
            &without_notes(&v),
            &without_notes(&original),
            &format!("{quarter_turns}: summary"),
        );
        let notes = v["summary"]["notes"].to_string();
        assert!(
            notes.contains("turned in its mount"),
            "{quarter_turns}: {notes}"
        );
    }
}

#[test]
fn a_recording_with_a_gap_is_turned_as_one() {
    // A first part too short to tell (rest and three strides), then the
    // rest of the run: both parts are read with the one mount.
    let original = analyze(&turned_with_gap(0, "gap", Some(4.0)), &[], "gap-0.json");
    let v = analyze(&turned_with_gap(2, "gap", Some(4.0)), &[], "gap-2.json");
    assert_eq!(v["mounting"]["sensor_yaw_deg"], 180.0, "{}", v["mounting"]);
    assert_eq!(v["events"], original["events"]);
    let first_part_landings = original["events"]["right_initial_contact_s"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|t| t.as_f64().unwrap() < 4.0)
        .count();
    assert!(
        (1..6).contains(&first_part_landings),
        "{first_part_landings}"
    );
}

#[test]
fn kept_as_it_is_a_backward_device_reads_other_events() {
    let original = analyze(&turned(0, "keep"), &[], "keep-0.json");
    let kept = analyze(&turned(2, "keep"), &["--sensor-yaw", "0"], "keep-2.json");
    assert_eq!(kept["mounting"]["sensor_yaw_deg"], 0.0);
    assert_eq!(kept["mounting"]["sensor_yaw_source"], "given");
    assert_ne!(kept["events"], original["events"]);
    // Given explicitly, the turn is the estimate's.
    let given = analyze(&turned(2, "keep"), &["--sensor-yaw", "180"], "given-2.json");
    assert_eq!(given["events"], original["events"]);
    let notes = given["summary"]["notes"].to_string();
    assert!(notes.contains("turned 180° about the vertical"), "{notes}");
}

#[test]
fn a_bad_sensor_yaw_and_a_stream_with_one_are_refused() {
    let input = repo().join("examples/pyshoe-jog.csv");
    for args in [
        vec!["--sensor-yaw", "backward"],
        vec!["--sensor-yaw", "inf"],
        vec!["--stream", "--sensor-yaw", "180"],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_siana"))
            .args(["analyze", "--preset", "pyshoe"])
            .args(&args)
            .arg(&input)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--sensor-yaw"), "{args:?}: {err}");
    }
    // `--sensor-yaw 0` is what the stream does anyway.
    let o = Command::new(env!("CARGO_BIN_EXE_siana"))
        .args([
            "analyze",
            "--preset",
            "pyshoe",
            "--stream",
            "--sensor-yaw",
            "0",
        ])
        .arg(&input)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
