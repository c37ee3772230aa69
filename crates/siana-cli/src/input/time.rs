//! The `time_s` column: order, rate and gaps (dropped Bluetooth packets).

use crate::error::UsageError;

/// A step longer than this many sample periods is a gap: samples were
/// dropped. Jitter of a BLE link stays well under half a period; one
/// missing sample already makes a step of 2 periods.
pub const GAP_PERIODS: f64 = 1.5;

/// Samples were lost between two rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// Index of the first sample after the gap.
    pub index: usize,
    /// `time_s` of the last sample before the gap, s.
    pub after_s: f64,
    /// Time missing: the step minus one period, s.
    pub length_s: f64,
    /// About how many samples are missing.
    pub missing: usize,
}

/// Checks a `time_s` column against the sample rate: strictly increasing,
/// and its mean period outside gaps within 1 % of 1/rate. Returns the gaps
/// (steps over [`GAP_PERIODS`] periods). `first_line` is the file line of
/// sample 0 (line numbers assume no comment lines among the samples).
pub fn check_time(
    times: &[f64],
    rate_hz: f64,
    name: &str,
    first_line: u64,
) -> Result<Vec<Gap>, UsageError> {
    let mut gaps = Vec::new();
    if times.len() < 2 {
        return Ok(gaps);
    }
    let period = 1.0 / rate_hz;
    // A wrong --rate first: judged on the median step (of at most ~100 000
    // evenly spaced steps), which gaps cannot move; otherwise every step of a
    // file at half the rate would look like a gap.
    let stride = (times.len() / 100_000).max(1);
    // Every `stride`-th step, as `times.windows(2).step_by(stride)` gives
    // them, by index (`StepBy` over `Windows` was ≈ 24 instructions a step,
    // callgrind; over a range it is a counter).
    let steps = || {
        (0..times.len() - 1)
            .step_by(stride)
            .map(|k| times[k + 1] - times[k])
    };
    // The median is decided by counting ([`median_is_off`]) in the pass
    // over the steps, and selected only for a message (issue 21: the copy
    // of the steps, their selection and a second pass were 39 instructions
    // a sample on the simulated 10-minute run, callgrind). A period that is
    // not positive and finite (never, for a validated rate) is judged
    // first, by the selection, as before.
    let counted = period.is_finite() && period > 0.0;
    if !counted && step_is_off(median_of(steps()), period) {
        return Err(rate_error(name, rate_hz, median_of(steps())));
    }
    let (mut sum, mut steps_in) = (0.0, 0usize);
    // The sampled steps by class (all are positive here: a step that is
    // not ends the pass).
    let mut sampled = StepCount::default();
    let mut until_sampled = 0usize;
    let mut bad = None;
    for (k, w) in times.windows(2).enumerate() {
        let dt = w[1] - w[0];
        // Zero, negative or NaN: an error (which, below).
        if dt <= 0.0 || dt.is_nan() {
            bad = Some(k);
            break;
        }
        if until_sampled == 0 {
            until_sampled = stride;
            sampled.add_positive(dt, period);
        }
        until_sampled -= 1;
        if dt > GAP_PERIODS * period {
            gaps.push(Gap {
                index: k + 1,
                after_s: w[0],
                length_s: dt - period,
                missing: ((dt / period).round() as usize).saturating_sub(1),
            });
        } else {
            sum += dt;
            steps_in += 1;
        }
    }
    if let Some(k) = bad {
        // The rate's error comes first, on every sampled step.
        if counted && median_is_off(steps(), period) {
            return Err(rate_error(name, rate_hz, median_of(steps())));
        }
        return Err(step_error(times, k, name, first_line));
    }
    // Every step positive: the sampled ones are in [`StepCount`]'s classes
    // 1–3 only.
    if counted && sampled.median_is_off() {
        return Err(rate_error(name, rate_hz, median_of(steps())));
    }
    if steps_in > 0 {
        let mean = sum / steps_in as f64;
        if (mean - period).abs() > 0.01 * period {
            return Err(rate_error(name, rate_hz, mean));
        }
    }
    Ok(gaps)
}

/// The error for step `k` of `times`, which is not positive: a repeated
/// time (zero) or one going backwards (negative or NaN).
#[cold]
#[inline(never)]
fn step_error(times: &[f64], k: usize, name: &str, first_line: u64) -> UsageError {
    let (t0, t1) = (times[k], times[k + 1]);
    let dt = t1 - t0;
    let line = first_line + k as u64 + 1;
    if dt == 0.0 {
        return UsageError(format!(
            "{name}: line {line}, column 'time_s': {t1:.6} s repeats the previous line's time \
             (a duplicated sample?); delete the duplicate"
        ));
    }
    UsageError(format!(
        "{name}: line {line}, column 'time_s': time goes backwards, {t1:.6} s after {t0:.6} s \
         (rows out of order, or two recordings concatenated); sort the rows or split the file"
    ))
}

/// Whether a step `d` fails the rate check: positive and more than 1 %
/// of `period` from it.
#[inline(always)]
fn step_is_off(d: f64, period: f64) -> bool {
    d > 0.0 && (d - period).abs() > 0.01 * period
}

/// The median of `steps` (at least one) as `f64::total_cmp` orders them:
/// the element at the middle index.
fn median_of(steps: impl Iterator<Item = f64>) -> f64 {
    let mut sample: Vec<f64> = steps.collect();
    let mid = sample.len() / 2;
    *sample.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// `step_is_off(median_of(steps), period)`, decided by counting instead
/// of selecting ([`StepCount`]; issue 21: the copy of the steps and their
/// selection were most of `check_time`'s 39 instructions a sample on the
/// simulated 10-minute run, callgrind). `period` is positive and finite
/// (the one caller checks: otherwise it takes the selection).
fn median_is_off(steps: impl Iterator<Item = f64>, period: f64) -> bool {
    debug_assert!(period.is_finite() && period > 0.0, "{period}");
    let mut count = StepCount::default();
    for d in steps {
        count.add(d, period);
    }
    count.median_is_off()
}

/// Steps counted against a positive, finite `period`, by the five
/// consecutive classes they fall into in `total_cmp`'s order: (0) not
/// above zero (the negative NaNs, −∞ to +0), (1) positive, off and below
/// `period`, (2) positive and not off, (3) off and above `period` (+∞
/// included), (4) the positive NaNs. Class 2 is an interval around
/// `period` (`d − period` rounds monotonically in `d`, so its magnitude
/// falls up to `period` and rises after it), so each class lies wholly
/// below the next, and the median is off exactly when the middle index
/// falls in class 1 or 3.
#[derive(Debug, Default, Clone, Copy)]
struct StepCount {
    len: usize,
    /// Class 0.
    low: usize,
    below: usize,
    above: usize,
    nan_up: usize,
}

impl StepCount {
    /// Counts step `d`.
    fn add(&mut self, d: f64, period: f64) {
        self.low += usize::from(d <= 0.0 || (d.is_nan() && d.is_sign_negative()));
        self.nan_up += usize::from(d.is_nan() && d.is_sign_positive());
        self.add_positive(d, period);
    }

    /// Counts step `d` known positive and not NaN (`check_time`'s, past
    /// its test: classes 0 and 4 left uncounted; per sampled step, inline,
    /// as cheap as the two counts it replaced).
    #[inline(always)]
    fn add_positive(&mut self, d: f64, period: f64) {
        let off = step_is_off(d, period);
        self.len += 1;
        self.below += usize::from(off && d < period);
        self.above += usize::from(off && d > period);
    }

    /// Whether the median of the steps counted (the element at the
    /// middle index in `total_cmp`'s order) is off the rate: the middle
    /// index in class 1 or 3.
    fn median_is_off(&self) -> bool {
        let mid = self.len / 2;
        let above_from = self.len - self.nan_up - self.above;
        (self.low..self.low + self.below).contains(&mid)
            || (above_from..above_from + self.above).contains(&mid)
    }
}

fn rate_error(name: &str, rate_hz: f64, step_s: f64) -> UsageError {
    // A time column in milli-, micro- or nanoseconds read as seconds: its
    // rate is 1e3, 1e6 or 1e9 times too low (within the 1 % of the check).
    let unit = [(1e-3, "ms"), (1e-6, "us"), (1e-9, "ns")]
        .into_iter()
        .find(|(k, _)| ((step_s * k) * rate_hz - 1.0).abs() < 0.01)
        .map_or(String::new(), |(_, u)| {
            format!(
                "; or, if the time column is in {u}, say so in its header (e.g. `time [{u}]`, `timestamp_{u}`)"
            )
        });
    UsageError(format!(
        "{name}: column 'time_s' says {:.4} Hz but the rate is {rate_hz} Hz; pass --rate {:.4} if the timestamps are right{unit}",
        1.0 / step_s,
        1.0 / step_s
    ))
}

/// The warning for the gaps of a recording: where and how long.
pub fn describe_gaps(gaps: &[Gap], name: &str, first_line: u64) -> String {
    let total: f64 = gaps.iter().map(|g| g.length_s).sum();
    let shown: Vec<String> = gaps
        .iter()
        .take(5)
        .map(|g| {
            format!(
                "{:.3} s at {:.3} s (line {}, ~{} samples)",
                g.length_s,
                g.after_s,
                first_line + g.index as u64,
                g.missing
            )
        })
        .collect();
    let more = if gaps.len() > 5 {
        format!(", and {} more", gaps.len() - 5)
    } else {
        String::new()
    };
    format!(
        "{name}: {} gap{} in time_s (dropped samples), {total:.3} s in all: {}{more}; \
         the segments between them are analysed separately with one calibration, no stride spans a gap",
        gaps.len(),
        if gaps.len() == 1 { "" } else { "s" },
        shown.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The count's answer is the selected median's, on seeded random
    /// steps at several rates: at the check's bounds (`period · 0.99`,
    /// `period · 1.01`, `period`, each ±4 ulps) and around them, zeros of
    /// both signs, negatives, infinities and NaNs of both signs, in sets
    /// of 1 to 40 steps, and in mostly-even sets where a few steps move.
    #[test]
    fn the_count_decides_as_the_selected_median() {
        let mut state = 0x3c6e_f372_fe94_f82b_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let (mut off, mut on) = (0, 0);
        for case in 0..200_000 {
            let rate = [400.0, 100.0, 102.4, 1000.0, 3.0][case % 5];
            let period = 1.0 / rate;
            let bound = [period * 0.99, period * 1.01, period];
            let step = |r: u64| -> f64 {
                match r % 14 {
                    0 => 0.0,
                    1 => -0.0,
                    2 => -period,
                    3 => f64::INFINITY,
                    4 => f64::NEG_INFINITY,
                    5 => f64::NAN,
                    6 => -f64::NAN,
                    7 => 2.0 * period,
                    8..=10 => {
                        let b = bound[(r / 14 % 3) as usize];
                        let ulps = (r / 42 % 9) as i64 - 4;
                        f64::from_bits((b.to_bits() as i64 + ulps) as u64)
                    }
                    _ => period * (0.95 + 0.1 * ((r >> 20) % 1000) as f64 / 1000.0),
                }
            };
            let n = 1 + (next() % 40) as usize;
            let even = case % 3 == 0;
            let steps: Vec<f64> = (0..n)
                .map(|_| {
                    let r = next();
                    if even && r % 5 != 0 {
                        period
                    } else {
                        step(r >> 3)
                    }
                })
                .collect();
            let want = step_is_off(median_of(steps.iter().copied()), period);
            assert_eq!(
                median_is_off(steps.iter().copied(), period),
                want,
                "{steps:?} {period}"
            );
            if want {
                off += 1;
            } else {
                on += 1;
            }
        }
        // Both answers were drawn often.
        assert!(off > 20_000 && on > 20_000, "{off} {on}");
    }

    /// `check_time` and the selecting check on the same column give the
    /// same gaps or the same message (asserted, `what` naming the case);
    /// true when the column is kept.
    fn same_answer_as_selection(times: &[f64], rate: f64, first_line: u64, what: &str) -> bool {
        let want = check_time_by_selection(times, rate, "t.csv", first_line);
        let got = check_time(times, rate, "t.csv", first_line);
        match (&got, &want) {
            (Ok(g), Ok(w)) => {
                assert_eq!(g, w, "{what}");
                true
            }
            (Err(g), Err(w)) => {
                assert_eq!(g.0, w.0, "{what}");
                false
            }
            _ => panic!("{what}: {got:?} but {want:?}"),
        }
    }

    /// `check_time` before the count (issue 21), the oracle.
    fn check_time_by_selection(
        times: &[f64],
        rate_hz: f64,
        name: &str,
        first_line: u64,
    ) -> Result<Vec<Gap>, UsageError> {
        let mut gaps = Vec::new();
        if times.len() < 2 {
            return Ok(gaps);
        }
        let period = 1.0 / rate_hz;
        // A wrong --rate first: judged on the median step (of at most ~100 000
        // evenly spaced steps), which gaps cannot move; otherwise every step of a
        // file at half the rate would look like a gap.
        let stride = (times.len() / 100_000).max(1);
        let mut sample: Vec<f64> = times
            .windows(2)
            .step_by(stride)
            .map(|w| w[1] - w[0])
            .collect();
        let mid = sample.len() / 2;
        let median = *sample.select_nth_unstable_by(mid, f64::total_cmp).1;
        if median > 0.0 && (median - period).abs() > 0.01 * period {
            return Err(rate_error(name, rate_hz, median));
        }
        let (mut sum, mut steps) = (0.0, 0usize);
        for (k, w) in times.windows(2).enumerate() {
            let dt = w[1] - w[0];
            let line = first_line + k as u64 + 1;
            if dt == 0.0 {
                return Err(UsageError(format!(
                    "{name}: line {line}, column 'time_s': {:.6} s repeats the previous line's time \
                     (a duplicated sample?); delete the duplicate",
                    w[1]
                )));
            }
            if dt.is_nan() || dt < 0.0 {
                return Err(UsageError(format!(
                    "{name}: line {line}, column 'time_s': time goes backwards, {:.6} s after {:.6} s \
                     (rows out of order, or two recordings concatenated); sort the rows or split the file",
                    w[1], w[0]
                )));
            }
            if dt > GAP_PERIODS * period {
                gaps.push(Gap {
                    index: k + 1,
                    after_s: w[0],
                    length_s: dt - period,
                    missing: ((dt / period).round() as usize).saturating_sub(1),
                });
            } else {
                sum += dt;
                steps += 1;
            }
        }
        if steps > 0 {
            let mean = sum / steps as f64;
            if (mean - period).abs() > 0.01 * period {
                return Err(rate_error(name, rate_hz, mean));
            }
        }
        Ok(gaps)
    }

    /// `check_time` gives the old check's answer (its gaps, or its error
    /// message) on seeded random time columns: at several rates, at the
    /// rate with jitter, off it by less and more than 1 %, with gaps,
    /// repeated times, steps backwards, NaN and infinite times, and long
    /// enough (up to 250,000 times) for a stride above 1.
    #[test]
    fn the_check_is_the_selecting_checks() {
        let mut state = 0x510e_527f_ade6_82d1_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let (mut ok, mut refused) = (0, 0);
        for case in 0..3_000 {
            let rate = [400.0, 100.0, 102.4, 1000.0][case % 4];
            let period = 1.0 / rate;
            let scale = [1.0, 1.009, 0.991, 1.011, 0.989, 2.0, 0.5][(next() % 7) as usize];
            let n = match case % 50 {
                0 => 200_000 + (next() % 50_000) as usize,
                1..=9 => 2 + (next() % 3) as usize,
                _ => 2 + (next() % 400) as usize,
            };
            let odd = next() % 4;
            let mut times = Vec::with_capacity(n);
            let mut t = (next() % 1000) as f64 * 0.001;
            for _ in 0..n {
                times.push(t);
                let r = next();
                let jitter = ((r >> 32) % 1000) as f64 * 1e-6 - 5e-4;
                let mut d = period * scale * (1.0 + jitter);
                if odd > 0 && r % (50 + 2000 * (odd - 1)) == 0 {
                    d = match (r >> 8) % 8 {
                        0 => 0.0,
                        1 => -period,
                        2 => f64::NAN,
                        3 => f64::INFINITY,
                        _ => period * (2 + (r >> 12) % 5) as f64,
                    };
                }
                t += d;
            }
            for first_line in [1, 7] {
                if same_answer_as_selection(&times, rate, first_line, &format!("case {case}")) {
                    ok += 1;
                } else {
                    refused += 1;
                }
            }
        }
        // Both answers were drawn often.
        assert!(ok > 1_000 && refused > 1_000, "{ok} {refused}");
    }

    /// Which steps the median reads: columns whose every `q`-th step
    /// (from `r`) is 3 % long and the others on the rate, so the median of
    /// a different choice of steps (a shifted or wider sampling) decides
    /// otherwise; short ones (every step read) and long ones (every other
    /// step read).
    #[test]
    fn the_median_reads_the_same_steps_as_the_selecting_check() {
        let period = 1.0 / 400.0;
        let (mut ok, mut refused) = (0, 0);
        for n in (2..40).chain([200_001, 200_002, 200_003, 300_001]) {
            for q in 2..=4 {
                for r in 0..q {
                    let mut times = Vec::with_capacity(n);
                    let mut t = 0.0;
                    for k in 0..n {
                        times.push(t);
                        t += if k % q == r { period * 1.03 } else { period };
                    }
                    if same_answer_as_selection(&times, 400.0, 2, &format!("{n} {q} {r}")) {
                        ok += 1;
                    } else {
                        refused += 1;
                    }
                }
            }
        }
        assert!(ok > 50 && refused > 50, "{ok} {refused}");
    }

    /// A column at the rate or within 1 % of it passes, one off by more
    /// is refused naming the median's rate.
    #[test]
    fn a_rate_off_by_more_than_a_percent_is_refused_and_within_it_kept() {
        let times = |step: f64| (0..1000).map(|k| k as f64 * step).collect::<Vec<_>>();
        let period = 1.0 / 400.0;
        assert!(check_time(&times(period), 400.0, "t", 2).is_ok());
        assert!(check_time(&times(period * 1.009), 400.0, "t", 2).is_ok());
        assert!(check_time(&times(period * 0.991), 400.0, "t", 2).is_ok());
        for step in [period * 1.011, period * 0.989, period * 2.0] {
            let e = check_time(&times(step), 400.0, "t", 2).unwrap_err().0;
            assert!(e.contains(&format!("{:.4} Hz", 1.0 / step)), "{e}");
        }
    }
}
