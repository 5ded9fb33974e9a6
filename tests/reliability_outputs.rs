//! The output side's reliability: an output never replaces an input or another output
//! (`io::output::Guard`), the temporary is created exclusively under an unpredictable name,
//! and no temporary is left behind on an error or a signal; `simulate` refuses plans it
//! could not sensibly write. Each test runs the real binary on real files in a tempdir.

mod common;

use common::{bin, root};
use std::path::{Path, PathBuf};

/// The bundled file `data/NAME`.
fn data(name: &str) -> PathBuf {
    root().join("data").join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Copies the bundled `data/NAME` into `dir`.
fn copy(dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::copy(data(name), &p).unwrap();
    p
}

/// A calibration file (docs/FORMATS.md section 4) in `dir`.
fn calibration(dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, "{\"gyro_bias_dph\": 1.5}\n").unwrap();
    p
}

/// The demo log in `dir` with a `# calibration = NAME` line (and that calibration beside it).
fn log_naming_calibration(dir: &Path, cal: &str) -> (PathBuf, PathBuf) {
    let text = std::fs::read_to_string(data("demo-point.csv")).unwrap();
    let text = text.replacen(
        "# mode = point\n",
        &format!("# mode = point\n# calibration = {cal}\n"),
        1,
    );
    let log = dir.join("demo.csv");
    std::fs::write(&log, text).unwrap();
    (log, calibration(dir, cal))
}

/// Runs the binary in `cwd` with `args`; the exit code and stderr.
fn run_in(cwd: &Path, args: &[&str]) -> (Option<i32>, String) {
    let out = bin().current_dir(cwd).args(args).output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// [`run_in`] for a command that must end by itself within `secs` seconds: killed (and the
/// test failed) if it does not, so a regression cannot fill the disk.
fn run_bounded(cwd: &Path, args: &[&str], secs: u64) -> (Option<i32>, String) {
    use std::io::Read;
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let mut child = Command::new(env!("CARGO_BIN_EXE_gyrosurvey"))
        .current_dir(cwd)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?}: still running after {secs} s (not refused)");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    (status.code(), err)
}

/// Asserts that `args` (run in `cwd`) are refused with exit 1 and a message that `what` is
/// the file named by `role`, and that `file` is byte for byte what it was.
fn assert_refused(cwd: &Path, args: &[&str], what: &str, role: &str, file: &Path) {
    let before = std::fs::read(file).unwrap();
    let (code, err) = run_in(cwd, args);
    assert_eq!(code, Some(1), "{args:?}: {err}");
    let want = format!("refusing to write {what}: it is {role}");
    assert!(err.contains(&want), "{args:?}: wanted `{want}` in: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert_eq!(
        std::fs::read(file).unwrap(),
        before,
        "{args:?}: {} changed",
        file.display()
    );
}

/// The names in `dir` (sorted).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

const SENSOR_ROLE: &str = "the --sensor file of this command";
const CALIBRATION_ROLE: &str = "the --calibration file of this command";

#[test]
fn compass_output_onto_the_sensor_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sensor = copy(dir.path(), "demo-point.sensor.json");
    let log = data("demo-point.csv");
    assert_refused(
        dir.path(),
        &["compass", s(&log), "--sensor", s(&sensor), "-o", s(&sensor)],
        s(&sensor),
        SENSOR_ROLE,
        &sensor,
    );
}

#[test]
fn output_onto_the_calibration_file_is_refused_by_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let cal = calibration(dir.path(), "c.json");
    let log = data("demo-point.csv");
    let stations = data("demo-point.stations.csv");
    for cmd in ["survey", "ingest", "allan", "continuous", "compass", "budget"] {
        assert_refused(
            dir.path(),
            &[cmd, s(&log), "--calibration", s(&cal), "-o", s(&cal)],
            s(&cal),
            CALIBRATION_ROLE,
            &cal,
        );
    }
    assert_refused(
        dir.path(),
        &["trajectory", s(&stations), "--calibration", s(&cal), "-o", s(&cal)],
        s(&cal),
        CALIBRATION_ROLE,
        &cal,
    );
    assert_refused(
        dir.path(),
        &[
            "compare",
            s(&stations),
            s(&stations),
            "--calibration",
            s(&cal),
            "-o",
            s(&cal),
        ],
        s(&cal),
        CALIBRATION_ROLE,
        &cal,
    );
}

#[test]
fn survey_report_onto_the_sensor_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sensor = copy(dir.path(), "demo-point.sensor.json");
    let log = data("demo-point.csv");
    assert_refused(
        dir.path(),
        &["survey", s(&log), "--sensor", s(&sensor), "--report", s(&sensor)],
        s(&sensor),
        SENSOR_ROLE,
        &sensor,
    );
}

/// The calibration a log's `# calibration = ...` line names is an input too, found only by
/// reading the log: refused before any output is created.
#[test]
fn output_onto_the_calibration_the_log_metadata_names_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (log, cal) = log_naming_calibration(dir.path(), "probe.cal.json");
    let role = format!(
        "the calibration that the metadata of {} names (an input of this command)",
        log.display()
    );
    let cases: Vec<Vec<&str>> = vec![
        vec!["compass", s(&log), "-o", s(&cal)],
        vec!["ingest", s(&log), "-o", s(&cal)],
        vec!["survey", s(&log), "-o", s(&cal)],
        vec!["survey", s(&log), "--report", s(&cal)],
        vec!["budget", s(&log), "-o", s(&cal)],
        vec!["compare", s(&log), s(&log), "-o", s(&cal)],
    ];
    for args in &cases {
        assert_refused(dir.path(), args, s(&cal), &role, &cal);
        assert_eq!(names(dir.path()), ["demo.csv", "probe.cal.json"], "{args:?}");
    }
    // Named relative to the log's folder, given here by another spelling.
    let other = dir.path().join(".").join("probe.cal.json");
    assert_refused(
        dir.path(),
        &["compass", s(&log), "--format", "csv", "-o", s(&other)],
        s(&other),
        &role,
        &cal,
    );
}

/// `-o X --plot X`: one output would replace the other.
#[test]
fn output_and_plot_naming_one_file_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let x = dir.path().join("x.svg");
    std::fs::write(&x, "before\n").unwrap();
    let log = data("demo-point.csv");
    let stations = data("demo-point.stations.csv");
    let role = "also the --plot output of this command";
    for args in [
        vec!["trajectory", s(&stations), "-o", s(&x), "--plot", s(&x)],
        vec!["allan", s(&log), "-o", s(&x), "--plot", s(&x)],
        vec!["budget", "--stations", s(&stations), "-o", s(&x), "--plot", s(&x)],
        vec!["compare", s(&stations), s(&stations), "-o", s(&x), "--plot", s(&x)],
    ] {
        assert_refused(dir.path(), &args, s(&x), role, &x);
        assert_eq!(names(dir.path()), ["x.svg"], "{args:?}");
    }
}

/// Two spellings of one file not yet there (`x.svg`, `./x.svg`) are one output.
#[test]
fn two_spellings_of_one_new_output_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let stations = data("demo-point.stations.csv");
    let (code, err) = run_in(
        dir.path(),
        &["trajectory", s(&stations), "-o", "x.svg", "--plot", "./x.svg"],
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("refusing to write x.svg: it is also the --plot output of this command"),
        "{err}"
    );
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
}

/// A symlink to an input, or the input spelled through `sub/..`, is the input.
#[cfg(unix)]
#[test]
fn a_symlink_or_another_spelling_of_an_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sensor = copy(dir.path(), "demo-point.sensor.json");
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink(&sensor, &link).unwrap();
    let log = data("demo-point.csv");
    for out in ["link.json", "./demo-point.sensor.json", "sub/../demo-point.sensor.json"] {
        assert_refused(
            dir.path(),
            &["compass", s(&log), "--sensor", "demo-point.sensor.json", "-o", out],
            out,
            SENSOR_ROLE,
            &sensor,
        );
    }
    // The log itself through a link.
    let log_link = dir.path().join("log.csv");
    std::os::unix::fs::symlink(&log, &log_link).unwrap();
    let before = std::fs::read(&log).unwrap();
    let (code, err) = run_in(dir.path(), &["compass", s(&log), "-o", "log.csv"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("refusing to write log.csv: it is the input of this command"),
        "{err}"
    );
    assert_eq!(std::fs::read(&log).unwrap(), before);
}

/// `device station --resume` appends to an existing log: never to one of its inputs.
#[test]
fn device_log_onto_the_calibration_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cal = calibration(dir.path(), "c.json");
    assert_refused(
        dir.path(),
        &[
            "device",
            "station",
            "--port",
            "/dev/null",
            "-o",
            s(&cal),
            "--resume",
            "--tau",
            "1",
            "--calibration",
            s(&cal),
        ],
        s(&cal),
        CALIBRATION_ROLE,
        &cal,
    );
}

/// The old temporary was `.NAME.tmpPID`, opened with `File::create`: a symlink planted
/// under that name redirected the write to its target, and the output became the link.
#[cfg(unix)]
#[test]
fn a_symlink_planted_at_the_old_temporary_name_is_not_followed() {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("victim.txt");
    std::fs::write(&target, "precious\n").unwrap();
    let out = dir.path().join("out.csv");
    // Reading the log from standard input holds the process until the link is planted.
    let mut child = Command::new(env!("CARGO_BIN_EXE_gyrosurvey"))
        .args(["compass", "-", "--format", "csv", "-q", "-o", s(&out)])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let planted = dir.path().join(format!(".out.csv.tmp{}", child.id()));
    std::os::unix::fs::symlink(&target, &planted).unwrap();
    let log = std::fs::read(data("demo-point.csv")).unwrap();
    child.stdin.take().unwrap().write_all(&log).unwrap();
    let result = child.wait_with_output().unwrap();
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious\n");
    let meta = std::fs::symlink_metadata(&out).unwrap();
    assert!(meta.file_type().is_file(), "the output is a regular file, not a link");
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .find(|l| !l.starts_with('#'))
        .is_some_and(|header| header.starts_with("station,")));
    // The planted link is left as it was; nothing else is.
    assert!(std::fs::symlink_metadata(&planted).unwrap().file_type().is_symlink());
    let mut want = vec![
        "out.csv".to_string(),
        planted.file_name().unwrap().to_string_lossy().into_owned(),
        "victim.txt".to_string(),
    ];
    want.sort();
    assert_eq!(names(dir.path()), want);
}

/// `-o somedir`: refused, and no temporary left in it or beside it.
#[test]
fn output_onto_a_folder_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let somedir = dir.path().join("somedir");
    std::fs::create_dir(&somedir).unwrap();
    let stations = data("demo-point.stations.csv");
    let (code, err) = run_in(dir.path(), &["trajectory", s(&stations), "-o", "somedir"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("refusing to write somedir: it is a folder"), "{err}");
    assert_eq!(names(dir.path()), ["somedir"]);
    assert!(names(&somedir).is_empty());
    // A plot too (it went through its own temporary writer).
    std::fs::create_dir(dir.path().join("plots.svg")).unwrap();
    let (code, err) = run_in(dir.path(), &["trajectory", s(&stations), "--plot", "plots.svg"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("refusing to write plots.svg: it is a folder"), "{err}");
    assert_eq!(names(dir.path()), ["plots.svg", "somedir"]);
    assert!(names(&dir.path().join("plots.svg")).is_empty());
}

/// A write refused when the output is committed (here EFBIG: files limited to 1 KiB with
/// SIGXFSZ ignored, so the write fails instead of killing) left `.NAME.tmpPID` behind.
#[cfg(target_os = "linux")]
#[test]
fn a_write_error_at_commit_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let stations = data("demo-point.stations.csv");
    let out = std::process::Command::new("sh")
        .current_dir(dir.path())
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 1; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_gyrosurvey"))
        .args(["trajectory", s(&stations), "--format", "csv", "-o", "out.csv"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write out.csv"), "{err}");
    assert!(names(dir.path()).is_empty(), "left: {:?}", names(dir.path()));
}

/// The temporary's name no longer grows with the output's: a 250-character name works.
#[test]
fn an_output_name_of_250_characters_works() {
    let dir = tempfile::tempdir().unwrap();
    let stations = data("demo-point.stations.csv");
    let name = format!("{}.csv", "t".repeat(246));
    assert_eq!(name.len(), 250);
    let plot = format!("{}.png", "p".repeat(246));
    let (code, err) = run_in(
        dir.path(),
        &[
            "trajectory",
            s(&stations),
            "--format",
            "csv",
            "-o",
            &name,
            "--plot",
            &plot,
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(std::fs::read_to_string(dir.path().join(&name))
        .unwrap()
        .lines()
        .find(|l| !l.starts_with('#'))
        .is_some_and(|header| header.starts_with("md_m,")));
    assert!(std::fs::read(dir.path().join(&plot)).unwrap().starts_with(b"\x89PNG"));
    let mut want = vec![name, plot];
    want.sort();
    assert_eq!(names(dir.path()), want);
}

/// Spawns a long `simulate point` into `dir`, waits for its temporary, sends `signal` with
/// `kill`, and returns the exit status and the temporary's name.
#[cfg(unix)]
fn interrupt_simulate(dir: &Path, signal: &str) -> (std::process::ExitStatus, String) {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let log = dir.join("long.csv");
    // About 2.5 x 10^7 samples: seconds to write even in a release build.
    let mut child = Command::new(env!("CARGO_BIN_EXE_gyrosurvey"))
        .args([
            "simulate",
            "point",
            "--md",
            "100",
            "--inclination-deg",
            "20",
            "--azimuth-deg",
            "40",
            "--latitude",
            "60",
            "--rate",
            "10000",
            "--tau",
            "500",
            "-q",
            "-o",
            s(&log),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let tmp = loop {
        if let Some(n) = names(dir).into_iter().next() {
            break n;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("no temporary appeared in 60 s");
        }
        if let Ok(Some(status)) = child.try_wait() {
            panic!("simulate ended before its temporary was seen: {status}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    // Some samples written: the signal comes in the middle of the stream.
    std::thread::sleep(Duration::from_millis(300));
    let killed = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    (status, tmp)
}

#[cfg(unix)]
#[test]
fn sigint_during_simulate_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let (status, tmp) = interrupt_simulate(dir.path(), "INT");
    assert_eq!(status.code(), Some(130), "{status}");
    assert!(names(dir.path()).is_empty(), "left: {:?}", names(dir.path()));
    // The temporary's name is not the predictable `.long.csv.tmpPID`.
    assert!(tmp.starts_with(".gyrosurvey-") && tmp.ends_with(".tmp"), "{tmp}");
    assert!(!tmp.contains("long.csv"), "{tmp}");
    let (_, again) = interrupt_simulate(dir.path(), "INT");
    assert_ne!(tmp, again, "two runs drew the same temporary name");
}

#[cfg(unix)]
#[test]
fn sigterm_during_simulate_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let (status, _) = interrupt_simulate(dir.path(), "TERM");
    assert_eq!(status.code(), Some(130), "{status}");
    assert!(names(dir.path()).is_empty(), "left: {:?}", names(dir.path()));
}

/// `--tau 1e9` asked for 5 x 10^12 samples (terabytes): refused as a usage error before
/// anything is written (now by the flag's range); a plan within every flag's range that
/// still exceeds the maximum of samples (`--tau 3600 --rate 10000`) by the plan's bound.
#[test]
fn simulate_with_an_absurd_duration_is_refused_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    let truth = dir.path().join("log.truth.csv");
    let (code, err) = run_bounded(
        dir.path(),
        &[
            "simulate",
            "point",
            "--md",
            "100",
            "--inclination-deg",
            "20",
            "--azimuth-deg",
            "40",
            "--latitude",
            "60",
            "--tau",
            "1e9",
            "-o",
            s(&log),
            "--truth",
            s(&truth),
        ],
        30,
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--tau") && err.contains("at most 3600 s"), "{err}");
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
    let (code, err) = run_bounded(
        dir.path(),
        &[
            "simulate",
            "point",
            "--md",
            "100",
            "--inclination-deg",
            "20",
            "--azimuth-deg",
            "40",
            "--latitude",
            "60",
            "--tau",
            "3600",
            "--rate",
            "10000",
            "-o",
            s(&log),
            "--truth",
            s(&truth),
        ],
        30,
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--tau 3600 s") && err.contains("--rate") && err.contains("at most 50000000 samples"),
        "{err}"
    );
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
    // The continuous run: a slow --speed along the profile.
    let profile = data("demo-point.stations.csv");
    let (code, err) = run_bounded(
        dir.path(),
        &[
            "simulate",
            "continuous",
            "--profile",
            s(&profile),
            "--speed",
            "1e-6",
            "--latitude",
            "60",
            "-o",
            s(&log),
        ],
        30,
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--speed") && err.contains("at most 50000000 samples"),
        "{err}"
    );
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
}

/// Two outputs of `simulate` naming one file, and an output onto its --stations input.
#[test]
fn simulate_outputs_onto_each_other_or_an_input_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let stations = copy(dir.path(), "demo-point.stations.csv");
    let x = dir.path().join("x.csv");
    std::fs::write(&x, "before\n").unwrap();
    let base = ["simulate", "point", "--latitude", "60", "--stations", s(&stations)];
    let args: Vec<&str> = base.iter().copied().chain(["-o", s(&x), "--truth", s(&x)]).collect();
    assert_refused(dir.path(), &args, s(&x), "also the --truth output of this command", &x);
    let args: Vec<&str> = base.iter().copied().chain(["-o", s(&stations)]).collect();
    assert_refused(
        dir.path(),
        &args,
        s(&stations),
        "the --stations file of this command",
        &stations,
    );
}
