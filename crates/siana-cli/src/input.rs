//! Reading a recording: CSV columns, presets and unit/axis overrides.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use siana_core::sensor::{AccUnit, AxisMap, GyroUnit, ImuSeries, SensorFrameSettings, SignedAxis};

use crate::error::UsageError;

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

/// A recording as read: raw rows in input units and axes.
#[derive(Debug, Clone, Default)]
pub struct RawRecording {
    pub acc: Vec<[f64; 3]>,
    pub gyr: Vec<[f64; 3]>,
    pub time_s: Option<Vec<f64>>,
}

const COLUMNS: [&str; 6] = ["acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z"];

/// Reads the CSV at `path`. Errors name the file, line and column.
pub fn read_csv(path: &Path) -> Result<RawRecording, UsageError> {
    let mut text = String::new();
    File::open(path)
        .and_then(|mut f| f.read_to_string(&mut text))
        .map_err(|e| UsageError(format!("{}: cannot read: {e}", path.display())))?;
    parse_csv(&text, &path.display().to_string())
}

/// Parses CSV text; `name` is used in error messages.
pub fn parse_csv(text: &str, name: &str) -> Result<RawRecording, UsageError> {
    parse_csv_with(text, name, true)
}

/// [`parse_csv`], with or without the plain-file fast path
/// ([`fast_csv`](crate::fast_csv): same numbers, the csv crate's errors).
fn parse_csv_with(text: &str, name: &str, fast: bool) -> Result<RawRecording, UsageError> {
    let mut reader = csv::ReaderBuilder::new()
        // Fields are trimmed below, in place: csv's Trim::All copies every
        // record (a quarter of `siana analyze`'s time).
        .trim(csv::Trim::Headers)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let headers = reader
        .headers()
        .map_err(|e| UsageError(format!("{name}: line 1: cannot read the header: {e}")))?
        .clone();
    let find = |col: &str| headers.iter().position(|h| h.eq_ignore_ascii_case(col));
    let mut idx = [0usize; 6];
    for (slot, col) in idx.iter_mut().zip(COLUMNS) {
        *slot = find(col).ok_or_else(|| {
            let hint = if headers.len() == 1 && headers.get(0).is_some_and(|h| h.contains(';') || h.contains('\t')) {
                " — the file seems to use ';' or tabs; siana reads comma-separated values"
            } else {
                ""
            };
            UsageError(format!(
                "{name}: line 1: the header has no column '{col}' (it needs acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z; time_s is optional){hint}"
            ))
        })?;
    }
    let time_idx = find("time_s");
    let body = text.get(reader.position().byte() as usize..).unwrap_or("");
    if let Some(rows) = fast
        .then(|| {
            let t = time_idx.unwrap_or(idx[0]);
            let cols = [idx[0], idx[1], idx[2], idx[3], idx[4], idx[5], t];
            crate::fast_csv::records(body, headers.len(), cols)
        })
        .flatten()
        .filter(|rows| !rows.is_empty())
    {
        return Ok(RawRecording {
            acc: rows.iter().map(|r| [r[0], r[1], r[2]]).collect(),
            gyr: rows.iter().map(|r| [r[3], r[4], r[5]]).collect(),
            time_s: time_idx.map(|_| rows.iter().map(|r| r[6]).collect()),
        });
    }
    let mut rec = RawRecording {
        time_s: time_idx.map(|_| Vec::new()),
        ..RawRecording::default()
    };
    // One record reused for every row: no allocation per sample.
    let mut record = csv::ByteRecord::new();
    loop {
        let more = reader.read_byte_record(&mut record).map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            UsageError(format!("{name}: line {line}: {e}"))
        })?;
        if !more {
            break;
        }
        let line = record.position().map(|p| p.line()).unwrap_or(0);
        let field = |i: usize, col: &str| -> Result<f64, UsageError> {
            let bytes = record.get(i).unwrap_or(b"").trim_ascii();
            let raw = || String::from_utf8_lossy(bytes);
            let v: f64 = std::str::from_utf8(bytes)
                .ok()
                .and_then(|t| t.parse().ok())
                .ok_or_else(|| {
                    UsageError(format!(
                        "{name}: line {line}, column '{col}': '{}' is not a number",
                        raw()
                    ))
                })?;
            if !v.is_finite() {
                let raw = raw();
                return Err(UsageError(format!(
                    "{name}: line {line}, column '{col}': '{raw}' is not finite"
                )));
            }
            Ok(v)
        };
        let mut v = [0.0; 6];
        for k in 0..6 {
            v[k] = field(idx[k], COLUMNS[k])?;
        }
        rec.acc.push([v[0], v[1], v[2]]);
        rec.gyr.push([v[3], v[4], v[5]]);
        if let (Some(ti), Some(times)) = (time_idx, rec.time_s.as_mut()) {
            times.push(field(ti, "time_s")?);
        }
    }
    if rec.acc.is_empty() {
        return Err(UsageError(format!(
            "{name}: the file has a header but no samples"
        )));
    }
    Ok(rec)
}

/// Checks a `time_s` column against the sample rate: strictly increasing,
/// mean period within 1 % of 1/rate, no gap longer than 1.5 periods (the
/// pipeline assumes uniform sampling).
pub fn check_time(times: &[f64], rate_hz: f64, name: &str) -> Result<(), UsageError> {
    if times.len() < 2 {
        return Ok(());
    }
    let period = 1.0 / rate_hz;
    for (k, w) in times.windows(2).enumerate() {
        let dt = w[1] - w[0];
        if dt.is_nan() || dt <= 0.0 || dt > 1.5 * period {
            // +2: the header is line 1 and k is the earlier of the two rows.
            return Err(UsageError(format!(
                "{name}: line {}, column 'time_s': step of {dt:.6} s after {:.6} s; at {rate_hz} Hz each step should be {period:.6} s \
                 (samples missing, out of order, or a wrong --rate)",
                k + 3,
                w[0]
            )));
        }
    }
    let mean = (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64;
    if (mean - period).abs() > 0.01 * period {
        return Err(UsageError(format!(
            "{name}: column 'time_s' says {:.4} Hz but the rate is {rate_hz} Hz; pass --rate {:.4} if the timestamps are right",
            1.0 / mean,
            1.0 / mean
        )));
    }
    Ok(())
}

/// Largest accelerometer reading accepted, m/s² (1000 g): sports IMUs
/// saturate at 16–400 g; larger values are wrong units or corrupt data.
pub const MAX_ACC_M_S2: f64 = 1000.0 * siana_core::sensor::STANDARD_GRAVITY_M_S2;
/// Largest angular rate accepted, rad/s (≈ 57 000 deg/s; gyros saturate at
/// 2000–4000 deg/s).
pub const MAX_GYRO_RAD_S: f64 = 1000.0;

/// Refuses physically impossible readings, naming line and column, with a
/// hint at the unit flags (the usual cause).
pub fn check_range(
    rec: &RawRecording,
    frame: &SensorFrameSettings,
    name: &str,
) -> Result<(), UsageError> {
    let ka = frame.acc_unit.to_m_s2();
    let kg = frame.gyro_unit.to_rad_s();
    let rows = rec.acc.iter().zip(&rec.gyr).enumerate();
    for (i, (a, g)) in rows {
        for (k, col) in COLUMNS.iter().enumerate() {
            let (raw, si, limit, hint) = if k < 3 {
                (a[k], a[k] * ka, MAX_ACC_M_S2, "--acc-unit")
            } else {
                (g[k - 3], g[k - 3] * kg, MAX_GYRO_RAD_S, "--gyro-unit")
            };
            if si.abs() > limit {
                return Err(UsageError(format!(
                    "{name}: line {}, column '{col}': {raw} is beyond any IMU's range ({} in SI; the limit is {limit:.0}); check {hint} or the data",
                    i + 2,
                    si
                )));
            }
        }
    }
    Ok(())
}

/// Reads a recording and converts it to the local frame in SI.
pub fn load(path: &Path, frame: &SensorFrameSettings) -> Result<ImuSeries, UsageError> {
    let rec = read_csv(path)?;
    let name = path.display().to_string();
    if let Some(t) = &rec.time_s {
        check_time(t, frame.sample_rate_hz, &name)?;
    }
    check_range(&rec, frame, &name)?;
    frame
        .to_local(&rec.acc, &rec.gyr)
        .map_err(|e| UsageError(format!("{name}: {e}")))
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
    fn the_fast_path_reads_what_the_csv_crate_reads() {
        let example = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/pyshoe-jog.csv");
        let text = std::fs::read_to_string(example).unwrap();
        let crlf = "# device 7\r\ntime_s, acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\r\n\r\n0.0025, -7.5,1e2,3,4,5,6\r\n# pause\r\n0.005,1,2,3,4,5,+6\r\n";
        for t in [text.as_str(), crlf] {
            let (fast, slow) = (parse_csv_with(t, "f", true), parse_csv_with(t, "s", false));
            let (fast, slow) = (fast.unwrap(), slow.unwrap());
            // Bits, not tolerance: the fast path must change nothing.
            let bits = |r: &RawRecording| {
                let mut v: Vec<u64> = r
                    .acc
                    .iter()
                    .chain(&r.gyr)
                    .flatten()
                    .map(|x| x.to_bits())
                    .collect();
                v.extend(r.time_s.iter().flatten().map(|x| x.to_bits()));
                v
            };
            assert_eq!(bits(&fast), bits(&slow));
            assert!(!fast.acc.is_empty() && fast.time_s.is_some());
        }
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
    fn semicolon_files_get_a_hint() {
        let err = parse_csv(
            "acc_x;acc_y;acc_z;gyr_x;gyr_y;gyr_z\n1;2;3;4;5;6\n",
            "r.csv",
        )
        .unwrap_err()
        .0;
        assert!(err.contains("';'"), "{err}");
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
        assert!(check_time(&t, 200.0, "f").is_ok());
        let err = check_time(&t, 400.0, "f").unwrap_err().0;
        assert!(err.contains("--rate"), "{err}");
        let mut gap = t.clone();
        gap[50] = gap[49];
        assert!(check_time(&gap, 200.0, "f")
            .unwrap_err()
            .0
            .contains("line 52"));
    }
}
