//! Survey QC: the flags a station carries ([`Flag`], by name for output), and the checks
//! across stations and across surveys: the repeatability check of
//! stations repeated at one depth, and the comparison of two surveys of one hole (an in-run
//! against its out-run, or two tools) at common depths.
//!
//! The per-station checks (the horizontal earth rate against `Omega cos phi`, |g| against
//! normal gravity, each within `k` predicted sigmas) are the compass's
//! ([`crate::core::compass::solve_station`]); this module adds what needs more than one
//! station.
//!
//! # Conventions
//! Inclination from the downward vertical in [0, pi]; azimuth clockwise from north; every
//! difference is *second minus first* (B - A), an azimuth difference wrapped to [-pi, pi).
//! Positions are N, E and TVD (down) as in [`crate::core::trajectory`]. SI throughout.

pub mod flag;

pub use flag::Flag;

use crate::core::compass::StationSolution;
use crate::core::trajectory::{self, SurveyStation, TieIn, TrajectoryError};
use crate::units::{wrap_2pi, wrap_pi};
use nalgebra::Vector3;

/// Below this a predicted angle sigma is taken as this (a floor, as the compass's checks
/// have, so that an error-free specification does not fail every pair on rounding), rad.
const SIGMA_FLOOR_RAD: f64 = 1e-5;

/// A difference equal to its tolerance passes: this much slack absorbs the rounding of
/// decimal input (an inclination of 20.73 against 20.50 deg is 0.23 deg to about 1e-14),
/// rad (about 6e-11 deg).
const TOLERANCE_SLACK_RAD: f64 = 1e-12;

/// Settings of the repeatability check.
///
/// # Units
/// `depth_tol_m` metres: two stations this close in measured depth are repeats of one
/// station. `k_sigma`: a difference fails beyond `k_sigma` combined predicted sigmas.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RepeatOptions {
    pub depth_tol_m: f64,
    pub k_sigma: f64,
}

impl Default for RepeatOptions {
    /// 0.5 m and 3 sigma.
    fn default() -> Self {
        RepeatOptions {
            depth_tol_m: 0.5,
            k_sigma: 3.0,
        }
    }
}

/// Two stations of one survey at one depth and whether they agree.
///
/// Each check is `None` where it cannot be made: no predicted sigma, or (azimuth) one of
/// the two is vertical (no azimuth: the frame heading of a vertical station depends on the
/// housing's toolface, which a repeat does not keep).
///
/// # Units
/// Radians and metres; differences are `second - first`, the azimuth's in [-pi, pi);
/// tolerances are `k sqrt(sigma1^2 + sigma2^2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RepeatPair {
    /// Indices into the slice given to [`repeatability`], `first < second`.
    pub first: usize,
    pub second: usize,
    pub d_md_m: f64,
    pub d_inclination_rad: f64,
    pub inclination_tol_rad: Option<f64>,
    pub d_azimuth_rad: Option<f64>,
    pub azimuth_tol_rad: Option<f64>,
}

impl RepeatPair {
    /// The inclination check: `None` where it could not be made.
    pub fn inclination_ok(&self) -> Option<bool> {
        self.inclination_tol_rad.map(|t| within(self.d_inclination_rad, t))
    }

    /// The azimuth check: `None` where it could not be made.
    pub fn azimuth_ok(&self) -> Option<bool> {
        Some(within(self.d_azimuth_rad?, self.azimuth_tol_rad?))
    }

    /// True unless a check that could be made failed.
    pub fn passed(&self) -> bool {
        self.inclination_ok() != Some(false) && self.azimuth_ok() != Some(false)
    }

    /// [`Verdict::Pass`] or [`Verdict::Fail`], by [`RepeatPair::passed`].
    pub fn verdict(&self) -> Verdict {
        Verdict::of(self.passed())
    }
}

fn within(d: f64, tol: f64) -> bool {
    d.abs() <= tol + TOLERANCE_SLACK_RAD
}

/// The repeatability check: every pair of solved stations whose measured depths differ by
/// at most `opts.depth_tol_m` must agree in inclination and azimuth within `opts.k_sigma`
/// times their combined predicted sigma `sqrt(sigma1^2 + sigma2^2)`.
///
/// The combined sigma treats the two answers' errors as independent. The errors that stay
/// the same from one run to the next (the calibration's residuals, the accelerometers'
/// biases where the carousel does not cancel them) cancel in the difference, so the check
/// is conservative: a pair fails on the errors that change between repeats, or on a fault.
/// The stations may come in any order (an out-run visits them upwards); three repeats of one
/// depth make three pairs. Pairs come sorted by the first station's depth.
///
/// # Units
/// The stations' SI fields; see [`RepeatPair`].
pub fn repeatability(stations: &[StationSolution], opts: &RepeatOptions) -> Vec<RepeatPair> {
    let mut order: Vec<usize> = (0..stations.len())
        .filter(|&i| stations[i].inclination_rad.is_some() && stations[i].md_m.is_finite())
        .collect();
    order.sort_by(|&i, &j| stations[i].md_m.total_cmp(&stations[j].md_m).then(i.cmp(&j)));
    let mut pairs = Vec::new();
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if stations[j].md_m - stations[i].md_m > opts.depth_tol_m {
                break;
            }
            let (first, second) = (i.min(j), i.max(j));
            pairs.push(repeat_pair(stations, first, second, opts.k_sigma));
        }
    }
    pairs
}

fn repeat_pair(stations: &[StationSolution], first: usize, second: usize, k: f64) -> RepeatPair {
    let (a, b) = (&stations[first], &stations[second]);
    let combined =
        |s1: Option<f64>, s2: Option<f64>| Some(k * s1?.max(SIGMA_FLOOR_RAD).hypot(s2?.max(SIGMA_FLOOR_RAD)));
    let d_azimuth_rad = match (a.azimuth_rad, b.azimuth_rad) {
        (Some(x), Some(y)) => Some(wrap_pi(y - x)),
        _ => None,
    };
    RepeatPair {
        first,
        second,
        d_md_m: b.md_m - a.md_m,
        d_inclination_rad: b.inclination_rad.unwrap_or(0.0) - a.inclination_rad.unwrap_or(0.0),
        inclination_tol_rad: combined(a.sigma_inclination_rad, b.sigma_inclination_rad),
        d_azimuth_rad,
        azimuth_tol_rad: d_azimuth_rad.and(combined(a.sigma_azimuth_rad, b.sigma_azimuth_rad)),
    }
}

/// Adds [`Flag::Repeatability`] to the QC list of both stations of every failed pair (once
/// each), so the survey's QC summary counts them like the per-station checks.
pub fn mark_repeatability(stations: &mut [StationSolution], pairs: &[RepeatPair]) {
    for p in pairs.iter().filter(|p| !p.passed()) {
        for i in [p.first, p.second] {
            if let Some(s) = stations.get_mut(i) {
                if !s.qc.contains(&Flag::Repeatability) {
                    s.qc.push(Flag::Repeatability);
                }
            }
        }
    }
}

/// One station of a survey to compare.
///
/// # Units
/// `md_m` metres; `inclination_rad` from the downward vertical in [0, pi]; `azimuth_rad`
/// clockwise from north (any finite value), `None` where the survey gives none (a vertical
/// station).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurveyPoint {
    pub md_m: f64,
    pub inclination_rad: f64,
    pub azimuth_rad: Option<f64>,
}

/// The tolerances of a comparison: the customary in-run/out-run limits by default
/// (operators' gyro QA/QC practice; docs/QC.md).
///
/// # Units
/// Radians. The azimuth tolerance is `azimuth_rad` where the station's inclination (the
/// mean of the two surveys') is at or above `low_inclination_rad`, `azimuth_low_rad` below.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    pub inclination_rad: f64,
    pub azimuth_rad: f64,
    pub azimuth_low_rad: f64,
    pub low_inclination_rad: f64,
    /// Fewer stations compared than this: the verdict is [`Verdict::Insufficient`].
    pub min_stations: usize,
}

impl Default for Tolerances {
    /// Inclination 0.23 deg; azimuth 1.0 deg at inclination >= 10 deg, 5.0 deg below; at
    /// least 10 stations.
    fn default() -> Self {
        Tolerances {
            inclination_rad: 0.23f64.to_radians(),
            azimuth_rad: 1.0f64.to_radians(),
            azimuth_low_rad: 5.0f64.to_radians(),
            low_inclination_rad: 10.0f64.to_radians(),
            min_stations: 10,
        }
    }
}

/// How B is brought to A's depths.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Matching {
    /// Along B's minimum-curvature arcs, at A's very depths (default).
    #[default]
    Interpolate,
    /// B's station nearest in depth, within the depth tolerance.
    Nearest,
}

impl Matching {
    pub const ALL: [Matching; 2] = [Matching::Interpolate, Matching::Nearest];

    pub fn name(self) -> &'static str {
        match self {
            Matching::Interpolate => "interpolate",
            Matching::Nearest => "nearest",
        }
    }

    /// The matching called `name` (`interpolate`, `nearest`).
    pub fn from_name(name: &str) -> Option<Matching> {
        Matching::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// Settings of a comparison.
///
/// # Units
/// `depth_tol_m` metres: how far B's nearest station may be from A's (nearest matching), or
/// how far beyond B's first or last station an A station may lie and still be compared with
/// it (interpolation). `vertical_rad`: below this inclination (either survey's) the hole has
/// no azimuth to compare. `tie_in` starts both trajectories (default: vertical from MD 0 at
/// the origin, as [`trajectory::compute`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompareOptions {
    pub tolerances: Tolerances,
    pub matching: Matching,
    pub depth_tol_m: f64,
    pub vertical_rad: f64,
    pub tie_in: Option<TieIn>,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            tolerances: Tolerances::default(),
            matching: Matching::Interpolate,
            depth_tol_m: 0.5,
            vertical_rad: 0.3f64.to_radians(),
            tie_in: None,
        }
    }
}

/// A's station against B at its depth.
///
/// # Units
/// Radians and metres. Differences are B - A: `d_azimuth_rad` in [-pi, pi), `None` (and
/// `azimuth_tol_rad` `None`) where the azimuth is not compared; `d_north_m`, `d_east_m`,
/// `d_tvd_m` between the two trajectories at A's depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationDiff {
    /// A's measured depth (where the difference is taken).
    pub md_m: f64,
    /// The depth of B's answer: A's own when interpolated, B's station's when matched to it.
    pub md_b_m: f64,
    pub inclination_a_rad: f64,
    pub inclination_b_rad: f64,
    pub d_inclination_rad: f64,
    pub azimuth_a_rad: Option<f64>,
    pub azimuth_b_rad: Option<f64>,
    pub d_azimuth_rad: Option<f64>,
    pub inclination_tol_rad: f64,
    pub azimuth_tol_rad: Option<f64>,
    pub d_north_m: f64,
    pub d_east_m: f64,
    pub d_tvd_m: f64,
}

impl StationDiff {
    pub fn inclination_ok(&self) -> bool {
        within(self.d_inclination_rad, self.inclination_tol_rad)
    }

    /// `None` where the azimuth is not compared.
    pub fn azimuth_ok(&self) -> Option<bool> {
        Some(within(self.d_azimuth_rad?, self.azimuth_tol_rad?))
    }

    pub fn passed(&self) -> bool {
        self.inclination_ok() && self.azimuth_ok() != Some(false)
    }

    /// [`Verdict::Pass`] or [`Verdict::Fail`], by [`StationDiff::passed`].
    pub fn verdict(&self) -> Verdict {
        Verdict::of(self.passed())
    }

    /// The horizontal distance between the two trajectories, m.
    pub fn d_horizontal_m(&self) -> f64 {
        self.d_north_m.hypot(self.d_east_m)
    }
}

/// The verdict of a check over stations: a repeat pair, a compared station, a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Enough stations compared and every one within its tolerances.
    Pass,
    /// Enough stations compared and at least one beyond a tolerance.
    Fail,
    /// Fewer stations compared than [`Tolerances::min_stations`] (a comparison only).
    Insufficient,
}

impl Verdict {
    /// `Pass` when `passed`, else `Fail`.
    pub fn of(passed: bool) -> Verdict {
        if passed {
            Verdict::Pass
        } else {
            Verdict::Fail
        }
    }

    /// The name the output prints: `pass`, `fail`, `insufficient`.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "fail",
            Verdict::Insufficient => "insufficient",
        }
    }

    pub fn passed(self) -> bool {
        self == Verdict::Pass
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for Verdict {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// The comparison of two surveys.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// One per A station at a common depth, by depth.
    pub stations: Vec<StationDiff>,
    /// A's stations with no common depth in B.
    pub unmatched: usize,
    pub verdict: Verdict,
}

impl Comparison {
    pub fn failed_inclination(&self) -> usize {
        self.stations.iter().filter(|s| !s.inclination_ok()).count()
    }

    pub fn failed_azimuth(&self) -> usize {
        self.stations.iter().filter(|s| s.azimuth_ok() == Some(false)).count()
    }

    pub fn azimuth_compared(&self) -> usize {
        self.stations.iter().filter(|s| s.azimuth_ok().is_some()).count()
    }

    pub fn failed(&self) -> usize {
        self.stations.iter().filter(|s| !s.passed()).count()
    }
}

/// Which survey a trajectory failed in.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("survey {side}: trajectory: {source}")]
pub struct CompareError {
    /// `"A"` or `"B"`.
    pub side: &'static str,
    #[source]
    pub source: TrajectoryError,
}

/// Compares survey B with survey A at A's depths.
///
/// Both are sorted by depth first (an out-run lists its stations upwards). At each A depth
/// B's direction comes from [`Matching`]: interpolated along B's minimum-curvature arc (the
/// direction turns evenly with depth in the arc's plane, docs/METHOD.md section 8), or B's
/// nearest station within `depth_tol_m`. A depth within `depth_tol_m` beyond B's first or
/// last station takes that station (never an extrapolated arc); A's other stations are not
/// common and are counted in [`Comparison::unmatched`]. Positions are each survey's own
/// minimum-curvature trajectory from the same tie-in, B's taken at A's depth (along the arc,
/// or straight along a matched station's direction over the depth difference).
///
/// Per station: the inclination difference against `inclination_rad`; the azimuth
/// difference, where both surveys have an azimuth and both inclinations are at least
/// `vertical_rad`, against `azimuth_rad` or `azimuth_low_rad` by the mean inclination. A
/// difference equal to its tolerance passes.
///
/// # Units
/// SI in and out; see [`SurveyPoint`], [`CompareOptions`] and [`StationDiff`].
pub fn compare(a: &[SurveyPoint], b: &[SurveyPoint], opts: &CompareOptions) -> Result<Comparison, CompareError> {
    let a = Track::new(a, opts.tie_in.as_ref()).map_err(|source| CompareError { side: "A", source })?;
    let b = Track::new(b, opts.tie_in.as_ref()).map_err(|source| CompareError { side: "B", source })?;
    let tol = &opts.tolerances;
    let mut stations = Vec::new();
    let mut unmatched = 0;
    for (k, pa) in a.points.iter().enumerate() {
        let Some(pb) = b.at(pa.md_m, opts.matching, opts.depth_tol_m) else {
            unmatched += 1;
            continue;
        };
        let azimuth_a_rad = a.azimuths[k];
        let compared = azimuth_a_rad.is_some()
            && pb.azimuth_rad.is_some()
            && pa.inclination_rad >= opts.vertical_rad
            && pb.inclination_rad >= opts.vertical_rad;
        let mean_inclination = 0.5 * (pa.inclination_rad + pb.inclination_rad);
        let azimuth_tol = if mean_inclination >= tol.low_inclination_rad {
            tol.azimuth_rad
        } else {
            tol.azimuth_low_rad
        };
        let d_azimuth_rad = match (azimuth_a_rad, pb.azimuth_rad) {
            (Some(x), Some(y)) if compared => Some(wrap_pi(y - x)),
            _ => None,
        };
        stations.push(StationDiff {
            md_m: pa.md_m,
            md_b_m: pb.md_m,
            inclination_a_rad: pa.inclination_rad,
            inclination_b_rad: pb.inclination_rad,
            d_inclination_rad: pb.inclination_rad - pa.inclination_rad,
            azimuth_a_rad: azimuth_a_rad.map(wrap_2pi),
            azimuth_b_rad: pb.azimuth_rad.map(wrap_2pi),
            d_azimuth_rad,
            inclination_tol_rad: tol.inclination_rad,
            azimuth_tol_rad: d_azimuth_rad.map(|_| azimuth_tol),
            d_north_m: pb.position.x - pa.north_m,
            d_east_m: pb.position.y - pa.east_m,
            d_tvd_m: pb.position.z - pa.tvd_m,
        });
    }
    let verdict = if stations.len() < tol.min_stations {
        Verdict::Insufficient
    } else if stations.iter().all(StationDiff::passed) {
        Verdict::Pass
    } else {
        Verdict::Fail
    };
    Ok(Comparison {
        stations,
        unmatched,
        verdict,
    })
}

/// A survey sorted by depth with its trajectory.
struct Track {
    points: Vec<trajectory::TrajectoryPoint>,
    /// Each station's own azimuth (`None` for a vertical station; the trajectory fills it).
    azimuths: Vec<Option<f64>>,
}

/// B's answer at one of A's depths.
struct AtDepth {
    md_m: f64,
    inclination_rad: f64,
    azimuth_rad: Option<f64>,
    /// N, E, TVD at A's depth, m.
    position: Vector3<f64>,
}

impl Track {
    fn new(points: &[SurveyPoint], tie_in: Option<&TieIn>) -> Result<Track, TrajectoryError> {
        let mut sorted = points.to_vec();
        // Stable: stations at one depth keep their order.
        sorted.sort_by(|x, y| x.md_m.total_cmp(&y.md_m));
        let azimuths: Vec<Option<f64>> = sorted.iter().map(|p| p.azimuth_rad).collect();
        let filled = trajectory::fill_missing_azimuths(&azimuths);
        let stations: Vec<SurveyStation> = sorted
            .iter()
            .zip(&filled)
            .map(|(p, &azimuth_rad)| SurveyStation {
                md_m: p.md_m,
                inclination_rad: p.inclination_rad,
                azimuth_rad,
            })
            .collect();
        let points = trajectory::compute(&stations, trajectory::Method::MinimumCurvature, tie_in, 0.0)?;
        Ok(Track { points, azimuths })
    }

    /// The survey at `md_m` by `matching` (see [`compare`]); `None` where it has no answer.
    fn at(&self, md_m: f64, matching: Matching, depth_tol_m: f64) -> Option<AtDepth> {
        let (first, last) = (self.points.first()?, self.points.last()?);
        // Index of the first station deeper than md_m.
        let above = self.points.partition_point(|p| p.md_m <= md_m);
        match matching {
            Matching::Nearest => {
                let candidates = [above.checked_sub(1), Some(above).filter(|&i| i < self.points.len())];
                let k = candidates.into_iter().flatten().min_by(|&i, &j| {
                    (self.points[i].md_m - md_m)
                        .abs()
                        .total_cmp(&(self.points[j].md_m - md_m).abs())
                })?;
                ((self.points[k].md_m - md_m).abs() <= depth_tol_m).then(|| self.station_at(k, md_m))
            }
            Matching::Interpolate => {
                if md_m < first.md_m {
                    (first.md_m - md_m <= depth_tol_m).then(|| self.station_at(0, md_m))
                } else if md_m >= last.md_m {
                    (md_m - last.md_m <= depth_tol_m).then(|| self.station_at(self.points.len() - 1, md_m))
                } else if self.points[above - 1].md_m == md_m {
                    // first.md_m <= md_m < last.md_m, so 1 <= above < len.
                    Some(self.station_at(above - 1, md_m))
                } else {
                    Some(self.on_arc(above - 1, md_m))
                }
            }
        }
    }

    /// Station `k`'s direction, its position moved straight along it to `md_m`.
    fn station_at(&self, k: usize, md_m: f64) -> AtDepth {
        let p = &self.points[k];
        let t = trajectory::tangent(p.inclination_rad, p.azimuth_rad);
        AtDepth {
            md_m: p.md_m,
            inclination_rad: p.inclination_rad,
            azimuth_rad: self.azimuths[k],
            position: Vector3::new(p.north_m, p.east_m, p.tvd_m) + (md_m - p.md_m) * t,
        }
    }

    /// The point at `md_m` on the minimum-curvature arc from station `k` to `k + 1`
    /// (`md_k <= md_m < md_k+1`). The arc's direction at a fraction f of the course is the
    /// spherical interpolation of the two tangents, `(sin((1-f) beta) t1 + sin(f beta) t2) /
    /// sin beta`; its position is the minimum-curvature course from station k to that
    /// direction over `f L` (the sub-arc of the same circle).
    fn on_arc(&self, k: usize, md_m: f64) -> AtDepth {
        let (p1, p2) = (&self.points[k], &self.points[k + 1]);
        let t1 = trajectory::tangent(p1.inclination_rad, p1.azimuth_rad);
        let t2 = trajectory::tangent(p2.inclination_rad, p2.azimuth_rad);
        let length = p2.md_m - p1.md_m;
        let f = if length > 0.0 { (md_m - p1.md_m) / length } else { 0.0 };
        let t = arc_direction(&t1, &t2, f);
        let inclination_rad = t.x.hypot(t.y).atan2(t.z);
        let here = SurveyStation {
            md_m,
            inclination_rad,
            azimuth_rad: t.y.atan2(t.x),
        };
        let start = SurveyStation {
            md_m: p1.md_m,
            inclination_rad: p1.inclination_rad,
            azimuth_rad: p1.azimuth_rad,
        };
        let d = trajectory::course_displacement(trajectory::Method::MinimumCurvature, &start, &here);
        // The arc's azimuth means something only where one of its ends has its own.
        let own = self.azimuths[k].is_some() || self.azimuths[k + 1].is_some();
        AtDepth {
            md_m,
            inclination_rad,
            azimuth_rad: own.then(|| wrap_2pi(here.azimuth_rad)),
            position: Vector3::new(p1.north_m, p1.east_m, p1.tvd_m) + d,
        }
    }
}

/// The direction a fraction `f` along the circular arc from unit tangent `t1` to `t2`.
/// Straight courses (dogleg under 1e-9 rad) interpolate linearly; a course that turns by a
/// half turn (within 1e-9) has no plane, and the nearer end's direction is taken.
fn arc_direction(t1: &Vector3<f64>, t2: &Vector3<f64>, f: f64) -> Vector3<f64> {
    let beta = trajectory::dogleg_rad(t1, t2);
    let s = beta.sin();
    if beta < 1e-9 {
        (t1 * (1.0 - f) + t2 * f).normalize()
    } else if s < 1e-9 {
        if f < 0.5 {
            *t1
        } else {
            *t2
        }
    } else {
        (((1.0 - f) * beta).sin() * t1 + (f * beta).sin() * t2) / s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::compass::{solve_station, CompassOptions, Method};
    use crate::core::earth::Site;
    use crate::core::simulate::{PointSimulator, PointSurveyPlan, StationPlan};
    use crate::core::stations::{FinderOptions, StationFinder};

    fn pt(md_m: f64, inc_deg: f64, azi_deg: f64) -> SurveyPoint {
        SurveyPoint {
            md_m,
            inclination_rad: inc_deg.to_radians(),
            azimuth_rad: Some(azi_deg.to_radians()),
        }
    }

    /// A well that builds from vertical to 40 deg while turning from 30 to 90 deg, a
    /// station every 30 m.
    fn well() -> Vec<SurveyPoint> {
        (0..=30)
            .map(|i| {
                let f = f64::from(i) / 30.0;
                pt(30.0 * f64::from(i), 40.0 * f, 30.0 + 60.0 * f)
            })
            .collect()
    }

    #[test]
    fn identical_surveys_pass_with_zero_differences() {
        let c = compare(&well(), &well(), &CompareOptions::default()).unwrap();
        assert_eq!(c.verdict, Verdict::Pass);
        assert_eq!((c.stations.len(), c.unmatched), (31, 0));
        for s in &c.stations {
            assert_eq!(s.d_inclination_rad, 0.0);
            assert!(s.d_azimuth_rad.map_or(true, |d| d == 0.0));
            assert!(s.d_north_m.abs() + s.d_east_m.abs() + s.d_tvd_m.abs() < 1e-9);
        }
        // The vertical top station has no azimuth to compare.
        assert_eq!(c.stations[0].azimuth_ok(), None);
        assert_eq!(c.azimuth_compared(), 30);
    }

    #[test]
    fn interpolation_follows_the_arc_exactly() {
        // Stations on one circle (constant dogleg in a fixed plane, through a tilted start):
        // B's arcs are A's arcs, so B interpolated at A's depths has A's directions and
        // positions exactly, though no depth of B is one of A's but the first.
        let t0 = trajectory::tangent(10f64.to_radians(), 30f64.to_radians());
        let axis = Vector3::new(0.3, -0.8, 0.2).cross(&t0).normalize();
        let rate = 3f64.to_radians() / 30.0; // 3 deg per 30 m
        let at = |md: f64| {
            let t = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), rate * md) * t0;
            SurveyPoint {
                md_m: md,
                inclination_rad: t.x.hypot(t.y).atan2(t.z),
                azimuth_rad: Some(wrap_2pi(t.y.atan2(t.x))),
            }
        };
        let a: Vec<SurveyPoint> = (0..=20).map(|i| at(30.0 * f64::from(i))).collect();
        let b: Vec<SurveyPoint> = std::iter::once(at(0.0))
            .chain((0..20).map(|i| at(30.0 * f64::from(i) + 17.0)))
            .chain(std::iter::once(at(600.0)))
            .collect();
        let c = compare(&a, &b, &CompareOptions::default()).unwrap();
        assert_eq!(c.stations.len(), 21);
        for s in &c.stations {
            assert!(s.d_inclination_rad.abs() < 1e-12, "{s:?}");
            assert!(s.d_azimuth_rad.unwrap().abs() < 1e-12, "{s:?}");
            assert!(
                s.d_north_m.abs().max(s.d_east_m.abs()).max(s.d_tvd_m.abs()) < 1e-9,
                "{s:?}"
            );
        }
        // Linear interpolation of inclination and azimuth would not be exact: the check
        // above can fail (here by more than 1e-5 rad at mid-course).
        let mid = (a[3].inclination_rad + a[4].inclination_rad) / 2.0;
        assert!((mid - at(105.0).inclination_rad).abs() > 1e-5);
    }

    #[test]
    fn a_turned_well_differs_by_the_rotation() {
        // B is A turned 2 deg clockwise about the vertical: every azimuth +2 deg, and
        // every position A's rotated by 2 deg (minimum curvature commutes with the turn).
        let a = well();
        let b: Vec<SurveyPoint> = a
            .iter()
            .map(|p| SurveyPoint {
                azimuth_rad: p.azimuth_rad.map(|x| x + 2f64.to_radians()),
                ..*p
            })
            .collect();
        let c = compare(&a, &b, &CompareOptions::default()).unwrap();
        let traj_a = Track::new(&a, None).unwrap().points;
        let (s, co) = 2f64.to_radians().sin_cos();
        for (d, p) in c.stations.iter().zip(&traj_a) {
            let (n, e) = (p.north_m * co - p.east_m * s, p.north_m * s + p.east_m * co);
            assert!((d.d_north_m - (n - p.north_m)).abs() < 1e-9, "{d:?}");
            assert!((d.d_east_m - (e - p.east_m)).abs() < 1e-9, "{d:?}");
            assert!(d.d_tvd_m.abs() < 1e-9);
            if let Some(da) = d.d_azimuth_rad {
                assert!((da - 2f64.to_radians()).abs() < 1e-12);
                // Fails exactly where the 1 deg tolerance applies.
                let high = d.inclination_a_rad >= 10f64.to_radians();
                assert_eq!(d.azimuth_ok(), Some(!high), "{d:?}");
            }
        }
        assert_eq!(c.verdict, Verdict::Fail);
        // Inclination 0.25 deg (the vertical limit 0.3 deg) and below: not compared.
        assert_eq!(
            c.failed_azimuth(),
            a.iter().filter(|p| p.inclination_rad >= 10f64.to_radians()).count()
        );
    }

    #[test]
    fn boundaries_of_the_tolerances() {
        let a: Vec<SurveyPoint> = (0..12).map(|i| pt(100.0 * f64::from(i), 20.5, 45.0)).collect();
        let mut b = a.clone();
        // 0.23 deg exactly (in decimal input) passes, a hair more fails.
        b[3].inclination_rad = 20.73f64.to_radians();
        b[4].inclination_rad = 20.74f64.to_radians();
        b[5].inclination_rad = 20.27f64.to_radians();
        b[6].inclination_rad = 20.2699f64.to_radians();
        let c = compare(&a, &b, &CompareOptions::default()).unwrap();
        let ok: Vec<bool> = c.stations.iter().map(StationDiff::inclination_ok).collect();
        assert_eq!(ok[3..7], [true, false, true, false]);
        assert_eq!(c.verdict, Verdict::Fail);
        // The azimuth's band changes at 10 deg of inclination (at or above: 1 deg).
        let a: Vec<SurveyPoint> = (0..12).map(|i| pt(100.0 * f64::from(i), 10.0, 45.0)).collect();
        let b: Vec<SurveyPoint> = a.iter().map(|p| pt(p.md_m, 10.0, 46.5)).collect();
        let c = compare(&a, &b, &CompareOptions::default()).unwrap();
        assert!(c.stations.iter().all(|s| s.azimuth_ok() == Some(false)));
        let mut opts = CompareOptions::default();
        opts.tolerances.low_inclination_rad = 10.01f64.to_radians();
        let c = compare(&a, &b, &opts).unwrap();
        assert!(c.stations.iter().all(|s| s.azimuth_ok() == Some(true)));
        assert!(c.stations.iter().all(|s| s.azimuth_tol_rad == Some(5f64.to_radians())));
    }

    #[test]
    fn azimuth_differences_wrap() {
        let a: Vec<SurveyPoint> = (0..10).map(|i| pt(50.0 * f64::from(i), 30.0, 359.6)).collect();
        let b: Vec<SurveyPoint> = a.iter().map(|p| pt(p.md_m, 30.0, 0.3)).collect();
        let c = compare(&a, &b, &CompareOptions::default()).unwrap();
        for s in &c.stations {
            assert!((s.d_azimuth_rad.unwrap().to_degrees() - 0.7).abs() < 1e-9);
        }
        assert_eq!(c.verdict, Verdict::Pass);
    }

    #[test]
    fn too_few_common_stations_are_insufficient() {
        let a = well();
        // B covers 0 to 250 m: stations of A at 0..240 (9) are common, 270 is 20 m beyond.
        let b: Vec<SurveyPoint> = a
            .iter()
            .take(9)
            .copied()
            .chain([pt(250.0, 40.0 * 250.0 / 900.0, 30.0 + 60.0 * 250.0 / 900.0)])
            .collect();
        let c = compare(&a, &b, &CompareOptions::default()).unwrap();
        assert_eq!((c.stations.len(), c.unmatched), (9, 22));
        assert_eq!(c.verdict, Verdict::Insufficient);
        let mut opts = CompareOptions::default();
        opts.tolerances.min_stations = 9;
        assert_eq!(compare(&a, &b, &opts).unwrap().verdict, Verdict::Pass);
    }

    #[test]
    fn nearest_matching_takes_stations_within_the_depth_tolerance() {
        let a = well();
        // B's stations 0.3 m deeper than A's, one 0.8 m deeper (not within 0.5 m).
        let mut b: Vec<SurveyPoint> = a
            .iter()
            .map(|p| SurveyPoint {
                md_m: p.md_m + 0.3,
                ..*p
            })
            .collect();
        b[7].md_m += 0.5;
        let opts = CompareOptions {
            matching: Matching::Nearest,
            ..CompareOptions::default()
        };
        let c = compare(&a, &b, &opts).unwrap();
        assert_eq!((c.stations.len(), c.unmatched), (30, 1));
        for s in &c.stations {
            assert!((s.md_b_m - s.md_m - 0.3).abs() < 1e-9);
            assert_eq!(s.d_inclination_rad, 0.0);
        }
        // Interpolated, every station is common and the differences are those of the arcs
        // over 0.3 m: tiny.
        let c = compare(&a, &b, &CompareOptions::default()).unwrap();
        assert_eq!((c.stations.len(), c.unmatched), (31, 0));
        assert!(c.stations.iter().all(|s| s.d_inclination_rad.abs() < 1e-3));
    }

    #[test]
    fn an_out_run_listed_upwards_compares_as_its_depth_order() {
        let a = well();
        let mut b = a.clone();
        b.reverse();
        let c = compare(&a, &b, &CompareOptions::default()).unwrap();
        assert_eq!(c.verdict, Verdict::Pass);
        assert!(c
            .stations
            .iter()
            .all(|s| s.d_north_m.abs() < 1e-9 && s.d_inclination_rad == 0.0));
    }

    #[test]
    fn a_vertical_station_has_no_azimuth_to_compare() {
        let mut a = well();
        let mut b = well();
        a[5].azimuth_rad = None;
        b[6].azimuth_rad = Some(b[6].azimuth_rad.unwrap() + 1.0);
        b[6].inclination_rad = 0.2f64.to_radians();
        let c = compare(&a, &b, &CompareOptions::default()).unwrap();
        assert_eq!(c.stations[5].azimuth_ok(), None);
        assert_eq!(c.stations[6].azimuth_ok(), None);
        assert!(c.stations[7].azimuth_ok().is_some());
    }

    /// A solved station with given answers and sigmas (degrees).
    fn solved(md_m: f64, inc: f64, azi: Option<f64>, s_inc: f64, s_azi: f64) -> StationSolution {
        let mut s = StationSolution::empty(0, md_m, Method::Lsq, &Site::at_latitude(1.0));
        s.inclination_rad = Some(inc.to_radians());
        s.azimuth_rad = azi.map(f64::to_radians);
        s.sigma_inclination_rad = Some(s_inc.to_radians());
        s.sigma_azimuth_rad = azi.map(|_| s_azi.to_radians());
        s
    }

    #[test]
    fn repeats_agree_within_k_combined_sigmas() {
        // Sigmas 0.03 and 0.04 combine to 0.05; 3 sigma = 0.15 deg.
        let st = vec![
            solved(100.0, 10.0, Some(50.0), 0.03, 0.3),
            solved(200.0, 20.0, Some(60.0), 0.03, 0.3),
            solved(100.3, 10.149, Some(51.2), 0.04, 0.4), // 2.98 sigma, 2.4 sigma: pass
            solved(199.8, 19.84, Some(59.0), 0.04, 0.4),  // 3.2 sigma: fail
            solved(300.0, 20.0, Some(60.0), 0.04, 0.4),
        ];
        let pairs = repeatability(&st, &RepeatOptions::default());
        assert_eq!(pairs.len(), 2);
        assert_eq!((pairs[0].first, pairs[0].second), (0, 2));
        assert!((pairs[0].inclination_tol_rad.unwrap().to_degrees() - 0.15).abs() < 1e-12);
        assert!((pairs[0].azimuth_tol_rad.unwrap().to_degrees() - 1.5).abs() < 1e-12);
        assert_eq!(
            (pairs[0].inclination_ok(), pairs[0].azimuth_ok()),
            (Some(true), Some(true))
        );
        assert_eq!((pairs[1].first, pairs[1].second), (1, 3));
        assert!((pairs[1].d_md_m + 0.2).abs() < 1e-9);
        assert_eq!(
            (pairs[1].inclination_ok(), pairs[1].azimuth_ok()),
            (Some(false), Some(true))
        );
        let mut st = st;
        mark_repeatability(&mut st, &pairs);
        let marked: Vec<bool> = st.iter().map(|s| s.qc.contains(&Flag::Repeatability)).collect();
        assert_eq!(marked, [false, true, false, true, false]);
        // k and the depth tolerance are the options'.
        let loose = RepeatOptions {
            depth_tol_m: 0.25,
            k_sigma: 4.0,
        };
        let pairs = repeatability(&st, &loose);
        assert_eq!(pairs.len(), 1);
        assert!(pairs[0].passed());
    }

    #[test]
    fn three_repeats_make_three_pairs_and_vertical_ones_no_azimuth_check() {
        let st = vec![
            solved(500.0, 0.2, None, 0.02, 0.0),
            solved(500.1, 0.25, Some(10.0), 0.02, 2.0),
            solved(499.9, 0.21, None, 0.02, 0.0),
        ];
        let pairs = repeatability(&st, &RepeatOptions::default());
        assert_eq!(pairs.len(), 3);
        for p in &pairs {
            assert_eq!(p.azimuth_ok(), None);
            assert!(p.passed());
        }
        // An unsolved station pairs with nothing.
        let mut st = st;
        st[1].inclination_rad = None;
        assert_eq!(repeatability(&st, &RepeatOptions::default()).len(), 1);
    }

    /// Repeats of simulated stations (an in-run and an out-run through 12 depths, each
    /// station's toolface drawn anew) against the compass's own predicted sigmas.
    #[test]
    fn simulated_repeats_pass_and_a_fault_fails() {
        let depths: Vec<(f64, f64, f64)> = (0..12)
            .map(|i| {
                let i = f64::from(i);
                (300.0 + 60.0 * i, 5.0 + 5.0 * i, 20.0 + 27.0 * i)
            })
            .collect();
        let station = |&(md, inc, az): &(f64, f64, f64), dz: f64| StationPlan {
            md_m: md + dz,
            inclination_rad: f64::to_radians(inc),
            azimuth_rad: f64::to_radians(az),
            housing_toolface_rad: None,
        };
        let stations: Vec<StationPlan> = depths
            .iter()
            .map(|d| station(d, 0.0))
            .chain(depths.iter().rev().map(|d| station(d, 0.2)))
            .collect();
        let site = Site::at_latitude(61f64.to_radians());
        let mut plan = PointSurveyPlan::new(stations, site);
        plan.acquisition.sample_rate_hz = 5.0;
        plan.seed = 11;
        let mut finder = StationFinder::new(FinderOptions {
            tau_s: Some(plan.acquisition.tau_s),
            ..Default::default()
        });
        let mut found = Vec::new();
        for s in PointSimulator::new(&plan) {
            found.extend(finder.push(&s));
        }
        found.extend(finder.finish());
        assert_eq!(found.len(), 24);
        let opts = CompassOptions::default();
        let mut sol: Vec<StationSolution> = found.iter().map(|st| solve_station(st, &site, &opts)).collect();
        let pairs = repeatability(&sol, &RepeatOptions::default());
        assert_eq!(pairs.len(), 12);
        // Differences over their combined sigma. The azimuth's error is mostly the gyro's
        // noise, new at every station: an RMS near 1. The inclination's is mostly the
        // accelerometers' survey-constant bias and scale, which cancel between repeats: far
        // below 1 (the check is conservative there). No pair fails at 3 sigma.
        let rms = |z: &mut dyn Iterator<Item = f64>| {
            let v: Vec<f64> = z.collect();
            (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
        };
        let z_azi = rms(&mut pairs
            .iter()
            .map(|p| 3.0 * p.d_azimuth_rad.unwrap() / p.azimuth_tol_rad.unwrap()));
        let z_inc = rms(&mut pairs
            .iter()
            .map(|p| 3.0 * p.d_inclination_rad / p.inclination_tol_rad.unwrap()));
        assert!(z_azi > 0.5 && z_azi < 1.5, "azimuth {z_azi}");
        assert!(z_inc < 0.5, "inclination {z_inc}");
        assert!(pairs.iter().all(RepeatPair::passed), "{pairs:?}");
        // A fault the error model does not know (an azimuth offset of two tolerances, 6
        // combined sigmas, on one station of the out-run) fails its pair, and that pair only.
        let k = pairs[4].second;
        let fault = 2.0 * pairs[4].azimuth_tol_rad.unwrap();
        sol[k].azimuth_rad = sol[k].azimuth_rad.map(|a| a + fault);
        let pairs = repeatability(&sol, &RepeatOptions::default());
        let failed: Vec<usize> = pairs.iter().filter(|p| !p.passed()).map(|p| p.second).collect();
        assert_eq!(failed, [k]);
    }
}
