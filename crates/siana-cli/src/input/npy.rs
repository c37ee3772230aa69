//! NumPy `.npy` input: an `(n, 6)` array of `acc_x … gyr_z`, or `(n, 7)`
//! with `time_s` first, as `int16`, `int32`, `float32` or `float64`, in
//! either byte order and in C or Fortran order. The numbers are in the
//! input units and axes, exactly as the CSV columns of the same names:
//! the preset and the unit, axis and rate flags apply unchanged.
//!
//! The header is parsed by `npyz` (the maintained successor of `npy`);
//! the data are then decoded here in 64 KiB chunks, a fixed-width
//! `from_le_bytes`/`from_be_bytes` per element straight into the
//! recording's vectors (npyz's per-element reader costs ≈ 60 instructions
//! an element, this ≈ 10), with no text and no per-sample parsing.

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use npyz::{DType, Endianness, NpyFile, Order, TypeChar};

use super::reader::RawRecording;
use crate::error::UsageError;

/// Whether `path` names a NumPy file (by its extension, any case).
pub fn is_npy(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"))
}

/// Reads the `.npy` file at `path` (see the module docs).
pub fn read_npy(path: &Path) -> Result<RawRecording, UsageError> {
    let name = path.display().to_string();
    let file = File::open(path).map_err(|e| UsageError(format!("{name}: cannot read: {e}")))?;
    // A buffer for the header's small reads, smaller than the data's
    // chunks: once it is drained, `BufReader` hands those straight to the
    // file instead of copying every byte through itself.
    parse_npy(BufReader::with_capacity(1 << 12, file), &name)
}

/// Parses `.npy` bytes from `input`; `name` is used in messages.
pub fn parse_npy<R: Read>(input: R, name: &str) -> Result<RawRecording, UsageError> {
    let npy = NpyFile::new(input).map_err(|e| {
        UsageError(format!(
            "{name}: not a readable NumPy .npy file ({e}); save it with numpy.save"
        ))
    })?;
    let (rows, cols) = match *npy.shape() {
        [rows, cols @ (6 | 7)] => (rows, cols as usize),
        ref shape => {
            return Err(UsageError(format!(
                "{name}: the array has shape {shape:?}; give (n, 6) with the columns acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z, or (n, 7) with time_s first"
            )))
        }
    };
    let rows = usize::try_from(rows)
        .map_err(|_| UsageError(format!("{name}: {rows} rows do not fit in memory")))?;
    if rows == 0 {
        return Err(UsageError(format!(
            "{name}: the array has no rows (was the recording stopped at once, or cut?)"
        )));
    }
    let fortran = npy.order() == Order::Fortran;
    let DType::Plain(dtype) = npy.dtype() else {
        return Err(UsageError(format!(
            "{name}: the array is a structured array ({}); give a plain (n, 6) or (n, 7) number array",
            npy.dtype().descr()
        )));
    };
    let big = dtype.endianness() == Endianness::Big;
    let width = dtype.size_field() as usize;
    let integer = dtype.type_char() == TypeChar::Int;
    // One `fill` per element type, each with its decoder inlined (through
    // a function pointer the call per element cost more than the decoding).
    macro_rules! fill {
        ($decode:expr) => {
            Filler::new(rows, cols, fortran).fill(npy.into_inner(), width, $decode, name, integer)
        };
    }
    match (dtype.type_char(), dtype.size_field(), big) {
        (TypeChar::Float, 8, false) => {
            fill!(|b: &[u8]| f64::from_le_bytes(b[..8].try_into().unwrap_or_default()))
        }
        (TypeChar::Float, 8, true) => {
            fill!(|b: &[u8]| f64::from_be_bytes(b[..8].try_into().unwrap_or_default()))
        }
        (TypeChar::Float, 4, false) => {
            fill!(|b: &[u8]| f32::from_le_bytes(b[..4].try_into().unwrap_or_default()).into())
        }
        (TypeChar::Float, 4, true) => {
            fill!(|b: &[u8]| f32::from_be_bytes(b[..4].try_into().unwrap_or_default()).into())
        }
        (TypeChar::Int, 4, false) => {
            fill!(|b: &[u8]| i32::from_le_bytes(b[..4].try_into().unwrap_or_default()).into())
        }
        (TypeChar::Int, 4, true) => {
            fill!(|b: &[u8]| i32::from_be_bytes(b[..4].try_into().unwrap_or_default()).into())
        }
        (TypeChar::Int, 2, false) => {
            fill!(|b: &[u8]| i16::from_le_bytes(b[..2].try_into().unwrap_or_default()).into())
        }
        (TypeChar::Int, 2, true) => {
            fill!(|b: &[u8]| i16::from_be_bytes(b[..2].try_into().unwrap_or_default()).into())
        }
        _ => Err(UsageError(format!(
            "{name}: the array's type is {dtype}; give int16, int32, float32 or float64"
        ))),
    }
}

/// Writes each decoded element to its place in the recording.
struct Filler {
    rows: usize,
    cols: usize,
    fortran: bool,
    rec: RawRecording,
    time_s: Vec<f64>,
}

impl Filler {
    fn new(rows: usize, cols: usize, fortran: bool) -> Self {
        Filler {
            rows,
            cols,
            fortran,
            rec: RawRecording {
                acc: vec![[0.0; 3]; rows],
                gyr: vec![[0.0; 3]; rows],
                time_s: None,
                // No lines in a binary file: messages name sample numbers
                // as "line" counted from 1.
                first_line: 1,
                // No header: the units are the preset's and the flags'.
                header: None,
            },
            time_s: if cols == 7 {
                vec![0.0; rows]
            } else {
                Vec::new()
            },
        }
    }

    /// `decode` reads one element from the first bytes of a slice of its
    /// width (its `unwrap_or_default` never applies: the slice always has
    /// the width).
    fn fill<R: Read>(
        mut self,
        mut input: R,
        width: usize,
        decode: impl Fn(&[u8]) -> f64,
        name: &str,
        integer: bool,
    ) -> Result<RawRecording, UsageError> {
        let (rows, cols) = (self.rows, self.cols);
        if integer && cols == 7 {
            return Err(UsageError(format!(
                "{name}: an (n, 7) array has time_s first and must be float32 or float64, not an integer type"
            )));
        }
        let offset = cols - 6;
        let total = rows * cols;
        // Fills `buf` from the file, `k` the first element it holds: a cut
        // file is an error that says so.
        let fill = |input: &mut _, buf: &mut [u8], k: usize| -> Result<(), UsageError> {
            let want = buf.len();
            let got = read_full(input, buf).map_err(|e| {
                UsageError(format!("{name}: cannot read element {k} of {total}: {e}"))
            })?;
            if got < want {
                return Err(UsageError(format!(
                    "{name}: the file holds {} of the {total} elements its header announces (is the file cut?)",
                    k + got / width
                )));
            }
            Ok(())
        };
        if !self.fortran {
            // C order: whole rows per chunk, a sample at a time.
            let row_bytes = width * cols;
            let mut chunk = vec![0u8; ((1 << 16) / row_bytes).max(1) * row_bytes];
            let mut row = 0usize;
            while row < rows {
                let k = row * cols;
                let want = chunk.len().min((rows - row) * row_bytes);
                fill(&mut input, &mut chunk[..want], k)?;
                for bytes in chunk[..want].chunks_exact(row_bytes) {
                    let v = |c: usize| decode(&bytes[(offset + c) * width..]);
                    if offset == 1 {
                        self.time_s[row] = decode(bytes);
                    }
                    self.rec.acc[row] = [v(0), v(1), v(2)];
                    self.rec.gyr[row] = [v(3), v(4), v(5)];
                    row += 1;
                }
            }
            if cols == 7 {
                self.rec.time_s = Some(self.time_s);
            }
            return Ok(self.rec);
        }
        let mut chunk = vec![0u8; (1 << 16) / width * width];
        let mut k = 0usize;
        // The element's place, stepped along the file's order (no division
        // per element).
        let (mut row, mut col) = (0usize, 0usize);
        while k < total {
            let want = chunk.len().min((total - k) * width);
            fill(&mut input, &mut chunk[..want], k)?;
            for bytes in chunk[..want].chunks_exact(width) {
                let value = decode(bytes);
                match col.checked_sub(offset) {
                    None => self.time_s[row] = value,
                    Some(c @ 0..=2) => self.rec.acc[row][c] = value,
                    Some(c) => self.rec.gyr[row][c - 3] = value,
                }
                k += 1;
                if self.fortran {
                    row += 1;
                    if row == rows {
                        (row, col) = (0, col + 1);
                    }
                } else {
                    col += 1;
                    if col == cols {
                        (row, col) = (row + 1, 0);
                    }
                }
            }
        }
        if cols == 7 {
            self.rec.time_s = Some(self.time_s);
        }
        Ok(self.rec)
    }
}

/// Reads until `buf` is full or the input ends; the bytes read.
fn read_full<R: Read>(input: &mut R, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match input.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An `.npy` file as numpy.save writes it (format 1.0): `descr`,
    /// `fortran_order` and `shape`, padded to a multiple of 64 bytes.
    fn npy(descr: &str, fortran: bool, shape: (usize, usize), data: &[u8]) -> Vec<u8> {
        let mut header = format!(
            "{{'descr': '{descr}', 'fortran_order': {}, 'shape': ({}, {}), }}",
            if fortran { "True" } else { "False" },
            shape.0,
            shape.1
        );
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(data);
        out
    }

    #[test]
    fn float_c_and_fortran_orders_and_both_byte_orders_read_the_same() {
        // Two rows: 1..6 and 11..16.
        let c: Vec<f64> = (1..=6).chain(11..=16).map(f64::from).collect();
        let f: Vec<f64> = (0..12).map(|k| c[(k % 2) * 6 + k / 2]).collect();
        let le = |v: &[f64]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<_>>();
        let be = |v: &[f64]| v.iter().flat_map(|x| x.to_be_bytes()).collect::<Vec<_>>();
        for bytes in [
            npy("<f8", false, (2, 6), &le(&c)),
            npy(">f8", false, (2, 6), &be(&c)),
            npy("<f8", true, (2, 6), &le(&f)),
        ] {
            let rec = parse_npy(&bytes[..], "t.npy").unwrap();
            assert_eq!(rec.acc, vec![[1.0, 2.0, 3.0], [11.0, 12.0, 13.0]]);
            assert_eq!(rec.gyr, vec![[4.0, 5.0, 6.0], [14.0, 15.0, 16.0]]);
            assert!(rec.time_s.is_none());
        }
    }

    #[test]
    fn integers_and_float32_convert_exactly_and_time_comes_first() {
        let v: Vec<i16> = vec![-32768, 2, 3, 4, 5, 32767];
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        let rec = parse_npy(&npy("<i2", false, (1, 6), &bytes)[..], "t.npy").unwrap();
        assert_eq!(rec.acc, vec![[-32768.0, 2.0, 3.0]]);
        assert_eq!(rec.gyr, vec![[4.0, 5.0, 32767.0]]);
        let v: Vec<f32> = vec![0.005, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0];
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_be_bytes()).collect();
        let rec = parse_npy(&npy(">f4", false, (1, 7), &bytes)[..], "t.npy").unwrap();
        assert_eq!(rec.time_s, Some(vec![f64::from(0.005f32)]));
        assert_eq!(rec.acc, vec![[1.5, 2.0, 3.0]]);
        assert_eq!(rec.gyr, vec![[4.0, 5.0, 6.0]]);
    }

    #[test]
    fn wrong_shapes_types_and_cut_files_are_refused_with_the_reason() {
        let err = |b: Vec<u8>| parse_npy(&b[..], "t.npy").unwrap_err().0;
        let zeros = vec![0u8; 8 * 12];
        assert!(err(npy("<f8", false, (2, 5), &zeros)).contains("shape [2, 5]"));
        assert!(err(npy("|u1", false, (2, 6), &zeros)).contains("type is |u1"));
        assert!(err(npy("<f8", false, (2, 6), &zeros[..50])).contains("is the file cut"));
        assert!(err(npy("<i4", false, (1, 7), &zeros[..28])).contains("time_s first"));
        assert!(err(npy("<f8", false, (0, 6), &[])).contains("no rows"));
        assert!(err(b"time_s,acc_x\n".to_vec()).contains("not a readable NumPy"));
    }
}
