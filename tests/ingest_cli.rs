//! `gyrosurvey ingest` on good logs built here from known values: the stations and their
//! position averages come back, in every input form (CSV, JSON Lines, SI columns and
//! feet), calibrated once and only once, and the summary says what the log held.

use assert_cmd::Command;
use gyrosurvey::core::sample::StationPositions;
use gyrosurvey::io::meta::Metadata;
use gyrosurvey::io::positions::read_positions;
use gyrosurvey::units::{rps_to_dph, FOOT_M, STANDARD_GRAVITY_MPS2};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const RATE_HZ: f64 = 20.0;
const TAU_S: f64 = 10.0;
const DEPTHS_M: [f64; 2] = [250.0, 280.0];

/// The gyro at rest at a frame angle, deg/h, to the log's 4 decimals.
fn gyro_dph(frame_deg: f64) -> f64 {
    round(5.0 + 8.0 * (frame_deg.to_radians() + 0.3).sin(), 4)
}

/// The accelerometers of a probe inclined 20 deg, housing toolface 40 deg, in g.
fn accel_g(frame_deg: f64) -> [f64; 3] {
    let (th, psi) = (20f64.to_radians(), (40.0 + frame_deg).to_radians());
    [
        round(th.sin() * psi.sin(), 7),
        round(th.sin() * psi.cos(), 7),
        round(th.cos(), 7),
    ]
}

fn round(x: f64, d: i32) -> f64 {
    let k = 10f64.powi(d);
    (x * k).round() / k
}

#[derive(Clone, Copy, PartialEq)]
enum Form {
    Csv,
    JsonLines,
    /// `md_ft`, `gyro_rps`, `a*_mps2`, and extra columns.
    SiFeet,
}

/// Two point stations (frame 0, 90, 180, 270, back to 0; `TAU_S` each, 3-s turns)
/// 30 m apart, at `RATE_HZ`, with `meta` lines.
fn log_text(form: Form, meta: &[(&str, &str)]) -> String {
    let mut out = String::new();
    match form {
        Form::JsonLines => {
            let m: serde_json::Map<String, serde_json::Value> =
                meta.iter().map(|(k, v)| (k.to_string(), (*v).into())).collect();
            writeln!(out, "{}", serde_json::json!({ "meta": m })).unwrap();
        }
        _ => {
            out.push_str("# gyrosurvey-log 1\n");
            for (k, v) in meta {
                writeln!(out, "# {k} = {v}").unwrap();
            }
        }
    }
    match form {
        Form::Csv => out.push_str("t_s,depth_m,frame_deg,gyro_dph,ax_g,ay_g,az_g,temp_c\n"),
        Form::SiFeet => out.push_str("t_s,md_ft,frame_deg,gyro_rps,ax_mps2,ay_mps2,az_mps2,mark,volts_v\n"),
        Form::JsonLines => {}
    }
    let mut i = 0u64;
    let mut row = |out: &mut String, depth_m: f64, frame_deg: f64| {
        let t = i as f64 / RATE_HZ;
        i += 1;
        let (g, a) = (gyro_dph(frame_deg), accel_g(frame_deg));
        let frame = frame_deg.rem_euclid(360.0);
        match form {
            Form::Csv => writeln!(
                out,
                "{t:.2},{depth_m:.3},{frame:.4},{g:.4},{:.7},{:.7},{:.7},31.2",
                a[0], a[1], a[2]
            ),
            Form::JsonLines => writeln!(
                out,
                "{}",
                serde_json::json!({"t_s": t, "depth_m": depth_m, "frame_deg": frame, "gyro_dph": g,
                                   "ax_g": a[0], "ay_g": a[1], "az_g": a[2], "temp_c": 31.2})
            ),
            Form::SiFeet => writeln!(
                out,
                "{t:.2},{:.9},{frame:.4},{:e},{:e},{:e},{:e},\"turn, {}\",12.{}",
                depth_m / FOOT_M,
                g.to_radians() / 3600.0,
                a[0] * STANDARD_GRAVITY_MPS2,
                a[1] * STANDARD_GRAVITY_MPS2,
                a[2] * STANDARD_GRAVITY_MPS2,
                i % 3,
                i % 10
            ),
        }
        .unwrap();
    };
    let n = |s: f64| (s * RATE_HZ).round() as usize;
    for (k, &depth) in DEPTHS_M.iter().enumerate() {
        if k > 0 {
            for j in 0..n(30.0) {
                row(
                    &mut out,
                    DEPTHS_M[k - 1] + (j + 1) as f64 * (depth - DEPTHS_M[k - 1]) / n(30.0) as f64,
                    0.0,
                );
            }
        }
        let mut frame = 0.0;
        for p in 0..5 {
            for _ in 0..n(TAU_S) {
                row(&mut out, depth, frame);
            }
            if p < 4 {
                let step = if p < 3 { 90.0 } else { -270.0 };
                let m = n(3.0 * step / 90.0f64).max(1);
                for _ in 0..m {
                    frame += step / m as f64;
                    row(&mut out, depth, frame);
                }
                frame = f64::round(frame);
            }
        }
    }
    out
}

fn bin() -> Command {
    Command::cargo_bin("gyrosurvey").unwrap()
}

/// A temporary directory with `well.csv` in it, holding `text`.
fn well(text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("well.csv");
    std::fs::write(&log, text).unwrap();
    (dir, log)
}

/// `ingest LOG --format json ARGS`: the summary, after checking that the run succeeded.
fn summary(log: &Path, args: &[&str]) -> serde_json::Value {
    let out = bin()
        .arg("ingest")
        .arg(log)
        .args(["--format", "json"])
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Runs `ingest` on `log` with `-o` and returns the summary file read back.
fn ingest_to_positions(log: &Path, extra: &[&str]) -> (Metadata, Vec<StationPositions>, String) {
    let out = log.with_extension("positions.csv");
    bin()
        .arg("ingest")
        .arg(log)
        .arg("-o")
        .arg(&out)
        .args(extra)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let (meta, st) = read_positions(text.as_bytes(), "out").unwrap();
    (meta, st, text)
}

/// Every position's average is the rest value the log was built with, shifted by the
/// calibration corrections given.
fn assert_truth(stations: &[StationPositions], gyro_shift_dph: f64, ax_shift_g: f64, frame_shift_deg: f64) {
    assert_eq!(stations.len(), 2);
    for (st, md) in stations.iter().zip(DEPTHS_M) {
        assert!(st.is_complete() && st.problems.is_empty(), "{st:#?}");
        assert!((st.md_m - md).abs() < 1e-6, "{} {md}", st.md_m);
        for p in &st.positions {
            let nominal = 90.0 * ((p.position - 1) % 4) as f64;
            assert!(
                (rps_to_dph(p.gyro_rps) - (gyro_dph(nominal) + gyro_shift_dph)).abs() < 2e-6,
                "{p:?}"
            );
            let a = p.accel_mps2 / STANDARD_GRAVITY_MPS2;
            let want = accel_g(nominal);
            assert!(
                (a.x - (want[0] + ax_shift_g)).abs() < 2e-8 && (a.z - want[2]).abs() < 2e-8,
                "{p:?}"
            );
            let frame = p.frame_rad.unwrap().to_degrees() - frame_shift_deg;
            assert!(
                ((frame - nominal + 180.0).rem_euclid(360.0) - 180.0).abs() < 1e-4,
                "{p:?}"
            );
            // Held 10 s; settle, guard and the still detector's lag are not averaged.
            assert!((8.0..=TAU_S).contains(&p.duration_s.unwrap()), "{p:?}");
        }
    }
}

const META: [(&str, &str); 3] = [
    ("latitude_deg", "61.2"),
    ("probe", "VRG-42 s/n 0017"),
    ("site_code", "X7"),
];

#[test]
fn csv_log_gives_its_stations_and_keeps_its_metadata() {
    let (_dir, log) = well(&log_text(Form::Csv, &META));
    let (meta, stations, text) = ingest_to_positions(&log, &["--tau", "10"]);
    assert_truth(&stations, 0.0, 0.0, 0.0);
    assert!(text.starts_with("# gyrosurvey-positions 1\n"), "{text}");
    assert!(text.contains("\nstation,md_m,position,t_s,frame_deg,gyro_dph,ax_g,ay_g,az_g,samples"));
    assert_eq!(meta.get("latitude_deg"), Some("61.2"));
    assert_eq!(meta.get("site_code"), Some("X7"), "unknown keys are kept");
    assert_eq!(meta.get("calibrated"), None);
}

#[test]
fn json_lines_and_si_columns_give_the_same_stations() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("a.csv");
    std::fs::write(&csv, log_text(Form::Csv, &META)).unwrap();
    let (_, _, want) = ingest_to_positions(&csv, &[]);
    for (name, form) in [
        ("b.jsonl", Form::JsonLines),
        ("c.log", Form::JsonLines),
        ("d.csv", Form::SiFeet),
    ] {
        let log = dir.path().join(name);
        std::fs::write(&log, log_text(form, &META)).unwrap();
        let (_, stations, text) = ingest_to_positions(&log, &[]);
        assert_truth(&stations, 0.0, 0.0, 0.0);
        if form == Form::JsonLines {
            // Same numbers, same file (`c.log` is found to be JSON Lines from its first byte).
            assert_eq!(text, want, "{name}");
        }
    }
}

#[test]
fn calibration_is_applied_once() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("run1");
    std::fs::create_dir(&sub).unwrap();
    let cal = r#"{"gyro_bias_dph": 2.0, "accel_bias_g": [0.001, 0, 0], "frame_offset_deg": 0.5}"#;
    std::fs::write(sub.join("probe.cal.json"), cal).unwrap();

    // Named by the log's metadata, relative to the log's directory (not the working one).
    let mut meta = META.to_vec();
    meta.push(("calibration", "probe.cal.json"));
    let log = sub.join("well.csv");
    std::fs::write(&log, log_text(Form::Csv, &meta)).unwrap();
    let (m, stations, _) = ingest_to_positions(&log, &[]);
    assert_truth(&stations, -2.0, -0.001, -0.5);
    assert_eq!(m.get("calibrated"), Some("yes"));

    // --calibration overrides the metadata.
    std::fs::write(dir.path().join("other.cal.json"), r#"{"gyro_bias_dph": -1.0}"#).unwrap();
    let cal_arg = dir.path().join("other.cal.json");
    let (_, stations, _) = ingest_to_positions(&log, &["--calibration", cal_arg.to_str().unwrap()]);
    assert_truth(&stations, 1.0, 0.0, 0.0);

    // A log that says it is calibrated is not calibrated again...
    let mut meta = META.to_vec();
    meta.extend([("calibration", "probe.cal.json"), ("calibrated", "yes")]);
    let done = sub.join("done.csv");
    std::fs::write(&done, log_text(Form::Csv, &meta)).unwrap();
    let (_, stations, _) = ingest_to_positions(&done, &[]);
    assert_truth(&stations, 0.0, 0.0, 0.0);
    // ...and asking for it is refused.
    let out = dir.path().join("x.positions.csv");
    bin()
        .arg("ingest")
        .arg(&done)
        .arg("--calibration")
        .arg(&cal_arg)
        .arg("-o")
        .arg(&out)
        .assert()
        .code(1)
        .stderr(predicates::str::contains("already calibrated"));
    assert!(!out.exists());

    // A calibration the metadata names but that is not there is an error naming it.
    let mut meta = META.to_vec();
    meta.push(("calibration", "gone.cal.json"));
    std::fs::write(&done, log_text(Form::Csv, &meta)).unwrap();
    bin()
        .arg("ingest")
        .arg(&done)
        .assert()
        .code(1)
        .stderr(predicates::str::contains("gone.cal.json"));
}

#[test]
fn summary_says_what_the_log_held() {
    let text = log_text(Form::Csv, &META);
    let (_dir, log) = well(&text);
    let rows = text.lines().filter(|l| !l.starts_with('#')).count() as u64 - 1;

    let v = summary(&log, &[]);
    assert_eq!(v["records"], rows);
    assert_eq!(v["rejected_rows"], 0);
    assert_eq!(v["t_first_s"], 0.0);
    assert!((v["t_last_s"].as_f64().unwrap() - (rows - 1) as f64 / RATE_HZ).abs() < 1e-9);
    assert!((v["sample_rate_hz"].as_f64().unwrap() - RATE_HZ).abs() < 1e-6);
    assert_eq!(v["stations"].as_array().unwrap().len(), 2);
    assert_eq!(v["stations"][1]["positions"].as_array().unwrap().len(), 5);
    assert_eq!(v["stations"][1]["md_m"], 280.0);
    assert_eq!(v["tau_s"], serde_json::Value::Null);

    let table = bin()
        .arg("ingest")
        .arg(&log)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let table = String::from_utf8(table).unwrap();
    for want in [
        format!("records         {rows}"),
        "rejected rows   0".into(),
        "sample rate     20.000 Hz".into(),
        "stations found  2".into(),
        "1 2 3 4 5".into(),
    ] {
        assert!(table.contains(&want), "{want}\n{table}");
    }

    let csv = bin()
        .arg("ingest")
        .arg(&log)
        .args(["--format", "csv"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let csv = String::from_utf8(csv).unwrap();
    // The log's metadata first (without its kind line), so that a next command reads it;
    // the rounding said; then the header and the rows.
    let (meta, lines) = gyrosurvey::io::meta::read_metadata(&mut csv.as_bytes(), "summary").unwrap();
    assert_eq!(meta.kind, None, "{csv}");
    for (k, v) in META {
        assert_eq!(meta.get(k), Some(v), "{k}: {csv}");
    }
    assert_eq!(meta.get("rounded"), Some("md_m to 3 decimals"), "{csv}");
    let body: Vec<&str> = csv.lines().skip(lines as usize).collect();
    assert_eq!(body[0], "station,md_m,positions,samples,qc,problems", "{csv}");
    assert!(body[1].starts_with("1,250.000,5,"), "{csv}");
    assert_eq!(body.len(), 3, "{csv}");
}

#[test]
fn positions_held_shorter_than_tau_are_reported() {
    let mut meta = META.to_vec();
    meta.push(("tau_s", "30")); // what the probe was asked for; the log holds 10 s
    let (_dir, log) = well(&log_text(Form::Csv, &meta));
    let v = summary(&log, &[]);
    assert_eq!(v["tau_s"], 30.0);
    let problems = v["stations"][0]["problems"].as_array().unwrap();
    assert_eq!(problems.len(), 5);
    assert!(problems.iter().all(|p| p["qc"] == "short_position"), "{problems:?}");
    // --tau wins over the metadata.
    let v = summary(&log, &["--tau", "9"]);
    assert!(v["stations"][0]["problems"].as_array().unwrap().is_empty(), "{v}");
}

#[test]
fn skipped_rows_leave_the_stations_intact() {
    let text = log_text(Form::Csv, &META);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // Three bad rows in the middle of position 2 of station 1, and a cut last line.
    lines[500] = lines[500].replacen(',', ",x", 2);
    lines[501] = lines[501].replace("31.2", "NaN");
    lines[502] = lines[500 - 40].clone();
    let mut text = lines.join("\n");
    text.push_str("\n999.00,280.000,0.0");
    let (_dir, log) = well(&text);
    bin()
        .arg("ingest")
        .arg(&log)
        .assert()
        .code(1)
        .stderr(predicates::str::contains("well.csv:501:"));
    let v = summary(&log, &["--skip-bad-rows"]);
    assert_eq!(v["rejected_rows"], 4);
    let (_, stations, _) = ingest_to_positions(&log, &["--skip-bad-rows", "-q"]);
    assert_truth(&stations, 0.0, 0.0, 0.0);
}

#[test]
fn an_input_is_never_overwritten_and_bad_arguments_are_usage_errors() {
    let text = log_text(Form::Csv, &META);
    let (dir, log) = well(&text);
    bin().arg("ingest").arg(&log).arg("-o").arg(&log).assert().code(1);
    assert_eq!(std::fs::read_to_string(&log).unwrap(), text);
    bin().arg("ingest").arg(&log).args(["--tau", "0"]).assert().code(2);
    bin()
        .arg("ingest")
        .arg(&log)
        .args(["--latitude", "95"])
        .assert()
        .code(2);
    bin()
        .arg("ingest")
        .arg(dir.path().join("none.csv"))
        .assert()
        .code(1)
        .stderr(predicates::str::contains("none.csv"));
}

#[test]
fn latitude_on_the_command_line_goes_into_the_summary_file() {
    let (_dir, log) = well(&log_text(Form::Csv, &META));
    let (meta, _, _) = ingest_to_positions(&log, &["--latitude", "-33.5"]);
    assert_eq!(meta.get("latitude_deg"), Some("-33.5"));
}

/// Issue #13 item 7: an impossible `latitude_deg` in the log's metadata is refused by
/// `ingest` itself (it passed, and `compass` refused it later), naming the key; nothing is
/// written.
#[test]
fn an_impossible_latitude_in_the_metadata_is_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("lat.csv");
    let out = dir.path().join("lat.positions.csv");
    let ok = bin()
        .args([
            "simulate",
            "point",
            "--md",
            "100",
            "--inclination-deg",
            "20",
            "--azimuth-deg",
            "40",
        ])
        .args(["--latitude", "60", "-o"])
        .arg(&log)
        .output()
        .unwrap();
    assert!(ok.status.success());
    let text = std::fs::read_to_string(&log).unwrap();
    let bad: String = text
        .lines()
        .map(|l| {
            if l.starts_with("# latitude_deg") {
                "# latitude_deg = 95"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&log, bad + "\n").unwrap();
    let run = bin().arg("ingest").arg(&log).arg("-o").arg(&out).output().unwrap();
    assert_eq!(run.status.code(), Some(1));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("latitude_deg") && err.contains("95") && err.contains("lat.csv"),
        "{err}"
    );
    assert!(!out.exists(), "an output was written");
}

/// A value that rounds to zero is printed `0.000` in the table, never `-0.000`: a log whose
/// first time stamp is just below zero.
#[test]
fn the_table_never_prints_a_negative_zero() {
    let text = log_text(Form::Csv, &META);
    let header = text.find("t_s,").unwrap();
    let first_row = header + text[header..].find('\n').unwrap() + 1;
    assert!(
        text[first_row..].starts_with("0.00,"),
        "{}",
        &text[first_row..first_row + 40]
    );
    let shifted = format!("{}-0.0004,{}", &text[..first_row], &text[first_row + "0.00,".len()..]);
    let (_dir, log) = well(&shifted);
    let table = bin()
        .arg("ingest")
        .arg(&log)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let table = String::from_utf8(table).unwrap();
    assert!(table.contains("time span       0.000 .. "), "{table}");
    assert!(!table.contains("-0.0"), "{table}");
}
