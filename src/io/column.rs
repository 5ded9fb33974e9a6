//! One numeric column (and `t_s`, when there is one) of a raw log or a plain CSV, for the
//! commands that treat a log as a time series (`allan`). Leading `#` metadata lines are
//! read as in a raw log (docs/FORMATS.md section 1). An empty cell or `NaN` is a missing
//! sample (kept as NaN for the caller to report); anything else that is not a finite
//! number is an error naming file, line, column and value. JSON Lines logs (by name, or
//! sniffed as [`LogFormat::sniff`] does) carry the same keys per object; a `null` or
//! absent value is a missing sample.

use crate::error::{DataError, Location};
use crate::io::log_reader::LogFormat;
use crate::io::meta::{read_metadata, Metadata};
use crate::io::stations_file::{csv_error, parse_cell, parse_number};
use std::io::{BufRead, Read};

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
pub fn read_column_from<R: BufRead>(
    mut reader: R,
    path: &std::path::Path,
    file: &str,
    column: &str,
) -> Result<Column, DataError> {
    let form = match LogFormat::from_path(path) {
        Some(f) => f,
        None => LogFormat::sniff(reader.fill_buf().map_err(|e| DataError::io(Location::file(file), e))?),
    };
    match form {
        LogFormat::Csv => read_column(reader, file, column),
        LogFormat::JsonLines => read_column_jsonl(reader, file, column),
    }
}

/// [`read_column`] for JSON Lines: one object a line, the column and `t_s` by key.
pub fn read_column_jsonl<R: BufRead>(mut reader: R, file: &str, column: &str) -> Result<Column, DataError> {
    let (metadata, meta_lines) = read_metadata(&mut reader, file)?;
    let (mut values, mut times) = (Vec::new(), Vec::new());
    let mut line = meta_lines;
    let mut first_line = None;
    let mut buf = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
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
        if buf.trim_ascii().is_empty() {
            continue;
        }
        let text = String::from_utf8_lossy(buf.trim_ascii()).into_owned();
        let obj: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text)
            .map_err(|e| DataError::value(Location::line(file, line), &text, format!("not a JSON object: {e}")))?;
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
        return Err(DataError::format(Location::file(file), "no data rows"));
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
/// Plain CSV (no `"`, no lone `\r`) is read in blocks of 4 MiB, cut at line ends and
/// parsed in parallel, a few blocks at a time: on 10^7 rows that is most of `allan`'s
/// time otherwise. From the first block holding a quote or a lone `\r` on (quoted fields
/// may hold commas and line ends), and for a header that is quoted, blank or starts with a byte-order
/// mark, the rest goes through the `csv` crate ([`read_column_csv`]). Both give the same
/// values and the same errors (a test compares them on arbitrary text), except the line an
/// error names: the block reader counts the file's lines, the `csv` crate's count leaves out
/// blank lines and lags one on `\r\n` line ends.
///
/// # Errors
/// The column missing from the header, a cell that is neither a number nor empty/NaN, a
/// `t_s` that is missing, not finite or not strictly increasing, a ragged row.
pub fn read_column<R: BufRead>(reader: R, file: &str, column: &str) -> Result<Column, DataError> {
    read_column_in_blocks(reader, file, column, BLOCK)
}

/// [`read_column`] with blocks of `block` bytes (the tests cut small ones).
fn read_column_in_blocks<R: BufRead>(
    mut reader: R,
    file: &str,
    column: &str,
    block: usize,
) -> Result<Column, DataError> {
    let (metadata, meta_lines) = read_metadata(&mut reader, file)?;
    let io_err = |line: u64| move |e: std::io::Error| DataError::io(Location::line(file, line), e);
    let mut header = Vec::new();
    reader.read_until(b'\n', &mut header).map_err(io_err(meta_lines + 1))?;
    let plain = plain_csv(&header) && !header.starts_with(b"\xEF\xBB\xBF") && !header.trim_ascii().is_empty();
    if !plain {
        return read_column_csv(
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
            let got = (&mut reader)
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
            // The rest, from this block's first line on, the slow and general way.
            let rest = std::io::Cursor::new(block).chain(reader);
            return acc.finish_with_csv(rest, &cols, names.len(), file, column, metadata);
        }
        if done {
            return acc.into_column(column, metadata, file);
        }
    }
}

/// No quote and no carriage return but before a line feed: lines are `\n`-terminated and
/// fields are cut at every comma. (The `csv` crate also ends a record at a lone `\r`.)
fn plain_csv(bytes: &[u8]) -> bool {
    memchr::memchr(b'"', bytes).is_none() && memchr::memchr_iter(b'\r', bytes).all(|i| bytes.get(i + 1) == Some(&b'\n'))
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
                format!("no column `{column}` (the header has: {})", names.join(", ")),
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
                continue; // as the csv crate: a blank line is no record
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

    /// Reads the rest with the `csv` crate, continuing the line count and the time check.
    fn finish_with_csv<R: std::io::Read>(
        mut self,
        rest: R,
        cols: &Columns,
        width: usize,
        file: &str,
        column: &str,
        metadata: Metadata,
    ) -> Result<Column, DataError> {
        let mut csv = csv::ReaderBuilder::new().has_headers(false).from_reader(rest);
        let mut rec = csv::ByteRecord::new();
        let start = self.line;
        loop {
            match csv.read_byte_record(&mut rec) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => return Err(csv_error(e, file, start)),
            }
            let line = start + rec.position().map_or(1, |p| p.line());
            if rec.len() != width {
                return Err(ragged_error(file, line, rec.len(), width));
            }
            self.push_record(&rec, line, cols, column, file)?;
        }
        self.into_column(column, metadata, file)
    }

    fn push_record(
        &mut self,
        rec: &csv::ByteRecord,
        line: u64,
        cols: &Columns,
        column: &str,
        file: &str,
    ) -> Result<(), DataError> {
        let raw = rec.get(cols.v).unwrap_or(b"").trim_ascii();
        let v = if raw.is_empty() || raw.eq_ignore_ascii_case(b"nan") {
            f64::NAN
        } else {
            parse_cell(rec, cols.v, column, file, line)?
        };
        if let (Some(tc), Some(ts)) = (cols.t, self.times.as_mut()) {
            let t = parse_cell(rec, tc, "t_s", file, line)?;
            let last = ts.last().copied().unwrap_or(f64::NEG_INFINITY);
            if t <= last {
                return Err(DataError::value(
                    Location::cell(file, line, tc + 1, "t_s"),
                    String::from_utf8_lossy(rec.get(tc).unwrap_or(b"")),
                    format!("time must increase (previous row: {last})"),
                ));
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

/// [`read_column`] entirely through the `csv` crate (quoted fields, a quoted header): also
/// the reference the block reader is tested against. `reader` is positioned at the header.
pub fn read_column_csv<R: std::io::Read>(
    reader: R,
    file: &str,
    column: &str,
    metadata: Metadata,
    meta_lines: u64,
) -> Result<Column, DataError> {
    // No `csv::Trim`: trimming rebuilds every record (two allocations a row); the header
    // names and the two cells read are trimmed here instead.
    let mut csv = csv::ReaderBuilder::new().has_headers(true).from_reader(reader);
    let headers = csv.byte_headers().map_err(|e| csv_error(e, file, meta_lines))?.clone();
    let names: Vec<String> = headers
        .iter()
        .map(|h| String::from_utf8_lossy(h.trim_ascii()).into_owned())
        .collect();
    let header_line = meta_lines + 1;
    let cols = Columns::find(&names, column, file, header_line)?;
    let mut acc = Accumulated::new(cols.t.is_some(), header_line);
    let mut rec = csv::ByteRecord::new();
    while csv
        .read_byte_record(&mut rec)
        .map_err(|e| csv_error(e, file, meta_lines))?
    {
        let line = meta_lines + rec.position().map_or(1, |p| p.line());
        acc.push_record(&rec, line, &cols, column, file)?;
    }
    acc.into_column(column, metadata, file)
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

    /// The block reader against the `csv` crate on the same text: equal columns, or equal errors.
    fn same_as_csv(text: &str, col: &str, block: usize) -> Result<(), String> {
        let fast = read_column_in_blocks(std::io::Cursor::new(text.as_bytes()), "x.csv", col, block);
        let mut r = std::io::Cursor::new(text.as_bytes());
        let reference =
            read_metadata(&mut r, "x.csv").and_then(|(meta, lines)| read_column_csv(r, "x.csv", col, meta, lines));
        let bits = |c: &Column| {
            let v: Vec<u64> = c.values.iter().map(|x| x.to_bits()).collect();
            (v, c.t_s.clone(), c.first_line, c.metadata.clone())
        };
        // The csv crate's line count leaves out blank lines and lags on `\r\n`; the block
        // reader counts the file's lines. Compare line numbers only where both are exact.
        let blank = text.contains("\n\n") || text.contains('\r') || text.starts_with('\n');
        let shown = |e: &DataError| {
            let s = e.to_string();
            match (blank, s.strip_prefix("x.csv:")) {
                (true, Some(rest)) => rest.trim_start_matches(|c: char| c.is_ascii_digit()).to_string(),
                _ => s,
            }
        };
        match (fast, reference) {
            (Ok(a), Ok(b)) if bits(&a) == bits(&b) => Ok(()),
            (Err(a), Err(b)) if shown(&a) == shown(&b) => Ok(()),
            (a, b) => Err(format!("block {block}: {a:?}\n  csv: {b:?}")),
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
    fn blocks_read_what_the_csv_crate_reads() {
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
                same_as_csv(text, "y", block).unwrap();
            }
        }
    }

    proptest::proptest! {
        #[test]
        fn blocks_agree_with_the_csv_crate_on_any_text(
            body in proptest::collection::vec(proptest::sample::select(vec![
                "0", "1", "2", "7", ".", "-", "e", ",", ",", "\n", "\n", "\r", " ", "\"", "x", "nan", "",
            ]), 0..80),
            rising in proptest::collection::vec(0u8..40, 0..20),
            block in 1usize..40,
        ) {
            // Arbitrary text, and mostly well-formed rows with rising times.
            let text = format!("t_s,y\n{}", body.concat());
            same_as_csv(&text, "y", block).map_err(proptest::test_runner::TestCaseError::fail)?;
            let mut t = 0u32;
            let rows: String = rising.iter().map(|&d| { t += u32::from(d); format!("{t},{d}\n") }).collect();
            let text = format!("# k = v\nt_s,y\n{rows}");
            same_as_csv(&text, "y", block).map_err(proptest::test_runner::TestCaseError::fail)?;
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
}
