//! Position covariance along a well from an error model (the ISCWSA method: Williamson,
//! SPE 67616, 2000; the gyro terms of Torkildsen et al., SPE 90408, 2004).
//!
//! Every error term of a model (see [`super::model`]) is a source with a 1-sigma magnitude
//! `sigma` and three weighting functions: how a unit of it moves the measured depth,
//! inclination and azimuth of a station, `w_k = (wD, wI, wA)`. A station's error `sigma w_k`
//! moves the position of every station below it through the two courses that meet at it.
//!
//! # Propagation (SPE 67616 eqs. 5-11, balanced-tangential derivatives)
//! With stations `k = 0..n` (station 0 the tie-on), `t_k = (sin I cos A, sin I sin A, cos I)`,
//! `h_k = (cos I cos A, cos I sin A, -sin I)` and `l_k = (-sin I sin A, sin I cos A, 0)`
//! (the derivatives of the course direction in inclination and azimuth), the derivatives of
//! the two courses that meet at station k are
//!
//! ```text
//! d(r_k - r_{k-1})/d(D, I, A)_k = ( (t_{k-1} + t_k)/2,  (D_k - D_{k-1})/2 h_k,  (D_k - D_{k-1})/2 l_k )
//! d(r_{k+1} - r_k)/d(D, I, A)_k = (-(t_k + t_{k+1})/2,  (D_{k+1} - D_k)/2 h_k,  (D_{k+1} - D_k)/2 l_k )
//! ```
//!
//! so the error vector of station k on every station below it is
//! `e_k = sigma [ wD (t_{k-1} - t_{k+1})/2 + (wI h_k + wA l_k) (D_{k+1} - D_{k-1})/2 ]`, and on
//! station k itself (the last station of interest, only the course above it)
//! `e*_k = sigma [ wD (t_{k-1} + t_k)/2 + (wI h_k + wA l_k) (D_k - D_{k-1})/2 ]`.
//! The covariance at station K is, per term,
//!
//! - **random**: `sum_{k<K} e_k e_k^T + e*_K e*_K^T`,
//! - **systematic, well, global**: `(sum_{k<K} e_k + e*_K)(...)^T` (one survey: the three
//!   modes differ only in how several surveys or wells combine, which is outside a single
//!   well's covariance);
//!
//! and the model's covariance is the sum over its terms. The tie-on (station 0: MD 0 at the
//! origin, or the first station when it is at MD 0) is known exactly and carries no error.
//! Its direction is not measured, though: the first course takes station 1's, so station 1's
//! inclination and azimuth errors swing the whole first course (`D_1 - D_0` in place of
//! `(D_1 - D_0)/2` in both forms; the ISCWSA convention that reproduces the SPE 90408
//! Appendix E values at the bottom of the vertical sections, e.g. EE 18 m^2 at 1200 m of
//! well #1, not 17).
//!
//! # Near the vertical (ISCWSA "singularity")
//! A term whose azimuth weight carries `1 / sin I` (the MIS3/MIS4-style misalignments) is
//! undefined at a vertical station, where the position effect is finite. A term that gives
//! `north_singularity` / `east_singularity` formulas has, at stations with
//! `I < VERTICAL_INC_LIMIT_RAD`, the error vector
//! `e_k = sigma (D_{k+1} - D_{k-1})/2 (N, E, 0)` and `e*_k = sigma (D_k - D_{k-1})/2 (N, E, 0)`,
//! which are the limits of the general form (for MIS3, `wI h + wA l -> (1, 0, 0)` as I -> 0).
//!
//! # Inclination windows and the stationary/continuous switch (SPE 90408 appendix C)
//! - `inc_min_deg`/`inc_max_deg` alone: the term acts where `inc_min <= I <= inc_max`.
//! - `carry_above_max`: below `inc_max` the term acts (a stationary-gyro term); above it the
//!   weight is frozen at its value at the switch (the initialisation error a continuous
//!   section inherits, box 12).
//! - `carry_only`: zero at and below `inc_min`, the switch value above it (the systematic
//!   seed a random stationary term leaves in the continuous section, box 9).
//! - the switch value is the weight evaluated where the hole passes the switch inclination:
//!   the direction is interpolated along the minimum-curvature arc of the course that
//!   crosses it (box 9 `act_init_inc`; a station rarely lands on it).
//! - when the model's `xy_static_gyro_end_inc` (rad) is 0 or more, a hole that drops back
//!   below the switch and builds again is **re-initialised**: every continuous section
//!   carries the value of its own crossing, the `carry_only` seeds of different sections
//!   are independent (their covariances add), and so are the continuous random walks
//!   (`XY_Gyro_Random_Walk`). A negative value means an initialisation at the first station
//!   (an XYZ system): one section, the first crossing.
//!
//! # Continuous gyro terms (SPE 90408 tables 6, 7)
//! An azimuth formula that names its own previous value (`XY_Gyro_Drift`, `XYZ_Gyro_Drift`,
//! `XY_Gyro_Random_Walk`, `XYZ_Gyro_Random_Walk`) is a running integral along the run:
//! drift `h_k = h_{k-1} + (D_k - D_{k-1}) / (GXYRunningSpeed sin I_mean)` (hours), random
//! walk `h_k = sqrt(h_{k-1}^2 + ...)` (sqrt of hours). It runs while `I > xy_static_gyro_end_inc`
//! (or inside its own inclination window when it has one) and restarts from zero below.
//!
//! # Units
//! SI inside: metres, radians. A term's magnitude is converted from its `units`: `deg` to
//! rad, `deg/hr` to rad/h, `deg/sqr(hr)` to rad/sqrt(h); `m`, `m/s2`, `-`, `1/m` as they
//! are; `ft` and `1/ft` to metres. So `EarthRate` is in rad/h (15.041067 deg/h), a rate term
//! over `EarthRate` is a ratio (radians of azimuth per unit), and a rate term times hours of
//! running (continuous terms) is radians too. `GXYRunningSpeed` is in m/h, `Gfield` m/s^2,
//! `Latitude` rad.

use super::expr::{Expr, ExprError, Operand, N_SLOTS};
use super::model::{ModelSpec, Propagation, TermSpec};
use crate::core::earth::{Site, EARTH_RATE_RPS};
use crate::core::trajectory::{self, SurveyStation};
use crate::units::FOOT_M;
use nalgebra::{Matrix3, Vector3};
use std::fmt;

/// Below this inclination a station is vertical for the singularity forms (rad).
pub const VERTICAL_INC_LIMIT_RAD: f64 = 1e-4;

// The variable slots of the formulas (see `expr`): filled per station.
const S_INC: usize = 0;
const S_AZT: usize = 1;
const S_MD: usize = 2;
const S_TVD: usize = 3;
const S_INC_PREV: usize = 4;
const S_MD_PREV: usize = 5;
const S_AZT_PREV: usize = 6;
const S_LATITUDE: usize = 7;
const S_GFIELD: usize = 8;
const S_RECUR: usize = 9;

/// The formula names read from a station's slots.
const SLOT_NAMES: [(&str, usize); 9] = [
    ("Inc", S_INC),
    ("AzT", S_AZT),
    ("MD", S_MD),
    ("TVD", S_TVD),
    ("IncPrev", S_INC_PREV),
    ("MDPrev", S_MD_PREV),
    ("AzTPrev", S_AZT_PREV),
    ("Latitude", S_LATITUDE),
    ("Gfield", S_GFIELD),
];

/// The names of a continuous term's own previous value, and whether it is a random walk.
const RECURRENT_NAMES: [(&str, bool); 6] = [
    ("XY_Gyro_Drift", false),
    ("XYZ_Gyro_Drift", false),
    ("Z_Gyro_Drift", false),
    ("XY_Gyro_Random_Walk", true),
    ("XYZ_Gyro_Random_Walk", true),
    ("Z_Gyro_Random_Walk", true),
];

/// Earth rate in rad/h, the unit of `EarthRate` in formulas.
const EARTH_RATE_RAD_PER_H: f64 = EARTH_RATE_RPS * 3600.0;

/// Why a model could not be compiled: where, in which term and formula, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    /// The model's source (file name).
    pub source: String,
    /// The term, when the problem is in one.
    pub term: Option<String>,
    /// The formula and the place in it, when the problem is in one.
    pub formula: Option<Box<FormulaAt>>,
    pub message: String,
}

/// A place in a formula of a model file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FormulaAt {
    /// The formula field (`azimuth_formula`, ...).
    pub field: &'static str,
    /// The formula text.
    pub formula: String,
    /// 1-based character position in the formula.
    pub position: usize,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.source)?;
        if let Some(t) = &self.term {
            write!(f, ": term {t}")?;
        }
        if let Some(at) = &self.formula {
            write!(f, ": {} \"{}\" at character {}", at.field, at.formula, at.position)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ModelError {}

/// Why a covariance could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IpmError {
    #[error(transparent)]
    Trajectory(#[from] trajectory::TrajectoryError),
    #[error("the site {quantity} is {value}; expected a finite number")]
    BadSite { quantity: &'static str, value: f64 },
}

/// How a term's inclination window acts (module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Window {
    /// Acts where `lo <= I <= hi` (the whole range when neither is given).
    Range { lo: f64, hi: f64 },
    /// Zero below `lo`, live to `hi`, frozen at the switch value above `hi`.
    CarryAbove { lo: f64, hi: f64 },
    /// Zero at and below `lo`, the switch value above it.
    CarryOnly { lo: f64 },
}

/// How a continuous term's running integral is gated.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Run {
    /// Runs while `I > gate` (`xy_static_gyro_end_inc`), restarts from zero below.
    Gate(f64),
    /// Runs inside its window; frozen above it when `carry`, restarts below.
    Zoned { lo: f64, hi: f64, carry: bool },
}

/// One term, compiled.
#[derive(Debug, Clone)]
struct Term {
    name: String,
    /// The magnitude and units as the model gives them (for messages).
    value: f64,
    units: String,
    propagation: Propagation,
    /// The magnitude in the radian-based units of the module documentation.
    sigma: f64,
    depth: Expr,
    inclination: Expr,
    azimuth: Expr,
    north_sing: Option<Expr>,
    east_sing: Option<Expr>,
    window: Window,
    /// A continuous term (its azimuth formula reads its own previous value).
    run: Option<Run>,
    /// Covariances of the continuous sections add (independent seeds per initialisation).
    rss_sections: bool,
    /// Every continuous section carries its own switch value (re-initialisation).
    per_section: bool,
}

/// An error model compiled for evaluation.
#[derive(Debug, Clone)]
pub struct CompiledModel {
    terms: Vec<Term>,
    /// Gravity from the model's `gfield_mps2` parameter, overriding the site's.
    gfield_mps2: Option<f64>,
    /// The model's short name (metadata `short_name`), else the source name.
    pub name: String,
}

/// The covariance of one station.
///
/// # Units
/// Metres and radians; NEV = north, east, vertical (down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationCovariance {
    pub md_m: f64,
    pub inclination_rad: f64,
    pub azimuth_rad: f64,
    pub north_m: f64,
    pub east_m: f64,
    pub tvd_m: f64,
    /// NEV covariance, m^2, 1 sigma.
    pub cov_nev_m2: Matrix3<f64>,
}

/// A horizontal error ellipse.
///
/// # Units
/// Semi-axes in metres (scaled as asked); `azimuth_major_rad` of the major axis, clockwise
/// from north, in [0, pi).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    pub semi_major_m: f64,
    pub semi_minor_m: f64,
    pub azimuth_major_rad: f64,
}

impl Ellipse {
    /// The ellipse of the north/east block of an NEV covariance, axes multiplied by `scale`
    /// (1 for 1 sigma, [`confidence_scale_2d`] for a probability content).
    ///
    /// # Units
    /// `cov` in m^2 (NEV); see [`Ellipse`].
    pub fn from_cov(cov: &Matrix3<f64>, scale: f64) -> Ellipse {
        let (nn, ne, ee) = (cov[(0, 0)], cov[(0, 1)], cov[(1, 1)]);
        let mean = 0.5 * (nn + ee);
        let radius = (0.5 * (nn - ee)).hypot(ne);
        // The major axis of [[nn, ne], [ne, ee]] is at 0.5 atan2(2 ne, nn - ee) from north.
        let mut az = 0.5 * (2.0 * ne).atan2(nn - ee);
        if az < 0.0 {
            az += std::f64::consts::PI;
        }
        if az >= std::f64::consts::PI {
            az -= std::f64::consts::PI;
        }
        if ![nn, ne, ee].iter().all(|x| x.is_finite()) {
            // An undefined block has no ellipse: every figure undefined, never 0.
            return Ellipse {
                semi_major_m: f64::NAN,
                semi_minor_m: f64::NAN,
                azimuth_major_rad: f64::NAN,
            };
        }
        Ellipse {
            semi_major_m: scale * sigma_of_variance(mean + radius),
            semi_minor_m: scale * sigma_of_variance(mean - radius),
            azimuth_major_rad: az,
        }
    }
}

/// The sigma of a variance: its square root, a rounding below 0 taken as 0, and NaN or
/// infinity kept as they are (an undefined variance has an undefined sigma, never 0:
/// `f64::max` would turn NaN into 0).
pub fn sigma_of_variance(v: f64) -> f64 {
    if v.is_nan() {
        f64::NAN
    } else {
        v.max(0.0).sqrt()
    }
}

/// The factor from 1-sigma axes to the ellipse holding probability `p` of a 2-D normal:
/// `sqrt(chi2_2(p)) = sqrt(-2 ln(1 - p))` (2.4477 for 95 %). `None` unless `0 < p < 1`.
pub fn confidence_scale_2d(p: f64) -> Option<f64> {
    (p > 0.0 && p < 1.0).then(|| (-2.0 * (1.0 - p).ln()).sqrt())
}

impl StationCovariance {
    /// Whether every element of the covariance is a finite number. Where one is not, the
    /// covariance is undefined and so is every sigma and ellipse of it (NaN).
    pub fn is_defined(&self) -> bool {
        self.cov_nev_m2.iter().all(|x| x.is_finite())
    }

    /// Sigma of the true vertical depth, m (NaN where the covariance is undefined).
    pub fn sigma_tvd_m(&self) -> f64 {
        if !self.is_defined() {
            return f64::NAN;
        }
        sigma_of_variance(self.cov_nev_m2[(2, 2)])
    }

    /// The horizontal ellipse, axes times `scale` (see [`Ellipse::from_cov`]).
    pub fn ellipse(&self, scale: f64) -> Ellipse {
        Ellipse::from_cov(&self.cov_nev_m2, scale)
    }

    /// Sigma along the lateral direction (horizontal, right of the hole direction:
    /// `(-sin A, cos A, 0)`), m.
    pub fn sigma_lateral_m(&self) -> f64 {
        let (sa, ca) = self.azimuth_rad.sin_cos();
        sigma_along(&self.cov_nev_m2, &Vector3::new(-sa, ca, 0.0))
    }

    /// Sigma along the high side (normal to the hole in its vertical plane, pointing up:
    /// `(cos I cos A, cos I sin A, -sin I)`), m.
    pub fn sigma_highside_m(&self) -> f64 {
        let (si, ci) = self.inclination_rad.sin_cos();
        let (sa, ca) = self.azimuth_rad.sin_cos();
        sigma_along(&self.cov_nev_m2, &Vector3::new(ci * ca, ci * sa, -si))
    }

    /// Sigma along the hole (`(sin I cos A, sin I sin A, cos I)`), m.
    pub fn sigma_along_hole_m(&self) -> f64 {
        let (si, ci) = self.inclination_rad.sin_cos();
        let (sa, ca) = self.azimuth_rad.sin_cos();
        sigma_along(&self.cov_nev_m2, &Vector3::new(si * ca, si * sa, ci))
    }
}

/// Sigma along the unit vector `u`; NaN where any element of `cov` is not finite.
fn sigma_along(cov: &Matrix3<f64>, u: &Vector3<f64>) -> f64 {
    if !cov.iter().all(|x| x.is_finite()) {
        return f64::NAN;
    }
    sigma_of_variance(u.dot(&(cov * u)))
}

/// The magnitude factor from a term's `units` to the radian-based units (module docs).
fn unit_scale(units: &str) -> Option<f64> {
    let deg = std::f64::consts::PI / 180.0;
    let u: String = units
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect::<String>()
        .to_ascii_lowercase();
    Some(match u.as_str() {
        "deg" => deg,
        "deg/hr" | "deg/h" => deg,
        "deg/sqr(hr)" | "deg/sqrt(hr)" | "deg/rt(hr)" | "deg/sqrt(h)" => deg,
        "rad" | "rad/hr" | "rad/h" | "rad/sqrt(hr)" | "rad/sqrt(h)" => 1.0,
        "m" | "m/s2" | "m/s^2" | "-" | "" | "1/m" => 1.0,
        "ft" => FOOT_M,
        "1/ft" => 1.0 / FOOT_M,
        _ => return None,
    })
}

impl CompiledModel {
    /// Compiles every formula of `spec`; `source` names the model in errors.
    ///
    /// Names a formula may use (case-insensitive): `Inc`, `AzT`, `MD`, `TVD`, `IncPrev`,
    /// `MDPrev`, `AzTPrev`, `Latitude` (rad), `Gfield` (m/s^2), `EarthRate` (rad/h),
    /// `NoiseReductionFactor` (parameter `noise_reduction_factor`, default 1),
    /// `GXYRunningSpeed` (parameter `gxy_running_speed`, m/h), every parameter by its own
    /// name, and in an azimuth formula the term's own previous value by one of the
    /// continuous names (module documentation).
    pub fn compile(spec: &ModelSpec, source: &str) -> Result<CompiledModel, ModelError> {
        let err = |term: Option<&TermSpec>, message: String| ModelError {
            source: source.to_string(),
            term: term.map(|t| t.name.clone()),
            formula: None,
            message,
        };
        for (k, v) in &spec.parameters {
            if !v.is_finite() {
                return Err(err(
                    None,
                    format!("parameter {k} is {}; expected a finite number", crate::error::Short(*v)),
                ));
            }
        }
        let param = |name: &str| {
            spec.parameters
                .iter()
                .find(|(k, _)| k.eq_ignore_ascii_case(name))
                .map(|(_, v)| *v)
        };
        let end_inc = param("xy_static_gyro_end_inc");
        let per_section_regime = end_inc.is_some_and(|g| g >= 0.0);
        let gfield_mps2 = param("gfield_mps2").or_else(|| param("gfield"));
        if let Some(g) = gfield_mps2 {
            if g <= 0.0 {
                return Err(err(
                    None,
                    format!(
                        "parameter gfield_mps2 is {}; expected a positive number",
                        crate::error::Short(g)
                    ),
                ));
            }
        }

        let mut terms = Vec::with_capacity(spec.terms.len());
        for t in &spec.terms {
            if !t.value.is_finite() {
                return Err(err(
                    Some(t),
                    format!("value is {}; expected a finite number", crate::error::Short(t.value)),
                ));
            }
            let scale = unit_scale(&t.units).ok_or_else(|| {
                err(
                    Some(t),
                    format!(
                        "unknown units \"{}\" (known: deg, deg/hr, deg/sqr(hr), rad, m, ft, m/s2, -, 1/m, 1/ft)",
                        t.units
                    ),
                )
            })?;
            let deg = |x: Option<f64>, what: &str| -> Result<Option<f64>, ModelError> {
                match x {
                    Some(v) if !v.is_finite() => Err(err(
                        Some(t),
                        format!("{what} is {}; expected a finite number", crate::error::Short(v)),
                    )),
                    Some(v) => Ok(Some(v.to_radians())),
                    None => Ok(None),
                }
            };
            let lo = deg(t.inc_min_deg, "inc_min_deg")?;
            let hi = deg(t.inc_max_deg, "inc_max_deg")?;

            let mut recurrent: Option<bool> = None;
            let mut compile_field = |field: &'static str, formula: &str, allow_recur: bool| {
                let mut resolve = |name: &str| -> Option<Operand> {
                    let is = |s: &str| name.eq_ignore_ascii_case(s);
                    if let Some(&(_, slot)) = SLOT_NAMES.iter().find(|(n, _)| is(n)) {
                        return Some(Operand::Slot(slot));
                    }
                    if is("EarthRate") {
                        return Some(Operand::Const(EARTH_RATE_RAD_PER_H));
                    }
                    if is("NoiseReductionFactor") {
                        return Some(Operand::Const(param("noise_reduction_factor").unwrap_or(1.0)));
                    }
                    if is("GXYRunningSpeed") {
                        return param("gxy_running_speed").map(Operand::Const);
                    }
                    if allow_recur {
                        if let Some(&(_, walk)) = RECURRENT_NAMES.iter().find(|(n, _)| is(n)) {
                            recurrent = Some(walk);
                            return Some(Operand::Slot(S_RECUR));
                        }
                    }
                    param(name).map(Operand::Const)
                };
                Expr::compile(formula, &mut resolve).map_err(|e: ExprError| ModelError {
                    source: source.to_string(),
                    term: Some(t.name.clone()),
                    formula: Some(Box::new(FormulaAt {
                        field,
                        formula: formula.to_string(),
                        position: e.position,
                    })),
                    message: e.message,
                })
            };
            let depth = compile_field("depth_formula", &t.depth_formula, false)?;
            let inclination = compile_field("inclination_formula", &t.inclination_formula, false)?;
            let azimuth = compile_field("azimuth_formula", &t.azimuth_formula, true)?;
            let north_sing = match &t.north_singularity {
                Some(f) => Some(compile_field("north_singularity", f, false)?),
                None => None,
            };
            let east_sing = match &t.east_singularity {
                Some(f) => Some(compile_field("east_singularity", f, false)?),
                None => None,
            };

            if t.carry_only && t.carry_above_max {
                return Err(err(Some(t), "carry_only and carry_above_max exclude each other".into()));
            }
            let window = if t.carry_only {
                Window::CarryOnly {
                    lo: lo.ok_or_else(|| err(Some(t), "carry_only needs inc_min_deg (the switch)".into()))?,
                }
            } else if t.carry_above_max {
                Window::CarryAbove {
                    lo: lo.unwrap_or(f64::NEG_INFINITY),
                    hi: hi.ok_or_else(|| err(Some(t), "carry_above_max needs inc_max_deg (the switch)".into()))?,
                }
            } else {
                Window::Range {
                    lo: lo.unwrap_or(f64::NEG_INFINITY),
                    hi: hi.unwrap_or(f64::INFINITY),
                }
            };
            let run = recurrent.map(|_| {
                if lo.is_some() || hi.is_some() {
                    Run::Zoned {
                        lo: lo.unwrap_or(f64::NEG_INFINITY),
                        hi: hi.unwrap_or(f64::INFINITY),
                        carry: t.carry_above_max,
                    }
                } else {
                    Run::Gate(end_inc.unwrap_or(f64::NEG_INFINITY))
                }
            });
            let walk = recurrent == Some(true);
            let is_xy_walk = t.azimuth_formula.to_ascii_lowercase().contains("xy_gyro_random_walk")
                && !t.azimuth_formula.to_ascii_lowercase().contains("xyz_gyro_random_walk");
            terms.push(Term {
                name: t.name.clone(),
                value: t.value,
                units: t.units.clone(),
                propagation: t.propagation_mode,
                sigma: t.value * scale,
                depth,
                inclination,
                azimuth,
                north_sing,
                east_sing,
                window: if run.is_some() {
                    Window::Range {
                        lo: f64::NEG_INFINITY,
                        hi: f64::INFINITY,
                    }
                } else {
                    window
                },
                run,
                rss_sections: per_section_regime && ((t.carry_only && run.is_none()) || (walk && is_xy_walk)),
                per_section: per_section_regime,
            });
        }
        let name = spec
            .metadata
            .get("short_name")
            .and_then(|v| v.as_str())
            .map_or_else(|| source.to_string(), str::to_string);
        Ok(CompiledModel {
            terms,
            gfield_mps2,
            name,
        })
    }

    /// The number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether the model has no terms.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// The terms' names, in the model's order.
    pub fn term_names(&self) -> impl Iterator<Item = &str> {
        self.terms.iter().map(|t| t.name.as_str())
    }

    /// The gravity the model prescribes (`gfield_mps2` parameter), if any.
    pub fn gfield_mps2(&self) -> Option<f64> {
        self.gfield_mps2
    }
}

/// The covariances with each term's share.
#[derive(Debug, Clone, PartialEq)]
pub struct Covariances {
    /// One per input station, in order.
    pub stations: Vec<StationCovariance>,
    /// `by_term[j][i]`: term `j`'s covariance at station `i` (m^2, NEV); empty unless asked.
    pub by_term: Vec<Vec<Matrix3<f64>>>,
    /// Per input station, why its covariance is undefined (not a finite matrix); None
    /// where it is defined.
    pub undefined: Vec<Option<Undefined>>,
}

impl Covariances {
    /// The first station whose covariance is undefined, and why.
    pub fn first_undefined(&self) -> Option<(usize, &Undefined)> {
        self.undefined
            .iter()
            .enumerate()
            .find_map(|(i, u)| u.as_ref().map(|u| (i, u)))
    }
}

/// Why a station's covariance is undefined: the first term (in the model's order) whose
/// covariance is not finite there, and what made it so.
#[derive(Debug, Clone, PartialEq)]
pub struct Undefined {
    pub term: String,
    pub cause: UndefinedCause,
}

/// What makes a term's covariance undefined.
#[derive(Debug, Clone, PartialEq)]
pub enum UndefinedCause {
    /// One of its formulas is not a finite number (`1/0`, `Ln(0)`, `Sqrt(-1)`, `10^400`)
    /// at the station at `md_m` (this one or one above it, whose error reaches it).
    Formula { field: &'static str, md_m: f64, value: f64 },
    /// Its formulas are finite, but its errors are too large to square in an f64: the
    /// magnitude (`value` in `units`, as the model gives them) is beyond any error.
    Overflow { value: f64, units: String },
}

impl fmt::Display for Undefined {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.cause {
            UndefinedCause::Formula { field, md_m, value } => write!(
                f,
                "term {}: its {field} is {value} at MD {md_m} m, not a finite number",
                self.term
            ),
            UndefinedCause::Overflow { value, units } => write!(
                f,
                "term {}: its covariance overflows (value {value} {units}: an error that large cannot be squared)",
                self.term
            ),
        }
    }
}

/// The per-station geometry the propagation needs (index 0 the tie-on).
struct Geometry {
    md: Vec<f64>,
    inc: Vec<f64>,
    az: Vec<f64>,
    tvd: Vec<f64>,
    t: Vec<Vector3<f64>>,
    h: Vec<Vector3<f64>>,
    l: Vec<Vector3<f64>>,
    /// Whether index 0 is a synthetic tie-on (not one of the input stations).
    synthetic_tie_on: bool,
}

/// The NEV covariance of every station of `stations` under `model` at `site`.
///
/// The hole starts at MD 0 at the origin (as [`trajectory::compute`] without a tie-in): a
/// first station at MD 0 is the tie-on; otherwise a vertical tie-on at MD 0 is added. The
/// stations are checked as `trajectory::compute` checks them.
///
/// # Units
/// SI in and out (metres, radians); `site.latitude_rad` north positive, `site.gravity_mps2`
/// (unless the model gives `gfield_mps2`).
pub fn covariance(
    stations: &[SurveyStation],
    model: &CompiledModel,
    site: &Site,
) -> Result<Vec<StationCovariance>, IpmError> {
    Ok(covariance_with_terms(stations, model, site, false)?.stations)
}

/// [`covariance`], with each term's share at every station when `by_term` is set.
///
/// # Units
/// As [`covariance`].
pub fn covariance_with_terms(
    stations: &[SurveyStation],
    model: &CompiledModel,
    site: &Site,
    by_term: bool,
) -> Result<Covariances, IpmError> {
    covariance_tied(stations, None, model, site, by_term)
}

/// [`covariance_with_terms`] from a tie-in (as [`trajectory::compute`] takes it): the
/// error-free tie-on is the tie-in point, joined to the first station along the first
/// station's direction; without one, MD 0 at the origin as [`covariance`].
///
/// # Units
/// As [`covariance`]; the tie-in in metres.
pub fn covariance_tied(
    stations: &[SurveyStation],
    tie_in: Option<&trajectory::TieIn>,
    model: &CompiledModel,
    site: &Site,
    by_term: bool,
) -> Result<Covariances, IpmError> {
    if !site.latitude_rad.is_finite() {
        return Err(IpmError::BadSite {
            quantity: "latitude",
            value: site.latitude_rad,
        });
    }
    let gfield = model.gfield_mps2.unwrap_or(site.gravity_mps2);
    if !gfield.is_finite() {
        return Err(IpmError::BadSite {
            quantity: "gravity",
            value: gfield,
        });
    }
    let points = trajectory::compute(stations, trajectory::Method::MinimumCurvature, tie_in, 0.0)?;
    let geo = geometry(&points, tie_in);
    let n = geo.md.len();
    let skip = usize::from(geo.synthetic_tie_on);
    let mut total = vec![Matrix3::zeros(); n];
    let mut shares = Vec::new();
    let mut undefined: Vec<Option<Undefined>> = vec![None; points.len()];
    let mut scratch = Scratch::new(n);
    for term in &model.terms {
        propagate(term, &geo, site.latitude_rad, gfield, &mut scratch);
        for (acc, c) in total.iter_mut().zip(&scratch.cov) {
            *acc += c;
        }
        for (k, slot) in (skip..n).zip(undefined.iter_mut()) {
            if slot.is_none() && !scratch.cov[k].iter().all(|x| x.is_finite()) {
                *slot = Some(diagnose(term, &geo, k, site.latitude_rad, gfield, &scratch));
            }
        }
        if by_term {
            shares.push(scratch.cov[skip..].to_vec());
        }
    }
    let out = points
        .iter()
        .zip(total.iter().skip(skip))
        .map(|(p, cov)| StationCovariance {
            md_m: p.md_m,
            inclination_rad: p.inclination_rad,
            azimuth_rad: p.azimuth_rad,
            north_m: p.north_m,
            east_m: p.east_m,
            tvd_m: p.tvd_m,
            cov_nev_m2: *cov,
        })
        .collect();
    Ok(Covariances {
        stations: out,
        by_term: shares,
        undefined,
    })
}

/// Why `term`'s covariance at station `k` is not finite: the first station at or above it
/// where one of its formulas is not a finite number, else an overflow of its magnitude.
fn diagnose(term: &Term, geo: &Geometry, k: usize, latitude_rad: f64, gfield: f64, scratch: &Scratch) -> Undefined {
    let fields = ["depth_formula", "inclination_formula", "azimuth_formula"];
    let has_sing = term.north_sing.is_some() || term.east_sing.is_some();
    let formula = (1..=k).find_map(|j| {
        let at = |field: &'static str, value: f64| UndefinedCause::Formula {
            field,
            md_m: geo.md[j],
            value,
        };
        if has_sing && geo.inc[j] < VERTICAL_INC_LIMIT_RAD {
            let s = slots_at(geo, j, latitude_rad, gfield);
            return [
                ("north_singularity", &term.north_sing),
                ("east_singularity", &term.east_sing),
            ]
            .into_iter()
            .find_map(|(field, e)| {
                let v = e.as_ref().map_or(0.0, |e| e.eval(&s));
                (!v.is_finite()).then(|| at(field, v))
            });
        }
        let raw = scratch.raw[j];
        (0..3).find(|&c| !raw[c].is_finite()).map(|c| at(fields[c], raw[c]))
    });
    Undefined {
        term: term.name.clone(),
        cause: formula.unwrap_or_else(|| UndefinedCause::Overflow {
            value: term.value,
            units: term.units.clone(),
        }),
    }
}

/// The stations with the tie-on first: the tie-in point (along the first station's
/// direction) or a vertical MD 0, unless the first station is at it already.
fn geometry(points: &[trajectory::TrajectoryPoint], tie_in: Option<&trajectory::TieIn>) -> Geometry {
    let first = points.first();
    let first_md = first.map_or(0.0, |p| p.md_m);
    let tie_on = match tie_in {
        Some(t) => (t.md_m < first_md).then(|| {
            let (i, a) = first.map_or((0.0, 0.0), |p| (p.inclination_rad, p.azimuth_rad));
            (t.md_m, i, a, t.tvd_m)
        }),
        None => (first_md > 0.0).then(|| (0.0, 0.0, first.map_or(0.0, |p| p.azimuth_rad), 0.0)),
    };
    let synthetic_tie_on = tie_on.is_some();
    let mut md = Vec::with_capacity(points.len() + 1);
    let mut inc = Vec::with_capacity(points.len() + 1);
    let mut az = Vec::with_capacity(points.len() + 1);
    let mut tvd = Vec::with_capacity(points.len() + 1);
    if let Some((m, i, a, v)) = tie_on {
        md.push(m);
        inc.push(i);
        az.push(a);
        tvd.push(v);
    }
    for p in points {
        md.push(p.md_m);
        inc.push(p.inclination_rad);
        az.push(p.azimuth_rad);
        tvd.push(p.tvd_m);
    }
    let mut t = Vec::with_capacity(md.len());
    let mut h = Vec::with_capacity(md.len());
    let mut l = Vec::with_capacity(md.len());
    for (&i, &a) in inc.iter().zip(&az) {
        let (si, ci) = i.sin_cos();
        let (sa, ca) = a.sin_cos();
        t.push(Vector3::new(si * ca, si * sa, ci));
        h.push(Vector3::new(ci * ca, ci * sa, -si));
        l.push(Vector3::new(-si * sa, si * ca, 0.0));
    }
    Geometry {
        md,
        inc,
        az,
        tvd,
        t,
        h,
        l,
        synthetic_tie_on,
    }
}

/// Per-term working arrays, reused from term to term.
struct Scratch {
    /// The weights (wD, wI, wA) times sigma at each station.
    w: Vec<Vector3<f64>>,
    /// The weights as the formulas give them (before sigma), for [`diagnose`].
    raw: Vec<Vector3<f64>>,
    /// The term's covariance at each station.
    cov: Vec<Matrix3<f64>>,
}

impl Scratch {
    fn new(n: usize) -> Scratch {
        Scratch {
            w: vec![Vector3::zeros(); n],
            raw: vec![Vector3::zeros(); n],
            cov: vec![Matrix3::zeros(); n],
        }
    }

    /// Station `k`'s weights: `raw` as the formulas give them, times the term's sigma.
    fn set(&mut self, k: usize, raw: Vector3<f64>, sigma: f64) {
        self.raw[k] = raw;
        self.w[k] = raw * sigma;
    }
}

/// The slots of station `k` (k >= 1: it has a previous station).
fn slots_at(geo: &Geometry, k: usize, latitude_rad: f64, gfield: f64) -> [f64; N_SLOTS] {
    let mut s = [0.0; N_SLOTS];
    let p = k.saturating_sub(1);
    s[S_INC] = geo.inc[k];
    s[S_AZT] = geo.az[k];
    s[S_MD] = geo.md[k];
    s[S_TVD] = geo.tvd[k];
    s[S_INC_PREV] = geo.inc[p];
    s[S_MD_PREV] = geo.md[p];
    s[S_AZT_PREV] = geo.az[p];
    s[S_LATITUDE] = latitude_rad;
    s[S_GFIELD] = gfield;
    s
}

fn eval3(term: &Term, slots: &[f64; N_SLOTS]) -> Vector3<f64> {
    Vector3::new(
        term.depth.eval(slots),
        term.inclination.eval(slots),
        term.azimuth.eval(slots),
    )
}

/// The slots where the hole passes inclination `gate` in the course from `k - 1` to `k`
/// (`inc[k-1] <= gate < inc[k]`): the direction interpolated along the minimum-curvature arc
/// (spherical interpolation of the unit tangent), depths linearly in the arc fraction.
fn slots_at_crossing(geo: &Geometry, k: usize, gate: f64, latitude_rad: f64, gfield: f64) -> [f64; N_SLOTS] {
    let p = k - 1;
    let (ta, tb) = (geo.t[p], geo.t[k]);
    let omega = ta.dot(&tb).clamp(-1.0, 1.0).acos();
    let at = |f: f64| -> Vector3<f64> {
        if omega < 1e-12 {
            ta
        } else {
            (((1.0 - f) * omega).sin() * ta + (f * omega).sin() * tb) / omega.sin()
        }
    };
    // The vertical component cos I falls monotonically along the arc between the two
    // stations when the inclination rises across the gate: bisect for cos I = cos gate.
    let target = gate.cos();
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if at(mid).z > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let f = 0.5 * (lo + hi);
    let v = at(f);
    let az = if v.x.hypot(v.y) > 1e-12 {
        crate::units::wrap_2pi(v.y.atan2(v.x))
    } else {
        geo.az[k]
    };
    let md = geo.md[p] + f * (geo.md[k] - geo.md[p]);
    let tvd = geo.tvd[p] + f * (geo.tvd[k] - geo.tvd[p]);
    let mut s = [0.0; N_SLOTS];
    s[S_INC] = gate;
    s[S_AZT] = az;
    s[S_MD] = md;
    s[S_TVD] = tvd;
    s[S_INC_PREV] = gate;
    s[S_MD_PREV] = md;
    s[S_AZT_PREV] = az;
    s[S_LATITUDE] = latitude_rad;
    s[S_GFIELD] = gfield;
    s
}

/// The weights of `term` at every station into `scratch.w` (index 0, the tie-on: zero).
fn weights(term: &Term, geo: &Geometry, latitude_rad: f64, gfield: f64, scratch: &mut Scratch) {
    let n = scratch.w.len();
    for k in 0..n {
        scratch.set(k, Vector3::zeros(), term.sigma);
    }
    if let Some(run) = term.run {
        let mut state = 0.0;
        for k in 1..n {
            let i = geo.inc[k];
            let (active, frozen) = match run {
                Run::Gate(g) => (i > g, false),
                Run::Zoned { lo, hi, carry } => (lo <= i && i <= hi, carry && i > hi),
            };
            if active {
                let mut s = slots_at(geo, k, latitude_rad, gfield);
                s[S_RECUR] = state;
                state = term.azimuth.eval(&s);
            } else if !frozen {
                state = 0.0;
            }
            scratch.set(k, Vector3::new(0.0, 0.0, state), term.sigma);
        }
        return;
    }
    match term.window {
        Window::Range { lo, hi } => {
            for k in 1..n {
                let i = geo.inc[k];
                if lo <= i && i <= hi {
                    scratch.set(k, eval3(term, &slots_at(geo, k, latitude_rad, gfield)), term.sigma);
                }
            }
        }
        Window::CarryAbove { lo, hi } => {
            let mut carried: Option<Vector3<f64>> = None;
            for k in 1..n {
                let i = geo.inc[k];
                if i > hi {
                    let c = match carried {
                        Some(c) => c,
                        None => {
                            let c = switch_value(term, geo, k, hi, latitude_rad, gfield);
                            carried = Some(c);
                            c
                        }
                    };
                    scratch.set(k, c, term.sigma);
                } else {
                    if term.per_section {
                        carried = None;
                    }
                    if i >= lo {
                        scratch.set(k, eval3(term, &slots_at(geo, k, latitude_rad, gfield)), term.sigma);
                    }
                }
            }
        }
        Window::CarryOnly { lo } => {
            let mut carried: Option<Vector3<f64>> = None;
            for k in 1..n {
                if geo.inc[k] > lo {
                    let c = match carried {
                        Some(c) => c,
                        None => {
                            let c = switch_value(term, geo, k, lo, latitude_rad, gfield);
                            carried = Some(c);
                            c
                        }
                    };
                    scratch.set(k, c, term.sigma);
                } else if term.per_section {
                    carried = None;
                }
            }
        }
    }
}

/// The weight (unscaled) where the hole passes `gate` on its way to station `k`, the first
/// station of a section above it.
fn switch_value(term: &Term, geo: &Geometry, k: usize, gate: f64, latitude_rad: f64, gfield: f64) -> Vector3<f64> {
    if geo.inc[k - 1] > gate {
        // The section opens at the tie-on: its own direction is the switch.
        return eval3(term, &slots_at(geo, k, latitude_rad, gfield));
    }
    eval3(term, &slots_at_crossing(geo, k, gate, latitude_rad, gfield))
}

fn outer(v: &Vector3<f64>) -> Matrix3<f64> {
    v * v.transpose()
}

/// The covariance of one term at every station into `scratch.cov`.
fn propagate(term: &Term, geo: &Geometry, latitude_rad: f64, gfield: f64, scratch: &mut Scratch) {
    weights(term, geo, latitude_rad, gfield, scratch);
    let n = geo.md.len();
    let has_sing = term.north_sing.is_some() || term.east_sing.is_some();
    let mut sum = Vector3::zeros();
    let mut closed = Matrix3::zeros();
    let mut in_section = false;
    let section_gate = match (term.window, term.run) {
        (_, Some(Run::Gate(g))) => g,
        (Window::CarryOnly { lo }, _) => lo,
        _ => f64::NEG_INFINITY,
    };
    scratch.cov[0] = Matrix3::zeros();
    for k in 1..n {
        let w = scratch.w[k];
        let d_prev = geo.md[k] - geo.md[k - 1];
        // The first course hangs from the tie-on, whose direction is not measured: it takes
        // the first station's, errors included, so the whole course swings with them.
        let d_prev = if k == 1 { 2.0 * d_prev } else { d_prev };
        let (e_full, e_star) = if has_sing && geo.inc[k] < VERTICAL_INC_LIMIT_RAD {
            let s = slots_at(geo, k, latitude_rad, gfield);
            let ne = Vector3::new(
                term.north_sing.as_ref().map_or(0.0, |e| e.eval(&s)),
                term.east_sing.as_ref().map_or(0.0, |e| e.eval(&s)),
                0.0,
            ) * term.sigma;
            let d_next = geo.md.get(k + 1).map_or(0.0, |m| m - geo.md[k]);
            (ne * (0.5 * (d_prev + d_next)), ne * (0.5 * d_prev))
        } else {
            let dir = geo.h[k] * w.y + geo.l[k] * w.z;
            let star = (geo.t[k - 1] + geo.t[k]) * (0.5 * w.x) + dir * (0.5 * d_prev);
            let full = match geo.t.get(k + 1) {
                Some(t_next) => {
                    let d_next = geo.md[k + 1] - geo.md[k];
                    (geo.t[k - 1] - t_next) * (0.5 * w.x) + dir * (0.5 * (d_prev + d_next))
                }
                None => star,
            };
            (full, star)
        };
        if term.rss_sections {
            let above = geo.inc[k] > section_gate;
            if above && !in_section {
                closed += outer(&sum);
                sum = Vector3::zeros();
            }
            in_section = above;
        }
        scratch.cov[k] = match term.propagation {
            Propagation::Random => {
                let c = closed + outer(&e_star);
                closed += outer(&e_full);
                c
            }
            Propagation::Systematic | Propagation::Well | Propagation::Global => {
                let c = closed + outer(&(sum + e_star));
                sum += e_full;
                c
            }
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::budget::model::TermSpec;

    fn term(name: &str, value: f64, units: &str, mode: Propagation, d: &str, i: &str, a: &str) -> TermSpec {
        TermSpec::new(name, value, units, mode, d, i, a)
    }

    fn model(terms: Vec<TermSpec>) -> CompiledModel {
        let spec = ModelSpec {
            metadata: Default::default(),
            parameters: Default::default(),
            terms,
        };
        CompiledModel::compile(&spec, "test").unwrap()
    }

    fn straight(n: usize, step_m: f64, inc_deg: f64, az_deg: f64) -> Vec<SurveyStation> {
        (0..=n)
            .map(|k| SurveyStation {
                md_m: k as f64 * step_m,
                inclination_rad: if k == 0 { 0.0 } else { inc_deg.to_radians() },
                azimuth_rad: az_deg.to_radians(),
            })
            .collect()
    }

    const SITE: Site = Site {
        latitude_rad: 1.0,
        gravity_mps2: 9.81,
    };

    #[test]
    fn an_undefined_covariance_has_undefined_sigmas_and_says_why() {
        let s = straight(4, 30.0, 20.0, 45.0);
        for (formula, value, want) in [
            ("1/0", 0.1, f64::INFINITY),
            ("Ln(0)", 0.1, f64::NEG_INFINITY),
            ("Sqrt(-1)", 0.1, f64::NAN),
            ("10^400", 0.1, f64::INFINITY),
        ] {
            let m = model(vec![
                term("OK", 0.1, "deg", Propagation::Systematic, "0", "1", "0"),
                term("BAD", value, "deg", Propagation::Systematic, "0", "0", formula),
            ]);
            let c = covariance_with_terms(&s, &m, &SITE, false).unwrap();
            assert!(c.stations[0].is_defined(), "the tie-on carries no error");
            assert_eq!(c.stations[0].sigma_tvd_m(), 0.0);
            for st in &c.stations[1..] {
                assert!(!st.is_defined());
                let e = st.ellipse(1.0);
                for x in [
                    st.sigma_tvd_m(),
                    st.sigma_lateral_m(),
                    st.sigma_highside_m(),
                    st.sigma_along_hole_m(),
                ]
                .into_iter()
                .chain([e.semi_major_m, e.semi_minor_m, e.azimuth_major_rad])
                {
                    assert!(x.is_nan(), "{formula}: {x}");
                }
            }
            let (k, u) = c.first_undefined().unwrap();
            assert_eq!((k, u.term.as_str()), (1, "BAD"));
            match u.cause {
                UndefinedCause::Formula { field, md_m, value } => {
                    assert_eq!((field, md_m), ("azimuth_formula", 30.0));
                    assert!(value == want || (value.is_nan() && want.is_nan()), "{formula}: {value}");
                }
                ref other => panic!("{formula}: {other:?}"),
            }
        }
        // A finite formula with a magnitude too large to square.
        let m = model(vec![term("BIG", 1e308, "deg", Propagation::Random, "0", "0", "1")]);
        let c = covariance_with_terms(&s, &m, &SITE, false).unwrap();
        let (_, u) = c.first_undefined().unwrap();
        assert_eq!(
            u.cause,
            UndefinedCause::Overflow {
                value: 1e308,
                units: "deg".into()
            }
        );
        assert!(u.to_string().contains("term BIG: its covariance overflows"));
        // A defined covariance has no reason.
        let m = model(vec![term("OK", 0.1, "deg", Propagation::Systematic, "0", "1", "0")]);
        let c = covariance_with_terms(&s, &m, &SITE, false).unwrap();
        assert!(c.first_undefined().is_none() && c.stations.iter().all(StationCovariance::is_defined));
    }

    #[test]
    fn sigma_of_variance_keeps_nan_and_rounds_negative_to_zero() {
        assert!(sigma_of_variance(f64::NAN).is_nan());
        assert_eq!(sigma_of_variance(f64::INFINITY), f64::INFINITY);
        assert_eq!(sigma_of_variance(-1e-20), 0.0);
        assert_eq!(sigma_of_variance(4.0), 2.0);
    }

    #[test]
    fn vertical_well_systematic_depth_scale_is_md_squared() {
        // DSC: depth error 0.001 * MD, the same at every station. In a vertical hole the
        // error at station K is 0.001 * MD_K straight down: VV = (0.001 MD)^2, nothing else.
        let m = model(vec![term("DSC", 0.001, "-", Propagation::Systematic, "MD", "0", "0")]);
        let s = straight(10, 30.0, 0.0, 0.0);
        let cov = covariance(&s, &m, &SITE).unwrap();
        for c in &cov {
            let want = (0.001 * c.md_m).powi(2);
            assert!(
                (c.cov_nev_m2[(2, 2)] - want).abs() < 1e-15,
                "{} {}",
                c.cov_nev_m2[(2, 2)],
                want
            );
            assert!(c.cov_nev_m2[(0, 0)].abs() < 1e-20 && c.cov_nev_m2[(1, 1)].abs() < 1e-20);
        }
    }

    #[test]
    fn vertical_well_inclination_bias_by_hand() {
        // A systematic inclination error of 0.1 deg at azimuth 30 in a vertical hole tilts
        // every course by 0.1 deg towards 30 deg, the first one too (it takes station 1's
        // direction): at MD D the offset is D * 0.1 deg along (cos 30, sin 30).
        let m = model(vec![term("MIS", 0.1, "deg", Propagation::Systematic, "0", "1", "0")]);
        let s = straight(10, 30.0, 0.0, 30.0);
        let cov = covariance(&s, &m, &SITE).unwrap();
        let a = 0.1f64.to_radians();
        for c in cov.iter().skip(1) {
            let offset = a * c.md_m;
            let (n, e) = (offset * 30f64.to_radians().cos(), offset * 30f64.to_radians().sin());
            assert!((c.cov_nev_m2[(0, 0)] - n * n).abs() < 1e-12);
            assert!((c.cov_nev_m2[(0, 1)] - n * e).abs() < 1e-12);
            assert!((c.cov_nev_m2[(1, 1)] - e * e).abs() < 1e-12);
            let el = c.ellipse(1.0);
            assert!((el.semi_major_m - offset).abs() < 1e-9);
            assert!(el.semi_minor_m < 1e-6);
            assert!((el.azimuth_major_rad - 30f64.to_radians()).abs() < 1e-9);
        }
    }

    #[test]
    fn random_grows_as_sqrt_n_systematic_as_n() {
        // An azimuth error of 0.2 deg at every station of a straight hole at 60 deg: each
        // station swings the half courses on either side of it, L = 10 m of hole (15 m for
        // station 1, which carries the whole first course; 5 m for the last, only the half
        // above it), by 0.2 deg * sin 60. Systematic: the swings add, sigma = a * MD_K;
        // random: their squares add.
        let sys = model(vec![term("A", 0.2, "deg", Propagation::Systematic, "0", "0", "1")]);
        let ran = model(vec![term("A", 0.2, "deg", Propagation::Random, "0", "0", "1")]);
        let s = straight(400, 10.0, 60.0, 0.0);
        let cs = covariance(&s, &sys, &SITE).unwrap();
        let cr = covariance(&s, &ran, &SITE).unwrap();
        let a = 0.2f64.to_radians() * 60f64.to_radians().sin();
        for k in [2usize, 100, 400] {
            let want_sys = a * s[k].md_m;
            let want_ran = a * (15f64.powi(2) + (k - 2) as f64 * 100.0 + 25.0).sqrt();
            assert!((cs[k].sigma_lateral_m() - want_sys).abs() < 1e-9, "{k}");
            assert!((cr[k].sigma_lateral_m() - want_ran).abs() < 1e-9, "{k}");
            assert!(cs[k].sigma_highside_m() < 1e-9 && cs[k].sigma_along_hole_m() < 1e-9);
        }
        // So 4x the depth is 4x the systematic sigma and about 2x the random one.
        assert!((cs[400].sigma_lateral_m() / cs[100].sigma_lateral_m() - 4.0).abs() < 1e-9);
        assert!((cr[400].sigma_lateral_m() / cr[100].sigma_lateral_m() - 2.0).abs() < 0.01);
    }

    #[test]
    fn ellipse_of_a_diagonal_covariance() {
        let c = Matrix3::new(4.0, 0.0, 0.0, 0.0, 9.0, 0.0, 0.0, 0.0, 1.0);
        let e = Ellipse::from_cov(&c, 2.0);
        assert!((e.semi_major_m - 6.0).abs() < 1e-12 && (e.semi_minor_m - 4.0).abs() < 1e-12);
        assert!((e.azimuth_major_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // Major axis at 135 deg: NE = -x, NN = EE.
        let c = Matrix3::new(2.0, -1.0, 0.0, -1.0, 2.0, 0.0, 0.0, 0.0, 0.0);
        let e = Ellipse::from_cov(&c, 1.0);
        assert!((e.azimuth_major_rad.to_degrees() - 135.0).abs() < 1e-9);
        assert!((e.semi_major_m - 3f64.sqrt()).abs() < 1e-12 && (e.semi_minor_m - 1.0).abs() < 1e-12);
        assert!((confidence_scale_2d(0.95).unwrap() - 2.447_746_830_680_816).abs() < 1e-12);
        assert_eq!(confidence_scale_2d(1.0), None);
    }

    fn model_with(terms: Vec<TermSpec>, parameters: &[(&str, f64)]) -> CompiledModel {
        let spec = ModelSpec {
            metadata: Default::default(),
            parameters: parameters.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
            terms,
        };
        CompiledModel::compile(&spec, "test").unwrap()
    }

    /// Stations every 10 m from MD 0 with the given (inclination, azimuth) in degrees.
    fn path(angles_deg: &[(f64, f64)]) -> Vec<SurveyStation> {
        angles_deg
            .iter()
            .enumerate()
            .map(|(k, &(i, a))| SurveyStation {
                md_m: 10.0 * k as f64,
                inclination_rad: i.to_radians(),
                azimuth_rad: a.to_radians(),
            })
            .collect()
    }

    /// The weights (times sigma) of the only term of `m` along `stations`.
    fn term_weights(m: &CompiledModel, stations: &[SurveyStation]) -> Vec<Vector3<f64>> {
        let points = trajectory::compute(stations, trajectory::Method::MinimumCurvature, None, 0.0).unwrap();
        let geo = geometry(&points, None);
        let mut scratch = Scratch::new(geo.md.len());
        weights(&m.terms[0], &geo, SITE.latitude_rad, SITE.gravity_mps2, &mut scratch);
        scratch.w
    }

    #[test]
    fn continuous_drift_and_random_walk_integrate_running_time() {
        // 100 m/h along hole: station k at 10 k m has run k / 10 h. A drift of 0.5 deg/h gives
        // 0.05 k deg of azimuth; a random walk of 0.5 deg/sqrt(h) gives 0.5 sqrt(k / 10) deg.
        let st = path(&[(0.0, 0.0), (30.0, 40.0), (30.0, 40.0), (30.0, 40.0), (30.0, 40.0)]);
        let p = [("gxy_running_speed", 100.0)];
        let drift_term = || {
            let f = "XYZ_Gyro_Drift + (MD - MDPrev) / GXYRunningSpeed";
            term("GD", 0.5, "deg/hr", Propagation::Systematic, "0", "0", f)
        };
        let walk_term = || {
            let f = "Sqr(XYZ_Gyro_Random_Walk ^ 2 + (MD - MDPrev) / GXYRunningSpeed)";
            term("GRW", 0.5, "deg/sqr(hr)", Propagation::Systematic, "0", "0", f)
        };
        let (wd, ww) = (
            term_weights(&model_with(vec![drift_term()], &p), &st),
            term_weights(&model_with(vec![walk_term()], &p), &st),
        );
        for k in 1..st.len() {
            let kf = k as f64;
            assert!((wd[k].z - (0.05 * kf).to_radians()).abs() < 1e-15, "{k}");
            assert!((ww[k].z - (0.5 * (kf / 10.0).sqrt()).to_radians()).abs() < 1e-15, "{k}");
            assert_eq!((wd[k].x, wd[k].y), (0.0, 0.0));
        }
        // With a stationary section up to 17 deg the run starts above it (and restarts
        // from zero when the hole comes back below).
        let st = path(&[
            (0.0, 0.0),
            (10.0, 40.0),
            (20.0, 40.0),
            (30.0, 40.0),
            (10.0, 40.0),
            (20.0, 40.0),
        ]);
        let gated = model_with(
            vec![drift_term()],
            &[
                ("gxy_running_speed", 100.0),
                ("xy_static_gyro_end_inc", 17f64.to_radians()),
            ],
        );
        let w = term_weights(&gated, &st);
        let step = 0.05f64.to_radians();
        let want = [0.0, 0.0, step, 2.0 * step, 0.0, step];
        for (k, want) in want.iter().enumerate() {
            assert!((w[k].z - want).abs() < 1e-15, "{k}: {} vs {want}", w[k].z);
        }
    }

    #[test]
    fn carried_terms_take_the_value_at_the_switch() {
        // Weight "Inc" (rad): live up to 17 deg, then the value where the hole passes 17 deg,
        // which is 17 deg exactly wherever the stations are.
        let st = path(&[(0.0, 30.0), (10.0, 30.0), (20.0, 30.0), (30.0, 30.0), (40.0, 30.0)]);
        let mut t = term("GB", 1.0, "rad", Propagation::Systematic, "0", "Inc", "AzT");
        t.inc_max_deg = Some(17.0);
        t.carry_above_max = true;
        let w = term_weights(&model_with(vec![t.clone()], &[]), &st);
        let want_inc: [f64; 5] = [0.0, 10.0, 17.0, 17.0, 17.0];
        for (k, want) in want_inc.iter().enumerate().skip(1) {
            assert!(
                (w[k].y - want.to_radians()).abs() < 1e-9,
                "{k}: {}",
                w[k].y.to_degrees()
            );
            assert!((w[k].z - 30f64.to_radians()).abs() < 1e-9);
        }
        // carry_only: nothing at or below 17 deg, the switch value above.
        let mut c = t.clone();
        c.inc_max_deg = None;
        c.carry_above_max = false;
        c.inc_min_deg = Some(17.0);
        c.carry_only = true;
        let w = term_weights(&model_with(vec![c], &[]), &st);
        let want_inc: [f64; 5] = [0.0, 0.0, 17.0, 17.0, 17.0];
        for (k, want) in want_inc.iter().enumerate().skip(1) {
            assert!((w[k].y - want.to_radians()).abs() < 1e-9, "{k}");
        }
        // A plain window: the term acts only inside it.
        let mut r = t;
        r.carry_above_max = false;
        let w = term_weights(&model_with(vec![r], &[]), &st);
        assert!(w[1].y > 0.0 && w[2].y == 0.0 && w[4].y == 0.0);
    }

    #[test]
    fn a_rebuild_below_the_switch_reinitialises() {
        // Up to 30 deg at azimuth 0, back to vertical, up again at azimuth 90: with a
        // stationary section (xy_static_gyro_end_inc >= 0) the second build carries its own
        // switch azimuth; with an initialisation at the first station only (negative) the
        // first one's.
        let st = path(&[
            (0.0, 0.0),
            (10.0, 0.0),
            (30.0, 0.0),
            (10.0, 0.0),
            (0.0, 0.0),
            (10.0, 90.0),
            (30.0, 90.0),
            (30.0, 90.0),
        ]);
        let mut t = term("GB", 1.0, "rad", Propagation::Systematic, "0", "0", "AzT");
        t.inc_max_deg = Some(17.0);
        t.carry_above_max = true;
        let per_section = model_with(vec![t.clone()], &[("xy_static_gyro_end_inc", 0.3)]);
        let once = model_with(vec![t], &[("xy_static_gyro_end_inc", -0.1)]);
        let (a, b) = (term_weights(&per_section, &st), term_weights(&once, &st));
        assert!((a[6].z - 90f64.to_radians()).abs() < 1e-9 && (a[7].z - 90f64.to_radians()).abs() < 1e-9);
        assert!(b[6].z.abs() < 1e-9 && b[7].z.abs() < 1e-9);
        // A carried random seed (carry_only) of one section is independent of the next's:
        // an azimuth error of 1 deg in both builds moves the hole east in the first (azimuth
        // 0) and north in the second (azimuth 90); correlated, NE is their product, not 0.
        let mut seed = term("GRN-I", 1.0, "deg", Propagation::Systematic, "0", "0", "1");
        seed.inc_min_deg = Some(17.0);
        seed.carry_only = true;
        let ind = model_with(vec![seed.clone()], &[("xy_static_gyro_end_inc", 0.3)]);
        let cor = model_with(vec![seed], &[("xy_static_gyro_end_inc", -0.1)]);
        let ci = covariance(&st, &ind, &SITE).unwrap();
        let cc = covariance(&st, &cor, &SITE).unwrap();
        let (li, lc) = (ci.last().unwrap().cov_nev_m2, cc.last().unwrap().cov_nev_m2);
        assert!(li[(0, 1)].abs() < 1e-12, "{}", li[(0, 1)]);
        assert!(lc[(0, 1)].abs() > 1e-4, "{}", lc[(0, 1)]);
        // Each section's own variance is the same either way.
        assert!((li[(0, 0)] - lc[(0, 0)]).abs() < 1e-12 && (li[(1, 1)] - lc[(1, 1)]).abs() < 1e-12);
    }

    #[test]
    fn the_vertical_singularity_is_the_limit_of_the_general_form() {
        // MIS3 (ISCWSA): a misalignment whose azimuth weight has 1 / sin I. At I = 0 the
        // general form is 0/0; the north singularity gives its limit, which a hole at
        // 1e-3 deg (where the general form still holds) must agree with.
        let mis3 = |sing: bool| {
            let mut t = term(
                "MIS3",
                0.2,
                "deg",
                Propagation::Systematic,
                "0",
                "Abs(Cos(Inc)) * Cos(AzT)",
                "-Abs(Cos(Inc)) * Sin(AzT) / Sin(Inc)",
            );
            if sing {
                t.north_singularity = Some("1".into());
            }
            model(vec![t])
        };
        let vertical = straight(20, 30.0, 0.0, 40.0);
        let nearly = straight(20, 30.0, 1e-3, 40.0);
        let a = covariance(&vertical, &mis3(true), &SITE).unwrap();
        let b = covariance(&nearly, &mis3(true), &SITE).unwrap();
        let c = covariance(&vertical, &mis3(false), &SITE).unwrap();
        let last = 20;
        for (i, j) in [(0, 0), (0, 1), (1, 1)] {
            let (x, y) = (a[last].cov_nev_m2[(i, j)], b[last].cov_nev_m2[(i, j)]);
            assert!((x - y).abs() < 1e-6 * (1.0 + y.abs()), "{i}{j}: {x} vs {y}");
        }
        // North: 0.2 deg over the whole depth.
        assert!((a[last].cov_nev_m2[(0, 0)].sqrt() - 0.2f64.to_radians() * 600.0).abs() < 1e-9);
        assert!(
            !c[last].cov_nev_m2[(0, 0)].is_finite(),
            "without the singular form: 0/0"
        );
    }

    #[test]
    fn unknown_names_and_units_are_model_errors() {
        let spec = ModelSpec {
            metadata: Default::default(),
            parameters: Default::default(),
            terms: vec![term("X", 1.0, "deg", Propagation::Random, "0", "Sin(Incl)", "0")],
        };
        let e = CompiledModel::compile(&spec, "m.json").unwrap_err();
        assert_eq!(e.term.as_deref(), Some("X"));
        let at = e.formula.as_deref().unwrap();
        assert_eq!((at.field, at.position), ("inclination_formula", 5));
        assert!(e
            .to_string()
            .contains("m.json: term X: inclination_formula \"Sin(Incl)\" at character 5"));
        let spec = ModelSpec {
            terms: vec![term("Y", 1.0, "furlong", Propagation::Random, "0", "0", "0")],
            ..spec
        };
        assert!(CompiledModel::compile(&spec, "m.json")
            .unwrap_err()
            .message
            .contains("furlong"));
    }
}
