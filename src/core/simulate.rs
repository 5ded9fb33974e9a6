//! The point-mode probe simulator: a seeded, streaming source of raw samples with known
//! truth (METHOD.md sections 1-4). Pure: no I/O; the log writer and the command line sit
//! around it.
//!
//! # The survey timeline
//!
//! Per station k (stations visited in the plan's order):
//!
//! 1. **travel** from the previous station's depth (none before the first station: the
//!    log starts with the probe at rest there). The winch accelerates at
//!    [`TRAVEL_ACCEL_MPS2`] to `travel_speed_mps`, runs, and brakes as hard (a triangular
//!    profile for short moves). Inclination, azimuth, housing toolface and frame angle
//!    move linearly with depth (azimuth and toolface the short way round); the gyro sees
//!    the kinematic rate `theta' cos psi - A' sin theta sin psi` of METHOD.md eq. 16 and
//!    the accelerometers the axial acceleration. That is exact for this interpolated
//!    path; the real path between stations is not known, so travel samples are
//!    approximate by nature (a station finder excludes them anyway). The centripetal
//!    acceleration of the curved path (`v^2 * curvature`, about 1e-3 m/s^2 at 1 m/s and
//!    3 deg/30 m) is left out.
//! 2. **settle** for `settle_s` at rest, the frame at its position-1 angle.
//! 3. **five positions**: the frame rests at nominal 0, 90, 180, 270 deg, then goes back
//!    to 0 by turning -270 deg (the frame angle is continuous, never wrapped). Each rest
//!    lasts `tau_s + rest_margin_s`: the margin lets a station finder drop a short
//!    settling time after each stop and still average a full `tau_s`. Turns take
//!    `turn_time_s` per 90 deg with a raised-cosine profile (zero rate at both ends);
//!    samples are logged during turns too.
//!
//! Samples are at `t = i / sample_rate_hz`, i = 0, 1, ... up to the end of the last
//! station's fifth position.
//!
//! # The sensors
//!
//! Attitude `M = f_from_g(A, theta, psi)` with the frame toolface
//! `psi = housing_toolface + frame_angle` (a frame angle of +90 deg turns the old y axis
//! into the new x axis, `wx(psi + 90) = wy(psi)`).
//!
//! - Gyro on the frame's x axis: `w = (1 + s_g) a . (M Omega_enu + kinematic) + bias(t) +
//!   k . n + GM(t) + white`, `a` the sensitive axis: x tilted toward y and toward z by the
//!   residual misalignments `N(0, gyro_misalignment)` drawn once per survey (`a = x` without
//!   them), `s_g ~ N(0, gyro_scale)` the scale-factor error, drawn once per survey.
//!   The kinematic rate is METHOD.md eq. 16's (the rates of A, theta and the toolface psi);
//!   the frame's own rotation is about z and projects on x only through a tilt toward z. `bias(t) = dw0 + dw1 (t - t_mid1)` within a station
//!   (METHOD.md section 3), `t_mid1` the mid-time of position 1's rest. `dw0` is the
//!   survey-constant bias `spec.gyro_bias_rps` (its sign as given) plus a per-station
//!   turn-on variation of sigma `0.1 |gyro_bias|`; `dw1 ~ N(0, gyro_drift)` per station.
//!   During travel the bias moves linearly from the last station's end value to the next
//!   one's. `k = spec.gyro_g_sensitivity + residual`, the residual drawn once per survey
//!   from `N(0, gyro_g_sensitivity_residual)` per axis, `n` the true specific force. GM is
//!   a first-order Gauss-Markov process of steady-state sigma `gyro_bias_instability_rps`
//!   and correlation time [`BIAS_INSTABILITY_CORRELATION_S`] (a stand-in for flicker: it
//!   does not average down within a position). White noise has the per-sample sigma
//!   `arw * sqrt(fs)`, so an average over tau has sigma `arw / sqrt(tau)`.
//! - Accelerometers: `n = M (0, 0, g)` turned by the triad's residual misalignment `I + E`
//!   (each off-diagonal element of E `~ N(0, accel_misalignment)`), with per-axis scale
//!   `(1 + s_i)`, `s_i ~ N(0, accel_scale)`, bias `b_i ~ N(0, accel_bias)`, all constant over
//!   the survey, and white noise of per-sample sigma `accel_noise * sqrt(fs)`.
//! - Frame: each rest angle is nominal + `N(0, frame_position_error)`; the frame-angle
//!   sensor reads the actual angle plus its reading error `N(0, frame_angle_reading_error)`,
//!   drawn per stop (a turn, and the travel after a station, keep the error of the stop
//!   they leave).
//! - Temperature: `15 degC + 0.03 degC/m * depth`, informational; no sensor depends on it.
//!
//! # Randomness
//!
//! ChaCha8 streams from `seed`: stream 0 draws the survey and station parameters (so
//! the truth does not depend on the sample rate), stream 1 the per-sample noise, stream 3
//! the misalignments and then the gyro's scale-factor error, stream 4 the frame-angle
//! sensor's reading errors (stream 2 is the continuous simulator's cable twist). Every draw is
//! made whether or not its sigma is zero, so changing one error magnitude does not
//! reshuffle the others.

use crate::core::earth::Site;
use crate::core::frames::{f_from_g, heading_of};
use crate::core::sample::Sample;
use crate::core::sensor::{Acquisition, SensorSpec};
use crate::units::{wrap_2pi, wrap_pi};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Correlation time of the Gauss-Markov bias-instability process, s.
pub const BIAS_INSTABILITY_CORRELATION_S: f64 = 100.0;

/// Acceleration and braking of the winch between stations, m/s^2.
pub const TRAVEL_ACCEL_MPS2: f64 = 0.5;

/// Per-station turn-on variation of the gyro bias, as a fraction of `|gyro_bias|` (1 sigma).
pub const BIAS_STATION_VARIATION: f64 = 0.1;

/// Temperature model: surface value, degC, and gradient along measured depth, degC/m.
const SURFACE_TEMP_C: f64 = 15.0;
const TEMP_GRADIENT_C_PER_M: f64 = 0.03;

/// The nominal frame angles of the five positions, rad.
pub const NOMINAL_FRAME_RAD: [f64; 5] = [0.0, FRAC_PI_2, PI, 3.0 * FRAC_PI_2, 0.0];

/// One station to simulate.
///
/// # Units
/// `md_m` metres; `inclination_rad` in [0, pi]; `azimuth_rad` clockwise from north (any
/// finite value); `housing_toolface_rad` the housing's toolface (psi of the frame at
/// frame angle 0), None to draw it uniformly in [0, 2 pi) from the seed.
#[derive(Debug, Clone, PartialEq)]
pub struct StationPlan {
    pub md_m: f64,
    pub inclination_rad: f64,
    pub azimuth_rad: f64,
    pub housing_toolface_rad: Option<f64>,
}

/// A point survey to simulate: stations, site, sensor errors, timing, seed.
#[derive(Debug, Clone, PartialEq)]
pub struct PointSurveyPlan {
    pub stations: Vec<StationPlan>,
    pub site: Site,
    pub spec: SensorSpec,
    pub acquisition: Acquisition,
    /// Cable speed between stations, m/s (> 0).
    pub travel_speed_mps: f64,
    /// Rest at a station before position 1 starts, s.
    pub settle_s: f64,
    /// Extra rest at every position beyond `acquisition.tau_s`, s (see the module doc).
    pub rest_margin_s: f64,
    pub seed: u64,
}

impl PointSurveyPlan {
    /// A plan with the default sensor ([`SensorSpec::default`]), timing
    /// ([`Acquisition::default`]), 1 m/s travel, 10 s settle, 2 s rest margin and seed 0.
    pub fn new(stations: Vec<StationPlan>, site: Site) -> Self {
        PointSurveyPlan {
            stations,
            site,
            spec: SensorSpec::default(),
            acquisition: Acquisition::default(),
            travel_speed_mps: 1.0,
            settle_s: 10.0,
            rest_margin_s: 2.0,
            seed: 0,
        }
    }

    /// Checks that every number is one the simulator can work with (finite, in range).
    /// The message names the field in SI.
    pub fn validate(&self) -> Result<(), PlanError> {
        let bad = |what: &str, v: f64, want: &str| Err(PlanError(format!("{what} = {v}: {want}")));
        if self.stations.is_empty() {
            return Err(PlanError("no stations to simulate".into()));
        }
        for (i, s) in self.stations.iter().enumerate() {
            let n = i + 1;
            if !s.md_m.is_finite() {
                return bad(&format!("station {n} md_m"), s.md_m, "must be finite");
            }
            if !(0.0..=PI).contains(&s.inclination_rad) {
                return bad(
                    &format!("station {n} inclination_rad"),
                    s.inclination_rad,
                    "must be in [0, pi]",
                );
            }
            if !s.azimuth_rad.is_finite() {
                return bad(&format!("station {n} azimuth_rad"), s.azimuth_rad, "must be finite");
            }
            if let Some(t) = s.housing_toolface_rad.filter(|t| !t.is_finite()) {
                return bad(&format!("station {n} housing_toolface_rad"), t, "must be finite");
            }
        }
        let lat = self.site.latitude_rad;
        if !(-FRAC_PI_2..=FRAC_PI_2).contains(&lat) {
            return bad("latitude_rad", lat, "must be in [-pi/2, pi/2]");
        }
        let positive = [
            ("gravity_mps2", self.site.gravity_mps2),
            ("travel_speed_mps", self.travel_speed_mps),
            ("tau_s", self.acquisition.tau_s),
            ("sample_rate_hz", self.acquisition.sample_rate_hz),
        ];
        for (what, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(what, v, "must be a finite number > 0");
            }
        }
        let s = &self.spec;
        let non_negative = [
            ("settle_s", self.settle_s),
            ("rest_margin_s", self.rest_margin_s),
            ("turn_time_s", self.acquisition.turn_time_s),
            ("gyro_drift_rps_per_s", s.gyro_drift_rps_per_s),
            ("gyro_arw_rprs", s.gyro_arw_rprs),
            ("gyro_bias_instability_rps", s.gyro_bias_instability_rps),
            (
                "gyro_g_sensitivity_residual_rps_per_mps2",
                s.gyro_g_sensitivity_residual_rps_per_mps2,
            ),
            ("accel_bias_mps2", s.accel_bias_mps2),
            ("accel_scale", s.accel_scale),
            ("accel_noise_mps2_rhz", s.accel_noise_mps2_rhz),
            ("frame_position_error_rad", s.frame_position_error_rad),
            ("gyro_misalignment_rad", s.gyro_misalignment_rad),
            ("accel_misalignment_rad", s.accel_misalignment_rad),
            ("gyro_scale", s.gyro_scale),
            ("frame_angle_reading_error_rad", s.frame_angle_reading_error_rad),
        ];
        for (what, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return bad(what, v, "must be a finite number >= 0");
            }
        }
        if !s.gyro_bias_rps.is_finite() {
            return bad("gyro_bias_rps", s.gyro_bias_rps, "must be finite");
        }
        if let Some(k) = s.gyro_g_sensitivity_rps_per_mps2.iter().find(|k| !k.is_finite()) {
            return bad("gyro_g_sensitivity_rps_per_mps2", *k, "must be finite");
        }
        Ok(())
    }
}

/// A plan the simulator cannot run (see [`PointSurveyPlan::validate`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("simulation plan: {0}")]
pub struct PlanError(pub String);

/// A sensor without any error: for tests that need the exact signals.
pub fn perfect_sensor() -> SensorSpec {
    SensorSpec {
        gyro_bias_rps: 0.0,
        gyro_drift_rps_per_s: 0.0,
        gyro_arw_rprs: 0.0,
        gyro_bias_instability_rps: 0.0,
        gyro_g_sensitivity_rps_per_mps2: Vector3::zeros(),
        gyro_g_sensitivity_residual_rps_per_mps2: 0.0,
        accel_bias_mps2: 0.0,
        accel_scale: 0.0,
        accel_noise_mps2_rhz: 0.0,
        frame_position_error_rad: 0.0,
        gyro_misalignment_rad: 0.0,
        accel_misalignment_rad: 0.0,
        gyro_scale: 0.0,
        frame_angle_reading_error_rad: 0.0,
    }
}

/// What the simulator did at one station: the answers a processor should find.
///
/// # Units
/// Angles in radians: `inclination_rad` [0, pi], `azimuth_rad` [0, 2 pi) as planned;
/// `housing_toolface_rad`, `toolface_rad` (the frame toolface psi01 at position 1) and
/// `heading_rad` (the frame heading Phi0 at position 1, [`heading_of`] of `M^T`) in
/// [0, 2 pi); `frame_angles_rad` the actual frame angles of positions 1..5 relative to the
/// housing, not wrapped (about 0, pi/2, pi, 3 pi/2, 0). Rates in rad/s, drift in rad/s
/// per s, times in s from the log's start.
#[derive(Debug, Clone, PartialEq)]
pub struct StationTruth {
    /// 1-based station number.
    pub station: usize,
    pub md_m: f64,
    pub inclination_rad: f64,
    pub azimuth_rad: f64,
    pub housing_toolface_rad: f64,
    pub toolface_rad: f64,
    pub heading_rad: f64,
    /// dw0: the deterministic bias at position 1's mid-time (without the Gauss-Markov
    /// term, the g-sensitive term and noise).
    pub gyro_bias_rps: f64,
    /// dw1: the bias drift within the station.
    pub gyro_drift_rps_per_s: f64,
    pub frame_angles_rad: [f64; 5],
    /// Arrival at the station (start of the settle).
    pub t_start_s: f64,
    /// End of position 5's rest.
    pub t_end_s: f64,
    /// Each position's rest window `(start, end)`, s (the settle is not included).
    pub position_windows_s: [(f64, f64); 5],
}

impl StationTruth {
    /// Mid-time of position `k` (0-based) rest window, s.
    pub fn position_mid_s(&self, k: usize) -> f64 {
        let (a, b) = self.position_windows_s[k.min(4)];
        0.5 * (a + b)
    }
}

/// The survey-constant errors the simulator drew, in SI (for tests and error budgets).
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyErrors {
    /// The g-sensitivity the gyro actually has: the spec's systematic part plus the
    /// drawn residual, rad/s per (m/s^2).
    pub gyro_g_sensitivity_rps_per_mps2: Vector3<f64>,
    /// Accelerometer bias per axis, m/s^2.
    pub accel_bias_mps2: Vector3<f64>,
    /// Accelerometer scale-factor error per axis (the reading is `(1 + s) n`).
    pub accel_scale: Vector3<f64>,
    /// Tilt of the gyro's sensitive axis from x toward y and toward z, rad.
    pub gyro_misalignment_rad: (f64, f64),
    /// The accelerometer triad's misalignment `I + E`: the reading is `(1 + s) (I + E) n + b`.
    pub accel_misalignment: Matrix3<f64>,
    /// The gyro's scale-factor error: it reads `(1 + s)` times the rate about its axis.
    pub gyro_scale: f64,
}

/// A probe pose along the timeline. Angles in rad (see [`StationTruth`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pose {
    md_m: f64,
    inclination_rad: f64,
    azimuth_rad: f64,
    housing_toolface_rad: f64,
    frame_rad: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Motion {
    Rest,
    /// Every coordinate moves by `delta` in proportion to the distance covered.
    Travel {
        delta: Pose,
        profile: TravelProfile,
    },
    /// The frame turns by `delta_rad` with a raised-cosine profile.
    Turn {
        delta_rad: f64,
    },
}

/// The winch's speed profile over one move: constant acceleration to the cruise speed,
/// cruise, constant braking; triangular when the move is too short to reach the speed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TravelProfile {
    distance_m: f64,
    /// Peak speed reached, m/s.
    speed_mps: f64,
    accel_mps2: f64,
    ramp_s: f64,
    duration_s: f64,
}

impl TravelProfile {
    /// `distance_m >= 0`, `speed_mps > 0`, `accel_mps2 > 0`.
    fn new(distance_m: f64, speed_mps: f64, accel_mps2: f64) -> Self {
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

    /// Distance covered (m), speed (m/s) and acceleration (m/s^2) `tau_s` after the start.
    fn at(&self, tau_s: f64) -> (f64, f64, f64) {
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
}

/// Where the probe is and how it moves at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Kinematics {
    pose: Pose,
    /// A', theta' and psi' (housing plus frame), rad/s: the kinematic rates of eq. 16.
    azimuth_rate_rps: f64,
    inclination_rate_rps: f64,
    toolface_rate_rps: f64,
    /// d^2(md)/dt^2, m/s^2 (positive: speeding up down-hole).
    md_accel_mps2: f64,
}

/// One piece of the timeline, `[t0_s, t1_s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    t0_s: f64,
    t1_s: f64,
    from: Pose,
    motion: Motion,
    /// The deterministic gyro bias is linear within a segment: value at t0 and slope.
    bias_t0_rps: f64,
    bias_slope_rps_per_s: f64,
    /// What the frame-angle sensor adds to the true frame angle in this segment, rad.
    frame_reading_error_rad: f64,
}

impl Segment {
    fn fraction(&self, t_s: f64) -> f64 {
        let d = self.t1_s - self.t0_s;
        if d > 0.0 {
            ((t_s - self.t0_s) / d).clamp(0.0, 1.0)
        } else {
            1.0
        }
    }

    /// The pose and its rates at `t_s`.
    fn at(&self, t_s: f64) -> Kinematics {
        let u = self.fraction(t_s);
        let p = self.from;
        let still = |pose| Kinematics {
            pose,
            azimuth_rate_rps: 0.0,
            inclination_rate_rps: 0.0,
            toolface_rate_rps: 0.0,
            md_accel_mps2: 0.0,
        };
        match self.motion {
            Motion::Rest => still(p),
            Motion::Travel { delta: d, profile } => {
                // A segment exists only for a move of nonzero length (`push`).
                let (s, v, a) = profile.at(t_s - self.t0_s);
                let u = s / profile.distance_m;
                let du = v / profile.distance_m;
                let pose = Pose {
                    md_m: p.md_m + u * d.md_m,
                    inclination_rad: p.inclination_rad + u * d.inclination_rad,
                    azimuth_rad: p.azimuth_rad + u * d.azimuth_rad,
                    housing_toolface_rad: p.housing_toolface_rad + u * d.housing_toolface_rad,
                    frame_rad: p.frame_rad + u * d.frame_rad,
                };
                Kinematics {
                    pose,
                    azimuth_rate_rps: d.azimuth_rad * du,
                    inclination_rate_rps: d.inclination_rad * du,
                    toolface_rate_rps: (d.housing_toolface_rad + d.frame_rad) * du,
                    md_accel_mps2: a * d.md_m.signum(),
                }
            }
            Motion::Turn { delta_rad } => {
                let d = self.t1_s - self.t0_s;
                Kinematics {
                    // The raised cosine's rate; `fraction` is 1 for an instant turn.
                    toolface_rate_rps: if d > 0.0 {
                        delta_rad * 0.5 * PI * (PI * u).sin() / d
                    } else {
                        0.0
                    },
                    ..still(Pose {
                        frame_rad: p.frame_rad + delta_rad * 0.5 * (1.0 - (PI * u).cos()),
                        ..p
                    })
                }
            }
        }
    }
}

/// The streaming point-mode simulator: an iterator of [`Sample`]s (SI) in time order.
/// Memory is proportional to the number of stations, not samples; the same plan gives
/// the same samples bit for bit.
#[derive(Debug, Clone)]
pub struct PointSimulator {
    truth: Vec<StationTruth>,
    sensors: Sensors,
    segments: Vec<Segment>,
    segment: usize,
    site: Site,
    sample_rate_hz: f64,
    next_index: u64,
    sample_count: u64,
    /// The frame-angle sensor's reading error of the segments being laid out, rad.
    frame_reading_error_rad: f64,
}

/// A standard normal draw.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample(StandardNormal)
}

/// The angular rate of the frame in F, rad/s: the earth rate `M Omega_enu` plus the
/// kinematic rates of METHOD.md eq. 16 (`theta' cpsi - A' stheta spsi`,
/// `-theta' spsi - A' stheta cpsi`, `-A' ctheta + psi'`).
fn kinematic_rate(
    m: &Matrix3<f64>,
    earth_enu_rps: &Vector3<f64>,
    inclination_rad: f64,
    psi_rad: f64,
    azimuth_rate_rps: f64,
    inclination_rate_rps: f64,
    toolface_rate_rps: f64,
) -> Vector3<f64> {
    let (st, ct) = inclination_rad.sin_cos();
    let (sp, cp) = psi_rad.sin_cos();
    let earth = |row: usize| m.row(row).transpose().dot(earth_enu_rps);
    Vector3::new(
        earth(0) + (inclination_rate_rps * cp - azimuth_rate_rps * st * sp),
        earth(1) - inclination_rate_rps * sp - azimuth_rate_rps * st * cp,
        earth(2) - azimuth_rate_rps * ct + toolface_rate_rps,
    )
}

/// The survey's sensor errors and the per-sample noise state, shared by both simulators:
/// the gyro reads `(1 + s_g) a . omega + bias(t) + k . n + GM(t) + white`, the accelerometers
/// `(1 + s) (I + E) n + b + white` (module doc).
#[derive(Debug, Clone)]
struct Sensors {
    errors: SurveyErrors,
    /// The gyro's sensitive axis in F (x exactly when there is no misalignment).
    gyro_axis: Vector3<f64>,
    spec: SensorSpec,
    sample_rate_hz: f64,
    noise: ChaCha8Rng,
    /// Gauss-Markov state, rad/s, and its per-sample coefficients.
    gm_rps: f64,
    gm_phi: f64,
    gm_step_sigma_rps: f64,
}

impl Sensors {
    /// Draws the survey-constant errors from `params` and starts the noise stream 1 of `seed`.
    fn new(spec: &SensorSpec, sample_rate_hz: f64, seed: u64, params: &mut ChaCha8Rng) -> Self {
        let mut noise = ChaCha8Rng::seed_from_u64(seed);
        noise.set_stream(1);
        let mut draw3 = |sigma: f64| Vector3::from_fn(|_, _| sigma * normal(params));
        let accel_bias_mps2 = draw3(spec.accel_bias_mps2);
        let accel_scale = draw3(spec.accel_scale);
        let k_residual = draw3(spec.gyro_g_sensitivity_residual_rps_per_mps2);
        // The misalignments come from a stream of their own, so that a specification
        // without them draws everything else exactly as before they existed.
        let mut mis = ChaCha8Rng::seed_from_u64(seed);
        mis.set_stream(3);
        let toward_y = spec.gyro_misalignment_rad * normal(&mut mis);
        let toward_z = spec.gyro_misalignment_rad * normal(&mut mis);
        let accel_misalignment = Matrix3::from_fn(|i, j| {
            let e = spec.accel_misalignment_rad * normal(&mut mis);
            if i == j {
                1.0
            } else {
                e
            }
        });
        // Drawn after the misalignments on their stream, so that those stay as they were.
        let gyro_scale = spec.gyro_scale * normal(&mut mis);
        let errors = SurveyErrors {
            gyro_g_sensitivity_rps_per_mps2: spec.gyro_g_sensitivity_rps_per_mps2 + k_residual,
            accel_bias_mps2,
            accel_scale,
            gyro_misalignment_rad: (toward_y, toward_z),
            accel_misalignment,
            gyro_scale,
        };
        // As `Calibration::gyro_axis`: x tilted toward y and toward z.
        let gyro_axis = Vector3::new(1.0, toward_y.tan(), toward_z.tan()).normalize();
        let fs = sample_rate_hz;
        let gm_phi = if fs > 0.0 {
            (-1.0 / (fs * BIAS_INSTABILITY_CORRELATION_S)).exp()
        } else {
            0.0
        };
        let b = spec.gyro_bias_instability_rps;
        let gm_rps = b * normal(&mut noise);
        Sensors {
            errors,
            gyro_axis,
            spec: spec.clone(),
            sample_rate_hz,
            noise,
            gm_rps,
            gm_phi,
            gm_step_sigma_rps: b * (1.0 - gm_phi * gm_phi).max(0.0).sqrt(),
        }
    }

    /// The gyro (rad/s) and accelerometer (m/s^2) readings of one sample from the true
    /// angular rate in F, the true specific force in F and the deterministic bias.
    fn read(&mut self, omega_f_rps: Vector3<f64>, n_true: Vector3<f64>, bias_rps: f64) -> (f64, Vector3<f64>) {
        let fs = self.sample_rate_hz;
        let g_sensitive = self.errors.gyro_g_sensitivity_rps_per_mps2.dot(&n_true);
        let white = self.spec.gyro_arw_rprs * fs.sqrt() * normal(&mut self.noise);
        let gyro_rps = (1.0 + self.errors.gyro_scale) * self.gyro_axis.dot(&omega_f_rps)
            + bias_rps
            + g_sensitive
            + self.gm_rps
            + white;
        self.gm_rps = self.gm_phi * self.gm_rps + self.gm_step_sigma_rps * normal(&mut self.noise);
        let accel_sigma = self.spec.accel_noise_mps2_rhz * fs.sqrt();
        let accel_noise = Vector3::from_fn(|_, _| accel_sigma * normal(&mut self.noise));
        let accel_mps2 = (self.errors.accel_misalignment * n_true)
            .component_mul(&self.errors.accel_scale.add_scalar(1.0))
            + self.errors.accel_bias_mps2
            + accel_noise;
        (gyro_rps, accel_mps2)
    }
}

impl PointSimulator {
    /// Lays out the timeline and draws the survey's and stations' errors.
    ///
    /// The plan should pass [`PointSurveyPlan::validate`]; an invalid plan gives an empty
    /// stream and no truth (never a panic or an endless stream).
    pub fn new(plan: &PointSurveyPlan) -> Self {
        let mut params = ChaCha8Rng::seed_from_u64(plan.seed);
        let fs = plan.acquisition.sample_rate_hz;
        let sensors = Sensors::new(&plan.spec, fs, plan.seed, &mut params);
        let mut sim = PointSimulator {
            truth: Vec::new(),
            sensors,
            segments: Vec::new(),
            segment: 0,
            site: plan.site,
            sample_rate_hz: fs,
            next_index: 0,
            sample_count: 0,
            frame_reading_error_rad: 0.0,
        };
        if plan.validate().is_err() {
            return sim;
        }
        sim.lay_out(plan, &mut params);
        let t_end = sim.segments.last().map_or(0.0, |s| s.t1_s);
        sim.sample_count = (t_end * fs).floor() as u64 + 1;
        sim
    }

    /// Builds the segments and the truth of every station.
    fn lay_out(&mut self, plan: &PointSurveyPlan, params: &mut ChaCha8Rng) {
        let spec = &plan.spec;
        let acq = &plan.acquisition;
        let hold_s = acq.tau_s + plan.rest_margin_s;
        let mut t = 0.0;
        // Where the probe is and what its bias is at the end of the previous station.
        let mut last: Option<(Pose, f64)> = None;
        // The frame-angle sensor's reading errors come from a stream of their own (as the
        // misalignments do), so that everything else is drawn as before they existed.
        let mut readings = ChaCha8Rng::seed_from_u64(plan.seed);
        readings.set_stream(4);
        for (i, st) in plan.stations.iter().enumerate() {
            let reading_err: [f64; 5] =
                std::array::from_fn(|_| spec.frame_angle_reading_error_rad * normal(&mut readings));
            // Draw everything, used or not, so the streams stay aligned (module doc).
            let toolface_draw = params.gen_range(0.0..TAU);
            let frame_err: [f64; 5] = std::array::from_fn(|_| spec.frame_position_error_rad * normal(params));
            let dw0 = spec.gyro_bias_rps + BIAS_STATION_VARIATION * spec.gyro_bias_rps.abs() * normal(params);
            let dw1 = spec.gyro_drift_rps_per_s * normal(params);

            let housing = wrap_2pi(st.housing_toolface_rad.unwrap_or(toolface_draw));
            let frames: [f64; 5] = std::array::from_fn(|k| NOMINAL_FRAME_RAD[k] + frame_err[k]);
            let at_station = Pose {
                md_m: st.md_m,
                inclination_rad: st.inclination_rad,
                azimuth_rad: wrap_2pi(st.azimuth_rad),
                housing_toolface_rad: housing,
                frame_rad: frames[0],
            };
            // The timeline of the station, then its bias model dw0 + dw1 (t - t_mid1).
            let profile = last.map(|(from, _)| {
                TravelProfile::new((st.md_m - from.md_m).abs(), plan.travel_speed_mps, TRAVEL_ACCEL_MPS2)
            });
            let t_arrive = t + profile.map_or(0.0, |p| p.duration_s);
            let mut windows = [(0.0, 0.0); 5];
            let mut turns = [(0.0, 0.0); 4];
            let mut tw = t_arrive + plan.settle_s;
            for k in 0..5 {
                windows[k] = (tw, tw + hold_s);
                tw += hold_s;
                if k < 4 {
                    let turn_s =
                        acq.turn_time_s * ((NOMINAL_FRAME_RAD[k + 1] - NOMINAL_FRAME_RAD[k]).abs() / FRAC_PI_2);
                    turns[k] = (tw, tw + turn_s);
                    tw += turn_s;
                }
            }
            let t_mid1 = 0.5 * (windows[0].0 + windows[0].1);
            let bias_at = |time: f64| dw0 + dw1 * (time - t_mid1);

            if let (Some((from, bias_from)), Some(profile)) = (last, profile) {
                let delta = Pose {
                    md_m: at_station.md_m - from.md_m,
                    inclination_rad: at_station.inclination_rad - from.inclination_rad,
                    azimuth_rad: wrap_pi(at_station.azimuth_rad - from.azimuth_rad),
                    housing_toolface_rad: wrap_pi(at_station.housing_toolface_rad - from.housing_toolface_rad),
                    frame_rad: at_station.frame_rad - from.frame_rad,
                };
                let dt = t_arrive - t;
                let slope = if dt > 0.0 {
                    (bias_at(t_arrive) - bias_from) / dt
                } else {
                    0.0
                };
                self.push(t, t_arrive, from, Motion::Travel { delta, profile }, bias_from, slope);
            }
            let rest = |sim: &mut Self, t0: f64, t1: f64, frame_rad: f64| {
                let pose = Pose {
                    frame_rad,
                    ..at_station
                };
                sim.push(t0, t1, pose, Motion::Rest, bias_at(t0), dw1);
            };
            self.frame_reading_error_rad = reading_err[0];
            rest(self, t_arrive, windows[0].0, frames[0]);
            for k in 0..5 {
                // Each stop is read with its own error; a turn keeps the error of its start.
                self.frame_reading_error_rad = reading_err[k];
                rest(self, windows[k].0, windows[k].1, frames[k]);
                if k < 4 {
                    let (t0, t1) = turns[k];
                    let pose = Pose {
                        frame_rad: frames[k],
                        ..at_station
                    };
                    let turn = Motion::Turn {
                        delta_rad: frames[k + 1] - frames[k],
                    };
                    self.push(t0, t1, pose, turn, bias_at(t0), dw1);
                }
            }
            t = windows[4].1;

            let psi01 = housing + frames[0];
            let m = f_from_g(at_station.azimuth_rad, st.inclination_rad, psi01);
            self.truth.push(StationTruth {
                station: i + 1,
                md_m: st.md_m,
                inclination_rad: st.inclination_rad,
                azimuth_rad: at_station.azimuth_rad,
                housing_toolface_rad: housing,
                toolface_rad: wrap_2pi(psi01),
                heading_rad: heading_of(&m.transpose()),
                gyro_bias_rps: dw0,
                gyro_drift_rps_per_s: dw1,
                frame_angles_rad: frames,
                t_start_s: t_arrive,
                t_end_s: t,
                position_windows_s: windows,
            });
            last = Some((
                Pose {
                    frame_rad: frames[4],
                    ..at_station
                },
                bias_at(t),
            ));
        }
    }

    fn push(&mut self, t0_s: f64, t1_s: f64, from: Pose, motion: Motion, bias_t0_rps: f64, slope: f64) {
        // Empty pieces (zero travel, zero settle, instant turns) carry no samples.
        if t1_s > t0_s {
            self.segments.push(Segment {
                t0_s,
                t1_s,
                from,
                motion,
                bias_t0_rps,
                bias_slope_rps_per_s: slope,
                frame_reading_error_rad: self.frame_reading_error_rad,
            });
        }
    }

    /// The truth of every station, in plan order.
    pub fn truth(&self) -> &[StationTruth] {
        &self.truth
    }

    /// The survey-constant errors drawn from the seed.
    pub fn errors(&self) -> &SurveyErrors {
        &self.sensors.errors
    }

    /// Total number of samples the stream yields.
    pub fn sample_count(&self) -> u64 {
        self.sample_count
    }

    /// Time of the last sample's segment end, s (the log's span).
    pub fn duration_s(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.t1_s)
    }

    /// The error-free signals at `t_s` in segment `seg`: the true angular rate in F (earth
    /// rate and kinematic rate, rad/s), true specific force in F (m/s^2), and the pose.
    fn signals(&self, seg: &Segment, t_s: f64) -> (Vector3<f64>, Vector3<f64>, Pose) {
        let k = seg.at(t_s);
        let pose = k.pose;
        let psi = pose.housing_toolface_rad + pose.frame_rad;
        let m = f_from_g(pose.azimuth_rad, pose.inclination_rad, psi);
        let omega = kinematic_rate(
            &m,
            &self.site.earth_rate_enu_rps(),
            pose.inclination_rad,
            psi,
            k.azimuth_rate_rps,
            k.inclination_rate_rps,
            k.toolface_rate_rps,
        );
        // Specific force: gravity's reaction plus the probe's acceleration along the hole;
        // down-hole is -z in F.
        let mut n = m.column(2) * self.site.gravity_mps2;
        n.z -= k.md_accel_mps2;
        (omega, n, pose)
    }
}

impl Iterator for PointSimulator {
    type Item = Sample;

    fn next(&mut self) -> Option<Sample> {
        if self.next_index >= self.sample_count {
            return None;
        }
        let t_s = self.next_index as f64 / self.sample_rate_hz;
        self.next_index += 1;
        while self.segment + 1 < self.segments.len() && t_s >= self.segments[self.segment].t1_s {
            self.segment += 1;
        }
        let seg = *self.segments.get(self.segment)?;
        let (w_true, n_true, pose) = self.signals(&seg, t_s);
        let bias = seg.bias_t0_rps + seg.bias_slope_rps_per_s * (t_s - seg.t0_s);
        let (gyro_rps, accel_mps2) = self.sensors.read(w_true, n_true, bias);
        Some(Sample {
            t_s,
            depth_m: Some(pose.md_m),
            frame_rad: Some(pose.frame_rad + seg.frame_reading_error_rad),
            gyro_rps,
            accel_mps2,
            temp_c: Some(SURFACE_TEMP_C + TEMP_GRADIENT_C_PER_M * pose.md_m),
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = usize::try_from(self.sample_count - self.next_index).unwrap_or(usize::MAX);
        (left, Some(left))
    }
}

impl ExactSizeIterator for PointSimulator {}

// ---------------------------------------------------------------------------------------
// Continuous mode (issue #3, METHOD.md section 5)
// ---------------------------------------------------------------------------------------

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

/// A continuous survey to simulate (issue #3): a point station at the start, a run along
/// the profile at a steady speed with the housing twisting and the frame motor holding the
/// gyro axis in the apsidal plane, and optionally a point station at the end.
///
/// # Timeline
/// Start station at the run's first depth (settle, five positions as in point mode, the
/// housing at rest); then the frame motor takes over, the winch waits `lead_s` and runs to
/// the other end of the profile (accelerating at [`TRAVEL_ACCEL_MPS2`], cruising at
/// `speed_mps`); then, with `end_station`, a five-position station relative to the frame
/// angle the probe arrived with, else `lead_s` more at rest with the frame still held.
/// With `mid_stations_m`, the run stops at each of those depths (in the run's order): the
/// winch brakes to rest, a five-position station exactly like the start station follows
/// (same settle and timing, frame angles relative to the frame angle it arrived with),
/// then the frame motor takes over again, the winch waits `lead_s` and runs on.
///
/// # Housing and frame
/// While the probe moves, the housing turns about its axis at
/// `(twist_rate + r(t)) |v| / speed`, `r` a Gauss-Markov rate of sigma `twist_noise_rps`
/// and correlation time `twist_correlation_s` (cable twist: whole turns over a run). The
/// frame motor reads the toolface from the (simulated, erroneous) accelerometers of the
/// previous sample and turns the frame at `gain * wrap(psi_hold - psi_measured)`, limited
/// to `motor_max_rps`, so the holding error is the housing rate over the gain plus the
/// accelerometers' toolface error. The gyro axis x is in the apsidal plane at
/// `psi_hold = 90 deg` (sin psi = 1).
///
/// # Gyro drift
/// `dw(t) = dw0 + dw1 (t - t_mid1) + shift` with dw0, dw1 drawn as in point mode and `shift`
/// (from the run's start on) drawn once from `N(0, run_bias_shift_rps)`: the part of the
/// drift that the start station cannot see (the paper's "constant drift" of the run).
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousPlan {
    pub profile: WellProfile,
    pub site: Site,
    pub spec: SensorSpec,
    pub acquisition: Acquisition,
    /// Running speed, m/s (> 0).
    pub speed_mps: f64,
    /// True: run into the hole (md increasing); false: out of it.
    pub into_hole: bool,
    pub settle_s: f64,
    pub rest_margin_s: f64,
    /// Time between the start station's end and the winch starting, s (the frame slews to
    /// its holding angle meanwhile).
    pub lead_s: f64,
    pub end_station: bool,
    /// Depths of point stations in the middle of the run, m (strictly inside the profile's
    /// range, distinct; any order).
    pub mid_stations_m: Vec<f64>,
    /// Housing toolface at the start, rad; None: drawn uniformly from the seed.
    pub housing_toolface_rad: Option<f64>,
    pub twist_rate_rps: f64,
    pub twist_noise_rps: f64,
    pub twist_correlation_s: f64,
    /// Frame control law: proportional gain, 1/s, and the motor's rate limit, rad/s.
    pub frame_gain_per_s: f64,
    pub motor_max_rps: f64,
    /// 1-sigma bias shift of the run (see the type doc), rad/s.
    pub run_bias_shift_rps: f64,
    pub seed: u64,
}

/// The toolface at which the gyro axis x lies in the apsidal plane on the high side, rad.
pub const PSI_HOLD_RAD: f64 = FRAC_PI_2;

impl ContinuousPlan {
    /// A plan at 1 m/s into the hole with the default sensor, a 100 Hz sample rate, one
    /// housing turn per 100 m (plus 1 deg/s of random rate), a frame gain of 5/s and a
    /// 60 deg/s motor, no run bias shift, no end station.
    pub fn new(profile: WellProfile, site: Site) -> Self {
        ContinuousPlan {
            profile,
            site,
            spec: SensorSpec::default(),
            acquisition: Acquisition::default(),
            speed_mps: 1.0,
            into_hole: true,
            settle_s: 10.0,
            rest_margin_s: 2.0,
            lead_s: 5.0,
            end_station: false,
            mid_stations_m: Vec::new(),
            housing_toolface_rad: None,
            twist_rate_rps: 3.6f64.to_radians(),
            twist_noise_rps: 1f64.to_radians(),
            twist_correlation_s: 30.0,
            frame_gain_per_s: 5.0,
            motor_max_rps: 60f64.to_radians(),
            run_bias_shift_rps: 0.0,
            seed: 0,
        }
    }

    /// Checks the numbers the point-mode checks cover plus the continuous ones.
    pub fn validate(&self) -> Result<(), PlanError> {
        let (a, b) = self.profile.md_range_m();
        let station = |md_m: f64| StationPlan {
            md_m,
            inclination_rad: self.profile.at(md_m).inclination_rad,
            azimuth_rad: 0.0,
            housing_toolface_rad: self.housing_toolface_rad,
        };
        let point = PointSurveyPlan {
            stations: vec![station(a), station(b)],
            site: self.site,
            spec: self.spec.clone(),
            acquisition: self.acquisition.clone(),
            travel_speed_mps: self.speed_mps,
            settle_s: self.settle_s,
            rest_margin_s: self.rest_margin_s,
            seed: self.seed,
        };
        point.validate()?;
        for (what, v) in [
            ("lead_s", self.lead_s),
            ("twist_noise_rps", self.twist_noise_rps),
            ("run_bias_shift_rps", self.run_bias_shift_rps),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PlanError(format!("{what} = {v}: must be a finite number >= 0")));
            }
        }
        for (what, v) in [
            ("twist_correlation_s", self.twist_correlation_s),
            ("frame_gain_per_s", self.frame_gain_per_s),
            ("motor_max_rps", self.motor_max_rps),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PlanError(format!("{what} = {v}: must be a finite number > 0")));
            }
        }
        for (i, &md) in self.mid_stations_m.iter().enumerate() {
            let dup = self.mid_stations_m[..i].iter().any(|&o| (o - md).abs() < 1e-6);
            if !(md.is_finite() && md > a && md < b) || dup {
                return Err(PlanError(format!(
                    "mid-run station {} at md {md} m: must be a distinct depth strictly between {a} and {b} m",
                    i + 1
                )));
            }
        }
        if !self.twist_rate_rps.is_finite() {
            return Err(PlanError(format!(
                "twist_rate_rps = {}: must be finite",
                self.twist_rate_rps
            )));
        }
        Ok(())
    }
}

/// What the continuous simulator did: the answers a processor should find.
///
/// # Units
/// SI; times from the log's start. The hole's truth at any depth is `profile.at(md)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousTruth {
    pub start_station: StationTruth,
    pub end_station: Option<StationTruth>,
    /// The mid-run stations in the run's order (numbered from 2; the end station, if any,
    /// comes after them). Frame angles, housing toolface, toolface and heading are final once
    /// the stream has reached each station.
    pub mid_stations: Vec<StationTruth>,
    /// The winch starts (first leg) and stops (last leg), s.
    pub t_run_start_s: f64,
    pub t_run_end_s: f64,
    pub md_start_m: f64,
    pub md_end_m: f64,
    /// The drawn bias shift of the run, rad/s.
    pub run_bias_shift_rps: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// A point station: frame angles relative to `frame_ref_rad`, timeline of `truth`.
    Station(Which),
    /// Frame under the motor's control; the winch moves on its legs.
    Run,
}

/// Which point station of a continuous run.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Which {
    Start,
    Mid(usize),
    End,
}

/// One move of the winch between two stops: it starts at `t0_s` from `md_from_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Leg {
    t0_s: f64,
    md_from_m: f64,
    md_to_m: f64,
    travel: TravelProfile,
}

/// The streaming continuous-mode simulator: an iterator of [`Sample`]s (SI), constant memory.
#[derive(Debug, Clone)]
pub struct ContinuousSimulator {
    plan: ContinuousPlan,
    truth: ContinuousTruth,
    sensors: Sensors,
    legs: Vec<Leg>,
    /// dw0 and dw1 of the survey (one bias model, point-mode draws), rad/s and rad/s^2.
    dw0_rps: f64,
    dw1_rps_per_s: f64,
    next_index: u64,
    sample_count: u64,
    twist: ChaCha8Rng,
    twist_rps: f64,
    twist_phi: f64,
    housing_rad: f64,
    frame_rad: f64,
    /// The toolface the motor's controller measured at the previous sample, rad.
    psi_measured_rad: f64,
    /// The end station's frame angles are fixed (relative to the arrival's frame angle).
    end_frozen: bool,
    /// The toolface of the previous sample, rad (for the toolface rate).
    psi_prev_rad: Option<f64>,
    /// The same for each mid-run station.
    mid_frozen: Vec<bool>,
}

impl ContinuousSimulator {
    /// Lays out the timeline and draws the errors. An invalid plan (see
    /// [`ContinuousPlan::validate`]) gives an empty stream.
    pub fn new(plan: &ContinuousPlan) -> Self {
        let mut params = ChaCha8Rng::seed_from_u64(plan.seed);
        let mut twist = ChaCha8Rng::seed_from_u64(plan.seed);
        twist.set_stream(2);
        let spec = &plan.spec;
        let fs = plan.acquisition.sample_rate_hz;
        let sensors = Sensors::new(spec, fs, plan.seed, &mut params);
        let toolface_draw = params.gen_range(0.0..TAU);
        let frame_err: [[f64; 5]; 2] =
            std::array::from_fn(|_| std::array::from_fn(|_| spec.frame_position_error_rad * normal(&mut params)));
        let dw0 = spec.gyro_bias_rps + BIAS_STATION_VARIATION * spec.gyro_bias_rps.abs() * normal(&mut params);
        let dw1 = spec.gyro_drift_rps_per_s * normal(&mut params);
        let shift = plan.run_bias_shift_rps * normal(&mut params);
        // Drawn after everything else, so a plan without mid-run stations keeps its draws.
        let mid_err: Vec<[f64; 5]> = plan
            .mid_stations_m
            .iter()
            .map(|_| std::array::from_fn(|_| spec.frame_position_error_rad * normal(&mut params)))
            .collect();

        let twist_phi = if fs > 0.0 && plan.twist_correlation_s > 0.0 {
            (-1.0 / (fs * plan.twist_correlation_s)).exp()
        } else {
            0.0
        };
        let twist_rps = plan.twist_noise_rps * normal(&mut twist);
        let valid = plan.validate().is_ok();
        let (lo, hi) = plan.profile.md_range_m();
        let (md_start_m, md_end_m) = if plan.into_hole { (lo, hi) } else { (hi, lo) };
        let housing = wrap_2pi(plan.housing_toolface_rad.unwrap_or(toolface_draw));
        let acq = &plan.acquisition;
        let station_at = |t0: f64, md_m: f64, frame_ref: f64, err: &[f64; 5], housing: f64| {
            let hold_s = acq.tau_s + plan.rest_margin_s;
            let mut windows = [(0.0, 0.0); 5];
            let mut tw = t0 + plan.settle_s;
            for (k, w) in windows.iter_mut().enumerate() {
                *w = (tw, tw + hold_s);
                tw += hold_s + if k < 4 { turn_s(acq, k) } else { 0.0 };
            }
            let p = plan.profile.at(md_m);
            let frames: [f64; 5] = std::array::from_fn(|k| frame_ref + NOMINAL_FRAME_RAD[k] + err[k]);
            let psi01 = housing + frames[0];
            let m = f_from_g(p.azimuth_rad, p.inclination_rad, psi01);
            StationTruth {
                station: 0,
                md_m,
                inclination_rad: p.inclination_rad,
                azimuth_rad: wrap_2pi(p.azimuth_rad),
                housing_toolface_rad: wrap_2pi(housing),
                toolface_rad: wrap_2pi(psi01),
                heading_rad: heading_of(&m.transpose()),
                gyro_bias_rps: 0.0,
                gyro_drift_rps_per_s: dw1,
                frame_angles_rad: frames,
                t_start_s: t0,
                t_end_s: windows[4].1,
                position_windows_s: windows,
            }
        };
        let mut start = station_at(0.0, md_start_m, 0.0, &frame_err[0], housing);
        start.station = 1;
        let t_mid1 = start.position_mid_s(0);
        start.gyro_bias_rps = dw0;
        let t_run_start_s = start.t_end_s + plan.lead_s;
        let sign = if plan.into_hole { 1.0 } else { -1.0 };
        let mut stops: Vec<(f64, [f64; 5])> = plan.mid_stations_m.iter().copied().zip(mid_err).collect();
        stops.sort_by(|a, b| (sign * a.0).total_cmp(&(sign * b.0)));
        let (mut legs, mut mids) = (Vec::new(), Vec::new());
        let (mut t0, mut from) = (t_run_start_s, md_start_m);
        for (to, err) in stops.iter().map(|(md, e)| (*md, Some(e))).chain([(md_end_m, None)]) {
            let travel = TravelProfile::new((to - from).abs(), plan.speed_mps, TRAVEL_ACCEL_MPS2);
            legs.push(Leg {
                t0_s: t0,
                md_from_m: from,
                md_to_m: to,
                travel,
            });
            if let Some(err) = err {
                let mut st = station_at(t0 + travel.duration_s, to, 0.0, err, 0.0);
                st.station = mids.len() + 2;
                st.gyro_bias_rps = dw0 + dw1 * (st.position_mid_s(0) - t_mid1) + shift;
                t0 = st.t_end_s + plan.lead_s;
                mids.push(st);
            } else {
                t0 += travel.duration_s;
            }
            from = to;
        }
        let t_run_end_s = t0;
        let truth = ContinuousTruth {
            start_station: start.clone(),
            end_station: None,
            mid_stations: mids,
            t_run_start_s,
            t_run_end_s,
            md_start_m,
            md_end_m,
            run_bias_shift_rps: shift,
        };
        let mut sim = ContinuousSimulator {
            plan: plan.clone(),
            truth,
            sensors,
            legs,
            dw0_rps: dw0 - dw1 * t_mid1,
            dw1_rps_per_s: dw1,
            next_index: 0,
            sample_count: 0,
            twist,
            twist_rps,
            twist_phi,
            housing_rad: housing,
            frame_rad: start.frame_angles_rad[0],
            psi_measured_rad: housing + start.frame_angles_rad[0],
            end_frozen: false,
            psi_prev_rad: None,
            mid_frozen: vec![false; plan.mid_stations_m.len()],
        };
        if !valid {
            return sim;
        }
        let t_end = if plan.end_station {
            // The end station's frame angles are relative to wherever the frame arrives:
            // known only while streaming, so the truth holds the nominal layout (frame
            // angles relative to 0) until the run reaches it.
            let mut end = station_at(t_run_end_s, md_end_m, 0.0, &frame_err[1], 0.0);
            end.station = sim.truth.mid_stations.len() + 2;
            let t = end.t_end_s;
            sim.truth.end_station = Some(end);
            t
        } else {
            // The log runs on for `lead_s` with the probe at rest at the end.
            t_run_end_s + plan.lead_s
        };
        sim.sample_count = (t_end * fs).floor() as u64 + 1;
        sim
    }

    /// What the simulator drew and laid out. The end station's frame angles, housing
    /// toolface, toolface and heading are final once the stream has passed the run's end.
    pub fn truth(&self) -> &ContinuousTruth {
        &self.truth
    }

    pub fn errors(&self) -> &SurveyErrors {
        &self.sensors.errors
    }

    pub fn sample_count(&self) -> u64 {
        self.sample_count
    }

    /// The deterministic gyro bias at `t_s` (dw0 + dw1 t, plus the run's shift once the
    /// start station is over), rad/s.
    pub fn deterministic_bias_rps(&self, t_s: f64) -> f64 {
        let shift = if t_s >= self.truth.start_station.t_end_s {
            self.truth.run_bias_shift_rps
        } else {
            0.0
        };
        self.dw0_rps + self.dw1_rps_per_s * t_s + shift
    }

    /// Measured depth, its rate and acceleration at `t_s`.
    fn depth_at(&self, t_s: f64) -> (f64, f64, f64) {
        let sign = if self.plan.into_hole { 1.0 } else { -1.0 };
        let k = self.legs.partition_point(|l| l.t0_s <= t_s);
        let Some(leg) = k.checked_sub(1).and_then(|k| self.legs.get(k)) else {
            return (self.truth.md_start_m, 0.0, 0.0);
        };
        if t_s >= leg.t0_s + leg.travel.duration_s {
            return (leg.md_to_m, 0.0, 0.0);
        }
        let (s, v, a) = leg.travel.at(t_s - leg.t0_s);
        (leg.md_from_m + sign * s, sign * v, sign * a)
    }

    fn phase(&self, t_s: f64) -> Phase {
        let tr = &self.truth;
        if t_s < tr.start_station.t_end_s {
            Phase::Station(Which::Start)
        } else if tr.end_station.is_some() && t_s >= tr.t_run_end_s {
            Phase::Station(Which::End)
        } else if let Some(k) = tr
            .mid_stations
            .iter()
            .position(|m| t_s >= m.t_start_s && t_s < m.t_end_s)
        {
            Phase::Station(Which::Mid(k))
        } else {
            Phase::Run
        }
    }

    /// The frame angle of a station at `t_s`: rests and raised-cosine turns between them.
    fn station_frame(st: &StationTruth, acq: &Acquisition, t_s: f64) -> f64 {
        let w = &st.position_windows_s;
        let f = &st.frame_angles_rad;
        if t_s < w[0].1 {
            return f[0];
        }
        for k in 0..4 {
            let (end, next) = (w[k].1, w[k + 1].0);
            if t_s < end {
                return f[k];
            }
            if t_s < next {
                let d = turn_s(acq, k);
                let u = if d > 0.0 {
                    ((t_s - end) / d).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                return f[k] + (f[k + 1] - f[k]) * 0.5 * (1.0 - (PI * u).cos());
            }
        }
        f[4]
    }
}

/// Duration of the turn after position `k` (0-based) of a station, s.
fn turn_s(acq: &Acquisition, k: usize) -> f64 {
    acq.turn_time_s * ((NOMINAL_FRAME_RAD[k + 1] - NOMINAL_FRAME_RAD[k]).abs() / FRAC_PI_2)
}

impl Iterator for ContinuousSimulator {
    type Item = Sample;

    fn next(&mut self) -> Option<Sample> {
        if self.next_index >= self.sample_count {
            return None;
        }
        let fs = self.plan.acquisition.sample_rate_hz;
        let dt = 1.0 / fs;
        let t_s = self.next_index as f64 / fs;
        self.next_index += 1;
        let (md, md_rate, md_acc) = self.depth_at(t_s);
        let p = self.plan.profile.at(md);
        // The housing twists only while the probe moves (module doc of the plan).
        let moving = (md_rate / self.plan.speed_mps).abs();
        match self.phase(t_s) {
            Phase::Station(which) => {
                // Freeze a later station's frame reference at its first sample.
                let (st, frozen) = match which {
                    Which::Start => (None, None),
                    Which::Mid(k) => (self.truth.mid_stations.get_mut(k), self.mid_frozen.get_mut(k)),
                    Which::End => (self.truth.end_station.as_mut(), Some(&mut self.end_frozen)),
                };
                if let (Some(st), Some(frozen)) = (st, frozen) {
                    if !*frozen {
                        *frozen = true;
                        for f in st.frame_angles_rad.iter_mut() {
                            *f += self.frame_rad;
                        }
                        st.housing_toolface_rad = wrap_2pi(self.housing_rad);
                        let psi01 = self.housing_rad + st.frame_angles_rad[0];
                        st.toolface_rad = wrap_2pi(psi01);
                        let m = f_from_g(p.azimuth_rad, p.inclination_rad, psi01);
                        st.heading_rad = heading_of(&m.transpose());
                    }
                }
                let st = match which {
                    Which::Start => Some(&self.truth.start_station),
                    Which::Mid(k) => self.truth.mid_stations.get(k),
                    Which::End => self.truth.end_station.as_ref(),
                };
                if let Some(st) = st {
                    self.frame_rad = Self::station_frame(st, &self.plan.acquisition, t_s);
                }
            }
            Phase::Run => {
                let err = wrap_pi(PSI_HOLD_RAD - self.psi_measured_rad);
                let rate = (self.plan.frame_gain_per_s * err).clamp(-self.plan.motor_max_rps, self.plan.motor_max_rps);
                self.frame_rad += rate * dt;
                self.housing_rad += (self.plan.twist_rate_rps + self.twist_rps) * moving * dt;
            }
        }
        self.twist_rps = self.twist_phi * self.twist_rps
            + self.plan.twist_noise_rps
                * (1.0 - self.twist_phi * self.twist_phi).max(0.0).sqrt()
                * normal(&mut self.twist);
        let psi = self.housing_rad + self.frame_rad;
        let (theta, az) = (p.inclination_rad, p.azimuth_rad);
        let m = f_from_g(az, theta, psi);
        let a_rate = p.azimuth_per_m * md_rate;
        let theta_rate = p.inclination_per_m * md_rate;
        // The toolface rate over the last step (the frame motor's and the housing's turns).
        let psi_rate = self.psi_prev_rad.map_or(0.0, |p| (psi - p) / dt);
        self.psi_prev_rad = Some(psi);
        let w_true = kinematic_rate(
            &m,
            &self.plan.site.earth_rate_enu_rps(),
            theta,
            psi,
            a_rate,
            theta_rate,
            psi_rate,
        );
        // Specific force: gravity's reaction plus the acceleration of the path,
        // s'' t + s'^2 dt/ds, with t the down-hole tangent in ENU.
        let (si, ci) = theta.sin_cos();
        let (sa, ca) = az.sin_cos();
        let t_enu = Vector3::new(si * sa, si * ca, -ci);
        let dt_ds = p.inclination_per_m * Vector3::new(ci * sa, ci * ca, si)
            + p.azimuth_per_m * Vector3::new(si * ca, -si * sa, 0.0);
        let acc_enu = md_acc * t_enu + md_rate * md_rate * dt_ds;
        let n_true = m * (Vector3::new(0.0, 0.0, self.plan.site.gravity_mps2) + acc_enu);

        let bias = self.deterministic_bias_rps(t_s);
        let (gyro_rps, accel_mps2) = self.sensors.read(w_true, n_true, bias);
        // The controller sees the toolface the accelerometers give.
        self.psi_measured_rad = accel_mps2.x.atan2(accel_mps2.y);
        Some(Sample {
            t_s,
            depth_m: Some(md),
            frame_rad: Some(self.frame_rad),
            gyro_rps,
            accel_mps2,
            temp_c: Some(SURFACE_TEMP_C + TEMP_GRADIENT_C_PER_M * md),
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = usize::try_from(self.sample_count - self.next_index).unwrap_or(usize::MAX);
        (left, Some(left))
    }
}

impl ExactSizeIterator for ContinuousSimulator {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::earth::EARTH_RATE_RPS;
    use crate::units::{dph_to_rps, dprh_to_rprs, g_to_mps2};

    const LAT_DEG: f64 = 61.2;

    fn station(md_m: f64, inc_deg: f64, azi_deg: f64, tf_deg: Option<f64>) -> StationPlan {
        StationPlan {
            md_m,
            inclination_rad: inc_deg.to_radians(),
            azimuth_rad: azi_deg.to_radians(),
            housing_toolface_rad: tf_deg.map(f64::to_radians),
        }
    }

    /// A short survey: vertical, slightly tilted, inclined in every quadrant.
    fn plan(spec: SensorSpec, fs: f64, tau_s: f64) -> PointSurveyPlan {
        let stations = vec![
            station(100.0, 0.0, 0.0, Some(30.0)),
            station(130.0, 0.5, 75.0, None),
            station(160.0, 10.0, 135.0, Some(200.0)),
            station(190.0, 35.0, 250.0, None),
            station(190.0, 80.0, 340.0, Some(-45.0)),
        ];
        PointSurveyPlan {
            spec,
            acquisition: Acquisition {
                tau_s,
                turn_time_s: 3.0,
                sample_rate_hz: fs,
            },
            travel_speed_mps: 2.0,
            settle_s: 4.0,
            rest_margin_s: 1.0,
            seed: 7,
            ..PointSurveyPlan::new(stations, Site::at_latitude(LAT_DEG.to_radians()))
        }
    }

    /// METHOD.md section 2, sign-corrected eq. 1, x row, written out (not via `f_from_g`).
    fn wx_eq1(a: f64, theta: f64, psi: f64) -> f64 {
        let (sa, ca) = a.sin_cos();
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = psi.sin_cos();
        let (sf, cf) = LAT_DEG.to_radians().sin_cos();
        EARTH_RATE_RPS * sf * st * sp - EARTH_RATE_RPS * cf * (sa * cp - ca * ct * sp)
    }

    /// The truth and all samples of a plan.
    fn run(p: &PointSurveyPlan) -> (Vec<StationTruth>, Vec<Sample>) {
        let sim = PointSimulator::new(p);
        (sim.truth().to_vec(), sim.collect())
    }

    fn in_window(s: &Sample, w: (f64, f64)) -> bool {
        s.t_s >= w.0 && s.t_s < w.1
    }

    /// Means of gyro and accelerometers over each position window of each station.
    fn position_means(samples: &[Sample], truth: &[StationTruth]) -> Vec<[(f64, Vector3<f64>); 5]> {
        truth
            .iter()
            .map(|tr| {
                std::array::from_fn(|k| {
                    let inside: Vec<&Sample> = samples
                        .iter()
                        .filter(|s| in_window(s, tr.position_windows_s[k]))
                        .collect();
                    let n = inside.len() as f64;
                    let g = inside.iter().map(|s| s.gyro_rps).sum::<f64>() / n;
                    let a = inside.iter().map(|s| s.accel_mps2).sum::<Vector3<f64>>() / n;
                    (g, a)
                })
            })
            .collect()
    }

    fn std_dev(x: impl Iterator<Item = f64> + Clone) -> f64 {
        let n = x.clone().count() as f64;
        let mean = x.clone().sum::<f64>() / n;
        (x.map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    }

    #[test]
    fn deterministic_for_a_seed() {
        let p = plan(SensorSpec::default(), 10.0, 5.0);
        let a: Vec<Sample> = PointSimulator::new(&p).collect();
        let b: Vec<Sample> = PointSimulator::new(&p).collect();
        assert_eq!(a, b);
        assert_eq!(PointSimulator::new(&p).truth(), PointSimulator::new(&p).truth());
        let other: Vec<Sample> = PointSimulator::new(&PointSurveyPlan { seed: 8, ..p.clone() }).collect();
        assert_eq!(a.len(), other.len());
        assert_ne!(a, other);
    }

    #[test]
    fn error_free_means_match_eq1_and_accelerometer_angles() {
        let p = plan(perfect_sensor(), 10.0, 5.0);
        let (truth, samples) = run(&p);
        let g = p.site.gravity_mps2;
        for (tr, means) in truth.iter().zip(position_means(&samples, &truth)) {
            for (k, (w, n)) in means.iter().enumerate() {
                let psi = tr.housing_toolface_rad + NOMINAL_FRAME_RAD[k];
                let want = wx_eq1(tr.azimuth_rad, tr.inclination_rad, psi);
                assert!(
                    (w - want).abs() < 1e-18,
                    "station {} pos {}: {w} vs {want}",
                    tr.station,
                    k + 1
                );
                // Eq. 1: n = g (s theta s psi, s theta c psi, c theta).
                assert!((n.norm() - g).abs() < 1e-12);
                let theta = n.x.hypot(n.y).atan2(n.z);
                assert!((theta - tr.inclination_rad).abs() < 1e-12, "station {}", tr.station);
                if tr.inclination_rad > 0.0 {
                    assert!(wrap_pi(n.x.atan2(n.y) - psi).abs() < 1e-9, "station {}", tr.station);
                }
            }
            // The quarter turn: position 2 reads wy at psi01 (METHOD.md section 2).
            assert!((means[1].0 + means[3].0).abs() < 1e-18 && (means[0].0 + means[2].0).abs() < 1e-18);
        }
    }

    #[test]
    fn truth_toolface_and_heading_are_consistent() {
        let p = plan(perfect_sensor(), 10.0, 5.0);
        let (truth, samples) = run(&p);
        let phi = p.site.latitude_rad;
        let g = p.site.gravity_mps2;
        for (tr, means) in truth.iter().zip(position_means(&samples, &truth)) {
            let (wx1, n) = means[0];
            let wx2 = means[1].0;
            if tr.inclination_rad > 0.0 {
                assert!(wrap_pi(n.x.atan2(n.y) - tr.toolface_rad).abs() < 1e-9);
            }
            if tr.inclination_rad < 0.01 {
                // METHOD.md eq. 13 (small mu, nu): the heading from the two earth-rate components.
                let h = (wx1 * g - n.x * EARTH_RATE_RPS * phi.sin()).atan2(wx2 * g - n.y * EARTH_RATE_RPS * phi.sin());
                assert!(wrap_pi(h - tr.heading_rad).abs() < 2e-4, "station {}", tr.station);
            }
            if tr.inclination_rad == 0.0 {
                // Vertical: M is a turn about the vertical by psi - A.
                assert!(wrap_pi(tr.toolface_rad - tr.azimuth_rad - tr.heading_rad).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn timeline_matches_the_plan() {
        let spec = SensorSpec {
            frame_position_error_rad: 0.2f64.to_radians(),
            ..perfect_sensor()
        };
        let p = plan(spec, 20.0, 6.0);
        let sim = PointSimulator::new(&p);
        let truth = sim.truth().to_vec();
        let count = sim.sample_count();
        let samples: Vec<Sample> = sim.collect();
        assert_eq!(samples.len() as u64, count);
        let fs = p.acquisition.sample_rate_hz;
        for (i, s) in samples.iter().enumerate() {
            assert_eq!(s.t_s, i as f64 / fs);
        }
        assert_eq!(truth[0].t_start_s, 0.0);
        let hold = p.acquisition.tau_s + p.rest_margin_s;
        let turn = p.acquisition.turn_time_s;
        for (i, tr) in truth.iter().enumerate() {
            assert_eq!(tr.md_m, p.stations[i].md_m);
            assert!((tr.position_windows_s[0].0 - tr.t_start_s - p.settle_s).abs() < 1e-9);
            for k in 0..5 {
                let (a, b) = tr.position_windows_s[k];
                assert!((b - a - hold).abs() < 1e-9);
                if k < 4 {
                    let gap = tr.position_windows_s[k + 1].0 - b;
                    let want = if k == 3 { 3.0 * turn } else { turn };
                    assert!((gap - want).abs() < 1e-9, "turn {k}: {gap}");
                }
                let nominal = [0.0, 90.0, 180.0, 270.0, 0.0][k];
                assert!((tr.frame_angles_rad[k].to_degrees() - nominal).abs() < 1.0);
                let rest: Vec<&Sample> = samples.iter().filter(|s| in_window(s, (a, b))).collect();
                assert!((rest.len() as f64 - hold * fs).abs() <= 1.0);
                assert!(rest.iter().all(|s| s.frame_rad == Some(tr.frame_angles_rad[k])));
                assert!(rest.iter().all(|s| s.depth_m == Some(tr.md_m)));
            }
            assert_eq!(tr.t_end_s, tr.position_windows_s[4].1);
            if i > 0 {
                // Accelerate at a to v, cruise, brake: d / v + v / a (or 2 sqrt(d / a) when short).
                let (d, v, a) = (
                    (tr.md_m - truth[i - 1].md_m).abs(),
                    p.travel_speed_mps,
                    TRAVEL_ACCEL_MPS2,
                );
                let travel = if d >= v * v / a {
                    d / v + v / a
                } else {
                    2.0 * (d / a).sqrt()
                };
                assert!(
                    (tr.t_start_s - truth[i - 1].t_end_s - travel).abs() < 1e-9,
                    "station {}",
                    i + 1
                );
            }
        }
        // The frame angle is continuous (never wrapped) and moves monotonically in each turn.
        for w in samples.windows(2) {
            let (a, b) = (w[0].frame_rad.unwrap_or(0.0), w[1].frame_rad.unwrap_or(0.0));
            assert!(
                (b - a).abs() < FRAC_PI_2 / (turn * fs) * 2.0,
                "jump at t = {}",
                w[1].t_s
            );
        }
        let last = truth.last().map_or(0.0, |t| t.t_end_s);
        assert!(samples.last().is_some_and(|s| s.t_s <= last && s.t_s > last - 1.0 / fs));
    }

    #[test]
    fn noise_statistics_match_the_spec() {
        let spec = SensorSpec {
            gyro_arw_rprs: dprh_to_rprs(0.05),
            accel_noise_mps2_rhz: g_to_mps2(2e-5),
            ..perfect_sensor()
        };
        let fs = 50.0;
        let noisy: Vec<Sample> = PointSimulator::new(&plan(spec.clone(), fs, 40.0)).collect();
        let clean: Vec<Sample> = PointSimulator::new(&plan(perfect_sensor(), fs, 40.0)).collect();
        assert_eq!(noisy.len(), clean.len());
        let gyro = noisy.iter().zip(&clean).map(|(a, b)| a.gyro_rps - b.gyro_rps);
        let want = spec.gyro_arw_rprs * fs.sqrt();
        let got = std_dev(gyro.clone());
        assert!((got / want - 1.0).abs() < 0.03, "gyro sigma {got} vs {want}");
        assert!((gyro.sum::<f64>() / noisy.len() as f64).abs() < 4.0 * want / (noisy.len() as f64).sqrt());
        for axis in 0..3 {
            let acc = noisy
                .iter()
                .zip(&clean)
                .map(|(a, b)| a.accel_mps2[axis] - b.accel_mps2[axis]);
            let want = spec.accel_noise_mps2_rhz * fs.sqrt();
            let got = std_dev(acc);
            assert!((got / want - 1.0).abs() < 0.03, "accel {axis} sigma {got} vs {want}");
        }
    }

    #[test]
    fn bias_instability_is_a_stationary_gauss_markov_process() {
        let b = dph_to_rps(0.05);
        let spec = SensorSpec {
            gyro_bias_instability_rps: b,
            ..perfect_sensor()
        };
        let mut p = plan(spec, 1.0, 20_000.0);
        p.stations.truncate(1);
        let noisy: Vec<Sample> = PointSimulator::new(&p).collect();
        p.spec = perfect_sensor();
        let clean: Vec<Sample> = PointSimulator::new(&p).collect();
        let gm: Vec<f64> = noisy.iter().zip(&clean).map(|(a, b)| a.gyro_rps - b.gyro_rps).collect();
        // T / Tc = 200 correlation times: the sample variance scatters by sqrt(Tc / T) =
        // 7 %, the sigma by 3.5 %; 3 of those.
        let got = std_dev(gm.iter().copied());
        assert!((got / b - 1.0).abs() < 0.105, "{got} vs {b}");
        // Correlated over Tc: neighbouring samples nearly equal, Tc apart about e^-1.
        let lag = |l: usize| gm.iter().zip(&gm[l..]).map(|(x, y)| x * y).sum::<f64>() / (gm.len() - l) as f64;
        let r1 = lag(1) / lag(0);
        let r100 = lag(100) / lag(0);
        assert!(r1 > 0.98, "{r1}");
        assert!((r100 - (-1f64).exp()).abs() < 0.15, "{r100}");
    }

    #[test]
    fn gyro_bias_and_drift_follow_the_truth() {
        let spec = SensorSpec {
            gyro_bias_rps: dph_to_rps(3.0),
            gyro_drift_rps_per_s: dph_to_rps(20.0) / 3600.0,
            ..perfect_sensor()
        };
        let noisy = PointSimulator::new(&plan(spec.clone(), 5.0, 10.0));
        let truth = noisy.truth().to_vec();
        let noisy: Vec<Sample> = noisy.collect();
        let clean: Vec<Sample> = PointSimulator::new(&plan(perfect_sensor(), 5.0, 10.0)).collect();
        for tr in &truth {
            let t_mid1 = tr.position_mid_s(0);
            for (a, b) in noisy.iter().zip(&clean) {
                // [start, end): a station at the same depth as the last one starts where it ends.
                if a.t_s >= tr.t_start_s && a.t_s < tr.t_end_s {
                    let want = tr.gyro_bias_rps + tr.gyro_drift_rps_per_s * (a.t_s - t_mid1);
                    assert!(
                        (a.gyro_rps - b.gyro_rps - want).abs() < 1e-17,
                        "{} {} {want}",
                        a.t_s,
                        a.gyro_rps - b.gyro_rps
                    );
                }
            }
        }
        // Over many stations: dw0 scatters about the survey bias by 10 %, dw1 by the spec.
        let many = PointSurveyPlan {
            stations: (0..2000).map(|i| station(10.0 * i as f64, 5.0, 0.0, None)).collect(),
            ..plan(spec.clone(), 5.0, 10.0)
        };
        let sim = PointSimulator::new(&many);
        let dw0 = sim.truth().iter().map(|t| t.gyro_bias_rps);
        let dw1 = sim.truth().iter().map(|t| t.gyro_drift_rps_per_s);
        let mean0 = dw0.clone().sum::<f64>() / 2000.0;
        assert!((mean0 / spec.gyro_bias_rps - 1.0).abs() < 0.01);
        assert!((std_dev(dw0) / (BIAS_STATION_VARIATION * spec.gyro_bias_rps) - 1.0).abs() < 0.1);
        assert!((std_dev(dw1) / spec.gyro_drift_rps_per_s - 1.0).abs() < 0.1);
    }

    #[test]
    fn systematic_errors_are_applied_as_drawn() {
        let spec = SensorSpec {
            gyro_g_sensitivity_rps_per_mps2: Vector3::new(1e-7, -2e-7, 3e-7),
            gyro_g_sensitivity_residual_rps_per_mps2: 1e-8,
            accel_bias_mps2: g_to_mps2(1e-3),
            accel_scale: 1e-3,
            ..perfect_sensor()
        };
        let sim = PointSimulator::new(&plan(spec.clone(), 5.0, 5.0));
        let e = sim.errors().clone();
        let k_residual = e.gyro_g_sensitivity_rps_per_mps2 - spec.gyro_g_sensitivity_rps_per_mps2;
        assert!(k_residual.norm() > 0.0 && k_residual.amax() < 6.0 * 1e-8);
        assert!(e.accel_bias_mps2.amax() > 0.0 && e.accel_bias_mps2.amax() < 6.0 * spec.accel_bias_mps2);
        let noisy: Vec<Sample> = sim.collect();
        let clean: Vec<Sample> = PointSimulator::new(&plan(perfect_sensor(), 5.0, 5.0)).collect();
        for (a, b) in noisy.iter().zip(&clean) {
            let n = b.accel_mps2;
            let k_n = e.gyro_g_sensitivity_rps_per_mps2.dot(&n);
            // Travel adds kinematic rates of up to 0.1 rad/s: compare to their rounding.
            assert!(
                (a.gyro_rps - b.gyro_rps - k_n).abs() < 1e-16,
                "{} {} {k_n}",
                a.t_s,
                a.gyro_rps - b.gyro_rps
            );
            let want = n.component_mul(&e.accel_scale.add_scalar(1.0)) + e.accel_bias_mps2;
            assert!((a.accel_mps2 - want).amax() < 1e-12);
        }
    }

    #[test]
    fn misalignments_are_drawn_per_survey_and_applied() {
        let spec = SensorSpec {
            gyro_misalignment_rad: 0.5f64.to_radians(),
            accel_misalignment_rad: 0.5f64.to_radians(),
            ..perfect_sensor()
        };
        let p = plan(spec.clone(), 5.0, 5.0);
        let sim = PointSimulator::new(&p);
        let e = sim.errors().clone();
        let (my, mz) = e.gyro_misalignment_rad;
        assert!(my != 0.0 && mz != 0.0 && my.abs().max(mz.abs()) < 6.0 * spec.gyro_misalignment_rad);
        let off = e.accel_misalignment - Matrix3::identity();
        assert!(off.diagonal().amax() == 0.0 && off.amax() > 0.0 && off.amax() < 6.0 * spec.accel_misalignment_rad);
        // Without misalignment nothing else moves: the other draws are the same.
        let clean = PointSimulator::new(&plan(perfect_sensor(), 5.0, 5.0));
        assert_eq!(sim.truth(), clean.truth());
        let axis = Vector3::new(1.0, my.tan(), mz.tan()).normalize();
        let site = p.site;
        let tr = clean.truth()[0].clone();
        let m = f_from_g(tr.azimuth_rad, tr.inclination_rad, tr.toolface_rad);
        let n = m.column(2) * site.gravity_mps2;
        let mut checked = 0;
        // The log starts at rest at the first station: its settle has no kinematic rate.
        for a in sim.take_while(|a| a.t_s < p.settle_s) {
            assert!((a.gyro_rps - axis.dot(&(m * site.earth_rate_enu_rps()))).abs() < 1e-15);
            assert!((a.accel_mps2 - e.accel_misalignment * n).amax() < 1e-12);
            checked += 1;
        }
        assert!(checked > 5);
    }

    #[test]
    fn travel_rates_are_the_derivatives_of_the_path() {
        // omega x = -dM/dt M^T (F relative to G, components in F), checked against eq. 16;
        // the axial specific force against d^2(md)/dt^2. In the ramps and the cruise.
        let sim = PointSimulator::new(&plan(perfect_sensor(), 5.0, 5.0));
        let g = sim.site.gravity_mps2;
        let mut checked = 0;
        for seg in sim
            .segments
            .iter()
            .filter(|s| matches!(s.motion, Motion::Travel { .. } | Motion::Turn { .. }))
        {
            for u in [0.02, 0.5, 0.97] {
                let t = seg.t0_s + u * (seg.t1_s - seg.t0_s);
                let m_at = |t: f64| {
                    let p = seg.at(t).pose;
                    f_from_g(p.azimuth_rad, p.inclination_rad, p.housing_toolface_rad + p.frame_rad)
                };
                let h = 1e-3;
                let omega = -(m_at(t + h) - m_at(t - h)) / (2.0 * h) * m_at(t).transpose();
                let (w, n, pose) = sim.signals(seg, t);
                let m = m_at(t);
                // omega = [w x] (skew): x = (2, 1), y = (0, 2), z = (1, 0).
                let kinematic = Vector3::new(omega[(2, 1)], omega[(0, 2)], omega[(1, 0)]);
                let earth = m * sim.site.earth_rate_enu_rps();
                // Central differences of step h: O(h^2) of the faster turns' rates.
                let tol = 1e-9 + 1e-6 * kinematic.norm();
                assert!((w - earth - kinematic).norm() < tol, "{} vs {}", w - earth, kinematic);
                let md = |t: f64| seg.at(t).pose.md_m;
                let md_acc = (md(t + h) - 2.0 * pose.md_m + md(t - h)) / (h * h);
                assert!(
                    (n.z - g * m[(2, 2)] + md_acc).abs() < 1e-3,
                    "{} vs {md_acc}",
                    g * m[(2, 2)] - n.z
                );
                checked += 1;
            }
        }
        assert!(checked >= 9);
    }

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
    fn mid_run_stations_stop_the_probe_for_five_positions() {
        let pts = [(100.0, 0.3, 1.0), (300.0, 0.4, 1.2)];
        let mut p = ContinuousPlan::new(
            WellProfile::new(&pts).expect("profile"),
            Site::at_latitude(LAT_DEG.to_radians()),
        );
        p.acquisition.sample_rate_hz = 10.0;
        p.spec = perfect_sensor();
        p.mid_stations_m = vec![250.0, 150.0];
        let mut sim = ContinuousSimulator::new(&p);
        let samples: Vec<Sample> = sim.by_ref().collect();
        let mids = sim.truth().mid_stations.clone();
        assert_eq!(
            mids.iter().map(|m| (m.md_m, m.station)).collect::<Vec<_>>(),
            [(150.0, 2), (250.0, 3)]
        );
        let start = sim.truth().start_station.clone();
        for m in &mids {
            // The start station's timing, shifted to the arrival.
            assert!((m.t_end_s - m.t_start_s - (start.t_end_s - start.t_start_s)).abs() < 1e-9);
            for (k, w) in m.position_windows_s.iter().enumerate() {
                for s in samples.iter().filter(|s| s.t_s >= w.0 && s.t_s < w.1) {
                    assert_eq!(s.depth_m, Some(m.md_m));
                    let f = s.frame_rad.expect("frame");
                    assert!(
                        (f - m.frame_angles_rad[k]).abs() < 1e-9,
                        "{f} vs {}",
                        m.frame_angles_rad[k]
                    );
                }
            }
        }
        // Depth never goes back and reaches the end; mid stations are between the legs.
        assert!(samples.windows(2).all(|w| w[1].depth_m >= w[0].depth_m));
        assert_eq!(samples.last().and_then(|s| s.depth_m), Some(300.0));
        p.mid_stations_m = vec![300.0];
        assert!(p.validate().is_err());
    }

    #[test]
    fn invalid_plan_gives_an_empty_stream() {
        for bad in [
            PointSurveyPlan {
                stations: vec![],
                ..plan(perfect_sensor(), 5.0, 5.0)
            },
            plan(perfect_sensor(), 0.0, 5.0),
            plan(perfect_sensor(), f64::NAN, 5.0),
            plan(perfect_sensor(), 5.0, -1.0),
            PointSurveyPlan {
                travel_speed_mps: 0.0,
                ..plan(perfect_sensor(), 5.0, 5.0)
            },
        ] {
            assert!(bad.validate().is_err());
            let sim = PointSimulator::new(&bad);
            assert!(sim.truth().is_empty());
            assert_eq!(sim.count(), 0);
        }
        let mut p = plan(perfect_sensor(), 5.0, 5.0);
        p.stations[2].inclination_rad = 4.0;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("station 3 inclination_rad"), "{e}");
    }
}
