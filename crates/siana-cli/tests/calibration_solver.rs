//! `--calibration-solver closed-form|qhadam` (issue 7) and its older name
//! `--acc-solver`, which must keep working.

use std::path::Path;
use std::process::Command;

fn calibrate(flag: &str, solver: &str, out: &str) -> serde_json::Value {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("calibration-solver");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(out);
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/pyshoe-jog.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_siana"))
        .args(["calibrate", "--preset", "pyshoe", flag, solver])
        .arg(example)
        .arg("--out")
        .arg(&path)
        .output()
        .expect("the siana binary runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap()
}

#[test]
fn both_names_choose_the_same_solver() {
    let new = calibrate("--calibration-solver", "qhadam", "new.json");
    let old = calibrate("--acc-solver", "qhadam", "old.json");
    // Deterministic solvers: the same flag value gives the same file.
    assert_eq!(new, old);
    let closed = calibrate("--calibration-solver", "closed-form", "closed.json");
    // QHAdam stops elsewhere in the zero-loss family than the closed form
    // (calibration/accelerometer.rs), so the two K_A differ.
    assert_ne!(new, closed);
}
