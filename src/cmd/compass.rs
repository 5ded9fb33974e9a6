//! `gyrosurvey compass INPUT`: point compassing from a raw log or a position summary.
//!
//! The work is [`crate::survey::compass`]: a raw log is ingested first (calibration,
//! station finding); a position summary (`*.positions.csv`, docs/FORMATS.md section 2) is used
//! as it is, calibrated by the one rule. Output per docs/CLI.md: one row (CSV), table line or
//! JSON object per station, units in the names.

use super::listing::Edge;
use super::Common;
use crate::cmd::Format;
use crate::core::compass::{Method, StationSolution};
use crate::io::number::{self, Fixed};
use crate::io::output::{emit, fmt_opt, render_table};
use crate::io::stations_file::LengthUnit;
pub use crate::survey::compass::{site_of, Compassed, Loaded};
use crate::survey::{CompassSettings, Input};
use crate::units::{rps_to_dph, wrap_360, STANDARD_GRAVITY_MPS2};
use anyhow::Result;
use schemars::JsonSchema;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A raw probe log (*.csv, *.jsonl) or a position summary (*.positions.csv).
    pub input: PathBuf,
    #[command(flatten)]
    pub solve: SolveArgs,
    #[command(flatten)]
    pub length: super::LengthArgs,
    #[command(flatten)]
    pub north: super::north::NorthArgs,
    #[command(flatten)]
    pub common: Common,
}

/// The options of compassing, shared by `compass` and `survey`.
#[derive(Debug, Clone, clap::Args)]
pub struct SolveArgs {
    /// paper: the paper's formulas (reproduces its table); closed: corrected closed form;
    /// lsq: least squares over all positions.
    #[arg(long, value_name = "paper|closed|lsq", default_value = "lsq", value_parser = parse_method)]
    pub method: Method,
    /// Sensor specification (*.sensor.json) for the predicted sigmas and QC tolerances.
    #[arg(long, value_name = "FILE")]
    pub sensor: Option<PathBuf>,
    /// Averaging time per position, s: what a station must hold (shorter positions are
    /// reported) and the tau of positions whose duration a summary does not give.
    /// Default: the log's `tau_s`, else 40.
    #[arg(long, value_name = "S", value_parser = super::values::above(0.0, 3600.0, "s"))]
    pub tau: Option<f64>,
    /// Below this inclination a station is vertical: no azimuth, the frame heading instead.
    #[arg(long, value_name = "DEG", default_value_t = 0.3, value_parser = super::values::within(0.0, 90.0, "deg"))]
    pub vertical_deg: f64,
    /// QC fails beyond this many predicted sigmas (a finite number > 0).
    #[arg(long, value_name = "N", default_value_t = 3.0, value_parser = super::values::positive)]
    pub qc_sigmas: f64,
    /// Skip (and count) rows that do not parse instead of stopping.
    #[arg(long)]
    pub skip_bad_rows: bool,
}

/// `--method` (the core's [`Method`] knows nothing of clap).
fn parse_method(s: &str) -> Result<Method, String> {
    Method::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        format!("`{s}` is not a method (one of: {})", names.join(", "))
    })
}

pub fn run(args: Args) -> Result<()> {
    let mut guard = args.common.guard();
    guard
        .input(&args.input, "the input of this command")
        .maybe_input(args.solve.sensor.as_ref(), super::SENSOR_FILE)
        .check()?;
    let survey = compass_file(&args.input, &args.solve, &args.common)?;
    super::guard_metadata_calibration(&mut guard, &survey.facts.calibration, &survey.file);
    guard.check()?;
    let north = args.north.resolve(
        &survey.metadata,
        &survey.file,
        Some(super::listing::latitude_deg(survey.site.latitude_rad)),
    )?;
    let edge = Edge {
        unit: args.length.or_input(LengthUnit::Metre),
        north: &north,
    };
    emit(args.common.output.as_deref(), |w| {
        write_solutions(w, args.common.format, &survey, &edge)
    })
}

impl SolveArgs {
    /// The library's compass settings.
    pub fn settings(&self) -> CompassSettings {
        CompassSettings {
            method: self.method,
            sensor: self.sensor.clone(),
            tau_s: self.tau,
            vertical_rad: self.vertical_deg.to_radians(),
            qc_sigmas: self.qc_sigmas,
            skip_bad_rows: self.skip_bad_rows,
        }
    }
}

/// [`crate::survey::compass::compass`] of the file at `path` (`-`: standard input) with a
/// progress bar.
pub fn compass_file(path: &Path, solve: &SolveArgs, common: &Common) -> Result<Compassed> {
    let input = Input::open(path)?;
    Ok(crate::survey::compass::compass(
        input,
        &solve.settings(),
        &common.sources(),
        &mut super::progress(common.quiet),
    )?)
}

/// [`crate::survey::compass::load_stations`] of the file at `path`.
pub fn load_stations(path: &Path, solve: &SolveArgs, common: &Common) -> Result<Loaded> {
    let input = Input::open(path)?;
    Ok(crate::survey::compass::load_stations(
        input,
        &solve.settings(),
        &common.sources(),
        &mut super::progress(common.quiet),
    )?)
}

/// A continuous run's drift closure at a point station, in edge units: the integrated
/// azimuth's mismatch with the station's and the constant drift that explains it, which
/// `--closure` takes out of the depth stations integrated since the previous anchor.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ClosureRow {
    pub md_m: f64,
    pub mismatch_deg: f64,
    pub drift_dph: f64,
    pub corrected: &'static str,
}

impl From<&crate::core::continuous::Closure> for ClosureRow {
    fn from(c: &crate::core::continuous::Closure) -> Self {
        ClosureRow {
            md_m: c.md_m,
            mismatch_deg: c.mismatch_rad.to_degrees(),
            drift_dph: rps_to_dph(c.drift_rps),
            corrected: "the azimuths of the depth stations integrated since the previous anchor",
        }
    }
}

/// One station in edge units, the shape of docs/CLI.md's `compass --format json`.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct SolutionRow {
    pub station: usize,
    /// The station's depth in the listing's unit: one of `md_m`, `md_ft`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub md_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub md_ft: Option<f64>,
    pub inclination_deg: Option<f64>,
    /// In the listing's north reference, [0, 360).
    pub azimuth_deg: Option<f64>,
    pub toolface_deg: Option<f64>,
    /// A vertical station's frame heading (eq. 13), in the listing's north reference.
    pub heading_deg: Option<f64>,
    pub wx1_dph: Option<f64>,
    pub wx2_dph: Option<f64>,
    pub bias_dph: Option<f64>,
    pub drift_dph_per_h: Option<f64>,
    pub earth_rate_dph: Option<f64>,
    pub earth_rate_expected_dph: f64,
    pub gravity_g: Option<f64>,
    pub gravity_expected_g: f64,
    pub sigma_azimuth_deg: Option<f64>,
    pub sigma_inclination_deg: Option<f64>,
    pub sigma_heading_deg: Option<f64>,
    /// The other branch's azimuth where the data cannot tell it from the answer (QC
    /// `ambiguous`).
    pub azimuth_alt_deg: Option<f64>,
    /// What decided the azimuth's branch: `gyro`, `continuity`, `hint`, `undecided`.
    pub azimuth_decided_by: Option<&'static str>,
    /// The branch test's statistic, sigmas (decided above the QC's k).
    pub branch_z: Option<f64>,
    /// The misfit test of a least-squares answer: chi-square, degrees of freedom, and the
    /// probability of a misfit at least this large under the specification.
    pub misfit_chi2: Option<f64>,
    pub misfit_dof: Option<usize>,
    pub misfit_p: Option<f64>,
    pub formula: Option<&'static str>,
    pub qc: Vec<&'static str>,
    /// Samples left out of the position means as outliers (null where the input does
    /// not say).
    pub rejected_samples: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

impl SolutionRow {
    /// Station `s` in the listing's convention `edge` (its length unit and north).
    pub fn new(s: &StationSolution, edge: &Edge) -> Self {
        let deg = |x: Option<f64>| x.map(f64::to_degrees);
        let wrap = |x: Option<f64>| x.map(|r| wrap_360(r.to_degrees()));
        let azimuth = |x: Option<f64>| x.map(|r| edge.azimuth_deg(r));
        let md = edge.length(s.md_m);
        let feet = edge.unit == LengthUnit::Foot;
        SolutionRow {
            station: s.station,
            md_m: (!feet).then_some(md),
            md_ft: feet.then_some(md),
            inclination_deg: deg(s.inclination_rad),
            azimuth_deg: azimuth(s.azimuth_rad),
            toolface_deg: wrap(s.toolface_rad),
            heading_deg: azimuth(s.heading_rad),
            wx1_dph: s.wx1_rps.map(rps_to_dph),
            wx2_dph: s.wx2_rps.map(rps_to_dph),
            bias_dph: s.bias_rps.map(rps_to_dph),
            drift_dph_per_h: s.drift_rps_per_s.map(|d| rps_to_dph(d) * 3600.0),
            earth_rate_dph: s.earth_rate_rps.map(rps_to_dph),
            earth_rate_expected_dph: rps_to_dph(s.earth_rate_expected_rps),
            gravity_g: s.gravity_mps2.map(|g| g / STANDARD_GRAVITY_MPS2),
            gravity_expected_g: s.gravity_expected_mps2 / STANDARD_GRAVITY_MPS2,
            sigma_azimuth_deg: deg(s.sigma_azimuth_rad),
            sigma_inclination_deg: deg(s.sigma_inclination_rad),
            sigma_heading_deg: deg(s.sigma_heading_rad),
            azimuth_alt_deg: azimuth(s.azimuth_alt_rad),
            azimuth_decided_by: s.azimuth_decided_by.map(|d| d.name()),
            branch_z: s.branch_z,
            misfit_chi2: s.misfit.map(|m| m.chi2),
            misfit_dof: s.misfit.map(|m| m.dof),
            misfit_p: s.misfit.map(|m| m.p_value),
            formula: s.formula.map(|f| f.name()),
            qc: s.qc.iter().map(|f| f.name()).collect(),
            rejected_samples: s.rejected_samples,
            note: s.note.clone(),
        }
    }
}

/// The CSV columns of a [`SolutionRow`], in order, for metres (`md_ft` for feet:
/// [`solution_columns`]).
pub const SOLUTION_COLUMNS: [&str; 26] = [
    "station",
    "md_m",
    "inclination_deg",
    "azimuth_deg",
    "toolface_deg",
    "heading_deg",
    "wx1_dph",
    "wx2_dph",
    "bias_dph",
    "drift_dph_per_h",
    "earth_rate_dph",
    "earth_rate_expected_dph",
    "gravity_g",
    "gravity_expected_g",
    "sigma_azimuth_deg",
    "sigma_inclination_deg",
    "sigma_heading_deg",
    "azimuth_alt_deg",
    "azimuth_decided_by",
    "branch_z",
    "misfit_chi2",
    "misfit_dof",
    "misfit_p",
    "formula",
    "qc",
    "rejected_samples",
];

/// The CSV columns of a [`SolutionRow`] in `unit`.
pub fn solution_columns(unit: LengthUnit) -> Vec<&'static str> {
    let mut c = SOLUTION_COLUMNS.to_vec();
    if unit == LengthUnit::Foot {
        c[1] = "md_ft";
    }
    c
}

impl SolutionRow {
    /// The depth in the listing's unit.
    pub fn md(&self) -> f64 {
        self.md_m.or(self.md_ft).unwrap_or(f64::NAN)
    }

    /// The CSV cells in [`solution_columns`] order: full precision, empty where absent,
    /// QC names joined by `;`.
    pub fn csv_cells(&self) -> Vec<String> {
        let o = |x: Option<f64>| x.map(number::plain).unwrap_or_default();
        vec![
            self.station.to_string(),
            number::plain(self.md()),
            o(self.inclination_deg),
            o(self.azimuth_deg),
            o(self.toolface_deg),
            o(self.heading_deg),
            o(self.wx1_dph),
            o(self.wx2_dph),
            o(self.bias_dph),
            o(self.drift_dph_per_h),
            o(self.earth_rate_dph),
            number::plain(self.earth_rate_expected_dph),
            o(self.gravity_g),
            number::plain(self.gravity_expected_g),
            o(self.sigma_azimuth_deg),
            o(self.sigma_inclination_deg),
            o(self.sigma_heading_deg),
            o(self.azimuth_alt_deg),
            self.azimuth_decided_by.unwrap_or("").to_string(),
            o(self.branch_z),
            o(self.misfit_chi2),
            self.misfit_dof.map(|d| d.to_string()).unwrap_or_default(),
            o(self.misfit_p),
            self.formula.unwrap_or("").to_string(),
            self.qc.join(";"),
            self.rejected_samples.map(|n| n.to_string()).unwrap_or_default(),
        ]
    }

    /// The table cells: rounded for people; a vertical station shows its heading as `H123.45`.
    pub fn table_cells(&self) -> Vec<String> {
        let azi = match (self.azimuth_deg, self.heading_deg) {
            // An ambiguous station shows both branches: the answer, then the other.
            (Some(a), _) => match self.azimuth_alt_deg {
                Some(alt) => format!("{}/{}", Fixed(a, 2), Fixed(alt, 2)),
                None => number::fixed(a, 2),
            },
            (None, Some(h)) => format!("H{}", Fixed(h, 2)),
            _ => "-".into(),
        };
        let sig = self.sigma_azimuth_deg.or(self.sigma_heading_deg);
        vec![
            self.station.to_string(),
            number::fixed(self.md(), 2),
            fmt_opt(self.inclination_deg, 3),
            azi,
            fmt_opt(self.toolface_deg, 1),
            fmt_opt(sig, 3),
            fmt_opt(self.sigma_inclination_deg, 4),
            fmt_opt(self.earth_rate_dph, 3),
            fmt_opt(self.gravity_g, 5),
            fmt_opt(self.bias_dph, 3),
            if self.qc.is_empty() {
                "ok".into()
            } else {
                self.qc.join(",")
            },
        ]
    }
}

/// The table's columns for metres (`md_ft` for feet: [`table_columns`]).
pub const TABLE_COLUMNS: [&str; 11] = [
    "stn",
    "md_m",
    "inc_deg",
    "azi_deg",
    "tf_deg",
    "s_azi_deg",
    "s_inc_deg",
    "er_dph",
    "g_g",
    "bias_dph",
    "qc",
];

/// The table's columns in `unit`.
pub fn table_columns(unit: LengthUnit) -> Vec<&'static str> {
    let mut c = TABLE_COLUMNS.to_vec();
    if unit == LengthUnit::Foot {
        c[1] = "md_ft";
    }
    c
}

/// The table's note on the samples the station finder left out as outliers, one line per
/// station that left any out.
pub fn write_outlier_notes(w: &mut dyn Write, rows: &[SolutionRow]) -> Result<()> {
    for r in rows {
        if let Some(n @ 1..) = r.rejected_samples {
            let flagged = if r.qc.contains(&"outliers") {
                "; more than 1 % of a position's: QC `outliers`"
            } else {
                ""
            };
            writeln!(
                w,
                "station {}: {n} sample{} left out of the position means as outliers (beyond {} robust sigmas of the position's median){flagged}",
                r.station,
                if n == 1 { "" } else { "s" },
                crate::core::stations::OUTLIER_SIGMAS
            )?;
        }
    }
    Ok(())
}

/// `compass --format json` (docs/schema/compass.schema.json).
#[derive(Debug, Serialize, JsonSchema)]
pub struct CompassDoc {
    /// The input as named on the command line.
    pub file: String,
    pub latitude_deg: f64,
    /// The compassing method: `paper`, `closed`, `lsq`.
    pub method: &'static str,
    /// The listing's length unit: `m` or `ft` (the depth's key says it too).
    pub length_unit: &'static str,
    /// The north the azimuths and headings refer to: `true` or `grid`.
    pub north_reference: &'static str,
    /// Grid convergence, deg (positive where grid north lies east of true north), where known.
    pub grid_convergence_deg: Option<f64>,
    /// Where the convergence came from, where known.
    pub grid_convergence_source: Option<String>,
    pub stations: Vec<SolutionRow>,
    /// Continuous runs: the drift closures at the point stations (absent otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub drift_closures: Vec<ClosureRow>,
}

/// Writes the stations of one compassing in `format`, in the listing's convention `edge`.
pub fn write_solutions(w: &mut dyn Write, format: Format, c: &Compassed, edge: &Edge) -> Result<()> {
    let rows: Vec<SolutionRow> = c.solutions.iter().map(|s| SolutionRow::new(s, edge)).collect();
    let latitude_deg = super::listing::latitude_deg(c.site.latitude_rad);
    match format {
        Format::Json => {
            let doc = CompassDoc {
                file: c.file.clone(),
                latitude_deg,
                method: c.method.name(),
                length_unit: edge.unit.suffix(),
                north_reference: edge.north.reference.name(),
                grid_convergence_deg: edge.north.convergence_rad.map(f64::to_degrees),
                grid_convergence_source: edge.north.source.clone(),
                stations: rows,
                drift_closures: c.drift_closures.iter().map(ClosureRow::from).collect(),
            };
            crate::io::json::write(w, &doc)?;
        }
        Format::Csv => {
            super::listing::csv_metadata(&c.metadata, Some(latitude_deg), edge, None, None).write_to(w)?;
            let mut out = csv::Writer::from_writer(w);
            out.write_record(solution_columns(edge.unit))?;
            for r in &rows {
                out.write_record(r.csv_cells())?;
            }
            out.flush()?;
        }
        Format::Table => {
            writeln!(
                w,
                "{}: {} stations, method {}, latitude {:.4} deg (earth rate {:.3} deg/h horizontal, g {:.5} g); azimuths to {}",
                c.file,
                rows.len(),
                c.method.name(),
                latitude_deg,
                rps_to_dph(c.site.horizontal_earth_rate_rps()),
                c.site.gravity_mps2 / STANDARD_GRAVITY_MPS2,
                edge.north_text()
            )?;
            let cells: Vec<Vec<String>> = rows.iter().map(SolutionRow::table_cells).collect();
            write!(w, "{}", render_table(&table_columns(edge.unit), &cells))?;
            writeln!(
                w,
                "(azi_deg H...: vertical station, frame heading of eq. 13; sigmas 1-sigma predicted)"
            )?;
            for r in rows.iter().filter(|r| r.note.is_some()) {
                writeln!(w, "station {}: {}", r.station, r.note.as_deref().unwrap_or(""))?;
            }
            write_outlier_notes(w, &rows)?;
        }
    }
    Ok(())
}
