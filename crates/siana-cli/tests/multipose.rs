//! Issue 18, item 3, end to end: `siana simulate --poses N`, `siana
//! calibrate --poses` (format `siana-calibration/2`, kind `poses`), `siana
//! analyze --calibration` with it (batch and `--stream`; with `--rest`), a
//! `/1` file still read, the six-position test, and the errors for too few
//! poses (exit 2).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use siana_core::math::Vec3;
use siana_core::sensor::{ImuSeries, SensorFrameSettings, STANDARD_GRAVITY_M_S2};
use siana_lab::sim::{write_csv, SensorErrors};

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("multipose")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn siana(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_siana"))
        .args(args)
        .output()
        .expect("the siana binary runs")
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

#[test]
fn pose_file_calibrates_the_device_and_the_analysis_uses_it() {
    let d = dir("e2e");
    let (poses, gait) = (d.join("poses"), d.join("gait"));
    ok(&siana(&[
        "simulate",
        "--poses",
        "12",
        "--seed",
        "3",
        "--out",
        s(&poses),
    ]));
    assert!(d.join("poses.poses.json").exists());
    let cal = d.join("poses.cal.json");
    let out = ok(&siana(&[
        "calibrate",
        s(&d.join("poses.csv")),
        "--poses",
        "--out",
        s(&cal),
    ]));
    assert!(out.contains("calibrated from 12 static poses"), "{out}");
    // A left-foot reading is mirrored, fitted and mirrored back: the file
    // is the same, in the sensor's own axes.
    let left = d.join("poses.left.json");
    ok(&siana(&[
        "calibrate",
        s(&d.join("poses.csv")),
        "--poses",
        "--foot",
        "left",
        "--out",
        s(&left),
    ]));
    assert_eq!(json(&left), json(&cal));
    let v = json(&cal);
    assert_eq!(v["format"], "siana-calibration/2");
    assert_eq!(v["kind"], "poses");
    assert_eq!(v["fit"]["model"], "full");
    // The simulator's default sensor: offsets 30, −20, 25 mG, diagonal
    // 1.010, 0.993, 1.006 (calibrated: its inverse), gyro 0.5, −0.3, 0.2 °/s.
    let truth = SensorErrors::default();
    let m = &v["sensor_model"];
    for k in 0..3 {
        let o = m["accelerometer"]["offset_m_s2"][k].as_f64().unwrap();
        let b = m["gyro_bias_rad_s"][k].as_f64().unwrap();
        let sc = m["accelerometer"]["scale"][k].as_f64().unwrap();
        // The fit's acceptance bound: 0.5 % (5 mG for an offset).
        assert!(
            (o - truth.accelerometer.bias[k]).abs() < 0.005 * STANDARD_GRAVITY_M_S2,
            "offset {k}: {o}"
        );
        assert!(
            (sc * truth.accelerometer.matrix.0[k][k] - 1.0).abs() < 0.005,
            "scale {k}: {sc}"
        );
        // Noise averaged over the poses: ~1e-5 rad/s.
        assert!((b - truth.gyroscope.bias[k]).abs() < 1e-4, "gyro {k}: {b}");
    }

    ok(&siana(&[
        "simulate",
        "--seed",
        "3",
        "--strides",
        "30",
        "--out",
        s(&gait),
    ]));
    let truth_d = json(&d.join("gait.truth.json"))["summary"]["distance_m"]
        .as_f64()
        .unwrap();
    let gait_csv = d.join("gait.csv");
    let analyse = |extra: &[&str], name: &str| {
        let j = d.join(name);
        let mut args = vec!["analyze", "-q", s(&gait_csv), "--json", s(&j)];
        args.extend_from_slice(extra);
        ok(&siana(&args));
        json(&j)["summary"]["distance_m"].as_f64().unwrap()
    };
    let with = analyse(&["--calibration", s(&cal)], "with.json");
    let without = analyse(&[], "without.json");
    eprintln!(
        "distance {with:.3} m with the pose file, {without:.3} m from the rest alone, truth {truth_d:.3} m ({:+.2} % / {:+.2} %)",
        (with / truth_d - 1.0) * 100.0,
        (without / truth_d - 1.0) * 100.0
    );
    assert!((with / truth_d - 1.0).abs() < 0.005);

    // Every output says the pose file was applied: `input.pose_calibration`
    // and a note (the text and the HTML print the same notes).
    let with_json = json(&d.join("with.json"));
    assert_eq!(with_json["input"]["pose_calibration"], s(&cal));
    let noted = |v: &serde_json::Value| {
        v["summary"]["notes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().contains("multi-pose calibration"))
    };
    assert!(noted(&with_json));
    let without_json = json(&d.join("without.json"));
    assert!(without_json["input"]["pose_calibration"].is_null());
    assert!(!noted(&without_json));
    let html = d.join("with.html");
    let text = ok(&siana(&[
        "analyze",
        s(&gait_csv),
        "--calibration",
        s(&cal),
        "--report",
        s(&html),
    ]));
    assert!(text.contains("multi-pose calibration"), "{text}");
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(
        page.contains("multi-pose calibration"),
        "the HTML report's notes"
    );

    // With a pose file the recording's own rest is still read, so --rest
    // may pick it (the simulated recording stands still for its first 2 s):
    // the same rest as the one found, the same distance.
    let given = analyse(
        &["--calibration", s(&cal), "--rest", "0.2:1.8"],
        "given.json",
    );
    assert!((given / with - 1.0).abs() < 0.002, "{given} vs {with}");
    // A rest file is the rest's calibration: --rest has nothing to pick.
    let rest_file = d.join("rest.cal.json");
    ok(&siana(&["calibrate", s(&gait_csv), "--out", s(&rest_file)]));
    let o = siana(&[
        "analyze",
        s(&gait_csv),
        "--calibration",
        s(&rest_file),
        "--rest",
        "0.2:1.8",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--rest cannot be combined with --calibration"),
        "{err}"
    );

    // The stream applies the pose file too (stream::DeviceModel), before
    // its rest calibration, and says so.
    let stream = |extra: &[&str]| {
        let mut args = vec!["analyze", "--stream", s(&gait_csv)];
        args.extend_from_slice(extra);
        let o = siana(&args);
        let out = ok(&o);
        let last = out.lines().last().unwrap().to_string();
        let v: serde_json::Value = serde_json::from_str(&last).unwrap();
        (v, String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (streamed, notes) = stream(&["--calibration", s(&cal)]);
    let (plain, _) = stream(&[]);
    assert_eq!(streamed["pose_calibration"], s(&cal));
    assert!(plain["pose_calibration"].is_null());
    assert!(notes.contains("multi-pose calibration"), "{notes}");
    let d_with = streamed["summary"]["distance_m"].as_f64().unwrap();
    let d_without = plain["summary"]["distance_m"].as_f64().unwrap();
    eprintln!(
        "stream: distance {d_with:.3} m with the pose file, {d_without:.3} m without, truth {truth_d:.3} m ({:+.2} % / {:+.2} %)",
        (d_with / truth_d - 1.0) * 100.0,
        (d_without / truth_d - 1.0) * 100.0
    );
    // The bound for a multi-pose calibration (distance within
    // 0.5 %), as the batch above, and nearer the truth than the rest alone
    // (measured: +0.05 % against −0.33 %).
    assert!((d_with / truth_d - 1.0).abs() < 0.005);
    assert!((d_with / truth_d - 1.0).abs() < (d_without / truth_d - 1.0).abs());
}

#[test]
fn a_version_1_rest_file_reads_as_its_version_2() {
    let d = dir("v1");
    let gait = d.join("gait");
    ok(&siana(&[
        "simulate",
        "--seed",
        "4",
        "--strides",
        "10",
        "--out",
        s(&gait),
    ]));
    let csv = d.join("gait.csv");
    let v2 = d.join("v2.json");
    ok(&siana(&["calibrate", s(&csv), "--out", s(&v2)]));
    let text = std::fs::read_to_string(&v2).unwrap();
    assert!(text.contains("\"siana-calibration/2\"") && text.contains("\"kind\": \"rest\""));
    let v1 = d.join("v1.json");
    std::fs::write(
        &v1,
        text.replace("siana-calibration/2", "siana-calibration/1")
            .replace("  \"kind\": \"rest\",\n", ""),
    )
    .unwrap();
    let run = |cal: &Path, name: &str| {
        let j = d.join(name);
        ok(&siana(&[
            "analyze",
            "-q",
            s(&csv),
            "--calibration",
            s(cal),
            "--json",
            s(&j),
        ]));
        let mut v = json(&j);
        v["input"] = serde_json::Value::Null; // names the calibration file
        v
    };
    assert_eq!(
        run(&v1, "a1.json")["summary"],
        run(&v2, "a2.json")["summary"]
    );
}

#[test]
fn too_few_poses_exit_2_naming_the_count() {
    let d = dir("few");
    ok(&siana(&[
        "simulate",
        "--poses",
        "5",
        "--out",
        s(&d.join("p")),
    ]));
    let o = siana(&[
        "calibrate",
        s(&d.join("p.csv")),
        "--poses",
        "--out",
        s(&d.join("c.json")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("found 5 static poses") && e.contains("at least 9"),
        "{e}"
    );
    assert!(!d.join("c.json").exists());
}

#[test]
fn the_six_position_test_gives_scale_and_offset() {
    // Six axis-aligned poses, 3 s each, with a shake between them (the
    // gyro varies, so the still test ends each pose), through the
    // simulator's default accelerometer (diagonal 1.010, 0.993, 1.006,
    // offsets 30, −20, 25 mG; its cross-axis terms, 0.2–0.5 %, change an
    // axis-aligned pose's length only to second order).
    let g = STANDARD_GRAVITY_M_S2;
    let e = SensorErrors::default().accelerometer;
    let fs = 400.0;
    let mut series = ImuSeries {
        sample_rate_hz: fs,
        acc_m_s2: Vec::new(),
        gyr_rad_s: Vec::new(),
    };
    let ups = [
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(-1.0, 0.0, 0.0),
        Vec3::Y,
        -Vec3::Y,
        Vec3::Z,
        -Vec3::Z,
    ];
    for (k, up) in ups.iter().enumerate() {
        let a = e.matrix.mul_vec(*up * g) + e.bias;
        for i in 0..1600 {
            series.acc_m_s2.push(a);
            let shake = if i >= 1200 {
                Vec3::new(2.0 * (i as f64 * 0.1 + k as f64).sin(), 0.0, 0.0)
            } else {
                Vec3::ZERO
            };
            series.gyr_rad_s.push(shake);
        }
    }
    let d = dir("six");
    let csv = d.join("six.csv");
    write_csv(
        std::fs::File::create(&csv).unwrap(),
        &series,
        &SensorFrameSettings::SIANA,
    )
    .unwrap();
    let cal = d.join("six.json");
    let out = ok(&siana(&["calibrate", s(&csv), "--poses", "--out", s(&cal)]));
    assert!(out.contains("do not determine the misalignment"), "{out}");
    let v = json(&cal);
    assert_eq!(v["fit"]["model"], "scale_offset");
    for k in 0..3 {
        let o = v["sensor_model"]["accelerometer"]["offset_m_s2"][k]
            .as_f64()
            .unwrap();
        let sc = v["sensor_model"]["accelerometer"]["scale"][k]
            .as_f64()
            .unwrap();
        // Quantised to the device's 1 mG: within 2 mG and 0.2 %.
        assert!((o - e.bias[k]).abs() < 0.002 * g, "offset {k}: {o}");
        assert!(
            (sc * e.matrix.0[k][k] - 1.0).abs() < 0.002,
            "scale {k}: {sc}"
        );
    }
}
