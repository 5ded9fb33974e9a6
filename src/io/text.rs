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
//! - **Standard input and gzip.** Every input is opened here ([`open_raw`], then
//!   [`decode`]; [`open`] and [`read_small`] do both): the path `-` is standard input
//!   (named `-` in messages, as it was given), and an input whose first two bytes are the
//!   gzip magic (`1f 8b`), whatever its name, is decompressed as it is read, in the same
//!   single pass. The bounds above apply to the decompressed bytes, so a small gzip file
//!   that expands without end (a "gzip bomb") meets them as a plain one would; a corrupt
//!   stream is a read error of that input. Standard input read whole as a small file is
//!   read once and kept: every later [`read_small`] of `-` in the process gets the same
//!   text (a calibration that each of several logs applies).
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

/// The path that means standard input (and, for `-o`, standard output): `-`. Messages
/// name standard input `-`, as it was given.
pub const STDIN: &str = "-";

/// True when `path` is `-`: standard input (standard output for an output).
pub fn is_stdin(path: &Path) -> bool {
    path == Path::new(STDIN)
}

/// An input's bytes, undecoded or decoded ([`open_raw`], [`decode`]).
pub type Source = Box<dyn Read + Send>;

/// A text input opened by [`open`]: buffered, decompressed, its byte-order mark skipped.
pub type Reader = BufReader<Source>;

/// The first two bytes of a gzip stream (RFC 1952).
pub const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// Opens the input at `path` as it is: the file, or standard input for `-`; the file's
/// metadata where it is one (its size, its time). Nothing is decoded ([`decode`]).
pub fn open_raw(path: &Path) -> std::io::Result<(Source, Option<std::fs::Metadata>)> {
    if is_stdin(path) {
        return Ok((Box::new(std::io::stdin()), None));
    }
    let f = std::fs::File::open(path)?;
    let meta = f.metadata().ok();
    Ok((Box::new(f), meta))
}

/// `raw` as the readers see it: decompressed when its first bytes are [`GZIP_MAGIC`]
/// (every member of a multi-member file), as it is otherwise; and whether it was gzip. The
/// magic is looked for in the bytes read here, which are put back in front of the rest
/// (nothing is read twice: a pipe works). A corrupt gzip stream is a read error
/// ([`std::io::ErrorKind::InvalidData`], "not a valid gzip stream: ...") of the reads that
/// meet it; the readers name the input and the line.
pub fn decode<R: Read + Send + 'static>(raw: R) -> std::io::Result<(Source, bool)> {
    let (head, rest) = peel(raw, GZIP_MAGIC.len())?;
    let gzip = head == GZIP_MAGIC;
    let whole = std::io::Cursor::new(head).chain(rest);
    Ok(if gzip {
        (Box::new(Gunzip(flate2::read::MultiGzDecoder::new(whole))), true)
    } else {
        (Box::new(whole), false)
    })
}

/// Reads up to `n` bytes of `r` (fewer only at its end, however the reads come: a pipe may
/// hand one byte at a time), and gives them with the rest of `r`.
fn peel<R: Read>(mut r: R, n: usize) -> std::io::Result<(Vec<u8>, R)> {
    let mut head = Vec::with_capacity(n);
    (&mut r).take(n as u64).read_to_end(&mut head)?;
    Ok((head, r))
}

/// A gzip decoder whose errors say that the stream is not valid gzip.
struct Gunzip<R>(flate2::read::MultiGzDecoder<R>);

impl<R: Read> Read for Gunzip<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.0.read(buf).map_err(|e| match e.kind() {
            std::io::ErrorKind::Interrupted => e,
            std::io::ErrorKind::InvalidInput | std::io::ErrorKind::InvalidData | std::io::ErrorKind::UnexpectedEof => {
                std::io::Error::new(std::io::ErrorKind::InvalidData, format!("not a valid gzip stream: {e}"))
            }
            _ => e,
        })
    }
}

/// Opens the input at `path` (`-`: standard input) as text: decompressed if it is gzip,
/// buffered, its byte-order mark skipped.
pub fn open(path: &Path) -> std::io::Result<Reader> {
    let (raw, _) = open_raw(path)?;
    let (text, _) = decode(raw)?;
    // The reader's first buffer, whole (its first `fill_buf` is what a reader sniffs).
    let (mut head, rest) = peel(text, OPEN_BUFFER)?;
    head.drain(..bom_len(&head));
    let text: Source = Box::new(std::io::Cursor::new(head).chain(rest));
    Ok(BufReader::with_capacity(OPEN_BUFFER, text))
}

/// The buffer of a reader [`open`] gives, bytes: its first holds this much of the input
/// (or all of a shorter one).
pub const OPEN_BUFFER: usize = 1 << 16;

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
    let bytes = small_bytes(path, &name, what)?;
    let bytes = &bytes[..];
    let start = bom_len(bytes);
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

/// Standard input as [`read_small`] read it: its bytes (decompressed), read once.
static STDIN_SMALL: std::sync::Mutex<Option<std::sync::Arc<Vec<u8>>>> = std::sync::Mutex::new(None);

/// The bytes of standard input if [`read_small`] has read it whole (for an input's
/// identity: what was read, decompressed), else None.
pub fn stdin_small() -> Option<std::sync::Arc<Vec<u8>>> {
    STDIN_SMALL.lock().ok()?.clone()
}

/// The bytes of a small input, decompressed, at most [`MAX_SMALL_FILE_BYTES`] of them:
/// standard input once (kept for later calls), a file each time.
fn small_bytes(path: &Path, name: &str, what: &str) -> Result<std::sync::Arc<Vec<u8>>, DataError> {
    let io = |e| DataError::io(Location::file(name), e);
    let too_large = || {
        DataError::format(
            Location::file(name),
            format!("larger than the {} {what} may have", size_text(MAX_SMALL_FILE_BYTES)),
        )
    };
    let mut kept = is_stdin(path).then(|| STDIN_SMALL.lock().unwrap_or_else(std::sync::PoisonError::into_inner));
    if let Some(Some(bytes)) = kept.as_deref() {
        return Ok(std::sync::Arc::clone(bytes));
    }
    let (raw, meta) = open_raw(path).map_err(io)?;
    let known = meta.filter(|m| m.is_file()).map(|m| m.len());
    let (text, gzip) = decode(raw).map_err(io)?;
    // A plain file's length is its text's; a gzip file's text is known only once read.
    if !gzip && known.is_some_and(|n| n > MAX_SMALL_FILE_BYTES as u64) {
        return Err(too_large());
    }
    // A file that is not a regular one (a device, a pipe) may never end, nor may a gzip
    // stream: the same bound on what is read.
    let capacity = known.filter(|_| !gzip).map_or(1 << 16, |n| n as usize + 1);
    let mut bytes = Vec::with_capacity(capacity);
    text.take(MAX_SMALL_FILE_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() > MAX_SMALL_FILE_BYTES {
        return Err(too_large());
    }
    let bytes = std::sync::Arc::new(bytes);
    if let Some(slot) = kept.as_deref_mut() {
        *slot = Some(std::sync::Arc::clone(&bytes));
    }
    Ok(bytes)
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

/// Whether `s` is a calendar date `YYYY-MM-DD` (Gregorian, years 1900 to 2999): the form
/// every date the program reads takes (calibration files, the report's sign-off).
pub fn is_date(s: &str) -> bool {
    let b = s.as_bytes();
    if b.len() != 10 || b[4] != b'-' || b[7] != b'-' {
        return false;
    }
    let digits = |r: std::ops::Range<usize>| -> Option<u32> {
        let t = &s[r];
        t.bytes().all(|c| c.is_ascii_digit()).then(|| t.parse().ok()).flatten()
    };
    let (Some(y), Some(m), Some(d)) = (digits(0..4), digits(5..7), digits(8..10)) else {
        return false;
    };
    let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    let days = match m {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        2 if leap => 29,
        2 => 28,
        _ => return false,
    };
    (1900..=2999).contains(&y) && (1..=days).contains(&d)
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

    /// A reader that hands out one byte a read (a slow pipe).
    struct Trickle(std::collections::VecDeque<u8>);

    impl Read for Trickle {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            match (buf.is_empty(), self.0.pop_front()) {
                (false, Some(b)) => {
                    buf[0] = b;
                    Ok(1)
                }
                _ => Ok(0),
            }
        }
    }

    fn gz(bytes: &[u8]) -> Vec<u8> {
        use std::io::Write;
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        e.write_all(bytes).unwrap();
        e.finish().unwrap()
    }

    #[test]
    fn gzip_is_told_by_its_magic_however_the_bytes_come() {
        let text = b"\xEF\xBB\xBF# a = b\nt_s,x\n1,2\n";
        let packed = gz(text);
        let mut both = packed.clone();
        both.extend_from_slice(&gz(b"3,4\n"));
        for (raw, want_gzip, want) in [
            (&packed[..], true, &text[..]),
            (&text[..], false, &text[..]),
            (&both[..], true, &b"\xEF\xBB\xBF# a = b\nt_s,x\n1,2\n3,4\n"[..]),
            (&b"\x1f"[..], false, &b"\x1f"[..]),
            (&b""[..], false, &b""[..]),
        ] {
            let (mut r, gzip) = decode(Trickle(raw.iter().copied().collect())).unwrap();
            let mut out = Vec::new();
            r.read_to_end(&mut out).unwrap();
            assert_eq!((gzip, &out[..]), (want_gzip, want));
        }
        // Cut short, or not deflate after the magic: an error of the read, saying so.
        for bad in [&packed[..packed.len() / 2], b"\x1f\x8b\x08\x00nonsense"] {
            let (mut r, _) = decode(std::io::Cursor::new(bad.to_vec())).unwrap();
            let e = r.read_to_end(&mut Vec::new()).unwrap_err();
            assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
            assert!(e.to_string().starts_with("not a valid gzip stream"), "{e}");
        }
    }

    #[test]
    fn open_decompresses_and_skips_the_mark_and_read_small_bounds_the_text() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv.gz");
        std::fs::write(&p, gz(b"\xEF\xBB\xBFx,y\n1,2\n")).unwrap();
        let mut back = String::new();
        open(&p).unwrap().read_to_string(&mut back).unwrap();
        assert_eq!(back, "x,y\n1,2\n");
        assert_eq!(read_small(&p, "a file").unwrap(), "x,y\n1,2\n");
        // 17 MiB of text in a few KiB of gzip: refused by the bound on the text.
        let big = dir.path().join("big.json.gz");
        std::fs::write(&big, gz(&vec![b' '; 17 << 20])).unwrap();
        assert!(std::fs::metadata(&big).unwrap().len() < 1 << 20);
        let e = read_small(&big, "a sensor file").unwrap_err().to_string();
        assert!(e.ends_with("larger than the 16 MiB a sensor file may have"), "{e}");
        // The first buffer of what `open` gives is whole (a reader sniffs it).
        let long = dir.path().join("long.csv.gz");
        let text: Vec<u8> = (0..100_000u32).flat_map(|i| format!("{i}\n").into_bytes()).collect();
        std::fs::write(&long, gz(&text)).unwrap();
        assert_eq!(open(&long).unwrap().fill_buf().unwrap().len(), OPEN_BUFFER);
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
