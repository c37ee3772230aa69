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
