//! The error model behind the report's ellipses: this probe's own model in the ISCWSA /
//! SPE 90408 form, derived from the sensor specification the compassing used
//! ([`crate::core::budget::probe_model::point_model`] in point mode,
//! [`crate::core::budget::probe_continuous::continuous_model`] in continuous mode), and the
//! position covariance of every station under it ([`crate::core::budget::ipm`]).
//!
//! Both carry the SPE 90408 wireline depth terms ([`DEPTH_TERMS`]): a real survey's depths
//! come from a cable, and its ellipses include what the cable's errors do. (The continuous
//! model is written for simulations with exact depths and has none; the point model's are
//! added to it.)

use super::{Error, Result};
use crate::core::budget::ipm::{covariance_tied, CompiledModel, StationCovariance};
use crate::core::budget::model::ModelSpec;
use crate::core::budget::probe_continuous::{continuous_model, RunStart};
use crate::core::budget::probe_model::{point_model, DEPTH_TERMS};
use crate::core::earth::Site;
use crate::core::sensor::{Acquisition, SensorSpec};
use crate::core::trajectory::{SurveyStation, TieIn, TrajectoryPoint};

/// This probe's continuous-mode model for a run from `start` at `speed_mps`, with the
/// point model's depth terms added.
///
/// # Units
/// `speed_mps` m/s; `start` as [`RunStart`] says.
pub fn continuous(spec: &SensorSpec, acq: &Acquisition, speed_mps: f64, start: &RunStart) -> ModelSpec {
    let mut m = continuous_model(spec, acq, speed_mps, start);
    let have = |name: &str, m: &ModelSpec| m.terms.iter().any(|t| t.name == name);
    let depth: Vec<_> = point_model(spec, acq)
        .terms
        .into_iter()
        .filter(|t| DEPTH_TERMS.contains(&t.name.as_str()) && !have(&t.name, &m))
        .collect();
    m.terms.extend(depth);
    m
}

/// The NEV covariance at every station of a survey (`points[i]` the trajectory point of
/// station `i`, None for stations left out of the path), from `tie_in` (or MD 0 at the
/// origin) as the trajectory starts.
///
/// # Units
/// SI (metres, radians); 1 sigma.
pub fn covariances(
    points: &[Option<TrajectoryPoint>],
    tie_in: Option<&TieIn>,
    model: &ModelSpec,
    site: &Site,
) -> Result<Vec<Option<StationCovariance>>> {
    let compiled =
        CompiledModel::compile(model, "this probe's error model").map_err(|e| Error::Model(e.to_string()))?;
    let on_path: Vec<(usize, SurveyStation)> = points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            p.map(|p| {
                (
                    i,
                    SurveyStation {
                        md_m: p.md_m,
                        inclination_rad: p.inclination_rad,
                        azimuth_rad: p.azimuth_rad,
                    },
                )
            })
        })
        .collect();
    let mut out = vec![None; points.len()];
    if on_path.is_empty() {
        return Ok(out);
    }
    let stations: Vec<SurveyStation> = on_path.iter().map(|s| s.1).collect();
    let cov = covariance_tied(&stations, tie_in, &compiled, site, false)?;
    for (&(i, _), c) in on_path.iter().zip(cov.stations) {
        out[i] = Some(c);
    }
    Ok(out)
}
