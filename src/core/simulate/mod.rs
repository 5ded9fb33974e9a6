//! The probe simulators: seeded, streaming sources of raw samples with known truth
//! (docs/METHOD.md sections 1-5). Pure: no I/O; the log writer and the command line sit around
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

pub use crate::core::probe::{
    SensorErrors as SurveyErrors, BIAS_INSTABILITY_CORRELATION_S, BIAS_TURN_ON_VARIATION as BIAS_STATION_VARIATION,
    TRAVEL_ACCEL_MPS2,
};

use crate::core::probe::{draw_alignment, normal, white_noise_sigmas, GaussMarkov, SensorModel};
use crate::core::sensor::SensorSpec;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, PI};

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

/// The survey's sensors, shared by both simulators: the probe model's [`SensorModel`] with
/// the survey-constant errors drawn from the plan's streams, and the per-sample noise
/// (white noises and the Gauss-Markov bias instability at the fixed sample rate) from
/// stream 1.
#[derive(Debug, Clone)]
struct Sensors {
    model: SensorModel,
    spec: SensorSpec,
    sample_rate_hz: f64,
    noise: ChaCha8Rng,
    /// The bias instability and its decay from one sample to the next.
    gm: GaussMarkov,
    gm_phi: f64,
}

impl Sensors {
    /// Draws the survey-constant errors (accelerometer biases, scale factors and the
    /// residual g-sensitivity from `params`; the alignment errors from stream 3 of `seed`)
    /// and starts the noise stream 1 of `seed`.
    fn new(spec: &SensorSpec, sample_rate_hz: f64, seed: u64, params: &mut ChaCha8Rng) -> Self {
        let mut noise = ChaCha8Rng::seed_from_u64(seed);
        noise.set_stream(1);
        let mut draw3 = |sigma: f64| Vector3::from_fn(|_, _| sigma * normal(params));
        let accel_bias_mps2 = draw3(spec.accel_bias_mps2);
        let accel_scale = draw3(spec.accel_scale);
        let k_residual = draw3(spec.gyro_g_sensitivity_residual_rps_per_mps2);
        // The misalignments (then the gyro's scale-factor error) come from a stream of their
        // own, so that a specification without them draws everything else exactly as
        // before they existed.
        let mut alignment = ChaCha8Rng::seed_from_u64(seed);
        alignment.set_stream(3);
        let (gyro_misalignment_rad, accel_misalignment, gyro_scale) = draw_alignment(spec, &mut alignment);
        let model = SensorModel::new(SurveyErrors {
            gyro_g_sensitivity_rps_per_mps2: spec.gyro_g_sensitivity_rps_per_mps2 + k_residual,
            accel_bias_mps2,
            accel_scale,
            gyro_misalignment_rad,
            accel_misalignment,
            gyro_scale,
        });
        let gm = GaussMarkov::start(
            spec.gyro_bias_instability_rps,
            BIAS_INSTABILITY_CORRELATION_S,
            &mut noise,
        );
        Sensors {
            model,
            spec: spec.clone(),
            sample_rate_hz,
            noise,
            gm_phi: gm.decay_per_sample(sample_rate_hz),
            gm,
        }
    }

    fn errors(&self) -> &SurveyErrors {
        self.model.errors()
    }

    /// The gyro (rad/s) and accelerometer (m/s^2) readings of one sample from the true
    /// angular rate in F, the true specific force in F and the deterministic bias. Draws,
    /// in this order: the gyro's white noise, the bias instability's step, the three
    /// accelerometers' white noises.
    fn read(&mut self, omega_f_rps: Vector3<f64>, n_true: Vector3<f64>, bias_rps: f64) -> (f64, Vector3<f64>) {
        let (gyro_sigma, accel_sigma) = white_noise_sigmas(&self.spec, self.sample_rate_hz);
        let white = gyro_sigma * normal(&mut self.noise);
        let gyro_rps = self.model.gyro_rps(&omega_f_rps, &n_true, bias_rps) + self.gm.value + white;
        self.gm.advance(self.gm_phi, &mut self.noise);
        let accel_noise = Vector3::from_fn(|_, _| accel_sigma * normal(&mut self.noise));
        let accel_mps2 = self.model.accel_mps2(&n_true) + accel_noise;
        (gyro_rps, accel_mps2)
    }
}
