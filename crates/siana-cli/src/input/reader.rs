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
    parse_reader(file, &name, options)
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
    let mut rec = RawRecording::default();
    let mut times = Vec::new();
    let mut header = None;
    let has_time = for_each_row(
        input,
        name,
        options,
        |h: &Header| {
            header = Some(h.clone());
            Ok::<(), UsageError>(())
        },
        |row: &Row| {
            if rec.acc.is_empty() {
                rec.first_line = row.line;
            }
            rec.acc.push(row.acc);
            rec.gyr.push(row.gyr);
            times.extend(row.time_s);
            Ok::<(), UsageError>(())
        },
    )?;
    rec.header = header;
    if rec.acc.is_empty() {
        return Err(UsageError(format!(
            "{name}: the file has a header but no samples (was the recording stopped at once, or cut?)"
        )));
    }
    // Grown by doubling: up to half of each is slack, the largest share of
    // a long recording's memory while it is read and checked.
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
/// The input needs no buffer of its own (it is read in chunks, see [`Lines`]).
pub fn for_each_row<R: Read, E: From<UsageError>>(
    input: R,
    name: &str,
    options: &CsvOptions,
    on_header: impl FnOnce(&Header) -> Result<(), E>,
    mut on_row: impl FnMut(&Row) -> Result<(), E>,
) -> Result<bool, E> {
    options.validate()?;
    // One line at a time, counted here so messages name the true line:
    // comment ('#') and blank lines are skipped wherever they are, a CR
    // before the LF is dropped, fields are trimmed of spaces and quotes.
    // Lines are read in place from chunks of the input ([`Lines`]), not
    // copied one by one.
    let mut lines = Lines::new(input);
    let Some((header_line_no, buf)) = lines.next_line(name)? else {
        return Err(UsageError(format!(
            "{name}: the file is empty: a recording needs a header line naming the columns \
             acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z (time_s optional) and one line per sample"
        ))
        .into());
    };
    let header_line = String::from_utf8_lossy(buf).into_owned();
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
    while let Some((line, bytes)) = lines.next_line(name)? {
        // Most lines: plain decimals, read in one pass over the bytes.
        if let Some(v) = plain_row(bytes, delimiter, &slot_of) {
            on_row(&Row {
                line,
                acc: [v[0], v[1], v[2]],
                gyr: [v[3], v[4], v[5]],
                time_s: time_idx.map(|_| v[6] * time_to_s),
            })?;
            continue;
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
            parse_field(picked[slot], decimal_comma)
                .map_err(|why| UsageError(format!("{name}: line {line}, column '{col}': {why}")))
        };
        let mut v = [0.0; 6];
        for (k, col) in col_names.iter().take(6).enumerate() {
            v[k] = field(k, col)?;
        }
        let time_s = match time_idx {
            Some(_) => Some(field(6, &col_names[6])? * time_to_s),
            None => None,
        };
        on_row(&Row {
            line,
            acc: [v[0], v[1], v[2]],
            gyr: [v[3], v[4], v[5]],
            time_s,
        })?;
    }
    Ok(time_idx.is_some())
}

/// The input's lines, read in chunks of at least [`Lines::CHUNK`] bytes
/// and handed out in place: no per-line copy or allocation. A line longer
/// than the buffer grows it. Counts the lines (1-based), drops a UTF-8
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
}

impl<R: Read> Lines<R> {
    const CHUNK: usize = 1 << 16;

    fn new(input: R) -> Self {
        Lines {
            input,
            buf: vec![0; Self::CHUNK],
            start: 0,
            end: 0,
            eof: false,
            line_no: 0,
        }
    }

    /// The next line that is neither blank nor a comment, with its number.
    fn next_line(&mut self, name: &str) -> Result<Option<(u64, &[u8])>, UsageError> {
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
                return Ok(Some((self.line_no, &self.buf[lo..hi])));
            }
        }
    }

    /// Moves the unread bytes to the front and reads more after them (the
    /// buffer doubled when a line fills it); sets `eof` at the end.
    fn fill(&mut self, name: &str) -> Result<(), UsageError> {
        self.buf.copy_within(self.start..self.end, 0);
        self.end -= self.start;
        self.start = 0;
        if self.end == self.buf.len() {
            self.buf.resize(2 * self.buf.len(), 0);
        }
        loop {
            match self.input.read(&mut self.buf[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(());
                }
                Ok(n) => {
                    self.end += n;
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
