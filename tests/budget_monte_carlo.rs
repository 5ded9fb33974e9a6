//! `budget --monte-carlo` through the real binary (issue #4 item 3): the surveys go through
//! the pipeline of `survey`, the answers do not depend on whether the samples go through the
//! log text or on the thread count, and at TD the Monte Carlo spread agrees with the
//! analytic covariance of this probe's error model, in point mode and in continuous runs.
//!
//! The agreement tests (issue #4 acceptance: within 15 % at TD) use 1000 surveys: a Monte
//! Carlo sigma then strays from the true one by 2.2 % (1 sigma) by chance. The ratios run
//! 0.90-0.98 (the analytic side is a few per cent high, see docs/MONTE_CARLO.md), so the
//! band is that known bias widened by three sampling sigmas, 0.85-1.04: an analytic side
//! 10 % too low fails it. The sensor is the default MEMS probe at 10 Hz (the statistics of
//! 40 s averages do not depend on the rate; the station finder works from 5 Hz).

mod common;

use common::{bin, json};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// A 10-station well, 100 to 1000 m, building from 10 to 37 deg and turning from 60 to 87
/// deg, at 61.2 N: inclined everywhere, as a continuous run needs.
const WELL10: &str = "# latitude_deg = 61.2\nmd_m,inclination_deg,azimuth_deg\n\
    100,10,60\n200,13,63\n300,16,66\n400,19,69\n500,22,72\n600,25,75\n700,28,78\n800,31,81\n900,34,84\n1000,37,87\n";

/// Three short stations, for the slow checks (through the log, thread counts).
const WELL3: &str = "# latitude_deg = 45\nmd_m,inclination_deg,azimuth_deg\n100,20,130\n130,22,133\n160,24,136\n";

struct Files {
    _dir: tempfile::TempDir,
    path: PathBuf,
}

impl Files {
    fn new() -> Files {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().to_path_buf();
        std::fs::write(path.join("w10.stations.csv"), WELL10).unwrap();
        std::fs::write(path.join("w3.stations.csv"), WELL3).unwrap();
        // A probe with a factory g-sensitivity: the Monte Carlo calibrates it out (in
        // memory, or through the calibration file its logs name).
        std::fs::write(
            path.join("gsens5.sensor.json"),
            r#"{"gyro_g_sensitivity_dph_per_g": [0.5, -0.3, 0.2], "sample_rate_hz": 5, "turn_time_s": 5}"#,
        )
        .unwrap();
        // The default specification, written out, sampled at `rate` Hz.
        for rate in [5, 10] {
            std::fs::write(
                path.join(format!("mems{rate}.sensor.json")),
                format!(
                    r#"{{"gyro_bias_dph": 3.0, "gyro_drift_dph_per_h": 1.0, "gyro_arw_dprh": 0.01,
                       "gyro_bias_instability_dph": 0.02, "accel_bias_g": 1e-4, "accel_scale": 1e-4,
                       "accel_noise_g_rhz": 2e-5, "frame_position_error_deg": 0.05, "turn_time_s": 5,
                       "tau_s": 40, "sample_rate_hz": {rate}}}"#
                ),
            )
            .unwrap();
        }
        Files { _dir: dir, path }
    }

    fn p(&self, name: &str) -> String {
        self.path.join(name).display().to_string()
    }
}

/// `budget --monte-carlo N --stations WELL --sensor SENSOR -q` and `extra`.
fn mc_args(f: &Files, n: &str, well: &str, sensor: &str, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = ["budget", "--monte-carlo", n, "--stations"].map(String::from).to_vec();
    a.extend([f.p(well), "--sensor".into(), f.p(sensor), "-q".into()]);
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

fn strs(a: &[String]) -> Vec<&str> {
    a.iter().map(String::as_str).collect()
}

/// The TD ratios (Monte Carlo over analytic) of north, east, TVD and the ellipse axes.
fn td_ratios(doc: &Value) -> Vec<(String, f64)> {
    let td = &doc["td"];
    ["north", "east", "tvd", "ellipse_major", "ellipse_minor"]
        .iter()
        .map(|k| (k.to_string(), td[format!("ratio_{k}")].as_f64().unwrap()))
        .collect()
}

fn agreement(mode: &str) {
    let f = Files::new();
    let args = mc_args(
        &f,
        "1000",
        "w10.stations.csv",
        "mems10.sensor.json",
        &["--mode", mode, "--seed", "4", "--format", "json"],
    );
    let doc = json(&strs(&args));
    assert_eq!(doc["surveys"], 1000);
    assert_eq!(doc["td"]["surveys"], 1000, "every survey solved TD");
    let se = doc["td"]["ratio_sampling_error"].as_f64().unwrap();
    assert!((se - 1.0 / (2.0 * 999f64).sqrt()).abs() < 1e-12);
    for (what, r) in td_ratios(&doc) {
        eprintln!("{mode} TD {what}: Monte Carlo / analytic = {r:.3}");
        // The known bias (0.90-0.98) widened by 3 sampling sigmas (2.2 % each).
        assert!((0.85..1.04).contains(&r), "{mode}: {what} ratio {r} at TD");
    }
    // The bands are the errors' percentiles: ordered, and the 68 % one about one sigma wide.
    for s in doc["stations"].as_array().unwrap() {
        let g = |k: &str| s[k].as_f64().unwrap();
        assert!(g("north_lo95_m") <= g("north_lo68_m") && g("north_lo68_m") <= g("north_median_m"));
        assert!(g("north_median_m") <= g("north_hi68_m") && g("north_hi68_m") <= g("north_hi95_m"));
        assert!(g("horizontal_p68_m") <= g("horizontal_p95_m"));
        let width = g("north_hi68_m") - g("north_lo68_m");
        let sigma = g("mc_sigma_north_m");
        assert!(
            (width / (2.0 * sigma) - 1.0).abs() < 0.25,
            "68 % band {width} against sigma {sigma}"
        );
    }
}

#[test]
fn point_surveys_agree_with_the_analytic_covariance_at_td() {
    agreement("point");
}

#[test]
fn continuous_runs_agree_with_the_analytic_covariance_at_td() {
    agreement("continuous");
}

fn run_text(args: &[&str], threads: Option<&str>) -> String {
    let mut cmd = bin();
    cmd.args(args);
    if let Some(t) = threads {
        cmd.env("RAYON_NUM_THREADS", t);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn the_log_text_changes_nothing() {
    // In memory the samples are rounded as the log writer and reader would round them:
    // --through-log, which writes and re-reads every survey's log, gives the same bits.
    let f = Files::new();
    for (mode, sensor) in [("point", "mems5"), ("continuous", "mems5"), ("point", "gsens5")] {
        let sensor_file = format!("{sensor}.sensor.json");
        let base = mc_args(
            &f,
            "3",
            "w3.stations.csv",
            &sensor_file,
            &["--mode", mode, "--format", "csv"],
        );
        let base = strs(&base);
        let memory = run_text(&base, None);
        let mut through = base.to_vec();
        through.push("--through-log");
        assert_eq!(memory, run_text(&through, None), "{mode} {sensor}");
        assert!(memory.lines().filter(|l| !l.starts_with('#')).count() == 4, "{memory}");
    }
}

#[test]
fn the_answer_does_not_depend_on_the_threads() {
    let f = Files::new();
    let seeded = |seed: &str| {
        mc_args(
            &f,
            "6",
            "w3.stations.csv",
            "mems5.sensor.json",
            &["--seed", seed, "--format", "json"],
        )
    };
    let args = seeded("11");
    let args = strs(&args);
    let one = run_text(&args, Some("1"));
    assert_eq!(one, run_text(&args, Some("2")));
    // Another seed, other surveys.
    assert_ne!(one, run_text(&strs(&seeded("12")), Some("2")));
}

#[test]
fn json_and_csv_carry_the_documented_keys() {
    let f = Files::new();
    let with = |extra: &[&str]| mc_args(&f, "2", "w3.stations.csv", "mems5.sensor.json", extra);
    let doc = json(&strs(&with(&["--format", "json"])));
    for k in [
        "stations_file",
        "mode",
        "surveys",
        "seed",
        "method",
        "latitude_deg",
        "sample_rate_hz",
        "tau_s",
        "model",
    ] {
        assert!(doc.get(k).is_some(), "{k}");
    }
    let st = &doc["stations"][2];
    for k in [
        "md_m",
        "surveys",
        "azimuth_median_deg",
        "azimuth_lo68_deg",
        "azimuth_hi95_deg",
        "mc_sigma_azimuth_deg",
        "analytic_sigma_azimuth_deg",
        "inclination_median_deg",
        "north_median_m",
        "east_lo95_m",
        "tvd_hi68_m",
        "mc_sigma_tvd_m",
        "analytic_sigma_tvd_m",
        "horizontal_median_m",
        "horizontal_p68_m",
        "horizontal_p95_m",
        "mc_ellipse_major_m",
        "analytic_ellipse_minor_m",
    ] {
        assert!(st[k].is_number(), "{k}: {}", st[k]);
    }
    for k in [
        "mc_sigma_north_m",
        "analytic_sigma_north_m",
        "ratio_north",
        "ratio_tvd",
        "ratio_ellipse_major",
    ] {
        assert!(doc["td"][k].is_number(), "{k}");
    }
    let out = bin().args(with(&["--format", "csv"])).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    // The stations file's metadata first, with the latitude used and the unit.
    let meta: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
    assert!(
        meta.contains(&"# latitude_deg = 45") && meta.contains(&"# length_unit = m"),
        "{meta:?}"
    );
    let header = text.lines().nth(meta.len()).unwrap();
    assert!(header.starts_with("md_m,surveys,azimuth_median_deg,"), "{header}");
    assert_eq!(text.lines().count(), meta.len() + 4);
    // JSON and CSV carry the same keys in the same order.
    let keys: Vec<&str> = doc["stations"][0]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let mut sorted: Vec<&str> = header.split(',').collect();
    sorted.sort_unstable();
    let mut k = keys.clone();
    k.sort_unstable();
    assert_eq!(k, sorted);
    // The table prints both tables and the TD summary.
    let out = bin().args(with(&[])).output().unwrap();
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains("median [68 % band] [95 % band]") && table.contains("At TD (md 160.00 m"),
        "{table}"
    );
}

#[test]
fn bad_requests_are_refused_with_a_reason() {
    let f = Files::new();
    let vertical = f.path.join("vertical.stations.csv");
    std::fs::write(
        &vertical,
        "# latitude_deg = 60\nmd_m,inclination_deg,azimuth_deg\n0,0,0\n100,1,20\n",
    )
    .unwrap();
    let w3 = f.p("w3.stations.csv");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--monte-carlo", "10"], "--stations"),
        (vec!["--monte-carlo", "1", "--stations", &w3], "at least 2"),
        (
            vec!["--monte-carlo", "5", "--stations", &w3, "--mode", "sideways"],
            "point, continuous",
        ),
        (
            vec!["--monte-carlo", "5", "--stations", &w3, "--method", "guess"],
            "--method guess",
        ),
        (
            vec![
                "--monte-carlo",
                "5",
                "--stations",
                vertical.to_str().unwrap(),
                "--mode",
                "continuous",
            ],
            "inclined",
        ),
        (
            vec!["--monte-carlo", "5", "--stations", &w3, "-o", &w3],
            "it is the --stations file",
        ),
    ];
    // A flag out of its range is a usage error, named.
    let out = bin()
        .arg("budget")
        .args(["--monte-carlo", "5", "--stations", &w3, "--speed", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--speed"));
    for (args, want) in cases {
        let out = bin().arg("budget").args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
    }
    // The stations file is untouched by the refused -o.
    assert_eq!(std::fs::read_to_string(Path::new(&w3)).unwrap(), WELL3);
}

/// Issue #13 item 4 in the continuous model: a probe whose residual gyro scale factor
/// (3 %) dominates every other source. The run's share of it (the rate the gyro reads in
/// the run, earth rate and the hole's turn, GSF-I) must carry the Monte Carlo's spread:
/// the TD ratios of the large axis (north, the ellipse's major: 2.4 m, against 0.3 m
/// without the scale error) within 0.85-1.15 (300 surveys: 4.1 % sampling sigma; 1000
/// surveys gave 1.03).
#[test]
fn a_scale_dominated_probe_agrees_with_the_continuous_model() {
    let f = Files::new();
    std::fs::write(
        f.path.join("scale.sensor.json"),
        r#"{"gyro_bias_dph": 3.0, "gyro_drift_dph_per_h": 1.0, "gyro_arw_dprh": 0.001,
           "gyro_bias_instability_dph": 0.002, "accel_bias_g": 1e-5, "accel_scale": 1e-5,
           "accel_noise_g_rhz": 2e-6, "frame_position_error_deg": 0.005, "gyro_scale": 0.03,
           "turn_time_s": 5, "tau_s": 40, "sample_rate_hz": 5}"#,
    )
    .unwrap();
    let args = mc_args(
        &f,
        "300",
        "w10.stations.csv",
        "scale.sensor.json",
        &["--mode", "continuous", "--seed", "9", "--format", "json"],
    );
    let doc = json(&strs(&args));
    for (what, r) in td_ratios(&doc) {
        eprintln!("3 % gyro scale, continuous TD {what}: Monte Carlo / analytic = {r:.3}");
        if ["north", "ellipse_major"].contains(&what.as_str()) {
            assert!((0.85..1.15).contains(&r), "{what} ratio {r} at TD");
        }
    }
}

/// `--length-unit ft`: the lengths of the same surveys (same seed) are the metres ones /
/// 0.3048 under `_ft` keys; angles, counts and ratios do not change.
#[test]
fn length_unit_ft_is_metres_over_0_3048() {
    let f = Files::new();
    let run = |unit: &str| {
        json(&strs(&mc_args(
            &f,
            "3",
            "w3.stations.csv",
            "mems5.sensor.json",
            &["--length-unit", unit, "--format", "json"],
        )))
    };
    let (m, ft) = (run("m"), run("ft"));
    let compare = |a: &Value, b: &Value| {
        let (a, b) = (a.as_object().unwrap(), b.as_object().unwrap());
        assert_eq!(a.len(), b.len());
        let mut lengths = 0;
        for (key, v) in a {
            match key.strip_suffix("_m") {
                Some(stem) => {
                    let (x, y) = (v.as_f64().unwrap(), b[&format!("{stem}_ft")].as_f64().unwrap());
                    assert!(
                        (y - x / 0.3048).abs() <= 1e-9 * y.abs().max(1e-3),
                        "{key}: {x} m, {y} ft"
                    );
                    lengths += 1;
                }
                None => assert_eq!(Some(v), b.get(key), "{key}"),
            }
        }
        assert!(lengths >= 10, "{lengths}");
    };
    compare(&m["stations"][2], &ft["stations"][2]);
    compare(&m["td"], &ft["td"]);
    assert_eq!(m["speed_mps"], ft["speed_mps"]);
}
