//! The error-model file form (`*.model.json`): the ISCWSA / SPE 90408 description of a
//! survey tool as a list of error terms, each with a magnitude, a propagation mode and
//! three weighting formulas (how a unit error moves measured depth, inclination and
//! azimuth at a station). `data/models/spe90408-example-*.model.json` are of this form.
//!
//! This module holds the data only; [`super::expr`] compiles the formulas and
//! [`super::ipm`] propagates them.
//!
//! ```json
//! {"metadata": {"short_name": "SPE90408-EX1", "long_name": "...", "tool_type": "Gyroscopic"},
//!  "parameters": {"inc_min": 0, "inc_max": 150, "noise_reduction_factor": 1.0},
//!  "terms": [{"name": "GB1", "value": 0.1, "units": "deg/hr", "propagation_mode": "Systematic",
//!             "depth_formula": "0", "inclination_formula": "0",
//!             "azimuth_formula": "Sin(AzT) / (EarthRate * Cos(Latitude) * Cos(Inc))"}]}
//! ```
//!
//! Magnitudes are in the units the term names (`deg/hr`, `deg`, `m/s2`, `m`, `-`, `1/m`,
//! `deg/sqr(hr)`); the formulas take SI-free ISCWSA conventions: angles in radians,
//! `EarthRate` in the term's rate unit (deg/hr for gyro terms), `Gfield` in m/s2.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How a term's error correlates between stations, legs of a well and wells (ISCWSA).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Propagation {
    /// Independent at every station.
    Random,
    /// The same at every station of one survey leg (one run of the tool).
    Systematic,
    /// The same along the whole well (every leg).
    Well,
    /// The same for every well surveyed with the tool.
    Global,
}

/// One error term as written in the model file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermSpec {
    /// The ISCWSA code, e.g. `GB1`, `AXY-B`, `DRE`.
    pub name: String,
    /// 1-sigma magnitude in `units`.
    pub value: f64,
    /// The unit of `value` (`deg/hr`, `deg`, `m/s2`, `m`, `-`, `1/m`, `deg/sqr(hr)`).
    pub units: String,
    /// `Random`, `Systematic`, `Well` or `Global`.
    pub propagation_mode: Propagation,
    /// Weighting of measured depth (m per unit of `value`).
    pub depth_formula: String,
    /// Weighting of inclination (rad per unit of `value`).
    pub inclination_formula: String,
    /// Weighting of azimuth (rad per unit of `value`).
    pub azimuth_formula: String,
    /// The term applies at inclinations at or above this (deg); absent: from 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inc_min_deg: Option<f64>,
    /// The term applies at inclinations at or below this (deg); absent: to 180.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inc_max_deg: Option<f64>,
    /// Above `inc_max_deg` the azimuth error the term reached at the switch is carried
    /// unchanged (a stationary-gyro initialisation that a continuous section inherits).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub carry_above_max: bool,
    /// The term acts only through the value it takes at the start of its range
    /// (`inc_min_deg`), carried from there on (an initialisation error).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub carry_only: bool,
    /// The azimuth weighting is singular at the vertical; near it the term is applied
    /// in north/east form (ISCWSA "singularity" handling): `"1"` where it applies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub north_singularity: Option<String>,
    /// As `north_singularity`, for the east form.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub east_singularity: Option<String>,
}

impl TermSpec {
    /// A term that acts at every inclination, with no singular forms: the common case, for
    /// models built in code.
    pub fn new(
        name: &str,
        value: f64,
        units: &str,
        propagation_mode: Propagation,
        depth_formula: &str,
        inclination_formula: &str,
        azimuth_formula: &str,
    ) -> TermSpec {
        TermSpec {
            name: name.into(),
            value,
            units: units.into(),
            propagation_mode,
            depth_formula: depth_formula.into(),
            inclination_formula: inclination_formula.into(),
            azimuth_formula: azimuth_formula.into(),
            inc_min_deg: None,
            inc_max_deg: None,
            carry_above_max: false,
            carry_only: false,
            north_singularity: None,
            east_singularity: None,
        }
    }
}

/// A whole model file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// Free descriptive fields (`short_name`, `long_name`, `source`, `tool_type`, ...).
    #[serde(default)]
    pub metadata: BTreeMap<String, serde_json::Value>,
    /// Named numbers the formulas may use (`noise_reduction_factor`, `gxy_running_speed`
    /// in m/h, `xy_static_gyro_end_inc` in rad, `inc_min`/`inc_max` in deg, ...).
    #[serde(default)]
    pub parameters: BTreeMap<String, f64>,
    /// The error terms.
    pub terms: Vec<TermSpec>,
}
