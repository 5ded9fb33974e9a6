//! Text inputs, opened and read within stated bounds (docs/FORMATS.md, "Sizes"):
//!
//! - **The byte-order mark.** A UTF-8 byte-order mark (`EF BB BF`) at the start of an
//!   input is skipped where the input is opened ([`open`], [`read_small`], and
//!   `survey::Input`, which uses [`bom_len`]), once, whatever the format: the readers never
//!   see it.
//! - **Lines** of the line-based formats (raw logs, position summaries, stations files,
//!   metadata) are at most [`MAX_LINE_BYTES`]; a longer one is an error naming the file
//!   and the line, and nothing longer is ever held in memory ([`Lines`], [`read_line`]).
//! - **Small files** (calibration, sensor specification, error model, Allan result) are
//!   read whole by [`read_small`], at most [`MAX_SMALL_FILE_BYTES`]: a larger file, or one
//!   that never ends (`/dev/zero`), is refused once that much has been read.
//! - **CSV lines** of the project's files are split by one rule ([`split_csv_line`]):
//!   comma-separated, a field may be quoted (`"a, b"`, `""` for a quote) but not span
//!   lines, so a quote left open is an error on its own line and cannot swallow the rest
//!   of the file ([`CsvRecords`]).

use crate::error::{DataError, Location};
use std::borrow::Cow;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

/// The longest line (bytes, without its line end) of a line-based input: 1 MiB.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// The largest small file (bytes) [`read_small`] reads: 16 MiB.
pub const MAX_SMALL_FILE_BYTES: usize = 16 << 20;

/// The UTF-8 byte-order mark.
pub const BOM: &[u8; 3] = b"\xEF\xBB\xBF";

/// Bytes of a byte-order mark at the start of `prefix` (3 or 0).
pub fn bom_len(prefix: &[u8]) -> usize {
    if prefix.starts_with(BOM) {
        BOM.len()
    } else {
        0
    }
}

/// Skips a byte-order mark at the start of `reader`, if there is one (in its first
/// buffer: the input just opened).
pub fn skip_bom<R: BufRead + ?Sized>(reader: &mut R) -> std::io::Result<()> {
    if reader.fill_buf()?.starts_with(BOM) {
        reader.consume(BOM.len());
    }
    Ok(())
}

/// Opens the file at `path` as text: buffered, its byte-order mark skipped.
pub fn open(path: &Path) -> std::io::Result<BufReader<std::fs::File>> {
    let mut r = BufReader::with_capacity(1 << 16, std::fs::File::open(path)?);
    skip_bom(&mut r)?;
    Ok(r)
}

/// `1 MiB` for a byte count that is a whole number of MiB (the bounds), else bytes.
fn size_text(bytes: usize) -> String {
    if bytes % (1 << 20) == 0 {
        format!("{} MiB", bytes >> 20)
    } else {
        format!("{bytes} bytes")
    }
}

/// The error of a line longer than [`MAX_LINE_BYTES`]: `line` of `file`.
pub fn line_too_long(file: &str, line: u64) -> DataError {
    DataError::format(
        Location::line(file, line),
        format!(
            "a line longer than the {} a line may have (binary data, or not a text file?)",
            size_text(MAX_LINE_BYTES)
        ),
    )
}

/// Reads a small text file whole: at most [`MAX_SMALL_FILE_BYTES`], UTF-8, its byte-order
/// mark removed. `what` names the kind of file, with its article, in the errors (`a
/// calibration file`): `FILE: larger than the 16 MiB a calibration file may have`.
pub fn read_small(path: &Path, what: &str) -> Result<String, DataError> {
    let name = path.display().to_string();
    let io = |e| DataError::io(Location::file(&name), e);
    let too_large = || {
        DataError::format(
            Location::file(&name),
            format!("larger than the {} {what} may have", size_text(MAX_SMALL_FILE_BYTES)),
        )
    };
    let f = std::fs::File::open(path).map_err(io)?;
    let known = f.metadata().ok().filter(|m| m.is_file()).map(|m| m.len());
    if known.is_some_and(|n| n > MAX_SMALL_FILE_BYTES as u64) {
        return Err(too_large());
    }
    // A file that is not a regular one (a device, a pipe) may never end: the same bound.
    let mut bytes = Vec::with_capacity(known.map_or(1 << 16, |n| n as usize + 1));
    f.take(MAX_SMALL_FILE_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() > MAX_SMALL_FILE_BYTES {
        return Err(too_large());
    }
    let start = bom_len(&bytes);
    match std::str::from_utf8(&bytes[start..]) {
        Ok(text) => Ok(text.to_string()),
        Err(e) => {
            let before = &bytes[start..start + e.valid_up_to()];
            let line = memchr::memchr_iter(b'\n', before).count() as u64 + 1;
            let line_start = memchr::memrchr(b'\n', before).map_or(0, |i| i + 1);
            let column = String::from_utf8_lossy(&before[line_start..]).chars().count() + 1;
            Err(DataError::format(
                Location::cell(&name, line, column, ""),
                format!("{what} is UTF-8 text; this is not (binary data?)"),
            ))
        }
    }
}

/// Reads one line into `buf` (appended, through its `\n` if it has one), at most
/// [`MAX_LINE_BYTES`] before the line feed; returns the bytes read, 0 at the end of the
/// input. `file` and `line` (the number of the line being read) name it in errors. Where
/// lines are read one at a time from a [`BufRead`] (the metadata block, a header), this is
/// the bounded `read_until`.
pub fn read_line<R: BufRead + ?Sized>(r: &mut R, buf: &mut Vec<u8>, file: &str, line: u64) -> Result<usize, DataError> {
    let mut taken = 0usize;
    loop {
        let avail = match r.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(DataError::io(Location::line(file, line), e)),
        };
        if avail.is_empty() {
            return Ok(taken);
        }
        match memchr::memchr(b'\n', avail) {
            Some(i) if taken + i <= MAX_LINE_BYTES => {
                buf.extend_from_slice(&avail[..=i]);
                r.consume(i + 1);
                return Ok(taken + i + 1);
            }
            Some(_) => return Err(line_too_long(file, line)),
            None if taken + avail.len() > MAX_LINE_BYTES => return Err(line_too_long(file, line)),
            None => {
                let n = avail.len();
                buf.extend_from_slice(avail);
                r.consume(n);
                taken += n;
            }
        }
    }
}

/// Why [`Lines::next_line`] gave no line.
#[derive(Debug)]
pub enum LineError {
    /// The reader failed.
    Io(std::io::Error),
    /// The line is longer than [`MAX_LINE_BYTES`].
    TooLong,
}

impl LineError {
    /// The error as a data error at `line` of `file`.
    pub fn at(self, file: &str, line: u64) -> DataError {
        match self {
            LineError::Io(e) => DataError::io(Location::line(file, line), e),
            LineError::TooLong => line_too_long(file, line),
        }
    }
}

/// Lines out of a reader through one reusable buffer (no allocation per line), each at
/// most [`MAX_LINE_BYTES`]: the memory stays bounded whatever the input.
pub struct Lines<R> {
    inner: R,
    buf: Vec<u8>,
    pos: usize,
    end: usize,
    eof: bool,
    bytes: u64,
}

/// One line of [`Lines`]: its byte range in the buffer, and whether it ended with a line
/// feed.
#[derive(Debug, Clone, Copy)]
pub struct LineSpan {
    start: usize,
    end: usize,
    /// The line ended with `\n` (false: the input's last line, cut or without a line end).
    pub terminated: bool,
}

impl<R: Read> Lines<R> {
    pub fn new(inner: R) -> Self {
        Lines {
            inner,
            buf: vec![0; 1 << 18],
            pos: 0,
            end: 0,
            eof: false,
            bytes: 0,
        }
    }

    /// Bytes taken from the reader so far.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// The next line without its `\n` (and `\r`); None at the end of the input.
    pub fn next_line(&mut self) -> Result<Option<LineSpan>, LineError> {
        let mut scanned = self.pos;
        loop {
            if let Some(i) = memchr::memchr(b'\n', &self.buf[scanned..self.end]) {
                let start = self.pos;
                let mut end = scanned + i;
                if end - start > MAX_LINE_BYTES {
                    return Err(LineError::TooLong);
                }
                self.pos = end + 1;
                if end > start && self.buf[end - 1] == b'\r' {
                    end -= 1;
                }
                return Ok(Some(LineSpan {
                    start,
                    end,
                    terminated: true,
                }));
            }
            if self.eof {
                if self.pos == self.end {
                    return Ok(None);
                }
                let start = self.pos;
                self.pos = self.end;
                return Ok(Some(LineSpan {
                    start,
                    end: self.end,
                    terminated: false,
                }));
            }
            if self.pos > 0 {
                self.buf.copy_within(self.pos..self.end, 0);
                self.end -= self.pos;
                self.pos = 0;
            }
            scanned = self.end;
            if self.end == self.buf.len() {
                // Room for a longest line and its line feed.
                if self.buf.len() > MAX_LINE_BYTES {
                    return Err(LineError::TooLong);
                }
                self.buf.resize((2 * self.buf.len()).min(MAX_LINE_BYTES + 1), 0);
            }
            match self.inner.read(&mut self.buf[self.end..]) {
                Ok(0) => self.eof = true,
                Ok(n) => {
                    self.end += n;
                    self.bytes += n as u64;
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(LineError::Io(e)),
            }
        }
    }

    /// The bytes of a line [`Lines::next_line`] returned (valid until the next call).
    pub fn get(&self, l: &LineSpan) -> &[u8] {
        &self.buf[l.start..l.end]
    }
}

/// Why a line does not split: a quote left open on its line.
pub const OPEN_QUOTE: &str = "a quoted field is not closed on its line (a field may be quoted but not span lines)";

/// Splits one CSV line with quoting (RFC 4180 within a line): `"a, b"` is one field and
/// `""` inside quotes is a quote; blanks before an opening quote and after a closing one
/// are dropped. A quote not closed on the line ([`OPEN_QUOTE`]) or text after a closing
/// quote is an error.
pub fn split_csv_line(line: &[u8]) -> Result<Vec<Cow<'_, [u8]>>, &'static str> {
    let mut out = Vec::new();
    let mut i = 0;
    loop {
        let rest = &line[i..];
        let lead = rest.iter().take_while(|b| matches!(b, b' ' | b'\t')).count();
        if rest.get(lead) == Some(&b'"') {
            let mut field = Vec::new();
            let mut j = i + lead + 1;
            loop {
                match line.get(j) {
                    None => return Err(OPEN_QUOTE),
                    Some(b'"') if line.get(j + 1) == Some(&b'"') => {
                        field.push(b'"');
                        j += 2;
                    }
                    Some(b'"') => {
                        j += 1;
                        break;
                    }
                    Some(&b) => {
                        field.push(b);
                        j += 1;
                    }
                }
            }
            while line.get(j) == Some(&b' ') {
                j += 1;
            }
            out.push(Cow::Owned(field));
            match line.get(j) {
                None => return Ok(out),
                Some(b',') => i = j + 1,
                Some(_) => return Err("text after a closing quote"),
            }
        } else {
            match memchr::memchr(b',', rest) {
                Some(k) => {
                    out.push(Cow::Borrowed(&rest[..k]));
                    i += k + 1;
                }
                None => {
                    out.push(Cow::Borrowed(rest));
                    return Ok(out);
                }
            }
        }
    }
}

/// The first name that appears twice: (its second place, its first), 0-based; empty names
/// are not compared. Linear (a hash set), whatever the number of names.
pub fn first_duplicate<S: AsRef<str>>(names: &[S]) -> Option<(usize, usize)> {
    let mut seen = std::collections::HashMap::with_capacity(names.len());
    for (i, n) in names.iter().enumerate() {
        let n = n.as_ref();
        if n.is_empty() {
            continue;
        }
        if let Some(&first) = seen.get(n) {
            return Some((i, first));
        }
        seen.insert(n, i);
    }
    None
}

/// The error of a column named twice in the header on `line`: at the second one.
pub fn duplicate_column(file: &str, line: u64, names: &[String], (second, first): (usize, usize)) -> DataError {
    DataError::value(
        Location::cell(file, line, second + 1, &names[second]),
        &names[second],
        format!("the column appears twice in the header (first as column {})", first + 1),
    )
}

/// A record of [`CsvRecords`]: its line (1-based in the file) and its fields.
pub type Record<'a> = (u64, Vec<Cow<'a, [u8]>>);

/// The records of a CSV table after its metadata block, one line a record
/// ([`split_csv_line`]), blank lines skipped, every line bounded by [`MAX_LINE_BYTES`].
pub struct CsvRecords<R> {
    lines: Lines<R>,
    file: String,
    line: u64,
}

impl<R: Read> CsvRecords<R> {
    /// Records of `reader`, whose first line is line `lines_before + 1` of `file`.
    pub fn new(reader: R, file: &str, lines_before: u64) -> Self {
        CsvRecords {
            lines: Lines::new(reader),
            file: file.to_string(),
            line: lines_before,
        }
    }

    /// The line of the record last returned (1-based in the file).
    pub fn line(&self) -> u64 {
        self.line
    }

    /// The next line that is not blank: its number (1-based in the file) and its fields;
    /// None at the end.
    pub fn next_record(&mut self) -> Result<Option<Record<'_>>, DataError> {
        loop {
            let span = match self.lines.next_line() {
                Ok(Some(s)) => s,
                Ok(None) => return Ok(None),
                Err(e) => return Err(e.at(&self.file, self.line + 1)),
            };
            self.line += 1;
            if self.lines.get(&span).iter().all(|b| matches!(b, b' ' | b'\t' | b'\r')) {
                continue;
            }
            let text = self.lines.get(&span);
            return match split_csv_line(text) {
                Ok(cells) => Ok(Some((self.line, cells))),
                Err(why) => Err(DataError::value(
                    Location::line(&self.file, self.line),
                    String::from_utf8_lossy(text),
                    why,
                )),
            };
        }
    }

    /// The header: the first record, its names trimmed; a name given twice is an error.
    /// None for an input without a line that is not blank.
    pub fn header(&mut self) -> Result<Option<Vec<String>>, DataError> {
        let Some((_, cells)) = self.next_record()? else {
            return Ok(None);
        };
        let names: Vec<String> = cells
            .iter()
            .map(|c| String::from_utf8_lossy(c).trim().to_string())
            .collect();
        if let Some(d) = first_duplicate(&names) {
            return Err(duplicate_column(&self.file, self.line, &names, d));
        }
        Ok(Some(names))
    }
}

/// The error of a row whose number of fields is not the header's.
pub fn field_count(file: &str, line: u64, len: usize, width: usize) -> DataError {
    DataError::format(
        Location::line(file, line),
        format!("row has {len} fields, the header has {width} (wrong delimiter or a truncated line?)"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_fields() {
        let cells = split_csv_line(b"1, \"a, \"\"b\"\"\" ,c").unwrap();
        let cells: Vec<&[u8]> = cells.iter().map(|c| c.as_ref()).collect();
        assert_eq!(cells, vec![&b"1"[..], b"a, \"b\"", b"c"]);
        assert_eq!(split_csv_line(b"\"open").unwrap_err(), OPEN_QUOTE);
    }

    #[test]
    fn a_byte_order_mark_is_skipped_once() {
        let (mut a, mut b) = (&b"\xEF\xBB\xBFab"[..], &b"\xEF\xBBab"[..]);
        skip_bom(&mut a).unwrap();
        skip_bom(&mut b).unwrap();
        assert_eq!((a, b), (&b"ab"[..], &b"\xEF\xBBab"[..]));
        assert_eq!((bom_len(BOM), bom_len(b"ab")), (3, 0));
    }

    #[test]
    fn lines_are_bounded() {
        let long = vec![b'x'; MAX_LINE_BYTES + 1];
        let mut l = Lines::new(&long[..]);
        assert!(matches!(l.next_line(), Err(LineError::TooLong)));
        let mut just = vec![b'x'; MAX_LINE_BYTES];
        just.extend_from_slice(b"\nab");
        let mut l = Lines::new(&just[..]);
        let a = l.next_line().unwrap().unwrap();
        assert_eq!(l.get(&a).len(), MAX_LINE_BYTES);
        let b = l.next_line().unwrap().unwrap();
        assert_eq!((l.get(&b), b.terminated), (&b"ab"[..], false));
        assert!(l.next_line().unwrap().is_none());

        let mut r = &just[..];
        let mut buf = Vec::new();
        assert_eq!(read_line(&mut r, &mut buf, "f", 1).unwrap(), MAX_LINE_BYTES + 1);
        let e = read_line(&mut &long[..], &mut Vec::new(), "f", 7)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("f:7: a line longer than the 1 MiB"), "{e}");
        let endless = std::io::repeat(0);
        let e = read_line(&mut BufReader::new(endless), &mut Vec::new(), "z", 1).unwrap_err();
        assert!(e.to_string().contains("1 MiB"), "{e}");
    }

    #[test]
    fn duplicates_are_found_in_linear_time() {
        let mut names: Vec<String> = (0..100_000).map(|i| format!("c{i}")).collect();
        assert_eq!(first_duplicate(&names), None);
        names.push("c5".into());
        assert_eq!(first_duplicate(&names), Some((100_000, 5)));
        assert_eq!(first_duplicate(&["", "a", ""]), None);
    }

    #[test]
    fn an_open_quote_is_refused_on_its_line() {
        let t = "a,b\n1,2\n\n3,\"x\n4,5\n";
        let mut r = CsvRecords::new(t.as_bytes(), "t.csv", 2);
        assert_eq!(r.header().unwrap().unwrap(), vec!["a", "b"]);
        let (line, cells) = r.next_record().unwrap().unwrap();
        assert_eq!((line, cells.len()), (4, 2));
        let e = r.next_record().unwrap_err().to_string();
        assert!(e.starts_with("t.csv:6: a quoted field is not closed"), "{e}");
        let e = CsvRecords::new("a,b,a\n".as_bytes(), "t.csv", 0)
            .header()
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:1:3 (column `a`): the column appears twice"), "{e}");
    }
}
