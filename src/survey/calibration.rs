//! The one calibration rule of every command: which calibration an input gets, and why.
//!
//! `--calibration FILE` (the caller's `given`), else the file the input's `calibration`
//! metadata names (relative to the input's folder). An input whose metadata says
//! `calibrated = yes` was calibrated when it was made: it gets none, and a calibration
//! given for it is refused (a calibration is never applied twice).

use super::error::{Error, Result};
use super::input::sibling;
use crate::core::sensor::Calibration;
use crate::io::calibration::read_calibration;
use crate::io::meta::Metadata;
use std::path::{Path, PathBuf};

/// Where the applied calibration came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The caller's (`--calibration`).
    Given,
    /// The file the input's `calibration` metadata names.
    Metadata,
    /// None: the input says `calibrated = yes`.
    AlreadyApplied,
    /// None: none given and the input names none.
    None,
}

/// The calibration an input gets, the file it was read from, and why.
#[derive(Debug, Clone)]
pub struct Applied {
    pub calibration: Option<Calibration>,
    pub file: Option<PathBuf>,
    pub source: Source,
}

impl Applied {
    /// Nothing applied, none named.
    pub fn none() -> Self {
        Applied {
            calibration: None,
            file: None,
            source: Source::None,
        }
    }

    /// The file the input's metadata named, when the calibration came from there (an input
    /// the caller found only by reading: no output may replace it).
    pub fn named_by_metadata(&self) -> Option<&Path> {
        match self.source {
            Source::Metadata => self.file.as_deref(),
            _ => None,
        }
    }

    /// A sentence for people: where the calibration came from (or why there is none).
    pub fn sentence(&self) -> &'static str {
        match self.source {
            Source::Given => "--calibration",
            Source::Metadata => "the log's calibration metadata",
            Source::AlreadyApplied => "none applied here: the input says calibrated = yes (applied when it was made)",
            Source::None => "none: no --calibration and the log names none (the probe's readings used as logged)",
        }
    }
}

/// True when the metadata says the input is calibrated already (`calibrated = yes`).
pub fn already_calibrated(meta: &Metadata) -> bool {
    meta.get("calibrated")
        .is_some_and(|v| v.trim().eq_ignore_ascii_case("yes"))
}

/// The rule of the module doc for the input `name` (at `path`, if a file) with metadata
/// `meta`, `given` the caller's calibration file.
pub fn choose(name: &str, path: Option<&Path>, meta: &Metadata, given: Option<&Path>) -> Result<Applied> {
    let already = already_calibrated(meta);
    match (given, meta.get("calibration")) {
        (Some(_), _) if already => Err(Error::Refused(format!(
            "{name}: the input is already calibrated (`calibrated = yes`): a calibration is not applied twice"
        ))),
        (Some(p), _) => Ok(Applied {
            calibration: Some(read_calibration(p)?),
            file: Some(p.to_path_buf()),
            source: Source::Given,
        }),
        (None, Some(_)) if already => Ok(Applied {
            source: Source::AlreadyApplied,
            ..Applied::none()
        }),
        (None, Some(rel)) => {
            let p = sibling(path, rel);
            let calibration = read_calibration(&p).map_err(|source| Error::Named {
                context: format!("{name}: the calibration its metadata names"),
                source: Box::new(source),
            })?;
            Ok(Applied {
                calibration: Some(calibration),
                file: Some(p),
                source: Source::Metadata,
            })
        }
        (None, None) if already => Ok(Applied {
            source: Source::AlreadyApplied,
            ..Applied::none()
        }),
        (None, None) => Ok(Applied::none()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(entries: &[(&str, &str)]) -> Metadata {
        let mut m = Metadata::default();
        for (k, v) in entries {
            m.set(k, *v);
        }
        m
    }

    #[test]
    fn the_rule_in_every_case() {
        let dir = tempfile::tempdir().unwrap();
        let cal = dir.path().join("probe.cal.json");
        std::fs::write(&cal, "{\"gyro_bias_dph\": 1.5}\n").unwrap();
        let log = dir.path().join("run.csv");
        // Given: applied.
        let a = choose("run.csv", Some(&log), &meta(&[]), Some(&cal)).unwrap();
        assert_eq!((a.source, a.file.as_deref()), (Source::Given, Some(cal.as_path())));
        assert!(a.calibration.is_some());
        // Named by the metadata, relative to the log's folder.
        let a = choose("run.csv", Some(&log), &meta(&[("calibration", "probe.cal.json")]), None).unwrap();
        assert_eq!((a.source, a.file.as_deref()), (Source::Metadata, Some(cal.as_path())));
        // Calibrated already: none, with or without a name; a given one refused.
        for m in [
            meta(&[("calibrated", "yes")]),
            meta(&[("calibrated", "YES"), ("calibration", "probe.cal.json")]),
        ] {
            let a = choose("run.csv", Some(&log), &m, None).unwrap();
            assert_eq!(a.source, Source::AlreadyApplied);
            assert!(a.calibration.is_none());
            let e = choose("run.csv", Some(&log), &m, Some(&cal)).unwrap_err().to_string();
            assert!(
                e.contains("already calibrated") && e.contains("not applied twice"),
                "{e}"
            );
        }
        // Neither.
        let a = choose("run.csv", Some(&log), &meta(&[]), None).unwrap();
        assert_eq!(a.source, Source::None);
        // A named file that is missing is an error naming the input.
        let e = choose("run.csv", Some(&log), &meta(&[("calibration", "nope.cal.json")]), None).unwrap_err();
        assert!(
            format!("{e:#}").contains("run.csv: the calibration its metadata names"),
            "{e:#}"
        );
    }
}
