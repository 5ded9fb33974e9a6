//! The sensors: their constant errors and what they read from the true signals.
//!
//! With `omega` the true angular rate of the frame and `n` the true specific force, both in
//! F ([`super::motion`]):
//!
//! - gyro: `w = (1 + s_g) a . omega + bias(t) + k . n + GM(t) + white`. `a` is the
//!   sensitive axis, the frame's x axis tilted toward y and toward z by the residual
//!   misalignments (`a = x` without them; the frame's own turn about z then projects on it
//!   only through the tilt toward z), `s_g` the scale-factor error, `k` the g-sensitivity
//!   (the systematic part of the specification plus a drawn residual). `bias(t)` is the
//!   deterministic bias the caller models from a turn-on draw ([`draw_turn_on_bias`]:
//!   `dw0 + dw1 t`), `GM` a first-order Gauss-Markov process ([`GaussMarkov`]) of
//!   steady-state sigma `gyro_bias_instability_rps` and correlation time
//!   [`BIAS_INSTABILITY_CORRELATION_S`] (a stand-in for flicker: it does not average down
//!   within a position), `white` of per-sample sigma `arw sqrt(rate)`, so that an average
//!   over tau has sigma `arw / sqrt(tau)` ([`white_noise_sigmas`]).
//! - accelerometers: `f = (1 + s) (I + E) n + b + white`, `I + E` the triad's residual
//!   misalignment, `s` and `b` the per-axis scale-factor errors and biases, `white` of
//!   per-sample sigma `accel_noise sqrt(rate)`.
//!
//! [`SensorModel`] gives the expected readings (everything but `GM` and `white`); the
//! caller adds the noise, in the order of its own random stream.

use crate::core::sensor::SensorSpec;
use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;

/// Correlation time of the Gauss-Markov bias-instability process, s.
pub const BIAS_INSTABILITY_CORRELATION_S: f64 = 100.0;

/// Turn-on to turn-on variation of the gyro bias, as a fraction of `|gyro_bias|` (1 sigma).
pub const BIAS_TURN_ON_VARIATION: f64 = 0.1;

/// A standard normal draw.
pub fn normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    rng.sample(StandardNormal)
}

/// The constant errors of one probe's sensors (over a survey, or over the emulated probe's
/// life), SI.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorErrors {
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

impl SensorErrors {
    /// Sensors without any constant error.
    pub fn none() -> Self {
        SensorErrors {
            gyro_g_sensitivity_rps_per_mps2: Vector3::zeros(),
            accel_bias_mps2: Vector3::zeros(),
            accel_scale: Vector3::zeros(),
            gyro_misalignment_rad: (0.0, 0.0),
            accel_misalignment: Matrix3::identity(),
            gyro_scale: 0.0,
        }
    }
}

/// Draws the alignment errors of `spec` from `rng`, in this order: the gyro axis's tilt
/// toward y and toward z (`N(0, gyro_misalignment_rad)` each), the accelerometer triad's
/// `I + E` (nine draws in column order, the diagonal's discarded, each off-diagonal element
/// `N(0, accel_misalignment_rad)`), then the gyro's scale-factor error
/// (`N(0, gyro_scale)`). Returns `((toward_y, toward_z), I + E, gyro_scale)`: rad, rad,
/// dimensionless.
pub fn draw_alignment<R: Rng + ?Sized>(spec: &SensorSpec, rng: &mut R) -> ((f64, f64), Matrix3<f64>, f64) {
    let toward_y = spec.gyro_misalignment_rad * normal(rng);
    let toward_z = spec.gyro_misalignment_rad * normal(rng);
    let accel_misalignment = Matrix3::from_fn(|i, j| {
        let e = spec.accel_misalignment_rad * normal(rng);
        if i == j {
            1.0
        } else {
            e
        }
    });
    let gyro_scale = spec.gyro_scale * normal(rng);
    ((toward_y, toward_z), accel_misalignment, gyro_scale)
}

/// Draws the gyro's deterministic bias of one turn-on from `rng`, in this order: `dw0 =
/// gyro_bias + N(0, BIAS_TURN_ON_VARIATION |gyro_bias|)` (rad/s, the specification's sign
/// kept) and the linear drift `dw1 = N(0, gyro_drift)` (rad/s per s). Returns `(dw0, dw1)`.
pub fn draw_turn_on_bias<R: Rng + ?Sized>(spec: &SensorSpec, rng: &mut R) -> (f64, f64) {
    let dw0 = spec.gyro_bias_rps + BIAS_TURN_ON_VARIATION * spec.gyro_bias_rps.abs() * normal(rng);
    let dw1 = spec.gyro_drift_rps_per_s * normal(rng);
    (dw0, dw1)
}

/// The per-sample sigmas of the white noises at `rate_hz` (Hz): the gyro's
/// `arw sqrt(rate)` (rad/s) and the accelerometers' `accel_noise sqrt(rate)` (m/s^2).
pub fn white_noise_sigmas(spec: &SensorSpec, rate_hz: f64) -> (f64, f64) {
    let root = rate_hz.sqrt();
    (spec.gyro_arw_rprs * root, spec.accel_noise_mps2_rhz * root)
}

/// The probe's sensors with their constant errors: what the gyro and the accelerometers
/// read, noise aside, from the true signals.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorModel {
    errors: SensorErrors,
    /// The gyro's sensitive axis in F (x exactly when there is no misalignment).
    gyro_axis: Vector3<f64>,
}

impl SensorModel {
    pub fn new(errors: SensorErrors) -> Self {
        // As `Calibration::gyro_axis`: x tilted toward y and toward z.
        let (toward_y, toward_z) = errors.gyro_misalignment_rad;
        let gyro_axis = Vector3::new(1.0, toward_y.tan(), toward_z.tan()).normalize();
        SensorModel { errors, gyro_axis }
    }

    pub fn errors(&self) -> &SensorErrors {
        &self.errors
    }

    /// The gyro's sensitive axis in F, a unit vector.
    pub fn gyro_axis(&self) -> Vector3<f64> {
        self.gyro_axis
    }

    /// The gyro's reading without its noises, rad/s: `(1 + s_g) a . omega + bias + k . n`
    /// from the true angular rate `omega_f_rps` (rad/s) and specific force `n_f_mps2`
    /// (m/s^2), both in F, and the deterministic bias `bias_rps` (rad/s).
    pub fn gyro_rps(&self, omega_f_rps: &Vector3<f64>, n_f_mps2: &Vector3<f64>, bias_rps: f64) -> f64 {
        let g_sensitive = self.errors.gyro_g_sensitivity_rps_per_mps2.dot(n_f_mps2);
        (1.0 + self.errors.gyro_scale) * self.gyro_axis.dot(omega_f_rps) + bias_rps + g_sensitive
    }

    /// The accelerometers' reading without their noise, m/s^2: `(1 + s) (I + E) n + b` from
    /// the true specific force `n_f_mps2` in F (m/s^2).
    pub fn accel_mps2(&self, n_f_mps2: &Vector3<f64>) -> Vector3<f64> {
        (self.errors.accel_misalignment * n_f_mps2).component_mul(&self.errors.accel_scale.add_scalar(1.0))
            + self.errors.accel_bias_mps2
    }
}

/// A first-order Gauss-Markov process (the gyro's bias instability): steady-state sigma
/// `sigma` (rad/s) and correlation time `correlation_s` (s), started in its stationary
/// distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussMarkov {
    /// The process's value now, rad/s.
    pub value: f64,
    sigma: f64,
    correlation_s: f64,
}

impl GaussMarkov {
    /// Starts the process with a draw of `N(0, sigma)` from `rng`.
    pub fn start<R: Rng + ?Sized>(sigma: f64, correlation_s: f64, rng: &mut R) -> Self {
        GaussMarkov {
            value: sigma * normal(rng),
            sigma,
            correlation_s,
        }
    }

    /// The decay factor over `dt_s` seconds, `exp(-dt / correlation)`.
    pub fn decay_over(&self, dt_s: f64) -> f64 {
        (-dt_s / self.correlation_s).exp()
    }

    /// The decay factor from one sample to the next at a fixed `rate_hz` (Hz),
    /// `exp(-1 / (rate correlation))`; 0 at a rate of 0.
    pub fn decay_per_sample(&self, rate_hz: f64) -> f64 {
        if rate_hz > 0.0 {
            (-1.0 / (rate_hz * self.correlation_s)).exp()
        } else {
            0.0
        }
    }

    /// One step of the exact discretisation with decay `phi`: `x = phi x + sigma
    /// sqrt(1 - phi^2) N(0, 1)`, the normal drawn from `rng`.
    pub fn advance<R: Rng + ?Sized>(&mut self, phi: f64, rng: &mut R) {
        let step_sigma = self.sigma * (1.0 - phi * phi).max(0.0).sqrt();
        self.value = phi * self.value + step_sigma * normal(rng);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn errors() -> SensorErrors {
        SensorErrors {
            gyro_g_sensitivity_rps_per_mps2: Vector3::new(1e-7, -2e-7, 3e-7),
            accel_bias_mps2: Vector3::new(1e-3, -2e-3, 5e-4),
            accel_scale: Vector3::new(1e-4, 2e-4, -3e-4),
            gyro_misalignment_rad: (1e-3, -2e-3),
            accel_misalignment: Matrix3::new(1.0, 1e-3, -1e-3, 2e-3, 1.0, 5e-4, -5e-4, 1e-4, 1.0),
            gyro_scale: 3e-4,
        }
    }

    #[test]
    fn without_errors_the_sensors_read_the_truth() {
        let model = SensorModel::new(SensorErrors::none());
        let omega = Vector3::new(3e-5, -4e-5, 0.7);
        let n = Vector3::new(1.5, -2.5, 9.2);
        assert_eq!(model.gyro_axis(), Vector3::x());
        assert_eq!(model.gyro_rps(&omega, &n, 0.0), omega.x);
        assert_eq!(model.gyro_rps(&omega, &n, 1e-5), omega.x + 1e-5);
        assert_eq!(model.accel_mps2(&n), n);
    }

    #[test]
    fn the_readings_carry_each_error_as_written() {
        let e = errors();
        let model = SensorModel::new(e.clone());
        let omega = Vector3::new(3e-5, -4e-5, 0.7);
        let n = Vector3::new(1.5, -2.5, 9.2);
        let (my, mz) = e.gyro_misalignment_rad;
        let a = Vector3::new(1.0, my.tan(), mz.tan()) / (1.0 + my.tan().powi(2) + mz.tan().powi(2)).sqrt();
        let want = (1.0 + e.gyro_scale) * a.dot(&omega) + 2e-6 + e.gyro_g_sensitivity_rps_per_mps2.dot(&n);
        let got = model.gyro_rps(&omega, &n, 2e-6);
        assert!((got - want).abs() < 1e-15 * want.abs(), "{got} vs {want}");
        // The frame's turn about z shows through the tilt toward z: about -2e-3 * 0.7.
        assert!((got - omega.x + 1.4e-3).abs() < 1e-5, "{got}");
        let want =
            (e.accel_misalignment * n).component_mul(&(e.accel_scale + Vector3::repeat(1.0))) + e.accel_bias_mps2;
        assert!((model.accel_mps2(&n) - want).amax() < 1e-14);
    }

    #[test]
    fn zero_sigmas_draw_zeros_and_keep_the_stream_aligned() {
        use rand::SeedableRng;
        let spec = SensorSpec {
            gyro_misalignment_rad: 0.0,
            accel_misalignment_rad: 0.0,
            gyro_scale: 0.0,
            ..SensorSpec::default()
        };
        let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (tilt, e, s) = draw_alignment(&spec, &mut a);
        assert!(tilt.0 == 0.0 && tilt.1 == 0.0 && s == 0.0 && e == Matrix3::identity());
        // Twelve draws whatever the sigmas: the next draw is the thirteenth.
        let mut b = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..12 {
            normal(&mut b);
        }
        assert_eq!(normal(&mut a), normal(&mut b));
    }

    #[test]
    fn the_gauss_markov_process_keeps_its_sigma() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut gm = GaussMarkov::start(2.0, BIAS_INSTABILITY_CORRELATION_S, &mut rng);
        assert_eq!(gm.decay_per_sample(0.0), 0.0);
        assert!((gm.decay_per_sample(10.0) - gm.decay_over(0.1)).abs() < 1e-15);
        let phi = gm.decay_over(50.0);
        let n = 20_000;
        let mut sum2 = 0.0;
        for _ in 0..n {
            gm.advance(phi, &mut rng);
            sum2 += gm.value * gm.value;
        }
        // Steps of half a correlation time: about 5000 independent values, sigma 1 %.
        let sigma = (sum2 / n as f64).sqrt();
        assert!((sigma / 2.0 - 1.0).abs() < 0.05, "{sigma}");
    }
}
