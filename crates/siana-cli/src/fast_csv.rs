//! Fast path of the CSV reader ([`input::parse_csv`](crate::input::parse_csv))
//! for the plain files the device and the simulator write: no quotes, one
//! record per line, decimal numbers. It returns `None` at the first thing it
//! does not handle exactly like the csv crate (a quote, a lone `\r`, a
//! field count that differs from the header's, a number it cannot parse),
//! and the caller then reads the file with the csv crate, which gives the
//! same numbers or the error message naming line and column. So it
//! changes no result, only the time: reading was a third of `siana
//! analyze` after the filter was made fast.

/// Exact powers of ten (10^22 is the largest exact f64 power of ten).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// A plain decimal `[+-]digits[.digits]` with at most 19 digits whose
/// integer mantissa is below 2^53 and with at most 22 decimals: then
/// `mantissa / 10^decimals` is one correctly rounded division of two
/// exact numbers, i.e. the correctly rounded value that `str::parse`
/// returns (Clinger 1990, "How to read floating point numbers
/// accurately"; Rust's parser takes the same fast path). Anything else:
/// `None`.
pub fn decimal(b: &[u8]) -> Option<f64> {
    let (negative, digits) = match b.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, b),
    };
    if digits.len() > 20 {
        return None;
    }
    // At most 19 digits (and one point): the mantissa fits in a u64.
    let mut mantissa: u64 = 0;
    let mut point = digits.len();
    for (i, &c) in digits.iter().enumerate() {
        let d = c.wrapping_sub(b'0');
        if d < 10 {
            mantissa = mantissa * 10 + u64::from(d);
        } else if c == b'.' && point == digits.len() {
            point = i;
        } else {
            return None;
        }
    }
    let count = digits.len() - usize::from(point < digits.len());
    let decimals = digits.len().saturating_sub(point + 1);
    if count == 0 || count > 19 || mantissa >= 1 << 53 || decimals >= POW10.len() {
        return None;
    }
    let v = mantissa as f64 / POW10[decimals];
    Some(if negative { -v } else { v })
}

/// Parses the records after the header (`body`, which starts at a line
/// start) into rows of the `columns` wanted (indices into each record of
/// `width` fields); `None` to let the csv crate do it. One pass over the
/// bytes, each field parsed where it lies.
pub fn records<const K: usize>(
    body: &str,
    width: usize,
    columns: [usize; K],
) -> Option<Vec<[f64; K]>> {
    let bytes = body.as_bytes();
    let n = bytes.len();
    // For each field of a record, the bit set of the row slots it fills.
    let mut slots = vec![0u32; width];
    for (slot, &c) in columns.iter().enumerate() {
        *slots.get_mut(c)? |= 1 << slot;
    }
    let mut rows = Vec::with_capacity(n / 48);
    let mut pos = 0;
    while pos < n {
        // csv skips empty lines and, with comment(b'#'), lines starting with '#'.
        match bytes[pos] {
            b'\n' => {
                pos += 1;
                continue;
            }
            b'\r' if bytes.get(pos + 1) == Some(&b'\n') => {
                pos += 2;
                continue;
            }
            b'#' => {
                while pos < n && bytes[pos] != b'\n' {
                    pos += 1;
                }
                continue;
            }
            _ => {}
        }
        let mut row = [0.0; K];
        let mut field = 0;
        loop {
            let start = pos;
            while pos < n && !matches!(bytes[pos], b',' | b'\n' | b'\r' | b'"') {
                pos += 1;
            }
            let end = pos;
            let at_line_end = match bytes.get(pos) {
                None => true,
                Some(b'\n') => true,
                Some(b'\r') if bytes.get(pos + 1) == Some(&b'\n') => {
                    pos += 1;
                    true
                }
                Some(b',') => false,
                // A quote, or a lone '\r' (a record terminator to csv).
                _ => return None,
            };
            pos += 1;
            let mask = slots.get(field).copied().unwrap_or(0);
            if mask != 0 {
                let f = bytes[start..end].trim_ascii();
                let v = match decimal(f) {
                    Some(x) => x,
                    None => {
                        let x: f64 = std::str::from_utf8(f).ok()?.parse().ok()?;
                        if !x.is_finite() {
                            return None;
                        }
                        x
                    }
                };
                for (i, slot) in row.iter_mut().enumerate() {
                    if mask & (1 << i) != 0 {
                        *slot = v;
                    }
                }
            }
            field += 1;
            if at_line_end {
                break;
            }
        }
        if field != width {
            return None;
        }
        rows.push(row);
    }
    Some(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_parse_bit_for_bit_like_the_standard_parser() {
        // The simulator's and the device's formats, signs, no integer or
        // fraction part, 17 significant digits, and 0.1 (not exact in
        // binary: the division must round like the parser).
        for s in [
            "0.002500",
            "-187.000000",
            "-1016",
            "+5",
            "1.",
            ".5",
            "-0.000000",
            "0.1",
            "9.80665",
            "1234567.891234567",
            "0.3000000000000000",
            "9007199254740991",
        ] {
            let want: f64 = s.parse().unwrap();
            let got = decimal(s.as_bytes());
            assert_eq!(got.map(f64::to_bits), Some(want.to_bits()), "{s}");
        }
        // Left to the standard parser: exponents, too many digits, words.
        for s in [
            "1e3",
            "9007199254740993",
            "12345678901234567890",
            "nan",
            "inf",
            "",
            "-",
            ".",
            "1.2.3",
            "1,5",
        ] {
            assert_eq!(decimal(s.as_bytes()), None, "{s}");
        }
    }

    #[test]
    fn irregular_files_are_left_to_the_csv_crate() {
        assert_eq!(
            records("1,2\n3,4\n", 2, [1, 0]),
            Some(vec![[2.0, 1.0], [4.0, 3.0]])
        );
        // Comments, blank lines, CRLF and padded fields are handled here.
        assert_eq!(records("# c\n\n 1 ,2\r\n", 2, [0]), Some(vec![[1.0]]));
        assert_eq!(records("1,2\n3\n", 2, [0]), None);
        assert_eq!(records("\"1\",2\n", 2, [0]), None);
        assert_eq!(records("1,2\r3,4\n", 2, [0]), None);
        assert_eq!(records("1,x\n", 2, [1]), None);
        assert_eq!(records("1,inf\n", 2, [1]), None);
    }
}
