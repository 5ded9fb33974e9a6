//! `gyrosurvey survey` and `compass` on real files through the real binary: the bundled
//! demo against its truth, the output forms, batches, and failures that write nothing.

use std::path::Path;

mod common;
use common::{bin, json, root};

/// The truth file: (md_m, inclination_deg, azimuth_deg, heading_deg) per station.
fn truth(path: &Path) -> Vec<(f64, f64, f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (md, inc, az, hd) = (
        col("md_m"),
        col("inclination_deg"),
        col("azimuth_deg"),
        col("heading_deg"),
    );
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
            (v[md], v[inc], v[az], v[hd])
        })
        .collect()
}

fn angle_diff(a: f64, b: f64) -> f64 {
    (a - b + 540.0) % 360.0 - 180.0
}

#[test]
fn demo_survey_recovers_its_truth() {
    let demo = root().join("data/demo-point.csv");
    let doc = json(&["survey", demo.to_str().unwrap(), "--format", "json", "-q"]);
    let s = &doc["surveys"][0];
    let st = s["stations"].as_array().unwrap();
    let t = truth(&root().join("data/demo-point.truth.csv"));
    assert_eq!(st.len(), t.len());
    for (s, &(md, inc, az, heading)) in st.iter().zip(&t) {
        assert!((s["md_m"].as_f64().unwrap() - md).abs() < 0.01);
        let si = s["sigma_inclination_deg"].as_f64().unwrap();
        assert!((s["inclination_deg"].as_f64().unwrap() - inc).abs() < 3.0 * si, "{s}");
        match s["azimuth_deg"].as_f64() {
            Some(a) => {
                let sa = s["sigma_azimuth_deg"].as_f64().unwrap();
                assert!(angle_diff(a, az).abs() < 3.0 * sa, "station {s}: truth azimuth {az}");
            }
            None => {
                let h = s["heading_deg"].as_f64().unwrap();
                let sh = s["sigma_heading_deg"].as_f64().unwrap();
                assert!(
                    angle_diff(h, heading).abs() < 3.0 * sh,
                    "station {s}: truth heading {heading}"
                );
            }
        }
        assert_eq!(s["qc"].as_array().unwrap().len(), 0, "{s}");
        for key in ["north_m", "east_m", "tvd_m", "dls_deg_30m", "vsec_m"] {
            assert!(s[key].is_number(), "{key} in {s}");
        }
    }
    assert_eq!(s["qc_summary"]["passed"].as_u64(), Some(t.len() as u64));
    // TVD at TD against minimum curvature of the true stations (the trajectory command).
    let plan = root().join("data/demo-point.stations.csv");
    let traj = json(&["trajectory", plan.to_str().unwrap(), "--format", "json"]);
    let tvd_true = traj["stations"].as_array().unwrap().last().unwrap()["tvd_m"]
        .as_f64()
        .unwrap();
    let tvd = st.last().unwrap()["tvd_m"].as_f64().unwrap();
    // The bound from the predicted inclination sigmas: a course of length dMD at
    // inclination theta moves TVD by dMD sin(theta) dtheta; 3 sigma on every course, all
    // of one sign (the accelerometer errors that dominate are survey-constant).
    let mut bound = 0.0;
    let mut md_prev = 0.0;
    for s in st {
        let md = s["md_m"].as_f64().unwrap();
        let inc = s["inclination_deg"].as_f64().unwrap().to_radians();
        let si = s["sigma_inclination_deg"].as_f64().unwrap().to_radians();
        bound += (md - md_prev) * inc.sin() * 3.0 * si;
        md_prev = md;
    }
    assert!(bound < 0.5, "the bound {bound} m is not a useful check");
    assert!(
        (tvd - tvd_true).abs() < bound,
        "TVD at TD {tvd} vs {tvd_true} (bound {bound} m)"
    );
}

#[test]
fn table_shows_stations_trajectory_and_qc() {
    let demo = root().join("data/demo-point.csv");
    let out = bin().args(["survey", demo.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for want in [
        "md_m",
        "inc_deg",
        "azi_deg",
        "tvd_m",
        "dls_deg_30m",
        "QC:",
        "Closure at MD",
    ] {
        assert!(text.contains(want), "missing {want} in\n{text}");
    }
}

#[test]
fn several_logs_in_one_call_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let demo = root().join("data/demo-point.csv");
    let second = dir.path().join("second.csv");
    std::fs::copy(&demo, &second).unwrap();
    let out_csv = dir.path().join("out.csv");
    bin()
        .args([
            "survey",
            demo.to_str().unwrap(),
            second.to_str().unwrap(),
            "--format",
            "csv",
            "-o",
        ])
        .arg(&out_csv)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out_csv).unwrap();
    // The first log's metadata and the listing's conventions open the CSV.
    assert!(text.starts_with("# latitude_deg = 61.2\n"), "{text}");
    assert!(
        text.contains("\n# length_unit = m\n# north_reference = true\n"),
        "{text}"
    );
    let mut lines = text.lines().skip_while(|l| l.starts_with('#'));
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("file,station,md_m,inclination_deg,azimuth_deg"),
        "{header}"
    );
    assert!(
        header.ends_with(
            "north_m,east_m,tvd_m,dls_deg_30m,build_deg_30m,turn_deg_30m,vsec_m,closure_m,closure_direction_deg,azimuth_source"
        ),
        "{header}"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 52);
    // Both logs are the same data: the same answers, in input order.
    assert!(rows[0].contains("demo-point.csv") && rows[26].contains("second.csv"));
    let strip = |r: &str| r.split_once(',').unwrap().1.to_string();
    assert_eq!(strip(rows[3]), strip(rows[29]));
}

#[test]
fn one_bad_log_fails_the_batch_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "t_s,gyro_dph,ax_g,ay_g,az_g\n0,1,0,0,1\n1,x,0,0,1\n").unwrap();
    let out = dir.path().join("out.json");
    let demo = root().join("data/demo-point.csv");
    let r = bin()
        .args([
            "survey",
            demo.to_str().unwrap(),
            bad.to_str().unwrap(),
            "--format",
            "json",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("bad.csv:3:2") && err.contains("`x`"), "{err}");
    assert!(!err.contains("panicked"));
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "a temporary file was left"
    );
}

#[test]
fn output_never_replaces_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    std::fs::copy(root().join("data/demo-point.csv"), &log).unwrap();
    let before = std::fs::read(&log).unwrap();
    let r = bin()
        .args(["survey", log.to_str().unwrap(), "-o", log.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("it is a log of this command"));
    assert_eq!(std::fs::read(&log).unwrap(), before);
}

#[test]
fn compass_json_has_the_documented_keys() {
    let demo = root().join("data/demo-point.csv");
    let doc = json(&[
        "compass",
        demo.to_str().unwrap(),
        "--format",
        "json",
        "--method",
        "closed",
    ]);
    assert_eq!(doc["method"], "closed");
    assert!((doc["latitude_deg"].as_f64().unwrap() - 61.2).abs() < 1e-9);
    let s = &doc["stations"][10];
    for key in [
        "station",
        "md_m",
        "inclination_deg",
        "azimuth_deg",
        "toolface_deg",
        "heading_deg",
        "wx1_dph",
        "wx2_dph",
        "bias_dph",
        "drift_dph_per_h",
        "earth_rate_dph",
        "earth_rate_expected_dph",
        "gravity_g",
        "sigma_azimuth_deg",
        "sigma_inclination_deg",
        "qc",
    ] {
        assert!(s.get(key).is_some(), "missing {key}");
    }
    assert!(["eq5", "eq7"].contains(&s["formula"].as_str().unwrap()));
}

#[test]
fn compass_without_latitude_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nolat.positions.csv");
    let text = std::fs::read_to_string(root().join("data/paper/paper-table.positions.csv")).unwrap();
    std::fs::write(&p, text.replace("# latitude_deg = 60.0\n", "")).unwrap();
    let r = bin().args(["compass", p.to_str().unwrap()]).output().unwrap();
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("latitude"));
    // --latitude supplies it.
    bin()
        .args(["compass", p.to_str().unwrap(), "--latitude", "60"])
        .assert()
        .success();
}

#[test]
fn compass_csv_feeds_trajectory() {
    // The stations `compass` writes (vertical ones without azimuth) are a stations file.
    let dir = tempfile::tempdir().unwrap();
    let demo = root().join("data/demo-point.csv");
    let st = dir.path().join("demo.stations.csv");
    bin()
        .args(["compass", demo.to_str().unwrap(), "--format", "csv", "-o"])
        .arg(&st)
        .assert()
        .success();
    let traj = json(&["trajectory", st.to_str().unwrap(), "--format", "json"]);
    let survey = json(&["survey", demo.to_str().unwrap(), "--format", "json"]);
    let a = traj["stations"].as_array().unwrap();
    let b = survey["surveys"][0]["stations"].as_array().unwrap();
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        for key in ["north_m", "east_m", "tvd_m"] {
            assert!(
                (x[key].as_f64().unwrap() - y[key].as_f64().unwrap()).abs() < 1e-3,
                "{key}: {x} vs {y}"
            );
        }
    }
}

/// `survey --tie-in` lists the tie-in as the first row of every form, marked, with the
/// stations after it as without a tie-in at the origin; the six-number form carries its own
/// direction, the four-number form takes the first solved station's.
#[test]
fn survey_lists_the_tie_in_first() {
    let demo = root().join("data/demo-point.csv");
    let demo = demo.to_str().unwrap();
    let free = json(&["survey", demo, "--format", "json", "-q"]);
    let tied = json(&["survey", demo, "--format", "json", "-q", "--tie-in", "0,0,0,0,0,0"]);
    let (f, t) = (
        free["surveys"][0]["stations"].as_array().unwrap(),
        tied["surveys"][0]["stations"].as_array().unwrap(),
    );
    assert_eq!(t.len(), f.len() + 1);
    assert_eq!(t[0]["tie_in"], true);
    for k in ["md_m", "inclination_deg", "north_m", "east_m", "tvd_m", "dls_deg_30m"] {
        assert_eq!(t[0][k].as_f64(), Some(0.0), "{k}: {}", t[0]);
    }
    assert!(t[0].get("station").is_none(), "the tie-in is not a station: {}", t[0]);
    // A vertical tie-on at MD 0 at the origin is what the tool assumes without one.
    for (a, b) in f.iter().zip(&t[1..]) {
        for k in ["north_m", "east_m", "tvd_m"] {
            assert!((a[k].as_f64().unwrap() - b[k].as_f64().unwrap()).abs() < 1e-9, "{k}");
        }
    }
    // The vertical section on the closure direction at TD, stated; the stations' closure.
    let s0 = &free["surveys"][0];
    assert_eq!(s0["vs_azimuth_source"], "closure at TD");
    let td = f.last().unwrap();
    let closure = td["north_m"].as_f64().unwrap().hypot(td["east_m"].as_f64().unwrap());
    assert!((td["closure_m"].as_f64().unwrap() - closure).abs() < 1e-9);
    assert!((td["vsec_m"].as_f64().unwrap() - closure).abs() < 1e-6);
    assert!((s0["vs_azimuth_deg"].as_f64().unwrap() - td["closure_direction_deg"].as_f64().unwrap()).abs() < 1e-9);
    assert_eq!(t[0]["azimuth_source"], "tie-in");
    assert!(f
        .iter()
        .all(|r| r["azimuth_source"] == "measured" || r["azimuth_source"] == "borrowed"));
    let four = json(&["survey", demo, "--format", "json", "-q", "--tie-in", "0,0,0,0"]);
    let row = &four["surveys"][0]["stations"][0];
    assert_eq!(row["tie_in"], true);
    assert_eq!(row["inclination_deg"], f[0]["inclination_deg"]);
    let csv = common::stdout(&["survey", demo, "--format", "csv", "-q", "--tie-in", "0,0,0,0,0,0"]);
    let mut lines = csv.lines().skip_while(|l| l.starts_with('#'));
    assert!(lines.next().unwrap().ends_with(",tie_in"));
    assert!(lines.next().unwrap().ends_with(",true"));
    assert!(lines.all(|l| l.ends_with(",false")));
    let table = common::stdout(&["survey", demo, "-q", "--tie-in", "0,0,0,0,0,0"]);
    assert!(
        table.lines().nth(3).unwrap().trim_start().starts_with("tie-in"),
        "{table}"
    );
}
