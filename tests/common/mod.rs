//! Helpers shared by the integration tests: the real binary and its JSON answers.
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
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{:?}: {}",
        args,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}
