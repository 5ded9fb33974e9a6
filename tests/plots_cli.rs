//! `trajectory --plot` and `budget --plot` (issue #7 point 4): the files exist, an SVG is
//! well-formed and carries its axis labels and legend, a PNG has the PNG signature and the
//! plot's size; a plot the options cannot have is refused before any output is written.

mod common;

use common::{bin, root};
use std::path::Path;

/// Runs the binary, asserts success.
fn ok(args: &[&str]) {
    let out = bin().args(args).arg("-q").output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// An SVG document's text, checked to be one `<svg>` element whose tags balance.
fn svg(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(
        text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
        "{}",
        path.display()
    );
    // Every element opened is closed (a self-closing tag closes itself).
    let mut depth: i64 = 0;
    for tag in text.split('<').skip(1) {
        let body = &tag[..tag.find('>').expect("an unterminated tag")];
        if body.starts_with('/') {
            depth -= 1;
        } else if !body.ends_with('/') && !body.starts_with('?') && !body.starts_with('!') {
            depth += 1;
        }
        assert!(depth >= 0, "an end tag without a start");
    }
    assert_eq!(depth, 0, "unbalanced tags in {}", path.display());
    text
}

/// The width and height in a PNG's IHDR chunk, after checking the signature.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

fn demo_stations() -> String {
    root().join("data/demo-point.stations.csv").display().to_string()
}

#[test]
fn trajectory_plots_plan_and_section_in_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let st = demo_stations();
    let plain = dir.path().join("plain.svg");
    let csv = dir.path().join("t.csv");
    ok(&[
        "trajectory",
        &st,
        "--vs-azimuth",
        "65",
        "--plot",
        plain.to_str().unwrap(),
        "--format",
        "csv",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(csv.exists(), "the output is written beside the plot");
    let text = svg(&plain);
    for label in [
        "plan view",
        "vertical section",
        "east (m)",
        "north (m)",
        "TVD (m)",
        "on 65.0 deg",
    ] {
        assert!(text.contains(label), "no {label:?}");
    }
    assert!(!text.contains("error ellipse"), "no ellipses without --budget");
    assert!(text.contains("<polyline"), "the path is drawn");

    // With the budget, as SVG and as PNG.
    for name in ["budget.svg", "budget.png"] {
        let plot = dir.path().join(name);
        ok(&["trajectory", &st, "--budget", "probe", "--plot", plot.to_str().unwrap()]);
        if name.ends_with(".png") {
            assert_eq!(png_size(&plot), (1400, 720));
        } else {
            let text = svg(&plot);
            assert!(text.contains("error ellipse (1 sigma"), "the ellipses' legend");
            assert!(text.contains("TVD +/- 1 sigma"));
        }
    }
}

#[test]
fn trajectory_plot_in_feet_labels_feet() {
    let dir = tempfile::tempdir().unwrap();
    let w2 = root().join("tests/data/iscwsa/iscwsa2.stations.csv");
    let plot = dir.path().join("w2.svg");
    ok(&["trajectory", w2.to_str().unwrap(), "--plot", plot.to_str().unwrap()]);
    let text = svg(&plot);
    assert!(text.contains("east (ft)") && text.contains("TVD (ft)"));
}

#[test]
fn budget_plots_sigma_against_depth() {
    let dir = tempfile::tempdir().unwrap();
    let st = demo_stations();
    let cov = dir.path().join("cov.svg");
    ok(&[
        "budget",
        "--stations",
        &st,
        "--model",
        "probe",
        "--plot",
        cov.to_str().unwrap(),
    ]);
    let text = svg(&cov);
    for label in [
        "measured depth (m)",
        "uncertainty (m)",
        "ellipse semi-major (1 sigma)",
        "ellipse semi-minor (1 sigma)",
        "sigma TVD (1 sigma)",
    ] {
        assert!(text.contains(label), "no {label:?}");
    }
    let at95 = dir.path().join("cov95.png");
    ok(&[
        "budget",
        "--stations",
        &st,
        "--model",
        "probe",
        "--confidence",
        "0.95",
        "--plot",
        at95.to_str().unwrap(),
    ]);
    assert_eq!(png_size(&at95), (1000, 600));

    let per_station = dir.path().join("stations.svg");
    ok(&["budget", "--stations", &st, "--plot", per_station.to_str().unwrap()]);
    let text = svg(&per_station);
    for label in [
        "sigma azimuth",
        "sigma inclination",
        "sigma (deg)",
        "measured depth (m)",
    ] {
        assert!(text.contains(label), "no {label:?}");
    }
    // Only the plot and the temporary JSON's absence: nothing else left in the directory.
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["cov.svg", "cov95.png", "stations.svg"]);
}

#[test]
fn a_plot_that_cannot_be_drawn_is_refused_before_any_output() {
    let dir = tempfile::tempdir().unwrap();
    let st = demo_stations();
    let out = dir.path().join("t.csv");
    let refused = |args: &[&str], message: &str| {
        let o = bin().args(args).output().unwrap();
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(message), "{args:?}: {err}");
    };
    let pdf = dir.path().join("t.pdf");
    refused(
        &[
            "trajectory",
            &st,
            "--plot",
            pdf.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        ".svg or .png",
    );
    refused(
        &["budget", "--stations", &st, "--plot", pdf.to_str().unwrap()],
        ".svg or .png",
    );
    let svg_path = dir.path().join("s.svg");
    refused(
        &["budget", "--sweep", "--plot", svg_path.to_str().unwrap()],
        "not available with --sweep",
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "nothing written");
}

// ---------------------------------------------------------------------------------------
// What the plots show (issue #17): read from the SVG's own elements.

/// A `<text>` element: its attributes and its content.
struct SvgText {
    attrs: String,
    text: String,
}

impl SvgText {
    fn num(&self, name: &str) -> f64 {
        attr(&self.attrs, name).unwrap_or_else(|| panic!("no {name} in <text {}>", self.attrs))
    }
}

/// The number of attribute `name` in a tag's attributes.
fn attr(attrs: &str, name: &str) -> Option<f64> {
    let key = format!(" {name}=\"");
    let at = attrs.find(&key)? + key.len();
    attrs[at..].split('"').next()?.parse().ok()
}

fn texts(svg: &str) -> Vec<SvgText> {
    svg.split("<text")
        .skip(1)
        .map(|t| {
            let (attrs, rest) = t.split_once('>').unwrap();
            let text = rest.split("</text>").next().unwrap().trim().to_string();
            SvgText {
                attrs: format!(" {attrs}"),
                text,
            }
        })
        .collect()
}

/// The bounding boxes `(x0, y0, x1, y1)` of the SVG's drawn shapes (not text).
fn shapes(svg: &str) -> Vec<(f64, f64, f64, f64)> {
    let mut boxes = Vec::new();
    for tag in svg.split('<').skip(1) {
        let body = &tag[..tag.find('>').unwrap()];
        let (name, attrs) = body.split_once(' ').unwrap_or((body, ""));
        let attrs = format!(" {attrs}");
        let a = |n: &str| attr(&attrs, n).unwrap_or(0.0);
        let points = |attrs: &str| -> Vec<(f64, f64)> {
            let at = attrs.find(" points=\"").map(|i| i + 9).unwrap_or(attrs.len());
            attrs[at..]
                .split('"')
                .next()
                .unwrap_or("")
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect()
        };
        let b = match name {
            "line" => Some((a("x1"), a("y1"), a("x2"), a("y2"))),
            "rect" => Some((a("x"), a("y"), a("x") + a("width"), a("y") + a("height"))),
            "circle" => Some((a("cx") - a("r"), a("cy") - a("r"), a("cx") + a("r"), a("cy") + a("r"))),
            "polyline" | "polygon" => {
                let p = points(&attrs);
                (!p.is_empty()).then(|| {
                    p.iter().fold(
                        (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
                        |b, q| (b.0.min(q.0), b.1.min(q.1), b.2.max(q.0), b.3.max(q.1)),
                    )
                })
            }
            _ => None,
        };
        if let Some((x0, y0, x1, y1)) = b {
            boxes.push((x0.min(x1), y0.min(y1), x0.max(x1), y0.max(y1)));
        }
    }
    boxes
}

/// Asserts that the legend entry `label` (a text starting so) has a swatch: a shape
/// drawn in the 30 px left of its text, on its line.
fn assert_swatch(svg: &str, label: &str) {
    let t = texts(svg);
    let entry = t
        .iter()
        .find(|t| t.text == label)
        .or_else(|| {
            t.iter()
                .find(|t| t.text.starts_with(label) && !t.text.starts_with(&format!("{label}:")))
        })
        .or_else(|| t.iter().find(|t| t.text.starts_with(label)))
        .unwrap_or_else(|| panic!("no legend entry {label:?}"));
    let (x, y) = (entry.num("x"), entry.num("y"));
    // plotters writes a legend's text at its top (dy 0.76em): its middle is ~6 px lower.
    let mid = y + 6.0;
    let near = shapes(svg)
        .into_iter()
        .filter(|b| b.2 - b.0 < 40.0 && b.3 - b.1 < 20.0)
        .any(|b| b.2 <= x && b.2 >= x - 30.0 && b.1 <= mid + 8.0 && b.3 >= mid - 8.0);
    assert!(near, "no swatch beside the legend entry {label:?} at ({x}, {y})");
}

/// A tick label in exponent form (`1.000e1`, `2.5e-3`).
fn exponent_form(s: &str) -> bool {
    let b = s.as_bytes();
    (0..b.len()).any(|i| {
        if b[i] != b'e' || i < 3 {
            return false;
        }
        let mut j = i - 1;
        let mut decimals = 0;
        while j > 0 && b[j].is_ascii_digit() {
            j -= 1;
            decimals += 1;
        }
        let mantissa = decimals > 0 && b[j] == b'.' && j > 0 && b[j - 1].is_ascii_digit();
        let k = if b.get(i + 1) == Some(&b'-') { i + 2 } else { i + 1 };
        mantissa && b.get(k).is_some_and(u8::is_ascii_digit)
    })
}

/// What every plot's SVG must satisfy: text at least 11 px, no exponent-form or `-0` tick.
fn assert_readable(svg: &str, what: &str) {
    let t = texts(svg);
    assert!(!t.is_empty(), "{what}: no text");
    for e in &t {
        let size = e.num("font-size");
        assert!(size >= 11.0, "{what}: {:?} is {size} px", e.text);
        assert!(!exponent_form(&e.text), "{what}: exponent form {:?}", e.text);
        let negative_zero = e
            .text
            .strip_prefix('-')
            .is_some_and(|r| r.bytes().all(|b| b == b'0' || b == b'.'));
        assert!(!negative_zero, "{what}: a -0 tick {:?}", e.text);
    }
}

#[test]
fn the_checks_of_the_svg_can_fail() {
    assert!(exponent_form("1.000e1") && exponent_form("2.5e-3") && !exponent_form("deg/h") && !exponent_form("1e5"));
    let bad = r#"<svg><text x="1" y="2" font-size="10">1</text></svg>"#;
    assert!(std::panic::catch_unwind(|| assert_readable(bad, "bad")).is_err());
    let zero = r#"<svg><text x="1" y="2" font-size="12">-0.0</text></svg>"#;
    assert!(std::panic::catch_unwind(|| assert_readable(zero, "zero")).is_err());
    let lone =
        r#"<svg><text x="100" y="50" font-size="12">deviation</text><rect x="0" y="0" width="5" height="5"/></svg>"#;
    assert!(std::panic::catch_unwind(|| assert_swatch(lone, "deviation")).is_err());
    let with = r#"<svg><text x="100" y="50" font-size="12">deviation</text><polyline points="70,56 90,56"/></svg>"#;
    assert_swatch(with, "deviation");
}

/// A unit suffix as a reader of the plot expects it spelt.
fn spelt(unit: &str) -> &str {
    match unit {
        "dph" => "deg/h",
        "dprh" => "deg/sqrt(h)",
        "dph_rh" => "deg/h/sqrt(h)",
        "dph_per_h" => "deg/h/h",
        "deg" => "deg",
        other => panic!("a unit the test does not know: {other}"),
    }
}

#[test]
fn allan_plot_has_decade_ticks_spelt_units_swatches_and_the_reported_terms() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("adev.svg");
    let args = [
        "allan",
        "data/static.csv",
        "--latitude",
        "61.2",
        "--station-budget-s",
        "240",
    ];
    let out = bin()
        .current_dir(root())
        .args(args)
        .args(["--format", "json", "--plot"])
        .arg(&plot)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let text = svg(&plot);
    assert_readable(&text, "allan");
    let t = texts(&text);
    // The title names the quantity and the file as given, not a path the user did not type.
    assert!(t
        .iter()
        .any(|e| e.text.contains("Allan deviation") && e.text.contains("data/static.csv")));
    assert!(!text.contains(&root().display().to_string()), "an absolute path");
    assert!(t.iter().any(|e| e.text.ends_with("(deg/h)")), "the axis unit");
    // The column keeps its name (gyro_dph); no unit is written as a key suffix.
    assert!(
        !t.iter().any(|e| e.text.contains("(dph") || e.text.contains(" dph")),
        "an unspelt unit"
    );
    // Decades as plain numbers: 1 and 0.1 on the deviation axis, 1 to 1000 on tau.
    for decade in ["0.1", "1", "10", "100", "1000"] {
        assert!(t.iter().any(|e| e.text == decade), "no tick {decade}");
    }
    for label in ["68.3 % confidence interval", "deviation", "fitted model"] {
        assert_swatch(&text, label);
    }
    // Every fitted term allan reports, with its value and its unit spelt; an absent one absent.
    let fit = doc["noise_terms"]["fit"].as_array().unwrap();
    let mut drawn = 0;
    for r in fit {
        let name = r["term"].as_str().unwrap();
        let entry = t.iter().find(|e| e.text.starts_with(&format!("{name}:")));
        match r["value"].as_f64() {
            None => assert!(entry.is_none(), "{name} has no value but is drawn"),
            Some(v) => {
                let e = entry.unwrap_or_else(|| panic!("{name} is not labelled"));
                let unit = spelt(r["unit"].as_str().unwrap());
                assert!(e.text.contains(unit), "{:?} lacks {unit}", e.text);
                let resolved = r["resolved"].as_bool().unwrap();
                assert_eq!(
                    e.text.contains("<=") || e.text.contains("&lt;="),
                    !resolved,
                    "{:?}",
                    e.text
                );
                // The value as allan reports it, to the 4 significant digits shown.
                let shown: f64 = e
                    .text
                    .split_whitespace()
                    .find_map(|w| w.parse().ok())
                    .unwrap_or_else(|| panic!("no value in {:?}", e.text));
                // The JSON's value is in the unit it names, as the table's.
                assert!((shown - v).abs() <= 5e-4 * v.abs(), "{name}: {shown} against {v}");
                assert_swatch(&text, &format!("{name}:"));
                drawn += 1;
            }
        }
    }
    assert!(drawn >= 2, "the demo record resolves some terms");
}

/// The MDs of a stations file, in its order (after its metadata block and header).
fn mds(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap();
    assert!(header.starts_with("md_"), "{header}");
    lines.map(|l| l.split(',').next().unwrap().to_string()).collect()
}

/// The value of metadata `key` of a file (`# key = value`).
fn metadata(path: &Path, key: &str) -> Option<String> {
    std::fs::read_to_string(path).unwrap().lines().find_map(|l| {
        let (k, v) = l.strip_prefix('#')?.split_once('=')?;
        (k.trim() == key).then(|| v.trim().to_string())
    })
}

/// Pixels per unit on the two axes of the panel whose tick labels lie in `x_px` across:
/// from the y tick labels (anchored at their end) and the x tick labels (centred, below).
fn scales(svg: &str, x_px: std::ops::Range<f64>) -> (f64, f64) {
    let t = texts(svg);
    let numeric = |e: &&SvgText| e.text.parse::<f64>().is_ok();
    let ys: Vec<(f64, f64)> = t
        .iter()
        .filter(numeric)
        .filter(|e| e.attrs.contains("text-anchor=\"end\"") && x_px.contains(&e.num("x")))
        .map(|e| (e.text.parse().unwrap(), e.num("y")))
        .collect();
    let xs: Vec<(f64, f64)> = t
        .iter()
        .filter(numeric)
        .filter(|e| e.attrs.contains("text-anchor=\"middle\"") && x_px.contains(&e.num("x")) && e.num("y") > 600.0)
        .map(|e| (e.text.parse().unwrap(), e.num("x")))
        .collect();
    let per = |v: &[(f64, f64)]| {
        assert!(v.len() >= 3, "too few ticks: {v:?}");
        let (a, b) = (v[0], v[v.len() - 1]);
        ((b.1 - a.1) / (b.0 - a.0)).abs()
    };
    (per(&xs), per(&ys))
}

#[test]
fn trajectory_plot_names_the_well_labels_md_and_draws_north_at_equal_scale() {
    let dir = tempfile::tempdir().unwrap();
    let file = "data/demo-point.stations.csv";
    let plot = dir.path().join("traj.svg");
    let out = bin()
        .current_dir(root())
        .args(["trajectory", file, "-q", "--plot"])
        .arg(&plot)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = svg(&plot);
    assert_readable(&text, "trajectory");
    let t = texts(&text);
    let well = metadata(&root().join(file), "well").expect("the demo names its well");
    assert!(t.iter().any(|e| e.text == well), "the well's name as the title");
    assert!(t.iter().any(|e| e.text.contains(file)), "the file as given");
    assert!(!text.contains(&root().display().to_string()), "an absolute path");
    assert!(t.iter().any(|e| e.text == "N (true)"), "the north arrow");
    // MD labels: the first and TD always, more between, none within 40 px of another.
    let mds = mds(&root().join(file));
    let md_value = |s: &str| s.parse::<f64>().unwrap();
    let labels: Vec<&SvgText> = t.iter().filter(|e| e.attrs.contains("fill=\"#282828\"")).collect();
    for end in [&mds[0], &mds[mds.len() - 1]] {
        let v = md_value(end);
        assert!(
            labels.iter().any(|e| e.text.parse::<f64>().ok() == Some(v)),
            "no MD label {end}"
        );
    }
    assert!(labels.len() >= 6, "{} MD labels", labels.len());
    for (i, a) in labels.iter().enumerate() {
        assert!(
            mds.iter().any(|m| a.text.parse::<f64>().ok() == Some(md_value(m))),
            "{:?} is no MD",
            a.text
        );
        for b in &labels[i + 1..] {
            let d = (a.num("x") - b.num("x")).hypot(a.num("y") - b.num("y"));
            // The labels' anchors sit beside their stations, whose spacing is 40 px or more
            // within a panel (the two panels are 700 px apart).
            if (a.num("x") < 700.0) == (b.num("x") < 700.0) {
                assert!(d >= 30.0, "{:?} and {:?} {d} px apart", a.text, b.text);
            }
        }
    }
    // Both panels at one scale across and up.
    for (panel, x_px) in [("plan", 0.0..700.0), ("section", 700.0..1400.0)] {
        let (sx, sy) = scales(&text, x_px);
        assert!((sx / sy - 1.0).abs() < 0.01, "{panel}: {sx} px/m across, {sy} up");
    }
    assert!(text.contains("equal scale"));

    // Grid north is named as such.
    let grid = dir.path().join("grid.svg");
    let out = bin()
        .current_dir(root())
        .args([
            "trajectory",
            file,
            "-q",
            "--north",
            "grid",
            "--grid-convergence-deg",
            "1.5",
            "--plot",
        ])
        .arg(&grid)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(texts(&svg(&grid)).iter().any(|e| e.text == "N (grid)"));
}

#[test]
fn trajectory_budget_plot_draws_ellipses_and_bars_over_the_path_and_the_td_marker() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("traj.svg");
    ok(&[
        "trajectory",
        &demo_stations(),
        "--budget",
        "probe",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    let text = svg(&plot);
    assert_readable(&text, "trajectory --budget");
    for label in [
        "well path",
        "TD (last station)",
        "error ellipse (1 sigma",
        "TVD +/- 1 sigma",
        "station, labelled",
    ] {
        assert_swatch(&text, label);
    }
    // Drawing order: the path's polyline, the TD ring, then the ellipses (red, solid).
    let path = text.find("stroke=\"#005AB4\"").expect("the path");
    let ellipse = text.find("stroke=\"#C81E1E\"").expect("an ellipse");
    let td = text.find("stroke=\"#000000\" stroke-width=\"2\"").expect("the TD ring");
    assert!(path < td && td < ellipse, "path {path}, TD {td}, ellipse {ellipse}");
    assert!(
        !text[ellipse..].split('>').next().unwrap().contains("dasharray"),
        "ellipses solid"
    );
    assert!(text.contains("drawn x"), "the magnification stated");
}

#[test]
fn compare_and_budget_plots_have_plain_ticks_and_name_the_well() {
    let dir = tempfile::tempdir().unwrap();
    let diff = dir.path().join("diff.svg");
    let out = bin()
        .current_dir(root())
        .args([
            "compare",
            "data/demo-point.csv",
            "data/demo-point-run2.csv",
            "-q",
            "--plot",
        ])
        .arg(&diff)
        .output()
        .unwrap();
    // The demo's second run fails the tolerance somewhere (exit 1) but is drawn.
    assert!(diff.exists(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = svg(&diff);
    assert_readable(&text, "compare");
    assert!(texts(&text)
        .iter()
        .any(|e| e.text == "0" || e.text.trim_start_matches('0').trim_start_matches('.').is_empty()));
    for label in ["tolerance", "B - A", "fails", "north"] {
        assert_swatch(&text, label);
    }

    let budget = dir.path().join("budget.svg");
    let file = "data/demo-point.stations.csv";
    let out = bin()
        .current_dir(root())
        .args(["budget", "--stations", file, "--model", "probe", "-q", "--plot"])
        .arg(&budget)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = svg(&budget);
    assert_readable(&text, "budget");
    let well = metadata(&root().join(file), "well").unwrap();
    let latitude = metadata(&root().join(file), "latitude_deg").unwrap();
    assert!(
        texts(&text)
            .iter()
            .any(|e| e.text.contains(&well) && e.text.contains(&format!("latitude {latitude} deg"))),
        "the well and the latitude"
    );
    assert_swatch(&text, "ellipse semi-major");

    // In feet, the axes say so.
    let feet = dir.path().join("feet.svg");
    ok(&[
        "budget",
        "--stations",
        &demo_stations(),
        "--model",
        "probe",
        "--length-unit",
        "ft",
        "--plot",
        feet.to_str().unwrap(),
    ]);
    let text = svg(&feet);
    assert!(text.contains("measured depth (ft)") && text.contains("uncertainty (ft)"));
}

/// A PNG's pixels, decoded (RGBA).
fn png_pixels(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let p = resvg::tiny_skia::Pixmap::decode_png(bytes).expect("the PNG decodes");
    (p.width(), p.height(), p.data().to_vec())
}

/// `svg` rasterised here, independently of the program: resvg with the bundled font alone.
fn rasterise(svg: &str) -> (u32, u32, Vec<u8>) {
    let mut db = resvg::usvg::fontdb::Database::new();
    db.load_font_data(std::fs::read(root().join("assets/fonts/DejaVuSans.ttf")).unwrap());
    db.set_sans_serif_family("DejaVu Sans");
    db.set_serif_family("DejaVu Sans");
    db.set_monospace_family("DejaVu Sans");
    let opt = resvg::usvg::Options {
        fontdb: std::sync::Arc::new(db),
        font_family: "DejaVu Sans".into(),
        ..Default::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &opt).unwrap();
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(&tree, resvg::tiny_skia::Transform::identity(), &mut pixmap.as_mut());
    (pixmap.width(), pixmap.height(), pixmap.data().to_vec())
}

#[test]
fn every_png_is_its_svg_rasterised() {
    let dir = tempfile::tempdir().unwrap();
    let st = demo_stations();
    let log = root().join("data/static.csv").display().to_string();
    let a = root().join("data/demo-point.csv").display().to_string();
    let b = root().join("data/demo-point-run2.csv").display().to_string();
    let cases: [(&str, Vec<&str>, (u32, u32)); 4] = [
        (
            "adev",
            vec!["allan", &log, "--latitude", "61.2", "--station-budget-s", "240"],
            (900, 600),
        ),
        ("traj", vec!["trajectory", &st, "--budget", "probe"], (1400, 720)),
        (
            "budget",
            vec!["budget", "--stations", &st, "--model", "probe"],
            (1000, 600),
        ),
        ("diff", vec!["compare", &a, &b], (1000, 1100)),
    ];
    for (name, args, size) in cases {
        let svg_path = dir.path().join(format!("{name}.svg"));
        let png_path = dir.path().join(format!("{name}.png"));
        for p in [&svg_path, &png_path] {
            bin().args(&args).arg("-q").arg("--plot").arg(p).output().unwrap();
            assert!(p.exists(), "{name}: {} not drawn", p.display());
        }
        assert_eq!(png_size(&png_path), size, "{name}");
        let (w, h, png) = png_pixels(&std::fs::read(&png_path).unwrap());
        let (sw, sh, raster) = rasterise(&svg(&svg_path));
        assert_eq!((w, h), (sw, sh), "{name}");
        let differ = png.chunks(4).zip(raster.chunks(4)).filter(|(p, q)| p != q).count();
        assert_eq!(differ, 0, "{name}: {differ} pixels differ from the SVG rasterised");
        // Not a blank picture: text and lines drawn.
        let dark = png.chunks(4).filter(|p| p[0] < 100 && p[1] < 100 && p[2] < 100).count();
        assert!(dark > 1000, "{name}: {dark} dark pixels");
    }
}
