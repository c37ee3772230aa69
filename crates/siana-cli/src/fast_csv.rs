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
    // At most 19 digits (and one point): the mantissa fits in a u64. Twenty
    // digits (no point) overflow it; wrapping, as the count refuses them
    // below (an overflow would panic in a debug build).
    let mut mantissa: u64 = 0;
    let mut point = digits.len();
    for (i, &c) in digits.iter().enumerate() {
        let d = c.wrapping_sub(b'0');
        if d < 10 {
            mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(d));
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

/// The field of `line` that starts at `start` and ends at the next
/// `delimiter` (or the line's end), read as [`decimal`] reads it with its
/// ASCII whitespace trimmed, in one pass over its bytes: the value and the
/// index where the field ends (the delimiter's, or the line's length).
/// `None` exactly where `decimal(field.trim_ascii())` is `None`, and for a
/// delimiter that can be part of a number (a digit, a sign or a point:
/// left to the general path).
#[inline]
pub fn field(line: &[u8], start: usize, delimiter: u8) -> Option<(f64, usize)> {
    if delimiter.is_ascii_digit() || matches!(delimiter, b'.' | b'+' | b'-') {
        return None;
    }
    let len = line.len();
    let mut i = start;
    while i < len && line[i] != delimiter && line[i].is_ascii_whitespace() {
        i += 1;
    }
    let negative = match line.get(i) {
        Some(b'-') => {
            i += 1;
            true
        }
        Some(b'+') => {
            i += 1;
            false
        }
        _ => false,
    };
    let (mut mantissa, mut count, mut decimals) = (0u64, 0usize, 0usize);
    (mantissa, count, i) = digits(line, i, mantissa, count);
    if line.get(i) == Some(&b'.') {
        let before = count;
        (mantissa, count, i) = digits(line, i + 1, mantissa, count);
        decimals = count - before;
    }
    while i < len && line[i] != delimiter {
        if !line[i].is_ascii_whitespace() {
            return None;
        }
        i += 1;
    }
    // At most 19 digits: the mantissa then fits in a u64 (with more it
    // wrapped, and is refused here).
    if count == 0 || count > 19 || mantissa >= 1 << 53 || decimals >= POW10.len() {
        return None;
    }
    let v = mantissa as f64 / POW10[decimals];
    Some((if negative { -v } else { v }, i))
}

/// Bytes past a line's end that [`fixed_row`] may load (one load of eight
/// digits): the caller's slice holds the line and at least this many bytes
/// after it, the first not a digit, the others anything (no run of digits
/// passes the first, so they never count).
pub const PAD: usize = 8;

/// A sample line in the column layout its header gave (`slot_of`: for each
/// field in order, which of the seven values it is, six columns then the
/// time, or `None` for a column not read), parsed in one pass in that
/// order with no per-field search: each wanted field must be
/// `[-]digits[.digits]` with at most 7 digits before and 7 after the point
/// (so the mantissa is exact, below 10^14 < 2^53) and nothing else, the
/// fields split by `delimiter` alone (no spaces, no quotes). The text is
/// `bytes[..len]` (a line, or the rest of a buffer starting with one);
/// `bytes` holds at least [`PAD`] bytes more, which are loaded but never
/// read as part of the text, the first of them not a digit (a line end,
/// or a 0 the caller wrote after the bytes read; else `None`): every run
/// of digits then stops within the text. The values and the index where
/// the last field ends: whether the line ends there is the caller's to
/// check. Anything
/// else is `None`, and [`field`]'s line reader reads the line instead:
/// where this gives a value, it is that reader's, bit for bit (the same
/// mantissa over the same power of ten, one correctly rounded division),
/// so it changes no result, only the time. A delimiter that can be part of
/// a number (a digit, a sign or a point) must not be given (the caller
/// checks once per file).
///
/// A layout that reads every field ([`dense_slots`]) goes to
/// [`fixed_row_dense`]; callers that read many lines of one layout make
/// the slots once and call that directly.
#[inline]
pub fn fixed_row(
    bytes: &[u8],
    len: usize,
    delimiter: u8,
    slot_of: &[Option<usize>],
) -> Option<([f64; 7], usize)> {
    if let Some(slots) = dense_slots(slot_of) {
        return fixed_row_dense(bytes, len, delimiter, &slots);
    }
    if bytes.get(len).is_none_or(u8::is_ascii_digit) {
        return None;
    }
    let mut v = [0.0; 7];
    let mut i = 0;
    let last = slot_of.len().checked_sub(1)?;
    for (f, slot) in slot_of.iter().enumerate() {
        i = match *slot {
            Some(k) => {
                let (x, end, _) = fixed_number(bytes, i)?;
                *v.get_mut(k)? = x;
                end
            }
            None => skip_field(bytes, i, len, delimiter)?,
        };
        // A delimiter after every field but the last.
        if f < last {
            if i >= len || bytes.get(i) != Some(&delimiter) {
                return None;
            }
            i += 1;
        }
    }
    Some((v, i))
}

/// The slots of a layout that reads every one of its (at most seven)
/// fields: field f is value `slots[f]` ([`fixed_row`]'s `slot_of` with
/// no `None`, every slot below 7); `None` for any other layout.
pub fn dense_slots(slot_of: &[Option<usize>]) -> Option<DenseSlots> {
    if slot_of.is_empty() || slot_of.len() > 7 {
        return None;
    }
    let mut slots = [0; 7];
    for (s, k) in slots.iter_mut().zip(slot_of) {
        *s = (*k).filter(|&k| k < 7)?;
    }
    let packed = slots.iter().rev().fold(0u64, |p, &k| (p << 8) | k as u64);
    Some(DenseSlots {
        slots,
        len: slot_of.len(),
        packed,
    })
}

/// [`dense_slots`]: which value each field of a line is, every field read
/// (each below 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DenseSlots {
    slots: [usize; 7],
    len: usize,
    /// The slots one a byte, the first field's in the lowest: walked in a
    /// register by [`fixed_row_dense`] (no load of a slot from memory).
    packed: u64,
}

impl DenseSlots {
    /// The slots of the line's fields in order (at least one).
    pub fn as_slice(&self) -> &[usize] {
        self.slots.get(..self.len).unwrap_or(&[])
    }
}

/// [`fixed_row`] for a layout that reads every field (`slots`, from
/// [`dense_slots`]), the same values and end for every line: the fields
/// one after the other with no test of which are read, a delimiter
/// between them. A loop with fewer branches and live values than the
/// general one (which keeps its layout in memory and tests each field for
/// a `None`): 1,019 -> 975 instructions a sample for reading the
/// simulated 10-minute run (callgrind). The slots are below 7
/// ([`dense_slots`]), so a value is stored with no bounds check (in an
/// array of eight, at the slot masked to three bits: the slot itself),
/// and they are walked one a byte in a register (no slot loaded from
/// memory, fewer values spilled): 885 -> 866 instructions a sample.
/// Inlined into its caller's loop: a call returned the eight values
/// through memory, copied again by the caller, and saved and restored six
/// registers a line (issue 21, callgrind on the 10-minute run).
#[inline(always)]
pub fn fixed_row_dense(
    bytes: &[u8],
    len: usize,
    delimiter: u8,
    slots: &DenseSlots,
) -> Option<([f64; 7], usize)> {
    if bytes.get(len).is_none_or(u8::is_ascii_digit) {
        return None;
    }
    let mut v = [0.0; 8];
    let mut packed = slots.packed;
    let mut i = 0;
    for _ in 1..slots.len {
        let (x, end, after) = fixed_number(bytes, i)?;
        v[(packed & 7) as usize] = x;
        packed >>= 8;
        if end >= len || after != delimiter {
            return None;
        }
        i = end + 1;
    }
    let (x, end, _) = fixed_number(bytes, i)?;
    v[(packed & 7) as usize] = x;
    Some(([v[0], v[1], v[2], v[3], v[4], v[5], v[6]], end))
}

/// Bytes of the input [`fixed_number`] works on, from a field's start: a
/// sign, seven digits, a point (index 8 at most), eight bytes loaded from
/// the fraction's start (9..17) and the byte after the number (16 at
/// most), rounded up to whole eight-byte words.
const WINDOW: usize = 24;

/// `[-]digits[.digits]` from `start`, at most 7 digits on either side of
/// the point and at least one in all (the runs stop at the text's end, a
/// non-digit follows it: [`fixed_row`]): the value, the index after it and
/// the byte there (0 past the slice; whatever follows is the caller's to
/// check). A run of more than seven digits is `None` (before: read as its
/// first seven with the index at the eighth, a digit, which no caller
/// accepts after a field; the same lines are left to the other readers).
///
/// The [`WINDOW`] bytes from `start` are taken with one bounds check and
/// read at offsets the compiler sees are inside them (each run is at most
/// seven digits long), so the loads and table look-ups of a field need no
/// check of their own (issue 21: about 124 instructions a field before,
/// callgrind, a third of them bounds checks and their branches). A field
/// closer than that to the slice's end (once a chunk of the input, the
/// last line) is copied into a window padded with zeros (not digits), so
/// its runs stop where they stopped before.
#[inline(always)]
fn fixed_number(b: &[u8], start: usize) -> Option<(f64, usize, u8)> {
    let (v, n, after) = match b
        .get(start..start.wrapping_add(WINDOW))
        .and_then(|w| <&[u8; WINDOW]>::try_from(w).ok())
    {
        Some(w) => number_in(w)?,
        None => number_near_end(b, start)?,
    };
    Some((v, start + n, after))
}

/// [`fixed_number`] for a field with fewer than [`WINDOW`] bytes left in
/// the slice: those bytes, then zeros.
#[cold]
#[inline(never)]
fn number_near_end(b: &[u8], start: usize) -> Option<(f64, usize, u8)> {
    let rest = b.get(start..).unwrap_or(&[]);
    let mut w = [0u8; WINDOW];
    for (x, &c) in w.iter_mut().zip(rest) {
        *x = c;
    }
    number_in(&w)
}

/// [`fixed_number`] on its window: the value, the length of the number in
/// bytes and the byte after it.
#[inline(always)]
fn number_in(w: &[u8; WINDOW]) -> Option<(f64, usize, u8)> {
    // A '-' in the padding (`start == len`) starts a run past the text:
    // the index then passes `len`, which no caller accepts.
    let negative = w[0] == b'-';
    let mut i = usize::from(negative);
    let x = word(w, i);
    let n_int = leading_digits(x) as usize;
    if n_int >= 8 {
        return None;
    }
    i += n_int;
    // The number scaled to seven decimals, `int * 10^7 + frac * 10^(7 -
    // n_frac)`: below 10^14 < 2^53, exact as an i64 and as an f64, and its
    // quotient by 10^7 (exact too) is the same real number as the
    // mantissa's by 10^n_frac, so the one correctly rounded division gives
    // the same f64 (Clinger's fast path either way). The fraction's digits
    // are then read in place, their bytes after the run zeroed and a zero
    // digit put before them (n_frac < 8: its top byte is free), the form
    // the compiler folds into one multiplication as it does the integer
    // part's shift, and there is no power of ten to look up: 902 -> 885
    // instructions a sample (callgrind, the 10-minute run).
    let mut scaled = top_digits(x, n_int) * 10_000_000;
    let mut n_frac = 0;
    // A point at `len` (a caller's padding) starts a run past the text:
    // the index then passes `len`, which no caller accepts.
    if w[i] == b'.' {
        let y = word(w, i + 1);
        n_frac = leading_digits(y) as usize;
        if n_frac >= 8 {
            return None;
        }
        scaled += eight_digits((y & LOW_BYTES[n_frac]) << 8);
        i += 1 + n_frac;
    }
    // No digit at all ("", "-", "."): not a number.
    if n_int == 0 && n_frac == 0 {
        return None;
    }
    // The sign set by its bit (v >= 0: the same as -v).
    let v = scaled as i64 as f64 / 1e7;
    // At most 16 (a sign, seven digits, a point, seven digits).
    let after = w.get(i).copied().unwrap_or(0);
    Some((
        f64::from_bits(v.to_bits() | (u64::from(negative) << 63)),
        i,
        after,
    ))
}

/// Masks of the lowest `n` bytes of a word, `n < 8`.
const LOW_BYTES: [u64; 8] = [
    0,
    0xff,
    0xffff,
    0xff_ffff,
    0xffff_ffff,
    0xff_ffff_ffff,
    0xffff_ffff_ffff,
    0xff_ffff_ffff_ffff,
];

/// The eight bytes of `w` from `i` (at most 9 here: never past the
/// window; spaces, not digits, if it were), each minus '0'.
#[inline(always)]
fn word(w: &[u8; WINDOW], i: usize) -> u64 {
    let chunk = w
        .get(i..i + 8)
        .and_then(|c| <[u8; 8]>::try_from(c).ok())
        .unwrap_or([b' '; 8]);
    u64::from_le_bytes(chunk) ^ 0x3030_3030_3030_3030
}

/// The number of the first `n < 8` digit values of `x` (each byte minus
/// '0', the first in the lowest byte; none: 0): moved to the top bytes,
/// zeros below (leading zero digits), in two shifts (one of 64 bits would
/// overflow), then converted as eight.
#[inline(always)]
fn top_digits(x: u64, n: usize) -> u64 {
    let shift = 8 * (7 - (n & 7)) as u32;
    eight_digits((x << shift) << 8)
}

/// A field not read: the index of the delimiter (or `len`, or a line end,
/// which the caller then finds where it wants a delimiter) that ends it,
/// `None` for a byte beyond ASCII in it (the general reader's UTF-8 check
/// decides about those).
#[inline]
fn skip_field(b: &[u8], mut i: usize, len: usize, delimiter: u8) -> Option<usize> {
    while i < len {
        let c = *b.get(i)?;
        if c == delimiter || c == b'\n' || c == b'\r' {
            break;
        }
        if !c.is_ascii() {
            return None;
        }
        i += 1;
    }
    Some(i)
}

/// Exact powers of ten as integers, for appending `n <= 8` digits.
const POW10_U64: [u64; 9] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
];

/// The run of digits from `i`: the mantissa extended by them (wrapping),
/// the digit count so far, and the index after the run.
///
/// Eight bytes at a time while eight are left in the line (SWAR, as
/// fast_float does: one load finds how many of them lead with digits and
/// converts those with three multiplications), then byte by byte. A byte
/// loop cost about 6 instructions per digit under callgrind, most of the
/// reader's ~200 instructions per field on the simulator's `-187.000000`.
#[inline]
fn digits(line: &[u8], mut i: usize, mut mantissa: u64, mut count: usize) -> (u64, usize, usize) {
    while let Some(chunk) = line.get(i..i + 8) {
        let Ok(bytes) = <[u8; 8]>::try_from(chunk) else {
            break;
        };
        // Each byte minus '0' (xor is the same for digits): a digit is a byte < 10.
        let x = u64::from_le_bytes(bytes) ^ 0x3030_3030_3030_3030;
        let n = leading_digits(x) as usize;
        if n == 0 {
            return (mantissa, count, i);
        }
        // The n leading digits, moved to the top bytes: the bytes below are
        // zeros, i.e. leading zero digits of an eight-digit number.
        let v = x << (8 * (8 - n));
        mantissa = mantissa
            .wrapping_mul(POW10_U64[n])
            .wrapping_add(eight_digits(v));
        count += n;
        i += n;
        if n < 8 {
            return (mantissa, count, i);
        }
    }
    while let Some(&c) = line.get(i) {
        let d = c.wrapping_sub(b'0');
        if d >= 10 {
            break;
        }
        mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(d));
        count += 1;
        i += 1;
    }
    (mantissa, count, i)
}

/// How many of the eight bytes of `x` (each byte minus '0', the first
/// in the lowest: a digit is a byte below 10) lead with digits, 8 when all
/// are. A byte's high bit after adding 0x76 marks it as not a digit
/// (10..=0x7f reach 0x80, those above have it already: the `| x`). The
/// add may carry out of a byte of 0x8a or more into the next, which can
/// then look like a non-digit wrongly — but only above a byte that is not
/// a digit already, and only the lowest marked byte is read: below it
/// every byte is a digit (at most 0x7f after the add, no carry). One AND
/// and its constant fewer than masking each byte to 7 bits first (which
/// stops every carry): 2 instructions a run, 28 a line of the simulator's
/// seven fields (callgrind).
#[inline(always)]
fn leading_digits(x: u64) -> u32 {
    ((x.wrapping_add(0x7676_7676_7676_7676) | x) & 0x8080_8080_8080_8080).trailing_zeros() / 8
}

/// The number of eight digit values, one a byte, the first (most
/// significant) in the lowest byte (Lemire, "Fast number parsing", 2020).
#[inline]
fn eight_digits(v: u64) -> u64 {
    const MASK: u64 = 0x0000_00ff_0000_00ff;
    const MUL1: u64 = 100 + (1_000_000 << 32);
    const MUL2: u64 = 1 + (10_000 << 32);
    let v = v.wrapping_mul(10).wrapping_add(v >> 8);
    ((v & MASK)
        .wrapping_mul(MUL1)
        .wrapping_add(((v >> 16) & MASK).wrapping_mul(MUL2)))
        >> 32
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

    /// `leading_digits` counts the leading digits of eight bytes as a
    /// byte loop does: every byte value at every position behind digits,
    /// with every byte value after it (the carries of the add), and a
    /// seeded random walk over digits and bytes from 0x80 up.
    #[test]
    fn leading_digits_counts_as_a_byte_loop() {
        let naive = |b: [u8; 8]| b.iter().take_while(|c| c.is_ascii_digit()).count() as u32;
        let of = |b: [u8; 8]| leading_digits(u64::from_le_bytes(b) ^ 0x3030_3030_3030_3030);
        for p in 0..8 {
            for c in 0..=255u8 {
                for after in [b'0', b'9', 0x00, 0x7f, 0x80, 0xff, c] {
                    let mut b = [b'7'; 8];
                    b[p] = c;
                    b[p + 1..].iter_mut().for_each(|x| *x = after);
                    assert_eq!(of(b), naive(b), "{b:?}");
                }
            }
        }
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let b = state.to_le_bytes().map(|r| match r % 4 {
                0 => 0x80 | r,
                _ => b'0' + r % 10,
            });
            assert_eq!(of(b), naive(b), "{b:?}");
        }
        assert_eq!(of(*b"12345678"), 8);
    }

    /// `fixed_number` reads every `[-]digits[.digits]` of at most seven
    /// digits either side of the point as `str::parse` does, bit for bit,
    /// with the index after it and the byte there, and leaves longer runs:
    /// seeded random decimals of every length (0 to 9 digits either side,
    /// with and without a point and a sign), followed by a delimiter, a
    /// line end or a 0 and then random digits, placed from 0 to 30 bytes
    /// before the slice's end (the window's path and the one near the end).
    #[test]
    fn fixed_numbers_parse_bit_for_bit_like_the_standard_parser() {
        let mut state = 0x6a09_e667_f3bc_c909_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let digits = |n: u64, next: &mut dyn FnMut() -> u64| {
            (0..n)
                .map(|_| char::from(b'0' + (next() % 10) as u8))
                .collect::<String>()
        };
        let (mut read, mut left) = (0, 0);
        for _ in 0..300_000 {
            let sign = if next() % 2 == 0 { "-" } else { "" };
            let int = digits(next() % 10, &mut next);
            let frac = match next() % 3 {
                0 => None,
                _ => Some(digits(next() % 10, &mut next)),
            };
            let number = match &frac {
                Some(f) => format!("{sign}{int}.{f}"),
                None => format!("{sign}{int}"),
            };
            let end_byte = [b',', b';', b'\t', b'\n', b'\r', 0][(next() % 6) as usize];
            let mut bytes = number.clone().into_bytes();
            bytes.push(end_byte);
            let tail = next() % 31;
            bytes.extend(digits(tail, &mut next).bytes());
            let n_frac = frac.as_ref().map_or(0, String::len);
            let got = fixed_number(&bytes, 0);
            if int.len() > 7 || n_frac > 7 {
                assert_eq!(got, None, "{number}");
                left += 1;
                continue;
            }
            let want = number.parse::<f64>().ok();
            match (got, want) {
                (Some((v, end, after)), Some(w)) => {
                    assert_eq!(v.to_bits(), w.to_bits(), "{number}");
                    assert_eq!((end, after), (number.len(), end_byte), "{number}");
                    read += 1;
                }
                // No digit at all: "", "-", ".", "-.".
                (None, None) => assert!(int.is_empty() && n_frac == 0, "{number}"),
                (got, want) => panic!("{number}: {got:?} but the parser {want:?}"),
            }
        }
        // Both kinds of case were drawn often.
        assert!(read > 100_000 && left > 50_000, "{read} {left}");
    }

    /// `field` is `decimal` of the trimmed field, on every string of a
    /// seeded random walk over the bytes that matter (digits, signs,
    /// points, spaces, tabs, the delimiters, a byte beyond ASCII, 'e'),
    /// with the field at the start, in the middle and at the end of a line.
    #[test]
    fn a_field_reads_as_decimal_of_the_trimmed_field() {
        let alphabet = b"0123456789012345678901234567890123456789-+..  \t,;e\xc3";
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let fixed: [&[u8]; 8] = [
            b"12345678",
            b" -123456789.12345678 ",
            b"9007199254740991",
            b"9007199254740993",
            b"1234567890123456789",
            b"12345678901234567890",
            b"0.00000000000000000001",
            b"-187.000000",
        ];
        let random = (0..200_000).map(|_| {
            let n = (next() % 32) as usize;
            (0..n)
                .map(|_| alphabet[(next() % alphabet.len() as u64) as usize])
                .collect::<Vec<u8>>()
        });
        let cases: Vec<Vec<u8>> = fixed.iter().map(|s| s.to_vec()).chain(random).collect();
        for s in cases {
            for delimiter in [b',', b';', b'\t'] {
                let end = s.iter().position(|&c| c == delimiter).unwrap_or(s.len());
                let want = decimal(s[..end].trim_ascii());
                let got = field(&s, 0, delimiter);
                assert_eq!(
                    got.map(|(v, _)| v.to_bits()),
                    want.map(f64::to_bits),
                    "{s:?}"
                );
                if let Some((_, e)) = got {
                    assert_eq!(e, end, "{s:?}");
                }
                // Behind another field.
                let mut line = b"7".to_vec();
                line.push(delimiter);
                line.extend_from_slice(&s);
                let got = field(&line, 2, delimiter);
                assert_eq!(
                    got.map(|(v, _)| v.to_bits()),
                    want.map(f64::to_bits),
                    "{line:?}"
                );
            }
        }
    }
}
