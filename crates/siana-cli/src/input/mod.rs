//! Reading a recording: CSV columns, presets and unit/axis overrides.

pub mod checks;
pub mod columns;
pub mod foot;
pub mod frame;
pub mod npy;
pub mod plausibility;
pub mod reader;
pub mod time;

use std::path::Path;

use siana_core::sensor::{ImuSeries, SensorFrameSettings};

pub use checks::{check_range, MAX_ACC_M_S2, MAX_GYRO_RAD_S};

use crate::error::UsageError;

pub use columns::{ColumnMap, COLUMNS};
pub use frame::{
    acc_unit_name, gyro_unit_name, parse_axes, AccUnitArg, Foot, FrameArgs, GyroUnitArg,
    InputFrame, Preset,
};
pub use reader::{parse_csv, parse_reader, read_csv, CsvOptions, RawRecording};
pub use time::{check_time, Gap};

/// A recording loaded for analysis: the series in the local frame (SI),
/// the gaps of its `time_s` column and the warnings to show.
#[derive(Debug, Clone)]
pub struct Recording {
    pub series: ImuSeries,
    pub gaps: Vec<Gap>,
    pub warnings: Vec<String>,
    /// File line of the first sample.
    pub first_line: u64,
    /// The conventions the series was read with: the flags', with the
    /// header's unit hints (and, with `--axes auto`, the axes found).
    pub frame: SensorFrameSettings,
    /// The foot that carries the sensor; a left foot's series is mirrored
    /// to a right foot's ([`ImuSeries::mirror_sagittal`]).
    pub foot: Foot,
}

/// Reads a recording and converts it to the local frame in SI: refuses
/// what cannot be analysed (see docs/errors.md), finds gaps, warns about
/// saturated axes.
pub fn load_recording(
    path: &Path,
    frame: &InputFrame,
    csv: &CsvOptions,
) -> Result<Recording, UsageError> {
    let rec = read_samples(path, csv)?;
    let name = path.display().to_string();
    // A regular file can be read again, for the hint at a fitting preset
    // after a failure: the raw rows need not be kept beside the local
    // series while it is checked (issue 21: the default preset's peak on
    // the simulated 10-minute run, 104 B a sample of heap with the rows
    // and times kept, massif). A pipe or a FIFO is not read twice.
    if path.metadata().is_ok_and(|m| m.is_file()) {
        return checked_with_hint(rec, frame, &name, Some(|| read_samples(path, csv)));
    }
    check_recording(rec, frame, &name)
}

/// Reads a recording's rows: a NumPy `.npy` array ([`npy`]) or a CSV file
/// (the CSV options apply to CSV only).
pub fn read_samples(path: &Path, csv: &CsvOptions) -> Result<RawRecording, UsageError> {
    if npy::is_npy(path) {
        npy::read_npy(path)
    } else {
        read_csv(path, csv)
    }
}

/// The units of `frame` with the header's unit hints for those the user
/// did not state (`--acc-unit`/`--gyro-unit`, or a `--preset`), and the
/// notes that say what the header decided or where it disagrees.
pub fn apply_unit_hints(
    frame: &InputFrame,
    header: Option<&columns::Header>,
    name: &str,
) -> (SensorFrameSettings, Vec<String>) {
    let mut f = frame.settings;
    let mut notes = Vec::new();
    let Some(h) = header else {
        return (f, notes);
    };
    for n in &h.notes {
        notes.push(format!("{name}: {n}"));
    }
    if let Some(u) = h.acc_unit {
        let hint = UnitHint {
            sensor: "accelerometer",
            flag: "--acc-unit",
            given: frame.acc_unit_given,
            column: &h.names[0],
        };
        f.acc_unit = hint.apply(
            u,
            f.acc_unit,
            frame.preset_given,
            acc_unit_name,
            name,
            &mut notes,
        );
    }
    if let Some(u) = h.gyro_unit {
        let hint = UnitHint {
            sensor: "gyroscope",
            flag: "--gyro-unit",
            given: frame.gyro_unit_given,
            column: &h.names[3],
        };
        f.gyro_unit = hint.apply(
            u,
            f.gyro_unit,
            frame.preset_given,
            gyro_unit_name,
            name,
            &mut notes,
        );
    }
    (f, notes)
}

/// A unit the header writes for one sensor, against what the flags say.
struct UnitHint<'a> {
    sensor: &'static str,
    flag: &'static str,
    /// The unit flag was given.
    given: bool,
    /// The header column the unit came from.
    column: &'a str,
}

impl UnitHint<'_> {
    /// The unit to use: the header's `hint` where neither the unit flag nor
    /// a `--preset` states one, else `current`; a note says what decided.
    fn apply<U: PartialEq + Copy>(
        &self,
        hint: U,
        current: U,
        preset_given: bool,
        unit_name: fn(U) -> &'static str,
        name: &str,
        notes: &mut Vec<String>,
    ) -> U {
        let (sensor, column) = (self.sensor, self.column);
        if !self.given && !preset_given {
            if hint != current {
                notes.push(format!(
                    "{name}: {sensor} unit {} from the header ('{column}'), as {} was not given",
                    unit_name(hint),
                    self.flag
                ));
            }
            return hint;
        }
        if hint != current {
            notes.push(format!(
                "{name}: the header writes the {sensor} in {} ('{column}'), but {} says {}: using {}",
                unit_name(hint),
                if self.given { self.flag } else { "--preset" },
                unit_name(current),
                unit_name(current)
            ));
        }
        current
    }
}

/// The checks of [`load_recording`] on rows already read (a CSV, or the
/// Python package's arrays): the header's unit hints, `time_s` against the
/// rate and its gaps, the gravity unit, the range, saturation; then the
/// local frame, checked for plausibility (rate, gyroscope unit, axes) or
/// found (`--axes auto`), and a left foot mirrored to a right foot.
pub fn check_recording(
    rec: RawRecording,
    frame: &InputFrame,
    name: &str,
) -> Result<Recording, UsageError> {
    checked_with_hint(
        rec,
        frame,
        name,
        None::<fn() -> Result<RawRecording, UsageError>>,
    )
}

/// [`check_recording`], where `read_again` (if any) gives the same rows
/// once more for the hint at a fitting preset after a failure (a file
/// read again), so `rec`'s are not kept for it. A second read that fails
/// leaves the error without the hint.
fn checked_with_hint(
    mut rec: RawRecording,
    frame: &InputFrame,
    name: &str,
    read_again: Option<impl FnOnce() -> Result<RawRecording, UsageError>>,
) -> Result<Recording, UsageError> {
    let name = name.to_string();
    // With a preset or --axes auto no hint at a fitting preset follows a
    // failure; with one, the rows can be read again: either way nothing
    // reads the raw rows once the local series is made from them, which
    // is made in their place (issue 21: 48 B a sample less at the input's
    // peak, and the times' 8 B).
    let hint = !(frame.preset_given || frame.axes_auto);
    let take_rows = !hint || read_again.is_some();
    checked_ref(&mut rec, frame, &name, take_rows).map_err(|e| {
        // A default preset that fails: say so, and which preset fits.
        if !hint {
            return e;
        }
        let fits = match read_again {
            None => plausibility::fitting_presets(&rec, &name),
            Some(read) => read()
                .map(|again| plausibility::fitting_presets(&again, &name))
                .unwrap_or_default(),
        };
        if fits.is_empty() {
            return e;
        }
        let names: Vec<String> = fits.iter().map(|p| format!("--preset {}", p.name())).collect();
        UsageError(format!(
            "{}. The default --preset siana's checks failed: {} fits these data (its units, rate and axes pass), or --axes auto finds the axes from them",
            e.0.trim_end_matches('.'),
            names.join(" or ")
        ))
    })
}

/// [`check_recording`]'s checks, before any hint at a preset that fits.
///
/// `take_rows`: the local series is made in the place of `rec`'s rows,
/// which are left empty.
fn checked_ref(
    rec: &mut RawRecording,
    frame: &InputFrame,
    name: &str,
    take_rows: bool,
) -> Result<Recording, UsageError> {
    let name = name.to_string();
    let (settings, mut warnings) = apply_unit_hints(frame, rec.header.as_ref(), &name);
    let gaps = match &rec.time_s {
        Some(t) => check_time(t, settings.sample_rate_hz, &name, rec.first_line)?,
        None => Vec::new(),
    };
    // Once checked, the times are read only for a hint at a fitting preset
    // (`plausibility::fitting_presets`); without one, only whether the
    // recording had them (`local_series`: the rate check): they are freed
    // here, before the local series and its checks (issue 21: 8 B a sample
    // less at the input's peak, which the axes checks' whole-recording
    // signals sit on).
    if take_rows {
        if let Some(t) = rec.time_s.as_mut() {
            *t = Vec::new();
        }
    }
    // Gravity first: a wrong unit also trips the range check, but this
    // message names the right unit.
    checks::check_gravity(rec, &settings, &name)?;
    // The columns' peaks, found once for the range and the saturation.
    let peaks = checks::column_peaks(rec);
    checks::check_range_with(rec, &settings, &name, &peaks.peak)?;
    warnings.extend(checks::saturation_warnings_with(&settings, &name, &peaks));
    if !gaps.is_empty() {
        warnings.push(time::describe_gaps(&gaps, &name, rec.first_line));
    }
    let (mut series, settings) =
        plausibility::local_series(rec, frame, settings, &name, &mut warnings, take_rows)?;
    if frame.foot == Foot::Left {
        series.mirror_sagittal();
    }
    Ok(Recording {
        series,
        gaps,
        warnings,
        first_line: rec.first_line,
        frame: settings,
        foot: frame.foot,
    })
}

/// [`load_recording`] with the default CSV options, for recordings known
/// to be whole (the shared data): the series only.
pub fn load(path: &Path, frame: &SensorFrameSettings) -> Result<ImuSeries, UsageError> {
    load_recording(path, &InputFrame::from(*frame), &CsvOptions::default()).map(|r| r.series)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_columns_in_any_order_and_ignores_others() {
        let text = "gyr_z,acc_x,extra,acc_y,acc_z,gyr_x,gyr_y\n6,1,99,2,3,4,5\n";
        let rec = parse_csv(text, "t.csv").unwrap();
        assert_eq!(rec.acc, vec![[1.0, 2.0, 3.0]]);
        assert_eq!(rec.gyr, vec![[4.0, 5.0, 6.0]]);
        assert!(rec.time_s.is_none());
    }

    #[test]
    fn bad_number_names_file_line_and_column() {
        let text = "acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n1,2,3,4,5,6\n1,2,oops,4,5,6\n";
        let err = parse_csv(text, "rec.csv").unwrap_err().0;
        assert!(
            err.contains("rec.csv") && err.contains("line 3") && err.contains("acc_z"),
            "{err}"
        );
    }

    #[test]
    fn impossible_values_are_refused_with_line_and_column() {
        let text = "acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n0,0,-1000,0,0,0\n0,1e20,-1000,0,0,0\n";
        let rec = parse_csv(text, "r.csv").unwrap();
        let err = check_range(&rec, &SensorFrameSettings::SIANA, "r.csv")
            .unwrap_err()
            .0;
        assert!(
            err.contains("line 3") && err.contains("acc_y") && err.contains("--acc-unit"),
            "{err}"
        );
        // A hard 300 g landing spike in mG is fine.
        let ok = parse_csv(
            "acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n0,0,-300000,0,0,0\n",
            "r.csv",
        )
        .unwrap();
        assert!(check_range(&ok, &SensorFrameSettings::SIANA, "r.csv").is_ok());
    }

    #[test]
    fn semicolons_and_decimal_commas_are_detected_and_a_wrong_delimiter_hinted() {
        let text = "acc_x;acc_y;acc_z;gyr_x;gyr_y;gyr_z\n1,5;2;3;4;5;6,25\n";
        let rec = parse_csv(text, "r.csv").unwrap();
        assert_eq!(rec.acc, vec![[1.5, 2.0, 3.0]]);
        assert_eq!(rec.gyr, vec![[4.0, 5.0, 6.25]]);
        let comma = CsvOptions {
            delimiter: Some(b','),
            decimal_comma: false,
            columns: ColumnMap::default(),
        };
        let err = parse_reader(text.as_bytes(), "r.csv", &comma)
            .unwrap_err()
            .0;
        assert!(err.contains("--delimiter ';'"), "{err}");
    }

    /// A file is read again for the hint at a fitting preset, its rows not
    /// kept beside the local series: the message the kept rows give.
    #[test]
    fn a_file_read_again_hints_the_preset_its_kept_rows_hint() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/pyshoe-jog.csv");
        let frame = InputFrame {
            preset_given: false,
            rate_given: false,
            acc_unit_given: false,
            gyro_unit_given: false,
            axes_given: false,
            ..InputFrame::from(SensorFrameSettings::SIANA)
        };
        let name = path.display().to_string();
        let again = load_recording(&path, &frame, &CsvOptions::default())
            .unwrap_err()
            .0;
        let rows = read_csv(&path, &CsvOptions::default()).unwrap();
        let kept = check_recording(rows, &frame, &name).unwrap_err().0;
        assert_eq!(again, kept);
        assert!(again.contains("--preset pyshoe fits these data"), "{again}");
    }

    #[test]
    fn delimiters_are_one_separator_character_or_tab() {
        assert_eq!(frame::parse_delimiter(";"), Ok(b';'));
        assert_eq!(frame::parse_delimiter("tab"), Ok(b'\t'));
        assert_eq!(frame::parse_delimiter("|"), Ok(b'|'));
        for bad in [".", "-", "e", "1", "#", "\"", ";;", ""] {
            assert!(frame::parse_delimiter(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn bom_crlf_and_comment_lines_are_read() {
        let text = "\u{feff}# exported by an app\r\nacc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\r\n1,2,3,4,5,6\r\n";
        let rec = parse_csv(text, "r.csv").unwrap();
        assert_eq!(rec.acc, vec![[1.0, 2.0, 3.0]]);
        assert_eq!(rec.first_line, 3);
    }

    #[test]
    fn rows_of_the_wrong_width_are_refused_with_their_line() {
        let h = "acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n1,2,3,4,5,6\n";
        let short = parse_csv(&format!("{h}1,2,3\n"), "r.csv").unwrap_err().0;
        assert!(
            short.contains("line 3: 3 fields but the header has 6"),
            "{short}"
        );
        let long = parse_csv(&format!("{h}1,2,3,4,5,6,7\n"), "r.csv")
            .unwrap_err()
            .0;
        assert!(long.contains("line 3: 7 fields"), "{long}");
    }

    #[test]
    fn missing_column_is_named() {
        let err = parse_csv("acc_x,acc_y,acc_z,gyr_x,gyr_y\n1,2,3,4,5\n", "r.csv")
            .unwrap_err()
            .0;
        assert!(err.contains("gyr_z"), "{err}");
    }

    #[test]
    fn axes_parse_and_mirror_needs_left_handed() {
        let map = parse_axes("y,x,-z").unwrap();
        assert_eq!(map, SensorFrameSettings::PYSHOE.axes);
        assert!(parse_axes("x,x,z").is_err());
        assert!(parse_axes("x,y").is_err());
        assert!(parse_axes("x,y,w").is_err());
        let args = FrameArgs {
            preset: Some(Preset::Pyshoe),
            rate: None,
            acc_unit: None,
            gyro_unit: None,
            axes: Some("x,y,-z".into()),
            left_handed: false,
            delimiter: None,
            decimal_comma: false,
            columns: None,
            foot: Foot::Right,
        };
        let err = args.frame().unwrap_err().0;
        assert!(err.contains("left-handed"), "{err}");
        let ok = FrameArgs {
            left_handed: true,
            ..args
        };
        assert!(ok.frame().is_ok());
    }

    #[test]
    fn time_column_is_checked_against_the_rate() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 / 200.0).collect();
        assert_eq!(check_time(&t, 200.0, "f", 2), Ok(vec![]));
        let err = check_time(&t, 400.0, "f", 2).unwrap_err().0;
        assert!(err.contains("--rate"), "{err}");
        let mut repeat = t.clone();
        repeat[50] = repeat[49];
        let err = check_time(&repeat, 200.0, "f", 2).unwrap_err().0;
        assert!(err.contains("line 52") && err.contains("repeats"), "{err}");
        let mut back = t.clone();
        back.swap(10, 11);
        let err = check_time(&back, 200.0, "f", 2).unwrap_err().0;
        assert!(
            err.contains("line 13") && err.contains("backwards"),
            "{err}"
        );
    }

    #[test]
    fn gaps_are_found_with_their_place_and_length() {
        // 100 samples at 200 Hz with samples 40..60 (0.1 s) dropped.
        let t: Vec<f64> = (0..100)
            .filter(|i| !(40..60).contains(i))
            .map(|i| i as f64 / 200.0)
            .collect();
        let gaps = check_time(&t, 200.0, "f", 2).unwrap();
        assert_eq!(gaps.len(), 1);
        let g = gaps[0];
        assert_eq!((g.index, g.missing), (40, 20));
        // The step is 21 periods; one period is the normal step: 20 × 5 ms.
        assert!(
            (g.after_s - 0.195).abs() < 1e-12 && (g.length_s - 0.1).abs() < 1e-12,
            "{g:?}"
        );
    }
}
