//! `gyrosurvey survey LOG...`: the main job. Each log is ingested, compassed and turned
//! into a trajectory with its QC (a continuous-mode log, `mode = continuous`, is
//! integrated by `continuous` instead of compassed); several logs are processed in parallel. Prints the
//! station and trajectory table and a QC summary (or CSV / JSON). After compassing, the
//! repeatability check pairs stations repeated at one depth (`cmd::compare`). `--report`
//! also writes the survey report, one self-contained HTML page ([`crate::report`]).

use super::compass::{SolutionRow, SolveArgs, SOLUTION_COLUMNS, TABLE_COLUMNS};
use super::Common;
use crate::cmd::Format;
use crate::core::compass::BranchDecision;
use crate::core::qc::RepeatOptions;
use crate::core::trajectory::{self, TrajectoryPoint};
use crate::io::output::{emit, fmt_opt, render_table, AtomicFile};
use crate::report::LogReport;
use crate::survey::{qc_summary, Input, QcSummary, RepeatRow, Settings};
use anyhow::{bail, Context, Result};
use rayon::prelude::*;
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
    /// metres and deg; default: the hole is vertical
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
    pub common: Common,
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
            tie_in: self
                .tie_in
                .map(|t| t.in_unit(crate::io::stations_file::LengthUnit::Metre)),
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
            let doc = crate::report::Report {
                generated_utc: crate::report::facts::now_utc(),
                command_line: command_line(),
                logs: surveys.iter_mut().filter_map(|s| s.report.take()).collect(),
            };
            let html = crate::report::render(&doc)?;
            let mut f = AtomicFile::create(path)?;
            f.write_all(html.as_bytes())
                .with_context(|| format!("cannot write {}", path.display()))?;
            Some(f)
        }
        None => None,
    };
    emit(args.common.output.as_deref(), |w| {
        write_surveys(w, args.common.format, &surveys, &args.settings())
    })?;
    match report {
        Some(f) => Ok(f.commit()?),
        None => Ok(()),
    }
}

/// The command line as typed (arguments with spaces quoted), for the report to state.
fn command_line() -> String {
    std::env::args()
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
        Some(_) => Some(crate::report::gather::log_report(&survey, &settings)?),
        None => None,
    };
    Ok(Survey { survey, report })
}

/// A station row with its coordinates (the `survey` JSON shape).
#[derive(Serialize)]
struct Row {
    #[serde(flatten)]
    solution: SolutionRow,
    north_m: Option<f64>,
    east_m: Option<f64>,
    tvd_m: Option<f64>,
    dls_deg_30m: Option<f64>,
    build_deg_30m: Option<f64>,
    turn_deg_30m: Option<f64>,
    vsec_m: Option<f64>,
    closure_m: Option<f64>,
    closure_direction_deg: Option<f64>,
    /// `measured`, or `borrowed` for a vertical station (no azimuth of its own: the path
    /// takes the nearest solved one); null where the station has no point.
    azimuth_source: Option<&'static str>,
}

impl Row {
    /// The trajectory's numbers, in [`TRAJ_COLUMNS`] order.
    fn trajectory(&self) -> [Option<f64>; 9] {
        [
            self.north_m,
            self.east_m,
            self.tvd_m,
            self.dls_deg_30m,
            self.build_deg_30m,
            self.turn_deg_30m,
            self.vsec_m,
            self.closure_m,
            self.closure_direction_deg,
        ]
    }
}

/// A point's listing numbers in [`TRAJ_COLUMNS`] order: north, east, TVD (m), DLS, build and
/// turn rates (deg/30 m), vertical section, closure (m), closure direction (deg).
fn coordinates(p: &TrajectoryPoint) -> [f64; 9] {
    let per_30m = |x: f64| x.to_degrees() * 30.0;
    let (closure_m, closure_rad) = trajectory::closure(p);
    [
        p.north_m,
        p.east_m,
        p.tvd_m,
        per_30m(p.dls_rad_per_m),
        per_30m(p.build_rad_per_m),
        per_30m(p.turn_rad_per_m),
        p.vsec_m,
        closure_m,
        closure_rad.to_degrees(),
    ]
}

fn rows(s: &Survey) -> Vec<Row> {
    s.survey
        .compassed
        .solutions
        .iter()
        .zip(&s.survey.points)
        .map(|(sol, p)| {
            let c = p.as_ref().map(coordinates);
            let at = |k: usize| c.map(|c| c[k]);
            Row {
                solution: SolutionRow::from(sol),
                north_m: at(0),
                east_m: at(1),
                tvd_m: at(2),
                dls_deg_30m: at(3),
                build_deg_30m: at(4),
                turn_deg_30m: at(5),
                vsec_m: at(6),
                closure_m: at(7),
                closure_direction_deg: at(8),
                azimuth_source: p.map(|_| {
                    if sol.azimuth_rad.is_some() {
                        "measured"
                    } else {
                        "borrowed"
                    }
                }),
            }
        })
        .collect()
}

const TRAJ_COLUMNS: [&str; 9] = [
    "north_m",
    "east_m",
    "tvd_m",
    "dls_deg_30m",
    "build_deg_30m",
    "turn_deg_30m",
    "vsec_m",
    "closure_m",
    "closure_direction_deg",
];

/// The tie-in as the first row of a survey's listing (`--tie-in`), marked `"tie_in": true`.
#[derive(Serialize)]
struct TieRow {
    tie_in: bool,
    md_m: f64,
    inclination_deg: f64,
    azimuth_deg: f64,
    north_m: f64,
    east_m: f64,
    tvd_m: f64,
    dls_deg_30m: f64,
    build_deg_30m: f64,
    turn_deg_30m: f64,
    vsec_m: f64,
    closure_m: f64,
    closure_direction_deg: f64,
    azimuth_source: &'static str,
}

impl TieRow {
    /// The trajectory's numbers, in [`TRAJ_COLUMNS`] order.
    fn trajectory(&self) -> [f64; 9] {
        [
            self.north_m,
            self.east_m,
            self.tvd_m,
            self.dls_deg_30m,
            self.build_deg_30m,
            self.turn_deg_30m,
            self.vsec_m,
            self.closure_m,
            self.closure_direction_deg,
        ]
    }
}

/// A row of a survey's JSON listing: the tie-in or a station.
#[derive(Serialize)]
#[serde(untagged)]
enum ListRow {
    TieIn(TieRow),
    Station(Box<Row>),
}

/// The tie-in row of survey `s` (None without a tie-in or without a solved station, whose
/// direction a four-number tie-in takes).
fn tie_row(s: &Survey, settings: &Settings) -> Option<TieRow> {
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
    let [north_m, east_m, tvd_m, dls_deg_30m, build_deg_30m, turn_deg_30m, vsec_m, closure_m, closure_direction_deg] =
        coordinates(&p);
    Some(TieRow {
        tie_in: true,
        md_m: p.md_m,
        inclination_deg: p.inclination_rad.to_degrees(),
        azimuth_deg: p.azimuth_rad.to_degrees(),
        north_m,
        east_m,
        tvd_m,
        dls_deg_30m,
        build_deg_30m,
        turn_deg_30m,
        vsec_m,
        closure_m,
        closure_direction_deg,
        azimuth_source: "tie-in",
    })
}

fn write_surveys(w: &mut dyn Write, format: Format, surveys: &[Survey], settings: &Settings) -> Result<()> {
    match format {
        Format::Json => {
            #[derive(Serialize)]
            struct Closure {
                distance_m: f64,
                direction_deg: f64,
            }
            #[derive(Serialize)]
            struct Doc<'a> {
                file: &'a str,
                latitude_deg: f64,
                method: &'static str,
                records: Option<u64>,
                rejected_rows: u64,
                vs_azimuth_deg: f64,
                vs_azimuth_source: &'static str,
                stations: Vec<ListRow>,
                closure: Option<Closure>,
                qc_summary: QcSummary,
                repeatability: &'a [RepeatRow],
                #[serde(skip_serializing_if = "Vec::is_empty")]
                drift_closures: Vec<super::compass::ClosureRow>,
            }
            let docs: Vec<Doc> = surveys
                .iter()
                .map(|s| Doc {
                    file: &s.survey.compassed.file,
                    latitude_deg: s.survey.compassed.site.latitude_rad.to_degrees(),
                    method: s.survey.compassed.method.name(),
                    records: s.survey.compassed.records,
                    rejected_rows: s.survey.compassed.rejected_rows,
                    vs_azimuth_deg: crate::units::wrap_360(s.survey.vs_azimuth_rad.to_degrees()),
                    vs_azimuth_source: s.survey.vs_azimuth_source,
                    stations: tie_row(s, settings)
                        .map(ListRow::TieIn)
                        .into_iter()
                        .chain(rows(s).into_iter().map(|r| ListRow::Station(Box::new(r))))
                        .collect(),
                    closure: s.survey.points.iter().rev().flatten().next().map(|p| {
                        let (d, a) = trajectory::closure(p);
                        Closure {
                            distance_m: d,
                            direction_deg: a.to_degrees(),
                        }
                    }),
                    qc_summary: qc_summary(&s.survey.compassed),
                    repeatability: &s.survey.repeats,
                    drift_closures: s
                        .survey
                        .compassed
                        .drift_closures
                        .iter()
                        .map(super::compass::ClosureRow::from)
                        .collect(),
                })
                .collect();
            serde_json::to_writer_pretty(&mut *w, &serde_json::json!({ "surveys": docs }))?;
            writeln!(w)?;
        }
        Format::Csv => {
            let mut out = csv::Writer::from_writer(w);
            let tied = settings.tie_in.is_some();
            let header: Vec<&str> = std::iter::once("file")
                .chain(SOLUTION_COLUMNS)
                .chain(TRAJ_COLUMNS)
                .chain(["azimuth_source"])
                .chain(tied.then_some("tie_in"))
                .collect();
            out.write_record(&header)?;
            let o = |x: Option<f64>| x.map(crate::io::number::plain).unwrap_or_default();
            for s in surveys {
                if let Some(t) = tie_row(s, settings) {
                    // The station's other columns are empty on the tie-in row.
                    let mut cells = vec![s.survey.compassed.file.clone()];
                    cells.extend(SOLUTION_COLUMNS.iter().map(|c| match *c {
                        "md_m" => o(Some(t.md_m)),
                        "inclination_deg" => o(Some(t.inclination_deg)),
                        "azimuth_deg" => o(Some(t.azimuth_deg)),
                        _ => String::new(),
                    }));
                    cells.extend(t.trajectory().map(|x| o(Some(x))));
                    cells.push(t.azimuth_source.into());
                    cells.push("true".into());
                    out.write_record(&cells)?;
                }
                for r in rows(s) {
                    let mut cells = vec![s.survey.compassed.file.clone()];
                    cells.extend(r.solution.csv_cells());
                    cells.extend(r.trajectory().map(o));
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
                write_table(w, s, settings)?;
            }
        }
    }
    Ok(())
}

fn write_table(w: &mut dyn Write, s: &Survey, settings: &Settings) -> Result<()> {
    let c = &s.survey.compassed;
    writeln!(
        w,
        "Survey {}: {} stations, method {}, latitude {:.4} deg{}",
        c.file,
        c.solutions.len(),
        c.method.name(),
        c.site.latitude_rad.to_degrees(),
        c.records
            .map(|r| format!(", {r} records, {} rejected", c.rejected_rows))
            .unwrap_or_default()
    )?;
    // The compass table's first six columns (station to azimuth sigma), the
    // coordinates, then its QC column.
    const FROM_COMPASS: usize = 6;
    let headers: Vec<&str> = TABLE_COLUMNS[..FROM_COMPASS]
        .iter()
        .copied()
        .chain(["north_m", "east_m", "tvd_m", "dls_deg_30m", "vsec_m"])
        .chain(TABLE_COLUMNS.last().copied())
        .collect();
    let tie: Option<Vec<String>> = tie_row(s, settings).map(|t| {
        let mut cells = vec!["tie-in".to_string()];
        cells.extend([t.md_m, t.inclination_deg, t.azimuth_deg].map(|x| fmt_opt(Some(x), 2)));
        cells.extend((4..FROM_COMPASS).map(|_| String::new()));
        cells.extend([t.north_m, t.east_m, t.tvd_m, t.dls_deg_30m, t.vsec_m].map(|x| fmt_opt(Some(x), 2)));
        cells.push(String::new());
        cells
    });
    let cells: Vec<Vec<String>> = tie
        .into_iter()
        .chain(rows(s).iter().map(|r| {
            let mut t = r.solution.table_cells();
            let qc = t.pop().unwrap_or_default();
            t.truncate(FROM_COMPASS);
            t.extend([r.north_m, r.east_m, r.tvd_m, r.dls_deg_30m, r.vsec_m].map(|x| fmt_opt(x, 2)));
            t.push(qc);
            t
        }))
        .collect();
    write!(w, "{}", render_table(&headers, &cells))?;
    writeln!(
        w,
        "Vertical section on {:.2} deg ({})",
        crate::units::wrap_360(s.survey.vs_azimuth_rad.to_degrees()),
        s.survey.vs_azimuth_source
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
            "Closure at MD {:.2} m: {:.2} m toward {:.2} deg; TVD {:.2} m",
            p.md_m,
            d,
            a.to_degrees(),
            p.tvd_m
        )?;
    }
    for sol in c.solutions.iter().filter(|s| s.note.is_some()) {
        writeln!(w, "station {}: {}", sol.station, sol.note.as_deref().unwrap_or(""))?;
    }
    let solutions: Vec<SolutionRow> = c.solutions.iter().map(SolutionRow::from).collect();
    super::compass::write_outlier_notes(w, &solutions)?;
    Ok(())
}
