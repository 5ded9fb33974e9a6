//! The JSON documents' schemas (docs/schema/, `gyrosurvey schema`): each checked-in schema is
//! the one the binary generates from its output types, and each command's JSON output on
//! the bundled data validates against its schema, carries `schema_version`, and has no
//! negative zero.
//!
//! After changing an output type, regenerate the schemas from the repository root:
//! `for n in $(gyrosurvey schema | cut -f1); do gyrosurvey schema $n > docs/schema/$n.schema.json; done`
//! (with `cargo run -q --` for `gyrosurvey`).

mod common;
use common::{bin, root, stdout};

/// Each document and a command on the bundled data that writes it (from the root).
const EXAMPLES: &[(&str, &[&str])] = &[
    (
        "budget-covariance",
        &[
            "budget",
            "--stations",
            "data/demo-point.stations.csv",
            "--model",
            "data/models/spe90408-example-3.model.json",
            "--format",
            "json",
            "-q",
        ],
    ),
    (
        "budget-covariance",
        &[
            "budget",
            "--stations",
            "data/demo-point.stations.csv",
            "--model",
            "probe",
            "--length-unit",
            "ft",
            "--confidence",
            "0.95",
            "--format",
            "json",
            "-q",
        ],
    ),
    (
        "budget-monte-carlo",
        &[
            "budget",
            "--monte-carlo",
            "3",
            "--stations",
            "data/tie-on.stations.csv",
            "--sensor",
            "data/probe.sensor.json",
            "--format",
            "json",
            "-q",
        ],
    ),
    (
        "budget-monte-carlo",
        &[
            "budget",
            "--monte-carlo",
            "3",
            "--stations",
            "data/tie-on.stations.csv",
            "--sensor",
            "data/probe.sensor.json",
            "--length-unit",
            "ft",
            "--format",
            "json",
            "-q",
        ],
    ),
    (
        "budget-station",
        &["budget", "data/demo-point.csv", "--format", "json", "-q"],
    ),
    (
        "budget-station",
        &[
            "budget",
            "--stations",
            "data/demo-point.stations.csv",
            "--length-unit",
            "ft",
            "--format",
            "json",
            "-q",
        ],
    ),
    ("budget-sweep", &["budget", "--sweep", "--format", "json", "-q"]),
    (
        "compare",
        &[
            "compare",
            "data/demo-point.stations.csv",
            "data/demo-point-run2.csv",
            "--format",
            "json",
            "-q",
        ],
    ),
    (
        "compare",
        &[
            "compare",
            "data/demo-point.csv",
            "data/demo-point-run2.csv",
            "--length-unit",
            "ft",
            "--format",
            "json",
            "-q",
        ],
    ),
    ("compass", &["compass", "data/demo-point.csv", "--format", "json", "-q"]),
    (
        "compass",
        &[
            "compass",
            "data/demo-point.csv",
            "--length-unit",
            "ft",
            "--north",
            "grid",
            "--longitude-deg",
            "5.3",
            "--format",
            "json",
            "-q",
        ],
    ),
    ("survey", &["survey", "data/demo-point.csv", "--format", "json", "-q"]),
    (
        "survey",
        &[
            "survey",
            "data/tie-on.jsonl",
            "--method",
            "closed",
            "--sensor",
            "data/probe.sensor.json",
            "--length-unit",
            "ft",
            "--tie-in",
            "4921.26,35.10,79.08,4492.26,675.85,1425.16",
            "--datum-elevation-m",
            "32.5",
            "--depth-reference",
            "RKB",
            "--format",
            "json",
            "-q",
        ],
    ),
    (
        "trajectory",
        &[
            "trajectory",
            "data/tie-on.stations.csv",
            "--tie-in",
            "1500,35.10,79.08,1369.24,206.00,434.38",
            "--datum-elevation-m",
            "32.5",
            "--budget",
            "probe",
            "--format",
            "json",
            "-q",
        ],
    ),
    (
        "trajectory",
        &[
            "trajectory",
            "data/demo-point.stations.csv",
            "--length-unit",
            "ft",
            "--north",
            "grid",
            "--grid-convergence-deg",
            "-1.5",
            "--format",
            "json",
            "-q",
        ],
    ),
    (
        "allan",
        &[
            "allan",
            "data/static.csv",
            "--kind",
            "oadev",
            "--taus",
            "octave",
            "--format",
            "json",
            "-q",
        ],
    ),
    ("ingest", &["ingest", "data/demo-point.csv", "--format", "json", "-q"]),
];

/// The documents no command on the bundled data writes, and the test file that validates
/// each against its schema instead (`device info` needs a probe: the emulator).
const VALIDATED_ELSEWHERE: &[(&str, &str)] = &[("device-info", "tests/device_cli.rs")];

fn names() -> Vec<String> {
    stdout(&["schema"])
        .lines()
        .map(|l| l.split('\t').next().unwrap().to_string())
        .collect()
}

fn schema(name: &str) -> serde_json::Value {
    serde_json::from_str(&stdout(&["schema", name])).unwrap()
}

#[test]
fn the_checked_in_schemas_are_the_generated_ones() {
    let names = names();
    assert!(!names.is_empty());
    for name in &names {
        let path = root().join("docs/schema").join(format!("{name}.schema.json"));
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (regenerate: see tests/schema.rs)", path.display()));
        let checked_in: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert!(
            checked_in == schema(name),
            "{} differs from `gyrosurvey schema {name}`: regenerate it (tests/schema.rs says how)",
            path.display()
        );
    }
    // Every document has an example here or a test elsewhere that validates it, and every
    // example names a document.
    let mut examples: Vec<&str> = EXAMPLES
        .iter()
        .map(|e| e.0)
        .chain(VALIDATED_ELSEWHERE.iter().map(|e| e.0))
        .collect();
    examples.sort_unstable();
    examples.dedup();
    let mut sorted = names.clone();
    sorted.sort_unstable();
    assert_eq!(
        examples, sorted,
        "an example of every document, and no example of a document that is not"
    );
    // The test named validates that document against its schema.
    for (name, test) in VALIDATED_ELSEWHERE {
        let text = std::fs::read_to_string(root().join(test)).unwrap();
        assert!(
            text.contains(&format!("\"{name}\"")) && text.contains("assert_schema_valid"),
            "{test} does not validate `{name}` against `gyrosurvey schema {name}`"
        );
    }
}

/// Any `-0` number in JSON text: `-0`, `-0.0`, `-0.000`, `-0e0` not followed by a digit
/// that makes it nonzero.
fn negative_zeros(text: &str) -> Vec<String> {
    let b = text.as_bytes();
    let mut found = Vec::new();
    for i in 0..b.len() {
        if b[i] == b'-' && b.get(i + 1) == Some(&b'0') && (i == 0 || !b[i - 1].is_ascii_alphanumeric()) {
            let mut j = i + 2;
            if b.get(j) == Some(&b'.') {
                j += 1;
                while b.get(j) == Some(&b'0') {
                    j += 1;
                }
            }
            let next = b.get(j).copied().unwrap_or(b' ');
            if !(next.is_ascii_digit() || next == b'e' || next == b'E') {
                found.push(text[i.saturating_sub(30)..(j + 10).min(text.len())].to_string());
            }
        }
    }
    found
}

#[test]
fn the_negative_zero_finder_finds_them() {
    assert_eq!(negative_zeros(r#"{"a": -0.0, "b": -0, "c": -0.000}"#).len(), 3);
    assert!(negative_zeros(r#"{"a": -0.01, "b": -10, "c": "x-0", "d": -0.5e-3}"#).is_empty());
}

#[test]
fn every_json_output_validates_against_its_schema() {
    for (name, args) in EXAMPLES {
        let out = bin().current_dir(root()).args(*args).output().unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(doc["schema_version"], "1.0", "{name}");
        let first_key = text.trim_start().trim_start_matches('{').trim_start();
        assert!(
            first_key.starts_with("\"schema_version\""),
            "{name}: schema_version first"
        );
        let zeros = negative_zeros(&text);
        assert!(zeros.is_empty(), "{name}: negative zero in {zeros:?}");
        common::assert_schema_valid(name, &doc);
    }
}

/// A schema rejects what it should: a document without `schema_version`, or with a string
/// where a number belongs (the validation cannot pass by accepting anything).
#[test]
fn a_schema_refuses_a_wrong_document() {
    let (name, args) = *EXAMPLES.iter().find(|e| e.0 == "compass").unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(
        &String::from_utf8(bin().current_dir(root()).args(args).output().unwrap().stdout).unwrap(),
    )
    .unwrap();
    let validator = jsonschema::validator_for(&schema(name)).unwrap();
    assert!(validator.is_valid(&doc));
    doc["latitude_deg"] = serde_json::json!("61.2");
    assert!(!validator.is_valid(&doc));
    doc.as_object_mut().unwrap().remove("schema_version");
    doc["latitude_deg"] = serde_json::json!(61.2);
    assert!(!validator.is_valid(&doc));
    // The hand-written trajectory document's schema refuses a key it does not know.
    let (name, args) = EXAMPLES.iter().find(|e| e.0 == "trajectory").unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(
        &String::from_utf8(bin().current_dir(root()).args(*args).output().unwrap().stdout).unwrap(),
    )
    .unwrap();
    let validator = jsonschema::validator_for(&schema(name)).unwrap();
    assert!(validator.is_valid(&doc));
    doc["stations"][1]["north_yd"] = serde_json::json!(1.0);
    assert!(!validator.is_valid(&doc));
}
