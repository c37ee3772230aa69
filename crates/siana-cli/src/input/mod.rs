//! Reading a recording: CSV columns, presets and unit/axis overrides.

pub mod checks;
pub mod npy;
pub mod reader;
pub mod time;

use std::path::Path;

use siana_core::sensor::{AccUnit, AxisMap, GyroUnit, ImuSeries, SensorFrameSettings, SignedAxis};

pub use checks::{check_range, MAX_ACC_M_S2, MAX_GYRO_RAD_S};

use crate::error::UsageError;

pub use reader::{parse_csv, parse_reader, read_csv, CsvOptions, RawRecording, COLUMNS};
pub use time::{check_time, Gap};

/// Named input conventions (`--preset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The SIANA device: mG, mdeg/s, 400 Hz, left-handed frame (Z negated, SPEC eq. 8).
    Siana,
    /// PyShoe VICON recordings: m/s², rad/s, 200 Hz, X fwd, Y right, Z down.
    Pyshoe,
    /// gaitmap foot frame: m/s², deg/s, 204.8 Hz, X toe, Y left, Z up.
    Gaitmap,
}

impl Preset {
    pub fn frame(self) -> SensorFrameSettings {
        match self {
            Preset::Siana => SensorFrameSettings::SIANA,
            Preset::Pyshoe => SensorFrameSettings::PYSHOE,
            Preset::Gaitmap => SensorFrameSettings::GAITMAP,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Preset::Siana => "siana",
            Preset::Pyshoe => "pyshoe",
            Preset::Gaitmap => "gaitmap",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AccUnitArg {
    #[value(name = "mg")]
    MilliG,
    #[value(name = "g")]
    G,
    #[value(name = "m/s2")]
    MetersPerSecond2,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GyroUnitArg {
    #[value(name = "mdps")]
    MilliDegPerS,
    #[value(name = "dps")]
    DegPerS,
    #[value(name = "rad/s")]
    RadPerS,
}

/// The input-convention flags shared by every command that reads a recording.
#[derive(Debug, Clone, clap::Args)]
pub struct FrameArgs {
    /// Input conventions: units, axes and rate of a known source.
    #[arg(long, value_enum, default_value = "siana")]
    pub preset: Preset,
    /// Sample rate in Hz (overrides the preset).
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    pub rate: Option<f64>,
    /// Accelerometer unit of the acc_* columns (overrides the preset).
    #[arg(long, value_enum, value_name = "UNIT")]
    pub acc_unit: Option<AccUnitArg>,
    /// Gyroscope unit of the gyr_* columns (overrides the preset).
    #[arg(long, value_enum, value_name = "UNIT")]
    pub gyro_unit: Option<GyroUnitArg>,
    /// Signed input columns giving the local X (right), Y (forward), Z (up)
    /// axes, for both sensors, e.g. `y,x,-z`. A map with determinant -1
    /// mirrors the frame and needs --left-handed.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub axes: Option<String>,
    /// The input frame is left-handed (confirms a mirroring axis map, like
    /// the device's chirality change).
    #[arg(long)]
    pub left_handed: bool,
    /// Field delimiter of the CSV: ',' ';' or 'tab' [default: detected from
    /// the header line].
    #[arg(long, value_name = "CHAR", value_parser = parse_delimiter)]
    pub delimiter: Option<u8>,
    /// Numbers use a decimal comma (1,25); needs a delimiter other than ','
    /// [default: accepted whenever the delimiter is not ','].
    #[arg(long)]
    pub decimal_comma: bool,
}

/// `--delimiter`: one ASCII character, or `tab`.
fn parse_delimiter(text: &str) -> Result<u8, String> {
    match text {
        "tab" | "\\t" | "\t" => Ok(b'\t'),
        // Not a character a number, a quote or a comment is made of.
        t if t.len() == 1
            && t.is_ascii()
            && !t
                .chars()
                .any(|c| c.is_ascii_alphanumeric() || "\"#.+-".contains(c)) =>
        {
            Ok(t.as_bytes()[0])
        }
        _ => Err(format!(
            "'{text}' is not a delimiter: give one character such as ',' or ';', or 'tab'"
        )),
    }
}

impl FrameArgs {
    /// The preset with the explicit overrides applied, validated.
    pub fn frame(&self) -> Result<SensorFrameSettings, UsageError> {
        let mut f = self.preset.frame();
        if let Some(rate) = self.rate {
            f.sample_rate_hz = rate;
        }
        if let Some(u) = self.acc_unit {
            f.acc_unit = match u {
                AccUnitArg::MilliG => AccUnit::MilliG,
                AccUnitArg::G => AccUnit::G,
                AccUnitArg::MetersPerSecond2 => AccUnit::MetersPerSecond2,
            };
        }
        if let Some(u) = self.gyro_unit {
            f.gyro_unit = match u {
                GyroUnitArg::MilliDegPerS => GyroUnit::MilliDegPerS,
                GyroUnitArg::DegPerS => GyroUnit::DegPerS,
                GyroUnitArg::RadPerS => GyroUnit::RadPerS,
            };
        }
        if let Some(axes) = &self.axes {
            f.axes = parse_axes(axes)?;
            f.left_handed = self.left_handed;
        } else if self.left_handed {
            f.left_handed = true;
        }
        f.validate().map_err(|e| UsageError(format!("{e}")))?;
        Ok(f)
    }

    /// The CSV options (`--delimiter`, `--decimal-comma`), validated.
    pub fn csv(&self) -> Result<CsvOptions, UsageError> {
        let o = CsvOptions {
            delimiter: self.delimiter,
            decimal_comma: self.decimal_comma,
        };
        o.validate()?;
        Ok(o)
    }
}

/// Parses `--axes`, e.g. `y,x,-z`.
pub fn parse_axes(text: &str) -> Result<AxisMap, UsageError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(UsageError(format!(
            "invalid value '{text}' for --axes: give three signed columns, e.g. y,x,-z"
        )));
    }
    let mut map = AxisMap::IDENTITY;
    for (slot, part) in map.0.iter_mut().zip(&parts) {
        let (negate, name) = match part.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, part.strip_prefix('+').unwrap_or(part)),
        };
        let column = match name.to_ascii_lowercase().as_str() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => {
                return Err(UsageError(format!(
                    "invalid value '{text}' for --axes: '{part}' is not one of x, y, z (optionally signed)"
                )))
            }
        };
        *slot = SignedAxis { column, negate };
    }
    map.validate().map_err(|_| {
        UsageError(format!(
            "invalid value '{text}' for --axes: each of x, y, z must appear once"
        ))
    })?;
    Ok(map)
}

/// A recording loaded for analysis: the series in the local frame (SI),
/// the gaps of its `time_s` column and the warnings to show.
#[derive(Debug, Clone)]
pub struct Recording {
    pub series: ImuSeries,
    pub gaps: Vec<Gap>,
    pub warnings: Vec<String>,
    /// File line of the first sample.
    pub first_line: u64,
}

/// Reads a recording and converts it to the local frame in SI: refuses
/// what cannot be analysed (see docs/errors.md), finds gaps, warns about
/// saturated axes.
pub fn load_recording(
    path: &Path,
    frame: &SensorFrameSettings,
    csv: &CsvOptions,
) -> Result<Recording, UsageError> {
    let rec = read_samples(path, csv)?;
    check_recording(rec, frame, &path.display().to_string())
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

/// The checks of [`load_recording`] on rows already read (a CSV, or the
/// Python package's arrays): `time_s` against the rate and its gaps, the
/// gravity unit, the range, saturation; then the local frame.
pub fn check_recording(
    rec: RawRecording,
    frame: &SensorFrameSettings,
    name: &str,
) -> Result<Recording, UsageError> {
    let name = name.to_string();
    let gaps = match &rec.time_s {
        Some(t) => check_time(t, frame.sample_rate_hz, &name, rec.first_line)?,
        None => Vec::new(),
    };
    // Gravity first: a wrong unit also trips the range check, but this
    // message names the right unit.
    checks::check_gravity(&rec, frame, &name)?;
    checks::check_range(&rec, frame, &name)?;
    let mut warnings = checks::saturation_warnings(&rec, frame, &name);
    if !gaps.is_empty() {
        warnings.push(time::describe_gaps(&gaps, &name, rec.first_line));
    }
    let series = frame
        .to_local(&rec.acc, &rec.gyr)
        .map_err(|e| UsageError(format!("{name}: {e}")))?;
    Ok(Recording {
        series,
        gaps,
        warnings,
        first_line: rec.first_line,
    })
}

/// [`load_recording`] with the default CSV options, for recordings known
/// to be whole (the shared data): the series only.
pub fn load(path: &Path, frame: &SensorFrameSettings) -> Result<ImuSeries, UsageError> {
    load_recording(path, frame, &CsvOptions::default()).map(|r| r.series)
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
        };
        let err = parse_reader(text.as_bytes(), "r.csv", &comma)
            .unwrap_err()
            .0;
        assert!(err.contains("--delimiter ';'"), "{err}");
    }

    #[test]
    fn delimiters_are_one_separator_character_or_tab() {
        assert_eq!(parse_delimiter(";"), Ok(b';'));
        assert_eq!(parse_delimiter("tab"), Ok(b'\t'));
        assert_eq!(parse_delimiter("|"), Ok(b'|'));
        for bad in [".", "-", "e", "1", "#", "\"", ";;", ""] {
            assert!(parse_delimiter(bad).is_err(), "{bad:?}");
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
            preset: Preset::Pyshoe,
            rate: None,
            acc_unit: None,
            gyro_unit: None,
            axes: Some("x,y,-z".into()),
            left_handed: false,
            delimiter: None,
            decimal_comma: false,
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
