//! The well profile a continuous run follows: a smooth interpolation of a few points.

use super::PlanError;
use crate::units::wrap_pi;
use std::f64::consts::PI;

/// A well profile: measured depth, inclination and azimuth at a few points, interpolated
/// smoothly (piecewise cubic Hermite with finite-difference tangents, so inclination,
/// azimuth and their depth derivatives are continuous) and held constant beyond its ends.
///
/// # Units
/// `md_m` metres, strictly increasing; angles in radians, inclination in [0, pi], azimuth
/// clockwise from north, unwrapped on construction (it changes the short way round
/// between points).
#[derive(Debug, Clone, PartialEq)]
pub struct WellProfile {
    md_m: Vec<f64>,
    inclination_rad: Vec<f64>,
    azimuth_rad: Vec<f64>,
}

/// Inclination, azimuth and their rates per metre of measured depth at one depth.
///
/// # Units
/// Radians and radians per metre; `azimuth_rad` unwrapped (any range).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfilePoint {
    pub inclination_rad: f64,
    pub azimuth_rad: f64,
    pub inclination_per_m: f64,
    pub azimuth_per_m: f64,
}

impl WellProfile {
    /// A profile from points `(md_m, inclination_rad, azimuth_rad)`: at least two, depths
    /// strictly increasing, all finite, inclinations in [0, pi].
    pub fn new(points: &[(f64, f64, f64)]) -> Result<Self, PlanError> {
        if points.len() < 2 {
            return Err(PlanError("a well profile needs at least two points".into()));
        }
        let mut p = WellProfile {
            md_m: Vec::with_capacity(points.len()),
            inclination_rad: Vec::with_capacity(points.len()),
            azimuth_rad: Vec::with_capacity(points.len()),
        };
        for (i, &(md, inc, az)) in points.iter().enumerate() {
            if !(md.is_finite() && az.is_finite() && (0.0..=PI).contains(&inc)) {
                return Err(PlanError(format!(
                    "profile point {}: md {md}, inclination {inc} rad, azimuth {az} rad: must be finite, inclination in [0, pi]",
                    i + 1
                )));
            }
            if let Some(&last) = p.md_m.last() {
                if md <= last {
                    return Err(PlanError(format!(
                        "profile point {}: md {md} m is not deeper than {last} m",
                        i + 1
                    )));
                }
            }
            let az = match p.azimuth_rad.last() {
                Some(&prev) => prev + wrap_pi(az - prev),
                None => az,
            };
            p.md_m.push(md);
            p.inclination_rad.push(inc);
            p.azimuth_rad.push(az);
        }
        Ok(p)
    }

    /// The first and last measured depth, m.
    pub fn md_range_m(&self) -> (f64, f64) {
        (self.md_m[0], self.md_m[self.md_m.len() - 1])
    }

    /// The profile at `md_m` (clamped to the profile's range; rates 0 beyond it).
    pub fn at(&self, md_m: f64) -> ProfilePoint {
        let n = self.md_m.len();
        let (lo, hi) = self.md_range_m();
        let md = md_m.clamp(lo, hi);
        let k = self.md_m.partition_point(|&m| m <= md).clamp(1, n - 1) - 1;
        let (x0, x1) = (self.md_m[k], self.md_m[k + 1]);
        let h = x1 - x0;
        let u = (md - x0) / h;
        // Catmull-Rom style tangents: central differences inside, one-sided at the ends.
        let slope = |y: &[f64], j: usize| -> f64 {
            let (a, b) = (j.saturating_sub(1), (j + 1).min(n - 1));
            (y[b] - y[a]) / (self.md_m[b] - self.md_m[a])
        };
        let herm = |y: &[f64]| -> (f64, f64) {
            let (m0, m1) = (slope(y, k) * h, slope(y, k + 1) * h);
            let (u2, u3) = (u * u, u * u * u);
            let v = (2.0 * u3 - 3.0 * u2 + 1.0) * y[k]
                + (u3 - 2.0 * u2 + u) * m0
                + (-2.0 * u3 + 3.0 * u2) * y[k + 1]
                + (u3 - u2) * m1;
            let d = (6.0 * u2 - 6.0 * u) * y[k]
                + (3.0 * u2 - 4.0 * u + 1.0) * m0
                + (-6.0 * u2 + 6.0 * u) * y[k + 1]
                + (3.0 * u2 - 2.0 * u) * m1;
            (v, d / h)
        };
        let (inc, dinc) = herm(&self.inclination_rad);
        let (az, daz) = herm(&self.azimuth_rad);
        let inside = md_m > lo && md_m < hi;
        ProfilePoint {
            inclination_rad: inc.clamp(0.0, PI),
            azimuth_rad: az,
            inclination_per_m: if inside { dinc } else { 0.0 },
            azimuth_per_m: if inside { daz } else { 0.0 },
        }
    }
}
