//! Fast exact parsing of plain decimals, the numbers the device and the
//! simulator write: the CSV readers ([`input::reader`](crate::input::reader)
//! and `siana analyze --stream`) try [`decimal`] first and fall back to
//! `str::parse` for anything else (exponents, long mantissas, `inf`, …), so
//! it changes no result, only the time (number parsing was most of the
//! reader's cost).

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
}
