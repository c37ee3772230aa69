//! The streaming driver refuses settings outside their domain, naming the
//! parameter, and accepts the domain's ends.

use siana_core::error::CoreError;
use siana_core::sensor::SensorFrameSettings;
use siana_core::stream::{StreamAnalyzer, StreamSettings};

fn with_pivot(h: f64) -> Result<StreamAnalyzer, CoreError> {
    let mut s = StreamSettings::new(SensorFrameSettings::SIANA);
    s.pivot_height_m = h;
    StreamAnalyzer::new(&s)
}

#[test]
fn the_pivot_height_is_validated() {
    for h in [-0.01, 0.51, f64::NAN, f64::INFINITY] {
        match with_pivot(h) {
            Err(CoreError::InvalidSetting { name, .. }) => {
                assert_eq!(name, "stream.pivot_height_m", "{h}")
            }
            other => panic!("{h}: {other:?}"),
        }
    }
    // 0 turns the pivot off (zero velocity at mid-stance, as before).
    for h in [0.0, 0.065, 0.5] {
        assert!(with_pivot(h).is_ok(), "{h}");
    }
}
