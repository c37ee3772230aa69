//! What the CLI's end-to-end tests share.

#![allow(dead_code)] // each test file uses its own subset

use std::path::Path;
use std::process::Command;

use siana_lab::eval::Metric;

pub mod stream;

/// Asserts that an analysis JSON has all 14 metrics: every per-stride
/// metric is a number for some stride (one stride may lack an event, e.g. a
/// missed toe-off, and so a value) and the totals are numbers. Returns the
/// number of complete strides.
pub fn check_all_metrics(v: &serde_json::Value, what: &str) -> usize {
    let strides = v["strides"].as_array().expect("strides[]");
    assert!(!strides.is_empty(), "{what}: no stride");
    for k in Metric::ALL.map(Metric::key) {
        assert!(
            strides.iter().any(|s| s[k].is_number()),
            "{what}: metric {k} is never computed"
        );
    }
    for k in ["distance_m", "step_count", "stride_count"] {
        assert!(v["summary"][k].is_number(), "{what}: summary.{k}");
    }
    strides.len()
}

/// Runs `siana analyze -q --mass 70 ARGS INPUT --json JSON` and returns the
/// parsed JSON; panics with stderr if it fails.
pub fn analyze_json(input: &Path, args: &[&str], json: &Path) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_siana"))
        .args(["analyze", "-q", "--mass", "70"])
        .args(args)
        .arg(input)
        .arg("--json")
        .arg(json)
        .output()
        .expect("the siana binary runs");
    assert!(
        o.status.success(),
        "{} {args:?}: {}",
        input.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&std::fs::read(json).expect("the JSON was written")).expect("valid JSON")
}
