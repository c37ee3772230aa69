//! The recording's conventions as the flags state them: `--preset`, the
//! units, `--axes`, `--foot` and the CSV options ([`FrameArgs`], shared with
//! the Python package), and what of them was stated ([`InputFrame`]).

use siana_core::sensor::{AccUnit, AxisMap, GyroUnit, SensorFrameSettings, SignedAxis};

use super::columns::ColumnMap;
use super::reader::CsvOptions;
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

/// Which foot carries the sensor (`--foot`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Foot {
    /// The right foot (the device's place).
    #[default]
    Right,
    /// The left foot: mirrored through the sagittal plane to a right foot
    /// for the analysis, its events and angles reported as the left foot's.
    Left,
    /// Best effort: analysed both ways, the reading whose stances pronate
    /// more is kept (docs/input.md).
    Auto,
}

impl Foot {
    pub fn name(self) -> &'static str {
        match self {
            Foot::Right => "right",
            Foot::Left => "left",
            Foot::Auto => "auto",
        }
    }
}

/// The input-convention flags shared by every command that reads a recording.
#[derive(Debug, Clone, clap::Args)]
pub struct FrameArgs {
    /// Input conventions: units, axes and rate of a known source
    /// [default: siana; units written in the header's names, e.g.
    /// `acc_x [m/s^2]`, are then used for what --acc-unit/--gyro-unit do
    /// not give].
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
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
    /// mirrors the frame and needs --left-handed. `auto`: found from the
    /// data (vertical from gravity at rest, lateral from the swings'
    /// rotation, forward from the direction of travel, handedness from the
    /// gyroscope turning gravity), docs/input.md.
    #[arg(long, value_name = "X,Y,Z|auto", allow_hyphen_values = true)]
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
    /// Header names for the columns, ROLE=NAME,… (roles acc_x … gyr_z,
    /// time_s), for headers siana does not recognise by itself
    /// [default: found by name: acc_x, AccX, Acc_X, accel_x, ax, …].
    #[arg(long, value_name = "ROLE=NAME,...", value_parser = parse_columns)]
    pub columns: Option<ColumnMap>,
    /// The foot that carries the sensor. `left` mirrors the recording to a
    /// right foot for the analysis and reports its events and angles as
    /// the left foot's. `auto` (best effort): both readings, the one whose
    /// stances pronate more kept.
    #[arg(long, value_enum, default_value = "right")]
    pub foot: Foot,
}

fn parse_columns(text: &str) -> Result<ColumnMap, String> {
    ColumnMap::parse(text)
}

/// A recording's conventions as the flags give them: the settings, and
/// which of them the user stated (the rest may come from the header's unit
/// hints or be checked against the data).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputFrame {
    pub settings: SensorFrameSettings,
    /// `--preset` was given.
    pub preset_given: bool,
    /// `--rate` was given.
    pub rate_given: bool,
    /// `--acc-unit` was given.
    pub acc_unit_given: bool,
    /// `--gyro-unit` was given.
    pub gyro_unit_given: bool,
    /// `--axes` (a map) or `--left-handed` was given.
    pub axes_given: bool,
    /// `--axes auto`: the axes are found from the data.
    pub axes_auto: bool,
    pub foot: Foot,
}

impl From<SensorFrameSettings> for InputFrame {
    /// Conventions known for certain (the shared data's presets, the
    /// simulator's files): nothing is taken from the header or the data.
    fn from(settings: SensorFrameSettings) -> Self {
        InputFrame {
            settings,
            preset_given: true,
            rate_given: true,
            acc_unit_given: true,
            gyro_unit_given: true,
            axes_given: true,
            axes_auto: false,
            foot: Foot::Right,
        }
    }
}

/// `--delimiter`: one ASCII character, or `tab`.
pub(super) fn parse_delimiter(text: &str) -> Result<u8, String> {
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
    /// The preset (`siana` unless given).
    pub fn preset(&self) -> Preset {
        self.preset.unwrap_or(Preset::Siana)
    }

    /// `--axes auto`.
    pub fn axes_auto(&self) -> bool {
        self.axes
            .as_deref()
            .is_some_and(|a| a.trim().eq_ignore_ascii_case("auto"))
    }

    /// The flags as an [`InputFrame`]: the settings and what was stated.
    pub fn input_frame(&self) -> Result<InputFrame, UsageError> {
        Ok(InputFrame {
            settings: self.frame()?,
            preset_given: self.preset.is_some(),
            rate_given: self.rate.is_some(),
            acc_unit_given: self.acc_unit.is_some(),
            gyro_unit_given: self.gyro_unit.is_some(),
            axes_given: (self.axes.is_some() && !self.axes_auto()) || self.left_handed,
            axes_auto: self.axes_auto(),
            foot: self.foot,
        })
    }

    /// The preset with the explicit overrides applied, validated. With
    /// `--axes auto` the axes are the preset's until the data are read.
    pub fn frame(&self) -> Result<SensorFrameSettings, UsageError> {
        let mut f = self.preset().frame();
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
        if self.axes_auto() {
            if self.left_handed {
                return Err(UsageError(
                    "--axes auto finds the handedness from the data: drop --left-handed".into(),
                ));
            }
        } else if let Some(axes) = &self.axes {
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
            columns: self.columns.clone().unwrap_or_default(),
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

/// The `--acc-unit` value of a unit.
pub fn acc_unit_name(u: AccUnit) -> &'static str {
    match u {
        AccUnit::MilliG => "mg",
        AccUnit::G => "g",
        AccUnit::MetersPerSecond2 => "m/s2",
    }
}

/// The `--gyro-unit` value of a unit.
pub fn gyro_unit_name(u: GyroUnit) -> &'static str {
    match u {
        GyroUnit::MilliDegPerS => "mdps",
        GyroUnit::DegPerS => "dps",
        GyroUnit::RadPerS => "rad/s",
    }
}
