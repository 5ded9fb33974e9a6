//! `budget --monte-carlo N --stations WELL.stations.csv`: N simulated surveys of the true
//! well through the real pipeline, their errors against the truth per station, beside the
//! analytic 1-sigma of the probe's error model (docs/MONTE_CARLO.md).
//!
//! ```text
//! gyrosurvey budget --monte-carlo 1000 --stations well.stations.csv --sensor probe.sensor.json --seed 7
//! gyrosurvey budget --monte-carlo 300 --stations well.stations.csv --mode continuous --format json
//! ```
//!
//! Surveys run in parallel (rayon, one survey a task); survey k is seeded with
//! [`survey_seed`]`(--seed, k)` and the results are gathered in survey order, so the
//! output is the same for a seed whatever the number of threads. How one survey is
//! simulated and processed, and what `--through-log` changes: [`crate::survey::monte_carlo`].

use super::units;
use super::Args;
use crate::cmd::Format;
use crate::core::budget::ipm::{covariance, sigma_of_variance, CompiledModel, Ellipse};
use crate::core::budget::monte_carlo::{
    sigma_relative_error, stats_by_station, survey_seed, Spread, StationError, StationStats,
};
use crate::core::budget::probe_continuous::continuous_model;
use crate::core::budget::probe_model::{point_model, without_depth_terms};
use crate::core::budget::station::{linear_validity, station_budget, BudgetOptions, StationAttitude};
use crate::core::compass::Method;
use crate::core::earth::Site;
use crate::core::trajectory::SurveyStation;
use crate::io::json::JsonObject;
use crate::io::meta::Metadata;
use crate::io::output::{emit, fmt_opt, render_table};
use crate::io::sensor_file::{read_sensor_file, SensorFile};
use crate::io::stations_file::read_stations;
use crate::io::stations_file::LengthUnit;
use crate::survey::monte_carlo::{truth_trajectory, CalibrationSource, Mode, Setup};
use crate::survey::CompassSettings;
use anyhow::{bail, Context, Result};
use nalgebra::Matrix3;
use rayon::prelude::*;
use schemars::JsonSchema;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// The analytic answer at one station (the error model through the ISCWSA propagation).
///
/// # Units
/// Radians (1 sigma), m^2.
#[derive(Debug, Clone, PartialEq)]
pub struct Analytic {
    pub sigma_azimuth_rad: Option<f64>,
    pub sigma_inclination_rad: Option<f64>,
    pub cov_nev_m2: Matrix3<f64>,
}

/// Runs the Monte Carlo form of `budget`.
pub fn run(args: &Args) -> Result<()> {
    let n = args.monte_carlo.unwrap_or(0);
    if n < 2 {
        bail!("--monte-carlo {n}: give at least 2 surveys");
    }
    let mode =
        Mode::from_name(&args.mode).with_context(|| format!("--mode {}: one of point, continuous", args.mode))?;
    let Some(stations_path) = args.stations.as_deref() else {
        bail!("--monte-carlo needs --stations FILE: the true well the surveys are simulated along");
    };
    if args.log.is_some() {
        bail!("--monte-carlo simulates its surveys: give --stations FILE, not a LOG");
    }
    let (setup, input) = setup(args, mode, stations_path)?;
    let unit = args.length.or_input(input.unit);
    let (model, analytic) = analytic(&setup)?;
    if setup.mode == Mode::Point && setup.solve.method != Method::Lsq {
        super::super::note(
            args.common.quiet,
            format!(
                "the analytic side is the least-squares model ({model}); --method {} is compared with it",
                setup.solve.method.name()
            ),
        );
    }
    let through_log = if args.through_log {
        // Exclusive and unpredictable under the system's temporary folder; removed at the
        // end, on an error and on a signal.
        Some(crate::io::output::TempDir::new("gyrosurvey-monte-carlo-")?)
    } else {
        None
    };
    let bar = super::super::progress_bar(n as u64, args.common.quiet, "monte carlo");
    if let Ok(style) = indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} surveys ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    let surveys: Vec<Vec<Option<StationError>>> = (0..n as u64)
        .into_par_iter()
        .map(|k| {
            let seed = survey_seed(args.seed, k);
            let r = setup
                .survey(seed, through_log.as_ref().map(|t| t.path()))
                .with_context(|| format!("survey {} of the Monte Carlo (seed {seed})", k + 1));
            bar.inc(1);
            r
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    let stats = stats_by_station(&surveys);
    disagreements(&setup, &stats, &analytic, unit, args.common.quiet);
    let report = Report {
        file: stations_path.display().to_string(),
        setup: &setup,
        surveys: n,
        seed: args.seed,
        stats,
        model,
        analytic,
        metadata: &input.metadata,
        unit,
    };
    emit(args.common.output.as_deref(), |w| report.write(w, args.common.format))
}

/// Says where the Monte Carlo's azimuth sigma and the analytic one differ by more than
/// 20 %, and why where it can: near the horizontal the linear model of
/// point compassing does not hold (`core::budget::station::linear_validity`).
fn disagreements(setup: &Setup, stats: &[Option<StationStats>], analytic: &[Analytic], unit: LengthUnit, quiet: bool) {
    let opts = BudgetOptions {
        spec: setup.spec.clone(),
        acquisition: setup.acquisition.clone(),
        ..Default::default()
    };
    let mut lines = Vec::new();
    for (i, st) in stats.iter().enumerate() {
        let (Some(st), Some(an), Some(truth)) = (st, analytic.get(i), setup.stations.get(i)) else {
            continue;
        };
        let (Some(mc), Some(a)) = (st.azimuth.as_ref().map(|s| s.sigma), an.sigma_azimuth_rad) else {
            continue;
        };
        let ratio = mc / a;
        if (0.8..=1.25).contains(&ratio) || ratio.is_nan() {
            continue;
        }
        let beyond = (setup.mode == Mode::Point)
            .then(|| {
                let att = StationAttitude {
                    inclination_rad: truth.inclination_rad,
                    azimuth_rad: truth.azimuth_rad,
                    toolface_rad: None,
                };
                linear_validity(&att, &setup.site, &opts).why()
            })
            .flatten();
        let why = beyond.map_or("not explained".to_string(), |w| format!("beyond the linear model: {w}"));
        lines.push(if a.is_finite() {
            format!(
                "MD {:.1} {}: Monte Carlo azimuth sigma {:.3} deg, analytic {:.3} deg: ratio {ratio:.3} ({why})",
                truth.md_m / unit.metres(),
                unit.suffix(),
                mc.to_degrees(),
                a.to_degrees()
            )
        } else {
            format!(
                "MD {:.1} {}: Monte Carlo azimuth sigma {:.3} deg, the analytic one unbounded ({why})",
                truth.md_m / unit.metres(),
                unit.suffix(),
                mc.to_degrees()
            )
        });
    }
    if !lines.is_empty() {
        super::super::note(
            quiet,
            format!(
                "the analytic budget and the Monte Carlo differ by more than 20 % at {} stations:\n  {}",
                lines.len(),
                lines.join("\n  ")
            ),
        );
    }
}

/// What the output keeps of the stations file: its metadata and its length unit.
struct StationsInput {
    metadata: Metadata,
    unit: LengthUnit,
}

/// Everything the surveys share, from the arguments and files; checked before any work.
fn setup(args: &Args, mode: Mode, stations_path: &Path) -> Result<(Setup, StationsInput)> {
    let name = stations_path.display().to_string();
    let f = crate::io::text::open(stations_path).with_context(|| format!("cannot open {name}"))?;
    let table = read_stations(f, &name)?;
    if table.rows.len() < 2 {
        bail!("{name}: a Monte Carlo needs at least two stations");
    }
    let latitude_deg = match args.common.latitude.or(table.metadata.latitude_deg(&name)?) {
        Some(l) if (-90.0..=90.0).contains(&l) => l,
        Some(l) => bail!("latitude {l} deg is outside [-90, 90]"),
        None => bail!("{name}: no latitude: the file has no `latitude_deg` and --latitude was not given"),
    };
    let sensor = match &args.sensor {
        Some(p) => read_sensor_file(p)?,
        None => SensorFile::default(),
    };
    let mut acquisition = sensor.acquisition();
    if let Some(tau) = args.tau {
        if !(tau.is_finite() && tau > 0.0) {
            bail!("--tau {tau}: must be a finite number > 0");
        }
        acquisition.tau_s = tau;
    }
    let spec = sensor.spec();
    let method = Method::from_name(&args.method).with_context(|| {
        let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        format!("--method {}: one of {}", args.method, names.join(", "))
    })?;
    let (calibration, calibration_source) = match &args.common.calibration {
        Some(p) => (
            crate::io::calibration::read_calibration(p)?,
            CalibrationSource::File(p.clone()),
        ),
        None => Setup::factory_calibration(&spec)?,
    };
    for (what, v) in [
        ("--speed", args.speed),
        ("--run-bias-shift-dph", args.run_bias_shift_dph),
    ] {
        if !(v.is_finite() && v >= 0.0) || (what == "--speed" && v == 0.0) {
            bail!(
                "{what} {v}: must be a finite number {}",
                if what == "--speed" { "> 0" } else { ">= 0" }
            );
        }
    }
    let stations: Vec<SurveyStation> = table.rows.iter().map(SurveyStation::from).collect();
    let truth = truth_trajectory(&stations).with_context(|| name.clone())?;
    let setup = Setup {
        mode,
        toolfaces: table.rows.iter().map(|r| r.toolface_rad).collect(),
        stations,
        truth,
        latitude_deg,
        site: Site::at_latitude(latitude_deg.to_radians()),
        spec,
        acquisition,
        calibration,
        calibration_source,
        solve: CompassSettings {
            method,
            sensor: args.sensor.clone(),
            ..CompassSettings::default()
        },
        speed_mps: args.speed,
        run_bias_shift_rps: crate::units::dph_to_rps(args.run_bias_shift_dph),
    };
    match mode {
        Mode::Point => setup.point_plan(0).validate()?,
        Mode::Continuous => {
            let plan = setup.continuous_plan(0)?;
            plan.validate()?;
            let (first, min_inc) = (&setup.stations[0], 3f64.to_radians());
            if first.inclination_rad < min_inc {
                bail!(
                    "{name}: the first station (md {} m) is at {:.2} deg inclination: a continuous run's start \
                     compassing needs an inclined hole (at least 3 deg) to give the run its azimuth",
                    first.md_m,
                    first.inclination_rad.to_degrees()
                );
            }
        }
    }
    let input = StationsInput {
        metadata: table.metadata,
        unit: table.unit,
    };
    Ok((setup, input))
}

/// The analytic side: this probe's error model (point: [`point_model`] without the depth
/// terms, the simulated depths being exact; continuous: [`continuous_model`] from the run's
/// start) through the ISCWSA propagation along the true well ([`covariance`]). The
/// per-station angle sigmas are the point budget's ([`station_budget`], toolface-averaged
/// unless the stations file gives the toolface); a continuous run's are not given (the
/// propagation returns positions only).
fn analytic(setup: &Setup) -> Result<(String, Vec<Analytic>)> {
    let model = match setup.mode {
        Mode::Point => without_depth_terms(&point_model(&setup.spec, &setup.acquisition)),
        Mode::Continuous => continuous_model(&setup.spec, &setup.acquisition, setup.speed_mps, &setup.run_start()?),
    };
    let compiled = CompiledModel::compile(&model, "this probe's error model").map_err(|e| anyhow::anyhow!("{e}"))?;
    let cov = covariance(&setup.stations, &compiled, &setup.site)?;
    let opts = BudgetOptions {
        method: setup.solve.method,
        spec: setup.spec.clone(),
        acquisition: setup.acquisition.clone(),
        vertical_rad: setup.solve.vertical_rad,
    };
    let angles = |i: usize| -> (Option<f64>, Option<f64>) {
        if setup.mode == Mode::Continuous {
            return (None, None);
        }
        let st = &setup.stations[i];
        let att = StationAttitude {
            inclination_rad: st.inclination_rad,
            azimuth_rad: st.azimuth_rad,
            toolface_rad: setup.toolfaces[i],
        };
        match station_budget(&att, &setup.site, &opts) {
            Some(b) => {
                let s = b.total();
                ((!b.vertical).then_some(s.azimuth_rad), Some(s.inclination_rad))
            }
            None => (None, None),
        }
    };
    let stations = cov
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let (sigma_azimuth_rad, sigma_inclination_rad) = angles(i);
            Analytic {
                sigma_azimuth_rad,
                sigma_inclination_rad,
                cov_nev_m2: c.cov_nev_m2,
            }
        })
        .collect();
    Ok((compiled.name.clone(), stations))
}

/// What the command prints.
struct Report<'a> {
    file: String,
    setup: &'a Setup,
    surveys: usize,
    seed: u64,
    stats: Vec<Option<StationStats>>,
    /// The analytic model's name and its answer per station.
    model: String,
    analytic: Vec<Analytic>,
    /// The stations file's metadata (the CSV carries it on).
    metadata: &'a Metadata,
    /// The output's length unit (`--length-unit`, else the stations file's).
    unit: LengthUnit,
}

/// One error's spread over the surveys, in the output's unit: the median, the 68 % and
/// 95 % bands, the mean, the Monte Carlo sigma, and the analytic 1 sigma.
struct SpreadCells {
    median: Option<f64>,
    lo68: Option<f64>,
    hi68: Option<f64>,
    lo95: Option<f64>,
    hi95: Option<f64>,
    mean: Option<f64>,
    mc_sigma: Option<f64>,
    analytic_sigma: Option<f64>,
}

/// `s` and `analytic` scaled by `k` into the output's unit.
fn spread(s: Option<&Spread>, k: f64, analytic: Option<f64>) -> SpreadCells {
    let b = s.map(|s| s.band);
    let f = |x: Option<f64>| x.map(|x| x * k).filter(|x| x.is_finite());
    SpreadCells {
        median: f(b.map(|b| b.median)),
        lo68: f(b.map(|b| b.lo68)),
        hi68: f(b.map(|b| b.hi68)),
        lo95: f(b.map(|b| b.lo95)),
        hi95: f(b.map(|b| b.hi95)),
        mean: f(s.map(|s| s.mean)),
        mc_sigma: f(s.map(|s| s.sigma)),
        analytic_sigma: f(analytic),
    }
}

units::unit_row! {
    /// One station of the Monte Carlo (docs/MONTE_CARLO.md): the surveys that solved it,
    /// and for the azimuth and inclination (deg) and the north, east and TVD errors (the
    /// output's unit) against truth their median, 68 % and 95 % bands, mean, Monte Carlo
    /// sigma and the analytic 1 sigma; the horizontal error's median and 68 % / 95 %
    /// radii; the ellipse axes (1 sigma) of the surveys' covariance and of the analytic
    /// one. Null where no survey solved the station, or the analytic side has no value.
    pub enum McStation { McStationM, McStationFt } {
        md as "md_m" | "md_ft": f64,
        surveys: usize,
        azimuth_median_deg: Option<f64>,
        azimuth_lo68_deg: Option<f64>,
        azimuth_hi68_deg: Option<f64>,
        azimuth_lo95_deg: Option<f64>,
        azimuth_hi95_deg: Option<f64>,
        azimuth_mean_deg: Option<f64>,
        mc_sigma_azimuth_deg: Option<f64>,
        analytic_sigma_azimuth_deg: Option<f64>,
        inclination_median_deg: Option<f64>,
        inclination_lo68_deg: Option<f64>,
        inclination_hi68_deg: Option<f64>,
        inclination_lo95_deg: Option<f64>,
        inclination_hi95_deg: Option<f64>,
        inclination_mean_deg: Option<f64>,
        mc_sigma_inclination_deg: Option<f64>,
        analytic_sigma_inclination_deg: Option<f64>,
        north_median as "north_median_m" | "north_median_ft": Option<f64>,
        north_lo68 as "north_lo68_m" | "north_lo68_ft": Option<f64>,
        north_hi68 as "north_hi68_m" | "north_hi68_ft": Option<f64>,
        north_lo95 as "north_lo95_m" | "north_lo95_ft": Option<f64>,
        north_hi95 as "north_hi95_m" | "north_hi95_ft": Option<f64>,
        north_mean as "north_mean_m" | "north_mean_ft": Option<f64>,
        mc_sigma_north as "mc_sigma_north_m" | "mc_sigma_north_ft": Option<f64>,
        analytic_sigma_north as "analytic_sigma_north_m" | "analytic_sigma_north_ft": Option<f64>,
        east_median as "east_median_m" | "east_median_ft": Option<f64>,
        east_lo68 as "east_lo68_m" | "east_lo68_ft": Option<f64>,
        east_hi68 as "east_hi68_m" | "east_hi68_ft": Option<f64>,
        east_lo95 as "east_lo95_m" | "east_lo95_ft": Option<f64>,
        east_hi95 as "east_hi95_m" | "east_hi95_ft": Option<f64>,
        east_mean as "east_mean_m" | "east_mean_ft": Option<f64>,
        mc_sigma_east as "mc_sigma_east_m" | "mc_sigma_east_ft": Option<f64>,
        analytic_sigma_east as "analytic_sigma_east_m" | "analytic_sigma_east_ft": Option<f64>,
        tvd_median as "tvd_median_m" | "tvd_median_ft": Option<f64>,
        tvd_lo68 as "tvd_lo68_m" | "tvd_lo68_ft": Option<f64>,
        tvd_hi68 as "tvd_hi68_m" | "tvd_hi68_ft": Option<f64>,
        tvd_lo95 as "tvd_lo95_m" | "tvd_lo95_ft": Option<f64>,
        tvd_hi95 as "tvd_hi95_m" | "tvd_hi95_ft": Option<f64>,
        tvd_mean as "tvd_mean_m" | "tvd_mean_ft": Option<f64>,
        mc_sigma_tvd as "mc_sigma_tvd_m" | "mc_sigma_tvd_ft": Option<f64>,
        analytic_sigma_tvd as "analytic_sigma_tvd_m" | "analytic_sigma_tvd_ft": Option<f64>,
        horizontal_median as "horizontal_median_m" | "horizontal_median_ft": Option<f64>,
        horizontal_p68 as "horizontal_p68_m" | "horizontal_p68_ft": Option<f64>,
        horizontal_p95 as "horizontal_p95_m" | "horizontal_p95_ft": Option<f64>,
        mc_ellipse_major as "mc_ellipse_major_m" | "mc_ellipse_major_ft": Option<f64>,
        analytic_ellipse_major as "analytic_ellipse_major_m" | "analytic_ellipse_major_ft": Option<f64>,
        mc_ellipse_minor as "mc_ellipse_minor_m" | "mc_ellipse_minor_ft": Option<f64>,
        analytic_ellipse_minor as "analytic_ellipse_minor_m" | "analytic_ellipse_minor_ft": Option<f64>,
    }
}

units::unit_row! {
    /// The deepest station any survey solved: the Monte Carlo's 1 sigma against the
    /// analytic one for north, east, TVD and the ellipse axes (the output's unit), their
    /// ratios, the horizontal 95 % radius, and how far a Monte Carlo sigma strays by
    /// chance (1 sigma, relative).
    pub enum McTd { McTdM, McTdFt } {
        md as "md_m" | "md_ft": f64,
        surveys: usize,
        mc_sigma_north as "mc_sigma_north_m" | "mc_sigma_north_ft": Option<f64>,
        analytic_sigma_north as "analytic_sigma_north_m" | "analytic_sigma_north_ft": Option<f64>,
        ratio_north: Option<f64>,
        mc_sigma_east as "mc_sigma_east_m" | "mc_sigma_east_ft": Option<f64>,
        analytic_sigma_east as "analytic_sigma_east_m" | "analytic_sigma_east_ft": Option<f64>,
        ratio_east: Option<f64>,
        mc_sigma_tvd as "mc_sigma_tvd_m" | "mc_sigma_tvd_ft": Option<f64>,
        analytic_sigma_tvd as "analytic_sigma_tvd_m" | "analytic_sigma_tvd_ft": Option<f64>,
        ratio_tvd: Option<f64>,
        mc_sigma_ellipse_major as "mc_sigma_ellipse_major_m" | "mc_sigma_ellipse_major_ft": Option<f64>,
        analytic_sigma_ellipse_major as "analytic_sigma_ellipse_major_m" | "analytic_sigma_ellipse_major_ft": Option<f64>,
        ratio_ellipse_major: Option<f64>,
        mc_sigma_ellipse_minor as "mc_sigma_ellipse_minor_m" | "mc_sigma_ellipse_minor_ft": Option<f64>,
        analytic_sigma_ellipse_minor as "analytic_sigma_ellipse_minor_m" | "analytic_sigma_ellipse_minor_ft": Option<f64>,
        ratio_ellipse_minor: Option<f64>,
        horizontal_p95 as "horizontal_p95_m" | "horizontal_p95_ft": Option<f64>,
        ratio_sampling_error: Option<f64>,
    }
}

/// `budget --monte-carlo N --format json` (docs/schema/budget-monte-carlo.schema.json).
#[derive(Debug, Serialize, JsonSchema)]
pub struct MonteCarloDoc {
    pub stations_file: String,
    /// `point` or `continuous`.
    pub mode: &'static str,
    pub surveys: usize,
    pub seed: u64,
    pub method: &'static str,
    /// The north the azimuths refer to: always `true` (the error models take true azimuths).
    pub north_reference: &'static str,
    pub latitude_deg: f64,
    pub sample_rate_hz: f64,
    pub tau_s: f64,
    /// `--speed`, m/s.
    pub speed_mps: f64,
    /// The analytic side's error model.
    pub model: String,
    pub stations: Vec<McStation>,
    /// Null where no survey solved any station.
    pub td: Option<McTd>,
}

/// A document row's members in their written order (the CSV columns and the table's
/// lookups come from the JSON rows, so the three forms cannot disagree).
struct Entries(JsonObject);

impl Entries {
    fn of<T: Serialize>(row: &T) -> Result<Entries> {
        Ok(Entries(JsonObject::of(row)?))
    }

    fn get(&self, name: &str) -> Option<f64> {
        self.0 .0.iter().find(|(k, _)| k == name).and_then(|(_, v)| v.as_f64())
    }

    /// The CSV cells: numbers in full precision (no negative zero), null empty.
    fn cells(&self) -> impl Iterator<Item = String> + '_ {
        self.0 .0.iter().map(|(_, v)| match v {
            serde_json::Value::Null => String::new(),
            serde_json::Value::Number(n) if n.is_f64() => units::csv_cell(n.as_f64()),
            serde_json::Value::String(s) => s.clone(),
            other => other.to_string(),
        })
    }
}

/// The 1-sigma north, east and TVD of a covariance, and its horizontal ellipse's axes;
/// all NaN (printed empty or null) where the covariance is not finite.
fn sigmas(cov: &Matrix3<f64>) -> [f64; 5] {
    if !cov.iter().all(|x| x.is_finite()) {
        return [f64::NAN; 5];
    }
    let e = Ellipse::from_cov(cov, 1.0);
    [
        sigma_of_variance(cov[(0, 0)]),
        sigma_of_variance(cov[(1, 1)]),
        sigma_of_variance(cov[(2, 2)]),
        e.semi_major_m,
        e.semi_minor_m,
    ]
}

const SIGMA_NAMES: [&str; 5] = ["north", "east", "tvd", "ellipse_major", "ellipse_minor"];

impl Report<'_> {
    fn analytic_at(&self, i: usize) -> Option<&Analytic> {
        self.analytic.get(i)
    }

    /// Metres to the output's unit.
    fn k(&self) -> f64 {
        1.0 / self.unit.metres()
    }

    /// One row per station (the JSON objects and the CSV columns), in the output's unit.
    fn station_row(&self, i: usize) -> McStation {
        let st = self.stats.get(i).and_then(Option::as_ref);
        let an = self.analytic_at(i);
        let (deg, k) = (1f64.to_degrees(), self.k());
        let az = spread(
            st.and_then(|s| s.azimuth.as_ref()),
            deg,
            an.and_then(|a| a.sigma_azimuth_rad),
        );
        let inc = spread(
            st.map(|s| &s.inclination),
            deg,
            an.and_then(|a| a.sigma_inclination_rad),
        );
        let an_sig = an.map(|a| sigmas(&a.cov_nev_m2));
        let nev = |pick: fn(&StationStats) -> &Spread, j: usize| spread(st.map(pick), k, an_sig.map(|a| a[j]));
        let (n, e, t) = (nev(|s| &s.north, 0), nev(|s| &s.east, 1), nev(|s| &s.tvd, 2));
        let mc_sig = st.map(|s| sigmas(&s.cov_nev_m2));
        let len = |x: Option<f64>| x.map(|x| x * k).filter(|x| x.is_finite());
        let row = McStationM {
            md: self.setup.stations.get(i).map_or(f64::NAN, |s| s.md_m) * k,
            surveys: st.map_or(0, |s| s.surveys),
            azimuth_median_deg: az.median,
            azimuth_lo68_deg: az.lo68,
            azimuth_hi68_deg: az.hi68,
            azimuth_lo95_deg: az.lo95,
            azimuth_hi95_deg: az.hi95,
            azimuth_mean_deg: az.mean,
            mc_sigma_azimuth_deg: az.mc_sigma,
            analytic_sigma_azimuth_deg: az.analytic_sigma,
            inclination_median_deg: inc.median,
            inclination_lo68_deg: inc.lo68,
            inclination_hi68_deg: inc.hi68,
            inclination_lo95_deg: inc.lo95,
            inclination_hi95_deg: inc.hi95,
            inclination_mean_deg: inc.mean,
            mc_sigma_inclination_deg: inc.mc_sigma,
            analytic_sigma_inclination_deg: inc.analytic_sigma,
            north_median: n.median,
            north_lo68: n.lo68,
            north_hi68: n.hi68,
            north_lo95: n.lo95,
            north_hi95: n.hi95,
            north_mean: n.mean,
            mc_sigma_north: n.mc_sigma,
            analytic_sigma_north: n.analytic_sigma,
            east_median: e.median,
            east_lo68: e.lo68,
            east_hi68: e.hi68,
            east_lo95: e.lo95,
            east_hi95: e.hi95,
            east_mean: e.mean,
            mc_sigma_east: e.mc_sigma,
            analytic_sigma_east: e.analytic_sigma,
            tvd_median: t.median,
            tvd_lo68: t.lo68,
            tvd_hi68: t.hi68,
            tvd_lo95: t.lo95,
            tvd_hi95: t.hi95,
            tvd_mean: t.mean,
            mc_sigma_tvd: t.mc_sigma,
            analytic_sigma_tvd: t.analytic_sigma,
            horizontal_median: len(st.map(|s| s.horizontal.band.median)),
            horizontal_p68: len(st.map(|s| s.horizontal_p68_m)),
            horizontal_p95: len(st.map(|s| s.horizontal_p95_m)),
            mc_ellipse_major: len(mc_sig.map(|a| a[3])),
            analytic_ellipse_major: len(an_sig.map(|a| a[3])),
            mc_ellipse_minor: len(mc_sig.map(|a| a[4])),
            analytic_ellipse_minor: len(an_sig.map(|a| a[4])),
        };
        McStation::new(self.unit, row)
    }

    /// The deepest station any survey solved: Monte Carlo against analytic sigmas.
    fn td_row(&self) -> Option<McTd> {
        let i = self.stats.iter().rposition(Option::is_some)?;
        let st = self.stats[i].as_ref()?;
        let k = self.k();
        let mc = sigmas(&st.cov_nev_m2);
        let an = self.analytic_at(i).map(|a| sigmas(&a.cov_nev_m2));
        let len = |x: f64| Some(x * k).filter(|x| x.is_finite());
        let an_len = |j: usize| an.and_then(|a| len(a[j]));
        let ratio = |j: usize| an.map(|a| mc[j] / a[j]).filter(|r| r.is_finite());
        let row = McTdM {
            md: self.setup.stations[i].md_m * k,
            surveys: st.surveys,
            mc_sigma_north: len(mc[0]),
            analytic_sigma_north: an_len(0),
            ratio_north: ratio(0),
            mc_sigma_east: len(mc[1]),
            analytic_sigma_east: an_len(1),
            ratio_east: ratio(1),
            mc_sigma_tvd: len(mc[2]),
            analytic_sigma_tvd: an_len(2),
            ratio_tvd: ratio(2),
            mc_sigma_ellipse_major: len(mc[3]),
            analytic_sigma_ellipse_major: an_len(3),
            ratio_ellipse_major: ratio(3),
            mc_sigma_ellipse_minor: len(mc[4]),
            analytic_sigma_ellipse_minor: an_len(4),
            ratio_ellipse_minor: ratio(4),
            horizontal_p95: len(st.horizontal_p95_m),
            // How far a Monte Carlo sigma strays by chance (1 sigma, relative).
            ratio_sampling_error: units::finite(sigma_relative_error(st.surveys)),
        };
        Some(McTd::new(self.unit, row))
    }

    fn document(&self) -> MonteCarloDoc {
        let s = self.setup;
        MonteCarloDoc {
            stations_file: self.file.clone(),
            mode: s.mode.name(),
            surveys: self.surveys,
            seed: self.seed,
            method: s.solve.method.name(),
            north_reference: "true",
            latitude_deg: s.latitude_deg,
            sample_rate_hz: s.acquisition.sample_rate_hz,
            tau_s: s.acquisition.tau_s,
            speed_mps: s.speed_mps,
            model: self.model.clone(),
            stations: (0..s.stations.len()).map(|i| self.station_row(i)).collect(),
            td: self.td_row(),
        }
    }

    fn write(&self, w: &mut dyn Write, format: Format) -> Result<()> {
        let doc = self.document();
        match format {
            Format::Json => crate::io::json::write(w, &doc)?,
            Format::Csv => {
                let meta = units::csv_metadata(self.metadata, self.setup.latitude_deg, self.unit, None);
                meta.write_to(w)?;
                let rows = doc.stations.iter().map(Entries::of).collect::<Result<Vec<_>>>()?;
                let mut out = csv::Writer::from_writer(w);
                if let Some(first) = rows.first() {
                    out.write_record(first.0 .0.iter().map(|(k, _)| k.as_str()))?;
                }
                for r in &rows {
                    out.write_record(r.cells())?;
                }
                out.flush()?;
            }
            Format::Table => {
                let rows = doc.stations.iter().map(Entries::of).collect::<Result<Vec<_>>>()?;
                let td = doc.td.as_ref().map(Entries::of).transpose()?;
                self.write_table(w, &rows, td.as_ref())?
            }
        }
        Ok(())
    }

    fn write_table(&self, w: &mut dyn Write, rows: &[Entries], td: Option<&Entries>) -> Result<()> {
        let s = self.setup;
        let u = self.unit.suffix();
        writeln!(
            w,
            "Monte Carlo of {} {} surveys along {} ({} stations), seed {}, method {}, latitude {} deg, \
             {} Hz, tau {} s",
            self.surveys,
            s.mode.name(),
            self.file,
            s.stations.len(),
            self.seed,
            s.solve.method.name(),
            s.latitude_deg,
            s.acquisition.sample_rate_hz,
            s.acquisition.tau_s
        )?;
        writeln!(w, "Errors against truth: median [68 % band] [95 % band]")?;
        let band = |r: &Entries, q: &str, unit: &str, d: usize| {
            let v = |what: &str| fmt_opt(r.get(&format!("{q}_{what}_{unit}")), d);
            format!(
                "{} [{}, {}] [{}, {}]",
                v("median"),
                v("lo68"),
                v("hi68"),
                v("lo95"),
                v("hi95")
            )
        };
        let quantities = [
            ("azimuth", "deg", 3),
            ("inclination", "deg", 4),
            ("north", u, 2),
            ("east", u, 2),
            ("tvd", u, 3),
        ];
        let md = format!("md_{u}");
        let names = |qs: &[&str]| -> Vec<String> { qs.iter().map(|q| format!("{q}_{u}")).collect() };
        let mut headers: Vec<String> = vec![md.clone(), "surveys".into()];
        headers.extend(["azimuth_deg".into(), "inclination_deg".into()]);
        headers.extend(names(&["north", "east", "tvd"]));
        headers.push(format!("horizontal_{u} (p68, p95)"));
        let cells: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                let mut c = vec![fmt_opt(r.get(&md), 2), fmt_opt(r.get("surveys"), 0)];
                c.extend(quantities.iter().map(|(q, un, d)| band(r, q, un, *d)));
                c.push(format!(
                    "{} ({}, {})",
                    fmt_opt(r.get(&format!("horizontal_median_{u}")), 2),
                    fmt_opt(r.get(&format!("horizontal_p68_{u}")), 2),
                    fmt_opt(r.get(&format!("horizontal_p95_{u}")), 2)
                ));
                c
            })
            .collect();
        let h: Vec<&str> = headers.iter().map(String::as_str).collect();
        write!(w, "{}", render_table(&h, &cells))?;
        writeln!(w)?;
        writeln!(w, "1 sigma: Monte Carlo / analytic ({})", self.model)?;
        let mut headers: Vec<String> = vec![md.clone(), "azimuth_deg".into(), "inclination_deg".into()];
        headers.extend(names(&["north", "east", "tvd", "ellipse_major", "ellipse_minor"]));
        let cells: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                let pair =
                    |mc: &str, an: &str, d: usize| format!("{} / {}", fmt_opt(r.get(mc), d), fmt_opt(r.get(an), d));
                let mut c = vec![fmt_opt(r.get(&md), 2)];
                for (q, un, d) in quantities {
                    c.push(pair(
                        &format!("mc_sigma_{q}_{un}"),
                        &format!("analytic_sigma_{q}_{un}"),
                        d,
                    ));
                }
                for e in ["ellipse_major", "ellipse_minor"] {
                    c.push(pair(&format!("mc_{e}_{u}"), &format!("analytic_{e}_{u}"), 2));
                }
                c
            })
            .collect();
        let h: Vec<&str> = headers.iter().map(String::as_str).collect();
        write!(w, "{}", render_table(&h, &cells))?;
        if let Some(td) = td {
            writeln!(
                w,
                "At TD (md {} {u}, {} surveys; a Monte Carlo sigma strays by {:.1} % (1 sigma) by chance):",
                fmt_opt(td.get(&md), 2),
                fmt_opt(td.get("surveys"), 0),
                100.0 * td.get("ratio_sampling_error").unwrap_or(f64::NAN)
            )?;
            for name in SIGMA_NAMES {
                writeln!(
                    w,
                    "  {name:<14} Monte Carlo {} {u}, analytic {} {u}, ratio {}",
                    fmt_opt(td.get(&format!("mc_sigma_{name}_{u}")), 3),
                    fmt_opt(td.get(&format!("analytic_sigma_{name}_{u}")), 3),
                    fmt_opt(td.get(&format!("ratio_{name}")), 3)
                )?;
            }
        }
        writeln!(w, "(rounded for reading; --format json: full precision)")?;
        Ok(())
    }
}
