//! The catalogue of bad inputs (issue 6, docs/errors.md): each class runs
//! the binary on a file made from a simulated recording and checks the
//! exit code and the message. docs/errors.md is generated from these very
//! runs and must equal them; regenerate it deliberately with
//! `SIANA_BLESS=1 cargo nextest run -p siana-cli --test errors`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Scratch root; every case gets its own directory with the file `rec.csv`
/// and runs there, so messages name `rec.csv` whatever the machine.
fn scratch() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("errors")
}

/// The base recording: the simulator's 8-stride run in the device format
/// (400 Hz, time_s, mG, mdeg/s), made once per test process.
fn base() -> &'static str {
    static BASE: OnceLock<String> = OnceLock::new();
    BASE.get_or_init(|| {
        let dir = scratch().join(format!("base-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_siana"))
            .args(["simulate", "--strides", "8", "--seed", "3", "--out"])
            .arg(dir.join("run"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(dir.join("run.csv")).unwrap()
    })
}

/// The base's lines (header first), for editing.
fn lines() -> Vec<String> {
    base().lines().map(str::to_string).collect()
}

fn join(lines: &[String]) -> String {
    let mut s = lines.join("\n");
    s.push('\n');
    s
}

/// Replaces field `col` (0-based, header order) of file line `line` (1-based).
fn set_field(lines: &mut [String], line: usize, col: usize, value: &str) {
    let mut f: Vec<&str> = lines[line - 1].split(',').collect();
    f[col] = value;
    lines[line - 1] = f.join(",");
}

struct Run {
    code: i32,
    stderr: String,
    dir: PathBuf,
}

/// Writes `contents` (if any) to DIR/rec.csv and runs `siana ARGS` in DIR.
fn run(case: &str, contents: Option<&[u8]>, args: &[&str]) -> Run {
    let dir = scratch().join(case);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    if let Some(c) = contents {
        std::fs::write(dir.join("rec.csv"), c).unwrap();
    }
    // The one case that needs a file beside the recording: a rest's
    // calibration of it, made by `siana calibrate` itself.
    if args.contains(&REST_FILE) {
        let made = Command::new(env!("CARGO_BIN_EXE_siana"))
            .args(["calibrate", "rec.csv", "--out", REST_FILE])
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(
            made.status.success(),
            "{}",
            String::from_utf8_lossy(&made.stderr)
        );
    }
    let o = Command::new(env!("CARGO_BIN_EXE_siana"))
        .args(args)
        .current_dir(&dir)
        .output()
        .unwrap();
    Run {
        code: o.status.code().unwrap_or(-1),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
        dir,
    }
}

/// One catalogue entry: a class, how its file is made, the command, and
/// what the binary must answer.
struct Case {
    class: &'static str,
    made: &'static str,
    contents: Option<Vec<u8>>,
    args: Vec<&'static str>,
    code: i32,
    /// Substrings the message must contain.
    expect: Vec<&'static str>,
}

const ANALYZE: [&str; 4] = ["analyze", "-q", "rec.csv", "--json=out.json"];
/// A rest's calibration of the base recording (made by [`run`]).
const REST_FILE: &str = "rest.cal.json";

fn analyze_with(extra: &[&'static str]) -> Vec<&'static str> {
    let mut a = ANALYZE.to_vec();
    a.extend_from_slice(extra);
    a
}

/// Deterministic noise in [-1, 1): Knuth's 64-bit LCG, not the workspace's
/// seeded generator (`rand_xoshiro`, as in the other tests), because
/// docs/errors.md quotes the numbers this very sequence gives ("no rest
/// found": the quietest window's 1.355 rad/s and 2.820 m/s²).
fn noise(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

fn cases() -> Vec<Case> {
    let header = lines()[0].clone();
    assert_eq!(header, "time_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z");
    let edit = |f: &dyn Fn(&mut Vec<String>)| {
        let mut l = lines();
        f(&mut l);
        Some(join(&l).into_bytes())
    };
    let mut v = vec![
        Case {
            class: "missing file",
            made: "no rec.csv",
            contents: None,
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["rec.csv: cannot read", "check the path"],
        },
        Case {
            class: "empty file",
            made: "a file of 0 bytes",
            contents: Some(Vec::new()),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["rec.csv: the file is empty"],
        },
        Case {
            class: "header only",
            made: "the header line alone",
            contents: Some(format!("{header}\n").into_bytes()),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["rec.csv: the file has a header but no samples"],
        },
        Case {
            class: "missing required column",
            made: "header `gyr_z` renamed `rate_z`",
            contents: edit(&|l| l[0] = l[0].replace("gyr_z", "rate_z")),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec![
                "line 1: the header has no column for gyr_z (found 'time_s', 'acc_x', 'acc_y', 'acc_z', 'gyr_x', 'gyr_y', 'rate_z')",
                "--columns gyr_z=NAME",
            ],
        },
        Case {
            class: "two columns for one role",
            made: "headers `acc_x`, `acc_y` renamed `ax`, `AccX`",
            contents: edit(&|l| l[0] = l[0].replace("acc_x", "ax").replace("acc_y", "AccX")),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["two columns could be acc_x: 'ax' (field 2) and 'AccX' (field 3); say which with --columns acc_x=NAME"],
        },
        Case {
            class: "wrong gyroscope unit",
            made: "gyr_* converted to rad/s, analysed as mdeg/s (the device default)",
            contents: edit(&|l| {
                for line in l.iter_mut().skip(1) {
                    let mut f: Vec<String> = line.split(',').map(str::to_string).collect();
                    for x in &mut f[4..7] {
                        *x = format!("{:.6}", x.parse::<f64>().unwrap() * std::f64::consts::PI / 180_000.0);
                    }
                    *line = f.join(",");
                }
            }),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["but the accelerometer shows movement", "use --gyro-unit rad/s"],
        },
        Case {
            class: "rate that does not fit the swings",
            made: "every other sample of the 400 Hz base (200 Hz), without time_s, at the preset's 400 Hz",
            contents: edit(&|l| {
                let kept: Vec<String> = l
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i == 0 || i % 2 == 1)
                    .map(|(_, line)| line.split_once(',').map_or(line.clone(), |(_, rest)| rest.to_string()))
                    .collect();
                *l = kept;
            }),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["at 400 Hz (the preset's rate) the foot's swings do not end at rest", "about 200 Hz"],
        },
        Case {
            class: "axes that mirror the frame",
            made: "the device's left-handed base read with --preset pyshoe's axes (units and rate given)",
            contents: edit(&|_| {}),
            args: analyze_with(&["--preset", "pyshoe", "--acc-unit", "mg", "--gyro-unit", "mdps", "--rate", "400"]),
            code: 2,
            expect: vec!["the axes mirror the sensor's frame", "use --axes auto"],
        },
        Case {
            class: "--axes auto without swings",
            made: "the base's first 2 s (standing still)",
            contents: edit(&|l| l.truncate(801)),
            args: analyze_with(&["--axes", "auto"]),
            code: 2,
            expect: vec!["--axes auto needs swings"],
        },
        Case {
            class: "duplicated column",
            made: "header `acc_y` renamed `acc_x`",
            contents: edit(&|l| l[0] = l[0].replace("acc_y", "acc_x")),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["line 1: the header names column 'acc_x' twice (fields 2 and 3)"],
        },
        Case {
            class: "non-numeric value",
            made: "line 5, acc_y = `abc`",
            contents: edit(&|l| set_field(l, 5, 2, "abc")),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["rec.csv: line 5, column 'acc_y': 'abc' is not a number"],
        },
        Case {
            class: "empty value",
            made: "line 6, gyr_x empty",
            contents: edit(&|l| set_field(l, 6, 4, "")),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["line 6, column 'gyr_x': the field is empty"],
        },
        Case {
            class: "NaN",
            made: "line 7, acc_z = `NaN`",
            contents: edit(&|l| set_field(l, 7, 3, "NaN")),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["line 7, column 'acc_z': 'NaN' is not finite"],
        },
        Case {
            class: "infinity",
            made: "line 8, gyr_z = `-inf`",
            contents: edit(&|l| set_field(l, 8, 6, "-inf")),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["line 8, column 'gyr_z': '-inf' is not finite"],
        },
        Case {
            class: "short row",
            made: "line 9 cut after its 5th field",
            contents: edit(&|l| {
                let f: Vec<&str> = l[8].split(',').take(5).collect();
                l[8] = f.join(",");
            }),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["rec.csv: line 9: 5 fields but the header has 7 (a truncated line?)"],
        },
        Case {
            class: "long row",
            made: "line 10 with its next line appended",
            contents: edit(&|l| l[9] = format!("{},{}", l[9], l[10])),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec![
                "rec.csv: line 10: 14 fields but the header has 7 (two lines run together?)",
            ],
        },
        Case {
            class: "time_s going backwards",
            made: "lines 11 and 12 swapped",
            contents: edit(&|l| l.swap(10, 11)),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["rec.csv: line 12, column 'time_s': time goes backwards"],
        },
        Case {
            class: "time_s repeated",
            made: "line 13 repeated",
            contents: edit(&|l| {
                let d = l[12].clone();
                l.insert(13, d);
            }),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec![
                "rec.csv: line 14, column 'time_s'",
                "repeats the previous line's time",
            ],
        },
        Case {
            class: "time_s disagreeing with --rate",
            made: "the 400 Hz base with `--rate 200`",
            contents: Some(base().as_bytes().to_vec()),
            args: analyze_with(&["--rate", "200"]),
            code: 2,
            expect: vec![
                "column 'time_s' says 400.0000 Hz but the rate is 200 Hz; pass --rate 400.0000",
            ],
        },
        Case {
            class: "wrong accelerometer unit",
            made: "acc_* converted to m/s², analysed as mG (the device default)",
            contents: edit(&|l| {
                for line in l.iter_mut().skip(1) {
                    let mut f: Vec<String> = line.split(',').map(str::to_string).collect();
                    for x in &mut f[1..4] {
                        *x = format!("{:.5}", x.parse::<f64>().unwrap() * 9.80665e-3);
                    }
                    *line = f.join(",");
                }
            }),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["that looks like m/s²: use --acc-unit m/s2"],
        },
        Case {
            class: "wrong accelerometer unit (g)",
            made: "the mG base with `--acc-unit g`",
            contents: Some(base().as_bytes().to_vec()),
            args: analyze_with(&["--acc-unit", "g"]),
            code: 2,
            expect: vec!["that looks like mG: use --acc-unit mg"],
        },
        Case {
            class: "no rest found",
            made: "4 s of random motion (seeded): never still",
            contents: Some({
                let mut s = String::from("acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n");
                let mut st = 7u64;
                for _ in 0..1600 {
                    let mut r = || noise(&mut st);
                    s.push_str(&format!(
                        "{:.0},{:.0},{:.0},{:.0},{:.0},{:.0}\n",
                        300.0 * r(),
                        300.0 * r(),
                        -1000.0 + 300.0 * r(),
                        90_000.0 * r(),
                        90_000.0 * r(),
                        90_000.0 * r()
                    ));
                }
                s.into_bytes()
            }),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec![
                "no rest found",
                "--rest START_S:END_S",
                "--calibration FILE",
            ],
        },
        Case {
            class: "too few poses for a multi-pose calibration",
            made: "the base recording (a rest at each end): `calibrate --poses`",
            contents: Some(base().as_bytes().to_vec()),
            args: vec!["calibrate", "rec.csv", "--poses", "--out", "cal.json"],
            code: 2,
            expect: vec![
                "found 2 static poses in 1 distinct orientations",
                "at least 9 distinct orientations",
            ],
        },
        Case {
            class: "poses not distinct enough",
            made: "12 poses of 3 s, all within 12–23° of level, a shake between them",
            contents: Some({
                let mut s = String::from("acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n");
                for k in 0..12 {
                    let (tilt, az) = ((12.0 + k as f64).to_radians(), k as f64);
                    // The device's axes: mG, Z_L = −z (SPEC eq. 8).
                    let (x, y, z) = (
                        1000.0 * tilt.sin() * az.cos(),
                        1000.0 * tilt.sin() * az.sin(),
                        -1000.0 * tilt.cos(),
                    );
                    for i in 0..1400 {
                        let shake = if i >= 1200 {
                            90_000.0 * (i as f64 * 0.2).sin()
                        } else {
                            0.0
                        };
                        s.push_str(&format!("{x:.0},{y:.0},{z:.0},{shake:.0},0,0\n"));
                    }
                }
                s.into_bytes()
            }),
            args: vec!["calibrate", "rec.csv", "--poses", "--out", "cal.json"],
            code: 2,
            expect: vec![
                "the 12 static poses (6 distinct orientations) do not determine the calibration",
                "each axis pointing up and down",
            ],
        },
        Case {
            class: "recording too short",
            made: "the first 200 samples (0.5 s)",
            contents: edit(&|l| l.truncate(201)),
            args: ANALYZE.to_vec(),
            code: 2,
            expect: vec!["rec.csv: the recording is too short: 200 samples at 400 Hz = 0.500 s"],
        },
        Case {
            class: "no strides found (not an error)",
            made: "the first 4 s: standing only",
            contents: edit(&|l| l.truncate(1601)),
            args: ANALYZE.to_vec(),
            code: 0,
            expect: vec!["siana: warning: rec.csv: no strides found"],
        },
        Case {
            class: "unknown preset",
            made: "`--preset apple`",
            contents: Some(base().as_bytes().to_vec()),
            args: analyze_with(&["--preset", "apple"]),
            code: 2,
            expect: vec!["invalid value 'apple' for '--preset <PRESET>'"],
        },
        Case {
            class: "malformed --axes",
            made: "`--axes x,y`",
            contents: Some(base().as_bytes().to_vec()),
            args: analyze_with(&["--axes", "x,y"]),
            code: 2,
            expect: vec!["invalid value 'x,y' for --axes: give three signed columns"],
        },
        Case {
            class: "malformed --axes (repeated axis)",
            made: "`--axes x,x,z`",
            contents: Some(base().as_bytes().to_vec()),
            args: analyze_with(&["--axes", "x,x,z"]),
            code: 2,
            expect: vec!["each of x, y, z must appear once"],
        },
        Case {
            class: "--decimal-comma with ',' delimiter",
            made: "`--delimiter , --decimal-comma`",
            contents: Some(base().as_bytes().to_vec()),
            args: analyze_with(&["--delimiter", ",", "--decimal-comma"]),
            code: 2,
            expect: vec!["--decimal-comma needs a delimiter other than ','"],
        },
        Case {
            class: "bad --sensor-yaw",
            made: "`--sensor-yaw backward`",
            contents: Some(base().as_bytes().to_vec()),
            args: analyze_with(&["--sensor-yaw", "backward"]),
            code: 2,
            expect: vec![
                "--sensor-yaw takes `auto` or an angle in degrees",
                "got 'backward'",
            ],
        },
        Case {
            class: "bad --height",
            made: "`--height 175` (centimetres)",
            contents: Some(base().as_bytes().to_vec()),
            args: analyze_with(&["--mass", "70", "--height", "175"]),
            code: 2,
            expect: vec![
                "--height 175: a standing height in metres is needed",
                "0.53 × the height",
            ],
        },
        Case {
            class: "bad --gyro-range",
            made: "`--gyro-range 5`",
            contents: Some(base().as_bytes().to_vec()),
            args: analyze_with(&["--gyro-range", "5"]),
            code: 2,
            expect: vec![
                "--gyro-range takes the gyroscope's full scale in degrees/s, at least 10",
                "got 5",
            ],
        },
        Case {
            class: "output is the input",
            made: "`--json rec.csv`",
            contents: Some(base().as_bytes().to_vec()),
            args: vec!["analyze", "-q", "rec.csv", "--json", "./rec.csv"],
            code: 2,
            expect: vec![
                "./rec.csv: this output is the input rec.csv",
                "choose another output path",
            ],
        },
    ];
    v.push(Case {
        class: "gaps in time_s (warning; analysed around)",
        made: "lines 4001–4200 (0.5 s) and 6001–6040 (0.1 s) deleted",
        contents: edit(&|l| {
            l.drain(6000..6040);
            l.drain(4000..4200);
        }),
        args: ANALYZE.to_vec(),
        code: 0,
        expect: vec![
            "siana: warning: rec.csv: 2 gaps in time_s",
            "0.500 s at 9.995 s (line 4001, ~200 samples)",
        ],
    });
    v.push(Case {
        class: "saturated samples (warning)",
        made: "acc_z clipped to ±3000 mG",
        contents: edit(&|l| {
            for line in l.iter_mut().skip(1) {
                let mut f: Vec<String> = line.split(',').map(str::to_string).collect();
                let z: f64 = f[3].parse().unwrap();
                f[3] = format!("{:.6}", z.clamp(-3000.0, 3000.0));
                *line = f.join(",");
            }
        }),
        args: ANALYZE.to_vec(),
        code: 0,
        expect: vec!["siana: warning: rec.csv: column 'acc_z' sits at ±3000"],
    });
    v.push(Case {
        class: "--rest with a rest's calibration file",
        made: "the base recording and its calibration (`siana calibrate rec.csv --out rest.cal.json`)",
        contents: Some(base().as_bytes().to_vec()),
        args: analyze_with(&["--calibration", REST_FILE, "--rest", "0:2"]),
        code: 2,
        expect: vec![
            "--rest cannot be combined with --calibration rest.cal.json",
            "a multi-pose file",
        ],
    });
    v
}

/// The lines of stderr the catalogue shows: warnings and the error, the
/// usage lines of clap's errors left out.
fn message(stderr: &str) -> String {
    stderr
        .lines()
        .filter(|l| {
            l.starts_with("siana:")
                || l.starts_with("error:")
                || l.starts_with("  [possible values")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn every_bad_input_class_has_its_message_and_exit_code_and_the_catalogue_is_current() {
    let mut doc = String::from(DOC_HEAD);
    for (i, case) in cases().iter().enumerate() {
        let r = run(&format!("case{i:02}"), case.contents.as_deref(), &case.args);
        assert_eq!(
            r.code, case.code,
            "{}: exit code; stderr:\n{}",
            case.class, r.stderr
        );
        for e in &case.expect {
            assert!(
                r.stderr.contains(e),
                "{}: expected {e:?} in:\n{}",
                case.class,
                r.stderr
            );
        }
        assert!(
            !r.stderr.contains("panicked"),
            "{}: {}",
            case.class,
            r.stderr
        );
        if case.class == "output is the input" {
            // Nothing was written over the recording.
            let after = std::fs::read(r.dir.join("rec.csv")).unwrap();
            assert_eq!(after, base().as_bytes());
        }
        let shown: Vec<String> = case.args.iter().map(|a| a.to_string()).collect();
        doc.push_str(&format!(
            "\n## {}\n\n{} — `siana {}` → exit {}\n\n```\n{}\n```\n",
            case.class,
            case.made,
            shown.join(" "),
            case.code,
            message(&r.stderr)
        ));
    }
    doc.push_str(DOC_TAIL);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/errors.md");
    if std::env::var_os("SIANA_BLESS").is_some() {
        std::fs::write(&path, &doc).unwrap();
    } else {
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            on_disk == doc,
            "docs/errors.md is stale: regenerate it with SIANA_BLESS=1 cargo nextest run -p siana-cli --test errors"
        );
    }
}

const DOC_HEAD: &str = include_str!("errors_head.md");
const DOC_TAIL: &str = include_str!("errors_tail.md");
