//! `trajectory --format witsml`: a computed trajectory as a WITSML 1.4.1.1 `trajectorys`
//! document (Energistics, data schema 1.4.1.1, `obj_trajectory.xsd` and
//! `cs_trajectoryStation.xsd`), one `trajectory` of `trajectoryStation`s. The mapping of
//! every element is in docs/EXPORTS.md.
//!
//! The schema fixes the order of the elements (an `xsd:sequence`), so they are written in it:
//! in `trajectory`, nameWell, nameWellbore, name, mdMn, mdMx, serviceCompany, aziVertSect,
//! dispNsVertSectOrig, dispEwVertSectOrig, aziRef, the trajectoryStations, commonData; in a
//! station, typeTrajStation, typeSurveyTool, calcAlgorithm, md, tvd, incl, azi, dispNs,
//! dispEw, vertSect, dls (the schema's other elements, all optional, are not written).
//! Required by the schema: the `version` attribute of `trajectorys`; `nameWell`,
//! `nameWellbore`, `name` of a trajectory; `typeTrajStation` and `md` of a station. Names
//! are `nameString`s (at most 64 characters), uids `uidString`s (at most 64): longer ones are
//! cut. All text is XML-escaped.

use crate::io::export::{
    dls_course, fixed, method_label, ExportStation, TrajectoryExport, ANGLE_DECIMALS, DLS_DECIMALS, LENGTH_DECIMALS,
};
use crate::io::stations_file::LengthUnit;
use std::borrow::Cow;
use std::io::Result;
use std::io::Write;

/// The WITSML 1.x data namespace.
pub const NAMESPACE: &str = "http://www.witsml.org/schemas/1series";
/// The data schema version written.
pub const VERSION: &str = "1.4.1.1";

/// The longest `nameString` and `uidString` of WITSML 1.4.1.1.
const NAME_MAX: usize = 64;

/// `s` escaped for XML text and attribute values (`&`, `<`, `>`, `"`, `'`), with the
/// characters XML 1.0 forbids (controls other than tab and line breaks) left out.
pub fn escape(s: &str) -> Cow<'_, str> {
    let forbidden = |c: char| c < ' ' && !matches!(c, '\t' | '\n' | '\r');
    if !s.contains(['&', '<', '>', '"', '\'']) && !s.chars().any(forbidden) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 16);
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if forbidden(c) => {}
            c => out.push(c),
        }
    }
    Cow::Owned(out)
}

/// A name for a `nameString`: one line, at most 64 characters.
fn name(s: &str) -> String {
    s.replace(['\r', '\n'], " ").trim().chars().take(NAME_MAX).collect()
}

/// A uid from free text: letters, digits, `-`, `_` and `.` kept, runs of anything else one
/// `-`, at most 64 characters; `fallback` where nothing is left.
pub fn uid(s: &str, fallback: &str) -> String {
    let mut out = String::new();
    for c in s.trim().chars() {
        if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
            out.push(c);
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    let out: String = out.trim_matches('-').chars().take(NAME_MAX).collect();
    if out.is_empty() {
        fallback.to_string()
    } else {
        out
    }
}

/// The WITSML unit symbols of a length unit: `m` or `ft`, and the dogleg severity's.
fn uoms(unit: LengthUnit) -> (&'static str, String) {
    (unit.suffix(), format!("dega/{}", dls_course(unit)))
}

/// One station's elements, in schema order; a tie-in has only md, tvd,
/// incl, azi and the displacements.
struct Station<'a> {
    uid: Cow<'a, str>,
    kind: &'static str,
    tool: Option<&'static str>,
    algorithm: Option<&'static str>,
    s: ExportStation,
    with_vs_dls: bool,
}

fn write_station(w: &mut dyn Write, st: &Station, l: &str, dls_uom: &str) -> Result<()> {
    let num = |x: f64, d: usize| fixed(x, d);
    writeln!(w, "    <trajectoryStation uid=\"{}\">", escape(&st.uid))?;
    writeln!(w, "      <typeTrajStation>{}</typeTrajStation>", st.kind)?;
    if let Some(tool) = st.tool {
        writeln!(w, "      <typeSurveyTool>{tool}</typeSurveyTool>")?;
    }
    if let Some(a) = st.algorithm {
        writeln!(w, "      <calcAlgorithm>{a}</calcAlgorithm>")?;
    }
    let s = &st.s;
    let mut measures = vec![
        ("md", l, num(s.md, LENGTH_DECIMALS)),
        ("tvd", l, num(s.tvd, LENGTH_DECIMALS)),
        ("incl", "dega", num(s.inclination_deg, ANGLE_DECIMALS)),
        ("azi", "dega", num(s.azimuth_deg, ANGLE_DECIMALS)),
        ("dispNs", l, num(s.north, LENGTH_DECIMALS)),
        ("dispEw", l, num(s.east, LENGTH_DECIMALS)),
    ];
    if st.with_vs_dls {
        measures.push(("vertSect", l, num(s.vsec, LENGTH_DECIMALS)));
        measures.push(("dls", dls_uom, num(s.dls, DLS_DECIMALS)));
    }
    // A measure that is not a number is left out (md never is: the reader refuses it).
    for (tag, uom, value) in measures {
        if let Some(v) = value {
            writeln!(w, "      <{tag} uom=\"{uom}\">{v}</{tag}>")?;
        }
    }
    writeln!(w, "    </trajectoryStation>")?;
    Ok(())
}

/// Writes `t` as a WITSML 1.4.1.1 `trajectorys` document with one `trajectory`.
///
/// # Units
/// Lengths in the export's unit (`uom="m"` or `"ft"`), angles `dega` (azimuths clockwise
/// from true north, [0, 360)), dogleg severity `dega/30m` or `dega/100ft`.
pub fn write_witsml(w: &mut dyn Write, t: &TrajectoryExport) -> Result<()> {
    let (l, dls_uom) = uoms(t.unit);
    let info = t.well;
    let well_name = name(&t.well_name());
    let wellbore_name = name(info.wellbore.as_deref().unwrap_or(&well_name));
    let uid_well = uid(
        info.uwi.as_deref().or(info.api.as_deref()).unwrap_or(&well_name),
        "well-1",
    );
    let uid_wellbore = match &info.wellbore {
        Some(b) => uid(b, "wellbore-1"),
        None => format!("{}-wb1", uid_well.chars().take(NAME_MAX - 4).collect::<String>()),
    };
    let stem = t.source_stem();
    let traj_name = name(&stem);
    let traj_uid = uid(&stem, "trajectory-1");

    // The tie-in as the first station, unless the first station is at its depth.
    let first = t.stations.first();
    let tie = &t.tie_in;
    let tie_station = match first {
        Some(f) if f.md > tie.md => Some(ExportStation {
            md: tie.md,
            // A full tie-on has its own direction; a given tie-in without one is joined to
            // the first station along that station's direction; the implied one is vertical.
            inclination_deg: match (tie.direction_deg, tie.given) {
                (Some((inc, _)), _) => inc,
                (None, true) => f.inclination_deg,
                (None, false) => 0.0,
            },
            azimuth_deg: match (tie.direction_deg, tie.given) {
                (Some((_, azi)), _) => azi,
                (None, true) => f.azimuth_deg,
                (None, false) => 0.0,
            },
            north: tie.north,
            east: tie.east,
            tvd: tie.tvd,
            dls: f64::NAN,
            vsec: f64::NAN,
            sigma: None,
        }),
        _ => None,
    };
    let mds = tie_station.iter().chain(t.stations).map(|s| s.md);
    let md_min = mds.clone().fold(f64::INFINITY, f64::min);
    let md_max = mds.fold(f64::NEG_INFINITY, f64::max);

    writeln!(w, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>")?;
    writeln!(w, "<trajectorys xmlns=\"{NAMESPACE}\" version=\"{VERSION}\">")?;
    writeln!(
        w,
        "  <trajectory uidWell=\"{}\" uidWellbore=\"{}\" uid=\"{}\">",
        escape(&uid_well),
        escape(&uid_wellbore),
        escape(&traj_uid)
    )?;
    writeln!(w, "    <nameWell>{}</nameWell>", escape(&well_name))?;
    writeln!(w, "    <nameWellbore>{}</nameWellbore>", escape(&wellbore_name))?;
    writeln!(w, "    <name>{}</name>", escape(&traj_name))?;
    for (tag, x) in [("mdMn", md_min), ("mdMx", md_max)] {
        if let Some(v) = fixed(x, LENGTH_DECIMALS) {
            writeln!(w, "    <{tag} uom=\"{l}\">{v}</{tag}>")?;
        }
    }
    if let Some(s) = &info.service_company {
        writeln!(w, "    <serviceCompany>{}</serviceCompany>", escape(&name(s)))?;
    }
    if let Some(v) = fixed(t.vs_azimuth_deg, ANGLE_DECIMALS) {
        writeln!(w, "    <aziVertSect uom=\"dega\">{v}</aziVertSect>")?;
    }
    // The vertical section is measured from the origin (the well's north/east zero).
    writeln!(w, "    <dispNsVertSectOrig uom=\"{l}\">0.0</dispNsVertSectOrig>")?;
    writeln!(w, "    <dispEwVertSectOrig uom=\"{l}\">0.0</dispEwVertSectOrig>")?;
    // A gyro's azimuth is referred to true north; `--north grid` lists grid azimuths.
    writeln!(w, "    <aziRef>{} north</aziRef>", t.north_reference)?;
    if let Some(s) = tie_station {
        let st = Station {
            uid: Cow::Borrowed("tie-in"),
            kind: "tie in point",
            tool: None,
            algorithm: None,
            s,
            with_vs_dls: false,
        };
        write_station(w, &st, l, &dls_uom)?;
    }
    for (i, s) in t.stations.iter().enumerate() {
        let st = Station {
            uid: Cow::Owned(format!("stn-{}", i + 1)),
            // "gyro north seeking" is deprecated in 1.4.1.1 in favour of typeSurveyTool
            // (also written) but still in the TrajStationType enumeration.
            kind: "gyro north seeking",
            tool: Some("gyroscopic north seeking"),
            algorithm: Some(method_label(t.method)),
            s: *s,
            with_vs_dls: true,
        };
        write_station(w, &st, l, &dls_uom)?;
    }
    let mut comments = format!(
        "Computed by gyrosurvey {} from {} by {}",
        env!("CARGO_PKG_VERSION"),
        t.source,
        method_label(t.method)
    );
    if let Some(lat) = t.latitude_deg {
        comments.push_str(&format!("; latitude {lat} deg"));
    }
    if !tie.given {
        comments.push_str("; no tie-in given: vertical from MD 0 at the origin");
    }
    writeln!(w, "    <commonData>")?;
    writeln!(w, "      <sourceName>gyrosurvey</sourceName>")?;
    writeln!(w, "      <comments>{}</comments>", escape(&comments))?;
    writeln!(w, "    </commonData>")?;
    writeln!(w, "  </trajectory>")?;
    writeln!(w, "</trajectorys>")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped() {
        assert_eq!(escape("plain"), "plain");
        assert_eq!(
            escape("a<b & \"c\" 'd'>"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;"
        );
        assert_eq!(escape("bell\u{7}tab\t"), "belltab\t");
    }

    #[test]
    fn uids_are_plain_and_short() {
        assert_eq!(uid("  Well A/1 (main) ", "x"), "Well-A-1-main");
        assert_eq!(uid("***", "x"), "x");
        assert_eq!(uid(&"a".repeat(100), "x").len(), 64);
    }
}
