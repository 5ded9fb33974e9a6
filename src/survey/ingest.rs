//! Ingest: a raw log read once as a stream, calibrated by the one rule
//! ([`super::calibration`]), its point stations and their five frame positions found
//! (docs/FORMATS.md sections 1, 2, 4). Memory does not grow with the log's length.

use super::calibration::{self, Applied};
use super::error::Result;
use super::input::{Input, OpenLog};
use super::Progress;
use crate::core::sample::StationPositions;
use crate::core::stations::{FinderOptions, FinderStats, StationFinder};
use crate::io::log_reader::ReadOptions;
use crate::io::meta::Metadata;
use std::path::Path;

/// How to ingest.
#[derive(Debug, Clone, Default)]
pub struct IngestOptions {
    /// The caller's calibration file (`--calibration`), if any.
    pub calibration: Option<std::path::PathBuf>,
    pub skip_bad_rows: bool,
    /// `tau_s` None: the log's `tau_s` metadata, if any.
    pub finder: FinderOptions,
}

/// A log ingested: its facts and its stations.
#[derive(Debug, Clone)]
pub struct Ingested {
    pub file: String,
    /// The log's metadata, plus `calibrated = yes` when a calibration was applied.
    pub metadata: Metadata,
    /// The log's columns (header order).
    pub columns: Vec<String>,
    /// Samples read.
    pub records: u64,
    /// Rows skipped (with `skip_bad_rows`), and the messages of the first few.
    pub rejected_rows: u64,
    pub rejected: Vec<String>,
    pub t_first_s: f64,
    pub t_last_s: f64,
    /// From the time stamps: (records - 1) / (t_last - t_first); 0 with one record.
    pub sample_rate_hz: f64,
    pub stations: Vec<StationPositions>,
    /// The calibration applied to every sample, if any, and why.
    pub applied: Applied,
    /// The averaging time the positions were checked against, s.
    pub tau_s: Option<f64>,
    pub finder: FinderStats,
    /// The log's identity, from the one reading.
    pub identity: super::input::Identity,
}

impl Ingested {
    /// The calibration applied to every sample, if any.
    pub fn calibration(&self) -> Option<&crate::core::sensor::Calibration> {
        self.applied.calibration.as_ref()
    }
}

/// Reads, calibrates and finds the stations of the log `input` (streaming), reporting the
/// bytes read to `progress`.
pub fn ingest(input: Input, opts: &IngestOptions, progress: &mut dyn FnMut(Progress)) -> Result<Ingested> {
    let OpenLog {
        mut reader,
        file,
        path,
        size,
        identity,
    } = input.into_log(ReadOptions {
        skip_bad_rows: opts.skip_bad_rows,
    })?;
    let mut metadata = reader.header().metadata.clone();
    let columns = reader.header().columns.clone();
    let applied = calibration::choose(&file, path.as_deref(), &metadata, opts.calibration.as_deref())?;
    if applied.calibration.is_some() {
        metadata.set("calibrated", "yes");
    }
    let active = applied.calibration.as_ref().filter(|c| !c.is_neutral());
    let tau_s = match opts.finder.tau_s {
        Some(t) => Some(t),
        None => metadata.get_f64("tau_s", &file)?.filter(|t| *t > 0.0),
    };
    let mut finder = StationFinder::new(FinderOptions {
        tau_s,
        ..opts.finder.clone()
    });
    let mut stations = Vec::new();
    let (mut t_first_s, mut t_last_s) = (f64::NAN, f64::NAN);
    while let Some(mut s) = reader.next_sample()? {
        if let Some(c) = active {
            c.apply(&mut s);
        }
        if t_first_s.is_nan() {
            t_first_s = s.t_s;
        }
        t_last_s = s.t_s;
        if let Some(st) = finder.push(&s) {
            stations.push(st);
        }
        if reader.rows_read() % (1 << 16) == 0 {
            progress(Progress::bytes("ingest", reader.bytes_read(), size));
        }
    }
    progress(Progress::done("ingest"));
    let (last, stats) = finder.finish_with_stats();
    stations.extend(last);
    let records = reader.rows_read();
    let span = t_last_s - t_first_s;
    Ok(Ingested {
        file,
        metadata,
        columns,
        records,
        rejected_rows: reader.rows_skipped(),
        rejected: reader.skipped().iter().map(|e| e.to_string()).collect(),
        t_first_s,
        t_last_s,
        sample_rate_hz: if records > 1 && span > 0.0 {
            (records - 1) as f64 / span
        } else {
            0.0
        },
        stations,
        applied,
        tau_s,
        finder: stats,
        identity,
    })
}

/// [`ingest`] of the file at `path` (`-`: standard input), without progress.
pub fn ingest_path(path: &Path, opts: &IngestOptions) -> Result<Ingested> {
    ingest(Input::open(path)?, opts, &mut |_| {})
}
