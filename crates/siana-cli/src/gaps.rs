//! Analysing around gaps (dropped Bluetooth packets): the pipeline assumes
//! uniform sampling, so integrating across a gap would join two moments
//! that are seconds apart. Instead the recording is cut at every gap, one
//! calibration (from the first segment that yields one, or the saved one)
//! is used for all segments, each segment is analysed on its own, and the
//! events and strides are merged back at their true times (the time axis
//! of the result counts the missing samples). No stride spans a gap.

use siana_core::calibration::rest::RestPeriod;
use siana_core::metrics::summary::summarize;
use siana_core::pipeline::{
    analyze_owned, calibrate_series, Analysis, Observer, PipelineSettings, SensorYaw,
};
use siana_core::sensor::ImuSeries;
use siana_core::CoreError;

use crate::input::Gap;

/// Segments shorter than this are skipped (s): too short for a stride
/// between two stances.
pub const MIN_SEGMENT_S: f64 = 2.0;

/// Passes the callbacks on, with a segment's trajectory samples numbered
/// on the recording's time axis (`at` = the segment's first sample there).
struct Shifted<'a> {
    inner: &'a mut dyn Observer,
    at: usize,
}

impl Observer for Shifted<'_> {
    fn stage_started(&mut self, stage: siana_core::pipeline::Stage) {
        self.inner.stage_started(stage);
    }
    fn stage_finished(&mut self, stage: siana_core::pipeline::Stage) {
        self.inner.stage_finished(stage);
    }
    fn progress(&mut self, stage: siana_core::pipeline::Stage, done: usize, total: usize) {
        self.inner.progress(stage, done, total);
    }
    fn wants_trajectory(&self) -> bool {
        self.inner.wants_trajectory()
    }
    fn trajectory(&mut self, k: usize, sample: &siana_core::strides::eskf::TrajectorySample) {
        self.inner.trajectory(k + self.at, sample);
    }
    fn part(&mut self, number: usize) {
        self.inner.part(number);
    }
}

/// [`analyze_owned`] on a recording with gaps (each segment a copy of its
/// own, handed over); without gaps, exactly `analyze_owned` of `series`.
/// Returns the merged analysis and warnings (skipped segments).
pub fn analyze_around_gaps(
    series: ImuSeries,
    gaps: &[Gap],
    settings: &PipelineSettings,
    saved: Option<&siana_core::pipeline::CalibrationResult>,
    rest: Option<RestPeriod>,
    observer: &mut dyn Observer,
) -> Result<(Analysis, Vec<String>), CoreError> {
    if gaps.is_empty() {
        return analyze_owned(series, settings, saved, rest, observer).map(|a| (a, Vec::new()));
    }
    let fs = series.sample_rate_hz;
    // [start, end) in samples of the series, and the index of the start on
    // the true time axis (samples since the first, missing ones counted).
    let mut segments = Vec::with_capacity(gaps.len() + 1);
    // Missing samples are counted per gap (each step's periods minus one),
    // not by rounding the running total of missing time: two steps of 1.6
    // periods lose two samples, not one.
    let (mut start, mut missing) = (0usize, 0usize);
    // The summary's duration counts the same missing samples.
    let missing_s = gaps.iter().map(|g| g.missing).sum::<usize>() as f64 / fs;
    for g in gaps.iter().chain(core::iter::once(&Gap {
        index: series.len(),
        after_s: 0.0,
        length_s: 0.0,
        missing: 0,
    })) {
        let end = g.index.clamp(start, series.len());
        segments.push((start, end, start + missing));
        missing += g.missing;
        start = end;
    }
    let slice = |(a, b, _): (usize, usize, usize)| series.samples(a..b);
    let mut warnings = Vec::new();
    let long_enough = |s: &(usize, usize, usize)| (s.1 - s.0) as f64 >= MIN_SEGMENT_S * fs;

    // One calibration: the saved one, or that of the first segment that
    // has a rest (`--rest` counts in the first segment's seconds).
    let calibration = match saved {
        Some(c) => *c,
        None => {
            let mut found = None;
            let mut first_err = None;
            for (k, s) in segments.iter().enumerate().filter(|(_, s)| long_enough(s)) {
                let given = if k == 0 { rest } else { None };
                match calibrate_series(&slice(*s), &settings.calibration, given) {
                    Ok(mut c) => {
                        let shift = s.2 as f64 / fs;
                        c.rest_s = (c.rest_s.0 + shift, c.rest_s.1 + shift);
                        found = Some(c);
                        break;
                    }
                    Err(e) => {
                        first_err.get_or_insert(e);
                    }
                }
            }
            match found {
                Some(c) => c,
                None => {
                    return Err(first_err.unwrap_or_else(|| {
                        CoreError::input_with(
                        "every segment between the gaps is shorter than {} s: nothing to analyse",
                        &[MIN_SEGMENT_S],
                    )
                    }))
                }
            }
        }
    };

    // One sensor yaw for the whole recording (one mount): with `auto`, the
    // one the segment with the most steps finds, given to every segment.
    let mut settings = *settings;
    let mut sensor_yaw = None;
    if settings.sensor_yaw == SensorYaw::Auto
        && segments.iter().filter(|s| long_enough(s)).count() > 1
    {
        sensor_yaw = segments
            .iter()
            .filter(|s| long_enough(s))
            .filter_map(|s| {
                analyze_owned(slice(*s), &settings, Some(&calibration), None, &mut ()).ok()
            })
            .map(|a| a.sensor_yaw)
            .max_by_key(|y| y.travel.map_or(0, |t| t.swings));
        if let Some(y) = sensor_yaw {
            settings.sensor_yaw = SensorYaw::Given(y.applied_deg);
        }
    }
    let settings = &settings;
    let mut merged: Option<Analysis> = None;
    for (k, s) in segments.iter().enumerate() {
        let (a, b, at) = *s;
        let segment = || {
            format!(
                "segment {} ({:.3}–{:.3} s)",
                k + 1,
                at as f64 / fs,
                (at + b - a) as f64 / fs
            )
        };
        if !long_enough(s) {
            if b > a {
                warnings.push(format!(
                    "{} is shorter than {MIN_SEGMENT_S} s: skipped",
                    segment()
                ));
            }
            continue;
        }
        observer.part(k + 1);
        let mut shifted = Shifted {
            inner: &mut *observer,
            at,
        };
        let part = match analyze_owned(slice(*s), settings, Some(&calibration), None, &mut shifted)
        {
            Ok(p) => p,
            Err(e) => {
                warnings.push(format!(
                    "{} could not be analysed and is skipped: {e}",
                    segment()
                ));
                continue;
            }
        };
        let m = merged.get_or_insert_with(|| Analysis {
            calibration,
            events: Default::default(),
            sample_rate_hz: fs,
            strides: Vec::new(),
            summary: part.summary,
            stride_boundary: part.stride_boundary,
            clipped_gyro_samples: 0,
            sensor_yaw: sensor_yaw.unwrap_or(part.sensor_yaw),
        });
        m.clipped_gyro_samples += part.clipped_gyro_samples;
        let shift = |v: &[usize]| v.iter().map(|i| i + at).collect::<Vec<_>>();
        m.events
            .right_initial_contact
            .extend(shift(&part.events.right_initial_contact));
        m.events
            .right_toe_off
            .extend(shift(&part.events.right_toe_off));
        m.events
            .left_initial_contact
            .extend(shift(&part.events.left_initial_contact));
        let offset_s = at as f64 / fs;
        for mut stride in part.strides {
            stride.index = m.strides.len();
            stride.start_s += offset_s;
            stride.end_s += offset_s;
            m.strides.push(stride);
        }
    }
    let mut m = merged.ok_or_else(|| {
        CoreError::input("no segment between the gaps could be analysed (see the warnings)")
    })?;
    let duration_s = series.duration_s() + missing_s;
    m.summary = summarize(
        &m.strides,
        m.events.right_initial_contact.len(),
        m.events.left_initial_contact.len(),
        duration_s,
    );
    Ok((m, warnings))
}
