//! Invariants of the physics, as property tests through the library (issue #8 item 4):
//!
//! - point compassing does not depend on where the frame's zero is (a common rotation of all
//!   five frame positions), on what the frame sensor calls zero, or on the housing's
//!   toolface; a bias and linear drift common to all readings cancel (METHOD.md section 4);
//! - minimum curvature does not change when a course is split at a point of its arc, nor
//!   when a survey is split in two and the second part tied on to the first's last station
//!   (METHOD.md section 8);
//! - the Allan family scales with the data (|c| for every deviation, the noise terms and
//!   the confidence bounds; taus, term counts, noise types and EDFs unchanged), ignores a
//!   constant rate (and Hadamard a rate ramp), and phase input of the integrated rate gives
//!   what rate input gives (METHOD.md section 7; NIST SP 1065).
//!
//! Readings are built straight from the earth-rate model (METHOD.md section 2, eq. 1) and
//! the arcs from their geometry; of the code under test only the tangent convention
//! `trajectory::tangent` is used to build them.

mod common;

use gyrosurvey::core::allan::noise::{noise_terms, CurvePoint, Reading};
use gyrosurvey::core::allan::{
    analyse, averaging_factors, rate_to_phase_in_place, CiOptions, Gaps, Kind, Point, TauSpec,
};
use gyrosurvey::core::compass::{self, solve_station, CompassOptions, StationSolution};
use gyrosurvey::core::earth::Site;
use gyrosurvey::core::frames::f_from_g;
use gyrosurvey::core::sample::{PositionMean, StationPositions};
use gyrosurvey::core::trajectory::{self, tangent, SurveyStation, TieIn, TrajectoryPoint};
use gyrosurvey::units::{dph_to_rps, wrap_pi};
use nalgebra::Vector3;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::{PI, TAU};
use std::io::Write;

// ---------------------------------------------------------------------------------------
// Point compassing
// ---------------------------------------------------------------------------------------

/// Averaging time of a position and its start-to-start spacing (40 s + a 5 s turn).
const TAU_S: f64 = 40.0;
const STEP_S: f64 = 45.0;
/// Mid-time of position 1, s.
const T1_S: f64 = 20.0;
const NOMINAL_RAD: [f64; 5] = [0.0, 0.5 * PI, PI, 1.5 * PI, 0.0];

/// Invariance, rad. The readings are about 7e-5 rad/s, each rounded to 1e-16 of itself; the
/// azimuth's sensitivity to them is at most sec(theta) / (Omega cos phi) (eq. 7 at 85 deg
/// inclination, 75 deg latitude: 6e5 s/rad), so rounding moves it by ~5e-15 rad, and least
/// squares stops at a step under 1e-13 rad (the properties pass at 1e-12). 1e-9 rad leaves
/// room and still catches any real dependence (a frame or toolface error shows at 1e-3 rad
/// and more).
const ANGLE_TOL_RAD: f64 = 1e-9;

/// The attitude of a station and where it is.
///
/// # Units
/// Radians: azimuth clockwise from north, inclination from the vertical, the housing's
/// toolface (the frame's toolface at frame angle 0), geodetic latitude.
#[derive(Debug, Clone, Copy)]
struct Truth {
    azimuth_rad: f64,
    inclination_rad: f64,
    housing_toolface_rad: f64,
    latitude_rad: f64,
}

impl Truth {
    fn site(&self) -> Site {
        Site::at_latitude(self.latitude_rad)
    }
}

/// Where the frame stops and what its angle sensor reads: position k is at
/// `zero_rad + NOMINAL_RAD[k] + stop_error_rad[k]` from the housing, and the sensor reads
/// that plus `sensor_zero_rad`.
#[derive(Debug, Clone, Copy, Default)]
struct Frame {
    zero_rad: f64,
    stop_error_rad: [f64; 5],
    sensor_zero_rad: f64,
}

/// Errors of one position's averages (the same draw on both sides of a comparison):
/// gyro rad/s, accelerometers m/s^2 along F.
type Noise = [(f64, Vector3<f64>); 5];

/// The five averaged positions of a station. The frame's toolface is the housing's plus the
/// frame angle (`Sample::frame_rad` turns in the sense of psi); F components of the earth
/// rate and of gravity come from `M(A, theta, psi)` (METHOD.md section 2, eq. 1), and the
/// one gyro reads the x component.
fn positions(t: &Truth, frame: &Frame, noise: &Noise) -> Vec<PositionMean> {
    let site = t.site();
    (0..5)
        .map(|k| {
            let frame_rad = frame.zero_rad + NOMINAL_RAD[k] + frame.stop_error_rad[k];
            let m = f_from_g(t.azimuth_rad, t.inclination_rad, t.housing_toolface_rad + frame_rad);
            let (gyro_noise_rps, accel_noise_mps2) = noise[k];
            PositionMean {
                position: k as u8 + 1,
                t_s: T1_S + k as f64 * STEP_S,
                frame_rad: Some(frame.sensor_zero_rad + frame_rad),
                gyro_rps: (m * site.earth_rate_enu_rps()).x + gyro_noise_rps,
                accel_mps2: m * Vector3::new(0.0, 0.0, site.gravity_mps2) + accel_noise_mps2,
                samples: Some(4000),
                duration_s: Some(TAU_S),
                rejected: None,
            }
        })
        .collect()
}

/// The gyro's body drift `dw0 + dw1 t` (METHOD.md section 3) added to every reading.
///
/// # Units
/// `bias_rps` rad/s at t = 0, `drift_rps_per_s` rad/s per s.
fn drifting(p: &[PositionMean], bias_rps: f64, drift_rps_per_s: f64) -> Vec<PositionMean> {
    p.iter()
        .map(|q| PositionMean {
            gyro_rps: q.gyro_rps + bias_rps + drift_rps_per_s * q.t_s,
            ..q.clone()
        })
        .collect()
}

fn solve(method: compass::Method, t: &Truth, positions: Vec<PositionMean>) -> StationSolution {
    let st = StationPositions {
        station: 1,
        md_m: 100.0,
        positions,
        problems: vec![],
    };
    let opts = CompassOptions {
        method,
        ..Default::default()
    };
    solve_station(&st, &t.site(), &opts)
}

/// Azimuth and inclination of `b` equal `a`'s within `tol_rad`, and b's toolface is a's
/// turned by `toolface_shift_rad`. Both solved, or neither (the paper's eq. 5 may have no
/// solution under noise).
fn same_attitude(
    a: &StationSolution,
    b: &StationSolution,
    toolface_shift_rad: f64,
    tol_rad: f64,
) -> Result<(), TestCaseError> {
    let pairs = [
        (a.azimuth_rad, b.azimuth_rad, 0.0, "azimuth"),
        (a.inclination_rad, b.inclination_rad, 0.0, "inclination"),
        (a.toolface_rad, b.toolface_rad, toolface_shift_rad, "toolface"),
    ];
    for (x, y, shift, what) in pairs {
        match (x, y) {
            (Some(x), Some(y)) => {
                let e = wrap_pi(y - x - shift);
                prop_assert!(
                    e.abs() < tol_rad,
                    "{}: {} vs {} (shift {}): {:e} rad",
                    what,
                    x,
                    y,
                    shift,
                    e
                );
            }
            (None, None) => {}
            _ => prop_assert!(false, "{}: {:?} vs {:?} ({:?} / {:?})", what, x, y, a.note, b.note),
        }
    }
    Ok(())
}

fn truth_strategy() -> impl Strategy<Value = Truth> {
    (
        0.0..TAU,
        3f64.to_radians()..85f64.to_radians(),
        0.0..TAU,
        -75f64.to_radians()..75f64.to_radians(),
    )
        .prop_map(|(a, i, tf, lat)| Truth {
            azimuth_rad: a,
            inclination_rad: i,
            housing_toolface_rad: tf,
            latitude_rad: lat,
        })
}

/// Up to 10 sigma of this probe's 40-s averages (`SensorSpec::default()`): 1 deg/h on the
/// gyro, 1e-4 g on each accelerometer. At such noise, high inclination and latitude, the
/// Gauss-Newton iteration least squares once had could stall short of its minimum, and
/// rounding-level changes then moved the answer (azimuth 243.85 deg, inclination 78.11 deg,
/// latitude -74.46 deg, gyro errors (4.709, 0, -4.588, 2.562, 3.354) x 1e-6 rad/s gave
/// 269.40 deg where the minimum is at 261.76 deg); the heading is now searched over the
/// whole circle (`core::compass::lsq`).
fn noise_strategy() -> impl Strategy<Value = Noise> {
    let one = (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_map(|(w, x, y, z)| (dph_to_rps(1.0 * w), 1e-3 * Vector3::new(x, y, z)));
    prop::array::uniform5(one)
}

/// Frame stops up to 2 deg off their nominal angles (the least-squares method reads them
/// from the frame sensor; the closed forms assume the nominal steps).
fn stop_errors_strategy() -> impl Strategy<Value = [f64; 5]> {
    prop::array::uniform5(-2f64.to_radians()..2f64.to_radians())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Noise-free, with a bias and drift on the gyro (the paper's method, whose eq. 4 is
    /// exact only without drift, without it): the frame zero turned by d (every position
    /// d further round), the frame sensor's zero moved, and the whole probe rolled give
    /// the same azimuth and inclination, and the true ones; the toolface of position 1
    /// turns with the frame or the housing, not with the sensor's zero.
    #[test]
    fn compassing_ignores_the_frame_zero_the_sensor_zero_and_the_housing_toolface(
        truth in truth_strategy(),
        d in 0.0..TAU,
        sensor_zero in -10.0..10.0f64,
        roll in 0.0..TAU,
        stops in stop_errors_strategy(),
        bias_dph in -50.0..50.0f64,
        drift_dph_per_h in -20.0..20.0f64,
    ) {
        let quiet: Noise = [(0.0, Vector3::zeros()); 5];
        for method in compass::Method::ALL {
            let stop_error_rad = if method == compass::Method::Lsq { stops } else { [0.0; 5] };
            let drift = if method == compass::Method::Paper { 0.0 } else { dph_to_rps(drift_dph_per_h) / 3600.0 };
            let run = |t: &Truth, frame: Frame| {
                solve(method, t, drifting(&positions(t, &frame, &quiet), dph_to_rps(bias_dph), drift))
            };
            let frame = Frame { stop_error_rad, ..Frame::default() };
            let base = run(&truth, frame);
            let a = base.azimuth_rad.ok_or_else(|| TestCaseError::fail(format!("{method:?}: {base:?}")))?;
            prop_assert!(wrap_pi(a - truth.azimuth_rad).abs() < ANGLE_TOL_RAD, "{:?}: azimuth {} want {}", method, a, truth.azimuth_rad);
            let i = base.inclination_rad.unwrap_or(f64::NAN);
            prop_assert!((i - truth.inclination_rad).abs() < ANGLE_TOL_RAD, "{:?}: inclination {} want {}", method, i, truth.inclination_rad);

            let turned = run(&truth, Frame { zero_rad: d, ..frame });
            same_attitude(&base, &turned, d, ANGLE_TOL_RAD)?;
            let relabelled = run(&truth, Frame { sensor_zero_rad: sensor_zero, ..frame });
            same_attitude(&base, &relabelled, 0.0, ANGLE_TOL_RAD)?;
            let rolled_truth = Truth { housing_toolface_rad: truth.housing_toolface_rad + roll, ..truth };
            let rolled = run(&rolled_truth, frame);
            same_attitude(&base, &rolled, roll, ANGLE_TOL_RAD)?;
        }
    }

    /// With the same noisy draw, a bias and a linear drift common to all five readings
    /// change nothing but the bias and drift estimates, and those by exactly what was added
    /// (the paper's method: a bias only). Every method is linear in the readings and removes
    /// dw0 + dw1 t exactly (eq. 4; the least-squares fit has both as unknowns).
    #[test]
    fn a_common_bias_and_drift_cancel_with_noise(
        truth in truth_strategy(),
        noise in noise_strategy(),
        stops in stop_errors_strategy(),
        bias_dph in -100.0..100.0f64,
        drift_dph_per_h in -100.0..100.0f64,
    ) {
        for method in compass::Method::ALL {
            let stop_error_rad = if method == compass::Method::Lsq { stops } else { [0.0; 5] };
            let p = positions(&truth, &Frame { stop_error_rad, ..Frame::default() }, &noise);
            let bias = dph_to_rps(bias_dph);
            let drift = if method == compass::Method::Paper { 0.0 } else { dph_to_rps(drift_dph_per_h) / 3600.0 };
            let a = solve(method, &truth, p.clone());
            let b = solve(method, &truth, drifting(&p, bias, drift));
            same_attitude(&a, &b, 0.0, ANGLE_TOL_RAD)?;
            if let (Some(ba), Some(bb), Some(da), Some(db)) = (a.bias_rps, b.bias_rps, a.drift_rps_per_s, b.drift_rps_per_s) {
                // The bias is reported at position 1's mid-time. 1e-13 rad/s = 2e-8 deg/h:
                // rounding of readings of 5e-4 rad/s and the fit's last step are far below.
                prop_assert!((bb - ba - (bias + drift * T1_S)).abs() < 1e-13, "{:?}: bias {} -> {}", method, ba, bb);
                prop_assert!((db - da - drift).abs() < 1e-15, "{:?}: drift {} -> {}", method, da, db);
            }
        }
    }

    /// With noise, what the frame sensor calls zero is arbitrary: least squares uses only
    /// the angles between positions (the closed forms ignore the sensor altogether).
    #[test]
    fn the_frame_sensors_zero_is_arbitrary_with_noise(
        truth in truth_strategy(),
        noise in noise_strategy(),
        stops in stop_errors_strategy(),
        sensor_zero in -10.0..10.0f64,
    ) {
        let frame = Frame { stop_error_rad: stops, ..Frame::default() };
        let a = solve(compass::Method::Lsq, &truth, positions(&truth, &frame, &noise));
        let b = solve(compass::Method::Lsq, &truth, positions(&truth, &Frame { sensor_zero_rad: sensor_zero, ..frame }, &noise));
        same_attitude(&a, &b, 0.0, ANGLE_TOL_RAD)?;
        let (ba, bb) = (a.bias_rps.unwrap_or(f64::NAN), b.bias_rps.unwrap_or(f64::NAN));
        prop_assert!((ba - bb).abs() < 1e-13, "bias {} vs {}", ba, bb);
    }
}

// ---------------------------------------------------------------------------------------
// Minimum curvature
// ---------------------------------------------------------------------------------------

/// The steepest dog leg of the generated wells, 30 deg / 30 m.
const MAX_DLS_RAD_PER_M: f64 = PI / 180.0;
/// The generated doglegs stay this far from a half turn: at exactly 180 deg the two
/// tangents do not say in which plane the hole turned (the code then lays the arc by a
/// rule, `course_displacement`), so no arc exists to split. Near it the chord direction
/// `(t1 + t2) / |t1 + t2|` carries the tangents' rounding over `|t1 + t2| = eps`, about
/// L 1e-16 / eps = L 1e-12 here, inside the 1e-9 tolerance.
const MIN_HALF_TURN_MARGIN_RAD: f64 = 1e-4;

/// One course of a generated well: how the next station's direction comes from the last.
#[derive(Debug, Clone, Copy)]
enum Course {
    /// A dog leg of `dls * length` toward the direction `gamma` about the last tangent.
    Bend { dls: f64, length_m: f64, gamma: f64 },
    /// To an exactly or nearly vertical station (`inclination` 0 or below 1e-6 rad).
    Vertical {
        inclination: f64,
        azimuth: f64,
        dls: f64,
        extra_m: f64,
    },
    /// Almost a half turn: the dogleg is `pi - eps`.
    Reversal { eps: f64, gamma: f64, dls: f64 },
    /// No change of direction.
    Straight { length_m: f64 },
}

fn course_strategy() -> impl Strategy<Value = Course> {
    prop_oneof![
        4 => (0.0..MAX_DLS_RAD_PER_M, 0.5..60.0f64, 0.0..TAU)
            .prop_map(|(dls, length_m, gamma)| Course::Bend { dls, length_m, gamma }),
        1 => (prop_oneof![Just(0.0), 0.0..1e-6f64], 0.0..TAU, 0.05 * MAX_DLS_RAD_PER_M..MAX_DLS_RAD_PER_M, 0.5..30.0f64)
            .prop_map(|(inclination, azimuth, dls, extra_m)| Course::Vertical { inclination, azimuth, dls, extra_m }),
        1 => (MIN_HALF_TURN_MARGIN_RAD..0.05f64, 0.0..TAU, 0.3 * MAX_DLS_RAD_PER_M..MAX_DLS_RAD_PER_M)
            .prop_map(|(eps, gamma, dls)| Course::Reversal { eps, gamma, dls }),
        1 => (0.5..300.0f64).prop_map(|length_m| Course::Straight { length_m }),
    ]
}

/// A unit vector normal to the unit vector `t`.
fn normal_to(t: &Vector3<f64>) -> Vector3<f64> {
    let axis = if t.x.abs() < 0.5 { Vector3::x() } else { Vector3::y() };
    (axis - axis.dot(t) * t).normalize()
}

/// The angle between two unit vectors, accurate at both ends (the chord's half-angle form).
fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    2.0 * (b - a).norm().atan2((b + a).norm())
}

/// A station at `md_m` pointing along the unit vector `t` (N, E, V with V down).
fn station_along(md_m: f64, t: &Vector3<f64>) -> SurveyStation {
    SurveyStation {
        md_m,
        inclination_rad: t.x.hypot(t.y).atan2(t.z),
        azimuth_rad: t.y.atan2(t.x),
    }
}

fn direction(s: &SurveyStation) -> Vector3<f64> {
    tangent(s.inclination_rad, s.azimuth_rad)
}

/// The stations of a well starting at `first` and following `courses`.
fn build_well(first: SurveyStation, courses: &[Course]) -> Vec<SurveyStation> {
    let mut out = vec![first];
    let mut last = first;
    for c in courses {
        let t = direction(&last);
        // The direction `gamma` round the tangent, turned by `beta` from it.
        let bent = |beta: f64, gamma: f64| {
            let e1 = normal_to(&t);
            let n = gamma.cos() * e1 + gamma.sin() * t.cross(&e1);
            beta.cos() * t + beta.sin() * n
        };
        let next = match *c {
            Course::Bend { dls, length_m, gamma } => station_along(last.md_m + length_m, &bent(dls * length_m, gamma)),
            Course::Vertical {
                inclination,
                azimuth,
                dls,
                extra_m,
            } => {
                let s = SurveyStation {
                    md_m: 0.0,
                    inclination_rad: inclination,
                    azimuth_rad: azimuth,
                };
                let beta = angle_between(&t, &direction(&s));
                if beta > PI - MIN_HALF_TURN_MARGIN_RAD {
                    SurveyStation {
                        md_m: last.md_m + extra_m,
                        ..last
                    }
                } else {
                    SurveyStation {
                        md_m: last.md_m + beta / dls + extra_m,
                        ..s
                    }
                }
            }
            Course::Reversal { eps, gamma, dls } => station_along(last.md_m + (PI - eps) / dls, &bent(PI - eps, gamma)),
            Course::Straight { length_m } => SurveyStation {
                md_m: last.md_m + length_m,
                ..last
            },
        };
        out.push(next);
        last = next;
    }
    out
}

/// A well of 1 to 12 courses with, per course, where to split it (a fraction of its
/// length), if at all.
fn well_strategy() -> impl Strategy<Value = (Vec<SurveyStation>, Vec<Option<f64>>)> {
    let first =
        (0.0..500.0f64, prop_oneof![Just(0.0), 0.0..PI / 2.0], 0.0..TAU).prop_map(|(md_m, i, a)| SurveyStation {
            md_m,
            inclination_rad: i,
            azimuth_rad: a,
        });
    let courses = prop::collection::vec((course_strategy(), prop::option::of(0.001..0.999f64)), 1..12);
    (first, courses).prop_map(|(first, courses)| {
        let (c, splits): (Vec<Course>, Vec<Option<f64>>) = courses.into_iter().unzip();
        (build_well(first, &c), splits)
    })
}

/// The point of the circular arc from `p1` (tangent `t1`) to tangent `t2` over `length_m`,
/// at the fraction `f` of its length: `p1 + R (sin(f beta) t1 + (1 - cos(f beta)) n)` with
/// `R = L / beta` and `n = (t2 - cos(beta) t1) / sin(beta)` the unit normal toward `t2`,
/// written so that it stays accurate for small beta.
fn arc_point(p1: &Vector3<f64>, t1: &Vector3<f64>, t2: &Vector3<f64>, length_m: f64, f: f64) -> Vector3<f64> {
    let beta = angle_between(t1, t2);
    if beta < 1e-12 {
        return p1 + f * length_m * t1;
    }
    let along = (f * beta).sin() / beta;
    let across = 2.0 * (0.5 * f * beta).sin().powi(2) / (beta * beta.sin());
    p1 + length_m * (along * t1 + across * (t2 - beta.cos() * t1))
}

/// The arc's tangent at the fraction `f`: the slerp of the end tangents (normalised linear
/// interpolation where the dogleg is tiny; its error is of order beta^3).
fn arc_tangent(t1: &Vector3<f64>, t2: &Vector3<f64>, f: f64) -> Vector3<f64> {
    let beta = angle_between(t1, t2);
    if beta < 1e-6 {
        ((1.0 - f) * t1 + f * t2).normalize()
    } else {
        (((1.0 - f) * beta).sin() * t1 + (f * beta).sin() * t2) / beta.sin()
    }
}

fn position(p: &TrajectoryPoint) -> Vector3<f64> {
    Vector3::new(p.north_m, p.east_m, p.tvd_m)
}

fn minimum_curvature(s: &[SurveyStation], tie: Option<&TieIn>) -> Result<Vec<TrajectoryPoint>, TestCaseError> {
    trajectory::compute(s, trajectory::Method::MinimumCurvature, tie, 0.3)
        .map_err(|e| TestCaseError::fail(format!("{e}: {s:?}")))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Stations inserted on the arcs (their direction the arc's tangent there) leave every
    /// original station where it was, lie on the arcs themselves, and split each course's
    /// dogleg in proportion at the same dogleg severity. The tolerance is 1e-9 of the
    /// measured depth travelled (rounding is some 1e-15 a course).
    #[test]
    fn splitting_courses_on_their_arcs_moves_no_station((well, splits) in well_strategy()) {
        let whole = minimum_curvature(&well, None)?;
        let mut split = vec![well[0]];
        // For each inserted station: its index in `split`, its course and fraction.
        let mut inserted = Vec::new();
        for (k, pair) in well.windows(2).enumerate() {
            let (a, b) = (&pair[0], &pair[1]);
            if let Some(f) = splits[k] {
                let t = arc_tangent(&direction(a), &direction(b), f);
                inserted.push((split.len(), k, f));
                split.push(station_along(a.md_m + f * (b.md_m - a.md_m), &t));
            }
            split.push(*b);
        }
        let got = minimum_curvature(&split, None)?;
        let top = well[0].md_m;
        let tol = |md_m: f64| 1e-9 * (md_m - top + 1.0);
        let mut originals = got.iter().enumerate().filter(|(j, _)| !inserted.iter().any(|x| x.0 == *j));
        for (k, w) in whole.iter().enumerate() {
            let (j, g) = originals.next().ok_or_else(|| TestCaseError::fail("a station went missing"))?;
            let e = (position(g) - position(w)).norm();
            prop_assert!(e < tol(w.md_m), "station {} (now {}): moved {:e} m; {:?} vs {:?}", k, j, e, w, g);
        }
        for &(j, k, f) in &inserted {
            let (a, b) = (&well[k], &well[k + 1]);
            let (t1, t2) = (direction(a), direction(b));
            let length = b.md_m - a.md_m;
            let want = arc_point(&position(&whole[k]), &t1, &t2, length, f);
            let e = (position(&got[j]) - want).norm();
            prop_assert!(e < tol(b.md_m), "inserted station {} on course {} at {}: {:e} m off the arc", j, k, f, e);
            let beta = angle_between(&t1, &t2);
            let (before, after) = (&got[j], &got[j + 1]);
            prop_assert!((before.dogleg_rad - f * beta).abs() < 1e-9, "dogleg {} want {}", before.dogleg_rad, f * beta);
            prop_assert!((after.dogleg_rad - (1.0 - f) * beta).abs() < 1e-9, "dogleg {} want {}", after.dogleg_rad, (1.0 - f) * beta);
            let dls = beta / length;
            for p in [before, after] {
                prop_assert!((p.dls_rad_per_m - dls).abs() < 1e-9 * dls + 1e-12, "dls {} want {}", p.dls_rad_per_m, dls);
            }
        }
    }

    /// A survey computed in two parts, the second starting at the first's last station and
    /// tied on to its coordinates, gives the whole survey's coordinates, doglegs and
    /// severities.
    #[test]
    fn a_survey_split_in_two_and_tied_on_is_the_whole((well, _) in well_strategy(), at in any::<prop::sample::Index>()) {
        let k = at.index(well.len());
        let whole = minimum_curvature(&well, None)?;
        let upper = minimum_curvature(&well[..=k], None)?;
        let last = upper.last().ok_or_else(|| TestCaseError::fail("no stations"))?;
        let tie = TieIn { md_m: last.md_m, north_m: last.north_m, east_m: last.east_m, tvd_m: last.tvd_m, direction_rad: None };
        let lower = minimum_curvature(&well[k..], Some(&tie))?;
        let top = well[0].md_m;
        for (w, g) in whole.iter().zip(upper.iter().chain(lower.iter().skip(1))) {
            let tol = 1e-9 * (w.md_m - top + 1.0);
            prop_assert!((position(g) - position(w)).norm() < tol, "{:?} vs {:?}", w, g);
            prop_assert!((g.dogleg_rad - w.dogleg_rad).abs() < 1e-12 && (g.dls_rad_per_m - w.dls_rad_per_m).abs() < 1e-12);
            prop_assert!((g.vsec_m - w.vsec_m).abs() < tol);
        }
        // The tie station itself is where the tie-in put it.
        prop_assert_eq!(position(&lower[0]), position(last));
    }
}

// ---------------------------------------------------------------------------------------
// Allan deviation
// ---------------------------------------------------------------------------------------

/// A rate record: white noise of unit sigma plus a random walk `walk` times as large a
/// step (so the identified noise type varies along the curve).
fn rate_record(seed: u64, n: usize, walk: f64) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let g = Normal::new(0.0, 1.0).unwrap();
    let mut w = 0.0;
    (0..n)
        .map(|_| {
            w += walk * g.sample(&mut rng);
            g.sample(&mut rng) + w
        })
        .collect()
}

fn phase_of(rate: &[f64], tau0_s: f64) -> Vec<f64> {
    let mut x = rate.to_vec();
    rate_to_phase_in_place(&mut x, tau0_s);
    x
}

/// Every kind's curve at 6 taus a decade.
fn curves(x: &[f64], gaps: Option<&Gaps>, tau0_s: f64) -> Result<Vec<(Kind, Vec<Point>)>, TestCaseError> {
    Kind::ALL
        .iter()
        .map(|&kind| {
            let ms = averaging_factors(&TauSpec::PerDecade(6), kind, x.len(), tau0_s).map_err(TestCaseError::fail)?;
            Ok((kind, analyse(kind, x, gaps, tau0_s, &ms, CiOptions::default())))
        })
        .collect()
}

/// `y = k x` within `tol` relative, or within `k floor` absolute: rounding in the phase is
/// a fraction of the phase, not of the deviation, so a deviation the differences cancel
/// down to nearly nothing moves by more than `tol` of itself.
fn scaled_by(x: f64, y: f64, k: f64, tol: f64, floor: f64) -> bool {
    (y - k * x).abs() <= tol * (k * x).abs() + k * floor
}

/// The absolute rounding floor of a deviation of `y` (its unit): 1e-9 of the largest rate.
/// (Seen: 1e-12 of it, at m = 316 of 3000, where the deviation was 6e-7 of the rate.)
fn floor_of(y: &[f64]) -> f64 {
    1e-9 * y.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Curve `b` is curve `a` with every deviation and bound times `k`: the same taus, term
/// counts, noise types and EDFs.
fn curve_scaled_by(kind: Kind, a: &[Point], b: &[Point], k: f64, tol: f64, floor: f64) -> Result<(), TestCaseError> {
    prop_assert_eq!(a.len(), b.len(), "{:?}", kind);
    for (p, q) in a.iter().zip(b) {
        prop_assert_eq!((p.m, p.n, p.alpha), (q.m, q.n, q.alpha), "{:?}", kind);
        prop_assert_eq!(p.tau_s.to_bits(), q.tau_s.to_bits());
        prop_assert_eq!(p.edf.to_bits(), q.edf.to_bits(), "{:?} m {}", kind, p.m);
        prop_assert!(
            scaled_by(p.dev, q.dev, k, tol, floor),
            "{:?} m {}: {} -> {} (x{})",
            kind,
            p.m,
            p.dev,
            q.dev,
            k
        );
        match (p.ci, q.ci) {
            (Some((lo, hi)), Some((lo2, hi2))) => {
                prop_assert!(
                    scaled_by(lo, lo2, k, tol, floor) && scaled_by(hi, hi2, k, tol, floor),
                    "{:?} m {}",
                    kind,
                    p.m
                );
            }
            (None, None) => {}
            (c, d) => prop_assert!(false, "{:?} m {}: ci {:?} vs {:?}", kind, p.m, c, d),
        }
    }
    Ok(())
}

/// Both readings of the IEEE 952 terms, b's values `k` times a's, the same resolution.
fn readings_scaled_by(a: &[Reading], b: &[Reading], k: f64, tol: f64, floor: f64) -> Result<(), TestCaseError> {
    prop_assert_eq!(a.len(), b.len());
    for (r, s) in a.iter().zip(b) {
        prop_assert_eq!((r.term, r.resolved, &r.note), (s.term, s.resolved, &s.note));
        prop_assert_eq!(r.tau_range_s, s.tau_range_s, "{:?}", r.term);
        match (r.value, s.value) {
            (Some(x), Some(y)) => prop_assert!(scaled_by(x, y, k, tol, floor), "{:?}: {} -> {}", r.term, x, y),
            (None, None) => {}
            (x, y) => prop_assert!(false, "{:?}: {:?} vs {:?}", r.term, x, y),
        }
    }
    Ok(())
}

/// The noise terms read from the overlapping ADEV at 10 taus a decade (as `allan` does).
fn noise_of(
    x: &[f64],
    gaps: Option<&Gaps>,
    tau0_s: f64,
) -> Result<gyrosurvey::core::allan::noise::NoiseTerms, TestCaseError> {
    let ms = averaging_factors(&TauSpec::PerDecade(10), Kind::Oadev, x.len(), tau0_s).map_err(TestCaseError::fail)?;
    let curve: Vec<CurvePoint> = analyse(Kind::Oadev, x, gaps, tau0_s, &ms, CiOptions::default())
        .iter()
        .map(CurvePoint::from)
        .collect();
    Ok(noise_terms(&curve))
}

/// A record, its sample interval and, half the time, a few bad intervals (the gap-aware
/// estimators of `--gaps fill`).
fn record_strategy() -> impl Strategy<Value = (Vec<f64>, f64, Option<Gaps>)> {
    (
        any::<u64>(),
        400..3000usize,
        0.0..0.05f64,
        0.01..2.0f64,
        prop::option::of(prop::collection::vec(any::<prop::sample::Index>(), 1..4)),
    )
        .prop_map(|(seed, n, walk, tau0_s, bad)| {
            let y = rate_record(seed, n, walk);
            let gaps = bad.and_then(|bad| {
                let at: Vec<usize> = bad.iter().map(|i| i.index(n)).collect();
                Gaps::from_bad_intervals((0..n).map(|j| at.contains(&j)))
            });
            (y, tau0_s, gaps)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Multiplying the rate by c (either sign) multiplies every deviation and confidence
    /// bound by |c|, and every IEEE 952 term too (each is the square root of a variance
    /// coefficient, so |c|, not c^2); taus, term counts, noise types and EDFs are unchanged.
    /// 1e-10 relative, or 1e-9 of the largest rate absolute (`floor_of`): scaling by c rounds
    /// each phase point to 1e-16 of itself, and at long taus the differences can cancel the
    /// phase down to a deviation far below the rate, which then moves by more than 1e-10 of itself.
    #[test]
    fn allan_deviations_and_noise_terms_scale_with_the_data(
        (y, tau0_s, gaps) in record_strategy(),
        magnitude in -3.0..3.0f64,
        negative in any::<bool>(),
    ) {
        let c = if negative { -(10f64.powf(magnitude)) } else { 10f64.powf(magnitude) };
        let x = phase_of(&y, tau0_s);
        let yc: Vec<f64> = y.iter().map(|v| c * v).collect();
        let xc = phase_of(&yc, tau0_s);
        for ((kind, a), (_, b)) in curves(&x, gaps.as_ref(), tau0_s)?.iter().zip(curves(&xc, gaps.as_ref(), tau0_s)?) {
            curve_scaled_by(*kind, a, &b, c.abs(), 1e-10, floor_of(&y))?;
        }
        let (na, nb) = (noise_of(&x, gaps.as_ref(), tau0_s)?, noise_of(&xc, gaps.as_ref(), tau0_s)?);
        readings_scaled_by(&na.slope, &nb.slope, c.abs(), 1e-9, floor_of(&y))?;
        readings_scaled_by(&na.fit, &nb.fit, c.abs(), 1e-9, floor_of(&y))?;
    }

    /// A constant added to the rate changes no deviation (phase gains a straight line,
    /// which every difference cancels and TOTDEV's reflection continues); the Hadamard
    /// deviations also ignore a rate ramp (a parabola in phase). 1e-8 relative: the bias,
    /// up to 50 sigma, makes the phase points up to 50 n tau0 sigma, whose rounding
    /// (1e-16 of that, n <= 3000) shows in the differences at about 1e-11 of them.
    #[test]
    fn a_constant_rate_changes_no_deviation_and_a_ramp_no_hadamard_deviation(
        (y, tau0_s, gaps) in record_strategy(),
        bias in -50.0..50.0f64,
        ramp in -10.0..10.0f64,
    ) {
        let n = y.len() as f64;
        let x = phase_of(&y, tau0_s);
        let biased = phase_of(&y.iter().map(|v| v + bias).collect::<Vec<_>>(), tau0_s);
        // `ramp` sigma over the record.
        let ramped = phase_of(&y.iter().enumerate().map(|(k, v)| v + bias + ramp * k as f64 / n).collect::<Vec<_>>(), tau0_s);
        let plain = curves(&x, gaps.as_ref(), tau0_s)?;
        let floor = floor_of(&y) + 1e-9 * (bias.abs() + ramp.abs());
        for ((kind, a), (_, b)) in plain.iter().zip(curves(&biased, gaps.as_ref(), tau0_s)?) {
            curve_scaled_by(*kind, a, &b, 1.0, 1e-8, floor)?;
        }
        for ((kind, a), (_, b)) in plain.iter().zip(curves(&ramped, gaps.as_ref(), tau0_s)?) {
            if matches!(kind, Kind::Hdev | Kind::Ohdev) {
                curve_scaled_by(*kind, a, &b, 1.0, 1e-8, floor)?;
            }
        }
        let (na, nb) = (noise_of(&x, gaps.as_ref(), tau0_s)?, noise_of(&biased, gaps.as_ref(), tau0_s)?);
        readings_scaled_by(&na.slope, &nb.slope, 1.0, 1e-7, floor)?;
        readings_scaled_by(&na.fit, &nb.fit, 1.0, 1e-7, floor)?;
    }
}

/// Writes one column `name` of `values` (full precision: `{:e}` prints the shortest form
/// that reads back to the same f64).
fn write_column(path: &std::path::Path, name: &str, values: &[f64]) -> Result<(), TestCaseError> {
    let io = |e: std::io::Error| TestCaseError::fail(e.to_string());
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    writeln!(f, "{name}").map_err(io)?;
    for v in values {
        writeln!(f, "{v:e}").map_err(io)?;
    }
    f.flush().map_err(io)
}

fn allan_json(path: &std::path::Path, column: &str, data: &str, kind: Kind, rate_hz: f64) -> serde_json::Value {
    let path = path.display().to_string();
    let rate = rate_hz.to_string();
    common::json(&[
        "allan",
        &path,
        "--column",
        column,
        "--data",
        data,
        "--kind",
        kind.name(),
        "--rate",
        &rate,
        "--format",
        "json",
    ])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Through the binary: the rate file and a phase file holding its integral (from an
    /// arbitrary starting phase) give the same curve and noise terms. 1e-9 relative: the
    /// starting phase moves every phase point's rounding, about 1e-16 of x0 + its size.
    #[test]
    fn phase_input_of_the_integrated_rate_is_rate_input(
        (y, tau0_s, _) in record_strategy(),
        x0 in -100.0..100.0f64,
        kind in prop::sample::select(Kind::ALL.to_vec()),
    ) {
        let dir = tempfile::tempdir().map_err(|e| TestCaseError::fail(e.to_string()))?;
        let (rate_file, phase_file) = (dir.path().join("rate.csv"), dir.path().join("phase.csv"));
        write_column(&rate_file, "w_u", &y)?;
        let mut phase = vec![x0];
        for v in &y {
            let last = phase.last().copied().unwrap_or(x0);
            phase.push(last + tau0_s * v);
        }
        write_column(&phase_file, "x_u", &phase)?;
        let a = allan_json(&rate_file, "w_u", "rate", kind, 1.0 / tau0_s);
        let b = allan_json(&phase_file, "x_u", "phase", kind, 1.0 / tau0_s);
        let (pa, pb) = (a["points"].as_array(), b["points"].as_array());
        prop_assert!(pa.is_some_and(|p| !p.is_empty()), "{}", a);
        prop_assert_eq!(pa.map(Vec::len), pb.map(Vec::len));
        let close = |u: &serde_json::Value, v: &serde_json::Value| match (u.as_f64(), v.as_f64()) {
            (Some(u), Some(v)) => scaled_by(u, v, 1.0, 1e-9, 0.0),
            _ => u == v,
        };
        for (p, q) in pa.into_iter().flatten().zip(pb.into_iter().flatten()) {
            for key in ["tau_s", "n", "alpha", "edf"] {
                prop_assert_eq!(&p[key], &q[key], "{:?} {}: {} vs {}", kind, key, p, q);
            }
            for key in ["dev", "ci_low", "ci_high"] {
                prop_assert!(close(&p[key], &q[key]), "{:?} {}: {} vs {}", kind, key, p, q);
            }
        }
        for reading in ["slope", "fit"] {
            let (ra, rb) = (&a["noise_terms"][reading], &b["noise_terms"][reading]);
            prop_assert_eq!(ra.as_array().map(Vec::len), rb.as_array().map(Vec::len));
            for (r, s) in ra.as_array().into_iter().flatten().zip(rb.as_array().into_iter().flatten()) {
                prop_assert!(close(&r["value"], &s["value"]) && r["resolved"] == s["resolved"], "{}: {} vs {}", reading, r, s);
            }
        }
    }
}
