//! `budget --stations FILE --model MODEL`: the position covariance along a well under an
//! ISCWSA / SPE 90408 error model (docs/COVARIANCE.md), with sigma TVD, lateral and high
//! side and the horizontal error ellipse at every station, and which terms dominate at TD.
//!
//! JSON (docs/CLI.md): `{"model", "latitude_deg", "gravity_mps2", "confidence", "ellipse_scale",
//! "stations": [{"md_m", "inclination_deg", "azimuth_deg", "cov_nn_m2", "cov_ne_m2",
//! "cov_nv_m2", "cov_ee_m2", "cov_ev_m2", "cov_vv_m2", "sigma_tvd_m", "sigma_lateral_m",
//! "sigma_highside_m", "ellipse_major_m", "ellipse_minor_m", "ellipse_azimuth_deg", "undefined"}],
//! "terms_at_td": [{"name", "horizontal_m2", "vertical_m2", "share_horizontal"}]}` ([`CovarianceDoc`],
//! full precision; `_ft`, `_ft2` in feet: `--length-unit`, default the stations
//! file's unit). Covariances and sigmas are 1 sigma; `--confidence P` scales the ellipse
//! axes only, by `sqrt(-2 ln(1 - P))`. The CSV rounds (its `# rounded` line says how) and
//! opens with the stations file's metadata.
//!
//! A station whose covariance is not finite (a formula that is not a number there, a
//! magnitude that overflows) is undefined: every covariance, sigma and ellipse figure of it
//! is null in JSON, empty in CSV, `undefined` in the table, its JSON row says why
//! (`undefined`), and the command, once the output is written, fails (exit status 1) with
//! the reason.

use super::units;
use super::Args;
use crate::cmd::Format;
use crate::core::budget::ipm::{confidence_scale_2d, covariance_with_terms, CompiledModel, Covariances};
use crate::core::budget::station::{linear_validity, BudgetOptions, LinearValidity, StationAttitude};
use crate::core::trajectory::SurveyStation;
use crate::io::error_model::{
    covariance_names, covariance_values, first_implausible, implausible, load_model, probe_spec, sigma_names,
    sigma_values, site, undefined_error, undefined_reason, well_latitude,
};
use crate::io::meta::Metadata;
use crate::io::output::{emit, render_table};
use crate::io::stations_file::{read_stations, LengthUnit};
use anyhow::{bail, Context, Result};
use schemars::JsonSchema;
use serde::Serialize;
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
    let unit = args.length.or_input(table.unit);
    let latitude_deg = well_latitude(&table, &name, common.latitude)?;
    let stations: Vec<SurveyStation> = table.rows.iter().map(SurveyStation::from).collect();
    let site = site(latitude_deg, &model);
    let cov = covariance_with_terms(&stations, &model, &site, true).with_context(|| name.clone())?;
    // A covariance that is not finite is undefined: printed as such, said here, and the
    // exit status 1 once the output is written (below).
    let undefined = cov.first_undefined().map(|(k, u)| {
        let count = cov.undefined.iter().filter(|u| u.is_some()).count();
        undefined_error(u, cov.stations[k].md_m, count, unit)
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
                md / unit.metres(),
                unit.suffix(),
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
                stations[k].md_m / unit.metres(),
                unit.suffix(),
                validity[k].and_then(LinearValidity::why).unwrap_or_default()
            ),
        );
    }
    let report = CovReport {
        validity: &validity,
        model: &model,
        metadata: &table.metadata,
        unit,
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
    /// The stations file's metadata (the CSV carries it on).
    metadata: &'a Metadata,
    /// The output's length unit (`--length-unit`, else the stations file's).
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

/// A number for CSV: `decimals` places, trailing zeros dropped, no negative zero; empty
/// when not finite.
fn csv_number(x: f64, decimals: usize) -> String {
    if !x.is_finite() {
        return String::new();
    }
    crate::io::number::trimmed(x, decimals, 0)
}

/// Decimals of the CSV numbers (JSON has them in full): covariances to 1e-6 of the unit
/// squared, lengths to 1e-4 of the unit, angles to 1e-6 deg.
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
    let u = r.unit.suffix();
    let rounded = format!(
        "covariances to 1e-{COV_DECIMALS} {u}2, lengths to 1e-{LENGTH_DECIMALS} {u}, angles to \
         1e-{ANGLE_DECIMALS} deg (--format json: full precision)"
    );
    units::csv_metadata(r.metadata, r.latitude_deg, r.unit, Some(&rounded)).write_to(w)?;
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

units::unit_row! {
    /// One station of `budget --model` (docs/COVARIANCE.md): its depth and direction, the
    /// NEV covariance (1 sigma, the unit squared), sigma TVD, lateral and high side, and the
    /// horizontal ellipse (axes times `ellipse_scale`; azimuth of the major axis in [0,
    /// 180) deg). Null where the covariance is undefined (`undefined` says why).
    pub enum CovStation { CovStationM, CovStationFt } {
        md as "md_m" | "md_ft": f64,
        inclination_deg: f64,
        azimuth_deg: f64,
        cov_nn as "cov_nn_m2" | "cov_nn_ft2": Option<f64>,
        cov_ne as "cov_ne_m2" | "cov_ne_ft2": Option<f64>,
        cov_nv as "cov_nv_m2" | "cov_nv_ft2": Option<f64>,
        cov_ee as "cov_ee_m2" | "cov_ee_ft2": Option<f64>,
        cov_ev as "cov_ev_m2" | "cov_ev_ft2": Option<f64>,
        cov_vv as "cov_vv_m2" | "cov_vv_ft2": Option<f64>,
        sigma_tvd as "sigma_tvd_m" | "sigma_tvd_ft": Option<f64>,
        sigma_lateral as "sigma_lateral_m" | "sigma_lateral_ft": Option<f64>,
        sigma_highside as "sigma_highside_m" | "sigma_highside_ft": Option<f64>,
        ellipse_major as "ellipse_major_m" | "ellipse_major_ft": Option<f64>,
        ellipse_minor as "ellipse_minor_m" | "ellipse_minor_ft": Option<f64>,
        ellipse_azimuth_deg: Option<f64>,
        /// `--model probe`: whether the probe's linear model holds here (`holds`,
        /// `nonlinear`, `ambiguous`); absent with a model file.
        #[serde(skip_serializing_if = "Option::is_none")]
        linear_model: Option<&'static str>,
        /// Why the covariance is undefined here; absent where it is defined.
        #[serde(skip_serializing_if = "Option::is_none")]
        undefined: Option<String>,
    }
}

units::unit_row! {
    /// One term of the model at TD: its horizontal (NN + EE) and vertical (VV) variance,
    /// the unit squared, and its share of the total horizontal variance.
    pub enum TermAtTd { TermAtTdM, TermAtTdFt } {
        name: String,
        horizontal as "horizontal_m2" | "horizontal_ft2": Option<f64>,
        vertical as "vertical_m2" | "vertical_ft2": Option<f64>,
        share_horizontal: Option<f64>,
    }
}

/// `budget --stations FILE --model MODEL --format json` (docs/schema/budget-covariance.schema.json).
#[derive(Debug, Serialize, JsonSchema)]
pub struct CovarianceDoc {
    /// The model's name.
    pub model: String,
    pub latitude_deg: f64,
    pub gravity_mps2: f64,
    /// `--confidence`: the ellipses' probability content (null: 1-sigma axes).
    pub confidence: Option<f64>,
    /// The factor on the 1-sigma ellipse axes, `sqrt(-2 ln(1 - confidence))` (1 without).
    pub ellipse_scale: f64,
    /// The north the azimuths refer to: always `true` (the error models take true azimuths).
    pub north_reference: &'static str,
    pub stations: Vec<CovStation>,
    /// The terms at the last station, largest horizontal variance first.
    pub terms_at_td: Vec<TermAtTd>,
}

fn document(r: &CovReport) -> CovarianceDoc {
    let stations = r
        .cov
        .stations
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let [md, inclination_deg, azimuth_deg] = head_values(c, r.unit);
            let v: Vec<Option<f64>> = covariance_values(c, r.unit, r.scale)
                .into_iter()
                .map(units::finite)
                .collect();
            let row = CovStationM {
                md,
                inclination_deg,
                azimuth_deg,
                cov_nn: v[0],
                cov_ne: v[1],
                cov_nv: v[2],
                cov_ee: v[3],
                cov_ev: v[4],
                cov_vv: v[5],
                sigma_tvd: v[6],
                sigma_lateral: v[7],
                sigma_highside: v[8],
                ellipse_major: v[9],
                ellipse_minor: v[10],
                ellipse_azimuth_deg: v[11],
                linear_model: r.validity.get(i).copied().flatten().map(LinearValidity::name),
                undefined: r
                    .cov
                    .undefined
                    .get(i)
                    .and_then(Option::as_ref)
                    .map(|u| undefined_reason(u, r.unit)),
            };
            CovStation::new(r.unit, row)
        })
        .collect();
    let terms_at_td = r
        .shares()
        .iter()
        .map(|s| {
            TermAtTd::new(
                r.unit,
                TermAtTdM {
                    name: s.name.to_string(),
                    horizontal: units::finite(s.horizontal),
                    vertical: units::finite(s.vertical),
                    share_horizontal: units::finite(s.share),
                },
            )
        })
        .collect();
    CovarianceDoc {
        model: r.model.name.clone(),
        latitude_deg: r.latitude_deg,
        gravity_mps2: r.gravity_mps2,
        confidence: r.confidence,
        north_reference: "true",
        ellipse_scale: r.scale,
        stations,
        terms_at_td,
    }
}

fn write_json(w: &mut dyn Write, r: &CovReport) -> Result<()> {
    Ok(crate::io::json::write(w, &document(r))?)
}

fn write_table(w: &mut dyn Write, r: &CovReport) -> Result<()> {
    let mut headers: Vec<String> = r.head_names().to_vec();
    headers.extend(sigma_names(r.unit));
    let cell = |x: f64| {
        if x.is_finite() {
            crate::io::number::fixed(x, 2)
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
        "\nmodel {}, latitude {:.4} deg, gravity {:.5} m/s2; {what}; rounded to 0.01 (--format json: \
         full precision)",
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
