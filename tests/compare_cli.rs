//! `gyrosurvey compare A B` through the real binary, on surveys with known differences:
//! two simulated runs of one well (raw logs, their compass CSV and survey JSON), and copies
//! of a survey with offsets added (azimuth, inclination, depth), against the customary
//! tolerances and their overrides; the verdicts, the exit status, the plot, bad input.

use std::path::{Path, PathBuf};

mod common;
use common::{bin, json, root};

/// The demo well's plan: 26 stations, vertical to 300 m, 17 of them at 10 deg or more.
fn plan() -> PathBuf {
    root().join("data/demo-point.stations.csv")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A probe quiet enough for the customary 1 deg azimuth tolerance (predicted azimuth sigma
/// about 0.1 deg; the default MEMS probe's 0.4 to 0.6 deg fails it at some stations).
const QUIET_SENSOR: &str = r#"{"gyro_bias_dph": 3.0, "gyro_drift_dph_per_h": 0.2, "gyro_arw_dprh": 0.002,
 "gyro_bias_instability_dph": 0.004, "accel_bias_g": 1e-4, "accel_scale": 1e-4, "accel_noise_g_rhz": 2e-5,
 "frame_position_error_deg": 0.01, "turn_time_s": 5}"#;

/// Simulates the plan with `seed` into `dir`, returns the log.
fn simulate(dir: &Path, seed: u64, sensor: &Path) -> PathBuf {
    let log = dir.join(format!("run{seed}.csv"));
    let seed = seed.to_string();
    bin()
        .args([
            "simulate",
            "point",
            "--stations",
            s(&plan()),
            "--latitude",
            "61.2",
            "--rate",
            "5",
        ])
        .args([
            "--tau",
            "40",
            "--seed",
            &seed,
            "--sensor",
            s(sensor),
            "-q",
            "-o",
            s(&log),
        ])
        .assert()
        .success();
    log
}

/// A CSV table as header and rows (no quoting in these files); `#` lines kept apart.
struct Table {
    meta: Vec<String>,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn read(path: &Path) -> Table {
        let text = std::fs::read_to_string(path).unwrap();
        let (meta, rest): (Vec<&str>, Vec<&str>) = text.lines().partition(|l| l.starts_with('#'));
        let split = |l: &str| l.split(',').map(str::to_string).collect::<Vec<_>>();
        Table {
            meta: meta.into_iter().map(str::to_string).collect(),
            header: split(rest[0]),
            rows: rest[1..].iter().map(|l| split(l)).collect(),
        }
    }

    fn col(&self, name: &str) -> usize {
        self.header.iter().position(|h| h == name).unwrap()
    }

    fn num(&self, row: usize, name: &str) -> Option<f64> {
        self.rows[row][self.col(name)].parse().ok()
    }

    /// Adds `by(row)` to column `name` in every row where it holds a number.
    fn add(&mut self, name: &str, by: impl Fn(usize) -> f64) {
        let c = self.col(name);
        for (r, row) in self.rows.iter_mut().enumerate() {
            if let Ok(x) = row[c].parse::<f64>() {
                row[c] = (x + by(r)).to_string();
            }
        }
    }

    /// Writes the table as `dir/name` and returns that path.
    fn written(&self, dir: &Path, name: &str) -> PathBuf {
        let path = dir.join(name);
        let mut text: String = self.meta.iter().map(|m| format!("{m}\n")).collect();
        text.push_str(&format!("{}\n", self.header.join(",")));
        for r in &self.rows {
            text.push_str(&format!("{}\n", r.join(",")));
        }
        std::fs::write(&path, text).unwrap();
        path
    }
}

/// `compare A B ARGS --format json`.
fn compare(a: &Path, b: &Path, args: &[&str]) -> serde_json::Value {
    let mut all = vec!["compare", s(a), s(b), "--format", "json", "-q"];
    all.extend_from_slice(args);
    json(&all)
}

fn stations(doc: &serde_json::Value) -> &Vec<serde_json::Value> {
    doc["stations"].as_array().unwrap()
}

/// Depths of the stations whose verdict is `fail`.
fn failing(doc: &serde_json::Value) -> Vec<f64> {
    stations(doc)
        .iter()
        .filter(|s| s["verdict"] == "fail")
        .map(|s| s["md_m"].as_f64().unwrap())
        .collect()
}

#[test]
fn two_simulated_runs_of_one_well_pass_within_their_predicted_sigmas() {
    let dir = tempfile::tempdir().unwrap();
    let sensor = dir.path().join("quiet.sensor.json");
    std::fs::write(&sensor, QUIET_SENSOR).unwrap();
    let (a, b) = (simulate(dir.path(), 1, &sensor), simulate(dir.path(), 2, &sensor));
    let doc = compare(&a, &b, &["--sensor", s(&sensor)]);
    assert_eq!(doc["verdict"], "pass", "{doc:#}");
    assert_eq!(doc["compared"], 26);
    assert_eq!(doc["failed"], 0);
    // Every difference against each run's own predicted sigmas (compass): within 4
    // combined sigmas, and the differences are not all zero (the two runs are two).
    let sig = |log: &Path| compass_sigmas(log, &sensor);
    let (sa, sb) = (sig(&a), sig(&b));
    let mut largest_z: f64 = 0.0;
    for (k, st) in stations(&doc).iter().enumerate() {
        let d_inc = st["d_inclination_deg"].as_f64().unwrap();
        let tol_inc = 4.0 * sa[k].0.hypot(sb[k].0);
        assert!(d_inc.abs() < tol_inc, "inclination {st}");
        if let (Some(d), Some(x), Some(y)) = (st["d_azimuth_deg"].as_f64(), sa[k].1, sb[k].1) {
            let z = d / x.hypot(y);
            assert!(z.abs() < 4.0, "azimuth {st}: {z} sigma");
            largest_z = largest_z.max(z.abs());
        }
    }
    assert!(largest_z > 0.3, "the runs look identical: {largest_z}");
    // Their compass CSV and survey JSON give the same comparison as the raw logs.
    let csv = dir.path().join("a.stations.csv");
    bin()
        .args(["compass", s(&a), "--format", "csv", "-q", "-o", s(&csv)])
        .assert()
        .success();
    let sj = dir.path().join("b.survey.json");
    bin()
        .args(["survey", s(&b), "--format", "json", "-q", "-o", s(&sj)])
        .assert()
        .success();
    let again = compare(&csv, &sj, &[]);
    assert_eq!(again["a"]["kind"], "stations");
    assert_eq!(again["b"]["kind"], "json");
    for (x, y) in stations(&doc).iter().zip(stations(&again)) {
        for key in ["d_inclination_deg", "d_azimuth_deg", "d_north_m", "d_tvd_m"] {
            let (p, q) = (x[key].as_f64(), y[key].as_f64());
            assert_eq!(p.is_some(), q.is_some(), "{key}: {x} {y}");
            assert!((p.unwrap_or(0.0) - q.unwrap_or(0.0)).abs() < 1e-9, "{key}: {x} {y}");
        }
    }
}

/// Per station: (sigma_inclination_deg, sigma_azimuth_deg) from `compass`.
fn compass_sigmas(log: &Path, sensor: &Path) -> Vec<(f64, Option<f64>)> {
    let doc = json(&["compass", s(log), "--sensor", s(sensor), "--format", "json", "-q"]);
    stations(&doc)
        .iter()
        .map(|st| {
            (
                st["sigma_inclination_deg"].as_f64().unwrap(),
                st["sigma_azimuth_deg"].as_f64(),
            )
        })
        .collect()
}

#[test]
fn an_azimuth_offset_of_2_deg_above_10_deg_fails_exactly_there() {
    let dir = tempfile::tempdir().unwrap();
    let sensor = root().join("data/demo-point.sensor.json");
    let log = simulate(dir.path(), 3, &sensor);
    let a = dir.path().join("a.stations.csv");
    bin()
        .args(["compass", s(&log), "--format", "csv", "-q", "-o", s(&a)])
        .assert()
        .success();
    let mut t = Table::read(&a);
    let above: Vec<usize> = (0..t.rows.len())
        .filter(|&r| t.num(r, "inclination_deg").unwrap() > 10.0)
        .collect();
    let offset: Vec<f64> = above.iter().map(|&r| t.num(r, "md_m").unwrap()).collect();
    assert_eq!(offset.len(), 17);
    t.add("azimuth_deg", |r| if above.contains(&r) { 2.0 } else { 0.0 });
    let b = t.written(dir.path(), "b.stations.csv");
    let doc = compare(&a, &b, &[]);
    assert_eq!(doc["verdict"], "fail");
    assert_eq!(failing(&doc), offset);
    assert_eq!(doc["failed_azimuth"], 17);
    assert_eq!(doc["failed_inclination"], 0);
    for st in stations(&doc) {
        let md = st["md_m"].as_f64().unwrap();
        let want = if offset.contains(&md) { 2.0 } else { 0.0 };
        if let Some(d) = st["d_azimuth_deg"].as_f64() {
            assert!((d - want).abs() < 1e-9, "{st}");
            assert_eq!(st["failed"].as_array().unwrap().len(), usize::from(want > 0.0), "{st}");
        }
        assert_eq!(st["d_inclination_deg"].as_f64(), Some(0.0));
    }
    // The same offset passes under a 2.5 deg tolerance.
    let doc = compare(&a, &b, &["--azi-tol-deg", "2.5"]);
    assert_eq!(doc["verdict"], "pass");
    // The table form says so too, with exit status 0 on a failing verdict.
    let out = bin().args(["compare", s(&a), s(&b)]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("Verdict: FAIL"), "{text}");
    assert!(text.contains("FAIL azimuth"), "{text}");
}

#[test]
fn a_well_turned_by_2_deg_moves_by_the_rotation() {
    // Every azimuth + 2 deg: the whole well turns about the vertical through the origin,
    // so B's positions are A's rotated (minimum curvature commutes with the turn).
    let dir = tempfile::tempdir().unwrap();
    let mut t = Table::read(&plan());
    t.add("azimuth_deg", |_| 2.0);
    let b = t.written(dir.path(), "turned.stations.csv");
    let doc = compare(&plan(), &b, &[]);
    let traj = json(&["trajectory", s(&plan()), "--format", "json"]);
    let (sin, cos) = 2f64.to_radians().sin_cos();
    for (st, p) in stations(&doc).iter().zip(traj["stations"].as_array().unwrap()) {
        let (n, e) = (p["north_m"].as_f64().unwrap(), p["east_m"].as_f64().unwrap());
        let dn = n * cos - e * sin - n;
        let de = n * sin + e * cos - e;
        assert!((st["d_north_m"].as_f64().unwrap() - dn).abs() < 1e-3, "{st} {p}");
        assert!((st["d_east_m"].as_f64().unwrap() - de).abs() < 1e-3, "{st} {p}");
        assert!(st["d_tvd_m"].as_f64().unwrap().abs() < 1e-9, "{st}");
    }
    let last = stations(&doc).last().unwrap();
    let closure = traj["closure"]["distance_m"].as_f64().unwrap();
    let chord = 2.0 * closure * 1f64.to_radians().sin();
    assert!((last["d_horizontal_m"].as_f64().unwrap() - chord).abs() < 1e-3);
    // Below 10 deg the 2 deg pass (5 deg tolerance), above they fail; the two stations at
    // 0.25 deg and below (under --vertical-deg 0.3) are not compared for azimuth.
    assert_eq!(doc["failed_azimuth"], 17);
    assert_eq!(doc["azimuth_compared"], 24);
}

#[test]
fn fewer_than_10_common_stations_are_insufficient() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = Table::read(&plan());
    t.rows.truncate(9); // 0 to 480 m
    let b = t.written(dir.path(), "short.stations.csv");
    let doc = compare(&plan(), &b, &[]);
    assert_eq!(doc["verdict"], "insufficient");
    assert_eq!(
        (doc["compared"].as_u64(), doc["unmatched"].as_u64()),
        (Some(9), Some(17))
    );
    assert_eq!(doc["failed"], 0);
    let doc = compare(&plan(), &b, &["--min-stations", "9"]);
    assert_eq!(doc["verdict"], "pass");
    // Exit status 0, and the CSV carries the verdict in its metadata.
    let out = bin()
        .args(["compare", s(&plan()), s(&b), "--format", "csv"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("# verdict = insufficient\n"), "{text}");
    let header = text.lines().find(|l| !l.starts_with('#')).unwrap();
    assert!(header.starts_with("md_m,md_b_m,inclination_a_deg,inclination_b_deg,d_inclination_deg"));
    assert_eq!(text.lines().filter(|l| !l.starts_with('#')).count(), 10);
}

#[test]
fn inclination_tolerance_boundaries() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = Table::read(&plan());
    // Rows 10 to 15: +0.22, +0.23, -0.23 pass (a difference equal to the tolerance
    // passes); +0.24, -0.2301, +0.231 fail.
    let offsets = [0.22, 0.23, -0.23, 0.24, -0.2301, 0.231];
    t.add("inclination_deg", |r| {
        r.checked_sub(10).and_then(|k| offsets.get(k)).copied().unwrap_or(0.0)
    });
    let b = t.written(dir.path(), "inc.stations.csv");
    let doc = compare(&plan(), &b, &[]);
    let md = |r: usize| t.num(r, "md_m").unwrap();
    assert_eq!(failing(&doc), [md(13), md(14), md(15)]);
    assert_eq!(doc["failed_inclination"], 3);
    for (k, d) in offsets.iter().enumerate() {
        let st = &stations(&doc)[10 + k];
        assert!((st["d_inclination_deg"].as_f64().unwrap() - d).abs() < 1e-9, "{st}");
        assert_eq!(st["inclination_tol_deg"].as_f64(), Some(0.23));
    }
    // The tolerance is the option's: at 0.24 all pass, at 0.2305 only 0.2301 of the three.
    let doc = compare(&plan(), &b, &["--inc-tol-deg", "0.24"]);
    assert_eq!(failing(&doc), Vec::<f64>::new());
    let doc = compare(&plan(), &b, &["--inc-tol-deg", "0.2305"]);
    assert_eq!(failing(&doc), [md(13), md(15)]);
}

#[test]
fn the_azimuth_band_changes_at_the_low_inclination_limit() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = Table::read(&plan());
    // 3 deg more azimuth at 8.5 deg (row 8) and 11.5 deg (row 9) of inclination.
    t.add("azimuth_deg", |r| if r == 8 || r == 9 { 3.0 } else { 0.0 });
    let b = t.written(dir.path(), "azi.stations.csv");
    let md = |r: usize| t.num(r, "md_m").unwrap();
    let tol_at = |doc: &serde_json::Value, r: usize| stations(doc)[r]["azimuth_tol_deg"].as_f64();
    let doc = compare(&plan(), &b, &[]);
    assert_eq!(failing(&doc), [md(9)]);
    assert_eq!((tol_at(&doc, 8), tol_at(&doc, 9)), (Some(5.0), Some(1.0)));
    // Moving the limit to 11.5 deg (at or above: the tight band) changes nothing; above it,
    // both stations are in the low band.
    assert_eq!(failing(&compare(&plan(), &b, &["--low-inc-deg", "11.5"])), [md(9)]);
    let doc = compare(&plan(), &b, &["--low-inc-deg", "11.6"]);
    assert_eq!(failing(&doc), Vec::<f64>::new());
    assert_eq!(tol_at(&doc, 9), Some(5.0));
    // The low band's own tolerance.
    let doc = compare(&plan(), &b, &["--azi-tol-low-deg", "2.9"]);
    assert_eq!(failing(&doc), [md(8), md(9)]);
}

#[test]
fn depth_matching_nearest_and_interpolated() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = Table::read(&plan());
    t.add("md_m", |_| 0.3);
    let b = t.written(dir.path(), "deeper.stations.csv");
    let doc = compare(&plan(), &b, &["--match", "nearest"]);
    assert_eq!(
        (doc["compared"].as_u64(), doc["unmatched"].as_u64()),
        (Some(26), Some(0))
    );
    for st in stations(&doc) {
        let (md, md_b) = (st["md_m"].as_f64().unwrap(), st["md_b_m"].as_f64().unwrap());
        assert!((md_b - md - 0.3).abs() < 1e-9, "{st}");
        assert_eq!(st["d_inclination_deg"].as_f64(), Some(0.0));
    }
    assert_eq!(doc["verdict"], "pass");
    let doc = compare(&plan(), &b, &["--match", "nearest", "--depth-tol-m", "0.2"]);
    assert_eq!(
        (doc["compared"].as_u64(), doc["verdict"].as_str()),
        (Some(0), Some("insufficient"))
    );
    // Interpolated: B's arcs read at A's depths, 0.3 m up the arc from B's stations: the
    // differences are those of 0.3 m of each course (under 0.05 deg at <= 3 deg/30 m).
    // A's first station, 0.3 m above B's first, takes that one (within --depth-tol-m).
    let doc = compare(&plan(), &b, &[]);
    assert_eq!(doc["compared"], 26);
    for (k, st) in stations(&doc).iter().enumerate() {
        assert!(st["d_inclination_deg"].as_f64().unwrap().abs() < 0.05, "{st}");
        let shift = if k == 0 { 0.3 } else { 0.0 };
        assert!(
            (st["md_b_m"].as_f64().unwrap() - st["md_m"].as_f64().unwrap() - shift).abs() < 1e-9,
            "{st}"
        );
    }
    let doc = compare(&plan(), &b, &["--depth-tol-m", "0.2"]);
    assert_eq!(
        (doc["compared"].as_u64(), doc["unmatched"].as_u64()),
        (Some(25), Some(1))
    );
}

#[test]
fn the_plot_shows_the_differences_with_their_bands() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = Table::read(&plan());
    t.add("azimuth_deg", |r| 0.4 * (r as f64).sin());
    let b = t.written(dir.path(), "b.stations.csv");
    let svg = dir.path().join("diff.svg");
    let png = dir.path().join("diff.png");
    for p in [&svg, &png] {
        bin()
            .args(["compare", s(&plan()), s(&b), "-q", "--plot", s(p)])
            .assert()
            .success();
    }
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
    for label in [
        "inclination difference (deg)",
        "azimuth difference (deg)",
        "position difference (m)",
        "measured depth (m)",
        "tolerance",
    ] {
        assert!(text.contains(label), "{label}");
    }
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let (w, h) = (
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
    );
    assert_eq!((w, h), (1000, 1100));
    // No temporary files left beside them.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    // A plot that is neither SVG nor PNG is refused before any work.
    let out = bin()
        .args(["compare", s(&plan()), s(&b), "--plot", "x.pdf"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn bad_input_exits_1_naming_file_line_column_and_value() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = Table::read(&plan());
    t.rows[4][1] = "4.x".into();
    let b = t.written(dir.path(), "bad.stations.csv");
    let out_file = dir.path().join("out.json");
    let out = bin()
        .args(["compare", s(&plan()), s(&b), "--format", "json", "-o", s(&out_file)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    // Two metadata lines and the header: the fifth row is line 8.
    assert!(
        err.contains("bad.stations.csv:8:2 (column `inclination_deg`)") && err.contains("4.x"),
        "{err}"
    );
    assert!(!out_file.exists());
    // A JSON input that is not one of the outputs.
    let j = dir.path().join("x.json");
    std::fs::write(&j, r#"{"surveys": [{"stations": []}, {"stations": []}]}"#).unwrap();
    let out = bin().args(["compare", s(&plan()), s(&j)]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("2 surveys"));
    // A bad option value is refused before reading anything; a usage error exits 2.
    let out = bin()
        .args(["compare", s(&plan()), s(&b), "--inc-tol-deg=-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--inc-tol-deg"));
    let out = bin()
        .args(["compare", s(&plan()), s(&b), "--match", "closest"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    // The output never replaces an input.
    let out = bin()
        .args(["compare", s(&plan()), s(&b), "-o", s(&b)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
}
