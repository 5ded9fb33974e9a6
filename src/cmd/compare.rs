//! `gyrosurvey compare A B`: two surveys of one hole (an in-run against its out-run, or
//! two tools) compared at A's depths against the customary tolerances, with a verdict per
//! station and overall ([`crate::core::qc::compare`]); `--plot` draws the differences
//! against depth with the tolerance bands. The exit status is 0 on any verdict (pass,
//! fail or insufficient: the verdict is the answer) and 1 when an input is bad.
//!
//! ```text
//! gyrosurvey compare inrun.csv outrun.csv --plot diff.svg
//! gyrosurvey compare plan.stations.csv survey.json --match nearest --depth-tol-m 1 --format json
//! ```

use super::compass::SolveArgs;
use super::Common;
use crate::cmd::Format;
use crate::core::qc::{
    self, CompareOptions, Comparison, Flag, Matching, StationDiff, SurveyPoint, Tolerances, Verdict,
};
use crate::error::{DataError, Location};
use crate::io::output::{emit, fmt_opt, render_table};
use crate::io::stations_file::LengthUnit;
use crate::units::FOOT_M;
use anyhow::{bail, Context, Result};
use schemars::JsonSchema;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The reference survey (e.g. the in-run): a stations file (*.stations.csv, or the CSV of
    /// compass, continuous, survey or trajectory), their JSON output, or a raw log.
    pub a: PathBuf,
    /// The survey compared with it (e.g. the out-run), in any of the same forms.
    pub b: PathBuf,
    /// Inclination tolerance, deg.
    #[arg(long, value_name = "DEG", default_value_t = 0.23, value_parser = super::values::above(0.0, 90.0, "deg"))]
    pub inc_tol_deg: f64,
    /// Azimuth tolerance at or above --low-inc-deg of inclination, deg.
    #[arg(long, value_name = "DEG", default_value_t = 1.0, value_parser = super::values::above(0.0, 180.0, "deg"))]
    pub azi_tol_deg: f64,
    /// Azimuth tolerance below --low-inc-deg of inclination, deg.
    #[arg(long, value_name = "DEG", default_value_t = 5.0, value_parser = super::values::above(0.0, 180.0, "deg"))]
    pub azi_tol_low_deg: f64,
    /// The inclination (mean of the two surveys') where the azimuth tolerance changes, deg.
    #[arg(long, value_name = "DEG", default_value_t = 10.0, value_parser = super::values::within(0.0, 90.0, "deg"))]
    pub low_inc_deg: f64,
    /// Fewer stations compared than this: the verdict is "insufficient".
    #[arg(long, value_name = "N", default_value_t = 10, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1_000_000))]
    pub min_stations: usize,
    /// interpolate: B along its minimum-curvature arcs at A's depths; nearest: B's station
    /// nearest in depth within --depth-tol-m.
    #[arg(long = "match", value_name = "interpolate|nearest", default_value = "interpolate", value_parser = parse_matching)]
    pub matching: Matching,
    /// How far B's matched station may be from A's depth (nearest), or an A station beyond B's
    /// first or last (interpolate), m.
    #[arg(long, value_name = "M", default_value_t = 0.5, value_parser = super::values::above(0.0, 1000.0, "m"))]
    pub depth_tol_m: f64,
    /// A known point of the well, `MD,N,E,TVD` or the full tie-on `MD,INC,AZI,TVD,N,E`, in
    /// the listing's length unit (--length-unit, metres by default) and deg (true north),
    /// starting both trajectories;
    /// default: vertical from MD 0 at the origin.
    #[arg(long, value_name = "MD,N,E,TVD | MD,INC,AZI,TVD,N,E", value_parser = super::parse_tie_in, allow_hyphen_values = true)]
    pub tie_in: Option<super::TieInArg>,
    /// Plot the differences against depth with the tolerance bands (.svg or .png).
    #[arg(long, value_name = "FILE", value_parser = super::values::file_output)]
    pub plot: Option<PathBuf>,
    /// Exit with status 1 unless the verdict is pass: when any station falls outside its
    /// tolerance, or too few were compared (`insufficient`), for batch jobs. The output is
    /// written in full either way.
    #[arg(long)]
    pub strict: bool,
    #[command(flatten)]
    pub length: super::LengthArgs,
    #[command(flatten)]
    pub solve: SolveArgs,
    #[command(flatten)]
    pub common: Common,
}

/// `--match` (the core's [`Matching`] knows nothing of clap).
fn parse_matching(s: &str) -> Result<Matching, String> {
    Matching::from_name(s).ok_or_else(|| format!("`{s}` is not a matching (one of: interpolate, nearest)"))
}

pub fn run(args: Args) -> Result<()> {
    let opts = options(&args)?;
    let mut guard = args.common.guard();
    guard
        .maybe_output(args.plot.as_ref(), "the --plot output of this command")
        .input(&args.a, "survey A of this command")
        .input(&args.b, "survey B of this command")
        .maybe_input(args.solve.sensor.as_ref(), super::SENSOR_FILE);
    if let Some(p) = &args.plot {
        crate::io::plot::check_extension(p)?;
    }
    guard.check()?;
    let a = read_survey(&args.a, &args.solve, &args.common)?;
    let b = read_survey(&args.b, &args.solve, &args.common)?;
    for s in [&a, &b] {
        if let Some(applied) = &s.calibration {
            super::guard_metadata_calibration(&mut guard, applied, &s.file);
        }
    }
    guard.check()?;
    let c = qc::compare(&a.points, &b.points, &opts)
        .with_context(|| format!("comparing {} (A) with {} (B)", a.file, b.file))?;
    let report = Report {
        a: &a,
        b: &b,
        opts: &opts,
        c: &c,
        unit: args.length.or_input(LengthUnit::Metre),
    };
    emit(args.common.output.as_deref(), |w| {
        write_report(w, args.common.format, &report)
    })?;
    if let Some(p) = &args.plot {
        crate::io::compare_plot::plot_comparison(p, &a.file, &b.file, &c)?;
    }
    if args.strict && c.verdict != Verdict::Pass {
        bail!(
            "compare --strict: verdict {} ({} of {} stations outside tolerance, {} compared of at least {})",
            c.verdict.name(),
            c.failed(),
            c.stations.len(),
            c.stations.len(),
            opts.tolerances.min_stations
        );
    }
    Ok(())
}

/// The options, checked before any work.
fn options(args: &Args) -> Result<CompareOptions> {
    for (name, v) in [
        ("--inc-tol-deg", args.inc_tol_deg),
        ("--azi-tol-deg", args.azi_tol_deg),
        ("--azi-tol-low-deg", args.azi_tol_low_deg),
        ("--low-inc-deg", args.low_inc_deg),
        ("--depth-tol-m", args.depth_tol_m),
        ("--vertical-deg", args.solve.vertical_deg),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{name} {}: must be a finite number >= 0", crate::error::Short(v));
        }
    }
    Ok(CompareOptions {
        tolerances: Tolerances {
            inclination_rad: args.inc_tol_deg.to_radians(),
            azimuth_rad: args.azi_tol_deg.to_radians(),
            azimuth_low_rad: args.azi_tol_low_deg.to_radians(),
            low_inclination_rad: args.low_inc_deg.to_radians(),
            min_stations: args.min_stations,
        },
        matching: args.matching,
        depth_tol_m: args.depth_tol_m,
        vertical_rad: args.solve.vertical_deg.to_radians(),
        tie_in: args.tie_in.map(|t| t.in_unit(args.length.or_input(LengthUnit::Metre))),
    })
}

/// One input, as stations to compare.
#[derive(Debug, Clone)]
pub struct Survey {
    pub file: String,
    /// `stations`, `json` or `log`: how it was read.
    pub kind: &'static str,
    pub points: Vec<SurveyPoint>,
    /// Stations without an inclination (unsolved), left out.
    pub unsolved: usize,
    /// A raw log's calibration, and where it came from (None: not a log).
    pub calibration: Option<crate::survey::calibration::Applied>,
}

/// Reads a survey to compare: by name, `*.json` is the JSON output of `compass`,
/// `continuous`, `survey` (one survey) or `trajectory`; `*.jsonl` and `*.ndjson` are raw
/// logs; otherwise a CSV whose header has `inclination_deg` is a stations table (any
/// stations file or those commands' CSV), and anything else is a raw log or position
/// summary, compassed (or run through continuous mode, `mode = continuous`) with `solve`'s
/// options as `survey` does.
pub fn read_survey(path: &Path, solve: &SolveArgs, common: &Common) -> Result<Survey> {
    // One open: the kind by the name (without `.gz`), else by the first bytes, and the
    // reader goes on from them (standard input works as a file does).
    let mut input = crate::survey::Input::open(path)?;
    let file = input.name.clone();
    let kind = match extension(path).as_deref() {
        Some("json") => Form::Json,
        Some("jsonl") | Some("ndjson") => Form::Log,
        _ => kind_of(input.first_bytes()?),
    };
    match kind {
        Form::Json => read_json(input.into_reader().0, &file),
        Form::Stations => read_stations_table(input.into_reader().0, &file),
        Form::Log => from_log(input, solve, common),
    }
}

/// How [`read_survey`] reads an input.
enum Form {
    Json,
    Stations,
    Log,
}

/// The extension of a file's name, lower case, without a last `.gz` (`a.json.gz`: `json`).
fn extension(path: &Path) -> Option<String> {
    let ext = |p: &Path| p.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext(path).as_deref() {
        Some("gz") => path.file_stem().and_then(|s| ext(Path::new(s))),
        other => other.map(str::to_string),
    }
}

/// The kind of an input from its first bytes: the first line after the `#` metadata and
/// blank lines is a JSON document's start (`{` alone, or a whole object with `stations` or
/// `surveys`: the JSON of compass, continuous, survey or trajectory), a JSON Lines log's
/// first object, a CSV header with `inclination_deg` (a stations table) or a raw log's.
fn kind_of(prefix: &[u8]) -> Form {
    let text = String::from_utf8_lossy(prefix);
    let Some(line) = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
    else {
        return Form::Log;
    };
    if line.starts_with('{') {
        return match serde_json::from_str::<serde_json::Map<String, serde_json::Value>>(line) {
            Ok(o) if !o.contains_key("stations") && !o.contains_key("surveys") => Form::Log,
            _ => Form::Json,
        };
    }
    if line.split(',').any(|c| c.trim().trim_matches('"') == "inclination_deg") {
        Form::Stations
    } else {
        Form::Log
    }
}

fn from_log(input: crate::survey::Input, solve: &SolveArgs, common: &Common) -> Result<Survey> {
    let settings = crate::survey::Settings {
        compass: solve.settings(),
        sources: common.sources(),
        ..Default::default()
    };
    let c = crate::survey::process(input, &settings, &mut super::progress(common.quiet))?;
    for n in &c.facts.notes {
        super::note(common.quiet, n);
    }
    let points: Vec<SurveyPoint> = c
        .solutions
        .iter()
        .filter_map(|s| {
            Some(SurveyPoint {
                md_m: s.md_m,
                inclination_rad: s.inclination_rad?,
                // A continuous run holds its azimuth where the hole is near vertical: not measured.
                azimuth_rad: s.azimuth_rad.filter(|_| !s.qc.contains(&Flag::NearVertical)),
            })
        })
        .collect();
    Ok(Survey {
        unsolved: c.solutions.len() - points.len(),
        file: c.file,
        kind: "log",
        points,
        calibration: Some(c.facts.calibration),
    })
}

/// A stations table. The reader fills an empty azimuth (allowed below 1 deg of inclination)
/// from the station above, for the trajectory; the station has no azimuth of its own to
/// compare where the table says so: the compass's CSV gives `heading_deg` exactly where it
/// gives no azimuth. (Below `--vertical-deg` no azimuth is compared anyway.)
fn read_stations_table(f: impl std::io::BufRead, file: &str) -> Result<Survey> {
    let t = crate::io::stations_file::read_stations(f, file)?;
    let heading = t.extra_names.iter().position(|n| n == "heading_deg");
    let points = t
        .rows
        .iter()
        .map(|r| {
            let vertical = heading.is_some_and(|k| r.extra.get(k).is_some_and(|h| !h.trim().is_empty()));
            SurveyPoint {
                md_m: r.md_m,
                inclination_rad: r.inclination_rad,
                azimuth_rad: (!vertical).then_some(r.azimuth_rad),
            }
        })
        .collect();
    Ok(Survey {
        file: file.to_string(),
        kind: "stations",
        points,
        unsolved: 0,
        calibration: None,
    })
}

/// The JSON output of `compass`, `continuous`, `trajectory` (`{"stations": [...]}`) or
/// `survey` with one survey (`{"surveys": [{"stations": [...]}]}`). A station with a null
/// inclination is unsolved and left out; a null or absent azimuth is a vertical station.
fn read_json(f: impl std::io::Read, file: &str) -> Result<Survey> {
    let doc: serde_json::Value = serde_json::from_reader(f).map_err(|e| {
        DataError::format(
            Location::cell(file, e.line() as u64, e.column(), ""),
            format!("not a JSON document: {e}"),
        )
    })?;
    let (stations, prefix, head) = match (doc.get("stations"), doc.get("surveys")) {
        (Some(s), _) => (s, "stations".to_string(), &doc),
        (None, Some(serde_json::Value::Array(v))) if v.len() == 1 => {
            (&v[0]["stations"], "surveys[0].stations".into(), &v[0])
        }
        (None, Some(serde_json::Value::Array(v))) => {
            bail!("{file}: {} surveys; compare takes one survey per input", v.len())
        }
        _ => bail!("{file}: no `stations` array (expected the JSON of compass, continuous, survey or trajectory)"),
    };
    let rows = stations
        .as_array()
        .with_context(|| format!("{file}: `{prefix}` is not an array"))?;
    // Azimuths are compared in true north: a listing in grid north is turned back by its
    // convergence.
    let to_true_rad = match head.get("north_reference").and_then(|v| v.as_str()) {
        None | Some("true") => 0.0,
        Some("grid") => match head.get("grid_convergence_deg").and_then(|v| v.as_f64()) {
            Some(c) => c.to_radians(),
            None => bail!("{file}: grid azimuths without `grid_convergence_deg`: their true azimuths are not known"),
        },
        Some(other) => bail!("{file}: north_reference `{other}` is neither `true` nor `grid`"),
    };
    let mut points = Vec::new();
    let mut unsolved = 0;
    for (i, s) in rows.iter().enumerate() {
        let key = |k: &str| format!("{prefix}[{i}].{k}");
        let number = |k: &str| -> Result<Option<f64>, DataError> {
            match s.get(k) {
                None | Some(serde_json::Value::Null) => Ok(None),
                Some(v) => v.as_f64().map(Some).ok_or_else(|| {
                    DataError::value(Location::file(file), v.to_string(), format!("{}: not a number", key(k)))
                }),
            }
        };
        let md_m = match (number("md_m")?, number("md_ft")?) {
            (Some(m), _) => m,
            (None, Some(ft)) => ft * FOOT_M,
            _ => bail!(DataError::format(
                Location::file(file),
                format!("{}: no `md_m` or `md_ft`", key("md_m"))
            )),
        };
        let Some(inc_deg) = number("inclination_deg")? else {
            unsolved += 1;
            continue;
        };
        if !(0.0..=180.0).contains(&inc_deg) {
            bail!(DataError::value(
                Location::file(file),
                inc_deg.to_string(),
                format!("{}: inclination must be within [0, 180] deg", key("inclination_deg"))
            ));
        }
        points.push(SurveyPoint {
            md_m,
            inclination_rad: inc_deg.to_radians(),
            azimuth_rad: number("azimuth_deg")?.map(|a| crate::units::wrap_2pi(a.to_radians() + to_true_rad)),
        });
    }
    if points.is_empty() {
        bail!("{file}: no solved stations");
    }
    Ok(Survey {
        file: file.to_string(),
        kind: "json",
        points,
        unsolved,
        calibration: None,
    })
}

/// What is written: both inputs, the settings and the comparison.
struct Report<'a> {
    a: &'a Survey,
    b: &'a Survey,
    opts: &'a CompareOptions,
    c: &'a Comparison,
    /// The listing's length unit.
    unit: LengthUnit,
}

/// A length of a compared station or the summary in the listing's unit: the key with the
/// unit's suffix is written, the other is absent.
type InUnit = Option<f64>;

/// `x_m` as the (`_m`, `_ft`) pair of keys in `unit`.
fn in_unit(x_m: f64, unit: LengthUnit) -> (InUnit, InUnit) {
    let x = x_m / unit.metres();
    match unit {
        LengthUnit::Metre => (Some(x), None),
        LengthUnit::Foot => (None, Some(x)),
    }
}

/// One compared station in edge units (CSV columns and JSON keys, in this order).
#[derive(Debug, Clone, Serialize, JsonSchema)]
struct Row {
    #[serde(skip_serializing_if = "Option::is_none")]
    md_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    md_ft: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    md_b_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    md_b_ft: InUnit,
    inclination_a_deg: f64,
    inclination_b_deg: f64,
    d_inclination_deg: f64,
    inclination_tol_deg: f64,
    azimuth_a_deg: Option<f64>,
    azimuth_b_deg: Option<f64>,
    d_azimuth_deg: Option<f64>,
    azimuth_tol_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    d_north_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    d_north_ft: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    d_east_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    d_east_ft: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    d_tvd_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    d_tvd_ft: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    d_horizontal_m: InUnit,
    #[serde(skip_serializing_if = "Option::is_none")]
    d_horizontal_ft: InUnit,
    #[schemars(with = "String")]
    verdict: Verdict,
    /// The failed checks by name: `inclination`, `azimuth`.
    failed: Vec<&'static str>,
    /// The numbers in [`columns`] order (CSV, table).
    #[serde(skip)]
    lengths: [f64; 6],
}

/// The CSV columns in `unit`.
fn columns(unit: LengthUnit) -> Vec<String> {
    let u = unit.suffix();
    let mut c: Vec<String> = vec![format!("md_{u}"), format!("md_b_{u}")];
    c.extend(
        [
            "inclination_a_deg",
            "inclination_b_deg",
            "d_inclination_deg",
            "inclination_tol_deg",
            "azimuth_a_deg",
            "azimuth_b_deg",
            "d_azimuth_deg",
            "azimuth_tol_deg",
        ]
        .map(String::from),
    );
    c.extend(["d_north", "d_east", "d_tvd", "d_horizontal"].map(|k| format!("{k}_{u}")));
    c.extend(["verdict", "failed"].map(String::from));
    c
}

impl Row {
    fn new(s: &StationDiff, unit: LengthUnit) -> Self {
        let deg = |x: Option<f64>| x.map(f64::to_degrees);
        let mut failed = Vec::new();
        if !s.inclination_ok() {
            failed.push("inclination");
        }
        if s.azimuth_ok() == Some(false) {
            failed.push("azimuth");
        }
        let (md_m, md_ft) = in_unit(s.md_m, unit);
        let (md_b_m, md_b_ft) = in_unit(s.md_b_m, unit);
        let (d_north_m, d_north_ft) = in_unit(s.d_north_m, unit);
        let (d_east_m, d_east_ft) = in_unit(s.d_east_m, unit);
        let (d_tvd_m, d_tvd_ft) = in_unit(s.d_tvd_m, unit);
        let (d_horizontal_m, d_horizontal_ft) = in_unit(s.d_horizontal_m(), unit);
        let k = 1.0 / unit.metres();
        Row {
            md_m,
            md_ft,
            md_b_m,
            md_b_ft,
            inclination_a_deg: s.inclination_a_rad.to_degrees(),
            inclination_b_deg: s.inclination_b_rad.to_degrees(),
            d_inclination_deg: s.d_inclination_rad.to_degrees(),
            inclination_tol_deg: s.inclination_tol_rad.to_degrees(),
            azimuth_a_deg: deg(s.azimuth_a_rad),
            azimuth_b_deg: deg(s.azimuth_b_rad),
            d_azimuth_deg: deg(s.d_azimuth_rad),
            azimuth_tol_deg: deg(s.azimuth_tol_rad),
            d_north_m,
            d_north_ft,
            d_east_m,
            d_east_ft,
            d_tvd_m,
            d_tvd_ft,
            d_horizontal_m,
            d_horizontal_ft,
            verdict: s.verdict(),
            failed,
            lengths: [s.md_m, s.md_b_m, s.d_north_m, s.d_east_m, s.d_tvd_m, s.d_horizontal_m()].map(|x| x * k),
        }
    }
}

/// The largest magnitude of `f` over the stations and its depth.
fn largest(c: &Comparison, f: impl Fn(&StationDiff) -> Option<f64>) -> Option<(f64, f64)> {
    c.stations
        .iter()
        .filter_map(|s| f(s).map(|v| (s.md_m, v)))
        .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
}

/// The summary of a comparison (JSON keys).
#[derive(Serialize, JsonSchema)]
struct Summary {
    #[schemars(with = "String")]
    verdict: Verdict,
    compared: usize,
    azimuth_compared: usize,
    unmatched: usize,
    failed: usize,
    failed_inclination: usize,
    failed_azimuth: usize,
    max_abs_d_inclination_deg: Option<f64>,
    max_abs_d_azimuth_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_d_horizontal_m: Option<Option<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_d_horizontal_ft: Option<Option<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_abs_d_tvd_m: Option<Option<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_abs_d_tvd_ft: Option<Option<f64>>,
    matching: &'static str,
    depth_tol_m: f64,
    /// The listing's length unit: `m` or `ft`.
    length_unit: &'static str,
    /// Azimuths are compared and listed in true north (a grid listing is turned back).
    north_reference: &'static str,
    tolerances: TolerancesDeg,
}

#[derive(Serialize, JsonSchema)]
struct TolerancesDeg {
    inclination_deg: f64,
    azimuth_deg: f64,
    azimuth_low_deg: f64,
    low_inclination_deg: f64,
    min_stations: usize,
}

fn summary(r: &Report) -> Summary {
    let c = r.c;
    let t = &r.opts.tolerances;
    let abs = |x: Option<(f64, f64)>| x.map(|(_, v)| v.abs());
    let metres = r.unit == LengthUnit::Metre;
    let k = 1.0 / r.unit.metres();
    Summary {
        verdict: c.verdict,
        compared: c.stations.len(),
        azimuth_compared: c.azimuth_compared(),
        unmatched: c.unmatched,
        failed: c.failed(),
        failed_inclination: c.failed_inclination(),
        failed_azimuth: c.failed_azimuth(),
        max_abs_d_inclination_deg: abs(largest(c, |s| Some(s.d_inclination_rad.to_degrees()))),
        max_abs_d_azimuth_deg: abs(largest(c, |s| s.d_azimuth_rad.map(f64::to_degrees))),
        max_d_horizontal_m: metres.then_some(abs(largest(c, |s| Some(s.d_horizontal_m()))).map(|x| x * k)),
        max_d_horizontal_ft: (!metres).then_some(abs(largest(c, |s| Some(s.d_horizontal_m()))).map(|x| x * k)),
        max_abs_d_tvd_m: metres.then_some(abs(largest(c, |s| Some(s.d_tvd_m))).map(|x| x * k)),
        max_abs_d_tvd_ft: (!metres).then_some(abs(largest(c, |s| Some(s.d_tvd_m))).map(|x| x * k)),
        matching: r.opts.matching.name(),
        depth_tol_m: r.opts.depth_tol_m,
        length_unit: r.unit.suffix(),
        north_reference: "true",
        tolerances: TolerancesDeg {
            inclination_deg: t.inclination_rad.to_degrees(),
            azimuth_deg: t.azimuth_rad.to_degrees(),
            azimuth_low_deg: t.azimuth_low_rad.to_degrees(),
            low_inclination_deg: t.low_inclination_rad.to_degrees(),
            min_stations: t.min_stations,
        },
    }
}

/// An input as the JSON document names it.
#[derive(Serialize, JsonSchema)]
struct Input<'a> {
    file: &'a str,
    kind: &'static str,
    stations: usize,
    unsolved: usize,
}

impl<'a> From<&'a Survey> for Input<'a> {
    fn from(s: &'a Survey) -> Self {
        Input {
            file: &s.file,
            kind: s.kind,
            stations: s.points.len(),
            unsolved: s.unsolved,
        }
    }
}

/// `compare --format json` (docs/schema/compare.schema.json).
#[derive(Serialize, JsonSchema)]
pub struct CompareDoc<'a> {
    a: Input<'a>,
    b: Input<'a>,
    #[serde(flatten)]
    summary: Summary,
    stations: Vec<Row>,
}

fn write_report(w: &mut dyn Write, format: Format, r: &Report) -> Result<()> {
    let rows: Vec<Row> = r.c.stations.iter().map(|s| Row::new(s, r.unit)).collect();
    match format {
        Format::Json => {
            let doc = CompareDoc {
                a: r.a.into(),
                b: r.b.into(),
                summary: summary(r),
                stations: rows,
            };
            crate::io::json::write(w, &doc)?;
        }
        Format::Csv => {
            // The verdict and the settings as `# key = value` metadata before the header.
            let s = summary(r);
            let t = &s.tolerances;
            for (k, v) in [
                ("a", r.a.file.clone()),
                ("b", r.b.file.clone()),
                ("verdict", s.verdict.to_string()),
                ("compared", s.compared.to_string()),
                ("failed", s.failed.to_string()),
                ("unmatched", s.unmatched.to_string()),
                ("matching", s.matching.to_string()),
                ("depth_tol_m", s.depth_tol_m.to_string()),
                ("inclination_tol_deg", t.inclination_deg.to_string()),
                ("azimuth_tol_deg", t.azimuth_deg.to_string()),
                ("azimuth_tol_low_deg", t.azimuth_low_deg.to_string()),
                ("low_inclination_deg", t.low_inclination_deg.to_string()),
                ("min_stations", t.min_stations.to_string()),
                ("length_unit", r.unit.suffix().to_string()),
                ("north_reference", "true".to_string()),
            ] {
                writeln!(w, "# {k} = {v}")?;
            }
            let mut out = csv::Writer::from_writer(w);
            out.write_record(columns(r.unit))?;
            let o = |x: Option<f64>| x.map(crate::io::number::plain).unwrap_or_default();
            for row in &rows {
                let mut cells: Vec<String> = [
                    row.lengths[0],
                    row.lengths[1],
                    row.inclination_a_deg,
                    row.inclination_b_deg,
                    row.d_inclination_deg,
                    row.inclination_tol_deg,
                ]
                .iter()
                .copied()
                .map(crate::io::number::plain)
                .collect();
                cells.extend(
                    [
                        row.azimuth_a_deg,
                        row.azimuth_b_deg,
                        row.d_azimuth_deg,
                        row.azimuth_tol_deg,
                    ]
                    .map(o),
                );
                cells.extend(row.lengths[2..].iter().map(|x| crate::io::number::plain(*x)));
                cells.push(row.verdict.to_string());
                cells.push(row.failed.join(";"));
                out.write_record(&cells)?;
            }
            out.flush()?;
        }
        Format::Table => write_table(w, r, &rows)?,
    }
    Ok(())
}

fn write_table(w: &mut dyn Write, r: &Report, rows: &[Row]) -> Result<()> {
    let s = summary(r);
    let t = &s.tolerances;
    for (name, input) in [("A", r.a), ("B", r.b)] {
        writeln!(
            w,
            "{name}: {} ({}, {} stations{})",
            input.file,
            input.kind,
            input.points.len(),
            if input.unsolved > 0 {
                format!(", {} unsolved left out", input.unsolved)
            } else {
                String::new()
            }
        )?;
    }
    let u = r.unit.suffix();
    let (md, d_n, d_e, d_tvd) = (
        format!("md_{u}"),
        format!("d_n_{u}"),
        format!("d_e_{u}"),
        format!("d_tvd_{u}"),
    );
    let headers = [
        md.as_str(),
        "inc_a",
        "inc_b",
        "d_inc",
        "azi_a",
        "azi_b",
        "d_azi",
        "azi_tol",
        d_n.as_str(),
        d_e.as_str(),
        d_tvd.as_str(),
        "verdict",
    ];
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|row| {
            vec![
                crate::io::number::fixed(row.lengths[0], 2),
                crate::io::number::fixed(row.inclination_a_deg, 3),
                crate::io::number::fixed(row.inclination_b_deg, 3),
                crate::io::number::fixed(row.d_inclination_deg, 3),
                fmt_opt(row.azimuth_a_deg, 2),
                fmt_opt(row.azimuth_b_deg, 2),
                fmt_opt(row.d_azimuth_deg, 2),
                fmt_opt(row.azimuth_tol_deg, 1),
                crate::io::number::fixed(row.lengths[2], 3),
                crate::io::number::fixed(row.lengths[3], 3),
                crate::io::number::fixed(row.lengths[4], 3),
                if row.failed.is_empty() {
                    "pass".into()
                } else {
                    format!("FAIL {}", row.failed.join(","))
                },
            ]
        })
        .collect();
    write!(w, "{}", render_table(&headers, &cells))?;
    writeln!(
        w,
        "(angles in deg, differences B - A at A's depths, matching {} within {} m; azi_tol '-': near vertical, not compared)",
        s.matching, s.depth_tol_m
    )?;
    writeln!(
        w,
        "Tolerances: inclination {} deg; azimuth {} deg at inclination >= {} deg, {} deg below; at least {} stations",
        t.inclination_deg, t.azimuth_deg, t.low_inclination_deg, t.azimuth_low_deg, t.min_stations
    )?;
    writeln!(
        w,
        "Compared {} stations ({} for azimuth; {} of A without a common depth in B): {} fail inclination, {} fail azimuth",
        s.compared, s.azimuth_compared, s.unmatched, s.failed_inclination, s.failed_azimuth
    )?;
    let k = 1.0 / r.unit.metres();
    let at = |x: Option<(f64, f64)>, unit: &str, digits: usize| {
        x.map_or("-".to_string(), |(md, v)| {
            format!("{v:.digits$} {unit} at MD {:.2} {u}", md * k)
        })
    };
    writeln!(
        w,
        "Largest differences: inclination {}; azimuth {}; horizontal {}; TVD {}",
        at(largest(r.c, |s| Some(s.d_inclination_rad.to_degrees())), "deg", 3),
        at(largest(r.c, |s| s.d_azimuth_rad.map(f64::to_degrees)), "deg", 2),
        at(largest(r.c, |s| Some(s.d_horizontal_m() * k)), u, 3),
        at(largest(r.c, |s| Some(s.d_tvd_m * k)), u, 3),
    )?;
    writeln!(w, "Verdict: {}", s.verdict.name().to_uppercase())?;
    Ok(())
}
