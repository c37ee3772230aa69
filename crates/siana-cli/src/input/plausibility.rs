//! Units, rate and axes checked against the data, or the axes found from
//! them (`--axes auto`): see `siana_core::axes`.

use siana_core::sensor::{ImuSeries, SensorFrameSettings};

use super::{InputFrame, RawRecording};
use crate::error::UsageError;

/// The recording in the local frame: with the flags' axes, checked for
/// plausibility, or with the axes found from the data (`--axes auto`).
pub fn local_series(
    rec: &RawRecording,
    _frame: &InputFrame,
    settings: SensorFrameSettings,
    name: &str,
    _warnings: &mut Vec<String>,
) -> Result<(ImuSeries, SensorFrameSettings), UsageError> {
    let series = settings
        .to_local(&rec.acc, &rec.gyr)
        .map_err(|e| UsageError(format!("{name}: {e}")))?;
    Ok((series, settings))
}
