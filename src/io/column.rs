//! One numeric column (and `t_s`, when there is one) of a raw log or a plain CSV, for the
//! commands that treat a log as a time series (`allan`). Leading `#` metadata lines are
//! read as in a raw log (docs/FORMATS.md section 1). An empty cell or `NaN` is a missing
//! sample (kept as NaN for the caller to report); anything else that is not a finite
//! number is an error naming file, line, column and value. JSON Lines logs (by name, or
//! sniffed as [`LogFormat::sniff`] does) carry the same keys per object, after an optional
//! first `{"meta": {...}}` object (as `simulate --jsonl` writes); a `null` or absent value is
//! a missing sample.
//!
//! Lines end with `\n` (a `\r` before it is dropped) and are at most [`MAX_LINE`] bytes: a
//! longer one (binary data, a file without line ends such as `/dev/zero`) is refused with
//! its line number before more of it is held. A CSV field may be quoted (`"a, b"`, `""` for
//! a quote) but a quoted field does not span lines, as in a raw log: a quote left open is
//! refused on its own line instead of taking in the rest of the file.

use crate::error::{DataError, Location};
use crate::io::log_reader::LogFormat;
use crate::io::meta::{read_metadata, Metadata};
use crate::io::stations_file::parse_number;
use crate::io::text::split_csv_line;
use std::borrow::Cow;
use std::io::{BufRead, Read};

/// The longest line read, in bytes without its line end (1 MiB).
pub const MAX_LINE: usize = 1 << 20;

/// A column as read: values in the file's unit, NaN where a sample is missing.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The column's header name (its unit suffix says the unit).
    pub name: String,
    /// One value a row; NaN for an empty or `NaN` cell.
    pub values: Vec<f64>,
    /// `t_s` per row, when the file has that column (finite, strictly increasing).
    pub t_s: Option<Vec<f64>>,
    /// The leading metadata block.
    pub metadata: Metadata,
    /// The file line of the first data row (1-based), so row k is on line `first_line + k`.
    pub first_line: u64,
}

/// Reads `column` (and `t_s`) from a CSV or JSON Lines log, its form decided by
/// [`LogFormat::from_path`], else by sniffing the first bytes.
///
/// # Errors
/// As [`read_column`] and [`read_column_jsonl`]; a line longer than [`MAX_LINE`].
pub fn read_column_from<R: BufRead>(
    reader: R,
    path: &std::path::Path,
    file: &str,
    column: &str,
) -> Result<Column, DataError> {
    bounded(reader, file, MAX_LINE, |r| {
        let form = match LogFormat::from_path(path) {
            Some(f) => f,
            None => LogFormat::sniff(r.fill_buf().map_err(|e| DataError::io(Location::file(file), e))?),
        };
        match form {
            LogFormat::Csv => csv_column(r, file, column, BLOCK),
            LogFormat::JsonLines => jsonl_column(r, file, column),
        }
    })
}

/// [`read_column`] for JSON Lines: one object a line, the column and `t_s` by key. Blank
/// lines and `#` lines are comments; a first object `{"meta": {...}}` is metadata (its values
/// kept as text, `kind` as the log's kind line), as in a raw log.
///
/// # Errors
/// A line that is not a JSON object, a value that is not a finite number or null, a `t_s`
/// that does not increase or is in some objects only, no sample objects, a line longer than
/// [`MAX_LINE`].
pub fn read_column_jsonl<R: BufRead>(reader: R, file: &str, column: &str) -> Result<Column, DataError> {
    bounded(reader, file, MAX_LINE, |r| jsonl_column(r, file, column))
}

fn jsonl_column<R: Read>(reader: &mut Bounded<R>, file: &str, column: &str) -> Result<Column, DataError> {
    let (mut metadata, meta_lines) = read_metadata(reader, file)?;
    let (mut values, mut times) = (Vec::new(), Vec::new());
    let mut line = meta_lines;
    let mut first_line = None;
    let mut buf = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    let mut seen_meta = false;
    loop {
        buf.clear();
        if reader
            .read_until(b'\n', &mut buf)
            .map_err(|e| DataError::io(Location::line(file, line + 1), e))?
            == 0
        {
            break;
        }
        line += 1;
        let text = buf.trim_ascii();
        if text.is_empty() || text.starts_with(b"#") {
            continue;
        }
        let obj: serde_json::Map<String, serde_json::Value> = serde_json::from_slice(text).map_err(|e| {
            DataError::value(
                Location::line(file, line),
                String::from_utf8_lossy(text),
                format!("not a JSON object: {e}"),
            )
        })?;
        if first_line.is_none() && !seen_meta && obj.len() == 1 {
            if let Some(serde_json::Value::Object(meta)) = obj.get("meta") {
                metadata.add_json_meta(meta, file, line)?;
                seen_meta = true;
                continue;
            }
        }
        first_line.get_or_insert(line);
        let at = || Location::line(file, line);
        let not_finite = |key: &str| format!("`{key}` is not a finite number");
        let v = match obj.get(column) {
            None | Some(serde_json::Value::Null) => f64::NAN,
            Some(v) => v
                .as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| DataError::value(at(), v.to_string(), not_finite(column)))?,
        };
        values.push(v);
        if let Some(t) = obj.get("t_s") {
            let t = t
                .as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| DataError::value(at(), t.to_string(), not_finite("t_s")))?;
            if t <= last_t {
                return Err(DataError::value(
                    at(),
                    t.to_string(),
                    format!("`t_s`: time must increase (previous row: {last_t})"),
                ));
            }
            last_t = t;
            times.push(t);
        }
    }
    if values.is_empty() {
        let msg = if seen_meta {
            "no data rows: the log has metadata but no sample objects"
        } else {
            "no data rows"
        };
        return Err(DataError::format(Location::file(file), msg));
    }
    if !times.is_empty() && times.len() != values.len() {
        return Err(DataError::format(
            Location::file(file),
            "`t_s` is in some objects and not in others",
        ));
    }
    Ok(Column {
        name: column.to_string(),
        values,
        t_s: (!times.is_empty()).then_some(times),
        metadata,
        first_line: first_line.unwrap_or(meta_lines + 1),
    })
}

/// Streams `column` (and `t_s`) out of a CSV with a header line.
///
/// Plain CSV (no `"`) is read in blocks of 4 MiB, cut at line ends and parsed in parallel, a
/// few blocks at a time: on 10^7 rows that is most of `allan`'s time otherwise. From the
/// first block holding a quote on, and for a header that is quoted, blank or starts with a
/// byte-order mark, the rest is read a line at a time with the raw log's field splitter
/// (quoted fields within a line; [`read_column_lines`]). Both give the same values and the
/// same errors, lines counted as the file's lines (a test compares them on arbitrary text).
///
/// # Errors
/// The column missing from the header, a cell that is neither a number nor empty/NaN, a
/// `t_s` that is missing, not finite or not strictly increasing, a ragged row, a quoted field
/// not closed on its line, a header whose lines end in a lone `\r`, a line longer than
/// [`MAX_LINE`].
pub fn read_column<R: BufRead>(reader: R, file: &str, column: &str) -> Result<Column, DataError> {
    bounded(reader, file, MAX_LINE, |r| csv_column(r, file, column, BLOCK))
}

/// [`read_column`] entirely a line at a time: the reference the block reader is tested
/// against.
pub fn read_column_lines<R: BufRead>(reader: R, file: &str, column: &str) -> Result<Column, DataError> {
    bounded(reader, file, MAX_LINE, |r| {
        let (metadata, meta_lines) = read_metadata(r, file)?;
        lines_column(r, file, column, metadata, meta_lines)
    })
}

/// [`read_column`] with blocks of `block` bytes (the tests cut small ones).
fn csv_column<R: Read>(reader: &mut Bounded<R>, file: &str, column: &str, block: usize) -> Result<Column, DataError> {
    let (metadata, meta_lines) = read_metadata(reader, file)?;
    let io_err = |line: u64| move |e: std::io::Error| DataError::io(Location::line(file, line), e);
    let mut header = Vec::new();
    reader.read_until(b'\n', &mut header).map_err(io_err(meta_lines + 1))?;
    let plain = plain_csv(&header) && !header.starts_with(b"\xEF\xBB\xBF") && !header.trim_ascii().is_empty();
    if !plain {
        return lines_column(
            std::io::Cursor::new(header).chain(reader),
            file,
            column,
            metadata,
            meta_lines,
        );
    }
    let header_line = meta_lines + 1;
    let text = header.strip_suffix(b"\n").unwrap_or(&header);
    let text = text.strip_suffix(b"\r").unwrap_or(text);
    lone_carriage_return(text, file, header_line)?;
    let names: Vec<String> = text
        .split(|&b| b == b',')
        .map(|h| String::from_utf8_lossy(h.trim_ascii()).into_owned())
        .collect();
    let cols = Columns::find(&names, column, file, header_line)?;
    let mut acc = Accumulated::new(cols.t.is_some(), header_line);
    let batch = 2 * rayon::current_num_threads().max(1);
    loop {
        let mut blocks = Vec::with_capacity(batch);
        let mut quoted = None;
        while blocks.len() < batch {
            let mut bytes = Vec::with_capacity(block + 256);
            let got = (&mut *reader)
                .take(block as u64)
                .read_to_end(&mut bytes)
                .map_err(io_err(acc.line + 1))?;
            if got == 0 {
                break;
            }
            if bytes.last() != Some(&b'\n') {
                reader.read_until(b'\n', &mut bytes).map_err(io_err(acc.line + 1))?;
            }
            if !plain_csv(&bytes) {
                quoted = Some(bytes);
                break;
            }
            blocks.push(bytes);
        }
        let done = blocks.len() < batch;
        use rayon::prelude::*;
        let parsed: Vec<Block> = blocks.par_iter().map(|b| Block::parse(b, &cols, names.len())).collect();
        for block in parsed {
            acc.append(block, &cols, names.len(), file, column)?;
        }
        if let Some(block) = quoted {
            // The rest, from this block's first line on, a line at a time.
            let rest = std::io::Cursor::new(block).chain(reader);
            return acc.finish_with_lines(rest, &cols, names.len(), file, column, metadata);
        }
        if done {
            return acc.into_column(column, metadata, file);
        }
    }
}

/// No quote: fields are cut at every comma.
fn plain_csv(bytes: &[u8]) -> bool {
    memchr::memchr(b'"', bytes).is_none()
}

/// A header with a `\r` that is not before its line end: the file's lines end in lone
/// carriage returns (the old Mac form), which is not read as line ends.
fn lone_carriage_return(header: &[u8], file: &str, line: u64) -> Result<(), DataError> {
    match memchr::memchr(b'\r', header) {
        Some(_) => Err(DataError::format(
            Location::line(file, line),
            "the header holds a carriage return: lines must end with LF or CR LF, not CR alone",
        )),
        None => Ok(()),
    }
}

/// The header's names for a message: at most 12, each at most 40 characters, escaped.
fn names_excerpt(names: &[String]) -> String {
    const SHOWN: usize = 12;
    let mut out: Vec<String> = names
        .iter()
        .take(SHOWN)
        .map(|n| {
            let mut s: String = n.chars().take(40).collect();
            if n.chars().count() > 40 {
                s.push_str("...");
            }
            s.escape_debug().to_string()
        })
        .collect();
    if names.len() > SHOWN {
        out.push(format!("... {} names in all", names.len()));
    }
    out.join(", ")
}

/// Runs `read` on `reader` with its lines bounded to `max_line` bytes; an error that came
/// of a longer line becomes the error that says so, with its line.
fn bounded<R: Read, T>(
    reader: R,
    file: &str,
    max_line: usize,
    read: impl FnOnce(&mut Bounded<R>) -> Result<T, DataError>,
) -> Result<T, DataError> {
    let mut r = Bounded::new(reader, max_line);
    let out = read(&mut r);
    match (out, r.too_long) {
        (Err(_), Some(line)) => Err(DataError::format(
            Location::line(file, line),
            format!(
                "line longer than {max_line} bytes{} without a line end: not a CSV or JSON Lines text (binary data?)",
                if max_line % (1 << 20) == 0 {
                    format!(" ({} MiB)", max_line >> 20)
                } else {
                    String::new()
                }
            ),
        )),
        (out, _) => out,
    }
}

/// A reader that hands out no line longer than `max` bytes (without its `\n`): past that it
/// fails, and records the line (1-based), so nothing above it holds more of a line than that.
struct Bounded<R> {
    inner: R,
    /// Its own buffer, at most `max` bytes, so every line wholly inside it is short enough.
    buf: Box<[u8]>,
    pos: usize,
    end: usize,
    /// Line ends handed out and consumed.
    lines: u64,
    /// Bytes consumed since the last line end.
    run: usize,
    max: usize,
    too_long: Option<u64>,
}

impl<R: Read> Bounded<R> {
    fn new(inner: R, max: usize) -> Self {
        Bounded {
            inner,
            buf: vec![0; max.clamp(1, 1 << 20)].into_boxed_slice(),
            pos: 0,
            end: 0,
            lines: 0,
            run: 0,
            max,
            too_long: None,
        }
    }
}

impl<R: Read> Read for Bounded<R> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let avail = self.fill_buf()?;
        let n = avail.len().min(out.len());
        out[..n].copy_from_slice(&avail[..n]);
        self.consume(n);
        Ok(n)
    }
}

impl<R: Read> BufRead for Bounded<R> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        if self.run > self.max {
            let line = self.lines + 1;
            self.too_long = Some(line);
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("line {line} is longer than {} bytes", self.max),
            ));
        }
        if self.pos == self.end {
            self.pos = 0;
            self.end = loop {
                match self.inner.read(&mut self.buf) {
                    Ok(n) => break n,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) => return Err(e),
                }
            };
        }
        let avail = &self.buf[self.pos..self.end];
        // The current line may take `room` more bytes before it is one too long; a line that
        // starts inside the buffer is no longer than the buffer, which is at most `max`.
        let room = self.max + 1 - self.run;
        let head = &avail[..avail.len().min(room)];
        let n = if memchr::memchr(b'\n', head).is_some() {
            avail.len()
        } else {
            head.len()
        };
        Ok(&avail[..n])
    }

    fn consume(&mut self, n: usize) {
        let done = &self.buf[self.pos..self.pos + n];
        match memchr::memrchr(b'\n', done) {
            Some(last) => {
                self.lines += memchr::memchr_iter(b'\n', done).count() as u64;
                self.run = n - last - 1;
            }
            None => self.run += n,
        }
        self.pos += n;
    }
}

/// Bytes a block of plain CSV holds before it is cut at the next line end.
const BLOCK: usize = 1 << 22;

/// Where the two columns read are.
struct Columns {
    /// The value column (0-based).
    v: usize,
    /// `t_s`, when there is one.
    t: Option<usize>,
}

impl Columns {
    fn find(names: &[String], column: &str, file: &str, header_line: u64) -> Result<Columns, DataError> {
        let v = names.iter().position(|h| h == column).ok_or_else(|| {
            DataError::format(
                Location::line(file, header_line),
                format!("no column `{column}` (the header has: {})", names_excerpt(names)),
            )
        })?;
        Ok(Columns {
            v,
            t: names.iter().position(|h| h == "t_s"),
        })
    }
}

/// What went wrong on a line of a block, before the line number is known.
enum Fault {
    /// The row has this many fields.
    Ragged(usize),
    /// The cell in this column (0-based) is not a finite number (the error is built again on
    /// merging, with its line).
    Cell(usize, Vec<u8>),
    /// `t_s` (as written) is not above the row before's.
    Time(Vec<u8>, f64),
}

/// One block parsed: values (and times) of its rows, the lines it spans, and where it stopped.
struct Block {
    values: Vec<f64>,
    times: Vec<f64>,
    /// Lines in the block (the last one may lack its `\n`).
    lines: u64,
    /// The first fault: the block-relative line (1-based) and what.
    fault: Option<(u64, Fault)>,
    /// The block-relative line and the `t_s` text of the first row, for the time check
    /// across blocks.
    first_row: (u64, Vec<u8>),
}

impl Block {
    fn parse(bytes: &[u8], cols: &Columns, width: usize) -> Block {
        let rows = bytes.len() / 16;
        let mut b = Block {
            values: Vec::with_capacity(rows),
            times: Vec::with_capacity(if cols.t.is_some() { rows } else { 0 }),
            lines: 0,
            fault: None,
            first_row: (0, Vec::new()),
        };
        let mut last_t = f64::NEG_INFINITY;
        // Line ends and commas found with memchr (vectorised); a closure-per-byte split was
        // a fifth of the time on 10^7 rows.
        let mut start = 0;
        while start < bytes.len() {
            let end = memchr::memchr(b'\n', &bytes[start..]).map_or(bytes.len(), |i| start + i);
            let line = &bytes[start..end];
            start = end + 1;
            b.lines += 1;
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            if line.is_empty() {
                continue; // a blank line is no record
            }
            let (mut v_cell, mut t_cell, mut n): (&[u8], &[u8], usize) = (b"", b"", 0);
            let mut from = 0;
            for cut in memchr::memchr_iter(b',', line).chain(std::iter::once(line.len())) {
                let cell = &line[from..cut];
                if n == cols.v {
                    v_cell = cell;
                }
                if Some(n) == cols.t {
                    t_cell = cell;
                }
                n += 1;
                from = cut + 1;
            }
            if n != width {
                b.fault = Some((b.lines, Fault::Ragged(n)));
                return b;
            }
            let raw = v_cell.trim_ascii();
            let v = if raw.is_empty() || raw.eq_ignore_ascii_case(b"nan") {
                f64::NAN
            } else {
                match parse_number(v_cell, cols.v, "", "", 0) {
                    Ok(v) => v,
                    Err(_) => {
                        b.fault = Some((b.lines, Fault::Cell(cols.v, v_cell.to_vec())));
                        return b;
                    }
                }
            };
            if let Some(tc) = cols.t {
                let Ok(t) = parse_number(t_cell, tc, "t_s", "", 0) else {
                    b.fault = Some((b.lines, Fault::Cell(tc, t_cell.to_vec())));
                    return b;
                };
                if t <= last_t {
                    b.fault = Some((b.lines, Fault::Time(t_cell.to_vec(), last_t)));
                    return b;
                }
                if b.times.is_empty() {
                    b.first_row = (b.lines, t_cell.to_vec());
                }
                last_t = t;
                b.times.push(t);
            }
            b.values.push(v);
        }
        b
    }
}

/// The column so far, across blocks.
struct Accumulated {
    values: Vec<f64>,
    times: Option<Vec<f64>>,
    /// The last file line consumed (1-based).
    line: u64,
    header_line: u64,
}

fn time_error(file: &str, line: u64, tc: usize, raw: &[u8], last: f64) -> DataError {
    DataError::value(
        Location::cell(file, line, tc + 1, "t_s"),
        String::from_utf8_lossy(raw),
        format!("time must increase (previous row: {last})"),
    )
}

fn ragged_error(file: &str, line: u64, len: usize, width: usize) -> DataError {
    DataError::format(
        Location::line(file, line),
        format!("row has {len} fields, the header has {width} (wrong delimiter or a truncated line?)"),
    )
}

impl Accumulated {
    fn new(has_time: bool, header_line: u64) -> Accumulated {
        Accumulated {
            values: Vec::new(),
            times: has_time.then(Vec::new),
            line: header_line,
            header_line,
        }
    }

    fn append(&mut self, b: Block, cols: &Columns, width: usize, file: &str, column: &str) -> Result<(), DataError> {
        if let (Some(tc), Some(ts)) = (cols.t, self.times.as_mut()) {
            // The block's first row against the last one before it (the block checked the rest).
            if let (Some(&first), Some(&last)) = (b.times.first(), ts.last()) {
                if first <= last {
                    return Err(time_error(file, self.line + b.first_row.0, tc, &b.first_row.1, last));
                }
            }
            ts.extend_from_slice(&b.times);
        }
        self.values.extend_from_slice(&b.values);
        if let Some((rel, fault)) = b.fault {
            let line = self.line + rel;
            return Err(match fault {
                Fault::Ragged(len) => ragged_error(file, line, len, width),
                Fault::Time(raw, last) => time_error(file, line, cols.t.unwrap_or(0), &raw, last),
                Fault::Cell(c, raw) => {
                    let name = if c == cols.v { column } else { "t_s" };
                    match parse_number(&raw, c, name, file, line) {
                        Err(e) => e,
                        Ok(_) => {
                            DataError::format(Location::line(file, line), "internal: a cell parsed twice differently")
                        }
                    }
                }
            });
        }
        self.line += b.lines;
        Ok(())
    }

    /// Reads the rest a line at a time, continuing the line count and the time check.
    fn finish_with_lines<R: BufRead>(
        mut self,
        mut rest: R,
        cols: &Columns,
        width: usize,
        file: &str,
        column: &str,
        metadata: Metadata,
    ) -> Result<Column, DataError> {
        let mut buf = Vec::new();
        loop {
            buf.clear();
            let line = self.line + 1;
            if rest
                .read_until(b'\n', &mut buf)
                .map_err(|e| DataError::io(Location::line(file, line), e))?
                == 0
            {
                break;
            }
            self.line = line;
            let text = buf.strip_suffix(b"\n").unwrap_or(&buf);
            let text = text.strip_suffix(b"\r").unwrap_or(text);
            if text.is_empty() {
                continue; // a blank line is no record
            }
            let cells = split_csv_line(text)
                .map_err(|msg| DataError::value(Location::line(file, line), String::from_utf8_lossy(text), msg))?;
            if cells.len() != width {
                return Err(ragged_error(file, line, cells.len(), width));
            }
            self.push_record(&cells, line, cols, column, file)?;
        }
        self.into_column(column, metadata, file)
    }

    fn push_record(
        &mut self,
        cells: &[Cow<'_, [u8]>],
        line: u64,
        cols: &Columns,
        column: &str,
        file: &str,
    ) -> Result<(), DataError> {
        let cell = &cells[cols.v];
        let raw = cell.trim_ascii();
        let v = if raw.is_empty() || raw.eq_ignore_ascii_case(b"nan") {
            f64::NAN
        } else {
            parse_number(cell, cols.v, column, file, line)?
        };
        if let (Some(tc), Some(ts)) = (cols.t, self.times.as_mut()) {
            let t = parse_number(&cells[tc], tc, "t_s", file, line)?;
            let last = ts.last().copied().unwrap_or(f64::NEG_INFINITY);
            if t <= last {
                return Err(time_error(file, line, tc, &cells[tc], last));
            }
            ts.push(t);
        }
        self.values.push(v);
        Ok(())
    }

    fn into_column(self, column: &str, metadata: Metadata, file: &str) -> Result<Column, DataError> {
        if self.values.is_empty() {
            return Err(DataError::format(Location::file(file), "no data rows"));
        }
        Ok(Column {
            name: column.to_string(),
            values: self.values,
            t_s: self.times,
            metadata,
            first_line: self.header_line + 1,
        })
    }
}

/// The CSV from its header on, a line at a time (quoted fields within a line, blank lines
/// skipped). `reader` is positioned at the header; `meta_lines` lines came before it.
fn lines_column<R: BufRead>(
    mut reader: R,
    file: &str,
    column: &str,
    metadata: Metadata,
    meta_lines: u64,
) -> Result<Column, DataError> {
    let mut buf = Vec::new();
    let mut line = meta_lines;
    let names = loop {
        buf.clear();
        if reader
            .read_until(b'\n', &mut buf)
            .map_err(|e| DataError::io(Location::line(file, line + 1), e))?
            == 0
        {
            return Err(DataError::format(Location::file(file), "no header line"));
        }
        line += 1;
        let text = buf.strip_suffix(b"\n").unwrap_or(&buf);
        let text = text.strip_suffix(b"\r").unwrap_or(text);
        let text = text.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(text);
        if text.is_empty() {
            continue;
        }
        lone_carriage_return(text, file, line)?;
        let cells = split_csv_line(text)
            .map_err(|msg| DataError::value(Location::line(file, line), String::from_utf8_lossy(text), msg))?;
        break cells
            .iter()
            .map(|h| String::from_utf8_lossy(h.trim_ascii()).into_owned())
            .collect::<Vec<String>>();
    };
    let cols = Columns::find(&names, column, file, line)?;
    Accumulated::new(cols.t.is_some(), line).finish_with_lines(reader, &cols, names.len(), file, column, metadata)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str, col: &str) -> Result<Column, DataError> {
        read_column(std::io::Cursor::new(text.as_bytes()), "x.csv", col)
    }

    #[test]
    fn reads_a_column_with_gaps_and_metadata() {
        let c = read("# rate = 1\nt_s,y,z\n0,1.5,a\n1,,b\n2,NaN,c\n3,-2e-3,d\n", "y").unwrap();
        assert_eq!(c.values.len(), 4);
        assert_eq!(c.values[0], 1.5);
        assert!(c.values[1].is_nan() && c.values[2].is_nan());
        assert_eq!(c.values[3], -2e-3);
        assert_eq!(c.t_s.unwrap(), vec![0.0, 1.0, 2.0, 3.0]);
        assert_eq!(c.first_line, 3);
    }

    #[test]
    fn errors_name_line_column_and_value() {
        let e = read("t_s,y\n0,1\n1,abc\n", "y").unwrap_err().to_string();
        assert!(e.contains("x.csv:3:2") && e.contains("abc"), "{e}");
        let e = read("t_s,y\n0,1\n0,2\n", "y").unwrap_err().to_string();
        assert!(e.contains("x.csv:3:1") && e.contains("increase"), "{e}");
        let e = read("t_s,y\n0,1\n", "w").unwrap_err().to_string();
        assert!(e.contains("no column `w`"), "{e}");
        assert!(read("t_s,y\n", "y").is_err());
    }

    fn read_column_in_blocks<R: BufRead>(r: R, file: &str, col: &str, block: usize) -> Result<Column, DataError> {
        bounded(r, file, MAX_LINE, |b| csv_column(b, file, col, block))
    }

    /// The block reader against the line reader on the same text: equal columns, or equal
    /// errors (lines counted alike).
    fn same_as_lines(text: &str, col: &str, block: usize) -> Result<(), String> {
        let fast = read_column_in_blocks(std::io::Cursor::new(text.as_bytes()), "x.csv", col, block);
        let reference = read_column_lines(std::io::Cursor::new(text.as_bytes()), "x.csv", col);
        let bits = |c: &Column| {
            let v: Vec<u64> = c.values.iter().map(|x| x.to_bits()).collect();
            (v, c.t_s.clone(), c.first_line, c.metadata.clone())
        };
        match (fast, reference) {
            (Ok(a), Ok(b)) if bits(&a) == bits(&b) => Ok(()),
            (Err(a), Err(b)) if a.to_string() == b.to_string() => Ok(()),
            (a, b) => Err(format!("block {block}: {a:?}\n  lines: {b:?}")),
        }
    }

    #[test]
    fn an_error_after_blank_lines_names_the_file_line() {
        for block in [1, 4, 1 << 20] {
            let e = read_column_in_blocks(std::io::Cursor::new(&b"t_s,y\n0,1\n\n\n1,x\n"[..]), "x.csv", "y", block);
            let e = e.unwrap_err().to_string();
            assert!(e.starts_with("x.csv:5:2") && e.contains("`x`"), "{e}");
            let e = read_column_in_blocks(
                std::io::Cursor::new(&b"t_s,y\r\n0,1\r\n1,x\r\n"[..]),
                "x.csv",
                "y",
                block,
            );
            let e = e.unwrap_err().to_string();
            assert!(e.starts_with("x.csv:3:2"), "{e}");
        }
    }

    #[test]
    fn blocks_read_what_the_line_reader_reads() {
        let cases = [
            "t_s,y\n0,1\n1,2\n2,3\n",
            "t_s,y\r\n0,1\r\n\r\n1, 2 \r\n2,3",
            "# a = 1\nt_s, y ,z\n0,1,a\n\n\n1,,b\n2,nan,c\n3,4,d\n",
            "t_s,y\n0,1\n1,2,3\n",
            "t_s,y\n0,1\n1\n",
            "t_s,y\n0,1\n1,x\n",
            "t_s,y\n0,1\n1,2\n1,3\n",
            "t_s,y\n0,1\n1,2\n\"2\",3\n3,\"4\"\n",
            "t_s,y\n0,1\n1,\"a,b\"\n",
            "\"t_s\",\"y\"\n0,1\n",
            "y\n1\n2\n-3e-2\n",
            "t_s,y\n",
            "t_s,y\n0,inf\n",
        ];
        for text in cases {
            for block in [1, 2, 3, 5, 8, 13, 64, 1 << 20] {
                same_as_lines(text, "y", block).unwrap();
            }
        }
    }

    proptest::proptest! {
        #[test]
        fn blocks_agree_with_the_line_reader_on_any_text(
            body in proptest::collection::vec(proptest::sample::select(vec![
                "0", "1", "2", "7", ".", "-", "e", ",", ",", "\n", "\n", "\r", " ", "\"", "x", "nan", "",
            ]), 0..80),
            rising in proptest::collection::vec(0u8..40, 0..20),
            block in 1usize..40,
        ) {
            // Arbitrary text, and mostly well-formed rows with rising times.
            let text = format!("t_s,y\n{}", body.concat());
            same_as_lines(&text, "y", block).map_err(proptest::test_runner::TestCaseError::fail)?;
            let mut t = 0u32;
            let rows: String = rising.iter().map(|&d| { t += u32::from(d); format!("{t},{d}\n") }).collect();
            let text = format!("# k = v\nt_s,y\n{rows}");
            same_as_lines(&text, "y", block).map_err(proptest::test_runner::TestCaseError::fail)?;
        }
    }

    #[test]
    fn json_lines_logs_by_name_or_content() {
        let text = "# gyrosurvey-log 1\n{\"t_s\": 0, \"gyro_dph\": 1.5}\n{\"t_s\": 0.1, \"gyro_dph\": null}\n";
        for name in ["a.jsonl", "a.log"] {
            let c = read_column_from(
                std::io::Cursor::new(text.as_bytes()),
                std::path::Path::new(name),
                name,
                "gyro_dph",
            )
            .unwrap();
            assert_eq!(c.values[0], 1.5);
            assert!(c.values[1].is_nan());
            assert_eq!(c.t_s.unwrap(), vec![0.0, 0.1]);
            assert_eq!(c.first_line, 2);
        }
        let bad = "{\"t_s\": 0, \"gyro_dph\": \"x\"}\n";
        let e = read_column_jsonl(std::io::Cursor::new(bad.as_bytes()), "b.jsonl", "gyro_dph")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("b.jsonl:1") && e.contains("`gyro_dph` is not a finite number"),
            "{e}"
        );
    }

    #[test]
    fn a_line_longer_than_the_bound_is_refused_with_its_line() {
        for text in [
            "t_s,y\n0,1\n1,22222222222\n2,3\n",
            "t_s,y\n0,1\n1,2222222222222222222222",
            "# meta = 12345678901234567\n",
        ] {
            let e = bounded(std::io::Cursor::new(text.as_bytes()), "x.csv", 12, |b| {
                csv_column(b, "x.csv", "y", 4)
            })
            .unwrap_err()
            .to_string();
            assert!(e.contains("line longer than 12 bytes"), "{text:?}: {e}");
            let line = if text.starts_with('#') { 1 } else { 3 };
            assert!(e.starts_with(&format!("x.csv:{line}: ")), "{text:?}: {e}");
        }
        // A line of exactly the bound is read.
        let c = bounded(
            std::io::Cursor::new(&b"t_s,y\n0,1\n1,2.00000000\n"[..]),
            "x.csv",
            12,
            |b| csv_column(b, "x.csv", "y", 4),
        )
        .unwrap();
        assert_eq!(c.values, vec![1.0, 2.0]);
        let e = bounded(
            std::io::Cursor::new(&b"{\"y\": 1}\n{\"y\": 2222222222222}\n"[..]),
            "x.jsonl",
            12,
            |b| jsonl_column(b, "x.jsonl", "y"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("x.jsonl:2: line longer than 12 bytes"), "{e}");
    }

    #[test]
    fn an_unclosed_quote_is_refused_on_its_line() {
        let text = "t_s,y,mark\n0,1,a\n1,2,\"oops\n2,3,b\n3,4,c\"\n4,5,d\n";
        for block in [1, 4, 1 << 20] {
            let e = read_column_in_blocks(std::io::Cursor::new(text.as_bytes()), "x.csv", "y", block)
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("x.csv:3: a quoted field is not closed on its line"),
                "{e}"
            );
        }
        let c = read("t_s,y,mark\n0,1,\"a, b\"\n1,\"2\",\"say \"\"hi\"\"\"\n", "y").unwrap();
        assert_eq!(c.values, vec![1.0, 2.0]);
    }

    #[test]
    fn a_header_of_many_names_is_shown_in_part() {
        let header: Vec<String> = (0..500).map(|k| format!("c{k}{}", "x".repeat(100))).collect();
        let text = format!("{}\n1\n", header.join(","));
        let e = read(&text, "y").unwrap_err().to_string();
        assert!(e.len() < 1000 && e.contains("... 500 names in all"), "{e}");
        let e = read("t_s,y\r0,1\r1,2\r", "y").unwrap_err().to_string();
        assert!(e.contains("not CR alone"), "{e}");
    }

    #[test]
    fn a_json_lines_meta_object_is_metadata() {
        let text = "{\"meta\": {\"kind\": \"gyrosurvey-log 1\", \"sample_rate_hz\": \"100\", \"seed\": 3}}\n\
                    {\"t_s\": 0, \"gyro_dph\": 1.5}\n# a comment\n\n{\"t_s\": 0.01, \"gyro_dph\": 2.5}\n";
        let c = read_column_jsonl(std::io::Cursor::new(text.as_bytes()), "a.jsonl", "gyro_dph").unwrap();
        assert_eq!(c.values, vec![1.5, 2.5]);
        assert_eq!(c.first_line, 2);
        assert_eq!(c.metadata.kind.as_deref(), Some("gyrosurvey-log 1"));
        assert_eq!(c.metadata.get("sample_rate_hz"), Some("100"));
        assert_eq!(c.metadata.get("seed"), Some("3"));
        // Only a first object is metadata; a later one is a sample without the column.
        let late = "{\"t_s\": 0, \"gyro_dph\": 1.5}\n{\"meta\": {}}\n";
        let e = read_column_jsonl(std::io::Cursor::new(late.as_bytes()), "a.jsonl", "gyro_dph").unwrap_err();
        assert!(e.to_string().contains("`t_s` is in some objects"), "{e}");
        let only = "{\"meta\": {\"a\": 1}}\n";
        let e = read_column_jsonl(std::io::Cursor::new(only.as_bytes()), "a.jsonl", "gyro_dph").unwrap_err();
        assert!(e.to_string().contains("no sample objects"), "{e}");
    }
}
