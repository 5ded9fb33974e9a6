//! `gyrosurvey budget` per station (`--stations FILE` or a raw `LOG`), `--sweep` and
//! `--write-model` (docs/BUDGET.md).
//!
//! The sensor specification is `--sensor` (default: the built-in MEMS probe); `--allan
//! RESULT.json` (an `allan --format json` result of the gyro) replaces its gyro noise by the
//! deviation at tau, interpolated log-log. Tau: `--tau`, else the sensor file's, else the
//! log's `tau_s`, else 40 s.
//!
//! Output keys (docs/CLI.md): `sigma_azimuth_deg`, `sigma_inclination_deg`, `sigma_heading_deg`
//! (a vertical station's gyro answer), and per source `<source>_azimuth_deg`,
//! `<source>_inclination_deg` (at a vertical station the `_azimuth_deg` shares split the
//! heading's sigma). 1 sigma, degrees.

use super::Args;
use crate::cmd::compass::{load_stations, site_of, SolveArgs};
use crate::cmd::Format;
use crate::core::budget::model::ModelSpec;
use crate::core::budget::probe_model::point_model;
use crate::core::budget::station::{
    measured_station_budget, station_budget, sweep, BudgetOptions, StationAttitude, StationBudget, SweepPoint,
    TOOLFACES,
};
use crate::core::compass::sigma::Source;
use crate::core::compass::Method;
use crate::core::earth::Site;
use crate::core::sensor::{Acquisition, SensorSpec};
use crate::error::{DataError, Location};
use crate::io::output::{emit, render_table, Guard};
use crate::io::sensor_file::{read_sensor_file, SensorFile};
use crate::units::{dph_to_rps, rps_to_dph, wrap_360};
use anyhow::{bail, Context, Result};
use serde::Deserialize;
use serde_json::{json, Value};
use std::io::Write;
use std::path::Path;

/// The default base point of `--sweep`, deg: a typical deviated station.
const SWEEP_BASE_INCLINATION_DEG: f64 = 30.0;
const SWEEP_BASE_AZIMUTH_DEG: f64 = 45.0;
/// The default latitude of `--sweep`, deg (the paper's laboratory).
const SWEEP_BASE_LATITUDE_DEG: f64 = 60.0;

/// Where the gyro noise of the budget came from.
#[derive(Debug, Clone, PartialEq)]
enum GyroNoise {
    /// The specification's ARW and bias instability at tau.
    Spec,
    /// An Allan deviation interpolated at tau.
    Allan(AllanAtTau),
}

/// The Allan deviation of a gyro at one averaging time.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanAtTau {
    pub file: String,
    pub kind: String,
    pub column: String,
    pub tau_s: f64,
    /// The deviation at tau, rad/s.
    pub dev_rps: f64,
    /// The two points it was interpolated between (the same twice for an exact tau), s.
    pub between_s: (f64, f64),
}

/// What a budget is computed with: the specification, the timing, the method.
struct Setup {
    opts: BudgetOptions,
    noise: GyroNoise,
}

/// Parses `--method`.
fn method_of(args: &Args) -> Result<Method> {
    Method::from_name(&args.method).with_context(|| {
        let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        format!(
            "--method `{}` is not a method (one of: {})",
            args.method,
            names.join(", ")
        )
    })
}

/// The sensor, timing and method of a budget. `log_tau_s`: the input's own `tau_s`.
fn setup(args: &Args, log_tau_s: Option<f64>) -> Result<Setup> {
    let file = match &args.sensor {
        Some(p) => read_sensor_file(p)?,
        None => SensorFile::default(),
    };
    let mut spec = file.spec();
    let tau_s = args
        .tau
        .or(file.tau_s)
        .or(log_tau_s)
        .unwrap_or(crate::core::sensor::DEFAULT_TAU_S);
    if !(tau_s.is_finite() && tau_s > 0.0) {
        bail!("--tau {tau_s}: the averaging time must be a finite number of seconds > 0");
    }
    let acquisition = Acquisition {
        tau_s,
        ..file.acquisition()
    };
    let noise = match &args.allan {
        Some(p) => {
            let a = read_allan_at(p, tau_s)?;
            // The error of each averaged reading is the Allan deviation at tau (docs/METHOD.md
            // section 7): all white at tau, so a position of another length scales as 1/sqrt(tau).
            spec.gyro_arw_rprs = a.dev_rps * tau_s.sqrt();
            spec.gyro_bias_instability_rps = 0.0;
            GyroNoise::Allan(a)
        }
        None => GyroNoise::Spec,
    };
    Ok(Setup {
        opts: BudgetOptions {
            method: method_of(args)?,
            spec,
            acquisition,
            ..BudgetOptions::default()
        },
        noise,
    })
}

/// The parts of an `allan --format json` result the budget reads.
#[derive(Debug, Deserialize)]
struct AllanDoc {
    column: String,
    kind: String,
    #[serde(default)]
    data: Option<String>,
    points: Vec<AllanPoint>,
}

#[derive(Debug, Deserialize)]
struct AllanPoint {
    tau_s: f64,
    dev: Option<f64>,
}

/// Radians per second in one unit of a rate column, from its name's suffix.
fn rps_per_unit(column: &str) -> Option<f64> {
    if column.ends_with("_dph") {
        Some(dph_to_rps(1.0))
    } else if column.ends_with("_dps") {
        Some(1f64.to_radians())
    } else if column.ends_with("_rps") {
        Some(1.0)
    } else {
        None
    }
}

/// Reads an Allan result and interpolates its deviation at `tau_s` (log-log between the
/// neighbouring points).
pub fn read_allan_at(path: &Path, tau_s: f64) -> Result<AllanAtTau, DataError> {
    let file = path.display().to_string();
    let text = crate::io::text::read_small(path, "an Allan result")?;
    let doc: AllanDoc = serde_json::from_str(&text).map_err(|e| {
        DataError::format(
            Location::cell(&file, e.line() as u64, e.column(), ""),
            format!("allan result: {e}"),
        )
    })?;
    let bad = |value: String, why: &str| DataError::value(Location::file(&file), value, why);
    if !matches!(doc.kind.as_str(), "adev" | "oadev" | "totdev") {
        return Err(bad(
            format!("kind = {}", doc.kind),
            "the gyro noise needs an Allan deviation (adev, oadev or totdev)",
        ));
    }
    if doc.data.as_deref().is_some_and(|d| d != "rate") {
        return Err(bad(
            format!("data = {}", doc.data.unwrap_or_default()),
            "the gyro noise needs the deviation of a rate",
        ));
    }
    let k = rps_per_unit(&doc.column).ok_or_else(|| {
        bad(
            format!("column = {}", doc.column),
            "not a rate column with a unit (_dph, _dps or _rps)",
        )
    })?;
    let mut pts = Vec::with_capacity(doc.points.len());
    for (i, p) in doc.points.iter().enumerate() {
        if !(p.tau_s.is_finite() && p.tau_s > 0.0) {
            return Err(bad(
                format!("points[{i}].tau_s = {}", crate::error::Short(p.tau_s)),
                "must be a number > 0",
            ));
        }
        match p.dev {
            Some(d) if d.is_finite() && d > 0.0 => pts.push((p.tau_s, d)),
            // An unresolved point (too few samples) carries no value: skipped.
            None => {}
            Some(d) => {
                return Err(bad(
                    format!("points[{i}].dev = {}", crate::error::Short(d)),
                    "must be a number > 0",
                ))
            }
        }
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (lo, hi) = match (pts.first(), pts.last()) {
        (Some(a), Some(b)) => (a.0, b.0),
        _ => return Err(bad("points = []".into(), "no deviation to take the gyro noise from")),
    };
    let Some(j) = pts.iter().position(|p| p.0 >= tau_s).filter(|_| tau_s >= lo) else {
        return Err(bad(
            format!("tau {tau_s} s"),
            &format!(
                "outside the result's taus [{}, {}] s: give --tau within them",
                crate::error::Short(lo),
                crate::error::Short(hi)
            ),
        ));
    };
    let (t1, d1) = pts[j];
    let (t0, d0) = if t1 == tau_s { pts[j] } else { pts[j - 1] };
    let dev = if t1 == t0 {
        d1
    } else {
        let u = (tau_s / t0).ln() / (t1 / t0).ln();
        (d0.ln() + u * (d1 / d0).ln()).exp()
    };
    Ok(AllanAtTau {
        file,
        kind: doc.kind,
        column: doc.column,
        tau_s,
        dev_rps: dev * k,
        between_s: (t0, t1),
    })
}

/// One line describing the gyro noise used.
fn noise_line(setup: &Setup) -> String {
    let tau = setup.opts.acquisition.tau_s;
    let s = rps_to_dph(setup.opts.spec.gyro_position_sigma_rps(tau));
    match &setup.noise {
        GyroNoise::Spec => format!("gyro noise at tau {tau} s: {s:.4} deg/h (sensor specification)"),
        GyroNoise::Allan(a) => format!(
            "gyro noise at tau {tau} s: {s:.4} deg/h ({} of {} in {}, log-log between {} and {} s)",
            a.kind, a.column, a.file, a.between_s.0, a.between_s.1
        ),
    }
}

fn noise_json(setup: &Setup) -> Value {
    let tau = setup.opts.acquisition.tau_s;
    let mut v = json!({
        "tau_s": tau,
        "sigma_dph": rps_to_dph(setup.opts.spec.gyro_position_sigma_rps(tau)),
        "from": "sensor",
    });
    if let GyroNoise::Allan(a) = &setup.noise {
        v["from"] = json!("allan");
        v["allan"] = json!({"file": a.file, "kind": a.kind, "column": a.column,
                            "tau_low_s": a.between_s.0, "tau_high_s": a.between_s.1});
    }
    v
}

/// An ordered row of named cells (CSV and JSON keep the order).
type Row = Vec<(String, Value)>;

fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// The sigma cells of a budget: totals, then each source's azimuth and inclination share.
fn budget_cells(b: Option<&StationBudget>) -> Row {
    let deg = |f: &dyn Fn(&StationBudget) -> f64| b.map_or(Value::Null, |b| num(f(b).to_degrees()));
    // The gyro's answer of a vertical station is its heading.
    let answer = |b: &StationBudget, s: crate::core::compass::sigma::Sigmas| {
        if b.vertical {
            s.heading_rad
        } else {
            s.azimuth_rad
        }
    };
    let mut row: Row = vec![
        ("vertical".into(), b.map_or(Value::Null, |b| json!(b.vertical))),
        (
            "sigma_azimuth_deg".into(),
            match b {
                Some(b) if !b.vertical => num(b.total().azimuth_rad.to_degrees()),
                _ => Value::Null,
            },
        ),
        ("sigma_inclination_deg".into(), deg(&|b| b.total().inclination_rad)),
        (
            "sigma_heading_deg".into(),
            match b {
                Some(b) if b.vertical => num(b.total().heading_rad.to_degrees()),
                _ => Value::Null,
            },
        ),
    ];
    for s in Source::ALL {
        row.push((format!("{}_azimuth_deg", s.name()), deg(&|b| answer(b, b.of(s)))));
        row.push((
            format!("{}_inclination_deg", s.name()),
            deg(&|b| b.of(s).inclination_rad),
        ));
    }
    row
}

/// Writes rows as CSV (header from the first row's names).
fn write_csv(w: &mut dyn Write, rows: &[Row]) -> Result<()> {
    let mut out = csv::Writer::from_writer(w);
    if let Some(first) = rows.first() {
        out.write_record(first.iter().map(|(k, _)| k.as_str()))?;
    }
    for r in rows {
        out.write_record(r.iter().map(|(_, v)| match v {
            Value::Null => String::new(),
            Value::String(s) => s.clone(),
            other => other.to_string(),
        }))?;
    }
    out.flush()?;
    Ok(())
}

/// A JSON object of a row, keys in order.
fn row_json(r: &Row) -> String {
    let cells: Vec<String> = r
        .iter()
        .map(|(k, v)| format!("{}: {v}", Value::String(k.clone())))
        .collect();
    format!("{{{}}}", cells.join(", "))
}

/// Writes `{head..., "<list>": [rows]}`, one row a line.
fn write_json(w: &mut dyn Write, head: &Value, list: &str, rows: &[Row]) -> Result<()> {
    writeln!(w, "{{")?;
    if let Value::Object(map) = head {
        for (k, v) in map {
            writeln!(w, "  {}: {},", Value::String(k.clone()), v)?;
        }
    }
    writeln!(w, "  {}: [", Value::String(list.into()))?;
    for (i, r) in rows.iter().enumerate() {
        writeln!(w, "    {}{}", row_json(r), if i + 1 < rows.len() { "," } else { "" })?;
    }
    writeln!(w, "  ]\n}}")?;
    Ok(())
}

/// Shares below this are rounding, not error, deg.
const ZERO_DEG: f64 = 1e-9;

/// A number for people: three significant digits, `-` where absent, `inf` where unbounded.
fn sig3(v: &Value) -> String {
    match v.as_f64() {
        None if v.is_string() => v.as_str().unwrap_or("").to_string(),
        None => "-".into(),
        Some(x) if x.abs() < ZERO_DEG => "0".into(),
        Some(x) => {
            let digits = (2 - x.abs().log10().floor() as i32).clamp(0, 9) as usize;
            format!("{x:.digits$}")
        }
    }
}

fn cell<'a>(r: &'a Row, key: &str) -> &'a Value {
    r.iter().find(|(k, _)| k == key).map_or(&Value::Null, |(_, v)| v)
}

/// The table form: the leading columns `lead`, then the sources' shares of the azimuth and
/// of the inclination in two blocks; sources that are zero everywhere are named below.
fn write_table(w: &mut dyn Write, rows: &[Row], lead: &[(&str, &str)]) -> Result<()> {
    let zero = |key: &str| {
        rows.iter()
            .all(|r| cell(r, key).as_f64().map_or(true, |x| x.abs() < ZERO_DEG))
    };
    for (angle, total, title) in [
        (
            "azimuth",
            "sigma_azimuth_deg",
            "azimuth (a vertical station: its heading, H), deg",
        ),
        ("inclination", "sigma_inclination_deg", "inclination, deg"),
    ] {
        let sources: Vec<Source> = Source::ALL
            .into_iter()
            .filter(|s| !zero(&format!("{}_{angle}_deg", s.name())))
            .collect();
        let mut headers: Vec<&str> = lead.iter().map(|(h, _)| *h).collect();
        headers.push("sigma");
        headers.extend(sources.iter().map(|s| s.name()));
        let cells: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                let mut c: Vec<String> = lead
                    .iter()
                    .map(|(_, k)| match cell(r, k) {
                        Value::Null => "-".into(),
                        Value::String(s) => s.clone(),
                        Value::Number(n) if n.is_u64() => n.to_string(),
                        Value::Number(n) => format!("{:.2}", n.as_f64().unwrap_or(f64::NAN)),
                        v => v.to_string(),
                    })
                    .collect();
                let sigma = match (angle, cell(r, total)) {
                    ("azimuth", Value::Null) if !cell(r, "sigma_heading_deg").is_null() => {
                        format!("H{}", sig3(cell(r, "sigma_heading_deg")))
                    }
                    (_, v) => sig3(v),
                };
                c.push(sigma);
                c.extend(
                    sources
                        .iter()
                        .map(|s| sig3(cell(r, &format!("{}_{angle}_deg", s.name())))),
                );
                c
            })
            .collect();
        writeln!(w, "\n1-sigma {title}, by source:")?;
        write!(w, "{}", render_table(&headers, &cells))?;
    }
    // A source is named as zero where both its shares are zero everywhere.
    let unused: Vec<&str> = Source::ALL
        .into_iter()
        .filter(|s| zero(&format!("{}_azimuth_deg", s.name())) && zero(&format!("{}_inclination_deg", s.name())))
        .map(|s| s.name())
        .collect();
    if !unused.is_empty() {
        writeln!(w, "zero everywhere: {}", unused.join(", "))?;
    }
    writeln!(w, "(-: undefined or unbounded; 1 sigma, propagated through the method)")?;
    Ok(())
}

fn toolface_note(any_unknown: bool) -> String {
    if any_unknown {
        format!(" (toolface unknown: RMS over {TOOLFACES} toolfaces)")
    } else {
        String::new()
    }
}

/// `budget --stations FILE` or `budget LOG`: the per-station budget.
pub fn run(args: &Args, guard: &mut Guard, answer: super::Answer) -> Result<()> {
    let (file, site, setup, rows, unit) = match (&args.log, &args.stations) {
        (Some(_), Some(_)) => bail!("budget: give a raw LOG or --stations FILE, not both"),
        (None, None) => bail!(
            "budget: nothing to budget: give a raw LOG, --stations FILE (add --model for the covariance), --sweep or --write-model"
        ),
        (Some(log), None) => from_log(args, log, guard)?,
        (None, Some(st)) => from_stations(args, st)?,
    };
    let method = setup.opts.method.name();
    let head = json!({"file": file, "latitude_deg": site.latitude_rad.to_degrees(), "method": method,
                      "gyro_noise": noise_json(&setup)});
    emit(args.common.output.as_deref(), |w| match args.common.format {
        Format::Json => write_json(w, &head, "stations", &rows),
        Format::Csv => write_csv(w, &rows),
        Format::Table => {
            let unknown = rows.iter().any(|r| cell(r, "toolface_deg").is_null());
            writeln!(
                w,
                "{file}: {} stations, method {method}, latitude {:.4} deg{}",
                rows.len(),
                site.latitude_rad.to_degrees(),
                toolface_note(unknown)
            )?;
            writeln!(w, "{}", noise_line(&setup))?;
            let md = format!("md_{unit}");
            write_table(
                w,
                &rows,
                &[
                    ("stn", "station"),
                    (&md, &md),
                    ("inc_deg", "inclination_deg"),
                    ("azi_deg", "azimuth_deg"),
                ],
            )
        }
    })?;
    super::keep_answer(answer, |w| write_json(w, &head, "stations", &rows))
}

type Budgeted = (String, Site, Setup, Vec<Row>, &'static str);

/// The well of a stations file: md, inclination, azimuth, and the toolface where given.
fn from_stations(args: &Args, path: &Path) -> Result<Budgeted> {
    use rayon::prelude::*;
    let name = path.display().to_string();
    let f = crate::io::text::open(path).with_context(|| format!("cannot open {name}"))?;
    let table = crate::io::stations_file::read_stations(f, &name)?;
    let site = site_of(&table.metadata, args.common.latitude, &name)?;
    let setup = setup(args, table.metadata.get_f64("tau_s", &name)?)?;
    let unit = table.unit;
    let md_key = format!("md_{}", unit.suffix());
    let rows = table
        .rows
        .par_iter()
        .enumerate()
        .map(|(i, r)| {
            let att = StationAttitude {
                inclination_rad: r.inclination_rad,
                azimuth_rad: r.azimuth_rad,
                toolface_rad: r.toolface_rad,
            };
            let b = station_budget(&att, &site, &setup.opts);
            let mut row: Row = vec![
                ("station".into(), json!(i + 1)),
                (md_key.clone(), num(r.md_m / unit.metres())),
                ("inclination_deg".into(), num(r.inclination_rad.to_degrees())),
                ("azimuth_deg".into(), num(wrap_360(r.azimuth_rad.to_degrees()))),
                (
                    "toolface_deg".into(),
                    r.toolface_rad.map_or(Value::Null, |t| num(wrap_360(t.to_degrees()))),
                ),
            ];
            row.extend(budget_cells(b.as_ref()));
            row
        })
        .collect();
    Ok((name, site, setup, rows, unit.suffix()))
}

/// A raw log (or a position summary): read and calibrated as `compass` does, each station
/// solved by the method and budgeted at its own positions (the total is the compass's
/// sigma when the gyro noise is the specification's). `guard` learns the calibration the
/// log's metadata names and is checked again before anything is written.
fn from_log(args: &Args, path: &Path, guard: &mut Guard) -> Result<Budgeted> {
    use rayon::prelude::*;
    let solve = SolveArgs {
        method: method_of(args)?,
        sensor: args.sensor.clone(),
        tau: args.tau,
        vertical_deg: BudgetOptions::default().vertical_rad.to_degrees(),
        qc_sigmas: 3.0,
        skip_bad_rows: false,
    };
    let loaded = load_stations(path, &solve, &args.common)?;
    crate::cmd::guard_metadata_calibration(guard, &loaded.applied, &loaded.file);
    guard.check()?;
    let site = site_of(&loaded.metadata, args.common.latitude, &loaded.file)?;
    let setup = setup(args, loaded.metadata.get_f64("tau_s", &loaded.file)?)?;
    let gyro_axis = loaded
        .calibration()
        .map_or_else(nalgebra::Vector3::x, |c| c.gyro_axis());
    let rows = loaded
        .stations
        .par_iter()
        .map(|st| {
            let solved = measured_station_budget(&st.positions, &site, &setup.opts, gyro_axis);
            let deg = |x: Option<f64>| x.map_or(Value::Null, |v| num(v.to_degrees()));
            let wrapped = |x: Option<f64>| x.map_or(Value::Null, |v| num(wrap_360(v.to_degrees())));
            let att = solved.as_ref().map(|s| s.0);
            let vertical = solved.as_ref().is_some_and(|s| s.1.vertical);
            let mut row: Row = vec![
                ("station".into(), json!(st.station)),
                ("md_m".into(), num(st.md_m)),
                ("inclination_deg".into(), deg(att.map(|a| a.inclination_rad))),
                (
                    "azimuth_deg".into(),
                    wrapped(att.filter(|_| !vertical).map(|a| a.azimuth_rad)),
                ),
                ("toolface_deg".into(), wrapped(att.and_then(|a| a.toolface_rad))),
            ];
            row.extend(budget_cells(solved.as_ref().map(|s| &s.1)));
            row
        })
        .collect();
    Ok((loaded.file.clone(), site, setup, rows, "m"))
}

/// `budget --sweep`: the budget against inclination, azimuth and latitude around a base point.
pub fn run_sweep(args: &Args) -> Result<()> {
    let setup = setup(args, None)?;
    let lat_deg = args.common.latitude.unwrap_or(SWEEP_BASE_LATITUDE_DEG);
    if !(-90.0..=90.0).contains(&lat_deg) {
        bail!("--latitude {lat_deg}: outside [-90, 90]");
    }
    let inc_deg = args.inclination_deg.unwrap_or(SWEEP_BASE_INCLINATION_DEG);
    if !(0.0..=180.0).contains(&inc_deg) {
        bail!("--inclination-deg {inc_deg}: outside [0, 180]");
    }
    let az_deg = args.azimuth_deg.unwrap_or(SWEEP_BASE_AZIMUTH_DEG);
    let tf_deg = args.toolface_deg;
    for (what, v) in [("--azimuth-deg", Some(az_deg)), ("--toolface-deg", tf_deg)] {
        if v.is_some_and(|x| !x.is_finite()) {
            bail!("{what}: not a finite number");
        }
    }
    let base = StationAttitude {
        inclination_rad: inc_deg.to_radians(),
        azimuth_rad: az_deg.to_radians(),
        toolface_rad: tf_deg.map(f64::to_radians),
    };
    let points = sweep(&base, lat_deg.to_radians(), &setup.opts);
    let rows: Vec<Row> = points.iter().map(sweep_row).collect();
    let method = setup.opts.method.name();
    emit(args.common.output.as_deref(), |w| match args.common.format {
        Format::Json => {
            let head = json!({"method": method, "gyro_noise": noise_json(&setup),
                              "base": {"inclination_deg": inc_deg, "azimuth_deg": az_deg,
                                       "toolface_deg": tf_deg, "latitude_deg": lat_deg}});
            write_json(w, &head, "points", &rows)
        }
        Format::Csv => write_csv(w, &rows),
        Format::Table => {
            writeln!(
                w,
                "sweep around inclination {inc_deg} deg, azimuth {az_deg} deg, latitude {lat_deg} deg, method {method}{}",
                match tf_deg {
                    Some(t) => format!(", toolface {t} deg"),
                    None => toolface_note(true),
                }
            )?;
            writeln!(w, "{}", noise_line(&setup))?;
            for axis in ["inclination", "azimuth", "latitude"] {
                let part: Vec<Row> = rows.iter().filter(|r| cell(r, "axis") == axis).cloned().collect();
                let key = format!("{axis}_deg");
                writeln!(w, "\nagainst {axis}:")?;
                write_table(w, &part, &[(&key, &key)])?;
            }
            Ok(())
        }
    })
}

fn sweep_row(p: &SweepPoint) -> Row {
    // The grid is in whole degrees: give them back without the radians' rounding.
    let d = |rad: f64| num((rad.to_degrees() * 1e9).round() / 1e9);
    let mut row: Row = vec![
        ("axis".into(), json!(p.axis.name())),
        ("inclination_deg".into(), d(p.attitude.inclination_rad)),
        ("azimuth_deg".into(), d(crate::units::wrap_2pi(p.attitude.azimuth_rad))),
        ("latitude_deg".into(), d(p.latitude_rad)),
        (
            "toolface_deg".into(),
            p.attitude
                .toolface_rad
                .map_or(Value::Null, |t| d(crate::units::wrap_2pi(t))),
        ),
    ];
    row.extend(budget_cells(p.budget.as_ref()));
    row
}

/// The probe's model as written by `--write-model`: [`point_model`] plus the sensor
/// specification it came from in its metadata.
pub fn probe_model_file(spec: &SensorSpec, acq: &Acquisition) -> ModelSpec {
    let mut m = point_model(spec, acq);
    m.metadata.insert(
        "sensor".into(),
        serde_json::to_value(SensorFile::from_spec(spec, acq)).unwrap_or(Value::Null),
    );
    m
}

/// Writes a model file as the SPE 90408 examples are laid out: metadata and parameters
/// indented, one term a line.
fn write_model_json(w: &mut dyn Write, model: &ModelSpec) -> Result<()> {
    let indent = |v: &Value| serde_json::to_string_pretty(v).map(|t| t.replace('\n', "\n  "));
    writeln!(w, "{{")?;
    writeln!(
        w,
        "  \"metadata\": {},",
        indent(&serde_json::to_value(&model.metadata)?)?
    )?;
    writeln!(
        w,
        "  \"parameters\": {},",
        indent(&serde_json::to_value(&model.parameters)?)?
    )?;
    writeln!(w, "  \"terms\": [")?;
    for (i, t) in model.terms.iter().enumerate() {
        let sep = if i + 1 < model.terms.len() { "," } else { "" };
        writeln!(w, "    {}{sep}", serde_json::to_string(t)?)?;
    }
    writeln!(w, "  ]\n}}")?;
    Ok(())
}

/// `budget --write-model FILE`: this probe's error model from `--sensor` (and `--allan`,
/// `--tau`), in the model-file form.
pub fn run_write_model(args: &Args) -> Result<()> {
    let Some(path) = args.write_model.as_deref() else {
        bail!("--write-model needs a file name");
    };
    if args.mode != "point" {
        bail!(
            "budget --write-model --mode {}: only the point-mode model is written here (point)",
            args.mode
        );
    }
    let setup = setup(args, None)?;
    let model = probe_model_file(&setup.opts.spec, &setup.opts.acquisition);
    emit(Some(path), |w| write_model_json(w, &model))?;
    super::super::note(
        args.common.quiet,
        format!(
            "{}: {} terms ({})",
            path.display(),
            model.terms.len(),
            noise_line(&setup)
        ),
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn allan_file(dir: &Path, body: &str) -> std::path::PathBuf {
        let p = dir.join("a.json");
        std::fs::write(&p, body).unwrap();
        p
    }

    #[test]
    fn allan_deviation_is_interpolated_log_log() {
        let dir = tempfile::tempdir().unwrap();
        // White noise: dev = 1 / sqrt(tau) deg/h, exact in log-log.
        let pts: Vec<String> = [1.0f64, 10.0, 100.0]
            .iter()
            .map(|t| format!("{{\"tau_s\": {t}, \"dev\": {}}}", 1.0 / t.sqrt()))
            .collect();
        let body = format!(
            "{{\"column\": \"gyro_dph\", \"kind\": \"oadev\", \"data\": \"rate\", \"points\": [{}]}}",
            pts.join(",")
        );
        let p = allan_file(dir.path(), &body);
        let a = read_allan_at(&p, 40.0).unwrap();
        assert!((rps_to_dph(a.dev_rps) - 1.0 / 40f64.sqrt()).abs() < 1e-12);
        assert_eq!(a.between_s, (10.0, 100.0));
        let exact = read_allan_at(&p, 10.0).unwrap();
        assert_eq!(exact.between_s, (10.0, 10.0));
        assert!(read_allan_at(&p, 400.0).unwrap_err().to_string().contains("outside"));
        assert!(read_allan_at(&p, 0.5).is_err());
    }

    #[test]
    fn allan_result_must_be_a_rate_deviation() {
        let dir = tempfile::tempdir().unwrap();
        for (body, says) in [
            (
                r#"{"column": "gyro_dph", "kind": "mdev", "points": [{"tau_s": 1, "dev": 1}]}"#,
                "kind",
            ),
            (
                r#"{"column": "y", "kind": "adev", "points": [{"tau_s": 1, "dev": 1}]}"#,
                "column",
            ),
            (r#"{"column": "gyro_dph", "kind": "adev", "points": []}"#, "points"),
            (
                r#"{"column": "gyro_dph", "kind": "adev", "points": [{"tau_s": -1, "dev": 1}]}"#,
                "tau_s",
            ),
            (
                r#"{"column": "gyro_dph", "kind": "adev", "data": "phase", "points": [{"tau_s": 1, "dev": 1}]}"#,
                "phase",
            ),
            (
                r#"{"column": "gyro_dph", "kind": "adev", "points": [{"tau_s": 1, "dev": 1}"#,
                "line 1",
            ),
        ] {
            let p = allan_file(dir.path(), body);
            let e = read_allan_at(&p, 1.0).unwrap_err().to_string();
            assert!(e.contains("a.json") && e.contains(says), "{body}: {e}");
        }
    }
}
