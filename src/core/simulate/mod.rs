//! The probe simulators: seeded, streaming sources of raw samples with known truth
//! (METHOD.md sections 1-5). Pure: no I/O; the log writer and the command line sit around
//! them.
//!
//! - [`PointSimulator`] (`point.rs`): a point survey, station after station, the frame
//!   resting at five positions at each ([`PointSurveyPlan`], [`StationTruth`]).
//! - [`ContinuousSimulator`] (`continuous.rs`): a start station, then the probe running
//!   along a well profile with the frame holding the gyro in the apsidal plane
//!   ([`ContinuousPlan`], [`ContinuousTruth`]).
//! - [`WellProfile`] (`profile.rs`): the hole the continuous run follows.
//!
//! What both share is here: the plan error, the station truth, the survey's drawn sensor
//! errors and their per-sample noise.
//!
//! # Randomness
//!
//! ChaCha8 streams from `seed`: stream 0 draws the survey and station parameters (so
//! the truth does not depend on the sample rate), stream 1 the per-sample noise, stream 3
//! the misalignments and then the gyro's scale-factor error, stream 4 the frame-angle
//! sensor's reading errors (stream 2 is the continuous simulator's cable twist). Every draw is
//! made whether or not its sigma is zero, so changing one error magnitude does not
//! reshuffle the others.

pub mod continuous;
pub mod point;
pub mod profile;

pub use continuous::{ContinuousPlan, ContinuousSimulator, ContinuousTruth, PSI_HOLD_RAD};
pub use point::{PointSimulator, PointSurveyPlan, StationPlan};
pub use profile::{ProfilePoint, WellProfile};

use crate::core::sensor::SensorSpec;
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::f64::consts::{FRAC_PI_2, PI};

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
/// `heading_rad` (the frame heading Phi0 at position 1, [`heading_of`](crate::core::frames::heading_of) of `M^T`) in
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
}
