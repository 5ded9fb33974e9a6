//! Standard streams, gzip inputs and the shell integration, through the real binary on
//! real files: `-` reads standard input and `-o -` writes standard output (one of each at
//! most: two are a usage error), a `*.gz` input (by its magic bytes) gives what the plain
//! one gives, a corrupt one is an error naming it, a gzip bomb meets the line bound without
//! being held, a closed pipe ends the program quietly; `completions` and `man`.

mod common;

use common::{bin, root};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

fn data(name: &str) -> PathBuf {
    root().join("data").join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs the binary in `dir` with `args` and `stdin` (nothing when None).
fn run(dir: &Path, args: &[&str], stdin: Option<Vec<u8>>) -> Output {
    let mut c = bin();
    c.current_dir(dir).args(args).timeout(Duration::from_secs(300));
    if let Some(bytes) = stdin {
        c.write_stdin(bytes);
    }
    c.output().unwrap()
}

fn ok(o: &Output, what: &str) -> Vec<u8> {
    assert!(
        o.status.success(),
        "{what}: exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    o.stdout.clone()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

/// The files in `dir` (names, sorted).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

// ---- standard input ------------------------------------------------------------------

/// A command by name, the same by standard input, the name standard input stands for, its
/// bytes.
type Case<'a> = (Vec<&'a str>, Vec<&'a str>, &'a str, Vec<u8>);

#[test]
fn trajectory_of_standard_input_equals_the_files_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let file = data("demo-point.stations.csv");
    let text = std::fs::read(&file).unwrap();
    for format in ["table", "csv", "json", "las", "witsml"] {
        let a = ok(
            &run(dir.path(), &["trajectory", s(&file), "--format", format], None),
            format,
        );
        let b = ok(
            &run(dir.path(), &["trajectory", "-", "--format", format], Some(text.clone())),
            format,
        );
        let (a, b) = (String::from_utf8(a).unwrap(), String::from_utf8(b).unwrap());
        assert!(!a.is_empty());
        if matches!(format, "las" | "witsml") {
            // These name their source (the path, or `-`) and their trajectory (the file's
            // stem, or a generic id for standard input).
            assert!(b.contains(" from - "), "{format}: no source named `-`");
            let a = a
                .replace(s(&file), "-")
                .replace("uid=\"demo-point.stations\"", "uid=\"trajectory-1\"")
                .replace(">demo-point.stations<", ">-<");
            assert!(a == b, "--format {format}: more than the name differs");
        } else {
            assert!(a == b, "--format {format}: not byte for byte");
        }
    }
}

/// Every command that reads a file reads `-` as that file: the JSON of `compass` into
/// `compare`, a stations file into `budget --stations`, a log into `allan`, a sensor file
/// read by two logs (once: standard input is read whole and kept).
#[test]
fn every_input_reads_standard_input_as_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let log = data("demo-point.csv");
    let stations = data("demo-point.stations.csv");
    let sensor = data("demo-point.sensor.json");
    let compass_json = ok(
        &run(dir.path(), &["compass", s(&log), "--format", "json", "-q"], None),
        "compass",
    );
    std::fs::write(dir.path().join("c.json"), &compass_json).unwrap();
    let read = |p: &Path| std::fs::read(p).unwrap();
    let cases: Vec<Case> = vec![
        (
            vec!["compare", "c.json", s(&stations), "--format", "json"],
            vec!["compare", "-", s(&stations), "--format", "json"],
            "c.json",
            compass_json.clone(),
        ),
        (
            vec!["compare", s(&stations), "c.json", "--format", "json"],
            vec!["compare", s(&stations), "-", "--format", "json"],
            "c.json",
            compass_json.clone(),
        ),
        (
            vec!["budget", "--stations", s(&stations), "--format", "json"],
            vec!["budget", "--stations", "-", "--format", "json"],
            s(&stations),
            read(&stations),
        ),
        (
            vec!["allan", s(&log), "--column", "gyro_dph", "--format", "json"],
            vec!["allan", "-", "--column", "gyro_dph", "--format", "json"],
            s(&log),
            read(&log),
        ),
        (
            vec![
                "survey",
                s(&log),
                s(&log),
                "--sensor",
                s(&sensor),
                "--format",
                "json",
                "-q",
            ],
            vec!["survey", s(&log), s(&log), "--sensor", "-", "--format", "json", "-q"],
            s(&sensor),
            read(&sensor),
        ),
        (
            vec!["ingest", s(&log), "--format", "json"],
            vec!["ingest", "-", "--format", "json"],
            s(&log),
            read(&log),
        ),
    ];
    for (by_name, by_stdin, fed, feed) in cases {
        let a = ok(&run(dir.path(), &by_name, None), &by_name.join(" "));
        let b = ok(&run(dir.path(), &by_stdin, Some(feed)), &by_stdin.join(" "));
        // The same answer; only the input's name differs where the output states it.
        let a = String::from_utf8(a).unwrap().replace(&format!("\"{fed}\""), "\"-\"");
        let b = String::from_utf8(b).unwrap();
        assert_eq!(a, b, "{}", by_stdin.join(" "));
    }
}

#[test]
fn two_standard_inputs_are_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let log = std::fs::read(data("demo-point.csv")).unwrap();
    for args in [
        &["compare", "-", "-"][..],
        &["survey", "-", "-"],
        &["compass", "-", "--sensor", "-"],
        &["compass", "-", "--calibration", "-"],
        &["budget", "--stations", "-", "--sensor", "-"],
    ] {
        let o = run(dir.path(), args, Some(log.clone()));
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("`-` (standard input) is given twice"),
            "{args:?}: {}",
            stderr(&o)
        );
        assert!(o.stdout.is_empty(), "{args:?}");
    }
}

// ---- standard output -----------------------------------------------------------------

/// `-o -` is standard output: the same bytes as without `-o`, and no file named `-`.
#[test]
fn dash_o_dash_writes_standard_output_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let log = data("demo-point.csv");
    let stations = data("demo-point.stations.csv");
    for args in [
        &["compass", s(&log), "--format", "csv", "-q"][..],
        &["survey", s(&log), "--format", "json", "-q"],
        &["trajectory", s(&stations), "--format", "csv"],
        &["trajectory", s(&stations), "--format", "las"],
        &["budget", "--stations", s(&stations), "--format", "json"],
        &["compare", s(&stations), s(&stations), "--format", "json"],
        &["allan", s(&log), "--column", "gyro_dph"],
    ] {
        let plain = ok(&run(dir.path(), args, None), &args.join(" "));
        let mut with = args.to_vec();
        with.extend(["-o", "-"]);
        let dashed = ok(&run(dir.path(), &with, None), &with.join(" "));
        assert!(!plain.is_empty());
        assert_eq!(plain, dashed, "{}", with.join(" "));
    }
    // simulate's -o is its log: on standard output it is the file's bytes.
    let sim = |o: &'static str| {
        vec![
            "simulate",
            "point",
            "--stations",
            s(&stations),
            "--latitude",
            "50",
            "--seed",
            "3",
            "-q",
            "-o",
            o,
        ]
    };
    let piped = ok(&run(dir.path(), &sim("-"), None), "simulate -o -");
    ok(&run(dir.path(), &sim("sim.csv"), None), "simulate -o sim.csv");
    assert_eq!(piped, std::fs::read(dir.path().join("sim.csv")).unwrap());
    assert_eq!(names(dir.path()), ["sim.csv"], "no file named `-`");
}

/// `ingest -o -`: the position summary has standard output (and `compass -` reads it);
/// the ingest summary goes to stderr.
#[test]
fn ingest_dash_o_dash_writes_the_positions_and_moves_the_summary_to_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let log = data("demo-point.csv");
    let o = run(dir.path(), &["ingest", s(&log), "-o", "-"], None);
    let positions = ok(&o, "ingest -o -");
    assert!(String::from_utf8_lossy(&positions).starts_with("# gyrosurvey-positions"));
    assert!(stderr(&o).contains("stations found"), "{}", stderr(&o));
    ok(
        &run(dir.path(), &["ingest", s(&log), "-o", "p.positions.csv"], None),
        "ingest -o file",
    );
    assert_eq!(positions, std::fs::read(dir.path().join("p.positions.csv")).unwrap());
    let a = ok(
        &run(dir.path(), &["compass", "p.positions.csv", "--format", "csv"], None),
        "a",
    );
    let b = ok(
        &run(dir.path(), &["compass", "-", "--format", "csv"], Some(positions)),
        "b",
    );
    assert_eq!(a, b);
}

/// Outputs that must be files refuse `-`; two outputs that are `-` are a usage error.
#[test]
fn two_standard_outputs_or_a_dash_plot_are_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let log = data("demo-point.csv");
    let stations = data("demo-point.stations.csv");
    let o = run(dir.path(), &["budget", "--write-model", "-", "-o", "-"], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("`-` (standard output) is given twice"),
        "{}",
        stderr(&o)
    );
    for args in [
        &["trajectory", s(&stations), "--plot", "-"][..],
        &["allan", s(&log), "--column", "gyro_dph", "--plot", "-"],
        &["survey", s(&log), "--report", "-"],
        &["simulate", "point", "--latitude", "50", "-o", "x.csv", "--truth", "-"],
        &["device", "stream", "--port", "/dev/null", "-o", "-"],
    ] {
        let o = run(dir.path(), args, None);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("this output must be a file"),
            "{args:?}: {}",
            stderr(&o)
        );
    }
    // One output on standard output is fine: the model alone.
    let model = ok(
        &run(dir.path(), &["budget", "--write-model", "-"], None),
        "--write-model -",
    );
    assert!(serde_json::from_slice::<serde_json::Value>(&model).is_ok());
    assert!(names(dir.path()).is_empty());
}

/// Standard output closed early (`| head -c 10`): exit 0 and no panic message, for a
/// short output and for one far longer than a pipe holds.
#[test]
fn a_closed_pipe_ends_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let mut big = String::from("md_m,inclination_deg,azimuth_deg\n");
    for i in 0..200_000 {
        big.push_str(&format!("{i},10,20\n"));
    }
    std::fs::write(dir.path().join("big.stations.csv"), big).unwrap();
    let log = data("demo-point.csv");
    for args in [
        &["compass", s(&log)][..],
        &["trajectory", "big.stations.csv"],
        &["trajectory", "big.stations.csv", "--format", "csv", "-o", "-"],
        &["trajectory", "big.stations.csv", "--format", "json"],
        &["completions", "bash"],
        &["man"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_gyrosurvey"))
            .current_dir(dir.path())
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut out = child.stdout.take().unwrap();
        let mut first = [0u8; 10];
        out.read_exact(&mut first).unwrap();
        drop(out);
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
    // The shell's own pipe, as a user types it.
    let o = Command::new("sh")
        .current_dir(dir.path())
        .arg("-c")
        .arg("\"$0\" compass \"$1\" | head -c 10 >/dev/null; \"$0\" trajectory big.stations.csv | head -c 10")
        .arg(env!("CARGO_BIN_EXE_gyrosurvey"))
        .arg(s(&log))
        .output()
        .unwrap();
    assert!(o.status.success() && o.stderr.is_empty(), "{}", stderr(&o));
    assert_eq!(o.stdout.len(), 10);
}

// ---- gzip ----------------------------------------------------------------------------

/// A gzipped log gives the plain log's `survey` and `compass` (the same JSON but for its
/// name), whether its name ends `.gz` or not (the magic bytes decide) and from standard
/// input; a `.jsonl.gz` is JSON Lines by its name without `.gz`.
#[test]
fn a_gzipped_log_gives_the_plain_logs_survey_and_compass() {
    let dir = tempfile::tempdir().unwrap();
    let log = data("demo-point.csv");
    let plain = std::fs::read(&log).unwrap();
    std::fs::write(dir.path().join("demo.csv.gz"), gzip(&plain)).unwrap();
    std::fs::write(dir.path().join("demo.log"), gzip(&plain)).unwrap();
    let name = format!("\"{}\"", s(&log));
    for cmd in ["survey", "compass"] {
        let want = String::from_utf8(ok(
            &run(dir.path(), &[cmd, s(&log), "--format", "json", "-q"], None),
            cmd,
        ))
        .unwrap()
        .replace(&name, "\"F\"");
        for gz in ["demo.csv.gz", "demo.log"] {
            let got = String::from_utf8(ok(&run(dir.path(), &[cmd, gz, "--format", "json", "-q"], None), gz))
                .unwrap()
                .replace(&format!("\"{gz}\""), "\"F\"");
            assert_eq!(got, want, "{cmd} {gz}");
        }
        let got = String::from_utf8(ok(
            &run(dir.path(), &[cmd, "-", "--format", "json", "-q"], Some(gzip(&plain))),
            "stdin",
        ))
        .unwrap()
        .replace("\"-\"", "\"F\"");
        assert_eq!(got, want, "{cmd} - (gzip on standard input)");
    }
    // JSON Lines: by the name without `.gz`.
    let stations = data("demo-point.stations.csv");
    let sim = [
        "simulate",
        "point",
        "--stations",
        s(&stations),
        "--latitude",
        "50",
        "-q",
        "--jsonl",
        "-o",
        "s.jsonl",
    ];
    ok(&run(dir.path(), &sim, None), "simulate --jsonl");
    let jsonl = std::fs::read(dir.path().join("s.jsonl")).unwrap();
    std::fs::write(dir.path().join("s.jsonl.gz"), gzip(&jsonl)).unwrap();
    let a = ok(
        &run(dir.path(), &["compass", "s.jsonl", "--format", "csv", "-q"], None),
        "jsonl",
    );
    let b = ok(
        &run(dir.path(), &["compass", "s.jsonl.gz", "--format", "csv", "-q"], None),
        "jsonl.gz",
    );
    assert_eq!(a, b);
    // A stations file, a sensor file and an allan column read through gzip as well.
    std::fs::write(
        dir.path().join("w.stations.csv.gz"),
        gzip(&std::fs::read(&stations).unwrap()),
    )
    .unwrap();
    let a = ok(
        &run(dir.path(), &["trajectory", s(&stations), "--format", "csv"], None),
        "plain",
    );
    let b = ok(
        &run(
            dir.path(),
            &["trajectory", "w.stations.csv.gz", "--format", "csv"],
            None,
        ),
        "gz",
    );
    assert_eq!(a, b);
    let sensor = data("demo-point.sensor.json");
    std::fs::write(
        dir.path().join("s.sensor.json.gz"),
        gzip(&std::fs::read(&sensor).unwrap()),
    )
    .unwrap();
    let a = ok(
        &run(dir.path(), &["compass", s(&log), "--sensor", s(&sensor), "-q"], None),
        "sensor",
    );
    let b = ok(
        &run(
            dir.path(),
            &["compass", s(&log), "--sensor", "s.sensor.json.gz", "-q"],
            None,
        ),
        "gz sensor",
    );
    assert_eq!(a, b);
    let a = ok(
        &run(
            dir.path(),
            &["allan", s(&log), "--column", "gyro_dph", "--format", "csv"],
            None,
        ),
        "allan",
    );
    let b = ok(
        &run(
            dir.path(),
            &["allan", "demo.csv.gz", "--column", "gyro_dph", "--format", "csv"],
            None,
        ),
        "allan gz",
    );
    assert_eq!(a, b);
}

/// A gzip file cut short, or with garbage after its magic: exit 1, naming the file.
#[test]
fn a_corrupt_gzip_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let plain = std::fs::read(data("demo-point.csv")).unwrap();
    let gz = gzip(&plain);
    std::fs::write(dir.path().join("cut.csv.gz"), &gz[..gz.len() / 2]).unwrap();
    let mut garbage = vec![0x1f, 0x8b, 0x08, 0x00];
    garbage.extend_from_slice(b"this is not deflate data at all");
    std::fs::write(dir.path().join("bad.csv.gz"), &garbage).unwrap();
    std::fs::write(dir.path().join("bad.stations.csv.gz"), &garbage).unwrap();
    for (args, file) in [
        (&["compass", "cut.csv.gz"][..], "cut.csv.gz"),
        (&["survey", "bad.csv.gz"], "bad.csv.gz"),
        (&["ingest", "cut.csv.gz"], "cut.csv.gz"),
        (&["allan", "cut.csv.gz", "--column", "gyro_dph"], "cut.csv.gz"),
        (&["trajectory", "bad.stations.csv.gz"], "bad.stations.csv.gz"),
        (&["compass", "demo-point.csv", "--sensor", "bad.csv.gz"], "bad.csv.gz"),
    ] {
        let mut args = args.to_vec();
        let demo = data("demo-point.csv");
        if args[1] == "demo-point.csv" {
            args[1] = s(&demo);
        }
        let o = run(dir.path(), &args, None);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(file), "{args:?}: {err}");
        assert!(err.contains("gzip"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
}

/// 200 MB of one line, compressed to a few hundred KB: refused by the 1 MiB line bound
/// (and a small file by its 16 MiB bound) under a 128 MiB address-space limit, which
/// holding the line would exceed.
#[cfg(unix)]
#[test]
fn a_gzip_bomb_is_refused_by_the_bounds_without_being_held() {
    let dir = tempfile::tempdir().unwrap();
    let bomb = dir.path().join("bomb.csv.gz");
    {
        let f = std::fs::File::create(&bomb).unwrap();
        let mut e = flate2::write::GzEncoder::new(f, flate2::Compression::fast());
        let chunk = vec![b'1'; 1 << 20];
        for _ in 0..200_000_000 / chunk.len() {
            e.write_all(&chunk).unwrap();
        }
        e.finish().unwrap();
    }
    assert!(std::fs::metadata(&bomb).unwrap().len() < 2 << 20);
    let limited = |args: &[&str], stdin: bool| {
        let script = if stdin {
            "ulimit -v 131072 && exec \"$0\" \"$@\" < bomb.csv.gz"
        } else {
            "ulimit -v 131072 && exec \"$0\" \"$@\""
        };
        assert_cmd::Command::new("sh")
            .current_dir(dir.path())
            .arg("-c")
            .arg(script)
            .arg(env!("CARGO_BIN_EXE_gyrosurvey"))
            .args(args)
            .timeout(Duration::from_secs(120))
            .output()
            .unwrap()
    };
    // The limit leaves the program room to work: the demo runs under it.
    let demo = data("demo-point.csv");
    let o = limited(&["compass", s(&demo), "-q"], false);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = ":1: a line longer than the 1 MiB a line may have";
    for (args, stdin, want) in [
        (&["compass", "bomb.csv.gz"][..], false, format!("bomb.csv.gz{line}")),
        (&["compass", "-"], true, format!("-{line}")),
        (&["trajectory", "bomb.csv.gz"], false, format!("bomb.csv.gz{line}")),
        (
            &["allan", "bomb.csv.gz", "--column", "x"],
            false,
            "bomb.csv.gz".to_string(),
        ),
        (
            &["compass", s(&demo), "--sensor", "bomb.csv.gz"],
            false,
            "bomb.csv.gz: larger than the 16 MiB".to_string(),
        ),
    ] {
        let o = limited(args, stdin);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(&want), "{args:?}: {err}");
        assert!(!err.contains("memory allocation"), "{args:?}: {err}");
    }
}

// ---- shell integration ---------------------------------------------------------------

/// The top-level subcommands, as `--help` lists them.
fn subcommands() -> Vec<String> {
    let help = String::from_utf8(bin().arg("--help").output().unwrap().stdout).unwrap();
    let names: Vec<String> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|n| n != "help")
        .collect();
    for want in ["survey", "compass", "trajectory", "completions", "man"] {
        assert!(names.iter().any(|n| n == want), "{want} in {names:?}");
    }
    names
}

#[test]
fn completions_of_every_shell_name_every_subcommand() {
    let subs = subcommands();
    for shell in ["bash", "zsh", "fish", "powershell", "elvish"] {
        let o = bin().args(["completions", shell]).output().unwrap();
        let script = String::from_utf8(ok(&o, shell)).unwrap();
        assert!(script.len() > 1000, "{shell}: {} bytes", script.len());
        for sub in &subs {
            assert!(script.contains(sub.as_str()), "{shell}: no `{sub}`");
        }
    }
    let o = bin().args(["completions", "tcsh"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn the_bash_completion_script_is_valid_bash() {
    let Some(bash) = common::on_path("bash") else {
        common::missing_tool("bash is not installed");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("gyrosurvey.bash");
    std::fs::write(
        &script,
        ok(&bin().args(["completions", "bash"]).output().unwrap(), "bash"),
    )
    .unwrap();
    let o = Command::new(&bash).arg("-n").arg(&script).output().unwrap();
    assert!(o.status.success(), "bash -n: {}", stderr(&o));
    // Sourced, it registers the completion of `gyrosurvey`.
    let o = Command::new(&bash)
        .arg("-c")
        .arg("source \"$0\" && complete -p gyrosurvey")
        .arg(&script)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("gyrosurvey"));
}

#[test]
fn the_manual_page_begins_with_its_title_and_lists_every_subcommand() {
    let page = String::from_utf8(ok(&bin().arg("man").output().unwrap(), "man")).unwrap();
    assert!(
        page.starts_with(".TH gyrosurvey 1 "),
        "{}",
        &page[..page.len().min(200)]
    );
    assert!(page.contains(".SH SYNOPSIS") && page.contains(".SH SUBCOMMANDS"));
    for sub in subcommands() {
        let entry = format!("gyrosurvey\\-{}(1)", sub.replace('-', "\\-"));
        assert!(page.contains(&entry), "no {entry}");
    }
    // A subcommand's own page.
    let survey = String::from_utf8(ok(&bin().args(["man", "survey"]).output().unwrap(), "man survey")).unwrap();
    assert!(survey.starts_with(".TH gyrosurvey-survey 1 "), "{}", &survey[..200]);
    assert!(survey.contains("\\-\\-report"));
    let o = bin().args(["man", "nope"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`nope` is not a command"));
}

/// Where groff is installed, the page renders without a warning and shows its sections.
#[test]
fn the_manual_page_renders_where_groff_is_installed() {
    let Some(groff) = common::on_path("groff") else {
        eprintln!("skipped: groff is not installed (CI may not have it)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("gyrosurvey.1");
    std::fs::write(&page, ok(&bin().arg("man").output().unwrap(), "man")).unwrap();
    let o = Command::new(groff)
        .args(["-man", "-Tutf8", "-ww"])
        .arg(&page)
        .env("LC_ALL", "C")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "groff warns: {}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    // groff may embolden by overstriking: compare the letters only.
    let plain: String = {
        let mut out = String::new();
        for c in text.chars() {
            if c == '\u{8}' {
                out.pop();
            } else {
                out.push(c);
            }
        }
        out
    };
    for want in ["NAME", "SYNOPSIS", "SUBCOMMANDS", "gyrosurvey-survey(1)"] {
        assert!(plain.contains(want), "no {want} in the rendered page");
    }
}
