//! The survey pipeline as a library, through the real binary: one reading of the log
//! (`survey --report` opens it once, under strace), standard input as `-`, and the one
//! calibration rule (a calibrated position summary given `--calibration` is refused with
//! the same message by every command that reads it).

mod common;

use common::{bin, root};
use std::path::{Path, PathBuf};

fn demo() -> PathBuf {
    root().join("data/demo-point.csv")
}

/// How many times `gyrosurvey args` opens `log` (strace's openat calls that name it).
fn opens(log: &Path, args: &[&str]) -> Option<usize> {
    let Some(strace) = common::on_path("strace") else {
        common::missing_tool("strace (to count the log's openings)");
        return None;
    };
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.txt");
    let status = std::process::Command::new(strace)
        .args(["-f", "-e", "trace=openat", "-o"])
        .arg(&trace)
        .arg(env!("CARGO_BIN_EXE_gyrosurvey"))
        .args(args)
        .status()
        .unwrap();
    assert!(status.success(), "{args:?}");
    let name = log.file_name().unwrap().to_str().unwrap().to_string();
    let text = std::fs::read_to_string(&trace).unwrap();
    Some(
        text.lines()
            .filter(|l| l.contains("openat(") && l.contains(&name) && !l.contains("ENOENT"))
            .count(),
    )
}

#[test]
fn survey_with_its_report_reads_the_log_once() {
    let dir = tempfile::tempdir().unwrap();
    // A point log and a continuous run (whose report needs its speed and point stations).
    let run = dir.path().join("run.csv");
    let profile = root().join("data/vystrinskoye.profile.csv");
    bin()
        .args(["simulate", "continuous", "--profile", profile.to_str().unwrap()])
        .args([
            "--latitude",
            "61",
            "--rate",
            "10",
            "--seed",
            "3",
            "-q",
            "-o",
            run.to_str().unwrap(),
        ])
        .assert()
        .success();
    for log in [demo(), run] {
        let report = dir.path().join("r.html");
        let out = dir.path().join("o.txt");
        let args = [
            "survey",
            log.to_str().unwrap(),
            "--report",
            report.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ];
        if let Some(n) = opens(&log, &args) {
            assert_eq!(n, 1, "{} opened {n} times", log.display());
        }
        assert!(std::fs::read_to_string(&report).unwrap().contains("</html>"));
    }
}

#[test]
fn standard_input_gives_the_files_survey() {
    let text = std::fs::read(demo()).unwrap();
    for format in ["table", "json", "csv"] {
        let from_file = bin()
            .args(["survey", demo().to_str().unwrap(), "--format", format])
            .output()
            .unwrap();
        let from_pipe = bin()
            .args(["survey", "-", "--format", format])
            .write_stdin(text.clone())
            .output()
            .unwrap();
        assert!(from_file.status.success() && from_pipe.status.success());
        // The same survey; only the input's name differs (the path, or `-`).
        let name = demo().display().to_string();
        let a = String::from_utf8(from_file.stdout).unwrap().replace(&name, "-");
        let b = String::from_utf8(from_pipe.stdout).unwrap();
        assert_eq!(a, b, "--format {format}");
    }
}

#[test]
fn a_calibrated_summary_refuses_a_second_calibration_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let cal = dir.path().join("probe.cal.json");
    std::fs::write(&cal, "{\"gyro_bias_dph\": 1.0}\n").unwrap();
    // A position summary made with a calibration (`calibrated = yes`), and the raw log it
    // came from marked as calibrated too.
    let summary = dir.path().join("demo.positions.csv");
    bin()
        .args([
            "ingest",
            demo().to_str().unwrap(),
            "--calibration",
            cal.to_str().unwrap(),
        ])
        .args(["-q", "-o", summary.to_str().unwrap()])
        .assert()
        .success();
    assert!(std::fs::read_to_string(&summary).unwrap().contains("calibrated = yes"));
    let text = std::fs::read_to_string(demo()).unwrap();
    let log = dir.path().join("calibrated.csv");
    std::fs::write(&log, format!("# calibrated = yes\n{text}")).unwrap();
    let message = "already calibrated (`calibrated = yes`): a calibration is not applied twice";
    for (cmd, input) in [
        ("ingest", &log),
        ("compass", &summary),
        ("compass", &log),
        ("survey", &summary),
        ("survey", &log),
        ("continuous", &log),
    ] {
        let out = bin()
            .args([
                cmd,
                input.to_str().unwrap(),
                "--calibration",
                cal.to_str().unwrap(),
                "-q",
            ])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{cmd} {}", input.display());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{cmd} {}: {err}", input.display());
        assert!(out.stdout.is_empty(), "{cmd}: nothing written");
    }
}
