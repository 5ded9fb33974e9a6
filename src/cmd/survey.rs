//! `gyrosurvey survey LOG...`: the main job. Each log is ingested, compassed and turned
//! into a trajectory with its QC (a continuous-mode log, `mode = continuous`, is
//! integrated by `continuous` instead of compassed); several logs are processed in parallel. Prints the
//! station and trajectory table and a QC summary (or CSV / JSON). After compassing, the
//! repeatability check pairs stations repeated at one depth (`cmd::compare`). `--report`
//! also writes the survey report, one self-contained HTML page ([`crate::report`]).

use super::compass::{solution_columns, SolutionRow, SolveArgs};
use super::listing::{Datum, DatumArgs, Edge, LengthArgs};
use super::north::{North, NorthArgs};
use super::Common;
use crate::cmd::Format;
use crate::core::compass::BranchDecision;
use crate::core::qc::RepeatOptions;
use crate::core::trajectory::{self, TrajectoryPoint};
use crate::io::output::{emit, fmt_opt, render_table, AtomicFile};
use crate::io::stations_file::LengthUnit;
use crate::report::LogReport;
use crate::survey::{qc_summary, Input, QcSummary, RepeatRow, Settings};
use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use schemars::JsonSchema;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Raw probe logs (*.csv, *.jsonl) or position summaries; each is one survey.
    #[arg(required = true)]
    pub logs: Vec<PathBuf>,
    #[command(flatten)]
    pub solve: SolveArgs,
    /// A known point of the well, `MD,N,E,TVD` or the full tie-on `MD,INC,AZI,TVD,N,E`, in
    /// the listing's length unit (--length-unit, metres by default) and deg, true north;
    /// default: the hole is vertical
    /// from MD 0 at the origin down to the first station.
    #[arg(long, value_name = "MD,N,E,TVD | MD,INC,AZI,TVD,N,E", value_parser = super::parse_tie_in, allow_hyphen_values = true)]
    pub tie_in: Option<super::TieInArg>,
    /// The azimuth a station's branch is decided by where the gyro cannot decide it
    /// (QC `ambiguous`) and no gyro-decided station lies above or below it, deg (the
    /// planned azimuth, say).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg"))]
    pub azimuth_hint: Option<f64>,
    /// Azimuth of the vertical section, deg; default: the closure direction at TD.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg"))]
    pub vs_azimuth: Option<f64>,
    /// Also write the survey report: one self-contained HTML page (tables and inline SVG
    /// plots, one part per log), written atomically.
    #[arg(long, value_name = "FILE.html", value_parser = super::values::file_output)]
    pub report: Option<PathBuf>,
    #[command(flatten)]
    pub length: LengthArgs,
    #[command(flatten)]
    pub north: NorthArgs,
    #[command(flatten)]
    pub datum: DatumArgs,
    #[command(flatten)]
    pub sign_off: SignOffArgs,
    #[command(flatten)]
    pub common: Common,
}

/// The report's approval block: names and dates (else the log's `prepared_by`,
/// `prepared_date`, ... metadata; else blank lines to sign on).
#[derive(Debug, Clone, clap::Args)]
#[command(next_help_heading = "Report sign-off")]
pub struct SignOffArgs {
    /// Who prepared the report (else metadata `prepared_by`).
    #[arg(long, value_name = "NAME")]
    pub prepared_by: Option<String>,
    /// When, YYYY-MM-DD (else metadata `prepared_date`).
    #[arg(long, value_name = "YYYY-MM-DD", value_parser = super::values::date)]
    pub prepared_date: Option<String>,
    /// Who checked it (else metadata `checked_by`).
    #[arg(long, value_name = "NAME")]
    pub checked_by: Option<String>,
    /// When, YYYY-MM-DD (else metadata `checked_date`).
    #[arg(long, value_name = "YYYY-MM-DD", value_parser = super::values::date)]
    pub checked_date: Option<String>,
    /// Who approved it (else metadata `approved_by`).
    #[arg(long, value_name = "NAME")]
    pub approved_by: Option<String>,
    /// When, YYYY-MM-DD (else metadata `approved_date`).
    #[arg(long, value_name = "YYYY-MM-DD", value_parser = super::values::date)]
    pub approved_date: Option<String>,
}

impl SignOffArgs {
    /// The sign-off block: each option, else the first log's metadata that states it.
    fn resolve(&self, logs: &[LogReport]) -> crate::report::SignOff {
        let meta = |key: &str| {
            logs.iter()
                .find_map(|l| l.metadata.get(key))
                .map(|v| v.trim().to_string())
                .filter(|v| !v.is_empty())
        };
        let one = |name: &Option<String>, date: &Option<String>, role: &str| crate::report::Signature {
            name: name.clone().or_else(|| meta(&format!("{role}_by"))),
            date: date.clone().or_else(|| meta(&format!("{role}_date"))),
        };
        crate::report::SignOff {
            prepared: one(&self.prepared_by, &self.prepared_date, "prepared"),
            checked: one(&self.checked_by, &self.checked_date, "checked"),
            approved: one(&self.approved_by, &self.approved_date, "approved"),
        }
    }
}

/// One log's survey, and what the report states about it (with `--report`).
pub struct Survey {
    pub survey: crate::survey::Survey,
    pub report: Option<LogReport>,
}

impl Args {
    /// The library's settings of every log's survey.
    pub fn settings(&self) -> Settings {
        Settings {
            compass: self.solve.settings(),
            // `survey` runs continuous logs with the continuous command's defaults.
            run: crate::survey::RunSettings::default(),
            sources: self.common.sources(),
            tie_in: self.tie_in.map(|t| t.in_unit(self.length.or_input(LengthUnit::Metre))),
            azimuth_hint_rad: self.azimuth_hint.map(f64::to_radians),
            vs_azimuth_rad: self.vs_azimuth.map(f64::to_radians),
            repeat: RepeatOptions::default(),
        }
    }
}

pub fn run(args: Args) -> Result<()> {
    let mut guard = args.common.guard();
    guard
        .maybe_output(args.report.as_ref(), "the --report output of this command")
        .maybe_input(args.solve.sensor.as_ref(), super::SENSOR_FILE);
    for log in &args.logs {
        guard.input(log, "a log of this command");
    }
    guard.check()?;
    let results: Vec<Result<Survey>> = args.logs.par_iter().map(|log| survey_one(log, &args)).collect();
    let mut surveys = Vec::new();
    let mut errors = Vec::new();
    for r in results {
        match r {
            Ok(s) => surveys.push(s),
            Err(e) => errors.push(format!("{e:#}")),
        }
    }
    if !errors.is_empty() {
        // No output at all when any log failed: a batch is whole or not written.
        bail!(
            "{} of {} logs failed:\n  {}",
            errors.len(),
            args.logs.len(),
            errors.join("\n  ")
        );
    }
    for s in &surveys {
        let c = &s.survey.compassed;
        super::guard_metadata_calibration(&mut guard, &c.facts.calibration, &c.file);
    }
    guard.check()?;
    // The report is made (in memory, then under a temporary name) before any output is
    // written, and renamed into place after it: a failure leaves neither.
    let report = match &args.report {
        Some(path) => {
            let logs: Vec<LogReport> = surveys.iter_mut().filter_map(|s| s.report.take()).collect();
            let doc = crate::report::Report {
                generated_utc: crate::report::facts::now_utc(),
                command_line: command_line(),
                sign_off: args.sign_off.resolve(&logs),
                logs,
            };
            let html = crate::report::render(&doc)?;
            let mut f = AtomicFile::create(path)?;
            f.write_all(html.as_bytes())
                .with_context(|| format!("cannot write {}", path.display()))?;
            Some(f)
        }
        None => None,
    };
    let listing = ListingArgs {
        length: args.length,
        north: &args.north,
        datum: &args.datum,
        vs_azimuth_deg: args.vs_azimuth,
    };
    emit(args.common.output.as_deref(), |w| {
        write_surveys(w, args.common.format, &surveys, &args.settings(), &listing)
    })?;
    match report {
        Some(f) => Ok(f.commit()?),
        None => Ok(()),
    }
}

/// The command line as typed (arguments with spaces quoted), for the report to state: the
/// program's name, not the path of its binary on this machine.
fn command_line() -> String {
    std::iter::once("gyrosurvey".to_string())
        .chain(std::env::args().skip(1))
        .map(|a| {
            if a.contains(char::is_whitespace) {
                format!("'{a}'")
            } else {
                a
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn survey_one(log: &Path, args: &Args) -> Result<Survey> {
    let settings = args.settings();
    let input = Input::open(log)?;
    let survey = crate::survey::run(input, &settings, &mut super::progress(args.common.quiet))?;
    for n in &survey.compassed.facts.notes {
        super::note(args.common.quiet, n);
    }
    let report = match &args.report {
        Some(_) => {
            let c = &survey.compassed;
            let conventions = crate::report::Conventions {
                north: args.north.resolve(
                    &c.metadata,
                    &c.file,
                    Some(super::listing::latitude_deg(c.site.latitude_rad)),
                )?,
                depth_reference: args
                    .datum
                    .depth_reference
                    .clone()
                    .or_else(|| c.metadata.get("depth_reference").map(|v| v.trim().to_string())),
                datum: args.datum.resolve(&c.metadata, &c.file)?,
            };
            Some(crate::report::gather::log_report(&survey, &settings, conventions)?)
        }
        None => None,
    };
    Ok(Survey { survey, report })
}

/// A length or rate of a listing row in the listing's unit: the key with the unit's suffix
/// is written (`north_m` or `north_ft`, `dls_deg_30m` or `dls_deg_100ft`), null where the
/// station has no point; the other is absent.
type InUnit = Option<Option<f64>>;

/// A row's trajectory numbers in the listing's convention (the `survey` JSON keys).
#[derive(Serialize, JsonSchema, Default)]
struct Coordinates {
    #[serde(skip_serializing_if = "Option::is_none")]
    north_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    north_ft: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    east_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    east_ft: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    tvd_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    tvd_ft: InUnit,
    /// TVD below mean sea level: only where the datum's elevation is known.
    #[serde(skip_serializing_if = "Option::is_none")]
    tvdss_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    tvdss_ft: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    dls_deg_30m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    dls_deg_100ft: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    build_deg_30m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    build_deg_100ft: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    turn_deg_30m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    turn_deg_100ft: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    vsec_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    vsec_ft: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    closure_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    closure_ft: InUnit,
    /// In the listing's north, [0, 360).
    closure_direction_deg: Option<f64>,
}

/// What a listing row's numbers are made with: the convention, the vertical section's
/// azimuth in the listing's north (rad), the datum.
struct Listing<'a> {
    edge: Edge<'a>,
    vs_azimuth_rad: f64,
    datum: Option<&'a Datum>,
    /// Whether the listing has a TVDSS column (empty for a log without a datum in a
    /// batch where another log has one).
    tvdss_column: bool,
}

impl Listing<'_> {
    /// The columns of [`Listing::values`], by the unit: north, east, TVD, TVDSS (only with
    /// a datum), DLS, build, turn, vertical section, closure, closure direction.
    fn columns(&self) -> Vec<String> {
        let e = &self.edge;
        let mut c = vec![e.key("north"), e.key("east"), e.key("tvd")];
        if self.tvdss_column {
            c.push(e.key("tvdss"));
        }
        c.extend([e.rate_key("dls_deg"), e.rate_key("build_deg"), e.rate_key("turn_deg")]);
        c.extend([e.key("vsec"), e.key("closure"), "closure_direction_deg".into()]);
        c
    }

    /// Point `p`'s numbers in [`Listing::columns`] order: offsets turned to the listing's
    /// north and in its unit, the section on its azimuth there (the same plane as in true
    /// north), rates per the unit's course.
    fn values(&self, p: &TrajectoryPoint) -> Vec<f64> {
        let e = &self.edge;
        let (n, east) = e.north_east(p.north_m, p.east_m);
        let (closure_m, closure_rad) = trajectory::closure(p);
        let (sv, cv) = self.vs_azimuth_rad.sin_cos();
        let mut v = vec![n, east, e.length(p.tvd_m)];
        if self.tvdss_column {
            v.push(self.datum.map_or(f64::NAN, |d| e.length(p.tvd_m - d.elevation_m)));
        }
        v.extend([
            e.per_course(p.dls_rad_per_m),
            e.per_course(p.build_rad_per_m),
            e.per_course(p.turn_rad_per_m),
            n * cv + east * sv,
            e.length(closure_m),
            e.azimuth_deg(closure_rad),
        ]);
        v
    }

    /// A point's [`Listing::values`] (None: a station without a point) as [`Coordinates`].
    fn coordinates(&self, v: Option<&[f64]>) -> Coordinates {
        let feet = self.edge.unit == LengthUnit::Foot;
        let mut k = 0;
        let mut next = || {
            let x = v.map(|v| v[k]);
            k += 1;
            x
        };
        let pair = |x: Option<f64>| if feet { (None, Some(x)) } else { (Some(x), None) };
        let (north_m, north_ft) = pair(next());
        let (east_m, east_ft) = pair(next());
        let (tvd_m, tvd_ft) = pair(next());
        let (tvdss_m, tvdss_ft) = match self.tvdss_column {
            true => pair(next().filter(|x| x.is_finite())),
            false => (None, None),
        };
        let (dls_deg_30m, dls_deg_100ft) = pair(next());
        let (build_deg_30m, build_deg_100ft) = pair(next());
        let (turn_deg_30m, turn_deg_100ft) = pair(next());
        let (vsec_m, vsec_ft) = pair(next());
        let (closure_m, closure_ft) = pair(next());
        Coordinates {
            north_m,
            north_ft,
            east_m,
            east_ft,
            tvd_m,
            tvd_ft,
            tvdss_m,
            tvdss_ft,
            dls_deg_30m,
            dls_deg_100ft,
            build_deg_30m,
            build_deg_100ft,
            turn_deg_30m,
            turn_deg_100ft,
            vsec_m,
            vsec_ft,
            closure_m,
            closure_ft,
            closure_direction_deg: next(),
        }
    }
}

/// A station row with its coordinates (the `survey` JSON shape).
#[derive(Serialize, JsonSchema)]
struct Row {
    #[serde(flatten)]
    solution: SolutionRow,
    #[serde(flatten)]
    coordinates: Coordinates,
    /// `measured`, or `borrowed` for a vertical station (no azimuth of its own: the path
    /// takes the nearest solved one); null where the station has no point.
    azimuth_source: Option<&'static str>,
    /// The listing's numbers in [`Listing::columns`] order (CSV, table).
    #[serde(skip)]
    values: Option<Vec<f64>>,
}

fn rows(s: &Survey, listing: &Listing) -> Vec<Row> {
    s.survey
        .compassed
        .solutions
        .iter()
        .zip(&s.survey.points)
        .map(|(sol, p)| {
            let values = p.as_ref().map(|p| listing.values(p));
            Row {
                solution: SolutionRow::new(sol, &listing.edge),
                coordinates: listing.coordinates(values.as_deref()),
                azimuth_source: p.map(|_| {
                    if sol.azimuth_rad.is_some() {
                        "measured"
                    } else {
                        "borrowed"
                    }
                }),
                values,
            }
        })
        .collect()
}

/// The tie-in as the first row of a survey's listing (`--tie-in`), marked `"tie_in": true`.
#[derive(Serialize, JsonSchema)]
struct TieRow {
    tie_in: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    md_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    md_ft: Option<f64>,
    inclination_deg: f64,
    azimuth_deg: f64,
    #[serde(flatten)]
    coordinates: Coordinates,
    azimuth_source: &'static str,
    #[serde(skip)]
    md: f64,
    #[serde(skip)]
    values: Vec<f64>,
}

/// A row of a survey's JSON listing: the tie-in or a station.
#[derive(Serialize, JsonSchema)]
#[serde(untagged)]
enum ListRow {
    TieIn(Box<TieRow>),
    Station(Box<Row>),
}

/// The tie-in row of survey `s` (None without a tie-in or without a solved station, whose
/// direction a four-number tie-in takes).
fn tie_row(s: &Survey, settings: &Settings, listing: &Listing) -> Option<TieRow> {
    let tie = settings.tie_in.as_ref()?;
    let first = s.survey.points.iter().flatten().next()?;
    let p = trajectory::tie_in_point(
        tie,
        &trajectory::SurveyStation {
            md_m: first.md_m,
            inclination_rad: first.inclination_rad,
            azimuth_rad: first.azimuth_rad,
        },
        s.survey.vs_azimuth_rad,
    );
    // The tie-in point has no course above it: DLS and the rates are 0.
    let md = listing.edge.length(p.md_m);
    let feet = listing.edge.unit == LengthUnit::Foot;
    let values = listing.values(&p);
    Some(TieRow {
        tie_in: true,
        md_m: (!feet).then_some(md),
        md_ft: feet.then_some(md),
        inclination_deg: p.inclination_rad.to_degrees(),
        azimuth_deg: listing.edge.azimuth_deg(p.azimuth_rad),
        coordinates: listing.coordinates(Some(&values)),
        azimuth_source: "tie-in",
        md,
        values,
    })
}

/// The closure at the last station, in the listing's convention.
#[derive(Serialize, JsonSchema)]
struct ClosureDoc {
    #[serde(skip_serializing_if = "Option::is_none")]
    distance_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    distance_ft: Option<f64>,
    direction_deg: f64,
}

/// One log's survey in `survey --format json`.
#[derive(Serialize, JsonSchema)]
struct SurveyDoc {
    file: String,
    latitude_deg: f64,
    method: &'static str,
    records: Option<u64>,
    rejected_rows: u64,
    /// The listing's length unit: `m` or `ft`.
    length_unit: &'static str,
    /// The north the azimuths, headings and north/east offsets refer to: `true` or `grid`.
    north_reference: &'static str,
    /// Grid convergence, deg (positive where grid north lies east of true north), where known.
    grid_convergence_deg: Option<f64>,
    grid_convergence_source: Option<String>,
    /// What the depths are measured from (RKB, DF, GL ...), where stated.
    depth_reference: Option<String>,
    /// The depth reference's elevation above mean sea level, m (null: no TVDSS).
    datum_elevation_m: Option<f64>,
    /// In the listing's north.
    vs_azimuth_deg: f64,
    vs_azimuth_source: &'static str,
    stations: Vec<ListRow>,
    closure: Option<ClosureDoc>,
    qc_summary: QcSummary,
    repeatability: Vec<RepeatRow>,
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    drift_closures: Vec<super::compass::ClosureRow>,
}

/// `survey --format json` (docs/schema/survey.schema.json): one document per log.
#[derive(Serialize, JsonSchema)]
pub struct SurveysDoc {
    surveys: Vec<SurveyDoc>,
}

/// The listing conventions of each survey: the north reference (from the options and the
/// log's metadata), the datum, the vertical section's azimuth in that north.
struct Conventions {
    north: North,
    datum: Option<Datum>,
    vs_azimuth_rad: f64,
}

fn conventions(s: &Survey, opts: &ListingArgs) -> Result<Conventions> {
    let c = &s.survey.compassed;
    let north = opts.north.resolve(
        &c.metadata,
        &c.file,
        Some(super::listing::latitude_deg(c.site.latitude_rad)),
    )?;
    let datum = opts.datum.resolve(&c.metadata, &c.file)?;
    // `--vs-azimuth` is in the listing's north; the closure direction at TD is turned to it.
    let vs_azimuth_rad = match opts.vs_azimuth_deg {
        Some(deg) => deg.to_radians(),
        None => s.survey.vs_azimuth_rad - north.reference.offset_rad(),
    };
    Ok(Conventions {
        north,
        datum,
        vs_azimuth_rad,
    })
}

/// The listing options of `survey`, gathered for the writers.
struct ListingArgs<'a> {
    length: LengthArgs,
    north: &'a NorthArgs,
    datum: &'a DatumArgs,
    vs_azimuth_deg: Option<f64>,
}

fn write_surveys(
    w: &mut dyn Write,
    format: Format,
    surveys: &[Survey],
    settings: &Settings,
    opts: &ListingArgs,
) -> Result<()> {
    let conventions: Vec<Conventions> = surveys.iter().map(|s| conventions(s, opts)).collect::<Result<_>>()?;
    let unit = opts.length.or_input(LengthUnit::Metre);
    // JSON lists each log on its own; CSV and the table give every log the same columns.
    let any_datum = conventions.iter().any(|c| c.datum.is_some());
    let listing = |k: usize| Listing {
        edge: Edge {
            unit,
            north: &conventions[k].north,
        },
        vs_azimuth_rad: conventions[k].vs_azimuth_rad,
        datum: conventions[k].datum.as_ref(),
        tvdss_column: if format == Format::Json {
            conventions[k].datum.is_some()
        } else {
            any_datum
        },
    };
    match format {
        Format::Json => {
            let docs: Vec<SurveyDoc> = surveys
                .iter()
                .enumerate()
                .map(|(k, s)| {
                    let l = listing(k);
                    let c = &s.survey.compassed;
                    SurveyDoc {
                        file: c.file.clone(),
                        latitude_deg: super::listing::latitude_deg(c.site.latitude_rad),
                        method: c.method.name(),
                        records: c.records,
                        rejected_rows: c.rejected_rows,
                        length_unit: unit.suffix(),
                        north_reference: l.edge.north.reference.name(),
                        grid_convergence_deg: l.edge.north.convergence_rad.map(f64::to_degrees),
                        grid_convergence_source: l.edge.north.source.clone(),
                        depth_reference: l.datum.and_then(|d| d.reference.clone()),
                        datum_elevation_m: l.datum.map(|d| d.elevation_m),
                        vs_azimuth_deg: crate::units::wrap_360(l.vs_azimuth_rad.to_degrees()),
                        vs_azimuth_source: s.survey.vs_azimuth_source,
                        stations: tie_row(s, settings, &l)
                            .map(|t| ListRow::TieIn(Box::new(t)))
                            .into_iter()
                            .chain(rows(s, &l).into_iter().map(|r| ListRow::Station(Box::new(r))))
                            .collect(),
                        closure: s.survey.points.iter().rev().flatten().next().map(|p| {
                            let (d, a) = trajectory::closure(p);
                            let d = l.edge.length(d);
                            let feet = unit == LengthUnit::Foot;
                            ClosureDoc {
                                distance_m: (!feet).then_some(d),
                                distance_ft: feet.then_some(d),
                                direction_deg: l.edge.azimuth_deg(a),
                            }
                        }),
                        qc_summary: qc_summary(c),
                        repeatability: s.survey.repeats.clone(),
                        drift_closures: c.drift_closures.iter().map(super::compass::ClosureRow::from).collect(),
                    }
                })
                .collect();
            crate::io::json::write(w, &SurveysDoc { surveys: docs })?;
        }
        Format::Csv => {
            // One `#` block for the batch, the first log's: the logs must agree on what it
            // states about the listing.
            if let Some(k) = (1..surveys.len())
                .find(|&k| conventions[k].north != conventions[0].north || conventions[k].datum != conventions[0].datum)
            {
                return Err(super::values::usage(format!(
                    "--format csv: {} and {} differ in north reference or datum, which the CSV states once; list them separately",
                    surveys[0].survey.compassed.file, surveys[k].survey.compassed.file
                )));
            }
            if let Some(s) = surveys.first() {
                let l = listing(0);
                let c = &s.survey.compassed;
                super::listing::csv_metadata(
                    &c.metadata,
                    Some(super::listing::latitude_deg(c.site.latitude_rad)),
                    &l.edge,
                    l.datum,
                    None,
                )
                .write_to(w)?;
            }
            let mut out = csv::Writer::from_writer(w);
            let tied = settings.tie_in.is_some();
            let traj_columns = listing(0).columns();
            let header: Vec<String> = std::iter::once("file".to_string())
                .chain(solution_columns(unit).into_iter().map(String::from))
                .chain(traj_columns.iter().cloned())
                .chain(["azimuth_source".to_string()])
                .chain(tied.then(|| "tie_in".to_string()))
                .collect();
            out.write_record(&header)?;
            let o = |x: Option<f64>| x.map(crate::io::number::plain).unwrap_or_default();
            let md_column = solution_columns(unit)[1];
            for (k, s) in surveys.iter().enumerate() {
                let l = listing(k);
                if let Some(t) = tie_row(s, settings, &l) {
                    // The station's other columns are empty on the tie-in row.
                    let mut cells = vec![s.survey.compassed.file.clone()];
                    cells.extend(solution_columns(unit).iter().map(|c| match *c {
                        "inclination_deg" => o(Some(t.inclination_deg)),
                        "azimuth_deg" => o(Some(t.azimuth_deg)),
                        c if c == md_column => o(Some(t.md)),
                        _ => String::new(),
                    }));
                    cells.extend(t.values.iter().map(|x| o(Some(*x))));
                    cells.push(t.azimuth_source.into());
                    cells.push("true".into());
                    out.write_record(&cells)?;
                }
                for r in rows(s, &l) {
                    let mut cells = vec![s.survey.compassed.file.clone()];
                    cells.extend(r.solution.csv_cells());
                    match &r.values {
                        Some(v) => cells.extend(v.iter().map(|x| o(Some(*x)))),
                        None => cells.extend(traj_columns.iter().map(|_| String::new())),
                    }
                    cells.push(r.azimuth_source.unwrap_or_default().into());
                    if tied {
                        cells.push("false".into());
                    }
                    out.write_record(&cells)?;
                }
            }
            out.flush()?;
        }
        Format::Table => {
            for (k, s) in surveys.iter().enumerate() {
                if k > 0 {
                    writeln!(w)?;
                }
                write_table(w, s, settings, &listing(k))?;
            }
        }
    }
    Ok(())
}

fn write_table(w: &mut dyn Write, s: &Survey, settings: &Settings, l: &Listing) -> Result<()> {
    let c = &s.survey.compassed;
    let u = l.edge.unit.suffix();
    writeln!(
        w,
        "Survey {}: {} stations, method {}, latitude {:.4} deg{}; azimuths to {}",
        c.file,
        c.solutions.len(),
        c.method.name(),
        super::listing::latitude_deg(c.site.latitude_rad),
        c.records
            .map(|r| format!(", {r} records, {} rejected", c.rejected_rows))
            .unwrap_or_default(),
        l.edge.north_text()
    )?;
    // The compass table's first six columns (station to azimuth sigma), the
    // coordinates (north, east, TVD, TVDSS with a datum, DLS, section), then its QC column.
    const FROM_COMPASS: usize = 6;
    let columns = l.columns();
    let shown: Vec<usize> = columns
        .iter()
        .enumerate()
        .filter(|(_, name)| {
            ["north", "east", "tvd", "tvdss", "dls", "vsec"]
                .iter()
                .any(|stem| name.starts_with(&format!("{stem}_")))
        })
        .map(|(k, _)| k)
        .collect();
    let compass_columns = super::compass::table_columns(l.edge.unit);
    let headers: Vec<&str> = compass_columns[..FROM_COMPASS]
        .iter()
        .copied()
        .chain(shown.iter().map(|&k| columns[k].as_str()))
        .chain(compass_columns.last().copied())
        .collect();
    let pick = |v: Option<&Vec<f64>>| -> Vec<String> {
        shown
            .iter()
            .map(|&k| fmt_opt(v.map(|v| v[k]).filter(|x| x.is_finite()), 2))
            .collect()
    };
    let tie: Option<Vec<String>> = tie_row(s, settings, l).map(|t| {
        let mut cells = vec!["tie-in".to_string()];
        cells.extend([t.md, t.inclination_deg, t.azimuth_deg].map(|x| fmt_opt(Some(x), 2)));
        cells.extend((4..FROM_COMPASS).map(|_| String::new()));
        cells.extend(pick(Some(&t.values)));
        cells.push(String::new());
        cells
    });
    let cells: Vec<Vec<String>> = tie
        .into_iter()
        .chain(rows(s, l).iter().map(|r| {
            let mut t = r.solution.table_cells();
            let qc = t.pop().unwrap_or_default();
            t.truncate(FROM_COMPASS);
            t.extend(pick(r.values.as_ref()));
            t.push(qc);
            t
        }))
        .collect();
    write!(w, "{}", render_table(&headers, &cells))?;
    writeln!(
        w,
        "Vertical section on {:.2} deg ({}); {}",
        crate::units::wrap_360(l.vs_azimuth_rad.to_degrees()),
        s.survey.vs_azimuth_source,
        match l.datum {
            Some(d) => format!(
                "TVDSS below mean sea level, depth reference {} at {:.2} {u} above it",
                d.reference.as_deref().unwrap_or("(not named)"),
                l.edge.length(d.elevation_m)
            ),
            None => "no datum elevation given: no TVDSS".to_string(),
        }
    )?;
    let q = qc_summary(c);
    writeln!(
        w,
        "QC: {} of {} stations pass every check; {} solved, {} vertical (heading only)",
        q.passed, q.stations, q.solved, q.vertical
    )?;
    if !q.failed.is_empty() {
        let list: Vec<String> = q.failed.iter().map(|(k, v)| format!("{k}: {v}")).collect();
        writeln!(w, "QC failures: {}", list.join(", "))?;
    }
    if let Some(m) = q.max_sigma_azimuth_deg {
        writeln!(w, "Largest predicted azimuth sigma: {m:.3} deg (1 sigma)")?;
    }
    let by = |d: BranchDecision| c.solutions.iter().filter(|s| s.azimuth_decided_by == Some(d)).count();
    let (cont, hint, undecided) = (
        by(BranchDecision::Continuity),
        by(BranchDecision::Hint),
        by(BranchDecision::Undecided),
    );
    if cont + hint + undecided > 0 {
        writeln!(
            w,
            "Azimuth branch not decided by the gyro (QC ambiguous): {cont} decided by continuity, {hint} by the hint, {undecided} undecided (both branches listed)"
        )?;
    }
    if !s.survey.repeats.is_empty() {
        let failed: Vec<&RepeatRow> = s.survey.repeats.iter().filter(|p| !p.verdict.passed()).collect();
        writeln!(
            w,
            "Repeatability: {} pairs of repeated stations, {} failed",
            s.survey.repeats.len(),
            failed.len()
        )?;
        for p in failed {
            writeln!(
                w,
                "  stations {} and {} (md {:.2} / {:.2} m): d_inc {:+.4} deg (tol {}), d_azi {} deg (tol {})",
                p.station_1,
                p.station_2,
                p.md_1_m,
                p.md_2_m,
                p.d_inclination_deg,
                fmt_opt(p.inclination_tol_deg, 4),
                fmt_opt(p.d_azimuth_deg, 3),
                fmt_opt(p.azimuth_tol_deg, 3)
            )?;
        }
    }
    if let Some(p) = s.survey.points.iter().rev().flatten().next() {
        let (d, a) = trajectory::closure(p);
        writeln!(
            w,
            "Closure at MD {:.2} {u}: {:.2} {u} toward {:.2} deg; TVD {:.2} {u}",
            l.edge.length(p.md_m),
            l.edge.length(d),
            l.edge.azimuth_deg(a),
            l.edge.length(p.tvd_m)
        )?;
    }
    for sol in c.solutions.iter().filter(|s| s.note.is_some()) {
        writeln!(w, "station {}: {}", sol.station, sol.note.as_deref().unwrap_or(""))?;
    }
    let solutions: Vec<SolutionRow> = c.solutions.iter().map(|s| SolutionRow::new(s, &l.edge)).collect();
    super::compass::write_outlier_notes(w, &solutions)?;
    Ok(())
}
