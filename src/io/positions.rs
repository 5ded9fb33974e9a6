//! Position summaries (`*.positions.csv`, docs/FORMATS.md section 2): the averaged form of
//! point stations, one row a frame position. `ingest` writes them; `compass` reads them,
//! and so does a lab table such as the paper's.
//!
//! ```text
//! # gyrosurvey-positions 1
//! # latitude_deg = 60.0
//! # calibrated = yes
//! station,md_m,position,t_s,frame_deg,gyro_dph,ax_g,ay_g,az_g,samples,duration_s
//! 1,250.000,1,20.000,0.0000,5.468000,0.00000000,0.00000000,1.00000000,4000,40.000
//! ```
//!
//! `position` is 1..=5 in the order visited (0, 90, 180, 270, 0 deg); `t_s` the
//! mid-time of the averaging window; `frame_deg`, `samples`, `duration_s` and `rejected`
//! (the samples left out of the mean as outliers) may be empty or absent, and the depth
//! may be `md_ft`. A station's rows are consecutive with
//! positions increasing; a position that is not there is a
//! [`StationProblem::MissingPosition`]. `calibrated = yes` says the averages are already
//! calibrated (so a calibration is not applied twice).

use crate::core::sample::{PositionMean, StationPositions, StationProblem};
use crate::error::{DataError, Location};
use crate::io::limits::sample::*;
use crate::io::meta::{read_metadata, Metadata};
use crate::io::number::Fixed;
use crate::io::stations_file::parse_number;
use crate::io::text::{field_count, CsvRecords};
use crate::units::{dph_to_rps, g_to_mps2, mps2_to_g, rps_to_dph, FOOT_M};
use nalgebra::Vector3;
use std::io::{BufRead, Write};

/// The first line of a position summary.
pub const POSITIONS_KIND: &str = "gyrosurvey-positions 1";

/// Writes a position summary: the kind line, `meta` (its own kind line left out), then
/// one row per position. Fixed decimals: `md_m`, `t_s`, `duration_s` 3; `frame_deg` 4;
/// `gyro_dph` 6 (1e-6 deg/h); `a*_g` 8 (1e-8 g), far below a probe's noise. `samples`
/// counts the samples averaged, `rejected` those left out as outliers.
pub fn write_positions(w: &mut dyn Write, meta: &Metadata, stations: &[StationPositions]) -> std::io::Result<()> {
    writeln!(w, "# {POSITIONS_KIND}")?;
    for (k, v) in &meta.entries {
        writeln!(w, "# {k} = {v}")?;
    }
    writeln!(
        w,
        "station,md_m,position,t_s,frame_deg,gyro_dph,ax_g,ay_g,az_g,samples,duration_s,rejected"
    )?;
    for st in stations {
        for p in &st.positions {
            let a = p.accel_mps2.map(mps2_to_g);
            let frame = p
                .frame_rad
                .map(|f| Fixed(f.to_degrees(), 4).to_string())
                .unwrap_or_default();
            let samples = p.samples.map(|n| n.to_string()).unwrap_or_default();
            let duration = p.duration_s.map(|d| Fixed(d, 3).to_string()).unwrap_or_default();
            let rejected = p.rejected.map(|n| n.to_string()).unwrap_or_default();
            writeln!(
                w,
                "{},{},{},{},{frame},{},{},{},{},{samples},{duration},{rejected}",
                st.station,
                Fixed(st.md_m, 3),
                p.position,
                Fixed(p.t_s, 3),
                Fixed(rps_to_dph(p.gyro_rps), 6),
                Fixed(a.x, 8),
                Fixed(a.y, 8),
                Fixed(a.z, 8)
            )?;
        }
    }
    Ok(())
}

/// Reads a position summary; `file` names it in errors.
///
/// Required columns `station`, `position`, `t_s`, `gyro_dph`, `ax_g`, `ay_g`, `az_g`;
/// optional `md_m` or `md_ft` (0 when absent), `frame_deg`, `samples`, `duration_s`,
/// `rejected`; other columns are ignored. Every number within its physical range
/// ([`crate::io::limits::sample`], docs/LIMITS.md). Returns the metadata and the stations
/// in file order, SI; a position that left out more than 1 % of its samples as outliers
/// (`samples` and `rejected` given) is a [`StationProblem::Outliers`] of its station.
pub fn read_positions<R: BufRead>(mut r: R, file: &str) -> Result<(Metadata, Vec<StationPositions>), DataError> {
    let (meta, meta_lines) = read_metadata(&mut r, file)?;
    let mut records = CsvRecords::new(r, file, meta_lines);
    let no_header = || DataError::format(Location::file(file), "empty file: no header line");
    let headers = records.header()?.ok_or_else(no_header)?;
    if headers.iter().all(|h| h.is_empty()) {
        return Err(no_header());
    }
    let header_line = records.line();
    let find = |name: &str| headers.iter().position(|h| h == name);
    let need = |name: &str| {
        find(name).ok_or_else(|| {
            DataError::format(
                Location::line(file, header_line),
                format!(
                    "missing required column `{name}` (header has: {})",
                    crate::error::list_excerpt(&headers)
                ),
            )
        })
    };
    let station_col = need("station")?;
    let position_col = need("position")?;
    let t_col = need("t_s")?;
    let gyro_col = need("gyro_dph")?;
    let a_cols = [need("ax_g")?, need("ay_g")?, need("az_g")?];
    let depth = match (find("md_m"), find("md_ft")) {
        (Some(_), Some(_)) => {
            return Err(DataError::format(
                Location::line(file, header_line),
                "both `md_m` and `md_ft` columns",
            ))
        }
        (Some(c), None) => Some((c, 1.0)),
        (None, Some(c)) => Some((c, FOOT_M)),
        (None, None) => None,
    };
    let (frame_col, samples_col, duration_col, rejected_col) =
        (find("frame_deg"), find("samples"), find("duration_s"), find("rejected"));

    let mut stations: Vec<StationPositions> = Vec::new();
    while let Some((line, rec)) = records.next_record()? {
        if rec.len() != headers.len() {
            return Err(field_count(file, line, rec.len(), headers.len()));
        }
        let num = |c: usize| parse_number(&rec[c], c, &headers[c], file, line);
        let opt = |c: Option<usize>| -> Result<Option<f64>, DataError> {
            match c {
                Some(c) if !rec[c].trim_ascii().is_empty() => num(c).map(Some),
                _ => Ok(None),
            }
        };
        let bad = |c: usize, why: &str| {
            DataError::value(
                Location::cell(file, line, c + 1, &headers[c]),
                String::from_utf8_lossy(&rec[c]),
                why,
            )
        };
        let integer = |c: usize, lo: f64, hi: f64, why: &str| -> Result<u64, DataError> {
            let x = num(c)?;
            if x.fract() != 0.0 || x < lo || x > hi {
                return Err(bad(c, why));
            }
            Ok(x as u64)
        };
        // A number in SI within its physical range (docs/LIMITS.md), else an error naming
        // the cell.
        let within = |c: usize, si: f64, max: f64, why: &str| -> Result<f64, DataError> {
            if si.abs() <= max {
                Ok(si)
            } else {
                Err(bad(c, why))
            }
        };
        let accel =
            |c: usize| -> Result<f64, DataError> { within(c, g_to_mps2(num(c)?), ACCEL_MAX_MPS2, ACCEL_REFUSAL) };
        let station = integer(station_col, 1.0, 1e9, "a station number is an integer >= 1")? as usize;
        let position = integer(position_col, 1.0, 5.0, "a position is 1, 2, 3, 4 or 5")? as u8;
        let md_m = match depth {
            Some((c, k)) => within(c, num(c)? * k, DEPTH_MAX_M, DEPTH_REFUSAL)?,
            None => 0.0,
        };
        let count = |col: Option<usize>, lo: f64, why: &str| -> Result<Option<usize>, DataError> {
            match col {
                Some(c) if opt(Some(c))?.is_some() => Ok(Some(integer(c, lo, 1e15, why)? as usize)),
                _ => Ok(None),
            }
        };
        let samples = count(samples_col, 1.0, "samples is a count >= 1")?;
        let rejected = count(rejected_col, 0.0, "rejected is a count >= 0")?;
        let duration_s = opt(duration_col)?;
        if let (Some(d), Some(c)) = (duration_s, duration_col) {
            if !DURATION.contains(d) {
                return Err(bad(c, &DURATION.refusal()));
            }
        }
        let frame_rad = match frame_col {
            Some(c) => opt(Some(c))?
                .map(|f| within(c, f.to_radians(), FRAME_MAX_RAD, FRAME_REFUSAL))
                .transpose()?,
            None => None,
        };
        let mean = PositionMean {
            position,
            t_s: within(t_col, num(t_col)?, TIME_MAX_S, TIME_REFUSAL)?,
            frame_rad,
            gyro_rps: within(gyro_col, dph_to_rps(num(gyro_col)?), GYRO_MAX_RPS, GYRO_REFUSAL)?,
            accel_mps2: Vector3::new(accel(a_cols[0])?, accel(a_cols[1])?, accel(a_cols[2])?),
            samples,
            duration_s,
            rejected,
        };
        match stations.last_mut() {
            Some(st) if st.station == station => {
                let last = st.positions.last().map_or(0, |p| p.position);
                if position <= last {
                    return Err(bad(
                        position_col,
                        "positions of a station must increase (1..5 in the order visited)",
                    ));
                }
                if (md_m - st.md_m).abs() > 1e-6 {
                    return Err(bad(depth.map_or(0, |d| d.0), "the depth differs within one station"));
                }
                // The positions were visited in this order, so their mid-times increase.
                if st.positions.last().is_some_and(|p| mean.t_s <= p.t_s) {
                    return Err(bad(
                        t_col,
                        "time does not increase within the station (positions are visited in order)",
                    ));
                }
                st.positions.push(mean);
            }
            _ => {
                if stations.iter().any(|s| s.station == station) {
                    return Err(bad(station_col, "the station's rows are not together"));
                }
                stations.push(StationPositions {
                    station,
                    md_m,
                    positions: vec![mean],
                    problems: Vec::new(),
                });
            }
        }
    }
    if stations.is_empty() {
        return Err(DataError::format(
            Location::line(file, header_line),
            "no positions: the file has a header but no rows",
        ));
    }
    for st in &mut stations {
        st.problems = (1..=5u8)
            .filter(|p| !st.positions.iter().any(|m| m.position == *p))
            .map(|position| StationProblem::MissingPosition { position })
            .collect();
        let outliers = st.outlier_problems();
        st.problems.extend(outliers);
    }
    Ok((meta, stations))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn station(n: usize, md_m: f64, skip: Option<u8>) -> StationPositions {
        let positions: Vec<PositionMean> = (1..=5u8)
            .filter(|p| Some(*p) != skip)
            .map(|p| PositionMean {
                position: p,
                t_s: 20.0 + 45.0 * p as f64,
                frame_rad: Some(FRAC_PI_2 * (p as f64 - 1.0)),
                gyro_rps: dph_to_rps(5.0 + p as f64 * 1.234567),
                accel_mps2: Vector3::new(0.1, -0.2, 9.7) * p as f64 / 3.0,
                samples: Some(4000),
                duration_s: Some(40.0),
                rejected: Some(p as usize - 1),
            })
            .collect();
        StationPositions {
            station: n,
            md_m,
            problems: skip
                .map(|position| vec![StationProblem::MissingPosition { position }])
                .unwrap_or_default(),
            positions,
        }
    }

    #[test]
    fn write_read_round_trip() {
        let mut meta = Metadata {
            kind: Some("gyrosurvey-log 1".into()),
            entries: vec![("latitude_deg".into(), "61.2".into())],
        };
        meta.set("calibrated", "yes");
        let stations = vec![station(1, 250.0, None), station(2, 280.5, Some(3))];
        let mut out = Vec::new();
        write_positions(&mut out, &meta, &stations).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.starts_with("# gyrosurvey-positions 1\n# latitude_deg = 61.2\n# calibrated = yes\n"));
        let (m, back) = read_positions(text.as_bytes(), "p.csv").unwrap();
        assert_eq!(m.get("calibrated"), Some("yes"));
        assert_eq!(back.len(), 2);
        for (a, b) in stations.iter().zip(&back) {
            assert_eq!((a.station, a.md_m, &a.problems), (b.station, b.md_m, &b.problems));
            assert_eq!(a.positions.len(), b.positions.len());
            for (p, q) in a.positions.iter().zip(&b.positions) {
                assert_eq!(
                    (p.position, p.samples, p.duration_s, p.rejected),
                    (q.position, q.samples, q.duration_s, q.rejected)
                );
                assert!((p.t_s - q.t_s).abs() < 1e-9);
                assert!((p.frame_rad.unwrap() - q.frame_rad.unwrap()).abs() < 1e-6);
                assert!((rps_to_dph(p.gyro_rps - q.gyro_rps)).abs() < 1e-6);
                assert!((p.accel_mps2 - q.accel_mps2).abs().max() < 1e-7);
            }
        }
    }

    #[test]
    fn reads_the_paper_table() {
        // The repository's copy of ../shared/data/paper/paper-table.positions.csv.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/paper/paper-table.positions.csv");
        let text = std::fs::read_to_string(path).unwrap();
        let (m, st) = read_positions(text.as_bytes(), "paper").unwrap();
        assert_eq!(m.get("latitude_deg"), Some("60.0"));
        assert!(!st.is_empty() && st.iter().all(|s| s.is_complete() && s.problems.is_empty()));
        let p = &st[0].positions[1];
        assert!((rps_to_dph(p.gyro_rps) - 13.165).abs() < 1e-9);
        assert_eq!((p.samples, p.duration_s, p.rejected), (None, None, None));
        assert!((p.frame_rad.unwrap() - FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn errors_name_line_column_value() {
        let h = "station,md_m,position,t_s,gyro_dph,ax_g,ay_g,az_g\n1,0,1,40,5,0,0,1\n";
        let err = |rest: &str| {
            read_positions(format!("{h}{rest}").as_bytes(), "p.csv")
                .unwrap_err()
                .to_string()
        };
        let e = err("1,0,6,40,5,0,0,1\n");
        assert!(e.contains("p.csv:3:3 (column `position`)") && e.contains("`6`"), "{e}");
        let e = err("1,0,1,80,5,0,0,1\n");
        assert!(e.contains("p.csv:3:3") && e.contains("increase"), "{e}");
        let e = err("2,0,1,80,5,0,0,1\n1,0,2,80,5,0,0,1\n");
        assert!(e.contains("p.csv:4:1") && e.contains("together"), "{e}");
        let e = err("1,0,2,80,x,0,0,1\n");
        assert!(e.contains("p.csv:3:5 (column `gyro_dph`)") && e.contains("`x`"), "{e}");
        let e = err("1,0,2,40,5,0,0,1\n");
        assert!(e.contains("p.csv:3:4 (column `t_s`)") && e.contains("`40`"), "{e}");
        // Physical ranges (docs/LIMITS.md) name the cell.
        let e = err("1,0,2,80,1e300,0,0,1\n");
        assert!(
            e.contains("p.csv:3:5 (column `gyro_dph`)") && e.contains("out of range"),
            "{e}"
        );
        let e = err("1,0,2,1e300,5,0,0,1\n");
        assert!(
            e.contains("p.csv:3:4 (column `t_s`)") && e.contains("out of range"),
            "{e}"
        );
        let e = err("1,1e300,2,80,5,0,0,1\n");
        assert!(
            e.contains("p.csv:3:2 (column `md_m`)") && e.contains("out of range"),
            "{e}"
        );
        let e = read_positions("station,position\n".as_bytes(), "p.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("t_s"), "{e}");
    }
}
