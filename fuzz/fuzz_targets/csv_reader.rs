//! The CSV and NumPy `.npy` readers and the input checks on arbitrary
//! bytes: any outcome but a panic is fine (bad input must come back as a
//! UsageError).
#![no_main]

use libfuzzer_sys::fuzz_target;
use siana_cli::input::{self, CsvOptions};
use siana_core::sensor::SensorFrameSettings;

fuzz_target!(|data: &[u8]| {
    // The first byte picks the options, the rest is the file.
    let Some((&sel, text)) = data.split_first() else {
        return;
    };
    let options = CsvOptions {
        delimiter: [None, Some(b','), Some(b';'), Some(b'\t')][(sel & 3) as usize],
        decimal_comma: sel & 4 != 0 && sel & 3 != 1,
        ..CsvOptions::default()
    };
    // Bit 3: the bytes are a `.npy` file instead.
    let parsed = if sel & 8 != 0 {
        input::npy::parse_npy(text, "fuzz.npy")
    } else {
        input::parse_reader(text, "fuzz.csv", &options)
    };
    let Ok(rec) = parsed else {
        return;
    };
    let frame = SensorFrameSettings::SIANA;
    if let Some(t) = &rec.time_s {
        let _ = input::check_time(t, frame.sample_rate_hz, "fuzz.csv", rec.first_line);
    }
    let _ = input::checks::check_range(&rec, &frame, "fuzz.csv");
    let _ = input::checks::check_gravity(&rec, &frame, "fuzz.csv");
    let _ = input::checks::saturation_warnings(&rec, &frame, "fuzz.csv");
    let _ = frame.to_local(&rec.acc, &rec.gyr);
});
