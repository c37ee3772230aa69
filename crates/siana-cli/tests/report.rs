//! `siana analyze --report`: one self-contained HTML page. The rendering in
//! a real browser is scripts/test_browser.sh; this checks the page's content
//! against the JSON and `siana evaluate`, which compute the same numbers by
//! other paths.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/pyshoe-jog.csv");
const EXAMPLE_REF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/pyshoe-jog.reference.csv"
);

fn siana(args: &[&str]) -> Output {
    let o = Command::new(env!("CARGO_BIN_EXE_siana"))
        .args(args)
        .output()
        .expect("the siana binary runs");
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Nothing the page could fetch: no script or stylesheet source, no link to
/// a resource, no URL but the SVG namespace.
fn assert_self_contained(html: &str) {
    for bad in [
        "<script", "<link", "src=", "url(", "@import", "<iframe", "<img",
    ] {
        assert!(!html.contains(bad), "the page contains {bad}");
    }
    let urls = html.matches("http").count();
    let ns = html.matches("http://www.w3.org/2000/svg").count();
    assert_eq!(urls, ns, "a URL other than the SVG namespace");
}

#[test]
fn report_has_every_section_and_the_analysis_numbers() {
    let d = scratch("report-example");
    let (html_path, json_path, eval_path) = (d.join("r.html"), d.join("r.json"), d.join("e.json"));
    let text = siana(&[
        "analyze",
        EXAMPLE,
        "--preset",
        "pyshoe",
        "--mass",
        "70",
        "--json",
        s(&json_path),
        "--report",
        s(&html_path),
        "--reference",
        EXAMPLE_REF,
    ]);
    // The report changes nothing on stdout.
    let plain = siana(&["analyze", EXAMPLE, "--preset", "pyshoe", "--mass", "70"]);
    assert_eq!(text.stdout, plain.stdout);

    let html = std::fs::read_to_string(&html_path).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.trim_end().ends_with("</html>"));
    assert_self_contained(&html);
    for id in [
        "summary",
        "signals",
        "path",
        "strides",
        "calibration",
        "reference",
    ] {
        assert!(
            html.contains(&format!("<section id=\"{id}\">")),
            "no {id} section"
        );
    }
    // Signal window, whole run, foot path, trends, distributions, the
    // running dynamics' trends, calibration, Bland–Altman.
    assert_eq!(html.matches("<svg").count(), 8);
    assert!(
        html.contains("Morin"),
        "the running dynamics name their model"
    );
    assert!(html.contains("foot path, top view (m)") && html.contains("foot height (m)"));

    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json_path).unwrap()).unwrap();
    let summary = &json["summary"];
    assert!(html.contains(&format!(
        "<td>stride count</td><td>{}</td>",
        summary["stride_count"]
    )));
    assert!(html.contains(&format!(
        "<td>stride length</td><td>{:.3} m</td>",
        summary["mean_stride_length_m"].as_f64().unwrap()
    )));
    // One cadence: the card shows the summary's, as stdout prints it.
    let cadence = format!(
        "{:.1} steps/min",
        summary["mean_cadence_steps_min"].as_f64().unwrap()
    );
    assert!(String::from_utf8_lossy(&plain.stdout).contains(&cadence));
    assert!(
        html.contains(&format!(
            "<div class=\"v\">{cadence}</div><div class=\"k\">cadence"
        )),
        "{cadence}"
    );
    assert!(html.contains(&format!(
        "<td>peak vertical force (running dynamics)</td><td>{:.2} BW</td>",
        summary["mean_peak_vertical_force_bw"].as_f64().unwrap()
    )));
    let ka = json["calibration"]["K_A"][1][2].as_f64().unwrap();
    assert!(
        html.contains(&format!("<td>{ka:.5}</td>")),
        "K_A[1][2] {ka}"
    );

    // The agreement table shows what `siana evaluate` computes from the JSON.
    siana(&[
        "evaluate",
        s(&json_path),
        "--reference",
        EXAMPLE_REF,
        "--json",
        s(&eval_path),
    ]);
    let eval: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&eval_path).unwrap()).unwrap();
    let m = eval["strides"]["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["metric"] == "stride_length_m")
        .expect("the pyshoe reference has stride lengths");
    let a = &m["agreement"];
    let row = format!(
        "<td>stride_length_m (m)</td><td>{}</td><td>{:.3}</td><td>{:.3}</td>",
        a["n"],
        a["rmse"].as_f64().unwrap(),
        a["mean_bias"].as_f64().unwrap()
    );
    assert!(html.contains(&row), "{row}");
}

#[test]
fn report_is_deterministic_and_without_reference_has_no_agreement() {
    let d = scratch("report-twice");
    let (a, b) = (d.join("a.html"), d.join("b.html"));
    for p in [&a, &b] {
        siana(&[
            "analyze",
            "-q",
            EXAMPLE,
            "--preset",
            "pyshoe",
            "--report",
            s(p),
        ]);
    }
    let html = std::fs::read_to_string(&a).unwrap();
    assert_eq!(html, std::fs::read_to_string(&b).unwrap());
    assert!(!html.contains("id=\"reference\""));
    // The seed integrates each stride apart: no foot path to draw.
    let seed = d.join("seed.html");
    siana(&[
        "analyze",
        "-q",
        EXAMPLE,
        "--preset",
        "pyshoe",
        "--method",
        "seed",
        "--report",
        s(&seed),
    ]);
    let seed = std::fs::read_to_string(&seed).unwrap();
    assert!(seed.contains("id=\"signals\"") && !seed.contains("id=\"path\""));
    // Without --mass the force panels are left out and the note says why.
    assert!(!html.contains("landing force (N)"));
    assert!(html.contains("need the runner&#39;s mass"));
}

#[test]
fn simulated_truth_gives_event_bland_altman_panels() {
    let d = scratch("report-sim");
    let prefix = d.join("run");
    siana(&[
        "simulate",
        "--out",
        s(&prefix),
        "--strides",
        "12",
        "--seed",
        "3",
    ]);
    let html_path = d.join("run.html");
    siana(&[
        "analyze",
        "-q",
        s(&d.join("run.csv")),
        "--mass",
        "70",
        "--report",
        s(&html_path),
        "--reference",
        s(&d.join("run.truth.json")),
    ]);
    let html = std::fs::read_to_string(&html_path).unwrap();
    assert_self_contained(&html);
    // Exact event times: a Bland–Altman panel per event kind (titles are
    // SVG text).
    for key in [
        "right_initial_contact_s",
        "right_toe_off_s",
        "left_initial_contact_s",
    ] {
        assert!(
            html.contains(&format!(">{key} (")),
            "no Bland–Altman panel for {key}"
        );
    }
}

#[test]
fn a_recording_without_strides_still_gets_a_page() {
    let d = scratch("report-still");
    let csv = d.join("still.csv");
    let mut text = String::from("acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n");
    for i in 0..1200 {
        // Standing still, with a little alternating noise (pyshoe frame: z down).
        let e = if i % 2 == 0 { 0.01 } else { -0.01 };
        text.push_str(&format!("{e},0,{},0,{},0\n", -9.81 + e, e / 10.0));
    }
    std::fs::write(&csv, text).unwrap();
    let html_path = d.join("still.html");
    siana(&[
        "analyze",
        "-q",
        s(&csv),
        "--preset",
        "pyshoe",
        "--report",
        s(&html_path),
    ]);
    let html = std::fs::read_to_string(&html_path).unwrap();
    assert!(html.contains("No complete stride"));
    assert!(html.contains("no stride: fewer than two right landings"));
    assert_eq!(html.matches("<svg").count(), 3);
}

#[test]
fn reference_needs_report() {
    let o = Command::new(env!("CARGO_BIN_EXE_siana"))
        .args([
            "analyze",
            EXAMPLE,
            "--preset",
            "pyshoe",
            "--reference",
            EXAMPLE_REF,
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--report"));
}

#[test]
fn gaitmap_report_shows_the_event_timing_agreement_of_siana_evaluate() {
    let Some(data) = siana_lab::data::data_dir_or_skip("gaitmap-walk report") else {
        return;
    };
    let g = data.join("gaitmap-walk");
    let (right, right_ref, left_ref) = (
        g.join("right_foot.csv"),
        g.join("right_foot.reference.csv"),
        g.join("left_foot.reference.csv"),
    );
    let d = scratch("report-gaitmap");
    let (html_path, json_path, eval_path) = (d.join("r.html"), d.join("r.json"), d.join("e.json"));
    siana(&[
        "analyze",
        "-q",
        s(&right),
        "--preset",
        "gaitmap",
        "--json",
        s(&json_path),
        "--report",
        s(&html_path),
        "--reference",
        s(&right_ref),
        "--left-reference",
        s(&left_ref),
    ]);
    siana(&[
        "evaluate",
        s(&json_path),
        "--reference",
        s(&right_ref),
        "--left-reference",
        s(&left_ref),
        "--json",
        s(&eval_path),
    ]);
    let html = std::fs::read_to_string(&html_path).unwrap();
    let eval: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&eval_path).unwrap()).unwrap();
    for e in eval["events"].as_array().unwrap() {
        let a = &e["agreement"];
        let key = format!("{}_s", e["event"].as_str().unwrap());
        // Mocap events are exact: timing agreement and a Bland–Altman panel.
        assert!(
            html.contains(&format!(">{key} (")),
            "no Bland–Altman panel for {key}"
        );
        let cells = format!(
            "<td>{}</td><td>{:.3}</td><td>{:.3}</td>",
            a["n"],
            a["rmse"].as_f64().unwrap(),
            a["mean_bias"].as_f64().unwrap()
        );
        assert!(html.contains(&cells), "{key}: {cells}");
    }
}
