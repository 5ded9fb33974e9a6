//! Sensor error models (SI inside): the specification the simulator draws errors from
//! and the error budget predicts sigmas from, and the factory calibration applied to
//! every sample before processing (docs/METHOD.md section 3: g-dependent drift is systematic
//! and calibrated out).

use crate::core::sample::Sample;
use nalgebra::{Matrix3, Vector3};

/// A sensor specification: the error magnitudes of the probe, 1 sigma unless noted.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSpec {
    /// Gyro constant bias over a station (turn-on to turn-on), rad/s.
    pub gyro_bias_rps: f64,
    /// Gyro linear drift of the bias over a station, rad/s per s.
    pub gyro_drift_rps_per_s: f64,
    /// Gyro angle random walk, rad/sqrt(s): an average over tau has sigma ARW/sqrt(tau).
    pub gyro_arw_rprs: f64,
    /// Gyro bias instability floor (flicker), rad/s: the residual that averaging cannot remove.
    pub gyro_bias_instability_rps: f64,
    /// g-sensitive drift coefficients along x, y, z, rad/s per (m/s^2). Systematic,
    /// removed by calibration; the simulator applies them.
    pub gyro_g_sensitivity_rps_per_mps2: Vector3<f64>,
    /// Residual g-sensitivity after calibration, rad/s per (m/s^2), 1 sigma per axis.
    pub gyro_g_sensitivity_residual_rps_per_mps2: f64,
    /// Accelerometer bias per axis, m/s^2 (residual after calibration, 1 sigma).
    pub accel_bias_mps2: f64,
    /// Accelerometer scale-factor error per axis, dimensionless (1 sigma).
    pub accel_scale: f64,
    /// Accelerometer white noise, (m/s^2)/sqrt(Hz) in the Allan sense: an average over
    /// tau has sigma `accel_noise / sqrt(tau)`.
    pub accel_noise_mps2_rhz: f64,
    /// Error of each frame position's angle, rad (1 sigma): the frame does not stop at
    /// exactly 0/90/180/270.
    pub frame_position_error_rad: f64,
    /// Residual misalignment of the gyro's sensitive axis after calibration, rad: 1 sigma
    /// of its tilt from x toward y and toward z (each), constant over a survey.
    pub gyro_misalignment_rad: f64,
    /// Residual misalignment of the accelerometer triad after calibration, rad: 1 sigma of
    /// each off-diagonal element of its misalignment matrix (the reading is `(I + E) n`),
    /// constant over a survey.
    pub accel_misalignment_rad: f64,
    /// Residual scale-factor error of the gyro after calibration, dimensionless, 1 sigma,
    /// constant over a survey: the gyro reads `(1 + s)` times the rate about its axis.
    pub gyro_scale: f64,
    /// Error of the frame-angle sensor's reading of each stop, rad (1 sigma, independent
    /// per position): the logged `frame_rad` is off the angle the frame stopped at.
    pub frame_angle_reading_error_rad: f64,
}

impl Default for SensorSpec {
    /// A realistic MEMS vibrating-ring gyro and quartz-class accelerometers: bias 3 deg/h,
    /// drift 1 deg/h per hour, ARW 0.01 deg/sqrt(h), bias instability 0.02 deg/h;
    /// accelerometers 1e-4 g bias (after calibration), 1e-4 scale, 2e-5 g/sqrt(Hz);
    /// frame stops within 0.05 deg. No residual misalignment, gyro scale error or
    /// frame-angle reading error: a calibrated probe keeps some (set them in the sensor
    /// file); the defaults stay 0 so that an error-free specification built from the
    /// default with the noises zeroed is exact.
    fn default() -> Self {
        use crate::units::*;
        SensorSpec {
            gyro_bias_rps: dph_to_rps(3.0),
            gyro_drift_rps_per_s: dph_to_rps(1.0) / 3600.0,
            gyro_arw_rprs: dprh_to_rprs(0.01),
            gyro_bias_instability_rps: dph_to_rps(0.02),
            gyro_g_sensitivity_rps_per_mps2: Vector3::zeros(),
            gyro_g_sensitivity_residual_rps_per_mps2: 0.0,
            accel_bias_mps2: g_to_mps2(1e-4),
            accel_scale: 1e-4,
            accel_noise_mps2_rhz: g_to_mps2(2e-5),
            frame_position_error_rad: 0.05f64.to_radians(),
            gyro_misalignment_rad: 0.0,
            accel_misalignment_rad: 0.0,
            gyro_scale: 0.0,
            frame_angle_reading_error_rad: 0.0,
        }
    }
}

impl SensorSpec {
    /// 1-sigma error of one position's averaged gyro reading over `tau_s`, rad/s:
    /// white noise `ARW/sqrt(tau)` combined with the bias-instability floor, which
    /// does not average down (docs/METHOD.md section 7: the error of each averaged reading
    /// is the Allan deviation at tau).
    pub fn gyro_position_sigma_rps(&self, tau_s: f64) -> f64 {
        let white = self.gyro_arw_rprs / tau_s.max(1e-9).sqrt();
        // The flicker floor of an Allan curve is 0.664 B at its minimum (IEEE 952 C.2).
        let flicker = 0.664 * self.gyro_bias_instability_rps;
        white.hypot(flicker)
    }

    /// 1-sigma white-noise error of one position's averaged accelerometer reading, m/s^2.
    pub fn accel_position_sigma_mps2(&self, tau_s: f64) -> f64 {
        self.accel_noise_mps2_rhz / tau_s.max(1e-9).sqrt()
    }
}

/// Factory calibration (docs/FORMATS.md section 4), in SI. Every field neutral by default.
///
/// Applied as
/// `n = misalignment * diag(accel_scale) * (n_raw - accel_bias)`,
/// `w = gyro_scale * (w_raw - gyro_bias - g_sensitivity . n)`,
/// `frame = frame_raw - frame_offset`.
/// The gyro axis misalignment cannot be corrected from one gyro's reading: it is given
/// to the solvers as the sensitive axis' direction in F ([`Calibration::gyro_axis`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub gyro_bias_rps: f64,
    pub gyro_scale: f64,
    pub gyro_g_sensitivity_rps_per_mps2: Vector3<f64>,
    /// Small tilts of the gyro's sensitive axis from x toward y and toward z, rad.
    pub gyro_misalignment_rad: (f64, f64),
    pub accel_bias_mps2: Vector3<f64>,
    pub accel_scale: Vector3<f64>,
    pub accel_misalignment: Matrix3<f64>,
    pub frame_offset_rad: f64,
}

impl Default for Calibration {
    fn default() -> Self {
        Calibration {
            gyro_bias_rps: 0.0,
            gyro_scale: 1.0,
            gyro_g_sensitivity_rps_per_mps2: Vector3::zeros(),
            gyro_misalignment_rad: (0.0, 0.0),
            accel_bias_mps2: Vector3::zeros(),
            accel_scale: Vector3::new(1.0, 1.0, 1.0),
            accel_misalignment: Matrix3::identity(),
            frame_offset_rad: 0.0,
        }
    }
}

impl Calibration {
    /// True when applying this calibration changes nothing.
    pub fn is_neutral(&self) -> bool {
        *self == Calibration::default()
    }

    /// Corrects one sample in place.
    pub fn apply(&self, s: &mut Sample) {
        let n = self.accel_misalignment * (s.accel_mps2 - self.accel_bias_mps2).component_mul(&self.accel_scale);
        s.accel_mps2 = n;
        s.gyro_rps = self.gyro_scale * (s.gyro_rps - self.gyro_bias_rps - self.gyro_g_sensitivity_rps_per_mps2.dot(&n));
        if let Some(f) = s.frame_rad.as_mut() {
            *f -= self.frame_offset_rad;
        }
    }

    /// The gyro's sensitive axis as a unit vector in F: x tilted by the misalignment.
    pub fn gyro_axis(&self) -> Vector3<f64> {
        let (toward_y, toward_z) = self.gyro_misalignment_rad;
        Vector3::new(1.0, toward_y.tan(), toward_z.tan()).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neutral_calibration_changes_nothing() {
        let mut s = Sample {
            t_s: 1.0,
            depth_m: Some(10.0),
            frame_rad: Some(0.1),
            gyro_rps: 1e-5,
            accel_mps2: Vector3::new(0.1, 0.2, 9.7),
            temp_c: None,
        };
        let before = s;
        Calibration::default().apply(&mut s);
        assert_eq!(s, before);
        assert!(Calibration::default().is_neutral());
    }

    #[test]
    fn calibration_removes_g_sensitive_drift() {
        let cal = Calibration {
            gyro_bias_rps: 2e-5,
            gyro_g_sensitivity_rps_per_mps2: Vector3::new(1e-7, -2e-7, 3e-7),
            ..Default::default()
        };
        let n = Vector3::new(1.0, 2.0, 9.0);
        let truth = 4e-5;
        let mut s = Sample {
            t_s: 0.0,
            depth_m: None,
            frame_rad: None,
            gyro_rps: truth + 2e-5 + cal.gyro_g_sensitivity_rps_per_mps2.dot(&n),
            accel_mps2: n,
            temp_c: None,
        };
        cal.apply(&mut s);
        assert!((s.gyro_rps - truth).abs() < 1e-18);
    }

    #[test]
    fn position_sigma_is_allan_at_tau() {
        let spec = SensorSpec {
            gyro_bias_instability_rps: 0.0,
            ..Default::default()
        };
        // 0.01 deg/sqrt(h) over 36 s = 0.01 h: 0.1 deg/h.
        let s = crate::units::rps_to_dph(spec.gyro_position_sigma_rps(36.0));
        assert!((s - 0.1).abs() < 1e-12);
    }
}

/// How the probe acquires a point station: the timing the simulator follows and the
/// station finder expects.
#[derive(Debug, Clone, PartialEq)]
pub struct Acquisition {
    /// Averaging time at each of the five frame positions, s (the paper: 40 s).
    pub tau_s: f64,
    /// Time the frame takes for a 90-degree turn, s.
    pub turn_time_s: f64,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
}

/// The averaging time per frame position where neither the caller nor the input says
/// (the paper's 40 s), s.
pub const DEFAULT_TAU_S: f64 = 40.0;

impl Default for Acquisition {
    fn default() -> Self {
        Acquisition {
            tau_s: DEFAULT_TAU_S,
            turn_time_s: 5.0,
            sample_rate_hz: 100.0,
        }
    }
}
