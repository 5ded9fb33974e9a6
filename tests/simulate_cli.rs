//! `gyrosurvey simulate point` through the real binary: the files it writes, determinism,
//! the physics of an error-free log, and its errors.

use assert_cmd::Command;
use predicates::prelude::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

const LAT_DEG: f64 = 61.2;
/// Earth rate, deg/h (METHOD.md section 2).
const EARTH_RATE_DPH: f64 = 15.041067;

fn bin() -> Command {
    Command::cargo_bin("gyrosurvey").unwrap()
}

fn stations_file(dir: &Path) -> PathBuf {
    let p = dir.join("well.stations.csv");
    std::fs::write(
        &p,
        "md_m,inclination_deg,azimuth_deg,toolface_deg\n\
         100,0,0,30\n\
         130,0.5,75,\n\
         160,12,135,200\n\
         190,35,250,-45\n",
    )
    .unwrap();
    p
}

/// `simulate point` on the stations file, short stations, low rate.
fn simulate(dir: &Path, out: &str, extra: &[&str]) -> assert_cmd::assert::Assert {
    stations_file(dir);
    from_stations(dir, "well.stations.csv")
        .args(["--rate", "5", "--tau", "8", "--turn-time", "2", "-o", out])
        .args(extra)
        .assert()
}

/// `simulate point --stations FILE --latitude 61.2` in `dir`, defaults otherwise.
fn from_stations(dir: &Path, stations: &str) -> Command {
    let mut c = bin();
    c.current_dir(dir)
        .args(["simulate", "point", "--stations", stations, "--latitude", "61.2"]);
    c
}

/// A CSV file as its metadata (`# key = value`) and rows keyed by column name.
fn read_csv(path: &Path) -> (HashMap<String, String>, Vec<HashMap<String, f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut meta = HashMap::new();
    let mut lines = text.lines().peekable();
    while let Some(l) = lines.next_if(|l| l.starts_with('#')) {
        if let Some((k, v)) = l.trim_start_matches('#').split_once('=') {
            meta.insert(k.trim().to_string(), v.trim().to_string());
        }
    }
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(|c| c.parse::<f64>().unwrap()))
                .collect()
        })
        .collect();
    (meta, rows)
}

/// METHOD.md section 2, eq. 1 (sign-corrected), x row, deg/h; angles in degrees.
fn wx_eq1_dph(a_deg: f64, theta_deg: f64, psi_deg: f64) -> f64 {
    let (sa, ca) = a_deg.to_radians().sin_cos();
    let (st, ct) = theta_deg.to_radians().sin_cos();
    let (sp, cp) = psi_deg.to_radians().sin_cos();
    let (sf, cf) = LAT_DEG.to_radians().sin_cos();
    EARTH_RATE_DPH * (sf * st * sp - cf * (sa * cp - ca * ct * sp))
}

#[test]
fn writes_a_log_and_its_truth() {
    let dir = tempfile::tempdir().unwrap();
    simulate(dir.path(), "well.csv", &["--truth", "well.truth.csv", "-q"])
        .success()
        .stderr("");
    let log = dir.path().join("well.csv");
    let first = std::fs::read_to_string(&log).unwrap();
    assert!(first.starts_with("# gyrosurvey-log 1\n"));
    let (meta, rows) = read_csv(&log);
    assert_eq!(meta["latitude_deg"], "61.2");
    assert_eq!(meta["mode"], "point");
    assert_eq!(meta["sample_rate_hz"], "5");
    assert_eq!(meta["tau_s"], "8");
    assert_eq!(meta["probe"], "gyrosurvey simulator");
    assert_eq!(meta["seed"], "1");
    let g: f64 = meta["gravity_mps2"].parse().unwrap();
    assert!((g - 9.8201).abs() < 1e-3, "{g}");
    let want_cols = [
        "t_s",
        "depth_m",
        "frame_deg",
        "gyro_dph",
        "ax_g",
        "ay_g",
        "az_g",
        "temp_c",
    ];
    assert!(want_cols.iter().all(|c| rows[0].contains_key(*c)));

    let (tmeta, truth) = read_csv(&dir.path().join("well.truth.csv"));
    assert_eq!(tmeta["latitude_deg"], "61.2");
    assert_eq!(truth.len(), 4);
    let planned = [
        (100.0, 0.0, 0.0, Some(30.0)),
        (130.0, 0.5, 75.0, None),
        (160.0, 12.0, 135.0, Some(200.0)),
        (190.0, 35.0, 250.0, Some(315.0)),
    ];
    for (t, (md, inc, azi, tf)) in truth.iter().zip(planned) {
        assert_eq!(t["md_m"], md);
        assert!((t["inclination_deg"] - inc).abs() < 1e-9 && (t["azimuth_deg"] - azi).abs() < 1e-9);
        if let Some(tf) = tf {
            assert!((t["housing_toolface_deg"] - tf).abs() < 1e-6);
        }
        for k in 1..=5 {
            let nominal = [0.0, 90.0, 180.0, 270.0, 0.0][k - 1];
            assert!((t[&format!("frame{k}_deg")] - nominal).abs() < 0.5);
        }
        // The frame toolface is the housing's plus the frame angle of position 1.
        let psi = (t["housing_toolface_deg"] + t["frame1_deg"]).rem_euclid(360.0);
        assert!((psi - t["toolface_deg"]).abs() < 1e-5 || (psi - t["toolface_deg"]).abs() > 359.99999);
        assert!(t["t_end_s"] > t["t_start_s"]);
    }
    // One sample every 0.2 s from 0 to the end of the last station, none lost.
    let end = truth[3]["t_end_s"];
    assert_eq!(rows.len(), (end * 5.0).floor() as usize + 1);
    assert!(rows.windows(2).all(|w| (w[1]["t_s"] - w[0]["t_s"] - 0.2).abs() < 1e-9));
    assert_eq!(rows[0]["depth_m"], 100.0);
    assert_eq!(rows.last().unwrap()["depth_m"], 190.0);
}

#[test]
fn same_seed_same_bytes_other_seed_other_bytes() {
    let dir = tempfile::tempdir().unwrap();
    simulate(dir.path(), "a.csv", &["--seed", "42", "--truth", "a.truth.csv"]).success();
    simulate(dir.path(), "b.csv", &["--seed", "42", "--truth", "b.truth.csv"]).success();
    simulate(dir.path(), "c.csv", &["--seed", "43", "--truth", "c.truth.csv"]).success();
    let read = |n: &str| std::fs::read(dir.path().join(n)).unwrap();
    assert_eq!(read("a.csv"), read("b.csv"));
    assert_eq!(read("a.truth.csv"), read("b.truth.csv"));
    assert_ne!(read("a.csv"), read("c.csv"));
    assert_ne!(read("a.truth.csv"), read("c.truth.csv"));
}

#[test]
fn error_free_log_reads_the_earth_rate_of_eq1() {
    let dir = tempfile::tempdir().unwrap();
    // The sensor file zeroes some errors, the flags the rest (flags override the file).
    let sensor = dir.path().join("ideal.sensor.json");
    std::fs::write(
        &sensor,
        r#"{"gyro_bias_dph": 5.0, "gyro_bias_instability_dph": 0, "accel_scale": 0, "gyro_drift_dph_per_h": 0}"#,
    )
    .unwrap();
    let flags = [
        "--sensor",
        sensor.to_str().unwrap(),
        "--gyro-bias-dph",
        "0",
        "--gyro-arw-dprh",
        "0",
        "--accel-bias-g",
        "0",
        "--accel-noise-g-rhz",
        "0",
        "--frame-error-deg",
        "0",
        "--truth",
        "t.csv",
    ];
    simulate(dir.path(), "ideal.csv", &flags).success();
    let (_, rows) = read_csv(&dir.path().join("ideal.csv"));
    let (_, truth) = read_csv(&dir.path().join("t.csv"));
    let (tau, rest_margin, turn) = (8.0, 2.0, 2.0);
    for t in &truth {
        let mut start = t["t_start_s"] + 10.0;
        for k in 0..5 {
            let (a, b) = (start, start + tau + rest_margin);
            start = b + if k == 3 { 3.0 * turn } else { turn };
            let inside: Vec<_> = rows.iter().filter(|r| r["t_s"] >= a && r["t_s"] < b).collect();
            assert_eq!(inside.len(), 50);
            let n = inside.len() as f64;
            let mean = |c: &str| inside.iter().map(|r| r[c]).sum::<f64>() / n;
            let psi = t["housing_toolface_deg"] + [0.0, 90.0, 180.0, 270.0, 0.0][k];
            let want = wx_eq1_dph(t["azimuth_deg"], t["inclination_deg"], psi);
            // Written to 4 decimals: 5e-5 deg/h at most per sample.
            assert!(
                (mean("gyro_dph") - want).abs() < 6e-5,
                "station {} pos {}: {} vs {want}",
                t["station"],
                k + 1,
                mean("gyro_dph")
            );
            let (ax, ay, az) = (mean("ax_g"), mean("ay_g"), mean("az_g"));
            let theta = ax.hypot(ay).atan2(az).to_degrees();
            assert!((theta - t["inclination_deg"]).abs() < 1e-4, "{theta}");
            assert!(inside
                .iter()
                .all(|r| r["frame_deg"] == [0.0, 90.0, 180.0, 270.0, 0.0][k]));
        }
    }
}

#[test]
fn one_station_from_flags_jsonl_and_calibration() {
    let dir = tempfile::tempdir().unwrap();
    bin()
        .current_dir(dir.path())
        .args([
            "simulate",
            "point",
            "--md",
            "250",
            "--inclination-deg",
            "5",
            "--azimuth-deg",
            "-20",
        ])
        .args([
            "--latitude",
            "61.2",
            "--rate",
            "2",
            "--tau",
            "5",
            "-o",
            "one.jsonl",
            "-q",
        ])
        .args([
            "--gyro-g-sensitivity-dph-per-g",
            "0.5,-0.3,0.2",
            "--write-calibration",
            "probe.cal.json",
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(dir.path().join("one.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines[0]["meta"]["calibration"], "probe.cal.json");
    assert_eq!(lines[0]["meta"]["mode"], "point");
    assert!(lines[1..]
        .iter()
        .all(|o| o["depth_m"].as_f64() == Some(250.0) && o["gyro_dph"].is_number()));
    let cal: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("probe.cal.json")).unwrap()).unwrap();
    let k: Vec<f64> = cal["gyro_g_sensitivity_dph_per_g"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        k.iter().zip([0.5, -0.3, 0.2]).all(|(a, b)| (a - b).abs() < 1e-12),
        "{k:?}"
    );
}

/// Nothing but the inputs may be left in `dir` after a failed run (no output, no temp).
fn only_inputs_left(dir: &Path, inputs: &[&str]) {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut want: Vec<String> = inputs.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(names, want);
}

#[test]
fn bad_stations_file_is_an_error_naming_the_cell() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.stations.csv"),
        "md_m,inclination_deg,azimuth_deg\n0,0,0\n30,abc,0\n",
    )
    .unwrap();
    from_stations(dir.path(), "bad.stations.csv")
        .args(["-o", "out.csv", "--truth", "out.truth.csv"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "bad.stations.csv:3:2 (column `inclination_deg`)",
        ))
        .stderr(predicate::str::contains("abc"))
        .stderr(predicate::str::contains("panicked").not());
    only_inputs_left(dir.path(), &["bad.stations.csv"]);
}

#[test]
fn bad_sensor_file_and_bad_flags() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.sensor.json"), r#"{"gyro_bais_dph": 3}"#).unwrap();
    // One station, no latitude yet; `run` adds the rest of the arguments.
    let station = [
        "simulate",
        "point",
        "--md",
        "10",
        "--inclination-deg",
        "3",
        "--azimuth-deg",
        "0",
    ];
    let run = |more: &[&str]| {
        bin()
            .current_dir(dir.path())
            .args(station)
            .args(more)
            .args(["-o", "x.csv"])
            .assert()
    };
    run(&["--latitude", "61.2", "--sensor", "s.sensor.json"])
        .code(1)
        .stderr(predicate::str::contains("s.sensor.json").and(predicate::str::contains("gyro_bais_dph")));
    run(&["--latitude", "61.2", "--gyro-g-sensitivity-dph-per-g", "1,2"])
        .code(1)
        .stderr(predicate::str::contains("three numbers"));
    run(&["--latitude", "95"])
        .code(2)
        .stderr(predicate::str::contains("latitude"));
    // Usage errors exit 2: a negative noise, a missing latitude, no station at all.
    run(&["--latitude", "61.2", "--gyro-arw-dprh", "-1"]).code(2);
    run(&[]).code(2);
    bin()
        .current_dir(dir.path())
        .args(["simulate", "point", "--latitude", "61.2", "-o", "x.csv"])
        .assert()
        .code(2);
    only_inputs_left(dir.path(), &["s.sensor.json"]);
}

#[test]
fn never_overwrites_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let stations = stations_file(dir.path());
    let before = std::fs::read(&stations).unwrap();
    from_stations(dir.path(), "well.stations.csv")
        .args(["-o", "well.stations.csv"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("it is the --stations file of this command"));
    from_stations(dir.path(), "well.stations.csv")
        .args(["-o", "log.csv", "--truth", "log.csv"])
        .assert()
        .code(1);
    assert_eq!(std::fs::read(&stations).unwrap(), before);
    only_inputs_left(dir.path(), &["well.stations.csv"]);
}
