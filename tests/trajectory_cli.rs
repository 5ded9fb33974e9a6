//! `gyrosurvey trajectory` through the real binary: the ISCWSA test wells against their
//! published TVDs and against an independent integration of the minimum-curvature arcs, the
//! output forms, the tie-in, and bad input.

use assert_cmd::Command;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/iscwsa")
        .join(name)
}

mod common;

fn gyrosurvey() -> Command {
    common::bin()
}

/// Runs `trajectory` with `args` and returns its JSON document.
fn json(args: &[&str]) -> Value {
    let mut all = vec!["trajectory"];
    all.extend_from_slice(args);
    all.extend(["--format", "json"]);
    common::json(&all)
}

fn num(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("no number `{key}` in {v}"))
}

/// A stations file read here, independently of the crate's reader: (md, inc_deg, azi_deg)
/// and the named extra column if asked.
fn read_csv(path: &Path, extra: Option<&str>) -> Vec<(f64, f64, f64, Option<f64>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let md = col("md_m").or(col("md_ft")).unwrap();
    let (inc, azi) = (col("inclination_deg").unwrap(), col("azimuth_deg").unwrap());
    let ex = extra.and_then(col);
    lines
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (f[md], f[inc], f[azi], ex.map(|c| f[c]))
        })
        .collect()
}

fn unit_tangent(inc_deg: f64, azi_deg: f64) -> [f64; 3] {
    let (i, a) = (inc_deg.to_radians(), azi_deg.to_radians());
    [i.sin() * a.cos(), i.sin() * a.sin(), i.cos()]
}

/// The well integrated independently of the crate: along each course the unit tangent is
/// slerped between the stations' tangents (the minimum-curvature arc turns at a constant
/// rate in one plane) and the path summed in many short steps by the midpoint rule, which
/// converges to the arc as 1/n^2. Returns (N, E, TVD, dogleg_deg) per station, in the
/// file's length unit, starting at the origin (the wells start at MD 0).
fn integrate(stations: &[(f64, f64, f64, Option<f64>)], steps: usize) -> Vec<[f64; 4]> {
    let mut pos = [0.0; 3];
    let mut out = vec![[0.0; 4]];
    for w in stations.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let t1 = unit_tangent(a.1, a.2);
        let t2 = unit_tangent(b.1, b.2);
        let dot: f64 = (0..3).map(|k| t1[k] * t2[k]).sum();
        let beta = dot.clamp(-1.0, 1.0).acos();
        let h = (b.0 - a.0) / steps as f64;
        for s in 0..steps {
            let f = (s as f64 + 0.5) / steps as f64;
            for k in 0..3 {
                let t = if beta < 1e-12 {
                    t1[k]
                } else {
                    (((1.0 - f) * beta).sin() * t1[k] + (f * beta).sin() * t2[k]) / beta.sin()
                };
                pos[k] += h * t;
            }
        }
        out.push([pos[0], pos[1], pos[2], beta.to_degrees()]);
    }
    out
}

#[test]
fn iscwsa_wells_reproduce_the_published_tvd() {
    for (file, unit, tol) in [
        ("iscwsa1.stations.csv", "m", 0.006),
        ("iscwsa2.stations.csv", "ft", 0.04),
    ] {
        let path = data(file);
        let published = read_csv(&path, Some(&format!("tvd_published_{unit}")));
        let doc = json(&[path.to_str().unwrap()]);
        let st = doc["stations"].as_array().unwrap();
        assert_eq!(st.len(), published.len(), "{file}");
        let worst = st
            .iter()
            .zip(&published)
            .map(|(s, p)| (num(s, &format!("tvd_{unit}")) - p.3.unwrap()).abs())
            .fold(0.0, f64::max);
        assert!(worst <= tol, "{file}: TVD off the published value by {worst} {unit}");
    }
}

#[test]
fn iscwsa_wells_match_an_independent_integration_of_the_arcs() {
    for (file, unit, dls_per) in [
        ("iscwsa1.stations.csv", "m", 30.0),
        ("iscwsa2.stations.csv", "ft", 100.0),
        ("iscwsa3.stations.csv", "m", 30.0),
    ] {
        let path = data(file);
        let stations = read_csv(&path, None);
        let want = integrate(&stations, 2000);
        let doc = json(&[path.to_str().unwrap(), "--vs-azimuth", "0"]);
        let st = doc["stations"].as_array().unwrap();
        assert_eq!(st.len(), stations.len());
        let dls_key = if unit == "m" { "dls_deg_30m" } else { "dls_deg_100ft" };
        for (k, (s, w)) in st.iter().zip(&want).enumerate() {
            // The output carries 1e-4 of the unit; the integration is good to far better.
            for (key, x) in [("north", w[0]), ("east", w[1]), ("tvd", w[2])] {
                let got = num(s, &format!("{key}_{unit}"));
                assert!((got - x).abs() < 2e-4, "{file} station {k}: {key} {got} vs {x}");
            }
            if k > 0 {
                let dls = w[3] / (stations[k].0 - stations[k - 1].0) * dls_per;
                assert!((num(s, dls_key) - dls).abs() < 2e-4, "{file} station {k}: {s}");
            }
        }
        // Closure of the last station, and the vertical section on 0 deg is the north.
        let last = want.last().unwrap();
        let c = &doc["closure"];
        assert!((num(c, &format!("distance_{unit}")) - last[0].hypot(last[1])).abs() < 2e-4);
        let dir = last[1].atan2(last[0]).to_degrees().rem_euclid(360.0);
        assert!((num(c, "direction_deg") - dir).abs() < 1e-4, "{c}");
        // Full precision: the depth back from metres is the file's within rounding.
        assert!((num(c, &format!("md_{unit}")) - stations.last().unwrap().0).abs() < 1e-9);
        assert!(st
            .iter()
            .all(|s| num(s, &format!("vsec_{unit}")) == num(s, &format!("north_{unit}"))));
    }
}

#[test]
fn vertical_section_is_the_projection_on_its_azimuth() {
    let path = data("iscwsa3.stations.csv");
    let doc = json(&[path.to_str().unwrap(), "--vs-azimuth", "-77"]);
    // Azimuths are listed in [0, 360).
    assert!((num(&doc, "vs_azimuth_deg") - 283.0).abs() < 1e-12);
    let (s, c) = (-77f64).to_radians().sin_cos();
    for st in doc["stations"].as_array().unwrap() {
        let want = num(st, "north_m") * c + num(st, "east_m") * s;
        assert!((num(st, "vsec_m") - want).abs() < 2e-4, "{st}");
    }
}

#[test]
fn csv_keeps_the_input_columns_and_feet_stay_feet() {
    let path = data("iscwsa2.stations.csv");
    let out = gyrosurvey()
        .args(["trajectory", path.to_str().unwrap(), "--format", "csv"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    // The input's metadata and the listing's conventions first, then the header.
    let block: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
    assert!(
        block.contains(&"# length_unit = ft") && block.contains(&"# north_reference = true"),
        "{text}"
    );
    let mut lines = text.lines().skip_while(|l| l.starts_with('#'));
    assert_eq!(
        lines.next().unwrap(),
        "md_ft,inclination_deg,azimuth_deg,tvd_published_ft,north_ft,east_ft,tvd_ft,dls_deg_100ft,build_deg_100ft,\
         turn_deg_100ft,vsec_ft,closure_ft,closure_direction_deg,azimuth_source"
    );
    let input = std::fs::read_to_string(&path).unwrap();
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), input.lines().count() - 1);
    // The station columns are the input's values, the extra column its text.
    for (out_row, in_row) in rows.iter().zip(input.lines().skip(1)) {
        let o: Vec<&str> = out_row.split(',').collect();
        let i: Vec<&str> = in_row.split(',').collect();
        for k in 0..3 {
            assert_eq!(
                o[k].parse::<f64>().unwrap(),
                i[k].parse::<f64>().unwrap(),
                "{out_row} / {in_row}"
            );
        }
        assert_eq!(o[3], i[3]);
    }
    // A toolface column and text with a comma come through too.
    let (_dir, p) = stations_file("0,0,0\n30,1,20\n");
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("azimuth_deg", "azimuth_deg,toolface_deg,note");
    let text = text
        .replace("0,0,0\n", "0,0,0,-45,\"a,b\"\n")
        .replace("30,1,20\n", "30,1,20,,x\n");
    std::fs::write(&p, text).unwrap();
    let out = gyrosurvey()
        .args(["trajectory", p.to_str().unwrap(), "--format", "csv"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert!(
        lines[0].starts_with("md_m,inclination_deg,azimuth_deg,toolface_deg,note,north_m,"),
        "{text}"
    );
    assert!(lines[1].starts_with("0.0,0.0,0.0,-45.0,\"a,b\",0.0,"), "{text}");
    assert!(lines[2].starts_with("30.0,1.0,20.0,,x,"), "{text}");
}

#[test]
fn table_shows_the_closure() {
    let path = data("iscwsa1.stations.csv");
    let doc = json(&[path.to_str().unwrap()]);
    let c = &doc["closure"];
    let out = gyrosurvey()
        .args(["trajectory", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let want = format!(
        "closure at MD {:.2} m: {:.2} m towards {:.2} deg",
        num(c, "md_m"),
        num(c, "distance_m"),
        num(c, "direction_deg")
    );
    assert!(text.contains(&want), "{want}\n{text}");
    assert!(text.lines().next().unwrap().starts_with("md_m"));
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A stations file in metres with `rows` below the header, in a new temporary folder.
fn stations_file(rows: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "w.stations.csv",
        &format!("md_m,inclination_deg,azimuth_deg\n{rows}"),
    );
    (dir, p)
}

fn xyz(st: &Value) -> [f64; 3] {
    [num(st, "north_m"), num(st, "east_m"), num(st, "tvd_m")]
}

#[test]
fn tie_in_places_the_path() {
    let (dir, p) = stations_file("1000,30,90\n1030,33,95\n1060,36,100\n");
    let path = p.to_str().unwrap();
    // At the first station: it gets the tie-in's coordinates, the rest moves with it.
    let free = json(&[path, "--quiet"]);
    let tied = json(&[path, "--tie-in", "1000,12.5,-3,950"]);
    // The tie-in is the listing's first row, marked; the stations follow.
    let (f, t) = (
        free["stations"].as_array().unwrap(),
        &tied["stations"].as_array().unwrap()[1..],
    );
    assert_eq!(tied["stations"][0]["tie_in"], true);
    assert_eq!(xyz(&tied["stations"][0]), [12.5, -3.0, 950.0]);
    assert!(f.iter().chain(t).all(|r| r.get("tie_in").is_none()));
    assert_eq!(xyz(&t[0]), [12.5, -3.0, 950.0]);
    // Without a tie-in the hole starts vertical at the origin: one arc of radius
    // 1000 m / 30 deg down to the first station (inclination 30, toward east).
    let f0 = xyz(&f[0]);
    let (beta, r) = (30f64.to_radians(), 1000.0 / 30f64.to_radians());
    let want0 = [0.0, r * (1.0 - beta.cos()), r * beta.sin()];
    for k in 0..3 {
        assert!((f0[k] - want0[k]).abs() < 2e-4, "{f0:?} {want0:?}");
    }
    for (a, b) in f.iter().zip(t) {
        let (a, b) = (xyz(a), xyz(b));
        let shift = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let origin = [12.5 - f0[0], -3.0 - f0[1], 950.0 - f0[2]];
        for k in 0..3 {
            assert!((shift[k] - origin[k]).abs() < 2e-4, "{shift:?} {origin:?}");
        }
    }
    // 100 m above the first station: joined along its direction (inclination 30, east).
    let above = json(&[path, "--tie-in", "900,0,0,800"]);
    let s0 = xyz(&above["stations"][1]);
    let want = [0.0, 100.0 * 0.5, 800.0 + 100.0 * 30f64.to_radians().cos()];
    for k in 0..3 {
        assert!((s0[k] - want[k]).abs() < 2e-4, "{s0:?} {want:?}");
    }
    // Below the first station: refused, exit 1, nothing written.
    let out = dir.path().join("out.csv");
    gyrosurvey()
        .args([
            "trajectory",
            path,
            "--tie-in",
            "1001,0,0,0",
            "-o",
            out.to_str().unwrap(),
        ])
        .assert()
        .code(1)
        .stderr(predicates::str::contains(
            "--tie-in: MD 1001 m is below the first station",
        ));
    assert!(!out.exists());
    // Not four or six numbers: a usage error.
    gyrosurvey()
        .args(["trajectory", path, "--tie-in", "1000,0,0"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("MD,N,E,TVD or six MD,INC,AZI,TVD,N,E"));
    // A full tie-on's inclination beyond 180 deg: a usage error naming it.
    gyrosurvey()
        .args(["trajectory", path, "--tie-in", "900,200,0,800,0,0"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("inclination `200`"));
}

/// ISCWSA well 1 cut at MD 2100 m and tied on there with the full six numbers of the
/// published listing (MD, inclination, azimuth, TVD, north, east) reaches the published TD
/// (N 1530.7266, E 5712.7495, TVD 3521.0558 m) within 2 mm, with the tie-on as the first row
/// of every form; from the first station below the tie-on (MD 2130) likewise, its dogleg
/// computed from the tie-on's direction.
#[test]
fn a_full_tie_on_reaches_the_published_td_of_iscwsa_1() {
    let text = std::fs::read_to_string(data("iscwsa1.stations.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let rows: Vec<&str> = lines.collect();
    let tie = "2100,60,75,1944.2940,111.2193,415.0760";
    for from_md in [2100.0, 2130.0] {
        let kept: Vec<&str> = rows
            .iter()
            .copied()
            .filter(|l| l.split(',').next().unwrap().parse::<f64>().unwrap() >= from_md)
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let p = write(
            dir.path(),
            "cut.stations.csv",
            &format!("{header}\n{}\n", kept.join("\n")),
        );
        let path = p.to_str().unwrap();
        let doc = json(&[path, "--tie-in", tie]);
        let st = doc["stations"].as_array().unwrap();
        assert_eq!(st[0]["tie_in"], true);
        // Full precision: degrees back from radians, within rounding.
        for (key, want) in [("md_m", 2100.0), ("inclination_deg", 60.0), ("azimuth_deg", 75.0)] {
            assert!((num(&st[0], key) - want).abs() < 1e-12, "{key}: {}", st[0]);
        }
        assert_eq!(xyz(&st[0]), [111.2193, 415.076, 1944.294]);
        assert_eq!(st.len(), kept.len() + 1);
        let td = xyz(st.last().unwrap());
        for (got, want) in td.iter().zip([1530.7266, 5712.7495, 3521.0558]) {
            assert!((got - want).abs() < 0.002, "from MD {from_md}: TD {td:?}");
        }
        // The first station's dogleg comes from the tie-on's direction (60/75 -> its own).
        let first = &st[1];
        let (i1, a1) = (
            num(first, "inclination_deg").to_radians(),
            num(first, "azimuth_deg").to_radians(),
        );
        let (i0, a0) = (60f64.to_radians(), 75f64.to_radians());
        let cos_b = i0.cos() * i1.cos() + i0.sin() * i1.sin() * (a1 - a0).cos();
        let dl = num(first, "md_m") - 2100.0;
        let want_dls = if dl > 0.0 {
            cos_b.min(1.0).acos().to_degrees() * 30.0 / dl
        } else {
            0.0
        };
        assert!((num(first, "dls_deg_30m") - want_dls).abs() < 1e-3, "{first}");
        // CSV and the table list it first too.
        let csv = common::stdout(&["trajectory", path, "--tie-in", tie, "--format", "csv"]);
        let mut csv_lines = csv.lines().skip_while(|l| l.starts_with('#'));
        assert!(csv_lines.next().unwrap().ends_with(",tie_in"));
        let row0 = csv_lines.next().unwrap();
        // The input's extra column (tvd_published_m) is empty on the tie-in row.
        assert!(
            row0.starts_with("2100.0,60.0,75.0,,111.2193,415.076,1944.294,0.0,") && row0.ends_with(",true"),
            "{row0}"
        );
        assert!(csv_lines.all(|l| l.ends_with(",false")));
        let table = common::stdout(&["trajectory", path, "--tie-in", tie]);
        let line = table.lines().nth(2).unwrap();
        assert!(
            line.contains("2100.00") && line.contains("1944.29") && line.trim_end().ends_with("yes"),
            "{table}"
        );
    }
}

/// Balanced tangential over one course, the textbook way: `L/2 (t1 + t2)`.
fn balanced_tangential(a: (f64, f64, f64), b: (f64, f64, f64)) -> [f64; 3] {
    let (t1, t2) = (unit_tangent(a.1, a.2), unit_tangent(b.1, b.2));
    [0, 1, 2].map(|k| (b.0 - a.0) / 2.0 * (t1[k] + t2[k]))
}

/// Radius of curvature over one course, the textbook way (Craig and Randall): plan length
/// `H = L (cos I1 - cos I2) / (I2 - I1)`, `V = L (sin I2 - sin I1) / (I2 - I1)`,
/// `N = H (sin A2 - sin A1) / (A2 - A1)`, `E = H (cos A1 - cos A2) / (A2 - A1)`; with equal
/// azimuths the plan is straight. The inclinations here always differ.
fn radius_of_curvature(a: (f64, f64, f64), b: (f64, f64, f64)) -> [f64; 3] {
    let l = b.0 - a.0;
    let (i1, i2, a1, a2) = (a.1.to_radians(), b.1.to_radians(), a.2.to_radians(), b.2.to_radians());
    let h = l * (i1.cos() - i2.cos()) / (i2 - i1);
    let v = l * (i2.sin() - i1.sin()) / (i2 - i1);
    if a1 == a2 {
        [h * a1.cos(), h * a1.sin(), v]
    } else {
        [
            h * (a2.sin() - a1.sin()) / (a2 - a1),
            h * (a1.cos() - a2.cos()) / (a2 - a1),
            v,
        ]
    }
}

#[test]
fn the_other_methods_follow_their_textbook_formulas() {
    let dir = tempfile::tempdir().unwrap();
    // The vertical first station has no azimuth: radius of curvature takes the next one's.
    let stations = [
        (0.0, 0.0, 10.0),
        (100.0, 20.0, 10.0),
        (200.0, 50.0, 80.0),
        (260.0, 48.0, 350.0),
    ];
    let text: String = std::iter::once("md_m,inclination_deg,azimuth_deg\n".to_string())
        .chain(stations.iter().map(|s| format!("{},{},{}\n", s.0, s.1, s.2)))
        .collect();
    let p = write(dir.path(), "b.stations.csv", &text);
    for (method, course) in [
        ("balanced-tangential", balanced_tangential as fn(_, _) -> [f64; 3]),
        ("radius-of-curvature", radius_of_curvature),
    ] {
        let doc = json(&[p.to_str().unwrap(), "--method", method]);
        assert_eq!(doc["method"], method);
        let mut want = [0.0; 3];
        for (k, w) in stations.windows(2).enumerate() {
            // 350 deg after 80: the shorter way round is -90 deg.
            let b = if w[1].2 - w[0].2 > 180.0 {
                (w[1].0, w[1].1, w[1].2 - 360.0)
            } else {
                w[1]
            };
            let d = course(w[0], b);
            let got = xyz(&doc["stations"][k + 1]);
            for i in 0..3 {
                want[i] += d[i];
                assert!(
                    (got[i] - want[i]).abs() < 2e-4,
                    "{method} station {}: {got:?} vs {want:?}",
                    k + 1
                );
            }
        }
    }
}

#[test]
fn half_turns_stay_finite() {
    // Straight down, then straight up over 90 m: a semicircle of radius 90 / pi through the
    // horizontal at the stations' azimuth (the documented rule), chord 180 / pi.
    let (_dir, p) = stations_file("0,0,45\n90,180,45\n120,180,45\n");
    for method in ["minimum-curvature", "balanced-tangential", "radius-of-curvature"] {
        let doc = json(&[p.to_str().unwrap(), "--method", method]);
        for st in doc["stations"].as_array().unwrap() {
            for key in ["north_m", "east_m", "tvd_m", "dls_deg_30m", "vsec_m"] {
                assert!(st[key].is_f64(), "{method}: {st}");
            }
        }
    }
    let doc = json(&[p.to_str().unwrap()]);
    let e = xyz(&doc["stations"][1]);
    let chord = 180.0 / std::f64::consts::PI;
    let h = chord / 2f64.sqrt();
    for (got, want) in e.iter().zip([h, h, 0.0]) {
        assert!((got - want).abs() < 2e-4, "{e:?}");
    }
    assert!((num(&doc["stations"][1], "dls_deg_30m") - 60.0).abs() < 1e-4);
    assert!((xyz(&doc["stations"][2])[2] + 30.0).abs() < 2e-4);
}

#[test]
fn bad_input_names_file_line_column_and_value_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let cases = [
        (
            "nan.csv",
            "md_m,inclination_deg,azimuth_deg\n0,0,0\n30,NaN,0\n",
            "nan.csv:3:2",
            "NaN",
        ),
        (
            "text.csv",
            "md_m,inclination_deg,azimuth_deg\n0,0,0\n30,1,east\n",
            "text.csv:3:3",
            "east",
        ),
        (
            "inc.csv",
            "md_m,inclination_deg,azimuth_deg\n0,0,0\n30,181,0\n",
            "inc.csv:3:2",
            "181",
        ),
        (
            "up.csv",
            "md_m,inclination_deg,azimuth_deg\n0,0,0\n30,1,0\n20,1,0\n",
            "up.csv:4:1",
            "20",
        ),
        ("empty.csv", "", "empty.csv", "empty"),
        (
            "turn.csv",
            "md_m,inclination_deg,azimuth_deg\n0,0,0\n30,2,0\n30,4,0\n",
            "turn.csv: stations 2 and 3 share the measured depth 30 m",
            "dogleg over no length",
        ),
    ];
    for (name, text, at, value) in cases {
        let p = write(dir.path(), name, text);
        let assert = gyrosurvey()
            .args([
                "trajectory",
                p.to_str().unwrap(),
                "--format",
                "csv",
                "-o",
                out.to_str().unwrap(),
            ])
            .assert()
            .code(1);
        let err = String::from_utf8_lossy(&assert.get_output().stderr).into_owned();
        assert!(err.contains(at) && err.contains(value), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(!out.exists(), "{name}: output written");
    }
    // An output never replaces an input.
    let p = write(dir.path(), "in.csv", "md_m,inclination_deg,azimuth_deg\n0,0,0\n");
    gyrosurvey()
        .args(["trajectory", p.to_str().unwrap(), "-o", p.to_str().unwrap()])
        .assert()
        .code(1)
        .stderr(predicates::str::contains("refusing to write"));
    assert_eq!(
        std::fs::read_to_string(&p).unwrap(),
        "md_m,inclination_deg,azimuth_deg\n0,0,0\n"
    );
    gyrosurvey()
        .args(["trajectory", p.to_str().unwrap(), "--vs-azimuth", "nan"])
        .assert()
        .code(2);
}

/// The listing's survey columns: build and turn rates per course (the shorter way round),
/// closure distance and direction per station, the vertical section on the closure
/// direction at TD unless `--vs-azimuth` is given (and the output says which), TVDSS from
/// the datum (flag or metadata, named), a vertical station's borrowed azimuth marked; in feet
/// the rates per 100 ft and `tvdss_ft`.
#[test]
fn listing_has_rates_closure_section_datum_and_azimuth_source() {
    let (_dir, p) = stations_file("0,0,\n100,0,\n200,6,350\n260,9,5\n320,12,20\n");
    let path = p.to_str().unwrap();
    let doc = json(&[path, "--quiet"]);
    let st = doc["stations"].as_array().unwrap();
    // Rates from the previous station, per 30 m.
    let rate = |a: &Value, b: &Value, key: &str, wrap: bool| {
        let mut d = num(b, key) - num(a, key);
        if wrap {
            d = (d + 540.0) % 360.0 - 180.0;
        }
        d / (num(b, "md_m") - num(a, "md_m")) * 30.0
    };
    for w in st.windows(2) {
        assert!((num(&w[1], "build_deg_30m") - rate(&w[0], &w[1], "inclination_deg", false)).abs() < 1e-4);
        assert!((num(&w[1], "turn_deg_30m") - rate(&w[0], &w[1], "azimuth_deg", true)).abs() < 1e-4);
    }
    assert!(
        (num(&st[3], "turn_deg_30m") - 7.5).abs() < 1e-9,
        "350 -> 5 over 60 m turns right"
    );
    for s in st {
        let (n, e) = (num(s, "north_m"), num(s, "east_m"));
        assert!((num(s, "closure_m") - n.hypot(e)).abs() < 2e-4);
    }
    let td = st.last().unwrap();
    let dir = num(td, "closure_direction_deg");
    assert!(
        (dir - num(td, "east_m")
            .atan2(num(td, "north_m"))
            .to_degrees()
            .rem_euclid(360.0))
        .abs()
            < 1e-4
    );
    assert_eq!(doc["vs_azimuth_source"], "closure at TD");
    assert!((num(&doc, "vs_azimuth_deg") - dir).abs() < 1e-5);
    assert!(
        (num(td, "vsec_m") - num(td, "closure_m")).abs() < 2e-4,
        "at TD the section is the closure"
    );
    // The two vertical stations without an azimuth borrow the first given one.
    let sources: Vec<&str> = st.iter().map(|s| s["azimuth_source"].as_str().unwrap()).collect();
    assert_eq!(sources, ["borrowed", "borrowed", "measured", "measured", "measured"]);
    assert!(doc["datum_elevation_m"].is_null() && doc["depth_reference"].is_null());
    assert!(st[0].get("tvdss_m").is_none());
    // --vs-azimuth overrides, and says so.
    let east = json(&[path, "--quiet", "--vs-azimuth", "90"]);
    assert_eq!(east["vs_azimuth_source"], "given");
    assert!((num(&east["stations"][4], "vsec_m") - num(&east["stations"][4], "east_m")).abs() < 1e-9);
    // A datum: TVDSS = TVD - elevation, named; from the flag, else from the metadata.
    let rkb = json(&[
        path,
        "--quiet",
        "--datum-elevation-m",
        "32.5",
        "--depth-reference",
        "RKB",
    ]);
    assert_eq!(rkb["depth_reference"], "RKB");
    assert_eq!(num(&rkb, "datum_elevation_m"), 32.5);
    for s in rkb["stations"].as_array().unwrap() {
        assert!((num(s, "tvdss_m") - (num(s, "tvd_m") - 32.5)).abs() < 2e-4);
    }
    let dir2 = tempfile::tempdir().unwrap();
    let meta = write(
        dir2.path(),
        "m.stations.csv",
        "# depth_reference = DF\n# datum_elevation_m = -12\nmd_ft,inclination_deg,azimuth_deg\n0,0,0\n1000,10,45\n",
    );
    let ft = json(&[meta.to_str().unwrap(), "--quiet"]);
    assert_eq!(ft["depth_reference"], "DF");
    assert!((num(&ft, "datum_elevation_ft") - (-12.0 / 0.3048)).abs() < 1e-4);
    let s1 = &ft["stations"][1];
    assert!((num(s1, "tvdss_ft") - (num(s1, "tvd_ft") + 12.0 / 0.3048)).abs() < 2e-4);
    assert!((num(s1, "build_deg_100ft") - 1.0).abs() < 1e-9 && (num(s1, "dls_deg_100ft") - 1.0).abs() < 1e-9);
    // A datum elevation beyond the physical range: a usage error naming the flag.
    gyrosurvey()
        .args(["trajectory", path, "--datum-elevation-m", "1e6"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--datum-elevation-m"));
}

/// `--north grid`: azimuths are the true ones less the grid convergence (positive where grid
/// north lies east of true north), the offsets turn with them, and the output states the
/// reference and the convergence; the UTM convergence at the site agrees with pyproj's
/// (0.43301546377872635 deg at 60 N, 3.5 E in zone 31); without a convergence, a usage error.
#[test]
fn grid_north_listing_subtracts_the_convergence() {
    let (_dir, p) = stations_file("0,0,0\n500,20,45\n1000,35,60\n");
    let path = p.to_str().unwrap();
    let true_doc = json(&[path, "--quiet", "--vs-azimuth", "0"]);
    assert_eq!(true_doc["north_reference"], "true");
    assert!(true_doc["grid_convergence_deg"].is_null());
    let grid = json(&[
        path,
        "--quiet",
        "--vs-azimuth",
        "0",
        "--north",
        "grid",
        "--latitude",
        "60",
        "--longitude-deg",
        "3.5",
        "--utm-zone",
        "31",
    ]);
    assert_eq!(grid["north_reference"], "grid");
    let g = num(&grid, "grid_convergence_deg");
    assert!((g - 0.43301546377872635).abs() < 1e-6, "{g}");
    assert!(grid["grid_convergence_source"]
        .as_str()
        .unwrap()
        .contains("UTM zone 31"));
    let (t, gr) = (
        true_doc["stations"].as_array().unwrap(),
        grid["stations"].as_array().unwrap(),
    );
    let gamma = g.to_radians();
    for (a, b) in t.iter().zip(gr) {
        if num(a, "inclination_deg") > 0.0 {
            assert!(
                (num(b, "azimuth_deg") - (num(a, "azimuth_deg") - g)).abs() < 2e-6,
                "{a} {b}"
            );
        }
        // Grid offsets: the true ones turned by -gamma about the vertical.
        let (n, e) = (num(a, "north_m"), num(a, "east_m"));
        let (gn, ge) = (n * gamma.cos() + e * gamma.sin(), -n * gamma.sin() + e * gamma.cos());
        assert!(
            (num(b, "north_m") - gn).abs() < 3e-4 && (num(b, "east_m") - ge).abs() < 3e-4,
            "{a} {b}"
        );
        assert_eq!(num(a, "tvd_m"), num(b, "tvd_m"));
    }
    // A given convergence, and true north stating a known convergence.
    let given = json(&[path, "--quiet", "--north", "grid", "--grid-convergence-deg", "-1.25"]);
    assert_eq!(num(&given, "grid_convergence_deg"), -1.25);
    assert_eq!(given["grid_convergence_source"], "--grid-convergence-deg");
    let stated = json(&[path, "--quiet", "--grid-convergence-deg", "-1.25"]);
    assert_eq!(
        (stated["north_reference"].as_str(), num(&stated, "grid_convergence_deg")),
        (Some("true"), -1.25)
    );
    // From the file's metadata.
    let dir = tempfile::tempdir().unwrap();
    let meta = write(
        dir.path(),
        "m.stations.csv",
        "# latitude_deg = 60\n# longitude_deg = 3.5\n# utm_zone = 31\nmd_m,inclination_deg,azimuth_deg\n0,0,0\n500,20,45\n",
    );
    let m = json(&[meta.to_str().unwrap(), "--quiet", "--north", "grid"]);
    assert!((num(&m, "grid_convergence_deg") - g).abs() < 1e-12);
    // Grid without any way to the convergence: exit 2, naming what to give.
    gyrosurvey()
        .args(["trajectory", path, "--north", "grid"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--grid-convergence-deg"));
    // The exports name the reference.
    let las = common::stdout(&[
        "trajectory",
        path,
        "--north",
        "grid",
        "--grid-convergence-deg",
        "0.5",
        "--format",
        "las",
        "-q",
    ]);
    assert!(las.contains("GRID NORTH") && las.contains("GRIDCONV"), "{las}");
}
