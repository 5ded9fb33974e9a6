//! README.md runs as written: every command of its ```sh blocks runs with the real binary,
//! in README order, on the bundled data, and `data/make-demo.sh` regenerates the bundled
//! simulated files byte for byte.
//!
//! Extraction (`readme_commands`): inside a fenced block opened by ```sh, a line ending in
//! `\` is joined with the next; blank lines and lines starting with `#` are comments. A
//! command line is `gyrosurvey ARGS`, `cargo run --release -- ARGS` (the set-up's main job:
//! ARGS run with the test's binary) or `cargo test` (the set-up's second command, not run
//! here). Any other line in a sh block fails the test, so that no command can slip past the
//! extractor. The arguments are split as a POSIX shell splits words without expansions
//! (`split_words`: single and double quotes, backslash escapes, `#` comments); a shell
//! operator (`|`, `;`, `<`, `>`, `$`, a backquote, ...) in a command fails the test, except
//! a final `&` on a device command.
//!
//! Skipped: the device session (`gyrosurvey device ...`, three commands). `device emulate`
//! runs until it is stopped and prints the pseudo-terminal it opened, and `device info` and
//! `device station` name that port (`/dev/pts/3` in the README stands for whatever the
//! emulator printed), so they cannot run verbatim; tests/device_cli.rs runs the same session
//! against the emulator.
//!
//! The commands run in a temporary directory holding a copy of `data/`, so their outputs
//! never land in the repository; afterwards the copy must still equal `data/` (no command
//! replaced an input), and every output a command names (`-o`, `--truth`, `--plot`, ...)
//! must exist. Those outputs, written in the repository's root when a reader runs the
//! README there, must be in `.gitignore`.

mod common;

use common::root;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// At least this many README commands must run: a broken extractor that finds none, or only
/// a few, fails here instead of passing.
const MIN_COMMANDS_RUN: usize = 25;

/// The README's device commands, which are skipped (module docs).
const DEVICE_COMMANDS: usize = 3;

/// One command line of a ```sh block.
#[derive(Debug, Clone, PartialEq)]
struct ReadmeCommand {
    /// README.md line where the command starts (1-based).
    line: usize,
    /// The logical line as written (continuations joined).
    text: String,
    /// What the line runs.
    kind: Kind,
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    /// `gyrosurvey ARGS` or `cargo run --release -- ARGS`: the binary with ARGS.
    Binary { args: Vec<String>, background: bool },
    /// `cargo test`.
    CargoTest,
}

impl ReadmeCommand {
    fn args(&self) -> &[String] {
        match &self.kind {
            Kind::Binary { args, .. } => args,
            Kind::CargoTest => &[],
        }
    }

    fn is_device(&self) -> bool {
        self.args().first().map(String::as_str) == Some("device")
    }
}

/// Splits a command line into words as a POSIX shell does when it has nothing to expand:
/// blanks separate words, `'...'` is literal, `"..."` literal except `\"`, `\\`, `\$` and
/// `` \` ``, a backslash outside quotes takes the next character literally, and an
/// unquoted `#` at the start of a word begins a comment. An unquoted shell operator or
/// expansion character is an error (such a line would not run the binary with plain
/// arguments); a final unquoted `&` (background) is returned as the flag.
fn split_words(line: &str) -> Result<(Vec<String>, bool), String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut background = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        if background {
            if c.is_whitespace() {
                continue;
            }
            if c == '#' {
                break;
            }
            return Err(format!("`&` not at the end of `{line}`"));
        }
        match c {
            ' ' | '\t' => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            '#' if !in_word => break,
            '\'' => {
                in_word = true;
                loop {
                    match chars.next() {
                        Some('\'') => break,
                        Some(c) => word.push(c),
                        None => return Err(format!("unclosed ' in `{line}`")),
                    }
                }
            }
            '"' => {
                in_word = true;
                loop {
                    match chars.next() {
                        Some('"') => break,
                        Some('\\') => match chars.peek() {
                            Some(&n) if matches!(n, '"' | '\\' | '$' | '`') => {
                                word.push(n);
                                chars.next();
                            }
                            _ => word.push('\\'),
                        },
                        Some(c) if c == '$' || c == '`' => {
                            return Err(format!("an expansion (`{c}`) in double quotes in `{line}`"))
                        }
                        Some(c) => word.push(c),
                        None => return Err(format!("unclosed \" in `{line}`")),
                    }
                }
            }
            '\\' => match chars.next() {
                Some(n) => {
                    word.push(n);
                    in_word = true;
                }
                None => return Err(format!("a backslash at the end of `{line}`")),
            },
            '&' => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
                if chars.peek() == Some(&'&') {
                    return Err(format!("`&&` in `{line}`"));
                }
                background = true;
            }
            '|' | ';' | '<' | '>' | '(' | ')' | '$' | '`' | '*' | '?' | '[' | '~' | '{' | '}' => {
                return Err(format!(
                    "shell syntax `{c}` in `{line}`: a README command must be plain words"
                ))
            }
            c => {
                word.push(c);
                in_word = true;
            }
        }
    }
    if in_word {
        words.push(word);
    }
    Ok((words, background))
}

/// The command lines of every ```sh block of `readme`, in order (module docs).
fn readme_commands(readme: &str) -> Result<Vec<ReadmeCommand>, String> {
    let mut out = Vec::new();
    let mut in_sh = false;
    let mut pending: Option<(usize, String)> = None;
    for (i, raw) in readme.lines().enumerate() {
        let n = i + 1;
        let trimmed = raw.trim();
        if !in_sh {
            if trimmed.starts_with("```sh") {
                in_sh = true;
            }
            continue;
        }
        if trimmed.starts_with("```") {
            if let Some((start, _)) = pending {
                return Err(format!(
                    "README.md:{start}: a continuation line runs into the end of its block"
                ));
            }
            in_sh = false;
            continue;
        }
        if pending.is_none() && (trimmed.is_empty() || trimmed.starts_with('#')) {
            continue;
        }
        let (start, mut text) = pending.take().unwrap_or((n, String::new()));
        if let Some(head) = trimmed.strip_suffix('\\') {
            text.push_str(head);
            text.push(' ');
            pending = Some((start, text));
            continue;
        }
        text.push_str(trimmed);
        out.push(classify(start, text)?);
    }
    if in_sh {
        return Err("README.md: a ```sh block is not closed".to_string());
    }
    Ok(out)
}

fn classify(line: usize, text: String) -> Result<ReadmeCommand, String> {
    let (words, background) = split_words(&text).map_err(|e| format!("README.md:{line}: {e}"))?;
    let kind = match words.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
        ["gyrosurvey", ..] => Kind::Binary {
            args: words[1..].to_vec(),
            background,
        },
        ["cargo", "run", "--release", "--", ..] => Kind::Binary {
            args: words[4..].to_vec(),
            background,
        },
        ["cargo", "test"] if !background => Kind::CargoTest,
        _ => {
            return Err(format!(
                "README.md:{line}: `{text}` is not a command this test knows how to run \
                 (gyrosurvey ..., cargo run --release -- ..., cargo test)"
            ))
        }
    };
    let cmd = ReadmeCommand { line, text, kind };
    if background && !cmd.is_device() {
        return Err(format!(
            "README.md:{line}: only the device emulator runs in the background"
        ));
    }
    Ok(cmd)
}

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).unwrap()
}

/// Copies the directory `from` into `to` (created), recursively.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), &target).unwrap();
        }
    }
}

/// Every file under `dir`, as paths relative to it, sorted.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    fn walk(base: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_dir() {
                walk(base, &e.path(), out);
            } else {
                out.push(e.path().strip_prefix(base).unwrap().to_path_buf());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Asserts that the tree `copy` holds exactly the files of `original`, byte for byte.
fn assert_same_tree(original: &Path, copy: &Path, what: &str) {
    let a = files_under(original);
    let b = files_under(copy);
    assert_eq!(a, b, "{what}: the file lists differ");
    for f in &a {
        let x = std::fs::read(original.join(f)).unwrap();
        let y = std::fs::read(copy.join(f)).unwrap();
        assert!(
            x == y,
            "{what}: {} differs ({} bytes against {})",
            f.display(),
            x.len(),
            y.len()
        );
    }
}

/// The files a command says it writes: the values of its output options.
fn outputs_named(args: &[String]) -> Vec<&str> {
    const OUTPUT_FLAGS: [&str; 7] = [
        "-o",
        "--output",
        "--truth",
        "--plot",
        "--report",
        "--write-calibration",
        "--write-model",
    ];
    args.windows(2)
        .filter(|w| OUTPUT_FLAGS.contains(&w[0].as_str()))
        .map(|w| w[1].as_str())
        .collect()
}

/// The whole README, in order, from a temporary copy of `data/`.
#[test]
fn every_readme_command_runs_as_written_on_the_bundled_data() {
    let commands = readme_commands(&readme()).unwrap_or_else(|e| panic!("{e}"));
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&root().join("data"), &dir.path().join("data"));

    let gitignore = std::fs::read_to_string(root().join(".gitignore")).unwrap();
    let ignored = |f: &str| gitignore.lines().any(|l| l.trim() == format!("/{f}"));
    let mut ran = 0;
    let mut skipped = Vec::new();
    for c in &commands {
        for f in outputs_named(c.args()) {
            assert!(
                ignored(f),
                "README.md:{}: its output {f} is not in .gitignore (as /{f})",
                c.line
            );
        }
        let args = match &c.kind {
            Kind::CargoTest => continue,
            Kind::Binary { .. } if c.is_device() => {
                skipped.push(c.line);
                continue;
            }
            Kind::Binary { args, .. } => args,
        };
        for a in args {
            assert!(
                !a.starts_with('/') && !a.split('/').any(|p| p == ".."),
                "README.md:{}: `{a}` reaches outside the working directory",
                c.line
            );
        }
        let t0 = Instant::now();
        let out = common::bin().current_dir(dir.path()).args(args).output().unwrap();
        let secs = t0.elapsed().as_secs_f64();
        assert!(
            out.status.success(),
            "README.md:{}: `{}` failed ({}):\n{}",
            c.line,
            c.text,
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        for f in outputs_named(args) {
            assert!(
                dir.path().join(f).is_file(),
                "README.md:{}: `{}` did not write {f}",
                c.line,
                c.text
            );
        }
        eprintln!("README.md:{}: {secs:.2} s: {}", c.line, c.text);
        ran += 1;
    }
    assert!(
        ran >= MIN_COMMANDS_RUN,
        "only {ran} README commands ran (at least {MIN_COMMANDS_RUN} expected): is the extractor broken?"
    );
    assert_eq!(
        skipped.len(),
        DEVICE_COMMANDS,
        "skipped (device) commands at README.md lines {skipped:?}: only the device session may be skipped"
    );
    assert_same_tree(
        &root().join("data"),
        &dir.path().join("data"),
        "data/ after the README commands",
    );
}

/// The README's first promise: all set-up is two commands, the main job on the bundled data
/// and the test suite, and they are the first commands of the README.
#[test]
fn set_up_is_two_commands_the_main_job_and_cargo_test() {
    let text = readme();
    let commands = readme_commands(&text).unwrap();
    let setup = text.find("## Set-up: two commands").expect("a Set-up section");
    let next = text[setup + 1..].find("\n## ").map_or(text.len(), |i| setup + 1 + i);
    let first_line = text[..setup].lines().count() + 1;
    let last_line = text[..next].lines().count();
    let in_setup: Vec<_> = commands
        .iter()
        .filter(|c| (first_line..=last_line).contains(&c.line))
        .collect();
    assert_eq!(in_setup.len(), 2, "set-up commands: {in_setup:?}");
    assert_eq!(
        in_setup[0].kind,
        Kind::Binary {
            args: vec!["survey".into(), "data/demo-point.csv".into()],
            background: false
        }
    );
    assert!(in_setup[0]
        .text
        .starts_with("cargo run --release -- survey data/demo-point.csv"));
    assert_eq!(in_setup[1].kind, Kind::CargoTest);
    assert_eq!(commands[0], *in_setup[0], "the main job is the README's first command");
}

/// The files `data/make-demo.sh` writes (its inputs: the plans, the sensor files).
const GENERATED: [&str; 10] = [
    "demo-point.csv",
    "demo-point.truth.csv",
    "demo-point-run2.csv",
    "demo-point-run2.truth.csv",
    "tie-on.jsonl",
    "tie-on.truth.csv",
    "probe.cal.json",
    "static.csv",
    "bad-rows.csv",
    "nbs14.csv",
];

/// `data/make-demo.sh` with the test's binary, from a copy of `data/` without the files it
/// writes, gives the committed bytes of every one, and touches nothing else.
#[cfg(unix)]
#[test]
fn make_demo_regenerates_the_bundled_data_byte_for_byte() {
    let script = std::fs::read_to_string(root().join("data/make-demo.sh")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    copy_dir(&root().join("data"), &data);
    for name in GENERATED {
        assert!(
            script.contains(&format!("data/{name}")),
            "make-demo.sh does not name data/{name}"
        );
        std::fs::remove_file(data.join(name)).unwrap();
    }
    let out = std::process::Command::new("sh")
        .arg(data.join("make-demo.sh"))
        .env("GYROSURVEY", assert_cmd::cargo::cargo_bin("gyrosurvey"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "make-demo.sh failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert_same_tree(&root().join("data"), &data, "data/ regenerated by make-demo.sh");
}

/// The NIST SP 1065 NBS14 1000-point recipe (p. 108).
fn nbs14_1000() -> Vec<f64> {
    let mut n: u64 = 1_234_567_890;
    (0..1000)
        .map(|_| {
            let y = n as f64 / 2_147_483_647.0;
            n = (16_807 * n) % 2_147_483_647;
            y
        })
        .collect()
}

/// `data/nbs14.csv` holds NIST's record exactly: t_s = 0, 1, ..., 999 and every y the
/// double the recipe gives, bit for bit.
#[test]
fn nbs14_csv_is_the_nist_record_bit_for_bit() {
    let text = std::fs::read_to_string(root().join("data/nbs14.csv")).unwrap();
    let mut rows = text.lines().filter(|l| !l.starts_with('#'));
    assert_eq!(rows.next(), Some("t_s,y"));
    let expected = nbs14_1000();
    let mut count = 0;
    for (i, (row, want)) in rows.zip(&expected).enumerate() {
        let (t, y) = row.split_once(',').unwrap();
        assert_eq!(t, i.to_string());
        let y: f64 = y.parse().unwrap();
        assert_eq!(y.to_bits(), want.to_bits(), "row {i}: {y} against {want}");
        count += 1;
    }
    assert_eq!(count, 1000);
    assert_eq!(text.lines().filter(|l| !l.starts_with('#')).count(), 1001);
}

/// The README's NBS14 command prints NIST's HDEV table (SP 1065 p. 108) to its 7 digits, as
/// the README says.
#[test]
fn readme_nbs14_command_gives_the_nist_hdev_table() {
    let readme = readme();
    let line = "gyrosurvey allan data/nbs14.csv --column y --kind hdev --taus 1,10,100 --format json";
    assert!(readme.contains(line));
    let doc = common::json(&[
        "allan",
        &root().join("data/nbs14.csv").display().to_string(),
        "--column",
        "y",
        "--kind",
        "hdev",
        "--taus",
        "1,10,100",
        "--format",
        "json",
    ]);
    let printed = [(1.0, 2.943883e-01), (10.0, 1.052754e-01), (100.0, 3.910860e-02)];
    let points = doc["points"].as_array().unwrap();
    assert_eq!(points.len(), printed.len());
    for (p, (tau, dev)) in points.iter().zip(printed) {
        assert_eq!(p["tau_s"].as_f64().unwrap(), tau);
        let got = p["dev"].as_f64().unwrap();
        assert!((got - dev).abs() <= 5e-7 * dev, "tau {tau}: {got} against NIST {dev}");
        assert!(
            readme.contains(&format!("{dev:.6e}").replace("e-", "e-0")),
            "README quotes {dev}"
        );
    }
}

#[test]
fn split_words_quotes_escapes_comments_and_refuses_shell_syntax() {
    let ok = |s: &str| split_words(s).unwrap();
    let w = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(ok("a  b\tc"), (w(&["a", "b", "c"]), false));
    assert_eq!(
        ok("a 'b c' \"d \\\" e\" f\\ g"),
        (w(&["a", "b c", "d \" e", "f g"]), false)
    );
    assert_eq!(ok("a b   # a comment 'x"), (w(&["a", "b"]), false));
    assert_eq!(ok("a b#c"), (w(&["a", "b#c"]), false));
    assert_eq!(ok("a ''"), (w(&["a", ""]), false));
    assert_eq!(ok("a b &"), (w(&["a", "b"]), true));
    assert_eq!(ok("a b& # bg"), (w(&["a", "b"]), true));
    for bad in [
        "a | b", "a > f", "a; b", "a && b", "a & b", "a $X", "a `b`", "a \"$X\"", "a 'b", "a *.csv", "a \\",
    ] {
        assert!(split_words(bad).is_err(), "{bad}");
    }
}

#[test]
fn readme_commands_joins_continuations_skips_comments_and_refuses_strangers() {
    let text = "intro\n```sh\n# a comment\ngyrosurvey a \\\n    --b 'c d'   # note\n\ncargo test\n```\n\
                ```\ngyrosurvey not-sh\n```\n```sh\ncargo run --release -- survey x.csv\n\
                gyrosurvey device emulate --x 1 &\n```\n";
    let c = readme_commands(text).unwrap();
    assert_eq!(c.len(), 4);
    assert_eq!(c[0].line, 4);
    assert_eq!(c[0].args(), ["a", "--b", "c d"]);
    assert_eq!(c[1].kind, Kind::CargoTest);
    assert_eq!(c[2].line, 13);
    assert_eq!(c[2].args(), ["survey", "x.csv"]);
    assert!(c[3].is_device());
    assert_eq!(
        c[3].kind,
        Kind::Binary {
            args: vec!["device".into(), "emulate".into(), "--x".into(), "1".into()],
            background: true
        }
    );
    for bad in [
        "```sh\nls data\n```\n",
        "```sh\ngyrosurvey survey x.csv &\n```\n",
        "```sh\ngyrosurvey a \\\n```\n",
        "```sh\ngyrosurvey a\n",
        "```sh\ngyrosurvey a | head\n```\n",
    ] {
        assert!(readme_commands(bad).is_err(), "{bad}");
    }
}

#[test]
fn outputs_named_are_the_values_of_output_flags() {
    let a: Vec<String> = [
        "survey", "x.csv", "-o", "y.json", "--plot", "p.svg", "--truth", "t.csv", "--format", "json",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    assert_eq!(outputs_named(&a), ["y.json", "p.svg", "t.csv"]);
}
