//! The probe model: the physics of the gyro-inclinometer (one single-axis gyro and a
//! three-axis accelerometer on a motor-turned frame) that the simulators
//! ([`crate::core::simulate`]) and the probe emulator (`device::emulator`) both take their
//! samples from, so that the two cannot drift apart.
//!
//! - [`sensors`]: the sensors' constant errors ([`SensorErrors`]) and what the gyro and the
//!   accelerometers read from the true signals ([`SensorModel`]); the gyro's turn-on bias
//!   and drift, the Gauss-Markov bias instability, the white-noise sigmas.
//! - [`motion`]: the attitude of the frame and its rates, the true angular rate
//!   (docs/METHOD.md eq. 16) and specific force, the winch's travel profile
//!   ([`TravelProfile`]) and the frame's raised-cosine turn ([`RaisedCosineTurn`]).
//! - [`temperature`]: the probe's temperature along the hole.
//!
//! Conventions as in docs/METHOD.md section 2: ENU geographic frame, sensor frame F with z up
//! the hole, the gyro's sensitive axis on the frame's x axis. SI inside (rad, rad/s, m,
//! m/s, m/s^2, s). Pure: no I/O, no random source of its own; what is drawn is drawn from
//! the generator the caller gives, so each caller keeps its own stream layout.

pub mod motion;
pub mod sensors;
pub mod temperature;

pub use motion::{
    angular_rate_rps, axial_signals, axial_specific_force_mps2, path_specific_force_mps2, turn_duration_s, Attitude,
    AttitudeRates, RaisedCosineTurn, TravelProfile, TRAVEL_ACCEL_MPS2,
};
pub use sensors::{
    draw_alignment, draw_turn_on_bias, normal, white_noise_sigmas, GaussMarkov, SensorErrors, SensorModel,
    BIAS_INSTABILITY_CORRELATION_S, BIAS_TURN_ON_VARIATION,
};
pub use temperature::{temperature_c, SURFACE_TEMPERATURE_C, TEMPERATURE_GRADIENT_C_PER_M};
