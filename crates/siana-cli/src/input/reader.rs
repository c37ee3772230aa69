//! The streaming CSV reader: one line at a time into the sample vectors,
//! never the whole text in memory. Numeric CSV needs no quoting rules, so
//! lines are split by hand (exact line numbers, which the csv crate gets
//! wrong for CRLF and skipped comment lines). Accepts a UTF-8 byte-order mark, CRLF
//! line endings, `,` `;` or tab delimiters (detected from the header or
//! given with `--delimiter`) and decimal commas (with a delimiter other
//! than `,`; `--decimal-comma` or detected).

use std::fs::File;
use std::io::Read;
use std::path::Path;

use super::columns::{self, ColumnMap, Header};
use crate::error::UsageError;
use crate::fast_csv::PAD;

/// A recording as read: raw rows in input units and axes.
#[derive(Debug, Clone, Default)]
pub struct RawRecording {
    pub acc: Vec<[f64; 3]>,
    pub gyr: Vec<[f64; 3]>,
    pub time_s: Option<Vec<f64>>,
    /// File line of the first sample (1-based; later samples follow on
    /// consecutive lines unless comment lines sit among them).
    pub first_line: u64,
    /// How the header's columns were read (names, unit hints); `None` for
    /// samples that came without a header (the Python package's arrays).
    pub header: Option<Header>,
}

/// How the text is split into numbers.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct CsvOptions {
    /// Field delimiter; `None`: the most frequent of `,` `;` tab in the header.
    pub delimiter: Option<u8>,
    /// Numbers use a decimal comma. Also accepted without it whenever the
    /// delimiter is not `,` (a comma inside a field can then mean nothing else).
    pub decimal_comma: bool,
    /// `--columns`: header names given by hand (the rest are found by name).
    pub columns: ColumnMap,
}

impl CsvOptions {
    /// Refuses a decimal comma with a comma delimiter (ambiguous).
    pub fn validate(&self) -> Result<(), UsageError> {
        if self.decimal_comma && self.delimiter == Some(b',') {
            return Err(UsageError(
                "--decimal-comma needs a delimiter other than ',': add --delimiter ';' (the usual European CSV)".into(),
            ));
        }
        Ok(())
    }
}

/// Reads the CSV at `path`, streaming. Errors name the file, line and column.
pub fn read_csv(path: &Path, options: &CsvOptions) -> Result<RawRecording, UsageError> {
    let name = path.display().to_string();
    let file = File::open(path).map_err(|e| {
        let hint = match e.kind() {
            std::io::ErrorKind::NotFound => " (check the path and the current directory)",
            std::io::ErrorKind::PermissionDenied => " (check the file's permissions)",
            _ => "",
        };
        UsageError(format!("{name}: cannot read: {e}{hint}"))
    })?;
    // Unbuffered: [`Lines`] reads in chunks of its own (a `BufReader` here
    // copied every byte once more, 22 of the 138 M instructions of memcpy
    // on the simulated 10-minute run).
    let size = file.metadata().ok().map(|m| m.len());
    parse_sized(file, &name, options, size)
}

/// Parses CSV text with the default options; `name` is used in messages.
pub fn parse_csv(text: &str, name: &str) -> Result<RawRecording, UsageError> {
    parse_reader(text.as_bytes(), name, &CsvOptions::default())
}

/// The delimiter most frequent in the header line (`,` on ties or none).
fn detect_delimiter(header: &str) -> u8 {
    let count = |c: char| header.chars().filter(|&h| h == c).count();
    let mut best = (count(','), b',');
    for d in [b';', b'\t'] {
        let n = count(d as char);
        if n > best.0 {
            best = (n, d);
        }
    }
    best.1
}

fn delimiter_name(d: u8) -> String {
    match d {
        b'\t' => "tab".into(),
        d => format!("'{}'", d as char),
    }
}

/// Parses CSV from any reader, line by line, into a recording. The reader
/// needs no buffer: it is read in chunks of 64 KiB.
pub fn parse_reader<R: Read>(
    input: R,
    name: &str,
    options: &CsvOptions,
) -> Result<RawRecording, UsageError> {
    parse_sized(input, name, options, None)
}

/// The room to add to vectors of `len` samples that are full, for an input
/// of `size` bytes of which `consumed` are read: the samples the rest holds
/// at the mean bytes per sample so far, plus 1 % and 1024 (lines of other
/// lengths later on), so the vectors grow once or twice instead of by
/// doubling (up to half of each slack: the heap's peak while the
/// simulated hour is read went from 83 B a sample to 61, massif; its early
/// lines are shorter than the rest, so the estimate runs high, and the
/// slack is returned at the end: 56 B, the rows and times; issue 21).
/// Unmapped room costs no resident memory. Without a size (a pipe), or
/// before 64 samples: doubling.
fn room_for(len: usize, consumed: u64, size: Option<u64>) -> usize {
    match size {
        Some(size) if len >= 64 && consumed > 0 => {
            let rest = size.saturating_sub(consumed) as f64;
            let per_sample = consumed as f64 / len as f64;
            // At least an eighth more: geometric growth where the size
            // misleads (a file that grows while read, a special file of
            // size 0).
            ((rest / per_sample * 1.01) as usize + 1024).max(len / 8)
        }
        _ => len.max(64),
    }
}

/// Room for [`room_for`] more samples in each of the vectors (the times
/// when there are some), out of the per-line path: it runs a few times a
/// file.
#[cold]
#[inline(never)]
fn grow(
    rec: &mut RawRecording,
    times: &mut Vec<f64>,
    with_time: bool,
    consumed: u64,
    size: Option<u64>,
) {
    let room = room_for(rec.acc.len(), consumed, size);
    rec.acc.reserve_exact(room);
    rec.gyr.reserve_exact(room);
    if with_time {
        times.reserve_exact(room);
    }
}

/// [`parse_reader`] of an input of `size` bytes, when known: the sample
/// vectors are sized from it ([`room_for`]).
fn parse_sized<R: Read>(
    input: R,
    name: &str,
    options: &CsvOptions,
    size: Option<u64>,
) -> Result<RawRecording, UsageError> {
    let mut rec = RawRecording::default();
    let mut times = Vec::new();
    let mut header = None;
    let has_time = rows_with_offsets(
        input,
        name,
        options,
        |h: &Header| {
            header = Some(h.clone());
            Ok::<(), UsageError>(())
        },
        |row: &Row, consumed: u64| {
            let len = rec.acc.len();
            if len == 0 {
                rec.first_line = row.line;
            }
            if len == rec.acc.capacity() {
                grow(&mut rec, &mut times, row.time_s.is_some(), consumed, size);
            }
            rec.acc.push(row.acc);
            rec.gyr.push(row.gyr);
            // A push, not `extend` of the option: that was a call a line
            // (issue 21).
            if let Some(t) = row.time_s {
                times.push(t);
            }
            Ok::<(), UsageError>(())
        },
    )?;
    rec.header = header;
    if rec.acc.is_empty() {
        return Err(UsageError(format!(
            "{name}: the file has a header but no samples (was the recording stopped at once, or cut?)"
        )));
    }
    // The room left over ([`room_for`]'s margin, or a pipe's doubling).
    rec.acc.shrink_to_fit();
    rec.gyr.shrink_to_fit();
    times.shrink_to_fit();
    rec.time_s = has_time.then_some(times);
    Ok(rec)
}

/// One sample line of a CSV, in input units and axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// File line (1-based).
    pub line: u64,
    pub acc: [f64; 3],
    pub gyr: [f64; 3],
    /// The `time_s` cell, when the header has that column.
    pub time_s: Option<f64>,
}

/// The reader itself: hands the resolved header to `on_header` (its unit
/// hints decide the units before any sample), then each sample line to
/// `on_row` as soon as it is read (so `siana analyze --stream -` sees
/// samples as they arrive), and returns whether the header has a time
/// column. Times are in seconds (scaled by the header's time unit). Errors
/// name the line and column; the callbacks' own errors stop the reading.
/// The input needs no buffer of its own (it is read in chunks, see `Lines`).
pub fn for_each_row<R: Read, E: From<UsageError>>(
    input: R,
    name: &str,
    options: &CsvOptions,
    on_header: impl FnOnce(&Header) -> Result<(), E>,
    mut on_row: impl FnMut(&Row) -> Result<(), E>,
) -> Result<bool, E> {
    rows_with_offsets(input, name, options, on_header, |row, _| on_row(row))
}

/// [`for_each_row`], with the bytes of the input consumed up to the end of
/// each row's line handed to `on_row` beside it.
fn rows_with_offsets<R: Read, E: From<UsageError>>(
    input: R,
    name: &str,
    options: &CsvOptions,
    on_header: impl FnOnce(&Header) -> Result<(), E>,
    mut on_row: impl FnMut(&Row, u64) -> Result<(), E>,
) -> Result<bool, E> {
    options.validate()?;
    // One line at a time, counted here so messages name the true line:
    // comment ('#') and blank lines are skipped wherever they are, a CR
    // before the LF is dropped, fields are trimmed of spaces and quotes.
    // Lines are read in place from chunks of the input ([`Lines`]), not
    // copied one by one.
    let mut lines = Lines::new(input);
    let Some((header_line_no, padded, len, _)) = lines.next_line(name)? else {
        return Err(UsageError(format!(
            "{name}: the file is empty: a recording needs a header line naming the columns \
             acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z (time_s optional) and one line per sample"
        ))
        .into());
    };
    let header_line = String::from_utf8_lossy(&padded[..len]).into_owned();
    let delimiter = options
        .delimiter
        .unwrap_or_else(|| detect_delimiter(&header_line));
    let decimal_comma = options.decimal_comma || delimiter != b',';
    let headers: Vec<String> = header_line
        .split(delimiter as char)
        .map(|h| unquote(h).to_string())
        .collect();
    let header = columns::resolve(&headers, &options.columns).map_err(|why| {
        let other = [b',', b';', b'\t']
            .into_iter()
            .find(|&d| d != delimiter && header_line.contains(d as char));
        let hint = match (headers.len(), other) {
            (1, Some(d)) => format!(
                " — the header is split by {} here, but it seems to use {}: give --delimiter {} or leave it out to detect it",
                delimiter_name(delimiter),
                delimiter_name(d),
                if d == b'\t' { "tab".to_string() } else { format!("'{}'", d as char) }
            ),
            _ => String::new(),
        };
        UsageError(format!("{name}: line {header_line_no}: {why}{hint}"))
    })?;
    on_header(&header)?;
    let idx = header.index;
    let time_idx = header.time;
    let time_to_s = header.time_to_s;
    let col_names = &header.names;
    let width = headers.len();
    // Which of the seven wanted values (six columns, then time_s) each
    // field of a line is, so a line is split once, without allocating.
    let mut slot_of = vec![None; width];
    for (k, &i) in idx.iter().enumerate() {
        slot_of[i] = Some(k);
    }
    if let Some(ti) = time_idx {
        slot_of[ti] = Some(6);
    }
    // The fixed-layout reader takes no delimiter that can be part of a number.
    let fixed = !(delimiter.is_ascii_digit() || matches!(delimiter, b'.' | b'+' | b'-'));
    // Its loop for a header whose every column is read, made once.
    let dense = crate::fast_csv::dense_slots(&slot_of);
    let row = |line: u64, v: [f64; 7]| Row {
        line,
        acc: [v[0], v[1], v[2]],
        gyr: [v[3], v[4], v[5]],
        time_s: time_idx.map(|_| v[6] * time_to_s),
    };
    // Each path gives its row to one call of `on_row` at the loop's end:
    // a callback called once is inlined (called from each path it was a
    // call a line, its row copied through memory: issue 21, callgrind).
    'lines: loop {
        let (r, consumed) = 'row: {
            // Most lines (the device's and the simulator's): short plain
            // decimals in the header's layout, read field after field straight
            // from the buffer, with no search for the line's end.
            if fixed {
                let next = match &dense {
                    Some(slots) => lines.next_fixed(|b: &[u8], len| {
                        crate::fast_csv::fixed_row_dense(b, len, delimiter, slots)
                    }),
                    None => lines.next_fixed(|b: &[u8], len| {
                        crate::fast_csv::fixed_row(b, len, delimiter, &slot_of)
                    }),
                };
                if let Some((line, v)) = next {
                    break 'row (row(line, v), lines.consumed);
                }
            }
            let Some((line, padded, len, consumed)) = lines.next_line(name)? else {
                break 'lines;
            };
            // Then plain decimals with spaces or longer digit runs, in one
            // pass over the line; the rest by the general path below.
            let bytes = &padded[..len];
            let fast = match fixed {
                true => crate::fast_csv::fixed_row(padded, len, delimiter, &slot_of)
                    .and_then(|(v, end)| (end == len).then_some(v)),
                false => None,
            };
            if let Some(v) = fast.or_else(|| plain_row(bytes, delimiter, &slot_of)) {
                break 'row (row(line, v), consumed);
            }
            let text = std::str::from_utf8(bytes).map_err(|e| {
                UsageError(format!(
                "{name}: line {line}: not UTF-8 text (byte {} of the line); is this a CSV file?",
                e.valid_up_to() + 1
            ))
            })?;
            let mut picked = [""; 7];
            let mut count = 0;
            for (i, f) in text.split(delimiter as char).enumerate() {
                if let Some(Some(slot)) = slot_of.get(i) {
                    picked[*slot] = unquote(f);
                }
                count += 1;
            }
            if count != width {
                let what = if count < width {
                    "a truncated line?"
                } else {
                    "two lines run together?"
                };
                return Err(UsageError(format!(
                "{name}: line {line}: {count} fields but the header has {width} ({what}); fix or delete the line"
            )).into());
            }
            let field = |slot: usize, col: &str| {
                parse_field(picked[slot], decimal_comma).map_err(|why| {
                    UsageError(format!("{name}: line {line}, column '{col}': {why}"))
                })
            };
            let mut v = [0.0; 6];
            for (k, col) in col_names.iter().take(6).enumerate() {
                v[k] = field(k, col)?;
            }
            let time_s = match time_idx {
                Some(_) => Some(field(6, &col_names[6])? * time_to_s),
                None => None,
            };
            (
                Row {
                    line,
                    acc: [v[0], v[1], v[2]],
                    gyr: [v[3], v[4], v[5]],
                    time_s,
                },
                consumed,
            )
        };
        on_row(&r, consumed)?;
    }
    Ok(time_idx.is_some())
}

/// The input's lines, read in chunks of at least [`Lines::CHUNK`] bytes
/// and handed out in place: no per-line copy or allocation. A line longer
/// than the buffer grows it. The buffer keeps [`PAD`] bytes after the
/// last byte read, so every line is handed out with that many bytes after
/// it (for [`crate::fast_csv::fixed_row`]'s loads). Counts the lines (1-based), drops a UTF-8
/// byte-order mark before the first, the LF and a CR before it, and skips
/// blank and comment ('#') lines. Reads only when no whole line is left,
/// and then what the input has (a pipe's samples are handed out as they
/// arrive).
struct Lines<R> {
    input: R,
    buf: Vec<u8>,
    /// The unread bytes are `buf[start..end]`.
    start: usize,
    end: usize,
    eof: bool,
    line_no: u64,
    /// Bytes of the input handed out (or skipped) so far: up to the end of
    /// the last line.
    consumed: u64,
}

/// A line as [`Lines::next_line`] hands it out: its number, the bytes
/// from its start (the line and [`PAD`] more), its length, and the bytes
/// of the input consumed up to its end.
type NumberedLine<'a> = (u64, &'a [u8], usize, u64);

impl<R: Read> Lines<R> {
    const CHUNK: usize = 1 << 16;

    fn new(input: R) -> Self {
        Lines {
            input,
            buf: vec![0; Self::CHUNK + PAD],
            start: 0,
            end: 0,
            eof: false,
            line_no: 0,
            consumed: 0,
        }
    }

    /// The next line that is neither blank nor a comment, with its number:
    /// the line is the first `len` bytes of the slice, which has [`PAD`]
    /// bytes more.
    fn next_line(&mut self, name: &str) -> Result<Option<NumberedLine<'_>>, UsageError> {
        loop {
            let (a, b) = match memchr::memchr(b'\n', &self.buf[self.start..self.end]) {
                Some(i) => (self.start, self.start + i + 1),
                None if self.eof => {
                    if self.start == self.end {
                        return Ok(None);
                    }
                    (self.start, self.end)
                }
                None => {
                    self.fill(name)?;
                    continue;
                }
            };
            self.start = b;
            self.consumed += (b - a) as u64;
            self.line_no += 1;
            let (mut lo, mut hi) = (a, b);
            if self.line_no == 1 && self.buf[lo..hi].starts_with(b"\xef\xbb\xbf") {
                lo += 3;
            }
            while hi > lo && matches!(self.buf[hi - 1], b'\n' | b'\r') {
                hi -= 1;
            }
            let t = self.buf[lo..hi].trim_ascii();
            if !t.is_empty() && !t.starts_with(b"#") {
                return Ok(Some((
                    self.line_no,
                    &self.buf[lo..hi + PAD],
                    hi - lo,
                    self.consumed,
                )));
            }
        }
    }

    /// The next line when `parse` reads it straight from the buffer: `parse`
    /// gets the unread bytes (with [`PAD`] more, as [`Self::next_line`]'s
    /// lines) and their count, and gives a value and where it stopped, which
    /// must be the line's end: a LF, or a CR and a LF, both among the bytes
    /// read. Then the line is consumed and counted; else (`None`) nothing
    /// is, and [`Self::next_line`] hands out the line (after reading more
    /// when the buffer ends within it).
    #[inline]
    fn next_fixed<T>(
        &mut self,
        parse: impl FnOnce(&[u8], usize) -> Option<(T, usize)>,
    ) -> Option<(u64, T)> {
        let avail = self.end - self.start;
        let bytes = self.buf.get(self.start..self.end + PAD)?;
        let (v, e) = parse(bytes, avail)?;
        let eol = match bytes.get(e..e + 2)? {
            [b'\n', _] => 1,
            [b'\r', b'\n'] => 2,
            _ => return None,
        };
        if e + eol > avail {
            return None;
        }
        self.start += e + eol;
        self.consumed += (e + eol) as u64;
        self.line_no += 1;
        Some((self.line_no, v))
    }

    /// Moves the unread bytes to the front and reads more after them (the
    /// buffer doubled when a line fills it); sets `eof` at the end. The
    /// last [`PAD`] bytes of the buffer are never read into.
    fn fill(&mut self, name: &str) -> Result<(), UsageError> {
        self.buf.copy_within(self.start..self.end, 0);
        self.end -= self.start;
        self.start = 0;
        let room = self.buf.len() - PAD;
        if self.end == room {
            self.buf.resize(2 * room + PAD, 0);
        }
        let room = self.buf.len() - PAD;
        loop {
            match self.input.read(&mut self.buf[self.end..room]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(());
                }
                Ok(n) => {
                    self.end += n;
                    // Not a digit after the bytes read (the padding's first
                    // byte), for `fixed_row`'s runs of digits.
                    self.buf[self.end] = 0;
                    return Ok(());
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    return Err(UsageError(format!(
                        "{name}: line {}: cannot read: {e}",
                        self.line_no + 1
                    )))
                }
            }
        }
    }
}

/// A line of ASCII whose wanted fields (`slot_of`, as in [`for_each_row`])
/// are all plain decimals ([`crate::fast_csv::decimal`], around ASCII
/// spaces), with as many fields as `slot_of` names: the seven values (the
/// time last, 0 without one), read in one pass over the bytes with no UTF-8
/// pass and no allocation. Anything else (quotes, a decimal comma, an
/// exponent, a wrong field count, a byte beyond ASCII, …) is `None`, and
/// the general path reads the line: the same values where this one gives
/// them (the general path tries the same parser first on the same text),
/// and its errors.
fn plain_row(line: &[u8], delimiter: u8, slot_of: &[Option<usize>]) -> Option<[f64; 7]> {
    let mut v = [0.0; 7];
    let mut at = 0;
    for (i, slot) in slot_of.iter().enumerate() {
        let end = match *slot {
            Some(k) => {
                let (x, end) = crate::fast_csv::field(line, at, delimiter)?;
                v[k] = x;
                end
            }
            None => {
                let rest = &line[at..];
                let end = rest
                    .iter()
                    .position(|&c| c == delimiter)
                    .unwrap_or(rest.len());
                if !rest[..end].is_ascii() {
                    return None;
                }
                at + end
            }
        };
        // A delimiter after every field but the last; nothing after that.
        match (i + 1 < slot_of.len(), end < line.len()) {
            (true, true) => at = end + 1,
            (false, false) => {}
            _ => return None,
        }
    }
    (!slot_of.is_empty()).then_some(v)
}

/// One number; the error says why it is not one and what to do.
fn parse_field(raw: &str, decimal_comma: bool) -> Result<f64, String> {
    // Plain decimals exactly as `str::parse` reads them, faster.
    if let Some(v) = crate::fast_csv::decimal(raw.as_bytes()) {
        return Ok(v);
    }
    let parsed = if decimal_comma && raw.contains(',') {
        raw.replacen(',', ".", 1).parse::<f64>()
    } else {
        raw.parse::<f64>()
    };
    match parsed {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!(
            "'{raw}' is not finite (NaN or infinity): the sensor or the export lost this sample; \
             remove or interpolate the line"
        )),
        Err(_) if raw.is_empty() => Err("the field is empty: fill in or delete the line".into()),
        Err(_) if raw.contains(',') => Err(format!(
            "'{raw}' is not a number; for decimal commas use --delimiter ';' (commas then read as decimal points)"
        )),
        Err(_) => Err(format!("'{raw}' is not a number")),
    }
}

/// A field without surrounding spaces and double quotes.
fn unquote(field: &str) -> &str {
    let t = field.trim();
    t.strip_prefix('"')
        .and_then(|x| x.strip_suffix('"'))
        .map_or(t, str::trim)
}

#[cfg(test)]
mod fuzz_regressions {
    use super::*;

    #[test]
    fn a_header_of_one_invalid_byte_is_an_error_not_a_panic() {
        // Found by the csv_reader fuzz target (input [2, 153]: delimiter ';').
        let options = CsvOptions {
            delimiter: Some(b';'),
            ..CsvOptions::default()
        };
        assert!(parse_reader(&[153u8][..], "fuzz.csv", &options).is_err());
        assert!(parse_reader(&[153u8][..], "fuzz.csv", &CsvOptions::default()).is_err());
    }
}

#[cfg(test)]
mod sized_reading {
    use super::*;

    /// Whatever size the reader is told (the true one, none, 0, too small,
    /// far too large: a file that grows or a special file), it reads the
    /// same samples and keeps no room beyond them.
    #[test]
    fn the_size_changes_only_the_room_not_the_samples() {
        let mut text = String::from("time_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n");
        for k in 0..5000 {
            // Lines of changing length (the estimate is off both ways).
            let wide = if k % 700 < 350 { 1234.5 } else { 1.0 };
            text.push_str(&format!(
                "{:.6},{:.6},-{:.6},{},{:.3},0,{}\n",
                k as f64 / 400.0,
                wide * (k % 17) as f64,
                9.81,
                k % 3,
                wide,
                k
            ));
        }
        let bytes = text.as_bytes();
        let want = parse_reader(bytes, "t.csv", &CsvOptions::default()).unwrap();
        assert_eq!(want.acc.len(), 5000);
        let n = bytes.len() as u64;
        for size in [Some(n), None, Some(0), Some(n / 3), Some(10 * n)] {
            let got = parse_sized(bytes, "t.csv", &CsvOptions::default(), size).unwrap();
            assert_eq!(got.acc, want.acc, "{size:?}");
            assert_eq!(got.gyr, want.gyr, "{size:?}");
            assert_eq!(got.time_s, want.time_s, "{size:?}");
            assert_eq!(got.first_line, want.first_line);
            assert_eq!(got.acc.capacity(), got.acc.len(), "{size:?}");
            assert!(got.time_s.is_some_and(|t| t.capacity() == t.len()));
        }
    }

    /// The room: the rest of the input at the mean bytes per sample so far
    /// (plus the margin), at least an eighth more, doubling without a size.
    #[test]
    fn the_room_is_the_rest_at_the_bytes_per_sample_so_far() {
        // 1000 samples of 50 B read, 50,000 B left: 1000 more, + 1 % + 1024.
        assert_eq!(room_for(1000, 50_000, Some(100_000)), 1010 + 1024);
        // A size below what was read: an eighth more.
        assert_eq!(room_for(80_000, 4_000_000, Some(0)), 80_000 / 8);
        assert_eq!(room_for(100, 5_000, None), 100);
        assert_eq!(room_for(0, 0, Some(1 << 20)), 64);
    }
}

#[cfg(test)]
mod plain_rows {
    use super::*;

    /// The general path's values of a line (the slow half of
    /// `for_each_row`, by hand): split, unquote, `parse_field`.
    fn general(line: &str, slot_of: &[Option<usize>]) -> Option<[f64; 7]> {
        let fields: Vec<&str> = line.split(',').map(unquote).collect();
        if fields.len() != slot_of.len() {
            return None;
        }
        let mut v = [0.0; 7];
        for (f, slot) in fields.iter().zip(slot_of) {
            if let Some(k) = *slot {
                v[k] = parse_field(f, false).ok()?;
            }
        }
        Some(v)
    }

    #[test]
    fn the_one_pass_reader_gives_the_general_values_or_leaves_the_line_to_it() {
        // time_s first, an ignored column last.
        let slot_of = [
            Some(6),
            Some(0),
            Some(1),
            Some(2),
            Some(3),
            Some(4),
            Some(5),
            None,
        ];
        let plain = [
            "0.0025,-0.123456789,9.80665,+0.1,-12.5,0.0001,3,anything",
            " 1.5 , 2 ,3,4,5,6,7,",
            "1,2,3,4,5,.5,-7.,x y",
        ];
        for line in plain {
            let fast = plain_row(line.as_bytes(), b',', &slot_of);
            assert!(fast.is_some(), "{line}");
            assert_eq!(
                fast.map(|v| v.map(f64::to_bits)),
                general(line, &slot_of).map(|v| v.map(f64::to_bits)),
                "{line}"
            );
        }
        // Left to the general path: quotes, exponents, too few or too many
        // fields, a byte beyond ASCII, an empty wanted field.
        for line in [
            "\"1\",2,3,4,5,6,7,8",
            "1e-3,2,3,4,5,6,7,8",
            "1,2,3,4,5,6,7",
            "1,2,3,4,5,6,7,8,9",
            "1,2,3,4,5,6,7,é",
            "1,,3,4,5,6,7,8",
        ] {
            assert_eq!(plain_row(line.as_bytes(), b',', &slot_of), None, "{line}");
        }
    }
}

#[cfg(test)]
mod fixed_rows {
    use super::*;
    use crate::fast_csv::fixed_row;

    /// `fixed_row` on `line` followed by `PAD` bytes of `tail`; the same
    /// (checked here) with 32 digits more after those, which never count
    /// but let every field be read in the fixed reader's window (the
    /// shorter slice reads the last fields near its end, as at the end of
    /// the input).
    fn fixed(line: &[u8], tail: u8, delimiter: u8, slot_of: &[Option<usize>]) -> Option<[f64; 7]> {
        let mut padded = line.to_vec();
        padded.extend([tail; PAD]);
        let got = fixed_row(&padded, line.len(), delimiter, slot_of)
            .and_then(|(v, end)| (end == line.len()).then_some(v));
        padded.extend([b'5'; 32]);
        let long = fixed_row(&padded, line.len(), delimiter, slot_of)
            .and_then(|(v, end)| (end == line.len()).then_some(v));
        let bits = |v: Option<[f64; 7]>| v.map(|v| v.map(f64::to_bits));
        assert_eq!(bits(got), bits(long), "{:?}", String::from_utf8_lossy(line));
        got
    }

    /// A reader that hands out its bytes in pieces of 1 to 40 bytes (seeded),
    /// so that lines end, and are cut, everywhere in the buffer.
    struct Trickle<'a> {
        bytes: &'a [u8],
        state: u64,
    }

    impl Read for Trickle<'_> {
        fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
            self.state ^= self.state << 13;
            self.state ^= self.state >> 7;
            self.state ^= self.state << 17;
            let n = (1 + (self.state % 40) as usize)
                .min(out.len())
                .min(self.bytes.len());
            out[..n].copy_from_slice(&self.bytes[..n]);
            self.bytes = &self.bytes[n..];
            Ok(n)
        }
    }

    /// Every row and line number as the standard parser reads them, for
    /// text straight from the buffer (LF and CRLF, comment and blank
    /// lines, an ignored column, lines the fixed reader leaves to the
    /// others, no LF at the end), read in pieces of every size.
    #[test]
    fn rows_read_from_the_buffer_are_the_standard_parsers_with_their_lines() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for trial in 0..200 {
            let mut text = String::from("time_s,acc_x,acc_y,acc_z,note,gyr_x,gyr_y,gyr_z\n");
            let mut want = Vec::new();
            let mut line_no = 1;
            for _ in 0..(next() % 60) {
                line_no += 1;
                match next() % 12 {
                    0 => text.push_str("# a comment, 1,2,3\n"),
                    1 => text.push_str("\r\n"),
                    k => {
                        let v: Vec<String> = (0..7)
                            .map(|_| match (k, next() % 4) {
                                // Longer and signed numbers: the other readers'.
                                (2, _) => format!(" +{}.{} ", next() % 1000, next() % 1000),
                                (3, _) => format!("{}", next() % 100_000_000_000),
                                (_, 0) => format!("-{}.{:06}", next() % 10_000, next() % 1_000_000),
                                (_, 1) => format!("{}", next() % 1000),
                                (_, 2) => format!(".{}", next() % 100),
                                _ => format!("{}.", next() % 10),
                            })
                            .collect();
                        let nums: Vec<f64> = v.iter().map(|f| f.trim().parse().unwrap()).collect();
                        want.push((line_no, nums));
                        let note = if next() % 2 == 0 { "x y" } else { "" };
                        let eol = if next() % 3 == 0 { "\r\n" } else { "\n" };
                        text.push_str(&format!(
                            "{},{},{},{},{note},{},{},{}{eol}",
                            v[0], v[1], v[2], v[3], v[4], v[5], v[6]
                        ));
                    }
                }
            }
            if trial % 2 == 0 {
                // No line end after the last line.
                while text.ends_with(['\n', '\r']) {
                    text.pop();
                }
            }
            let mut got = Vec::new();
            let input = Trickle {
                bytes: text.as_bytes(),
                state: trial + 1,
            };
            for_each_row(
                input,
                "t.csv",
                &CsvOptions::default(),
                |_| Ok::<(), UsageError>(()),
                |r: &Row| {
                    let mut v = vec![r.time_s.unwrap_or(f64::NAN)];
                    v.extend(r.acc);
                    v.extend(r.gyr);
                    got.push((r.line, v));
                    Ok(())
                },
            )
            .unwrap();
            let bits = |rows: &[(u64, Vec<f64>)]| {
                rows.iter()
                    .map(|(l, v)| (*l, v.iter().map(|x| x.to_bits()).collect::<Vec<_>>()))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&got), bits(&want), "{text}");
        }
    }

    #[test]
    fn the_simulator_and_device_lines_take_the_fixed_layout_path() {
        let slot_of = [
            Some(6),
            Some(0),
            Some(1),
            Some(2),
            Some(3),
            Some(4),
            Some(5),
        ];
        for line in [
            "0.000000,-7.000000,-187.000000,-1016.000000,609.000000,-188.000000,-299.000000",
            "1234567.1234567,1,-2,3.5,.25,-0.,7",
        ] {
            // A line end or a 0 after the line (`Lines` writes one after
            // the bytes read).
            for tail in [b'\n', b'\r', 0] {
                let got = fixed(line.as_bytes(), tail, b',', &slot_of);
                assert!(got.is_some(), "{line}");
                assert_eq!(
                    got.map(|v| v.map(f64::to_bits)),
                    plain_row(line.as_bytes(), b',', &slot_of).map(|v| v.map(f64::to_bits)),
                    "{line}"
                );
            }
        }
    }

    /// On every line of a seeded random walk over the bytes that matter
    /// (digits, signs, points, spaces, the delimiters, a byte beyond ASCII,
    /// 'e'), in layouts with and without a skipped column: where the fixed
    /// reader gives values they are the one-pass reader's, bit for bit; and
    /// it gives them for every line of short plain decimals.
    #[test]
    fn the_fixed_layout_reader_gives_the_one_pass_values_or_leaves_the_line() {
        let alphabet = b"01234567890123456789012345678901234567890123456789-+.. ,;,,,,e\xc3";
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let layouts: [&[Option<usize>]; 3] = [
            &[Some(0), Some(1), Some(2), Some(3), Some(4), Some(5)],
            &[
                Some(6),
                Some(0),
                Some(1),
                Some(2),
                Some(3),
                Some(4),
                Some(5),
            ],
            &[
                Some(0),
                None,
                Some(1),
                Some(2),
                Some(3),
                Some(4),
                Some(5),
                None,
            ],
        ];
        let (mut taken, mut plain) = (0, 0);
        for _ in 0..300_000 {
            let slot_of = layouts[(next() % 3) as usize];
            let line: Vec<u8> = if next() % 2 == 0 {
                // Random bytes.
                let n = (next() % 64) as usize;
                (0..n)
                    .map(|_| alphabet[(next() % alphabet.len() as u64) as usize])
                    .collect()
            } else {
                // Short plain decimals in the layout, now and then with a
                // random byte changed.
                let mut fields = Vec::new();
                for _ in slot_of {
                    let sign = if next() % 3 == 0 { "-" } else { "" };
                    let int = next() % 10_000_000;
                    let frac = next() % 10_000_000;
                    fields.push(match next() % 4 {
                        0 => format!("{sign}{int}"),
                        1 => format!("{sign}{int}.{frac:07}"),
                        2 => format!("{sign}{}.{}", int % 1000, frac % 1000),
                        _ => format!("{sign}.{}", frac % 100),
                    });
                }
                let mut l = fields.join(",").into_bytes();
                if next() % 4 == 0 {
                    let k = (next() % l.len() as u64) as usize;
                    l[k] = alphabet[(next() % alphabet.len() as u64) as usize];
                }
                l
            };
            let want = plain_row(&line, b',', slot_of);
            let got = fixed(&line, b'\n', b',', slot_of);
            // A digit after the text: refused (the runs of digits would not
            // stop at its end).
            assert_eq!(fixed(&line, b'7', b',', slot_of), None);
            if let Some(v) = got {
                taken += 1;
                assert_eq!(
                    Some(v.map(f64::to_bits)),
                    want.map(|w| w.map(f64::to_bits)),
                    "{:?}",
                    String::from_utf8_lossy(&line)
                );
            }
            // Plain decimals of at most 7 + 7 digits, no spaces or '+': taken.
            let short = want.is_some()
                && !line.iter().any(|&c| c == b' ' || c == b'+')
                && line
                    .split(|&c| c == b',' || c == b'.' || c == b'-')
                    .all(|run| run.len() < 8);
            if short && slot_of.iter().all(Option::is_some) {
                plain += 1;
                assert!(got.is_some(), "{:?}", String::from_utf8_lossy(&line));
            }
        }
        // The walk reached both kinds of line.
        assert!(taken > 10_000 && plain > 10_000, "{taken} {plain}");
    }
}
