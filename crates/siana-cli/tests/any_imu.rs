//! Issue 18 ("any consumer IMU, worn any way"), items 4–6, on real PyShoe
//! and gaitmap trials modified as another sensor would record them:
//! vendor column names and unit hints, a rate or unit or axis map that
//! does not fit the data refused with the fix named, `--axes auto` on
//! rotated copies, and `--foot left` on mirrored copies.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::Value;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn jog() -> PathBuf {
    repo().join("examples/pyshoe-jog.csv")
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("any-imu");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn siana(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_siana"))
        .args(args)
        .output()
        .expect("the siana binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `analyze -q INPUT ARGS --json` and returns the JSON.
fn analyze(input: &Path, args: &[&str], json: &str) -> Value {
    common::analyze_json(input, args, &tmp(json))
}

/// A shared-data CSV (`time_s` then six columns): the header and the rows.
fn read(path: &Path) -> (String, Vec<[f64; 7]>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4], v[5], v[6]]
        })
        .collect();
    (header, rows)
}

fn write(path: &Path, header: &str, rows: &[[f64; 7]], time: bool) {
    let mut out = String::from(header);
    out.push('\n');
    for r in rows {
        let cells: Vec<String> = r[usize::from(!time)..]
            .iter()
            .map(|x| x.to_string())
            .collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    std::fs::write(path, out).unwrap();
}

fn lengths(v: &Value) -> Vec<f64> {
    v["strides"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["stride_length_m"].as_f64().unwrap())
        .collect()
}

/// Same stride count, and each stride length within `tol_m`.
fn same_strides(a: &Value, b: &Value, tol_m: f64, what: &str) -> f64 {
    let (la, lb) = (lengths(a), lengths(b));
    assert_eq!(
        la.len(),
        lb.len(),
        "{what}: stride counts {} vs {}",
        la.len(),
        lb.len()
    );
    let worst = la
        .iter()
        .zip(&lb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        worst <= tol_m,
        "{what}: a stride length differs by {worst:.4} m"
    );
    worst
}

/// The shared trials with a reference, each with its preset and the flags
/// that state its units and rate (for `--axes auto`).
fn trials(dir: &Path) -> Vec<(PathBuf, &'static str, [&'static str; 6])> {
    let mut out: Vec<(PathBuf, &'static str, [&'static str; 6])> =
        siana_lab::data::pyshoe_trials(dir)
            .into_iter()
            .filter(|p| siana_lab::data::pyshoe_reference(p).is_some())
            .map(|p| {
                (
                    p,
                    "pyshoe",
                    [
                        "--rate",
                        "200",
                        "--acc-unit",
                        "m/s2",
                        "--gyro-unit",
                        "rad/s",
                    ],
                )
            })
            .collect();
    for f in ["left_foot.csv", "right_foot.csv"] {
        out.push((
            dir.join("gaitmap-walk").join(f),
            "gaitmap",
            [
                "--rate",
                "204.8",
                "--acc-unit",
                "m/s2",
                "--gyro-unit",
                "dps",
            ],
        ));
    }
    out
}

fn name_of(p: &Path) -> String {
    p.file_stem().unwrap().to_string_lossy().into_owned()
}

#[test]
fn vendor_headers_read_as_the_canonical_ones() {
    let reference = analyze(&jog(), &["--preset", "pyshoe"], "canonical.json");
    let (_, rows) = read(&jog());
    for (i, header) in [
        "Timestamp,AccX,AccY,AccZ,GyrX,GyrY,GyrZ",
        "time,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z",
        "t,ax,ay,az,gx,gy,gz",
        "Time (s),Accelerometer X,Accelerometer Y,Accelerometer Z,Gyroscope X,Gyroscope Y,Gyroscope Z",
    ]
    .iter()
    .enumerate()
    {
        let path = tmp(&format!("vendor-{i}.csv"));
        write(&path, header, &rows, true);
        let v = analyze(&path, &["--preset", "pyshoe"], &format!("vendor-{i}.json"));
        same_strides(&reference, &v, 0.0, header);
    }
}

#[test]
fn units_in_the_header_are_used_when_no_flag_gives_them_and_said() {
    let (_, rows) = read(&jog());
    let path = tmp("units.csv");
    write(
        &path,
        "time [s],acc_x [m/s^2],acc_y [m/s^2],acc_z [m/s^2],gyr_x (rad/s),gyr_y (rad/s),gyr_z (rad/s)",
        &rows,
        true,
    );
    // The preset's axes and rate, its units left to the header.
    let o = siana(&[
        "analyze",
        "-q",
        path.to_str().unwrap(),
        "--rate",
        "200",
        "--axes",
        "y,x,-z",
        "--json",
        tmp("units.json").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("accelerometer unit m/s2 from the header")
            && e.contains("gyroscope unit rad/s from the header"),
        "{e}"
    );
    let v: Value = serde_json::from_slice(&std::fs::read(tmp("units.json")).unwrap()).unwrap();
    same_strides(
        &analyze(&jog(), &["--preset", "pyshoe"], "units-ref.json"),
        &v,
        0.0,
        "unit hints",
    );
    // A flag wins over the header, and the disagreement is said (and
    // the unit that does not fit the swings, kept as given, too).
    let o = siana(&[
        "analyze",
        "-q",
        path.to_str().unwrap(),
        "--preset",
        "pyshoe",
        "--gyro-unit",
        "dps",
    ]);
    let e = stderr(&o);
    assert!(
        e.contains("the header writes the gyroscope in rad/s") && e.contains("using dps"),
        "{e}"
    );
    assert!(
        e.contains("use --gyro-unit rad/s (kept, as --gyro-unit was given)"),
        "{e}"
    );
}

#[test]
fn unknown_and_ambiguous_headers_are_refused_naming_the_columns() {
    let (_, rows) = read(&jog());
    let path = tmp("unknown.csv");
    write(&path, "t,A1,A2,A3,R1,R2,R3", &rows, true);
    let o = siana(&[
        "analyze",
        "-q",
        "--preset",
        "pyshoe",
        path.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("found 't', 'A1', 'A2', 'A3', 'R1', 'R2', 'R3'") && e.contains("--columns"),
        "{e}"
    );
    let v = analyze(
        &path,
        &[
            "--preset",
            "pyshoe",
            "--columns",
            "acc_x=A1,acc_y=A2,acc_z=A3,gyr_x=R1,gyr_y=R2,gyr_z=R3",
        ],
        "columns.json",
    );
    same_strides(
        &analyze(&jog(), &["--preset", "pyshoe"], "columns-ref.json"),
        &v,
        0.0,
        "--columns",
    );
    let path = tmp("ambiguous.csv");
    let more: Vec<[f64; 7]> = rows.clone();
    let mut text = String::from("time_s,ax,AccX,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n");
    for r in &more {
        text.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            r[0], r[1], r[1], r[2], r[3], r[4], r[5], r[6]
        ));
    }
    std::fs::write(&path, text).unwrap();
    let o = siana(&[
        "analyze",
        "-q",
        "--preset",
        "pyshoe",
        path.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("'ax'") && e.contains("'AccX'") && e.contains("--columns acc_x=NAME"),
        "{e}"
    );
}

/// The bundled jog as the device would write it (mG, mdeg/s, its
/// left-handed axes), without `time_s`: read at the preset's 400 Hz it is
/// refused with the rate the data say; at 200 Hz it is the original.
#[test]
fn no_time_and_no_rate_does_not_pass_silently() {
    let (_, rows) = read(&jog());
    let ka = 1000.0 / 9.80665;
    let kg = 180_000.0 / std::f64::consts::PI;
    // PyShoe (x fwd, y right, z down) → local (y, x, −z) → device raw (X_L, Y_L, −Z_L).
    let device: Vec<[f64; 7]> = rows
        .iter()
        .map(|r| {
            [
                r[0],
                r[2] * ka,
                r[1] * ka,
                r[3] * ka,
                r[5] * kg,
                r[4] * kg,
                r[6] * kg,
            ]
        })
        .collect();
    let path = tmp("device-no-time.csv");
    write(&path, "acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z", &device, false);
    let o = siana(&["analyze", "-q", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("--rate") && e.contains("about 200 Hz"), "{e}");
    let v = analyze(&path, &["--rate", "200"], "device-200.json");
    same_strides(
        &analyze(&jog(), &["--preset", "pyshoe"], "device-ref.json"),
        &v,
        0.005,
        "device format at 200 Hz",
    );
    // A --rate given is kept, but not silently.
    let o = siana(&["analyze", "-q", path.to_str().unwrap(), "--rate", "400"]);
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("kept, as --rate was given"),
        "{}",
        stderr(&o)
    );
}

/// Without --preset, each error names the next fix, and the last (the
/// default preset's left-handed axes on a right-handed sensor) is an
/// error that names `--axes auto` and the preset that fits, not a silent
/// analysis in wrong axes.
#[test]
fn following_the_hints_without_a_preset_ends_in_the_right_axes() {
    let input = jog();
    let input = input.to_str().unwrap();
    let mut args: Vec<&str> = vec!["analyze", "-q", input];
    let steps: [(&str, &[&str]); 4] = [
        ("--rate 200", &["--rate", "200"]),
        ("--acc-unit m/s2", &["--acc-unit", "m/s2"]),
        ("--gyro-unit rad/s", &["--gyro-unit", "rad/s"]),
        ("--axes auto", &[]),
    ];
    for (hint, flags) in steps {
        let o = siana(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?} passed");
        let e = stderr(&o);
        assert!(
            e.contains(hint),
            "{args:?}: the error does not say {hint}: {e}"
        );
        assert!(e.contains("--preset pyshoe fits these data"), "{e}");
        args.extend_from_slice(flags);
    }
    assert!(stderr(&siana(&args)).contains("the axes mirror the sensor's frame"));
    args.extend_from_slice(&["--axes", "auto"]);
    let json = tmp("hints-auto.json");
    args.extend_from_slice(&["--json", json.to_str().unwrap()]);
    let o = siana(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let reference = analyze(&jog(), &["--preset", "pyshoe"], "hints-ref.json");
    // The data's own vertical instead of the sensor's axes: the same strides,
    // lengths within 5 cm (the levelled frame differs by the instep's 17°).
    let worst = same_strides(&reference, &v, 0.05, "--axes auto against the preset");
    eprintln!("--axes auto vs --preset pyshoe on the bundled jog: worst stride length difference {worst:.4} m");
}

/// A deterministic proper rotation (seeded, not an axis permutation).
fn rotation(seed: u64) -> [[f64; 3]; 3] {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut next = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    // A unit quaternion from three uniforms (Shoemake).
    let (u1, u2, u3) = (next(), next(), next());
    let tau = 2.0 * std::f64::consts::PI;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let (w, i, j, k) = (
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    );
    [
        [
            1.0 - 2.0 * (j * j + k * k),
            2.0 * (i * j - w * k),
            2.0 * (i * k + w * j),
        ],
        [
            2.0 * (i * j + w * k),
            1.0 - 2.0 * (i * i + k * k),
            2.0 * (j * k - w * i),
        ],
        [
            2.0 * (i * k - w * j),
            2.0 * (j * k + w * i),
            1.0 - 2.0 * (i * i + j * j),
        ],
    ]
}

fn rotated(rows: &[[f64; 7]], r: &[[f64; 3]; 3], mirror: bool) -> Vec<[f64; 7]> {
    let apply = |v: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
    };
    rows.iter()
        .map(|row| {
            let mut a = apply([row[1], row[2], row[3]]);
            let mut g = apply([row[4], row[5], row[6]]);
            // A left-handed sensor: one axis negated on both.
            if mirror {
                a[1] = -a[1];
                g[1] = -g[1];
            }
            [row[0], a[0], a[1], a[2], g[0], g[1], g[2]]
        })
        .collect()
}

/// Every shared trial with a reference, turned by a random proper rotation
/// (and one in three also mirrored into a left-handed frame), analysed
/// with `--axes auto`: the same strides as the trial as it is with
/// `--axes auto`, lengths within 1 cm.
#[test]
fn axes_auto_gives_the_same_strides_for_any_rotation_of_a_shared_trial() {
    let Some(dir) = siana_lab::data::data_dir_or_skip("axes_auto_rotated") else {
        return;
    };
    let mut worst_all = 0.0f64;
    let mut vs_preset = Vec::new();
    for (k, (path, preset, units)) in trials(&dir).into_iter().enumerate() {
        let name = name_of(&path);
        let mut args: Vec<&str> = units.to_vec();
        args.extend(["--axes", "auto"]);
        let as_is = analyze(&path, &args, &format!("auto-{name}.json"));
        let (header, rows) = read(&path);
        let mirror = k % 3 == 2;
        let copy = tmp(&format!("rotated-{name}.csv"));
        write(
            &copy,
            &header,
            &rotated(&rows, &rotation(k as u64 + 1), mirror),
            true,
        );
        let turned = analyze(&copy, &args, &format!("auto-rotated-{name}.json"));
        let worst = same_strides(
            &as_is,
            &turned,
            0.01,
            &format!("{name} rotated (mirrored: {mirror})"),
        );
        worst_all = worst_all.max(worst);
        let original = analyze(&path, &["--preset", preset], &format!("preset-{name}.json"));
        let (a, b) = (lengths(&original), lengths(&as_is));
        let total = |l: &[f64]| l.iter().sum::<f64>();
        vs_preset.push(format!(
            "{name}: {} vs {} strides, distance {:+.2} %",
            a.len(),
            b.len(),
            100.0 * (total(&b) / total(&a) - 1.0)
        ));
    }
    eprintln!("--axes auto, rotated vs as is: worst stride length difference {worst_all:.6} m");
    eprintln!("--axes auto vs the preset:\n  {}", vs_preset.join("\n  "));
}

/// The sensor foot's mirror image through the sagittal plane: the lateral
/// input column (PyShoe y right, gaitmap y left) negated on the
/// accelerometer, the other two on the gyroscope (a pseudovector). Exact:
/// the signs of the text are flipped.
fn mirrored_copy(path: &Path, out: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let mut o = String::from(lines.next().unwrap());
    o.push('\n');
    let neg = |s: &str| match s.strip_prefix('-') {
        Some(p) => p.to_string(),
        None => format!("-{s}"),
    };
    for l in lines {
        let mut c: Vec<String> = l.split(',').map(str::to_string).collect();
        for k in [2, 4, 6] {
            c[k] = neg(&c[k]);
        }
        o.push_str(&c.join(","));
        o.push('\n');
    }
    std::fs::write(out, o).unwrap();
}

/// Every shared trial with a reference, mirrored to a left foot and
/// analysed with `--foot left`: the same strides (count, lengths within
/// 1 cm), the same pronation and strike angles, turns of the other sign,
/// the events under the left keys.
#[test]
fn a_mirrored_left_foot_copy_of_every_shared_trial_gives_the_same_strides() {
    let Some(dir) = siana_lab::data::data_dir_or_skip("left_foot_mirrored") else {
        return;
    };
    let mut worst_all = 0.0f64;
    for (path, preset, _) in trials(&dir) {
        let name = name_of(&path);
        let right = analyze(&path, &["--preset", preset], &format!("right-{name}.json"));
        let copy = tmp(&format!("left-{name}.csv"));
        mirrored_copy(&path, &copy);
        let left = analyze(
            &copy,
            &["--preset", preset, "--foot", "left"],
            &format!("left-{name}.json"),
        );
        worst_all = worst_all.max(same_strides(&right, &left, 0.01, &name));
        assert_eq!(left["input"]["foot"], "left");
        let (r, l) = (
            right["strides"].as_array().unwrap(),
            left["strides"].as_array().unwrap(),
        );
        for (a, b) in r.iter().zip(l) {
            for k in [
                "pronation_excursion_deg",
                "peak_pronation_velocity_deg_s",
                "foot_strike_angle_deg",
            ] {
                assert_eq!(a[k], b[k], "{name}: {k}");
            }
            match (
                a["turning_angle_deg"].as_f64(),
                b["turning_angle_deg"].as_f64(),
            ) {
                (Some(x), Some(y)) => assert_eq!(x, -y, "{name}: turning"),
                (x, y) => assert_eq!(x, y, "{name}: turning"),
            }
        }
        let (er, el) = (&right["events"], &left["events"]);
        assert_eq!(
            el["left_initial_contact_s"], er["right_initial_contact_s"],
            "{name}"
        );
        assert_eq!(el["left_toe_off_s"], er["right_toe_off_s"], "{name}");
        assert_eq!(
            el["right_initial_contact_s"], er["left_initial_contact_s"],
            "{name}"
        );
        assert_eq!(el["right_toe_off_s"], Value::Array(vec![]), "{name}");
    }
    eprintln!("--foot left on mirrored copies: worst stride length difference {worst_all:.6} m");
}

/// The row: the bundled jog's left-foot mirror analysed as a right
/// foot reads another pronation; with `--foot left`, the original's; and
/// the text names left landings.
#[test]
fn a_left_foot_read_as_a_right_foot_differs_and_foot_left_says_left_landings() {
    let copy = tmp("jog-left.csv");
    mirrored_copy(&jog(), &copy);
    let right = analyze(&jog(), &["--preset", "pyshoe"], "jog-right.json");
    let as_right = analyze(&copy, &["--preset", "pyshoe"], "jog-as-right.json");
    let left = analyze(
        &copy,
        &["--preset", "pyshoe", "--foot", "left"],
        "jog-left.json",
    );
    let p = |v: &Value| {
        v["summary"]["mean_pronation_excursion_deg"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(p(&left), p(&right));
    assert!(
        (p(&as_right) - p(&right)).abs() > 1.0,
        "{} vs {}",
        p(&as_right),
        p(&right)
    );
    let o = siana(&[
        "analyze",
        copy.to_str().unwrap(),
        "--preset",
        "pyshoe",
        "--foot",
        "left",
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("12 left landings, 12 left toe-offs, 11 right landings"),
        "{text}"
    );
}

/// `--stream` reads the same aliases and `--foot`: the streamed strides of
/// a vendor-named, left-foot copy equal the original's, under left keys.
#[test]
fn the_stream_reads_vendor_headers_and_a_left_foot() {
    let (_, rows) = read(&jog());
    let vendor = tmp("stream-vendor-left.csv");
    write(
        &vendor,
        "Timestamp,AccX,AccY,AccZ,GyrX,GyrY,GyrZ",
        &rows,
        true,
    );
    let left = tmp("stream-left.csv");
    mirrored_copy(&vendor, &left);
    let run = |p: &Path, extra: &[&str]| -> Vec<Value> {
        let mut a = vec![
            "analyze",
            "--stream",
            p.to_str().unwrap(),
            "--preset",
            "pyshoe",
            "--sensor-yaw",
            "0",
        ];
        a.extend_from_slice(extra);
        let o = siana(&a);
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    };
    let original = run(&jog(), &[]);
    let mirrored = run(&left, &["--foot", "left"]);
    assert_eq!(original.len(), mirrored.len());
    assert!(original.len() > 5);
    for (a, b) in original.iter().zip(&mirrored) {
        if a["record"] == "stride" {
            assert_eq!(
                a["stride"]["stride_length_m"],
                b["stride"]["stride_length_m"]
            );
            assert_eq!(
                a["events"]["right_initial_contact_s"],
                b["events"]["left_initial_contact_s"]
            );
            assert_eq!(
                a["events"]["left_initial_contact_s"],
                b["events"]["right_initial_contact_s"]
            );
        } else {
            assert_eq!(b["foot"], "left");
        }
    }
}

/// `--foot left`'s HTML names left landings, and its trajectory is the
/// right foot's mirror image (x negated; the attitude mirrored).
#[test]
fn foot_left_report_and_trajectory_are_the_left_foots() {
    let copy = tmp("report-left.csv");
    mirrored_copy(&jog(), &copy);
    let (html, left_traj, right_traj) = (
        tmp("left.html"),
        tmp("left-traj.csv"),
        tmp("right-traj.csv"),
    );
    let o = siana(&[
        "analyze",
        "-q",
        copy.to_str().unwrap(),
        "--preset",
        "pyshoe",
        "--foot",
        "left",
        "--report",
        html.to_str().unwrap(),
        "--trajectory",
        left_traj.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("12 left landings, 12 left toe-offs, 11 right landings"));
    assert!(page.contains("left landing D<sub>o</sub>") && !page.contains("right toe-off"));
    let o = siana(&[
        "analyze",
        "-q",
        jog().to_str().unwrap(),
        "--preset",
        "pyshoe",
        "--trajectory",
        right_traj.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = |p: &Path| -> Vec<Vec<String>> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    let (l, r) = (rows(&left_traj), rows(&right_traj));
    assert_eq!(l.len(), r.len());
    let col = |name: &str| r[0].iter().position(|c| c == name).unwrap();
    let neg = |s: &str| -> f64 { -s.parse::<f64>().unwrap() };
    for (a, b) in l.iter().zip(&r).skip(1) {
        for c in ["x_m", "vx_m_s", "qy", "qz"] {
            let k = col(c);
            assert_eq!(a[k].parse::<f64>().unwrap(), neg(&b[k]) + 0.0, "{c}");
        }
        for c in [
            "time_s",
            "y_m",
            "z_m",
            "vy_m_s",
            "vz_m_s",
            "qw",
            "qx",
            "zero_velocity",
        ] {
            let k = col(c);
            assert_eq!(a[k], b[k], "{c}");
        }
    }
}

/// What worked keeps working under the new checks: a sensor upside down
/// (turned 180° about its forward axis) and 100 Hz input, with `time_s`
/// or, without it, with `--rate 100` (and refused at the preset's 200 Hz
/// with the rate named).
#[test]
fn upside_down_and_100_hz_still_pass_the_checks() {
    let (header, rows) = read(&jog());
    let reference = analyze(&jog(), &["--preset", "pyshoe"], "keep-ref.json");
    let upside: Vec<[f64; 7]> = rows
        .iter()
        .map(|r| [r[0], r[1], -r[2], -r[3], r[4], -r[5], -r[6]])
        .collect();
    let path = tmp("upside-down.csv");
    write(&path, &header, &upside, true);
    let v = analyze(&path, &["--preset", "pyshoe"], "upside-down.json");
    same_strides(&reference, &v, 0.01, "upside down");
    let slow: Vec<[f64; 7]> = rows.iter().step_by(2).copied().collect();
    let path = tmp("jog-100.csv");
    write(&path, &header, &slow, true);
    let with_time = analyze(
        &path,
        &["--preset", "pyshoe", "--rate", "100"],
        "jog-100.json",
    );
    let path = tmp("jog-100-no-time.csv");
    write(&path, "acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z", &slow, false);
    let without = analyze(
        &path,
        &["--preset", "pyshoe", "--rate", "100"],
        "jog-100-nt.json",
    );
    same_strides(&with_time, &without, 0.0, "100 Hz without time_s");
    let o = siana(&[
        "analyze",
        "-q",
        "--preset",
        "pyshoe",
        path.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("about 100 Hz"), "{}", stderr(&o));
}

/// The real left foot of gaitmap-walk: read as a right foot its pronation
/// is far from the right foot's (1.9° against 24.0°); with `--foot left`
/// near it (18.2°), as a healthy subject's two feet are. Its events and
/// strides do not change (the sagittal plane is the mirror's), and
/// `siana evaluate` reads the left keys of a left-foot analysis.
#[test]
fn gaitmap_left_foot_reads_as_a_left_foot() {
    let Some(dir) = siana_lab::data::data_dir_or_skip("gaitmap_left_foot") else {
        return;
    };
    let d = dir.join("gaitmap-walk");
    let right = analyze(
        &d.join("right_foot.csv"),
        &["--preset", "gaitmap"],
        "gm-right.json",
    );
    let as_right = analyze(
        &d.join("left_foot.csv"),
        &["--preset", "gaitmap"],
        "gm-left-as-right.json",
    );
    let left = analyze(
        &d.join("left_foot.csv"),
        &["--preset", "gaitmap", "--foot", "left"],
        "gm-left.json",
    );
    let p = |v: &Value| {
        v["summary"]["mean_pronation_excursion_deg"]
            .as_f64()
            .unwrap()
    };
    eprintln!(
        "gaitmap pronation: right {:.1}°, left read as right {:.1}°, left with --foot left {:.1}°",
        p(&right),
        p(&as_right),
        p(&left)
    );
    assert!((p(&left) - p(&right)).abs() < (p(&as_right) - p(&right)).abs());
    same_strides(&as_right, &left, 0.0, "gaitmap left foot");
    let evaluate = |json: &str| {
        let o = siana(&[
            "evaluate",
            tmp(json).to_str().unwrap(),
            "--reference",
            d.join("left_foot.reference.csv").to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .skip(2)
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(evaluate("gm-left.json"), evaluate("gm-left-as-right.json"));
}

/// `--foot auto` (best effort) tells each shared gait trial's foot, and
/// its mirrored copy's: the reading whose stances pronate more. gaitmap's
/// left foot is a real left foot.
#[test]
fn foot_auto_tells_the_foot_of_every_shared_trial_and_its_mirror() {
    let Some(dir) = siana_lab::data::data_dir_or_skip("foot_auto") else {
        return;
    };
    for (path, preset, _) in trials(&dir) {
        let name = name_of(&path);
        let own = if name == "left_foot" { "left" } else { "right" };
        let other = if own == "left" { "right" } else { "left" };
        let v = analyze(
            &path,
            &["--preset", preset, "--foot", "auto"],
            &format!("auto-foot-{name}.json"),
        );
        assert_eq!(v["input"]["foot"], own, "{name}");
        let copy = tmp(&format!("auto-foot-mirror-{name}.csv"));
        mirrored_copy(&path, &copy);
        let m = analyze(
            &copy,
            &["--preset", preset, "--foot", "auto"],
            &format!("auto-foot-mirror-{name}.json"),
        );
        assert_eq!(m["input"]["foot"], other, "{name} mirrored");
        same_strides(&v, &m, 0.0, &name);
    }
}

/// A vendor time column in milliseconds: without a unit in its header the
/// rate error says how to name it; with `[ms]` it is read as such.
#[test]
fn a_millisecond_time_column_is_named_or_hinted() {
    let (_, rows) = read(&jog());
    let ms: Vec<[f64; 7]> = rows
        .iter()
        .map(|r| {
            let mut r = *r;
            r[0] *= 1000.0;
            r
        })
        .collect();
    let path = tmp("time-ms-bare.csv");
    write(
        &path,
        "timestamp,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z",
        &ms,
        true,
    );
    let o = siana(&[
        "analyze",
        "-q",
        "--preset",
        "pyshoe",
        path.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("if the time column is in ms, say so in its header"),
        "{}",
        stderr(&o)
    );
    let path = tmp("time-ms.csv");
    write(
        &path,
        "timestamp [ms],acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z",
        &ms,
        true,
    );
    let v = analyze(&path, &["--preset", "pyshoe"], "time-ms.json");
    same_strides(
        &analyze(&jog(), &["--preset", "pyshoe"], "time-ms-ref.json"),
        &v,
        0.0,
        "time in ms",
    );
}

/// Issue 18's row "a run that never stands still": a fast simulated run
/// with no rest at either end (`siana simulate --no-rest`, 5.5 m/s heel
/// strikes at 400 Hz, the run the unit check once refused: its median ‖a‖
/// is 3.6 g) is analysed through the CLI, calibrated from the gait, with
/// the true stride count and every stride within 2 % of the truth
/// (measured: −0.9 … −0.5 %).
#[test]
fn a_fast_run_that_never_stands_still_is_analysed_from_its_gait() {
    let prefix = tmp("no-rest-fast");
    let out = siana(&[
        "simulate",
        "--out",
        prefix.to_str().unwrap(),
        "--seed",
        "2026064",
        "--strides",
        "16",
        "--speed",
        "5.5",
        "--rate",
        "400",
        "--gyro-range",
        "2000",
        "--mount-pitch",
        "0",
        "--sensor-height",
        "0.065",
        "--vibration-scale",
        "1",
        "--landing",
        "heel",
        "--no-rest",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = tmp("no-rest-fast.csv");
    let truth: Value =
        serde_json::from_str(&std::fs::read_to_string(tmp("no-rest-fast.truth.json")).unwrap())
            .unwrap();
    let v = analyze(&csv, &[], "no-rest-fast.json");
    assert_eq!(v["calibration"]["rest_source"], "gait");
    let truth_strides = truth["strides"].as_array().unwrap();
    let strides = v["strides"].as_array().unwrap();
    assert!(
        strides.len().abs_diff(truth_strides.len()) <= 1,
        "{} strides, truth {}",
        strides.len(),
        truth_strides.len()
    );
    let mut matched = 0;
    for s in strides {
        let (Some(start), Some(len)) = (s["start_s"].as_f64(), s["stride_length_m"].as_f64())
        else {
            continue;
        };
        let Some(t) = truth_strides
            .iter()
            .find(|t| (t["start_s"].as_f64().unwrap() - start).abs() < 0.1)
        else {
            continue;
        };
        let t = t["stride_length_m"].as_f64().unwrap();
        let rel = (len - t) / t;
        eprintln!(
            "stride at {start:.2} s: {len:.3} m, truth {t:.3} m ({:+.2} %)",
            rel * 100.0
        );
        assert!(
            rel.abs() <= 0.02,
            "stride at {start:.2} s: {:+.2} %",
            rel * 100.0
        );
        matched += 1;
    }
    assert!(
        matched + 1 >= truth_strides.len(),
        "{matched} strides matched"
    );
}

/// The bundled PyShoe jog with its rests cut off (1.9–11.5 s: neither the
/// standing start nor the standing end) is analysed from its gait, not
/// refused, with the stride count of the whole recording and its
/// distance within issue 18's 2 % of the whole recording's: 15.47 m
/// against 15.54 m (−0.5 %; −3.0 % when the gyro offset came from the tilt
/// closure, which a jogging foot, not level at mid-stance, biases).
#[test]
fn the_bundled_jog_without_its_rests_is_calibrated_from_its_gait() {
    let (header, rows) = read(&jog());
    let cut: Vec<[f64; 7]> = rows
        .iter()
        .copied()
        .filter(|r| (1.9..11.5).contains(&r[0]))
        .collect();
    let path = tmp("jog-no-rest.csv");
    write(&path, &header, &cut, true);
    let full = analyze(&jog(), &["--preset", "pyshoe"], "jog-full.json");
    let v = analyze(&path, &["--preset", "pyshoe"], "jog-no-rest.json");
    assert_eq!(v["calibration"]["rest_source"], "gait");
    let (n_full, n_cut) = (
        full["strides"].as_array().unwrap().len(),
        v["strides"].as_array().unwrap().len(),
    );
    assert!(
        n_full.abs_diff(n_cut) <= 1,
        "{n_cut} strides, {n_full} with the rest"
    );
    let d = |v: &Value| v["summary"]["distance_m"].as_f64().unwrap();
    let rel = d(&v) / d(&full) - 1.0;
    eprintln!(
        "distance {:.2} m without the rests, {:.2} m with ({:+.1} %)",
        d(&v),
        d(&full),
        100.0 * rel
    );
    // Issue 18, item 2: within 2 % of the analysis with the rest (the
    // velocity closure's gyro offset, `calibration::gait_closure`: −0.5 %;
    // the tilt closure alone read −3.0 %).
    assert!(rel.abs() <= 0.02, "distance {:+.2} % off", 100.0 * rel);
}
