//! The metadata block that opens every CSV file of the project: lines starting with `#`
//! before the header, `key = value` (docs/FORMATS.md section 1). A first line such as
//! `# gyrosurvey-log 1` (no `=`) names the file kind and version.

use crate::error::{DataError, Location};
use std::collections::HashMap;
use std::io::BufRead;

/// Metadata of a file, in the order it was given; unknown keys are kept.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Metadata {
    /// The `# gyrosurvey-... N` line, if any.
    pub kind: Option<String>,
    pub entries: Vec<(String, String)>,
}

impl Metadata {
    pub fn get(&self, key: &str) -> Option<&str> {
        self.entries
            .iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// Sets `key` (replacing an earlier value).
    pub fn set(&mut self, key: &str, value: impl Into<String>) {
        let value = value.into();
        if let Some(e) = self.entries.iter_mut().find(|(k, _)| k == key) {
            e.1 = value;
        } else {
            self.entries.push((key.to_string(), value));
        }
    }

    /// A numeric value, with an error that names the file and the key: where the value
    /// is not a finite number, or lies outside the key's physical range when it has one
    /// (`latitude_deg`, `gravity_mps2`, `tau_s`, `turn_time_s`, `sample_rate_hz`,
    /// `datum_elevation_m`:
    /// [`crate::io::limits::METADATA`], docs/LIMITS.md).
    pub fn get_f64(&self, key: &str, file: &str) -> Result<Option<f64>, DataError> {
        let Some(v) = self.get(key) else {
            return Ok(None);
        };
        let Ok(x) = crate::io::number::parse_finite_f64(v.trim()) else {
            return Err(DataError::value(
                Location::file(file),
                v,
                format!("metadata `{key}` is not a finite number"),
            ));
        };
        match crate::io::limits::metadata(key) {
            Some(limit) if !limit.contains(x) => Err(DataError::value(
                Location::file(file),
                format!("{key} = {v}"),
                format!("metadata {}", limit.refusal()),
            )),
            _ => Ok(Some(x)),
        }
    }

    /// The site latitude `latitude_deg`, deg: None where absent; an error naming the key
    /// where it is not a finite number or lies outside [-90, 90] (the one rule every
    /// reader of a site's latitude uses; [`Metadata::get_f64`]).
    pub fn latitude_deg(&self, file: &str) -> Result<Option<f64>, DataError> {
        self.get_f64("latitude_deg", file)
    }

    /// Adds a JSON Lines log's first `{"meta": {...}}` object (found on `line` of `file`) to
    /// the block: its values as text (a string as written, anything else as JSON), `kind`
    /// as the log's kind line (the CSV's `# gyrosurvey-log 1`, as `io::log_writer` writes
    /// it).
    ///
    /// # Errors
    /// A key the block has already (from the `#` lines): which value was meant is not for
    /// the reader to guess.
    pub fn add_json_meta(
        &mut self,
        meta: &serde_json::Map<String, serde_json::Value>,
        file: &str,
        line: u64,
    ) -> Result<(), DataError> {
        let mut given: std::collections::HashSet<&str> = self
            .entries
            .iter()
            .map(|(k, _)| k.as_str())
            .filter(|k| *k != NOTE)
            .collect();
        if let Some(k) = meta.keys().find(|k| !given.insert(k.as_str())) {
            return Err(DataError::value(
                Location::line(file, line),
                k,
                "metadata key given twice (in the `#` lines and in the meta object)",
            ));
        }
        for (k, v) in meta {
            let text = match v {
                serde_json::Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            if k == "kind" {
                self.kind = Some(text);
            } else {
                self.entries.push((k.clone(), text));
            }
        }
        Ok(())
    }

    /// Writes the block as `# key = value` lines, `kind` first. A line break or other
    /// control character in a key or value (possible in a JSON Lines log's meta object) is
    /// written as a space, so that each entry stays one line.
    pub fn write_to(&self, out: &mut (impl std::io::Write + ?Sized)) -> std::io::Result<()> {
        let one_line = |t: &str| -> String { t.chars().map(|c| if c.is_control() { ' ' } else { c }).collect() };
        if let Some(k) = &self.kind {
            writeln!(out, "# {}", one_line(k))?;
        }
        for (k, v) in &self.entries {
            writeln!(out, "# {} = {}", one_line(k), one_line(v))?;
        }
        Ok(())
    }

    /// The block an output CSV opens with so that the next command in a chain reads the
    /// site and the well from it (docs/FORMATS.md section 1, "Outputs carry their input's
    /// metadata"): this input's entries without its kind line (the output is another kind
    /// of file), then each of `set` replacing or adding its key.
    pub fn for_output(&self, set: &[(&str, String)]) -> Metadata {
        let mut out = Metadata {
            kind: None,
            entries: self.entries.clone(),
        };
        for (k, v) in set {
            out.set(k, v.clone());
        }
        out
    }
}

/// Reads the leading `#` lines of `reader`, leaving it at the header line. Returns the
/// metadata and the number of lines consumed (so later line numbers stay true).
///
/// # Errors
/// A line longer than [`crate::io::text::MAX_LINE_BYTES`], a line that is not UTF-8, a key
/// given twice (naming both lines: which value was meant is not for the reader to guess;
/// free comments, kept as `note`, may repeat).
pub fn read_metadata<R: BufRead>(reader: &mut R, file: &str) -> Result<(Metadata, u64), DataError> {
    let mut meta = Metadata::default();
    let mut lines = 0u64;
    let mut seen: HashMap<String, u64> = HashMap::new();
    let mut line = Vec::new();
    loop {
        let buf = reader.fill_buf().map_err(|e| DataError::io(Location::file(file), e))?;
        if buf.first() != Some(&b'#') {
            return Ok((meta, lines));
        }
        line.clear();
        crate::io::text::read_line(reader, &mut line, file, lines + 1)?;
        lines += 1;
        let text = std::str::from_utf8(&line).map_err(|_| {
            DataError::value(
                Location::line(file, lines),
                String::from_utf8_lossy(&line),
                "metadata line is not UTF-8",
            )
        })?;
        let body = text.trim_start_matches('#').trim();
        if body.is_empty() {
            continue;
        }
        match body.split_once('=') {
            Some((k, v)) => {
                let k = k.trim();
                if k != NOTE {
                    if let Some(first) = seen.insert(k.to_string(), lines) {
                        return Err(DataError::value(
                            Location::line(file, lines),
                            k,
                            format!("metadata key given twice (on lines {first} and {lines})"),
                        ));
                    }
                }
                meta.entries.push((k.to_string(), v.trim().to_string()));
            }
            None if lines == 1 => meta.kind = Some(body.to_string()),
            // A free comment: kept as a key without value would confuse; keep as a note.
            None => meta.entries.push((NOTE.to_string(), body.to_string())),
        }
    }
}

/// The key of a free comment line (one without `=`), which may repeat.
pub const NOTE: &str = "note";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_block_and_stops_at_header() {
        let text = "# gyrosurvey-log 1\n# latitude_deg = 61.2\n# probe = VRG-42 s/n 0017\nt_s,gyro_dph\n1,2\n";
        let mut r = std::io::Cursor::new(text.as_bytes());
        let (m, n) = read_metadata(&mut r, "x.csv").unwrap();
        assert_eq!(n, 3);
        assert_eq!(m.kind.as_deref(), Some("gyrosurvey-log 1"));
        assert_eq!(m.get("probe"), Some("VRG-42 s/n 0017"));
        assert_eq!(m.get_f64("latitude_deg", "x.csv").unwrap(), Some(61.2));
        let mut rest = String::new();
        std::io::Read::read_to_string(&mut r, &mut rest).unwrap();
        assert!(rest.starts_with("t_s,"));
    }

    #[test]
    fn a_key_given_twice_names_both_lines() {
        let mut r =
            std::io::Cursor::new(b"# gyrosurvey-log 1\n# a = 1\n# free text\n# free text\n# a = 2\n".as_slice());
        let e = read_metadata(&mut r, "x.csv").unwrap_err().to_string();
        assert_eq!(e, "x.csv:5: metadata key given twice (on lines 2 and 5): `a`");
    }

    #[test]
    fn a_long_line_is_refused() {
        let mut text = b"# a = ".to_vec();
        text.resize(3 << 20, b'x');
        let e = read_metadata(&mut std::io::Cursor::new(text), "x.csv")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("x.csv:1: a line longer than the 1 MiB"), "{e}");
    }

    #[test]
    fn values_outside_their_physical_range_name_the_key() {
        for (line, key) in [
            ("gravity_mps2 = 0", "gravity_mps2"),
            ("gravity_mps2 = -9.8", "gravity_mps2"),
            ("gravity_mps2 = 1e308", "gravity_mps2"),
            ("tau_s = -1", "tau_s"),
            ("tau_s = 0", "tau_s"),
            ("sample_rate_hz = 0", "sample_rate_hz"),
            ("turn_time_s = 1e9", "turn_time_s"),
            ("latitude_deg = 91", "latitude_deg"),
        ] {
            let text = format!("# {line}\n");
            let (m, _) = read_metadata(&mut std::io::Cursor::new(text.as_bytes()), "x.csv").unwrap();
            let e = m.get_f64(key, "x.csv").unwrap_err().to_string();
            assert!(
                e.contains(&format!("`{key}`")) && e.contains("out of range"),
                "{line}: {e}"
            );
        }
        let (m, _) = read_metadata(
            &mut std::io::Cursor::new(b"# gravity_mps2 = 9.81\n# elevation_m = -1e6\n".as_slice()),
            "x",
        )
        .unwrap();
        assert_eq!(m.get_f64("gravity_mps2", "x").unwrap(), Some(9.81));
        // A key without a range is only required to be finite.
        assert_eq!(m.get_f64("elevation_m", "x").unwrap(), Some(-1e6));
    }

    #[test]
    fn an_output_block_drops_the_kind_overrides_and_stays_one_line_an_entry() {
        let mut m = Metadata {
            kind: Some("gyrosurvey-log 1".into()),
            entries: vec![("latitude_deg".into(), "61.2".into()), ("well".into(), "A\nB".into())],
        };
        m.set("note", "x");
        let out = m.for_output(&[("latitude_deg", "60".into()), ("north_reference", "true".into())]);
        let mut text = Vec::new();
        out.write_to(&mut text).unwrap();
        let text = String::from_utf8(text).unwrap();
        assert_eq!(
            text,
            "# latitude_deg = 60\n# well = A B\n# note = x\n# north_reference = true\n"
        );
        let (back, n) = read_metadata(&mut std::io::Cursor::new(text.as_bytes()), "x").unwrap();
        assert_eq!((n, back.get("well"), back.kind.as_deref()), (4, Some("A B"), None));
    }

    #[test]
    fn bad_number_names_key() {
        let mut r = std::io::Cursor::new(b"# latitude_deg = north\n".as_slice());
        let (m, _) = read_metadata(&mut r, "x.csv").unwrap();
        let e = m.get_f64("latitude_deg", "x.csv").unwrap_err().to_string();
        assert!(e.contains("latitude_deg") && e.contains("north"), "{e}");
    }
}
