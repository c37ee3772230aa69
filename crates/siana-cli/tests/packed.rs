//! `siana_core::sensor::packed` on the real recordings (issue 21: the
//! input held once, in 4 bytes a value where exact): every column of every
//! shared recording, as read (input units) and in the local frame in SI
//! (the preset's unit factors), is stored in 4 bytes a value and reads back
//! bit for bit. Skips visibly when the shared data is absent.

use std::path::PathBuf;

use siana_cli::input::{load, read_csv, CsvOptions};
use siana_core::sensor::packed::{pack_rows, unpack_rows, PackedSeries};
use siana_core::sensor::{ImuSamples, ImuSeries, SensorFrameSettings};
use siana_lab::data::{data_dir_or_skip, pyshoe_trials};

fn bits(rows: &[[f64; 3]]) -> Vec<u64> {
    rows.iter().flatten().map(|x| x.to_bits()).collect()
}

/// Every PyShoe trial in its frame, then the gaitmap walk's `feet`.
fn shared_recordings(dir: &std::path::Path, feet: &[&str]) -> Vec<(PathBuf, SensorFrameSettings)> {
    let mut files: Vec<(PathBuf, SensorFrameSettings)> = pyshoe_trials(dir)
        .into_iter()
        .map(|p| (p, SensorFrameSettings::PYSHOE))
        .collect();
    for foot in feet {
        files.push((
            dir.join("gaitmap-walk").join(foot),
            SensorFrameSettings::GAITMAP,
        ));
    }
    files
}

/// A recording in the local frame, SI, and its packed store.
fn load_packed(path: &std::path::Path, frame: &SensorFrameSettings) -> (ImuSeries, PackedSeries) {
    let series = load(path, frame).unwrap();
    let packed = PackedSeries::pack(
        series.clone(),
        frame.acc_unit.to_m_s2(),
        frame.gyro_unit.to_rad_s(),
    );
    (series, packed)
}

#[test]
fn every_shared_recording_packs_into_four_bytes_a_value_and_reads_back_bit_for_bit() {
    let Some(dir) = data_dir_or_skip("packed storage of the shared recordings") else {
        return;
    };
    let files = shared_recordings(&dir, &["left_foot.csv", "right_foot.csv"]);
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
        let (series, packed) = load_packed(path, frame);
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

/// The events stage on a packed raw series: the cycle detector reading the
/// calibrated series on the fly ([`CalibratedSamples`], as the pipeline's
/// Kalman path does) finds the same events, sample for sample, over the
/// packed store as over the `f64` one, on every shared recording (the
/// stance detector over the inertial view, too). Skips visibly when the
/// shared data is absent.
#[test]
fn the_events_and_stances_of_a_packed_raw_series_are_those_of_the_f64_one() {
    use siana_core::calibration::{CalibratedSamples, CalibrationSettings};
    use siana_core::events::cycle::{detect_cycle_events, CycleEventSettings};
    use siana_core::pipeline::calibrate_series;
    use siana_core::sensor_yaw::ZTurn;
    use siana_core::stance::{detect_stances_of, StanceSettings};
    use siana_core::strides::inertial::{InertialMap, InertialSamples};
    let Some(dir) = data_dir_or_skip("events on packed storage of the shared recordings") else {
        return;
    };
    let files = shared_recordings(&dir, &["right_foot.csv"]);
    let mut events = 0;
    for (path, frame) in &files {
        let name = path.display();
        let (series, packed) = load_packed(path, frame);
        assert_eq!(packed.bytes_per_sample(), 24, "{name}");
        let cal = calibrate_series(&series, &CalibrationSettings::default(), None)
            .unwrap()
            .calibration;
        let settings = CycleEventSettings::default();
        let view = |turn| CalibratedSamples {
            raw: &series,
            calibration: &cal,
            turn,
        };
        let packed_view = |turn| CalibratedSamples {
            raw: &packed,
            calibration: &cal,
            turn,
        };
        for deg in [0.0, 180.0] {
            let want = detect_cycle_events(&view(ZTurn::by_deg(deg)), &settings);
            let got = detect_cycle_events(&packed_view(ZTurn::by_deg(deg)), &settings);
            match (&want, &got) {
                (Ok(w), Ok(g)) => {
                    assert_eq!(g, w, "{name} {deg}");
                    events += w.right_initial_contact.len();
                }
                (Err(w), Err(g)) => assert_eq!(format!("{g}"), format!("{w}"), "{name} {deg}"),
                _ => panic!("{name} {deg}: {want:?} against {got:?}"),
            }
        }
        let map = InertialMap::new(&cal);
        let stances = |acc: &dyn Fn(usize) -> siana_core::math::Vec3,
                       gyr: &dyn Fn(usize) -> siana_core::math::Vec3| {
            detect_stances_of(
                series.len(),
                series.sample_rate_hz,
                acc,
                gyr,
                &StanceSettings::default(),
            )
            .map(|d| d.stances)
        };
        let (a, b) = (
            InertialSamples::new(&series, &map, &[]),
            InertialSamples::new(&packed, &map, &[]),
        );
        let want = stances(&|k| a.acc_at(k), &|k| a.gyr_at(k)).unwrap();
        let got = stances(&|k| b.acc_at(k), &|k| b.gyr_at(k)).unwrap();
        assert_eq!(got, want, "{name}");
    }
    assert!(events > 0, "no events found on the shared recordings");
    eprintln!(
        "{} recordings, {events} initial contacts: the same events and stances over the packed store",
        files.len()
    );
}
