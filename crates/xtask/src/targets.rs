//! The targets of issue 4 ("centimetre strides and millisecond events"),
//! measured for one method and stated met / missed.
//!
//! Inputs: the method's evaluations with strides landing to landing (the
//! simulator truth's strides, gaitmap's exact events) and with strides
//! mid-stance to mid-stance (`--stride-boundary mid-stance`, like the
//! PyShoe and gaitmap references), the stride-detection rule per trial
//! ([`stride_rule`]) and the strides found in the non-gait recordings.

use siana_lab::eval::analysis::AnalysisJson;
use siana_lab::eval::reference::Reference;
use siana_lab::eval::stats::PairedValue;
use siana_lab::eval::Metric;

/// The stride-detection rule on one trial: of the reference strides
/// (mid-stance to mid-stance), how many hold exactly one detected right
/// landing and exactly one detected right toe-off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StrideRule {
    pub reference_strides: usize,
    pub satisfied: usize,
}

/// Counts [`StrideRule`] for one analysis against its reference. A
/// reference stride is `[start_s, end_s)`, so an event on a shared
/// boundary counts once.
pub fn stride_rule(analysis: &AnalysisJson, reference: &Reference) -> StrideRule {
    stride_rule_where(analysis, reference, |_| true)
}

/// [`stride_rule`] on the reference strides `keep` accepts (by index).
pub fn stride_rule_where(
    analysis: &AnalysisJson,
    reference: &Reference,
    keep: impl Fn(usize) -> bool,
) -> StrideRule {
    let inside = |times: &[f64], a: f64, b: f64| times.iter().filter(|&&t| a <= t && t < b).count();
    let mut rule = StrideRule::default();
    for (i, s) in reference.strides.iter().enumerate() {
        if !keep(i) {
            continue;
        }
        let (a, b) = (s.record.start_s, s.record.end_s);
        rule.reference_strides += 1;
        if inside(&analysis.events.right_initial_contact_s, a, b) == 1
            && inside(&analysis.events.right_toe_off_s, a, b) == 1
        {
            rule.satisfied += 1;
        }
    }
    rule
}

/// The `metric` pairs of the matched strides whose reference stride
/// `keep` accepts (by its index in the reference).
pub fn pairs_where(
    evaluation: &siana_lab::eval::Evaluation,
    analysis: &AnalysisJson,
    reference: &Reference,
    metric: Metric,
    keep: impl Fn(usize) -> bool,
) -> Vec<PairedValue> {
    let r = &reference.strides;
    pairs_against(evaluation, analysis, metric, |i| {
        keep(i).then(|| metric.of(&r.get(i)?.record)).flatten()
    })
}

/// The `metric` of each matched stride against a reference value computed
/// apart (by reference stride index; `None` leaves the pair out), e.g. a
/// height from the VICON track moved to the accelerometer ([`crate::lever`]).
pub fn pairs_against(
    evaluation: &siana_lab::eval::Evaluation,
    analysis: &AnalysisJson,
    metric: Metric,
    reference_value: impl Fn(usize) -> Option<f64>,
) -> Vec<PairedValue> {
    evaluation
        .strides
        .pairs
        .iter()
        .filter_map(|p| {
            Some(PairedValue {
                detected: metric.of(analysis.strides.get(p.detected_index)?)?,
                reference: reference_value(p.reference_index)?,
            })
        })
        .collect()
}

/// Mean-speed pairs of the matched strides whose reference stride shares
/// both ends with its neighbours (the previous stride ends where it
/// starts, the next starts where it ends). PyShoe's reference splits a
/// stance's still period in two when VICON sees the foot move above
/// 0.35 m/s inside it (≈ 15 % of consecutive strides): such a stride's
/// end is not its stance's centre, and its time is not comparable.
pub fn unsplit_mean_speed_pairs(
    evaluation: &siana_lab::eval::Evaluation,
    analysis: &AnalysisJson,
    reference: &Reference,
) -> Vec<PairedValue> {
    const SAME_S: f64 = 1e-3;
    let r = &reference.strides;
    let unsplit = |i: usize| {
        i > 0
            && i + 1 < r.len()
            && (r[i - 1].record.end_s - r[i].record.start_s).abs() < SAME_S
            && (r[i + 1].record.start_s - r[i].record.end_s).abs() < SAME_S
    };
    pairs_where(
        evaluation,
        analysis,
        reference,
        Metric::MeanSpeedMS,
        unsplit,
    )
}

/// Shortest frozen VICON stretch counted as a hold, s (first to last of
/// 11 identical rows at 200 Hz).
pub const HOLD_MIN_S: f64 = 0.05;
/// Mean IMU angular rate above which a frozen VICON position cannot be a
/// still foot, rad/s: a point 5 cm from the rotation axis then moves
/// ≥ 5 mm in those 50 ms, 500× the track's 10 µm resolution.
pub const HOLD_MIN_RATE_RAD_S: f64 = 2.0;

/// VICON holds: stretches `[t_a, t_b]` of at least [`HOLD_MIN_S`] where the
/// position repeats exactly (a dropped marker, the track held) while the
/// IMU turns faster than [`HOLD_MIN_RATE_RAD_S`] on average. `rate_at(t)`
/// gives the IMU's |ω| at time `t`. The PyShoe reference's still rule
/// (speed < 0.35 m/s for ≥ 30 ms) reads such a hold as a stance.
pub fn vicon_holds(
    times_s: &[f64],
    positions_m: &[[f64; 3]],
    rate_at: impl Fn(f64) -> Option<f64>,
) -> Vec<(f64, f64)> {
    let n = times_s.len().min(positions_m.len());
    let mut holds = Vec::new();
    let mut k = 1;
    while k < n {
        if positions_m[k] != positions_m[k - 1] {
            k += 1;
            continue;
        }
        let start = k - 1;
        while k < n && positions_m[k] == positions_m[start] {
            k += 1;
        }
        let (a, b) = (times_s[start], times_s[k - 1]);
        // Rows are timed to 10 µs in the CSV: allow for the rounding.
        if b - a >= HOLD_MIN_S - 1e-6 {
            let rates: Vec<f64> = times_s[start..k]
                .iter()
                .filter_map(|&t| rate_at(t))
                .collect();
            let mean = rates.iter().sum::<f64>() / rates.len().max(1) as f64;
            if !rates.is_empty() && mean > HOLD_MIN_RATE_RAD_S {
                holds.push((a, b));
            }
        }
    }
    holds
}

/// Per hold: the larger of the track's one-row jumps into and out of it,
/// m (a marker lost and found again jumps; a foot moves ≤ 5 cm per 5 ms
/// row even at 10 m/s).
pub fn hold_edge_jumps(
    times_s: &[f64],
    positions_m: &[[f64; 3]],
    holds: &[(f64, f64)],
) -> Vec<f64> {
    let n = times_s.len().min(positions_m.len());
    let jump = |i: usize, j: usize| -> f64 {
        (0..3)
            .map(|k| positions_m[j][k] - positions_m[i][k])
            .map(|d| d * d)
            .sum::<f64>()
            .sqrt()
    };
    holds
        .iter()
        .map(|&(a, b)| {
            let first = times_s[..n].partition_point(|&t| t < a);
            let last = times_s[..n].partition_point(|&t| t <= b);
            let into = if first > 0 && first < n {
                jump(first - 1, first)
            } else {
                0.0
            };
            let out = if last > 0 && last < n {
                jump(last - 1, last)
            } else {
                0.0
            };
            into.max(out)
        })
        .collect()
}

/// The track's horizontal mean speed over `[start_s, end_s]`: its
/// horizontal displacement between the two instants (linear interpolation
/// between rows) over the time, m/s. `None` for an empty interval, an
/// instant outside the track, or a non-finite position.
pub fn track_mean_speed(
    times_s: &[f64],
    positions_m: &[[f64; 3]],
    start_s: f64,
    end_s: f64,
) -> Option<f64> {
    let n = times_s.len().min(positions_m.len());
    let at = |t: f64| -> Option<[f64; 2]> {
        if !(times_s[0] <= t && t <= times_s[n - 1]) {
            return None;
        }
        let k = times_s[..n].partition_point(|&x| x <= t);
        let (i, j) = (k.checked_sub(1)?, k.min(n - 1));
        let span = times_s[j] - times_s[i];
        let w = if span > 0.0 {
            (t - times_s[i]) / span
        } else {
            0.0
        };
        let p =
            |axis: usize| positions_m[i][axis] + w * (positions_m[j][axis] - positions_m[i][axis]);
        let xy = [p(0), p(1)];
        xy.iter().all(|v| v.is_finite()).then_some(xy)
    };
    if n == 0 || end_s.partial_cmp(&start_s) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let (a, b) = (at(start_s)?, at(end_s)?);
    Some((b[0] - a[0]).hypot(b[1] - a[1]) / (end_s - start_s))
}

/// Per matched stride whose reference stride `keep` accepts (by index):
/// the analysis's reported mean speed, its own `L/T` over its own
/// `[start_s, end_s]`, against `truth(start_s, end_s)`, the reference's
/// mean speed over that same interval (`None` leaves the pair out). Both
/// sides then time the same stretch, so the pair measures the speed, not
/// where each side cuts a stance.
pub fn same_interval_speed_pairs(
    evaluation: &siana_lab::eval::Evaluation,
    analysis: &AnalysisJson,
    keep: impl Fn(usize) -> bool,
    truth: impl Fn(f64, f64) -> Option<f64>,
) -> Vec<PairedValue> {
    evaluation
        .strides
        .pairs
        .iter()
        .filter(|p| keep(p.reference_index))
        .filter_map(|p| {
            let s = analysis.strides.get(p.detected_index)?;
            Some(PairedValue {
                detected: s.mean_speed_m_s?,
                reference: truth(s.start_s, s.end_s)?,
            })
        })
        .collect()
}

/// Per reference stride: whether a hold ([`vicon_holds`]) overlaps it.
pub fn strides_with_holds(reference: &Reference, holds: &[(f64, f64)]) -> Vec<bool> {
    reference
        .strides
        .iter()
        .map(|s| {
            holds
                .iter()
                .any(|&(a, b)| a < s.record.end_s && b >= s.record.start_s)
        })
        .collect()
}

/// Strides found in a recording with no gait reference (crawling,
/// shuffling, broken tracks).
#[derive(Debug, Clone, PartialEq)]
pub struct NonGaitTrial {
    pub trial: String,
    pub strides: usize,
    /// Of those, the strides the PyShoe reference's own rule would keep
    /// (at least [`REFERENCE_MIN_LENGTH_M`], at most
    /// [`REFERENCE_MAX_TIME_S`] mid-stance to mid-stance, as the reference
    /// times them: pass a mid-stance analysis): stride-like motion, walking
    /// with a broken track, rather than turning on the spot or stopping.
    pub stride_like: usize,
    pub duration_s: f64,
}

/// The PyShoe reference leaves out strides shorter than this, m (turning
/// on the spot; data README).
pub const REFERENCE_MIN_LENGTH_M: f64 = 0.3;
/// … and longer than this, s (stopping).
pub const REFERENCE_MAX_TIME_S: f64 = 2.5;

impl NonGaitTrial {
    /// The trial's strides and how many of them are stride-like.
    pub fn of(trial: &str, analysis: &AnalysisJson) -> NonGaitTrial {
        let stride_like = analysis
            .strides
            .iter()
            .filter(|s| {
                s.stride_length_m
                    .is_some_and(|l| l >= REFERENCE_MIN_LENGTH_M)
                    && s.end_s - s.start_s <= REFERENCE_MAX_TIME_S
            })
            .count();
        NonGaitTrial {
            trial: trial.to_string(),
            strides: analysis.strides.len(),
            stride_like,
            duration_s: analysis.duration_s().unwrap_or(0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use siana_lab::eval::{evaluate, EvaluationSettings};

    const HEADER: &str = "stride_start_s,stride_end_s,still_end_s,next_still_start_s,stride_length_m,max_foot_height_m,mean_speed_m_s\n";

    /// Four reference strides of 1 s; the third starts 0.2 s after the
    /// second ends (a split still period).
    fn reference() -> Reference {
        let text = format!(
            "{HEADER}1.0,2.0,1.2,1.8,1.0,0.1,1.0\n2.0,3.0,2.2,2.8,1.0,0.1,1.0\n3.2,4.2,3.4,4.0,1.0,0.1,1.0\n4.2,5.2,4.4,5.0,1.0,0.1,1.0\n5.2,6.2,5.4,6.0,1.0,0.1,1.0\n"
        );
        Reference::from_pyshoe_csv_str(&text, "test").unwrap()
    }

    fn analysis(landings: &[f64], toe_offs: &[f64]) -> AnalysisJson {
        let strides: Vec<serde_json::Value> = (0..5)
            .map(|i| {
                let start = 1.0 + i as f64 + if i >= 2 { 0.2 } else { 0.0 };
                serde_json::json!({"index": i, "start_s": start, "end_s": start + 1.0,
                    "stride_length_m": 1.0, "mean_speed_m_s": 1.0 + 0.1 * i as f64})
            })
            .collect();
        let doc = serde_json::json!({
            "input": {"duration_s": 8.0},
            "events": {"right_initial_contact_s": landings, "right_toe_off_s": toe_offs,
                       "left_initial_contact_s": []},
            "strides": strides,
        });
        AnalysisJson::from_json_str(&doc.to_string(), "test").unwrap()
    }

    #[test]
    fn the_stride_rule_counts_exactly_one_of_each_inside() {
        let r = reference();
        // Stride 1 (2.0–3.0) has two landings, stride 3 (4.2–5.2) no
        // toe-off; a landing on the boundary 6.2 belongs to no stride.
        let a = analysis(&[1.9, 2.5, 2.9, 4.0, 5.0, 5.9, 6.2], &[1.3, 2.3, 3.5, 5.5]);
        let rule = stride_rule(&a, &r);
        assert_eq!(rule.reference_strides, 5);
        assert_eq!(rule.satisfied, 3, "{rule:?}");
    }

    #[test]
    fn only_strides_with_shared_ends_give_unsplit_speeds() {
        let r = reference();
        let a = analysis(&[1.9, 2.9, 4.0, 5.0, 6.0], &[1.3, 2.3, 3.5, 4.5, 5.5]);
        let e = evaluate(&a, &r, &EvaluationSettings::default()).unwrap();
        let p = unsplit_mean_speed_pairs(&e, &a, &r);
        // Strides 0 and 4 have a missing neighbour, 1 and 2 sit on the
        // split: only stride 3 (detected speed 1.3) is left.
        assert_eq!(p.len(), 1, "{p:?}");
        assert!((p[0].detected - 1.3).abs() < 1e-12 && p[0].reference == 1.0);
    }

    #[test]
    fn non_gait_strides_count_those_the_reference_rule_would_keep() {
        // 0.2 m (turning on the spot), 0.3 m in 2.5 s (both bounds kept),
        // 1 m in 3 s (a stop), no length, and 1 m in 1 s.
        let strides = serde_json::json!([
            {"start_s": 0.0, "end_s": 1.0, "stride_length_m": 0.2},
            {"start_s": 1.0, "end_s": 3.5, "stride_length_m": 0.3},
            {"start_s": 3.5, "end_s": 6.5, "stride_length_m": 1.0},
            {"start_s": 6.5, "end_s": 7.5},
            {"start_s": 7.5, "end_s": 8.5, "stride_length_m": 1.0},
        ]);
        let doc = serde_json::json!({
            "input": {"duration_s": 60.0},
            "events": {"right_initial_contact_s": [], "right_toe_off_s": [],
                       "left_initial_contact_s": []},
            "strides": strides,
        });
        let a = AnalysisJson::from_json_str(&doc.to_string(), "test").unwrap();
        let t = NonGaitTrial::of("x", &a);
        assert_eq!((t.strides, t.stride_like, t.duration_s), (5, 2, 60.0));
    }

    #[test]
    fn holds_need_an_exact_repeat_of_50_ms_while_the_imu_turns() {
        // 200 Hz: samples 10..=20 frozen (50 ms), 40..=45 frozen (25 ms).
        let t: Vec<f64> = (0..60).map(|k| k as f64 / 200.0).collect();
        let pos: Vec<[f64; 3]> = (0..60)
            .map(|k| {
                let k = match k {
                    10..=20 => 10,
                    40..=45 => 40,
                    k => k,
                };
                [k as f64 * 1e-3, 0.0, 0.0]
            })
            .collect();
        // The IMU turns at 3 rad/s: only the 50 ms stretch is a hold.
        let turning = vicon_holds(&t, &pos, |_| Some(3.0));
        assert_eq!(turning, vec![(0.05, 0.1)]);
        // A still IMU: a frozen track may be a still foot, not a hold.
        assert!(vicon_holds(&t, &pos, |_| Some(0.5)).is_empty());
        // No IMU samples there: not counted.
        assert!(vicon_holds(&t, &pos, |_| None).is_empty());
        let r = reference();
        let flags = strides_with_holds(&r, &[(2.95, 3.05)]);
        let first_hit = r
            .strides
            .iter()
            .position(|s| s.record.start_s <= 3.05 && 2.95 < s.record.end_s);
        assert_eq!(flags.iter().position(|&f| f), first_hit);
        assert!(flags.iter().filter(|&&f| f).count() >= 1);
    }

    #[test]
    fn the_track_mean_speed_is_the_horizontal_displacement_over_the_time() {
        // 10 Hz rows: x at 1 m/s, y at 0.5 m/s, z climbing (ignored).
        let t: Vec<f64> = (0..11).map(|k| k as f64 / 10.0).collect();
        let pos: Vec<[f64; 3]> = t.iter().map(|&t| [t, 0.5 * t, 3.0 * t]).collect();
        let v = track_mean_speed(&t, &pos, 0.25, 0.85).unwrap();
        assert!((v - 1.25f64.sqrt()).abs() < 1e-12, "{v}");
        // An instant outside the track, an empty or reversed interval.
        assert!(track_mean_speed(&t, &pos, 0.5, 1.05).is_none());
        assert!(track_mean_speed(&t, &pos, -0.1, 0.5).is_none());
        assert!(track_mean_speed(&t, &pos, 0.5, 0.5).is_none());
        assert!(track_mean_speed(&t, &pos, 0.6, 0.5).is_none());
        // The last row itself is inside.
        assert!(track_mean_speed(&t, &pos, 0.0, 1.0).is_some());
    }

    #[test]
    fn same_interval_speeds_pair_each_stride_with_the_truth_over_its_own_ends() {
        let r = reference();
        let a = analysis(&[1.9, 2.9, 4.0, 5.0, 6.0], &[1.3, 2.3, 3.5, 4.5, 5.5]);
        let e = evaluate(&a, &r, &EvaluationSettings::default()).unwrap();
        // The truth reads the detected stride's own ends: 1 m/s per unit start.
        let p = same_interval_speed_pairs(&e, &a, |i| i != 1, |a, b| (b > a).then_some(a));
        let detected: Vec<f64> = p.iter().map(|p| p.detected).collect();
        let truth: Vec<f64> = p.iter().map(|p| p.reference).collect();
        // Reference stride 1 is refused; the others keep their own ends.
        assert_eq!(detected.len(), 4, "{p:?}");
        for (d, t) in detected.iter().zip(&truth) {
            let i = ((d - 1.0) / 0.1).round();
            let start = 1.0 + i + if i >= 2.0 { 0.2 } else { 0.0 };
            assert!((t - start).abs() < 1e-12, "{d} {t}");
        }
        assert!(!detected.iter().any(|&d| (d - 1.1).abs() < 1e-12));
        // A truth without a value leaves the pair out.
        assert!(same_interval_speed_pairs(&e, &a, |_| true, |_, _| None).is_empty());
    }
}
