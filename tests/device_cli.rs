//! The device commands through the real binary: `device emulate` in a child process on
//! a pseudo-terminal, `device info|station|stream` talking to it over the real serial
//! stack, and the processing commands reading the logs as they are (issue #6).
//!
//! The emulator's probe time runs 20 to 50 times the wall clock; nothing asserts on how
//! long anything took (the timeouts are hang guards).

mod common;

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

/// Hang guard of one command.
const GUARD: Duration = Duration::from_secs(180);

/// `gyrosurvey device emulate ARGS` in a child process; its stdout lines as they come.
struct Emulator {
    child: Child,
    lines: Receiver<String>,
}

impl Emulator {
    fn start(args: &[&str]) -> Emulator {
        let mut child = Command::new(env!("CARGO_BIN_EXE_gyrosurvey"))
            .args(["device", "emulate"])
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let out = child.stdout.take().unwrap();
        let (tx, lines) = channel();
        std::thread::spawn(move || {
            for l in BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(l).is_err() {
                    break;
                }
            }
        });
        Emulator { child, lines }
    }

    /// The next `port: PATH` line's path (the first, or the one after a reconnect).
    fn port(&self) -> String {
        let line = self.lines.recv_timeout(GUARD).expect("the emulator printed its port");
        line.strip_prefix("port: ").expect("a port line").to_string()
    }

    /// Stops it (SIGTERM) and returns what it said on stderr (its statistics).
    fn stop(mut self) -> String {
        signal(self.child.id(), "TERM");
        let mut err = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            e.read_to_string(&mut err).unwrap();
        }
        wait_guarded(&mut self.child);
        err
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{sig}"), &pid.to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

fn wait_guarded(child: &mut Child) -> std::process::ExitStatus {
    let t0 = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        assert!(t0.elapsed() < GUARD, "the process did not end");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `device station --port PORT --tau 40 -o LOG ARGS...`
fn station(port: &str, log: &Path, args: &[&str]) -> std::process::Output {
    let l = log.to_str().unwrap();
    device(&[&["station", "--port", port, "--tau", "40", "-o", l][..], args].concat())
}

fn device(args: &[&str]) -> std::process::Output {
    let mut c = common::bin();
    c.arg("device").args(args).timeout(GUARD);
    c.output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Metadata value of a log.
fn meta(log: &Path, key: &str) -> Option<String> {
    let t = std::fs::read_to_string(log).unwrap();
    let prefix = format!("# {key} = ");
    t.lines()
        .find_map(|l| l.strip_prefix(&prefix))
        .map(|v| v.trim().to_string())
}

fn ok(args: &[&str]) -> String {
    let out = common::bin().args(args).timeout(GUARD).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
    text(&out.stdout)
}

/// `text` is a document of `gyrosurvey schema NAME` (tests/schema.rs lists this one as
/// validated here): `schema_version` first, valid against the schema, no negative zero.
fn assert_valid_document(name: &str, text: &str) {
    assert!(text.starts_with("{\n  \"schema_version\": \"1.0\""), "{name}: {text}");
    let doc: serde_json::Value = serde_json::from_str(text).unwrap();
    common::assert_schema_valid(name, &doc);
    // A negative zero reads back as -0.0 (its sign bit set).
    fn negative_zero(v: &serde_json::Value) -> bool {
        match v {
            serde_json::Value::Number(n) => n.as_f64().is_some_and(|x| x == 0.0 && x.is_sign_negative()),
            serde_json::Value::Array(a) => a.iter().any(negative_zero),
            serde_json::Value::Object(m) => m.values().any(negative_zero),
            _ => false,
        }
    }
    assert!(!negative_zero(&doc), "{name}: a negative zero in {text}");
}

fn azimuth_error(station: &serde_json::Value, truth_deg: f64) -> (f64, f64) {
    let a = station["azimuth_deg"].as_f64().unwrap();
    let err = (a - truth_deg + 540.0) % 360.0 - 180.0;
    (err, station["sigma_azimuth_deg"].as_f64().unwrap())
}

const PROBE: [&str; 12] = [
    "--latitude",
    "45",
    "--inclination-deg",
    "20",
    "--azimuth-deg",
    "250",
    "--toolface-deg",
    "40",
    "--md-m",
    "500",
    "--serial",
    "VRG-42-0017",
];

#[test]
fn a_station_through_the_binaries_and_its_log_reads_everywhere() {
    let emu = Emulator::start(&[&PROBE[..], &["--time-scale", "25", "--seed", "4"]].concat());
    let port = emu.port();
    let info = device(&["info", "--port", &port, "--format", "json"]);
    assert!(info.status.success(), "{}", text(&info.stderr));
    let info_text = text(&info.stdout);
    let info: serde_json::Value = serde_json::from_str(&info_text).unwrap();
    assert_eq!(info["serial"], "VRG-42-0017");
    assert_eq!(info["protocol_version"], 1);
    assert_eq!(info["port"], port.as_str());
    assert_eq!(info["depth_m"], 500.0);
    assert_valid_document("device-info", &info_text);

    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("st.csv");
    let l = log.to_str().unwrap();
    let out = station(&port, &log, &["--latitude", "45", "--format", "json"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // Progress per position on stderr.
    let err = text(&out.stderr);
    for k in 1..=5 {
        assert!(err.contains(&format!("position {k}/5: held")), "{err}");
    }
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let st = &doc["stations"][0];
    assert_eq!(st["md_m"], 500.0);
    assert!(st["qc"].as_array().unwrap().is_empty(), "{st}");
    let (e, sigma) = azimuth_error(st, 250.0);
    assert!(e.abs() < 3.0 * sigma, "azimuth error {e} deg, sigma {sigma}");
    assert!(
        (st["inclination_deg"].as_f64().unwrap() - 20.0).abs() < 3.0 * st["sigma_inclination_deg"].as_f64().unwrap()
    );

    // The metadata records the probe, the protocol, the line and the link's counts.
    for (k, v) in [
        ("probe", "VRG-42-0017"),
        ("protocol_version", "1"),
        ("calibration_id", "CAL-EMU-NEUTRAL"),
        ("port", port.as_str()),
        ("baud", "921600"),
        ("corrupted_frames", "0"),
        ("samples_lost", "0"),
        ("latitude_deg", "45"),
    ] {
        assert_eq!(meta(&log, k).as_deref(), Some(v), "{k}");
    }
    assert!(meta(&log, "firmware").is_some());
    // Every processing command reads the log unchanged.
    assert!(ok(&["ingest", l]).contains("1 2 3 4 5"));
    let c: serde_json::Value = serde_json::from_str(&ok(&["compass", l, "--format", "json"])).unwrap();
    assert_eq!(c["stations"][0]["azimuth_deg"], st["azimuth_deg"]);
    let s: serde_json::Value = serde_json::from_str(&ok(&["survey", l, "--format", "json"])).unwrap();
    assert_eq!(s["surveys"][0]["stations"].as_array().unwrap().len(), 1);

    // A log is never replaced.
    let before = std::fs::read(&log).unwrap();
    let again = station(&port, &log, &[]);
    assert_eq!(again.status.code(), Some(1));
    assert!(text(&again.stderr).contains("--resume"), "{}", text(&again.stderr));
    assert_eq!(std::fs::read(&log).unwrap(), before);
    emu.stop();
}

#[test]
fn a_disconnect_mid_station_fails_within_the_timeout_and_resume_finishes_it() {
    let emu = Emulator::start(
        &[
            &PROBE[..],
            &[
                "--time-scale",
                "25",
                "--seed",
                "5",
                "--disconnect-after-s",
                "110",
                "--reconnect-after-s",
                "10",
            ],
        ]
        .concat(),
    );
    let port = emu.port();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("cut.csv");
    let l = log.to_str().unwrap();
    let out = station(&port, &log, &["--latitude", "45"]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(err.contains("lost the connection") && err.contains(&port), "{err}");
    // Everything received is there, and the log parses; the station is not complete.
    let body = std::fs::read_to_string(&log).unwrap();
    let done = body.matches("# device: position_done").count();
    assert!((1..5).contains(&done), "{done} positions done");
    ok(&["ingest", l]);
    let rows_before = body.lines().filter(|r| !r.starts_with('#')).count() - 1;
    assert!(rows_before > 1000);

    // The probe comes back on a new line: the station goes on in the same log.
    let port2 = emu.port();
    let out = station(&port2, &log, &["--latitude", "45", "--resume", "--format", "json"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let stations = doc["stations"].as_array().unwrap();
    assert_eq!(stations.len(), 1, "{doc}");
    assert!(stations[0]["qc"].as_array().unwrap().is_empty(), "{doc}");
    let (e, sigma) = azimuth_error(&stations[0], 250.0);
    assert!(e.abs() < 3.0 * sigma, "azimuth error {e} deg, sigma {sigma}");
    let body = std::fs::read_to_string(&log).unwrap();
    assert!(body.contains("# device: session n=2"));
    assert_eq!(body.matches("# device: position_done").count(), 5);
    assert_eq!(meta(&log, "port").as_deref(), Some(port.as_str()));
    emu.stop();
}

#[test]
fn sigint_during_a_stream_stops_the_probe_and_leaves_a_complete_log() {
    let emu = Emulator::start(&[&PROBE[..], &["--time-scale", "10"]].concat());
    let port = emu.port();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gyrosurvey"))
        .args(["device", "stream", "--port", &port, "--rate-hz", "200", "-q", "-o"])
        .arg(&log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the log to fill (it is flushed at least once a second).
    let t0 = Instant::now();
    while std::fs::read_to_string(&log).map_or(0, |t| t.lines().count()) < 3000 {
        assert!(t0.elapsed() < GUARD, "the stream wrote nothing");
        assert!(child.try_wait().unwrap().is_none(), "the stream ended by itself");
        std::thread::sleep(Duration::from_millis(50));
    }
    signal(child.id(), "INT");
    let status = wait_guarded(&mut child);
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(status.success(), "{err}");
    let body = std::fs::read_to_string(&log).unwrap();
    assert!(
        body.contains("# device: stream_stop reason=interrupted"),
        "{body:.2000}"
    );
    assert!(body.ends_with('\n'));
    let l = log.to_str().unwrap();
    let summary = ok(&["ingest", l]);
    assert!(summary.contains("records"), "{summary}");
    assert_eq!(meta(&log, "samples_lost").as_deref(), Some("0"));
    // The probe stopped sampling: every sample it sent is in the log.
    let stats = emu.stop();
    let sent: u64 = stats
        .split("\"samples_sent\":")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|n| n.parse().ok())
        .expect("the emulator's statistics");
    let rows = body.lines().filter(|r| !r.starts_with('#')).count() as u64 - 1;
    assert_eq!(rows, sent);
}

#[test]
fn a_stalled_probe_is_an_error_naming_the_port_not_a_hang() {
    let emu = Emulator::start(&[&PROBE[..], &["--time-scale", "20", "--stall-after-s", "60"]].concat());
    let port = emu.port();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("stall.csv");
    let l = log.to_str().unwrap();
    let out = station(&port, &log, &["--timeout-s", "1", "--retries", "2"]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.contains("did not answer") && err.contains(&port) && err.contains("3 tries"),
        "{err}"
    );
    ok(&["ingest", l]);
    emu.stop();
}

#[test]
fn a_continuous_run_streamed_from_the_emulator_is_processed_by_continuous() {
    let profile = common::root().join("data/vystrinskoye.profile.csv");
    let emu = Emulator::start(&[
        "--profile",
        profile.to_str().unwrap(),
        "--speed-mps",
        "2",
        "--run-at-s",
        "400",
        "--latitude",
        "61",
        "--toolface-deg",
        "30",
        "--time-scale",
        "50",
        "--seed",
        "2",
    ]);
    let port = emu.port();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("cont.csv");
    let l = log.to_str().unwrap();
    let out = device(&[
        "stream",
        "--port",
        &port,
        "--tau",
        "40",
        "--duration-s",
        "520",
        "--latitude",
        "61",
        "-o",
        l,
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(meta(&log, "mode").as_deref(), Some("continuous"));
    let doc: serde_json::Value = serde_json::from_str(&ok(&["continuous", l, "--format", "json"])).unwrap();
    let stations = doc["stations"].as_array().unwrap();
    assert!(stations.len() > 50, "{}", stations.len());
    // The deepest station, against the profile's 139 deg at 690 m.
    let last = stations.last().unwrap();
    assert!((last["md_m"].as_f64().unwrap() - 690.0).abs() < 1.0, "{last}");
    let (e, sigma) = azimuth_error(last, 139.0);
    eprintln!("continuous: azimuth error {e:.3} deg at 690 m, sigma {sigma:.3}");
    assert!(e.abs() < 3.0 * sigma, "azimuth error {e} deg, sigma {sigma}");
    let s: serde_json::Value = serde_json::from_str(&ok(&["survey", l, "--format", "json"])).unwrap();
    assert!(s["surveys"][0]["stations"].as_array().unwrap().len() > 50);
    emu.stop();
}

#[test]
fn device_usage_and_port_errors() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("x.csv");
    let l = log.to_str().unwrap();
    let out = station("/dev/no-such-port", &log, &[]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("/dev/no-such-port"), "{}", text(&out.stderr));
    assert!(!log.exists());
    // Checked before the port is opened.
    let out = device(&["station", "--port", "/dev/no-such-port", "-o", l]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let out = device(&[
        "stream",
        "--port",
        "/dev/null",
        "--rate-hz",
        "1000",
        "--baud",
        "115200",
        "-o",
        l,
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("115200"), "{}", text(&out.stderr));
    let out = device(&["emulate", "--ber", "2"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn device_flags_out_of_range_are_usage_errors_naming_the_flag_not_panics() {
    for (args, flag) in [
        (
            &["info", "--port", "/dev/null", "--timeout-s", "1e20"][..],
            "--timeout-s",
        ),
        (
            &["info", "--port", "/dev/null", "--timeout-s", "1e19"][..],
            "--timeout-s",
        ),
        (
            &["info", "--port", "/dev/null", "--retries", "4294967295"][..],
            "--retries",
        ),
        (&["emulate", "--time-scale", "1e-300"][..], "--time-scale"),
        (&["emulate", "--time-scale", "1e300"][..], "--time-scale"),
        (&["emulate", "--ber", "2"][..], "--ber"),
        (
            &["station", "--port", "/dev/null", "--tau", "inf", "-o", "x.csv"][..],
            "--tau",
        ),
        (
            &["stream", "--port", "/dev/null", "--duration-s", "0", "-o", "x.csv"][..],
            "--duration-s",
        ),
    ] {
        let out = device(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", text(&out.stderr));
        let err = text(&out.stderr);
        assert!(err.contains(flag) && !err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn sigint_stops_the_emulator_at_the_fastest_time_scale() {
    let emu = Emulator::start(&["--time-scale", "1000"]);
    let port = emu.port();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("fast.csv");
    let out = station(&port, &log, &["--latitude", "60", "-q"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let mut child = emu;
    signal(child.child.id(), "INT");
    let status = wait_guarded(&mut child.child);
    assert!(
        status.code().is_some(),
        "ended by the signal's handler, not killed: {status:?}"
    );
}

/// A station (tau 2 s) on an emulated probe with `faults`, its output and log.
fn faulty_station(faults: &[&str]) -> (std::process::Output, String) {
    let emu = Emulator::start(&[&["--time-scale", "20"][..], faults].concat());
    let port = emu.port();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("faulty.csv");
    let l = log.to_str().unwrap();
    let out = device(&[
        "station",
        "--port",
        &port,
        "--tau",
        "2",
        "--timeout-s",
        "0.5",
        "-o",
        l,
        "--latitude",
        "60",
        "-q",
    ]);
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    emu.stop();
    (out, text)
}

#[test]
fn a_probe_whose_clock_freezes_fails_the_station_and_the_stream_instead_of_hanging() {
    let (out, log) = faulty_station(&["--freeze-clock-after-s", "3"]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.contains("made no progress") && err.contains("clock has not moved"),
        "{err}"
    );
    assert!(
        log.lines().filter(|l| !l.starts_with('#')).count() > 10,
        "the log keeps the samples"
    );

    let emu = Emulator::start(&["--time-scale", "20", "--freeze-clock-after-s", "3"]);
    let port = emu.port();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("stream.csv");
    let l = log.to_str().unwrap();
    let out = device(&[
        "stream",
        "--port",
        &port,
        "--duration-s",
        "5",
        "--timeout-s",
        "0.5",
        "-o",
        l,
        "-q",
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("made no progress"), "{}", text(&out.stderr));
    assert!(log.exists());
    emu.stop();
}

#[test]
fn a_motor_that_reports_moving_for_ever_fails_the_station() {
    let (out, _) = faulty_station(&["--motor-stuck"]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.contains("did not reach") && err.contains("still reports moving"),
        "{err}"
    );
}

#[test]
fn a_sample_index_jump_or_a_lying_stop_ack_is_logged_not_counted_as_billions_lost() {
    for (fault, event) in [
        (&["--index-jump-after-s", "12"][..], "sample_index_jump"),
        (&["--index-jump-after-s", "0"][..], "sample_index_jump"),
        (&["--lying-stop-ack"][..], "implausible_stop_ack"),
    ] {
        let (out, log) = faulty_station(fault);
        assert!(out.status.success(), "{fault:?}: {}", text(&out.stderr));
        let lost: u64 = log
            .lines()
            .find_map(|l| l.strip_prefix("# samples_lost = "))
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        assert!(lost < 100, "{fault:?}: samples_lost = {lost}");
        assert!(log.contains(event), "{fault:?}: the log names the fault");
    }
}
