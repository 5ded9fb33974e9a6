//! Stations files (`*.stations.csv`, docs/FORMATS.md section 3): measured depth, inclination,
//! azimuth, and an optional toolface, one row a station. Depth in metres (`md_m`) or
//! feet (`md_ft`); the table remembers which so outputs answer in the same unit.

use crate::error::{DataError, Location};
use crate::io::meta::{read_metadata, Metadata};
use crate::io::number;
use crate::io::text::{field_count, CsvRecords};
use crate::units::FOOT_M;
use std::io::BufRead;

/// The length unit a stations file uses (and its outputs keep).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LengthUnit {
    Metre,
    Foot,
}

impl LengthUnit {
    /// Metres in one of this unit.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::Metre => 1.0,
            LengthUnit::Foot => FOOT_M,
        }
    }

    /// The column-name suffix: `m` or `ft`.
    pub fn suffix(self) -> &'static str {
        match self {
            LengthUnit::Metre => "m",
            LengthUnit::Foot => "ft",
        }
    }

    /// The course a dogleg severity is given per in this unit's listings, m: 30 m, or
    /// 100 ft (30.48 m), the industry's two conventions.
    pub fn dls_course_m(self) -> f64 {
        match self {
            LengthUnit::Metre => 30.0,
            LengthUnit::Foot => 100.0 * FOOT_M,
        }
    }

    /// The suffix of a rate per course: `30m` or `100ft` (`dls_deg_30m`, `dls_deg_100ft`).
    pub fn course_suffix(self) -> &'static str {
        match self {
            LengthUnit::Metre => "30m",
            LengthUnit::Foot => "100ft",
        }
    }
}

/// Below this inclination a station may leave its azimuth empty (deg).
pub const VERTICAL_BELOW_DEG: f64 = 1.0;

/// One station, SI inside.
#[derive(Debug, Clone, PartialEq)]
pub struct StationRow {
    pub md_m: f64,
    /// Inclination from the vertical, rad, [0, pi].
    pub inclination_rad: f64,
    /// Azimuth clockwise from north, rad, [0, 2 pi).
    pub azimuth_rad: f64,
    /// Whether the azimuth was blank (a vertical station) and borrowed from the nearest
    /// station that has one ([`crate::core::trajectory::fill_missing_azimuths`]).
    pub azimuth_borrowed: bool,
    /// Housing toolface, rad, if the file has `toolface_deg`.
    pub toolface_rad: Option<f64>,
    /// The extra columns' text, in the order of [`StationsTable::extra_names`].
    pub extra: Vec<String>,
}

impl From<&StationRow> for crate::core::trajectory::SurveyStation {
    fn from(r: &StationRow) -> Self {
        crate::core::trajectory::SurveyStation {
            md_m: r.md_m,
            inclination_rad: r.inclination_rad,
            azimuth_rad: r.azimuth_rad,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct StationsTable {
    pub metadata: Metadata,
    pub unit: LengthUnit,
    pub rows: Vec<StationRow>,
    pub extra_names: Vec<String>,
}

/// Reads a stations file from `reader`; `file` names it in errors.
///
/// Required columns: `md_m` or `md_ft`, `inclination_deg` ([0, 180]), `azimuth_deg`
/// (any finite value, wrapped to [0, 360); may be empty below [`VERTICAL_BELOW_DEG`] of
/// inclination, then filled by [`crate::core::trajectory::fill_missing_azimuths`]).
/// Optional: `toolface_deg`. Depth must not
/// decrease. Other columns are kept as text. One line a row ([`crate::io::text`]: a field
/// may be quoted but not span lines, a line is at most 1 MiB); a column named twice is an
/// error.
///
/// Azimuths are true north inside: a file whose metadata says `north_reference = grid` (a
/// listing written with `--north grid`) has its azimuths turned back by its
/// `grid_convergence_deg` (true = grid + convergence), which it must then give.
pub fn read_stations<R: BufRead>(mut reader: R, file: &str) -> Result<StationsTable, DataError> {
    let (metadata, meta_lines) = read_metadata(&mut reader, file)?;
    let to_true_rad =
        match metadata.get("north_reference").map(str::trim) {
            None | Some("true") => 0.0,
            Some("grid") => match metadata.get_f64("grid_convergence_deg", file)? {
                Some(c) => c.to_radians(),
                None => return Err(DataError::value(
                    Location::file(file),
                    "north_reference = grid",
                    "grid azimuths without `grid_convergence_deg` in the metadata: their true azimuths are not known",
                )),
            },
            Some(other) => {
                return Err(DataError::value(
                    Location::file(file),
                    format!("north_reference = {other}"),
                    "metadata north_reference must be `true` or `grid`",
                ))
            }
        };
    let mut records = CsvRecords::new(reader, file, meta_lines);
    let no_header = || DataError::format(Location::file(file), "empty file: no header line");
    let headers = records.header()?.ok_or_else(no_header)?;
    if headers.iter().all(|h| h.is_empty()) {
        return Err(no_header());
    }
    let header_line = records.line();
    let find = |name: &str| headers.iter().position(|h| h == name);
    let (md_col, unit) = match (find("md_m"), find("md_ft")) {
        (Some(c), None) => (c, LengthUnit::Metre),
        (None, Some(c)) => (c, LengthUnit::Foot),
        (Some(_), Some(_)) => {
            return Err(DataError::format(
                Location::line(file, header_line),
                "both `md_m` and `md_ft` columns",
            ))
        }
        (None, None) => return Err(missing(file, header_line, "md_m` or `md_ft", &headers)),
    };
    let inc_col = find("inclination_deg").ok_or_else(|| missing(file, header_line, "inclination_deg", &headers))?;
    let azi_col = find("azimuth_deg").ok_or_else(|| missing(file, header_line, "azimuth_deg", &headers))?;
    let tf_col = find("toolface_deg");
    let used = [Some(md_col), Some(inc_col), Some(azi_col), tf_col];
    let extra_cols: Vec<usize> = (0..headers.len()).filter(|c| !used.contains(&Some(*c))).collect();
    let extra_names = extra_cols.iter().map(|&c| headers[c].clone()).collect();

    let mut rows = Vec::new();
    let mut last_md = f64::NEG_INFINITY;
    while let Some((line, rec)) = records.next_record()? {
        if rec.len() != headers.len() {
            return Err(field_count(file, line, rec.len(), headers.len()));
        }
        let cell = |c: usize| -> &[u8] { &rec[c] };
        let num = |c: usize| -> Result<f64, DataError> { parse_number(cell(c), c, &headers[c], file, line) };
        let md = num(md_col)? * unit.metres();
        let inc_deg = num(inc_col)?;
        if !(0.0..=180.0).contains(&inc_deg) {
            return Err(DataError::value(
                Location::cell(file, line, inc_col + 1, &headers[inc_col]),
                text(cell(inc_col)),
                "inclination must be within [0, 180] deg",
            ));
        }
        // A vertical station has no azimuth (compass leaves it empty): filled in below.
        let blank_azimuth = cell(azi_col).iter().all(u8::is_ascii_whitespace);
        let azimuth_rad = if blank_azimuth && inc_deg < VERTICAL_BELOW_DEG {
            None
        } else {
            Some(crate::units::wrap_2pi(num(azi_col)?.to_radians() + to_true_rad))
        };
        if md < last_md {
            return Err(DataError::value(
                Location::cell(file, line, md_col + 1, &headers[md_col]),
                text(cell(md_col)),
                "measured depth decreases",
            ));
        }
        last_md = md;
        let toolface_rad = match tf_col {
            Some(c) if !cell(c).iter().all(u8::is_ascii_whitespace) => Some(num(c)?.to_radians()),
            _ => None,
        };
        rows.push(StationRow {
            md_m: md,
            inclination_rad: inc_deg.to_radians(),
            azimuth_rad: azimuth_rad.unwrap_or(f64::NAN),
            azimuth_borrowed: azimuth_rad.is_none(),
            toolface_rad,
            extra: extra_cols.iter().map(|&c| text(cell(c))).collect(),
        });
    }
    let given: Vec<Option<f64>> = rows
        .iter()
        .map(|r| Some(r.azimuth_rad).filter(|a| !a.is_nan()))
        .collect();
    for (r, a) in rows
        .iter_mut()
        .zip(crate::core::trajectory::fill_missing_azimuths(&given))
    {
        r.azimuth_rad = a;
    }
    if rows.is_empty() {
        return Err(DataError::format(
            Location::file(file),
            "no stations: the file has a header but no rows",
        ));
    }
    Ok(StationsTable {
        metadata,
        unit,
        rows,
        extra_names,
    })
}

fn missing(file: &str, line: u64, name: &str, headers: &[String]) -> DataError {
    DataError::format(
        Location::line(file, line),
        format!(
            "missing required column `{name}` (header has: {})",
            crate::error::list_excerpt(headers)
        ),
    )
}

fn text(cell: &[u8]) -> String {
    String::from_utf8_lossy(cell).into_owned()
}

/// Parses one numeric cell: `raw` is column `c` (0-based) of `line`; finite numbers only, the
/// error names line, column and value.
pub(crate) fn parse_number(raw: &[u8], c: usize, name: &str, file: &str, line: u64) -> Result<f64, DataError> {
    // Blanks other than ASCII ones are trimmed as `str::trim` does (the fast path sees none).
    let text = match raw.first().zip(raw.last()) {
        Some((a, b)) if !a.is_ascii() || !b.is_ascii() => std::str::from_utf8(raw).map_or(raw, |t| t.trim().as_bytes()),
        _ => raw,
    };
    number::parse_finite_bytes(text).map_err(|e| {
        DataError::value(
            Location::cell(file, line, c + 1, name),
            String::from_utf8_lossy(raw),
            e.message(),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_feet_and_extras() {
        let t = "# well = 2\nmd_ft,inclination_deg,azimuth_deg,tvd_published_ft\n0,0,0,0\n100,1.5,-10,99.9\n";
        let s = read_stations(t.as_bytes(), "w.csv").unwrap();
        assert_eq!(s.unit, LengthUnit::Foot);
        assert_eq!(s.rows.len(), 2);
        assert!((s.rows[1].md_m - 30.48).abs() < 1e-12);
        assert!((s.rows[1].azimuth_rad.to_degrees() - 350.0).abs() < 1e-9);
        assert_eq!(s.extra_names, vec!["tvd_published_ft".to_string()]);
        assert_eq!(s.rows[1].extra, vec!["99.9".to_string()]);
        assert_eq!(s.metadata.get("well"), Some("2"));
    }

    #[test]
    fn grid_azimuths_are_turned_to_true_north() {
        let t = "# north_reference = grid\n# grid_convergence_deg = -1.5\nmd_m,inclination_deg,azimuth_deg\n0,0,0\n30,2,0.5\n";
        let s = read_stations(t.as_bytes(), "g.csv").unwrap();
        assert!((s.rows[1].azimuth_rad.to_degrees() - 359.0).abs() < 1e-9);
        let e = read_stations(t.replace("# grid_convergence_deg = -1.5\n", "").as_bytes(), "g.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("grid_convergence_deg") && e.starts_with("g.csv"), "{e}");
        let e = read_stations(t.replace("= grid", "= magnetic").as_bytes(), "g.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("magnetic"), "{e}");
    }

    #[test]
    fn cells_parse_as_str_parse_does_after_trimming() {
        for (case, want) in [
            (" 7.5 ", 7.5),
            ("\u{a0}5", 5.0),
            ("5\u{2003}", 5.0),
            ("1e5", 1e5),
            (".5", 0.5),
        ] {
            assert_eq!(
                parse_number(case.as_bytes(), 0, "x", "w.csv", 2).unwrap(),
                want,
                "{case:?}"
            );
        }
        let e = parse_number(b"1e400", 0, "x", "w.csv", 2).unwrap_err().to_string();
        assert!(e.contains("w.csv:2:1") && e.contains("finite"), "{e}");
        let e = parse_number(b"", 0, "x", "w.csv", 2).unwrap_err().to_string();
        assert!(e.contains("not a number"), "{e}");
    }

    #[test]
    fn vertical_station_may_leave_its_azimuth_empty() {
        let t = "md_m,inclination_deg,azimuth_deg\n0,0,\n30,0.2,\n60,2,45\n90,0.5,\n";
        let s = read_stations(t.as_bytes(), "w.csv").unwrap();
        let az: Vec<f64> = s.rows.iter().map(|r| r.azimuth_rad.to_degrees().round()).collect();
        assert_eq!(az, vec![45.0, 45.0, 45.0, 45.0]);
        // An inclined station must have one.
        let t = "md_m,inclination_deg,azimuth_deg\n0,5,\n";
        let e = read_stations(t.as_bytes(), "w.csv").unwrap_err().to_string();
        assert!(e.contains("w.csv:2:3"), "{e}");
    }

    #[test]
    fn errors_name_line_and_column() {
        let t = "md_m,inclination_deg,azimuth_deg\n0,0,0\n30,abc,0\n";
        let e = read_stations(t.as_bytes(), "w.csv").unwrap_err().to_string();
        assert!(e.starts_with("w.csv:3:2 (column `inclination_deg`)"), "{e}");
        assert!(e.contains("abc"), "{e}");
        let t = "md_m,inclination_deg,azimuth_deg\n0,0,NaN\n";
        let e = read_stations(t.as_bytes(), "w.csv").unwrap_err().to_string();
        assert!(e.contains("w.csv:2:3") && e.contains("finite"), "{e}");
        let t = "md_m,inclination_deg\n0,0\n";
        let e = read_stations(t.as_bytes(), "w.csv").unwrap_err().to_string();
        assert!(e.contains("azimuth_deg"), "{e}");
    }
}
