//! `gyrosurvey ingest LOG`: validate a raw log, apply its calibration, find its point
//! stations and their five frame positions, print a summary and, with `-o`, write the
//! position summary (docs/FORMATS.md sections 1, 2, 4).
//!
//! ```text
//! gyrosurvey ingest well.csv -o well.positions.csv --tau 40
//! ```
//!
//! The work is [`crate::survey::ingest`]: the log is streamed (memory does not grow with
//! its length) and calibrated by the one rule ([`crate::survey::calibration`]).
//! `--tau` (else the log's `tau_s` metadata) is the averaging time each position must
//! have been held; shorter positions are reported.

use super::Common;
use crate::cmd::Format;
use crate::core::sample::StationPositions;
use crate::core::stations::FinderOptions;
use crate::io::number::fixed;
use crate::io::output::{emit, fmt_opt, render_table};
use crate::io::positions::write_positions;
use crate::survey::ingest::{ingest, IngestOptions, Ingested};
use crate::survey::Input;
use crate::units::{mps2_to_g, rps_to_dph};
use anyhow::{bail, Context, Result};
use schemars::JsonSchema;
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
#[command(
    after_help = "With -o FILE the position summary (docs/FORMATS.md section 2, *.positions.csv) is written \
there; the ingest summary goes to stdout in the --format asked for (with -o -, which writes the position \
summary to stdout, to stderr instead, unless --quiet)."
)]
pub struct Args {
    /// The raw probe log: CSV, or JSON Lines (*.jsonl, *.ndjson or first byte `{`).
    pub log: PathBuf,
    /// Skip rows that do not parse (counted and reported) instead of stopping at the first.
    #[arg(long)]
    pub skip_bad_rows: bool,
    /// Averaging time each frame position must have been held, s (default: the log's
    /// `tau_s` metadata; without either, not checked).
    #[arg(long, value_name = "S", value_parser = super::values::above(0.0, 3600.0, "s"))]
    pub tau: Option<f64>,
    #[command(flatten)]
    pub common: Common,
}

pub fn run(args: Args) -> Result<()> {
    let common = &args.common;
    let mut guard = common.guard();
    guard.input(&args.log, "the log of this command").check()?;
    if let Some(lat) = common.latitude {
        if !(-90.0..=90.0).contains(&lat) {
            bail!("--latitude {lat}: outside [-90, 90] deg");
        }
    }
    let opts = IngestOptions {
        calibration: common.calibration.clone(),
        skip_bad_rows: args.skip_bad_rows,
        finder: FinderOptions {
            tau_s: args.tau,
            ..FinderOptions::default()
        },
    };
    let mut ing = ingest(Input::open(&args.log)?, &opts, &mut super::progress(common.quiet))?;
    match common.latitude {
        Some(lat) => ing.metadata.set("latitude_deg", lat.to_string()),
        // A latitude in the log is checked here, not first where it is used.
        None => {
            ing.metadata.latitude_deg(&ing.file)?;
        }
    }
    notes(&ing, common.quiet);
    super::guard_metadata_calibration(&mut guard, &ing.applied, &ing.file);
    guard.check()?;
    if let Some(out) = &common.output {
        emit(Some(out), |w| {
            Ok::<_, anyhow::Error>(write_positions(w, &ing.metadata, &ing.stations)?)
        })
        .with_context(|| format!("cannot write {}", out.display()))?;
        if crate::io::text::is_stdin(out) {
            // The position summary has standard output: the ingest summary goes to stderr.
            if !common.quiet {
                let mut err = std::io::stderr().lock();
                write_summary(&mut err, common.format, &ing)?;
            }
            return Ok(());
        }
    }
    emit(None, |w| write_summary(w, common.format, &ing))
}

/// What the user should know that the summary does not say.
fn notes(ing: &Ingested, quiet: bool) {
    use super::note;
    if ing.rejected_rows > 0 {
        note(
            quiet,
            format!("{}: {} rows rejected; the first:", ing.file, ing.rejected_rows),
        );
        for r in &ing.rejected {
            note(quiet, format!("  {r}"));
        }
    }
    let f = &ing.finder;
    if f.no_angle > 0 {
        note(
            quiet,
            format!(
                "{}: {} samples have no frame angle (no `frame_deg` and the probe within 3 deg of the vertical): \
                 the frame's turns cannot be seen there",
                ing.file, f.no_angle
            ),
        );
    }
    if f.lone_rests > 0 {
        note(
            quiet,
            format!(
                "{}: {} rests where the frame did not turn are not stations",
                ing.file, f.lone_rests
            ),
        );
    }
    if f.unclassified_rests > 0 {
        note(
            quiet,
            format!(
                "{}: {} rests not near 0/90/180/270 deg from their station's first were left out",
                ing.file, f.unclassified_rests
            ),
        );
    }
    if ing.stations.is_empty() {
        note(quiet, format!("{}: no point stations found", ing.file));
    }
}

fn positions_list(st: &StationPositions) -> String {
    let v: Vec<String> = st.positions.iter().map(|p| p.position.to_string()).collect();
    v.join(" ")
}

fn problems_text(st: &StationPositions) -> String {
    let v: Vec<String> = st.problems.iter().map(|p| p.to_string()).collect();
    v.join("; ")
}

fn samples_of(st: &StationPositions) -> usize {
    st.positions.iter().filter_map(|p| p.samples).sum()
}

/// The summary in the form asked for.
fn write_summary(w: &mut dyn Write, format: Format, ing: &Ingested) -> Result<()> {
    match format {
        Format::Table => {
            let cal = match ing.calibration() {
                Some(_) => "applied",
                None => "none",
            };
            let facts = [
                ("log", ing.file.clone()),
                ("records", ing.records.to_string()),
                ("rejected rows", ing.rejected_rows.to_string()),
                (
                    "time span",
                    format!(
                        "{} .. {} s ({} s)",
                        fixed(ing.t_first_s, 3),
                        fixed(ing.t_last_s, 3),
                        fixed(ing.t_last_s - ing.t_first_s, 1)
                    ),
                ),
                ("sample rate", format!("{} Hz", fixed(ing.sample_rate_hz, 3))),
                ("calibration", cal.to_string()),
                ("tau", fmt_opt(ing.tau_s, 1) + " s"),
                ("stations found", ing.stations.len().to_string()),
            ];
            for (k, v) in facts {
                writeln!(w, "{k:<15} {v}")?;
            }
            if !ing.stations.is_empty() {
                let rows: Vec<Vec<String>> = ing
                    .stations
                    .iter()
                    .map(|st| {
                        vec![
                            st.station.to_string(),
                            fixed(st.md_m, 2),
                            positions_list(st),
                            samples_of(st).to_string(),
                            problems_text(st),
                        ]
                    })
                    .collect();
                writeln!(w)?;
                w.write_all(render_table(&["station", "md_m", "positions", "samples", "problems"], &rows).as_bytes())?;
            }
            writeln!(
                w,
                "(rounded for reading: times and the sample rate to 3 decimals, md_m to 2; --format json has full precision)"
            )?;
        }
        Format::Csv => {
            ing.metadata
                .for_output(&[("rounded", "md_m to 3 decimals".to_string())])
                .write_to(w)?;
            writeln!(w, "station,md_m,positions,samples,qc,problems")?;
            for st in &ing.stations {
                let qc: Vec<&str> = st.problems.iter().map(|p| p.qc_flag().name()).collect();
                writeln!(
                    w,
                    "{},{},{},{},{},{}",
                    st.station,
                    crate::io::number::Fixed(st.md_m, 3),
                    st.positions.len(),
                    samples_of(st),
                    qc.join(";"),
                    csv_text(&problems_text(st))
                )?;
            }
        }
        Format::Json => crate::io::json::write(w, &IngestDoc::new(ing))?,
    }
    Ok(())
}

/// A CSV field, quoted when it needs to be.
fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `ingest --format json` (docs/schema/ingest.schema.json).
#[derive(Debug, Serialize, JsonSchema)]
pub struct IngestDoc<'a> {
    /// The log as named on the command line.
    pub file: &'a str,
    /// Samples read.
    pub records: u64,
    /// Rows skipped (`--skip-bad-rows`), and the messages of the first few.
    pub rejected_rows: u64,
    pub rejected: &'a [String],
    /// The first and last time stamp, s.
    pub t_first_s: f64,
    pub t_last_s: f64,
    /// From the time stamps: (records - 1) / (t_last - t_first); 0 with one record.
    pub sample_rate_hz: f64,
    /// Whether a calibration was applied.
    pub calibrated: bool,
    /// The averaging time each position was checked against, s; null: not checked.
    pub tau_s: Option<f64>,
    /// Samples averaged into the positions (outliers not counted).
    pub samples_averaged: u64,
    /// Samples without a frame angle (no frame sensor and the probe near the vertical).
    pub samples_without_angle: u64,
    /// Rests where the frame did not turn (not stations).
    pub lone_rests: u64,
    /// Rests not near a multiple of 90 deg from their station's first, left out.
    pub unclassified_rests: u64,
    pub stations: Vec<StationRow>,
}

/// One point station found.
#[derive(Debug, Serialize, JsonSchema)]
pub struct StationRow {
    /// 1-based, in the order found.
    pub station: usize,
    /// Measured depth, m (0 where the log has none).
    pub md_m: f64,
    /// The positions found, in visiting order (up to five).
    pub positions: Vec<PositionRow>,
    pub problems: Vec<ProblemRow>,
}

/// One frame position's means.
#[derive(Debug, Serialize, JsonSchema)]
pub struct PositionRow {
    /// 1 to 5, in the order visited.
    pub position: u8,
    /// Mid-time of the averaging window, s.
    pub t_s: f64,
    /// Mean frame angle, deg; null without a frame sensor.
    pub frame_deg: Option<f64>,
    /// Mean gyro rate, deg/h.
    pub gyro_dph: f64,
    /// Mean specific force, g (9.80665 m/s^2).
    pub ax_g: f64,
    pub ay_g: f64,
    pub az_g: f64,
    /// Samples averaged (outliers not counted).
    pub samples: Option<usize>,
    /// Length of the averaging window, s.
    pub duration_s: Option<f64>,
}

/// A problem of a station: its QC name (docs/CLI.md "QC names") and what happened.
#[derive(Debug, Serialize, JsonSchema)]
pub struct ProblemRow {
    pub qc: &'static str,
    pub message: String,
}

impl<'a> IngestDoc<'a> {
    fn new(ing: &'a Ingested) -> IngestDoc<'a> {
        let stations = ing
            .stations
            .iter()
            .map(|st| StationRow {
                station: st.station,
                md_m: st.md_m,
                positions: st
                    .positions
                    .iter()
                    .map(|p| {
                        let a = p.accel_mps2.map(mps2_to_g);
                        PositionRow {
                            position: p.position,
                            t_s: p.t_s,
                            frame_deg: p.frame_rad.map(f64::to_degrees),
                            gyro_dph: rps_to_dph(p.gyro_rps),
                            ax_g: a.x,
                            ay_g: a.y,
                            az_g: a.z,
                            samples: p.samples,
                            duration_s: p.duration_s,
                        }
                    })
                    .collect(),
                problems: st
                    .problems
                    .iter()
                    .map(|p| ProblemRow {
                        qc: p.qc_flag().name(),
                        message: p.to_string(),
                    })
                    .collect(),
            })
            .collect();
        IngestDoc {
            file: &ing.file,
            records: ing.records,
            rejected_rows: ing.rejected_rows,
            rejected: &ing.rejected,
            t_first_s: ing.t_first_s,
            t_last_s: ing.t_last_s,
            sample_rate_hz: ing.sample_rate_hz,
            calibrated: ing.calibration().is_some(),
            tau_s: ing.tau_s,
            samples_averaged: ing.finder.averaged,
            samples_without_angle: ing.finder.no_angle,
            lone_rests: ing.finder.lone_rests,
            unclassified_rests: ing.finder.unclassified_rests,
            stations,
        }
    }
}
