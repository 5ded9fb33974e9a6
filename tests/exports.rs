//! `trajectory --format las|witsml` (issue #7 point 3): the LAS file read back by the Python
//! `lasio` package (skipped with a message where python3 or lasio is absent, a failure under
//! `CI=true`: `.ci/run` installs lasio in a virtual environment), the WITSML
//! document parsed by a small XML reader here and checked against the required elements and
//! the element order of WITSML 1.4.1.1's `obj_trajectory` / `cs_trajectoryStation`
//! (written out below from the schema, not from the writer), and both compared with the
//! CSV output of the same run.

mod common;

use common::{bin, root};
use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

/// The CSV of `trajectory`, by column name.
fn csv_columns(text: &str) -> HashMap<String, Vec<f64>> {
    // The `# key = value` block first (the input's metadata), then the header.
    let mut lines = text.lines().skip_while(|l| l.starts_with('#'));
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: HashMap<String, Vec<f64>> = header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for line in lines {
        for (h, cell) in header.iter().zip(line.split(',')) {
            cols.get_mut(h).unwrap().push(cell.parse().unwrap_or(f64::NAN));
        }
    }
    cols
}

fn trajectory(args: &[&str]) -> String {
    let out = bin().arg("trajectory").args(args).arg("-q").output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Asserts `got` equals `want` to half a unit of `decimals` places (the printed precision).
fn assert_printed(got: f64, want: f64, decimals: i32, what: &str) {
    let tol = 0.5 * 10f64.powi(-decimals) + 1e-9;
    assert!(
        (got - want).abs() <= tol,
        "{what}: {got} against {want} (tolerance {tol})"
    );
}

/// Whether python3 can import `module`; a note on stderr that `what` is skipped where not.
fn python_has(module: &str, what: &str) -> bool {
    let ok = Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        common::missing_tool(&format!(
            "{what} needs python3 with {module} on PATH (lasio: pip install lasio in a virtual environment)"
        ));
    }
    ok
}

fn python_with_lasio() -> bool {
    python_has("lasio", "the LAS read-back")
}

/// Reads `path` with lasio and returns its sections as JSON.
fn lasio_read(path: &Path) -> serde_json::Value {
    let script = r#"
import json, math, sys, lasio
las = lasio.read(sys.argv[1])
def items(section):
    return {i.mnemonic: {"unit": i.unit, "value": str(i.value), "descr": i.descr} for i in section}
def clean(x):
    return None if isinstance(x, float) and math.isnan(x) else x
doc = {
    "version": items(las.version),
    "well": items(las.well),
    "params": items(las.params),
    "other": las.other,
    "curves": [{"mnemonic": c.mnemonic, "unit": c.unit,
                "data": [clean(float(v)) for v in c.data]} for c in las.curves],
}
print(json.dumps(doc))
"#;
    let out = Command::new("python3")
        .args(["-c", script, path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "lasio: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The curve mnemonic of each CSV column, and the decimals both are printed with.
fn las_columns(u: &str) -> Vec<(&'static str, String, i32)> {
    let dls = if u == "m" { "dls_deg_30m" } else { "dls_deg_100ft" };
    vec![
        ("DEPT", format!("md_{u}"), 4),
        ("INC", "inclination_deg".into(), 6),
        ("AZI", "azimuth_deg".into(), 6),
        ("NORTH", format!("north_{u}"), 4),
        ("EAST", format!("east_{u}"), 4),
        ("TVD", format!("tvd_{u}"), 4),
        ("DLS", dls.into(), 4),
        ("VS", format!("vsec_{u}"), 4),
    ]
}

#[test]
fn las_reads_back_through_lasio_with_well_items_units_and_values() {
    if !python_with_lasio() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let stations = root().join("data/demo-point.stations.csv");
    let st = stations.to_str().unwrap();
    let las = dir.path().join("demo.las");
    let well_args = [
        "--well",
        "Demo: 1 & <two>",
        "--company",
        "ACME Oil",
        "--field",
        "Vystrinskoye",
        "--service-company",
        "Gyro Co",
        "--uwi",
        "100/01-02-003-04W5/0",
        "--date",
        "2026-12-13",
    ];
    let common = ["--vs-azimuth", "65", "--budget", "probe"];
    trajectory(
        &[
            &[st, "--format", "las", "-o", las.to_str().unwrap()][..],
            &common,
            &well_args,
        ]
        .concat(),
    );
    let csv = csv_columns(&trajectory(&[&[st, "--format", "csv"][..], &common].concat()));
    let doc = lasio_read(&las);

    assert_eq!(doc["version"]["VERS"]["value"], "2.0");
    assert_eq!(doc["version"]["WRAP"]["value"], "NO");
    let well = &doc["well"];
    for (mnemonic, value) in [
        ("WELL", "Demo: 1 & <two>"),
        ("COMP", "ACME Oil"),
        ("FLD", "Vystrinskoye"),
        ("SRVC", "Gyro Co"),
        ("UWI", "100/01-02-003-04W5/0"),
        ("DATE", "2026-12-13"),
    ] {
        assert_eq!(well[mnemonic]["value"], value, "{mnemonic}: {well}");
    }
    let md = &csv["md_m"];
    assert_printed(
        well["STRT"]["value"].as_str().unwrap().parse().unwrap(),
        md[0],
        4,
        "STRT",
    );
    assert_printed(
        well["STOP"]["value"].as_str().unwrap().parse().unwrap(),
        *md.last().unwrap(),
        4,
        "STOP",
    );
    // The demo's stations are every 60 m.
    assert_eq!(
        well["STEP"]["value"].as_str().unwrap().parse::<f64>().unwrap(),
        md[1] - md[0]
    );
    for k in ["STRT", "STOP", "STEP"] {
        assert_eq!(well[k]["unit"], "M");
    }
    assert_eq!(well["NULL"]["value"].as_str().unwrap().parse::<f64>().unwrap(), -999.25);

    let params = &doc["params"];
    assert_eq!(params["LATI"]["value"].as_str().unwrap().parse::<f64>().unwrap(), 61.2);
    assert_eq!(params["LATI"]["unit"], "DEG");
    assert_eq!(params["METH"]["value"], "minimum curvature");
    assert_eq!(params["VSAZ"]["value"].as_str().unwrap().parse::<f64>().unwrap(), 65.0);
    assert!(params["EMOD"]["value"].as_str().is_some_and(|m| !m.is_empty()));
    for k in ["TIMD", "TINS", "TIEW", "TITVD"] {
        assert_eq!(params[k]["value"].as_str().unwrap().parse::<f64>().unwrap(), 0.0, "{k}");
    }

    let curves = doc["curves"].as_array().unwrap();
    let mut expected = las_columns("m");
    expected.extend([
        ("SDTVD", "sigma_tvd_m".into(), 4),
        ("SDLAT", "sigma_lateral_m".into(), 4),
        ("SDHS", "sigma_highside_m".into(), 4),
        ("ELMAJ", "ellipse_major_m".into(), 4),
        ("ELMIN", "ellipse_minor_m".into(), 4),
        ("ELAZ", "ellipse_azimuth_deg".into(), 6),
    ]);
    let names: Vec<&str> = curves.iter().map(|c| c["mnemonic"].as_str().unwrap()).collect();
    let want: Vec<&str> = expected.iter().map(|e| e.0).collect();
    assert_eq!(names, want);
    for (curve, (mnemonic, column, decimals)) in curves.iter().zip(&expected) {
        let unit = curve["unit"].as_str().unwrap();
        let want_unit = match *mnemonic {
            "INC" | "AZI" | "ELAZ" => "DEG",
            "DLS" => "DEG/30M",
            _ => "M",
        };
        assert_eq!(unit, want_unit, "{mnemonic}");
        let data = curve["data"].as_array().unwrap();
        let want = &csv[column];
        assert_eq!(data.len(), want.len(), "{mnemonic}");
        for (i, (got, want)) in data.iter().zip(want).enumerate() {
            match got.as_f64() {
                Some(g) => assert_printed(g, *want, *decimals, &format!("{mnemonic} row {i}")),
                None => assert!(want.is_nan(), "{mnemonic} row {i}: null against {want}"),
            }
        }
    }
}

#[test]
fn las_in_feet_with_an_irregular_step_and_a_tie_in() {
    if !python_with_lasio() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // ISCWSA well #2 (feet), thinned to an irregular depth step.
    let text = std::fs::read_to_string(root().join("tests/data/iscwsa/iscwsa2.stations.csv")).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.remove(3);
    let stations = dir.path().join("w2.stations.csv");
    std::fs::write(&stations, lines.join("\n") + "\n").unwrap();
    let st = stations.to_str().unwrap();
    let las = dir.path().join("w2.las");
    let tie = "--tie-in=0,1.5,-2.5,0";
    trajectory(&[st, tie, "--format", "las", "-o", las.to_str().unwrap()]);
    let csv = csv_columns(&trajectory(&[st, tie, "--format", "csv"]));
    let doc = lasio_read(&las);
    let well = &doc["well"];
    assert_eq!(well["STEP"]["value"].as_str().unwrap().parse::<f64>().unwrap(), 0.0);
    assert_eq!(well["STRT"]["unit"], "F");
    // Unknown items are there, empty (LAS 2.0 requires them).
    for k in ["COMP", "WELL", "FLD", "LOC", "SRVC", "DATE", "UWI"] {
        assert_eq!(well[k]["value"], "", "{k}");
    }
    assert!(doc["params"].get("LATI").is_none(), "no latitude is known");
    assert_eq!(
        doc["params"]["TINS"]["value"].as_str().unwrap().parse::<f64>().unwrap(),
        1.5
    );
    assert_eq!(doc["params"]["TIEW"]["unit"], "F");
    let curves = doc["curves"].as_array().unwrap();
    assert_eq!(curves.len(), 8, "no budget, no sigma curves");
    for (curve, (mnemonic, column, decimals)) in curves.iter().zip(las_columns("ft")) {
        assert_eq!(curve["mnemonic"], mnemonic);
        let want_unit = match mnemonic {
            "INC" | "AZI" => "DEG",
            "DLS" => "DEG/100F",
            _ => "F",
        };
        assert_eq!(curve["unit"], want_unit);
        // The CSV lists the tie-in first; the LAS stations are the surveyed ones.
        let data = curve["data"].as_array().unwrap();
        assert_eq!(data.len() + 1, csv[&column].len());
        for (got, want) in data.iter().zip(&csv[&column][1..]) {
            assert_printed(got.as_f64().unwrap(), *want, decimals, mnemonic);
        }
    }
    assert!(doc["other"].as_str().unwrap().contains("w2.stations.csv"));
}

/// An element of a parsed XML document.
#[derive(Debug)]
struct Element {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Element>,
    text: String,
}

impl Element {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs.iter().find(|a| a.0 == name).map(|a| a.1.as_str())
    }
    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
    fn number(&self, name: &str) -> Option<f64> {
        self.child(name).map(|c| c.text.trim().parse().unwrap())
    }
}

/// `&amp;` and the other predefined and numeric references of XML text.
fn unescape(s: &str) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = s;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        let end = rest[i..].find(';').ok_or(format!("unterminated reference in {s:?}"))? + i;
        let entity = &rest[i + 1..end];
        out.push(match entity {
            "amp" => '&',
            "lt" => '<',
            "gt" => '>',
            "quot" => '"',
            "apos" => '\'',
            e if e.starts_with("#x") => char::from_u32(u32::from_str_radix(&e[2..], 16).map_err(|x| x.to_string())?)
                .ok_or("bad character reference")?,
            e if e.starts_with('#') => {
                char::from_u32(e[1..].parse().map_err(|_| "bad reference")?).ok_or("bad character reference")?
            }
            e => return Err(format!("unknown entity &{e};")),
        });
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    if out.contains('<') && !s.contains("&lt;") {
        return Err(format!("a raw < in {s:?}"));
    }
    Ok(out)
}

/// A strict little XML reader: one root element, start and end tags that match, quoted
/// and unique attributes, text without raw `<` or unknown entities; the prolog and comments
/// skipped.
fn parse_xml(doc: &str) -> Result<Element, String> {
    let mut stack: Vec<Element> = Vec::new();
    let mut root = None;
    let mut rest = doc.trim_start();
    if let Some(r) = rest.strip_prefix("<?xml") {
        rest = &r[r.find("?>").ok_or("unterminated prolog")? + 2..];
    }
    while !rest.is_empty() {
        let lt = rest.find('<').unwrap_or(rest.len());
        let text = &rest[..lt];
        match stack.last_mut() {
            Some(e) => e.text.push_str(&unescape(text)?),
            None if text.trim().is_empty() => {}
            None => return Err(format!("text outside the root: {text:?}")),
        }
        rest = &rest[lt..];
        if rest.is_empty() {
            break;
        }
        if let Some(r) = rest.strip_prefix("<!--") {
            rest = &r[r.find("-->").ok_or("unterminated comment")? + 3..];
            continue;
        }
        let gt = rest.find('>').ok_or("unterminated tag")?;
        let tag = &rest[1..gt];
        rest = &rest[gt + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            let e = stack.pop().ok_or(format!("</{name}> without a start"))?;
            if e.name != name.trim() {
                return Err(format!("<{}> closed by </{name}>", e.name));
            }
            match stack.last_mut() {
                Some(parent) => parent.children.push(e),
                None if root.is_none() => root = Some(e),
                None => return Err("two roots".into()),
            }
            continue;
        }
        let (tag, empty) = match tag.strip_suffix('/') {
            Some(t) => (t, true),
            None => (tag, false),
        };
        let name_end = tag.find(char::is_whitespace).unwrap_or(tag.len());
        let name = &tag[..name_end];
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
            return Err(format!("bad element name {name:?}"));
        }
        let mut attrs: Vec<(String, String)> = Vec::new();
        let mut a = tag[name_end..].trim_start();
        while !a.is_empty() {
            let eq = a.find('=').ok_or(format!("attribute without value in <{name}>"))?;
            let key = a[..eq].trim().to_string();
            let after = a[eq + 1..].trim_start();
            let quote = after
                .chars()
                .next()
                .filter(|q| *q == '"' || *q == '\'')
                .ok_or("unquoted attribute")?;
            let close = after[1..].find(quote).ok_or("unterminated attribute")? + 1;
            if attrs.iter().any(|(k, _)| *k == key) {
                return Err(format!("attribute {key} twice"));
            }
            attrs.push((key, unescape(&after[1..close])?));
            a = after[close + 1..].trim_start();
        }
        let e = Element {
            name: name.to_string(),
            attrs,
            children: Vec::new(),
            text: String::new(),
        };
        if empty {
            match stack.last_mut() {
                Some(parent) => parent.children.push(e),
                None => return Err("an empty root".into()),
            }
        } else {
            stack.push(e);
        }
    }
    if let Some(open) = stack.last() {
        return Err(format!("<{}> never closed", open.name));
    }
    root.ok_or_else(|| "no root element".into())
}

/// obj_trajectory's sequence in WITSML 1.4.1.1 (obj_trajectory.xsd, grp_trajectory).
const TRAJECTORY_SEQUENCE: [&str; 23] = [
    "nameWell",
    "nameWellbore",
    "name",
    "objectGrowing",
    "parentTrajectory",
    "dTimTrajStart",
    "dTimTrajEnd",
    "mdMn",
    "mdMx",
    "serviceCompany",
    "magDeclUsed",
    "gridCorUsed",
    "gridConUsed",
    "aziVertSect",
    "dispNsVertSectOrig",
    "dispEwVertSectOrig",
    "definitive",
    "memory",
    "finalTraj",
    "aziRef",
    "trajectoryStation",
    "commonData",
    "customData",
];
const TRAJECTORY_REQUIRED: [&str; 3] = ["nameWell", "nameWellbore", "name"];

/// cs_trajectoryStation's sequence in WITSML 1.4.1.1, as far as the position elements
/// (the rest, rateTurn to extensionNameValue, follow dls).
const STATION_SEQUENCE: [&str; 17] = [
    "target",
    "dTimStn",
    "typeTrajStation",
    "typeSurveyTool",
    "calcAlgorithm",
    "md",
    "tvd",
    "incl",
    "azi",
    "mtf",
    "gtf",
    "dispNs",
    "dispEw",
    "vertSect",
    "dls",
    "rateTurn",
    "rateBuild",
];
const STATION_REQUIRED: [&str; 2] = ["typeTrajStation", "md"];

/// Asserts the children of `e` are known, in the schema's order, and hold the required ones.
fn assert_sequence(e: &Element, sequence: &[&str], required: &[&str], repeatable: &[&str]) {
    let mut previous: Option<usize> = None;
    for c in &e.children {
        let k = sequence
            .iter()
            .position(|s| *s == c.name)
            .unwrap_or_else(|| panic!("<{}> in <{}> is not in its sequence", c.name, e.name));
        let in_order = match previous {
            None => true,
            Some(p) => k > p || (k == p && repeatable.contains(&c.name.as_str())),
        };
        assert!(in_order, "<{}> out of order (or repeated) in <{}>", c.name, e.name);
        previous = Some(k);
    }
    for r in required {
        assert!(e.child(r).is_some(), "<{}> lacks the required <{r}>", e.name);
    }
}

fn witsml(args: &[&str]) -> Element {
    let text = trajectory(&[args, &["--format", "witsml"]].concat());
    assert!(text.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"));
    parse_xml(&text).unwrap_or_else(|e| panic!("not well-formed: {e}\n{text}"))
}

#[test]
fn witsml_has_the_schema_s_required_elements_in_order_and_the_csv_s_values() {
    let stations = root().join("data/demo-point.stations.csv");
    let st = stations.to_str().unwrap();
    let name = "Well \"A\" & <B>: 'one'";
    let doc = witsml(&[
        st,
        "--vs-azimuth",
        "65",
        "--well",
        name,
        "--service-company",
        "Gyro & Co",
    ]);
    let csv = csv_columns(&trajectory(&[st, "--vs-azimuth", "65", "--format", "csv"]));

    assert_eq!(doc.name, "trajectorys");
    assert_eq!(doc.attr("xmlns"), Some("http://www.witsml.org/schemas/1series"));
    assert_eq!(doc.attr("version"), Some("1.4.1.1"));
    assert_eq!(doc.children.len(), 1);
    let t = &doc.children[0];
    assert_eq!(t.name, "trajectory");
    for a in ["uidWell", "uidWellbore", "uid"] {
        let v = t.attr(a).unwrap_or_else(|| panic!("no {a}"));
        assert!(!v.is_empty() && v.len() <= 64, "{a} = {v:?}");
    }
    assert_sequence(t, &TRAJECTORY_SEQUENCE, &TRAJECTORY_REQUIRED, &["trajectoryStation"]);
    // The escaped name reads back as given.
    assert_eq!(t.child("nameWell").unwrap().text, name);
    assert_eq!(t.child("nameWellbore").unwrap().text, name);
    assert_eq!(t.child("serviceCompany").unwrap().text, "Gyro & Co");
    assert_eq!(t.child("aziRef").unwrap().text, "true north");
    for (tag, want) in [("mdMn", 0.0), ("mdMx", 1500.0)] {
        let e = t.child(tag).unwrap();
        assert_eq!(e.attr("uom"), Some("m"));
        assert_eq!(e.text.parse::<f64>().unwrap(), want);
    }
    assert_eq!(t.child("aziVertSect").unwrap().attr("uom"), Some("dega"));
    assert_eq!(t.number("aziVertSect"), Some(65.0));

    let stations: Vec<&Element> = t.children.iter().filter(|c| c.name == "trajectoryStation").collect();
    // The first station is at MD 0: it is the tie-on, no separate tie-in point.
    assert_eq!(stations.len(), csv["md_m"].len());
    let mut uids = std::collections::HashSet::new();
    for (i, s) in stations.iter().enumerate() {
        assert!(uids.insert(s.attr("uid").unwrap().to_string()), "uids are unique");
        assert_sequence(s, &STATION_SEQUENCE, &STATION_REQUIRED, &[]);
        assert_eq!(s.child("typeTrajStation").unwrap().text, "gyro north seeking");
        assert_eq!(s.child("calcAlgorithm").unwrap().text, "minimum curvature");
        for (tag, uom, column, decimals) in [
            ("md", "m", "md_m", 4),
            ("tvd", "m", "tvd_m", 4),
            ("incl", "dega", "inclination_deg", 6),
            ("azi", "dega", "azimuth_deg", 6),
            ("dispNs", "m", "north_m", 4),
            ("dispEw", "m", "east_m", 4),
            ("vertSect", "m", "vsec_m", 4),
            ("dls", "dega/30m", "dls_deg_30m", 4),
        ] {
            let e = s.child(tag).unwrap_or_else(|| panic!("station {i}: no <{tag}>"));
            assert_eq!(e.attr("uom"), Some(uom), "{tag}");
            assert_printed(e.text.parse().unwrap(), csv[column][i], decimals, &format!("{tag} {i}"));
        }
    }
}

#[test]
fn witsml_in_feet_starts_at_its_tie_in_point() {
    let w2 = root().join("tests/data/iscwsa/iscwsa2.stations.csv");
    let text = std::fs::read_to_string(&w2).unwrap();
    // The well below its first 1000 ft, tied in at 950 ft.
    let dir = tempfile::tempdir().unwrap();
    let cut = dir.path().join("deep.stations.csv");
    let mut lines: Vec<&str> = text.lines().collect();
    lines.drain(1..12);
    std::fs::write(&cut, lines.join("\n") + "\n").unwrap();
    let st = cut.to_str().unwrap();
    let tie = "--tie-in=950,10,-20,949.5";
    let doc = witsml(&[st, tie, "--method", "radius-of-curvature"]);
    let csv = csv_columns(&trajectory(&[
        st,
        tie,
        "--method",
        "radius-of-curvature",
        "--format",
        "csv",
    ]));
    let t = &doc.children[0];
    assert_eq!(t.child("mdMn").unwrap().attr("uom"), Some("ft"));
    assert_eq!(t.number("mdMn"), Some(950.0));
    let stations: Vec<&Element> = t.children.iter().filter(|c| c.name == "trajectoryStation").collect();
    // The CSV lists the tie-in first too: one row each.
    assert_eq!(stations.len(), csv["md_ft"].len());
    assert_eq!(csv["md_ft"][0], 950.0);
    let tie_in = stations[0];
    assert_eq!(tie_in.child("typeTrajStation").unwrap().text, "tie in point");
    assert_sequence(tie_in, &STATION_SEQUENCE, &STATION_REQUIRED, &[]);
    assert_eq!(tie_in.number("md"), Some(950.0));
    assert_eq!(tie_in.number("dispNs"), Some(10.0));
    assert_eq!(tie_in.number("dispEw"), Some(-20.0));
    assert_eq!(tie_in.number("tvd"), Some(949.5));
    // Joined to the first station along its direction: the same angles.
    assert_printed(
        tie_in.number("incl").unwrap(),
        csv["inclination_deg"][1],
        6,
        "tie-in inclination",
    );
    assert_eq!(csv["inclination_deg"][0], csv["inclination_deg"][1]);
    let first = stations[1];
    assert_eq!(first.child("calcAlgorithm").unwrap().text, "radius of curvature");
    assert_eq!(first.child("dls").unwrap().attr("uom"), Some("dega/100ft"));
    assert_printed(first.number("tvd").unwrap(), csv["tvd_ft"][1], 4, "tvd");
    // The well's name is required: without one, the stations file's.
    assert_eq!(t.child("nameWell").unwrap().text, "deep.stations");
}

#[test]
fn an_xml_parser_of_python_reads_the_witsml_document() {
    if !python_has("xml.etree.ElementTree", "the independent XML parse") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let xml = dir.path().join("t.xml");
    let stations = root().join("data/demo-point.stations.csv");
    trajectory(&[
        stations.to_str().unwrap(),
        "--format",
        "witsml",
        "--well",
        "<&\"'>",
        "-o",
        xml.to_str().unwrap(),
    ]);
    let script = "import sys, xml.etree.ElementTree as E\n\
                  ns = '{http://www.witsml.org/schemas/1series}'\n\
                  t = E.parse(sys.argv[1]).getroot().find(ns + 'trajectory')\n\
                  print(t.find(ns + 'nameWell').text, len(t.findall(ns + 'trajectoryStation')))";
    let out = Command::new("python3")
        .args(["-c", script, xml.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "<&\"'> 26");
}

#[test]
fn the_small_xml_reader_refuses_what_is_not_well_formed() {
    assert!(parse_xml("<a><b></a></b>").is_err());
    assert!(parse_xml("<a x=1/>").is_err());
    assert!(parse_xml("<a>&nbsp;</a>").is_err());
    assert!(parse_xml("<a></a><b></b>").is_err());
    assert!(parse_xml("<a><b>").is_err());
    let ok = parse_xml("<?xml version=\"1.0\"?><a k='&lt;'><b/>x &amp; y</a>").unwrap();
    assert_eq!(ok.attr("k"), Some("<"));
    assert_eq!(ok.text, "x & y");
    assert_eq!(ok.children.len(), 1);
}

#[test]
fn other_commands_refuse_the_export_formats_as_a_usage_error() {
    let demo = root().join("data/demo-point.csv");
    let demo = demo.to_str().unwrap();
    for (args, format) in [
        (vec!["compass", demo], "las"),
        (vec!["survey", demo], "witsml"),
        (vec!["budget", "--sweep"], "las"),
    ] {
        let out = bin().args(&args).args(["--format", format]).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?} --format {format}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&format!("invalid value '{format}'")), "{err}");
    }
}
