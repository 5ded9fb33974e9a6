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
use crate::io::output::{emit, fmt_opt, render_table};
use crate::io::sensor_file::{read_sensor_file, SensorFile};
use crate::io::stations_file::read_stations;
use crate::survey::monte_carlo::{truth_trajectory, CalibrationSource, Mode, Setup};
use crate::survey::CompassSettings;
use anyhow::{bail, Context, Result};
use nalgebra::Matrix3;
use rayon::prelude::*;
use serde::ser::{Serialize, SerializeMap, Serializer};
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
    let setup = setup(args, mode, stations_path)?;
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
    disagreements(&setup, &stats, &analytic, args.common.quiet);
    let report = Report {
        file: stations_path.display().to_string(),
        setup: &setup,
        surveys: n,
        seed: args.seed,
        stats,
        model,
        analytic,
    };
    emit(args.common.output.as_deref(), |w| report.write(w, args.common.format))
}

/// Says where the Monte Carlo's azimuth sigma and the analytic one differ by more than
/// 20 %, and why where it can: near the horizontal the linear model of
/// point compassing does not hold (`core::budget::station::linear_validity`).
fn disagreements(setup: &Setup, stats: &[Option<StationStats>], analytic: &[Analytic], quiet: bool) {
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
                "MD {:.1} m: Monte Carlo azimuth sigma {:.3} deg, analytic {:.3} deg: ratio {ratio:.3} ({why})",
                truth.md_m,
                mc.to_degrees(),
                a.to_degrees()
            )
        } else {
            format!(
                "MD {:.1} m: Monte Carlo azimuth sigma {:.3} deg, the analytic one unbounded ({why})",
                truth.md_m,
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

/// Everything the surveys share, from the arguments and files; checked before any work.
fn setup(args: &Args, mode: Mode, stations_path: &Path) -> Result<Setup> {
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
    Ok(setup)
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
}

/// An ordered list of named values (a CSV row, or a JSON object in this order).
struct Fields(Vec<(String, Option<f64>)>);

impl Fields {
    fn push(&mut self, name: impl Into<String>, v: Option<f64>) {
        self.0.push((name.into(), v));
    }

    /// `name_median_unit`, `name_lo68_unit`, ..., `name_mean_unit`, `mc_sigma_name_unit`,
    /// `analytic_sigma_name_unit` of one error (scaled by `k` into the unit).
    fn spread(&mut self, name: &str, unit: &str, s: Option<&Spread>, k: f64, analytic: Option<f64>) {
        let b = s.map(|s| s.band);
        for (what, v) in [
            ("median", b.map(|b| b.median)),
            ("lo68", b.map(|b| b.lo68)),
            ("hi68", b.map(|b| b.hi68)),
            ("lo95", b.map(|b| b.lo95)),
            ("hi95", b.map(|b| b.hi95)),
            ("mean", s.map(|s| s.mean)),
        ] {
            self.push(format!("{name}_{what}_{unit}"), v.map(|x| x * k));
        }
        self.push(format!("mc_sigma_{name}_{unit}"), s.map(|s| s.sigma * k));
        self.push(format!("analytic_sigma_{name}_{unit}"), analytic.map(|x| x * k));
    }
}

impl Serialize for Fields {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            if k == "surveys" {
                // A count: an integer in JSON.
                m.serialize_entry(k, &v.map(|x| x as u64))?;
            } else {
                m.serialize_entry(k, v)?;
            }
        }
        m.end()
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

    /// One row per station (the CSV columns and the JSON objects).
    fn station_fields(&self, i: usize) -> Fields {
        let st = self.stats.get(i).and_then(Option::as_ref);
        let an = self.analytic_at(i);
        let deg = 1f64.to_degrees();
        let mut f = Fields(Vec::new());
        f.push("md_m", self.setup.stations.get(i).map(|s| s.md_m));
        f.push("surveys", Some(st.map_or(0, |s| s.surveys) as f64));
        f.spread(
            "azimuth",
            "deg",
            st.and_then(|s| s.azimuth.as_ref()),
            deg,
            an.and_then(|a| a.sigma_azimuth_rad),
        );
        f.spread(
            "inclination",
            "deg",
            st.map(|s| &s.inclination),
            deg,
            an.and_then(|a| a.sigma_inclination_rad),
        );
        let an_sig = an.map(|a| sigmas(&a.cov_nev_m2));
        for (k, (name, pick)) in [
            ("north", (|s: &StationStats| &s.north) as fn(&StationStats) -> &Spread),
            ("east", |s| &s.east),
            ("tvd", |s| &s.tvd),
        ]
        .into_iter()
        .enumerate()
        {
            f.spread(name, "m", st.map(pick), 1.0, an_sig.map(|a| a[k]));
        }
        f.push("horizontal_median_m", st.map(|s| s.horizontal.band.median));
        f.push("horizontal_p68_m", st.map(|s| s.horizontal_p68_m));
        f.push("horizontal_p95_m", st.map(|s| s.horizontal_p95_m));
        let mc_sig = st.map(|s| sigmas(&s.cov_nev_m2));
        for k in 3..5 {
            f.push(format!("mc_{}_m", SIGMA_NAMES[k]), mc_sig.map(|a| a[k]));
            f.push(format!("analytic_{}_m", SIGMA_NAMES[k]), an_sig.map(|a| a[k]));
        }
        f
    }

    /// The deepest station any survey solved: Monte Carlo against analytic sigmas.
    fn td_fields(&self) -> Option<Fields> {
        let i = self.stats.iter().rposition(Option::is_some)?;
        let st = self.stats[i].as_ref()?;
        let mc = sigmas(&st.cov_nev_m2);
        let an = self.analytic_at(i).map(|a| sigmas(&a.cov_nev_m2));
        let mut f = Fields(Vec::new());
        f.push("md_m", Some(self.setup.stations[i].md_m));
        f.push("surveys", Some(st.surveys as f64));
        for (k, name) in SIGMA_NAMES.iter().enumerate() {
            f.push(format!("mc_sigma_{name}_m"), Some(mc[k]));
            f.push(format!("analytic_sigma_{name}_m"), an.map(|a| a[k]));
            f.push(
                format!("ratio_{name}"),
                an.map(|a| mc[k] / a[k]).filter(|r| r.is_finite()),
            );
        }
        f.push("horizontal_p95_m", Some(st.horizontal_p95_m));
        // How far a Monte Carlo sigma strays by chance (1 sigma, relative).
        f.push("ratio_sampling_error", Some(sigma_relative_error(st.surveys)));
        Some(f)
    }

    fn write(&self, w: &mut dyn Write, format: Format) -> Result<()> {
        let rows: Vec<Fields> = (0..self.setup.stations.len()).map(|i| self.station_fields(i)).collect();
        match format {
            Format::Json => {
                /// The document, keys in this order (docs/CLI.md).
                #[derive(serde::Serialize)]
                struct Doc<'a> {
                    stations_file: &'a str,
                    mode: &'static str,
                    surveys: usize,
                    seed: u64,
                    method: &'static str,
                    latitude_deg: f64,
                    sample_rate_hz: f64,
                    tau_s: f64,
                    speed_mps: f64,
                    model: &'a str,
                    stations: &'a [Fields],
                    td: Option<Fields>,
                }
                let s = self.setup;
                let doc = Doc {
                    stations_file: &self.file,
                    mode: s.mode.name(),
                    surveys: self.surveys,
                    seed: self.seed,
                    method: s.solve.method.name(),
                    latitude_deg: s.latitude_deg,
                    sample_rate_hz: s.acquisition.sample_rate_hz,
                    tau_s: s.acquisition.tau_s,
                    speed_mps: s.speed_mps,
                    model: &self.model,
                    stations: &rows,
                    td: self.td_fields(),
                };
                serde_json::to_writer_pretty(&mut *w, &doc)?;
                writeln!(w)?;
            }
            Format::Csv => {
                let mut out = csv::Writer::from_writer(w);
                if let Some(first) = rows.first() {
                    out.write_record(first.0.iter().map(|(k, _)| k.as_str()))?;
                }
                for r in &rows {
                    out.write_record(r.0.iter().map(|(_, v)| v.map(|x| x.to_string()).unwrap_or_default()))?;
                }
                out.flush()?;
            }
            Format::Table => self.write_table(w, &rows)?,
        }
        Ok(())
    }

    fn write_table(&self, w: &mut dyn Write, rows: &[Fields]) -> Result<()> {
        let s = self.setup;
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
        let get = |r: &Fields, name: &str| r.0.iter().find(|(k, _)| k == name).and_then(|(_, v)| *v);
        let band = |r: &Fields, q: &str, unit: &str, d: usize| {
            let v = |what: &str| fmt_opt(get(r, &format!("{q}_{what}_{unit}")), d);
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
            ("north", "m", 2),
            ("east", "m", 2),
            ("tvd", "m", 3),
        ];
        let mut headers = vec!["md_m", "surveys"];
        headers.extend([
            "azimuth_deg",
            "inclination_deg",
            "north_m",
            "east_m",
            "tvd_m",
            "horizontal_m (p68, p95)",
        ]);
        let cells: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                let mut c = vec![fmt_opt(get(r, "md_m"), 2), fmt_opt(get(r, "surveys"), 0)];
                c.extend(quantities.iter().map(|(q, u, d)| band(r, q, u, *d)));
                c.push(format!(
                    "{} ({}, {})",
                    fmt_opt(get(r, "horizontal_median_m"), 2),
                    fmt_opt(get(r, "horizontal_p68_m"), 2),
                    fmt_opt(get(r, "horizontal_p95_m"), 2)
                ));
                c
            })
            .collect();
        write!(w, "{}", render_table(&headers, &cells))?;
        writeln!(w)?;
        writeln!(w, "1 sigma: Monte Carlo / analytic ({})", self.model)?;
        let headers = [
            "md_m",
            "azimuth_deg",
            "inclination_deg",
            "north_m",
            "east_m",
            "tvd_m",
            "ellipse_major_m",
            "ellipse_minor_m",
        ];
        let cells: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                let pair =
                    |mc: &str, an: &str, d: usize| format!("{} / {}", fmt_opt(get(r, mc), d), fmt_opt(get(r, an), d));
                let mut c = vec![fmt_opt(get(r, "md_m"), 2)];
                for (q, u, d) in quantities {
                    c.push(pair(
                        &format!("mc_sigma_{q}_{u}"),
                        &format!("analytic_sigma_{q}_{u}"),
                        d,
                    ));
                }
                for e in ["ellipse_major", "ellipse_minor"] {
                    c.push(pair(&format!("mc_{e}_m"), &format!("analytic_{e}_m"), 2));
                }
                c
            })
            .collect();
        write!(w, "{}", render_table(&headers, &cells))?;
        if let Some(td) = self.td_fields() {
            let g = |name: &str| get(&td, name);
            writeln!(
                w,
                "At TD (md {} m, {} surveys; a Monte Carlo sigma strays by {:.1} % (1 sigma) by chance):",
                fmt_opt(g("md_m"), 2),
                fmt_opt(g("surveys"), 0),
                100.0 * g("ratio_sampling_error").unwrap_or(f64::NAN)
            )?;
            for name in SIGMA_NAMES {
                writeln!(
                    w,
                    "  {name:<14} Monte Carlo {} m, analytic {} m, ratio {}",
                    fmt_opt(g(&format!("mc_sigma_{name}_m")), 3),
                    fmt_opt(g(&format!("analytic_sigma_{name}_m")), 3),
                    fmt_opt(g(&format!("ratio_{name}")), 3)
                )?;
            }
        }
        Ok(())
    }
}
