//! `budget --stations FILE --model MODEL`: the position covariance along a well under an
//! ISCWSA / SPE 90408 error model (docs/COVARIANCE.md), with sigma TVD, lateral and high
//! side and the horizontal error ellipse at every station, and which terms dominate at TD.
//!
//! JSON (docs/CLI.md): `{"model", "latitude_deg", "gravity_mps2", "confidence", "ellipse_scale",
//! "stations": [{"md_m", "inclination_deg", "azimuth_deg", "cov_nn_m2", "cov_ne_m2",
//! "cov_nv_m2", "cov_ee_m2", "cov_ev_m2", "cov_vv_m2", "sigma_tvd_m", "sigma_lateral_m",
//! "sigma_highside_m", "ellipse_major_m", "ellipse_minor_m", "ellipse_azimuth_deg", "undefined"}],
//! "terms_at_td": [{"name", "horizontal_m2", "vertical_m2", "share_horizontal"}]}` (`_ft`,
//! `_ft2` for a feet stations file). Covariances and sigmas are 1 sigma; `--confidence P`
//! scales the ellipse axes only, by `sqrt(-2 ln(1 - P))`.
//!
//! A station whose covariance is not finite (a formula that is not a number there, a
//! magnitude that overflows) is undefined: every covariance, sigma and ellipse figure of it
//! is null in JSON, empty in CSV, `undefined` in the table, its JSON row says why
//! (`undefined`), and the command, once the output is written, fails (exit status 1) with
//! the reason.

use super::Args;
use crate::cmd::Format;
use crate::core::budget::ipm::{confidence_scale_2d, covariance_with_terms, CompiledModel, Covariances};
use crate::core::budget::station::{linear_validity, BudgetOptions, LinearValidity, StationAttitude};
use crate::core::trajectory::SurveyStation;
use crate::io::error_model::{
    covariance_names, covariance_values, first_implausible, implausible, load_model, probe_spec, sigma_names,
    sigma_values, site, undefined_error, undefined_reason, well_latitude,
};
use crate::io::output::{emit, render_table};
use crate::io::stations_file::{read_stations, LengthUnit};
use anyhow::{bail, Context, Result};
use std::io::Write;

/// The factor on the 1-sigma ellipse axes for `--confidence`.
pub fn ellipse_scale(confidence: Option<f64>) -> Result<f64> {
    match confidence {
        None => Ok(1.0),
        Some(p) => confidence_scale_2d(p).with_context(|| {
            format!(
                "--confidence {}: expected a probability between 0 and 1 (e.g. 0.95)",
                crate::error::Short(p)
            )
        }),
    }
}

pub fn run(args: &Args, answer: super::Answer) -> Result<()> {
    let common = &args.common;
    let Some(stations_path) = &args.stations else {
        bail!("budget --model needs --stations FILE: the well the covariance is computed along");
    };
    let model_arg = args.model.as_deref().unwrap_or_default();
    if common.calibration.is_some() {
        super::super::note(common.quiet, "--calibration does not apply to the covariance; ignored");
    }
    let scale = ellipse_scale(args.confidence)?;
    // The files the model was read from are the --model and --sensor files: the command's
    // guard has them.
    let (model, _) = load_model(model_arg, args.sensor.as_deref(), args.tau)?;
    let name = stations_path.display().to_string();
    let file = crate::io::text::open(stations_path).with_context(|| format!("cannot open {name}"))?;
    let table = read_stations(file, &name)?;
    let latitude_deg = well_latitude(&table, &name, common.latitude)?;
    let stations: Vec<SurveyStation> = table.rows.iter().map(SurveyStation::from).collect();
    let site = site(latitude_deg, &model);
    let cov = covariance_with_terms(&stations, &model, &site, true).with_context(|| name.clone())?;
    // A covariance that is not finite is undefined: printed as such, said here, and the
    // exit status 1 once the output is written (below).
    let undefined = cov.first_undefined().map(|(k, u)| {
        let count = cov.undefined.iter().filter(|u| u.is_some()).count();
        undefined_error(u, cov.stations[k].md_m, count, table.unit)
    });
    if let Some(k) = first_implausible(&cov.stations) {
        let md = cov.stations[k].md_m;
        let terms: Vec<&str> = model
            .term_names()
            .zip(&cov.by_term)
            .filter(|(_, t)| t.get(k).is_some_and(|m| implausible(m, md)))
            .map(|(n, _)| n)
            .collect();
        super::super::note(
            common.quiet,
            format!(
                "from MD {} {} on the covariance is larger than the hole is long: the weighting of \
                 {} is singular there (the figures mean nothing)",
                md / table.unit.metres(),
                table.unit.suffix(),
                if terms.is_empty() {
                    "the model".to_string()
                } else {
                    terms.join(", ")
                }
            ),
        );
    }
    // The probe's own model is first-order: where point compassing is not (near the
    // horizontal), say so per station and from which depth.
    let validity: Vec<Option<LinearValidity>> = if model_arg == "probe" {
        let (spec, acquisition) = probe_spec(args.sensor.as_deref(), args.tau)?;
        let opts = BudgetOptions {
            spec,
            acquisition,
            ..BudgetOptions::default()
        };
        stations
            .iter()
            .map(|s| {
                let att = StationAttitude {
                    inclination_rad: s.inclination_rad,
                    azimuth_rad: s.azimuth_rad,
                    toolface_rad: None,
                };
                Some(linear_validity(&att, &site, &opts))
            })
            .collect()
    } else {
        vec![None; stations.len()]
    };
    if let Some(k) = validity
        .iter()
        .position(|v| v.is_some_and(|v| v != LinearValidity::Holds))
    {
        let n = validity
            .iter()
            .filter(|v| v.is_some_and(|v| v != LinearValidity::Holds))
            .count();
        super::super::note(
            common.quiet,
            format!(
                "{n} stations, the first at MD {} {}, lie beyond the linear model's validity (near the \
                 horizontal {}): the covariance there understates the error; `linear_model` marks \
                 them, and `budget --monte-carlo` gives the distribution",
                stations[k].md_m / table.unit.metres(),
                table.unit.suffix(),
                validity[k].and_then(LinearValidity::why).unwrap_or_default()
            ),
        );
    }
    let report = CovReport {
        validity: &validity,
        model: &model,
        unit: table.unit,
        latitude_deg,
        gravity_mps2: site.gravity_mps2,
        confidence: args.confidence,
        scale,
        cov: &cov,
    };
    emit(common.output.as_deref(), |w| match common.format {
        Format::Table => write_table(w, &report),
        Format::Csv => write_csv(w, &report),
        Format::Json => write_json(w, &report),
    })?;
    if let Some(why) = undefined {
        // A requested output that cannot be computed: exit 1, whatever `-q` says.
        bail!("{name}: {why}");
    }
    super::keep_answer(answer, |w| write_json(w, &report))
}

struct CovReport<'a> {
    /// Per station, whether the probe's linearised model holds there (`--model probe`).
    validity: &'a [Option<LinearValidity>],
    model: &'a CompiledModel,
    unit: LengthUnit,
    latitude_deg: f64,
    gravity_mps2: f64,
    confidence: Option<f64>,
    scale: f64,
    cov: &'a Covariances,
}

/// One term's share at TD: name, horizontal variance (NN + EE), vertical variance (VV), in
/// the report's unit squared, and the share of the total horizontal variance.
struct Share<'a> {
    name: &'a str,
    horizontal: f64,
    vertical: f64,
    share: f64,
}

impl CovReport<'_> {
    /// The terms at the last station, largest horizontal variance first.
    fn shares(&self) -> Vec<Share<'_>> {
        let k2 = 1.0 / (self.unit.metres() * self.unit.metres());
        let total = self
            .cov
            .stations
            .last()
            .map_or(0.0, |c| c.cov_nev_m2[(0, 0)] + c.cov_nev_m2[(1, 1)])
            * k2;
        let mut v: Vec<Share> = self
            .model
            .term_names()
            .zip(&self.cov.by_term)
            .filter_map(|(name, t)| {
                let m = t.last()?;
                let horizontal = (m[(0, 0)] + m[(1, 1)]) * k2;
                Some(Share {
                    name,
                    horizontal,
                    vertical: m[(2, 2)] * k2,
                    share: if total > 0.0 { horizontal / total } else { 0.0 },
                })
            })
            .collect();
        v.sort_by(|a, b| b.horizontal.total_cmp(&a.horizontal));
        v
    }

    fn head_names(&self) -> [String; 3] {
        [
            format!("md_{}", self.unit.suffix()),
            "inclination_deg".into(),
            "azimuth_deg".into(),
        ]
    }
}

/// A number for CSV: `decimals` places, trailing zeros dropped; empty when not finite.
fn csv_number(x: f64, decimals: usize) -> String {
    if !x.is_finite() {
        return String::new();
    }
    crate::io::number::trimmed(x, decimals, 0)
}

/// Decimals of the CSV and JSON numbers: covariances to 1e-6 of the unit squared, lengths
/// to 0.1 mm, angles to 1e-6 deg.
const COV_DECIMALS: usize = 6;
const LENGTH_DECIMALS: usize = 4;
const ANGLE_DECIMALS: usize = 6;

fn decimals(column: usize) -> usize {
    match column {
        0..=5 => COV_DECIMALS,
        11 => ANGLE_DECIMALS,
        _ => LENGTH_DECIMALS,
    }
}

fn head_values(c: &crate::core::budget::ipm::StationCovariance, unit: LengthUnit) -> [f64; 3] {
    [
        c.md_m / unit.metres(),
        c.inclination_rad.to_degrees(),
        crate::units::wrap_360(c.azimuth_rad.to_degrees()),
    ]
}

fn write_csv(w: &mut dyn Write, r: &CovReport) -> Result<()> {
    let mut header: Vec<String> = r.head_names().to_vec();
    header.extend(covariance_names(r.unit));
    writeln!(w, "{}", header.join(","))?;
    for c in &r.cov.stations {
        let mut cells: Vec<String> = head_values(c, r.unit)
            .iter()
            .zip([LENGTH_DECIMALS, ANGLE_DECIMALS, ANGLE_DECIMALS])
            .map(|(x, d)| csv_number(*x, d))
            .collect();
        cells.extend(
            covariance_values(c, r.unit, r.scale)
                .iter()
                .enumerate()
                .map(|(j, x)| csv_number(*x, decimals(j))),
        );
        writeln!(w, "{}", cells.join(","))?;
    }
    Ok(())
}

/// A JSON number rounded to `decimals` places; `null` when not finite.
fn json_number(x: f64, decimals: usize) -> serde_json::Value {
    crate::io::number::parse_f64(&csv_number(x, decimals))
        .and_then(serde_json::Number::from_f64)
        .map_or(serde_json::Value::Null, serde_json::Value::Number)
}

fn write_json(w: &mut dyn Write, r: &CovReport) -> Result<()> {
    use serde_json::{json, Map, Value};
    let u = r.unit.suffix();
    let head = r.head_names();
    let names = covariance_names(r.unit);
    let stations: Vec<Value> = r
        .cov
        .stations
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut m = Map::new();
            for ((k, x), d) in
                head.iter()
                    .zip(head_values(c, r.unit))
                    .zip([LENGTH_DECIMALS, ANGLE_DECIMALS, ANGLE_DECIMALS])
            {
                m.insert(k.clone(), json_number(x, d));
            }
            for (j, (k, x)) in names.iter().zip(covariance_values(c, r.unit, r.scale)).enumerate() {
                m.insert(k.clone(), json_number(x, decimals(j)));
            }
            if let Some(Some(v)) = r.validity.get(i) {
                m.insert("linear_model".into(), json!(v.name()));
            }
            if let Some(Some(u)) = r.cov.undefined.get(i) {
                m.insert("undefined".into(), json!(undefined_reason(u, r.unit)));
            }
            Value::Object(m)
        })
        .collect();
    let terms: Vec<Value> = r
        .shares()
        .iter()
        .map(|s| {
            json!({
                "name": s.name,
                format!("horizontal_{u}2"): json_number(s.horizontal, COV_DECIMALS),
                format!("vertical_{u}2"): json_number(s.vertical, COV_DECIMALS),
                "share_horizontal": json_number(s.share, 6),
            })
        })
        .collect();
    let doc = json!({
        "model": r.model.name,
        "latitude_deg": r.latitude_deg,
        "gravity_mps2": json_number(r.gravity_mps2, 6),
        "confidence": r.confidence,
        "ellipse_scale": json_number(r.scale, 6),
        "stations": stations,
        "terms_at_td": terms,
    });
    serde_json::to_writer(&mut *w, &doc)?;
    writeln!(w)?;
    Ok(())
}

fn write_table(w: &mut dyn Write, r: &CovReport) -> Result<()> {
    let mut headers: Vec<String> = r.head_names().to_vec();
    headers.extend(sigma_names(r.unit));
    let cell = |x: f64| {
        if x.is_finite() {
            format!("{x:.2}")
        } else {
            "undefined".into()
        }
    };
    let rows: Vec<Vec<String>> = r
        .cov
        .stations
        .iter()
        .map(|c| {
            head_values(c, r.unit)
                .into_iter()
                .chain(sigma_values(c, r.unit, r.scale))
                .map(cell)
                .collect()
        })
        .collect();
    let h: Vec<&str> = headers.iter().map(String::as_str).collect();
    w.write_all(render_table(&h, &rows).as_bytes())?;
    if let Some((k, u)) = r.cov.first_undefined() {
        writeln!(
            w,
            "undefined from MD {:.2} {}: {}",
            r.cov.stations[k].md_m / r.unit.metres(),
            r.unit.suffix(),
            undefined_reason(u, r.unit)
        )?;
    }
    let what = match r.confidence {
        Some(p) => format!("ellipse axes at {:.1} % (x{:.3}); sigmas 1 sigma", 100.0 * p, r.scale),
        None => "1 sigma".to_string(),
    };
    writeln!(
        w,
        "\nmodel {}, latitude {:.4} deg, gravity {:.5} m/s2; {what}",
        r.model.name, r.latitude_deg, r.gravity_mps2
    )?;
    let shares = r.shares();
    let top: Vec<String> = shares
        .iter()
        .take(5)
        .filter(|s| s.share > 0.0)
        .map(|s| format!("{} {:.1} %", s.name, 100.0 * s.share))
        .collect();
    if !top.is_empty() {
        writeln!(
            w,
            "largest terms at TD (share of the horizontal variance): {}",
            top.join(", ")
        )?;
    }
    Ok(())
}
