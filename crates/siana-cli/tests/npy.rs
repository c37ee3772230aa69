//! NumPy `.npy` input gives the same analysis as the CSV of the same
//! numbers: the bundled PyShoe jog as float64 with `time_s` (C and Fortran
//! order, both byte orders) and a simulated device recording as int32,
//! through `siana analyze` and `siana analyze --stream`.

use std::path::{Path, PathBuf};
use std::process::Command;

use npyz::WriterBuilder;
use siana_cli::input::{read_csv, CsvOptions, RawRecording};

fn dir(case: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("npy")
        .join(case);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/pyshoe-jog.csv")
}

/// The recording's columns as numpy would lay them out: `time_s` first
/// when `with_time`, rows of 6 or 7 values.
fn rows(rec: &RawRecording, with_time: bool) -> Vec<Vec<f64>> {
    (0..rec.acc.len())
        .map(|k| {
            let mut row = Vec::with_capacity(7);
            if with_time {
                row.push(rec.time_s.as_ref().unwrap()[k]);
            }
            row.extend(rec.acc[k]);
            row.extend(rec.gyr[k]);
            row
        })
        .collect()
}

/// Writes `rows` with npyz's writer (an independent encoder of the format).
fn write_npy<T: npyz::Serialize + npyz::AutoSerialize>(
    path: &Path,
    rows: &[Vec<f64>],
    fortran: bool,
    big_endian: bool,
    convert: impl Fn(f64) -> T,
) {
    let cols = rows[0].len();
    let flat: Vec<T> = if fortran {
        (0..cols)
            .flat_map(|c| rows.iter().map(move |r| r[c]))
            .map(&convert)
            .collect()
    } else {
        rows.iter().flatten().copied().map(&convert).collect()
    };
    let mut dtype = T::default_dtype();
    if big_endian {
        let npyz::DType::Plain(t) = dtype else {
            unreachable!()
        };
        let text = t.to_string().replacen('<', ">", 1);
        dtype = npyz::DType::Plain(text.parse().unwrap());
    }
    let mut out = Vec::new();
    let mut writer = npyz::WriteOptions::<T>::new()
        .dtype(dtype)
        .shape(&[rows.len() as u64, cols as u64])
        .order(if fortran {
            npyz::Order::Fortran
        } else {
            npyz::Order::C
        })
        .writer(&mut out)
        .begin_nd()
        .unwrap();
    writer.extend(flat).unwrap();
    writer.finish().unwrap();
    std::fs::write(path, out).unwrap();
}

/// `siana ARGS` in `d`; returns stdout, asserting success.
fn siana(d: &Path, args: &[&str]) -> Vec<u8> {
    let o = Command::new(env!("CARGO_BIN_EXE_siana"))
        .args(args)
        .current_dir(d)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "siana {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o.stdout
}

/// The analysis JSON of `input` with its path removed (the only field
/// that names the file).
fn analysis(d: &Path, input: &str, preset: &str) -> serde_json::Value {
    siana(
        d,
        &[
            "analyze", "-q", input, "--preset", preset, "--json", "out.json",
        ],
    );
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("out.json")).unwrap()).unwrap();
    v["input"]["path"] = serde_json::Value::Null;
    v
}

#[test]
fn float64_npy_in_any_order_gives_the_csv_analysis() {
    let d = dir("float64");
    std::fs::copy(example(), d.join("rec.csv")).unwrap();
    let rec = read_csv(&d.join("rec.csv"), &CsvOptions::default()).unwrap();
    let want = analysis(&d, "rec.csv", "pyshoe");
    assert!(want["summary"]["stride_count"].as_u64().unwrap() > 5);
    let table = rows(&rec, true);
    for (name, fortran, big) in [("c.npy", false, false), ("f.npy", true, true)] {
        write_npy(&d.join(name), &table, fortran, big, |x| x);
        assert_eq!(analysis(&d, name, "pyshoe"), want, "{name}");
    }
    // The stream reads the same samples.
    let csv_lines = siana(
        &d,
        &["analyze", "--stream", "rec.csv", "--preset", "pyshoe"],
    );
    let npy_lines = siana(&d, &["analyze", "--stream", "c.npy", "--preset", "pyshoe"]);
    assert!(csv_lines.len() > 100);
    assert_eq!(npy_lines, csv_lines);
}

#[test]
fn int32_device_counts_give_the_csv_analysis() {
    let d = dir("int32");
    siana(
        &d,
        &["simulate", "--strides", "8", "--seed", "3", "--out", "sim"],
    );
    let rec = read_csv(&d.join("sim.csv"), &CsvOptions::default()).unwrap();
    let table = rows(&rec, false);
    // The device writes whole mG and mdeg/s: the int32 copy is exact.
    assert!(table.iter().flatten().all(|x| x.fract() == 0.0));
    write_npy(&d.join("sim.npy"), &table, false, false, |x| x as i32);
    // Without time_s the rate comes from the preset, as for a CSV without it.
    let no_time: String = std::fs::read_to_string(d.join("sim.csv"))
        .unwrap()
        .lines()
        .map(|l| l.split_once(',').unwrap().1.to_string() + "\n")
        .collect();
    std::fs::write(d.join("sim6.csv"), no_time).unwrap();
    let want = analysis(&d, "sim6.csv", "siana");
    assert!(want["summary"]["stride_count"].as_u64().unwrap() >= 6);
    assert_eq!(analysis(&d, "sim.npy", "siana"), want);
}
