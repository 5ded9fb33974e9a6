//! Trajectory: coordinates (north, east, true vertical depth) from survey stations
//! (measured depth, inclination, azimuth), docs/METHOD.md section 8.
//!
//! A *course* is the stretch of hole between two consecutive stations. The methods differ in
//! the shape they give it:
//!
//! - **minimum curvature** (the industry's method, the one the ISCWSA test wells are computed
//!   with): the circular arc tangent to both stations' directions;
//! - **balanced tangential**: two straight halves, the upper along the upper station's
//!   direction, the lower along the lower station's;
//! - **radius of curvature**: a curve whose vertical and plan projections are circular arcs,
//!   inclination and azimuth changing evenly along the course.
//!
//! # Conventions
//! Local frame N, E, V: north, east and **down**, so V is the true vertical depth (TVD).
//! Inclination I from the downward vertical in [0, pi]; azimuth A clockwise from north, any
//! range (outputs in [0, 2 pi)). The unit tangent of a station is
//! `t(I, A) = (sin I cos A, sin I sin A, cos I)`; at I = 0 (and I = pi) it does not depend on
//! A, so where a method needs an azimuth on its own (radius of curvature, the half-turn rule
//! of [`course_displacement`]) a vertical station borrows its neighbour's.
//!
//! # Tie-in
//! The tie-in fixes where the first station is: a point (MD, N, E, TVD) at or above the first
//! station. A full tie-on also gives the hole's direction there (inclination and azimuth,
//! the last station of the survey it ties on to): it is then a station of the path, and the
//! first course runs from it by the method's own shape, its dogleg computed from the tie-on's
//! direction. A tie-in without a direction is joined to the first station by a straight line
//! along the first station's direction (so its direction is taken as the first station's).
//! Either way a tie-in at the first station's MD gives it exactly those coordinates (the
//! station a second reading of that point: its own direction, no dogleg between them). [`tie_in_point`] is the tie-in as a listing's
//! first row. Without one the hole is taken
//! to start vertical at the origin: a vertical tie-on station at MD 0 (N = E = TVD = 0) is
//! joined to the first station by the method's own course, so a survey that starts at MD 0
//! starts at the origin. A first station above MD 0 (a negative depth) then has no known
//! position and is refused: it needs a tie-in at or above it, which lists it at the tie-in's
//! TVD plus the straight line between them.

use crate::units::{wrap_2pi, wrap_pi};
use nalgebra::Vector3;

/// One survey station.
///
/// # Units
/// `md_m` measured depth in metres; `inclination_rad` from the downward vertical, [0, pi];
/// `azimuth_rad` clockwise from north, any finite value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurveyStation {
    pub md_m: f64,
    pub inclination_rad: f64,
    pub azimuth_rad: f64,
}

/// The shape given to each course (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    #[default]
    MinimumCurvature,
    BalancedTangential,
    RadiusOfCurvature,
}

/// A known point of the well path, with the hole's direction there for a full tie-on
/// (module documentation, "Tie-in").
///
/// # Units
/// Metres; `tvd_m` positive down; `direction_rad` (inclination, azimuth) in radians, the
/// conventions of [`SurveyStation`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TieIn {
    pub md_m: f64,
    pub north_m: f64,
    pub east_m: f64,
    pub tvd_m: f64,
    /// The inclination and azimuth at the tie-in (a full tie-on); None: the first station's.
    pub direction_rad: Option<(f64, f64)>,
}

impl TieIn {
    /// The tie-in used when none is given: MD 0 at the origin.
    pub const ORIGIN: TieIn = TieIn {
        md_m: 0.0,
        north_m: 0.0,
        east_m: 0.0,
        tvd_m: 0.0,
        direction_rad: None,
    };
}

/// One station with its coordinates.
///
/// # Units
/// Metres and radians; `tvd_m` positive down; `azimuth_rad` in [0, 2 pi); `dogleg_rad` the
/// total change of direction over the course that ends at this station (0 for the first);
/// `dls_rad_per_m` that dogleg over the course length (0 for the first, unless a full
/// tie-on gives the direction above it); `build_rad_per_m` and `turn_rad_per_m` the change
/// of inclination and of azimuth (the shorter way round, positive clockwise) over the course
/// length, likewise; `vsec_m` the horizontal displacement from the origin projected on the
/// vertical-section azimuth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryPoint {
    pub md_m: f64,
    pub inclination_rad: f64,
    pub azimuth_rad: f64,
    pub north_m: f64,
    pub east_m: f64,
    pub tvd_m: f64,
    pub dogleg_rad: f64,
    pub dls_rad_per_m: f64,
    pub build_rad_per_m: f64,
    pub turn_rad_per_m: f64,
    pub vsec_m: f64,
}

/// The build and turn rates of the course from `a` down to `b` of length `length_m` (0 over
/// no length): inclination change and azimuth change (the shorter way round) per metre.
fn build_turn(a: (f64, f64), b: (f64, f64), length_m: f64) -> (f64, f64) {
    if length_m > 0.0 {
        ((b.0 - a.0) / length_m, wrap_pi(b.1 - a.1) / length_m)
    } else {
        (0.0, 0.0)
    }
}

/// Re-projects every point's vertical section on `vs_azimuth_rad` (clockwise from north).
pub fn set_vertical_section(points: &mut [TrajectoryPoint], vs_azimuth_rad: f64) {
    let (s, c) = vs_azimuth_rad.sin_cos();
    for p in points {
        p.vsec_m = p.north_m * c + p.east_m * s;
    }
}

/// Why a trajectory could not be computed. `index` fields are 0-based positions in the
/// station slice; the messages count stations from 1.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    #[error("no stations")]
    NoStations,
    #[error("station {}: {quantity} is {value}; expected {expected}", .index + 1)]
    BadStation {
        index: usize,
        quantity: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("station {}: measured depth {md_m} m is above the previous station's {previous_md_m} m", .index + 1)]
    DepthDecreases {
        index: usize,
        md_m: f64,
        previous_md_m: f64,
    },
    #[error(
        "stations {} and {} share the measured depth {md_m} m but differ in direction by {} deg \
         (a dogleg over no length)",
        .index, .index + 1, .dogleg_rad.to_degrees()
    )]
    ZeroLengthDogleg { index: usize, md_m: f64, dogleg_rad: f64 },
    #[error("the tie-in (MD {tie_md_m} m) is below the first station (MD {first_md_m} m); it must be at or above it")]
    TieInBelowFirstStation { tie_md_m: f64, first_md_m: f64 },
    #[error(
        "the first station (MD {first_md_m} m) is above MD 0, where the hole starts without a tie-in \
         (vertical from the origin); give a tie-in (MD, north, east, TVD) at or above it"
    )]
    AboveOrigin { first_md_m: f64 },
    #[error("{quantity} is {value}; expected a finite number")]
    NotFinite { quantity: &'static str, value: f64 },
}

/// Below this dogleg the ratio factor comes from its series; the first omitted term,
/// 17 beta^6 / 20160, is then under 1e-21.
const RF_SERIES_BELOW_RAD: f64 = 1e-3;

/// Below this `|t1 + t2|` (a dogleg within 1e-9 rad of a half turn) the plane of the arc is
/// no longer defined by the two tangents and the half-turn rule takes over. Above it the
/// chord direction `(t1 + t2) / |t1 + t2|` is good to about 1e-7 rad.
const HALF_TURN_BELOW: f64 = 1e-9;

/// Two stations at one depth may differ in direction by rounding only.
const ZERO_LENGTH_DOGLEG_RAD: f64 = 1e-9;

/// A station whose `sin I` is below this is vertical: its azimuth does not count.
const VERTICAL_SIN_BELOW: f64 = 1e-12;

/// The unit tangent (down-hole direction) in N, E, V (V down): `(sin I cos A, sin I sin A, cos I)`.
///
/// # Units
/// Radians in; a unit vector out.
pub fn tangent(inclination_rad: f64, azimuth_rad: f64) -> Vector3<f64> {
    let (si, ci) = inclination_rad.sin_cos();
    let (sa, ca) = azimuth_rad.sin_cos();
    Vector3::new(si * ca, si * sa, ci)
}

/// The dogleg, the angle between two unit tangents, from their chord:
/// `beta = 2 asin(|t2 - t1| / 2)`, written as `2 atan2(|t2 - t1|, |t2 + t1|)`, which is the
/// same angle (the two norms are `2 sin(beta/2)` and `2 cos(beta/2)`) but keeps full
/// precision at both ends: near 0, unlike `acos(t1 . t2)`, and near a half turn, unlike the
/// `asin` of a number near 1.
///
/// # Units
/// Unit vectors in; radians out, in [0, pi].
pub fn dogleg_rad(t1: &Vector3<f64>, t2: &Vector3<f64>) -> f64 {
    2.0 * (t2 - t1).norm().atan2((t2 + t1).norm())
}

/// The minimum-curvature ratio factor `RF = (2 / beta) tan(beta / 2)`, the length of the two
/// tangent legs of the arc over the course length; from the series
/// `1 + beta^2/12 + beta^4/120` for tiny beta, so exactly 1 at 0. Grows without bound towards
/// a half turn (finite at the float nearest pi).
///
/// # Units
/// `beta_rad` in radians, [0, pi].
pub fn ratio_factor(beta_rad: f64) -> f64 {
    if beta_rad < RF_SERIES_BELOW_RAD {
        let b2 = beta_rad * beta_rad;
        1.0 + b2 / 12.0 + b2 * b2 / 120.0
    } else {
        2.0 / beta_rad * (0.5 * beta_rad).tan()
    }
}

/// The displacement (N, E, V) from station `a` to station `b` by `method`.
///
/// Minimum curvature: `(L / 2) RF(beta) (t1 + t2)`. When the dogleg is a half turn (within
/// 1e-9 rad) the two tangents no longer say in which plane the hole turned; the arc is then
/// laid in the plane of `t1` and the direction halfway in angle, inclination `(I1 + I2)/2`
/// and azimuth `A1 + dA/2` with `dA` the azimuth change the shorter way (an exact half turn
/// in azimuth counts as clockwise). So a straight-down-to-straight-up turn at azimuth A
/// swings through the horizontal at A, and a horizontal U-turn from A to A + 180 deg bends
/// right: the numbers stay finite and continuous with the nearby, well-defined turns.
///
/// # Units
/// Metres out; the stations' units as [`SurveyStation`].
pub fn course_displacement(method: Method, a: &SurveyStation, b: &SurveyStation) -> Vector3<f64> {
    let t1 = tangent(a.inclination_rad, a.azimuth_rad);
    let t2 = tangent(b.inclination_rad, b.azimuth_rad);
    displacement(method, a, &t1, b, &t2, b.md_m - a.md_m, dogleg_rad(&t1, &t2))
}

/// [`course_displacement`] with the tangents, course length and dogleg already known.
fn displacement(
    method: Method,
    a: &SurveyStation,
    t1: &Vector3<f64>,
    b: &SurveyStation,
    t2: &Vector3<f64>,
    length_m: f64,
    beta_rad: f64,
) -> Vector3<f64> {
    match method {
        Method::MinimumCurvature => {
            let sum = t1 + t2;
            if sum.norm() >= HALF_TURN_BELOW {
                (0.5 * length_m * ratio_factor(beta_rad)) * sum
            } else {
                half_turn_arc(a, t1, b, length_m, beta_rad)
            }
        }
        Method::BalancedTangential => (0.5 * length_m) * (t1 + t2),
        Method::RadiusOfCurvature => radius_of_curvature(a, b, length_m),
    }
}

/// The minimum-curvature arc of a (near) half turn, in the plane chosen by the rule of
/// [`course_displacement`]: `R (sin beta t1 + (1 - cos beta) n)`, `R = L / beta`, with `n` the
/// unit normal to `t1` in that plane.
fn half_turn_arc(
    a: &SurveyStation,
    t1: &Vector3<f64>,
    b: &SurveyStation,
    length_m: f64,
    beta_rad: f64,
) -> Vector3<f64> {
    let (a1, a2) = plan_azimuths(a, b);
    let mid = tangent(
        0.5 * (a.inclination_rad + b.inclination_rad),
        a1 + 0.5 * azimuth_change(a1, a2),
    );
    let n = (mid - mid.dot(t1) * t1)
        .try_normalize(1e-6)
        .unwrap_or_else(|| any_normal(t1));
    (length_m / beta_rad) * (beta_rad.sin() * t1 + (1.0 - beta_rad.cos()) * n)
}

/// A unit vector normal to the unit vector `t`: from the axis `t` is least along.
fn any_normal(t: &Vector3<f64>) -> Vector3<f64> {
    let axis = if t.x.abs() <= t.y.abs() && t.x.abs() <= t.z.abs() {
        Vector3::x()
    } else if t.y.abs() <= t.z.abs() {
        Vector3::y()
    } else {
        Vector3::z()
    };
    (axis - axis.dot(t) * t).normalize()
}

/// Radius of curvature: `V = L (sin I2 - sin I1) / dI`, plan length `H = L (cos I1 - cos I2) / dI`,
/// `N = H (sin A2 - sin A1) / dA`, `E = H (cos A1 - cos A2) / dA`, written with half-angle
/// sincs (`sin I2 - sin I1 = 2 cos Im sin(dI/2)` and so on) so that equal inclinations or
/// azimuths are the exact limits, not 0/0.
fn radius_of_curvature(a: &SurveyStation, b: &SurveyStation, length_m: f64) -> Vector3<f64> {
    let d_inc = b.inclination_rad - a.inclination_rad;
    let m_inc = 0.5 * (a.inclination_rad + b.inclination_rad);
    let (a1, a2) = plan_azimuths(a, b);
    let d_azi = azimuth_change(a1, a2);
    let m_azi = a1 + 0.5 * d_azi;
    let k_inc = sinc(0.5 * d_inc);
    let plan = length_m * m_inc.sin() * k_inc;
    let k_azi = sinc(0.5 * d_azi);
    Vector3::new(
        plan * m_azi.cos() * k_azi,
        plan * m_azi.sin() * k_azi,
        length_m * m_inc.cos() * k_inc,
    )
}

/// `sin x / x`, 1 at 0 (series below 1e-4, where the omitted `x^4/120` is under 1e-18).
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// The azimuths of a course for the rules that use azimuth alone: a vertical station has no
/// azimuth of its own and takes the other's.
fn plan_azimuths(a: &SurveyStation, b: &SurveyStation) -> (f64, f64) {
    let a_vertical = a.inclination_rad.sin().abs() < VERTICAL_SIN_BELOW;
    let b_vertical = b.inclination_rad.sin().abs() < VERTICAL_SIN_BELOW;
    match (a_vertical, b_vertical) {
        (true, false) => (b.azimuth_rad, b.azimuth_rad),
        (false, true) => (a.azimuth_rad, a.azimuth_rad),
        _ => (a.azimuth_rad, b.azimuth_rad),
    }
}

/// The azimuth change from `a1` to `a2` the shorter way, in (-pi, pi]: an exact half turn is
/// clockwise (+pi).
fn azimuth_change(a1: f64, a2: f64) -> f64 {
    let d = wrap_pi(a2 - a1);
    if d <= -std::f64::consts::PI {
        std::f64::consts::PI
    } else {
        d
    }
}

/// Coordinates of every station by `method`, from the tie-in (or MD 0 at the origin; module
/// documentation), with the dogleg and dogleg severity of each course and the vertical
/// section on `vs_azimuth_rad`.
///
/// Checks every station (finite depth not decreasing, inclination in [0, pi], finite azimuth)
/// and refuses two stations at one depth that point different ways, and, without a tie-in,
/// a first station above MD 0 (a negative depth: the origin would lie below it).
///
/// # Units
/// SI in and out (metres, radians); `vs_azimuth_rad` clockwise from north.
pub fn compute(
    stations: &[SurveyStation],
    method: Method,
    tie_in: Option<&TieIn>,
    vs_azimuth_rad: f64,
) -> Result<Vec<TrajectoryPoint>, TrajectoryError> {
    let first = stations.first().ok_or(TrajectoryError::NoStations)?;
    check_station(0, first)?;
    finite("the vertical-section azimuth", vs_azimuth_rad)?;
    let tie = match tie_in {
        Some(t) => {
            finite("the tie-in MD", t.md_m)?;
            finite("the tie-in north", t.north_m)?;
            finite("the tie-in east", t.east_m)?;
            finite("the tie-in TVD", t.tvd_m)?;
            if let Some((inc, az)) = t.direction_rad {
                if !(0.0..=std::f64::consts::PI).contains(&inc) {
                    return Err(TrajectoryError::BadStation {
                        index: 0,
                        quantity: "the tie-in inclination (rad)",
                        value: inc,
                        expected: "[0, pi]",
                    });
                }
                finite("the tie-in azimuth", az)?;
            }
            if t.md_m > first.md_m {
                return Err(TrajectoryError::TieInBelowFirstStation {
                    tie_md_m: t.md_m,
                    first_md_m: first.md_m,
                });
            }
            *t
        }
        // Without a tie-in the hole starts at MD 0: a station above it has no known
        // position (the implicit tie-in would lie below the first station).
        None if first.md_m < 0.0 => return Err(TrajectoryError::AboveOrigin { first_md_m: first.md_m }),
        None => TieIn::ORIGIN,
    };
    let (vs_sin, vs_cos) = vs_azimuth_rad.sin_cos();
    let point =
        |s: &SurveyStation, p: &Vector3<f64>, dogleg_rad: f64, dls_rad_per_m: f64, (build, turn): (f64, f64)| {
            TrajectoryPoint {
                md_m: s.md_m,
                inclination_rad: s.inclination_rad,
                azimuth_rad: wrap_2pi(s.azimuth_rad),
                north_m: p.x,
                east_m: p.y,
                tvd_m: p.z,
                dogleg_rad,
                dls_rad_per_m,
                build_rad_per_m: build,
                turn_rad_per_m: turn,
                vsec_m: p.x * vs_cos + p.y * vs_sin,
            }
        };

    let mut t_prev = tangent(first.inclination_rad, first.azimuth_rad);
    // The first station's dogleg and severity: from a full tie-on's direction, else 0.
    let (mut first_dogleg, mut first_dls, mut first_rates) = (0.0, 0.0, (0.0, 0.0));
    let mut pos = match tie_in {
        Some(TieIn {
            direction_rad: Some((inc, az)),
            ..
        }) => {
            let top = SurveyStation {
                md_m: tie.md_m,
                inclination_rad: *inc,
                azimuth_rad: *az,
            };
            let t_top = tangent(*inc, *az);
            let length_m = first.md_m - tie.md_m;
            let beta = dogleg_rad(&t_top, &t_prev);
            // At the tie-on's own depth the first station is a second reading of that
            // point: it takes the tie-on's position and keeps its own direction, with no
            // course (no dogleg) between them.
            if length_m > 0.0 {
                (first_dogleg, first_dls) = (beta, beta / length_m);
                first_rates = build_turn((*inc, *az), (first.inclination_rad, first.azimuth_rad), length_m);
            }
            Vector3::new(tie.north_m, tie.east_m, tie.tvd_m)
                + displacement(method, &top, &t_top, first, &t_prev, length_m, beta)
        }
        Some(_) => Vector3::new(tie.north_m, tie.east_m, tie.tvd_m) + (first.md_m - tie.md_m) * t_prev,
        // No tie-in: a vertical tie-on at MD 0 at the origin (the hole starts vertical at
        // the surface), joined to the first station by the method's own course shape.
        None => {
            let top = SurveyStation {
                md_m: 0.0,
                inclination_rad: 0.0,
                azimuth_rad: first.azimuth_rad,
            };
            let t_top = tangent(0.0, first.azimuth_rad);
            let length_m = first.md_m;
            let beta = dogleg_rad(&t_top, &t_prev);
            displacement(method, &top, &t_top, first, &t_prev, length_m, beta)
        }
    };
    let mut out = Vec::with_capacity(stations.len());
    out.push(point(first, &pos, first_dogleg, first_dls, first_rates));
    let mut prev = first;
    for (index, s) in stations.iter().enumerate().skip(1) {
        check_station(index, s)?;
        let length_m = s.md_m - prev.md_m;
        if length_m < 0.0 {
            return Err(TrajectoryError::DepthDecreases {
                index,
                md_m: s.md_m,
                previous_md_m: prev.md_m,
            });
        }
        let t = tangent(s.inclination_rad, s.azimuth_rad);
        let beta = dogleg_rad(&t_prev, &t);
        let dls = if length_m > 0.0 {
            beta / length_m
        } else if beta <= ZERO_LENGTH_DOGLEG_RAD {
            0.0
        } else {
            return Err(TrajectoryError::ZeroLengthDogleg {
                index,
                md_m: s.md_m,
                dogleg_rad: beta,
            });
        };
        pos += displacement(method, prev, &t_prev, s, &t, length_m, beta);
        let rates = build_turn(
            (prev.inclination_rad, prev.azimuth_rad),
            (s.inclination_rad, s.azimuth_rad),
            length_m,
        );
        out.push(point(s, &pos, beta, dls, rates));
        prev = s;
        t_prev = t;
    }
    Ok(out)
}

fn check_station(index: usize, s: &SurveyStation) -> Result<(), TrajectoryError> {
    let bad = |quantity, value, expected| TrajectoryError::BadStation {
        index,
        quantity,
        value,
        expected,
    };
    if !s.md_m.is_finite() {
        return Err(bad("the measured depth", s.md_m, "a finite number"));
    }
    if !(0.0..=std::f64::consts::PI).contains(&s.inclination_rad) {
        return Err(bad("the inclination (rad)", s.inclination_rad, "[0, pi]"));
    }
    if !s.azimuth_rad.is_finite() {
        return Err(bad("the azimuth (rad)", s.azimuth_rad, "a finite number"));
    }
    Ok(())
}

fn finite(quantity: &'static str, value: f64) -> Result<(), TrajectoryError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(TrajectoryError::NotFinite { quantity, value })
    }
}

/// The tie-in as a listing's first row: its MD and position, its direction (a full
/// tie-on's, else the first station's, along which the path leaves it), no dogleg.
///
/// # Units
/// As [`compute`]; `vs_azimuth_rad` the vertical section's azimuth.
pub fn tie_in_point(tie: &TieIn, first: &SurveyStation, vs_azimuth_rad: f64) -> TrajectoryPoint {
    let (inclination_rad, azimuth_rad) = tie.direction_rad.unwrap_or((first.inclination_rad, first.azimuth_rad));
    let (vs_sin, vs_cos) = vs_azimuth_rad.sin_cos();
    TrajectoryPoint {
        md_m: tie.md_m,
        inclination_rad,
        azimuth_rad: wrap_2pi(azimuth_rad),
        north_m: tie.north_m,
        east_m: tie.east_m,
        tvd_m: tie.tvd_m,
        dogleg_rad: 0.0,
        dls_rad_per_m: 0.0,
        build_rad_per_m: 0.0,
        turn_rad_per_m: 0.0,
        vsec_m: tie.north_m * vs_cos + tie.east_m * vs_sin,
    }
}

/// Closure of a station: its horizontal distance from the origin and the direction to it.
///
/// # Units
/// Returns `(distance_m, direction_rad)`, the direction clockwise from north in [0, 2 pi)
/// (0 when the distance is 0).
pub fn closure(p: &TrajectoryPoint) -> (f64, f64) {
    // `+ 0.0` makes a negative zero positive: at no displacement the direction is 0, not
    // the 180 deg that atan2(0, -0) gives.
    (
        p.north_m.hypot(p.east_m),
        wrap_2pi((p.east_m + 0.0).atan2(p.north_m + 0.0)),
    )
}

/// The depth reference of a listing: `tvdss = tvd - elevation` (TVD below mean sea level).
#[derive(Debug, Clone, PartialEq)]
pub struct Datum {
    /// What the depths are measured from (RKB, DF, GL ...), when stated.
    pub reference: Option<String>,
    /// # Units
    /// Metres above mean sea level.
    pub elevation_m: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    const METHODS: [Method; 3] = [
        Method::MinimumCurvature,
        Method::BalancedTangential,
        Method::RadiusOfCurvature,
    ];

    fn st(md_m: f64, inc_deg: f64, azi_deg: f64) -> SurveyStation {
        SurveyStation {
            md_m,
            inclination_rad: inc_deg.to_radians(),
            azimuth_rad: azi_deg.to_radians(),
        }
    }

    fn end(stations: &[SurveyStation], method: Method) -> Vector3<f64> {
        let p = compute(stations, method, None, 0.0).unwrap();
        let last = p.last().unwrap();
        Vector3::new(last.north_m, last.east_m, last.tvd_m)
    }

    fn all_finite(p: &TrajectoryPoint) -> bool {
        [p.north_m, p.east_m, p.tvd_m, p.dogleg_rad, p.dls_rad_per_m, p.vsec_m]
            .iter()
            .all(|x| x.is_finite())
    }

    /// The arc integrated independently: slerp the unit tangents along the course and
    /// sum tiny steps by the midpoint rule (converges to the circular arc as 1/n^2).
    fn slerp_integrate(a: &SurveyStation, b: &SurveyStation, n: usize) -> Vector3<f64> {
        let t1 = tangent(a.inclination_rad, a.azimuth_rad);
        let t2 = tangent(b.inclination_rad, b.azimuth_rad);
        let beta = t1.dot(&t2).clamp(-1.0, 1.0).acos();
        let h = (b.md_m - a.md_m) / n as f64;
        (0..n)
            .map(|k| {
                let f = (k as f64 + 0.5) / n as f64;
                let t = if beta < 1e-9 {
                    t1
                } else {
                    (((1.0 - f) * beta).sin() * t1 + (f * beta).sin() * t2) / beta.sin()
                };
                h * t
            })
            .sum()
    }

    #[test]
    fn ratio_factor_is_one_at_zero_and_continuous_at_the_series_switch() {
        assert_eq!(ratio_factor(0.0), 1.0);
        let below = ratio_factor(RF_SERIES_BELOW_RAD * (1.0 - 1e-12));
        let above = ratio_factor(RF_SERIES_BELOW_RAD * (1.0 + 1e-12));
        assert!((below - above).abs() < 1e-15, "{below} {above}");
        // RF(90 deg) = (4 / pi) tan(45 deg).
        assert!((ratio_factor(FRAC_PI_2) - 4.0 / PI).abs() < 1e-15);
    }

    #[test]
    fn dogleg_is_accurate_at_both_ends() {
        let t = tangent(0.3, 1.1);
        assert_eq!(dogleg_rad(&t, &t), 0.0);
        // Off the vertical: tangents rounded to 1e-16 bound the error; acos(t1 . t2) would
        // be off by about sqrt(2e-16) = 1.5e-8, more than the angle itself.
        let tiny = tangent(0.3 + 1e-10, 1.1);
        let want = (0.3 + 1e-10) - 0.3;
        assert!((dogleg_rad(&t, &tiny) - want).abs() < 1e-15);
        assert!((t.dot(&tiny).min(1.0).acos() - want).abs() > 1e-12);
        // From the vertical the chord is exact.
        let vertical = tangent(0.0, 0.0);
        assert!((dogleg_rad(&vertical, &tangent(1e-10, 2.0)) - 1e-10).abs() < 1e-25);
        let up = tangent(PI - 1e-7, 0.0);
        let down = tangent(0.0, 0.0);
        assert!((dogleg_rad(&down, &up) - (PI - 1e-7)).abs() < 1e-15);
    }

    #[test]
    fn quarter_circle_build_is_exact_for_minimum_curvature_and_radius_of_curvature() {
        // From vertical to horizontal at azimuth 30 deg over a quarter circle of radius R:
        // TVD R, horizontal R along the azimuth.
        let r = 300.0;
        let s = [st(100.0, 0.0, 0.0), st(100.0 + FRAC_PI_2 * r, 90.0, 30.0)];
        for method in [Method::MinimumCurvature, Method::RadiusOfCurvature] {
            let p = compute(&s, method, None, 30f64.to_radians()).unwrap();
            let e = &p[1];
            assert!((e.tvd_m - (100.0 + r)).abs() < 1e-9, "{method:?} {e:?}");
            assert!((e.vsec_m - r).abs() < 1e-9, "{method:?} {e:?}");
            assert!((e.north_m - r * 30f64.to_radians().cos()).abs() < 1e-9);
            assert!((e.dls_rad_per_m - 1.0 / r).abs() < 1e-15);
            let (dist, dir) = closure(e);
            assert!((dist - r).abs() < 1e-9 && (dir - 30f64.to_radians()).abs() < 1e-12);
        }
        // Balanced tangential: two straight halves, L/2 down then L/2 across.
        let e = end(&s, Method::BalancedTangential);
        assert!((e.z - (100.0 + FRAC_PI_2 * r / 2.0)).abs() < 1e-9);
    }

    #[test]
    fn horizontal_turn_matches_radius_of_curvature() {
        // Constant inclination 90 deg: both methods lay a horizontal circle.
        let s = [st(0.0, 90.0, 350.0), st(200.0, 90.0, 80.0)];
        let mc = end(&s, Method::MinimumCurvature);
        let rc = end(&s, Method::RadiusOfCurvature);
        assert!((mc - rc).norm() < 1e-9, "{mc} {rc}");
        assert!(mc.z.abs() < 1e-12);
    }

    #[test]
    fn half_turns_give_the_semicircle() {
        // A half turn over L is a semicircle of radius L / pi: the chord 2 L / pi.
        let l = 90.0;
        let chord = 2.0 * l / PI;
        let cases = [
            // down to up at azimuth 40: swings out through the horizontal at azimuth 40
            (
                (0.0, 40.0),
                (180.0, 40.0),
                Vector3::new(chord * 40f64.to_radians().cos(), chord * 40f64.to_radians().sin(), 0.0),
            ),
            // horizontal U-turn 0 -> 180: bends right (east)
            ((90.0, 0.0), (90.0, 180.0), Vector3::new(0.0, chord, 0.0)),
            // horizontal U-turn 180 -> 0: clockwise again, through 270 (west)
            ((90.0, 180.0), (90.0, 0.0), Vector3::new(0.0, -chord, 0.0)),
        ];
        for ((i1, a1), (i2, a2), want) in cases {
            let got = end(&[st(0.0, i1, a1), st(l, i2, a2)], Method::MinimumCurvature);
            assert!((got - want).norm() < 1e-9, "{i1},{a1} -> {i2},{a2}: {got} want {want}");
        }
        // Nearby turns with a well-defined plane agree with the rule, on both sides of the
        // switch to it.
        for eps in [1e-3, 1e-6, 1e-8, 2e-9, 5e-10, 1e-12, 1e-15, 0.0] {
            let a2 = PI - eps;
            let s = [
                st(0.0, 90.0, 0.0),
                SurveyStation {
                    md_m: l,
                    inclination_rad: FRAC_PI_2,
                    azimuth_rad: a2,
                },
            ];
            let got = end(&s, Method::MinimumCurvature);
            let r = l / (PI - eps);
            let want = Vector3::new(r * (PI - eps).sin(), r * (1.0 - (PI - eps).cos()), 0.0);
            // The float nearest pi/2 leaves the tangents 6e-17 off the horizontal, which
            // tilts the chord by up to 1e-16 / |t1 + t2| rad: micrometres here.
            assert!((got - want).norm() < 1e-5, "eps {eps}: {got} want {want}");
            for method in METHODS {
                let p = compute(&s, method, None, 0.0).unwrap();
                assert!(p.iter().all(all_finite), "{method:?} eps {eps}: {p:?}");
            }
        }
        // An inclined exact reversal (30 deg at 0 -> 150 deg at 180): finite, chord 2L/pi.
        let got = end(&[st(0.0, 30.0, 0.0), st(l, 150.0, 180.0)], Method::MinimumCurvature);
        assert!((got.norm() - chord).abs() < 1e-9, "{got}");
    }

    #[test]
    fn minimum_curvature_matches_the_integrated_arc() {
        let s = [
            st(0.0, 0.0, 0.0),
            st(500.0, 12.0, 75.0),
            st(620.0, 48.0, 310.0),
            st(700.0, 95.0, 200.0),
        ];
        let p = compute(&s, Method::MinimumCurvature, None, 0.0).unwrap();
        let mut pos = Vector3::zeros();
        for (k, w) in s.windows(2).enumerate() {
            pos += slerp_integrate(&w[0], &w[1], 4000);
            let q = &p[k + 1];
            let got = Vector3::new(q.north_m, q.east_m, q.tvd_m);
            assert!((got - pos).norm() < 1e-5, "station {}: {got} vs {pos}", k + 1);
        }
    }

    #[test]
    fn tie_in_places_the_first_station() {
        let s = [st(1000.0, 30.0, 90.0), st(1030.0, 31.0, 91.0)];
        let tie = TieIn {
            md_m: 1000.0,
            north_m: 5.0,
            east_m: -3.0,
            tvd_m: 980.0,
            direction_rad: None,
        };
        let p = compute(&s, Method::MinimumCurvature, Some(&tie), 0.0).unwrap();
        assert_eq!((p[0].north_m, p[0].east_m, p[0].tvd_m), (5.0, -3.0, 980.0));
        // 10 m above: the first station lies 10 m further along its own direction.
        let above = TieIn { md_m: 990.0, ..tie };
        let q = compute(&s, Method::MinimumCurvature, Some(&above), 0.0).unwrap();
        assert!((q[0].tvd_m - (980.0 + 10.0 * 30f64.to_radians().cos())).abs() < 1e-12);
        assert!((q[0].east_m - (-3.0 + 10.0 * 30f64.to_radians().sin())).abs() < 1e-12);
        // The shift carries down the well unchanged.
        assert!((q[1].tvd_m - q[0].tvd_m - (p[1].tvd_m - p[0].tvd_m)).abs() < 1e-12);
        let below = TieIn { md_m: 1000.5, ..tie };
        assert!(matches!(
            compute(&s, Method::MinimumCurvature, Some(&below), 0.0),
            Err(TrajectoryError::TieInBelowFirstStation { .. })
        ));
    }

    #[test]
    fn build_and_turn_rates_are_per_course_the_shorter_way_round() {
        let s = [
            st(0.0, 10.0, 350.0),
            st(30.0, 13.0, 5.0),
            st(30.0, 13.0, 5.0),
            st(90.0, 7.0, 335.0),
        ];
        let p = compute(&s, Method::MinimumCurvature, None, 0.0).unwrap();
        let per_30m = |x: f64| x.to_degrees() * 30.0;
        // From the implied vertical tie-on: none for the first station.
        assert_eq!((p[0].build_rad_per_m, p[0].turn_rad_per_m), (0.0, 0.0));
        assert!((per_30m(p[1].build_rad_per_m) - 3.0).abs() < 1e-9);
        assert!(
            (per_30m(p[1].turn_rad_per_m) - 15.0).abs() < 1e-9,
            "350 -> 5 turns right 15 deg"
        );
        assert_eq!((p[2].build_rad_per_m, p[2].turn_rad_per_m), (0.0, 0.0), "no length");
        assert!((per_30m(p[3].build_rad_per_m) + 3.0).abs() < 1e-9);
        assert!((per_30m(p[3].turn_rad_per_m) + 15.0).abs() < 1e-9);
        // The vertical section re-projected.
        let mut q = p.clone();
        set_vertical_section(&mut q, FRAC_PI_2);
        assert!(q.iter().all(|x| (x.vsec_m - x.east_m).abs() < 1e-12));
    }

    #[test]
    fn a_full_tie_on_is_a_station_of_the_path() {
        // A full tie-on (MD, direction, position) gives the listing what the tie-on station
        // itself, tied in where it is, would: the first course runs from it by the method's
        // shape and its dogleg is computed from the tie-on's direction.
        let s = [st(1030.0, 33.0, 95.0), st(1060.0, 36.0, 99.0)];
        for method in METHODS {
            let tie = TieIn {
                md_m: 1000.0,
                north_m: 5.0,
                east_m: -3.0,
                tvd_m: 980.0,
                direction_rad: Some((30f64.to_radians(), 90f64.to_radians())),
            };
            let p = compute(&s, method, Some(&tie), 0.0).unwrap();
            let with_top = [st(1000.0, 30.0, 90.0), s[0], s[1]];
            let four = TieIn {
                direction_rad: None,
                ..tie
            };
            let q = compute(&with_top, method, Some(&four), 0.0).unwrap();
            for (a, b) in p.iter().zip(&q[1..]) {
                assert!(
                    (a.north_m - b.north_m).abs() < 1e-9
                        && (a.east_m - b.east_m).abs() < 1e-9
                        && (a.tvd_m - b.tvd_m).abs() < 1e-9,
                    "{method:?}: {a:?} against {b:?}"
                );
                assert!(
                    (a.dogleg_rad - b.dogleg_rad).abs() < 1e-12 && (a.dls_rad_per_m - b.dls_rad_per_m).abs() < 1e-12
                );
            }
            assert!(p[0].dogleg_rad > 0.0);
            // Its listing row: the tie-on's own MD, direction and position.
            let row = tie_in_point(&tie, &s[0], 0.0);
            assert_eq!(
                (row.md_m, row.north_m, row.east_m, row.tvd_m),
                (1000.0, 5.0, -3.0, 980.0)
            );
            assert!((row.inclination_rad - 30f64.to_radians()).abs() < 1e-15);
            assert_eq!(row.vsec_m, 5.0);
            // A four-number tie-in's row takes the first station's direction.
            let row = tie_in_point(&four, &s[0], 0.0);
            assert_eq!(row.inclination_rad, s[0].inclination_rad);
        }
        // At the first station's MD: the tie-on's position.
        let same = TieIn {
            md_m: 1030.0,
            north_m: 0.0,
            east_m: 0.0,
            tvd_m: 900.0,
            direction_rad: Some((33f64.to_radians(), 95f64.to_radians())),
        };
        let p = compute(&s, Method::MinimumCurvature, Some(&same), 0.0).unwrap();
        assert_eq!((p[0].tvd_m, p[0].dogleg_rad), (900.0, 0.0));
        // One pointing another way: the station is a second reading of the tie-on's point,
        // with its own direction and no course between them.
        let other = TieIn {
            direction_rad: Some((40f64.to_radians(), 95f64.to_radians())),
            ..same
        };
        let q = compute(&s, Method::MinimumCurvature, Some(&other), 0.0).unwrap();
        assert_eq!(q, p);
        let bad = TieIn {
            direction_rad: Some((4.0, 0.0)),
            ..same
        };
        assert!(compute(&s, Method::MinimumCurvature, Some(&bad), 0.0).is_err());
    }

    #[test]
    fn a_first_station_above_md_0_needs_a_tie_in() {
        let s = [st(-100.0, 0.0, 0.0), st(0.0, 0.0, 0.0), st(100.0, 10.0, 45.0)];
        for method in [
            Method::MinimumCurvature,
            Method::BalancedTangential,
            Method::RadiusOfCurvature,
        ] {
            assert_eq!(
                compute(&s, method, None, 0.0).unwrap_err(),
                TrajectoryError::AboveOrigin { first_md_m: -100.0 }
            );
        }
        // A tie-in at it starts the listing there, with the tie-in's TVD.
        let tie = TieIn {
            md_m: -100.0,
            north_m: 0.0,
            east_m: 0.0,
            tvd_m: -100.0,
            direction_rad: None,
        };
        let p = compute(&s, Method::MinimumCurvature, Some(&tie), 0.0).unwrap();
        assert_eq!((p[0].md_m, p[0].tvd_m), (-100.0, -100.0));
        assert_eq!((p[1].md_m, p[1].tvd_m), (0.0, 0.0));
        // MD 0 itself is the origin.
        let p = compute(&s[1..], Method::MinimumCurvature, None, 0.0).unwrap();
        assert_eq!(p[0].tvd_m, 0.0);
    }

    #[test]
    fn bad_stations_are_refused() {
        let e = compute(&[], Method::MinimumCurvature, None, 0.0).unwrap_err();
        assert_eq!(e, TrajectoryError::NoStations);
        let e = compute(
            &[st(0.0, 0.0, 0.0), st(-1.0, 0.0, 0.0)],
            Method::MinimumCurvature,
            None,
            0.0,
        )
        .unwrap_err();
        assert!(matches!(e, TrajectoryError::DepthDecreases { index: 1, .. }), "{e}");
        let e = compute(&[st(0.0, 190.0, 0.0)], Method::MinimumCurvature, None, 0.0).unwrap_err();
        assert!(e.to_string().starts_with("station 1: the inclination"), "{e}");
        let e = compute(&[st(0.0, 0.0, f64::NAN)], Method::MinimumCurvature, None, 0.0).unwrap_err();
        assert!(matches!(e, TrajectoryError::BadStation { .. }), "{e}");
        let e = compute(&[st(0.0, 0.0, 0.0)], Method::MinimumCurvature, None, f64::INFINITY).unwrap_err();
        assert!(matches!(e, TrajectoryError::NotFinite { .. }), "{e}");
        // Same depth: fine when the direction is the same (a vertical station's azimuth does
        // not count), refused when it turns.
        let same = [st(0.0, 0.0, 0.0), st(30.0, 0.0, 0.0), st(30.0, 0.0, 120.0)];
        assert!(compute(&same, Method::MinimumCurvature, None, 0.0).is_ok());
        let turn = [st(0.0, 0.0, 0.0), st(30.0, 2.0, 0.0), st(30.0, 3.0, 0.0)];
        let e = compute(&turn, Method::MinimumCurvature, None, 0.0).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("stations 2 and 3 share the measured depth 30 m"),
            "{e}"
        );
    }

    fn station_strategy() -> impl Strategy<Value = (f64, f64, f64)> {
        (
            0.0..200.0f64,
            prop_oneof![Just(0.0), Just(PI), 0.0..PI],
            -4.0 * PI..4.0 * PI,
        )
    }

    fn well_strategy() -> impl Strategy<Value = Vec<SurveyStation>> {
        prop::collection::vec(station_strategy(), 1..12).prop_map(|v| {
            let mut md = 0.0;
            v.into_iter()
                .map(|(dmd, inc, azi)| {
                    md += dmd;
                    SurveyStation {
                        md_m: md,
                        inclination_rad: inc,
                        azimuth_rad: azi,
                    }
                })
                .collect()
        })
    }

    proptest! {
        #[test]
        fn splitting_a_course_on_its_arc_changes_nothing(
            i1 in 0.0..PI, a1 in -PI..PI, i2 in 0.0..PI, a2 in -PI..PI,
            length in 0.1..500.0f64, f in 0.01..0.99f64,
        ) {
            let s1 = SurveyStation { md_m: 100.0, inclination_rad: i1, azimuth_rad: a1 };
            let s2 = SurveyStation { md_m: 100.0 + length, inclination_rad: i2, azimuth_rad: a2 };
            let t1 = tangent(i1, a1);
            let t2 = tangent(i2, a2);
            let beta = dogleg_rad(&t1, &t2);
            prop_assume!(beta < PI - 1e-3);
            let tm = if beta < 1e-9 { t1 } else {
                (((1.0 - f) * beta).sin() * t1 + (f * beta).sin() * t2) / beta.sin()
            };
            let sm = SurveyStation {
                md_m: 100.0 + f * length,
                inclination_rad: tm.x.hypot(tm.y).atan2(tm.z),
                azimuth_rad: tm.y.atan2(tm.x),
            };
            let whole = end(&[s1, s2], Method::MinimumCurvature);
            let split = end(&[s1, sm, s2], Method::MinimumCurvature);
            prop_assert!((whole - split).norm() < 1e-9 * length, "{whole} vs {split}");
        }

        #[test]
        fn a_straight_hole_has_tvd_md_cos_inclination(
            inc in 0.0..PI, azi in -PI..PI,
            steps in prop::collection::vec(0.0..300.0f64, 1..10),
        ) {
            // Starting at MD 0 (below it, without a tie-in, the hole would start vertical).
            let mut md = 0.0;
            let s: Vec<SurveyStation> = std::iter::once(&0.0).chain(&steps).map(|d| {
                md += d;
                SurveyStation { md_m: md, inclination_rad: inc, azimuth_rad: azi }
            }).collect();
            for method in METHODS {
                for p in compute(&s, method, None, 0.0).unwrap() {
                    let tol = 1e-9 * (1.0 + p.md_m);
                    prop_assert!((p.tvd_m - p.md_m * inc.cos()).abs() < tol, "{method:?} {p:?}");
                    prop_assert!((p.north_m - p.md_m * inc.sin() * azi.cos()).abs() < tol, "{method:?} {p:?}");
                    prop_assert!((p.east_m - p.md_m * inc.sin() * azi.sin()).abs() < tol, "{method:?} {p:?}");
                    prop_assert_eq!(p.dls_rad_per_m, 0.0);
                }
            }
        }

        #[test]
        fn rotating_all_azimuths_rotates_north_and_east(s in well_strategy(), delta in -PI..PI) {
            let turned: Vec<SurveyStation> = s.iter()
                .map(|x| SurveyStation { azimuth_rad: x.azimuth_rad + delta, ..*x })
                .collect();
            let (sd, cd) = delta.sin_cos();
            // Azimuth changes are taken the shorter way (radius of curvature, the half-turn
            // rule); a change of half a turn may flip side under rounding.
            prop_assume!(!near_half_turn_in_azimuth(&s));
            for method in METHODS {
                let a = compute(&s, method, None, 0.0).unwrap();
                let b = compute(&turned, method, None, delta).unwrap();
                for (p, q) in a.iter().zip(&b) {
                    let tol = 1e-9 * (1.0 + p.md_m);
                    prop_assert!((q.north_m - (p.north_m * cd - p.east_m * sd)).abs() < tol, "{method:?} {p:?} {q:?}");
                    prop_assert!((q.east_m - (p.north_m * sd + p.east_m * cd)).abs() < tol, "{method:?} {p:?} {q:?}");
                    prop_assert!((q.tvd_m - p.tvd_m).abs() < tol, "{method:?} {p:?} {q:?}");
                    // The vertical section turns with the well.
                    prop_assert!((q.vsec_m - p.north_m).abs() < tol, "{method:?} {p:?} {q:?}");
                }
            }
        }

        #[test]
        fn tiny_and_zero_doglegs_give_no_nan(
            (md, inc, azi) in station_strategy(),
            d_inc in prop_oneof![Just(0.0), Just(5e-324), Just(1e-300), Just(1e-16), Just(1e-12), Just(1e-8)],
            d_azi in prop_oneof![Just(0.0), Just(-5e-324), Just(1e-300), Just(-1e-15), Just(1e-10)],
            length in prop_oneof![Just(0.0), Just(1e-9), 0.0..100.0f64],
        ) {
            let a = SurveyStation { md_m: md, inclination_rad: inc, azimuth_rad: azi };
            let b = SurveyStation {
                md_m: md + length,
                inclination_rad: (inc + d_inc).min(PI),
                azimuth_rad: azi + d_azi,
            };
            for method in METHODS {
                let p = match compute(&[a, b], method, None, 1.0) {
                    Ok(p) => p,
                    // A turn at one depth is refused, not turned into an infinite DLS.
                    Err(TrajectoryError::ZeroLengthDogleg { dogleg_rad, .. }) if length == 0.0 => {
                        prop_assert!(dogleg_rad > ZERO_LENGTH_DOGLEG_RAD);
                        continue;
                    }
                    Err(e) => return Err(TestCaseError::fail(e.to_string())),
                };
                prop_assert!(p.iter().all(all_finite), "{method:?} {p:?}");
                // Hardly a turn: the course is the straight line to within rounding.
                let t = tangent(inc, azi);
                let d = Vector3::new(p[1].north_m - p[0].north_m, p[1].east_m - p[0].east_m, p[1].tvd_m - p[0].tvd_m);
                prop_assert!((d - length * t).norm() <= 1e-7 * (1.0 + length), "{method:?} {d} {t}");
            }
        }
    }

    fn near_half_turn_in_azimuth(s: &[SurveyStation]) -> bool {
        s.windows(2)
            .any(|w| (wrap_pi(w[1].azimuth_rad - w[0].azimuth_rad).abs() - PI).abs() < 1e-6)
    }
}

/// Azimuths for the stations that have none (vertical stations, docs/METHOD.md section 4:
/// the hole has no azimuth there). Each takes the nearest azimuth above it; those above
/// the first defined one take that one; with none defined, 0. At an inclination of a
/// fraction of a degree this changes the coordinates by millimetres, but it keeps the
/// courses from swinging through an arbitrary direction.
///
/// # Units
/// Radians in and out.
pub fn fill_missing_azimuths(azimuths_rad: &[Option<f64>]) -> Vec<f64> {
    let first = azimuths_rad.iter().flatten().next().copied().unwrap_or(0.0);
    let mut last = first;
    azimuths_rad
        .iter()
        .map(|a| {
            if let Some(a) = a {
                last = *a;
            }
            last
        })
        .collect()
}

#[cfg(test)]
mod fill_tests {
    use super::fill_missing_azimuths;

    #[test]
    fn vertical_stations_take_the_nearest_azimuth_above_or_the_first() {
        let got = fill_missing_azimuths(&[None, None, Some(1.0), None, Some(2.0), None]);
        assert_eq!(got, vec![1.0, 1.0, 1.0, 1.0, 2.0, 2.0]);
        assert_eq!(fill_missing_azimuths(&[None, None]), vec![0.0, 0.0]);
        assert!(fill_missing_azimuths(&[]).is_empty());
    }
}

#[cfg(test)]
mod tie_on_tests {
    use super::*;

    #[test]
    fn without_a_tie_in_the_hole_starts_vertical_at_the_surface() {
        // First station at MD 300 m, 6 deg toward east: a vertical tie-on at MD 0 joined by
        // one circular arc, the same as giving the tie-on station explicitly.
        let first = SurveyStation {
            md_m: 300.0,
            inclination_rad: 6f64.to_radians(),
            azimuth_rad: 90f64.to_radians(),
        };
        let implicit = compute(&[first], Method::MinimumCurvature, None, 0.0).unwrap();
        let top = SurveyStation {
            md_m: 0.0,
            inclination_rad: 0.0,
            azimuth_rad: first.azimuth_rad,
        };
        let explicit = compute(&[top, first], Method::MinimumCurvature, None, 0.0).unwrap();
        let (a, b) = (implicit[0], explicit[1]);
        assert!((a.tvd_m - b.tvd_m).abs() < 1e-12 && (a.east_m - b.east_m).abs() < 1e-12);
        // Arc of radius R = 300 / beta: TVD = R sin(beta), east = R (1 - cos(beta)).
        let beta = 6f64.to_radians();
        let r = 300.0 / beta;
        assert!((a.tvd_m - r * beta.sin()).abs() < 1e-9 && (a.east_m - r * (1.0 - beta.cos())).abs() < 1e-9);
    }
}
