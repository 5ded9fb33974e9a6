//! The listing conventions across commands (docs/CLI.md "Listing conventions"): feet are
//! metres / 0.3048 with rates per 100 ft, grid azimuths are true less the convergence with
//! the offsets turned, TVDSS is TVD less the datum's elevation, and a CSV output carries what
//! the next command needs (`compass` CSV into `trajectory`, `budget --stations` and
//! `compare` without `--latitude`; a grid listing read back as true north).

mod common;
use common::{bin, json, root};
use serde_json::Value;

const FT: f64 = 0.3048;

fn at(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("no number `{key}` in {v}"))
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol * (1.0 + b.abs()), "{what}: {a} vs {b}");
}

fn path(p: &str) -> String {
    root().join(p).to_str().unwrap().to_string()
}

/// Every station's lengths in feet are the metres' / 0.3048 and its rates per 100 ft the
/// per-30 m ones * 30.48 / 30; everything else is the same.
fn feet_match_metres(m: &[Value], ft: &[Value], lengths: &[&str], rates: &[&str], what: &str) {
    assert_eq!(m.len(), ft.len(), "{what}");
    assert!(!m.is_empty(), "{what}");
    for (a, b) in m.iter().zip(ft) {
        for k in lengths {
            let (km, kf) = (format!("{k}_m"), format!("{k}_ft"));
            assert!(b.get(&km).is_none() && a.get(&kf).is_none(), "{what}: one unit a row");
            match (a[&km].as_f64(), b[&kf].as_f64()) {
                (Some(x), Some(y)) => close(y, x / FT, 1e-12, &format!("{what} {k}")),
                (None, None) => {}
                other => panic!("{what} {k}: {other:?}"),
            }
        }
        for k in rates {
            let (km, kf) = (format!("{k}_30m"), format!("{k}_100ft"));
            match (a[&km].as_f64(), b[&kf].as_f64()) {
                (Some(x), Some(y)) => close(y, x * 30.48 / 30.0, 1e-12, &format!("{what} {k}")),
                (None, None) => {}
                other => panic!("{what} {k}: {other:?}"),
            }
        }
        for k in ["inclination_deg", "azimuth_deg"] {
            assert_eq!(a.get(k), b.get(k), "{what} {k}");
        }
    }
}

const TRAJ_LENGTHS: [&str; 6] = ["md", "north", "east", "tvd", "vsec", "closure"];
const RATES: [&str; 3] = ["dls_deg", "build_deg", "turn_deg"];

#[test]
fn feet_are_metres_over_0_3048_in_every_listing() {
    let st = path("data/demo-point.stations.csv");
    let log = path("data/demo-point.csv");
    let run2 = path("data/demo-point-run2.csv");
    let stations = |d: &Value| d["stations"].as_array().unwrap().clone();

    let m = json(&["trajectory", &st, "--format", "json", "-q"]);
    let f = json(&["trajectory", &st, "--format", "json", "-q", "--length-unit", "ft"]);
    feet_match_metres(&stations(&m), &stations(&f), &TRAJ_LENGTHS, &RATES, "trajectory");
    close(
        at(&f["closure"], "distance_ft"),
        at(&m["closure"], "distance_m") / FT,
        1e-12,
        "closure",
    );

    let m = json(&["survey", &log, "--format", "json", "-q"]);
    let f = json(&["survey", &log, "--format", "json", "-q", "--length-unit", "ft"]);
    let (m, f) = (&m["surveys"][0], &f["surveys"][0]);
    assert_eq!(
        (m["length_unit"].as_str(), f["length_unit"].as_str()),
        (Some("m"), Some("ft"))
    );
    feet_match_metres(&stations(m), &stations(f), &TRAJ_LENGTHS, &RATES, "survey");

    let m = json(&["compass", &log, "--format", "json", "-q"]);
    let f = json(&["compass", &log, "--format", "json", "-q", "--length-unit", "ft"]);
    feet_match_metres(&stations(&m), &stations(&f), &["md"], &[], "compass");

    let m = json(&["compare", &st, &run2, "--format", "json", "-q"]);
    let f = json(&["compare", &st, &run2, "--format", "json", "-q", "--length-unit", "ft"]);
    feet_match_metres(
        &stations(&m),
        &stations(&f),
        &["md", "md_b", "d_north", "d_east", "d_tvd", "d_horizontal"],
        &[],
        "compare",
    );
    assert_eq!(m["verdict"], f["verdict"]);

    // A tie-in is read in the listing's unit: the same point in feet gives the same well.
    let tie_m = "1500,35.10,79.08,1369.24,206.00,434.38";
    let tie_ft: Vec<String> = tie_m
        .split(',')
        .enumerate()
        .map(|(k, x)| {
            let x: f64 = x.parse().unwrap();
            if k == 1 || k == 2 {
                x.to_string()
            } else {
                (x / FT).to_string()
            }
        })
        .collect();
    let deep = path("data/tie-on.stations.csv");
    let m = json(&["trajectory", &deep, "--tie-in", tie_m, "--format", "json", "-q"]);
    let f = json(&[
        "trajectory",
        &deep,
        "--tie-in",
        &tie_ft.join(","),
        "--length-unit",
        "ft",
        "--format",
        "json",
        "-q",
    ]);
    feet_match_metres(&stations(&m), &stations(&f), &TRAJ_LENGTHS, &RATES, "trajectory tied");
}

#[test]
fn grid_azimuths_are_true_less_the_convergence_with_the_offsets_turned() {
    let log = path("data/demo-point.csv");
    let st = path("data/demo-point.stations.csv");
    let c_deg = 2.75f64;
    let (s, k) = c_deg.to_radians().sin_cos();
    let g = c_deg.to_string();
    let grid = ["--north", "grid", "--grid-convergence-deg", g.as_str()];
    let wrap = |a: f64| a.rem_euclid(360.0);
    for (what, t, gd) in [
        (
            "trajectory",
            json(&["trajectory", &st, "--format", "json", "-q"]),
            json(&[&["trajectory", st.as_str(), "--format", "json", "-q"][..], &grid].concat()),
        ),
        (
            "survey",
            json(&["survey", &log, "--format", "json", "-q"])["surveys"][0].clone(),
            json(&[&["survey", log.as_str(), "--format", "json", "-q"][..], &grid].concat())["surveys"][0].clone(),
        ),
    ] {
        assert_eq!(
            (t["north_reference"].as_str(), gd["north_reference"].as_str()),
            (Some("true"), Some("grid"))
        );
        close(at(&gd, "grid_convergence_deg"), c_deg, 1e-12, what);
        let (ts, gs) = (t["stations"].as_array().unwrap(), gd["stations"].as_array().unwrap());
        for (a, b) in ts.iter().zip(gs) {
            // Azimuths compared on the circle (a vertical station has none).
            if let (Some(x), Some(y)) = (a["azimuth_deg"].as_f64(), b["azimuth_deg"].as_f64()) {
                let d = wrap(x - c_deg - y + 180.0) - 180.0;
                assert!(d.abs() < 1e-9, "{what}: {a} / {b}");
            }
            assert_eq!(a["azimuth_deg"].is_null(), b["azimuth_deg"].is_null(), "{what}");
            let (n, e) = (at(a, "north_m"), at(a, "east_m"));
            close(at(b, "north_m"), n * k + e * s, 1e-9, what);
            close(at(b, "east_m"), e * k - n * s, 1e-9, what);
            close(at(b, "tvd_m"), at(a, "tvd_m"), 1e-12, what);
            close(at(b, "closure_m"), at(a, "closure_m"), 1e-9, what);
            close(
                at(b, "vsec_m"),
                at(a, "vsec_m"),
                1e-9,
                &format!("{what}: the section is one plane"),
            );
        }
    }
    let t = json(&["compass", &log, "--format", "json", "-q"]);
    let gd = json(&[&["compass", log.as_str(), "--format", "json", "-q"][..], &grid].concat());
    for (a, b) in t["stations"]
        .as_array()
        .unwrap()
        .iter()
        .zip(gd["stations"].as_array().unwrap())
    {
        for key in ["azimuth_deg", "heading_deg"] {
            if let (Some(x), Some(y)) = (a[key].as_f64(), b[key].as_f64()) {
                let d = wrap(x - c_deg - y + 180.0) - 180.0;
                assert!(d.abs() < 1e-9, "compass {key}: {x} / {y}");
            }
        }
        assert_eq!(a["toolface_deg"], b["toolface_deg"], "the toolface is not an azimuth");
    }
}

#[test]
fn survey_tvdss_is_tvd_less_the_datum_elevation_named() {
    let log = path("data/demo-point.csv");
    let d = json(&[
        "survey",
        &log,
        "--datum-elevation-m",
        "32.5",
        "--depth-reference",
        "RKB",
        "--format",
        "json",
        "-q",
    ]);
    let s = &d["surveys"][0];
    assert_eq!(
        (s["depth_reference"].as_str(), s["datum_elevation_m"].as_f64()),
        (Some("RKB"), Some(32.5))
    );
    for st in s["stations"].as_array().unwrap() {
        close(at(st, "tvdss_m"), at(st, "tvd_m") - 32.5, 1e-12, "tvdss");
    }
    let plain = json(&["survey", &log, "--format", "json", "-q"]);
    assert!(plain["surveys"][0]["stations"][0].get("tvdss_m").is_none());
    assert!(plain["surveys"][0]["datum_elevation_m"].is_null());
}

#[test]
fn a_compass_csv_chains_into_trajectory_budget_and_compare_without_the_latitude() {
    let dir = tempfile::tempdir().unwrap();
    let st = dir.path().join("st.csv");
    let grid_st = dir.path().join("grid.csv");
    let log = path("data/demo-point.csv");
    let (st_s, grid_s) = (st.to_str().unwrap(), grid_st.to_str().unwrap());
    bin()
        .args(["compass", &log, "--format", "csv", "-q", "-o", st_s])
        .assert()
        .success();
    bin()
        .args(["compass", &log, "--format", "csv", "-q", "-o", grid_s])
        .args(["--north", "grid", "--longitude-deg", "5.3"])
        .assert()
        .success();
    let text = std::fs::read_to_string(&st).unwrap();
    assert!(text.starts_with("# latitude_deg = 61.2\n"), "{text}");
    // budget needs the latitude for the gyro terms: it is in the CSV.
    let b = json(&["budget", "--stations", st_s, "--format", "json", "-q"]);
    assert!(b["stations"].as_array().is_some_and(|s| !s.is_empty()), "{b}");
    // The grid listing reads back as true north: its trajectory is the true listing's.
    let t = json(&["trajectory", st_s, "--format", "json", "-q"]);
    let g = json(&["trajectory", grid_s, "--format", "json", "-q"]);
    for (a, b) in t["stations"]
        .as_array()
        .unwrap()
        .iter()
        .zip(g["stations"].as_array().unwrap())
    {
        for key in ["north_m", "east_m", "tvd_m"] {
            close(at(b, key), at(a, key), 1e-9, key);
        }
    }
    // compare takes either, and the two agree station for station.
    let c = json(&["compare", st_s, grid_s, "--format", "json", "-q"]);
    assert_eq!(c["verdict"], "pass", "{c}");
    assert!(at(&c, "max_abs_d_azimuth_deg") < 1e-9, "{c}");
}

#[test]
fn compare_strict_exits_1_unless_the_verdict_is_pass_and_writes_the_output_first() {
    let a = path("data/demo-point.stations.csv");
    let b = path("data/demo-point-run2.csv");
    // The demo's second run misses the azimuth tolerance at one station.
    let lenient = json(&["compare", &a, &b, "--format", "json", "-q"]);
    assert_eq!(lenient["verdict"], "fail");
    let out = bin()
        .args(["compare", &a, &b, "--format", "json", "-q", "--strict"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["verdict"], "fail");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--strict: verdict fail"));
    // The same survey against itself passes, and --strict says nothing.
    let out = bin()
        .args(["compare", &a, &a, "--format", "json", "-q", "--strict"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}
