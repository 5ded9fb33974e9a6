//! Helpers shared by the integration tests: the real binary and its JSON answers, and a
//! simulated point survey run through the station finder.
#![allow(dead_code)]

use std::path::PathBuf;

/// The project's root (for `data/` and `tests/data/`).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The real `gyrosurvey` binary.
pub fn bin() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("gyrosurvey").unwrap()
}

/// Runs the binary with `args` (which ask for `--format json`), asserts success and
/// returns the JSON document it printed.
pub fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&stdout(args)).unwrap()
}

/// Asserts that `doc` validates against the schema `gyrosurvey schema NAME` prints (the
/// first errors listed where it does not).
pub fn assert_schema_valid(name: &str, doc: &serde_json::Value) {
    let schema: serde_json::Value = serde_json::from_str(&stdout(&["schema", name])).unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(doc)
        .take(5)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect();
    assert!(errors.is_empty(), "{name} does not validate: {errors:#?}");
}

/// Runs the binary with `args`, asserts success and returns what it printed.
pub fn stdout(args: &[&str]) -> String {
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{:?}: {}",
        args,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Runs a point-survey plan through the simulator, `calibration` (if any) and the
/// streaming station finder: the truth and the stations found.
pub fn simulate_and_find(
    plan: &gyrosurvey::core::simulate::PointSurveyPlan,
    calibration: Option<&gyrosurvey::core::sensor::Calibration>,
) -> (
    Vec<gyrosurvey::core::simulate::StationTruth>,
    Vec<gyrosurvey::core::sample::StationPositions>,
) {
    use gyrosurvey::core::stations::{FinderOptions, StationFinder};
    let mut sim = gyrosurvey::core::simulate::PointSimulator::new(plan);
    let truth = sim.truth().to_vec();
    let mut finder = StationFinder::new(FinderOptions {
        tau_s: Some(plan.acquisition.tau_s),
        ..Default::default()
    });
    let mut found = Vec::new();
    for mut s in sim.by_ref() {
        if let Some(cal) = calibration {
            cal.apply(&mut s);
        }
        found.extend(finder.push(&s));
    }
    found.extend(finder.finish());
    (truth, found)
}

/// The program `name` on `PATH`, or None.
pub fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(name))
        .find(|p| p.is_file())
}

/// A test that needs a tool it does not find: under `CI=true` that is a failure (CI
/// installs the tool, `.ci/run`; a test that skips there passes unseen); elsewhere a note
/// on stderr, and the caller returns.
pub fn missing_tool(what: &str) {
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("CI=true and {what}: .ci/run installs it");
    }
    eprintln!("skipped: {what}");
}
