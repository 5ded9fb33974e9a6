//! `gyrosurvey survey LOG... --report FILE.html` through the real binary: every item of
//! issue #7 point 1 is a section of the page, its numbers agree with `survey --format json`
//! (and its ellipses with `budget`), the page and its SVG plots are well-formed, and it
//! names no external resource. The browser's view is `tests/report_browser.rs`.

use std::path::{Path, PathBuf};

mod common;
use common::{bin, json, root};

/// The items of one log's part, as section ids `log<N>-<item>` (src/report/mod.rs).
const ITEMS: [&str; 17] = [
    "identification",
    "probe",
    "mode",
    "latitude",
    "north-reference",
    "depth-reference",
    "running-speed",
    "averaging-time",
    "stations",
    "trajectory",
    "ellipses",
    "qc",
    "repeatability",
    "plot-plan",
    "plot-section",
    "plot-inclination-azimuth",
    "plot-earth-rate",
];
const PLOTS_PER_LOG: usize = 4;

/// Runs `survey` on `logs` with `extra` arguments, writing the report and the JSON into
/// `dir`; returns (html, json).
fn survey(dir: &Path, logs: &[&Path], extra: &[&str]) -> (String, serde_json::Value) {
    let html = dir.join("report.html");
    let out = dir.join("survey.json");
    let mut cmd = bin();
    cmd.arg("survey").args(logs).args(extra).arg("--report").arg(&html);
    cmd.args(["--format", "json", "-q", "-o"]).arg(&out);
    let r = cmd.output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let doc = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    (std::fs::read_to_string(&html).unwrap(), doc)
}

/// Simulates a log (`gyrosurvey simulate ARGS -o DIR/NAME`) and returns its path.
fn simulate(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    let log = dir.join(name);
    bin()
        .arg("simulate")
        .args(args)
        .args(["-q", "-o"])
        .arg(&log)
        .assert()
        .success();
    log
}

fn demo() -> PathBuf {
    root().join("data/demo-point.csv")
}

/// The text of the element with `id` (from its opening tag to the end of its section).
fn section<'a>(html: &'a str, id: &str) -> &'a str {
    let start = html
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no section {id}"));
    let end = html[start..].find("</section>").map_or(html.len(), |e| start + e);
    &html[start..end]
}

/// The number of `<span data-key="KEY">` in `html`, which must be there.
fn value(html: &str, key: &str) -> f64 {
    let tag = format!("data-key=\"{key}\">");
    let at = html.find(&tag).unwrap_or_else(|| panic!("no value {key}")) + tag.len();
    let end = html[at..].find('<').unwrap() + at;
    html[at..end]
        .trim()
        .parse()
        .unwrap_or_else(|_| panic!("{key}: `{}`", &html[at..end]))
}

/// The body rows of the listing table in `html` (one `<tr` each after the header's).
fn body_rows(html: &str) -> Vec<&str> {
    let Some(table) = html.find("<table class=\"listing\">") else {
        return Vec::new();
    };
    let body = html[table..].find("<tbody>").unwrap() + table;
    let end = html[body..].find("</tbody>").unwrap() + body;
    html[body..end].split("<tr").skip(1).collect()
}

/// Every element closed in order (HTML void elements excepted; `/>` closes itself):
/// a tag stack over the whole text. Returns the number of elements opened by name.
fn check_balanced(text: &str) -> std::collections::BTreeMap<String, usize> {
    const VOID: [&str; 6] = ["meta", "br", "hr", "img", "input", "link"];
    let mut stack: Vec<String> = Vec::new();
    let mut counts = std::collections::BTreeMap::new();
    let mut rest = text;
    while let Some(lt) = rest.find('<') {
        rest = &rest[lt + 1..];
        let gt = rest.find('>').expect("a tag that does not end");
        let tag = &rest[..gt];
        rest = &rest[gt + 1..];
        if tag.starts_with('!') {
            continue;
        }
        let name: String = tag
            .trim_start_matches('/')
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
            .collect::<String>()
            .to_ascii_lowercase();
        if let Some(closing) = tag.strip_prefix('/') {
            let want = stack.pop().unwrap_or_else(|| panic!("</{closing}> closes nothing"));
            assert_eq!(want, name, "<{want}> closed by </{name}>");
        } else {
            *counts.entry(name.clone()).or_insert(0) += 1;
            if !tag.ends_with('/') && !VOID.contains(&name.as_str()) {
                stack.push(name);
            }
        }
    }
    assert!(stack.is_empty(), "never closed: {stack:?}");
    counts
}

/// Asserts the page is whole, self-contained and has every item of every log.
fn check_page(html: &str, logs: usize) {
    let counts = check_balanced(html);
    assert_eq!(counts.get("svg").copied(), Some(PLOTS_PER_LOG * logs));
    assert_eq!(html.matches("<svg").count(), PLOTS_PER_LOG * logs);
    for n in 1..=logs {
        for item in ITEMS {
            section(html, &format!("log{n}-{item}"));
        }
    }
    assert!(!html.contains(&format!("id=\"log{}-identification\"", logs + 1)));
    section(html, "summary");
    // Nothing to fetch: no URL, no external source, no script.
    for bad in [
        "http://", "https://", "src=", "url(", "<script", "<img", "<link", "<iframe", "<object", "@import",
    ] {
        assert!(!html.contains(bad), "the report contains `{bad}`");
    }
    // Every link is to a section of the page.
    for href in html.split("href=\"").skip(1) {
        let target = &href[..href.find('"').unwrap()];
        let id = target
            .strip_prefix('#')
            .unwrap_or_else(|| panic!("a link out of the page: {target}"));
        assert!(html.contains(&format!("id=\"{id}\"")), "a link to no section: {target}");
    }
    // Each plot is one well-formed SVG element with drawing in it.
    for svg in html.split("<svg").skip(1) {
        let svg = &svg[..svg.find("</svg>").expect("an unclosed svg")];
        check_balanced(&format!("<svg{svg}</svg>"));
        assert!(svg.contains("viewBox="), "an SVG without a viewBox");
        // Its text at least 11 px where the page is narrowest: printed 180 mm (680 CSS px)
        // wide, A4 or Letter less their margins, when the plot is wider than that.
        let attr = |name: &str| -> f64 {
            let at = svg.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
            svg[at..at + svg[at..].find('"').unwrap()].parse().unwrap()
        };
        let scale = (680.0 / attr("width")).min(1.0);
        for size in svg.split("font-size=\"").skip(1) {
            let px: f64 = size[..size.find('"').unwrap()].parse().unwrap();
            assert!(px * scale >= 11.0, "plot text of {px} px, {:.1} px printed", px * scale);
        }
        assert!(svg.matches("<polyline").count() + svg.matches("<path").count() + svg.matches("<circle").count() > 3);
    }
}

/// Station `s`'s azimuth, the trajectory's rule for vertical stations (the nearest solved
/// azimuth above, the first one above that).
fn filled_azimuths(stations: &[serde_json::Value]) -> Vec<f64> {
    let first = stations.iter().find_map(|s| s["azimuth_deg"].as_f64()).unwrap();
    let mut last = first;
    stations
        .iter()
        .map(|s| {
            if let Some(a) = s["azimuth_deg"].as_f64() {
                last = a;
            }
            last
        })
        .collect()
}

#[test]
fn demo_report_has_every_item_and_agrees_with_the_json() {
    let dir = tempfile::tempdir().unwrap();
    let (html, doc) = survey(dir.path(), &[&demo()], &[]);
    check_page(&html, 1);
    let s = &doc["surveys"][0];
    let st = s["stations"].as_array().unwrap();
    let td = st.last().unwrap();
    // The plan view labels TD and stations along the way by their MD (beyond 500 m, which
    // no tick of the demo's axes reaches), and has a north arrow.
    let texts: Vec<String> = section(&html, "log1-plot-plan")
        .split("<text")
        .skip(1)
        .map(|t| {
            t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()]
                .trim()
                .to_string()
        })
        .collect();
    let md_label = |v: &serde_json::Value| format!("{:.0}", v["md_m"].as_f64().unwrap());
    assert!(texts.contains(&md_label(td)), "no TD label in {texts:?}");
    let deep = st.iter().filter(|x| x["md_m"].as_f64().unwrap() > 500.0);
    assert!(deep.filter(|x| texts.contains(&md_label(x))).count() >= 5, "{texts:?}");
    assert!(texts.iter().any(|t| t == "true north"));
    for (key, json_key) in [
        ("td-md-m", "md_m"),
        ("td-tvd-m", "tvd_m"),
        ("td-north-m", "north_m"),
        ("td-east-m", "east_m"),
    ] {
        let (a, b) = (value(&html, key), td[json_key].as_f64().unwrap());
        assert!((a - b).abs() <= 0.005 + 1e-9, "{key}: report {a}, json {b}");
    }
    // One row per station in the station, trajectory and ellipse listings.
    for item in ["stations", "trajectory", "ellipses"] {
        assert_eq!(
            body_rows(section(&html, &format!("log1-{item}"))).len(),
            st.len(),
            "{item}"
        );
    }
    // Every station's MD, inclination and QC in the station listing, in order.
    for (row, js) in body_rows(section(&html, "log1-stations")).iter().zip(st) {
        let md = format!("{:.2}", js["md_m"].as_f64().unwrap());
        let inc = format!("{:.3}", js["inclination_deg"].as_f64().unwrap());
        assert!(row.contains(&md) && row.contains(&inc), "{row} vs {js}");
        assert!(row.contains(">ok<"), "{row}");
    }
    // The QC summary states the tolerance multiple, and the expected earth rate per station.
    let qc = section(&html, "log1-qc");
    assert!(qc.contains("3 sigma of the error model"), "{qc}");
    let passed = s["qc_summary"]["passed"].as_u64().unwrap();
    assert!(
        qc.contains(&format!("{passed} of {} stations pass every check", st.len())),
        "{qc}"
    );
    let exp = format!("{:.3}", td["earth_rate_expected_dph"].as_f64().unwrap());
    assert_eq!(body_rows(qc).len(), st.len());
    assert!(
        body_rows(qc).iter().all(|r| r.contains(&exp)),
        "expected earth rate {exp}"
    );
    // Latitude and mode as the JSON has them.
    assert!(section(&html, "log1-latitude").contains(&format!("{:.4} deg N", s["latitude_deg"].as_f64().unwrap())));
    assert!(section(&html, "log1-mode").contains("<b>point</b>"));
    assert!(section(&html, "log1-running-speed").contains("Not applicable"));
    assert!(section(&html, "log1-averaging-time").contains("40.0 s per position"));
    assert!(section(&html, "log1-repeatability").contains("No repeated stations"));
    assert!(html.contains("GYROSURVEY-POINT-LSQ"));

    // The ellipse at TD is `budget`'s for the same well, model and averaging time.
    let azi = filled_azimuths(st);
    let mut csv = String::from("md_m,inclination_deg,azimuth_deg\n");
    for (js, a) in st.iter().zip(&azi) {
        csv.push_str(&format!(
            "{},{},{}\n",
            js["md_m"].as_f64().unwrap(),
            js["inclination_deg"].as_f64().unwrap(),
            a
        ));
    }
    let stations = dir.path().join("demo.stations.csv");
    std::fs::write(&stations, csv).unwrap();
    let tau = value(&html, "model-tau-s");
    assert!((40.0..=45.0).contains(&tau), "the stations' median window: {tau}");
    let budget = json(&[
        "budget",
        "--stations",
        stations.to_str().unwrap(),
        "--model",
        "probe",
        "--tau",
        &tau.to_string(),
        "--latitude",
        "61.2",
        "--format",
        "json",
    ]);
    let b = budget["stations"].as_array().unwrap().last().unwrap();
    for (key, json_key) in [
        ("td-semi-major-m", "ellipse_major_m"),
        ("td-semi-minor-m", "ellipse_minor_m"),
        ("td-sigma-tvd-m", "sigma_tvd_m"),
    ] {
        let (a, b) = (value(&html, key), b[json_key].as_f64().unwrap());
        assert!(b > 0.01, "{json_key} {b}");
        assert!((a - b).abs() <= 0.0005 + 2e-3 * b, "{key}: report {a}, budget {b}");
    }
}

#[test]
fn identification_probe_and_calibration_are_stated() {
    let dir = tempfile::tempdir().unwrap();
    // The demo log with the well's identification in its metadata.
    let text = std::fs::read_to_string(demo()).unwrap();
    let (first, rest) = text.split_once('\n').unwrap();
    let log = dir.path().join("well-7.csv");
    std::fs::write(
        &log,
        format!(
            "{first}\n# well = Vystrinskoye 1042 <B>\n# run = 3\n# operator = A. Surveyor\n# date = 2024-05-06\n\
             # depth_reference = RKB 12.4 m above MSL\n{rest}"
        ),
    )
    .unwrap();
    let cal = dir.path().join("probe-0017.cal.json");
    let cal_text = "{\"gyro_bias_dph\": 0.0, \"accel_scale\": [1.0, 1.0, 1.0]}\n";
    std::fs::write(&cal, cal_text).unwrap();
    let sensor = root().join("data/demo-point.sensor.json");
    let (html, doc) = survey(
        dir.path(),
        &[&log],
        &[
            "--calibration",
            cal.to_str().unwrap(),
            "--sensor",
            sensor.to_str().unwrap(),
            "--tie-in",
            "0,0,0,0",
            "--vs-azimuth",
            "65",
        ],
    );
    check_page(&html, 1);
    let id = section(&html, "log1-identification");
    // Metadata values are shown escaped.
    for want in ["Vystrinskoye 1042 &lt;B&gt;", "A. Surveyor", "2024-05-06", "well-7.csv"] {
        assert!(id.contains(want), "identification lacks {want}");
    }
    let records = doc["surveys"][0]["records"].as_u64().unwrap();
    assert!(id.contains(&format!("{records} samples read")));
    assert!(!html.contains("<B>"));
    assert!(html.contains("<title>Gyro survey report: Vystrinskoye 1042 &lt;B&gt;</title>"));
    let run_row = id.split("<tr>").find(|r| r.contains("<th>Run</th>")).unwrap();
    assert!(run_row.contains("<td>3</td>"), "{run_row}");
    // The files by name and by the CRC-32 of their bytes (computed here independently).
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
    let probe = section(&html, "log1-probe");
    let cal_crc = format!("{:08x}", crc.checksum(cal_text.as_bytes()));
    assert!(
        probe.contains("probe-0017.cal.json") && probe.contains(&cal_crc),
        "{probe}"
    );
    assert!(probe.contains("--calibration") && probe.contains("accel_scale"));
    let sensor_crc = format!("{:08x}", crc.checksum(&std::fs::read(&sensor).unwrap()));
    assert!(probe.contains("demo-point.sensor.json") && probe.contains(&sensor_crc));
    assert!(probe.contains("gyrosurvey simulator"), "the log's probe");
    let log_crc = format!("{:08x}", crc.checksum(&std::fs::read(&log).unwrap()));
    assert!(id.contains(&log_crc));
    let depth = section(&html, "log1-depth-reference");
    assert!(depth.contains("RKB 12.4 m above MSL"));
    // The four-number tie-on: MD, TVD, N, E as given and the first station's direction.
    let tie = body_rows(depth);
    assert_eq!(tie.len(), 1, "{depth}");
    let cells = cells(tie[0]);
    let first_inc = doc["surveys"][0]["stations"][0]["inclination_deg"].as_f64().unwrap();
    assert_eq!(cells[0], "0.00");
    assert_eq!(cells[1], format!("{first_inc:.2}"));
    assert_eq!(&cells[3..], ["0.00", "0.00", "0.00"]);
    assert!(depth.contains("a known point"), "{depth}");
    assert!(depth.contains("65.00 deg"));
    // The calibration file states no id or date: the report says so.
    assert!(probe.contains("no id stated in the file") && probe.contains("no date stated in the file"));
}

/// The text of each cell (`<td ...>TEXT</td>`) of a table row.
fn cells(row: &str) -> Vec<String> {
    row.split("<td")
        .skip(1)
        .map(|c| {
            let c = &c[c.find('>').unwrap() + 1..];
            let mut text = String::new();
            let mut in_tag = false;
            for ch in c[..c.find("</td>").unwrap()].chars() {
                match ch {
                    '<' => in_tag = true,
                    '>' => in_tag = false,
                    c if !in_tag => text.push(c),
                    _ => {}
                }
            }
            text
        })
        .collect()
}

#[test]
fn the_report_states_north_datum_tie_on_and_sign_off() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(demo()).unwrap();
    let (first, rest) = text.split_once('\n').unwrap();
    let log = dir.path().join("signed.csv");
    std::fs::write(
        &log,
        format!("{first}\n# well = W-7\n# checked_by = K. Lee\n# checked_date = 2026-12-24\n{rest}"),
    )
    .unwrap();
    let cal = dir.path().join("probe.cal.json");
    std::fs::write(
        &cal,
        "{\"id\": \"PRB-17 <lab>\", \"date\": \"2026-11-30\", \"gyro_bias_dph\": 0}\n",
    )
    .unwrap();
    let conventions = [
        "--north",
        "grid",
        "--grid-convergence-deg",
        "1.5",
        "--datum-elevation-m",
        "32.5",
        "--depth-reference",
        "RKB",
        "--tie-in",
        "0,0,0,0,10,-5",
    ];
    let mut extra = conventions.to_vec();
    extra.extend([
        "--calibration",
        cal.to_str().unwrap(),
        "--prepared-by",
        "J. O'Brien <QA>",
        "--prepared-date",
        "2026-12-25",
    ]);
    let (html, doc) = survey(dir.path(), &[&log], &extra);
    check_page(&html, 1);
    let s = &doc["surveys"][0];
    assert_eq!(s["north_reference"], "grid");
    let td = s["stations"].as_array().unwrap().last().unwrap();
    // TD in grid north and TVDSS, as the JSON listing gives them.
    for (key, json_key) in [
        ("td-north-m", "north_m"),
        ("td-east-m", "east_m"),
        ("td-tvd-m", "tvd_m"),
        ("td-tvdss-m", "tvdss_m"),
    ] {
        let want = td[json_key].as_f64().unwrap();
        assert!(
            (value(&html, key) - want).abs() <= 0.005 + 1e-9,
            "{key}: {} vs {want}",
            value(&html, key)
        );
    }
    assert!((value(&html, "td-tvdss-m") - (value(&html, "td-tvd-m") - 32.5)).abs() < 0.011);
    assert_eq!(value(&html, "datum-elevation-m"), 32.5);
    let north = section(&html, "log1-north-reference");
    assert!(
        north.contains("grid north (convergence 1.5000 deg, --grid-convergence-deg)"),
        "{north}"
    );
    // The six-number tie-on in grid north: azimuth 0 - 1.5, the offsets turned by -1.5 deg.
    let depth = section(&html, "log1-depth-reference");
    assert!(depth.contains("RKB") && depth.contains("TVDSS = TVD"), "{depth}");
    let row = cells(body_rows(depth)[0]);
    let g = 1.5f64.to_radians();
    let (n, e) = (10.0 * g.cos() - 5.0 * g.sin(), -5.0 * g.cos() - 10.0 * g.sin());
    assert_eq!(
        row,
        ["0.00", "0.00", "358.50", "0.00", &format!("{n:.2}"), &format!("{e:.2}")],
        "{depth}"
    );
    assert!(depth.contains("a full tie-on"));
    // The trajectory listing has the TVDSS column and the tie-in row.
    let traj = section(&html, "log1-trajectory");
    assert!(traj.contains("<th>TVDSS (m)</th>"));
    assert!(cells(body_rows(traj)[0])[0] == "tie-in");
    // The summary page: the references and the sign-off block.
    let summary = section(&html, "summary");
    assert!(summary.contains("grid north") && summary.contains("32.50") && summary.contains("RKB"));
    let sign = &html[html.find("id=\"sign-off\"").expect("a sign-off block")..];
    let sign = &sign[..sign.find("</table>").unwrap()];
    let rows: Vec<&str> = sign.split("<tr>").skip(2).collect();
    assert_eq!(rows.len(), 3, "{sign}");
    assert!(
        rows[0].contains("Prepared by") && rows[0].contains("Brien &lt;QA&gt;"),
        "{}",
        rows[0]
    );
    assert!(rows[0].contains("2026-12-25"));
    assert!(rows[1].contains("Checked by") && rows[1].contains("K. Lee") && rows[1].contains("2026-12-24"));
    assert!(rows[2].contains("Approved by"));
    assert_eq!(cells(rows[2]), ["", "", ""], "blank lines to sign on: {}", rows[2]);
    assert!(!html.contains("<QA>") && !html.contains("<lab>"));
    // The calibration's id and date as its file states them.
    let probe = section(&html, "log1-probe");
    assert!(
        probe.contains("PRB-17 &lt;lab&gt;") && probe.contains("2026-11-30"),
        "{probe}"
    );
    // No path of this machine's binary: the program's name and the arguments as typed.
    let binary = env!("CARGO_BIN_EXE_gyrosurvey");
    assert!(
        !html.contains(binary) && !html.contains("/target/"),
        "the report names the binary's path"
    );
    assert!(section(&html, "log1-identification").contains("gyrosurvey survey "));
    // Units spelt one way.
    assert!(!html.contains("deg/hr"), "deg/h everywhere");

    // A date that is not one is a usage error naming it; a calibration's bad date is bad data.
    let r = bin()
        .args(["survey"])
        .arg(&log)
        .args(["--prepared-date", "2026-02-30", "--report"])
        .arg(dir.path().join("x.html"))
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("2026-02-30"));
    std::fs::write(&cal, "{\"date\": \"30.11.2026\"}\n").unwrap();
    let r = bin()
        .args(["survey"])
        .arg(&log)
        .arg("--calibration")
        .arg(&cal)
        .arg("--report")
        .arg(dir.path().join("y.html"))
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("date") && err.contains("30.11.2026"), "{err}");
    assert!(!dir.path().join("x.html").exists() && !dir.path().join("y.html").exists());
}

#[test]
fn continuous_report_states_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let profile = root().join("data/vystrinskoye.profile.csv");
    let log = simulate(
        dir.path(),
        "run.csv",
        &[
            "continuous",
            "--profile",
            profile.to_str().unwrap(),
            "--latitude",
            "61",
            "--rate",
            "20",
            "--speed",
            "0.8",
            "--end-station",
            "--seed",
            "5",
        ],
    );
    let (html, doc) = survey(dir.path(), &[&log], &[]);
    check_page(&html, 1);
    let st = doc["surveys"][0]["stations"].as_array().unwrap();
    let td = st.last().unwrap();
    assert!((value(&html, "td-md-m") - td["md_m"].as_f64().unwrap()).abs() <= 0.005 + 1e-9);
    assert!((value(&html, "td-tvd-m") - td["tvd_m"].as_f64().unwrap()).abs() <= 0.005 + 1e-9);
    assert!(section(&html, "log1-mode").contains("<b>continuous</b>"));
    // The simulated speed comes back from the log's depth and time.
    let v = value(&html, "mean-speed-mps");
    assert!((v - 0.8).abs() < 0.02, "mean speed {v}");
    // The start and end stations' own earth-rate and gravity checks.
    let qc = section(&html, "log1-qc");
    assert_eq!(body_rows(qc).len(), 2, "{qc}");
    assert!(section(&html, "log1-plot-earth-rate").contains("run's point stations"));
    // Ellipses under this probe's continuous model, growing along the run.
    assert!(html.contains("GYROSURVEY-CONTINUOUS"));
    // The TD ellipse is the continuous model's for this run: `budget --monte-carlo
    // --mode continuous` states the same model's analytic figure for a run through the
    // report's stations at the same speed (its start laid out by the simulator's timing,
    // not read from this log, and without the wireline depth terms a simulation does not
    // have: the major axis, across the hole, within 5 %; the minor, along it, at least the
    // analytic one).
    let mut csv = String::from("# latitude_deg = 61\nmd_m,inclination_deg,azimuth_deg\n");
    for js in st {
        let g = |k: &str| js[k].as_f64().unwrap();
        csv.push_str(&format!(
            "{},{},{}\n",
            g("md_m"),
            g("inclination_deg"),
            g("azimuth_deg")
        ));
    }
    let stations = dir.path().join("run.stations.csv");
    std::fs::write(&stations, csv).unwrap();
    let mc = json(&[
        "budget",
        "--stations",
        stations.to_str().unwrap(),
        "--monte-carlo",
        "2",
        "--mode",
        "continuous",
        "--speed",
        "0.8",
        "--format",
        "json",
        "-q",
    ]);
    let analytic = |k: &str| mc["td"][format!("analytic_sigma_{k}_m")].as_f64().unwrap();
    let (major, minor) = (value(&html, "td-semi-major-m"), value(&html, "td-semi-minor-m"));
    let want = analytic("ellipse_major");
    assert!(want > 0.1, "{want}");
    assert!(
        (major / want - 1.0).abs() < 0.05,
        "TD major: report {major}, model {want}"
    );
    assert!(minor >= analytic("ellipse_minor") - 0.0005, "TD minor {minor}");
    assert_eq!(body_rows(section(&html, "log1-ellipses")).len(), st.len());
}

#[test]
fn several_logs_make_one_report_with_a_part_each() {
    let dir = tempfile::tempdir().unwrap();
    let second = dir.path().join("second.csv");
    std::fs::copy(demo(), &second).unwrap();
    let (html, doc) = survey(dir.path(), &[&demo(), &second], &[]);
    check_page(&html, 2);
    assert_eq!(doc["surveys"].as_array().unwrap().len(), 2);
    let summary = section(&html, "summary");
    assert_eq!(body_rows(summary).len(), 2);
    assert!(summary.contains("demo-point.csv") && summary.contains("second.csv"));
    assert!(section(&html, "log2-identification").contains("second.csv"));
}

#[test]
fn qc_tolerances_follow_the_sigma_multiple() {
    let dir = tempfile::tempdir().unwrap();
    let (html, doc) = survey(dir.path(), &[&demo()], &["--qc-sigmas", "0.5"]);
    let st = doc["surveys"][0]["stations"].as_array().unwrap();
    let fails = |name: &str| {
        st.iter()
            .filter(|s| s["qc"].as_array().unwrap().iter().any(|q| q == name))
            .count()
    };
    let (er, g) = (fails("earth_rate"), fails("gravity"));
    assert!(er > 0, "half a sigma must fail some stations");
    let qc = section(&html, "log1-qc");
    assert!(qc.contains("0.5 sigma of the error model"));
    let rows = body_rows(qc);
    // Earth-rate verdict is the 7th cell, gravity's the 12th.
    let verdicts = |k: usize| {
        rows.iter()
            .filter(|r| r.split("<td").nth(k).unwrap().contains("FAIL"))
            .count()
    };
    assert_eq!((verdicts(7), verdicts(12)), (er, g));
    let listing = body_rows(section(&html, "log1-stations"));
    let failed_rows = listing.iter().filter(|r| r.starts_with(" class=\"fail\"")).count();
    let failed_json = st.iter().filter(|s| !s["qc"].as_array().unwrap().is_empty()).count();
    assert_eq!(failed_rows, failed_json);
}

#[test]
fn repeated_stations_are_paired_in_the_report() {
    let dir = tempfile::tempdir().unwrap();
    // Two depths surveyed twice; the repeat at 300.3 m reads 6 deg of azimuth more (a fault).
    let plan = dir.path().join("rep.stations.csv");
    std::fs::write(
        &plan,
        "md_m,inclination_deg,azimuth_deg\n100,5,40\n200,12,50\n200.2,12,50\n300,20,60\n300.3,20,66\n",
    )
    .unwrap();
    let log = simulate(
        dir.path(),
        "rep.csv",
        &[
            "point",
            "--stations",
            plan.to_str().unwrap(),
            "--latitude",
            "55",
            "--rate",
            "5",
            "--tau",
            "30",
            "--seed",
            "3",
        ],
    );
    let (html, doc) = survey(dir.path(), &[&log], &[]);
    check_page(&html, 1);
    let pairs = doc["surveys"][0]["repeatability"].as_array().unwrap();
    assert_eq!(pairs.len(), 2);
    assert_eq!(pairs[0]["verdict"], "pass");
    assert_eq!(pairs[1]["verdict"], "fail");
    let rep = section(&html, "log1-repeatability");
    let rows = body_rows(rep);
    assert_eq!(rows.len(), 2);
    assert!(rows[0].contains("2 / 3") && rows[0].contains("pass"));
    assert!(rows[1].contains("4 / 5") && rows[1].contains("FAIL"));
    let d = pairs[1]["d_azimuth_deg"].as_f64().unwrap();
    assert!(rows[1].contains(&format!("{d:.3}")));
    assert!(section(&html, "log1-qc").contains("<code>repeatability</code>: 2"));
}

#[test]
fn report_never_replaces_an_input_nor_the_output() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    std::fs::copy(demo(), &log).unwrap();
    let before = std::fs::read(&log).unwrap();
    let r = bin()
        .arg("survey")
        .arg(&log)
        .arg("--report")
        .arg(&log)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("it is a log of this command"));
    assert_eq!(std::fs::read(&log).unwrap(), before);
    let same = dir.path().join("out.html");
    let r = bin()
        .arg("survey")
        .arg(&log)
        .arg("--report")
        .arg(&same)
        .arg("-o")
        .arg(&same)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(1));
    assert!(!same.exists());
    // A batch with a bad log writes no report.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "t_s,gyro_dph,ax_g,ay_g,az_g\n0,1,0,0,1\n1,x,0,0,1\n").unwrap();
    let rep = dir.path().join("r.html");
    let r = bin()
        .arg("survey")
        .arg(&log)
        .arg(&bad)
        .arg("--report")
        .arg(&rep)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(1));
    assert!(!rep.exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
