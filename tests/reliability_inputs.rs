//! The input side of reliability: every reader refuses an unclosed quote on its line,
//! keeps every line and small file within a stated bound (docs/FORMATS.md section 10),
//! accepts a byte-order mark once, refuses a column, metadata key or JSON key given twice,
//! refuses positions whose time goes backwards, and quotes only short excerpts (numbers
//! included) in its messages. Each test runs the real binary on real files.

mod common;

use common::{bin, root};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The outcome of a run: exit code, stdout, stderr (checked for panics).
struct Run {
    code: i32,
    stdout: Vec<u8>,
    stderr: String,
}

fn run_in(dir: &Path, args: &[&str]) -> Run {
    let o = bin()
        .current_dir(dir)
        .args(args)
        .timeout(Duration::from_secs(120))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"),
        "{args:?}: {stderr}"
    );
    Run {
        code: o.status.code().unwrap_or(-1),
        stdout: o.stdout,
        stderr,
    }
}

/// The run failed with exit 1, its message contains `want`, and is short.
fn assert_refused(r: &Run, want: &str) {
    assert_eq!(r.code, 1, "want {want:?}, got: {}", excerpt(&r.stderr));
    assert!(r.stderr.contains(want), "want {want:?}, got: {}", excerpt(&r.stderr));
    assert!(
        r.stderr.len() < 2000,
        "a message of {} bytes: {}",
        r.stderr.len(),
        excerpt(&r.stderr)
    );
}

fn excerpt(s: &str) -> String {
    s.chars().take(600).collect()
}

/// A stations file of 100 rows with a text column.
fn hundred_stations(row2: &str) -> String {
    let mut t = String::from("md_m,inclination_deg,azimuth_deg,note\n");
    for i in 0..100 {
        if i == 1 {
            t.push_str(row2);
            t.push('\n');
        } else {
            t.push_str(&format!("{},1,1,ok\n", 10 * i));
        }
    }
    t
}

/// The paper's position summary (three metadata lines, the header on line 4).
fn paper_positions() -> String {
    std::fs::read_to_string(root().join("data/paper/paper-table.positions.csv")).unwrap()
}

/// Replaces line `n` (1-based) of `text`.
fn with_line(text: &str, n: usize, line: &str) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    lines[n - 1] = line;
    lines.join("\n") + "\n"
}

/// The first `rows` data rows of the demo log, metadata and header kept: a log with
/// metadata and a few stations.
fn demo_log(rows: usize) -> String {
    let text = std::fs::read_to_string(root().join("data/demo-point.csv")).unwrap();
    let head: Vec<&str> = text.lines().collect();
    let header = head.iter().position(|l| !l.starts_with('#')).unwrap();
    head[..header + 1 + rows].join("\n") + "\n"
}

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

const BOM: &[u8] = b"\xEF\xBB\xBF";

// ---- an unclosed quote ------------------------------------------------------------

#[test]
fn unclosed_quote_in_a_stations_file_is_refused_naming_its_line() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "w.stations.csv", hundred_stations("10,1,1,\"x"));
    let r = run_in(dir.path(), &["trajectory", "w.stations.csv", "--format", "csv"]);
    assert_refused(&r, "w.stations.csv:3: a quoted field is not closed on its line");
    assert!(r.stdout.is_empty());
    // Closed, the same file reads, all 100 stations.
    write(dir.path(), "ok.stations.csv", hundred_stations("10,1,1,\"x, y\""));
    let r = run_in(dir.path(), &["trajectory", "ok.stations.csv", "--format", "csv"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    // The header and the 100 stations after the `#` block.
    let out = String::from_utf8_lossy(&r.stdout).into_owned();
    assert_eq!(out.lines().filter(|l| !l.starts_with('#')).count(), 101, "{out}");
}

#[test]
fn unclosed_quote_in_a_positions_file_is_refused_naming_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = paper_positions();
    // Line 6 is the second row (three metadata lines and the header above it).
    assert!(text.lines().nth(5).unwrap().starts_with("1,0.0,2,"));
    write(
        dir.path(),
        "p.positions.csv",
        with_line(&text, 6, "1,0.0,2,80,90,\"oops,0.0,0.0,1.0"),
    );
    let r = run_in(dir.path(), &["compass", "p.positions.csv", "--format", "json"]);
    assert_refused(&r, "p.positions.csv:6: a quoted field is not closed on its line");
    assert!(r.stdout.is_empty());
}

// ---- bounded lines and small files --------------------------------------------------

/// `args` run under a virtual-memory limit of 1 GiB (an unbounded line grows past it).
fn run_limited(dir: &Path, args: &[&str], stdin: Option<&str>) -> Run {
    let exe = assert_cmd::cargo::cargo_bin("gyrosurvey");
    let script = match stdin {
        Some(feed) => format!("ulimit -v 1048576 && {{ {feed}; }} | \"$0\" \"$@\""),
        None => "ulimit -v 1048576 && exec \"$0\" \"$@\"".to_string(),
    };
    let o = assert_cmd::Command::new("sh")
        .current_dir(dir)
        .arg("-c")
        .arg(script)
        .arg(exe)
        .args(args)
        .timeout(Duration::from_secs(120))
        .output()
        .unwrap();
    Run {
        code: o.status.code().unwrap_or(-1),
        stdout: o.stdout,
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

#[test]
fn a_line_without_newline_beyond_the_bound_is_refused_with_a_bounded_message() {
    let dir = tempfile::tempdir().unwrap();
    // 3 MiB without a line end: a log, a stations file, a positions file, a metadata line.
    let long = "x".repeat(3 << 20);
    write(dir.path(), "long.csv", &long);
    write(dir.path(), "long.stations.csv", &long);
    write(dir.path(), "meta.csv", format!("# gyrosurvey-log 1\n# probe = {long}"));
    let want = ":1: a line longer than the 1 MiB a line may have";
    for args in [
        &["ingest", "long.csv"][..],
        &["compass", "long.csv"],
        &["trajectory", "long.stations.csv"],
        &["budget", "--stations", "long.stations.csv"],
        &["compare", "long.stations.csv", "long.stations.csv"],
    ] {
        let r = run_limited(dir.path(), args, None);
        assert_refused(&r, want);
    }
    let r = run_limited(dir.path(), &["ingest", "meta.csv"], None);
    assert_refused(&r, "meta.csv:2: a line longer than the 1 MiB a line may have");
}

#[test]
fn an_endless_input_without_newline_is_refused_in_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["trajectory", "/dev/zero"][..],
        &["ingest", "/dev/zero"],
        &["compass", "/dev/zero"],
        &["budget", "--stations", "/dev/zero"],
        &["compare", "/dev/zero", "/dev/zero"],
    ] {
        let r = run_limited(dir.path(), args, None);
        assert_refused(&r, "/dev/zero:1: a line longer than the 1 MiB a line may have");
    }
    // A metadata line that never ends, from a pipe.
    let r = run_limited(
        dir.path(),
        &["ingest", "-"],
        Some("printf '# gyrosurvey-log 1\\n# probe = '; cat /dev/zero"),
    );
    assert_refused(&r, "-:2: a line longer than the 1 MiB a line may have");
}

#[test]
fn small_files_that_never_end_are_refused_naming_the_bound() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "log.csv", demo_log(400));
    let stations = root().join("data/demo-point.stations.csv");
    let stations = stations.to_str().unwrap();
    let cases: [(&[&str], &str); 5] = [
        (
            &["ingest", "log.csv", "--calibration", "/dev/zero"],
            "/dev/zero: larger than the 16 MiB a calibration file may have",
        ),
        (
            &["compass", "log.csv", "--sensor", "/dev/zero"],
            "/dev/zero: larger than the 16 MiB a sensor file may have",
        ),
        (
            &["budget", "--stations", stations, "--model", "/dev/zero"],
            "/dev/zero: larger than the 16 MiB an error-model file may have",
        ),
        (
            &["trajectory", stations, "--budget", "/dev/zero", "--latitude", "60"],
            "/dev/zero: larger than the 16 MiB an error-model file may have",
        ),
        (
            &["budget", "--stations", stations, "--allan", "/dev/zero"],
            "/dev/zero: larger than the 16 MiB an Allan result may have",
        ),
    ];
    for (args, want) in cases {
        let r = run_limited(dir.path(), args, None);
        assert_refused(&r, want);
    }
    // A log's own metadata names the endless file.
    let log = demo_log(400).replacen("# mode = point\n", "# mode = point\n# calibration = /dev/zero\n", 1);
    write(dir.path(), "named.csv", log);
    let r = run_limited(dir.path(), &["ingest", "named.csv"], None);
    assert_refused(&r, "/dev/zero: larger than the 16 MiB a calibration file may have");
    // A regular file beyond the bound is refused before it is read.
    let big = write(dir.path(), "big.cal.json", vec![b' '; (16 << 20) + 1]);
    let r = run_in(
        dir.path(),
        &["ingest", "log.csv", "--calibration", big.to_str().unwrap()],
    );
    assert_refused(&r, "big.cal.json: larger than the 16 MiB a calibration file may have");
}

// ---- the byte-order mark ------------------------------------------------------------

/// `args` (naming `name`) give the same exit and output for the file with and without a
/// byte-order mark (each in a folder of its own, under the same name).
fn same_with_bom(files: &[(&str, Vec<u8>)], args: &[&str]) {
    let plain = tempfile::tempdir().unwrap();
    let marked = tempfile::tempdir().unwrap();
    for (name, bytes) in files {
        write(plain.path(), name, bytes);
        write(marked.path(), name, [BOM, bytes].concat());
    }
    let a = run_in(plain.path(), args);
    let b = run_in(marked.path(), args);
    assert_eq!(a.code, 0, "{args:?} without a mark: {}", excerpt(&a.stderr));
    assert_eq!(b.code, 0, "{args:?} with a mark: {}", excerpt(&b.stderr));
    assert!(!a.stdout.is_empty());
    assert_eq!(
        String::from_utf8_lossy(&a.stdout),
        String::from_utf8_lossy(&b.stdout),
        "{args:?}"
    );
}

#[test]
fn a_byte_order_mark_before_a_logs_metadata_is_accepted() {
    same_with_bom(
        &[("log.csv", demo_log(3000).into_bytes())],
        &["ingest", "log.csv", "--format", "json"],
    );
    // The same log as JSON Lines behind its `#` metadata.
    let csv = demo_log(3000);
    let mut lines = csv.lines();
    let mut jsonl = String::new();
    let header: Vec<&str> = loop {
        let l = lines.next().unwrap();
        if l.starts_with('#') {
            jsonl.push_str(l);
            jsonl.push('\n');
        } else {
            break l.split(',').collect();
        }
    };
    for l in lines {
        let cells: Vec<String> = header
            .iter()
            .zip(l.split(','))
            .map(|(k, v)| format!("\"{k}\": {v}"))
            .collect();
        jsonl.push_str(&format!("{{{}}}\n", cells.join(", ")));
    }
    same_with_bom(
        &[("log.jsonl", jsonl.into_bytes())],
        &["ingest", "log.jsonl", "--format", "json"],
    );
}

#[test]
fn a_byte_order_mark_before_a_stations_file_is_accepted() {
    let s = std::fs::read(root().join("data/demo-point.stations.csv")).unwrap();
    same_with_bom(
        &[("w.stations.csv", s)],
        &["trajectory", "w.stations.csv", "--format", "csv"],
    );
}

#[test]
fn a_byte_order_mark_before_a_positions_file_is_accepted() {
    same_with_bom(
        &[("p.positions.csv", paper_positions().into_bytes())],
        &["compass", "p.positions.csv", "--format", "json", "--method", "paper"],
    );
}

#[test]
fn a_byte_order_mark_before_a_calibration_or_sensor_file_is_accepted() {
    let cal = b"{\"gyro_bias_dph\": 0.5, \"gyro_g_sensitivity_dph_per_g\": [0.1, -0.1, 0.05]}".to_vec();
    let log = demo_log(3000).into_bytes();
    same_with_bom(
        &[("log.csv", log.clone()), ("c.cal.json", cal)],
        &["ingest", "log.csv", "--calibration", "c.cal.json", "--format", "json"],
    );
    let sensor = std::fs::read(root().join("data/demo-point.sensor.json")).unwrap();
    let log_dir = tempfile::tempdir().unwrap();
    let log_path = write(log_dir.path(), "log.csv", &log);
    let log_path = log_path.to_str().unwrap().to_string();
    same_with_bom(
        &[("s.sensor.json", sensor)],
        &["compass", &log_path, "--sensor", "s.sensor.json", "--format", "json"],
    );
    let model = std::fs::read(root().join("data/models/probe-point.model.json")).unwrap();
    let stations = root().join("data/demo-point.stations.csv");
    same_with_bom(
        &[("m.model.json", model)],
        &[
            "budget",
            "--stations",
            stations.to_str().unwrap(),
            "--model",
            "m.model.json",
            "--format",
            "json",
        ],
    );
}

// ---- names given twice --------------------------------------------------------------

/// A log header of the five required columns and `n` extra ones (`c0`, `c1`, ...).
fn wide_header(n: usize) -> String {
    let extra: Vec<String> = (0..n).map(|i| format!("c{i}")).collect();
    format!("t_s,gyro_dph,ax_g,ay_g,az_g,{}", extra.join(","))
}

#[test]
fn a_header_of_100000_columns_with_one_duplicate_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let n = 100_000;
    let empty = ",".repeat(n);
    // Duplicate-free: read (linear in the columns; no timing asserted).
    let rows: String = (0..5).map(|i| format!("{i},1,0,0,1{empty}\n")).collect();
    write(dir.path(), "wide.csv", format!("{}\n{rows}", wide_header(n)));
    let r = run_in(dir.path(), &["ingest", "wide.csv", "--format", "json"]);
    assert_eq!(r.code, 0, "{}", excerpt(&r.stderr));
    // One column again at the end: refused, naming it and where it was first.
    write(dir.path(), "dup.csv", format!("{},c5\n{rows}", wide_header(n)));
    let r = run_in(dir.path(), &["ingest", "dup.csv"]);
    assert_refused(
        &r,
        &format!(
            "dup.csv:1:{} (column `c5`): the column appears twice in the header (first as column 11): `c5`",
            n + 6
        ),
    );
    // The same in a stations file.
    let extra: Vec<String> = (0..n).map(|i| format!("c{i}")).collect();
    write(
        dir.path(),
        "dup.stations.csv",
        format!(
            "md_m,inclination_deg,azimuth_deg,{},c7\n0,0,0{empty},\n",
            extra.join(",")
        ),
    );
    let r = run_in(dir.path(), &["trajectory", "dup.stations.csv"]);
    assert_refused(
        &r,
        "(column `c7`): the column appears twice in the header (first as column 11)",
    );
}

#[test]
fn a_header_error_quotes_a_short_excerpt_of_a_wide_header() {
    let dir = tempfile::tempdir().unwrap();
    let extra: Vec<String> = (0..100_000).map(|i| format!("c{i}")).collect();
    write(
        dir.path(),
        "nogyro.csv",
        format!("t_s,ax_g,ay_g,az_g,{}\n0,0,0,1\n", extra.join(",")),
    );
    let r = run_in(dir.path(), &["ingest", "nogyro.csv"]);
    assert_refused(&r, "missing required column `gyro_dph`");
    assert!(r.stderr.contains("... (100004 columns)"), "{}", excerpt(&r.stderr));
}

#[test]
fn a_duplicate_metadata_key_is_refused_naming_both_lines() {
    let dir = tempfile::tempdir().unwrap();
    let log = demo_log(50).replacen("# mode = point\n", "# mode = point\n# latitude_deg = 60\n", 1);
    assert!(log.lines().nth(1).unwrap().starts_with("# latitude_deg"));
    write(dir.path(), "log.csv", log);
    let r = run_in(dir.path(), &["ingest", "log.csv"]);
    assert_refused(
        &r,
        "log.csv:5: metadata key given twice (on lines 2 and 5): `latitude_deg`",
    );
    // The same in a stations file and a position summary.
    let s = "# latitude_deg = 61\n# well = a\n# latitude_deg = 62\nmd_m,inclination_deg,azimuth_deg\n0,0,0\n";
    write(dir.path(), "w.stations.csv", s);
    let r = run_in(dir.path(), &["trajectory", "w.stations.csv"]);
    assert_refused(
        &r,
        "w.stations.csv:3: metadata key given twice (on lines 1 and 3): `latitude_deg`",
    );
    let p = paper_positions().replacen(
        "# latitude_deg = 60.0\n",
        "# latitude_deg = 60.0\n# latitude_deg = 0\n",
        1,
    );
    write(dir.path(), "p.positions.csv", p);
    let r = run_in(dir.path(), &["compass", "p.positions.csv"]);
    assert_refused(
        &r,
        "p.positions.csv:3: metadata key given twice (on lines 2 and 3): `latitude_deg`",
    );
}

#[test]
fn duplicate_jsonl_keys_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let first = r#"{"t_s": 0, "gyro_dph": 1, "ax_g": 0, "ay_g": 0, "az_g": 1}"#;
    write(
        dir.path(),
        "a.jsonl",
        format!("{first}\n{{\"t_s\": 1, \"gyro_dph\": 1, \"ax_g\": 0, \"ay_g\": 0, \"az_g\": 1, \"t_s\": 0.5}}\n"),
    );
    let r = run_in(dir.path(), &["ingest", "a.jsonl"]);
    assert_refused(
        &r,
        "a.jsonl:2: a key appears twice in the object (as its key 1 and 6): `t_s`",
    );
    // In the first object (which fixes the columns) and in the meta object.
    write(
        dir.path(),
        "b.jsonl",
        "{\"t_s\": 0, \"gyro_dph\": 1, \"gyro_dph\": 2, \"ax_g\": 0, \"ay_g\": 0, \"az_g\": 1}\n",
    );
    let r = run_in(dir.path(), &["ingest", "b.jsonl"]);
    assert_refused(
        &r,
        "b.jsonl:1: a key appears twice in the object (as its key 2 and 3): `gyro_dph`",
    );
    write(
        dir.path(),
        "c.jsonl",
        format!("{{\"meta\": {{\"latitude_deg\": 61, \"latitude_deg\": 0}}}}\n{first}\n"),
    );
    let r = run_in(dir.path(), &["ingest", "c.jsonl"]);
    assert_refused(
        &r,
        "c.jsonl:1: a key appears twice in the object (as its key 1 and 2): `latitude_deg`",
    );
    write(
        dir.path(),
        "d.jsonl",
        format!("# latitude_deg = 61\n{{\"meta\": {{\"latitude_deg\": 0}}}}\n{first}\n"),
    );
    let r = run_in(dir.path(), &["ingest", "d.jsonl"]);
    assert_refused(&r, "d.jsonl:2: metadata key given twice");
}

#[test]
fn a_duplicate_column_in_a_stations_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "w.stations.csv",
        "md_m,inclination_deg,azimuth_deg,azimuth_deg\n0,0,0,10\n100,5,45,90\n",
    );
    let r = run_in(dir.path(), &["trajectory", "w.stations.csv"]);
    assert_refused(
        &r,
        "w.stations.csv:1:4 (column `azimuth_deg`): the column appears twice in the header (first as column 3)",
    );
    // And in a position summary.
    let p = paper_positions().replacen(
        "station,md_m,position,t_s,frame_deg,gyro_dph,ax_g,ay_g,az_g",
        "station,md_m,position,t_s,frame_deg,gyro_dph,ax_g,ay_g,az_g,gyro_dph",
        1,
    );
    write(dir.path(), "p.positions.csv", p);
    let r = run_in(dir.path(), &["compass", "p.positions.csv"]);
    assert_refused(&r, "p.positions.csv:4:10 (column `gyro_dph`): the column appears twice");
}

#[test]
fn positions_whose_t_s_goes_backwards_are_refused_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = paper_positions();
    let second = text.lines().nth(5).unwrap().to_string();
    // The second position of station 1 at t = 30 s, before the first's 40 s.
    let back = second.replacen(",80,", ",30,", 1);
    assert_ne!(back, second);
    write(dir.path(), "p.positions.csv", with_line(&text, 6, &back));
    let r = run_in(dir.path(), &["compass", "p.positions.csv"]);
    assert_refused(
        &r,
        "p.positions.csv:6:4 (column `t_s`): time does not increase within the station",
    );
    // Another station may start its clock again (the paper's table does).
    write(dir.path(), "ok.positions.csv", &text);
    let r = run_in(dir.path(), &["compass", "ok.positions.csv", "--format", "json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
}

// ---- numbers in messages ------------------------------------------------------------

#[test]
fn an_error_message_quoting_1e308_is_short() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "log.csv", demo_log(400));
    write(dir.path(), "c.cal.json", r#"{"gyro_scale": -1e308}"#);
    let r = run_in(dir.path(), &["ingest", "log.csv", "--calibration", "c.cal.json"]);
    assert_refused(&r, "gyro_scale = -1e308");
    assert!(!r.stderr.contains("0000000000"), "{}", r.stderr);
    write(
        dir.path(),
        "lat.csv",
        demo_log(400).replacen("# latitude_deg = 61.2", "# latitude_deg = 1e308", 1),
    );
    let r = run_in(dir.path(), &["compass", "lat.csv"]);
    assert_refused(&r, "latitude_deg = 1e308");
    assert!(!r.stderr.contains("0000000000"), "{}", r.stderr);
    write(dir.path(), "s.sensor.json", r#"{"gyro_arw_dprh": -1e308}"#);
    let r = run_in(dir.path(), &["compass", "log.csv", "--sensor", "s.sensor.json"]);
    assert_refused(&r, "gyro_arw_dprh = -1e308");
    // A huge time (beyond its physical range, docs/LIMITS.md), and one that goes
    // backwards: both messages print the numbers short.
    let h = "t_s,gyro_dph,ax_g,ay_g,az_g\n";
    write(dir.path(), "t.csv", format!("{h}1e300,1,0,0,1\n-1e300,1,0,0,1\n"));
    let r = run_in(dir.path(), &["ingest", "t.csv"]);
    assert_refused(&r, "out of range: a time must be a finite number within +-1e10 s");
    assert!(
        r.stderr.contains("`1e300`") && !r.stderr.contains("0000000000"),
        "{}",
        r.stderr
    );
    write(dir.path(), "b.csv", format!("{h}1e9,1,0,0,1\n-1e9,1,0,0,1\n"));
    let r = run_in(dir.path(), &["ingest", "b.csv"]);
    assert_refused(
        &r,
        "time does not increase (the previous row has t_s = 1000000000): `-1000000000`",
    );
}
