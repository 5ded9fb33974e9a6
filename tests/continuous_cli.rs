//! `gyrosurvey continuous` and `simulate continuous` through the real binary, the golden
//! continuous log (`tests/data/continuous/`, made by `simulate continuous` with the command
//! in its README) against its truth, and `survey` taking the continuous path.

mod common;

use common::{bin, json, root};
use serde_json::Value;
use std::path::Path;

/// The truth file of `simulate continuous`: `md_m -> (inclination_deg, azimuth_deg)`.
fn truth(path: &Path) -> Vec<(f64, f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("md_m"))
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], v[1], v[2])
        })
        .collect()
}

fn truth_at(t: &[(f64, f64, f64)], md: f64) -> (f64, f64) {
    let r = t
        .iter()
        .find(|r| (r.0 - md).abs() < 1e-6)
        .unwrap_or_else(|| panic!("no truth at {md}"));
    (r.1, r.2)
}

fn angle_diff_deg(a: f64, b: f64) -> f64 {
    (a - b + 540.0).rem_euclid(360.0) - 180.0
}

/// Every station within `k` predicted sigmas of the truth; returns the station count.
fn check_against_truth(doc: &Value, t: &[(f64, f64, f64)], k: f64) -> usize {
    let stations = doc["stations"].as_array().unwrap();
    for s in stations {
        let md = s["md_m"].as_f64().unwrap();
        let (inc, az) = truth_at(t, md);
        let e_az = angle_diff_deg(s["azimuth_deg"].as_f64().unwrap(), az);
        let e_inc = s["inclination_deg"].as_f64().unwrap() - inc;
        let (sa, si) = (
            s["sigma_azimuth_deg"].as_f64().unwrap(),
            s["sigma_inclination_deg"].as_f64().unwrap(),
        );
        assert!(e_az.abs() < k * sa, "md {md}: azimuth error {e_az} deg, sigma {sa}");
        assert!(
            e_inc.abs() < k * si.max(1e-3),
            "md {md}: inclination error {e_inc} deg, sigma {si}"
        );
    }
    stations.len()
}

#[test]
fn golden_log_gives_its_truth() {
    let dir = root().join("tests/data/continuous");
    let log = dir.join("golden.csv");
    let t = truth(&dir.join("golden.truth.csv"));
    let doc = json(&[
        "continuous",
        log.to_str().unwrap(),
        "--step-m",
        "5",
        "--format",
        "json",
        "-q",
    ]);
    assert_eq!(doc["latitude_deg"].as_f64(), Some(55.5));
    assert_eq!(check_against_truth(&doc, &t, 3.0), 13);
    // The closure on the end station: still within sigma (with stations of 10 s a position
    // it need not be closer: tests/continuous_round_trip.rs proves it on a known drift).
    let closed = json(&[
        "continuous",
        log.to_str().unwrap(),
        "--step-m",
        "5",
        "--closure",
        "--format",
        "json",
        "-q",
    ]);
    check_against_truth(&closed, &t, 3.0);
    // The closure's drift figure and what it corrected are in the JSON, not only on stderr
    // (issue #13 item 7); a run without --closure has none.
    let c = &closed["drift_closures"][0];
    assert_eq!(c["md_m"].as_f64(), closed["stations"][12]["md_m"].as_f64());
    assert!(c["mismatch_deg"].as_f64().unwrap().abs() < 5.0 && c["drift_dph"].as_f64().unwrap().is_finite());
    assert!(c["corrected"].as_str().unwrap().contains("depth stations"));
    assert!(doc.get("drift_closures").is_none());
    assert!(closed["stations"][12]["qc"]
        .as_array()
        .unwrap()
        .iter()
        .any(|q| q == "closure"));
}

#[test]
fn simulated_run_csv_feeds_trajectory_and_survey_detects_it() {
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("run.csv");
    let truth_path = tmp.path().join("run.truth.csv");
    let profile = root().join("data/vystrinskoye.profile.csv");
    bin()
        .args([
            "simulate",
            "continuous",
            "--profile",
            profile.to_str().unwrap(),
            "--latitude",
            "61",
        ])
        .args([
            "-o",
            log.to_str().unwrap(),
            "--truth",
            truth_path.to_str().unwrap(),
            "--rate",
            "20",
            "-q",
        ])
        .assert()
        .success();
    let head = std::fs::read_to_string(&log).unwrap();
    assert!(head.contains("# mode = continuous"));
    let t = truth(&truth_path);
    let doc = json(&["continuous", log.to_str().unwrap(), "--format", "json", "-q"]);
    assert_eq!(check_against_truth(&doc, &t, 3.0), 70);

    let stations = tmp.path().join("run.stations.csv");
    bin()
        .args([
            "continuous",
            log.to_str().unwrap(),
            "--format",
            "csv",
            "-q",
            "-o",
            stations.to_str().unwrap(),
        ])
        .assert()
        .success();
    let traj = json(&["trajectory", stations.to_str().unwrap(), "--format", "json"]);
    let last = traj["stations"].as_array().unwrap().last().unwrap().clone();
    assert_eq!(last["md_m"].as_f64(), Some(690.0));

    let survey = json(&["survey", log.to_str().unwrap(), "--format", "json", "-q"]);
    let s = &survey["surveys"][0];
    assert_eq!(s["stations"].as_array().unwrap().len(), 70);
    let (n, e) = (
        s["stations"][69]["north_m"].as_f64().unwrap(),
        s["stations"][69]["east_m"].as_f64().unwrap(),
    );
    assert!(
        (n - last["north_m"].as_f64().unwrap()).abs() < 1e-3 && (e - last["east_m"].as_f64().unwrap()).abs() < 1e-3
    );
    assert!(!String::from_utf8(
        bin()
            .args(["survey", log.to_str().unwrap(), "--format", "csv", "-q"])
            .output()
            .unwrap()
            .stdout
    )
    .unwrap()
    .to_lowercase()
    .contains("nan"));
}

#[test]
fn a_run_without_a_start_station_needs_an_initial_azimuth() {
    let tmp = tempfile::tempdir().unwrap();
    let src = std::fs::read_to_string(root().join("tests/data/continuous/golden.csv")).unwrap();
    // Keep the metadata, the header and the run only (t >= 74 s: after the start station).
    let kept: String = src
        .lines()
        .filter(|l| {
            l.starts_with('#')
                || l.starts_with("t_s")
                || l.split(',')
                    .next()
                    .and_then(|t| t.parse::<f64>().ok())
                    .is_some_and(|t| t >= 74.0)
        })
        .map(|l| format!("{l}\n"))
        .collect();
    let log = tmp.path().join("run-only.csv");
    std::fs::write(&log, kept).unwrap();
    let out = bin()
        .args(["continuous", log.to_str().unwrap(), "-q"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no start station") && err.contains("run-only.csv"),
        "{err}"
    );
    let doc = json(&[
        "continuous",
        log.to_str().unwrap(),
        "--initial-azimuth",
        "300",
        "--format",
        "json",
        "-q",
    ]);
    let first = &doc["stations"][0];
    assert_eq!(first["azimuth_deg"].as_f64(), Some(300.0));
    assert!(doc["stations"].as_array().unwrap().len() >= 6);
}

#[test]
fn bad_arguments_are_refused() {
    let log = root().join("tests/data/continuous/golden.csv");
    let out = bin()
        .args(["continuous", log.to_str().unwrap(), "--step-m", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--step-m"));
    let out = bin()
        .args(["continuous", log.to_str().unwrap(), "-o", log.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn mid_run_stations_are_rows_of_their_own() {
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("run.csv");
    let truth_path = tmp.path().join("run.truth.csv");
    let profile = root().join("data/vystrinskoye.profile.csv");
    let sim = |at: &str| {
        bin()
            .args(["simulate", "continuous", "--profile", profile.to_str().unwrap()])
            .args(["--latitude", "61", "--rate", "20", "-q", "--station-at", at])
            .args(["-o", log.to_str().unwrap(), "--truth", truth_path.to_str().unwrap()])
            .assert()
    };
    sim("700")
        .failure()
        .stderr(predicates::str::contains("mid-run station 1 at md 700"));
    sim("455,250").success();
    let t = truth(&truth_path);
    let doc = json(&["continuous", log.to_str().unwrap(), "--format", "json", "-q"]);
    // The grid's 70 rows; the station at 250 m takes the grid row's place, 455 m is one more.
    assert_eq!(check_against_truth(&doc, &t, 3.0), 71);
    let rows = doc["stations"].as_array().unwrap();
    let md: Vec<f64> = rows.iter().map(|s| s["md_m"].as_f64().unwrap()).collect();
    assert!(md.windows(2).all(|w| w[1] > w[0]), "{md:?}");
    let flagged: Vec<f64> = rows
        .iter()
        .filter(|s| s["qc"].as_array().unwrap().iter().any(|q| q == "point_station"))
        .map(|s| s["md_m"].as_f64().unwrap())
        .collect();
    assert_eq!(flagged, vec![md[0], 250.0, 455.0]);
    let csv = bin()
        .args(["continuous", log.to_str().unwrap(), "--format", "csv", "-q"])
        .output()
        .unwrap();
    assert!(!String::from_utf8(csv.stdout).unwrap().to_lowercase().contains("nan"));
}

#[test]
fn point_station_rows_are_not_qc_failures() {
    // `point_station` marks a row; the survey's QC summary must not count it as failed.
    let golden = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/continuous/golden.csv");
    let out = assert_cmd::Command::cargo_bin("gyrosurvey")
        .unwrap()
        .args(["survey", golden.to_str().unwrap(), "--format", "json", "-q"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &doc["surveys"][0];
    let marked = s["stations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["qc"].to_string().contains("point_station"))
        .count();
    assert!(marked >= 2, "{s}");
    assert!(
        s["qc_summary"]["failed"].get("point_station").is_none(),
        "{}",
        s["qc_summary"]
    );
    assert_eq!(
        s["qc_summary"]["passed"], s["qc_summary"]["stations"],
        "{}",
        s["qc_summary"]
    );
}
