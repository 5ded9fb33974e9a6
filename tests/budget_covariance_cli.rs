//! `gyrosurvey budget --stations FILE --model MODEL` and `trajectory --budget MODEL` through
//! the real binary: the published SPE 90408 covariances come out of the command line, the
//! output forms and units, the confidence scaling, where the latitude comes from, and bad
//! model files (exit 1, nothing written).

mod common;

use predicates::prelude::*;
use serde_json::Value;
use std::path::PathBuf;

fn well(n: u32) -> String {
    common::root()
        .join(format!("tests/data/iscwsa/iscwsa{n}.stations.csv"))
        .display()
        .to_string()
}

fn model(n: u32) -> String {
    common::root()
        .join(format!("data/models/spe90408-example-{n}.model.json"))
        .display()
        .to_string()
}

/// `budget --stations <well n> --model <model m> --latitude <lat>`, ready for more options.
fn budget_cmd(n: u32, m: u32, latitude_deg: &str) -> assert_cmd::Command {
    let mut c = common::bin();
    c.args([
        "budget",
        "--stations",
        &well(n),
        "--model",
        &model(m),
        "--latitude",
        latitude_deg,
    ]);
    c
}

fn budget(extra: &[&str]) -> Value {
    let mut args = vec!["budget"];
    args.extend_from_slice(extra);
    args.extend(["--format", "json"]);
    common::json(&args)
}

fn num(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("no number `{key}` in {v}"))
}

fn station<'a>(doc: &'a Value, md_key: &str, md: f64) -> &'a Value {
    doc["stations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| (num(s, md_key) - md).abs() < 1e-6)
        .unwrap_or_else(|| panic!("no station at {md_key} = {md}"))
}

/// Asserts the six covariances of station `s` (unit `u`: "m" or "ft") are the published
/// NN, NE, NV, EE, EV, VV within 1 % or 2 units.
fn assert_published(s: &Value, u: &str, published: [f64; 6]) {
    for (c, p) in ["nn", "ne", "nv", "ee", "ev", "vv"].iter().zip(published) {
        let ours = num(s, &format!("cov_{c}_{u}2"));
        assert!((ours - p).abs() <= (0.01 * p.abs()).max(2.0), "{c}: {ours} vs {p}");
    }
}

#[test]
fn published_covariances_come_out_of_the_command_line() {
    // SPE 90408 Appendix E, well #1 (60 N), model 6 at 8000 m: NN, NE, NV, EE, EV, VV.
    let doc = budget(&["--stations", &well(1), "--model", &model(6), "--latitude", "60"]);
    let s = station(&doc, "md_m", 8000.0);
    assert_published(s, "m", [128301.0, -34301.0, -16.0, 9472.0, -38.0, 289.0]);
    // Derived columns from the covariances: sigma TVD, the ellipse of the N/E block.
    assert!((num(s, "sigma_tvd_m") - num(s, "cov_vv_m2").sqrt()).abs() < 1e-3);
    let (nn, ne, ee) = (num(s, "cov_nn_m2"), num(s, "cov_ne_m2"), num(s, "cov_ee_m2"));
    let major = (0.5 * (nn + ee) + (0.25 * (nn - ee).powi(2) + ne * ne).sqrt()).sqrt();
    assert!((num(s, "ellipse_major_m") - major).abs() < 1e-3);
    assert!((num(s, "ellipse_major_m").powi(2) + num(s, "ellipse_minor_m").powi(2) - (nn + ee)).abs() < 0.01);
    let az = num(s, "ellipse_azimuth_deg");
    assert!((0.0..180.0).contains(&az));
    // Major axis across the hole (azimuth 75): at 165 deg.
    assert!((az - 165.0).abs() < 1.0, "{az}");
    // At 90 deg inclination the high side is vertical: sigma high side = sigma TVD.
    assert!((num(s, "sigma_highside_m") - num(s, "sigma_tvd_m")).abs() < 1e-3);
    assert_eq!(doc["model"], "SPE90408-EX6");
    assert!(doc["confidence"].is_null());
    // The terms at TD, largest first, shares summing to 1.
    let terms = doc["terms_at_td"].as_array().unwrap();
    let shares: Vec<f64> = terms.iter().map(|t| num(t, "share_horizontal")).collect();
    assert!(shares.windows(2).all(|w| w[0] >= w[1]));
    assert!((shares.iter().sum::<f64>() - 1.0).abs() < 1e-4);
}

#[test]
fn confidence_scales_the_ellipse_only() {
    let one = budget(&["--stations", &well(3), "--model", &model(3), "--latitude", "-40"]);
    let p95 = budget(&[
        "--stations",
        &well(3),
        "--model",
        &model(3),
        "--latitude",
        "-40",
        "--confidence",
        "0.95",
    ]);
    let k = (-2.0 * (0.05f64).ln()).sqrt();
    assert!((num(&p95, "ellipse_scale") - k).abs() < 1e-6);
    let (a, b) = (station(&one, "md_m", 4030.0), station(&p95, "md_m", 4030.0));
    for key in ["ellipse_major_m", "ellipse_minor_m"] {
        assert!((num(b, key) - k * num(a, key)).abs() < 1e-3, "{key}");
    }
    for key in [
        "cov_nn_m2",
        "cov_ee_m2",
        "sigma_tvd_m",
        "sigma_lateral_m",
        "ellipse_azimuth_deg",
    ] {
        assert_eq!(num(a, key), num(b, key), "{key}");
    }
    budget_cmd(3, 3, "-40")
        .args(["--confidence", "1.5"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--confidence"));
}

#[test]
fn feet_wells_answer_in_feet() {
    // Appendix E, well #2 (28 N, feet), model 3 at 12500 ft, in ft^2.
    let doc = budget(&["--stations", &well(2), "--model", &model(3), "--latitude", "28"]);
    let s = station(&doc, "md_ft", 12500.0);
    assert_published(s, "ft", [3688.0, -4789.0, -31.0, 9211.0, -29.0, 441.0]);
    assert!(s.get("sigma_tvd_ft").is_some() && s.get("sigma_tvd_m").is_none());
}

/// A copy of well #1 with `# latitude_deg = 60` on top.
fn well1_with_latitude(dir: &tempfile::TempDir) -> PathBuf {
    let text = std::fs::read_to_string(well(1)).unwrap();
    let p = dir.path().join("well1.stations.csv");
    std::fs::write(&p, format!("# latitude_deg = 60\n{text}")).unwrap();
    p
}

#[test]
fn latitude_from_the_file_or_the_command_line_or_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let with = well1_with_latitude(&dir);
    let from_file = budget(&["--stations", with.to_str().unwrap(), "--model", &model(5)]);
    let from_flag = budget(&["--stations", &well(1), "--model", &model(5), "--latitude", "60"]);
    assert_eq!(from_file["stations"], from_flag["stations"]);
    assert_eq!(num(&from_file, "latitude_deg"), 60.0);
    // The flag wins over the file.
    let other = budget(&[
        "--stations",
        with.to_str().unwrap(),
        "--model",
        &model(5),
        "--latitude",
        "30",
    ]);
    assert_ne!(other["stations"], from_file["stations"]);

    let out = dir.path().join("out.json");
    common::bin()
        .args(["budget", "--stations", &well(1), "--model", &model(5), "-o"])
        .arg(&out)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("latitude"));
    assert!(!out.exists());
}

#[test]
fn bad_model_files_exit_1_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let run = |model_path: &PathBuf| {
        common::bin()
            .args(["budget", "--stations", &well(1), "--latitude", "60", "--model"])
            .arg(model_path)
            .arg("-o")
            .arg(&out)
            .assert()
            .code(1)
    };
    // A JSON syntax error: file, line and column.
    let syntax = dir.path().join("syntax.model.json");
    std::fs::write(&syntax, "{\"terms\": [\n  {\"name\": \"A\",, }\n]}\n").unwrap();
    run(&syntax).stderr(predicate::str::contains("syntax.model.json:2:"));
    // An unknown name in a formula: the term, the formula, the character.
    let unknown = dir.path().join("unknown.model.json");
    std::fs::write(
        &unknown,
        r#"{"terms": [{"name": "GB9", "value": 0.1, "units": "deg/hr", "propagation_mode": "Systematic",
  "depth_formula": "0", "inclination_formula": "0", "azimuth_formula": "Sin(AzT) / EarthRatee"}]}"#,
    )
    .unwrap();
    run(&unknown).stderr(
        predicate::str::contains("term GB9")
            .and(predicate::str::contains("azimuth_formula at character 12"))
            .and(predicate::str::contains("EarthRatee"))
            .and(predicate::str::contains("unknown.model.json:2:")),
    );
    // A unit it does not know.
    let units = dir.path().join("units.model.json");
    std::fs::write(
        &units,
        r#"{"terms": [{"name": "X", "value": 1, "units": "furlong", "propagation_mode": "Random",
  "depth_formula": "1", "inclination_formula": "0", "azimuth_formula": "0"}]}"#,
    )
    .unwrap();
    run(&units).stderr(predicate::str::contains("furlong"));
    // A file that is not there.
    run(&dir.path().join("absent.model.json")).stderr(predicate::str::contains("absent.model.json"));
    assert!(!out.exists());
    // An output that would replace the model file is refused.
    common::bin()
        .args([
            "budget",
            "--stations",
            &well(1),
            "--latitude",
            "60",
            "--model",
            &model(1),
        ])
        .args(["-o", &model(1)])
        .assert()
        .code(1);
}

#[test]
fn csv_and_table_forms() {
    let out = budget_cmd(1, 3, "60").args(["--format", "csv"]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    // The metadata block first: the latitude used, the unit, what is rounded.
    let meta: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
    for line in ["# latitude_deg = 60", "# length_unit = m"] {
        assert!(meta.contains(&line), "{line} in {meta:?}");
    }
    assert!(meta.iter().any(|l| l.starts_with("# rounded = ")), "{meta:?}");
    let mut lines = text.lines().skip(meta.len());
    assert_eq!(
        lines.next().unwrap(),
        "md_m,inclination_deg,azimuth_deg,cov_nn_m2,cov_ne_m2,cov_nv_m2,cov_ee_m2,cov_ev_m2,cov_vv_m2,\
         sigma_tvd_m,sigma_lateral_m,sigma_highside_m,ellipse_major_m,ellipse_minor_m,ellipse_azimuth_deg"
    );
    assert_eq!(lines.count(), 268, "one row per station of well #1");
    budget_cmd(1, 3, "60")
        .assert()
        .success()
        .stdout(predicate::str::contains("ellipse_major_m").and(predicate::str::contains("largest terms at TD")));
}

#[test]
fn this_probes_model_by_name() {
    let doc = budget(&["--stations", &well(1), "--model", "probe", "--latitude", "60"]);
    let last = doc["stations"].as_array().unwrap().last().unwrap().clone();
    assert!(num(&last, "ellipse_major_m") > 0.0 && num(&last, "sigma_tvd_m") > 0.0);
}

#[test]
fn trajectory_budget_adds_the_sigma_columns() {
    let traj = common::json(&[
        "trajectory",
        &well(3),
        "--budget",
        &model(5),
        "--latitude",
        "-40",
        "--format",
        "json",
    ]);
    let cov = budget(&["--stations", &well(3), "--model", &model(5), "--latitude", "-40"]);
    let (t, c) = (&traj["stations"], &cov["stations"]);
    assert_eq!(t.as_array().unwrap().len(), c.as_array().unwrap().len());
    for i in [10, 60, 120] {
        for key in [
            "sigma_tvd_m",
            "sigma_lateral_m",
            "ellipse_major_m",
            "ellipse_azimuth_deg",
        ] {
            assert!((num(&t[i], key) - num(&c[i], key)).abs() < 1e-3, "{i} {key}");
        }
        // The trajectory's own columns are still there.
        assert!(t[i].get("north_m").is_some() && t[i].get("vsec_m").is_some());
    }
    // CSV: the budget columns at the end; without --budget none of them.
    let csv = |extra: &[&str]| {
        let out = common::bin()
            .args(["trajectory", &well(3), "--format", "csv"])
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8(out.stdout).unwrap()
    };
    let with = csv(&["--budget", &model(5), "--latitude", "-40"]);
    assert!(with.lines().find(|l| !l.starts_with('#')).unwrap().ends_with(
        "closure_direction_deg,azimuth_source,sigma_tvd_m,sigma_lateral_m,sigma_highside_m,ellipse_major_m,ellipse_minor_m,ellipse_azimuth_deg"
    ));
    assert!(!csv(&[]).contains("sigma_tvd_m"));
    // A tie-in starts the error there: zero at a tie-in on the first station.
    let tied = common::json(&[
        "trajectory",
        &well(3),
        "--budget",
        &model(5),
        "--latitude",
        "-40",
        "--tie-in",
        "0,0,0,0",
        "--format",
        "json",
    ]);
    // The tie-in row has no sigmas (its own uncertainty is not given); the first station
    // on it, zero.
    assert!(tied["stations"][0]["ellipse_major_m"].is_null());
    assert_eq!(num(&tied["stations"][1], "ellipse_major_m"), 0.0);
    // No latitude: exit 1.
    common::bin()
        .args(["trajectory", &well(3), "--budget", &model(5)])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("latitude"));
}

#[test]
fn a_singular_weighting_is_named() {
    // Model 1 gyrocompasses with an XY gyro: its weightings have 1 / cos I, singular where
    // well #1 reaches 90 deg at 5400 m. The numbers are printed, with a note naming them.
    budget_cmd(1, 1, "60")
        .assert()
        .success()
        .stderr(predicate::str::contains("from MD 5400 m").and(predicate::str::contains("GB1")));
    common::bin()
        .args(["trajectory", &well(1), "--budget", &model(1), "--latitude", "60"])
        .assert()
        .success()
        .stderr(predicate::str::contains("from MD 5400 m"));
    // Model 6 (XYZ gyro) stays finite and plausible to TD: no note.
    budget_cmd(1, 6, "60")
        .assert()
        .success()
        .stderr(predicate::str::is_empty());
}

/// Issue #13 item 5: along a well building to 85-89 deg at azimuth 80 the probe's
/// first-order covariance understated the error and nothing said so. Now each station says
/// whether the linear model holds there, stderr names the first depth where it does not,
/// and the Monte Carlo names the stations where it and the analytic side part by more than
/// 20 %, with the reason.
#[test]
fn the_probe_budget_marks_the_stations_beyond_its_linear_model() {
    let dir = tempfile::tempdir().unwrap();
    let stations = dir.path().join("hz.stations.csv");
    std::fs::write(
        &stations,
        "md_m,inclination_deg,azimuth_deg\n0,0,0\n500,10,80\n800,40,80\n1000,70,80\n1100,85,80\n1150,87,80\n1200,89,80\n",
    )
    .unwrap();
    let out = common::bin()
        .args(["budget", "--stations", stations.to_str().unwrap(), "--model", "probe"])
        .args(["--latitude", "60", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    let marks: Vec<&str> = doc["stations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["linear_model"].as_str().unwrap())
        .collect();
    assert_eq!(&marks[..4], ["holds"; 4]);
    assert!(marks[4..].iter().all(|m| *m != "holds"), "{marks:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("MD 1100 m") && err.contains("linear model"), "{err}");
    // The Monte Carlo says where it parts from the analytic side, and why.
    let mc = common::bin()
        .args([
            "budget",
            "--stations",
            stations.to_str().unwrap(),
            "--monte-carlo",
            "40",
        ])
        .args(["--latitude", "60", "--format", "json"])
        .output()
        .unwrap();
    assert!(mc.status.success());
    let err = String::from_utf8_lossy(&mc.stderr);
    assert!(
        err.contains("MD 1100.0 m") && err.contains("beyond the linear model"),
        "{err}"
    );
    assert!(!err.contains("inf"), "{err}");
}

#[test]
fn a_declared_frame_reading_error_enters_the_probe_covariance() {
    // The probe's ISCWSA-form model carries the frame sensor's reading error as `FRD`
    // (docs/BUDGET.md section 5): declared, it is a term at TD with a share of the
    // horizontal variance and the TD ellipse grows; undeclared, its share is 0.
    let dir = tempfile::tempdir().unwrap();
    let sensor = dir.path().join("read.sensor.json");
    std::fs::write(&sensor, r#"{"frame_angle_reading_error_deg": 2.0}"#).unwrap();
    let stations = common::root().join("data/vystrinskoye-30.stations.csv");
    let run = |s: Option<&std::path::Path>| -> Value {
        let mut a = vec![
            "budget".to_string(),
            "--stations".into(),
            stations.display().to_string(),
        ];
        a.extend(["--model".into(), "probe".into(), "--format".into(), "json".into()]);
        if let Some(s) = s {
            a.extend(["--sensor".into(), s.display().to_string()]);
        }
        let out = common::bin().args(a).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(!String::from_utf8_lossy(&out.stderr).contains("frame_angle_reading"));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let share = |doc: &Value| {
        doc["terms_at_td"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["name"] == "FRD")
            .map_or(0.0, |t| num(t, "horizontal_m2"))
    };
    let major = |doc: &Value| num(doc["stations"].as_array().unwrap().last().unwrap(), "ellipse_major_m");
    let (with, without) = (run(Some(&sensor)), run(None));
    assert!(doc_has_no_left_out(&with) && doc_has_no_left_out(&without));
    assert!(share(&with) > 0.0, "FRD has no share at TD");
    assert_eq!(share(&without), 0.0);
    assert!(major(&with) > major(&without), "{} {}", major(&with), major(&without));
}

fn doc_has_no_left_out(doc: &Value) -> bool {
    doc.get("left_out").is_none()
}

/// `--length-unit ft` on a metres well: every length is the metres one / 0.3048 (the
/// covariances / 0.3048^2), under `_ft` keys; angles and shares unchanged; the CSV says
/// `length_unit = ft`. And `--length-unit m` on a feet well gives it back in metres.
#[test]
fn length_unit_ft_is_metres_over_0_3048() {
    let st = common::root()
        .join("data/demo-point.stations.csv")
        .display()
        .to_string();
    let model = model(3);
    let run = |unit: &str| budget(&["--stations", &st, "--model", &model, "--length-unit", unit]);
    let (m, ft) = (run("m"), run("ft"));
    let k = 0.3048;
    let close = |a: f64, b: f64, what: &str| assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{what}: {a} vs {b}");
    let (sm, sf) = (m["stations"].as_array().unwrap(), ft["stations"].as_array().unwrap());
    assert_eq!(sm.len(), sf.len());
    for (a, b) in sm.iter().zip(sf) {
        let (a, b) = (a.as_object().unwrap(), b.as_object().unwrap());
        assert_eq!(a.len(), b.len());
        for (key, v) in a {
            let x = v.as_f64();
            if let Some(stem) = key.strip_suffix("_m2") {
                close(
                    num(&Value::Object(b.clone()), &format!("{stem}_ft2")),
                    x.unwrap() / (k * k),
                    key,
                );
            } else if let Some(stem) = key.strip_suffix("_m") {
                close(
                    num(&Value::Object(b.clone()), &format!("{stem}_ft")),
                    x.unwrap() / k,
                    key,
                );
            } else {
                assert_eq!(Some(v), b.get(key), "{key}");
            }
        }
    }
    let tm = &m["terms_at_td"][0];
    close(
        num(&ft["terms_at_td"][0], "horizontal_ft2"),
        num(tm, "horizontal_m2") / (k * k),
        "terms",
    );
    close(
        num(&ft["terms_at_td"][0], "share_horizontal"),
        num(tm, "share_horizontal"),
        "share",
    );
    let csv = common::stdout(&[
        "budget",
        "--stations",
        &st,
        "--model",
        &model,
        "--length-unit",
        "ft",
        "--format",
        "csv",
    ]);
    assert!(csv.lines().any(|l| l == "# length_unit = ft"), "{csv}");
    assert!(
        csv.lines().find(|l| !l.starts_with('#')).unwrap().starts_with("md_ft,"),
        "{csv}"
    );
    // The feet well #2 in metres.
    let w2 = budget(&[
        "--stations",
        &well(2),
        "--model",
        &model,
        "--latitude",
        "28",
        "--length-unit",
        "m",
    ]);
    let w2ft = budget(&["--stations", &well(2), "--model", &model, "--latitude", "28"]);
    let (a, b) = (&w2["stations"][40], &w2ft["stations"][40]);
    close(num(a, "md_m"), num(b, "md_ft") * k, "md");
    close(num(a, "sigma_tvd_m"), num(b, "sigma_tvd_ft") * k, "sigma_tvd");
}
