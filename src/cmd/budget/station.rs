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

use super::units;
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
use crate::io::meta::Metadata;
use crate::io::output::{emit, render_table, Guard};
use crate::io::sensor_file::{read_sensor_file, SensorFile};
use crate::io::stations_file::LengthUnit;
use crate::units::{dph_to_rps, rps_to_dph, wrap_360};
use anyhow::{bail, Context, Result};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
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

/// `gyro_noise` of the JSON forms: the gyro sigma of one position at `tau_s`, and where
/// it came from.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct GyroNoiseDoc {
    pub tau_s: f64,
    /// 1 sigma, deg/h.
    pub sigma_dph: f64,
    /// `sensor` (the specification) or `allan` (an Allan deviation at tau).
    pub from: &'static str,
    /// `from` = `allan`: the result it was interpolated from (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub allan: Option<AllanSourceDoc>,
}

/// The Allan result a budget's gyro noise came from.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct AllanSourceDoc {
    pub file: String,
    pub kind: String,
    pub column: String,
    /// The taus the deviation was interpolated between (log-log), s.
    pub tau_low_s: f64,
    pub tau_high_s: f64,
}

fn noise_json(setup: &Setup) -> GyroNoiseDoc {
    let tau = setup.opts.acquisition.tau_s;
    let allan = match &setup.noise {
        GyroNoise::Spec => None,
        GyroNoise::Allan(a) => Some(AllanSourceDoc {
            file: a.file.clone(),
            kind: a.kind.clone(),
            column: a.column.clone(),
            tau_low_s: a.between_s.0,
            tau_high_s: a.between_s.1,
        }),
    };
    GyroNoiseDoc {
        tau_s: tau,
        sigma_dph: rps_to_dph(setup.opts.spec.gyro_position_sigma_rps(tau)),
        from: if allan.is_some() { "allan" } else { "sensor" },
        allan,
    }
}

/// Each source's share of the azimuth (a vertical station: of the heading) and of the
/// inclination, deg, 1 sigma, in the order of [`Source::ALL`]; written as the keys
/// `<source>_azimuth_deg`, `<source>_inclination_deg` (null where the station has no
/// budget).
#[derive(Debug, Clone, PartialEq)]
pub struct BySource(Vec<(Option<f64>, Option<f64>)>);

impl BySource {
    /// The key names, in order.
    fn names() -> Vec<String> {
        Source::ALL
            .iter()
            .flat_map(|s| {
                [
                    format!("{}_azimuth_deg", s.name()),
                    format!("{}_inclination_deg", s.name()),
                ]
            })
            .collect()
    }

    fn values(&self) -> impl Iterator<Item = Option<f64>> + '_ {
        self.0.iter().flat_map(|(a, i)| [*a, *i])
    }

    /// Source `s`'s share of `angle` (`azimuth` or `inclination`).
    fn share(&self, s: Source, angle: &str) -> Option<f64> {
        let k = Source::ALL.iter().position(|x| *x == s)?;
        let (a, i) = self.0.get(k)?;
        if angle == "azimuth" {
            *a
        } else {
            *i
        }
    }
}

impl Serialize for BySource {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = ser.serialize_map(Some(2 * self.0.len()))?;
        for (k, v) in Self::names().iter().zip(self.values()) {
            m.serialize_entry(k, &v)?;
        }
        m.end()
    }
}

impl JsonSchema for BySource {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "BySource".into()
    }

    /// The keys of [`Source::ALL`], each a number or null, all present.
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let names = Self::names();
        let properties: serde_json::Map<String, Value> = names
            .iter()
            .map(|k| (k.clone(), json!({"type": ["number", "null"], "format": "double"})))
            .collect();
        schemars::json_schema!({"type": "object", "properties": properties, "required": names})
    }
}

/// The sigmas of one station's budget (1 sigma, deg, propagated through the method): the
/// totals, then each source's share. All null where the station has no budget.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Sigmas {
    /// Whether the station is vertical (its azimuth is undefined: the gyro gives the
    /// frame's heading).
    pub vertical: Option<bool>,
    /// Null at a vertical station, or where the azimuth is unbounded.
    pub sigma_azimuth_deg: Option<f64>,
    pub sigma_inclination_deg: Option<f64>,
    /// A vertical station's heading; null elsewhere.
    pub sigma_heading_deg: Option<f64>,
    /// `<source>_azimuth_deg`, `<source>_inclination_deg` for each source.
    #[serde(flatten)]
    pub by_source: BySource,
}

impl Sigmas {
    fn names() -> Vec<String> {
        let mut v: Vec<String> = [
            "vertical",
            "sigma_azimuth_deg",
            "sigma_inclination_deg",
            "sigma_heading_deg",
        ]
        .map(String::from)
        .to_vec();
        v.extend(BySource::names());
        v
    }

    fn csv_cells(&self) -> Vec<String> {
        let mut v = vec![self.vertical.map_or(String::new(), |b| b.to_string())];
        v.extend(
            [
                self.sigma_azimuth_deg,
                self.sigma_inclination_deg,
                self.sigma_heading_deg,
            ]
            .into_iter()
            .chain(self.by_source.values())
            .map(units::csv_cell),
        );
        v
    }
}

/// The sigmas of a budget: totals, then each source's azimuth and inclination share.
fn budget_cells(b: Option<&StationBudget>) -> Sigmas {
    let deg = |x: f64| units::finite(x.to_degrees());
    // The gyro's answer of a vertical station is its heading.
    let answer = |b: &StationBudget, s: crate::core::compass::sigma::Sigmas| {
        if b.vertical {
            s.heading_rad
        } else {
            s.azimuth_rad
        }
    };
    let by_source = BySource(
        Source::ALL
            .iter()
            .map(|s| match b {
                Some(b) => (deg(answer(b, b.of(*s))), deg(b.of(*s).inclination_rad)),
                None => (None, None),
            })
            .collect(),
    );
    Sigmas {
        vertical: b.map(|b| b.vertical),
        sigma_azimuth_deg: b.filter(|b| !b.vertical).and_then(|b| deg(b.total().azimuth_rad)),
        sigma_inclination_deg: b.and_then(|b| deg(b.total().inclination_rad)),
        sigma_heading_deg: b.filter(|b| b.vertical).and_then(|b| deg(b.total().heading_rad)),
        by_source,
    }
}

units::unit_row! {
    /// One station of the per-station budget (docs/BUDGET.md): its depth (in the output's
    /// unit) and direction, deg (the toolface null where unknown: the budget is then the
    /// RMS over toolface), and its sigmas.
    pub enum StationRow { StationRowM, StationRowFt } {
        station: usize,
        md as "md_m" | "md_ft": f64,
        inclination_deg: Option<f64>,
        azimuth_deg: Option<f64>,
        toolface_deg: Option<f64>,
        #[serde(flatten)]
        sigmas: Sigmas,
    }
}

/// `budget --stations FILE` or `budget LOG` `--format json`
/// (docs/schema/budget-station.schema.json).
#[derive(Debug, Serialize, JsonSchema)]
pub struct StationDoc {
    /// The input as named on the command line.
    pub file: String,
    pub latitude_deg: f64,
    /// The compassing method budgeted: `paper`, `closed`, `lsq`.
    pub method: &'static str,
    /// The north the azimuths refer to: always `true` (the error models take true azimuths).
    pub north_reference: &'static str,
    pub gyro_noise: GyroNoiseDoc,
    pub stations: Vec<StationRow>,
}

/// One point of `--sweep`: which axis it lies on, its attitude and latitude, deg (whole
/// degrees of the grid), and its sigmas.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct SweepRow {
    /// `inclination`, `azimuth` or `latitude`.
    pub axis: &'static str,
    pub inclination_deg: f64,
    pub azimuth_deg: f64,
    pub latitude_deg: f64,
    /// Null: unknown, the RMS over toolface.
    pub toolface_deg: Option<f64>,
    #[serde(flatten)]
    pub sigmas: Sigmas,
}

/// The base point of a sweep, deg.
#[derive(Debug, Serialize, JsonSchema)]
pub struct SweepBase {
    pub inclination_deg: f64,
    pub azimuth_deg: f64,
    /// Null: unknown, the RMS over toolface.
    pub toolface_deg: Option<f64>,
    pub latitude_deg: f64,
}

/// `budget --sweep --format json` (docs/schema/budget-sweep.schema.json).
#[derive(Debug, Serialize, JsonSchema)]
pub struct SweepDoc {
    pub method: &'static str,
    pub gyro_noise: GyroNoiseDoc,
    pub base: SweepBase,
    pub points: Vec<SweepRow>,
}

/// A table's leading cell: 2 decimals, `-` where absent.
fn lead_cell(x: Option<f64>) -> String {
    crate::io::output::fmt_opt(x, 2)
}

/// Writes a CSV: `meta` (None: no block), the header `lead` + the sigma names, and per
/// row its leading cells and its sigmas.
fn write_csv(w: &mut dyn Write, meta: Option<&Metadata>, lead: &[&str], rows: &[(Vec<String>, &Sigmas)]) -> Result<()> {
    if let Some(m) = meta {
        m.write_to(w)?;
    }
    let mut out = csv::Writer::from_writer(w);
    let mut header: Vec<String> = lead.iter().map(|s| s.to_string()).collect();
    header.extend(Sigmas::names());
    out.write_record(&header)?;
    for (cells, sigmas) in rows {
        out.write_record(cells.iter().cloned().chain(sigmas.csv_cells()))?;
    }
    out.flush()?;
    Ok(())
}

/// Shares below this are rounding, not error, deg.
const ZERO_DEG: f64 = 1e-9;

/// A number for people: three significant digits, `-` where absent, no negative zero.
fn sig3(v: Option<f64>) -> String {
    match v {
        None => "-".into(),
        Some(x) if x.abs() < ZERO_DEG => "0".into(),
        Some(x) => {
            let digits = (2 - x.abs().log10().floor() as i32).clamp(0, 9) as usize;
            crate::io::number::fixed(x, digits)
        }
    }
}

/// The table form: the leading columns (`headers`, each row's cells), then the sources'
/// shares of the azimuth and of the inclination in two blocks; sources that are zero
/// everywhere are named below.
fn write_table(w: &mut dyn Write, headers: &[&str], rows: &[(Vec<String>, &Sigmas)]) -> Result<()> {
    let zero = |s: Source, angle: &str| {
        rows.iter()
            .all(|(_, r)| r.by_source.share(s, angle).map_or(true, |x| x.abs() < ZERO_DEG))
    };
    for (angle, title) in [
        ("azimuth", "azimuth (a vertical station: its heading, H), deg"),
        ("inclination", "inclination, deg"),
    ] {
        let sources: Vec<Source> = Source::ALL.into_iter().filter(|s| !zero(*s, angle)).collect();
        let mut h: Vec<&str> = headers.to_vec();
        h.push("sigma");
        h.extend(sources.iter().map(|s| s.name()));
        let cells: Vec<Vec<String>> = rows
            .iter()
            .map(|(lead, r)| {
                let mut c = lead.clone();
                c.push(match (angle, r.sigma_azimuth_deg, r.sigma_heading_deg) {
                    ("azimuth", None, Some(h)) => format!("H{}", sig3(Some(h))),
                    ("azimuth", a, _) => sig3(a),
                    _ => sig3(r.sigma_inclination_deg),
                });
                c.extend(sources.iter().map(|s| sig3(r.by_source.share(*s, angle))));
                c
            })
            .collect();
        writeln!(w, "\n1-sigma {title}, by source:")?;
        write!(w, "{}", render_table(&h, &cells))?;
    }
    // A source is named as zero where both its shares are zero everywhere.
    let unused: Vec<&str> = Source::ALL
        .into_iter()
        .filter(|s| zero(*s, "azimuth") && zero(*s, "inclination"))
        .map(|s| s.name())
        .collect();
    if !unused.is_empty() {
        writeln!(w, "zero everywhere: {}", unused.join(", "))?;
    }
    writeln!(
        w,
        "(-: undefined or unbounded; 1 sigma, propagated through the method; rounded to 3 \
         significant digits, --format json: full precision)"
    )?;
    Ok(())
}

fn toolface_note(any_unknown: bool) -> String {
    if any_unknown {
        format!(" (toolface unknown: RMS over {TOOLFACES} toolfaces)")
    } else {
        String::new()
    }
}

/// What the per-station form computed: the input, its metadata, the latitude used (deg, as
/// given), the setup, the rows (lengths in `unit`).
struct Budgeted {
    file: String,
    metadata: Metadata,
    latitude_deg: f64,
    setup: Setup,
    rows: Vec<StationRowM>,
    unit: LengthUnit,
}

impl Budgeted {
    fn document(&self) -> StationDoc {
        StationDoc {
            file: self.file.clone(),
            latitude_deg: self.latitude_deg,
            method: self.setup.opts.method.name(),
            north_reference: "true",
            gyro_noise: noise_json(&self.setup),
            stations: self
                .rows
                .iter()
                .map(|r| StationRow::new(self.unit, r.clone()))
                .collect(),
        }
    }
}

/// The latitude a site was made at, deg, as given (`--latitude`, else the input's
/// `latitude_deg`): the number written, not its radians' degrees.
fn given_latitude_deg(flag: Option<f64>, meta: &Metadata, file: &str, site: &Site) -> Result<f64> {
    Ok(match flag {
        Some(l) => l,
        None => meta
            .latitude_deg(file)?
            .unwrap_or_else(|| site.latitude_rad.to_degrees()),
    })
}

/// `budget --stations FILE` or `budget LOG`: the per-station budget.
pub fn run(args: &Args, guard: &mut Guard, answer: super::Answer) -> Result<()> {
    let b = match (&args.log, &args.stations) {
        (Some(_), Some(_)) => bail!("budget: give a raw LOG or --stations FILE, not both"),
        (None, None) => bail!(
            "budget: nothing to budget: give a raw LOG, --stations FILE (add --model for the covariance), --sweep or --write-model"
        ),
        (Some(log), None) => from_log(args, log, guard)?,
        (None, Some(st)) => from_stations(args, st)?,
    };
    let method = b.setup.opts.method.name();
    let md = format!("md_{}", b.unit.suffix());
    let lead = |r: &StationRowM| {
        vec![
            r.station.to_string(),
            crate::io::number::plain(r.md),
            units::csv_cell(r.inclination_deg),
            units::csv_cell(r.azimuth_deg),
            units::csv_cell(r.toolface_deg),
        ]
    };
    emit(args.common.output.as_deref(), |w| match args.common.format {
        Format::Json => Ok(crate::io::json::write(w, &b.document())?),
        Format::Csv => {
            let meta = units::csv_metadata(&b.metadata, b.latitude_deg, b.unit, None);
            let rows: Vec<(Vec<String>, &Sigmas)> = b.rows.iter().map(|r| (lead(r), &r.sigmas)).collect();
            write_csv(
                w,
                Some(&meta),
                &["station", md.as_str(), "inclination_deg", "azimuth_deg", "toolface_deg"],
                &rows,
            )
        }
        Format::Table => {
            let unknown = b.rows.iter().any(|r| r.toolface_deg.is_none());
            writeln!(
                w,
                "{}: {} stations, method {method}, latitude {:.4} deg{}",
                b.file,
                b.rows.len(),
                b.latitude_deg,
                toolface_note(unknown)
            )?;
            writeln!(w, "{}", noise_line(&b.setup))?;
            let rows: Vec<(Vec<String>, &Sigmas)> = b
                .rows
                .iter()
                .map(|r| {
                    let cells = vec![
                        r.station.to_string(),
                        lead_cell(Some(r.md)),
                        lead_cell(r.inclination_deg),
                        lead_cell(r.azimuth_deg),
                    ];
                    (cells, &r.sigmas)
                })
                .collect();
            write_table(w, &["stn", md.as_str(), "inc_deg", "azi_deg"], &rows)
        }
    })?;
    super::keep_answer(answer, |w| Ok(crate::io::json::write(w, &b.document())?))
}

/// The well of a stations file: md, inclination, azimuth, and the toolface where given.
fn from_stations(args: &Args, path: &Path) -> Result<Budgeted> {
    use rayon::prelude::*;
    let name = path.display().to_string();
    let f = crate::io::text::open(path).with_context(|| format!("cannot open {name}"))?;
    let table = crate::io::stations_file::read_stations(f, &name)?;
    let site = site_of(&table.metadata, args.common.latitude, &name)?;
    let latitude_deg = given_latitude_deg(args.common.latitude, &table.metadata, &name, &site)?;
    let setup = setup(args, table.metadata.get_f64("tau_s", &name)?)?;
    let unit = args.length.or_input(table.unit);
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
            StationRowM {
                station: i + 1,
                md: r.md_m / unit.metres(),
                inclination_deg: units::finite(r.inclination_rad.to_degrees()),
                azimuth_deg: units::finite(wrap_360(r.azimuth_rad.to_degrees())),
                toolface_deg: r.toolface_rad.and_then(|t| units::finite(wrap_360(t.to_degrees()))),
                sigmas: budget_cells(b.as_ref()),
            }
        })
        .collect();
    Ok(Budgeted {
        file: name,
        metadata: table.metadata,
        latitude_deg,
        setup,
        rows,
        unit,
    })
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
    let latitude_deg = given_latitude_deg(args.common.latitude, &loaded.metadata, &loaded.file, &site)?;
    let setup = setup(args, loaded.metadata.get_f64("tau_s", &loaded.file)?)?;
    // A log's depths are metres.
    let unit = args.length.or_input(LengthUnit::Metre);
    let gyro_axis = loaded
        .calibration()
        .map_or_else(nalgebra::Vector3::x, |c| c.gyro_axis());
    let rows = loaded
        .stations
        .par_iter()
        .map(|st| {
            let solved = measured_station_budget(&st.positions, &site, &setup.opts, gyro_axis);
            let deg = |x: Option<f64>| x.and_then(|v| units::finite(v.to_degrees()));
            let wrapped = |x: Option<f64>| x.and_then(|v| units::finite(wrap_360(v.to_degrees())));
            let att = solved.as_ref().map(|s| s.0);
            let vertical = solved.as_ref().is_some_and(|s| s.1.vertical);
            StationRowM {
                station: st.station,
                md: st.md_m / unit.metres(),
                inclination_deg: deg(att.map(|a| a.inclination_rad)),
                azimuth_deg: wrapped(att.filter(|_| !vertical).map(|a| a.azimuth_rad)),
                toolface_deg: wrapped(att.and_then(|a| a.toolface_rad)),
                sigmas: budget_cells(solved.as_ref().map(|s| &s.1)),
            }
        })
        .collect();
    Ok(Budgeted {
        file: loaded.file.clone(),
        metadata: loaded.metadata.clone(),
        latitude_deg,
        setup,
        rows,
        unit,
    })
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
    let rows: Vec<SweepRow> = points.iter().map(sweep_row).collect();
    let method = setup.opts.method.name();
    let lead = |r: &SweepRow| {
        vec![
            r.axis.to_string(),
            crate::io::number::plain(r.inclination_deg),
            crate::io::number::plain(r.azimuth_deg),
            crate::io::number::plain(r.latitude_deg),
            units::csv_cell(r.toolface_deg),
        ]
    };
    emit(args.common.output.as_deref(), |w| match args.common.format {
        Format::Json => {
            let doc = SweepDoc {
                method,
                gyro_noise: noise_json(&setup),
                base: SweepBase {
                    inclination_deg: inc_deg,
                    azimuth_deg: az_deg,
                    toolface_deg: tf_deg,
                    latitude_deg: lat_deg,
                },
                points: rows.clone(),
            };
            Ok(crate::io::json::write(w, &doc)?)
        }
        Format::Csv => {
            let cells: Vec<(Vec<String>, &Sigmas)> = rows.iter().map(|r| (lead(r), &r.sigmas)).collect();
            write_csv(
                w,
                None,
                &["axis", "inclination_deg", "azimuth_deg", "latitude_deg", "toolface_deg"],
                &cells,
            )
        }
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
                let key = format!("{axis}_deg");
                let part: Vec<(Vec<String>, &Sigmas)> = rows
                    .iter()
                    .filter(|r| r.axis == axis)
                    .map(|r| {
                        let x = match axis {
                            "inclination" => r.inclination_deg,
                            "azimuth" => r.azimuth_deg,
                            _ => r.latitude_deg,
                        };
                        (vec![lead_cell(Some(x))], &r.sigmas)
                    })
                    .collect();
                writeln!(w, "\nagainst {axis}:")?;
                write_table(w, &[key.as_str()], &part)?;
            }
            Ok(())
        }
    })
}

fn sweep_row(p: &SweepPoint) -> SweepRow {
    // The grid is in whole degrees: give them back without the radians' rounding (and
    // without a negative zero).
    let d = |rad: f64| (rad.to_degrees() * 1e9).round() / 1e9 + 0.0;
    SweepRow {
        axis: p.axis.name(),
        inclination_deg: d(p.attitude.inclination_rad),
        azimuth_deg: d(crate::units::wrap_2pi(p.attitude.azimuth_rad)),
        latitude_deg: d(p.latitude_rad),
        toolface_deg: p.attitude.toolface_rad.map(|t| d(crate::units::wrap_2pi(t))),
        sigmas: budget_cells(p.budget.as_ref()),
    }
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
