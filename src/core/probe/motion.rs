//! How the probe moves and what its motion does to the true signals: the frame's attitude
//! and its rates, the angular rate of the frame (earth rate plus the kinematic rate of
//! docs/METHOD.md eq. 16), the specific force, the winch's travel profile between stops and the
//! frame's raised-cosine turn.

use crate::core::earth::Site;
use crate::core::frames::f_from_g;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

/// Acceleration and braking of the winch, m/s^2.
pub const TRAVEL_ACCEL_MPS2: f64 = 0.5;

/// The attitude of the frame.
///
/// # Units
/// Radians: `azimuth_rad` of the down-hole direction clockwise from north (any finite
/// value), `inclination_rad` from the vertical in [0, pi], `toolface_rad` the frame
/// toolface psi (the housing's toolface plus the frame angle; psi = 0 puts +y on the high
/// side).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    pub azimuth_rad: f64,
    pub inclination_rad: f64,
    pub toolface_rad: f64,
}

impl Attitude {
    /// `M = f_from_g(A, theta, psi)`: takes geographic (ENU) components into the frame's.
    pub fn m(&self) -> Matrix3<f64> {
        f_from_g(self.azimuth_rad, self.inclination_rad, self.toolface_rad)
    }
}

/// The rates of the attitude's angles, rad/s: A', theta' and psi' (the housing's turn plus
/// the frame's).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AttitudeRates {
    pub azimuth_rps: f64,
    pub inclination_rps: f64,
    pub toolface_rps: f64,
}

/// The angular rate of the frame relative to inertial space, in F, rad/s: the earth rate
/// `M Omega_enu` plus the kinematic rates of docs/METHOD.md eq. 16 (`theta' cos psi - A' sin
/// theta sin psi`, `-theta' sin psi - A' sin theta cos psi`, `-A' cos theta + psi'`).
///
/// `m` is `attitude.m()` (passed in, the caller needs it too), `earth_enu_rps` the site's
/// earth rate in ENU.
pub fn angular_rate_rps(
    attitude: &Attitude,
    m: &Matrix3<f64>,
    earth_enu_rps: &Vector3<f64>,
    rates: &AttitudeRates,
) -> Vector3<f64> {
    let (st, ct) = attitude.inclination_rad.sin_cos();
    let (sp, cp) = attitude.toolface_rad.sin_cos();
    let earth = |row: usize| m.row(row).transpose().dot(earth_enu_rps);
    Vector3::new(
        earth(0) + (rates.inclination_rps * cp - rates.azimuth_rps * st * sp),
        earth(1) - rates.inclination_rps * sp - rates.azimuth_rps * st * cp,
        earth(2) - rates.azimuth_rps * ct + rates.toolface_rps,
    )
}

/// The specific force in F, m/s^2, of a probe that accelerates along its own axis only:
/// gravity's reaction `M (0, 0, g)` less `md_accel_mps2` (d^2(md)/dt^2, positive speeding
/// up down-hole) on z, down-hole being -z. The centripetal acceleration of a curved path
/// is left out (see [`path_specific_force_mps2`]).
pub fn axial_specific_force_mps2(m: &Matrix3<f64>, gravity_mps2: f64, md_accel_mps2: f64) -> Vector3<f64> {
    let mut n = m.column(2) * gravity_mps2;
    n.z -= md_accel_mps2;
    n
}

/// The specific force in F, m/s^2, of a probe following a curved path: gravity's reaction
/// plus the path's acceleration `s'' t + s'^2 dt/ds`, `t` the down-hole tangent in ENU at
/// inclination `inclination_rad` and azimuth `azimuth_rad`, its change per metre from
/// `inclination_per_m` and `azimuth_per_m` (rad/m), `md_rate_mps` and `md_accel_mps2` the
/// speed and acceleration along the hole (m/s, m/s^2).
#[allow(clippy::too_many_arguments)]
pub fn path_specific_force_mps2(
    m: &Matrix3<f64>,
    gravity_mps2: f64,
    inclination_rad: f64,
    azimuth_rad: f64,
    inclination_per_m: f64,
    azimuth_per_m: f64,
    md_rate_mps: f64,
    md_accel_mps2: f64,
) -> Vector3<f64> {
    let (si, ci) = inclination_rad.sin_cos();
    let (sa, ca) = azimuth_rad.sin_cos();
    let t_enu = Vector3::new(si * sa, si * ca, -ci);
    let dt_ds =
        inclination_per_m * Vector3::new(ci * sa, ci * ca, si) + azimuth_per_m * Vector3::new(si * ca, -si * sa, 0.0);
    let acc_enu = md_accel_mps2 * t_enu + md_rate_mps * md_rate_mps * dt_ds;
    m * (Vector3::new(0.0, 0.0, gravity_mps2) + acc_enu)
}

/// The true signals of a probe at `attitude` moving at `rates` and accelerating along its
/// axis at `md_accel_mps2` (m/s^2): the angular rate of F ([`angular_rate_rps`], rad/s) and
/// the specific force ([`axial_specific_force_mps2`], m/s^2), both in F.
pub fn axial_signals(
    site: &Site,
    attitude: &Attitude,
    rates: &AttitudeRates,
    md_accel_mps2: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let m = attitude.m();
    let omega = angular_rate_rps(attitude, &m, &site.earth_rate_enu_rps(), rates);
    (omega, axial_specific_force_mps2(&m, site.gravity_mps2, md_accel_mps2))
}

/// The winch's speed profile over one move: constant acceleration to the cruise speed,
/// cruise, constant braking as hard; triangular when the move is too short to reach the
/// speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TravelProfile {
    distance_m: f64,
    /// Peak speed reached, m/s.
    speed_mps: f64,
    accel_mps2: f64,
    ramp_s: f64,
    duration_s: f64,
}

impl TravelProfile {
    /// A move of `distance_m >= 0` metres at up to `speed_mps > 0` (m/s), accelerating and
    /// braking at `accel_mps2 > 0` (m/s^2).
    pub fn new(distance_m: f64, speed_mps: f64, accel_mps2: f64) -> Self {
        let full_ramp_s = speed_mps / accel_mps2;
        // Two full ramps cover v^2 / a.
        if distance_m <= speed_mps * full_ramp_s {
            let ramp_s = (distance_m / accel_mps2).sqrt();
            TravelProfile {
                distance_m,
                speed_mps: accel_mps2 * ramp_s,
                accel_mps2,
                ramp_s,
                duration_s: 2.0 * ramp_s,
            }
        } else {
            TravelProfile {
                distance_m,
                speed_mps,
                accel_mps2,
                ramp_s: full_ramp_s,
                duration_s: 2.0 * full_ramp_s + (distance_m - speed_mps * full_ramp_s) / speed_mps,
            }
        }
    }

    /// The move's length, m.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// The speed the move reaches, m/s (below the cruise speed asked for on a short move).
    pub fn peak_speed_mps(&self) -> f64 {
        self.speed_mps
    }

    /// How long the move takes, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Distance covered (m), speed (m/s) and acceleration (m/s^2) `tau_s` after the start,
    /// within the move: `tau_s` is clamped to `[0, duration]`, so the acceleration is the
    /// ramp's at both ends (the move starts speeding up at 0 and is braking at its end).
    pub fn at(&self, tau_s: f64) -> (f64, f64, f64) {
        let (v, a, r, total) = (self.speed_mps, self.accel_mps2, self.ramp_s, self.duration_s);
        let tau = tau_s.clamp(0.0, total);
        if tau < r {
            (0.5 * a * tau * tau, a * tau, a)
        } else if tau <= total - r {
            (0.5 * a * r * r + v * (tau - r), v, 0.0)
        } else {
            let q = total - tau;
            (self.distance_m - 0.5 * a * q * q, a * q, -a)
        }
    }

    /// As [`TravelProfile::at`] for a probe at rest outside the move: no speed and no
    /// acceleration at and before its start (0 m) and from its end on (the whole distance).
    pub fn at_or_rest(&self, tau_s: f64) -> (f64, f64, f64) {
        if tau_s <= 0.0 || self.distance_m <= 0.0 {
            (0.0, 0.0, 0.0)
        } else if tau_s >= self.duration_s {
            (self.distance_m, 0.0, 0.0)
        } else {
            self.at(tau_s)
        }
    }
}

/// A turn of the frame by `delta_rad` (rad, signed) over `duration_s` (s) with a
/// raised-cosine profile: zero rate at both ends, the angle `delta (1 - cos(pi u)) / 2` at
/// the fraction `u` in [0, 1] of the turn's time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RaisedCosineTurn {
    pub delta_rad: f64,
    pub duration_s: f64,
}

impl RaisedCosineTurn {
    /// The angle turned so far at the fraction `u` of the turn's time, rad.
    pub fn angle_rad(&self, u: f64) -> f64 {
        self.delta_rad * 0.5 * (1.0 - (PI * u).cos())
    }

    /// The turn's rate at the fraction `u` of its time, rad/s: `delta pi sin(pi u) /
    /// (2 duration)`; 0 for an instant turn.
    pub fn rate_rps(&self, u: f64) -> f64 {
        if self.duration_s > 0.0 {
            self.delta_rad * 0.5 * PI * (PI * u).sin() / self.duration_s
        } else {
            0.0
        }
    }
}

/// The time a turn of `angle_rad` (rad, either sign) takes when a quarter turn takes
/// `quarter_turn_s` (s): in proportion to the angle.
pub fn turn_duration_s(angle_rad: f64, quarter_turn_s: f64) -> f64 {
    quarter_turn_s * (angle_rad.abs() / FRAC_PI_2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn travel_profile_reaches_the_depth_within_the_limits() {
        for (d, v, a) in [(60.0, 1.0, 0.5), (0.3, 1.0, 0.5), (2.0, 1.0, 0.5), (500.0, 3.0, 0.2)] {
            let p = TravelProfile::new(d, v, a);
            assert!((p.at(p.duration_s).0 - d).abs() < 1e-9);
            assert_eq!(p.at(0.0), (0.0, 0.0, a));
            let mut last = 0.0;
            for i in 1..=1000 {
                let (s, speed, acc) = p.at(p.duration_s * i as f64 / 1000.0);
                assert!(s >= last - 1e-12 && speed <= v + 1e-12 && acc.abs() <= a);
                last = s;
            }
            let want = if d >= v * v / a {
                d / v + v / a
            } else {
                2.0 * (d / a).sqrt()
            };
            assert!((p.duration_s - want).abs() < 1e-9);
        }
    }

    #[test]
    fn travel_at_or_rest_is_continuous_and_rests_outside_the_move() {
        let (d, v, a) = (100.0, 1.0, 0.5);
        let p = TravelProfile::new(d, v, a);
        let mut last = 0.0;
        for i in 0..2400 {
            let (x, s, _) = p.at_or_rest(i as f64 * 0.05);
            assert!(x >= last - 1e-12 && s <= v + 1e-12);
            assert!(x - last <= v * 0.05 + 1e-9);
            last = x;
        }
        assert_eq!(p.at_or_rest(-1.0), (0.0, 0.0, 0.0));
        assert_eq!(p.at_or_rest(0.0), (0.0, 0.0, 0.0));
        assert_eq!(p.at_or_rest(1000.0), (d, 0.0, 0.0));
        assert_eq!(TravelProfile::new(0.0, v, a).at_or_rest(1.0), (0.0, 0.0, 0.0));
        // A short move never reaches full speed: 0.5 m at 0.5 m/s^2 peaks at 0.5 m/s.
        let short = TravelProfile::new(0.5, 1.0, 0.5);
        let peak = (0..400)
            .map(|i| short.at_or_rest(i as f64 * 0.01).1)
            .fold(0.0, f64::max);
        assert!((peak - 0.5).abs() < 0.01, "{peak}");
        assert!((short.peak_speed_mps() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn raised_cosine_turn_ends_where_asked_and_its_rate_is_the_derivative() {
        let turn = RaisedCosineTurn {
            delta_rad: -3.0 * FRAC_PI_2,
            duration_s: turn_duration_s(-3.0 * FRAC_PI_2, 5.0),
        };
        assert!((turn.duration_s - 15.0).abs() < 1e-12);
        assert_eq!(turn.angle_rad(0.0), 0.0);
        assert!((turn.angle_rad(1.0) - turn.delta_rad).abs() < 1e-15);
        assert!(turn.rate_rps(0.0) == 0.0 && turn.rate_rps(1.0).abs() < 1e-15);
        for u in [0.1, 0.5, 0.77] {
            let h = 1e-6;
            let by_difference = (turn.angle_rad(u + h) - turn.angle_rad(u - h)) / (2.0 * h * turn.duration_s);
            assert!((turn.rate_rps(u) - by_difference).abs() < 1e-8, "{u}");
        }
        let instant = RaisedCosineTurn {
            delta_rad: 1.0,
            duration_s: 0.0,
        };
        assert_eq!(instant.rate_rps(1.0), 0.0);
    }

    #[test]
    fn the_angular_rate_is_the_derivative_of_the_attitude() {
        // omega x = -dM/dt M^T (F relative to G, components in F), against eq. 16.
        let at = |t: f64| Attitude {
            azimuth_rad: 1.1 + 0.03 * t,
            inclination_rad: 0.6 - 0.02 * t,
            toolface_rad: 2.0 + 0.5 * t,
        };
        let rates = AttitudeRates {
            azimuth_rps: 0.03,
            inclination_rps: -0.02,
            toolface_rps: 0.5,
        };
        let site = Site::at_latitude(61f64.to_radians());
        for t in [0.0, 1.3, 4.0] {
            let h = 1e-4;
            let m = at(t).m();
            let omega = -(at(t + h).m() - at(t - h).m()) / (2.0 * h) * m.transpose();
            let kinematic = Vector3::new(omega[(2, 1)], omega[(0, 2)], omega[(1, 0)]);
            let (w, n) = axial_signals(&site, &at(t), &rates, 0.3);
            let earth = m * site.earth_rate_enu_rps();
            assert!((w - earth - kinematic).norm() < 1e-8, "{} vs {kinematic}", w - earth);
            assert!((n - m.column(2) * site.gravity_mps2 + Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-15);
        }
    }
}
