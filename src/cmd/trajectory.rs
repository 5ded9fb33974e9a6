//! `gyrosurvey trajectory STATIONS`: north, east, TVD, dogleg severity and vertical section
//! from measured depth, inclination and azimuth (docs/METHOD.md section 8), and the closure of the
//! last station. [`write_trajectory`] prints the same table, CSV and JSON for `survey`.

pub use super::listing::Datum;
use super::{parse_tie_in, TieInArg};
use crate::cmd::Format;
use crate::core::north::NorthReference;
use crate::core::trajectory::{self, closure, Method, SurveyStation, TrajectoryPoint};
use crate::io::export::{ExportStation, TieInPoint, TrajectoryExport, WellInfo};
use crate::io::output::{emit, render_table};
use crate::io::stations_file::{read_stations, LengthUnit};
use anyhow::{bail, Context, Result};
use std::io::Write;
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Input: a stations file (docs/FORMATS.md section 3) with md_m or md_ft, inclination_deg and
azimuth_deg; other columns are carried through to the CSV output. Outputs answer in the
input's length unit: dogleg severity in deg/30 m for metres, deg/100 ft for feet.

Tie-in: --tie-in MD,N,E,TVD (the input's length unit, TVD positive down) is a known point of
the well path at or above the first station; the first station is joined to it by a straight
line along the first station's direction, so a tie-in at the first station's MD gives that
station exactly these coordinates. Without it the hole starts vertical at the origin: a
vertical tie-on at MD 0 (N = E = TVD = 0), joined to the first station by the method's course.

Half turns: where two stations point exactly opposite ways the arc's plane is undefined;
minimum curvature then bends it through the direction halfway in inclination and azimuth.

Error budget: --budget MODEL.json (an ISCWSA / SPE 90408 error model, or `probe` for this
probe's point-mode model from the built-in sensor specification) adds, per station, sigma TVD,
sigma lateral, sigma high side and the 1-sigma horizontal error ellipse (semi-major, semi-minor,
azimuth of the major axis in [0, 180) deg), propagated from the tie-in (or MD 0) by the method
of docs/COVARIANCE.md. The gyro terms need the latitude: --latitude, else the file's
`latitude_deg`.

Exports (docs/EXPORTS.md): --format las writes LAS 2.0 (~Version, ~Well, ~Curve, ~Parameter,
~Other, ~ASCII; depth in M or F as the input), --format witsml a WITSML 1.4.1.1 `trajectorys`
document. The well's identification comes from the stations file's metadata (`# well = ...`,
keys company, well, wellbore, field, location, province, country, service_company, date, uwi,
api), each overridden by its option below. --plot FILE.svg|png draws the plan view (north
against east) and the vertical section, with the error ellipses under --budget.";

#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// A stations file (*.stations.csv).
    #[arg(value_name = "STATIONS")]
    pub stations: PathBuf,
    /// The shape of the hole between two stations.
    #[arg(long, value_enum, default_value_t = MethodArg::MinimumCurvature)]
    pub method: MethodArg,
    /// Azimuth of the vertical-section plane, degrees clockwise from north; default: the
    /// closure direction at TD.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg"))]
    pub vs_azimuth: Option<f64>,
    #[command(flatten)]
    pub datum: super::listing::DatumArgs,
    #[command(flatten)]
    pub length: super::LengthArgs,
    /// A known point MD,N,E,TVD, or the full tie-on MD,INC,AZI,TVD,N,E (the input's length
    /// unit, angles in deg), at or above the first station.
    #[arg(long, value_name = "MD,N,E,TVD | MD,INC,AZI,TVD,N,E", allow_hyphen_values = true, value_parser = parse_tie_in)]
    pub tie_in: Option<TieInArg>,
    /// An error model (*.model.json, or `probe`): adds sigmas and the error ellipse.
    #[arg(long, value_name = "MODEL")]
    pub budget: Option<String>,
    /// Also draw the plan view and the vertical section to FILE (.svg or .png).
    #[arg(long, value_name = "FILE", value_parser = super::values::file_output)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub north: super::north::NorthArgs,
    #[command(flatten)]
    pub well: WellArgs,
    #[command(flatten)]
    pub common: super::Common<TrajectoryFormat>,
}

/// `--format` of `trajectory`: the common forms and the industry exports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TrajectoryFormat {
    /// Aligned columns for people.
    Table,
    /// Comma-separated, one header line, unit-suffixed column names.
    Csv,
    /// One JSON document, unit-suffixed keys.
    Json,
    /// LAS 2.0 (CWLS), one line a station.
    Las,
    /// A WITSML 1.4.1.1 trajectory object.
    Witsml,
}

/// The well's identification for `--format las|witsml`; each overrides the stations file's
/// metadata key of the same name (docs/EXPORTS.md).
#[derive(Debug, Clone, Default, clap::Args)]
#[command(next_help_heading = "Well identification (LAS, WITSML)")]
pub struct WellArgs {
    /// The well's name (LAS WELL, WITSML nameWell).
    #[arg(long, value_name = "NAME")]
    pub well: Option<String>,
    /// The wellbore's name (WITSML nameWellbore; default: the well's).
    #[arg(long, value_name = "NAME")]
    pub wellbore: Option<String>,
    /// The operating company (LAS COMP).
    #[arg(long, value_name = "NAME")]
    pub company: Option<String>,
    /// The field (LAS FLD).
    #[arg(long, value_name = "NAME")]
    pub field: Option<String>,
    /// The location (LAS LOC).
    #[arg(long, value_name = "TEXT")]
    pub location: Option<String>,
    /// The survey company (LAS SRVC, WITSML serviceCompany).
    #[arg(long, value_name = "NAME")]
    pub service_company: Option<String>,
    /// The survey date (LAS DATE), as written.
    #[arg(long, value_name = "DATE")]
    pub date: Option<String>,
    /// The unique well identifier (LAS UWI, WITSML uidWell).
    #[arg(long, value_name = "ID")]
    pub uwi: Option<String>,
    /// The API number (LAS API).
    #[arg(long, value_name = "NUMBER")]
    pub api: Option<String>,
}

impl WellArgs {
    fn info(&self) -> WellInfo {
        WellInfo {
            company: self.company.clone(),
            well: self.well.clone(),
            wellbore: self.wellbore.clone(),
            field: self.field.clone(),
            location: self.location.clone(),
            service_company: self.service_company.clone(),
            date: self.date.clone(),
            uwi: self.uwi.clone(),
            api: self.api.clone(),
            ..WellInfo::default()
        }
    }
}

/// `--method`, named as on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// A circular arc tangent to both stations' directions (the industry's method).
    MinimumCurvature,
    /// Two straight halves along the two stations' directions.
    BalancedTangential,
    /// Inclination and azimuth changing evenly along the course.
    RadiusOfCurvature,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::MinimumCurvature => Method::MinimumCurvature,
            MethodArg::BalancedTangential => Method::BalancedTangential,
            MethodArg::RadiusOfCurvature => Method::RadiusOfCurvature,
        }
    }
}

/// The name `--method` gives a method (also the JSON `method` value).
pub fn method_name(m: Method) -> &'static str {
    match m {
        Method::MinimumCurvature => "minimum-curvature",
        Method::BalancedTangential => "balanced-tangential",
        Method::RadiusOfCurvature => "radius-of-curvature",
    }
}

pub fn run(args: Args) -> Result<()> {
    let common = &args.common;
    let budget_model = match &args.budget {
        Some(m) => Some(crate::io::error_model::load_model(m, None, None)?),
        None => None,
    };
    let mut guard = common.guard();
    guard
        .maybe_output(args.plot.as_ref(), "the --plot output of this command")
        .input(&args.stations, "the stations file of this command");
    for f in budget_model.iter().flat_map(|(_, files)| files) {
        guard.input(f, "the --budget model of this command");
    }
    if let Some(plot) = &args.plot {
        crate::io::plot::check_extension(plot)?;
    }
    guard.check()?;
    let plain_format = match common.format {
        TrajectoryFormat::Table => Some(Format::Table),
        TrajectoryFormat::Csv => Some(Format::Csv),
        TrajectoryFormat::Json => Some(Format::Json),
        TrajectoryFormat::Las | TrajectoryFormat::Witsml => None,
    };
    if (common.latitude.is_some() && budget_model.is_none() && plain_format.is_some()) || common.calibration.is_some() {
        super::note(
            common.quiet,
            "--latitude (without --budget, --format las or witsml) and --calibration do not apply to `trajectory`; ignored",
        );
    }
    let name = args.stations.display().to_string();
    let file = crate::io::text::open(&args.stations).with_context(|| format!("cannot open {name}"))?;
    let table = read_stations(file, &name)?;
    let unit = args.length.or_input(table.unit);
    // The north reference: grid azimuths are the true ones less the convergence (the
    // stations file's azimuths are true north, as the gyro finds them).
    let latitude_for_grid = match common.latitude {
        Some(l) => Some(l),
        None => table.metadata.latitude_deg(&name)?,
    };
    let north = args.north.resolve(&table.metadata, &name, latitude_for_grid)?;
    if north.reference != NorthReference::True && budget_model.is_some() {
        return Err(super::values::usage(
            "--north grid with --budget: the error model's weightings take true azimuths; list the budget in true north",
        ));
    }
    let offset_rad = north.reference.offset_rad();
    let stations: Vec<SurveyStation> = table
        .rows
        .iter()
        .map(|r| SurveyStation {
            azimuth_rad: r.azimuth_rad - offset_rad,
            ..SurveyStation::from(r)
        })
        .collect();
    // The reader refuses a file without rows.
    let first_md = table.rows.first().map_or(0.0, |r| r.md_m) / unit.metres();
    let u = unit.suffix();
    match args.tie_in {
        Some(t) if t.md > first_md => bail!(
            "--tie-in: MD {} {u} is below the first station of {name} (MD {first_md} {u}); a tie-in is at or above it",
            t.md
        ),
        None if first_md > 0.0 => super::note(
            common.quiet,
            format!(
                "no --tie-in: the hole is taken as vertical from MD 0 at the origin to the first station (MD {first_md} {u})"
            ),
        ),
        _ => {}
    }
    // A full tie-on at the first station's depth: the station reads that point again; say
    // so where the two disagree by more than a survey's tolerance.
    if let (
        Some(TieInArg {
            md,
            direction_deg: Some((inc, azi)),
            ..
        }),
        Some(first),
    ) = (args.tie_in, stations.first())
    {
        let dogleg_deg = trajectory::dogleg_rad(
            &trajectory::tangent(inc.to_radians(), azi.to_radians()),
            &trajectory::tangent(first.inclination_rad, first.azimuth_rad),
        )
        .to_degrees();
        if md == first_md && dogleg_deg > 1.0 {
            super::note(
                common.quiet,
                format!(
                    "--tie-in: the first station (MD {first_md} {u}) points {} deg away from the tie-on at its depth; \
                     its own direction is used from there",
                    crate::error::Short(dogleg_deg)
                ),
            );
        }
    }
    let method = Method::from(args.method);
    let tie = args.tie_in.map(|t| t.in_unit(unit));
    let mut points = trajectory::compute(&stations, method, tie.as_ref(), 0.0).with_context(|| name.clone())?;
    // The tie-in is the listing's first row.
    let tie_in_rows = match (&tie, stations.first()) {
        (Some(t), Some(first)) => {
            points.insert(0, trajectory::tie_in_point(t, first, 0.0));
            1
        }
        _ => 0,
    };
    // The vertical section on the closure direction at TD unless asked otherwise.
    let (vs_azimuth_rad, vs_azimuth_source) = match args.vs_azimuth {
        Some(deg) => (deg.to_radians(), "given"),
        None => (points.last().map_or(0.0, |td| closure(td).1), "closure at TD"),
    };
    trajectory::set_vertical_section(&mut points, vs_azimuth_rad);
    let datum = args.datum.resolve(&table.metadata, &name)?;
    let borrowed: Vec<bool> = table.rows.iter().map(|r| r.azimuth_borrowed).collect();
    // A covariance that is not finite: printed undefined, and exit status 1 (below).
    let mut undefined: Option<String> = None;
    let budget: Option<Vec<[f64; 6]>> = match &budget_model {
        Some((model, _)) => {
            use crate::io::error_model::{site, well_latitude};
            let latitude_deg = well_latitude(&table, &name, common.latitude)?;
            let site = site(latitude_deg, model);
            let cov = crate::core::budget::ipm::covariance_tied(&stations, tie.as_ref(), model, &site, false)
                .with_context(|| name.clone())?;
            if let Some((k, why)) = cov.first_undefined() {
                let count = cov.undefined.iter().filter(|u| u.is_some()).count();
                undefined = Some(format!(
                    "--budget: {}",
                    crate::io::error_model::undefined_error(why, cov.stations[k].md_m, count, unit)
                ));
            }
            if let Some(k) = crate::io::error_model::first_implausible(&cov.stations) {
                super::note(
                    common.quiet,
                    format!(
                        "--budget: from MD {} {u} on the covariance is larger than the hole is long (a \
                         weighting of the model singular there): the sigmas mean nothing",
                        cov.stations[k].md_m / unit.metres()
                    ),
                );
            }
            Some(
                cov.stations
                    .iter()
                    .map(|c| crate::io::error_model::sigma_values(c, unit, 1.0))
                    .collect(),
            )
        }
        None => None,
    };

    // Carry the input's other columns through: its toolface (a number the reader parsed)
    // first, then the rest as the text they were.
    let toolface: Option<Vec<String>> = table.rows.iter().any(|r| r.toolface_rad.is_some()).then(|| {
        let mut buf = Vec::new();
        table
            .rows
            .iter()
            .map(|r| {
                buf.clear();
                if let Some(tf) = r.toolface_rad {
                    push_number(&mut buf, tf.to_degrees(), ANGLE_DECIMALS, Null::Empty);
                }
                String::from_utf8_lossy(&buf).into_owned()
            })
            .collect()
    });
    let extra_names: Vec<String> = toolface
        .iter()
        .map(|_| "toolface_deg".to_string())
        .chain(table.extra_names.iter().cloned())
        .collect();
    let text = |i: usize, c: usize| -> Option<&str> {
        let row = table.rows.get(i)?;
        match &toolface {
            Some(tf) if c == 0 => tf.get(i).map(String::as_str),
            Some(_) => row.extra.get(c - 1).map(String::as_str),
            None => row.extra.get(c).map(String::as_str),
        }
    };
    let latitude_deg = match common.latitude {
        Some(l) => Some(l),
        None => table.metadata.latitude_deg(&name)?,
    };
    let report = Report {
        unit,
        metadata: &table.metadata,
        latitude_deg,
        method,
        vs_azimuth_rad,
        points: &points,
        tie_in_rows,
        north: &north,
        vs_azimuth_source,
        datum,
        azimuth_source: Some(&borrowed),
        budget: budget.as_deref(),
        extra: Extra {
            names: &extra_names,
            cells: &|i, c| text(i, c).unwrap_or(""),
        },
    };
    match plain_format {
        Some(format) => emit(common.output.as_deref(), |w| write_trajectory(w, format, &report))?,
        None => {
            let well = WellInfo::from_metadata(&table.metadata).overridden_by(args.well.info());
            let stations = export_stations(&report);
            let tie_in = match args.tie_in {
                Some(t) => TieInPoint {
                    md: t.md,
                    north: t.north,
                    east: t.east,
                    tvd: t.tvd,
                    given: true,
                    direction_deg: t.direction_deg,
                },
                None => TieInPoint {
                    md: 0.0,
                    north: 0.0,
                    east: 0.0,
                    tvd: 0.0,
                    given: false,
                    direction_deg: None,
                },
            };
            let export = TrajectoryExport {
                north_reference: north.reference.name(),
                grid_convergence_deg: north.convergence_rad.map(f64::to_degrees),
                well: &well,
                unit,
                method,
                vs_azimuth_deg: vs_azimuth_rad.to_degrees(),
                tie_in,
                latitude_deg,
                error_model: budget_model.as_ref().map(|(m, _)| m.name.as_str()),
                source: &name,
                stations: &stations,
            };
            emit(common.output.as_deref(), |w| match common.format {
                TrajectoryFormat::Las => Ok::<_, anyhow::Error>(crate::io::las::write_las(w, &export)?),
                _ => Ok(crate::io::witsml::write_witsml(w, &export)?),
            })?;
        }
    }
    if let Some(path) = &args.plot {
        let well = WellInfo::from_metadata(report.metadata)
            .overridden_by(args.well.info())
            .well;
        crate::io::plot::plot_trajectory(path, &trajectory_plot(&report, &name, well))?;
    }
    if let Some(why) = undefined {
        // A requested output that cannot be computed: exit 1, whatever `-q` says.
        bail!("{name}: {why}");
    }
    Ok(())
}

/// The report's stations in its length unit, as the exports take them (the numbers of the
/// CSV output: azimuths in [0, 360) once rounded).
fn export_stations(r: &Report) -> Vec<ExportStation> {
    r.stations()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let Row { head, tail } = Row::new(p, r, Some(ANGLE_DECIMALS));
            let [md, inclination_deg, azimuth_deg] = head;
            let [north, east, tvd, _tvdss, dls, _build, _turn, vsec, _closure, _closure_direction] = tail;
            ExportStation {
                md,
                inclination_deg,
                azimuth_deg,
                north,
                east,
                tvd,
                dls,
                vsec,
                sigma: r.budget.and_then(|b| b.get(i)).copied(),
            }
        })
        .collect()
}

/// What `--plot` draws of the report: the path in plan and section, the ellipses of
/// `--budget`; titled with the `well`'s name (`--well`, else the stations file's `# well =`),
/// else with the file `name` as the user gave it.
fn trajectory_plot(r: &Report, name: &str, well: Option<String>) -> crate::io::plot::TrajectoryPlot {
    use crate::io::plot::{PlotEllipse, PlotStation, TrajectoryPlot};
    let k = 1.0 / r.unit.metres();
    let north = r.north.reference.name();
    let subtitle = match &well {
        Some(_) => format!("{name}, {}; north and east to {north} north", method_name(r.method)),
        None => format!("{}; north and east to {north} north", method_name(r.method)),
    };
    TrajectoryPlot {
        title: well.unwrap_or_else(|| name.to_string()),
        subtitle,
        unit: r.unit.suffix().to_string(),
        north: north.to_string(),
        vs_azimuth_deg: azimuth_deg(r.vs_azimuth_rad, Some(ANGLE_DECIMALS)),
        tie_in: r.tie_in_rows == 1,
        stations: r
            .points
            .iter()
            .enumerate()
            .map(|(i, p)| PlotStation {
                md: p.md_m * k,
                north: p.north_m * k,
                east: p.east_m * k,
                tvd: p.tvd_m * k,
                vsec: p.vsec_m * k,
                // The order of crate::io::error_model::sigma_names.
                // An undefined ellipse is not drawn.
                ellipse: Some(r.budget_row(i))
                    .filter(|b| b.len() == 6 && b.iter().all(|x| x.is_finite()))
                    .map(|b| PlotEllipse {
                        sigma_tvd: b[0],
                        semi_major: b[3],
                        semi_minor: b[4],
                        azimuth_major_rad: b[5].to_radians(),
                    }),
            })
            .collect(),
    }
}

/// Text columns written after the station's angles (table and CSV; not JSON, whose keys
/// docs/CLI.md fixes): `cells(i, c)` is column `c` of point `i`.
pub struct Extra<'a> {
    pub names: &'a [String],
    pub cells: &'a (dyn Fn(usize, usize) -> &'a str + Sync),
}

/// A computed trajectory and what it was computed with, ready to print.
pub struct Report<'a> {
    /// The listing's length unit (`--length-unit`, else the input's): `_m` or `_ft` keys.
    pub unit: LengthUnit,
    /// The input's metadata, carried into the CSV's `#` block ([`super::listing::csv_metadata`]).
    pub metadata: &'a crate::io::meta::Metadata,
    /// The site's latitude where known (the CSV's `latitude_deg`).
    pub latitude_deg: Option<f64>,
    pub method: Method,
    /// # Units
    /// Radians, clockwise from north.
    pub vs_azimuth_rad: f64,
    /// The listing's rows: the tie-in first when there is one ([`Report::tie_in_rows`]),
    /// then the stations.
    pub points: &'a [TrajectoryPoint],
    /// 1 when `points[0]` is the tie-in (`--tie-in`), else 0.
    pub tie_in_rows: usize,
    /// The north the azimuths and north/east offsets refer to, and the grid convergence
    /// where known.
    pub north: &'a super::north::North,
    /// Where the vertical-section azimuth came from: `closure at TD` or `given` (`--vs-azimuth`).
    pub vs_azimuth_source: &'static str,
    /// The depth reference (TVDSS columns), when its elevation is known.
    pub datum: Option<Datum>,
    /// Per station (not the tie-in row), whether its azimuth was borrowed (a vertical
    /// station's, [`crate::core::trajectory::fill_missing_azimuths`]); None: not known.
    pub azimuth_source: Option<&'a [bool]>,
    /// Per station (not the tie-in row), the error-budget columns of
    /// [`crate::io::error_model::sigma_names`] (`--budget`), in the report's length unit.
    pub budget: Option<&'a [[f64; 6]]>,
    /// Per station (not the tie-in row), the input's other columns.
    pub extra: Extra<'a>,
}

/// Decimals of the budget columns in CSV and JSON: lengths, then the ellipse azimuth.
const BUDGET_DECIMALS: [usize; 6] = [
    LENGTH_DECIMALS,
    LENGTH_DECIMALS,
    LENGTH_DECIMALS,
    LENGTH_DECIMALS,
    LENGTH_DECIMALS,
    ANGLE_DECIMALS,
];

impl Report<'_> {
    /// The budget columns' names, none without a budget.
    fn budget_names(&self) -> Vec<String> {
        match self.budget {
            Some(_) => crate::io::error_model::sigma_names(self.unit),
            None => Vec::new(),
        }
    }

    /// Row `i`'s budget columns, empty without a budget; not finite (printed empty, null
    /// or `-`) on the tie-in row, whose uncertainty the tool is not told (the covariance
    /// starts there).
    fn budget_row(&self, i: usize) -> &[f64] {
        const NONE: [f64; 6] = [f64::NAN; 6];
        match (self.budget, i.checked_sub(self.tie_in_rows)) {
            (None, _) => &[],
            (Some(_), None) => &NONE,
            (Some(b), Some(k)) => b.get(k).map_or(&[], |r| r.as_slice()),
        }
    }

    /// Row `i`'s extra column `c` (empty on the tie-in row).
    fn extra_cell(&self, i: usize, c: usize) -> &str {
        match i.checked_sub(self.tie_in_rows) {
            Some(k) => (self.extra.cells)(k, c),
            None => "",
        }
    }

    /// The tail columns written: all, TVDSS only with a datum.
    fn tail_columns(&self) -> impl Iterator<Item = usize> + Clone {
        let datum = self.datum.is_some();
        (0..TAIL).filter(move |&k| k != TVDSS || datum)
    }

    /// Row `i`'s `azimuth_source`: `measured`, `borrowed` (a vertical station's), `tie-in`.
    fn azimuth_source_of(&self, i: usize) -> &'static str {
        match (i.checked_sub(self.tie_in_rows), self.azimuth_source) {
            (None, _) => "tie-in",
            (Some(k), Some(b)) if b.get(k).copied().unwrap_or(false) => "borrowed",
            _ => "measured",
        }
    }

    /// Whether row `i` is the tie-in.
    fn is_tie_in(&self, i: usize) -> bool {
        i < self.tie_in_rows
    }

    /// The station rows, without the tie-in.
    fn stations(&self) -> &[TrajectoryPoint] {
        &self.points[self.tie_in_rows..]
    }
}

/// Decimals in CSV and JSON: 0.1 mm (or 0.0001 ft) for lengths, 1e-6 deg for angles.
const LENGTH_DECIMALS: usize = 4;
const ANGLE_DECIMALS: usize = 6;
const DLS_DECIMALS: usize = 4;
/// Decimals in the table, for people.
const TABLE_DECIMALS: usize = 2;

/// One row's numbers in output units, in column order: md, inclination, azimuth, then
/// (after the extra columns) [`TAIL`]'s quantities.
struct Row {
    head: [f64; 3],
    tail: [f64; TAIL],
}

/// The numbers after the extra columns: north, east, TVD, TVDSS (only where a datum is
/// known: [`Report::tail_columns`]), DLS, build rate, turn rate, vertical section, closure
/// distance, closure direction.
const TAIL: usize = 10;
/// The index of TVDSS in [`TAIL`].
const TVDSS: usize = 3;

impl Row {
    /// The row's numbers; azimuths kept in [0, 360) once rounded to `angle_decimals` (None:
    /// not rounded, full precision).
    fn new(p: &TrajectoryPoint, r: &Report, angle_decimals: Option<usize>) -> Row {
        let unit = r.unit;
        let k = 1.0 / unit.metres();
        let per_course = |x: f64| x.to_degrees() * unit.dls_course_m();
        let (closure_m, closure_rad) = closure(p);
        Row {
            head: [
                p.md_m * k,
                p.inclination_rad.to_degrees(),
                azimuth_deg(p.azimuth_rad, angle_decimals),
            ],
            tail: [
                p.north_m * k,
                p.east_m * k,
                p.tvd_m * k,
                r.datum.as_ref().map_or(f64::NAN, |d| (p.tvd_m - d.elevation_m) * k),
                per_course(p.dls_rad_per_m),
                per_course(p.build_rad_per_m),
                per_course(p.turn_rad_per_m),
                p.vsec_m * k,
                closure_m * k,
                azimuth_deg(closure_rad, angle_decimals),
            ],
        }
    }
}

const HEAD_DECIMALS: [usize; 3] = [LENGTH_DECIMALS, ANGLE_DECIMALS, ANGLE_DECIMALS];
const TAIL_DECIMALS: [usize; TAIL] = [
    LENGTH_DECIMALS,
    LENGTH_DECIMALS,
    LENGTH_DECIMALS,
    LENGTH_DECIMALS,
    DLS_DECIMALS,
    DLS_DECIMALS,
    DLS_DECIMALS,
    LENGTH_DECIMALS,
    LENGTH_DECIMALS,
    ANGLE_DECIMALS,
];

/// An azimuth in degrees for output with `decimals` places: in [0, 360) also once rounded
/// (359.99999999 would otherwise print as 360).
fn azimuth_deg(azimuth_rad: f64, decimals: Option<usize>) -> f64 {
    let deg = crate::units::wrap_360(azimuth_rad.to_degrees());
    let Some(decimals) = decimals else {
        return deg;
    };
    if deg >= 360.0 - 0.5 / POW10[places(decimals)] {
        deg - 360.0
    } else {
        deg
    }
}

fn column_names(unit: LengthUnit) -> ([String; 3], [String; TAIL]) {
    let u = unit.suffix();
    let course = unit.course_suffix();
    (
        [format!("md_{u}"), "inclination_deg".into(), "azimuth_deg".into()],
        [
            format!("north_{u}"),
            format!("east_{u}"),
            format!("tvd_{u}"),
            format!("tvdss_{u}"),
            format!("dls_deg_{course}"),
            format!("build_deg_{course}"),
            format!("turn_deg_{course}"),
            format!("vsec_{u}"),
            format!("closure_{u}"),
            "closure_direction_deg".into(),
        ],
    )
}

/// Writes `report` as a table, CSV or JSON (docs/CLI.md): JSON
/// `{"method", "vs_azimuth_deg", "stations": [{"md_m", "inclination_deg", "azimuth_deg",
/// "north_m", "east_m", "tvd_m", "dls_deg_30m", "vsec_m"}], "closure": {"md_m", "distance_m",
/// "direction_deg"}}`, `_ft` keys and `dls_deg_100ft` for feet; CSV the same columns with the
/// extra columns after the azimuth; the table adds the closure below.
///
/// # Units
/// The report's length unit; angles in degrees, azimuths in [0, 360).
pub fn write_trajectory(w: &mut dyn Write, format: Format, report: &Report) -> Result<()> {
    match format {
        Format::Table => write_table(w, report),
        Format::Csv => write_csv(w, report),
        Format::Json => write_json(w, report),
    }
}

/// Rows formatted as one piece of work, and pieces in flight at a time (bounds the memory
/// held for output to about 16 pieces, a few MB).
const ROWS_PER_PIECE: usize = 8192;
const PIECES_IN_FLIGHT: usize = 16;

/// Formats every point with `row` (which appends one row's bytes for point `i`) in parallel
/// pieces and writes the pieces in order: the output is the same as a sequential loop's.
fn write_rows(
    w: &mut dyn Write,
    points: &[TrajectoryPoint],
    row: impl Fn(&mut Vec<u8>, usize, &TrajectoryPoint) + Sync,
) -> Result<()> {
    use rayon::prelude::*;
    let batch_rows = ROWS_PER_PIECE * PIECES_IN_FLIGHT;
    for (b, batch) in points.chunks(batch_rows).enumerate() {
        let pieces: Vec<Vec<u8>> = batch
            .par_chunks(ROWS_PER_PIECE)
            .enumerate()
            .map(|(c, rows)| {
                let first = b * batch_rows + c * ROWS_PER_PIECE;
                let mut buf = Vec::with_capacity(rows.len() * 96);
                for (j, p) in rows.iter().enumerate() {
                    row(&mut buf, first + j, p);
                }
                buf
            })
            .collect();
        for piece in &pieces {
            w.write_all(piece)?;
        }
    }
    Ok(())
}

/// What the CSV rounds (its `# rounded = ...` line).
const CSV_ROUNDING: &str = "lengths to 4 decimals of the unit, angles to 6 decimals of a degree, rates to 4 decimals (JSON has full precision)";

fn write_csv(w: &mut dyn Write, r: &Report) -> Result<()> {
    let edge = super::listing::Edge {
        unit: r.unit,
        north: r.north,
    };
    super::listing::csv_metadata(r.metadata, r.latitude_deg, &edge, r.datum.as_ref(), Some(CSV_ROUNDING))
        .write_to(w)?;
    let (head, tail) = column_names(r.unit);
    let extra_header = r.extra.names.iter().map(|n| csv_field(n).into_owned());
    let kept = r.tail_columns();
    let header: Vec<String> = head
        .into_iter()
        .chain(extra_header)
        .chain(kept.clone().map(|k| tail[k].clone()))
        .chain(r.azimuth_source.is_some().then(|| "azimuth_source".to_string()))
        .chain(r.budget_names())
        .chain((r.tie_in_rows > 0).then(|| "tie_in".to_string()))
        .collect();
    writeln!(w, "{}", header.join(","))?;
    write_rows(w, r.points, |buf, i, p| {
        let row = Row::new(p, r, Some(ANGLE_DECIMALS));
        for (x, d) in row.head.iter().zip(HEAD_DECIMALS) {
            push_number(buf, *x, d, Null::Empty);
            buf.push(b',');
        }
        for c in 0..r.extra.names.len() {
            buf.extend_from_slice(csv_field(r.extra_cell(i, c)).as_bytes());
            buf.push(b',');
        }
        for (j, k) in kept.clone().enumerate() {
            if j > 0 {
                buf.push(b',');
            }
            push_number(buf, row.tail[k], TAIL_DECIMALS[k], Null::Empty);
        }
        if r.azimuth_source.is_some() {
            buf.push(b',');
            buf.extend_from_slice(r.azimuth_source_of(i).as_bytes());
        }
        for (x, d) in r.budget_row(i).iter().zip(BUDGET_DECIMALS) {
            buf.push(b',');
            push_number(buf, *x, d, Null::Empty);
        }
        if r.tie_in_rows > 0 {
            buf.extend_from_slice(if r.is_tie_in(i) { b",true" } else { b",false" });
        }
        buf.push(b'\n');
    })
}

/// A CSV field as text: quoted when it holds a delimiter, a quote or a line break.
fn csv_field(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}

/// `trajectory --format json`: written by hand (stations in parallel pieces, for 10^6
/// stations), numbers at full precision (shortest round trip, [`push_shortest`]), no
/// rounding. Its shape is [`TrajectoryDoc`] (docs/schema/trajectory.schema.json), which
/// refuses unknown keys so the schema test catches a drift between the two.
fn write_json(w: &mut dyn Write, r: &Report) -> Result<()> {
    use crate::io::json::to_text;
    let (head, tail) = column_names(r.unit);
    let kept = r.tail_columns();
    let budget_names = r.budget_names();
    let keys: Vec<String> = head
        .iter()
        .chain(kept.clone().map(|k| &tail[k]))
        .chain(budget_names.iter())
        .map(|k| format!("\"{k}\":"))
        .collect();
    let u = r.unit.suffix();
    let k = 1.0 / r.unit.metres();
    let mut buf = Vec::new();
    buf.extend_from_slice(
        format!(
            "{{\"schema_version\":{},\"method\":\"{}\",\"vs_azimuth_deg\":",
            to_text(crate::io::json::SCHEMA_VERSION)?,
            method_name(r.method)
        )
        .as_bytes(),
    );
    push_shortest(&mut buf, azimuth_deg(r.vs_azimuth_rad, None));
    buf.extend_from_slice(format!(",\"vs_azimuth_source\":\"{}\"", r.vs_azimuth_source).as_bytes());
    buf.extend_from_slice(
        format!(
            ",\"north_reference\":\"{}\",\"grid_convergence_deg\":",
            r.north.reference.name()
        )
        .as_bytes(),
    );
    push_shortest(&mut buf, r.north.convergence_rad.map_or(f64::NAN, f64::to_degrees));
    buf.extend_from_slice(b",\"grid_convergence_source\":");
    buf.extend_from_slice(to_text(&r.north.source)?.as_bytes());
    buf.extend_from_slice(b",\"depth_reference\":");
    buf.extend_from_slice(to_text(&r.datum.as_ref().and_then(|d| d.reference.as_ref()))?.as_bytes());
    buf.extend_from_slice(format!(",\"datum_elevation_{u}\":").as_bytes());
    push_shortest(&mut buf, r.datum.as_ref().map_or(f64::NAN, |d| d.elevation_m * k));
    buf.extend_from_slice(b",\"stations\":[");
    w.write_all(&buf)?;
    write_rows(w, r.points, |buf, i, p| {
        let row = Row::new(p, r, None);
        buf.extend_from_slice(if i == 0 { b"\n{" } else { b",\n{" });
        let values = row
            .head
            .iter()
            .copied()
            .chain(kept.clone().map(|k| row.tail[k]))
            .chain(r.budget_row(i).iter().copied());
        for (k, (key, x)) in keys.iter().zip(values).enumerate() {
            if k > 0 {
                buf.push(b',');
            }
            buf.extend_from_slice(key.as_bytes());
            push_shortest(buf, x);
        }
        if r.azimuth_source.is_some() {
            buf.extend_from_slice(b",\"azimuth_source\":\"");
            buf.extend_from_slice(r.azimuth_source_of(i).as_bytes());
            buf.push(b'"');
        }
        if r.is_tie_in(i) {
            buf.extend_from_slice(b",\"tie_in\":true");
        }
        buf.push(b'}');
    })?;
    buf.clear();
    buf.extend_from_slice(b"\n],\"closure\":");
    match r.points.last() {
        Some(last) => {
            let (distance_m, direction_rad) = closure(last);
            buf.extend_from_slice(format!("{{\"md_{u}\":").as_bytes());
            push_shortest(&mut buf, last.md_m * k);
            buf.extend_from_slice(format!(",\"distance_{u}\":").as_bytes());
            push_shortest(&mut buf, distance_m * k);
            buf.extend_from_slice(b",\"direction_deg\":");
            push_shortest(&mut buf, azimuth_deg(direction_rad, None));
            buf.push(b'}');
        }
        None => buf.extend_from_slice(b"null"),
    }
    buf.extend_from_slice(b"}\n");
    w.write_all(&buf)?;
    Ok(())
}

/// Appends `x` as JSON at full precision: the shortest decimal that reads back to it
/// (`ryu`, as serde_json writes numbers), `0.0` for either zero, `null` where not finite.
fn push_shortest(out: &mut Vec<u8>, x: f64) {
    if !x.is_finite() {
        out.extend_from_slice(b"null");
    } else if x == 0.0 {
        out.extend_from_slice(b"0.0");
    } else {
        out.extend_from_slice(ryu::Buffer::new().format_finite(x).as_bytes());
    }
}

/// The shape of `trajectory --format json` (written by [`write_json`]): the schema's
/// source, and what the tests read the output back into (unknown keys refused). Keys carry the listing's unit (`_m` or `_ft`; rates per `30m` or `100ft`), so
/// each length has both forms here, one present in a document.
// Read only by the schema generator (`gyrosurvey schema trajectory`) and serde.
#[allow(dead_code)]
#[derive(serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryDoc {
    /// `minimum-curvature`, `balanced-tangential` or `radius-of-curvature`.
    pub method: String,
    /// The vertical section's azimuth, deg in [0, 360), in the listing's north.
    pub vs_azimuth_deg: f64,
    /// `closure at TD` or `given`.
    pub vs_azimuth_source: String,
    /// `true` or `grid`.
    pub north_reference: String,
    /// Grid convergence, deg (positive where grid north lies east of true north); null
    /// where not known.
    pub grid_convergence_deg: Option<f64>,
    pub grid_convergence_source: Option<String>,
    /// What the depths are measured from (RKB, DF, GL ...), where stated.
    pub depth_reference: Option<String>,
    /// The depth reference's elevation above mean sea level (null: no TVDSS).
    #[serde(default)]
    pub datum_elevation_m: Option<f64>,
    #[serde(default)]
    pub datum_elevation_ft: Option<f64>,
    /// The tie-in (when given) first, then the stations.
    pub stations: Vec<TrajectoryRowDoc>,
    pub closure: Option<ClosureDoc>,
}

/// The last station's closure in [`TrajectoryDoc`].
// Read only by the schema generator (`gyrosurvey schema trajectory`) and serde.
#[allow(dead_code)]
#[derive(serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ClosureDoc {
    #[serde(default)]
    pub md_m: Option<f64>,
    #[serde(default)]
    pub md_ft: Option<f64>,
    #[serde(default)]
    pub distance_m: Option<f64>,
    #[serde(default)]
    pub distance_ft: Option<f64>,
    pub direction_deg: f64,
}

/// One row of [`TrajectoryDoc`]: the listing's numbers (null where not finite: a budget
/// undefined, or the tie-in's budget, which the tool is not told).
// Read only by the schema generator (`gyrosurvey schema trajectory`) and serde.
#[allow(dead_code)]
#[derive(serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryRowDoc {
    #[serde(default)]
    pub md_m: Option<f64>,
    #[serde(default)]
    pub md_ft: Option<f64>,
    pub inclination_deg: f64,
    /// In the listing's north, [0, 360).
    pub azimuth_deg: f64,
    #[serde(default)]
    pub north_m: Option<f64>,
    #[serde(default)]
    pub north_ft: Option<f64>,
    #[serde(default)]
    pub east_m: Option<f64>,
    #[serde(default)]
    pub east_ft: Option<f64>,
    #[serde(default)]
    pub tvd_m: Option<f64>,
    #[serde(default)]
    pub tvd_ft: Option<f64>,
    /// TVD below mean sea level (only with a datum elevation).
    #[serde(default)]
    pub tvdss_m: Option<f64>,
    #[serde(default)]
    pub tvdss_ft: Option<f64>,
    #[serde(default)]
    pub dls_deg_30m: Option<f64>,
    #[serde(default)]
    pub dls_deg_100ft: Option<f64>,
    #[serde(default)]
    pub build_deg_30m: Option<f64>,
    #[serde(default)]
    pub build_deg_100ft: Option<f64>,
    #[serde(default)]
    pub turn_deg_30m: Option<f64>,
    #[serde(default)]
    pub turn_deg_100ft: Option<f64>,
    #[serde(default)]
    pub vsec_m: Option<f64>,
    #[serde(default)]
    pub vsec_ft: Option<f64>,
    #[serde(default)]
    pub closure_m: Option<f64>,
    #[serde(default)]
    pub closure_ft: Option<f64>,
    pub closure_direction_deg: f64,
    /// `measured`, `borrowed` (a vertical station's) or `tie-in`.
    pub azimuth_source: String,
    /// The tie-in row only.
    #[serde(default)]
    pub tie_in: Option<bool>,
    #[serde(default)]
    pub sigma_tvd_m: Option<f64>,
    #[serde(default)]
    pub sigma_tvd_ft: Option<f64>,
    #[serde(default)]
    pub sigma_lateral_m: Option<f64>,
    #[serde(default)]
    pub sigma_lateral_ft: Option<f64>,
    #[serde(default)]
    pub sigma_highside_m: Option<f64>,
    #[serde(default)]
    pub sigma_highside_ft: Option<f64>,
    #[serde(default)]
    pub ellipse_major_m: Option<f64>,
    #[serde(default)]
    pub ellipse_major_ft: Option<f64>,
    #[serde(default)]
    pub ellipse_minor_m: Option<f64>,
    #[serde(default)]
    pub ellipse_minor_ft: Option<f64>,
    /// The major axis's azimuth, deg in [0, 180).
    #[serde(default)]
    pub ellipse_azimuth_deg: Option<f64>,
}

fn write_table(w: &mut dyn Write, r: &Report) -> Result<()> {
    let (head, tail) = column_names(r.unit);
    let kept = r.tail_columns();
    let headers: Vec<&str> = head
        .iter()
        .map(String::as_str)
        .chain(r.extra.names.iter().map(String::as_str))
        .chain(kept.clone().map(|k| tail[k].as_str()))
        .chain(r.azimuth_source.is_some().then_some("azimuth_source"))
        .collect();
    let budget_names = r.budget_names();
    let headers: Vec<&str> = headers
        .into_iter()
        .chain(budget_names.iter().map(String::as_str))
        .chain((r.tie_in_rows > 0).then_some("tie_in"))
        .collect();
    let mut buf = Vec::new();
    let mut cell = |x: f64| {
        buf.clear();
        push_number_fixed(&mut buf, x, TABLE_DECIMALS, Null::Dash);
        String::from_utf8_lossy(&buf).into_owned()
    };
    let rows: Vec<Vec<String>> = r
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let row = Row::new(p, r, Some(TABLE_DECIMALS));
            let mut cells: Vec<String> = row.head.iter().map(|x| cell(*x)).collect();
            cells.extend((0..r.extra.names.len()).map(|c| r.extra_cell(i, c).to_string()));
            cells.extend(kept.clone().map(|k| cell(row.tail[k])));
            if r.azimuth_source.is_some() {
                cells.push(r.azimuth_source_of(i).to_string());
            }
            cells.extend(r.budget_row(i).iter().map(|x| {
                if x.is_finite() {
                    cell(*x)
                } else if r.is_tie_in(i) {
                    "-".to_string()
                } else {
                    "undefined".to_string()
                }
            }));
            if r.tie_in_rows > 0 {
                cells.push(if r.is_tie_in(i) { "yes" } else { "" }.to_string());
            }
            cells
        })
        .collect();
    w.write_all(render_table(&headers, &rows).as_bytes())?;
    if let Some(last) = r.points.last() {
        let u = r.unit.suffix();
        let k = 1.0 / r.unit.metres();
        let (distance_m, direction_rad) = closure(last);
        writeln!(
            w,
            "\nmethod {}, azimuths to {}, vertical section on {:.2} deg ({}); {}; closure at MD {:.2} {u}: {:.2} {u} towards {:.2} deg",
            method_name(r.method),
            match (r.north.reference, r.north.convergence_rad) {
                (NorthReference::True, None) => "true north".to_string(),
                (NorthReference::True, Some(c)) => format!("true north (grid convergence {:.4} deg)", c.to_degrees()),
                (NorthReference::Grid { convergence_rad }, _) => format!(
                    "grid north (convergence {:.4} deg, {})",
                    convergence_rad.to_degrees(),
                    r.north.source.as_deref().unwrap_or("")
                ),
            },
            azimuth_deg(r.vs_azimuth_rad, Some(TABLE_DECIMALS)),
            r.vs_azimuth_source,
            match &r.datum {
                Some(d) => format!(
                    "TVDSS below mean sea level, depth reference {} at {:.2} {u} above it",
                    d.reference.as_deref().unwrap_or("(not named)"),
                    d.elevation_m * k
                ),
                None => "no datum elevation given: no TVDSS".to_string(),
            },
            last.md_m * k,
            distance_m * k,
            azimuth_deg(direction_rad, Some(TABLE_DECIMALS)),
        )?;
    }
    Ok(())
}

/// What a number that is not finite becomes.
#[derive(Clone, Copy)]
enum Null {
    /// An empty CSV cell.
    Empty,
    /// `-` in a table.
    Dash,
}

const POW10: [f64; 7] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6];

/// The decimal places numbers are written with: 1 to 6.
fn places(decimals: usize) -> usize {
    decimals.clamp(1, POW10.len() - 1)
}

/// Appends `x` rounded to `decimals` places (1 to 6), trailing zeros dropped but one kept
/// (`30.0`, `1.25`): a plain decimal that CSV and JSON readers take alike. Integer
/// arithmetic into a stack buffer: no allocation, several times faster than `format!`
/// (the trajectory of 10^6 stations writes 8 * 10^6 numbers); numbers beyond 9e15 units of
/// the last place go through `ryu`.
fn push_number(out: &mut Vec<u8>, x: f64, decimals: usize, null: Null) {
    push_digits(out, x, decimals, true, null);
}

/// As [`push_number`], keeping all `decimals` places (tables align on them).
fn push_number_fixed(out: &mut Vec<u8>, x: f64, decimals: usize, null: Null) {
    push_digits(out, x, decimals, false, null);
}

fn push_digits(out: &mut Vec<u8>, x: f64, decimals: usize, trim: bool, null: Null) {
    let decimals = places(decimals);
    if !x.is_finite() {
        out.extend_from_slice(match null {
            Null::Empty => b"",
            Null::Dash => b"-",
        });
        return;
    }
    let Some((negative, mut k)) = crate::io::number::half_away_digits(x, decimals) else {
        out.extend_from_slice(ryu::Buffer::new().format_finite(x).as_bytes());
        return;
    };
    let mut frac_digits = decimals;
    while trim && frac_digits > 1 && k % 10 == 0 {
        k /= 10;
        frac_digits -= 1;
    }
    crate::io::number::write_scaled(out, negative, k, frac_digits);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn num(x: f64, d: usize) -> String {
        let mut b = Vec::new();
        push_number(&mut b, x, d, Null::Dash);
        String::from_utf8(b).unwrap()
    }

    #[test]
    fn numbers_are_plain_decimals() {
        assert_eq!(num(30.0, 4), "30.0");
        assert_eq!(num(1229.99, 4), "1229.99");
        assert_eq!(num(-0.00001, 4), "0.0");
        assert_eq!(num(-12.345678, 4), "-12.3457");
        assert_eq!(num(0.000001, 6), "0.000001");
        assert_eq!(num(0.05, 1), "0.1");
        assert_eq!(num(1e20, 4), "1e20");
        assert_eq!(num(f64::NAN, 4), "-");
        let mut b = Vec::new();
        for x in [0.1 + 0.2, -0.0, f64::NAN, 1e-7] {
            push_shortest(&mut b, x);
            b.push(b' ');
        }
        assert_eq!(String::from_utf8(b).unwrap(), "0.30000000000000004 0.0 null 1e-7 ");
        for x in [0.1, 123.4567, -7.25, 99999.9999] {
            assert_eq!(num(x, 4).parse::<f64>().unwrap(), x);
        }
        let mut b = Vec::new();
        push_number_fixed(&mut b, 2.5, 2, Null::Dash);
        assert_eq!(b, b"2.50");
    }

    #[test]
    fn azimuths_stay_below_360_once_rounded() {
        let just_below = std::f64::consts::TAU - 1e-12;
        assert_eq!(num(azimuth_deg(just_below, Some(6)), 6), "0.0");
        assert_eq!(num(azimuth_deg(just_below, Some(2)), 2), "0.0");
        assert_eq!(num(azimuth_deg(359.94f64.to_radians(), Some(1)), 1), "359.9");
        assert_eq!(num(azimuth_deg(-90f64.to_radians(), Some(6)), 6), "270.0");
    }

    #[test]
    fn tie_in_argument() {
        assert_eq!(
            parse_tie_in("-5,1.5,-2,1e3").unwrap(),
            TieInArg {
                md: -5.0,
                north: 1.5,
                east: -2.0,
                tvd: 1000.0,
                direction_deg: None,
            }
        );
        // The six numbers of a listing's tie-on line: MD, INC, AZI, TVD, N, E.
        assert_eq!(
            parse_tie_in("2100,60,75,1944.294,111.2193,415.076").unwrap(),
            TieInArg {
                md: 2100.0,
                north: 111.2193,
                east: 415.076,
                tvd: 1944.294,
                direction_deg: Some((60.0, 75.0)),
            }
        );
        assert!(parse_tie_in("0,-1,0,0,0,0").unwrap_err().contains("inclination"));
        assert!(parse_tie_in("0,1,400,0,0,0").unwrap_err().contains("azimuth"));
        assert!(parse_tie_in("1,2,3,4,5").unwrap_err().contains("got 5"));
        assert!(parse_tie_in("1,2,3").unwrap_err().contains("four numbers"));
        assert!(parse_tie_in("1,2,x,4").unwrap_err().contains("`x`"));
        assert!(parse_tie_in("1,2,nan,4").is_err());
    }
}
