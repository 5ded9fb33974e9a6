//! `gyrosurvey allan` on hostile and unusual inputs, through the real binary: an open quote,
//! lines without an end, `/dev/zero`, the JSON Lines logs `simulate --jsonl` writes, and
//! every-tau curves whose direct sums grow with the square of the record.

mod common;

use std::io::Write;
use std::path::Path;
use std::time::Duration;

/// A hang guard, not a timing assertion: a refused input is refused in well under a second.
const GUARD: Duration = Duration::from_secs(60);

/// Runs `allan` with `args`; returns (exit code, stderr).
fn allan(args: &[&str]) -> (Option<i32>, String) {
    let out = common::bin().arg("allan").args(args).timeout(GUARD).output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path.display().to_string()
}

#[test]
fn an_unclosed_quote_is_refused_naming_its_line_instead_of_swallowing_the_file() {
    let dir = tempfile::tempdir().unwrap();
    // Before: the quote opened on line 4 ran to the one on line 7, three rows vanished into
    // a `mark` and the record was reported as a gap.
    let text = "t_s,gyro_dph,mark\n0,1,a\n0.01,2,b\n0.02,3,\"oops\n0.03,4,c\n0.04,5,d\n0.05,6,e\"\n0.06,7,f\n";
    let path = write(dir.path(), "q.csv", text.as_bytes());
    let (code, err) = allan(&[&path, "-q"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains(&format!("{path}:4: a quoted field is not closed on its line")),
        "{err}"
    );
    // A quote that closes on its line is a field like any other.
    let fine = "t_s,gyro_dph,mark\n0,1,\"a, b\"\n0.01,\"2\",c\n0.02,3,\"say \"\"hi\"\"\"\n0.03,4,d\n";
    let path = write(dir.path(), "fine.csv", fine.as_bytes());
    let (code, err) = allan(&[&path, "-q", "--format", "csv"]);
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn a_file_of_2_mib_without_a_newline_is_refused_quickly_with_a_bounded_message() {
    let dir = tempfile::tempdir().unwrap();
    let long = vec![b'1'; 2 << 20];
    let path = write(dir.path(), "long.csv", &long);
    let (code, err) = allan(&[&path, "-q"]);
    assert_eq!(code, Some(1), "{}", &err[..err.len().min(500)]);
    assert!(
        err.contains(&format!("{path}:1: line longer than 1048576 bytes (1 MiB)")),
        "{err}"
    );
    assert!(err.len() < 400, "the message echoes the input: {} bytes", err.len());

    // The same line after a header and a row: refused on its own line, not echoed.
    let mut text = b"t_s,gyro_dph\n0,1\n".to_vec();
    text.extend(std::iter::repeat(b'7').take(2 << 20));
    text.extend(b"\n0.02,3\n");
    let path = write(dir.path(), "row.csv", &text);
    let (code, err) = allan(&[&path, "-q"]);
    assert_eq!(code, Some(1), "{}", &err[..err.len().min(500)]);
    assert!(err.contains(&format!("{path}:3: line longer than")), "{err}");
    assert!(err.len() < 400, "{} bytes", err.len());

    // A JSON Lines log likewise.
    let mut text = b"{\"t_s\": 0, \"gyro_dph\": 1}\n{\"t_s\": 0.01, \"gyro_dph\": ".to_vec();
    text.extend(std::iter::repeat(b'9').take(2 << 20));
    let path = write(dir.path(), "long.jsonl", &text);
    let (code, err) = allan(&[&path, "-q"]);
    assert_eq!(code, Some(1), "{}", &err[..err.len().min(500)]);
    assert!(err.contains(&format!("{path}:2: line longer than")), "{err}");
}

#[cfg(unix)]
#[test]
fn dev_zero_is_refused_quickly_with_a_bounded_message() {
    if !Path::new("/dev/zero").exists() {
        return;
    }
    // Before: `read_until` grew one line without bound and the process aborted on the
    // failed allocation (exit 134 under a 400 MB limit).
    let (code, err) = allan(&["/dev/zero", "-q"]);
    assert_eq!(code, Some(1), "{}", &err[..err.len().min(500)]);
    assert!(err.contains("/dev/zero:1: line longer than 1048576 bytes"), "{err}");
    assert!(err.len() < 400, "{} bytes", err.len());
}

#[test]
fn a_simulate_jsonl_log_gives_the_result_of_its_csv_form() {
    let dir = tempfile::tempdir().unwrap();
    let sim = |name: &str, jsonl: bool| {
        let path = dir.path().join(name).display().to_string();
        let mut args = vec![
            "simulate",
            "point",
            "--md",
            "100",
            "--inclination-deg",
            "30",
            "--azimuth-deg",
            "40",
            "--latitude",
            "61.5",
            "--seed",
            "3",
            "-q",
            "-o",
            &path,
        ];
        if jsonl {
            args.push("--jsonl");
        }
        common::bin().args(&args).assert().success();
        path
    };
    let (jsonl, csv) = (sim("x.jsonl", true), sim("x.csv", false));
    assert!(std::fs::read_to_string(&jsonl).unwrap().starts_with("{\"meta\""));
    let run = |path: &str| {
        let mut doc = common::json(&["allan", path, "--format", "json", "-q"]);
        doc.as_object_mut().unwrap().remove("file");
        doc
    };
    let (from_jsonl, from_csv) = (run(&jsonl), run(&csv));
    assert_eq!(from_jsonl, from_csv);
    // The metadata came through: the sample interval and the latitude of the recommendation.
    assert_eq!(from_jsonl["tau0_s"], 0.01);
    assert_eq!(from_jsonl["recommendation"]["latitude_deg"], 61.5);
    assert_eq!(from_jsonl["gaps"]["gaps"], 0);
}

/// A phase record of `n` points of a random walk (white FM), one value a line.
fn phase_file(dir: &Path, name: &str, n: usize) -> (String, Vec<f64>) {
    let path = dir.join(name);
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    writeln!(f, "x").unwrap();
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut acc = 0.0f64;
    let mut x = Vec::with_capacity(n);
    for _ in 0..n {
        // xorshift: uniform steps in (-1, 1), printed exactly.
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        acc += (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
        writeln!(f, "{acc:e}").unwrap();
        x.push(format!("{acc:e}").parse().unwrap());
    }
    (path.display().to_string(), x)
}

/// MDEV at m by SP 1065 eq. 14, summed the plain way.
fn mdev_direct(x: &[f64], m: usize, tau0: f64) -> f64 {
    let n = x.len();
    let mut s = 0.0;
    let terms = n + 1 - 3 * m;
    for j in 0..terms {
        let inner: f64 = (j..j + m).map(|i| x[i + 2 * m] - 2.0 * x[i + m] + x[i]).sum();
        s += inner * inner;
    }
    let tau = m as f64 * tau0;
    (s / (2.0 * (m * m) as f64 * terms as f64 * tau * tau)).sqrt()
}

#[test]
fn mdev_and_tdev_every_tau_agree_with_the_direct_sums_and_are_refused_past_the_stated_size() {
    let dir = tempfile::tempdir().unwrap();
    // Small: every tau, against the plain sum (the slide is recomputed every max(1024, m)
    // steps; 1e-9 relative is far above its rounding and far below any real error).
    let (path, x) = phase_file(dir.path(), "small.csv", 4000);
    for kind in ["mdev", "tdev"] {
        let doc = common::json(&[
            "allan", &path, "--column", "x", "--data", "phase", "--rate", "1", "--kind", kind, "--taus", "all",
            "--format", "json", "-q",
        ]);
        let points = doc["points"].as_array().unwrap();
        assert_eq!(points.len(), 4000 / 3, "{kind}");
        for p in points.iter().step_by(7).chain(points.last()) {
            let tau = p["tau_s"].as_f64().unwrap();
            let m = tau.round() as usize;
            let want = mdev_direct(&x, m, 1.0);
            let want = if kind == "tdev" { want * tau / 3f64.sqrt() } else { want };
            let got = p["dev"].as_f64().unwrap();
            assert!((got - want).abs() <= 1e-9 * want, "{kind} m={m}: {got} vs {want}");
        }
    }
    // Past the stated size (docs/ALLAN.md: every tau of mdev/tdev costs 0.42 N^2 terms, more
    // than 5e10 from 346 000 points; totdev 0.75 N^2, from 258 000): a usage error that says
    // why and what to ask instead.
    let (path, _) = phase_file(dir.path(), "big.csv", 400_000);
    for kind in ["mdev", "tdev", "totdev"] {
        let (code, err) = allan(&[
            &path, "--column", "x", "--data", "phase", "--rate", "1", "--kind", kind, "--taus", "all", "-q",
        ]);
        assert_eq!(code, Some(2), "{kind}: {err}");
        assert!(
            err.contains("square of the record") && err.contains("--taus octave, decade or N-per-decade"),
            "{kind}: {err}"
        );
    }
    // The same record at octave taus is computed.
    let (code, err) = allan(&[
        &path, "--column", "x", "--data", "phase", "--rate", "1", "--kind", "mdev", "--format", "csv", "-q",
    ]);
    assert_eq!(code, Some(0), "{err}");
}

/// A key of the `{"meta": ...}` object that the `#` lines already gave is refused, as the raw
/// log's reader refuses it (one rule, `io::meta::Metadata::add_json_meta`).
#[test]
fn allan_refuses_a_metadata_key_given_in_the_lines_and_the_meta_object() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("twice.jsonl");
    std::fs::write(
        &p,
        "# rate_hz = 100\n{\"meta\": {\"rate_hz\": \"200\"}}\n{\"t_s\": 0, \"rate\": 1}\n{\"t_s\": 1, \"rate\": 2}\n",
    )
    .unwrap();
    let out = assert_cmd::Command::cargo_bin("gyrosurvey")
        .unwrap()
        .args(["allan", p.to_str().unwrap(), "--column", "rate"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("twice.jsonl:2") && err.contains("given twice"), "{err}");
}
