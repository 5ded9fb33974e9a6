//! Raw probe logs (docs/FORMATS.md section 1), read as a stream: one [`Sample`] at a time, in
//! SI, with memory that does not grow with the log's length.
//!
//! Two forms:
//!
//! - **CSV** (any file whose first data byte is not `{`): `#` metadata lines
//!   (`key = value`, read by [`read_metadata`]), one header line, one row a sample.
//!   Comma-separated; a field may be quoted (`"a, b"`, `""` for a quote) but not span
//!   lines ([`crate::io::text::split_csv_line`]). Blank lines and `#` lines after the
//!   header are comments.
//! - **JSON Lines** (`*.jsonl`, `*.ndjson`, or a first data byte `{`): one object a line
//!   with the same keys as the CSV columns, e.g. `{"t_s": 0.01, "gyro_dph": 5.47, ...}`.
//!   Metadata is an optional first object `{"meta": {"latitude_deg": 61.2, ...}}`
//!   (values of any JSON type, kept as text); leading `#` lines are accepted too. The
//!   first sample object fixes the columns (its keys, in its order); a later object may
//!   leave out an optional key or give it `null`; keys that the first object did not
//!   have are ignored. In errors the "column" of a key is its 1-based place in that list.
//!   A key given twice in an object is an error.
//!
//! Lines are at most [`crate::io::text::MAX_LINE_BYTES`]. The reader sees the input after
//! its byte-order mark, which the opener skips (`survey::Input`, [`open_log`]).
//!
//! Columns: required `t_s` (s, strictly increasing), the gyro as one of `gyro_dph`
//! (deg/h), `gyro_dps` (deg/s) or `gyro_rps` (rad/s), and each accelerometer as `ax_g`
//! (g = 9.80665 m/s^2) or `ax_mps2` (likewise `ay`, `az`). Optional: `depth_m` or `md_ft`
//! (cable depth; feet converted), `frame_deg` (frame angle relative to the housing),
//! `temp_c`, `mark` (free text). Every other column is kept by name
//! ([`LogHeader::extra_columns`]) and its text is available for the current row
//! ([`LogReader::extra_values`]). An empty optional cell is "not measured".
//!
//! Errors name the file, line, column (number and name) and the offending value. A bad
//! row (a value that does not parse, NaN or infinity, time not increasing, the wrong
//! number of fields, a truncated last line) stops the read unless
//! [`ReadOptions::skip_bad_rows`] is set: then it is skipped and counted. Problems of
//! the whole file (no header, a missing column, a wrong delimiter, no samples) are
//! always errors.

use crate::core::sample::Sample;
use crate::error::{DataError, Location, Short};
use crate::io::json::JsonObject;
use crate::io::meta::{read_metadata, Metadata};
use crate::io::number;
use crate::io::text::{split_csv_line, LineSpan, Lines};
use crate::units::{FOOT_M, RPS_PER_DPH, STANDARD_GRAVITY_MPS2};
use nalgebra::Vector3;
use std::io::BufRead;
use std::path::Path;

/// The two forms of a raw log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogFormat {
    Csv,
    JsonLines,
}

impl LogFormat {
    /// The form a file name promises: `.jsonl` / `.ndjson` are JSON Lines; None for any
    /// other name (then [`LogFormat::sniff`] decides). A gzip file's is its name without
    /// `.gz` (`run.jsonl.gz`).
    pub fn from_path(path: &Path) -> Option<LogFormat> {
        let mut ext = path.extension()?.to_str()?.to_ascii_lowercase();
        if ext == "gz" {
            ext = Path::new(path.file_stem()?).extension()?.to_str()?.to_ascii_lowercase();
        }
        matches!(ext.as_str(), "jsonl" | "ndjson").then_some(LogFormat::JsonLines)
    }

    /// The form of a log from its first bytes: JSON Lines when the first byte after the
    /// `#` lines and blank space is `{`, CSV otherwise.
    pub fn sniff(prefix: &[u8]) -> LogFormat {
        let mut rest = prefix;
        loop {
            let start = rest.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(rest.len());
            rest = &rest[start..];
            match rest.first() {
                Some(b'#') => match memchr::memchr(b'\n', rest) {
                    Some(i) => rest = &rest[i + 1..],
                    None => return LogFormat::Csv,
                },
                Some(b'{') => return LogFormat::JsonLines,
                _ => return LogFormat::Csv,
            }
        }
    }
}

/// How strictly to read.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReadOptions {
    /// Skip rows that do not parse and count them, instead of stopping at the first.
    pub skip_bad_rows: bool,
}

/// What a log declares before its first sample.
#[derive(Debug, Clone, PartialEq)]
pub struct LogHeader {
    pub metadata: Metadata,
    /// Every column in the order of the header (JSON Lines: the first object's keys).
    pub columns: Vec<String>,
    /// The columns this reader does not interpret, in header order.
    pub extra_columns: Vec<String>,
    pub has_depth: bool,
    pub has_frame: bool,
    pub has_temp: bool,
    pub has_mark: bool,
    /// The line the header (JSON Lines: the first sample object) is on, 1-based.
    pub header_line: u64,
}

/// What one column means, with the factor that takes its unit to SI.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Field {
    Time,
    /// Cable depth; metres per unit of the column.
    Depth(f64),
    Frame,
    /// Gyro rate; rad/s per unit of the column.
    Gyro(f64),
    /// Accelerometer axis 0..3; m/s^2 per unit of the column.
    Accel(usize, f64),
    Temp,
    Mark,
    /// The n-th extra column.
    Extra(usize),
}

impl Field {
    fn of(name: &str) -> Option<Field> {
        const G: f64 = STANDARD_GRAVITY_MPS2;
        Some(match name {
            "t_s" => Field::Time,
            "depth_m" => Field::Depth(1.0),
            "md_ft" => Field::Depth(FOOT_M),
            "frame_deg" => Field::Frame,
            "gyro_dph" => Field::Gyro(RPS_PER_DPH),
            "gyro_dps" => Field::Gyro(std::f64::consts::PI / 180.0),
            "gyro_rps" => Field::Gyro(1.0),
            "ax_g" => Field::Accel(0, G),
            "ay_g" => Field::Accel(1, G),
            "az_g" => Field::Accel(2, G),
            "ax_mps2" => Field::Accel(0, 1.0),
            "ay_mps2" => Field::Accel(1, 1.0),
            "az_mps2" => Field::Accel(2, 1.0),
            "temp_c" => Field::Temp,
            "mark" => Field::Mark,
            _ => return None,
        })
    }

    /// The quantity of a field that may come in two units (two columns for one are
    /// ambiguous, e.g. `gyro_dph` and `gyro_rps`): depth 0, gyro 1, accelerometer axis
    /// 2..5.
    fn quantity(self) -> Option<usize> {
        match self {
            Field::Depth(_) => Some(0),
            Field::Gyro(_) => Some(1),
            Field::Accel(a, _) => Some(2 + a),
            _ => None,
        }
    }
}

/// A test for a kind of column.
type FieldTest = fn(&Field) -> bool;

/// Interprets a header: the meaning of every column, the required ones present.
fn resolve_columns(
    columns: &[String],
    file: &str,
    line: u64,
    metadata: Metadata,
) -> Result<(Vec<Field>, LogHeader), DataError> {
    if let Some(d) = crate::io::text::first_duplicate(columns) {
        return Err(crate::io::text::duplicate_column(file, line, columns, d));
    }
    let mut fields = Vec::with_capacity(columns.len());
    let mut extra_columns = Vec::new();
    // The column already given for each quantity that may come in two units: depth, gyro,
    // each accelerometer axis (one look-up a column, not a scan of the ones before).
    let mut quantity: [Option<usize>; 5] = [None; 5];
    for (i, name) in columns.iter().enumerate() {
        if name.is_empty() {
            return Err(DataError::value(
                Location::cell(file, line, i + 1, ""),
                "",
                "empty column name in the header",
            ));
        }
        let f = match Field::of(name) {
            Some(f) => f,
            None => {
                extra_columns.push(name.clone());
                Field::Extra(extra_columns.len() - 1)
            }
        };
        if let Some(q) = f.quantity() {
            if let Some(j) = quantity[q] {
                return Err(DataError::value(
                    Location::cell(file, line, i + 1, name),
                    name,
                    format!(
                        "the log already has `{}` for the same quantity",
                        crate::error::excerpt(&columns[j], crate::error::VALUE_CHARS)
                    ),
                ));
            }
            quantity[q] = Some(i);
        }
        fields.push(f);
    }
    let required: [(&str, FieldTest); 5] = [
        ("`t_s`", |f| *f == Field::Time),
        ("`gyro_dph` (or `gyro_dps`, `gyro_rps`)", |f| {
            matches!(f, Field::Gyro(_))
        }),
        ("`ax_g` (or `ax_mps2`)", |f| matches!(f, Field::Accel(0, _))),
        ("`ay_g` (or `ay_mps2`)", |f| matches!(f, Field::Accel(1, _))),
        ("`az_g` (or `az_mps2`)", |f| matches!(f, Field::Accel(2, _))),
    ];
    for (name, present) in required {
        if !fields.iter().any(present) {
            return Err(DataError::format(
                Location::line(file, line),
                format!(
                    "missing required column {name} (header has: {})",
                    crate::error::list_excerpt(columns)
                ),
            ));
        }
    }
    let has = |p: FieldTest| fields.iter().any(p);
    let header = LogHeader {
        metadata,
        columns: columns.to_vec(),
        extra_columns,
        has_depth: has(|f| matches!(f, Field::Depth(_))),
        has_frame: has(|f| *f == Field::Frame),
        has_temp: has(|f| *f == Field::Temp),
        has_mark: has(|f| *f == Field::Mark),
        header_line: line,
    };
    Ok((fields, header))
}

/// How many skipped rows keep their error for the report.
const KEEP_SKIPPED: usize = 10;

/// A row-level problem (skippable) or a problem of the whole file (fatal).
enum RowError {
    Row(DataError),
    Fatal(DataError),
}

impl From<DataError> for RowError {
    fn from(e: DataError) -> Self {
        RowError::Row(e)
    }
}

/// The values of one row, SI, before the checks that need the previous row.
#[derive(Default)]
struct RowValues {
    t: Option<f64>,
    depth: Option<f64>,
    frame: Option<f64>,
    gyro: Option<f64>,
    accel: [Option<f64>; 3],
    temp: Option<f64>,
}

impl RowValues {
    /// Stores `x` (in the column's unit) as SI, or says why not: the SI value outside the
    /// column's physical range ([`crate::io::limits::sample`], docs/LIMITS.md), which also
    /// refuses a finite number that overflows once converted (1e308 g).
    #[inline]
    fn set(&mut self, f: Field, x: f64) -> Result<(), &'static str> {
        use crate::io::limits::sample::*;
        let (slot, si, ok, why) = match f {
            Field::Time => (&mut self.t, x, x.abs() <= TIME_MAX_S, TIME_REFUSAL),
            Field::Depth(k) => {
                let si = x * k;
                (&mut self.depth, si, si.abs() <= DEPTH_MAX_M, DEPTH_REFUSAL)
            }
            Field::Frame => {
                let si = x.to_radians();
                (&mut self.frame, si, si.abs() <= FRAME_MAX_RAD, FRAME_REFUSAL)
            }
            Field::Gyro(k) => {
                let si = x * k;
                (&mut self.gyro, si, si.abs() <= GYRO_MAX_RPS, GYRO_REFUSAL)
            }
            Field::Accel(i, k) => {
                let si = x * k;
                (&mut self.accel[i], si, si.abs() <= ACCEL_MAX_MPS2, ACCEL_REFUSAL)
            }
            Field::Temp => (&mut self.temp, x, (TEMP_MIN_C..=TEMP_MAX_C).contains(&x), TEMP_REFUSAL),
            Field::Mark | Field::Extra(_) => return Ok(()),
        };
        *slot = Some(si);
        // `abs() <= limit` is false for NaN, so a NaN never passes.
        if ok {
            Ok(())
        } else {
            Err(why)
        }
    }
}

/// A streaming raw-log reader over any [`BufRead`] (a file, stdin, a serial port).
pub struct LogReader<R: BufRead> {
    lines: Lines<R>,
    p: Parser,
    format: LogFormat,
    opts: ReadOptions,
    /// The number of the last line read, 1-based from the top of the file.
    line_no: u64,
    last_t: Option<f64>,
    rows_read: u64,
    rows_skipped: u64,
    skipped: Vec<DataError>,
    /// JSON Lines: the first sample object, read early to learn the columns.
    pending: Option<JsonObject>,
    done: bool,
}

/// What a row is parsed against, apart from the line buffer (so both can be borrowed).
struct Parser {
    file: String,
    header: LogHeader,
    fields: Vec<Field>,
    mark: String,
    extra: Vec<String>,
    /// JSON Lines: each key's column (0-based).
    keys: std::collections::HashMap<String, usize>,
}

impl<R: BufRead> LogReader<R> {
    /// Reads the metadata and the header (JSON Lines: the optional meta object and the
    /// first sample object), leaving the reader at the first sample. `file` names the
    /// input in errors.
    pub fn new(mut reader: R, file: &str, format: LogFormat, opts: ReadOptions) -> Result<Self, DataError> {
        let (metadata, meta_lines) = read_metadata(&mut reader, file)?;
        let mut r = LogReader {
            lines: Lines::new(reader),
            p: Parser {
                file: file.to_string(),
                header: LogHeader {
                    metadata: Metadata::default(),
                    columns: Vec::new(),
                    extra_columns: Vec::new(),
                    has_depth: false,
                    has_frame: false,
                    has_temp: false,
                    has_mark: false,
                    header_line: 0,
                },
                fields: Vec::new(),
                mark: String::new(),
                extra: Vec::new(),
                keys: Default::default(),
            },
            format,
            opts,
            line_no: meta_lines,
            last_t: None,
            rows_read: 0,
            rows_skipped: 0,
            skipped: Vec::new(),
            pending: None,
            done: false,
        };
        let (fields, header) = match format {
            LogFormat::Csv => r.read_csv_header(metadata)?,
            LogFormat::JsonLines => r.read_json_header(metadata)?,
        };
        r.p.extra = vec![String::new(); header.extra_columns.len()];
        r.p.fields = fields;
        if format == LogFormat::JsonLines {
            r.p.keys = header.columns.iter().enumerate().map(|(i, k)| (k.clone(), i)).collect();
        }
        r.p.header = header;
        Ok(r)
    }

    pub fn header(&self) -> &LogHeader {
        &self.p.header
    }

    /// Samples returned so far.
    pub fn rows_read(&self) -> u64 {
        self.rows_read
    }

    /// Rows skipped so far (only with [`ReadOptions::skip_bad_rows`]).
    pub fn rows_skipped(&self) -> u64 {
        self.rows_skipped
    }

    /// The errors of the first few skipped rows.
    pub fn skipped(&self) -> &[DataError] {
        &self.skipped
    }

    /// Bytes taken from the underlying reader after the metadata (for a progress bar).
    pub fn bytes_read(&self) -> u64 {
        self.lines.bytes()
    }

    /// The `mark` text of the row last returned (empty when none or no such column).
    pub fn mark(&self) -> &str {
        &self.p.mark
    }

    /// The text of the extra columns of the row last returned, in the order of
    /// [`LogHeader::extra_columns`] (empty where the row has no value).
    pub fn extra_values(&self) -> &[String] {
        &self.p.extra
    }

    /// The next sample, SI (see [`Sample`]), or None at the end of the log.
    pub fn next_sample(&mut self) -> Result<Option<Sample>, DataError> {
        if self.done {
            return Ok(None);
        }
        loop {
            let row = match self.format {
                LogFormat::Csv => self.next_csv_row(),
                LogFormat::JsonLines => self.next_json_row(),
            };
            let values = match row {
                Ok(Some(v)) => v,
                Ok(None) => {
                    self.done = true;
                    return self.at_end();
                }
                Err(RowError::Fatal(e)) => return Err(e),
                Err(RowError::Row(e)) => {
                    self.skip(e)?;
                    continue;
                }
            };
            match self.p.sample(values, self.line_no, self.last_t) {
                Ok(s) => {
                    self.last_t = Some(s.t_s);
                    self.rows_read += 1;
                    return Ok(Some(s));
                }
                Err(e) => self.skip(e)?,
            }
        }
    }

    /// Counts and keeps a skipped row's error, or returns it when not skipping.
    fn skip(&mut self, e: DataError) -> Result<(), DataError> {
        if !self.opts.skip_bad_rows {
            return Err(e);
        }
        self.rows_skipped += 1;
        if self.skipped.len() < KEEP_SKIPPED {
            self.skipped.push(e);
        }
        Ok(())
    }

    /// A log without a single sample is an error: there is nothing to process.
    fn at_end(&self) -> Result<Option<Sample>, DataError> {
        if self.rows_read > 0 {
            return Ok(None);
        }
        let at = Location::line(&self.p.file, self.p.header.header_line);
        if self.rows_skipped > 0 {
            Err(DataError::format(
                at,
                format!("no valid samples: all {} rows were rejected", self.rows_skipped),
            ))
        } else {
            Err(DataError::format(
                at,
                "no samples: the log has a header but no data rows",
            ))
        }
    }

    /// The next line, counted; None at the end of the input.
    fn next_line(&mut self) -> Result<Option<LineSpan>, RowError> {
        match self.lines.next_line() {
            Ok(Some(l)) => {
                self.line_no += 1;
                Ok(Some(l))
            }
            Ok(None) => Ok(None),
            Err(e) => Err(RowError::Fatal(e.at(&self.p.file, self.line_no + 1))),
        }
    }

    /// The next line that is not blank or a comment.
    fn next_content_line(&mut self) -> Result<Option<LineSpan>, DataError> {
        while let Some(l) = self.next_line().map_err(RowError::into_inner)? {
            let first = self.lines.get(&l).iter().find(|b| !b.is_ascii_whitespace());
            if first.is_some() && first != Some(&b'#') {
                return Ok(Some(l));
            }
        }
        Ok(None)
    }

    fn read_csv_header(&mut self, metadata: Metadata) -> Result<(Vec<Field>, LogHeader), DataError> {
        let file = self.p.file.clone();
        let Some(l) = self.next_content_line()? else {
            let msg = if metadata.kind.is_some() || !metadata.entries.is_empty() {
                "no header line after the metadata"
            } else {
                "empty file: no header line"
            };
            return Err(DataError::format(Location::file(file), msg));
        };
        let line = self.line_no;
        let text = self.lines.get(&l);
        let cells = split_csv_line(text)
            .map_err(|msg| DataError::value(Location::line(&file, line), String::from_utf8_lossy(text), msg))?;
        let mut columns = Vec::with_capacity(cells.len());
        for (i, cell) in cells.iter().enumerate() {
            let control = cell.iter().any(|&b| b < 0x20 && b != b'\t');
            match std::str::from_utf8(cell) {
                Ok(s) if !control => columns.push(s.trim().to_string()),
                _ => {
                    return Err(DataError::value(
                        Location::cell(&file, line, i + 1, ""),
                        String::from_utf8_lossy(cell),
                        "the header is not text (binary data?)",
                    ))
                }
            }
        }
        if let [only] = columns.as_slice() {
            if let Some(d) = [';', '\t', '|'].into_iter().find(|d| only.contains(*d)) {
                return Err(DataError::value(
                    Location::cell(&file, line, 1, ""),
                    only.as_str(),
                    format!(
                        "the header is one column split by `{}`: wrong delimiter (a log is comma-separated)",
                        d.escape_default()
                    ),
                ));
            }
        }
        resolve_columns(&columns, &file, line, metadata)
    }

    fn next_csv_row(&mut self) -> Result<Option<RowValues>, RowError> {
        let Some(l) = self.next_content_line().map_err(RowError::Fatal)? else {
            return Ok(None);
        };
        self.p.csv_row(self.lines.get(&l), self.line_no, l.terminated).map(Some)
    }

    fn read_json_header(&mut self, mut metadata: Metadata) -> Result<(Vec<Field>, LogHeader), DataError> {
        let mut seen_meta = false;
        loop {
            let Some(l) = self.next_content_line()? else {
                let msg = if seen_meta || !metadata.entries.is_empty() {
                    "no samples: the log has metadata but no sample objects"
                } else {
                    "empty file: no JSON objects"
                };
                return Err(DataError::format(Location::file(&self.p.file), msg));
            };
            let line = self.line_no;
            let obj = parse_json_object(self.lines.get(&l), &self.p.file, line)?;
            if let [(key, serde_json::Value::Object(m))] = obj.0.as_slice() {
                if key == "meta" && !seen_meta {
                    // The object again with its keys as written: none twice.
                    if let Ok(meta) = serde_json::from_slice::<MetaLine>(self.lines.get(&l)) {
                        check_keys(&meta.meta, &self.p.file, line)?;
                    }
                    metadata.add_json_meta(m, &self.p.file, line)?;
                    seen_meta = true;
                    continue;
                }
            }
            let columns: Vec<String> = obj.0.iter().map(|(k, _)| k.clone()).collect();
            let resolved = resolve_columns(&columns, &self.p.file, line, metadata)?;
            self.pending = Some(obj);
            return Ok(resolved);
        }
    }

    fn next_json_row(&mut self) -> Result<Option<RowValues>, RowError> {
        // The pending first object is on the last line read, so `line_no` is its line.
        let obj = match self.pending.take() {
            Some(o) => o,
            None => {
                let Some(l) = self.next_content_line().map_err(RowError::Fatal)? else {
                    return Ok(None);
                };
                parse_json_object(self.lines.get(&l), &self.p.file, self.line_no)?
            }
        };
        self.p.json_row(&obj, self.line_no).map(Some)
    }
}

impl RowError {
    fn into_inner(self) -> DataError {
        match self {
            RowError::Row(e) | RowError::Fatal(e) => e,
        }
    }
}

impl Parser {
    /// The SI sample of a row's values, with the checks that need the previous row
    /// (time strictly increasing) and the required values present.
    fn sample(&self, v: RowValues, line: u64, last_t: Option<f64>) -> Result<Sample, DataError> {
        let col = |want: FieldTest| self.fields.iter().position(want).unwrap_or(0);
        let missing = |want: FieldTest| {
            let c = col(want);
            DataError::value(
                Location::cell(&self.file, line, c + 1, self.name(c)),
                "",
                "a required value is empty",
            )
        };
        let t = v.t.ok_or_else(|| missing(|f| *f == Field::Time))?;
        if let Some(prev) = last_t {
            if t <= prev {
                let c = col(|f| *f == Field::Time);
                return Err(DataError::value(
                    Location::cell(&self.file, line, c + 1, self.name(c)),
                    Short(t).to_string(),
                    format!("time does not increase (the previous row has t_s = {})", Short(prev)),
                ));
            }
        }
        let gyro = v.gyro.ok_or_else(|| missing(|f| matches!(f, Field::Gyro(_))))?;
        let ax = v.accel[0].ok_or_else(|| missing(|f| matches!(f, Field::Accel(0, _))))?;
        let ay = v.accel[1].ok_or_else(|| missing(|f| matches!(f, Field::Accel(1, _))))?;
        let az = v.accel[2].ok_or_else(|| missing(|f| matches!(f, Field::Accel(2, _))))?;
        Ok(Sample {
            t_s: t,
            depth_m: v.depth,
            frame_rad: v.frame,
            gyro_rps: gyro,
            accel_mps2: Vector3::new(ax, ay, az),
            temp_c: v.temp,
        })
    }

    fn name(&self, c: usize) -> &str {
        self.header.columns.get(c).map_or("", String::as_str)
    }

    /// Where the text of a `mark` or extra column goes.
    fn text_slot(&mut self, f: Field) -> Option<&mut String> {
        match f {
            Field::Mark => Some(&mut self.mark),
            Field::Extra(i) => self.extra.get_mut(i),
            _ => None,
        }
    }

    fn csv_row(&mut self, text: &[u8], line: u64, terminated: bool) -> Result<RowValues, RowError> {
        let mut v = RowValues::default();
        let ncols = self.fields.len();
        // Quoted fields are rare in a log (a `mark` with a comma): they take the slow path.
        if memchr::memchr(b'"', text).is_some() {
            let cells = split_csv_line(text).map_err(|msg| {
                DataError::value(Location::line(&self.file, line), String::from_utf8_lossy(text), msg)
            })?;
            if cells.len() != ncols {
                let surplus = cells.get(ncols).map(|c| c.as_ref());
                return Err(self
                    .field_count_error(text, cells.len(), surplus, line, terminated)
                    .into());
            }
            for (c, cell) in cells.iter().enumerate() {
                self.cell(&mut v, c, cell, line)?;
            }
            return Ok(v);
        }
        let mut start = 0;
        let mut c = 0;
        loop {
            let f = self.fields.get(c).copied();
            // The common cell, a plain decimal number, is scanned and parsed in one pass.
            let fast = match f {
                Some(Field::Mark | Field::Extra(_)) | None => None,
                // A value out of its range takes the slow path, which names it.
                Some(f) => number::scan_decimal(text, start)
                    .filter(|&(_, end)| matches!(text.get(end), None | Some(b',')))
                    .and_then(|(x, end)| v.set(f, x).is_ok().then_some(end)),
            };
            let end = match fast {
                Some(end) => end,
                None => {
                    let end = memchr::memchr(b',', &text[start..]).map_or(text.len(), |i| start + i);
                    if c >= ncols {
                        return Err(self
                            .field_count_error(text, c + 1, Some(&text[start..end]), line, terminated)
                            .into());
                    }
                    self.cell(&mut v, c, &text[start..end], line)?;
                    end
                }
            };
            c += 1;
            if end >= text.len() {
                break;
            }
            start = end + 1;
        }
        // A cut last line that ends on a separator would pass as an empty last cell.
        if c != ncols || (!terminated && text.last() == Some(&b',')) {
            return Err(self.field_count_error(text, c, None, line, terminated).into());
        }
        Ok(v)
    }

    /// One CSV cell into `v` (numbers) or into the text slots.
    #[inline]
    fn cell(&mut self, v: &mut RowValues, c: usize, cell: &[u8], line: u64) -> Result<(), DataError> {
        let f = self.fields[c];
        let cell = trim(cell);
        if let Some(slot) = self.text_slot(f) {
            slot.clear();
            slot.push_str(&String::from_utf8_lossy(cell));
            return Ok(());
        }
        if cell.is_empty() {
            return Ok(());
        }
        match parse_f64(cell).and_then(|x| v.set(f, x)) {
            Ok(()) => Ok(()),
            Err(why) => Err(DataError::value(
                Location::cell(&self.file, line, c + 1, self.name(c)),
                String::from_utf8_lossy(cell),
                why,
            )),
        }
    }

    /// A row with the wrong number of fields: names the first missing (or the first
    /// surplus) column.
    fn field_count_error(
        &self,
        text: &[u8],
        got: usize,
        surplus: Option<&[u8]>,
        line: u64,
        terminated: bool,
    ) -> DataError {
        let want = self.fields.len();
        let cut = if terminated {
            ""
        } else {
            "truncated last line (no line end): "
        };
        if got > want {
            DataError::value(
                Location::cell(&self.file, line, want + 1, ""),
                String::from_utf8_lossy(surplus.unwrap_or(b"")),
                format!("{cut}the row has more fields than the header's {want}"),
            )
        } else {
            let c = got.min(want.saturating_sub(1));
            let hint = if terminated {
                " (wrong delimiter or a cut line?)"
            } else {
                ""
            };
            DataError::value(
                Location::cell(&self.file, line, c + 1, self.name(c)),
                String::from_utf8_lossy(text),
                format!("{cut}the row has {got} of the header's {want} fields{hint}"),
            )
        }
    }

    fn json_row(&mut self, obj: &JsonObject, line: u64) -> Result<RowValues, RowError> {
        let mut v = RowValues::default();
        self.mark.clear();
        self.extra.iter_mut().for_each(String::clear);
        for (j, (key, value)) in obj.0.iter().enumerate() {
            // Objects mostly keep the first one's order: its place first, else the look-up.
            let c = match self.header.columns.get(j) {
                Some(k) if k == key => j,
                _ => match self.keys.get(key) {
                    Some(&c) => c,
                    None => continue,
                },
            };
            let f = self.fields[c];
            if let Some(slot) = self.text_slot(f) {
                match value {
                    serde_json::Value::String(t) => slot.push_str(t),
                    serde_json::Value::Null => {}
                    other => slot.push_str(&other.to_string()),
                }
                continue;
            }
            let why = match value {
                serde_json::Value::Null => continue,
                serde_json::Value::Number(n) => match n.as_f64() {
                    Some(x) if x.is_finite() => match v.set(f, x) {
                        Ok(()) => continue,
                        Err(why) => why,
                    },
                    _ => "not a finite number",
                },
                _ => "not a number",
            };
            return Err(DataError::value(
                Location::cell(&self.file, line, c + 1, self.name(c)),
                value.to_string(),
                why,
            )
            .into());
        }
        Ok(v)
    }
}

/// Opens a log file, choosing the form by the file's extension or, failing that, by
/// its first bytes ([`LogFormat::sniff`]).
pub fn open_log(path: &Path, opts: ReadOptions) -> Result<LogReader<crate::io::text::Reader>, DataError> {
    let file = path.display().to_string();
    let mut reader = crate::io::text::open(path).map_err(|e| DataError::io(Location::file(&file), e))?;
    let format = match LogFormat::from_path(path) {
        Some(f) => f,
        None => LogFormat::sniff(reader.fill_buf().map_err(|e| DataError::io(Location::file(&file), e))?),
    };
    LogReader::new(reader, &file, format, opts)
}

/// One line's object; a key given twice in it is an error (JSON leaves it undefined).
fn parse_json_object(text: &[u8], file: &str, line: u64) -> Result<JsonObject, DataError> {
    let obj: JsonObject = serde_json::from_slice(text).map_err(|e| {
        DataError::value(
            // serde_json puts a wrong type at the line's start (`[...]`) in column 0.
            Location::cell(file, line, e.column().max(1), ""),
            String::from_utf8_lossy(text),
            format!("not a JSON object: {e}"),
        )
    })?;
    check_keys(&obj, file, line)?;
    Ok(obj)
}

/// No key twice in an object.
fn check_keys(obj: &JsonObject, file: &str, line: u64) -> Result<(), DataError> {
    let keys: Vec<&str> = obj.0.iter().map(|(k, _)| k.as_str()).collect();
    match crate::io::text::first_duplicate(&keys) {
        Some((second, first)) => Err(DataError::value(
            Location::line(file, line),
            keys[second],
            format!(
                "a key appears twice in the object (as its key {} and {})",
                first + 1,
                second + 1
            ),
        )),
        None => Ok(()),
    }
}

/// The metadata object `{"meta": {...}}`, its keys in the order written.
#[derive(serde::Deserialize)]
struct MetaLine {
    meta: JsonObject,
}

fn trim(mut s: &[u8]) -> &[u8] {
    while let [b' ' | b'\t', rest @ ..] = s {
        s = rest;
    }
    while let [rest @ .., b' ' | b'\t'] = s {
        s = rest;
    }
    s
}

/// Parses a cell trimmed of spaces and tabs; NaN and infinity are errors (the message
/// names why). Other blanks around the number (a form feed, a carriage return) are not
/// part of a log cell: not a number.
#[inline]
pub(crate) fn parse_f64(s: &[u8]) -> Result<f64, &'static str> {
    match (s.first(), s.last()) {
        (Some(a), Some(b)) if a.is_ascii_whitespace() || b.is_ascii_whitespace() => {
            Err(number::NumberError::NotANumber.message())
        }
        _ => number::parse_finite_bytes(s).map_err(number::NumberError::message),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::rps_to_dph;
    use proptest::prelude::*;

    fn read_all(text: &str, format: LogFormat, skip: bool) -> Result<(LogHeader, Vec<Sample>, u64), DataError> {
        let mut r = LogReader::new(text.as_bytes(), "log.csv", format, ReadOptions { skip_bad_rows: skip })?;
        let mut v = Vec::new();
        while let Some(s) = r.next_sample()? {
            v.push(s);
        }
        Ok((r.header().clone(), v, r.rows_skipped()))
    }

    fn err(text: &str) -> String {
        read_all(text, LogFormat::Csv, false).unwrap_err().to_string()
    }

    const GOOD: &str = "# gyrosurvey-log 1\n# latitude_deg = 61.2\n# probe = VRG-42\n\
        t_s,depth_m,frame_deg,gyro_dph,ax_g,ay_g,az_g,temp_c,mark,volts_v\n\
        0.000,250.00,0.00,5.468,0.00012,-0.00004,0.99991,31.2,,12.1\n\
        0.010,250.00,90.00,5.471,0.00013,-0.00003,0.99990,31.2,\"stop, 1\",12.0\n";

    #[test]
    fn reads_csv_in_si() {
        let mut r = LogReader::new(GOOD.as_bytes(), "log.csv", LogFormat::Csv, ReadOptions::default()).unwrap();
        let h = r.header().clone();
        assert_eq!(h.metadata.get("probe"), Some("VRG-42"));
        assert_eq!(h.extra_columns, vec!["volts_v".to_string()]);
        assert!(h.has_depth && h.has_frame && h.has_temp && h.has_mark);
        assert_eq!(h.header_line, 4);
        let s = r.next_sample().unwrap().unwrap();
        assert_eq!(r.extra_values(), ["12.1".to_string()]);
        assert_eq!(s.depth_m, Some(250.0));
        assert!((rps_to_dph(s.gyro_rps) - 5.468).abs() < 1e-12);
        assert!((s.accel_mps2.z - 0.99991 * STANDARD_GRAVITY_MPS2).abs() < 1e-12);
        let s = r.next_sample().unwrap().unwrap();
        assert_eq!(r.mark(), "stop, 1");
        assert_eq!(r.extra_values(), ["12.0".to_string()]);
        assert!((s.frame_rad.unwrap() - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(s.temp_c, Some(31.2));
        assert!(r.next_sample().unwrap().is_none());
        assert_eq!(r.rows_read(), 2);
    }

    #[test]
    fn si_alternatives_and_feet() {
        let t = "t_s,md_ft,gyro_dps,ax_mps2,ay_g,az_mps2\r\n1,100,0.001,0.1,0.01,9.8\r\n";
        let (h, s, _) = read_all(t, LogFormat::Csv, false).unwrap();
        assert!(h.has_depth && !h.has_frame);
        assert!((s[0].depth_m.unwrap() - 30.48).abs() < 1e-12);
        assert!((rps_to_dph(s[0].gyro_rps) - 3.6).abs() < 1e-12);
        assert_eq!(s[0].accel_mps2.x, 0.1);
        assert_eq!(s[0].accel_mps2.z, 9.8);
        assert!((s[0].accel_mps2.y - 0.01 * STANDARD_GRAVITY_MPS2).abs() < 1e-15);
        let t = "t_s,gyro_rps,ax_g,ay_g,az_g\n1,1e-5,0,0,1\n";
        let (_, s, _) = read_all(t, LogFormat::Csv, false).unwrap();
        assert_eq!(s[0].gyro_rps, 1e-5);
    }

    #[test]
    fn structural_errors() {
        assert!(err("").contains("empty file"));
        assert!(err("# a = 1\n").contains("no header line"));
        let e = err("t_s,gyro_dph,ax_g,ay_g,az_g\n");
        assert!(e.starts_with("log.csv:1:") && e.contains("no samples"), "{e}");
        let e = err("t_s;gyro_dph;ax_g;ay_g;az_g\n0;1;0;0;1\n");
        assert!(
            e.contains("log.csv:1:1") && e.contains("wrong delimiter") && e.contains("t_s;gyro"),
            "{e}"
        );
        let e = err("t_s,gyro_dph,ax_g,az_g\n0,1,0,1\n");
        assert!(e.contains("missing required column `ay_g` (or `ay_mps2`)"), "{e}");
        let e = err("t_s,gyro_dph,gyro_rps,ax_g,ay_g,az_g\n");
        assert!(
            e.contains("log.csv:1:3 (column `gyro_rps`)") && e.contains("gyro_dph"),
            "{e}"
        );
        let e = err("t_s,gyro_dph,ax_g,ay_g,az_g,t_s\n");
        assert!(e.contains("twice"), "{e}");
        let e = err("\u{1}\u{2}\u{fffd}\n1,2\n");
        assert!(e.contains("log.csv:1:1") && e.contains("binary"), "{e}");
        let garbage: Vec<u8> = (0..3_000_000u32)
            .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8 | 1)
            .collect();
        let garbage: Vec<u8> = garbage.into_iter().filter(|&b| b != b'\n' && b != b'#').collect();
        let e = LogReader::new(garbage.as_slice(), "g.bin", LogFormat::Csv, ReadOptions::default())
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("g.bin:1") && e.contains("binary"), "{e}");
    }

    #[test]
    fn value_errors_name_line_column_value() {
        let h = "# gyrosurvey-log 1\nt_s,gyro_dph,ax_g,ay_g,az_g\n0,1,0,0,1\n";
        let e = err(&format!("{h}1,abc,0,0,1\n"));
        assert!(
            e.starts_with("log.csv:4:2 (column `gyro_dph`): not a number: `abc`"),
            "{e}"
        );
        for bad in ["NaN", "inf", "-infinity"] {
            let e = err(&format!("{h}1,2,0,{bad},1\n"));
            assert!(
                e.contains("log.csv:4:4 (column `ay_g`)") && e.contains("finite") && e.contains(bad),
                "{e}"
            );
        }
        let e = err(&format!("{h}0,2,0,0,1\n"));
        assert!(
            e.contains("log.csv:4:1 (column `t_s`)") && e.contains("does not increase"),
            "{e}"
        );
        let e = err(&format!("{h}1,2,0"));
        assert!(
            e.contains("log.csv:4:4 (column `ay_g`)") && e.contains("truncated last line"),
            "{e}"
        );
        let e = err(&format!("{h}1,2,0,0,1,7\n"));
        assert!(e.contains("log.csv:4:6") && e.contains("`7`"), "{e}");
        let e = err(&format!("{h}1,2,,0,1\n"));
        assert!(e.contains("log.csv:4:3 (column `ax_g`)") && e.contains("empty"), "{e}");
        let e = err(&format!("{h}1,\u{0}\u{7f}\u{ff},0,0,1\n"));
        assert!(e.contains("log.csv:4:2") && e.contains("\\0\\u{7f}"), "{e}");
        // A complete last line without its line end is accepted.
        let (_, s, _) = read_all(&format!("{h}1,2,0,0,1"), LogFormat::Csv, false).unwrap();
        assert_eq!(s.len(), 2);
    }

    #[test]
    fn skip_bad_rows_counts() {
        let t = "t_s,gyro_dph,ax_g,ay_g,az_g\n0,1,0,0,1\n1,x,0,0,1\n-1,1,0,0,1\n2,1,0,0,1\n3;1;0;0;1\n4,1,0,0";
        let mut r = LogReader::new(
            t.as_bytes(),
            "l.csv",
            LogFormat::Csv,
            ReadOptions { skip_bad_rows: true },
        )
        .unwrap();
        let mut n = 0;
        while r.next_sample().unwrap().is_some() {
            n += 1;
        }
        assert_eq!((n, r.rows_skipped()), (2, 4));
        assert!(r.skipped()[1].to_string().contains("l.csv:4:1"));
        let t = "t_s,gyro_dph,ax_g,ay_g,az_g\n0,x,0,0,1\n";
        let e = read_all(t, LogFormat::Csv, true).unwrap_err().to_string();
        assert!(e.contains("all 1 rows were rejected"), "{e}");
    }

    #[test]
    fn json_lines() {
        let t = "{\"meta\": {\"latitude_deg\": 61.2, \"probe\": \"VRG\"}}\n\
            {\"t_s\": 0, \"gyro_dph\": 5.5, \"ax_g\": 0, \"ay_g\": 0, \"az_g\": 1, \"frame_deg\": 90, \"note\": \"a\"}\n\
            \n{\"t_s\": 0.01, \"gyro_dph\": 5.6, \"ax_g\": 0, \"ay_g\": 0, \"az_g\": 1, \"frame_deg\": null}\n";
        let mut r = LogReader::new(t.as_bytes(), "l.jsonl", LogFormat::JsonLines, ReadOptions::default()).unwrap();
        assert_eq!(r.header().metadata.get("latitude_deg"), Some("61.2"));
        assert_eq!(r.header().metadata.get("probe"), Some("VRG"));
        assert_eq!(r.header().columns[5], "frame_deg");
        assert_eq!(r.header().extra_columns, vec!["note".to_string()]);
        let a = r.next_sample().unwrap().unwrap();
        assert_eq!(r.extra_values(), ["a".to_string()]);
        let b = r.next_sample().unwrap().unwrap();
        assert!(a.frame_rad.is_some() && b.frame_rad.is_none());
        assert!((rps_to_dph(b.gyro_rps) - 5.6).abs() < 1e-12);
        assert!(r.next_sample().unwrap().is_none());

        let head = "{\"t_s\": 0, \"gyro_dph\": 5.5, \"ax_g\": 0, \"ay_g\": 0, \"az_g\": 1}\n";
        let jerr = |rest: &str| {
            read_all(&format!("{head}{rest}"), LogFormat::JsonLines, false)
                .unwrap_err()
                .to_string()
        };
        let e = jerr("{\"t_s\": 1, \"gyro_dph\": \"x\", \"ax_g\": 0, \"ay_g\": 0, \"az_g\": 1}\n");
        assert!(
            e.contains("log.csv:2:2 (column `gyro_dph`)") && e.contains("\\\"x\\\""),
            "{e}"
        );
        let e = jerr("{\"t_s\": 1, \"gyro_dph\": 1, \"ax_g\": 0, \"az_g\": 1}\n");
        assert!(e.contains("log.csv:2:4 (column `ay_g`)") && e.contains("empty"), "{e}");
        let e = jerr("{\"t_s\": 2, \"gyro_dph\": 1, \"ax_g\"");
        assert!(e.contains("log.csv:2:") && e.contains("not a JSON object"), "{e}");
        let e = jerr("{\"t_s\": 0, \"gyro_dph\": 1, \"ax_g\": 0, \"ay_g\": 0, \"az_g\": 1}\n");
        assert!(
            e.contains("log.csv:2:1 (column `t_s`)") && e.contains("does not increase"),
            "{e}"
        );
        let e = read_all("{\"meta\": {}}\n", LogFormat::JsonLines, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no samples"), "{e}");
    }

    #[test]
    fn sniffs_format() {
        assert_eq!(LogFormat::sniff(b"# a = 1\n\n  {\"t_s\": 1}"), LogFormat::JsonLines);
        assert_eq!(LogFormat::sniff(b"# a = 1\nt_s,x\n"), LogFormat::Csv);
        assert_eq!(LogFormat::sniff(b""), LogFormat::Csv);
        assert_eq!(
            LogFormat::from_path(Path::new("a/b.NDJSON")),
            Some(LogFormat::JsonLines)
        );
        assert_eq!(LogFormat::from_path(Path::new("a/b.csv")), None);
        // A gzip file's form is its name's without `.gz`.
        assert_eq!(
            LogFormat::from_path(Path::new("a/b.jsonl.GZ")),
            Some(LogFormat::JsonLines)
        );
        assert_eq!(LogFormat::from_path(Path::new("a/b.csv.gz")), None);
        assert_eq!(LogFormat::from_path(Path::new("a/jsonl.gz")), None);
    }

    #[test]
    fn quoted_fields() {
        let h = "t_s,gyro_dph,ax_g,ay_g,az_g,mark\n";
        let (_, s, _) = read_all(&format!("{h}0,1,0,0,1,\"a, b\"\n"), LogFormat::Csv, false).unwrap();
        assert_eq!(s.len(), 1);
        let e = err(&format!("{h}0,1,0,0,1,\"open\n1,1,0,0,1,x\n"));
        assert!(
            e.starts_with("log.csv:2: a quoted field is not closed on its line"),
            "{e}"
        );
    }

    #[test]
    fn long_lines_refill_the_buffer() {
        // Lines that straddle the buffer's end and a buffer that must grow.
        let long_mark = "m".repeat(300_000);
        let mut t = String::from("t_s,gyro_dph,ax_g,ay_g,az_g,mark\n");
        for i in 0..20_000 {
            let mark = if i == 7_000 { long_mark.as_str() } else { "" };
            t.push_str(&format!("{i}.5,{},0.001,-0.002,1.0001,{mark}\n", i % 7));
        }
        let mut r = LogReader::new(t.as_bytes(), "l.csv", LogFormat::Csv, ReadOptions::default()).unwrap();
        let mut n = 0;
        while let Some(s) = r.next_sample().unwrap() {
            assert_eq!(s.t_s, n as f64 + 0.5);
            if n == 7_000 {
                assert_eq!(r.mark().len(), 300_000);
            }
            n += 1;
        }
        assert_eq!(n, 20_000);
        assert_eq!(r.bytes_read(), t.len() as u64);
    }

    proptest! {
        #[test]
        fn fast_parse_equals_std(x in -1e6f64..1e6, digits in 0usize..10) {
            let text = format!("{x:.digits$}");
            prop_assert_eq!(parse_f64(text.as_bytes()), Ok(text.parse::<f64>().unwrap()));
        }

        #[test]
        fn parse_agrees_with_std_on_any_text(s in "[-+0-9.eE]{1,20}") {
            let want = s.parse::<f64>().ok().filter(|x| x.is_finite());
            prop_assert_eq!(parse_f64(s.as_bytes()).ok(), want);
        }
    }
}
