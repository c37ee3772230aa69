//! Parsers: small inline fixtures always, the real reference files when
//! the shared data directory exists (skipped visibly otherwise).

use std::path::{Path, PathBuf};

use siana_lab::data::{data_dir_or_skip, pyshoe_reference, pyshoe_trials};
use siana_lab::eval::{
    AnalysisJson, Coverage, EvalError, EventTimes, Metric, Reference, ReferenceFormat, Span,
};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/eval")
        .join(name)
}

fn exact(times: &Option<siana_lab::eval::EventReference>) -> Vec<f64> {
    match times.as_ref().map(|r| &r.times) {
        Some(EventTimes::Exact(t)) => t.clone(),
        other => panic!("expected exact times, got {other:?}"),
    }
}

const PYSHOE: &str = "\
stride_start_s,stride_end_s,still_end_s,next_still_start_s,stride_length_m,max_foot_height_m,mean_speed_m_s
4.3700,5.5650,4.6450,5.3000,1.0017,0.0714,0.8382
5.5650,6.7350,5.8300,6.4950,1.2397,0.0780,1.0596
8.0000,9.2000,8.2000,8.9000,1.2000,nan,1.0000
";

#[test]
fn pyshoe_inline() {
    let r = Reference::from_pyshoe_csv_str(PYSHOE, "inline.csv").unwrap();
    assert_eq!(r.format, ReferenceFormat::Pyshoe);
    assert_eq!(r.strides.len(), 3);
    let s = &r.strides[1];
    assert_eq!((s.record.start_s, s.record.end_s), (5.565, 6.735));
    assert_eq!(s.record.stride_length_m, Some(1.2397));
    assert_eq!(s.record.vertical_oscillation_m, Some(0.078));
    assert_eq!(s.record.mean_speed_m_s, Some(1.0596));
    assert_eq!(
        r.strides[2].record.vertical_oscillation_m, None,
        "nan → missing"
    );
    // Swing anchor: middle of [still_end, next_still_start].
    assert!((s.swing_anchor_s - 0.5 * (5.83 + 6.495)).abs() < 1e-12);
    // Derived bounds, not exact events.
    match &r.right_initial_contact.as_ref().unwrap().times {
        EventTimes::Bounded(b) => {
            assert_eq!(b.len(), 3);
            assert!((b[0].earliest_s - 0.5 * (4.645 + 5.3)).abs() < 1e-12);
            assert_eq!(b[0].latest_s, 5.3);
        }
        t => panic!("{t:?}"),
    }
    match &r.right_toe_off.as_ref().unwrap().times {
        EventTimes::Bounded(b) => assert_eq!(b[0].earliest_s, 4.645),
        t => panic!("{t:?}"),
    }
    // The still edges come back as the CSV has them.
    assert_eq!(r.still_edges(1), Some((5.83, 6.495)));
    assert_eq!(r.still_edges(3), None);
    assert!(r.left_initial_contact.is_none());
    // Rows 1–2 are contiguous; row 3 starts a new covered span.
    assert_eq!(
        r.stride_coverage,
        Coverage::Spans(vec![
            Span {
                start_s: 4.37,
                end_s: 6.735
            },
            Span {
                start_s: 8.0,
                end_s: 9.2
            },
        ])
    );
}

#[test]
fn pyshoe_errors_name_file_and_line() {
    let missing = "stride_start_s,stride_end_s\n1,2\n";
    let e = Reference::from_pyshoe_csv_str(missing, "a.csv").unwrap_err();
    assert!(matches!(e, EvalError::Csv { line: 1, .. }), "{e}");
    assert!(
        e.to_string()
            .starts_with("a.csv:1: missing column `still_end_s`"),
        "{e}"
    );

    let bad = PYSHOE.replace("5.5650,6.7350,5.8300", "5.5650,6.7350,x");
    let e = Reference::from_pyshoe_csv_str(&bad, "b.csv").unwrap_err();
    assert_eq!(
        e.to_string(),
        "b.csv:3: column `still_end_s`: `x` is not a number"
    );

    let unordered = PYSHOE.replace("4.6450,5.3000", "5.4000,5.3000");
    let e = Reference::from_pyshoe_csv_str(&unordered, "c.csv").unwrap_err();
    assert!(e.to_string().starts_with("c.csv:2: expected"), "{e}");

    let short_row = format!("{PYSHOE}1,2,3\n");
    let e = Reference::from_pyshoe_csv_str(&short_row, "d.csv").unwrap_err();
    assert!(e.to_string().starts_with("d.csv:5:"), "{e}");

    let e = Reference::from_pyshoe_csv(Path::new("/nonexistent/x.reference.csv")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("/nonexistent/x.reference.csv: cannot read"),
        "{e}"
    );

    // A header alone is a valid, empty reference.
    let header = PYSHOE.lines().next().unwrap();
    let r = Reference::from_pyshoe_csv_str(header, "e.csv").unwrap();
    assert!(r.strides.is_empty());
}

const GAITMAP_RIGHT: &str = "\
stride_start_s,stride_end_s,initial_contact_s,toe_off_s,stride_length_m
1.8115,2.8906,2.6807,2.3193,1.4127
2.8906,3.9600,3.7305,3.3789,1.3932
";
const GAITMAP_LEFT: &str = "\
stride_start_s,stride_end_s,initial_contact_s,toe_off_s,stride_length_m
2.4121,3.4619,3.2080,2.8613,1.3961
";

#[test]
fn gaitmap_inline() {
    let r = Reference::from_gaitmap_csv_str(GAITMAP_RIGHT, "r.csv", Some((GAITMAP_LEFT, "l.csv")))
        .unwrap();
    assert_eq!(r.format, ReferenceFormat::Gaitmap);
    assert_eq!(r.source, "r.csv + l.csv");
    assert_eq!(exact(&r.right_initial_contact), vec![2.6807, 3.7305]);
    assert_eq!(exact(&r.right_toe_off), vec![2.3193, 3.3789]);
    assert_eq!(exact(&r.left_initial_contact), vec![3.208]);
    assert_eq!(r.strides[0].record.stride_length_m, Some(1.4127));
    assert!((r.strides[0].swing_anchor_s - 0.5 * (2.3193 + 2.6807)).abs() < 1e-12);
    assert_eq!(
        r.left_initial_contact.as_ref().unwrap().coverage,
        Coverage::Spans(vec![Span {
            start_s: 2.4121,
            end_s: 3.4619
        }])
    );
    let right_only = Reference::from_gaitmap_csv_str(GAITMAP_RIGHT, "r.csv", None).unwrap();
    assert!(right_only.left_initial_contact.is_none());
    // Exact events: no still periods to bound them.
    assert_eq!(r.still_edges(0), None);

    // Toe-off after contact inside a mid-stance stride is impossible.
    let swapped = GAITMAP_RIGHT.replace("2.6807,2.3193", "2.3193,2.6807");
    let e = Reference::from_gaitmap_csv_str(&swapped, "r.csv", None).unwrap_err();
    assert!(e.to_string().starts_with("r.csv:2: expected"), "{e}");
    let e = Reference::from_gaitmap_csv_str(GAITMAP_RIGHT, "r.csv", Some(("a,b\n", "l.csv")))
        .unwrap_err();
    assert!(e.to_string().starts_with("l.csv:1: missing column"), "{e}");
}

#[test]
fn truth_fixture() {
    let r = Reference::from_truth_json(&fixture("truth_small.json")).unwrap();
    assert_eq!(r.format, ReferenceFormat::Truth);
    assert_eq!(r.nominal_speed_m_s, Some(3.0));
    assert_eq!(
        exact(&r.right_initial_contact),
        vec![10.0, 10.7, 11.4, 12.1]
    );
    assert_eq!(exact(&r.left_initial_contact), vec![10.35, 11.05, 11.75]);
    assert_eq!(r.stride_coverage, Coverage::Everywhere);
    assert_eq!(r.strides.len(), 3);
    assert_eq!(r.strides[1].record.landing_force_n, None);
    assert_eq!(Metric::PowerW.of(&r.strides[0].record), Some(142.9));
    // Anchors: end − swing/2; without swing time, middle of [toe-off, end).
    assert!((r.strides[0].swing_anchor_s - (10.7 - 0.225)).abs() < 1e-12);
    assert!((r.strides[2].swing_anchor_s - 0.5 * (11.65 + 12.1)).abs() < 1e-12);

    let wrong = r#"{"format": "siana-truth/2", "events": {"right_initial_contact_s": [],
        "right_toe_off_s": [], "left_initial_contact_s": []}}"#;
    let e = Reference::from_truth_json_str(wrong, "t.json").unwrap_err();
    assert!(
        e.to_string()
            .contains("t.json: `format` is \"siana-truth/2\""),
        "{e}"
    );
    let e =
        Reference::from_truth_json_str("{\"format\": \"siana-truth/1\"}", "t.json").unwrap_err();
    assert!(
        matches!(e, EvalError::Json { .. }) && e.to_string().contains("events"),
        "{e}"
    );
}

#[test]
fn analysis_fixture() {
    let a = AnalysisJson::from_path(&fixture("analysis_small.json")).unwrap();
    assert_eq!(a.input.path.as_deref(), Some("sim-3ms.csv"));
    assert_eq!(a.duration_s(), Some(15.0));
    assert_eq!(a.events.right_initial_contact_s.len(), 4);
    assert_eq!(a.strides[0].takeoff_force_n, None);
    assert_eq!(a.strides[1].vertical_oscillation_m, None);
    assert_eq!(a.summary.stride_count, Some(3));
    assert!(a.summary.other.contains_key("mean_stride_length_m"));
    let e = AnalysisJson::from_json_str("{\"input\": {}}", "a.json").unwrap_err();
    assert!(
        e.to_string().starts_with("a.json: missing field `events`"),
        "{e}"
    );
    // Round trip: what we read we can write back unchanged.
    let again: AnalysisJson = serde_json::from_str(&serde_json::to_string(&a).unwrap()).unwrap();
    assert_eq!(a, again);
}

#[test]
fn real_pyshoe_references_parse() {
    let Some(dir) = data_dir_or_skip("pyshoe reference parsing") else {
        return;
    };
    let mut files = 0;
    for trial in pyshoe_trials(&dir) {
        let Some(path) = pyshoe_reference(&trial) else {
            continue;
        };
        let r = Reference::from_pyshoe_csv(&path).unwrap();
        files += 1;
        assert!(!r.strides.is_empty(), "{}", path.display());
        for s in &r.strides {
            assert!(s.record.start_s < s.swing_anchor_s && s.swing_anchor_s < s.record.end_s);
            let l = s.record.stride_length_m.unwrap();
            assert!((0.3..3.0).contains(&l), "{}: {l}", path.display());
        }
        let Coverage::Spans(spans) = &r.stride_coverage else {
            panic!("pyshoe coverage is partial")
        };
        assert!(spans.windows(2).all(|w| w[0].end_s < w[1].start_s));
    }
    // README: 31 walking/jogging trials carry a reference.
    assert_eq!(files, 31);
}

#[test]
fn real_gaitmap_references_parse() {
    let Some(dir) = data_dir_or_skip("gaitmap reference parsing") else {
        return;
    };
    let g = dir.join("gaitmap-walk");
    let r = Reference::from_gaitmap_csv(
        &g.join("right_foot.reference.csv"),
        Some(&g.join("left_foot.reference.csv")),
    )
    .unwrap();
    // 29 right strides, 28 left (file line counts minus the header).
    assert_eq!(r.strides.len(), 29);
    assert_eq!(exact(&r.right_initial_contact).len(), 29);
    assert_eq!(exact(&r.left_initial_contact).len(), 28);
    for s in &r.strides {
        assert!(s.record.start_s < s.swing_anchor_s && s.swing_anchor_s < s.record.end_s);
    }
    // The rows are contiguous: one covered span per foot.
    assert!(matches!(&r.stride_coverage, Coverage::Spans(s) if s.len() == 1));
}
