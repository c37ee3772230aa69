//! Which header column is which: the canonical names (`acc_x` … `gyr_z`,
//! `time_s`), the names vendors and libraries write (`AccX`, `Acc_X`,
//! `accel_x`, `ax`, `Accelerometer X`, `gyro_x`, `GyrX`, `gx`, `timestamp`,
//! `time`, …, matched without regard to case, spaces, `_`, `-` or `.`),
//! units written in brackets (`[m/s^2]`, `(deg/s)`) or as a last word
//! (`acc_x_mg`, `time_ms`) read as unit hints, and `--columns ROLE=NAME,…`
//! for any other header.

use siana_core::sensor::{AccUnit, GyroUnit};

/// The required columns, in the order of [`RawRecording`](super::RawRecording).
pub const COLUMNS: [&str; 6] = ["acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z"];

/// The seven roles a column can play: the six of [`COLUMNS`], then time.
pub const ROLES: [&str; 7] = [
    "acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z", "time_s",
];

/// Names of the accelerometer, written before the axis letter (lower case,
/// without separators): Xsens `Acc_X`, Shimmer/Android `Accel_X`,
/// `Accelerometer X`, the bare `ax`.
const ACC_PREFIXES: [&str; 7] = [
    "acc",
    "accel",
    "accelerometer",
    "acceleration",
    "a",
    "accl",
    "imuacc",
];
/// Names of the gyroscope: Xsens `Gyr_X`, `gyro_x`, `Gyroscope X`,
/// `angular_velocity_x`, the bare `gx`, `wx`.
const GYRO_PREFIXES: [&str; 9] = [
    "gyr",
    "gyro",
    "gyroscope",
    "angularvelocity",
    "angularrate",
    "angvel",
    "g",
    "w",
    "imugyr",
];
/// Names of a time column (lower case, without separators).
const TIME_NAMES: [&str; 6] = ["time", "t", "timestamp", "ts", "seconds", "elapsedtime"];

/// `--columns acc_x=NAME,…`: header names given by hand, per role.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ColumnMap(pub Vec<(usize, String)>);

impl ColumnMap {
    /// Parses `ROLE=NAME,…` (roles as in [`ROLES`]; `time` for `time_s`).
    pub fn parse(text: &str) -> Result<ColumnMap, String> {
        let mut out: Vec<(usize, String)> = Vec::new();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let Some((role, name)) = part.split_once('=') else {
                return Err(format!(
                    "'{part}' is not ROLE=NAME: give e.g. acc_x=AccelX,gyr_x=GyroX (roles: {})",
                    ROLES.join(", ")
                ));
            };
            let role = role.trim().to_ascii_lowercase();
            let role = if role == "time" {
                "time_s".into()
            } else {
                role
            };
            let Some(k) = ROLES.iter().position(|r| *r == role) else {
                return Err(format!(
                    "'{role}' is not a column role: use one of {}",
                    ROLES.join(", ")
                ));
            };
            if out.iter().any(|(r, _)| *r == k) {
                return Err(format!("{} is given twice", ROLES[k]));
            }
            let name = name.trim();
            if name.is_empty() {
                return Err(format!("{} has no column name", ROLES[k]));
            }
            out.push((k, name.to_string()));
        }
        if out.is_empty() {
            return Err("give at least one ROLE=NAME, e.g. acc_x=AccelX".into());
        }
        Ok(ColumnMap(out))
    }
}

/// The columns of a header, resolved: the field index per role, and the
/// units the header writes.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// Field index of acc_x … gyr_z.
    pub index: [usize; 6],
    /// Field index of the time column.
    pub time: Option<usize>,
    /// The header's own names of the seven roles (for messages).
    pub names: [String; 7],
    /// The accelerometer unit the header writes, if it does.
    pub acc_unit: Option<AccUnit>,
    /// The gyroscope unit the header writes, if it does.
    pub gyro_unit: Option<GyroUnit>,
    /// Seconds per unit of the time column (1 unless the header says ms, µs, ns).
    pub time_to_s: f64,
    /// What was read in a non-canonical way, to say in a note.
    pub notes: Vec<String>,
}

/// A header name split into its lower-case name without separators and
/// the unit it writes (in brackets, or as a last word that is a unit).
fn split_unit(header: &str) -> (String, Option<String>) {
    let h = header.trim();
    let mut name = h;
    let mut unit = None;
    for (open, close) in [('[', ']'), ('(', ')'), ('{', '}')] {
        if let (Some(a), true) = (h.rfind(open), h.ends_with(close)) {
            name = h[..a].trim();
            unit = Some(h[a + 1..h.len() - 1].trim().to_string());
            break;
        }
    }
    let squash = |s: &str| -> String {
        s.chars()
            .filter(|c| !matches!(c, ' ' | '_' | '-' | '.' | '\t'))
            .flat_map(char::to_lowercase)
            .collect()
    };
    if unit.is_none() {
        // A last word that is a unit: `acc_x_mg`, `time_ms`, `gyro x dps`.
        let words: Vec<&str> = name
            .split([' ', '_', '-'])
            .filter(|w| !w.is_empty())
            .collect();
        if words.len() >= 2 {
            let last = words[words.len() - 1];
            if unit_kind(last).is_some() {
                let head = &words[..words.len() - 1];
                return (squash(&head.join("")), Some(last.to_string()));
            }
        }
    }
    (squash(name), unit)
}

/// A unit written in a header.
#[derive(Debug, Clone, Copy, PartialEq)]
enum UnitKind {
    Acc(AccUnit),
    Gyro(GyroUnit),
    /// Seconds per unit of a time column.
    Time(f64),
}

/// Reads a unit text (`m/s^2`, `m/s²`, `g`, `mg`, `deg/s`, `°/s`, `dps`,
/// `rad/s`, `mdps`, `s`, `ms`, `us`, `µs`, `ns`).
fn unit_kind(text: &str) -> Option<UnitKind> {
    let t: String = text
        .chars()
        .filter(|c| !c.is_whitespace())
        .flat_map(char::to_lowercase)
        .collect();
    let t = t.replace("^2", "2").replace('²', "2").replace("sec", "s");
    Some(match t.as_str() {
        "m/s2" | "ms2" | "ms-2" | "m/s/s" | "mps2" | "m*s-2" => {
            UnitKind::Acc(AccUnit::MetersPerSecond2)
        }
        "g" => UnitKind::Acc(AccUnit::G),
        "mg" => UnitKind::Acc(AccUnit::MilliG),
        "deg/s" | "°/s" | "dps" | "degs" | "degree/s" | "degrees/s" | "degs-1" | "deg*s-1" => {
            UnitKind::Gyro(GyroUnit::DegPerS)
        }
        "rad/s" | "rads" | "rps" | "rads-1" | "rad*s-1" => UnitKind::Gyro(GyroUnit::RadPerS),
        "mdps" | "mdeg/s" | "mdegs" => UnitKind::Gyro(GyroUnit::MilliDegPerS),
        "s" | "seconds" => UnitKind::Time(1.0),
        "ms" | "msec" => UnitKind::Time(1e-3),
        "us" | "µs" | "μs" => UnitKind::Time(1e-6),
        "ns" => UnitKind::Time(1e-9),
        _ => return None,
    })
}

/// The role an alias names (0–5 as [`COLUMNS`], 6 time), if any.
fn alias_role(squashed: &str) -> Option<usize> {
    if TIME_NAMES.contains(&squashed) {
        return Some(6);
    }
    // The last character, not byte: a header may end in any UTF-8 character.
    let last = squashed.chars().next_back()?;
    let head = &squashed[..squashed.len() - last.len_utf8()];
    let axis = match last {
        'x' => 0,
        'y' => 1,
        'z' => 2,
        _ => return None,
    };
    if ACC_PREFIXES.contains(&head) {
        Some(axis)
    } else if GYRO_PREFIXES.contains(&head) {
        Some(3 + axis)
    } else {
        None
    }
}

fn unit_label(k: UnitKind) -> &'static str {
    match k {
        UnitKind::Acc(AccUnit::MetersPerSecond2) => "m/s2",
        UnitKind::Acc(AccUnit::G) => "g",
        UnitKind::Acc(AccUnit::MilliG) => "mg",
        UnitKind::Gyro(GyroUnit::DegPerS) => "dps",
        UnitKind::Gyro(GyroUnit::RadPerS) => "rad/s",
        UnitKind::Gyro(GyroUnit::MilliDegPerS) => "mdps",
        UnitKind::Time(_) => "time",
    }
}

/// Resolves the header's fields to the seven roles. A role is filled, in
/// order: by `--columns`; by its canonical name (`acc_x`, …, `time_s`);
/// by an alias. Two fields for one role at the same level is an error
/// naming both; a missing role is an error listing the fields found.
pub fn resolve(headers: &[String], given: &ColumnMap) -> Result<Header, String> {
    let found = || {
        let list: Vec<String> = headers.iter().map(|h| format!("'{h}'")).collect();
        list.join(", ")
    };
    let mut slot: [Option<usize>; 7] = [None; 7];
    for (role, name) in &given.0 {
        let hits: Vec<usize> = (0..headers.len())
            .filter(|&i| headers[i].trim().eq_ignore_ascii_case(name))
            .collect();
        match hits.as_slice() {
            [i] => slot[*role] = Some(*i),
            [] => {
                return Err(format!(
                "--columns names '{name}' for {}, but the header has no such column (it has {})",
                ROLES[*role],
                found()
            ))
            }
            [a, b, ..] => {
                return Err(format!(
                "--columns names '{name}' for {}, but the header has it twice (fields {} and {})",
                ROLES[*role],
                a + 1,
                b + 1
            ))
            }
        }
    }
    let taken = |slot: &[Option<usize>; 7], i: usize| slot.contains(&Some(i));
    let split: Vec<(String, Option<String>)> = headers.iter().map(|h| split_unit(h)).collect();
    let mut notes = Vec::new();
    // Canonical names first, then aliases.
    for level in 0..2 {
        for role in 0..7 {
            if slot[role].is_some() {
                continue;
            }
            let hits: Vec<usize> = (0..headers.len())
                .filter(|&i| !taken(&slot, i))
                .filter(|&i| match level {
                    0 => headers[i].trim().eq_ignore_ascii_case(ROLES[role]),
                    _ => alias_role(&split[i].0) == Some(role),
                })
                .collect();
            match hits.as_slice() {
                [] => {}
                [i] => slot[role] = Some(*i),
                [a, b, ..] => {
                    return Err(if level == 0 {
                        format!(
                            "the header names column '{}' twice (fields {} and {}); rename or remove one of them",
                            ROLES[role],
                            a + 1,
                            b + 1
                        )
                    } else {
                        format!(
                            "two columns could be {}: '{}' (field {}) and '{}' (field {}); say which with --columns {}=NAME",
                            ROLES[role],
                            headers[*a].trim(),
                            a + 1,
                            headers[*b].trim(),
                            b + 1,
                            ROLES[role]
                        )
                    })
                }
            }
        }
    }
    let mut index = [0usize; 6];
    for (k, col) in COLUMNS.iter().enumerate() {
        index[k] = slot[k].ok_or_else(|| {
            format!(
                "the header has no column for {col} (found {}); it needs acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z \
                 (or names such as AccX, accel_x, ax, Gyr_X, gyro_x, gx; time_s is optional), or name them with --columns {col}=NAME,…",
                found()
            )
        })?;
    }
    let names: [String; 7] = core::array::from_fn(|r| {
        slot[r].map_or_else(|| ROLES[r].to_string(), |i| headers[i].trim().to_string())
    });
    let aliased: Vec<String> = (0..7)
        .filter(|&r| {
            names[r] != ROLES[r] && slot[r].is_some() && !names[r].eq_ignore_ascii_case(ROLES[r])
        })
        .map(|r| format!("'{}' as {}", names[r], ROLES[r]))
        .collect();
    if !aliased.is_empty() {
        notes.push(format!("columns read {}", aliased.join(", ")));
    }
    // Units: the hints of each sensor's three columns must agree.
    let mut acc_unit = None;
    let mut gyro_unit = None;
    let mut time_to_s = 1.0;
    for (sensor, roles) in [(0, 0..3), (1, 3..6), (2, 6..7)] {
        let mut seen: Option<(UnitKind, usize)> = None;
        for r in roles {
            let Some(i) = slot[r] else { continue };
            let Some(text) = &split[i].1 else { continue };
            let Some(kind) = unit_kind(text) else {
                notes.push(format!(
                    "the unit '{text}' of column '{}' is not one siana reads; it is ignored",
                    headers[i].trim()
                ));
                continue;
            };
            let fits = matches!(
                (sensor, kind),
                (0, UnitKind::Acc(_)) | (1, UnitKind::Gyro(_)) | (2, UnitKind::Time(_))
            );
            if !fits {
                return Err(format!(
                    "column '{}' is read as {} but its unit '{text}' is not a unit of that quantity; \
                     name the columns with --columns",
                    headers[i].trim(),
                    ROLES[r]
                ));
            }
            if let Some((k, j)) = seen {
                if k != kind {
                    return Err(format!(
                        "columns '{}' and '{}' give different units ({} and {}); one sensor's axes share one unit",
                        headers[j].trim(),
                        headers[i].trim(),
                        unit_label(k),
                        unit_label(kind)
                    ));
                }
            }
            seen = Some((kind, i));
        }
        match seen.map(|s| s.0) {
            Some(UnitKind::Acc(u)) => acc_unit = Some(u),
            Some(UnitKind::Gyro(u)) => gyro_unit = Some(u),
            Some(UnitKind::Time(s)) => time_to_s = s,
            None => {}
        }
    }
    Ok(Header {
        index,
        time: slot[6],
        names,
        acc_unit,
        gyro_unit,
        time_to_s,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn h(names: &[&str]) -> Vec<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn vendor_headers_are_recognised() {
        for header in [
            ["AccX", "AccY", "AccZ", "GyrX", "GyrY", "GyrZ"],
            ["Acc_X", "Acc_Y", "Acc_Z", "Gyr_X", "Gyr_Y", "Gyr_Z"],
            [
                "accel_x", "accel_y", "accel_z", "gyro_x", "gyro_y", "gyro_z",
            ],
            ["ax", "ay", "az", "gx", "gy", "gz"],
            [
                "Accelerometer X",
                "Accelerometer Y",
                "Accelerometer Z",
                "Gyroscope X",
                "Gyroscope Y",
                "Gyroscope Z",
            ],
        ] {
            let mut names = vec!["Timestamp".to_string()];
            names.extend(header.iter().rev().map(|s| s.to_string()));
            let r = resolve(&names, &ColumnMap::default()).unwrap();
            assert_eq!(r.index, [6, 5, 4, 3, 2, 1], "{header:?}");
            assert_eq!(r.time, Some(0));
            // `Acc_X` is `acc_x` without regard to case: no note for it.
            let noted = r.notes[0].contains(&format!("'{}' as acc_x", header[0]));
            assert_eq!(noted, header[0] != "Acc_X", "{header:?} {:?}", r.notes);
        }
    }

    #[test]
    fn units_in_brackets_and_last_words_are_hints() {
        let r = resolve(
            &h(&[
                "time [ms]",
                "acc_x [m/s^2]",
                "acc_y [m/s^2]",
                "acc_z [m/s²]",
                "gyr_x (deg/s)",
                "gyr_y (deg/s)",
                "gyr_z (deg/s)",
            ]),
            &ColumnMap::default(),
        )
        .unwrap();
        assert_eq!(r.acc_unit, Some(AccUnit::MetersPerSecond2));
        assert_eq!(r.gyro_unit, Some(GyroUnit::DegPerS));
        assert_eq!(r.time_to_s, 1e-3);
        let r = resolve(
            &h(&[
                "acc_x_mg",
                "acc_y_mg",
                "acc_z_mg",
                "gyro_x_rad/s",
                "gyro_y_rad/s",
                "gyro_z_rad/s",
            ]),
            &ColumnMap::default(),
        )
        .unwrap();
        assert_eq!(
            (r.acc_unit, r.gyro_unit),
            (Some(AccUnit::MilliG), Some(GyroUnit::RadPerS))
        );
        let err = resolve(
            &h(&["ax [g]", "ay [g]", "az [mg]", "gx", "gy", "gz"]),
            &ColumnMap::default(),
        )
        .unwrap_err();
        assert!(
            err.contains("'ay [g]'") && err.contains("'az [mg]'"),
            "{err}"
        );
    }

    #[test]
    fn two_candidates_for_one_role_are_named() {
        let err = resolve(
            &h(&["ax", "AccX", "ay", "az", "gx", "gy", "gz"]),
            &ColumnMap::default(),
        )
        .unwrap_err();
        assert!(
            err.contains("'ax'") && err.contains("'AccX'") && err.contains("--columns acc_x="),
            "{err}"
        );
        // The canonical name wins over an alias: old files keep working.
        let r = resolve(
            &h(&["acc_x", "ax", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z"]),
            &ColumnMap::default(),
        )
        .unwrap();
        assert_eq!(r.index[0], 0);
    }

    #[test]
    fn missing_columns_list_what_was_found_and_columns_names_any() {
        let names = h(&["t", "A1", "A2", "A3", "R1", "R2", "R3"]);
        let err = resolve(&names, &ColumnMap::default()).unwrap_err();
        assert!(err.contains("'A1', 'A2'") && err.contains("acc_x"), "{err}");
        let map =
            ColumnMap::parse("acc_x=A1,acc_y=A2,acc_z=A3,gyr_x=R1,gyr_y=R2,gyr_z=R3").unwrap();
        let r = resolve(&names, &map).unwrap();
        assert_eq!((r.index, r.time), ([1, 2, 3, 4, 5, 6], Some(0)));
        assert!(ColumnMap::parse("acc=A1").is_err());
        assert!(ColumnMap::parse("acc_x").is_err());
        let err = resolve(&names, &ColumnMap::parse("acc_x=nope").unwrap()).unwrap_err();
        assert!(err.contains("'nope'") && err.contains("'A1'"), "{err}");
    }
}
