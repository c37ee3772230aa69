//! The keyword arguments of `siana.analyze`, turned into the same settings
//! the CLI's flags give (crates/siana-cli/src/commands/analyze.rs).

use clap::ValueEnum;
use pyo3::FromPyObject;
use siana_cli::error::UsageError;
use siana_cli::input::{
    AccUnitArg, ColumnMap, CsvOptions, Foot, FrameArgs, GyroUnitArg, InputFrame, Preset,
};
use siana_core::calibration::rest::RestPeriod;
use siana_core::calibration::AccelerometerSolver;
use siana_core::metrics::StrideBoundary;
use siana_core::pipeline::{Method, PipelineSettings, SensorYaw};
use siana_core::sensor::ImuSeries;

/// `siana.analyze`'s keyword arguments, as a dict built by the Python layer
/// (python/siana/__init__.py), which holds the defaults and the docstring.
#[derive(Debug, FromPyObject)]
#[pyo3(from_item_all)]
pub struct AnalyzeOptions {
    /// `None`: the default `siana`, with the header's unit hints.
    pub preset: Option<String>,
    pub rate_hz: Option<f64>,
    pub acc_unit: Option<String>,
    pub gyro_unit: Option<String>,
    pub axes: Option<String>,
    pub left_handed: bool,
    pub method: String,
    pub mass_kg: Option<f64>,
    pub energy_constant: f64,
    /// The runner's leg length, m (`--leg-length`), or height (`--height`).
    pub leg_length_m: Option<f64>,
    pub height_m: Option<f64>,
    pub rest_s: Option<(f64, f64)>,
    pub acc_solver: String,
    pub seed: u64,
    pub beta: Option<f64>,
    pub stride_boundary: String,
    /// `auto` or an angle in degrees, as text.
    pub sensor_yaw: String,
    /// Path of a calibration file written by `siana calibrate`.
    pub calibration: Option<String>,
    /// The text of such a file (a dict from `siana.calibrate`, as JSON).
    pub calibration_json: Option<String>,
    /// `right` or `left`.
    pub foot: String,
    /// `ROLE=NAME,…`, as `--columns`.
    pub columns: Option<String>,
    /// `siana.calibrate(poses=True)`: a multi-pose recording, as
    /// `siana calibrate --poses`.
    pub poses: bool,
}

/// Parses a value of one of the CLI's `ValueEnum`s, naming the parameter.
pub(crate) fn choice<T: ValueEnum>(param: &str, text: &str) -> Result<T, UsageError> {
    T::from_str(text, true).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_string()))
            .collect();
        UsageError(format!(
            "invalid value '{text}' for {param}: expected one of {}",
            names.join(", ")
        ))
    })
}

/// A preset by name (`siana`, `pyshoe`, `gaitmap`).
pub fn preset(text: &str) -> Result<Preset, UsageError> {
    choice("preset", text)
}

impl AnalyzeOptions {
    /// The input conventions: the preset with the overrides applied.
    pub fn frame(&self) -> Result<(Preset, InputFrame), UsageError> {
        let given = self.preset.as_deref().map(preset).transpose()?;
        let preset = given.unwrap_or(Preset::Siana);
        let args = FrameArgs {
            preset: given,
            rate: self.rate_hz,
            acc_unit: self
                .acc_unit
                .as_deref()
                .map(|u| choice::<AccUnitArg>("acc_unit", u))
                .transpose()?,
            gyro_unit: self
                .gyro_unit
                .as_deref()
                .map(|u| choice::<GyroUnitArg>("gyro_unit", u))
                .transpose()?,
            axes: self.axes.clone(),
            left_handed: self.left_handed,
            delimiter: None,
            decimal_comma: false,
            columns: self.columns()?,
            foot: choice::<Foot>("foot", &self.foot)?,
        };
        Ok((preset, args.input_frame()?))
    }

    /// `columns=` as a column map.
    fn columns(&self) -> Result<Option<ColumnMap>, UsageError> {
        self.columns
            .as_deref()
            .map(|c| {
                ColumnMap::parse(c)
                    .map_err(|e| UsageError(format!("invalid value '{c}' for columns: {e}")))
            })
            .transpose()
    }

    /// How a CSV path is read (`columns=`).
    pub fn csv(&self) -> Result<CsvOptions, UsageError> {
        Ok(CsvOptions {
            columns: self.columns()?.unwrap_or_default(),
            ..CsvOptions::default()
        })
    }

    /// The algorithm variant by its CLI name (`gyro-zupt`, `seed`, `zupt`, `kalman`).
    pub fn method(&self) -> Result<Method, UsageError> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == self.method)
            .ok_or_else(|| {
                let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
                UsageError(format!(
                    "invalid value '{}' for method: expected one of {}",
                    self.method,
                    names.join(", ")
                ))
            })
    }

    /// The pipeline settings, as `siana analyze` builds them from its flags.
    pub fn pipeline(&self, method: Method) -> Result<PipelineSettings, UsageError> {
        let mut s = PipelineSettings::for_method(method);
        s.calibration.accelerometer.solver = match self.acc_solver.as_str() {
            "closed-form" => AccelerometerSolver::ClosedForm,
            "qhadam" => AccelerometerSolver::Qhadam,
            other => {
                return Err(UsageError(format!(
                    "invalid value '{other}' for acc_solver: expected one of closed-form, qhadam"
                )))
            }
        };
        s.calibration.gyroscope.seed = self.seed;
        if let Some(beta) = self.beta {
            if method != Method::Thesis {
                return Err(UsageError(format!(
                    "beta sets the seed method's Madgwick gain; method='{}' uses its own dynamic β (pass method='seed', or drop beta)",
                    method.name()
                )));
            }
            s.madgwick.beta = beta;
        }
        s.strides.boundary = match self.stride_boundary.as_str() {
            "initial-contact" => StrideBoundary::InitialContact,
            "mid-stance" => StrideBoundary::MidStance,
            other => {
                return Err(UsageError(format!(
                    "invalid value '{other}' for stride_boundary: expected one of initial-contact, mid-stance"
                )))
            }
        };
        s.sensor_yaw = SensorYaw::parse(&self.sensor_yaw).map_err(|_| {
            UsageError(format!(
                "invalid value '{}' for sensor_yaw: expected \"auto\" or an angle in degrees (e.g. 180 for a sensor mounted backward)",
                self.sensor_yaw
            ))
        })?;
        s.metrics.mass_kg = self.mass_kg;
        s.metrics.energy_constant = self.energy_constant;
        s.metrics.leg_length_m = siana_cli::body::leg_length_m(
            self.leg_length_m,
            self.height_m,
            "leg_length_m",
            "height_m",
        )?;
        Ok(s)
    }

    /// The rest period `rest_s = (start, end)`, if given, against the recording.
    pub fn rest(&self, series: &ImuSeries) -> Result<Option<RestPeriod>, UsageError> {
        self.rest_s
            .map(|(a, b)| {
                RestPeriod::from_seconds(a, b, series.sample_rate_hz, series.len())
                    .map_err(|e| UsageError(format!("rest_s ({a}, {b}): {e}")))
            })
            .transpose()
    }
}
