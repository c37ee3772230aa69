//! `siana_core::sensor::packed` on the real recordings (issue 21: the
//! input held once, in 4 bytes a value where exact): every column of every
//! shared recording, as read (input units) and in the local frame in SI
//! (the preset's unit factors), is stored in 4 bytes a value and reads back
//! bit for bit. Skips visibly when the shared data is absent.

use std::path::PathBuf;

use siana_cli::input::{load, read_csv, CsvOptions};
use siana_core::sensor::packed::{pack_rows, unpack_rows, PackedSeries};
use siana_core::sensor::{ImuSamples, SensorFrameSettings};
use siana_lab::data::{data_dir_or_skip, pyshoe_trials};

fn bits(rows: &[[f64; 3]]) -> Vec<u64> {
    rows.iter().flatten().map(|x| x.to_bits()).collect()
}

#[test]
fn every_shared_recording_packs_into_four_bytes_a_value_and_reads_back_bit_for_bit() {
    let Some(dir) = data_dir_or_skip("packed storage of the shared recordings") else {
        return;
    };
    let mut files: Vec<(PathBuf, SensorFrameSettings)> = pyshoe_trials(&dir)
        .into_iter()
        .map(|p| (p, SensorFrameSettings::PYSHOE))
        .collect();
    for foot in ["left_foot.csv", "right_foot.csv"] {
        files.push((
            dir.join("gaitmap-walk").join(foot),
            SensorFrameSettings::GAITMAP,
        ));
    }
    assert!(
        files.len() >= 32,
        "expected the shared recordings, found {}",
        files.len()
    );
    let mut samples = 0;
    for (path, frame) in &files {
        let name = path.display();
        // As read, in the input's units.
        let raw = read_csv(path, &CsvOptions::default()).unwrap();
        for rows in [&raw.acc, &raw.gyr] {
            let packed = pack_rows(rows, 1.0);
            for (c, p) in packed.iter().enumerate() {
                assert!(p.is_packed(), "{name}: raw column {c} kept in f64");
            }
            assert_eq!(bits(&unpack_rows(&packed)), bits(rows), "{name}");
        }
        // In the local frame, SI: the decimals times the unit factors.
        let series = load(path, frame).unwrap();
        let packed = PackedSeries::pack(
            series.clone(),
            frame.acc_unit.to_m_s2(),
            frame.gyro_unit.to_rad_s(),
        );
        assert_eq!(packed.bytes_per_sample(), 24, "{name}");
        assert_eq!(packed.len(), series.len());
        assert!(packed.to_series() == series, "{name}: not the same samples");
        // `==` equates 0.0 and -0.0: the bits too.
        for k in 0..series.len() {
            let same = |a: siana_core::math::Vec3, b: siana_core::math::Vec3| {
                a.0.map(f64::to_bits) == b.0.map(f64::to_bits)
            };
            assert!(
                same(packed.acc_at(k), series.acc_m_s2[k]),
                "{name}: sample {k}"
            );
            assert!(
                same(packed.gyr_at(k), series.gyr_rad_s[k]),
                "{name}: sample {k}"
            );
        }
        samples += series.len();
    }
    eprintln!(
        "{} recordings, {samples} samples: every column packed, bit for bit",
        files.len()
    );
}
