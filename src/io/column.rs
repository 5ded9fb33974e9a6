//! One numeric column (and `t_s`, when there is one) of a raw log or a plain CSV, for the
//! commands that treat a log as a time series (`allan`). Leading `#` metadata lines are
//! read as in a raw log (FORMATS.md section 1). An empty cell or `NaN` is a missing
//! sample (kept as NaN for the caller to report); anything else that is not a finite
//! number is an error naming file, line, column and value. JSON Lines logs (by name, or
//! sniffed as [`LogFormat::sniff`] does) carry the same keys per object; a `null` or
//! absent value is a missing sample.

use crate::error::{DataError, Location};
use crate::io::log_reader::LogFormat;
use crate::io::meta::{read_metadata, Metadata};
use crate::io::stations_file::{csv_error, parse_cell};
use std::io::BufRead;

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
/// # Errors
/// The column missing from the header, a cell that is neither a number nor empty/NaN, a
/// `t_s` that is missing, not finite or not strictly increasing, a ragged row.
pub fn read_column<R: BufRead>(mut reader: R, file: &str, column: &str) -> Result<Column, DataError> {
    let (metadata, meta_lines) = read_metadata(&mut reader, file)?;
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(reader);
    let headers = csv.byte_headers().map_err(|e| csv_error(e, file, meta_lines))?.clone();
    let names: Vec<String> = headers
        .iter()
        .map(|h| String::from_utf8_lossy(h).into_owned())
        .collect();
    let header_line = meta_lines + 1;
    let col = names.iter().position(|h| h == column).ok_or_else(|| {
        DataError::format(
            Location::line(file, header_line),
            format!("no column `{column}` (the header has: {})", names.join(", ")),
        )
    })?;
    let t_col = names.iter().position(|h| h == "t_s");
    let mut values = Vec::new();
    let mut t_s = t_col.map(|_| Vec::new());
    let mut rec = csv::ByteRecord::new();
    let mut line = header_line;
    let mut last_t = f64::NEG_INFINITY;
    while csv
        .read_byte_record(&mut rec)
        .map_err(|e| csv_error(e, file, meta_lines))?
    {
        line += 1;
        let raw = rec.get(col).unwrap_or(b"").trim_ascii();
        let v = if raw.is_empty() || raw.eq_ignore_ascii_case(b"nan") {
            f64::NAN
        } else {
            parse_cell(&rec, col, column, file, line)?
        };
        values.push(v);
        if let (Some(tc), Some(ts)) = (t_col, t_s.as_mut()) {
            let t = parse_cell(&rec, tc, "t_s", file, line)?;
            if t <= last_t {
                return Err(DataError::value(
                    Location::cell(file, line, tc + 1, "t_s"),
                    String::from_utf8_lossy(rec.get(tc).unwrap_or(b"")),
                    format!("time must increase (previous row: {last_t})"),
                ));
            }
            last_t = t;
            ts.push(t);
        }
    }
    if values.is_empty() {
        return Err(DataError::format(Location::file(file), "no data rows"));
    }
    Ok(Column {
        name: column.to_string(),
        values,
        t_s,
        metadata,
        first_line: header_line + 1,
    })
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
