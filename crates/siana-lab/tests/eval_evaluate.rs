//! `evaluate` end to end: a hand-checked truth fixture, and analyses
//! built from the real references themselves (which must then agree
//! perfectly — this checks the stride-matching definitions on real files).

use std::path::{Path, PathBuf};

use siana_lab::data::{data_dir_or_skip, pyshoe_reference, pyshoe_trials};
use siana_lab::eval::{
    evaluate, render_text, AnalysisEvents, AnalysisJson, DetectionCounts, EvalError,
    EvaluationSettings, Event, EventReferenceKind, EventTimes, Metric, Reference, StrideRecord,
};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/eval")
        .join(name)
}

fn counts(tp: usize, fn_: usize, fp: usize, neg: usize, clean: usize) -> DetectionCounts {
    DetectionCounts {
        true_positives: tp,
        false_negatives: fn_,
        false_positives: fp,
        negative_intervals: neg,
        clean_negative_intervals: clean,
    }
}

#[test]
fn truth_fixture_by_hand() {
    let analysis = AnalysisJson::from_path(&fixture("analysis_small.json")).unwrap();
    let truth = Reference::from_truth_json(&fixture("truth_small.json")).unwrap();
    let e = evaluate(&analysis, &truth, &EvaluationSettings::default()).unwrap();

    // D_o: 3 within ±0.25 s, truth 12.1 missed, 13.5 extra. Gaps of the
    // recording [0, 15] outside the four windows: [0, 9.75], three between
    // windows, [12.35, 15] — the last holds the extra.
    let d_o = e.event(Event::RightInitialContact).unwrap();
    assert_eq!(d_o.reference_kind, EventReferenceKind::Exact);
    assert_eq!(d_o.detection.counts, counts(3, 1, 1, 5, 4));
    assert_eq!(d_o.missed_reference, vec![3]);
    assert_eq!(d_o.extra_detected_s, vec![13.5]);
    let a = d_o.agreement.as_ref().unwrap();
    // Differences +0.02, −0.02, +0.02 (up to decimal→binary rounding).
    assert_eq!(a.n, 3);
    assert!((a.rmse - 0.02).abs() < 1e-12, "{}", a.rmse);
    assert!((a.mean_bias - 0.02 / 3.0).abs() < 1e-12);
    assert!(a.icc_2_1.unwrap() > 0.99 && a.icc_3_1.unwrap() > 0.99);

    // D_f: one missed, no extras; all five gaps clean.
    let d_f = e.event(Event::RightToeOff).unwrap();
    assert_eq!(d_f.detection.counts, counts(3, 1, 0, 5, 5));
    // I_o: 11.76 and 11.78 both near 11.75; the closer wins, the other is a
    // duplicate inside the window: a false positive for precision but not
    // a false alarm in a gap (specificity stays 1).
    let i_o = e.event(Event::LeftInitialContact).unwrap();
    assert_eq!(i_o.detection.counts, counts(3, 0, 1, 4, 4));
    assert_eq!(i_o.pairs[2].detected_s, 11.76);
    assert_eq!(i_o.detection.rates.specificity, Some(1.0));
    assert_eq!(i_o.detection.rates.precision, Some(0.75));

    // Table 7: stride = D_o, step = D_o + I_o pooled.
    let stride = e.stride_detection.unwrap();
    assert_eq!(stride.rates.sensitivity, Some(0.75));
    assert_eq!(stride.rates.specificity, Some(0.8));
    let step = e.step_detection.unwrap();
    assert_eq!(step.counts, counts(6, 1, 2, 9, 8));
    assert_eq!(step.rates.sensitivity, Some(6.0 / 7.0));
    assert_eq!(step.rates.precision, Some(0.75));
    assert_eq!(step.rates.specificity, Some(8.0 / 9.0));

    // Strides: anchors 10.475, 11.175, 11.875 each in one detected stride.
    let s = &e.strides;
    assert_eq!(s.pairs.len(), 3);
    assert!(s.missed_reference.is_empty() && s.extra_detected.is_empty());
    let len = e.metric(Metric::StrideLengthM).unwrap();
    assert_eq!(len.pairs.len(), 3);
    let a = len.agreement.as_ref().unwrap();
    assert!((a.rmse - 0.1).abs() < 1e-12 && (a.mean_bias - 0.1 / 3.0).abs() < 1e-12);
    // Nulls on either side drop the pair.
    assert_eq!(
        e.metric(Metric::VerticalOscillationM).unwrap().pairs.len(),
        2
    );
    assert_eq!(e.metric(Metric::LandingForceN).unwrap().pairs.len(), 2);
    assert_eq!(e.metric(Metric::TakeoffForceN).unwrap().pairs.len(), 2);
    let t = s.total_distance.unwrap();
    assert_eq!(t.strides, 3);
    assert!((t.detected_m - 6.4).abs() < 1e-12 && (t.reference_m - 6.3).abs() < 1e-12);

    // Serialisable, and the text table names the ICC forms.
    let json = serde_json::to_string(&e).unwrap();
    assert!(json.contains("\"icc_2_1\"") && json.contains("\"right_initial_contact\""));
    let text = render_text(&e);
    assert!(
        text.contains("ICC(2,1)") && text.contains("ICC(3,1)"),
        "{text}"
    );
    assert!(text.contains("stride (D_o)"), "{text}");
}

#[test]
fn invalid_settings_are_named() {
    let analysis = AnalysisJson::from_path(&fixture("analysis_small.json")).unwrap();
    let truth = Reference::from_truth_json(&fixture("truth_small.json")).unwrap();
    for (settings, name) in [
        (
            EvaluationSettings {
                event_tolerance_s: 0.0,
                ..EvaluationSettings::default()
            },
            "event_tolerance_s",
        ),
        (
            EvaluationSettings {
                loa_multiplier: f64::NAN,
                ..EvaluationSettings::default()
            },
            "loa_multiplier",
        ),
        (
            EvaluationSettings {
                bound_slack_s: -1.0,
                ..EvaluationSettings::default()
            },
            "bound_slack_s",
        ),
    ] {
        match evaluate(&analysis, &truth, &settings) {
            Err(EvalError::InvalidSetting { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn empty_analysis_scores_nothing_and_does_not_panic() {
    let truth = Reference::from_truth_json(&fixture("truth_small.json")).unwrap();
    let analysis = AnalysisJson::from_json_str(r#"{"input": {}, "events": {}}"#, "x").unwrap();
    let e = evaluate(&analysis, &truth, &EvaluationSettings::default()).unwrap();
    let d = e.stride_detection.unwrap();
    assert_eq!(d.counts.true_positives, 0);
    assert_eq!(d.counts.false_negatives, 4);
    assert_eq!(d.rates.sensitivity, Some(0.0));
    assert_eq!(d.rates.precision, None);
    assert!(e.events.iter().all(|x| x.agreement.is_none()));
    assert_eq!(e.strides.total_distance, None);
    let _ = render_text(&e);
}

/// An analysis that reports exactly what the reference says: D_o at the
/// given landing times, strides between consecutive landings whose stride
/// length is that of the reference stride whose swing ends at the stride's
/// end.
fn analysis_from(landings: &[f64], toe_offs: &[f64], lengths: &[(f64, f64)]) -> AnalysisJson {
    let strides = landings
        .windows(2)
        .enumerate()
        .map(|(index, w)| StrideRecord {
            index,
            start_s: w[0],
            end_s: w[1],
            stride_length_m: lengths
                .iter()
                .find(|(landing, _)| *landing == w[1])
                .map(|(_, l)| *l),
            ..StrideRecord::default()
        })
        .collect();
    AnalysisJson {
        input: Default::default(),
        calibration: serde_json::Value::Null,
        events: AnalysisEvents {
            right_initial_contact_s: landings.to_vec(),
            right_toe_off_s: toe_offs.to_vec(),
            left_initial_contact_s: Vec::new(),
            left_toe_off_s: Vec::new(),
        },
        strides,
        summary: Default::default(),
    }
}

#[test]
fn gaitmap_reference_against_itself() {
    let Some(dir) = data_dir_or_skip("gaitmap self-evaluation") else {
        return;
    };
    let g = dir.join("gaitmap-walk");
    let r = Reference::from_gaitmap_csv(&g.join("right_foot.reference.csv"), None).unwrap();
    let EventTimes::Exact(ic) = &r.right_initial_contact.as_ref().unwrap().times else {
        panic!()
    };
    let EventTimes::Exact(to) = &r.right_toe_off.as_ref().unwrap().times else {
        panic!()
    };
    // Detected strides run landing to landing; each reference row's swing
    // ends at its own initial contact, so row k ↔ stride ending at IC(k).
    let lengths: Vec<(f64, f64)> = r
        .strides
        .iter()
        .zip(ic)
        .map(|(s, &c)| (c, s.record.stride_length_m.unwrap()))
        .collect();
    let a = analysis_from(ic, to, &lengths);
    let e = evaluate(&a, &r, &EvaluationSettings::default()).unwrap();
    let d_o = e.event(Event::RightInitialContact).unwrap();
    assert_eq!(d_o.detection.counts.true_positives, 29);
    assert_eq!(d_o.agreement.as_ref().unwrap().rmse, 0.0);
    // 28 detected strides (29 landings); the first row's swing precedes
    // the first detected landing, so 28 of 29 rows are matched.
    assert_eq!(e.strides.pairs.len(), 28);
    assert_eq!(e.strides.missed_reference, vec![0]);
    assert!(e.strides.extra_detected.is_empty());
    for p in &e.strides.pairs {
        assert_eq!(p.reference_index, p.detected_index + 1);
    }
    let len = e
        .metric(Metric::StrideLengthM)
        .unwrap()
        .agreement
        .clone()
        .unwrap();
    assert_eq!((len.n, len.rmse), (28, 0.0));
    assert!((len.icc_2_1.unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn pyshoe_references_against_themselves() {
    let Some(dir) = data_dir_or_skip("pyshoe self-evaluation") else {
        return;
    };
    for trial in pyshoe_trials(&dir) {
        let Some(path) = pyshoe_reference(&trial) else {
            continue;
        };
        let r = Reference::from_pyshoe_csv(&path).unwrap();
        // Land 10 ms before the foot is still, lift off 10 ms after it moves
        // again: inside the derived bounds.
        let EventTimes::Bounded(b) = &r.right_initial_contact.as_ref().unwrap().times else {
            panic!()
        };
        let landings: Vec<f64> = b.iter().map(|b| b.latest_s - 0.01).collect();
        let EventTimes::Bounded(t) = &r.right_toe_off.as_ref().unwrap().times else {
            panic!()
        };
        let toe_offs: Vec<f64> = t.iter().map(|b| b.earliest_s + 0.01).collect();
        let lengths: Vec<(f64, f64)> = r
            .strides
            .iter()
            .zip(&landings)
            .map(|(s, &l)| (l, s.record.stride_length_m.unwrap()))
            .collect();
        let a = analysis_from(&landings, &toe_offs, &lengths);
        let e = evaluate(&a, &r, &EvaluationSettings::default()).unwrap();
        let name = path.display();
        let d_o = e.stride_detection.unwrap().counts;
        assert_eq!(
            (d_o.true_positives, d_o.false_negatives, d_o.false_positives),
            (r.strides.len(), 0, 0),
            "{name}"
        );
        assert_eq!(
            e.stride_detection.unwrap().rates.specificity,
            Some(1.0),
            "{name}"
        );
        // Bounded references: counts, never a timing error.
        assert!(e
            .event(Event::RightInitialContact)
            .unwrap()
            .agreement
            .is_none());
        // Every reference stride but the first is the detected stride
        // ending at its landing; strides across an excluded gap hold no
        // anchor and are extras only when inside coverage (never here).
        let len = e.metric(Metric::StrideLengthM).unwrap();
        assert_eq!(len.pairs.len(), r.strides.len() - 1, "{name}");
        assert_eq!(
            len.agreement.as_ref().map_or(0.0, |a| a.rmse),
            0.0,
            "{name}"
        );
        assert!(
            e.strides.extra_detected.is_empty(),
            "{name}: {:?}",
            e.strides.extra_detected
        );
    }
}
