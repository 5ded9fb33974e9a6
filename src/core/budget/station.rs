//! The per-station error budget of this probe (docs/METHOD.md section 6): the azimuth and
//! inclination sigmas of one point station split by error source, and sweeps of them over
//! inclination, azimuth and latitude.
//!
//! A station is given by its attitude (inclination, azimuth, and the frame toolface at
//! position 1, or "unknown"). Its five frame positions are laid out as the probe takes them
//! ([`nominal_positions`]: exact readings, the acquisition's timing), the compassing method
//! solves them, and [`crate::core::compass::sigma`] linearises that solver over every error
//! source of the sensor specification — the same propagation that gives `compass` its
//! predicted sigmas, so the budget's total is the compass's sigma. An unknown toolface (a
//! stations file has none; the housing turns freely between stations) gives the RMS over
//! toolface: the variances averaged over [`TOOLFACES`] equally spaced toolfaces.
//!
//! Conventions (docs/METHOD.md section 2): azimuth of the down-hole direction clockwise from
//! north, [0, 2 pi); inclination from the vertical, [0, pi]; toolface psi of the frame at
//! position 1, psi = 0 puts +y on the high side.

use crate::core::compass::breakdown;
use crate::core::compass::sigma::{Breakdown, Sigmas, Source};
use crate::core::compass::{branch_test, estimate, CompassOptions, Estimate, Method, NOMINAL_RAD};
use crate::core::earth::Site;
use crate::core::frames::f_from_g;
use crate::core::sample::PositionMean;
use crate::core::sensor::{Acquisition, SensorSpec};
use nalgebra::Vector3;
use std::f64::consts::TAU;

/// Toolfaces averaged over when the toolface is unknown (every 15 deg). The variance is a
/// smooth periodic function of the toolface whose harmonics fall off by about a factor 4
/// each, so the equally spaced mean is exact to about 1e-7 of it.
pub const TOOLFACES: usize = 24;

/// The smallest inclination a budget is evaluated at, rad (see [`station_budget`]).
pub const MIN_INCLINATION_RAD: f64 = 1e-6;

/// Where a station is: its attitude, SI.
///
/// # Units
/// Radians: `inclination_rad` [0, pi], `azimuth_rad` clockwise from north (any finite
/// value), `toolface_rad` the frame toolface at position 1 (None: unknown, RMS over it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationAttitude {
    pub inclination_rad: f64,
    pub azimuth_rad: f64,
    pub toolface_rad: Option<f64>,
}

/// How the budget is computed: method, sensor, timing.
#[derive(Debug, Clone, PartialEq)]
pub struct BudgetOptions {
    /// The compassing method whose answer is budgeted.
    pub method: Method,
    pub spec: SensorSpec,
    /// Averaging time and turn time of the five positions.
    pub acquisition: Acquisition,
    /// Below this inclination the station has no azimuth (as `compass --vertical-deg`): the
    /// frame heading carries the gyro's answer, rad.
    pub vertical_rad: f64,
}

impl BudgetOptions {
    /// The compassing options of the budgeted method, the gyro's sensitive axis in F
    /// being `gyro_axis`.
    fn compass(&self, gyro_axis: Vector3<f64>) -> CompassOptions {
        CompassOptions {
            method: self.method,
            spec: self.spec.clone(),
            default_tau_s: self.acquisition.tau_s,
            vertical_rad: self.vertical_rad,
            gyro_axis,
            ..CompassOptions::default()
        }
    }
}

impl Default for BudgetOptions {
    fn default() -> Self {
        BudgetOptions {
            method: Method::Lsq,
            spec: SensorSpec::default(),
            acquisition: Acquisition::default(),
            vertical_rad: CompassOptions::default().vertical_rad,
        }
    }
}

/// The budget of one station: variances by source (toolface-averaged where the toolface
/// is unknown).
#[derive(Debug, Clone, PartialEq)]
pub struct StationBudget {
    /// True below [`BudgetOptions::vertical_rad`]: the azimuth is undefined and
    /// `heading_rad` of the sigmas is the gyro's answer.
    pub vertical: bool,
    pub breakdown: Breakdown,
}

impl StationBudget {
    /// All sources together, 1 sigma, SI.
    pub fn total(&self) -> Sigmas {
        self.breakdown.total()
    }

    /// One source's share, 1 sigma, SI.
    pub fn of(&self, source: Source) -> Sigmas {
        self.breakdown.of(source)
    }
}

/// Mid-times of the five averaging windows relative to the first, s: each position is held
/// `tau_s`, the frame turns 90 deg in `turn_time_s` between positions 1-4 and goes back from
/// 270 to 0 deg (three turn times), as the simulator and the probe do.
pub fn position_times_s(acq: &Acquisition) -> [f64; 5] {
    let step = acq.tau_s + acq.turn_time_s;
    [0.0, step, 2.0 * step, 3.0 * step, 4.0 * step + 2.0 * acq.turn_time_s]
}

/// The five positions of an error-free station at `(azimuth, inclination, toolface)`:
/// the gyro on x reads the earth rate `x . M(A, theta, psi01 + d_k) Omega`, the
/// accelerometers `M (0, 0, g)`, the frame angle sensor `d_k` (0, 90, 180, 270, 0 deg),
/// each held `acq.tau_s` at [`position_times_s`].
///
/// # Units
/// Angles in rad (see [`StationAttitude`]); returns SI readings.
pub fn nominal_positions(
    azimuth_rad: f64,
    inclination_rad: f64,
    toolface_rad: f64,
    site: &Site,
    acq: &Acquisition,
) -> Vec<PositionMean> {
    let times = position_times_s(acq);
    let up = Vector3::new(0.0, 0.0, site.gravity_mps2);
    (0..5)
        .map(|k| {
            let d = NOMINAL_RAD[k];
            let m = f_from_g(azimuth_rad, inclination_rad, toolface_rad + d);
            PositionMean {
                position: k as u8 + 1,
                t_s: times[k],
                frame_rad: Some(d),
                gyro_rps: (m * site.earth_rate_enu_rps()).x,
                accel_mps2: m * up,
                samples: None,
                duration_s: Some(acq.tau_s),
                rejected: None,
            }
        })
        .collect()
}

/// The inclination a station's budget is evaluated at: exactly vertical, the
/// inclination's error is a tilt in any direction and its first order vanishes, so a hair
/// off the vertical (the tilt toward the high side).
fn budget_inclination(att: &StationAttitude) -> f64 {
    att.inclination_rad.max(MIN_INCLINATION_RAD)
}

/// The error-free station at one toolface: its positions, the method's answer and the
/// linearised breakdown; None where the method cannot solve it.
fn error_free(
    att: &StationAttitude,
    toolface_rad: f64,
    site: &Site,
    copts: &CompassOptions,
    acq: &Acquisition,
) -> Option<(Vec<PositionMean>, Estimate, Breakdown)> {
    let positions = nominal_positions(att.azimuth_rad, budget_inclination(att), toolface_rad, site, acq);
    let nominal = estimate(&positions, site, copts).ok()?;
    let b = breakdown(&positions, site, copts, &nominal);
    Some((positions, nominal, b))
}

/// The breakdown of one station at a known toolface; None where the method cannot solve
/// the error-free station.
fn at_toolface(
    att: &StationAttitude,
    toolface_rad: f64,
    site: &Site,
    copts: &CompassOptions,
    acq: &Acquisition,
) -> Option<Breakdown> {
    let (positions, nominal, mut b) = error_free(att, toolface_rad, site, copts, acq)?;
    let inclination = budget_inclination(att);
    b.widen_gyro_noise(nominal.profile_sigma_rad);
    // Error-free, the branch test sees its expected statistic: where even that does not
    // decide between A and the other branch, no sigma bounds the azimuth.
    if inclination >= copts.vertical_rad && branch_test(&positions, site, copts, &nominal, &b.total()).1.is_some() {
        b.set_azimuth_unbounded();
    }
    Some(b)
}

/// The per-station budget: each source's share of the azimuth (or heading), inclination,
/// earth-rate and gravity sigmas, and their total (docs/METHOD.md section 6). None where the
/// method cannot solve the station. A station closer to the vertical than
/// [`MIN_INCLINATION_RAD`] is evaluated there (exactly vertical, the first-order error of
/// the inclination vanishes). A sigma is infinite where one sigma of a source makes the
/// answer jump, or where even error-free readings do not decide the branch test between A
/// and the other branch (near the horizontal the single gyro tells A from 180 deg - A only
/// through cos(theta)).
///
/// # Units
/// SI in and out; see [`StationAttitude`].
pub fn station_budget(att: &StationAttitude, site: &Site, opts: &BudgetOptions) -> Option<StationBudget> {
    let copts = opts.compass(Vector3::x());
    let breakdown = match att.toolface_rad {
        Some(tf) => at_toolface(att, tf, site, &copts, &opts.acquisition)?,
        None => {
            let mut mean = Breakdown::default();
            for j in 0..TOOLFACES {
                let tf = TAU * j as f64 / TOOLFACES as f64;
                mean.add_scaled(
                    &at_toolface(att, tf, site, &copts, &opts.acquisition)?,
                    1.0 / TOOLFACES as f64,
                );
            }
            mean
        }
    };
    Some(StationBudget {
        vertical: att.inclination_rad < opts.vertical_rad,
        breakdown,
    })
}

/// Whether the linearised budget holds at a station: the ISCWSA-form
/// covariance along a well and the per-station sigmas are first-order, and near the
/// horizontal the single gyro's answer is not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearValidity {
    /// The linearised sigmas hold.
    Holds,
    /// Least squares' heading is found from the misfit's curvature rather than its slope:
    /// the profile sigma exceeds the linearised one (`core::compass::sigma::Breakdown::widen_gyro_noise`),
    /// and a first-order covariance understates the azimuth.
    Nonlinear,
    /// Even error-free readings would not decide between A and the other branch: no
    /// sigma bounds the azimuth.
    Ambiguous,
}

impl LinearValidity {
    pub fn name(self) -> &'static str {
        match self {
            LinearValidity::Holds => "holds",
            LinearValidity::Nonlinear => "nonlinear",
            LinearValidity::Ambiguous => "ambiguous",
        }
    }

    /// Why the linear model does not hold, for messages; None where it holds.
    pub fn why(self) -> Option<&'static str> {
        match self {
            LinearValidity::Holds => None,
            LinearValidity::Nonlinear => Some("the heading is found from the misfit's curvature, not its slope"),
            LinearValidity::Ambiguous => Some("the gyro does not decide A from 180 deg - A"),
        }
    }
}

/// [`LinearValidity`] of a station at `att` for the budgeted method: the worst over the
/// toolfaces the budget averages (or at the one given). Below the vertical limit it holds.
///
/// # Units
/// SI in; see [`StationAttitude`].
pub fn linear_validity(att: &StationAttitude, site: &Site, opts: &BudgetOptions) -> LinearValidity {
    let copts = opts.compass(Vector3::x());
    if budget_inclination(att) < copts.vertical_rad {
        return LinearValidity::Holds;
    }
    let toolfaces: Vec<f64> = match att.toolface_rad {
        Some(tf) => vec![tf],
        None => (0..TOOLFACES).map(|j| TAU * j as f64 / TOOLFACES as f64).collect(),
    };
    let mut worst = LinearValidity::Holds;
    for tf in toolfaces {
        let Some((positions, nominal, b)) = error_free(att, tf, site, &copts, &opts.acquisition) else {
            return LinearValidity::Ambiguous;
        };
        if branch_test(&positions, site, &copts, &nominal, &b.total()).1.is_some() {
            return LinearValidity::Ambiguous;
        }
        let mut widened = b.clone();
        widened.widen_gyro_noise(nominal.profile_sigma_rad);
        if widened.total().azimuth_rad > b.total().azimuth_rad {
            worst = LinearValidity::Nonlinear;
        }
    }
    worst
}

/// The budget of a measured station: its own positions (their times, durations and frame
/// angles) solved by the method, and the attitude found. The total is the compass's
/// predicted sigma of that station. `gyro_axis`: the gyro's sensitive axis in F (from the
/// calibration's misalignment; x when neutral). None where the method cannot solve it.
///
/// # Units
/// SI in and out; see [`StationAttitude`] (the toolface is the one solved).
pub fn measured_station_budget(
    positions: &[PositionMean],
    site: &Site,
    opts: &BudgetOptions,
    gyro_axis: Vector3<f64>,
) -> Option<(StationAttitude, StationBudget)> {
    let copts = opts.compass(gyro_axis);
    let nominal = estimate(positions, site, &copts).ok()?;
    let attitude = StationAttitude {
        inclination_rad: nominal.inclination_rad,
        azimuth_rad: nominal.azimuth_rad,
        toolface_rad: Some(nominal.toolface_rad),
    };
    let budget = StationBudget {
        vertical: nominal.inclination_rad < opts.vertical_rad,
        breakdown: {
            let mut b = breakdown(positions, site, &copts, &nominal);
            b.widen_gyro_noise(nominal.profile_sigma_rad);
            b
        },
    };
    Some((attitude, budget))
}

/// Which quantity a sweep varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepAxis {
    /// 0 to 90 deg by 5.
    Inclination,
    /// 0 to 345 deg by 15.
    Azimuth,
    /// 0 to 85 deg by 5.
    Latitude,
}

impl SweepAxis {
    pub const ALL: [SweepAxis; 3] = [SweepAxis::Inclination, SweepAxis::Azimuth, SweepAxis::Latitude];

    pub fn name(self) -> &'static str {
        match self {
            SweepAxis::Inclination => "inclination",
            SweepAxis::Azimuth => "azimuth",
            SweepAxis::Latitude => "latitude",
        }
    }

    /// The values swept, deg.
    pub fn values_deg(self) -> Vec<f64> {
        let (step, n) = match self {
            SweepAxis::Inclination => (5.0, 19),
            SweepAxis::Azimuth => (15.0, 24),
            SweepAxis::Latitude => (5.0, 18),
        };
        (0..n).map(|i| step * i as f64).collect()
    }
}

/// One point of a sweep: where, and its budget (None where the method cannot solve it).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    pub axis: SweepAxis,
    pub attitude: StationAttitude,
    pub latitude_rad: f64,
    pub budget: Option<StationBudget>,
}

/// The budget against inclination, azimuth and latitude ([`SweepAxis::values_deg`]), each
/// varied alone around `base` at `base_latitude_rad` (normal gravity at every latitude).
///
/// # Units
/// Radians (see [`StationAttitude`]); latitude north positive.
pub fn sweep(base: &StationAttitude, base_latitude_rad: f64, opts: &BudgetOptions) -> Vec<SweepPoint> {
    use rayon::prelude::*;
    let mut points = Vec::new();
    for axis in SweepAxis::ALL {
        for v in axis.values_deg() {
            let v = v.to_radians();
            let (mut att, mut lat) = (*base, base_latitude_rad);
            match axis {
                SweepAxis::Inclination => att.inclination_rad = v,
                SweepAxis::Azimuth => att.azimuth_rad = v,
                SweepAxis::Latitude => lat = v,
            }
            points.push((axis, att, lat));
        }
    }
    points
        .into_par_iter()
        .map(|(axis, attitude, latitude_rad)| SweepPoint {
            axis,
            attitude,
            latitude_rad,
            budget: station_budget(&attitude, &Site::at_latitude(latitude_rad), opts),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::compass::sigma::{sigma_azimuth_eq5, sigma_azimuth_eq7, sigma_wx_eq4};
    use crate::core::compass::{solve_station, Formula};
    use crate::core::earth::EARTH_RATE_RPS;
    use crate::core::sample::StationPositions;
    use crate::core::simulate::perfect_sensor;
    use crate::units::{g_to_mps2, wrap_pi};

    fn deg(x: f64) -> f64 {
        x.to_radians()
    }

    /// The breakdown of the closed form with its azimuth formula fixed to `f`.
    fn closed_with(f: Formula, az: f64, inc: f64, tf: f64, site: &Site, spec: &SensorSpec) -> Breakdown {
        let acq = Acquisition::default();
        let copts = CompassOptions {
            method: Method::Closed,
            spec: spec.clone(),
            ..CompassOptions::default()
        };
        let ps = nominal_positions(az, inc, tf, site, &acq);
        let mut est = estimate(&ps, site, &copts).unwrap();
        // Error-free readings: (5) and (7) give the same attitude; the perturbed
        // solutions are re-solved with the formula named here.
        est.formula = f;
        breakdown(&ps, site, &copts, &est)
    }

    const CASES: [(f64, f64, f64, f64); 4] = [
        (30.0, 20.0, 10.0, 60.0),
        (120.0, 50.0, 200.0, 30.0),
        (250.0, 70.0, 300.0, 10.0),
        (340.0, 8.0, 95.0, 72.0),
    ];

    #[test]
    fn nominal_positions_come_back_exactly() {
        let site = Site::at_latitude(deg(55.0));
        for method in Method::ALL {
            let copts = CompassOptions {
                method,
                ..CompassOptions::default()
            };
            for &(az, inc, tf, _) in &CASES {
                let ps = nominal_positions(deg(az), deg(inc), deg(tf), &site, &Acquisition::default());
                let e = estimate(&ps, &site, &copts).unwrap();
                assert!(wrap_pi(e.azimuth_rad - deg(az)).abs() < 1e-9, "{method:?} {az}");
                assert!((e.inclination_rad - deg(inc)).abs() < 1e-12);
                assert!(wrap_pi(e.toolface_rad - deg(tf)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn gyro_part_is_eqs_5_and_7() {
        let spec = SensorSpec::default();
        let s = spec.gyro_position_sigma_rps(Acquisition::default().tau_s);
        let (s1, s2) = sigma_wx_eq4(s);
        for &(az, inc, tf, lat) in &CASES {
            let site = Site::at_latitude(deg(lat));
            let (a, i, p, l) = (deg(az), deg(inc), deg(tf), deg(lat));
            for f in [Formula::Eq5, Formula::Eq7] {
                let got = closed_with(f, a, i, p, &site, &spec).of(Source::GyroNoise).azimuth_rad;
                let want = match f {
                    Formula::Eq5 => sigma_azimuth_eq5(a, p, l, s1, s2),
                    _ => sigma_azimuth_eq7(a, i, p, l, s1, s2),
                };
                // One sigma of the readings is 0.4 % of the earth rate: the central difference
                // sees the curvature of asin (eq. 5) at the 1e-4 level where cos A is small.
                assert!((got / want - 1.0).abs() < 1e-3, "{f:?} {az},{inc}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn accelerometer_part_is_eqs_8_and_9() {
        // Eqs. (8), (9) with the accelerometer errors of the carousel average: the noise of
        // each axis averaged with weights 1/2, 1, 1, 1, 1/2 (sigma sqrt(3.5)/4 of one
        // position's, independent in x_psi, y_psi and z); of a bias only z is left
        // (x and y cancel over the four directions).
        let spec = SensorSpec {
            accel_noise_mps2_rhz: g_to_mps2(1e-4),
            accel_bias_mps2: g_to_mps2(1e-4),
            ..perfect_sensor()
        };
        let sn = spec.accel_position_sigma_mps2(Acquisition::default().tau_s) * 3.5f64.sqrt() / 4.0;
        for &(az, inc, tf, lat) in &CASES {
            let site = Site::at_latitude(deg(lat));
            let g = site.gravity_mps2;
            let (a, i, p, l) = (deg(az), deg(inc), deg(tf), deg(lat));
            let (sa, ca) = a.sin_cos();
            let (st, ct) = i.sin_cos();
            let tp = l.tan();
            // Eq. (8): dA cA = dn_xpsi / (g st) (ct cA + tanphi st).
            let eq8 = sn / (g * st) * ((ct * ca + tp * st) / ca).abs();
            // Eq. (9): the toolface part and the inclination part.
            let k_psi = (st * ca * tp + (sa * sa + ca * ca * ct * ct) / ct) / st;
            let k_theta = sa * (ct * tp - st * ca) / ct;
            let eq9 = sn / g * k_psi.hypot(k_theta);
            // The inclination error (dn_ypsi ct - dn_z st) / g and, from the bias, -st bz / g.
            let inc_noise = sn / g;
            let inc_bias = st * spec.accel_bias_mps2 / g;
            for (f, want) in [(Formula::Eq5, eq8), (Formula::Eq7, eq9)] {
                let b = closed_with(f, a, i, p, &site, &spec);
                let noise = b.of(Source::AccelNoise);
                let bias = b.of(Source::AccelBias);
                let at = format!("{f:?} {az},{inc},{tf},{lat}");
                assert!(
                    (noise.azimuth_rad / want - 1.0).abs() < 1e-4,
                    "{at}: {} vs {want}",
                    noise.azimuth_rad
                );
                assert!((noise.inclination_rad / inc_noise - 1.0).abs() < 1e-4, "{at}");
                assert!((bias.inclination_rad / inc_bias - 1.0).abs() < 1e-4, "{at}");
                // The bias acts through dtheta alone: none in (5), eq. (9)'s last term in (7).
                let bias_az = if f == Formula::Eq5 {
                    0.0
                } else {
                    inc_bias * k_theta.abs()
                };
                assert!((bias.azimuth_rad - bias_az).abs() < 1e-4 * bias_az + 1e-12, "{at}");
            }
        }
    }

    #[test]
    fn the_sources_add_up_to_the_compass_sigma() {
        let spec = SensorSpec {
            gyro_misalignment_rad: deg(0.03),
            accel_misalignment_rad: deg(0.03),
            gyro_g_sensitivity_residual_rps_per_mps2: 1e-8,
            ..SensorSpec::default()
        };
        let acq = Acquisition::default();
        for method in Method::ALL {
            for &(az, inc, tf, lat) in &CASES {
                let site = Site::at_latitude(deg(lat));
                let att = StationAttitude {
                    inclination_rad: deg(inc),
                    azimuth_rad: deg(az),
                    toolface_rad: Some(deg(tf)),
                };
                let opts = BudgetOptions {
                    method,
                    spec: spec.clone(),
                    ..BudgetOptions::default()
                };
                let b = station_budget(&att, &site, &opts).unwrap();
                let st = StationPositions {
                    station: 1,
                    md_m: 0.0,
                    positions: nominal_positions(deg(az), deg(inc), deg(tf), &site, &acq),
                    problems: Vec::new(),
                };
                let copts = CompassOptions {
                    method,
                    spec: spec.clone(),
                    ..CompassOptions::default()
                };
                let sol = solve_station(&st, &site, &copts);
                let total = b.total();
                let sum: f64 = Source::ALL.iter().map(|s| b.of(*s).azimuth_rad.powi(2)).sum();
                // The sources add in quadrature but for their second-order means, which add
                // linearly (Breakdown) and are small here.
                assert!(
                    (sum.sqrt() / total.azimuth_rad - 1.0).abs() < 1e-3,
                    "{method:?} az {az} inc {inc}: {} vs {}",
                    sum.sqrt(),
                    total.azimuth_rad
                );
                let want = sol.sigma_azimuth_rad.unwrap();
                assert!(
                    (total.azimuth_rad / want - 1.0).abs() < 1e-12,
                    "{method:?}: {} vs {want}",
                    total.azimuth_rad
                );
                let want = sol.sigma_inclination_rad.unwrap();
                assert!((total.inclination_rad / want - 1.0).abs() < 1e-12);
                // Only the paper's form leaves a drift term; least squares reads the frame stops.
                assert_eq!(b.of(Source::GyroDrift).azimuth_rad > 0.0, method == Method::Paper);
                if method == Method::Lsq {
                    assert!(b.of(Source::FramePosition).azimuth_rad < 1e-9 * total.azimuth_rad);
                }
                for s in [
                    Source::GyroMisalignment,
                    Source::AccelMisalignment,
                    Source::GyroGSensitivity,
                ] {
                    assert!(b.of(s).azimuth_rad > 0.0, "{s:?}");
                }
            }
        }
    }

    #[test]
    fn position_1s_frame_stop_turns_the_true_heading() {
        // At a vertical station the heading is that of the frame at position 1: its stop
        // error moves the truth, and least squares (reading the frame angle) follows it.
        let site = Site::at_latitude(deg(50.0));
        let att = StationAttitude {
            inclination_rad: deg(0.1),
            azimuth_rad: deg(20.0),
            toolface_rad: Some(deg(70.0)),
        };
        for method in Method::ALL {
            let opts = BudgetOptions {
                method,
                ..BudgetOptions::default()
            };
            let b = station_budget(&att, &site, &opts).unwrap();
            assert!(b.vertical);
            let frame = b.of(Source::FramePosition).heading_rad;
            let total = b.total().heading_rad;
            if method == Method::Lsq {
                assert!(frame < 1e-6 * total, "{frame}");
            } else {
                // The closed forms take the nominal 90-degree steps.
                assert!(frame > 1e-3 * total, "{method:?}: {frame}");
            }
        }
    }

    #[test]
    fn unknown_toolface_is_the_rms_over_toolface() {
        let site = Site::at_latitude(deg(45.0));
        let opts = BudgetOptions::default();
        let at = |tf: Option<f64>| {
            let att = StationAttitude {
                inclination_rad: deg(40.0),
                azimuth_rad: deg(70.0),
                toolface_rad: tf,
            };
            station_budget(&att, &site, &opts).unwrap()
        };
        let rms = at(None).total().azimuth_rad;
        // A finer mean over toolface gives the same: the 24-point mean has converged.
        let n = 97;
        let fine = ((0..n)
            .map(|j| at(Some(TAU * (j as f64 + 0.3) / n as f64)).total().azimuth_rad.powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        // (To 1e-5: the second-order means of Breakdown average linearly, their squares not.)
        assert!((rms / fine - 1.0).abs() < 1e-5, "{rms} vs {fine}");
        // The gyro noise of least squares: sigma_wx / (Omega cphi sqrt(1 - sA^2 st^2)).
        let s = opts.spec.gyro_position_sigma_rps(opts.acquisition.tau_s);
        let (sa, st) = (deg(70.0).sin(), deg(40.0).sin());
        let want = crate::core::budget::probe_model::lsq_wx_sigma(s, &opts.acquisition)
            / (EARTH_RATE_RPS * site.latitude_rad.cos() * (1.0 - sa * sa * st * st).sqrt());
        let got = at(None).of(Source::GyroNoise).azimuth_rad;
        assert!((got / want - 1.0).abs() < 1e-4, "{got} vs {want}");
    }

    #[test]
    fn sweep_covers_the_three_axes() {
        let base = StationAttitude {
            inclination_rad: deg(30.0),
            azimuth_rad: deg(45.0),
            toolface_rad: None,
        };
        let pts = sweep(&base, deg(60.0), &BudgetOptions::default());
        assert_eq!(pts.len(), 19 + 24 + 18);
        for p in &pts {
            let b = p.budget.as_ref().unwrap();
            assert_eq!(b.vertical, p.attitude.inclination_rad < deg(0.3));
            assert!(b.total().inclination_rad > 0.0);
            // Exactly horizontal the gyro in the cross-section cannot tell A from 180 - A.
            let horizontal = p.attitude.inclination_rad == deg(90.0);
            let answer = if b.vertical {
                b.total().heading_rad
            } else {
                b.total().azimuth_rad
            };
            assert_eq!(answer.is_finite(), !horizontal, "{p:?}");
        }
        let by = |axis: SweepAxis| pts.iter().filter(move |p| p.axis == axis);
        // The azimuth sigma grows with latitude as 1 / cos(phi) (the gyro part dominates).
        let lat: Vec<f64> = by(SweepAxis::Latitude)
            .map(|p| p.budget.as_ref().unwrap().total().azimuth_rad)
            .collect();
        assert!(lat.windows(2).all(|w| w[1] > w[0]));
        assert!(by(SweepAxis::Azimuth).all(|p| p.latitude_rad == deg(60.0) && p.attitude.inclination_rad == deg(30.0)));
    }
}
