//! `--stride-boundary`: mid-stance strides keep the same swings, lengths
//! and events, move their ends to the zero-velocity instants, and say so.

mod common;

use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("stride-boundary");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn analyze(args: &[&str], name: &str) -> serde_json::Value {
    let input = repo().join("examples/pyshoe-jog.csv");
    let mut all = vec!["--preset", "pyshoe"];
    all.extend_from_slice(args);
    common::analyze_json(&input, &all, &tmp(name))
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().expect("a number")
}

#[test]
fn mid_stance_strides_run_between_stances_around_the_same_landings() {
    let ic = analyze(&[], "ic.json");
    let ms = analyze(&["--stride-boundary", "mid-stance"], "ms.json");
    assert_eq!(ic["stride_boundary"], "initial-contact");
    assert_eq!(ms["stride_boundary"], "mid-stance");
    assert_eq!(
        ic["events"], ms["events"],
        "events do not depend on the boundary"
    );
    let (a, b) = (
        ic["strides"].as_array().unwrap(),
        ms["strides"].as_array().unwrap(),
    );
    assert_eq!(a.len(), b.len());
    assert!(!a.is_empty());
    let landings: Vec<f64> = ic["events"]["right_initial_contact_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    for (x, y) in a.iter().zip(b) {
        // The same displacement between the same two stances.
        assert_eq!(x["stride_length_m"], y["stride_length_m"]);
        assert_eq!(x["stance_time_s"], y["stance_time_s"]);
        let (start, end) = (f(&y["start_s"]), f(&y["end_s"]));
        // A mid-stance stride holds exactly one right landing: the one
        // that closes the landing-to-landing stride (D_o(i+1)).
        let inside: Vec<f64> = landings
            .iter()
            .copied()
            .filter(|&t| start <= t && t < end)
            .collect();
        assert_eq!(inside, vec![f(&x["end_s"])], "{start}..{end}");
        // Exact arithmetic of the JSON values (to rounding of f64).
        let t = f(&y["stride_time_s"]);
        assert!((t - (end - start)).abs() < 1e-12);
        assert!((f(&y["mean_speed_m_s"]) - f(&y["stride_length_m"]) / t).abs() < 1e-12);
    }
}

#[test]
fn a_method_without_stances_keeps_landing_to_landing_and_says_so() {
    let v = analyze(
        &["--method", "seed", "--stride-boundary", "mid-stance"],
        "seed.json",
    );
    assert_eq!(v["stride_boundary"], "initial-contact");
    let notes = v["summary"]["notes"].as_array().unwrap();
    assert!(
        notes
            .iter()
            .any(|n| n.as_str().unwrap().contains("--stride-boundary mid-stance")),
        "{notes:?}"
    );
}
