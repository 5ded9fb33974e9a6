//! `trajectory --format las`: a computed trajectory as a LAS 2.0 file (Canadian Well Logging
//! Society, "LAS Version 2.0: A Digital Standard for Logging Data"), unwrapped, one line a
//! station, depth in the stations file's unit (`M` or `F`). The mapping of every item is in
//! docs/EXPORTS.md.
//!
//! LAS 2.0 header lines read `MNEM.UNIT DATA : DESCRIPTION`: the mnemonic runs to the first
//! dot, the unit from there to the first space, the data to the last colon. So data may
//! hold spaces and colons (a well named `A: 1` is fine) but no line breaks, and the
//! descriptions written here hold no colon.

use crate::io::export::{
    dls_course, fixed, method_label, TrajectoryExport, ANGLE_DECIMALS, DLS_DECIMALS, LENGTH_DECIMALS,
};
use crate::io::stations_file::LengthUnit;
use std::io::Result;
use std::io::Write;

/// The LAS null value (the standard's customary -999.25), written where a number is not finite.
pub const NULL: &str = "-999.25";

/// A curve of the `~Curve` section: mnemonic, unit, description, decimals in `~ASCII`.
struct Curve {
    mnemonic: &'static str,
    unit: String,
    description: &'static str,
    decimals: usize,
}

/// The depth unit's LAS mnemonic: `M`, or `F` for feet.
pub fn depth_unit(unit: LengthUnit) -> &'static str {
    match unit {
        LengthUnit::Metre => "M",
        LengthUnit::Foot => "F",
    }
}

/// The curves of `t`, in `~ASCII` column order: depth, the angles, the coordinates, dogleg
/// severity and vertical section, then the `--budget` sigma columns.
fn curves(t: &TrajectoryExport) -> Vec<Curve> {
    let l = depth_unit(t.unit);
    let dls_unit = format!("DEG/{}", dls_course(t.unit).replace("ft", "F").replace('m', "M"));
    let c = |mnemonic, unit: &str, description, decimals| Curve {
        mnemonic,
        unit: unit.to_string(),
        description,
        decimals,
    };
    let mut v = vec![
        c("DEPT", l, "MEASURED DEPTH", LENGTH_DECIMALS),
        c("INC", "DEG", "INCLINATION FROM VERTICAL", ANGLE_DECIMALS),
        c("AZI", "DEG", "AZIMUTH CLOCKWISE FROM TRUE NORTH", ANGLE_DECIMALS),
        c("NORTH", l, "NORTH DISPLACEMENT FROM THE ORIGIN", LENGTH_DECIMALS),
        c("EAST", l, "EAST DISPLACEMENT FROM THE ORIGIN", LENGTH_DECIMALS),
        c("TVD", l, "TRUE VERTICAL DEPTH", LENGTH_DECIMALS),
        c("DLS", &dls_unit, "DOGLEG SEVERITY", DLS_DECIMALS),
        c("VS", l, "VERTICAL SECTION", LENGTH_DECIMALS),
    ];
    if t.has_sigma() {
        // The order of crate::io::error_model::sigma_names.
        v.extend([
            c("SDTVD", l, "SIGMA TVD (1 SIGMA)", LENGTH_DECIMALS),
            c("SDLAT", l, "SIGMA LATERAL (1 SIGMA)", LENGTH_DECIMALS),
            c("SDHS", l, "SIGMA HIGH SIDE (1 SIGMA)", LENGTH_DECIMALS),
            c("ELMAJ", l, "ERROR ELLIPSE SEMI-MAJOR AXIS (1 SIGMA)", LENGTH_DECIMALS),
            c("ELMIN", l, "ERROR ELLIPSE SEMI-MINOR AXIS (1 SIGMA)", LENGTH_DECIMALS),
            c("ELAZ", "DEG", "ERROR ELLIPSE MAJOR AXIS AZIMUTH", ANGLE_DECIMALS),
        ]);
    }
    v
}

/// The depth step for `~Well` STEP: the common difference of consecutive depths where it
/// is the same to the printed precision, else 0 (LAS 2.0: irregular sampling).
fn depth_step(t: &TrajectoryExport) -> f64 {
    let mut steps = t.stations.windows(2).map(|p| p[1].md - p[0].md);
    let Some(first) = steps.next() else { return 0.0 };
    let tolerance = 0.5 * 10f64.powi(-(LENGTH_DECIMALS as i32));
    if first > tolerance && steps.all(|s| (s - first).abs() < tolerance) {
        first
    } else {
        0.0
    }
}

/// A header data value on one line: line breaks become spaces.
fn one_line(s: &str) -> String {
    s.replace(['\r', '\n'], " ").trim().to_string()
}

/// Header lines, aligned: `(mnemonic, unit, data, description)`.
fn write_items(w: &mut dyn Write, items: &[(&str, &str, String, &str)]) -> Result<()> {
    let head = items.iter().map(|i| i.0.len() + 1 + i.1.len()).max().unwrap_or(0);
    // Data columns align up to a width; a longer value (a well's description) only pushes
    // its own description to the right.
    let data = items.iter().map(|i| i.2.chars().count()).max().unwrap_or(0).min(24);
    for (mnemonic, unit, value, description) in items {
        let key = format!("{mnemonic}.{unit}");
        writeln!(w, " {key:<head$}  {value:<data$} : {description}")?;
    }
    Ok(())
}

/// Writes `t` as LAS 2.0: `~Version`, `~Well`, `~Curve`, `~Parameter`, `~Other`, `~ASCII`.
///
/// # Units
/// Depths and displacements in the export's unit (`M` or `F`), angles in degrees
/// (azimuths clockwise from true north, [0, 360)), dogleg severity in deg/30 m or
/// deg/100 ft; not-finite numbers as [`NULL`].
pub fn write_las(w: &mut dyn Write, t: &TrajectoryExport) -> Result<()> {
    let l = depth_unit(t.unit);
    let depth = |x: f64| fixed(x, LENGTH_DECIMALS).unwrap_or_else(|| NULL.to_string());
    let (first, last) = match (t.stations.first(), t.stations.last()) {
        (Some(a), Some(b)) => (a.md, b.md),
        _ => (f64::NAN, f64::NAN),
    };
    writeln!(w, "~Version Information")?;
    write_items(
        w,
        &[
            ("VERS", "", "2.0".into(), "CWLS LOG ASCII STANDARD - VERSION 2.0"),
            ("WRAP", "", "NO".into(), "ONE LINE PER DEPTH STEP"),
        ],
    )?;
    let info = t.well;
    let text = |v: &Option<String>| v.as_deref().map(one_line).unwrap_or_default();
    let mut well = vec![
        ("STRT", l, depth(first), "START DEPTH"),
        ("STOP", l, depth(last), "STOP DEPTH"),
        ("STEP", l, depth(depth_step(t)), "STEP (0 WHERE IRREGULAR)"),
        ("NULL", "", NULL.to_string(), "NULL VALUE"),
        ("COMP", "", text(&info.company), "COMPANY"),
        ("WELL", "", text(&info.well), "WELL"),
        ("FLD", "", text(&info.field), "FIELD"),
        ("LOC", "", text(&info.location), "LOCATION"),
        ("PROV", "", text(&info.province), "PROVINCE"),
    ];
    if info.country.is_some() {
        well.push(("CTRY", "", text(&info.country), "COUNTRY"));
    }
    well.extend([
        ("SRVC", "", text(&info.service_company), "SERVICE COMPANY"),
        ("DATE", "", text(&info.date), "LOG DATE"),
        ("UWI", "", text(&info.uwi), "UNIQUE WELL ID"),
    ]);
    if info.api.is_some() {
        well.push(("API", "", text(&info.api), "API NUMBER"));
    }
    writeln!(w, "~Well Information")?;
    write_items(w, &well)?;

    let curves = curves(t);
    writeln!(w, "~Curve Information")?;
    let items: Vec<(&str, &str, String, &str)> = curves
        .iter()
        .map(|c| (c.mnemonic, c.unit.as_str(), String::new(), c.description))
        .collect();
    write_items(w, &items)?;

    let tie = &t.tie_in;
    let tie_note = if tie.given {
        "TIE-IN"
    } else {
        "TIE-IN (NONE GIVEN - VERTICAL FROM MD 0 AT THE ORIGIN)"
    };
    let angle = |x: f64| fixed(x, ANGLE_DECIMALS).unwrap_or_else(|| NULL.to_string());
    let mut params = Vec::new();
    if let Some(lat) = t.latitude_deg {
        params.push(("LATI", "DEG", lat.to_string(), "LATITUDE (NORTH POSITIVE)"));
    }
    params.extend([
        (
            "METH",
            "",
            method_label(t.method).to_string(),
            "TRAJECTORY CALCULATION METHOD",
        ),
        (
            "AZRF",
            "",
            format!("{} NORTH", t.north_reference.to_uppercase()),
            "AZIMUTH REFERENCE",
        ),
        ("VSAZ", "DEG", angle(t.vs_azimuth_deg), "VERTICAL SECTION AZIMUTH"),
        ("TIMD", l, depth(tie.md), tie_note),
        ("TINS", l, depth(tie.north), "TIE-IN NORTH"),
        ("TIEW", l, depth(tie.east), "TIE-IN EAST"),
        ("TITVD", l, depth(tie.tvd), "TIE-IN TVD"),
    ]);
    if let Some(g) = t.grid_convergence_deg {
        params.push((
            "GRIDCONV",
            "DEG",
            angle(g),
            "GRID CONVERGENCE (GRID NORTH EAST OF TRUE POSITIVE)",
        ));
    }
    if let Some((inc, azi)) = tie.direction_deg {
        params.push(("TIINC", "DEG", angle(inc), "TIE-IN INCLINATION"));
        params.push(("TIAZI", "DEG", angle(azi), "TIE-IN AZIMUTH"));
    }
    if let Some(model) = t.error_model {
        params.push(("EMOD", "", one_line(model), "ERROR MODEL OF THE SIGMA CURVES"));
    }
    writeln!(w, "~Parameter Information")?;
    write_items(w, &params)?;

    writeln!(w, "~Other Information")?;
    writeln!(
        w,
        "Trajectory computed by gyrosurvey {} from {} ({}).",
        env!("CARGO_PKG_VERSION"),
        one_line(t.source),
        method_label(t.method)
    )?;

    // The data: every cell formatted first, so that each column is right-aligned.
    let cells: Vec<Vec<String>> = t
        .stations
        .iter()
        .map(|s| {
            let base = [
                s.md,
                s.inclination_deg,
                s.azimuth_deg,
                s.north,
                s.east,
                s.tvd,
                s.dls,
                s.vsec,
            ];
            base.iter()
                .chain(s.sigma.iter().flatten())
                .zip(&curves)
                .map(|(x, c)| fixed(*x, c.decimals).unwrap_or_else(|| NULL.to_string()))
                .collect()
        })
        .collect();
    let widths: Vec<usize> = (0..curves.len())
        .map(|k| {
            cells
                .iter()
                .filter_map(|r| r.get(k))
                .map(String::len)
                .max()
                .unwrap_or(0)
        })
        .collect();
    let names: Vec<&str> = curves.iter().map(|c| c.mnemonic).collect();
    writeln!(w, "~ASCII {}", names.join(" "))?;
    let mut line = String::new();
    for row in &cells {
        line.clear();
        for (cell, width) in row.iter().zip(&widths) {
            line.push_str(&format!(" {cell:>width$}"));
        }
        writeln!(w, "{line}")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::trajectory::Method;
    use crate::io::export::{ExportStation, TieInPoint, WellInfo};

    fn station(md: f64) -> ExportStation {
        ExportStation {
            md,
            inclination_deg: 1.0,
            azimuth_deg: 2.0,
            north: 0.0,
            east: 0.0,
            tvd: md,
            dls: 0.0,
            vsec: 0.0,
            sigma: None,
        }
    }

    fn export<'a>(well: &'a WellInfo, stations: &'a [ExportStation]) -> TrajectoryExport<'a> {
        TrajectoryExport {
            well,
            north_reference: "true",
            grid_convergence_deg: None,
            unit: LengthUnit::Foot,
            method: Method::MinimumCurvature,
            vs_azimuth_deg: 0.0,
            tie_in: TieInPoint {
                md: 0.0,
                north: 0.0,
                east: 0.0,
                tvd: 0.0,
                given: false,
                direction_deg: None,
            },
            latitude_deg: None,
            error_model: None,
            source: "x.stations.csv",
            stations,
        }
    }

    #[test]
    fn the_step_is_zero_where_the_depths_are_irregular() {
        let well = WellInfo::default();
        let regular: Vec<ExportStation> = [0.0, 100.0, 200.0].map(station).to_vec();
        assert_eq!(depth_step(&export(&well, &regular)), 100.0);
        let irregular: Vec<ExportStation> = [0.0, 100.0, 250.0].map(station).to_vec();
        assert_eq!(depth_step(&export(&well, &irregular)), 0.0);
        assert_eq!(depth_step(&export(&well, &regular[..1])), 0.0);
    }

    #[test]
    fn feet_give_f_units_and_a_dls_per_100_ft() {
        let well = WellInfo {
            well: Some("A: 1\nB".into()),
            ..WellInfo::default()
        };
        let stations = [station(0.0), station(100.0)];
        let mut out = Vec::new();
        write_las(&mut out, &export(&well, &stations)).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains(" STRT.F "), "{text}");
        assert!(text.contains(" DLS.DEG/100F "), "{text}");
        assert!(text.contains(" A: 1 B "), "{text}");
    }
}
