//! The per-station budget (issue #4 point 1) against simulation round trips, and
//! `gyrosurvey budget` per station, `--sweep`, `--allan` and `--write-model` through the
//! real binary.
//!
//! Round trips: surveys of one station each (so that an error drawn once per survey is
//! independent between stations) at random attitudes, latitudes and toolfaces go through
//! the simulator, the streaming station finder and the least-squares compassing; with one
//! error source switched on at a time (and then all of them), the RMS of error / predicted
//! sigma of that source over the stations must be 1 within the band the station count
//! allows: for N = 400 the RMS of N unit normals has a relative sigma of 1/sqrt(2N) = 3.5 %,
//! so 0.88-1.12 is a 3.4-sigma band. (With 1000 stations and other seeds the ratios were
//! 0.97-1.04 for the accelerometer noise and 0.99-1.02 for the default probe.)

mod common;

use common::{bin, json, root, stdout};
use gyrosurvey::core::budget::station::{measured_station_budget, BudgetOptions};
use gyrosurvey::core::compass::sigma::Source;
use gyrosurvey::core::compass::{solve_station, CompassOptions, Method};
use gyrosurvey::core::earth::Site;
use gyrosurvey::core::sensor::{Acquisition, SensorSpec};
use gyrosurvey::core::simulate::{perfect_sensor, PointSimulator, PointSurveyPlan, StationPlan};
use gyrosurvey::core::stations::{FinderOptions, StationFinder};
use gyrosurvey::units::{dph_to_rps, g_to_mps2, wrap_pi, STANDARD_GRAVITY_MPS2};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;
use std::path::Path;

const STATIONS: usize = 400;

/// One station's errors and the predicted sigmas of a source (or of all), rad.
struct Trip {
    error_azimuth: f64,
    error_inclination: f64,
    sigma_azimuth: f64,
    sigma_inclination: f64,
}

/// Errors and predicted sigmas of `source` (None: all sources) of `STATIONS` one-station
/// surveys with `spec`, solved by `method`.
fn trips(spec: &SensorSpec, source: Option<Source>, method: Method, seed: u64) -> Vec<Trip> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let acq = Acquisition {
        sample_rate_hz: 5.0,
        ..Acquisition::default()
    };
    let opts = BudgetOptions {
        method,
        spec: spec.clone(),
        acquisition: acq.clone(),
        ..BudgetOptions::default()
    };
    let mut out = Vec::new();
    for n in 0..STATIONS {
        let inc = rng.gen_range(5.0f64..75.0).to_radians();
        let az = rng.gen_range(0.0f64..360.0).to_radians();
        let site = Site::at_latitude(rng.gen_range(0.0f64..70.0).to_radians());
        let mut plan = PointSurveyPlan::new(
            vec![StationPlan {
                md_m: 500.0,
                inclination_rad: inc,
                azimuth_rad: az,
                housing_toolface_rad: None,
            }],
            site,
        );
        plan.spec = spec.clone();
        plan.acquisition = acq.clone();
        plan.seed = seed * 10_000 + n as u64;
        let mut sim = PointSimulator::new(&plan);
        let truth = sim.truth()[0].clone();
        let mut finder = StationFinder::new(FinderOptions {
            tau_s: Some(acq.tau_s),
            ..Default::default()
        });
        let mut found = Vec::new();
        for s in sim.by_ref() {
            found.extend(finder.push(&s));
        }
        found.extend(finder.finish());
        assert_eq!(found.len(), 1, "survey {n}");
        let st = &found[0];
        let sol = solve_station(
            st,
            &site,
            &CompassOptions {
                method,
                spec: spec.clone(),
                ..CompassOptions::default()
            },
        );
        let (_, budget) = measured_station_budget(&st.positions, &site, &opts, Vector3::x()).unwrap();
        let sigma = match source {
            Some(s) => budget.of(s),
            None => budget.total(),
        };
        out.push(Trip {
            error_azimuth: wrap_pi(sol.azimuth_rad.unwrap() - truth.azimuth_rad),
            error_inclination: sol.inclination_rad.unwrap() - truth.inclination_rad,
            sigma_azimuth: sigma.azimuth_rad,
            sigma_inclination: sigma.inclination_rad,
        });
    }
    out
}

/// Normalised errors (error / predicted sigma) of azimuth and inclination; a station whose
/// inclination sigma is zero has no inclination entry.
fn round_trip(spec: &SensorSpec, source: Option<Source>, method: Method, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let t = trips(spec, source, method, seed);
    let za = t.iter().map(|t| t.error_azimuth / t.sigma_azimuth).collect();
    let zi = t
        .iter()
        .filter(|t| t.sigma_inclination > 0.0)
        .map(|t| t.error_inclination / t.sigma_inclination)
        .collect();
    (za, zi)
}

fn rms(z: &[f64]) -> f64 {
    (z.iter().map(|x| x * x).sum::<f64>() / z.len() as f64).sqrt()
}

/// Asserts the RMS of the normalised errors is 1 within the band (see the module doc).
fn honest(what: &str, z: &[f64]) {
    let r = rms(z);
    eprintln!("{what}: {} stations, RMS error/sigma {r:.3}", z.len());
    assert!(z.len() >= STATIONS * 9 / 10, "{what}: only {} stations", z.len());
    assert!((0.88..1.12).contains(&r), "{what}: RMS of error/sigma {r:.3}");
}

#[test]
fn each_source_alone_is_recovered_within_its_own_sigma() {
    let on = |f: &dyn Fn(&mut SensorSpec)| {
        let mut s = perfect_sensor();
        f(&mut s);
        s
    };
    let cases: Vec<(Source, SensorSpec, bool)> = vec![
        // (source, specification with only it on, whether it moves the inclination)
        (
            Source::GyroNoise,
            on(&|s| s.gyro_arw_rprs = SensorSpec::default().gyro_arw_rprs),
            false,
        ),
        (Source::AccelBias, on(&|s| s.accel_bias_mps2 = g_to_mps2(1e-3)), true),
        (Source::AccelScale, on(&|s| s.accel_scale = 1e-3), true),
        (
            Source::AccelNoise,
            on(&|s| s.accel_noise_mps2_rhz = g_to_mps2(2e-3)),
            true,
        ),
        (
            Source::GyroMisalignment,
            on(&|s| s.gyro_misalignment_rad = 0.5f64.to_radians()),
            false,
        ),
        (
            Source::AccelMisalignment,
            on(&|s| s.accel_misalignment_rad = 0.5f64.to_radians()),
            false,
        ),
        (
            Source::GyroGSensitivity,
            on(&|s| s.gyro_g_sensitivity_residual_rps_per_mps2 = dph_to_rps(0.5) / STANDARD_GRAVITY_MPS2),
            false,
        ),
    ];
    for (k, (source, spec, moves_inclination)) in cases.iter().enumerate() {
        let (za, zi) = round_trip(spec, Some(*source), Method::Lsq, 1 + k as u64);
        honest(&format!("{} azimuth", source.name()), &za);
        if *moves_inclination {
            honest(&format!("{} inclination", source.name()), &zi);
        }
    }
}

#[test]
fn all_sources_together_and_the_papers_drift_term() {
    // The default MEMS probe with residual misalignments and g-sensitivity, bias and drift
    // on (least squares fits them); and the paper's form, whose doubled correction leaves
    // the drift in wx2: its gyro_drift source alone.
    let all = SensorSpec {
        gyro_misalignment_rad: 0.05f64.to_radians(),
        accel_misalignment_rad: 0.05f64.to_radians(),
        gyro_g_sensitivity_residual_rps_per_mps2: dph_to_rps(0.1) / STANDARD_GRAVITY_MPS2,
        ..SensorSpec::default()
    };
    let (za, zi) = round_trip(&all, None, Method::Lsq, 21);
    honest("all sources azimuth", &za);
    honest("all sources inclination", &zi);
    let drift = SensorSpec {
        gyro_drift_rps_per_s: dph_to_rps(5.0) / 3600.0,
        ..perfect_sensor()
    };
    let (za, _) = round_trip(&drift, Some(Source::GyroDrift), Method::Paper, 22);
    honest("paper's drift term azimuth", &za);
}

#[test]
fn a_frame_stop_is_read_and_leaves_least_squares_exact() {
    // The frame-angle sensor reads the stop: least squares is exact, and its budget says
    // so (the closed forms, which take the nominal steps, are not).
    let spec = SensorSpec {
        frame_position_error_rad: 0.5f64.to_radians(),
        ..perfect_sensor()
    };
    for t in trips(&spec, Some(Source::FramePosition), Method::Lsq, 31) {
        assert!(
            t.error_azimuth.abs() < 1e-8 && t.sigma_azimuth < 1e-9,
            "{} {}",
            t.error_azimuth,
            t.sigma_azimuth
        );
    }
    let (za, _) = round_trip(&spec, Some(Source::FramePosition), Method::Closed, 32);
    honest("frame_position (closed form) azimuth", &za);
}

// ---------------------------------------------------------------------------------------
// The command line
// ---------------------------------------------------------------------------------------

fn demo_stations() -> String {
    root().join("data/demo-point.stations.csv").display().to_string()
}

fn demo_log() -> String {
    root().join("data/demo-point.csv").display().to_string()
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

/// The per-source keys, azimuth and inclination.
fn source_keys() -> Vec<(String, String)> {
    Source::ALL
        .iter()
        .map(|s| {
            (
                format!("{}_azimuth_deg", s.name()),
                format!("{}_inclination_deg", s.name()),
            )
        })
        .collect()
}

#[test]
fn stations_file_budget_in_json_adds_up_by_source() {
    let doc = json(&["budget", "--stations", &demo_stations(), "--format", "json"]);
    assert_eq!(doc["method"], "lsq");
    assert!((f(&doc, "latitude_deg") - 61.2).abs() < 1e-9);
    assert_eq!(doc["gyro_noise"]["from"], "sensor");
    let st = doc["stations"].as_array().unwrap();
    assert_eq!(st.len(), 26);
    for s in st {
        assert!(
            s["toolface_deg"].is_null(),
            "a stations file has no toolface: RMS over it"
        );
        let vertical = s["vertical"].as_bool().unwrap();
        let total = if vertical {
            f(s, "sigma_heading_deg")
        } else {
            f(s, "sigma_azimuth_deg")
        };
        let (mut va, mut vi) = (0.0, 0.0);
        for (ka, ki) in source_keys() {
            va += f(s, &ka).powi(2);
            vi += f(s, &ki).powi(2);
        }
        // In quadrature but for the sources' second-order means, which add linearly
        // (core::compass::sigma::Breakdown) and are small here.
        assert!((va.sqrt() / total - 1.0).abs() < 1e-4, "{s}");
        assert!((vi.sqrt() / f(s, "sigma_inclination_deg") - 1.0).abs() < 1e-4, "{s}");
        // The gyro's noise dominates the azimuth of this probe; the accelerometers the
        // inclination (the gyro has no share in it).
        assert!(f(s, "gyro_noise_azimuth_deg") > 0.9 * total);
        assert!(f(s, "gyro_noise_inclination_deg") < 1e-9);
    }
}

#[test]
fn a_logs_budget_is_the_compass_sigma_split_by_source() {
    let b = json(&["budget", &demo_log(), "--format", "json"]);
    let c = json(&["compass", &demo_log(), "--format", "json"]);
    let (bs, cs) = (b["stations"].as_array().unwrap(), c["stations"].as_array().unwrap());
    assert_eq!(bs.len(), cs.len());
    for (x, y) in bs.iter().zip(cs) {
        assert_eq!(x["station"], y["station"]);
        for key in ["sigma_azimuth_deg", "sigma_inclination_deg", "sigma_heading_deg"] {
            match (x[key].as_f64(), y[key].as_f64()) {
                (Some(a), Some(b)) => assert!((a / b - 1.0).abs() < 1e-9, "{key}: {a} vs {b}"),
                (a, b) => assert_eq!(a, b, "{key}"),
            }
        }
        for key in ["inclination_deg", "azimuth_deg", "toolface_deg"] {
            match (x[key].as_f64(), y[key].as_f64()) {
                (Some(a), Some(b)) => assert!((a - b).abs() < 1e-9, "{key}"),
                (a, b) => assert_eq!(a, b, "{key}"),
            }
        }
    }
}

#[test]
fn csv_and_table_forms() {
    let out = bin()
        .args(["budget", "--stations", &demo_stations(), "--format", "csv"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    // The stations file's metadata carried on, with the latitude used and the unit.
    let meta: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
    for line in ["# latitude_deg = 61.2", "# length_unit = m"] {
        assert!(meta.contains(&line), "{line} in {meta:?}");
    }
    assert!(meta.iter().any(|l| l.starts_with("# well = ")), "{meta:?}");
    let mut lines = text.lines().skip(meta.len());
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for key in [
        "station",
        "md_m",
        "sigma_azimuth_deg",
        "sigma_inclination_deg",
        "accel_bias_inclination_deg",
    ] {
        assert!(header.contains(&key), "{key} in {header:?}");
    }
    assert_eq!(header.len(), 9 + 2 * Source::ALL.len());
    assert_eq!(lines.count(), 26);
    let out = bin().args(["budget", "--stations", &demo_stations()]).output().unwrap();
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains("RMS over 24 toolfaces") && table.contains("gyro_noise"),
        "{table}"
    );
    assert!(table.contains("zero everywhere: gyro_drift"), "{table}");
}

/// A feet stations file answers in feet.
#[test]
fn feet_in_feet_out() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("ft.stations.csv");
    std::fs::write(
        &p,
        "# latitude_deg = 45\nmd_ft,inclination_deg,azimuth_deg\n1000,10,30\n2000,20,40\n",
    )
    .unwrap();
    let doc = json(&["budget", "--stations", p.to_str().unwrap(), "--format", "json"]);
    let st = &doc["stations"][1];
    assert_eq!(f(st, "md_ft"), 2000.0);
    assert!(st.get("md_m").is_none());
}

/// A handmade `allan --format json` result: white noise of `dev_at_1s_dph` at 1 s.
fn allan_json(dir: &Path, dev_at_1s_dph: f64) -> String {
    let pts: Vec<String> = [1.0f64, 4.0, 16.0, 64.0, 256.0]
        .iter()
        .map(|t| format!("{{\"tau_s\": {t}, \"dev\": {}, \"n\": 10}}", dev_at_1s_dph / t.sqrt()))
        .collect();
    let body = format!(
        "{{\"points\": [{}], \"column\": \"gyro_dph\", \"kind\": \"oadev\", \"data\": \"rate\", \"tau0_s\": 0.01}}",
        pts.join(",\n")
    );
    let p = dir.join("gyro.allan.json");
    std::fs::write(&p, body).unwrap();
    p.display().to_string()
}

#[test]
fn allan_result_sets_the_gyro_noise_at_tau() {
    let dir = tempfile::tempdir().unwrap();
    let allan = allan_json(dir.path(), 1.2);
    // The same noise as a sensor file: ARW such that ARW / sqrt(40 s) = 1.2 / sqrt(40) deg/h,
    // i.e. 1.2 deg/h sqrt(s) = 0.02 deg/sqrt(h), no bias instability.
    let sensor = dir.path().join("white.sensor.json");
    std::fs::write(&sensor, r#"{"gyro_arw_dprh": 0.02, "gyro_bias_instability_dph": 0}"#).unwrap();
    let a = json(&[
        "budget",
        "--stations",
        &demo_stations(),
        "--allan",
        &allan,
        "--format",
        "json",
    ]);
    let s = json(&[
        "budget",
        "--stations",
        &demo_stations(),
        "--sensor",
        sensor.to_str().unwrap(),
        "--format",
        "json",
    ]);
    let g = &a["gyro_noise"];
    assert_eq!(g["from"], "allan");
    assert!((f(g, "sigma_dph") - 1.2 / 40f64.sqrt()).abs() < 1e-12, "{g}");
    assert_eq!(
        (f(&g["allan"], "tau_low_s"), f(&g["allan"], "tau_high_s")),
        (16.0, 64.0)
    );
    for (x, y) in a["stations"]
        .as_array()
        .unwrap()
        .iter()
        .zip(s["stations"].as_array().unwrap())
    {
        let (p, q) = (f(x, "gyro_noise_azimuth_deg"), f(y, "gyro_noise_azimuth_deg"));
        assert!((p / q - 1.0).abs() < 1e-9, "{p} vs {q}");
    }
    // --tau moves the point of the curve: at 16 s the white noise is sqrt(40/16) larger.
    let t16 = json(&[
        "budget",
        "--stations",
        &demo_stations(),
        "--allan",
        &allan,
        "--tau",
        "16",
        "--format",
        "json",
    ]);
    assert!((f(&t16["gyro_noise"], "sigma_dph") - 1.2 / 4.0).abs() < 1e-12);
}

#[test]
fn sweep_shows_where_the_scheme_is_weak() {
    let doc = json(&["budget", "--sweep", "--format", "json"]);
    assert_eq!(f(&doc["base"], "latitude_deg"), 60.0);
    assert_eq!(f(&doc["base"], "inclination_deg"), 30.0);
    assert_eq!(f(&doc["base"], "azimuth_deg"), 45.0);
    let pts = doc["points"].as_array().unwrap();
    fn on<'a>(pts: &'a [Value], name: &'a str) -> impl Iterator<Item = &'a Value> {
        pts.iter().filter(move |p| p["axis"] == name)
    }
    let axis = |name: &'static str| on(pts, name);
    assert_eq!(axis("inclination").count(), 19);
    assert_eq!(axis("azimuth").count(), 24);
    assert_eq!(axis("latitude").count(), 18);
    // Vertical: no azimuth, the heading instead. Horizontal: one gyro in the cross-section
    // cannot tell A from 180 - A, the azimuth is unbounded (null).
    let inc = |d: f64| axis("inclination").find(|p| f(p, "inclination_deg") == d).unwrap();
    assert!(inc(0.0)["sigma_azimuth_deg"].is_null() && f(inc(0.0), "sigma_heading_deg") > 0.0);
    assert!(inc(90.0)["sigma_azimuth_deg"].is_null() && inc(90.0)["sigma_heading_deg"].is_null());
    assert!(f(inc(85.0), "sigma_azimuth_deg") > 1.3 * f(inc(5.0), "sigma_azimuth_deg"));
    // High latitude: the horizontal earth rate shrinks as cos(phi).
    let lat = |d: f64| {
        f(
            axis("latitude").find(|p| f(p, "latitude_deg") == d).unwrap(),
            "sigma_azimuth_deg",
        )
    };
    assert!(lat(80.0) > 4.0 * lat(0.0));
    // A sweep at a given toolface and base point.
    let doc = json(&[
        "budget",
        "--sweep",
        "--latitude",
        "-30",
        "--inclination-deg",
        "60",
        "--azimuth-deg",
        "200",
        "--toolface-deg",
        "15",
        "--method",
        "closed",
        "--format",
        "json",
    ]);
    assert_eq!(doc["method"], "closed");
    let p = &doc["points"][30];
    assert_eq!(f(p, "toolface_deg"), 15.0);
    assert!((f(p, "inclination_deg") - 60.0).abs() < 1e-9 || p["axis"] == "inclination");
}

#[test]
fn write_model_regenerates_the_committed_probe_model() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("probe.model.json");
    bin()
        .args(["budget", "--write-model", out.to_str().unwrap(), "-q"])
        .assert()
        .success();
    let fresh = std::fs::read_to_string(&out).unwrap();
    let committed = std::fs::read_to_string(root().join("data/models/probe-point.model.json")).unwrap();
    assert_eq!(
        fresh, committed,
        "data/models/probe-point.model.json is stale: regenerate it"
    );
    let m: Value = serde_json::from_str(&fresh).unwrap();
    let names: Vec<&str> = m["terms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["name"].as_str().unwrap())
        .collect();
    for n in ["GRN", "AZ-B", "AZ-B-TF", "DRE", "DSR", "DSC", "DST"] {
        assert!(names.contains(&n), "{n}");
    }
    assert_eq!(
        m["metadata"]["depth_terms"],
        serde_json::json!(["DRE", "DSR", "DSC", "DST"])
    );
    assert_eq!(m["metadata"]["sensor"]["tau_s"], 40.0);
    // The covariance form reads it back.
    bin()
        .args([
            "budget",
            "--stations",
            &demo_stations(),
            "--model",
            out.to_str().unwrap(),
            "--format",
            "json",
        ])
        .assert()
        .success();
}

#[test]
fn write_model_takes_the_sensor_file() {
    let dir = tempfile::tempdir().unwrap();
    let sensor = dir.path().join("s.sensor.json");
    std::fs::write(
        &sensor,
        r#"{"accel_bias_g": 2e-4, "gyro_misalignment_deg": 0.03, "tau_s": 60}"#,
    )
    .unwrap();
    let out = dir.path().join("m.json");
    bin()
        .args([
            "budget",
            "--write-model",
            out.to_str().unwrap(),
            "--sensor",
            sensor.to_str().unwrap(),
            "-q",
        ])
        .assert()
        .success();
    let m: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let term = |n: &str| {
        m["terms"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["name"] == n)
            .unwrap()
            .clone()
    };
    assert!((f(&term("AZ-B"), "value") - g_to_mps2(2e-4)).abs() < 1e-15);
    assert!((f(&term("GMIS-Y"), "value") - 0.03).abs() < 1e-12);
    assert_eq!(f(&m["parameters"], "tau_s"), 60.0);
}

#[test]
fn malformed_inputs_exit_1_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str, body: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, body).unwrap();
        path.display().to_string()
    };
    let bad_sensor = p("bad.sensor.json", r#"{"gyro_bais_dph": 3}"#);
    let neg_sensor = p("neg.sensor.json", r#"{"gyro_misalignment_deg": -1}"#);
    let not_json = p("broken.allan.json", "{\"points\": [");
    let wrong_kind = p(
        "mdev.allan.json",
        r#"{"column": "gyro_dph", "kind": "mdev", "points": [{"tau_s": 1, "dev": 1}]}"#,
    );
    let short = p(
        "short.allan.json",
        r#"{"column": "gyro_dph", "kind": "oadev", "points": [{"tau_s": 1, "dev": 1}, {"tau_s": 2, "dev": 0.7}]}"#,
    );
    let st = demo_stations();
    let log = demo_log();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["budget", "--stations", &st, "--sensor", &bad_sensor],
            "bad.sensor.json",
        ),
        (vec!["budget", "--sweep", "--sensor", &neg_sensor], "neg.sensor.json"),
        (
            vec!["budget", "--stations", &st, "--allan", &not_json],
            "broken.allan.json",
        ),
        (vec!["budget", "--sweep", "--allan", &wrong_kind], "mdev.allan.json"),
        (vec!["budget", "--stations", &st, "--allan", &short], "short.allan.json"),
        (
            vec!["budget", "--write-model", "x.json", "--allan", &short],
            "short.allan.json",
        ),
        (vec!["budget", "--stations", &st, "--method", "best"], "best"),
        (vec!["budget", &log, "--stations", &st], "not both"),
        (vec!["budget"], "nothing to budget"),
        (
            vec!["budget", "--stations", &st, "-o", &st],
            "it is the --stations file",
        ),
    ];
    for (args, says) in cases {
        let out = bin().current_dir(dir.path()).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    assert!(!dir.path().join("x.json").exists());
    // The stations file was not touched.
    assert!(std::fs::read_to_string(&st).unwrap().contains("md_m"));
}

/// `--length-unit ft`: the depths are the metres ones / 0.3048 under `md_ft`; the sigmas
/// (angles) do not change.
#[test]
fn length_unit_ft_gives_depths_in_feet() {
    let m = json(&["budget", "--stations", &demo_stations(), "--format", "json"]);
    let ft = json(&[
        "budget",
        "--stations",
        &demo_stations(),
        "--length-unit",
        "ft",
        "--format",
        "json",
    ]);
    let (a, b) = (m["stations"].as_array().unwrap(), ft["stations"].as_array().unwrap());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        let want = f(x, "md_m") / 0.3048;
        assert!((f(y, "md_ft") - want).abs() <= 1e-9 * want.max(1.0), "{y}");
        assert!(y.get("md_m").is_none());
        let (mut x, mut y) = (x.clone(), y.clone());
        x.as_object_mut().unwrap().remove("md_m");
        y.as_object_mut().unwrap().remove("md_ft");
        assert_eq!(x, y);
    }
    // The log's depths too.
    let log = json(&["budget", &demo_log(), "--length-unit", "ft", "--format", "json"]);
    let logm = json(&["budget", &demo_log(), "--format", "json"]);
    let (x, y) = (&logm["stations"][3], &log["stations"][3]);
    assert!((f(y, "md_ft") - f(x, "md_m") / 0.3048).abs() < 1e-9);
}

/// A stations file as a chain gives it (compass's CSV: `# latitude_deg` and other metadata,
/// more columns than a stations file has): the budget reads its latitude from the file, and
/// its CSV carries the metadata on.
#[test]
fn a_compass_csv_is_budgeted_without_repeating_the_latitude() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("st.csv");
    std::fs::write(
        &p,
        "# well = chain test\n# latitude_deg = 61.2\n# gravity_mps2 = 9.819\n# north_reference = true\n\
         station,md_m,inclination_deg,azimuth_deg,toolface_deg,sigma_azimuth_deg,qc\n\
         1,100,10,45,,0.5,ok\n2,200,20,50,,0.5,ok\n3,300,30,55,,0.5,ok\n",
    )
    .unwrap();
    let st = p.to_str().unwrap();
    let doc = json(&["budget", "--stations", st, "--format", "json"]);
    assert_eq!(f(&doc, "latitude_deg"), 61.2);
    assert_eq!(doc["stations"].as_array().unwrap().len(), 3);
    let model = root().join("data/models/spe90408-example-3.model.json");
    let cov = json(&[
        "budget",
        "--stations",
        st,
        "--model",
        model.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(f(&cov, "latitude_deg"), 61.2);
    let csv = stdout(&["budget", "--stations", st, "--format", "csv"]);
    for line in [
        "# well = chain test",
        "# latitude_deg = 61.2",
        "# gravity_mps2 = 9.819",
        "# north_reference = true",
        "# length_unit = m",
    ] {
        assert!(csv.lines().any(|l| l == line), "{line} in {csv}");
    }
    // The budget's CSV is itself a stations file the next command reads.
    let again = dir.path().join("again.csv");
    std::fs::write(&again, &csv).unwrap();
    let doc2 = json(&["budget", "--stations", again.to_str().unwrap(), "--format", "json"]);
    assert_eq!(doc2["stations"], doc["stations"]);
}

/// Any `-0` number (`-0`, `-0.00`) in a text output, as a whole cell or word.
fn negative_zeros(text: &str) -> Vec<&str> {
    text.split(|c: char| c == ',' || c.is_whitespace() || c == '[' || c == ']' || c == '(' || c == ')')
        .filter(|w| w.starts_with("-0") && w[1..].trim_start_matches(['0', '.']).is_empty())
        .collect()
}

#[test]
fn no_negative_zero_in_the_text_forms() {
    assert_eq!(negative_zeros("a,-0,-0.00, -0.01,(-0.0) -10"), ["-0", "-0.00", "-0.0"]);
    let model = root().join("data/models/spe90408-example-3.model.json");
    let model = model.to_str().unwrap();
    let st = demo_stations();
    for args in [
        vec!["budget", "--sweep"],
        vec!["budget", "--sweep", "--latitude", "-30", "--azimuth-deg", "-45"],
        vec!["budget", "--stations", &st],
        vec!["budget", "--stations", &st, "--model", model],
    ] {
        for format in ["csv", "table"] {
            let mut a = args.clone();
            a.extend(["--format", format]);
            let text = stdout(&a);
            assert!(negative_zeros(&text).is_empty(), "{a:?}: {:?}", negative_zeros(&text));
        }
    }
}
