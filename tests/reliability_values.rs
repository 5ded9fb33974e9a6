//! Values the physics cannot use are refused or said to be undefined, never turned into a
//! confident answer: one finiteness rule for the budgets (an undefined covariance prints as
//! undefined, not 0, and the command fails), the physical ranges of docs/LIMITS.md (the
//! error names the key or the cell), `--qc-sigmas` a finite number > 0, a stations file
//! above MD 0 without a tie-in, and the station finder's robust averaging (one spike cannot
//! move an answer; Gaussian noise leaves nothing out). Each test runs the real binary on
//! real files in a temporary directory.

mod common;

use common::{bin, json, root};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    root().join("data").join(name)
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// Runs the binary; returns (exit code, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    let out = bin().args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

// ---------------------------------------------------------------------------------------
// Budgets: an undefined covariance is undefined, never 0.

/// A one-term model whose azimuth formula is `formula` and magnitude `value` deg.
fn one_term_model(dir: &Path, formula: &str, value: &str) -> PathBuf {
    let p = dir.join("bad.model.json");
    std::fs::write(
        &p,
        format!(
            r#"{{"metadata": {{"short_name": "BAD"}}, "terms": [
  {{"name": "XYM", "value": 0.1, "units": "deg", "propagation_mode": "Systematic",
   "depth_formula": "0", "inclination_formula": "Sin(Inc)", "azimuth_formula": "1"}},
  {{"name": "EVIL", "value": {value}, "units": "deg", "propagation_mode": "Systematic",
   "depth_formula": "0", "inclination_formula": "0", "azimuth_formula": "{formula}"}}
]}}"#
        ),
    )
    .unwrap();
    p
}

/// `budget --stations <demo well> --model <one-term model>`: every station below the tie-on
/// undefined in every form, the reason in the JSON row, on stderr and in the table, and
/// exit status 1 with and without `-q`.
fn assert_budget_undefined(formula: &str, value: &str, why: &str) {
    let dir = tempfile::tempdir().unwrap();
    let model = s(&one_term_model(dir.path(), formula, value));
    let stations = s(&data("demo-point.stations.csv"));
    let base = ["budget", "--stations", &stations, "--model", &model];

    for quiet in [false, true] {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(["--format", "json"]);
        if quiet {
            args.push("-q");
        }
        let (code, out, err) = run(&args);
        assert_eq!(code, 1, "{formula} {value} (-q {quiet}): exit 1 expected\n{err}");
        assert!(
            err.contains("error:")
                && err.contains("undefined from MD 60 m")
                && err.contains("term EVIL")
                && err.contains(why),
            "{formula}: {err}"
        );
        let doc: Value = serde_json::from_str(&out).unwrap();
        let rows = doc["stations"].as_array().unwrap();
        assert_eq!(rows.len(), 26);
        // The tie-on station at MD 0 carries no error: defined, 0.
        assert_eq!(rows[0]["sigma_tvd_m"], 0.0);
        assert!(rows[0].get("undefined").is_none());
        for r in &rows[1..] {
            for key in [
                "cov_nn_m2",
                "cov_ee_m2",
                "cov_vv_m2",
                "sigma_tvd_m",
                "sigma_lateral_m",
                "sigma_highside_m",
                "ellipse_major_m",
                "ellipse_minor_m",
                "ellipse_azimuth_deg",
            ] {
                assert!(r[key].is_null(), "{formula}: {key} = {} at MD {}", r[key], r["md_m"]);
            }
            let reason = r["undefined"].as_str().unwrap();
            assert!(reason.contains("term EVIL") && reason.contains(why), "{reason}");
        }
    }

    // CSV: empty cells, never 0.
    let mut args = base.to_vec();
    args.extend(["--format", "csv", "-q"]);
    let (code, out, _) = run(&args);
    assert_eq!(code, 1);
    // After the metadata block: the header, then the rows.
    let mut lines = out.lines().skip_while(|l| l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let sigma = header.iter().position(|h| *h == "sigma_tvd_m").unwrap();
    let row: Vec<&str> = lines.nth(1).unwrap().split(',').collect();
    assert_eq!(row[0], "60");
    assert!(row[3..].iter().all(|c| c.is_empty()), "{row:?}");
    assert_eq!(row[sigma], "");

    // Table: `undefined`, and the reason under it.
    let mut args = base.to_vec();
    args.push("-q");
    let (code, out, _) = run(&args);
    assert_eq!(code, 1);
    let row60 = out.lines().find(|l| l.trim_start().starts_with("60.00")).unwrap();
    assert!(row60.contains("undefined") && !row60.contains(" 0.00 "), "{row60}");
    assert!(out.contains("undefined from MD 60.00 m: term EVIL"), "{out}");
}

#[test]
fn budget_term_one_over_zero_prints_undefined_not_zero() {
    assert_budget_undefined("1/0", "0.1", "azimuth_formula is inf");
}

#[test]
fn budget_term_ln_zero_prints_undefined_not_zero() {
    assert_budget_undefined("Ln(0)", "0.1", "azimuth_formula is -inf");
}

#[test]
fn budget_term_sqrt_minus_one_prints_undefined_not_zero() {
    assert_budget_undefined("Sqrt(-1)", "0.1", "azimuth_formula is NaN");
}

#[test]
fn budget_term_ten_to_the_400_prints_undefined_not_zero() {
    assert_budget_undefined("10^400", "0.1", "azimuth_formula is inf");
}

#[test]
fn budget_term_value_1e308_prints_undefined_not_zero() {
    assert_budget_undefined("1", "1e308", "covariance overflows: the value 1e308 deg");
}

#[test]
fn trajectory_budget_with_an_undefined_term_prints_undefined_and_fails() {
    let dir = tempfile::tempdir().unwrap();
    let model = s(&one_term_model(dir.path(), "1/0", "0.1"));
    let stations = s(&data("demo-point.stations.csv"));
    for format in ["json", "csv", "table"] {
        let (code, out, err) = run(&["trajectory", &stations, "--budget", &model, "--format", format, "-q"]);
        assert_eq!(code, 1, "{format}: {err}");
        assert!(err.contains("term EVIL") && err.contains("undefined"), "{err}");
        match format {
            "json" => {
                let doc: Value = serde_json::from_str(&out).unwrap();
                let r = &doc["stations"][1];
                assert!(r["sigma_tvd_m"].is_null() && r["ellipse_major_m"].is_null(), "{r}");
                // The coordinates do not depend on the model.
                assert!(r["tvd_m"].as_f64().unwrap() > 59.9);
            }
            "csv" => {
                let row = out.lines().filter(|l| !l.starts_with('#')).nth(2).unwrap();
                assert!(row.ends_with(",,,,,,"), "{row}");
            }
            _ => assert!(out.contains("undefined"), "{out}"),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Physical ranges (docs/LIMITS.md): the error names the key or the cell.

/// A copy of the demo log with the `gyro_dph` cell of file line `line` replaced.
fn demo_with_gyro(dir: &Path, name: &str, lines: &[usize], value: &str) -> PathBuf {
    let text = std::fs::read_to_string(data("demo-point.csv")).unwrap();
    let out: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if lines.contains(&(i + 1)) {
                let mut cells: Vec<&str> = l.split(',').collect();
                cells[3] = value;
                cells.join(",")
            } else {
                l.to_string()
            }
        })
        .collect();
    let p = dir.join(name);
    std::fs::write(&p, out.join("\n") + "\n").unwrap();
    p
}

#[test]
fn log_gyro_sample_of_1e200_dph_is_refused_naming_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let log = demo_with_gyro(dir.path(), "spike.csv", &[100], "1e200");
    for cmd in ["compass", "ingest", "survey"] {
        let (code, out, err) = run(&[cmd, &s(&log), "-q"]);
        assert_eq!(code, 1, "{cmd}: {err}");
        assert!(out.is_empty(), "{cmd}: nothing is printed: {out}");
        assert!(
            err.contains("spike.csv:100:4 (column `gyro_dph`)")
                && err.contains("out of range")
                && err.contains("`1e200`"),
            "{cmd}: {err}"
        );
    }
    // JSON Lines take the same range.
    let jsonl = dir.path().join("spike.jsonl");
    std::fs::write(
        &jsonl,
        "{\"t_s\": 0, \"gyro_dph\": 1, \"ax_g\": 0, \"ay_g\": 0, \"az_g\": 1}\n\
         {\"t_s\": 1, \"gyro_dph\": 1e200, \"ax_g\": 0, \"ay_g\": 0, \"az_g\": 1}\n",
    )
    .unwrap();
    let (code, _, err) = run(&["ingest", &s(&jsonl), "-q"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("spike.jsonl:2:2 (column `gyro_dph`)") && err.contains("out of range"),
        "{err}"
    );
}

#[test]
fn log_accel_temperature_and_frame_beyond_their_ranges_are_refused_naming_the_cell() {
    let dir = tempfile::tempdir().unwrap();
    let head = "t_s,depth_m,frame_deg,gyro_dph,ax_g,ay_g,az_g,temp_c\n0,0,0,1,0,0,1,20\n";
    for (row, col, name) in [
        ("1,0,0,1,0,2000,1,20", 6, "ay_g"),
        ("1,0,1e15,1,0,0,1,20", 3, "frame_deg"),
        ("1,0,0,1,0,0,1,300", 8, "temp_c"),
        ("1,0,0,1,0,0,1,-100", 8, "temp_c"),
        ("1,1e6,0,1,0,0,1,20", 2, "depth_m"),
        ("1e11,0,0,1,0,0,1,20", 1, "t_s"),
    ] {
        let p = dir.path().join("r.csv");
        std::fs::write(&p, format!("{head}{row}\n")).unwrap();
        let (code, _, err) = run(&["ingest", &s(&p), "-q"]);
        assert_eq!(code, 1, "{row}");
        assert!(
            err.contains(&format!("r.csv:3:{col} (column `{name}`)")) && err.contains("out of range"),
            "{row}: {err}"
        );
    }
    // At the edge of a range: data.
    let p = dir.path().join("ok.csv");
    std::fs::write(&p, format!("{head}1,0,0,3.6e7,0,1000,1,250\n")).unwrap();
    assert_eq!(run(&["ingest", &s(&p), "-q"]).0, 0);
}

fn calibration_refused(text: &str, key: &str) {
    let dir = tempfile::tempdir().unwrap();
    let cal = dir.path().join("probe.cal.json");
    std::fs::write(&cal, text).unwrap();
    let (code, out, err) = run(&["compass", &s(&data("demo-point.csv")), "--calibration", &s(&cal), "-q"]);
    assert_eq!(code, 1, "{text}: {err}");
    assert!(out.is_empty());
    assert!(
        err.contains("probe.cal.json") && err.contains(&format!("`{key}`")) && err.contains("out of range"),
        "{text}: {err}"
    );
}

#[test]
fn calibration_gyro_bias_1e308_is_refused_naming_the_key() {
    calibration_refused(r#"{"gyro_bias_dph": 1e308}"#, "gyro_bias_dph");
}

#[test]
fn calibration_gyro_scale_1e300_is_refused_naming_the_key() {
    calibration_refused(r#"{"gyro_scale": 1e300}"#, "gyro_scale");
}

#[test]
fn calibration_frame_offset_1e15_is_refused_naming_the_key() {
    calibration_refused(r#"{"frame_offset_deg": 1e15}"#, "frame_offset_deg");
}

#[test]
fn positions_file_with_1e300_is_refused_naming_the_cell() {
    let dir = tempfile::tempdir().unwrap();
    let summary = dir.path().join("demo.positions.csv");
    let (code, _, err) = run(&["ingest", &s(&data("demo-point.csv")), "-o", &s(&summary), "-q"]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&summary).unwrap();
    let header_line = text.lines().position(|l| l.starts_with("station,")).unwrap() + 1;
    for (col, name) in [(6, "gyro_dph"), (9, "az_g"), (4, "t_s")] {
        let bad: Vec<String> = text
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if i + 1 == header_line + 3 {
                    let mut cells: Vec<&str> = l.split(',').collect();
                    cells[col - 1] = "1e300";
                    cells.join(",")
                } else {
                    l.to_string()
                }
            })
            .collect();
        let p = dir.path().join("bad.positions.csv");
        std::fs::write(&p, bad.join("\n") + "\n").unwrap();
        let (code, out, err) = run(&["compass", &s(&p), "-q"]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(out.is_empty());
        let at = format!("bad.positions.csv:{}:{col} (column `{name}`)", header_line + 3);
        assert!(
            err.contains(&at) && err.contains("out of range") && err.contains("1e300"),
            "{name}: {err}"
        );
    }
}

/// A copy of the demo log with metadata `line` added after the kind line.
fn demo_with_metadata(dir: &Path, line: &str) -> PathBuf {
    let text = std::fs::read_to_string(data("demo-point.csv")).unwrap();
    let key = line.split('=').next().unwrap().trim();
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| !(l.starts_with('#') && l.contains(key)))
        .collect();
    let p = dir.join("meta.csv");
    let mut out = vec![kept[0].to_string(), format!("# {line}")];
    out.extend(kept[1..].iter().map(|l| l.to_string()));
    std::fs::write(&p, out.join("\n") + "\n").unwrap();
    p
}

#[test]
fn metadata_gravity_0_minus_9_8_and_1e308_are_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    for v in ["0", "-9.8", "1e308"] {
        let log = demo_with_metadata(dir.path(), &format!("gravity_mps2 = {v}"));
        let (code, out, err) = run(&["compass", &s(&log), "-q"]);
        assert_eq!(code, 1, "{v}: {err}");
        assert!(out.is_empty());
        assert!(
            err.contains("meta.csv")
                && err.contains("`gravity_mps2`")
                && err.contains("out of range")
                && err.contains(v),
            "{v}: {err}"
        );
    }
}

#[test]
fn metadata_tau_minus_1_and_0_are_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    for v in ["-1", "0"] {
        let log = demo_with_metadata(dir.path(), &format!("tau_s = {v}"));
        for cmd in ["compass", "ingest"] {
            let (code, _, err) = run(&[cmd, &s(&log), "-q"]);
            assert_eq!(code, 1, "{cmd} {v}: {err}");
            assert!(
                err.contains("`tau_s`") && err.contains("out of range"),
                "{cmd} {v}: {err}"
            );
        }
    }
}

#[test]
fn qc_sigmas_nan_inf_minus_one_and_zero_are_usage_errors() {
    let log = s(&data("demo-point.csv"));
    for v in ["nan", "inf", "-1", "0"] {
        for cmd in ["compass", "survey"] {
            let flag = format!("--qc-sigmas={v}");
            let (code, out, err) = run(&[cmd, &log, &flag, "-q"]);
            assert_eq!(code, 2, "{cmd} {flag}: {err}");
            assert!(out.is_empty());
            assert!(err.contains("--qc-sigmas"), "{cmd} {flag}: {err}");
        }
    }
    assert_eq!(run(&["compass", &log, "--qc-sigmas", "2.5", "-q"]).0, 0);
}

// ---------------------------------------------------------------------------------------
// A stations file above MD 0.

#[test]
fn stations_file_starting_at_md_minus_100_needs_a_tie_in() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("neg.stations.csv");
    std::fs::write(
        &p,
        "# latitude_deg = 60\nmd_m,inclination_deg,azimuth_deg\n-100,0,0\n0,0,0\n100,10,45\n",
    )
    .unwrap();
    let file = s(&p);
    // Without a tie-in the hole starts at MD 0: a station above it is refused, not put at a
    // TVD of 0 with MD 0 at 100 m.
    for args in [
        vec!["trajectory", file.as_str()],
        vec!["budget", "--stations", file.as_str(), "--model", "probe"],
    ] {
        let (code, out, err) = run(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(out.is_empty());
        assert!(
            err.contains("first station (MD -100 m) is above MD 0") && err.contains("tie-in"),
            "{args:?}: {err}"
        );
    }
    // With a tie-in at it, the listing starts at the first station's MD with the tie-in's
    // TVD, and MD 0 is 100 m below it.
    let doc = json(&["trajectory", &file, "--tie-in=-100,0,0,-100", "--format", "json", "-q"]);
    let all = doc["stations"].as_array().unwrap();
    // The tie-in is the listing's first row; the stations follow.
    assert_eq!(all[0]["tie_in"], true);
    let st = &all[1..];
    assert_eq!(
        (st[0]["md_m"].as_f64(), st[0]["tvd_m"].as_f64()),
        (Some(-100.0), Some(-100.0))
    );
    assert_eq!(
        (st[1]["md_m"].as_f64(), st[1]["tvd_m"].as_f64()),
        (Some(0.0), Some(0.0))
    );
    assert!((st[2]["tvd_m"].as_f64().unwrap() - 99.4931).abs() < 1e-3, "{}", st[2]);
}

// ---------------------------------------------------------------------------------------
// Robust averaging of a position.

/// The answer of each station of a `compass --format json` document: (azimuth or heading,
/// its sigma), deg.
fn answers(doc: &Value) -> Vec<(f64, f64)> {
    doc["stations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| match s["azimuth_deg"].as_f64() {
            Some(a) => (a, s["sigma_azimuth_deg"].as_f64().unwrap()),
            None => (
                s["heading_deg"].as_f64().unwrap(),
                s["sigma_heading_deg"].as_f64().unwrap(),
            ),
        })
        .collect()
}

fn wrap180(d: f64) -> f64 {
    (d + 180.0).rem_euclid(360.0) - 180.0
}

/// The azimuths (headings for stations 1 and 2, vertical) `compass data/demo-point.csv`
/// gave before the robust averaging, deg.
const DEMO_ANSWERS_DEG: [f64; 26] = [
    225.36882862000593,
    142.0199052875174,
    187.437755912161,
    140.16400691978782,
    94.8299617234554,
    62.323162589595555,
    44.87242280013428,
    46.04963324824352,
    46.37715517495812,
    46.37372960270779,
    47.65539593916175,
    49.8586563726757,
    51.87808933410698,
    53.61774090488864,
    56.210101298629944,
    58.556295105387335,
    59.64550149539746,
    63.45135584403555,
    66.48511041495746,
    67.88883394105171,
    69.65667819334912,
    72.96967016054106,
    74.90894181419775,
    76.51617010360732,
    78.18649371865959,
    79.08495958004563,
];

#[test]
fn demo_answers_are_unchanged_by_the_robust_averaging() {
    let doc = json(&["compass", &s(&data("demo-point.csv")), "--format", "json", "-q"]);
    for (i, ((got, _), want)) in answers(&doc).iter().zip(DEMO_ANSWERS_DEG).enumerate() {
        assert!((got - want).abs() < 1e-9, "station {}: {got} against {want}", i + 1);
    }
    for st in doc["stations"].as_array().unwrap() {
        assert_eq!(st["rejected_samples"], 0, "{st}");
        assert!(!st["qc"].as_array().unwrap().iter().any(|f| f == "outliers"));
    }
}

#[test]
fn one_1000_dph_spike_moves_no_heading_and_is_counted() {
    let dir = tempfile::tempdir().unwrap();
    // Line 100 is the middle of station 1's first position (t = 17.8 s, the frame at 0).
    let log = demo_with_gyro(dir.path(), "spike.csv", &[100], "1000");
    let clean = json(&["compass", &s(&data("demo-point.csv")), "--format", "json", "-q"]);
    let spiked = json(&["compass", &s(&log), "--format", "json", "-q"]);
    let (a, b) = (answers(&clean), answers(&spiked));
    let (h0, sigma) = a[0];
    let (h1, _) = b[0];
    // Without the robust mean the spike moved this heading by 12 deg (24 sigma).
    assert!(
        wrap180(h1 - h0).abs() < 0.05 * sigma,
        "{h1} against {h0} (sigma {sigma})"
    );
    assert_eq!(spiked["stations"][0]["rejected_samples"], 1);
    assert_eq!(spiked["stations"][0]["qc"], clean["stations"][0]["qc"]);
    for (i, st) in spiked["stations"].as_array().unwrap().iter().enumerate().skip(1) {
        assert_eq!(st["rejected_samples"], 0, "station {}", i + 1);
        assert!((b[i].0 - a[i].0).abs() < 1e-12, "station {}", i + 1);
    }
    // The table says so; the position summary counts it.
    let (code, table, _) = run(&["compass", &s(&log), "-q"]);
    assert_eq!(code, 0);
    assert!(
        table.contains("station 1: 1 sample left out of the position means as outliers"),
        "{table}"
    );
    let summary = dir.path().join("spike.positions.csv");
    assert_eq!(run(&["ingest", &s(&log), "-o", &s(&summary), "-q"]).0, 0);
    let text = std::fs::read_to_string(&summary).unwrap();
    let mut rows = text.lines().skip_while(|l| !l.starts_with("station,"));
    assert!(rows.next().unwrap().ends_with(",samples,duration_s,rejected"));
    assert!(rows.next().unwrap().ends_with(",1"), "{text}");
    // Read back, the summary gives the same answer and count.
    let back = json(&["compass", &s(&summary), "--format", "json", "-q"]);
    assert_eq!(back["stations"][0]["rejected_samples"], 1);
    assert!(wrap180(answers(&back)[0].0 - h1).abs() < 1e-3);
}

#[test]
fn injected_spikes_leave_every_answer_within_its_sigma_of_the_clean_one_and_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    // A spike in one position of every station, the position shifting from station to
    // station: in the middle of the k-th rest of the frame (a run of one frame reading at
    // one depth).
    let rests = rest_middles();
    assert_eq!(rests.len(), 26 * 5);
    let spikes: Vec<usize> = (0..26).map(|k| rests[5 * k + k % 5]).collect();
    let log = demo_with_gyro(dir.path(), "spikes.csv", &spikes, "-4000");
    let clean = json(&["compass", &s(&data("demo-point.csv")), "--format", "json", "-q"]);
    let spiked = json(&["compass", &s(&log), "--format", "json", "-q"]);
    let truth = std::fs::read_to_string(data("demo-point.truth.csv")).unwrap();
    let truth: Vec<Vec<String>> = truth
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let mut counted = 0;
    for (i, ((got, sigma), (was, _))) in answers(&spiked).into_iter().zip(answers(&clean)).enumerate() {
        let st = &spiked["stations"][i];
        counted += st["rejected_samples"].as_u64().unwrap();
        let true_deg: f64 = if st["azimuth_deg"].is_null() {
            truth[i][5].parse().unwrap()
        } else {
            truth[i][3].parse().unwrap()
        };
        // The spike replaced one sample: the mean lacks that sample's own noise, which
        // moves it by z / sqrt(n) of its sigma (n about 250 samples: under 0.2 for z < 3).
        assert!(
            wrap180(got - was).abs() < 0.2 * sigma,
            "station {}: {got} against {was}",
            i + 1
        );
        assert!(
            wrap180(got - true_deg).abs() < 3.0 * sigma,
            "station {}: {got} against the truth {true_deg}",
            i + 1
        );
    }
    // Every spike is counted, and nothing else.
    assert_eq!(counted, 26);
}

/// The file lines (1-based) in the middle of each rest of the demo log's frame: runs of
/// one `frame_deg` and `depth_m` longer than 30 s (150 samples at 5 Hz).
fn rest_middles() -> Vec<usize> {
    let text = std::fs::read_to_string(data("demo-point.csv")).unwrap();
    let mut out = Vec::new();
    let mut run: Option<(usize, String)> = None;
    let mut close = |start: usize, end: usize| {
        if end - start >= 150 {
            out.push((start + end) / 2);
        }
    };
    let mut last = 0;
    for (i, l) in text.lines().enumerate() {
        let line = i + 1;
        if l.starts_with('#') || l.starts_with("t_s") {
            continue;
        }
        let cells: Vec<&str> = l.split(',').collect();
        let key = format!("{},{}", cells[1], cells[2]);
        match &run {
            Some((_, k)) if *k == key => {}
            Some((start, _)) => {
                close(*start, line - 1);
                run = Some((line, key));
            }
            None => run = Some((line, key)),
        }
        last = line;
    }
    if let Some((start, _)) = run {
        close(start, last);
    }
    out
}

#[test]
fn many_spikes_in_one_position_fail_qc_outliers() {
    let dir = tempfile::tempdir().unwrap();
    // 20 samples of station 1's first position (10 % of its 200).
    let lines: Vec<usize> = (60..140).step_by(4).collect();
    let log = demo_with_gyro(dir.path(), "noisy.csv", &lines, "900");
    let doc = json(&["compass", &s(&log), "--format", "json", "-q"]);
    let st = &doc["stations"][0];
    assert_eq!(st["rejected_samples"], 20);
    assert!(st["qc"].as_array().unwrap().iter().any(|f| f == "outliers"), "{st}");
    let (_, table, _) = run(&["compass", &s(&log), "-q"]);
    assert!(table.contains("QC `outliers`"), "{table}");
}

#[test]
fn simulated_gaussian_stations_leave_no_sample_out() {
    let dir = tempfile::tempdir().unwrap();
    let stations = dir.path().join("w.stations.csv");
    std::fs::write(
        &stations,
        "md_m,inclination_deg,azimuth_deg\n100,5,30\n200,20,80\n300,35,140\n400,50,200\n500,65,260\n600,30,320\n",
    )
    .unwrap();
    let log = dir.path().join("g.csv");
    let (code, _, err) = run(&[
        "simulate",
        "point",
        "--stations",
        &s(&stations),
        "--sensor",
        &s(&data("demo-point.sensor.json")),
        "--latitude",
        "61.2",
        "--rate",
        "50",
        "--tau",
        "40",
        "--seed",
        "11",
        "-o",
        &s(&log),
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let doc = json(&["compass", &s(&log), "--format", "json", "-q"]);
    let st = doc["stations"].as_array().unwrap();
    assert_eq!(st.len(), 6);
    // 6 stations x 5 positions x 2000 samples x 4 channels: at 6 robust sigmas about 5e-4
    // would be left out by chance.
    for s in st {
        assert_eq!(s["rejected_samples"], 0, "{s}");
        assert!(!s["qc"].as_array().unwrap().iter().any(|f| f == "outliers"));
    }
}
