//! README.md runs as written: every command of its ```sh blocks runs, in README order, on
//! the bundled data with the real binary, and `data/make-demo.sh` regenerates the bundled
//! simulated files byte for byte.
//!
//! Extraction (`readme_commands`): inside a fenced block opened by ```sh, a line ending in
//! `\` is joined with the next; blank lines and lines starting with `#` are comments; every
//! other line is a command. Its words are split as a POSIX shell splits them without
//! expansions (`tokens`: single and double quotes, backslash escapes, `#` comments, the
//! operators `|`, `||`, `&&`, `;`, `&`, `<`, `>`, `>>` as tokens of their own); a parameter
//! or command substitution, a glob or a parenthesis fails the test (a README command is
//! literal), and so does `..` or an absolute path in a command that runs (it would reach
//! outside the working directory).
//!
//! How each runs:
//! - `gyrosurvey ARGS` and `cargo run --release -- ARGS` (the set-up's main job), plain
//!   words: the test's binary (`assert_cmd`) with ARGS.
//! - Any other line (a pipe, a redirection, `&&`, `~`, another program such as `gzip` or
//!   `mkdir`): `bash -e -o pipefail -c LINE`, with the test binary's directory first on
//!   `PATH` (so `gyrosurvey` is the test's binary) and `HOME` a temporary directory (so the
//!   completion files the README installs under `~` land there). A program it needs that is
//!   missing is `common::missing_tool` (a failure under `CI=true`).
//!
//! Skipped:
//! - `cargo test` (this suite) and `cargo install --path .` (a release build installed into
//!   the user's `~/.cargo/bin`; the set-up's `cargo run --release` builds the same binary,
//!   and the lines after it use the test's binary instead).
//! - The device session (`gyrosurvey device ...`, three commands). `device emulate` runs
//!   until it is stopped and prints the pseudo-terminal it opened, and `device info` and
//!   `device station` name that port (`/dev/pts/3` in the README stands for whatever the
//!   emulator printed), so they cannot run verbatim; tests/device_cli.rs runs the same
//!   session against the emulator.
//!
//! The commands run in a temporary directory holding a copy of `data/`, so their outputs
//! never land in the repository; afterwards the copy must still equal `data/` (no command
//! replaced an input), and every output a command names (`-o`, `--truth`, `--plot`, ...,
//! `> FILE`) must exist. Those written in the working directory, where a reader running the
//! README from the repository's root finds them, must be in `.gitignore`.

mod common;

use common::root;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// At least this many README commands must run: a broken extractor that finds none, or only
/// a few, fails here instead of passing.
const MIN_COMMANDS_RUN: usize = 30;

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
    /// `gyrosurvey ARGS` or `cargo run --release -- ARGS` in plain words: the binary with
    /// ARGS (`background`: a final `&`, allowed on a device command only).
    Binary { args: Vec<String>, background: bool },
    /// A line for the shell: the programs it starts (the first word of each pipeline
    /// element), the files it redirects output to, and its words.
    Shell {
        programs: Vec<String>,
        writes: Vec<String>,
        words: Vec<String>,
    },
    /// `cargo test`.
    CargoTest,
    /// `cargo install ...`.
    CargoInstall,
}

impl ReadmeCommand {
    fn args(&self) -> &[String] {
        match &self.kind {
            Kind::Binary { args, .. } => args,
            _ => &[],
        }
    }

    fn is_device(&self) -> bool {
        self.args().first().map(String::as_str) == Some("device")
    }

    /// The files the command says it writes: the values of its output options, or its
    /// output redirections.
    fn writes(&self) -> Vec<&str> {
        match &self.kind {
            Kind::Binary { args, .. } => outputs_named(args),
            Kind::Shell { writes, .. } => writes.iter().map(String::as_str).collect(),
            _ => Vec::new(),
        }
    }
}

/// A word or a shell operator of a command line.
#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Word(String),
    Op(&'static str),
}

/// Splits a command line as a POSIX shell does when it has nothing to expand: blanks
/// separate words, `'...'` is literal, `"..."` literal except `\"`, `\\`, `\$` and `` \` ``,
/// a backslash outside quotes takes the next character literally, an unquoted `#` at the
/// start of a word begins a comment, and `|`, `||`, `&&`, `;`, `&`, `<`, `>`, `>>` are
/// operators. An expansion (`$`, a backquote, a glob) or a parenthesis or brace is an error:
/// the test would have to expand it to know what the line does. A `~` is kept in its word
/// (only the shell expands it).
fn tokens(line: &str) -> Result<Vec<Tok>, String> {
    let mut out = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut chars = line.chars().peekable();
    let end_word = |word: &mut String, in_word: &mut bool, out: &mut Vec<Tok>| {
        if *in_word {
            out.push(Tok::Word(std::mem::take(word)));
            *in_word = false;
        }
    };
    while let Some(c) = chars.next() {
        match c {
            ' ' | '\t' => end_word(&mut word, &mut in_word, &mut out),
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
            '|' | '&' | ';' | '<' | '>' => {
                end_word(&mut word, &mut in_word, &mut out);
                let op = match (c, chars.peek()) {
                    ('|', Some('|')) => "||",
                    ('&', Some('&')) => "&&",
                    ('>', Some('>')) => ">>",
                    ('|', _) => "|",
                    ('&', _) => "&",
                    (';', _) => ";",
                    ('<', _) => "<",
                    _ => ">",
                };
                if op.len() == 2 {
                    chars.next();
                }
                out.push(Tok::Op(op));
            }
            '(' | ')' | '{' | '}' | '$' | '`' | '*' | '?' | '[' => {
                return Err(format!(
                    "shell syntax `{c}` in `{line}`: a README command must be literal"
                ))
            }
            c => {
                word.push(c);
                in_word = true;
            }
        }
    }
    end_word(&mut word, &mut in_word, &mut out);
    Ok(out)
}

/// The plain words of a line without operators, with whether it ends in `&`; None when it
/// has other operators or a `~` (a line for the shell).
fn plain_words(toks: &[Tok]) -> Option<(Vec<String>, bool)> {
    let (toks, background) = match toks.split_last() {
        Some((Tok::Op("&"), head)) => (head, true),
        _ => (toks, false),
    };
    let words = toks
        .iter()
        .map(|t| match t {
            Tok::Word(w) if !w.starts_with('~') => Some(w.clone()),
            _ => None,
        })
        .collect::<Option<Vec<_>>>()?;
    Some((words, background))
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
    let toks = tokens(&text).map_err(|e| format!("README.md:{line}: {e}"))?;
    let kind = match plain_words(&toks) {
        Some((words, background)) => match words.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
            ["gyrosurvey", ..] => Kind::Binary {
                args: words[1..].to_vec(),
                background,
            },
            ["cargo", "run", "--release", "--", ..] => Kind::Binary {
                args: words[4..].to_vec(),
                background,
            },
            ["cargo", "test"] if !background => Kind::CargoTest,
            ["cargo", "install", ..] if !background => Kind::CargoInstall,
            [] => return Err(format!("README.md:{line}: `{text}` has no command")),
            _ => shell(&toks),
        },
        None => shell(&toks),
    };
    let cmd = ReadmeCommand { line, text, kind };
    let background = matches!(cmd.kind, Kind::Binary { background: true, .. })
        || matches!(&cmd.kind, Kind::Shell { .. } if toks.contains(&Tok::Op("&")));
    if background && !cmd.is_device() {
        return Err(format!(
            "README.md:{line}: only the device emulator runs in the background"
        ));
    }
    Ok(cmd)
}

/// A line for the shell: its programs, the files it writes, its words.
fn shell(toks: &[Tok]) -> Kind {
    let mut programs = Vec::new();
    let mut writes = Vec::new();
    let mut words = Vec::new();
    let mut at_start = true;
    let mut after: Option<&str> = None;
    for t in toks {
        match t {
            Tok::Op(op) => {
                at_start = matches!(*op, "|" | "||" | "&&" | ";" | "&");
                after = Some(op);
            }
            Tok::Word(w) => {
                match after {
                    Some(">" | ">>") => writes.push(w.clone()),
                    Some("<") => {}
                    _ if at_start => programs.push(w.clone()),
                    _ => {}
                }
                at_start = false;
                after = None;
                words.push(w.clone());
            }
        }
    }
    Kind::Shell {
        programs,
        writes,
        words,
    }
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

/// The files a command says it writes: the values of its output options (`-`, standard
/// output, is not a file).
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
        .filter(|w| OUTPUT_FLAGS.contains(&w[0].as_str()) && w[1] != "-")
        .map(|w| w[1].as_str())
        .collect()
}

/// The whole README, in order, from a temporary copy of `data/`.
#[test]
fn every_readme_command_runs_as_written_on_the_bundled_data() {
    let commands = readme_commands(&readme()).unwrap_or_else(|e| panic!("{e}"));
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&root().join("data"), &dir.path().join("data"));
    let home = dir.path().join("home");
    std::fs::create_dir(&home).unwrap();
    let bin = assert_cmd::cargo::cargo_bin("gyrosurvey");
    let path = std::env::join_paths(
        std::iter::once(bin.parent().unwrap().to_path_buf())
            .chain(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())),
    )
    .unwrap();
    let bash = common::on_path("bash");
    let gitignore = std::fs::read_to_string(root().join(".gitignore")).unwrap();
    let ignored = |f: &str| gitignore.lines().any(|l| l.trim() == format!("/{f}"));

    let mut ran = 0;
    let mut skipped = Vec::new();
    for c in &commands {
        let words: &[String] = match &c.kind {
            Kind::CargoTest | Kind::CargoInstall => continue,
            Kind::Binary { .. } if c.is_device() => {
                skipped.push(c.line);
                continue;
            }
            Kind::Binary { args, .. } => args,
            Kind::Shell { words, .. } => words,
        };
        for w in words {
            assert!(
                !w.starts_with('/') && !w.split('/').any(|p| p == ".."),
                "README.md:{}: `{w}` reaches outside the working directory",
                c.line
            );
        }
        for f in c.writes() {
            assert!(
                f.starts_with("~/") || ignored(f),
                "README.md:{}: its output {f} is not in .gitignore (as /{f})",
                c.line
            );
        }
        let t0 = Instant::now();
        let out = match &c.kind {
            Kind::Binary { args, .. } => common::bin().current_dir(dir.path()).args(args).output().unwrap(),
            Kind::Shell { programs, .. } => {
                let Some(bash) = &bash else {
                    common::missing_tool(&format!("README.md:{} needs bash", c.line));
                    continue;
                };
                if let Some(p) = programs
                    .iter()
                    .find(|p| *p != "gyrosurvey" && common::on_path(p).is_none())
                {
                    common::missing_tool(&format!("README.md:{} needs `{p}`", c.line));
                    continue;
                }
                std::process::Command::new(bash)
                    .args(["-e", "-o", "pipefail", "-c", &c.text])
                    .current_dir(dir.path())
                    .env("PATH", &path)
                    .env("HOME", &home)
                    .env("PAGER", "cat")
                    .env("MANPAGER", "cat")
                    .stdin(std::process::Stdio::null())
                    .output()
                    .unwrap()
            }
            Kind::CargoTest | Kind::CargoInstall => unreachable!(),
        };
        let secs = t0.elapsed().as_secs_f64();
        assert!(
            out.status.success(),
            "README.md:{}: `{}` failed ({}):\n{}",
            c.line,
            c.text,
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        for f in c.writes() {
            let p = match f.strip_prefix("~/") {
                Some(rest) => home.join(rest),
                None => dir.path().join(f),
            };
            let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            assert!(len > 0, "README.md:{}: `{}` did not write {f}", c.line, c.text);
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
fn tokens_split_quotes_escapes_comments_and_operators_and_refuse_expansions() {
    let w = |s: &str| Tok::Word(s.to_string());
    let ok = |s: &str| tokens(s).unwrap();
    assert_eq!(ok("a  b\tc"), [w("a"), w("b"), w("c")]);
    assert_eq!(
        ok("a 'b c' \"d \\\" e\" f\\ g"),
        [w("a"), w("b c"), w("d \" e"), w("f g")]
    );
    assert_eq!(ok("a b   # a comment 'x"), [w("a"), w("b")]);
    assert_eq!(ok("a b#c ''"), [w("a"), w("b#c"), w("")]);
    assert_eq!(ok("a b& # bg"), [w("a"), w("b"), Tok::Op("&")]);
    assert_eq!(
        ok("a -o - -q|b - < x.csv && c >> y ; d > ~/e || f"),
        [
            w("a"),
            w("-o"),
            w("-"),
            w("-q"),
            Tok::Op("|"),
            w("b"),
            w("-"),
            Tok::Op("<"),
            w("x.csv"),
            Tok::Op("&&"),
            w("c"),
            Tok::Op(">>"),
            w("y"),
            Tok::Op(";"),
            w("d"),
            Tok::Op(">"),
            w("~/e"),
            Tok::Op("||"),
            w("f"),
        ]
    );
    for bad in [
        "a $X", "a `b`", "a \"$X\"", "a 'b", "a \"b", "a *.csv", "a (b)", "a {b}", "a \\",
    ] {
        assert!(tokens(bad).is_err(), "{bad}");
    }
}

#[test]
fn readme_commands_joins_continuations_skips_comments_and_classifies() {
    let text = "intro\n```sh\n# a comment\ngyrosurvey a \\\n    --b 'c d'   # note\n\ncargo test\n```\n\
                ```\ngyrosurvey not-sh\n```\n```sh\ncargo run --release -- survey x.csv\n\
                gyrosurvey device emulate --x 1 &\ngyrosurvey a -o - | gyrosurvey b - > c.csv\n\
                mkdir -p ~/d && gzip -c x < y > ~/d/z\ncargo install --path .\n```\n";
    let c = readme_commands(text).unwrap();
    assert_eq!(c.len(), 7);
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
    let Kind::Shell { programs, writes, .. } = &c[4].kind else {
        panic!("{:?}", c[4])
    };
    assert_eq!(
        (programs.as_slice(), writes.as_slice()),
        (
            &["gyrosurvey".to_string(), "gyrosurvey".to_string()][..],
            &["c.csv".to_string()][..]
        )
    );
    assert_eq!(c[4].writes(), ["c.csv"]);
    let Kind::Shell { programs, writes, .. } = &c[5].kind else {
        panic!("{:?}", c[5])
    };
    assert_eq!(programs, &["mkdir", "gzip"]);
    assert_eq!(writes, &["~/d/z"]);
    assert_eq!(c[6].kind, Kind::CargoInstall);
    for bad in [
        "```sh\ngyrosurvey survey x.csv &\n```\n",
        "```sh\ngyrosurvey a \\\n```\n",
        "```sh\ngyrosurvey a\n",
        "```sh\ngyrosurvey a $(b)\n```\n",
        "```sh\nls data/*.csv\n```\n",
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
    let b: Vec<String> = ["ingest", "x.csv", "-o", "-", "-q"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert!(outputs_named(&b).is_empty(), "standard output is not a file");
}
