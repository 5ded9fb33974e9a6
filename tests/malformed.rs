//! The malformed-input corpus (`tests/data/bad/`, made by `make_corpus.py` there): each
//! file breaks one rule of FORMATS.md in one known place. The real binary must exit 1
//! with a message naming file, line, column and value, never panic, and leave no output
//! (nor a temporary file) behind. `--skip-bad-rows` skips and counts bad rows but not
//! problems of the whole file.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad")
}

/// Runs `ingest` in the corpus directory with `-o` into a fresh directory; returns
/// (exit code, stdout, stderr) after checking that nothing panicked.
fn ingest(args: &[&str]) -> (i32, String, String, tempfile::TempDir) {
    let out_dir = tempfile::tempdir().unwrap();
    let out = out_dir.path().join("out.positions.csv");
    let o = Command::cargo_bin("gyrosurvey")
        .unwrap()
        .current_dir(corpus())
        .arg("ingest")
        .args(args)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"),
        "{stderr}"
    );
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr,
        out_dir,
    )
}

/// The run failed with exit 1 and `message` as the first line, and wrote nothing.
fn assert_fails(args: &[&str], message: &str) {
    let (code, stdout, stderr, out_dir) = ingest(args);
    assert_eq!(code, 1, "{args:?}: {stderr}");
    assert!(stdout.is_empty(), "{stdout}");
    let first = stderr.lines().next().unwrap_or("");
    assert!(
        first.starts_with(&format!("error: {message}")),
        "{args:?}:\n  got  {first}\n  want error: {message}"
    );
    let left: Vec<_> = std::fs::read_dir(out_dir.path()).unwrap().collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
}

#[test]
fn empty_file() {
    assert_fails(&["empty.csv"], "empty.csv: empty file: no header line");
}

#[test]
fn header_only() {
    assert_fails(
        &["header-only.csv"],
        "header-only.csv:3: no samples: the log has a header but no data rows",
    );
}

#[test]
fn wrong_delimiter() {
    assert_fails(
        &["semicolons.csv"],
        "semicolons.csv:3:1: the header is one column split by `;`: wrong delimiter (a log is comma-separated): \
         `t_s;depth_m;frame_deg",
    );
}

#[test]
fn missing_required_column() {
    assert_fails(
        &["missing-column.csv"],
        "missing-column.csv:3: missing required column `ay_g` (or `ay_mps2`) (header has: t_s, depth_m",
    );
}

#[test]
fn non_numeric_value() {
    assert_fails(
        &["non-numeric.csv"],
        "non-numeric.csv:6:4 (column `gyro_dph`): not a number: `5.42x`",
    );
}

#[test]
fn nan_value() {
    assert_fails(
        &["nan.csv"],
        "nan.csv:7:5 (column `ax_g`): not a finite number (NaN and infinity are not data): `NaN`",
    );
}

#[test]
fn infinite_value() {
    assert_fails(
        &["inf.csv"],
        "inf.csv:5:7 (column `az_g`): not a finite number (NaN and infinity are not data): `-inf`",
    );
}

#[test]
fn time_going_backwards() {
    assert_fails(
        &["time-backwards.csv"],
        "time-backwards.csv:8:1 (column `t_s`): time does not increase (the previous row has t_s = 0.03): `0.02`",
    );
}

#[test]
fn truncated_last_line() {
    assert_fails(
        &["truncated.csv"],
        "truncated.csv:10:5 (column `ax_g`): truncated last line (no line end): the row has 4 of the header's 8 \
         fields: `0.06,100.000,0.0000,5.4`",
    );
}

#[test]
fn binary_garbage() {
    assert_fails(
        &["garbage.bin"],
        "garbage.bin:1:1: the header is not text (binary data?): `",
    );
}

#[test]
fn calibration_with_unknown_field() {
    assert_fails(
        &["missing-position.csv", "--calibration", "unknown-field.cal.json"],
        "unknown-field.cal.json:3:",
    );
    let (_, _, stderr, _) = ingest(&["missing-position.csv", "--calibration", "unknown-field.cal.json"]);
    assert!(stderr.contains("unknown field `gyro_bais_dph`"), "{stderr}");
}

#[test]
fn station_with_missing_position_ingests_and_reports_it() {
    let (code, stdout, stderr, out_dir) = ingest(&["missing-position.csv", "--format", "json"]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let stations = v["stations"].as_array().unwrap();
    assert_eq!(stations.len(), 2);
    assert!(stations[0]["problems"].as_array().unwrap().is_empty());
    let positions: Vec<u64> = stations[1]["positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["position"].as_u64().unwrap())
        .collect();
    assert_eq!(positions, [1, 2, 4, 5]);
    assert_eq!(stations[1]["problems"][0]["qc"], "missing_position");
    assert_eq!(stations[1]["problems"][0]["message"], "position 3 missing");
    // The summary file carries the four positions; reading it back reports the gap again.
    let text = std::fs::read_to_string(out_dir.path().join("out.positions.csv")).unwrap();
    let (_, back) = gyrosurvey::io::positions::read_positions(text.as_bytes(), "out").unwrap();
    assert_eq!(
        back[1].problems,
        [gyrosurvey::core::sample::StationProblem::MissingPosition { position: 3 }]
    );
    // The table says it too.
    let (_, table, _, _) = ingest(&["missing-position.csv"]);
    assert!(
        table.contains("1 2 4 5") && table.contains("position 3 missing"),
        "{table}"
    );
}

#[test]
fn skip_bad_rows_counts_what_it_skips() {
    for (file, records, at) in [
        ("non-numeric.csv", 5, "non-numeric.csv:6:4"),
        ("nan.csv", 5, "nan.csv:7:5"),
        ("inf.csv", 5, "inf.csv:5:7"),
        ("time-backwards.csv", 5, "time-backwards.csv:8:1"),
        ("truncated.csv", 6, "truncated.csv:10:5"),
    ] {
        let (code, stdout, stderr, out_dir) = ingest(&[file, "--skip-bad-rows", "--format", "json"]);
        assert_eq!(code, 0, "{file}: {stderr}");
        let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        assert_eq!(v["records"], records, "{file}");
        assert_eq!(v["rejected_rows"], 1, "{file}");
        assert!(v["rejected"][0].as_str().unwrap().starts_with(at), "{file}: {v}");
        assert!(
            stderr.contains("1 rows rejected") && stderr.contains(at),
            "{file}: {stderr}"
        );
        // No station in these few rows: the summary file has its header only.
        let text = std::fs::read_to_string(out_dir.path().join("out.positions.csv")).unwrap();
        assert!(text.starts_with("# gyrosurvey-positions 1\n"), "{text}");
    }
}

#[test]
fn skip_bad_rows_does_not_skip_problems_of_the_whole_file() {
    for (file, message) in [
        ("empty.csv", "empty.csv: empty file"),
        ("header-only.csv", "header-only.csv:3: no samples"),
        ("semicolons.csv", "semicolons.csv:3:1: the header is one column"),
        (
            "missing-column.csv",
            "missing-column.csv:3: missing required column `ay_g`",
        ),
        ("garbage.bin", "garbage.bin:1:1: the header is not text"),
    ] {
        assert_fails(&[file, "--skip-bad-rows"], message);
    }
}
